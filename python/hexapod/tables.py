"""Tables of numbers read by column name: the CSV and JSON files that `hexapod`'s commands
read and write, and `trajectory.from_csv`; and `write_csv`, the one CSV writer of the
commands and the studies.

A CSV file has one row of numbers per line, comma-separated; lines starting with `#` and
blank lines are skipped. Its first line may be a header naming the columns. With a header,
columns are matched by name, case-insensitively, with the aliases users write (below), in any
order; columns the table does not need are ignored, but a header that lacks a needed column
is refused, naming it and the columns it did not recognise: a header is never read by
position. Without a header the rows must be exactly as wide as the table and are read in its
order. A JSON file holds a list of numbers (one row), a list of rows, rows as objects keyed
by column name (matched like a header), or an object holding one of those under the table's
key (`"q"`, `"l"`, ...).

Column names and their aliases:

- poses: `X`, `Y`, `Z` (also `x`, `y`, `z`), then the angles `a1`, `a2`, `a3`; for a machine
  whose `orientation` is a proper Euler sequence (three axes, the first repeated: the paper's
  `ZXZ`) also `phi`, `theta`, `psi`; for a Tait-Bryan sequence (three different axes, e.g.
  `xyz`, roll-pitch-yaw) the angle about x is also `roll` or `a`, about y `pitch` or `b`, about
  z `yaw` or `c` (LinuxCNC's A, B, C);
- strut lengths `l1` .. `l6`; motor voltages `v1` .. `v6`; time `t` (also `time`).
"""

from __future__ import annotations

import csv
import io
import json
import os
from collections.abc import Callable, Collection, Mapping, Sequence
from typing import Any, TextIO

import numpy as np
from numpy.typing import NDArray

from ._core import HexapodError

__all__ = [
    "COORDS",
    "LENGTHS",
    "LENGTH_UNITS",
    "TIME",
    "VOLTS",
    "TableError",
    "plain_columns",
    "pose_columns",
    "read_located",
    "read_table",
    "write_csv",
]

Array = NDArray[np.float64]

COORDS = ("X", "Y", "Z", "a1", "a2", "a3")
"""Column names of a pose: m, m, m, then the machine's three Euler angles in rad."""

LENGTHS = ("l1", "l2", "l3", "l4", "l5", "l6")
"""Column names of strut lengths, m."""

VOLTS = ("v1", "v2", "v3", "v4", "v5", "v6")
"""Column names of motor voltages, V."""

LENGTH_UNITS = {"m": 1.0, "mm": 1e-3, "in": 0.0254}
"""Metres per unit of the lengths a table may be in (a machine file's `units`, --units)."""

TIME = {"t": ("t", "time")}
"""The time column (s) of a table of samples."""

Columns = Mapping[str, Sequence[str]]
"""A table's columns: each canonical name with its aliases (lowercase), in the table's order."""


class TableError(HexapodError):
    """A table of numbers (CSV or JSON) that cannot be read as asked; the message names the
    file, the line or row and the column."""


_AXIS_NAMES = {"x": ("roll", "a"), "y": ("pitch", "b"), "z": ("yaw", "c")}


def pose_columns(orientation: str = "ZXZ") -> dict[str, tuple[str, ...]]:
    """The columns of a pose for a machine whose angles follow `orientation` (as
    `Machine.orientation` spells it): each of `COORDS` with the aliases a header may use
    for it (see the module's docstring)."""
    seq = orientation.lower()
    proper = len(seq) == 3 and seq[0] == seq[2]
    cols: dict[str, tuple[str, ...]] = {"X": ("x",), "Y": ("y",), "Z": ("z",)}
    for k, name in enumerate(COORDS[3:]):
        aliases: tuple[str, ...] = (name,)
        if proper:
            aliases += (("phi", "theta", "psi")[k],)
        elif len(seq) == 3 and len(set(seq)) == 3:
            aliases += _AXIS_NAMES[seq[k]]
        cols[name] = aliases
    return cols


