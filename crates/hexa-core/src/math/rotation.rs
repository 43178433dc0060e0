//! Orientation: the Euler-angle conventions of `q[3..6]`, their rotation `W_R_P` (eq. 3 for
//! the paper's z-x-z), the Euler-rate → angular-velocity map `T` (eq. 4, with its top-right
//! entry corrected to `sin phi sin theta`, as eq. 16 has it), `dT/dt` (eq. 5), and the
//! inverse: the angles of a rotation matrix.
//!
//! One generic formulation serves every sequence. An intrinsic sequence `ABC` with angles
//! `(e0, e1, e2)` is `R = R_A(e0) R_B(e1) R_C(e2)`; the columns of `T` are
//! `e_A, R_A e_B, R_A R_B e_C`, and since each column turns with the frames before it,
//! `dT/dt` has columns `0, ė0 t0 × t1, (ė0 t0 + ė1 t1) × t2`. An extrinsic sequence `abc`
//! with angles `(q3, q4, q5)` is `R = R_c(q5) R_b(q4) R_a(q3)`: the intrinsic `CBA` with the
//! angles reversed, so it reuses all of the above with the order of angles and of `T`'s
//! columns reversed.

use core::f64::consts::PI;
#[cfg(not(feature = "std"))]
use num_traits::Float as _;

use crate::math::trig::{sin_cos, sin_cos_pair};
use crate::math::types::{Matrix3, Vector3};

/// An Euler-angle convention for `q[3..6]`: three rotation axes and whether they are the
/// rotating (intrinsic) or the fixed (extrinsic) axes. Spelled as scipy's
/// `Rotation.from_euler` spells it: `"ZXZ"` (uppercase, intrinsic) is the paper's, `"xyz"`
/// (lowercase, extrinsic) is roll–pitch–yaw about the fixed X, Y, Z axes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct EulerSequence {
    /// The axes (0 = X, 1 = Y, 2 = Z) in the order of the *intrinsic* product
    /// `R = R_{axes[0]}(e0) R_{axes[1]}(e1) R_{axes[2]}(e2)`.
    axes: [usize; 3],
    /// Whether `(e0, e1, e2) = (q5, q4, q3)` (extrinsic sequences) rather than `(q3, q4, q5)`.
    reversed: bool,
}

/// Within rounding of the singular set, `|sin e1|` (proper Euler) or `|cos e1|`
/// (Tait–Bryan) below this, the first and third angles are not separately defined by a
/// rotation matrix; [`EulerSequence::angles`] then keeps the reference's first angle and
/// puts the whole turn into the third (costing at most `π · 1e-14` in the matrix). Anywhere
/// else, however close, the first angle is read off the matrix: ill-conditioned there, but
/// the third angle is then fitted to what is left, so that the triple reproduces the matrix
/// to rounding (an error in e0 of δ costs only `|sin e1|·δ` in the matrix).
pub const GIMBAL_LOCK: f64 = 1e-14;

/// Largest `|angle|`, rad, accepted as a reference for [`EulerSequence::angles`] at the
/// API boundary: beyond it a multiple of 2π can no longer be added to an angle without
/// losing digits of the result.
pub const MAX_REFERENCE_ANGLE: f64 = 1e6;

/// Elementary rotation by `angle` about world axis `axis` (0, 1, 2).
#[inline(always)]
fn axis_rotation(axis: usize, s: f64, c: f64) -> Matrix3 {
    match axis {
        0 => Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c),
        1 => Matrix3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c),
        _ => Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0),
    }
}

/// `m ← m R_axis(angle)`: a right-multiplication by an elementary rotation only mixes the
/// two columns normal to its axis (12 multiplications instead of a 3×3 product's 27).
#[inline(always)]
fn turn_columns(m: &mut Matrix3, axis: usize, s: f64, c: f64) {
    let (a1, a2) = ((axis + 1) % 3, (axis + 2) % 3);
    let (u, w) = (m.column(a1).into_owned(), m.column(a2).into_owned());
    m.set_column(a1, &(u * c + w * s));
    m.set_column(a2, &(w * c - u * s));
}

