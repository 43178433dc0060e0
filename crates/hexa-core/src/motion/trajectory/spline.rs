//! The trajectory through time-stamped poses: per coordinate of q, the quintic spline with
//! knots at the sample times that interpolates the samples and starts and ends at rest with
//! zero acceleration (`q̇ = q̈ = 0` at both ends).
//!
//! Why quintic: it is C⁴, so `q`, `q̇`, `q̈` and the jerk `q⃛` are continuous at every knot. The
//! feed-forward current follows `q̈` and its voltage `q⃛` (eq. 95 through `di/dt`), so neither
//! jumps inside the motion: there are no switch times, and a simulation from rest (the
//! current that holds the start pose) starts on the trajectory's own feed-forward. A cubic
//! spline has room for one end condition per end only: starting at rest, its acceleration
//! would jump at the start and the end (a Dirac impulse in the exact voltage, as with a
//! trapezoid), and its jerk at every knot. Two samples give the minimum-jerk polynomial
//! `q0 + (q1 − q0)(10x³ − 15x⁴ + 6x⁵)`.
//!
//! The spline is the interpolant of least `∫ q⃛² dt` with those end conditions; written in
//! Hermite form (`q, q̇, q̈` at each knot), minimising over the `(q̇_k, q̈_k)` of the interior
//! knots gives a block-tridiagonal system of 2 × 2 blocks whose equations are the
//! continuity of `q⃛` and `q⁗` at the knots, symmetric positive definite (the Hessian of a
//! positive definite energy), so block elimination without pivoting is stable. It is
//! solved once, in time scaled by the duration, with the six coordinates as six right-hand
//! sides: linear in the number of samples. Sampling is a binary search for the interval
//! and the quintic Hermite polynomial through its ends' `(q, q̇, q̈)`, allocation-free.

use alloc::{format, string::String, vec::Vec};
use core::fmt;

use nalgebra::{Matrix2, SMatrix};

use crate::error::{HexaError, Result};
use crate::math::types::{Pose6, Vector6};
use crate::motion::side::Side;

use super::Sample;

type Rhs = SMatrix<f64, 2, 6>;

/// The quintic spline through the samples (see the module doc).
#[derive(Clone, PartialEq)]
pub(super) struct Spline {
    /// Knot times from the first sample, s: `u[0] = 0`, strictly increasing.
    u: Vec<f64>,
    /// `[q, q̇, q̈]` at each knot.
    knots: Vec<[Vector6; 3]>,
}

impl fmt::Debug for Spline {
    // Not the 10⁵ knots a large one holds.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Spline")
            .field("samples", &self.u.len())
            .field("duration", &self.duration())
            .finish()
    }
}

fn bad(argument: &'static str, message: String) -> HexaError {
    HexaError::InvalidArgument { argument, message }
}

/// `[[d d-coefficient, d s], [s d, s s]]` of the energy's normal equations between the
/// The first `k` with `x[k]` not above `x[k − 1]`, and those two values.
fn first_not_increasing(x: &[f64]) -> Option<(usize, f64, f64)> {
    x.windows(2).enumerate().find_map(|(i, w)| match *w {
        [a, b] if !(b > a) => Some((i + 1, a, b)),
        _ => None,
    })
}

/// `f(x[k], x[k + 1])` for each neighbouring pair.
fn differences<T: Copy, U>(x: &[T], f: impl Fn(T, T) -> U) -> Vec<U> {
    x.windows(2)
        .filter_map(|w| match *w {
            [a, b] => Some(f(a, b)),
            _ => None,
        })
        .collect()
}

/// A two-item slice as an array.
fn pair<T: Copy>(s: &[T]) -> Option<&[T; 2]> {
    s.try_into().ok()
}

/// unknowns `(q̇, q̈)` of a knot and those of the next, over an interval of length `h`:
/// the upper-right block of the interval's Hessian of `∫ q⃛²/2` in Hermite form.
fn coupling(h: f64) -> Matrix2<f64> {
    let (h2, h3) = (h * h, h * h * h);
    Matrix2::new(168.0 / h3, -24.0 / h2, 24.0 / h2, -3.0 / h)
}

