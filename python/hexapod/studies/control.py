"""The control study (issues 16, 18): seven controllers in the loop on the section 9.1 tilted
circle.

`control_study(machine)` simulates the plant, the machine with Coulomb friction in its
spherical joints (its `[friction]` table: mu 0.1, 0.025 m balls on the default machine) and
an amplifier of +-80 V and +-10 A added where its `[actuator]` gives none, along the tilted
circle with the S-curve profile (`hexapod.trajectory.tilted_circle("scurve", machine)`),
sampled at 1 kHz by a 1 um encoder whose rates are backward differences, under each of:

- `pid`: PID per strut, gains from `control.Pid.designed`, without feed-forward;
- `pid_ff`: the same PID on top of the model's section 9 feed-forward voltage;
- `ct`: computed torque in task space on the frictionless model;
- `ct_fc`: computed torque with the model's joint friction (friction compensation);
- `ct_mm`, `ct_fc_mm`: the last two on a mismatched model (payload +20 %, half the
  plant's mu: 0.05 on the default machine);
- `lqr`: discrete LQR (`control.Lqr`) on the exact linearisation at home holding the
  platform, with the model's feed-forward with its friction (weights `LQR_SCALES`).

It answers what the paper's closing sentence asks: whether "friction compensation should be
an explicit objective of control", by the peak tracking error of computed torque without and
with it, on an exact and on a mismatched model (`friction_gain`,
`mismatched_friction_gain`). `write_csv`, `plot` and `format_summary` save and tabulate it;
`hexapod study control` does all three (docs/control.md).

matplotlib is optional (`pip install "hexapod[plot]"`); only `plot` imports it.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .. import control, tables
from .._core import Machine, MissingTableError, Trajectory
from ..trajectory import tilted_circle
from .circle import _check_stroke

__all__ = [
    "CONTROLLERS",
    "CT_BANDWIDTH",
    "CT_DAMPING",
    "CURRENT_MAX",
    "DT",
    "LABELS",
    "LQR_SCALES",
    "MISMATCH_FRICTION",
    "MISMATCH_PAYLOAD",
    "PERIOD",
    "PID_BANDWIDTH",
    "PID_DAMPING",
    "RESOLUTION",
    "VOLTAGE_MAX",
    "ControlRun",
    "ControlStudy",
    "control_study",
    "csv_columns",
    "duration_error",
    "format_summary",
    "plot",
    "write_csv",
]

Array = NDArray[np.float64]

CONTROLLERS = ("pid", "pid_ff", "ct", "ct_fc", "ct_mm", "ct_fc_mm", "lqr")
"""The study's controllers, in its order; these short names are the CSV's `controller`."""

LABELS = {
    "pid": "PID, no feed-forward",
    "pid_ff": "PID + model feed-forward",
    "ct": "computed torque",
    "ct_fc": "computed torque + friction comp.",
    "ct_mm": "computed torque, mismatched model",
    "ct_fc_mm": "computed torque + friction comp., mismatched",
    "lqr": "LQR + model feed-forward with friction",
}
"""What each controller is, in words."""

DT = 1e-4
"""The plant's RK4 step (s): a tenth of the controllers' period, and well inside RK4's
stability limit on the default machine's drives."""

PERIOD = 1e-3
"""The controllers' sample period (s): 1 kHz."""

RESOLUTION = 1e-6
"""The encoder's count (m): 1 um."""

VOLTAGE_MAX = 80.0
"""The amplifier's voltage limit (V) the study adds to a machine whose `[actuator]` has no
`voltage_max`: the feed-forward along the circle on the default machine peaks near 61 V."""

CURRENT_MAX = 10.0
"""The amplifier's current limit (A) the study adds where `[actuator]` has no
`current_max`: the feed-forward on the default machine peaks near 6.7 A."""

PID_BANDWIDTH = 2.0 * math.pi * 5.0
"""The PID's designed bandwidth (rad/s), 5 Hz. `Pid.designed` accepts up to 143 rad/s at
damping 0.7 on the default drive (2 zeta omega < R/L + V_a/mu), but its dominant pair
dominates only while the other two poles, at a third and two thirds of
-(R/L + V_a/mu - 2 zeta omega), are the faster: at 5 Hz the slower is 2.4 times the dominant
pair's decay rate zeta omega; past 9.1 Hz it is the slower."""

