"""The discrete LQR on the exact linearisation (docs/control.md, LQR): the operating point is
an equilibrium, the gain is the Riccati solution's (checked against value iteration, which
does not use scipy's solver), the closed loop is stable and regulates an offset at the
poles' rate in the simulator, tracking works with the sensors, and bad arguments are
refused by name."""

from __future__ import annotations

import numpy as np
import pytest

import hexapod
from hexapod import control

pytest.importorskip("scipy")

PERIOD = 1e-3
Q = np.diag(np.repeat([1e-4, 1e-2, 10.0], 6) ** -2.0)
R = np.diag(np.full(6, 20.0**-2.0))


@pytest.fixture(scope="module")
def machine() -> hexapod.Machine:
    return hexapod.Machine.ingersoll("US")


@pytest.fixture(scope="module")
def lqr(machine: hexapod.Machine) -> control.Lqr:
    x_op, v_op = control.holding_state(machine)
    return control.Lqr(machine, x_op, Q, R, PERIOD, v_op=v_op)


def test_the_holding_state_is_an_equilibrium(machine: hexapod.Machine) -> None:
    x, v = control.holding_state(machine)
    assert np.abs(machine.state_derivative(x, v)).max() < 1e-9
    q = np.asarray(machine.home) + np.array([0.02, -0.01, 0.03, 0.05, 0.02, -0.04])
    x, v = control.holding_state(machine, q)
    np.testing.assert_array_equal(x[:6], q)
    assert np.abs(machine.state_derivative(x, v)).max() < 1e-9


def test_the_gain_solves_the_riccati_equation(lqr: control.Lqr) -> None:
    a, b, ad, bd = lqr.linearization
    # The zero-order hold: A_d = e^(A T) by its series, B_d = sum A^k T^(k+1)/(k+1)! B.
    term, ad_series, bd_series = np.eye(18), np.eye(18), np.zeros((18, 6))
    for k in range(1, 60):
        bd_series += term @ b * PERIOD / k
        term = term @ a * PERIOD / k
        ad_series += term
    np.testing.assert_allclose(ad, ad_series, rtol=0, atol=1e-9 * np.abs(ad).max())
    np.testing.assert_allclose(bd, bd_series, rtol=0, atol=1e-9 * np.abs(bd).max())
    # Value iteration on the Riccati recursion, from P = Q, to its fixed point.
    p = Q.copy()
    for _ in range(20000):
        k = np.linalg.solve(R + bd.T @ p @ bd, bd.T @ p @ ad)
        nxt = Q + ad.T @ p @ (ad - bd @ k)
        nxt = (nxt + nxt.T) / 2
        if np.abs(nxt - p).max() <= 1e-13 * np.abs(p).max():
            break
        p = nxt
    k = np.linalg.solve(R + bd.T @ p @ bd, bd.T @ p @ ad)
    np.testing.assert_allclose(lqr.gain, k, rtol=0, atol=1e-6 * np.abs(k).max())
    # The closed loop of the value-iteration gain: stable, and the poles reported.
    assert np.abs(lqr.poles).max() < 1.0
    np.testing.assert_allclose(
        np.sort(np.abs(lqr.poles)), np.sort(np.abs(np.linalg.eigvals(ad - bd @ k))), atol=1e-6
    )


def test_an_offset_decays_in_the_simulator_at_the_slowest_poles_rate(
    machine: hexapod.Machine, lqr: control.Lqr
) -> None:
    x_op, _ = control.holding_state(machine)
    x0 = x_op.copy()
    x0[0] += 1e-3  # 1 mm off in X
    hold = hexapod.Trajectory.dwell(x_op[:6], 1.0)
    r = machine.simulate(0.3, 1e-4, controller=lqr, x0=x0, reference=hold)
    # simulate resets the controller: a second run starts afresh and is the same.
    again = machine.simulate(0.3, 1e-4, controller=lqr, x0=x0, reference=hold)
    np.testing.assert_array_equal(np.asarray(again.q), np.asarray(r.q))
    assert r.status == "ok"
    e = np.asarray(r.position_error)
    assert e[0] == pytest.approx(1e-3) and e[-1] < 1e-8
    # Past the start the error falls no slower than the slowest closed-loop pole allows
    # (|z| per period), with a margin for the modes' mixing, down to the 1e-10 m the state
    # estimate's forward kinematics resolves (its tolerance).
    slowest = np.abs(lqr.poles).max()
    t = np.asarray(r.t)
    bound = 3 * e[0] * slowest ** (t / PERIOD)
    late = (t >= 0.1) & (bound > 1e-9)
    assert np.count_nonzero(late) > 20
    assert np.all(e[late] <= bound[late])


