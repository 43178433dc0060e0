"""Control in the loop through Python (issue 16): sensors and their seeds, a controller written
in Python (called once per period, its voltages applied, its exceptions raised with the record),
the amplifier's limits, bad inputs, computed torque's tracking, the PID design, the output
delay and the record's columns. Runs are short: a few hundred samples each."""

from __future__ import annotations

import math
import traceback
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from numpy.typing import NDArray

import hexapod
from hexapod import control

DT = 1e-4  # s, the plant's RK4 step
PERIOD = 1e-3  # s, the controllers' sample period: 10 steps

Voltages = Callable[[float], Any]


@pytest.fixture(scope="module")
def circle() -> hexapod.Trajectory:
    return hexapod.trajectory.tilted_circle("scurve")


def _zero(t: float) -> NDArray[np.float64]:
    return np.zeros(6)


class Recorder:
    """A Python controller that returns `law(t)` and keeps what it was called with."""

    def __init__(self, period: float = PERIOD, law: Voltages = _zero) -> None:
        self.period = period
        self.law = law
        self.t: list[float] = []
        self.lengths: list[NDArray[np.float64]] = []
        self.rates: list[NDArray[np.float64]] = []
        self.currents: list[NDArray[np.float64]] = []
        self.shapes: list[tuple[tuple[int, ...], ...]] = []

    def update(
        self,
        t: float,
        lengths: NDArray[np.float64],
        length_rates: NDArray[np.float64],
        currents: NDArray[np.float64],
    ) -> Any:
        self.t.append(t)
        self.shapes.append((np.shape(lengths), np.shape(length_rates), np.shape(currents)))
        self.lengths.append(np.array(lengths, dtype=float))
        self.rates.append(np.array(length_rates, dtype=float))
        self.currents.append(np.array(currents, dtype=float))
        return self.law(t)


class Raiser:
    """A Python controller whose `k`-th call (from 1) raises `exc`."""

    def __init__(self, k: int, exc: BaseException) -> None:
        self.period = PERIOD
        self.k = k
        self.exc = exc
        self.calls = 0

    def update(self, t: float, lengths: Any, length_rates: Any, currents: Any) -> Any:
        self.calls += 1
        if self.calls == self.k:
            raise self.exc
        return np.zeros(6)


def _array_fields(r: hexapod.Record) -> dict[str, Any]:
    return {k: r[k] for k in r if isinstance(r[k], np.ndarray)}


# --- Seeds ---------------------------------------------------------------------------------


def _noisy_run(
    m: hexapod.Machine, circle: hexapod.Trajectory, seed: int
) -> tuple[hexapod.Record, Recorder]:
    sensors = control.Sensors(
        resolution=1e-6, rates="difference", length_noise=2e-6, current_noise=0.01, seed=seed
    )
    pid = control.Pid.designed(m, PERIOD, 60.0)
    r = m.simulate(0.05, DT, controller=pid, reference=circle, sensors=sensors)
    seen = Recorder()
    m.simulate(0.02, DT, controller=seen, reference=circle, sensors=sensors)
    return r, seen


def test_same_seed_gives_the_same_record_bit_for_bit(
    ss: hexapod.Machine, circle: hexapod.Trajectory
) -> None:
    a, seen_a = _noisy_run(ss, circle, 7)
    b, seen_b = _noisy_run(ss, circle, 7)
    fields = _array_fields(a)
    for name in ("t", "q", "qd", "current", "l", "voltage", "command", "saturated", "q_ref"):
        assert name in fields
    for name, value in fields.items():
        assert np.array_equal(value, b[name]), name
    assert np.array_equal(np.array(seen_a.lengths), np.array(seen_b.lengths))
    assert np.array_equal(np.array(seen_a.currents), np.array(seen_b.currents))


def test_different_seeds_give_different_noise(
    ss: hexapod.Machine, circle: hexapod.Trajectory
) -> None:
    a, seen_a = _noisy_run(ss, circle, 7)
    b, seen_b = _noisy_run(ss, circle, 8)
    for name in ("q", "current", "voltage", "command"):
        assert not np.array_equal(a[name], b[name]), name
    assert not np.array_equal(np.array(seen_a.lengths), np.array(seen_b.lengths))
    assert not np.array_equal(np.array(seen_a.currents), np.array(seen_b.currents))


def test_noise_has_the_standard_deviations_asked_for(
    ss: hexapod.Machine, circle: hexapod.Trajectory
) -> None:
    sensors = control.Sensors(length_noise=1e-5, rate_noise=1e-4, current_noise=0.01, seed=3)
    seen = Recorder(period=DT)
    r = ss.simulate(0.1, DT, controller=seen, reference=circle, sensors=sensors)
    true_rates = np.array([ss.strut_velocities(q, qd) for q, qd in zip(r.q, r.qd, strict=True)])
    for got, true, sigma in [
        (seen.lengths, r.l, 1e-5),
        (seen.rates, true_rates, 1e-4),
        (seen.currents, r.current, 0.01),
    ]:
        noise = np.array(got) - true[:-1]  # 1000 samples x 6 channels
        assert abs(noise.std() / sigma - 1.0) < 0.05
        assert abs(noise.mean()) < 0.1 * sigma


