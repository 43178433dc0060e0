//! PID gains from the drive linearized at home (a design aid for [`crate::control::pid`]).
//!
//! # The model it assumes
//!
//! At home at rest, each strut's drive with the platform reflected onto it (eqs. 82, 86,
//! 94–96) is, linearized,
//!
//! ```text
//! μ l̈ + V_a l̇ = K_t i,   L di/dt = v − R i − K_b n' l̇,   n' = 2π n / p,
//! ```
//!
//! with `μ` an eigenvalue of the reflected inertia `M_a I + K_a Jᵀ M J` (the joint-space
//! mass matrix of eq. 86 at home). With `v = kp e + ki ∫e − kd l̇` the closed loop of one
//! mode has the characteristic polynomial
//!
//! ```text
//! L μ s⁴ + (L V_a + R μ) s³ + (R V_a + K_t K_b n' + K_t kd) s² + K_t kp s + K_t ki.
//! ```
//!
//! The gains are chosen for `μ̄`, the largest of the six eigenvalues (the heaviest, slowest
//! mode): its dominant pair at the bandwidth `ω` with damping `ζ`, `s² + 2ζω s + ω²`; its
//! other two poles then sum to `−(R/L + V_a/μ̄) + 2ζω` whatever the gains (the s³
//! coefficient is the drive's), and are
//! placed as two real poles, at a third and two thirds of that sum (distinct: a double pole
//! would move by the square root of any error in the model), when that needs `kd ≥ 0`;
//! otherwise `kd = 0` and their
//! product is what the drive's own damping gives. Gravity's stiffness, the coupling of the
//! modes through the strut-to-strut terms beyond `μ`, friction, the amplifier's limits,
//! sampling and the sensors are left out; [`PidDesign::poles`] gives each of the six modes'
//! poles with the gains chosen, which the test `designed_poles_match_the_linearized_loop`
//! compares with the eigenvalues of the whole sampled closed loop.

use alloc::{format, string::String};
use nalgebra::{Complex, Matrix4, SymmetricEigen};

use crate::control::pid::PidGains;
use crate::drives::actuator::Drive;
use crate::dynamics::joint_space_dynamics;
use crate::error::{check_positive, HexaError, Result};
use crate::math::types::{Matrix6, Vector6};
use crate::model::machine::Machine;

/// A PID design and what it assumed.
#[derive(Debug, Clone, PartialEq)]
pub struct PidDesign {
    /// Proportional gain, V/m.
    pub kp: f64,
    /// Integral gain, V/(m·s).
    pub ki: f64,
    /// Derivative gain, V·s/m.
    pub kd: f64,
    /// The bandwidth asked for, rad/s.
    pub bandwidth: f64,
    /// The damping asked for.
    pub damping: f64,
    /// The reflected inertia designed for, `μ̄` (the heaviest mode's), kg·m.
    pub inertia: f64,
    /// The six modes' reflected inertias at home, ascending, kg·m.
    pub modes: [f64; 6],
    /// Per mode, the four closed-loop poles of the linearized drive with these gains, 1/s.
    pub poles: [[Complex<f64>; 4]; 6],
    /// Whether the second pair is placed as two real poles (else `kd = 0`).
    pub second_pair_real: bool,
}

impl PidDesign {
    /// The gains, the same for each strut.
    pub fn gains(&self) -> PidGains {
        PidGains {
            kp: Vector6::from_element(self.kp),
            ki: Vector6::from_element(self.ki),
            kd: Vector6::from_element(self.kd),
        }
    }

    /// What the design assumed, in words.
    pub fn assumptions(&self) -> String {
        format!(
            "each strut's drive linearized at home at rest (eqs. 82, 86, 94-96), the platform \
             reflected onto it: designed for the heaviest mode's reflected inertia {:.4} kg m \
             (the six modes span {:.4} to {:.4} kg m; see poles for each), its dominant pair \
             at {:.4} rad/s with damping {:.4}, its other pair {}; the same gains on every strut; \
             left out: gravity's stiffness, joint friction, the amplifier's limits, sampling \
             and sensor effects (take the period well below 1/bandwidth)",
            self.inertia,
            self.modes[0],
            self.modes[5],
            self.bandwidth,
            self.damping,
            if self.second_pair_real {
                "real, at a third and two thirds of the sum the drive fixes"
            } else {
                "where the drive's own damping puts it (kd = 0)"
            }
        )
    }
}

