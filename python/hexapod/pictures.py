"""Pictures of a machine and its workspace (matplotlib, the optional `plot` extra; only the
`plot_*` functions import it). `hexapod workspace` and `hexapod draw` use them, and the
studies' figures take their force unit from `force_unit`.

- `force_unit(values)`: N or kN, by the data; every figure that shows forces uses it.
- `machine_geometry(m, q)`: the numbers behind a drawing: base and platform joint centres
  in W, strut lengths, the share of the stroke each uses, the forces at rest.
- `path_numbers(m, traj)`: the same along a trajectory: the strut lengths, the share of the
  stroke used, the rigid-body actuator forces and whether the pose is in the workspace at
  each sample, and their worst per strut.
- `plot_machine(geometry, path, ...)`: a 3-D picture of the machine at a pose, struts
  coloured by the stroke they use (or by force), optionally with a path drawn on it and the
  struts coloured by their worst along it; the part of a path the machine cannot follow
  is drawn apart, in red crosses, and the title says so.
- `rotation_limits(m, q, ranges)`: what stops each end of the rotation ranges.
- `plot_workspace(slice, ranges, path, machine=, pose=)`: the reachable set on a plane
  (coloured by the conditioning of J1⁻¹, the limit that stops it shaded outside) and the
  reachable rotation ranges at its centre, each end labelled with what stops it.
"""

from __future__ import annotations

import math
import os
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _core
from ._core import HexapodError, Machine

__all__ = [
    "OUTSIDE_GREYS",
    "REASONS",
    "convention_singular_set",
    "extreme_share",
    "force_unit",
    "machine_geometry",
    "path_numbers",
    "plot_machine",
    "plot_workspace",
    "rotation_limits",
]

Array = NDArray[np.float64]

REASONS: tuple[str, ...] = _core.WORKSPACE_REASONS
"""The names of `Machine.workspace_slice`'s `reason` codes 0..6 (the core's, spelled there
once)."""

OUTSIDE_GREYS = {1: 0.62, 2: 0.48, 3: 0.40, 4: 0.32, 5: 0.24, 6: 0.70}
"""The grey level (0 black, 1 white) `plot_workspace` shades the outside with, per reason
code: mid greys, distinct from each other and from the white of the axes."""

KILO = 1e3
"""From this largest |force| on (N), a figure shows forces in kN."""


def force_unit(*values: ArrayLike) -> tuple[str, float]:
    """The unit to show the forces `values` (N, any shapes; NaN ignored) in, and the divisor
    to bring them into it: ("N", 1.0) while the largest |value| is below 1 kN, ("kN", 1e3)
    from 1 kN on. Fig. 8, Fig. 10 and the machine drawing all pick their unit here, so a
    30 N change is drawn in N and a 1.4 kN force in kN."""
    largest = 0.0
    for v in values:
        a = np.abs(np.asarray(v, dtype=np.float64))
        a = a[np.isfinite(a)]
        if a.size:
            largest = max(largest, float(a.max()))
    return ("kN", KILO) if largest >= KILO else ("N", 1.0)


def machine_geometry(m: Machine, q: Any) -> dict[str, Any]:
    """The numbers of the machine at pose q: `base` (6, 3) and `platform` (6, 3) joint
    centres in W (m), `lengths` (6,) m, `stroke_used` (6,) in [0, 1] inside the stroke,
    `force` (6,) N at rest at q (NaN without mass properties)."""
    q = np.asarray(q, dtype=np.float64)
    rot = m.rotation(q)
    platform = q[:3] + m.platform_points @ rot.T
    lengths = m.ik(q, check_limits=False)
    lo, hi = m.stroke
    try:
        force = m.inverse_dynamics(q, np.zeros(6), np.zeros(6))
    except HexapodError:
        force = np.full(6, np.nan)
    return {
        "q": q,
        "base": np.asarray(m.base_points, dtype=np.float64),
        "platform": platform,
        "lengths": lengths,
        "stroke_used": (lengths - lo) / (hi - lo),
        "force": force,
    }


