//! The constant description of a machine: geometry, joint types, mass properties, actuator
//! and friction parameters. Built once (validated), then shared read-only by every call, as
//! Pinocchio's `Model`. Per-state quantities live in [`crate::kinematics::Pose`] and friends.

use serde::{Deserialize, Serialize};

use crate::error::{HexaError, Result};
use crate::types::{Matrix3, PerStrut3, Vector3, N_STRUTS};

/// Joint pair of one strut, *base end, platform end*.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum JointCode {
    /// Universal joint at the base (fixed axis `u_i` in W), spherical at the platform (eqs. 37–46).
    US,
    /// Spherical at the base, universal at the platform (fixed axis `ᴾu_i` in P) (eqs. 47–48).
    SU,
    /// Spherical at both ends; the strut is taken not to spin about its axis (eqs. 49–50).
    SS,
}

impl JointCode {
    /// The two-letter code, as in the machine file.
    pub fn as_str(self) -> &'static str {
        match self {
            JointCode::US => "US",
            JointCode::SU => "SU",
            JointCode::SS => "SS",
        }
    }

    /// Parses `"US"`, `"SU"` or `"SS"`.
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "US" => Some(JointCode::US),
            "SU" => Some(JointCode::SU),
            "SS" => Some(JointCode::SS),
            _ => None,
        }
    }

    /// Whether the strut has a universal joint at either end.
    pub fn has_universal(self) -> bool {
        !matches!(self, JointCode::SS)
    }
}

/// One of the two rigid parts of a strut (both identical across the six struts).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StrutPart {
    /// Mass, kg (≥ 0; 0 models a massless part).
    pub mass: f64,
    /// Distance along the strut from its reference joint to the part's centre of mass, m:
    /// from `a_i` for part 1 (`l1`), from `b_i` for part 2 (`l2`).
    pub com_distance: f64,
    /// Moment of inertia about the strut axis through the COM, kg·m².
    pub inertia_axial: f64,
    /// Moment of inertia about any axis normal to the strut through the COM, kg·m².
    pub inertia_normal: f64,
}

/// Ballscrew and DC-motor drive of one strut (eqs. 82–85, 94–96), identical for all six.
/// Also the `[actuator]` table of the machine file, key for key.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Actuator {
    /// Ballscrew lead `p`, m/rev.
    pub screw_pitch: f64,
    /// Gear ratio `n` (motor turns per screw turn).
    pub gear_ratio: f64,
    /// Screw inertia `J_s`, kg·m².
    pub screw_inertia: f64,
    /// Motor inertia `J_m`, kg·m².
    pub motor_inertia: f64,
    /// Screw viscous damping `b_s`, N·m·s/rad.
    pub screw_damping: f64,
    /// Motor viscous damping `b_m`, N·m·s/rad.
    pub motor_damping: f64,
    /// Torque constant `K_t`, N·m/A.
    pub torque_constant: f64,
    /// Back-emf constant `K_b`, V·s/rad.
    pub back_emf_constant: f64,
    /// Armature resistance `R`, Ω.
    pub resistance: f64,
    /// Armature inductance `L`, H.
    pub inductance: f64,
}

/// Coulomb friction in the spherical joints (section 10). Also the `[friction]` table of the
/// machine file.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Friction {
    /// Coulomb coefficient `μ` (≥ 0).
    pub coefficient: f64,
    /// Ball radius `r`, m.
    pub ball_radius: f64,
}

/// A validated Stewart-platform machine. Construct it with [`Machine::ingersoll`] or from a
/// machine file ([`crate::machine_file`]); every constructor validates, so every method may
/// assume a physically meaningful machine.
#[derive(Debug, Clone, PartialEq)]
pub struct Machine {
    pub(crate) name: String,
    pub(crate) gravity: Vector3,
    pub(crate) platform_points: PerStrut3,
    pub(crate) base_points: PerStrut3,
    pub(crate) platform_mass: f64,
    pub(crate) platform_com: Vector3,
    pub(crate) platform_inertia: Matrix3,
    pub(crate) joints: [JointCode; N_STRUTS],
    pub(crate) u_axes: PerStrut3,
    pub(crate) length_min: f64,
    pub(crate) length_max: f64,
    pub(crate) part1: StrutPart,
    pub(crate) part2: StrutPart,
    pub(crate) actuator: Actuator,
    pub(crate) friction: Friction,
}

