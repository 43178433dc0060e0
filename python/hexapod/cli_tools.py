"""The tool subcommands of `hexapod`: `ik`, `fk`, `machine show|validate|convert`,
`simulate`, `workspace` and `draw` (the studies are in `hexapod.cli`).

Numbers come from the arguments (`--pose`, `--lengths`) or from a file (`--input`): CSV with
six numbers a row (a header line is skipped) or JSON (a list of six numbers, a list of such
lists, or an object holding one under the command's key). Results go to stdout as a text
table, or as CSV (`--csv`) or JSON (`--json`); `--out FILE` writes them to a file instead,
as CSV or JSON by its suffix. Rows and struts are numbered from 1 in messages.

Exit status: 0 success, 1 a computation that did not succeed (not converged, out of the
stroke, singular, a simulation that stopped) with the reason on stderr, 2 bad usage or a bad
input file (the message names the file, row, field or argument).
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
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from . import tables, trajectory
from ._core import (
    EXAMPLES,
    HexapodError,
    Machine,
    MachineFileError,
    MachineWarning,
    MissingTableError,
    StrutOutOfRangeError,
)
from .studies import plotting_available

__all__ = ["add_commands"]

EXIT_OK = 0
EXIT_FAILED = 1
EXIT_USAGE = 2

Array = NDArray[np.float64]

COORDS, LENGTHS, VOLTS = tables.COORDS, tables.LENGTHS, tables.VOLTS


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


class UsageError(Exception):
    """Bad usage or a bad input file: exit status 2."""


def error(message: str) -> None:
    """Print `message` to stderr as the command's error."""
    print(f"hexapod: {message}", file=sys.stderr)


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


class Units:
    """The command line's units of lengths and angles: `--units` (default: the machine
    file's `units`, else m) and `--degrees` (default: radians). Poses, strut lengths and
    every other length a command reads or writes are in them; the library is SI."""

    def __init__(self, args: argparse.Namespace, m: Machine) -> None:
        self.length: str = getattr(args, "units", None) or m.units or "m"
        self.degrees: bool = bool(getattr(args, "degrees", False))
        self.scale = tables.LENGTH_UNITS[self.length]
        self.angle = math.pi / 180.0 if self.degrees else 1.0

    @property
    def si(self) -> bool:
        return self.length == "m" and not self.degrees

    def pose_in(self, q: Array) -> Array:
        """Poses (or their rates), (N, 6), from these units to SI."""
        out = np.array(q, dtype=np.float64, copy=True)
        out[..., :3] *= self.scale
        out[..., 3:] *= self.angle
        return out

    def pose_out(self, q: Array) -> Array:
        out = np.array(q, dtype=np.float64, copy=True)
        out[..., :3] /= self.scale
        out[..., 3:] /= self.angle
        return out

    def length_in(self, x: Any) -> Any:
        return None if x is None else np.asarray(x, dtype=np.float64) * self.scale

    def length_out(self, x: Any) -> Any:
        return np.asarray(x, dtype=np.float64) / self.scale

    def radius(self, given: float | None) -> float:
        """The circle's radius in m: `--radius` in these units, or the paper's 0.40 m."""
        return 0.40 if given is None else float(given) * self.scale

    def note(self) -> str:
        """The units in words, for summaries: "lengths in mm, angles in degrees"."""
        return f"lengths in {self.length}, angles in {'degrees' if self.degrees else 'rad'}"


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


