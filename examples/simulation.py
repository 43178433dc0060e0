"""Simulate the platform with its drives: feed-forward voltages of a trajectory, open loop,
with and without joint friction in the plant.

Run: python examples/simulation.py
"""

import numpy as np

import hexapod
from hexapod import trajectory

m = hexapod.Machine.ingersoll()
traj = trajectory.tilted_circle("scurve")  # jerk-limited, so the feed-forward is bounded


def error(r: hexapod.Record) -> float:
    return float(np.abs(r.q[:, :3] - traj.sample(r.t)[0][:, :3]).max())


exact = m.simulate(2.0, 1e-3, traj)  # the feed-forward at every RK4 stage
print(f"frictionless plant, frictionless feed-forward: {exact.status}, error {error(exact):.1e} m")
plant = m.simulate(2.0, 1e-3, traj, friction=True, feedforward_friction=False)
print(f"plant with joint friction, same voltages:      {plant.status}, error {error(plant):.1e} m")
comp = m.simulate(2.0, 1e-3, traj, friction=True)
print(f"plant with joint friction, compensated:        {comp.status}, error {error(comp):.1e} m")
print("peak motor current (A):", np.round(np.abs(exact.current).max(axis=0), 2))
