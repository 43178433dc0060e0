//! Kinematics methods of `hexapod.Machine` (section 4 and 5 of the paper) and `FkResult`.

use hexa_core::kinematics::fk::{fk_observed, Branch, FkMethod, FkOptions, FkResult};
use hexa_core::kinematics::inverse::{
    ik, jacobian_inv_dot_at, lengths, lengths_and_jacobian_inv, pose_from_rotation, rotation_at,
    strut_accelerations, strut_velocities,
};
use hexa_core::kinematics::parameters::ik_parameter_jacobian;
use hexa_core::kinematics::singularity::singularity;
use hexa_core::{Machine, Matrix3, Vector3, Vector6};
use numpy::prelude::*;
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyTuple;

use crate::convert::{
    apply, matrices3_out, matrix3_from_rows, matrix3_out, rotations, rows, shape_mismatch,
    shape_of, split_rows, thread_count, Output, Rows,
};
use crate::errors::{invalid_argument, to_pyerr, IntoPyResult};
use crate::machine::PyMachine;

/// Outcome of `Machine.fk`. For a single call `q` has shape (6,), `rotation` (3, 3),
/// `iterations` is an int, `residual` a float (m) and `converged` a bool; for a batch of N,
/// they are arrays of shape (N, 6), (N, 3, 3), (N,) int64, (N,) float64 and (N,) bool.
/// `history` is None unless asked for (single calls only): then an array of shape
/// (iterations + 1, 6), the guess first.
#[pyclass(name = "FkResult", module = "hexapod", frozen)]
#[derive(Debug)]
pub(crate) struct PyFkResult {
    /// The solution (last iterate), q = (X, Y, Z, a1, a2, a3): m and rad, the angles in the
    /// machine's convention. On the convention's singular set they are one valid choice.
    #[pyo3(get)]
    q: Py<PyAny>,
    /// The platform rotation W_R_P of the solution, exact wherever the angles are not.
    #[pyo3(get)]
    rotation: Py<PyAny>,
    /// Newton updates done (Table III: 3 from its q0 at tol = 1e-6).
    #[pyo3(get)]
    iterations: Py<PyAny>,
    /// Residual ‖l(q) − l_given‖₂ at `q`, m.
    #[pyo3(get)]
    residual: Py<PyAny>,
    /// Whether `residual < tol` and, with `branch="home"` (the default), `branch_ok`.
    #[pyo3(get)]
    converged: Py<PyAny>,
    /// Whether `q` is in home's assembly mode: the platform on the same side of the base as
    /// at home, and det J1⁻¹ of home's sign (False for the mirror image below the base).
    #[pyo3(get)]
    branch_ok: Py<PyAny>,
    /// The iterates q_0 (the guess) … q_k, shape (iterations + 1, 6), or None.
    #[pyo3(get)]
    history: Py<PyAny>,
}

#[pymethods]
impl PyFkResult {
    #[new]
    #[pyo3(signature = (q, rotation, iterations, residual, converged, history = None, branch_ok = None))]
    fn new(
        py: Python<'_>,
        q: Py<PyAny>,
        rotation: Py<PyAny>,
        iterations: Py<PyAny>,
        residual: Py<PyAny>,
        converged: Py<PyAny>,
        history: Option<Py<PyAny>>,
        branch_ok: Option<Py<PyAny>>,
    ) -> PyResult<Self> {
        let branch_ok = match branch_ok {
            Some(b) => b,
            None => true.into_pyobject(py)?.to_owned().into_any().unbind(),
        };
        Ok(Self {
            q,
            rotation,
            iterations,
            residual,
            converged,
            branch_ok,
            history: history.unwrap_or_else(|| py.None()),
        })
    }

