"""hexapod's machine as a closed-loop Pinocchio model, and its forward dynamics by
`pinocchio.constraintDynamics` (Pinocchio 3 and 4, PyPI `pin`).

The tree: the platform on a free flyer (frame P at the tool point, its mass, centre of mass
and inertia about it in P from the machine); six strut chains (see `struts`): the root joint
(spherical, or a universal joint as two revolutes, RX about the machine's fixed axis u_i then
RY about the second axis v_i), the near part, a prismatic joint (PZ) whose coordinate is the
strut length, the far part (each part a body with the machine's mass, centre of mass on the
strut axis and axisymmetric inertia); the loop closed at the other end by a 3-D rigid
constraint (a spherical joint) between the far part's origin and the joint point on the
platform, or on the base for an `SU` strut. The strut forces F are the prismatic joints'
torques.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from . import rates
from .struts import MachineModel, Part, reference_frame, strut_states

Array = NDArray[np.float64]


def _inertia(part: Part, com_z: float) -> Any:
    return pin.Inertia(
        part.mass, np.array([0.0, 0.0, com_z]), np.diag([part.normal, part.normal, part.axial])
    )


@dataclass
class PinocchioMachine:
    mm: MachineModel
    model: Any
    data: Any
    constraints: Any
    constraint_datas: Any
    settings: Any
    prismatic_v: list[int]  # index in v (and tau) of each strut's prismatic joint
    prismatic_q: list[int]
    root_q: list[int]  # index in q of each root joint's first coordinate
    root_v: list[int]

    def state(self, q: ArrayLike, qd: ArrayLike) -> tuple[Array, Array]:
        """Pinocchio's (q, v) of the platform state (q, qd), struts included."""
        seq = self.mm.orientation
        config, vel = rates.to_free_flyer(seq, q, qd)
        qp = np.zeros(self.model.nq)
        vp = np.zeros(self.model.nv)
        qp[:7], vp[:6] = config, vel
        for i, st in enumerate(strut_states(self.mm, q, qd)):
            iq, iv = self.root_q[i], self.root_v[i]
            if st.joint_rotation is not None:
                qp[iq : iq + 4] = rates.quaternion_xyzw(st.joint_rotation)
                # the spherical joint's velocity is in its child frame
                child = reference_frame(self.mm.struts[i].axis_home) @ st.joint_rotation
                vp[iv : iv + 3] = child.T @ st.omega_rel
            else:
                assert st.u_angles is not None
                assert st.u_rates is not None
                qp[iq : iq + 2], vp[iv : iv + 2] = st.u_angles, st.u_rates
            qp[self.prismatic_q[i]] = st.length
            vp[self.prismatic_v[i]] = st.length_rate
        return qp, vp

    def tau(self, forces: ArrayLike) -> Array:
        tau = np.zeros(self.model.nv)
        tau[self.prismatic_v] = np.asarray(forces, dtype=float)
        return tau

    def forward(self, qp: Array, vp: Array, tau: Array) -> Array:
        """`constraintDynamics`: the whole tree's acceleration."""
        return np.asarray(
            pin.constraintDynamics(
                self.model,
                self.data,
                qp,
                vp,
                tau,
                self.constraints,
                self.constraint_datas,
                self.settings,
            )
        )

    def forward_dynamics(self, q: ArrayLike, qd: ArrayLike, forces: ArrayLike) -> Array:
        """hexapod's qdd from Pinocchio's forward dynamics at (q, qd) with strut forces F."""
        qp, vp = self.state(q, qd)
        a = self.forward(qp, vp, self.tau(forces))
        return rates.pose_acceleration(self.mm.orientation, q, qd, a[:6])

    def inverse_dynamics(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike) -> Array:
        """The strut forces that give qdd, from Pinocchio alone: the platform's acceleration
        is affine in F, so seven forward-dynamics calls give it exactly (to rounding): at
        F = 0 and at a force of `scale` N on each strut in turn."""
        qp, vp = self.state(q, qd)
        scale = 1e3
        seq = self.mm.orientation
        target = rates.free_flyer_acceleration(seq, q, qd, qdd)
        a0 = self.forward(qp, vp, self.tau(np.zeros(6)))[:6]
        cols = np.empty((6, 6))
        for j in range(6):
            cols[:, j] = self.forward(qp, vp, self.tau(scale * np.eye(6)[j]))[:6] - a0
        return scale * np.linalg.solve(cols, target - a0)

    def constraint_residual(self, qp: Array) -> float:
        """Largest distance (m) between the two sides of a loop-closing point constraint."""
        pin.forwardKinematics(self.model, self.data, qp)
        worst = 0.0
        for cm in self.constraints:
            p1 = self.data.oMi[cm.joint1_id].act(cm.joint1_placement).translation
            p2 = self.data.oMi[cm.joint2_id].act(cm.joint2_placement).translation
            worst = max(worst, float(np.linalg.norm(p1 - p2)))
        return worst


def build(mm: MachineModel, accuracy: float = 1e-14) -> PinocchioMachine:
    model = pin.Model()
    model.gravity = pin.Motion(np.concatenate([mm.gravity, np.zeros(3)]))
    ff = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "platform")
    model.appendBodyToJoint(
        ff, pin.Inertia(mm.platform_mass, mm.platform_com, mm.platform_inertia), pin.SE3.Identity()
    )
    prismatic, roots = [], []
    constraints = pin.StdVec_RigidConstraintModel()
    for i, s in enumerate(mm.struts):
        parent = ff if s.platform_rooted else 0
        if s.u_axis is None:
            root = model.addJoint(
                parent,
                pin.JointModelSpherical(),
                pin.SE3(reference_frame(s.axis_home), s.root_point),
                f"root_{i}",
            )
            last, strut_frame = root, pin.SE3.Identity()
        else:
            root = model.addJoint(
                parent, pin.JointModelRX(), pin.SE3(s.u_frame(), s.root_point), f"u1_{i}"
            )
            last = model.addJoint(root, pin.JointModelRY(), pin.SE3.Identity(), f"u2_{i}")
            # the strut frame: z along the strut, fixed in the U joint's moving body
            strut_frame = pin.SE3(reference_frame(s.axis_in_u_body()), np.zeros(3))
        model.appendBodyToJoint(last, _inertia(s.near, s.near.com), strut_frame)
        slide = model.addJoint(last, pin.JointModelPZ(), strut_frame, f"slide_{i}")
        model.appendBodyToJoint(slide, _inertia(s.far, -s.far.com), pin.SE3.Identity())
        roots.append(root)
        prismatic.append(slide)
        other = 0 if s.platform_rooted else ff
        cm = pin.RigidConstraintModel(
            pin.ContactType.CONTACT_3D,
            model,
            slide,
            pin.SE3.Identity(),
            other,
            pin.SE3(np.eye(3), s.end_point),
            pin.ReferenceFrame.LOCAL,
        )
        constraints.append(cm)
    data = model.createData()
    datas = pin.StdVec_RigidConstraintData()
    for cm in constraints:
        datas.append(cm.createData())
    pin.initConstraintDynamics(model, data, constraints, datas)
    # mu = 0: the exact KKT solve, no proximal regularization (the constraints are independent)
    settings = pin.ProximalSettings(accuracy, 0.0, 1)
    return PinocchioMachine(
        mm,
        model,
        data,
        constraints,
        datas,
        settings,
        [model.joints[j].idx_v for j in prismatic],
        [model.joints[j].idx_q for j in prismatic],
        [model.joints[j].idx_q for j in roots],
        [model.joints[j].idx_v for j in roots],
    )
