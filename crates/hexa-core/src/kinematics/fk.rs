//! Forward kinematics: the pose whose strut lengths are given.
//!
//! The default iteration works on the platform pose itself, not on its Euler angles: Newton
//! on the residual `F = l(x, R) − l_given` with the mechanism Jacobian `J1⁻¹` (eq. 14), which
//! maps the platform twist `(ẋ, ω)` to `l̇`, the rotation updated multiplicatively by the
//! exponential map, `R ← exp(−[δω]×) R`. The angles of the machine's convention are read off
//! `R` only for the answer, so the iteration neither knows nor cares where that convention is
//! singular (the horizontal platform of a Z-up machine described in z-x-z, say). A damped
//! variant limits each step and backtracks (Armijo). The paper's own Newton–Raphson on the
//! Euler angles (eqs. 27–29, `∂F/∂q = J⁻¹`) is kept as [`FkMethod::Euler`]: it reproduces
//! Table III iterate by iterate, and fails where `T` is singular.
//!
//! Every method solves the 6×6 system rather than forming an inverse. The stopping test is on
//! the residual `‖l − l_given‖₂ < tol`, checked at every iterate including the guess, so
//! `iterations` counts the updates done (Table III: 3).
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

use crate::error::{check_finite, check_positive, HexaError, Result};
use crate::kinematics::inverse::{angles_of, lengths_and_j1inv_at, lengths_and_jacobian_inv};
use crate::math::linalg::Factored6;
use crate::math::types::{Lengths, Matrix3, Matrix6, Pose6, Vector3, Vector6};
use crate::model::machine::Machine;
use alloc::format;

/// Which iteration to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FkMethod {
    /// Newton on the platform pose (position and rotation matrix) with `J1⁻¹`: full steps.
    #[default]
    Newton,
    /// The same Newton direction, each step limited to `max_step` (m for the position, rad
    /// for the rotation vector, by the largest component) and then halved until `‖F‖`
    /// decreases (Armijo, c = 1e-4).
    Damped,
    /// The paper's Newton–Raphson on the Euler angles (eqs. 27–29), `∂F/∂q = J⁻¹`: full steps
    /// in `q`. Fails with [`HexaError::Singular`] on the convention's singular set.
    Euler,
}

/// Which assembly mode an answer of [`fk`] may be in. Six strut lengths fit up to 40
/// platform poses; Newton's method finds the one its guess leads to, which from a poor guess
/// can be the platform mirrored through the base (below the floor of a Z-up machine).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Branch {
    /// Home's assembly mode only ([`AssemblyMode::is_home`]): an answer in another is
    /// returned with `converged == false` (and `branch_ok == false`).
    #[default]
    Home,
    /// Any pose whose strut lengths match.
    Any,
}

/// Where a platform pose lies among the assembly modes, as far as forward kinematics tells
/// them apart: the side of the base it is on, and the sign of `det J1⁻¹` (which changes
/// across a configuration singularity and under mirroring through the base).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AssemblyMode {
    /// The platform joints' centroid above the base joints' best-fit plane, m, measured
    /// along its normal on home's side (positive on home's side; 0 when the machine's home
    /// lies in that plane, where no side is judged).
    pub side: f64,
    /// The sign of `det J1⁻¹` (eq. 14): ±1, or 0 on a configuration singularity.
    pub det_sign: f64,
}

impl AssemblyMode {
    /// The mode of the platform at position `x` (m) and rotation `rot` (`W_R_P`), whose
    /// mechanism Jacobian is `j1inv`.
    pub fn at(m: &Machine, x: &Vector3, rot: &Matrix3, j1inv: &Matrix6) -> Self {
        Self::with_sign(
            m,
            x,
            rot,
            crate::math::linalg::sign(crate::math::linalg::determinant6(j1inv)),
        )
    }

