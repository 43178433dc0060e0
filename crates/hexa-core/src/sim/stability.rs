//! The longest step classical RK4 can take on the coupled system (eqs. 86–96) at a state:
//! the system linearised there, its eigenvalues, and where each one's ray leaves RK4's
//! region of absolute stability.
//!
//! The fastest mode is the drives' own: the armature current coupled to the strut through
//! the back-EMF (`L di/dt = v − R i − K_b θ̇_m`, `τ_m = K_t i`), a complex pair on most
//! machines rather than the electrical pole `−R/L` alone. A bound from `L/R` alone is wrong
//! both ways (the default machine's limit is about 1.1 × 2.785 L/R; a stronger motor's can
//! be a third of it), so the modes are computed, not estimated. Friction is left out: its
//! slip band makes the torque steep only within 1e-3 rad/s of zero slip, where it saturates,
//! and a linearisation there would refuse steps that run well.
// On the per-call paths (what a servo loop calls every cycle) nothing may panic.
#![cfg_attr(
    not(test),
    deny(
        clippy::unwrap_used,
        clippy::expect_used,
        clippy::panic,
        clippy::indexing_slicing
    )
)]

use nalgebra::{Complex, SMatrix, SVector, Schur};
#[cfg(not(feature = "std"))]
use num_traits::Float as _;

use crate::drives::coupled::{state_derivative, State};
use crate::drives::linearize::linearize_for;
use crate::dynamics::joints::JointModel;
use crate::error::{HexaError, Result};
use crate::math::types::Vector6;
use crate::model::machine::Machine;

/// The longest stable step at a state and the mode that sets it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepLimit {
    /// The longest RK4 step, s, for which every mode of the linearised system that the step
    /// can destabilise stays inside RK4's region of absolute stability.
    pub dt_max: f64,
    /// The eigenvalue (1/s) of the mode that sets it: `(re, im)`.
    pub eigenvalue: (f64, f64),
}

/// Modes with `−NEUTRAL |λ| ≤ Re λ ≤ GROWING |λ|` are taken as on the imaginary axis: an
/// undamped oscillation, which a moving state's linearisation tilts slightly either way.
const NEUTRAL: f64 = 1e-6;

/// Modes with `Re λ > GROWING |λ|` grow of themselves (not by the step) and are passed over.
const GROWING: f64 = 1e-2;

/// The cap on the Schur decomposition's sweeps (30 per eigenvalue, LAPACK's choice).
const SCHUR_MAX_SWEEPS: usize = 30 * 18;

// nalgebra reads a cap of 0 as none.
const _: () = assert!(SCHUR_MAX_SWEEPS > 0);

/// The eigenvalues of the linearised system `a`. nalgebra's Schur iteration has no
/// exceptional shifts and, uncapped, can cycle on a matrix such as a permutation; the cap
/// turns that into [`HexaError::NotConverged`].
fn eigenvalues(a: SMatrix<f64, 18, 18>) -> Result<SVector<Complex<f64>, 18>> {
    let schur =
        Schur::try_new(a, f64::EPSILON, SCHUR_MAX_SWEEPS).ok_or(HexaError::NotConverged {
            what: "the eigenvalues of the linearised system (Schur decomposition)",
            iterations: SCHUR_MAX_SWEEPS,
            residual: f64::NAN,
        })?;
    Ok(schur.complex_eigenvalues())
}

/// RK4's amplification `1 + z + z²/2 + z³/6 + z⁴/24` of a mode `z = λ dt`.
fn amplification(z: Complex<f64>) -> f64 {
    let one = Complex::new(1.0, 0.0);
    modulus(one + z * (one + z * (one / 2.0 + z * (one / 6.0 + z / 24.0))))
}

/// `|z|`, as `Complex::norm` computes it with std (`hypot`); `norm` itself needs std.
fn modulus(z: Complex<f64>) -> f64 {
    z.re.hypot(z.im)
}

