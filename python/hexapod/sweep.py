"""Sweeps too large for one call: a Monte Carlo of the pose error that manufacturing
tolerances cause (`tolerance`) and a search over geometry parameters (`designs`).

Both split their samples into chunks. The chunks run on local threads by default (the batch
calls inside release the GIL, so the threads run in parallel) or, given a
`dask.distributed.Client`, as tasks on that cluster, unchanged (`pip install
"hexapod[cluster]"` installs dask's distributed scheduler; the core import of `hexapod` does
not need it). Every sample draws its random numbers from its own stream,
`SeedSequence(seed, spawn_key=(index,))`, so the result depends on the seed alone: not on
the chunk size, the number of threads or the cluster, bit for bit (tested). A chunk that
raises is run once more; if it fails again the sweep stops with `SweepError`, which names
the chunk and its samples: a result never silently lacks a chunk.

See docs/sweeps.md for the model of each sweep and the meaning of every figure.
"""

from __future__ import annotations

import importlib
import itertools
import math
import os
import sys
import warnings
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ThreadPoolExecutor, wait
from dataclasses import dataclass, field
from typing import Any, TypeVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._core import HexapodError, Machine
from .calibration import Geometry, parameters_of
from .trajectory import tilted_circle

__all__ = [
    "DESIGN_PARAMETERS",
    "DesignScore",
    "DesignSweep",
    "SweepError",
    "ToleranceResult",
    "designs",
    "pose_error",
    "symmetric_design",
    "tolerance",
]

Array = NDArray[np.float64]
T = TypeVar("T")

#: The tolerance keys of `tolerance`, with the shape each value broadcasts to.
TOLERANCE_SHAPES = {"base": (6, 3), "platform": (6, 3), "offset": (6,)}

#: The most pose evaluations (samples x poses) one `tolerance` call keeps (16 B each).
MAX_EVALUATIONS = 200_000_000

#: The geometry parameters `symmetric_design` (and so `designs`) varies, with their units.
DESIGN_PARAMETERS = {
    "base_radius": "m: the mean distance of the base joints from their centre, in the base plane",
    "platform_radius": "m: the same for the platform joints, in the platform plane",
    "base_spacing": "rad: the angle between the two base joints of each pair (struts 2k, 2k+1)",
    "platform_spacing": "rad: the same for the platform joints",
    "length_min": "m: the shortest strut length",
    "length_max": "m: the longest strut length",
}


class SweepError(HexapodError):
    """A chunk of a sweep failed twice (its first failure is retried once): the message names
    the chunk, its samples and the error, which is also the exception's `__cause__`."""


def _bad(argument: str, message: str) -> ValueError:
    return ValueError(f"{argument}: {message}")


# ----------------------------------------------------------------------------------------
# Chunks on threads or on a cluster.


Progress = Callable[[float], object] | bool | None
"""A progress report: a callable given the fraction of chunks done, True for a line on
stderr, or None."""


def _progress_of(progress: Progress, what: str) -> Callable[[float], object] | None:
    if progress is True:

        def show(fraction: float) -> None:
            end = "\n" if fraction >= 1.0 else ""
            print(f"\r{what}: {fraction:6.1%}", end=end, file=sys.stderr, flush=True)

        return show
    if progress is False or progress is None:
        return None
    if not callable(progress):
        raise _bad("progress", f"expected a callable, True or None, got {progress!r}")
    return progress


def _progress_call(progress: Callable[[float], object] | None, done: int, total: int) -> None:
    if progress is not None:
        progress(done / total)