    /// The mode at `(x, rot)` given the sign of `det J1⁻¹` there.
    fn with_sign(m: &Machine, x: &Vector3, rot: &Matrix3, det_sign: f64) -> Self {
        let h = &m.home_mode;
        let centroid = x + rot * h.platform_centroid;
        AssemblyMode {
            side: h.base_normal.dot(&(centroid - h.base_centroid)),
            det_sign,
        }
    }

    /// Whether this is home's assembly mode: on home's side of the base (when the machine
    /// has one) and with `det J1⁻¹` of home's sign.
    pub fn is_home(&self, m: &Machine) -> bool {
        let h = &m.home_mode;
        let side_ok = h.base_normal == Vector3::zeros() || self.side > 0.0;
        side_ok && self.det_sign != 0.0 && self.det_sign == h.det_sign
    }
}

/// Options of [`fk`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FkOptions {
    /// Residual tolerance on `‖l(q) − l_given‖₂`, m (> 0).
    pub tol: f64,
    /// Most updates (≥ 1).
    pub max_iter: usize,
    /// Iteration to run.
    pub method: FkMethod,
    /// Largest step component for [`FkMethod::Damped`] (m or rad). The default 0.5 keeps
    /// Newton's iteration count near the root and the damped basin far from it (see
    /// `examples/fk_basin.rs` and BENCHMARKS.md).
    pub max_step: f64,
    /// Whether to check `l_given` against the stroke limits first.
    pub check_stroke: bool,
    /// Which assembly modes count as an answer (default: home's).
    pub branch: Branch,
}

impl Default for FkOptions {
    fn default() -> Self {
        Self {
            tol: 1e-10,
            max_iter: 50,
            method: FkMethod::Newton,
            max_step: 0.5,
            check_stroke: true,
            branch: Branch::Home,
        }
    }
}

/// Outcome of [`fk`]. A run that reaches `max_iter` is returned with `converged == false`
/// and its last iterate and residual: the caller decides what to do with it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FkResult {
    /// Last iterate, in the machine's angle convention, the branch nearest the guess's angles
    /// (see [`crate::math::rotation::EulerSequence::angles`]). On and near the convention's
    /// singular set the angles are one valid choice and the split between the first and
    /// third angle follows rounding; [`FkResult::rot`] is exact.
    pub q: Pose6,
    /// The platform rotation `W_R_P` of the last iterate: exact wherever the angles are not.
    pub rot: Matrix3,
    /// Updates done.
    pub iterations: usize,
    /// `‖l − l_given‖₂` at the last iterate, m.
    pub residual: f64,
    /// `residual < tol`, and with [`Branch::Home`] also `branch_ok`.
    pub converged: bool,
    /// Whether the last iterate is in home's assembly mode ([`AssemblyMode::is_home`]).
    pub branch_ok: bool,
}

/// The result at the last iterate `(x, rot)` with mechanism Jacobian `j1inv`. `det_sign`
/// is the sign of `det J1⁻¹` from the last step's factorisation, when one was made: at the
/// iterate before the last, a step too short to cross a singularity where Newton converges,
/// so that judging the mode costs no second factorisation.
fn finish(
    m: &Machine,
    opts: &FkOptions,
    (x, rot, j1inv): (&Vector3, &Matrix3, &Matrix6),
    det_sign: Option<f64>,
    q: Pose6,
    iterations: usize,
    residual: f64,
    met: bool,
) -> FkResult {
    let mode = match det_sign {
        Some(s) => AssemblyMode::with_sign(m, x, rot, s),
        None => AssemblyMode::at(m, x, rot, j1inv),
    };
    let branch_ok = mode.is_home(m);
    FkResult {
        q,
        rot: *rot,
        iterations,
        residual,
        converged: met && residual < opts.tol && (branch_ok || opts.branch == Branch::Any),
        branch_ok,
    }
}

/// The largest [`FkOptions::max_iter`]: Newton converges in a handful of updates or not at
/// all, and a cap of 10¹⁵ (`tol = 1e-300`) would run for days.
pub const MAX_ITER_LIMIT: usize = 10_000;

