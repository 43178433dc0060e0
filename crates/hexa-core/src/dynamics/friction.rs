//! Coulomb friction in the spherical joints (section 10, eqs. 97–111) and the implicit
//! dynamics it creates.
//!
//! # The torque at one ball
//!
//! The ball is fixed to the strut, the socket to the base or the platform (Fig. 9). `ω_r` is
//! the ball's angular velocity relative to its socket (`ω_i` at a base ball, `ω_i − ω` at a
//! platform ball) and `s = ω_r/|ω_r|` the screw axis (eq. 97). `R`, the socket's force on the
//! ball, is split into a normal part `N` through the centre and a friction part `F ⊥ s`
//! tangent to the ball, `|F| = μ|N|` (eqs. 98–101); the contact is at `ρ = −r N/|N|`, where
//! the socket pushes the ball towards its centre, so the friction torque about the centre is
//! `ρ × F = −(r/N) R × F`: eq. 102 as printed, with its physical sign.
//!
//! `F ⊥ s` and `F ⊥ N` leave two candidates (the roots of eq. 106), mirror images about the
//! part `R_⊥` of `R` normal to `s`. Without eq. 103's frame (undefined for `s ∥ k`) they are
//! `F = (F/ρ²) (F R_⊥ ± w s × R_⊥)` with `ρ = |R_⊥|`, `w = √(ρ² − F²)`; the `+` root is the
//! one whose torque opposes `ω_r` (the paper's rule): its component along `s` is `−r μ w`,
//! so the friction power `τ · ω_r = −r μ w |ω_r|` is never positive. The result is the
//! paper's for any reference axis `k` not along `s` (a test builds eq. 103 literally with
//! several).
//!
//! Two choices the paper leaves open, and this crate's answer:
//! - **No real root** (`ρ < F`: `R` lies within `atan μ` of the screw axis, and the contact
//!   point of a radial `N` would be on the axis, where nothing slips): `F` is clamped to `ρ`,
//!   so `F = R_⊥`, `N = R_s s`, and the torque `−r sign(R_s) s × R_⊥` is normal to `s` and
//!   does no work (static contact). Continuous at `ρ = F`.
//! - **Zero slip**, where `s` is undefined: the torque is faded out as `g(x) τ` with
//!   `x = |ω_r| / slip_band` and `g = x (2 − x)` for `x < 1` (C¹ at the band's edge, zero at
//!   zero slip), `g = 1` outside the band, where it is exactly the Coulomb torque above.
//!
//! U joints are frictionless.
//!
//! # Where the torques go, and the fixed point
//!
//! `τ_ai`, `τ_bi` act on strut i and are subtracted from `N_i` (eq. 57); `−τ_ai` acts on the
//! platform and `Σ τ_ai` is subtracted from the lower half of `C` (eqs. 64, 69, 109). A U
//! joint carries the axial part of `N_i` (eq. 60); an S–S strut cannot (eq. 61), so the axial
//! part `n_i · (τ_ai + τ_bi)` of its friction moments is reported as the *axial residual*: the
//! moment that keeps the strut from spinning about its axis, which the model does not
//! resolve (on a machine it is whatever stops that spin: anti-rotation springs as on the
//! Ingersoll hexapod, the drive's torsional stiffness; a free strut would spin until the
//! residual vanished).
//!
//! The torques depend on the reactions, which depend on the torques (eqs. 107–111): inverse
//! dynamics solves the fixed point on the twelve reactions from the frictionless ones (see
//! `fixed_point`: plain first step, Anderson-accelerated after it) until no reaction
//! changes by more than `tolerance` times the largest, and reports the iteration count and
//! the last relative change; at the cap it fails with [`HexaError::NotConverged`]. On the
//! default machine (μ = 0.1, r = 0.025 m) that is 4 to 7 iterations; the worst found up to
//! μ = 3 is 33 (test `the_fixed_point_converges_within_the_default_cap_up_to_mu_3`). The
//! torques reported are the ones the final reactions were solved with, so Newton–Euler
//! holds exactly for them. Forward dynamics runs the same fixed point through `q̈`: the
//! torques of the reactions give `T_f = −J2⁻ᵀ C_f` (eqs. 107–110), `T_f` gives
//! `q̈ = A⁻¹ (b − T_f)`, and `q̈` with the torques gives the reactions.
//!
//! With a large `μ r` (13 times the default) the equations can have two solutions (two
//! accelerations that need the same forces, as with Painlevé's paradox) or a solution with a
//! reaction exactly at the clamp's edge, where no step length converges: forward dynamics
//! returns the solution it reaches from the frictionless one, and the fixed point that
//! cannot settle ends in [`HexaError::NotConverged`] at its cap.

