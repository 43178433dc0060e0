"""The calibration study: a synthetic built machine (the nominal one with 1 mm joint errors
and 0.5 mm strut offsets, seeded), 60 measured poses spread over the workspace with a laser
tracker's noise (10 um, 20 urad), `hexapod.calibration.calibrate`, and what it buys: the
recovered parameters against the truth in sigma, and the pose error over the workspace
before and after."""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .. import calibration
from .._core import Machine
from ..sweep import pose_error

__all__ = [
    "CalibrationStudy",
    "calibration_study",
    "format_summary",
    "plot",
    "pose_errors",
    "statistics",
    "write_csv",
]

Array = NDArray[np.float64]

JOINT_ERROR = 1e-3
"""Half-width of each joint coordinate's error, m (uniform)."""
OFFSET_ERROR = 0.5e-3
"""Half-width of each strut's length offset, m (uniform)."""
POSITION_NOISE = 10e-6
"""The tracker's position noise, m (1 sigma per axis)."""
ANGLE_NOISE = 20e-6
"""The tracker's orientation noise, rad (1 sigma per axis of a small rotation)."""
SPREAD = (0.15, 0.15, 0.15, 0.15, 0.15, 0.15)
"""The poses: home ± these (m, rad), uniform, those inside the built machine's workspace."""


@dataclass(frozen=True)
class CalibrationStudy:
    """`truth` (42,) the built machine's parameters; `result` the calibration from the
    `measured` poses (with noise) and the reported `lengths`; `before` and `after` the
    position (m) and orientation (rad) errors, (P, 2), at the `check` poses of the
    workspace when the nominal and the calibrated model command the machine."""

    machine: Machine
    truth: Array
    poses: Array
    measured: Array
    lengths: Array
    result: calibration.Calibration
    check: Array
    before: Array
    after: Array


def _rotation(w: Array) -> Array:
    """exp([w]x) of rotation vectors (N, 3) (Rodrigues)."""
    theta = np.linalg.norm(w, axis=1)[:, None, None]
    k = np.zeros((len(w), 3, 3))
    k[:, 0, 1], k[:, 0, 2], k[:, 1, 2] = -w[:, 2], w[:, 1], -w[:, 0]
    k = k - np.transpose(k, (0, 2, 1))
    safe = np.where(theta > 0, theta, 1.0)
    a, b = np.sin(safe) / safe, (1 - np.cos(safe)) / safe**2
    out: Array = np.eye(3) + a * k + b * (k @ k)
    return out


def _workspace_poses(machine: Machine, built: Machine, n: int, rng: np.random.Generator) -> Array:
    """`n` poses uniform in home ± `SPREAD` inside both machines' workspaces."""
    home = np.asarray(machine.home, dtype=np.float64)
    found: list[Array] = []
    for _ in range(100):
        if sum(len(f) for f in found) >= n:
            break
        q = home + rng.uniform(-1.0, 1.0, (4 * n, 6)) * np.asarray(SPREAD)
        ok = np.asarray(machine.in_workspace(q), dtype=bool) & np.asarray(
            built.in_workspace(q), dtype=bool
        )
        found.append(q[ok])
    if sum(len(f) for f in found) < n:
        raise calibration.CalibrationError(
            f"fewer than {n} of {400 * n} poses within home ± {SPREAD} are inside the "
            "workspace: the machine's workspace is too small for the study"
        )
    return np.concatenate(found)[:n]


def pose_errors(
    built: Machine, built_offsets: Array, model: Machine, model_offsets: Array, q: Array
) -> Array:
    """The (position m, orientation rad) error at each pose of `q` when `model` (with its
    offsets) commands the `built` machine: the lengths the model says the machine reports
    at `q`, then the pose the built machine reaches with them."""
    commanded = calibration.reported_lengths(model, model_offsets, q)
    errors, ok = pose_error(built, commanded + built_offsets, q)
    if not np.all(ok):
        raise calibration.CalibrationError("the built machine's forward kinematics failed")
    return errors


def calibration_study(
    machine: Machine | None = None,
    seed: int = 1,
    poses: int = 60,
    checks: int = 500,
    progress: Callable[[float], object] | None = None,
) -> CalibrationStudy:
    """Run the study on `machine` (default the Ingersoll machine): see the module doc."""
    m = Machine.ingersoll() if machine is None else machine
    if poses < 7:
        raise ValueError(f"poses: expected at least 7 (42 parameters), got {poses}")
    rng = np.random.default_rng(seed)
    truth = calibration.parameters_of(m) + np.concatenate(
        [rng.uniform(-JOINT_ERROR, JOINT_ERROR, 36), rng.uniform(-OFFSET_ERROR, OFFSET_ERROR, 6)]
    )
    built = calibration.machine_with(m, truth)
    q = _workspace_poses(m, built, poses, rng)
    lengths = calibration.reported_lengths(built, truth[36:], q)
    turn = _rotation(rng.normal(0.0, ANGLE_NOISE, (len(q), 3)))
    measured = np.asarray(
        m.pose(
            q[:, :3] + rng.normal(0.0, POSITION_NOISE, (len(q), 3)),
            turn @ np.asarray(m.rotation(q)),
            q,
        )
    )
    if progress is not None:
        progress(0.2)
    result = calibration.calibrate(m, measured, lengths)
    if progress is not None:
        progress(0.8)
    check = _workspace_poses(m, built, checks, rng)
    before = pose_errors(built, truth[36:], m, np.zeros(6), check)
    after = pose_errors(built, truth[36:], result.machine, result.offsets, check)
    if progress is not None:
        progress(1.0)
    return CalibrationStudy(m, truth, q, measured, lengths, result, check, before, after)


