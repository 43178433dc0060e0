"""What the commands share besides their arguments: exit statuses, messages on stderr (errors,
warnings, the progress bar), reading machines and tables of numbers, writing results, and
the words for a pose outside the workspace.

Numbers come from the arguments (`--pose`, `--lengths`) or from a file (`--input`): CSV with
six numbers a row (a header line is skipped) or JSON (a list of six numbers, a list of such
lists, or an object holding one under the command's key). Results go to stdout as a text
table, or as CSV (`--csv`) or JSON (`--json`); `--out FILE` writes them to a file instead,
as CSV or JSON by its suffix. Rows and struts are numbered from 1 in messages.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import math
import re
import sys
import time
import warnings
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path

import numpy as np

from .. import tables
from .._core import (
    EXAMPLES,
    HexapodError,
    Machine,
    MachineFileError,
    MachineWarning,
    MissingTableError,
    StrutOutOfRangeError,
)
from ._args import Array, Units

EXIT_OK = 0
EXIT_FAILED = 1
EXIT_USAGE = 2
EXIT_INTERRUPTED = 130
"""Exit status after Ctrl-C (128 + SIGINT), as shells give it."""

COORDS, LENGTHS, VOLTS = tables.COORDS, tables.LENGTHS, tables.VOLTS

PLOT_HINT = (
    "matplotlib is not installed, so {png} was not drawn (the numbers are written): "
    'pip install matplotlib, or the "plot" extra: pip install "hexapod[plot]" (".[plot]" '
    "in a clone)"
)


class UsageError(Exception):
    """Bad usage or a bad input file: `main` says it and exits 2."""


def error(message: str) -> None:
    """Print `message` to stderr as the command's error."""
    print(f"hexapod: {message}", file=sys.stderr)


def one_based(message: str) -> str:
    """A core message with its row and strut numbers counted from 1, as the command line
    counts them (Python's errors count from 0, as arrays do)."""
    return re.sub(r"\b(row|strut) (\d+)\b", lambda m: f"{m[1]} {int(m[2]) + 1}", message)