use crate::dynamics::joints::FrictionSolution;
use crate::dynamics::rigid::{
    factor_j1t, factor_mass, mass_and_bias, ne_reactions, InverseDynamicsDetails, NeTerms,
    Reactions, NO_TORQUES,
};
use crate::error::{check_result, HexaError, Result};
use crate::kinematics::inverse::{Accels, Pose, Rates};
use crate::kinematics::struts::StrutMotion;
use crate::math::types::{PerStrut3, Pose6, Vector3, Vector6, N_STRUTS};
use crate::model::machine::{Friction, JointCode, Machine, MassProperties};
use alloc::borrow::ToOwned;
use nalgebra::{Cholesky, SMatrix, SVector, U6};
#[cfg(not(feature = "std"))]
use num_traits::Float as _;

/// The name of the friction fixed point in its [`HexaError::NotConverged`].
pub const FIXED_POINT: &str =
    "joint friction fixed point on the reactions (eqs. 107-111; see [friction] tolerance, max_iterations)";

/// The Coulomb friction torque on a ball (eqs. 97–106, see the module doc), N·m, for the
/// socket's force `reaction` on it, N, and its angular velocity `slip` relative to the
/// socket, rad/s.
pub fn ball_torque(fr: &Friction, reaction: &Vector3, slip: &Vector3) -> Vector3 {
    Coulomb::of(fr).torque(reaction, &Ball::new(fr, slip))
}

/// What the fixed point keeps of one ball's slip: the screw axis `s` (eq. 97) and the
/// torque's scale, the ball radius times the slip band's fade (zero at a U joint and at
/// zero slip).
#[derive(Debug, Clone, Copy)]
struct Ball {
    s: Vector3,
    scale: f64,
}

impl Ball {
    const NONE: Ball = Ball {
        s: Vector3::new(0.0, 0.0, 0.0),
        scale: 0.0,
    };

    fn new(fr: &Friction, slip: &Vector3) -> Ball {
        let speed = slip.norm();
        if !(speed > 0.0) || fr.coefficient == 0.0 {
            return Ball::NONE;
        }
        let x = speed / fr.slip_band;
        let fade = if x < 1.0 { x * (2.0 - x) } else { 1.0 };
        Ball {
            s: slip / speed,
            scale: fr.ball_radius * fade,
        }
    }
}

/// `μ / √(1 + μ²)` of eq. 100, written so that a huge μ cannot overflow.
#[derive(Debug, Clone, Copy)]
struct Coulomb(f64);

impl Coulomb {
    fn of(fr: &Friction) -> Coulomb {
        Coulomb(fr.coefficient / fr.coefficient.hypot(1.0))
    }

    #[inline]
    fn torque(self, reaction: &Vector3, ball: &Ball) -> Vector3 {
        if ball.scale == 0.0 {
            return Vector3::zeros();
        }
        let s = &ball.s;
        let r_abs = reaction.norm();
        let r_perp = reaction - s * reaction.dot(s);
        let rho = r_perp.norm();
        let f = (self.0 * r_abs).min(rho); // eq. 100; the clamp where eq. 106 has no root
        let normal = ((r_abs - f) * (r_abs + f)).max(0.0).sqrt();
        if !(rho > 0.0 && normal > 0.0) {
            return Vector3::zeros();
        }
        let w = ((rho - f) * (rho + f)).max(0.0).sqrt();
        let force = (r_perp * f + s.cross(&r_perp) * w) * (f / (rho * rho));
        -reaction.cross(&force) * (ball.scale / normal) // eq. 102
    }
}

/// The twelve joints' slips: relative angular velocities (platform joints `ω_i − ω`, base
/// joints `ω_i`) and the balls the fixed point evaluates (none at a U joint).
struct Slips {
    platform: PerStrut3,
    base: PerStrut3,
    /// The balls of the platform joints and of the base joints.
    balls: ([Ball; N_STRUTS], [Ball; N_STRUTS]),
    coulomb: Coulomb,
}

