//! Small dense solves with a singularity check, so that a singular system is an error value
//! and never a silent division by ~0.

use nalgebra::{Const, LU};

use crate::error::{HexaError, Result};
use crate::types::{Matrix6, Vector6};

/// Smallest accepted ratio `min |U_ii| / max |U_ii|` of the LU pivots (partial pivoting)
/// before a 6×6 system is called singular. It is a cheap proxy for the reciprocal condition
/// number (it can only overstate it) and costs nothing beyond the factorisation itself; at
/// 1e-13 a solve still keeps a few significant digits.
pub const PIVOT_RATIO_MIN: f64 = 1e-13;

/// An LU-factorised 6×6 matrix (partial pivoting) whose pivots passed the singularity check.
#[derive(Debug, Clone)]
pub struct Factored6 {
    lu: LU<f64, Const<6>, Const<6>>,
    pivot_ratio: f64,
}

impl Factored6 {
    /// Factorises `a`; `what` names the matrix in the error when it is singular.
    pub fn new(a: &Matrix6, what: &'static str) -> Result<Self> {
        let lu = a.lu();
        let u = lu.u();
        let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
        for i in 0..6 {
            let d = u[(i, i)].abs();
            lo = lo.min(d);
            hi = hi.max(d);
        }
        let pivot_ratio = if hi > 0.0 && hi.is_finite() {
            lo / hi
        } else {
            0.0
        };
        if !(pivot_ratio >= PIVOT_RATIO_MIN) {
            return Err(HexaError::Singular {
                what,
                measure: if pivot_ratio.is_nan() {
                    0.0
                } else {
                    pivot_ratio
                },
                threshold: PIVOT_RATIO_MIN,
            });
        }
        Ok(Self { lu, pivot_ratio })
    }

    /// The pivot ratio `min |U_ii| / max |U_ii|` of the factorisation, in (0, 1].
    pub fn pivot_ratio(&self) -> f64 {
        self.pivot_ratio
    }

    /// `a⁻¹ b`, by forward and back substitution.
    #[inline]
    pub fn solve(&self, b: &Vector6) -> Vector6 {
        let mut x = *b;
        // The pivots were checked in `new`, so substitution cannot fail; were it to, NaN
        // (which every caller's output check catches) is better than a panic in a servo loop.
        if !self.lu.solve_mut(&mut x) {
            return Vector6::from_element(f64::NAN);
        }
        x
    }

    /// `a⁻¹ B` for a 6×6 right-hand side.
    #[inline]
    pub fn solve_matrix(&self, b: &Matrix6) -> Matrix6 {
        let mut x = *b;
        if !self.lu.solve_mut(&mut x) {
            return Matrix6::from_element(f64::NAN);
        }
        x
    }
}
