"""The oracle's machine: OracleMachine, its reader of the machine-file tree
(docs/machine-file.md, the same tree as `Machine.to_dict()`) and its own typed-in copy of the
built-in machine.

The geometry of the built-in machine is the paper's (Tables I and II); its mass properties,
stroke, drive and friction numbers are not in the paper: they are typed in from
docs/machine-file.md, "A complete file, annotated" (see docs/model.md, "What is not in the
paper"), so that a test can check `Machine.ingersoll` against them.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np

from ._vectors import _normalize

JOINT_CODES = ("SS", "US", "SU")

# --------------------------------------------------------------------------------------------
# Default machine (docs/machine-file.md, "A complete file, annotated"; geometry = paper
# Tables I and II)
# --------------------------------------------------------------------------------------------

_INGERSOLL_PLATFORM_POINTS = (
    (0.225, 0.0, -0.228),
    (0.1125, 0.1949, -0.228),
    (-0.1125, 0.1949, -0.228),
    (-0.225, 0.0, -0.228),
    (-0.1125, -0.1949, -0.228),
    (0.1125, -0.1949, -0.228),
)
_INGERSOLL_BASE_POINTS = (
    (1.7580, 2.8, -1.015),
    (1.6021, 3.07, -0.925),
    (-1.7580, 2.8, -1.015),
    (-1.6021, 3.07, -0.925),
    (0.0, 2.8, 2.03),
    (0.0, 3.07, 1.85),
)

Q_HOME = np.array([0.0, 0.3, 0.0, 0.0, -np.pi / 2, 0.0])


@dataclass(frozen=True, eq=False)
class OracleMachine:
    """Machine data used by the oracle (all vectors in SI units)."""

    name: str
    gravity: np.ndarray  # (3,) in W
    platform_points: np.ndarray  # (6, 3) ^P a_i
    platform_mass: float
    platform_com: np.ndarray  # (3,) ^P r_bar
    platform_inertia: np.ndarray  # (3, 3) about the COM, in P
    base_points: np.ndarray  # (6, 3) b_i in W
    joints: tuple[str, ...]  # six codes "SS" | "US" | "SU" (base end, platform end)
    u_axes: np.ndarray  # (6, 3) unit U axes (W for US, P for SU); zero rows for SS
    length_min: float
    length_max: float
    m1: float  # part 1 (moving) mass
    l1: float  # distance a_i -> COM of part 1
    i1_axial: float
    i1_normal: float
    m2: float  # part 2 (stationary) mass
    l2: float  # distance b_i -> COM of part 2
    i2_axial: float
    i2_normal: float
    # [actuator] table (eqs. 82-85, 94-96) under the paper's symbols, or None if the dict has none
    actuator: Mapping[str, float] | None = None
    # [friction] table (section 10) under the machine-file keys, defaults filled in, or None
    friction: Mapping[str, float] | None = None


def _array(x, shape: tuple[int, ...], what: str) -> np.ndarray:
    a = np.array(x, dtype=float)
    if a.shape != shape:
        raise ValueError(f"{what}: expected shape {shape}, got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{what}: non-finite value")
    a.flags.writeable = False
    return a


# [actuator] keys of the machine file and the paper's symbols for them (section 9).
ACTUATOR_SYMBOLS = {
    "screw_pitch": "p",
    "gear_ratio": "n",
    "screw_inertia": "J_s",
    "motor_inertia": "J_m",
    "screw_damping": "b_s",
    "motor_damping": "b_m",
    "torque_constant": "K_t",
    "back_emf_constant": "K_b",
    "resistance": "R",
    "inductance": "L",
}


def _actuator_from_dict(a: dict) -> Mapping[str, float]:
    out = {}
    for key, sym in ACTUATOR_SYMBOLS.items():
        if key not in a:
            raise ValueError(f"actuator.{key} is missing")
        x = float(a[key])
        if not math.isfinite(x) or x < 0.0:
            raise ValueError(f"actuator.{key}: expected a finite value >= 0, got {x}")
        out[sym] = x
    for sym in ("p", "n", "L"):  # eqs. 83-85 divide by n p; eq. 95 by L
        if out[sym] == 0.0:
            raise ValueError(f"actuator: {sym} must be > 0")
    return MappingProxyType(out)


# [friction] keys of the machine file: required ones, then the optional ones with defaults.
FRICTION_REQUIRED = ("coefficient", "ball_radius")
FRICTION_DEFAULTS = {"slip_band": 1.0e-3, "tolerance": 1.0e-10, "max_iterations": 50}


def _friction_from_dict(f: dict) -> Mapping[str, float]:
    unknown = sorted(set(f) - set(FRICTION_REQUIRED) - set(FRICTION_DEFAULTS))
    if unknown:
        raise ValueError(f"friction.{unknown[0]}: unknown key")
    out: dict = {}
    for key in FRICTION_REQUIRED:
        if key not in f:
            raise ValueError(f"friction.{key} is missing")
    for key in (*FRICTION_REQUIRED, *FRICTION_DEFAULTS):
        x = float(f.get(key, FRICTION_DEFAULTS.get(key, math.nan)))
        if not math.isfinite(x):
            raise ValueError(f"friction.{key}: expected a finite value, got {x}")
        out[key] = x
    if out["coefficient"] < 0.0:
        raise ValueError(f"friction.coefficient: expected mu >= 0, got {out['coefficient']}")
    for key in ("ball_radius", "slip_band", "tolerance"):
        if out[key] <= 0.0:
            raise ValueError(f"friction.{key}: expected a value > 0, got {out[key]}")
    n_iter = out["max_iterations"]
    if n_iter < 1.0 or n_iter != int(n_iter):
        raise ValueError(f"friction.max_iterations: expected an integer >= 1, got {n_iter}")
    out["max_iterations"] = int(n_iter)
    return MappingProxyType(out)


def machine_from_dict(d: dict) -> OracleMachine:
    """Build a machine from the tree of docs/machine-file.md ("home" is ignored).

    The oracle knows z-x-z angles only: a dict whose "orientation" is not "ZXZ" is refused.
    """
    orientation = d.get("orientation", "ZXZ")
    if orientation != "ZXZ":
        raise ValueError(f"orientation: the oracle is z-x-z only, got {orientation!r}")
    platform = d["platform"]
    struts = d["struts"]
    joints = struts["joints"]
    joints = (joints,) * 6 if isinstance(joints, str) else tuple(joints)
    if len(joints) != 6 or any(j not in JOINT_CODES for j in joints):
        raise ValueError(f"struts.joints: expected six codes out of {JOINT_CODES}, got {joints}")
    u_axes = np.zeros((6, 3))
    if any(j != "SS" for j in joints):
        if "u_axes" not in struts:
            raise ValueError("struts.u_axes is required when a U joint is used")
        raw = _array(struts["u_axes"], (6, 3), "struts.u_axes")
        for i, j in enumerate(joints):
            if j != "SS":
                norm = np.linalg.norm(raw[i])
                if norm == 0.0:
                    raise ValueError(f"struts.u_axes[{i}] is zero for a U joint")
                u_axes[i] = raw[i] / norm
    u_axes.flags.writeable = False
    part1 = struts["part1"]
    part2 = struts["part2"]
    return OracleMachine(
        name=str(d.get("name", "")),
        gravity=_array(d.get("gravity", (0.0, -9.81, 0.0)), (3,), "gravity"),
        platform_points=_array(platform["points"], (6, 3), "platform.points"),
        platform_mass=float(platform["mass"]),
        platform_com=_array(platform["com"], (3,), "platform.com"),
        platform_inertia=_array(platform["inertia"], (3, 3), "platform.inertia"),
        base_points=_array(d["base"]["points"], (6, 3), "base.points"),
        joints=joints,
        u_axes=u_axes,
        length_min=float(struts["length_min"]),
        length_max=float(struts["length_max"]),
        m1=float(part1["mass"]),
        l1=float(part1["com_from_platform_joint"]),
        i1_axial=float(part1["inertia_axial"]),
        i1_normal=float(part1["inertia_normal"]),
        m2=float(part2["mass"]),
        l2=float(part2["com_from_base_joint"]),
        i2_axial=float(part2["inertia_axial"]),
        i2_normal=float(part2["inertia_normal"]),
        actuator=_actuator_from_dict(d["actuator"]) if d.get("actuator") is not None else None,
        friction=_friction_from_dict(d["friction"]) if d.get("friction") is not None else None,
    )


def ingersoll_dict(joints: str | list[str] | tuple[str, ...] = "SS") -> dict:
    """The built-in machine (docs/machine-file.md) as a machine-file dict (plain lists of floats).

    `joints` is one code for all struts or six codes. U axes as in docs/machine-file.md,
    "Universal-joint axes": US: u_i = normalize((b_iZ, 0, -b_iX)) in W; SU: ^P u_i =
    normalize((-a_iy, a_ix, 0)).
    """
    codes = (joints,) * 6 if isinstance(joints, str) else tuple(joints)
    if len(codes) != 6 or any(j not in JOINT_CODES for j in codes):
        raise ValueError(f"joints: expected six codes out of {JOINT_CODES}, got {joints}")
    struts: dict = {"joints": joints if isinstance(joints, str) else list(codes)}
    if any(j != "SS" for j in codes):
        rows = []
        for j, a, b in zip(codes, _INGERSOLL_PLATFORM_POINTS, _INGERSOLL_BASE_POINTS, strict=True):
            if j == "US":
                u = _normalize(np.array([b[2], 0.0, -b[0]]))
            elif j == "SU":
                u = _normalize(np.array([-a[1], a[0], 0.0]))
            else:
                u = np.zeros(3)
            rows.append([float(x) for x in u])
        struts["u_axes"] = rows
    struts.update(
        {
            "length_min": 2.5,
            "length_max": 4.2,
            "part1": {
                "mass": 15.0,
                "com_from_platform_joint": 0.8,
                "inertia_axial": 0.01,
                "inertia_normal": 1.5,
            },
            "part2": {
                "mass": 40.0,
                "com_from_base_joint": 0.7,
                "inertia_axial": 0.05,
                "inertia_normal": 5.0,
            },
        }
    )
    return {
        "name": "ingersoll",
        "gravity": [0.0, -9.81, 0.0],
        "platform": {
            "points": [list(p) for p in _INGERSOLL_PLATFORM_POINTS],
            "mass": 300.0,
            "com": [0.0, 0.0, -0.10],
            "inertia": [[20.0, 0.0, 0.0], [0.0, 20.0, 0.0], [0.0, 0.0, 10.0]],
        },
        "base": {"points": [list(b) for b in _INGERSOLL_BASE_POINTS]},
        "struts": struts,
        "actuator": {
            "screw_pitch": 0.010,
            "gear_ratio": 1.0,
            "screw_inertia": 1.0e-3,
            "motor_inertia": 5.0e-4,
            "screw_damping": 1.0e-3,
            "motor_damping": 5.0e-4,
            "torque_constant": 0.5,
            "back_emf_constant": 0.5,
            "resistance": 1.0,
            "inductance": 5.0e-3,
        },
        "friction": {
            "coefficient": 0.1,
            "ball_radius": 0.025,
            "slip_band": 1e-3,
            "tolerance": 1e-10,
            "max_iterations": 50,
        },
    }


def ingersoll(joints: str | list[str] | tuple[str, ...] = "SS") -> OracleMachine:
    """The built-in machine (docs/machine-file.md) with joint code(s) `joints`."""
    return machine_from_dict(ingersoll_dict(joints))


def with_gravity(m: OracleMachine, gravity) -> OracleMachine:
    """A copy of `m` with another gravity vector."""
    return dataclasses.replace(m, gravity=_array(gravity, (3,), "gravity"))


def with_friction(m: OracleMachine, **table) -> OracleMachine:
    """A copy of `m` with the [friction] table `table` (machine-file keys)."""
    return dataclasses.replace(m, friction=_friction_from_dict(table))
