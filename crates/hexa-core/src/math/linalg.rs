//! Small dense solves with a singularity check, so that a singular system is an error value
//! and never a silent division by ~0.
//!
//! The 6×6 LU factorisation is written out here rather than taken from nalgebra's generic
//! one: with the size fixed at compile time the loops unroll, and a forward-kinematics step
//! (factorise and solve once) costs about a third of the generic version.

use crate::error::{HexaError, Result};
use crate::math::types::{Matrix6, Vector6};
use wide::f64x2;

/// Smallest accepted ratio `min |U_ii| / max |U_ii|` of the LU pivots (partial pivoting)
/// before a 6×6 system is called singular. It is a cheap proxy for the reciprocal condition
/// number (it can only overstate it) and costs nothing beyond the factorisation itself; at
/// 1e-13 a solve still keeps a few significant digits.
pub const PIVOT_RATIO_MIN: f64 = 1e-13;

/// An LU-factorised 6×6 matrix, `P A = L U` with partial pivoting, whose pivots passed the
/// singularity check.
#[derive(Debug, Clone)]
pub struct Factored6 {
    /// Row-major; `U` on and above the diagonal, the multipliers of `L` (unit diagonal) below.
    lu: [[f64; 6]; 6],
    /// Row `k` of `P A` is row `perm[k]` of `A`.
    perm: [usize; 6],
    pivot_ratio: f64,
    det_sign: f64,
}

/// `P A = L U` of `a`: the factors, the permutation, the smallest and largest `|U_ii|` (the
/// smallest 0 when a pivot is zero or not finite, where the elimination stops) and the sign
/// of `P` (±1).
struct Lu {
    lu: [[f64; 6]; 6],
    perm: [usize; 6],
    lo: f64,
    hi: f64,
    parity: f64,
}

/// `det a` by the same unrolled elimination as [`Factored6`] (about a third of nalgebra's
/// generic determinant): 0 when a pivot is zero, NaN when an entry is not finite.
pub fn determinant6(a: &Matrix6) -> f64 {
    let f = Lu::new(a);
    if f.lo == 0.0 {
        return if a.iter().all(|x| x.is_finite()) {
            0.0
        } else {
            f64::NAN
        };
    }
    diagonal(&f.lu).iter().fold(f.parity, |d, &u| d * u)
}

/// The lanes of a row's three pairs right of column `K` (all ones) and up to it (zero).
#[inline(always)]
fn right_of<const K: usize>() -> [f64x2; 3] {
    let lane = |c: usize| f64::from_bits(if c > K { u64::MAX } else { 0 });
    core::array::from_fn(|j| f64x2::new([lane(2 * j), lane(2 * j + 1)]))
}

/// Pair `j` of three (NaN out of range, which no caller makes).
#[inline(always)]
fn pick(p: &[f64x2; 3], j: usize) -> f64x2 {
    p.get(j).copied().unwrap_or(f64x2::splat(f64::NAN))
}

/// A row as three SSE2 pairs.
#[inline(always)]
fn pairs(row: &[f64; 6]) -> [f64x2; 3] {
    let [a, b, c, d, e, f] = *row;
    [f64x2::new([a, b]), f64x2::new([c, d]), f64x2::new([e, f])]
}

/// The diagonal of a row-major 6×6.
#[inline]
fn diagonal(a: &[[f64; 6]; 6]) -> [f64; 6] {
    [a[0][0], a[1][1], a[2][2], a[3][3], a[4][4], a[5][5]]
}

/// Entry `k` of a row; NaN for an index out of range (which the loops over `0..6` never
/// make), so that no read can panic and a wrong index would show as a NaN.
#[inline]
fn entry(row: &[f64; 6], k: usize) -> f64 {
    row.get(k).copied().unwrap_or(f64::NAN)
}

/// Swaps items `k` and `p ≥ k` (nothing when they are equal), without a possible panic.
#[inline]
fn swap_down<T>(a: &mut [T; 6], k: usize, p: usize) {
    if let Some([first, .., last]) = a.get_mut(k..=p) {
        core::mem::swap(first, last);
    }
}

