//! Strut kinematics (section 6): angular velocity and acceleration of each strut for its joint
//! code (eqs. 33–50), and the accelerations of the centres of mass of its two parts (eqs. 51–52).
//!
//! Both parts of a strut turn together with the strut angular velocity `ω_i`; part 1 (moving)
//! also slides along `n_i`. For a strut with a universal joint the axial component of `ω_i`
//! is fixed by the joint (eqs. 37–48); with two spherical joints it is taken as zero (eq. 49).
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

use crate::error::{HexaError, Result};
use crate::kinematics::inverse::{Accels, Pose, Rates};
use crate::math::lanes::{pair, Lanes, M3, V3};
use crate::math::types::{Matrix3x6, PerStrut3, Vector3, N_STRUTS};
use crate::model::machine::{JointCode, Machine};
use wide::f64x2;

/// Smallest `|n_i · c_i|` accepted for a strut with a universal joint: the sine of the angle
/// between the strut axis and the joint's fixed axis `u_i`. Below it (the strut within
/// 1e-6 rad, 0.2″, of `u_i`) eqs. 39–40, 44–45 and 60 would divide by ~0 and the call fails
/// with [`HexaError::UJointSingular`].
pub const U_JOINT_MIN_SIN: f64 = 1e-6;

/// The universal-joint frame of one strut (eqs. 37, 41), all in W. Zero for `SS` struts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UFrame {
    /// The fixed revolute axis `u_i` (for `SU`, `W_R_P ᴾu_i`).
    pub u: Vector3,
    /// The second revolute axis `v_i = u_i × n_i / ‖u_i × n_i‖` (eq. 37).
    pub v: Vector3,
    /// `c_i = u_i × v_i` (eq. 41), normal to both revolute axes.
    pub c: Vector3,
    /// `n_i · c_i` (always `−‖u_i × n_i‖`, negative by construction).
    pub n_dot_c: f64,
}

impl UFrame {
    const ZERO: UFrame = UFrame {
        u: Vector3::new(0.0, 0.0, 0.0),
        v: Vector3::new(0.0, 0.0, 0.0),
        c: Vector3::new(0.0, 0.0, 0.0),
        n_dot_c: 0.0,
    };
}

/// The U-joint frames of the six struts at `pose` (zero for `SS` struts).
// Inlined, so that the caller's frame holds the result: returned by value through a
// `Result`, it is otherwise copied (the direct mass matrix takes it so).
#[inline(always)]
pub fn u_frames(m: &Machine, pose: &Pose) -> Result<[UFrame; N_STRUTS]> {
    let mut out = [UFrame::ZERO; N_STRUTS];
    let struts = m.joints.iter().zip(&m.u_axes).zip(&pose.n).enumerate();
    let rot = M3::splat(&pose.rot);
    for ((i, ((&code, axis), n)), frame) in struts.zip(out.iter_mut()) {
        let f = frame_of(code, &V3::from(axis), &V3::from(n), &rot)
            .map_err(|(_, measure)| u_joint_singular(i, measure))?;
        *frame = f.into();
    }
    Ok(out)
}

/// The error of a U joint whose `‖u_i × n_i‖` is below [`U_JOINT_MIN_SIN`].
pub(crate) fn u_joint_singular(strut: usize, measure: f64) -> HexaError {
    HexaError::UJointSingular {
        strut,
        measure,
        threshold: U_JOINT_MIN_SIN,
    }
}

/// A [`UFrame`] of one strut (`T = f64`) or of two (`f64x2`).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Frame<T> {
    pub(crate) u: V3<T>,
    pub(crate) v: V3<T>,
    pub(crate) c: V3<T>,
    pub(crate) n_dot_c: T,
}

impl From<Frame<f64>> for UFrame {
    #[inline(always)]
    fn from(f: Frame<f64>) -> UFrame {
        UFrame {
            u: f.u.into(),
            v: f.v.into(),
            c: f.c.into(),
            n_dot_c: f.n_dot_c,
        }
    }
}

impl From<&UFrame> for Frame<f64> {
    #[inline(always)]
    fn from(f: &UFrame) -> Frame<f64> {
        Frame {
            u: (&f.u).into(),
            v: (&f.v).into(),
            c: (&f.c).into(),
            n_dot_c: f.n_dot_c,
        }
    }
}

