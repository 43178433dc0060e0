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

from . import tables, trajectory
from ._core import (
    EXAMPLES,
    DegenerateStrutError,
    FkResult,
    HexapodError,
    Machine,
    MachineFileError,
    MachineWarning,
    MissingTableError,
    NotConvergedError,
    Record,
    SingularError,
    StrutOutOfRangeError,
    Trajectory,
    UJointSingularError,
    __version__,
)

__all__ = [
    "EXAMPLES",
    "DegenerateStrutError",
    "FkResult",
    "HexapodError",
    "Machine",
    "MachineFileError",
    "MachineWarning",
    "MissingTableError",
    "NotConvergedError",
    "Record",
    "SingularError",
    "StrutOutOfRangeError",
    "Trajectory",
    "UJointSingularError",
    "__version__",
    "tables",
    "trajectory",
]
