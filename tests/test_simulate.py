"""Section 9 through Python: trajectories, feed-forward, the Fig. 8 components and the
open-loop simulation of the platform coupled to its drives."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

import hexapod
from hexapod import trajectory
from hexapod.studies import COMPONENTS

DESK = Path(__file__).resolve().parents[1] / "crates/hexa-core/machines/desk.toml"


@pytest.fixture(scope="module")
def scurve() -> hexapod.Trajectory:
    return trajectory.tilted_circle("scurve")


@pytest.fixture(scope="module")
def trapezoid() -> hexapod.Trajectory:
    return trajectory.tilted_circle("trapezoid")


def test_tilted_circle_timing(scurve: hexapod.Trajectory, trapezoid: hexapod.Trajectory) -> None:
    s = 2 * np.pi * 0.4
    assert trapezoid.duration == pytest.approx(s / 0.2 + 0.2, rel=1e-14)
    assert scurve.duration == pytest.approx(s / 0.2 + 0.25, rel=1e-14)
    np.testing.assert_allclose(trapezoid.switch_times, [0.2, trapezoid.duration - 0.2])
    t = scurve.duration
    np.testing.assert_allclose(
        scurve.switch_times, [0.05, 0.2, 0.25, t - 0.25, t - 0.2, t - 0.05], rtol=1e-13
    )
    q, qd, qdd, qddd = scurve.sample(np.linspace(0, t, 7))
    assert q.shape == qd.shape == qdd.shape == qddd.shape == (7, 6)
    q0, qd0, _, _ = scurve.sample(0.0)
    np.testing.assert_allclose(q0, [0.4, 0.3, 0.0, 0.0, -np.pi / 2, 0.0], atol=1e-15)
    assert np.all(qd0 == 0)
    with pytest.raises(hexapod.HexapodError, match=r"^profile: ") as e:
        trajectory.tilted_circle("square")  # type: ignore[arg-type]
    assert e.value.argument == "profile"
    with pytest.raises(hexapod.HexapodError, match="unknown") as e:
        trajectory.tilted_circle(radius_m=0.3)
    assert e.value.argument == "radius_m"


def test_trajectory_derivatives_are_exact(scurve: hexapod.Trajectory) -> None:
    t = np.linspace(0.3, 12.0, 40)
    h = 1e-6
    _, qd, qdd, qddd = scurve.sample(t)
    qp, qdp, qddp, _ = scurve.sample(t + h)
    qm, qdm, qddm, _ = scurve.sample(t - h)
    np.testing.assert_allclose((qp - qm) / (2 * h), qd, atol=1e-8)
    np.testing.assert_allclose((qdp - qdm) / (2 * h), qdd, atol=1e-7)
    np.testing.assert_allclose((qddp - qddm) / (2 * h), qddd, atol=1e-6)


def test_chains_and_bad_trajectories() -> None:
    a = np.array([0.0, 0.3, 0.0, 0.0, -1.5, 0.0])
    b = a + np.array([0.1, -0.05, 0.02, 0.0, 0.05, 0.1])
    chain = trajectory.line(a, b, 0.2, 1.0, 20.0).then(trajectory.dwell(b, 0.5))
    chain = chain.then(trajectory.line(b, a, 0.2, 1.0))
    q_end = chain.sample(chain.duration)[0]
    np.testing.assert_allclose(q_end, a, atol=1e-12)
    assert np.all(np.diff(chain.switch_times) > 0)
    with pytest.raises(hexapod.HexapodError, match=r"^other: starts") as e:
        chain.then(trajectory.dwell(b, 1.0))  # the chain ends at a, not b
    assert e.value.argument == "other"  # the name of then()'s parameter
    with pytest.raises(hexapod.HexapodError, match="radius"):
        trajectory.circle([0, 0, 0], -1.0, [1, 0, 0], [0, 1, 0], [0, 0, 0], 0.1, 1.0)
    with pytest.raises(hexapod.HexapodError, match="e1"):
        trajectory.circle([0, 0, 0], 1.0, [1, 0, 0], [1, 0, 0], [0, 0, 0], 0.1, 1.0)
    with pytest.raises(hexapod.HexapodError, match="speed"):
        trajectory.line(a, b, 0.0, 1.0)
    with pytest.raises(hexapod.HexapodError, match="t"):
        chain.sample([0.0, float("nan")])


def test_feedforward_components_sum_to_the_motor_torque(
    machine: hexapod.Machine, trapezoid: hexapod.Trajectory
) -> None:
    t = np.linspace(0.0, trapezoid.duration, 301)
    ff = machine.feedforward(trapezoid, t)
    model = machine.actuator_model()
    total = sum(ff.components[k] for k in COMPONENTS)
    target = ff.motor_torque / model.K_a
    assert np.max(np.abs(total - target)) <= 1e-12 * np.max(np.abs(target))
    np.testing.assert_allclose(ff.current, ff.motor_torque / model.K_t, rtol=1e-15)
    # Eq. 95 and the rigid body: v = L di/dt + R i + K_b theta_m, F is the inverse dynamics.
    v = model.L * ff.current_rate + model.R * ff.current
    v += model.K_b * model.motor_per_length * ff.ldot
    np.testing.assert_allclose(ff.voltage, v, rtol=1e-13, atol=1e-12)
    np.testing.assert_allclose(ff.force, machine.inverse_dynamics(ff.q, ff.qd, ff.qdd), rtol=1e-13)
    assert set(ff.keys()) >= {"t", "q", "voltage", "components"}


def test_fig8_supports_the_papers_reading(trapezoid: hexapod.Trajectory) -> None:
    """Gravity varies most, then damping; the inertial terms are small except at the start and
    the end; the Coriolis and centrifugal terms are insignificant (section 9.1)."""
    m = hexapod.Machine.ingersoll()
    t = np.linspace(0.0, trapezoid.duration, 2001)
    c = m.feedforward(trapezoid, t).components
    cruise = (t > 0.3) & (t < trapezoid.duration - 0.3)
    p2p = {k: np.ptp(c[k][cruise], axis=0) for k in COMPONENTS}
    assert np.all(p2p["gravity"] > 4 * p2p["actuator_damping"])
    assert np.all(p2p["actuator_damping"] > p2p["actuator_inertial"])
    assert np.all(p2p["actuator_damping"] > p2p["rigid_inertial"])
    assert np.all(p2p["actuator_damping"] > 10 * p2p["coriolis_centrifugal"])
    assert np.all(p2p["gravity"] > 100 * p2p["coriolis_centrifugal"])
    # The acceleration phases dominate the inertial terms' range.
    whole = np.ptp(c["rigid_inertial"], axis=0)
    assert np.all(whole > 3 * p2p["rigid_inertial"])


def test_trapezoid_voltages_hold_dirac_impulses(trapezoid: hexapod.Trajectory) -> None:
    m = hexapod.Machine.ingersoll()
    inductance = m.actuator_model().L
    for ts in trapezoid.switch_times:
        jump = m.feedforward(trapezoid, ts, side="after").current
        jump = jump - m.feedforward(trapezoid, ts, side="before").current
        impulse = inductance * jump
        assert 3e-3 < np.max(np.abs(impulse)) < 2e-2  # docs/model.md: 4-13 mV s per strut


def _path_error(traj: hexapod.Trajectory, r: Any) -> float:
    return float(np.max(np.abs(r.q[:, :3] - traj.sample(r.t)[0][:, :3])))


def test_open_loop_replay_of_the_jerk_limited_circle(scurve: hexapod.Trajectory) -> None:
    m = hexapod.Machine.ingersoll()
    first = m.simulate(1.0, 1e-3, scurve)
    assert first.status == "ok" and first.t.shape == (1001,)
    assert _path_error(scurve, first) <= 1e-9
    whole = m.simulate(scurve.duration, 1e-3, scurve, record_every=10)
    assert whole.status == "ok" and whole.t[-1] == pytest.approx(scurve.duration, abs=1e-12)
    assert _path_error(scurve, whole) <= 1e-8
    # Zero-order hold of the same voltages on the grid: first order, and far worse.
    dt = 1e-3
    k = round(1.0 / dt)
    volts = m.feedforward(scurve, np.arange(k) * dt).voltage
    errs = []
    for step in (dt, dt / 2):
        n = round(1.0 / step)
        v = m.feedforward(scurve, np.arange(n) * step).voltage
        errs.append(_path_error(scurve, m.simulate(1.0, step, v, x0=_start(m, scurve))))
    assert volts.shape == (k, 6)
    assert errs[0] > 1e3 * _path_error(scurve, first)
    assert 1.6 < errs[0] / errs[1] < 2.5, errs


def _start(m: hexapod.Machine, traj: hexapod.Trajectory) -> np.ndarray:
    q, qd, _, _ = traj.sample(0.0)
    return np.concatenate([q, qd, m.feedforward(traj, 0.0).current])


def test_replaying_the_trapezoid_without_its_diracs_leaves_the_path(
    trapezoid: hexapod.Trajectory,
) -> None:
    m = hexapod.Machine.ingersoll()
    r = m.simulate(trapezoid.duration, 1e-3, trapezoid, record_every=10)
    assert r.status == "ok"
    err = np.max(np.abs(r.q[:, :3] - trapezoid.sample(r.t)[0][:, :3]), axis=1)
    # Open loop, the missing impulse at t = 0.2 s leaves an error that does not decay.
    early, late = err[r.t < 0.19].max(), err[(r.t > 1.0) & (r.t < 12.0)].min()
    assert early < 1e-8 and late > 1e-5, (early, late)


def test_simulate_inputs_and_errors() -> None:
    m = hexapod.Machine.ingersoll()
    x0 = m.simulate(0.01, 1e-3, np.zeros((10, 6))).to_dict()
    assert x0["status"] == "ok"
    # At rest with the holding voltage R i0, the platform stays put, with any input form.
    rest = m.simulate(0.01, 1e-3, lambda t: np.zeros(6) + 0.0)
    hold = m.feedforward(trajectory.dwell(m.home, 1.0), 0.0).voltage
    for v in (np.tile(hold, (100, 1)), lambda t: hold):
        r = m.simulate(0.1, 1e-3, v)
        assert r.status == "ok" and np.max(np.abs(r.q - m.home)) < 1e-10
    r = m.simulate(0.1, 1e-3, np.tile(hold, (101, 1)), hold="linear")
    assert np.max(np.abs(r.q - m.home)) < 1e-10
    assert rest.status == "ok"
    bad: list[tuple[dict[str, Any], str]] = [
        ({"t_end": 0.1, "dt": 0.0, "voltage": np.zeros((1, 6))}, "dt"),
        ({"t_end": -1.0, "dt": 1e-3, "voltage": np.zeros((1, 6))}, "t_end"),
        ({"t_end": 0.01, "dt": 1e-3, "voltage": np.zeros((9, 6))}, "voltage"),
        ({"t_end": 0.01, "dt": 1e-3, "voltage": np.full((10, 6), np.nan)}, "voltage"),
        ({"t_end": 0.01, "dt": 1e-3, "voltage": np.zeros((10, 6)), "hold": "cubic"}, "hold"),
        ({"t_end": 0.01, "dt": 1e-3, "voltage": np.zeros((10, 6)), "x0": np.zeros(5)}, "x0"),
        (
            {"t_end": 0.01, "dt": 1e-3, "voltage": np.zeros((10, 6)), "x0": np.full(18, np.nan)},
            "x0",
        ),
        ({"t_end": 0.01, "dt": 1e-3, "voltage": lambda t: np.zeros(5)}, "voltage"),
        ({"t_end": 0.01, "dt": 1e-3, "voltage": np.zeros((10, 6)), "record_every": 0}, "record"),
    ]
    for kwargs, name in bad:
        with pytest.raises(hexapod.HexapodError, match=name):
            m.simulate(**kwargs)

    def boom(t: float) -> np.ndarray:
        raise RuntimeError("controller crashed")

    with pytest.raises(RuntimeError, match="controller crashed"):
        m.simulate(0.01, 1e-3, boom)


def test_a_runaway_stops_with_its_last_good_state() -> None:
    m = hexapod.Machine.ingersoll()
    hold = m.feedforward(trajectory.dwell(m.home, 1.0), 0.0).voltage
    r = m.simulate(10.0, 1e-3, lambda t: hold + 200.0, record_every=50)
    assert r.status == "stopped" and "stroke" in r.message
    lo, hi = m.stroke
    assert r.t[-1] < 10.0 and np.all((r.l >= lo) & (r.l <= hi))


def test_state_derivative_without_an_actuator_table() -> None:
    d = hexapod.Machine.ingersoll().to_dict()
    del d["actuator"]
    m = hexapod.Machine.from_dict(d)
    with pytest.raises(hexapod.MissingTableError) as info:
        m.state_derivative(np.zeros(18), np.zeros(6))
    assert info.value.table == "[actuator]" and info.value.method == "state_derivative"
    with pytest.raises(hexapod.MissingTableError):
        m.actuator_model()


def test_strided_times_are_accepted(scurve: hexapod.Trajectory) -> None:
    t = np.linspace(0.0, 1.0, 21)[::2]
    q = scurve.sample(t)[0]
    np.testing.assert_array_equal(q, scurve.sample(np.ascontiguousarray(t))[0])
    m = hexapod.Machine.ingersoll()
    np.testing.assert_array_equal(
        m.feedforward(scurve, t).voltage[3], m.feedforward(scurve, t[3]).voltage
    )
    with pytest.raises(hexapod.HexapodError, match="shape"):
        scurve.sample(np.zeros((2, 2)))


def test_review_edge_cases_of_simulate(scurve: hexapod.Trajectory) -> None:
    m = hexapod.Machine.ingersoll()
    hold = m.feedforward(trajectory.dwell(m.home, 1.0), 0.0).voltage
    # A grid needs a whole number of steps, at least one.
    for t_end, rows in ((0.0004, 0), (0.0104, 10), (0.0104, 11)):
        with pytest.raises(hexapod.HexapodError, match="t_end"):
            m.simulate(t_end, 1e-3, np.tile(hold, (rows, 1)))
    with pytest.raises(hexapod.HexapodError, match="dt"):
        m.simulate(1e300, 1e-300, np.zeros((1, 6)), hold="linear")
    with pytest.raises(hexapod.HexapodError, match="hold"):
        m.simulate(0.01, 1e-3, scurve, hold="linear")
    with pytest.raises(hexapod.HexapodError, match="record"):
        m.simulate(1e3, 1e-5, scurve, record_every=1)
    # A callable's non-finite voltage raises; the callable is called in time order.
    with pytest.raises(hexapod.HexapodError, match="v"):
        m.simulate(0.01, 1e-3, lambda t: np.full(6, np.nan))
    calls: list[float] = []

    def controller(t: float) -> np.ndarray:
        calls.append(t)
        return hold

    r = m.simulate(0.01, 1e-3, controller, record_every=3)
    assert np.all(np.diff(calls) >= 0) and len(calls) == 40
    assert r.t.tolist() == pytest.approx([0.0, 0.003, 0.006, 0.009, 0.01])
    np.testing.assert_array_equal(r.voltage, np.tile(hold, (5, 1)))
    # Without an [actuator] table, every kind of input raises.
    d = m.to_dict()
    del d["actuator"]
    bare = hexapod.Machine.from_dict(d)
    with pytest.raises(hexapod.MissingTableError):
        bare.simulate(0.01, 1e-3, controller, x0=np.zeros(18))
    # Past the end of a trajectory the default breakpoints include its end: still 4th order.
    small = trajectory.tilted_circle("scurve", radius=0.01)
    assert small.duration < 1.0
    assert _path_error(small, m.simulate(1.5, 1e-3, small)) < 1e-9  # 2e-7 without the end
    # Records behave as mappings.
    assert "t" in r and len(r) == len(list(r)) == 8 and r["status"] == "ok"


def test_long_runs_go_in_chunks_with_the_same_result(scurve: hexapod.Trajectory) -> None:
    m = hexapod.Machine.ingersoll()
    # 2.5 chunks of 10 000 steps against the same run recorded once at the end.
    r = m.simulate(2.5, 1e-4, scurve, record_every=1000)
    assert r.t.shape == (26,) and r.t[-1] == pytest.approx(2.5)
    assert np.all(np.diff(r.t) > 0)
    assert _path_error(scurve, r) < 1e-10


def test_the_tilted_circle_placed_on_a_machine() -> None:
    """`tilted_circle(machine=m)` is centred at m's home, at its orientation, in its
    horizontal plane tilted 30 degrees; on the Ingersoll machine it is the paper's circle."""
    paper = trajectory.tilted_circle("scurve")
    placed = trajectory.tilted_circle("scurve", hexapod.Machine.ingersoll())
    t = np.linspace(0.0, paper.duration, 57)
    for a, b in zip(paper.sample(t), placed.sample(t), strict=True):
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-15)
    desk = hexapod.Machine.from_toml(DESK)
    traj = trajectory.tilted_circle("scurve", desk, radius=0.02)
    q = traj.sample(np.linspace(0.0, traj.duration, 400))[0]
    home = np.asarray(desk.home)
    np.testing.assert_allclose(q[:, 3:], np.tile(home[3:], (400, 1)), atol=0)
    radii = np.linalg.norm(q[:, :3] - home[:3], axis=1)
    np.testing.assert_allclose(radii, 0.02, rtol=1e-12)
    up = -np.asarray(desk.gravity) / np.linalg.norm(desk.gravity)
    height = (q[:, :3] - home[:3]) @ up
    assert height.max() == pytest.approx(0.02 * np.sin(np.radians(30.0)), rel=1e-3)
    r = desk.simulate(0.5, 1e-4, traj)
    assert r.status == "ok", r.message
    assert np.max(np.abs(r.q - traj.sample(r.t)[0])) < 1e-9