/// The four roots of `c[0] s⁴ + c[1] s³ + c[2] s² + c[3] s + c[4]`.
fn quartic_roots(c: [f64; 5]) -> [Complex<f64>; 4] {
    let a = [c[1] / c[0], c[2] / c[0], c[3] / c[0], c[4] / c[0]];
    let companion = Matrix4::new(
        -a[0], -a[1], -a[2], -a[3], //
        1.0, 0.0, 0.0, 0.0, //
        0.0, 1.0, 0.0, 0.0, //
        0.0, 0.0, 1.0, 0.0,
    );
    let e = companion.complex_eigenvalues();
    let mut r: [Complex<f64>; 4] = e.into();
    r.sort_by(|x, y| y.re.total_cmp(&x.re).then(x.im.total_cmp(&y.im)));
    r
}

/// The six reflected inertias `M_a + K_a eig(Jᵀ M J)` at home, ascending, kg·m.
pub fn reflected_inertias(m: &Machine) -> Result<[f64; 6]> {
    let d = Drive::of(m, "design_pid")?;
    let js = joint_space_dynamics(m, m.home(), &Vector6::zeros())?;
    let mu: Matrix6 = Matrix6::identity() * d.m_a + js.mj * d.k_a;
    let e = SymmetricEigen::new(mu).eigenvalues;
    let mut v: [f64; 6] = e.into();
    v.sort_by(f64::total_cmp);
    Ok(v)
}

/// PID gains that put the dominant closed-loop pair at `bandwidth` rad/s with `damping`,
/// from the drive of `m` linearized at home (see the module doc).
///
/// Errors: `bandwidth` or `damping` not positive and finite; a bandwidth the drive cannot
/// reach with a PID: `2ζω` at or past `R/L + V_a/μ̄`, the sum of the poles the drive fixes.
pub fn design_pid(m: &Machine, bandwidth: f64, damping: f64) -> Result<PidDesign> {
    check_positive("bandwidth", bandwidth)?;
    check_positive("damping", damping)?;
    let d = Drive::of(m, "design_pid")?;
    let plant = StrutPlant {
        inductance: d.inductance,
        resistance: d.resistance,
        v_a: d.v_a,
        k_t: d.k_t,
        emf: d.k_t * d.k_b * d.motor_per_length,
    };
    design_for(&plant, reflected_inertias(m)?, bandwidth, damping)
}

/// The numbers of one strut's linearised drive that the design uses (see the module doc).
#[derive(Debug, Clone, Copy)]
struct StrutPlant {
    inductance: f64,
    resistance: f64,
    v_a: f64,
    k_t: f64,
    /// `K_t K_b n'`.
    emf: f64,
}

