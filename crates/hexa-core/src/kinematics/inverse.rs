//! Inverse kinematics of the platform (section 4): position (eqs. 6–9), rate (eqs. 10–16) and
//! acceleration (eqs. 17–26).
//!
//! The per-state quantities are split by derivative order, each computed once and reused by
//! everything above it: [`Pose`] (position level), [`Rates`] (velocity level) and [`Accels`]
//! (acceleration level). All are plain stack values; nothing here allocates.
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

use crate::error::{check_finite, check_result, check_result_matrix, HexaError, Result};
use crate::math::lanes::{M3, V3};
use crate::math::rotation::{EulerSequence, RotationKernel, WithRotation};
use crate::math::types::{Lengths, Matrix3, Matrix6, PerStrut3, Pose6, Vector3, Vector6, N_STRUTS};
use crate::model::machine::Machine;
use alloc::format;
use wide::f64x2;

/// Shortest strut, m, whose direction `n_i = L_i / l_i` is still computed.
pub const MIN_STRUT_LENGTH: f64 = 1e-9;

/// Refuses a strut length `li` too short for `n_i` to exist, or overflowed.
#[inline]
fn check_length(strut: usize, li: f64) -> Result<f64> {
    if !(li >= MIN_STRUT_LENGTH) {
        return Err(HexaError::DegenerateStrut {
            strut,
            length: li,
            threshold: MIN_STRUT_LENGTH,
        });
    }
    if !li.is_finite() {
        return Err(HexaError::NonFiniteResult {
            what: "strut length",
        });
    }
    Ok(li)
}

/// The orientation-level part of every position-level computation: `W_R_P` and the
/// Euler-rate map `T` in the machine's convention, computed once per pose.
struct Orientation {
    x: Vector3,
    rot: Matrix3,
    t: Matrix3,
}

impl Orientation {
    #[inline(always)]
    fn new(m: &Machine, q: &Pose6) -> Result<Self> {
        check_finite("q", q)?;
        let (rot, t) = m.orientation.rotation_and_rate_map(&angles_of(q));
        Ok(Orientation {
            x: Vector3::new(q[0], q[1], q[2]),
            rot,
            t,
        })
    }
}

/// The angles `q[3..6]`.
#[inline(always)]
pub(crate) fn angles_of(q: &Pose6) -> Vector3 {
    Vector3::new(q[3], q[4], q[5])
}

/// Row `i` of `m` ← `(uᵀ, vᵀ)`; `i` is a strut's index, so below 6.
#[inline(always)]
fn set_row(m: &mut Matrix6, i: usize, u: &Vector3, v: &Vector3) {
    for (c, &x) in [u.x, u.y, u.z, v.x, v.y, v.z].iter().enumerate() {
        if let Some(e) = m.get_mut((i, c)) {
            *e = x;
        }
    }
}

/// Two struts at a pose in the lanes of SSE2 registers (eqs. 6–9, 14): `r_i = W_R_P ᴾa_i`,
/// `a_i = x + r_i`, `n_i`, `l_i` and `w_i = r_i × n_i`, with nalgebra's operations in its
/// order (`math::lanes`), so the same bits as strut by strut (tested).
struct StrutPair {
    r: V3<f64x2>,
    a: V3<f64x2>,
    n: V3<f64x2>,
    w: V3<f64x2>,
    l: f64x2,
}

/// The struts of `m` two by two (pairs 0–1, 2–3, 4–5) with the platform at `(x, rot)`. The
/// lengths are not checked: [`all_within`] then [`check_lengths`] do that.
#[inline(always)]
fn strut_pairs<'a>(
    m: &'a Machine,
    x: &Vector3,
    rot: &Matrix3,
) -> impl Iterator<Item = StrutPair> + 'a {
    let (x, rot) = (V3::splat(x), M3::splat(rot));
    let points = m.lanes.platform.iter().zip(&m.lanes.base);
    points.map(move |(p, b)| {
        let r = rot.apply(&V3::from(p));
        let a = x + r;
        let d = a - V3::from(b);
        let l = d.norm();
        let n = d * (f64x2::splat(1.0) / l);
        StrutPair {
            r,
            a,
            n,
            w: r.cross(&n),
            l,
        }
    })
}

/// A 6×6 matrix from its rows by pairs: `rows[c][pair]` holds entries `(2 pair, c)` and
/// `(2 pair + 1, c)`, which are adjacent in nalgebra's column-major storage.
#[inline(always)]
fn from_row_pairs(rows: &[[f64x2; 3]; 6]) -> Matrix6 {
    let mut out = Matrix6::zeros();
    for (dst, src) in out
        .as_mut_slice()
        .chunks_exact_mut(2)
        .zip(rows.iter().flatten())
    {
        dst.copy_from_slice(&src.to_array());
    }
    out
}

