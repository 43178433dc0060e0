"""Typed interface of the native module `hexapod._core` (hand-written; checked against the
built module by `python -m mypy.stubtest hexapod._core` in `make lint`).

Units are SI throughout. Poses are q = (X, Y, Z, a1, a2, a3) in m and rad, the angles in the
machine's `orientation` (z-x-z Euler angles phi, theta, psi by default); arrays are float64, row-major, struts in the order 1..6. Every per-pose method takes
one pose of shape (6,) or a batch of shape (N, 6) and returns the result with the same
leading axis.
"""

import os
from collections.abc import Callable, Iterator
from typing import Any, ClassVar, Literal, final

import numpy as np
from numpy.typing import ArrayLike, NDArray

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
]

__version__: str
EXAMPLES: tuple[str, ...]

@final
class Machine:
    """A Stewart-platform machine (immutable). See `Machine.ingersoll`, `from_toml`, `from_dict`."""

    __hash__: ClassVar[None]  # type: ignore[assignment]
    @staticmethod
    def ingersoll(joints: Literal["SS", "US", "SU"] = "SS") -> Machine: ...
    @staticmethod
    def example(name: str) -> Machine: ...
    @staticmethod
    def example_toml(name: str) -> str: ...
    @staticmethod
    def from_toml(path: str | os.PathLike[str]) -> Machine: ...
    @staticmethod
    def from_toml_str(s: str) -> Machine: ...
    @staticmethod
    def from_dict(d: dict[str, Any]) -> Machine: ...
    def to_toml(self, path: str | os.PathLike[str]) -> None: ...
    def to_toml_str(self) -> str: ...
    def to_dict(self, units: Literal["m", "mm", "in"] | None = None) -> dict[str, Any]: ...
    @property
    def name(self) -> str: ...
    @property
    def joints(self) -> list[str]: ...
    @property
    def gravity(self) -> NDArray[np.float64]: ...
    @property
    def platform_points(self) -> NDArray[np.float64]: ...
    @property
    def base_points(self) -> NDArray[np.float64]: ...
    @property
    def u_axes(self) -> NDArray[np.float64]: ...
    @property
    def stroke(self) -> tuple[float, float]: ...
    @property
    def orientation(self) -> str: ...
    @property
    def units(self) -> Literal["m", "mm", "in"] | None: ...
    @property
    def warnings(self) -> list[str]: ...
    @property
    def home(self) -> NDArray[np.float64]: ...
    @property
    def has_mass_properties(self) -> bool: ...
    @property
    def platform_mass(self) -> float | None: ...
    @property
    def platform_com(self) -> NDArray[np.float64] | None: ...
    @property
    def platform_inertia(self) -> NDArray[np.float64] | None: ...
    @property
    def part1(self) -> dict[str, float] | None: ...
    @property
    def part2(self) -> dict[str, float] | None: ...
    @property
    def actuator(self) -> dict[str, float] | None: ...
    @property
    def friction(self) -> dict[str, float] | None: ...
    def __eq__(self, other: object, /) -> bool: ...
    def __ne__(self, other: object, /) -> bool: ...
    def __reduce__(self) -> tuple[Any, ...]: ...
    # Kinematics (paper sections 4-5).
    def ik(self, q: ArrayLike, check_limits: bool = True) -> NDArray[np.float64]: ...
    def jacobian_inv(self, q: ArrayLike) -> NDArray[np.float64]: ...
    def jacobian_inv_dot(self, q: ArrayLike, qd: ArrayLike) -> NDArray[np.float64]: ...
    def strut_velocities(self, q: ArrayLike, qd: ArrayLike) -> NDArray[np.float64]: ...
    def strut_accelerations(
        self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike
    ) -> NDArray[np.float64]: ...
    def rotation(self, q: ArrayLike) -> NDArray[np.float64]: ...
    def pose(
        self, position: ArrayLike, rotation: ArrayLike, reference: ArrayLike | None = None
    ) -> NDArray[np.float64]: ...
    def singularity(self, q: ArrayLike) -> dict[str, Any]: ...
    def fk(
        self,
        l: ArrayLike,
        guess: ArrayLike | None = None,
        tol: float = 1e-10,
        max_iter: int = 50,
        method: Literal["newton", "damped", "euler"] = "newton",
        max_step: float = 0.5,
        history: bool = False,
        check_limits: bool = True,
        branch: Literal["home", "any"] = "home",
    ) -> FkResult: ...

    # The workspace.
    @property
    def limits(self) -> dict[str, Any] | None: ...
    def in_workspace(self, q: ArrayLike) -> Any: ...
    def workspace_report(self, q: ArrayLike) -> dict[str, Any]: ...
    def workspace_slice(
        self,
        plane: Literal["xy", "xz", "yz"] = "xy",
        half_width: float | None = None,
        n: int = 101,
        center: ArrayLike | None = None,
        angles: ArrayLike | None = None,
        progress: Callable[[float], object] | None = None,
    ) -> dict[str, Any]: ...
    def rotation_range(
        self,
        q: ArrayLike,
        axis: ArrayLike,
        max_angle: float = 3.141592653589793,
        step: float = 0.02,
    ) -> tuple[float, float] | None: ...

    # Dynamics (paper sections 7-10).
    def inverse_dynamics(
        self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike, friction: bool = False
    ) -> NDArray[np.float64]: ...
    def cartesian_forces(
        self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike, friction: bool = False
    ) -> NDArray[np.float64]: ...
    def inverse_dynamics_details(
        self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike, friction: bool = False
    ) -> dict[str, Any]: ...
    def mass_matrix(
        self, q: ArrayLike, method: Literal["direct", "unit_acceleration"] = "direct"
    ) -> NDArray[np.float64]: ...
    def bias_forces(self, q: ArrayLike, qd: ArrayLike) -> NDArray[np.float64]: ...
    def gravity_forces(self, q: ArrayLike) -> NDArray[np.float64]: ...
    def forward_dynamics(
        self, q: ArrayLike, qd: ArrayLike, F: ArrayLike, friction: bool = False
    ) -> NDArray[np.float64]: ...
    def forward_dynamics_cartesian(
        self, q: ArrayLike, qd: ArrayLike, tau: ArrayLike, friction: bool = False
    ) -> NDArray[np.float64]: ...
    def joint_space_dynamics(
        self, q: ArrayLike, qd: ArrayLike
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]: ...
    def energy(self, q: ArrayLike, qd: ArrayLike) -> tuple[float, float]: ...
    def strut_unit_vectors(self, q: ArrayLike) -> NDArray[np.float64]: ...

    # Drives and the coupled system (paper section 9).
    def actuator_model(self) -> dict[str, float]: ...
    def state_derivative(
        self, x: ArrayLike, v: ArrayLike, friction: bool = False
    ) -> NDArray[np.float64]: ...
    def feedforward(
        self,
        traj: Trajectory,
        t: ArrayLike,
        side: Literal["after", "before"] = "after",
        friction: bool = False,
    ) -> Record: ...
    def step_limit(self, x0: ArrayLike | None = None) -> dict[str, Any]: ...
    def simulate(
        self,
        t_end: float,
        dt: float,
        voltage: Trajectory | ArrayLike | Callable[[float], ArrayLike],
        x0: ArrayLike | None = None,
        hold: Literal["zoh", "linear"] = "zoh",
        breakpoints: ArrayLike | None = None,
        record_every: int = 1,
        friction: bool = False,
        feedforward_friction: bool | None = None,
        progress: Callable[[float], object] | None = None,
    ) -> Record: ...

