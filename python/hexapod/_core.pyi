"""Typed interface of the native module `hexapod._core` (hand-written; checked against the
built module by `python -m mypy.stubtest hexapod._core` in `make lint`).

Units are SI throughout. Poses are q = (X, Y, Z, a1, a2, a3) in m and rad, the angles in the
machine's `orientation` (z-x-z Euler angles phi, theta, psi by default); arrays are float64, row-major, struts in the order 1..6. Every per-pose method takes
one pose of shape (6,) or a batch of shape (N, 6) and returns the result with the same
leading axis.
"""

import os
from collections.abc import Callable, Iterator, KeysView
from typing import Any, ClassVar, Literal, TypeAlias, final

import numpy as np
from numpy.typing import ArrayLike, NDArray
from typing_extensions import deprecated

# A controller written in Python (the protocol is the package's).
from hexapod.control import Controller

__all__ = [
    "EXAMPLES",
    "WORKSPACE_REASONS",
    "ActuatorModel",
    "ComputedTorque",
    "DegenerateStrutError",
    "FkResult",
    "HexapodError",
    "InverseDynamicsDetails",
    "Limits",
    "Machine",
    "MachineFileError",
    "MachineWarning",
    "MissingTableError",
    "NotConvergedError",
    "Pid",
    "PidDesign",
    "Record",
    "Sensors",
    "SingularError",
    "SingularityReport",
    "StepLimit",
    "StrutOutOfRangeError",
    "Trajectory",
    "UJointSingularError",
    "WorkspaceReport",
    "__version__",
    "design_pid",
    "tilted_circle_placement",
]

__version__: str
EXAMPLES: tuple[str, ...]
WORKSPACE_REASONS: tuple[str, ...]

# The limits a `WorkspaceReport.reason` names.
_Limit: TypeAlias = Literal["stroke", "spherical_cone", "u_joint", "conditioning", "formulation"]

