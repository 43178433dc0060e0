"""Rust dynamics (through the Python API) against the independent numpy oracle, plus the
physics checks that trust neither: power balance, FD(ID) round trips, symmetry and
definiteness of M, the joint-space form."""

from __future__ import annotations

import numpy as np
import pytest

import hexapod
import oracle
from machines import MIXED, odd_dict, oracle_machines

Q_HOME = np.array([0.0, 0.3, 0.0, 0.0, -np.pi / 2, 0.0])
SCALE_Q = np.full(6, 0.2)


MACHINES = oracle_machines("odd", odd_dict, ("odd-mixed", odd_dict(MIXED)))

Pair = tuple[hexapod.Machine, oracle.OracleMachine]


def states(n: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    q = Q_HOME + SCALE_Q * rng.uniform(-1, 1, (n, 6))
    qd = rng.uniform(-1, 1, (n, 6))
    qdd = rng.uniform(-2, 2, (n, 6))
    return q, qd, qdd


def rel_err(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.abs(a - b)) / max(1.0, float(np.max(np.abs(b)))))


@pytest.fixture(params=sorted(MACHINES))
def pair(request: pytest.FixtureRequest) -> Pair:
    m = MACHINES[request.param]
    return m, oracle.machine_from_dict(m.to_dict())


def test_inverse_dynamics_matches_oracle(pair: Pair) -> None:
    m, o = pair
    q, qd, qdd = states(200, 1)
    f = m.inverse_dynamics(q, qd, qdd)
    tau = m.cartesian_forces(q, qd, qdd)
    for k in range(len(q)):
        assert rel_err(f[k], oracle.inverse_dynamics(o, q[k], qd[k], qdd[k])) < 1e-10
        assert rel_err(tau[k], oracle.cartesian_forces(o, q[k], qd[k], qdd[k])) < 1e-10
        assert rel_err(tau[k], oracle.cartesian_forces_eq75(o, q[k], qd[k], qdd[k])) < 1e-10


def test_details_match_oracle(pair: Pair) -> None:
    m, o = pair
    q, qd, qdd = states(40, 2)
    for k in range(len(q)):
        d = m.inverse_dynamics_details(q[k], qd[k], qdd[k])
        e = oracle.inverse_dynamics_details(o, q[k], qd[k], qdd[k])
        scale = max(1.0, float(np.max(np.abs(e["F"]))))
        assert np.max(np.abs(d.F - e["F"])) < 1e-10 * scale
        assert np.max(np.abs(d.f_normal - e["Fn"])) < 1e-10 * scale
        assert np.max(np.abs(d.f_axial - e["fa"])) < 1e-10 * scale
        assert np.max(np.abs(d.u_moment - e["m"][:, None] * e["c"])) < 1e-10 * scale
        assert np.max(np.abs(d.reaction_platform - e["R_a"])) < 1e-10 * scale
        assert np.max(np.abs(d.reaction_base - e["R_b"])) < 1e-10 * scale
        w, a = oracle.strut_angular(o, q[k], qd[k], qdd[k])
        assert rel_err(d.strut_omega, w) < 1e-12
        assert rel_err(d.strut_alpha, a) < 1e-11
        a1, a2 = oracle.part_accelerations(o, q[k], qd[k], qdd[k])
        assert rel_err(d.part1_acceleration, a1) < 1e-11
        assert rel_err(d.part2_acceleration, a2) < 1e-11


def test_mass_matrix_bias_gravity_energy_match_oracle(pair: Pair) -> None:
    m, o = pair
    q, qd, _ = states(25, 3)
    mm = m.mass_matrix(q)
    mu = m.mass_matrix(q, method="unit_acceleration")
    for k in range(len(q)):
        expected = oracle.mass_matrix(o, q[k])
        assert rel_err(mm[k], expected) < 1e-10
        assert rel_err(mu[k], expected) < 1e-10
        assert rel_err(m.bias_forces(q[k], qd[k]), oracle.bias_forces(o, q[k], qd[k])) < 1e-10
        assert rel_err(m.gravity_forces(q[k]), oracle.gravity_forces(o, q[k])) < 1e-10
        kin, pot = m.energy(q[k], qd[k])
        ok, op = oracle.energy(o, q[k], qd[k])
        assert abs(kin - ok) < 1e-10 * max(1.0, abs(ok))
        assert abs(pot - op) < 1e-10 * max(1.0, abs(op))


def test_forward_dynamics_matches_oracle_and_inverts_id(pair: Pair) -> None:
    m, o = pair
    q, qd, qdd = states(25, 4)
    f = m.inverse_dynamics(q, qd, qdd)
    assert np.max(np.abs(m.forward_dynamics(q, qd, f) - qdd)) < 1e-9
    tau = m.cartesian_forces(q, qd, qdd)
    assert np.max(np.abs(m.forward_dynamics_cartesian(q, qd, tau) - qdd)) < 1e-9
    rng = np.random.default_rng(5)
    for k in range(len(q)):
        forces = f[k] + 200.0 * rng.standard_normal(6)
        expected = oracle.forward_dynamics(o, q[k], qd[k], forces)
        assert rel_err(m.forward_dynamics(q[k], qd[k], forces), expected) < 1e-9