/// `R = R_I(e0) R_J(e1) R_K(e2)` and the two turning columns of `T`, `R_I e_J` and
/// `R_I R_J e_K`.
#[inline(always)]
fn kernel<const I: usize, const J: usize, const K: usize>(
    e: &Vector3,
) -> (Matrix3, Vector3, Vector3) {
    let [(s0, c0), (s2, c2)] = sin_cos_pair(e.x, e.z);
    let (s1, c1) = sin_cos(e.y);
    let mut rot = axis_rotation(I, s0, c0);
    let t1 = rot.column(J).into_owned();
    turn_columns(&mut rot, J, s1, c1);
    let t2 = rot.column(K).into_owned();
    turn_columns(&mut rot, K, s2, c2);
    (rot, t1, t2)
}

/// The rotation of one axis triple, as a type, for [`EulerSequence::dispatch`] (crate-only:
/// only `dispatch` pairs a kernel with the sequence of its own axes).
pub(crate) trait RotationKernel {
    /// `W_R_P` and the two turning columns of `T` (see [`kernel`]) for the angles
    /// `a = q[3..6]` of `seq`, whose axes are this kernel's.
    fn kernel(seq: &EulerSequence, a: &Vector3) -> (Matrix3, Vector3, Vector3);

    /// `W_R_P` alone.
    #[inline(always)]
    fn rotation(seq: &EulerSequence, a: &Vector3) -> Matrix3 {
        Self::kernel(seq, a).0
    }
}

/// The kernel of the intrinsic axes `I, J, K`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Axes<const I: usize, const J: usize, const K: usize>;

impl<const I: usize, const J: usize, const K: usize> RotationKernel for Axes<I, J, K> {
    #[inline(always)]
    fn kernel(seq: &EulerSequence, a: &Vector3) -> (Matrix3, Vector3, Vector3) {
        const { assert!(I < 3 && J < 3 && K < 3 && I != J && J != K) };
        kernel::<I, J, K>(&seq.intrinsic(a))
    }
}

/// A computation that uses a rotation, run by [`EulerSequence::dispatch`] with the kernel of
/// the machine's sequence.
pub(crate) trait WithRotation {
    /// What the computation returns.
    type Output;
    /// Runs the computation with kernel `R` (the kernel of `seq`).
    fn run<R: RotationKernel>(self, seq: &EulerSequence) -> Self::Output;
}

/// [`EulerSequence::rotation`] as a [`WithRotation`] task.
struct RotationOf<'a>(&'a Vector3);

impl WithRotation for RotationOf<'_> {
    type Output = Matrix3;
    #[inline(always)]
    fn run<R: RotationKernel>(self, seq: &EulerSequence) -> Matrix3 {
        R::rotation(seq, self.0)
    }
}

/// [`EulerSequence::rotation_and_rate_map`]'s kernel as a [`WithRotation`] task.
struct KernelOf<'a>(&'a Vector3);

impl WithRotation for KernelOf<'_> {
    type Output = (Matrix3, Vector3, Vector3);
    #[inline(always)]
    fn run<R: RotationKernel>(self, seq: &EulerSequence) -> Self::Output {
        R::kernel(seq, self.0)
    }
}

/// Entry `(r, c)` of `m`, NaN out of range (no caller makes such an index; a NaN would show it).
#[inline]
fn entry(m: &Matrix3, r: usize, c: usize) -> f64 {
    m.get((r, c)).copied().unwrap_or(f64::NAN)
}

/// `angle` shifted by a multiple of 2π to lie within π of `reference`.
#[inline]
fn near(angle: f64, reference: f64) -> f64 {
    angle - (2.0 * PI) * ((angle - reference) / (2.0 * PI)).round()
}