def tilted_circle_placement(
    machine: Machine | None = None, radius: float | None = None
) -> dict[str, Any]:
    """The section 9.1 circle's placement on `machine` (the paper's without one)."""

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
    def replace(
        self,
        *,
        friction: dict[str, Any] | None = None,
        actuator: dict[str, Any] | None = None,
        limits: dict[str, Any] | None = None,
        payload: dict[str, Any] | None = None,
    ) -> Machine: ...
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
    def ik(
        self, q: ArrayLike, check_limits: bool = True, *, threads: int = 1
    ) -> NDArray[np.float64]: ...
    def jacobian_inv(self, q: ArrayLike, *, threads: int = 1) -> NDArray[np.float64]: ...
    def ik_parameter_jacobian(self, q: ArrayLike, *, threads: int = 1) -> NDArray[np.float64]: ...
    def jacobian_inv_dot(
        self, q: ArrayLike, qd: ArrayLike, *, threads: int = 1
    ) -> NDArray[np.float64]: ...
    def strut_velocities(
        self, q: ArrayLike, qd: ArrayLike, *, threads: int = 1
    ) -> NDArray[np.float64]: ...
    def strut_accelerations(
        self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike, *, threads: int = 1
    ) -> NDArray[np.float64]: ...
    def rotation(self, q: ArrayLike, *, threads: int = 1) -> NDArray[np.float64]: ...
    def pose(
        self, position: ArrayLike, rotation: ArrayLike, reference: ArrayLike | None = None
    ) -> NDArray[np.float64]: ...
    def singularity(self, q: ArrayLike, *, threads: int = 1) -> SingularityReport: ...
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
        *,
        threads: int = 1,
    ) -> FkResult: ...

    # The workspace.
    @property
    def limits(self) -> Limits | None: ...
    def in_workspace(self, q: ArrayLike, *, threads: int = 1) -> Any: ...
    def workspace_report(self, q: ArrayLike) -> WorkspaceReport: ...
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
        self,
        q: ArrayLike,
        qd: ArrayLike,
        qdd: ArrayLike,
        friction: bool = False,
        *,
        threads: int = 1,
    ) -> NDArray[np.float64]: ...
    def cartesian_forces(
        self,
        q: ArrayLike,
        qd: ArrayLike,
        qdd: ArrayLike,
        friction: bool = False,
        *,
        threads: int = 1,
    ) -> NDArray[np.float64]: ...
    def inverse_dynamics_details(
        self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike, friction: bool = False
    ) -> InverseDynamicsDetails: ...
    def mass_matrix(
        self,
        q: ArrayLike,
        method: Literal["direct", "unit_acceleration"] = "direct",
        *,
        threads: int = 1,
    ) -> NDArray[np.float64]: ...
    def bias_forces(
        self, q: ArrayLike, qd: ArrayLike, *, threads: int = 1
    ) -> NDArray[np.float64]: ...
    def gravity_forces(self, q: ArrayLike, *, threads: int = 1) -> NDArray[np.float64]: ...
    def forward_dynamics(
        self,
        q: ArrayLike,
        qd: ArrayLike,
        F: ArrayLike,
        friction: bool = False,
        *,
        threads: int = 1,
    ) -> NDArray[np.float64]: ...
    def inverse_dynamics_derivatives(
        self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike, *, threads: int = 1
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]: ...
    def forward_dynamics_derivatives(
        self, q: ArrayLike, qd: ArrayLike, F: ArrayLike, *, threads: int = 1
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]: ...
    def forward_dynamics_cartesian(
        self,
        q: ArrayLike,
        qd: ArrayLike,
        tau: ArrayLike,
        friction: bool = False,
        *,
        threads: int = 1,
    ) -> NDArray[np.float64]: ...
    def joint_space_dynamics(
        self, q: ArrayLike, qd: ArrayLike
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]: ...
    def energy(self, q: ArrayLike, qd: ArrayLike) -> tuple[float, float]: ...
    def strut_unit_vectors(self, q: ArrayLike) -> NDArray[np.float64]: ...

    # Drives and the coupled system (paper section 9).
    def actuator_model(self) -> ActuatorModel: ...
    def state_derivative(
        self, x: ArrayLike, v: ArrayLike, friction: bool = False, *, threads: int = 1
    ) -> NDArray[np.float64]: ...
    def feedforward(
        self,
        traj: Trajectory,
        t: ArrayLike,
        side: Literal["after", "before"] = "after",
        friction: bool = False,
    ) -> Record: ...
    def linearize(
        self, x: ArrayLike, v: ArrayLike, friction: bool = False, *, threads: int = 1
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]: ...
    def step_limit(self, x0: ArrayLike | None = None) -> StepLimit: ...
    def simulate(
        self,
        t_end: float,
        dt: float,
        voltage: Trajectory | ArrayLike | Callable[[float], ArrayLike] | None = None,
        x0: ArrayLike | None = None,
        hold: Literal["zoh", "linear"] = "zoh",
        breakpoints: ArrayLike | None = None,
        record_every: int = 1,
        friction: bool = False,
        feedforward_friction: bool | None = None,
        progress: Callable[[float], object] | None = None,
        *,
        controller: Pid | ComputedTorque | Controller | None = None,
        reference: Trajectory | None = None,
        sensors: Sensors | None = None,
        delay: int | None = None,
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

@final
class InverseDynamicsDetails:
    """Inverse dynamics with its intermediate quantities at one state (arrays in W; N, N*m,
    rad/s, rad/s^2, m/s^2). The friction attributes are None without `friction=True`."""

    __hash__: ClassVar[None]  # type: ignore[assignment]
    def __new__(
        cls,
        F: NDArray[np.float64],
        tau: NDArray[np.float64],
        f_normal: NDArray[np.float64],
        f_axial: NDArray[np.float64],
        u_moment: NDArray[np.float64],
        reaction_platform: NDArray[np.float64],
        reaction_base: NDArray[np.float64],
        strut_omega: NDArray[np.float64],
        strut_alpha: NDArray[np.float64],
        part1_acceleration: NDArray[np.float64],
        part2_acceleration: NDArray[np.float64],
        u_normal: NDArray[np.float64],
        friction_platform: NDArray[np.float64] | None = None,
        friction_base: NDArray[np.float64] | None = None,
        slip_platform: NDArray[np.float64] | None = None,
        slip_base: NDArray[np.float64] | None = None,
        axial_residual: NDArray[np.float64] | None = None,
        friction_power: float | None = None,
        T_f: NDArray[np.float64] | None = None,
        iterations: int | None = None,
        reaction_change: float | None = None,
    ) -> InverseDynamicsDetails: ...
    @property
    def F(self) -> NDArray[np.float64]: ...
    @property
    def tau(self) -> NDArray[np.float64]: ...
    @property
    def f_normal(self) -> NDArray[np.float64]: ...
    @property
    def f_axial(self) -> NDArray[np.float64]: ...
    @property
    def u_moment(self) -> NDArray[np.float64]: ...
    @property
    def reaction_platform(self) -> NDArray[np.float64]: ...
    @property
    def reaction_base(self) -> NDArray[np.float64]: ...
    @property
    def strut_omega(self) -> NDArray[np.float64]: ...
    @property
    def strut_alpha(self) -> NDArray[np.float64]: ...
    @property
    def part1_acceleration(self) -> NDArray[np.float64]: ...
    @property
    def part2_acceleration(self) -> NDArray[np.float64]: ...
    @property
    def u_normal(self) -> NDArray[np.float64]: ...
    @property
    def friction_platform(self) -> NDArray[np.float64] | None: ...
    @property
    def friction_base(self) -> NDArray[np.float64] | None: ...
    @property
    def slip_platform(self) -> NDArray[np.float64] | None: ...
    @property
    def slip_base(self) -> NDArray[np.float64] | None: ...
    @property
    def axial_residual(self) -> NDArray[np.float64] | None: ...
    @property
    def friction_power(self) -> float | None: ...
    @property
    def T_f(self) -> NDArray[np.float64] | None: ...
    @property
    def iterations(self) -> int | None: ...
    @property
    def reaction_change(self) -> float | None: ...
    def __eq__(self, other: object, /) -> bool: ...
    def __ne__(self, other: object, /) -> bool: ...
    def __reduce__(self) -> tuple[Any, ...]: ...
    @deprecated("InverseDynamicsDetails[key] is deprecated: use the attribute")
    def __getitem__(self, key: str, /) -> Any: ...
    @deprecated("`key in InverseDynamicsDetails` is deprecated: use the attribute")
    def __contains__(self, key: object, /) -> bool: ...
    @deprecated("InverseDynamicsDetails.keys() is deprecated: use the attributes")
    def keys(self) -> KeysView[str]: ...
    @deprecated("iter(InverseDynamicsDetails) is deprecated: use the attributes")
    def __iter__(self) -> Iterator[str]: ...

@final
class WorkspaceReport:
    """The workspace check of one pose: the first limit broken and the margin to each."""

    __hash__: ClassVar[None]  # type: ignore[assignment]
    def __new__(
        cls,
        in_workspace: bool,
        reason: _Limit | None,
        strut: int | None,
        lengths: NDArray[np.float64],
        stroke_margin: float,
        cone_angles: NDArray[np.float64],
        cone_margin: float,
        u_angles: NDArray[np.float64],
        u_margin: float,
        cond_j1inv: float,
        cond_margin: float,
        formulation_margin: float,
    ) -> WorkspaceReport: ...
    @property
    def in_workspace(self) -> bool: ...
    @property
    def reason(self) -> _Limit | None: ...
    @property
    def strut(self) -> int | None: ...
    @property
    def lengths(self) -> NDArray[np.float64]: ...
    @property
    def stroke_margin(self) -> float: ...
    @property
    def cone_angles(self) -> NDArray[np.float64]: ...
    @property
    def cone_margin(self) -> float: ...
    @property
    def u_angles(self) -> NDArray[np.float64]: ...
    @property
    def u_margin(self) -> float: ...
    @property
    def cond_j1inv(self) -> float: ...
    @property
    def cond_margin(self) -> float: ...
    @property
    def formulation_margin(self) -> float: ...
    def __eq__(self, other: object, /) -> bool: ...
    def __ne__(self, other: object, /) -> bool: ...
    def __reduce__(self) -> tuple[Any, ...]: ...
    @deprecated("WorkspaceReport[key] is deprecated: use the attribute")
    def __getitem__(self, key: str, /) -> Any: ...
    @deprecated("`key in WorkspaceReport` is deprecated: use the attribute")
    def __contains__(self, key: object, /) -> bool: ...
    @deprecated("WorkspaceReport.keys() is deprecated: use the attributes")
    def keys(self) -> KeysView[str]: ...
    @deprecated("iter(WorkspaceReport) is deprecated: use the attributes")
    def __iter__(self) -> Iterator[str]: ...

@final
class Limits:
    """The machine's `[limits]` table; each attribute None where the table does not set it."""

    __hash__: ClassVar[None]  # type: ignore[assignment]
    def __new__(
        cls,
        spherical_cone: float | None = None,
        u_base: list[list[float]] | None = None,
        u_platform: list[list[float]] | None = None,
        cond_j1inv_max: float | None = None,
    ) -> Limits: ...
    @property
    def spherical_cone(self) -> float | None: ...
    @property
    def u_base(self) -> list[list[float]] | None: ...
    @property
    def u_platform(self) -> list[list[float]] | None: ...
    @property
    def cond_j1inv_max(self) -> float | None: ...
    def __eq__(self, other: object, /) -> bool: ...
    def __ne__(self, other: object, /) -> bool: ...
    def __reduce__(self) -> tuple[Any, ...]: ...
    @deprecated("Limits[key] is deprecated: use the attribute")
    def __getitem__(self, key: str, /) -> Any: ...
    @deprecated("`key in Limits` is deprecated: use the attribute")
    def __contains__(self, key: object, /) -> bool: ...
    @deprecated("Limits.keys() is deprecated: use the attributes")
    def keys(self) -> KeysView[str]: ...
    @deprecated("iter(Limits) is deprecated: use the attributes")
    def __iter__(self) -> Iterator[str]: ...

@final
class SingularityReport:
    """Distances from the two kinds of singularity: scalars for one pose, arrays (N,) for a batch."""

    __hash__: ClassVar[None]  # type: ignore[assignment]
    def __new__(
        cls,
        det_j1inv: float | NDArray[np.float64],
        cond_j1inv: float | NDArray[np.float64],
        formulation_margin: float | NDArray[np.float64],
        det_jinv: float | NDArray[np.float64],
        near_configuration_singularity: bool | NDArray[np.bool_],
        near_formulation_singularity: bool | NDArray[np.bool_],
    ) -> SingularityReport: ...
    @property
    def det_j1inv(self) -> float | NDArray[np.float64]: ...
    @property
    def cond_j1inv(self) -> float | NDArray[np.float64]: ...
    @property
    def formulation_margin(self) -> float | NDArray[np.float64]: ...
    @property
    def det_jinv(self) -> float | NDArray[np.float64]: ...
    @property
    def near_configuration_singularity(self) -> bool | NDArray[np.bool_]: ...
    @property
    def near_formulation_singularity(self) -> bool | NDArray[np.bool_]: ...
    def __eq__(self, other: object, /) -> bool: ...
    def __ne__(self, other: object, /) -> bool: ...
    def __reduce__(self) -> tuple[Any, ...]: ...
    @deprecated("SingularityReport[key] is deprecated: use the attribute")
    def __getitem__(self, key: str, /) -> Any: ...
    @deprecated("`key in SingularityReport` is deprecated: use the attribute")
    def __contains__(self, key: object, /) -> bool: ...
    @deprecated("SingularityReport.keys() is deprecated: use the attributes")
    def keys(self) -> KeysView[str]: ...
    @deprecated("iter(SingularityReport) is deprecated: use the attributes")
    def __iter__(self) -> Iterator[str]: ...

@final
class ActuatorModel:
    """The drive reduced to the strut axis (eqs. 83-85, 94-96), in the paper's symbols."""

    __hash__: ClassVar[None]  # type: ignore[assignment]
    def __new__(
        cls,
        M_a: float,
        V_a: float,
        K_a: float,
        motor_per_length: float,
        K_t: float,
        K_b: float,
        R: float,
        L: float,
    ) -> ActuatorModel: ...
    @property
    def M_a(self) -> float: ...
    @property
    def V_a(self) -> float: ...
    @property
    def K_a(self) -> float: ...
    @property
    def motor_per_length(self) -> float: ...
    @property
    def K_t(self) -> float: ...
    @property
    def K_b(self) -> float: ...
    @property
    def R(self) -> float: ...
    @property
    def L(self) -> float: ...
    def __eq__(self, other: object, /) -> bool: ...
    def __ne__(self, other: object, /) -> bool: ...
    def __reduce__(self) -> tuple[Any, ...]: ...
    @deprecated("ActuatorModel[key] is deprecated: use the attribute")
    def __getitem__(self, key: str, /) -> Any: ...
    @deprecated("`key in ActuatorModel` is deprecated: use the attribute")
    def __contains__(self, key: object, /) -> bool: ...
    @deprecated("ActuatorModel.keys() is deprecated: use the attributes")
    def keys(self) -> KeysView[str]: ...
    @deprecated("iter(ActuatorModel) is deprecated: use the attributes")
    def __iter__(self) -> Iterator[str]: ...

@final
class StepLimit:
    """The longest stable RK4 step from a state and the eigenvalue (1/s) of the mode that sets it."""

    __hash__: ClassVar[None]  # type: ignore[assignment]
    def __new__(
        cls,
        dt_max: float,
        eigenvalue: complex,
    ) -> StepLimit: ...
    @property
    def dt_max(self) -> float: ...
    @property
    def eigenvalue(self) -> complex: ...
    def __eq__(self, other: object, /) -> bool: ...
    def __ne__(self, other: object, /) -> bool: ...
    def __reduce__(self) -> tuple[Any, ...]: ...
    @deprecated("StepLimit[key] is deprecated: use the attribute")
    def __getitem__(self, key: str, /) -> Any: ...
    @deprecated("`key in StepLimit` is deprecated: use the attribute")
    def __contains__(self, key: object, /) -> bool: ...
    @deprecated("StepLimit.keys() is deprecated: use the attributes")
    def keys(self) -> KeysView[str]: ...
    @deprecated("iter(StepLimit) is deprecated: use the attributes")
    def __iter__(self) -> Iterator[str]: ...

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

@final
class Sensors:
    """Strut-length encoders, strut rates, motor currents, seeded noise and a delay."""

    def __new__(
        cls,
        resolution: float = 0.0,
        rates: Literal["ideal", "difference"] = "ideal",
        length_noise: float = 0.0,
        rate_noise: float = 0.0,
        current_noise: float = 0.0,
        seed: int | None = None,
        delay: int | None = None,
    ) -> Sensors: ...
    @property
    def resolution(self) -> float: ...
    @property
    def rates(self) -> Literal["ideal", "difference"]: ...
    @property
    def length_noise(self) -> float: ...
    @property
    def rate_noise(self) -> float: ...
    @property
    def current_noise(self) -> float: ...
    @property
    def seed(self) -> int: ...
    @property
    def delay(self) -> int: ...

@final
class PidDesign:
    """PID gains from the drive linearized at home, the poles they give, the assumptions."""

    @property
    def kp(self) -> float: ...
    @property
    def ki(self) -> float: ...
    @property
    def kd(self) -> float: ...
    @property
    def bandwidth(self) -> float: ...
    @property
    def damping(self) -> float: ...
    @property
    def inertia(self) -> float: ...
    @property
    def inertia_range(self) -> tuple[float, float]: ...
    @property
    def modes(self) -> NDArray[np.float64]: ...
    @property
    def poles(self) -> NDArray[np.complex128]: ...
    @property
    def second_pair_real(self) -> bool: ...
    @property
    def assumptions(self) -> str: ...

def design_pid(model: Machine, bandwidth: float, damping: float = 0.7) -> PidDesign: ...

_FeedForward: TypeAlias = Literal["none", "drive", "model"]

@final
class Pid:
    """A PID per strut on the strut-length error, with feed-forward and anti-windup."""

    def __new__(
        cls,
        model: Machine,
        period: float,
        kp: ArrayLike,
        ki: ArrayLike,
        kd: ArrayLike,
        feedforward: _FeedForward = "none",
        friction: bool = False,
    ) -> Pid: ...
    @staticmethod
    def designed(
        model: Machine,
        period: float,
        bandwidth: float,
        damping: float = 0.7,
        feedforward: _FeedForward = "none",
        friction: bool = False,
    ) -> Pid: ...
    @property
    def period(self) -> float: ...
    @property
    def kp(self) -> NDArray[np.float64]: ...
    @property
    def ki(self) -> NDArray[np.float64]: ...
    @property
    def kd(self) -> NDArray[np.float64]: ...
    @property
    def feedforward(self) -> _FeedForward: ...
    @property
    def friction(self) -> bool: ...
    @property
    def design(self) -> PidDesign | None: ...
    @property
    def model(self) -> Machine: ...

@final
class ComputedTorque:
    """Computed torque in task space with a deadbeat current loop."""

    def __new__(
        cls,
        model: Machine,
        period: float,
        bandwidth: ArrayLike,
        damping: ArrayLike | None = None,
        friction: bool = False,
    ) -> ComputedTorque: ...
    @property
    def period(self) -> float: ...
    @property
    def kp(self) -> NDArray[np.float64]: ...
    @property
    def kd(self) -> NDArray[np.float64]: ...
    @property
    def friction(self) -> bool: ...
    @property
    def model(self) -> Machine: ...
