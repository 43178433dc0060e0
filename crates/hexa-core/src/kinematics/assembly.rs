//! The checks of a machine that need its kinematics, run once when a machine is built: its
//! home within the stroke, what is derived from the fields (home, its strut lengths, `J1⁻¹`
//! there) finite and regular, the architecture not singular, and home's assembly mode, which
//! forward kinematics judges its answers against. The field rules come first
//! (`model::rules`).
// Only the machine file (`io`, which needs std) builds a machine from its fields, so without
// std the checks of a new machine have no caller; `Machine::ingersoll` is built checked.
#![cfg_attr(not(feature = "std"), allow(dead_code))]

use crate::error::{HexaError, Result};
use crate::math::rotation::EulerSequence;
use crate::math::types::{Matrix3, Pose6, Vector3, N_STRUTS};
use crate::model::machine::{
    Actuator, Friction, HomeMode, JointCode, Machine, MassProperties, StrutLanes, StrutPart,
    INGERSOLL_BASE_POINTS, INGERSOLL_HOME, INGERSOLL_PLATFORM_POINTS,
};
use crate::model::rules::{
    check_duplicate_struts, check_fields, field_err, num, EIGEN_ITERATIONS, MIN_POINT_SEPARATION,
};
use alloc::{borrow::ToOwned, format, string::String, string::ToString};

/// Validates every field of `m`, then that a given home is reachable: every strut within the
/// stroke.
pub(crate) fn validate(m: &Machine) -> Result<()> {
    check_fields(m)?;
    if m.home_given {
        check_home_reach(m)?;
    }
    Ok(())
}

fn check_home_reach(m: &Machine) -> Result<()> {
    let l = crate::kinematics::inverse::lengths(m, &m.home)
        .map_err(|e| field_err("home", e.to_string()))?;
    m.check_stroke(&l)
        .map_err(|e| field_err("home", format!("not reachable: {e}")))
}

/// Validates `m` and completes it: the derived home (when the file gives none), the checks
/// of what is derived from the fields (home, its strut lengths and the conditioning of
/// `J1⁻¹` there must be finite: a stroke of 1e20 m loads otherwise, with home 5e19 m away
/// and J1⁻¹ singular in double precision), the architecture, and home's assembly mode.
pub(crate) fn finish(mut m: Machine) -> Result<Machine> {
    validate(&m)?;
    if !m.home_given {
        m.home = m.derived_home();
    }
    check_derived(&m)?;
    check_duplicate_struts(&m)?;
    check_architecture(&m)?;
    check_home_regular(&m)?;
    m.home_mode = home_mode(&m)?;
    Ok(m)
}

/// The field a derived quantity is charged to: `home` when the file gives it, otherwise the
/// stroke, whose mid-point places the derived home.
fn derived_field(m: &Machine) -> &'static str {
    if m.home_given {
        "home"
    } else {
        "struts.length_max"
    }
}

/// Home's assembly mode (forward kinematics' `AssemblyMode`), for [`Machine`]'s
/// constructors: the base joints' best-fit plane
/// (the normal is the eigenvector of their scatter's smallest eigenvalue), turned to face
/// the platform at home, and the sign of `det J1⁻¹` there.
pub(crate) fn home_mode(m: &Machine) -> Result<HomeMode> {
    let mean = |p: &[Vector3; 6]| p.iter().sum::<Vector3>() / 6.0;
    let base_centroid = mean(&m.base_points);
    let platform_centroid = mean(&m.platform_points);
    let scatter = m
        .base_points
        .iter()
        .map(|b| (b - base_centroid) * (b - base_centroid).transpose())
        .sum::<Matrix3>();
    let eig = nalgebra::SymmetricEigen::try_new(scatter, f64::EPSILON, EIGEN_ITERATIONS)
        .ok_or_else(|| {
            field_err(
                "base.points",
                format!("the plane of the base joints did not converge in {EIGEN_ITERATIONS} iterations"),
            )
        })?;
    let k = eig.eigenvalues.imin();
    let mut normal: Vector3 = eig.eigenvectors.column(k).into_owned();
    let x = Vector3::new(m.home[0], m.home[1], m.home[2]);
    let rot = m
        .orientation
        .rotation(&Vector3::new(m.home[3], m.home[4], m.home[5]));
    let offset = (x + rot * platform_centroid - base_centroid).dot(&normal);
    let size = m
        .base_points
        .iter()
        .map(|b| (b - base_centroid).norm())
        .fold(m.length_max, f64::max);
    if offset.abs() <= 1e-9 * size {
        normal = Vector3::zeros();
    } else if offset < 0.0 {
        normal = -normal;
    }
    let (_, j1inv) = crate::kinematics::inverse::lengths_and_j1inv_at(m, &x, &rot)?;
    Ok(HomeMode {
        base_normal: normal,
        base_centroid,
        platform_centroid,
        det_sign: crate::math::linalg::sign(crate::math::linalg::determinant6(&j1inv)),
    })
}

