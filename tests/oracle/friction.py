"""Joint friction (paper section 10, eqs. 97-111; the project's model is in the comment
below): friction_torque / coulomb_friction (one joint), _friction_dynamics (the fixed-point
iteration on the reactions behind inverse_dynamics_details(..., friction=True) and the other
friction=True paths of dynamics and drives), friction_forces, friction_forces_eq108 and
friction_forces_virtual_work.
- Eq. 102 is right as printed: -(r/N) R x F_vec = rho x F_vec with the contact point
  rho = -r N_vec/|N_vec| (where the socket pushes the ball towards its centre), R = F_vec + N_vec.
- Eq. 105's absolute value is loose: F_vec . N_vec = 0 means R_u cos th + R_v sin th = +F, and
  eq. 106 solves exactly that (tan half-angle); it is singular at R_u + F = 0 (th = pi), so the
  oracle solves th = atan2(R_v, R_u) +- acos(F / rho) instead. In the right-handed frame
  (u, v = s x u, s) of eq. 103 the root that opposes omega_r is always eq. 106's "+" root.
- Eq. 106 has no real root exactly when R lies inside the friction cone about s
  (R_u^2 + R_v^2 < mu^2 R_s^2); the clamp F = sqrt(R_u^2 + R_v^2) then gives N_vec = R_s s (the
  contact on the screw axis) and a torque normal to s: no dissipation there; |tau| = r F always.
- Eq. 108: "J_2^{-T}" is (J2inv)^T, as in eq. 75. Eq. 109 is right as printed for SS struts
  (it is the change of C of eq. 69). Section 10 assumes SS struts only: with a U joint the
  moment m_i (eq. 60) also changes by N_fi . n_i / (c_i . n_i), which eq. 109 lacks
  (friction_forces_eq108 adds it). For SS struts the axial part n_i . (tau_ai + tau_bi) is
  carried by nothing (eq. 61 drops it): the model has no axial strut spin (axial_residual).
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from ._newton_euler import _dynamics_parts, _dynamics_reactions
from ._vectors import _as_q, _cross, _rdot
from .kinematics import _j2inv, _state, jacobian_inv, omega_map, strut_angular
from .machine import OracleMachine

# --------------------------------------------------------------------------------------------
# Joint friction (section 10, eqs. 97-111)
# --------------------------------------------------------------------------------------------
#
# The project's model (its decisions, on top of the paper):
# - Friction in every spherical joint: both ends of SS, a_i of US, b_i of SU; U joints none.
#   Ball fixed to the strut, socket to the platform / base. Slip omega_r (ball w.r.t. socket):
#   omega_i - omega at a_i, omega_i at b_i.
# - R = force of the socket on the ball (on the strut): R_a = F^n + f^a n (eqs. 61-62), R_b by
#   eq. 111. F = mu / sqrt(1 + mu^2) |R| (eq. 100); frame (u, v, s) of eq. 103 with k = Z_W (or
#   another axis when s is nearly parallel to k: the torque does not depend on it). Eq. 105
#   with R = F_vec + N_vec, F_vec . N_vec = 0 reads R_u cos th + R_v sin th = F; if
#   R_u^2 + R_v^2 < F^2 it has no root (eq. 106): R lies inside the friction cone about s
#   (R_u^2 + R_v^2 < mu^2 R_s^2) and the model clamps F := sqrt(R_u^2 + R_v^2).
#   tau = -(r/N) R x F_vec (eq. 102), N = sqrt(|R|^2 - F^2), root with tau . s < 0.
# - Zero slip: tau = g(|omega_r| / eps) tau_Coulomb, g(x) = x (2 - x) below 1, 1 above.
# - tau_a + tau_b come out of N_i (eq. 57), sum tau_a out of the lower half of C (eq. 69); for
#   SS struts the axial part n . (tau_a + tau_b) cannot be carried (axial_residual).
# - Reactions and torques by fixed-point iteration from the frictionless reactions.

# Below this |k x s| (k, s unit vectors) the reference axis k of eq. 103 is replaced by the
# coordinate axis least aligned with s.
REF_AXIS_MIN_SINE = 0.1


class FrictionNotConvergedError(RuntimeError):
    """The friction fixed-point iteration did not converge."""

    def __init__(self, what: str, iterations: int, residual: float) -> None:
        super().__init__(
            f"{what}: friction iteration did not converge in {iterations} iterations "
            f"(residual {residual:.3e})"
        )
        self.iterations = iterations
        self.residual = residual


def _require_friction(m: OracleMachine) -> Mapping[str, float]:
    if m.friction is None:
        raise ValueError("the machine has no [friction] table")
    return m.friction


def _cross3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a x b for two 3-vectors (np.cross is slow for single vectors)."""
    a0, a1, a2 = a.tolist()
    b0, b1, b2 = b.tolist()
    return np.array([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])