def _jacobian(m: hexapod.Machine, x: np.ndarray, h: float) -> np.ndarray:
    v = np.zeros(6)
    a = np.empty((18, 18))
    for j in range(18):
        e = np.zeros(18)
        e[j] = h * max(1.0, abs(x[j]))
        a[:, j] = (m.state_derivative(x + e, v) - m.state_derivative(x - e, v)) / (2 * e[j])
    return a


def _rk4_growth(a: np.ndarray, dt: float) -> float:
    """The largest |R(lambda dt)| of RK4 over the modes of `a` that are not the platform's
    own zero or growing modes, from numpy's eigenvalues."""
    lam = np.linalg.eigvals(a)
    keep = (np.abs(lam) > 1e-6) & (lam.real <= 1e-9 * np.abs(lam))
    z = lam[keep] * dt
    return float(np.max(np.abs(1 + z + z**2 / 2 + z**3 / 6 + z**4 / 24)))


def test_the_step_limit_against_numpy_and_simulate_refusing_past_it() -> None:
    """Checked apart from the Rust's algorithm: at the limit, RK4's amplification |R(lambda
    dt)| over numpy's eigenvalues of a Jacobian taken with another step crosses 1."""
    base = hexapod.Machine.ingersoll()
    strong = base.to_dict()
    strong["actuator"].update(torque_constant=2.0, back_emf_constant=2.0)
    fast = base.to_dict()
    fast["actuator"].update(inductance=5e-4, resistance=3.0)
    undamped = base.to_dict()
    undamped["actuator"].update(resistance=1e-6, screw_damping=0.0, motor_damping=0.0)
    machines = [base, *(hexapod.Machine.from_dict(d) for d in (strong, fast, undamped))]
    traj = trajectory.tilted_circle("scurve")
    for m in machines:
        start = traj.sample(0.0)[0]
        x0 = np.concatenate([start, np.zeros(6), m.feedforward(traj, 0.0).current])
        limit = m.step_limit(x0).dt_max
        a = _jacobian(m, x0, 1e-5)
        assert _rk4_growth(a, 0.999 * limit) <= 1.0 + 1e-9 < _rk4_growth(a, 1.001 * limit)
        with pytest.raises(hexapod.HexapodError, match="past RK4's stability limit") as e:
            m.simulate(0.2, 1.01 * limit, traj)
        assert e.value.argument == "dt"
        r = m.simulate(0.2, 0.99 * limit, traj)
        assert r.status == "ok" and np.all(np.isfinite(r.current))
        assert m.step_limit().dt_max == pytest.approx(limit, rel=1e-2)  # home at rest
    # Not 2.785 L/R: the default drive's pair allows more, the strong motor's much less.
    assert base.step_limit().dt_max > 1.05 * 2.785 * 5e-3
    assert machines[1].step_limit().dt_max < 0.35 * 2.785 * 5e-3


