//! Rigid-body dynamics (sections 7–9): Newton–Euler inverse dynamics (eqs. 53–75), the
//! Cartesian form `τ = M(q) q̈ + N(q, q̇) + G(q)` (eq. 76) by the paper's unit-acceleration
//! method and by a direct, cheaper assembly, forward dynamics (eq. 77), the joint-space form
//! (eqs. 78–81), and the mechanical energy used to check them all by power balance.
//!
//! Sign conventions: `F_i` is the actuator force on part 1 along `n_i` (positive pushes the
//! platform away from the base); `τ = J⁻ᵀ F` (eq. 74) is the generalized force conjugate to
//! `q` (Euler angles, not ω).
//!
//! Everything here is frictionless; Coulomb friction in the spherical joints (section 10) is
//! `dynamics::friction`, built on these pieces, and `dynamics` chooses between them by the
//! joint model.

use crate::dynamics::joints::FrictionSolution;
use crate::error::{check_result, HexaError, Result};
use crate::kinematics::inverse::{jacobian_inv_dot, Accels, Pose, Rates};
use crate::kinematics::struts::{u_frames, StrutMotion, StrutOut, StrutTerm, UFrame};
use crate::math::blocks::Solve6;
use crate::math::lanes::{Lanes, V3};
use crate::math::linalg::Factored6;
use crate::model::machine::{JointCode, Machine, MassProperties};
use nalgebra::{Cholesky, U6};
#[cfg(not(feature = "std"))]
use num_traits::Float as _;

use crate::math::types::{Matrix3, Matrix6, PerStrut3, Pose6, Vector3, Vector6, N_STRUTS};

/// Intermediate quantities of the Newton–Euler solution at one state (eqs. 53–72, 111).
#[derive(Debug, Clone, PartialEq)]
pub struct InverseDynamicsDetails {
    /// Actuator forces `F` (eq. 72), N.
    pub f: Vector6,
    /// Generalized forces `τ = J⁻ᵀ F` (eqs. 74–75).
    pub tau: Vector6,
    /// Normal reaction components `F_iⁿ` of the platform on strut i (eq. 61), N, in W.
    pub f_normal: PerStrut3,
    /// Axial reaction magnitudes `f_iᵃ` (eq. 68), N: `F_iᵃ = f_iᵃ n_i`.
    pub f_axial: Vector6,
    /// U-joint reaction moments `M_i = m_i c_i` on strut i (eqs. 54, 60), N·m; zero for `SS`.
    pub u_moment: PerStrut3,
    /// Reaction force of the platform on strut i at `a_i`, `F_iⁿ + F_iᵃ`, N.
    pub reaction_platform: PerStrut3,
    /// Reaction force of the base on strut i at `b_i` (eq. 111), N.
    pub reaction_base: PerStrut3,
    /// Strut kinematics the solution was built on.
    pub motion: StrutMotion,
    /// The joint friction solution (section 10), when friction was asked for.
    pub friction: Option<FrictionSolution>,
}

/// The axisymmetric inertia of a strut about its COM, `I_aa n nᵀ + I_nn (I − n nᵀ)`
/// (appendix, eq. d), applied to `x` without forming the tensor (eq. e).
#[inline]
fn axisym(i_aa: f64, i_nn: f64, n: &Vector3, x: &Vector3) -> Vector3 {
    let xn = x.dot(n);
    n * (i_aa * xn) + (x - n * xn) * i_nn
}

/// The parts of Newton–Euler that do not depend on the joint friction torques: the strut
/// kinematics, each strut's moment `N_i` of eq. 57 without friction, and the platform's own
/// terms of `C` (eq. 69 without the strut reactions).
pub(crate) struct NeTerms {
    pub(crate) motion: StrutMotion,
    big_n: PerStrut3,
    c_top: Vector3,
    c_bot: Vector3,
}

/// Eq. 57 without friction: each strut's moment `N_i` about `b_i` of its parts' weights and
/// inertial forces, computed in the strut motion's pass.
pub(crate) struct Moments<'a> {
    mp: &'a MassProperties,
    gravity: Vector3,
    /// The two parts' inertias together, axial and normal (eq. d).
    i_aa: f64,
    i_nn: f64,
}

impl<'a> Moments<'a> {
    /// The moments of struts with the mass properties `mp` under `gravity`.
    #[inline(always)]
    pub(crate) fn new(mp: &'a MassProperties, gravity: &Vector3) -> Self {
        let (p1, p2) = (&mp.part1, &mp.part2);
        Moments {
            mp,
            gravity: *gravity,
            i_aa: p1.inertia_axial + p2.inertia_axial,
            i_nn: p1.inertia_normal + p2.inertia_normal,
        }
    }
}

impl StrutTerm for Moments<'_> {
    #[inline(always)]
    fn term<T: Lanes>(&self, code: JointCode, n: &V3<T>, l: T, o: &StrutOut<T>) -> V3<T> {
        let (p1, p2, s) = (&self.mp.part1, &self.mp.part2, T::splat);
        let (i_aa, i_nn) = (self.i_aa, self.i_nn);
        let g = V3::splat(&self.gravity);
        let d1 = l - s(p1.com_distance);
        // With the gyroscopic term ω_i × (I ω_i) (docs/model.md, corrections; eq. 59 for
        // axisymmetric parts). With I = I_nn 1 + (I_aa − I_nn) n nᵀ (eq. d), I α = I_nn α +
        // (I_aa − I_nn) (α·n) n and ω × I ω = (I_aa − I_nn) (ω·n) ω × n: both vanish on an
        // S-S strut, which does not spin about its axis (eq. 49).
        let forces = (o.a1 - g) * (s(p1.mass) * d1) + (o.a2 - g) * s(p2.mass * p2.com_distance);
        let big_n = n.cross(&forces) + o.alpha * s(i_nn);
        if code == JointCode::SS {
            return big_n;
        }
        let axial = s(i_aa - i_nn);
        big_n + (*n * (axial * o.alpha.dot(n)) + o.omega.cross(n) * (axial * o.omega.dot(n)))
    }
}

