"""hexa-core's folders are its layers (docs/architecture.md): a module names only modules of
lower layers (`crate::<module>::...`, in code or in doc links), no two files name each other in
a circle, and the crate root re-exports items, never a module. Inline tests (`#[cfg(test)]`,
`tests.rs`, `tests/`) may reach anywhere."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "crates" / "hexa-core" / "src"
LAYERS = {
    "error": 0,
    "math": 1,
    "model": 2,
    "kinematics": 3,
    "motion": 4,
    "dynamics": 4,
    "drives": 5,
    "control": 6,
    "sim": 7,
    "io": 8,
}
PATH = re.compile(r"\bcrate::([A-Za-z_]+)((?:::[a-z_][a-z0-9_]*)*)")
GROUP = re.compile(r"\bcrate::\{([^}]*)\}")


def root_items() -> dict[str, str]:
    """The items the crate root re-exports (`pub use model::machine::{JointCode, Machine};`),
    by the module they come from: `crate::Machine` is a use of `model`."""
    lib = (SRC / "lib.rs").read_text()
    out = {}
    for module, names in re.findall(
        r"^pub use ([a-z_]+)(?:::[a-z_]+)*::\{?([A-Za-z_, ]+)\}?;", lib, re.M
    ):
        for name in names.split(","):
            out[name.strip()] = module
    return out


def uses(text: str) -> list[tuple[str, str]]:
    """Every `crate::first::rest` a text names, `crate::{a::b, c}` groups expanded and root
    re-exports resolved to their module."""
    roots = root_items()
    text = GROUP.sub(lambda g: " ".join(f"crate::{p.strip()}" for p in g.group(1).split(",")), text)
    out = []
    for m in PATH.finditer(text):
        first, rest = m.group(1), m.group(2)
        if first in roots:
            first, rest = roots[first], ""
        out.append((first, rest))
    return out


def sources() -> dict[Path, str]:
    """Every non-test source file below src/ but lib.rs, its text up to its inline tests."""
    out = {}
    for p in sorted(SRC.rglob("*.rs")):
        rel = p.relative_to(SRC)
        if rel.name in ("lib.rs", "tests.rs") or "tests" in rel.parts:
            continue
        out[rel] = p.read_text().split("#[cfg(test)]")[0]
    return out


def target(first: str, rest: str) -> Path | None:
    """The file a `crate::first::rest` path names (its longest existing prefix)."""
    parts = [first, *[x for x in rest.split("::") if x]]
    for k in range(len(parts), 0, -1):
        for cand in (
            SRC.joinpath(*parts[:k]).with_suffix(".rs"),
            SRC.joinpath(*parts[:k], "mod.rs"),
        ):
            if cand.exists():
                return cand.relative_to(SRC)
    return None


def test_the_top_level_modules_are_the_layers() -> None:
    top = {p.parts[0].removesuffix(".rs") for p in sources()}
    assert top == set(LAYERS)
    lib = (SRC / "lib.rs").read_text()
    assert set(re.findall(r"^pub mod ([a-z_]+);", lib, re.M)) == set(LAYERS)


@pytest.mark.parametrize("rel", sorted(sources()), ids=str)
def test_a_module_names_only_lower_layers(rel: Path) -> None:
    me = rel.parts[0].removesuffix(".rs")
    for other, _ in uses(sources()[rel]):
        if other in (me, "nalgebra"):
            continue
        assert other in LAYERS, f"{rel} names crate::{other}"
        assert LAYERS[other] < LAYERS[me], f"{rel} (layer {LAYERS[me]}) names crate::{other}"


def test_no_two_files_name_each_other_in_a_circle() -> None:
    edges: dict[Path, set[Path]] = {}
    for rel, text in sources().items():
        for first, rest in uses(text):
            t = target(first, rest)
            if t is not None and t != rel:
                edges.setdefault(rel, set()).add(t)

    def reaches(a: Path, b: Path) -> bool:
        seen, todo = {a}, [a]
        while todo:
            for n in edges.get(todo.pop(), ()):
                if n == b:
                    return True
                if n not in seen:
                    seen.add(n)
                    todo.append(n)
        return False

    circles = [(a, b) for a in edges for b in edges[a] if reaches(b, a)]
    assert not circles


def test_the_crate_root_re_exports_no_module() -> None:
    lib = (SRC / "lib.rs").read_text()
    for path, names in re.findall(r"^pub use ([a-z_:]+)::\{?([A-Za-z_, ]+)\}?;", lib, re.M):
        for name in (n.strip() for n in names.split(",")):
            assert not name[:1].islower() or name == "nalgebra", f"pub use {path}::{name}"
