//! The drives and the simulation (section 9 of the paper): the ballscrew and DC-motor drive
//! model, the coupled third-order system and its RK4 integration, trajectories, and the
//! feed-forward with the Fig. 8 components.

pub mod actuator;
pub mod feedforward;
pub mod simulate;
pub mod stability;
pub mod trajectory;
