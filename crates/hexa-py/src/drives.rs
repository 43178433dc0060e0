//! The drives and the coupled system (section 9) as methods of `hexapod.Machine`: the drive
//! model, the state derivative, the feed-forward along a trajectory, RK4's step limit.

use hexa_core::drives::actuator::Drive;
use hexa_core::drives::coupled::{state_derivative, State};
use hexa_core::Vector6;
use numpy::prelude::*;
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::{
    joint_model, rows, shape_mismatch, shape_of, split_rows, split_rows_of, thread_count, Rows,
    COSTLY_ROWS_PER_THREAD,
};
use crate::errors::{non_finite, to_pyerr, IntoPyResult};
use crate::machine::PyMachine;
use crate::record::PyRecord;
use crate::results::{value, PyActuatorModel, PyStepLimit};
use crate::simulate::rest;

#[pymethods]
impl PyMachine {
    /// The drive of every strut reduced to the strut axis (eqs. 83–85, 94–96), an
    /// `ActuatorModel` of floats named as the paper's symbols: `M_a` (kg·m, eq. 83), `V_a`
    /// (N·m·s/m, eq. 84), `K_a` (m, eq. 85), `motor_per_length` (2πn/p, rad/m, eq. 96),
    /// `K_t` (N·m/A), `K_b` (V·s/rad), `R` (Ω), `L` (H). Eq. 82 reads
    /// `M_a l̈ + V_a l̇ + K_a F = τ_m`. Raises `MissingTableError` without an `[actuator]`.
    fn actuator_model(&self, py: Python<'_>) -> PyResult<PyActuatorModel> {
        let d = Drive::of(&self.inner, "actuator_model").py_err(py)?;
        Ok(PyActuatorModel {
            M_a: value(py, d.m_a)?,
            V_a: value(py, d.v_a)?,
            K_a: value(py, d.k_a)?,
            motor_per_length: value(py, d.motor_per_length)?,
            K_t: value(py, d.k_t)?,
            K_b: value(py, d.k_b)?,
            R: value(py, d.resistance)?,
            L: value(py, d.inductance)?,
        })
    }

    /// The state derivative ẋ = f(x, v) of the platform coupled to its drives (eqs. 90,
    /// 94–96): x = (q, q̇, i), shape (18,): the pose (m, rad, the machine's angle convention),
    /// its rates, the six motor currents (A); v the six motor voltages (V), shape (6,).
    /// Returns (q̇, q̈, di/dt), shape (18,). A batch x (N, 18) with v (N, 6) gives (N, 18),
    /// computed with the GIL released.
    ///
    /// q̈ solves eq. 90 in its symmetric positive-definite form
    /// (M + (M_a/K_a) J⁻ᵀJ⁻¹) q̈ = J⁻ᵀ(τ_m/K_a − (M_a/K_a)(dJ⁻¹/dt) q̇ − (V_a/K_a) l̇) − h
    /// with τ_m = K_t i, by Cholesky; L di/dt = v − R i − K_b θ̇_m (eq. 95), v the voltage
    /// the amplifier applies for the one given (with `[actuator]`'s `voltage_max` or
    /// `current_max`: docs/control.md). Needs mass properties and `[actuator]`
    /// (`MissingTableError`); raises `SingularError` on the angle convention's singular set
    /// (with friction=True also at a configuration singularity, where the joint reactions
    /// have no solution).
    ///
    /// friction=True adds Coulomb friction in the spherical joints (section 10): T_f joins h
    /// on the right, q̈ and the joint reactions found together by a fixed point (needs
    /// `[friction]`; `NotConvergedError` if it fails).
    #[pyo3(signature = (x, v, friction = false, *, threads = 1))]
    fn state_derivative<'py>(
        &self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
        friction: bool,
        threads: i64,
    ) -> PyResult<Bound<'py, PyAny>> {
        let m = &self.inner;
        let joints = joint_model(friction);
        let threads = thread_count(py, threads)?;
        match (rows::<18>(x, "x")?, rows::<6>(v, "v")?) {
            (Rows::One(x), Rows::One(v)) => {
                let xd =
                    state_derivative(m, &State::from(x), &Vector6::from(v), joints).py_err(py)?;
                Ok(PyArray1::from_slice(py, xd.as_slice()).into_any())
            }
            (Rows::Many(x), Rows::Many(v)) if x.len() == v.len() => {
                let n = x.len();
                let mut out = vec![0.0; 18 * n];
                py.detach(|| {
                    split_rows(&mut out, 18, threads, &|first, chunk| {
                        for (j, slot) in chunk.chunks_exact_mut(18).enumerate() {
                            let k = first + j;
                            let xd = state_derivative(
                                m,
                                &State::from(x[k]),
                                &Vector6::from(v[k]),
                                joints,
                            )
                            .map_err(|e| (k, e))?;
                            slot.copy_from_slice(xd.as_slice());
                        }
                        Ok(())
                    })
                })
                .map_err(|(k, e)| to_pyerr(py, e, Some(k)))?;
                Ok(PyArray1::from_vec(py, out).reshape([n, 18])?.into_any())
            }
            (x, v) => Err(shape_mismatch(
                py,
                "v",
                &shape_of(v.batch_len(), "6,"),
                "x",
                &shape_of(x.batch_len(), "18,"),
            )),
        }
    }
}

