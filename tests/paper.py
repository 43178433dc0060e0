"""The paper's numbers (Harib & Srinivasan 2003), from `hexapod.paper`, which the demo prints
too, and the tests' own helpers around them."""

from __future__ import annotations

import numpy as np

import hexapod
from hexapod.paper import L_EQ31, Q0_TABLE3, Q_EQ30, Q_HOME, TABLE3

__all__ = [
    "JOINT_CODES",
    "L_EQ31",
    "MIXED_JOINTS",
    "Q0_TABLE3",
    "Q_EQ30",
    "Q_HOME",
    "TABLE3",
    "fk_table_iii",
    "near_home",
]

JOINT_CODES = ("SS", "US", "SU")
MIXED_JOINTS = ["US", "SS", "SU", "SS", "US", "SU"]


def near_home(rng: np.random.Generator, n: int, dx: float = 0.2, da: float = 0.2) -> np.ndarray:
    """n poses uniformly within q_home +- (dx m, dx m, dx m, da rad, da rad, da rad)."""
    half = np.array([dx, dx, dx, da, da, da])
    return Q_HOME + rng.uniform(-1.0, 1.0, (n, 6)) * half


def fk_table_iii(m: hexapod.Machine) -> hexapod.FkResult:
    """Table III on `m`, asserted: the paper's iteration (eqs. 27-29, `method="euler"`) from
    its guess to eq. 31's lengths of eq. 30's pose, tolerance 1e-6, converges in the table's
    three iterations through its iterates. Returns the result (with its history)."""
    r = m.fk(m.ik(Q_EQ30), guess=Q0_TABLE3, tol=1e-6, history=True, method="euler")
    assert r.converged is True and r.iterations == 3
    assert isinstance(r.residual, float) and r.residual < 1e-6
    hist = r.history
    assert hist is not None and hist.shape == (4, 6)
    np.testing.assert_array_equal(hist[0], Q0_TABLE3)
    assert np.max(np.abs(hist[1] - TABLE3[0])) < 2e-6
    assert np.max(np.abs(hist[2] - TABLE3[1])) < 2e-7
    assert np.max(np.abs(hist[3] - TABLE3[2])) < 1e-6
    np.testing.assert_array_equal(hist[-1], r.q)
    return r