def screw_frame(s, ref_axis=(0.0, 0.0, 1.0)) -> tuple[np.ndarray, np.ndarray]:
    """(u, v) of eq. 103 for the unit screw axis s: u = k x s / |k x s|, v = s x u, with
    k = ref_axis / |ref_axis|; if |k x s| < REF_AXIS_MIN_SINE, k is replaced by the coordinate
    axis e_j with the smallest |s_j|."""
    s = np.asarray(s, dtype=float)
    k = np.asarray(ref_axis, dtype=float)
    k = k / np.linalg.norm(k)
    w = _cross3(k, s)
    nw = float(np.linalg.norm(w))
    if nw < REF_AXIS_MIN_SINE:
        k = np.eye(3)[int(np.argmin(np.abs(s)))]
        w = _cross3(k, s)
        nw = float(np.linalg.norm(w))
    u = w / nw
    return u, _cross3(s, u)


def coulomb_friction(R, s, mu: float, r: float, ref_axis=(0.0, 0.0, 1.0)) -> dict:  # noqa: N803, RUF100
    """The Coulomb friction of one spherical joint (eqs. 98-106, 102), full slip along s.

    R (3,): force of the socket on the ball; s (3,): unit screw axis (eq. 97). Returns a dict:
    "tau" (3,) friction torque on the ball (eq. 102), "F_vec", "N_vec" (3,) (R = F_vec + N_vec,
    eq. 98), "F", "N" magnitudes, "u", "v" (eq. 103), "R_u", "R_v", "theta" (the chosen root of
    eq. 106), "roots" (both roots, eq. 106 solved as R_u cos th + R_v sin th = F), "clamped"
    (no real root: F := sqrt(R_u^2 + R_v^2)). Zero torque if |R| = 0, R_u = R_v = 0 or mu = 0.
    """
    R = np.asarray(R, dtype=float)  # noqa: N806, RUF100
    s = np.asarray(s, dtype=float)
    u, v = screw_frame(s, ref_axis)
    r_mag = float(np.linalg.norm(R))
    r_u, r_v = float(R @ u), float(R @ v)
    rho = math.hypot(r_u, r_v)
    f = mu / math.sqrt(1.0 + mu * mu) * r_mag  # eq. 100
    out = {
        "tau": np.zeros(3),
        "F_vec": np.zeros(3),
        "N_vec": R.copy(),
        "F": 0.0,
        "N": r_mag,
        "u": u,
        "v": v,
        "R_u": r_u,
        "R_v": r_v,
        "theta": math.nan,
        "roots": (math.nan, math.nan),
        "clamped": False,
    }
    if r_mag == 0.0 or rho == 0.0 or f == 0.0:
        return out
    clamped = rho < f
    if clamped:
        f = rho
    n_mag = math.sqrt(max(r_mag * r_mag - f * f, 0.0))
    if n_mag == 0.0:  # F = |R|: needs mu = infinity
        raise ValueError("coulomb_friction: N = 0")
    phi0 = math.atan2(r_v, r_u)
    half = math.acos(min(f / rho, 1.0))
    best = None
    for theta in (phi0 + half, phi0 - half):  # the two roots of eq. 106
        f_vec = f * (math.cos(theta) * u + math.sin(theta) * v)  # eqs. 103-104
        tau = -(r / n_mag) * _cross3(R, f_vec)  # eq. 102
        if best is None or tau @ s < best[2] @ s:  # the root whose torque opposes omega_r
            best = (theta, f_vec, tau)
    assert best is not None
    theta, f_vec, tau = best
    out.update(
        tau=tau,
        F_vec=f_vec,
        N_vec=R - f_vec,
        F=f,
        N=n_mag,
        theta=theta,
        roots=(phi0 + half, phi0 - half),
        clamped=clamped,
    )
    return out