    /// Pickling: the same fields, arrays copied by numpy's own pickling.
    fn __reduce__<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let args = PyTuple::new(
            py,
            [
                self.q.clone_ref(py),
                self.rotation.clone_ref(py),
                self.iterations.clone_ref(py),
                self.residual.clone_ref(py),
                self.converged.clone_ref(py),
                self.history.clone_ref(py),
                self.branch_ok.clone_ref(py),
            ],
        )?;
        Ok((py.get_type::<PyFkResult>().into_any(), args))
    }

    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        Ok(format!(
            "FkResult(q={}, rotation={}, iterations={}, residual={}, converged={}, \
             branch_ok={}, history={})",
            self.q.bind(py).repr()?,
            self.rotation.bind(py).repr()?,
            self.iterations.bind(py).repr()?,
            self.residual.bind(py).repr()?,
            self.converged.bind(py).repr()?,
            self.branch_ok.bind(py).repr()?,
            self.history.bind(py).repr()?,
        ))
    }
}

/// What the guess of a batch fk is.
enum Guess {
    /// The home pose for the first row, then the last converged solution (warm start).
    WarmStart(Vector6),
    /// The same guess for every row.
    Same(Vector6),
    /// One guess per row.
    Each(Vec<Vector6>),
}

fn fk_options(
    py: Python<'_>,
    tol: f64,
    max_iter: i64,
    method: &str,
    max_step: f64,
    check_limits: bool,
    branch: &str,
) -> PyResult<FkOptions> {
    let branch = match branch {
        "home" => Branch::Home,
        "any" => Branch::Any,
        other => {
            return Err(invalid_argument(
                py,
                "branch",
                format!("expected \"home\" or \"any\", got {other:?}"),
            ))
        }
    };
    let method = match method {
        "newton" => FkMethod::Newton,
        "damped" => FkMethod::Damped,
        "euler" => FkMethod::Euler,
        other => {
            return Err(invalid_argument(
                py,
                "method",
                format!("expected \"newton\", \"damped\" or \"euler\", got {other:?}"),
            ))
        }
    };
    let max_iter = usize::try_from(max_iter).map_err(|_| {
        invalid_argument(
            py,
            "max_iter",
            format!("must be at least 1, got {max_iter}"),
        )
    })?;
    Ok(FkOptions {
        tol,
        max_iter,
        method,
        max_step,
        check_stroke: check_limits,
        branch,
    })
}

fn single_result(
    py: Python<'_>,
    r: &FkResult,
    history: Option<Vec<Vector6>>,
) -> PyResult<PyFkResult> {
    let history = match history {
        None => py.None(),
        Some(h) => {
            let n = h.len();
            let flat: Vec<f64> = h.iter().flat_map(|q| q.iter().copied()).collect();
            PyArray1::from_vec(py, flat)
                .reshape([n, 6])?
                .into_any()
                .unbind()
        }
    };
    Ok(PyFkResult {
        q: PyArray1::from_slice(py, r.q.as_slice()).into_any().unbind(),
        rotation: matrix3_out(py, &r.rot).into_any().unbind(),
        iterations: r.iterations.into_pyobject(py)?.into_any().unbind(),
        residual: r.residual.into_pyobject(py)?.into_any().unbind(),
        converged: r
            .converged
            .into_pyobject(py)?
            .to_owned()
            .into_any()
            .unbind(),
        branch_ok: r
            .branch_ok
            .into_pyobject(py)?
            .to_owned()
            .into_any()
            .unbind(),
        history,
    })
}

