//! The workspace: whether a pose is reachable, and by how much, limit by limit — the stroke,
//! the spherical joints' cones and the U joints' ranges of the machine's `[limits]` table,
//! the conditioning of `J1⁻¹` and the angle convention's singular set.
//!
//! Joint angles are measured from home, where every joint is taken to be at the centre of
//! its range: a spherical joint's angle is the angle between the strut and its direction at
//! home (fixed in the base for a base joint, in the platform for a platform joint); a U
//! joint's two angles are the strut's turn about the fixed axis `u_i` and its tilt out of
//! the plane normal to `u_i`, both from home. Every margin is in the limit's own unit
//! (m, rad, or the ratio of condition numbers) and negative outside the limit.

use crate::error::{check_finite, check_positive, HexaError, Result};
use crate::kinematics::inverse::Pose;
use crate::kinematics::singularity::{COND_J1INV_MAX, FORMULATION_MARGIN_MIN};
use crate::math::types::{Pose6, Vector3, N_STRUTS};
use crate::model::machine::{JointCode, Machine};
use alloc::{format, string::String, vec::Vec};
#[cfg(not(feature = "std"))]
use num_traits::Float as _;

/// Which limit a pose breaks first (in this order of checking).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Limit {
    /// A strut is outside `[length_min, length_max]`.
    Stroke,
    /// A spherical joint beyond `limits.spherical_cone`.
    SphericalCone,
    /// A U joint outside `limits.u_base` / `limits.u_platform`.
    UJoint,
    /// `J1⁻¹` too ill-conditioned (`limits.cond_j1inv_max`, default 1e8).
    Conditioning,
    /// On (or within 1e-6 of) the angle convention's singular set.
    Formulation,
}

/// The names of a slice's reason codes ([`Slice::reason`]), 0 to 6: inside, each
/// [`Limit`] in order ([`Limit::label`]), and a pose that cannot be evaluated.
pub const REASONS: [&str; 7] = [
    "inside",
    "stroke",
    "spherical cone",
    "U joint",
    "conditioning",
    "formulation",
    "not evaluable",
];

/// The reason code of a pose that cannot be evaluated.
pub const NOT_EVALUABLE: u8 = 6;

impl Limit {
    /// The limit's reason code in a [`Slice`], 1 to 5 (0 is inside).
    pub fn code(self) -> u8 {
        1 + self as u8
    }

    /// The limit's name in words, as figures and messages print it: [`REASONS`] at
    /// [`Limit::code`].
    pub fn label(self) -> &'static str {
        REASONS[self.code() as usize]
    }

    /// The limit's name: `"stroke"`, `"spherical_cone"`, `"u_joint"`, `"conditioning"`,
    /// `"formulation"`.
    pub fn as_str(self) -> &'static str {
        match self {
            Limit::Stroke => "stroke",
            Limit::SphericalCone => "spherical_cone",
            Limit::UJoint => "u_joint",
            Limit::Conditioning => "conditioning",
            Limit::Formulation => "formulation",
        }
    }
}

/// The workspace check of one pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WorkspaceReport {
    /// The first limit broken and its strut (0-based; `None` for the last two), or `None`
    /// inside the workspace.
    pub violation: Option<(Limit, Option<usize>)>,
    /// Strut lengths, m.
    pub lengths: [f64; N_STRUTS],
    /// Smallest distance of a strut length to its stroke limits, m.
    pub stroke_margin: f64,
    /// Angle of each spherical joint from home, rad: `[base, platform]` per strut, NaN where
    /// the joint is a U joint.
    pub cone_angles: [[f64; 2]; N_STRUTS],
    /// `limits.spherical_cone` minus the largest cone angle, rad (∞ without that limit).
    pub cone_margin: f64,
    /// The two angles of each strut's U joint from home, rad (turn about `u_i`, tilt), NaN
    /// for S–S struts.
    pub u_angles: [[f64; 2]; N_STRUTS],
    /// Smallest distance of a U-joint angle to its range's ends, rad (∞ without the limit).
    pub u_margin: f64,
    /// 2-norm condition number of `J1⁻¹`.
    pub cond_j1inv: f64,
    /// `log10(cond_max / cond)`: decades of conditioning left (negative beyond the limit).
    pub cond_margin: f64,
    /// `|det T|` minus [`FORMULATION_MARGIN_MIN`].
    pub formulation_margin: f64,
}

