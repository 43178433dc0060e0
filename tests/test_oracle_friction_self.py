"""Self-checks of the oracle's joint friction (paper section 10, eqs. 97-111, with the project's
model: tests/oracle/friction.py). These do not involve the Rust implementation.

Single joint: the geometry of eqs. 98-106 and the sign of eq. 102 against the contact point,
independence from the reference axis of eq. 103, continuity at the clamp (no root of eq. 106)
and at the edge of the slip band, dissipation. Whole machine: dissipation
(F_fric - F_0) . ldot = -sum tau . omega_r >= 0, eq. 108 and the virtual-work form against the
difference of the generalized forces, FD(ID) round trips, mu = 0 giving exactly the
frictionless numbers, the energy balance of the drive-coupled system with friction.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import oracle as o
from oracle.friction import _joint_torques, _spherical_ends
from test_oracle_selfcheck import _modified_dict

MU, RADIUS = 0.1, 0.025  # the paper's mu, the built-in machine's ball radius (docs/machine-file.md)
MIXED = ("US", "SS", "SU", "SU", "US", "SS")


def _friction_dict(joints, table: dict | None = None, odd: bool = False) -> dict:
    """The default machine with a friction table; `odd`: with every mass property changed,
    gravity off-axis and generic U axes (the oracle's own modified machine)."""
    if odd:
        has_u = "u_axes" in o.ingersoll_dict(joints)["struts"]
        d = _modified_dict(joints, random_axes=has_u)
    else:
        d = o.ingersoll_dict(joints)
    d["friction"] = {"coefficient": MU, "ball_radius": RADIUS} if table is None else table
    return d


MACHINES = {
    "SS": o.machine_from_dict(_friction_dict("SS")),
    "US": o.machine_from_dict(_friction_dict("US")),
    "SU": o.machine_from_dict(_friction_dict("SU")),
    "odd-mixed": o.machine_from_dict(_friction_dict(list(MIXED), odd=True)),
    # A wide slip band, a large mu and ball: most joints inside the regularisation band.
    "band-SU": o.machine_from_dict(
        _friction_dict(
            "SU",
            {"coefficient": 0.4, "ball_radius": 0.05, "slip_band": 0.5, "tolerance": 1e-12},
        )
    ),
}


def _states(n: int, seed: int, speed: float = 1.0):
    rng = np.random.default_rng(seed)
    q = o.Q_HOME + 0.2 * rng.uniform(-1, 1, (n, 6))
    qd = speed * rng.uniform(-1, 1, (n, 6))
    qdd = rng.uniform(-2, 2, (n, 6))
    return q, qd, qdd


def _random_joint(rng: np.random.Generator):
    """A random reaction (magnitudes over 6 decades), unit screw axis, mu, r."""
    R = rng.normal(size=3) * 10.0 ** rng.uniform(-2, 4)
    s = rng.normal(size=3)
    s /= np.linalg.norm(s)
    mu = float(rng.choice([0.02, 0.1, 0.3, 1.0, 3.0]))
    return R, s, mu, float(rng.uniform(0.005, 0.05))


def _unit(v) -> np.ndarray:
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v)


# --------------------------------------------------------------------------------------------
# One joint
# --------------------------------------------------------------------------------------------


