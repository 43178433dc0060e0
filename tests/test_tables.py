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


ROW = "0,0.3,0,0,-1.5,0"


@pytest.mark.parametrize(
    "text",
    [
        f",X,Y,Z,a1,a2,a3\n0,{ROW}\n1,{ROW}\n",  # pandas' index column
        f"X,Y,Z,a1,a2,a3,\n{ROW},\n{ROW},\n",  # a trailing comma
        f"X,Y,Z,a1,a2,a3,note\n{ROW},hello\n{ROW},\n",  # a column of notes
        "a3,a2,a1,Z,Y,X\n0,-1.5,0,0,0.3,0\n",  # any order
        f"X,Y,Z,a1,a2,a3,2024\n{ROW},5\n",  # a column labelled with a number
        f"0,X,Y,Z,a1,a2,a3\n7,{ROW}\n",  # pandas' integer column label
    ],
)
def test_a_header_reads_its_columns_and_ignores_the_others(text: str) -> None:
    rows = tables.read_table(text, "m.csv", tables.pose_columns())
    assert rows.shape[1] == 6 and np.all(rows[:, 1] == 0.3) and np.all(rows[:, 4] == -1.5)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (
            f"X,Y,Z,a1,a2,a3\n{ROW}\n0,0.3,0,oops,-1.5,0\n",
            "line 3: column a1 is not a number ('oops')",
        ),
        ("X,Y,Z,a1,a2,a3\n0,,0,0,-1.5,0\n", "line 2: column Y is empty"),
        ("x,y,z,phi,theta,psi\n0,0.3,0,0,,0\n", "line 2: column a2 ('theta') is empty"),
        ("0,,0.3,0,0,-1.5\n", "line 1: column Y is empty"),  # read by position
        (f"{ROW},\n", "line 1: column 7 is empty"),  # past the table, without a header
        (f"{ROW}\nX,Y,Z,a1,a2,a3\n", "line 2: column X is not a number ('X')"),
        ("X,Y,Z,a1,a2,a3\n0,0.3,0\n", "line 2: 3 cells, fewer than the header's columns"),
        ("X,Y,Z,a1,a2,a3\n0 0.3 0 0 -1.5 0\n", "line 2: numbers separated by spaces"),
        ("X,Y,Z,a1,a2,a3\n0,0.3,0,0,nan,0\n", "line 2: column a2 is not finite"),
        # A column the header does not need is not read, even when it holds spaced numbers.
        ("X,Y,Z,a1,a2,a3,n\n0,0.3,0,0,-1.5,,1 2\n", "line 2: column a3 is empty"),
        # Lines, not records: a quoted note over three lines moves the next row to line 5.
        (
            'X,Y,Z,a1,a2,a3,note\n0,0.3,0,0,-1.5,0,"a\nb\nc"\n0,0.3,oops,0,-1.5,0,n\n',
            "line 5: column Z is not a number ('oops')",
        ),
        # The header's own line, after a comment as `write_csv` writes it.
        ("# poses\nX,Y,Z,a1,Q,a3\n", "line 2: the header has no column a2"),
        ("# poses\nl1,l2,l3,l4,l5,l6\n", "line 2: the header names the columns of strut"),
        # A first row holding numbers is a row, not a header, whatever else it holds.
        ("0,,oops,0,-1.5,0\n", "line 1: column Y is empty"),
        ("0,oops,0,0,-1.5,0\n", "line 1: column Y is not a number ('oops')"),
        ('X,Y,Z,a1,a2,a3\n"' + "9" * 200_000 + "\n", "line 2: not readable as CSV"),
    ],
)
def test_a_bad_cell_is_named_by_line_and_column(text: str, message: str) -> None:
    with pytest.raises(tables.TableError) as e:
        tables.read_table(text, "m.csv", tables.pose_columns())
    assert str(e.value).startswith(f"m.csv: {message}"), str(e.value)


def test_a_byte_order_mark_is_not_part_of_the_first_column() -> None:
    for text in (f"\ufeffX,Y,Z,a1,a2,a3\n{ROW}\n", f"\ufeff{ROW}\n"):
        rows = tables.read_table(text, "m.csv", tables.pose_columns())
        assert rows.shape == (1, 6) and rows[0, 4] == -1.5
    rows = tables.read_table(
        "\ufeff[[0, 0.3, 0, 0, -1.5, 0]]", "m.json", tables.pose_columns(), as_json=True
    )
    assert rows.shape == (1, 6)


def test_a_json_header_error_names_its_row_not_a_line() -> None:
    text = '[{"X": 0, "Y": 0.3, "Z": 0, "a1": 0, "Q": -1.5, "a3": 0}]'
    with pytest.raises(tables.TableError) as e:
        tables.read_table(text, "m.json", tables.pose_columns(), as_json=True)
    assert str(e.value).startswith("m.json: row 1: the object has no column a2"), str(e.value)
