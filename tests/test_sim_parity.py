"""The simulations of hexa-core's `sim::run` tests, made through Python: the same records bit
for bit. Both sides compare a digest of every bit of the record (times, states, voltages,
status) with tests/data/simulations.toml; a change on either side shows as a mismatch here or
in `cargo test`."""

from __future__ import annotations

import functools
import tomllib
from pathlib import Path

import numpy as np
import pytest

import hexapod
from hexapod.trajectory import tilted_circle

GOLDEN = tomllib.loads((Path(__file__).parent / "data" / "simulations.toml").read_text())


def digest(r: hexapod.Record) -> str:
    """FNV-1a 64 over the little-endian bytes of t, (q, qd, current) and voltage per row, then
    the status name (as the Rust test computes it)."""
    h = 0xCBF29CE484222325
    rows = np.column_stack([r.t, r.q, r.qd, r.current, r.voltage]).astype("<f8")
    data = rows.tobytes() + str(r.status).encode()
    for b in data:
        h = ((h ^ b) * 0x100000001B3) & 0xFFFFFFFFFFFFFFFF
    return f"{h:016x}"


def grid(n: int) -> np.ndarray:
    """v[k][j] = (j + 1) / 2 + k / 100 V, computed as the Rust test computes it."""
    k = np.arange(n, dtype=np.float64)[:, None]
    j = np.arange(6, dtype=np.float64)[None, :]
    return (j + 1.0) * 0.5 + k * 0.01


def interrupted(m: hexapod.Machine) -> hexapod.Record:
    """The run a callable interrupts (Ctrl-C) at its first stage at or after 5 ms: the
    record the `KeyboardInterrupt` carries."""

    def v(t: float) -> np.ndarray:
        if t >= 0.005:
            raise KeyboardInterrupt
        return np.full(6, 2.0 * t)

    with pytest.raises(KeyboardInterrupt) as e:
        m.simulate(0.01, 1e-4, v)
    record: hexapod.Record = e.value.record  # type: ignore[attr-defined]
    return record


@functools.cache
def runs() -> dict[str, hexapod.Record]:
    ss = hexapod.Machine.ingersoll("SS")
    circle = tilted_circle("trapezoid")
    # The voltages that hold home at rest, R i of the current that does.
    rest = ss.actuator["resistance"] * ss.simulate(1e-4, 1e-4, grid(1)).current[0]
    return {
        "grid_zoh": ss.simulate(0.02, 1e-4, grid(200)),
        "grid_linear": ss.simulate(0.02, 1e-4, grid(201), hold="linear"),
        "trajectory": ss.simulate(0.05, 2e-4, circle, record_every=5),
        "trajectory_friction": hexapod.Machine.ingersoll("US").simulate(
            0.01, 1e-4, circle, record_every=3, friction=True
        ),
        "callable_desk": hexapod.Machine.example("desk").simulate(
            0.01, 1e-4, lambda t: np.full(6, 2.0 * t), record_every=7
        ),
        "stopped": ss.simulate(0.2, 1e-4, np.full((2000, 6), -2000.0), record_every=20),
        "interrupted": interrupted(ss),
        "long_at_rest": ss.simulate(1.2, 1e-4, np.tile(rest, (12000, 1)), record_every=1000),
    }


@pytest.mark.parametrize("case", sorted(GOLDEN))
def test_a_python_run_is_the_core_run_bit_for_bit(case: str) -> None:
    r = runs()[case]
    assert r.status == GOLDEN[case]["status"], r.message
    assert digest(r) == GOLDEN[case]["digest"], case
