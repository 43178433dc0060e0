"""Trajectories of the platform with exact q, qd, qdd and jerk at any time (section 9.1).

Every function returns a `hexapod.Trajectory`: `.duration` (s), `.switch_times` (the times
where its acceleration or jerk jumps), `.sample(t)` -> `(q, qd, qdd, qddd)`, each (6,) for a
float t or (N, 6) for t of shape (N,), and `.then(other)` to chain. The angles are those of
the machine the trajectory is used with.

Speed profiles: without `jerk` trapezoidal (constant acceleration; the acceleration jumps at
the switch times, so a feed-forward current jumps there too), with `jerk` the jerk-limited
"double-S" (seven segments of constant jerk; the acceleration is continuous).

Your own motion: `from_samples(t, q)` (arrays) or `from_csv(path)` (a CSV file) gives the
quintic spline through time-stamped poses, at rest with zero acceleration at both ends and
with continuous jerk in between (docs/model.md, "Trajectories from samples").
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike

from . import _core, tables
from ._core import HexapodError, Machine, Trajectory

__all__ = [
    "Trajectory",
    "circle",
    "circle_on",
    "dwell",
    "from_csv",
    "from_samples",
    "largest_circle_radius",
    "line",
    "radius_advice",
    "tilted_circle",
]

TILTED_CIRCLE: dict[str, Any] = dict(_core.tilted_circle_placement())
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
    rad) with `speed`, `accel` and optional `jerk`. When the line also moves, the limits
    are the position's: the angle rates follow in proportion and are not limited."""
    return Trajectory.line(q_start, q_end, speed, accel, jerk)


def dwell(q: ArrayLike, duration: float) -> Trajectory:
    """Rest at pose `q` (6,) for `duration` s."""
    return Trajectory.dwell(q, duration)


def from_samples(t: ArrayLike, q: ArrayLike) -> Trajectory:
    """The trajectory through the poses `q` (N, 6) at the times `t` (N,), s: per coordinate
    the quintic spline with a knot at every sample, which passes through every sample
    exactly and starts and ends at rest with zero acceleration (qd = qdd = 0 at the first and
    last sample). It is C4 (q, qd, qdd and the jerk are continuous), so it has no switch
    times and its feed-forward voltage does not jump; a simulation from rest starts on it.
    Its time 0 is `t[0]`; before and after the samples it rests at the first and last pose.

    `t` must be finite and strictly increasing (the error names the first index that is
    not), N >= 2. The angles are splined as given, so unwrap them first if they wrap
    (`q[:, 3:] = np.unwrap(q[:, 3:], axis=0)`): a jump of 2 pi between two samples is a full
    turn between them. If the motion does not start or end at rest, the spline still does,
    overshooting near the ends; between samples a jagged or noisy motion is followed with
    the wiggles of any interpolating spline (smooth or resample it first). Building takes
    linear time (about 0.13 ms per 1000 samples) and is done once; a sample is a binary
    search and a polynomial (about 0.15 us), a small part of a feed-forward evaluation."""
    return Trajectory.from_samples(t, q)


def from_csv(
    path: str | os.PathLike[str],
    machine: Machine | None = None,
    *,
    units: str = "m",
    degrees: bool = False,
) -> Trajectory:
    """`from_samples` through the time-stamped poses of the CSV file `path`: a header
    naming the time `t` (or `time`, s) and the pose's columns `X`, `Y`, `Z` (in `units`: m,
    mm or in) and `a1`, `a2`, `a3` (rad, or degrees with `degrees=True`, in `machine`'s
    angle convention; the header may also use its angles' names, e.g. phi, theta, psi for
    the default z-x-z, or roll, pitch, yaw for `"xyz"`), in any case and order, other
    columns ignored; then one row per sample, times increasing. Without a header the rows
    must be exactly t, X, Y, Z, a1, a2, a3. Lines starting with `#` are skipped
    (`hexapod.tables` reads the file, as the command line does). The trajectory is SI.

    Raises `OSError` when the file cannot be read and `hexapod.tables.TableError` (a
    `HexapodError`) naming the file, the row and the column when it is not such a table,
    including times that do not increase."""
    if units not in tables.LENGTH_UNITS:
        raise _bad("units", f"expected one of {', '.join(tables.LENGTH_UNITS)}, got {units!r}")
    where = os.fspath(path)
    try:
        text = Path(path).read_text(encoding="utf-8-sig")
    except UnicodeDecodeError:
        raise tables.TableError(f"{where}: not a text file (not UTF-8)") from None
    orientation = "ZXZ" if machine is None else machine.orientation
    columns = {**tables.TIME, **tables.pose_columns(orientation)}
    rows, lines = tables.read_located(text, where, columns)
    t = rows[:, 0]
    if len(t) < 2:
        raise tables.TableError(f"{where}: {len(t)} sample; a trajectory needs at least 2 rows")
    # Said here, by the file's line, rather than by the core's index into t.
    back = np.flatnonzero(np.diff(t) <= 0.0)
    if back.size:
        k = int(back[0]) + 1
        raise tables.TableError(
            f"{where}: {lines[k]}: column t: the times must increase, "
            f"got {float(t[k - 1])!r} then {float(t[k])!r}"
        )
    q = rows[:, 1:]
    q[:, :3] *= tables.LENGTH_UNITS[units]
    if degrees:
        q[:, 3:] *= math.pi / 180.0
    return Trajectory.from_samples(t, q)


