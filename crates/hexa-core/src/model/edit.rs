//! A machine with one table changed, validated once by the tables' field rules: the drive,
//! the joint friction, the workspace limits, and a payload carried by the platform. The
//! geometry does not change, so nothing derived from it (home, its assembly mode, the
//! architecture check) is computed again.

use crate::error::{HexaError, Result};
use crate::math::types::{Matrix3, Vector3};
use crate::model::machine::{Actuator, Friction, Limits, Machine, MASS_TABLES};
use crate::model::rules::{check_fields, check_inertia};
use alloc::{borrow::ToOwned, format, string::String};

impl Machine {
    fn checked(self) -> Result<Machine> {
        check_fields(&self)?;
        Ok(self)
    }

    /// This machine with the `[friction]` table `friction` (errors name its field, as the
    /// machine file's do: `friction.coefficient`, …).
    pub fn with_friction(&self, friction: Friction) -> Result<Machine> {
        Machine {
            friction: Some(friction),
            ..self.clone()
        }
        .checked()
    }

    /// This machine with the `[actuator]` table `actuator`.
    pub fn with_actuator(&self, actuator: Actuator) -> Result<Machine> {
        Machine {
            actuator: Some(actuator),
            ..self.clone()
        }
        .checked()
    }

    /// This machine with the `[limits]` table `limits`.
    pub fn with_limits(&self, limits: Limits) -> Result<Machine> {
        Machine {
            limits: Some(limits),
            ..self.clone()
        }
        .checked()
    }

    /// This machine with a payload fixed to the platform: `mass` kg (≥ 0) with its centre of
    /// mass at `com` (m, in the platform frame P) and inertia `inertia` about that centre (in
    /// P, kg·m², symmetric and positive semi-definite). The platform's mass properties become
    /// those of the two bodies together: the masses add, the centre of mass is their
    /// mass-weighted mean, and each inertia moves to it by the parallel-axis theorem.
    pub fn with_payload(&self, mass: f64, com: &Vector3, inertia: &Matrix3) -> Result<Machine> {
        let bad = |field: &str, message: String| HexaError::MachineFile {
            field: format!("payload.{field}"),
            message,
        };
        let mut mp = *self.require_mass("with_payload")?;
        if !(mass.is_finite() && mass >= 0.0) {
            return Err(bad("mass", format!("must be finite and >= 0, got {mass}")));
        }
        if !com.iter().all(|x| x.is_finite()) {
            return Err(bad("com", format!("not finite: {com:?}")));
        }
        if !inertia.iter().all(|x| x.is_finite()) {
            return Err(bad("inertia", "not finite".to_owned()));
        }
        check_inertia("payload.inertia", inertia, false)?;
        let total = mp.platform_mass + mass;
        let c = (mp.platform_com * mp.platform_mass + com * mass) / total;
        // The inertia about `c` of a body of mass `m` whose centre is `d` from it.
        let shifted =
            |m: f64, d: Vector3| (Matrix3::identity() * d.norm_squared() - d * d.transpose()) * m;
        mp.platform_inertia = mp.platform_inertia
            + shifted(mp.platform_mass, mp.platform_com - c)
            + inertia
            + shifted(mass, com - c);
        // Symmetric to rounding as computed; exactly, so that the field rule holds.
        mp.platform_inertia = (mp.platform_inertia + mp.platform_inertia.transpose()) * 0.5;
        (mp.platform_mass, mp.platform_com) = (total, c);
        Machine {
            mass: Some(mp),
            ..self.clone()
        }
        .checked()
        .map_err(|e| match e {
            HexaError::MachineFile { field, message } => HexaError::MachineFile {
                field,
                message: format!("{message} (with the payload added to the {MASS_TABLES})"),
            },
            e => e,
        })
    }
}

#[cfg(test)]
mod tests {
    use crate::dynamics::energy;
    use crate::math::types::{Matrix3, Vector3, Vector6};
    use crate::model::machine::{Friction, Limits, Machine};
    use crate::{HexaError, JointCode};

