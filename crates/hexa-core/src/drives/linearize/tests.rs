//! `A` and `B` against Richardson-extrapolated central differences of the state derivative,
//! without and with joint friction and with the amplifier's limits acting.

use super::*;
use crate::drives::coupled::{coupled, join, state_derivative};
use crate::dynamics::rigid::tests::{home, machines};
use crate::model::machine::JointCode;
use proptest::prelude::*;

/// Central differences of `f` with steps `h_j` and `h_j/2` per column, Richardson-extrapolated.
fn richardson<const C: usize>(
    f: impl Fn(&SMatrix<f64, C, 1>) -> State,
    x: &SMatrix<f64, C, 1>,
    h: impl Fn(usize) -> f64,
) -> SMatrix<f64, 18, C> {
    let mut out = SMatrix::<f64, 18, C>::zeros();
    for j in 0..C {
        let central = |h: f64| {
            let mut e = SMatrix::<f64, C, 1>::zeros();
            e[j] = h;
            (f(&(x + e)) - f(&(x - e))) / (2.0 * h)
        };
        let hj = h(j);
        out.set_column(j, &((central(hj / 2.0) * 4.0 - central(hj)) / 3.0));
    }
    out
}

/// The steps: 1e-3 m or rad in q, 1e-2 in q̇, 1e-1 A in i.
fn step(j: usize) -> f64 {
    [1e-3, 1e-2, 1e-1][j / 6]
}

/// `max |exact − numeric|` over the largest entry of `numeric`, per 6 × 6 block (a block of
/// rows of one kind against a block of columns of one kind: `∂q̈/∂q̇` is held to its own scale,
/// not to the larger `∂q̈/∂q` beside it). A block whose largest entry is under 1e-6 of its
/// rows' (`∂q̇/∂q`, zero, and the blocks friction alone fills) is held to 1e-6 of its rows'.
fn worst<const C: usize>(exact: &SMatrix<f64, 18, C>, numeric: &SMatrix<f64, 18, C>) -> f64 {
    let mut e: f64 = 0.0;
    for r in 0..3 {
        let rows = numeric.fixed_rows::<6>(6 * r).amax();
        for c in 0..C / 6 {
            let a = exact.fixed_view::<6, 6>(6 * r, 6 * c);
            let b = numeric.fixed_view::<6, 6>(6 * r, 6 * c);
            let scale = b.amax().max(rows * 1e-6).max(1e-9);
            e = e.max((a - b).amax() / scale);
        }
    }
    e
}

fn state() -> impl Strategy<Value = (Vector6, Vector6, Vector6, Vector6)> {
    let u = || prop::array::uniform6(-1.0..1.0f64).prop_map(Vector6::from);
    (u(), u(), u(), u()).prop_map(|(a, b, c, d)| {
        let s = Vector6::new(0.1, 0.1, 0.1, 0.2, 0.2, 0.2);
        (home() + a.component_mul(&s), b * 0.5, c * 5.0, d * 40.0)
    })
}

fn check(m: &Machine, x: &State, v: &Vector6, joints: JointModel) -> (f64, f64) {
    let lin = linearize(m, x, v, joints).unwrap();
    assert_eq!(lin.xdot, state_derivative(m, x, v, joints).unwrap());
    // Friction's torque turns with the slip's direction (curving as 1/|slip| in q̇) and
    // with the reactions' (in i): finer steps there keep the reference's truncation error
    // below the bound.
    let h = |j: usize| match (joints, j / 6) {
        (JointModel::Coulomb, 1) => 3e-4,
        (JointModel::Coulomb, 2) => 3e-3,
        _ => step(j),
    };
    let a = richardson(|x| state_derivative(m, x, v, joints).unwrap(), x, h);
    let b = richardson(|v| state_derivative(m, x, v, joints).unwrap(), v, |_| 1e-1);
    (worst(&lin.a, &a), worst(&lin.b, &b))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(12))]

    #[test]
    fn frictionless_a_and_b_match_richardson((q, qd, i, v) in state()) {
        for m in machines().into_iter().filter(|m| m.actuator().is_some()) {
            let (ea, eb) = check(&m, &join(&q, &qd, &i), &v, JointModel::Frictionless);
            prop_assert!(ea < 1e-8 && eb < 1e-8, "{}: A {ea:e}, B {eb:e}", m.joints()[0].as_str());
        }
    }

    /// With friction, at states whose balls all slip outside the band.
    #[test]
    fn friction_a_and_b_match_richardson((q, qd, i, v) in state()) {
        for j in [JointCode::SS, JointCode::US, JointCode::SU] {
            // The fixed point solved to 1e-14 (default 1e-10), so that the differences of the
            // state derivative are not its tolerance over the step.
            let base = Machine::ingersoll(j);
            let mut fr = *base.friction().unwrap();
            fr.tolerance = 1e-14;
            let m = base.with_friction(fr).unwrap();
            let qd = qd + Vector6::new(0.3, -0.2, 0.25, 0.4, 0.3, -0.35);
            let x = join(&q, &qd, &i);
            // A ball inside the band is refused (tested below): such a case is rejected, and
            // proptest fails if too many are, so the check cannot pass by skipping them all.
            match linearize(&m, &x, &v, JointModel::Coulomb) {
                Err(HexaError::InvalidArgument { .. }) => prop_assume!(false),
                Err(e) => return Err(TestCaseError::fail(format!("{e}"))),
                Ok(_) => {}
            }
            // The reference needs slips well clear of zero: the torque's direction turns as
            // 1/|slip|, which a difference step cannot follow near the band.
            let c = coupled(&m, &x, &v, JointModel::Coulomb, "test").unwrap();
            let fr = c.friction.unwrap();
            let slip = |w: &[crate::math::types::Vector3; 6], skip: JointCode| {
                w.iter().zip(m.joints()).filter(|(_, &c)| c != skip).map(|(w, _)| w.norm())
                    .fold(f64::INFINITY, f64::min)
            };
            prop_assume!(slip(&fr.slip_platform, JointCode::SU).min(slip(&fr.slip_base, JointCode::US)) >= 0.05);
            let (ea, eb) = check(&m, &x, &v, JointModel::Coulomb);
            prop_assert!(ea < 1e-8 && eb < 1e-8, "{}: A {ea:e}, B {eb:e}", j.as_str());
        }
    }
}

