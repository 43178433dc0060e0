"""Self-checks of the numpy oracle (tests/oracle/) against the paper's numbers, finite
differences, conservation of energy and Lagrange's equations. These do not involve the Rust
implementation."""

from __future__ import annotations

import numpy as np
import pytest

import oracle as o
import paper
from oracle.kinematics import _state

# The paper's numbers, shared with the other tests (TABLE3 here starts with the guess q0).
Q30 = paper.Q_EQ30
Q0_TABLE3 = paper.Q0_TABLE3
TABLE3 = np.vstack([paper.Q0_TABLE3, paper.TABLE3])
EQ31 = paper.L_EQ31

# A pose near home, generic velocity and acceleration.
Q1 = np.array([0.03, 0.32, -0.04, 0.05, -1.52, -0.08])
QD1 = np.array([0.12, -0.07, 0.09, 0.25, -0.18, 0.3])
QDD1 = np.array([0.6, -0.4, 0.5, -0.7, 0.9, 0.8])


def _modified_dict(joints="SS", random_axes=False) -> dict:
    """Every mass property differs from the default; optionally generic U axes."""
    d = o.ingersoll_dict(joints)
    d["gravity"] = [0.4, -9.7, -0.3]
    d["platform"].update(
        mass=250.0,
        com=[0.02, -0.015, -0.12],
        inertia=[[22.0, 1.5, -0.8], [1.5, 18.0, 0.6], [-0.8, 0.6, 11.0]],
    )
    d["struts"]["part1"] = {
        "mass": 12.0,
        "com_from_platform_joint": 0.65,
        "inertia_axial": 0.3,
        "inertia_normal": 1.2,
    }
    d["struts"]["part2"] = {
        "mass": 35.0,
        "com_from_base_joint": 0.9,
        "inertia_axial": 0.8,
        "inertia_normal": 4.2,
    }
    if random_axes:
        rng = np.random.default_rng(7)
        d["struts"]["u_axes"] = rng.normal(size=(6, 3)).tolist()  # normalised on load
    return d


def _machines():
    out = {}
    for j in ("SS", "US", "SU"):
        out[f"default-{j}"] = o.ingersoll(j)
        out[f"modified-{j}"] = o.machine_from_dict(_modified_dict(j))
    for j in ("US", "SU"):
        out[f"axes-{j}"] = o.machine_from_dict(_modified_dict(j, random_axes=True))
    mixed = ["SS", "US", "SU", "US", "SU", "SS"]
    out["mixed"] = o.machine_from_dict(_modified_dict(mixed, random_axes=True))
    return out


MACHINES = _machines()
ALL = sorted(MACHINES)


def _rel(a, b) -> float:
    a, b = np.asarray(a), np.asarray(b)
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))


def _traj(q, qd, qdd):
    """q(t) = q + qd t + qdd t^2 / 2 and its derivatives."""

    def at(t):
        return q + qd * t + 0.5 * qdd * t * t, qd + qdd * t, qdd

    return at


# --------------------------------------------------------------------------------------------
# 1. Paper reference cases
# --------------------------------------------------------------------------------------------


def test_eq31():
    lengths = o.ik(o.ingersoll(), Q30)
    assert np.max(np.abs(lengths - EQ31)) < 1e-4


def test_table3():
    m = o.ingersoll()
    q, k, res, hist = o.fk(m, o.ik(m, Q30), Q0_TABLE3, tol=1e-6)
    assert k == 3
    assert len(hist) == 4
    assert res < 1e-6
    assert np.max(np.abs(hist[1] - TABLE3[1])) < 2e-6
    assert np.max(np.abs(hist[2] - TABLE3[2])) < 2e-7
    assert np.max(np.abs(q - Q30)) < 1e-8
    q, k, res, _ = o.fk(m, o.ik(m, Q30), Q0_TABLE3)  # default tol 1e-10
    assert res < 1e-10
    assert np.max(np.abs(q - Q30)) < 1e-10
    with pytest.raises(RuntimeError, match="no convergence"):
        o.fk(m, o.ik(m, Q30), Q0_TABLE3, tol=1e-6, max_iter=2)


