//! Exact derivatives of the rigid-body dynamics (sections 7–8): `∂F/∂q`, `∂F/∂q̇`, `∂F/∂q̈` of
//! Newton–Euler inverse dynamics and `∂q̈/∂q`, `∂q̈/∂q̇`, `∂q̈/∂F` of forward dynamics,
//! frictionless.
//!
//! # How: forward-mode automatic differentiation, on a closed form of the dynamics
//!
//! Inverse dynamics runs once on dual numbers (`math::dual`) seeded with the 12 inputs
//! `(q, q̇)`: every quantity carries its partial derivatives through the chain rule, so the
//! result is exact to rounding, with no step to choose. The frictionless pass
//! (`closed_form`) does not run the paper's eqs. 37–61 on duals but a closed form of each
//! strut's reaction on the platform, derived independently and about half the work; what
//! depends on the pose only carries the 6 `q` directions, not 12. `F` is affine in `q̈`
//! (eq. 76 through eq. 74), so `∂F/∂q̈` is a position-level matrix, `∂F/∂(ẍ, α)` times the
//! angle rates' map, assembled in `f64` in the same pass (no mass matrix, and no `T⁻¹`).
//!
//! The friction pass (`friction_tangent`, for `linearize` with joint friction) needs the
//! joints' reactions and so the paper's route: its strut kinematics and moments are the
//! very functions the `f64` path runs (written once over `math::lanes`, of which a dual is
//! one more kind). The tests hold the two passes' values and derivatives together to 1e-11
//! on every joint type: two derivations of the same dynamics checking each other.
//!
//! Analytic formulas (as Pinocchio's RNEA derivatives) were not needed: the closed form
//! leaves few operations for the duals to carry.
//!
//! Two steps are not on duals: the solve of eq. 68 (`J1⁻ᵀ fᵃ = C`) is factorised once in
//! `f64` and its derivative is `J1⁻ᵀ ∂fᵃ = ∂C − ∂(J1⁻ᵀ) fᵃ`, 12 back-substitutions; and
//! forward dynamics is differentiated through inverse dynamics at its answer: from
//! `ID(q, q̇, FD(q, q̇, F)) = F`, `∂q̈/∂F = (∂F/∂q̈)⁻¹ = M⁻¹ J⁻ᵀ` (eq. 77) and
//! `∂q̈/∂(q, q̇) = −M⁻¹ J⁻ᵀ ∂F/∂(q, q̇)`, by the Cholesky factor of `M`.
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

mod closed_form;

use crate::dynamics::rigid::{
    factor_mass, mass_matrix_at, platform_terms, strut_forces, strut_reaction, Moments,
};
use crate::error::{check_finite, check_result_matrix, HexaError, Result};
use crate::kinematics::inverse::{Pose, MIN_STRUT_LENGTH};
use crate::kinematics::struts::{motion_of, u_joint_singular, Platform, StrutIn, StrutTerm};
use crate::math::blocks::Solve6;
use crate::math::dual::Dual;
use crate::math::lanes::{Lanes, M3, V3};
use crate::math::types::{Matrix6, Pose6, Vector6, N_STRUTS};
use crate::model::machine::{Friction, JointCode, Machine, MassProperties};
pub(crate) use closed_form::tangent_at;
#[cfg(test)]
use closed_form::Tangent;
use closed_form::{axial_forces, seeded, values_of, Turning, D};
#[cfg(not(feature = "std"))]
use num_traits::Float as _;

/// `∂F/∂(q, q̇, q̈)` of inverse dynamics at one state.
#[derive(Debug, Clone, PartialEq)]
pub struct InverseDynamicsDerivatives {
    /// `F` (eq. 72), N: the value the derivatives are of.
    pub f: Vector6,
    /// `∂F/∂q`: entry `(i, j)` is `∂F_i/∂q_j`.
    pub d_q: Matrix6,
    /// `∂F/∂q̇`.
    pub d_qd: Matrix6,
    /// `∂F/∂q̈` (it equals `J⁻ᵀ⁻¹ M`: `F` is affine in `q̈`).
    pub d_qdd: Matrix6,
}

