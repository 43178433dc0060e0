//! The spline through samples against what defines it: it interpolates, it starts and ends
//! at rest with zero acceleration, it is C⁴ (so it reproduces the one quintic that meets
//! those end conditions, whatever the knots), and its derivatives against central
//! differences. scipy's `make_interp_spline(k=5)` checks it again from Python
//! (tests/test_trajectory.py).

use super::super::{Sample, Trajectory};
use crate::error::HexaError;
use crate::math::types::{Pose6, Vector6};
use crate::motion::side::Side;
use proptest::prelude::*;

/// The minimum-jerk quintic from `a` at 0 to `b` at `big_t`: `(q, q̇, q̈, q⃛)`.
fn min_jerk(a: &Pose6, b: &Pose6, big_t: f64, t: f64) -> [Vector6; 4] {
    let x = t / big_t;
    let d = b - a;
    let p = x * x * x * (10.0 + x * (-15.0 + 6.0 * x));
    let p1 = x * x * (30.0 + x * (-60.0 + 30.0 * x)) / big_t;
    let p2 = x * (60.0 + x * (-180.0 + 120.0 * x)) / (big_t * big_t);
    let p3 = (60.0 + x * (-360.0 + 360.0 * x)) / (big_t * big_t * big_t);
    [a + d * p, d * p1, d * p2, d * p3]
}

fn a_pose() -> Pose6 {
    Pose6::new(0.0, 0.3, 0.0, 0.0, -1.5, 0.0)
}

fn b_pose() -> Pose6 {
    Pose6::new(0.05, 0.28, -0.03, 0.1, -1.4, -0.2)
}

/// `|x − y|` relative to the scale `s` of the quantity, per derivative.
fn off(s: &Sample, e: &[Vector6; 4], scale: [f64; 4]) -> f64 {
    [s.q, s.qd, s.qdd, s.qddd]
        .iter()
        .zip(e)
        .zip(scale)
        .map(|((x, y), s)| (x - y).amax() / s)
        .fold(0.0, f64::max)
}

#[test]
fn two_samples_give_the_minimum_jerk_polynomial() {
    let (a, b) = (a_pose(), b_pose());
    let tr = Trajectory::from_samples(&[0.0, 2.0], &[a, b]).unwrap();
    assert_eq!(tr.duration(), 2.0);
    assert!(tr.switch_times().is_empty());
    let scale = [0.2, 0.2, 0.2, 0.2];
    for k in 0..=100 {
        let t = 2.0 * k as f64 / 100.0;
        let s = tr.sample(t, if k == 100 { Side::Before } else { Side::After });
        assert!(off(&s, &min_jerk(&a, &b, 2.0, t), scale) < 1e-13, "{t}");
    }
}

proptest! {
    /// Any knots: the samples of the minimum-jerk quintic give back the quintic itself (it
    /// is C⁴ and meets the end conditions, and the spline is unique), so every equation of
    /// the solve is checked, at uneven knots too (spacings up to 100 : 1).
    #[test]
    fn the_spline_reproduces_the_quintic_that_meets_its_end_conditions(
        gaps in prop::collection::vec(0.01..1.0f64, 2..40), t0 in -5.0..5.0f64,
    ) {
        let mut t = vec![t0];
        for g in &gaps {
            t.push(t[t.len() - 1] + g);
        }
        let big_t = t[t.len() - 1] - t0;
        let (a, b) = (a_pose(), b_pose());
        let q: Vec<Pose6> = t.iter().map(|&x| min_jerk(&a, &b, big_t, x - t0)[0]).collect();
        let tr = Trajectory::from_samples(&t, &q).unwrap();
        prop_assert!(tr.switch_times().is_empty());
        prop_assert!((tr.duration() - big_t).abs() <= 1e-15 * big_t);
        // What rounding allows: the k-th derivative of an interpolant through poses rounded
        // to ε |q| is uncertain by about ε |q| / hᵏ (h the shortest interval), as for any
        // spline; beyond that, 1e-10 of the quintic's own scale 0.3 |Δq| / Tᵏ. A wrong
        // equation in the solve is off by the scale itself.
        let h = gaps.iter().copied().fold(f64::INFINITY, f64::min);
        let tol = [0, 1, 2, 3].map(|k| {
            1e-10 * 0.3 / big_t.powi(k) + 1e3 * f64::EPSILON * 1.5 / h.powi(k)
        });
        for k in 0..=300 {
            // (The end itself from before: after it the trajectory rests.)
            let tt = if k == 300 { tr.duration() } else { tr.duration() * k as f64 / 300.0 };
            let s = tr.sample(tt, if k == 300 { Side::Before } else { Side::After });
            let err = off(&s, &min_jerk(&a, &b, big_t, tt), tol);
            prop_assert!(err < 1.0, "at {}: {} of the tolerance", tt, err);
        }
    }
}

