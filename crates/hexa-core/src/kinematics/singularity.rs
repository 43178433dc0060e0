//! Singularity measures (section 4.2): the configuration singularity, where `J1⁻¹` is
//! singular, and the formulation singularity of the machine's angle convention, where `T`
//! (eq. 4) is: `sin q4 = 0` for proper Euler sequences (the paper's z-x-z: `sin theta = 0`),
//! `cos q4 = 0` for Tait–Bryan ones.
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
use crate::kinematics::inverse::Pose;
use crate::math::types::Pose6;
use crate::model::machine::Machine;

/// Above this 2-norm condition number of `J1⁻¹` a pose is reported as near a configuration
/// singularity: solves with `J1⁻¹` (forward kinematics, eq. 68) then lose more than 8 of the
/// 16 significant digits. The Ingersoll machine at home has a condition number of about 10.
pub const COND_J1INV_MAX: f64 = 1e8;

/// Below this `|det T|` a pose is reported as near the formulation singularity: the Euler
/// rates of a given angular velocity then grow as `1/|det T|` (1e6 times the angular speed).
pub const FORMULATION_MARGIN_MIN: f64 = 1e-6;

/// How far a pose is from the two kinds of singularity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SingularityReport {
    /// `det J1⁻¹` (units m³).
    pub det_j1inv: f64,
    /// 2-norm condition number of `J1⁻¹` (∞ when singular).
    pub cond_j1inv: f64,
    /// `|det T|`, the distance from the convention's singular set: `|sin q4|` (proper Euler,
    /// e.g. z-x-z) or `|cos q4|` (Tait–Bryan, e.g. x-y-z).
    pub formulation_margin: f64,
    /// `det J⁻¹ = det J1⁻¹ · det T` (for z-x-z `det T = −sin theta`).
    pub det_jinv: f64,
}

impl SingularityReport {
    /// `cond_j1inv > COND_J1INV_MAX`.
    pub fn near_configuration_singularity(&self) -> bool {
        !(self.cond_j1inv <= COND_J1INV_MAX)
    }
    /// `formulation_margin < FORMULATION_MARGIN_MIN`.
    pub fn near_formulation_singularity(&self) -> bool {
        self.formulation_margin < FORMULATION_MARGIN_MIN
    }
}

/// Singularity measures at `q`.
pub fn singularity(m: &Machine, q: &Pose6) -> Result<SingularityReport> {
    let pose = Pose::new(m, q)?;
    let det_j1inv = pose.j1inv.determinant();
    let sv = crate::math::linalg::singular_values6(&pose.j1inv, "singular values of J1^-1")?;
    let (smin, smax) = (sv.min(), sv.max());
    let cond_j1inv = if smin > 0.0 {
        smax / smin
    } else {
        f64::INFINITY
    };
    let det_t = pose.omega_map.determinant();
    Ok(SingularityReport {
        det_j1inv,
        cond_j1inv,
        formulation_margin: pose.formulation_margin(),
        det_jinv: det_j1inv * det_t,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::machine::JointCode;

    #[test]
    fn home_is_far_from_both_singularities() {
        let m = Machine::ingersoll(JointCode::SS);
        let q = Pose6::new(0.0, 0.3, 0.0, 0.0, -core::f64::consts::FRAC_PI_2, 0.0);
        let r = singularity(&m, &q).unwrap();
        assert!(!r.near_configuration_singularity() && !r.near_formulation_singularity());
        assert!(r.cond_j1inv > 1.0 && r.cond_j1inv < 100.0, "{r:?}");
        // det T = -sin(theta) = 1 at theta = -pi/2.
        assert!((r.det_jinv - r.det_j1inv).abs() < 1e-12 * r.det_j1inv.abs());
    }

    #[test]
    fn theta_zero_is_a_formulation_singularity() {
        let m = Machine::ingersoll(JointCode::SS);
        let r = singularity(&m, &Pose6::new(0.0, 0.3, 0.0, 0.3, 0.0, 0.0)).unwrap();
        assert!(r.near_formulation_singularity());
        assert!(r.det_jinv.abs() < 1e-12);
    }

    #[test]
    fn every_convention_reports_its_own_singular_set() {
        use crate::math::rotation::{EulerSequence, ALL_SEQUENCES};
        let base = Machine::ingersoll(JointCode::SS);
        for s in ALL_SEQUENCES {
            let mut m = base.clone();
            m.orientation = EulerSequence::parse(s).unwrap();
            let on = if m.orientation.is_proper_euler() {
                0.0
            } else {
                core::f64::consts::FRAC_PI_2
            };
            // The platform's rotation barely matters here: the strut lengths stay valid.
            let r = singularity(&m, &Pose6::new(0.0, 0.3, 0.0, 0.2, on, -0.1)).unwrap();
            assert!(
                r.near_formulation_singularity() && r.formulation_margin < 1e-15,
                "{s}"
            );
            assert!(r.det_jinv.abs() < 1e-12 * r.det_j1inv.abs(), "{s}");
            let r = singularity(&m, &Pose6::new(0.0, 0.3, 0.0, 0.2, on + 0.3, -0.1)).unwrap();
            assert!((r.formulation_margin - 0.3f64.sin()).abs() < 1e-15, "{s}");
            assert!(
                (r.det_jinv.abs() - r.det_j1inv.abs() * 0.3f64.sin()).abs()
                    < 1e-12 * r.det_j1inv.abs(),
                "{s}"
            );
        }
    }

    #[test]
    fn rotated_platform_is_a_configuration_singularity() {
        // Turning the platform a quarter turn about its normal at home lines the struts up
        // with it tangentially: the classic rotational singularity of octahedral hexapods
        // lies near there. Scan psi for the condition-number peak.
        let m = Machine::ingersoll(JointCode::SS);
        let mut worst = 0.0f64;
        for k in 0..=3600 {
            let psi = -core::f64::consts::PI + k as f64 * (2.0 * core::f64::consts::PI / 3600.0);
            let q = Pose6::new(0.0, 0.3, 0.0, 0.0, -core::f64::consts::FRAC_PI_2, psi);
            if let Ok(r) = singularity(&m, &q) {
                worst = worst.max(r.cond_j1inv);
            }
        }
        assert!(worst > 1e3, "largest condition number over psi: {worst}");
    }
}
