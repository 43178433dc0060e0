"""Control in the loop (docs/control.md): the sensors a controller reads, a PID per strut with
its gain design, computed torque in task space, and the protocol of a controller written in
Python. `Machine.simulate(t_end, dt, controller=c, reference=traj, sensors=s)` runs one on the
machine as the plant.

>>> import hexapod
>>> from hexapod import control
>>> m = hexapod.Machine.ingersoll()
>>> ct = control.ComputedTorque(m, period=1e-3, bandwidth=60.0)
>>> circle = hexapod.trajectory.tilted_circle("scurve")
>>> r = m.simulate(0.05, 1e-4, controller=ct, reference=circle)
>>> bool(r.position_error.max() < 1e-5)
True
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._core import ComputedTorque, Pid, PidDesign, Sensors, design_pid

__all__ = ["ComputedTorque", "Controller", "Pid", "PidDesign", "Sensors", "design_pid"]


@runtime_checkable
class Controller(Protocol):
    """A controller written in Python: `simulate` reads `period` (s, a whole number of its
    steps) once and calls `update` exactly once per period with the time (s) and what the
    sensors measure, each shape (6,): strut lengths (m), strut rates (m/s) and motor currents
    (A). It returns the six motor voltages (V), held until the next call. An exception stops
    the run and is raised with the record so far as its attribute `record`."""

    @property
    def period(self) -> float: ...

    def update(
        self,
        t: float,
        lengths: NDArray[np.float64],
        length_rates: NDArray[np.float64],
        currents: NDArray[np.float64],
    ) -> ArrayLike: ...
