"""Kinematic calibration: the base and platform joint positions and the struts' length
offsets of a built machine, fitted to platform poses measured by an external instrument (a
laser tracker) and the strut lengths the machine reported at each.

The model of a measurement: the strut that reports `l_i` is `δ_i` longer, so
`l_i = ‖x + R p_i - b_i‖ - δ_i` at the measured pose `(x, R)`. `calibrate` finds the
parameters that minimise the squared differences between the reported lengths and the
model's (Levenberg-Marquardt, `scipy.optimize.least_squares`, with the exact Jacobian
`Machine.ik_parameter_jacobian`). The measurements decide which combinations of the
parameters they can see: the others (the singular directions of the Jacobian stacked over
the poses) are held at the nominal values and named in the report, never silently fixed.

See docs/calibration.md for the parameters, the report and the measurement file.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._core import HexapodError, Machine

__all__ = [
    "PARAMETER_NAMES",
    "PARAMETER_SETS",
    "Calibration",
    "CalibrationError",
    "Geometry",
    "calibrate",
    "machine_with",
    "parameters_of",
    "reported_lengths",
]

Array = NDArray[np.float64]

#: The 42 kinematic parameters in `Machine.ik_parameter_jacobian`'s column order (m).
PARAMETER_NAMES: tuple[str, ...] = (
    tuple(f"base[{i}].{a}" for i in range(6) for a in "xyz")
    + tuple(f"platform[{i}].{a}" for i in range(6) for a in "xyz")
    + tuple(f"offset[{i}]" for i in range(6))
)

#: The parameter sets `calibrate` fits, by name: their columns.
PARAMETER_SETS: dict[str, tuple[int, ...]] = {
    "joints+offsets": tuple(range(42)),
    "joints": tuple(range(36)),
    "base+offsets": tuple(range(18)) + tuple(range(36, 42)),
    "platform+offsets": tuple(range(18, 42)),
    "offsets": tuple(range(36, 42)),
}

#: A direction of the parameters whose singular value is below this fraction of the largest
#: is one the measurements cannot see (poses whose orientations differ by less than about
#: this many radians cannot separate a strut's base joint from its platform joint).
RCOND = 1e-6

#: A parameter whose unit vector has more than this norm in the unseen directions is not
#: determined by the measurements alone (sigma = inf); a basis-independent test.
NULL_SHARE = 1e-3

#: Seen directions whose standard deviation exceeds this (m) are named as weakly seen.
WEAK_SIGMA = 1e-3


class CalibrationError(HexapodError):
    """The measurements cannot calibrate the machine (too few poses, a fit that failed)."""


def parameters_of(machine: Machine, offsets: ArrayLike | None = None) -> Array:
    """The 42 parameters of `machine` (its base and platform points) with the length
    `offsets` (default 0), in `PARAMETER_NAMES`' order."""
    off = np.zeros(6) if offsets is None else np.asarray(offsets, dtype=np.float64)
    if off.shape != (6,):
        raise ValueError(f"offsets: expected shape (6,), got {off.shape}")
    if not np.all(np.isfinite(off)):
        raise ValueError("offsets: expected finite values")
    return np.concatenate(
        [np.asarray(machine.base_points).ravel(), np.asarray(machine.platform_points).ravel(), off]
    )


def machine_with(
    nominal: Machine, parameters: ArrayLike, *, geometry_only: bool = False
) -> Machine:
    """`nominal` with the base and platform points of the 42 `parameters` (the offsets,
    the last 6, are not part of a machine: see `reported_lengths`).

    With `geometry_only`, the machine is a model of the geometry alone (`Geometry`), for
    computing lengths and Jacobians anywhere. Without it the machine file's checks apply (a
    home out of the stroke raises `MachineFileError`)."""
    if geometry_only:
        return Geometry(nominal).machine(parameters)
    d = nominal.to_dict()
    base, platform = _points(parameters)
    d["base"] = {**d["base"], "points": base}
    d["platform"] = {**d["platform"], "points": platform}
    return Machine.from_dict(d)


def _points(parameters: ArrayLike) -> tuple[list[list[float]], list[list[float]]]:
    p = np.asarray(parameters, dtype=np.float64)
    if p.shape != (42,):
        raise ValueError(f"parameters: expected shape (42,), got {p.shape}")
    return p[:18].reshape(6, 3).tolist(), p[18:36].reshape(6, 3).tolist()


_OPEN_STROKE = (1e-6, 1e6)
"""The stroke of a geometry-only model (m): any length a real machine has."""