def test_encoder_quantizes_and_rates_are_backward_differences(
    ss: hexapod.Machine, circle: hexapod.Trajectory
) -> None:
    res = 1e-6
    seen = Recorder(law=lambda t: np.full(6, 3.0))
    sensors = control.Sensors(resolution=res, rates="difference")
    r = ss.simulate(0.01, DT, controller=seen, reference=circle, sensors=sensors)
    lengths = np.array(seen.lengths)
    counts = lengths / res
    assert np.abs(counts - np.round(counts)).max() < 1e-6
    assert np.abs(lengths - r.l[:-1]).max() <= res
    rates = np.array(seen.rates)
    assert np.array_equal(rates[0], np.zeros(6))  # the first sample has no previous one
    np.testing.assert_allclose(rates[1:], np.diff(lengths, axis=0) / PERIOD, rtol=0, atol=1e-12)


def test_sensor_delay_shows_the_measurement_whole_samples_late(
    ss: hexapod.Machine, circle: hexapod.Trajectory
) -> None:
    seen = Recorder(law=lambda t: np.full(6, 3.0))
    r = ss.simulate(0.01, DT, controller=seen, reference=circle, sensors=control.Sensors(delay=2))
    lengths = np.array(seen.lengths)
    assert np.array_equal(lengths[2:], r.l[: len(lengths) - 2])
    assert np.array_equal(lengths[:2], np.stack([r.l[0], r.l[0]]))  # the first one repeated
    assert not np.array_equal(r.l[1], r.l[0])


# --- A controller written in Python --------------------------------------------------------


@pytest.mark.parametrize(("period", "t_end"), [(PERIOD, 0.01), (2 * DT, 0.004), (3 * DT, 0.001)])
def test_python_controller_is_called_once_per_period(
    ss: hexapod.Machine, circle: hexapod.Trajectory, period: float, t_end: float
) -> None:
    seen = Recorder(period=period, law=lambda t: np.full(6, 3.0))
    r = ss.simulate(t_end, DT, controller=seen, reference=circle)
    n = math.ceil(t_end / period - 1e-9)  # samples at k period < t_end
    assert len(seen.t) == n
    np.testing.assert_allclose(seen.t, np.arange(n) * period, rtol=1e-12, atol=1e-15)
    assert all(s == ((6,), (6,), (6,)) for s in seen.shapes)
    # One row per sample and one at the end; the ideal sensors read the record's rows.
    assert np.array_equal(r.t[:-1], np.array(seen.t)) and r.t[-1] == pytest.approx(t_end)
    assert np.array_equal(np.array(seen.lengths), r.l[:-1])
    assert np.array_equal(np.array(seen.currents), r.current[:-1])
    true_rates = [ss.strut_velocities(q, qd) for q, qd in zip(r.q[:-1], r.qd[:-1], strict=True)]
    np.testing.assert_allclose(np.array(seen.rates), true_rates, rtol=0, atol=1e-15)


def test_python_controller_is_called_once_per_period_with_record_every(
    ss: hexapod.Machine, circle: hexapod.Trajectory
) -> None:
    seen = Recorder()
    r = ss.simulate(0.01, DT, controller=seen, reference=circle, record_every=4)
    assert len(seen.t) == 10
    np.testing.assert_allclose(r.t, [0.0, 0.004, 0.008, 0.01], rtol=1e-12)


def test_python_controller_voltages_are_applied(
    ss: hexapod.Machine, circle: hexapod.Trajectory
) -> None:
    v = np.array([3.0, -2.0, 1.5, 0.0, -4.0, 2.5])
    r = ss.simulate(0.01, DT, controller=Recorder(law=lambda t: v), reference=circle)
    assert np.array_equal(r.command, np.tile(v, (len(r.t), 1)))
    assert np.array_equal(r.voltage, r.command)  # no amplifier limit
    assert not r.saturated.any()
    # And they drive the plant: the same voltages open loop give the same motion.
    open_loop = ss.simulate(
        0.01, DT, np.tile(v, (100, 1)), x0=np.concatenate([r.q[0], r.qd[0], r.current[0]])
    )
    np.testing.assert_allclose(open_loop.q[::10], r.q, rtol=0, atol=1e-12)


def test_python_controller_voltages_are_clipped_by_the_amplifier(
    ss: hexapod.Machine, circle: hexapod.Trajectory
) -> None:
    plant = ss.replace(actuator={"voltage_max": 20.0})
    v = np.array([30.0, -30.0, 10.0, 0.0, 25.0, -5.0])
    r = plant.simulate(0.005, DT, controller=Recorder(law=lambda t: v), reference=circle)
    assert np.array_equal(r.command, np.tile(v, (len(r.t), 1)))
    assert np.array_equal(r.voltage, np.tile(np.clip(v, -20.0, 20.0), (len(r.t), 1)))
    flags = np.array([1, 1, 0, 0, 1, 0], dtype=np.uint8)
    assert np.array_equal(r.saturated[:-1], np.tile(flags, (len(r.t) - 1, 1)))
    assert not r.saturated[-1].any()  # no sample period starts at the end