/// Most halvings of a damped step before giving up on the line search (step 2⁻³⁰ of the full).
const MAX_HALVINGS: usize = 30;

/// Forward kinematics from `guess` (see the module doc).
///
/// Errors: non-finite inputs, `l_given` outside the stroke (when checked), invalid options,
/// [`HexaError::Singular`] when the Jacobian at an iterate is singular (`J1⁻¹` for the pose
/// iterations: a configuration singularity; `J⁻¹` for [`FkMethod::Euler`], also on the
/// angle convention's singular set), [`HexaError::DegenerateStrut`] when an iterate
/// collapses a strut, [`HexaError::NonFiniteResult`] when an iterate overflows.
///
/// # Example
/// ```
/// use hexa_core::kinematics::{fk::{fk, FkMethod, FkOptions}, inverse::ik};
/// use hexa_core::{JointCode, Machine, Vector6};
/// let m = Machine::ingersoll(JointCode::SS);
/// let l = ik(&m, &Vector6::new(0.2, 0.3, -0.4, 0.1, -1.4, 0.1)).unwrap();
/// let guess = Vector6::new(0.25, 0.25, -0.45, 0.07, -1.7, 0.07);
/// let opts = FkOptions { tol: 1e-6, method: FkMethod::Euler, ..Default::default() };
/// let r = fk(&m, &l, &guess, &opts).unwrap();
/// assert!(r.converged && r.iterations == 3); // Table III
/// let r = fk(&m, &l, &guess, &FkOptions::default()).unwrap(); // pose-space Newton
/// assert!(r.converged && (r.q - Vector6::new(0.2, 0.3, -0.4, 0.1, -1.4, 0.1)).amax() < 1e-9);
/// ```
pub fn fk(m: &Machine, l_given: &Lengths, guess: &Pose6, opts: &FkOptions) -> Result<FkResult> {
    check_options(m, l_given, guess, opts)?;
    match opts.method {
        FkMethod::Euler => fk_euler(m, l_given, guess, opts, |_, _, _| {}),
        // Nobody watches the iterates: their angles need not be computed.
        FkMethod::Newton | FkMethod::Damped => {
            fk_pose(m, l_given, guess, opts, None::<fn(usize, &Pose6, f64)>)
        }
    }
}

fn check_options(m: &Machine, l_given: &Lengths, guess: &Pose6, opts: &FkOptions) -> Result<()> {
    check_finite("l", l_given)?;
    check_finite("guess", guess)?;
    check_positive("tol", opts.tol)?;
    if !(1..=MAX_ITER_LIMIT).contains(&opts.max_iter) {
        return Err(HexaError::InvalidArgument {
            argument: "max_iter",
            message: format!("must be 1 to {MAX_ITER_LIMIT}, got {}", opts.max_iter),
        });
    }
    check_positive("max_step", opts.max_step)?;
    if opts.method != FkMethod::Euler {
        // The answer's angles are matched to the guess's.
        crate::kinematics::inverse::check_reference_angles("guess", guess)?;
    }
    if opts.check_stroke {
        m.check_stroke(l_given)?;
    }
    Ok(())
}

/// [`fk`], calling `observe(k, q_k, residual_k)` at every iterate, the guess (k = 0) included:
/// the iterate history without allocation.
pub fn fk_observed(
    m: &Machine,
    l_given: &Lengths,
    guess: &Pose6,
    opts: &FkOptions,
    observe: impl FnMut(usize, &Pose6, f64),
) -> Result<FkResult> {
    check_options(m, l_given, guess, opts)?;
    match opts.method {
        FkMethod::Euler => fk_euler(m, l_given, guess, opts, observe),
        FkMethod::Newton | FkMethod::Damped => fk_pose(m, l_given, guess, opts, Some(observe)),
    }
}

