"""Pictures of a machine and its workspace (matplotlib, the optional `plot` extra; only the
`plot_*` functions import it). `hexapod workspace` and `hexapod draw` use them.

- `machine_geometry(m, q)`: the numbers behind a drawing: base and platform joint centres
  in W, strut lengths, the share of the stroke each uses, the forces at rest.
- `path_numbers(m, traj)`: the same along a trajectory: the strut lengths, the share of the
  stroke used and the rigid-body actuator forces at each sample, and their worst per strut.
- `plot_machine(geometry, path, ...)`: a 3-D picture of the machine at a pose, struts
  coloured by the stroke they use (or by force), optionally with a path drawn on it and the
  struts coloured by their worst along it.
- `plot_workspace(slice, ranges, path)`: the reachable set on a plane (coloured by the
  conditioning of J1⁻¹, the limit that stops it shaded outside) and the reachable rotation
  ranges at its centre.
"""

from __future__ import annotations

import os
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from ._core import HexapodError, Machine

__all__ = [
    "REASONS",
    "extreme_share",
    "machine_geometry",
    "path_numbers",
    "plot_machine",
    "plot_workspace",
]

Array = NDArray[np.float64]

REASONS = ("inside", "stroke", "spherical cone", "U joint", "conditioning", "formulation", "n/a")
"""The names of `Machine.workspace_slice`'s `reason` codes 0..6."""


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
    mass properties); and per strut along the path (6,): `stroke_used_min`,
    `stroke_used_max`, `stroke_used_extreme` (the share farthest from mid-stroke, see
    `extreme_share`) and `force_peak`, the largest |F| (N)."""
    t = np.linspace(0.0, float(traj.duration), samples)
    q, qd, qdd, _ = traj.sample(t)
    lengths = m.ik(q, check_limits=False)
    lo, hi = m.stroke
    try:
        force = m.inverse_dynamics(q, qd, qdd)
    except HexapodError:  # no mass properties, or a singular pose on the way
        force = np.full((samples, 6), np.nan)
    used = (lengths - lo) / (hi - lo)
    return {
        "t": t,
        "q": q,
        "lengths": lengths,
        "stroke_used": used,
        "force": force,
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
) -> None:
    """Draw the machine of `machine_geometry` into `path` (PNG or any format matplotlib
    infers): base and platform hexagons, the struts coloured by the share of the stroke
    they use (or by force, N), and `trajectory` (N, 3), a path of the platform's point, if
    given, with the world axis `vertical` drawn upwards. With `along` (a `path_numbers`
    result) the struts are coloured by their worst along the path instead (the share of the
    stroke used farthest from mid-stroke, or the peak |F|) and the path by the worst strut
    at each sample. Needs matplotlib."""
    from matplotlib import colormaps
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
    finite = values[np.isfinite(values)]
    if color == "stroke" or finite.size == 0:
        lo, hi = 0.0, 1.0
    else:
        lo, hi = float(finite.min()), float(finite.max())
        if along is not None:
            lo = 0.0
    norm = Normalize(lo, hi if hi > lo else lo + 1.0)
    cmap = colormaps["viridis"]
    for i in range(6):
        seg = np.vstack([base[i], plat[i]])
        c = cmap(norm(values[i])) if np.isfinite(values[i]) else "0.5"
        ax.plot(seg[:, 0], seg[:, 1], seg[:, 2], color=c, lw=3)
        mid = seg.mean(axis=0)
        ax.text(mid[0], mid[1], mid[2], f" {i + 1}", fontsize=8)
    if trajectory is not None and on_path is not None and np.isfinite(on_path).all():
        ax.scatter(
            trajectory[:, 0],
            trajectory[:, 1],
            trajectory[:, 2],
            c=cmap(norm(on_path)),
            s=4,
            label="path (the worst strut)",
        )
    elif trajectory is not None:
        ax.plot(trajectory[:, 0], trajectory[:, 1], trajectory[:, 2], "r-", lw=1, label="path")
    every = np.vstack([base, plat] + ([trajectory] if trajectory is not None else []))
    centre = (every.max(axis=0) + every.min(axis=0)) / 2
    half = (every.max(axis=0) - every.min(axis=0)).max() / 2
    for set_lim, c in zip((ax.set_xlim, ax.set_ylim, ax.set_zlim), centre, strict=True):
        set_lim(c - half, c + half)
    ax.set_box_aspect((1.0, 1.0, 1.0))  # equal limits and an equal box: lengths to scale
    ax.set_xlabel("X (m)")
    ax.set_ylabel("Y (m)")
    ax.set_zlabel("Z (m)")
    sm = __import__("matplotlib.cm", fromlist=["ScalarMappable"]).ScalarMappable(norm, cmap)
    label = "share of the stroke used" if color == "stroke" else "F (N)"
    if along is not None:
        label = "share of the stroke used, at its extreme" if color == "stroke" else "peak |F| (N)"
        label += " along the path"
    fig.colorbar(sm, ax=ax, shrink=0.6, label=label)
    ax.view_init(elev=20, azim=-60, vertical_axis=vertical)
    ax.legend(loc="upper left")
    ax.set_title(title)
    fig.savefig(path, dpi=110)


def plot_workspace(
    slice_: dict[str, Any],
    ranges: dict[str, tuple[float, float] | None],
    path: str | os.PathLike[str],
    title: str = "",
) -> None:
    """Draw a `Machine.workspace_slice` result (left: inside coloured by log10 cond(J1⁻¹),
    outside shaded by the limit that stops it) and the rotation ranges (right, degrees)
    into `path`. Needs matplotlib."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(12.0, 5.5), layout="constrained")
    left, right = fig.subplots(1, 2, width_ratios=[3, 2])
    u, v = slice_["u"], slice_["v"]
    inside = slice_["inside"]
    cond = np.where(inside, np.log10(slice_["cond_j1inv"]), np.nan)
    extent = (u[0], u[-1], v[0], v[-1])
    reason = np.where(inside, np.nan, slice_["reason"]).astype(float)
    left.imshow(reason, origin="lower", extent=extent, cmap="Greys", vmin=0, vmax=8, alpha=0.6)
    im = left.imshow(cond, origin="lower", extent=extent, cmap="viridis")
    fig.colorbar(im, ax=left, label="log10 cond(J1^-1) inside the workspace")
    left.set_xlabel(f"{slice_['plane'][0]} (m)")
    left.set_ylabel(f"{slice_['plane'][1]} (m)")
    codes = sorted({int(x) for x in np.unique(slice_["reason"]) if x != 0})
    left.set_title("outside (grey): " + ", ".join(REASONS[c] for c in codes) if codes else "")
    names = list(ranges)
    for k, name in enumerate(names):
        r = ranges[name]
        if r is None:
            continue
        lo, hi = np.degrees(r)
        right.barh(k, hi - lo, left=lo, color="tab:blue")
        right.text(hi, k, f" {lo:.1f} to {hi:.1f} deg", va="center", fontsize=9)
    known = [np.degrees(r) for r in ranges.values() if r is not None]
    if known:  # room on the right for the labels
        lo_all = min(float(r[0]) for r in known)
        hi_all = max(float(r[1]) for r in known)
        right.set_xlim(min(lo_all, 0.0) * 1.1, hi_all + 0.6 * (hi_all - min(lo_all, 0.0)))
    right.set_yticks(range(len(names)), [f"about {n}" for n in names])
    right.axvline(0, color="0.5", lw=0.8)
    right.set_xlabel("reachable rotation from the slice's pose (deg)")
    right.set_title("at the slice's centre")
    fig.suptitle(title)
    fig.savefig(path, dpi=110)
