//! The paper's metrics (App. H): Hungarian-matched MSE of the reward weights, the log-likelihood
//! of the true expert's answers under the posterior predictive, and the area under a curve.

use rand::Rng;

use crate::inference::{mode_matching, Posterior};
use crate::model::{ln_mixture, Answer, Features, Params};
use crate::num::squared_distance;
use crate::query::{random_query, AskedQueries, Objective, ObjectiveKind};
use crate::Result;

/// Σ_m ‖ω*_m − ω̂_m‖² with modes matched by the Hungarian algorithm (App. H.1); for a unimodal
/// estimate, Σ_m ‖ω*_m − ω̂‖². `None` when the mode counts differ otherwise (not defined).
pub fn mse(truth: &Params, estimate: &Params) -> Option<f64> {
    if estimate.modes() == 1 {
        return Some(
            (0..truth.modes())
                .map(|m| squared_distance(truth.omega(m), estimate.omega(0)))
                .sum(),
        );
    }
    if estimate.modes() != truth.modes() {
        return None;
    }
    Some(
        mode_matching(truth, estimate)
            .iter()
            .enumerate()
            .map(|(i, &j)| squared_distance(truth.omega(i), estimate.omega(j)))
            .sum(),
    )
}

/// Largest query size whose K! orderings are enumerated exactly; larger queries use samples.
const EXACT_MAX_K: usize = 6;
/// Answers sampled per evaluation query when K! is too large to enumerate.
const SAMPLED_ANSWERS: usize = 200;

/// An evaluation query's answers: (ranking of positions, weight) pairs whose weights sum to 1.
type WeightedAnswers = Vec<(Vec<usize>, f64)>;

/// A fixed set of evaluation queries with the true expert's answer distribution, shared by all
/// methods of a run so their log-likelihoods are paired (App. H.2).
#[derive(Debug, Clone)]
pub struct EvalSet {
    /// Per query: its items, and (ranking of positions, weight) pairs whose weights sum to 1.
    queries: Vec<(Vec<usize>, WeightedAnswers)>,
}

impl EvalSet {
    /// `count` random queries of `query_size` items, with the answer distribution of `truth`:
    /// exact over all K! rankings for K ≤ 6, else `SAMPLED_ANSWERS` sampled answers.
    pub fn new<R: Rng + ?Sized>(
        features: &Features,
        truth: &Params,
        count: usize,
        query_size: usize,
        rng: &mut R,
    ) -> Result<Self> {
        let mut asked = AskedQueries::default();
        let mut queries = Vec::with_capacity(count);
        for _ in 0..count {
            let query = random_query(features.n(), query_size, &asked, rng)?;
            asked.insert(&query);
            let answers = if query_size <= EXACT_MAX_K {
                permutations(query_size)
                    .into_iter()
                    .map(|perm| {
                        let answer = Answer {
                            query: query.clone(),
                            ranking: perm.iter().map(|&p| query[p]).collect(),
                            ties: Vec::new(),
                        };
                        let p = ln_mixture(truth, features, &answer).exp();
                        (perm, p)
                    })
                    .collect()
            } else {
                let w = 1.0 / SAMPLED_ANSWERS as f64;
                (0..SAMPLED_ANSWERS)
                    .map(|_| {
                        let ranking = truth.sample_ranking(features, &query, rng);
                        let perm = ranking
                            .iter()
                            .map(|item| query.iter().position(|q| q == item).unwrap_or(0))
                            .collect();
                        (perm, w)
                    })
                    .collect()
            };
            queries.push((query, answers));
        }
        Ok(EvalSet { queries })
    }

    /// Observed answers as an evaluation set, each ranking with weight 1 (a study session's
    /// evaluation queries). Every ranking must order its whole query.
    pub fn from_answers(answers: &[Answer]) -> Result<Self> {
        let mut queries = Vec::with_capacity(answers.len());
        for a in answers {
            let perm: Option<Vec<usize>> = a
                .ranking
                .iter()
                .map(|item| a.query.iter().position(|q| q == item))
                .collect();
            match perm {
                Some(perm) if perm.len() == a.query.len() => {
                    queries.push((a.query.clone(), vec![(perm, 1.0)]))
                }
                _ => {
                    return Err(crate::Error::answer(
                        "an evaluation ranking must order every item of its query",
                    ))
                }
            }
        }
        Ok(EvalSet { queries })
    }