impl Spline {
    /// The spline through `q[k]` at `t[k]`. `t` strictly increasing and finite, at least two
    /// samples, as many poses as times, every pose finite.
    pub(super) fn new(t: &[f64], q: &[Pose6]) -> Result<Self> {
        let n = t.len();
        if n < 2 {
            return Err(bad("t", format!("needs at least 2 samples, got {n}")));
        }
        if q.len() != n {
            return Err(bad(
                "q",
                format!("has {} poses for {n} times: one pose per time", q.len()),
            ));
        }
        if let Some((index, &value)) = t.iter().enumerate().find(|(_, x)| !x.is_finite()) {
            return Err(HexaError::NonFinite {
                argument: "t",
                index,
                value,
            });
        }
        if let Some((k, before, tk)) = first_not_increasing(t) {
            return Err(bad(
                "t",
                format!(
                    "must be strictly increasing: t[{k}] = {tk} is not greater than t[{}] = {before}",
                    k - 1,
                ),
            ));
        }
        for (index, p) in q.iter().enumerate() {
            if let Some(&value) = p.iter().find(|x| !x.is_finite()) {
                return Err(HexaError::NonFinite {
                    argument: "q",
                    index,
                    value,
                });
            }
        }
        let (Some(&t0), Some(&t_end)) = (t.first(), t.last()) else {
            return Err(bad("t", format!("needs at least 2 samples, got {n}")));
        };
        let u: Vec<f64> = t.iter().map(|&x| x - t0).collect();
        let duration = t_end - t0; // the last u
        if !duration.is_finite() {
            return Err(bad(
                "t",
                format!("spans {duration} s, more than double precision holds"),
            ));
        }
        if let Some((k, _, _)) = first_not_increasing(&u) {
            let (tk, before) = (t.get(k).copied(), t.get(k - 1).copied());
            let (tk, before) = (tk.unwrap_or(f64::NAN), before.unwrap_or(f64::NAN));
            return Err(bad(
                "t",
                format!(
                    "t[{k}] = {tk} and t[{}] = {before} are too close for their distance from t[0] = {t0}: \
                     their times from t[0] round to the same number",
                    k - 1,
                ),
            ));
        }
        // In time scaled by the duration (intervals in (0, 1]): q̇ and q̈ come out times T
        // and T², and no power of an interval overflows.
        let h: Vec<f64> = differences(&u, |a, b| (b - a) / duration);
        let dq: Vec<Vector6> = differences(q, |a, b| b - a);
        let m = n - 2; // interior knots, each with the unknowns (q̇, q̈)
                       // Block elimination, forward: the inverse of each pivot block and the right-hand side
                       // as eliminated, knot by knot.
        let mut pivots: Vec<Matrix2<f64>> = Vec::with_capacity(m);
        let mut rhs: Vec<Rhs> = Vec::with_capacity(m);
        for (hw, dw) in h.windows(2).zip(dq.windows(2)) {
            let (&[a, b], &[da, db]) = (hw, dw) else {
                continue; // windows(2) makes no other
            };
            let (a2, b2) = (a * a, b * b);
            let (a3, b3) = (a2 * a, b2 * b);
            let mix = 36.0 * (1.0 / b2 - 1.0 / a2);
            let mut diag = Matrix2::new(
                192.0 * (1.0 / a3 + 1.0 / b3),
                mix,
                mix,
                9.0 * (1.0 / a + 1.0 / b),
            );
            let mut r = Rhs::zeros();
            r.set_row(0, &((da / (a3 * a) + db / (b3 * b)) * 360.0).transpose());
            r.set_row(1, &((db / b3 - da / a3) * 60.0).transpose());
            if let (Some(pivot), Some(before)) = (pivots.last(), rhs.last()) {
                // Past the first interior knot k, row k couples to knot k − 1 by the transpose
                // of the block that couples knot k − 1 to knot k (the system is symmetric).
                let upper = coupling(a);
                let l = upper.transpose() * pivot;
                diag -= l * upper;
                r -= l * before;
            }
            let inv = diag.try_inverse().ok_or(HexaError::NonFiniteResult {
                what: "spline through the samples",
            })?;
            pivots.push(inv);
            rhs.push(r);
        }
        // Back substitution, the end knots at rest.
        let mut knots: Vec<[Vector6; 3]> = q
            .iter()
            .map(|p| [*p, Vector6::zeros(), Vector6::zeros()])
            .collect();
        let mut next = Rhs::zeros();
        let interior = knots.iter_mut().skip(1).take(m);
        let solved = interior.zip(&pivots).zip(&rhs).zip(h.iter().skip(1));
        for (((knot, pivot), r), &hk) in solved.rev() {
            let x = pivot * (r - coupling(hk) * next);
            knot[1] = x.row(0).transpose() / duration;
            knot[2] = x.row(1).transpose() / (duration * duration);
            next = x;
        }
        let finite = knots
            .iter()
            .all(|k| k[1].iter().chain(k[2].iter()).all(|x| x.is_finite()));
        if !finite {
            return Err(HexaError::NonFiniteResult {
                what: "spline through the samples",
            });
        }
        Ok(Spline { u, knots })
    }

