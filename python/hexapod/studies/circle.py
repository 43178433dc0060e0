"""The section 9.1 study (Fig. 8): the strut force components along the tilted circle.

`circle_study(machine)` runs the feed-forward (the exact inverse of the coupled rigid-body and
drive model, eqs. 72 and 86-96) along `hexapod.trajectory.tilted_circle` and splits the force
each drive has to produce along its strut, `tau_m / K_a` (N), into the paper's five terms:
rigid-body inertial, actuator inertial, Coriolis/centrifugal, actuator damping and gravity.
`write_csv` and `plot_fig8` save it, `format_summary` tabulates it. `hexapod study circle`
(see `hexapod.cli`) does all three.

matplotlib is optional (`pip install "hexapod[plot]"`); only `plot_fig8` imports it.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from .. import tables
from .._core import HexapodError, Machine, Record, StrutOutOfRangeError
from ..pictures import force_unit
from ..trajectory import largest_circle_radius, tilted_circle

__all__ = [
    "COMPONENTS",
    "COMPONENT_LABELS",
    "MAX_SAMPLES",
    "SAMPLES_WHY",
    "CircleStudy",
    "circle_study",
    "csv_columns",
    "format_summary",
    "plot_fig8",
    "plotting_available",
    "samples_error",
    "write_csv",
]

Array = NDArray[np.float64]

MAX_SAMPLES = 100_000
"""The most samples `circle_study` takes (`hexapod study circle --samples`)."""

SAMPLES_WHY = (
    "100000 already sample the paper's 12.8 s circle every 0.13 ms, 40 times in the drives' "
    "5 ms L/R, and each sample costs about 2 kB of memory and 1.3 kB of CSV"
)
"""Why `MAX_SAMPLES` is the cap, as the error over it says."""


def samples_error(samples: int, cap: int, why: str) -> str | None:
    """What is wrong with `samples` for a study that takes 2 to `cap` of them, `why` the
    reason for the cap; None when nothing is. The studies raise it as a ValueError naming
    `samples`, the command line as a usage error naming --samples."""
    if samples < 2:
        return f"must be at least 2, got {samples}"
    if samples > cap:
        return f"at most {cap}, got {samples}: {why}"
    return None


COMPONENTS = (
    "rigid_inertial",
    "actuator_inertial",
    "coriolis_centrifugal",
    "actuator_damping",
    "gravity",
)
"""The five Fig. 8 terms, in N along each strut; their sum is `tau_m / K_a`."""

COMPONENT_LABELS = {
    "rigid_inertial": "rigid-body inertial",
    "actuator_inertial": "actuator inertial",
    "coriolis_centrifugal": "Coriolis/centrifugal",
    "actuator_damping": "actuator damping",
    "gravity": "gravity",
}

# (linestyle, marker) of each term as in the paper's Fig. 8 caption:
# '__' rigid body inertial, '--' actuator inertial, '-.' Coriolis and centrifugal,
# '..' actuator damping, '-o-' gravity.
_STYLES = {
    "rigid_inertial": ("-", None),
    "actuator_inertial": ("--", None),
    "coriolis_centrifugal": ("-.", None),
    "actuator_damping": (":", None),
    "gravity": ("-", "o"),
}

_PER_STRUT = ("force", "motor_torque", "current", "voltage", "l", "ldot", "lddot")
"""The other per-strut series of the CSV, after the components: F (N), tau_m (N m), i (A),
v (V), l (m), ldot (m/s), lddot (m/s^2)."""


@dataclass(frozen=True, eq=False)
class CircleStudy:
    """The Fig. 8 study along one circle. Arrays are (N, 6), struts in columns 1..6, except
    `t` (N,); SI units.

    `t` is a uniform grid over the motion with, at every time where the acceleration may
    jump (the start, the switch times, the end), two rows: the limits from before and from
    after that time. So jumps are drawn vertically and the peaks include both limits.
    """

    machine_name: str
    profile: str
    radius: float
    """Circle radius (m)."""
    duration: float
    """Duration of the motion (s)."""
    switch_times: Array
    """The trajectory's switch times (s), where its acceleration or jerk jumps."""
    K_a: float
    """Drive gain p / (2 pi n) (m/rad): the strut force of a motor torque is tau_m / K_a."""
    t: Array
    """Times (s), (N,), non-decreasing (see the class docstring)."""
    components: dict[str, Array]
    """The five terms of `COMPONENTS` (N), each (N, 6)."""
    force: Array
    """Rigid-body actuator force F (N), eq. 72."""
    motor_torque: Array
    """Motor torque tau_m (N m), eq. 86."""
    current: Array
    """Motor current i = tau_m / K_t (A)."""
    voltage: Array
    """Motor voltage v (V), eq. 95, without its Dirac parts (see `dirac`)."""
    l: Array
    """Strut lengths (m)."""
    ldot: Array
    """Strut rates (m/s)."""
    lddot: Array
    """Strut accelerations (m/s^2)."""
    peak_to_peak: dict[str, Array]
    """Per component, max - min over the whole motion (N), (6,)."""
    cruise_peak_to_peak: dict[str, Array]
    """Per component, max - min over the constant-speed part (N), (6,)."""
    cruise: tuple[float, float]
    """Start and end of the constant-speed part (s)."""
    peak_abs: dict[str, Array]
    """Per component, max |value| over the whole motion (N), (6,)."""
    peak_current: Array
    """max |i| per strut (A), (6,)."""
    peak_voltage: Array
    """max |v| per strut (V), (6,), of the bounded part of the voltage."""
    dirac_times: Array
    """The times (s) where the current may jump: the start, the switch times, the end."""
    dirac: Array
    """(len(dirac_times), 6): size of the Dirac impulse L (i_after - i_before) of the exact
    voltage at each of `dirac_times` (V s). Zero where the acceleration is continuous."""