/// The reactions and forces of Newton–Euler for given joint friction torques.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Reactions {
    pub(crate) f: Vector6,
    pub(crate) f_normal: PerStrut3,
    pub(crate) f_axial: Vector6,
    pub(crate) u_moment: PerStrut3,
    pub(crate) platform: PerStrut3,
    pub(crate) base: PerStrut3,
}

impl NeTerms {
    /// All zero: a workspace for [`NeTerms::update`].
    pub(crate) const ZERO: NeTerms = NeTerms {
        motion: StrutMotion::ZERO,
        big_n: [Vector3::new(0.0, 0.0, 0.0); N_STRUTS],
        c_top: Vector3::new(0.0, 0.0, 0.0),
        c_bot: Vector3::new(0.0, 0.0, 0.0),
    };

    /// The terms at the state `(pose, rates, accels)`, in place: a caller keeps them in its
    /// workspace, since returned by value they are copied (with the strut motion, 1.2 KB).
    /// On an error the entries are unspecified.
    #[inline(always)]
    pub(crate) fn update(
        &mut self,
        m: &Machine,
        mp: &MassProperties,
        pose: &Pose,
        rates: &Rates,
        accels: &Accels,
        gravity: &Vector3,
    ) -> Result<()> {
        let NeTerms {
            motion,
            big_n,
            c_top,
            c_bot,
        } = self;
        let moments = Moments::new(mp, gravity);
        let com = (mp.part1.com_distance, mp.part2.com_distance);
        motion.update_with(m, pose, rates, accels, com, &moments, big_n)?;
        let rbar = pose.rot * mp.platform_com;
        let ip = pose.rot * mp.platform_inertia * pose.rot.transpose(); // eq. 67
        let v = |x: &Vector3| V3::from(x);
        let (top, bot) = platform_terms(
            mp.platform_mass,
            &v(gravity),
            &v(&rbar),
            &v(&accels.qdd.xyz()),
            &v(&rates.omega),
            &v(&accels.alpha),
            |x| V3::from(&(ip * Vector3::from(*x))),
        );
        (*c_top, *c_bot) = (top.into(), bot.into());
        Ok(())
    }
}

/// The platform's own terms of `C` (eqs. 63–69 without the struts): `(C_top, C_bot)`, the
/// force `m (g − ẍ_G)` and its moment about the platform point, `r̄ × m (g − ẍ_G) − I_P α −
/// ω × I_P ω`, with `ẍ_G` from eq. 65 and `ip(v)` the platform's inertia in W times `v`
/// (eq. 67). Written once over [`Lanes`]: the `f64` solve and its dual derivatives share it.
#[inline(always)]
pub(crate) fn platform_terms<T: Lanes>(
    mass: f64,
    gravity: &V3<T>,
    rbar: &V3<T>,
    xdd: &V3<T>,
    w: &V3<T>,
    alpha: &V3<T>,
    ip: impl Fn(&V3<T>) -> V3<T>,
) -> (V3<T>, V3<T>) {
    let xg_dd = *xdd + alpha.cross(rbar) + w.cross(&w.cross(rbar)); // eq. 65
    let mass = T::splat(mass);
    let top = *gravity * mass - xg_dd * mass;
    let bot = rbar.cross(gravity) * mass - rbar.cross(&xg_dd) * mass - ip(alpha) - w.cross(&ip(w));
    (top, bot)
}

/// Eqs. 60–61 for one strut with joints `code`: the U joint's moment `m_i` about `c_i` (it
/// carries the axial part of `N_i`; an S-S strut carries none) and the normal force `F_i^n`
/// of the platform on the strut, from `N_i` with any friction torques taken off.
#[inline(always)]
pub(crate) fn strut_reaction<T: Lanes>(
    code: JointCode,
    big_n: &V3<T>,
    (n, l): (&V3<T>, T),
    (c, n_dot_c): (&V3<T>, T),
) -> (T, V3<T>) {
    let mi = if code == JointCode::SS {
        T::splat(0.0)
    } else {
        big_n.dot(n) / n_dot_c
    };
    (mi, (*big_n - *c * mi).cross(n) * (T::splat(1.0) / l))
}

/// Eqs. 70–72 and 111 for one strut: `F_i` from the axial force `f_i^a` (eq. 68) and the
/// reactions at its platform and base joints, from part 1's and part 2's accelerations and
/// the normal force.
#[inline(always)]
pub(crate) fn strut_forces<T: Lanes>(
    (m1, m2): (f64, f64),
    gravity: &V3<T>,
    n: &V3<T>,
    (a1, a2): (&V3<T>, &V3<T>),
    normal: &V3<T>,
    fa: T,
) -> (T, V3<T>, V3<T>) {
    let (m1, m2) = (T::splat(m1), T::splat(m2));
    let f = m1 * (*a1 - *gravity).dot(n) - fa;
    let platform = *normal + *n * fa;
    let base = *a1 * m1 + *a2 * m2 - platform - *gravity * (m1 + m2);
    (f, platform, base)
}

