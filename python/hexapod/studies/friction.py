"""The section 10.1 study (Fig. 10): actuator forces along the tilted circle with and
without Coulomb friction in the spherical joints.

`friction_study(machine)` evaluates the rigid-body inverse dynamics (eq. 78: no drive
dynamics, as in the paper) along the trapezoidal tilted circle of section 9.1, frictionless
and with friction (`Machine.inverse_dynamics(..., friction=True)`, eqs. 97-111), and
measures the paper's reading of Fig. 10: that friction raises the forces where the platform
moves up and lowers them where it moves down. `write_csv`, `plot_fig10` and
`format_summary` save and tabulate it; `hexapod study friction` does all three.

Why the reading can only hold in aggregate: friction always costs power, so
`sum_i (F_i - F0_i) ldot_i = -P_friction >= 0` at every instant (checked here at every
sample), and that is the only sign-definite statement about the change of the forces. Each
strut's change is the sum of the friction moments of all twelve joints mapped through the
Jacobian, and each moment opposes its ball's rotation, which follows the strut's swing, not
the platform's vertical motion; so the sign of a single strut's change need not follow
"up" or "down". The study splits the change into the part of the torques along each
joint's slip axis (the part that does work) and the rest, to show which dominates.

The paper's "about 0.3 kN" is a number about the paper's machine on the paper's circle, so
the study compares with it (and reruns for the ball radius and the mu that would give it)
only there: `papers_setup` says whether a run is that setup, and why not.

Where the friction fixed point cannot converge (the friction moments, up to
`r mu / sqrt(1 + mu^2)` per newton of reaction, too large against the machine's lever arms:
0.082 m on the default machine along the circle, i.e. balls up to 0.82 m at mu = 0.1), the
study measures that bound and raises `FrictionRangeError` saying so and, for a value that
looks like a slip of unit (`ball_radius = 15`, meant as mm), what was probably meant.
"""

from __future__ import annotations

import math
import os
import warnings
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from .. import tables
from .._core import HexapodError, Machine, MachineWarning, MissingTableError, NotConvergedError
from ..pictures import force_unit
from ..trajectory import Trajectory, circle_on, tilted_circle
from .circle import _check_stroke, _table, samples_error

__all__ = [
    "MAX_SAMPLES",
    "PAPER_PEAK",
    "PAPER_RADIUS",
    "SAMPLES_WHY",
    "FrictionRangeError",
    "FrictionStudy",
    "csv_columns",
    "format_summary",
    "friction_limit",
    "friction_study",
    "papers_setup",
    "plot_fig10",
    "write_csv",
]

Array = NDArray[np.float64]
Profile = Literal["trapezoid", "scurve"]

PAPER_PEAK = 300.0
"""The largest force change the paper reports for Fig. 10, N ("about 0.3 KN")."""

PAPER_RADIUS = 0.40
"""The radius of the paper's circle (section 9.1, reused in 10.1), m."""

MAX_SAMPLES = 20_000
"""The most samples `friction_study` takes (`hexapod study friction --samples`)."""

SAMPLES_WHY = (
    "20000 already sample the paper's 12.8 s circle every 0.64 ms, where the forces change "
    "smoothly, and each sample solves seven friction fixed points"
)
"""Why `MAX_SAMPLES` is the cap, as the error over it says."""