PID_DAMPING = 0.7
"""The PID's designed damping ratio."""

CT_BANDWIDTH = 2.0 * math.pi * 5.0
"""Computed torque's bandwidth per task axis (rad/s), 5 Hz: Kp = bandwidth^2, Kd = 2 zeta
bandwidth. The PID's, so that the two are compared at the same closed-loop dynamics; and
soft enough for the sensor: Kd multiplies the 1 mm/s steps of the rates differenced from a
1 um encoder at 1 kHz, and the deadbeat current loop passes them to the voltage (about
0.1 V per 1/s of Kd), which at 10 Hz and damping 1 swings the command by +-15 V sample to
sample, past the current limiter's +-R current_max band most of the time."""

CT_DAMPING = 0.7
"""Computed torque's damping ratio: the PID's."""

LQR_SCALES = (1e-4, 1e-2, 10.0, 20.0)
"""The LQR's weights by Bryson's rule, `Q = diag(1/s^2)`, `R = diag(1/u^2)`: the deviations
each weight counts as one, 0.1 mm (and 0.1 mrad) in the pose, 10 mm/s (and 10 mrad/s) in
its rates, 10 A in the currents, and 20 V in the voltage."""

MISMATCH_PAYLOAD = 0.2
"""The mismatched model's extra payload, as a share of the platform's mass and inertia,
at the platform's centre of mass."""

MISMATCH_FRICTION = 0.5
"""The mismatched model's mu, as a share of the plant's (0.05 against 0.1 on the default)."""


@dataclass(frozen=True, eq=False)
class ControlRun:
    """One controller's closed-loop run: its record's columns (one row per controller
    sample and the end; SI units) and their summary."""

    name: str
    """Short name (`CONTROLLERS`)."""
    label: str
    """What the controller is (`LABELS`)."""
    t: Array
    """Times (s), (N,)."""
    position_error: Array
    """|p - p_ref| (m), (N,)."""
    orientation_error: Array
    """Angle of R_ref^T R (rad), (N,)."""
    voltage: Array
    """Applied motor voltages (V), after the amplifier, (N, 6)."""
    current: Array
    """Motor currents (A), (N, 6)."""
    saturated: NDArray[np.uint8]
    """Per row and strut: 0 no limit, 1 voltage limit, 2 current limit, 3 both, hit during
    the sample period that starts at the row, (N, 6)."""
    status: str
    """The record's status: "ok" (the whole run), "stopped" (the plant left the model)."""
    message: str
    """Why a run stopped ("" when it did not)."""
    peak_position_error: float
    """max of `position_error` (m)."""
    rms_position_error: float
    """Root mean square of `position_error` over the rows (m)."""
    peak_orientation_error: float
    """max of `orientation_error` (rad)."""
    peak_voltage: float
    """max |voltage| over rows and struts (V; NaN for a run stopped at its start)."""
    peak_current: float
    """max |current| over rows and struts (A)."""
    samples_saturated: int
    """Rows where any strut hit a limit of the amplifier."""

    @property
    def finished(self) -> bool:
        """Whether the run reached the study's duration."""
        return self.status == "ok"


