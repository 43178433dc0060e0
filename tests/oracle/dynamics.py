"""Rigid-body dynamics (paper sections 7-8, eqs. 53-77): inverse_dynamics (and its details),
cartesian_forces (eqs. 74 and 75), mass_matrix, bias_forces, gravity_forces, forward_dynamics
and energy; friction=True (section 10) goes through the friction module.

Also checked here (nothing that changes the model):
- eq. 75 is right as printed, with J2^-T read as (J2inv)^T (docs/model.md, "Corrections to
  the paper").
- Note for testing: gyroscopic terms do no work, so a power balance cannot see them (nor
  their sign); the self-checks therefore also compare M with the kinetic energy and N with
  Lagrange's equations (dM/dt qd - d(qd^T M qd / 2)/dq), which do.
"""

from __future__ import annotations

import numpy as np

from ._newton_euler import _dynamics
from ._vectors import _as_q, _axisym_inertia, _cross, _matvec
from .friction import (
    _friction_dynamics,
    _friction_fixed_point,
    _require_friction,
    friction_forces,
)
from .kinematics import _j2inv, _state, _strut_angular_state, jacobian_inv
from .machine import OracleMachine, with_gravity

# --------------------------------------------------------------------------------------------
# Inverse dynamics (section 7, eqs. 53-75), forward dynamics (section 8)
# --------------------------------------------------------------------------------------------


def inverse_dynamics_details(m: OracleMachine, q, qd, qdd, friction: bool = False) -> dict:
    """Newton-Euler inverse dynamics with its intermediate results.

    Keys: "F" (6,) actuator forces, "Fn" (6, 3) F_i^n, "fa" (6,) f_i^a, "m" (6,) U-joint
    moment magnitudes (0 for SS), "c" (6, 3) c_i (zeros for SS), "R_a" (6, 3) reaction of the
    platform on strut i at a_i (F_i^n + F_i^a), "R_b" (6, 3) reaction of the base on strut i
    at b_i (eq. 111).

    friction=True (section 10, see _friction_dynamics) adds: "tau" (6,) generalized forces,
    "F0" (6,) the frictionless F, "tau_a", "tau_b" (6, 3) friction torques on strut i at
    a_i / b_i (zero at U joints), "slip_a", "slip_b" (6, 3) omega_r of ball w.r.t. socket
    (every joint), "axial_residual" (6,), "omega_i" (6, 3), "iterations", "reaction_change".
    """
    if friction:
        return _friction_dynamics(m, q, qd, qdd)
    d = _dynamics(m, q, qd, qdd)
    return {k: d[k] for k in ("F", "Fn", "fa", "m", "c", "R_a", "R_b")}


def inverse_dynamics(m: OracleMachine, q, qd, qdd, friction: bool = False) -> np.ndarray:
    """Actuator forces F (eq. 72), rigid bodies; with joint friction (section 10) if asked."""
    if friction:
        return _friction_dynamics(m, q, qd, qdd)["F"]
    return _dynamics(m, q, qd, qdd)["F"]


def cartesian_forces(m: OracleMachine, q, qd, qdd, friction: bool = False) -> np.ndarray:
    """Generalized force tau = Jinv^T F (eq. 74, equal to eq. 75; eq. 107 with friction)."""
    return jacobian_inv(m, q).T @ inverse_dynamics(m, q, qd, qdd, friction=friction)


def cartesian_forces_eq75(m: OracleMachine, q, qd, qdd) -> np.ndarray:
    """tau by eq. 75: Jinv^T (m1 (a_i1 - G) . n_i) - J2inv^T C."""
    d = _dynamics(m, q, qd, qdd)
    q = _as_q(q)
    return jacobian_inv(m, q).T @ d["axial"] - _j2inv(q).T @ d["C"]


def mass_matrix(m: OracleMachine, q) -> np.ndarray:
    """M(q) column by column: tau(q, 0, e_k) with zero gravity (section 8)."""
    m0 = with_gravity(m, np.zeros(3))
    zero = np.zeros(6)
    forces = np.column_stack([_dynamics(m0, q, zero, e)["F"] for e in np.eye(6)])
    return jacobian_inv(m, q).T @ forces


def bias_forces(m: OracleMachine, q, qd) -> np.ndarray:
    """h = N + G = tau(q, qd, 0)."""
    return cartesian_forces(m, q, qd, np.zeros(6))


def gravity_forces(m: OracleMachine, q) -> np.ndarray:
    """G(q) = tau(q, 0, 0)."""
    return cartesian_forces(m, q, np.zeros(6), np.zeros(6))


def forward_dynamics(m: OracleMachine, q, qd, F, friction: bool = False) -> np.ndarray:  # noqa: N803, RUF100
    """qdd = M^-1 (Jinv^T F - h) (eq. 77); F = actuator forces.

    friction=True: the qdd at which the inverse dynamics with friction gives F, by the fixed
    point qdd = M^-1 (Jinv^T F - h - T_f(qdd)) (eq. 107), T_f = Jinv^T (F_fric - F_0) at qdd.
    """
    tau = jacobian_inv(m, q).T @ np.asarray(F, dtype=float)
    if not friction:
        return np.linalg.solve(mass_matrix(m, q), tau - bias_forces(m, q, qd))
    _require_friction(m)
    mm = mass_matrix(m, q)
    jinv_t = jacobian_inv(m, q).T
    rhs = tau - bias_forces(m, q, qd)
    return _friction_fixed_point(
        lambda qdd: np.linalg.solve(mm, rhs - friction_forces(m, q, qd, qdd, jinv_t)),
        np.linalg.solve(mm, rhs),
        "forward_dynamics",
    )


# --------------------------------------------------------------------------------------------
# Energy, directly from body velocities
# --------------------------------------------------------------------------------------------


def energy(m: OracleMachine, q, qd) -> tuple[float, float]:
    """(kinetic, potential) energy of the platform and both parts of every strut."""
    q = _as_q(q)
    st = _state(m, q, qd)
    g = m.gravity
    n, length = st.n, st.length
    omega_i, _, _ = _strut_angular_state(m, st)
    # Platform.
    rbar = st.R @ m.platform_com
    ip = st.R @ m.platform_inertia @ st.R.T
    v_g = _as_q(qd)[:3] + _cross(st.omega, rbar)
    mp = m.platform_mass
    kinetic = 0.5 * mp * v_g @ v_g + 0.5 * st.omega @ ip @ st.omega
    potential = -mp * g @ (q[:3] + rbar)
    # Strut parts: COM of part 1 at b_i + (l_i - l1) n_i, of part 2 at b_i + l2 n_i.
    v1 = st.ldot[:, None] * n + (length - m.l1)[:, None] * st.ndot
    v2 = m.l2 * st.ndot
    i1 = _axisym_inertia(n, m.i1_axial, m.i1_normal)
    i2 = _axisym_inertia(n, m.i2_axial, m.i2_normal)
    kinetic += 0.5 * m.m1 * np.sum(v1 * v1) + 0.5 * m.m2 * np.sum(v2 * v2)
    kinetic += 0.5 * np.sum(omega_i * _matvec(i1 + i2, omega_i))
    p1 = m.base_points + (length - m.l1)[:, None] * n
    p2 = m.base_points + m.l2 * n
    potential -= m.m1 * np.sum(p1 @ g) + m.m2 * np.sum(p2 @ g)
    return float(kinetic), float(potential)