@contextlib.contextmanager
def machine_warnings(prefix: str = "", before: Callable[[], None] | None = None) -> Iterator[None]:
    """Within it, the `MachineWarning`s raised (a machine file's numbers in the wrong unit,
    the user's --ball-radius 15, ...) are printed as the command line's warnings, `prefix`
    first, once the block is done (after `before()`, which closes a progress bar); other
    warnings are shown as Python shows them."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", MachineWarning)
        yield
    for w in caught:
        if before is not None:
            before()
        if issubclass(w.category, MachineWarning):
            error(f"warning: {prefix}{w.message}")
        else:
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)


class Progress:
    """A progress bar on stderr for a long run: drawn only when stderr is a terminal and
    the run has taken more than `after` seconds, so pipes, files and CI stay quiet. Call
    it with the fraction done; `close()` ends the line."""

    def __init__(self, label: str, after: float = 1.0) -> None:
        self.label = label
        self.after = after
        self.start = time.monotonic()
        self.drawn = False
        self.tty = sys.stderr.isatty()

    def __call__(self, fraction: float) -> None:
        if not self.tty or time.monotonic() - self.start < self.after:
            return
        width = 30
        done = round(max(0.0, min(1.0, fraction)) * width)
        bar = "#" * done + "-" * (width - done)
        print(f"\r{self.label} [{bar}] {fraction * 100:5.1f} %", end="", file=sys.stderr)
        self.drawn = True

    def close(self) -> None:
        if self.drawn:
            print(file=sys.stderr)


# --- reading ------------------------------------------------------------------------------


def load_machine(path: Path | None, flag: str = "--machine") -> Machine:
    """The machine `path` names: a file (TOML, or JSON by its suffix), an example that ships
    with hexapod by name (`hexapod.EXAMPLES`: "ingersoll", "desk", ...) when no such file
    exists, or, for None, the paper's machine. Its `MachineWarning`s are printed to stderr
    as warnings."""
    if path is None:
        return Machine.ingersoll()
    where = f"{flag} {path}" if flag else str(path)
    try:
        with machine_warnings(f"{where}: "):
            if not path.exists() and str(path) in EXAMPLES:
                m = Machine.example(str(path))
            elif path.suffix.lower() == ".json":
                m = Machine.from_dict(json.loads(path.read_text()))
            else:
                m = Machine.from_toml(path)
    except MachineFileError as e:
        field = "" if e.field in str(e) else f" (field {e.field})"
        raise UsageError(f"{where}: {e}{field}") from None
    except json.JSONDecodeError as e:
        raise UsageError(f"{where}: not valid JSON: {e}") from None
    except UnicodeDecodeError:
        raise UsageError(f"{where}: not a text file (not UTF-8)") from None
    except FileNotFoundError:
        names = ", ".join(EXAMPLES)
        raise UsageError(f"{where}: no such file, nor an example machine ({names})") from None
    except OSError as e:
        raise UsageError(f"{where}: cannot read it: {e.strerror or e}") from None
    return m


def machine_and_units(args: argparse.Namespace) -> tuple[Machine, Units]:
    """The machine of --machine (`load_machine`) and the units of --units and --degrees
    (default: the machine file's)."""
    m = load_machine(args.machine)
    return m, Units(args, m)


def pose_or_home(
    units: Units, values: Sequence[float] | None, m: Machine, flag: str = "--pose"
) -> Array:
    """The pose `flag` gives (`read_poses`), SI, or without it the machine's home."""
    if values is None:
        return np.asarray(m.home, dtype=np.float64)
    q: Array = read_poses(units, values, None, flag, m)[0]
    return q


def read_poses(
    units: Units,
    values: Sequence[float] | None,
    path: Path | None,
    flag: str,
    m: Machine,
) -> Array:
    """Poses from `values` or the file `path` (see `read_rows`), in `units`, as SI rows;
    angles beyond half a turn in radians are warned about."""
    q = read_rows(values, path, "q", flag, tables.pose_columns(m.orientation), units)
    where = "" if path is None else f"{path}: "
    if not units.degrees:
        warn = radians_warning(q, where)
        if warn:
            error(warn)
    si = units.pose_in(q)
    warn = positions_warning(m, si, units, where)
    if warn:
        error(warn)
    return si


def radians_warning(q: Array, where: str = "") -> str | None:
    """A warning for the first angle of the poses q (N, 6), given in radians, beyond half
    a turn: probably degrees meant (`--pose 0 0 0.5 0 0 6` for 6 degrees is 344 degrees)."""
    big = np.argwhere(np.abs(q[:, 3:]) > math.pi)
    if not big.size:
        return None
    r, c = (int(x) for x in big[0])
    a = float(q[r, 3 + c])
    row = f"row {r + 1}: " if q.shape[0] > 1 else ""
    more = f" (and {len(big) - 1} more)" if len(big) > 1 else ""
    return (
        f"warning: {where}{row}{COORDS[3 + c]} = {a:g} rad is {math.degrees(a):.0f} degrees, "
        f"beyond half a turn{more}: angles are radians unless --degrees is given ({a:g} "
        f"degrees would be {math.radians(a):.4g} rad)"
    )


def positions_warning(m: Machine, q: Array, units: Units, where: str = "") -> str | None:
    """A warning when the positions of the poses q (N, 6, SI) lie more than ten times the
    machine's size from its base: lengths in another unit than `units`, probably."""
    base = np.asarray(m.base_points)
    size = max(float(np.ptp(base, axis=0).max()), m.stroke[1])
    far = float(np.linalg.norm(q[:, :3] - base.mean(axis=0), axis=1).max())
    if far <= 10.0 * size:
        return None
    hints = [
        f"in {u} (--units {u}), that is {far * tables.LENGTH_UNITS[u] / units.scale:.3g} m"
        for u in tables.LENGTH_UNITS
        if u != units.length and far * tables.LENGTH_UNITS[u] / units.scale <= 10.0 * size
    ]
    return (
        f"warning: {where}a position is {far:.4g} m from the base of a machine {size:.3g} m "
        f"across: are the positions in {units.length}?"
        + (f" If they are {hints[0]}" if hints else "")
    )


def read_rows(
    values: Sequence[float] | None,
    path: Path | None,
    key: str,
    flag: str,
    columns: tables.Columns,
    units: Units | None = None,
) -> Array:
    """Rows of six numbers from `values` (one row) or from the file `path`, shape (N, 6),
    in the order of `columns`. A file may also be another command's output: a CSV whose
    header names the columns (by name or alias, in any case and order; its other columns
    are ignored), or JSON rows (objects) with those keys (`hexapod.tables`)."""
    if (values is None) == (path is None):
        raise UsageError(f"give either {flag} with six numbers or --input FILE")
    if values is not None:
        return np.array([values], dtype=np.float64)
    assert path is not None
    try:
        text = path.read_text(encoding="utf-8-sig")
    except UnicodeDecodeError:
        raise UsageError(f"{path}: not a text file (not UTF-8)") from None
    except OSError as e:
        raise UsageError(f"{path}: cannot read it: {e.strerror or e}") from None
    if units is not None:
        # A file another command wrote in other units says so (emit): read it in those.
        said = re.search(r"^# (lengths in \w+, angles in \w+)$", text, re.M)
        if said and said.group(1) != units.note():
            raise UsageError(
                f"{path}: the file says '{said.group(1)}', and this command reads "
                f"{units.note()}: give the same --units and --degrees"
            )
    try:
        return tables.read_table(
            text, str(path), columns, json_key=key, as_json=path.suffix.lower() == ".json"
        )
    except tables.TableError as e:
        raise UsageError(str(e)) from None


# --- writing ------------------------------------------------------------------------------


def emit(
    args: argparse.Namespace,
    columns: Sequence[str],
    table: Array,
    formats: Sequence[str] | None = None,
    summary: str | None = None,
    units: Units | None = None,
    status: str | None = None,
) -> None:
    """Write `table` (rows by columns) as text, CSV or JSON, to stdout or `--out` (whose
    suffix, .csv or .json, picks the format when neither --csv nor --json is given). A CSV
    or text table in other `units` than SI says so in a first `#` line, and one that is not
    a whole result (`status`, e.g. an interrupted run's) in a last `#` line: hexapod's
    readers and numpy's skip them."""
    out = io.StringIO()
    suffix = args.out.suffix.lower() if args.out is not None else ""
    as_json = getattr(args, "json", False) or (suffix == ".json" and not args.csv)
    as_csv = getattr(args, "csv", False) or (suffix == ".csv" and not as_json)
    if as_json:
        rows = [
            {
                c: (bool(v) if c in ("converged", "branch_ok") else _plain(v))
                for c, v in zip(columns, row, strict=True)
            }
            for row in table
        ]
        json.dump(rows, out, indent=2)
        out.write("\n")
    else:
        if units is not None and not units.si:
            out.write(f"# {units.note()}\n")
        if as_csv:
            tables.write_csv(out, columns, table, digits=17)
        else:
            fmts = formats or ["{:>14.9f}"] * len(columns)
            out.write(" ".join(f"{c:>14}" for c in columns) + "\n")
            for row in table:
                out.write(" ".join(f.format(v) for f, v in zip(fmts, row, strict=True)) + "\n")
            if summary:
                out.write(summary + "\n")
        if status:
            out.write(f"# {status}\n")
    if args.out is not None:
        try:
            args.out.write_text(out.getvalue())
        except OSError as e:
            raise UsageError(f"--out {args.out}: cannot write it: {e.strerror or e}") from None
        print(f"wrote {args.out}")
    else:
        sys.stdout.write(out.getvalue())


def _plain(v: float) -> float | int | bool:
    return int(v) if float(v).is_integer() and abs(v) < 2**53 else float(v)


@contextlib.contextmanager
def writing_to(out: Path) -> Iterator[None]:
    """Within it, a file that cannot be written below `out` is a `UsageError` naming --out."""
    try:
        yield
    except OSError as e:
        raise UsageError(f"--out {out}: cannot write there: {e.strerror or e}") from None


def out_dir(path: Path) -> Path:
    """`path` made as a directory (with its parents), or a `UsageError` naming --out."""
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise UsageError(f"--out {path}: cannot create the directory: {e.strerror or e}") from None
    return path


# --- failures in words --------------------------------------------------------------------

FLAGS = {"dt": "--dt", "t_end": "--t-end", "record_every": "--record-every"}
"""The command line's flags of the Python arguments an error may name."""


def failed(e: HexapodError, units: Units | None = None) -> int:
    """Exit status of a HexapodError: 1 for a computation that did not succeed, 2 for a bad
    argument (the base class) or input. An argument the error names is given as the
    command line's flag (`--dt`, not `dt`); a strut outside the stroke in `units`."""
    argument = getattr(e, "argument", None)
    argument = argument if isinstance(argument, str) else ""
    flag = FLAGS.get(argument)
    if flag is not None and str(e).startswith(f"{argument}:"):
        error(f"{flag}{one_based(str(e))[len(argument) :]}")
    elif isinstance(e, StrutOutOfRangeError):
        row = "" if e.row is None else f"row {e.row + 1}: "
        error(row + outside_stroke(e.strut, e.length, e.min, e.max, units))
    else:
        error(one_based(str(e)))
    if type(e) is HexapodError or isinstance(e, (MachineFileError, MissingTableError)):
        return EXIT_USAGE  # a bad argument, or a machine file without what the command needs
    return EXIT_FAILED


def outside_stroke(
    strut: int, length: float, lo: float, hi: float, units: Units | None = None
) -> str:
    """The command line's words for strut `strut` (0-based) outside the stroke, the lengths
    (m) said in `units` (default m)."""
    s, u = (1.0, "m") if units is None else (units.scale, units.length)
    return (
        f"strut {strut + 1} would be {length / s:.6g} {u} long, outside the stroke "
        f"[{lo / s:g}, {hi / s:g}] {u}"
    )


def explain(m: Machine, q: Array, units: Units | None = None) -> str | None:
    """Why pose q is outside the workspace, in words (lengths in `units`, default m), or
    None if it is inside. At home a singular angle convention is the machine file's choice,
    and the words say what to choose instead; at another pose they say which angle is
    singular."""
    r = m.workspace_report(q)
    reason = r.reason
    if reason is None:
        return None
    strut = "" if r.strut is None else f" (strut {r.strut + 1})"
    if reason == "stroke":
        lo, hi = m.stroke
        k = int(np.argmin(np.minimum(r.lengths - lo, hi - r.lengths)))
        return "stroke: " + outside_stroke(k, float(r.lengths[k]), lo, hi, units)
    if reason == "spherical_cone":
        return f"spherical cone: a spherical joint{strut} turns past [limits] spherical_cone"
    if reason == "u_joint":
        return f"U joint: a U joint{strut} turns past its [limits] range"
    if reason == "conditioning":
        return (
            f"conditioning: cond(J1^-1) = {r.cond_j1inv:.3g}, past the limit (near a "
            "singular configuration, where the struts cannot hold the platform)"
        )
    seq = m.orientation
    text = (
        f"formulation: the pose is on the singular set of its {seq!r} angles (|det T| < 1e-6), "
        "where three angles cannot follow every rotation"
    )
    proper = seq[0] == seq[2]  # a proper Euler sequence: singular at a middle angle of 0, pi
    text += (
        f"; {seq!r} is singular wherever its middle angle a2 is {'0 or pi' if proper else '+-pi/2'}"
    )
    if np.array_equal(np.asarray(q), np.asarray(m.home)):
        text += (
            ", and home has a2 = "
            f"{float(q[4]):.6g}: choose another orientation in the machine file"
            + (', e.g. orientation = "xyz" (roll, pitch, yaw)' if proper else "")
        )
    else:
        text += f" (here a2 = {float(q[4]):.6g})"
    return text
