"""Closed loop through Python (issue 16): one simulated second of the plant with RK4 at
10 kHz and each controller at 1 kHz along the S-curve tilted circle, the real-time factor
(simulated time over wall time) for each, frictionless plant and plant with joint friction.

Run with `make bench` or `python benches/closed_loop.py [--quick]`; prints a Markdown table
of medians for BENCHMARKS.md.
"""

from __future__ import annotations

import statistics
import sys
import time
from collections.abc import Callable

import numpy as np

import hexapod
from hexapod import control
from hexapod.trajectory import tilted_circle


class Python:
    """A PD controller on the strut lengths in Python: the cost of calling one."""

    period = 1e-3

    def __init__(self, m: hexapod.Machine, traj: hexapod.Trajectory) -> None:
        self.m, self.traj = m, traj

    def update(
        self, t: float, lengths: np.ndarray, rates: np.ndarray, currents: np.ndarray
    ) -> np.ndarray:
        ref = self.m.ik(self.traj.sample(t)[0])
        return np.asarray(2e4 * (ref - lengths) - 100.0 * rates)


def median_seconds(run: Callable[[], object], repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        run()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main() -> None:
    quick = "--quick" in sys.argv
    repeats = 3 if quick else 7
    t_end, dt, period = 1.0, 1e-4, 1e-3
    m = hexapod.Machine.ingersoll()
    traj = tilted_circle("scurve")
    sensors = control.Sensors(resolution=1e-6, rates="difference")
    controllers: dict[str, Callable[[], object]] = {
        "computed torque": lambda: control.ComputedTorque(m, period, 60.0),
        "computed torque, friction compensation": lambda: control.ComputedTorque(
            m, period, 60.0, friction=True
        ),
        "PID": lambda: control.Pid.designed(m, period, 60.0),
        "PID, model feed-forward": lambda: control.Pid.designed(
            m, period, 60.0, feedforward="model"
        ),
        "Python PD": lambda: Python(m, traj),
    }
    print(
        f"{t_end:g} s simulated, plant RK4 at {1 / dt:g} Hz, controllers at {1 / period:g} Hz, "
        f"1 µm encoder, median of {repeats}: wall time (s) and real-time factor\n"
    )
    print("| controller | plant frictionless | RT factor | plant with friction | RT factor |")
    print("|---|---|---|---|---|")
    for name, make in controllers.items():
        cells = []
        for friction in (False, True):

            def run(make: Callable[[], object] = make, friction: bool = friction) -> object:
                return m.simulate(
                    t_end,
                    dt,
                    controller=make(),
                    reference=traj,
                    sensors=sensors,
                    friction=friction,
                )

            s = median_seconds(run, repeats)
            cells += [f"{s:.3f}", f"{t_end / s:.1f}x"]
        print(f"| {name} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
