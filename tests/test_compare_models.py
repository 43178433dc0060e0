"""The models behind `make compare` (benches/compare/), tested so that their figures mean
something: the exact maps between hexapod's coordinates and a free flyer's (pure numpy, by
finite differences: these run in `make test`), the strut states the models are put in, and,
when Pinocchio / MuJoCo / LinuxCNC's genhexkins are installed (`make compare` installs the
first two into .venv; `make test` does not), the agreement figures themselves."""

from __future__ import annotations

import itertools
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import hexapod

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benches"))

from compare import rates, struts

SEQUENCES = [a + b + c for a, b, c in itertools.product("XYZ", repeat=3) if a != b != c]
SEQUENCES += [s.lower() for s in SEQUENCES]
JOINTS = ("SS", "US", "SU")
H = 1e-6


def random_states(m: hexapod.Machine, count: int, seed: int = 17):
    rng = np.random.default_rng(seed)
    out = [
        (
            np.array([0.2, 0.3, -0.4, 0.1, -1.4, 0.1]),
            np.array([0.1, -0.2, 0.05, 0.3, -0.1, 0.2]),
            np.array([0.5, 0.2, -0.3, 0.1, 0.4, -0.2]),
        )
    ]
    while len(out) < count:
        q = m.home + rng.uniform(-0.2, 0.2, 6)
        if bool(m.in_workspace(q)):
            out.append((q, rng.uniform(-0.3, 0.3, 6), rng.uniform(-1.0, 1.0, 6)))
    return out


def vee(w: np.ndarray) -> np.ndarray:
    return np.array([w[2, 1], w[0, 2], w[1, 0]])


# --- the coordinate maps, without Pinocchio ----------------------------------------------


def test_there_are_24_conventions() -> None:
    assert len(SEQUENCES) == 24


@pytest.mark.parametrize("seq", SEQUENCES)
def test_euler_rotation_is_scipys_and_the_machines(seq: str) -> None:
    rng = np.random.default_rng(1)
    for a in rng.uniform(-3.0, 3.0, (20, 3)):
        want = Rotation.from_euler(seq, a).as_matrix()
        assert np.max(np.abs(rates.euler_rotation(seq, a) - want)) < 1e-14
    m = hexapod.Machine.ingersoll()
    q = np.array([0.2, 0.3, -0.4, 0.1, -1.4, 0.1])
    assert np.max(np.abs(rates.euler_rotation(m.orientation, q[3:]) - m.rotation(q))) < 1e-15


@pytest.mark.parametrize("seq", SEQUENCES)
def test_rate_matrix_and_its_derivative_by_finite_differences(seq: str) -> None:
    rng = np.random.default_rng(2)
    for _ in range(10):
        a, r = rng.uniform(-3.0, 3.0, 3), rng.uniform(-1.0, 1.0, 3)
        rot = rates.euler_rotation(seq, a)
        r_dot = (rates.euler_rotation(seq, a + H * r) - rates.euler_rotation(seq, a - H * r)) / (
            2 * H
        )
        # eq. 4: omega = vee(R_dot R^T) = T a_dot
        assert np.max(np.abs(vee(r_dot @ rot.T) - rates.euler_rate_matrix(seq, a) @ r)) < 1e-8
        t_dot = (
            rates.euler_rate_matrix(seq, a + H * r) - rates.euler_rate_matrix(seq, a - H * r)
        ) / (2 * H)
        assert np.max(np.abs(t_dot - rates.euler_rate_matrix_dot(seq, a, r))) < 1e-8


def test_quaternion_matches_scipy_on_every_branch() -> None:
    rng = np.random.default_rng(3)
    rots = list(Rotation.random(200, random_state=4).as_matrix())
    # near half turns about each axis, where the trace is smallest (the other branches)
    for axis in np.eye(3):
        rots.append(Rotation.from_rotvec((np.pi - 1e-3) * axis).as_matrix())
        rots.append(Rotation.from_rotvec(np.pi * axis).as_matrix())
    rots.append(Rotation.from_rotvec(rng.uniform(-1, 1, 3)).as_matrix())
    for rot in rots:
        q = rates.quaternion_xyzw(rot)
        assert q[3] >= 0.0
        assert abs(np.linalg.norm(q) - 1.0) < 1e-15
        assert np.max(np.abs(Rotation.from_quat(q).as_matrix() - rot)) < 1e-14