def _run_chunks(
    work: Callable[..., T],
    chunks: Sequence[tuple[Any, ...]],
    client: Any,
    threads: int,
    progress: Callable[[float], object] | None,
    describe: Callable[[int], str],
) -> list[T]:
    """`work(*chunk)` for every chunk, in chunk order; one retry per chunk. Locally at most
    two chunks per thread are queued, so that stopping (an error, Ctrl-C, a `progress` that
    raises) does not wait for the rest of the sweep."""
    if client is not None:
        return _run_on_cluster(work, chunks, client, progress, describe)
    results: dict[int, T] = {}
    tries = dict.fromkeys(range(len(chunks)), 0)
    queue = iter(range(len(chunks)))
    pool = ThreadPoolExecutor(max_workers=threads)
    try:
        pending: dict[Future[T], int] = {}
        for k in itertools.islice(queue, 2 * threads):
            pending[pool.submit(work, *chunks[k])] = k
        while pending:
            finished, _ = wait(pending, return_when=FIRST_COMPLETED)
            for fut in finished:
                k = pending.pop(fut)
                tries[k] += 1
                error = fut.exception()
                if error is None:
                    results[k] = fut.result()
                    _progress_call(progress, len(results), len(chunks))
                    for nxt in itertools.islice(queue, 1):
                        pending[pool.submit(work, *chunks[nxt])] = nxt
                elif tries[k] < 2:
                    pending[pool.submit(work, *chunks[k])] = k
                else:
                    raise SweepError(
                        f"chunk {k} ({describe(k)}) failed twice: {type(error).__name__}: {error}"
                    ) from error
    finally:
        pool.shutdown(wait=True, cancel_futures=True)
    return [results[k] for k in range(len(chunks))]


def _run_on_cluster(
    work: Callable[..., T],
    chunks: Sequence[tuple[Any, ...]],
    client: Any,
    progress: Callable[[float], object] | None,
    describe: Callable[[int], str],
) -> list[T]:
    try:
        from distributed import as_completed  # type: ignore[attr-defined,unused-ignore]
    except ImportError as e:  # pragma: no cover - a client implies distributed
        raise ImportError(
            'a Dask client needs dask\'s distributed scheduler: pip install "hexapod[cluster]"'
        ) from e
    # pure=False: every chunk is its own task even where two chunks' arguments are equal;
    # retries=1: the scheduler runs a failed task once more (on any worker).
    futures = [client.submit(work, *c, pure=False, retries=1) for c in chunks]
    index = {f.key: k for k, f in enumerate(futures)}
    results: dict[int, T] = {}
    try:
        for fut in as_completed(futures):  # type: ignore[no-untyped-call,unused-ignore]
            k = index[fut.key]
            if fut.status != "finished":  # "error", or "cancelled" (a lost worker, say)
                error = fut.exception() if fut.status == "error" else None
                cause = f"{type(error).__name__}: {error}" if error is not None else fut.status
                raise SweepError(
                    f"chunk {k} ({describe(k)}) failed twice on the cluster: {cause}"
                ) from error
            results[k] = fut.result()
            _progress_call(progress, len(results), len(chunks))
    finally:
        for f in futures:
            f.release()
    return [results[k] for k in range(len(chunks))]


def _chunk_ranges(samples: int, chunk_size: int) -> list[tuple[int, int]]:
    return [(a, min(a + chunk_size, samples)) for a in range(0, samples, chunk_size)]


def _check_count(name: str, value: object, low: int = 1) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < low:
        raise _bad(name, f"expected an integer >= {low}, got {value!r}")
    return int(value)


def _threads(threads: int | None) -> int:
    if threads is None:
        return os.cpu_count() or 1
    return _check_count("threads", threads)


# ----------------------------------------------------------------------------------------
# Tolerances.


@dataclass(frozen=True)
class ToleranceResult:
    """The pose errors of a tolerance sweep: `errors[s, p]` is sample `s`'s (position m,
    orientation rad) error at pose `p` (NaN where its forward kinematics did not converge,
    counted in `failures`); the per-pose statistics are over the converged samples."""

    poses: Array
    errors: Array
    failures: NDArray[np.int64]
    position: dict[str, Array] = field(repr=False)
    orientation: dict[str, Array] = field(repr=False)

    def summary(self) -> str:
        """A short table: the statistics' worst value over the poses."""
        lines = ["error        mean        sigma       p99         max"]
        for name, stats, scale, unit in (
            ("position", self.position, 1e6, "um"),
            ("orientation", self.orientation, 1e6, "urad"),
        ):
            with warnings.catch_warnings():  # poses no sample reached are NaN throughout
                warnings.simplefilter("ignore", RuntimeWarning)
                row = [np.nanmax(stats[k]) * scale for k in ("mean", "std", "p99", "max")]
            lines.append(f"{name:<12} " + " ".join(f"{v:<11.4g}" for v in row) + f" {unit}")
        lines.append(
            f"samples {self.errors.shape[0]}, poses {self.errors.shape[1]}, "
            f"non-converged {int(self.failures.sum())}"
        )
        return "\n".join(lines)


