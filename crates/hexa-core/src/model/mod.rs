//! Layer 2, the machine's constant description (as Pinocchio's `Model`): geometry, joints, the
//! angle convention, home pose, mass properties, drive, friction and limit tables
//! ([`machine`]), and the rules each table's fields obey ([`rules`]). A `Machine` is built
//! (by `io::machine_file` or `Machine::ingersoll`) only after the checks that need its
//! kinematics (`kinematics::assembly`); per-state quantities live in `kinematics`.

pub mod edit;
pub mod machine;
pub mod rules;