fn batch_fk(
    py: Python<'_>,
    m: &Machine,
    ls: &[Vector6],
    guess: &Guess,
    opts: &FkOptions,
    threads: usize,
) -> PyResult<PyFkResult> {
    let mut results: Vec<Option<FkResult>> = ls.iter().map(|_| None).collect();
    py.detach(|| {
        // A warm start runs along each thread's rows, from home at its first.
        split_rows(&mut results, 1, threads, &|first, chunk| {
            let mut warm = match guess {
                Guess::WarmStart(g) => *g,
                _ => Vector6::zeros(),
            };
            for (j, slot) in chunk.iter_mut().enumerate() {
                let i = first + j;
                let g = match guess {
                    Guess::WarmStart(_) => warm,
                    Guess::Same(g) => *g,
                    Guess::Each(v) => v[i],
                };
                let r = fk_observed(m, &ls[i], &g, opts, |_, _, _| {}).map_err(|e| (i, e))?;
                if r.converged {
                    warm = r.q;
                }
                *slot = Some(r);
            }
            Ok(())
        })
    })
    .map_err(|(i, e)| to_pyerr(py, e, Some(i)))?;
    let results: Vec<FkResult> = results.into_iter().flatten().collect();
    let n = results.len();
    let q: Vec<f64> = results.iter().flat_map(|r| r.q.iter().copied()).collect();
    let iterations: Vec<i64> = results
        .iter()
        .map(|r| i64::try_from(r.iterations).unwrap_or(i64::MAX))
        .collect();
    let residual: Vec<f64> = results.iter().map(|r| r.residual).collect();
    let converged: Vec<bool> = results.iter().map(|r| r.converged).collect();
    let branch_ok: Vec<bool> = results.iter().map(|r| r.branch_ok).collect();
    let rots: Vec<Matrix3> = results.iter().map(|r| r.rot).collect();
    Ok(PyFkResult {
        q: PyArray1::from_vec(py, q)
            .reshape([n, 6])?
            .into_any()
            .unbind(),
        rotation: matrices3_out(py, &rots)?.unbind(),
        iterations: PyArray1::from_vec(py, iterations).into_any().unbind(),
        residual: PyArray1::from_vec(py, residual).into_any().unbind(),
        converged: PyArray1::from_vec(py, converged).into_any().unbind(),
        branch_ok: PyArray1::from_vec(py, branch_ok).into_any().unbind(),
        history: py.None(),
    })
}

state_method! {
    /// The time derivative d(J⁻¹)/dt at pose q moving with Euler rates qd (eqs. 24–26).
    ///
    /// q, qd: shape (6,) → (6, 6), or both (N, 6) → (N, 6, 6). qd in m/s and rad/s.
    jacobian_inv_dot(q, qd) => jacobian_inv_dot_at
}

state_method! {
    /// Strut extension rates l̇ = J⁻¹ q̇ (eqs. 10–11, 15), m/s.
    ///
    /// q, qd: shape (6,) → (6,), or both (N, 6) → (N, 6). qd = (Ẋ, Ẏ, Ż, ȧ1, ȧ2, ȧ3) in m/s
    /// and rad/s (Euler-angle rates, not the angular velocity).
    strut_velocities(q, qd) => strut_velocities
}

state_method! {
    /// Strut accelerations l̈ (m/s²) from the platform point accelerations (eqs. 17–22);
    /// equal to J⁻¹ q̈ + d(J⁻¹)/dt q̇ (eq. 23).
    ///
    /// q, qd, qdd: shape (6,) → (6,), or all (N, 6) → (N, 6). qdd in m/s² and rad/s².
    strut_accelerations(q, qd, qdd) => strut_accelerations
}

