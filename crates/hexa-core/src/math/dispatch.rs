//! Running a kernel on the widest instruction set the CPU has, chosen at run time.
//!
//! The derivative passes carry 12 or 18 derivatives on every dual operation: six or nine
//! SSE2 operations, or three or five AVX2 ones. A library cannot be built for AVX2 alone
//! (the same wheel and staticlib run on older x86-64 CPUs), so with the `dispatch` feature
//! (on by default) a kernel is compiled twice, for the x86-64 baseline and for x86-64-v3
//! (AVX2, FMA, BMI), and `widest` runs the copy the CPU can execute, detected once (the
//! `pulp` crate, which holds the one `unsafe` call this needs). Neither copy contracts
//! `a b + c` into a fused multiply-add (Rust does not, without being asked), so both give the
//! same bits (`dynamics::derivatives` tests it); only the time differs. Without the feature,
//! or off x86-64, `widest` is a plain call.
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

/// A computation that [`widest`] compiles once per instruction set. Its `run` must be
/// `#[inline(always)]`, as must the functions it calls that should run wide: what is not
/// inlined into the wide copy runs as the baseline's code (correct, only slower).
pub(crate) trait Kernel {
    type Output;
    fn run(self) -> Self::Output;
}

/// `kernel.run()`, on the widest instruction set this CPU has (see the module doc).
#[inline(always)]
pub(crate) fn widest<K: Kernel>(kernel: K) -> K::Output {
    #[cfg(feature = "dispatch")]
    {
        struct Wide<K>(K);
        impl<K: Kernel> pulp::WithSimd for Wide<K> {
            type Output = K::Output;
            #[inline(always)]
            fn with_simd<S: pulp::Simd>(self, _: S) -> K::Output {
                self.0.run()
            }
        }
        pulp::Arch::new().dispatch(Wide(kernel))
    }
    #[cfg(not(feature = "dispatch"))]
    {
        kernel.run()
    }
}

/// The instruction set the derivative passes run on, on this CPU: `"x86-64-v3"` (AVX2, FMA) or
/// `"baseline"` (the target's own; always so without the `dispatch` feature).
pub fn instruction_set() -> &'static str {
    #[cfg(all(feature = "dispatch", any(target_arch = "x86", target_arch = "x86_64")))]
    if pulp::x86::V3::is_available() {
        return "x86-64-v3";
    }
    "baseline"
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Sum(f64, f64);
    impl Kernel for Sum {
        type Output = f64;
        #[inline(always)]
        fn run(self) -> f64 {
            self.0 + self.1
        }
    }

    #[test]
    fn the_kernel_runs_once_with_its_result() {
        assert_eq!(widest(Sum(0.1, 0.2)).to_bits(), (0.1f64 + 0.2).to_bits());
        assert!(["x86-64-v3", "baseline"].contains(&instruction_set()));
    }
}