/// Samples of a wavy motion starting and ending at rest, at uneven times.
fn wavy(n: usize) -> (Vec<f64>, Vec<Pose6>) {
    let t: Vec<f64> = (0..n)
        .map(|k| {
            let x = k as f64 / (n - 1) as f64;
            3.0 * x + 0.2 * (7.0 * x).sin() * x * (1.0 - x)
        })
        .collect();
    let q = t
        .iter()
        .map(|&x| {
            let w = (x / 3.0 * core::f64::consts::PI).sin().powi(3);
            a_pose() + Vector6::new(0.05, -0.02, 0.03, 0.1, -0.05, 0.2) * w * (1.0 + 0.3 * x.cos())
        })
        .collect();
    (t, q)
}

#[test]
fn interpolates_starts_and_ends_at_rest_and_is_c4() {
    let (t, q) = wavy(25);
    let tr = Trajectory::from_samples(&t, &q).unwrap();
    assert_eq!(tr.duration(), t[24]);
    for (k, (&tk, qk)) in t.iter().zip(&q).enumerate() {
        // Exactly the sample, from after the knot (t[0] = 0, so the knot is the float t[k]).
        assert_eq!(tr.sample(tk, Side::After).q, *qk, "knot {k}");
        let (b, a) = (tr.sample(tk, Side::Before), tr.sample(tk, Side::After));
        if k > 0 && k < 24 {
            // Continuous up to the jerk at every inner knot.
            assert!((b.q - a.q).amax() < 1e-15, "{k}");
            assert!((b.qd - a.qd).amax() < 1e-13, "{k}");
            assert!((b.qdd - a.qdd).amax() < 1e-12, "{k}");
            assert!(
                (b.qddd - a.qddd).amax() < 1e-10 * a.qddd.amax().max(1.0),
                "{k}"
            );
            // …and the snap: one-sided differences of the jerk meet (to O(h)).
            let h = 1e-5;
            let left = (b.qddd - tr.sample(tk - h, Side::After).qddd) / h;
            let right = (tr.sample(tk + h, Side::After).qddd - a.qddd) / h;
            assert!(
                (left - right).amax() < 1e-3 * left.amax().max(1.0),
                "snap jumps at knot {k}: {left} {right}"
            );
        }
    }
    // From rest, with zero acceleration, to rest; the jerk is what jumps at the ends.
    let start = tr.sample(0.0, Side::After);
    assert!(start.qd == Vector6::zeros() && start.qdd == Vector6::zeros());
    assert!(start.qddd.amax() > 1e-3);
    assert_eq!(tr.sample(0.0, Side::Before).qddd, Vector6::zeros());
    let end = tr.sample(tr.duration(), Side::Before);
    assert!(end.qd.amax() < 1e-14 && end.qdd.amax() < 1e-13);
    assert_eq!(tr.sample(-1.0, Side::After).q, q[0]);
    let after = tr.sample(tr.duration() + 1.0, Side::Before);
    assert!(after.q == q[24] && after.qd == Vector6::zeros() && after.qddd == Vector6::zeros());
    assert_eq!(tr.sample(tr.duration(), Side::After).qddd, Vector6::zeros());
    // The derivatives against central differences of the one below.
    let h = 1e-6;
    for k in 1..300 {
        let tt = tr.duration() * k as f64 / 300.0;
        let (p, z, m) = (
            tr.sample(tt + h, Side::After),
            tr.sample(tt, Side::After),
            tr.sample(tt - h, Side::After),
        );
        let fd = |a: &Vector6, b: &Vector6| (a - b) / (2.0 * h);
        assert!((fd(&p.q, &m.q) - z.qd).amax() < 1e-9, "qd at {tt}");
        assert!((fd(&p.qd, &m.qd) - z.qdd).amax() < 1e-8, "qdd at {tt}");
        assert!((fd(&p.qdd, &m.qdd) - z.qddd).amax() < 1e-6, "qddd at {tt}");
    }
}