# --- Exceptions in a Python controller -----------------------------------------------------


@pytest.mark.parametrize("k", [1, 4])
def test_exception_in_python_controller_stops_the_run_with_the_record(
    ss: hexapod.Machine, circle: hexapod.Trajectory, k: int
) -> None:
    exc = RuntimeError("the controller broke")
    c = Raiser(k, exc)
    with pytest.raises(RuntimeError, match=r"^the controller broke$") as info:
        ss.simulate(0.01, DT, controller=c, reference=circle)
    assert info.value is exc
    assert c.calls == k  # not called again after raising
    frames = traceback.extract_tb(info.value.__traceback__)
    assert any(f.name == "update" and f.filename == __file__ for f in frames)
    r = info.value.record  # type: ignore[attr-defined]
    assert r.status == "stopped"
    np.testing.assert_allclose(r.t, np.arange(k) * PERIOD, rtol=1e-12, atol=1e-15)
    for name, value in _array_fields(r).items():
        assert len(value) == k, name
    # The rows kept are those of a run that does not fail.
    good = ss.simulate((k - 1) * PERIOD or PERIOD, DT, controller=Raiser(0, exc), reference=circle)
    assert np.array_equal(r.q, good.q[:k])


def test_keyboard_interrupt_in_python_controller_carries_the_record(
    ss: hexapod.Machine, circle: hexapod.Trajectory
) -> None:
    with pytest.raises(KeyboardInterrupt) as info:
        ss.simulate(0.01, DT, controller=Raiser(4, KeyboardInterrupt()), reference=circle)
    r = info.value.record  # type: ignore[attr-defined]
    assert r.status == "interrupted"
    np.testing.assert_allclose(r.t, np.arange(4) * PERIOD, rtol=1e-12, atol=1e-15)


# --- The amplifier's limits ----------------------------------------------------------------


def _track(plant: hexapod.Machine, circle: hexapod.Trajectory, period: float) -> hexapod.Record:
    pid = control.Pid.designed(plant, period, 60.0)  # no feed-forward: large corrections
    r = plant.simulate(0.3, DT, controller=pid, reference=circle, friction=True)
    assert r.status == "ok", r.message
    return r


@pytest.mark.parametrize("period", [DT, PERIOD])
def test_voltage_limit_is_never_exceeded(
    ss: hexapod.Machine, circle: hexapod.Trajectory, period: float
) -> None:
    free = _track(ss, circle, period)
    assert np.abs(free.voltage).max() > 20.0  # without a limit the PID asks for more
    r = _track(ss.replace(actuator={"voltage_max": 5.0}), circle, period)
    assert np.abs(r.voltage).max() <= 5.0
    assert np.abs(r.voltage).max() == 5.0
    assert set(np.unique(r.saturated)) == {0, 1}
    # Flag 1 exactly where the command in force is beyond the limit.
    assert np.array_equal(r.saturated[:-1] == 1, np.abs(r.command[:-1]) > 5.0)
    assert np.array_equal(r.voltage, np.clip(r.command, -5.0, 5.0))


@pytest.mark.parametrize("period", [DT, PERIOD])
def test_current_limit_is_never_exceeded(
    ss: hexapod.Machine, circle: hexapod.Trajectory, period: float
) -> None:
    free = _track(ss, circle, period)
    assert np.abs(free.current).max() > 6.0
    # Above the start's holding current (3.9 A), which the amplifier lets decay, not jump.
    r = _track(ss.replace(actuator={"current_max": 5.0}), circle, period)
    assert np.abs(r.current).max() <= 5.0 + 1e-9
    assert set(np.unique(r.saturated)) == {0, 2}


def test_both_limits_set_both_flags(ss: hexapod.Machine, circle: hexapod.Trajectory) -> None:
    r = _track(ss.replace(actuator={"voltage_max": 5.0, "current_max": 5.0}), circle, PERIOD)
    assert np.abs(r.voltage).max() <= 5.0
    assert np.abs(r.current).max() <= 5.0 + 1e-9
    assert 3 in set(np.unique(r.saturated))


def _with_limits_toml(m: hexapod.Machine, lines: str) -> str:
    text = m.to_toml_str()
    assert text.count("[actuator]\n") == 1
    return text.replace("[actuator]\n", "[actuator]\n" + lines)


def test_limits_from_a_machine_file_and_dict(
    ss: hexapod.Machine, circle: hexapod.Trajectory, tmp_path: Path
) -> None:
    path = tmp_path / "limited.toml"
    path.write_text(_with_limits_toml(ss, "voltage_max = 5.0\ncurrent_max = 5.0\n"))
    from_file = hexapod.Machine.from_toml(path)
    d = ss.to_dict()
    d["actuator"] = {**d["actuator"], "voltage_max": 5.0, "current_max": 5.0}
    from_dict = hexapod.Machine.from_dict(d)
    replaced = ss.replace(actuator={"voltage_max": 5.0, "current_max": 5.0})
    assert from_file == from_dict == replaced
    assert from_file.actuator is not None
    assert from_file.actuator["voltage_max"] == 5.0 and from_file.actuator["current_max"] == 5.0
    r = _track(from_file, circle, PERIOD)
    assert np.abs(r.voltage).max() <= 5.0
    assert np.abs(r.current).max() <= 5.0 + 1e-9
    assert r.saturated.any()