impl Slips {
    fn new(m: &Machine, fr: &Friction, rates: &Rates, motion: &StrutMotion) -> Slips {
        let platform: PerStrut3 = motion.omega.map(|w| w - rates.omega);
        let base = motion.omega;
        let mut balls = ([Ball::NONE; N_STRUTS], [Ball::NONE; N_STRUTS]);
        let ends = balls.0.iter_mut().zip(balls.1.iter_mut());
        let struts = m.joints.iter().zip(platform.iter().zip(&base));
        for ((top, bottom), (&code, (slip_top, slip_bottom))) in ends.zip(struts) {
            if code != JointCode::SU {
                *top = Ball::new(fr, slip_top);
            }
            if code != JointCode::US {
                *bottom = Ball::new(fr, slip_bottom);
            }
        }
        Slips {
            platform,
            base,
            balls,
            coulomb: Coulomb::of(fr),
        }
    }

    /// The friction torques on the struts of the reactions `x` (platform joints, then base).
    fn torques(&self, x: &Flat) -> (PerStrut3, PerStrut3) {
        let mut out = (NO_TORQUES, NO_TORQUES);
        let joints = joints_of(x);
        let platform = joints.fixed_columns::<N_STRUTS>(0);
        let base = joints.fixed_columns::<N_STRUTS>(N_STRUTS);
        for ((slot, ball), r) in out
            .0
            .iter_mut()
            .zip(&self.balls.0)
            .zip(platform.column_iter())
        {
            if ball.scale != 0.0 {
                *slot = self.coulomb.torque(&r.into_owned(), ball);
            }
        }
        for ((slot, ball), r) in out.1.iter_mut().zip(&self.balls.1).zip(base.column_iter()) {
            if ball.scale != 0.0 {
                *slot = self.coulomb.torque(&r.into_owned(), ball);
            }
        }
        out
    }
}

fn relative(delta: f64, scale: f64) -> f64 {
    if scale > 0.0 {
        delta / scale
    } else {
        delta
    }
}

fn solution(
    m: &Machine,
    pose: &Pose,
    slip: &Slips,
    tau: (PerStrut3, PerStrut3),
    iterations: usize,
    change: f64,
) -> FrictionSolution {
    let mut axial_residual = [0.0; N_STRUTS];
    let torques = tau.0.iter().zip(&tau.1);
    let struts = m.joints.iter().zip(&pose.n).zip(torques);
    for (residual, ((code, n), (&ta, &tb))) in axial_residual.iter_mut().zip(struts) {
        if *code == JointCode::SS {
            *residual = n.dot(&(ta + tb));
        }
    }
    let axial_residual = Vector6::from(axial_residual);
    FrictionSolution {
        torque_platform: tau.0,
        torque_base: tau.1,
        slip_platform: slip.platform,
        slip_base: slip.base,
        axial_residual,
        iterations,
        change,
    }
}

/// `T_f = −J2⁻ᵀ C_f` (eqs. 107–110): the generalized forces the friction torques add to
/// `τ`, for any joint codes. `C_f` is the change of eq. 69's `C` when `N_i` changes by
/// `N_fi = −τ_ai − τ_bi` (eq. 110), through eqs. 60–61 and the platform's `−Σ τ_ai`; for S–S
/// struts it is eq. 109 as printed.
pub(crate) fn generalized_friction(
    m: &Machine,
    pose: &Pose,
    motion: &StrutMotion,
    tau: &(PerStrut3, PerStrut3),
) -> Vector6 {
    let mut top = Vector3::zeros();
    let mut bot = Vector3::zeros();
    let geometry = pose.n.iter().zip(pose.l.as_slice()).zip(&pose.r);
    let torques = tau.0.iter().zip(&tau.1);
    let struts = m
        .joints
        .iter()
        .zip(&motion.frames)
        .zip(geometry)
        .zip(torques);
    for (((&code, frame), ((n, &l), r)), (&ta, &tb)) in struts {
        let n_f = -ta - tb;
        let mi = if code == JointCode::SS {
            0.0
        } else {
            n_f.dot(n) / frame.n_dot_c
        };
        let d_fn = (n_f - frame.c * mi).cross(n) * (1.0 / l);
        top -= d_fn;
        bot -= r.cross(&d_fn) + ta;
        if code == JointCode::SU {
            bot -= frame.c * mi;
        }
    }
    let bot = pose.omega_map.tr_mul(&bot);
    -Vector6::new(top.x, top.y, top.z, bot.x, bot.y, bot.z)
}

/// The reactions of the twelve joints as one vector: platform joints, then base joints.
type Flat = SVector<f64, 36>;

