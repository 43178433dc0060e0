"""Machines for the oracle comparisons, shared by the test modules."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

import hexapod
from paper import JOINT_CODES

MIXED = ["US", "SS", "SU", "SU", "US", "SS"]
"""The joint codes of the mixed machines the oracle comparisons run on."""


def oracle_machines(
    label: str, make: Callable[[str], dict], mixed: tuple[str, dict]
) -> dict[str, hexapod.Machine]:
    """The machines of an oracle comparison by name: the built-in machine of each joint code
    ("SS", "US", "SU"), the machine of `make(code)`'s dict of each ("{label}-SS", ...) and
    the mixed-joints one `mixed` (its name and its dict)."""
    machines = {j: hexapod.Machine.ingersoll(joints=j) for j in JOINT_CODES}
    machines |= {f"{label}-{j}": hexapod.Machine.from_dict(make(j)) for j in JOINT_CODES}
    name, d = mixed
    machines[name] = hexapod.Machine.from_dict(d)
    return machines


def odd_dict(joints: str | list[str]) -> dict:
    """The default machine with every mass property changed, gravity off-axis, U axes tilted."""
    d = hexapod.Machine.ingersoll(joints="SS" if joints == "SS" else "US").to_dict()
    d["struts"]["joints"] = joints
    d["gravity"] = [0.4, -9.7, -0.3]
    d["platform"]["mass"] = 217.0
    d["platform"]["com"] = [0.013, -0.021, -0.087]
    d["platform"]["inertia"] = [[17.0, 0.8, -0.5], [0.8, 23.0, 0.6], [-0.5, 0.6, 12.0]]
    d["struts"]["part1"] = {
        "mass": 11.0,
        "com_from_platform_joint": 0.63,
        "inertia_axial": 0.07,
        "inertia_normal": 1.1,
    }
    d["struts"]["part2"] = {
        "mass": 33.0,
        "com_from_base_joint": 0.81,
        "inertia_axial": 0.2,
        "inertia_normal": 4.3,
    }
    if "u_axes" in d["struts"]:
        rng = np.random.default_rng(7)
        axes = np.asarray(d["struts"]["u_axes"]) + 0.4 * rng.standard_normal((6, 3))
        d["struts"]["u_axes"] = (axes / np.linalg.norm(axes, axis=1)[:, None]).tolist()
    return d