def test_it_tracks_the_circle_through_the_sensors(machine: hexapod.Machine) -> None:
    traj = hexapod.trajectory.tilted_circle("scurve", machine)
    x_op, v_op = control.holding_state(machine)
    lqr = control.Lqr(
        machine, x_op, Q, R, PERIOD, v_op=v_op, reference=traj, feedforward_friction=True
    )
    sensors = control.Sensors(resolution=1e-6, rates="difference")
    r = machine.simulate(0.25, 1e-4, controller=lqr, reference=traj, sensors=sensors, friction=True)
    assert r.status == "ok"
    # Near what computed torque with friction compensation does over the same 0.25 s.
    assert np.asarray(r.position_error).max() < 2e-5


def test_the_delay_is_predicted_over(machine: hexapod.Machine, lqr: control.Lqr) -> None:
    """Uncompensated, one sample of sensor delay makes the loop unstable; predicted over,
    any delay leaves the offset decaying at the undelayed poles' rate, the bound of
    `test_an_offset_decays_...` shifted by the delay."""
    _, _, ad, bd = lqr.linearization
    k = lqr.gain
    # The linearised loop with the command from a state one sample old,
    # x_k+1 = A x_k - B K x_k-1, in 36 x 36 companion form.
    late = np.block([[ad, -bd @ k], [np.eye(18), np.zeros((18, 18))]])
    assert np.abs(np.linalg.eigvals(late)).max() > 1.05
    x_op, v_op = control.holding_state(machine)
    x0 = x_op.copy()
    x0[0] += 1e-3
    hold = hexapod.Trajectory.dwell(x_op[:6], 1.0)
    slowest = np.abs(lqr.poles).max()
    for d in (1, 4):
        delayed = control.Sensors(delay=d)
        c = control.Lqr(machine, x_op, Q, R, PERIOD, v_op=v_op, delay=d)
        assert c.delay == d
        np.testing.assert_array_equal(c.gain, k)
        r = machine.simulate(0.3, 1e-4, controller=c, x0=x0, reference=hold, sensors=delayed)
        assert r.status == "ok"
        e, t = np.asarray(r.position_error), np.asarray(r.t)
        bound = 3 * e[0] * slowest ** (np.maximum(t - d * PERIOD, 0.0) / PERIOD)
        late_t = (t >= 0.1) & (bound > 1e-9)
        assert np.count_nonzero(late_t) > 20
        assert np.all(e[late_t] <= bound[late_t])
        # The same loop without the prediction: the offset grows (or the run stops).
        try:
            r = machine.simulate(0.3, 1e-4, controller=lqr, x0=x0, reference=hold, sensors=delayed)
            grown = r.status != "ok" or np.asarray(r.position_error)[-1] > 1e-3
        except RuntimeError:  # the state estimate's forward kinematics lost the platform
            grown = True
        assert grown
    # The output's delay (the computation's latency), and both.
    for d_s, d_a in ((0, 2), (1, 2)):
        c = control.Lqr(machine, x_op, Q, R, PERIOD, v_op=v_op, delay=d_s, output_delay=d_a)
        assert (c.delay, c.output_delay) == (d_s, d_a)
        r = machine.simulate(
            0.3,
            1e-4,
            controller=c,
            x0=x0,
            reference=hold,
            sensors=control.Sensors(delay=d_s),
            delay=d_a,
        )
        assert r.status == "ok"
        e, t = np.asarray(r.position_error), np.asarray(r.t)
        bound = 3 * e[0] * slowest ** (np.maximum(t - (d_s + d_a) * PERIOD, 0.0) / PERIOD)
        late_t = (t >= 0.1) & (bound > 1e-9)
        assert np.count_nonzero(late_t) > 20
        assert np.all(e[late_t] <= bound[late_t])
    # Tracking the circle through delayed, quantised sensors and a delayed output: 2.5 µm
    # (1.3 µm undelayed); with the feed-forward of the time the command is sent rather than
    # applied, 12.5 µm.
    traj = hexapod.trajectory.tilted_circle("scurve", machine)
    c = control.Lqr(machine, x_op, Q, R, PERIOD, v_op=v_op, reference=traj, delay=1, output_delay=2)
    sensors = control.Sensors(resolution=1e-6, delay=1)
    r = machine.simulate(0.25, 1e-4, controller=c, reference=traj, sensors=sensors, delay=2)
    assert r.status == "ok"
    assert np.asarray(r.position_error).max() < 5e-6