@dataclass(frozen=True, eq=False)
class FrictionStudy:
    """The Fig. 10 study along one circle. Arrays are (N, 6), struts in columns, except the
    per-sample series (N,); SI units, angles in degrees."""

    machine_name: str
    profile: str
    radius: float
    """Circle radius (m)."""
    duration: float
    """Duration of the motion (s)."""
    coefficient: float
    """Coulomb coefficient mu of the spherical joints."""
    ball_radius: float
    """Ball radius r (m)."""
    t: Array
    """Times (s), (N,), strictly inside the motion."""
    angle: Array
    """Position on the circle (deg, 0 at the start, increasing along the path), (N,)."""
    vertical_speed: Array
    """The platform's speed against gravity (m/s), (N,): > 0 moving up."""
    force_frictionless: Array
    """Actuator forces F (N) with frictionless joints."""
    force_friction: Array
    """Actuator forces F (N) with joint friction."""
    difference: Array
    """`force_friction - force_frictionless` (N)."""
    working: Array
    """The part of `difference` due to the torque components along each joint's slip axis
    (the components that do work); the rest comes from the components normal to it."""
    ldot: Array
    """Strut rates (m/s)."""
    friction_power: Array
    """Friction power sum tau . omega_r over the twelve joints (W, <= 0), (N,)."""
    supplied_power: Array
    """`sum_i difference_i ldot_i` (W), (N,): equals `-friction_power`."""
    iterations: NDArray[np.int64]
    """Fixed-point iterations per sample, (N,)."""
    cruise: tuple[float, float]
    """Start and end of the constant-speed part (s)."""
    peak: Array
    """max |difference| per strut (N), (6,)."""
    peak_time: Array
    """When it occurs (s), (6,)."""
    peak_angle: Array
    """Where on the circle (deg), (6,)."""
    raised_up: Array
    """Per strut, the share of the constant-speed samples moving up where friction raises
    |F| (the paper's reading), (6,)."""
    lowered_down: Array
    """Per strut, the share of the constant-speed samples moving down where friction
    lowers |F|, (6,)."""
    papers_setup: str | None
    """None when the run is the paper's setup (`papers_setup`): the paper's machine and
    circle, where the 0.3 kN comparison below is made; else why it is not, and the three
    numbers below are NaN."""
    ball_radius_for_paper: float
    """The ball radius (m) at this mu whose peak change is the paper's 0.3 kN."""
    peak_at_that_radius: float
    """The largest change (N) found with that radius (a check of the scaling); NaN where
    the friction fixed point does not converge with balls that large."""
    coefficient_for_paper: float
    """The mu at this ball radius whose peak change is 0.3 kN (NaN if none up to 3)."""
    coefficient_for_paper_why: str
    """Why `coefficient_for_paper` is NaN ("" when it is not)."""


def reading(raised_up: float, lowered_down: float) -> str:
    """The verdict on the paper's reading for one strut: "holds" when friction raises |F|
    on at least two thirds of the way up and lowers it on two thirds of the way down,
    "reversed" when it does the opposite on two thirds of both, "unclear" otherwise."""
    if raised_up >= 2 / 3 and lowered_down >= 2 / 3:
        return "holds"
    if raised_up <= 1 / 3 and lowered_down <= 1 / 3:
        return "reversed"
    return "unclear"


def _with_friction(
    machine: Machine,
    coefficient: float,
    ball_radius: float,
    max_iterations: int | None = None,
    quiet: bool = True,
) -> Machine:
    """`machine` with its [friction] table's mu, ball radius (and cap) replaced. `quiet`:
    without the `MachineWarning` of implausible numbers, for the study's own reruns and
    bisections (the user's numbers are warned about once, when they are first applied)."""
    table: dict[str, Any] = {"coefficient": coefficient, "ball_radius": ball_radius}
    if max_iterations is not None:
        table["max_iterations"] = max_iterations
    if not quiet:
        return machine.replace(friction=table)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", MachineWarning)
        return machine.replace(friction=table)


def _samples(
    machine: Machine, profile: Profile, samples: int, radius: float
) -> tuple[dict[str, Any], Trajectory, Array, Array, Array, Array]:
    geometry = circle_on(machine, radius)
    traj = tilted_circle(profile, **geometry)
    t = np.linspace(0.0, float(traj.duration), samples + 2)[1:-1]
    q, qd, qdd, _ = traj.sample(t)  # the rigid-body study needs no [actuator]
    _check_stroke(machine, t, q, radius)
    return geometry, traj, t, q, qd, qdd


