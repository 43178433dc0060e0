"""Independent numpy reference implementation ("oracle") of the hexapod model.

Written from the paper (Harib & Srinivasan, Robotica 2003; equation numbers are the paper's)
and from the design SPEC.md only, without reading the Rust code. It is meant to be slow-but-obvious
and is used by the tests to check the Rust implementation.

Conventions (SPEC section 1): SI units, world Y up, q = (X, Y, Z, phi, theta, psi) with z-x-z
Euler angles, R = W_R_P = Rz(phi) Rx(theta) Rz(psi), omega = T(phi, theta) (phid, thetad, psid).
Strut i runs from the base joint b_i to the platform joint a_i, n_i = (a_i - b_i) / l_i.
Actuator force F_i > 0 pushes the platform away from the base.

How the strut angular velocity/acceleration is obtained here (not the paper's algebra):
omega_i = n_i x ndot_i + sigma_i n_i, where the axial spin sigma_i follows from the joint
constraint: SS: omega_i . n_i = 0; US: omega_i . c_i = 0 (c_i = u_i x v_i, u_i fixed in W);
SU: (omega_i - omega) . c_i = 0 (u_i = R ^P u_i). alpha_i = n_i x (nddot_i - omega_i x ndot_i)
+ tau_i n_i, with tau_i from the time derivative of the same constraint. The paper's
eqs. 37-48 (with the SPEC section 5 corrections) are implemented too (strut_angular_paper) and
the self-checks show that both agree to rounding.

Misprints / ambiguities handled (SPEC section 5 list, all confirmed by the self-checks):
- eq. 4 top-right entry is sin(phi) sin(theta); eq. 5 lost its overdots.
- eqs. 11, 18, 20, 35, 36, 39, 40, 42, 50 lost overdots (eq. 50: 2 ldot_i omega_i).
- eqs. 55, 57, 64, 69: the printed "I w x w" is (I w) x w, so the moment balances contain the
  gyroscopic terms + omega_i x (I omega_i) and + omega x (I_p omega).
- SU struts: omega_ui from eq. 34 with eq. 47 (SPEC form), eq. 46 also subtracts l_i K x n_i.
- eqs. 64, 69: sum M_i acts on the platform only for SU struts.
- eq. 68: f^a = solve((J1inv)^T, C).
- Table III: 3 iterations with the stopping test on the residual (SPEC section 3).
Checked here beyond SPEC section 5 (nothing that changes the model):
- eq. 40 (omega_vi) holds unchanged for SU struts; only omega_ui (eq. 39) changes.
- eq. 48 is right as printed; with K = eq. 48 minus (alpha_ui u_i + alpha_vi v_i), eqs. 44-46
  give alpha_ui, alpha_vi for US (K = omega_ui omega_vi c_i, eq. 43) and SU alike.
- eqs. 42, 51, 52, 60, 61, 63, 70, 75 and 111 are right as printed (up to lost overdots).
- SS struts: omega_i . n_i = 0 implies alpha_i . n_i = 0, so the axial inertias never enter.
- Note for testing: gyroscopic terms do no work, so a power balance cannot see them (nor
  their sign); the self-checks therefore also compare M with the kinetic energy and N with
  Lagrange's equations (dM/dt qd - d(qd^T M qd / 2)/dq), which do.
- The mass properties of the default machine are not in the paper; they are typed in from
  SPEC section 2.

Section 9 (actuator dynamics, eqs. 82-96, Fig. 7): drive_constants, state_derivative (the
coupled system x = (q, qd, i) through eq. 90) and state_derivative_joint (through eq. 86).
- "J^T" in eqs. 79-81 and 87-93 is the inverse of (Jinv)^T, J = Jinv^-1: solved, not inverted.
- Eq. 88 simplifies to K_a J^T N + V_a ldot - K_a (J^T M J)(dJinv/dt qd).
- Eqs. 82-85 are right as printed, for F > 0 pushing (as in eq. 72): the self-check
  re-derives them from the power balance of one drive (theta_s = 2 pi l / p, theta_m = n theta_s).
- Eqs. 86-93 are right as printed: eq. 86 and eq. 90 give the same qdd to rounding, and the
  coupled system conserves energy (rigid body + rotors + L i^2 / 2) up to v.i, the R and
  viscous losses and (K_t - K_b) i.theta_m dot.
- Fig. 7 draws n = 1; nothing in eqs. 90-96 needs it.

Section 10 (joint friction, eqs. 97-111; the project's model is described at "Joint friction"
below): friction_torque / coulomb_friction (one joint), inverse_dynamics_details(...,
friction=True) (fixed-point iteration on the reactions), forward_dynamics and
state_derivative with friction=True, friction_forces_eq108 and friction_forces_virtual_work.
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

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np

JOINT_CODES = ("SS", "US", "SU")

# --------------------------------------------------------------------------------------------
# Default machine (SPEC section 2; geometry = paper Tables I and II)
# --------------------------------------------------------------------------------------------

_INGERSOLL_PLATFORM_POINTS = (
    (0.225, 0.0, -0.228),
    (0.1125, 0.1949, -0.228),
    (-0.1125, 0.1949, -0.228),
    (-0.225, 0.0, -0.228),
    (-0.1125, -0.1949, -0.228),
    (0.1125, -0.1949, -0.228),
)
_INGERSOLL_BASE_POINTS = (
    (1.7580, 2.8, -1.015),
    (1.6021, 3.07, -0.925),
    (-1.7580, 2.8, -1.015),
    (-1.6021, 3.07, -0.925),
    (0.0, 2.8, 2.03),
    (0.0, 3.07, 1.85),
)

Q_HOME = np.array([0.0, 0.3, 0.0, 0.0, -np.pi / 2, 0.0])


@dataclass(frozen=True, eq=False)
class OracleMachine:
    """Machine data used by the oracle (all vectors in SI units)."""

    name: str
    gravity: np.ndarray  # (3,) in W
    platform_points: np.ndarray  # (6, 3) ^P a_i
    platform_mass: float
    platform_com: np.ndarray  # (3,) ^P r_bar
    platform_inertia: np.ndarray  # (3, 3) about the COM, in P
    base_points: np.ndarray  # (6, 3) b_i in W
    joints: tuple[str, ...]  # six codes "SS" | "US" | "SU" (base end, platform end)
    u_axes: np.ndarray  # (6, 3) unit U axes (W for US, P for SU); zero rows for SS
    length_min: float
    length_max: float
    m1: float  # part 1 (moving) mass
    l1: float  # distance a_i -> COM of part 1
    i1_axial: float
    i1_normal: float
    m2: float  # part 2 (stationary) mass
    l2: float  # distance b_i -> COM of part 2
    i2_axial: float
    i2_normal: float
    # [actuator] table (eqs. 82-85, 94-96) under the paper's symbols, or None if the dict has none
    actuator: Mapping[str, float] | None = None
    # [friction] table (section 10) under the machine-file keys, defaults filled in, or None
    friction: Mapping[str, float] | None = None


def _array(x, shape: tuple[int, ...], what: str) -> np.ndarray:
    a = np.array(x, dtype=float)
    if a.shape != shape:
        raise ValueError(f"{what}: expected shape {shape}, got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{what}: non-finite value")
    a.flags.writeable = False
    return a


def _normalize(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


# [actuator] keys of the machine file and the paper's symbols for them (section 9).
ACTUATOR_SYMBOLS = {
    "screw_pitch": "p",
    "gear_ratio": "n",
    "screw_inertia": "J_s",
    "motor_inertia": "J_m",
    "screw_damping": "b_s",
    "motor_damping": "b_m",
    "torque_constant": "K_t",
    "back_emf_constant": "K_b",
    "resistance": "R",
    "inductance": "L",
}


def _actuator_from_dict(a: dict) -> Mapping[str, float]:
    out = {}
    for key, sym in ACTUATOR_SYMBOLS.items():
        if key not in a:
            raise ValueError(f"actuator.{key} is missing")
        x = float(a[key])
        if not math.isfinite(x) or x < 0.0:
            raise ValueError(f"actuator.{key}: expected a finite value >= 0, got {x}")
        out[sym] = x
    for sym in ("p", "n", "L"):  # eqs. 83-85 divide by n p; eq. 95 by L
        if out[sym] == 0.0:
            raise ValueError(f"actuator: {sym} must be > 0")
    return MappingProxyType(out)


# [friction] keys of the machine file: required ones, then the optional ones with defaults.
FRICTION_REQUIRED = ("coefficient", "ball_radius")
FRICTION_DEFAULTS = {"slip_band": 1.0e-3, "tolerance": 1.0e-10, "max_iterations": 50}


def _friction_from_dict(f: dict) -> Mapping[str, float]:
    unknown = sorted(set(f) - set(FRICTION_REQUIRED) - set(FRICTION_DEFAULTS))
    if unknown:
        raise ValueError(f"friction.{unknown[0]}: unknown key")
    out: dict = {}
    for key in FRICTION_REQUIRED:
        if key not in f:
            raise ValueError(f"friction.{key} is missing")
    for key in (*FRICTION_REQUIRED, *FRICTION_DEFAULTS):
        x = float(f.get(key, FRICTION_DEFAULTS.get(key, math.nan)))
        if not math.isfinite(x):
            raise ValueError(f"friction.{key}: expected a finite value, got {x}")
        out[key] = x
    if out["coefficient"] < 0.0:
        raise ValueError(f"friction.coefficient: expected mu >= 0, got {out['coefficient']}")
    for key in ("ball_radius", "slip_band", "tolerance"):
        if out[key] <= 0.0:
            raise ValueError(f"friction.{key}: expected a value > 0, got {out[key]}")
    n_iter = out["max_iterations"]
    if n_iter < 1.0 or n_iter != int(n_iter):
        raise ValueError(f"friction.max_iterations: expected an integer >= 1, got {n_iter}")
    out["max_iterations"] = int(n_iter)
    return MappingProxyType(out)


def machine_from_dict(d: dict) -> OracleMachine:
    """Build a machine from the SPEC section 4 schema tree ("home" is ignored).

    The oracle knows z-x-z angles only: a dict whose "orientation" is not "ZXZ" is refused.
    """
    orientation = d.get("orientation", "ZXZ")
    if orientation != "ZXZ":
        raise ValueError(f"orientation: the oracle is z-x-z only, got {orientation!r}")
    platform = d["platform"]
    struts = d["struts"]
    joints = struts["joints"]
    joints = (joints,) * 6 if isinstance(joints, str) else tuple(joints)
    if len(joints) != 6 or any(j not in JOINT_CODES for j in joints):
        raise ValueError(f"struts.joints: expected six codes out of {JOINT_CODES}, got {joints}")
    u_axes = np.zeros((6, 3))
    if any(j != "SS" for j in joints):
        if "u_axes" not in struts:
            raise ValueError("struts.u_axes is required when a U joint is used")
        raw = _array(struts["u_axes"], (6, 3), "struts.u_axes")
        for i, j in enumerate(joints):
            if j != "SS":
                norm = np.linalg.norm(raw[i])
                if norm == 0.0:
                    raise ValueError(f"struts.u_axes[{i}] is zero for a U joint")
                u_axes[i] = raw[i] / norm
    u_axes.flags.writeable = False
    part1 = struts["part1"]
    part2 = struts["part2"]
    return OracleMachine(
        name=str(d.get("name", "")),
        gravity=_array(d.get("gravity", (0.0, -9.81, 0.0)), (3,), "gravity"),
        platform_points=_array(platform["points"], (6, 3), "platform.points"),
        platform_mass=float(platform["mass"]),
        platform_com=_array(platform["com"], (3,), "platform.com"),
        platform_inertia=_array(platform["inertia"], (3, 3), "platform.inertia"),
        base_points=_array(d["base"]["points"], (6, 3), "base.points"),
        joints=joints,
        u_axes=u_axes,
        length_min=float(struts["length_min"]),
        length_max=float(struts["length_max"]),
        m1=float(part1["mass"]),
        l1=float(part1["com_from_platform_joint"]),
        i1_axial=float(part1["inertia_axial"]),
        i1_normal=float(part1["inertia_normal"]),
        m2=float(part2["mass"]),
        l2=float(part2["com_from_base_joint"]),
        i2_axial=float(part2["inertia_axial"]),
        i2_normal=float(part2["inertia_normal"]),
        actuator=_actuator_from_dict(d["actuator"]) if d.get("actuator") is not None else None,
        friction=_friction_from_dict(d["friction"]) if d.get("friction") is not None else None,
    )


def ingersoll_dict(joints: str | list[str] | tuple[str, ...] = "SS") -> dict:
    """The default machine of SPEC section 2 as a schema dict (plain lists of floats).

    `joints` is one code for all struts or six codes. U axes follow SPEC section 2:
    US: u_i = normalize((b_iZ, 0, -b_iX)) in W; SU: ^P u_i = normalize((-a_iy, a_ix, 0)).
    """
    codes = (joints,) * 6 if isinstance(joints, str) else tuple(joints)
    if len(codes) != 6 or any(j not in JOINT_CODES for j in codes):
        raise ValueError(f"joints: expected six codes out of {JOINT_CODES}, got {joints}")
    struts: dict = {"joints": joints if isinstance(joints, str) else list(codes)}
    if any(j != "SS" for j in codes):
        rows = []
        for j, a, b in zip(codes, _INGERSOLL_PLATFORM_POINTS, _INGERSOLL_BASE_POINTS, strict=True):
            if j == "US":
                u = _normalize(np.array([b[2], 0.0, -b[0]]))
            elif j == "SU":
                u = _normalize(np.array([-a[1], a[0], 0.0]))
            else:
                u = np.zeros(3)
            rows.append([float(x) for x in u])
        struts["u_axes"] = rows
    struts.update(
        {
            "length_min": 2.5,
            "length_max": 4.2,
            "part1": {
                "mass": 15.0,
                "com_from_platform_joint": 0.8,
                "inertia_axial": 0.01,
                "inertia_normal": 1.5,
            },
            "part2": {
                "mass": 40.0,
                "com_from_base_joint": 0.7,
                "inertia_axial": 0.05,
                "inertia_normal": 5.0,
            },
        }
    )
    return {
        "name": "ingersoll",
        "gravity": [0.0, -9.81, 0.0],
        "platform": {
            "points": [list(p) for p in _INGERSOLL_PLATFORM_POINTS],
            "mass": 300.0,
            "com": [0.0, 0.0, -0.10],
            "inertia": [[20.0, 0.0, 0.0], [0.0, 20.0, 0.0], [0.0, 0.0, 10.0]],
        },
        "base": {"points": [list(b) for b in _INGERSOLL_BASE_POINTS]},
        "struts": struts,
        "actuator": {
            "screw_pitch": 0.010,
            "gear_ratio": 1.0,
            "screw_inertia": 1.0e-3,
            "motor_inertia": 5.0e-4,
            "screw_damping": 1.0e-3,
            "motor_damping": 5.0e-4,
            "torque_constant": 0.5,
            "back_emf_constant": 0.5,
            "resistance": 1.0,
            "inductance": 5.0e-3,
        },
        "friction": {
            "coefficient": 0.1,
            "ball_radius": 0.025,
            "slip_band": 1e-3,
            "tolerance": 1e-10,
            "max_iterations": 50,
        },
    }


def ingersoll(joints: str | list[str] | tuple[str, ...] = "SS") -> OracleMachine:
    """The default machine of SPEC section 2 with joint code(s) `joints`."""
    return machine_from_dict(ingersoll_dict(joints))


def with_gravity(m: OracleMachine, gravity) -> OracleMachine:
    """A copy of `m` with another gravity vector."""
    return dataclasses.replace(m, gravity=_array(gravity, (3,), "gravity"))


# --------------------------------------------------------------------------------------------
# Small vector helpers (row-wise over the six struts)
# --------------------------------------------------------------------------------------------


_CYC1 = np.array([1, 2, 0])
_CYC2 = np.array([2, 0, 1])


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Cross product over the last axis, with broadcasting (a cheaper np.cross)."""
    return a.take(_CYC1, axis=-1) * b.take(_CYC2, axis=-1) - a.take(_CYC2, axis=-1) * b.take(
        _CYC1, axis=-1
    )


