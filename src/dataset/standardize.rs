//! Per-column z-scores over the whole set. The statistics are kept, and stored in
//! sessions, so a session always sees the same feature space.

use serde::{Deserialize, Serialize};

/// Column means and standard deviations (population form).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Standardizer {
    /// Mean of each column.
    pub mean: Vec<f64>,
    /// Standard deviation of each column; 0 marks a constant column, which maps to 0.
    pub std: Vec<f64>,
}

impl Standardizer {
    /// Fits the statistics of `rows` (all of equal length). Columns whose squares would
    /// overflow (values beyond about 1e154) are fitted on values scaled by their largest
    /// magnitude, so every statistic of finite values is finite.
    pub fn fit(rows: &[Vec<f64>]) -> Self {
        Self::fit_rows(rows.len(), |i| &rows[i])
    }

    /// [`Standardizer::fit`] on `n` rows read through `row`, so a large set is fitted without a
    /// copy of its rows.
    pub fn fit_rows<'a>(n: usize, row: impl Fn(usize) -> &'a [f64]) -> Self {
        let d = if n == 0 { 0 } else { row(0).len() };
        let (mut mean, mut std) = (Vec::with_capacity(d), Vec::with_capacity(d));
        for f in 0..d {
            let column = || (0..n).map(|i| row(i)[f]);
            let (mut m, mut s) = moments(column(), 1.0);
            if !(m.is_finite() && s.is_finite()) {
                let scale = column().fold(0.0f64, |a, x| a.max(x.abs()));
                if scale.is_finite() && scale > 0.0 {
                    (m, s) = moments(column(), scale);
                }
            }
            // Treat spreads at rounding level as a constant column.
            if s <= 1e-12 * m.abs().max(1.0) {
                s = 0.0;
            }
            mean.push(m);
            std.push(s);
        }
        Standardizer { mean, std }
    }

    /// The z-scores of one raw row.
    pub fn apply(&self, raw: &[f64]) -> Vec<f64> {
        raw.iter()
            .zip(&self.mean)
            .zip(&self.std)
            .map(|((x, m), s)| match (*s > 0.0, x - m) {
                (false, _) => 0.0,
                (true, diff) if diff.is_finite() => diff / s,
                // x and m far apart near the end of the f64 range.
                (true, _) => x / s - m / s,
            })
            .collect()
    }
}

/// Population mean and standard deviation of `values`, computed on `values / scale` and scaled
/// back (scale 1 is the plain computation).
fn moments(values: impl Iterator<Item = f64> + Clone, scale: f64) -> (f64, f64) {
    let n = values.clone().count().max(1) as f64;
    let mean = values.clone().map(|x| x / scale / n).sum::<f64>();
    let var = values
        .map(|x| {
            let c = x / scale - mean;
            c * c / n
        })
        .sum::<f64>();
    (mean * scale, var.sqrt() * scale)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn z_scores_and_constant_columns() {
        let rows = vec![vec![1.0, 5.0], vec![3.0, 5.0]];
        let s = Standardizer::fit(&rows);
        assert_eq!(s.mean, vec![2.0, 5.0]);
        assert_eq!(s.std, vec![1.0, 0.0]);
        assert_eq!(s.apply(&rows[0]), vec![-1.0, 0.0]);
        assert_eq!(s.apply(&rows[1]), vec![1.0, 0.0]);
    }

    #[test]
    fn huge_finite_values_give_finite_statistics() {
        let rows = vec![vec![2e154, 1.0], vec![-2e154, 2.0], vec![1.7e308, 3.0]];
        let s = Standardizer::fit(&rows);
        assert!(s.mean.iter().chain(&s.std).all(|v| v.is_finite()), "{s:?}");
        assert!(s.std[0] > 0.0);
        for r in &rows {
            assert!(s.apply(r).iter().all(|z| z.is_finite()), "{:?}", s.apply(r));
        }
        // Ordinary columns keep the plain computation.
        assert_eq!(s.mean[1], 2.0);
    }
}