@dataclass(frozen=True, eq=False)
class ControlStudy:
    """The control study on one machine; the runs in `CONTROLLERS`'s order."""

    machine_name: str
    radius: float
    """The circle's radius (m)."""
    coefficient: float
    """The plant's mu (its `[friction]`)."""
    ball_radius: float
    """The plant's ball radius (m)."""
    motion_duration: float
    """The whole motion along the circle (s)."""
    duration: float
    """The simulated time (s): the whole motion unless shortened."""
    dt: float
    """The plant's RK4 step (s)."""
    period: float
    """The controllers' sample period (s)."""
    resolution: float
    """The encoder's count (m)."""
    voltage_max: float
    """The amplifier's voltage limit (V)."""
    current_max: float
    """The amplifier's current limit (A)."""
    amplifier_added: tuple[str, ...]
    """The `[actuator]` keys the study added (`voltage_max`, `current_max`): those the
    machine did not give."""
    feedforward_voltage: float
    """Peak |v| of the plant's own feed-forward (with its friction) over the run (V): what
    exact tracking needs of the amplifier."""
    feedforward_current: float
    """Peak |i| of that feed-forward (A)."""
    pid_bandwidth: float
    """The PID's designed bandwidth (rad/s)."""
    pid_damping: float
    pid_gains: tuple[float, float, float]
    """kp (V/m), ki (V/(m s)), kd (V s/m) of the design."""
    pid_assumptions: str
    """What the PID's design assumed (`PidDesign.assumptions`)."""
    ct_bandwidth: float
    """Computed torque's bandwidth (rad/s)."""
    ct_damping: float
    model_payload: float
    """The mismatched model's extra mass (kg)."""
    model_coefficient: float
    """The mismatched model's mu."""
    runs: dict[str, ControlRun]
    """Per controller (`CONTROLLERS`), its run; without scipy the `lqr` run is left out
    (its design needs scipy) and named in `skipped`."""
    skipped: tuple[str, ...]
    """The controllers of `CONTROLLERS` not run: `("lqr",)` when scipy is not installed."""
    friction_gain: float
    """Peak position error of `ct` over `ct_fc`'s: what friction compensation buys with
    the exact model (> 1: it lowers the error). NaN if either run did not finish."""
    mismatched_friction_gain: float
    """The same of `ct_mm` over `ct_fc_mm`."""


def duration_error(duration: float, motion: float, period: float) -> str | None:
    """What is wrong with `duration` (s) for a study of a motion `motion` s long sampled
    every `period` s; None when nothing is. The study raises it as a ValueError naming
    `duration`, the command line as a usage error naming --duration."""
    if not math.isfinite(duration) or duration <= 0:
        return f"must be finite and > 0, got {duration}"
    if duration < period:
        return f"must be at least one controller period ({period:g} s), got {duration:g}"
    if duration > motion * (1.0 + 1e-12):
        return f"at most the motion's {motion:.4f} s, got {duration:g}"
    return None


def _plant(machine: Machine) -> tuple[Machine, tuple[str, ...]]:
    """`machine` with the amplifier limits it lacks added; the keys added."""
    for table, present in (
        ("mass properties", machine.has_mass_properties),
        ("[actuator]", machine.actuator is not None),
        ("[friction]", machine.friction is not None),
    ):
        if not present:
            err = MissingTableError(
                f"control_study needs the machine's {table}: the plant is simulated with "
                "its drives and joint friction"
            )
            err.table, err.method = table, "control_study"
            raise err
    actuator = machine.actuator
    assert actuator is not None
    added = {
        key: value
        for key, value in (("voltage_max", VOLTAGE_MAX), ("current_max", CURRENT_MAX))
        if actuator.get(key) is None
    }
    if added:
        machine = machine.replace(actuator=added)
    return machine, tuple(added)


def _mismatched(plant: Machine) -> Machine:
    """The plant as a wrong model sees it: a payload of `MISMATCH_PAYLOAD` of the
    platform's mass and inertia at its centre of mass, and `MISMATCH_FRICTION` of its mu."""
    mass, com, inertia = plant.platform_mass, plant.platform_com, plant.platform_inertia
    assert mass is not None
    assert com is not None
    assert inertia is not None
    friction = plant.friction
    assert friction is not None
    return plant.replace(
        payload={
            "mass": MISMATCH_PAYLOAD * mass,
            "com": np.asarray(com, dtype=np.float64).tolist(),
            "inertia": (MISMATCH_PAYLOAD * np.asarray(inertia, dtype=np.float64)).tolist(),
        },
        friction={"coefficient": MISMATCH_FRICTION * float(friction["coefficient"])},
    )


