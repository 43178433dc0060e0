//! Trajectories with exact analytic `q, q̇, q̈` and jerk `q⃛` at any time: the paths of the
//! section 9.1 study (a circle at fixed orientation), straight lines between poses and
//! dwells, each timed by a rest-to-rest speed profile — trapezoidal (constant acceleration
//! phases; the acceleration jumps at its switch times) or jerk-limited ("double-S": seven
//! segments of constant jerk `±j` or 0; the acceleration is continuous) — the quintic spline
//! through time-stamped poses ([`Trajectory::from_samples`]), and chains of them.
//!
//! Built once (a chain is a `Vec`), then sampled allocation-free. At a switch time the
//! profile's acceleration (trapezoid) or jerk (double-S) jumps; [`Side`] picks the limit.
//! The angles are those of the machine the trajectory is used with.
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

use alloc::sync::Arc;
use alloc::{format, vec, vec::Vec};
#[cfg(not(feature = "std"))]
use num_traits::Float as _;

use crate::error::{check_positive, HexaError, Result};
use crate::math::types::{Pose6, Vector3, Vector6};
use crate::motion::side::Side;

mod spline;
use spline::Spline;

/// The speed profile of a rest-to-rest motion along a path of length `S`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Profile {
    /// Constant acceleration `accel` up to `speed`, cruise, constant deceleration; a triangle
    /// (peak below `speed`) when the path is too short to reach it.
    Trapezoid {
        /// Path speed limit (> 0), path units per s.
        speed: f64,
        /// Acceleration (> 0), path units per s².
        accel: f64,
    },
    /// Seven segments of constant jerk: `+j, 0, −j` to reach `speed`, cruise, `−j, 0, +j` to
    /// stop, with the acceleration limited to `accel`; on a short path the peak speed (and
    /// if need be the peak acceleration) is lowered so that the profile still fits.
    DoubleS {
        /// Path speed limit (> 0).
        speed: f64,
        /// Acceleration limit (> 0).
        accel: f64,
        /// Jerk (> 0), path units per s³.
        jerk: f64,
    },
}

/// Most segments of a profile (double-S: 7).
const MAX_SEGMENTS: usize = 7;

/// A cruise or hold at most this fraction of the profile's duration (4 ulps) is rounding.
const ROUNDING_PHASE: f64 = 8.0 * f64::EPSILON;

/// A profile laid out on a path: segments of constant jerk, each starting at `t[k]` with
/// path position `s[k]`, speed `v[k]` and acceleration `a[k]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Timing {
    n: usize,
    t: [f64; MAX_SEGMENTS + 1],
    s: [f64; MAX_SEGMENTS],
    v: [f64; MAX_SEGMENTS],
    a: [f64; MAX_SEGMENTS],
    j: [f64; MAX_SEGMENTS],
}

