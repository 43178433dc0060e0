"""Independent numpy reference implementation ("oracle") of the hexapod model.

Written from the paper (Harib & Srinivasan, Robotica 2003; equation numbers are the paper's)
and the project's reading of it in docs/ (conventions.md, machine-file.md and model.md,
"Corrections to the paper"), without reading the Rust code. It shares no code with the Rust
core or the `hexapod` package: numpy only. It is meant to be slow-but-obvious and is used by
the tests to check the Rust implementation.

Conventions (docs/conventions.md): SI units, world Y up, q = (X, Y, Z, phi, theta, psi) with
z-x-z Euler angles, R = W_R_P = Rz(phi) Rx(theta) Rz(psi), omega = T(phi, theta) (phid, thetad,
psid). Strut i runs from the base joint b_i to the platform joint a_i, n_i = (a_i - b_i) / l_i.
Actuator force F_i > 0 pushes the platform away from the base.

Modules, each importing only those listed before it:
- _vectors: row-wise vector helpers over the six struts.
- machine: OracleMachine, the reader of the machine-file tree, the built-in machine.
- kinematics: sections 3-6 (eqs. 3-52): orientation, inverse and forward kinematics,
  Jacobians, strut angular velocities and accelerations, part accelerations.
- _newton_euler: the Newton-Euler solution of section 7 (eqs. 53-72, 111) with optional joint
  torques, shared by friction and dynamics.
- friction: section 10 (eqs. 97-111): one joint's Coulomb torque, the fixed point on the
  reactions, T_f three ways.
- dynamics: sections 7-8: inverse_dynamics, cartesian_forces, mass_matrix, forward_dynamics,
  energy; their friction=True goes through friction.
- drives: section 9 (eqs. 82-96): the drive constants, the coupled system x = (q, qd, i).
Each module's docstring lists the misprints and ambiguities of the paper it handles; they are
the rows of docs/model.md, "Corrections to the paper", and all are confirmed by the
self-checks (tests/test_oracle_selfcheck.py, tests/test_oracle_friction_self.py).

Every public name of the modules is re-exported here (`oracle.ik`, `from oracle import fk`).
"""

from __future__ import annotations

from .drives import (
    current_rates,
    drive_constants,
    drive_energy,
    drive_power_sources,
    drive_terms_cartesian,
    drive_terms_joint,
    motor_speeds,
    screw_speeds,
    state_derivative,
    state_derivative_joint,
)
from .dynamics import (
    bias_forces,
    cartesian_forces,
    cartesian_forces_eq75,
    energy,
    forward_dynamics,
    gravity_forces,
    inverse_dynamics,
    inverse_dynamics_details,
    mass_matrix,
)
from .friction import (
    REF_AXIS_MIN_SINE,
    FrictionNotConvergedError,
    coulomb_friction,
    friction_forces,
    friction_forces_eq108,
    friction_forces_virtual_work,
    friction_power,
    friction_torque,
    screw_frame,
    slip_jacobians,
    slip_weight,
)
from .kinematics import (
    fk,
    ik,
    jacobian_inv,
    jacobian_inv_dot,
    omega_map,
    omega_map_dot,
    part_accelerations,
    rotation,
    strut_accelerations,
    strut_angular,
    strut_angular_paper,
    strut_unit_vectors,
    strut_velocities,
)
from .machine import (
    ACTUATOR_SYMBOLS,
    FRICTION_DEFAULTS,
    FRICTION_REQUIRED,
    JOINT_CODES,
    Q_HOME,
    OracleMachine,
    ingersoll,
    ingersoll_dict,
    machine_from_dict,
    with_friction,
    with_gravity,
)

__all__ = [
    "ACTUATOR_SYMBOLS",
    "FRICTION_DEFAULTS",
    "FRICTION_REQUIRED",
    "JOINT_CODES",
    "Q_HOME",
    "REF_AXIS_MIN_SINE",
    "FrictionNotConvergedError",
    "OracleMachine",
    "bias_forces",
    "cartesian_forces",
    "cartesian_forces_eq75",
    "coulomb_friction",
    "current_rates",
    "drive_constants",
    "drive_energy",
    "drive_power_sources",
    "drive_terms_cartesian",
    "drive_terms_joint",
    "energy",
    "fk",
    "forward_dynamics",
    "friction_forces",
    "friction_forces_eq108",
    "friction_forces_virtual_work",
    "friction_power",
    "friction_torque",
    "gravity_forces",
    "ik",
    "ingersoll",
    "ingersoll_dict",
    "inverse_dynamics",
    "inverse_dynamics_details",
    "jacobian_inv",
    "jacobian_inv_dot",
    "machine_from_dict",
    "mass_matrix",
    "motor_speeds",
    "omega_map",
    "omega_map_dot",
    "part_accelerations",
    "rotation",
    "screw_frame",
    "screw_speeds",
    "slip_jacobians",
    "slip_weight",
    "state_derivative",
    "state_derivative_joint",
    "strut_accelerations",
    "strut_angular",
    "strut_angular_paper",
    "strut_unit_vectors",
    "strut_velocities",
    "with_friction",
    "with_gravity",
]