def _rdot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise dot product of (k, 3) arrays."""
    return np.einsum("ij,ij->i", a, b)


def _matvec(mats: np.ndarray, vecs: np.ndarray) -> np.ndarray:
    """Row-wise matrix-vector product: (k, 3, 3) x (k, 3) -> (k, 3)."""
    return np.einsum("kij,kj->ki", mats, vecs)


def _axisym_inertia(n: np.ndarray, i_axial: float, i_normal: float) -> np.ndarray:
    """Appendix (d): I = I_aa n n^T + I_nn (I3 - n n^T), for each row n -> (k, 3, 3)."""
    nn = n[:, :, None] * n[:, None, :]
    return i_axial * nn + i_normal * (np.eye(3) - nn)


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
    """T of eq. 4 (corrected, SPEC section 5): omega = T (phid, thetad, psid)."""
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


def _as_q(q) -> np.ndarray:
    q = np.asarray(q, dtype=float)
    if q.shape != (6,):
        raise ValueError(f"expected a 6-vector, got shape {q.shape}")
    return q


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
    SPEC section 5 corrections). Kept to cross-check the paper's algebra."""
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
            w_u = (-rel @ v / li + (n @ u) * (w @ c)) / nc  # SPEC section 5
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


def with_friction(m: OracleMachine, **table) -> OracleMachine:
    """A copy of `m` with the [friction] table `table` (machine-file keys)."""
    return dataclasses.replace(m, friction=_friction_from_dict(table))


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


