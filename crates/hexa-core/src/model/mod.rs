//! The machine's constant description (as Pinocchio's `Model`): geometry, joints, the angle
//! convention, home pose, mass properties, drive and friction tables, and the machine file.

pub mod examples;
pub mod machine;
pub mod machine_file;
