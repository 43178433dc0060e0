"""The friction reference values that the Rust tests hard-code are the oracle's: the block
in crates/hexa-core/src/dynamics/friction/tests.rs is what tests/friction_references.py
prints today."""

from __future__ import annotations

from pathlib import Path

from friction_references import references

RUST_TESTS = Path(__file__).parents[1] / "crates/hexa-core/src/dynamics/friction/tests.rs"


def test_the_rust_friction_references_are_the_oracles() -> None:
    assert references() in RUST_TESTS.read_text(encoding="utf-8"), (
        "regenerate REFERENCES with `.venv/bin/python tests/friction_references.py`"
    )