    /// The queries.
    pub fn queries(&self) -> impl Iterator<Item = &[usize]> {
        self.queries.iter().map(|(q, _)| q.as_slice())
    }

    /// E_Q E_{x ~ P(x|Q,Θ*)} ln E_{θ ~ P(θ|D)} P(x | Q, θ): the log of the posterior mean
    /// probability, not the mean of logs.
    pub fn ln_likelihood(&self, features: &Features, posterior: &Posterior) -> f64 {
        let objective = Objective::new(features, posterior, ObjectiveKind::InfoGain);
        let mut ln_pred = Vec::new();
        let mut total = 0.0;
        for (query, answers) in &self.queries {
            let rankings: Vec<Vec<usize>> = answers.iter().map(|(r, _)| r.clone()).collect();
            objective.ln_predictive(query, &rankings, &mut ln_pred);
            let expected: f64 = answers.iter().zip(&ln_pred).map(|((_, w), l)| w * l).sum();
            total += expected;
        }
        total / self.queries.len().max(1) as f64
    }

    /// Both log-likelihoods of the posterior on the evaluation answers: the paper's
    /// ([`EvalSet::ln_likelihood`], the log of the posterior-mean probability) and the companion
    /// code's, E_Q E_x (1/N) Σ_j ln P(x | Q, θ_j) (the mean over samples of the log), in one pass.
    pub fn ln_likelihoods(&self, features: &Features, posterior: &Posterior) -> LnLikelihoods {
        let objective = Objective::new(features, posterior, ObjectiveKind::InfoGain);
        let (mut paper, mut logs) = (Vec::new(), Vec::new());
        let mut totals = (0.0, 0.0);
        for (query, answers) in &self.queries {
            let rankings: Vec<Vec<usize>> = answers.iter().map(|(r, _)| r.clone()).collect();
            objective.ln_predictive_both(query, &rankings, &mut paper, &mut logs);
            for (((_, w), a), b) in answers.iter().zip(&paper).zip(&logs) {
                totals.0 += w * a;
                totals.1 += w * b;
            }
        }
        let n = self.queries.len().max(1) as f64;
        LnLikelihoods {
            paper: totals.0 / n,
            mean_of_logs: totals.1 / n,
        }
    }
}

/// The two definitions of a posterior's log-likelihood on evaluation answers.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LnLikelihoods {
    /// ln of the posterior-mean probability (the paper's, App. H).
    pub paper: f64,
    /// The posterior mean of the log-probability (the companion code's); never above `paper`.
    pub mean_of_logs: f64,
}

/// All orderings of `0..k` (lexicographic).
pub fn permutations(k: usize) -> Vec<Vec<usize>> {
    let mut current: Vec<usize> = (0..k).collect();
    let mut all = vec![current.clone()];
    loop {
        // Next lexicographic permutation.
        let Some(i) = (0..k.saturating_sub(1))
            .rev()
            .find(|&i| current[i] < current[i + 1])
        else {
            return all;
        };
        let j = (i + 1..k)
            .rev()
            .find(|&j| current[j] > current[i])
            .unwrap_or(i + 1);
        current.swap(i, j);
        current[i + 1..].reverse();
        all.push(current.clone());
    }
}

/// The area under a curve sampled at unit spacing (trapezoidal rule over queries 1..T).
pub fn auc(curve: &[f64]) -> f64 {
    curve.windows(2).map(|w| 0.5 * (w[0] + w[1])).sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mse_matches_modes() {
        let truth = Params {
            alpha: vec![0.5, 0.5],
            omega: vec![1.0, 0.0, 0.0, 1.0],
            d: 2,
        };
        let swapped = Params {
            alpha: vec![0.5, 0.5],
            omega: vec![0.0, 1.0, 1.0, 0.0],
            d: 2,
        };
        assert_eq!(mse(&truth, &swapped), Some(0.0));
        let uni = Params {
            alpha: vec![1.0],
            omega: vec![0.0, 0.0],
            d: 2,
        };
        assert_eq!(mse(&truth, &uni), Some(2.0));
    }

    #[test]
    fn permutations_count() {
        assert_eq!(permutations(3).len(), 6);
        assert_eq!(permutations(6).len(), 720);
        assert_eq!(permutations(1), vec![vec![0]]);
    }

    #[test]
    fn auc_trapezoid() {
        assert_eq!(auc(&[1.0, 3.0, 5.0]), 6.0);
    }
}
