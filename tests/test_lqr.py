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
    # Diagonals are accepted.
    k = control.Lqr(machine, x_op, np.diag(Q), np.diag(R), PERIOD).gain
    assert k.shape == (6, 18)
