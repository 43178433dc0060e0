"""hexapod.sweep: the tolerance Monte Carlo against a first-order model written here from the
geometry alone, the design sweep's geometry and ranking, chunking and retries, and a Dask
LocalCluster of two workers giving the local result bit for bit."""

from __future__ import annotations

import math
import threading
from collections.abc import Mapping
from pathlib import Path

import numpy as np
import pytest

import hexapod
from hexapod import sweep

TOL = {"base": 1e-3, "platform": 1e-3, "offset": 5e-4}


def poses(m: hexapod.Machine, n: int = 5) -> np.ndarray:
    rng = np.random.default_rng(7)
    return np.asarray(m.home) + rng.uniform(-1.0, 1.0, (n, 6)) * [0.1, 0.1, 0.1, 0.05, 0.05, 0.05]


def rotation_vector_first_order(
    m: hexapod.Machine,
    q: np.ndarray,
    d_base: np.ndarray,
    d_platform: np.ndarray,
    d_offset: np.ndarray,
) -> np.ndarray:
    """The first-order pose error [δx; δθ] of one pose, from the geometry: the strut i of the
    perturbed machine, n_iᵀ (δx + δθ x R p_i + R δp_i - δb_i) = δl_i, solved for (δx, δθ)."""
    rot = np.asarray(m.rotation(q))
    base, plat = np.asarray(m.base_points), np.asarray(m.platform_points)
    arm = plat @ rot.T  # R p_i
    a = q[:3] + arm
    n = (a - base) / np.linalg.norm(a - base, axis=1, keepdims=True)
    plucker = np.hstack([n, np.cross(arm, n)])  # rows [n_iᵀ, (R p_i x n_i)ᵀ]
    rhs = d_offset + np.sum(n * d_base, axis=1) - np.sum(n * (d_platform @ rot.T), axis=1)
    return np.linalg.solve(plucker, rhs)


def test_zero_tolerances_give_zero_error(ss: hexapod.Machine) -> None:
    r = sweep.tolerance(ss, {}, poses(ss), samples=4, seed=1, threads=1)
    assert r.errors.shape == (4, 5, 2)
    assert np.nanmax(r.errors) < 1e-9
    assert r.failures.tolist() == [0] * 5


@pytest.mark.parametrize("joints", ["SS", "US", "SU"])
def test_errors_match_the_first_order_model(joints: str) -> None:
    """Small tolerances (1 µm): each sample's error against the linear model of the same
    perturbation, to 1e-4 relative (the second-order terms are ~1e-6 of the first)."""
    m = hexapod.Machine.ingersoll(joints)
    q = poses(m, 3)
    tol = {"base": 1e-6, "platform": 1e-6, "offset": 1e-6}
    r = sweep.tolerance(m, tol, q, samples=6, seed=3, threads=1)
    arrays = sweep._tolerance_arrays(tol)
    for s in range(6):
        d_base, d_platform, d_offset = sweep._perturbation(arrays, 3, s)
        for p in range(len(q)):
            lin = rotation_vector_first_order(m, q[p], d_base, d_platform, d_offset)
            pos, ang = r.errors[s, p]
            assert pos == pytest.approx(np.linalg.norm(lin[:3]), rel=1e-4)
            assert ang == pytest.approx(np.linalg.norm(lin[3:]), rel=1e-4)


def test_the_statistics_are_the_per_pose_reductions(ss: hexapod.Machine) -> None:
    r = sweep.tolerance(ss, TOL, poses(ss), samples=40, seed=5, threads=1)
    pos = r.errors[:, :, 0]
    assert np.array_equal(r.position["max"], pos.max(axis=0))
    np.testing.assert_allclose(r.position["mean"], pos.mean(axis=0), rtol=1e-15)
    np.testing.assert_allclose(r.position["std"], pos.std(axis=0, ddof=1), rtol=1e-13)
    np.testing.assert_allclose(r.orientation["p99"], np.percentile(r.errors[:, :, 1], 99, axis=0))
    # 1 mm joint errors move a pose by millimetres, not by metres or micrometres.
    assert 1e-4 < r.position["mean"].max() < 2e-2
    assert "non-converged 0" in r.summary()