/// `∂q̈/∂(q, q̇, F)` of forward dynamics at one state.
#[derive(Debug, Clone, PartialEq)]
pub struct ForwardDynamicsDerivatives {
    /// `q̈` (eq. 77): the value the derivatives are of.
    pub qdd: Vector6,
    /// `∂q̈/∂q`.
    pub d_q: Matrix6,
    /// `∂q̈/∂q̇`.
    pub d_qd: Matrix6,
    /// `∂q̈/∂F = M⁻¹ J⁻ᵀ`.
    pub d_f: Matrix6,
}

/// The `6 × 6` block of columns `from..from + 6` of the derivatives of `x`.
pub(crate) fn block<const N: usize>(x: &[Dual<N>; N_STRUTS], from: usize) -> Matrix6 {
    Matrix6::from_fn(|i, j| {
        let row = x.get(i).map(|d| d.eps);
        row.and_then(|e| e.get(from + j).copied())
            .unwrap_or(f64::NAN)
    })
}

/// The values of `x`.
pub(crate) fn values(x: &[D; N_STRUTS]) -> Vector6 {
    Vector6::from_fn(|i, _| x.get(i).map_or(f64::NAN, |d| d.re))
}

/// The parts of a dual Newton–Euler solve that do not depend on the joint friction torques
/// (as `rigid::NeTerms` for `f64`): per strut and for the platform, on duals.
pub(crate) struct Kinematics<const N: usize> {
    /// `n_i`, `l_i`, `r_i`, the U-joint frame's `c_i` and `n_i · c_i`.
    n: [V3<Dual<N>>; N_STRUTS],
    l: [Dual<N>; N_STRUTS],
    r: [V3<Dual<N>>; N_STRUTS],
    c: [V3<Dual<N>>; N_STRUTS],
    n_dot_c: [Dual<N>; N_STRUTS],
    /// `N_i` without friction (eq. 57), and the parts' COM accelerations (eqs. 51–52).
    big_n: [V3<Dual<N>>; N_STRUTS],
    a1: [V3<Dual<N>>; N_STRUTS],
    a2: [V3<Dual<N>>; N_STRUTS],
    /// `ω_i`, and the platform's `ω`.
    omega_i: [V3<Dual<N>>; N_STRUTS],
    omega: V3<Dual<N>>,
    /// The platform's own terms of `C` (eq. 69 without the struts).
    c_top: V3<Dual<N>>,
    c_bot: V3<Dual<N>>,
    /// The rows `(n_i, r_i × n_i)` of `J1⁻¹` on duals (eq. 14).
    rows: [[Dual<N>; 6]; N_STRUTS],
    /// `l̇`, `l̈`.
    pub(crate) ldot: [Dual<N>; N_STRUTS],
    pub(crate) lddot: [Dual<N>; N_STRUTS],
}

/// The reactions of a dual Newton–Euler solve for given friction torques (eqs. 60–72, 111).
pub(crate) struct DualReactions<const N: usize> {
    pub(crate) f: [Dual<N>; N_STRUTS],
    platform: [V3<Dual<N>>; N_STRUTS],
    base: [V3<Dual<N>>; N_STRUTS],
}

impl<const N: usize> DualReactions<N> {
    /// All zero: a workspace for [`Kinematics::reactions`].
    pub(crate) fn zero() -> Self {
        DualReactions {
            f: [Dual::constant(0.0); N_STRUTS],
            platform: [V3::zero(); N_STRUTS],
            base: [V3::zero(); N_STRUTS],
        }
    }
}

