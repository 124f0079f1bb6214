//! Runs the hot kernels compiled for AVX2 where the processor has it.
//!
//! The build targets baseline x86-64 (SSE2: two doubles per instruction), so the binary runs on
//! any x86-64 machine. [`fast`] runs a [`Kernel`] from inside a function compiled with AVX2
//! enabled (four doubles per instruction); the kernel is inlined there, so it is compiled for
//! AVX2 too. FMA is deliberately not enabled: every operation stays a separately
//! rounded multiply or add in the same order, so results are bit-for-bit those of the baseline
//! code (tested), and every seeded number stays what it was.
//!
//! This is the crate's only `unsafe`: calling an AVX2 function is sound only on a processor
//! that has AVX2, which is checked (once, then cached by std) just before.
#![allow(unsafe_code)]

/// Whether [`fast`] takes the AVX2 path on this machine.
pub fn avx2() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx2")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// A hot loop with its arguments, run by [`fast`]. `run` must be `#[inline(always)]`, so that
/// it is compiled inside the AVX2 function that calls it (a closure would be compiled apart).
pub trait Kernel {
    /// What the loop returns.
    type Output;
    /// Runs the loop.
    fn run(self) -> Self::Output;
}

/// `kernel.run()`, compiled for AVX2 where the processor has it, else as built.
#[inline(always)]
pub fn fast<K: Kernel>(kernel: K) -> K::Output {
    #[cfg(target_arch = "x86_64")]
    {
        if avx2() {
            // SAFETY: the processor has AVX2, checked just above.
            return unsafe { with_avx2(kernel) };
        }
    }
    kernel.run()
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn with_avx2<K: Kernel>(kernel: K) -> K::Output {
    kernel.run()
}