def test_home_struts_pull():
    for j in ("SS", "US", "SU"):
        f = o.inverse_dynamics(o.ingersoll(j), o.Q_HOME, np.zeros(6), np.zeros(6))
        assert np.all(f < 0)


def test_machine_dict_roundtrip_and_axes():
    m = o.ingersoll("US")
    b = m.base_points
    u = np.column_stack([b[:, 2], np.zeros(6), -b[:, 0]])
    assert np.allclose(m.u_axes, u / np.linalg.norm(u, axis=1)[:, None])
    m = o.ingersoll("SU")
    a = m.platform_points
    u = np.column_stack([-a[:, 1], a[:, 0], np.zeros(6)])
    assert np.allclose(m.u_axes, u / np.linalg.norm(u, axis=1)[:, None])
    assert np.allclose(np.linalg.norm(MACHINES["axes-US"].u_axes, axis=1), 1.0)
    d = o.ingersoll_dict("US")
    del d["struts"]["u_axes"]
    with pytest.raises(ValueError, match="u_axes"):
        o.machine_from_dict(d)


# --------------------------------------------------------------------------------------------
# 2-3. Jacobians, accelerations, Euler-angle rates
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("q", [Q30, Q1, o.Q_HOME])
def test_jacobian_inv_fd(q):
    m = MACHINES["modified-SS"]
    h = 1e-6
    fd = np.column_stack([(o.ik(m, q + h * e) - o.ik(m, q - h * e)) / (2 * h) for e in np.eye(6)])
    assert np.max(np.abs(o.jacobian_inv(m, q) - fd)) < 1e-8


def test_jacobian_inv_dot_and_lddot():
    m = o.ingersoll()
    h = 1e-6
    fd = (o.jacobian_inv(m, Q1 + h * QD1) - o.jacobian_inv(m, Q1 - h * QD1)) / (2 * h)
    jd = o.jacobian_inv_dot(m, Q1, QD1)
    assert np.max(np.abs(jd - fd)) < 1e-8
    ldd = o.strut_accelerations(m, Q1, QD1, QDD1)
    assert np.max(np.abs(ldd - (o.jacobian_inv(m, Q1) @ QDD1 + jd @ QD1))) < 1e-12
    # and against the second derivative of l(q(t))
    at = _traj(Q1, QD1, QDD1)
    h = 1e-4
    fd2 = (o.ik(m, at(h)[0]) - 2 * o.ik(m, Q1) + o.ik(m, at(-h)[0])) / h**2
    assert np.max(np.abs(ldd - fd2)) < 1e-6
    assert np.allclose(o.strut_velocities(m, Q1, QD1), o.jacobian_inv(m, Q1) @ QD1)


def test_rotation_and_omega_map():
    phi, theta, psi = Q1[3:]
    c, s = np.cos, np.sin
    printed = np.array(  # eq. 3 as printed
        [
            [
                c(psi) * c(phi) - c(theta) * s(phi) * s(psi),
                -s(psi) * c(phi) - c(theta) * s(phi) * c(psi),
                s(theta) * s(phi),
            ],
            [
                c(psi) * s(phi) + c(theta) * c(phi) * s(psi),
                -s(psi) * s(phi) + c(theta) * c(phi) * c(psi),
                -s(theta) * c(phi),
            ],
            [s(psi) * s(theta), c(psi) * s(theta), c(theta)],
        ]
    )
    r = o.rotation(phi, theta, psi)
    assert np.max(np.abs(r - printed)) < 1e-15
    assert np.max(np.abs(r @ r.T - np.eye(3))) < 1e-15
    h = 1e-6
    e = Q1[3:]
    ed = QD1[3:]
    rdot = (o.rotation(*(e + h * ed)) - o.rotation(*(e - h * ed))) / (2 * h)
    w = rdot @ r.T
    w_vec = np.array([w[2, 1], w[0, 2], w[1, 0]])
    assert np.max(np.abs(w - (-w.T))) < 1e-8
    assert np.max(np.abs(w_vec - o.omega_map(phi, theta) @ ed)) < 1e-9
    tdot = (o.omega_map(*(e[:2] + h * ed[:2])) - o.omega_map(*(e[:2] - h * ed[:2]))) / (2 * h)
    assert np.max(np.abs(tdot - o.omega_map_dot(phi, theta, ed[0], ed[1]))) < 1e-9


