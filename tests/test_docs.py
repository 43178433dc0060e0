"""The README example and the demo run as shown."""

from __future__ import annotations

import contextlib
import io
import re
import runpy
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


def test_readme_example_runs(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    text = (ROOT / "README.md").read_text()
    block = re.search(r"```python\n(.*?)```", text, re.S)
    assert block is not None
    monkeypatch.chdir(tmp_path)  # the example writes machine.toml
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(block.group(1), "README.md", "exec"), {})
    lines = out.getvalue().splitlines()
    assert lines[0] == "True 3"
    assert lines[-1] == "platform.mass - platform.mass: must be > 0, got -1"
    assert (tmp_path / "machine.toml").exists()


def test_readme_own_machine_example_runs(monkeypatch: pytest.MonkeyPatch) -> None:
    text = (ROOT / "README.md").read_text()
    section = text.split("## Your own machine", 1)[1].split("\n## ", 1)[0]
    own = re.findall(r"```python\n(.*?)```", section, re.S)
    assert len(own) == 2 and 'example_toml("desk")' in own[0]
    monkeypatch.chdir(ROOT)  # the example names the file relative to the repository
    import hexapod

    scope: dict[str, object] = {"hexapod": hexapod}
    exec(compile(own[0], "README.md", "exec"), scope)
    m, r = scope["m"], scope["r"]
    assert isinstance(m, hexapod.Machine) and isinstance(r, hexapod.FkResult)
    assert m.orientation == "xyz" and m.home[2] == pytest.approx(0.2499, abs=1e-4)
    assert r.converged and r.iterations == 3


def test_readme_replace_example_prints_what_it_says() -> None:
    text = (ROOT / "README.md").read_text()
    section = text.split("## Your own machine", 1)[1].split("\n## ", 1)[0]
    code, printed = re.findall(
        r"```python\n(.*?)```\n\nprints\n\n```text\n(.*?)```", section, re.S
    )[1]
    assert "replace(" in code
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        import hexapod

        exec(compile(code, "README.md", "exec"), {"hexapod": hexapod})
    assert out.getvalue() == printed


def test_demo_prints_the_papers_numbers() -> None:
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        runpy.run_module("hexapod.demo", run_name="__main__")
    text = out.getvalue()
    assert "3.232344" in text
    assert "converged: True after 3 iterations" in text
    assert "Table III" in text
    power = re.search(r"friction power (-?[\d.]+) W = -\(F - F0\) \. ldot = (-?[\d.]+) W", text)
    assert power is not None and power.group(1) == power.group(2) and float(power.group(1)) < 0


def test_readme_section_10_example_runs(capsys: pytest.CaptureFixture[str]) -> None:
    """The friction block runs in the scope of the section 9 block it continues."""
    import numpy as np

    import hexapod

    text = (ROOT / "README.md").read_text()
    blocks = []
    for name in ("## Section 9", "## Section 10"):
        section = text.split(name, 1)[1].split("\n## ", 1)[0]
        block = re.search(r"```python\n(.*?)```", section, re.S)
        assert block is not None
        blocks.append(block.group(1))
    assert "hexapod study friction --out out/fig10" in text
    scope: dict[str, object] = {}
    for block in blocks:
        exec(compile(block, "README.md", "exec"), scope)
    capsys.readouterr()
    f, f0, qdd, qdd2 = (np.asarray(scope[k]) for k in ("F", "F0", "qdd", "qdd2"))
    assert f.shape == (1001, 6) and 1.0 < np.max(np.abs(f - f0)) < 100.0
    assert np.max(np.abs(qdd2 - qdd)) < 1e-9 * (1 + np.max(np.abs(qdd)))
    d = scope["d"]
    assert isinstance(d, hexapod.InverseDynamicsDetails) and d.friction_power is not None
    r = scope["r"]
    assert r.status == "ok"  # type: ignore[attr-defined]


def test_readme_control_example_runs(capsys: pytest.CaptureFixture[str]) -> None:
    text = (ROOT / "README.md").read_text()
    section = text.split("## Control in the loop", 1)[1].split("\n## ", 1)[0]
    block = re.search(r"```python\n(.*?)```", section, re.S)
    assert block is not None
    scope: dict[str, object] = {}
    exec(compile(block.group(1), "README.md", "exec"), scope)
    out = capsys.readouterr().out
    assert out.startswith("peak error ") and "samples limited" in out
    r = scope["r"]
    assert r.status == "ok"  # type: ignore[attr-defined]
    assert r.position_error.max() < 1e-4  # type: ignore[attr-defined]


