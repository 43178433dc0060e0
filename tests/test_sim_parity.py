"""The simulations of hexa-core's `sim::run` tests, made through Python: the same records bit
for bit. Both sides compare a digest of every bit of the record (times, states, voltages,
status) with tests/data/simulations.toml; a change on either side shows as a mismatch here or
in `cargo test`."""

from __future__ import annotations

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


def runs() -> dict[str, hexapod.Record]:
    ss = hexapod.Machine.ingersoll("SS")
    circle = tilted_circle("trapezoid")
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
    }


@pytest.mark.parametrize("case", sorted(GOLDEN))
def test_a_python_run_is_the_core_run_bit_for_bit(case: str) -> None:
    r = runs()[case]
    assert r.status == "ok", r.message
    assert digest(r) == GOLDEN[case]["digest"], case