def test_limit_keys_round_trip(ss: hexapod.Machine, tmp_path: Path) -> None:
    m = ss.replace(actuator={"voltage_max": 48.0, "current_max": 7.5})
    d = m.to_dict()
    assert d["actuator"]["voltage_max"] == 48.0 and d["actuator"]["current_max"] == 7.5
    assert hexapod.Machine.from_dict(d) == m
    assert hexapod.Machine.from_toml_str(m.to_toml_str()) == m
    path = tmp_path / "m.toml"
    m.to_toml(path)
    assert hexapod.Machine.from_toml(path) == m
    assert "voltage_max" not in (ss.actuator or {})  # absent unless given
    assert "voltage_max" not in ss.to_toml_str() and "current_max" not in ss.to_toml_str()


@pytest.mark.parametrize("key", ["voltage_max", "current_max"])
@pytest.mark.parametrize("value", [0.0, -1.0, float("nan"), float("inf")])
def test_bad_limit_in_a_machine_file_is_named(ss: hexapod.Machine, key: str, value: float) -> None:
    field = f"actuator.{key}"
    d = ss.to_dict()
    d["actuator"] = {**d["actuator"], key: value}
    with pytest.raises(hexapod.MachineFileError, match=field) as info:
        hexapod.Machine.from_dict(d)
    assert info.value.field == field
    with pytest.raises(hexapod.MachineFileError, match=field) as info:
        hexapod.Machine.from_toml_str(_with_limits_toml(ss, f"{key} = {value!r}\n"))
    assert info.value.field == field
    with pytest.raises(hexapod.MachineFileError, match=field):
        ss.replace(actuator={key: value})


# --- Bad inputs ----------------------------------------------------------------------------


def _raises_naming(argument: str, call: Callable[[], object]) -> hexapod.HexapodError:
    with pytest.raises(hexapod.HexapodError) as info:
        call()
    assert info.value.argument == argument
    assert str(info.value).startswith(f"{argument}: "), str(info.value)
    return info.value


_ZEROS = np.zeros(6)


class Fixed:
    def __init__(self, period: float, out: Any = _ZEROS) -> None:
        self.period = period
        self.out = out

    def update(self, t: float, lengths: Any, length_rates: Any, currents: Any) -> Any:
        return self.out


@pytest.mark.parametrize(
    "make",
    [
        lambda m: Fixed(2.5e-4),
        lambda m: Fixed(1e-5),
        lambda m: control.Pid(m, 2.5e-4, 1.0, 0.0, 0.0),
        lambda m: control.ComputedTorque(m, 2.5e-4, 60.0),
    ],
    ids=["python", "python-below-dt", "pid", "computed-torque"],
)
def test_period_not_a_whole_number_of_steps(
    ss: hexapod.Machine, circle: hexapod.Trajectory, make: Callable[[hexapod.Machine], Any]
) -> None:
    c = make(ss)
    e = _raises_naming("period", lambda: ss.simulate(0.01, DT, controller=c, reference=circle))
    assert "whole number of steps" in str(e)


@pytest.mark.parametrize("period", [0.0, -1e-3, float("nan"), float("inf")])
def test_period_not_positive_finite(
    ss: hexapod.Machine, circle: hexapod.Trajectory, period: float
) -> None:
    _raises_naming(
        "period", lambda: ss.simulate(0.01, DT, controller=Fixed(period), reference=circle)
    )
    _raises_naming("period", lambda: control.Pid(ss, period, 1.0, 0.0, 0.0))
    _raises_naming("period", lambda: control.ComputedTorque(ss, period, 60.0))


@pytest.mark.parametrize("gain", ["kp", "ki", "kd"])
@pytest.mark.parametrize(
    "value", [-1.0, float("nan"), float("inf"), [1.0, 1.0, 1.0, -1.0, 1.0, 1.0]]
)
def test_pid_gains_negative_or_not_finite(ss: hexapod.Machine, gain: str, value: Any) -> None:
    gains: dict[str, Any] = {"kp": 1.0, "ki": 1.0, "kd": 1.0, gain: value}
    _raises_naming(gain, lambda: control.Pid(ss, PERIOD, **gains))


@pytest.mark.parametrize("gain", ["kp", "ki", "kd"])
def test_pid_gains_of_the_wrong_shape(ss: hexapod.Machine, gain: str) -> None:
    gains: dict[str, Any] = {"kp": 1.0, "ki": 1.0, "kd": 1.0, gain: np.ones(3)}
    _raises_naming(gain, lambda: control.Pid(ss, PERIOD, **gains))


