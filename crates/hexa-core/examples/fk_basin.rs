//! Basins of convergence of the forward-kinematics iterations, on the Ingersoll machine and
//! on the Z-up desk machine of `crates/hexa-core/machines/desk.toml` in two angle conventions.
//!
//! For random poses near home and random guesses at distance d from them (a uniformly random
//! direction in (X/s, Y/s, Z/s, a1, a2, a3) space, s the machine's length scale: 1 m for the
//! Ingersoll machine, 0.1 m for the desk machine), counts the fraction of runs that converge
//! (tol 1e-10, 50 iterations) *to the true pose*: position within 1e-8 m and rotation matrix
//! within 1e-8, whatever angles describe it. Methods: `newton` and `damped` iterate on the
//! pose (the default and its step-limited variant), `euler` is the paper's Newton–Raphson on
//! the Euler angles (eqs. 27–29).
//!
//! `cargo run --release -p hexa-core --example fk_basin [trials]`

use hexa_core::kinematics::fk::{fk, FkMethod, FkOptions};
use hexa_core::kinematics::inverse::{ik, rotation_at};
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
    fn uniform(&mut self) -> f64 {
        self.next_f64() * 2.0 - 1.0
    }
    fn normal(&mut self) -> f64 {
        let (u, v) = (self.next_f64().max(1e-300), self.next_f64());
        (-2.0 * u.ln()).sqrt() * (2.0 * core::f64::consts::PI * v).cos()
    }
}

const METHODS: [(FkMethod, &str); 3] = [
    (FkMethod::Newton, "newton"),
    (FkMethod::Damped, "damped"),
    (FkMethod::Euler, "euler"),
];

/// One basin table: `pose_spread` is the half-width of the random poses around home
/// (m for the position after scaling by `scale`, rad for the angles), `horizontal` the
/// share of poses that are exactly horizontal (rotation about the vertical only).
fn table(m: &Machine, scale: f64, pose_spread: f64, horizontal: f64, trials: usize) {
    let home = *m.home();
    let distances = [0.05, 0.1, 0.2, 0.3, 0.5, 0.75, 1.0, 1.5, 2.0];
    println!("| d | newton | damped | euler | euler singular | newton iters | damped iters | euler iters |");
    println!("|---|---|---|---|---|---|---|---|");
    let mut rng = Rng(20261215);
    let s = Vector6::new(scale, scale, scale, 1.0, 1.0, 1.0);
    for &d in &distances {
        let mut ok = [0usize; 3];
        let mut iters = [0usize; 3];
        let mut singular = 0usize;
        let mut n = 0usize;
        while n < trials {
            let mut dq = Vector6::from_fn(|_, _| rng.uniform() * pose_spread).component_mul(&s);
            if rng.next_f64() < horizontal {
                // Horizontal: only the yaw differs from home's rotation. For a Z-up machine,
                // whose home rotation is the identity, a pure rotation about Z.
                let yaw = dq[5];
                let r = hexa_core::math::rotation::EulerSequence::parse("xyz")
                    .expect("xyz")
                    .rotation(&hexa_core::Vector3::new(0.0, 0.0, yaw));
                let rot = rotation_at(m, &home).expect("home") * r;
                let a = m
                    .orientation()
                    .angles(&rot, &home.fixed_rows::<3>(3).into_owned());
                dq.fixed_rows_mut::<3>(3)
                    .copy_from(&(a - home.fixed_rows::<3>(3)));
            }
            let q = home + dq;
            let Ok(l) = ik(m, &q) else { continue };
            n += 1;
            let dir = Vector6::from_fn(|_, _| rng.normal()).normalize();
            let guess = q + dir.component_mul(&s) * d;
            let truth = rotation_at(m, &q).expect("finite");
            for (k, (method, _)) in METHODS.iter().enumerate() {
                let opts = FkOptions {
                    method: *method,
                    ..FkOptions::default()
                };
                match fk(m, &l, &guess, &opts) {
                    Ok(r) => {
                        let dx = (r.q.fixed_rows::<3>(0) - q.fixed_rows::<3>(0)).amax();
                        if r.converged && dx < 1e-8 && (r.rot - truth).amax() < 1e-8 {
                            ok[k] += 1;
                            iters[k] += r.iterations;
                        }
                    }
                    Err(hexa_core::HexaError::Singular { .. }) if k == 2 => singular += 1,
                    Err(_) => {}
                }
            }
        }
        let pct = |k: usize| 100.0 * k as f64 / trials as f64;
        let mean = |k: usize| {
            if ok[k] > 0 {
                format!("{:.2}", iters[k] as f64 / ok[k] as f64)
            } else {
                "–".to_owned()
            }
        };
        println!(
            "| {d} | {:.1} % | {:.1} % | {:.1} % | {:.1} % | {} | {} | {} |",
            pct(ok[0]),
            pct(ok[1]),
            pct(ok[2]),
            pct(singular),
            mean(0),
            mean(1),
            mean(2)
        );
    }
}

fn main() {
    let trials: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(2000);
    println!(
        "trials per distance: {trials}; damped max_step {}",
        FkOptions::default().max_step
    );
    println!("\n### Ingersoll (Y up, z-x-z), poses home ± (0.2 m, 0.2 rad)\n");
    table(&Machine::ingersoll(JointCode::SS), 1.0, 0.2, 0.0, trials);
    let desk =
        Machine::from_toml_str(include_str!("../machines/desk.toml")).expect("machines/desk.toml");
    for seq in ["xyz", "ZXZ"] {
        let mut f = hexa_core::io::machine_file::MachineFile::from_machine(&desk);
        f.orientation = seq.to_owned();
        let m = f.to_machine().expect("desk machine");
        println!(
            "\n### Desk (Z up, {seq}), poses home ± (2 cm, 0.2 rad), a quarter of them exactly horizontal\n"
        );
        table(&m, 0.1, 0.2, 0.25, trials);
    }
}