def slip_weight(x: float) -> float:
    """g(x) of the zero-slip regularisation: x (2 - x) for x < 1, else 1."""
    return x * (2.0 - x) if x < 1.0 else 1.0


def friction_torque(
    R,  # noqa: N803, RUF100
    omega_r,
    mu: float,
    r: float,
    eps: float = 1e-3,
    ref_axis=(0.0, 0.0, 1.0),
) -> np.ndarray:
    """Friction torque (3,) on the ball of a spherical joint: g(|omega_r| / eps) times the
    Coulomb torque of coulomb_friction with s = omega_r / |omega_r| (eq. 97); 0 at zero slip."""
    omega_r = np.asarray(omega_r, dtype=float)
    w = float(np.linalg.norm(omega_r))
    if w == 0.0:
        return np.zeros(3)
    tau = coulomb_friction(R, omega_r / w, mu, r, ref_axis)["tau"]
    return slip_weight(w / eps) * tau


def _spherical_ends(m: OracleMachine) -> tuple[np.ndarray, np.ndarray]:
    """Masks of the struts with a spherical joint at a_i (platform) and at b_i (base)."""
    at_a = np.array([j[1] == "S" for j in m.joints])
    at_b = np.array([j[0] == "S" for j in m.joints])
    return at_a, at_b


def _joint_torques(m: OracleMachine, fr, r_a, r_b, slip_a, slip_b):
    at_a, at_b = _spherical_ends(m)
    mu, r, eps = fr["coefficient"], fr["ball_radius"], fr["slip_band"]
    tau_a = np.zeros((6, 3))
    tau_b = np.zeros((6, 3))
    for i in range(6):
        if at_a[i]:
            tau_a[i] = friction_torque(r_a[i], slip_a[i], mu, r, eps)
        if at_b[i]:
            tau_b[i] = friction_torque(r_b[i], slip_b[i], mu, r, eps)
    return tau_a, tau_b


def _max_row_norm(*arrays: np.ndarray) -> float:
    return max(float(np.max(np.linalg.norm(a, axis=1))) for a in arrays)


def _friction_dynamics(m: OracleMachine, q, qd, qdd) -> dict:
    """Inverse dynamics with joint friction: fixed-point iteration on the 12 reactions.

    Start from the frictionless reactions; each iteration computes the torques from the
    current reactions and all reactions again with those torques; stop at the first iteration
    k with max_j |R_j^k - R_j^(k-1)| <= tol max_j |R_j^k|. The results (F, reactions ...) are
    those of iteration k, the torques those used in it (computed from R^(k-1)).
    """
    fr = _require_friction(m)
    p = _dynamics_parts(m, q, qd, qdd)
    st = p["st"]
    omega_i = p["omega_i"]
    slip_a = omega_i - st.omega
    slip_b = omega_i.copy()
    d0 = _dynamics_reactions(m, p)
    d = d0
    tol, max_iter = fr["tolerance"], int(fr["max_iterations"])
    change = math.inf
    for k in range(1, max_iter + 1):
        tau_a, tau_b = _joint_torques(m, fr, d["R_a"], d["R_b"], slip_a, slip_b)
        new = _dynamics_reactions(m, p, tau_a, tau_b)
        change = _max_row_norm(new["R_a"] - d["R_a"], new["R_b"] - d["R_b"])
        d = new
        if change <= tol * _max_row_norm(d["R_a"], d["R_b"]):
            break
    else:
        raise FrictionNotConvergedError("inverse dynamics", max_iter, change)
    ss = np.array([j == "SS" for j in m.joints])
    out = {key: d[key] for key in ("F", "Fn", "fa", "m", "c", "R_a", "R_b", "omega_i")}
    out.update(
        tau=jacobian_inv(m, q).T @ d["F"],
        F0=d0["F"],
        tau_a=tau_a,
        tau_b=tau_b,
        slip_a=slip_a,
        slip_b=slip_b,
        axial_residual=np.where(ss, _rdot(st.n, tau_a + tau_b), 0.0),
        iterations=k,
        reaction_change=change,
    )
    return out