@pytest.mark.parametrize("argument", ["bandwidth", "damping"])
@pytest.mark.parametrize("value", [-1.0, 0.0, float("nan"), [60.0, 60.0, -1.0, 60.0, 60.0, 60.0]])
def test_computed_torque_gains_negative_or_not_finite(
    ss: hexapod.Machine, argument: str, value: Any
) -> None:
    kwargs: dict[str, Any] = {"bandwidth": 60.0, argument: value}
    _raises_naming(argument, lambda: control.ComputedTorque(ss, PERIOD, **kwargs))


def test_pid_and_its_design_gains_per_strut(ss: hexapod.Machine) -> None:
    kp = np.arange(1.0, 7.0)
    pid = control.Pid(ss, PERIOD, kp, 2.0, 0.5)
    assert np.array_equal(pid.kp, kp)
    assert np.array_equal(pid.ki, np.full(6, 2.0)) and np.array_equal(pid.kd, np.full(6, 0.5))
    assert pid.period == PERIOD and pid.feedforward == "none" and pid.design is None
    ct = control.ComputedTorque(ss, PERIOD, 60.0, damping=0.5)
    assert np.array_equal(ct.kp, np.full(6, 3600.0))
    assert np.array_equal(ct.kd, np.full(6, 60.0))
    assert ct.period == PERIOD and not ct.friction


@pytest.mark.parametrize("kind", ["pid", "computed-torque", "python"])
def test_reference_shorter_than_t_end(ss: hexapod.Machine, kind: str) -> None:
    short = hexapod.Trajectory.dwell(ss.home, 0.005)
    c: Any = {
        "pid": control.Pid(ss, PERIOD, 1.0, 0.0, 0.0),
        "computed-torque": control.ComputedTorque(ss, PERIOD, 60.0),
        "python": Fixed(PERIOD),
    }[kind]
    e = _raises_naming("reference", lambda: ss.simulate(0.01, DT, controller=c, reference=short))
    assert "0.005" in str(e) and "0.01" in str(e)


@pytest.mark.parametrize("kind", ["pid", "computed-torque"])
def test_controller_model_with_other_struts(
    ss: hexapod.Machine, circle: hexapod.Trajectory, kind: str
) -> None:
    us = hexapod.Machine.ingersoll("US")
    c: Any = (
        control.Pid(us, PERIOD, 1.0, 0.0, 0.0)
        if kind == "pid"
        else control.ComputedTorque(us, PERIOD, 60.0)
    )
    e = _raises_naming("controller", lambda: ss.simulate(0.01, DT, controller=c, reference=circle))
    assert "US" in str(e) and "SS" in str(e)


@pytest.mark.parametrize(
    ("out", "said"),
    [
        (np.zeros(3), "(3,)"),
        (np.zeros((2, 6)), "(2, 6)"),
        ("abcdef", "str"),
        (["a"] * 6, "list"),
        (None, "NoneType"),
    ],
    ids=["(3,)", "(2,6)", "str", "strings", "None"],
)
def test_python_controller_voltages_of_the_wrong_shape(
    ss: hexapod.Machine, circle: hexapod.Trajectory, out: Any, said: str
) -> None:
    e = _raises_naming(
        "controller", lambda: ss.simulate(0.01, DT, controller=Fixed(PERIOD, out), reference=circle)
    )
    assert said in str(e) and "(6,)" in str(e)
    r = e.record  # type: ignore[attr-defined]
    assert r.status == "stopped" and np.array_equal(r.t, [0.0])


@pytest.mark.parametrize("bad", [float("nan"), float("inf")])
def test_python_controller_non_finite_voltage(
    ss: hexapod.Machine, circle: hexapod.Trajectory, bad: float
) -> None:
    out = np.array([0.0, 0.0, bad, 0.0, 0.0, 0.0])
    e = _raises_naming(
        "controller", lambda: ss.simulate(0.01, DT, controller=Fixed(PERIOD, out), reference=circle)
    )
    assert e.index == 2
    assert "[2]" in str(e) and "not finite" in str(e)


def test_controller_and_voltage_both_given(ss: hexapod.Machine, circle: hexapod.Trajectory) -> None:
    _raises_naming(
        "controller",
        lambda: ss.simulate(
            0.01, DT, np.zeros((100, 6)), controller=Fixed(PERIOD), reference=circle
        ),
    )


def test_controller_without_reference(ss: hexapod.Machine) -> None:
    _raises_naming("reference", lambda: ss.simulate(0.01, DT, controller=Fixed(PERIOD)))


def test_reference_that_is_not_a_trajectory(ss: hexapod.Machine) -> None:
    samples: Any = np.zeros((10, 6))
    _raises_naming(
        "reference", lambda: ss.simulate(0.01, DT, controller=Fixed(PERIOD), reference=samples)
    )


def test_sensors_that_is_not_a_sensors(ss: hexapod.Machine, circle: hexapod.Trajectory) -> None:
    word: Any = "ideal"
    _raises_naming(
        "sensors",
        lambda: ss.simulate(0.01, DT, controller=Fixed(PERIOD), reference=circle, sensors=word),
    )


