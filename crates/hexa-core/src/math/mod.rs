//! Layer 1, the mathematics the model is written in: fixed-size vector and matrix types
//! ([`types`]), the 6×6 factorisations and measures ([`linalg`]), and the orientation
//! conventions with their rate maps ([`rotation`]).

pub mod linalg;
pub mod rotation;
pub mod types;