@final
class Trajectory:
    """A platform trajectory with exact q, qd, qdd and jerk (see `hexapod.trajectory`)."""

    @staticmethod
    def circle(
        center: ArrayLike,
        radius: float,
        e1: ArrayLike,
        e2: ArrayLike,
        orientation: ArrayLike,
        speed: float,
        accel: float,
        jerk: float | None = None,
    ) -> Trajectory: ...
    @staticmethod
    def line(
        q_start: ArrayLike, q_end: ArrayLike, speed: float, accel: float, jerk: float | None = None
    ) -> Trajectory: ...
    @staticmethod
    def dwell(q: ArrayLike, duration: float) -> Trajectory: ...
    @staticmethod
    def from_samples(t: ArrayLike, q: ArrayLike) -> Trajectory: ...
    def then(self, other: Trajectory) -> Trajectory: ...
    @property
    def duration(self) -> float: ...
    @property
    def switch_times(self) -> NDArray[np.float64]: ...
    def sample(
        self, t: ArrayLike, side: Literal["after", "before"] = "after"
    ) -> tuple[
        NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]
    ]: ...

@final
class Record:
    """Named result arrays, read as attributes or as a mapping."""

    def __new__(cls, fields: dict[str, Any]) -> Record: ...
    def __getattr__(self, name: str) -> Any: ...
    def __getitem__(self, key: str, /) -> Any: ...
    def __contains__(self, key: object, /) -> bool: ...
    def __len__(self) -> int: ...
    def __iter__(self) -> Iterator[str]: ...
    def keys(self) -> Any: ...
    def to_dict(self) -> dict[str, Any]: ...

@final
class FkResult:
    """Outcome of `Machine.fk`: scalars for a single call, arrays of length N for a batch."""

    def __new__(
        cls,
        q: Any,
        rotation: Any,
        iterations: Any,
        residual: Any,
        converged: Any,
        history: Any | None = None,
        branch_ok: Any | None = None,
    ) -> FkResult: ...
    @property
    def q(self) -> NDArray[np.float64]: ...
    @property
    def rotation(self) -> NDArray[np.float64]: ...
    @property
    def iterations(self) -> int | NDArray[np.int64]: ...
    @property
    def residual(self) -> float | NDArray[np.float64]: ...
    @property
    def converged(self) -> bool | NDArray[np.bool_]: ...
    @property
    def branch_ok(self) -> bool | NDArray[np.bool_]: ...
    @property
    def history(self) -> NDArray[np.float64] | None: ...

class HexapodError(ValueError):
    """Base class of every hexapod error."""

    row: int | None
    argument: str | None
    index: int | None
    value: float | None
    # What overflowed (e.g. "strut length") when inputs were finite but a result was not.
    what: str | None

class MachineWarning(UserWarning):
    """A valid machine with a number that is probably not what its file meant."""

class MachineFileError(HexapodError):
    field: str

class StrutOutOfRangeError(HexapodError):
    strut: int
    length: float
    min: float
    max: float

class SingularError(HexapodError):
    # `what` (inherited) names the singular matrix here, e.g. "mass matrix M(q)".
    measure: float
    threshold: float

class DegenerateStrutError(HexapodError):
    strut: int
    length: float
    threshold: float

class NotConvergedError(HexapodError):
    iterations: int
    residual: float

class MissingTableError(HexapodError):
    table: str
    method: str

class UJointSingularError(HexapodError):
    strut: int
    measure: float
    threshold: float