/// The Ingersoll platform attachment points `ᴾa_i`, m (Table I).
pub const INGERSOLL_PLATFORM_POINTS: [[f64; 3]; 6] = [
    [0.225, 0.0, -0.228],
    [0.1125, 0.1949, -0.228],
    [-0.1125, 0.1949, -0.228],
    [-0.225, 0.0, -0.228],
    [-0.1125, -0.1949, -0.228],
    [0.1125, -0.1949, -0.228],
];

/// The Ingersoll base attachment points `b_i` in W, m (Table II).
pub const INGERSOLL_BASE_POINTS: [[f64; 3]; 6] = [
    [1.7580, 2.8, -1.015],
    [1.6021, 3.07, -0.925],
    [-1.7580, 2.8, -1.015],
    [-1.6021, 3.07, -0.925],
    [0.0, 2.8, 2.03],
    [0.0, 3.07, 1.85],
];

fn v3(a: [f64; 3]) -> Vector3 {
    Vector3::new(a[0], a[1], a[2])
}

impl Machine {
    /// The default machine `ingersoll` (SPEC §2): the paper's geometry (Tables I, II) with
    /// representative mass, actuator and friction parameters that are *not* in the paper.
    /// `joints` applies to all six struts; the U-joint axes are the tangents of the base
    /// circle (`US`, in W) or of the platform circle (`SU`, in P).
    pub fn ingersoll(joints: JointCode) -> Self {
        let platform_points = INGERSOLL_PLATFORM_POINTS.map(v3);
        let base_points = INGERSOLL_BASE_POINTS.map(v3);
        let u_axes = core::array::from_fn(|i| match joints {
            JointCode::US => {
                let b = base_points[i];
                Vector3::new(b.z, 0.0, -b.x).normalize()
            }
            JointCode::SU => {
                let a = platform_points[i];
                Vector3::new(-a.y, a.x, 0.0).normalize()
            }
            JointCode::SS => Vector3::zeros(),
        });
        let m = Machine {
            name: "ingersoll".to_owned(),
            gravity: Vector3::new(0.0, -9.81, 0.0),
            platform_points,
            base_points,
            platform_mass: 300.0,
            platform_com: Vector3::new(0.0, 0.0, -0.10),
            platform_inertia: Matrix3::from_diagonal(&Vector3::new(20.0, 20.0, 10.0)),
            joints: [joints; N_STRUTS],
            u_axes,
            length_min: 2.5,
            length_max: 4.2,
            part1: StrutPart {
                mass: 15.0,
                com_distance: 0.8,
                inertia_axial: 0.01,
                inertia_normal: 1.5,
            },
            part2: StrutPart {
                mass: 40.0,
                com_distance: 0.7,
                inertia_axial: 0.05,
                inertia_normal: 5.0,
            },
            actuator: Actuator {
                screw_pitch: 0.010,
                gear_ratio: 1.0,
                screw_inertia: 1.0e-3,
                motor_inertia: 5.0e-4,
                screw_damping: 1.0e-3,
                motor_damping: 5.0e-4,
                torque_constant: 0.5,
                back_emf_constant: 0.5,
                resistance: 1.0,
                inductance: 5.0e-3,
            },
            friction: Friction {
                coefficient: 0.1,
                ball_radius: 0.025,
            },
        };
        debug_assert!(m.validate().is_ok());
        m
    }

