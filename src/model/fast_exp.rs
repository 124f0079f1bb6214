//! A branch-free exponential for the hot loops, written so the compiler vectorises it.
//!
//! Cody–Waite range reduction x = k·ln 2 + r with |r| ≤ ln 2 / 2, a degree-12 Taylor polynomial
//! for e^r (truncation error below 2e-16 relative), and 2^k assembled from the exponent bits.
//! Inputs below −708 return e^−708 (tiny but normal, so later divisions stay finite); the callers
//! only pass shifted values x ≤ 0 and check separately that nothing that small matters.

pub(crate) const LOG2E: f64 = std::f64::consts::LOG2_E;
pub(crate) const LN2_HI: f64 = 6.931_471_803_691_238e-1;
pub(crate) const LN2_LO: f64 = 1.908_214_929_270_587_7e-10;
/// 1.5·2^52: adding it rounds to an integer held in the low mantissa bits.
pub(crate) const ROUNDER: f64 = 6_755_399_441_055_744.0;
/// The Taylor coefficients 1/12!, 1/11!, …, 1/1!, 1/0!, highest first (Horner's order).
pub(crate) const COEFFICIENTS: [f64; 13] = [
    1.0 / 479_001_600.0,
    1.0 / 39_916_800.0,
    1.0 / 3_628_800.0,
    1.0 / 362_880.0,
    1.0 / 40_320.0,
    1.0 / 5_040.0,
    1.0 / 720.0,
    1.0 / 120.0,
    1.0 / 24.0,
    1.0 / 6.0,
    0.5,
    1.0,
    1.0,
];

/// e^x for x ≤ 0 (larger x are clamped to 0).
#[inline(always)]
pub fn exp_nonpositive(x: f64) -> f64 {
    let x = x.clamp(-708.0, 0.0);
    let t = x * LOG2E + ROUNDER;
    let k = t - ROUNDER;
    let r = (x - k * LN2_HI) - k * LN2_LO;
    let mut p = COEFFICIENTS[0];
    for c in &COEFFICIENTS[1..] {
        p = p * r + c;
    }
    // The low bits of t hold k; move k + 1023 into the exponent field.
    let scale = f64::from_bits(t.to_bits().wrapping_add(1023) << 52);
    p * scale
}

/// Replaces every value x of `xs` (all ≤ 0) by e^x, bit for bit as [`exp_nonpositive`], in
/// the widest vectors the processor has ([`crate::simd::exp_nonpositive_in_place`]).
#[inline(always)]
pub fn exp_nonpositive_in_place(xs: &mut [f64]) {
    crate::simd::exp_nonpositive_in_place(xs)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_the_standard_exponential() {
        let mut worst: f64 = 0.0;
        let mut x = -707.0;
        while x <= 0.0 {
            let rel = (exp_nonpositive(x) - x.exp()).abs() / x.exp();
            worst = worst.max(rel);
            x += 0.0137;
        }
        assert!(worst < 1e-14, "worst relative error {worst}");
        assert_eq!(exp_nonpositive(0.0), 1.0);
        assert!(exp_nonpositive(-1e9) > 0.0);
    }

    #[test]
    fn the_vectorised_exponential_gives_the_same_bits() {
        // The clamped ends, −0 and NaN included.
        let all: Vec<f64> = (0..153)
            .map(|i| -(i as f64).powf(1.9) * 0.37)
            .chain([0.0, -0.0, -708.0, -709.5, -1e9, 3.0, f64::NAN])
            .collect();
        let levels = crate::simd::Level::available();
        // Whole passes of 48 (AVX2) or 96 (AVX-512) values, half passes and padded rests.
        for len in [
            0,
            1,
            7,
            23,
            24,
            25,
            47,
            48,
            49,
            95,
            96,
            97,
            120,
            144,
            145,
            all.len(),
        ] {
            let xs = &all[all.len() - len..];
            for &level in &levels {
                let mut fast = xs.to_vec();
                crate::simd::exp_nonpositive_in_place_at(level, &mut fast);
                for (x, e) in xs.iter().zip(&fast) {
                    let want = exp_nonpositive(*x).to_bits();
                    assert_eq!(e.to_bits(), want, "{level:?}, length {len}, x = {x}");
                }
            }
        }
        if levels.len() < 3 {
            eprintln!("only {levels:?} here: the wider copies were not compared");
        }
    }
}
