//! The frictionless dual pass of the derivatives: inverse dynamics with each strut's
//! reactions in closed form, derived independently of the paper's eqs. 37–61.
//!
//! # Why a second form of the same dynamics
//!
//! The paper reaches a strut's reaction on the platform through its U-joint frame (eqs. 37,
//! 41), its angular velocity and acceleration in that frame (eqs. 38–50), its parts'
//! accelerations (eqs. 51–52), the moment `N_i` (eq. 57) and then eqs. 60–61. On duals every
//! one of those operations carries 12 derivatives, and the pass cost 20 inverse dynamics
//! calls. Most of the work cancels: a strut's spin about its own axis moves neither part's
//! centre of mass, and `N_i` is normal to the strut except for the axial part the U joint
//! carries. Worked out (docs/derivatives.md, "The closed form"), with `ȧ⊥ = ȧ_i − l̇_i n_i`,
//! `x⊥ = x − (x·n) n`, `e = l − l₁` and `J = m₁ e² + m₂ l₂² + I_nn`:
//!
//! - the normal force of the platform on the strut (eq. 61) is
//!   `Fⁿ = [J ä⊥ / l² + 2 l̇ (m₁ e − J / l) ȧ⊥ / l² − (m₁ e + m₂ l₂) g⊥ / l]
//!   + I_aa [s (ṅ × n) + ṡ (u·n) w / |w|²] / l`, where `w = u × n`, and `s` is the strut's spin
//!   `ω_i · n_i`: 0 for S-S, `(u·n)(ȧ·w) / (l |w|²)` for U-S (from `ω_i · c_i = 0`) and
//!   `[(u·n)(ȧ·w / l − u·ω) + |u|² (n·ω)] / |w|²` for S-U (from `(ω_i − ω) · c_i = 0`);
//! - the U joint's moment on the strut (eqs. 60, 64), which the platform takes with the
//!   opposite sign at an S-U joint, is
//!   `c_i m_i = −I_aa ṡ (u × w) / |w|²`;
//! - `m₁ (a₁ − g) · n` of eq. 72 is `m₁ [(ä − g) · n + l₁ |ȧ⊥|² / l²]`.
//!
//! These need about half the operations of the paper's route. The value is the `f64` path's
//! to rounding (the tests hold it to 1e-12 on every joint type, machine and angle
//! convention), which is a check of eqs. 37–61 by an independent derivation as well.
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

use crate::error::{check_finite, HexaError, Result};
use crate::kinematics::inverse::MIN_STRUT_LENGTH;
use crate::kinematics::struts::{u_joint_singular, U_JOINT_MIN_SIN};
use crate::math::blocks::Solve6;
use crate::math::dispatch::{widest, Kernel};
use crate::math::dual::Dual;
use crate::math::lanes::{Lanes, M3, V3};
use crate::math::rotation::EulerSequence;
use crate::math::types::{skew, Matrix3, Matrix6, Pose6, Vector3, Vector6, N_STRUTS};
use crate::model::machine::{JointCode, Machine, MassProperties};
use core::ops::{AddAssign, SubAssign};

/// The number of inputs seeded in one pass: `q` and `q̇` (`F` is affine in `q̈`, whose
/// derivative is a position-level matrix, assembled in `f64` in the same pass).
pub(crate) const INPUTS: usize = 12;

pub(crate) type D = Dual<INPUTS>;

/// What one dual pass of inverse dynamics gives: `F`, and the strut rates and accelerations
/// (`l̇ = J⁻¹ q̇`, `l̈`) that the drives' equations need, each with its derivatives along
/// `(q, q̇)`.
pub(crate) struct Tangent {
    pub(crate) f: [D; N_STRUTS],
    /// `∂F/∂q̈` (`F` is affine in `q̈`: a position-level matrix, in `f64`).
    pub(crate) d_qdd: Matrix6,
    pub(crate) ldot: [D; N_STRUTS],
    pub(crate) lddot: [D; N_STRUTS],
}

/// `x` as inputs `from..from + 6` of the pass.
#[inline(always)]
pub(crate) fn seeded<const N: usize>(x: &Vector6, from: usize) -> [Dual<N>; 6] {
    core::array::from_fn(|k| Dual::variable(x.get(k).copied().unwrap_or(f64::NAN), from + k))
}