def _tolerance_arrays(tolerances: Mapping[str, ArrayLike]) -> dict[str, Array]:
    if not isinstance(tolerances, Mapping):
        raise _bad(
            "tolerances",
            f"expected a mapping of {sorted(TOLERANCE_SHAPES)}, got {type(tolerances).__name__}",
        )
    unknown = set(tolerances) - set(TOLERANCE_SHAPES)
    if unknown:
        raise _bad(
            f"tolerances[{sorted(unknown)[0]!r}]", f"unknown key; known: {sorted(TOLERANCE_SHAPES)}"
        )
    out = {}
    for key, shape in TOLERANCE_SHAPES.items():
        raw = np.asarray(tolerances.get(key, 0.0), dtype=np.float64)
        try:
            value = np.broadcast_to(raw, shape).copy()
        except ValueError:
            raise _bad(
                f"tolerances[{key!r}]",
                f"expected a scalar or an array broadcastable to {shape}, got shape {raw.shape}",
            ) from None
        if not np.all(np.isfinite(value)) or np.any(value < 0):
            raise _bad(f"tolerances[{key!r}]", "expected finite values >= 0")
        out[key] = value
    return out


def _perturbation(tol: dict[str, Array], seed: int, index: int) -> tuple[Array, Array, Array]:
    """Sample `index`'s joint and offset errors: uniform in ± the tolerance, from its own
    random stream."""
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(index,)))
    return tuple(  # type: ignore[return-value]
        rng.uniform(-1.0, 1.0, TOLERANCE_SHAPES[k]) * tol[k] for k in ("base", "platform", "offset")
    )


def _reached(real: Machine, lengths: Array, guess: Array) -> tuple[Array, Array, NDArray[np.bool_]]:
    """The poses, rotations and convergence of `real`'s forward kinematics from `guess` to
    `lengths`; where the batch raises (a singular pose in it), pose by pose, a pose that
    raises counted as not converged."""
    try:
        fk = real.fk(lengths, guess=guess, check_limits=False)
        return np.asarray(fk.q), np.asarray(fk.rotation), np.asarray(fk.converged, dtype=bool)
    except HexapodError:
        pass
    q = np.full(guess.shape, np.nan)
    rot = np.full((len(guess), 3, 3), np.nan)
    ok = np.zeros(len(guess), dtype=bool)
    for p in range(len(guess)):
        try:
            one = real.fk(lengths[p], guess=guess[p], check_limits=False)
        except HexapodError:
            continue
        q[p], rot[p], ok[p] = np.asarray(one.q), np.asarray(one.rotation), bool(one.converged)
    return q, rot, ok


def _rotation_angle(a: Array, b: Array) -> Array:
    """The angle of `a bᵀ` for rotation matrices (..., 3, 3), accurate near 0:
    ‖a - b‖_F = 2√2 sin(θ/2)."""
    diff = np.sqrt(np.sum((a - b) ** 2, axis=(-2, -1)))
    angle: Array = 2.0 * np.arcsin(np.minimum(diff / (2.0 * math.sqrt(2.0)), 1.0))
    return angle


def pose_error(
    real: Machine, lengths: ArrayLike, poses: ArrayLike, rotations: ArrayLike | None = None
) -> tuple[Array, NDArray[np.bool_]]:
    """The error (P, 2: position m, orientation rad) of the poses `real` reaches with
    `lengths` (P, 6) against the intended `poses` (P, 6), its forward kinematics started at
    them, and whether each converged (NaN errors where not). `rotations` (P, 3, 3), the
    poses' rotations, when the caller has them."""
    q0 = np.asarray(poses, dtype=np.float64)
    rot0 = np.asarray(real.rotation(q0) if rotations is None else rotations)
    q, rot, ok = _reached(real, np.asarray(lengths, dtype=np.float64), q0)
    errors = np.full((len(q0), 2), np.nan)
    errors[ok, 0] = np.linalg.norm(q[ok, :3] - q0[ok, :3], axis=1)
    errors[ok, 1] = _rotation_angle(rot[ok], rot0[ok])
    return errors, ok


