"""Rust joint friction (paper section 10, eqs. 97-111, with the project's model) through the
Python API against the independent numpy oracle (tests/oracle/friction.py), plus the
checks that trust neither: dissipation, FD(ID) round trips, batch = loop, the errors.

Skips while the library has no `friction` keyword (the probe call raises TypeError)."""

from __future__ import annotations

import functools

import numpy as np
import pytest

hexapod = pytest.importorskip("hexapod")

import oracle  # noqa: E402
from machines import MIXED, odd_dict  # noqa: E402

Q_HOME = np.array([0.0, 0.3, 0.0, 0.0, -np.pi / 2, 0.0])
ZERO = np.zeros(6)


def _has_friction_api() -> bool:
    try:
        hexapod.Machine.ingersoll().inverse_dynamics(Q_HOME, ZERO, ZERO, friction=True)
    except TypeError:
        return False
    return True  # any other error is the library's to answer for, in the tests below


pytestmark = pytest.mark.skipif(
    not _has_friction_api(), reason="hexapod has no friction keyword yet (section 10)"
)

# Every optional key, a large mu and ball, a wide slip band: most slips inside the band.
BAND_FRICTION = {
    "coefficient": 0.3,
    "ball_radius": 0.04,
    "slip_band": 0.5,
    "tolerance": 1e-12,
    "max_iterations": 80,
}


def _ingersoll_dict(joints: str) -> dict:
    return hexapod.Machine.ingersoll(joints=joints).to_dict()


def _with_friction(d: dict, table: dict | None) -> dict:
    d = dict(d)
    if table is None:
        d.pop("friction", None)
    else:
        d["friction"] = dict(table)
    return d


# name -> the machine's dict (built lazily: a library error is a test failure, not a crash).
DICTS = {
    "SS": lambda: _ingersoll_dict("SS"),
    "US": lambda: _ingersoll_dict("US"),
    "SU": lambda: _ingersoll_dict("SU"),
    "odd-mixed": lambda: odd_dict(MIXED),
    "odd-SS": lambda: odd_dict("SS"),
    "odd-US": lambda: odd_dict("US"),
    "odd-SU": lambda: odd_dict("SU"),
    "band-mixed": lambda: _with_friction(odd_dict(MIXED), BAND_FRICTION),
}
MAIN = ("SS", "US", "SU", "odd-mixed")  # 200 states each for everything
MORE = ("odd-SS", "odd-US", "odd-SU", "band-mixed")  # fewer for the slow comparisons

Pair = tuple["hexapod.Machine", oracle.OracleMachine]


@functools.cache
def _pair(name: str) -> Pair:
    d = DICTS[name]()
    m = hexapod.Machine.from_dict(d)
    return m, oracle.machine_from_dict(d)


@pytest.fixture(params=sorted(DICTS))
def pair(request: pytest.FixtureRequest) -> Pair:
    return _pair(request.param)