def _controllers(
    plant: Machine,
    wrong: Machine,
    period: float,
    pid: tuple[float, float],
    ct: tuple[float, float],
    reference: Trajectory,
) -> dict[str, Any]:
    def computed_torque(model: Machine, friction: bool) -> control.ComputedTorque:
        return control.ComputedTorque(model, period, ct[0], ct[1], friction=friction)

    runs: dict[str, Any] = {
        "pid": control.Pid.designed(plant, period, *pid),
        "pid_ff": control.Pid.designed(plant, period, *pid, feedforward="model"),
        "ct": computed_torque(plant, False),
        "ct_fc": computed_torque(plant, True),
        "ct_mm": computed_torque(wrong, False),
        "ct_fc_mm": computed_torque(wrong, True),
    }
    if _has_scipy():
        pose, rate, current, voltage = LQR_SCALES
        x_op, v_op = control.holding_state(plant)
        runs["lqr"] = control.Lqr(
            plant,
            x_op,
            np.diag(np.repeat([pose, rate, current], 6) ** -2.0),
            np.diag(np.full(6, voltage**-2.0)),
            period,
            v_op=v_op,
            reference=reference,
            feedforward_friction=True,
        )
    return runs


def _has_scipy() -> bool:
    """Whether scipy imports (the LQR's design needs it; the other controllers do not)."""
    try:
        import scipy.linalg  # type: ignore[import-untyped,unused-ignore]  # noqa: F401
    except ImportError:
        return False
    return True


def _run(name: str, record: Any) -> ControlRun:
    t = np.asarray(record.t, dtype=np.float64)
    e = np.asarray(record.position_error, dtype=np.float64)
    o = np.asarray(record.orientation_error, dtype=np.float64)
    v = np.asarray(record.voltage, dtype=np.float64)
    i = np.asarray(record.current, dtype=np.float64)
    s = np.asarray(record.saturated, dtype=np.uint8)
    return ControlRun(
        name=name,
        label=LABELS[name],
        t=t,
        position_error=e,
        orientation_error=o,
        voltage=v,
        current=i,
        saturated=s,
        status=str(record.status),
        message=str(record.message or ""),
        peak_position_error=float(e.max()),
        rms_position_error=float(np.sqrt(np.mean(e * e))),
        peak_orientation_error=float(o.max()),
        peak_voltage=_peak(v),
        peak_current=_peak(i),
        samples_saturated=int(np.count_nonzero(s.any(axis=1))),
    )


def _peak(x: Array) -> float:
    """max |x| over its finite values (a run stopped at its start has no applied voltage:
    NaN there); NaN if none is."""
    finite = np.abs(x[np.isfinite(x)])
    return float(finite.max()) if finite.size else math.nan


def _gain(without: ControlRun, with_: ControlRun) -> float:
    if not (without.finished and with_.finished) or with_.peak_position_error <= 0:
        return math.nan
    return without.peak_position_error / with_.peak_position_error


