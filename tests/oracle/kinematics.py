"""Kinematics of platform and struts (paper sections 3-6, eqs. 3-52).

How the strut angular velocity/acceleration is obtained here (not the paper's algebra):
omega_i = n_i x ndot_i + sigma_i n_i, where the axial spin sigma_i follows from the joint
constraint: SS: omega_i . n_i = 0; US: omega_i . c_i = 0 (c_i = u_i x v_i, u_i fixed in W);
SU: (omega_i - omega) . c_i = 0 (u_i = R ^P u_i). alpha_i = n_i x (nddot_i - omega_i x ndot_i)
+ tau_i n_i, with tau_i from the time derivative of the same constraint. The paper's
eqs. 37-48 (with the corrections of docs/model.md) are implemented too (strut_angular_paper)
and the self-checks show that both agree to rounding.

Misprints / ambiguities handled (docs/model.md, "Corrections to the paper"; all confirmed by
the self-checks):
- eq. 4 top-right entry is sin(phi) sin(theta); eq. 5 lost its overdots.
- eqs. 11, 18, 20, 35, 36, 39, 40, 42, 50 lost overdots (eq. 50: 2 ldot_i omega_i).
- SU struts: omega_ui from eq. 34 with eq. 47 (the form of docs/model.md's row "39 for SU
  struts"), eq. 46 also subtracts l_i K x n_i.
- Table III: 3 iterations with the stopping test on the residual (docs/model.md, "Section 5:
  forward kinematics").
Also checked here (nothing that changes the model):
- eq. 40 (omega_vi) holds unchanged for SU struts; only omega_ui (eq. 39) changes.
- eq. 48 is right as printed; with K = eq. 48 minus (alpha_ui u_i + alpha_vi v_i), eqs. 44-46
  give alpha_ui, alpha_vi for US (K = omega_ui omega_vi c_i, eq. 43) and SU alike.
- eqs. 42, 51 and 52 are right as printed (up to lost overdots).
- SS struts: omega_i . n_i = 0 implies alpha_i . n_i = 0, so the axial inertias never enter.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ._vectors import _as_q, _cross, _normalize, _rdot
from .machine import OracleMachine

# --------------------------------------------------------------------------------------------
# Platform orientation (eqs. 3-5)
# --------------------------------------------------------------------------------------------


def _rot_z(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _rot_x(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rotation(phi: float, theta: float, psi: float) -> np.ndarray:
    """W_R_P for z-x-z Euler angles (eq. 3): Rz(phi) Rx(theta) Rz(psi)."""
    return _rot_z(phi) @ _rot_x(theta) @ _rot_z(psi)


def omega_map(phi: float, theta: float) -> np.ndarray:
    """T of eq. 4 (corrected, docs/model.md): omega = T (phid, thetad, psid)."""
    sf, cf = math.sin(phi), math.cos(phi)
    st, ct = math.sin(theta), math.cos(theta)
    return np.array([[0.0, cf, sf * st], [0.0, sf, -cf * st], [1.0, 0.0, ct]])


def omega_map_dot(phi: float, theta: float, phid: float, thetad: float) -> np.ndarray:
    """dT/dt (second matrix of eq. 5, lower block of eq. 26)."""
    sf, cf = math.sin(phi), math.cos(phi)
    st, ct = math.sin(theta), math.cos(theta)
    return np.array(
        [
            [0.0, -phid * sf, phid * cf * st + thetad * sf * ct],
            [0.0, phid * cf, phid * sf * st - thetad * cf * ct],
            [0.0, 0.0, -thetad * st],
        ]
    )


def _j2inv(q: np.ndarray) -> np.ndarray:
    """J2inv of eq. 16."""
    j2 = np.eye(6)
    j2[3:, 3:] = omega_map(q[3], q[4])
    return j2


def _j2inv_dot(q: np.ndarray, qd: np.ndarray) -> np.ndarray:
    """dJ2inv/dt of eq. 26."""
    j2d = np.zeros((6, 6))
    j2d[3:, 3:] = omega_map_dot(q[3], q[4], qd[3], qd[4])
    return j2d


# --------------------------------------------------------------------------------------------
# Kinematic state of platform and struts
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class _State:
    R: np.ndarray  # (3, 3) W_R_P
    ra: np.ndarray  # (6, 3) R ^P a_i
    length: np.ndarray  # (6,) strut lengths
    n: np.ndarray  # (6, 3) unit strut vectors
    omega: np.ndarray  # (3,) platform angular velocity
    alpha: np.ndarray  # (3,) platform angular acceleration
    adot: np.ndarray  # (6, 3) velocities of a_i
    add: np.ndarray  # (6, 3) accelerations of a_i
    ldot: np.ndarray  # (6,)
    ldd: np.ndarray  # (6,)
    ndot: np.ndarray  # (6, 3)
    nddot: np.ndarray  # (6, 3)


def _state(m: OracleMachine, q, qd=None, qdd=None) -> _State:
    q = _as_q(q)
    qd = np.zeros(6) if qd is None else _as_q(qd)
    qdd = np.zeros(6) if qdd is None else _as_q(qdd)
    rot = rotation(q[3], q[4], q[5])
    ra = m.platform_points @ rot.T  # eq. 6: R ^P a_i
    big_l = q[:3] + ra - m.base_points  # eq. 7
    length = np.linalg.norm(big_l, axis=1)  # eq. 8
    n = big_l / length[:, None]  # eq. 9
    tmap = omega_map(q[3], q[4])
    tmap_dot = omega_map_dot(q[3], q[4], qd[3], qd[4])
    omega = tmap @ qd[3:]  # eq. 4
    alpha = tmap @ qdd[3:] + tmap_dot @ qd[3:]  # eq. 5
    adot = qd[:3] + _cross(omega, ra)  # eqs. 10, 22
    ldot = _rdot(adot, n)  # eqs. 11, 21
    ndot = (adot - ldot[:, None] * n) / length[:, None]  # eq. 20
    add = qdd[:3] + _cross(alpha, ra) + _cross(omega, _cross(omega, ra))  # eq. 17
    ldd = _rdot(add, n) + _rdot(adot, ndot)  # eq. 18
    nddot = (add - ldd[:, None] * n - 2.0 * ldot[:, None] * ndot) / length[:, None]
    return _State(rot, ra, length, n, omega, alpha, adot, add, ldot, ldd, ndot, nddot)


# --------------------------------------------------------------------------------------------
# Inverse kinematics, Jacobians (eqs. 6-26)
# --------------------------------------------------------------------------------------------


def ik(m: OracleMachine, q) -> np.ndarray:
    """Strut lengths l(q), eqs. 6-8."""
    return _state(m, q).length


def strut_unit_vectors(m: OracleMachine, q) -> np.ndarray:
    """n_i, eq. 9, as rows of a (6, 3) array."""
    return _state(m, q).n


def _j1inv(st: _State) -> np.ndarray:
    """J1inv of eq. 14: rows (n_i^T, (R a_i x n_i)^T)."""
    return np.hstack([st.n, _cross(st.ra, st.n)])


def jacobian_inv(m: OracleMachine, q) -> np.ndarray:
    """Jinv = J1inv J2inv (eqs. 14-16), so that ldot = Jinv qd."""
    q = _as_q(q)
    return _j1inv(_state(m, q)) @ _j2inv(q)


def jacobian_inv_dot(m: OracleMachine, q, qd) -> np.ndarray:
    """d(Jinv)/dt, eqs. 24-26 (omega_i x n_i replaced by ndot_i of eq. 20)."""
    q = _as_q(q)
    qd = _as_q(qd)
    st = _state(m, q, qd)
    j1d = np.hstack([st.ndot, _cross(_cross(st.omega, st.ra), st.n) + _cross(st.ra, st.ndot)])
    return j1d @ _j2inv(q) + _j1inv(st) @ _j2inv_dot(q, qd)


def strut_velocities(m: OracleMachine, q, qd) -> np.ndarray:
    """ldot = Jinv qd (eq. 15)."""
    return jacobian_inv(m, q) @ _as_q(qd)


def strut_accelerations(m: OracleMachine, q, qd, qdd) -> np.ndarray:
    """lddot from the point accelerations, eqs. 17-22 (not from Jinv)."""
    return _state(m, q, qd, qdd).ldd


# --------------------------------------------------------------------------------------------
# Forward kinematics (eq. 29)
# --------------------------------------------------------------------------------------------


def fk(
    m: OracleMachine,
    l,  # noqa: E741, RUF100 -- the name l is part of the interface
    guess,
    tol: float = 1e-10,
    max_iter: int = 50,
) -> tuple[np.ndarray, int, float, list[np.ndarray]]:
    """Plain Newton-Raphson, eq. 29: q <- q - solve(Jinv(q), l(q) - l_given).

    Stops at the first iterate k whose residual ||l(q_k) - l_given||_2 < tol and returns
    (q_k, k, residual, [q_0, ..., q_k]). Raises RuntimeError after max_iter updates without
    convergence.
    """
    l_given = _as_q(l)
    q = _as_q(guess).copy()
    history = [q.copy()]
    for k in range(max_iter + 1):
        r = ik(m, q) - l_given
        res = float(np.linalg.norm(r))
        if res < tol:
            return q, k, res, history
        if k == max_iter:
            break
        q = q - np.linalg.solve(jacobian_inv(m, q), r)
        history.append(q.copy())
    raise RuntimeError(f"fk: no convergence after {max_iter} iterations (residual {res:.3e})")


# --------------------------------------------------------------------------------------------
# Strut angular velocity and acceleration (section 6)
# --------------------------------------------------------------------------------------------


def _u_in_world(m: OracleMachine, st: _State) -> tuple[np.ndarray, np.ndarray]:
    """Fixed-axis unit vectors u_i in W and their time derivatives."""
    su = np.array([j == "SU" for j in m.joints])
    u_su = m.u_axes @ st.R.T
    u = np.where(su[:, None], u_su, m.u_axes)
    udot = np.where(su[:, None], _cross(st.omega, u_su), 0.0)
    return u, udot


def _u_joint_frame(u, n, udot, ndot):
    """v = u x n / |u x n| (eq. 37), c = u x v (eq. 41) and dc/dt, row-wise."""
    w = _cross(u, n)
    s = np.linalg.norm(w, axis=1)[:, None]
    v = w / s
    c = _cross(u, v)
    wdot = _cross(udot, n) + _cross(u, ndot)
    vdot = (wdot - v * _rdot(v, wdot)[:, None]) / s
    cdot = _cross(udot, v) + _cross(u, vdot)
    return v, c, cdot


def _strut_angular_state(m: OracleMachine, st: _State):
    """(omega_i, alpha_i, c_i) with c_i = 0 for SS struts."""
    n, ndot = st.n, st.ndot
    omega_i = _cross(n, ndot)  # the part normal to n_i (eq. 49 for SS)
    c = np.zeros((6, 3))
    cdot = np.zeros((6, 3))
    uj = np.array([j != "SS" for j in m.joints])
    su = np.array([j == "SU" for j in m.joints])
    if uj.any():
        u, udot = _u_in_world(m, st)
        _, c[uj], cdot[uj] = _u_joint_frame(u[uj], n[uj], udot[uj], ndot[uj])
    nc = np.where(uj, _rdot(n, c), 1.0)
    # Axial spin from the constraint: US omega_i.c = 0, SU (omega_i - omega).c = 0.
    sigma = np.where(uj, -_rdot(omega_i, c) / nc, 0.0)
    sigma = sigma + np.where(su, (c @ st.omega) / nc, 0.0)
    omega_i = omega_i + sigma[:, None] * n
    # alpha_i x n_i = nddot_i - omega_i x ndot_i gives the normal part of alpha_i.
    alpha_i = _cross(n, st.nddot - _cross(omega_i, ndot))
    # Axial part from the differentiated constraint.
    rhs = -_rdot(omega_i, cdot)  # US: alpha_i.c = -omega_i.cdot
    rhs = rhs + np.where(su, c @ st.alpha + cdot @ st.omega, 0.0)  # SU: + alpha.c + omega.cdot
    tau = np.where(uj, (rhs - _rdot(alpha_i, c)) / nc, 0.0)
    alpha_i = alpha_i + tau[:, None] * n
    return omega_i, alpha_i, c


def strut_angular(m: OracleMachine, q, qd, qdd) -> tuple[np.ndarray, np.ndarray]:
    """Strut angular velocities omega_i and accelerations alpha_i, (6, 3) each."""
    omega_i, alpha_i, _ = _strut_angular_state(m, _state(m, q, qd, qdd))
    return omega_i, alpha_i


def strut_angular_paper(m: OracleMachine, q, qd, qdd) -> tuple[np.ndarray, np.ndarray]:
    """The same as strut_angular, but following the paper's eqs. 37-50 literally (with the
    corrections of docs/model.md). Kept to cross-check the paper's algebra."""
    st = _state(m, q, qd, qdd)
    u_all, _ = _u_in_world(m, st)
    omega_i = np.zeros((6, 3))
    alpha_i = np.zeros((6, 3))
    w, a = st.omega, st.alpha
    for i, code in enumerate(m.joints):
        n, li, ld, ldd = st.n[i], st.length[i], st.ldot[i], st.ldd[i]
        adot, add = st.adot[i], st.add[i]
        if code == "SS":
            om = _cross(n, adot) / li  # eq. 49
            omega_i[i] = om
            alpha_i[i] = (_cross(n, add) - 2.0 * ld * om) / li  # eq. 50 (corrected)
            continue
        u = u_all[i]
        v = _normalize(_cross(u, n))  # eq. 37
        c = _cross(u, v)  # eq. 41
        nc = n @ c
        rel = adot - ld * n
        w_v = rel @ u / (li * nc)  # eq. 40
        if code == "US":
            w_u = -rel @ v / (li * nc)  # eq. 39
            om = w_u * u + w_v * v  # eq. 38
            big_k = w_u * w_v * c  # the extra term of eq. 43
        else:
            w_u = (-rel @ v / li + (n @ u) * (w @ c)) / nc  # docs/model.md: eq. 39 for SU
            om = w_u * u + w_v * v + (w @ c) * c  # eq. 47
            big_k = (
                (a @ c) * c
                + w_u * w_v * c
                - 2.0 * w_u * (w @ v) * c
                - w_v * (w @ c) * u
                + (w @ v) * (w @ u) * c
                + (w @ c) * (w @ v) * u
            )  # eq. 48 without alpha_ui u_i + alpha_vi v_i
        add_p = (
            add
            - li * _cross(big_k, n)
            - ldd * n
            - 2.0 * ld * _cross(om, n)
            - li * _cross(om, _cross(om, n))
        )  # eq. 46 (generalised)
        a_u = -add_p @ v / (li * nc)  # eq. 44
        a_v = add_p @ u / (li * nc)  # eq. 45
        omega_i[i] = om
        alpha_i[i] = a_u * u + a_v * v + big_k  # eqs. 43 / 48
    return omega_i, alpha_i


def _part_accelerations(m: OracleMachine, st: _State, omega_i, alpha_i):
    """Eqs. 51-52."""
    n = st.n
    cent = _cross(omega_i, _cross(omega_i, n))
    tang = _cross(alpha_i, n)
    d1 = (st.length - m.l1)[:, None]
    a1 = d1 * cent + d1 * tang + 2.0 * st.ldot[:, None] * _cross(omega_i, n) + st.ldd[:, None] * n
    a2 = m.l2 * cent + m.l2 * tang
    return a1, a2


def part_accelerations(m: OracleMachine, q, qd, qdd) -> tuple[np.ndarray, np.ndarray]:
    """Accelerations a_i1, a_i2 of the COMs of strut parts 1 and 2, eqs. 51-52, (6, 3) each."""
    st = _state(m, q, qd, qdd)
    omega_i, alpha_i, _ = _strut_angular_state(m, st)
    return _part_accelerations(m, st, omega_i, alpha_i)