@pytest.mark.parametrize("delay", [-1, 65, 1.5, 2**70])
def test_bad_delay(ss: hexapod.Machine, circle: hexapod.Trajectory, delay: Any) -> None:
    _raises_naming(
        "delay",
        lambda: ss.simulate(0.01, DT, controller=Fixed(PERIOD), reference=circle, delay=delay),
    )


@pytest.mark.parametrize("argument", ["reference", "sensors", "delay"])
def test_closed_loop_arguments_without_a_controller(
    ss: hexapod.Machine, circle: hexapod.Trajectory, argument: str
) -> None:
    given: dict[str, Any] = {
        "reference": circle,
        "sensors": control.Sensors(),
        "delay": 1,
    }
    kwargs = {argument: given[argument]}
    _raises_naming(argument, lambda: ss.simulate(0.01, DT, np.zeros((100, 6)), **kwargs))


@pytest.mark.parametrize(
    "controller",
    [object(), type("NoUpdate", (), {"period": PERIOD})()],
    ids=["object", "no-update"],
)
def test_controller_that_is_not_one(
    ss: hexapod.Machine, circle: hexapod.Trajectory, controller: Any
) -> None:
    _raises_naming(
        "controller", lambda: ss.simulate(0.01, DT, controller=controller, reference=circle)
    )


@pytest.mark.parametrize(
    ("kwargs", "argument"),
    [
        ({"rates": "bogus"}, "rates"),
        ({"resolution": -1.0}, "resolution"),
        ({"resolution": float("nan")}, "resolution"),
        ({"length_noise": -1e-6}, "length_noise"),
        ({"rate_noise": float("nan")}, "rate_noise"),
        ({"current_noise": -0.1}, "current_noise"),
        ({"seed": -1}, "seed"),
        ({"delay": 100}, "delay"),
        ({"delay": -1}, "delay"),
        ({"seed": 2**70}, "seed"),
        ({"seed": "x"}, "seed"),
        ({"delay": 1.5}, "delay"),
        ({"delay": True}, "delay"),
    ],
)
def test_bad_sensors(kwargs: dict[str, Any], argument: str) -> None:
    _raises_naming(argument, lambda: control.Sensors(**kwargs))


def test_sensors_keep_their_settings() -> None:
    s = control.Sensors(
        resolution=1e-6,
        rates="difference",
        length_noise=1e-7,
        rate_noise=1e-5,
        current_noise=0.02,
        seed=42,
        delay=3,
    )
    assert (s.resolution, s.rates, s.length_noise, s.rate_noise) == (1e-6, "difference", 1e-7, 1e-5)
    assert (s.current_noise, s.seed, s.delay) == (0.02, 42, 3)
    ideal = control.Sensors()
    assert (ideal.resolution, ideal.rates, ideal.delay) == (0.0, "ideal", 0)


@pytest.mark.parametrize(
    ("call", "argument"),
    [
        (lambda m, c: m.simulate(0.01, DT), "voltage"),
        (lambda m, c: m.simulate(0.01, DT, controller=object(), reference=c), "controller"),
    ],
    ids=["no-input", "not-a-controller"],
)
def test_error_messages_have_no_runs_of_spaces(
    ss: hexapod.Machine, circle: hexapod.Trajectory, call: Any, argument: str
) -> None:
    e = _raises_naming(argument, lambda: call(ss, circle))
    assert "  " not in str(e), str(e)


# --- Computed torque -----------------------------------------------------------------------


def _rotation_angle(m: hexapod.Machine, q: NDArray[Any], q_ref: NDArray[Any]) -> NDArray[Any]:
    r = np.array([m.rotation(x) for x in q])
    r_ref = np.array([m.rotation(x) for x in q_ref])
    e = np.einsum("nji,njk->nik", r_ref, r)
    vee = np.stack([e[:, 2, 1] - e[:, 1, 2], e[:, 0, 2] - e[:, 2, 0], e[:, 1, 0] - e[:, 0, 1]], 1)
    cos = (np.trace(e, axis1=1, axis2=2) - 1.0) / 2.0
    angle: NDArray[Any] = np.arctan2(np.linalg.norm(vee, axis=1) / 2.0, cos)
    return angle


def test_computed_torque_tracks_the_scurve_circle_on_the_exact_model(
    ss: hexapod.Machine, circle: hexapod.Trajectory
) -> None:
    ct = control.ComputedTorque(ss, DT, 60.0)
    r = ss.simulate(0.5, DT, controller=ct, reference=circle)
    assert r.status == "ok", r.message
    assert len(r.t) == 5001
    assert r.position_error.max() <= 1e-6
    assert r.orientation_error.max() <= 1e-6
    # The platform moved: the bound is not met by standing still.
    assert np.linalg.norm(r.q[-1, :3] - r.q[0, :3]) > 1e-3