impl WorkspaceReport {
    /// Whether the pose is inside every limit.
    pub fn inside(&self) -> bool {
        self.violation.is_none()
    }
}

fn angle_between(a: &Vector3, b: &Vector3) -> f64 {
    a.cross(b).norm().atan2(a.dot(b))
}

/// The U joint's (turn about `u`, tilt) of the strut direction `n` from its direction `n0`
/// at home, both in the frame that holds `u`.
fn u_angles(u: &Vector3, n: &Vector3, n0: &Vector3) -> [f64; 2] {
    let flat = |x: &Vector3| x - u * x.dot(u);
    let (p, p0) = (flat(n), flat(n0));
    let turn = u.dot(&p0.cross(&p)).atan2(p0.dot(&p));
    let tilt = n.dot(u).clamp(-1.0, 1.0).asin() - n0.dot(u).clamp(-1.0, 1.0).asin();
    [turn, tilt]
}

/// The workspace of a machine, with the home pose its joint angles are measured from
/// computed once: for checking many poses (a slice, a rotation range, a controller's loop).
#[derive(Debug, Clone)]
pub struct Workspace<'m> {
    m: &'m Machine,
    home: Pose,
}

impl<'m> Workspace<'m> {
    /// The workspace of `m`.
    pub fn new(m: &'m Machine) -> Result<Self> {
        Ok(Workspace {
            m,
            home: Pose::new(m, m.home())?,
        })
    }

    /// The workspace check of `q`: [`report`].
    pub fn report(&self, q: &Pose6) -> Result<WorkspaceReport> {
        report_about(self.m, &self.home, q)
    }

    /// Whether `q` is inside: [`in_workspace`].
    pub fn contains(&self, q: &Pose6) -> bool {
        self.report(q).is_ok_and(|r| r.inside())
    }
}

/// A square grid of poses on a plane through `center` along two world axes (`axes`, e.g.
/// `(0, 1)` for X–Y), `±half_width` m about it in `n` points each way, at the fixed angles
/// `angles`: the grid's coordinates and, for every point (row k at `v[k]`), whether it is
/// inside, `cond(J1⁻¹)` (NaN where the pose cannot be evaluated) and its reason code
/// ([`REASONS`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Slice {
    /// The grid's coordinates along the first axis, m.
    pub u: Vec<f64>,
    /// The grid's coordinates along the second axis, m.
    pub v: Vec<f64>,
    /// Row by row, `n × n`.
    pub inside: Vec<bool>,
    /// Row by row, `n × n`.
    pub cond_j1inv: Vec<f64>,
    /// Row by row, `n × n`: 0 inside, [`Limit::code`] outside, [`NOT_EVALUABLE`].
    pub reason: Vec<u8>,
}

/// Most points along each side of a [`slice()`].
pub const SLICE_POINTS_MAX: usize = 2001;

/// Half the base's radius (the largest distance of a base joint from their centroid), m: the
/// default half width of a slice.
pub fn half_base_radius(m: &Machine) -> f64 {
    let b = m.base_points();
    let centre = b.iter().fold(Vector3::zeros(), |s, p| s + p) / b.len() as f64;
    0.5 * b.iter().map(|p| (p - centre).norm()).fold(0.0, f64::max)
}

/// The shape of a [`slice()`]: `axes` two different world axes, `half_width` positive and
/// finite, `n` from 2 to [`SLICE_POINTS_MAX`].
pub fn check_slice(axes: (usize, usize), half_width: f64, n: usize) -> Result<()> {
    let bad =
        |argument: &'static str, message: String| HexaError::InvalidArgument { argument, message };
    let (a, b) = axes;
    if !(a < 3 && b < 3 && a != b) {
        return Err(bad(
            "plane",
            format!("needs two different axes of X, Y, Z, got {axes:?}"),
        ));
    }
    check_positive("half_width", half_width)?;
    if !(2..=SLICE_POINTS_MAX).contains(&n) {
        return Err(bad(
            "n",
            format!("must be 2 to {SLICE_POINTS_MAX}, got {n}"),
        ));
    }
    Ok(())
}

