"""`hexapod.tables.write_csv`, the one CSV writer of the commands and the studies: the bytes it
writes, which hexapod's readers and numpy's read back."""

from __future__ import annotations

import io
import math
from pathlib import Path

import numpy as np
import pytest

from hexapod import tables


def _awkward(rows: int) -> np.ndarray:
    """Numbers over the whole double range, with the ones formats disagree on."""
    rng = np.random.default_rng(11)
    x = rng.standard_normal((rows, 6)) * 10.0 ** rng.integers(-300, 300, (rows, 6))
    x[0] = [0.0, -0.0, 5e-324, 1e16, 2.0**53, 0.1]
    return x


@pytest.mark.parametrize("digits", [12, 15, 17])
def test_numbers_as_numpy_writes_them(tmp_path: Path, digits: int) -> None:
    table = _awkward(40)
    path = tmp_path / "t.csv"
    tables.write_csv(path, tables.COORDS, table, digits=digits)
    ref = io.StringIO()
    np.savetxt(ref, table, fmt=f"%.{digits}g", delimiter=",", header="X,Y,Z,a1,a2,a3", comments="")
    assert path.read_text() == ref.getvalue()
    back = tables.read_table(path.read_text(), "t.csv", tables.pose_columns())
    if digits == 17:  # 17 digits read back to the same doubles
        np.testing.assert_array_equal(back, table)


def test_the_comment_line_and_an_open_file() -> None:
    out = io.StringIO()
    tables.write_csv(out, ["a", "b"], np.array([[1.0, 2.5], [3.0, -4e-20]]), comment="in mm")
    assert out.getvalue() == "# in mm\na,b\n1,2.5\n3,-4e-20\n"
    # hexapod's reader skips the comment line and reads the header as the columns' names.
    back = tables.read_table(out.getvalue(), "t.csv", {"b": ("b",), "a": ("a",)}, kinds={})
    np.testing.assert_array_equal(back[0], [2.5, 1.0])


def test_labels_and_shortest_numbers() -> None:
    out = io.StringIO()
    rows = [["X", -0.1, 1 / 3], ["Y", math.nan, math.nan]]
    tables.write_csv(out, ["axis", "lo", "hi"], rows, digits=None)
    assert out.getvalue() == "axis,lo,hi\nX,-0.1,0.3333333333333333\nY,nan,nan\n"


def test_progress_after_each_block(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(tables, "_CSV_BLOCK", 4)
    told: list[float] = []
    out = io.StringIO()
    tables.write_csv(out, tables.LENGTHS, np.ones((10, 6)), progress=told.append)
    assert told == [0.4, 0.8, 1.0]
    assert out.getvalue().count("\n") == 11