def pose_path(q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, t: float):
    return q + qd * t + 0.5 * qdd * t * t, qd + qdd * t


@pytest.mark.parametrize("seq", ["ZXZ", "xyz", "YZX", "zyz"])
def test_free_flyer_velocity_and_acceleration_by_finite_differences(seq: str) -> None:
    rng = np.random.default_rng(5)
    for _ in range(10):
        q = np.concatenate([rng.uniform(-1, 1, 3), rng.uniform(-3, 3, 3)])
        qd, qdd = rng.uniform(-1, 1, 6), rng.uniform(-1, 1, 6)
        if abs(np.linalg.det(rates.euler_rate_matrix(seq, q[3:]))) < 0.1:
            continue
        config, v = rates.to_free_flyer(seq, q, qd)
        rot = rates.euler_rotation(seq, q[3:])
        assert np.max(np.abs(Rotation.from_quat(config[3:]).as_matrix() - rot)) < 1e-14
        assert np.array_equal(config[:3], q[:3])
        # v = (R^T p_dot, vee(R^T R_dot)): the body-frame twist
        (qp, _), (qm, _) = pose_path(q, qd, qdd, H), pose_path(q, qd, qdd, -H)
        r_dot = (rates.euler_rotation(seq, qp[3:]) - rates.euler_rotation(seq, qm[3:])) / (2 * H)
        assert np.max(np.abs(v[:3] - rot.T @ qd[:3])) < 1e-15
        assert np.max(np.abs(v[3:] - vee(rot.T @ r_dot))) < 1e-8
        # a = dv/dt along the motion, and pose_acceleration undoes it
        a = rates.free_flyer_acceleration(seq, q, qd, qdd)
        vp = rates.to_free_flyer(seq, *pose_path(q, qd, qdd, H))[1]
        vm = rates.to_free_flyer(seq, *pose_path(q, qd, qdd, -H))[1]
        assert np.max(np.abs(a - (vp - vm) / (2 * H))) < 1e-8
        assert np.max(np.abs(rates.pose_acceleration(seq, q, qd, a) - qdd)) < 1e-12
        # MuJoCo's free joint: p_dot in W, omega in the body frame
        assert np.allclose(rates.mujoco_free_velocity(seq, q, qd), np.r_[qd[:3], v[3:]])


def test_rotation_angle() -> None:
    rot = Rotation.from_euler("xyz", [0.1, -0.2, 0.3]).as_matrix()
    turn = Rotation.from_rotvec([0.0, 1e-9, 0.0]).as_matrix()
    # arccos of the trace would give 0 here (1 - 5e-19 rounds to 1)
    assert abs(rates.rotation_angle(rot, rot @ turn) - 1e-9) < 1e-15
    assert (
        abs(rates.rotation_angle(rot, rot @ Rotation.from_rotvec([2.0, 0, 0]).as_matrix()) - 2.0)
        < 1e-14
    )


@pytest.mark.parametrize("joints", JOINTS)
def test_strut_states_match_hexapods_strut_kinematics(joints: str) -> None:
    """The models are put in states derived from the geometry alone: they must agree with
    hexapod's own lengths, rates and strut angular velocities (eqs. 34-49), and each joint's
    coordinates must reproduce the strut axis."""
    m = hexapod.Machine.ingersoll(joints)
    mm = struts.machine_model(m)
    for q, qd, qdd in random_states(m, 5):
        sts = struts.strut_states(mm, q, qd)
        d = m.inverse_dynamics_details(q, qd, qdd)
        rot = m.rotation(q)
        omega = rates.angular_velocity(mm.orientation, q, qd)
        assert np.max(np.abs([s.length for s in sts] - m.ik(q))) < 1e-14
        assert np.max(np.abs([s.length_rate for s in sts] - m.strut_velocities(q, qd))) < 1e-14
        for i, (s, model) in enumerate(zip(sts, mm.struts, strict=True)):
            w = rot @ s.omega_rel + omega if model.platform_rooted else s.omega_rel
            assert np.max(np.abs(w - d.strut_omega[i])) < 1e-14
            if s.joint_rotation is not None:
                frame = struts.reference_frame(model.axis_home) @ s.joint_rotation
                assert np.max(np.abs(frame[:, 2] - s.axis)) < 1e-14
            else:
                assert s.u_angles is not None
                assert s.u_rates is not None
                e = model.u_frame()
                body = (
                    e
                    @ rates.axis_rotation(0, s.u_angles[0])
                    @ rates.axis_rotation(1, s.u_angles[1])
                )
                assert np.max(np.abs(body @ model.axis_in_u_body() - s.axis)) < 1e-14
                second = e @ rates.axis_rotation(0, s.u_angles[0])[:, 1]
                w_u = s.u_rates[0] * e[:, 0] + s.u_rates[1] * second
                assert np.max(np.abs(w_u - s.omega_rel)) < 1e-14


