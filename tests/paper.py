"""Reference numbers of the paper (Harib & Srinivasan 2003) and SPEC, shared by the tests."""

from __future__ import annotations

import math

import numpy as np

Q_HOME = np.array([0.0, 0.3, 0.0, 0.0, -math.pi / 2, 0.0])
Q_EQ30 = np.array([0.2, 0.3, -0.4, 0.1, -1.4, 0.1])
# Eq. 31 as printed, except l2, whose exact value is 3.232344 (SPEC section 3).
L_EQ31 = np.array([3.0508, 3.232344, 3.2997, 3.4560, 3.5797, 3.6935])
Q0_TABLE3 = np.array([0.25, 0.25, -0.45, 0.07, -1.7, 0.07])
# Table III: q_1, q_2, q_3 as printed.
TABLE3 = np.array(
    [
        [0.1933094, 0.3077386, -0.4089530, 0.1126940, -1.404225, 0.1023974],
        [0.2000163, 0.2999979, -0.4000039, 0.0999466, -1.400029, 0.0999672],
        [0.2000000, 0.3000000, -0.4000000, 0.1000000, -1.400000, 0.1000000],
    ]
)
JOINT_CODES = ("SS", "US", "SU")
MIXED_JOINTS = ["US", "SS", "SU", "SS", "US", "SU"]


def near_home(rng: np.random.Generator, n: int, dx: float = 0.2, da: float = 0.2) -> np.ndarray:
    """n poses uniformly within q_home +- (dx m, dx m, dx m, da rad, da rad, da rad)."""
    half = np.array([dx, dx, dx, da, da, da])
    return Q_HOME + rng.uniform(-1.0, 1.0, (n, 6)) * half