def _tolerance_chunk(
    machine: Machine,
    tol: dict[str, Array],
    poses: Array,
    seed: int,
    start: int,
    stop: int,
) -> tuple[Array, NDArray[np.bool_]]:
    """Samples `start..stop`: each perturbed machine driven to the nominal machine's lengths
    (plus its strut offsets), its forward kinematics from the nominal pose, the error."""
    geometry, model = parameters_of(machine), Geometry(machine)
    lengths = machine.ik(poses, check_limits=False)
    rot_nominal = machine.rotation(poses)
    errors = np.full((stop - start, len(poses), 2), np.nan)
    converged = np.zeros((stop - start, len(poses)), dtype=bool)
    for s, index in enumerate(range(start, stop)):
        d_base, d_platform, d_offset = _perturbation(tol, seed, index)
        perturbed = geometry + np.concatenate([d_base.ravel(), d_platform.ravel(), d_offset])
        try:
            # The geometry alone: a perturbed machine whose home leaves the stroke still is one.
            real = model.machine(perturbed)
        except HexapodError:  # not a machine at all (architecturally singular): no pose reached
            continue
        # The strut that reports l is l + offset long.
        errors[s], converged[s] = pose_error(real, lengths + d_offset, poses, rot_nominal)
    return errors, converged


def _statistics(x: Array) -> dict[str, Array]:
    """Per-pose statistics over the samples (axis 0), NaNs (non-converged) left out; a pose
    no sample reached gets NaN statistics without numpy's all-NaN warning."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        return {
            "mean": np.nanmean(x, axis=0),
            "std": np.nanstd(x, axis=0, ddof=1),  # NaN from a single sample: no spread known
            "p99": np.nanpercentile(x, 99.0, axis=0),
            "max": np.nanmax(x, axis=0),
        }


def tolerance(
    machine: Machine,
    tolerances: Mapping[str, ArrayLike],
    poses: ArrayLike,
    samples: int,
    seed: int,
    client: Any = None,
    *,
    chunk_size: int = 50,
    threads: int | None = None,
    progress: Progress = None,
) -> ToleranceResult:
    """Monte Carlo of the pose error that joint-position and strut-offset tolerances cause.

    `tolerances` maps "base", "platform" (m, each joint coordinate; a scalar, (3,) per axis
    or (6, 3) per joint) and "offset" (m, each strut's length offset; scalar or (6,)) to the
    half-width of a uniform error: every sample draws each coordinate's error from U(-t, t).
    For each sample, the machine with those errors is driven to the lengths the nominal
    `machine`'s inverse kinematics gives for each of `poses` ((P, 6) or (6,)), its struts
    `offset` longer than they report; its forward kinematics from the nominal pose gives the
    pose it reaches, and the error is that pose's distance (m) and rotation angle (rad) from
    the nominal one. Returns per-pose mean, sigma, 99th percentile and max of both.

    `samples` in chunks of `chunk_size` run on `threads` local threads (default: all cores)
    or, given a `dask.distributed.Client` as `client`, on its cluster; the result is the same
    bit for bit either way. `progress` is called with the fraction of chunks done (True: a
    line on stderr shows it). A perturbed machine that cannot reach a pose (its forward
    kinematics does not converge or meets a singularity there) is NaN at that pose and
    counted in `failures`.
    """
    if not isinstance(machine, Machine):
        raise _bad("machine", f"expected a hexapod.Machine, got {type(machine).__name__}")
    tol = _tolerance_arrays(tolerances)
    q = np.atleast_2d(np.asarray(poses, dtype=np.float64))
    if q.ndim != 2 or q.shape[1] != 6 or q.shape[0] == 0:
        raise _bad("poses", f"expected shape (6,) or (P, 6) with P >= 1, got {np.shape(poses)}")
    if not np.all(np.isfinite(q)):
        raise _bad("poses", "expected finite values")
    samples = _check_count("samples", samples)
    if samples * len(q) > MAX_EVALUATIONS:
        raise _bad(
            "samples",
            f"{samples} samples x {len(q)} poses keep {16 * samples * len(q) / 1e9:.3g} GB of "
            f"errors; at most {MAX_EVALUATIONS:.0e} evaluations per call (split the sweep by "
            "seed ranges: the first n samples of a run are those of a run of n)",
        )
    seed = _check_count("seed", seed, low=0)
    chunk_size = _check_count("chunk_size", chunk_size)
    report = _progress_of(progress, "tolerance sweep")
    ranges = _chunk_ranges(samples, chunk_size)
    chunks = [(machine, tol, q, seed, a, b) for a, b in ranges]
    parts = _run_chunks(
        _tolerance_chunk,
        chunks,
        client,
        _threads(threads),
        report,
        lambda k: f"samples {ranges[k][0]}..{ranges[k][1] - 1}",
    )
    errors = np.concatenate([e for e, _ in parts])
    failures = np.sum(~np.concatenate([c for _, c in parts]), axis=0).astype(np.int64)
    return ToleranceResult(
        poses=q,
        errors=errors,
        failures=failures,
        position=_statistics(errors[:, :, 0]),
        orientation=_statistics(errors[:, :, 1]),
    )


# ----------------------------------------------------------------------------------------
# Designs.


def _up(machine: Machine) -> Array:
    g = np.asarray(machine.gravity, dtype=np.float64)
    norm = float(np.linalg.norm(g))
    if norm == 0.0:
        raise _bad("template", "has no gravity, so no base plane: give it a gravity vector")
    return -g / norm


def _plane_basis(normal: Array) -> tuple[Array, Array]:
    """Two unit vectors spanning the plane normal to `normal`, the first along the world
    axis least aligned with it."""
    axis = np.zeros(3)
    axis[int(np.argmin(np.abs(normal)))] = 1.0
    e1 = axis - normal * (axis @ normal)
    e1 /= np.linalg.norm(e1)
    return e1, np.cross(normal, e1)


def _respaced(points: Array, normal: Array, radius: float | None, spacing: float | None) -> Array:
    """`points` (6, 3) with their in-plane radius about their centroid scaled to `radius`
    (their mean) and each pair (2k, 2k+1) turned apart to `spacing` about the pair's mean
    angle; the out-of-plane coordinates kept."""
    centre = points.mean(axis=0)
    e1, e2 = _plane_basis(normal)
    rel = points - centre
    height = rel @ normal
    x, y = rel @ e1, rel @ e2
    r, phi = np.hypot(x, y), np.arctan2(y, x)
    if radius is not None:
        r = r * (radius / r.mean())
    if spacing is not None:
        for k in range(3):
            a, b = phi[2 * k], phi[2 * k + 1]
            gap = math.remainder(b - a, 2.0 * math.pi)
            mean = a + 0.5 * gap
            sign = 1.0 if gap >= 0.0 else -1.0
            phi[2 * k], phi[2 * k + 1] = mean - sign * spacing / 2, mean + sign * spacing / 2
    out: Array = (
        centre
        + np.outer(r * np.cos(phi), e1)
        + np.outer(r * np.sin(phi), e2)
        + np.outer(height, normal)
    )
    return out


def symmetric_design(template: Machine, **parameters: float) -> Machine:
    """`template` with the geometry parameters of `DESIGN_PARAMETERS` changed: the base
    joints lie about their centroid in the plane normal to gravity, the platform joints in
    the platform's plane at home (normal to gravity there), each joint's height above its
    plane kept. Parameters not given keep the template's values, so
    `symmetric_design(m)` is `m`'s geometry to rounding."""
    unknown = set(parameters) - set(DESIGN_PARAMETERS)
    if unknown:
        raise _bad(
            sorted(unknown)[0], f"unknown design parameter; known: {sorted(DESIGN_PARAMETERS)}"
        )
    for name, value in parameters.items():
        if (
            isinstance(value, bool)
            or not isinstance(value, (int, float, np.integer, np.floating))
            or not math.isfinite(value)
        ):
            raise _bad(name, f"expected a finite number, got {value!r}")
        if name.endswith("_radius") or name.startswith("length_"):
            if value <= 0:
                raise _bad(name, f"expected a length > 0 m, got {value!r}")
        elif not 0 <= value < 2 * math.pi / 3:
            raise _bad(
                name,
                f"expected an angle in [0, 2 pi/3) rad (pairs 120 degrees apart), got {value!r}",
            )
    up = _up(template)
    rot_home = np.asarray(template.rotation(template.home), dtype=np.float64)
    d = template.to_dict()
    d["base"] = {
        **d["base"],
        "points": _respaced(
            np.asarray(template.base_points),
            up,
            parameters.get("base_radius"),
            parameters.get("base_spacing"),
        ).tolist(),
    }
    d["platform"] = {
        **d["platform"],
        "points": _respaced(
            np.asarray(template.platform_points),
            rot_home.T @ up,
            parameters.get("platform_radius"),
            parameters.get("platform_spacing"),
        ).tolist(),
    }
    struts = dict(d["struts"])
    for key in ("length_min", "length_max"):
        if key in parameters:
            struts[key] = float(parameters[key])
    d["struts"] = struts
    return Machine.from_dict(d)


@dataclass(frozen=True)
class DesignScore:
    """The default score of a design (a callable for `designs`, picklable for a cluster):
    the machine `symmetric_design(template, **parameters)`, then

    - `workspace`: the fraction of a cube of `grid`³ positions, ± `half_width` m about home
      at the home orientation, inside the workspace (`Machine.in_workspace`: stroke, joint
      limits, conditioning, the angle convention);
    - `worst_cond`: the largest cond(J1⁻¹) over those positions (inf if none is inside);
    - `peak_force`: the largest |F| (N) of frictionless inverse dynamics along the section 9.1
      tilted circle of `radius` m at `circle_samples` times (NaN if the circle leaves the
      stroke; `circle_fits` says which);
    - `feasible`: 0 for a design that is not a valid machine (its home outside its stroke,
      say), which then has no workspace, and 1 otherwise.
    """

    template: Machine
    half_width: float = 0.2
    grid: int = 7
    radius: float = 0.40
    circle_samples: int = 201

    def __post_init__(self) -> None:
        if not isinstance(self.template, Machine):
            raise _bad("template", f"expected a hexapod.Machine, got {self.template!r}")
        if not self.template.has_mass_properties:
            raise _bad("template", "needs mass properties for the peak force on the circle")
        for name in ("half_width", "radius"):
            value = getattr(self, name)
            if not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0:
                raise _bad(name, f"expected a finite number > 0, got {value!r}")
        _check_count("grid", self.grid, low=2)
        _check_count("circle_samples", self.circle_samples, low=2)

    def __call__(self, parameters: Mapping[str, float]) -> dict[str, float]:
        """The scores of the design `parameters`; a design that is not a valid machine (its
        home outside its stroke, say) scores as infeasible: `feasible` 0, no workspace."""
        try:
            return {"feasible": 1.0, **self._scores(symmetric_design(self.template, **parameters))}
        except HexapodError:  # not a machine, or one the circle meets a singularity of
            return {
                "feasible": 0.0,
                "workspace": 0.0,
                "worst_cond": math.inf,
                "peak_force": math.nan,
                "circle_fits": 0.0,
            }

    def _scores(self, m: Machine) -> dict[str, float]:
        home = np.asarray(m.home, dtype=np.float64)
        ticks = np.linspace(-self.half_width, self.half_width, self.grid)
        xyz = np.stack(np.meshgrid(ticks, ticks, ticks, indexing="ij"), axis=-1).reshape(-1, 3)
        q = np.tile(home, (len(xyz), 1))
        q[:, :3] += xyz
        inside = np.asarray(m.in_workspace(q), dtype=bool)
        if inside.any():
            worst = float(np.max(np.asarray(m.singularity(q[inside]).cond_j1inv)))
        else:
            worst = math.inf
        traj = tilted_circle("trapezoid", m, radius=self.radius)
        qs, qds, qdds, _ = traj.sample(np.linspace(0.0, traj.duration, self.circle_samples))
        lengths = m.ik(qs, check_limits=False)
        lo, hi = m.stroke
        fits = bool(np.all((lengths >= lo) & (lengths <= hi)))
        peak = float(np.max(np.abs(m.inverse_dynamics(qs, qds, qdds)))) if fits else math.nan
        return {
            "workspace": float(inside.mean()),
            "worst_cond": worst,
            "peak_force": peak,
            "circle_fits": float(fits),
        }


@dataclass(frozen=True)
class DesignSweep:
    """The designs of a sweep, best first: `rows[k]` holds design `k`'s `index` (its sample
    number), its parameters and its scores. Ranked by `key` (default: feasible designs
    first, then those the circle fits, then the larger workspace, then the smaller worst
    cond(J1⁻¹), then the smaller peak force)."""

    parameters: tuple[str, ...]
    rows: list[dict[str, float]]

    def to_pandas(self) -> Any:
        """The rows as a pandas DataFrame (pandas is optional)."""
        try:
            pd = importlib.import_module("pandas")
        except ImportError as e:
            raise ImportError("DesignSweep.to_pandas needs pandas: pip install pandas") from e
        return pd.DataFrame(self.rows)

    def best(self) -> dict[str, float]:
        """The parameters of the best design."""
        return {k: self.rows[0][k] for k in self.parameters}


def _default_rank(row: Mapping[str, float]) -> tuple[float, ...]:
    def low(x: float) -> float:
        return math.inf if math.isnan(x) else x

    return (
        -row.get("feasible", 1.0),
        -row.get("circle_fits", 0.0),
        -row.get("workspace", 0.0),
        low(row.get("worst_cond", math.inf)),
        low(row.get("peak_force", math.inf)),
        row["index"],
    )


def _design_parameters(
    ranges: Mapping[str, Sequence[float]], seed: int, index: int
) -> dict[str, float]:
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(index,)))
    # In sorted order of the names, so that the order a mapping lists them in does not matter.
    return {name: float(rng.uniform(ranges[name][0], ranges[name][1])) for name in sorted(ranges)}


