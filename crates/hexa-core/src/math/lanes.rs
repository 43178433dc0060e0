//! Arithmetic on one double or on two in the lanes of an SSE2 register, so that a formula
//! written once runs strut by strut or two struts at a time. SSE2's packed operations round
//! each lane as the scalar ones do, so both give the same bits; [`V3`] does its products in
//! nalgebra's order (`dot` as `(x x' + y y') + z z'`, `cross` as nalgebra writes it), so a
//! formula on `V3<f64>` has the bits of the same formula on nalgebra's `Vector3`. (A NaN's
//! sign and payload are the exception: Rust does not fix them, and they can differ where an
//! infinity makes one.)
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

use crate::math::types::{Matrix3, Vector3};
use core::ops::{Add, Div, Mul, Neg, Sub};
use wide::f64x2;

/// A double (`f64`) or two lanes of doubles (`f64x2`).
pub(crate) trait Lanes:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
{
    /// `x` in every lane.
    fn splat(x: f64) -> Self;
    /// The square root of every lane.
    fn sqrt(self) -> Self;
    /// The first lane where `!(self >= min)` (NaN fails), with its value.
    fn first_below(self, min: f64) -> Option<(usize, f64)>;
}

impl Lanes for f64 {
    #[inline(always)]
    fn splat(x: f64) -> f64 {
        x
    }
    #[inline(always)]
    fn sqrt(self) -> f64 {
        // Correctly rounded (IEEE 754), so the same bits as SSE2's `sqrtpd` either way.
        #[cfg(feature = "std")]
        return f64::sqrt(self);
        #[cfg(not(feature = "std"))]
        return num_traits::Float::sqrt(self);
    }
    #[inline(always)]
    fn first_below(self, min: f64) -> Option<(usize, f64)> {
        (!(self >= min)).then_some((0, self))
    }
}

impl Lanes for f64x2 {
    #[inline(always)]
    fn splat(x: f64) -> f64x2 {
        f64x2::splat(x)
    }
    #[inline(always)]
    fn sqrt(self) -> f64x2 {
        f64x2::sqrt(self)
    }
    #[inline(always)]
    fn first_below(self, min: f64) -> Option<(usize, f64)> {
        if self.simd_ge(f64x2::splat(min)).all() {
            return None;
        }
        let [a, b] = self.to_array();
        if !(a >= min) {
            Some((0, a))
        } else {
            Some((1, b))
        }
    }
}

/// A 3-vector of [`Lanes`]: one vector, or the same vector of two struts.
#[derive(Debug, Clone, Copy)]
pub(crate) struct V3<T> {
    pub(crate) x: T,
    pub(crate) y: T,
    pub(crate) z: T,
}

impl<T: Lanes> V3<T> {
    /// All zero.
    #[inline(always)]
    pub(crate) fn zero() -> Self {
        let z = T::splat(0.0);
        V3 { x: z, y: z, z }
    }

    /// `v` in every lane.
    #[inline(always)]
    pub(crate) fn splat(v: &Vector3) -> Self {
        V3 {
            x: T::splat(v.x),
            y: T::splat(v.y),
            z: T::splat(v.z),
        }
    }

    /// nalgebra's `a · b`.
    #[inline(always)]
    pub(crate) fn dot(&self, b: &Self) -> T {
        self.x * b.x + self.y * b.y + self.z * b.z
    }

    /// nalgebra's `a × b`.
    #[inline(always)]
    pub(crate) fn cross(&self, b: &Self) -> Self {
        V3 {
            x: self.y * b.z - self.z * b.y,
            y: self.z * b.x - self.x * b.z,
            z: self.x * b.y - self.y * b.x,
        }
    }

    /// nalgebra's `‖a‖`.
    #[inline(always)]
    pub(crate) fn norm(&self) -> T {
        self.dot(self).sqrt()
    }
}

/// A 3×3 matrix in every lane, its entries splatted once (a rotation, or `Tᵀ`).
#[derive(Debug, Clone, Copy)]
pub(crate) struct M3<T>([[T; 3]; 3]);

impl<T: Lanes> M3<T> {
    /// `m` in every lane.
    #[inline(always)]
    pub(crate) fn splat(m: &Matrix3) -> Self {
        M3(core::array::from_fn(|i| {
            core::array::from_fn(|j| T::splat(m.get((i, j)).copied().unwrap_or(f64::NAN)))
        }))
    }

    /// The matrix of rows `rows`.
    #[inline(always)]
    pub(crate) fn from_rows(rows: [[T; 3]; 3]) -> Self {
        M3(rows)
    }

    /// The rows.
    #[inline(always)]
    pub(crate) fn rows(&self) -> &[[T; 3]; 3] {
        &self.0
    }

    /// `selfᵀ a`.
    #[inline(always)]
    pub(crate) fn tr_apply(&self, a: &V3<T>) -> V3<T> {
        let [r0, r1, r2] = &self.0;
        V3 {
            x: r0[0] * a.x + r1[0] * a.y + r2[0] * a.z,
            y: r0[1] * a.x + r1[1] * a.y + r2[1] * a.z,
            z: r0[2] * a.x + r1[2] * a.y + r2[2] * a.z,
        }
    }

    /// nalgebra's `M a`.
    #[inline(always)]
    pub(crate) fn apply(&self, a: &V3<T>) -> V3<T> {
        let [r0, r1, r2] = &self.0;
        let row = |[m0, m1, m2]: &[T; 3]| *m0 * a.x + *m1 * a.y + *m2 * a.z;
        V3 {
            x: row(r0),
            y: row(r1),
            z: row(r2),
        }
    }
}

