"""Forward kinematics in a loop, as a controller runs it: each cycle reads six strut lengths
and finds the pose, starting from the last one.

Run: python examples/fk_loop.py
"""

import time

import numpy as np

import hexapod
from hexapod import trajectory

m = hexapod.Machine.ingersoll()
traj = trajectory.tilted_circle("scurve")
t = np.arange(0.0, traj.duration, 1e-3)  # a 1 kHz servo loop over the whole circle
q_true = traj.sample(t)[0]
lengths = m.ik(q_true)  # what the strut encoders would read

guess = m.home
worst, iterations = 0.0, []
start = time.perf_counter()
for k in range(len(t)):
    r = m.fk(lengths[k], guess=guess, tol=1e-10)
    if not r.converged:
        raise RuntimeError(f"fk failed at t = {t[k]:.3f} s: residual {r.residual:.2e} m")
    guess = r.q  # warm start from the last pose
    worst = max(worst, float(np.abs(r.q - q_true[k]).max()))
    iterations.append(r.iterations)
elapsed = time.perf_counter() - start
print(
    f"{len(t)} cycles: worst pose error {worst:.1e}, iterations per cycle "
    f"median {int(np.median(iterations))}, max {max(iterations)}"
)
print(f"{elapsed / len(t) * 1e6:.1f} us per cycle from Python (batch calls are faster)")

# The same as one batch call, with the GIL released: without a guess, each row starts from
# the solution of the row before (the first from home).
r = m.fk(lengths)
print(
    f"batch: all converged {bool(np.all(r.converged))}, worst error "
    f"{np.abs(r.q - q_true).max():.1e}"
)