impl<const N: usize> Kinematics<N> {
    /// All zero: a workspace for [`Kinematics::update`] (filled in place: at 20 KB, moved
    /// out of a constructor it is copied, which cost more than the arithmetic).
    pub(crate) fn zero() -> Self {
        let zero = Dual::constant(0.0);
        let z3 = V3::zero();
        Kinematics {
            n: [z3; N_STRUTS],
            l: [zero; N_STRUTS],
            r: [z3; N_STRUTS],
            c: [z3; N_STRUTS],
            n_dot_c: [zero; N_STRUTS],
            big_n: [z3; N_STRUTS],
            a1: [z3; N_STRUTS],
            a2: [z3; N_STRUTS],
            omega_i: [z3; N_STRUTS],
            omega: z3,
            c_top: z3,
            c_bot: z3,
            rows: [[zero; 6]; N_STRUTS],
            ldot: [zero; N_STRUTS],
            lddot: [zero; N_STRUTS],
        }
    }

    /// Eqs. 3–18 and 37–59 and the platform's terms of eqs. 63–69 on duals, the inputs seeded
    /// as the caller chose, in place; returns `J1⁻ᵀ` factorised at the values (eq. 68). The
    /// errors are those of the `f64` path; on an error the entries are unspecified.
    pub(crate) fn update(
        &mut self,
        m: &Machine,
        mp: &MassProperties,
        q: &[Dual<N>; 6],
        qd: &[Dual<N>; 6],
        qdd: &[Dual<N>; 6],
    ) -> Result<Solve6> {
        let turning = Turning::new(&m.orientation, q, qd, qdd);
        let (rot, w, alpha) = (&turning.rot, turning.omega, turning.alpha);
        let v3 = |v: &[Dual<N>; 6]| V3 {
            x: v[0],
            y: v[1],
            z: v[2],
        };
        let (x, xd, xdd) = (v3(q), v3(qd), v3(qdd));
        let moments = Moments::new(mp, &m.gravity);
        let platform = Platform {
            rot: *rot,
            omega: w,
            alpha,
            com: (mp.part1.com_distance, mp.part2.com_distance),
        };
        let k = self;
        k.omega = w;
        let struts = m.platform_points.iter().zip(&m.base_points).zip(&m.u_axes);
        for (i, ((p, b), axis)) in struts.enumerate() {
            let code = m.joints.get(i).copied().unwrap_or(JointCode::SS);
            // Eqs. 6–12, 17–18.
            let r = rot.apply(&V3::splat(p));
            let d = x + r - V3::splat(b);
            let l = d.norm();
            if !(l.re >= MIN_STRUT_LENGTH && l.re.is_finite()) {
                return Err(HexaError::DegenerateStrut {
                    strut: i,
                    length: l.re,
                    threshold: MIN_STRUT_LENGTH,
                });
            }
            let n = d / l;
            let adot = xd + w.cross(&r);
            let ldot = adot.dot(&n);
            let ndot = (adot - n * ldot) / l;
            let addot = xdd + alpha.cross(&r) + w.cross(&w.cross(&r));
            let lddot = addot.dot(&n) + adot.dot(&ndot);
            // Eqs. 37–59: the servo loop's own strut motion and moment N_i.
            let s = StrutIn {
                axis: V3::splat(axis),
                n,
                l,
                adot,
                ldot,
                addot,
                lddot,
            };
            let motion = motion_of(code, &s, &platform)
                .map_err(|(_, measure)| u_joint_singular(i, measure))?;
            let big_n = moments.term(code, &n, l, &motion);
            let wn = r.cross(&n);
            let row = [n.x, n.y, n.z, wn.x, wn.y, wn.z];
            let slots = (
                k.n.get_mut(i),
                k.l.get_mut(i),
                k.r.get_mut(i),
                k.c.get_mut(i),
                k.n_dot_c.get_mut(i),
            );
            if let (Some(ni), Some(li), Some(ri), Some(ci), Some(dci)) = slots {
                (*ni, *li, *ri, *ci, *dci) = (n, l, r, motion.frame.c, motion.frame.n_dot_c);
            }
            let slots = (
                k.big_n.get_mut(i),
                k.a1.get_mut(i),
                k.a2.get_mut(i),
                k.omega_i.get_mut(i),
                k.rows.get_mut(i),
            );
            if let (Some(bn), Some(a1), Some(a2), Some(wi), Some(rw)) = slots {
                (*bn, *a1, *a2, *wi, *rw) = (big_n, motion.a1, motion.a2, motion.omega, row);
            }
            if let (Some(lo), Some(llo)) = (k.ldot.get_mut(i), k.lddot.get_mut(i)) {
                (*lo, *llo) = (ldot, lddot);
            }
        }
        // The platform (eqs. 63–69).
        let gravity = V3::<Dual<N>>::splat(&m.gravity);
        let rbar = rot.apply(&V3::splat(&mp.platform_com));
        let inertia = M3::<Dual<N>>::splat(&mp.platform_inertia);
        let ip = |v: &V3<Dual<N>>| rot.apply(&inertia.apply(&rot.tr_apply(v))); // eq. 67
        let mass = mp.platform_mass;
        (k.c_top, k.c_bot) = platform_terms(mass, &gravity, &rbar, &xdd, &w, &alpha, ip);
        Solve6::of_transpose(&values_of(&k.rows), "J1^-T (eq. 68)")
    }