impl Timing {
    /// Lays `profile` out on a path of length `length` (≥ 0) from rest to rest.
    pub fn new(profile: &Profile, length: f64) -> Result<Self> {
        if !(length >= 0.0 && length.is_finite()) {
            return Err(HexaError::InvalidArgument {
                argument: "length",
                message: format!("must be finite and >= 0, got {length}"),
            });
        }
        // (duration, acceleration or jerk) of each segment; accelerations are set for the
        // trapezoid, jerks for the double-S.
        let mut segs = [(0.0, 0.0, 0.0); MAX_SEGMENTS]; // (duration, accel at start, jerk)
        let n;
        match *profile {
            Profile::Trapezoid { speed, accel } => {
                check_positive("speed", speed)?;
                check_positive("accel", accel)?;
                let v = speed.min((length * accel).sqrt());
                let ta = v / accel;
                let tc = if v > 0.0 { (length - v * ta) / v } else { 0.0 };
                segs[0] = (ta, accel, 0.0);
                segs[1] = (tc.max(0.0), 0.0, 0.0);
                segs[2] = (ta, -accel, 0.0);
                n = 3;
            }
            Profile::DoubleS { speed, accel, jerk } => {
                check_positive("speed", speed)?;
                check_positive("accel", accel)?;
                check_positive("jerk", jerk)?;
                // Peak acceleration and speed: the largest that fit the limits and the path.
                let (mut ap, mut v) = (accel, speed);
                if v * jerk < ap * ap {
                    // Speed reached before the acceleration limit: triangular acceleration.
                    ap = (v * jerk).sqrt();
                }
                // Accelerating to v takes v/ap + ap/j and covers v times half of that.
                let dist = |v: f64, ap: f64| v * (v / ap + ap / jerk);
                if dist(v, ap) > length {
                    // Lower v: with ap = accel, v²/a + v a/j = S; if that v is below a²/j
                    // the acceleration peak drops too, S = 2 j t_j³ with v = j t_j².
                    ap = accel;
                    let b = ap / jerk;
                    v = 0.5 * ap * (-b + (b * b + 4.0 * length / ap).sqrt());
                    if v * jerk < ap * ap {
                        let tj = (length / (2.0 * jerk)).cbrt();
                        v = jerk * tj * tj;
                        ap = jerk * tj;
                    }
                }
                let tj = ap / jerk;
                let ta = if ap > 0.0 { v / ap + tj } else { 0.0 };
                let tc = if v > 0.0 {
                    (length - dist(v, ap)) / v
                } else {
                    0.0
                };
                let hold = (ta - 2.0 * tj).max(0.0);
                segs = [
                    (tj, 0.0, jerk),
                    (hold, 0.0, 0.0),
                    (tj, 0.0, -jerk),
                    (tc.max(0.0), 0.0, 0.0),
                    (tj, 0.0, -jerk),
                    (hold, 0.0, 0.0),
                    (tj, 0.0, jerk),
                ];
                n = 7;
            }
        }
        // A cruise or a constant-acceleration hold of rounding length (the triangular
        // trapezoid's cruise comes out as `(S − v t_a)/v`, a few ulps either side of 0) is
        // no phase: dropped, so that the switch times are strictly increasing and as many
        // as the profile's real phases. Dropping it moves the end by `v d`, rounding too. A
        // jerk or acceleration phase is kept however short: it changes the speed.
        let total: f64 = segs.iter().take(n).map(|seg| seg.0).sum();
        let rounding = ROUNDING_PHASE * total;
        let phases = segs
            .iter()
            .take(n)
            .filter(|&&(d, acc, jerk)| !(acc == 0.0 && jerk == 0.0 && d <= rounding));
        let mut kept = [(0.0, 0.0, 0.0); MAX_SEGMENTS];
        let mut n = 0;
        for (slot, &phase) in kept.iter_mut().zip(phases) {
            *slot = phase;
            n += 1;
        }
        // Integrate segment by segment: piecewise-constant jerk.
        let mut out = Timing {
            n,
            t: [0.0; MAX_SEGMENTS + 1],
            s: [0.0; MAX_SEGMENTS],
            v: [0.0; MAX_SEGMENTS],
            a: [0.0; MAX_SEGMENTS],
            j: [0.0; MAX_SEGMENTS],
        };
        let (mut t, mut s, mut v, mut a) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
        // (The last segment ends at rest at `length`, to rounding: see the tests.)
        let trapezoid = matches!(profile, Profile::Trapezoid { .. });
        let starts = out.t.iter_mut().zip(out.s.iter_mut());
        let states = out.v.iter_mut().zip(out.a.iter_mut()).zip(out.j.iter_mut());
        for (&(d, acc, jerk), ((tk, sk), ((vk, ak), jk))) in
            kept.iter().take(n).zip(starts.zip(states))
        {
            if trapezoid {
                a = acc;
            }
            (*tk, *sk, *vk, *ak, *jk) = (t, s, v, a, jerk);
            s += v * d + a * d * d / 2.0 + jerk * d * d * d / 6.0;
            v += a * d + jerk * d * d / 2.0;
            a += jerk * d;
            t += d;
        }
        // n ≤ MAX_SEGMENTS, and t has MAX_SEGMENTS + 1 entries.
        if let Some(end) = out.t.get_mut(n) {
            *end = t;
        }
        Ok(out)
    }

    /// The end time, `t[n]` (n ≤ MAX_SEGMENTS; NaN would show a wrong n).
    fn end(&self) -> f64 {
        self.t.get(self.n).copied().unwrap_or(f64::NAN)
    }

    /// Segment `k`: its start time, and `(s, ṡ, s̈, s⃛)` there.
    fn segment(&self, k: usize) -> Option<(f64, [f64; 4])> {
        let state = [
            *self.s.get(k)?,
            *self.v.get(k)?,
            *self.a.get(k)?,
            *self.j.get(k)?,
        ];
        Some((*self.t.get(k)?, state))
    }

    /// Duration, s.
    pub fn duration(&self) -> f64 {
        self.end() - self.t[0]
    }