/// Where the ray `τ λ` (τ > 0) first leaves RK4's stability region, as `τ`: steps of 1 % of
/// the region's size, then 60 halvings; `None` if it does not leave it within |z| ≤ 4.
fn exit_along(lambda: Complex<f64>) -> Option<f64> {
    let size = modulus(lambda);
    let step = 0.01 / size;
    let mut inside = 0.0;
    for k in 1..=400 {
        let tau = k as f64 * step;
        if amplification(lambda * tau) > 1.0 {
            let (mut lo, mut hi) = (inside, tau);
            for _ in 0..60 {
                let mid = 0.5 * (lo + hi);
                if amplification(lambda * mid) > 1.0 {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            return Some(lo);
        }
        inside = tau;
    }
    None
}

/// The longest RK4 step at state `x` under voltages `v`: the frictionless coupled system
/// linearised at `(x, v)` (exactly, [`crate::drives::linearize`]; by central differences at
/// a configuration singularity, where the exact derivatives' eq. 68 is singular), its
/// eigenvalues, and the smallest step at
/// which a mode's `λ dt` leaves RK4's stability region. A mode on the imaginary axis (from
/// −1e-6 |λ| to 1e-2 |λ|: an undamped oscillation, tilted slightly either way at a moving
/// state) leaves it at `|λ dt| = 2√2`; a mode growing faster (`Re λ > 1e-2 |λ|`) is the
/// system's own, not the step's, and is passed over, as are the platform's modes at zero
/// (it has no springs). `dt_max` is infinite if no mode limits it.
/// Needs mass properties and `[actuator]`. One linearisation and an 18 × 18 eigenvalue
/// problem (a Schur decomposition capped at 30 sweeps per eigenvalue, or
/// [`HexaError::NotConverged`]), on the stack.
pub fn step_limit(m: &Machine, x: &State, v: &Vector6) -> Result<StepLimit> {
    let a = match linearize_for(m, x, v, JointModel::Frictionless, "step_limit") {
        Ok(lin) => lin.a,
        // The exact derivatives solve eq. 68 with J1⁻ᵀ, which the frictionless coupled
        // system itself never needs: at a configuration singularity, central differences.
        Err(HexaError::Singular { what, .. }) if what.starts_with("J1") => by_differences(m, x, v)?,
        Err(e) => return Err(e),
    };
    step_limit_of(a)
}

/// `A` of the frictionless coupled system at `(x, v)` by central differences of the state
/// derivative (36 of them), steps `1e-6 max(|x_j|, 1)`.
fn by_differences(m: &Machine, x: &State, v: &Vector6) -> Result<SMatrix<f64, 18, 18>> {
    let mut a = SMatrix::<f64, 18, 18>::zeros();
    for (j, (mut column, &xj)) in a.column_iter_mut().zip(x.as_slice()).enumerate() {
        let h = 1e-6 * xj.abs().max(1.0);
        let (mut up, mut down) = (*x, *x);
        let entries = up.as_mut_slice().iter_mut().zip(down.as_mut_slice());
        for (i, (u, d)) in entries.enumerate() {
            if i == j {
                *u += h;
                *d -= h;
            }
        }
        let d = (state_derivative(m, &up, v, JointModel::Frictionless)?
            - state_derivative(m, &down, v, JointModel::Frictionless)?)
            / (2.0 * h);
        column.copy_from(&d);
    }
    Ok(a)
}

/// [`step_limit`] of the linearised system `a`.
fn step_limit_of(a: SMatrix<f64, 18, 18>) -> Result<StepLimit> {
    let mut best = StepLimit {
        dt_max: f64::INFINITY,
        eigenvalue: (0.0, 0.0),
    };
    for lambda in eigenvalues(a)?.iter() {
        let size = modulus(*lambda);
        if !(size > 0.0) || lambda.re > GROWING * size {
            continue; // the platform's zero modes, or a mode growing of itself
        }
        let exit = if lambda.re >= -NEUTRAL * size {
            Some(8f64.sqrt() / size) // on the imaginary axis
        } else {
            exit_along(*lambda)
        };
        if let Some(tau) = exit {
            if tau < best.dt_max {
                best = StepLimit {
                    dt_max: tau,
                    eigenvalue: (lambda.re, lambda.im),
                };
            }
        }
    }
    Ok(best)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::drives::coupled::join;
    use crate::math::types::Pose6;

    /// The step limit as it was computed before the exact linearisation: `A` by central
    /// differences of the state derivative.
    fn step_limit_by_differences(m: &Machine, x: &State, v: &Vector6) -> StepLimit {
        step_limit_of(by_differences(m, x, v).unwrap()).unwrap()
    }

    /// At a configuration singularity (`det J1⁻¹ = 0`, found by bisection on the platform's
    /// turn about its normal) the exact derivatives' eq. 68 is singular; the step limit
    /// falls back to differences, since the frictionless coupled system does not need it.
    #[test]
    fn at_a_configuration_singularity_the_step_limit_still_answers() {
        use crate::kinematics::inverse::Pose;
        use crate::math::linalg::determinant6;
        let m = Machine::ingersoll(crate::JointCode::SS);
        let at = |psi: f64| Pose6::new(0.0, 0.3, 0.0, 0.0, -core::f64::consts::FRAC_PI_2, psi);
        let det = |psi: f64| determinant6(&Pose::new(&m, &at(psi)).unwrap().j1inv);
        let (mut lo, mut hi) = (0.0, 0.0);
        for k in 0..3600 {
            let (a, b) = (k as f64 * 1e-3, (k + 1) as f64 * 1e-3);
            if det(a).signum() != det(b).signum() {
                (lo, hi) = (a, b);
                break;
            }
        }
        assert!(hi > 0.0, "no sign change of det J1^-1");
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if det(mid).signum() == det(lo).signum() {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let x = join(&at(lo), &Vector6::zeros(), &Vector6::repeat(1.0));
        let v = Vector6::zeros();
        assert!(matches!(
            linearize_for(&m, &x, &v, JointModel::Frictionless, "t"),
            Err(HexaError::Singular { .. })
        ));
        let limit = step_limit(&m, &x, &v).unwrap();
        assert_eq!(limit, step_limit_by_differences(&m, &x, &v));
        assert!(limit.dt_max.is_finite() && limit.dt_max > 0.0);
    }

    #[test]
    fn the_exact_step_limit_is_the_differenced_one_to_1e_6() {
        for j in [
            crate::JointCode::SS,
            crate::JointCode::US,
            crate::JointCode::SU,
        ] {
            let m = Machine::ingersoll(j);
            let q = *m.home() + Vector6::new(0.02, -0.03, 0.01, 0.1, 0.05, -0.1);
            let x = join(
                &q,
                &Vector6::new(0.1, -0.05, 0.2, 0.3, -0.1, 0.2),
                &Vector6::repeat(1.5),
            );
            let v = Vector6::repeat(4.0);
            let (exact, old) = (
                step_limit(&m, &x, &v).unwrap(),
                step_limit_by_differences(&m, &x, &v),
            );
            let e = (exact.dt_max - old.dt_max).abs() / old.dt_max;
            assert!(
                e < 1e-6,
                "{}: {} against {} ({e:e})",
                j.as_str(),
                exact.dt_max,
                old.dt_max
            );
            let (l, k) = (exact.eigenvalue, old.eigenvalue);
            assert!((l.0 - k.0).abs() + (l.1 - k.1).abs() < 1e-6 * k.0.hypot(k.1));
        }
    }

    #[test]
    fn a_cycling_schur_iteration_is_capped() {
        // The cyclic permutation: nalgebra's unshifted-exception Schur iteration cycles on
        // it; with the cap it gives up instead of hanging.
        let mut p = SMatrix::<f64, 18, 18>::zeros();
        for i in 0..18 {
            p[((i + 1) % 18, i)] = 1.0;
        }
        assert!(Schur::try_new(p, f64::EPSILON, SCHUR_MAX_SWEEPS).is_none());
        // step_limit's eigenvalues: the error with the cap, not a hang.
        match eigenvalues(p) {
            Err(HexaError::NotConverged {
                iterations,
                residual,
                ..
            }) => assert!(iterations == SCHUR_MAX_SWEEPS && residual.is_nan()),
            other => panic!("{other:?}"),
        }
        // A matrix the iteration can take: its eigenvalues, 1 to 18.
        let d = SMatrix::<f64, 18, 18>::from_fn(|i, j| if i == j { (i + 1) as f64 } else { 0.0 });
        let mut got: Vec<f64> = eigenvalues(d).unwrap().iter().map(|l| l.re).collect();
        got.sort_by(f64::total_cmp);
        assert!(
            got.iter().enumerate().all(|(i, l)| *l == (i + 1) as f64),
            "{got:?}"
        );
    }

    #[test]
    fn the_region_meets_the_axes_where_rk4s_does() {
        // The real axis at 2.785293563405282, the imaginary axis at 2√2.
        let real = exit_along(Complex::new(-1.0, 0.0)).unwrap();
        assert!((real - 2.785_293_563_405_282).abs() < 1e-12, "{real}");
        let near_imaginary = exit_along(Complex::new(-1e-9, 1.0)).unwrap();
        assert!(
            (near_imaginary - 8f64.sqrt()).abs() < 1e-6,
            "{near_imaginary}"
        );
        // On every ray the exit is on the boundary, |R| = 1, and inside before it.
        for k in 1..40 {
            let angle = core::f64::consts::FRAC_PI_2 * (1.0 + k as f64 / 40.0);
            let lambda = Complex::new(angle.cos(), angle.sin()) * 37.0;
            let tau = exit_along(lambda).unwrap();
            assert!((amplification(lambda * tau) - 1.0).abs() < 1e-12);
            assert!((1..100).all(|j| amplification(lambda * (tau * j as f64 / 100.0)) < 1.0));
        }
    }
}