    /// Eqs. 60–72 and 111 with the friction torques `(tau_a, tau_b)` on each strut at its
    /// platform and base ball, as `rigid::ne_reactions` (`None`: frictionless), into `out`;
    /// the joints' reactions (eq. 111) only when `joints` (friction needs them).
    #[allow(clippy::type_complexity)]
    pub(crate) fn reactions(
        &self,
        mp: &MassProperties,
        m: &Machine,
        j1t: &Solve6,
        torques: Option<(&[V3<Dual<N>>; N_STRUTS], &[V3<Dual<N>>; N_STRUTS])>,
        joints: bool,
        out: &mut DualReactions<N>,
    ) -> Result<()> {
        let z3 = V3::zero();
        let gravity = V3::<Dual<N>>::splat(&m.gravity);
        let (mut sum_fn, mut sum_r_fn, mut sum_m, mut sum_ta) = (z3, z3, z3, z3);
        let mut normal = [z3; N_STRUTS];
        let geometry = self.n.iter().zip(&self.l).zip(self.r.iter().zip(&self.c));
        let moments = self.big_n.iter().zip(&self.n_dot_c);
        for (i, (((&n, &l), (&r, &c)), (&big_n, &ndc))) in geometry.zip(moments).enumerate() {
            let code = m.joints.get(i).copied().unwrap_or(JointCode::SS);
            let big_n = match torques {
                Some((tau_a, tau_b)) => {
                    let (ta, tb) = (tau_a.get(i).copied(), tau_b.get(i).copied());
                    let (ta, tb) = (ta.unwrap_or(z3), tb.unwrap_or(z3));
                    sum_ta = sum_ta + ta;
                    big_n - ta - tb
                }
                None => big_n,
            };
            let (mi, fn_i) = strut_reaction(code, &big_n, (&n, l), (&c, ndc));
            sum_fn = sum_fn + fn_i;
            sum_r_fn = sum_r_fn + r.cross(&fn_i);
            // Eqs. 64, 69: only a U joint at the platform end passes M_i to the platform.
            if code == JointCode::SU {
                sum_m = sum_m + c * mi;
            }
            if let Some(slot) = normal.get_mut(i) {
                *slot = fn_i;
            }
        }
        let top = self.c_top - sum_fn;
        let bot = self.c_bot - sum_r_fn - sum_m - sum_ta;
        let c = [top.x, top.y, top.z, bot.x, bot.y, bot.z];
        // Eq. 68.
        let fa = axial_forces(j1t, &self.rows, c);
        let masses = (mp.part1.mass, mp.part2.mass);
        let slots = out
            .f
            .iter_mut()
            .zip(out.platform.iter_mut().zip(out.base.iter_mut()));
        let struts = self.n.iter().zip(&normal).zip(self.a1.iter().zip(&self.a2));
        let struts = struts.zip(&fa);
        for ((fi, (pi, bi)), (((&n, &fn_i), (&a1, &a2)), &fa_i)) in slots.zip(struts) {
            let (f, p, b) = strut_forces(masses, &gravity, &n, (&a1, &a2), &fn_i, fa_i);
            *fi = f;
            if joints {
                (*pi, *bi) = (p, b);
            }
        }
        if !out.f.iter().all(|d| d.re.is_finite()) {
            return Err(HexaError::NonFiniteResult {
                what: "actuator forces F",
            });
        }
        Ok(())
    }
}

