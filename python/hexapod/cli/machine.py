"""`hexapod machine show|validate|convert|example|import-linuxcnc`: machine files."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from .._core import EXAMPLES, Machine, MachineFileError
from . import _args, _io


def add_parser(commands: _args.Commands) -> None:
    machine = _args.add_command(
        commands,
        "machine",
        "show, validate or convert machine files",
        "Machine files: show one, validate some, convert between TOML and JSON.",
    )
    sub = machine.add_subparsers(dest="action", metavar="ACTION", required=True)
    show = _args.add_command(
        sub,
        "show",
        "summarise a machine",
        "A summary of the machine, or with --json its whole tree (the machine-file schema).",
        _show,
        options=(_args.machine_option,),
    )
    show.add_argument("--json", action="store_true", help="the whole machine as JSON")
    validate = _args.add_command(
        sub,
        "validate",
        "check machine files",
        "Reads each file and reports 'ok' or the first bad field. Exit 2 if any file is bad.",
        _validate,
    )
    validate.add_argument("files", nargs="+", type=Path, metavar="FILE")
    convert = _args.add_command(
        sub,
        "convert",
        "TOML <-> JSON",
        "Converts a machine file between TOML and JSON (by the suffixes), checking it on the way.",
        _convert,
    )
    convert.add_argument("source", type=Path, metavar="SOURCE", help="a file or an example's name")
    convert.add_argument("target", type=Path, metavar="TARGET")
    example = _args.add_command(
        sub,
        "example",
        "print a machine file that ships with hexapod",
        "Prints the machine file (TOML, with its comments) of an example "
        f"machine ({', '.join(EXAMPLES)}): a starting point for one's own, e.g. "
        "`hexapod machine example desk > my_machine.toml`.",
        _example,
    )
    example.add_argument("name", choices=EXAMPLES, metavar="NAME", help=", ".join(EXAMPLES))
    lcnc = _args.add_command(
        sub,
        "import-linuxcnc",
        "a LinuxCNC genhexkins configuration as a machine file",
        "Reads the `setp genhexkins.base.N.x ...` and `platform.N` lines of a "
        "LinuxCNC HAL file (genhexkins' defaults for the joints it does not set) and, with "
        "--ini, the INI's units ([TRAJ] LINEAR_UNITS), home ([TRAJ] HOME) and strut limits "
        "([JOINT_N] MIN_LIMIT, MAX_LIMIT), and writes a machine file: TOML, with the "
        "assumptions made as comments (or JSON by --out's suffix). See docs/linuxcnc.md.",
        _import_linuxcnc,
    )
    lcnc.add_argument("hal", type=Path, metavar="HAL", help="the HAL file, e.g. kinematics.hal")
    lcnc.add_argument("--ini", type=Path, metavar="INI", help="the INI file, e.g. hexapod.ini")
    lcnc.add_argument(
        "--out", type=Path, metavar="FILE", help="write to FILE (.toml or .json), not stdout"
    )


def _show(args: argparse.Namespace) -> int:
    m = _io.load_machine(args.machine)
    if args.json:
        print(json.dumps(m.to_dict(), indent=2))
        return _io.EXIT_OK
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
        f"at home      strut lengths {at_home} m; cond(J1^-1) {s.cond_j1inv:.3g}",
        f"tables       {', '.join(tables) if tables else 'none (kinematics only)'}",
    ]
    print("\n".join(lines))
    _warn_if_home_is_outside(m, m.name)
    return _io.EXIT_OK


def _warn_if_home_is_outside(m: Machine, what: str) -> None:
    why = _io.explain(m, np.asarray(m.home))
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
    _io.error(f"warning: {what}: home is outside the workspace: {why}")


def _validate(args: argparse.Namespace) -> int:
    status = _io.EXIT_OK
    for path in args.files:
        try:
            m = _io.load_machine(path, "")
        except _io.UsageError as e:
            print(f"{path}: {str(e).split(': ', 1)[1]}")
            status = _io.EXIT_USAGE
            continue
        print(f"{path}: ok ({m.name}, joints {'/'.join(sorted(set(m.joints)))})")
        _warn_if_home_is_outside(m, str(path))
    return status


def _suffix(path: Path, flag: str = "") -> str:
    """The suffix of a machine file to write, ".toml" or ".json", or a `UsageError`."""
    suffix = path.suffix.lower()
    if suffix not in (".toml", ".json"):
        raise _io.UsageError(f"{flag}{path}: the suffix must be .toml or .json")
    return suffix


def _write_machine(path: Path, m: Machine, toml_text: str, flag: str = "") -> int:
    """Write machine `m` to `path`, as `toml_text` or, by the suffix, as JSON."""
    text = toml_text if _suffix(path, flag) == ".toml" else json.dumps(m.to_dict(), indent=2) + "\n"
    try:
        path.write_text(text)
    except OSError as e:
        raise _io.UsageError(f"{flag}{path}: cannot write it: {e.strerror or e}") from None
    print(f"wrote {path}")
    return _io.EXIT_OK


def _convert(args: argparse.Namespace) -> int:
    m = _io.load_machine(args.source, "")
    _suffix(args.target)
    return _write_machine(args.target, m, m.to_toml_str())


def _example(args: argparse.Namespace) -> int:
    sys.stdout.write(Machine.example_toml(args.name))
    return _io.EXIT_OK


def _import_linuxcnc(args: argparse.Namespace) -> int:
    from .. import linuxcnc

    if args.out is not None:
        _suffix(args.out, "--out ")  # before the work, not after
    try:
        imported = linuxcnc.import_linuxcnc(args.hal, args.ini)
        with _io.machine_warnings():
            m = Machine.from_dict(imported.machine)
            text = imported.to_toml_str()
    except linuxcnc.LinuxCNCError as e:
        raise _io.UsageError(str(e)) from None
    except MachineFileError as e:
        raise _io.UsageError(f"{args.hal}: the machine it describes is refused: {e}") from None
    except UnicodeDecodeError as e:
        raise _io.UsageError(f"not a text file (not UTF-8): {e}") from None
    except OSError as e:
        where = e.filename or args.hal
        raise _io.UsageError(f"{where}: cannot read it: {e.strerror or e}") from None
    for note in imported.notes:
        _io.error(f"note: {note}")
    if args.out is None:
        sys.stdout.write(text)
        return _io.EXIT_OK
    return _write_machine(args.out, m, text, "--out ")
