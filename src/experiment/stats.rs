//! Summary statistics and the paired-sample t-test.

use statrs::distribution::{ContinuousCDF, StudentsT};

/// The arithmetic mean (NaN for an empty slice).
pub fn mean(xs: &[f64]) -> f64 {
    xs.iter().sum::<f64>() / xs.len() as f64
}

/// The sample standard deviation (n − 1 in the denominator; 0 for fewer than 2 values).
pub fn std_dev(xs: &[f64]) -> f64 {
    if xs.len() < 2 {
        return 0.0;
    }
    let m = mean(xs);
    (xs.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (xs.len() - 1) as f64).sqrt()
}

/// The standard error of the mean.
pub fn std_err(xs: &[f64]) -> f64 {
    std_dev(xs) / (xs.len() as f64).sqrt()
}

/// The median (NaN for an empty slice).
pub fn median(xs: &[f64]) -> f64 {
    quantile(xs, 0.5)
}

/// The q-quantile by linear interpolation between order statistics.
pub fn quantile(xs: &[f64], q: f64) -> f64 {
    if xs.is_empty() {
        return f64::NAN;
    }
    let mut v = xs.to_vec();
    v.sort_by(f64::total_cmp);
    let pos = q.clamp(0.0, 1.0) * (v.len() - 1) as f64;
    let lo = pos.floor() as usize;
    let hi = pos.ceil() as usize;
    v[lo] + (v[hi] - v[lo]) * (pos - lo as f64)
}

/// A p-value for tables, in scientific notation; a tail smaller than the smallest f64 is shown
/// as that bound rather than as 0.
pub fn format_p(p: f64) -> String {
    if p == 0.0 {
        "< 1e-307".to_string()
    } else {
        format!("{p:.3e}")
    }
}

/// A paired t-test result.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TTest {
    /// Mean of the differences a − b.
    pub mean_difference: f64,
    /// The t statistic.
    pub t: f64,
    /// Degrees of freedom (pairs − 1).
    pub df: usize,
    /// The two-sided p-value.
    pub p: f64,
}

/// The two-sided paired-sample t-test of `a` against `b` (equal lengths, at least 2 pairs).
pub fn paired_t_test(a: &[f64], b: &[f64]) -> Option<TTest> {
    if a.len() != b.len() || a.len() < 2 {
        return None;
    }
    let diffs: Vec<f64> = a.iter().zip(b).map(|(x, y)| x - y).collect();
    let m = mean(&diffs);
    let se = std_err(&diffs);
    let df = diffs.len() - 1;
    if se == 0.0 {
        let p = if m == 0.0 { 1.0 } else { 0.0 };
        return Some(TTest {
            mean_difference: m,
            t: if m == 0.0 {
                0.0
            } else {
                m.signum() * f64::INFINITY
            },
            df,
            p,
        });
    }
    let t = m / se;
    let dist = StudentsT::new(0.0, 1.0, df as f64).ok()?;
    // The survival function keeps its precision far into the tail, where 1 − cdf is 0.
    let p = (2.0 * dist.sf(t.abs())).clamp(0.0, 1.0);
    Some(TTest {
        mean_difference: m,
        t,
        df,
        p,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn t_test_matches_a_hand_computed_value() {
        // Differences 1, 2, 3, 4: mean 2.5, sd 1.29099, se 0.645497, t = 3.872983, df 3.
        let a = [2.0, 4.0, 6.0, 8.0];
        let b = [1.0, 2.0, 3.0, 4.0];
        let r = paired_t_test(&a, &b).unwrap();
        assert!((r.t - 3.872983346).abs() < 1e-6);
        assert_eq!(r.df, 3);
        // Two-sided p for t = 3.873 with 3 df is 0.03047 (t tables).
        assert!((r.p - 0.030466).abs() < 1e-4, "{}", r.p);
    }

    #[test]
    fn tiny_p_values_are_not_rounded_to_zero() {
        // 40 pairs with differences 1 ± 0.01: t ≈ 1e3, p far below 1e-16.
        let a: Vec<f64> = (0..40)
            .map(|i| 1.0 + 0.01 * ((i % 3) as f64 - 1.0))
            .collect();
        let b = vec![0.0; 40];
        let r = paired_t_test(&a, &b).unwrap();
        assert!(r.p > 0.0 && r.p < 1e-30, "{}", r.p);
        assert!(format_p(r.p).contains("e-"), "{}", format_p(r.p));
    }

    #[test]
    fn quantiles() {
        let xs = [4.0, 1.0, 3.0, 2.0];
        assert_eq!(median(&xs), 2.5);
        assert_eq!(quantile(&xs, 0.0), 1.0);
        assert_eq!(quantile(&xs, 1.0), 4.0);
        assert!((std_err(&[1.0, 2.0, 3.0]) - (1.0f64 / 3.0).sqrt()).abs() < 1e-12);
    }
}