fn pack(r: &Reactions) -> Flat {
    let mut x = Flat::zeros();
    let mut joints = nalgebra::SMatrixViewMut::<f64, 3, 12>::from_slice(x.as_mut_slice());
    let mut platform = joints.fixed_columns_mut::<N_STRUTS>(0);
    for (mut column, reaction) in platform.column_iter_mut().zip(&r.platform) {
        column.copy_from(reaction);
    }
    let mut base = joints.fixed_columns_mut::<N_STRUTS>(N_STRUTS);
    for (mut column, reaction) in base.column_iter_mut().zip(&r.base) {
        column.copy_from(reaction);
    }
    x
}

/// The twelve joints' 3-vectors of `x` as the columns of a 3×12, in the order of [`pack`].
#[inline(always)]
fn joints_of(x: &Flat) -> nalgebra::SMatrixView<'_, f64, 3, 12> {
    nalgebra::SMatrixView::<f64, 3, 12>::from_slice(x.as_slice())
}

/// The largest joint's change `|g − x|` and the largest joint's reaction `|g|`.
fn measure(x: &Flat, g: &Flat) -> (f64, f64) {
    let mut delta: f64 = 0.0;
    let mut scale: f64 = 0.0;
    for (gk, xk) in joints_of(g).column_iter().zip(joints_of(x).column_iter()) {
        delta = delta.max((gk - xk).norm());
        scale = scale.max(gk.norm());
    }
    (delta, scale)
}

/// Depth of the Anderson acceleration.
const DEPTH: usize = 3;

/// The smallest mixing (step length) the fixed point falls back to after stagnating.
const MIXING_MIN: f64 = 1.0 / 16.0;

/// The fixed point `x = Φ(x)` on the joint reactions, from `x0`: `phi(x)` returns `Φ(x)`
/// (the reactions Newton–Euler gives with the friction torques of `x`) and what the caller
/// keeps of that evaluation. Stops when `|Φ(x) − x|` is below `tolerance` times the largest
/// reaction, at every joint, and returns the last evaluation (so the reactions and the
/// torques it holds satisfy Newton–Euler exactly), the evaluation count and the relative
/// change.
///
/// The first step is the plain `x ← Φ(x)`. After it, Anderson acceleration of depth 3
/// (Walker & Ni, 2011): `x ← Φ(x) − ΔG γ`, `γ` the least-squares fit of the last residual
/// by the last three residual differences. The plain iteration contracts 100- to 1000-fold
/// per step on the default machine, but only linearly, and slowly, where a reaction sits at
/// the edge of the clamp (the torque grows as the square root of the distance to it; at
/// μ r ≳ 0.03 that can take hundreds of steps); the accelerated one mostly takes a few. A
/// step whose residual exceeds ten times the last is discarded and the history forgotten
/// (the next step is the plain one from the last iterate); so is the history when the
/// residual has not improved on its best for four steps (the iterates then hop across a
/// kink of the clamp or the slip band), and the steps are then halved, down to 1/16: the
/// mixing `β` of `x ← x + β (Φ(x) − x) − (ΔX + β ΔF) γ`. A reaction within a fraction of a
/// percent of the clamp's edge otherwise makes the full steps cycle between two iterates.
fn fixed_point<T>(
    fr: &Friction,
    x0: Flat,
    mut phi: impl FnMut(&Flat) -> Result<(Flat, T)>,
) -> Result<(T, usize, f64)> {
    let mut x = x0;
    let (mut g, mut out) = phi(&x)?;
    let mut f = g - x;
    let mut df = [Flat::zeros(); DEPTH];
    let mut dg = [Flat::zeros(); DEPTH];
    let mut stored = 0usize;
    let mut next_slot = 0usize;
    let mut best = f.norm();
    let mut since_best = 0usize;
    let mut mixing = 1.0;
    let mut stagnated = false;
    // The loop's own range is the cap (a file's max_iterations is at least 1; one evaluation
    // is made whatever the table says): `k` evaluations of Φ have been made at the top of
    // pass `k`, and nothing in the body can stop the count.
    let max = (fr.max_iterations as usize).max(1);
    let mut last = f64::INFINITY;
    for k in 1..=max {
        let (delta, scale) = measure(&x, &g);
        last = relative(delta, scale);
        if delta <= fr.tolerance * scale {
            return Ok((out, k, last));
        }
        if k == max {
            break;
        }
        // (Exactly Φ(x) at full mixing.)
        let plain = g * mixing + x * (1.0 - mixing);
        let x_next = match anderson(&df, &dg, stored, &f, mixing) {
            Some(correction) => plain - correction,
            None => plain,
        };
        let (g_next, out_next) = phi(&x_next)?;
        let f_next = g_next - x_next;
        let norm = f_next.norm();
        if norm < best {
            (best, since_best) = (norm, 0);
        } else {
            since_best += 1;
        }
        if norm > 10.0 * f.norm() {
            // The extrapolation overshot: forget the history and take the plain step from
            // the last iterate instead (the evaluation is counted all the same).
            (stored, next_slot, since_best) = (0, 0, 0);
            continue;
        }
        if since_best > DEPTH {
            // Stagnation (the iterates hop across a kink of the clamp or the band): forget
            // the history, so that the next step is a plain one from here, and halve the
            // steps (a reaction close to the clamp's edge, where the torque grows as the
            // square root of the distance to it, makes the full step overshoot into a
            // two-cycle).
            (stored, next_slot, since_best, best) = (0, 0, 0, norm);
            if stagnated {
                mixing = (mixing * 0.5).max(MIXING_MIN);
            }
            stagnated = true;
        } else {
            // next_slot < DEPTH: it is only ever set to 0 or by the `% DEPTH` below.
            if let (Some(dfk), Some(dgk)) = (df.get_mut(next_slot), dg.get_mut(next_slot)) {
                (*dfk, *dgk) = (f_next - f, g_next - g);
            }
            next_slot = (next_slot + 1) % DEPTH;
            stored = (stored + 1).min(DEPTH);
        }
        (x, g, f, out) = (x_next, g_next, f_next, out_next);
    }
    Err(HexaError::NotConverged {
        what: FIXED_POINT,
        iterations: max,
        residual: last,
    })
}