def _design_chunk(
    ranges: Mapping[str, Sequence[float]],
    evaluate: Callable[[Mapping[str, float]], Mapping[str, float]],
    seed: int,
    start: int,
    stop: int,
) -> list[dict[str, float]]:
    rows = []
    for index in range(start, stop):
        params = _design_parameters(ranges, seed, index)
        scores = evaluate(params)
        rows.append({"index": float(index), **params, **{k: float(v) for k, v in scores.items()}})
    return rows


def designs(
    parameter_ranges: Mapping[str, Sequence[float]],
    evaluate: Callable[[Mapping[str, float]], Mapping[str, float]] | None = None,
    samples: int = 64,
    seed: int = 0,
    client: Any = None,
    *,
    chunk_size: int = 4,
    threads: int | None = None,
    progress: Progress = None,
    key: Callable[[Mapping[str, float]], Any] | None = None,
) -> DesignSweep:
    """A design sweep: `samples` designs, each parameter of `parameter_ranges` (name →
    (low, high)) drawn uniformly from its range, scored by `evaluate(parameters) → {score:
    value}` (default `DesignScore(Machine.ingersoll())`, whose parameters are those of
    `DESIGN_PARAMETERS`), returned best first (`DesignSweep`; `key` ranks the rows, default
    as `DesignSweep` says). Chunks of `chunk_size` designs run on local threads or on a Dask
    client's cluster, with the same result bit for bit."""
    if not isinstance(parameter_ranges, Mapping) or not parameter_ranges:
        raise _bad("parameter_ranges", "expected a non-empty mapping of name -> (low, high)")
    ranges: dict[str, tuple[float, float]] = {}
    for name, bounds in parameter_ranges.items():
        try:
            lo, hi = (float(b) for b in bounds)
        except (TypeError, ValueError):
            raise _bad(
                f"parameter_ranges[{name!r}]", f"expected (low, high), got {bounds!r}"
            ) from None
        if not (math.isfinite(lo) and math.isfinite(hi) and lo <= hi):
            raise _bad(
                f"parameter_ranges[{name!r}]", f"expected finite low <= high, got ({lo}, {hi})"
            )
        ranges[name] = (lo, hi)
    if evaluate is None:
        unknown = set(ranges) - set(DESIGN_PARAMETERS)
        if unknown:
            raise _bad(
                f"parameter_ranges[{sorted(unknown)[0]!r}]",
                f"not a parameter of the default score; known: {sorted(DESIGN_PARAMETERS)}",
            )
        evaluate = DesignScore(Machine.ingersoll())
    if not callable(evaluate):
        raise _bad("evaluate", f"expected a callable (parameters -> scores), got {evaluate!r}")
    samples = _check_count("samples", samples)
    seed = _check_count("seed", seed, low=0)
    chunk_size = _check_count("chunk_size", chunk_size)
    report = _progress_of(progress, "design sweep")
    spans = _chunk_ranges(samples, chunk_size)
    chunks = [(ranges, evaluate, seed, a, b) for a, b in spans]
    parts = _run_chunks(
        _design_chunk,
        chunks,
        client,
        _threads(threads),
        report,
        lambda k: f"designs {spans[k][0]}..{spans[k][1] - 1}",
    )
    rows = [row for part in parts for row in part]
    rows.sort(key=key or _default_rank)
    return DesignSweep(parameters=tuple(ranges), rows=rows)
