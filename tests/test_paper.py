"""The paper's printed numbers live in one module, `hexapod.paper`: the demo prints them and the
tests check against them; eq. 31's l2 is kept both as printed and as docs/model.md reads it."""

from __future__ import annotations

import contextlib
import io
import re
import runpy
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import hexapod
import paper
from hexapod import paper as printed

ROOT = Path(__file__).resolve().parent.parent
SHARED = ("Q_HOME", "Q_EQ30", "L_EQ31", "Q0_TABLE3", "TABLE3")


def _demo() -> dict[str, Any]:
    """The demo's module scope, run without importing it (test_docs runs it as __main__,
    which a prior import would spoil)."""
    return runpy.run_module("hexapod.demo")


def test_the_demo_and_the_tests_read_the_same_numbers() -> None:
    for name in SHARED:
        assert getattr(paper, name) is getattr(printed, name), name  # not a copy
    demo = _demo()
    for name in (*SHARED, "L_EQ31_PRINTED"):
        assert demo[name] is getattr(printed, name), name
    np.testing.assert_array_equal(demo["TABLE3_ROWS"][0], printed.Q0_TABLE3)
    np.testing.assert_array_equal(demo["TABLE3_ROWS"][1:], printed.TABLE3)


def test_the_numbers_cannot_be_changed_by_a_test() -> None:
    for name in (*SHARED, "L_EQ31_PRINTED"):
        with pytest.raises(ValueError, match="read-only"):
            getattr(printed, name)[0] = 0.0


def test_eq31_as_printed_and_as_read() -> None:
    """The paper's l2 is the one value of eq. 31 that is not the exact one rounded; the exact
    value is the one docs/model.md gives, and the demo prints both."""
    exact = hexapod.Machine.ingersoll().ik(printed.Q_EQ30)
    off = np.abs(exact - printed.L_EQ31_PRINTED) > 0.5e-4  # beyond the printed rounding
    assert off.tolist() == [False, True, False, False, False, False]
    np.testing.assert_array_equal(
        np.delete(printed.L_EQ31, 1), np.delete(printed.L_EQ31_PRINTED, 1)
    )
    assert round(float(exact[1]), 6) == printed.L_EQ31[1]
    row = re.search(r"^\| 31 \|.*$", (ROOT / "docs" / "model.md").read_text(), re.M)
    assert row is not None
    assert f"`l2 = {printed.L_EQ31_PRINTED[1]:.4f}`" in row.group(0)
    assert f"{printed.L_EQ31[1]:.6f}" in row.group(0)
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        _demo()["main"]()
    table = re.findall(r"^ +(\d) +([\d.]+) +([\d.]+) +[-+][\d.e+-]+$", out.getvalue(), re.M)
    assert [float(p) for _, _, p in table] == printed.L_EQ31_PRINTED.tolist()
    assert "(the paper prints l2 = 3.2324; the exact value is 3.232344)" in out.getvalue()
