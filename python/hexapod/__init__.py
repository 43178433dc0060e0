"""hexapod: kinematics and dynamics of Stewart-platform machine tools.

After Harib & Srinivasan, "Kinematic and dynamic analysis of Stewart platform-based machine
tool structures", Robotica 21 (2003); equation numbers in the docstrings are the paper's.
SI units throughout. q = (X, Y, Z, a1, a2, a3): the tool point in the world frame, then three
Euler angles in the machine's `orientation` (the paper's z-x-z, with Y up, by default).

>>> import hexapod
>>> m = hexapod.Machine.ingersoll()
>>> l = m.ik([0.2, 0.3, -0.4, 0.1, -1.4, 0.1])  # eq. 30 -> eq. 31
>>> round(float(l[1]), 6)
3.232344
"""

from . import _core, calibration, control, sweep, tables, trajectory
from ._core import *  # noqa: F403

# The package's interface is the native module's (its `__all__`, which the stub declares and
# stubtest checks) and the Python modules, less the two names that only the package's own
# modules use (`hexapod.pictures`, `hexapod.trajectory`). Written in the forms type checkers
# read for `__all__`, so `from hexapod import Machine` is typed as an export.
__all__ = ["calibration", "control", "sweep", "tables", "trajectory"]
__all__ += _core.__all__
__all__.remove("WORKSPACE_REASONS")
__all__.remove("tilted_circle_placement")
# The controllers and sensors are `hexapod.control`'s.
for _name in ("ComputedTorque", "Pid", "PidDesign", "Sensors", "design_pid"):
    __all__.remove(_name)
del _name
