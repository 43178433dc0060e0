//! The constant description of a machine: geometry, joint types, mass properties, actuator
//! and friction parameters. Built once (validated), then shared read-only by every call, as
//! Pinocchio's `Model`. Per-state quantities live in `kinematics` (its `Pose`, `Rates`, `Accels`).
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

use alloc::string::String;
use serde::{Deserialize, Serialize};

use crate::error::{HexaError, Result};
use crate::math::rotation::EulerSequence;
use crate::math::types::{Lengths, Matrix3, PerStrut3, Pose6, Vector3, N_STRUTS};
use wide::f64x2;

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
    /// The amplifier's voltage limit, V (optional; none: unlimited): the applied voltage is
    /// clamped to `±voltage_max` (`drives::amplifier`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub voltage_max: Option<f64>,
    /// The amplifier's current limit, A (optional; none: unlimited): the voltage is limited
    /// so that the current approaches `±current_max` and stays there (`drives::amplifier`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub current_max: Option<f64>,
}

/// Coulomb friction in the spherical joints (section 10). Also the `[friction]` table of the
/// machine file; the last three keys are optional.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Friction {
    /// Coulomb coefficient `μ` (≥ 0).
    pub coefficient: f64,
    /// Ball radius `r`, m.
    pub ball_radius: f64,
    /// Slip speed, rad/s, below which the Coulomb torque is faded out to zero at zero slip
    /// (`x (2 − x)` of `x = |ω_r| / slip_band`), so that it is continuous there. Default 1e-3.
    #[serde(default = "Friction::default_slip_band")]
    pub slip_band: f64,
    /// Relative tolerance of the fixed-point iteration on the joint reactions (eqs. 107–111):
    /// the largest change of a reaction, over the largest reaction. Default 1e-10.
    #[serde(default = "Friction::default_tolerance")]
    pub tolerance: f64,
    /// Iteration cap of that fixed point (1 to 1000). Default 50.
    #[serde(default = "Friction::default_max_iterations")]
    pub max_iterations: u32,
}

impl Friction {
    /// Default of [`Friction::slip_band`], rad/s.
    pub const SLIP_BAND: f64 = 1e-3;
    /// Default of [`Friction::tolerance`].
    pub const TOLERANCE: f64 = 1e-10;
    /// Default of [`Friction::max_iterations`].
    pub const MAX_ITERATIONS: u32 = 50;
    /// The largest accepted [`Friction::max_iterations`].
    pub const MAX_ITERATIONS_LIMIT: u32 = 1000;

    /// The table with `μ` and `r` and the defaults for the rest.
    pub fn new(coefficient: f64, ball_radius: f64) -> Self {
        Friction {
            coefficient,
            ball_radius,
            slip_band: Self::SLIP_BAND,
            tolerance: Self::TOLERANCE,
            max_iterations: Self::MAX_ITERATIONS,
        }
    }
    fn default_slip_band() -> f64 {
        Self::SLIP_BAND
    }
    fn default_tolerance() -> f64 {
        Self::TOLERANCE
    }
    fn default_max_iterations() -> u32 {
        Self::MAX_ITERATIONS
    }
}

/// Joint limits of the workspace (the optional `[limits]` table of the machine file). Each
/// is optional; the stroke limits are the struts' own. Joint angles are measured from the
/// machine's home pose, where every joint is at its centre.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Limits {
    /// Largest angle, rad, between a strut and its spherical joint's axis (the strut's
    /// direction at home, fixed in the base or the platform): the ball's cone.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub spherical_cone: Option<f64>,
    /// Ranges `[[lo, hi], [lo, hi]]`, rad, of the base U joints (`US` struts): the turn
    /// about the fixed axis `u_i` and the tilt about the second axis, from home.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub u_base: Option<[[f64; 2]; 2]>,
    /// The same for the platform U joints (`SU` struts), the axis `ᴾu_i` fixed in P.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub u_platform: Option<[[f64; 2]; 2]>,
    /// Largest condition number of `J1⁻¹` accepted in the workspace (default
    /// `kinematics::singularity::COND_J1INV_MAX`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cond_j1inv_max: Option<f64>,
}