/// Eqs. 37, 41: the U-joint frame of a strut of joint code `code` along `n` with the joint's
/// fixed axis `axis` (in W for `US`, in P for `SU`, turned by `rot`); zero for `SS`. `Err`
/// names the first lane whose `‖u × n‖` is below [`U_JOINT_MIN_SIN`], with that measure.
#[inline(always)]
fn frame_of<T: Lanes>(
    code: JointCode,
    axis: &V3<T>,
    n: &V3<T>,
    rot: &M3<T>,
) -> core::result::Result<Frame<T>, (usize, f64)> {
    let u = match code {
        JointCode::SS => {
            let zero = V3::zero();
            return Ok(Frame {
                u: zero,
                v: zero,
                c: zero,
                n_dot_c: T::splat(0.0),
            });
        }
        JointCode::US => *axis,
        JointCode::SU => rot.apply(axis),
    };
    let uxn = u.cross(n);
    let s = uxn.norm();
    if let Some(failed) = s.first_below(U_JOINT_MIN_SIN) {
        return Err(failed);
    }
    let v = uxn * (T::splat(1.0) / s);
    let c = u.cross(&v);
    Ok(Frame {
        u,
        v,
        c,
        n_dot_c: n.dot(&c),
    })
}

/// Eqs. 38–40 (`US`), 47 (`SU`), 49 (`SS`): `ω_i` of a strut with frame `f`, direction `n`,
/// length `l` (with its [`Reciprocals`]), platform-point velocity `adot` and extension rate
/// `ldot`, the platform turning at `omega`.
#[inline(always)]
fn omega_of<T: Lanes>(
    code: JointCode,
    f: &Frame<T>,
    (n, r): (&V3<T>, &Reciprocals<T>),
    (adot, ldot): (&V3<T>, T),
    omega: &V3<T>,
) -> V3<T> {
    // ȧ_i − l̇_i n_i = l_i ω_i × n_i (eq. 34): the part of ȧ_i normal to the strut.
    let w = *adot - *n * ldot;
    match code {
        JointCode::SS => n.cross(adot) * r.l,
        JointCode::US => {
            let wu = -w.dot(&f.v) * r.l_n_dot_c;
            let wv = w.dot(&f.u) * r.l_n_dot_c;
            f.u * wu + f.v * wv
        }
        JointCode::SU => {
            // Eq. 39 gains the platform's spin about c_i (docs/model.md, corrections).
            let wc = omega.dot(&f.c);
            let wu = -w.dot(&f.v) * r.l_n_dot_c + n.dot(&f.u) * wc * r.n_dot_c;
            let wv = w.dot(&f.u) * r.l_n_dot_c;
            f.u * wu + f.v * wv + f.c * wc
        }
    }
}

/// `1 / l_i`, `1 / (n_i · c_i)` and `1 / (l_i n_i · c_i)` of a strut (the last two 0 for
/// `SS`): eqs. 38–50 divide by them several times each, and a division costs as much as
/// five products.
#[derive(Debug, Clone, Copy)]
struct Reciprocals<T> {
    l: T,
    n_dot_c: T,
    l_n_dot_c: T,
}

impl<T: Lanes> Reciprocals<T> {
    #[inline(always)]
    fn of(code: JointCode, l: T, f: &Frame<T>) -> Self {
        let (one, zero) = (T::splat(1.0), T::splat(0.0));
        let l = one / l;
        if code == JointCode::SS {
            return Reciprocals {
                l,
                n_dot_c: zero,
                l_n_dot_c: zero,
            };
        }
        let n_dot_c = one / f.n_dot_c;
        Reciprocals {
            l,
            n_dot_c,
            l_n_dot_c: l * n_dot_c,
        }
    }
}