def test_the_result_depends_on_the_seed_alone(ss: hexapod.Machine) -> None:
    q = poses(ss)
    a = sweep.tolerance(ss, TOL, q, samples=23, seed=11, threads=1, chunk_size=50)
    b = sweep.tolerance(ss, TOL, q, samples=23, seed=11, threads=2, chunk_size=4)
    c = sweep.tolerance(ss, TOL, q, samples=23, seed=12, threads=2, chunk_size=4)
    assert np.array_equal(a.errors, b.errors)
    assert not np.array_equal(a.errors, c.errors)
    # The first samples do not depend on how many follow.
    d = sweep.tolerance(ss, TOL, q, samples=5, seed=11, threads=1)
    assert np.array_equal(d.errors, a.errors[:5])


def test_progress_reaches_one(ss: hexapod.Machine) -> None:
    seen: list[float] = []
    sweep.tolerance(
        ss, TOL, poses(ss), samples=9, seed=1, chunk_size=2, threads=2, progress=seen.append
    )
    assert len(seen) == 5 and seen == sorted(seen) and seen[-1] == 1.0


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"tolerances": {"bse": 1e-3}}, r"tolerances\['bse'\]: unknown key"),
        ({"tolerances": {"base": -1e-3}}, r"tolerances\['base'\]: expected finite values >= 0"),
        ({"tolerances": {"offset": [1e-3, 2e-3]}}, r"tolerances\['offset'\]: expected a scalar"),
        ({"poses": np.zeros((3, 5))}, r"poses: expected shape"),
        ({"poses": [0.0, 0.3, math.nan, 0.0, -1.5, 0.0]}, r"poses: expected finite"),
        ({"samples": 0}, r"samples: expected an integer >= 1"),
        ({"seed": -1}, r"seed: expected an integer >= 0"),
        ({"chunk_size": 2.5}, r"chunk_size: expected an integer"),
        ({"threads": 0}, r"threads: expected an integer >= 1"),
    ],
)
def test_bad_tolerance_arguments(ss: hexapod.Machine, kwargs: dict, match: str) -> None:
    args = {"tolerances": TOL, "poses": poses(ss), "samples": 3, "seed": 0, **kwargs}
    with pytest.raises(ValueError, match=match):
        sweep.tolerance(ss, **args)


# ------------------------------------------------------------------------------------------
# Designs.


def test_symmetric_design_keeps_the_template_and_sets_the_parameters(ss: hexapod.Machine) -> None:
    same = sweep.symmetric_design(ss)
    np.testing.assert_allclose(same.base_points, ss.base_points, atol=1e-12)
    np.testing.assert_allclose(same.platform_points, ss.platform_points, atol=1e-12)
    d = sweep.symmetric_design(
        ss,
        base_radius=1.5,
        platform_radius=0.3,
        base_spacing=0.2,
        platform_spacing=0.5,
        length_min=2.4,
        length_max=4.5,
    )
    up = -np.asarray(ss.gravity) / np.linalg.norm(ss.gravity)
    rot_home = np.asarray(ss.rotation(ss.home))
    for pts, template, normal, radius, spacing in (
        (np.asarray(d.base_points), np.asarray(ss.base_points), up, 1.5, 0.2),
        (np.asarray(d.platform_points), np.asarray(ss.platform_points), rot_home.T @ up, 0.3, 0.5),
    ):
        # About the template's centroid (which the design keeps).
        rel = pts - template.mean(axis=0)
        flat = rel - np.outer(rel @ normal, normal)
        r = np.linalg.norm(flat, axis=1)
        assert r.mean() == pytest.approx(radius, rel=1e-12)
        for k in range(3):
            u, v = flat[2 * k] / r[2 * k], flat[2 * k + 1] / r[2 * k + 1]
            assert math.acos(np.clip(u @ v, -1, 1)) == pytest.approx(spacing, abs=1e-12)
    assert d.stroke == (2.4, 4.5)
    # Heights above the planes are the template's.
    np.testing.assert_allclose(
        np.asarray(d.base_points) @ up, np.asarray(ss.base_points) @ up, atol=1e-12
    )
    with pytest.raises(ValueError, match="base_radus: unknown design parameter"):
        sweep.symmetric_design(ss, base_radus=1.0)