# --------------------------------------------------------------------------------------------
# 4. Strut angular velocities / accelerations
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("name", ALL)
def test_strut_angular(name):
    m = MACHINES[name]
    w_i, a_i = o.strut_angular(m, Q1, QD1, QDD1)
    # agrees with the paper's eqs. 37-50 (+ the corrections of docs/model.md)
    w_p, a_p = o.strut_angular_paper(m, Q1, QD1, QDD1)
    assert np.max(np.abs(w_i - w_p)) < 1e-13
    assert np.max(np.abs(a_i - a_p)) < 1e-12
    # eq. 34: adot_i = omega_i x l_i n_i + ldot_i n_i
    st = _state(m, Q1, QD1, QDD1)
    adot = np.cross(w_i, st.length[:, None] * st.n) + st.ldot[:, None] * st.n
    assert np.max(np.abs(adot - st.adot)) < 1e-14
    # joint constraints
    d = o.inverse_dynamics_details(m, Q1, QD1, QDD1)
    c, w = d["c"], st.omega
    for i, j in enumerate(m.joints):
        if j == "SS":
            assert abs(w_i[i] @ st.n[i]) < 1e-15
            assert abs(a_i[i] @ st.n[i]) < 1e-14
        elif j == "US":
            assert abs(w_i[i] @ c[i]) < 1e-15
            assert abs(np.linalg.norm(c[i]) - 1) < 1e-14
            assert abs(m.u_axes[i] @ c[i]) < 1e-15
        else:
            assert abs((w_i[i] - w) @ c[i]) < 1e-15
            assert abs((st.R @ m.u_axes[i]) @ c[i]) < 1e-15
    # alpha_i = d omega_i / dt along q(t) = q + qd t + qdd t^2/2
    at = _traj(Q1, QD1, QDD1)
    h = 1e-5
    wp = o.strut_angular(m, *at(h))[0]
    wm = o.strut_angular(m, *at(-h))[0]
    assert np.max(np.abs((wp - wm) / (2 * h) - a_i)) < 1e-8
    # part accelerations = second derivatives of the part COM positions
    a1, a2 = o.part_accelerations(m, Q1, QD1, QDD1)

    def coms(t):
        s = _state(m, at(t)[0])
        return (
            m.base_points + (s.length - m.l1)[:, None] * s.n,
            m.base_points + m.l2 * s.n,
        )

    h = 1e-4
    p1p, p2p = coms(h)
    p10, p20 = coms(0.0)
    p1m, p2m = coms(-h)
    assert np.max(np.abs((p1p - 2 * p10 + p1m) / h**2 - a1)) < 1e-6
    assert np.max(np.abs((p2p - 2 * p20 + p2m) / h**2 - a2)) < 1e-6


def test_us_axial_rotation_small_for_default():
    """The built-in U axes are nearly normal to the struts (docs/machine-file.md,
    "Universal-joint axes")."""
    w_ss = o.strut_angular(o.ingersoll("SS"), Q1, QD1, QDD1)[0]
    w_us = o.strut_angular(o.ingersoll("US"), Q1, QD1, QDD1)[0]
    diff = np.max(np.abs(w_us - w_ss)) / np.max(np.abs(w_ss))
    assert 0 < diff < 0.05


# --------------------------------------------------------------------------------------------
# 5. Power balance and Lagrange's equations
# --------------------------------------------------------------------------------------------