/// Strut angular velocities `ω_i` in W (eqs. 38–40 for `US`, eq. 47 for `SU`, eq. 49 for `SS`).
pub fn angular_velocities(
    m: &Machine,
    pose: &Pose,
    rates: &Rates,
    frames: &[UFrame; N_STRUTS],
) -> PerStrut3 {
    let mut out = [Vector3::zeros(); N_STRUTS];
    let geometry = m
        .joints
        .iter()
        .zip(frames)
        .zip(pose.n.iter().zip(pose.l.as_slice().iter()));
    let motion = rates.adot.iter().zip(rates.ldot.as_slice().iter());
    let omega = V3::from(&rates.omega);
    for (out, (((&code, f), (n, &l)), (adot, &ldot))) in out.iter_mut().zip(geometry.zip(motion)) {
        let f = Frame::from(f);
        let r = Reciprocals::of(code, l, &f);
        *out = omega_of(
            code,
            &f,
            (&V3::from(n), &r),
            (&V3::from(adot), ldot),
            &omega,
        )
        .into();
    }
    out
}

/// The linear map from the platform twist `(ẋ, ω)` to `ω_i`, derived independently of
/// eqs. 39–48: `ω_i = n_i × ȧ_i / l_i + s_i n_i`, where the axial spin `s_i` is fixed by the
/// joint — `ω_i · c_i = 0` (US), `(ω_i − ω) · c_i = 0` (SU), `s_i = 0` (SS). Agrees with
/// [`angular_velocities`] (checked in the tests); the direct mass matrix uses the same `s_i`
/// in closed form.
pub fn angular_velocity_map(
    m: &Machine,
    pose: &Pose,
    frames: &[UFrame; N_STRUTS],
) -> [Matrix3x6; 6] {
    let mut out = [Matrix3x6::zeros(); N_STRUTS];
    let geometry = pose.n.iter().zip(pose.l.as_slice().iter()).zip(&pose.r);
    let struts = m.joints.iter().zip(frames).zip(geometry);
    for (map, ((&code, f), ((&n, &l), r))) in out.iter_mut().zip(struts) {
        // ȧ_i = [I, −[r_i]×] (ẋ, ω), so n × ȧ_i / l = [[n]×, −[n]×[r_i]×] / l.
        let nx = crate::math::types::skew(&n);
        let mut g = Matrix3x6::zeros();
        g.fixed_view_mut::<3, 3>(0, 0).copy_from(&(nx / l));
        g.fixed_view_mut::<3, 3>(0, 3)
            .copy_from(&(-(nx * crate::math::types::skew(r)) / l));
        *map = match code {
            JointCode::SS => g,
            JointCode::US | JointCode::SU => {
                // s_i from c · (n × ȧ / l + s n) = c · ω (SU) or 0 (US).
                let mut srow = -(f.c.transpose() * g) / f.n_dot_c;
                if code == JointCode::SU {
                    for (s, c) in srow.as_mut_slice().iter_mut().skip(3).zip(f.c.as_slice()) {
                        *s += c / f.n_dot_c;
                    }
                }
                g + n * srow
            }
        };
    }
    out
}

/// Acceleration-level strut kinematics for all six struts.
#[derive(Debug, Clone, PartialEq)]
pub struct StrutMotion {
    /// U-joint frames (zero for `SS` struts).
    pub frames: [UFrame; N_STRUTS],
    /// Strut angular velocities `ω_i`, rad/s, in W.
    pub omega: PerStrut3,
    /// Strut angular accelerations `α_i`, rad/s², in W.
    pub alpha: PerStrut3,
    /// Accelerations of the COM of part 1 (moving), m/s² (eq. 51).
    pub a1: PerStrut3,
    /// Accelerations of the COM of part 2 (stationary), m/s² (eq. 52).
    pub a2: PerStrut3,
}

impl StrutMotion {
    /// All zero: a workspace for [`StrutMotion::update`].
    pub(crate) const ZERO: StrutMotion = StrutMotion {
        frames: [UFrame::ZERO; N_STRUTS],
        omega: [Vector3::new(0.0, 0.0, 0.0); N_STRUTS],
        alpha: [Vector3::new(0.0, 0.0, 0.0); N_STRUTS],
        a1: [Vector3::new(0.0, 0.0, 0.0); N_STRUTS],
        a2: [Vector3::new(0.0, 0.0, 0.0); N_STRUTS],
    };

