//! Layer 3, kinematics (sections 3–6 of the paper): inverse position, rate and acceleration
//! kinematics with the Jacobians ([`inverse`]), forward kinematics ([`fk`]), singularity
//! measures ([`singularity`]), the lengths' derivatives in the kinematic parameters
//! ([`parameters`]), the strut kinematics of universal-spherical,
//! spherical-universal and spherical-spherical struts ([`struts`]), the workspace's limits
//! ([`workspace`]), and the checks of a machine that need kinematics ([`assembly`]).

pub mod assembly;
pub mod fk;
pub mod inverse;
pub mod parameters;
pub mod singularity;
pub mod struts;
pub mod workspace;