/// A solved Newton step and the sign of `det jac`, refused when the Jacobian is singular or
/// the step overflows.
fn newton_step(jac: &Matrix6, r: &Vector6, what: &'static str) -> Result<(Vector6, f64)> {
    let lu = Factored6::new(jac, what)?;
    let step: Vector6 = lu.solve(r);
    if !step.iter().all(|x| x.is_finite()) {
        return Err(HexaError::Singular {
            what,
            measure: lu.pivot_ratio(),
            threshold: crate::math::linalg::PIVOT_RATIO_MIN,
        });
    }
    Ok((step, lu.det_sign()))
}

/// The damped step's length factor: the step capped at `max_step` by its largest component.
fn capped(step: &Vector6, max_step: f64) -> f64 {
    let biggest = step.amax();
    if biggest > max_step {
        max_step / biggest
    } else {
        1.0
    }
}

/// Armijo's test on ½‖F‖² along a Newton direction, which decreases it at rate ‖F‖².
fn armijo(trial: f64, res: f64, t: f64) -> bool {
    trial * trial <= (1.0 - 2e-4 * t) * res * res
}

/// The platform pose after the step `−t·(δx, δω)`: `x − t δx`, `exp(−t [δω]×) R`.
#[inline]
fn retract(x: &Vector3, rot: &Matrix3, step: &Vector6, t: f64) -> (Vector3, Matrix3) {
    let dx = Vector3::new(step[0], step[1], step[2]);
    let dw = Vector3::new(step[3], step[4], step[5]);
    let turn = nalgebra::Rotation3::new(dw * (-t)).into_inner();
    (x - dx * t, turn * rot)
}

fn pose_of(x: &Vector3, a: &Vector3) -> Pose6 {
    Pose6::new(x.x, x.y, x.z, a.x, a.y, a.z)
}

/// Newton (full or damped) on the platform pose with `J1⁻¹`.
fn fk_pose(
    m: &Machine,
    l_given: &Lengths,
    guess: &Pose6,
    opts: &FkOptions,
    mut observe: Option<impl FnMut(usize, &Pose6, f64)>,
) -> Result<FkResult> {
    const WHAT: &str = "mechanism Jacobian J1^-1 (a configuration singularity)";
    let seq = m.orientation;
    let mut x = Vector3::new(guess[0], guess[1], guess[2]);
    let reference = angles_of(guess);
    let mut rot = seq.rotation(&reference);
    let (l0, mut j1) = lengths_and_j1inv_at(m, &x, &rot)?;
    let mut r = l0 - l_given;
    let mut res = r.norm();
    let mut k = 0;
    if let Some(f) = observe.as_mut() {
        f(0, guess, res);
    }
    let mut stalled = false;
    let mut det_sign = None;
    // Bounded by the loop itself, not by a counter the body keeps.
    for iteration in 1..=opts.max_iter {
        if !(res >= opts.tol) {
            break;
        }
        let (step, sign) = newton_step(&j1, &r, WHAT)?;
        det_sign = Some(sign);
        match opts.method {
            FkMethod::Damped => {
                let mut t = capped(&step, opts.max_step);
                let mut accepted = false;
                for _ in 0..MAX_HALVINGS {
                    let (xt, rt) = retract(&x, &rot, &step, t);
                    // A trial that collapses a strut is just a step too far: shorten it.
                    if let Ok((lt, jt)) = lengths_and_j1inv_at(m, &xt, &rt) {
                        let rest = (lt - l_given).norm();
                        if armijo(rest, res, t) {
                            (x, rot, j1, r, res) = (xt, rt, jt, lt - l_given, rest);
                            accepted = true;
                            break;
                        }
                    }
                    t *= 0.5;
                }
                if !accepted {
                    // A local minimum of ‖F‖ that is not a root: no step decreases it, so
                    // no update is made (nor counted).
                    stalled = true;
                    break;
                }
            }
            _ => {
                (x, rot) = retract(&x, &rot, &step, 1.0);
                let (l, j) = lengths_and_j1inv_at(m, &x, &rot)?;
                (j1, r, res) = (j, l - l_given, (l - l_given).norm());
            }
        }
        k = iteration;
        if let Some(f) = observe.as_mut() {
            f(k, &pose_of(&x, &seq.angles(&rot, &reference)), res);
        }
    }
    if !res.is_finite() {
        return Err(HexaError::NonFiniteResult {
            what: "forward kinematics residual",
        });
    }
    let q = pose_of(&x, &seq.angles(&rot, &reference));
    Ok(finish(
        m,
        opts,
        (&x, &rot, &j1),
        det_sign,
        q,
        k,
        res,
        !stalled,
    ))
}