/// Eqs. 60–72 and 111 with the friction torques `tau_a`, `tau_b` on each strut at its
/// platform and base ball: both are subtracted from `N_i` (eq. 57) and `Σ τ_ai` from the
/// moment half of `C` (eqs. 64, 69, 109). Zero torques give the frictionless solution to
/// the bit (`x − 0 = x`).
// Inlined, so that the caller's frame holds the result: returned by value through a
// `Result`, it is otherwise copied (a tenth of a Newton–Euler solve, by instruction count).
#[inline(always)]
pub(crate) fn ne_reactions(
    m: &Machine,
    mp: &MassProperties,
    pose: &Pose,
    terms: &NeTerms,
    j1t: &Solve6,
    gravity: &Vector3,
    tau_a: &PerStrut3,
    tau_b: &PerStrut3,
) -> Result<Reactions> {
    let motion = &terms.motion;
    let mut f_normal = [Vector3::zeros(); N_STRUTS];
    let mut u_moment = [Vector3::zeros(); N_STRUTS];
    let mut sum_fn = Vector3::zeros();
    let mut sum_r_fn = Vector3::zeros();
    let mut sum_m_platform = Vector3::zeros();
    let mut sum_tau_a = Vector3::zeros();
    // By index, not by a zip of the eight arrays: the zip costs 4 % of a friction solve, which
    // runs this once per iteration. Every per-strut array has N_STRUTS entries: none is skipped.
    for i in 0..N_STRUTS {
        let (Some(&code), Some(frame), Some(&n), Some(&l), Some(&r)) = (
            m.joints.get(i),
            motion.frames.get(i),
            pose.n.get(i),
            pose.l.get(i),
            pose.r.get(i),
        ) else {
            continue;
        };
        let (Some(&big_n), Some(&ta), Some(&tb)) = (terms.big_n.get(i), tau_a.get(i), tau_b.get(i))
        else {
            continue;
        };
        let big_n = V3::from(&(big_n - ta - tb));
        let c = frame.c;
        let (mi, normal) = strut_reaction(
            code,
            &big_n,
            (&V3::from(&n), l),
            (&V3::from(&c), frame.n_dot_c),
        );
        let (moment, normal) = (c * mi, Vector3::from(normal));
        if let (Some(u), Some(f)) = (u_moment.get_mut(i), f_normal.get_mut(i)) {
            (*u, *f) = (moment, normal);
        }
        sum_fn += normal;
        sum_r_fn += r.cross(&normal);
        // Eqs. 64, 69: only a U joint at the platform end passes M_i to the platform.
        if code == JointCode::SU {
            sum_m_platform += moment;
        }
        sum_tau_a += ta;
    }
    let c_top = terms.c_top - sum_fn;
    let c_bot = terms.c_bot - sum_r_fn - sum_m_platform - sum_tau_a;
    let c_vec = Vector6::new(c_top.x, c_top.y, c_top.z, c_bot.x, c_bot.y, c_bot.z);
    // Eq. 68: solve (J1⁻¹)ᵀ fᵃ = C.
    let f_axial = j1t.solve(&c_vec);
    let mut f = Vector6::zeros();
    let mut platform = [Vector3::zeros(); N_STRUTS];
    let mut base = [Vector3::zeros(); N_STRUTS];
    let masses = (mp.part1.mass, mp.part2.mass);
    let g = V3::from(gravity);
    let out = f
        .as_mut_slice()
        .iter_mut()
        .zip(platform.iter_mut())
        .zip(base.iter_mut());
    let parts = motion.a1.iter().zip(&motion.a2);
    let struts = pose.n.iter().zip(f_axial.as_slice()).zip(&f_normal);
    for (((fi, platform), base), ((&a1, &a2), ((&n, &fa), &fnormal))) in out.zip(parts.zip(struts))
    {
        let v = |x: &Vector3| V3::from(x);
        let (f, p, b) = strut_forces(masses, &g, &v(&n), (&v(&a1), &v(&a2)), &v(&fnormal), fa);
        (*fi, *platform, *base) = (f, p.into(), b.into());
    }
    // The J1⁻ᵀ pivots were checked when it was factorised, so a non-finite F can only come
    // from overflow in inputs far outside any physical range.
    let f = check_result("actuator forces F", f)?;
    Ok(Reactions {
        f,
        f_normal,
        f_axial,
        u_moment,
        platform,
        base,
    })
}

pub(crate) const NO_TORQUES: PerStrut3 = [Vector3::new(0.0, 0.0, 0.0); N_STRUTS];

impl InverseDynamicsDetails {
    pub(crate) fn assemble(
        pose: &Pose,
        r: Reactions,
        motion: StrutMotion,
        friction: Option<FrictionSolution>,
    ) -> Result<Self> {
        let tau = check_result("generalized forces tau", pose.jacobian_inv().tr_mul(&r.f))?;
        Ok(InverseDynamicsDetails {
            f: r.f,
            tau,
            f_normal: r.f_normal,
            f_axial: r.f_axial,
            u_moment: r.u_moment,
            reaction_platform: r.platform,
            reaction_base: r.base,
            motion,
            friction,
        })
    }
}

/// Newton–Euler with an explicit gravity vector and a factorised `J1⁻ᵀ`, so that the
/// unit-acceleration mass matrix can reuse both across its six calls.
fn newton_euler(
    m: &Machine,
    mp: &MassProperties,
    pose: &Pose,
    rates: &Rates,
    accels: &Accels,
    j1t: &Solve6,
    gravity: &Vector3,
) -> Result<InverseDynamicsDetails> {
    let mut terms = NeTerms::ZERO;
    terms.update(m, mp, pose, rates, accels, gravity)?;
    let r = ne_reactions(m, mp, pose, &terms, j1t, gravity, &NO_TORQUES, &NO_TORQUES)?;
    InverseDynamicsDetails::assemble(pose, r, terms.motion, None)
}

pub(crate) fn factor_j1t(pose: &Pose) -> Result<Solve6> {
    Solve6::of_transpose(&pose.j1inv, "J1^-T (eq. 68)")
}

/// Newton–Euler inverse dynamics with all intermediate quantities (eqs. 53–72, 111); the
/// mass properties are `method`'s to name when missing.
pub(crate) fn details(
    m: &Machine,
    q: &Pose6,
    qd: &Vector6,
    qdd: &Vector6,
    method: &'static str,
) -> Result<InverseDynamicsDetails> {
    id_details(m, m.require_mass(method)?, q, qd, qdd)
}

/// `F` of [`details`], bit for bit, without its details.
pub(crate) fn forces(
    m: &Machine,
    q: &Pose6,
    qd: &Vector6,
    qdd: &Vector6,
    method: &'static str,
) -> Result<Vector6> {
    let mp = m.require_mass(method)?;
    let pose = Pose::new(m, q)?;
    let rates = Rates::new(&pose, qd)?;
    let accels = Accels::new(&pose, &rates, qdd)?;
    forces_at(m, mp, &pose, &rates, &accels)
}