    /// Strut angular velocities and accelerations, and the accelerations of the parts'
    /// centres of mass at distances `com = (l1, l2)` from `a_i` and `b_i` (eqs. 51–52).
    pub fn new(
        m: &Machine,
        pose: &Pose,
        rates: &Rates,
        accels: &Accels,
        com: (f64, f64),
    ) -> Result<Self> {
        let mut s = Self::ZERO;
        s.update(m, pose, rates, accels, com)?;
        Ok(s)
    }

    /// [`StrutMotion::new`] in place, every entry written, so that a workspace can be reused
    /// (the Newton–Euler terms hold one: [`StrutMotion::update_with`]). On an error the
    /// entries are unspecified.
    #[inline(always)]
    pub(crate) fn update(
        &mut self,
        m: &Machine,
        pose: &Pose,
        rates: &Rates,
        accels: &Accels,
        com: (f64, f64),
    ) -> Result<()> {
        let mut none = [Vector3::zeros(); N_STRUTS];
        self.update_with(m, pose, rates, accels, com, &NoTerm, &mut none)
    }

    /// [`StrutMotion::update`], and `term` of each strut into `terms` in the same pass.
    /// Returned by value instead, the frames were copied three times per Newton–Euler solve
    /// and the motion once more (400 of its 7 200 instructions).
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    pub(crate) fn update_with<S: StrutTerm>(
        &mut self,
        m: &Machine,
        pose: &Pose,
        rates: &Rates,
        accels: &Accels,
        com: (f64, f64),
        term: &S,
        terms: &mut PerStrut3,
    ) -> Result<()> {
        let vector =
            |a: &PerStrut3, i: usize| a.get(i).copied().unwrap_or(Vector3::repeat(f64::NAN));
        let scalar =
            |a: &crate::math::types::Vector6, i: usize| a.get(i).copied().unwrap_or(f64::NAN);
        let code = |i: usize| m.joints.get(i).copied().unwrap_or(JointCode::SS);
        let one = Platform {
            rot: M3::splat(&pose.rot),
            omega: V3::from(&rates.omega),
            alpha: V3::from(&accels.alpha),
            com,
        };
        let two = Platform {
            rot: M3::splat(&pose.rot),
            omega: V3::splat(&rates.omega),
            alpha: V3::splat(&accels.alpha),
            com,
        };
        // Two struts of one joint code at a time, in the lanes of SSE2 registers: the same
        // bits as one at a time (tested), with fewer instructions.
        for (i, j) in [(0, 1), (2, 3), (4, 5)] {
            if code(i) == code(j) {
                let v = |a: &PerStrut3| V3::pair(&vector(a, i), &vector(a, j));
                let e = |a: &crate::math::types::Vector6| pair(scalar(a, i), scalar(a, j));
                let s = StrutIn {
                    axis: v(&m.u_axes),
                    n: v(&pose.n),
                    l: e(&pose.l),
                    adot: v(&rates.adot),
                    ldot: e(&rates.ldot),
                    addot: v(&accels.addot),
                    lddot: e(&accels.lddot),
                };
                let out = motion_of(code(i), &s, &two)
                    .map_err(|(lane, measure)| u_joint_singular(i + lane, measure))?;
                self.store_pair(i, j, &out);
                let (ti, tj) = term.term(code(i), &s.n, s.l, &out).split();
                for (k, t) in [(i, ti), (j, tj)] {
                    if let Some(slot) = terms.get_mut(k) {
                        *slot = t;
                    }
                }
            } else {
                for k in [i, j] {
                    let v = |a: &PerStrut3| V3::from(&vector(a, k));
                    let s = StrutIn {
                        axis: v(&m.u_axes),
                        n: v(&pose.n),
                        l: scalar(&pose.l, k),
                        adot: v(&rates.adot),
                        ldot: scalar(&rates.ldot, k),
                        addot: v(&accels.addot),
                        lddot: scalar(&accels.lddot, k),
                    };
                    let out = motion_of(code(k), &s, &one)
                        .map_err(|(_, measure)| u_joint_singular(k, measure))?;
                    self.store(k, &out);
                    if let Some(t) = terms.get_mut(k) {
                        *t = term.term(code(k), &s.n, s.l, &out).into();
                    }
                }
            }
        }
        Ok(())
    }

