//! Forward-mode dual numbers `a + Σ ε_k b_k` (`ε_j ε_k = 0`) with a fixed number of
//! directions, for the exact derivatives of `dynamics::derivatives`: every operation carries
//! its derivative along by the chain rule, so a formula evaluated on duals gives its value and
//! its partial derivatives, exact to rounding (no step, no truncation error).
//!
//! Why our own type rather than the `num-dual` crate: the strut kinematics and Newton–Euler
//! moments are written once over [`Lanes`] (one strut in an `f64`, two in an SSE2 register),
//! and a `Dual` is one more kind of lane, so the derivatives run through *the same* formulas
//! as the servo loop; `num-dual` needs `std` (the core builds without it) and stores each
//! derivative as an `Option` of a vector, a branch on every operation. What a `Lanes` needs is
//! six operations and a square root, all here, each checked against finite differences in the
//! tests.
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

use crate::math::lanes::Lanes;
use crate::math::trig::sin_cos;
use core::ops::{Add, Div, Mul, Neg, Sub};

/// A value and its derivatives along `N` directions.
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(C, align(16))]
pub(crate) struct Dual<const N: usize> {
    /// `∂value/∂x_k` for the `N` seeded inputs `x_k`.
    pub(crate) eps: [f64; N],
    /// The value.
    pub(crate) re: f64,
}

impl<const N: usize> Dual<N> {
    /// A constant: no derivative.
    #[inline(always)]
    pub(crate) const fn constant(re: f64) -> Self {
        Dual { re, eps: [0.0; N] }
    }

    /// The input `k` of `N`: derivative 1 along direction `k` (none when `k ≥ N`).
    #[inline(always)]
    pub(crate) fn variable(re: f64, k: usize) -> Self {
        let mut eps = [0.0; N];
        if let Some(e) = eps.get_mut(k) {
            *e = 1.0;
        }
        Dual { re, eps }
    }

    /// `f(self)` for a function with value `f0` and derivative `f1` at `self.re`.
    #[inline(always)]
    fn chain(self, f0: f64, f1: f64) -> Self {
        Dual {
            re: f0,
            eps: self.eps.map(|e| e * f1),
        }
    }

    /// `self − c y` for a constant `c`: the product rule's work for one factor only (as two
    /// roundings, not a fused multiply-add, so that its value is the `f64` expression's).
    #[inline(always)]
    pub(crate) fn sub_scaled(self, c: f64, y: Self) -> Self {
        Dual {
            re: self.re - c * y.re,
            eps: zip(&self.eps, &y.eps, |a, b| a - c * b),
        }
    }

    /// `self c` for a constant `c`: the product rule's work for one factor only, with the
    /// bits of the product with a constant dual.
    #[inline(always)]
    pub(crate) fn scale(self, c: f64) -> Self {
        Dual {
            re: self.re * c,
            eps: self.eps.map(|e| e * c),
        }
    }

    /// `self` with `M ≥ N` directions, zero along directions `N..M`: a quantity that does not
    /// depend on the inputs seeded there (a position-level one, beside the rates).
    #[inline(always)]
    pub(crate) fn widen<const M: usize>(self) -> Dual<M> {
        const { assert!(N <= M, "widen to fewer directions") };
        let mut eps = [0.0; M];
        for (o, &e) in eps.iter_mut().zip(&self.eps) {
            *o = e;
        }
        Dual { re: self.re, eps }
    }

    /// `self p` for a `p` of the first `M ≤ N` directions only: the product with
    /// `p.widen()`, bit for bit, without the work along directions `M..N`.
    #[inline(always)]
    pub(crate) fn mul_lead<const M: usize>(self, p: Dual<M>) -> Self {
        const { assert!(M <= N, "a factor of more directions") };
        let (a0, b0) = (self.re, p.re);
        let mut eps = self.eps;
        for (o, &y) in eps.iter_mut().zip(&p.eps) {
            *o = *o * b0 + a0 * y;
        }
        for o in eps.iter_mut().skip(M) {
            *o *= b0;
        }
        Dual { re: a0 * b0, eps }
    }