@pytest.mark.parametrize(("delay", "output_delay"), [(3, 0), (0, 2), (1, 2)])
def test_the_prediction_is_the_linear_models_state(
    machine: hexapod.Machine, delay: int, output_delay: int
) -> None:
    """On the discrete linear model itself, with readings `delay` samples old and commands
    applied `output_delay` samples after they are sent, each command is the gain on the
    state when it is applied, exactly, once every command in the window was sent."""
    x_op, v_op = control.holding_state(machine)
    c = control.Lqr(machine, x_op, Q, R, PERIOD, v_op=v_op, delay=delay, output_delay=output_delay)
    _, _, ad, bd = c.linearization
    dx = [np.r_[1e-3, np.zeros(11), 0.5, np.zeros(5)]]
    sent: list[np.ndarray] = []

    def old_reading(lengths: object, rates: object, currents: object) -> np.ndarray:
        return x_op + dx[max(len(dx) - 1 - delay, 0)]

    c.state = old_reading  # type: ignore[method-assign]
    for k in range(60):
        sent.append(c.update(k * PERIOD, np.zeros(6), np.zeros(6), np.zeros(6)) - v_op)
        applied = sent[k - output_delay] if k >= output_delay else np.zeros(6)
        dx.append(ad @ dx[k] + bd @ applied)
    for k in range(delay + output_delay, 60 - output_delay):
        want = -c.gain @ dx[k + output_delay]
        np.testing.assert_allclose(sent[k], want, rtol=0, atol=1e-9 * np.abs(want).max())
    assert np.abs(dx[-1]).max() < 0.5 * np.abs(dx[0]).max()


def test_a_failed_state_estimate_stops_the_run(machine: hexapod.Machine) -> None:
    x_op, v_op = control.holding_state(machine)
    lqr = control.Lqr(machine, x_op, Q, R, PERIOD, v_op=v_op)
    lengths = np.asarray(machine.ik(machine.home))

    class Stalled:
        """The machine, but forward kinematics stops short (as at its iteration cap or in
        another assembly mode, where `fk` returns converged=False instead of raising)."""

        def fk(self, l: np.ndarray, guess: np.ndarray) -> object:
            r = machine.fk(l, guess=guess, max_iter=1, tol=1e-300)
            assert not r.converged
            return r

        def __getattr__(self, name: str) -> object:
            return getattr(machine, name)

    lqr._machine = Stalled()  # type: ignore[assignment]
    guess = lqr._guess.copy()
    with pytest.raises(RuntimeError, match=r"forward kinematics .* did not converge"):
        lqr.update(0.0, lengths + 1e-3, np.zeros(6), np.zeros(6))
    np.testing.assert_array_equal(lqr._guess, guess)  # the failed estimate is not kept


def test_bad_arguments_are_refused_by_name(machine: hexapod.Machine) -> None:
    x_op, _ = control.holding_state(machine)
    with pytest.raises(ValueError, match=r"^period: "):
        control.Lqr(machine, x_op, Q, R, 0.0)
    with pytest.raises(ValueError, match=r"^x_op: expected shape \(18,\)"):
        control.Lqr(machine, x_op[:12], Q, R, PERIOD)
    bad = x_op.copy()
    bad[13] = np.nan
    with pytest.raises(ValueError, match=r"^x_op: entry 13 is not finite"):
        control.Lqr(machine, bad, Q, R, PERIOD)
    with pytest.raises(ValueError, match=r"^Q: must be positive semi-definite"):
        control.Lqr(machine, x_op, -Q, R, PERIOD)
    with pytest.raises(ValueError, match=r"^R: must be positive definite"):
        control.Lqr(machine, x_op, Q, np.zeros((6, 6)), PERIOD)
    with pytest.raises(ValueError, match=r"^R: expected shape \(6, 6\)"):
        control.Lqr(machine, x_op, Q, np.ones((6, 5)), PERIOD)
    with pytest.raises(ValueError, match=r"^v_op: "):
        control.Lqr(machine, x_op, Q, R, PERIOD, v_op=[np.nan] * 6)
    with pytest.raises(ValueError, match=r"^q: expected one pose"):
        control.holding_state(machine, np.zeros((2, 6)))
    # Friction linearised at rest: every ball is inside its slip band.
    with pytest.raises(ValueError, match="slip band"):
        control.Lqr(machine, x_op, Q, R, PERIOD, friction=True)
    for bad_delay in (-1, 65, 1.5, True):
        with pytest.raises(ValueError, match=r"^delay: "):
            control.Lqr(machine, x_op, Q, R, PERIOD, delay=bad_delay)  # type: ignore[arg-type]
        with pytest.raises(ValueError, match=r"^output_delay: "):
            control.Lqr(machine, x_op, Q, R, PERIOD, output_delay=bad_delay)  # type: ignore[arg-type]
    # Diagonals are accepted.
    k = control.Lqr(machine, x_op, np.diag(Q), np.diag(R), PERIOD).gain
    assert k.shape == (6, 18)
