//! Dynamics methods of `hexapod.Machine` (sections 7–9 of the paper): Newton–Euler inverse
//! dynamics, the Cartesian form M(q), h, G, forward dynamics, the joint-space form, energy.

use hexa_core::dynamics::friction;
use hexa_core::dynamics::{
    bias_forces, cartesian_forces, energy, forward_dynamics, forward_dynamics_cartesian,
    gravity_forces, inverse_dynamics, inverse_dynamics_details, joint_space_dynamics, mass_matrix,
    mass_matrix_unit_accel, InverseDynamicsDetails,
};
use hexa_core::kinematics::inverse::Pose;
use hexa_core::{Vector3, Vector6};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyTuple;

use crate::convert::{apply, collect, joint_model, matrix6_out, points_out, thread_count, Args};
use crate::errors::{invalid_argument, IntoPyResult};
use crate::machine::PyMachine;
use crate::results::{value, PyInverseDynamicsDetails};

/// Extracts the `K` arguments of a method that takes one state (shape (6,) each).
fn one_state<const K: usize>(
    py: Python<'_>,
    args: [(&Bound<'_, PyAny>, &str); K],
    method: &str,
) -> PyResult<[Vector6; K]> {
    match collect(args)? {
        Args::One(a) => Ok(a),
        Args::Many(_) => Err(invalid_argument(
            py,
            args[0].1,
            format!("expected shape (6,): {method} takes one state"),
        )),
    }
}

/// The details of one state; `t_f` (the friction part of tau) comes with friction only.
fn details(
    py: Python<'_>,
    d: &InverseDynamicsDetails,
    t_f: Option<&Vector6>,
) -> PyResult<PyInverseDynamicsDetails> {
    let v6 = |v: &Vector6| PyArray1::from_slice(py, v.as_slice()).into_any().unbind();
    let p = |v: &[Vector3; 6]| points_out(py, v).into_any().unbind();
    let c: [Vector3; 6] = core::array::from_fn(|i| d.motion.frames[i].c);
    let fr = d.friction.as_ref().zip(t_f);
    Ok(PyInverseDynamicsDetails {
        F: v6(&d.f),
        tau: v6(&d.tau),
        f_normal: p(&d.f_normal),
        f_axial: v6(&d.f_axial),
        u_moment: p(&d.u_moment),
        reaction_platform: p(&d.reaction_platform),
        reaction_base: p(&d.reaction_base),
        strut_omega: p(&d.motion.omega),
        strut_alpha: p(&d.motion.alpha),
        part1_acceleration: p(&d.motion.a1),
        part2_acceleration: p(&d.motion.a2),
        u_normal: p(&c),
        friction_platform: fr.map(|(s, _)| p(&s.torque_platform)),
        friction_base: fr.map(|(s, _)| p(&s.torque_base)),
        slip_platform: fr.map(|(s, _)| p(&s.slip_platform)),
        slip_base: fr.map(|(s, _)| p(&s.slip_base)),
        axial_residual: fr.map(|(s, _)| v6(&s.axial_residual)),
        friction_power: fr.map(|(s, _)| value(py, s.power())).transpose()?,
        T_f: fr.map(|(_, t)| v6(t)),
        iterations: fr.map(|(s, _)| value(py, s.iterations)).transpose()?,
        reaction_change: fr.map(|(s, _)| value(py, s.change)).transpose()?,
    })
}

state_method! {
    /// Newton–Euler inverse dynamics: the actuator forces F (N) that produce the motion
    /// (q, qd, qdd) (eqs. 53–72); rigid bodies.
    ///
    /// q, qd, qdd: pose (m, rad), Euler-angle rates and accelerations, shape (6,) → (6,), or
    /// all (N, 6) → (N, 6) with the GIL released. F_i > 0 pushes the platform away from the
    /// base (at home the struts of the default machine pull: F < 0).
    ///
    /// friction: False (default) for frictionless joints; True for Coulomb friction in the
    /// spherical joints (section 10, eqs. 97–111), solved by a fixed point on the joint
    /// reactions (`NotConvergedError` if it fails; needs `[friction]`).
    ///
    /// Needs the machine's mass properties: without them raises `MissingTableError`.
    inverse_dynamics(q, qd, qdd; friction) => inverse_dynamics
}

state_method! {
    /// The generalized forces tau = J⁻ᵀ F conjugate to q (eqs. 73–75): N for X, Y, Z and
    /// N·m per rad for the three angles. Shapes and `friction` as `inverse_dynamics`; with
    /// friction this is τ = M q̈ + N + G + T_f (eq. 107).
    ///
    /// Needs the machine's mass properties: without them raises `MissingTableError`.
    cartesian_forces(q, qd, qdd; friction) => cartesian_forces
}

state_method! {
    /// Forward dynamics: q̈ = M⁻¹ (J⁻ᵀ F − h) (eqs. 74, 77) for actuator forces F (N).
    ///
    /// q, qd, F: (6,) → (6,), or all (N, 6) → (N, 6) with the GIL released. A singular
    /// M (only on the angle convention's singular set, e.g. sin theta = 0 for z-x-z) raises
    /// `SingularError`.
    ///
    /// friction=True adds Coulomb friction in the spherical joints (section 10): M q̈ =
    /// J⁻ᵀ F − h − T_f(q, q̇, q̈), solved by a fixed point on q̈ and the joint reactions
    /// together (`NotConvergedError` if it fails; needs `[friction]`).
    ///
    /// Needs the machine's mass properties: without them raises `MissingTableError`.
    forward_dynamics(q, qd, F; friction) => forward_dynamics
}

state_method! {
    /// Exact derivatives of frictionless inverse dynamics at (q, qd, qdd): the tuple
    /// (dF_dq, dF_dqd, dF_dqdd), each (6, 6) with entry [i, j] = ∂F_i/∂x_j; all (N, 6) give
    /// three (N, 6, 6) with the GIL released. Forward-mode automatic differentiation through
    /// a closed form of the Newton–Euler dynamics (docs/derivatives.md): exact to rounding, no
    /// step. dF_dqdd equals J⁻ᵀ⁻¹ M (F is affine in qdd). Needs mass properties; raises as
    /// `inverse_dynamics`, and `SingularError` at a configuration singularity (where J1⁻ᵀ is
    /// singular). Defined on the angle convention's singular set, as `inverse_dynamics` is.
    inverse_dynamics_derivatives(q, qd, qdd) => hexa_core::dynamics::inverse_dynamics_derivatives
}

state_method! {
    /// Exact derivatives of frictionless forward dynamics at (q, qd, F): the tuple
    /// (dqdd_dq, dqdd_dqd, dqdd_dF), each (6, 6); all (N, 6) give three (N, 6, 6) with the
    /// GIL released. Through inverse dynamics at the answer: dqdd_dF = M⁻¹ J⁻ᵀ and
    /// dqdd_dx = −M⁻¹ J⁻ᵀ dF_dx (docs/derivatives.md). Raises as `forward_dynamics`, and
    /// `SingularError` where J1⁻ᵀ is (eq. 68).
    forward_dynamics_derivatives(q, qd, F) => hexa_core::dynamics::forward_dynamics_derivatives
}

state_method! {
    /// Forward dynamics from generalized forces: q̈ = M⁻¹ (tau − h) (eq. 77). Shapes as
    /// `forward_dynamics`, and `friction` too (then M q̈ = tau − h − T_f, eq. 107).
    ///
    /// Needs the machine's mass properties: without them raises `MissingTableError`.
    forward_dynamics_cartesian(q, qd, tau; friction) => forward_dynamics_cartesian
}

state_method! {
    /// Bias forces h(q, qd) = N(q, qd) + G(q) = tau(q, qd, 0) (section 8). Shapes as `ik`.
    ///
    /// Needs the machine's mass properties: without them raises `MissingTableError`.
    bias_forces(q, qd) => bias_forces
}

state_method! {
    /// Gravity forces G(q) = tau(q, 0, 0) (eq. 76). Shapes as `ik`.
    ///
    /// Needs the machine's mass properties: without them raises `MissingTableError`.
    gravity_forces(q) => gravity_forces
}

#[pymethods]
impl PyMachine {
    /// Inverse dynamics with its intermediate quantities, for one state (shape (6,) each).
    ///
    /// Returns an `InverseDynamicsDetails` of arrays in W (N, N·m, rad/s, rad/s², m/s²): `F`
    /// (6,), `tau` (6,), `f_normal` (6, 3) F_i^n of the platform on strut i (eq. 61),
    /// `f_axial` (6,) f_i^a (eq. 68), `u_moment` (6, 3) U-joint moments m_i c_i on strut i
    /// (eqs. 54, 60; zero for SS), `u_normal` (6, 3) c_i (zero for SS), `reaction_platform`
    /// (6, 3) F_i^n + F_i^a at a_i, `reaction_base` (6, 3) the base's force on strut i at b_i
    /// (eq. 111), `strut_omega`/`strut_alpha` (6, 3) strut angular velocities and
    /// accelerations (eqs. 37–50), `part1_acceleration`/`part2_acceleration` (6, 3) (eqs.
    /// 51–52).
    ///
    /// With friction=True (section 10) the reactions and forces include the joint friction,
    /// and these attributes (None without friction) are set: `friction_platform`,
    /// `friction_base` (6, 3) the friction torques (N·m) on strut i at its platform and base
    /// joints (zero at a U joint), `slip_platform`, `slip_base` (6, 3) the angular velocity
    /// of strut i relative to the platform (ω_i − ω) and to the base (ω_i), rad/s,
    /// `axial_residual` (6,) n_i · (τ_ai + τ_bi) of an S–S strut, N·m, the axial friction
    /// moment that the no-spin assumption leaves to whatever stops the strut spinning (zero
    /// for struts with a U joint, which carries it), `friction_power` (float, W, ≤ 0)
    /// Σ τ · ω_r, `T_f` (6,) the friction part of tau (eq. 108), `iterations` (int) and
    /// `reaction_change` (float) the fixed point's count and last relative change.
    ///
    /// Needs the machine's mass properties: without them raises `MissingTableError`.
    #[pyo3(signature = (q, qd, qdd, friction = false))]
    fn inverse_dynamics_details<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        qdd: &Bound<'py, PyAny>,
        friction: bool,
    ) -> PyResult<PyInverseDynamicsDetails> {
        let [q, qd, qdd] = one_state(
            py,
            [(q, "q"), (qd, "qd"), (qdd, "qdd")],
            "inverse_dynamics_details",
        )?;
        let m = &self.inner;
        let d = inverse_dynamics_details(m, &q, &qd, &qdd, joint_model(friction)).py_err(py)?;
        let t_f = if friction {
            Some(friction::friction_forces(m, &q, &d).py_err(py)?)
        } else {
            None
        };
        details(py, &d, t_f.as_ref())
    }

    /// The mass matrix M(q) of τ = M q̈ + h (eq. 76) in Euler-angle coordinates: kg in the
    /// X, Y, Z block, kg·m in the coupling blocks, kg·m² in the angle block.
    ///
    /// q: (6,) → (6, 6), or (N, 6) → (N, 6, 6). `method="direct"` (default) assembles M from
    /// the bodies' kinetic energy through their Jacobians; `"unit_acceleration"` is the
    /// paper's section-8 method (six inverse-dynamics calls with qd = 0, g = 0). They agree
    /// to rounding; the direct method is several times faster.
    ///
    /// Needs the machine's mass properties: without them raises `MissingTableError`.
    #[pyo3(signature = (q, method = "direct", *, threads = 1))]
    fn mass_matrix<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        method: &str,
        threads: i64,
    ) -> PyResult<Bound<'py, PyAny>> {
        let m = &self.inner;
        let threads = thread_count(py, threads)?;
        match method {
            "direct" => apply(py, [(q, "q")], threads, |[q]| mass_matrix(m, q)),
            "unit_acceleration" => {
                apply(py, [(q, "q")], threads, |[q]| mass_matrix_unit_accel(m, q))
            }
            other => Err(invalid_argument(
                py,
                "method",
                format!("expected \"direct\" or \"unit_acceleration\", got {other:?}"),
            )),
        }
    }

    /// The joint-space form M_j l̈ + N_j + G_j = F (eqs. 78–81) at one state (shape (6,)
    /// each): returns (M_j (6, 6) kg, N_j (6,) N, G_j (6,) N).
    ///
    /// Needs the machine's mass properties: without them raises `MissingTableError`.
    fn joint_space_dynamics<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let [q, qd] = one_state(py, [(q, "q"), (qd, "qd")], "joint_space_dynamics")?;
        let js = joint_space_dynamics(&self.inner, &q, &qd).py_err(py)?;
        PyTuple::new(
            py,
            [
                matrix6_out(py, &js.mj).into_any(),
                PyArray1::from_slice(py, js.nj.as_slice()).into_any(),
                PyArray1::from_slice(py, js.gj.as_slice()).into_any(),
            ],
        )
    }

    /// Mechanical energy (kinetic, potential) in J of the platform and both parts of every
    /// strut at one state, from each body's velocity (not from M). Potential is
    /// −Σ m g·r_COM, zero at the world origin. d/dt (kinetic + potential) = F · l̇.
    ///
    /// Needs the machine's mass properties: without them raises `MissingTableError`.
    fn energy(
        &self,
        py: Python<'_>,
        q: &Bound<'_, PyAny>,
        qd: &Bound<'_, PyAny>,
    ) -> PyResult<(f64, f64)> {
        let [q, qd] = one_state(py, [(q, "q"), (qd, "qd")], "energy")?;
        let e = energy(&self.inner, &q, &qd).py_err(py)?;
        Ok((e.kinetic, e.potential))
    }

    /// Strut unit vectors n_i = (a_i − b_i) / l_i in W (eq. 9) at one pose: shape (6, 3).
    fn strut_unit_vectors<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let [q] = one_state(py, [(q, "q")], "strut_unit_vectors")?;
        let pose = Pose::new(&self.inner, &q).py_err(py)?;
        Ok(points_out(py, &pose.n).into_any())
    }
}