/// The elementary rotation by `angle` about axis `axis` (0, 1, 2), as `math::rotation`'s.
#[inline(always)]
fn elementary<const N: usize>(axis: usize, angle: Dual<N>) -> M3<Dual<N>> {
    let (s, c) = angle.sin_cos();
    let (o, z) = (Dual::constant(1.0), Dual::constant(0.0));
    M3::from_rows(match axis {
        0 => [[o, z, z], [z, c, -s], [z, s, c]],
        1 => [[c, z, s], [z, o, z], [-s, z, c]],
        _ => [[c, -s, z], [s, c, z], [z, z, o]],
    })
}

/// `m R_axis(angle)`: two columns mixed, a third of a general product's work (the same
/// values: the product's other terms are exact zeros and ones).
#[inline(always)]
fn turned<const N: usize>(m: &M3<Dual<N>>, axis: usize, angle: Dual<N>) -> M3<Dual<N>> {
    let (s, c) = angle.sin_cos();
    let [r0, r1, r2] = m.rows();
    M3::from_rows([
        turned_row(r0, axis, s, c),
        turned_row(r1, axis, s, c),
        turned_row(r2, axis, s, c),
    ])
}

/// A row of [`turned`].
#[inline(always)]
fn turned_row<const N: usize>(
    &[a0, a1, a2]: &[Dual<N>; 3],
    axis: usize,
    s: Dual<N>,
    c: Dual<N>,
) -> [Dual<N>; 3] {
    match axis {
        0 => [a0, a1 * c + a2 * s, a2 * c - a1 * s],
        1 => [a0 * c - a2 * s, a1, a0 * s + a2 * c],
        _ => [a0 * c + a1 * s, a1 * c - a0 * s, a2],
    }
}

/// Column `j` of `m`.
#[inline(always)]
fn column<const N: usize>(m: &M3<Dual<N>>, j: usize) -> V3<Dual<N>> {
    let [r0, r1, r2] = m.rows();
    let at = |r: &[Dual<N>; 3]| r.get(j).copied().unwrap_or(Dual::constant(f64::NAN));
    V3 {
        x: at(r0),
        y: at(r1),
        z: at(r2),
    }
}

/// The unit vector of axis `i`.
#[inline(always)]
fn unit<const N: usize>(i: usize) -> V3<Dual<N>> {
    let e = |k: usize| Dual::constant(if k == i { 1.0 } else { 0.0 });
    V3 {
        x: e(0),
        y: e(1),
        z: e(2),
    }
}

/// The platform's rotation and its angular velocity and acceleration, on duals, from the
/// angles, rates and accelerations `q[3..6]` (eqs. 3–5 in any convention):
/// `R = R_I(e0) R_J(e1) R_K(e2)`, `ω = t0 ė0 + t1 ė1 + t2 ė2` with the turning columns
/// `t0 = e_I`, `t1 = R_I e_J`, `t2 = R_I R_J e_K`, and `α = Σ t_k ë_k + ṫ1 ė1 + ṫ2 ė2`,
/// `ṫ1 = t0 ė0 × t1`, `ṫ2 = (t0 ė0 + t1 ė1) × t2`.
pub(crate) struct Turning<const N: usize> {
    pub(crate) rot: M3<Dual<N>>,
    pub(crate) omega: V3<Dual<N>>,
    pub(crate) alpha: V3<Dual<N>>,
}

/// The angles `(e0, e1, e2)` of `q[3..6]` in the order the convention turns through them,
/// and its three axes (eq. 3 in any convention).
#[inline(always)]
fn angles_of<T: Copy>(seq: &EulerSequence, v: &[T; 6]) -> ([usize; 3], [T; 3]) {
    let ([i, j, k], reversed) = seq.intrinsic_axes();
    let [_, _, _, a, b, c] = *v;
    ([i, j, k], if reversed { [c, b, a] } else { [a, b, c] })
}

/// `R = R_I(e0) R_J(e1) R_K(e2)` and the turning columns `t0 = e_I`, `t1 = R_I e_J`,
/// `t2 = R_I R_J e_K` (`ω = Σ t_k ė_k`) of the angles `q[3..6]`.
#[inline(always)]
pub(crate) fn rotation_frame<const N: usize>(
    seq: &EulerSequence,
    q: &[Dual<N>; 6],
) -> (M3<Dual<N>>, [V3<Dual<N>>; 3]) {
    let ([i, j, k], [e0, e1, e2]) = angles_of(seq, q);
    let r0 = elementary(i, e0);
    let r01 = turned(&r0, j, e1);
    let rot = turned(&r01, k, e2);
    (rot, [unit(i), column(&r0, j), column(&r01, k)])
}