/// Rows `2 pair` and `2 pair + 1` of a [`from_row_pairs`] matrix ← `(uᵀ, vᵀ)` by lanes.
#[inline(always)]
fn set_pair(rows: &mut [[f64x2; 3]; 6], pair: usize, u: &V3<f64x2>, v: &V3<f64x2>) {
    for (row, e) in rows.iter_mut().zip([u.x, u.y, u.z, v.x, v.y, v.z]) {
        if let Some(slot) = row.get_mut(pair) {
            *slot = e;
        }
    }
}

/// The two vectors of the lanes into a chunk of two.
#[inline(always)]
fn store_pair(out: &mut [Vector3], v: &V3<f64x2>) {
    let (a, b) = v.split();
    for (o, x) in out.iter_mut().zip([a, b]) {
        *o = x;
    }
}

/// Strut lengths and the rows `(n_iᵀ, v_iᵀ)` of a Jacobian, `v_i = angular(w_i)`, at `(x,
/// rot)`: the shared part of [`lengths_and_j1inv_at`] and [`lengths_and_jacobian_inv`].
#[inline(always)]
fn lengths_and_rows(
    m: &Machine,
    x: &Vector3,
    rot: &Matrix3,
    angular: impl Fn(&V3<f64x2>) -> V3<f64x2>,
) -> Result<(Lengths, Matrix6)> {
    let mut l = Lengths::zeros();
    let mut rows = [[f64x2::ZERO; 3]; 6];
    let lengths = l.as_mut_slice().chunks_exact_mut(2);
    for (pair, (s, out)) in strut_pairs(m, x, rot).zip(lengths).enumerate() {
        out.copy_from_slice(&s.l.to_array());
        set_pair(&mut rows, pair, &s.n, &angular(&s.w));
    }
    if !all_within(&l, MIN_STRUT_LENGTH, f64::MAX) {
        check_lengths(&l)?;
    }
    Ok((l, from_row_pairs(&rows)))
}

/// Strut lengths and the mechanism Jacobian `J1⁻¹` (eq. 14) with the platform at position
/// `x` and rotation `rot`, whatever angles describe it: the step of the pose-space forward
/// kinematics, which never goes through Euler angles.
pub fn lengths_and_j1inv_at(m: &Machine, x: &Vector3, rot: &Matrix3) -> Result<(Lengths, Matrix6)> {
    lengths_and_rows(m, x, rot, |w| *w)
}

/// Strut lengths and `J⁻¹` at `q`, and nothing else: the forward-kinematics step, which
/// needs neither the directions nor `J1⁻¹` kept.
pub fn lengths_and_jacobian_inv(m: &Machine, q: &Pose6) -> Result<(Lengths, Matrix6)> {
    let o = Orientation::new(m, q)?;
    // The angular part of a row of J⁻¹ is (Tᵀ (r_i × n_i))ᵀ (eqs. 14–16).
    let tt = M3::splat(&o.t.transpose());
    lengths_and_rows(m, &o.x, &o.rot, |w| tt.apply(w))
}

/// Position-level state of the machine at one pose `q` (eqs. 3, 6–9, 14, 16).
#[derive(Debug, Clone, PartialEq)]
pub struct Pose {
    /// Generalized coordinates `q`.
    pub q: Pose6,
    /// `W_R_P` (eq. 3).
    pub rot: Matrix3,
    /// The machine's angle convention.
    pub seq: EulerSequence,
    /// `T`: Euler-angle rates → angular velocity in W (eq. 4 for z-x-z).
    pub omega_map: Matrix3,
    /// `W_R_P ᴾa_i`: platform attachment points relative to `p_o`, in W, m.
    pub r: PerStrut3,
    /// Platform attachment points `a_i` in W, m (eq. 6).
    pub a: PerStrut3,
    /// Strut lengths `l_i`, m (eq. 8).
    pub l: Lengths,
    /// Strut unit vectors `n_i` in W, from `b_i` towards `a_i` (eq. 9).
    pub n: PerStrut3,
    /// `J1⁻¹` (eq. 14): rows `(n_iᵀ, (r_i × n_i)ᵀ)`, maps `(ẋ, ω)` to `l̇`.
    pub j1inv: Matrix6,
    /// `J⁻¹ = J1⁻¹ J2⁻¹` (eq. 15): maps `q̇` to `l̇`.
    pub jinv: Matrix6,
}

