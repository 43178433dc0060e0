//! Layer 5, the drives (section 9 of the paper): the ballscrew and DC-motor drive model
//! ([`actuator`]), the rigid body coupled to its drives, a third-order system, and its state
//! derivative ([`coupled`]), and the exact feed-forward along a trajectory with the Fig. 8
//! force components ([`feedforward`]), the amplifier's voltage and current limits
//! ([`amplifier`]), and the coupled system linearised at a state, exactly ([`linearize`]).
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

pub mod actuator;
pub mod amplifier;
pub mod coupled;
pub mod feedforward;
pub mod linearize;