impl<const N: usize> Turning<N> {
    pub(crate) fn new(
        seq: &EulerSequence,
        q: &[Dual<N>; 6],
        qd: &[Dual<N>; 6],
        qdd: &[Dual<N>; 6],
    ) -> Self {
        let (rot, [t0, t1, t2]) = rotation_frame(seq, q);
        let ((_, [d0, d1, d2]), (_, [a0, a1, a2])) = (angles_of(seq, qd), angles_of(seq, qdd));
        let omega = t0 * d0 + t1 * d1 + t2 * d2;
        let alpha = t0 * a0
            + t1 * a1
            + t2 * a2
            + t0.cross(&t1) * (d0 * d1)
            + (t0 * d0 + t1 * d1).cross(&t2) * d2;
        Turning { rot, omega, alpha }
    }
}

/// A position-level dual: derivatives along `q` only (directions 0–5 of [`D`]), for what
/// does not depend on `q̇` (the pose, the strut directions and lengths, the U-joint axes):
/// half the work of a [`D`], and its products with a [`D`] skip the `q̇` half.
type P = Dual<6>;

/// `v c` for a constant `c`.
#[inline(always)]
fn scaled<const N: usize>(v: &V3<Dual<N>>, c: f64) -> V3<Dual<N>> {
    V3 {
        x: v.x.scale(c),
        y: v.y.scale(c),
        z: v.z.scale(c),
    }
}

/// `c d` for a constant vector `c`.
#[inline(always)]
fn times_const<const N: usize>(c: &Vector3, d: Dual<N>) -> V3<Dual<N>> {
    V3 {
        x: d.scale(c.x),
        y: d.scale(c.y),
        z: d.scale(c.z),
    }
}

/// `v · c` for a constant vector `c`.
#[inline(always)]
fn dot_const<const N: usize>(v: &V3<Dual<N>>, c: &Vector3) -> Dual<N> {
    v.x.scale(c.x) + v.y.scale(c.y) + v.z.scale(c.z)
}

/// `c × v` for a constant vector `c`.
#[inline(always)]
fn cross_const<const N: usize>(c: &Vector3, v: &V3<Dual<N>>) -> V3<Dual<N>> {
    V3 {
        x: v.z.scale(c.y) - v.y.scale(c.z),
        y: v.x.scale(c.z) - v.z.scale(c.x),
        z: v.y.scale(c.x) - v.x.scale(c.y),
    }
}

/// `m p` for a constant vector `p`.
#[inline(always)]
fn apply_const<const N: usize>(m: &M3<Dual<N>>, p: &Vector3) -> V3<Dual<N>> {
    let [r0, r1, r2] = m.rows();
    V3 {
        x: dot3_const(r0, p),
        y: dot3_const(r1, p),
        z: dot3_const(r2, p),
    }
}

/// `r · p` for a row `r` and a constant `p`.
#[inline(always)]
fn dot3_const<const N: usize>([a, b, c]: &[Dual<N>; 3], p: &Vector3) -> Dual<N> {
    a.scale(p.x) + b.scale(p.y) + c.scale(p.z)
}

/// `m v` for a constant matrix `m`.
#[inline(always)]
fn const_apply(m: &Matrix3, v: &V3<D>) -> V3<D> {
    V3 {
        x: const_row(m, 0, v),
        y: const_row(m, 1, v),
        z: const_row(m, 2, v),
    }
}

/// Row `i` of a constant `m` times `v`.
#[inline(always)]
fn const_row(m: &Matrix3, i: usize, v: &V3<D>) -> D {
    let e = |j: usize| m.get((i, j)).copied().unwrap_or(f64::NAN);
    v.x.scale(e(0)) + v.y.scale(e(1)) + v.z.scale(e(2))
}

/// The values of a dual vector.
#[inline(always)]
fn values3<const N: usize>(v: &V3<Dual<N>>) -> Vector3 {
    Vector3::new(v.x.re, v.y.re, v.z.re)
}

/// A position-level vector as a [`D`] vector.
#[inline(always)]
fn widen(v: &V3<P>) -> V3<D> {
    V3 {
        x: v.x.widen(),
        y: v.y.widen(),
        z: v.z.widen(),
    }
}

/// `a s` for a position-level `s`.
#[inline(always)]
fn mul_p(a: &V3<D>, s: P) -> V3<D> {
    V3 {
        x: a.x.mul_lead(s),
        y: a.y.mul_lead(s),
        z: a.z.mul_lead(s),
    }
}