def states(n: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """n states near home; every fifth one slow (|qd| <= 1e-3, slips in the default band)."""
    rng = np.random.default_rng(seed)
    q = Q_HOME + 0.2 * rng.uniform(-1, 1, (n, 6))
    qd = rng.uniform(-1, 1, (n, 6))
    qd[::5] *= 1e-3
    qdd = rng.uniform(-2, 2, (n, 6))
    return q, qd, qdd


def rel_err(got, expected) -> float:
    """max |got - expected| over the array, relative to its largest entry (floor 1e-300)."""
    got, expected = np.asarray(got, dtype=float), np.asarray(expected, dtype=float)
    assert got.shape == expected.shape, (got.shape, expected.shape)
    return float(np.max(np.abs(got - expected))) / max(float(np.max(np.abs(expected))), 1e-300)


def _n_states(name: str, main: int, more: int) -> int:
    return main if name in MAIN else more


# --------------------------------------------------------------------------------------------
# Inverse dynamics
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("name", sorted(DICTS))
def test_inverse_dynamics_matches_oracle(name: str) -> None:
    m, o = _pair(name)
    q, qd, qdd = states(200, 1)
    worst = 0.0
    for k in range(len(q)):
        f = m.inverse_dynamics(q[k], qd[k], qdd[k], friction=True)
        tau = m.cartesian_forces(q[k], qd[k], qdd[k], friction=True)
        worst = max(worst, rel_err(f, oracle.inverse_dynamics(o, q[k], qd[k], qdd[k], True)))
        worst = max(worst, rel_err(tau, oracle.cartesian_forces(o, q[k], qd[k], qdd[k], True)))
    assert worst < 1e-9, worst


@pytest.mark.parametrize("name", sorted(DICTS))
def test_details_match_oracle(name: str) -> None:
    m, o = _pair(name)
    q, qd, qdd = states(200, 2)
    tol = o.friction["tolerance"]
    worst: dict[str, float] = {}
    for k in range(len(q)):
        d = m.inverse_dynamics_details(q[k], qd[k], qdd[k], friction=True)
        e = oracle.inverse_dynamics_details(o, q[k], qd[k], qdd[k], friction=True)
        torques = np.concatenate([e["tau_a"], e["tau_b"]])
        t_scale = float(np.max(np.abs(torques)))
        errs = {
            "F": rel_err(d.F, e["F"]),
            "tau": rel_err(d.tau, e["tau"]),
            "f_normal": rel_err(d.f_normal, e["Fn"]),
            "f_axial": rel_err(d.f_axial, e["fa"]),
            "reactions": rel_err(
                np.concatenate([d.reaction_platform, d.reaction_base]),
                np.concatenate([e["R_a"], e["R_b"]]),
            ),
            "friction": rel_err(np.concatenate([d.friction_platform, d.friction_base]), torques),
            "slip": rel_err(
                np.concatenate([d.slip_platform, d.slip_base]),
                np.concatenate([e["slip_a"], e["slip_b"]]),
            ),
            "strut_omega": rel_err(d.strut_omega, e["omega_i"]),
            "axial_residual": float(np.max(np.abs(d.axial_residual - e["axial_residual"])))
            / t_scale,
        }
        # T_f of eq. 107 and the friction power, where the library reports them.
        if d.T_f is not None:
            t_f = e["tau"] - oracle.cartesian_forces(o, q[k], qd[k], qdd[k])
            floor = 1e-6 * float(np.max(np.abs(e["tau"])))
            errs["T_f"] = float(np.max(np.abs(d.T_f - t_f))) / max(
                float(np.max(np.abs(t_f))), floor
            )
        if d.friction_power is not None:
            power = oracle.friction_power(e)
            # On the scale of the joints' powers: P is a sum with cancellations, and each
            # side's fixed point is converged to 1e-10 of the reactions only.
            p_scale = float(
                np.sum(np.linalg.norm(e["tau_a"], axis=1) * np.linalg.norm(e["slip_a"], axis=1))
                + np.sum(np.linalg.norm(e["tau_b"], axis=1) * np.linalg.norm(e["slip_b"], axis=1))
            )
            errs["friction_power"] = abs(float(d.friction_power) - power) / max(p_scale, 1e-300)
        u_moment = e["m"][:, None] * e["c"]
        if np.any(u_moment):
            # On the friction torques' scale too: without friction the U joint's moment can
            # be far smaller than the torques whose axial parts it carries.
            u_scale = max(float(np.max(np.abs(u_moment))), t_scale)
            errs["u_moment"] = float(np.max(np.abs(d.u_moment - u_moment))) / u_scale
        for key, err in errs.items():
            worst[key] = max(worst.get(key, 0.0), err)
        # Zero exactly where the model says so.
        codes = o.joints
        for i, code in enumerate(codes):
            if code[1] == "U":
                assert np.all(d.friction_platform[i] == 0.0)
            if code[0] == "U":
                assert np.all(d.friction_base[i] == 0.0)
            if code != "SS":
                assert d.axial_residual[i] == 0.0
        # The fixed point: its own stopping rule, about the oracle's iteration count.
        r_max = max(
            float(np.max(np.linalg.norm(d.reaction_platform, axis=1))),
            float(np.max(np.linalg.norm(d.reaction_base, axis=1))),
        )
        assert isinstance(d.iterations, int)
        assert 1 <= d.iterations <= o.friction["max_iterations"]
        # The library accelerates the fixed point (Anderson); the oracle iterates plainly.
        assert d.iterations <= e["iterations"] + 1, (d.iterations, e["iterations"])
        assert 0.0 <= float(d.reaction_change) <= tol * r_max
    assert max(worst.values()) < 1e-9, worst


@pytest.mark.parametrize("name", sorted(DICTS))
def test_dissipation_of_the_library(name: str) -> None:
    """From the library's numbers alone: (F_fric - F_0) . ldot = -sum tau . omega_r >= 0."""
    m, _ = _pair(name)
    q, qd, qdd = states(60, 3)
    for k in range(len(q)):
        d = m.inverse_dynamics_details(q[k], qd[k], qdd[k], friction=True)
        f0 = m.inverse_dynamics(q[k], qd[k], qdd[k])
        ldot = m.strut_velocities(q[k], qd[k])
        power = float(
            np.sum(d.friction_platform * d.slip_platform) + np.sum(d.friction_base * d.slip_base)
        )
        assert power <= 0.0
        assert abs((d.F - f0) @ ldot + power) <= 1e-9 * max(abs(power), 1e-300)


def test_friction_false_is_the_frictionless_model() -> None:
    m, _ = _pair("odd-mixed")
    q, qd, qdd = states(20, 4)
    np.testing.assert_array_equal(
        m.inverse_dynamics(q, qd, qdd, friction=False), m.inverse_dynamics(q, qd, qdd)
    )
    np.testing.assert_array_equal(
        m.cartesian_forces(q, qd, qdd, friction=False), m.cartesian_forces(q, qd, qdd)
    )
    f = m.inverse_dynamics(q, qd, qdd)
    np.testing.assert_array_equal(
        m.forward_dynamics(q, qd, f, friction=False), m.forward_dynamics(q, qd, f)
    )


@pytest.mark.parametrize("joints", ["SS", "US", "SU"])
def test_zero_mu_gives_the_frictionless_numbers(joints: str) -> None:
    d = _with_friction(_ingersoll_dict(joints), {"coefficient": 0.0, "ball_radius": 0.025})
    m = hexapod.Machine.from_dict(d)
    q, qd, qdd = states(20, 5)
    for k in range(len(q)):
        det = m.inverse_dynamics_details(q[k], qd[k], qdd[k], friction=True)
        assert rel_err(det.F, m.inverse_dynamics(q[k], qd[k], qdd[k])) < 1e-13
        assert np.all(det.friction_platform == 0.0) and np.all(det.friction_base == 0.0)
        f = det.F + 100.0 * np.sin(np.arange(6) + k)
        got = m.forward_dynamics(q[k], qd[k], f, friction=True)
        assert rel_err(got, m.forward_dynamics(q[k], qd[k], f)) < 1e-12


# --------------------------------------------------------------------------------------------
# Forward dynamics and the coupled system
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("name", sorted(DICTS))
def test_forward_dynamics_matches_oracle(name: str) -> None:
    m, o = _pair(name)
    n = _n_states(name, 200, 40)
    q, qd, qdd = states(n, 6)
    rng = np.random.default_rng(7)
    worst = worst_round_trip = 0.0
    for k in range(n):
        f = m.inverse_dynamics(q[k], qd[k], qdd[k], friction=True)
        back = m.forward_dynamics(q[k], qd[k], f, friction=True)
        worst_round_trip = max(worst_round_trip, float(np.max(np.abs(back - qdd[k]))))
        forces = f + 200.0 * rng.standard_normal(6)
        got = m.forward_dynamics(q[k], qd[k], forces, friction=True)
        expected = oracle.forward_dynamics(o, q[k], qd[k], forces, friction=True)
        worst = max(
            worst, float(np.max(np.abs(got - expected))) / max(1.0, np.max(np.abs(expected)))
        )
    assert worst < 1e-9, worst
    assert worst_round_trip < 1e-9, worst_round_trip


def _drive_states(n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    q = Q_HOME + rng.uniform(-0.2, 0.2, (n, 6))
    qd = rng.uniform(-0.3, 0.3, (n, 6))
    qd[::5] *= 1e-3
    i = rng.uniform(-5.0, 5.0, (n, 6))
    v = rng.uniform(-20.0, 20.0, (n, 6))
    return np.hstack([q, qd, i]), v


def _block_errors(got: np.ndarray, expected: np.ndarray) -> list[float]:
    out = []
    for b in (slice(0, 6), slice(6, 12), slice(12, 18)):
        scale = max(float(np.max(np.abs(expected[b]))), 1e-300)
        out.append(float(np.max(np.abs(got[b] - expected[b]))) / scale)
    return out


@pytest.mark.parametrize("name", sorted(DICTS))
def test_state_derivative_matches_oracle(name: str) -> None:
    m, o = _pair(name)
    xs, vs = _drive_states(_n_states(name, 200, 40), 8)
    worst = 0.0
    for x, v in zip(xs, vs, strict=True):
        got = m.state_derivative(x, v, friction=True)
        assert got.shape == (18,)
        worst = max(worst, *_block_errors(got, oracle.state_derivative(o, x, v, friction=True)))
    assert worst < 1e-9, worst


# --------------------------------------------------------------------------------------------
# Batches, machine tables, errors
# --------------------------------------------------------------------------------------------


def test_batch_equals_loop() -> None:
    m, _ = _pair("odd-mixed")
    q, qd, qdd = states(7, 9)
    f = m.inverse_dynamics(q, qd, qdd, friction=True)
    tau = m.cartesian_forces(q, qd, qdd, friction=True)
    fd = m.forward_dynamics(q, qd, f, friction=True)
    assert f.shape == tau.shape == fd.shape == (7, 6)
    for k in range(len(q)):
        np.testing.assert_array_equal(f[k], m.inverse_dynamics(q[k], qd[k], qdd[k], friction=True))
        np.testing.assert_array_equal(
            tau[k], m.cartesian_forces(q[k], qd[k], qdd[k], friction=True)
        )
        np.testing.assert_array_equal(fd[k], m.forward_dynamics(q[k], qd[k], f[k], friction=True))


def test_friction_table_with_every_key() -> None:
    m, o = _pair("band-mixed")
    table = m.to_dict()["friction"]
    for key, value in BAND_FRICTION.items():
        assert table[key] == value, (key, table)
    assert dict(o.friction) == BAND_FRICTION
    # Round trip through the machine file.
    again = hexapod.Machine.from_toml_str(m.to_toml_str())
    assert again == m


@pytest.mark.parametrize(
    ("key", "value"),
    [
        ("slip_band", 0.0),
        ("slip_band", -1e-3),
        ("tolerance", 0.0),
        ("max_iterations", 0),
        ("ball_radius", 0.0),
        ("coefficient", -0.1),
    ],
)
def test_bad_friction_table(key: str, value: float) -> None:
    d = _with_friction(_ingersoll_dict("SS"), {**BAND_FRICTION, key: value})
    with pytest.raises(hexapod.MachineFileError) as info:
        hexapod.Machine.from_dict(d)
    assert info.value.field == f"friction.{key}"
    with pytest.raises(ValueError, match="friction"):
        oracle.machine_from_dict(d)


def test_missing_friction_table() -> None:
    m = hexapod.Machine.from_dict(_with_friction(_ingersoll_dict("SS"), None))
    assert m.friction is None
    x = np.concatenate([Q_HOME, ZERO, ZERO])
    calls = {
        "inverse_dynamics": lambda: m.inverse_dynamics(Q_HOME, ZERO, ZERO, friction=True),
        "cartesian_forces": lambda: m.cartesian_forces(Q_HOME, ZERO, ZERO, friction=True),
        "inverse_dynamics_details": lambda: m.inverse_dynamics_details(
            Q_HOME, ZERO, ZERO, friction=True
        ),
        "forward_dynamics": lambda: m.forward_dynamics(Q_HOME, ZERO, ZERO, friction=True),
        "state_derivative": lambda: m.state_derivative(x, ZERO, friction=True),
    }
    for method, call in calls.items():
        with pytest.raises(hexapod.MissingTableError) as info:
            call()
        assert "friction" in info.value.table, (method, info.value.table)
        assert info.value.method == method
    m.inverse_dynamics(Q_HOME, ZERO, ZERO)  # frictionless calls do not need the table


def test_not_converged() -> None:
    table = {"coefficient": 0.1, "ball_radius": 0.025, "max_iterations": 1}
    m = hexapod.Machine.from_dict(_with_friction(_ingersoll_dict("SS"), table))
    o = oracle.machine_from_dict(m.to_dict())
    q, qd, qdd = states(1, 10)
    with pytest.raises(oracle.FrictionNotConvergedError):
        oracle.inverse_dynamics(o, q[0], qd[0], qdd[0], friction=True)
    with pytest.raises(hexapod.NotConvergedError) as info:
        m.inverse_dynamics(q[0], qd[0], qdd[0], friction=True)
    assert info.value.iterations == 1
    assert info.value.residual > 0.0