/// The numbers of one linearisation in a batch: `A` (18 × 18), then `B` (18 × 6).
const LINEAR_WIDTH: usize = 18 * 18 + 18 * 6;

/// One time of `Machine.feedforward`: the motion, its feed-forward, the Fig. 8 components.
type FfRow = (
    hexa_core::motion::trajectory::Sample,
    hexa_core::drives::feedforward::FeedForward,
    [Vector6; 6],
);

#[pymethods]
impl PyMachine {
    /// The feed-forward along trajectory `traj` at times `t` (a float or (N,)): the exact
    /// inverse of the coupled model (eqs. 72, 82–96). A record with `t` and arrays (N, 6)
    /// (or (6,) for a float t): `q, qd, qdd, l, ldot, lddot, force` (rigid-body actuator
    /// forces F, N), `motor_torque` (τ_m, N·m), `current` (A), `current_rate` (A/s, from
    /// τ̇_m, a fourth-order difference along the motion's cubic, error < 1e-9 relative),
    /// `voltage` (V), and `components`: a dict of the five joint-force components of Fig. 8
    /// in N — `rigid_inertial` (JᵀMJ l̈), `actuator_inertial` ((M_a/K_a) l̈),
    /// `coriolis_centrifugal` (JᵀN − JᵀMJ (dJ⁻¹/dt) q̇), `actuator_damping` ((V_a/K_a) l̇),
    /// `gravity` (JᵀG) — which sum to τ_m/K_a. At a switch time `side` ("after" or "before")
    /// picks the limit; where q̈ jumps (a trapezoidal profile) the current jumps and the
    /// exact voltage holds a Dirac impulse L Δi that no array can show.
    ///
    /// The stroke is not checked (the feed-forward of a motion the struts cannot make is
    /// still its inverse model): `m.in_workspace(r.q)` or `m.ik(r.q)` checks it, and
    /// `trajectory.largest_circle_radius(m)` says what circle fits.
    ///
    /// friction=True puts Coulomb friction in the spherical joints into F (section 10;
    /// needs `[friction]`), and `components` gains `friction`, the force change it causes
    /// (F with friction − F without), so that the six still sum to τ_m/K_a.
    #[pyo3(signature = (traj, t, side = "after", friction = false))]
    fn feedforward<'py>(
        &self,
        py: Python<'py>,
        traj: &crate::trajectory::PyTrajectory,
        t: &Bound<'py, PyAny>,
        side: &str,
        friction: bool,
    ) -> PyResult<PyRecord> {
        let joints = joint_model(friction);
        use hexa_core::drives::feedforward::{feedforward_at, force_components};
        let s = crate::trajectory::side(py, side)?;
        let (ts, single) = crate::trajectory::times(t, "t")?;
        let m = &self.inner;
        let tr = &traj.inner;
        let out = py
            .detach(|| {
                let mut out = Vec::with_capacity(ts.len());
                for (k, &t) in ts.iter().enumerate() {
                    let sample = tr.sample(t, s);
                    let ff = feedforward_at(m, &sample, joints).map_err(|e| (k, e))?;
                    let comps = force_components(m, &sample, joints).map_err(|e| (k, e))?;
                    out.push((sample, ff, comps));
                }
                Ok(out)
            })
            .map_err(|(k, e)| to_pyerr(py, e, if single { None } else { Some(k) }))?;
        let col = |f: &dyn Fn(&FfRow) -> Vector6| {
            let v: Vec<Vector6> = out.iter().map(f).collect();
            crate::trajectory::stack(py, &v, single)
        };
        let d = PyDict::new(py);
        if single {
            d.set_item("t", ts[0])?;
        } else {
            d.set_item("t", PyArray1::from_slice(py, &ts))?;
        }
        d.set_item("q", col(&|r| r.0.q)?)?;
        d.set_item("qd", col(&|r| r.0.qd)?)?;
        d.set_item("qdd", col(&|r| r.0.qdd)?)?;
        d.set_item("l", col(&|r| r.1.l)?)?;
        d.set_item("ldot", col(&|r| r.1.ldot)?)?;
        d.set_item("lddot", col(&|r| r.1.lddot)?)?;
        d.set_item("force", col(&|r| r.1.force)?)?;
        d.set_item("motor_torque", col(&|r| r.1.motor_torque)?)?;
        d.set_item("current", col(&|r| r.1.current)?)?;
        d.set_item("current_rate", col(&|r| r.1.current_rate)?)?;
        d.set_item("voltage", col(&|r| r.1.voltage)?)?;
        let comps = PyDict::new(py);
        for (k, name) in [
            "rigid_inertial",
            "actuator_inertial",
            "coriolis_centrifugal",
            "actuator_damping",
            "gravity",
            "friction",
        ]
        .iter()
        .take(if friction { 6 } else { 5 })
        .enumerate()
        {
            comps.set_item(name, col(&|r| r.2[k])?)?;
        }
        d.set_item("components", comps)?;
        Ok(PyRecord::new(d))
    }

    /// The coupled system of `state_derivative` linearised at (x, v): the tuple (A, B),
    /// A = ∂ẋ/∂x of shape (18, 18), B = ∂ẋ/∂v of shape (18, 6), exact to rounding
    /// (docs/derivatives.md), so that δẋ = A δx + B δv. x (18,) and v (6,) as
    /// `state_derivative`; x (N, 18) and v (N, 6) give A (N, 18, 18) and B (N, 18, 6), with
    /// the GIL released and `threads` as the batch calls' (a gain schedule, an MPC's
    /// horizon). Where the amplifier's limits act, the side it took is linearised (a strut
    /// at either limit has a zero column in B: the command no longer moves its voltage).
    /// friction=True linearises the Coulomb friction model too, exactly, where every ball
    /// slips faster than the friction table's slip_band; inside the band (at rest, say) it
    /// raises ValueError naming the strut, since the torque there is the band's
    /// regularisation, not the joint's.
    #[pyo3(signature = (x, v, friction = false, *, threads = 1))]
    fn linearize<'py>(
        &self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
        friction: bool,
        threads: i64,
    ) -> PyResult<Bound<'py, pyo3::types::PyTuple>> {
        let m = &self.inner;
        let joints = joint_model(friction);
        let threads = thread_count(py, threads)?;
        let one = |x: &[f64; 18], v: &[f64; 6]| {
            hexa_core::drives::linearize::linearize(m, &State::from(*x), &Vector6::from(*v), joints)
        };
        // Row-major: nalgebra stores columns, so the transpose's storage is the rows.
        let (a, b, shape) = match (rows::<18>(x, "x")?, rows::<6>(v, "v")?) {
            (Rows::One(x), Rows::One(v)) => {
                let lin = py.detach(|| one(&x, &v)).py_err(py)?;
                let (a, b) = (lin.a.transpose(), lin.b.transpose());
                (a.as_slice().to_vec(), b.as_slice().to_vec(), None)
            }
            (Rows::Many(x), Rows::Many(v)) if x.len() == v.len() => {
                let n = x.len();
                // One row of A's 324 numbers and then B's 108 per state, split after.
                let mut out = vec![0.0; LINEAR_WIDTH * n];
                py.detach(|| {
                    let per = COSTLY_ROWS_PER_THREAD;
                    split_rows_of(&mut out, LINEAR_WIDTH, threads, per, &|first, chunk| {
                        for (j, slot) in chunk.chunks_exact_mut(LINEAR_WIDTH).enumerate() {
                            let k = first + j;
                            let lin = one(&x[k], &v[k]).map_err(|e| (k, e))?;
                            let (a, b) = slot.split_at_mut(324);
                            a.copy_from_slice(lin.a.transpose().as_slice());
                            b.copy_from_slice(lin.b.transpose().as_slice());
                        }
                        Ok(())
                    })
                })
                .map_err(|(k, e)| to_pyerr(py, e, Some(k)))?;
                let rows = out.chunks_exact(LINEAR_WIDTH);
                let a = rows.clone().flat_map(|r| &r[..324]).copied().collect();
                let b = rows.flat_map(|r| &r[324..]).copied().collect();
                (a, b, Some(n))
            }
            (x, v) => {
                return Err(shape_mismatch(
                    py,
                    "v",
                    &shape_of(v.batch_len(), "6,"),
                    "x",
                    &shape_of(x.batch_len(), "18,"),
                ))
            }
        };
        let (a, b) = match shape {
            None => (
                PyArray1::from_vec(py, a).reshape([18, 18])?.into_any(),
                PyArray1::from_vec(py, b).reshape([18, 6])?.into_any(),
            ),
            Some(n) => (
                PyArray1::from_vec(py, a).reshape([n, 18, 18])?.into_any(),
                PyArray1::from_vec(py, b).reshape([n, 18, 6])?.into_any(),
            ),
        };
        pyo3::types::PyTuple::new(py, [a, b])
    }

    /// The longest RK4 step `simulate` can take from state `x0` (18,), default home at rest
    /// with the current that holds it: the frictionless coupled system linearised at x0, its
    /// eigenvalues, and the smallest step at which a mode leaves RK4's region of absolute
    /// stability (an undamped mode at |λ dt| = 2√2; the platform's zero modes and modes
    /// that grow of themselves are passed over). Returns a `StepLimit`: `dt_max` (s; inf if no
    /// mode limits it) and `eigenvalue` (complex, 1/s), the mode that sets it — on most
    /// machines the drives' own current–strut pair, not the electrical pole −R/L alone. `simulate` refuses a
    /// `dt` past it; for an accurate current take a few times less. Needs mass properties
    /// and `[actuator]`.
    #[pyo3(signature = (x0 = None))]
    fn step_limit<'py>(
        &self,
        py: Python<'py>,
        x0: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<PyStepLimit> {
        let m = &self.inner;
        let x: State = match x0 {
            None => rest(m).py_err(py)?,
            Some(x) => {
                let x = crate::convert::one_row::<18>(x, "x0", "step_limit takes one state")?;
                if let Some(k) = x.iter().position(|v| !v.is_finite()) {
                    return Err(non_finite(py, "x0", None, k, x[k]));
                }
                State::from(x)
            }
        };
        let limit = py
            .detach(|| hexa_core::sim::stability::step_limit(m, &x, &Vector6::zeros()))
            .py_err(py)?;
        let (re, im) = limit.eigenvalue;
        Ok(PyStepLimit {
            dt_max: value(py, limit.dt_max)?,
            eigenvalue: pyo3::types::PyComplex::from_doubles(py, re, im)
                .into_any()
                .unbind(),
        })
    }
}