def read_poses(
    args: argparse.Namespace,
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
        text = path.read_text()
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
            out.write(",".join(columns) + "\n")
            for row in table:
                out.write(",".join(f"{v:.17g}" for v in row) + "\n")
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


def one_based(message: str) -> str:
    """A core message with its row and strut numbers counted from 1, as the command line
    counts them (Python's errors count from 0, as arrays do)."""
    return re.sub(r"\b(row|strut) (\d+)\b", lambda m: f"{m[1]} {int(m[2]) + 1}", message)


def _plain(v: float) -> float | int | bool:
    return int(v) if float(v).is_integer() and abs(v) < 2**53 else float(v)


def _outside_stroke(
    strut: int, length: float, lo: float, hi: float, units: Units | None = None
) -> str:
    """The command line's words for strut `strut` (0-based) outside the stroke, the lengths
    (m) said in `units` (default m)."""
    s, u = (1.0, "m") if units is None else (units.scale, units.length)
    return (
        f"strut {strut + 1} would be {length / s:.6g} {u} long, outside the stroke "
        f"[{lo / s:g}, {hi / s:g}] {u}"
    )


FLAGS = {"dt": "--dt", "t_end": "--t-end", "record_every": "--record-every"}
"""The command line's flags of the Python arguments an error may name."""


def _failed(e: HexapodError, units: Units | None = None) -> int:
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
        error(row + _outside_stroke(e.strut, e.length, e.min, e.max, units))
    else:
        error(one_based(str(e)))
    if type(e) is HexapodError or isinstance(e, (MachineFileError, MissingTableError)):
        return EXIT_USAGE  # a bad argument, or a machine file without what the command needs
    return EXIT_FAILED


# --- ik, fk -------------------------------------------------------------------------------


def _ik(args: argparse.Namespace) -> int:
    m = load_machine(args.machine)
    units = Units(args, m)
    q = read_poses(args, units, args.pose, args.input, "--pose", m)
    try:
        l = m.ik(q, check_limits=not args.no_limits)
    except HexapodError as e:
        return _failed(e, units)
    emit(args, list(LENGTHS), units.length_out(l), units=units)
    # The lengths of a pose the machine cannot take are no answer: say why (every limit of
    # the workspace, not the stroke alone), and with --strict fail.
    outside = np.flatnonzero(~np.atleast_1d(m.in_workspace(q)))
    for k in outside[:10]:
        row = f"row {k + 1}: " if q.shape[0] > 1 else ""
        why = explain(m, q[k], units)
        error(f"{'' if args.strict else 'warning: '}{row}outside the workspace: {why}")
    if outside.size > 10:
        error(f"... and {outside.size - 10} more rows outside the workspace")
    if outside.size and args.strict:
        return EXIT_FAILED
    return EXIT_OK


def _fk(args: argparse.Namespace) -> int:
    m = load_machine(args.machine)
    units = Units(args, m)
    l = units.length_in(
        read_rows(args.lengths, args.input, "l", "--lengths", tables.plain_columns(LENGTHS), units)
    )
    if args.guess is None:
        guess = np.asarray(m.home, dtype=np.float64)
    else:
        guess = read_poses(args, units, args.guess, None, "--guess", m)[0]
    tol = 1e-10 if args.tol is None else args.tol * units.scale  # m
    try:
        r = m.fk(
            l,
            guess=np.tile(guess, (l.shape[0], 1)),
            tol=tol,
            max_iter=args.max_iter,
            method=args.method,
            check_limits=not args.no_limits,
            branch="any" if args.any_branch else "home",
        )
    except HexapodError as e:
        return _failed(e, units)
    converged = np.asarray(r.converged, bool)
    branch_ok = np.asarray(r.branch_ok, bool)
    table = np.column_stack(
        [
            units.pose_out(np.asarray(r.q)),
            converged.astype(float),
            np.asarray(r.iterations, float),
            units.length_out(np.asarray(r.residual)),
            branch_ok.astype(float),
        ]
    )
    formats = ["{:>14.9f}"] * 6 + ["{:>14.0f}", "{:>14.0f}", "{:>14.2e}", "{:>14.0f}"]
    columns = [*COORDS, "converged", "iterations", "residual", "branch_ok"]
    emit(args, columns, table, formats, units=units)
    n = l.shape[0]
    fits = np.asarray(r.residual) < tol
    mirror = np.flatnonzero(~converged & fits & ~branch_ok)
    failed = np.flatnonzero(~converged & ~(fits & ~branch_ok))

    def which(rows: NDArray[np.intp]) -> str:
        listed = ", ".join(str(k + 1) for k in rows[:10]) + (", ..." if rows.size > 10 else "")
        return "" if n == 1 else f" of {rows.size} of {n} rows (rows {listed})"

    if mirror.size:
        k = int(mirror[0])
        pose = ", ".join(f"{x:.6g}" for x in units.pose_out(np.asarray(r.q))[k])
        error(
            f"fk: the lengths{which(mirror)} fit a pose in another assembly mode than home's "
            "(the platform on the other side of the base, or mirrored: det J1^-1 of the other "
            f"sign): {'' if n == 1 else f'row {k + 1}: '}{pose} ({' '.join(COORDS)}); give a "
            "--guess on home's side (default: home), or --any-branch to accept it"
        )
    if failed.size:
        error(
            f"fk did not converge{which(failed).replace(' of ', ' for ', 1)}; "
            "try --guess nearer the pose or --method damped"
        )
    return EXIT_FAILED if mirror.size or failed.size else EXIT_OK


# --- machine show | validate | convert ----------------------------------------------------


def explain(m: Machine, q: Array, units: Units | None = None) -> str | None:
    """Why pose q is outside the workspace, in words (lengths in `units`, default m), or
    None if it is inside. At home a singular angle convention is the machine file's choice,
    and the words say what to choose instead; at another pose they say which angle is
    singular."""
    r = m.workspace_report(q)
    reason = r["reason"]
    if reason is None:
        return None
    strut = "" if r["strut"] is None else f" (strut {r['strut'] + 1})"
    if reason == "stroke":
        lo, hi = m.stroke
        k = int(np.argmin(np.minimum(r["lengths"] - lo, hi - r["lengths"])))
        return "stroke: " + _outside_stroke(k, float(r["lengths"][k]), lo, hi, units)
    if reason == "spherical_cone":
        return f"spherical cone: a spherical joint{strut} turns past [limits] spherical_cone"
    if reason == "u_joint":
        return f"U joint: a U joint{strut} turns past its [limits] range"
    if reason == "conditioning":
        return (
            f"conditioning: cond(J1^-1) = {r['cond_j1inv']:.3g}, past the limit (near a "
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


def _machine_show(args: argparse.Namespace) -> int:
    m = load_machine(args.machine)
    if args.json:
        print(json.dumps(m.to_dict(), indent=2))
        return EXIT_OK
    lo, hi = m.stroke
    tables = [
        name
        for name, present in (
            ("mass properties", m.has_mass_properties),
            ("[actuator]", m.actuator is not None),
            ("[friction]", m.friction is not None),
            ("[limits]", m.limits is not None),
        )
        if present
    ]
    joints = sorted(set(m.joints))
    s = m.singularity(m.home)
    at_home = ", ".join(f"{x:.4f}" for x in m.ik(m.home, check_limits=False))
    lines = [
        f"name         {m.name}",
        f"orientation  {m.orientation}",
        *([f"units        {m.units} (the file's lengths; shown here in m)"] if m.units else []),
        f"joints       {', '.join(m.joints) if len(joints) > 1 else joints[0]}",
        f"stroke       {lo:g} to {hi:g} m",
        f"gravity      {', '.join(f'{g:g}' for g in m.gravity)} m/s^2",
        f"home         {', '.join(f'{x:.6g}' for x in m.home)}",
        f"at home      strut lengths {at_home} m; cond(J1^-1) {s['cond_j1inv']:.3g}",
        f"tables       {', '.join(tables) if tables else 'none (kinematics only)'}",
    ]
    print("\n".join(lines))
    _warn_if_home_is_outside(m, m.name)
    return EXIT_OK


def _warn_if_home_is_outside(m: Machine, what: str) -> None:
    why = explain(m, np.asarray(m.home))
    if why is None:
        return
    if "home" not in m.to_dict():
        # A derived home stands the platform against gravity: with gravity's sign wrong it
        # hangs on the other side of the base.
        g = np.asarray(m.gravity, dtype=np.float64)
        up = -g / np.linalg.norm(g) if np.linalg.norm(g) > 0 else np.array([0.0, 0.0, 1.0])
        axis = int(np.argmax(np.abs(up)))
        side = ("+" if up[axis] > 0 else "-") + "XYZ"[axis]
        flipped = ", ".join(f"{-x + 0.0:g}" for x in g)  # + 0.0: no "-0"
        why += (
            f"; this home is derived from gravity ({', '.join(f'{x:g}' for x in g)}) m/s^2, "
            f"which puts the platform on the {side} side of the base, against gravity: if the "
            f"platform belongs on the other side, gravity's sign is wrong (gravity = "
            f"[{flipped}]), or give home in the machine file"
        )
    error(f"warning: {what}: home is outside the workspace: {why}")


def _machine_validate(args: argparse.Namespace) -> int:
    status = EXIT_OK
    for path in args.files:
        try:
            m = load_machine(path, "")
        except UsageError as e:
            print(f"{path}: {str(e).split(': ', 1)[1]}")
            status = EXIT_USAGE
            continue
        print(f"{path}: ok ({m.name}, joints {'/'.join(sorted(set(m.joints)))})")
        _warn_if_home_is_outside(m, str(path))
    return status


def _machine_suffix(path: Path, flag: str = "") -> str:
    """The suffix of a machine file to write, ".toml" or ".json", or a `UsageError`."""
    suffix = path.suffix.lower()
    if suffix not in (".toml", ".json"):
        raise UsageError(f"{flag}{path}: the suffix must be .toml or .json")
    return suffix


def _write_machine(path: Path, m: Machine, toml_text: str, flag: str = "") -> int:
    """Write machine `m` to `path`, as `toml_text` or, by the suffix, as JSON."""
    text = (
        toml_text
        if _machine_suffix(path, flag) == ".toml"
        else json.dumps(m.to_dict(), indent=2) + "\n"
    )
    try:
        path.write_text(text)
    except OSError as e:
        raise UsageError(f"{flag}{path}: cannot write it: {e.strerror or e}") from None
    print(f"wrote {path}")
    return EXIT_OK


def _machine_convert(args: argparse.Namespace) -> int:
    m = load_machine(args.source, "")
    _machine_suffix(args.target)
    return _write_machine(args.target, m, m.to_toml_str())


def _machine_example(args: argparse.Namespace) -> int:
    sys.stdout.write(Machine.example_toml(args.name))
    return EXIT_OK


def _machine_import_linuxcnc(args: argparse.Namespace) -> int:
    from . import linuxcnc

    if args.out is not None:
        _machine_suffix(args.out, "--out ")  # before the work, not after
    try:
        imported = linuxcnc.import_linuxcnc(args.hal, args.ini)
        with machine_warnings():
            m = Machine.from_dict(imported.machine)
            text = imported.to_toml_str()
    except linuxcnc.LinuxCNCError as e:
        raise UsageError(str(e)) from None
    except MachineFileError as e:
        raise UsageError(f"{args.hal}: the machine it describes is refused: {e}") from None
    except UnicodeDecodeError as e:
        raise UsageError(f"not a text file (not UTF-8): {e}") from None
    except OSError as e:
        raise UsageError(f"{e.filename or args.hal}: cannot read it: {e.strerror or e}") from None
    for note in imported.notes:
        error(f"note: {note}")
    if args.out is None:
        sys.stdout.write(text)
        return EXIT_OK
    return _write_machine(args.out, m, text, "--out ")


# --- simulate -----------------------------------------------------------------------------


EXIT_INTERRUPTED = 130
"""Exit status after Ctrl-C (128 + SIGINT), as shells give it."""

NAMED_MOTIONS = ("circle", "circle-scurve")
"""The trajectories `--trajectory` knows by name; anything else is a CSV file of poses."""


def _motion(m: Machine, units: Units, name: str, radius: float) -> Any:
    """The trajectory `--trajectory` names: the section 9.1 circle of `radius` m (trapezoid
    or S-curve) placed on the machine, or a CSV of time-stamped poses in the command's
    units."""
    if name in NAMED_MOTIONS:
        return _circle(m, name, radius)
    path = Path(name)
    try:
        motion = trajectory.from_csv(path, m, units=units.length, degrees=units.degrees)
        if not units.degrees:
            q, *_ = motion.sample(np.linspace(0.0, motion.duration, 1001))
            big = np.abs(q[:, 3:]).max(axis=0)
            k = int(np.argmax(big))
            if big[k] > math.pi:
                error(
                    f"warning: --trajectory {name}: {COORDS[3 + k]} reaches {big[k]:.4g} rad "
                    f"({math.degrees(big[k]):.0f} degrees), beyond half a turn: angles are "
                    "radians unless --degrees is given"
                )
        return motion
    except FileNotFoundError:
        raise UsageError(
            f"--trajectory {name}: neither a named motion ({', '.join(NAMED_MOTIONS)}) nor a file"
        ) from None
    except (tables.TableError, OSError) as e:
        raise UsageError(f"--trajectory {e}") from None
    except HexapodError as e:
        raise UsageError(f"--trajectory {name}: {e}") from None


def _simulate(args: argparse.Namespace) -> int:
    m = load_machine(args.machine)
    units = Units(args, m)
    if (args.trajectory is None) == (args.voltages is None):
        raise UsageError("give either --trajectory NAME|FILE or --voltages FILE")
    if args.uncompensated and not (args.friction and args.trajectory is not None):
        raise UsageError("--uncompensated needs --friction and --trajectory")
    traj = None
    if args.trajectory is not None:
        traj = _motion(m, units, args.trajectory, units.radius(args.radius))
        t_end = args.t_end if args.t_end is not None else float(traj.duration)
        voltage: Any = traj
    else:
        voltage = read_rows(
            None, args.voltages, "voltage", "--voltages", tables.plain_columns(VOLTS)
        )
        t_end = voltage.shape[0] * args.dt
        if args.t_end is not None and not math.isclose(args.t_end, t_end, rel_tol=1e-9):
            raise UsageError(
                f"--t-end {args.t_end}: with --voltages, t_end is the rows times --dt ({t_end})"
            )
    x0 = None
    if args.x0 is not None:
        x = np.asarray(args.x0, dtype=np.float64)
        if not units.degrees:
            warn = radians_warning(x[None, :6], "--x0: ")
            if warn:
                error(warn)
        x0 = np.concatenate([units.pose_in(x[:6]), units.pose_in(x[6:12]), x[12:]])
    bar = Progress("simulate")
    interrupted = False
    try:
        r = m.simulate(
            t_end,
            args.dt,
            voltage,
            x0=x0,
            record_every=args.record_every,
            friction=args.friction,
            feedforward_friction=None if traj is None else args.friction and not args.uncompensated,
            progress=bar,
        )
    except KeyboardInterrupt as e:
        # The record up to the last step done, written as a finished run's would be.
        partial = getattr(e, "record", None)
        if partial is None:
            raise
        r, interrupted = partial, True
    except HexapodError as e:
        return _failed(e, units)
    finally:
        bar.close()
    q, current, volts = (np.asarray(x) for x in (r.q, r.current, r.voltage))
    table = np.column_stack([np.asarray(r.t), units.pose_out(q), current, volts])
    columns = ["t", *COORDS, *(f"i{k + 1}" for k in range(6)), *VOLTS]
    summary = f"status {r.status}; {len(r.t)} rows to t = {r.t[-1]:.6g} s"
    if not units.si:
        summary += f"; {units.note()}"
    # A record that is not the whole run says so in the file too.
    status = None if r.status == "ok" else f"status {r.status}: {one_based(str(r.message))}"
    if traj is not None:
        err = float(np.max(np.abs(q[:, :3] - traj.sample(np.asarray(r.t))[0][:, :3])))
        summary += (
            f"; largest position error against the trajectory {err / units.scale:.3e} "
            f"{units.length}"
        )
    if args.json or args.csv or args.out is not None:
        emit(args, columns, table, units=units, status=status)
        print(summary, file=sys.stderr)
    else:
        formats = ["{:>14.6f}"] + ["{:>14.6g}"] * 18
        emit(args, columns, table, formats, summary, units=units, status=status)
    if interrupted:
        error(f"interrupted at t = {r.t[-1]:.6g} s: the record up to there is written")
        return EXIT_INTERRUPTED
    if r.status != "ok":
        hint = (
            _radius_hint(m, units.radius(args.radius)) if args.trajectory in NAMED_MOTIONS else ""
        )
        error(one_based(str(r.message)) + hint)
        return EXIT_FAILED
    return EXIT_OK


def _radius_hint(m: Machine, radius: float) -> str:
    """ "; " and `trajectory.radius_advice` when the circle does not fit, else ""."""
    advice = trajectory.radius_advice(m, radius)
    return f"; {advice}" if advice else ""


def _circle(m: Machine, name: str, radius: float) -> Any:
    """The section 9.1 tilted circle placed on the machine (centred at its home, in its
    horizontal plane tilted 30 degrees), as `hexapod study circle` places it."""
    profile: Literal["trapezoid", "scurve"] = "scurve" if name == "circle-scurve" else "trapezoid"
    return trajectory.tilted_circle(profile, m, radius=radius)


# --- workspace, draw ----------------------------------------------------------------------

PLOT_HINT = (
    "matplotlib is not installed, so {png} was not drawn (the numbers are written): "
    'pip install matplotlib, or the "plot" extra: pip install "hexapod[plot]" (".[plot]" '
    "in a clone)"
)


def out_dir(path: Path) -> Path:
    """`path` made as a directory (with its parents), or a `UsageError` naming --out."""
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise UsageError(f"--out {path}: cannot create the directory: {e.strerror or e}") from None
    return path


def _horizontal_plane(m: Machine) -> str:
    """The world plane normal to the axis gravity is most along."""
    vertical = int(np.argmax(np.abs(np.asarray(m.gravity))))
    return ("yz", "xz", "xy")[vertical]


def _workspace(args: argparse.Namespace) -> int:
    from . import pictures

    m = load_machine(args.machine)
    units = Units(args, m)
    out = out_dir(args.out)
    plane = args.plane or _horizontal_plane(m)
    at_home = args.pose is None
    if at_home:
        q = np.asarray(m.home, dtype=np.float64)
    else:
        q = read_poses(args, units, args.pose, None, "--pose", m)[0]
    where = "home" if at_home else "the pose"
    bar = Progress("workspace")
    try:
        s = m.workspace_slice(
            plane,  # type: ignore[arg-type]
            units.length_in(args.half_width),  # None: half the base's radius
            args.n,
            center=tuple(q[:3]),
            angles=tuple(q[3:]),
            progress=bar,
        )
    except HexapodError as e:
        return _failed(e, units)
    finally:
        bar.close()
    half = float(s["u"][-1] - s["u"][0]) / 2
    axes = {"X": (1, 0, 0), "Y": (0, 1, 0), "Z": (0, 0, 1)}
    ranges = {k: m.rotation_range(q, a) for k, a in axes.items()}
    uu, vv = np.meshgrid(s["u"], s["v"])
    table = np.column_stack(
        [
            units.length_out(uu.ravel()),
            units.length_out(vv.ravel()),
            s["inside"].ravel(),
            s["cond_j1inv"].ravel(),
            s["reason"].ravel(),
        ]
    )
    a, b = s["plane"]
    # The reason codes, said where the numbers are (a comment line, which hexapod's readers
    # and numpy's skip): 0 inside, then the first limit that stops each point.
    codes = ", ".join(f"{k} {name}" for k, name in enumerate(pictures.REASONS))
    header = (
        f"# {a}, {b} in {units.length}; reason: {codes} (the first limit that stops the "
        f"point, in that order)\n{a},{b},inside,cond_j1inv,reason"
    )
    angle = "deg" if units.degrees else "rad"
    written = [out / "workspace.csv", out / "rotation_ranges.csv"]
    try:
        np.savetxt(written[0], table, delimiter=",", header=header, comments="", fmt="%.12g")
        with open(written[1], "w") as f:
            f.write(f"axis,lo_{angle},hi_{angle}\n")
            for k, r in ranges.items():
                lo, hi = (x / units.angle for x in r) if r else ("nan", "nan")
                f.write(f"{k},{lo},{hi}\n")
        if plotting_available():
            pictures.plot_workspace(
                s, ranges, out / "workspace.png", title=f"machine {m.name}", machine=m, pose=q
            )
            written.append(out / "workspace.png")
        else:
            error(PLOT_HINT.format(png="workspace.png"))
    except OSError as e:
        raise UsageError(f"--out {out}: cannot write there: {e.strerror or e}") from None
    inside = s["inside"]
    if args.json:
        cond = s["cond_j1inv"][inside]
        summary = {
            "machine": m.name,
            "plane": [a, b],
            "units": units.length,
            "half_width": half / units.scale,
            "n": args.n,
            "inside_share": float(inside.mean()),
            "outside_share_by_reason": {
                pictures.REASONS[c]: float(np.mean(s["reason"] == c))
                for c in sorted(set(s["reason"][~inside].tolist()))
            },
            "cond_j1inv_inside": [float(cond.min()), float(cond.max())] if cond.size else None,
            "pose": [float(x) for x in units.pose_out(q)],
            f"rotation_ranges_{angle}": {
                k: ([x / units.angle for x in r] if r else None) for k, r in ranges.items()
            },
            "pose_inside": bool(m.in_workspace(q)),
            "files": [str(p) for p in written],
        }
        print(json.dumps(summary, indent=2))
    else:
        print(
            f"workspace of machine {m.name!r} on the {a}{b} plane through {where} "
            f"({', '.join(f'{x:g}' for x in units.pose_out(q))}), {args.n} x {args.n} points "
            f"over +-{half / units.scale:g} {units.length}:"
        )
        _print_workspace(s, ranges, where, written)
    why = explain(m, q, units)
    if why is not None:
        error(f"{where} is outside the workspace: {why}")
        return EXIT_FAILED
    return EXIT_OK


def _print_workspace(
    s: dict[str, Any], ranges: dict[str, Any], where: str, written: list[Path]
) -> None:
    from . import pictures

    inside = s["inside"]
    print(f"  inside: {inside.mean() * 100:.1f} % of the grid")
    for c in sorted(set(s["reason"][~inside].tolist())):
        share = np.sum(s["reason"] == c) / inside.size * 100
        print(f"  outside by {pictures.REASONS[c]}: {share:.1f} % of the grid")
    if inside.any():
        cond = s["cond_j1inv"][inside]
        print(f"  cond(J1^-1) inside: {cond.min():.3g} to {cond.max():.3g}")
    for k, r in ranges.items():
        text = (
            f"{where} is outside the workspace"
            if r is None
            else (f"{np.degrees(r[0]):.2f} to {np.degrees(r[1]):.2f} deg")
        )
        print(f"  rotation about {k} at {where}: {text}")
    for p in written:
        print(f"wrote {p}")


def _draw(args: argparse.Namespace) -> int:
    from . import pictures

    m = load_machine(args.machine)
    units = Units(args, m)
    if args.color == "force" and not m.has_mass_properties:
        raise UsageError(
            f"--color force needs the machine's mass properties (platform.mass, platform.com, "
            f"platform.inertia, [struts.part1] and [struts.part2]), which machine {m.name!r} "
            "does not have; --color stroke needs none"
        )
    if args.pose is None:
        q = np.asarray(m.home, dtype=np.float64)
    else:
        q = read_poses(args, units, args.pose, None, "--pose", m)[0]
    try:
        g = pictures.machine_geometry(m, q)
    except HexapodError as e:
        return _failed(e, units)
    along = None
    if args.trajectory is not None:
        try:
            along = pictures.path_numbers(
                m, _motion(m, units, args.trajectory, units.radius(args.radius))
            )
        except HexapodError as e:
            return _failed(e, units)
    out: Path = args.out
    if out.suffix.lower() != ".png":
        raise UsageError(f"--out {out}: expected a .png file")
    if out.is_dir():
        raise UsageError(f"--out {out}: is a directory")
    numbers = out.with_suffix(".csv")
    path_csv = out.with_name(f"{out.stem}_path.csv")
    # Forces only where the machine has the mass properties to compute them (no NaN columns).
    forces = m.has_mass_properties
    rows = np.column_stack(
        [
            np.arange(1, 7),
            units.length_out(g["base"]),
            units.length_out(g["platform"]),
            units.length_out(g["lengths"]),
            g["stroke_used"],
            *([g["force"]] if forces else []),
        ]
    )
    header = "strut,bx,by,bz,ax,ay,az,length,stroke_used" + (",force" if forces else "")
    written = [numbers]
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        np.savetxt(numbers, rows, delimiter=",", header=header, comments="", fmt="%.12g")
        if along is not None:
            columns = ["t", *COORDS, *LENGTHS]
            columns += [f"stroke_used_{k}" for k in range(1, 7)]
            columns += [f"force_{k}" for k in range(1, 7)] if forces else []
            table = np.column_stack(
                [
                    along["t"],
                    units.pose_out(along["q"]),
                    units.length_out(along["lengths"]),
                    along["stroke_used"],
                    *([along["force"]] if forces else []),
                ]
            )
            np.savetxt(
                path_csv, table, delimiter=",", header=",".join(columns), comments="", fmt="%.12g"
            )
            written.append(path_csv)
        if plotting_available():
            shown = np.where(np.abs(q) < 1e-9, 0.0, q)  # no 3e-18 from rounding in the title
            title = f"machine {m.name} at q = ({', '.join(f'{x:.3g}' for x in shown)})"
            up = ("x", "y", "z")[int(np.argmax(np.abs(np.asarray(m.gravity))))]
            pictures.plot_machine(
                g,
                out,
                color=args.color,
                trajectory=None if along is None else along["q"][:, :3],
                title=title,
                vertical=up,  # type: ignore[arg-type]
                along=along,
            )
            written.append(out)
        else:
            error(PLOT_HINT.format(png=out.name))
    except OSError as e:
        raise UsageError(f"--out {out}: cannot write there: {e.strerror or e}") from None
    if args.json:
        struts = [
            {
                "strut": i + 1,
                "base": [float(x) for x in units.length_out(g["base"][i])],
                "platform": [float(x) for x in units.length_out(g["platform"][i])],
                "length": float(units.length_out(g["lengths"][i])),
                "stroke_used": float(g["stroke_used"][i]),
                "force": _finite_or_none(g["force"][i]),
            }
            for i in range(6)
        ]
        path = None
        if along is not None:
            path = {
                "trajectory": args.trajectory,
                "samples": int(along["t"].size),
                "duration": float(along["t"][-1]),
                **{
                    key: [_finite_or_none(x) for x in along[key]]
                    for key in ("stroke_used_min", "stroke_used_max", "force_peak")
                },
            }
        summary = {
            "machine": m.name,
            "units": units.length,
            "pose": [float(x) for x in units.pose_out(q)],
            "struts": struts,
            "path": path,
            "files": [str(p) for p in written],
        }
        print(json.dumps(summary, indent=2))
    else:
        for p in written:
            print(f"wrote {p}")
    lo, hi = m.stroke
    outside = np.flatnonzero((g["lengths"] < lo) | (g["lengths"] > hi))
    if outside.size:
        error(
            f"struts {', '.join(str(i + 1) for i in outside)} are outside the stroke at this pose"
        )
        return EXIT_FAILED
    if along is not None:
        off = (along["lengths"] < lo) | (along["lengths"] > hi)
        if off.any():
            k = int(np.flatnonzero(off.any(axis=1))[0])
            struts_off = ", ".join(str(i + 1) for i in np.flatnonzero(off.any(axis=0)))
            error(
                f"the path leaves the stroke: struts {struts_off}, first at t = "
                f"{along['t'][k]:.4g} s (sample {k + 1})"
                + (
                    _radius_hint(m, units.radius(args.radius))
                    if args.trajectory in NAMED_MOTIONS
                    else ""
                )
            )
            return EXIT_FAILED
        if not along["inside"].all():  # within the stroke, but past another limit
            k = int(np.argmin(along["inside"]))
            error(
                f"the path leaves the workspace, first at t = {along['t'][k]:.4g} s (sample "
                f"{k + 1}): {along['outside_reason']}"
            )
            return EXIT_FAILED
    return EXIT_OK


def _finite_or_none(x: float) -> float | None:
    """A JSON number, or null for NaN (JSON has no NaN)."""
    return float(x) if np.isfinite(x) else None


# --- the parsers --------------------------------------------------------------------------


def finite_float(text: str) -> float:
    """argparse type: a finite number."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be finite, got {text}")
    return value


def positive_float(text: str) -> float:
    """argparse type: a finite number > 0."""
    value = finite_float(text)
    if value <= 0:
        raise argparse.ArgumentTypeError(f"must be > 0, got {text}")
    return value


def non_negative_float(text: str) -> float:
    """argparse type: a finite number >= 0."""
    value = finite_float(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be >= 0, got {text}")
    return value


def integer_at_least(minimum: int) -> Callable[[str], int]:
    """argparse type: an integer of at least `minimum`."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
        if value < minimum:
            raise argparse.ArgumentTypeError(f"must be at least {minimum}, got {value}")
        return value

    return parse


def _grid(text: str) -> int:
    value = integer_at_least(1)(text)
    if not 2 <= value <= 2001:
        raise argparse.ArgumentTypeError(f"must be 2 to 2001, got {value}")
    return value


EPILOG = (
    "Exit status: 0 success, 1 the computation did not succeed (the reason on stderr), "
    "2 bad usage or a bad input file, 130 interrupted (Ctrl-C; simulate writes its record "
    "up to there first)."
)


MACHINE_HELP = (
    "machine file (TOML, or JSON by its suffix), or the name of one that ships with hexapod "
    f"({', '.join(EXAMPLES)}); default: the paper's Ingersoll hexapod"
)


def _machine_option(p: argparse.ArgumentParser) -> None:
    p.add_argument("--machine", metavar="FILE|NAME", type=Path, help=MACHINE_HELP)


def _common(p: argparse.ArgumentParser, output: bool = True) -> None:
    _machine_option(p)
    if output:
        fmt = p.add_mutually_exclusive_group()
        fmt.add_argument("--csv", action="store_true", help="write CSV")
        fmt.add_argument("--json", action="store_true", help="write JSON")
        p.add_argument(
            "--out",
            metavar="FILE",
            type=Path,
            help="write to FILE, not stdout: CSV if it ends in .csv, JSON if in .json, the "
            "text table otherwise (unless --csv or --json)",
        )


def _unit_options(p: argparse.ArgumentParser) -> None:
    """--units and --degrees: the units of every pose and length the command reads and
    writes (the library itself is SI)."""
    p.add_argument(
        "--units",
        choices=tuple(tables.LENGTH_UNITS),
        help="unit of the lengths and positions the command reads and writes (default: the "
        "machine file's `units`, else m)",
    )
    p.add_argument(
        "--degrees",
        action="store_true",
        help="angles in degrees, in and out (default: radians)",
    )


def add_commands(commands: Any, run: Callable[[Callable[[argparse.Namespace], int]], Any]) -> None:
    """Add the tool subcommands to `commands` (an argparse subparsers object); `run` wraps
    each command's function for `set_defaults(run=...)`."""
    ik = commands.add_parser(
        "ik",
        help="inverse kinematics: strut lengths of poses",
        description="Strut lengths l1..l6 (m) of one pose (--pose X Y Z a1 a2 a3: m, rad "
        "in the machine's orientation convention) or of every row of --input (CSV/JSON).",
        epilog=EPILOG,
    )
    _common(ik)
    _unit_options(ik)
    ik.add_argument("--pose", nargs=6, type=finite_float, metavar="N", help="X Y Z a1 a2 a3")
    ik.add_argument(
        "--input",
        type=Path,
        metavar="FILE",
        help="poses: CSV (a header names the columns, e.g. X,Y,Z,a1,a2,a3, in any case, "
        "with the angles' aliases of the machine's convention) or JSON",
    )
    ik.add_argument(
        "--no-limits",
        action="store_true",
        help="give the lengths even outside the stroke (without it such a pose exits 1)",
    )
    ik.add_argument(
        "--strict",
        action="store_true",
        help="exit 1 for a pose outside the workspace (by any limit: stroke, [limits], "
        "conditioning, the angles' singular set); without it such a pose is a warning",
    )
    ik.set_defaults(run=run(_ik))

    fk = commands.add_parser(
        "fk",
        help="forward kinematics: poses of strut lengths",
        description="The pose (X Y Z m, a1 a2 a3 rad) of strut lengths (--lengths l1..l6, m, "
        "or rows of --input) by Newton's method from --guess (default: home); prints the "
        "pose, whether it converged, the iterations and the residual (m). Exit 1 when a "
        "row does not converge.",
        epilog=EPILOG,
    )
    _common(fk)
    _unit_options(fk)
    fk.add_argument("--lengths", nargs=6, type=finite_float, metavar="L", help="l1 .. l6")
    fk.add_argument("--input", type=Path, metavar="FILE", help="strut lengths, 6 a row")
    fk.add_argument("--guess", nargs=6, type=finite_float, metavar="N", help="start pose")
    fk.add_argument(
        "--tol", type=positive_float, help="residual tolerance, in --units (default 1e-10 m)"
    )
    fk.add_argument(
        "--any-branch",
        action="store_true",
        help="accept a pose in another assembly mode than home's (the platform mirrored "
        "through the base, say); without it such an answer exits 1",
    )
    fk.add_argument(
        "--max-iter", type=integer_at_least(1), default=50, help="iteration cap (default 50)"
    )
    fk.add_argument(
        "--method", choices=("newton", "damped", "euler"), default="newton", help="iteration"
    )
    fk.add_argument(
        "--no-limits",
        action="store_true",
        help="accept lengths outside the stroke (without it such lengths exit 1)",
    )
    fk.set_defaults(run=run(_fk))

    machine = commands.add_parser(
        "machine",
        help="show, validate or convert machine files",
        description=("Machine files: show one, validate some, convert between TOML and JSON."),
        epilog=EPILOG,
    )
    sub = machine.add_subparsers(dest="action", metavar="ACTION", required=True)
    show = sub.add_parser(
        "show",
        help="summarise a machine",
        description="A summary of the machine, or "
        "with --json its whole tree (the machine-file schema).",
        epilog=EPILOG,
    )
    _machine_option(show)
    show.add_argument("--json", action="store_true", help="the whole machine as JSON")
    show.set_defaults(run=run(_machine_show))
    validate = sub.add_parser(
        "validate",
        help="check machine files",
        description="Reads each file and reports "
        "'ok' or the first bad field. Exit 2 if any file is bad.",
        epilog=EPILOG,
    )
    validate.add_argument("files", nargs="+", type=Path, metavar="FILE")
    validate.set_defaults(run=run(_machine_validate))
    convert = sub.add_parser(
        "convert",
        help="TOML <-> JSON",
        description="Converts a machine file between TOML "
        "and JSON (by the suffixes), checking it on the way.",
        epilog=EPILOG,
    )
    convert.add_argument("source", type=Path, metavar="SOURCE", help="a file or an example's name")
    convert.add_argument("target", type=Path, metavar="TARGET")
    convert.set_defaults(run=run(_machine_convert))
    example = sub.add_parser(
        "example",
        help="print a machine file that ships with hexapod",
        description="Prints the machine file (TOML, with its comments) of an example "
        f"machine ({', '.join(EXAMPLES)}): a starting point for one's own, e.g. "
        "`hexapod machine example desk > my_machine.toml`.",
        epilog=EPILOG,
    )
    example.add_argument("name", choices=EXAMPLES, metavar="NAME", help=", ".join(EXAMPLES))
    example.set_defaults(run=run(_machine_example))
    lcnc = sub.add_parser(
        "import-linuxcnc",
        help="a LinuxCNC genhexkins configuration as a machine file",
        description="Reads the `setp genhexkins.base.N.x ...` and `platform.N` lines of a "
        "LinuxCNC HAL file (genhexkins' defaults for the joints it does not set) and, with "
        "--ini, the INI's units ([TRAJ] LINEAR_UNITS), home ([TRAJ] HOME) and strut limits "
        "([JOINT_N] MIN_LIMIT, MAX_LIMIT), and writes a machine file: TOML, with the "
        "assumptions made as comments (or JSON by --out's suffix). See docs/linuxcnc.md.",
        epilog=EPILOG,
    )
    lcnc.add_argument("hal", type=Path, metavar="HAL", help="the HAL file, e.g. kinematics.hal")
    lcnc.add_argument("--ini", type=Path, metavar="INI", help="the INI file, e.g. hexapod.ini")
    lcnc.add_argument(
        "--out", type=Path, metavar="FILE", help="write to FILE (.toml or .json), not stdout"
    )
    lcnc.set_defaults(run=run(_machine_import_linuxcnc))

    sim = commands.add_parser(
        "simulate",
        help="simulate the platform with its drives",
        description="RK4 simulation of the platform coupled to its drives (state q, qd, "
        "motor currents), driven by the feed-forward voltages of a named trajectory "
        "(circle: the section 9.1 tilted circle, trapezoidal; circle-scurve: jerk-limited) "
        "or by a CSV of motor voltages (6 a row, one per step of --dt, each held over its "
        "step; a header naming v1..v6 picks those columns: a run's own CSV, written with "
        "--record-every 1 and without its last row, replays it from --x0). The run starts "
        "from --x0, or at the trajectory's start at rest, or with --voltages at home at "
        "rest, each with the currents that hold it. Writes t, the pose, the currents (A) "
        "and the voltages (V). Exit 1 if the run stops (out of the stroke, singular, not "
        "converged), 2 for a --dt past RK4's stability limit (Machine.step_limit).",
        epilog=EPILOG,
    )
    _common(sim)
    _unit_options(sim)
    sim.add_argument(
        "--trajectory",
        metavar="NAME|FILE",
        help="a named motion (circle, circle-scurve) or a CSV of time-stamped poses (columns "
        "t, X, Y, Z, a1, a2, a3 by name; hexapod.trajectory.from_csv)",
    )
    sim.add_argument(
        "--radius",
        type=positive_float,
        help="the circle's radius, in --units (default 0.40 m)",
    )
    sim.add_argument("--voltages", type=Path, metavar="FILE", help="CSV of motor voltages")
    sim.add_argument(
        "--dt",
        type=positive_float,
        default=1e-3,
        help="step, s (default 1e-3; below the machine's RK4 limit, Machine.step_limit)",
    )
    sim.add_argument(
        "--x0",
        nargs=18,
        type=finite_float,
        metavar="N",
        help="start state: the pose (6), its rates (6), the motor currents (6, A); pose and "
        "rates in --units and --degrees",
    )
    sim.add_argument("--t-end", type=positive_float, help="end time, s (default: the motion's)")
    sim.add_argument(
        "--record-every",
        type=integer_at_least(1),
        default=10,
        help="record every N steps (default 10)",
    )
    sim.add_argument("--friction", action="store_true", help="Coulomb friction in the joints")
    sim.add_argument(
        "--uncompensated",
        action="store_true",
        help="with --friction and --trajectory: the feed-forward leaves friction out, to "
        "show the tracking error it causes (default: it compensates it)",
    )
    sim.set_defaults(run=run(_simulate))

    ws = commands.add_parser(
        "workspace",
        help="map the workspace and the rotation ranges at home or at --pose",
        description="The reachable set on a plane (--plane; default: the horizontal one) "
        "through --pose (default: home), at the pose's orientation, limited by the stroke, "
        "the [limits] table's joint limits, the conditioning of J1^-1 and the angle "
        "convention's singular set, on an N x N grid; and the reachable rotation about "
        "the world X, Y, Z axes at the pose. Writes DIR/workspace.csv, "
        "DIR/rotation_ranges.csv and, with matplotlib, DIR/workspace.png. Exit 1 if the "
        "pose itself is outside.",
        epilog=EPILOG,
    )
    _machine_option(ws)
    _unit_options(ws)
    ws.add_argument(
        "--pose",
        nargs=6,
        type=finite_float,
        metavar="N",
        help="X Y Z a1 a2 a3: the plane's point and the orientation held over it, where the "
        "rotation ranges are taken (default: home)",
    )
    ws.add_argument("--plane", choices=("xy", "xz", "yz"), help="default: horizontal")
    ws.add_argument(
        "--half-width", type=positive_float, help="in --units (default: half the base radius)"
    )
    ws.add_argument("--n", type=_grid, default=101, help="grid points a side, 2 to 2001 (101)")
    ws.add_argument("--out", metavar="DIR", type=Path, required=True, help="directory")
    ws.add_argument("--json", action="store_true", help="print the summary as JSON")
    ws.set_defaults(run=run(_workspace))

    draw = commands.add_parser(
        "draw",
        help="a 3-D picture of the machine at a pose",
        description="Draws the machine at --pose (default: home): base and platform, the "
        "struts coloured by the share of the stroke they use (--color stroke) or by their "
        "force at rest (--color force, N). With --trajectory the path is drawn on it and "
        "the struts are coloured by their worst along it instead (the share of the stroke "
        "used farthest from mid-stroke, or the peak |F| of the motion's rigid-body "
        "actuator forces), the path by the worst strut at each point. Writes the PNG and, "
        "beside it, FILE.csv, the numbers behind it (joint centres, lengths, stroke used, "
        "forces at the pose) and with --trajectory FILE_path.csv (t, the pose, the "
        "lengths, the stroke used and the forces at 400 times); the forces only for a "
        "machine with mass properties. --json prints them. Exit 1 if a strut is outside "
        "the stroke at the pose or the path leaves the workspace.",
        epilog=EPILOG,
    )
    _machine_option(draw)
    _unit_options(draw)
    draw.add_argument("--pose", nargs=6, type=finite_float, metavar="N", help="X Y Z a1 a2 a3")
    draw.add_argument(
        "--color",
        choices=("stroke", "force"),
        default="stroke",
        help="stroke: the share of the stroke used; force: the rigid-body actuator force "
        "(needs the machine's mass properties)",
    )
    draw.add_argument(
        "--trajectory",
        metavar="NAME|FILE",
        help="draw a path: circle, circle-scurve, or a CSV of time-stamped poses",
    )
    draw.add_argument(
        "--radius",
        type=positive_float,
        help="the circle's radius, in --units (default 0.40 m)",
    )
    draw.add_argument("--out", metavar="FILE.png", type=Path, required=True)
    draw.add_argument("--json", action="store_true", help="print the numbers as JSON")
    draw.set_defaults(run=run(_draw))