def test_eq102_sign_and_geometry() -> None:
    """R = F_vec + N_vec (eq. 98), F_vec normal to s and to N_vec, |F_vec| = F by eq. 100 (or
    the clamp), and eq. 102 as printed is the moment about the ball's centre of F_vec applied at
    the contact point rho = -r N_vec / |N_vec| (where the socket pushes the ball towards its
    centre): tau = rho x F_vec = rho x R. The chosen root solves eq. 105, is eq. 106's "+" root
    in the right-handed frame (u, v, s), and opposes the slip; the other root does not."""
    rng = np.random.default_rng(97)
    n_clamped = 0
    for _ in range(3000):
        R, s, mu, r = _random_joint(rng)
        c = o.coulomb_friction(R, s, mu, r)
        f_vec, n_vec, tau = c["F_vec"], c["N_vec"], c["tau"]
        scale = float(np.linalg.norm(R))
        u, v = c["u"], c["v"]
        assert abs(u @ s) < 1e-15 and abs(v @ s) < 1e-15 and abs(u @ v) < 1e-15
        assert np.linalg.norm(np.cross(u, v) - s) < 1e-15  # right-handed (eq. 103)
        assert np.linalg.norm(f_vec + n_vec - R) <= 1e-15 * scale  # eq. 98
        assert abs(f_vec @ s) <= 1e-14 * scale
        assert abs(f_vec @ n_vec) <= 1e-14 * scale * scale
        assert abs(np.linalg.norm(f_vec) - c["F"]) <= 1e-14 * scale
        assert abs(np.linalg.norm(n_vec) - c["N"]) <= 1e-14 * scale
        rho = -r * n_vec / np.linalg.norm(n_vec)
        assert np.linalg.norm(tau - np.cross(rho, f_vec)) <= 1e-14 * r * scale
        assert np.linalg.norm(tau - np.cross(rho, R)) <= 1e-14 * r * scale
        assert abs(np.linalg.norm(tau) - r * c["F"]) <= 1e-14 * r * scale  # |tau| = r F
        ru, rv, f = c["R_u"], c["R_v"], c["F"]
        assert abs(ru * math.cos(c["theta"]) + rv * math.sin(c["theta"]) - f) <= 1e-14 * scale
        if c["clamped"]:
            n_clamped += 1
            r_s = float(R @ s)
            assert math.hypot(ru, rv) < mu * abs(r_s)  # inside the friction cone about s
            assert abs(f - math.hypot(ru, rv)) <= 1e-15 * scale
            assert abs(c["N"] - abs(r_s)) <= 1e-13 * scale  # N_vec = R_s s
            assert abs(tau @ s) <= 1e-14 * r * scale  # roots coincide: no torque about s
            assert abs(c["roots"][0] - c["roots"][1]) < 1e-7  # acos near 1: sqrt of rounding
            continue
        assert abs(f - mu / math.sqrt(1 + mu * mu) * scale) <= 1e-14 * scale  # eq. 100
        assert abs(c["N"] - scale / math.sqrt(1 + mu * mu)) <= 1e-14 * scale  # eq. 101
        assert abs(f - mu * c["N"]) <= 1e-14 * scale  # eq. 99
        assert tau @ s < 0.0
        # Eq. 106 as printed, "+" sign: the same angle (where R_u + F is not ~ 0).
        if abs(ru + f) > 1e-6 * scale:
            th = 2.0 * math.atan((rv + math.sqrt(ru * ru + rv * rv - f * f)) / (ru + f))
            assert abs(math.remainder(th - c["theta"], 2 * math.pi)) < 1e-9
        # The other root: the same |F|, also solves eq. 105, but its torque drives the slip.
        other = c["roots"][1] if c["theta"] == c["roots"][0] else c["roots"][0]
        f_other = f * (math.cos(other) * u + math.sin(other) * v)
        assert abs(ru * math.cos(other) + rv * math.sin(other) - f) <= 1e-14 * scale
        assert -(r / c["N"]) * np.cross(R, f_other) @ s > 0.0
    assert 100 < n_clamped < 2900  # both branches were exercised


def test_zero_torque_cases() -> None:
    z = np.array([0.0, 0.0, 1.0])
    for R in ([0.0, 0.0, 0.0], [0.0, 0.0, 250.0], [0.0, 0.0, -3.0]):  # R = 0 or R_u = R_v = 0
        np.testing.assert_array_equal(o.coulomb_friction(R, z, MU, RADIUS)["tau"], np.zeros(3))
    s = _unit([0.3, -0.2, 0.9])
    for R in (250.0 * s, -3.0 * s):  # R_u, R_v of rounding size
        tau = o.coulomb_friction(R, s, MU, RADIUS)["tau"]
        assert np.linalg.norm(tau) <= 1e-15 * RADIUS * np.linalg.norm(R)
    R = np.array([100.0, -20.0, 40.0])
    np.testing.assert_array_equal(o.friction_torque(R, np.zeros(3), MU, RADIUS), np.zeros(3))
    np.testing.assert_array_equal(o.friction_torque(R, s, 0.0, RADIUS), np.zeros(3))


def test_clamp_is_the_friction_cone() -> None:
    """No real root of eq. 106 (R_u^2 + R_v^2 < F^2) exactly when R lies inside the cone of
    half-angle atan(mu) about +-s; there F = |R_u u + R_v v| and N_vec = R_s s (the contact is
    on the screw axis: no torque about s)."""
    rng = np.random.default_rng(106)
    s = _unit([0.2, 0.5, -0.8])
    for _ in range(500):
        R = rng.normal(size=3) * 100.0
        mu = float(rng.uniform(0.05, 2.0))
        c = o.coulomb_friction(R, s, mu, RADIUS)
        r_s = float(R @ s)
        in_cone = math.hypot(c["R_u"], c["R_v"]) < mu * abs(r_s)
        assert c["clamped"] == in_cone
        if in_cone:
            assert np.linalg.norm(c["N_vec"] - r_s * s) <= 1e-13 * np.linalg.norm(R)


