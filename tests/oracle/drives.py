"""Actuator dynamics (paper section 9, eqs. 82-96, Fig. 7): drive_constants,
state_derivative (the coupled system x = (q, qd, i) through eq. 90) and state_derivative_joint
(through eq. 86).
- "J^T" in eqs. 79-81 and 87-93 is the inverse of (Jinv)^T, J = Jinv^-1: solved, not inverted.
- Eq. 88 simplifies to K_a J^T N + V_a ldot - K_a (J^T M J)(dJinv/dt qd).
- Eqs. 82-85 are right as printed, for F > 0 pushing (as in eq. 72): the self-check
  re-derives them from the power balance of one drive (theta_s = 2 pi l / p, theta_m = n theta_s).
- Eqs. 86-93 are right as printed: eq. 86 and eq. 90 give the same qdd to rounding, and the
  coupled system conserves energy (rigid body + rotors + L i^2 / 2) up to v.i, the R and
  viscous losses and (K_t - K_b) i.theta_m dot.
- Fig. 7 draws n = 1; nothing in eqs. 90-96 needs it.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from ._vectors import _as_q
from .dynamics import bias_forces, energy, gravity_forces, mass_matrix
from .friction import _friction_dynamics, _friction_fixed_point, _require_friction
from .kinematics import jacobian_inv, jacobian_inv_dot, strut_velocities
from .machine import OracleMachine

# --------------------------------------------------------------------------------------------
# Actuator dynamics (section 9, eqs. 82-96, Fig. 7)
# --------------------------------------------------------------------------------------------
#
# Each strut is driven by a DC motor (shaft angle theta_m) through a gear of ratio n onto a
# ballscrew (angle theta_s, pitch p): theta_m = n theta_s, l = p theta_s / (2 pi), so
# theta_m = (2 pi n / p) l (eq. 96, integrated). F is the force the nut exerts on the strut's
# moving part, > 0 pushing, as in eq. 72; the motor torque tau_m balances
# tau_m = M_a lddot + V_a ldot + K_a F (eq. 82). "J^T" in eqs. 87-93 is the inverse of
# (Jinv)^T (J = Jinv^-1, eq. 23): every product with J or J^T below is a linear solve with Jinv
# or Jinv^T. The state of the coupled system is x = (q, qd, i) (18,), the input v (6,) the
# motor voltages; Fig. 7 draws n = 1, eq. 90 holds for any n.


def _require_actuator(m: OracleMachine) -> Mapping[str, float]:
    if m.actuator is None:
        raise ValueError("the machine has no [actuator] table")
    return m.actuator


def drive_constants(m: OracleMachine) -> dict[str, float]:
    """M_a, V_a, K_a of eqs. 83-85 (the scalar elements; the matrices are these times I6)."""
    a = _require_actuator(m)
    p, n = a["p"], a["n"]
    return {
        "M_a": 2.0 * math.pi / (n * p) * (a["J_s"] + n * n * a["J_m"]),  # eq. 83
        "V_a": 2.0 * math.pi / (n * p) * (a["b_s"] + n * n * a["b_m"]),  # eq. 84
        "K_a": p / (2.0 * math.pi * n),  # eq. 85
    }


def motor_speeds(m: OracleMachine, q, qd) -> np.ndarray:
    """theta_m dot = (2 pi n / p) ldot, ldot = Jinv qd (eqs. 96, 15)."""
    a = _require_actuator(m)
    return 2.0 * math.pi * a["n"] / a["p"] * strut_velocities(m, q, qd)


def screw_speeds(m: OracleMachine, q, qd) -> np.ndarray:
    """theta_s dot = theta_m dot / n = (2 pi / p) ldot."""
    a = _require_actuator(m)
    return 2.0 * math.pi / a["p"] * strut_velocities(m, q, qd)


def _strut_terms(m: OracleMachine, q, qd):
    """What eqs. 86-93 build on at (q, qd): the drive constants M_a, V_a, K_a, eq. 76's M, N
    (without gravity) and G mapped to the struts by J^T, Jinv, dJinv/dt and qd."""
    c = drive_constants(m)
    q, qd = _as_q(q), _as_q(qd)
    g = gravity_forces(m, q)
    M, N = mass_matrix(m, q), bias_forces(m, q, qd) - g
    Jinv, Jinv_dot = jacobian_inv(m, q), jacobian_inv_dot(m, q, qd)
    JT_M = np.linalg.solve(Jinv.T, M)  # J^T M
    JT_N, JT_G = np.linalg.solve(Jinv.T, N), np.linalg.solve(Jinv.T, g)
    return c["M_a"], c["V_a"], c["K_a"], JT_M, JT_N, JT_G, Jinv, Jinv_dot, qd


def drive_terms_cartesian(m: OracleMachine, q, qd) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(Mc_bar, Nc_bar, Gc_bar) of eqs. 91-93: Mc_bar qdd + Nc_bar + Gc_bar = tau_m (eq. 90)."""
    Ma, Va, Ka, JT_M, JT_N, JT_G, Jinv, Jinv_dot, qd = _strut_terms(m, q, qd)
    Mc = Ka * JT_M + Ma * Jinv  # eq. 91
    Nc = Ka * JT_N + (Va * Jinv + Ma * Jinv_dot) @ qd  # eq. 92
    Gc = Ka * JT_G  # eq. 93
    return Mc, Nc, Gc