def test_readme_derivatives_example_runs(capsys: pytest.CaptureFixture[str]) -> None:
    text = (ROOT / "README.md").read_text()
    section = text.split("## Exact derivatives and LQR", 1)[1].split("\n## ", 1)[0]
    block = re.search(r"```python\n(.*?)```", section, re.S)
    assert block is not None
    scope: dict[str, object] = {}
    exec(compile(block.group(1), "README.md", "exec"), scope)
    assert capsys.readouterr().out == "True\n"
    a, b = scope["A"], scope["B"]
    assert a.shape == (18, 18) and b.shape == (18, 6)  # type: ignore[attr-defined]


def test_the_friction_doc_example_runs() -> None:
    import numpy as np

    import hexapod

    text = (ROOT / "docs" / "friction.md").read_text()
    block = re.search(r"```python\n(.*?)```", text, re.S)
    assert block is not None
    scope: dict[str, object] = {}
    exec(compile(block.group(1), "docs/friction.md", "exec"), scope)
    d = scope["d"]
    assert isinstance(d, hexapod.InverseDynamicsDetails)
    assert d.friction_power is not None and d.iterations is not None
    assert d.friction_power <= 0.0 and 1 <= d.iterations <= 8
    f, f0 = np.asarray(scope["F"]), np.asarray(scope["F0"])
    assert 1.0 < np.max(np.abs(f - f0)) < 100.0


def test_readme_workspace_example_runs(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    text = (ROOT / "README.md").read_text()
    section = text.split("## The workspace", 1)[1].split("\n## ", 1)[0]
    block = re.search(r"```python\n(.*?)```", section, re.S)
    assert block is not None
    monkeypatch.chdir(ROOT)
    exec(compile(block.group(1), "README.md", "exec"), {})
    assert capsys.readouterr().out.splitlines() == ["33% of the square is reachable", "stroke"]


def test_readme_sweep_example_prints_what_it_says(capsys: pytest.CaptureFixture[str]) -> None:
    text = (ROOT / "README.md").read_text()
    section = text.split("## Sweeps: tolerances and designs", 1)[1].split("\n## ", 1)[0]
    block = re.search(r"```python\n(.*?)```", section, re.S)
    assert block is not None
    said = re.findall(r"# (worst p99 .*)", block.group(1))
    exec(compile(block.group(1), "README.md", "exec"), {})
    assert capsys.readouterr().out.splitlines() == said


def _slug(heading: str) -> str:
    """GitHub's anchor for a heading: lower case, punctuation dropped, spaces to hyphens."""
    text = re.sub(r"[`*]", "", heading.strip().lower())
    return "".join(c for c in text if c.isalnum() or c in " -_").replace(" ", "-")


def test_every_link_and_picture_of_the_docs_resolves() -> None:
    """Relative links and images in the README and docs/ name files that exist, and their
    #anchors headings of those files."""
    pages = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
    checked = 0
    for page in pages:
        text = page.read_text()
        prose = re.sub(r"```.*?```", "", text, flags=re.DOTALL)
        for target in re.findall(r"\]\(([^)\s]+)\)", prose):
            if re.match(r"[a-z]+:", target):
                continue  # http(s), mailto
            path, _, anchor = target.partition("#")
            file = (page.parent / path).resolve() if path else page
            assert file.exists(), f"{page.name}: {target} does not exist"
            if anchor:
                body = re.sub(r"```.*?```", "", file.read_text(), flags=re.DOTALL)
                slugs: set[str] = set()
                for h in re.findall(r"^#+ (.*)$", body, flags=re.MULTILINE):
                    slug, k = _slug(h), 1
                    while slug in slugs:  # GitHub numbers a repeated heading's anchor
                        slug, k = f"{_slug(h)}-{k}", k + 1
                    slugs.add(slug)
                assert anchor in slugs, f"{page.name}: {target}: no such heading in {file.name}"
            checked += 1
    assert checked > 20
