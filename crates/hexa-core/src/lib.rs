#![doc = include_str!("../README.md")]
#![warn(missing_docs)]

pub mod actuator;
pub mod dynamics;
pub mod error;
pub mod feedforward;
pub mod fk;
pub mod kinematics;
pub mod linalg;
pub mod machine;
pub mod machine_file;
pub mod rotation;
pub mod simulate;
pub mod singularity;
pub mod struts;
pub mod trajectory;
pub mod types;

/// The nalgebra this crate is built on, re-exported so users share its version.
pub use nalgebra;

pub use error::{HexaError, Result};
pub use machine::{JointCode, Machine};
pub use types::{Lengths, Matrix3, Matrix6, Pose6, Vector3, Vector6};
