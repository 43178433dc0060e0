"""Describe your own machine in a TOML file, load it, and use it: a Z-up desk hexapod.

The desk machine ships with hexapod; its file is the place to start one's own:
`hexapod machine example desk > my_machine.toml`, edit it, then
`hexapod.Machine.from_toml("my_machine.toml")`.

Run: python examples/own_machine.py
"""

import tempfile
from pathlib import Path

import numpy as np

import hexapod

with tempfile.TemporaryDirectory() as tmp:
    path = Path(tmp) / "my_machine.toml"
    path.write_text(hexapod.Machine.example_toml("desk"))  # the shipped file, comments and all
    m = hexapod.Machine.from_toml(path)
assert m == hexapod.Machine.example("desk")
print(m)
print("home (derived, platform horizontal):", np.round(m.home, 6))

# A pose 1 cm along X, rolled 0.05 rad: strut lengths, and back by forward kinematics.
q = m.home + np.array([0.01, 0.0, 0.0, 0.05, 0.0, 0.0])
l = m.ik(q)
print("strut lengths (m):", np.round(l, 6))
r = m.fk(l)
print(
    f"fk: converged {r.converged} in {r.iterations} iterations, error {np.abs(r.q - q).max():.1e}"
)

# Statics at home: the platform stands on its struts, so they push (F > 0).
f = m.inverse_dynamics(m.home, np.zeros(6), np.zeros(6))
print("actuator forces at rest (N):", np.round(f, 3))

# Moving: forces along a small circle, with Coulomb friction in the spherical joints.
t = np.linspace(0.0, 2.0, 5)
w = 2 * np.pi * 0.5
zero = np.zeros_like(t)
offset = np.column_stack([0.01 * np.sin(w * t), 0.01 * (1 - np.cos(w * t)), zero, zero, zero, zero])
qs = np.asarray(m.home) + offset
qd = np.column_stack([0.01 * w * np.cos(w * t), 0.01 * w * np.sin(w * t), zero, zero, zero, zero])
qdd = np.column_stack(
    [-(w**2) * offset[:, 0], w**2 * (0.01 - offset[:, 1]), zero, zero, zero, zero]
)
df = m.inverse_dynamics(qs, qd, qdd, friction=True) - m.inverse_dynamics(qs, qd, qdd)
print("force change from joint friction along the circle (N):", np.round(np.abs(df).max(), 4))