def control_study(
    machine: Machine | None = None,
    *,
    duration: float | None = None,
    radius: float = 0.40,
    dt: float = DT,
    period: float = PERIOD,
    resolution: float = RESOLUTION,
    pid_bandwidth: float = PID_BANDWIDTH,
    pid_damping: float = PID_DAMPING,
    ct_bandwidth: float = CT_BANDWIDTH,
    ct_damping: float = CT_DAMPING,
    progress: Callable[[float], object] | None = None,
) -> ControlStudy:
    """Run the control study: the seven `CONTROLLERS` in the loop along the section 9.1
    tilted circle (radius `radius` m, default the paper's 0.40) with the S-curve profile on
    `machine` (default: the paper's, `Machine.ingersoll()`), as the plant with joint
    friction. Each run is
    `plant.simulate(duration, dt, controller=c, reference=circle, sensors=Sensors(
    resolution, rates="difference"), friction=True)` from the reference's start.

    The machine needs mass properties, `[actuator]` and `[friction]` (`MissingTableError`
    otherwise); the amplifier limits its `[actuator]` lacks are added: `VOLTAGE_MAX`,
    `CURRENT_MAX` (`ControlStudy.amplifier_added` says which). A circle that leaves the
    stroke raises `StrutOutOfRangeError` with the largest radius that fits, before any run.
    `duration` (s) shortens the
    run (default: the whole motion, 12.8 s on the default machine); it must be at least
    one `period` and at most the motion (ValueError naming it otherwise). `dt` is the
    plant's RK4 step, `period` the controllers' (a whole number of steps), `resolution`
    the encoder's count (m). `pid_bandwidth`, `pid_damping` (rad/s, and the ratio) are the
    PID's design, `ct_bandwidth`, `ct_damping` computed torque's (default: 5 Hz and 0.7 for
    both, docs/control.md says why), to see how the comparison depends on them. A run whose
    plant leaves the model ends there and is reported as not finished; it does not stop the
    study. `progress`, a callable, is told the fraction done (0 to 1); an exception it
    raises stops the study."""
    if machine is None:
        machine = Machine.ingersoll()
    plant, added = _plant(machine)
    traj = tilted_circle("scurve", plant, radius=radius)
    motion = float(traj.duration)
    t_end = motion if duration is None else float(duration)
    problem = duration_error(t_end, motion, period)
    if problem is not None:
        raise ValueError(f"duration: {problem}")
    t_end = min(t_end, motion)
    wrong = _mismatched(plant)
    controllers = _controllers(
        plant, wrong, period, (pid_bandwidth, pid_damping), (ct_bandwidth, ct_damping), traj
    )
    sensors = control.Sensors(resolution=resolution, rates="difference")
    report: Callable[[float], object] = progress if progress is not None else (lambda x: None)

    # The reference within the stroke, and what exact tracking asks of the amplifier: the
    # plant's own feed-forward.
    grid = np.linspace(0.0, t_end, max(2, round(t_end / period) + 1))
    _check_stroke(plant, grid, traj.sample(grid)[0], radius)
    ff = plant.feedforward(traj, grid, friction=True)
    report(0.02)

    runs: dict[str, ControlRun] = {}
    names = [name for name in CONTROLLERS if name in controllers]
    for k, name in enumerate(names):

        def share(x: float, k: int = k) -> None:
            report(0.02 + 0.98 * (k + x) / len(names))

        record = plant.simulate(
            t_end,
            dt,
            controller=controllers[name],
            reference=traj,
            sensors=sensors,
            friction=True,
            progress=share,
        )
        runs[name] = _run(name, record)
    report(1.0)

    actuator = plant.actuator
    friction = plant.friction
    design = controllers["pid"].design
    assert actuator is not None
    assert friction is not None
    assert design is not None
    wrong_friction = wrong.friction
    assert wrong_friction is not None
    return ControlStudy(
        machine_name=plant.name,
        radius=radius,
        coefficient=float(friction["coefficient"]),
        ball_radius=float(friction["ball_radius"]),
        motion_duration=motion,
        duration=t_end,
        dt=dt,
        period=period,
        resolution=resolution,
        voltage_max=float(actuator["voltage_max"]),
        current_max=float(actuator["current_max"]),
        amplifier_added=added,
        feedforward_voltage=float(np.abs(np.asarray(ff.voltage)).max()),
        feedforward_current=float(np.abs(np.asarray(ff.current)).max()),
        pid_bandwidth=pid_bandwidth,
        pid_damping=pid_damping,
        pid_gains=(float(design.kp), float(design.ki), float(design.kd)),
        pid_assumptions=str(design.assumptions),
        ct_bandwidth=ct_bandwidth,
        ct_damping=ct_damping,
        model_payload=float(wrong.platform_mass or 0.0) - float(plant.platform_mass or 0.0),
        model_coefficient=float(wrong_friction["coefficient"]),
        runs=runs,
        skipped=tuple(name for name in CONTROLLERS if name not in runs),
        friction_gain=_gain(runs["ct"], runs["ct_fc"]),
        mismatched_friction_gain=_gain(runs["ct_mm"], runs["ct_fc_mm"]),
    )


# --- saving and showing -------------------------------------------------------------------


def csv_columns() -> list[str]:
    """The CSV header, one row per controller and sample (the controllers one after the
    other, in `CONTROLLERS`'s order): `controller` (its short name), `t` (s),
    `position_error` (m), `orientation_error` (rad), `voltage_1..6` (V, applied),
    `current_1..6` (A), `saturated_1..6` (0 none, 1 voltage limit, 2 current limit, 3
    both)."""
    names = ["controller", "t", "position_error", "orientation_error"]
    for key in ("voltage", "current", "saturated"):
        names += [f"{key}_{k + 1}" for k in range(6)]
    return names