/// The Coulomb torque of `dynamics::friction` on duals, for a ball outside its slip band
/// (`fade = 1`; the caller refuses a slip inside it): `mu = μ/√(1 + μ²)`.
fn ball_torque<const N: usize>(
    mu: f64,
    radius: f64,
    reaction: &V3<Dual<N>>,
    slip: &V3<Dual<N>>,
) -> V3<Dual<N>> {
    let zero = Dual::<N>::constant(0.0);
    let root = |x: Dual<N>| if x.re > 0.0 { x.sqrt() } else { zero };
    let s = *slip / slip.norm();
    let r_abs = reaction.norm();
    let r_perp = *reaction - s * reaction.dot(&s);
    let rho = r_perp.norm();
    let mu_r = r_abs * Dual::constant(mu);
    let f = if mu_r.re <= rho.re { mu_r } else { rho }; // eq. 100, and the clamp
    let normal = root((r_abs - f) * (r_abs + f));
    if !(rho.re > 0.0 && normal.re > 0.0) {
        return V3::zero();
    }
    let w = root((rho - f) * (rho + f));
    let force = (r_perp * f + s.cross(&r_perp) * w) * (f / (rho * rho));
    force.cross(reaction) * (Dual::constant(radius) / normal) // eq. 102: −R × F
}

/// Derivatives of inverse dynamics with joint friction (section 10), and of `l̇`, `l̈`, for the
/// linearisation: `(q, q̇, q̈)` all seeded (18 directions).
pub(crate) struct FrictionTangent {
    pub(crate) d_q: Matrix6,
    pub(crate) d_qd: Matrix6,
    pub(crate) d_qdd: Matrix6,
    pub(crate) ldot_q: Matrix6,
    pub(crate) ldot_qd: Matrix6,
    pub(crate) lddot_q: Matrix6,
    pub(crate) lddot_qd: Matrix6,
}

/// The most dual sweeps of the friction fixed point; each contracts the derivatives' error
/// as the `f64` iteration does its own (100- to 1000-fold on the default machine).
const FRICTION_SWEEPS: usize = 200;

/// The relative change of the derivatives below which a sweep that does not shrink it has
/// reached the rounding floor of the iteration (1e-14 is not always reachable: a state of the
/// SS machine stalls at 1.2e-14), and stops there.
const FRICTION_FLOOR: f64 = 1e-12;