/// `(ΔX + β ΔF) γ` with `γ = argmin |f − ΔF γ|` over the `n` stored differences (normal
/// equations, lightly regularised), `ΔX = ΔG − ΔF` and `β` the mixing; None without history
/// or when the fit is singular.
fn anderson(
    df: &[Flat; DEPTH],
    dg: &[Flat; DEPTH],
    n: usize,
    f: &Flat,
    mixing: f64,
) -> Option<Flat> {
    if n == 0 {
        return None;
    }
    let mut h = SMatrix::<f64, DEPTH, DEPTH>::identity();
    let mut rhs = SVector::<f64, DEPTH>::zeros();
    let mut trace = 0.0;
    // n ≤ DEPTH, the size of h and rhs: every get below finds its entry.
    let stored = df.get(..n)?;
    for (i, dfi) in stored.iter().enumerate() {
        for (j, dfj) in stored.iter().enumerate() {
            if let Some(hij) = h.get_mut((i, j)) {
                *hij = dfi.dot(dfj);
            }
        }
        if let Some(r) = rhs.get_mut(i) {
            *r = dfi.dot(f);
        }
        trace += h.get((i, i)).copied().unwrap_or(f64::NAN);
    }
    if !(trace > 0.0 && trace.is_finite()) {
        return None;
    }
    for i in 0..n {
        if let Some(hii) = h.get_mut((i, i)) {
            *hii += 1e-12 * trace;
        }
    }
    let gamma = h.cholesky()?.solve(&rhs);
    let mut out = Flat::zeros();
    for ((dgi, dfi), &gi) in dg.iter().zip(df).zip(gamma.as_slice()).take(n) {
        out += (dgi - dfi * (1.0 - mixing)) * gi;
    }
    out.iter().all(|v| v.is_finite()).then_some(out)
}

/// Newton–Euler with joint friction at a state whose kinematics the caller has: the fixed
/// point on the reactions (see the module doc).
pub(crate) fn newton_euler_friction_at(
    m: &Machine,
    mp: &MassProperties,
    fr: &Friction,
    pose: &Pose,
    rates: &Rates,
    accels: &Accels,
) -> Result<InverseDynamicsDetails> {
    let mut terms = NeTerms::ZERO;
    terms.update(m, mp, pose, rates, accels, &m.gravity)?;
    let j1t = factor_j1t(pose)?;
    let slip = Slips::new(m, fr, rates, &terms.motion);
    let solve = |tau: &(PerStrut3, PerStrut3)| {
        ne_reactions(m, mp, pose, &terms, &j1t, &m.gravity, &tau.0, &tau.1)
    };
    let r0 = solve(&(NO_TORQUES, NO_TORQUES))?;
    let ((r, tau), k, change) = fixed_point(fr, pack(&r0), |x| {
        let tau = slip.torques(x);
        let r = solve(&tau)?;
        Ok((pack(&r), (r, tau)))
    })?;
    let sol = solution(m, pose, &slip, tau, k, change);
    InverseDynamicsDetails::assemble(pose, r, terms.motion, Some(sol))
}

