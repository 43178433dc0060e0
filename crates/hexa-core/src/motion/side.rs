//! Which side of a time a piecewise-smooth input is read from.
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

/// Which side of a time an input is evaluated on: the limit from after it or from before it.
/// A step that starts on a breakpoint takes the input's limit from after; a step that ends
/// on one, from before, so that an input that jumps there is integrated as the piecewise
/// smooth function it is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    /// The limit from after `t` (right limit), also used at every interior stage.
    After,
    /// The limit from before `t` (left limit).
    Before,
}
