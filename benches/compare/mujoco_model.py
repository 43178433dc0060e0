"""hexapod's machine as a MuJoCo model (PyPI `mujoco`): the platform on a free joint, twelve
strut bodies (per strut the near part on a ball joint, or two hinges for a universal joint,
at its root, and the far part on a slide joint along the strut; see `struts`), the loops
closed by equality `connect` constraints at the other joint, and a motor on each slide joint
whose control is the strut force F. Contacts are off; the body frames at qpos0 are the
machine at home.

MuJoCo's constraints are soft: each equality row obeys a spring-damper reference
acceleration (solref: time constant, damping ratio) mixed with the unconstrained one by its
impedance (solimp). `SOLREF` and `SOLIMP` below are as stiff as MuJoCo allows at the step
(a time constant of twice the step, critically damped; impedance 0.9999).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import rates
from .struts import MachineModel, reference_frame, strut_states

Array = NDArray[np.float64]

SOLIMP = (0.9999, 0.9999, 0.001, 0.5, 2.0)


def _v(x: ArrayLike) -> str:
    return " ".join(repr(float(c)) for c in np.ravel(x))


def _wxyz(rot: ArrayLike) -> Array:
    x, y, z, w = rates.quaternion_xyzw(rot)
    return np.array([w, x, y, z])


def mjcf(mm: MachineModel, dt: float, solref: tuple[float, float] | None = None) -> str:
    """The MJCF text of the machine, with RK4 at step dt."""
    ref = solref if solref is not None else (2.0 * dt, 1.0)
    seq = mm.orientation
    home = mm.home
    rot = rates.euler_rotation(seq, home[3:6])
    i_p = mm.platform_inertia
    full = [i_p[0, 0], i_p[1, 1], i_p[2, 2], i_p[0, 1], i_p[0, 2], i_p[1, 2]]
    base_bodies, platform_bodies, equality, actuators = [], [], [], []
    for i, s in enumerate(mm.struts):
        if s.u_axis is None:
            frame, joints = reference_frame(s.axis_home), f'<joint name="ball_{i}" type="ball"/>'
            axis_b, strut_rot = np.array([0.0, 0.0, 1.0]), np.eye(3)
        else:
            frame = s.u_frame()
            joints = (
                f'<joint name="u1_{i}" type="hinge" axis="1 0 0"/>'
                f'<joint name="u2_{i}" type="hinge" axis="0 1 0"/>'
            )
            axis_b = s.axis_in_u_body()
            strut_rot = reference_frame(axis_b)
        q_strut = _v(_wxyz(strut_rot))
        near, far = s.near, s.far
        body = (
            f'<body name="near_{i}" pos="{_v(s.root_point)}" quat="{_v(_wxyz(frame))}">{joints}'
            f'<inertial pos="{_v(near.com * axis_b)}" quat="{q_strut}" mass="{near.mass!r}" '
            f'diaginertia="{_v([near.normal, near.normal, near.axial])}"/>'
            f'<body name="far_{i}" pos="{_v(s.length_home * axis_b)}" quat="{q_strut}">'
            f'<joint name="slide_{i}" type="slide" axis="0 0 1"/>'
            f'<inertial pos="0 0 {-far.com!r}" mass="{far.mass!r}" '
            f'diaginertia="{_v([far.normal, far.normal, far.axial])}"/></body></body>'
        )
        (platform_bodies if s.platform_rooted else base_bodies).append(body)
        other = "world" if s.platform_rooted else "platform"
        equality.append(
            f'<connect name="close_{i}" body1="far_{i}" body2="{other}" anchor="0 0 0" '
            f'solref="{_v(ref)}" solimp="{_v(SOLIMP)}"/>'
        )
        actuators.append(f'<motor name="F_{i}" joint="slide_{i}" gear="1"/>')
    return (
        f'<mujoco model="hexapod"><compiler angle="radian" autolimits="true"/>'
        f'<option timestep="{dt!r}" integrator="RK4" gravity="{_v(mm.gravity)}" '
        f'solver="Newton" tolerance="1e-12" iterations="200"><flag contact="disable"/></option>'
        f'<worldbody><body name="platform" pos="{_v(home[:3])}" quat="{_v(_wxyz(rot))}">'
        f'<freejoint name="platform"/><inertial pos="{_v(mm.platform_com)}" '
        f'mass="{mm.platform_mass!r}" fullinertia="{_v(full)}"/>{"".join(platform_bodies)}'
        f"</body>{''.join(base_bodies)}</worldbody>"
        f"<equality>{''.join(equality)}</equality>"
        f"<actuator>{''.join(actuators)}</actuator></mujoco>"
    )


@dataclass
class MujocoMachine:
    mm: MachineModel
    model: Any
    data: Any

    def set_state(self, q: ArrayLike, qd: ArrayLike, forces: ArrayLike) -> None:
        """Put the machine at the platform state (q, qd), the struts consistent with it
        exactly, and the strut forces F on the motors."""
        m, d, mm = self.model, self.data, self.mm
        qv = np.asarray(q, dtype=float)
        rot = rates.euler_rotation(mm.orientation, qv[3:6])
        mujoco.mj_resetData(m, d)
        d.qpos[:3], d.qpos[3:7] = qv[:3], _wxyz(rot)
        d.qvel[:6] = rates.mujoco_free_velocity(mm.orientation, q, qd)
        for i, st in enumerate(strut_states(mm, q, qd)):
            s = mm.struts[i]
            slide = m.joint(f"slide_{i}")
            if st.joint_rotation is not None:
                j = m.joint(f"ball_{i}")
                d.qpos[j.qposadr[0] : j.qposadr[0] + 4] = _wxyz(st.joint_rotation)
                child = reference_frame(s.axis_home) @ st.joint_rotation
                d.qvel[j.dofadr[0] : j.dofadr[0] + 3] = child.T @ st.omega_rel
            else:
                assert st.u_angles is not None
                assert st.u_rates is not None
                for k in range(2):
                    j = m.joint(f"u{k + 1}_{i}")
                    d.qpos[j.qposadr[0]] = st.u_angles[k]
                    d.qvel[j.dofadr[0]] = st.u_rates[k]
            d.qpos[slide.qposadr[0]] = st.length - s.length_home
            d.qvel[slide.dofadr[0]] = st.length_rate
        d.ctrl[:] = np.asarray(forces, dtype=float)

    def platform_pose(self) -> tuple[Array, Array]:
        """The platform's position and rotation matrix now."""
        body = self.data.body("platform")
        return np.array(body.xpos), np.array(body.xmat).reshape(3, 3)

    def constraint_error(self) -> float:
        """Largest distance (m) between the two sides of a connect constraint now."""
        worst = 0.0
        pos, rot = self.platform_pose()
        for i, s in enumerate(self.mm.struts):
            end = np.array(self.data.body(f"far_{i}").xpos)
            other = s.end_point if s.platform_rooted else pos + rot @ s.end_point
            worst = max(worst, float(np.linalg.norm(end - other)))
        return worst

    def platform_acceleration(self, q: ArrayLike, qd: ArrayLike) -> Array:
        """hexapod's qdd from MuJoCo's forward dynamics (mj_forward) at the state set."""
        mujoco.mj_forward(self.model, self.data)
        qacc = np.array(self.data.qacc[:6])
        seq = self.mm.orientation
        qv, qdv = np.asarray(q, dtype=float), np.asarray(qd, dtype=float)
        rot = rates.euler_rotation(seq, qv[3:6])
        t = rates.euler_rate_matrix(seq, qv[3:6])
        alpha = rot @ qacc[3:6]
        t_dot = rates.euler_rate_matrix_dot(seq, qv[3:6], qdv[3:6])
        return np.concatenate([qacc[:3], np.linalg.solve(t, alpha - t_dot @ qdv[3:6])])

    def step(self, n: int = 1) -> None:
        mujoco.mj_step(self.model, self.data, n)


def build(mm: MachineModel, dt: float, solref: tuple[float, float] | None = None) -> MujocoMachine:
    model = mujoco.MjModel.from_xml_string(mjcf(mm, dt, solref))
    return MujocoMachine(mm, model, mujoco.MjData(model))