_BLOCK = 2000
"""Samples per feed-forward call between two progress reports."""


def _in_blocks(
    run: Callable[[Array], Any], t: Array, progress: Callable[[float], object] | None
) -> Any:
    """`run(t)`, in blocks of `_BLOCK` samples with `progress` told the fraction done
    between them; the blocks' records joined into one."""
    if progress is None or t.size <= _BLOCK:
        record = run(t)
    else:
        parts = []
        for start in range(0, t.size, _BLOCK):
            try:
                parts.append(run(t[start : start + _BLOCK]))
            except HexapodError:
                return run(t)  # raises again, with the row counted in the whole of t
            if start + _BLOCK < t.size:  # the last block's report is the 1.0 below
                progress((start + _BLOCK) / t.size)
        record = Record(_joined([p.to_dict() for p in parts]))
    if progress is not None:
        progress(1.0)
    return record


def _joined(parts: list[dict[str, Any]]) -> dict[str, Any]:
    """The fields of records over consecutive times, joined along the time axis."""
    return {
        key: _joined([p[key] for p in parts])
        if isinstance(first, dict)
        else np.concatenate([np.asarray(p[key]) for p in parts])
        for key, first in parts[0].items()
    }


def _stack(records: list[Any], order: NDArray[np.intp], key: str) -> Array:
    return np.concatenate([np.asarray(r[key], dtype=np.float64) for r in records])[order]


def _check_stroke(machine: Machine, t: Array, q: Array, radius: float) -> None:
    """The feed-forward does not check the stroke: raise `StrutOutOfRangeError` (its `row`
    the index into `t`, `strut` 0-based as everywhere) where the circle leaves it, with the
    largest radius that would fit."""
    try:
        machine.ik(q)
    except StrutOutOfRangeError as e:
        row = 0 if e.row is None else e.row
        fits = largest_circle_radius(machine, radius)
        hint = (
            f"the largest radius that fits is {fits:g} m"
            if fits > 0
            else "home itself is outside the stroke"
        )
        err = StrutOutOfRangeError(
            f"the circle of radius {radius:g} m leaves the stroke at t = {t[row]:.4f} s: "
            f"strut {e.strut} length {e.length:.6f} m is outside [{e.min:g}, {e.max:g}] m; " + hint
        )
        err.row, err.strut, err.length, err.min, err.max = row, e.strut, e.length, e.min, e.max
        raise err from e