/// The workspace on a plane ([`Slice`]); `observe(fraction done)` is called between bands of
/// rows (about 20 000 points each), and `ControlFlow::Break` stops it there with
/// [`HexaError::Interrupted`]. Errors: `axes` not two different world axes, `half_width` not
/// positive and finite, `n` outside 2 to [`SLICE_POINTS_MAX`], non-finite `center` or
/// `angles`.
pub fn slice(
    m: &Machine,
    axes: (usize, usize),
    half_width: f64,
    n: usize,
    center: &Vector3,
    angles: &Vector3,
    observe: &mut dyn FnMut(f64) -> core::ops::ControlFlow<()>,
) -> Result<Slice> {
    check_slice(axes, half_width, n)?;
    let (a, b) = axes;
    check_finite("center", center)?;
    check_finite("angles", angles)?;
    let ws = Workspace::new(m)?;
    let grid: Vec<f64> = (0..n)
        .map(|k| -half_width + 2.0 * half_width * k as f64 / (n - 1) as f64)
        .collect();
    let mut out = Slice {
        u: grid.iter().map(|g| center[a] + g).collect(),
        v: grid.iter().map(|g| center[b] + g).collect(),
        inside: Vec::with_capacity(n * n),
        cond_j1inv: Vec::with_capacity(n * n),
        reason: Vec::with_capacity(n * n),
    };
    let band = (20_000 / n).max(1);
    for rows in grid.chunks(band) {
        for &v in rows {
            for &u in &grid {
                let mut q = Pose6::new(center.x, center.y, center.z, angles.x, angles.y, angles.z);
                q[a] += u;
                q[b] += v;
                match ws.report(&q) {
                    Ok(r) => {
                        out.inside.push(r.inside());
                        out.cond_j1inv.push(r.cond_j1inv);
                        out.reason.push(r.violation.map_or(0, |(l, _)| l.code()));
                    }
                    Err(_) => {
                        out.inside.push(false);
                        out.cond_j1inv.push(f64::NAN);
                        out.reason.push(NOT_EVALUABLE);
                    }
                }
            }
        }
        if observe(out.inside.len() as f64 / (n * n) as f64).is_break() {
            return Err(HexaError::Interrupted);
        }
    }
    Ok(out)
}

/// The workspace check of the pose `q` (see the module doc). Errors only where the pose
/// itself cannot be evaluated (non-finite `q`, a zero-length strut).
pub fn report(m: &Machine, q: &Pose6) -> Result<WorkspaceReport> {
    Workspace::new(m)?.report(q)
}