fn id_details(
    m: &Machine,
    mp: &MassProperties,
    q: &Pose6,
    qd: &Vector6,
    qdd: &Vector6,
) -> Result<InverseDynamicsDetails> {
    let pose = Pose::new(m, q)?;
    let rates = Rates::new(&pose, qd)?;
    let accels = Accels::new(&pose, &rates, qdd)?;
    newton_euler_at(m, mp, &pose, &rates, &accels)
}

/// Newton–Euler at a state whose kinematics the caller already has (the coupled system and
/// the feed-forward compute them for their own use too).
pub(crate) fn newton_euler_at(
    m: &Machine,
    mp: &MassProperties,
    pose: &Pose,
    rates: &Rates,
    accels: &Accels,
) -> Result<InverseDynamicsDetails> {
    newton_euler(m, mp, pose, rates, accels, &factor_j1t(pose)?, &m.gravity)
}

/// The reactions of Newton–Euler alone at a state whose kinematics the caller has, without
/// assembling [`InverseDynamicsDetails`]: for the callers that want only `F` (the
/// feed-forward's five torques per sample), whose copies of the strut motion would
/// otherwise be a fifth of their cost.
fn reactions_at(
    m: &Machine,
    mp: &MassProperties,
    pose: &Pose,
    rates: &Rates,
    accels: &Accels,
) -> Result<Reactions> {
    let mut terms = NeTerms::ZERO;
    terms.update(m, mp, pose, rates, accels, &m.gravity)?;
    let j1t = factor_j1t(pose)?;
    ne_reactions(
        m,
        mp,
        pose,
        &terms,
        &j1t,
        &m.gravity,
        &NO_TORQUES,
        &NO_TORQUES,
    )
}

/// `F` of [`newton_euler_at`], bit for bit, without its details.
pub(crate) fn forces_at(
    m: &Machine,
    mp: &MassProperties,
    pose: &Pose,
    rates: &Rates,
    accels: &Accels,
) -> Result<Vector6> {
    Ok(reactions_at(m, mp, pose, rates, accels)?.f)
}

/// `τ = J⁻ᵀ F` (eq. 74) of [`newton_euler_at`], to rounding, without its details and
/// without solving eq. 68: see [`projected_forces`].
pub(crate) fn generalized_forces_at(
    m: &Machine,
    mp: &MassProperties,
    pose: &Pose,
    rates: &Rates,
    accels: &Accels,
) -> Result<Vector6> {
    let mut terms = NeTerms::ZERO;
    terms.update(m, mp, pose, rates, accels, &m.gravity)?;
    projected_forces(m, mp, pose, &terms, &m.gravity)
}

/// `τ = J⁻ᵀ F` from the Newton–Euler terms, without `fᵃ`: eq. 72 is `F = φ − fᵃ` with
/// `φ_i = m1 (a1_i − g) · n_i`, and eq. 68 `J1⁻ᵀ fᵃ = C`, so `τ = J2⁻ᵀ J1⁻ᵀ F =
/// J2⁻ᵀ (J1⁻ᵀ φ − C)`: the platform's balance with each strut's force `φ_i n_i + F_iⁿ`
/// at `a_i` (and, for SU, its U moment), no 6×6 solve. The same numbers as the solve to
/// rounding, and well conditioned where `J1⁻¹` is not.
// Inlined, so that the caller's frame holds the result (see `ne_terms`).
#[inline(always)]
fn projected_forces(
    m: &Machine,
    mp: &MassProperties,
    pose: &Pose,
    terms: &NeTerms,
    gravity: &Vector3,
) -> Result<Vector6> {
    let motion = &terms.motion;
    let m1 = mp.part1.mass;
    let mut top = -terms.c_top;
    let mut bot = -terms.c_bot;
    let joints = m.joints.iter().zip(&motion.frames);
    let geometry = joints.zip(pose.n.iter().zip(pose.l.as_slice().iter()).zip(&pose.r));
    for (((&code, frame), ((&n, &l), &r)), (&big_n, &a1)) in
        geometry.zip(terms.big_n.iter().zip(&motion.a1))
    {
        let c = frame.c;
        // Eqs. 60–61, as in `ne_reactions`.
        let mi = if code == JointCode::SS {
            0.0
        } else {
            big_n.dot(&n) / frame.n_dot_c
        };
        let f_normal = (big_n - c * mi).cross(&n) * (1.0 / l);
        let fi = f_normal + n * (m1 * (a1 - gravity).dot(&n));
        top += fi;
        bot += r.cross(&fi);
        // Eqs. 64, 69: a U joint at the platform end passes M_i to the platform.
        if code == JointCode::SU {
            bot += c * mi;
        }
    }
    let bot = pose.omega_map.tr_mul(&bot);
    check_result(
        "generalized forces tau",
        Vector6::new(top.x, top.y, top.z, bot.x, bot.y, bot.z),
    )
}

/// The coupled system's mass matrix `M + added J⁻ᵀ J⁻¹` (eq. 90, `added = M_a/K_a`) and its
/// `h = τ(q, q̇, 0)` at a state whose kinematics at `q̈ = 0` the caller has: the U-joint
/// frames are found once for both.
// Inlined, so that the caller's frame holds the result (see `ne_terms`).
#[inline(always)]
pub(crate) fn mass_and_bias_at(
    m: &Machine,
    mp: &MassProperties,
    pose: &Pose,
    rates: &Rates,
    at_rest: &Accels,
    added: f64,
) -> Result<(Matrix6, Vector6)> {
    let mut terms = NeTerms::ZERO;
    terms.update(m, mp, pose, rates, at_rest, &m.gravity)?;
    let h = projected_forces(m, mp, pose, &terms, &m.gravity)?;
    let mass = mass_matrix_with(m, mp, pose, &terms.motion.frames, added)?;
    Ok((mass, h))
}

