#![doc = include_str!("../README.md")]
#![warn(missing_docs)]

// Grouped as the paper is: the model, kinematics (sections 3–6), dynamics (7–8), drives and
// simulation (9), joint friction (10). The modules are re-exported flat so that paths stay short.
pub mod drives;
pub mod dynamics;
pub mod error;
pub mod kinematics;
pub mod linalg;
pub mod model;
pub mod types;

pub use drives::{actuator, feedforward, simulate, stability, trajectory};
pub use dynamics::friction;
pub use kinematics::{fk, rotation, singularity, struts, workspace};
pub use model::{machine, machine_file};

/// The nalgebra this crate is built on, re-exported so users share its version.
pub use nalgebra;

pub use error::{HexaError, Result};
pub use friction::JointModel;
pub use machine::{JointCode, Machine};
pub use types::{Lengths, Matrix3, Matrix6, Pose6, Vector3, Vector6};