    /// Struts `i` and `j` ← the two lanes of `out`.
    #[inline(always)]
    fn store_pair(&mut self, i: usize, j: usize, out: &StrutOut<f64x2>) {
        let split = |x: &V3<f64x2>| x.split();
        let f = &out.frame;
        let (u, v, c, w, a, a1, a2) = (
            split(&f.u),
            split(&f.v),
            split(&f.c),
            split(&out.omega),
            split(&out.alpha),
            split(&out.a1),
            split(&out.a2),
        );
        let [d0, d1] = f.n_dot_c.to_array();
        self.set(
            i,
            UFrame {
                u: u.0,
                v: v.0,
                c: c.0,
                n_dot_c: d0,
            },
            [w.0, a.0, a1.0, a2.0],
        );
        self.set(
            j,
            UFrame {
                u: u.1,
                v: v.1,
                c: c.1,
                n_dot_c: d1,
            },
            [w.1, a.1, a1.1, a2.1],
        );
    }

    /// Strut `i` ← `out`.
    #[inline(always)]
    fn store(&mut self, i: usize, out: &StrutOut<f64>) {
        let motion = [out.omega, out.alpha, out.a1, out.a2].map(Vector3::from);
        self.set(i, out.frame.into(), motion);
    }

    /// Strut `i` ← its frame and `[ω_i, α_i, a1_i, a2_i]`.
    #[inline(always)]
    fn set(&mut self, i: usize, frame: UFrame, [w, a, p1, p2]: [Vector3; 4]) {
        if let (Some(f), Some(wi), Some(ai), Some(a1), Some(a2)) = (
            self.frames.get_mut(i),
            self.omega.get_mut(i),
            self.alpha.get_mut(i),
            self.a1.get_mut(i),
            self.a2.get_mut(i),
        ) {
            (*f, *wi, *ai, *a1, *a2) = (frame, w, a, p1, p2);
        }
    }
}

/// The state of one strut (`T = f64`) or two (`f64x2`) that its motion depends on.
#[derive(Debug, Clone, Copy)]
pub(crate) struct StrutIn<T> {
    /// The U joint's fixed axis (in W for `US`, in P for `SU`).
    pub(crate) axis: V3<T>,
    pub(crate) n: V3<T>,
    pub(crate) l: T,
    pub(crate) adot: V3<T>,
    pub(crate) ldot: T,
    pub(crate) addot: V3<T>,
    pub(crate) lddot: T,
}

/// The platform's part of every strut's motion.
pub(crate) struct Platform<T> {
    pub(crate) rot: M3<T>,
    pub(crate) omega: V3<T>,
    pub(crate) alpha: V3<T>,
    /// The parts' centres of mass from `a_i` and `b_i`.
    pub(crate) com: (f64, f64),
}

/// One strut's (or two struts') entries of [`StrutMotion`].
pub(crate) struct StrutOut<T> {
    pub(crate) frame: Frame<T>,
    /// `ω_i`.
    pub(crate) omega: V3<T>,
    /// `α_i`.
    pub(crate) alpha: V3<T>,
    /// The acceleration of part 1's centre of mass (eq. 51).
    pub(crate) a1: V3<T>,
    /// The acceleration of part 2's centre of mass (eq. 52).
    pub(crate) a2: V3<T>,
}

/// A quantity of each strut that a caller computes from the strut's motion in the same pass,
/// while the motion is still in registers (Newton–Euler's moments `N_i`): for one strut or,
/// in lanes, two of the same joint code, with the same bits either way.
pub(crate) trait StrutTerm {
    /// The term of a strut of joint code `code` along `n`, of length `l`, moving as `motion`.
    fn term<T: Lanes>(&self, code: JointCode, n: &V3<T>, l: T, motion: &StrutOut<T>) -> V3<T>;
}

/// No term: [`StrutMotion::update`].
struct NoTerm;

impl StrutTerm for NoTerm {
    #[inline(always)]
    fn term<T: Lanes>(&self, _: JointCode, _: &V3<T>, _: T, _: &StrutOut<T>) -> V3<T> {
        V3::zero()
    }
}

