//! Kinematics (sections 3–6 of the paper): orientation conventions, inverse position, rate
//! and acceleration kinematics with the Jacobians, forward kinematics, singularity measures,
//! and the strut kinematics of universal-spherical, spherical-universal and
//! spherical-spherical struts, and the workspace's limits.
//!
//! The inverse kinematics ([`inverse`]) are re-exported here, so that `kinematics::ik`,
//! `kinematics::Pose` and friends read as one module.

pub mod fk;
pub mod inverse;
pub mod rotation;
pub mod singularity;
pub mod struts;
pub mod workspace;

pub use inverse::*;
