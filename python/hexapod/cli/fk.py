"""`hexapod fk`: the poses of strut lengths (forward kinematics, Newton's method)."""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from .. import tables
from .._core import HexapodError
from . import _args, _io


def add_parser(commands: _args.Commands) -> None:
    fk = _args.add_command(
        commands,
        "fk",
        "forward kinematics: poses of strut lengths",
        "The pose (X Y Z m, a1 a2 a3 rad) of strut lengths (--lengths l1..l6, m, "
        "or rows of --input) by Newton's method from --guess (default: home); prints the "
        "pose, whether it converged, the iterations and the residual (m). Exit 1 when a "
        "row does not converge.",
        run,
        options=(_args.common_options, _args.unit_options),
    )
    fk.add_argument("--lengths", nargs=6, type=_args.finite_float, metavar="L", help="l1 .. l6")
    fk.add_argument("--input", type=Path, metavar="FILE", help="strut lengths, 6 a row")
    _args.pose_option(fk, "start pose", "--guess")
    fk.add_argument(
        "--tol", type=_args.positive_float, help="residual tolerance, in --units (default 1e-10 m)"
    )
    fk.add_argument(
        "--any-branch",
        action="store_true",
        help="accept a pose in another assembly mode than home's (the platform mirrored "
        "through the base, say); without it such an answer exits 1",
    )
    fk.add_argument(
        "--max-iter", type=_args.integer_at_least(1), default=50, help="iteration cap (default 50)"
    )
    fk.add_argument(
        "--method", choices=("newton", "damped", "euler"), default="newton", help="iteration"
    )
    fk.add_argument(
        "--no-limits",
        action="store_true",
        help="accept lengths outside the stroke (without it such lengths exit 1)",
    )


def run(args: argparse.Namespace) -> int:
    m, units = _io.machine_and_units(args)
    struts = tables.plain_columns(_io.LENGTHS)
    l = units.length_in(_io.read_rows(args.lengths, args.input, "l", "--lengths", struts, units))
    guess = _io.pose_or_home(units, args.guess, m, "--guess")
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
        return _io.failed(e, units)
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
    columns = [*_io.COORDS, "converged", "iterations", "residual", "branch_ok"]
    _io.emit(args, columns, table, formats, units=units)
    n = l.shape[0]
    fits = np.asarray(r.residual) < tol
    mirror = np.flatnonzero(~converged & fits & ~branch_ok)
    not_converged = np.flatnonzero(~converged & ~(fits & ~branch_ok))

    def which(rows: NDArray[np.intp]) -> str:
        listed = ", ".join(str(k + 1) for k in rows[:10]) + (", ..." if rows.size > 10 else "")
        return "" if n == 1 else f" of {rows.size} of {n} rows (rows {listed})"

    if mirror.size:
        k = int(mirror[0])
        pose = ", ".join(f"{x:.6g}" for x in units.pose_out(np.asarray(r.q))[k])
        _io.error(
            f"fk: the lengths{which(mirror)} fit a pose in another assembly mode than home's "
            "(the platform on the other side of the base, or mirrored: det J1^-1 of the other "
            f"sign): {'' if n == 1 else f'row {k + 1}: '}{pose} ({' '.join(_io.COORDS)}); give a "
            "--guess on home's side (default: home), or --any-branch to accept it"
        )
    if not_converged.size:
        _io.error(
            f"fk did not converge{which(not_converged).replace(' of ', ' for ', 1)}; "
            "try --guess nearer the pose or --method damped"
        )
    return _io.EXIT_FAILED if mirror.size or not_converged.size else _io.EXIT_OK