/// The paper's Newton–Raphson on the Euler angles (eqs. 27–29).
fn fk_euler(
    m: &Machine,
    l_given: &Lengths,
    guess: &Pose6,
    opts: &FkOptions,
    mut observe: impl FnMut(usize, &Pose6, f64),
) -> Result<FkResult> {
    let mut q = *guess;
    let (l0, mut jinv) = lengths_and_jacobian_inv(m, &q)?;
    let mut r = l0 - l_given;
    let mut res = r.norm();
    let mut k = 0;
    observe(0, &q, res);
    // Bounded by the loop itself, not by a counter the body keeps.
    for iteration in 1..=opts.max_iter {
        if !(res >= opts.tol) {
            break;
        }
        q -= newton_step(&jinv, &r, "inverse Jacobian J^-1")?.0;
        let (l, j) = lengths_and_jacobian_inv(m, &q)?;
        (jinv, r, res) = (j, l - l_given, (l - l_given).norm());
        k = iteration;
        observe(k, &q, res);
    }
    let x = q.xyz();
    let rot = m.orientation.rotation(&angles_of(&q));
    let (_, j1inv) = lengths_and_j1inv_at(m, &x, &rot)?;
    Ok(finish(m, opts, (&x, &rot, &j1inv), None, q, k, res, true))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::inverse::ik;
    use crate::math::types::Matrix3;
    use crate::model::machine::JointCode;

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
            method: FkMethod::Euler,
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
        // A stopping test on the step size instead of the residual needs a 4th update.
        let m = Machine::ingersoll(JointCode::SS);
        let l = ik(&m, &Vector6::from(EQ30)).unwrap();
        let mut hist = [Vector6::zeros(); 8];
        let opts = FkOptions {
            tol: 1e-14,
            max_iter: 5,
            method: FkMethod::Euler,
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
        // Every method stops at its cap, exactly: the iterates seen are the guess and `cap`
        // updates, with a tolerance none can meet (item 21 of issue 14: a frozen counter
        // hung the suite).
        for method in [FkMethod::Newton, FkMethod::Damped, FkMethod::Euler] {
            for cap in [1, 2, 3] {
                let opts = FkOptions {
                    max_iter: cap,
                    tol: 1e-300,
                    method,
                    ..Default::default()
                };
                let mut seen = 0;
                let r = fk_observed(&m, &l, &Vector6::from(Q0), &opts, |_, _, _| seen += 1);
                let r = r.unwrap();
                assert!(
                    !r.converged && r.iterations == cap,
                    "{method:?} {cap}: {r:?}"
                );
                assert_eq!(seen, cap + 1, "{method:?} {cap}");
                assert!(r.residual.is_finite() && r.residual > 0.0);
            }
        }
        let opts = FkOptions {
            max_iter: 1,
            ..Default::default()
        };
        let r = fk(&m, &l, &Vector6::from(Q0), &opts).unwrap();
        assert!(!r.converged && r.iterations == 1 && r.residual > 1e-4);
        // A cap that would run for days is refused.
        let opts = FkOptions {
            max_iter: MAX_ITER_LIMIT + 1,
            ..Default::default()
        };
        assert!(matches!(
            fk(&m, &l, &Vector6::from(Q0), &opts),
            Err(HexaError::InvalidArgument {
                argument: "max_iter",
                ..
            })
        ));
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
        // BENCHMARKS.md, 2000 trials: 73 % and 95 %.
        assert!(
            damped > 0.9 && damped > newton + 0.15,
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
        // A guess on the formulation singularity (theta = 0) makes J^-1 singular for the
        // paper's iteration; the pose iteration does not see it.
        let l = ik(&m, &Vector6::from(EQ30)).unwrap();
        let sing = Vector6::new(0.2, 0.3, -0.4, 0.1, 0.0, 0.1);
        let euler = FkOptions {
            method: FkMethod::Euler,
            ..Default::default()
        };
        assert!(matches!(
            fk(&m, &l, &sing, &euler),
            Err(HexaError::Singular { .. })
        ));
        let r = fk(&m, &l, &sing, &FkOptions::default()).unwrap();
        assert!(
            r.converged && (r.q - Vector6::from(EQ30)).amax() < 1e-9,
            "{r:?}"
        );
    }

    #[test]
    fn the_mirror_assembly_mode_is_not_an_answer_unless_any_branch_is_asked_for() {
        // Issue 14, item 5: `hexapod fk --guess 0 0 -0.4 0 0 0` on a Z-up machine answered
        // with the platform below the base, `converged 1`.
        // Standing on a Z-up base, and hanging below a Y-up one (the Ingersoll machine with
        // its base joints levelled, so that the base has a mirror plane).
        let mut hanging =
            crate::io::machine_file::MachineFile::from_machine(&Machine::ingersoll(JointCode::SS));
        hanging.base.points.iter_mut().for_each(|b| b[1] = 2.9);
        let cases = [
            (z_up("xyz"), 2, -1.0),
            (hanging.to_machine().unwrap(), 1, 1.0),
        ];
        for (m, vertical, below) in cases {
            let home = *m.home();
            let l = ik(&m, &home).unwrap();
            let r = fk(&m, &l, &home, &FkOptions::default()).unwrap();
            assert!(r.converged && r.branch_ok, "{r:?}");
            // The platform mirrored through the (planar) base: the same strut lengths. Its
            // joints are coplanar in P (z = const), so the mirror image is the rotation
            // S R D (S the mirror in W, D = diag(1, 1, -1) in P) and a translation.
            let h = &m.home_mode;
            let n = h.base_normal;
            let mirror = |v: Vector3| v - n * (2.0 * n.dot(&(v - h.base_centroid)));
            let x = Vector3::new(home[0], home[1], home[2]);
            let rot = m.orientation().rotation(&angles_of(&home));
            let s_mat = Matrix3::identity() - n * n.transpose() * 2.0;
            let rot2 = s_mat * rot * Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, -1.0));
            let a0 = m.platform_points()[0];
            let x2 = mirror(x + rot * a0) - rot2 * a0;
            let a2 = m.orientation().angles(&rot2, &Vector3::zeros());
            let guess = Pose6::new(x2.x, x2.y, x2.z, a2.x, a2.y, a2.z);
            let (l2, _) = lengths_and_j1inv_at(&m, &x2, &rot2).unwrap();
            assert!((l2 - l).amax() < 1e-12, "{}", l2 - l);
            let r = fk(&m, &l, &guess, &FkOptions::default()).unwrap();
            assert!(r.residual < 1e-10, "{r:?}");
            assert!(!r.branch_ok && !r.converged, "{r:?}");
            let mode = AssemblyMode::at(
                &m,
                &x2,
                &rot2,
                &lengths_and_j1inv_at(&m, &x2, &rot2).unwrap().1,
            );
            assert!(mode.side < 0.0 && mode.det_sign == -h.det_sign, "{mode:?}");
            // The vertical coordinate is on the other side of the base.
            assert!(
                (r.q[vertical] - h.base_centroid[vertical]) * below > 0.0,
                "{r:?}"
            );
            let any = FkOptions {
                branch: Branch::Any,
                ..Default::default()
            };
            let r = fk(&m, &l, &guess, &any).unwrap();
            assert!(r.converged && !r.branch_ok, "{r:?}");
            // The paper's iteration reports the mode too.
            let euler = FkOptions {
                method: FkMethod::Euler,
                ..Default::default()
            };
            if let Ok(r) = fk(&m, &l, &guess, &euler) {
                assert!(!r.converged || r.branch_ok, "{r:?}");
            }
        }
    }

    /// The Ingersoll geometry stood upright (Z up, base at z = 0), described in z-x-z, whose
    /// horizontal platform is exactly that convention's singular set.
    fn z_up(orientation: &str) -> Machine {
        let mut f =
            crate::io::machine_file::MachineFile::from_machine(&Machine::ingersoll(JointCode::SS));
        for b in f.base.points.iter_mut() {
            *b = [b[0], -b[2], 0.0];
        }
        f.gravity = [0.0, 0.0, -9.81];
        f.orientation = orientation.to_owned();
        f.home = None;
        f.to_machine().unwrap()
    }

    #[test]
    fn pose_newton_converges_on_and_through_the_singular_set() {
        for seq in ["ZXZ", "xyz"] {
            let m = z_up(seq);
            let home = *m.home();
            // Horizontal poses (theta = 0 in z-x-z), displaced and yawed, from home.
            for (dx, yaw) in [(0.0, 0.0), (0.05, 0.1), (-0.1, -0.3)] {
                let truth = crate::math::rotation::EulerSequence::parse("xyz")
                    .unwrap()
                    .rotation(&Vector3::new(0.0, 0.0, yaw));
                let x = Vector3::new(home[0] + dx, home[1] - dx, home[2] + 0.5 * dx);
                let (l, _) = lengths_and_j1inv_at(&m, &x, &truth).unwrap();
                let r = fk(&m, &l, &home, &FkOptions::default()).unwrap();
                assert!(r.converged && r.iterations <= 6, "{seq}: {r:?}");
                assert!((r.rot - truth).amax() < 1e-12, "{seq}: {r:?}");
                let q_rot = m.orientation().rotation(&angles_of(&r.q));
                assert!((q_rot - truth).amax() < 1e-12, "{seq}");
                assert!((Vector3::new(r.q[0], r.q[1], r.q[2]) - x).amax() < 1e-12);
                let damped = FkOptions {
                    method: FkMethod::Damped,
                    ..Default::default()
                };
                let rd = fk(&m, &l, &home, &damped).unwrap();
                assert!(
                    rd.converged && (rd.rot - truth).amax() < 1e-12,
                    "{seq}: {rd:?}"
                );
            }
            // Through the set: from a guess tilted one way to a pose tilted the other.
            let tilt = |a: f64| {
                crate::math::rotation::EulerSequence::parse("xyz")
                    .unwrap()
                    .rotation(&Vector3::new(a, 0.5 * a, 0.0))
            };
            let (l, _) =
                lengths_and_j1inv_at(&m, &Vector3::new(home[0], home[1], home[2]), &tilt(-0.08))
                    .unwrap();
            let a = m.orientation().angles(&tilt(0.08), &Vector3::zeros());
            let guess = Pose6::new(home[0], home[1], home[2], a.x, a.y, a.z);
            let r = fk(&m, &l, &guess, &FkOptions::default()).unwrap();
            assert!(
                r.converged && (r.rot - tilt(-0.08)).amax() < 1e-9,
                "{seq}: {r:?}"
            );
        }
        // The paper's iteration cannot start on the set.
        let m = z_up("ZXZ");
        let (l, _) = lengths_and_j1inv_at(
            &m,
            &Vector3::new(0.01, 0.0, m.home()[2]),
            &Matrix3::identity(),
        )
        .unwrap();
        let euler = FkOptions {
            method: FkMethod::Euler,
            ..Default::default()
        };
        assert!(matches!(
            fk(&m, &l, m.home(), &euler),
            Err(HexaError::Singular { .. })
        ));
    }
}
