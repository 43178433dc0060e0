"""The Newton-Euler solution of paper section 7 (eqs. 53-72 and 111), with optional joint
torques: the one core under both the frictionless dynamics (dynamics) and the friction fixed
point (friction).

Misprints / ambiguities handled (docs/model.md, "Corrections to the paper"; all confirmed by
the self-checks):
- eqs. 55, 57, 64, 69: the printed "I w x w" is (I w) x w, so the moment balances contain the
  gyroscopic terms + omega_i x (I omega_i) and + omega x (I_p omega).
- eqs. 64, 69: sum M_i acts on the platform only for SU struts.
- eq. 68: f^a = solve((J1inv)^T, C).
Also checked here (nothing that changes the model):
- eqs. 60, 61, 63, 70 and 111 are right as printed (up to lost overdots).
"""

from __future__ import annotations

import numpy as np

from ._vectors import _as_q, _axisym_inertia, _cross, _matvec, _rdot
from .kinematics import _j1inv, _part_accelerations, _state, _strut_angular_state
from .machine import OracleMachine

# --------------------------------------------------------------------------------------------
# Inverse dynamics (section 7, eqs. 53-75)
# --------------------------------------------------------------------------------------------


def _dynamics_parts(m: OracleMachine, q, qd, qdd) -> dict:
    """Everything of eqs. 53-75 that does not depend on the joint friction torques."""
    st = _state(m, q, qd, qdd)
    g = m.gravity
    n, length = st.n, st.length
    omega_i, alpha_i, c = _strut_angular_state(m, st)
    a1, a2 = _part_accelerations(m, st, omega_i, alpha_i)
    # Strut moment balance about b_i (eqs. 55-57), with the gyroscopic term.
    inertia = _axisym_inertia(n, m.i1_axial, m.i1_normal) + _axisym_inertia(
        n, m.i2_axial, m.i2_normal
    )
    r1 = (length - m.l1)[:, None] * n  # COM of part 1 relative to b_i
    r2 = m.l2 * n  # COM of part 2 relative to b_i
    big_n = (
        -m.m1 * _cross(r1, g)
        - m.m2 * _cross(r2, g)
        + _matvec(inertia, alpha_i)
        + _cross(omega_i, _matvec(inertia, omega_i))
        + m.m1 * _cross(r1, a1)
        + m.m2 * _cross(r2, a2)
    )
    # Platform (eqs. 63-69): the parts of C that do not depend on the strut forces.
    rbar = st.R @ m.platform_com  # eq. 66
    ip = st.R @ m.platform_inertia @ st.R.T  # eq. 67
    qdd = _as_q(qdd)
    xg_dd = qdd[:3] + _cross(st.alpha, rbar) + _cross(st.omega, _cross(st.omega, rbar))
    mp = m.platform_mass
    c_top0 = mp * g - mp * xg_dd
    c_bot0 = (
        mp * _cross(rbar, g)
        - mp * _cross(rbar, xg_dd)
        - ip @ st.alpha
        - _cross(st.omega, ip @ st.omega)
    )
    return {
        "st": st,
        "big_n": big_n,
        "c_top0": c_top0,
        "c_bot0": c_bot0,
        "omega_i": omega_i,
        "alpha_i": alpha_i,
        "c": c,
        "a1": a1,
        "a2": a2,
    }


def _dynamics_reactions(m: OracleMachine, p: dict, tau_a=None, tau_b=None) -> dict:
    """Eqs. 60-72 and 111 from _dynamics_parts; tau_a, tau_b (6, 3): joint friction torques on
    strut i at a_i and b_i (section 10), or None (frictionless: the original expressions)."""
    st = p["st"]
    g = m.gravity
    n, length = st.n, st.length
    c, a1, a2 = p["c"], p["a1"], p["a2"]
    big_n = p["big_n"]
    if tau_a is not None:
        # Section 10: the torques on the strut go to the left of eq. 55, out of N_i (eq. 57).
        big_n = big_n - tau_a - tau_b
    uj = np.array([j != "SS" for j in m.joints])
    su = np.array([j == "SU" for j in m.joints])
    mi = np.where(uj, _rdot(big_n, n) / np.where(uj, _rdot(c, n), 1.0), 0.0)  # eq. 60
    fn = (_cross(big_n, n) - mi[:, None] * _cross(c, n)) / length[:, None]  # eq. 61
    moment_u = (mi[su, None] * c[su]).sum(axis=0)  # U joints at the platform only
    c_top = p["c_top0"] - fn.sum(axis=0)
    c_bot = p["c_bot0"] - _cross(st.ra, fn).sum(axis=0) - moment_u
    if tau_a is not None:
        # -tau_ai acts on the platform: out of the lower half of C (eqs. 64, 69, 109).
        c_bot = c_bot - tau_a.sum(axis=0)
    big_c = np.concatenate([c_top, c_bot])
    j1inv = _j1inv(st)
    fa = np.linalg.solve(j1inv.T, big_c)  # eq. 68
    axial = m.m1 * _rdot(a1 - g, n)
    forces = axial - fa  # eqs. 70-72
    r_a = fn + fa[:, None] * n
    r_b = m.m1 * a1 + m.m2 * a2 - r_a - (m.m1 + m.m2) * g  # eq. 111
    return {
        "F": forces,
        "Fn": fn,
        "fa": fa,
        "m": mi,
        "c": c,
        "R_a": r_a,
        "R_b": r_b,
        "C": big_c,
        "axial": axial,
        "a1": a1,
        "a2": a2,
        "omega_i": p["omega_i"],
        "alpha_i": p["alpha_i"],
    }


def _dynamics(m: OracleMachine, q, qd, qdd) -> dict:
    return _dynamics_reactions(m, _dynamics_parts(m, q, qd, qdd))