/// Bias forces `h(q, q̇) = N(q, q̇) + G(q) = τ(q, q̇, 0)` (section 8).
pub fn bias_forces(m: &Machine, q: &Pose6, qd: &Vector6) -> Result<Vector6> {
    Ok(id_details(m, m.require_mass("bias_forces")?, q, qd, &Vector6::zeros())?.tau)
}

/// Gravity forces `G(q) = τ(q, 0, 0)`.
pub fn gravity_forces(m: &Machine, q: &Pose6) -> Result<Vector6> {
    let mp = m.require_mass("gravity_forces")?;
    Ok(id_details(m, mp, q, &Vector6::zeros(), &Vector6::zeros())?.tau)
}

/// `M(q)` by the paper's method (section 8): column k is `τ(q, 0, e_k)` with gravity off.
/// Six Newton–Euler calls (sharing one pose and one factorisation); kept as the reference
/// for [`mass_matrix`].
pub fn mass_matrix_unit_accel(m: &Machine, q: &Pose6) -> Result<Matrix6> {
    let mp = m.require_mass("mass_matrix")?;
    let pose = Pose::new(m, q)?;
    let rates = Rates::new(&pose, &Vector6::zeros())?;
    let j1t = factor_j1t(&pose)?;
    let mut out = Matrix6::zeros();
    for (k, mut column) in out.column_iter_mut().enumerate() {
        let mut unit = Vector6::zeros();
        for (i, x) in unit.as_mut_slice().iter_mut().enumerate() {
            if i == k {
                *x = 1.0;
            }
        }
        let accels = Accels::new(&pose, &rates, &unit)?;
        let d = newton_euler(m, mp, &pose, &rates, &accels, &j1t, &Vector3::zeros())?;
        column.copy_from(&d.tau);
    }
    crate::error::check_result_matrix("mass matrix M(q)", out)
}

/// `M(q)` assembled directly from the bodies' kinetic energy, `T = ½ q̇ᵀ M q̇`:
/// `M = J2⁻ᵀ M_x J2⁻¹`, where in twist coordinates `t = (ẋ, ω)` each strut's rotation about
/// `b_i` and part 1's slide along it give `½ a_i |ȧ_i|² + ½ (m1 − a_i) l̇_i² + ½ I_aa s_i²`:
/// `ȧ_i = [I, −[r_i]×] t` the velocity of `a_i`, `l̇_i = n_i · ȧ_i`, `a_i = I_e / l_i²` with
/// `I_e = I_nn1 + I_nn2 + m1 (l_i − l1)² + m2 l2²` the strut's inertia about `b_i` normal to
/// it, and `s_i` its spin about its own axis, which a U joint fixes and an S-S strut does not
/// have (eq. 49). So `M_x` is, for each strut, a 3×3 weight on `ȧ_i` (a point mass `a_i` at
/// `r_i`, `m1 − a_i` along `n_i`, the U joint's spin), and the platform's mass at `r̄` with
/// its inertia `I_p`. About a ninth of the cost of [`mass_matrix_unit_accel`] (instructions);
/// the two agree to rounding.
pub fn mass_matrix(m: &Machine, q: &Pose6) -> Result<Matrix6> {
    let mp = m.require_mass("mass_matrix")?;
    let pose = Pose::new(m, q)?;
    mass_matrix_at(m, mp, &pose)
}

pub(crate) fn mass_matrix_at(m: &Machine, mp: &MassProperties, pose: &Pose) -> Result<Matrix6> {
    mass_matrix_with(m, mp, pose, &u_frames(m, pose)?, 0.0)
}

/// `Σ A_iᵀ S_i A_i` over points `r_i` with symmetric 3×3 weights `S_i`, where
/// `A_i = [I, −[r_i]×]` maps the twist `(ẋ, ω)` to the point's velocity `ẋ − r_i × ω`: the
/// blocks `Σ S_i`, `−Σ S_i [r_i]×` and `Σ [r_i]×ᵀ S_i [r_i]×`, without forming any 6×6
/// `A_iᵀ S_i A_i`. Symmetric blocks as `(xx, xy, xz, yy, yz, zz)`, the other row-major.
#[derive(Default)]
struct PointSum {
    s00: [f64; 6],
    s01: [f64; 9],
    s11: [f64; 6],
}

impl PointSum {
    #[inline(always)]
    fn add(&mut self, s: &[f64; 6], r: &Vector3) {
        let (x, y, z) = (r.x, r.y, r.z);
        let [sxx, sxy, sxz, syy, syz, szz] = *s;
        // X = S [r]×: the 01 block is −X, the 11 block −[r]× X.
        let xm = [
            sxy * z - sxz * y,
            sxz * x - sxx * z,
            sxx * y - sxy * x,
            syy * z - syz * y,
            syz * x - sxy * z,
            sxy * y - syy * x,
            syz * z - szz * y,
            szz * x - sxz * z,
            sxz * y - syz * x,
        ];
        let y11 = [
            z * xm[3] - y * xm[6],
            z * xm[4] - y * xm[7],
            z * xm[5] - y * xm[8],
            x * xm[7] - z * xm[1],
            x * xm[8] - z * xm[2],
            y * xm[2] - x * xm[5],
        ];
        for ((s00, s11), (&s, &y11)) in self
            .s00
            .iter_mut()
            .zip(&mut self.s11)
            .zip(s.iter().zip(&y11))
        {
            *s00 += s;
            *s11 += y11;
        }
        for (s01, &xm) in self.s01.iter_mut().zip(&xm) {
            *s01 -= xm;
        }
    }
}

/// The symmetric 3×3 stored as `(xx, xy, xz, yy, yz, zz)`.
#[inline(always)]
fn sym3(s: &[f64; 6]) -> Matrix3 {
    let [xx, xy, xz, yy, yz, zz] = *s;
    Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz)
}

