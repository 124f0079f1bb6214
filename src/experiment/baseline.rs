//! The unimodal baseline of App. K: one mode (α = 1) whose weights are the normalised sum of
//! the features of each query's top choice, ω = Σ_t φ(top choice of query t) / ‖·‖. Used on
//! simulated experts and on study sessions alike, scored with the same [`EvalSet`].

use super::metrics::EvalSet;
use crate::inference::Posterior;
use crate::model::{Answer, Features, Params};

/// The baseline point estimate from `answers` (ω = 0 when the sum is 0, as with no answers).
pub fn top_choice_estimate(features: &Features, answers: &[Answer]) -> Params {
    let mut sum = vec![0.0; features.d()];
    for answer in answers {
        // Trajectories tied for first share the top choice.
        let tier = 1 + (1..).take_while(|p| answer.ties.contains(p)).count();
        let top = &answer.ranking[..tier.min(answer.ranking.len())];
        for &item in top {
            for (s, x) in sum.iter_mut().zip(features.row(item)) {
                *s += x / top.len() as f64;
            }
        }
    }
    let norm = sum.iter().map(|x| x * x).sum::<f64>().sqrt();
    if norm > 0.0 {
        sum.iter_mut().for_each(|x| *x /= norm);
    }
    Params {
        alpha: vec![1.0],
        omega: sum,
        d: features.d(),
    }
}

/// The mean log-likelihood of `eval`'s rankings under the point estimate `params`.
pub fn ln_likelihood_of_point(features: &Features, eval: &EvalSet, params: Params) -> f64 {
    eval.ln_likelihood(features, &Posterior::point(params))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_estimate_is_the_unit_sum_of_top_choices() {
        let features = Features::new(3, 2, vec![1.0, 0.0, 0.0, 3.0, 0.0, 0.0]);
        let answers = [
            Answer {
                query: vec![0, 1],
                ranking: vec![1, 0],
                ties: Vec::new(),
            },
            Answer {
                query: vec![0, 2],
                ranking: vec![0, 2],
                ties: Vec::new(),
            },
        ];
        let p = top_choice_estimate(&features, &answers);
        let norm = (1.0f64 + 9.0).sqrt();
        assert_eq!(p.omega, vec![1.0 / norm, 3.0 / norm]);
        assert_eq!(p.alpha, vec![1.0]);
        assert_eq!(top_choice_estimate(&features, &[]).omega, vec![0.0, 0.0]);
        // Tied for first: both count half.
        let tied = [Answer {
            query: vec![0, 1, 2],
            ranking: vec![1, 0, 2],
            ties: vec![1],
        }];
        let p = top_choice_estimate(&features, &tied);
        let norm = (0.25f64 + 2.25).sqrt();
        assert_eq!(p.omega, vec![0.5 / norm, 1.5 / norm]);
    }
}