class _Rows:
    """The CSV's rows, controller after controller, as `tables.write_csv` reads them (their
    number, then slices of them): the controller's name, then its numbers."""

    def __init__(self, runs: Mapping[str, ControlRun]) -> None:
        self.names = [name for name, r in runs.items() for _ in range(r.t.size)]
        self.numbers = np.vstack(
            [
                np.hstack(
                    [
                        r.t[:, None],
                        r.position_error[:, None],
                        r.orientation_error[:, None],
                        r.voltage,
                        r.current,
                        r.saturated.astype(np.float64),
                    ]
                )
                for r in runs.values()
            ]
        )

    def __len__(self) -> int:
        return len(self.names)

    def __getitem__(self, rows: slice) -> list[list[Any]]:
        return [
            [name, *numbers]
            for name, numbers in zip(self.names[rows], self.numbers[rows].tolist(), strict=True)
        ]


def write_csv(
    study: ControlStudy,
    path: str | os.PathLike[str],
    progress: Callable[[float], object] | None = None,
) -> None:
    """Write `study`'s records as CSV (columns of `csv_columns()`: long format, one row per
    controller and sample, SI units, 15 significant digits), after a `#` comment line
    saying the setup. `progress` is told the fraction of the rows written."""
    comment = (
        f'control study, machine "{study.machine_name}", mu {study.coefficient:g}, '
        f"{study.duration:g} s of {study.motion_duration:.4f} s, dt {study.dt:g} s, period "
        f"{study.period:g} s, encoder {study.resolution:g} m, amplifier "
        f"{study.voltage_max:g} V {study.current_max:g} A"
    )
    tables.write_csv(path, csv_columns(), _Rows(study.runs), comment=comment, progress=progress)