class Geometry:
    """The geometry of `nominal` as a model for other joint positions: `machine(parameters)`
    is `nominal` with those points, its stroke opened wide and its joint limits dropped, so
    that a trial geometry whose home leaves the real stroke is still a machine (and the
    checks' warnings about its size are not shown). The nominal machine file is read once,
    not per call."""

    def __init__(self, nominal: Machine) -> None:
        d = nominal.to_dict()
        d["struts"] = {**d["struts"], "length_min": _OPEN_STROKE[0], "length_max": _OPEN_STROKE[1]}
        d.pop("limits", None)
        self._dict = d

    def machine(self, parameters: ArrayLike) -> Machine:
        """The model with the 42 `parameters`' joint positions."""
        base, platform = _points(parameters)
        d = {
            **self._dict,
            "base": {**self._dict["base"], "points": base},
            "platform": {**self._dict["platform"], "points": platform},
        }
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return Machine.from_dict(d)


def reported_lengths(machine: Machine, offsets: ArrayLike, poses: ArrayLike) -> Array:
    """The lengths a machine with length `offsets` reports at `poses`: its geometric
    lengths less the offsets (stroke not checked)."""
    lengths: Array = np.asarray(machine.ik(poses, check_limits=False)) - np.asarray(offsets)
    return lengths


@dataclass(frozen=True)
class Calibration:
    """The result of `calibrate`.

    - `machine`: the calibrated machine (the nominal one with the fitted joint positions);
      `offsets` (6,), m: each strut is `offsets[i]` longer than it reports (add them to
      the reported lengths, or subtract them from the commanded ones: in LinuxCNC, the
      joints' home offsets);
    - `parameters`: the fitted parameters' names; `nominal`, `estimate`, `std` their
      nominal values, fitted values and standard deviations (m; inf where the measurements
      do not determine the parameter alone, see `unidentifiable`);
    - `residual_rms`: the RMS of the length residuals after the fit (m), `residuals`
      (N, 6) themselves; `initial_rms` before it;
    - `singular_values`: of the Jacobian of the residuals in the fitted parameters (m/m),
      descending; `unidentifiable`: the combinations of parameters the measurements cannot
      see, one string each (held at their nominal values); `weakly_seen`: the seen
      directions whose sigma exceeds `WEAK_SIGMA`, with it; `notes`: anything else the
      report says (a home the calibrated geometry had to derive);
    - `iterations`: the fit's function evaluations; `status`: scipy's message.
    """

    machine: Machine
    offsets: Array
    parameters: tuple[str, ...]
    nominal: Array
    estimate: Array
    std: Array
    residual_rms: float
    initial_rms: float
    residuals: Array
    singular_values: Array
    unidentifiable: tuple[str, ...]
    weakly_seen: tuple[str, ...]
    notes: tuple[str, ...]
    iterations: int
    status: str

    def all_parameters(self) -> Array:
        """The 42 parameters of the calibrated machine with its offsets."""
        return parameters_of(self.machine, self.offsets)

    def report(self) -> str:
        """The report as text: the fit, then each parameter's correction and sigma, then the
        combinations the measurements cannot see."""
        n = self.residuals.size
        lines = [
            f"calibration: {len(self.parameters)} parameters from {n // 6} poses ({n} lengths)",
            f"residual RMS {self.initial_rms * 1e6:.4g} um before, "
            f"{self.residual_rms * 1e6:.4g} um after "
            f"({self.iterations} evaluations; {self.status})",
            f"singular values {self.singular_values[0]:.3g} .. {self.singular_values[-1]:.3g}"
            f" (condition {_condition(self.singular_values):.3g})",
            "",
            f"{'parameter':<16}{'nominal (m)':>14}{'estimate (m)':>14}"
            f"{'change (um)':>13}{'sigma (um)':>12}",
        ]
        for name, a, b, s in zip(
            self.parameters, self.nominal, self.estimate, self.std, strict=True
        ):
            sigma = "unidentif." if not math.isfinite(s) else f"{s * 1e6:.3g}"
            lines.append(f"{name:<16}{a:>14.6f}{b:>14.6f}{(b - a) * 1e6:>13.2f}{sigma:>12}")
        lines += [f"note: {n}" for n in self.notes]
        if np.all(np.isnan(self.std)):
            lines += ["", "sigma n/a: as many parameters as lengths, no redundancy to estimate it"]
        if self.weakly_seen:
            lines += ["", f"{len(self.weakly_seen)} direction(s) seen only weakly:"]
            lines += [f"  {c}" for c in self.weakly_seen]
        if self.unidentifiable:
            lines += [
                "",
                f"{len(self.unidentifiable)} combination(s) the measurements cannot see "
                "(held at nominal):",
            ]
            lines += [f"  {c}" for c in self.unidentifiable]
        return "\n".join(lines)


def _condition(s: Array) -> float:
    return float(s[0] / s[-1]) if s[-1] > 0 else math.inf


