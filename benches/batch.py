"""Batch calls from Python against vectorized numpy, and their scaling with `threads=`.

`python benches/batch.py [--quick]` (run by `make bench`): the inverse kinematics of N poses
through `Machine.ik` (one call, the GIL released, on 1 and 2 threads) against the same
inverse kinematics written as vectorized numpy (the rotations of all poses at once, then the
twelve joints' strut vectors by `einsum`), ns per pose; then forward dynamics, the state
derivative and fk per row on 1 and 2 threads. Each figure is the median of repeated runs.
The numpy version is checked against `Machine.ik` first (to 1e-12 m), so the two compute
the same thing.
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import statistics
import timeit
from collections.abc import Callable

import numpy as np

import hexapod

Q_HOME = np.array([0.0, 0.3, 0.0, 0.0, -math.pi / 2, 0.0])


def numpy_ik(base: np.ndarray, platform_points: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Strut lengths of N z-x-z poses (eqs. 3, 6-8), vectorized over the poses: the nine
    entries of every R = Rz(a1) Rx(a2) Rz(a3) (eq. 3), then each strut vector's three
    components as (N, 6) arrays (faster here than a batched matmul of 3x3 matrices)."""
    c1, c2, c3 = np.cos(q[:, 3:4]), np.cos(q[:, 4:5]), np.cos(q[:, 5:6])
    s1, s2, s3 = np.sin(q[:, 3:4]), np.sin(q[:, 4:5]), np.sin(q[:, 5:6])
    rot = (
        (c1 * c3 - s1 * c2 * s3, -c1 * s3 - s1 * c2 * c3, s1 * s2),
        (s1 * c3 + c1 * c2 * s3, -s1 * s3 + c1 * c2 * c3, -c1 * s2),
        (s2 * s3, s2 * c3, c2),
    )
    px, py, pz = platform_points.T
    squares = np.zeros((len(q), len(base)))
    for k in range(3):
        r0, r1, r2 = rot[k]
        d = q[:, k : k + 1] + r0 * px + r1 * py + r2 * pz - base[:, k]
        squares += d * d
    return np.sqrt(squares)


def ns_per_row(f: Callable[[], object], rows: int, number: int, repeat: int) -> float:
    return statistics.median(timeit.repeat(f, number=number, repeat=repeat)) / number / rows * 1e9


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--quick", action="store_true", help="fewer rows and repeats")
    args = parser.parse_args()
    rows, number, repeat = (10_000, 2, 3) if args.quick else (100_000, 5, 15)

    m = hexapod.Machine.ingersoll()
    assert m.orientation == "ZXZ"  # intrinsic: R = Rz(a1) Rx(a2) Rz(a3)
    base = np.asarray(m.base_points)
    plat = np.asarray(m.platform_points)
    rng = np.random.default_rng(0)
    q = Q_HOME + rng.uniform(-0.1, 0.1, (rows, 6))
    qd = rng.uniform(-0.5, 0.5, (rows, 6))
    force = np.full((rows, 6), -900.0)
    err = float(np.max(np.abs(numpy_ik(base, plat, q) - m.ik(q))))
    assert err < 1e-12, f"the numpy ik disagrees with Machine.ik by {err:.3g} m"

    print(f"{platform.python_implementation()} {platform.python_version()}, numpy {np.__version__}")
    print(f"{os.cpu_count()} cores; {rows} poses (home +- 0.1), median of {repeat} runs\n")
    numpy_ns = ns_per_row(lambda: numpy_ik(base, plat, q), rows, number, repeat)
    print("| call | ns per pose | numpy / this |")
    print("|---|---|---|")
    print(f"| vectorized numpy ik | {numpy_ns:.0f} | 1 |")
    for threads in (1, 2):
        t = ns_per_row(lambda th=threads: m.ik(q, threads=th), rows, number, repeat)
        print(f"| `m.ik(q, threads={threads})` | {t:.0f} | {numpy_ns / t:.1f} |")
    print()
    l = m.ik(q)
    calls: list[tuple[str, Callable[[int], object]]] = [
        ("jacobian_inv(q)", lambda t: m.jacobian_inv(q, threads=t)),
        ("forward_dynamics(q, qd, F)", lambda t: m.forward_dynamics(q, qd, force, threads=t)),
        ("inverse_dynamics(q, qd, qdd)", lambda t: m.inverse_dynamics(q, qd, qd, threads=t)),
        ("fk(l, guess=q)", lambda t: m.fk(l, guess=q, threads=t)),
    ]
    print("| call | 1 thread (ns per row) | 2 threads | speed-up |")
    print("|---|---|---|---|")
    for name, f in calls:
        one = ns_per_row(lambda f=f: f(1), rows, 1, max(3, repeat // 3))
        two = ns_per_row(lambda f=f: f(2), rows, 1, max(3, repeat // 3))
        print(f"| `{name}` | {one:.0f} | {two:.0f} | {one / two:.2f} |")


if __name__ == "__main__":
    main()
