//! Named fixed-size aliases for the math used throughout the crate.
//!
//! Everything on a per-call path is one of these stack types; nothing allocates.

use nalgebra::{SMatrix, SVector};

/// A 3-vector (m, m/s, rad/s, N, … — the unit is given where it is used).
pub type Vector3 = SVector<f64, 3>;
/// A 6-vector: a pose `q`, its rates, six strut lengths, six forces.
pub type Vector6 = SVector<f64, 6>;
/// A 3×3 matrix (rotations, inertia tensors).
pub type Matrix3 = SMatrix<f64, 3, 3>;
/// A 6×6 matrix (Jacobians, mass matrices).
pub type Matrix6 = SMatrix<f64, 6, 6>;
/// A 3×6 matrix (maps from the platform twist to a body's velocity).
pub type Matrix3x6 = SMatrix<f64, 3, 6>;

/// Generalized coordinates `q = (X, Y, Z, phi, theta, psi)` (eq. 1): m, m, m, rad, rad, rad.
pub type Pose6 = Vector6;
/// Strut lengths `l = (l1 … l6)` (eq. 2), m.
pub type Lengths = Vector6;
/// One 3-vector per strut, in strut order.
pub type PerStrut3 = [Vector3; 6];

/// Number of struts.
pub const N_STRUTS: usize = 6;

/// The skew-symmetric cross-product matrix: `skew(a) * b == a × b`.
#[inline]
pub fn skew(a: &Vector3) -> Matrix3 {
    Matrix3::new(0.0, -a.z, a.y, a.z, 0.0, -a.x, -a.y, a.x, 0.0)
}