    /// The same timing starting at `start` instead of 0: every segment time is shifted, so
    /// that its switch times and the times it is sampled at are the same floats.
    fn shifted(&self, start: f64) -> Self {
        let mut out = *self;
        for t in out.t.iter_mut() {
            *t += start;
        }
        out
    }

    /// The segment boundaries strictly between 0 and the end (where the acceleration or the
    /// jerk jumps), strictly increasing: a cruise or hold of rounding length is no segment
    /// (see [`Timing::new`]), and a jerk phase shorter than an ulp of its time adds no
    /// repeat.
    pub fn switch_times(&self) -> impl Iterator<Item = f64> + '_ {
        let (start, end) = (self.t[0], self.end());
        // Ascending, so a zero-length segment shows up as a repeat of the previous time.
        (self.t.iter().copied().take(self.n).skip(1))
            .filter(move |&t| t > start && t < end)
            .scan(f64::NEG_INFINITY, |last, t| {
                let new = t > *last;
                *last = t;
                Some((new, t))
            })
            .filter(|&(new, _)| new)
            .map(|(_, t)| t)
    }

    /// `(s, ṡ, s̈, s⃛)` at `t`, clamped to rest at the ends; at a segment boundary `side`
    /// picks the segment before or after it.
    pub fn eval(&self, t: f64, side: Side) -> [f64; 4] {
        let (start, end) = (self.t[0], self.end());
        let moving = end > start;
        if t <= start && !(t == start && side == Side::After && moving) {
            return [0.0; 4];
        }
        if t >= end && !(t == end && side == Side::Before && moving) {
            // At rest at the end: the path position of the end of the last segment (0
            // without one: then nothing moved).
            let Some((tk, [s, v, a, j])) = self.n.checked_sub(1).and_then(|k| self.segment(k))
            else {
                return [0.0; 4];
            };
            let d = end - tk;
            return [
                s + v * d + a * d * d / 2.0 + j * d * d * d / 6.0,
                0.0,
                0.0,
                0.0,
            ];
        }
        // The segment holding t (from after: the last with start <= t; from before: the last
        // with start < t), skipping zero-length segments.
        let mut k = 0;
        for (i, w) in self.t.windows(2).take(self.n).enumerate() {
            if let &[start, next] = w {
                let inside = match side {
                    Side::After => start <= t,
                    Side::Before => start < t,
                };
                if inside && next > start {
                    k = i;
                }
            }
        }
        // Here start < t < end or at an end from inside, so n ≥ 1 and k < n.
        let Some((tk, [s, v, a, j])) = self.segment(k) else {
            return [f64::NAN; 4];
        };
        let d = t - tk;
        [
            s + v * d + a * d * d / 2.0 + j * d * d * d / 6.0,
            v + a * d + j * d * d / 2.0,
            a + j * d,
            j,
        ]
    }
}

/// A pose, its rates, accelerations and jerks at one time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// `q`.
    pub q: Pose6,
    /// `q̇`.
    pub qd: Vector6,
    /// `q̈`.
    pub qdd: Vector6,
    /// `q⃛`.
    pub qddd: Vector6,
}

impl Sample {
    /// NaN everywhere: what a lookup that cannot fail gives if it ever did, so that the first
    /// finiteness check downstream names it instead of a panic.
    pub(crate) fn undefined() -> Sample {
        let nan = Vector6::repeat(f64::NAN);
        Sample {
            q: nan,
            qd: nan,
            qdd: nan,
            qddd: nan,
        }
    }
}

/// The geometric path of one piece.
#[derive(Debug, Clone, PartialEq)]
enum Path {
    /// `x(s) = c + r (cos(s/r) e1 + sin(s/r) e2)`, angles fixed.
    Circle {
        center: Vector3,
        radius: f64,
        e1: Vector3,
        e2: Vector3,
        angles: Vector3,
    },
    /// `q(s) = q0 + (q1 − q0) s / S`.
    Line { q0: Pose6, q1: Pose6, length: f64 },
    /// Rest at `q`.
    Dwell { q: Pose6 },
    /// The spline through samples, timed by them (no [`Timing`]); shared by the chains
    /// built from it.
    Samples(Arc<Spline>),
}

/// One timed piece of a trajectory.
#[derive(Debug, Clone, PartialEq)]
struct Piece {
    path: Path,
    timing: Option<Timing>,
    start: f64,
    duration: f64,
}