/// `q̈` of `A q̈ = b − T_f(q, q̇, q̈)` for the SPD matrix `A` (factorised) and right side `b`
/// of the frictionless equations: `A = M`, `b = τ − h` for the rigid body (eq. 107), the
/// coupled matrix and right side of eq. 90 with the drives. The fixed point is on the
/// reactions, as in inverse dynamics, through `q̈`: the torques of the reactions give `T_f`,
/// `T_f` gives `q̈`, and `q̈` with the torques gives the reactions.
pub(crate) fn accelerations_with_friction(
    m: &Machine,
    mp: &MassProperties,
    fr: &Friction,
    pose: &Pose,
    rates: &Rates,
    a: &Cholesky<f64, U6>,
    b: &Vector6,
) -> Result<(Vector6, FrictionSolution)> {
    let j1t = factor_j1t(pose)?;
    let qdd0 = check_result("accelerations qdd", a.solve(b))?;
    let reactions = |qdd: &Vector6, tau: &(PerStrut3, PerStrut3)| -> Result<_> {
        let accels = Accels::new(pose, rates, qdd)?;
        let mut terms = NeTerms::ZERO;
        terms.update(m, mp, pose, rates, &accels, &m.gravity)?;
        let r = ne_reactions(m, mp, pose, &terms, &j1t, &m.gravity, &tau.0, &tau.1)?;
        Ok((r, terms.motion))
    };
    let (r0, motion) = reactions(&qdd0, &(NO_TORQUES, NO_TORQUES))?;
    let slip = Slips::new(m, fr, rates, &motion);
    let ((qdd, tau), k, change) = fixed_point(fr, pack(&r0), |x| {
        let tau = slip.torques(x);
        let t_f = generalized_friction(m, pose, &motion, &tau);
        let qdd = check_result("accelerations qdd", a.solve(&(b - t_f)))?;
        let (r, _) = reactions(&qdd, &tau)?;
        Ok((pack(&r), (qdd, tau)))
    })?;
    Ok((qdd, solution(m, pose, &slip, tau, k, change)))
}

/// Inverse dynamics with joint friction (eqs. 107–111): the fixed point on the reactions.
pub(crate) fn details(
    m: &Machine,
    q: &Pose6,
    qd: &Vector6,
    qdd: &Vector6,
    method: &'static str,
) -> Result<InverseDynamicsDetails> {
    let mp = m.require_mass(method)?;
    let fr = m.require_friction(method)?;
    let pose = Pose::new(m, q)?;
    let rates = Rates::new(&pose, qd)?;
    let accels = Accels::new(&pose, &rates, qdd)?;
    newton_euler_friction_at(m, mp, fr, &pose, &rates, &accels)
}

/// `q̈` of `M q̈ = rhs(pose) − h − T_f` with joint friction (eqs. 74, 107), and the friction
/// at the solution.
pub(crate) fn forward(
    m: &Machine,
    q: &Pose6,
    qd: &Vector6,
    rhs: impl FnOnce(&Pose) -> Vector6,
    method: &'static str,
) -> Result<(Vector6, FrictionSolution)> {
    let mp = m.require_mass(method)?;
    let fr = m.require_friction(method)?;
    let pose = Pose::new(m, q)?;
    let rates = Rates::new(&pose, qd)?;
    let (mass, h) = mass_and_bias(m, mp, &pose, &rates)?;
    let chol = factor_mass(&pose, "mass matrix M(q)", &mass)?;
    accelerations_with_friction(m, mp, fr, &pose, &rates, &chol, &(rhs(&pose) - h))
}

/// `T_f` of eq. 108 at the solution `d` of `dynamics::inverse_dynamics_details` (with
/// `JointModel::Coulomb`), for the tests and
/// for callers that want the friction part of `τ`.
pub fn friction_forces(m: &Machine, q: &Pose6, d: &InverseDynamicsDetails) -> Result<Vector6> {
    let sol = d.friction.as_ref().ok_or(HexaError::InvalidArgument {
        argument: "d",
        message: "has no friction solution".to_owned(),
    })?;
    let pose = Pose::new(m, q)?;
    Ok(generalized_friction(
        m,
        &pose,
        &d.motion,
        &(sol.torque_platform, sol.torque_base),
    ))
}

#[cfg(test)]
mod tests;
