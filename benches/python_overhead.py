"""Cost of calling hexapod from Python: single calls (binding overhead included) and batch
calls per row. Run with `make bench` or `python benches/python_overhead.py [--quick]`.

Each figure is the median over repeats of the mean time per call within one repeat, in µs.
A trivial numpy call is timed too, as the floor of what any call from Python costs.
"""

from __future__ import annotations

import argparse
import math
import platform
import statistics
import timeit
from collections.abc import Callable

import numpy as np

import hexapod

Q_HOME = np.array([0.0, 0.3, 0.0, 0.0, -math.pi / 2, 0.0])
Q_EQ30 = np.array([0.2, 0.3, -0.4, 0.1, -1.4, 0.1])
Q0_TABLE3 = np.array([0.25, 0.25, -0.45, 0.07, -1.7, 0.07])


def per_call_us(f: Callable[[], object], number: int, repeat: int) -> float:
    times = timeit.repeat(f, number=number, repeat=repeat)
    return statistics.median(times) / number * 1e6


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--quick", action="store_true", help="fewer repeats (a smoke run)")
    args = parser.parse_args()
    number, repeat, rows = (2_000, 3, 2_000) if args.quick else (20_000, 15, 100_000)

    m = hexapod.Machine.ingersoll()
    q = Q_EQ30.copy()
    q_list = q.tolist()
    qd = np.full(6, 0.1)
    l = m.ik(q)
    rng = np.random.default_rng(0)
    q_batch = Q_HOME + rng.uniform(-0.1, 0.1, (rows, 6))
    qd_batch = rng.uniform(-1.0, 1.0, (rows, 6))
    l_batch = m.ik(q_batch)

    single: list[tuple[str, Callable[[], object]]] = [
        ("numpy floor: np.negative(q)", lambda: np.negative(q)),
        ("ik(q)", lambda: m.ik(q)),
        ("ik(list)", lambda: m.ik(q_list)),
        ("jacobian_inv(q)", lambda: m.jacobian_inv(q)),
        ("strut_velocities(q, qd)", lambda: m.strut_velocities(q, qd)),
        ("singularity(q)", lambda: m.singularity(q)),
        ("fk(l, guess=q)  [0 updates]", lambda: m.fk(l, guess=q)),
        ("fk(l, guess=Table III q0)", lambda: m.fk(l, guess=Q0_TABLE3)),
        ("fk(l)  [from home]", lambda: m.fk(l)),
    ]
    batch: list[tuple[str, Callable[[], object]]] = [
        ("ik", lambda: m.ik(q_batch)),
        ("jacobian_inv", lambda: m.jacobian_inv(q_batch)),
        ("strut_velocities", lambda: m.strut_velocities(q_batch, qd_batch)),
        ("fk (warm start)", lambda: m.fk(l_batch)),
    ]

    versions = f"Python {platform.python_version()}, numpy {np.__version__}"
    print(f"hexapod {hexapod.__version__}, {versions}")
    print(f"{platform.machine()} {platform.processor() or platform.system()}")
    print()
    print(f"{'single call':<34} {'µs/call':>9}")
    print("-" * 44)
    for name, f in single:
        print(f"{name:<34} {per_call_us(f, number, repeat):>9.3f}")
    print()
    print(f"{'batch of ' + format(rows, ',') + ' rows':<34} {'µs/row':>9}")
    print("-" * 44)
    for name, f in batch:
        n_calls = max(1, number // rows * 10)
        print(f"{name:<34} {per_call_us(f, n_calls, repeat) / rows:>9.4f}")


if __name__ == "__main__":
    main()
