"""Prints the reference values of the joint friction that the Rust tests hard-code
(`REFERENCES` in crates/hexa-core/src/dynamics/friction/tests.rs), computed by the numpy
oracle (tests/oracle/friction.py). From the repository root, after `make build`:

    .venv/bin/python tests/friction_references.py

The states and forces are those of `reference_states` and `REFERENCE_FD_FORCES` there."""

from __future__ import annotations

import numpy as np

import hexapod
import oracle

HOME = np.array([0.0, 0.3, 0.0, 0.0, -np.pi / 2, 0.0])
STATES = [
    (
        HOME + np.array([0.02, -0.01, 0.03, 0.1, 0.05, -0.1]),
        [0.1, -0.2, 0.05, 0.3, -0.1, 0.2],
        [-0.5, 0.3, 0.2, 0.4, 0.7, -0.3],
    ),
    (
        HOME + np.array([0.05, 0.02, -0.03, 0.1, -0.05, 0.1]),
        [0.2, -0.1, 0.15, 0.2, -0.3, 0.1],
        [1.0, -2.0, 0.5, -1.5, 0.8, 2.0],
    ),
]
FD_FORCES = [-1500.0, 2500.0, -800.0, 1200.0, -2000.0, 900.0]


def _number(x: float) -> str:
    text = repr(float(x))  # the shortest text that reads back as the same float
    return text if "." in text or "e" in text else text + ".0"


def _array(v: np.ndarray, indent: str) -> str:
    rows = "".join(f"{indent}    {_number(x)},\n" for x in v)
    return f"[\n{rows}{indent}]"


def references() -> str:
    out = ["const REFERENCES: [(JointCode, [Reference; 2]); 3] = ["]
    for code in ("SS", "US", "SU"):
        o = oracle.machine_from_dict(hexapod.Machine.ingersoll(code).to_dict())
        fr = o.friction
        assert fr is not None
        # Converged far below the Rust test's tolerance.
        o = oracle.with_friction(
            o,
            coefficient=fr["coefficient"],
            ball_radius=fr["ball_radius"],
            tolerance=1e-15,
            max_iterations=1000,
        )
        out += ["    (", f"        JointCode::{code},", "        ["]
        for q, qd, qdd in STATES:
            e = oracle.inverse_dynamics_details(o, q, qd, qdd, friction=True)
            fd = oracle.forward_dynamics(o, q, qd, FD_FORCES, friction=True)
            ind = " " * 16
            out += [
                "            Reference {",
                f"{ind}f: {_array(e['F'], ind)},",
                f"{ind}power: {_number(oracle.friction_power(e))},",
                f"{ind}qdd: {_array(fd, ind)},",
                "            },",
            ]
        out += ["        ],", "    ),"]
    out.append("];")
    return "\n".join(out)


if __name__ == "__main__":
    print(references())