def path_numbers(m: Machine, traj: Any, samples: int = 400) -> dict[str, Any]:
    """The numbers of the machine along `traj` (a `hexapod.Trajectory`) at `samples`
    uniform times over its duration: `t` (n,) s, `q` (n, 6), `lengths` (n, 6) m,
    `stroke_used` (n, 6) (outside [0, 1] where a strut leaves the stroke), `force` (n, 6) N,
    the rigid-body actuator forces F of the motion (eq. 72 without the drives; NaN without
    mass properties); `inside` (n,) whether each pose is in the workspace
    (`Machine.in_workspace`: the stroke, the `[limits]` table, the conditioning of J1⁻¹,
    the angle convention), `off_stroke` (n, 6) where a strut is outside its stroke and
    `outside_reason`, the limit that stops the first pose outside ("stroke (strut 3)"; None
    when the machine can follow the whole path); and per strut along the path (6,):
    `stroke_used_min`, `stroke_used_max`, `stroke_used_extreme` (the share farthest from
    mid-stroke, see `extreme_share`) and `force_peak`, the largest |F| (N)."""
    t = np.linspace(0.0, float(traj.duration), samples)
    q, qd, qdd, _ = traj.sample(t)
    lengths = m.ik(q, check_limits=False)
    lo, hi = m.stroke
    try:
        force = m.inverse_dynamics(q, qd, qdd)
    except HexapodError:  # no mass properties, or a singular pose on the way
        force = np.full((samples, 6), np.nan)
    used = (lengths - lo) / (hi - lo)
    inside = np.asarray(m.in_workspace(q), dtype=bool)
    reason = None
    if not inside.all():
        report = m.workspace_report(q[int(np.argmin(inside))])
        reason = str(report.reason)
        if report.strut is not None:
            reason += f" (strut {report.strut + 1})"
    return {
        "t": t,
        "q": q,
        "lengths": lengths,
        "stroke_used": used,
        "force": force,
        "inside": inside,
        "off_stroke": (lengths < lo) | (lengths > hi),
        "outside_reason": reason,
        "stroke_used_min": np.min(used, axis=0),
        "stroke_used_max": np.max(used, axis=0),
        "stroke_used_extreme": extreme_share(used, axis=0),
        "force_peak": np.max(np.abs(force), axis=0),
    }


def extreme_share(used: Array, axis: int) -> Array:
    """The share of the stroke used farthest from mid-stroke along `axis`: near 0 or 1
    where a strut comes near an end of its stroke, outside [0, 1] where it leaves it."""
    k = np.expand_dims(np.argmax(np.abs(used - 0.5), axis=axis), axis)
    return np.take_along_axis(used, k, axis=axis).squeeze(axis)


