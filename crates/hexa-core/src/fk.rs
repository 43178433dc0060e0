//! Forward kinematics by Newton–Raphson (section 5, eqs. 27–29), and a damped, step-limited
//! variant with a backtracking line search that converges from farther guesses.
//!
//! Both solve `F(q) = l(q) − l_given = 0` with `∂F/∂q = J⁻¹(q)` (eq. 28 → 29), by solving the
//! 6×6 system rather than forming `J = (J⁻¹)⁻¹`. The stopping test is on the residual
//! `‖l(q_k) − l_given‖₂ < tol`, checked at every iterate including the guess, so
//! `iterations` counts the Newton updates done (Table III: 3).

use crate::error::{check_finite, HexaError, Result};
use crate::kinematics::lengths_and_jacobian_inv;
use crate::linalg::Factored6;
use crate::machine::Machine;
use crate::types::{Lengths, Pose6, Vector6};

/// Which iteration to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FkMethod {
    /// Plain Newton–Raphson, eq. 29: full steps.
    #[default]
    Newton,
    /// Newton direction, each step limited to `max_step` (m for X, Y, Z; rad for the angles,
    /// by the largest component) and then halved until `‖F‖` decreases (Armijo, c = 1e-4).
    Damped,
}

/// Options of [`fk`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FkOptions {
    /// Residual tolerance on `‖l(q) − l_given‖₂`, m (> 0).
    pub tol: f64,
    /// Most Newton updates (≥ 1).
    pub max_iter: usize,
    /// Iteration to run.
    pub method: FkMethod,
    /// Largest step component for [`FkMethod::Damped`] (m or rad). The default 0.5 keeps
    /// Newton's iteration count near the root and the damped basin far from it (see
    /// `examples/fk_basin.rs` and BENCHMARKS.md).
    pub max_step: f64,
    /// Whether to check `l_given` against the stroke limits first.
    pub check_stroke: bool,
}

impl Default for FkOptions {
    fn default() -> Self {
        Self {
            tol: 1e-10,
            max_iter: 50,
            method: FkMethod::Newton,
            max_step: 0.5,
            check_stroke: true,
        }
    }
}

/// Outcome of [`fk`]. A run that reaches `max_iter` is returned with `converged == false`
/// and its last iterate and residual: the caller decides what to do with it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FkResult {
    /// Last iterate.
    pub q: Pose6,
    /// Newton updates done.
    pub iterations: usize,
    /// `‖l(q) − l_given‖₂` at `q`, m.
    pub residual: f64,
    /// `residual < tol`.
    pub converged: bool,
}

/// Most halvings of a damped step before giving up on the line search (step 2⁻³⁰ of the full).
const MAX_HALVINGS: usize = 30;

/// Forward kinematics from `guess` (see the module doc).
///
/// Errors: non-finite inputs, `l_given` outside the stroke (when checked), invalid options,
/// [`HexaError::Singular`] when `J⁻¹` at an iterate is singular, [`HexaError::DegenerateStrut`]
/// when an iterate collapses a strut, [`HexaError::NonFiniteResult`] when an iterate
/// overflows.
///
/// # Example
/// ```
/// use hexa_core::{fk::{fk, FkOptions}, kinematics::ik, Machine, JointCode, Vector6};
/// let m = Machine::ingersoll(JointCode::SS);
/// let l = ik(&m, &Vector6::new(0.2, 0.3, -0.4, 0.1, -1.4, 0.1)).unwrap();
/// let guess = Vector6::new(0.25, 0.25, -0.45, 0.07, -1.7, 0.07);
/// let r = fk(&m, &l, &guess, &FkOptions { tol: 1e-6, ..Default::default() }).unwrap();
/// assert!(r.converged && r.iterations == 3); // Table III
/// ```
pub fn fk(m: &Machine, l_given: &Lengths, guess: &Pose6, opts: &FkOptions) -> Result<FkResult> {
    fk_observed(m, l_given, guess, opts, |_, _, _| {})
}