def _combination(v: Array, names: Sequence[str]) -> str:
    """A null direction as a readable linear combination, its largest terms first:
    "base[0].x + platform[0].x" (moving both together changes no length)."""
    v = v / np.max(np.abs(v))
    order = sorted(range(v.size), key=lambda k: (-round(abs(float(v[k])), 9), k))
    text = ""
    for k in (k for k in order if abs(v[k]) > 1e-6):
        sign = "-" if v[k] < 0 else "+"
        size = "" if abs(abs(v[k]) - 1.0) < 1e-6 else f"{abs(v[k]):.3g} "
        text += (
            f" {sign} {size}{names[k]}" if text else f"{'-' if sign == '-' else ''}{size}{names[k]}"
        )
    return text


def _directions(jac: Array) -> tuple[Array, Array, Array]:
    """The singular values of `jac` (6N x k, 6N >= k), and orthonormal bases of the parameter
    directions it sees (singular value above `RCOND` of the largest) and of those it does
    not."""
    _, s, vt = np.linalg.svd(jac, full_matrices=False)
    seen = s > RCOND * s[0] if s.size and s[0] > 0 else np.zeros(s.size, dtype=bool)
    return s, vt[seen].T, vt[~seen].T


def _rref_columns(basis: Array) -> Array:
    """The same column space as `basis`, each column with a leading 1 at a pivot parameter
    where the others are 0 (Gauss-Jordan with partial pivoting on the transpose)."""
    a = basis.T.copy()  # rows are directions
    rows, cols = a.shape
    r = 0
    for c in range(cols):
        if r == rows:
            break
        p = r + int(np.argmax(np.abs(a[r:, c])))
        if abs(a[p, c]) < 1e-10:
            continue
        a[[r, p]] = a[[p, r]]
        a[r] /= a[r, c]
        for k in range(rows):
            if k != r:
                a[k] -= a[k, c] * a[r]
        r += 1
    a[np.abs(a) < 1e-12] = 0.0
    return a.T


def _named(unseen: Array, names: Sequence[str]) -> tuple[str, ...]:
    """The unseen directions as combinations of few parameters each (reduced row echelon
    form), by name."""
    if not unseen.shape[1]:
        return ()
    basis = _rref_columns(unseen)
    return tuple(_combination(basis[:, k], names) for k in range(basis.shape[1]))