impl EulerSequence {
    /// The paper's z-x-z (eq. 3): rotate phi about Z, theta about the new x, psi about the new z.
    pub const ZXZ: EulerSequence = EulerSequence {
        axes: [2, 0, 2],
        reversed: false,
    };

    /// Parses a three-letter sequence: all uppercase (intrinsic) or all lowercase
    /// (extrinsic), from `x, y, z`, with no two consecutive letters equal. `None` otherwise.
    pub fn parse(s: &str) -> Option<Self> {
        let &[b0, b1, b2] = s.as_bytes() else {
            return None;
        };
        let b = [b0, b1, b2];
        let upper = b.iter().all(|c| matches!(c, b'X' | b'Y' | b'Z'));
        let lower = b.iter().all(|c| matches!(c, b'x' | b'y' | b'z'));
        if !(upper || lower) {
            return None;
        }
        let ax = |c: u8| usize::from(c.to_ascii_lowercase() - b'x');
        let (a0, a1, a2) = (ax(b0), ax(b1), ax(b2));
        if a0 == a1 || a1 == a2 {
            return None;
        }
        Some(if upper {
            EulerSequence {
                axes: [a0, a1, a2],
                reversed: false,
            }
        } else {
            EulerSequence {
                axes: [a2, a1, a0],
                reversed: true,
            }
        })
    }