impl Pose {
    /// Computes the position-level quantities at `q` (eqs. 3, 6–9, 14).
    ///
    /// Errors: [`HexaError::NonFinite`] for a NaN/inf in `q`, [`HexaError::DegenerateStrut`]
    /// when a strut has (near) zero length. Stroke limits are *not* checked here (see
    /// [`Machine::check_stroke`] and [`ik`]).
    // Inlined, so that the caller's frame holds the result: returned by value through a
    // `Result`, it is otherwise copied (a tenth of a Newton–Euler solve, by instruction count).
    #[inline(always)]
    pub fn new(m: &Machine, q: &Pose6) -> Result<Self> {
        let o = Orientation::new(m, q)?;
        // Filled in place: arrays built apart and then moved into the struct are copied
        // (150 instructions of a coupled state derivative's 11 000).
        let mut p = Pose {
            q: *q,
            rot: o.rot,
            seq: m.orientation,
            omega_map: o.t,
            r: [Vector3::zeros(); N_STRUTS],
            a: [Vector3::zeros(); N_STRUTS],
            l: Lengths::zeros(),
            n: [Vector3::zeros(); N_STRUTS],
            j1inv: Matrix6::zeros(),
            jinv: Matrix6::zeros(),
        };
        let (mut j1, mut j) = ([[f64x2::ZERO; 3]; 6], [[f64x2::ZERO; 3]; 6]);
        let tt = M3::splat(&o.t.transpose());
        let points = p.r.chunks_exact_mut(2).zip(p.a.chunks_exact_mut(2));
        let struts = points.zip(
            p.n.chunks_exact_mut(2)
                .zip(p.l.as_mut_slice().chunks_exact_mut(2)),
        );
        for (pair, (s, ((r, a), (n, l)))) in strut_pairs(m, &o.x, &o.rot).zip(struts).enumerate() {
            l.copy_from_slice(&s.l.to_array());
            store_pair(r, &s.r);
            store_pair(a, &s.a);
            store_pair(n, &s.n);
            set_pair(&mut j1, pair, &s.n, &s.w);
            // Eqs. 14–16: the angular part of a row of J⁻¹ is (Tᵀ (r_i × n_i))ᵀ.
            set_pair(&mut j, pair, &s.n, &tt.apply(&s.w));
        }
        if !all_within(&p.l, MIN_STRUT_LENGTH, f64::MAX) {
            check_lengths(&p.l)?;
        }
        p.j1inv = from_row_pairs(&j1);
        p.jinv = from_row_pairs(&j);
        Ok(p)
    }

    /// `J2⁻¹ = diag(I₃, T)` (eq. 16).
    pub fn j2inv(&self) -> Matrix6 {
        let mut j2 = Matrix6::identity();
        j2.fixed_view_mut::<3, 3>(3, 3).copy_from(&self.omega_map);
        j2
    }

    /// The inverse Jacobian `J⁻¹ = J1⁻¹ J2⁻¹` (eq. 15), with `l̇ = J⁻¹ q̇`.
    pub fn jacobian_inv(&self) -> &Matrix6 {
        &self.jinv
    }

    /// Distance from the convention's singular set, `|det T|` (`|sin theta|` for z-x-z).
    pub fn formulation_margin(&self) -> f64 {
        self.seq.formulation_margin(&angles_of(&self.q))
    }
}

/// Velocity-level state (eqs. 4, 10–12, 19–22).
#[derive(Debug, Clone, PartialEq)]
pub struct Rates {
    /// `q̇`.
    pub qd: Vector6,
    /// Platform angular velocity `ω` in W, rad/s (eq. 4).
    pub omega: Vector3,
    /// Velocities `ȧ_i` of the platform attachment points, m/s (eq. 10).
    pub adot: PerStrut3,
    /// Strut extension rates `l̇_i`, m/s (eq. 11).
    pub ldot: Vector6,
    /// `ṅ_i = (ȧ_i − l̇_i n_i) / l_i`, 1/s (eq. 20, corrected).
    pub ndot: PerStrut3,
}

impl Rates {
    /// Computes the velocity-level quantities at `pose` for Euler-angle rates `qd`.
    // Inlined, so that the caller's frame holds the result: returned by value through a
    // `Result`, it is otherwise copied (a tenth of a Newton–Euler solve, by instruction count).
    #[inline(always)]
    pub fn new(pose: &Pose, qd: &Vector6) -> Result<Self> {
        check_finite("qd", qd)?;
        let xd = Vector3::new(qd[0], qd[1], qd[2]);
        let omega = pose.omega_map * Vector3::new(qd[3], qd[4], qd[5]);
        let mut adot = [Vector3::zeros(); N_STRUTS];
        let mut ndot = [Vector3::zeros(); N_STRUTS];
        let mut ldot = Vector6::zeros();
        let out = adot
            .iter_mut()
            .zip(ldot.as_mut_slice())
            .zip(ndot.iter_mut());
        let geometry = pose.r.iter().zip(&pose.n).zip(pose.l.as_slice());
        for (((adot, ldot), ndot), ((r, &n), &l)) in out.zip(geometry) {
            *adot = xd + omega.cross(r);
            *ldot = adot.dot(&n);
            *ndot = (*adot - n * *ldot) / l;
        }
        Ok(Rates {
            qd: *qd,
            omega,
            adot,
            ldot,
            ndot,
        })
    }

    /// `dT/dt` at this state (eq. 5's second matrix, eq. 26's lower block).
    pub fn omega_map_dot(&self, pose: &Pose) -> Matrix3 {
        pose.seq.rate_map_dot(&pose.omega_map, &angles_of(&self.qd))
    }
}