def plot_machine(
    geometry: dict[str, Any],
    path: str | os.PathLike[str],
    color: Literal["stroke", "force"] = "stroke",
    trajectory: Array | None = None,
    title: str = "",
    vertical: Literal["x", "y", "z"] = "z",
    along: dict[str, Any] | None = None,
) -> Any:
    """Draw the machine of `machine_geometry` into `path` (PNG or any format matplotlib
    infers): base and platform hexagons, the struts coloured by the share of the stroke
    they use (or by force, in N or kN by `force_unit`), and `trajectory` (N, 3), a path of
    the platform's point, if given, with the world axis `vertical` drawn upwards. With
    `along` (a `path_numbers` result) the struts are coloured by their worst along the path
    instead (the share of the stroke used farthest from mid-stroke, or the peak |F|) and the
    path by the worst strut at each sample; where the path leaves the workspace it is drawn
    in red crosses instead, the struts that leave their stroke are outlined in red and the
    title says that the machine cannot follow the path. Returns the matplotlib Figure.
    Needs matplotlib."""
    from matplotlib import colormaps
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import Normalize
    from matplotlib.figure import Figure

    fig = Figure(figsize=(8.0, 7.0), layout="constrained")
    ax = fig.add_subplot(projection="3d")
    base, plat = geometry["base"], geometry["platform"]
    for pts, style, label in ((base, "k-", "base"), (plat, "b-", "platform")):
        closed = np.vstack([pts, pts[:1]])
        ax.plot(closed[:, 0], closed[:, 1], closed[:, 2], style, lw=1.5, label=label)
        ax.scatter(pts[:, 0], pts[:, 1], pts[:, 2], color=style[0], s=12)
    if along is None:
        values = geometry["stroke_used"] if color == "stroke" else geometry["force"]
        on_path = None
    elif color == "stroke":
        values, on_path = along["stroke_used_extreme"], extreme_share(along["stroke_used"], 1)
    else:
        values, on_path = along["force_peak"], np.max(np.abs(along["force"]), axis=1)
    unit, scale = force_unit(values) if color == "force" else ("", 1.0)
    values = values / scale
    on_path = None if on_path is None else on_path / scale
    finite = values[np.isfinite(values)]
    if color == "stroke" or finite.size == 0:
        lo, hi = 0.0, 1.0
    else:
        lo, hi = float(finite.min()), float(finite.max())
        if along is not None:
            lo = 0.0
    norm = Normalize(lo, hi if hi > lo else lo + 1.0)
    cmap = colormaps["viridis"]
    inside = None if along is None else np.asarray(along["inside"], dtype=bool)
    leaves = np.zeros(6, dtype=bool) if along is None else along["off_stroke"].any(axis=0)
    for i in range(6):
        seg = np.vstack([base[i], plat[i]])
        c = cmap(norm(values[i])) if np.isfinite(values[i]) else "0.5"
        if leaves[i]:  # a red outline under the strut's own colour
            ax.plot(seg[:, 0], seg[:, 1], seg[:, 2], color="red", lw=7, alpha=0.6)
        ax.plot(seg[:, 0], seg[:, 1], seg[:, 2], color=c, lw=3)
        mid = seg.mean(axis=0)
        ax.text(mid[0], mid[1], mid[2], f" {i + 1}", fontsize=8)
    if leaves.any():
        struts = ", ".join(str(i + 1) for i in np.flatnonzero(leaves))
        ax.plot([], [], color="red", lw=7, alpha=0.6, label=f"leaves its stroke: {struts}")
    if trajectory is not None:
        ok = np.ones(len(trajectory), dtype=bool) if inside is None else inside
        if on_path is not None and np.isfinite(on_path[ok]).all():
            ax.scatter(
                trajectory[ok, 0],
                trajectory[ok, 1],
                trajectory[ok, 2],
                c=cmap(norm(on_path[ok])),
                s=4,
                label="path (the worst strut)",
            )
        else:
            shown = np.where(ok[:, None], trajectory, np.nan)  # gaps where it cannot go
            ax.plot(shown[:, 0], shown[:, 1], shown[:, 2], "r-", lw=1, label="path")
        if not ok.all():
            ax.scatter(
                trajectory[~ok, 0],
                trajectory[~ok, 1],
                trajectory[~ok, 2],
                color="red",
                marker="x",
                s=16,
                label=f"outside the workspace ({np.mean(~ok):.0%} of the path)",
                gid="infeasible",
            )
    every = np.vstack([base, plat] + ([trajectory] if trajectory is not None else []))
    centre = (every.max(axis=0) + every.min(axis=0)) / 2
    half = (every.max(axis=0) - every.min(axis=0)).max() / 2
    for set_lim, c in zip((ax.set_xlim, ax.set_ylim, ax.set_zlim), centre, strict=True):
        set_lim(c - half, c + half)
    ax.set_box_aspect((1.0, 1.0, 1.0))  # equal limits and an equal box: lengths to scale
    ax.set_xlabel("X (m)")
    ax.set_ylabel("Y (m)")
    ax.set_zlabel("Z (m)")
    sm = ScalarMappable(norm, cmap)
    label = "share of the stroke used" if color == "stroke" else f"F ({unit})"
    if along is not None:
        label = (
            "share of the stroke used, at its extreme"
            if color == "stroke"
            else f"peak |F| ({unit})"
        )
        label += " along the path"
    fig.colorbar(sm, ax=ax, shrink=0.6, label=label)
    ax.view_init(elev=20, azim=-60, vertical_axis=vertical)
    ax.legend(loc="upper left")
    if inside is not None and not inside.all():
        why = along["outside_reason"] if along is not None else None
        title += (
            ("\n" if title else "")
            + "the machine cannot follow this path"
            + (f": first stopped by its {why}" if why else "")
        )
    ax.set_title(title, color="black" if inside is None or inside.all() else "darkred")
    fig.savefig(path, dpi=110)
    return fig


# --- the workspace ------------------------------------------------------------------------

_AXES = {"X": (1.0, 0.0, 0.0), "Y": (0.0, 1.0, 0.0), "Z": (0.0, 0.0, 1.0)}


def _turned(m: Machine, q: Array, axis: Array, angle: float) -> Array:
    """q turned by `angle` about the world `axis` at its position, as
    `Machine.rotation_range` turns it (the angles nearest q's)."""
    k = axis / np.linalg.norm(axis)
    cross = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    turn = np.eye(3) + math.sin(angle) * cross + (1.0 - math.cos(angle)) * cross @ cross
    return np.asarray(m.pose(q[:3], turn @ m.rotation(q), reference=q), dtype=np.float64)