def test_design_sweep_ranks_and_reproduces(ss: hexapod.Machine) -> None:
    ranges = {"platform_radius": (0.15, 0.35), "length_max": (3.6, 4.4)}
    a = sweep.designs(ranges, samples=8, seed=2, threads=1)
    b = sweep.designs(ranges, samples=8, seed=2, threads=2, chunk_size=3)
    assert a.rows == b.rows
    assert sorted(r["index"] for r in a.rows) == list(range(8))
    ranks = [sweep._default_rank(r) for r in a.rows]
    assert ranks == sorted(ranks)
    for row in a.rows:
        assert 0.15 <= row["platform_radius"] <= 0.35 and 3.6 <= row["length_max"] <= 4.4
        again = sweep.DesignScore(ss)({k: row[k] for k in ranges})
        for k, v in again.items():  # NaN (a circle outside the stroke) equals NaN here
            assert v == row[k] or (math.isnan(v) and math.isnan(row[k])), k
    assert set(a.best()) == set(ranges)


def test_design_score_sees_a_short_stroke(ss: hexapod.Machine) -> None:
    """A stroke that home barely fits leaves the workspace small and the circle outside."""
    lengths = np.asarray(ss.ik(ss.home))
    tight = sweep.DesignScore(ss)(
        {"length_min": lengths.min() - 1e-3, "length_max": lengths.max() + 1e-3}
    )
    wide = sweep.DesignScore(ss)({})
    assert tight["workspace"] < wide["workspace"]
    assert tight["circle_fits"] == 0.0 and math.isnan(tight["peak_force"])
    assert wide["circle_fits"] == 1.0 and wide["peak_force"] > 0


@pytest.mark.parametrize(
    ("ranges", "match"),
    [
        ({}, "parameter_ranges: expected a non-empty mapping"),
        (
            {"base_radius": (2.0, 1.0)},
            r"parameter_ranges\['base_radius'\]: expected finite low <= high",
        ),
        ({"base_radius": 1.0}, r"parameter_ranges\['base_radius'\]: expected \(low, high\)"),
        (
            {"radius": (1.0, 2.0)},
            r"parameter_ranges\['radius'\]: not a parameter of the default score",
        ),
    ],
)
def test_bad_design_ranges(ranges: Mapping, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        sweep.designs(ranges, samples=2)


class Flaky:
    """Fails one call (a worker lost once): the retry of its chunk completes the sweep."""

    def __init__(self) -> None:
        self.lock = threading.Lock()
        self.failures = 0

    def __call__(self, params: Mapping[str, float]) -> dict[str, float]:
        with self.lock:
            if params["x"] > 0.5 and self.failures == 0:
                self.failures += 1
                raise RuntimeError("lost once")
        return {"score": params["x"]}


def always_fails(params: Mapping[str, float]) -> dict[str, float]:
    if params["x"] > 0.5:
        raise RuntimeError("this design breaks the evaluator")
    return {"score": params["x"]}


def test_a_failed_chunk_is_retried_once_then_reported() -> None:
    ranges = {"x": (0.0, 1.0)}
    flaky = Flaky()
    got = sweep.designs(
        ranges, flaky, samples=6, seed=4, chunk_size=2, threads=2, key=lambda r: r["index"]
    )
    assert [r["index"] for r in got.rows] == list(range(6)) and flaky.failures == 1
    with pytest.raises(
        sweep.SweepError, match=r"chunk \d \(designs \d\.\.\d\) failed twice: RuntimeError"
    ) as e:
        sweep.designs(ranges, always_fails, samples=6, seed=4, chunk_size=2, threads=1)
    assert isinstance(e.value.__cause__, RuntimeError)
    assert isinstance(e.value, hexapod.HexapodError)


# ------------------------------------------------------------------------------------------
# Dask.


@pytest.fixture(scope="module")
def client():  # type: ignore[no-untyped-def]
    distributed = pytest.importorskip("distributed")
    import sys

    import cloudpickle

    # The workers cannot import this test module: its evaluators travel by value.
    cloudpickle.register_pickle_by_value(sys.modules[__name__])
    with (
        distributed.LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
        ) as cluster,
        distributed.Client(cluster) as c,
    ):
        yield c