def plot(study: ControlStudy, path: str | os.PathLike[str]) -> Any:
    """Draw the study into `path` (PNG, or any format matplotlib infers from the suffix):
    on top the position error (um) and the orientation error (urad) of every controller
    over t, on log scales; under them one panel per controller with its six applied
    voltages (V) and the amplifier's limits. Returns the matplotlib Figure. Needs
    matplotlib (ImportError otherwise)."""
    from matplotlib.figure import Figure

    panels = (len(study.runs) + 1) // 2
    fig = Figure(figsize=(12.0, 4.0 + 3.0 * panels), layout="constrained")
    grid = fig.add_gridspec(1 + panels, 2, height_ratios=[1.6] + [1.0] * panels)
    err_ax, ori_ax = fig.add_subplot(grid[0, 0]), fig.add_subplot(grid[0, 1])
    colors = {name: f"C{k}" for k, name in enumerate(CONTROLLERS)}
    for name, run in study.runs.items():
        for ax, series, scale in (
            (err_ax, run.position_error, 1e6),
            (ori_ax, run.orientation_error, 1e6),
        ):
            shown = np.where(series > 0, series * scale, np.nan)  # log axes: no zeros
            ax.plot(run.t, shown, color=colors[name], lw=1.0, label=f"{name}: {run.label}")
    for ax, what in ((err_ax, "position error (um)"), (ori_ax, "orientation error (urad)")):
        ax.set_yscale("log")
        ax.set_xlabel("t (s)")
        ax.set_ylabel(what)
        ax.grid(True, which="both", alpha=0.3)
    err_ax.legend(fontsize=8, loc="lower right")
    first = None
    for k, (name, run) in enumerate(study.runs.items()):
        ax = fig.add_subplot(grid[1 + k // 2, k % 2], sharex=err_ax, sharey=first)
        first = first or ax
        for j in range(6):
            ax.plot(run.t, run.voltage[:, j], lw=0.8, label=f"strut {j + 1}")
        for limit in (-study.voltage_max, study.voltage_max):
            ax.axhline(limit, color="0.4", ls="--", lw=0.8)
        ax.set_title(
            f"{name}: {run.label}, peak {run.peak_voltage:.1f} V"
            + ("" if run.finished else f" ({run.status})"),
            fontsize=9,
        )
        ax.set_ylabel("voltage (V)")
        ax.grid(True, alpha=0.3)
        if k >= len(study.runs) - 2:
            ax.set_xlabel("t (s)")
        if k == 0:
            ax.legend(fontsize=7, ncols=3, loc="lower left")
    fig.suptitle(
        f'Control in the loop: tilted circle, S-curve, machine "{study.machine_name}", '
        f"joint friction mu {study.coefficient:g}, 1 kHz, {study.resolution * 1e6:g} um "
        f"encoder, amplifier +-{study.voltage_max:g} V / {study.current_max:g} A"
    )
    fig.savefig(path, dpi=110)
    return fig


def _ratio(x: float) -> str:
    return "n/a (a run did not finish)" if not math.isfinite(x) else f"{x:.2f}x"


def format_summary(study: ControlStudy) -> str:
    """The study's numbers as text: the setup (with the amplifier the study added and the
    PID design's assumptions), a table of the seven controllers (peak and RMS position error
    in um, peak orientation error in urad, peak |v| in V and |i| in A, the samples where
    the amplifier limited, whether the run finished), and what friction compensation buys."""
    whole = abs(study.duration - study.motion_duration) <= 1e-9 * study.motion_duration
    span = (
        f"the whole motion, {study.duration:.4f} s"
        if whole
        else f"the first {study.duration:g} s of the {study.motion_duration:.4f} s motion"
    )
    if study.amplifier_added:
        added = " and ".join(study.amplifier_added)
        amp = (
            f"amplifier +-{study.voltage_max:g} V, {study.current_max:g} A ({added} added by "
            "the study: the machine's [actuator] gives none)"
        )
    else:
        amp = f"amplifier +-{study.voltage_max:g} V, {study.current_max:g} A (the machine's)"
    kp, ki, kd = study.pid_gains
    lines = [
        f"Control study: tilted circle of radius {study.radius:g} m, S-curve profile, machine "
        f'"{study.machine_name}", {span}',
        f"plant: joint friction mu {study.coefficient:g}, {study.ball_radius:g} m balls, RK4 "
        f"step {study.dt:g} s; controllers at {1.0 / study.period:g} Hz; encoder "
        f"{study.resolution:g} m, rates by backward difference",
        f"{amp}; exact tracking needs up to {study.feedforward_voltage:.1f} V and "
        f"{study.feedforward_current:.2f} A (the plant's feed-forward)",
        f"PID: bandwidth {study.pid_bandwidth:.1f} rad/s ({study.pid_bandwidth / math.tau:g} "
        f"Hz), damping {study.pid_damping:g}: kp {kp:.4g} V/m, ki {ki:.4g} V/(m s), "
        f"kd {kd:.4g} V s/m",
        f"  design assumes: {study.pid_assumptions}",
        f"computed torque: bandwidth {study.ct_bandwidth:.1f} rad/s "
        f"({study.ct_bandwidth / math.tau:g} Hz) per task axis, damping {study.ct_damping:g}",
        f"mismatched model: payload +{study.model_payload:g} kg (+{MISMATCH_PAYLOAD:.0%} of "
        f"the platform's mass and inertia), mu {study.model_coefficient:g}",
        "",
    ]
    head = (
        f"{'controller':<10}{'peak e':>10}{'RMS e':>10}{'peak o':>10}{'peak |v|':>10}"
        f"{'peak |i|':>10}{'saturated':>11}  finished"
    )
    units = f"{'':<10}{'(um)':>10}{'(um)':>10}{'(urad)':>10}{'(V)':>10}{'(A)':>10}{'(samples)':>11}"
    lines += [head, units]
    for name, r in study.runs.items():
        lines.append(
            f"{name:<10}{r.peak_position_error * 1e6:>10.3f}{r.rms_position_error * 1e6:>10.3f}"
            f"{r.peak_orientation_error * 1e6:>10.3f}{r.peak_voltage:>10.2f}"
            f"{r.peak_current:>10.3f}{r.samples_saturated:>11d}  "
            + ("yes" if r.finished else f"no ({r.status} at t = {r.t[-1]:.4f} s)")
        )
    for name in study.skipped:
        lines.append(f"{name:<10}not run: its design needs scipy (pip install scipy)")
    lines += ["", "controllers:"]
    lines += [f"  {name:<10}{label}" for name, label in LABELS.items()]
    lines += [
        "",
        "friction compensation, peak position error without over with it: exact model "
        f"{_ratio(study.friction_gain)}, mismatched model "
        f"{_ratio(study.mismatched_friction_gain)}",
    ]
    return "\n".join(lines)
