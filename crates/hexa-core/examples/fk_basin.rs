//! Basins of convergence of the two forward-kinematics iterations.
//!
//! For random poses near home (±0.2 m, ±0.2 rad) and random guesses at distance d from them
//! (a uniformly random direction in (X, Y, Z, phi, theta, psi) space, metres and radians
//! alike), counts the fraction of runs that converge (tol 1e-10, 50 iterations) *to the true
//! pose* (within 1e-8), for plain Newton and for the damped, step-limited variant.
//!
//! `cargo run --release -p hexa-core --example fk_basin [trials] [max_step]`

use hexa_core::fk::{fk, FkMethod, FkOptions};
use hexa_core::kinematics::ik;
use hexa_core::{JointCode, Machine, Vector6};

/// SplitMix64: a few lines of well-known, reproducible pseudo-randomness.
struct Rng(u64);
impl Rng {
    fn next_f64(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn normal(&mut self) -> f64 {
        let (u, v) = (self.next_f64().max(1e-300), self.next_f64());
        (-2.0 * u.ln()).sqrt() * (2.0 * core::f64::consts::PI * v).cos()
    }
}

fn main() {
    let trials: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(2000);
    let max_step: f64 = std::env::args()
        .nth(2)
        .and_then(|s| s.parse().ok())
        .unwrap_or(FkOptions::default().max_step);
    let m = Machine::ingersoll(JointCode::SS);
    let home = Vector6::new(0.0, 0.3, 0.0, 0.0, -core::f64::consts::FRAC_PI_2, 0.0);
    let distances = [0.05, 0.1, 0.2, 0.3, 0.5, 0.75, 1.0, 1.5, 2.0];
    println!("trials per distance: {trials}, damped max_step {max_step}");
    println!("| d | Newton converged | damped converged | Newton mean iters | damped mean iters |");
    println!("|---|---|---|---|---|");
    let mut rng = Rng(20261215);
    for &d in &distances {
        let (mut ok_n, mut ok_d, mut it_n, mut it_d) = (0usize, 0usize, 0usize, 0usize);
        for _ in 0..trials {
            // ±0.2 m in X, Y, Z and ±0.2 rad in the angles.
            let q = home + Vector6::from_fn(|_, _| (rng.next_f64() * 2.0 - 1.0) * 0.2);
            let dir = Vector6::from_fn(|_, _| rng.normal()).normalize();
            let guess = q + dir * d;
            let Ok(l) = ik(&m, &q) else { continue };
            for (method, ok, it) in [
                (FkMethod::Newton, &mut ok_n, &mut it_n),
                (FkMethod::Damped, &mut ok_d, &mut it_d),
            ] {
                let opts = FkOptions {
                    method,
                    max_step,
                    ..FkOptions::default()
                };
                if let Ok(r) = fk(&m, &l, &guess, &opts) {
                    if r.converged && (r.q - q).amax() < 1e-8 {
                        *ok += 1;
                        *it += r.iterations;
                    }
                }
            }
        }
        let pct = |k: usize| 100.0 * k as f64 / trials as f64;
        let mean = |it: usize, k: usize| {
            if k > 0 {
                it as f64 / k as f64
            } else {
                f64::NAN
            }
        };
        println!(
            "| {d} | {:.1} % | {:.1} % | {:.2} | {:.2} |",
            pct(ok_n),
            pct(ok_d),
            mean(it_n, ok_n),
            mean(it_d, ok_d)
        );
    }
}