    /// `self − c y` for a constant `c` and a `y` of the first `M ≤ N` directions only (as
    /// [`Dual::sub_scaled`] with `y.widen()`, bit for bit).
    #[inline(always)]
    pub(crate) fn sub_scaled_lead<const M: usize>(self, c: f64, y: Dual<M>) -> Self {
        const { assert!(M <= N, "a term of more directions") };
        let mut eps = self.eps;
        for (o, &e) in eps.iter_mut().zip(&y.eps) {
            *o -= c * e;
        }
        Dual {
            re: self.re - c * y.re,
            eps,
        }
    }

    /// `self / c` for a constant `c`.
    #[inline(always)]
    pub(crate) fn div_const(self, c: f64) -> Self {
        Dual {
            re: self.re / c,
            eps: self.eps.map(|e| e / c),
        }
    }

    /// `(sin x, cos x)`.
    #[inline(always)]
    pub(crate) fn sin_cos(self) -> (Self, Self) {
        let (s, c) = sin_cos(self.re);
        (self.chain(s, c), self.chain(c, -s))
    }
}

/// `a[k] op b[k]` for every direction, written as a zip so that it vectorizes.
#[inline(always)]
fn zip<const N: usize>(a: &[f64; N], b: &[f64; N], f: impl Fn(f64, f64) -> f64) -> [f64; N] {
    let mut out = [0.0; N];
    for (o, (&x, &y)) in out.iter_mut().zip(a.iter().zip(b)) {
        *o = f(x, y);
    }
    out
}

impl<const N: usize> Add for Dual<N> {
    type Output = Self;
    #[inline(always)]
    fn add(self, b: Self) -> Self {
        Dual {
            re: self.re + b.re,
            eps: zip(&self.eps, &b.eps, |x, y| x + y),
        }
    }
}

impl<const N: usize> Sub for Dual<N> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, b: Self) -> Self {
        Dual {
            re: self.re - b.re,
            eps: zip(&self.eps, &b.eps, |x, y| x - y),
        }
    }
}

impl<const N: usize> Mul for Dual<N> {
    type Output = Self;
    // The product rule: (a + ε a') (b + ε b') = ab + ε (a' b + a b').
    #[allow(clippy::suspicious_arithmetic_impl)]
    #[inline(always)]
    fn mul(self, b: Self) -> Self {
        let (a0, b0) = (self.re, b.re);
        Dual {
            re: a0 * b0,
            eps: zip(&self.eps, &b.eps, |x, y| x * b0 + a0 * y),
        }
    }
}

impl<const N: usize> Div for Dual<N> {
    type Output = Self;
    // The quotient rule: (a/b)' = (a' − (a/b) b') / b.
    #[allow(clippy::suspicious_arithmetic_impl)]
    #[inline(always)]
    fn div(self, b: Self) -> Self {
        let inv = 1.0 / b.re;
        let q = self.re * inv;
        Dual {
            re: self.re / b.re,
            eps: zip(&self.eps, &b.eps, |x, y| (x - q * y) * inv),
        }
    }
}

impl<const N: usize> Neg for Dual<N> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        Dual {
            re: -self.re,
            eps: self.eps.map(|e| -e),
        }
    }
}