/// `a s` for a position-level vector `a`.
#[inline(always)]
fn p_mul(a: &V3<P>, s: D) -> V3<D> {
    V3 {
        x: s.mul_lead(a.x),
        y: s.mul_lead(a.y),
        z: s.mul_lead(a.z),
    }
}

/// `a · b` for a position-level `b`.
#[inline(always)]
fn dot_p(a: &V3<D>, b: &V3<P>) -> D {
    a.x.mul_lead(b.x) + a.y.mul_lead(b.y) + a.z.mul_lead(b.z)
}

/// `a × b` for a position-level `b`.
#[inline(always)]
fn cross_p(a: &V3<D>, b: &V3<P>) -> V3<D> {
    V3 {
        x: a.y.mul_lead(b.z) - a.z.mul_lead(b.y),
        y: a.z.mul_lead(b.x) - a.x.mul_lead(b.z),
        z: a.x.mul_lead(b.y) - a.y.mul_lead(b.x),
    }
}

/// `m v` for a position-level `v`.
#[inline(always)]
fn apply_p(m: &M3<D>, v: &V3<P>) -> V3<D> {
    let [r0, r1, r2] = m.rows();
    V3 {
        x: row_p(r0, v),
        y: row_p(r1, v),
        z: row_p(r2, v),
    }
}

/// `r · v` for a row `r` and a position-level `v`.
#[inline(always)]
fn row_p([a, b, c]: &[D; 3], v: &V3<P>) -> D {
    a.mul_lead(v.x) + b.mul_lead(v.y) + c.mul_lead(v.z)
}

/// `m v` for a position-level `m`.
#[inline(always)]
fn p_apply(m: &M3<P>, v: &V3<D>) -> V3<D> {
    let [r0, r1, r2] = m.rows();
    V3 {
        x: p_row(r0, v),
        y: p_row(r1, v),
        z: p_row(r2, v),
    }
}

/// `r · v` for a position-level row `r`.
#[inline(always)]
fn p_row([a, b, c]: &[P; 3], v: &V3<D>) -> D {
    v.x.mul_lead(*a) + v.y.mul_lead(*b) + v.z.mul_lead(*c)
}

/// `mᵀ v` for a position-level `m`.
#[inline(always)]
fn p_tr_apply(m: &M3<P>, v: &V3<D>) -> V3<D> {
    let [[a0, a1, a2], [b0, b1, b2], [c0, c1, c2]] = *m.rows();
    V3 {
        x: v.x.mul_lead(a0) + v.y.mul_lead(b0) + v.z.mul_lead(c0),
        y: v.x.mul_lead(a1) + v.y.mul_lead(b1) + v.z.mul_lead(c1),
        z: v.x.mul_lead(a2) + v.y.mul_lead(b2) + v.z.mul_lead(c2),
    }
}

/// `[α]× + [ω]×[ω]×`: `α × r + ω × (ω × r)` for every `r` as one product (eq. 11's
/// rotational part of `ä_i`), built once for the six struts.
#[inline(always)]
fn acceleration_map<const N: usize>(w: &V3<Dual<N>>, a: &V3<Dual<N>>) -> M3<Dual<N>> {
    let (xx, yy, zz) = (w.x * w.x, w.y * w.y, w.z * w.z);
    let (xy, yz, zx) = (w.x * w.y, w.y * w.z, w.z * w.x);
    M3::from_rows([
        [-(yy + zz), xy - a.z, zx + a.y],
        [xy + a.z, -(xx + zz), yz - a.x],
        [zx - a.y, yz + a.x, -(xx + yy)],
    ])
}

/// Eq. 68, `J1⁻ᵀ fᵃ = C`, on duals: the value by the `f64` factor `j1t` of the values of
/// `rows` (`J1⁻¹`'s rows on duals), then the derivatives from
/// `J1⁻ᵀ ∂fᵃ = ∂C − ∂(J1⁻ᵀ) fᵃ`, every direction in one dual solve with the same factor.
#[inline(always)]
pub(crate) fn axial_forces<const M: usize, const N: usize>(
    j1t: &Solve6,
    rows: &[[Dual<M>; 6]; N_STRUTS],
    c: [Dual<N>; 6],
) -> [Dual<N>; N_STRUTS] {
    let fa = j1t.solve(&Vector6::from_fn(|i, _| {
        c.get(i).map_or(f64::NAN, |d| d.re)
    }));
    let mut rhs = c;
    for (row, &fai) in rows.iter().zip(fa.iter()) {
        for (r, e) in rhs.iter_mut().zip(row) {
            *r = r.sub_scaled_lead(
                fai,
                Dual {
                    re: 0.0,
                    eps: e.eps,
                },
            );
        }
    }
    j1t.solve_by(
        rhs,
        (Dual::constant(0.0), Dual::constant(f64::NAN)),
        |s, l, y| s.sub_scaled(l, y),
        |s, u| s.div_const(u),
    )
}