use crate::error::HexaError;

#[test]
fn amplifier_limits_are_linearised_on_the_side_taken() {
    let base = Machine::ingersoll(JointCode::US);
    let x = join(
        &home(),
        &Vector6::new(0.05, -0.1, 0.02, 0.1, 0.05, -0.1),
        &Vector6::repeat(2.0),
    );
    let v = Vector6::new(10.0, 150.0, -400.0, 20.0, -5.0, 0.0);
    let l = base.actuator().unwrap().inductance;
    // A current limit: struts 1 and 2 at it (their applied voltage follows the back-emf).
    // A voltage limit: struts 1 and 2 at it (constant). Strut 0 passes in both.
    for (limits, flag) in [
        ((None, Some(8.0)), CURRENT_LIMIT),
        ((Some(60.0), None), VOLTAGE_LIMIT),
    ] {
        let mut a = *base.actuator().unwrap();
        (a.voltage_max, a.current_max) = limits;
        let m = base.with_actuator(a).unwrap();
        let c = coupled(&m, &x, &v, JointModel::Frictionless, "test").unwrap();
        assert_eq!(c.limited[..3], [0, flag, flag]);
        let (ea, eb) = check(&m, &x, &v, JointModel::Frictionless);
        assert!(ea < 1e-8 && eb < 1e-8, "A {ea:e}, B {eb:e}");
        let lin = linearize(&m, &x, &v, JointModel::Frictionless).unwrap();
        assert_eq!(
            (lin.b[(12, 0)], lin.b[(13, 1)], lin.b[(14, 2)]),
            (1.0 / l, 0.0, 0.0)
        );
    }
}

#[test]
fn friction_inside_the_slip_band_is_refused() {
    let m = Machine::ingersoll(JointCode::SS);
    let x = join(&home(), &Vector6::zeros(), &Vector6::zeros());
    match linearize(&m, &x, &Vector6::zeros(), JointModel::Coulomb) {
        Err(HexaError::InvalidArgument { argument, message }) => {
            assert_eq!(argument, "x");
            assert!(
                message.contains("strut 0") && message.contains("slip band"),
                "{message}"
            );
        }
        other => panic!("{other:?}"),
    }
    // Without friction the same state linearises.
    assert!(linearize(&m, &x, &Vector6::zeros(), JointModel::Frictionless).is_ok());
}

/// One moving state of each joint type, fixed, so that the friction check above never
/// passes by skipping every case.
#[test]
fn friction_at_a_fixed_moving_state() {
    for j in [JointCode::SS, JointCode::US, JointCode::SU] {
        let base = Machine::ingersoll(j);
        let mut fr = *base.friction().unwrap();
        fr.tolerance = 1e-14;
        let m = base.with_friction(fr).unwrap();
        let q = home() + Vector6::new(0.0, 0.0, 0.0, 0.0, 0.0, -0.1829893290319081);
        let qd = Vector6::new(0.3, -0.2, 0.25, 0.4, -0.0051807864182554, -0.35);
        let x = join(&q, &qd, &Vector6::new(0.0, 0.0, 2.62, 0.0, 0.0, 4.52));
        let (ea, eb) = check(&m, &x, &Vector6::repeat(5.0), JointModel::Coulomb);
        assert!(ea < 1e-8 && eb < 1e-8, "{}: A {ea:e}, B {eb:e}", j.as_str());
        // Friction changes A: the frictionless linearisation differs from it.
        let free = linearize(&m, &x, &Vector6::repeat(5.0), JointModel::Frictionless).unwrap();
        let with = linearize(&m, &x, &Vector6::repeat(5.0), JointModel::Coulomb).unwrap();
        let rows = |a: &SMatrix<f64, 18, 18>| a.fixed_rows::<6>(6).into_owned();
        let change = (rows(&free.a) - rows(&with.a)).amax() / rows(&with.a).amax();
        assert!(change > 1e-4, "{}: {change:e}", j.as_str());
    }
}