/// How the checks of what is derived name it: the field charged, the stroke, and home as
/// given or derived, for the messages.
struct Derived {
    field: &'static str,
    stroke: String,
    what: &'static str,
    given: &'static str,
    home: String,
}

impl Derived {
    fn of(m: &Machine) -> Self {
        let (what, given) = if m.home_given {
            ("home", "")
        } else {
            (
                "the home derived from it",
                " (mean strut length at mid-stroke)",
            )
        };
        Derived {
            field: derived_field(m),
            stroke: format!(
                "the stroke [{}, {}] m",
                num(m.length_min),
                num(m.length_max)
            ),
            what,
            given,
            home: show(&m.home),
        }
    }

    fn err(&self, problem: &str) -> HexaError {
        let Derived {
            stroke,
            what,
            given,
            home,
            ..
        } = self;
        field_err(
            self.field,
            format!(
                "{problem} at {what} {home}{given} with {stroke}: are the lengths in metres? \
                 (see the key `units`)"
            ),
        )
    }
}

/// Home and its strut lengths must be finite.
fn check_derived(m: &Machine) -> Result<()> {
    let d = Derived::of(m);
    if let Some(k) = m.home.iter().position(|x| !x.is_finite()) {
        return Err(d.err(&format!("not finite ([{k}] = {})", m.home[k])));
    }
    let l = crate::kinematics::inverse::Pose::new(m, &m.home)
        .map(|p| p.l)
        .map_err(|e| d.err(&e.to_string()))?;
    if let Some(k) = l.iter().position(|x| !x.is_finite()) {
        return Err(d.err(&format!("strut {k}'s length is not finite ({})", l[k])));
    }
    Ok(())
}

/// `J1⁻¹` must be regular at home, where forward kinematics starts (after the architecture
/// check, which says why when it is singular everywhere).
fn check_home_regular(m: &Machine) -> Result<()> {
    let d = Derived::of(m);
    let j1inv = crate::kinematics::inverse::Pose::new(m, &m.home)
        .map(|p| p.j1inv)
        .map_err(|e| d.err(&e.to_string()))?;
    let sv = crate::math::linalg::singular_values6(&j1inv, "singular values of J1^-1")
        .map_err(|e| d.err(&e.to_string()))?;
    let (lo, hi) = (sv.min(), sv.max());
    if !(lo > 0.0 && hi.is_finite() && (hi / lo).is_finite()) {
        return Err(d.err(&format!(
            "J1^-1 is singular (cond(J1^-1) = {:e}), so no pose can be held there and forward \
             kinematics, which starts from home, cannot start,",
            hi / lo
        )));
    }
    Ok(())
}

fn show(q: &Pose6) -> String {
    format!(
        "[{:.6e}, {:.6e}, {:.6e}, {:.6}, {:.6}, {:.6}]",
        q[0], q[1], q[2], q[3], q[4], q[5]
    )
}

/// Below this ratio of the smallest to the largest singular value of `J1⁻¹` at every trial
/// pose, a design is refused as architecturally singular.
pub const ARCHITECTURE_RCOND_MIN: f64 = 1e-10;

