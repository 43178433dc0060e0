//! A simulation of N steps of the jerk-limited circle on the Ingersoll machine, driven by
//! the trajectory's feed-forward (`ff`) or by that voltage sampled on the grid (`grid`), for
//! counting instructions, which unlike wall-clock time do not depend on the machine's load:
//! the difference of two runs is the cost of the extra steps (BENCHMARKS.md).
//!
//! A simulation's step limit runs `linearize`, whose AVX2 copy valgrind 3.19 cannot decode
//! (`math::dispatch`), so this counts the build without the `dispatch` feature.
//!
//! ```sh
//! cargo build --release -p hexa-core --no-default-features --features std --example sim_count
//! for input in grid ff; do for n in 1000 2000; do valgrind --tool=callgrind \
//!     --callgrind-out-file=/dev/null target/release/examples/sim_count $input $n 2>&1 \
//!     | grep Collected; done; done
//! ```

use core::ops::ControlFlow;

use hexa_core::control::Input;
use hexa_core::drives::feedforward::feedforward;
use hexa_core::motion::circle::{tilted_circle, DOUBLE_S_9_1};
use hexa_core::motion::side::Side;
use hexa_core::sim::input::{FeedForwardInput, Grid, Hold};
use hexa_core::sim::run::{run, RunOptions};
use hexa_core::{JointCode, JointModel, Machine, Vector6};

fn main() {
    let m = Machine::ingersoll(JointCode::SS);
    let traj = tilted_circle(DOUBLE_S_9_1);
    let mut args = std::env::args().skip(1);
    let input = args.next().unwrap_or_else(|| "ff".to_owned());
    let n: usize = args.next().and_then(|s| s.parse().ok()).unwrap_or(1000);
    let dt = 1e-4;
    let free = JointModel::Frictionless;
    let mut ff = FeedForwardInput::new(&traj, free);
    let rows: Vec<Vector6> = (0..if input == "grid" { n } else { 0 })
        .map(|k| {
            feedforward(&m, &traj, k as f64 * dt, Side::After, free)
                .expect("the circle's feed-forward")
                .voltage
        })
        .collect();
    let x0 = ff.start(&m).expect("the circle's start");
    let opts = RunOptions {
        t_end: n as f64 * dt,
        dt,
        record_every: 100,
        joints: free,
        x0,
        breakpoints: None,
    };
    let r = match input.as_str() {
        "grid" => {
            let mut g = Grid::new(&rows, dt, Hold::Zoh).expect("finite rows");
            run(&m, &opts, &mut g, &mut |_| ControlFlow::Continue(()))
        }
        _ => run(&m, &opts, &mut ff, &mut |_| ControlFlow::Continue(())),
    }
    .expect("the run starts");
    println!(
        "{input}: {n} steps, {} rows, {}",
        r.t.len(),
        r.status_name()
    );
}