def convention_singular_set(orientation: str) -> str:
    """Where the angle convention `orientation` is singular, in words: "sin a2 = 0" for a
    proper Euler sequence (first and last axis the same, the paper's ZXZ), "cos a2 = 0"
    for a Tait-Bryan one."""
    proper = orientation[0].lower() == orientation[2].lower()
    return "sin a2 = 0" if proper else "cos a2 = 0"


def rotation_limits(
    m: Machine,
    q: ArrayLike,
    ranges: dict[str, tuple[float, float] | None],
    max_angle: float = math.pi,
) -> dict[str, tuple[str, str] | None]:
    """What stops each end of `ranges` (`Machine.rotation_range` results about the world
    axes "X", "Y", "Z" from q): per axis (what stops the low end, what stops the high end),
    each one of "stroke (strut k)" (and the other `REASONS` of the workspace),
    "the ZXZ angles' singular set" (a limit of the angle convention, the paper's
    formulation singularity, not of the machine), "J1^-1 singular" (a configuration
    singularity) or "nothing up to 180 deg"; None where the range is None or its axis is
    not one of X, Y, Z."""
    q = np.asarray(q, dtype=np.float64)
    out: dict[str, tuple[str, str] | None] = {}
    for name, r in ranges.items():
        if r is None or name not in _AXES:
            out[name] = None
            continue
        axis = np.asarray(_AXES[name])
        out[name] = (
            _edge(m, q, axis, float(r[0]), max_angle),
            _edge(m, q, axis, float(r[1]), max_angle),
        )
    return out


def _edge(m: Machine, q: Array, axis: Array, angle: float, max_angle: float) -> str:
    if abs(angle) >= max_angle * (1.0 - 1e-12):
        return f"nothing up to {math.degrees(max_angle):g} deg"
    step = math.copysign(1e-6, angle) if angle != 0.0 else 1e-6
    beyond = _turned(m, q, axis, angle + step)
    report = m.workspace_report(beyond)
    if not report.in_workspace and report.reason != "formulation":
        what = str(report.reason)
        if report.strut is not None:
            what += f" (strut {report.strut + 1})"
        return what
    at = m.singularity(_turned(m, q, axis, angle))
    if at.formulation_margin < 1e-4:
        return f"the {m.orientation} angles' singular set"
    before = m.singularity(_turned(m, q, axis, angle - step)).det_j1inv
    if np.sign(before) != np.sign(m.singularity(beyond).det_j1inv):
        return "J1^-1 singular"
    return "the workspace's edge"


def _cond_norm(cond: Array) -> Any:
    """The colour scale of cond(J1⁻¹) inside: linear when it varies less than tenfold
    (a log scale of a narrow range reads as a handful of unlabelled ticks), log otherwise."""
    from matplotlib.colors import LogNorm, Normalize

    finite = cond[np.isfinite(cond)]
    if finite.size == 0:
        return Normalize(1.0, 10.0)
    lo, hi = float(finite.min()), float(finite.max())
    if hi <= lo:
        return Normalize(lo * 0.99, lo * 1.01)
    return Normalize(lo, hi) if hi < 10.0 * lo else LogNorm(lo, hi)