def test_independent_of_the_reference_axis() -> None:
    """The torque does not depend on the reference axis k of eq. 103, also when s is (nearly)
    parallel to k = Z (where eq. 103 is undefined and screw_frame switches axis)."""
    rng = np.random.default_rng(103)
    worst = 0.0
    axes = [(0, 0, 1), (1, 0, 0), (0, 1, 0), (0.3, -0.8, 0.5), (-1, 2, 0.1)]
    cases = [_random_joint(rng) for _ in range(300)]
    # s nearly along +-Z, at angles 0 .. 0.2 rad (across the switch at asin(0.1)).
    for delta in (0.0, 1e-14, 1e-10, 1e-6, 1e-3, 0.05, 0.0999, 0.1001, 0.2):
        for sign in (1.0, -1.0):
            R, _, mu, r = _random_joint(rng)
            s = _unit([delta * math.cos(1.1), delta * math.sin(1.1), sign])
            cases.append((R, s, mu, r))
            cases.append((np.array([30.0, -40.0, 2.0]), s, 0.3, RADIUS))
    for R, s, mu, r in cases:
        taus = [o.coulomb_friction(R, s, mu, r, ref_axis=k)["tau"] for k in axes]
        scale = r * mu / math.sqrt(1 + mu * mu) * np.linalg.norm(R)  # r F
        for t in taus[1:]:
            worst = max(worst, float(np.linalg.norm(t - taus[0])) / scale)
        # friction_torque passes ref_axis through; the default is Z.
        t_default = o.friction_torque(R, 2.0 * s, mu, r)
        t_other = o.friction_torque(R, 2.0 * s, mu, r, ref_axis=(0.3, -0.8, 0.5))
        worst = max(worst, float(np.linalg.norm(t_default - t_other)) / scale)
    # Worst seen ~2e-14 (relative to r F). Only right at the clamp's edge could acos(F/rho)
    # amplify rounding (derivative 1/sqrt(1 - x^2)); the continuity test covers that region.
    assert worst < 1e-12, worst


def test_reference_axis_away_from_the_clamp_edge_to_rounding() -> None:
    rng = np.random.default_rng(1031)
    worst = 0.0
    for _ in range(500):
        R, s, mu, r = _random_joint(rng)
        c = o.coulomb_friction(R, s, mu, r)
        if c["clamped"] or math.hypot(c["R_u"], c["R_v"]) < 1.01 * c["F"]:
            continue
        t = o.coulomb_friction(R, s, mu, r, ref_axis=rng.normal(size=3))["tau"]
        worst = max(worst, float(np.linalg.norm(t - c["tau"]) / (r * c["F"])))
    assert worst < 1e-13, worst


def test_continuous_across_the_clamp_boundary() -> None:
    """At the cone's edge (R_u^2 + R_v^2 = mu^2 R_s^2) both roots coincide: the torque is
    continuous; its jump over a relative distance delta shrinks like sqrt(delta) (acos)."""
    rng = np.random.default_rng(100)
    for _ in range(50):
        s = _unit(rng.normal(size=3))
        u, v = o.screw_frame(s)
        mu = float(rng.uniform(0.05, 1.5))
        r_s = float(rng.uniform(-1000.0, 1000.0))
        phi = float(rng.uniform(-math.pi, math.pi))
        prev = math.inf
        for delta in (1e-2, 1e-4, 1e-6, 1e-8, 1e-10, 1e-12):
            pair = []
            for side in (1.0 - delta, 1.0 + delta):
                rho = mu * abs(r_s) * side
                R = rho * (math.cos(phi) * u + math.sin(phi) * v) + r_s * s
                pair.append(o.coulomb_friction(R, s, mu, RADIUS))
            assert pair[0]["clamped"] and not pair[1]["clamped"]
            scale = RADIUS * pair[1]["F"]
            jump = float(np.linalg.norm(pair[0]["tau"] - pair[1]["tau"])) / scale
            assert jump < 5.0 * math.sqrt(delta) + 1e-7, (delta, jump)
            assert jump < prev or jump < 1e-7
            prev = jump


