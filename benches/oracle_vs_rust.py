"""The numpy oracle against the Rust core (called from Python, binding overhead included),
timed in the same run on the same states. Run with `make bench` or
`python benches/oracle_vs_rust.py [--quick]`; prints medians (µs per call) and ratios.

The pure-Rust figures, without the Python call, are criterion's (`cargo bench -p hexa-core`).
"""

from __future__ import annotations

import argparse
import platform
import statistics
import sys
import timeit
from collections.abc import Callable
from pathlib import Path

import numpy as np

import hexapod

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))
import oracle


def per_call_us(f: Callable[[], object], number: int, repeat: int) -> float:
    return statistics.median(timeit.repeat(f, number=number, repeat=repeat)) / number * 1e6


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--quick", action="store_true", help="fewer repeats (a smoke run)")
    args = parser.parse_args()
    scale = 10 if args.quick else 1
    q = np.array([0.2, 0.3, -0.4, 0.1, -1.4, 0.1])  # eq. 30
    qd = np.array([0.1, -0.2, 0.05, 0.3, -0.1, 0.2])
    qdd = np.array([0.5, 0.2, -0.3, 0.1, 0.4, -0.2])
    print(f"# {platform.processor() or platform.machine()}, Python {platform.python_version()}")
    print("| joints | call | Rust via Python (µs) | numpy oracle (µs) | oracle / Rust |")
    print("|---|---|---|---|---|")
    for joints in ("SS", "US", "SU"):
        m = hexapod.Machine.ingersoll(joints=joints)
        for name, rust, orc, n in calls(m, oracle.machine_from_dict(m.to_dict()), q, qd, qdd):
            n = max(5, n // scale)
            t_rust = per_call_us(rust, number=n * 50, repeat=7)
            t_orc = per_call_us(orc, number=n, repeat=7)
            print(f"| {joints} | {name} | {t_rust:.2f} | {t_orc:.1f} | {t_orc / t_rust:.0f} |")


Call = tuple[str, Callable[[], object], Callable[[], object], int]


def calls(
    m: hexapod.Machine, o: oracle.OracleMachine, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray
) -> list[Call]:
    """(name, Rust call, oracle call, oracle calls per repeat) for the same state."""
    f = m.inverse_dynamics(q, qd, qdd)
    return [
        ("ik", lambda: m.ik(q), lambda: oracle.ik(o, q), 2000),
        ("jacobian_inv", lambda: m.jacobian_inv(q), lambda: oracle.jacobian_inv(o, q), 2000),
        (
            "inverse_dynamics",
            lambda: m.inverse_dynamics(q, qd, qdd),
            lambda: oracle.inverse_dynamics(o, q, qd, qdd),
            200,
        ),
        ("mass_matrix", lambda: m.mass_matrix(q), lambda: oracle.mass_matrix(o, q), 50),
        (
            "forward_dynamics",
            lambda: m.forward_dynamics(q, qd, f),
            lambda: oracle.forward_dynamics(o, q, qd, f),
            50,
        ),
    ]


if __name__ == "__main__":
    main()