impl Piece {
    /// When the piece ends: its timing's last time (the float the timing compares with), or
    /// the end of a dwell.
    fn end(&self) -> f64 {
        match &self.timing {
            Some(t) => t.end(),
            None => self.start + self.duration,
        }
    }

    fn sample(&self, t: f64, side: Side) -> Sample {
        // The timing is in absolute times (see `Trajectory::then`).
        let [s, sd, sdd, sddd] = match &self.timing {
            Some(timing) => timing.eval(t, side),
            None => [0.0; 4],
        };
        let rest = |q: Pose6| Sample {
            q,
            qd: Vector6::zeros(),
            qdd: Vector6::zeros(),
            qddd: Vector6::zeros(),
        };
        match self.path {
            Path::Samples(ref spline) => {
                // At rest before and after; at its ends the jerk jumps (side picks).
                let end = self.end();
                if t < self.start || (t == self.start && side == Side::Before) {
                    rest(spline.first())
                } else if t > end || (t == end && side == Side::After) {
                    rest(spline.last())
                } else {
                    spline.eval(t - self.start, side)
                }
            }
            Path::Circle {
                center,
                radius,
                e1,
                e2,
                angles,
            } => {
                let (sn, cs) = (s / radius).sin_cos();
                let x = center + (e1 * cs + e2 * sn) * radius;
                let d1 = e2 * cs - e1 * sn; // dx/ds
                let d2 = -(e1 * cs + e2 * sn) / radius; // d²x/ds²
                let d3 = (e1 * sn - e2 * cs) / (radius * radius); // d³x/ds³
                let v = d1 * sd;
                let a = d2 * (sd * sd) + d1 * sdd;
                let j = d3 * (sd * sd * sd) + d2 * (3.0 * sd * sdd) + d1 * sddd;
                let six = |p: Vector3, e: Vector3| Vector6::new(p.x, p.y, p.z, e.x, e.y, e.z);
                Sample {
                    q: six(x, angles),
                    qd: six(v, Vector3::zeros()),
                    qdd: six(a, Vector3::zeros()),
                    qddd: six(j, Vector3::zeros()),
                }
            }
            Path::Line { q0, q1, length } => {
                let dir = if length > 0.0 {
                    (q1 - q0) / length
                } else {
                    Vector6::zeros()
                };
                Sample {
                    q: if length > 0.0 { q0 + dir * s } else { q0 },
                    qd: dir * sd,
                    qdd: dir * sdd,
                    qddd: dir * sddd,
                }
            }
            Path::Dwell { q } => rest(q),
        }
    }
}

/// A trajectory: one or more pieces, back to back, each from rest to rest.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    pieces: Vec<Piece>,
    switches: Vec<f64>,
}

fn finite3(argument: &'static str, v: &Vector3) -> Result<()> {
    crate::error::check_finite(argument, v)
}

impl Trajectory {
    fn single(path: Path, timing: Option<Timing>, duration: f64) -> Self {
        let switches = timing
            .as_ref()
            .map(|t| t.switch_times().collect())
            .unwrap_or_default();
        Trajectory {
            pieces: vec![Piece {
                path,
                timing,
                start: 0.0,
                duration,
            }],
            switches,
        }
    }

    /// One full turn of the circle `c + r (cos(s/r) e1 + sin(s/r) e2)`, from rest at
    /// `c + r e1`, at fixed orientation `angles`. `e1`, `e2` must be orthonormal (to 1e-9).
    pub fn circle(
        center: Vector3,
        radius: f64,
        e1: Vector3,
        e2: Vector3,
        angles: Vector3,
        profile: Profile,
    ) -> Result<Self> {
        finite3("center", &center)?;
        finite3("e1", &e1)?;
        finite3("e2", &e2)?;
        finite3("orientation", &angles)?;
        check_positive("radius", radius)?;
        let ortho = (e1.norm() - 1.0)
            .abs()
            .max((e2.norm() - 1.0).abs())
            .max(e1.dot(&e2).abs());
        if !(ortho <= 1e-9) {
            return Err(HexaError::InvalidArgument {
                argument: "e1",
                message: format!("e1 and e2 must be orthonormal (off by {ortho:e})"),
            });
        }
        let timing = Timing::new(&profile, 2.0 * core::f64::consts::PI * radius)?;
        Ok(Self::single(
            Path::Circle {
                center,
                radius,
                e1,
                e2,
                angles,
            },
            Some(timing),
            timing.duration(),
        ))
    }