/// [`design_pid`] for the plant `d` with the reflected inertias `modes`, ascending.
fn design_for(d: &StrutPlant, modes: [f64; 6], bandwidth: f64, damping: f64) -> Result<PidDesign> {
    // The heaviest mode is the slowest and, with these gains, the least damped: designed for
    // it, it gets the pair asked for and the lighter modes come out well damped (designed
    // for the mean, the heavy modes' pair fell to a damping of 0.2 on the default machine,
    // and the tracking errors doubled).
    let mu = modes[5];
    let (w, z) = (bandwidth, damping);
    let (l, r, emf) = (d.inductance, d.resistance, d.emf);
    let c4 = l * mu;
    let a3 = (l * d.v_a + r * mu) / c4;
    let a2_drive = (r * d.v_a + emf) / c4;
    let b1 = a3 - 2.0 * z * w;
    if !(b1 > 0.0) {
        return Err(HexaError::InvalidArgument {
            argument: "bandwidth",
            message: format!(
                "{w} rad/s with damping {z} is past what a PID can place on this drive: the \
                 closed-loop poles sum to -(R/L + V_a/mu) = {:.4} 1/s whatever the gains, so \
                 2 damping bandwidth must stay below {:.4} (bandwidth < {:.4} rad/s)",
                -a3,
                a3,
                a3 / (2.0 * z)
            ),
        });
    }
    let b0_real = 2.0 * b1 * b1 / 9.0;
    let kd_real = (c4 * (w * w + 2.0 * z * w * b1 + b0_real) - (r * d.v_a + emf)) / d.k_t;
    let (b0, kd, second_pair_real) = if kd_real >= 0.0 {
        (b0_real, kd_real, true)
    } else {
        (a2_drive - w * w - 2.0 * z * w * b1, 0.0, false)
    };
    let kp = c4 * (2.0 * z * w * b0 + w * w * b1) / d.k_t;
    let ki = c4 * w * w * b0 / d.k_t;
    let mut poles = [[Complex::new(0.0, 0.0); 4]; 6];
    for (p, &mu_k) in poles.iter_mut().zip(&modes) {
        *p = quartic_roots([
            l * mu_k,
            l * d.v_a + r * mu_k,
            r * d.v_a + emf + d.k_t * kd,
            d.k_t * kp,
            d.k_t * ki,
        ]);
    }
    Ok(PidDesign {
        kp,
        ki,
        kd,
        bandwidth,
        damping,
        inertia: mu,
        modes,
        poles,
        second_pair_real,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::machine::JointCode;

    #[test]
    fn the_mode_designed_for_has_the_dominant_pair_asked_for() {
        let m = Machine::ingersoll(JointCode::SS);
        let d = design_pid(&m, 60.0, 0.7).unwrap();
        let c4 = {
            let dr = Drive::of(&m, "t").unwrap();
            (dr, dr.inductance * d.inertia)
        };
        let (dr, c4) = c4;
        let emf = dr.k_t * dr.k_b * dr.motor_per_length;
        let r = quartic_roots([
            c4,
            dr.inductance * dr.v_a + dr.resistance * d.inertia,
            dr.resistance * dr.v_a + emf + dr.k_t * d.kd,
            dr.k_t * d.kp,
            dr.k_t * d.ki,
        ]);
        // The pair of the design: ω (−ζ ± i √(1 − ζ²)).
        let want = Complex::new(-0.7 * 60.0, 60.0 * (1.0f64 - 0.49).sqrt());
        assert!(r.iter().any(|p| (p - want).norm() < 1e-6 * 60.0), "{r:?}");
        assert!(d.kp > 0.0 && d.ki > 0.0 && d.kd >= 0.0);
        assert!(d.poles.iter().flatten().all(|p| p.re < 0.0));
    }

    /// The design recomputed from the exact linearisation at home at rest
    /// (`drives::linearize`): in strut coordinates `J⁻¹ ∂q̈/∂i = K_t μ⁻¹` with `μ` the reflected
    /// inertia matrix, `J⁻¹ (∂q̈/∂q̇) J = −V_a μ⁻¹`, and the current rows give `L`, `R`, `K_b n'`.
    #[test]
    fn the_design_recomputed_from_linearize_is_the_same_to_1e_6() {
        use crate::drives::coupled::join;
        use crate::drives::linearize::linearize;
        use crate::dynamics::JointModel;
        use crate::kinematics::inverse::Pose;
        for j in [JointCode::SS, JointCode::US, JointCode::SU] {
            let m = Machine::ingersoll(j);
            let z = Vector6::zeros();
            let lin = linearize(&m, &join(m.home(), &z, &z), &z, JointModel::Frictionless).unwrap();
            let jinv = *Pose::new(&m, m.home()).unwrap().jacobian_inv();
            let jac = jinv.try_inverse().unwrap();
            let block = |r: usize, c: usize| lin.a.fixed_view::<6, 6>(r, c).into_owned();
            let k_t = Drive::of(&m, "t").unwrap().k_t;
            // μ = K_t (J⁻¹ ∂q̈/∂i)⁻¹, symmetrised against rounding.
            let p = jinv * block(6, 12);
            let mu = p.try_inverse().unwrap() * k_t;
            let mu = (mu + mu.transpose()) * 0.5;
            let mut modes: [f64; 6] = SymmetricEigen::new(mu).eigenvalues.into();
            modes.sort_by(f64::total_cmp);
            let v_a_mu = -(jinv * block(6, 6) * jac); // V_a μ⁻¹
            let l = 1.0 / lin.b[(12, 0)];
            let plant = StrutPlant {
                inductance: l,
                resistance: -lin.a[(12, 12)] * l,
                v_a: (v_a_mu * mu).trace() / 6.0,
                k_t,
                emf: -(block(12, 6) * jac)[(0, 0)] * l * k_t,
            };
            let got = design_for(&plant, modes, 60.0, 0.7).unwrap();
            let want = design_pid(&m, 60.0, 0.7).unwrap();
            let close = |a: f64, b: f64| (a - b).abs() <= 1e-6 * b.abs();
            assert!(
                close(got.kp, want.kp) && close(got.ki, want.ki),
                "{got:?} {want:?}"
            );
            assert!(close(got.kd, want.kd) && close(got.inertia, want.inertia));
            assert!(got
                .modes
                .iter()
                .zip(&want.modes)
                .all(|(a, b)| close(*a, *b)));
            let poles = got.poles.iter().flatten().zip(want.poles.iter().flatten());
            assert!(poles
                .into_iter()
                .all(|(a, b)| (a - b).norm() <= 1e-6 * b.norm()));
        }
    }

    #[test]
    fn a_bandwidth_past_the_drive_is_refused() {
        let m = Machine::ingersoll(JointCode::SS);
        let e = design_pid(&m, 1e4, 0.7).unwrap_err();
        assert!(matches!(
            e,
            HexaError::InvalidArgument {
                argument: "bandwidth",
                ..
            }
        ));
        let e = design_pid(&m, 50.0, f64::NAN).unwrap_err();
        assert!(matches!(
            e,
            HexaError::InvalidArgument {
                argument: "damping",
                ..
            }
        ));
    }
}