def test_the_cluster_gives_the_local_result_bit_for_bit(client, ss: hexapod.Machine) -> None:  # type: ignore[no-untyped-def]
    q = poses(ss)
    local = sweep.tolerance(ss, TOL, q, samples=20, seed=9, chunk_size=3, threads=2)
    seen: list[float] = []
    remote = sweep.tolerance(
        ss, TOL, q, samples=20, seed=9, client=client, chunk_size=5, progress=seen.append
    )
    assert np.array_equal(local.errors, remote.errors, equal_nan=True)
    for key in ("mean", "std", "p99", "max"):
        assert np.array_equal(local.position[key], remote.position[key])
    assert seen[-1] == 1.0
    ranges = {"platform_radius": (0.15, 0.35)}
    assert (
        sweep.designs(ranges, samples=4, seed=1, client=client).rows
        == sweep.designs(ranges, samples=4, seed=1, threads=1).rows
    )


class FailsOnceAcrossProcesses:
    """Fails the first call with `x > 0.5` in any worker process (a marker file records that
    it has failed), then succeeds: only the scheduler's retry of that task completes the
    sweep."""

    def __init__(self, marker: Path) -> None:
        self.marker = marker

    def __call__(self, params: Mapping[str, float]) -> dict[str, float]:
        if params["x"] > 0.5:
            try:
                with open(self.marker, "x"):
                    pass
            except FileExistsError:
                return {"score": params["x"]}
            raise RuntimeError("lost once")
        return {"score": params["x"]}