    /// The sequence as it is spelled in a machine file (`"ZXZ"`, `"xyz"`, …).
    pub fn as_str(&self) -> &'static str {
        const U: [&str; 27] = names(b'X');
        const L: [&str; 27] = names(b'x');
        let [a, b, c] = if self.reversed {
            [self.axes[2], self.axes[1], self.axes[0]]
        } else {
            self.axes
        };
        // Each axis is 0, 1 or 2 (`parse` and the constants make no other), so k < 27.
        let k = 9 * a + 3 * b + c;
        let names = if self.reversed { &L } else { &U };
        names.get(k).copied().unwrap_or("???")
    }

    /// Whether the first and last axes are the same (`ZXZ`, `yzy`, …): the middle angle's
    /// singular set is then `sin q4 = 0`; otherwise (Tait–Bryan, `xyz`, `ZYX`, …) `cos q4 = 0`.
    pub fn is_proper_euler(&self) -> bool {
        self.axes[0] == self.axes[2]
    }

    /// The axes `(I, J, K)` of the intrinsic product `R = R_I(e0) R_J(e1) R_K(e2)`, and
    /// whether `(e0, e1, e2) = (q5, q4, q3)` (extrinsic sequences).
    pub(crate) fn intrinsic_axes(&self) -> ([usize; 3], bool) {
        (self.axes, self.reversed)
    }

    /// Whether the angles are about the fixed axes (lowercase spelling).
    pub fn is_extrinsic(&self) -> bool {
        self.reversed
    }

    /// The angles of the intrinsic product, `(e0, e1, e2)`, from `q[3..6]`.
    #[inline(always)]
    fn intrinsic(&self, a: &Vector3) -> Vector3 {
        if self.reversed {
            Vector3::new(a.z, a.y, a.x)
        } else {
            *a
        }
    }

    /// `W_R_P` for the angles `a = q[3..6]` (eq. 3 for z-x-z).
    ///
    /// # Example
    /// ```
    /// use hexa_core::math::rotation::EulerSequence;
    /// use hexa_core::Vector3;
    /// let r = EulerSequence::ZXZ.rotation(&Vector3::new(0.0, -std::f64::consts::FRAC_PI_2, 0.0));
    /// // At the paper's home the platform z axis points up, along world +Y.
    /// assert!((r.column(2) - Vector3::new(0.0, 1.0, 0.0)).norm() < 1e-15);
    /// ```
    // Out of line: inlined, its twelve kernels cost forward kinematics 1.2 % more instructions
    // (spills); the servo-loop `ik` inlines one kernel through `dispatch` instead.
    #[inline(never)]
    pub fn rotation(&self, a: &Vector3) -> Matrix3 {
        self.dispatch(RotationOf(a))
    }

    /// Runs `task` with the kernel of this sequence's axes, chosen by one dispatch, so that
    /// a caller on the servo-loop path gets its own copy of its whole computation per
    /// sequence, with the rotation inlined into it: out of line, the rotation cost `ik` 40 % of
    /// its time, for 10 % more instructions (BENCHMARKS.md).
    #[inline(always)]
    pub(crate) fn dispatch<T: WithRotation>(&self, task: T) -> T::Output {
        match self.axes {
            [0, 1, 2] => task.run::<Axes<0, 1, 2>>(self),
            [0, 2, 1] => task.run::<Axes<0, 2, 1>>(self),
            [1, 0, 2] => task.run::<Axes<1, 0, 2>>(self),
            [1, 2, 0] => task.run::<Axes<1, 2, 0>>(self),
            [2, 0, 1] => task.run::<Axes<2, 0, 1>>(self),
            [2, 1, 0] => task.run::<Axes<2, 1, 0>>(self),
            [0, 1, 0] => task.run::<Axes<0, 1, 0>>(self),
            [0, 2, 0] => task.run::<Axes<0, 2, 0>>(self),
            [1, 0, 1] => task.run::<Axes<1, 0, 1>>(self),
            [1, 2, 1] => task.run::<Axes<1, 2, 1>>(self),
            [2, 0, 2] => task.run::<Axes<2, 0, 2>>(self),
            _ => task.run::<Axes<2, 1, 2>>(self),
        }
    }

    /// `W_R_P` and `T` together (they share the partial products `R_A`, `R_A R_B`).
    #[inline]
    pub fn rotation_and_rate_map(&self, a: &Vector3) -> (Matrix3, Matrix3) {
        // One kernel, instantiated per axis triple so that every axis index is a constant
        // (the servo-loop paths run this once per pose): a dispatch, not twelve formulas.
        let (rot, t1, t2) = self.dispatch(KernelOf(a));
        let t0 = Vector3::ith(self.axes[0], 1.0);
        let t = if self.reversed {
            Matrix3::from_columns(&[t2, t1, t0])
        } else {
            Matrix3::from_columns(&[t0, t1, t2])
        };
        (rot, t)
    }

    /// `T` with `ω = T · (q̇3, q̇4, q̇5)`, ω in W (eq. 4 for z-x-z). Singular where
    /// [`Self::formulation_margin`] is 0.
    #[inline]
    pub fn rate_map(&self, a: &Vector3) -> Matrix3 {
        self.rotation_and_rate_map(a).1
    }

    /// `dT/dt` from `T` and the angle rates `ad = (q̇3, q̇4, q̇5)` (the second matrix of eq. 5,
    /// also eq. 26's lower block): the columns of `T` turn with the frames before them.
    #[inline]
    pub fn rate_map_dot(&self, t: &Matrix3, ad: &Vector3) -> Matrix3 {
        let (c0, c1, c2, d0, d1) = if self.reversed {
            (t.column(2), t.column(1), t.column(0), ad.z, ad.y)
        } else {
            (t.column(0), t.column(1), t.column(2), ad.x, ad.y)
        };
        let dc1 = c0.cross(&c1) * d0;
        let dc2 = (c0 * d0 + c1 * d1).cross(&c2);
        if self.reversed {
            Matrix3::from_columns(&[dc2, dc1, Vector3::zeros()])
        } else {
            Matrix3::from_columns(&[Vector3::zeros(), dc1, dc2])
        }
    }

    /// Distance from the convention's singular set, `|det T|`: `|sin q4|` for proper Euler
    /// sequences, `|cos q4|` for Tait–Bryan ones. There `T` loses rank and Euler rates of a
    /// finite angular velocity are unbounded.
    #[inline]
    pub fn formulation_margin(&self, a: &Vector3) -> f64 {
        if self.is_proper_euler() {
            a.y.sin().abs()
        } else {
            a.y.cos().abs()
        }
    }

    /// The angles `q[3..6]` of a rotation matrix `rot` (assumed orthonormal, det +1). Of the
    /// two triples that give `rot`, the one nearest to `reference` is returned, each angle
    /// within π of the reference's (`reference` within ±[`MAX_REFERENCE_ANGLE`]). Within
    /// rounding of the singular set ([`GIMBAL_LOCK`]) the first angle of the intrinsic
    /// product is the reference's and the third takes the rest of the turn. Near the set the
    /// split between the first and third angle is ill-conditioned (only their sum or
    /// difference is well defined) and follows the matrix's last digits. Everywhere,
    /// `rotation(angles(rot, r)) == rot` to rounding.
    pub fn angles(&self, rot: &Matrix3, reference: &Vector3) -> Vector3 {
        let [i, j, k] = self.axes;
        let eref = self.intrinsic(reference);
        // The axes are 0, 1 or 2, so every (r, c) here is in range (NaN would show one not).
        let m = |r: usize, c: usize| entry(rot, r, c);
        // Middle angle in its principal range: [0, π] (proper Euler) or [−π/2, π/2].
        let (e1, locked) = if i == k {
            let l = 3 - i - j;
            let s = m(i, j).hypot(m(i, l));
            (s.atan2(m(i, i)), s < GIMBAL_LOCK)
        } else {
            let eps = if (j + 3 - i) % 3 == 1 { 1.0 } else { -1.0 };
            let c = m(i, i).hypot(m(i, j));
            ((eps * m(i, k)).atan2(c), c < GIMBAL_LOCK)
        };
        let e0 = if locked {
            eref.x
        } else {
            // e0 from the column of rot along the last axis: R e_k = R_i(e0) R_j(e1) e_k.
            self.first_angle(rot, e1)
        };
        // The third angle from what is left, R_k(e2) = (R_i(e0) R_j(e1))ᵀ R, so that the
        // triple reproduces rot even where e0 is ill-conditioned.
        let (s0, c0) = e0.sin_cos();
        let (s1, c1) = e1.sin_cos();
        let rest = (axis_rotation(i, s0, c0) * axis_rotation(j, s1, c1)).tr_mul(rot);
        let (k1, k2) = ((k + 1) % 3, (k + 2) % 3);
        let r = |r: usize, c: usize| entry(&rest, r, c);
        let e2 = (r(k2, k1) - r(k1, k2)).atan2(r(k1, k1) + r(k2, k2));
        let first = Vector3::new(near(e0, eref.x), near(e1, eref.y), near(e2, eref.z));
        // The twin: (e0 + π, e1', e2 + π) with e1' = −e1 (proper Euler) or π − e1
        // (Tait–Bryan) is the same rotation. Locked, the first angle is the reference's.
        let best = if locked {
            first
        } else {
            let e1_twin = if i == k { -e1 } else { PI - e1 };
            let twin = Vector3::new(
                near(e0 + PI, eref.x),
                near(e1_twin, eref.y),
                near(e2 + PI, eref.z),
            );
            if (twin - eref).norm_squared() < (first - eref).norm_squared() {
                twin
            } else {
                first
            }
        };
        if self.reversed {
            Vector3::new(best.z, best.y, best.x)
        } else {
            best
        }
    }

    /// The first intrinsic angle `e0` given the middle one, from `R e_k = R_i(e0) R_j(e1) e_k`:
    /// `R_i(e0)ᵀ (R e_k) = R_j(e1) e_k`, a rotation about axis i in the plane normal to it.
    fn first_angle(&self, rot: &Matrix3, e1: f64) -> f64 {
        let [i, j, k] = self.axes;
        let (s1, c1) = e1.sin_cos();
        let target = axis_rotation(j, s1, c1).column(k).into_owned();
        let have = rot.column(k).into_owned();
        // Angle about axis i taking `target` to `have`, in the plane normal to axis i.
        let (i1, i2) = ((i + 1) % 3, (i + 2) % 3);
        let at = |v: &Vector3, r: usize| v.get(r).copied().unwrap_or(f64::NAN);
        let ang_have = at(&have, i2).atan2(at(&have, i1));
        let ang_target = at(&target, i2).atan2(at(&target, i1));
        ang_have - ang_target
    }
}

