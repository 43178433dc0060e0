//! Orientation: the z-x-z Euler rotation (eq. 3) and the Euler-rate → angular-velocity map
//! (eqs. 4–5, with eq. 4's top-right entry corrected to `sin phi sin theta`, as eq. 16 has it).

use crate::types::{Matrix3, Vector3};

/// `W_R_P` for z-x-z Euler angles (eq. 3): rotate `phi` about Z, `theta` about the new x,
/// `psi` about the new z. Columns are the platform axes expressed in W.
///
/// # Example
/// ```
/// use hexa_core::rotation::rotation;
/// let r = rotation(0.0, -std::f64::consts::FRAC_PI_2, 0.0);
/// // At home the platform z axis points up, along world +Y.
/// assert!((r.column(2) - nalgebra::Vector3::new(0.0, 1.0, 0.0)).norm() < 1e-15);
/// ```
#[inline]
pub fn rotation(phi: f64, theta: f64, psi: f64) -> Matrix3 {
    let (sf, cf) = phi.sin_cos();
    let (st, ct) = theta.sin_cos();
    let (sp, cp) = psi.sin_cos();
    rotation_sc(sf, cf, st, ct, sp, cp)
}

/// [`rotation`] from precomputed sines and cosines of `(phi, theta, psi)`.
#[inline]
pub(crate) fn rotation_sc(sf: f64, cf: f64, st: f64, ct: f64, sp: f64, cp: f64) -> Matrix3 {
    Matrix3::new(
        cp * cf - ct * sf * sp,
        -sp * cf - ct * sf * cp,
        st * sf,
        cp * sf + ct * cf * sp,
        -sp * sf + ct * cf * cp,
        -st * cf,
        sp * st,
        cp * st,
        ct,
    )
}

/// `T(phi, theta)` with `omega = T · (phidot, thetadot, psidot)`, omega in W (eq. 4, corrected).
/// Singular where `sin theta = 0` (the formulation singularity).
#[inline]
pub fn omega_map(phi: f64, theta: f64) -> Matrix3 {
    let (sf, cf) = phi.sin_cos();
    let (st, ct) = theta.sin_cos();
    omega_map_sc(sf, cf, st, ct)
}

#[inline]
pub(crate) fn omega_map_sc(sf: f64, cf: f64, st: f64, ct: f64) -> Matrix3 {
    Matrix3::new(0.0, cf, sf * st, 0.0, sf, -cf * st, 1.0, 0.0, ct)
}

/// `dT/dt` for Euler rates `(phidot, thetadot)` (the second matrix of eq. 5; also eq. 26).
#[inline]
pub fn omega_map_dot(phi: f64, theta: f64, phidot: f64, thetadot: f64) -> Matrix3 {
    let (sf, cf) = phi.sin_cos();
    let (st, ct) = theta.sin_cos();
    Matrix3::new(
        0.0,
        -phidot * sf,
        phidot * cf * st + thetadot * sf * ct,
        0.0,
        phidot * cf,
        phidot * sf * st - thetadot * cf * ct,
        0.0,
        0.0,
        -thetadot * st,
    )
}

/// Platform angular velocity in W from Euler angles and their rates (eq. 4).
#[inline]
pub fn angular_velocity(euler: &Vector3, euler_dot: &Vector3) -> Vector3 {
    omega_map(euler.x, euler.y) * euler_dot
}

/// Platform angular acceleration in W (eq. 5): `alpha = T · eddot + dT/dt · edot`.
#[inline]
pub fn angular_acceleration(euler: &Vector3, euler_dot: &Vector3, euler_ddot: &Vector3) -> Vector3 {
    omega_map(euler.x, euler.y) * euler_ddot
        + omega_map_dot(euler.x, euler.y, euler_dot.x, euler_dot.y) * euler_dot
}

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

    #[test]
    fn rotation_is_z_x_z_product() {
        let (f, t, p) = (0.3, -1.2, 0.7);
        let rz = |a: f64| nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), a);
        let rx = |a: f64| nalgebra::Rotation3::from_axis_angle(&Vector3::x_axis(), a);
        let expected = (rz(f) * rx(t) * rz(p)).into_inner();
        assert_relative_eq!(rotation(f, t, p), expected, epsilon = 1e-15);
    }

    proptest! {
        /// omega from the skew part of Rdot R^T (central differences) equals T · edot.
        #[test]
        fn omega_map_matches_finite_differences(
            f in -3.0..3.0f64, t in -2.8..-0.3f64, p in -3.0..3.0f64,
            fd in -1.0..1.0f64, td in -1.0..1.0f64, pd in -1.0..1.0f64,
        ) {
            let h = 1e-6;
            let r = |s: f64| rotation(f + fd * s, t + td * s, p + pd * s);
            let rdot = (r(h) - r(-h)) / (2.0 * h);
            let omega_fd = unskew(&(rdot * r(0.0).transpose()));
            let omega = angular_velocity(&Vector3::new(f, t, p), &Vector3::new(fd, td, pd));
            prop_assert!((omega - omega_fd).norm() < 1e-8 * (1.0 + omega.norm()));
        }

        /// alpha of eq. 5 equals the central difference of omega along e(t) = e + ed t + edd t²/2.
        #[test]
        fn alpha_matches_finite_differences(
            f in -3.0..3.0f64, t in -2.8..-0.3f64, p in -3.0..3.0f64,
            fd in -1.0..1.0f64, td in -1.0..1.0f64, pd in -1.0..1.0f64,
            fdd in -1.0..1.0f64, tdd in -1.0..1.0f64, pdd in -1.0..1.0f64,
        ) {
            let e = Vector3::new(f, t, p);
            let ed = Vector3::new(fd, td, pd);
            let edd = Vector3::new(fdd, tdd, pdd);
            let w = |s: f64| angular_velocity(&(e + ed * s + edd * (0.5 * s * s)), &(ed + edd * s));
            let h = 1e-5;
            let alpha_fd = (w(h) - w(-h)) / (2.0 * h);
            let alpha = angular_acceleration(&e, &ed, &edd);
            prop_assert!((alpha - alpha_fd).norm() < 1e-7 * (1.0 + alpha.norm()));
        }
    }
}
