"""Throughput of `hexapod.sweep.tolerance`: pose evaluations (one perturbed machine's forward
kinematics at one pose) per second on one thread, on two, and on a Dask LocalCluster of two
worker processes, with the data a chunk moves.

`python benches/sweep.py [--quick]` (needs `dask[distributed]` for the cluster row). Each
figure is the median of repeated runs; the results of all three are checked to be equal.
"""

from __future__ import annotations

import argparse
import pickle
import statistics
import time

import numpy as np

import hexapod
from hexapod import sweep

TOL = {"base": 1e-3, "platform": 1e-3, "offset": 5e-4}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--quick", action="store_true", help="fewer samples and repeats")
    args = parser.parse_args()
    samples, repeat = (40, 2) if args.quick else (400, 5)
    m = hexapod.Machine.ingersoll()
    poses = np.asarray(m.home) + np.random.default_rng(0).uniform(-0.1, 0.1, (100, 6))
    evaluations = samples * len(poses)

    def timed(**kw: object) -> tuple[float, sweep.ToleranceResult]:
        times, result = [], None
        for _ in range(repeat):
            t0 = time.perf_counter()
            result = sweep.tolerance(m, TOL, poses, samples, seed=1, chunk_size=50, **kw)  # type: ignore[arg-type]
            times.append(time.perf_counter() - t0)
        assert result is not None
        return evaluations / statistics.median(times), result

    print(f"{samples} samples x {len(poses)} poses, chunks of 50 samples, median of {repeat}\n")
    print("| run | pose evaluations / s | µs per evaluation |")
    print("|---|---|---|")
    rows = [("1 thread", {"threads": 1}), ("2 threads", {"threads": 2})]
    reference = None
    for name, kw in rows:
        rate, result = timed(**kw)
        reference = reference if reference is not None else result.errors
        assert np.array_equal(result.errors, reference, equal_nan=True)
        print(f"| {name} | {rate:,.0f} | {1e6 / rate:.2f} |")
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        print("| LocalCluster | (dask[distributed] not installed) | |")
    else:
        with (
            LocalCluster(n_workers=2, threads_per_worker=1, dashboard_address=None) as cluster,
            Client(cluster) as client,
        ):
            sweep.tolerance(m, TOL, poses, 2, seed=1, client=client)  # warm the workers
            rate, result = timed(client=client)
            assert np.array_equal(result.errors, reference, equal_nan=True)
            print(f"| LocalCluster, 2 workers | {rate:,.0f} | {1e6 / rate:.2f} |")
    machine_bytes = len(pickle.dumps(m))
    print(
        f"\nper chunk: the machine {machine_bytes} B pickled, the poses {poses.nbytes} B, "
        f"the result {16 * 50 * len(poses)} B (50 samples)"
    )


if __name__ == "__main__":
    main()
