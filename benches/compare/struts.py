"""What the Pinocchio and MuJoCo models need of a hexapod machine, and the strut state of a
platform state, derived from the geometry alone (not from hexapod's own strut kinematics,
which is what they check).

Each strut is a chain from its *root* joint, the universal or spherical joint at one end
(the base joint b_i; for an `SU` strut the platform's U joint a_i, so the chain hangs from the
platform and closes on the base), through the *near* part, a prismatic joint along the strut
whose coordinate is the strut length l itself, and the *far* part, whose frame origin is the
joint centre at the other end, where a point (spherical) constraint closes the loop. The
near part of a base-rooted strut is the machine's part 2 (stationary: motor, outer tube; its
centre of mass l2 from b_i), the far part is part 1 (the moving tube; l1 from a_i); an `SU`
strut swaps them. The prismatic force is then F itself, positive lengthening the strut.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

import hexapod

from . import rates

Array = NDArray[np.float64]


@dataclass(frozen=True)
class Part:
    mass: float
    com: float  # distance of the centre of mass from the joint at its own end, m
    axial: float  # kg m^2 about the strut axis, at the centre of mass
    normal: float  # kg m^2 about a normal axis, at the centre of mass


@dataclass(frozen=True)
class StrutModel:
    """One strut: its joint code, root end, root point (in W for the base, in P for the
    platform), the other end's point, the U axis in the root body's frame (None for a
    spherical root), the strut axis at home in the root body's frame (pointing away from the
    root), the home length and the near and far parts."""

    joints: str
    platform_rooted: bool
    root_point: Array
    end_point: Array
    u_axis: Array | None
    axis_home: Array
    length_home: float
    near: Part
    far: Part

    def u_frame(self) -> Array:
        """E = [u, v0, u x v0] in the root frame: the U joint's first axis u, its second axis
        at home v0 = d0 x u / |d0 x u| (normal to the strut, eq. 37 up to sign), and the
        third, whose component along the strut is then positive."""
        assert self.u_axis is not None
        u = self.u_axis / np.linalg.norm(self.u_axis)
        v0 = np.cross(self.axis_home, u)
        v0 /= np.linalg.norm(v0)
        return np.column_stack([u, v0, np.cross(u, v0)])

    def axis_in_u_body(self) -> Array:
        """The strut axis in the U joint's moving body frame: (cos b, 0, sin b), sin b > 0."""
        return self.u_frame().T @ self.axis_home


@dataclass(frozen=True)
class MachineModel:
    orientation: str
    gravity: Array
    home: Array
    platform_mass: float
    platform_com: Array
    platform_inertia: Array
    struts: tuple[StrutModel, ...]


def machine_model(m: hexapod.Machine) -> MachineModel:
    """Everything the rigid-body models need, read from the Python API (SI)."""
    if not m.has_mass_properties:
        raise ValueError(f"machine {m.name!r}: the comparison needs its mass properties")
    p1, p2 = m.part1, m.part2
    assert p1 is not None
    assert p2 is not None
    part1 = Part(
        p1["mass"], p1["com_from_platform_joint"], p1["inertia_axial"], p1["inertia_normal"]
    )
    part2 = Part(p2["mass"], p2["com_from_base_joint"], p2["inertia_axial"], p2["inertia_normal"])
    home = np.asarray(m.home, dtype=float)
    rot = m.rotation(home)
    pts_p, pts_b = np.asarray(m.platform_points), np.asarray(m.base_points)
    u_axes = np.asarray(m.u_axes)
    lengths = m.ik(home)
    struts = []
    for i, code in enumerate(m.joints):
        a_w = home[:3] + rot @ pts_p[i]
        n0 = (a_w - pts_b[i]) / lengths[i]
        if code == "SU":
            root, end, axis, near, far = pts_p[i], pts_b[i], rot.T @ -n0, part1, part2
        else:
            root, end, axis, near, far = pts_b[i], pts_p[i], n0, part2, part1
        u = u_axes[i] if code in ("US", "SU") else None
        struts.append(
            StrutModel(code, code == "SU", root, end, u, axis, float(lengths[i]), near, far)
        )
    com, inertia, mass = m.platform_com, m.platform_inertia, m.platform_mass
    assert com is not None
    assert inertia is not None
    assert mass is not None
    return MachineModel(
        m.orientation,
        np.asarray(m.gravity, dtype=float),
        home,
        mass,
        np.asarray(com, dtype=float),
        np.asarray(inertia, dtype=float),
        tuple(struts),
    )


