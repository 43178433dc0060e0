"""Trajectories of the platform with exact q, qd, qdd and jerk at any time (section 9.1).

Every function returns a `hexapod.Trajectory`: `.duration` (s), `.switch_times` (the times
where its acceleration or jerk jumps), `.sample(t)` -> `(q, qd, qdd, qddd)`, each (6,) for a
float t or (N, 6) for t of shape (N,), and `.then(other)` to chain. The angles are those of
the machine the trajectory is used with.

Speed profiles: without `jerk` trapezoidal (constant acceleration; the acceleration jumps at
the switch times, so a feed-forward current jumps there too), with `jerk` the jerk-limited
"double-S" (seven segments of constant jerk; the acceleration is continuous).
"""

from __future__ import annotations

import math
from typing import Literal

from numpy.typing import ArrayLike

from ._core import Trajectory

__all__ = ["Trajectory", "circle", "dwell", "line", "tilted_circle"]

TILTED_CIRCLE = {
    "center": (0.0, 0.3, 0.0),
    "radius": 0.40,
    "e1": (1.0, 0.0, 0.0),
    "e2": (0.0, math.sin(math.radians(30.0)), math.cos(math.radians(30.0))),
    "orientation": (0.0, -math.pi / 2, 0.0),
    "speed": 0.2,
    "accel": 1.0,
    "jerk": 20.0,
}
"""The section 9.1 study's circle: centre the Ingersoll home position, radius 0.40 m, in the
X-Z plane tilted 30 degrees about X (the tilt is not in the paper), the home orientation in
z-x-z, 12 m/min, 1.0 m/s^2 and, for the jerk-limited profile, 20 m/s^3."""


def circle(
    center: ArrayLike,
    radius: float,
    e1: ArrayLike,
    e2: ArrayLike,
    orientation: ArrayLike,
    speed: float,
    accel: float,
    jerk: float | None = None,
) -> Trajectory:
    """One full turn of c + r (cos(s/r) e1 + sin(s/r) e2) (m) from rest at c + r e1, at fixed
    `orientation` (three angles, rad); `speed` m/s, `accel` m/s^2, `jerk` m/s^3 or None for
    the trapezoidal profile. `e1`, `e2` must be orthonormal."""
    return Trajectory.circle(center, radius, e1, e2, orientation, speed, accel, jerk)


def line(
    q_start: ArrayLike, q_end: ArrayLike, speed: float, accel: float, jerk: float | None = None
) -> Trajectory:
    """From pose `q_start` to `q_end` (6,): the position along the segment, the angles
    linearly, timed over the distance in m (for a pure rotation, over the angle distance in
    rad) with `speed`, `accel` and optional `jerk`."""
    return Trajectory.line(q_start, q_end, speed, accel, jerk)


def dwell(q: ArrayLike, duration: float) -> Trajectory:
    """Rest at pose `q` (6,) for `duration` s."""
    return Trajectory.dwell(q, duration)


def tilted_circle(
    profile: Literal["trapezoid", "scurve"] = "trapezoid", **overrides: object
) -> Trajectory:
    """The section 9.1 circle (see `TILTED_CIRCLE`), with the trapezoidal profile of the
    paper or the jerk-limited "scurve"; any of its keys may be overridden."""
    if profile not in ("trapezoid", "scurve"):
        raise ValueError(f'profile: expected "trapezoid" or "scurve", got {profile!r}')
    unknown = set(overrides) - set(TILTED_CIRCLE)
    if unknown:
        raise ValueError(f"unknown argument(s) {sorted(unknown)}; known: {sorted(TILTED_CIRCLE)}")
    args = {**TILTED_CIRCLE, **overrides}
    jerk = args["jerk"] if profile == "scurve" else None
    return Trajectory.circle(
        args["center"],  # type: ignore[arg-type]
        args["radius"],  # type: ignore[arg-type]
        args["e1"],  # type: ignore[arg-type]
        args["e2"],  # type: ignore[arg-type]
        args["orientation"],  # type: ignore[arg-type]
        args["speed"],  # type: ignore[arg-type]
        args["accel"],  # type: ignore[arg-type]
        jerk,  # type: ignore[arg-type]
    )