/// The symmetric 3×3 of the upper triangle of `a`.
#[inline(always)]
fn upper_symmetric(a: &Matrix3) -> Matrix3 {
    Matrix3::new(
        a.m11, a.m12, a.m13, a.m12, a.m22, a.m23, a.m13, a.m23, a.m33,
    )
}

/// `M(q) + added J⁻ᵀ J⁻¹` (see [`mass_matrix`]) with the U-joint frames at `pose`: an axial
/// mass `added` on every strut's part 1 (the drives' `M_a/K_a` of eq. 90) only changes its
/// `m1` in `S_i` below. Exactly symmetric (the upper triangle is computed and mirrored).
///
/// Each strut's `a_i |ȧ_i|² + (m1 − a_i) l̇_i² + I_aa s_i²` (see [`mass_matrix`]) is
/// `ȧ_iᵀ S_i ȧ_i` with `S_i = a_i I + (m1 − a_i) n_i n_iᵀ + I_aa p_i p_iᵀ` (`l̇_i = n_i · ȧ_i`),
/// plus, for SU, the terms of the platform's spin in `s_i`. With a U joint
/// `s_i = p_i · ȧ_i + [SU] e_i · ω`, `p_i = k (n_i × c_i) / l_i`, `e_i = k c_i`,
/// `k = 1/(n_i · c_i)`: from `ω_i = n_i × ȧ_i / l_i + s_i n_i` and the joint's
/// `ω_i · c_i = 0` (US) or `(ω_i − ω) · c_i = 0` (SU); an S-S strut does not spin about its
/// axis (eq. 49).
// Inlined, so that the caller's frame holds the result (see `ne_terms`).
#[inline(always)]
pub(crate) fn mass_matrix_with(
    m: &Machine,
    mp: &MassProperties,
    pose: &Pose,
    frames: &[UFrame; N_STRUTS],
    added: f64,
) -> Result<Matrix6> {
    let (p1, p2) = (&mp.part1, &mp.part2);
    let i_aa = p1.inertia_axial + p2.inertia_axial;
    let i_n = p1.inertia_normal + p2.inertia_normal + p2.mass * p2.com_distance * p2.com_distance;
    let m1 = p1.mass + added;
    let mut sum = PointSum::default();
    // The platform's mass at r̄ (its inertia about r̄ joins below).
    let rbar = pose.rot * mp.platform_com;
    let mass = mp.platform_mass;
    sum.add(&[mass, 0.0, 0.0, mass, 0.0, mass], &rbar);
    let geometry = pose.n.iter().zip(pose.l.as_slice().iter()).zip(&pose.r);
    for ((&code, f), ((&n, &l), &r)) in m.joints.iter().zip(frames).zip(geometry) {
        let d1 = l - p1.com_distance;
        let a = (i_n + p1.mass * d1 * d1) / (l * l);
        let bn = n * (m1 - a);
        let (p, ip) = if code == JointCode::SS {
            (Vector3::zeros(), Vector3::zeros())
        } else {
            let k = 1.0 / f.n_dot_c;
            let p = n.cross(&f.c) * (k / l);
            let ip = p * i_aa;
            if code == JointCode::SU {
                // The platform's spin in s_i: I_aa p eᵀ in the 01 block and
                // I_aa (q eᵀ + e qᵀ + e eᵀ) in the 11 block, q = r × p.
                let e = f.c * k;
                let q = r.cross(&p);
                let qe = (q + e) * i_aa;
                let iq = q * i_aa;
                for (row, &ipu) in sum.s01.chunks_exact_mut(3).zip(ip.as_slice()) {
                    for (x, &ev) in row.iter_mut().zip(e.as_slice()) {
                        *x += ipu * ev;
                    }
                }
                // The upper triangle (u, v) of iq eᵀ + e qeᵀ, in the order of `s11`.
                let upper = [
                    iq.x * e.x + e.x * qe.x,
                    iq.x * e.y + e.x * qe.y,
                    iq.x * e.z + e.x * qe.z,
                    iq.y * e.y + e.y * qe.y,
                    iq.y * e.z + e.y * qe.z,
                    iq.z * e.z + e.z * qe.z,
                ];
                for (x, d) in sum.s11.iter_mut().zip(upper) {
                    *x += d;
                }
            }
            (p, ip)
        };
        let s = [
            a + bn.x * n.x + ip.x * p.x,
            bn.x * n.y + ip.x * p.y,
            bn.x * n.z + ip.x * p.z,
            a + bn.y * n.y + ip.y * p.y,
            bn.y * n.z + ip.y * p.z,
            a + bn.z * n.z + ip.z * p.z,
        ];
        sum.add(&s, &r);
    }
    // The platform's own inertia about its COM in W (eq. 67).
    let ip = pose.rot * mp.platform_inertia * pose.rot.transpose();
    let m11 = sym3(&sum.s11) + upper_symmetric(&ip);
    let [a, b, c, d, e, f, g, h, i] = sum.s01; // row-major
    let m01 = Matrix3::new(a, b, c, d, e, f, g, h, i);
    // M = J2⁻ᵀ M_x J2⁻¹ with J2⁻¹ = diag(I, T): only the blocks touching ω change.
    let t = &pose.omega_map;
    let b01 = m01 * t;
    let b11 = t.tr_mul(&(m11 * t));
    let mut out = Matrix6::zeros();
    out.fixed_view_mut::<3, 3>(0, 0).copy_from(&sym3(&sum.s00));
    out.fixed_view_mut::<3, 3>(0, 3).copy_from(&b01);
    out.fixed_view_mut::<3, 3>(3, 0).copy_from(&b01.transpose());
    out.fixed_view_mut::<3, 3>(3, 3)
        .copy_from(&upper_symmetric(&b11));
    // Strut lengths beyond ~1e150 m overflow m1 l² (inputs far outside any physical range).
    crate::error::check_result_matrix("mass matrix M(q)", out)
}