def plot_workspace(
    slice_: dict[str, Any],
    ranges: dict[str, tuple[float, float] | None],
    path: str | os.PathLike[str],
    title: str = "",
    machine: Machine | None = None,
    pose: ArrayLike | None = None,
) -> Any:
    """Draw a `Machine.workspace_slice` result (left: inside coloured by cond(J1⁻¹), on a
    linear scale when it varies less than tenfold and a log one otherwise; outside shaded
    by the limit that stops it, in the greys of `OUTSIDE_GREYS`) and the rotation ranges
    (right, degrees) into `path`. With `machine` and `pose` (the slice's centre and
    orientation; default the machine's home) the title says where the plane cuts and at
    which orientation, and each end of a range says what stops it (`rotation_limits`),
    the angle convention's singular set marked as a limit of the coordinates, not of the
    machine. Returns the matplotlib Figure. Needs matplotlib."""
    from matplotlib.colors import ListedColormap
    from matplotlib.figure import Figure
    from matplotlib.patches import Patch

    fig = Figure(figsize=(13.0, 6.0), layout="constrained")
    left, right = fig.subplots(1, 2, width_ratios=[3, 2])
    u, v = slice_["u"], slice_["v"]
    inside = slice_["inside"]
    extent = (u[0], u[-1], v[0], v[-1])
    codes = sorted({int(x) for x in np.unique(slice_["reason"]) if x != 0})
    if codes:
        reason = np.where(inside, np.nan, slice_["reason"]).astype(float)
        greys = [str(OUTSIDE_GREYS.get(c, 0.5)) for c in range(len(REASONS))]
        left.imshow(
            reason,
            origin="lower",
            extent=extent,
            cmap=ListedColormap(greys),
            vmin=-0.5,
            vmax=len(REASONS) - 0.5,
            interpolation="nearest",
            gid="outside",
        )
        left.legend(
            handles=[
                Patch(color=str(OUTSIDE_GREYS.get(c, 0.5)), label=f"outside: {REASONS[c]}")
                for c in codes
            ],
            loc="upper right",
            fontsize=8,
            framealpha=0.9,
        )
    cond = np.where(inside, slice_["cond_j1inv"], np.nan)
    norm = _cond_norm(cond)
    im = left.imshow(
        cond, origin="lower", extent=extent, cmap="viridis", norm=norm, interpolation="nearest"
    )
    scale = "log scale" if type(norm).__name__ == "LogNorm" else "linear scale"
    fig.colorbar(im, ax=left, label=f"cond(J$_1^{{-1}}$) inside the workspace ({scale})")
    a, b = slice_["plane"]
    left.set_xlabel(f"{a} (m)")
    left.set_ylabel(f"{b} (m)")
    limits: dict[str, tuple[str, str] | None] = {}
    if machine is not None:
        q = np.asarray(machine.home if pose is None else pose, dtype=np.float64)
        limits = rotation_limits(machine, q, ranges)
        normal = next(c for c in "XYZ" if c not in (a, b))
        angles = ", ".join(f"{math.degrees(x) + 0.0:.4g}" for x in q[3:])
        left.set_title(
            f"the {a}{b} plane at {normal} = {q['XYZ'.index(normal)] + 0.0:.4g} m, "
            f"orientation {machine.orientation} angles ({angles}) deg",
            fontsize=10,
        )
    names = list(ranges)
    for k, name in enumerate(names):
        r = ranges[name]
        if r is None:
            right.text(0, k, " outside the workspace", va="center", fontsize=9)
            continue
        lo, hi = np.degrees(r)
        right.barh(k, hi - lo, left=lo, height=0.5, color="tab:blue")
        right.text(hi, k, f" {lo:.1f} to {hi:.1f} deg", va="center", fontsize=9)
        ends = limits.get(name)
        if ends is not None:
            right.text(
                lo,
                k + 0.3,
                f"\u2190 {_short(ends[0])}    {_short(ends[1])} \u2192",
                va="bottom",
                fontsize=8,
                color="0.25",
            )
    known = [np.degrees(r) for r in ranges.values() if r is not None]
    if known:  # room on the right for the labels
        lo_all = min(float(r[0]) for r in known)
        hi_all = max(float(r[1]) for r in known)
        right.set_xlim(min(lo_all, 0.0) * 1.1, hi_all + 0.6 * (hi_all - min(lo_all, 0.0)))
    right.set_ylim(-0.6, len(names) - 0.1)
    right.set_yticks(range(len(names)), [f"about {n}" for n in names])
    right.axvline(0, color="0.5", lw=0.8)
    xlabel = "reachable rotation from the slice's pose (deg)"
    if machine is not None and any(
        "angles' singular set" in e for ends in limits.values() if ends for e in ends
    ):
        xlabel += (
            f"\n* the {machine.orientation} angles are singular where "
            f"{convention_singular_set(machine.orientation)}:\na limit of the angle "
            "convention (the paper's\nformulation singularity), not of the machine"
        )
    right.set_xlabel(xlabel)
    right.set_title(
        "at the slice's centre" + (": the ranges and what stops them" if limits else ""),
        fontsize=10,
    )
    fig.suptitle(title)
    fig.savefig(path, dpi=110)
    return fig


def _short(limit: str) -> str:
    """A rotation limit as the figure prints it: the convention's singular set starred."""
    if "angles' singular set" in limit:
        return "angle convention*"
    return limit.replace("J1^-1", "J$_1^{-1}$")