def test_a_trajectory_pickles_bit_for_bit_with_its_nesting() -> None:
    """A right-nested chain rebuilt left-nested would sum its switch times in another order
    and could pick the other side of a switch; the recipe keeps the nesting."""
    import copy
    import pickle

    q = np.array([0.0, 0.3, 0.0, 0.0, -np.pi / 2, 0.0])
    a, b, c = (trajectory.dwell(q, d) for d in (0.1, 0.2, 0.3))
    d = trajectory.line(q, q + np.array([0.05, 0, 0, 0, 0, 0.1]), 0.1, 1.0, 10.0)
    circle = trajectory.tilted_circle("scurve")
    for t in (
        a.then(b.then(c.then(d))),
        a.then(b).then(c).then(d),
        circle,
        d.then(trajectory.dwell(d.sample(d.duration)[0], 0.5)),
    ):
        for back in (pickle.loads(pickle.dumps(t)), copy.deepcopy(t)):
            assert back.duration == t.duration
            np.testing.assert_array_equal(back.switch_times, t.switch_times)
            times = np.concatenate([np.linspace(0, t.duration, 333), t.switch_times])
            for side in ("before", "after"):
                for x, y in zip(t.sample(times, side), back.sample(times, side), strict=True):
                    np.testing.assert_array_equal(x, y)
    nested = a.then(b.then(c.then(d)))
    left = a.then(b).then(c).then(d)
    assert not np.array_equal(nested.switch_times, left.switch_times)  # the nesting matters
    with pytest.raises(hexapod.HexapodError, match="two trajectories"):
        hexapod.Trajectory._rebuild([("then",)])
    with pytest.raises(hexapod.HexapodError, match="empty"):
        hexapod.Trajectory._rebuild([])


