"""The trajectories `--trajectory` names (`simulate`, `draw`): the section 9.1 circle by
name, or a CSV file of time-stamped poses."""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import Literal

import numpy as np

from .. import tables, trajectory
from .._core import HexapodError, Machine, Trajectory
from ._args import Units, positive_float
from ._io import COORDS, UsageError, error

NAMED_MOTIONS = ("circle", "circle-scurve")
"""The trajectories `--trajectory` knows by name; anything else is a CSV file of poses."""


def motion_options(p: argparse.ArgumentParser, trajectory_help: str) -> None:
    """--trajectory NAME|FILE (`trajectory_help` says what the command does with it) and the
    named circle's --radius."""
    p.add_argument("--trajectory", metavar="NAME|FILE", help=trajectory_help)
    p.add_argument(
        "--radius",
        type=positive_float,
        help="the circle's radius, in --units (default 0.40 m)",
    )


def motion(m: Machine, units: Units, args: argparse.Namespace) -> Trajectory:
    """The trajectory `--trajectory` names: the section 9.1 circle of --radius (trapezoid or
    S-curve) placed on the machine, or a CSV of time-stamped poses in the command's units."""
    name: str = args.trajectory
    if name in NAMED_MOTIONS:
        return _circle(m, name, units.radius(args.radius))
    path = Path(name)
    try:
        traj = trajectory.from_csv(path, m, units=units.length, degrees=units.degrees)
        if not units.degrees:
            q, *_ = traj.sample(np.linspace(0.0, traj.duration, 1001))
            big = np.abs(q[:, 3:]).max(axis=0)
            k = int(np.argmax(big))
            if big[k] > math.pi:
                error(
                    f"warning: --trajectory {name}: {COORDS[3 + k]} reaches {big[k]:.4g} rad "
                    f"({math.degrees(big[k]):.0f} degrees), beyond half a turn: angles are "
                    "radians unless --degrees is given"
                )
        return traj
    except FileNotFoundError:
        raise UsageError(
            f"--trajectory {name}: neither a named motion ({', '.join(NAMED_MOTIONS)}) nor a file"
        ) from None
    except (tables.TableError, OSError) as e:
        raise UsageError(f"--trajectory {e}") from None
    except HexapodError as e:
        raise UsageError(f"--trajectory {name}: {e}") from None


def radius_hint(m: Machine, units: Units, args: argparse.Namespace) -> str:
    """ "; " and `trajectory.radius_advice` when --trajectory is a named circle that does
    not fit, else ""."""
    if args.trajectory not in NAMED_MOTIONS:
        return ""
    advice = trajectory.radius_advice(m, units.radius(args.radius))
    return f"; {advice}" if advice else ""


def _circle(m: Machine, name: str, radius: float) -> Trajectory:
    """The section 9.1 tilted circle placed on the machine (centred at its home, in its
    horizontal plane tilted 30 degrees), as `hexapod study circle` places it."""
    profile: Literal["trapezoid", "scurve"] = "scurve" if name == "circle-scurve" else "trapezoid"
    return trajectory.tilted_circle(profile, m, radius=radius)