def csv_columns() -> list[str]:
    """The columns of `write_csv`'s file."""
    return ["parameter", "nominal_m", "truth_m", "estimate_m", "sigma_m", "error_sigma"]


def _error_sigma(study: CalibrationStudy) -> Array:
    r = study.result
    truth = study.truth[[calibration.PARAMETER_NAMES.index(n) for n in r.parameters]]
    out: Array = (r.estimate - truth) / r.std
    return out


def write_csv(
    study: CalibrationStudy,
    path: str | os.PathLike[str],
    progress: Callable[[float], object] | None = None,
) -> None:
    """One row per parameter: nominal, truth, estimate, sigma (m) and (estimate - truth)/sigma."""
    r = study.result
    z = _error_sigma(study)
    truth = study.truth[[calibration.PARAMETER_NAMES.index(n) for n in r.parameters]]
    lines = [",".join(csv_columns())]
    for k, name in enumerate(r.parameters):
        lines.append(
            f"{name},{r.nominal[k]:.12g},{truth[k]:.12g},{r.estimate[k]:.12g},"
            f"{r.std[k]:.6g},{z[k]:.4g}"
        )
    with open(path, "w") as f:
        f.write("\n".join(lines) + "\n")
    if progress is not None:
        progress(1.0)


def statistics(errors: Array) -> dict[str, float]:
    """Max and RMS of the position (m) and orientation (rad) errors."""
    return {
        "position_max": float(errors[:, 0].max()),
        "position_rms": float(np.sqrt(np.mean(errors[:, 0] ** 2))),
        "angle_max": float(errors[:, 1].max()),
        "angle_rms": float(np.sqrt(np.mean(errors[:, 1] ** 2))),
    }


def format_summary(study: CalibrationStudy) -> str:
    """The study's table: the fit, then the pose error before and after."""
    r = study.result
    z = _error_sigma(study)
    b, a = statistics(study.before), statistics(study.after)
    lines = [
        f"{len(study.poses)} poses, noise {POSITION_NOISE * 1e6:g} um and "
        f"{ANGLE_NOISE * 1e6:g} urad; joint errors ±{JOINT_ERROR * 1e3:g} mm, "
        f"offsets ±{OFFSET_ERROR * 1e3:g} mm",
        f"residual RMS {r.residual_rms * 1e6:.3g} um; parameters within "
        f"{np.nanmax(np.abs(z)):.2f} sigma of the truth (worst); "
        f"{len(r.unidentifiable)} unidentifiable combinations",
        "",
        f"pose error over {len(study.check)} workspace poses   before       after",
    ]
    for label, key, scale in (
        ("position max (um)", "position_max", 1e6),
        ("position RMS (um)", "position_rms", 1e6),
        ("orientation max (urad)", "angle_max", 1e6),
        ("orientation RMS (urad)", "angle_rms", 1e6),
    ):
        lines.append(f"{label:<41}{b[key] * scale:<12.4g} {a[key] * scale:.4g}")
    return "\n".join(lines)


def plot(study: CalibrationStudy, path: str | os.PathLike[str]) -> Any:
    """Two panels: each parameter's (estimate - truth)/sigma, and the pose errors before and
    after over the workspace (needs matplotlib)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    z = _error_sigma(study)
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(12, 4.5))
    ax1.bar(range(len(z)), z, color="tab:blue")
    for y in (-4, 4):
        ax1.axhline(y, color="tab:red", lw=0.8, ls="--")
    ax1.set_xticks(
        range(0, len(z), 6),
        [study.result.parameters[k] for k in range(0, len(z), 6)],
        rotation=45,
        ha="right",
        fontsize=8,
    )
    ax1.set_ylabel("(estimate - truth) / sigma")
    ax1.set_title("recovered parameters")
    bins = np.geomspace(
        max(min(study.after[:, 0].min(), study.before[:, 0].min()), 1e-9),
        max(study.before[:, 0].max(), study.after[:, 0].max()) * 1.01,
        40,
    )
    ax2.hist(study.before[:, 0] * 1e6, bins=bins * 1e6, alpha=0.6, label="nominal model")
    ax2.hist(study.after[:, 0] * 1e6, bins=bins * 1e6, alpha=0.6, label="calibrated")
    ax2.set_xscale("log")
    ax2.set_xlabel("position error over the workspace (um)")
    ax2.set_ylabel("poses")
    ax2.legend()
    ax2.set_title("pose error, before and after")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return fig