/// `d(J1⁻¹)/dt` (eq. 25), with `ω_i × n_i` replaced by `ṅ_i` (eq. 20) as the paper suggests,
/// so that it holds for every joint code.
pub fn j1inv_dot(pose: &Pose, rates: &Rates) -> Matrix6 {
    let mut d = Matrix6::zeros();
    let struts = pose.r.iter().zip(&pose.n).zip(&rates.ndot);
    for (i, ((r, n), ndot)) in struts.enumerate() {
        let rdot = rates.omega.cross(r);
        let w = rdot.cross(n) + r.cross(ndot);
        set_row(&mut d, i, ndot, &w);
    }
    d
}

/// `d(J⁻¹)/dt = d(J1⁻¹)/dt J2⁻¹ + J1⁻¹ d(J2⁻¹)/dt` (eqs. 24–26).
pub fn jacobian_inv_dot(pose: &Pose, rates: &Rates) -> Matrix6 {
    let d1 = j1inv_dot(pose, rates);
    let t = &pose.omega_map;
    let tdot = rates.omega_map_dot(pose);
    let mut d = d1;
    for ((mut row, d1row), j1row) in d
        .row_iter_mut()
        .zip(d1.row_iter())
        .zip(pose.j1inv.row_iter())
    {
        let w = d1row.fixed_columns::<3>(3) * t + j1row.fixed_columns::<3>(3) * tdot;
        row.fixed_columns_mut::<3>(3).copy_from(&w);
    }
    d
}

/// Acceleration-level state (eqs. 5, 17–18).
#[derive(Debug, Clone, PartialEq)]
pub struct Accels {
    /// `q̈`.
    pub qdd: Vector6,
    /// Platform angular acceleration `α` in W, rad/s² (eq. 5).
    pub alpha: Vector3,
    /// Accelerations `ä_i` of the platform attachment points, m/s² (eq. 17).
    pub addot: PerStrut3,
    /// Strut accelerations `l̈_i`, m/s² (eq. 18).
    pub lddot: Vector6,
}

impl Accels {
    /// Computes the acceleration-level quantities from eqs. 17–18 (point accelerations).
    // Inlined, so that the caller's frame holds the result: returned by value through a
    // `Result`, it is otherwise copied (a tenth of a Newton–Euler solve, by instruction count).
    #[inline(always)]
    pub fn new(pose: &Pose, rates: &Rates, qdd: &Vector6) -> Result<Self> {
        check_finite("qdd", qdd)?;
        let xdd = Vector3::new(qdd[0], qdd[1], qdd[2]);
        let alpha = pose.omega_map * Vector3::new(qdd[3], qdd[4], qdd[5])
            + rates.omega_map_dot(pose) * angles_of(&rates.qd);
        let w = rates.omega;
        let mut addot = [Vector3::zeros(); N_STRUTS];
        let mut lddot = Vector6::zeros();
        let out = addot.iter_mut().zip(lddot.as_mut_slice());
        let struts = pose
            .r
            .iter()
            .zip(&pose.n)
            .zip(rates.adot.iter().zip(&rates.ndot));
        for ((addot, lddot), ((r, n), (adot, ndot))) in out.zip(struts) {
            *addot = xdd + alpha.cross(r) + w.cross(&w.cross(r));
            *lddot = addot.dot(n) + adot.dot(ndot);
        }
        Ok(Accels {
            qdd: *qdd,
            alpha,
            addot,
            lddot,
        })
    }
}

/// Strut lengths at `q` (eqs. 6–8), checked against the stroke limits.
///
/// # Example
/// ```
/// use hexa_core::{kinematics::inverse::ik, Machine, JointCode, Vector6};
/// let m = Machine::ingersoll(JointCode::SS);
/// let l = ik(&m, &Vector6::new(0.2, 0.3, -0.4, 0.1, -1.4, 0.1)).unwrap();
/// assert!((l[0] - 3.0508).abs() < 1e-4); // eq. 31
/// ```
pub fn ik(m: &Machine, q: &Pose6) -> Result<Lengths> {
    let l = unchecked_lengths(m, q);
    // One test for the common case (a non-finite `q` fails it too); the slow path finds the
    // first failure, as reported.
    if all_within(
        &l,
        MIN_STRUT_LENGTH.max(m.length_min),
        m.length_max.min(f64::MAX),
    ) {
        return Ok(l);
    }
    check_finite("q", q)?;
    check_lengths(&l)?;
    m.check_stroke(&l)?;
    Ok(l)
}

/// Strut lengths at `q` (eqs. 6–8) without the stroke check and without the directions and
/// Jacobian that [`Pose::new`] also computes: the servo-loop path.
pub fn lengths(m: &Machine, q: &Pose6) -> Result<Lengths> {
    let l = unchecked_lengths(m, q);
    if all_within(&l, MIN_STRUT_LENGTH, f64::MAX) {
        return Ok(l);
    }
    check_finite("q", q)?;
    check_lengths(&l)?;
    Ok(l)
}