def test_machine_model_refuses_a_machine_without_mass_properties() -> None:
    m = hexapod.Machine.example("desk")
    d = m.to_dict()
    for key in ("mass", "com", "inertia"):
        d["platform"].pop(key, None)
    d["struts"].pop("part1", None)
    d["struts"].pop("part2", None)
    bare = hexapod.Machine.from_dict(d)
    with pytest.raises(ValueError, match="mass properties"):
        struts.machine_model(bare)


# --- Pinocchio ---------------------------------------------------------------------------


@pytest.fixture(scope="module")
def pinocchio_model():
    pytest.importorskip("pinocchio")
    from compare import pinocchio_model

    return pinocchio_model


@pytest.mark.parametrize("joints", JOINTS)
def test_pinocchio_forward_and_inverse_dynamics_agree(pinocchio_model, joints: str) -> None:
    """The closed-loop Pinocchio model (constraintDynamics) against forward_dynamics and
    inverse_dynamics: 1e-9 relative (measured 1e-13)."""
    import pinocchio as pin

    m = hexapod.Machine.ingersoll(joints)
    pm = pinocchio_model.build(struts.machine_model(m))
    for q, qd, qdd in random_states(m, 6):
        qp, vp = pm.state(q, qd)
        assert pm.constraint_residual(qp) < 1e-12
        # the strut velocities are consistent with the loops: a short step keeps them closed
        assert pm.constraint_residual(pin.integrate(pm.model, qp, 1e-7 * vp)) < 1e-13
        forces = m.inverse_dynamics(q, qd, qdd)
        ours = m.forward_dynamics(q, qd, forces)
        theirs = pm.forward_dynamics(q, qd, forces)
        assert np.max(np.abs(theirs - ours)) <= 1e-9 * np.max(np.abs(ours))
        assert np.max(np.abs(theirs - qdd)) <= 1e-9 * np.max(np.abs(qdd))
        f_pin = pm.inverse_dynamics(q, qd, qdd)
        assert np.max(np.abs(f_pin - forces)) <= 1e-9 * np.max(np.abs(forces))


def test_pinocchio_sees_a_wrong_force(pinocchio_model) -> None:
    """The agreement is not vacuous: 1 N more on one strut is seen."""
    m = hexapod.Machine.ingersoll()
    pm = pinocchio_model.build(struts.machine_model(m))
    q, qd, qdd = random_states(m, 1)[0]
    forces = m.inverse_dynamics(q, qd, qdd)
    theirs = pm.forward_dynamics(q, qd, forces + np.eye(6)[2])
    assert np.max(np.abs(theirs - qdd)) > 1e-4 * np.max(np.abs(qdd))


# --- MuJoCo ------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def mujoco_model():
    pytest.importorskip("mujoco")
    from compare import mujoco_model

    return mujoco_model


DT = 1e-4
SOFT = 1e-2
"""What MuJoCo's soft constraints allow (solref = (2 dt, 1), solimp 0.9999, its stiffest):
its constrained acceleration within 1 % of the exact one (measured 0.15 %), so one step's
position within SOFT * max|qdd| * dt^2 / 2 of hexapod's, and the loops closed to 1e-9 m."""