def plain_columns(names: Sequence[str]) -> dict[str, tuple[str, ...]]:
    """Columns known by their own names only (`l1`..`l6`, `v1`..`v6`)."""
    return {n: (n.lower(),) for n in names}


KINDS: dict[str, Columns] = {
    "poses": pose_columns("ZXZ"),
    "strut lengths": plain_columns(LENGTHS),
    "voltages": plain_columns(VOLTS),
}
"""The other tables a file might hold by mistake (named in the error when it does)."""


def read_table(
    text: str,
    where: str,
    columns: Columns,
    *,
    json_key: str | None = None,
    as_json: bool = False,
    kinds: Mapping[str, Columns] | None = None,
) -> Array:
    """The rows of the table `columns` in `text` (CSV, or JSON if `as_json`), shape (N, C)
    in the order of `columns`. `where` names the file in errors; `json_key` is the key an
    object may hold the rows under; `kinds` the other tables to name when a header holds
    one of them instead (default: poses, strut lengths, voltages). Raises `TableError`."""
    return read_located(text, where, columns, json_key=json_key, as_json=as_json, kinds=kinds)[0]


def read_located(
    text: str,
    where: str,
    columns: Columns,
    *,
    json_key: str | None = None,
    as_json: bool = False,
    kinds: Mapping[str, Columns] | None = None,
) -> tuple[Array, list[str]]:
    """`read_table`, with where each row is in the file, for messages: "line 5" of a CSV
    (comments and the header counted), "row 3" of JSON."""
    kinds = KINDS if kinds is None else kinds
    text = text.removeprefix("\ufeff")  # a byte order mark, as some editors write
    if as_json:
        rows = _parse_json(text, where, columns, json_key)
        lines = [f"row {k + 1}" for k in range(rows.shape[0])]
    else:
        rows, numbers = _parse_csv(text, where, columns, kinds)
        lines = [f"line {k}" for k in numbers]
    width = len(columns)
    if rows.ndim != 2 or rows.shape[1] != width or rows.shape[0] == 0:
        raise TableError(f"{where}: expected rows of {width} numbers, got shape {rows.shape}")
    bad = np.argwhere(~np.isfinite(rows))
    if bad.size:
        r, c = (int(x) for x in bad[0])
        raise TableError(
            f"{where}: {lines[r]}: column {list(columns)[c]} is not finite ({rows[r, c]})"
        )
    return rows, lines


def match_header(
    cells: Sequence[str],
    where: str,
    columns: Columns,
    kinds: Mapping[str, Columns] | None = None,
    line: int | None = 1,
) -> list[int]:
    """The index in `cells` (a header) of each of `columns`, matched by name and alias,
    case-insensitively. Raises `TableError` for a column matched twice, and for a missing
    column, naming it, the columns not recognised and, if the header holds another kind of
    table (strut lengths where poses are wanted, say), that kind. `line` is the header's
    line in the file, for the messages (`None`: not a line of a file)."""
    kinds = KINDS if kinds is None else kinds
    where = where if line is None else f"{where}: line {line}"
    lowered = [c.strip().lower() for c in cells]
    pick: list[int] = []
    missing: list[str] = []
    used: set[int] = set()
    for name, aliases in columns.items():
        hits = [k for k, c in enumerate(lowered) if _is_name(c, name, aliases)]
        if len(hits) > 1:
            raise TableError(
                f"{where}: the header has column {name} twice "
                f"({', '.join(repr(cells[k]) for k in hits)})"
            )
        if hits:
            pick.append(hits[0])
            used.add(hits[0])
        else:
            missing.append(name)
    if not missing:
        return pick
    for what, other in kinds.items():
        if list(other) != list(columns) and not _missing(lowered, other):
            raise TableError(
                f"{where}: the header names the columns of {what} "
                f"({', '.join(other)}); expected {', '.join(columns)}"
            )
    unknown = [cells[k] for k in range(len(cells)) if k not in used]
    known = ", ".join(
        n + "".join(f" or {a}" for a in aliases if a != n.lower()) for n, aliases in columns.items()
    )
    raise TableError(
        f"{where}: the header has no column {missing[0]}"
        + (f" (not recognised: {', '.join(repr(u) for u in unknown)})" if unknown else "")
        + f"; expected the columns {known}, in any case and order"
    )


