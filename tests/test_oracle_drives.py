"""The Rust actuator-coupled dynamics (section 9, eqs. 82-96, Fig. 7) against the independent
numpy oracle: the drive constants (eqs. 83-85) and the state derivative of the coupled
system, x = (q, qd, i), xdot = (qd, qdd, di/dt), for the motor voltages v."""

from __future__ import annotations

import numpy as np
import pytest

import hexapod
import oracle
from machines import MIXED, odd_dict, oracle_machines

# Every actuator number changed from the built-in machine's (docs/machine-file.md), with a gear
# (n != 1) and K_b != K_t (shared with the oracle's own checks).
from test_oracle_selfcheck import DRIVE_ACTUATOR

Q_HOME = np.array([0.0, 0.3, 0.0, 0.0, -np.pi / 2, 0.0])


def drive_dict(joints: str | list[str], odd_masses: bool = False) -> dict:
    """The default machine with the DRIVE_ACTUATOR table; optionally every mass property,
    the gravity and the U axes changed too (`machines.odd_dict`)."""
    if odd_masses:
        d = odd_dict(joints)
    elif isinstance(joints, str):
        d = hexapod.Machine.ingersoll(joints=joints).to_dict()
    else:  # mixed codes: start from the US axes
        d = hexapod.Machine.ingersoll(joints="US").to_dict()
        d["struts"]["joints"] = joints
    d["actuator"] = dict(DRIVE_ACTUATOR)
    return d


MACHINES = oracle_machines(
    "drive", drive_dict, ("drive-odd-mixed", drive_dict(MIXED, odd_masses=True))
)

Pair = tuple[hexapod.Machine, oracle.OracleMachine]


@pytest.fixture(params=sorted(MACHINES))
def pair(request: pytest.FixtureRequest) -> Pair:
    m = MACHINES[request.param]
    return m, oracle.machine_from_dict(m.to_dict())


def drive_states(n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """n states near home (q +-0.2 m/rad, qd +-0.3, i +-5 A) and voltages v +-20 V."""
    rng = np.random.default_rng(seed)
    q = Q_HOME + rng.uniform(-0.2, 0.2, (n, 6))
    qd = rng.uniform(-0.3, 0.3, (n, 6))
    i = rng.uniform(-5.0, 5.0, (n, 6))
    v = rng.uniform(-20.0, 20.0, (n, 6))
    return np.hstack([q, qd, i]), v


def block_errors(got: np.ndarray, expected: np.ndarray) -> list[float]:
    """Relative errors of the three blocks (qd, qdd, di/dt) of a state derivative, each against
    its own largest entry (di/dt is ~1e4 A/s, qdd ~1 m/s^2)."""
    out = []
    for b in (slice(0, 6), slice(6, 12), slice(12, 18)):
        scale = max(float(np.max(np.abs(expected[b]))), 1e-300)
        out.append(float(np.max(np.abs(got[b] - expected[b]))) / scale)
    return out


def test_test_machines_are_what_they_claim() -> None:
    a = MACHINES["drive-odd-mixed"].to_dict()["actuator"]
    assert a["gear_ratio"] != 1.0
    assert a["back_emf_constant"] != a["torque_constant"]
    default = MACHINES["SS"].to_dict()["actuator"]
    assert all(a[k] != default[k] for k in DRIVE_ACTUATOR)
    assert MACHINES["drive-SU"].joints == ["SU"] * 6
    assert MACHINES["drive-US"].joints == ["US"] * 6


def test_actuator_model_matches_oracle(pair: Pair) -> None:
    m, o = pair
    got = m.actuator_model()
    expected = oracle.drive_constants(o)
    for key in ("M_a", "V_a", "K_a"):
        assert isinstance(getattr(got, key), float), key
        assert abs(getattr(got, key) - expected[key]) <= 1e-14 * abs(expected[key]), (
            key,
            getattr(got, key),
            expected[key],
        )


def test_state_derivative_matches_oracle(pair: Pair) -> None:
    m, o = pair
    xs, vs = drive_states(60, 1)
    for x, v in zip(xs, vs, strict=True):
        got = m.state_derivative(x, v)
        assert got.shape == (18,)
        errs = block_errors(got, oracle.state_derivative(o, x, v))
        assert max(errs) <= 1e-10, errs


def test_state_derivative_batch_matches_oracle(pair: Pair) -> None:
    m, o = pair
    xs, vs = drive_states(25, 2)
    got = m.state_derivative(xs, vs)
    assert got.shape == (25, 18)
    for k in range(len(xs)):
        errs = block_errors(got[k], oracle.state_derivative(o, xs[k], vs[k]))
        assert max(errs) <= 1e-10, (k, errs)
        single = m.state_derivative(xs[k], vs[k])
        assert max(block_errors(got[k], single)) <= 1e-14


def test_state_derivative_joint_space_form(pair: Pair) -> None:
    """The same numbers as the oracle's eq. 86 route (joint space, then qdd = J (lddot - Jdot
    qd)), which the oracle's self-check shows agrees with its eq. 90 route to ~1e-15."""
    m, o = pair
    xs, vs = drive_states(10, 3)
    for x, v in zip(xs, vs, strict=True):
        errs = block_errors(m.state_derivative(x, v), oracle.state_derivative_joint(o, x, v))
        assert max(errs) <= 1e-10, errs


def test_rest_is_an_equilibrium(pair: Pair) -> None:
    """At rest with the holding currents i0 = K_a F / K_t (F = inverse_dynamics(q, 0, 0)) and
    v0 = R i0, the Rust state derivative vanishes."""
    m, o = pair
    a = o.actuator
    assert a is not None
    k_a = oracle.drive_constants(o)["K_a"]
    zero = np.zeros(6)
    for q in (Q_HOME, Q_HOME + np.array([0.05, -0.04, 0.03, 0.1, -0.08, 0.06])):
        i0 = k_a * m.inverse_dynamics(q, zero, zero) / a["K_t"]
        xd = m.state_derivative(np.concatenate([q, zero, i0]), a["R"] * i0)
        assert np.all(xd[:6] == 0.0)
        assert np.max(np.abs(xd[6:12])) < 1e-11
        assert np.max(np.abs(xd[12:])) < 1e-9 * float(np.max(np.abs(a["R"] * i0))) / a["L"]