/// Cap of the SVD's iterations: a 6×6 converges in a few dozen; nalgebra's plain
/// `singular_values` has none (`max_niter = 0` means "until it converges").
pub const SVD_ITERATIONS: usize = 1000;

/// The singular values of `a` (descending), with the iterations capped at
/// [`SVD_ITERATIONS`]; `what` names the matrix in the error when they do not converge (a
/// non-finite entry, say).
pub fn singular_values6(a: &Matrix6, what: &'static str) -> Result<Vector6> {
    nalgebra::SVD::try_new(*a, false, false, f64::EPSILON, SVD_ITERATIONS)
        .map(|svd| svd.singular_values)
        .ok_or(HexaError::NotConverged {
            what,
            iterations: SVD_ITERATIONS,
            residual: f64::NAN,
        })
}

/// The sign of `x` as ±1, and 0 for 0 and NaN (unlike `f64::signum`, which gives 1 for 0).
pub fn sign(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

impl Lu {
    fn new(a: &Matrix6) -> Self {
        // Row-major: the columns of aᵀ.
        Self::of_rows(a.transpose().into())
    }

    /// The factors of the matrix whose rows are `rows`.
    #[inline(always)]
    fn of_rows(rows: [[f64; 6]; 6]) -> Self {
        let mut f = Lu {
            lu: rows,
            perm: [0, 1, 2, 3, 4, 5],
            lo: f64::INFINITY,
            hi: 0.0,
            parity: 1.0,
        };
        // One step per column, each with its column as a constant, so that every loop has
        // fixed bounds and unrolls to the entries it updates (the elimination touches 70
        // entries; a loop over all 36 with a test inside costs as much again in the tests).
        let _ = f.step::<0>()
            && f.step::<1>()
            && f.step::<2>()
            && f.step::<3>()
            && f.step::<4>()
            && f.step::<5>();
        f
    }

    /// Elimination step `K`: the pivot row, then column `K` eliminated below it. False (and
    /// `lo` = 0) when the pivot is zero or not finite, where the elimination stops.
    #[inline(always)]
    fn step<const K: usize>(&mut self) -> bool {
        let lu = &mut self.lu;
        // The first row at or below K with the largest |entry| in column K.
        let mut p = K;
        let mut largest = lu.get(K).map_or(f64::NAN, |row| entry(row, K)).abs();
        for (r, row) in lu.iter().enumerate().skip(K + 1) {
            let x = entry(row, K).abs();
            if x > largest {
                (p, largest) = (r, x);
            }
        }
        if p != K {
            self.parity = -self.parity;
        }
        swap_down(lu, K, p);
        swap_down(&mut self.perm, K, p);
        let pivot_row = lu.get(K).copied().unwrap_or([f64::NAN; 6]);
        let pivot = entry(&pivot_row, K);
        self.lo = self.lo.min(pivot.abs());
        self.hi = self.hi.max(pivot.abs());
        if pivot == 0.0 || !pivot.is_finite() {
            self.lo = 0.0;
            return false;
        }
        let inv = 1.0 / pivot;
        // Each row below as three SSE2 pairs: `x − f u` right of column K, the same operations
        // as entry by entry, and the row as it was up to K (the multipliers stored there),
        // chosen by a mask that is a constant, so that the pairs wholly on one side cost
        // nothing more; then column K set to the row's multiplier.
        let (u, right) = (pairs(&pivot_row), right_of::<K>());
        for row in lu.iter_mut().skip(K + 1) {
            let f = entry(row, K) * inv;
            let fs = f64x2::splat(f);
            let x = pairs(row);
            let [a, b, c] = core::array::from_fn(|j| {
                let (xj, uj, mj) = (pick(&x, j), pick(&u, j), pick(&right, j));
                mj.bitselect(xj - fs * uj, xj).to_array()
            });
            *row = [a[0], a[1], b[0], b[1], c[0], c[1]];
            if let Some(x) = row.get_mut(K) {
                *x = f;
            }
        }
        true
    }
}

impl Factored6 {
    /// Factorises `a`; `what` names the matrix in the error when it is singular.
    pub fn new(a: &Matrix6, what: &'static str) -> Result<Self> {
        Self::checked(Lu::new(a), what)
    }

    /// Factorises `aᵀ`, without forming it: the rows of `aᵀ` are the columns of `a`, which
    /// nalgebra stores contiguously. The same factors as `new(&a.transpose())`, to the bit.
    pub fn of_transpose(a: &Matrix6, what: &'static str) -> Result<Self> {
        Self::checked(Lu::of_rows((*a).into()), what)
    }

    /// The factors when their pivots pass the singularity check.
    #[inline(always)]
    fn checked(f: Lu, what: &'static str) -> Result<Self> {
        let Lu {
            lu,
            perm,
            lo,
            hi,
            parity,
        } = f;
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
        let det_sign = diagonal(&lu).iter().fold(parity, |d, &u| d * sign(u));
        Ok(Self {
            lu,
            perm,
            pivot_ratio,
            det_sign,
        })
    }

    /// The sign of `det a` (±1; a factorised matrix is regular), from the factors for free.
    pub fn det_sign(&self) -> f64 {
        self.det_sign
    }

    /// The pivot ratio `min |U_ii| / max |U_ii|` of the factorisation, in (0, 1].
    pub fn pivot_ratio(&self) -> f64 {
        self.pivot_ratio
    }

    /// `a⁻¹ b`, by forward and back substitution.
    #[inline]
    pub fn solve(&self, b: &Vector6) -> Vector6 {
        let x = self.solve_by((*b).into(), f64::NAN, |s, l, y| s - l * y, |s, u| s / u);
        Vector6::from(x)
    }

    /// `a⁻¹ b` for entries of any kind that subtract and divide by a number as a number does:
    /// `sub_scaled(s, l, y)` is `s − l y` and `div(s, u)` is `s / u` (for a dual number, the
    /// value and its derivatives solved together: `a` is constant). `fill` is a NaN of that
    /// kind, for the slot a wrong permutation index would leave (none does). The `f64` solve
    /// is this with `s − l y` rounded twice (no fused multiply-add): the same bits as ever.
    #[inline(always)]
    pub(crate) fn solve_by<T: Copy>(
        &self,
        b: [T; 6],
        fill: T,
        sub_scaled: impl Fn(T, f64, T) -> T,
        div: impl Fn(T, f64) -> T,
    ) -> [T; 6] {
        // `perm` only ever holds a permutation of 0..6 (a NaN would show a wrong index).
        let mut y = [fill; 6];
        for (r, (row, &p)) in self.lu.iter().zip(&self.perm).enumerate() {
            let mut s = b.get(p).copied().unwrap_or(fill);
            for (c, (&l, yc)) in row.iter().zip(y.iter_mut()).enumerate() {
                if c < r {
                    s = sub_scaled(s, l, *yc);
                } else if c == r {
                    *yc = s;
                }
            }
        }
        let mut x = [fill; 6];
        for (r, (row, &yr)) in self.lu.iter().zip(&y).enumerate().rev() {
            let (mut s, mut pivot) = (yr, f64::NAN);
            for (c, (&u, &xc)) in row.iter().zip(&x).enumerate() {
                if c == r {
                    pivot = u;
                } else if c > r {
                    s = sub_scaled(s, u, xc);
                }
            }
            if let Some(xr) = x.get_mut(r) {
                *xr = div(s, pivot);
            }
        }
        x
    }

    /// `a⁻¹ B` for a 6×6 right-hand side, column by column.
    #[inline]
    pub fn solve_matrix(&self, b: &Matrix6) -> Matrix6 {
        let mut x = Matrix6::zeros();
        for (mut xc, bc) in x.column_iter_mut().zip(b.column_iter()) {
            xc.copy_from(&self.solve(&bc.into_owned()));
        }
        x
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn solves_agree_with_nalgebra(a in prop::array::uniform32(-1.0..1.0f64), b in prop::array::uniform6(-1.0..1.0f64)) {
            // A random 6×6, strictly diagonally dominant so that it is safely regular (the
            // last 4 entries repeat the first: enough for a generic matrix).
            let m = Matrix6::from_fn(|r, c| a[(r * 6 + c) % 32] + if r == c { 6.0 } else { 0.0 });
            let b = Vector6::from(b);
            let f = Factored6::new(&m, "test").unwrap();
            prop_assert_eq!(f.det_sign(), sign(m.determinant()));
            let x = f.solve(&b);
            let reference = m.lu().solve(&b).unwrap();
            prop_assert!((x - reference).amax() < 1e-13 * (1.0 + reference.amax()));
            prop_assert!((m * x - b).amax() < 1e-13);
            let xm = f.solve_matrix(&Matrix6::identity());
            prop_assert!((m * xm - Matrix6::identity()).amax() < 1e-13);
            // The transpose's factors without forming it: the same bits.
            let t = Factored6::of_transpose(&m.transpose(), "test").unwrap();
            prop_assert_eq!(format!("{t:?}"), format!("{f:?}"));
        }
    }

    /// The elimination entry by entry, as a textbook writes it (and as `Lu::new` was written
    /// before its steps were unrolled and paired).
    fn textbook_lu(a: &Matrix6) -> Lu {
        let mut lu: [[f64; 6]; 6] = a.transpose().into();
        let (mut perm, mut lo, mut hi, mut parity) =
            ([0, 1, 2, 3, 4, 5], f64::INFINITY, 0.0f64, 1.0);
        for k in 0..6 {
            let mut p = k;
            for r in k + 1..6 {
                if lu[r][k].abs() > lu[p][k].abs() {
                    p = r;
                }
            }
            if p != k {
                parity = -parity;
                lu.swap(k, p);
                perm.swap(k, p);
            }
            let pivot = lu[k][k];
            lo = lo.min(pivot.abs());
            hi = hi.max(pivot.abs());
            if pivot == 0.0 || !pivot.is_finite() {
                lo = 0.0;
                break;
            }
            let inv = 1.0 / pivot;
            for r in k + 1..6 {
                let f = lu[r][k] * inv;
                lu[r][k] = f;
                for c in k + 1..6 {
                    lu[r][c] -= f * lu[k][c];
                }
            }
        }
        Lu {
            lu,
            perm,
            lo,
            hi,
            parity,
        }
    }

    fn same_factors(a: &Matrix6) -> core::result::Result<(), TestCaseError> {
        let (f, t) = (Lu::new(a), textbook_lu(a));
        let bits = |l: &Lu| l.lu.map(|row| row.map(f64::to_bits));
        prop_assert_eq!(bits(&f), bits(&t), "{}", a);
        prop_assert_eq!(f.perm, t.perm);
        prop_assert_eq!(
            (f.lo.to_bits(), f.hi.to_bits(), f.parity.to_bits()),
            (t.lo.to_bits(), t.hi.to_bits(), t.parity.to_bits())
        );
        Ok(())
    }

    proptest! {
        /// The same bits as the textbook elimination, on generic matrices, on matrices with
        /// exact zeros of both signs (an exactly singular one among them, whose elimination
        /// stops), and with a NaN or an infinity somewhere.
        #[test]
        fn factors_are_the_textbook_eliminations_bits(
            a in prop::array::uniform32(-1.0..1.0f64),
            zeros in prop::array::uniform12(0usize..36),
            special in 0usize..4, at in 0usize..36,
        ) {
            let m = Matrix6::from_fn(|r, c| a[(r * 6 + c) % 32]);
            same_factors(&m)?;
            let mut z = m;
            for (k, &i) in zeros.iter().enumerate() {
                z[(i / 6, i % 6)] = if k % 2 == 0 { 0.0 } else { -0.0 };
            }
            same_factors(&z)?;
            let mut rank_deficient = m;
            let (r0, r1) = (at / 6, (at / 6 + 1) % 6);
            let row = rank_deficient.row(r0).into_owned();
            rank_deficient.set_row(r1, &(row * 2.0));
            same_factors(&rank_deficient)?;
            let mut s = m;
            s[(at / 6, at % 6)] = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 1e308][special];
            same_factors(&s)?;
        }
    }

    proptest! {
        #[test]
        fn determinant_agrees_with_nalgebra(a in prop::array::uniform32(-1.0..1.0f64), s in 0usize..6) {
            // Any sign: rows permuted by a cyclic shift of s, one row scaled by -1.
            let mut m = Matrix6::from_fn(|r, c| a[(r * 6 + c) % 32] + if r == (c + s) % 6 { 3.0 } else { 0.0 });
            m.row_mut(s).neg_mut();
            let reference = m.determinant();
            prop_assert!((determinant6(&m) - reference).abs() < 1e-12 * (1.0 + reference.abs()));
        }
    }

    #[test]
    fn singular_values_agree_with_nalgebra_and_stop_at_their_cap() {
        let m =
            Matrix6::from_fn(|r, c| ((r * 7 + c * 3) % 11) as f64 - 5.0 + (r == c) as u8 as f64);
        let sv = singular_values6(&m, "test").unwrap();
        assert!((sv - m.singular_values()).amax() < 1e-12 * sv.max());
        // A NaN entry never converges: the cap ends it with an error, not a hang.
        let mut bad = m;
        bad[(2, 3)] = f64::NAN;
        assert!(matches!(
            singular_values6(&bad, "test"),
            Err(HexaError::NotConverged {
                what: "test",
                iterations: SVD_ITERATIONS,
                ..
            })
        ));
    }

    #[test]
    fn determinant_of_singular_and_non_finite_matrices() {
        let mut m = Matrix6::identity();
        m.swap_rows(0, 5);
        assert_eq!(determinant6(&m), -1.0);
        m[(2, 2)] = 0.0;
        assert_eq!(determinant6(&m), 0.0);
        m[(2, 2)] = f64::NAN;
        assert!(determinant6(&m).is_nan());
    }

    #[test]
    fn pivoting_applies_a_cyclic_permutation_the_right_way_round() {
        // Row r of m is e_{(r+1) mod 6}: a cyclic permutation, which is not its own inverse.
        let m = Matrix6::from_fn(|r, c| if c == (r + 1) % 6 { 1.0 } else { 0.0 });
        let f = Factored6::new(&m, "test").unwrap();
        let b = Vector6::new(1.0, 2.0, 3.0, 4.0, 5.0, 6.0);
        assert!((m * f.solve(&b) - b).amax() < 1e-15);
    }

    #[test]
    fn pivoting_handles_a_zero_leading_entry() {
        let mut m = Matrix6::identity();
        m.swap_rows(0, 5);
        let f = Factored6::new(&m, "test").unwrap();
        let b = Vector6::new(1.0, 2.0, 3.0, 4.0, 5.0, 6.0);
        assert!((m * f.solve(&b) - b).amax() < 1e-15);
    }

    #[test]
    fn singular_matrices_are_errors() {
        let mut m = Matrix6::identity();
        m[(3, 3)] = 0.0;
        assert!(matches!(
            Factored6::new(&m, "x"),
            Err(HexaError::Singular { what: "x", .. })
        ));
        m[(3, 3)] = 1e-15;
        assert!(
            matches!(Factored6::new(&m, "x"), Err(HexaError::Singular { measure, .. }) if measure < PIVOT_RATIO_MIN)
        );
        m[(3, 3)] = f64::NAN;
        assert!(Factored6::new(&m, "x").is_err());
    }
}