def friction_forces(m: OracleMachine, q, qd, qdd, jinv_t=None) -> np.ndarray:
    """T_f of eq. 107 as tau(friction) - tau(frictionless) = Jinv^T (F_fric - F_0) at qdd."""
    d = _friction_dynamics(m, q, qd, qdd)
    if jinv_t is None:
        jinv_t = jacobian_inv(m, q).T
    return jinv_t @ (d["F"] - d["F0"])


def friction_forces_eq108(m: OracleMachine, q, qd, qdd, details: dict) -> np.ndarray:
    """T_f = -J2inv^T C_f (eqs. 108-110) from the torques in `details` (friction=True).

    For SS struts eq. 109 as printed, N_fi = -tau_bi - tau_ai (eq. 110). For a strut with a U
    joint (not covered by the paper) the U joint takes the axial part of N_fi: dm_i = N_fi . n_i
    / (c_i . n_i) (eq. 60), N_fi x n_i / l_i becomes (N_fi x n_i - dm_i c_i x n_i) / l_i (eq. 61),
    and for SU struts -sum dm_i c_i joins the lower half (eq. 69).
    """
    st = _state(m, q, qd, qdd)
    n, length = st.n, st.length
    tau_a, tau_b, c = details["tau_a"], details["tau_b"], details["c"]
    n_f = -tau_b - tau_a  # eq. 110
    uj = np.array([j != "SS" for j in m.joints])
    su = np.array([j == "SU" for j in m.joints])
    dm = np.where(uj, _rdot(n_f, n) / np.where(uj, _rdot(c, n), 1.0), 0.0)
    dfn = (_cross(n_f, n) - dm[:, None] * _cross(c, n)) / length[:, None]
    c_f = np.concatenate(
        [
            -dfn.sum(axis=0),
            _cross(dfn, st.ra).sum(axis=0) - tau_a.sum(axis=0) - (dm[su, None] * c[su]).sum(axis=0),
        ]
    )  # eq. 109
    return -_j2inv(_as_q(q)).T @ c_f  # eq. 108


def slip_jacobians(m: OracleMachine, q) -> tuple[np.ndarray, np.ndarray]:
    """(d omega_r / d qd) at a_i and at b_i, (6, 3, 6) each: omega_r is linear in qd, so column
    k is omega_r at qd = e_k (strut kinematics only, eqs. 37-50; no Newton-Euler)."""
    q = _as_q(q)
    jac_a = np.zeros((6, 3, 6))
    jac_b = np.zeros((6, 3, 6))
    zero = np.zeros(6)
    for k, e in enumerate(np.eye(6)):
        omega_i, _ = strut_angular(m, q, e, zero)
        omega = omega_map(q[3], q[4]) @ e[3:]
        jac_a[:, :, k] = omega_i - omega
        jac_b[:, :, k] = omega_i
    return jac_a, jac_b


def friction_forces_virtual_work(m: OracleMachine, q, qd, details: dict) -> np.ndarray:
    """T_f = -sum_joints (d omega_r / d qd)^T tau_f (virtual work of the friction torques,
    tau_f on the ball and -tau_f on the socket) from the torques in `details`."""
    jac_a, jac_b = slip_jacobians(m, q)
    return -(
        np.einsum("ijk,ij->k", jac_a, details["tau_a"])
        + np.einsum("ijk,ij->k", jac_b, details["tau_b"])
    )


def friction_power(details: dict) -> float:
    """sum over the joints of tau_f . omega_r (<= 0: the power of the friction torques)."""
    return float(
        np.sum(details["tau_a"] * details["slip_a"]) + np.sum(details["tau_b"] * details["slip_b"])
    )


def _friction_fixed_point(step, x0: np.ndarray, what: str, max_iter: int = 100) -> np.ndarray:
    """Iterate x <- step(x) from x0 until max |dx| <= 1e-13 max(1, max |x|)."""
    x = x0
    change = math.inf
    for _ in range(max_iter):
        new = step(x)
        change = float(np.max(np.abs(new - x)))
        x = new
        if change <= 1e-13 * max(1.0, float(np.max(np.abs(x)))):
            return x
    raise FrictionNotConvergedError(what, max_iter, change)