    /// The machine's name.
    pub fn name(&self) -> &str {
        &self.name
    }
    /// Gravity vector in W, m/s² (default `(0, -9.81, 0)`).
    pub fn gravity(&self) -> &Vector3 {
        &self.gravity
    }
    /// Platform attachment points `ᴾa_i` in P, m.
    pub fn platform_points(&self) -> &PerStrut3 {
        &self.platform_points
    }
    /// Base attachment points `b_i` in W, m.
    pub fn base_points(&self) -> &PerStrut3 {
        &self.base_points
    }
    /// Platform mass `m_p`, kg.
    pub fn platform_mass(&self) -> f64 {
        self.platform_mass
    }
    /// Platform centre of mass `ᴾr̄` in P, m.
    pub fn platform_com(&self) -> &Vector3 {
        &self.platform_com
    }
    /// Platform inertia about its COM, in P, kg·m².
    pub fn platform_inertia(&self) -> &Matrix3 {
        &self.platform_inertia
    }
    /// Joint code of each strut.
    pub fn joints(&self) -> &[JointCode; N_STRUTS] {
        &self.joints
    }
    /// U-joint fixed axes (unit): in W for `US` struts, in P for `SU` struts, zero for `SS`.
    pub fn u_axes(&self) -> &PerStrut3 {
        &self.u_axes
    }
    /// Stroke limits `(min, max)`, m.
    pub fn stroke(&self) -> (f64, f64) {
        (self.length_min, self.length_max)
    }
    /// Strut part 1 (moving: nut, output shaft, inner tube).
    pub fn part1(&self) -> &StrutPart {
        &self.part1
    }
    /// Strut part 2 (stationary: motor, outer tube, screw).
    pub fn part2(&self) -> &StrutPart {
        &self.part2
    }
    /// Actuator parameters.
    pub fn actuator(&self) -> &Actuator {
        &self.actuator
    }
    /// Friction parameters.
    pub fn friction(&self) -> &Friction {
        &self.friction
    }

    /// Checks that `l` lies within the stroke limits.
    pub fn check_stroke(&self, l: &crate::types::Lengths) -> Result<()> {
        for (strut, &length) in l.iter().enumerate() {
            if !(length >= self.length_min && length <= self.length_max) {
                return Err(HexaError::StrutOutOfRange {
                    strut,
                    length,
                    min: self.length_min,
                    max: self.length_max,
                });
            }
        }
        Ok(())
    }

    /// A default starting pose for forward kinematics when the caller has none: platform
    /// horizontal (`phi = psi = 0`, `theta = -pi/2`, its z axis along W +Y), the centroid of
    /// its attachment points on the vertical through the centroid of the base points, at the
    /// height where the mean strut length is mid-stroke. Of the two such heights it takes the
    /// one below the base when the base centroid is above the world origin (`Y > 0`, a hanging
    /// platform such as the Ingersoll machine's) and above it otherwise. For the Ingersoll
    /// machine this is within a few cm of the home pose `(0, 0.3, 0, 0, -pi/2, 0)`.
    pub fn neutral_pose(&self) -> crate::types::Pose6 {
        let theta = -core::f64::consts::FRAC_PI_2;
        let rot = crate::rotation::rotation(0.0, theta, 0.0);
        let mean = |p: &PerStrut3| p.iter().fold(Vector3::zeros(), |acc, v| acc + v) / 6.0;
        let (cb, cp) = (mean(&self.base_points), rot * mean(&self.platform_points));
        let target = 0.5 * (self.length_min + self.length_max);
        let below = cb.y > 0.0;
        // Mean strut length at vertical offset d of the platform centroid from the base
        // centroid; it grows monotonically with |d|, so bisect on |d| in [0, 2 length_max].
        let pose_at = |d: f64| {
            let c = Vector3::new(cb.x, cb.y + if below { -d } else { d }, cb.z) - cp;
            crate::types::Pose6::new(c.x, c.y, c.z, 0.0, theta, 0.0)
        };
        let mean_len = |d: f64| {
            let q = pose_at(d);
            let x = Vector3::new(q[0], q[1], q[2]);
            (0..6)
                .map(|i| (x + rot * self.platform_points[i] - self.base_points[i]).norm())
                .sum::<f64>()
                / 6.0
        };
        let (mut lo, mut hi) = (0.0, 2.0 * self.length_max);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if mean_len(mid) < target {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        pose_at(0.5 * (lo + hi))
    }

    /// Validates every field; the error names the machine-file field and the bad value.
    pub fn validate(&self) -> Result<()> {
        crate::machine_file::validate(self)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn neutral_pose_of_ingersoll_is_near_home() {
        let q = Machine::ingersoll(JointCode::SS).neutral_pose();
        let home = crate::types::Pose6::new(0.0, 0.3, 0.0, 0.0, -core::f64::consts::FRAC_PI_2, 0.0);
        assert!((q - home).amax() < 0.1, "{q}");
    }
}