/// The 27 three-letter strings over `x, y, z` (or `X, Y, Z`), indexed by `9a + 3b + c`.
const fn names(base: u8) -> [&'static str; 27] {
    if base == b'X' {
        [
            "XXX", "XXY", "XXZ", "XYX", "XYY", "XYZ", "XZX", "XZY", "XZZ", "YXX", "YXY", "YXZ",
            "YYX", "YYY", "YYZ", "YZX", "YZY", "YZZ", "ZXX", "ZXY", "ZXZ", "ZYX", "ZYY", "ZYZ",
            "ZZX", "ZZY", "ZZZ",
        ]
    } else {
        [
            "xxx", "xxy", "xxz", "xyx", "xyy", "xyz", "xzx", "xzy", "xzz", "yxx", "yxy", "yxz",
            "yyx", "yyy", "yyz", "yzx", "yzy", "yzz", "zxx", "zxy", "zxz", "zyx", "zyy", "zyz",
            "zzx", "zzy", "zzz",
        ]
    }
}

impl Default for EulerSequence {
    fn default() -> Self {
        Self::ZXZ
    }
}

/// All 24 accepted spellings: the 12 sequences, intrinsic then extrinsic.
pub const ALL_SEQUENCES: [&str; 24] = [
    "XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX", "XYX", "XZX", "YXY", "YZY", "ZXZ", "ZYZ", "xyz",
    "xzy", "yxz", "yzx", "zxy", "zyx", "xyx", "xzx", "yxy", "yzy", "zxz", "zyz",
];

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use proptest::prelude::*;

    fn unskew(m: &Matrix3) -> Vector3 {
        Vector3::new(
            m[(2, 1)] - m[(1, 2)],
            m[(0, 2)] - m[(2, 0)],
            m[(1, 0)] - m[(0, 1)],
        ) * 0.5
    }

    fn seq(s: &str) -> EulerSequence {
        EulerSequence::parse(s).unwrap()
    }

    fn elementary(axis: usize, a: f64) -> Matrix3 {
        let ax = nalgebra::Unit::new_normalize(Vector3::ith(axis, 1.0));
        nalgebra::Rotation3::from_axis_angle(&ax, a).into_inner()
    }

    #[test]
    fn parse_and_spell_all_24() {
        for s in ALL_SEQUENCES {
            assert_eq!(seq(s).as_str(), s);
        }
        for bad in ["", "ZX", "ZXZX", "ZZX", "XYY", "ZXz", "abc", "X Y", "zxZ"] {
            assert!(EulerSequence::parse(bad).is_none(), "{bad:?}");
        }
        assert_eq!(seq("ZXZ"), EulerSequence::ZXZ);
    }

    #[test]
    fn rotation_is_the_product_of_elementary_rotations() {
        let a = Vector3::new(0.3, -1.2, 0.7);
        for s in ALL_SEQUENCES {
            let b = s.as_bytes();
            let ax = |c: u8| usize::from(c.to_ascii_lowercase() - b'x');
            let (r0, r1, r2) = (
                elementary(ax(b[0]), a.x),
                elementary(ax(b[1]), a.y),
                elementary(ax(b[2]), a.z),
            );
            // Intrinsic: R0 R1 R2; extrinsic (fixed axes, first applied first): R2 R1 R0.
            let expected = if b[0].is_ascii_uppercase() {
                r0 * r1 * r2
            } else {
                r2 * r1 * r0
            };
            assert_relative_eq!(seq(s).rotation(&a), expected, epsilon = 1e-15);
        }
    }

    #[test]
    fn zxz_rate_map_is_eq_4_corrected() {
        let (f, t) = (0.4f64, -1.1f64);
        let (sf, cf, st, ct) = (f.sin(), f.cos(), t.sin(), t.cos());
        let expected = Matrix3::new(0.0, cf, sf * st, 0.0, sf, -cf * st, 1.0, 0.0, ct);
        let got = EulerSequence::ZXZ.rate_map(&Vector3::new(f, t, 0.9));
        assert_relative_eq!(got, expected, epsilon = 1e-15);
    }

    #[test]
    fn angles_on_the_singular_set_reproduce_the_rotation() {
        for s in ALL_SEQUENCES {
            let sq = seq(s);
            let mids: &[f64] = if sq.is_proper_euler() {
                &[0.0, PI, -PI]
            } else {
                &[core::f64::consts::FRAC_PI_2, -core::f64::consts::FRAC_PI_2]
            };
            for &mid in mids {
                let a = Vector3::new(0.7, mid, -0.4);
                let (a, r) = if sq.is_extrinsic() {
                    (
                        Vector3::new(a.z, a.y, a.x),
                        sq.rotation(&Vector3::new(a.z, a.y, a.x)),
                    )
                } else {
                    (a, sq.rotation(&a))
                };
                let back = sq.angles(&r, &Vector3::new(0.1, 0.2, 0.3));
                assert_relative_eq!(sq.rotation(&back), r, epsilon = 4e-15);
                assert!(sq.formulation_margin(&a) < 1e-15);
            }
        }
    }

    proptest! {
        /// ω from the skew part of Ṙ Rᵀ (central differences) equals T · ȧ, every sequence.
        #[test]
        fn rate_map_matches_finite_differences(
            k in 0usize..24,
            a in prop::array::uniform3(-3.0..3.0f64),
            ad in prop::array::uniform3(-1.0..1.0f64),
        ) {
            let sq = seq(ALL_SEQUENCES[k]);
            let (a, ad) = (Vector3::from(a), Vector3::from(ad));
            let h = 1e-6;
            let r = |s: f64| sq.rotation(&(a + ad * s));
            let rdot = (r(h) - r(-h)) / (2.0 * h);
            let omega_fd = unskew(&(rdot * r(0.0).transpose()));
            let omega = sq.rate_map(&a) * ad;
            prop_assert!((omega - omega_fd).norm() < 1e-8 * (1.0 + omega.norm()));
        }

        /// dT/dt against central differences of T along a + ȧ t.
        #[test]
        fn rate_map_dot_matches_finite_differences(
            k in 0usize..24,
            a in prop::array::uniform3(-3.0..3.0f64),
            ad in prop::array::uniform3(-1.0..1.0f64),
        ) {
            let sq = seq(ALL_SEQUENCES[k]);
            let (a, ad) = (Vector3::from(a), Vector3::from(ad));
            let h = 1e-6;
            let fd = (sq.rate_map(&(a + ad * h)) - sq.rate_map(&(a - ad * h))) / (2.0 * h);
            let got = sq.rate_map_dot(&sq.rate_map(&a), &ad);
            prop_assert!((fd - got).norm() < 1e-8);
        }

        /// angles ∘ rotation is the identity on rotations, and returns the reference's branch.
        #[test]
        fn angles_invert_rotation(
            k in 0usize..24,
            a in prop::array::uniform3(-3.0..3.0f64),
        ) {
            let sq = seq(ALL_SEQUENCES[k]);
            let a = Vector3::from(a);
            let r = sq.rotation(&a);
            // A reference near a: the same triple comes back (not just the same rotation),
            // unless a sits within 1e-3 of the singular set, where a and its twin are close.
            let reference = a + Vector3::new(0.05, -0.05, 0.05);
            let back = sq.angles(&r, &reference);
            prop_assert!((sq.rotation(&back) - r).amax() < 1e-14);
            if sq.formulation_margin(&a) > 1e-3 {
                prop_assert!((back - a).amax() < 1e-9, "{a} -> {back}");
            }
        }
    }
}
