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

/// e^x of every value of `xs` (all ≤ 0), bit for bit as
/// [`crate::model::exp_nonpositive`]: the same operations in the same order, four vectors of
/// four at a time, so that four independent polynomial chains are in flight (the compiler's own
/// loop keeps one, and waits on its latency). `None` where the processor lacks AVX2.
pub fn exp_nonpositive_in_place(xs: &mut [f64]) -> Option<()> {
    #[cfg(target_arch = "x86_64")]
    {
        if avx2() {
            // SAFETY: the processor has AVX2, checked just above.
            unsafe { exp_avx2::in_place(xs) };
            return Some(());
        }
    }
    let _ = xs;
    None
}

#[cfg(target_arch = "x86_64")]
mod exp_avx2 {
    use std::arch::x86_64::*;

    use crate::model::fast_exp::{COEFFICIENTS, LN2_HI, LN2_LO, LOG2E, ROUNDER};

    /// Four vectors: 16 values.
    const BLOCK: usize = 16;

    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn in_place(xs: &mut [f64]) {
        // No closures below: they would not inherit the target feature.
        let mut blocks = xs.chunks_exact_mut(BLOCK);
        for block in &mut blocks {
            let ptr = block.as_mut_ptr();
            let mut x = [_mm256_setzero_pd(); 4];
            for (j, v) in x.iter_mut().enumerate() {
                // SAFETY: the block holds 16 values; unaligned loads and stores.
                *v = unsafe { _mm256_loadu_pd(ptr.add(4 * j)) };
            }
            let e = exp4(x);
            for (j, v) in e.into_iter().enumerate() {
                unsafe { _mm256_storeu_pd(ptr.add(4 * j), v) };
            }
        }
        for x in blocks.into_remainder() {
            *x = crate::model::exp_nonpositive(*x);
        }
    }

    /// The exponential of four vectors, each step applied to all four before the next.
    #[inline]
    #[target_feature(enable = "avx2")]
    fn exp4(x: [__m256d; 4]) -> [__m256d; 4] {
        let (lo, hi) = (_mm256_set1_pd(-708.0), _mm256_set1_pd(0.0));
        let (log2e, rounder) = (_mm256_set1_pd(LOG2E), _mm256_set1_pd(ROUNDER));
        let (ln2_hi, ln2_lo) = (_mm256_set1_pd(LN2_HI), _mm256_set1_pd(LN2_LO));
        let (mut t, mut r) = ([_mm256_setzero_pd(); 4], [_mm256_setzero_pd(); 4]);
        for j in 0..4 {
            // f64::clamp keeps NaN; max and min return their second operand when either is NaN.
            let v = _mm256_min_pd(hi, _mm256_max_pd(lo, x[j]));
            t[j] = _mm256_add_pd(_mm256_mul_pd(v, log2e), rounder);
            let k = _mm256_sub_pd(t[j], rounder);
            let a = _mm256_sub_pd(v, _mm256_mul_pd(k, ln2_hi));
            r[j] = _mm256_sub_pd(a, _mm256_mul_pd(k, ln2_lo));
        }
        let mut p = [_mm256_set1_pd(COEFFICIENTS[0]); 4];
        for &c in &COEFFICIENTS[1..] {
            let c = _mm256_set1_pd(c);
            for j in 0..4 {
                p[j] = _mm256_add_pd(_mm256_mul_pd(p[j], r[j]), c);
            }
        }
        let bias = _mm256_set1_epi64x(1023);
        let mut out = [_mm256_setzero_pd(); 4];
        for j in 0..4 {
            let bits = _mm256_slli_epi64::<52>(_mm256_add_epi64(_mm256_castpd_si256(t[j]), bias));
            out[j] = _mm256_mul_pd(p[j], _mm256_castsi256_pd(bits));
        }
        out
    }
}
