//! Layer 7, simulation of the coupled system (section 9): the RK4 step and the horizon driver
//! ([`simulate`]), RK4's stability limit ([`stability`]), the voltage inputs that are not
//! controllers ([`input`]: a grid with zero-order or linear hold, a trajectory's
//! feed-forward; every input implements `control::Input`), and
//! a whole run with its checks, resting start state and record ([`run`]), and a closed-loop
//! run of a sampled controller with its sensors ([`closed_loop`]).

pub mod closed_loop;
pub mod input;
pub mod run;
pub mod simulate;
pub mod stability;
