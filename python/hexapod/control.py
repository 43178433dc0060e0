"""Control in the loop (docs/control.md): the sensors a controller reads, a PID per strut with
its gain design, computed torque in task space, a discrete LQR on the exact linearisation
(`Lqr`, needs scipy), and the protocol of a controller written in Python.
`Machine.simulate(t_end, dt, controller=c, reference=traj, sensors=s)` runs one on the
machine as the plant.

>>> import hexapod
>>> from hexapod import control
>>> m = hexapod.Machine.ingersoll()
>>> ct = control.ComputedTorque(m, period=1e-3, bandwidth=60.0)
>>> circle = hexapod.trajectory.tilted_circle("scurve")
>>> r = m.simulate(0.05, 1e-4, controller=ct, reference=circle)
>>> bool(r.position_error.max() < 1e-5)
True
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._core import ComputedTorque, Pid, PidDesign, Sensors, design_pid

if TYPE_CHECKING:
    from ._core import Machine, Trajectory

__all__ = [
    "ComputedTorque",
    "Controller",
    "Lqr",
    "Pid",
    "PidDesign",
    "Sensors",
    "design_pid",
    "holding_state",
]

Array = NDArray[np.float64]

# The longest sensor delay (samples) `Sensors` takes, and so `Lqr` predicts over.
MAX_DELAY = 64


@runtime_checkable
class Controller(Protocol):
    """A controller written in Python: `simulate` reads `period` (s, a whole number of its
    steps) once and calls `update` exactly once per period with the time (s) and what the
    sensors measure, each shape (6,): strut lengths (m), strut rates (m/s) and motor currents
    (A). It returns the six motor voltages (V), held until the next call. If the object also
    has a `reset()` method, `simulate` calls it once before the first `update`, so that a
    controller used for several runs starts each afresh. An exception stops the run and is
    raised with the record so far as its attribute `record`."""

    @property
    def period(self) -> float: ...

    def update(
        self,
        t: float,
        lengths: NDArray[np.float64],
        length_rates: NDArray[np.float64],
        currents: NDArray[np.float64],
    ) -> ArrayLike: ...


def holding_state(machine: Machine, q: ArrayLike | None = None) -> tuple[Array, Array]:
    """The state `x = (q, 0, i)` (18,) at rest at pose `q` (default the machine's home) with
    the motor currents that hold it against gravity, and the voltages `v` (6,) that keep those
    currents: eq. 82 at rest, `K_a F = K_t i` with `F` the static strut forces, and eq. 95,
    `v = R i`. An equilibrium of the coupled model: `machine.state_derivative(x, v)` is 0."""
    pose = np.asarray(machine.home if q is None else q, dtype=np.float64)
    if pose.shape != (6,) or not np.all(np.isfinite(pose)):
        raise ValueError(f"q: expected one pose of 6 finite numbers, got shape {pose.shape}")
    d = machine.actuator_model()
    zero = np.zeros(6)
    current = machine.inverse_dynamics(pose, zero, zero) * (d.K_a / d.K_t)
    return np.concatenate([pose, zero, current]), current * d.R


def _matrix(name: str, a: ArrayLike, n: int, definite: bool) -> Array:
    """`a` as a symmetric (n, n) matrix, positive semi-definite (definite: positive
    definite), or a ValueError naming `name`."""
    m = np.asarray(a, dtype=np.float64)
    if m.ndim == 1 and m.shape == (n,):
        m = np.diag(m)
    if m.shape != (n, n):
        raise ValueError(f"{name}: expected shape ({n}, {n}) or ({n},), got {m.shape}")
    if not np.all(np.isfinite(m)):
        raise ValueError(f"{name}: must be finite")
    if not np.allclose(m, m.T, rtol=1e-12, atol=0.0):
        raise ValueError(f"{name}: must be symmetric")
    lowest = float(np.linalg.eigvalsh(m).min())
    scale = float(np.abs(m).max())
    if (definite and not lowest > 0.0) or lowest < -1e-12 * scale:
        need = "positive definite" if definite else "positive semi-definite"
        raise ValueError(f"{name}: must be {need}; its smallest eigenvalue is {lowest:g}")
    return m


class Lqr:
    """Discrete-time LQR on the coupled model (section 9) linearised exactly at an operating
    point: `A, B = machine.linearize(x_op, v_op)`, held over each `period` (zero-order hold:
    `A_d = e^(A T)`, `B_d = int_0^T e^(A s) ds B`), and the gain `K` of the infinite-horizon
    cost `sum x_k' Q x_k + u_k' R u_k` from scipy's `solve_discrete_are`. A `Controller`:
    `machine.simulate(t_end, dt, controller=lqr, sensors=...)` runs it.

    `x_op` (18,): the state `(q, qd, i)` linearised about, e.g. `holding_state(machine)`;
    `v_op` (6,) its voltages (default: those that keep its currents, `R i + K_b n' ldot`).
    `Q` (18, 18) symmetric positive semi-definite, `R` (6, 6) positive definite (or their
    diagonals). `period` (s) the sample period.

    Each `update` estimates the state from the sensors, `q` by forward kinematics from the
    last estimate (the first from `x_op`), `qd = J ldot`, `i` as measured, and returns
    `v = v_ref - K (x - x_ref)`. Without `reference` it regulates to `(x_op, v_op)`; with a
    `reference` trajectory it tracks it, `x_ref = (q, qd, i)` and `v_ref` the model's exact
    feed-forward at `t` (`machine.feedforward`, with joint friction if
    `feedforward_friction`, default `friction`), the gain staying the one of `x_op` (good
    while the motion stays near it: the study's circle about home). `friction` linearises the
    friction model too, which needs every ball slipping faster than its slip band (so not
    at rest: there `linearize` raises ValueError). The reference it tracks is its own:
    `simulate(reference=...)` measures the error against the one given there, so pass the
    same trajectory to both.

    `delay` and `output_delay` (samples, 0 to 64 each): the sensors' delay
    (`Sensors(delay=...)`) and the output's (`simulate(delay=...)`, the computation's
    latency). The gain needs the state when its command takes effect, and a loop that acts on
    an older one is less damped: the default machine's, `max |z|` 0.905 undelayed, is
    unstable (1.08) with one sample of delay uncompensated. With `d = delay + output_delay`
    each update predicts the state at the time its command is applied, from the reading
    and the `d` commands sent since, by the discrete model:
    `dx = A_d^d dx_read + sum_(j=1..d) A_d^(j-1) B_d du_(k-j)` (deviations from the
    reference at their times), and applies the gain to that, with the feed-forward of that
    time: the linearised loop has the undelayed `poles` again. The half-sample lag of
    differenced rates is not modelled. Needs scipy (`pip install "hexapod[control]"`)."""

    def __init__(
        self,
        machine: Machine,
        x_op: ArrayLike,
        Q: ArrayLike,
        R: ArrayLike,
        period: float,
        *,
        v_op: ArrayLike | None = None,
        reference: Trajectory | None = None,
        friction: bool = False,
        feedforward_friction: bool | None = None,
        delay: int = 0,
        output_delay: int = 0,
    ) -> None:
        try:
            from scipy.linalg import (  # type: ignore[import-untyped,unused-ignore]
                expm,
                solve_discrete_are,
            )
        except ImportError as missing:  # pragma: no cover - scipy is in the test extras
            raise ImportError('Lqr needs scipy: pip install "hexapod[control]"') from missing
        period = float(period)
        if not (np.isfinite(period) and period > 0.0):
            raise ValueError(f"period: must be finite and > 0, got {period}")
        x = np.asarray(x_op, dtype=np.float64)
        if x.shape != (18,):
            raise ValueError(f"x_op: expected shape (18,): (q, qd, i), got {x.shape}")
        if not np.all(np.isfinite(x)):
            k = int(np.flatnonzero(~np.isfinite(x))[0])
            raise ValueError(f"x_op: entry {k} is not finite ({x[k]})")
        for name, samples in (("delay", delay), ("output_delay", output_delay)):
            if isinstance(samples, bool) or not isinstance(samples, (int, np.integer)):
                raise ValueError(f"{name}: expected a whole number of samples, got {samples!r}")
            if not 0 <= samples <= MAX_DELAY:
                raise ValueError(f"{name}: expected 0 to {MAX_DELAY} samples, got {samples}")
        q_cost, r_cost = _matrix("Q", Q, 18, False), _matrix("R", R, 6, True)
        drive = machine.actuator_model()
        if v_op is None:
            ldot = machine.jacobian_inv(x[:6]) @ x[6:12]
            v = drive.R * x[12:] + drive.K_b * drive.motor_per_length * ldot
        else:
            v = np.asarray(v_op, dtype=np.float64)
            if v.shape != (6,) or not np.all(np.isfinite(v)):
                raise ValueError(f"v_op: expected 6 finite voltages, got shape {v.shape}")
        a, b = machine.linearize(x, v, friction=friction)
        # Zero-order hold: the exponential of [[A, B], [0, 0]] T.
        aug = np.zeros((24, 24))
        aug[:18, :18], aug[:18, 18:] = a * period, b * period
        e = expm(aug)
        ad, bd = e[:18, :18], e[:18, 18:]
        try:
            p = solve_discrete_are(ad, bd, q_cost, r_cost)
        except (ValueError, np.linalg.LinAlgError) as fail:
            raise ValueError(
                "Q, R: the discrete Riccati equation has no stabilising solution for this "
                "linearisation (every mode must be controllable through B, as it is not "
                "at a limit of the amplifier, and seen by Q): " + str(fail)
            ) from fail
        self._gain = np.linalg.solve(r_cost + bd.T @ p @ bd, bd.T @ p @ ad)
        self._poles = np.linalg.eigvals(ad - bd @ self._gain)
        self._machine, self._period = machine, period
        self._x_op, self._v_op = x, v
        self._reference = reference
        self._ff_friction = friction if feedforward_friction is None else feedforward_friction
        self._a, self._b, self._ad, self._bd = a, b, ad, bd
        # The predictor over the loop's delay d: A_d^d, and A_d^(j-1) B_d for the command
        # sent j samples back (j = 1..d), newest first.
        self._delay, self._output_delay = int(delay), int(output_delay)
        powers = [np.eye(18)]
        for _ in range(self._delay + self._output_delay):
            powers.append(ad @ powers[-1])
        self._ad_delay = powers[-1]
        self._bd_back = [p @ bd for p in powers[:-1]]
        self._sent: list[Array] = []
        self._guess = self._start()

    def _start(self) -> Array:
        """The first guess of forward kinematics: the reference's start, else `x_op`'s pose."""
        if self._reference is None:
            return self._x_op[:6].copy()
        return np.asarray(self._reference.sample(0.0)[0], dtype=np.float64)

    @property
    def period(self) -> float:
        """The sample period (s)."""
        return self._period

    @property
    def delay(self) -> int:
        """The sensors' delay (samples) that each update predicts the state over."""
        return self._delay

    @property
    def output_delay(self) -> int:
        """The output's delay (samples) that each update predicts the state over."""
        return self._output_delay

    @property
    def gain(self) -> Array:
        """`K`, shape (6, 18): V per unit of `(q, qd, i)`."""
        return self._gain.copy()

    @property
    def poles(self) -> NDArray[np.complex128]:
        """The eigenvalues of the closed loop `A_d - B_d K` of the linearised model: all
        inside the unit circle."""
        return self._poles.copy()

    @property
    def linearization(self) -> tuple[Array, Array, Array, Array]:
        """`(A, B, A_d, B_d)`: the continuous linearisation at `x_op` and its zero-order
        hold over `period`."""
        return self._a.copy(), self._b.copy(), self._ad.copy(), self._bd.copy()

    def reset(self) -> None:
        """Forget the last state estimate (the next starts from the reference's start, or
        `x_op` without a reference) and the commands sent (before the first, the reference's
        own are taken as sent). `simulate` calls it before each run."""
        self._guess = self._start()
        self._sent = []

    def state(self, lengths: ArrayLike, length_rates: ArrayLike, currents: ArrayLike) -> Array:
        """The state estimate `(q, qd, i)` (18,) from the sensors' readings."""
        fk = self._machine.fk(np.asarray(lengths, dtype=np.float64), guess=self._guess)
        if not fk.converged:
            raise RuntimeError(
                f"Lqr: forward kinematics of the measured lengths did not converge from the "
                f"last estimate ({fk.iterations} iterations, residual {fk.residual:.3g} m)"
            )
        q = np.asarray(fk.q, dtype=np.float64)
        self._guess = q
        qd = np.linalg.solve(self._machine.jacobian_inv(q), np.asarray(length_rates, dtype=float))
        return np.concatenate([q, qd, np.asarray(currents, dtype=np.float64)])

    def update(
        self,
        t: float,
        lengths: NDArray[np.float64],
        length_rates: NDArray[np.float64],
        currents: NDArray[np.float64],
    ) -> Array:
        """The voltages (6,) for the readings at time `t` (s): `v_ref - K (x - x_ref)`, `x`
        predicted from the readings (of the state `delay` samples ago) to when the voltages
        take effect (`output_delay` samples on), and the reference at that time."""
        x = self.state(lengths, length_rates, currents)
        t = float(t)
        ahead = self._output_delay * self._period
        x_ref, v_ref = self._target(t + ahead)
        d = self._delay + self._output_delay
        if d == 0:
            return v_ref - self._gain @ (x - x_ref)
        # The readings are of time t - delay T (the first reading's state until there is one
        # that old, as `Sensors` reports them).
        x_then, _ = self._target(max(t - self._delay * self._period, 0.0))
        dx = self._ad_delay @ (x - x_then)
        for back, du in zip(self._bd_back, self._sent, strict=False):
            dx += back @ du
        du = -self._gain @ dx
        self._sent = [du, *self._sent[: d - 1]]
        return v_ref + du

    def _target(self, t: float) -> tuple[Array, Array]:
        """`(x_ref, v_ref)` at time `t`: the operating point, or the reference's
        feed-forward."""
        if self._reference is None:
            return self._x_op, self._v_op
        ff = self._machine.feedforward(self._reference, t, friction=self._ff_friction)
        x_ref = np.concatenate([ff.q, ff.qd, ff.current])
        return x_ref, np.asarray(ff.voltage, dtype=np.float64)