#[pymethods]
impl PyMachine {
    /// Inverse kinematics: strut lengths l (m) at pose q (eqs. 3, 6–8).
    ///
    /// q = (X, Y, Z, a1, a2, a3) (m, rad; the angles in the machine's `orientation`, z-x-z
    /// by default, eqs. 1, 3), shape (6,), or a batch of shape (N, 6) giving (N, 6). With `check_limits` (default) a length
    /// outside the stroke raises `StrutOutOfRangeError`; a strut of (near) zero length
    /// raises `DegenerateStrutError`; NaN/inf in q raises `HexapodError` naming the index.
    #[pyo3(signature = (q, check_limits = true, *, threads = 1))]
    fn ik<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        check_limits: bool,
        threads: i64,
    ) -> PyResult<Bound<'py, PyAny>> {
        let m = &self.inner;
        let threads = thread_count(py, threads)?;
        if check_limits {
            apply(py, [(q, "q")], threads, |[q]| ik(m, q))
        } else {
            apply(py, [(q, "q")], threads, |[q]| lengths(m, q))
        }
    }

    /// The inverse Jacobian J⁻¹ = J1⁻¹ J2⁻¹ (eqs. 14–16), so that l̇ = J⁻¹ q̇ (eq. 15).
    ///
    /// q: shape (6,) → (6, 6), row i is strut i; or (N, 6) → (N, 6, 6). Columns are
    /// X, Y, Z (dimensionless) and the three angles (m/rad).
    #[pyo3(signature = (q, *, threads = 1))]
    fn jacobian_inv<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        threads: i64,
    ) -> PyResult<Bound<'py, PyAny>> {
        let m = &self.inner;
        apply(py, [(q, "q")], thread_count(py, threads)?, |[q]| {
            Ok(lengths_and_jacobian_inv(m, q)?.1)
        })
    }

    /// The derivatives of the strut lengths in the 42 kinematic parameters, exact: columns
    /// 0–17 the base joints (b_0 x, y, z, b_1 x, …, in W), 18–35 the platform joints (in P),
    /// 36–41 the struts' length offsets δ_i (a strut is δ_i longer than it reports, so
    /// ∂l_i/∂δ_i = −1). q: (6,) → (6, 42); (N, 6) → (N, 6, 42). The stroke is not checked.
    #[pyo3(signature = (q, *, threads = 1))]
    fn ik_parameter_jacobian<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        threads: i64,
    ) -> PyResult<Bound<'py, PyAny>> {
        let m = &self.inner;
        apply(py, [(q, "q")], thread_count(py, threads)?, |[q]| {
            ik_parameter_jacobian(m, q)
        })
    }

    /// The platform rotation W_R_P at pose q, shape (3, 3); a batch (N, 6) gives (N, 3, 3).
    /// Its columns are the platform axes in W. Equal to scipy's
    /// `Rotation.from_euler(m.orientation, q[3:6]).as_matrix()`.
    #[pyo3(signature = (q, *, threads = 1))]
    fn rotation<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        threads: i64,
    ) -> PyResult<Bound<'py, PyAny>> {
        let m = &self.inner;
        apply(py, [(q, "q")], thread_count(py, threads)?, |[q]| {
            rotation_at(m, q)
        })
    }

    /// The pose q (6,) of a platform at `position` (3,) (m, the tool point in W) with
    /// rotation matrix `rotation` (3, 3) (W_R_P), its angles in the machine's convention; a
    /// batch of positions (N, 3) and rotations (N, 3, 3) gives (N, 6).
    ///
    /// Of the two angle triples of a rotation, the one nearest to `reference` (a pose (6,),
    /// or (N, 6) for a batch; default `home`) is returned, each angle within pi of the
    /// reference's (reference angles beyond ±1e6 rad are refused). Within rounding of the
    /// convention's singular set the first angle of the intrinsic product is kept from
    /// `reference`; near it the split between the first and third angle is ill-conditioned
    /// and follows the matrix's last digits. `rotation(pose(p, R))` equals R to rounding
    /// everywhere for an orthonormal R; a matrix up to 1e-6 from orthonormal is accepted and
    /// reproduced to that tolerance. A matrix that is not a rotation (|RᵀR − I| > 1e-6, or
    /// det R < 0) raises `HexapodError` naming `rotation`.
    #[pyo3(signature = (position, rotation, reference = None))]
    fn pose<'py>(
        &self,
        py: Python<'py>,
        position: &Bound<'py, PyAny>,
        rotation: &Bound<'py, PyAny>,
        reference: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let m = &self.inner;
        let p = rows::<3>(position, "position")?;
        let r = rotations(rotation, "rotation")?;
        let reference = reference.map(|g| rows::<6>(g, "reference")).transpose()?;
        let home = *m.home();
        match (p, r) {
            (Rows::One(p), Rows::One(r)) => {
                let reference = match reference {
                    None => home,
                    Some(Rows::One(g)) => Vector6::from(g),
                    Some(Rows::Many(v)) => {
                        return Err(invalid_argument(
                            py,
                            "reference",
                            format!(
                                "expected shape (6,) to match position, got ({}, 6)",
                                v.len()
                            ),
                        ))
                    }
                };
                pose_from_rotation(m, &Vector3::from(p), &matrix3_from_rows(&r), &reference)
                    .py_err(py)?
                    .single(py)
            }
            (Rows::Many(p), Rows::Many(r)) if p.len() == r.len() => {
                let n = p.len();
                let refs: Vec<Vector6> = match reference {
                    None => vec![home; n],
                    Some(Rows::One(g)) => vec![Vector6::from(g); n],
                    Some(Rows::Many(v)) if v.len() == n => {
                        v.into_iter().map(Vector6::from).collect()
                    }
                    Some(Rows::Many(v)) => {
                        return Err(invalid_argument(
                            py,
                            "reference",
                            format!(
                                "expected shape (6,) or ({n}, 6) to match position, got ({}, 6)",
                                v.len()
                            ),
                        ))
                    }
                };
                let out = py
                    .detach(|| {
                        (0..n)
                            .map(|i| {
                                pose_from_rotation(
                                    m,
                                    &Vector3::from(p[i]),
                                    &matrix3_from_rows(&r[i]),
                                    &refs[i],
                                )
                                .map_err(|e| (i, e))
                            })
                            .collect::<Result<Vec<_>, _>>()
                    })
                    .map_err(|(i, e)| to_pyerr(py, e, Some(i)))?;
                Vector6::batch(out, py)
            }
            (p, r) => Err(shape_mismatch(
                py,
                "rotation",
                &shape_of(r.batch_len(), "3, 3"),
                "position",
                &shape_of(p.batch_len(), "3,"),
            )),
        }
    }

    /// How far pose q is from the two kinds of singularity (section 4.2).
    ///
    /// Returns a `SingularityReport`: `det_j1inv` (det J1⁻¹, m³), `cond_j1inv` (2-norm
    /// condition number of J1⁻¹, inf when singular), `formulation_margin` (|det T|, the
    /// distance from the angle convention's singular set: |sin a2| for proper Euler sequences
    /// such as z-x-z, |cos a2| for Tait–Bryan ones such as x-y-z), `det_jinv` (det J⁻¹ =
    /// det J1⁻¹ · det T), `near_configuration_singularity` (cond_j1inv > 1e8) and
    /// `near_formulation_singularity` (formulation_margin < 1e-6). For q of shape (N, 6) every
    /// attribute is an array of shape (N,).
    #[pyo3(signature = (q, *, threads = 1))]
    fn singularity<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        threads: i64,
    ) -> PyResult<Bound<'py, PyAny>> {
        let m = &self.inner;
        apply(py, [(q, "q")], thread_count(py, threads)?, |[q]| {
            singularity(m, q)
        })
    }

    /// Forward kinematics: the pose q whose strut lengths are l (m), shape (6,) or a batch
    /// (N, 6).
    ///
    /// `method="newton"` (default) iterates on the platform pose itself: Newton on the
    /// residual l(x, R) − l with the mechanism Jacobian J1⁻¹ (eq. 14), the rotation updated
    /// by the exponential map; the angles of the machine's convention are read off R only for
    /// the answer (the branch nearest the guess's angles). It therefore converges at and
    /// through the convention's singular set (there the returned angles are one valid
    /// choice and `FkResult.rotation` is exact). Guess angles beyond ±1e6 rad are refused. `"damped"` is the same with each step limited to
    /// `max_step` (m or rad, largest component) and halved until the residual decreases: it
    /// converges from farther guesses. `"euler"` is the paper's Newton–Raphson on the Euler
    /// angles (eqs. 27–29, ∂F/∂q = J⁻¹), which reproduces Table III iterate by iterate and
    /// raises `SingularError` on the convention's singular set.
    ///
    /// The stopping test is the residual ‖l(q_k) − l‖₂ < `tol` (m), checked at every iterate
    /// including the guess, so `iterations` counts the updates (Table III: 3). With
    /// `check_limits` (default) l outside the stroke raises `StrutOutOfRangeError`.
    ///
    /// `guess` (shape (6,), or (N, 6) for a batch): the starting pose. When None, a single
    /// call starts from `home`; a batch starts its first row from `home` and every later row
    /// from the solution of the last row that converged (a warm start along a trajectory). A
    /// guess of shape (6,) is used for every row of a batch.
    ///
    /// Six lengths fit several poses (assembly modes): the one Newton finds depends on the
    /// guess, and from a poor one it can be the platform mirrored through the base.
    /// `FkResult.branch_ok` says whether the answer is in home's assembly mode (the platform
    /// on home's side of the base's plane, det J1⁻¹ of home's sign). With `branch="home"`
    /// (default) an answer in another mode has `converged` False; `branch="any"` accepts it.
    ///
    /// Returns `FkResult(q, rotation, iterations, residual, converged, branch_ok, history)`.
    /// Not converging within `max_iter` (1 to 10 000) is not an error: `converged` is False. A singular
    /// Jacobian at an iterate raises `SingularError`. `history=True` (single calls only)
    /// records the iterates.
    #[pyo3(signature = (
        l,
        guess = None,
        tol = 1e-10,
        max_iter = 50,
        method = "newton",
        max_step = 0.5,
        history = false,
        check_limits = true,
        branch = "home",
        *,
        threads = 1
    ))]
    fn fk(
        &self,
        py: Python<'_>,
        l: &Bound<'_, PyAny>,
        guess: Option<&Bound<'_, PyAny>>,
        tol: f64,
        max_iter: i64,
        method: &str,
        max_step: f64,
        history: bool,
        check_limits: bool,
        branch: &str,
        threads: i64,
    ) -> PyResult<PyFkResult> {
        let m = &self.inner;
        let threads = thread_count(py, threads)?;
        let opts = fk_options(py, tol, max_iter, method, max_step, check_limits, branch)?;
        let guess = match guess {
            None => None,
            Some(g) => Some(rows::<6>(g, "guess")?),
        };
        match rows::<6>(l, "l")? {
            Rows::One(l) => {
                let g = match guess {
                    None => *m.home(),
                    Some(Rows::One(g)) => Vector6::from(g),
                    Some(Rows::Many(v)) => {
                        return Err(invalid_argument(
                            py,
                            "guess",
                            format!("expected shape (6,) to match l, got ({}, 6)", v.len()),
                        ))
                    }
                };
                let mut iterates = Vec::new();
                let r = fk_observed(m, &Vector6::from(l), &g, &opts, |_, q, _| {
                    if history {
                        iterates.push(*q);
                    }
                })
                .py_err(py)?;
                single_result(py, &r, history.then_some(iterates))
            }
            Rows::Many(ls) => {
                if history {
                    return Err(invalid_argument(
                        py,
                        "history",
                        "is only available for a single l of shape (6,)".to_owned(),
                    ));
                }
                let n = ls.len();
                let guess = match guess {
                    None => Guess::WarmStart(*m.home()),
                    Some(Rows::One(g)) => Guess::Same(Vector6::from(g)),
                    Some(Rows::Many(v)) if v.len() == n => {
                        Guess::Each(v.into_iter().map(Vector6::from).collect())
                    }
                    Some(Rows::Many(v)) => {
                        return Err(invalid_argument(
                            py,
                            "guess",
                            format!(
                                "expected shape (6,) or ({n}, 6) to match l, got ({}, 6)",
                                v.len()
                            ),
                        ))
                    }
                };
                let ls: Vec<Vector6> = ls.into_iter().map(Vector6::from).collect();
                batch_fk(py, m, &ls, &guess, &opts, threads)
            }
        }
    }
}
