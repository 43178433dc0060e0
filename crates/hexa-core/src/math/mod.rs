//! Layer 1, the mathematics the model is written in: fixed-size vector and matrix types
//! ([`types`]), one formula on one strut or two in SSE2 lanes (`lanes`), the 6×6
//! factorisations and measures ([`linalg`]), the solve by 3×3 blocks that eq. 68 runs
//! ([`blocks`]), the orientation conventions with their rate maps ([`rotation`]), and the
//! run-time choice of instruction set for the derivative passes ([`dispatch`]).
// On the per-call paths (what a servo loop calls every cycle) nothing may panic.
#![cfg_attr(
    not(test),
    deny(
        clippy::unwrap_used,
        clippy::expect_used,
        clippy::panic,
        clippy::indexing_slicing
    )
)]

pub mod blocks;
pub mod dispatch;
pub(crate) mod dual;
pub(crate) mod lanes;
pub mod linalg;
pub mod rotation;
pub mod trig;
pub mod types;