def _sin_traj(q0, amp, w, p):
    def at(t):
        s = np.sin(w * t + p)
        c = np.cos(w * t + p)
        return q0 + amp * s, amp * w * c, -amp * w * w * s

    return at


def _power_error(m, at, times, h=1e-3):
    errs, powers = [], []
    for t in times:
        q, qd, qdd = at(t)
        power = o.inverse_dynamics(m, q, qd, qdd) @ o.strut_velocities(m, q, qd)

        def e(tt):
            return sum(o.energy(m, *at(tt)[:2]))

        de = (e(t - 2 * h) - 8 * e(t - h) + 8 * e(t + h) - e(t + 2 * h)) / (12 * h)
        errs.append(power - de)
        powers.append(power)
    return float(np.max(np.abs(errs)) / np.max(np.abs(powers)))


POWER_TRAJ = _sin_traj(
    o.Q_HOME + np.array([0.01, 0.02, -0.01, 0.03, 0.02, -0.02]),
    np.array([0.05, 0.04, 0.05, 0.05, 0.04, 0.05]),
    np.array([2.1, 2.9, 1.7, 3.3, 2.5, 3.7]),
    np.array([0.3, 1.1, 2.0, 0.7, 1.9, 2.6]),
)
POWER_TIMES = np.linspace(0.0, 2.0, 9)


@pytest.mark.parametrize("name", ALL)
@pytest.mark.parametrize("gravity", [True, False])
def test_power_balance(name, gravity):
    m = MACHINES[name]
    if not gravity:
        m = o.with_gravity(m, np.zeros(3))
    err = _power_error(m, POWER_TRAJ, POWER_TIMES)
    assert err < 1e-6, err


def test_mass_matrix_from_kinetic_energy():
    """0.5 qd^T M qd equals the kinetic energy computed from the body velocities."""
    rng = np.random.default_rng(3)
    for name in ALL:
        m = MACHINES[name]
        mm = o.mass_matrix(m, Q1)
        for _ in range(3):
            qd = rng.normal(size=6)
            kin = o.energy(m, Q1, qd)[0]
            assert abs(0.5 * qd @ mm @ qd - kin) < 1e-10 * kin


@pytest.mark.parametrize("name", ALL)
def test_lagrange(name):
    """G = dV/dq and N = dM/dt qd - d(0.5 qd^T M qd)/dq (Lagrange), by finite differences."""
    m = MACHINES[name]
    h = 1e-5
    eye = np.eye(6)
    grad_v = np.array(
        [(o.energy(m, Q1 + h * e, QD1)[1] - o.energy(m, Q1 - h * e, QD1)[1]) / (2 * h) for e in eye]
    )
    g = o.gravity_forces(m, Q1)
    assert _rel(g, grad_v) < 1e-7
    grad_t = np.array(
        [(o.energy(m, Q1 + h * e, QD1)[0] - o.energy(m, Q1 - h * e, QD1)[0]) / (2 * h) for e in eye]
    )
    mdot = (o.mass_matrix(m, Q1 + h * QD1) - o.mass_matrix(m, Q1 - h * QD1)) / (2 * h)
    coriolis = mdot @ QD1 - grad_t
    n = o.bias_forces(m, Q1, QD1) - g
    assert _rel(n, coriolis) < 1e-6


# --------------------------------------------------------------------------------------------
# 6. Mass matrix, forward dynamics, eq. 75
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("name", ALL)
def test_mass_matrix_and_forward_dynamics(name):
    m = MACHINES[name]
    mm = o.mass_matrix(m, Q1)
    assert np.max(np.abs(mm - mm.T)) < 1e-10 * np.max(np.abs(mm))
    assert np.min(np.linalg.eigvalsh(mm)) > 0
    f = o.inverse_dynamics(m, Q1, QD1, QDD1)
    assert np.max(np.abs(o.forward_dynamics(m, Q1, QD1, f) - QDD1)) < 1e-9
    tau = o.cartesian_forces(m, Q1, QD1, QDD1)
    assert _rel(o.cartesian_forces_eq75(m, Q1, QD1, QDD1), tau) < 1e-12
    assert _rel(mm @ QDD1 + o.bias_forces(m, Q1, QD1), tau) < 1e-12