/// [`FrictionTangent`] at `(q, q̇, q̈)`: the fixed point `τ = torques(reactions(τ))` iterated on
/// duals, plainly (no acceleration), from the frictionless reactions, until no derivative of
/// `F` changes by more than 1e-14 of the largest, or the changes stop shrinking below
/// [`FRICTION_FLOOR`] (rounding); [`HexaError::NotConverged`] after
/// [`FRICTION_SWEEPS`], or at once if a derivative is not finite. Plain iteration contracts
/// 100- to 1000-fold per sweep on the default machine, but where a reaction sits at the
/// clamp's edge (large `μ r`) it may not settle, where the `f64` fixed point, accelerated,
/// does. Refuses a ball whose slip is inside its slip band (see `drives::linearize`).
pub(crate) fn friction_tangent(
    m: &Machine,
    mp: &MassProperties,
    fr: &Friction,
    q: &Pose6,
    qd: &Vector6,
    qdd: &Vector6,
) -> Result<FrictionTangent> {
    check_finite("q", q)?;
    check_finite("qd", qd)?;
    check_finite("qdd", qdd)?;
    let mut k = Kinematics::<18>::zero();
    let j1t = k.update(m, mp, &seeded(q, 0), &seeded(qd, 6), &seeded(qdd, 12))?;
    let mu = fr.coefficient / fr.coefficient.hypot(1.0);
    // The balls: platform ends (not at SU) and base ends (not at US), and their slips.
    let mut balls = [(false, false); N_STRUTS];
    for (i, ball) in balls.iter_mut().enumerate() {
        let code = m.joints.get(i).copied().unwrap_or(JointCode::SS);
        let (Some(&wi), true) = (k.omega_i.get(i), fr.coefficient != 0.0) else {
            continue;
        };
        *ball = (code != JointCode::SU, code != JointCode::US);
        for (has, slip, end) in [(ball.0, wi - k.omega, "platform"), (ball.1, wi, "base")] {
            let speed = slip.norm().re;
            if has && !(speed >= fr.slip_band) {
                return Err(HexaError::InvalidArgument {
                    argument: "x",
                    message: alloc::format!(
                        "strut {i}'s {end} ball slips at {speed:e} rad/s, inside the friction \
                         slip band {:e} rad/s, where the Coulomb torque is regularised and not \
                         differentiable as the joint's: linearise without friction, or at a \
                         state where every ball slips faster",
                        fr.slip_band
                    ),
                });
            }
        }
    }
    let torques = |r: &DualReactions<18>| {
        let z3 = V3::zero();
        let (mut ta, mut tb) = ([z3; N_STRUTS], [z3; N_STRUTS]);
        let ends = ta.iter_mut().zip(tb.iter_mut()).zip(&balls);
        let slips = k.omega_i.iter().zip(r.platform.iter().zip(&r.base));
        for (((ta, tb), &(top, bottom)), (&wi, (rp, rb))) in ends.zip(slips) {
            if top {
                *ta = ball_torque(mu, fr.ball_radius, rp, &(wi - k.omega));
            }
            if bottom {
                *tb = ball_torque(mu, fr.ball_radius, rb, &wi);
            }
        }
        (ta, tb)
    };
    let mut r = DualReactions::zero();
    k.reactions(mp, m, &j1t, None, true, &mut r)?;
    let mut last = [[0.0; 18]; N_STRUTS];
    let (mut change, mut previous) = (f64::INFINITY, f64::INFINITY);
    for _ in 0..FRICTION_SWEEPS {
        let (ta, tb) = torques(&r);
        k.reactions(mp, m, &j1t, Some((&ta, &tb)), true, &mut r)?;
        let now: [[f64; 18]; N_STRUTS] = r.f.map(|d| d.eps);
        if !now.iter().flatten().all(|e| e.is_finite()) {
            return Err(HexaError::NotConverged {
                what: "derivatives of the joint friction fixed point (a derivative is not finite)",
                iterations: FRICTION_SWEEPS,
                residual: f64::NAN,
            });
        }
        let (mut delta, mut scale) = (0.0f64, 0.0f64);
        for (a, b) in now.iter().flatten().zip(last.iter().flatten()) {
            delta = delta.max((a - b).abs());
            scale = scale.max(a.abs());
        }
        last = now;
        change = delta / scale.max(f64::MIN_POSITIVE);
        // Converged, or at the rounding floor: there the changes are the sweep's own
        // rounding and stop shrinking at all (a slow geometric tail still shrinks, and goes
        // on).
        let stalled = change <= FRICTION_FLOOR && change >= previous;
        previous = change;
        if change <= 1e-14 || stalled {
            return Ok(FrictionTangent {
                d_q: block(&r.f, 0),
                d_qd: block(&r.f, 6),
                d_qdd: block(&r.f, 12),
                ldot_q: block(&k.ldot, 0),
                ldot_qd: block(&k.ldot, 6),
                lddot_q: block(&k.lddot, 0),
                lddot_qd: block(&k.lddot, 6),
            });
        }
    }
    Err(HexaError::NotConverged {
        what: "derivatives of the joint friction fixed point",
        iterations: FRICTION_SWEEPS,
        residual: change,
    })
}