def test_us_and_ss_are_told_apart() -> None:
    """The built-in U axes are nearly normal to the struts (docs/machine-file.md, "Universal-joint
    axes"), so US and SS differ little in qdd near home (1.6e-6 relative over these states): the
    oracle agreement must be far tighter than that for the comparison to mean anything."""
    ss, us = MACHINES["SS"], MACHINES["US"]
    q, qd, qdd = states(50, 6)
    f = ss.inverse_dynamics(q, qd, qdd)
    diff = np.max(np.abs(us.forward_dynamics(q, qd, f) - qdd)) / np.max(np.abs(qdd))
    assert 1e-10 < diff < 1e-5
    o = oracle.machine_from_dict(us.to_dict())
    for k in range(10):
        expected = oracle.forward_dynamics(o, q[k], qd[k], f[k])
        assert np.max(np.abs(us.forward_dynamics(q[k], qd[k], f[k]) - expected)) < 1e-3 * diff


@pytest.mark.parametrize("name", sorted(MACHINES))
def test_power_balance(name: str) -> None:
    """sum F_i ldot_i = d/dt (T + V) along a smooth trajectory, energy from body velocities."""
    m = MACHINES[name]
    rng = np.random.default_rng(8)
    q0 = Q_HOME + 0.1 * rng.uniform(-1, 1, 6)
    amp = 0.05 * rng.uniform(-1, 1, 6)
    w = rng.uniform(1, 4, 6)
    ph = rng.uniform(0, 3, 6)

    def at(t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        s, c = np.sin(w * t + ph), np.cos(w * t + ph)
        return q0 + amp * s, amp * w * c, -amp * w * w * s

    def total(t: float) -> float:
        q, qd, _ = at(t)
        kin, pot = m.energy(q, qd)
        return kin + pot

    h = 1e-3
    for t in np.linspace(0.0, 2.0, 9):
        de = (-total(t + 2 * h) + 8 * total(t + h) - 8 * total(t - h) + total(t - 2 * h)) / (12 * h)
        q, qd, qdd = at(t)
        f = m.inverse_dynamics(q, qd, qdd)
        ldot = m.strut_velocities(q, qd)
        assert abs(f @ ldot - de) < 1e-6 * float(np.max(np.abs(f * ldot)))


@pytest.mark.parametrize("name", sorted(MACHINES))
def test_mass_matrix_is_spd_and_joint_space_agrees(name: str) -> None:
    m = MACHINES[name]
    q, qd, qdd = states(20, 9)
    for k in range(len(q)):
        mm = m.mass_matrix(q[k])
        assert np.max(np.abs(mm - mm.T)) < 1e-12 * np.max(np.abs(mm))
        assert np.linalg.eigvalsh(mm).min() > 0
        mj, nj, gj = m.joint_space_dynamics(q[k], qd[k])
        lddot = m.strut_accelerations(q[k], qd[k], qdd[k])
        f = m.inverse_dynamics(q[k], qd[k], qdd[k])
        assert rel_err(mj @ lddot + nj + gj, f) < 1e-8
        # ID is affine in qdd: with qd = 0 it is G + M qdd.
        zero = np.zeros(6)
        lhs = m.cartesian_forces(q[k], zero, qdd[k]) - m.gravity_forces(q[k])
        assert rel_err(lhs, mm @ qdd[k]) < 1e-10


def test_batch_equals_loop() -> None:
    m = MACHINES["odd-SU"]
    q, qd, qdd = states(7, 10)
    f = m.inverse_dynamics(q, qd, qdd)
    mm = m.mass_matrix(q)
    fd = m.forward_dynamics(q, qd, f)
    for k in range(len(q)):
        np.testing.assert_array_equal(f[k], m.inverse_dynamics(q[k], qd[k], qdd[k]))
        np.testing.assert_array_equal(mm[k], m.mass_matrix(q[k]))
        np.testing.assert_array_equal(fd[k], m.forward_dynamics(q[k], qd[k], f[k]))


def test_home_statics() -> None:
    """The struts hold the hanging platform: all six pull (F < 0) at home, for every joint code."""
    for name in ("SS", "US", "SU"):
        f = MACHINES[name].inverse_dynamics(Q_HOME, np.zeros(6), np.zeros(6))
        assert np.all(f < 0), f


def test_dynamics_errors() -> None:
    m = MACHINES["SS"]
    sing = np.array([0.0, 0.3, 0.0, 0.2, 0.0, 0.0])  # theta = 0: M loses rank, as T does
    with pytest.raises(hexapod.SingularError) as e:
        m.forward_dynamics(sing, np.zeros(6), np.zeros(6))
    assert e.value.what.startswith("Euler-rate map T") and e.value.threshold == 1e-6
    with pytest.raises(ValueError, match="qdd"):
        m.inverse_dynamics(Q_HOME, np.zeros(6), np.zeros(5))
    with pytest.raises(ValueError, match="F"):
        m.forward_dynamics(Q_HOME, np.zeros(6), [0, 0, 0, np.nan, 0, 0])
    with pytest.raises(ValueError, match="qd"):
        m.inverse_dynamics(np.tile(Q_HOME, (3, 1)), np.zeros((4, 6)), np.zeros((3, 6)))
    with pytest.raises(ValueError, match="method"):
        m.mass_matrix(Q_HOME, method="lagrange")
    with pytest.raises(ValueError, match="one state"):
        m.energy(np.tile(Q_HOME, (2, 1)), np.zeros((2, 6)))
    # A U axis along its strut: eqs. 39-40 would divide by zero.
    d = m.to_dict()
    d["struts"]["joints"] = "US"
    axes = np.tile([1.0, 0.0, 0.0], (6, 1))
    axes[0] = m.strut_unit_vectors(Q_HOME)[0]
    d["struts"]["u_axes"] = axes.tolist()
    mu = hexapod.Machine.from_dict(d)
    with pytest.raises(hexapod.UJointSingularError) as u:
        mu.inverse_dynamics(Q_HOME, np.zeros(6), np.zeros(6))
    assert u.value.strut == 0