@pytest.mark.parametrize("name", ALL)
def test_reactions(name):
    """Force balance of the whole machine and moment balance of each strut about b_i."""
    m = MACHINES[name]
    d = o.inverse_dynamics_details(m, Q1, QD1, QDD1)
    st = _state(m, Q1, QD1, QDD1)
    a1, a2 = o.part_accelerations(m, Q1, QD1, QDD1)
    r = st.R @ m.platform_com
    xg = QDD1[:3] + np.cross(st.alpha, r) + np.cross(st.omega, np.cross(st.omega, r))
    g = m.gravity
    total = d["R_b"].sum(axis=0) + (m.platform_mass + 6 * (m.m1 + m.m2)) * g
    rate = m.platform_mass * xg + (m.m1 * a1 + m.m2 * a2).sum(axis=0)
    assert np.max(np.abs(total - rate)) < 1e-9 * np.max(np.abs(rate))
    # R_a is normal + axial; the normal part is orthogonal to n_i; moment about n_i for SS is 0
    assert np.max(np.abs(np.einsum("ij,ij->i", d["Fn"], st.n))) < 1e-10
    assert np.allclose(d["R_a"], d["Fn"] + d["fa"][:, None] * st.n)
    for i, j in enumerate(m.joints):
        if j == "SS":
            assert d["m"][i] == 0.0
            assert np.all(d["c"][i] == 0.0)


# --------------------------------------------------------------------------------------------
# 7. Actuator dynamics (section 9): drive constants, eq. 86 vs eq. 90, power balance
# --------------------------------------------------------------------------------------------

# Every actuator number changed, a gear (n != 1) and K_b != K_t.
DRIVE_ACTUATOR = {
    "screw_pitch": 0.005,
    "gear_ratio": 3.0,
    "screw_inertia": 2.0e-3,
    "motor_inertia": 3.0e-4,
    "screw_damping": 2.0e-3,
    "motor_damping": 1.0e-3,
    "torque_constant": 0.8,
    "back_emf_constant": 0.6,
    "resistance": 0.7,
    "inductance": 3.0e-3,
}


def _drive_machines():
    out = {}
    for j in ("SS", "US", "SU"):
        out[f"default-{j}"] = o.ingersoll(j)
        d = _modified_dict(j)
        d["actuator"] = dict(DRIVE_ACTUATOR)
        out[f"drive-{j}"] = o.machine_from_dict(d)
    d = _modified_dict(["SS", "US", "SU", "US", "SU", "SS"], random_axes=True)
    d["actuator"] = dict(DRIVE_ACTUATOR)
    out["drive-mixed"] = o.machine_from_dict(d)
    return out


DRIVE_MACHINES = _drive_machines()
DRIVE_ALL = sorted(DRIVE_MACHINES)


def _drive_states(n, seed):
    """States near home (q +-0.2, qd +-0.3, i +-5 A) and voltages +-20 V."""
    rng = np.random.default_rng(seed)
    q = o.Q_HOME + rng.uniform(-0.2, 0.2, (n, 6))
    qd = rng.uniform(-0.3, 0.3, (n, 6))
    i = rng.uniform(-5.0, 5.0, (n, 6))
    v = rng.uniform(-20.0, 20.0, (n, 6))
    return np.hstack([q, qd, i]), v