/// `‖x + R ᴾa_i − b_i‖` (eqs. 6–8) for the six struts, unchecked: NaN or ∞ where `q` is not
/// finite (a NaN angle gives a NaN rotation, and every strut has it), which the callers'
/// length test catches, so that they check `q` only once it has failed.
#[inline(always)]
fn unchecked_lengths(m: &Machine, q: &Pose6) -> Lengths {
    m.orientation.dispatch(LengthsAt { m, q })
}

/// [`unchecked_lengths`] with the machine's rotation kernel inlined.
struct LengthsAt<'a> {
    m: &'a Machine,
    q: &'a Pose6,
}

impl WithRotation for LengthsAt<'_> {
    type Output = Lengths;

    /// Two struts to an SSE2 register ([`strut_pairs`], of which only the lengths are kept).
    #[inline(always)]
    fn run<R: RotationKernel>(self, seq: &EulerSequence) -> Lengths {
        let (m, q) = (self.m, self.q);
        let rot = R::rotation(seq, &angles_of(q));
        let mut l = Lengths::zeros();
        let x = Vector3::new(q[0], q[1], q[2]);
        for (out, s) in l
            .as_mut_slice()
            .chunks_exact_mut(2)
            .zip(strut_pairs(m, &x, &rot))
        {
            out.copy_from_slice(&s.l.to_array());
        }
        l
    }
}

/// Whether every length lies in `[lo, hi]` (false for NaN): two struts to a comparison, one
/// branch.
#[inline(always)]
fn all_within(l: &Lengths, lo: f64, hi: f64) -> bool {
    let (lo, hi) = (f64x2::splat(lo), f64x2::splat(hi));
    let within = l
        .as_slice()
        .chunks_exact(2)
        .map(|p| {
            f64x2::new([
                p.first().copied().unwrap_or(f64::NAN),
                p.last().copied().unwrap_or(f64::NAN),
            ])
        })
        .fold(f64x2::splat(f64::from_bits(u64::MAX)), |ok, p| {
            ok & p.simd_ge(lo) & p.simd_le(hi)
        });
    within.all()
}

/// [`check_length`] on each strut in turn.
fn check_lengths(l: &Lengths) -> Result<()> {
    for (strut, &li) in l.iter().enumerate() {
        check_length(strut, li)?;
    }
    Ok(())
}

/// `W_R_P` at `q`, in the machine's angle convention (eq. 3 for z-x-z).
pub fn rotation_at(m: &Machine, q: &Pose6) -> Result<Matrix3> {
    check_finite("q", q)?;
    Ok(m.orientation.rotation(&angles_of(q)))
}

/// Refuses reference angles (a guess, a reference pose) beyond
/// ±[`crate::math::rotation::MAX_REFERENCE_ANGLE`], near which no angle can be matched to them
/// without losing its digits.
pub(crate) fn check_reference_angles(argument: &'static str, q: &Pose6) -> Result<()> {
    let limit = crate::math::rotation::MAX_REFERENCE_ANGLE;
    for (k, &angle) in q.iter().enumerate().skip(3) {
        if !(angle.abs() <= limit) {
            return Err(HexaError::InvalidArgument {
                argument,
                message: format!(
                    "angle [{k}] = {angle} rad is beyond ±{limit:e} rad: give angles near their \
                     principal range"
                ),
            });
        }
    }
    Ok(())
}

/// Largest `|RᵀR − I|` entry accepted from a caller as a rotation matrix.
pub const ROTATION_TOLERANCE: f64 = 1e-6;

/// The pose `q` of a platform at `position` with rotation `rot`, its angles in the machine's
/// convention: of the two angle triples of `rot`, the one nearest to `reference`'s angles,
/// each within π of them (see [`EulerSequence::angles`]). A matrix up to
/// [`ROTATION_TOLERANCE`] from orthonormal is accepted as it is: the angles then reproduce it
/// to that tolerance, not to rounding.
///
/// Errors: non-finite input, reference angles beyond ±1e6 rad, or `rot` not a proper
/// rotation (`|RᵀR − I| > 1e-6` or `det R < 0`), as [`HexaError::InvalidArgument`] naming
/// `reference` or `rotation`.
pub fn pose_from_rotation(
    m: &Machine,
    position: &Vector3,
    rot: &Matrix3,
    reference: &Pose6,
) -> Result<Pose6> {
    check_finite("position", position)?;
    let flat = nalgebra::SVector::<f64, 9>::from_column_slice(rot.as_slice());
    if let Err(HexaError::NonFinite { index, value, .. }) = check_finite("rotation", &flat) {
        // Column-major index → (row, column) of the caller's row-major matrix.
        return Err(HexaError::InvalidArgument {
            argument: "rotation",
            message: format!(
                "entry [{}][{}] is not finite ({value})",
                index % 3,
                index / 3
            ),
        });
    }
    check_finite("reference", reference)?;
    check_reference_angles("reference", reference)?;
    let err = (rot.tr_mul(rot) - Matrix3::identity()).amax();
    if !(err <= ROTATION_TOLERANCE) {
        return Err(HexaError::InvalidArgument {
            argument: "rotation",
            message: format!(
                "not orthonormal: the largest entry of R^T R - I is {err:e}, above {ROTATION_TOLERANCE:e}"
            ),
        });
    }
    let det = rot.determinant();
    if det < 0.0 {
        return Err(HexaError::InvalidArgument {
            argument: "rotation",
            message: format!("is a reflection (det = {det}), not a rotation"),
        });
    }
    let a = m.orientation.angles(rot, &angles_of(reference));
    Ok(Pose6::new(
        position.x, position.y, position.z, a.x, a.y, a.z,
    ))
}

