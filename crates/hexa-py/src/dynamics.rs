//! Dynamics methods of `hexapod.Machine` (sections 7–9 of the paper): Newton–Euler inverse
//! dynamics, the Cartesian form M(q), h, G, forward dynamics, the joint-space form, energy.

use hexa_core::dynamics::{
    bias_forces, cartesian_forces, energy, forward_dynamics, forward_dynamics_cartesian,
    gravity_forces, inverse_dynamics, inverse_dynamics_details, joint_space_dynamics, mass_matrix,
    mass_matrix_unit_accel, InverseDynamicsDetails,
};
use hexa_core::friction;
use hexa_core::kinematics::Pose;
use hexa_core::{Vector3, Vector6};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

use crate::convert::{apply, collect, matrix6_out, points_out, Args};
use crate::errors::{invalid_argument, to_pyerr};
use crate::machine::PyMachine;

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

fn details_dict<'py>(py: Python<'py>, d: &InverseDynamicsDetails) -> PyResult<Bound<'py, PyDict>> {
    let out = PyDict::new(py);
    out.set_item("F", PyArray1::from_slice(py, d.f.as_slice()))?;
    out.set_item("tau", PyArray1::from_slice(py, d.tau.as_slice()))?;
    out.set_item("f_normal", points_out(py, &d.f_normal))?;
    out.set_item("f_axial", PyArray1::from_slice(py, d.f_axial.as_slice()))?;
    out.set_item("u_moment", points_out(py, &d.u_moment))?;
    out.set_item("reaction_platform", points_out(py, &d.reaction_platform))?;
    out.set_item("reaction_base", points_out(py, &d.reaction_base))?;
    out.set_item("strut_omega", points_out(py, &d.motion.omega))?;
    out.set_item("strut_alpha", points_out(py, &d.motion.alpha))?;
    out.set_item("part1_acceleration", points_out(py, &d.motion.a1))?;
    out.set_item("part2_acceleration", points_out(py, &d.motion.a2))?;
    let c: [Vector3; 6] = core::array::from_fn(|i| d.motion.frames[i].c);
    out.set_item("u_normal", points_out(py, &c))?;
    Ok(out)
}

