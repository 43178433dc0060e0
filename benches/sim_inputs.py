"""The cost of a simulation step through Python by its input: voltages on a grid (zero-order
hold) against a trajectory's feed-forward, side by side on the same machine, horizon and
step. The feed-forward is evaluated in Rust at the RK4 stages; since the voltage is smooth
away from the breakpoints, a step needs it at two new times (t + dt/2 and t + dt), not four.

Run with `make bench` or `python benches/sim_inputs.py [--quick] [--record-every N]`
(default 1, as `simulate`'s); prints a Markdown table of
medians (µs per step) for BENCHMARKS.md.
"""

from __future__ import annotations

import statistics
import sys
import time

import numpy as np

import hexapod
from hexapod.trajectory import tilted_circle


def per_step_us(run: object, steps: int, repeats: int) -> float:
    """Median over `repeats` of the wall time of `run()` per step, µs."""
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        run()  # type: ignore[operator]
        times.append((time.perf_counter() - t0) / steps * 1e6)
    return statistics.median(times)


def main() -> None:
    quick = "--quick" in sys.argv
    every = (
        int(sys.argv[sys.argv.index("--record-every") + 1]) if "--record-every" in sys.argv else 1
    )
    dt, steps = 1e-4, 1000 if quick else 5000
    repeats = 3 if quick else 7
    t_end = steps * dt
    print(
        f"{steps} steps of {dt:g} s, recorded every {every}, median of {repeats}, "
        "µs per step through Python\n"
    )
    print(
        "| joints | grid (zoh) | trajectory feed-forward | ratio | with friction: grid | "
        "trajectory | ratio |"
    )
    print("|---|---|---|---|---|---|---|")
    traj = tilted_circle("scurve")
    for joints in ("SS", "US", "SU"):
        m = hexapod.Machine.ingersoll(joints)  # type: ignore[arg-type]
        # The grid: the feed-forward voltage itself, sampled once (the same motion).
        ff = m.feedforward(traj, np.arange(steps) * dt)
        row = []
        for friction in (False, True):
            volts = m.feedforward(traj, np.arange(steps) * dt, friction=friction).voltage
            start = np.concatenate([ff.q[0], ff.qd[0], ff.current[0]])
            grid = per_step_us(
                lambda m=m, v=volts, f=friction, s=start: m.simulate(
                    t_end, dt, v, x0=s, record_every=every, friction=f
                ),
                steps,
                repeats,
            )
            ffw = per_step_us(
                lambda m=m, f=friction: m.simulate(t_end, dt, traj, record_every=every, friction=f),
                steps,
                repeats,
            )
            row += [f"{grid:.1f}", f"{ffw:.1f}", f"{ffw / grid:.2f}"]
        print(f"| {joints} | " + " | ".join(row) + " |")


if __name__ == "__main__":
    main()
