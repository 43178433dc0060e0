//! `aᵀ x = b` for a 6×6 `a` by its 3×3 blocks (the Schur complement), with the pivoted LU
//! of [`linalg`](crate::math::linalg) as the fallback: the solve of eq. 68 that Newton–Euler
//! inverse dynamics runs once per call.
//!
//! Why: factorising and solving a 6×6 by the pivoted LU costs 250–280 ns on the machine of
//! BENCHMARKS.md, a fifth of an inverse dynamics call, because each of its six elimination
//! steps waits on the one before (the pivot's search, the row swap, the division). Written
//! as 3×3 blocks, `aᵀ = [[A, B], [C, D]]`, the solve is `A⁻¹` and `S⁻¹ = (D − C A⁻¹ B)⁻¹`
//! in closed form (cross products over a determinant) and four 3×3 products, with short
//! dependency chains: about 100 ns with the checks below. Where the blocks are refused the call
//! tries them and then runs the LU, about 90 ns more than the LU alone.
//!
//! The unknowns are taken in the order 0, 2, 4, 1, 3, 5: on a hexapod whose struts are
//! numbered around the base, as they usually are, struts 0, 2 and 4 point three ways, and
//! `A = [n_0 n_2 n_4]` pivots well (the default machine's `‖aᵀ‖ ‖A⁻¹‖` is 10.5 at home,
//! against 66 for struts 0, 1, 2, which are nearly parallel in pairs).
//!
//! Block elimination does not pivot, so it is used only where that is safe, and otherwise
//! the LU decides (and reports a singular matrix as it always has). Accepted when, in the
//! ∞-norm:
//! - the leading block is a good pivot, `‖aᵀ‖ ‖A⁻¹‖ ≤` [`PIVOT_GROWTH_MAX`]: then
//!   `‖S‖ ≤ ‖D‖ + ‖C‖ ‖A⁻¹‖ ‖B‖ ≤ 31 ‖aᵀ‖` (the growth that partial pivoting bounds for
//!   the LU), and the rounding error of the solve grows at most as much. At 74
//!   (struts 0, 1, 2 of a machine in the tests) the forces' rounding noise was 1e-14 of
//!   `|F|`, enough to spoil central differences of them at 1e-8; at the default machine's
//!   10.5 it is 1e-15 (the tests compare the solve with the LU's);
//! - the whole is well conditioned, `‖aᵀ‖ ‖(aᵀ)⁻¹‖ ≤` [`CONDITION_MAX`], with `‖(aᵀ)⁻¹‖`
//!   bounded from the blocks: `(aᵀ)⁻¹ = [[A⁻¹ + P S⁻¹ Q, −P S⁻¹], [−S⁻¹ Q, S⁻¹]]`,
//!   `P = A⁻¹ B`, `Q = C A⁻¹`. The LU of such a matrix has a pivot ratio of at least
//!   `1 / (192 κ)` (`|U_kk| ≥ 1 / (6 ‖(aᵀ)⁻¹‖)` as `|L_ij| ≤ 1`, and
//!   `|U_ij| ≤ 2⁵ max |a_ij|`), over 5e-11, so where the blocks are accepted the LU would
//!   never have refused: the singular set and its error are the LU's, unchanged.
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

use crate::error::Result;
use crate::math::linalg::Factored6;
use crate::math::types::{Matrix3, Matrix6, Vector6};

/// Largest accepted `‖aᵀ‖∞ ‖A⁻¹‖∞` of the leading 3×3 block `A` (see the module doc).
pub const PIVOT_GROWTH_MAX: f64 = 30.0;

/// Largest accepted bound on the ∞-norm condition number of `aᵀ` (see the module doc).
pub const CONDITION_MAX: f64 = 1e8;

/// `aᵀ` (columns 0, 2, 4, 1, 3, 5) factorised by its 3×3 blocks: `A⁻¹`, `P = A⁻¹ B`, `C`
/// and `S⁻¹`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Blocks6 {
    a_inv: Matrix3,
    p: Matrix3,
    c: Matrix3,
    s_inv: Matrix3,
    condition_bound: f64,
}

