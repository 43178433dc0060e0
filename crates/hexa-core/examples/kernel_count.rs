//! N calls of one kernel (`ik`, `jinv`, `fk` one servo cycle (1 ms) from the answer, `id`,
//! `idf` with friction, `idd` the exact derivatives of `id`, `fd`, `fdf` with friction, `sd`
//! the state derivative, `lin` its exact linearisation, `rk4` one step) on the Ingersoll
//! machine (US, or the joint code given third) at the pose of eq. 30, for counting
//! instructions, which unlike wall-clock time do not depend on the machine's load: the
//! difference of two N is the cost of the extra calls (BENCHMARKS.md).
//!
//! `idd` and `lin` run the derivative pass, which takes its AVX2 copy where the CPU has it
//! (`math::dispatch`); valgrind 3.19 cannot decode that copy's `vmovq`, so count the
//! baseline's, built without the `dispatch` feature:
//!
//! ```sh
//! cargo build --release -p hexa-core --no-default-features --features std --example kernel_count
//! for n in 1000 2000; do valgrind --tool=callgrind --callgrind-out-file=/dev/null \
//!     target/release/examples/kernel_count rk4 $n 2>&1 | grep Collected; done
//! ```
use hexa_core::drives::coupled::{join, state_derivative};
use hexa_core::dynamics::{forward_dynamics, inverse_dynamics};
use hexa_core::kinematics::fk::{fk, FkOptions};
use hexa_core::kinematics::inverse::{ik, lengths_and_jacobian_inv};
use hexa_core::sim::simulate::rk4_step;
use hexa_core::{JointCode, JointModel, Machine, Vector6};
use std::hint::black_box;
fn main() {
    let mut a = std::env::args().skip(1);
    let k = a.next().unwrap();
    let n: usize = a.next().unwrap().parse().unwrap();
    let joints = a
        .next()
        .map_or(Some(JointCode::US), |s| JointCode::parse(&s));
    let m = Machine::ingersoll(joints.expect("joints: SS, US or SU"));
    let q = Vector6::new(0.2, 0.3, -0.4, 0.1, -1.4, 0.1);
    let qd = Vector6::new(0.1, -0.2, 0.05, 0.3, -0.1, 0.2);
    let qdd = Vector6::new(0.5, 0.2, -0.3, 0.1, 0.4, -0.2);
    let x = join(&q, &qd, &Vector6::from_element(2.0));
    let v = Vector6::from_element(3.0);
    let f = JointModel::Frictionless;
    let force = Vector6::new(-900.0, -850.0, -950.0, -800.0, -870.0, -910.0);
    let l = ik(&m, &q).unwrap();
    let previous = q - qd * 1e-3;
    let fk_options = FkOptions::default();
    let mut s = 0.0;
    for _ in 0..n {
        s += match k.as_str() {
            "ik" => ik(black_box(&m), black_box(&q)).unwrap()[0],
            "jinv" => {
                lengths_and_jacobian_inv(black_box(&m), black_box(&q))
                    .unwrap()
                    .1[0]
            }
            "fk" => {
                fk(black_box(&m), &l, black_box(&previous), &fk_options)
                    .unwrap()
                    .q[0]
            }
            "fd" => forward_dynamics(black_box(&m), &q, &qd, &force, f).unwrap()[0],
            "fdf" => {
                forward_dynamics(black_box(&m), &q, &qd, &force, JointModel::Coulomb).unwrap()[0]
            }
            "id" => inverse_dynamics(black_box(&m), &q, &qd, &qdd, f).unwrap()[0],
            "idf" => {
                inverse_dynamics(black_box(&m), &q, &qd, &qdd, JointModel::Coulomb).unwrap()[0]
            }
            "idd" => {
                hexa_core::dynamics::inverse_dynamics_derivatives(black_box(&m), &q, &qd, &qdd)
                    .unwrap()
                    .f[0]
            }
            "lin" => {
                hexa_core::drives::linearize::linearize(black_box(&m), &x, &v, f)
                    .unwrap()
                    .a[0]
            }
            "sd" => state_derivative(black_box(&m), &x, &v, f).unwrap()[0],
            _ => {
                let mut y = x;
                rk4_step(black_box(&m), &mut y, 0.0, 1e-4, f, &mut |_, _| Ok(v)).unwrap();
                y[0]
            }
        };
    }
    println!("{s}");
}
