"""The section 10.1 study (Fig. 10): actuator forces with and without joint friction.

Run: python examples/fig10.py [OUT_DIR]   (writes fig10.csv, and fig10.png with matplotlib)
"""

import sys
from pathlib import Path

import numpy as np

import hexapod
from hexapod import studies
from hexapod.studies import friction

out = Path(sys.argv[1] if len(sys.argv) > 1 else "out/examples/fig10")
out.mkdir(parents=True, exist_ok=True)
r = friction.friction_study(hexapod.Machine.ingersoll(), samples=401)
friction.write_csv(r, out / "fig10.csv")
if studies.plotting_available():
    friction.plot_fig10(r, out / "fig10.png")
print("largest force change per strut (N):", np.round(r.peak, 1))
verdicts = [friction.reading(a, b) for a, b in zip(r.raised_up, r.lowered_down, strict=True)]
print("the paper's reading (more force moving up, less moving down), per strut:", verdicts)
print(f"the actuators pay the friction loss at every sample: {bool(np.all(r.supplied_power >= 0))}")
if r.papers_setup is None:  # the paper's machine and circle: its 0.3 kN is tested
    print(f"0.3 kN would need {r.ball_radius_for_paper:.2f} m balls at mu = {r.coefficient}")
else:
    print(f"not the paper's setup, so its 0.3 kN is not tested: {r.papers_setup}")
print(f"wrote {out}")