/// The unit of the lengths of a machine file (its optional `units` key): SI inside, the
/// file's unit on the way in and out, so that a file written in mm reads and writes in mm.
/// Every key whose SI unit is the metre is in this unit — positions, distances, the stroke,
/// the ball radius — and so is the screw lead (length per revolution); every other key
/// (gravity in m/s², masses, inertias in kg·m², the drive's constants) stays SI.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum LengthUnit {
    /// Metres (the default).
    #[serde(rename = "m")]
    Metre,
    /// Millimetres.
    #[serde(rename = "mm")]
    Millimetre,
    /// Inches (25.4 mm exactly).
    #[serde(rename = "in")]
    Inch,
}

impl LengthUnit {
    /// The unit's symbol in the machine file: `"m"`, `"mm"` or `"in"`.
    pub fn as_str(self) -> &'static str {
        match self {
            LengthUnit::Metre => "m",
            LengthUnit::Millimetre => "mm",
            LengthUnit::Inch => "in",
        }
    }

    /// Parses `"m"`, `"mm"` or `"in"`.
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "m" => Some(LengthUnit::Metre),
            "mm" => Some(LengthUnit::Millimetre),
            "in" => Some(LengthUnit::Inch),
            _ => None,
        }
    }

    /// Metres per unit.
    pub fn metres(self) -> f64 {
        match self {
            LengthUnit::Metre => 1.0,
            LengthUnit::Millimetre => 1e-3,
            LengthUnit::Inch => 0.0254,
        }
    }

    /// `x` of this unit in metres, correctly rounded where one rounding can do it: mm by
    /// one division by 1000, inches as `x·254` (exact for the few digits a drawing gives)
    /// divided by 10⁴.
    pub fn to_si(self, x: f64) -> f64 {
        match self {
            LengthUnit::Metre => x,
            LengthUnit::Millimetre => x / 1000.0,
            LengthUnit::Inch => x * 254.0 / 10_000.0,
        }
    }

    /// `y` m in this unit: of the doubles next to `y / metres()`, the one that reads back
    /// as `y` exactly (`to_si`), preferring the shortest decimal, so that a file written in
    /// mm is read back bit for bit and a value the file gave is written as it was given.
    pub fn from_si(self, y: f64) -> f64 {
        let x0 = match self {
            LengthUnit::Metre => return y,
            LengthUnit::Millimetre => y * 1000.0,
            LengthUnit::Inch => y * 10_000.0 / 254.0,
        };
        // x0 itself unless a neighbour reads back too and is strictly shorter (so that 0 is
        // never written as -0).
        let mut best = x0;
        let mut best_len = if self.to_si(x0) == y {
            shortest_len(x0)
        } else {
            usize::MAX
        };
        let mut x = prev_float(prev_float(x0));
        for _ in 0..5 {
            if x != x0 && self.to_si(x) == y {
                let len = shortest_len(x);
                if len < best_len {
                    (best, best_len) = (x, len);
                }
            }
            x = next_float(x);
        }
        best
    }
}

/// Decimal digits of the shortest representation of `x` that reads back as `x`, counted
/// without allocating.
fn shortest_len(x: f64) -> usize {
    struct Count(usize);
    impl core::fmt::Write for Count {
        fn write_str(&mut self, s: &str) -> core::fmt::Result {
            self.0 += s.len();
            Ok(())
        }
    }
    let mut c = Count(0);
    let _ = core::fmt::write(&mut c, format_args!("{x:e}"));
    c.0
}

fn next_float(x: f64) -> f64 {
    if !x.is_finite() {
        return x;
    }
    if x == 0.0 {
        return f64::from_bits(1);
    }
    let b = x.to_bits();
    f64::from_bits(if x > 0.0 { b + 1 } else { b - 1 })
}

fn prev_float(x: f64) -> f64 {
    -next_float(-x)
}

/// The inertial description of a machine: the platform's and the struts' mass properties
/// (section 7). All of it or none of it is in a machine file; the dynamics need it, the
/// kinematics do not.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MassProperties {
    /// Platform mass `m_p`, kg (> 0).
    pub platform_mass: f64,
    /// Platform centre of mass `ᴾr̄` in P, m.
    pub platform_com: Vector3,
    /// Platform inertia about its COM, in P, kg·m².
    pub platform_inertia: Matrix3,
    /// Strut part 1 (moving: nut, output shaft, inner tube).
    pub part1: StrutPart,
    /// Strut part 2 (stationary: motor, outer tube, screw).
    pub part2: StrutPart,
}

pub use crate::error::MASS_TABLES;

