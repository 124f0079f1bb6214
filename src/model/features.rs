//! The feature matrix the model sees, and an answered query.

use serde::{Deserialize, Serialize};

/// A row-major `n × d` matrix of (standardised) trajectory features.
#[derive(Debug, Clone, PartialEq)]
pub struct Features {
    n: usize,
    d: usize,
    data: Vec<f64>,
}

impl Features {
    /// Wraps `data` (row-major, `n * d` values).
    ///
    /// # Panics
    /// If `data.len() != n * d`; callers build it from validated datasets.
    pub fn new(n: usize, d: usize, data: Vec<f64>) -> Self {
        assert_eq!(data.len(), n * d, "feature matrix must hold n*d values");
        Features { n, d, data }
    }

    /// Builds the matrix from rows of equal length.
    pub fn from_rows(rows: &[Vec<f64>]) -> Self {
        let d = rows.first().map_or(0, Vec::len);
        let data: Vec<f64> = rows.iter().flat_map(|r| r.iter().copied()).collect();
        Features::new(rows.len(), d, data)
    }

    /// Number of items.
    pub fn n(&self) -> usize {
        self.n
    }

    /// Number of features per item.
    pub fn d(&self) -> usize {
        self.d
    }

    /// The features of item `i`.
    #[inline]
    pub fn row(&self, i: usize) -> &[f64] {
        &self.data[i * self.d..(i + 1) * self.d]
    }

    /// The reward ωᵀφ(ξ_i).
    #[inline]
    pub fn reward(&self, i: usize, omega: &[f64]) -> f64 {
        dot(self.row(i), omega)
    }
}

/// The dot product of two equally long slices.
#[inline]
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// A query and its answer: `ranking` lists items of `query` best first. A full answer ranks all
/// K items (or K − 1, the last being implied); a top-k answer ranks only the first k.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Answer {
    /// Item indices shown together.
    pub query: Vec<usize>,
    /// Item indices, best first; a prefix of a full ranking of `query`.
    pub ranking: Vec<usize>,
}

impl Answer {
    /// The items in the order the likelihood consumes them: ranked items best first, then the
    /// unranked rest in query order.
    pub fn ordered_items(&self) -> Vec<usize> {
        let mut items = self.ranking.clone();
        items.extend(self.query.iter().filter(|q| !self.ranking.contains(q)));
        items
    }

    /// How many Plackett–Luce factors the answer contributes (the last place carries none).
    pub fn factors(&self) -> usize {
        self.ranking.len().min(self.query.len().saturating_sub(1))
    }
}
