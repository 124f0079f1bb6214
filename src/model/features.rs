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

    /// Unit directions of feature space along which every item has the same value, such as
    /// the sum of a one-hot group's columns or a constant column. A reward's component along
    /// them adds the same amount to every item, so no ranking says anything about it: the
    /// posterior there stays the prior. They are the eigenvectors of the centred features'
    /// scatter matrix whose eigenvalues are below `1e-9` of the largest, each signed so that
    /// its largest entry is positive.
    pub fn blind_directions(&self) -> Vec<Vec<f64>> {
        let (n, d) = (self.n, self.d);
        if n == 0 || d == 0 {
            return Vec::new();
        }
        let mut mean = vec![0.0; d];
        for i in 0..n {
            for (m, &x) in mean.iter_mut().zip(self.row(i)) {
                *m += x / n as f64;
            }
        }
        let mut scatter = nalgebra::DMatrix::<f64>::zeros(d, d);
        let mut centred = vec![0.0; d];
        for i in 0..n {
            for ((c, &x), &m) in centred.iter_mut().zip(self.row(i)).zip(&mean) {
                *c = x - m;
            }
            for a in 0..d {
                for b in a..d {
                    scatter[(a, b)] += centred[a] * centred[b];
                }
            }
        }
        for a in 0..d {
            for b in 0..a {
                scatter[(a, b)] = scatter[(b, a)];
            }
        }
        let eigen = nalgebra::SymmetricEigen::new(scatter);
        let largest = eigen.eigenvalues.iter().copied().fold(0.0, f64::max);
        let mut blind: Vec<(f64, Vec<f64>)> = eigen
            .eigenvalues
            .iter()
            .enumerate()
            .filter(|&(_, &value)| value <= 1e-9 * largest)
            .map(|(k, &value)| {
                let mut u: Vec<f64> = eigen.eigenvectors.column(k).iter().copied().collect();
                let peak = u
                    .iter()
                    .copied()
                    .fold(0.0, |a: f64, b| if b.abs() > a.abs() { b } else { a });
                if peak < 0.0 {
                    u.iter_mut().for_each(|x| *x = -*x);
                }
                (value, u)
            })
            .collect();
        blind.sort_by(|a, b| a.0.total_cmp(&b.0));
        blind.into_iter().map(|(_, u)| u).collect()
    }
}

/// The dot product of two equally long slices.
#[inline]
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// A query and its answer: `ranking` lists items of `query` best first. A full answer ranks all
/// K items (or K − 1, the last being implied); a top-k answer ranks only the first k. `ties`
/// marks ranked items as equally good as the one before them: position p in `ties` means
/// `ranking[p]` shares the tier of `ranking[p − 1]`. The likelihood of a tied answer is the sum
/// over every order within its tiers.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Answer {
    /// Item indices shown together.
    pub query: Vec<usize>,
    /// Item indices, best first; a prefix of a full ranking of `query`.
    pub ranking: Vec<usize>,
    /// Positions in `ranking` tied with the position before (empty: a strict ranking).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub ties: Vec<usize>,
}

/// Orders within the tiers of one answer are enumerated up to this many (a tier of 6 has 720).
pub const MAX_TIED_ORDERS: usize = 720;

impl Answer {
    /// A strict answer (no ties).
    pub fn strict(query: Vec<usize>, ranking: Vec<usize>) -> Answer {
        Answer {
            query,
            ranking,
            ties: Vec::new(),
        }
    }

    /// The items in the order the likelihood consumes them: ranked items best first, then the
    /// unranked rest in query order.
    pub fn ordered_items(&self) -> Vec<usize> {
        let mut items = self.ranking.clone();
        items.extend(self.query.iter().filter(|q| !self.ranking.contains(q)));
        items
    }

    /// How many Plackett–Luce factors the answer contributes (the last place carries none, and
    /// neither does a last tier that holds every item left: see [`Self::closing_tier`]).
    pub fn factors(&self) -> usize {
        let ranked = self.ranking.len().min(self.query.len().saturating_sub(1));
        self.closing_tier()
            .map_or(ranked, |start| ranked.min(start))
    }

    /// The first position of a tied last tier that holds every item not placed before it. Its
    /// orders' probabilities sum to 1 (some order of what is left always follows), so such an
    /// answer is the top-k answer of the places before that tier: exact, and a fully tied
    /// answer costs one order instead of K!.
    pub fn closing_tier(&self) -> Option<usize> {
        let &(start, len) = self.tiers().last()?;
        (len > 1 && start + len == self.query.len()).then_some(start)
    }

    /// The tied tiers whose orders the likelihood sums over: every tier of two or more but a
    /// [`Self::closing_tier`].
    fn enumerated_tiers(&self) -> Vec<(usize, usize)> {
        let closing = self.closing_tier();
        self.tiers()
            .into_iter()
            .filter(|&(start, len)| len > 1 && Some(start) != closing)
            .collect()
    }

    /// The tiers of the ranking as (start, length) runs of positions.
    pub fn tiers(&self) -> Vec<(usize, usize)> {
        let mut tiers: Vec<(usize, usize)> = Vec::new();
        for p in 0..self.ranking.len() {
            match tiers.last_mut() {
                Some((_, len)) if p > 0 && self.ties.contains(&p) => *len += 1,
                _ => tiers.push((p, 1)),
            }
        }
        tiers
    }