    /// A straight line from `q0` to `q1`: the position along the segment, the angles
    /// interpolated linearly. The path parameter is the distance travelled in m; for a pure
    /// rotation (no translation) it is the angle distance `|Δa|` in rad, so `speed` etc. are
    /// then rad/s.
    pub fn line(q0: Pose6, q1: Pose6, profile: Profile) -> Result<Self> {
        crate::error::check_finite("q_start", &q0)?;
        crate::error::check_finite("q_end", &q1)?;
        let dx = (q1 - q0).fixed_rows::<3>(0).norm();
        let length = if dx > 0.0 {
            dx
        } else {
            (q1 - q0).fixed_rows::<3>(3).norm()
        };
        let timing = Timing::new(&profile, length)?;
        Ok(Self::single(
            Path::Line { q0, q1, length },
            Some(timing),
            timing.duration(),
        ))
    }

    /// Rest at `q` for `duration` s (≥ 0).
    pub fn dwell(q: Pose6, duration: f64) -> Result<Self> {
        crate::error::check_finite("q", &q)?;
        if !(duration >= 0.0 && duration.is_finite()) {
            return Err(HexaError::InvalidArgument {
                argument: "duration",
                message: format!("must be finite and >= 0, got {duration}"),
            });
        }
        Ok(Self::single(Path::Dwell { q }, None, duration))
    }

    /// The quintic spline through the poses `q[k]` at the times `t[k]` (s), per coordinate,
    /// starting and ending at rest with zero acceleration (`q̇ = q̈ = 0` at the first and
    /// the last sample): C⁴, so `q`, `q̇`, `q̈` and `q⃛` are continuous and there are no
    /// switch times inside it; it passes through every sample exactly. Time 0 of the
    /// trajectory is `t[0]`. `t` must be finite and strictly increasing (the first offending
    /// index is named), with at least 2 samples and one pose per time. The angles are
    /// splined as given: unwrap them first (a jump of 2π between two samples is a full turn
    /// between them). Linear time and memory in the number of samples.
    pub fn from_samples(t: &[f64], q: &[Pose6]) -> Result<Self> {
        let spline = Spline::new(t, q)?;
        let duration = spline.duration();
        Ok(Self::single(
            Path::Samples(Arc::new(spline)),
            None,
            duration,
        ))
    }

    /// This trajectory followed by `other`. The end of one and the start of the other must be
    /// the same pose (to 1e-9); both are at rest there.
    pub fn then(mut self, other: &Trajectory) -> Result<Self> {
        let end = self.sample(self.duration(), Side::Before).q;
        let start = other.sample(0.0, Side::After).q;
        let gap = (end - start).amax();
        if !(gap <= 1e-9) {
            return Err(HexaError::InvalidArgument {
                argument: "other",
                message: format!("starts {gap:e} away from where this trajectory ends"),
            });
        }
        let offset = self.duration();
        if offset > 0.0 && other.duration() > 0.0 {
            self.switches.push(offset);
        }
        self.switches
            .extend(other.switches.iter().map(|t| t + offset));
        for p in &other.pieces {
            self.pieces.push(Piece {
                start: p.start + offset,
                timing: p.timing.map(|t| t.shifted(offset)),
                ..p.clone()
            });
        }
        Ok(self)
    }

    /// Duration, s.
    pub fn duration(&self) -> f64 {
        self.pieces.last().map(Piece::end).unwrap_or(0.0)
    }

    /// The times strictly inside the trajectory where its acceleration or jerk jumps (the
    /// profiles' segment boundaries and the joints of a chain), ascending.
    pub fn switch_times(&self) -> &[f64] {
        &self.switches
    }

    /// `q, q̇, q̈, q⃛` at `t` (clamped to the ends, at rest there); at a switch time `side`
    /// picks the limit from before or after it.
    pub fn sample(&self, t: f64, side: Side) -> Sample {
        // The piece holding t: the last one starting at or before it (before: strictly).
        let inside = |p: &&Piece| match side {
            Side::After => p.start <= t,
            Side::Before => p.start < t,
        };
        let piece = self
            .pieces
            .iter()
            .rev()
            .find(inside)
            .or(self.pieces.first());
        match piece {
            Some(p) => p.sample(t, side),
            // Every constructor makes at least one piece.
            None => Sample::undefined(),
        }
    }
}

#[cfg(test)]
mod tests;