/// Eqs. 37–52 for one strut (`T = f64`) or two of the same joint code (`f64x2`): its U-joint
/// frame, `ω_i`, `α_i` and the accelerations of its parts' centres of mass. `Err` as
/// [`frame_of`].
#[inline(always)]
pub(crate) fn motion_of<T: Lanes>(
    code: JointCode,
    s: &StrutIn<T>,
    p: &Platform<T>,
) -> core::result::Result<StrutOut<T>, (usize, f64)> {
    let f = frame_of(code, &s.axis, &s.n, &p.rot)?;
    let (n, l, add, ld, ldd) = (s.n, s.l, s.addot, s.ldot, s.lddot);
    let inv = Reciprocals::of(code, l, &f);
    let wi = omega_of(code, &f, (&n, &inv), (&s.adot, ld), &p.omega);
    let (w, alpha_p) = (p.omega, p.alpha);
    let two = T::splat(2.0);
    let wxn = wi.cross(&n);
    let wwn = wi.cross(&wxn);
    let alpha = match code {
        // Eq. 50 (printed `2 l_i ω_i`; it is `2 l̇_i ω_i`).
        JointCode::SS => (n.cross(&add) - wi * (two * ld)) * inv.l,
        JointCode::US | JointCode::SU => {
            // K: the part of α_i not along u_i, v_i (eq. 43 for US, eq. 48 for SU).
            let wu = wi.dot(&f.u);
            let wv = wi.dot(&f.v);
            let k = if code == JointCode::US {
                f.c * (wu * wv)
            } else {
                let (pu, pv, pc) = (w.dot(&f.u), w.dot(&f.v), w.dot(&f.c));
                f.c * (alpha_p.dot(&f.c) + wu * wv - two * wu * pv + pv * pu)
                    + f.u * (pc * pv - wv * pc)
            };
            // Eq. 46, less l_i K × n_i for SU (docs/model.md, corrections).
            let ap = add - k.cross(&n) * l - n * ldd - wxn * (two * ld) - wwn * l;
            let au = -ap.dot(&f.v) * inv.l_n_dot_c;
            let av = ap.dot(&f.u) * inv.l_n_dot_c;
            f.u * au + f.v * av + k
        }
    };
    let axn = alpha.cross(&n);
    let (l1, l2) = (T::splat(p.com.0), T::splat(p.com.1));
    Ok(StrutOut {
        frame: f,
        omega: wi,
        a1: (wwn + axn) * (l - l1) + wxn * (two * ld) + n * ldd,
        a2: (wwn + axn) * l2,
        alpha,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::types::{Pose6, Vector6};
    use proptest::prelude::*;

    fn state() -> impl Strategy<Value = (Pose6, Vector6, Vector6)> {
        let u = || prop::array::uniform6(-1.0..1.0f64).prop_map(Vector6::from);
        (u(), u(), u()).prop_map(|(a, b, c)| {
            let home = Pose6::new(0.0, 0.3, 0.0, 0.0, -core::f64::consts::FRAC_PI_2, 0.0);
            let s = Vector6::new(0.2, 0.2, 0.2, 0.3, 0.3, 0.3);
            (home + a.component_mul(&s), b, c)
        })
    }

    fn motion(m: &Machine, q: &Pose6, qd: &Vector6, qdd: &Vector6) -> StrutMotion {
        let p = Pose::new(m, q).unwrap();
        let r = Rates::new(&p, qd).unwrap();
        let a = Accels::new(&p, &r, qdd).unwrap();
        let mp = m.mass_properties().unwrap();
        StrutMotion::new(
            m,
            &p,
            &r,
            &a,
            (mp.part1.com_distance, mp.part2.com_distance),
        )
        .unwrap()
    }

    proptest! {
        #[test]
        fn omega_satisfies_joint_constraints((q, qd, qdd) in state()) {
            for j in [JointCode::US, JointCode::SU, JointCode::SS] {
                let m = Machine::ingersoll(j);
                let p = Pose::new(&m, &q).unwrap();
                let r = Rates::new(&p, &qd).unwrap();
                let s = motion(&m, &q, &qd, &qdd);
                for i in 0..6 {
                    // Eq. 34.
                    let lhs = s.omega[i].cross(&p.n[i]) * p.l[i] + p.n[i] * r.ldot[i];
                    prop_assert!((lhs - r.adot[i]).norm() < 1e-12);
                    let c = s.frames[i].c;
                    let joint = match j {
                        JointCode::US => s.omega[i].dot(&c),
                        JointCode::SU => (s.omega[i] - r.omega).dot(&c),
                        JointCode::SS => s.omega[i].dot(&p.n[i]),
                    };
                    prop_assert!(joint.abs() < 1e-12);
                }
                let map = angular_velocity_map(&m, &p, &s.frames);
                let twist = Vector6::new(qd[0], qd[1], qd[2], r.omega.x, r.omega.y, r.omega.z);
                for i in 0..6 {
                    prop_assert!((map[i] * twist - s.omega[i]).norm() < 1e-12);
                }
            }
        }

        #[test]
        fn alpha_is_the_derivative_of_omega((q, qd, qdd) in state()) {
            for j in [JointCode::US, JointCode::SU, JointCode::SS] {
                let m = Machine::ingersoll(j);
                let w = |t: f64| {
                    motion(&m, &(q + qd * t + qdd * (0.5 * t * t)), &(qd + qdd * t), &qdd).omega
                };
                let h = 1e-5;
                let (wp, wm) = (w(h), w(-h));
                let s = motion(&m, &q, &qd, &qdd);
                for i in 0..6 {
                    let fd = (wp[i] - wm[i]) / (2.0 * h);
                    prop_assert!((fd - s.alpha[i]).norm() < 1e-7 * (1.0 + fd.norm()),
                        "{j:?} strut {i}: fd {fd} vs {}", s.alpha[i]);
                }
            }
        }

        #[test]
        fn part_accelerations_are_second_derivatives_of_positions((q, qd, qdd) in state()) {
            let m = Machine::ingersoll(JointCode::SU);
            let com = |t: f64| {
                let p = Pose::new(&m, &(q + qd * t + qdd * (0.5 * t * t))).unwrap();
                let b = m.base_points();
                let mp = m.mass_properties().unwrap();
                let c1: PerStrut3 = core::array::from_fn(|i| b[i] + p.n[i] * (p.l[i] - mp.part1.com_distance));
                let c2: PerStrut3 = core::array::from_fn(|i| b[i] + p.n[i] * mp.part2.com_distance);
                (c1, c2)
            };
            let h = 1e-4;
            let ((p1, p2), (z1, z2), (m1, m2)) = (com(h), com(0.0), com(-h));
            let s = motion(&m, &q, &qd, &qdd);
            for i in 0..6 {
                let f1 = (p1[i] - z1[i] * 2.0 + m1[i]) / (h * h);
                let f2 = (p2[i] - z2[i] * 2.0 + m2[i]) / (h * h);
                prop_assert!((f1 - s.a1[i]).norm() < 1e-5 * (1.0 + f1.norm()));
                prop_assert!((f2 - s.a2[i]).norm() < 1e-5 * (1.0 + f2.norm()));
            }
        }
    }

    proptest! {
        /// Two struts in the lanes of SSE2 registers give the bits of each strut alone, and a
        /// U joint at its singular axis is refused with the error of the strut-by-strut
        /// frames, in every lane.
        #[test]
        fn pairs_are_the_bits_of_one_strut_at_a_time((q, qd, qdd) in state(), bad in 0usize..7) {
            let mut mixed = Machine::ingersoll(JointCode::US);
            mixed.joints[1] = JointCode::SU;
            mixed.joints[4] = JointCode::SS;
            let machines = [JointCode::SS, JointCode::US, JointCode::SU].map(Machine::ingersoll);
            for m in machines.iter().chain([&mixed]) {
                let mut m = m.clone();
                let p = Pose::new(&m, &q).unwrap();
                if bad < 6 && m.joints[bad] != JointCode::SS {
                    // Strut `bad`'s U axis along the strut.
                    m.u_axes[bad] = match m.joints[bad] {
                        JointCode::SU => p.rot.transpose() * p.n[bad],
                        _ => p.n[bad],
                    };
                }
                let r = Rates::new(&p, &qd).unwrap();
                let a = Accels::new(&p, &r, &qdd).unwrap();
                let com = (0.8, 0.7);
                let got = StrutMotion::new(&m, &p, &r, &a, com);
                let frames = u_frames(&m, &p);
                let Ok(got) = got else {
                    prop_assert_eq!(format!("{:?}", got.err()), format!("{:?}", frames.err()));
                    continue;
                };
                prop_assert!(frames.is_ok());
                let platform = Platform {
                    rot: M3::splat(&p.rot),
                    omega: V3::from(&r.omega),
                    alpha: V3::from(&a.alpha),
                    com,
                };
                for i in 0..N_STRUTS {
                    let v = |x: &Vector3| V3::from(x);
                    let s = StrutIn {
                        axis: v(&m.u_axes[i]), n: v(&p.n[i]), l: p.l[i], adot: v(&r.adot[i]),
                        ldot: r.ldot[i], addot: v(&a.addot[i]), lddot: a.lddot[i],
                    };
                    let one = motion_of(m.joints[i], &s, &platform).unwrap();
                    let mut want = StrutMotion::ZERO;
                    want.store(i, &one);
                    let bits = |s: &StrutMotion| {
                        format!("{:?}", (s.frames[i], s.omega[i], s.alpha[i], s.a1[i], s.a2[i]))
                    };
                    prop_assert_eq!(bits(&got), bits(&want), "strut {}", i);
                }
            }
        }
    }

    #[test]
    fn update_writes_every_entry_of_a_used_workspace() {
        // A workspace full of NaN, and one left by a machine of other joints, give the bits
        // of a fresh one: nothing of a former state survives an update.
        let (q, qd, qdd) = (
            Pose6::new(0.1, 0.35, -0.05, 0.2, -1.3, 0.1),
            Vector6::new(0.1, -0.2, 0.05, 0.3, -0.1, 0.2),
            Vector6::new(0.5, 0.2, -0.3, 0.1, 0.4, -0.2),
        );
        let nan = Vector3::from_element(f64::NAN);
        let garbage = StrutMotion {
            frames: [UFrame {
                u: nan,
                v: nan,
                c: nan,
                n_dot_c: f64::NAN,
            }; N_STRUTS],
            omega: [nan; N_STRUTS],
            alpha: [nan; N_STRUTS],
            a1: [nan; N_STRUTS],
            a2: [nan; N_STRUTS],
        };
        let mut mixed = Machine::ingersoll(JointCode::US);
        mixed.joints = [
            JointCode::SS,
            JointCode::US,
            JointCode::SU,
            JointCode::SS,
            JointCode::SU,
            JointCode::US,
        ];
        let machines = [JointCode::SS, JointCode::US, JointCode::SU].map(Machine::ingersoll);
        for m in machines.iter().chain([&mixed]) {
            let fresh = motion(m, &q, &qd, &qdd);
            let (p, mp) = (Pose::new(m, &q).unwrap(), m.mass_properties().unwrap());
            let r = Rates::new(&p, &qd).unwrap();
            let a = Accels::new(&p, &r, &qdd).unwrap();
            let com = (mp.part1.com_distance, mp.part2.com_distance);
            for other in machines.iter().chain([&mixed]) {
                let mut used = motion(other, &q, &qd, &qdd);
                used.update(m, &p, &r, &a, com).unwrap();
                assert_eq!(format!("{used:?}"), format!("{fresh:?}"));
            }
            let mut used = garbage.clone();
            used.update(m, &p, &r, &a, com).unwrap();
            assert_eq!(format!("{used:?}"), format!("{fresh:?}"));
        }
    }

    #[test]
    fn strut_along_its_u_axis_is_an_error() {
        // Give strut 0 a U axis along its own direction at home.
        let mut m = Machine::ingersoll(JointCode::US);
        let home = Pose6::new(0.0, 0.3, 0.0, 0.0, -core::f64::consts::FRAC_PI_2, 0.0);
        let p = Pose::new(&m, &home).unwrap();
        m.u_axes[0] = p.n[0];
        assert!(matches!(
            u_frames(&m, &p),
            Err(HexaError::UJointSingular { strut: 0, .. })
        ));
    }
}