def test_drive_machine_dict():
    a = DRIVE_MACHINES["drive-SS"].actuator
    assert a["n"] == 3.0 and a["K_t"] == 0.8 and a["K_b"] == 0.6 and a["p"] == 0.005
    d = o.ingersoll_dict()
    del d["actuator"]
    m = o.machine_from_dict(d)
    assert m.actuator is None
    with pytest.raises(ValueError, match="actuator"):
        o.drive_constants(m)
    d = o.ingersoll_dict()
    d["actuator"]["inductance"] = 0.0
    with pytest.raises(ValueError, match="L must be > 0"):
        o.machine_from_dict(d)
    d = o.ingersoll_dict()
    d["orientation"] = "xyz"
    with pytest.raises(ValueError, match="z-x-z"):
        o.machine_from_dict(d)


@pytest.mark.parametrize("name", ["default-SS", "drive-SS"])
def test_drive_constants_from_power(name):
    """Eqs. 83-85 re-derived from the power balance of one drive,
    tau_m theta_m dot = d/dt(J_m theta_m dot^2 / 2 + J_s theta_s dot^2 / 2)
                        + b_m theta_m dot^2 + b_s theta_s dot^2 + F ldot,
    theta_s = 2 pi l / p, theta_m = n theta_s, along l(t) = l0 + l1 t + l2 t^2 (central
    differences are exact for these polynomials, up to rounding, so h need not be small)."""
    m = DRIVE_MACHINES[name]
    a = m.actuator
    c = o.drive_constants(m)
    rng = np.random.default_rng(11)
    h = 0.25
    worst = 0.0
    for _ in range(40):
        l0, l1, l2 = 3.2 + 0.5 * rng.uniform(-1, 1), rng.uniform(-0.3, 0.3), rng.uniform(-2, 2)
        force = rng.uniform(-3000.0, 3000.0)
        t = rng.uniform(-1.0, 1.0)
        if abs(l1 + 2 * l2 * t) < 0.05:  # tau_m = power / theta_m dot
            continue

        def angles(tt):
            theta_s = 2 * np.pi * (l0 + l1 * tt + l2 * tt * tt) / a["p"]
            return a["n"] * theta_s, theta_s

        def speeds(tt):
            (mp, sp), (mm, sm) = angles(tt + h), angles(tt - h)
            return (mp - mm) / (2 * h), (sp - sm) / (2 * h)

        def kinetic(tt):
            wm, ws = speeds(tt)
            return 0.5 * a["J_m"] * wm**2 + 0.5 * a["J_s"] * ws**2

        wm, ws = speeds(t)
        ldot = l1 + 2 * l2 * t
        power = (
            (kinetic(t + h) - kinetic(t - h)) / (2 * h)
            + a["b_m"] * wm**2
            + a["b_s"] * ws**2
            + force * ldot
        )
        tau_power = power / wm
        tau_82 = c["M_a"] * 2 * l2 + c["V_a"] * ldot + c["K_a"] * force  # eq. 82
        worst = max(worst, abs(tau_power - tau_82) / abs(tau_82))
    assert worst < 1e-9, worst


def test_drive_constants_values():
    c = o.drive_constants(o.ingersoll())
    # p = 0.01, n = 1, J_s + J_m = b_s + b_m = 1.5e-3 (the [actuator] table of the annotated
    # file in docs/machine-file.md)
    assert abs(c["M_a"] - 2 * np.pi / 0.01 * 1.5e-3) < 1e-15
    assert abs(c["V_a"] - 2 * np.pi / 0.01 * 1.5e-3) < 1e-15
    assert abs(c["K_a"] - 0.01 / (2 * np.pi)) < 1e-18