def _forces(
    machine: Machine, q: Array, qd: Array, qdd: Array, progress: Callable[[float], object]
) -> tuple[Array, Array, Array, NDArray[np.int64]]:
    """F with friction, its working part, the friction power and the iteration counts,
    sample by sample, with `progress` told the fraction of the samples done."""
    n = q.shape[0]
    force = np.empty((n, 6))
    working = np.empty((n, 6))
    power = np.empty(n)
    iterations = np.empty(n, dtype=np.int64)
    eye = np.eye(6)
    zero = np.zeros(6)
    # The slips are kinematic: read them where friction is off (mu = 0), so that the maps
    # need no fixed point of their own at the made-up states qd = e_j.
    table = machine.friction
    assert table is not None
    kinematic = _with_friction(machine, 0.0, float(table["ball_radius"]))
    every = max(1, n // 100)
    for k in range(n):
        if k % every == 0:
            progress(k / n)
        d = machine.inverse_dynamics_details(q[k], qd[k], qdd[k], friction=True)
        assert d.friction_power is not None  # set with friction=True
        assert d.iterations is not None
        force[k] = d.F
        power[k] = d.friction_power
        iterations[k] = d.iterations
        # The slip maps d(omega_r)/d(qd) (the slips are linear in qd).
        maps = [
            kinematic.inverse_dynamics_details(q[k], eye[j], zero, friction=True) for j in range(6)
        ]
        t_f = np.zeros(6)
        for torque, slip in (
            ("friction_platform", "slip_platform"),
            ("friction_base", "slip_base"),
        ):
            w = np.asarray(getattr(d, slip))
            norm = np.linalg.norm(w, axis=1, keepdims=True)
            s = np.divide(w, norm, out=np.zeros_like(w), where=norm > 0)
            along = np.sum(np.asarray(getattr(d, torque)) * s, axis=1, keepdims=True) * s
            g = np.stack([np.asarray(getattr(mj, slip)) for mj in maps], axis=-1)  # (6, 3, 6)
            t_f -= np.einsum("ixj,ix->j", g, along)  # virtual work: T_f = -sum G^T tau
        working[k] = np.linalg.solve(machine.jacobian_inv(q[k]).T, t_f)  # J^T T_f
    return force, working, power, iterations


def _peak(
    machine: Machine, profile: Profile, samples: int, radius: float, mu: float, r: float
) -> float:
    # The sweep reaches mu ~ 1.7, where a rare state whose reaction sits at the clamp's
    # edge needs some 100 iterations (the default cap is 50).
    m = _with_friction(machine, mu, r, max_iterations=1000)
    _, _, _, q, qd, qdd = _samples(m, profile, samples, radius)
    f0 = m.inverse_dynamics(q, qd, qdd)
    return float(np.max(np.abs(m.inverse_dynamics(q, qd, qdd, friction=True) - f0)))


def papers_setup(machine: Machine, radius: float) -> str | None:
    """None when a study on `machine` along the circle of `radius` (m) is the paper's
    section 10.1 setup, else why not. The paper's setup: the joint centres of its Tables I
    and II (`Machine.ingersoll()`'s), spherical joints at both ends of every strut (section
    10 assumes them), its gravity (9.81 m/s^2 along -Y) and home (0, 0.3, 0) with the
    platform level, and its 0.40 m circle. The mass properties and the friction table may
    be anyone's: the paper gives none, only mu = 0.1, and the study's reruns find the ball
    radius and the mu its 0.3 kN needs."""
    paper = Machine.ingersoll()
    joints = sorted(set(machine.joints))
    if joints != ["SS"]:
        return (
            f"the machine's struts are {'/'.join(joints)}, not the S-S (spherical joints at "
            "both ends) of the paper's section 10"
        )
    for name, mine, theirs in (
        ("platform joints", machine.platform_points, paper.platform_points),
        ("base joints", machine.base_points, paper.base_points),
    ):
        if np.shape(mine) != np.shape(theirs) or not np.allclose(mine, theirs, rtol=0, atol=1e-9):
            table = "I" if name.startswith("platform") else "II"
            return f"the machine's {name} are not those of the paper's Table {table}"
    if not np.allclose(machine.gravity, paper.gravity, rtol=0, atol=1e-9):
        return "the machine's gravity is not the paper's (0, -9.81, 0) m/s^2"
    home, paper_home = np.asarray(machine.home), np.asarray(paper.home)
    if not (
        np.allclose(home[:3], paper_home[:3], rtol=0, atol=1e-9)
        and np.allclose(machine.rotation(home), paper.rotation(paper_home), rtol=0, atol=1e-9)
    ):
        return "the machine's home is not the paper's (0, 0.3, 0), platform level"
    if abs(radius - PAPER_RADIUS) > 1e-12:
        return f"the circle's radius is {radius:g} m, not the paper's {PAPER_RADIUS:g} m"
    return None


def _moment_arm(mu: float, r: float) -> float:
    """r mu / sqrt(1 + mu^2): the largest friction moment per newton of reaction (eqs.
    101-102, |F| = mu |R| / sqrt(1 + mu^2) at the ball's surface)."""
    return r * mu / math.sqrt(1.0 + mu * mu)


def friction_limit(
    machine: Machine,
    coefficient: float,
    q: Any,
    qd: Any,
    qdd: Any,
    fails: float,
    progress: Callable[[float], object] | None = None,
) -> float:
    """The largest ball radius (m, to 1 %) at `coefficient` for which the friction fixed
    point converges (within 1000 iterations) at every state of the batch (q, qd, qdd),
    given a radius `fails` (m) at which it does not: halving from `fails` until it
    converges, then bisecting. A dozen batch evaluations; `progress` is told the fraction
    of them done."""
    q, qd, qdd = (np.asarray(x, dtype=np.float64) for x in (q, qd, qdd))
    steps = 0

    def converges(r: float) -> bool:
        nonlocal steps
        steps += 1
        if progress is not None:
            progress(min(steps / 12, 1.0))
        return _converges(machine, coefficient, r, q, qd, qdd)

    hi, lo = fails, fails / 2
    while not converges(lo):
        hi, lo = lo, lo / 2
        if lo < 1e-9 * fails:  # nothing converges: not a matter of the ball radius
            return 0.0
    while hi - lo > 0.01 * lo:
        mid = 0.5 * (lo + hi)
        if converges(mid):
            lo = mid
        else:
            hi = mid
    return lo


class FrictionRangeError(NotConvergedError):
    """The friction fixed point does not converge because the friction moments are too
    large for the machine: `r mu / sqrt(1 + mu^2)` (`moment_arm`, m) is past `limit`, the
    largest with which it converges on this machine along this circle (`largest_ball_radius`
    at this mu). `meant` is what the numbers probably were meant to be, as (the key,
    "coefficient" or "ball_radius", and its value), or None; `at_time` the first sample
    (s) that failed. `describe(names)` words it with the names the caller knows the two
    numbers by (the study's arguments, the command's options, the machine file's keys).
    `iterations` and `residual` are those of the fixed point that failed."""

    coefficient: float
    ball_radius: float
    moment_arm: float
    limit: float
    largest_ball_radius: float
    at_time: float
    machine_name: str
    meant: tuple[str, float] | None

    def describe(self, names: Mapping[str, str]) -> str:
        """The message, `names["coefficient"]` and `names["ball_radius"]` the templates of
        the two numbers as the caller gives them ("ball_radius={}", "--ball-radius {}")."""
        mu, r = self.coefficient, self.ball_radius
        text = (
            f"the joint friction fixed point does not converge at t = {self.at_time:.4f} s "
            f"with mu = {mu:g} and {r:g} m balls: r mu/sqrt(1 + mu^2) = {self.moment_arm:.3g} m "
            f"is past the {self.limit:.3g} m up to which it converges on this machine along "
            f"this circle (at mu = {mu:g}: balls up to {self.largest_ball_radius:.3g} m); "
            "the friction moments are then too large for the struts' lever arms"
        )
        if self.meant is None:
            return text
        key, value = self.meant
        meant = names[key].format(f"{value:g}")
        if key == "ball_radius":
            given = names[key].format(f"{r:g}")
            return f"{text}. {given} is {r:g} m; {r:g} mm is {meant}"
        given = names[key].format(f"{mu:g}")
        return f"{text}. {given} is mu = {mu:g}; {mu:g} % is {meant}"


def _range_error(
    failed: NotConvergedError,
    machine: Machine,
    mu: float,
    r: float,
    t: Array,
    q: Array,
    qd: Array,
    qdd: Array,
    row: int,
    names: Mapping[str, str],
    progress: Callable[[float], object] | None,
) -> HexapodError | None:
    """The `FrictionRangeError` for a fixed point that failed at sample `row` with mu and
    r, or None when it is not about the range (it converges there with more iterations)."""
    if _converges(machine, mu, r, q[row], qd[row], qdd[row]):
        return None
    largest = friction_limit(machine, mu, q, qd, qdd, r, progress)
    limit = _moment_arm(mu, largest)
    meant: tuple[str, float] | None = None
    if r >= 1.0 and _moment_arm(mu, r / 1e3) < limit:  # metres for millimetres
        meant = ("ball_radius", r / 1e3)
    elif mu > 1.0 and _moment_arm(mu / 100.0, r) < limit:  # a percentage
        meant = ("coefficient", mu / 100.0)
    err = FrictionRangeError("")
    err.coefficient, err.ball_radius, err.moment_arm = mu, r, _moment_arm(mu, r)
    err.limit, err.largest_ball_radius, err.at_time = limit, largest, float(t[row])
    err.machine_name, err.meant = machine.name, meant
    err.iterations, err.residual = failed.iterations, failed.residual
    err.args = (err.describe(names),)
    return err


def _converges(machine: Machine, mu: float, r: float, q: Array, qd: Array, qdd: Array) -> bool:
    m = _with_friction(machine, mu, r, max_iterations=1000)
    try:
        m.inverse_dynamics(q, qd, qdd, friction=True)
    except NotConvergedError:
        return False
    return True


def friction_study(
    machine: Machine,
    profile: Profile = "trapezoid",
    samples: int = 801,
    radius: float = PAPER_RADIUS,
    coefficient: float | None = None,
    ball_radius: float | None = None,
    progress: Callable[[float], object] | None = None,
) -> FrictionStudy:
    """Run the Fig. 10 study on `machine` (mass properties and `[friction]` needed, or give
    `coefficient` and `ball_radius`, which override its table; no `[actuator]`): the
    rigid-body actuator forces along the tilted circle of section 9.1 (radius `radius` m,
    0.2 m/s; see `hexapod.studies.circle.circle_study`) at `samples` uniform times strictly
    inside the motion (2 to `MAX_SAMPLES`), frictionless and with joint friction. On the
    paper's setup (`papers_setup`) it also finds the ball radius and the mu that would give
    the paper's 0.3 kN, by reruns; elsewhere it skips them and says why
    (`FrictionStudy.papers_setup`).

    Raises `StrutOutOfRangeError` if the circle leaves the stroke, `FrictionRangeError` (a
    `NotConvergedError`) when mu and the ball radius are past what the friction fixed
    point handles on this machine (saying the bound and, for a slip of unit, what was
    probably meant), another `NotConvergedError` if a fixed point fails otherwise, another
    `HexapodError` at a singularity, `MissingTableError` without the tables, `ValueError`
    for `samples` out of range.

    `progress`, a callable, is called with the fraction done (0 to 1): the samples, then
    (on the paper's setup) the reruns, which take the second half; an exception it raises
    stops the study."""
    problem = samples_error(samples, MAX_SAMPLES, SAMPLES_WHY)
    if problem is not None:
        raise ValueError(f"samples: {problem}")
    table = machine.friction
    if table is None and (coefficient is None or ball_radius is None):
        err = MissingTableError(
            "friction_study needs the machine's [friction] table, or both coefficient and "
            "ball_radius"
        )
        err.table, err.method = "[friction]", "friction_study"
        raise err
    names = {
        "coefficient": "coefficient={}"
        if coefficient is not None
        else "[friction] coefficient = {}",
        "ball_radius": "ball_radius={}"
        if ball_radius is not None
        else "[friction] ball_radius = {}",
    }
    if coefficient is not None or ball_radius is not None:
        machine = _with_friction(
            machine,
            float(coefficient if coefficient is not None else table["coefficient"]),  # type: ignore[index]
            float(ball_radius if ball_radius is not None else table["ball_radius"]),  # type: ignore[index]
            quiet=False,
        )
    table = machine.friction
    assert table is not None
    mu, r = float(table["coefficient"]), float(table["ball_radius"])
    setup = papers_setup(machine, radius)
    share = 1.0 if setup is not None else 0.5  # of the progress, for the samples

    geometry, traj, t, q, qd, qdd = _samples(machine, profile, samples, radius)
    duration = float(traj.duration)
    f0 = machine.inverse_dynamics(q, qd, qdd)
    report = progress if progress is not None else (lambda fraction: None)
    try:  # one batch first: a fixed point that fails names its row
        machine.inverse_dynamics(q, qd, qdd, friction=True)
    except NotConvergedError as e:
        row = int(getattr(e, "row", None) or 0)
        wider = _range_error(e, machine, mu, r, t, q, qd, qdd, row, names, report)
        if wider is None:
            raise
        raise wider from None
    f1, working, power, iterations = _forces(machine, q, qd, qdd, lambda x: report(share * x))
    reruns = 0

    def peak_at(mu: float, r: float) -> float:
        nonlocal reruns
        report(min(0.5 + 0.5 * reruns / _RERUNS, 0.99))
        reruns += 1
        return _peak(machine, profile, samples, radius, mu, r)

    diff = f1 - f0
    ldot = np.einsum("nij,nj->ni", machine.jacobian_inv(q), qd)

    center = np.asarray(geometry["center"])
    e1, e2 = np.asarray(geometry["e1"]), np.asarray(geometry["e2"])
    rel = q[:, :3] - center
    angle = np.degrees(np.unwrap(np.arctan2(rel @ e2, rel @ e1)))
    angle = angle - angle[0] + math.degrees(math.atan2(rel[0] @ e2, rel[0] @ e1)) % 360.0
    g = np.asarray(machine.gravity, dtype=np.float64)
    vertical = qd[:, :3] @ (-g / np.linalg.norm(g))

    # The constant-speed part from the profile's own switch times (the samples skip them).
    switches = np.asarray(traj.switch_times, dtype=np.float64)
    speed = np.linalg.norm(traj.sample(switches)[1][:, :3], axis=1)
    top = speed >= (1.0 - 1e-9) * speed.max()
    cruise = (float(switches[top].min()), float(switches[top].max()))
    at_speed = (t >= cruise[0]) & (t <= cruise[1])
    grows = np.abs(f1) > np.abs(f0)
    up = at_speed & (vertical > 0)
    down = at_speed & (vertical < 0)
    raised = grows[up].mean(axis=0) if up.any() else np.full(6, np.nan)
    lowered = (~grows[down]).mean(axis=0) if down.any() else np.full(6, np.nan)

    where = np.argmax(np.abs(diff), axis=0)
    peak = np.abs(diff)[where, np.arange(6)]
    r_paper = check = mu_paper = math.nan
    mu_why = "not tested: not the paper's setup"
    if setup is None:
        # The paper's 0.3 kN: the change scales with r at fixed reactions; check by a rerun.
        r_paper = r * PAPER_PEAK / float(peak.max()) if peak.max() > 0 else math.inf
        try:
            check = peak_at(mu, r_paper) if math.isfinite(r_paper) else math.nan
        except HexapodError:
            # Balls past what the friction fixed point handles: the comparison is NaN, not
            # the study's end.
            check = math.nan
        mu_paper, mu_why = _coefficient_for(lambda m: peak_at(m, r), mu, float(peak.max()))
    report(1.0)

    return FrictionStudy(
        machine_name=machine.name,
        profile=profile,
        radius=radius,
        duration=duration,
        coefficient=mu,
        ball_radius=r,
        t=t,
        angle=angle,
        vertical_speed=vertical,
        force_frictionless=f0,
        force_friction=f1,
        difference=diff,
        working=working,
        ldot=ldot,
        friction_power=power,
        supplied_power=np.sum(diff * ldot, axis=1),
        iterations=iterations,
        cruise=cruise,
        peak=peak,
        peak_time=t[where],
        peak_angle=angle[where],
        raised_up=raised,
        lowered_down=lowered,
        papers_setup=setup,
        ball_radius_for_paper=r_paper,
        peak_at_that_radius=check,
        coefficient_for_paper=mu_paper,
        coefficient_for_paper_why=mu_why,
    )


_RERUNS = 14
"""About how many reruns the study makes after its samples: one at the paper's ball
radius, one at mu = 3, then the bisection's (3 / 2^12 < 1e-3). For the progress bar only."""


def _coefficient_for(
    peak_at: Callable[[float], float], mu: float, peak: float
) -> tuple[float, str]:
    """The mu whose peak change `peak_at(mu)` is 0.3 kN, by bisection, and why not when NaN.
    `peak` is the change at the study's own `mu`: a larger one brackets the answer in
    [0, mu] (the change is 0 without friction), a smaller one is bracketed upward, doubling
    mu up to 10. The change grows with mu as mu / sqrt(1 + mu^2) does, so it saturates and
    may never reach 0.3 kN ("falls short"); near the fixed point's range it stops
    converging first ("out of range at mu = ...")."""
    if not peak > 0:
        return math.nan, "no change of the force to scale"
    cap = 10.0

    def at(m: float) -> float:
        # The fixed point can stall at an odd mu (a sample near zero slip) and converge on
        # either side of it: nudge before giving up.
        for k, nudge in enumerate((1.0, 1.002, 0.998)):
            try:
                return peak_at(m * nudge)
            except HexapodError:
                if k == 2:
                    raise
        return math.nan  # not reached

    try:
        if peak >= PAPER_PEAK:
            lo, hi = 0.0, mu
        else:
            lo, hi = mu, mu
            while True:
                trial = min(max(2.0 * hi, hi + 0.5), cap)
                if at(trial) >= PAPER_PEAK:
                    hi = trial
                    break
                lo = hi = trial
                if trial >= cap:
                    return math.nan, f"falls short: no mu up to {cap:g} reaches it"
        for _ in range(40):
            mid = 0.5 * (lo + hi)
            if at(mid) < PAPER_PEAK:
                lo = mid
            else:
                hi = mid
            if hi - lo < 1e-3 * hi:
                break
    except HexapodError:
        return math.nan, f"the fixed point is out of its range before 0.3 kN (above mu = {lo:.3g})"
    return 0.5 * (lo + hi), ""


def csv_columns() -> list[str]:
    """The CSV header: `t` (s), `angle` (deg), `vertical_speed` (m/s), per strut
    `F0_1..6` (frictionless, N), `F_1..6` (with friction, N), `dF_1..6` (N),
    `dF_working_1..6` (N), `ldot_1..6` (m/s), then `friction_power` (W) and
    `iterations`."""
    names = ["t", "angle", "vertical_speed"]
    for key in ("F0", "F", "dF", "dF_working", "ldot"):
        names += [f"{key}_{k + 1}" for k in range(6)]
    return [*names, "friction_power", "iterations"]


def write_csv(
    result: FrictionStudy,
    path: str | os.PathLike[str],
    progress: Callable[[float], object] | None = None,
) -> None:
    """Write `result` as CSV (columns of `csv_columns()`, SI units, 15 significant
    digits); `progress` is told the fraction of the rows written."""
    table = np.hstack(
        [
            result.t[:, None],
            result.angle[:, None],
            result.vertical_speed[:, None],
            result.force_frictionless,
            result.force_friction,
            result.difference,
            result.working,
            result.ldot,
            result.friction_power[:, None],
            result.iterations[:, None].astype(np.float64),
        ]
    )
    tables.write_csv(path, csv_columns(), table, progress=progress)


def plot_fig10(result: FrictionStudy, path: str | os.PathLike[str]) -> Any:
    """Draw Fig. 10 into `path` (PNG, or any format matplotlib infers from the suffix): per
    strut a panel of the actuator force over t (s), frictionless solid and with friction
    dashed as in the paper, and under it a panel of their difference F - F0 (which the
    paper does not draw: tens of newtons on a kilonewton scale), each in N or kN by its
    data (`hexapod.pictures.force_unit`); the stretches where the platform moves up are
    shaded. Returns the matplotlib Figure; its difference axes have the label
    "difference strut k". Needs matplotlib (ImportError otherwise)."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(11.0, 13.0), layout="constrained")
    grid = fig.subplots(6, 2, sharex=True, height_ratios=[2.0, 1.0] * 3)
    up = result.vertical_speed > 0
    unit, scale = force_unit(result.force_frictionless, result.force_friction)
    d_unit, d_scale = force_unit(result.difference)
    # Per curve: on the force's axes (0) or the difference's (1), the series and its scale, the
    # line's style, colour and width, and its label in the legend.
    with_friction = f"spherical joints with friction (mu = {result.coefficient:g})"
    curves = (
        (0, result.force_frictionless, scale, "-", "black", 1.4, "frictionless joints"),
        (0, result.force_friction, scale, "--", "tab:red", 1.4, with_friction),
        (1, result.difference, d_scale, "-", "tab:red", 1.2, "F - F0, the change friction makes"),
    )
    for k in range(6):
        ax, dax = grid[2 * (k // 2), k % 2], grid[2 * (k // 2) + 1, k % 2]
        for row, series, unit_scale, style, color, width, label in curves:
            (ax, dax)[row].plot(
                result.t, series[:, k] / unit_scale, style, color=color, lw=width, label=label
            )
        dax.axhline(0.0, color="0.5", lw=0.8, zorder=1)
        dax.set_label(f"difference strut {k + 1}")
        for a in (ax, dax):
            a.fill_between(
                result.t,
                0,
                1,
                where=up,
                transform=a.get_xaxis_transform(),
                color="0.9",
                zorder=0,
                label="platform moving up",
            )
            a.grid(True, alpha=0.3)
        ax.set_title(f"strut {k + 1}: largest change {result.peak[k]:.3g} N")
        if k % 2 == 0:
            ax.set_ylabel(f"actuator force ({unit})")
            dax.set_ylabel(f"F - F0 ({d_unit})")
        if k >= 4:
            dax.set_xlabel("t (s)")
    handles, labels = grid[0, 0].get_legend_handles_labels()
    d_handles, d_labels = grid[1, 0].get_legend_handles_labels()
    fig.legend(
        handles[:2] + d_handles[:1] + handles[2:],
        labels[:2] + d_labels[:1] + labels[2:],
        loc="outside lower center",
        ncols=4,
        frameon=False,
    )
    fig.suptitle(
        f"Fig. 10: actuator forces along the tilted circle (radius {result.radius:g} m, "
        f"{result.profile}), ball radius {result.ball_radius:g} m, machine "
        f"{result.machine_name}"
    )
    fig.savefig(path, dpi=110)
    return fig


def format_summary(result: FrictionStudy) -> str:
    """The study's numbers as text: per strut the largest change and where it occurs, the
    paper's reading tested per strut, the iteration counts, the power check, and, on the
    paper's setup only, the ball radius or mu that would give the paper's 0.3 kN (else
    one line saying why that comparison is skipped)."""
    c0, c1 = result.cruise
    lines = [
        f"Fig. 10 study: tilted circle, radius {result.radius:g} m, {result.profile} profile, "
        f'machine "{result.machine_name}", mu = {result.coefficient:g}, ball radius '
        f"{result.ball_radius:g} m",
        f"duration {result.duration:.4f} s, constant speed from {c0:.4f} s to {c1:.4f} s, "
        f"{result.t.size} samples",
        "",
    ]
    lines += _table(
        "Largest change of the actuator force with friction",
        [
            ("|F - F0| (N)", result.peak),
            ("  at t (s)", result.peak_time),
            ("  at angle (deg)", result.peak_angle),
            ("  slip-axis part (N)", np.max(np.abs(result.working), axis=0)),
        ],
    )
    lines.append(
        "(the slip-axis part: the change from the friction moments along each ball's slip "
        "axis, which do the friction work; the moments across it may add to it or cancel "
        "it, so its peak can exceed |F - F0|'s)"
    )
    lines.append("")
    lines += _table(
        "Paper's reading at constant speed: share of samples where friction",
        [
            ("raises |F| moving up", result.raised_up),
            ("lowers |F| moving down", result.lowered_down),
        ],
    )
    verdicts = [
        reading(float(a), float(b))
        for a, b in zip(result.raised_up, result.lowered_down, strict=True)
    ]
    lines.append(f"{'verdict':<22}" + "".join(f"{v:>10}" for v in verdicts))
    lines.append("")
    its = result.iterations
    lines.append(
        f"fixed-point iterations per sample: median {int(np.median(its))}, max {int(its.max())}"
    )
    balance = np.max(np.abs(result.supplied_power + result.friction_power))
    lines.append(
        f"power: friction dissipates up to {-result.friction_power.min():.3f} W; the actuators "
        f"supply it (sum dF ldot = -P_friction to {balance:.1e} W; min sum dF ldot "
        f"{result.supplied_power.min():.3e} W)"
    )
    if result.papers_setup is not None:
        lines.append(
            "the paper's 0.3 kN is not tested (nor rerun for): it is a number about the "
            f"paper's machine and circle, and here {result.papers_setup}"
        )
        return "\n".join(lines)
    rerun = (
        f"rerun: {result.peak_at_that_radius:.1f} N"
        if math.isfinite(result.peak_at_that_radius)
        else "the rerun at that radius did not converge"
    )
    mu_text = (
        f"or mu = {result.coefficient_for_paper:.2f} with {result.ball_radius:g} m balls"
        if math.isfinite(result.coefficient_for_paper)
        else f"and with {result.ball_radius:g} m balls no mu does "
        f"({result.coefficient_for_paper_why})"
    )
    lines.append(
        "the paper's machine and circle (Tables I and II, S-S struts, radius "
        f"{PAPER_RADIUS:g} m): its 0.3 kN needs a ball radius of "
        f"{result.ball_radius_for_paper:.3g} m at mu = {result.coefficient:g} ({rerun}), "
        f"{mu_text}"
    )
    return "\n".join(lines)