    /// Every strict order of the items this answer stands for, as [`Self::ordered_items`] lists:
    /// one for a strict answer, the product of the tiers' factorials for a tied one (leaving
    /// out a [`Self::closing_tier`], whose factors [`Self::factors`] drops).
    pub fn orders(&self) -> Vec<Vec<usize>> {
        let base = self.ordered_items();
        let mut orders = vec![base];
        for (start, len) in self.enumerated_tiers() {
            let mut next = Vec::new();
            for order in &orders {
                for perm in permutations(&order[start..start + len]) {
                    let mut o = order.clone();
                    o[start..start + len].copy_from_slice(&perm);
                    next.push(o);
                }
            }
            orders = next;
        }
        orders
    }

    /// Checks `ties`: positions within the ranking, after the first, each once, and few enough
    /// orders to enumerate (a [`Self::closing_tier`] needs none).
    pub fn check_ties(&self) -> std::result::Result<(), String> {
        for (i, &p) in self.ties.iter().enumerate() {
            if p == 0 || p >= self.ranking.len() {
                return Err(match self.ranking.len() {
                    0 | 1 => format!("tie position {p}: a ranking of fewer than two has no ties"),
                    n => format!(
                        "tie position {p} is not a ranked place after the first (1 to {})",
                        n - 1
                    ),
                });
            }
            if self.ties[..i].contains(&p) {
                return Err(format!("tie position {p} is listed twice"));
            }
        }
        let orders: usize = self
            .enumerated_tiers()
            .iter()
            .map(|&(_, len)| (1..=len).product::<usize>())
            .product();
        if orders > MAX_TIED_ORDERS {
            return Err(format!(
                "ties stand for {orders} orders, more than {MAX_TIED_ORDERS}"
            ));
        }
        Ok(())
    }
}

/// Every permutation of `items`, in no particular order.
pub(crate) fn permutations(items: &[usize]) -> Vec<Vec<usize>> {
    if items.len() <= 1 {
        return vec![items.to_vec()];
    }
    let mut out = Vec::new();
    for i in 0..items.len() {
        let mut rest = items.to_vec();
        let first = rest.remove(i);
        for mut p in permutations(&rest) {
            p.insert(0, first);
            out.push(p);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_one_hot_group_is_a_blind_direction() {
        // Columns 0..3 one-hot (exactly one is 1), column 3 free: only (1, 1, 1, 0)/√3 is blind.
        let rows: Vec<Vec<f64>> = (0..12)
            .map(|i| {
                let mut row = vec![0.0; 4];
                row[i % 3] = 1.0;
                row[3] = (i * i % 7) as f64;
                row
            })
            .collect();
        let blind = Features::from_rows(&rows).blind_directions();
        assert_eq!(blind.len(), 1, "{blind:?}");
        let third = 1.0 / 3f64.sqrt();
        for (got, want) in blind[0].iter().zip([third, third, third, 0.0]) {
            assert!((got - want).abs() < 1e-9, "{:?}", blind[0]);
        }
    }

    #[test]
    fn a_closing_tier_is_not_enumerated() {
        let tied = |ranking: Vec<usize>, ties: Vec<usize>| Answer {
            query: (0..6).collect(),
            ranking,
            ties,
        };
        let all = tied(vec![3, 1, 4, 0, 5, 2], vec![1, 2, 3, 4, 5]);
        assert_eq!((all.factors(), all.orders().len()), (0, 1));
        // 3 = 1, then 4, then the last three tied: 2 orders of a top-3 answer.
        let tail = tied(vec![3, 1, 4, 0, 5, 2], vec![1, 4, 5]);
        assert_eq!((tail.closing_tier(), tail.factors()), (Some(3), 3));
        assert_eq!(tail.orders().len(), 2);
        // The sixth place implied, so the tied fourth and fifth still come before it.
        let open = tied(vec![2, 4, 1, 3, 0], vec![4]);
        assert_eq!(
            (open.closing_tier(), open.factors(), open.orders().len()),
            (None, 5, 2)
        );
        // A top-3 answer's tied places come before the unranked rest.
        let top = tied(vec![5, 0, 1], vec![1, 2]);
        assert_eq!(
            (top.closing_tier(), top.factors(), top.orders().len()),
            (None, 3, 6)
        );
    }

    #[test]
    fn independent_and_constant_columns() {
        let rows: Vec<Vec<f64>> = (0..10)
            .map(|i| vec![i as f64, (i * i % 5) as f64, 2.5])
            .collect();
        let blind = Features::from_rows(&rows).blind_directions();
        assert_eq!(blind.len(), 1, "only the constant column: {blind:?}");
        assert!((blind[0][2] - 1.0).abs() < 1e-9, "{:?}", blind[0]);
        let free: Vec<Vec<f64>> = (0..10)
            .map(|i| vec![i as f64, (i * i % 5) as f64])
            .collect();
        assert!(Features::from_rows(&free).blind_directions().is_empty());
    }
}