fn report_about(m: &Machine, home: &Pose, q: &Pose6) -> Result<WorkspaceReport> {
    let pose = Pose::new(m, q)?;
    let limits = m.limits().copied().unwrap_or_default();
    let (lmin, lmax) = (m.length_min, m.length_max);
    let mut lengths = [0.0; N_STRUTS];
    let mut stroke_margin = f64::INFINITY;
    let mut first_stroke = None;
    for i in 0..N_STRUTS {
        lengths[i] = pose.l[i];
        let margin = (pose.l[i] - lmin).min(lmax - pose.l[i]);
        if margin < 0.0 && first_stroke.is_none() {
            first_stroke = Some(i);
        }
        stroke_margin = stroke_margin.min(margin);
    }
    let (rot, rot0) = (pose.rot, home.rot);
    let mut cone_angles = [[f64::NAN; 2]; N_STRUTS];
    let mut u = [[f64::NAN; 2]; N_STRUTS];
    let (mut cone_margin, mut first_cone) = (f64::INFINITY, None);
    let (mut u_margin, mut first_u) = (f64::INFINITY, None);
    for i in 0..N_STRUTS {
        let (n, n0) = (pose.n[i], home.n[i]);
        let (np, n0p) = (rot.tr_mul(&n), rot0.tr_mul(&n0)); // in P
        let joint = m.joints[i];
        if joint != JointCode::US {
            cone_angles[i][0] = angle_between(&n, &n0);
        }
        if joint != JointCode::SU {
            cone_angles[i][1] = angle_between(&np, &n0p);
        }
        if let Some(cone) = limits.spherical_cone {
            for a in cone_angles[i].iter().filter(|a| !a.is_nan()) {
                cone_margin = cone_margin.min(cone - a);
                if cone < *a && first_cone.is_none() {
                    first_cone = Some(i);
                }
            }
        }
        let (range, angles) = match joint {
            JointCode::SS => (None, None),
            JointCode::US => (limits.u_base, Some(u_angles(&m.u_axes[i], &n, &n0))),
            JointCode::SU => (limits.u_platform, Some(u_angles(&m.u_axes[i], &np, &n0p))),
        };
        if let Some(a) = angles {
            u[i] = a;
            if let Some(r) = range {
                for k in 0..2 {
                    let margin = (a[k] - r[k][0]).min(r[k][1] - a[k]);
                    u_margin = u_margin.min(margin);
                    if margin < 0.0 && first_u.is_none() {
                        first_u = Some(i);
                    }
                }
            }
        }
    }
    let sv = crate::math::linalg::singular_values6(&pose.j1inv, "singular values of J1^-1")?;
    let cond = if sv.min() > 0.0 {
        sv.max() / sv.min()
    } else {
        f64::INFINITY
    };
    let cond_max = limits.cond_j1inv_max.unwrap_or(COND_J1INV_MAX);
    let cond_margin = (cond_max / cond).log10();
    let formulation_margin = pose.formulation_margin() - FORMULATION_MARGIN_MIN;
    let violation = if let Some(i) = first_stroke {
        Some((Limit::Stroke, Some(i)))
    } else if let Some(i) = first_cone {
        Some((Limit::SphericalCone, Some(i)))
    } else if let Some(i) = first_u {
        Some((Limit::UJoint, Some(i)))
    } else if !(cond <= cond_max) {
        Some((Limit::Conditioning, None))
    } else if !(formulation_margin >= 0.0) {
        Some((Limit::Formulation, None))
    } else {
        None
    };
    Ok(WorkspaceReport {
        violation,
        lengths,
        stroke_margin,
        cone_angles,
        cone_margin,
        u_angles: u,
        u_margin,
        cond_j1inv: cond,
        cond_margin,
        formulation_margin,
    })
}

/// Whether `q` is inside the workspace (see [`report`]); a pose that cannot be evaluated
/// is not.
pub fn in_workspace(m: &Machine, q: &Pose6) -> bool {
    Workspace::new(m).is_ok_and(|w| w.contains(q))
}

/// Most steps [`rotation_range`] takes each way.
pub const MAX_RANGE_STEPS: f64 = 1e6;

