//! N forward-kinematics calls of Table III (the default pose-space Newton from the paper's
//! q0, tol 1e-10), for counting instructions, which unlike wall-clock time do not depend on
//! the machine's load: the difference of two runs is the cost of N calls (BENCHMARKS.md).
//!
//! ```sh
//! cargo build --release -p hexa-core --example fk_count
//! for n in 1000 2000; do valgrind --tool=callgrind --callgrind-out-file=/dev/null \
//!     target/release/examples/fk_count $n 2>&1 | grep Collected; done
//! ```

use hexa_core::kinematics::fk::{fk, FkOptions};
use hexa_core::{kinematics::inverse::ik, JointCode, Machine, Vector6};

fn main() {
    let m = Machine::ingersoll(JointCode::SS);
    let l = ik(&m, &Vector6::new(0.2, 0.3, -0.4, 0.1, -1.4, 0.1)).expect("eq. 30 is reachable");
    let guess = Vector6::new(0.25, 0.25, -0.45, 0.07, -1.7, 0.07);
    let n: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(10_000);
    let mut sum = 0.0;
    for _ in 0..n {
        let r = fk(
            std::hint::black_box(&m),
            std::hint::black_box(&l),
            &guess,
            &FkOptions::default(),
        )
        .expect("Table III converges");
        sum += r.q[0];
    }
    println!("{n} calls, sum of X {sum}");
}
