"""What a user would write instead of `Machine.simulate`: a classical RK4 loop in Python around
a state derivative, here the numpy oracle's (tests/oracle/drives.py, eqs. 82-96 written from the
paper) and, for the binding's share, around `Machine.state_derivative` called step by step.
Same machine, same held voltage, same 10 kHz step; prints the time per RK4 step and the ratios.
Run with `make bench` or `python benches/simulate_vs_python.py [--quick]`.
"""

from __future__ import annotations

import argparse
import platform
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

import hexapod

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))
import oracle


def rk4(f: Callable[[np.ndarray], np.ndarray], x: np.ndarray, dt: float, n: int) -> np.ndarray:
    for _ in range(n):
        k1 = f(x)
        k2 = f(x + 0.5 * dt * k1)
        k3 = f(x + 0.5 * dt * k2)
        k4 = f(x + dt * k3)
        x = x + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    return x


def per_step_us(run: Callable[[], object], steps: int) -> float:
    best = float("inf")
    for _ in range(3):
        t0 = time.perf_counter()
        run()
        best = min(best, time.perf_counter() - t0)
    return best / steps * 1e6


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--quick", action="store_true", help="fewer steps (a smoke run)")
    args = parser.parse_args()
    dt = 1e-4
    n_rust, n_py = (1000, 20) if args.quick else (10000, 200)
    print(f"# {platform.processor() or platform.machine()}, Python {platform.python_version()}")
    print(
        "| joints | Machine.simulate (µs/step) | RK4 loop around state_derivative | "
        "RK4 loop around the oracle | oracle loop / simulate |"
    )
    print("|---|---|---|---|---|")
    for joints in ("SS", "US", "SU"):
        ours, via, theirs = measure(joints, dt, n_rust, n_py)
        print(f"| {joints} | {ours:.2f} | {via:.1f} | {theirs:.0f} | {theirs / ours:.0f} |")


def measure(joints: str, dt: float, n_rust: int, n_py: int) -> tuple[float, float, float]:
    m = hexapod.Machine.ingersoll(joints)
    om = oracle.machine_from_dict(m.to_dict())
    tr = hexapod.trajectory.tilted_circle("scurve")
    q, qd, _, _ = tr.sample(1.0)
    ff = m.feedforward(tr, 1.0)
    x0 = np.concatenate([q, qd, ff.current])
    v = ff.voltage
    volts = np.tile(v, (n_rust, 1))
    ours = per_step_us(lambda: m.simulate(n_rust * dt, dt, volts, x0=x0, record_every=100), n_rust)
    via = per_step_us(lambda: rk4(lambda x: m.state_derivative(x, v), x0, dt, n_py), n_py)
    theirs = per_step_us(
        lambda: rk4(lambda x: oracle.state_derivative(om, x, v), x0, dt, n_py), n_py
    )
    # Same answer (to the integration's rounding) over the oracle's steps.
    a = m.simulate(n_py * dt, dt, np.tile(v, (n_py, 1)), x0=x0).q[-1]
    b = rk4(lambda x: oracle.state_derivative(om, x, v), x0, dt, n_py)[:6]
    assert np.max(np.abs(a - b)) < 1e-10, np.max(np.abs(a - b))
    return ours, via, theirs


if __name__ == "__main__":
    main()