impl<const N: usize> Lanes for Dual<N> {
    #[inline(always)]
    fn splat(x: f64) -> Self {
        Dual::constant(x)
    }
    /// At 0 the derivative `1/(2√x)` is infinite and the result's is not finite: every
    /// caller keeps its argument away from 0 (a strut length above `MIN_STRUT_LENGTH`,
    /// `|u × n|` above `U_JOINT_MIN_SIN`, a slip outside the band, a reaction checked > 0).
    #[inline(always)]
    fn sqrt(self) -> Self {
        let s = Lanes::sqrt(self.re);
        self.chain(s, 0.5 / s)
    }
    #[inline(always)]
    fn first_below(self, min: f64) -> Option<(usize, f64)> {
        self.re.first_below(min)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    type D = Dual<2>;
    /// A dual result and the `f64` function it should be the derivative of.
    type Case = (D, fn(f64, f64) -> f64);

    /// Central difference of `f` along direction `k` of `(x, y)`.
    fn central(f: impl Fn(f64, f64) -> f64, x: f64, y: f64, k: usize) -> f64 {
        let h = 1e-6;
        let (dx, dy) = if k == 0 { (h, 0.0) } else { (0.0, h) };
        (f(x + dx, y + dy) - f(x - dx, y - dy)) / (2.0 * h)
    }

    proptest! {
        /// Every operation's derivatives agree with central differences of its `f64` form,
        /// and its value is the `f64` operation's, bit for bit.
        #[test]
        fn operations_differentiate_by_the_chain_rule(x in 0.1..3.0f64, y in 0.1..3.0f64) {
            let (a, b) = (D::variable(x, 0), D::variable(y, 1));
            let cases: [Case; 7] = [
                (a + b, |x, y| x + y),
                (a - b, |x, y| x - y),
                (a * b, |x, y| x * y),
                (a / b, |x, y| x / y),
                (-a * b, |x, y| -x * y),
                ((a * b).sqrt(), |x, y| (x * y).sqrt()),
                ((a * b).sin_cos().0 + (a - b).sin_cos().1, |x, y| (x * y).sin() + (x - y).cos()),
            ];
            for (d, f) in cases {
                prop_assert!((d.re - f(x, y)).abs() <= 1e-15 * f(x, y).abs().max(1.0));
                for k in 0..2 {
                    let want = central(f, x, y, k);
                    prop_assert!((d.eps[k] - want).abs() < 1e-7 * want.abs().max(1.0),
                        "direction {k}: {} against {want}", d.eps[k]);
                }
            }
            prop_assert_eq!((a / b).re.to_bits(), (x / y).to_bits());
            // With a constant, as the product and the quotient with a constant dual.
            let (ms, dc) = (a.sub_scaled(y, b), a.div_const(y));
            let (want_ms, want_dc) = (a - D::constant(y) * b, a / D::constant(y));
            prop_assert_eq!(ms.re.to_bits(), want_ms.re.to_bits());
            for k in 0..2 {
                prop_assert!((ms.eps[k] - want_ms.eps[k]).abs() <= 1e-15 * (1.0 + y));
                prop_assert!((dc.eps[k] - want_dc.eps[k]).abs() <= 1e-15 * want_dc.eps[k].abs());
            }
            prop_assert_eq!((a * b).sqrt().re.to_bits(), (x * y).sqrt().to_bits());
        }
    }

    #[test]
    fn constants_and_variables() {
        assert_eq!(D::constant(2.0).eps, [0.0, 0.0]);
        assert_eq!(D::variable(2.0, 1).eps, [0.0, 1.0]);
        assert_eq!(D::variable(2.0, 5).eps, [0.0, 0.0]);
        assert_eq!(D::splat(0.5).first_below(1.0), Some((0, 0.5)));
    }

    proptest! {
        /// The operations with a dual of fewer directions are those with it widened, bit for
        /// bit (value and every derivative).
        #[test]
        fn leading_directions_are_the_widened_operations(
            a in prop::array::uniform4(-3.0..3.0f64),
            b in prop::array::uniform3(-3.0..3.0f64),
        ) {
            let x = Dual::<3> { re: a[0], eps: [a[1], a[2], a[3]] };
            let p = Dual::<2> { re: b[0], eps: [b[1], b[2]] };
            let w: Dual<3> = p.widen();
            prop_assert_eq!(w.eps, [b[1], b[2], 0.0]);
            let bits = |d: Dual<3>| (d.re.to_bits(), d.eps.map(|e| (e + 0.0).to_bits()));
            prop_assert_eq!(bits(x.mul_lead(p)), bits(x * w));
            prop_assert_eq!(bits(x.sub_scaled_lead(b[1], p)), bits(x.sub_scaled(b[1], w)));
            prop_assert_eq!(bits(x.scale(b[0])), bits(x * Dual::constant(b[0])));
        }
    }
}