/// `d(J⁻¹)/dt` at `q` moving with `qd` (eqs. 24–26), from the machine and the state; an
/// overflowed result (inputs far outside any physical range) is an error.
pub fn jacobian_inv_dot_at(m: &Machine, q: &Pose6, qd: &Vector6) -> Result<Matrix6> {
    let pose = Pose::new(m, q)?;
    let rates = Rates::new(&pose, qd)?;
    check_result_matrix("d(J^-1)/dt", jacobian_inv_dot(&pose, &rates))
}

/// Strut extension rates `l̇ = J⁻¹ q̇` (eq. 15).
pub fn strut_velocities(m: &Machine, q: &Pose6, qd: &Vector6) -> Result<Vector6> {
    let pose = Pose::new(m, q)?;
    check_result("strut velocities", Rates::new(&pose, qd)?.ldot)
}

/// Strut accelerations `l̈` from point accelerations (eqs. 17–18).
pub fn strut_accelerations(m: &Machine, q: &Pose6, qd: &Vector6, qdd: &Vector6) -> Result<Vector6> {
    let pose = Pose::new(m, q)?;
    let rates = Rates::new(&pose, qd)?;
    check_result(
        "strut accelerations",
        Accels::new(&pose, &rates, qdd)?.lddot,
    )
}