def _is_name(cell: str, name: str, aliases: Collection[str]) -> bool:
    """Whether `cell` (stripped, lower case) names the column `name`."""
    return cell == name.lower() or cell in aliases


def _missing(lowered: Sequence[str], columns: Columns) -> list[str]:
    return [n for n, a in columns.items() if not any(_is_name(c, n, a) for c in lowered)]


def _names_a_column(cells: Sequence[str], tables: Sequence[Columns]) -> bool:
    lowered = [c.strip().lower() for c in cells]
    return any(len(_missing(lowered, t)) < len(t) for t in tables)


def _parse_csv(
    text: str, where: str, columns: Columns, kinds: Mapping[str, Columns]
) -> tuple[Array, list[int]]:
    """The rows, and the line (from 1) each is on."""
    width = len(columns)
    names = list(columns)
    rows: list[list[float]] = []
    numbers: list[int] = []
    pick: list[int] | None = None
    header: list[str] = []
    reader = csv.reader(io.StringIO(text))
    start = 1  # the line the next record starts on: a quoted cell may span lines
    while True:
        try:
            line = next(reader)
        except StopIteration:
            break
        except csv.Error as e:
            raise TableError(f"{where}: line {start}: not readable as CSV ({e})") from None
        k, start = start, reader.line_num + 1
        cells = [c.strip() for c in line]
        if not any(cells) or cells[0].startswith("#"):
            continue
        at = f"{where}: line {k}"
        # With a header only its columns are read: others (an index, notes, a trailing
        # comma's empty cell) are ignored, unless the row is too short for them.
        wanted = cells if pick is None else [cells[i] for i in pick if i < len(cells)]
        values = [_number(cell) for cell in wanted]
        bad = [c for c, v in enumerate(values) if v is None]
        probe = cells if pick is None or len(cells) < len(header) else wanted
        if (bad or len(wanted) < width) and any(_spaced_numbers(c) for c in probe):
            raise TableError(
                f"{at}: numbers separated by spaces, tabs or semicolons; the file must be "
                "comma-separated (CSV)"
            )
        if pick is not None and len(wanted) < width:
            raise TableError(f"{at}: {len(cells)} cells, fewer than the header's columns")
        # A header: the first row with a cell not a number, if none of its cells is a number
        # or one of them names a column (a header may have a column labelled 0 or 2024).
        if (
            bad
            and pick is None
            and not rows
            and (
                all(v is None for v in values) or _names_a_column(cells, [columns, *kinds.values()])
            )
        ):
            if len(cells) == 1 and any(sep in cells[0] for sep in (";", "\t", " ")):
                raise TableError(
                    f"{at}: a header separated by spaces, tabs or semicolons; the file must be "
                    "comma-separated (CSV)"
                )
            pick = match_header(cells, where, columns, kinds, line=k)
            header = cells
            continue
        if bad:
            c = bad[0]
            if pick is None:
                column = names[c] if c < width else str(c + 1)
            else:
                above = header[pick[c]]
                column = (
                    names[c] if above.lower() == names[c].lower() else f"{names[c]} ({above!r})"
                )
            what = "is empty" if wanted[c] == "" else f"is not a number ({wanted[c]!r})"
            raise TableError(f"{at}: column {column} {what}")
        if len(wanted) != width:
            raise TableError(
                f"{at}: expected {width} numbers, got {len(wanted)}"
                + ("" if pick is not None else " (a file without a header is read by position)")
            )
        rows.append([v for v in values if v is not None])
        numbers.append(k)
    table = np.array(rows, dtype=np.float64).reshape(-1, width) if rows else np.zeros((0, width))
    return table, numbers