/// `J1⁻¹` (eq. 14) at the values of its dual rows.
pub(crate) fn values_of<const N: usize>(rows: &[[Dual<N>; 6]; N_STRUTS]) -> Matrix6 {
    Matrix6::from_fn(|i, j| {
        let e = rows.get(i).and_then(|r| r.get(j));
        e.map_or(f64::NAN, |d| d.re)
    })
}

/// One frictionless dual pass at `(q, q̇, q̈)`, seeded with `q` (directions 0–5) and `q̇`
/// (6–11), in the closed form of the module doc. The errors are those of the `f64` path:
/// a strut shorter than `MIN_STRUT_LENGTH`, a U joint within `U_JOINT_MIN_SIN` of its
/// singularity, a singular `J1⁻ᵀ`, a result that is not finite.
pub(crate) fn tangent_at(
    m: &Machine,
    mp: &MassProperties,
    q: &Pose6,
    qd: &Vector6,
    qdd: &Vector6,
) -> Result<Tangent> {
    widest(Pass { m, mp, q, qd, qdd })
}

/// [`tangent_at`]'s arguments, for [`widest`].
struct Pass<'a> {
    m: &'a Machine,
    mp: &'a MassProperties,
    q: &'a Pose6,
    qd: &'a Vector6,
    qdd: &'a Vector6,
}

impl Kernel for Pass<'_> {
    type Output = Result<Tangent>;
    #[inline(always)]
    fn run(self) -> Result<Tangent> {
        tangent_in(self.m, self.mp, self.q, self.qd, self.qdd)
    }
}