#[pymethods]
impl PyMachine {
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
    #[pyo3(signature = (q, qd, qdd, friction = false))]
    fn inverse_dynamics<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        qdd: &Bound<'py, PyAny>,
        friction: bool,
    ) -> PyResult<Bound<'py, PyAny>> {
        let m = &self.inner;
        apply(py, [(q, "q"), (qd, "qd"), (qdd, "qdd")], |[q, qd, qdd]| {
            if friction {
                friction::inverse_dynamics(m, q, qd, qdd)
            } else {
                inverse_dynamics(m, q, qd, qdd)
            }
        })
    }

    /// The generalized forces tau = J⁻ᵀ F conjugate to q (eqs. 73–75): N for X, Y, Z and
    /// N·m per rad for the three angles. Shapes and `friction` as `inverse_dynamics`; with
    /// friction this is τ = M q̈ + N + G + T_f (eq. 107).
    ///
    /// Needs the machine's mass properties: without them raises `MissingTableError`.
    #[pyo3(signature = (q, qd, qdd, friction = false))]
    fn cartesian_forces<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        qdd: &Bound<'py, PyAny>,
        friction: bool,
    ) -> PyResult<Bound<'py, PyAny>> {
        let m = &self.inner;
        apply(py, [(q, "q"), (qd, "qd"), (qdd, "qdd")], |[q, qd, qdd]| {
            if friction {
                friction::cartesian_forces(m, q, qd, qdd)
            } else {
                cartesian_forces(m, q, qd, qdd)
            }
        })
    }

    /// Inverse dynamics with its intermediate quantities, for one state (shape (6,) each).
    ///
    /// Returns a dict of arrays in W (N, N·m, rad/s, rad/s², m/s²): "F" (6,), "tau" (6,),
    /// "f_normal" (6, 3) F_i^n of the platform on strut i (eq. 61), "f_axial" (6,) f_i^a
    /// (eq. 68), "u_moment" (6, 3) U-joint moments m_i c_i on strut i (eqs. 54, 60; zero for
    /// SS), "u_normal" (6, 3) c_i (zero for SS), "reaction_platform" (6, 3) F_i^n + F_i^a at
    /// a_i, "reaction_base" (6, 3) the base's force on strut i at b_i (eq. 111),
    /// "strut_omega"/"strut_alpha" (6, 3) strut angular velocities and accelerations
    /// (eqs. 37–50), "part1_acceleration"/"part2_acceleration" (6, 3) (eqs. 51–52).
    ///
    /// With friction=True (section 10) the reactions and forces include the joint friction,
    /// and the dict adds "friction_platform", "friction_base" (6, 3) the friction torques
    /// (N·m) on strut i at its platform and base joints (zero at a U joint), "slip_platform",
    /// "slip_base" (6, 3) the angular velocity of strut i relative to the platform (ω_i − ω)
    /// and to the base (ω_i), rad/s, "axial_residual" (6,) n_i · (τ_ai + τ_bi) of an S–S
    /// strut, N·m, the axial friction moment that the no-spin assumption leaves to whatever
    /// stops the strut spinning (zero for struts with a U joint, which carries it),
    /// "friction_power" (float, W, ≤ 0) Σ τ · ω_r, "T_f" (6,) the friction part of tau
    /// (eq. 108), "iterations" (int) and "reaction_change" (float) the fixed point's count
    /// and last relative change.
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
    ) -> PyResult<Bound<'py, PyDict>> {
        let [q, qd, qdd] = one_state(
            py,
            [(q, "q"), (qd, "qd"), (qdd, "qdd")],
            "inverse_dynamics_details",
        )?;
        let m = &self.inner;
        let err = |e| to_pyerr(py, e, None);
        if !friction {
            let d = inverse_dynamics_details(m, &q, &qd, &qdd).map_err(err)?;
            return details_dict(py, &d);
        }
        let d = friction::inverse_dynamics_details(m, &q, &qd, &qdd).map_err(err)?;
        let out = details_dict(py, &d)?;
        let t_f = friction::friction_forces(m, &q, &d).map_err(err)?;
        if let Some(s) = &d.friction {
            out.set_item("friction_platform", points_out(py, &s.torque_platform))?;
            out.set_item("friction_base", points_out(py, &s.torque_base))?;
            out.set_item("slip_platform", points_out(py, &s.slip_platform))?;
            out.set_item("slip_base", points_out(py, &s.slip_base))?;
            out.set_item(
                "axial_residual",
                PyArray1::from_slice(py, s.axial_residual.as_slice()),
            )?;
            out.set_item("friction_power", s.power())?;
            out.set_item("T_f", PyArray1::from_slice(py, t_f.as_slice()))?;
            out.set_item("iterations", s.iterations)?;
            out.set_item("reaction_change", s.change)?;
        }
        Ok(out)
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
    #[pyo3(signature = (q, method = "direct"))]
    fn mass_matrix<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        method: &str,
    ) -> PyResult<Bound<'py, PyAny>> {
        let m = &self.inner;
        match method {
            "direct" => apply(py, [(q, "q")], |[q]| mass_matrix(m, q)),
            "unit_acceleration" => apply(py, [(q, "q")], |[q]| mass_matrix_unit_accel(m, q)),
            other => Err(invalid_argument(
                py,
                "method",
                format!("expected \"direct\" or \"unit_acceleration\", got {other:?}"),
            )),
        }
    }

    /// Bias forces h(q, qd) = N(q, qd) + G(q) = tau(q, qd, 0) (section 8). Shapes as `ik`.
    ///
    /// Needs the machine's mass properties: without them raises `MissingTableError`.
    fn bias_forces<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let m = &self.inner;
        apply(py, [(q, "q"), (qd, "qd")], |[q, qd]| bias_forces(m, q, qd))
    }

    /// Gravity forces G(q) = tau(q, 0, 0) (eq. 76). Shapes as `ik`.
    ///
    /// Needs the machine's mass properties: without them raises `MissingTableError`.
    fn gravity_forces<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let m = &self.inner;
        apply(py, [(q, "q")], |[q]| gravity_forces(m, q))
    }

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
    #[allow(non_snake_case)]
    #[pyo3(signature = (q, qd, F, friction = false))]
    fn forward_dynamics<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        F: &Bound<'py, PyAny>,
        friction: bool,
    ) -> PyResult<Bound<'py, PyAny>> {
        let m = &self.inner;
        apply(py, [(q, "q"), (qd, "qd"), (F, "F")], |[q, qd, f]| {
            if friction {
                Ok(friction::forward_dynamics(m, q, qd, f)?.0)
            } else {
                forward_dynamics(m, q, qd, f)
            }
        })
    }

    /// Forward dynamics from generalized forces: q̈ = M⁻¹ (tau − h) (eq. 77). Shapes as
    /// `forward_dynamics`, and `friction` too (then M q̈ = tau − h − T_f, eq. 107).
    ///
    /// Needs the machine's mass properties: without them raises `MissingTableError`.
    #[pyo3(signature = (q, qd, tau, friction = false))]
    fn forward_dynamics_cartesian<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        tau: &Bound<'py, PyAny>,
        friction: bool,
    ) -> PyResult<Bound<'py, PyAny>> {
        let m = &self.inner;
        apply(py, [(q, "q"), (qd, "qd"), (tau, "tau")], |[q, qd, t]| {
            if friction {
                Ok(friction::forward_dynamics_cartesian(m, q, qd, t)?.0)
            } else {
                forward_dynamics_cartesian(m, q, qd, t)
            }
        })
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
        let js = joint_space_dynamics(&self.inner, &q, &qd).map_err(|e| to_pyerr(py, e, None))?;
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
        let e = energy(&self.inner, &q, &qd).map_err(|e| to_pyerr(py, e, None))?;
        Ok((e.kinetic, e.potential))
    }

    /// Strut unit vectors n_i = (a_i − b_i) / l_i in W (eq. 9) at one pose: shape (6, 3).
    fn strut_unit_vectors<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let [q] = one_state(py, [(q, "q")], "strut_unit_vectors")?;
        let pose = Pose::new(&self.inner, &q).map_err(|e| to_pyerr(py, e, None))?;
        Ok(points_out(py, &pose.n).into_any())
    }
}