/// The attachment points by coordinate, two struts to an SSE2 register (`[pair][x, y, z]`,
/// the lanes struts `2·pair` and `2·pair + 1`), so that the servo-loop `ik` loads each
/// coordinate of two struts at once instead of gathering it from two points.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct StrutLanes {
    pub(crate) platform: [[f64x2; 3]; 3],
    pub(crate) base: [[f64x2; 3]; 3],
}

impl StrutLanes {
    pub(crate) fn new(platform: &PerStrut3, base: &PerStrut3) -> Self {
        let lanes = |v: &PerStrut3| {
            core::array::from_fn(|pair| {
                core::array::from_fn(|k| {
                    let e = |j: usize| v.get(2 * pair + j).map_or(f64::NAN, |p| p[k]);
                    f64x2::new([e(0), e(1)])
                })
            })
        };
        StrutLanes {
            platform: lanes(platform),
            base: lanes(base),
        }
    }
}

/// A validated Stewart-platform machine. Construct it with [`Machine::ingersoll`] or from a
/// machine file (`io::machine_file`); every constructor validates, so every method may
/// assume a physically meaningful machine.
#[derive(Debug, Clone, PartialEq)]
pub struct Machine {
    pub(crate) name: String,
    pub(crate) orientation: EulerSequence,
    pub(crate) gravity: Vector3,
    pub(crate) home: Pose6,
    /// Whether `home` was given (and so is written back) rather than derived.
    pub(crate) home_given: bool,
    pub(crate) platform_points: PerStrut3,
    pub(crate) base_points: PerStrut3,
    /// The points again, by coordinate, for `ik`: set with them, by [`Machine::set_points`]
    /// or a constructor.
    pub(crate) lanes: StrutLanes,
    pub(crate) joints: [JointCode; N_STRUTS],
    pub(crate) u_axes: PerStrut3,
    pub(crate) length_min: f64,
    pub(crate) length_max: f64,
    pub(crate) mass: Option<MassProperties>,
    pub(crate) actuator: Option<Actuator>,
    pub(crate) friction: Option<Friction>,
    pub(crate) limits: Option<Limits>,
    /// The machine file's `units`, kept so that the machine is written back in it.
    pub(crate) units: Option<LengthUnit>,
    /// The assembly mode of home, against which forward kinematics judges its answers:
    /// the unit normal of the base's plane on the side of the platform at home, and the
    /// sign of `det J1⁻¹` there (forward kinematics' `AssemblyMode`). Set by every constructor.
    pub(crate) home_mode: HomeMode,
}

/// The assembly mode of a machine's home pose (computed once, when the machine is built).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct HomeMode {
    /// Unit normal of the base joints' best-fit plane, pointing to the platform's side at
    /// home (zero when home's platform lies in that plane: the side is then not judged).
    pub(crate) base_normal: Vector3,
    /// The base joints' centroid in W, m.
    pub(crate) base_centroid: Vector3,
    /// The platform joints' centroid in P, m.
    pub(crate) platform_centroid: Vector3,
    /// The sign of `det J1⁻¹` at home (±1).
    pub(crate) det_sign: f64,
}

/// The Ingersoll machine's home pose `(0, 0.3, 0, 0, −π/2, 0)` (docs/machine-file.md): the platform
/// horizontal, its z axis up along W +Y, 0.3 m above the world origin.
pub const INGERSOLL_HOME: Pose6 =
    Pose6::new(0.0, 0.3, 0.0, 0.0, -core::f64::consts::FRAC_PI_2, 0.0);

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