/// Refuses an architecturally singular design: one whose `J1⁻¹` is singular at every pose
/// (for example base and platform hexagons that are similar and aligned), which no
/// controller could move or hold. `J1⁻¹` is tried at home and at six poses about it (turned
/// by 0.1 to 0.3 rad about all three axes at once, moved by a tenth of the base's size),
/// and at the same
/// seven with the platform a base's size above the base's centre; a design that is singular
/// only on a set of poses (every other one) is regular at nearly all of them.
fn check_architecture(m: &Machine) -> Result<()> {
    let centre = m.base_points.iter().sum::<Vector3>() / N_STRUTS as f64;
    let size = m
        .base_points
        .iter()
        .map(|b| (b - centre).norm())
        .fold(0.0, f64::max);
    // About home, and about a pose a base's size above the base's centre (so that a home
    // made absurd by an extreme stroke cannot hide a regular design).
    let up = if m.gravity.norm() > 0.0 {
        -m.gravity.normalize()
    } else {
        Vector3::z()
    };
    let above = centre + up * size.max(MIN_POINT_SEPARATION);
    let mut best: f64 = 0.0;
    for k in 0..14 {
        let mut q = m.home;
        if k >= 7 {
            q.fixed_rows_mut::<3>(0).copy_from(&above);
        }
        let k = k % 7;
        if k > 0 {
            // Turns about all three axes at once (a design can be singular under every turn
            // about one axis and regular under a turn about two).
            const TURNS: [[f64; 3]; 6] = [
                [0.3, 0.2, -0.25],
                [-0.2, 0.3, 0.15],
                [0.25, -0.3, 0.2],
                [-0.3, -0.15, -0.3],
                [0.15, 0.25, 0.3],
                [-0.25, -0.2, 0.1],
            ];
            for axis in 0..3 {
                q[3 + axis] += TURNS[k - 1][axis];
                q[axis] += 0.1 * size * TURNS[k - 1][(axis + 1) % 3];
            }
        }
        let Ok(pose) = crate::kinematics::inverse::Pose::new(m, &q) else {
            continue; // a zero-length strut at this trial pose: try the next
        };
        let Ok(sv) = crate::math::linalg::singular_values6(&pose.j1inv, "singular values of J1^-1")
        else {
            continue;
        };
        let rcond = sv.min() / sv.max();
        if rcond.is_finite() {
            best = best.max(rcond);
        }
        if best >= ARCHITECTURE_RCOND_MIN {
            return Ok(());
        }
    }
    Err(field_err(
        "platform.points",
        format!(
            "architecturally singular design: J1^-1 is singular at every pose tried (at best \
             1/cond = {best:e} < {ARCHITECTURE_RCOND_MIN:e}), so no pose can be held or \
             controlled; e.g. base and platform hexagons similar and aligned (check \
             platform.points against base.points)"
        ),
    ))
}

// The constructors of `Machine` that need the checks above.
impl Machine {
    /// The default machine `ingersoll` (docs/machine-file.md): the paper's geometry (Tables I, II) with
    /// representative mass, actuator and friction parameters that are *not* in the paper.
    /// `joints` applies to all six struts; the U-joint axes are the tangents of the base
    /// circle (`US`, in W) or of the platform circle (`SU`, in P).
    pub fn ingersoll(joints: JointCode) -> Self {
        let platform_points = INGERSOLL_PLATFORM_POINTS.map(Vector3::from);
        let base_points = INGERSOLL_BASE_POINTS.map(Vector3::from);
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
            orientation: EulerSequence::ZXZ,
            gravity: Vector3::new(0.0, -9.81, 0.0),
            home: INGERSOLL_HOME,
            home_given: true,
            lanes: StrutLanes::new(&platform_points, &base_points),
            platform_points,
            base_points,
            joints: [joints; N_STRUTS],
            u_axes,
            length_min: 2.5,
            length_max: 4.2,
            mass: Some(MassProperties {
                platform_mass: 300.0,
                platform_com: Vector3::new(0.0, 0.0, -0.10),
                platform_inertia: Matrix3::from_diagonal(&Vector3::new(20.0, 20.0, 10.0)),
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
            }),
            actuator: Some(Actuator {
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
                voltage_max: None,
                current_max: None,
            }),
            friction: Some(Friction::new(0.1, 0.025)),
            limits: None,
            units: None,
            home_mode: HomeMode::default(),
        };
        // Valid by construction (a test checks that `finish` leaves it unchanged): only its
        // home's assembly mode is left to set, which cannot fail at its regular home.
        let mut m = m;
        m.home_mode = home_mode(&m).unwrap_or_default();
        m
    }

    /// Validates every field; the error names the machine-file field and the bad value.
    pub fn validate(&self) -> Result<()> {
        validate(self)
    }
}