/// The reachable range of the rotation by an angle about the unit axis `axis` (in W) from
/// the rotation of `q0`, at `q0`'s position: `(lo, hi)`, rad, with `lo ≤ 0 ≤ hi`. Each edge
/// is found by stepping out by `step` up to `max_angle` and bisecting, to 1e-9 rad, the
/// first step that leaves the workspace or crosses a singularity — a sign change of
/// `det J1⁻¹` (a configuration singularity, which a narrow excluded band around it would
/// let a coarse step jump over) or of `det T` (the angle convention's singular set). An
/// edge that nothing stops is `±max_angle` exactly. `None` when `q0` itself is outside the
/// workspace.
pub fn rotation_range(
    m: &Machine,
    q0: &Pose6,
    axis: &Vector3,
    max_angle: f64,
    step: f64,
) -> Result<Option<(f64, f64)>> {
    crate::error::check_finite("q", q0)?;
    if !(step > 0.0 && max_angle > 0.0 && max_angle / step <= MAX_RANGE_STEPS) {
        return Err(crate::error::HexaError::InvalidArgument {
            argument: "step",
            message: format!(
                "step and max_angle must be positive with at most {MAX_RANGE_STEPS:e} steps, \
                 got step {step} and max_angle {max_angle}"
            ),
        });
    }
    let ws = Workspace::new(m)?;
    if !ws.contains(q0) {
        return Ok(None);
    }
    let rot0 = crate::kinematics::inverse::rotation_at(m, q0)?;
    let axis = axis.normalize();
    let reference = q0.fixed_rows::<3>(3).into_owned();
    // (inside, sign of det J1⁻¹, sign of det T) at an angle.
    let state = |angle: f64| -> (bool, f64, f64) {
        let r = nalgebra::Rotation3::from_axis_angle(&nalgebra::Unit::new_unchecked(axis), angle)
            .into_inner()
            * rot0;
        let a = m.orientation.angles(&r, &reference);
        let q = Pose6::new(q0[0], q0[1], q0[2], a.x, a.y, a.z);
        match Pose::new(m, &q) {
            Ok(p) => (
                ws.contains(&q),
                p.j1inv.determinant().signum(),
                p.omega_map.determinant().signum(),
            ),
            Err(_) => (false, 0.0, 0.0),
        }
    };
    let (_, d0, t0) = state(0.0);
    let ok = |s: (bool, f64, f64)| s.0 && s.1 == d0 && s.2 == t0;
    // Both loops are bounded by their ranges: at most `max_angle / step` steps (checked
    // above), and a bisection of at most 200 halvings that also stops when the interval can
    // no longer shrink in floating point (a bisection to 1e-9 rad of an angle of 1e15 rad
    // would never end).
    let steps = (max_angle / step).ceil() as usize;
    let edge = |sign: f64| -> f64 {
        let mut inside = 0.0;
        for k in 1..=steps.max(1) {
            let a = (k as f64 * step).min(max_angle);
            if !ok(state(sign * a)) {
                let (mut lo, mut hi) = (inside, a);
                for _ in 0..200 {
                    let mid = 0.5 * (lo + hi);
                    if hi - lo <= 1e-9 || mid <= lo || mid >= hi {
                        break;
                    }
                    if ok(state(sign * mid)) {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                return sign * lo;
            }
            inside = a;
        }
        sign * max_angle
    };
    Ok(Some((edge(-1.0), edge(1.0))))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::machine_file::MachineFile;
    use crate::model::machine::Limits;

    #[test]
    fn a_slice_is_the_report_of_each_point_and_names_its_reasons_once() {
        let m = limited(JointCode::US);
        let home = *m.home();
        let (c, ang) = (
            home.fixed_rows::<3>(0).into_owned(),
            home.fixed_rows::<3>(3).into_owned(),
        );
        let n = 41;
        let mut seen = Vec::new();
        let s = slice(&m, (0, 2), 1.5, n, &c, &ang, &mut |f| {
            seen.push(f);
            core::ops::ControlFlow::Continue(())
        })
        .unwrap();
        assert_eq!(seen.last(), Some(&1.0));
        let mut codes = std::collections::BTreeSet::new();
        for (k, &v) in s.v.iter().enumerate() {
            for (j, &u) in s.u.iter().enumerate() {
                let q = Pose6::new(u, c.y, v, ang.x, ang.y, ang.z);
                let r = report(&m, &q).unwrap();
                let i = k * n + j;
                assert_eq!(s.inside[i], r.inside());
                assert_eq!(s.reason[i], r.violation.map_or(0, |(l, _)| l.code()));
                codes.insert(s.reason[i]);
            }
        }
        // Inside, the stroke and at least one joint limit occur on this plane.
        assert!(
            codes.contains(&0) && codes.contains(&1) && codes.len() >= 3,
            "{codes:?}"
        );
        assert_eq!(Limit::Stroke.label(), "stroke");
        assert_eq!(Limit::Formulation.code(), 5);
        assert_eq!(REASONS[NOT_EVALUABLE as usize], "not evaluable");
        let stop = slice(&m, (0, 2), 1.5, n, &c, &ang, &mut |_| {
            core::ops::ControlFlow::Break(())
        });
        assert_eq!(stop, Err(HexaError::Interrupted));
        for (axes, hw, k) in [((0, 0), 1.0, 11), ((0, 1), 0.0, 11), ((0, 1), 1.0, 1)] {
            assert!(slice(&m, axes, hw, k, &c, &ang, &mut |_| {
                core::ops::ControlFlow::Continue(())
            })
            .is_err());
        }
    }

    fn limited(j: JointCode) -> Machine {
        let mut f = MachineFile::from_machine(&Machine::ingersoll(j));
        // Each U-joint range only where the machine has such joints (the file refuses it
        // elsewhere).
        let range = Some([[-0.4, 0.4], [-0.3, 0.3]]);
        f.limits = Some(Limits {
            spherical_cone: Some(0.5),
            u_base: if j == JointCode::US { range } else { None },
            u_platform: if j == JointCode::SU { range } else { None },
            cond_j1inv_max: Some(1e3),
        });
        f.to_machine().unwrap()
    }

    #[test]
    fn home_is_inside_with_every_joint_at_its_centre() {
        for j in [JointCode::SS, JointCode::US, JointCode::SU] {
            let m = limited(j);
            let r = report(&m, m.home()).unwrap();
            assert!(r.inside(), "{j:?}: {:?}", r.violation);
            assert!(r
                .cone_angles
                .iter()
                .flatten()
                .all(|a| a.is_nan() || a.abs() < 1e-12));
            assert!(r
                .u_angles
                .iter()
                .flatten()
                .all(|a| a.is_nan() || a.abs() < 1e-12));
            assert!((r.cone_margin - 0.5).abs() < 1e-12, "{}", r.cone_margin);
        }
    }

    #[test]
    fn each_limit_is_reported_with_its_margin() {
        let m = limited(JointCode::SS);
        let h = *m.home();
        let at = |m: &Machine, dq: [f64; 6]| report(m, &(h + Pose6::from(dq))).unwrap();
        // Down by 1 m: struts 2, 4, 6 reach 4.33 m > 4.2 m.
        let r = at(&m, [0.0, -1.0, 0.0, 0.0, 0.0, 0.0]);
        assert_eq!(r.violation, Some((Limit::Stroke, Some(1))));
        let longest = r.lengths.iter().fold(0.0f64, |a, b| a.max(*b));
        assert!((r.stroke_margin - (4.2 - longest)).abs() < 1e-12 && r.stroke_margin < 0.0);
        // Turned by 0.9 rad about the vertical (within the stroke): the platform balls turn
        // by more than the 0.5 rad cone.
        let r = at(&m, [0.0, 0.0, 0.0, 0.0, 0.0, 0.9]);
        assert!(r.stroke_margin > 0.0);
        let worst = r
            .cone_angles
            .iter()
            .flatten()
            .fold(0.0f64, |a, b| a.max(*b));
        assert!(
            worst > 0.5 && (r.cone_margin - (0.5 - worst)).abs() < 1e-12,
            "{worst}"
        );
        assert!(matches!(r.violation, Some((Limit::SphericalCone, Some(_)))));
        // A 0.8 rad turn with a wide cone and U joints limited to ±0.02 rad: the base U
        // joints of a US machine turn by up to 0.053 rad.
        let mut f = MachineFile::from_machine(&limited(JointCode::US));
        let lim = f.limits.as_mut().unwrap();
        lim.spherical_cone = Some(3.0);
        lim.u_base = Some([[-0.02, 0.02], [-0.02, 0.02]]);
        let us = f.to_machine().unwrap();
        let r = at(&us, [0.0, 0.0, 0.0, 0.0, 0.0, 0.8]);
        let worst_u = r
            .u_angles
            .iter()
            .flatten()
            .fold(0.0f64, |a, b| a.max(b.abs()));
        assert!(
            worst_u > 0.05 && (r.u_margin - (0.02 - worst_u)).abs() < 1e-12,
            "{:?}",
            r.u_angles
        );
        assert!(matches!(r.violation, Some((Limit::UJoint, Some(_)))));
        // Without the table the same pose is inside: only the stroke, J1⁻¹ and T limit it.
        let free = Machine::ingersoll(JointCode::US);
        let r = at(&free, [0.0, 0.0, 0.0, 0.0, 0.0, 0.8]);
        assert!(r.inside() && r.cone_margin.is_infinite() && r.u_margin.is_infinite());
        // Conditioning: a limit below the home's condition number (13) puts home outside.
        let mut f = MachineFile::from_machine(&m);
        f.limits.as_mut().unwrap().cond_j1inv_max = Some(5.0);
        let tight = f.to_machine().unwrap();
        let r = report(&tight, tight.home()).unwrap();
        assert_eq!(r.violation, Some((Limit::Conditioning, None)));
        assert!((r.cond_margin - (5.0 / r.cond_j1inv).log10()).abs() < 1e-12);
        // The convention's singular set: theta = 0 for z-x-z.
        let r = report(&free, &Pose6::new(0.0, 0.3, 0.0, 0.0, 0.0, 0.0)).unwrap();
        assert_eq!(r.violation.map(|v| v.0), Some(Limit::Formulation));
    }

    #[test]
    fn rotation_ranges_stop_at_singularities_a_coarse_step_would_jump() {
        // Without joint limits the default machine's small platform turns far within the
        // stroke; what stops it is a configuration singularity (det J1⁻¹ changes sign) or,
        // about X, the z-x-z singular set at a quarter turn.
        let m = Machine::ingersoll(JointCode::SS);
        for axis in [Vector3::x(), Vector3::y(), Vector3::z()] {
            let (lo, hi) = rotation_range(&m, m.home(), &axis, 3.0, 0.05)
                .unwrap()
                .unwrap();
            assert!(
                lo > -2.0 && lo < -1.3 && hi > 1.2 && hi < 1.6,
                "{axis}: {lo} {hi}"
            );
            let state = |angle: f64| {
                let r = nalgebra::Rotation3::from_axis_angle(
                    &nalgebra::Unit::new_normalize(axis),
                    angle,
                )
                .into_inner()
                    * crate::kinematics::inverse::rotation_at(&m, m.home()).unwrap();
                let h = m.home();
                let a = m.orientation.angles(&r, &h.fixed_rows::<3>(3).into_owned());
                let q = Pose6::new(h[0], h[1], h[2], a.x, a.y, a.z);
                let p = Pose::new(&m, &q).unwrap();
                let signs = (
                    p.j1inv.determinant().signum(),
                    p.omega_map.determinant().signum(),
                );
                (in_workspace(&m, &q), signs)
            };
            let start = state(0.0).1;
            for edge in [lo, hi] {
                // Just beyond the edge: outside (the band around the singularity) or across it.
                let (inside, signs) = state(edge + edge.signum() * 1e-6);
                assert!(!inside || signs != start, "{axis}: {edge}");
                let before = state(edge * 0.999);
                assert!(before.0 && before.1 == start, "{axis}: {edge}");
            }
        }
        // Unbounded: exactly max_angle; absurd steps are refused.
        let free = limited(JointCode::SS);
        let (lo, hi) = rotation_range(&free, free.home(), &Vector3::y(), 0.1, 0.03)
            .unwrap()
            .unwrap();
        assert_eq!((lo, hi), (-0.1, 0.1));
        assert!(rotation_range(&m, m.home(), &Vector3::x(), 1e300, 1e-3).is_err());
        // Huge angles in few steps end (the bisection to 1e-9 rad of 1e10 rad never did:
        // the interval cannot shrink below the spacing of doubles there).
        let (lo, hi) = rotation_range(&m, m.home(), &Vector3::z(), 1e15, 1e10)
            .unwrap()
            .unwrap();
        assert!(
            lo < 0.0 && hi > 0.0 && lo >= -1e15 && hi <= 1e15,
            "{lo} {hi}"
        );
    }

    #[test]
    fn rotation_ranges_bracket_zero_and_end_on_a_limit() {
        let m = limited(JointCode::SS);
        let (lo, hi) = rotation_range(&m, m.home(), &Vector3::y(), 3.0, 0.05)
            .unwrap()
            .unwrap();
        assert!(lo < 0.0 && hi > 0.0, "{lo} {hi}");
        for edge in [lo, hi] {
            let just_out = edge * (1.0 + 1e-6) + edge.signum() * 1e-7;
            let r = nalgebra::Rotation3::from_axis_angle(&Vector3::y_axis(), just_out).into_inner()
                * crate::kinematics::inverse::rotation_at(&m, m.home()).unwrap();
            let a = m
                .orientation
                .angles(&r, &m.home().fixed_rows::<3>(3).into_owned());
            let h = m.home();
            assert!(!in_workspace(
                &m,
                &Pose6::new(h[0], h[1], h[2], a.x, a.y, a.z)
            ));
        }
    }
}