/// The frictionless pass at `(q, q̇, q̈)` through the paper's strut kinematics and
/// reactions (eqs. 37–72) on duals, as the friction pass runs them: the tests hold the
/// closed form's derivatives to it.
#[cfg(test)]
pub(crate) fn tangent(
    m: &Machine,
    mp: &MassProperties,
    q: &[D; 6],
    qd: &[D; 6],
    qdd: &[D; 6],
) -> Result<Tangent> {
    let mut k = Kinematics::zero();
    let j1t = k.update(m, mp, q, qd, qdd)?;
    let mut r = DualReactions::zero();
    k.reactions(mp, m, &j1t, None, false, &mut r)?;
    Ok(Tangent {
        f: r.f,
        d_qdd: Matrix6::repeat(f64::NAN), // not on this route
        ldot: k.ldot,
        lddot: k.lddot,
    })
}

/// `M(q)` and the pose, for `∂q̈/∂F = M⁻¹ J⁻ᵀ` (eqs. 74, 76, 77).
fn mass_at(m: &Machine, mp: &MassProperties, q: &Pose6) -> Result<(Matrix6, Pose)> {
    let pose = Pose::new(m, q)?;
    Ok((mass_matrix_at(m, mp, &pose)?, pose))
}

/// `F` and `∂F/∂q`, `∂F/∂q̇`, `∂F/∂q̈` of frictionless inverse dynamics at `(q, q̇, q̈)`, exact to
/// rounding (see the module doc). Needs mass properties; the errors are those of
/// [`crate::dynamics::inverse_dynamics`], and [`HexaError::Singular`] where `J1⁻ᵀ` is
/// (eq. 68). Defined on the angle convention's singular set, as `F` is.
pub fn inverse_dynamics_derivatives(
    m: &Machine,
    q: &Pose6,
    qd: &Vector6,
    qdd: &Vector6,
) -> Result<InverseDynamicsDerivatives> {
    let mp = m.require_mass("inverse_dynamics_derivatives")?;
    let t = tangent_at(m, mp, q, qd, qdd)?;
    Ok(InverseDynamicsDerivatives {
        f: values(&t.f),
        d_q: check_result_matrix("dF/dq", block(&t.f, 0))?,
        d_qd: check_result_matrix("dF/dqd", block(&t.f, 6))?,
        d_qdd: check_result_matrix("dF/dqdd", t.d_qdd)?,
    })
}

/// `q̈` and `∂q̈/∂q`, `∂q̈/∂q̇`, `∂q̈/∂F` of frictionless forward dynamics at `(q, q̇, F)`, exact to
/// rounding: through inverse dynamics at the answer (see the module doc). Errors as
/// [`crate::dynamics::forward_dynamics`], and [`HexaError::Singular`] where `J1⁻ᵀ` is (eq. 68).
pub fn forward_dynamics_derivatives(
    m: &Machine,
    q: &Pose6,
    qd: &Vector6,
    f: &Vector6,
) -> Result<ForwardDynamicsDerivatives> {
    let qdd =
        crate::dynamics::forward_dynamics(m, q, qd, f, crate::dynamics::JointModel::Frictionless)?;
    let mp = m.require_mass("forward_dynamics_derivatives")?;
    let t = tangent_at(m, mp, q, qd, &qdd)?;
    let (mass, pose) = mass_at(m, mp, q)?;
    // ∂q̈/∂F = M⁻¹ J⁻ᵀ, and ∂q̈/∂x = −M⁻¹ J⁻ᵀ ∂F/∂x: never J⁻ᵀ's inverse.
    let chol = factor_mass(&pose, "mass matrix M(q)", &mass)?;
    let d_f = chol.solve(&pose.jacobian_inv().transpose());
    Ok(ForwardDynamicsDerivatives {
        qdd,
        d_q: check_result_matrix("dqdd/dq", -(d_f * block(&t.f, 0)))?,
        d_qd: check_result_matrix("dqdd/dqd", -(d_f * block(&t.f, 6)))?,
        d_f: check_result_matrix("dqdd/dF", d_f)?,
    })
}

#[cfg(test)]
mod tests;