@pytest.mark.parametrize("joints", JOINTS)
def test_mujoco_step_agrees_within_its_soft_constraints(mujoco_model, joints: str) -> None:
    import mujoco

    from compare import rates as r

    m = hexapod.Machine.ingersoll(joints)
    mj = mujoco_model.build(struts.machine_model(m), DT)
    for q, qd, qdd in random_states(m, 4):
        forces = m.inverse_dynamics(q, qd, qdd)
        mj.set_state(q, qd, forces)
        mujoco.mj_forward(mj.model, mj.data)
        # the state is on the constraints, positions and velocities
        assert mj.constraint_error() < 1e-13
        assert np.max(np.abs(mj.data.efc_vel)) < 1e-12
        a = mj.platform_acceleration(q, qd)
        assert np.max(np.abs(a - qdd)) <= SOFT * np.max(np.abs(qdd))
        # one RK4 step of both
        x = np.concatenate([q, qd])
        k1 = np.r_[x[6:], m.forward_dynamics(x[:6], x[6:], forces)]
        k2 = np.r_[
            x[6:] + DT / 2 * k1[6:], m.forward_dynamics(*np.split(x + DT / 2 * k1, 2), forces)
        ]
        k3 = np.r_[
            x[6:] + DT / 2 * k2[6:], m.forward_dynamics(*np.split(x + DT / 2 * k2, 2), forces)
        ]
        k4 = np.r_[x[6:] + DT * k3[6:], m.forward_dynamics(*np.split(x + DT * k3, 2), forces)]
        x1 = x + DT / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        mj.set_state(q, qd, forces)
        mj.step()
        pos, rot = mj.platform_pose()
        bound = SOFT * np.max(np.abs(qdd)) * DT**2 / 2
        assert np.linalg.norm(pos - x1[:3]) <= bound
        assert r.rotation_angle(rot, m.rotation(x1[:6])) <= bound / 0.2  # lever 0.2 m
        assert mj.constraint_error() < 1e-9
        # and it did move: the bound is far below the step's own displacement
        assert np.linalg.norm(x1[:3] - q[:3]) > 1e3 * bound


# --- genhexkins --------------------------------------------------------------------------


@pytest.fixture(scope="module")
def genhexkins():
    from compare import genhexkins as gk

    if gk.find() is None:
        pytest.skip("LinuxCNC's genhexkins.so is not installed")
    try:
        return gk.load()
    except FileNotFoundError as e:  # no cc
        pytest.skip(str(e))


def test_genhexkins_and_hexapod_agree_on_its_default_geometry(genhexkins) -> None:
    from hexapod.linuxcnc import GENHEXKINS_BASE, GENHEXKINS_PLATFORM, read_linuxcnc

    k = genhexkins
    for i in range(6):
        for j, c in enumerate("xyz"):
            assert k.pin(f"base.{i}.{c}").value == GENHEXKINS_BASE[i][j]
            assert k.pin(f"platform.{i}.{c}").value == GENHEXKINS_PLATFORM[i][j]
    m = hexapod.Machine.from_dict(read_linuxcnc("").machine)
    rng = np.random.default_rng(6)
    inch = 0.0254
    home = np.concatenate([m.home[:3] / inch, np.degrees(m.home[3:])])
    for _ in range(50):
        pose = home + rng.uniform(-1, 1, 6) * [2, 2, 2, 5, 5, 5]
        q = np.concatenate([pose[:3] * inch, np.radians(pose[3:])])
        lengths = k.ik(pose)
        assert np.max(np.abs(lengths - m.ik(q) / inch)) < 1e-12
        guess = pose + rng.uniform(-1, 1, 6) * 0.01
        found, rc, iterations = k.fk(lengths, guess)
        assert rc == 0
        assert iterations >= 1
        assert np.max(np.abs(found[:3] - pose[:3])) < 1e-8
        r = m.fk(lengths * inch, guess=np.r_[guess[:3] * inch, np.radians(guess[3:])], tol=1e-12)
        assert bool(r.converged)
        assert np.max(np.abs(r.q[:3] / inch - found[:3])) < 1e-8