def calibrate(
    nominal: Machine,
    poses: ArrayLike,
    lengths: ArrayLike,
    parameters: str = "joints+offsets",
    *,
    offsets: ArrayLike | None = None,
    max_evaluations: int = 200,
) -> Calibration:
    """Fit the `parameters` (a key of `PARAMETER_SETS`; default all 42) of `nominal` to
    measured `poses` (N, 6: position and orientation of the platform in W, in `nominal`'s
    angle convention) and the strut `lengths` (N, 6) the machine reported at each, from the
    nominal geometry and `offsets` (default 0).

    Levenberg-Marquardt on the length residuals, with the exact Jacobian. The directions of
    the parameters the measurements cannot see (singular values below `RCOND` of the
    largest, at the nominal parameters) are held at their nominal values and named in
    `Calibration.unidentifiable`; the parameters involved in them get sigma = inf. Raises
    `CalibrationError` for fewer than 7 poses (42 parameters need 42 lengths) or a fit that
    fails, `ValueError` for bad shapes or values."""
    if not isinstance(nominal, Machine):
        raise ValueError(f"nominal: expected a hexapod.Machine, got {type(nominal).__name__}")
    if not isinstance(parameters, str) or parameters not in PARAMETER_SETS:
        raise ValueError(
            f"parameters: expected one of {sorted(PARAMETER_SETS)}, got {parameters!r}"
        )
    if (
        isinstance(max_evaluations, bool)
        or not isinstance(max_evaluations, (int, np.integer))
        or max_evaluations < 1
    ):
        raise ValueError(f"max_evaluations: expected an integer >= 1, got {max_evaluations!r}")
    try:
        q = np.asarray(poses, dtype=np.float64)
        measured = np.asarray(lengths, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError("poses, lengths: expected arrays of numbers") from None
    if q.ndim != 2 or q.shape[1] != 6:
        raise ValueError(f"poses: expected shape (N, 6), got {q.shape}")
    if measured.shape != q.shape:
        raise ValueError(
            f"lengths: expected shape {q.shape} (one row per pose), got {measured.shape}"
        )
    for name, a in (("poses", q), ("lengths", measured)):
        bad = np.argwhere(~np.isfinite(a))
        if bad.size:
            r, c = (int(x) for x in bad[0])
            raise ValueError(f"{name}: row {r}, column {c} is not finite ({a[r, c]})")
    columns = np.asarray(PARAMETER_SETS[parameters])
    if 6 * len(q) < len(columns):
        raise CalibrationError(
            f"poses: {len(q)} poses give {6 * len(q)} lengths, fewer than the "
            f"{len(columns)} parameters of {parameters!r}: measure at least "
            f"{math.ceil(len(columns) / 6)} poses (a few times more for a useful fit)"
        )
    try:
        from scipy.optimize import least_squares  # type: ignore[import-untyped,unused-ignore]
    except ImportError as e:
        raise ImportError(
            "calibrate needs scipy: pip install scipy, or the extra: "
            'pip install "hexapod[calibration]"'
        ) from e

    start = parameters_of(nominal, offsets)

    def full(z: Array) -> Array:
        p = start.copy()
        p[columns] += seen @ z
        return p

    model = Geometry(nominal)

    def residual_of(p: Array) -> Array:
        m = model.machine(p)
        r: Array = (reported_lengths(m, p[36:], q) - measured).ravel()
        return r

    def jacobian_of(p: Array) -> Array:
        m = model.machine(p)
        jac: Array = np.asarray(m.ik_parameter_jacobian(q)).reshape(-1, 42)[:, columns]
        return jac

    # The directions the measurements see, at the nominal parameters: the fit moves in those
    # alone, so that the unseen ones keep their nominal values instead of drifting.
    _, seen, unseen = _directions(jacobian_of(start))
    r0 = residual_of(start)
    try:
        fit = least_squares(
            lambda z: residual_of(full(z)),
            np.zeros(seen.shape[1]),
            jac=lambda z: jacobian_of(full(z)) @ seen,
            method="lm",
            xtol=1e-15,
            ftol=1e-15,
            gtol=1e-15,
            max_nfev=max_evaluations,
        )
    except HexapodError as e:
        raise CalibrationError(f"the fit left any valid geometry: {e}") from e
    if fit.status <= 0:
        raise CalibrationError(f"the fit failed after {fit.nfev} evaluations: {fit.message}")
    p = full(fit.x)
    r_fit = residual_of(p)
    jac = jacobian_of(p)
    s: Array = np.asarray(np.linalg.svd(jac, compute_uv=False), dtype=np.float64)
    dof = r_fit.size - seen.shape[1]
    # The covariance s^2 (J^T J)^-1 in the seen directions, from the SVD of J restricted to
    # them (not from J^T J, which squares its condition).
    _, sv, vt = np.linalg.svd(jac @ seen, full_matrices=False)
    if dof > 0:
        s2 = float(r_fit @ r_fit) / dof
        directions = seen @ vt.T  # (k, r): the seen directions, each with its singular value
        with np.errstate(divide="ignore"):
            sigma_dir = np.sqrt(s2) / sv
        std = np.sqrt(np.sum((directions * sigma_dir) ** 2, axis=1))
    else:  # as many parameters as lengths: a fit with no redundancy has no error estimate
        directions, sigma_dir = seen @ vt.T, np.full(sv.size, math.nan)
        std = np.full(len(columns), math.nan)
    # Basis-independent: a parameter with any share in the unseen directions is not
    # determined by the measurements alone.
    if unseen.shape[1]:
        std[np.linalg.norm(unseen, axis=1) > NULL_SHARE] = math.inf
    names = tuple(PARAMETER_NAMES[k] for k in columns)
    notes: list[str] = []
    try:
        calibrated = machine_with(nominal, p)
    except HexapodError as e:
        # The nominal home may leave the stroke of the calibrated geometry (a machine that
        # homes at a stroke end): the calibrated machine then derives its own home.
        d, given = model.machine(p).to_dict(), nominal.to_dict()
        d["struts"] = {
            **d["struts"],
            **{k: given["struts"][k] for k in ("length_min", "length_max")},
        }
        limits = given.get("limits")
        if limits is not None:
            d["limits"] = limits
        d.pop("home", None)
        try:
            calibrated = Machine.from_dict(d)
        except HexapodError:
            raise CalibrationError(
                f"the calibrated geometry is not a valid machine with the nominal stroke "
                f"and limits ({e}): check the measurements, or widen the stroke"
            ) from e
        notes.append(
            f"the nominal home is not valid for the calibrated geometry ({e}); "
            "the calibrated machine derives its home"
        )
    return Calibration(
        notes=tuple(notes),
        machine=calibrated,
        offsets=p[36:].copy(),
        parameters=names,
        nominal=start[columns],
        estimate=p[columns],
        std=std,
        residual_rms=float(np.sqrt(np.mean(r_fit**2))),
        initial_rms=float(np.sqrt(np.mean(r0**2))),
        residuals=r_fit.reshape(-1, 6),
        singular_values=s,
        unidentifiable=_named(unseen, names),
        weakly_seen=tuple(
            f"{_combination(directions[:, k], names)} (sigma {sigma_dir[k]:.3g} m)"
            for k in range(sv.size)
            if sigma_dir[k] > WEAK_SIGMA
        ),
        iterations=int(fit.nfev),
        status=str(fit.message),
    )