def circle_study(
    machine: Machine,
    profile: Literal["trapezoid", "scurve"] = "trapezoid",
    samples: int = 2001,
    radius: float = 0.40,
    progress: Callable[[float], object] | None = None,
) -> CircleStudy:
    """Run the Fig. 8 study: the feed-forward along the tilted circle of section 9.1 (radius
    `radius` m, default 0.40; 0.2 m/s, 1.0 m/s^2, for "scurve" jerk-limited at 20 m/s^3)
    on `machine`, at `samples` uniform times plus both limits at every possible jump.

    The machine needs mass properties and an `[actuator]` table. The circle is centred at
    its home position, at its home orientation, in the plane normal to its gravity tilted 30
    degrees about world X: on the Ingersoll machine exactly `trajectory.TILTED_CIRCLE`.
    Raises `StrutOutOfRangeError` if the circle leaves the stroke, another `HexapodError` if
    it meets a singularity, `MissingTableError` without the tables.

    `samples` is 2 to `MAX_SAMPLES` (ValueError otherwise). `progress`, a callable, is called
    with the fraction done (0 to 1) between blocks of samples, for a progress bar; an
    exception it raises stops the study."""
    problem = samples_error(samples, MAX_SAMPLES, SAMPLES_WHY)
    if problem is not None:
        raise ValueError(f"samples: {problem}")
    traj = tilted_circle(profile, machine, radius=radius)
    duration = float(traj.duration)
    switches = np.asarray(traj.switch_times, dtype=np.float64)
    jumps = np.unique(np.concatenate([[0.0], switches, [duration]]))
    grid = np.linspace(0.0, duration, samples)
    near = np.min(np.abs(grid[:, None] - jumps[None, :]), axis=1) <= 1e-12 * duration
    grid = grid[~near]

    records = [
        _in_blocks(lambda t: machine.feedforward(traj, t), grid, progress),
        machine.feedforward(traj, jumps, side="before"),
        machine.feedforward(traj, jumps, side="after"),
    ]
    t_all = np.concatenate([grid, jumps, jumps])
    rank = np.concatenate([np.ones(grid.size), np.zeros(jumps.size), np.full(jumps.size, 2.0)])
    order = np.lexsort((rank, t_all))

    components = {
        k: np.concatenate([np.asarray(r.components[k], dtype=np.float64) for r in records])[order]
        for k in COMPONENTS
    }
    series = {k: _stack(records, order, k) for k in _PER_STRUT}
    t = t_all[order]
    _check_stroke(machine, t, _stack(records, order, "q"), radius)

    # The constant-speed part: from the after-limit where the path speed first reaches its
    # top to the before-limit where it last has it (the accelerations jump there).
    side = rank[order]
    qd = _stack(records, order, "qd")
    speed = np.linalg.norm(qd[:, :3], axis=1)
    top = speed >= (1.0 - 1e-9) * speed.max()
    cruise = (float(t[top].min()), float(t[top].max()))
    at_speed = (t > cruise[0]) & (t < cruise[1])
    at_speed |= (t == cruise[0]) & (side == 2.0)
    at_speed |= (t == cruise[1]) & (side == 0.0)

    inductance = float(machine.actuator_model().L)
    i_before = np.asarray(records[1].current, dtype=np.float64)
    i_after = np.asarray(records[2].current, dtype=np.float64)

    return CircleStudy(
        machine_name=machine.name,
        profile=profile,
        radius=radius,
        duration=duration,
        switch_times=switches,
        K_a=float(machine.actuator_model().K_a),
        t=t,
        components=components,
        force=series["force"],
        motor_torque=series["motor_torque"],
        current=series["current"],
        voltage=series["voltage"],
        l=series["l"],
        ldot=series["ldot"],
        lddot=series["lddot"],
        peak_to_peak={k: np.ptp(c, axis=0) for k, c in components.items()},
        cruise_peak_to_peak={k: np.ptp(c[at_speed], axis=0) for k, c in components.items()},
        cruise=cruise,
        peak_abs={k: np.max(np.abs(c), axis=0) for k, c in components.items()},
        peak_current=np.max(np.abs(series["current"]), axis=0),
        peak_voltage=np.max(np.abs(series["voltage"]), axis=0),
        dirac_times=jumps,
        dirac=inductance * (i_after - i_before),
    )


def csv_columns() -> list[str]:
    """The CSV header: `t`, then per series its six struts, `rigid_inertial_1` ...
    `gravity_6` (N), `force_1` ... (N), `motor_torque_*` (N m), `current_*` (A),
    `voltage_*` (V), `l_*` (m), `ldot_*` (m/s), `lddot_*` (m/s^2)."""
    names = ["t"]
    for key in (*COMPONENTS, *_PER_STRUT):
        names += [f"{key}_{k + 1}" for k in range(6)]
    return names


def write_csv(
    result: CircleStudy,
    path: str | os.PathLike[str],
    progress: Callable[[float], object] | None = None,
) -> None:
    """Write `result` as CSV (columns of `csv_columns()`, SI units, 15 significant digits).
    At each of `result.dirac_times` two rows share the time: the limits from before and
    after it. `progress` is told the fraction of the rows written."""
    blocks = [result.t[:, None]]
    blocks += [result.components[k] for k in COMPONENTS]
    blocks += [getattr(result, k) for k in _PER_STRUT]
    tables.write_csv(path, csv_columns(), np.hstack(blocks), progress=progress)