def reference_frame(axis: ArrayLike) -> Array:
    """A fixed rotation whose z column is `axis` (a spherical root's reference frame)."""
    z = np.asarray(axis, dtype=float)
    z = z / np.linalg.norm(z)
    helper = np.eye(3)[int(np.argmin(np.abs(z)))]
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])


def minimal_rotation(a: ArrayLike, b: ArrayLike) -> Array:
    """The smallest rotation taking the unit vector a to the unit vector b (not antiparallel)."""
    av, bv = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    v, c = np.cross(av, bv), float(av @ bv)
    k = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    return np.eye(3) + k + k @ k / (1.0 + c)


@dataclass(frozen=True)
class StrutState:
    """A strut at a platform state: the axis d and the strut's angular velocity relative to
    its root body, both in the root body's frame; the length and its rate; for a spherical
    root the joint rotation (relative to `reference_frame(axis_home)`), for a U root the two
    joint angles and rates."""

    axis: Array
    omega_rel: Array
    length: float
    length_rate: float
    joint_rotation: Array | None
    u_angles: Array | None
    u_rates: Array | None


def strut_states(mm: MachineModel, q: ArrayLike, qd: ArrayLike) -> list[StrutState]:
    """The six struts at the platform state (q, qd): l = |a_i - b_i| (eq. 6-9),
    l_dot = n . a_dot, the strut's angular velocity omega_i = n x a_dot / l + lambda n, its
    axial part from the joints: none for SS (the no-spin assumption), (omega_i . c) = 0 for a
    base U joint, ((omega_i - omega) . c) = 0 for a platform U joint (c = u x v, v = u x n)."""
    qv, qdv = np.asarray(q, dtype=float), np.asarray(qd, dtype=float)
    rot = rates.euler_rotation(mm.orientation, qv[3:6])
    omega = rates.angular_velocity(mm.orientation, qv, qdv)
    out = []
    for s in mm.struts:
        p_plat = s.root_point if s.platform_rooted else s.end_point
        b = s.end_point if s.platform_rooted else s.root_point
        r = rot @ p_plat
        big_l = qv[:3] + r - b
        length = float(np.linalg.norm(big_l))
        n = big_l / length
        a_dot = qdv[:3] + np.cross(omega, r)
        omega_i = np.cross(n, a_dot) / length
        if s.joints != "SS":
            u = s.u_axis if not s.platform_rooted else rot @ s.u_axis
            assert u is not None
            v = np.cross(u, n)
            c = np.cross(u, v / np.linalg.norm(v))
            spin = omega @ c if s.platform_rooted else 0.0
            omega_i = omega_i + (spin - omega_i @ c) / (n @ c) * n
        if s.platform_rooted:
            axis, w_rel = rot.T @ -n, rot.T @ (omega_i - omega)
        else:
            axis, w_rel = n, omega_i
        joint_rot = angles = u_rates = None
        if s.u_axis is None:
            ref = reference_frame(s.axis_home)
            joint_rot = ref.T @ minimal_rotation(s.axis_home, axis) @ ref
        else:
            e = s.u_frame()
            nb = s.axis_in_u_body()
            beta = np.arctan2(nb[2], nb[0])
            mv = e.T @ axis
            theta2 = beta - np.arccos(np.clip(mv[0], -1.0, 1.0))
            theta1 = np.arctan2(-mv[1], mv[2])
            angles = np.array([theta1, theta2])
            second = e @ rates.axis_rotation(0, theta1)[:, 1]
            u_rates = np.array([w_rel @ e[:, 0], w_rel @ second])
        out.append(StrutState(axis, w_rel, length, float(n @ a_dot), joint_rot, angles, u_rates))
    return out