def drive_terms_joint(m: OracleMachine, q, qd) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(Mj_bar, Nj_bar, Gj_bar) of eqs. 87-89: Mj_bar lddot + Nj_bar + Gj_bar = tau_m (eq. 86)."""
    Ma, Va, Ka, JT_M, JT_N, JT_G, Jinv, Jinv_dot, qd = _strut_terms(m, q, qd)
    JT_M_J = np.linalg.solve(Jinv.T, JT_M.T).T  # (J^T M) J = (J^T (J^T M)^T)^T
    ldot = Jinv @ qd
    Mj = Ka * JT_M_J + Ma * np.eye(6)  # eq. 87
    # eq. 88: (V_a - K_a J^T M J dJinv/dt J) Jinv qd = V_a ldot - K_a J^T M J (dJinv/dt qd)
    Nj = Ka * JT_N + Va * ldot - Ka * JT_M_J @ (Jinv_dot @ qd)
    Gj = Ka * JT_G  # eq. 89
    return Mj, Nj, Gj


def _split_state(x) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    x = np.asarray(x, dtype=float)
    if x.shape != (18,):
        raise ValueError(f"expected a state (q, qd, i) of shape (18,), got {x.shape}")
    return x[:6], x[6:12], x[12:]


def current_rates(m: OracleMachine, q, qd, i, v) -> np.ndarray:
    """di/dt from L di/dt + R i + K_b theta_m dot = v (eq. 95, with eq. 96)."""
    a = _require_actuator(m)
    i, v = _as_q(i), _as_q(v)
    return (v - a["R"] * i - a["K_b"] * motor_speeds(m, q, qd)) / a["L"]


def state_derivative(m: OracleMachine, x, v, friction: bool = False) -> np.ndarray:
    """xdot = (qd, qdd, di/dt) of the coupled system of Fig. 7; qdd from eq. 90 (Cartesian).

    friction=True: the rigid-body side becomes M qdd + h + T_f = Jinv^T F_drive (eq. 107), so
    eq. 90 gains K_a J^T T_f = K_a (F_fric - F_0) on the left; solved by the fixed point
    qdd = Mc^-1 (tau_m - Nc - Gc - K_a (F_fric(qdd) - F_0(qdd))) from the frictionless qdd.
    """
    q, qd, i = _split_state(x)
    a = _require_actuator(m)
    tau_m = a["K_t"] * i  # eq. 94
    Mc, Nc, Gc = drive_terms_cartesian(m, q, qd)
    qdd = np.linalg.solve(Mc, tau_m - Nc - Gc)  # eq. 90
    if friction:
        _require_friction(m)
        ka = drive_constants(m)["K_a"]
        rhs = tau_m - Nc - Gc

        def step(qdd_k: np.ndarray) -> np.ndarray:
            d = _friction_dynamics(m, q, qd, qdd_k)
            return np.linalg.solve(Mc, rhs - ka * (d["F"] - d["F0"]))

        qdd = _friction_fixed_point(step, qdd, "state_derivative")
    return np.concatenate([qd, qdd, current_rates(m, q, qd, i, v)])


def state_derivative_joint(m: OracleMachine, x, v) -> np.ndarray:
    """The same as state_derivative, through the joint-space form (eq. 86): solve for lddot,
    then qdd = J (lddot - dJinv/dt qd) (the derivative of eq. 15)."""
    q, qd, i = _split_state(x)
    a = _require_actuator(m)
    tau_m = a["K_t"] * i  # eq. 94
    Mj, Nj, Gj = drive_terms_joint(m, q, qd)
    lddot = np.linalg.solve(Mj, tau_m - Nj - Gj)  # eq. 86
    qdd = np.linalg.solve(jacobian_inv(m, q), lddot - jacobian_inv_dot(m, q, qd) @ qd)
    return np.concatenate([qd, qdd, current_rates(m, q, qd, i, v)])


def drive_energy(m: OracleMachine, x) -> float:
    """Energy stored in the coupled system: rigid-body kinetic + potential energy (from the body
    velocities), rotor kinetic energy 1/2 (J_m theta_m dot^2 + J_s theta_s dot^2) and the
    inductances' magnetic energy 1/2 L i^2."""
    q, qd, i = _split_state(x)
    a = _require_actuator(m)
    wm, ws = motor_speeds(m, q, qd), screw_speeds(m, q, qd)
    rotor = 0.5 * a["J_m"] * wm @ wm + 0.5 * a["J_s"] * ws @ ws
    return sum(energy(m, q, qd)) + float(rotor) + 0.5 * a["L"] * float(i @ i)


def drive_power_sources(m: OracleMachine, x, v) -> float:
    """d(drive_energy)/dt as the power balance predicts it: electrical input v.i, minus the
    resistive and viscous losses, plus (K_t - K_b) i.theta_m dot (zero for a consistent motor,
    K_t = K_b in SI units: the motor converts K_b i theta_m dot of electrical power into
    K_t i theta_m dot of mechanical power)."""
    q, qd, i = _split_state(x)
    a = _require_actuator(m)
    v = _as_q(v)
    wm, ws = motor_speeds(m, q, qd), screw_speeds(m, q, qd)
    return float(
        v @ i
        - a["R"] * i @ i
        - a["b_m"] * wm @ wm
        - a["b_s"] * ws @ ws
        + (a["K_t"] - a["K_b"]) * i @ wm
    )