def plotting_available() -> bool:
    """Whether matplotlib can be imported (it is the optional extra `hexapod[plot]`)."""
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        return False
    return True


def plot_fig8(result: CircleStudy, path: str | os.PathLike[str]) -> Any:
    """Draw Fig. 8 into `path` (PNG, or any format matplotlib infers from the suffix): six
    panels, one per strut, the five force components over t (s), in N or kN by the data
    (`hexapod.pictures.force_unit`), styled as in the paper: solid rigid-body inertial,
    dashed actuator inertial, dash-dot Coriolis/centrifugal, dotted actuator damping,
    circles on a line for gravity. Returns the matplotlib Figure. Needs matplotlib
    (ImportError otherwise)."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(11.0, 10.0), layout="constrained")
    axes = fig.subplots(3, 2, sharex=True)
    every = max(1, result.t.size // 30)
    unit, scale = force_unit(*result.components.values())
    for k, ax in enumerate(axes.flat):
        for key in COMPONENTS:
            style, marker = _STYLES[key]
            ax.plot(
                result.t,
                result.components[key][:, k] / scale,
                linestyle=style,
                marker=marker,
                markevery=every if marker else None,
                markersize=4,
                markerfacecolor="none",
                linewidth=1.4,
                color="black" if key == "gravity" else None,
                label=COMPONENT_LABELS[key],
            )
        ax.axhline(0.0, color="0.7", linewidth=0.6, zorder=0)
        ax.set_title(f"strut {k + 1}")
        ax.grid(True, alpha=0.3)
        if k % 2 == 0:
            ax.set_ylabel(f"force along the strut ({unit})")
        if k >= 4:
            ax.set_xlabel("t (s)")
    handles, labels = axes.flat[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncols=5, frameon=False)
    fig.suptitle(
        f"Fig. 8: strut force components along the tilted circle (radius {result.radius:g} m, "
        f"{result.profile} profile, machine {result.machine_name})"
    )
    fig.savefig(path, dpi=110)
    return fig


def _fmt(x: float) -> str:
    return f"{x:>10.3f}"


def _fmt_zero(x: float) -> str:
    return f"{round(x, 3) + 0.0:>10.3f}"  # + 0.0 prints a rounded -0.0 as 0.000


def _table(
    title: str, rows: list[tuple[str, Array]], fmt: Callable[[float], str] = _fmt
) -> list[str]:
    head = f"{'':<22}" + "".join(f"{f'strut {k + 1}':>10}" for k in range(6))
    lines = [title, head]
    for name, values in rows:
        lines.append(f"{name:<22}" + "".join(fmt(float(v)) for v in values))
    return lines


def format_summary(result: CircleStudy) -> str:
    """The study's numbers as text: peak-to-peak of each component per strut over the whole
    motion and at constant speed, the peak |value|, the peak current and voltage, and the
    Dirac impulses of the exact voltage at the switches."""
    c0, c1 = result.cruise
    lines = [
        f"Fig. 8 study: tilted circle, radius {result.radius:g} m, {result.profile} profile, "
        f'machine "{result.machine_name}"',
        f"duration {result.duration:.4f} s, constant speed from {c0:.4f} s to {c1:.4f} s, "
        f"{result.t.size} samples",
        "",
    ]
    lines += _table(
        "Peak-to-peak over the whole motion (N)",
        [(COMPONENT_LABELS[k], result.peak_to_peak[k]) for k in COMPONENTS],
    )
    lines.append("")
    lines += _table(
        "Peak-to-peak at constant speed (N)",
        [(COMPONENT_LABELS[k], result.cruise_peak_to_peak[k]) for k in COMPONENTS],
    )
    lines.append("")
    lines += _table(
        "Peak |value| (N)", [(COMPONENT_LABELS[k], result.peak_abs[k]) for k in COMPONENTS]
    )
    lines.append("")
    lines += _table(
        "Drives: peak |i| (A) and |v| (V, without the Dirac parts)",
        [("current (A)", result.peak_current), ("voltage (V)", result.peak_voltage)],
    )
    lines.append("")
    diracs = zip(result.dirac_times, result.dirac, strict=True)
    lines += _table(
        "Dirac impulses of the exact voltage, L (i_after - i_before) (mV s)",
        [(f"t = {ts:.4f} s", 1e3 * d) for ts, d in diracs],
        fmt=_fmt_zero,
    )
    return "\n".join(lines)