def test_slip_band() -> None:
    """tau = g(|omega_r| / eps) tau_Coulomb, g(x) = x (2 - x) below 1: continuous with a
    continuous slope at the band's edge (g(1 -+ d) = 1 - d^2), linear at zero slip."""
    assert o.slip_weight(0.0) == 0.0 and o.slip_weight(1.0) == 1.0 and o.slip_weight(7.0) == 1.0
    xs = np.linspace(0.0, 1.0, 1001)
    g = np.array([o.slip_weight(x) for x in xs])
    assert np.all(np.diff(g) > 0)
    rng = np.random.default_rng(1001)
    for _ in range(100):
        R, s, mu, r = _random_joint(rng)
        eps = float(10.0 ** rng.uniform(-4, 0))
        full = o.coulomb_friction(R, s, mu, r)["tau"]
        for x in (1e-9, 0.01, 0.3, 0.99, 1.0, 1.5):
            got = o.friction_torque(R, x * eps * s, mu, r, eps=eps)
            expected = (x * (2 - x) if x < 1 else 1.0) * full
            assert np.linalg.norm(got - expected) <= 1e-14 * np.linalg.norm(full) + 1e-300
        for delta in (1e-3, 1e-6):
            lo = o.friction_torque(R, (1 - delta) * eps * s, mu, r, eps=eps)
            hi = o.friction_torque(R, (1 + delta) * eps * s, mu, r, eps=eps)
            jump = float(np.linalg.norm(hi - lo))
            assert jump <= (1.01 * delta * delta + 1e-14) * np.linalg.norm(full)


def test_every_joint_torque_dissipates() -> None:
    """tau . omega_r <= 0 on random (R, omega_r), slips inside and outside the band."""
    rng = np.random.default_rng(1000)
    worst = -math.inf
    strictly = 0
    for _ in range(5000):
        R, s, mu, r = _random_joint(rng)
        omega_r = s * 10.0 ** rng.uniform(-5, 1)
        tau = o.friction_torque(R, omega_r, mu, r)
        p = float(tau @ omega_r)
        scale = float(np.linalg.norm(tau) * np.linalg.norm(omega_r))
        if scale > 0:
            worst = max(worst, p / scale)
        strictly += p < 0
    # In the clamp tau . s is zero up to rounding (~1e-16 relative, either sign).
    assert worst <= 1e-14, worst
    assert strictly > 4000


# --------------------------------------------------------------------------------------------
# Whole machine
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("name", sorted(MACHINES))
def test_machine_friction_identities(name: str) -> None:
    """At the fixed point: dissipation (F - F_0) . ldot = -sum tau . omega_r >= 0, eq. 108 and
    the virtual-work form equal tau - tau_0, slips from the strut kinematics, axial residual."""
    m = MACHINES[name]
    q, qd, qdd = _states(40, 11)
    qd[:10] *= 1e-3  # slips in the default band (1e-3 rad/s)
    at_a, at_b = _spherical_ends(m)
    ss = np.array([j == "SS" for j in m.joints])
    for k in range(len(q)):
        d = o.inverse_dynamics_details(m, q[k], qd[k], qdd[k], friction=True)
        tau0 = o.cartesian_forces(m, q[k], qd[k], qdd[k])
        t_f = d["tau"] - tau0
        scale_f = float(np.max(np.abs(t_f)))
        assert scale_f > 0
        # tau - tau_0 is a difference of ~4e3 N numbers: compare on the scale of tau too.
        tol = 1e-12 * max(scale_f, 1e-3 * float(np.max(np.abs(tau0))))
        assert np.max(np.abs(o.friction_forces_eq108(m, q[k], qd[k], qdd[k], d) - t_f)) < tol
        assert np.max(np.abs(o.friction_forces_virtual_work(m, q[k], qd[k], d) - t_f)) < tol
        ldot = o.strut_velocities(m, q[k], qd[k])
        loss = (d["F"] - d["F0"]) @ ldot
        power = o.friction_power(d)
        assert power <= 0.0
        assert abs(loss + power) <= 1e-9 * max(abs(power), 1e-300)
        w_i, _ = o.strut_angular(m, q[k], qd[k], qdd[k])
        omega = o.omega_map(q[k][3], q[k][4]) @ qd[k][3:]
        np.testing.assert_array_equal(d["slip_b"], d["omega_i"])
        assert np.max(np.abs(d["slip_a"] - (w_i - omega))) < 1e-14
        assert np.max(np.abs(d["slip_b"] - w_i)) < 1e-14
        assert np.all(d["tau_a"][~at_a] == 0.0) and np.all(d["tau_b"][~at_b] == 0.0)
        assert np.all(np.linalg.norm(d["tau_a"][at_a], axis=1) > 0)
        n = o.strut_unit_vectors(m, q[k])
        res = np.einsum("ij,ij->i", n, d["tau_a"] + d["tau_b"])
        np.testing.assert_array_equal(d["axial_residual"][~ss], 0.0)
        assert np.all(np.abs(d["axial_residual"][ss] - res[ss]) <= 1e-15)


