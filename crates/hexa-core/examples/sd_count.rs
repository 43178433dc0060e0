//! `kernel_count` for a chosen joint code: N calls of `sd` (state derivative), `rk4` (one
//! step), `id` (inverse dynamics), `mm` (the direct mass matrix) or `mmu` (the paper's
//! unit-acceleration one) on the Ingersoll machine with joints `SS`, `US` or `SU`, at the
//! pose of eq. 30, for counting instructions (BENCHMARKS.md).
//!
//! ```sh
//! cargo build --release -p hexa-core --example sd_count
//! for n in 1000 2000; do valgrind --tool=callgrind --callgrind-out-file=/dev/null \
//!     target/release/examples/sd_count SU sd $n 2>&1 | grep Collected; done
//! ```
use hexa_core::drives::coupled::{join, state_derivative};
use hexa_core::dynamics::inverse_dynamics;
use hexa_core::sim::simulate::rk4_step;
use hexa_core::{JointCode, JointModel, Machine, Vector6};
use std::hint::black_box;
fn main() {
    let mut a = std::env::args().skip(1);
    let joints = match a.next().unwrap().as_str() {
        "SS" => JointCode::SS,
        "US" => JointCode::US,
        "SU" => JointCode::SU,
        other => panic!("joint code SS, US or SU, not {other}"),
    };
    let k = a.next().unwrap();
    let n: usize = a.next().unwrap().parse().unwrap();
    let m = Machine::ingersoll(joints);
    let q = Vector6::new(0.2, 0.3, -0.4, 0.1, -1.4, 0.1);
    let qd = Vector6::new(0.1, -0.2, 0.05, 0.3, -0.1, 0.2);
    let qdd = Vector6::new(0.5, 0.2, -0.3, 0.1, 0.4, -0.2);
    let x = join(&q, &qd, &Vector6::from_element(2.0));
    let v = Vector6::from_element(3.0);
    let f = JointModel::Frictionless;
    let mut s = 0.0;
    for _ in 0..n {
        s += match k.as_str() {
            "mm" => hexa_core::dynamics::mass_matrix(black_box(&m), &q).unwrap()[0],
            "mmu" => hexa_core::dynamics::mass_matrix_unit_accel(black_box(&m), &q).unwrap()[0],
            "id" => inverse_dynamics(black_box(&m), &q, &qd, &qdd, f).unwrap()[0],
            "sd" => state_derivative(black_box(&m), &x, &v, f).unwrap()[0],
            "rk4" => {
                let mut y = x;
                rk4_step(black_box(&m), &mut y, 0.0, 1e-4, f, &mut |_, _| Ok(v)).unwrap();
                y[0]
            }
            other => panic!("kernel sd, rk4, id, mm or mmu, not {other}"),
        };
    }
    println!("{s}");
}
