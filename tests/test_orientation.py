"""Orientation conventions (issue 6): q[3:6] in any of the 24 Euler sequences, checked against
scipy and against kinematics computed here from the geometry, never against the library's own
Euler-rate map. The central check is convention invariance: one physical motion written in
three conventions gives the same strut lengths, rates, accelerations and actuator forces."""

from __future__ import annotations

import functools
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import hexapod
import oracle
from paper import Q_HOME

PROPER = ("XYX", "XZX", "YXY", "YZY", "ZXZ", "ZYZ")
TAIT_BRYAN = ("XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX")
SEQUENCES = tuple(s for base in PROPER + TAIT_BRYAN for s in (base, base.lower()))
AXIS = {"X": 0, "Y": 1, "Z": 2}
R_HOME = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])  # Rx(-pi/2)


@functools.cache
def machine_in(seq: str) -> hexapod.Machine:
    """The Ingersoll machine with its angles in `seq` (its given home, in z-x-z, removed)."""
    d = hexapod.Machine.ingersoll().to_dict()
    d["orientation"] = seq
    d.pop("home", None)
    return hexapod.Machine.from_dict(d)


# --- reference helpers, written here from the definitions -------------------------------------


def is_proper(seq: str) -> bool:
    return seq[0].upper() == seq[2].upper()


def singular_angles(seq: str) -> tuple[float, float]:
    """The two values of the middle angle on the convention's singular set."""
    return (0.0, math.pi) if is_proper(seq) else (math.pi / 2, -math.pi / 2)


def margin(seq: str, a2: float) -> float:
    return abs(math.sin(a2)) if is_proper(seq) else abs(math.cos(a2))


def elementary(axis: str, angle: float, exact: bool = False) -> np.ndarray:
    """Rotation about the world axis `axis`; `exact` rounds cos and sin to 0 and +-1 where the
    angle is a multiple of pi/2 (so that a matrix lies exactly on a singular set)."""
    c, s = math.cos(angle), math.sin(angle)
    if exact:
        c, s = round(c), round(s)
    i = AXIS[axis.upper()]
    j, k = (i + 1) % 3, (i + 2) % 3
    r = np.eye(3)
    r[j, j], r[j, k], r[k, j], r[k, k] = c, -s, s, c
    return r


def euler_rotation(seq: str, a: np.ndarray, exact_middle: bool = False) -> np.ndarray:
    """R for the angles a: intrinsic ABC is R_A R_B R_C, extrinsic abc is R_c R_b R_a."""
    e = [elementary(seq[i], float(a[i]), exact=(i == 1 and exact_middle)) for i in range(3)]
    return e[0] @ e[1] @ e[2] if seq.isupper() else e[2] @ e[1] @ e[0]


def unit(axis: str) -> np.ndarray:
    return np.eye(3)[AXIS[axis.upper()]]


def rate_map(seq: str, a: np.ndarray) -> np.ndarray:
    """T with omega = T @ adot (omega in W), from the definition of each sequence."""
    e = [elementary(seq[i], float(a[i])) for i in range(3)]
    u = [unit(c) for c in seq]
    if seq.isupper():  # R = E0 E1 E2: omega = adot0 u0 + adot1 E0 u1 + adot2 E0 E1 u2
        cols = [u[0], e[0] @ u[1], e[0] @ e[1] @ u[2]]
    else:  # R = E2 E1 E0: omega = adot0 E2 E1 u0 + adot1 E2 u1 + adot2 u2
        cols = [e[2] @ e[1] @ u[0], e[2] @ u[1], u[2]]
    return np.column_stack(cols)


def rate_map_dot(seq: str, a: np.ndarray, ad: np.ndarray) -> np.ndarray:
    """dT/dt: each column is a fixed axis carried by a rotating frame, so its rate is the
    frame's angular velocity crossed with it."""
    t = rate_map(seq, a)
    u = [unit(c) for c in seq]
    if seq.isupper():
        w0 = ad[0] * u[0]
        w01 = w0 + ad[1] * t[:, 1]
        cols = [np.zeros(3), np.cross(w0, t[:, 1]), np.cross(w01, t[:, 2])]
    else:
        w2 = ad[2] * u[2]
        w21 = w2 + ad[1] * t[:, 1]
        cols = [np.cross(w21, t[:, 0]), np.cross(w2, t[:, 1]), np.zeros(3)]
    return np.column_stack(cols)