/// `q̈ = M⁻¹ (rhs − h)` (eq. 77) by Cholesky, for the generalized forces `rhs(pose)` (`τ`,
/// or `J⁻ᵀ F`, eq. 74).
///
/// Errors with [`HexaError::Singular`] when `M` is not numerically positive definite (which
/// happens only on the angle convention's singular set, e.g. `sin theta = 0` for z-x-z, where
/// `M` loses rank).
pub(crate) fn forward(
    m: &Machine,
    q: &Pose6,
    qd: &Vector6,
    rhs: impl FnOnce(&Pose) -> Vector6,
    method: &'static str,
) -> Result<Vector6> {
    let mp = m.require_mass(method)?;
    let pose = Pose::new(m, q)?;
    let (mass, h) = mass_and_bias(m, mp, &pose, &Rates::new(&pose, qd)?)?;
    let tau = rhs(&pose);
    solve_mass(&pose, &mass, &(tau - h))
}

/// `M(q)` and `h(q, q̇)` at `pose`, with the per-state kinematics (rates, the U-joint frames,
/// the strut motion) built once for both: the same numbers, bit for bit, as
/// [`mass_matrix_at`] and [`bias_at`].
#[inline(always)]
pub(crate) fn mass_and_bias(
    m: &Machine,
    mp: &MassProperties,
    pose: &Pose,
    rates: &Rates,
) -> Result<(Matrix6, Vector6)> {
    let at_rest = Accels::new(pose, rates, &Vector6::zeros())?;
    mass_and_bias_at(m, mp, pose, rates, &at_rest, 0.0)
}

pub(crate) fn bias_at(
    m: &Machine,
    mp: &MassProperties,
    pose: &Pose,
    qd: &Vector6,
) -> Result<Vector6> {
    let rates = Rates::new(pose, qd)?;
    let accels = Accels::new(pose, &rates, &Vector6::zeros())?;
    generalized_forces_at(m, mp, pose, &rates, &accels)
}

/// `|det T|` below which a mass matrix that fails its test is said to be near the angle
/// convention's singular set. A valid machine's mass matrix in (ẋ, ω) is positive definite
/// (the platform's mass and inertia are), so in angle rates only T can take its rank.
const NEAR_FORMULATION: f64 = 1e-3;

/// The name of a mass matrix that failed near the angle convention's singular set.
fn near_the_set(what: &'static str) -> &'static str {
    match what {
        "mass matrix M(q)" => {
            "mass matrix M(q), ill-conditioned near the angle convention's singular set \
             (the Euler-rate map T nearly singular)"
        }
        "coupled mass matrix M + (M_a/K_a) J^-T J^-1 (eq. 90)" => {
            "coupled mass matrix M + (M_a/K_a) J^-T J^-1 (eq. 90), ill-conditioned near the \
             angle convention's singular set (the Euler-rate map T nearly singular)"
        }
        other => other,
    }
}

/// Smallest accepted ratio of the smallest to the largest diagonal entry of the Cholesky
/// factor of `M`, squared (a cheap proxy for its reciprocal condition number).
pub const MASS_RCOND_MIN: f64 = 1e-14;

fn solve_mass(pose: &Pose, mass: &Matrix6, rhs: &Vector6) -> Result<Vector6> {
    check_result(
        "accelerations qdd",
        factor_mass(pose, "mass matrix M(q)", mass)?.solve(rhs),
    )
}

/// The Cholesky factor of a mass matrix in angle rates at `pose` (`what` names it). A
/// failure on the angle convention's singular set is reported as that: such a matrix loses
/// rank there because `T` does, and "singular mass matrix" would send the user to the mass
/// properties.
pub(crate) fn factor_mass(
    pose: &Pose,
    what: &'static str,
    mass: &Matrix6,
) -> Result<Cholesky<f64, U6>> {
    factor_spd(what, mass).map_err(|e| {
        let margin = pose
            .seq
            .formulation_margin(&crate::kinematics::inverse::angles_of(&pose.q));
        if margin < crate::kinematics::singularity::FORMULATION_MARGIN_MIN {
            HexaError::Singular {
                what: "Euler-rate map T (the angle convention's singular set, where the \
                       mass matrix in angle rates is singular)",
                measure: margin,
                threshold: crate::kinematics::singularity::FORMULATION_MARGIN_MIN,
            }
        } else if margin < NEAR_FORMULATION {
            // Just off the set the matrix is still ill-conditioned as |det T|², and its test
            // can fail before T's: say both.
            match e {
                HexaError::Singular {
                    what,
                    measure,
                    threshold,
                } => HexaError::Singular {
                    what: near_the_set(what),
                    measure,
                    threshold,
                },
                other => other,
            }
        } else {
            e
        }
    })
}

/// The Cholesky factor of a symmetric positive-definite `A`, or [`HexaError::Singular`]
/// naming it (`what`) when it is not numerically positive definite.
pub(crate) fn factor_spd(what: &'static str, mass: &Matrix6) -> Result<Cholesky<f64, U6>> {
    let singular = |measure: f64| HexaError::Singular {
        what,
        measure,
        threshold: MASS_RCOND_MIN,
    };
    let chol = mass.cholesky().ok_or_else(|| singular(0.0))?;
    let d = chol.l_dirty().diagonal();
    let ratio = (d.min() / d.max()).powi(2);
    if !(ratio >= MASS_RCOND_MIN) {
        return Err(singular(if ratio.is_nan() { 0.0 } else { ratio }));
    }
    Ok(chol)
}

/// The joint-space form `M_j l̈ + N_j + G_j = F` (eqs. 78–81).
#[derive(Debug, Clone, PartialEq)]
pub struct JointSpaceDynamics {
    /// `M_j = Jᵀ M J` (eq. 79), kg.
    pub mj: Matrix6,
    /// `N_j = Jᵀ N − Jᵀ M J (dJ⁻¹/dt) q̇` (eq. 80), N.
    pub nj: Vector6,
    /// `G_j = Jᵀ G` (eq. 81), N.
    pub gj: Vector6,
}

/// Joint-space dynamics at `(q, q̇)` (eqs. 78–81), with `J = (J⁻¹)⁻¹` applied by solving.
pub fn joint_space_dynamics(m: &Machine, q: &Pose6, qd: &Vector6) -> Result<JointSpaceDynamics> {
    let mp = m.require_mass("joint_space_dynamics")?;
    let pose = Pose::new(m, q)?;
    let rates = Rates::new(&pose, qd)?;
    let mass = mass_matrix_at(m, mp, &pose)?;
    let h = bias_at(m, mp, &pose, qd)?;
    let g = bias_at(m, mp, &pose, &Vector6::zeros())?;
    let jinv_t = Factored6::of_transpose(pose.jacobian_inv(), "inverse Jacobian J^-1")?;
    // Jᵀ X = J⁻ᵀ X: solve with (J⁻¹)ᵀ.
    let jt_m = jinv_t.solve_matrix(&mass);
    let mj = jinv_t.solve_matrix(&jt_m.transpose()); // (Jᵀ M J)ᵀ = Jᵀ M J
    let mj = (mj + mj.transpose()) * 0.5;
    let gj = jinv_t.solve(&g);
    let nj = jinv_t.solve(&(h - g)) - mj * (jacobian_inv_dot(&pose, &rates) * qd);
    let mj = crate::error::check_result_matrix("joint-space mass matrix M_j", mj)?;
    let nj = check_result("joint-space bias N_j", nj)?;
    let gj = check_result("joint-space gravity G_j", gj)?;
    Ok(JointSpaceDynamics { mj, nj, gj })
}

/// Mechanical energy of the platform and both parts of every strut.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Energy {
    /// Kinetic energy, J.
    pub kinetic: f64,
    /// Gravitational potential energy `−Σ m_k g · r_k`, J (zero at the world origin).
    pub potential: f64,
}