def _bad(argument: str, message: str) -> HexapodError:
    """A `HexapodError` naming `argument`, as the core's own argument errors are."""
    err = HexapodError(f"{argument}: {message}")
    err.argument = argument
    return err


def circle_on(machine: Machine, radius: float = 0.40) -> dict[str, Any]:
    """The section 9.1 circle placed on `machine`: centred at its home position, at its home
    orientation, in its horizontal plane (normal to gravity) tilted 30 degrees about world X
    (about world Y if gravity is along X), radius `radius` m. Returns the `center`,
    `radius`, `e1`, `e2` and `orientation` keys of `TILTED_CIRCLE`; for the Ingersoll
    machine (Y up, home at (0, 0.3, 0)) they are `TILTED_CIRCLE`'s exactly. (Computed by
    the core, where the circle is defined once.)"""
    placed = _core.tilted_circle_placement(machine, radius)
    return {k: placed[k] for k in ("center", "radius", "e1", "e2", "orientation")}


def largest_circle_radius(machine: Machine, upto: float = 0.40, points: int = 3600) -> float:
    """The largest radius (m, at most `upto`; to 0.01 %, then rounded down to three
    significant digits) of the section 9.1 circle placed on `machine`
    (`circle_on`) whose every point, at `points` angles, keeps the
    struts within the stroke; 0 if home itself is outside. The trajectory's feed-forward and
    `Machine.feedforward` do not check the stroke; this tells, before a simulation stops
    there, what fits: `tilted_circle("scurve", m, radius=largest_circle_radius(m))`."""
    angle = np.linspace(0.0, 2.0 * math.pi, points, endpoint=False)

    def fits(r: float) -> bool:
        c = circle_on(machine, r)
        rim = np.outer(np.cos(angle), c["e1"]) + np.outer(np.sin(angle), c["e2"])
        q = np.column_stack([c["center"] + r * rim, np.tile(c["orientation"], (points, 1))])
        lengths = machine.ik(q, check_limits=False)
        lo, hi = machine.stroke
        return bool(np.all((lengths >= lo) & (lengths <= hi)))

    if fits(upto):
        return upto
    lo, hi = 0.0, upto
    if not fits(0.0):
        return 0.0
    while hi - lo > 1e-4 * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if fits(mid) else (lo, mid)
    if lo < 1e-9 * upto:  # home is on the stroke's edge: nothing of any size fits
        return 0.0
    scale = 10.0 ** (math.floor(math.log10(lo)) - 2)
    return math.floor(lo / scale) * scale


def radius_advice(machine: Machine, radius: float) -> str:
    """ "" if the section 9.1 circle of `radius` m fits `machine`'s stroke, else the words
    that say so and what fits (`largest_circle_radius`), for an error message."""
    fits = largest_circle_radius(machine, radius)
    if fits >= radius:
        return ""
    if fits == 0.0:
        return f"the circle of radius {radius:g} m does not fit: home is on the stroke's edge"
    return f"the circle of radius {radius:g} m does not fit, the largest that does is {fits:g} m"


def tilted_circle(
    profile: Literal["trapezoid", "scurve"] = "trapezoid",
    machine: Machine | None = None,
    **overrides: object,
) -> Trajectory:
    """The section 9.1 circle (see `TILTED_CIRCLE`), with the trapezoidal profile of the
    paper or the jerk-limited "scurve". Without `machine` it is placed on the Ingersoll
    machine (its home); with `machine`, at that machine's home, orientation and horizontal
    plane (`circle_on`), as `hexapod study circle --machine` places it. Any of
    `TILTED_CIRCLE`'s keys may be overridden, e.g. `radius=0.02` for a small machine."""
    if profile not in ("trapezoid", "scurve"):
        raise _bad("profile", f'expected "trapezoid" or "scurve", got {profile!r}')
    unknown = set(overrides) - set(TILTED_CIRCLE)
    if unknown:
        raise _bad(
            sorted(unknown)[0],
            f"unknown argument(s) {sorted(unknown)}; known: {sorted(TILTED_CIRCLE)}",
        )
    placed = circle_on(machine) if machine is not None else {}
    args = {**TILTED_CIRCLE, **placed, **overrides}
    jerk = args["jerk"] if profile == "scurve" else None
    return Trajectory.circle(
        args["center"],
        args["radius"],
        args["e1"],
        args["e2"],
        args["orientation"],
        args["speed"],
        args["accel"],
        jerk,
    )