def derivative(f: Any, h: float = 1e-3) -> Any:
    """Five-point central difference of f at t = 0 (error ~1e-12 for smooth f of size 1)."""
    return (-f(2 * h) + 8 * f(h) - 8 * f(-h) + f(-2 * h)) / (12 * h)


def omega_by_differences(m: hexapod.Machine, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
    """Angular velocity from dR/dt R^T along q + t qd, with R from m.rotation only."""
    rdot = derivative(lambda t: m.rotation(q + t * qd))
    w = rdot @ m.rotation(q).T
    s = 0.5 * (w - w.T)
    return np.array([s[2, 1], s[0, 2], s[1, 0]])


def strut_geometry(
    m: hexapod.Machine, position: np.ndarray, rot: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(lengths, unit vectors n_i, platform lever arms r_i = R a_i) of one pose."""
    r = m.platform_points @ rot.T
    v = position + r - m.base_points
    lengths = np.linalg.norm(v, axis=1)
    return lengths, v / lengths[:, None], r


def random_angles(rng: np.random.Generator, seq: str, n: int) -> np.ndarray:
    """n angle triples with the middle angle at least 0.3 rad away from the singular set."""
    a = rng.uniform(-math.pi, math.pi, (n, 3))
    if is_proper(seq):
        a[:, 1] = rng.choice([-1.0, 1.0], n) * rng.uniform(0.3, math.pi - 0.3, n)
    else:
        a[:, 1] = rng.uniform(-math.pi / 2 + 0.3, math.pi / 2 - 0.3, n)
    return a


def random_poses(rng: np.random.Generator, seq: str, n: int) -> np.ndarray:
    q = np.empty((n, 6))
    q[:, :3] = Q_HOME[:3] + rng.uniform(-0.2, 0.2, (n, 3))
    q[:, 3:] = random_angles(rng, seq, n)
    return q


def rel_err(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


def wrap_near(a: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """a shifted by multiples of 2 pi to within pi of ref."""
    return ref + (a - ref + math.pi) % (2 * math.pi) - math.pi


def both_branches(seq: str, rot: np.ndarray, ref: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The two angle triples of a rotation off the singular set, each wrapped near ref."""
    a = Rotation.from_matrix(rot).as_euler(seq)
    if is_proper(seq):
        b = np.array([a[0] + math.pi, -a[1], a[2] + math.pi])
    else:
        b = np.array([a[0] + math.pi, math.pi - a[1], a[2] + math.pi])
    return wrap_near(a, ref), wrap_near(b, ref)


# --- the helpers above are right (so that the tests below can trust them) -------------------


@pytest.mark.parametrize("seq", SEQUENCES)
def test_reference_helpers_are_right(seq: str) -> None:
    rng = np.random.default_rng(11)
    for a in random_angles(rng, seq, 5):
        rot = euler_rotation(seq, a)
        np.testing.assert_allclose(rot, Rotation.from_euler(seq, a).as_matrix(), atol=1e-15)
        ad = rng.uniform(-1, 1, 3)

        def r_of(t: float, a: np.ndarray = a, ad: np.ndarray = ad) -> np.ndarray:
            return Rotation.from_euler(seq, a + t * ad).as_matrix()

        w = derivative(r_of) @ rot.T
        np.testing.assert_allclose(w + w.T, 0.0, atol=1e-11)
        np.testing.assert_allclose(
            rate_map(seq, a) @ ad, [w[2, 1], w[0, 2], w[1, 0]], rtol=0, atol=1e-11
        )
        tdot = derivative(lambda t, a=a, ad=ad: rate_map(seq, a + t * ad))
        np.testing.assert_allclose(rate_map_dot(seq, a, ad), tdot, rtol=0, atol=1e-11)
        assert abs(abs(np.linalg.det(rate_map(seq, a))) - margin(seq, a[1])) < 1e-14
        one, other = both_branches(seq, rot, np.zeros(3))
        np.testing.assert_allclose(euler_rotation(seq, one), rot, atol=1e-14)
        np.testing.assert_allclose(euler_rotation(seq, other), rot, atol=1e-14)
    for a2 in singular_angles(seq):
        a = np.array([0.3, a2, -0.7])
        exact = euler_rotation(seq, a, exact_middle=True)
        np.testing.assert_allclose(exact, Rotation.from_euler(seq, a).as_matrix(), atol=1e-15)
        assert abs(np.linalg.det(rate_map(seq, a))) < 1e-15


# --- m.rotation and m.pose -----------------------------------------------------------------


@pytest.mark.parametrize("seq", SEQUENCES)
def test_rotation_matches_scipy(seq: str) -> None:
    m = machine_in(seq)
    assert m.orientation == seq
    rng = np.random.default_rng(1)
    q = np.empty((200, 6))
    q[:, :3] = rng.uniform(-1.0, 1.0, (200, 3))
    q[:, 3:] = rng.uniform(-2 * math.pi, 2 * math.pi, (200, 3))
    q[:10, 4] = singular_angles(seq)[0]
    expected = Rotation.from_euler(seq, q[:, 3:]).as_matrix()
    batch = m.rotation(q)
    assert batch.shape == (200, 3, 3) and batch.dtype == np.float64
    np.testing.assert_allclose(batch, expected, rtol=0, atol=1e-14)
    for k in (0, 17, 199):
        single = m.rotation(q[k])
        assert single.shape == (3, 3)
        np.testing.assert_allclose(single, expected[k], rtol=0, atol=1e-14)
    # The position does not enter the rotation.
    np.testing.assert_array_equal(m.rotation(np.r_[9.0, -9.0, 9.0, q[0, 3:]]), m.rotation(q[0]))


def test_default_orientation_is_zxz(ss: hexapod.Machine) -> None:
    assert ss.orientation == "ZXZ"
    np.testing.assert_allclose(ss.rotation(Q_HOME), R_HOME, rtol=0, atol=1e-15)
    d = ss.to_dict()
    del d["orientation"]
    assert hexapod.Machine.from_dict(d).orientation == "ZXZ"
    assert hexapod.Machine.from_dict(d) == ss


def _check_pose_choice(
    seq: str, rot: np.ndarray, ref: np.ndarray, got: np.ndarray, label: str
) -> None:
    """got (angles) is the branch of rot nearest ref, each angle within pi of ref's."""
    assert np.all(np.abs(got - ref) <= math.pi + 1e-12), (label, got, ref)
    one, other = both_branches(seq, rot, ref)
    gaps = []
    for norm in (1, 2, np.inf):
        gaps.append(np.linalg.norm(one - ref, norm) - np.linalg.norm(other - ref, norm))
    # Check the choice only where it is clear-cut: every norm agrees, by a margin, and no angle
    # of either branch is at the wrap-around point.
    clear = (all(g < -1e-3 for g in gaps) or all(g > 1e-3 for g in gaps)) and not any(
        abs(abs(x - r) - math.pi) < 1e-6
        for x, r in zip(np.r_[one, other], np.r_[ref, ref], strict=True)
    )
    if clear:
        near = one if gaps[0] < 0 else other
        np.testing.assert_allclose(got, near, rtol=0, atol=1e-10, err_msg=label)


@pytest.mark.parametrize("seq", SEQUENCES)
def test_pose_round_trip_random_rotations(seq: str) -> None:
    m = machine_in(seq)
    rng = np.random.default_rng(2)
    n = 300
    rots = Rotation.random(n, random_state=3).as_matrix()
    pos = rng.uniform(-1.0, 1.0, (n, 3))
    refs = np.empty((n, 6))
    refs[:, :3] = rng.uniform(-1.0, 1.0, (n, 3))
    refs[:, 3:] = rng.uniform(-4.0, 4.0, (n, 3))
    q = m.pose(pos, rots, reference=refs)
    assert q.shape == (n, 6) and q.dtype == np.float64
    np.testing.assert_array_equal(q[:, :3], pos)
    np.testing.assert_allclose(m.rotation(q), rots, rtol=0, atol=1e-13)
    np.testing.assert_allclose(Rotation.from_euler(seq, q[:, 3:]).as_matrix(), rots, atol=1e-13)
    for k in range(n):
        a = Rotation.from_matrix(rots[k]).as_euler(seq)
        if margin(seq, a[1]) > 1e-3:
            _check_pose_choice(seq, rots[k], refs[k, 3:], q[k, 3:], f"{seq} row {k}")
    # Single calls give the rows of the batch.
    for k in (0, 1, 150, n - 1):
        single = m.pose(pos[k], rots[k], reference=refs[k])
        assert single.shape == (6,)
        np.testing.assert_allclose(single, q[k], rtol=0, atol=1e-15)
    # One reference (6,) for a whole batch; the default reference is m.home.
    q_one = m.pose(pos, rots, reference=refs[0])
    q_home = m.pose(pos, rots)
    np.testing.assert_allclose(m.rotation(q_one), rots, rtol=0, atol=1e-13)
    np.testing.assert_allclose(m.rotation(q_home), rots, rtol=0, atol=1e-13)
    for k in range(0, n, 10):
        a = Rotation.from_matrix(rots[k]).as_euler(seq)
        if margin(seq, a[1]) > 1e-3:
            _check_pose_choice(seq, rots[k], refs[0, 3:], q_one[k, 3:], f"{seq} one ref {k}")
            _check_pose_choice(seq, rots[k], m.home[3:], q_home[k, 3:], f"{seq} home {k}")


@pytest.mark.parametrize("seq", SEQUENCES)
def test_pose_round_trip_on_and_near_the_singular_set(seq: str) -> None:
    m = machine_in(seq)
    rng = np.random.default_rng(4)
    rots, offsets = [], []
    for a2 in singular_angles(seq):
        for offset in (0.0, 1e-12, 1e-9, 1e-7, 1e-5):
            for sign in (1.0, -1.0):
                a = np.array([rng.uniform(-math.pi, math.pi), a2, rng.uniform(-math.pi, math.pi)])
                if offset == 0.0:
                    rots.append(euler_rotation(seq, a, exact_middle=True))
                else:
                    a[1] += sign * offset
                    rots.append(Rotation.from_euler(seq, a).as_matrix())
                offsets.append(offset)
    rot = np.array(rots)
    pos = rng.uniform(-1.0, 1.0, (len(rot), 3))
    q = m.pose(pos, rot)
    np.testing.assert_array_equal(q[:, :3], pos)
    np.testing.assert_allclose(m.rotation(q), rot, rtol=0, atol=1e-13)
    assert np.all(np.isfinite(q))
    report = m.singularity(q)
    exact = np.array(offsets) == 0.0
    assert np.all(report.near_formulation_singularity[exact])
    assert np.all(report.formulation_margin[exact] < 1e-6)
    for k in range(len(rot)):
        single = m.pose(pos[k], rot[k])
        np.testing.assert_allclose(m.rotation(single), rot[k], rtol=0, atol=1e-13)
    # The horizontal platform of a Z-up machine: the identity.
    q_id = m.pose(np.zeros(3), np.eye(3))
    np.testing.assert_allclose(m.rotation(q_id), np.eye(3), rtol=0, atol=1e-15)


def test_pose_picks_the_branch_nearest_the_reference(ss: hexapod.Machine) -> None:
    rot = Rotation.from_euler("ZXZ", [0.1, -1.4, 0.1]).as_matrix()
    p = np.array([0.2, 0.3, -0.4])
    # Default reference: home, theta = -pi/2.
    q = ss.pose(p, rot)
    np.testing.assert_allclose(q, [0.2, 0.3, -0.4, 0.1, -1.4, 0.1], rtol=0, atol=1e-13)
    ref = np.array([0.0, 0.3, 0.0, 0.0, -1.4, 0.0])
    np.testing.assert_allclose(ss.pose(p, rot, reference=ref)[3:], [0.1, -1.4, 0.1], atol=1e-13)
    # Reference (3, 1.4, 3): the other triple, (0.1 + pi, 1.4, 0.1 + pi).
    other = ss.pose(p, rot, reference=[0.0, 0.3, 0.0, 3.0, 1.4, 3.0])
    np.testing.assert_allclose(other[3:], [0.1 + math.pi, 1.4, 0.1 + math.pi], atol=1e-13)
    # The same wrapped near 0 (phi, psi within pi of 0) when only phi, psi point there.
    other0 = ss.pose(p, rot, reference=[0.0, 0.3, 0.0, -3.0, 1.4, -3.0])
    np.testing.assert_allclose(other0[3:], [0.1 - math.pi, 1.4, 0.1 - math.pi], atol=1e-13)
    np.testing.assert_allclose(ss.rotation(other), rot, rtol=0, atol=1e-14)
    # Angles far from the principal range: each angle ends within pi of the reference's.
    far = ss.pose(p, rot, reference=[0.0, 0.0, 0.0, 4 * math.pi, -1.4, -4 * math.pi])
    np.testing.assert_allclose(far[3:], [0.1 + 4 * math.pi, -1.4, 0.1 - 4 * math.pi], atol=1e-12)
    # Tait-Bryan: pitch 0.3 or pi - 0.3.
    m = machine_in("xyz")
    rot = Rotation.from_euler("xyz", [0.2, 0.3, -0.1]).as_matrix()
    near = m.pose(p, rot, reference=[0.0, 0.0, 0.0, 0.0, 0.2, 0.0])
    np.testing.assert_allclose(near[3:], [0.2, 0.3, -0.1], atol=1e-13)
    flip = m.pose(p, rot, reference=[0.0, 0.0, 0.0, 3.0, 2.8, 3.0])
    np.testing.assert_allclose(flip[3:], [0.2 + math.pi, math.pi - 0.3, -0.1 + math.pi], atol=1e-13)
    # Batch reference (N, 6), one row each.
    both = ss.pose(
        np.stack([p, p]),
        np.stack([ss.rotation(Q_HOME)] * 2),
        reference=np.array([[0, 0, 0, 0, -1.0, 0], [0, 0, 0, 3.0, 1.0, 3.0]]),
    )
    np.testing.assert_allclose(both[0, 3:], [0.0, -math.pi / 2, 0.0], atol=1e-14)
    np.testing.assert_allclose(both[1, 3:], [math.pi, math.pi / 2, math.pi], atol=1e-14)


def test_pose_rejects_bad_rotations(ss: hexapod.Machine) -> None:
    rot = Rotation.from_euler("ZXZ", [0.1, -1.4, 0.1]).as_matrix()
    p = np.zeros(3)
    # Within the 1e-6 tolerance: accepted.
    nearly = rot + 1e-9 * np.random.default_rng(5).standard_normal((3, 3))
    np.testing.assert_allclose(ss.rotation(ss.pose(p, nearly)), rot, atol=1e-8)
    not_orthonormal = [rot * 1.001, rot + np.diag([1e-4, 0.0, 0.0]), np.zeros((3, 3))]
    reflections = [-rot, rot @ np.diag([1.0, 1.0, -1.0]), -np.eye(3)]
    for bad in not_orthonormal + reflections:
        with pytest.raises(hexapod.HexapodError, match="rotation"):
            ss.pose(p, bad)
        with pytest.raises(hexapod.HexapodError, match="rotation"):
            ss.pose(np.zeros((3, 3)), np.stack([rot, bad, rot]))
    for shape_or_value in [
        np.eye(2),
        np.ones(3),
        np.eye(3)[:, :2],
        np.eye(4),
        np.full((3, 3), np.nan),
        np.where(np.eye(3) == 1, np.inf, 0.0),
        np.where(np.eye(3) == 1, np.nan, 0.0),
    ]:
        with pytest.raises(ValueError, match="rotation"):
            ss.pose(p, shape_or_value)
    with pytest.raises(ValueError, match=r"position|rotation"):  # batch sizes differ
        ss.pose(np.zeros((2, 3)), np.stack([rot] * 3))
    with pytest.raises(ValueError, match="position"):  # a position of the wrong shape
        ss.pose(np.zeros(4), rot)
    with pytest.raises(ValueError, match="rotation"):  # a rotation of too many dimensions
        ss.pose(np.zeros((1, 3)), np.stack([rot] * 3)[None])


# --- the Euler-rate map, checked through strut rates and the Jacobian -------------------------


@pytest.mark.parametrize("seq", SEQUENCES)
def test_strut_velocities_follow_the_convention(seq: str) -> None:
    m = machine_in(seq)
    rng = np.random.default_rng(6)
    q = random_poses(rng, seq, 8)
    q[0, 4] = singular_angles(seq)[0]  # the rate map is well defined on the singular set too
    qd = rng.uniform(-1.0, 1.0, q.shape)
    got = m.strut_velocities(q, qd)
    assert got.shape == (8, 6)
    for k in range(len(q)):
        omega = omega_by_differences(m, q[k], qd[k])
        np.testing.assert_allclose(omega, rate_map(seq, q[k, 3:]) @ qd[k, 3:], atol=1e-11)
        _, n, r = strut_geometry(m, q[k, :3], m.rotation(q[k]))
        expected = np.einsum("ij,ij->i", n, qd[k, :3] + np.cross(omega, r))
        np.testing.assert_allclose(got[k], expected, rtol=0, atol=1e-10, err_msg=f"row {k}")


@pytest.mark.parametrize("seq", SEQUENCES)
def test_jacobians_match_finite_differences(seq: str) -> None:
    m = machine_in(seq)
    rng = np.random.default_rng(7)
    q = random_poses(rng, seq, 4)
    q[0, 4] = singular_angles(seq)[1]
    for qk in q:
        lengths, _, _ = strut_geometry(m, qk[:3], Rotation.from_euler(seq, qk[3:]).as_matrix())
        np.testing.assert_allclose(m.ik(qk, check_limits=False), lengths, rtol=0, atol=1e-14)
        jinv = m.jacobian_inv(qk)
        fd = np.column_stack(
            [
                derivative(lambda t, j=j, qk=qk: m.ik(qk + t * np.eye(6)[j], check_limits=False))
                for j in range(6)
            ]
        )
        np.testing.assert_allclose(jinv, fd, rtol=0, atol=1e-10)
        qd, qdd = rng.uniform(-1.0, 1.0, 6), rng.uniform(-1.0, 1.0, 6)
        jdot = derivative(lambda t, qk=qk, qd=qd: m.jacobian_inv(qk + t * qd))
        np.testing.assert_allclose(m.jacobian_inv_dot(qk, qd), jdot, rtol=0, atol=1e-10)

        # lddot = d/dt ldot along q(t) = q + t qd + t^2/2 qdd.
        def ldot(t: float, qk: np.ndarray = qk, qd: np.ndarray = qd, qdd: np.ndarray = qdd) -> Any:
            return m.strut_velocities(qk + t * qd + 0.5 * t * t * qdd, qd + t * qdd)

        lddot = m.strut_accelerations(qk, qd, qdd)
        np.testing.assert_allclose(lddot, derivative(ldot), rtol=0, atol=1e-10)


@pytest.mark.parametrize("seq", SEQUENCES)
def test_singularity_report_follows_the_convention(seq: str) -> None:
    m = machine_in(seq)
    rng = np.random.default_rng(8)
    q = random_poses(rng, seq, 20)
    report = m.singularity(q)
    assert isinstance(report, hexapod.SingularityReport)
    expected = np.array([margin(seq, a2) for a2 in q[:, 4]])
    np.testing.assert_allclose(report.formulation_margin, expected, rtol=1e-12, atol=1e-15)
    assert not np.any(report.near_formulation_singularity)
    for k in range(len(q)):
        rot = m.rotation(q[k])
        _, n, r = strut_geometry(m, q[k, :3], rot)
        j1inv = np.hstack([n, np.cross(r, n)])  # ldot = n.v + (r x n).omega
        det_t = np.linalg.det(rate_map(seq, q[k, 3:]))
        assert report.det_j1inv[k] == pytest.approx(np.linalg.det(j1inv), rel=1e-10)
        assert report.det_jinv[k] == pytest.approx(np.linalg.det(j1inv) * det_t, rel=1e-10)
        assert report.cond_j1inv[k] == pytest.approx(np.linalg.cond(j1inv), rel=1e-8)
    # On the set, and just off it (threshold 1e-6).
    base = q[0].copy()
    for a2 in singular_angles(seq):
        for offset, near in [(0.0, True), (1e-8, True), (-1e-8, True), (1e-4, False), (0.5, False)]:
            qs = base.copy()
            qs[4] = a2 + offset
            s = m.singularity(qs)
            assert s.near_formulation_singularity is near, (a2, offset, s)
            assert s.formulation_margin == pytest.approx(margin(seq, qs[4]), rel=1e-9, abs=1e-15)
            assert isinstance(s.formulation_margin, float)
            if offset == 0.0:
                assert abs(s.det_jinv) < 1e-12


# --- convention invariance: one motion, three descriptions -----------------------------------

INVARIANCE = ("ZXZ", "xyz", "ZYX")


def motion(n: int, seed: int) -> dict[str, np.ndarray]:
    """n physical motions near the Ingersoll home: p, R, v, omega, a, alpha."""
    rng = np.random.default_rng(seed)
    return {
        "p": Q_HOME[:3] + rng.uniform(-0.1, 0.1, (n, 3)),
        "R": R_HOME @ Rotation.from_rotvec(rng.uniform(-0.2, 0.2, (n, 3))).as_matrix(),
        "v": rng.uniform(-0.5, 0.5, (n, 3)),
        "omega": rng.uniform(-0.5, 0.5, (n, 3)),
        "a": rng.uniform(-2.0, 2.0, (n, 3)),
        "alpha": rng.uniform(-2.0, 2.0, (n, 3)),
    }


def describe(mo: dict[str, np.ndarray], seq: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(q, qd, qdd) of the motions in `seq`, from scipy's angles and the rate map above."""
    n = len(mo["p"])
    q, qd, qdd = np.empty((n, 6)), np.empty((n, 6)), np.empty((n, 6))
    for k in range(n):
        a = Rotation.from_matrix(mo["R"][k]).as_euler(seq)
        t = rate_map(seq, a)
        ad = np.linalg.solve(t, mo["omega"][k])
        add = np.linalg.solve(t, mo["alpha"][k] - rate_map_dot(seq, a, ad) @ ad)
        q[k] = np.r_[mo["p"][k], a]
        qd[k] = np.r_[mo["v"][k], ad]
        qdd[k] = np.r_[mo["a"][k], add]
    return q, qd, qdd


def test_same_motion_same_physics_in_three_conventions() -> None:
    mo = motion(30, 9)
    results: dict[str, dict[str, np.ndarray]] = {}
    for seq in INVARIANCE:
        m = machine_in(seq)
        q, qd, qdd = describe(mo, seq)
        np.testing.assert_allclose(m.rotation(q), mo["R"], rtol=0, atol=1e-14)
        energy = np.array([m.energy(q[k], qd[k]) for k in range(len(q))])
        assert energy.shape == (len(q), 2)
        tau = m.cartesian_forces(q, qd, qdd)
        mass = m.mass_matrix(q)
        wrench = np.empty_like(tau)
        mass_twist = np.empty_like(mass)
        for k in range(len(q)):
            # tau = diag(I, T)^T wrench and M = diag(I, T)^T M_twist diag(I, T).
            d = np.eye(6)
            d[3:, 3:] = rate_map(seq, q[k, 3:])
            wrench[k] = np.linalg.solve(d.T, tau[k])
            mass_twist[k] = np.linalg.solve(d.T, np.linalg.solve(d.T, mass[k].T).T)
        results[seq] = {
            "l": m.ik(q),
            "ldot": m.strut_velocities(q, qd),
            "lddot": m.strut_accelerations(q, qd, qdd),
            "F": m.inverse_dynamics(q, qd, qdd),
            "n": np.array([m.strut_unit_vectors(qk) for qk in q]),  # one state a call
            "kinetic": energy[:, 0],
            "potential": energy[:, 1],
            "wrench": wrench,
            "mass_twist": mass_twist,
        }
    ref = results["ZXZ"]
    for seq in INVARIANCE[1:]:
        for key, value in results[seq].items():
            assert rel_err(value, ref[key]) < 1e-10, (seq, key, rel_err(value, ref[key]))
    # Anchors that do not come from the library: the geometry, and the oracle in z-x-z.
    for k in range(len(mo["p"])):
        lengths, n, r = strut_geometry(machine_in("ZXZ"), mo["p"][k], mo["R"][k])
        ldot = np.einsum("ij,ij->i", n, mo["v"][k] + np.cross(mo["omega"][k], r))
        np.testing.assert_allclose(ref["l"][k], lengths, rtol=1e-15, atol=1e-14)
        np.testing.assert_allclose(ref["ldot"][k], ldot, rtol=0, atol=1e-13)
    om = oracle.machine_from_dict(machine_in("ZXZ").to_dict())
    q, qd, qdd = describe(mo, "ZXZ")
    f_oracle = np.array([oracle.inverse_dynamics(om, *row) for row in zip(q, qd, qdd, strict=True)])
    lddot_oracle = np.array(
        [oracle.strut_accelerations(om, *row) for row in zip(q, qd, qdd, strict=True)]
    )
    assert rel_err(ref["F"], f_oracle) < 1e-10
    assert rel_err(ref["lddot"], lddot_oracle) < 1e-10


def test_forward_dynamics_gives_the_same_platform_acceleration() -> None:
    mo = motion(20, 10)
    f = machine_in("ZXZ").inverse_dynamics(*describe(mo, "ZXZ"))
    scale = max(np.max(np.abs(mo["a"])), np.max(np.abs(mo["alpha"])))
    for seq in INVARIANCE:
        m = machine_in(seq)
        q, qd, qdd_expected = describe(mo, seq)
        qdd = m.forward_dynamics(q, qd, f)
        assert qdd.shape == (20, 6)
        for k in range(len(q)):
            a = qdd[k, :3]
            alpha = rate_map(seq, q[k, 3:]) @ qdd[k, 3:]
            alpha = alpha + rate_map_dot(seq, q[k, 3:], qd[k, 3:]) @ qd[k, 3:]
            assert np.max(np.abs(a - mo["a"][k])) < 1e-9 * scale, (seq, k)
            assert np.max(np.abs(alpha - mo["alpha"][k])) < 1e-9 * scale, (seq, k)
        assert rel_err(qdd, qdd_expected) < 1e-9, seq
        # And the single call agrees with the batch.
        np.testing.assert_allclose(m.forward_dynamics(q[3], qd[3], f[3]), qdd[3], atol=1e-12)


def test_zxz_machine_from_dict_equals_the_built_in_physics(ss: hexapod.Machine) -> None:
    """Removing the home key changes nothing but the home: same numbers as the built-in."""
    m = machine_in("ZXZ")
    mo = motion(10, 12)
    q, qd, qdd = describe(mo, "ZXZ")
    np.testing.assert_array_equal(m.ik(q), ss.ik(q))
    np.testing.assert_array_equal(m.jacobian_inv(q), ss.jacobian_inv(q))
    np.testing.assert_array_equal(m.inverse_dynamics(q, qd, qdd), ss.inverse_dynamics(q, qd, qdd))


# --- the machine file ----------------------------------------------------------------------


@pytest.mark.parametrize("seq", SEQUENCES)
def test_orientation_round_trips(seq: str, tmp_path: Path) -> None:
    m = machine_in(seq)
    assert m.orientation == seq
    d = m.to_dict()
    assert d["orientation"] == seq
    assert hexapod.Machine.from_dict(d) == m
    assert hexapod.Machine.from_dict(d).to_dict() == d
    text = m.to_toml_str()
    assert f'orientation = "{seq}"' in text
    back = hexapod.Machine.from_toml_str(text)
    assert back == m and back.orientation == seq and back.to_toml_str() == text
    path = tmp_path / "m.toml"
    m.to_toml(path)
    assert hexapod.Machine.from_toml(path).orientation == seq
    assert "home" not in d and "home =" not in text  # derived, so not written
    if seq != "ZXZ":
        assert m != machine_in("ZXZ")  # the orientation is part of the machine


BAD_ORIENTATIONS: list[Any] = [
    "ZZX",
    "XYx",
    "abc",
    "XY",
    "XYZX",
    "",
    "xyZ",
    "XXY",
    "zzx",
    "X Y",
    "ZXZ ",
    "ZXW",
    5,
    ["Z", "X", "Z"],
]


@pytest.mark.parametrize("bad", BAD_ORIENTATIONS, ids=[repr(b) for b in BAD_ORIENTATIONS])
def test_bad_orientation_is_named(bad: Any) -> None:
    d = hexapod.Machine.ingersoll().to_dict()
    d["orientation"] = bad
    with pytest.raises(hexapod.MachineFileError) as info:
        hexapod.Machine.from_dict(d)
    assert info.value.field == "orientation"
    assert str(info.value).startswith("orientation: ")


def test_bad_orientation_in_toml_is_named() -> None:
    good = hexapod.Machine.ingersoll().to_toml_str()
    assert 'orientation = "ZXZ"' in good
    for replacement in ['orientation = "ZZX"', 'orientation = "XYx"', "orientation = 3"]:
        text = good.replace('orientation = "ZXZ"', replacement)
        with pytest.raises(hexapod.MachineFileError) as info:
            hexapod.Machine.from_toml_str(text)
        assert info.value.field == "orientation", str(info.value)
