"""The numbers Harib & Srinivasan (2003) print for their kinematics examples, in one place:
the demo (`python -m hexapod.demo`) prints them beside its own, and the tests check against
them. Units: m and rad; poses are (X, Y, Z, phi, theta, psi) in the paper's z-x-z Euler
angles, as the built-in machine (`Machine.ingersoll()`) takes them.

The arrays are read-only: every user shares them.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "L_EQ31",
    "L_EQ31_PRINTED",
    "Q0_TABLE3",
    "Q_EQ30",
    "Q_HOME",
    "TABLE3",
]


def _fixed(values: Sequence[float] | Sequence[Sequence[float]]) -> NDArray[np.float64]:
    a = np.array(values, dtype=np.float64)
    a.flags.writeable = False
    return a


Q_HOME = _fixed([0.0, 0.3, 0.0, 0.0, -math.pi / 2, 0.0])
"""Home of the built-in machine: the platform horizontal, its z axis up (+Y). Not a number
of the paper, which gives no home pose: this project's choice (docs/machine-file.md, "A
complete file, annotated"; docs/model.md, "What is not in the paper")."""

Q_EQ30 = _fixed([0.2, 0.3, -0.4, 0.1, -1.4, 0.1])
"""The pose of eq. 30."""

L_EQ31_PRINTED = _fixed([3.0508, 3.2324, 3.2997, 3.4560, 3.5797, 3.6935])
"""The strut lengths of eq. 31 (the inverse kinematics of eq. 30) as printed, to four
places."""

L_EQ31 = _fixed([L_EQ31_PRINTED[0], 3.232344, *L_EQ31_PRINTED[2:]])
"""Eq. 31 as read here: as printed, but l2 at its exact value 3.232344, which the paper
misprints 3.2324 (3.2323 to four places; docs/model.md, "Corrections to the paper", eq. 31).
The other five are correct to the four places printed."""

Q0_TABLE3 = _fixed([0.25, 0.25, -0.45, 0.07, -1.7, 0.07])
"""The guess q_0 of eq. 32, row 0 of Table III: where the forward kinematics example
starts."""

TABLE3 = _fixed(
    [
        [0.1933094, 0.3077386, -0.4089530, 0.1126940, -1.404225, 0.1023974],
        [0.2000163, 0.2999979, -0.4000039, 0.0999466, -1.400029, 0.0999672],
        [0.2000000, 0.3000000, -0.4000000, 0.1000000, -1.400000, 0.1000000],
    ]
)
"""Table III: the Newton-Raphson iterates q_1, q_2, q_3 (eq. 29) from `Q0_TABLE3` to the
lengths of eq. 30, as printed (row k - 1 is q_k)."""
