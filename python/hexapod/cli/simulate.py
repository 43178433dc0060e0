"""`hexapod simulate`: the platform with its drives, driven by a trajectory's feed-forward or
by a file of motor voltages (RK4)."""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path
from typing import Any

import numpy as np

from .. import tables
from .._core import HexapodError
from . import _args, _io, _motion


def add_parser(commands: _args.Commands) -> None:
    sim = _args.add_command(
        commands,
        "simulate",
        "simulate the platform with its drives",
        "RK4 simulation of the platform coupled to its drives (state q, qd, "
        "motor currents), driven by the feed-forward voltages of a named trajectory "
        "(circle: the section 9.1 tilted circle, trapezoidal; circle-scurve: jerk-limited) "
        "or by a CSV of motor voltages (6 a row, one per step of --dt, each held over its "
        "step; a header naming v1..v6 picks those columns: a run's own CSV, written with "
        "--record-every 1 and without its last row, replays it from --x0). The run starts "
        "from --x0, or at the trajectory's start at rest, or with --voltages at home at "
        "rest, each with the currents that hold it. Writes t, the pose, the currents (A) "
        "and the voltages (V). Exit 1 if the run stops (out of the stroke, singular, not "
        "converged), 2 for a --dt past RK4's stability limit (Machine.step_limit).",
        run,
        options=(_args.common_options, _args.unit_options),
    )
    _motion.motion_options(
        sim,
        "a named motion (circle, circle-scurve) or a CSV of time-stamped poses (columns "
        "t, X, Y, Z, a1, a2, a3 by name; hexapod.trajectory.from_csv)",
    )
    sim.add_argument("--voltages", type=Path, metavar="FILE", help="CSV of motor voltages")
    sim.add_argument(
        "--dt",
        type=_args.positive_float,
        default=1e-3,
        help="step, s (default 1e-3; below the machine's RK4 limit, Machine.step_limit)",
    )
    sim.add_argument(
        "--x0",
        nargs=18,
        type=_args.finite_float,
        metavar="N",
        help="start state: the pose (6), its rates (6), the motor currents (6, A); pose and "
        "rates in --units and --degrees",
    )
    sim.add_argument(
        "--t-end", type=_args.positive_float, help="end time, s (default: the motion's)"
    )
    sim.add_argument(
        "--record-every",
        type=_args.integer_at_least(1),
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


def run(args: argparse.Namespace) -> int:
    m, units = _io.machine_and_units(args)
    if (args.trajectory is None) == (args.voltages is None):
        raise _io.UsageError("give either --trajectory NAME|FILE or --voltages FILE")
    if args.uncompensated and not (args.friction and args.trajectory is not None):
        raise _io.UsageError("--uncompensated needs --friction and --trajectory")
    traj = None
    if args.trajectory is not None:
        traj = _motion.motion(m, units, args)
        t_end = args.t_end if args.t_end is not None else float(traj.duration)
        voltage: Any = traj
    else:
        voltage = _io.read_rows(
            None, args.voltages, "voltage", "--voltages", tables.plain_columns(_io.VOLTS)
        )
        t_end = voltage.shape[0] * args.dt
        if args.t_end is not None and not math.isclose(args.t_end, t_end, rel_tol=1e-9):
            raise _io.UsageError(
                f"--t-end {args.t_end}: with --voltages, t_end is the rows times --dt ({t_end})"
            )
    x0 = None
    if args.x0 is not None:
        x = np.asarray(args.x0, dtype=np.float64)
        if not units.degrees:
            warn = _io.radians_warning(x[None, :6], "--x0: ")
            if warn:
                _io.error(warn)
        x0 = np.concatenate([units.pose_in(x[:6]), units.pose_in(x[6:12]), x[12:]])
    bar = _io.Progress("simulate")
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
        return _io.failed(e, units)
    finally:
        bar.close()
    q, current, volts = (np.asarray(x) for x in (r.q, r.current, r.voltage))
    table = np.column_stack([np.asarray(r.t), units.pose_out(q), current, volts])
    columns = ["t", *_io.COORDS, *(f"i{k + 1}" for k in range(6)), *_io.VOLTS]
    summary = f"status {r.status}; {len(r.t)} rows to t = {r.t[-1]:.6g} s"
    if not units.si:
        summary += f"; {units.note()}"
    # A record that is not the whole run says so in the file too.
    status = None if r.status == "ok" else f"status {r.status}: {_io.one_based(str(r.message))}"
    if traj is not None:
        err = float(np.max(np.abs(q[:, :3] - traj.sample(np.asarray(r.t))[0][:, :3])))
        summary += (
            f"; largest position error against the trajectory {err / units.scale:.3e} "
            f"{units.length}"
        )
    if args.json or args.csv or args.out is not None:
        _io.emit(args, columns, table, units=units, status=status)
        print(summary, file=sys.stderr)
    else:
        formats = ["{:>14.6f}"] + ["{:>14.6g}"] * 18
        _io.emit(args, columns, table, formats, summary, units=units, status=status)
    if interrupted:
        _io.error(f"interrupted at t = {r.t[-1]:.6g} s: the record up to there is written")
        return _io.EXIT_INTERRUPTED
    if r.status != "ok":
        _io.error(_io.one_based(str(r.message)) + _motion.radius_hint(m, units, args))
        return _io.EXIT_FAILED
    return _io.EXIT_OK