def _number(cell: str) -> float | None:
    try:
        return float(cell)
    except ValueError:
        return None


def _spaced_numbers(cell: str) -> bool:
    parts = cell.replace(";", " ").split()
    if len(parts) < 2:
        return False
    try:
        [float(p) for p in parts]
    except ValueError:
        return False
    return True


def _parse_json(text: str, where: str, columns: Columns, key: str | None) -> Array:
    try:
        data = json.loads(text)
    except json.JSONDecodeError as e:
        raise TableError(f"{where}: not valid JSON: {e}") from None
    names = list(columns)
    if isinstance(data, dict) and not (key is not None and key in data):
        data = [data]  # one row as an object
    elif isinstance(data, dict):
        data = data[key]
    if isinstance(data, list) and data and all(isinstance(r, dict) for r in data):
        out = []
        for n, r in enumerate(data):
            keys = list(r)
            try:
                pick = match_header(keys, f"{where}: row {n + 1}", columns, line=None)
            except TableError as e:
                message = str(e).replace(f"row {n + 1}: the header", f"row {n + 1}: the object")
                if key is not None and n == 0 and len(data) == 1:
                    message += f" (or an object with the key {key!r} holding the rows)"
                raise TableError(message) from None
            out.append([r[keys[i]] for i in pick])
        data = out
    if _has_bools(data):
        raise TableError(f"{where}: expected numbers, not true/false")
    try:
        rows = np.array(data, dtype=np.float64)
    except (TypeError, ValueError):
        raise TableError(f"{where}: expected numbers, in rows of {len(names)}") from None
    return rows.reshape(1, -1) if rows.ndim == 1 else rows


def _has_bools(data: Any) -> bool:
    if isinstance(data, bool):
        return True
    if isinstance(data, list):
        return any(_has_bools(x) for x in data)
    return False


_CSV_BLOCK = 5000
"""CSV rows `write_csv` writes between two progress reports."""


def write_csv(
    target: str | os.PathLike[str] | TextIO,
    columns: Sequence[str],
    rows: Any,
    *,
    digits: int | None = 15,
    comment: str | None = None,
    progress: Callable[[float], object] | None = None,
) -> None:
    """Write `rows` (an N by len(columns) array, or rows of numbers and strings) as CSV to
    `target`, a path or an open text file: a first line `# comment` if given (the readers
    here and numpy's skip it), the header `columns`, then a line per row, each number with
    `digits` significant digits (`%.{digits}g`) or, for None, as Python prints it (the
    shortest text that reads back to it), each string as it is. `progress` is told the
    fraction of the rows written after each block of `_CSV_BLOCK` rows."""
    if isinstance(target, (str, os.PathLike)):
        with open(target, "w") as f:
            _write_csv(f, columns, rows, digits, comment, progress)
    else:
        _write_csv(target, columns, rows, digits, comment, progress)


def _write_csv(
    f: TextIO,
    columns: Sequence[str],
    rows: Any,
    digits: int | None,
    comment: str | None,
    progress: Callable[[float], object] | None,
) -> None:
    if comment is not None:
        f.write(f"# {comment}\n")
    f.write(",".join(columns) + "\n")
    # A table of numbers a row at a time (one % per row, as numpy's savetxt), else a cell at
    # a time.
    by_row = digits is not None and isinstance(rows, np.ndarray) and rows.dtype.kind in "biuf"
    line = ",".join([f"%.{digits}g"] * len(columns)) + "\n"
    for start in range(0, len(rows), _CSV_BLOCK):
        block = rows[start : start + _CSV_BLOCK]
        if by_row:
            f.write("".join(line % tuple(row) for row in block))
        else:
            f.write("".join(",".join(_cell(v, digits) for v in row) + "\n" for row in block))
        if progress is not None:
            progress(min(start + _CSV_BLOCK, len(rows)) / len(rows))


def _cell(value: Any, digits: int | None) -> str:
    if isinstance(value, str):
        return value
    return str(float(value)) if digits is None else f"%.{digits}g" % value