/// `k⁻¹` of a 3×3 by its columns `k0, k1, k2`: the rows of the inverse are `k1 × k2`,
/// `k2 × k0`, `k0 × k1` over `det k = k0 · (k1 × k2)`. `None` when the determinant is zero
/// or not finite.
#[inline(always)]
fn inverse3(k: &Matrix3) -> Option<Matrix3> {
    let (k0, k1, k2) = (
        k.column(0).into_owned(),
        k.column(1).into_owned(),
        k.column(2).into_owned(),
    );
    let (r0, r1, r2) = (k1.cross(&k2), k2.cross(&k0), k0.cross(&k1));
    let det = k0.dot(&r0);
    if !(det != 0.0 && det.is_finite()) {
        return None;
    }
    Some(Matrix3::from_rows(&[r0.transpose(), r1.transpose(), r2.transpose()]) * (1.0 / det))
}

/// The larger of `a` and `b`, NaN if either is (unlike `f64::max`, which drops a NaN), so
/// that a NaN anywhere in the norms fails the acceptance tests.
#[inline(always)]
fn max_or_nan(a: f64, b: f64) -> f64 {
    if a > b || a.is_nan() {
        a
    } else {
        b
    }
}

/// `‖m‖∞`, the largest row sum of `|m_ij|` (NaN if an entry is).
#[inline(always)]
fn norm_inf(m: &Matrix3) -> f64 {
    let abs = |j: usize| m.column(j).map(f64::abs);
    let rows = abs(0) + abs(1) + abs(2);
    max_or_nan(max_or_nan(rows.x, rows.y), rows.z)
}

/// `‖aᵀ‖∞ = ‖a‖₁`, the largest column sum of `|a_ij|` (a column is contiguous in storage).
#[inline(always)]
fn norm_inf_of_transpose(a: &Matrix6) -> f64 {
    a.as_slice().chunks_exact(6).fold(0.0, |largest, column| {
        max_or_nan(largest, column.iter().fold(0.0, |s, x| s + x.abs()))
    })
}

impl Blocks6 {
    /// The blocks of `aᵀ`, or `None` where block elimination is not safe (see the module
    /// doc): a singular or poorly pivoting leading block, a poorly conditioned whole, or an
    /// entry that is not finite.
    #[inline(always)]
    pub fn of_transpose(a: &Matrix6) -> Option<Self> {
        // Column i of aᵀ is row i of a; the blocks take the even columns first.
        let column = |i: usize, r0: usize| a.fixed_view::<1, 3>(i, r0).transpose();
        let block = |r0: usize, first: usize| {
            Matrix3::from_columns(&[
                column(first, r0),
                column(first + 2, r0),
                column(first + 4, r0),
            ])
        };
        let (big_a, big_b, c, d) = (block(0, 0), block(0, 1), block(3, 0), block(3, 1));
        let a_inv = inverse3(&big_a)?;
        let p = a_inv * big_b;
        let s_inv = inverse3(&(d - c * p))?;
        let norm = norm_inf_of_transpose(a);
        let (na, np, nc, ns) = (
            norm_inf(&a_inv),
            norm_inf(&p),
            norm_inf(&c),
            norm_inf(&s_inv),
        );
        let q = nc * na + 1.0;
        let condition_bound = norm * max_or_nan(na + np * ns * q, ns * q);
        let accepted = norm * na <= PIVOT_GROWTH_MAX && condition_bound <= CONDITION_MAX;
        accepted.then_some(Blocks6 {
            a_inv,
            p,
            c,
            s_inv,
            condition_bound,
        })
    }

    /// The bound on `κ∞(aᵀ) = ‖aᵀ‖∞ ‖(aᵀ)⁻¹‖∞` that accepted the blocks (at most
    /// [`CONDITION_MAX`]).
    pub fn condition_bound(&self) -> f64 {
        self.condition_bound
    }

    /// `(aᵀ)⁻¹ b`: `y = A⁻¹ b_top`, `x_odd = S⁻¹ (b_bot − C y)`, `x_even = y − P x_odd`
    /// (unknowns 0, 2, 4 and 1, 3, 5).
    #[inline(always)]
    pub fn solve(&self, b: &Vector6) -> Vector6 {
        Vector6::from(self.solve_by((*b).into(), 0.0, |s, l, y| s - l * y))
    }

