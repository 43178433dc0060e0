//! Running a kernel on the widest instruction set the CPU has, chosen at run time.
//!
//! The frictionless derivative pass carries 12 derivatives on every dual operation: six SSE2
//! operations, or three AVX2 ones. A library cannot be built for AVX2 alone (the same wheel
//! and staticlib run on x86-64 CPUs without it), so with the `dispatch` feature (on by
//! default) a kernel is compiled twice, for the x86-64 baseline and for x86-64-v3 (AVX2, FMA,
//! BMI), and `widest` runs the copy the CPU and the OS can execute (std's feature detection,
//! which also checks that the OS saves the AVX registers), detected once. The `pulp` crate
//! does the detection and the call into the wide copy, the `unsafe` part, which this crate
//! forbids itself. Neither copy contracts `a b + c` into a fused multiply-add (Rust does not,
//! without being asked) nor reorders a sum, so both give the same bits
//! (`dynamics::derivatives` tests it); only the time differs. Without the feature, or on
//! another target than x86-64, `widest` is a plain call.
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
    #[cfg(all(feature = "dispatch", target_arch = "x86_64"))]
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
    #[cfg(not(all(feature = "dispatch", target_arch = "x86_64")))]
    {
        kernel.run()
    }
}

/// The instruction set the derivative passes run on, on this CPU: `"x86-64-v3"` (AVX2, FMA) or
/// `"baseline"` (the target's own; always so without the `dispatch` feature).
pub fn instruction_set() -> &'static str {
    #[cfg(all(feature = "dispatch", target_arch = "x86_64"))]
    if pulp::x86::V3::is_available() {
        return "x86-64-v3";
    }
    "baseline"
}
