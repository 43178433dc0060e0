//! Layer 4, motions in time: trajectories with their profiles, the circle, lines, dwells,
//! sampled motions ([`trajectory`]), the section 9.1 circle placed on a machine
//! ([`circle`]), and which side of a switch time a piecewise-smooth input is read from
//! ([`side`]).

pub mod circle;
pub mod side;
pub mod trajectory;