@pytest.mark.parametrize("name", DRIVE_ALL)
def test_drive_eq86_equals_eq90(name):
    """qdd from the Cartesian form (eq. 90) = qdd from the joint-space form (eq. 86), and
    lddot = Jinv qdd + dJinv/dt qd solves eq. 86."""
    m = DRIVE_MACHINES[name]
    xs, vs = _drive_states(6, 12)
    for x, v in zip(xs, vs):
        xd = o.state_derivative(m, x, v)
        xj = o.state_derivative_joint(m, x, v)
        assert np.array_equal(xd[:6], x[6:12])
        assert np.array_equal(xd[12:], xj[12:])
        assert _rel(xj[6:12], xd[6:12]) < 1e-12
        q, qd, i = x[:6], x[6:12], x[12:]
        tau_m = m.actuator["K_t"] * i
        Mc, Nc, Gc = o.drive_terms_cartesian(m, q, qd)
        assert _rel(Mc @ xd[6:12] + Nc + Gc, tau_m) < 1e-12
        Mj, Nj, Gj = o.drive_terms_joint(m, q, qd)
        lddot = o.strut_accelerations(m, q, qd, xd[6:12])
        assert _rel(Mj @ lddot + Nj + Gj, tau_m) < 1e-12


@pytest.mark.parametrize("name", DRIVE_ALL)
def test_drive_newton_euler(name):
    """Eq. 82 with F from the Newton-Euler inverse dynamics (eq. 72) at the qdd of eq. 90:
    tau_m = M_a lddot + V_a ldot + K_a F, strut by strut."""
    m = DRIVE_MACHINES[name]
    c = o.drive_constants(m)
    xs, vs = _drive_states(4, 13)
    for x, v in zip(xs, vs):
        q, qd, i = x[:6], x[6:12], x[12:]
        qdd = o.state_derivative(m, x, v)[6:12]
        forces = o.inverse_dynamics(m, q, qd, qdd)
        ldot = o.strut_velocities(m, q, qd)
        lddot = o.strut_accelerations(m, q, qd, qdd)
        tau_82 = c["M_a"] * lddot + c["V_a"] * ldot + c["K_a"] * forces
        assert _rel(tau_82, m.actuator["K_t"] * i) < 1e-11


@pytest.mark.parametrize("name", DRIVE_ALL)
def test_drive_rest(name):
    """At rest, the holding currents i0 = K_a F / K_t with F = inverse_dynamics(q, 0, 0) and
    the voltages v0 = R i0 make (q, 0, i0) an equilibrium: xdot = 0."""
    m = DRIVE_MACHINES[name]
    a = m.actuator
    c = o.drive_constants(m)
    zero = np.zeros(6)
    for q in (o.Q_HOME, Q1):
        i0 = c["K_a"] * o.inverse_dynamics(m, q, zero, zero) / a["K_t"]
        xd = o.state_derivative(m, np.concatenate([q, zero, i0]), a["R"] * i0)
        assert np.max(np.abs(xd[6:12])) < 1e-12
        assert np.max(np.abs(xd[12:])) < 1e-9 * np.max(np.abs(a["R"] * i0)) / a["L"]


def _drive_power_error(m, x, v, h=1e-3):
    xd = o.state_derivative(m, x, v)

    def e(s):
        return o.drive_energy(m, x + s * h * xd)

    de = (e(-2) - 8 * e(-1) + 8 * e(1) - e(2)) / (12 * h)
    a = m.actuator
    q, qd, i = x[:6], x[6:12], x[12:]
    wm = o.motor_speeds(m, q, qd)
    scale = abs(v) @ abs(i) + a["R"] * i @ i + a["b_m"] * wm @ wm
    return abs(de - o.drive_power_sources(m, x, v)) / scale


@pytest.mark.parametrize("name", DRIVE_ALL)
def test_drive_power_balance(name):
    """The coupled system of Fig. 7 conserves energy: d/dt(rigid-body T + V + rotor kinetic
    energy + L i^2 / 2), the derivative taken along xdot from eq. 90, equals
    v.i - R i^2 - b_m theta_m dot^2 - b_s theta_s dot^2 + (K_t - K_b) i.theta_m dot. The energy
    comes from the body velocities, not from M, so this checks eqs. 82-96 as a whole."""
    m = DRIVE_MACHINES[name]
    xs, vs = _drive_states(5, 14)
    worst = max(_drive_power_error(m, x, v) for x, v in zip(xs, vs))
    assert worst < 1e-8, worst