def test_a_chunk_failing_once_on_the_cluster_is_retried(client, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    ranges = {"x": (0.0, 1.0)}
    marker = tmp_path / "failed-once"
    got = sweep.designs(
        ranges, FailsOnceAcrossProcesses(marker), samples=6, seed=4, chunk_size=2, client=client
    )
    assert marker.exists()  # it did fail once
    want = sweep.designs(ranges, FailsOnceAcrossProcesses(marker), samples=6, seed=4, threads=1)
    assert got.rows == want.rows and sorted(r["index"] for r in got.rows) == list(range(6))


def test_a_chunk_failing_on_the_cluster_is_reported(client) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(sweep.SweepError, match=r"failed twice on the cluster: RuntimeError"):
        sweep.designs(
            {"x": (0.0, 1.0)}, always_fails, samples=6, seed=4, chunk_size=2, client=client
        )


def test_samples_whose_home_leaves_the_stroke_still_count(ss: hexapod.Machine) -> None:
    """A stroke 0.5 mm wider than home needs, and 1 mm joint errors: many perturbed machines
    would not load as machine files; as geometry they are evaluated all the same."""
    home = np.asarray(ss.ik(ss.home))
    d = ss.to_dict()
    d["struts"] = {**d["struts"], "length_min": float(home.min()) - 5e-4}
    tight = hexapod.Machine.from_dict(d)
    r = sweep.tolerance(tight, TOL, poses(ss), samples=10, seed=1, threads=1)
    assert r.failures.sum() == 0 and np.all(np.isfinite(r.errors))


def test_huge_tolerances_count_failures_instead_of_raising(ss: hexapod.Machine) -> None:
    r = sweep.tolerance(ss, {"base": 1.0}, poses(ss), samples=6, seed=1, threads=1)
    assert r.failures.sum() > 0
    assert np.isnan(r.errors).sum() == 2 * r.failures.sum()
    assert "non-converged" in r.summary()


def test_one_sample_has_no_sigma(ss: hexapod.Machine) -> None:
    r = sweep.tolerance(ss, TOL, poses(ss), samples=1, seed=1, threads=1)
    assert np.all(np.isnan(r.position["std"])) and np.all(np.isfinite(r.position["max"]))


def test_seeds_do_not_share_streams() -> None:
    a = sweep._tolerance_arrays(TOL)
    first = sweep._perturbation(a, 2**32, 0)[0]
    assert not np.array_equal(first, sweep._perturbation(a, 0, 1)[0])
    assert not np.array_equal(first, sweep._perturbation(a, 0, 0)[0])


def test_infeasible_designs_are_rows_not_errors() -> None:
    got = sweep.designs(
        {"length_min": (2.5, 3.5), "length_max": (3.0, 4.0)}, samples=6, seed=3, threads=1
    )
    assert len(got.rows) == 6
    feasible = [r["feasible"] for r in got.rows]
    assert 0.0 in feasible and feasible == sorted(feasible, reverse=True)
    for r in got.rows:
        if r["feasible"] == 0.0:
            assert r["workspace"] == 0.0 and r["circle_fits"] == 0.0


def test_the_parameter_order_does_not_change_the_designs() -> None:
    a = sweep.designs(
        {"platform_radius": (0.15, 0.35), "length_max": (3.6, 4.4)}, samples=3, seed=2, threads=1
    )
    b = sweep.designs(
        {"length_max": (3.6, 4.4), "platform_radius": (0.15, 0.35)}, samples=3, seed=2, threads=1
    )
    assert [{k: r[k] for k in sorted(r)} for r in a.rows] == [
        {k: r[k] for k in sorted(r)} for r in b.rows
    ]


def test_a_progress_that_raises_stops_the_sweep_at_once() -> None:
    calls = []
    lock = threading.Lock()

    def count(params: Mapping[str, float]) -> dict[str, float]:
        with lock:
            calls.append(params["x"])
        return {"score": params["x"]}

    def stop(fraction: float) -> None:
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        sweep.designs(
            {"x": (0.0, 1.0)}, count, samples=10_000, seed=1, chunk_size=1, threads=2, progress=stop
        )
    assert len(calls) <= 8  # the chunks queued when it raised, not the sweep's 10 000


def test_progress_true_shows_a_line_on_stderr(
    ss: hexapod.Machine, capsys: pytest.CaptureFixture[str]
) -> None:
    sweep.tolerance(ss, TOL, poses(ss), samples=4, seed=1, chunk_size=2, threads=1, progress=True)
    err = capsys.readouterr().err
    assert "tolerance sweep: 100.0%" in err and err.endswith("\n")


@pytest.mark.parametrize(
    ("params", "match"),
    [
        ({"base_radius": -1.0}, "base_radius: expected a length > 0"),
        ({"platform_spacing": 3.0}, r"platform_spacing: expected an angle in \[0, 2 pi/3\)"),
        ({"length_max": True}, "length_max: expected a finite number"),
    ],
)
def test_bad_design_parameters(ss: hexapod.Machine, params: dict, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        sweep.symmetric_design(ss, **params)


def test_bad_design_scores() -> None:
    with pytest.raises(ValueError, match="grid: expected an integer >= 2"):
        sweep.DesignScore(hexapod.Machine.ingersoll(), grid=1)
    with pytest.raises(ValueError, match="evaluate: expected a callable"):
        sweep.designs({"x": (0.0, 1.0)}, "score", samples=2)  # type: ignore[arg-type]
