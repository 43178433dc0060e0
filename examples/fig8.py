"""The section 9.1 study (Fig. 8): the strut force components along the tilted circle.

Run: python examples/fig8.py [OUT_DIR]   (writes fig8.csv, and fig8.png with matplotlib)
"""

import sys
from pathlib import Path

import hexapod
from hexapod import studies

out = Path(sys.argv[1] if len(sys.argv) > 1 else "out/examples/fig8")
out.mkdir(parents=True, exist_ok=True)
result = studies.circle_study(hexapod.Machine.ingersoll(), "trapezoid", samples=1001)
studies.write_csv(result, out / "fig8.csv")
if studies.plotting_available():
    studies.plot_fig8(result, out / "fig8.png")
print(studies.format_summary(result).split("\n\n")[1])  # the peak-to-peak table
print(f"wrote {out}")