    /// [`Blocks6::solve`] for entries of any kind that subtract a number's multiple as a
    /// number does: `sub_scaled(s, l, y)` is `s − l y` (for a dual number, its derivatives
    /// solved by the same constant blocks, and its value the `f64` solve's bits); `zero` is
    /// its 0.
    #[inline(always)]
    pub(crate) fn solve_by<T: Copy>(
        &self,
        b: [T; 6],
        zero: T,
        sub_scaled: impl Fn(T, f64, T) -> T,
    ) -> [T; 6] {
        // s − Σ_j m_ij x_j, row by row.
        #[inline(always)]
        fn row<T: Copy>(
            m: &Matrix3,
            i: usize,
            s: T,
            sign: f64,
            x: &[T; 3],
            sub_scaled: &impl Fn(T, f64, T) -> T,
        ) -> T {
            let mut acc = s;
            for (j, &xj) in x.iter().enumerate() {
                let mij = m.get((i, j)).copied().unwrap_or(f64::NAN);
                acc = sub_scaled(acc, sign * mij, xj);
            }
            acc
        }
        let apply = |m: &Matrix3, [s0, s1, s2]: [T; 3], sign: f64, x: &[T; 3]| -> [T; 3] {
            [
                row(m, 0, s0, sign, x, &sub_scaled),
                row(m, 1, s1, sign, x, &sub_scaled),
                row(m, 2, s2, sign, x, &sub_scaled),
            ]
        };
        let [t0, t1, t2, b0, b1, b2] = b;
        let y = apply(&self.a_inv, [zero; 3], -1.0, &[t0, t1, t2]);
        let u = apply(&self.c, [b0, b1, b2], 1.0, &y);
        let x_bot = apply(&self.s_inv, [zero; 3], -1.0, &u);
        let [x0, x2, x4] = apply(&self.p, y, 1.0, &x_bot);
        let [x1, x3, x5] = x_bot;
        [x0, x1, x2, x3, x4, x5]
    }
}

/// `aᵀ` factorised for solves: by blocks where that is safe, else by the pivoted LU.
#[derive(Debug, Clone)]
pub enum Solve6 {
    /// By its 3×3 blocks.
    Blocks(Blocks6),
    /// By the pivoted LU, whose check refused a singular `aᵀ`.
    Lu(Factored6),
}

impl Solve6 {
    /// `aᵀ` factorised; [`crate::HexaError::Singular`] naming `what` exactly where
    /// [`Factored6::of_transpose`] gives it (the blocks are never accepted there).
    #[inline(always)]
    pub fn of_transpose(a: &Matrix6, what: &'static str) -> Result<Self> {
        match Blocks6::of_transpose(a) {
            Some(b) => Ok(Solve6::Blocks(b)),
            None => Ok(Solve6::Lu(Factored6::of_transpose(a, what)?)),
        }
    }

    /// `(aᵀ)⁻¹ b`.
    #[inline(always)]
    pub fn solve(&self, b: &Vector6) -> Vector6 {
        match self {
            Solve6::Blocks(f) => f.solve(b),
            Solve6::Lu(f) => f.solve(b),
        }
    }

