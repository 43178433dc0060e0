//! A closed-loop run of N plant steps (RK4 at 10 kHz) on the jerk-limited circle with
//! computed torque at 1 kHz (`ct`, `ct_fc` with friction compensation) or the designed PID
//! with the model feed-forward (`pid_ff`), the plant frictionless, for counting
//! instructions (BENCHMARKS.md): the difference of two N is the cost of the extra steps.
//!
//! A simulation's step limit runs `linearize`, whose AVX2 copy valgrind 3.19 cannot decode
//! (`math::dispatch`), so this counts the build without the `dispatch` feature.
//!
//! ```sh
//! cargo build --release -p hexa-core --no-default-features --features std --example loop_count
//! for n in 10000 20000; do valgrind --tool=callgrind --callgrind-out-file=/dev/null \
//!     target/release/examples/loop_count ct $n 2>&1 | grep Collected; done
//! ```

use core::ops::ControlFlow;

use hexa_core::control::computed_torque::ComputedTorque;
use hexa_core::control::controller::Controller;
use hexa_core::control::design::design_pid;
use hexa_core::control::pid::{Pid, PidFeedForward};
use hexa_core::motion::circle::{tilted_circle, DOUBLE_S_9_1};
use hexa_core::sim::closed_loop::{run_closed_loop, LoopOptions};
use hexa_core::{JointCode, JointModel, Machine, Vector6};

fn main() {
    let m = Machine::ingersoll(JointCode::SS);
    let traj = tilted_circle(DOUBLE_S_9_1);
    let mut args = std::env::args().skip(1);
    let which = args.next().unwrap_or_else(|| "ct".to_owned());
    let n: usize = args.next().and_then(|s| s.parse().ok()).unwrap_or(10_000);
    let (w, z) = (Vector6::from_element(60.0), Vector6::from_element(1.0));
    let mut c: Box<dyn Controller> = match which.as_str() {
        "ct" => Box::new(ComputedTorque::new(&m, 1e-3, &w, &z, JointModel::Frictionless).unwrap()),
        "ct_fc" => Box::new(ComputedTorque::new(&m, 1e-3, &w, &z, JointModel::Coulomb).unwrap()),
        "pid_ff" => {
            let g = design_pid(&m, 60.0, 0.7).unwrap().gains();
            let ff = PidFeedForward::Model(JointModel::Frictionless);
            Box::new(Pid::new(&m, 1e-3, g, ff).unwrap())
        }
        other => panic!("unknown controller {other}"),
    };
    let opts = LoopOptions {
        record_every: 10,
        ..LoopOptions::new(n as f64 * 1e-4, 1e-4)
    };
    let r = run_closed_loop(&m, &opts, &traj, c.as_mut(), &mut |_| {
        ControlFlow::Continue(())
    })
    .unwrap();
    println!("{} rows, {}", r.run.t.len(), r.run.status_name());
}
