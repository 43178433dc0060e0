"""hexapod's pose coordinates against a free-flyer's, exactly.

hexapod's q = (X, Y, Z, a1, a2, a3) is the tool point p_o in W and three Euler angles in the
machine's `orientation` (scipy's spelling: uppercase intrinsic, lowercase extrinsic); qd and
qdd are their time derivatives, so the angular velocity is omega = T(a) a_dot (eq. 4) and the
angular acceleration alpha = T a_ddot + T_dot a_dot (eq. 5).

A rigid-body library's free flyer (Pinocchio's JointModelFreeFlyer) holds the position and a
unit quaternion, and its velocity and acceleration in the body's own frame:
v = (R^T p_dot, R^T omega) and a = dv/dt, whence p_ddot = R (a_lin + w_b x v_lin) and
alpha = R a_ang (the term w_b x w_b vanishes). MuJoCo's free joint differs: its linear
velocity is in W, its angular velocity in the body frame (`mujoco_free_velocity`).

Pure numpy; nothing here needs Pinocchio, so the tests check it by finite differences in
`make test`.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]

_AXIS = {"x": 0, "y": 1, "z": 2}


def _axes(seq: str) -> tuple[list[int], bool]:
    """The axis indices of `seq` in the order the rotations are multiplied left to right,
    and whether the sequence is intrinsic."""
    if len(seq) != 3 or not (seq.isupper() or seq.islower()):
        raise ValueError(f"orientation: three letters, all upper or all lower, got {seq!r}")
    axes = [_AXIS[c] for c in seq.lower()]
    return axes, seq.isupper()


def axis_rotation(axis: int, angle: float) -> Array:
    """The rotation by `angle` about the coordinate axis `axis` (0, 1, 2)."""
    c, s = np.cos(angle), np.sin(angle)
    i, j = (axis + 1) % 3, (axis + 2) % 3
    r = np.eye(3)
    r[i, i], r[i, j], r[j, i], r[j, j] = c, -s, s, c
    return r


def _factors(seq: str, angles: ArrayLike) -> tuple[list[int], list[float]]:
    """Axes and angles of R = R_0 R_1 R_2 (left to right): for intrinsic ABC the angles in
    order, for extrinsic abc R = R_c(a3) R_b(a2) R_a(a1)."""
    a = np.asarray(angles, dtype=float)
    axes, intrinsic = _axes(seq)
    if intrinsic:
        return axes, [float(a[0]), float(a[1]), float(a[2])]
    return axes[::-1], [float(a[2]), float(a[1]), float(a[0])]


def euler_rotation(seq: str, angles: ArrayLike) -> Array:
    """W_R_P of the three angles in the convention `seq` (as scipy's `from_euler`)."""
    axes, ang = _factors(seq, angles)
    return (
        axis_rotation(axes[0], ang[0])
        @ axis_rotation(axes[1], ang[1])
        @ axis_rotation(axes[2], ang[2])
    )


def _columns(seq: str, angles: ArrayLike) -> tuple[list[Array], list[int]]:
    """The rotation axes in W as each factor is applied (left-to-right product order), and
    which angle (0, 1, 2) each factor turns."""
    axes, ang = _factors(seq, angles)
    cols = []
    prefix = np.eye(3)
    for k in range(3):
        cols.append(prefix[:, axes[k]].copy())
        prefix = prefix @ axis_rotation(axes[k], ang[k])
    order = [0, 1, 2] if seq.isupper() else [2, 1, 0]
    return cols, order


def euler_rate_matrix(seq: str, angles: ArrayLike) -> Array:
    """T of eq. 4, omega = T a_dot, for any of the 24 conventions: its columns are the
    rotation axes in W at the moment each rotation is applied."""
    cols, order = _columns(seq, angles)
    t = np.empty((3, 3))
    for k in range(3):
        t[:, order[k]] = cols[k]
    return t


def euler_rate_matrix_dot(seq: str, angles: ArrayLike, rates: ArrayLike) -> Array:
    """dT/dt along the angle rates `rates`: each column turns with the angular velocity of
    the rotations applied before it."""
    cols, order = _columns(seq, angles)
    r = np.asarray(rates, dtype=float)
    t_dot = np.empty((3, 3))
    w_prefix = np.zeros(3)
    for k in range(3):
        t_dot[:, order[k]] = np.cross(w_prefix, cols[k])
        w_prefix = w_prefix + cols[k] * r[order[k]]
    return t_dot


def quaternion_xyzw(rot: ArrayLike) -> Array:
    """The unit quaternion (x, y, z, w) of a rotation matrix, w >= 0 (Shepperd's method)."""
    m = np.asarray(rot, dtype=float)
    tr = m[0, 0] + m[1, 1] + m[2, 2]
    if tr > max(m[0, 0], m[1, 1], m[2, 2]):
        w = 0.5 * np.sqrt(1.0 + tr)
        x, y, z = (
            (m[2, 1] - m[1, 2]) / (4 * w),
            (m[0, 2] - m[2, 0]) / (4 * w),
            (m[1, 0] - m[0, 1]) / (4 * w),
        )
    else:
        i = int(np.argmax([m[0, 0], m[1, 1], m[2, 2]]))
        j, k = (i + 1) % 3, (i + 2) % 3
        v = np.empty(3)
        v[i] = 0.5 * np.sqrt(1.0 + m[i, i] - m[j, j] - m[k, k])
        v[j] = (m[j, i] + m[i, j]) / (4 * v[i])
        v[k] = (m[k, i] + m[i, k]) / (4 * v[i])
        w = (m[k, j] - m[j, k]) / (4 * v[i])
        x, y, z = v
    q = np.array([x, y, z, w])
    return q if w >= 0 else -q


def angular_velocity(seq: str, q: ArrayLike, qd: ArrayLike) -> Array:
    """omega in W (eq. 4)."""
    qv, qdv = np.asarray(q, dtype=float), np.asarray(qd, dtype=float)
    return euler_rate_matrix(seq, qv[3:6]) @ qdv[3:6]


def to_free_flyer(seq: str, q: ArrayLike, qd: ArrayLike) -> tuple[Array, Array]:
    """Pinocchio's free-flyer configuration (p, quaternion x y z w) and body-frame velocity
    (R^T p_dot, R^T omega) of the pose q and its rates qd."""
    qv, qdv = np.asarray(q, dtype=float), np.asarray(qd, dtype=float)
    rot = euler_rotation(seq, qv[3:6])
    omega = angular_velocity(seq, qv, qdv)
    config = np.concatenate([qv[:3], quaternion_xyzw(rot)])
    return config, np.concatenate([rot.T @ qdv[:3], rot.T @ omega])


def free_flyer_acceleration(seq: str, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike) -> Array:
    """The free flyer's a = dv/dt of the pose q with rates qd and second rates qdd."""
    qv, qdv, qddv = (np.asarray(x, dtype=float) for x in (q, qd, qdd))
    rot = euler_rotation(seq, qv[3:6])
    ang = qv[3:6]
    t = euler_rate_matrix(seq, ang)
    omega = t @ qdv[3:6]
    alpha = t @ qddv[3:6] + euler_rate_matrix_dot(seq, ang, qdv[3:6]) @ qdv[3:6]
    w_b, v_b = rot.T @ omega, rot.T @ qdv[:3]
    return np.concatenate([rot.T @ qddv[:3] - np.cross(w_b, v_b), rot.T @ alpha])


def pose_acceleration(seq: str, q: ArrayLike, qd: ArrayLike, a: ArrayLike) -> Array:
    """hexapod's qdd from the free flyer's acceleration a at the pose q with rates qd: the
    inverse of `free_flyer_acceleration` (a solve with T, which is singular only on the
    convention's singular set)."""
    qv, qdv, av = (np.asarray(x, dtype=float) for x in (q, qd, a))
    rot = euler_rotation(seq, qv[3:6])
    ang = qv[3:6]
    t = euler_rate_matrix(seq, ang)
    omega = t @ qdv[3:6]
    w_b, v_b = rot.T @ omega, rot.T @ qdv[:3]
    p_ddot = rot @ (av[:3] + np.cross(w_b, v_b))
    alpha = rot @ av[3:6]
    a_ddot = np.linalg.solve(t, alpha - euler_rate_matrix_dot(seq, ang, qdv[3:6]) @ qdv[3:6])
    return np.concatenate([p_ddot, a_ddot])


def mujoco_free_velocity(seq: str, q: ArrayLike, qd: ArrayLike) -> Array:
    """MuJoCo's free-joint velocity: p_dot in W, then omega in the body frame."""
    qv, qdv = np.asarray(q, dtype=float), np.asarray(qd, dtype=float)
    rot = euler_rotation(seq, qv[3:6])
    return np.concatenate([qdv[:3], rot.T @ angular_velocity(seq, qv, qdv)])


def rotation_angle(r1: ArrayLike, r2: ArrayLike) -> float:
    """The angle (rad) of the rotation between two rotation matrices."""
    d = np.asarray(r1, dtype=float).T @ np.asarray(r2, dtype=float)
    # arcsin of the skew part is accurate for small angles where arccos of the trace is not
    s = 0.5 * np.array([d[2, 1] - d[1, 2], d[0, 2] - d[2, 0], d[1, 0] - d[0, 1]])
    c = 0.5 * (np.trace(d) - 1.0)
    return float(np.arctan2(np.linalg.norm(s), c))