@pytest.mark.parametrize("name", sorted(MACHINES))
def test_fixed_point(name: str) -> None:
    """The iteration stops by its rule; the torques from the final reactions differ from the
    reported ones by the last step only; a tighter tolerance changes F by next to nothing."""
    m = MACHINES[name]
    fr = m.friction
    tight = o.with_friction(m, **{**fr, "tolerance": 1e-14})
    q, qd, qdd = _states(30, 12)
    iterations = []
    for k in range(len(q)):
        d = o.inverse_dynamics_details(m, q[k], qd[k], qdd[k], friction=True)
        iterations.append(d["iterations"])
        r_max = max(
            np.max(np.linalg.norm(d["R_a"], axis=1)), np.max(np.linalg.norm(d["R_b"], axis=1))
        )
        assert 1 <= d["iterations"] <= fr["max_iterations"]
        assert d["reaction_change"] <= fr["tolerance"] * r_max
        ta, tb = _joint_torques(m, fr, d["R_a"], d["R_b"], d["slip_a"], d["slip_b"])
        t_scale = max(np.max(np.abs(d["tau_a"])), np.max(np.abs(d["tau_b"])))
        assert (
            max(np.max(np.abs(ta - d["tau_a"])), np.max(np.abs(tb - d["tau_b"]))) < 1e-8 * t_scale
        )
        e = o.inverse_dynamics_details(tight, q[k], qd[k], qdd[k], friction=True)
        assert e["iterations"] >= d["iterations"]
        # The distance to the fixed point is of the order of the last step (<= tol |R|).
        assert np.max(np.abs(e["F"] - d["F"])) < 10.0 * fr["tolerance"] * r_max
    assert max(iterations) <= 20, iterations


def test_not_converged_and_missing_table() -> None:
    m = o.with_friction(MACHINES["SS"], coefficient=MU, ball_radius=RADIUS, max_iterations=1)
    q, qd, qdd = _states(1, 13)
    with pytest.raises(o.FrictionNotConvergedError) as info:
        o.inverse_dynamics(m, q[0], qd[0], qdd[0], friction=True)
    assert info.value.iterations == 1
    bare = o.machine_from_dict({k: v for k, v in _friction_dict("SS").items() if k != "friction"})
    assert bare.friction is None
    for call in (
        lambda: o.inverse_dynamics(bare, q[0], qd[0], qdd[0], friction=True),
        lambda: o.forward_dynamics(bare, q[0], qd[0], np.zeros(6), friction=True),
        lambda: o.state_derivative(
            bare, np.zeros(18) + np.r_[o.Q_HOME, np.zeros(12)], np.zeros(6), friction=True
        ),
    ):
        with pytest.raises(ValueError, match="friction"):
            call()
    # Without friction=True the table is not needed.
    o.inverse_dynamics(bare, q[0], qd[0], qdd[0])


def test_friction_table_is_read() -> None:
    m = MACHINES["band-SU"]
    assert dict(m.friction) == {
        "coefficient": 0.4,
        "ball_radius": 0.05,
        "slip_band": 0.5,
        "tolerance": 1e-12,
        "max_iterations": 50,
    }
    assert dict(MACHINES["SS"].friction) == {
        "coefficient": MU,
        "ball_radius": RADIUS,
        **o.FRICTION_DEFAULTS,
    }
    for bad in (
        {"coefficient": -0.1, "ball_radius": RADIUS},
        {"coefficient": MU, "ball_radius": 0.0},
        {"coefficient": MU},
        {"coefficient": MU, "ball_radius": RADIUS, "slip_band": 0.0},
        {"coefficient": MU, "ball_radius": RADIUS, "max_iterations": 2.5},
        {"coefficient": MU, "ball_radius": RADIUS, "bogus": 1.0},
    ):
        with pytest.raises(ValueError, match="friction"):
            o.machine_from_dict(_friction_dict("SS", bad))


