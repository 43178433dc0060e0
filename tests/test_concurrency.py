"""Trust under concurrency: batch calls from several threads at once, on one shared Machine
and on separate ones, give exactly the single-threaded results (the batch calls release the
GIL, so the threads really run together); machines and results pickle and work across
`multiprocessing` workers. The long soak run is `make soak` (benches/soak.py)."""

from __future__ import annotations

import multiprocessing
import pickle
import threading
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

import hexapod
from hexapod import trajectory


def _workload(m: hexapod.Machine, seed: int) -> list[np.ndarray]:
    """A mixed batch workload: kinematics, FK, dynamics with and without friction, the
    coupled state derivative and a short simulation."""
    rng = np.random.default_rng(seed)
    n = 400
    q = np.asarray(m.home) + rng.uniform(-1, 1, (n, 6)) * [0.1, 0.1, 0.1, 0.2, 0.2, 0.2]
    qd = rng.uniform(-1, 1, (n, 6)) * 0.3
    qdd = rng.uniform(-1, 1, (n, 6)) * 2.0
    out = [m.ik(q), m.jacobian_inv(q), m.jacobian_inv_dot(q, qd)]
    out.append(m.fk(m.ik(q), guess=np.tile(m.home, (n, 1))).q)
    f = m.inverse_dynamics(q, qd, qdd)
    out += [f, m.forward_dynamics(q, qd, f), m.mass_matrix(q)]
    ff = m.inverse_dynamics(q, qd, qdd, friction=True)
    out += [ff, m.forward_dynamics(q, qd, ff, friction=True)]
    x = np.hstack([q, qd, rng.uniform(-5, 5, (n, 6))])
    v = rng.uniform(-20, 20, (n, 6))
    out += [m.state_derivative(x, v), m.state_derivative(x, v, friction=True)]
    r = m.simulate(0.05, 1e-3, trajectory.tilted_circle("scurve"), friction=seed % 2 == 1)
    out += [r.q, r.current]
    return out


def _run_threads(jobs: list[Callable[[], list[np.ndarray]]]) -> list[list[np.ndarray]]:
    results: list[Any] = [None] * len(jobs)
    errors: list[BaseException] = []
    start = threading.Barrier(len(jobs))

    def run(k: int) -> None:
        try:
            start.wait()
            results[k] = jobs[k]()
        except BaseException as e:
            errors.append(e)

    threads = [threading.Thread(target=run, args=(k,)) for k in range(len(jobs))]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors, errors
    return results


def _same(a: list[np.ndarray], b: list[np.ndarray]) -> bool:
    return len(a) == len(b) and all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))


@pytest.mark.parametrize("shared", [True, False], ids=["one shared machine", "separate machines"])
def test_threads_give_the_single_threaded_results_exactly(shared: bool) -> None:
    seeds = [1, 2, 3, 4]
    base = hexapod.Machine.ingersoll("SU")
    reference = [_workload(base, s) for s in seeds]
    machines = [base if shared else pickle.loads(pickle.dumps(base)) for _ in seeds]
    for _ in range(2):
        got = _run_threads(
            [lambda m=m, s=s: _workload(m, s) for m, s in zip(machines, seeds, strict=True)]
        )
        for k, s in enumerate(seeds):
            assert _same(got[k], reference[k]), f"thread with seed {s}"


def test_errors_in_threads_stay_in_their_thread() -> None:
    """A thread whose batch fails gets its own error (with its row); the others finish."""
    m = hexapod.Machine.ingersoll()
    bad = np.tile(m.home, (50, 1))
    bad[37, 1] = 10.0  # far out of the stroke

    def failing() -> list[np.ndarray]:
        with pytest.raises(hexapod.StrutOutOfRangeError) as e:
            m.ik(bad)
        assert e.value.row == 37
        return []

    got = _run_threads([failing, lambda: _workload(m, 5), failing, lambda: _workload(m, 6)])
    assert _same(got[1], _workload(m, 5)) and _same(got[3], _workload(m, 6))


def test_machines_and_results_pickle() -> None:
    m = hexapod.Machine.example("desk")
    m2 = pickle.loads(pickle.dumps(m))
    assert m2 == m and np.array_equal(m2.ik(m2.home), m.ik(m.home))
    r = m.fk(m.ik(np.asarray(m.home) + np.array([0.01, 0, 0, 0, 0, 0.1])), history=True)
    r2 = pickle.loads(pickle.dumps(r))
    for name in ("q", "rotation", "iterations", "residual", "converged", "history"):
        assert np.array_equal(getattr(r2, name), getattr(r, name)), name
    batch = m.fk(m.ik(np.tile(m.home, (3, 1))))
    assert np.array_equal(pickle.loads(pickle.dumps(batch)).q, batch.q)
    d = hexapod.Machine.ingersoll()
    rec = d.feedforward(trajectory.tilted_circle("scurve"), np.linspace(0, 1, 5), friction=True)
    rec2 = pickle.loads(pickle.dumps(rec))
    assert list(rec2.keys()) == list(rec.keys())
    assert np.array_equal(rec2.voltage, rec.voltage)
    assert np.array_equal(rec2.components["friction"], rec.components["friction"])
    sim = d.simulate(0.01, 1e-3, trajectory.tilted_circle("scurve"))
    sim2 = pickle.loads(pickle.dumps(sim))
    assert sim2.status == sim.status and np.array_equal(sim2.q, sim.q)


def _worker(args: tuple[hexapod.Machine, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    m, q = args
    return m.ik(q), m.inverse_dynamics(q, np.zeros_like(q), np.zeros_like(q), friction=True)


@pytest.mark.parametrize("method", ["fork", "spawn"])
def test_machines_work_across_multiprocessing_workers(method: str) -> None:
    m = hexapod.Machine.ingersoll("US")
    rng = np.random.default_rng(8)
    chunks = [np.asarray(m.home) + rng.uniform(-0.05, 0.05, (20, 6)) for _ in range(4)]
    with multiprocessing.get_context(method).Pool(2) as pool:
        got = pool.map(_worker, [(m, c) for c in chunks])
    for c, (l, f) in zip(chunks, got, strict=True):
        assert np.array_equal(l, m.ik(c))
        assert np.array_equal(f, m.inverse_dynamics(c, np.zeros_like(c), np.zeros_like(c), True))