impl<T: Lanes> Add for V3<T> {
    type Output = Self;
    #[inline(always)]
    fn add(self, b: Self) -> Self {
        V3 {
            x: self.x + b.x,
            y: self.y + b.y,
            z: self.z + b.z,
        }
    }
}

impl<T: Lanes> Sub for V3<T> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, b: Self) -> Self {
        V3 {
            x: self.x - b.x,
            y: self.y - b.y,
            z: self.z - b.z,
        }
    }
}

/// Each entry times `s`.
impl<T: Lanes> Mul<T> for V3<T> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, s: T) -> Self {
        V3 {
            x: self.x * s,
            y: self.y * s,
            z: self.z * s,
        }
    }
}

/// Each entry over `s`.
impl<T: Lanes> Div<T> for V3<T> {
    type Output = Self;
    #[inline(always)]
    fn div(self, s: T) -> Self {
        V3 {
            x: self.x / s,
            y: self.y / s,
            z: self.z / s,
        }
    }
}

impl From<&Vector3> for V3<f64> {
    #[inline(always)]
    fn from(v: &Vector3) -> Self {
        V3 {
            x: v.x,
            y: v.y,
            z: v.z,
        }
    }
}

impl From<V3<f64>> for Vector3 {
    #[inline(always)]
    fn from(v: V3<f64>) -> Self {
        Vector3::new(v.x, v.y, v.z)
    }
}

impl V3<f64x2> {
    /// Vector `a` in the first lane, `b` in the second.
    #[inline(always)]
    pub(crate) fn pair(a: &Vector3, b: &Vector3) -> Self {
        V3 {
            x: f64x2::new([a.x, b.x]),
            y: f64x2::new([a.y, b.y]),
            z: f64x2::new([a.z, b.z]),
        }
    }

    /// The vectors of the two lanes.
    #[inline(always)]
    pub(crate) fn split(&self) -> (Vector3, Vector3) {
        let ([x0, x1], [y0, y1], [z0, z1]) =
            (self.x.to_array(), self.y.to_array(), self.z.to_array());
        (Vector3::new(x0, y0, z0), Vector3::new(x1, y1, z1))
    }
}

impl From<&[f64x2; 3]> for V3<f64x2> {
    #[inline(always)]
    fn from(&[x, y, z]: &[f64x2; 3]) -> Self {
        V3 { x, y, z }
    }
}

/// Two doubles as lanes.
#[inline(always)]
pub(crate) fn pair(a: f64, b: f64) -> f64x2 {
    f64x2::new([a, b])
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn v(a: [f64; 3]) -> Vector3 {
        Vector3::from(a)
    }

    proptest! {
        /// Every operation of `V3`, on one vector and on two in lanes, has nalgebra's bits.
        #[test]
        fn v3_has_nalgebras_bits(
            a in prop::array::uniform3(-1e3..1e3f64), b in prop::array::uniform3(-1e3..1e3f64),
            c in prop::array::uniform3(-1e3..1e3f64), s in -1e3..1e3f64,
            r in prop::array::uniform3(-3.0..3.0f64),
        ) {
            let (a, b, c) = (v(a), v(b), v(c));
            let d = c.yzx() * 0.7 - a;
            let rot = crate::math::rotation::EulerSequence::parse("ZXZ").unwrap().rotation(&v(r));
            let bits = |x: &Vector3| x.map(f64::to_bits);
            let want = |a: Vector3, b: Vector3| [a + b, a - b, a * s, a / s, a.cross(&b), rot * a];
            let (va, vb) = (V3::from(&a), V3::from(&b));
            let m1 = M3::splat(&rot);
            let one = [va + vb, va - vb, va * s, va / s, va.cross(&vb), m1.apply(&va)];
            // Lane 0 holds (a, b), lane 1 (c, d).
            let (pa, pb) = (V3::pair(&a, &c), V3::pair(&b, &d));
            let (m2, s2) = (M3::splat(&rot), f64x2::splat(s));
            let two = [pa + pb, pa - pb, pa * s2, pa / s2, pa.cross(&pb), m2.apply(&pa)];
            for (((w0, w1), o), t) in want(a, b).iter().zip(want(c, d)).zip(one).zip(two) {
                prop_assert_eq!(bits(w0), bits(&Vector3::from(o)));
                let (t0, t1) = t.split();
                prop_assert_eq!((bits(w0), bits(&w1)), (bits(&t0), bits(&t1)));
            }
            prop_assert_eq!(a.dot(&b).to_bits(), va.dot(&vb).to_bits());
            prop_assert_eq!(a.norm().to_bits(), va.norm().to_bits());
            let [d0, d1] = pa.dot(&pb).to_array().map(f64::to_bits);
            prop_assert_eq!((d0, d1), (a.dot(&b).to_bits(), c.dot(&d).to_bits()));
            let [n0, n1] = pa.norm().to_array().map(f64::to_bits);
            prop_assert_eq!((n0, n1), (a.norm().to_bits(), c.norm().to_bits()));
        }
    }

    #[test]
    fn first_below_names_the_first_failing_lane() {
        assert_eq!(2.0f64.first_below(1.0), None);
        assert_eq!(0.5f64.first_below(1.0), Some((0, 0.5)));
        assert!(f64::NAN.first_below(1.0).is_some());
        assert_eq!(pair(2.0, 3.0).first_below(1.0), None);
        assert_eq!(pair(2.0, 0.5).first_below(1.0), Some((1, 0.5)));
        assert_eq!(pair(0.25, 0.5).first_below(1.0), Some((0, 0.25)));
        assert_eq!(pair(2.0, f64::NAN).first_below(1.0).map(|x| x.0), Some(1));
    }
}