def test_an_undamped_drive_at_moving_states_runs_just_inside_its_limit() -> None:
    """At a moving state an undamped drive's pair leans slightly into the right half-plane;
    it still limits the step (it must not be passed over as a mode growing of itself)."""
    d = hexapod.Machine.ingersoll().to_dict()
    d["actuator"].update(resistance=1e-6, screw_damping=0.0, motor_damping=0.0)
    m = hexapod.Machine.from_dict(d)
    rng = np.random.default_rng(7)
    home = np.asarray(m.home)
    for _ in range(12):
        x0 = np.concatenate(
            [home, rng.uniform(-1, 1, 6) * [0.05, 0.05, 0.05, 0.1, 0.1, 0.1], rng.uniform(-5, 5, 6)]
        )
        limit = m.step_limit(x0)
        assert abs(limit.eigenvalue.real) < 1e-2 * abs(limit.eigenvalue)
        r = m.simulate(1.0, 0.995 * limit.dt_max, lambda t: np.zeros(6), x0=x0)
        assert r.status == "ok", r.message
        assert np.abs(r.current).max() < 100.0


def test_a_malformed_trajectory_recipe_is_a_clean_error() -> None:
    rebuild = hexapod.Trajectory._rebuild
    for steps, message in (
        ([()], "start with its name"),
        (["then"], "must be a tuple"),
        ([("dwell", [0.0] * 6)], "has 3 items"),
        ([("then", 1, 2)], "has 1 items"),
        ([("spiral", 1.0)], "unknown step"),
        ([("dwell", [0.0] * 6, 1.0), ("dwell", [0.0] * 6, 1.0)], "unchained"),
    ):
        with pytest.raises(hexapod.HexapodError, match=message) as e:
            rebuild(steps)
        assert e.value.argument == "steps"