/// Energy at `(q, q̇)`, computed from each body's COM velocity and angular velocity (not
/// from `M`), so that `d/dt (T + V) = Σ F_i l̇_i` is an independent check of the dynamics.
pub fn energy(m: &Machine, q: &Pose6, qd: &Vector6) -> Result<Energy> {
    let mass = m.require_mass("energy")?;
    let pose = Pose::new(m, q)?;
    let rates = Rates::new(&pose, qd)?;
    let frames = u_frames(m, &pose)?;
    let omega = crate::kinematics::struts::angular_velocities(m, &pose, &rates, &frames);
    let (p1, p2) = (&mass.part1, &mass.part2);
    let g = &m.gravity;
    let w = rates.omega;
    let rbar = pose.rot * mass.platform_com;
    let x = Vector3::new(q[0], q[1], q[2]);
    let xd = Vector3::new(qd[0], qd[1], qd[2]);
    let vg = xd + w.cross(&rbar);
    let ip = pose.rot * mass.platform_inertia * pose.rot.transpose();
    let mut kinetic = 0.5 * (mass.platform_mass * vg.norm_squared() + w.dot(&(ip * w)));
    let mut potential = -mass.platform_mass * g.dot(&(x + rbar));
    let geometry = pose
        .n
        .iter()
        .zip(pose.l.as_slice().iter())
        .zip(&m.base_points);
    for (((&n, &l), &b), (&wi, &ldot)) in
        geometry.zip(omega.iter().zip(rates.ldot.as_slice().iter()))
    {
        let d1 = l - p1.com_distance;
        let v1 = n * ldot + wi.cross(&n) * d1;
        let v2 = wi.cross(&n) * p2.com_distance;
        kinetic += 0.5
            * (p1.mass * v1.norm_squared()
                + p2.mass * v2.norm_squared()
                + wi.dot(&axisym(p1.inertia_axial, p1.inertia_normal, &n, &wi))
                + wi.dot(&axisym(p2.inertia_axial, p2.inertia_normal, &n, &wi)));
        potential -= p1.mass * g.dot(&(b + n * d1)) + p2.mass * g.dot(&(b + n * p2.com_distance));
    }
    if !(kinetic.is_finite() && potential.is_finite()) {
        return Err(HexaError::NonFiniteResult { what: "energy" });
    }
    Ok(Energy { kinetic, potential })
}

#[cfg(test)]
pub(crate) mod tests;

#[cfg(test)]
mod coupled_terms_tests {
    //! The coupled system's `M + added J⁻ᵀ J⁻¹` and `h` against the paper's methods, which
    //! share none of their arithmetic: the unit-acceleration mass matrix and Newton–Euler's
    //! `τ = J⁻ᵀ F` through the solve of eq. 68.
    use super::tests::{machines, traj_strategy};
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(24))]

        #[test]
        fn mass_and_bias_are_the_papers_methods(traj in traj_strategy(), added in 0.0..50.0f64) {
            for m in machines() {
                let (q, qd, _) = traj.at(0.2);
                let mp = m.mass_properties().unwrap();
                let pose = Pose::new(&m, &q).unwrap();
                let rates = Rates::new(&pose, &qd).unwrap();
                let at_rest = Accels::new(&pose, &rates, &Vector6::zeros()).unwrap();
                let (mass, h) = mass_and_bias_at(&m, mp, &pose, &rates, &at_rest, added).unwrap();
                prop_assert_eq!(mass, mass.transpose());
                let jinv = pose.jacobian_inv();
                let expected = mass_matrix_unit_accel(&m, &q).unwrap() + jinv.tr_mul(jinv) * added;
                prop_assert!((mass - expected).amax() < 1e-13 * expected.amax(),
                    "{}: M {}", m.joints()[0].as_str(), (mass - expected).amax() / expected.amax());
                let tau = bias_forces(&m, &q, &qd).unwrap();
                prop_assert!((h - tau).amax() < 1e-12 * tau.amax(),
                    "{}: h {}", m.joints()[0].as_str(), (h - tau).amax() / tau.amax());
                prop_assert_eq!(h, bias_at(&m, mp, &pose, &qd).unwrap());
            }
        }
    }
}
