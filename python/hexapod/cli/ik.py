"""`hexapod ik`: the strut lengths of poses (inverse kinematics)."""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from .._core import HexapodError
from . import _args, _io


def add_parser(commands: _args.Commands) -> None:
    ik = _args.add_command(
        commands,
        "ik",
        "inverse kinematics: strut lengths of poses",
        "Strut lengths l1..l6 (m) of one pose (--pose X Y Z a1 a2 a3: m, rad "
        "in the machine's orientation convention) or of every row of --input (CSV/JSON).",
        run,
        options=(_args.common_options, _args.unit_options, _args.pose_option),
    )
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


def run(args: argparse.Namespace) -> int:
    m, units = _io.machine_and_units(args)
    q = _io.read_poses(units, args.pose, args.input, "--pose", m)
    try:
        l = m.ik(q, check_limits=not args.no_limits)
    except HexapodError as e:
        return _io.failed(e, units)
    _io.emit(args, list(_io.LENGTHS), units.length_out(l), units=units)
    # The lengths of a pose the machine cannot take are no answer: say why (every limit of
    # the workspace, not the stroke alone), and with --strict fail.
    outside = np.flatnonzero(~np.atleast_1d(m.in_workspace(q)))
    for k in outside[:10]:
        row = f"row {k + 1}: " if q.shape[0] > 1 else ""
        why = _io.explain(m, q[k], units)
        _io.error(f"{'' if args.strict else 'warning: '}{row}outside the workspace: {why}")
    if outside.size > 10:
        _io.error(f"... and {outside.size - 10} more rows outside the workspace")
    if outside.size and args.strict:
        return _io.EXIT_FAILED
    return _io.EXIT_OK