    /// `(aᵀ)⁻¹ b` for entries of any kind with `s − l y` and `s / u` by numbers `l`, `u`
    /// (as [`Factored6`]'s generic solve; `zero` and `fill` are that kind's 0 and NaN).
    #[inline(always)]
    pub(crate) fn solve_by<T: Copy>(
        &self,
        b: [T; 6],
        (zero, fill): (T, T),
        sub_scaled: impl Fn(T, f64, T) -> T,
        div: impl Fn(T, f64) -> T,
    ) -> [T; 6] {
        match self {
            Solve6::Blocks(f) => f.solve_by(b, zero, sub_scaled),
            Solve6::Lu(f) => f.solve_by(b, fill, sub_scaled, div),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::linalg::PIVOT_RATIO_MIN;
    use crate::HexaError;
    use proptest::prelude::*;

    /// `‖m‖∞` of a 6×6.
    fn norm6(m: &Matrix6) -> f64 {
        m.abs().column_sum().max()
    }

    fn matrix(entries: [f64; 32], shift: f64) -> Matrix6 {
        Matrix6::from_fn(|r, c| entries[(r * 6 + c) % 32] + if r == c { shift } else { 0.0 })
    }

    proptest! {
        /// Where accepted, the blocks solve as the LU does (to rounding of a well-conditioned
        /// system), their condition bound is a bound, and the LU's pivot ratio is far above
        /// its threshold, as the module doc argues.
        #[test]
        fn blocks_agree_with_the_lu_and_bound_the_condition(
            e in prop::array::uniform32(-1.0..1.0f64),
            shift in 0.0..3.0f64,
            b in prop::array::uniform6(-1.0..1.0f64),
        ) {
            let a = matrix(e, shift);
            let b = Vector6::from(b);
            let Ok(lu) = Factored6::of_transpose(&a, "a") else {
                prop_assert!(Blocks6::of_transpose(&a).is_none());
                return Ok(());
            };
            if let Some(blocks) = Blocks6::of_transpose(&a) {
                let (x, want) = (blocks.solve(&b), lu.solve(&b));
                let inv = Factored6::of_transpose(&a, "a").unwrap()
                    .solve_matrix(&Matrix6::identity());
                let kappa = norm6(&a.transpose()) * norm6(&inv);
                prop_assert!((x - want).amax() <= 1e-13 * kappa * want.amax().max(1.0),
                    "{x} against {want}, condition {kappa:e}");
                prop_assert!((a.transpose() * x - b).amax() <= 1e-13 * kappa);
                prop_assert!(accepted_soundly(&a, &blocks, &lu, kappa));
            }
        }

        /// Near-singular matrices (column 5 a combination of columns 0 and 1 plus `t` times
        /// another), whose condition runs from 1 to 1e16 across the blocks' limit: where
        /// accepted, the bound is a bound and the LU would have solved.
        #[test]
        fn blocks_refuse_what_the_lu_might(
            e in prop::array::uniform32(-1.0..1.0f64),
            log_t in -16.0..0.0f64,
        ) {
            let mut a = matrix(e, 3.0);
            let t = 10f64.powf(log_t);
            let row = a.row(0) + a.row(1) + a.row(2) * t;
            a.set_row(5, &row);
            if let Some(blocks) = Blocks6::of_transpose(&a) {
                let lu = Factored6::of_transpose(&a, "a");
                prop_assert!(lu.is_ok(), "accepted what the LU refuses (t = {t:e})");
                let lu = lu.unwrap();
                let kappa = norm6(&a.transpose()) * norm6(&lu.solve_matrix(&Matrix6::identity()));
                prop_assert!(accepted_soundly(&a, &blocks, &lu, kappa));
            }
        }
    }

    /// What the module doc claims of accepted blocks: the condition bound is at least the
    /// true `κ∞` and at most the limit, the growth is within its limit, and the LU's pivot
    /// ratio is at least `1 / (192 κ)`.
    fn accepted_soundly(a: &Matrix6, blocks: &Blocks6, lu: &Factored6, kappa: f64) -> bool {
        let bound = blocks.condition_bound();
        bound >= kappa * (1.0 - 1e-9)
            && bound <= CONDITION_MAX
            && norm6(&a.transpose()) * norm_inf(&blocks.a_inv) <= PIVOT_GROWTH_MAX
            && lu.pivot_ratio() >= 1.0 / (192.0 * kappa)
    }

    /// `a` whose transpose has the blocks `[[A, B], [C, D]]` in the unknowns' order
    /// 0, 2, 4 | 1, 3, 5 (column `2k` of `aᵀ` is `(A, C)`'s column `k`).
    fn from_blocks(a: &Matrix3, b: &Matrix3, c: &Matrix3, d: &Matrix3) -> Matrix6 {
        let mut t = Matrix6::zeros();
        for k in 0..3 {
            for r in 0..3 {
                t[(r, 2 * k)] = a[(r, k)];
                t[(r + 3, 2 * k)] = c[(r, k)];
                t[(r, 2 * k + 1)] = b[(r, k)];
                t[(r + 3, 2 * k + 1)] = d[(r, k)];
            }
        }
        t.transpose()
    }

    #[test]
    fn the_limits_are_where_the_doc_puts_them() {
        let (i, z) = (Matrix3::identity(), Matrix3::zeros());
        let b = Vector6::new(1.0, 2.0, 3.0, 4.0, 5.0, 6.0);
        // Growth ‖aᵀ‖ ‖A⁻¹‖ = g with A = diag(1/g, 1, 1): accepted at 25, refused at 40,
        // where the LU solves.
        for (g, accepted) in [(25.0, true), (40.0, false)] {
            let a = from_blocks(
                &Matrix3::from_diagonal(&[1.0 / g, 1.0, 1.0].into()),
                &z,
                &z,
                &i,
            );
            let blocks = Blocks6::of_transpose(&a);
            assert_eq!(blocks.is_some(), accepted, "growth {g}");
            let s = Solve6::of_transpose(&a, "a").unwrap();
            assert!((a.transpose() * s.solve(&b) - b).amax() < 1e-13);
        }
        // Where the inverse's `P S⁻¹ Q` term dominates (A = I, B = C = 3 I, D = 10 I, so
        // S = I and the inverse's leading block is 10 I): the bound is the true κ, 169.
        let a = from_blocks(&i, &(i * 3.0), &(i * 3.0), &(i * 10.0));
        let (blocks, lu) = (
            Blocks6::of_transpose(&a).unwrap(),
            Factored6::of_transpose(&a, "a").unwrap(),
        );
        let kappa = norm6(&a.transpose()) * norm6(&lu.solve_matrix(&Matrix6::identity()));
        assert!((kappa - 169.0).abs() < 1e-9 && accepted_soundly(&a, &blocks, &lu, kappa));
        // κ = 1/e with A = I and S = D = diag(1, 1, e): the growth is 1, only κ decides.
        // At 1e6 accepted (the bound is κ to rounding), at 1e10 refused and solved by the LU,
        // at 1e15 refused and singular by the LU's own error.
        for (e, want) in [(1e-6, "blocks"), (1e-10, "lu"), (1e-15, "singular")] {
            let a = from_blocks(&i, &z, &z, &Matrix3::from_diagonal(&[1.0, 1.0, e].into()));
            match (Solve6::of_transpose(&a, "J"), want) {
                (Ok(Solve6::Blocks(f)), "blocks") => {
                    assert!((f.condition_bound() * e - 1.0).abs() < 1e-12);
                    assert!((a.transpose() * f.solve(&b) - b).amax() < 1e-9);
                }
                (Ok(Solve6::Lu(f)), "lu") => {
                    assert!((a.transpose() * f.solve(&b) - b).amax() < 1e-6);
                }
                (Err(err), "singular") => {
                    assert_eq!(err, Factored6::of_transpose(&a, "J").unwrap_err());
                }
                (got, _) => panic!("κ {:e}: {want} expected, got {got:?}", 1.0 / e),
            }
        }
    }

    #[test]
    fn the_generic_solve_is_the_solve() {
        let a = matrix(
            core::array::from_fn(|k| ((k * 7) % 11) as f64 / 11.0 - 0.4),
            2.0,
        );
        let b = Vector6::new(0.3, -1.0, 2.0, 0.5, 0.25, -0.75);
        for s in [
            Solve6::Blocks(Blocks6::of_transpose(&a).unwrap()),
            Solve6::Lu(Factored6::of_transpose(&a, "a").unwrap()),
        ] {
            let x = s.solve_by(b.into(), (0.0, f64::NAN), |s, l, y| s - l * y, |s, u| s / u);
            let want = s.solve(&b);
            assert!(
                (Vector6::from(x) - want).amax() <= 1e-14 * want.amax(),
                "{s:?}"
            );
        }
    }

    #[test]
    fn blocks_are_used_on_the_machines_and_refused_where_unsafe() {
        // A regular matrix whose leading block is singular: the LU solves it.
        let mut swap = Matrix6::zeros();
        for i in 0..3 {
            swap[(i, i + 3)] = 1.0;
            swap[(i + 3, i)] = 2.0;
        }
        assert!(Blocks6::of_transpose(&swap).is_none());
        let s = Solve6::of_transpose(&swap, "swap").unwrap();
        assert!(matches!(s, Solve6::Lu(_)));
        let b = Vector6::new(1.0, 2.0, 3.0, 4.0, 5.0, 6.0);
        assert!((swap.transpose() * s.solve(&b) - b).amax() < 1e-15);
        // A leading block that pivots poorly (growth 1e4 > 30) in a well-conditioned whole.
        let (i, z) = (Matrix3::identity(), Matrix3::zeros());
        let small = Matrix3::from_diagonal(&[1e-4, 1.0, 1.0].into());
        let weak = from_blocks(&small, &i, &i, &z);
        assert!(Blocks6::of_transpose(&weak).is_none());
        let s = Solve6::of_transpose(&weak, "weak").unwrap();
        assert!((weak.transpose() * s.solve(&b) - b).amax() < 1e-12);
        // Singular: the LU's error, word for word.
        let mut singular = Matrix6::identity();
        singular[(5, 5)] = 0.0;
        let want = Factored6::of_transpose(&singular, "J").unwrap_err();
        let got = Solve6::of_transpose(&singular, "J").unwrap_err();
        assert_eq!(got, want);
        assert!(matches!(got, HexaError::Singular { measure, .. } if measure < PIVOT_RATIO_MIN));
        // NaN: refused by the blocks, reported by the LU.
        let mut nan = Matrix6::identity();
        nan[(2, 4)] = f64::NAN;
        assert!(Blocks6::of_transpose(&nan).is_none());
        assert!(Solve6::of_transpose(&nan, "J").is_err());
    }
}