#[test]
fn chains_with_samples_join_at_rest() {
    let (t, q) = wavy(12);
    let samples = Trajectory::from_samples(&t, &q).unwrap();
    let chain = Trajectory::dwell(q[0], 0.5)
        .unwrap()
        .then(&samples)
        .unwrap()
        .then(&Trajectory::dwell(q[11], 0.25).unwrap())
        .unwrap();
    let t1 = 0.5 + samples.duration();
    assert_eq!(chain.switch_times(), &[0.5, t1]);
    assert_eq!(chain.duration(), t1 + 0.25);
    // At each join the jerk jumps between 0 (the dwell) and the spline's end jerk, seen
    // from the side of the spline; q, q̇ and q̈ are continuous.
    for (tj, moving, resting) in [
        (0.5, Side::After, Side::Before),
        (t1, Side::Before, Side::After),
    ] {
        let (m, r) = (chain.sample(tj, moving), chain.sample(tj, resting));
        assert!(
            (m.q - r.q).amax() < 1e-15 && (m.qd - r.qd).amax() < 1e-14,
            "{tj}"
        );
        assert!((m.qdd - r.qdd).amax() < 1e-13, "{tj}");
        assert!(m.qddd.amax() > 1e-3 && r.qddd == Vector6::zeros(), "{tj}");
    }
    for k in 0..=50 {
        let s = samples.duration() * k as f64 / 50.0;
        let x = samples.sample(s, Side::After);
        let y = chain.sample(0.5 + s, Side::After);
        assert!(
            (x.q - y.q).amax() < 1e-12 && (x.qd - y.qd).amax() < 1e-10,
            "{s}"
        );
    }
    // A chain must join up: the samples end at q[11], not at b.
    assert!(samples
        .then(&Trajectory::dwell(b_pose(), 1.0).unwrap())
        .is_err());
}

#[test]
fn large_sample_sets_build_and_interpolate() {
    // 10⁵ samples of a slow motion at 1 kHz: linear build, every knot interpolated.
    let n = 100_000;
    let t: Vec<f64> = (0..n).map(|k| k as f64 * 1e-3).collect();
    let q: Vec<Pose6> = t
        .iter()
        .map(|&x| a_pose() + Vector6::from_element(0.01 * (1.0 - (0.1 * x).cos())))
        .collect();
    let tr = Trajectory::from_samples(&t, &q).unwrap();
    for k in (0..n).step_by(997) {
        assert_eq!(tr.sample(t[k], Side::After).q, q[k]);
        // Between samples away from the ends (where the spline is brought to rest and the
        // motion is not), the motion itself to the spline's error, O(h⁶).
        if k > 100 && k + 100 < n {
            let mid = tr.sample(t[k] + 5e-4, Side::After);
            let exact = 0.01 * (1.0 - (0.1 * (t[k] + 5e-4)).cos());
            assert!((mid.q[0] - a_pose()[0] - exact).abs() < 1e-15, "{k}");
            assert!(
                (mid.qd[0] - 1e-3 * (0.1 * (t[k] + 5e-4)).sin()).abs() < 1e-12,
                "{k}"
            );
        }
    }
}

#[test]
fn bad_samples_are_named_with_their_index() {
    let q = [a_pose(), b_pose(), a_pose()];
    let invalid = |r: crate::error::Result<Trajectory>, name: &str, text: &str| match r {
        Err(HexaError::InvalidArgument { argument, message }) => {
            assert_eq!(argument, name);
            assert!(message.contains(text), "{message}");
        }
        other => panic!("{name}: {other:?}"),
    };
    invalid(
        Trajectory::from_samples(&[0.0], &q[..1]),
        "t",
        "at least 2 samples, got 1",
    );
    invalid(
        Trajectory::from_samples(&[0.0, 1.0, 2.0], &q[..2]),
        "q",
        "2 poses for 3 times",
    );
    invalid(
        Trajectory::from_samples(&[0.0, 1.0, 1.0], &q),
        "t",
        "t[2] = 1 is not greater than t[1] = 1",
    );
    invalid(
        Trajectory::from_samples(&[0.0, 2.0, 1.0], &q),
        "t",
        "t[2] = 1 is not greater than t[1] = 2",
    );
    invalid(
        Trajectory::from_samples(&[-1e308, 0.0, 1e308], &q),
        "t",
        "more than double precision",
    );
    invalid(
        // 1e16 + 3 and 1e16 + 5 both round to 1e16 + 4.
        Trajectory::from_samples(&[-1.0, 1e16 + 2.0, 1e16 + 4.0], &q),
        "t",
        "round to the same number",
    );
    invalid(
        // The message names the pair and the first time, with their values.
        Trajectory::from_samples(&[-1.0, 1e16 + 2.0, 1e16 + 4.0], &q),
        "t",
        "t[2] = 10000000000000004 and t[1] = 10000000000000002 are too close for their \
         distance from t[0] = -1",
    );
    match Trajectory::from_samples(&[0.0, f64::NAN, 2.0], &q) {
        Err(HexaError::NonFinite {
            argument, index, ..
        }) => {
            assert_eq!((argument, index), ("t", 1))
        }
        other => panic!("{other:?}"),
    }
    let mut bad = q;
    bad[2][4] = f64::INFINITY;
    match Trajectory::from_samples(&[0.0, 1.0, 2.0], &bad) {
        Err(HexaError::NonFinite {
            argument,
            index,
            value,
        }) => assert_eq!((argument, index, value), ("q", 2, f64::INFINITY)),
        other => panic!("{other:?}"),
    }
}
