#![doc = include_str!("../README.md")]
#![warn(missing_docs)]
// Without `std` the crate is `no_std`; `alloc` remains for error messages and simulation records.
#![cfg_attr(not(feature = "std"), no_std)]

extern crate alloc;

// The modules are the crate's layers, each using only lower layers (the crate README lists
// them in order); every module has one path, and only items are re-exported here.
pub mod control;
pub mod drives;
pub mod dynamics;
pub mod error;
#[cfg(feature = "std")]
pub mod io;
pub mod kinematics;
pub mod math;
pub mod model;
pub mod motion;
pub mod sim;

/// The nalgebra this crate is built on, re-exported so users share its version.
pub use nalgebra;

pub use dynamics::JointModel;
pub use error::{HexaError, Result};
pub use math::types::{Lengths, Matrix3, Matrix6, Pose6, Vector3, Vector6};
pub use model::machine::{JointCode, Machine};