def _rigid_terms(m: OracleMachine, q, qd):
    """(M, N, G, Jinv, dJinv/dt) of eq. 76 at (q, qd)."""
    q, qd = _as_q(q), _as_q(qd)
    g = gravity_forces(m, q)
    return (
        mass_matrix(m, q),
        bias_forces(m, q, qd) - g,
        g,
        jacobian_inv(m, q),
        jacobian_inv_dot(m, q, qd),
    )


def drive_terms_cartesian(m: OracleMachine, q, qd) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(Mc_bar, Nc_bar, Gc_bar) of eqs. 91-93: Mc_bar qdd + Nc_bar + Gc_bar = tau_m (eq. 90)."""
    c = drive_constants(m)
    Ma, Va, Ka = c["M_a"], c["V_a"], c["K_a"]
    M, N, G, Jinv, Jinv_dot = _rigid_terms(m, q, qd)
    qd = _as_q(qd)
    JT_M = np.linalg.solve(Jinv.T, M)  # J^T M
    Mc = Ka * JT_M + Ma * Jinv  # eq. 91
    Nc = Ka * np.linalg.solve(Jinv.T, N) + (Va * Jinv + Ma * Jinv_dot) @ qd  # eq. 92
    Gc = Ka * np.linalg.solve(Jinv.T, G)  # eq. 93
    return Mc, Nc, Gc


def drive_terms_joint(m: OracleMachine, q, qd) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(Mj_bar, Nj_bar, Gj_bar) of eqs. 87-89: Mj_bar lddot + Nj_bar + Gj_bar = tau_m (eq. 86)."""
    c = drive_constants(m)
    Ma, Va, Ka = c["M_a"], c["V_a"], c["K_a"]
    M, N, G, Jinv, Jinv_dot = _rigid_terms(m, q, qd)
    qd = _as_q(qd)
    JT_M = np.linalg.solve(Jinv.T, M)  # J^T M
    JT_M_J = np.linalg.solve(Jinv.T, JT_M.T).T  # (J^T M) J = (J^T (J^T M)^T)^T
    ldot = Jinv @ qd
    Mj = Ka * JT_M_J + Ma * np.eye(6)  # eq. 87
    # eq. 88: (V_a - K_a J^T M J dJinv/dt J) Jinv qd = V_a ldot - K_a J^T M J (dJinv/dt qd)
    Nj = Ka * np.linalg.solve(Jinv.T, N) + Va * ldot - Ka * JT_M_J @ (Jinv_dot @ qd)
    Gj = Ka * np.linalg.solve(Jinv.T, G)  # eq. 89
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