/// Strut accelerations by the Jacobian form `l̈ = J⁻¹ q̈ + d(J⁻¹)/dt q̇` (eq. 23). Agrees with
/// [`strut_accelerations`] to rounding; kept as an independent check.
pub fn strut_accelerations_jacobian(
    m: &Machine,
    q: &Pose6,
    qd: &Vector6,
    qdd: &Vector6,
) -> Result<Vector6> {
    check_finite("qdd", qdd)?;
    let pose = Pose::new(m, q)?;
    let rates = Rates::new(&pose, qd)?;
    check_result(
        "strut accelerations",
        pose.jacobian_inv() * qdd + jacobian_inv_dot(&pose, &rates) * qd,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::machine::JointCode;
    use proptest::prelude::*;

    pub(crate) fn home() -> Pose6 {
        Pose6::new(0.0, 0.3, 0.0, 0.0, -core::f64::consts::FRAC_PI_2, 0.0)
    }

    #[test]
    fn eq31_from_eq30() {
        let m = Machine::ingersoll(JointCode::SS);
        let l = ik(&m, &Pose6::new(0.2, 0.3, -0.4, 0.1, -1.4, 0.1)).unwrap();
        let expected = [3.0508, 3.232344, 3.2997, 3.4560, 3.5797, 3.6935];
        for i in 0..6 {
            assert!((l[i] - expected[i]).abs() < 1e-4, "l{} = {}", i + 1, l[i]);
        }
    }

    proptest! {
        /// The two-struts-a-register lengths are `‖x + R p − b‖` as nalgebra computes it, to
        /// the bit, and `ik` refuses exactly what the strut-by-strut checks refuse, with the
        /// same error.
        #[test]
        fn simd_lengths_are_nalgebras_bits(
            x in -1.0..1.0f64, y in -0.5..1.5f64, z in -1.0..1.0f64,
            a in -4.0..4.0f64, b in -4.0..4.0f64, c in -4.0..4.0f64,
            j in 0usize..3, k in 0usize..24,
        ) {
            // Every sequence: each has its own inlined copy of the struts' code.
            let mut m = Machine::ingersoll([JointCode::SS, JointCode::US, JointCode::SU][j]);
            m.orientation = EulerSequence::parse(crate::math::rotation::ALL_SEQUENCES[k]).unwrap();
            let q = Pose6::new(x, y, z, a, b, c);
            let rot = m.orientation.rotation(&angles_of(&q));
            let o = Vector3::new(x, y, z);
            let mut want = Lengths::zeros();
            for ((p, bp), w) in m.platform_points.iter().zip(&m.base_points).zip(want.iter_mut()) {
                *w = (o + rot * *p - *bp).norm();
            }
            let l = unchecked_lengths(&m, &q);
            for i in 0..N_STRUTS {
                prop_assert_eq!(l[i].to_bits(), want[i].to_bits(), "strut {}", i);
            }
            let slow = check_lengths(&want).and_then(|()| m.check_stroke(&want)).map(|()| want);
            prop_assert_eq!(format!("{:?}", ik(&m, &q)), format!("{slow:?}"));
            let slow = check_lengths(&want).map(|()| want);
            prop_assert_eq!(format!("{:?}", lengths(&m, &q)), format!("{slow:?}"));
        }
    }

    /// Eqs. 6–9 and 14–16 strut by strut with nalgebra's vectors: what the pairs of
    /// [`strut_pairs`] must equal to the bit.
    fn strut_by_strut(m: &Machine, q: &Pose6) -> Result<(Pose, Matrix6)> {
        check_finite("q", q)?;
        let (rot, t) = m.orientation.rotation_and_rate_map(&angles_of(q));
        let x = Vector3::new(q[0], q[1], q[2]);
        let mut p = Pose::new(m, &home())?;
        (p.q, p.rot, p.omega_map) = (*q, rot, t);
        for i in 0..N_STRUTS {
            let r = rot * m.platform_points[i];
            let big_l = x + r - m.base_points[i];
            let l = check_length(i, big_l.norm())?;
            let n = big_l * (1.0 / l);
            let w = r.cross(&n);
            (p.r[i], p.a[i], p.n[i], p.l[i]) = (r, x + r, n, l);
            set_row(&mut p.j1inv, i, &n, &w);
            set_row(&mut p.jinv, i, &n, &(t.transpose() * w));
        }
        let j1 = p.j1inv;
        Ok((p, j1))
    }

    proptest! {
        /// `Pose::new`, `lengths_and_j1inv_at` and `lengths_and_jacobian_inv` are the bits of
        /// the strut-by-strut computation, and refuse what it refuses with the same error,
        /// on poses that include struts of zero and of overflowing length.
        #[test]
        fn strut_pairs_are_the_bits_of_strut_by_strut(
            x in -1.0..1.0f64, y in -0.5..1.5f64, z in -1.0..1.0f64,
            a in -4.0..4.0f64, b in -4.0..4.0f64, c in -4.0..4.0f64,
            j in 0usize..3, k in 0usize..24, special in 0usize..8,
        ) {
            let mut m = Machine::ingersoll([JointCode::SS, JointCode::US, JointCode::SU][j]);
            m.orientation = EulerSequence::parse(crate::math::rotation::ALL_SEQUENCES[k]).unwrap();
            let mut q = Pose6::new(x, y, z, a, b, c);
            match special {
                // Strut 3's platform point on its base point: a zero length.
                1 => {
                    let rot = m.orientation.rotation(&angles_of(&q));
                    let at = m.base_points[3] - rot * m.platform_points[3];
                    q.fixed_rows_mut::<3>(0).copy_from(&at);
                }
                2 => q[1] = 1e300,
                3 => q[4] = f64::NAN,
                _ => {}
            }
            let want = strut_by_strut(&m, &q);
            let got = Pose::new(&m, &q);
            match (&got, &want) {
                (Ok(p), Ok((w, _))) => {
                    let bits = |p: &Pose| {
                        let v: Vec<u64> = p.r.iter().chain(&p.a).chain(&p.n).flat_map(|v| v.iter().copied())
                            .chain(p.l.iter().copied()).chain(p.j1inv.iter().copied()).chain(p.jinv.iter().copied())
                            .map(f64::to_bits).collect();
                        v
                    };
                    prop_assert_eq!(bits(p), bits(w));
                }
                _ => prop_assert_eq!(format!("{:?}", got.err()), format!("{:?}", want.as_ref().err())),
            }
            let want_j = want.as_ref().map(|(p, j1)| (p.l, *j1, p.jinv));
            let rot = m.orientation.rotation(&angles_of(&q));
            let at = lengths_and_j1inv_at(&m, &Vector3::new(q[0], q[1], q[2]), &rot);
            let full = lengths_and_jacobian_inv(&m, &q);
            match (&at, &full, &want_j) {
                (Ok((l1, j1)), Ok((l2, j2)), Ok((l, w1, w2))) => {
                    let b = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                    prop_assert_eq!(b(l1.as_slice()), b(l.as_slice()));
                    prop_assert_eq!(b(l2.as_slice()), b(l.as_slice()));
                    prop_assert_eq!(b(j1.as_slice()), b(w1.as_slice()));
                    prop_assert_eq!(b(j2.as_slice()), b(w2.as_slice()));
                }
                _ => {
                    let e = format!("{:?}", want_j.as_ref().err());
                    prop_assert_eq!(format!("{:?}", full.as_ref().err()), e.clone());
                    if special != 3 {
                        prop_assert_eq!(format!("{:?}", at.as_ref().err()), e);
                    }
                }
            }
        }
    }

    #[test]
    fn degenerate_and_non_finite_inputs_are_errors() {
        let m = Machine::ingersoll(JointCode::SS);
        let mut q = home();
        q[2] = f64::NAN;
        assert!(matches!(
            Pose::new(&m, &q),
            Err(HexaError::NonFinite {
                argument: "q",
                index: 2,
                ..
            })
        ));
        let far = Pose6::new(0.0, 10.0, 0.0, 0.0, -1.5, 0.0);
        assert!(matches!(
            ik(&m, &far),
            Err(HexaError::StrutOutOfRange { .. })
        ));
        // Put a_0 exactly on b_0: zero-length strut.
        let b0 = m.base_points()[0];
        let rot = EulerSequence::ZXZ.rotation(&Vector3::new(0.0, -1.5, 0.0));
        let x = b0 - rot * m.platform_points()[0];
        let q0 = Pose6::new(x.x, x.y, x.z, 0.0, -1.5, 0.0);
        assert!(matches!(
            Pose::new(&m, &q0),
            Err(HexaError::DegenerateStrut { strut: 0, .. })
        ));
    }

    /// `ik` and `lengths` check `q` only once the lengths fail their test: a non-finite entry
    /// must fail it in every sequence's copy of the code, and be named as before.
    #[test]
    fn ik_names_a_non_finite_q_in_every_sequence() {
        for s in crate::math::rotation::ALL_SEQUENCES {
            let mut m = Machine::ingersoll(JointCode::US);
            m.orientation = EulerSequence::parse(s).unwrap();
            for k in 0..6 {
                for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                    let mut q = home();
                    q[k] = bad;
                    for r in [ik(&m, &q), lengths(&m, &q)] {
                        assert!(
                            matches!(
                                r,
                                Err(HexaError::NonFinite { argument: "q", index, .. }) if index == k
                            ),
                            "{s} q[{k}] = {bad}: {r:?}"
                        );
                    }
                }
            }
        }
    }

    fn pose_strategy() -> impl Strategy<Value = (Pose6, Vector6, Vector6)> {
        let q = prop::array::uniform6(-1.0..1.0f64);
        let qd = prop::array::uniform6(-1.0..1.0f64);
        let qdd = prop::array::uniform6(-1.0..1.0f64);
        (q, qd, qdd).prop_map(|(a, b, c)| {
            let s = Vector6::new(0.2, 0.2, 0.2, 0.3, 0.3, 0.3);
            (
                home() + Vector6::from(a).component_mul(&s),
                Vector6::from(b),
                Vector6::from(c),
            )
        })
    }

    proptest! {
        #[test]
        fn jacobian_inv_matches_central_differences((q, _qd, _qdd) in pose_strategy()) {
            let m = Machine::ingersoll(JointCode::SS);
            let pose = Pose::new(&m, &q).unwrap();
            prop_assert_eq!(lengths(&m, &q).unwrap(), pose.l);
            let j = *pose.jacobian_inv();
            let h = 1e-6;
            for k in 0..6 {
                let mut qp = q; qp[k] += h;
                let mut qm = q; qm[k] -= h;
                let col = (Pose::new(&m, &qp).unwrap().l - Pose::new(&m, &qm).unwrap().l) / (2.0 * h);
                prop_assert!((col - j.column(k)).norm() < 1e-8);
            }
        }

        #[test]
        fn jacobian_inv_dot_matches_central_differences((q, qd, _qdd) in pose_strategy()) {
            let m = Machine::ingersoll(JointCode::SS);
            let pose = Pose::new(&m, &q).unwrap();
            let d = jacobian_inv_dot(&pose, &Rates::new(&pose, &qd).unwrap());
            let h = 1e-6;
            let jp = *Pose::new(&m, &(q + qd * h)).unwrap().jacobian_inv();
            let jm = *Pose::new(&m, &(q - qd * h)).unwrap().jacobian_inv();
            prop_assert!(((jp - jm) / (2.0 * h) - d).norm() < 1e-8);
        }

        #[test]
        fn acceleration_forms_agree((q, qd, qdd) in pose_strategy()) {
            let m = Machine::ingersoll(JointCode::SS);
            let a = strut_accelerations(&m, &q, &qd, &qdd).unwrap();
            let b = strut_accelerations_jacobian(&m, &q, &qd, &qdd).unwrap();
            prop_assert!((a - b).norm() < 1e-12 * (1.0 + a.norm()));
        }

        #[test]
        fn lddot_matches_second_difference_of_lengths((q, qd, qdd) in pose_strategy()) {
            let m = Machine::ingersoll(JointCode::SS);
            let l = |t: f64| Pose::new(&m, &(q + qd * t + qdd * (0.5 * t * t))).unwrap().l;
            let h = 1e-4;
            let fd = (l(h) - l(0.0) * 2.0 + l(-h)) / (h * h);
            let a = strut_accelerations(&m, &q, &qd, &qdd).unwrap();
            prop_assert!((fd - a).norm() < 1e-5 * (1.0 + a.norm()));
        }
    }
}