    /// Duration, s: from the first sample time to the last.
    pub(super) fn duration(&self) -> f64 {
        // `new` makes at least two knots; NaN would show none.
        self.u.last().copied().unwrap_or(f64::NAN)
    }

    /// The first sample's pose.
    pub(super) fn first(&self) -> Pose6 {
        self.knots.first().map_or(Sample::undefined().q, |k| k[0])
    }

    /// The last sample's pose.
    pub(super) fn last(&self) -> Pose6 {
        self.knots.last().map_or(Sample::undefined().q, |k| k[0])
    }

    /// `q, q̇, q̈, q⃛` at `tau` s after the first sample, in `[0, duration]`; at a knot `side`
    /// picks the interval before or after it (they agree but for rounding: the spline is
    /// C⁴).
    pub(super) fn eval(&self, tau: f64, side: Side) -> Sample {
        let past = match side {
            Side::After => self.u.partition_point(|&x| x <= tau),
            Side::Before => self.u.partition_point(|&x| x < tau),
        };
        // The interval [u_i, u_i+1] (the first or the last one outside the samples).
        let i = past
            .max(1)
            .min(self.u.len().saturating_sub(1))
            .saturating_sub(1);
        let (Some(&[u0, u1]), Some(&[[y0, d0, s0], [y1, d1, s1]])) = (
            self.u.get(i..i + 2).and_then(pair),
            self.knots.get(i..i + 2).and_then(pair),
        ) else {
            return Sample::undefined(); // `new` makes at least two knots
        };
        let h = u1 - u0;
        let x = (tau - u0) / h;
        // The quintic Hermite polynomial in x = (t − t_i)/h with the scaled end derivatives.
        let (d0, d1, s0, s1) = (d0 * h, d1 * h, s0 * (h * h), s1 * (h * h));
        let dy = y1 - y0;
        let c3 = (dy * 20.0 - d0 * 12.0 - d1 * 8.0 - s0 * 3.0 + s1) * 0.5;
        let c4 = (dy * -30.0 + d0 * 16.0 + d1 * 14.0 + s0 * 3.0 - s1 * 2.0) * 0.5;
        let c5 = (dy * 12.0 - (d0 + d1) * 6.0 - s0 + s1) * 0.5;
        Sample {
            q: y0 + (d0 + (s0 * 0.5 + (c3 + (c4 + c5 * x) * x) * x) * x) * x,
            qd: (d0 + (s0 + (c3 * 3.0 + (c4 * 4.0 + c5 * (5.0 * x)) * x) * x) * x) / h,
            qdd: (s0 + (c3 * 6.0 + (c4 * 12.0 + c5 * (20.0 * x)) * x) * x) / (h * h),
            qddd: (c3 * 6.0 + (c4 * 24.0 + c5 * (60.0 * x)) * x) / (h * h * h),
        }
    }
}

#[cfg(test)]
mod tests;