@pytest.mark.parametrize("name", sorted(MACHINES))
def test_forward_dynamics_inverts_inverse_dynamics(name: str) -> None:
    m = MACHINES[name]
    q, qd, qdd = _states(15, 14)
    for k in range(len(q)):
        f = o.inverse_dynamics(m, q[k], qd[k], qdd[k], friction=True)
        back = o.forward_dynamics(m, q[k], qd[k], f, friction=True)
        assert np.max(np.abs(back - qdd[k])) < 1e-10
        # ... and friction matters at this level: the frictionless FD misses by far more.
        assert np.max(np.abs(o.forward_dynamics(m, q[k], qd[k], f) - qdd[k])) > 1e-6


@pytest.mark.parametrize("joints", ["SS", "US", "SU", MIXED])
def test_zero_mu_is_exactly_frictionless(joints) -> None:
    m = o.machine_from_dict(_friction_dict(joints, {"coefficient": 0.0, "ball_radius": RADIUS}))
    q, qd, qdd = _states(10, 15)
    rng = np.random.default_rng(16)
    for k in range(len(q)):
        d = o.inverse_dynamics_details(m, q[k], qd[k], qdd[k], friction=True)
        e = o.inverse_dynamics_details(m, q[k], qd[k], qdd[k])
        for key in e:
            np.testing.assert_array_equal(d[key], e[key])
        assert d["iterations"] == 1 and d["reaction_change"] == 0.0
        np.testing.assert_array_equal(d["tau_a"], 0.0)
        np.testing.assert_array_equal(d["tau_b"], 0.0)
        np.testing.assert_array_equal(d["axial_residual"], 0.0)
        np.testing.assert_array_equal(
            o.cartesian_forces(m, q[k], qd[k], qdd[k], friction=True),
            o.cartesian_forces(m, q[k], qd[k], qdd[k]),
        )
        f = d["F"] + 300.0 * rng.standard_normal(6)
        np.testing.assert_array_equal(
            o.forward_dynamics(m, q[k], qd[k], f, friction=True),
            o.forward_dynamics(m, q[k], qd[k], f),
        )
        x = np.concatenate([q[k], 0.3 * qd[k], rng.uniform(-5, 5, 6)])
        v = rng.uniform(-20, 20, 6)
        np.testing.assert_array_equal(
            o.state_derivative(m, x, v, friction=True), o.state_derivative(m, x, v)
        )


@pytest.mark.parametrize("name", sorted(MACHINES))
def test_state_derivative_with_friction(name: str) -> None:
    """The coupled system with friction: the drive force (eq. 82) equals the inverse dynamics
    with friction at the returned qdd, and d/dt of the stored energy (rigid bodies, rotors,
    inductances) equals the sources of the frictionless balance plus the friction power."""
    m = MACHINES[name]
    a = m.actuator
    c = o.drive_constants(m)
    rng = np.random.default_rng(17)
    for _ in range(8):
        q = o.Q_HOME + rng.uniform(-0.2, 0.2, 6)
        qd = rng.uniform(-0.3, 0.3, 6)
        i = rng.uniform(-5.0, 5.0, 6)
        x = np.concatenate([q, qd, i])
        v = rng.uniform(-20.0, 20.0, 6)
        xdot = o.state_derivative(m, x, v, friction=True)
        qdd = xdot[6:12]
        jinv = o.jacobian_inv(m, q)
        lddot = jinv @ qdd + o.jacobian_inv_dot(m, q, qd) @ qd
        f_drive = (a["K_t"] * i - c["M_a"] * lddot - c["V_a"] * (jinv @ qd)) / c["K_a"]  # eq. 82
        d = o.inverse_dynamics_details(m, q, qd, qdd, friction=True)
        assert np.max(np.abs(f_drive - d["F"])) < 1e-9 * np.max(np.abs(d["F"]))
        np.testing.assert_array_equal(xdot[12:], o.state_derivative(m, x, v)[12:])
        h = 1e-4

        def e(t: float, x=x, xdot=xdot, h=h) -> float:
            return o.drive_energy(m, x + t * h * xdot)

        de = (e(-2) - 8 * e(-1) + 8 * e(1) - e(2)) / (12 * h)
        power = o.friction_power(d)
        assert power < 0.0
        expected = o.drive_power_sources(m, x, v) + power
        scale = abs(v) @ abs(i) + a["R"] * i @ i + abs(power)
        assert abs(de - expected) < 1e-8 * scale
        # Without the friction power the balance fails by far more than that.
        assert abs(de - expected + power) > 1e-4 * scale
        # The frictionless system moves differently.
        assert np.max(np.abs(o.state_derivative(m, x, v)[6:12] - qdd)) > 1e-8