@pytest.mark.parametrize("bandwidth", [40.0, 60.0])
@pytest.mark.parametrize(
    "offset", [[1e-3, 0.0, 0.0], [0.0, 0.0, 1e-3], [0.6e-3, -0.8e-3, 0.0]], ids=["x", "z", "xy"]
)
def test_computed_torque_converges_at_the_designed_rate(
    ss: hexapod.Machine, circle: hexapod.Trajectory, bandwidth: float, offset: list[float]
) -> None:
    """Started 1 mm off the reference (at rest, with the hold current), the critically damped
    error e'' + 2 w e' + w^2 e = 0 decays as e0 (1 + w t) exp(-w t)."""
    start = circle.sample([0.0])
    hold = ss.feedforward(circle, [0.0]).current[0]
    x0 = np.concatenate([start[0][0] + np.array([*offset, 0.0, 0.0, 0.0]), start[1][0], hold])
    ct = control.ComputedTorque(ss, DT, bandwidth)
    r = ss.simulate(0.15, DT, controller=ct, reference=circle, x0=x0)
    assert r.status == "ok", r.message
    assert r.position_error[0] == pytest.approx(1e-3, rel=1e-12)
    wt = bandwidth * r.t
    early = r.t <= 4.5 / bandwidth  # while the error is well above the tracking error
    predicted = 1e-3 * (1.0 + wt) * np.exp(-wt)
    np.testing.assert_allclose(r.position_error[early], predicted[early], rtol=0.01)
    fit = (r.t > 0.5 / bandwidth) & early
    rate = -np.polyfit(r.t[fit], np.log(r.position_error[fit] / (1.0 + wt[fit])), 1)[0]
    assert rate == pytest.approx(bandwidth, rel=0.01)


def test_computed_torque_with_a_model_that_differs_tracks_worse(
    ss: hexapod.Machine, circle: hexapod.Trajectory
) -> None:
    heavy = ss.replace(payload={"mass": 60.0})  # the model believes in a payload
    exact = ss.simulate(
        0.2, DT, controller=control.ComputedTorque(ss, PERIOD, 60.0), reference=circle
    )
    mismatched = ss.simulate(
        0.2, DT, controller=control.ComputedTorque(heavy, PERIOD, 60.0), reference=circle
    )
    assert exact.status == mismatched.status == "ok"
    assert mismatched.position_error.max() > 2.0 * exact.position_error.max()


# --- The PID design ------------------------------------------------------------------------


def test_pid_design(ss: hexapod.Machine) -> None:
    d = control.design_pid(ss, 60.0, 0.7)
    assert d.poles.shape == (6, 4)
    assert d.poles.dtype == np.complex128
    assert (d.poles.real < 0).all()
    assert d.kp > 0 and d.ki > 0 and d.kd >= 0
    assert (d.bandwidth, d.damping) == (60.0, 0.7)
    lo, hi = d.inertia_range
    assert 0 < lo <= d.inertia <= hi
    assert d.modes.shape == (6,) and d.modes[0] == lo and d.modes[-1] == hi
    assert "home" in d.assumptions
    # For the inertia it designed for, the linearized drive with these gains (eqs. 82, 94-96:
    # mu l'' + V_a l' = K_t i, L i' + R i + K_b n l' = v) has its dominant pair at the
    # bandwidth with the damping asked for.
    a = ss.actuator_model()
    mu = d.inertia
    char = [
        a.L * mu,
        a.R * mu + a.L * a.V_a,
        a.R * a.V_a + a.K_t * a.K_b * a.motor_per_length + a.K_t * d.kd,
        a.K_t * d.kp,
        a.K_t * d.ki,
    ]
    roots = np.roots(char)
    pair = roots[np.argmax(np.abs(roots.imag))]
    assert abs(pair) == pytest.approx(60.0, rel=1e-6)
    assert -pair.real / abs(pair) == pytest.approx(0.7, rel=1e-6)


def test_pid_design_poles_are_the_linearized_closed_loops(ss: hexapod.Machine) -> None:
    """The plant linearized at home at rest by finite differences of `state_derivative`,
    closed by the designed PID (continuous time): each designed pole has its own eigenvalue
    within 5 % (the design leaves out gravity's stiffness)."""
    d = control.design_pid(ss, 60.0, 0.7)
    q0 = ss.home
    hold = ss.feedforward(hexapod.Trajectory.dwell(q0, 0.01), [0.0])
    v0 = hold.voltage[0]
    x0 = np.concatenate([q0, np.zeros(6), hold.current[0]])
    assert np.abs(ss.state_derivative(x0, v0)).max() < 1e-9  # an equilibrium
    fx = np.zeros((18, 18))
    for k in range(18):
        h = 1e-6 * max(abs(x0[k]), 1e-3)
        e = np.zeros(18)
        e[k] = h
        fx[:, k] = (ss.state_derivative(x0 + e, v0) - ss.state_derivative(x0 - e, v0)) / (2 * h)
    fv = np.zeros((18, 6))
    for k in range(6):
        e = np.zeros(6)
        e[k] = 1e-3
        fv[:, k] = (ss.state_derivative(x0, v0 + e) - ss.state_derivative(x0, v0 - e)) / 2e-3
    ji = ss.jacobian_inv(q0)
    # v = kp (l_ref - l) + ki z - kd l', z' = l_ref - l: with l' = J^-1 qd at rest.
    gain = np.hstack([-d.kp * ji, -d.kd * ji, np.zeros((6, 6))])
    a = np.zeros((24, 24))
    a[:18, :18] = fx + fv @ gain
    a[:18, 18:] = fv * d.ki
    a[18:, :6] = -ji
    eigenvalues = list(np.linalg.eigvals(a))
    for p in d.poles.ravel():
        k = int(np.argmin([abs(g - p) for g in eigenvalues]))
        assert abs(eigenvalues[k] - p) <= 0.05 * abs(p), (p, eigenvalues[k])
        eigenvalues.pop(k)