impl Machine {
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
    /// Sets the attachment points and what is derived from them alone (not home, nor its
    /// assembly mode), for tests that move them.
    #[cfg(test)]
    pub(crate) fn set_points(&mut self, platform: PerStrut3, base: PerStrut3) {
        self.lanes = StrutLanes::new(&platform, &base);
        (self.platform_points, self.base_points) = (platform, base);
    }
    /// The Euler-angle convention of `q[3..6]` (default z-x-z, the paper's).
    pub fn orientation(&self) -> EulerSequence {
        self.orientation
    }
    /// The home pose: the machine file's `home`, or the derived one (see
    /// [`Machine::derived_home`]). Forward kinematics starts from it when given no guess.
    pub fn home(&self) -> &Pose6 {
        &self.home
    }
    /// Whether the home pose was given in the machine file (rather than derived).
    pub fn home_given(&self) -> bool {
        self.home_given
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
    /// The mass properties, when the machine has them.
    pub fn mass_properties(&self) -> Option<&MassProperties> {
        self.mass.as_ref()
    }
    /// Actuator parameters, when the machine has an `[actuator]` table.
    pub fn actuator(&self) -> Option<&Actuator> {
        self.actuator.as_ref()
    }
    /// Joint limits, when the machine has a `[limits]` table.
    pub fn limits(&self) -> Option<&Limits> {
        self.limits.as_ref()
    }
    /// The unit of the machine file's lengths (`units`), when the file gave one; the machine
    /// itself is SI.
    pub fn units(&self) -> Option<LengthUnit> {
        self.units
    }
    /// Friction parameters, when the machine has a `[friction]` table.
    pub fn friction(&self) -> Option<&Friction> {
        self.friction.as_ref()
    }

    /// The mass properties, or [`HexaError::MissingTable`] naming `method`, which needs them.
    pub fn require_mass(&self, method: &'static str) -> Result<&MassProperties> {
        self.mass.as_ref().ok_or(HexaError::MissingTable {
            table: MASS_TABLES,
            method,
        })
    }

    /// The `[actuator]` table, or [`HexaError::MissingTable`] naming `method`.
    pub fn require_actuator(&self, method: &'static str) -> Result<&Actuator> {
        self.actuator.as_ref().ok_or(HexaError::MissingTable {
            table: "[actuator]",
            method,
        })
    }

    /// The `[friction]` table, or [`HexaError::MissingTable`] naming `method`.
    pub fn require_friction(&self, method: &'static str) -> Result<&Friction> {
        self.friction.as_ref().ok_or(HexaError::MissingTable {
            table: "[friction]",
            method,
        })
    }

    /// Checks that `l` lies within the stroke limits.
    pub fn check_stroke(&self, l: &Lengths) -> Result<()> {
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

    /// The home pose a machine file without `home` gets. The platform's z axis points
    /// against gravity (`up = −g/|g|`; +Z of W when g = 0), turned from P's axes by the
    /// smallest rotation that does so; its point centroid lies on the line through the base
    /// centroid along `up`, at the distance where the mean strut length is mid-stroke. Of the
    /// two such places it takes the one below the base when the base centroid lies above the
    /// world origin (`base centroid · up > 0`, a hanging platform such as the Ingersoll
    /// machine's) and above it otherwise. The angles are those of that rotation in the
    /// machine's convention nearest to zero (for the Ingersoll machine in z-x-z:
    /// `(0, −π/2, 0)`, within a few cm of its home).
    pub fn derived_home(&self) -> Pose6 {
        // Scaled first, so that neither 1e200 nor 1e-200 m/s² overflows or underflows.
        let g = self.gravity / self.gravity.amax();
        let up = if self.gravity.amax() > 0.0 {
            -g.normalize()
        } else {
            Vector3::z()
        };
        // The smallest rotation taking e_z to up (a half turn about X when up = −e_z).
        let rot = nalgebra::Rotation3::rotation_between(&Vector3::z(), &up)
            .unwrap_or_else(|| {
                nalgebra::Rotation3::from_axis_angle(&Vector3::x_axis(), core::f64::consts::PI)
            })
            .into_inner();
        let mean = |p: &PerStrut3| p.iter().fold(Vector3::zeros(), |acc, v| acc + v) / 6.0;
        let (cb, cp) = (mean(&self.base_points), rot * mean(&self.platform_points));
        // Halves first: no overflow for a stroke near f64::MAX.
        let target = 0.5 * self.length_min + 0.5 * self.length_max;
        // Above the world origin beyond rounding (a base plane through the origin, as most
        // Z-up machine files have it, stands the platform on the base).
        let scale = self
            .base_points
            .iter()
            .map(|b| b.amax())
            .fold(self.length_max, f64::max);
        let sign = if cb.dot(&up) > 1e-9 * scale {
            -1.0
        } else {
            1.0
        };
        // The platform's origin when its point centroid is d along ±up from the base centroid.
        let origin = |d: f64| cb + up * (sign * d) - cp;
        // The mean strut length grows monotonically with d: bisect on [0, 2 length_max].
        let mean_len = |d: f64| {
            let x = origin(d);
            (self.platform_points.iter().zip(&self.base_points))
                .map(|(&p, &b)| (x + rot * p - b).norm())
                .sum::<f64>()
                / 6.0
        };
        let (mut lo, mut hi) = (0.0, (2.0 * self.length_max).min(f64::MAX));
        for _ in 0..80 {
            let mid = 0.5 * (lo + hi);
            if mean_len(mid) < target {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let x = origin(0.5 * (lo + hi));
        let a = self.orientation.angles(&rot, &Vector3::zeros());
        Pose6::new(x.x, x.y, x.z, a.x, a.y, a.z)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every constructor sets the points' lanes from the points (`ik` reads only the lanes).
    #[test]
    fn every_constructor_sets_the_lanes_of_its_points() {
        let mut machines: Vec<Machine> = [JointCode::SS, JointCode::US, JointCode::SU]
            .into_iter()
            .map(Machine::ingersoll)
            .collect();
        for name in crate::io::examples::EXAMPLES {
            let m = crate::io::examples::example(name).unwrap();
            machines.push(m.with_friction(Friction::new(0.2, 0.01)).unwrap());
            machines.push(m);
        }
        let desk = crate::io::examples::example("desk").unwrap();
        let file = crate::io::machine_file::MachineFile::from_machine_si(&desk);
        machines.push(file.to_machine_si().unwrap());
        for m in &machines {
            let want = StrutLanes::new(&m.platform_points, &m.base_points);
            assert_eq!(m.lanes, want, "{}", m.name);
            assert_ne!(m.lanes, StrutLanes::new(&m.base_points, &m.platform_points));
        }
    }

    #[test]
    fn the_built_in_machine_is_what_validation_makes_of_it() {
        for j in [JointCode::SS, JointCode::US, JointCode::SU] {
            let m = Machine::ingersoll(j);
            assert_eq!(
                crate::kinematics::assembly::finish(m.clone()),
                Ok(m.clone())
            );
            assert!(m.home_mode.det_sign != 0.0 && m.home_mode.base_normal.norm() > 0.5);
        }
    }

    #[test]
    fn derived_home_of_ingersoll_is_near_its_home() {
        let mut m = Machine::ingersoll(JointCode::SS);
        let q = m.derived_home();
        assert!((q - INGERSOLL_HOME).amax() < 0.1, "{q}");
        for g in [1e200, 1e-200] {
            m.gravity = Vector3::new(0.0, -g, 0.0);
            assert_eq!(m.derived_home(), q, "gravity {g}");
        }
        // Exactly horizontal, the z-x-z angles of the paper's home.
        assert!((q.fixed_rows::<3>(3) - INGERSOLL_HOME.fixed_rows::<3>(3)).amax() < 1e-15);
    }

    #[test]
    fn derived_home_against_gravity_along_plus_z_is_turned_over() {
        let mut m = Machine::ingersoll(JointCode::SS);
        let base = m.base_points.map(|b| Vector3::new(b.x, -b.z, 0.0));
        m.set_points(m.platform_points, base);
        // Gravity up (+Z): the platform hangs below the base, its z axis along −Z.
        m.gravity = Vector3::new(0.0, 0.0, 9.81);
        m.orientation = EulerSequence::parse("xyz").unwrap();
        let q = m.derived_home();
        let rot = crate::kinematics::inverse::rotation_at(&m, &q).unwrap();
        assert!(
            (rot.column(2) - Vector3::new(0.0, 0.0, -1.0)).amax() < 1e-15,
            "{rot}"
        );
        // The smallest turn is a half turn about one horizontal axis: a proper rotation.
        assert!((rot.determinant() - 1.0).abs() < 1e-15);
        assert!(q[2] < -1.0, "{q}");
        let l = crate::kinematics::inverse::lengths(&m, &q).unwrap();
        assert!((l.mean() - 3.35).abs() < 1e-9, "{l}");
    }

    #[test]
    fn derived_home_of_a_z_up_machine_stands_above_the_base() {
        let mut m = Machine::ingersoll(JointCode::SS);
        // The Ingersoll points turned to Z up, base at z = 0.
        let base = m.base_points.map(|b| Vector3::new(b.x, -b.z, 0.0));
        m.set_points(m.platform_points, base);
        m.gravity = Vector3::new(0.0, 0.0, -9.81);
        m.orientation = EulerSequence::parse("xyz").unwrap();
        let q = m.derived_home();
        assert!(q.fixed_rows::<3>(3).amax() < 1e-15, "{q}");
        assert!(q[2] > 1.0, "{q}");
        let l = crate::kinematics::inverse::lengths(&m, &q).unwrap();
        assert!((l.mean() - 3.35).abs() < 1e-9, "{l}");
    }
}
