//! The circle of the section 9.1 study (docs/model.md, section 9): a full turn of radius
//! 0.40 m at 12 m/min in a plane tilted 30° from the horizontal, the platform at its home
//! orientation, with the paper's trapezoidal profile or a jerk-limited one. Defined here
//! only; the Python package and the studies read it from here.

use crate::error::Result;
use crate::math::types::Vector3;
use crate::model::machine::Machine;
use crate::motion::trajectory::{Profile, Trajectory};
#[cfg(not(feature = "std"))]
use num_traits::Float as _;

/// The section 9.1 profiles: trapezoid at 0.2 m/s and 1.0 m/s²; the jerk-limited one with
/// 20 m/s³ as well (ramps of 0.05 s, speed changes of 0.25 s).
pub const TRAPEZOID_9_1: Profile = Profile::Trapezoid {
    speed: 0.2,
    accel: 1.0,
};
/// See [`TRAPEZOID_9_1`].
pub const DOUBLE_S_9_1: Profile = Profile::DoubleS {
    speed: 0.2,
    accel: 1.0,
    jerk: 20.0,
};

/// The radius of the paper's circle, m.
pub const RADIUS_9_1: f64 = 0.40;

/// The tilt of the circle's plane from the horizontal (not in the paper), degrees.
pub const TILT_DEGREES: f64 = 30.0;

/// Where the section 9.1 circle lies: `c + r (cos(s/r) e1 + sin(s/r) e2)` at the fixed
/// orientation `orientation` (the machine's angles).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TiltedCircle {
    /// Centre, m.
    pub center: Vector3,
    /// Radius, m.
    pub radius: f64,
    /// The unit vector from the centre to the start point.
    pub e1: Vector3,
    /// The unit vector a quarter turn on, normal to `e1`.
    pub e2: Vector3,
    /// The platform's angles along the circle, rad.
    pub orientation: Vector3,
}

impl TiltedCircle {
    /// The paper's circle on the Ingersoll machine: centre `(0, 0.3, 0)` (its home), radius
    /// 0.40 m, in the plane of `e1 = (1, 0, 0)` and `e2 = (0, sin 30°, cos 30°)`, the
    /// platform at the home orientation `(0, −π/2, 0)` (z-x-z).
    pub fn paper() -> Self {
        let tilt = TILT_DEGREES.to_radians();
        TiltedCircle {
            center: Vector3::new(0.0, 0.3, 0.0),
            radius: RADIUS_9_1,
            e1: Vector3::x(),
            e2: Vector3::new(0.0, tilt.sin(), tilt.cos()),
            orientation: Vector3::new(0.0, -core::f64::consts::FRAC_PI_2, 0.0),
        }
    }

    /// The circle placed on `m` as `hexapod study circle --machine` places it: centred at
    /// its home position, at its home orientation, in its horizontal plane (normal to
    /// gravity; +Z up when gravity is zero) tilted 30° about world X (about world Y when
    /// gravity is along X). For the Ingersoll machine it is [`TiltedCircle::paper`] with
    /// radius `radius`.
    pub fn on(m: &Machine, radius: f64) -> Self {
        let g = m.gravity();
        let up = if g.norm() > 0.0 {
            -g / g.norm()
        } else {
            Vector3::z()
        };
        let mut e1 = Vector3::x() - up * Vector3::x().dot(&up);
        if e1.norm() < 1e-6 {
            e1 = Vector3::y() - up * up.y;
        }
        let e1 = e1 / e1.norm();
        let tilt = TILT_DEGREES.to_radians();
        let e2 = up * tilt.sin() + e1.cross(&up) * tilt.cos();
        let [x, y, z, a, b, c]: [f64; 6] = (*m.home()).into();
        TiltedCircle {
            center: Vector3::new(x, y, z),
            radius,
            e1,
            e2,
            orientation: Vector3::new(a, b, c),
        }
    }

    /// The full turn from rest at `c + r e1` with `profile` (errors as
    /// [`Trajectory::circle`]).
    pub fn trajectory(&self, profile: Profile) -> Result<Trajectory> {
        Trajectory::circle(
            self.center,
            self.radius,
            self.e1,
            self.e2,
            self.orientation,
            profile,
        )
    }
}

/// The paper's circle ([`TiltedCircle::paper`]) with `profile`, e.g. [`TRAPEZOID_9_1`].
pub fn tilted_circle(profile: Profile) -> Trajectory {
    TiltedCircle::paper()
        .trajectory(profile)
        .expect("the section 9.1 circle is valid")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::JointCode;

    #[test]
    fn on_the_ingersoll_machine_the_placed_circle_is_the_papers() {
        let m = Machine::ingersoll(JointCode::SS);
        assert_eq!(TiltedCircle::on(&m, RADIUS_9_1), TiltedCircle::paper());
        let c = TiltedCircle::paper();
        assert!((c.e1.dot(&c.e2)).abs() < 1e-15 && (c.e2.norm() - 1.0).abs() < 1e-15);
        // 30° above the horizontal (the X-Z plane, Y up).
        assert!((c.e2.y.asin().to_degrees() - 30.0).abs() < 1e-12);
    }

    #[test]
    fn a_z_up_machine_tilts_its_circle_out_of_its_xy_plane() {
        let m = crate::io::examples::example("desk").unwrap();
        let c = TiltedCircle::on(&m, 0.01);
        let up = -m.gravity().normalize();
        assert!((c.e1.dot(&up)).abs() < 1e-15);
        assert!((c.e2.dot(&up) - 0.5).abs() < 1e-12 && (c.e1.dot(&c.e2)).abs() < 1e-15);
        assert_eq!(
            c.center,
            Vector3::new(m.home()[0], m.home()[1], m.home()[2])
        );
    }
}
