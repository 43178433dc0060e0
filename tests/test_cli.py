"""The `hexapod` command: `hexapod study circle` (section 9.1, Fig. 8), run in-process, and its
exit statuses and messages."""

from __future__ import annotations

import ast
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import hexapod
from cli_helpers import run_cli
from hexapod import studies
from hexapod.cli import main

ROOT = Path(__file__).resolve().parent.parent


def _read_csv(path: Path) -> dict[str, np.ndarray]:
    header = path.read_text().splitlines()[0].split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1)
    return {name: data[:, k] for k, name in enumerate(header)}


def _struts(table: dict[str, np.ndarray], key: str) -> np.ndarray:
    return np.column_stack([table[f"{key}_{k + 1}"] for k in range(6)])


def _dirac_rows(text: str) -> np.ndarray:
    """The mV s values of the summary's Dirac table, one row per switch time."""
    rows = re.findall(r"^t = [\d.]+ s((?:\s+-?\d+\.\d+){6})$", text, re.M)
    return np.array([[float(x) for x in r.split()] for r in rows])


def test_study_circle_writes_the_csv_and_the_summary(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setitem(sys.modules, "matplotlib", None)  # the PNG is tested below
    out = tmp_path / "a" / "fig8"
    code, text, _ = run_cli(["study", "circle", "--out", str(out)], capsys)
    assert code == 0
    csv = out / "fig8.csv"
    assert f"wrote {csv}" in text
    table = _read_csv(csv)
    assert list(table) == studies.csv_columns()
    assert list(table)[:8] == [
        "t",
        *(f"rigid_inertial_{k}" for k in range(1, 7)),
        "actuator_inertial_1",
    ]
    t = table["t"]
    m = hexapod.Machine.ingersoll()
    duration = hexapod.trajectory.tilted_circle("trapezoid").duration
    assert t[0] == 0.0 and t[-1] == pytest.approx(duration, rel=1e-14)
    assert np.all(np.diff(t) >= 0)
    # The five components add up to the drive's force tau_m / K_a.
    total = sum(_struts(table, k) for k in studies.COMPONENTS)
    target = _struts(table, "motor_torque") / m.actuator_model().K_a
    assert np.max(np.abs(total - target)) <= 1e-9 * np.max(np.abs(target))
    # The other columns are the feed-forward's, e.g. eq. 95's current i = tau_m / K_t.
    np.testing.assert_allclose(
        _struts(table, "current"), _struts(table, "motor_torque") / 0.5, rtol=1e-13
    )
    q = m.feedforward(hexapod.trajectory.tilted_circle(), np.ascontiguousarray(t)).q
    np.testing.assert_allclose(_struts(table, "l"), m.ik(q), rtol=1e-12)
    for title in ("Peak-to-peak over the whole motion (N)", "Peak |value| (N)", "Dirac"):
        assert title in text
    for label in studies.COMPONENT_LABELS.values():
        assert label in text
    assert 'machine "ingersoll"' in text and "current (A)" in text and "voltage (V)" in text


def test_dirac_sizes_of_the_two_profiles(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setitem(sys.modules, "matplotlib", None)
    code, trapezoid, _ = run_cli(["study", "circle", "--out", str(tmp_path / "t")], capsys)
    assert code == 0
    diracs = _dirac_rows(trapezoid)  # mV s at t = 0, 0.2, T - 0.2, T
    assert diracs.shape == (4, 6)
    assert np.all((np.max(np.abs(diracs), axis=1) > 5.0) & (np.max(np.abs(diracs), axis=1) < 20))
    code, scurve, _ = run_cli(
        ["study", "circle", "--profile", "scurve", "--out", str(tmp_path / "s")], capsys
    )
    assert code == 0 and "scurve profile" in scurve
    diracs = _dirac_rows(scurve)
    assert diracs.shape == (8, 6) and np.all(diracs == 0.0)
    # The same from the result: V s, exactly zero to rounding for the S-curve.
    m = hexapod.Machine.ingersoll()
    r = studies.circle_study(m, "scurve", samples=101)
    assert np.max(np.abs(r.dirac)) < 1e-12
    r = studies.circle_study(m, "trapezoid", samples=101)
    assert 5e-3 < np.max(np.abs(r.dirac)) < 2e-2
    np.testing.assert_allclose(r.dirac_times, [0.0, 0.2, r.duration - 0.2, r.duration])


def test_summary_supports_the_papers_reading() -> None:
    """Section 9.1: at constant speed gravity varies most, then damping; the inertial terms
    are smaller (they are large only while accelerating); Coriolis/centrifugal is
    insignificant."""
    r = studies.circle_study(hexapod.Machine.ingersoll())
    p2p = r.cruise_peak_to_peak
    assert r.cruise == pytest.approx((0.2, r.duration - 0.2), rel=1e-12)
    assert np.all(p2p["gravity"] > 4 * p2p["actuator_damping"])
    for inertial in ("rigid_inertial", "actuator_inertial"):
        assert np.all(p2p["actuator_damping"] > p2p[inertial])
        assert np.all(r.peak_to_peak[inertial] > 2.5 * p2p[inertial])
    assert np.all(p2p["actuator_inertial"] > 5 * p2p["coriolis_centrifugal"])
    assert np.all(r.peak_abs["gravity"] >= np.abs(r.components["gravity"]).max(axis=0))


def test_without_matplotlib_the_csv_is_still_written(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setitem(sys.modules, "matplotlib", None)
    monkeypatch.setitem(sys.modules, "matplotlib.figure", None)
    assert not studies.plotting_available()
    code, out, err = run_cli(["study", "circle", "--samples", "50", "--out", str(tmp_path)], capsys)
    assert code == 0
    assert (tmp_path / "fig8.csv").stat().st_size > 0
    assert not (tmp_path / "fig8.png").exists()
    assert "pip install matplotlib" in err and 'pip install "hexapod[plot]"' in err
    assert "fig8.png" not in out
    # workspace and draw say so too, and still write their numbers.
    for argv, png in (
        (["workspace", "--n", "5", "--out", str(tmp_path)], "workspace.png"),
        (["draw", "--out", str(tmp_path / "m.png")], "m.png"),
    ):
        code, out, err = run_cli(argv, capsys)
        assert code == 0 and f"so {png} was not drawn" in err and "pip install matplotlib" in err
        assert not (tmp_path / png).exists()
    assert (tmp_path / "workspace.csv").exists() and (tmp_path / "m.csv").exists()


def test_with_matplotlib_the_png_is_written(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    pytest.importorskip("matplotlib")
    code, out, err = run_cli(
        ["study", "circle", "--samples", "200", "--out", str(tmp_path)], capsys
    )
    assert code == 0, err
    png = tmp_path / "fig8.png"
    assert f"wrote {png}" in out
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 10_000


def test_a_bad_machine_file_exits_2_naming_the_field(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    text = hexapod.Machine.ingersoll().to_toml_str()
    assert "mass = 300.0" in text
    bad = tmp_path / "bad.toml"
    bad.write_text(text.replace("mass = 300.0", "mass = -300.0", 1))
    code, out, err = run_cli(
        ["study", "circle", "--machine", str(bad), "--out", str(tmp_path / "o")], capsys
    )
    assert code == 2 and out == ""
    assert "platform.mass" in err and str(bad) in err
    assert not (tmp_path / "o" / "fig8.csv").exists()
    missing = tmp_path / "missing.toml"
    code, _, err = run_cli(
        ["study", "circle", "--machine", str(missing), "--out", str(tmp_path)], capsys
    )
    assert code == 2 and str(missing) in err and "--machine" in err


def test_a_failed_computation_exits_1_with_the_reason(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # A kinematics-only machine cannot run the feed-forward.
    d = hexapod.Machine.ingersoll().to_dict()
    del d["actuator"]
    path = tmp_path / "no_actuator.toml"
    hexapod.Machine.from_dict(d).to_toml(path)
    code, _, err = run_cli(
        ["study", "circle", "--machine", str(path), "--out", str(tmp_path)], capsys
    )
    assert code == 2 and "[actuator]" in err  # the file lacks what the study needs
    # The desk machine's stroke is 0.1 m: the paper's 0.4 m circle leaves it, a small one fits.
    desk = str(ROOT / "crates" / "hexa-core" / "machines" / "desk.toml")
    code, _, err = run_cli(["study", "circle", "--machine", desk, "--out", str(tmp_path)], capsys)
    assert code == 1 and "leaves the stroke" in err and "strut" in err
    small = ["--radius", "0.02", "--samples", "50"]
    code, out, err = run_cli(
        ["study", "circle", "--machine", desk, *small, "--out", str(tmp_path)], capsys
    )
    assert code == 0, err
    assert 'machine "desk"' in out


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        ([], "required"),
        (["paint"], "invalid choice"),
        (["study"], "required"),
        (["study", "square", "--out", "x"], "invalid choice"),
        (["study", "circle"], "--out"),
        (["study", "circle", "--out", "x", "--profile", "cubic"], "--profile"),
        (["study", "circle", "--out", "x", "--radius", "-1"], "--radius"),
        (["study", "circle", "--out", "x", "--samples", "1"], "--samples"),
    ],
)
def test_bad_usage_exits_2(
    argv: list[str], message: str, capsys: pytest.CaptureFixture[str]
) -> None:
    code, _, err = run_cli(argv, capsys)
    assert code == 2 and message in err and "usage: hexapod" in err


def test_out_must_be_a_directory(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    file = tmp_path / "file"
    file.write_text("")
    code, _, err = run_cli(["study", "circle", "--out", str(file)], capsys)
    assert code == 2 and "--out" in err


@pytest.mark.parametrize("argv", [["--help"], ["study", "--help"], ["study", "circle", "--help"]])
def test_help_at_every_level(argv: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run_cli(argv, capsys)
    assert code == 0 and out.startswith("usage: hexapod")


def test_python_dash_m_hexapod() -> None:
    r = subprocess.run(
        [sys.executable, "-m", "hexapod", "study", "circle", "--help"],
        capture_output=True,
        text=True,
        check=False,
        timeout=60,
    )
    assert r.returncode == 0, r.stderr
    assert "--profile" in r.stdout and "--out DIR" in r.stdout


def test_a_module_per_command_on_top_of_the_helpers(capsys: pytest.CaptureFixture[str]) -> None:
    """hexapod.cli: `main` (the package) over a module per command, over the helpers they
    share; no module imports one that imports it back."""
    package = ROOT / "python" / "hexapod" / "cli"
    imports: dict[str, set[str]] = {}
    for path in package.glob("*.py"):
        found: set[str] = set()
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.level == 1:  # within the package
                found |= {node.module} if node.module else {a.name for a in node.names}
        imports[path.stem] = found
    assert main(["--help"]) == 0
    commands = set(re.findall(r"^    (\w+)\b", capsys.readouterr().out, re.M))
    assert {"ik", "machine", "study"} < commands
    helpers = {"_args", "_io", "_motion"}
    assert set(imports) == {"__init__"} | commands | helpers
    assert imports["__init__"] <= commands | helpers
    for name in commands:
        assert imports[name] <= helpers, name
    # The helpers in layers: each imports only those before it.
    assert imports["_args"] == set()
    assert imports["_io"] <= {"_args"}
    assert imports["_motion"] <= {"_args", "_io"}


def test_importing_hexapod_does_not_import_matplotlib() -> None:
    code = "import sys, hexapod, hexapod.studies, hexapod.cli; print('matplotlib' in sys.modules)"
    r = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=60
    )
    assert r.stdout.strip() == "False"


def test_readme_section_9_example_runs(capsys: pytest.CaptureFixture[str]) -> None:
    text = (ROOT / "README.md").read_text()
    section = text.split("## Section 9", 1)[1].split("\n## ", 1)[0]
    block = re.search(r"```python\n(.*?)```", section, re.S)
    assert block is not None and "hexapod study circle --out out/fig8" in section
    exec(compile(block.group(1), "README.md", "exec"), {})
    assert capsys.readouterr().out.splitlines()[-1] == "ok True"


def test_a_failed_study_leaves_no_empty_directory(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "a" / "b"
    code, _, _ = run_cli(["study", "circle", "--radius", "3", "--out", str(out)], capsys)
    assert code == 1 and not (tmp_path / "a").exists()
    code, _, _ = run_cli(["study", "circle", "--samples", "20", "--out", str(out)], capsys)
    assert code == 0 and (out / "fig8.csv").exists()


def test_an_out_below_a_file_is_refused_before_the_study_runs(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    blocker = tmp_path / "afile"
    blocker.write_text("")
    for study in ("circle", "friction"):
        code, _, err = run_cli(["study", study, "--out", str(blocker / "x")], capsys)
        assert code == 2 and f"{blocker}: a file is in the way" in err