    #[test]
    fn a_payload_adds_its_own_energy_at_every_state() {
        // Independent of the combination formulas: the payload's kinetic and potential energy
        // computed from its own motion, added to the machine's.
        let m = Machine::ingersoll(JointCode::US);
        let (mass, com) = (42.0, Vector3::new(0.1, -0.2, 0.15));
        let inertia = Matrix3::new(2.0, 0.1, -0.2, 0.1, 3.0, 0.3, -0.2, 0.3, 1.5);
        let loaded = m.with_payload(mass, &com, &inertia).unwrap();
        let q = Vector6::new(0.05, 0.32, -0.04, 0.1, -1.45, 0.08);
        let qd = Vector6::new(0.1, -0.05, 0.2, 0.3, -0.2, 0.4);
        let (e0, e1) = (
            energy(&m, &q, &qd).unwrap(),
            energy(&loaded, &q, &qd).unwrap(),
        );
        let rot = m.orientation().rotation(&Vector3::new(q[3], q[4], q[5]));
        let rates = m.orientation().rate_map(&Vector3::new(q[3], q[4], q[5]));
        let w = rates * Vector3::new(qd[3], qd[4], qd[5]);
        let r = rot * com;
        let v = Vector3::new(qd[0], qd[1], qd[2]) + w.cross(&r);
        let iw = rot * inertia * rot.transpose();
        let kinetic = 0.5 * mass * v.norm_squared() + 0.5 * w.dot(&(iw * w));
        let potential = -mass * m.gravity().dot(&(Vector3::new(q[0], q[1], q[2]) + r));
        assert!((e1.kinetic - e0.kinetic - kinetic).abs() < 1e-10 * e1.kinetic);
        assert!((e1.potential - e0.potential - potential).abs() < 1e-10 * e1.potential.abs());
        // Nothing else changed, and no payload is no change.
        assert_eq!(loaded.home(), m.home());
        assert_eq!(m.with_payload(0.0, &com, &Matrix3::zeros()).unwrap(), m);
    }

    #[test]
    fn an_edit_is_validated_and_names_its_field() {
        let m = Machine::ingersoll(JointCode::SS);
        let f = Friction {
            coefficient: -0.1,
            ..*m.friction().unwrap()
        };
        let e = m.with_friction(f).unwrap_err();
        assert!(
            matches!(&e, HexaError::MachineFile { field, .. } if field == "friction.coefficient"),
            "{e}"
        );
        let g = m.with_friction(Friction::new(0.3, 0.02)).unwrap();
        assert_eq!(g.friction().unwrap().coefficient, 0.3);
        assert_eq!(
            (g.home(), g.mass_properties()),
            (m.home(), m.mass_properties())
        );
        let lim = Limits {
            spherical_cone: Some(-1.0),
            ..Limits::default()
        };
        assert!(m.with_limits(lim).is_err());
        let a = crate::model::machine::Actuator {
            resistance: 0.0,
            ..*m.actuator().unwrap()
        };
        let e = m.with_actuator(a).unwrap_err();
        assert!(
            matches!(&e, HexaError::MachineFile { field, .. } if field == "actuator.resistance")
        );
        let e = m
            .with_payload(-1.0, &Vector3::zeros(), &Matrix3::zeros())
            .unwrap_err();
        assert!(matches!(&e, HexaError::MachineFile { field, .. } if field == "payload.mass"));
        // Inertias that are no rigid body's: asymmetric, negative, against the triangle
        // inequality; each named as the payload's, before it is combined.
        for bad in [
            Matrix3::new(1.0, 5.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0),
            Matrix3::from_diagonal(&Vector3::new(-0.5, 0.0, 0.0)),
            Matrix3::from_diagonal(&Vector3::new(0.0, 0.0, 10.0)),
        ] {
            let e = m.with_payload(10.0, &Vector3::zeros(), &bad).unwrap_err();
            assert!(
                matches!(&e, HexaError::MachineFile { field, .. } if field == "payload.inertia"),
                "{e}"
            );
        }
        // Two rigid bodies make one; what can still fail is the combination overflowing,
        // said as the platform's field with the payload named.
        let e = m
            .with_payload(1e308, &Vector3::new(10.0, 0.0, 0.0), &Matrix3::zeros())
            .unwrap_err();
        assert!(e.to_string().contains("with the payload"), "{e}");
    }
}