def test_designed_pid_keeps_its_design(ss: hexapod.Machine) -> None:
    pid = control.Pid.designed(ss, PERIOD, 60.0)
    assert pid.design is not None
    d = control.design_pid(ss, 60.0)
    assert (pid.design.kp, pid.design.ki, pid.design.kd) == (d.kp, d.ki, d.kd)
    assert np.array_equal(pid.kp, np.full(6, d.kp))
    assert np.array_equal(pid.ki, np.full(6, d.ki))
    assert np.array_equal(pid.kd, np.full(6, d.kd))
    assert np.array_equal(pid.design.poles, d.poles)


@pytest.mark.parametrize(
    "call",
    [
        lambda m: control.design_pid(m, 1e4, 0.7),
        lambda m: control.Pid.designed(m, PERIOD, 1e4),
        lambda m: control.design_pid(m, -1.0),
        lambda m: control.design_pid(m, float("nan")),
    ],
    ids=["design-too-high", "designed-too-high", "negative", "nan"],
)
def test_pid_design_refuses_bandwidth(
    ss: hexapod.Machine, call: Callable[[hexapod.Machine], object]
) -> None:
    _raises_naming("bandwidth", lambda: call(ss))


def test_pid_design_refuses_damping(ss: hexapod.Machine) -> None:
    _raises_naming("damping", lambda: control.design_pid(ss, 60.0, -0.7))


def test_pid_options(ss: hexapod.Machine) -> None:
    assert control.Pid(ss, PERIOD, 1.0, 0.0, 0.0, feedforward="model", friction=True).friction
    assert control.Pid(ss, PERIOD, 1.0, 0.0, 0.0, feedforward="drive").feedforward == "drive"
    bogus: Any = "bogus"
    _raises_naming("feedforward", lambda: control.Pid(ss, PERIOD, 1.0, 0.0, 0.0, bogus))
    _raises_naming(
        "friction", lambda: control.Pid(ss, PERIOD, 1.0, 0.0, 0.0, "none", friction=True)
    )


# --- The output delay ----------------------------------------------------------------------


def _step(t: float) -> NDArray[np.float64]:
    return np.full(6, 2.0) if t >= 0.003 - 1e-12 else np.zeros(6)


@pytest.mark.parametrize("delay", [1, 2, 3])
def test_delay_shows_the_output_whole_samples_later(
    ss: hexapod.Machine, circle: hexapod.Trajectory, delay: int
) -> None:
    prompt = ss.simulate(0.01, DT, controller=Recorder(law=_step), reference=circle)
    late = ss.simulate(0.01, DT, controller=Recorder(law=_step), reference=circle, delay=delay)
    step_at = int(np.argmax(prompt.command[:, 0] == 2.0))
    assert step_at == 3 and (prompt.command[:step_at] == 0.0).all()
    assert np.array_equal(late.command[delay:], prompt.command[: len(prompt.t) - delay])
    assert np.array_equal(late.voltage, late.command)
    assert not np.array_equal(late.q, prompt.q)


# --- The record's columns ------------------------------------------------------------------


def test_record_columns(ss: hexapod.Machine, circle: hexapod.Trajectory) -> None:
    plant = ss.replace(actuator={"voltage_max": 5.0})
    r = plant.simulate(
        0.1, DT, controller=control.Pid.designed(plant, PERIOD, 60.0), reference=circle
    )
    n = len(r.t)
    assert n == 101
    q_ref, qd_ref, _, _ = circle.sample(r.t)
    assert np.array_equal(r.q_ref, q_ref)
    assert r.q_ref.shape == (n, 6)
    expected = np.linalg.norm(r.q[:, :3] - r.q_ref[:, :3], axis=1)
    np.testing.assert_allclose(r.position_error, expected, rtol=0, atol=1e-15)
    np.testing.assert_allclose(
        r.orientation_error, _rotation_angle(plant, r.q, r.q_ref), rtol=0, atol=1e-12
    )
    assert r.position_error.max() > 1e-6  # a PID at a 5 V limit does not track exactly
    assert r.saturated.dtype == np.uint8 and r.saturated.shape == (n, 6)
    for name in ("q", "qd", "current", "l", "voltage", "command"):
        assert r[name].shape == (n, 6), name
    assert r.position_error.shape == (n,) and r.orientation_error.shape == (n,)
    np.testing.assert_allclose(r.l, np.array([plant.ik(q) for q in r.q]), rtol=0, atol=1e-15)
    assert r.status == "ok" and r.message is None
    # The default start: the reference's start pose and rate.
    assert np.array_equal(r.q[0], q_ref[0]) and np.array_equal(r.qd[0], qd_ref[0])