def test_bad_arguments_are_said_in_the_order_of_the_run_s_needs() -> None:
    # The tables first, then dt and t_end, then the counts, then the shapes: a bad dt is
    # named as dt even with a grid whose length the bad dt makes meaningless.
    m = hexapod.Machine.ingersoll("SS")
    for dt, t_end in [(0.0, 0.01), (-1e-4, 0.01), (1e-4, float("nan"))]:
        with pytest.raises(hexapod.HexapodError) as e:
            m.simulate(t_end, dt, np.zeros((100, 6)))
        assert e.value.argument == ("dt" if dt <= 0 else "t_end"), e.value
    d = m.to_dict()
    del d["actuator"]
    bare = hexapod.Machine.from_dict(d)
    for kwargs in [
        {"voltage": np.zeros((3, 6))},
        {"voltage": np.zeros((100, 6)), "x0": [np.nan] * 18},
    ]:
        with pytest.raises(hexapod.MissingTableError):
            bare.simulate(0.01, 1e-4, **kwargs)
    d = m.to_dict()
    del d["friction"]
    frictionless = hexapod.Machine.from_dict(d)
    with pytest.raises(hexapod.MissingTableError):
        frictionless.simulate(0.01, -1.0, trajectory.tilted_circle(), feedforward_friction=True)