/// [`tangent_at`]'s body, inlined into each instruction set's copy.
#[inline(always)]
pub(super) fn tangent_in(
    m: &Machine,
    mp: &MassProperties,
    q: &Pose6,
    qd: &Vector6,
    qdd: &Vector6,
) -> Result<Tangent> {
    check_finite("q", q)?;
    check_finite("qd", qd)?;
    check_finite("qdd", qdd)?;
    let (q, qd) = (seeded::<6>(q, 0), seeded::<INPUTS>(qd, 6));
    let qdd: [D; 6] = qdd.map(D::constant).into();
    let (rot, [t0, t1, t2]) = rotation_frame(&m.orientation, &q);
    // ω and α as `Turning::new`, its position-level factors on `P`.
    let ((_, [d0, d1, d2]), (_, [a0, a1, a2])) = (
        angles_of(&m.orientation, &qd),
        angles_of(&m.orientation, &qdd),
    );
    let w = p_mul(&t0, d0) + p_mul(&t1, d1) + p_mul(&t2, d2);
    let alpha = widen(&(scaled(&t0, a0.re) + scaled(&t1, a1.re) + scaled(&t2, a2.re)))
        + p_mul(&t0.cross(&t1), d0 * d1)
        + cross_p(&(p_mul(&t0, d0) + p_mul(&t1, d1)), &t2) * d2;
    let x = V3 {
        x: q[0],
        y: q[1],
        z: q[2],
    };
    let (xd, xdd) = (
        V3 {
            x: qd[0],
            y: qd[1],
            z: qd[2],
        },
        V3 {
            x: qdd[0],
            y: qdd[1],
            z: qdd[2],
        },
    );
    let spin_map = acceleration_map(&w, &alpha);
    // ω and α in P: for the platform's inertia (eq. 67), and for S-U joints, whose axis turns
    // with the platform (`u · ω` is `ᴾu · ᴾω`); `ȧ_i · ω = ẋ · ω` (ω × r_i is normal to ω),
    // the same for every strut.
    let (w_p, alpha_p) = (p_tr_apply(&rot, &w), p_tr_apply(&rot, &alpha));
    let xd_w = if m.joints.contains(&JointCode::SU) {
        xd.dot(&w)
    } else {
        D::constant(0.0)
    };
    let (p1, p2) = (&mp.part1, &mp.part2);
    let (m1, l1) = (p1.mass, p1.com_distance);
    let i_aa = p1.inertia_axial + p2.inertia_axial;
    // J − m₁ e² and μ − m₁ e: part 2's and the inertias' constant shares.
    let j0 = p2.mass * p2.com_distance * p2.com_distance + p1.inertia_normal + p2.inertia_normal;
    let mu0 = p2.mass * p2.com_distance;
    let g = m.gravity;
    let (zero, z3) = (D::constant(0.0), V3::<D>::zero());
    let mut rows = [[P::constant(0.0); 6]; N_STRUTS];
    let (mut s, mut ldots, mut lddots) = ([zero; N_STRUTS], [zero; N_STRUTS], [zero; N_STRUTS]);
    let (mut sum_fn, mut sum_r_fn, mut sum_m) = (z3, z3, z3);
    // ∂C/∂(ẍ, α) and ∂s/∂(ẍ, α): the parts of F linear in the accelerations.
    let (mut by_acc, mut s_by_acc) = (Matrix6::zeros(), Matrix6::zeros());
    let struts = m.platform_points.iter().zip(&m.base_points).zip(&m.u_axes);
    let outs = rows
        .iter_mut()
        .zip(s.iter_mut())
        .zip(ldots.iter_mut().zip(&mut lddots));
    for (i, (((p, b), axis), ((row, si), (ldot_i, lddot_i)))) in struts.zip(outs).enumerate() {
        let code = m.joints.get(i).copied().unwrap_or(JointCode::SS);
        // Eqs. 6–12, 17–18.
        let r = apply_const(&rot, p);
        let d = x + r - V3::splat(b);
        let l = d.norm();
        if !(l.re >= MIN_STRUT_LENGTH && l.re.is_finite()) {
            return Err(HexaError::DegenerateStrut {
                strut: i,
                length: l.re,
                threshold: MIN_STRUT_LENGTH,
            });
        }
        let il = P::constant(1.0) / l;
        let n = d * il;
        let adot = xd + cross_p(&w, &r);
        let addot = xdd + apply_p(&spin_map, &r);
        let ldot = dot_p(&adot, &n);
        // |ȧ⊥|² = |ȧ|² − l̇², ȧ⊥ = l ṅ.
        let a_perp2 = adot.dot(&adot) - ldot * ldot;
        let il2 = il * il;
        let addot_n = dot_p(&addot, &n);
        let lddot = addot_n + a_perp2.mul_lead(il);
        let e = l - P::constant(l1);
        let m1e = e.scale(m1);
        let j = m1e * e + P::constant(j0);
        // The normal force without spin, before its projection normal to n: the part along
        // n_i at a_i is a force along J1⁻¹'s row i, so it moves into fᵃ_i (eq. 68) and F_i
        // (eq. 72) loses it again, as `n · v` in a scalar form.
        let (jl2, rate) = (j * il2, (il2 * (m1e - j * il)).scale(2.0));
        let mu_l = (m1e + P::constant(mu0)) * il;
        let mut normal =
            mul_p(&addot, jl2) + adot * ldot.mul_lead(rate) - widen(&times_const(&g, mu_l));
        let g_n = dot_const(&n, &g);
        // m₁ (a₁ − g) · n − n · v.
        *si = addot_n.mul_lead(P::constant(m1) - jl2) - (ldot * ldot).mul_lead(rate)
            + a_perp2.mul_lead(il2.scale(m1 * l1))
            - (g_n * (P::constant(m1) - mu_l)).widen();
        // ∂/∂ä of the normal force (`J / l²` and, with a U joint, `ṡ`'s share), its
        // direct ∂/∂α (S-U), and those of the U joint's moment m_i c_i on the strut (S-U).
        let (nv, rv) = (values3(&n), values3(&r));
        let mut by_a = Matrix3::identity() * jl2.re;
        let (mut by_alpha, mut moment_a, mut moment_alpha) =
            (Matrix3::zeros(), Matrix3::zeros(), Matrix3::zeros());
        if code != JointCode::SS {
            // The U joint's axis u, w = u × n and |w|² (eqs. 37, 41).
            let (u, wu) = match code {
                JointCode::SU => {
                    let u = apply_const(&rot, axis);
                    (u, u.cross(&n))
                }
                _ => (V3::splat(axis), cross_const(axis, &n)),
            };
            let big_b = wu.dot(&wu);
            let sin = Lanes::sqrt(big_b.re);
            if !(sin >= U_JOINT_MIN_SIN) {
                return Err(u_joint_singular(i, sin));
            }
            let ib = P::constant(1.0) / big_b;
            let un = match code {
                JointCode::SU => u.dot(&n),
                _ => dot_const(&n, axis),
            };
            // σ = u · ω⊥ = (ȧ · w) / l and d(u·n)/dt, then their rates.
            let sigma = dot_p(&adot, &wu).mul_lead(il);
            let u_a = match code {
                JointCode::SU => dot_p(&adot, &u),
                _ => dot_const(&adot, axis),
            };
            let mut un_dot = (u_a - ldot.mul_lead(un)).mul_lead(il);
            let mut sigma_dot = (dot_p(&addot, &wu) - (ldot * sigma).scale(2.0)).mul_lead(il);
            let (num, num_dot) = if code == JointCode::US {
                (sigma.mul_lead(un), un_dot * sigma + sigma_dot.mul_lead(un))
            } else {
                // u turns with the platform: u̇ = ω × u.
                un_dot = un_dot + dot_p(&w, &wu);
                let (n_w, a_w) = (dot_p(&w, &n), xd_w);
                sigma_dot = sigma_dot + (n_w * u_a - a_w.mul_lead(un)).mul_lead(il);
                let t = sigma - dot_const(&w_p, axis);
                let uu = axis.norm_squared();
                let ndot_w = (a_w - ldot * n_w).mul_lead(il);
                let num = t.mul_lead(un) + n_w.scale(uu);
                let num_dot = un_dot * t
                    + (sigma_dot - dot_const(&alpha_p, axis)).mul_lead(un)
                    + (ndot_w + dot_p(&alpha, &n)).scale(uu);
                (num, num_dot)
            };
            // The spin s = ω_i · n_i and ṡ (d|w|²/dt = −2 (u·n) d(u·n)/dt).
            let spin = num.mul_lead(ib);
            let spin_dot = (num_dot + (spin * un_dot).mul_lead(un.scale(2.0))).mul_lead(ib);
            // I_aa [s (ṅ × n) + ṡ (u·n) w / |w|²] / l, with ṅ × n = (ȧ × n) / l.
            let (by_spin, by_rate) = (il2.scale(i_aa), (un * ib * il).scale(i_aa));
            normal = normal
                + cross_p(&adot, &n) * spin.mul_lead(by_spin)
                + p_mul(&wu, spin_dot.mul_lead(by_rate));
            // ṡ's ∂/∂ä = un il ib w, and for S-U ∂/∂α = ib (uu n − un u).
            let (wv, k) = (values3(&wu), (un * ib).re);
            let spin_a = wv * (k * il.re);
            by_a += wv * spin_a.transpose() * (i_aa * il.re * k);
            if code == JointCode::SU {
                let u_w = u * un - scaled(&n, axis.norm_squared()); // u × w
                sum_m = sum_m - p_mul(&u_w, spin_dot.mul_lead(ib.scale(i_aa)));
                let spin_alpha = (nv * axis.norm_squared() - values3(&u) * un.re) * ib.re;
                by_alpha = wv * spin_alpha.transpose() * (i_aa * il.re * k);
                let uw = values3(&u_w) * (-i_aa * ib.re);
                (moment_a, moment_alpha) = (uw * spin_a.transpose(), uw * spin_alpha.transpose());
            }
        }
        // ä = ẍ + α × r_i + …: ∂ä/∂(ẍ, α) = [I, −[r_i]×]; C loses the normal force and its
        // moment r_i × Fⁿ (and the U joint's), s_i gains m₁ nᵀ ä.
        let rx = skew(&rv);
        let normal_by = [by_a, by_alpha - by_a * rx];
        let moment_by = if code == JointCode::SU {
            [moment_a, moment_alpha - moment_a * rx]
        } else {
            [Matrix3::zeros(); 2]
        };
        for (k, (nb, mb)) in normal_by.iter().zip(&moment_by).enumerate() {
            let mut block = by_acc.fixed_view_mut::<6, 3>(0, 3 * k);
            block.fixed_view_mut::<3, 3>(0, 0).sub_assign(nb);
            block
                .fixed_view_mut::<3, 3>(3, 0)
                .sub_assign(&(rx * nb + mb));
        }
        let rn_v = rv.cross(&nv);
        let s_row = [nv.x, nv.y, nv.z, rn_v.x, rn_v.y, rn_v.z];
        for (c, x) in s_row.iter().enumerate() {
            if let Some(e) = s_by_acc.get_mut((i, c)) {
                *e = (m1 - jl2.re) * x;
            }
        }
        sum_fn = sum_fn + normal;
        sum_r_fn = sum_r_fn - cross_p(&normal, &r);
        let rn = r.cross(&n);
        *row = [n.x, n.y, n.z, rn.x, rn.y, rn.z];
        (*ldot_i, *lddot_i) = (ldot, lddot);
    }
    // The platform (eqs. 63–69), as `rigid::platform_terms` with r̄ position-level,
    // ẍ_G = ẍ + K r̄ (eq. 65) and the inertia terms in P (eq. 67: I_P α + ω × I_P ω is
    // R (ᴾI ᴾα + ᴾω × ᴾI ᴾω)): C_top = m (g − ẍ_G), C_bot = r̄ × m (g − ẍ_G) − I_P α − ω × I_P ω.
    let rbar = apply_const(&rot, &mp.platform_com);
    let inertia = &mp.platform_inertia;
    let turning = const_apply(inertia, &alpha_p) + w_p.cross(&const_apply(inertia, &w_p));
    let mass = mp.platform_mass;
    let xg_dd = xdd + apply_p(&spin_map, &rbar);
    let c_top = V3::splat(&(g * mass)) - scaled(&xg_dd, mass);
    let weight = widen(&scaled(&rbar.cross(&V3::splat(&g)), mass));
    let c_bot = weight + scaled(&cross_p(&xg_dd, &rbar), mass) - p_apply(&rot, &turning);
    let top = c_top - sum_fn;
    let bot = c_bot - sum_r_fn - sum_m;
    let j1t = Solve6::of_transpose(&values_of(&rows), "J1^-T (eq. 68)")?;
    let fa = axial_forces(&j1t, &rows, [top.x, top.y, top.z, bot.x, bot.y, bot.z]);
    // ∂F/∂q̈: the platform's ∂C/∂(ẍ, α) (eqs. 63–69: m (g − ẍ_G), r̄ × m (g − ẍ_G) − I_P α),
    // then eq. 68 by columns, and α = Σ t_k ë_k.
    let rb = skew(&values3(&rbar));
    let rot_v = Matrix3::from_fn(|i, j| {
        let e = rot.rows().get(i).and_then(|r| r.get(j));
        e.map_or(f64::NAN, |d| d.re)
    });
    let inertia_w = rot_v * mp.platform_inertia * rot_v.transpose();
    let platform_by = [
        (Matrix3::identity() * -mass, rb * -mass),
        (rb * mass, rb * rb * mass - inertia_w),
    ];
    for (k, (top, bot)) in platform_by.iter().enumerate() {
        let mut block = by_acc.fixed_view_mut::<6, 3>(0, 3 * k);
        block.fixed_view_mut::<3, 3>(0, 0).add_assign(top);
        block.fixed_view_mut::<3, 3>(3, 0).add_assign(bot);
    }
    let mut f_by_acc = s_by_acc;
    for (mut column, c) in f_by_acc.column_iter_mut().zip(by_acc.column_iter()) {
        column -= j1t.solve(&c.into_owned());
    }
    let (_, order) = angles_of(&m.orientation, &[0, 1, 2, 3, 4, 5]);
    let mut d_qdd = Matrix6::zeros();
    d_qdd
        .fixed_view_mut::<6, 3>(0, 0)
        .copy_from(&f_by_acc.fixed_view::<6, 3>(0, 0));
    let by_alpha = f_by_acc.fixed_view::<6, 3>(0, 3);
    for (t, &k) in [t0, t1, t2].iter().zip(&order) {
        if let Some(mut column) = d_qdd.column_iter_mut().nth(k) {
            column.copy_from(&(by_alpha * values3(t)));
        }
    }
    // Eq. 72.
    let f: [D; N_STRUTS] = core::array::from_fn(|i| {
        let (si, fai) = (s.get(i).copied(), fa.get(i).copied());
        match (si, fai) {
            (Some(si), Some(fai)) => si - fai,
            _ => D::constant(f64::NAN),
        }
    });
    if !f.iter().all(|d| d.re.is_finite()) {
        return Err(HexaError::NonFiniteResult {
            what: "actuator forces F",
        });
    }
    Ok(Tangent {
        f,
        d_qdd,
        ldot: ldots,
        lddot: lddots,
    })
}