/// [`fk`], calling `observe(k, q_k, residual_k)` at every iterate, the guess (k = 0) included:
/// the iterate history without allocation.
pub fn fk_observed(
    m: &Machine,
    l_given: &Lengths,
    guess: &Pose6,
    opts: &FkOptions,
    mut observe: impl FnMut(usize, &Pose6, f64),
) -> Result<FkResult> {
    check_finite("l", l_given)?;
    check_finite("guess", guess)?;
    if !(opts.tol > 0.0 && opts.tol.is_finite()) {
        return Err(HexaError::InvalidArgument {
            argument: "tol",
            message: format!("must be a positive finite number, got {}", opts.tol),
        });
    }
    if opts.max_iter == 0 {
        return Err(HexaError::InvalidArgument {
            argument: "max_iter",
            message: "must be at least 1".to_owned(),
        });
    }
    if !(opts.max_step > 0.0 && opts.max_step.is_finite()) {
        return Err(HexaError::InvalidArgument {
            argument: "max_step",
            message: format!("must be a positive finite number, got {}", opts.max_step),
        });
    }
    if opts.check_stroke {
        m.check_stroke(l_given)?;
    }
    let mut q = *guess;
    let (l0, mut jinv) = lengths_and_jacobian_inv(m, &q)?;
    let mut r = l0 - l_given;
    let mut res = r.norm();
    let mut k = 0;
    observe(0, &q, res);
    while res >= opts.tol && k < opts.max_iter {
        let lu = Factored6::new(&jinv, "inverse Jacobian J^-1")?;
        let step: Vector6 = lu.solve(&r);
        if !step.iter().all(|x| x.is_finite()) {
            return Err(HexaError::Singular {
                what: "inverse Jacobian J^-1",
                measure: lu.pivot_ratio(),
                threshold: crate::linalg::PIVOT_RATIO_MIN,
            });
        }
        match opts.method {
            FkMethod::Newton => {
                q -= step;
                let (l, j) = lengths_and_jacobian_inv(m, &q)?;
                jinv = j;
                r = l - l_given;
                res = r.norm();
            }
            FkMethod::Damped => {
                let biggest = step.amax();
                let mut t = if biggest > opts.max_step {
                    opts.max_step / biggest
                } else {
                    1.0
                };
                let mut accepted = false;
                for _ in 0..MAX_HALVINGS {
                    let trial = q - step * t;
                    // A trial that collapses a strut is just a step too far: shorten it.
                    if let Ok((lt, jt)) = lengths_and_jacobian_inv(m, &trial) {
                        let rt = lt - l_given;
                        let rest = rt.norm();
                        // Armijo on ½‖F‖²: the Newton direction decreases it at rate ‖F‖².
                        if rest * rest <= (1.0 - 2e-4 * t) * res * res {
                            q = trial;
                            jinv = jt;
                            r = rt;
                            res = rest;
                            accepted = true;
                            break;
                        }
                    }
                    t *= 0.5;
                }
                if !accepted {
                    // A local minimum of ‖F‖ that is not a root: no step decreases it, so
                    // no update is made (nor counted).
                    return Ok(FkResult {
                        q,
                        iterations: k,
                        residual: res,
                        converged: false,
                    });
                }
            }
        }
        k += 1;
        observe(k, &q, res);
    }
    Ok(FkResult {
        q,
        iterations: k,
        residual: res,
        converged: res < opts.tol,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::ik;
    use crate::machine::JointCode;

    const EQ30: [f64; 6] = [0.2, 0.3, -0.4, 0.1, -1.4, 0.1];
    const Q0: [f64; 6] = [0.25, 0.25, -0.45, 0.07, -1.7, 0.07];
    const TABLE3: [[f64; 6]; 3] = [
        [
            0.1933094, 0.3077386, -0.4089530, 0.1126940, -1.404225, 0.1023974,
        ],
        [
            0.2000163, 0.2999979, -0.4000039, 0.0999466, -1.400029, 0.0999672,
        ],
        [
            0.2000000, 0.3000000, -0.4000000, 0.1000000, -1.400000, 0.1000000,
        ],
    ];

    #[test]
    fn table_iii_is_reproduced() {
        let m = Machine::ingersoll(JointCode::SS);
        let l = ik(&m, &Vector6::from(EQ30)).unwrap();
        let mut hist = [Vector6::zeros(); 8];
        let opts = FkOptions {
            tol: 1e-6,
            ..Default::default()
        };
        let r = fk_observed(&m, &l, &Vector6::from(Q0), &opts, |k, q, _| hist[k] = *q).unwrap();
        assert!(r.converged);
        assert_eq!(r.iterations, 3);
        let tol = [2e-6, 2e-7, 1e-7];
        for k in 0..3 {
            let err = (hist[k + 1] - Vector6::from(TABLE3[k])).amax();
            assert!(err < tol[k], "iterate {}: error {err:e}", k + 1);
        }
    }

    #[test]
    fn step_size_test_would_stop_after_four() {
        // SPEC §3: a stopping test on the step size instead of the residual needs a 4th update.
        let m = Machine::ingersoll(JointCode::SS);
        let l = ik(&m, &Vector6::from(EQ30)).unwrap();
        let mut hist = [Vector6::zeros(); 8];
        let opts = FkOptions {
            tol: 1e-14,
            max_iter: 5,
            ..Default::default()
        };
        let _ = fk_observed(&m, &l, &Vector6::from(Q0), &opts, |k, q, _| hist[k] = *q).unwrap();
        let first_small = (1..6)
            .find(|&k| (hist[k] - hist[k - 1]).norm() < 1e-6)
            .unwrap();
        assert_eq!(first_small, 4);
    }

    #[test]
    fn non_convergence_is_reported_with_the_residual() {
        let m = Machine::ingersoll(JointCode::SS);
        let l = ik(&m, &Vector6::from(EQ30)).unwrap();
        let opts = FkOptions {
            max_iter: 1,
            ..Default::default()
        };
        let r = fk(&m, &l, &Vector6::from(Q0), &opts).unwrap();
        assert!(!r.converged && r.iterations == 1 && r.residual > 1e-4);
    }

    /// Fraction of guesses at distance `d` (random directions, fixed seed) from which `method`
    /// converges to the true pose.
    fn basin(method: FkMethod, d: f64, trials: usize) -> f64 {
        let m = Machine::ingersoll(JointCode::SS);
        let home = Vector6::new(0.0, 0.3, 0.0, 0.0, -core::f64::consts::FRAC_PI_2, 0.0);
        let mut state = 0x2545_F491_4F6C_DD1Du64;
        let mut uniform = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        let mut ok = 0;
        for _ in 0..trials {
            let q = home + Vector6::from_fn(|_, _| 0.2 * uniform());
            let guess = q + Vector6::from_fn(|_, _| uniform()).normalize() * d;
            let l = ik(&m, &q).unwrap();
            let opts = FkOptions {
                method,
                ..Default::default()
            };
            if let Ok(r) = fk(&m, &l, &guess, &opts) {
                ok += usize::from(r.converged && (r.q - q).amax() < 1e-8);
            }
        }
        ok as f64 / trials as f64
    }

    #[test]
    fn damped_newton_has_the_larger_basin() {
        assert_eq!(basin(FkMethod::Newton, 0.3, 100), 1.0);
        assert_eq!(basin(FkMethod::Damped, 0.3, 100), 1.0);
        let (newton, damped) = (
            basin(FkMethod::Newton, 1.5, 300),
            basin(FkMethod::Damped, 1.5, 300),
        );
        assert!(
            damped > 0.85 && newton < 0.7,
            "newton {newton}, damped {damped}"
        );
    }

    #[test]
    fn bad_inputs_are_errors() {
        let m = Machine::ingersoll(JointCode::SS);
        let mut l = ik(&m, &Vector6::from(EQ30)).unwrap();
        let g = Vector6::from(Q0);
        let bad = FkOptions {
            tol: 0.0,
            ..Default::default()
        };
        assert!(matches!(
            fk(&m, &l, &g, &bad),
            Err(HexaError::InvalidArgument {
                argument: "tol",
                ..
            })
        ));
        l[3] = 5.0;
        assert!(matches!(
            fk(&m, &l, &g, &FkOptions::default()),
            Err(HexaError::StrutOutOfRange { strut: 3, .. })
        ));
        // A guess on the formulation singularity (theta = 0) makes J^-1 singular.
        let l = ik(&m, &Vector6::from(EQ30)).unwrap();
        let sing = Vector6::new(0.2, 0.3, -0.4, 0.1, 0.0, 0.1);
        assert!(matches!(
            fk(&m, &l, &sing, &FkOptions::default()),
            Err(HexaError::Singular { .. })
        ));
    }
}
