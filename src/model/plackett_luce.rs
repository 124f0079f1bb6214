//! Plackett–Luce probabilities in log space, the mixture likelihood, and sampling rankings.

use rand::distributions::{Distribution, WeightedIndex};
use rand::Rng;

use super::features::{dot, Answer, Features};
use super::order_blocks::{OrderBlocks, SpanProbabilities};
use super::params::Params;

/// Below this shifted log-weight the fast exponential path could underflow; use the exact one.
pub(super) const FAST_PATH_MIN_LOG: f64 = -600.0;

/// ln Σ exp(x_i), exact for any finite input (−∞ for an empty slice).
pub fn ln_sum_exp(xs: &[f64]) -> f64 {
    let mx = xs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if !mx.is_finite() {
        return mx;
    }
    mx + xs.iter().map(|x| (x - mx).exp()).sum::<f64>().ln()
}

/// ln of the Plackett–Luce probability of ranking the items best first in the order given, using
/// the first `factors` factors: Σ_{i<factors} [r_i − ln Σ_{j≥i} exp r_j]. `rewards` lists the
/// ranked items best first, then the unranked rest (a top-k answer is the truncated product).
///
/// ```
/// use mixrank::model::ln_plackett_luce;
/// // Two items with equal reward: either order has probability 1/2.
/// let p = ln_plackett_luce(&[0.3, 0.3], 1).exp();
/// assert!((p - 0.5).abs() < 1e-12);
/// ```
pub fn ln_plackett_luce(rewards: &[f64], factors: usize) -> f64 {
    let k = rewards.len();
    let factors = factors.min(k.saturating_sub(1));
    if factors == 0 {
        return 0.0;
    }
    let mx = rewards.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let mut min_ranked = 0.0f64;
    let mut numerator = 0.0;
    for &r in &rewards[..factors] {
        numerator += r - mx;
        min_ranked = min_ranked.min(r - mx);
    }
    if min_ranked > FAST_PATH_MIN_LOG && k <= 16 {
        // Shifted weights lie in (0, 1] with the maximum at 1; suffix sums S_i ≥ e_i stay normal.
        let mut e = [0.0f64; 16];
        for (ej, &r) in e.iter_mut().zip(rewards) {
            *ej = (r - mx).exp();
        }
        let mut suffix: f64 = e[factors..k].iter().sum();
        let mut prod = 1.0;
        for i in (0..factors).rev() {
            suffix += e[i];
            prod *= suffix;
        }
        if prod > 1e-280 && prod.is_finite() {
            return numerator - prod.ln();
        }
    }
    exact_ln_plackett_luce(rewards, factors)
}

/// The slow path: running log-sum-exp of the suffixes, exact for any finite rewards.
fn exact_ln_plackett_luce(rewards: &[f64], factors: usize) -> f64 {
    let k = rewards.len();
    let mut suffix = ln_sum_exp(&rewards[factors..k]);
    let mut total = 0.0;
    for i in (0..factors).rev() {
        suffix = ln_add_exp(suffix, rewards[i]);
        total += rewards[i] - suffix;
    }
    total
}

#[inline]
fn ln_add_exp(a: f64, b: f64) -> f64 {
    if a == f64::NEG_INFINITY {
        return b;
    }
    let (hi, lo) = if a > b { (a, b) } else { (b, a) };
    hi + (lo - hi).exp().ln_1p()
}

/// ln P(answer | Θ) under the mixture (paper Eq. 2), for one answer.
/// A tied answer sums over every order within its tiers.
pub fn ln_mixture(params: &Params, features: &Features, answer: &Answer) -> f64 {
    let factors = answer.factors();
    let mut terms = Vec::with_capacity(params.modes());
    for items in answer.orders() {
        let mut rewards = vec![0.0; items.len()];
        for m in 0..params.modes() {
            for (r, &i) in rewards.iter_mut().zip(&items) {
                *r = features.reward(i, params.omega(m));
            }
            terms.push(params.alpha[m].ln() + ln_plackett_luce(&rewards, factors));
        }
    }
    ln_sum_exp(&terms)
}

/// Draws a full ranking of positions `0..rewards.len()` from Plackett–Luce with these rewards
/// (Gumbel-max: sorting rewards plus Gumbel noise gives an exact sample).
pub fn sample_plackett_luce<R: Rng + ?Sized>(rewards: &[f64], rng: &mut R) -> Vec<usize> {
    let mut keyed: Vec<(f64, usize)> = rewards
        .iter()
        .enumerate()
        .map(|(i, &r)| {
            let u: f64 = rng.gen_range(f64::MIN_POSITIVE..1.0);
            (r - (-u.ln()).ln(), i)
        })
        .collect();
    keyed.sort_by(|a, b| b.0.total_cmp(&a.0));
    keyed.into_iter().map(|(_, i)| i).collect()
}

impl Params {
    /// Draws the answer of an expert following these parameters: a mode by α, then a full
    /// Plackett–Luce ranking of the query's items under that mode's reward.
    pub fn sample_ranking<R: Rng + ?Sized>(
        &self,
        features: &Features,
        query: &[usize],
        rng: &mut R,
    ) -> Vec<usize> {
        self.sample_answer(features, query, rng).1
    }

    /// [`Self::sample_ranking`] with the mode it answered from (the same draws).
    pub fn sample_answer<R: Rng + ?Sized>(
        &self,
        features: &Features,
        query: &[usize],
        rng: &mut R,
    ) -> (usize, Vec<usize>) {
        let mode = sample_index(&self.alpha, rng);
        let rewards: Vec<f64> = query
            .iter()
            .map(|&i| features.reward(i, self.omega(mode)))
            .collect();
        let ranking = sample_plackett_luce(&rewards, rng)
            .into_iter()
            .map(|p| query[p])
            .collect();
        (mode, ranking)
    }
}

/// Draws an index with probability proportional to `weights` (non-negative, not all zero;
/// otherwise the last positive one, or the last). One draw of the generator either way.
pub fn sample_index<R: Rng + ?Sized>(weights: &[f64], rng: &mut R) -> usize {
    match WeightedIndex::new(weights) {
        Ok(index) => index.sample(rng),
        Err(_) => {
            let _: u64 = rng.gen();
            weights
                .iter()
                .rposition(|&w| w > 0.0)
                .unwrap_or(weights.len().saturating_sub(1))
        }
    }
}

/// Answers compiled for fast repeated likelihood evaluation (the Metropolis–Hastings hot loop):
/// the feature rows of every answer, in likelihood order, stored feature-major so rewards are
/// computed for all rows at once. A tied answer is stored as one span per order within its
/// tiers, its probability the sum over them.
#[derive(Debug, Clone, Default)]
pub struct LnLikelihood {
    d: usize,
    /// `columns[f][row]`: feature f of every stored row.
    columns: Vec<Vec<f64>>,
    /// (first row, number of items, number of factors) per stored order.
    spans: Vec<(usize, usize, usize)>,
    /// (first span, number of spans) per answer.
    answers: Vec<(usize, usize)>,
    /// The same orders, regrouped for the fast path.
    blocks: OrderBlocks,
}

/// Buffers for [`LnLikelihood::ln_likelihood_with`], reused across calls.
#[derive(Debug, Clone, Default)]
pub struct LikelihoodScratch {
    weights: Vec<f64>,
    per_span: Vec<f64>,
    exact: Vec<bool>,
}

impl LnLikelihood {
    /// Compiles `answers` over `features`.
    pub fn new(features: &Features, answers: &[Answer]) -> Self {
        let mut compiled = LnLikelihood {
            d: features.d(),
            columns: vec![Vec::new(); features.d()],
            spans: Vec::new(),
            answers: Vec::new(),
            blocks: OrderBlocks::new(features.d()),
        };
        for answer in answers {
            compiled.push(features, answer);
        }
        compiled
    }

    /// Adds one answer.
    pub fn push(&mut self, features: &Features, answer: &Answer) {
        let first_span = self.spans.len();
        let orders = answer.orders();
        for items in &orders {
            let first = self.rows();
            for &i in items {
                for (column, &x) in self.columns.iter_mut().zip(features.row(i)) {
                    column.push(x);
                }
            }
            self.blocks.push(
                self.spans.len(),
                items.iter().map(|&i| features.row(i)),
                answer.factors(),
            );
            self.spans.push((first, items.len(), answer.factors()));
        }
        self.answers.push((first_span, orders.len()));
    }

    fn rows(&self) -> usize {
        self.columns.first().map_or(0, Vec::len)
    }

    /// The stored features of `row`.
    fn row(&self, row: usize) -> Vec<f64> {
        self.columns.iter().map(|c| c[row]).collect()
    }

    /// Number of answers.
    pub fn len(&self) -> usize {
        self.answers.len()
    }

    /// Whether there are no answers.
    pub fn is_empty(&self) -> bool {
        self.answers.is_empty()
    }

    /// Σ_t ln P(x_t | Q_t, Θ).
    pub fn ln_likelihood(&self, params: &Params) -> f64 {
        self.ln_likelihood_with(params, &mut LikelihoodScratch::default())
    }

    /// Σ_t ln P(x_t | Q_t, Θ) with caller-owned buffers.
    ///
    /// Fast path: per answer and mode, rewards shifted by their maximum give weights in (0, 1], and
    /// the Plackett–Luce probability is Π_i e_ai / Π_i S_i in plain arithmetic; the mixture is summed
    /// in probability space and the log taken once per ~10^200 of accumulated probability. An
    /// answer whose weights or probability could underflow is recomputed exactly in log space.
    pub fn ln_likelihood_with(&self, params: &Params, scratch: &mut LikelihoodScratch) -> f64 {
        let n_spans = self.spans.len();
        // Each span's Σ_m α_m P_m, summed in mode order as it arrives (the kernel hands over
        // each span's modes in increasing order); −0 is the empty sum, as in f64's `Sum`.
        scratch.per_span.clear();
        scratch.per_span.resize(n_spans, -0.0);
        scratch.exact.clear();
        scratch.exact.resize(n_spans, false);
        let mixture = &mut scratch.per_span;
        self.span_probabilities(
            params.modes(),
            &params.omega,
            &mut scratch.weights,
            &mut scratch.exact,
            |t, m, p| mixture[t] += params.alpha[m] * p,
        );
        let mut total = 0.0;
        let mut product = 1.0;
        for (a, &(first, count)) in self.answers.iter().enumerate() {
            // One order per answer unless it has ties (a one-term sum is that term).
            let (p, exact) = if count == 1 {
                (scratch.per_span[first], scratch.exact[first])
            } else {
                let spans = first..first + count;
                let p: f64 = scratch.per_span[spans.clone()].iter().sum();
                (p, scratch.exact[spans].contains(&true))
            };
            // A NaN or underflowing probability takes the exact path too.
            if exact || p.partial_cmp(&1e-250) != Some(std::cmp::Ordering::Greater) {
                total += self.ln_answer_exact(params, a);
                continue;
            }
            product *= p;
            if product < 1e-200 {
                total += product.ln();
                product = 1.0;
            }
        }
        total + product.ln()
    }

    /// The Plackett–Luce probability of every stored order under each reward vector of
    /// `omegas` (the modes' one after another), handed to `store(span, mode, p)` in plain
    /// arithmetic; spans whose shifted weights could underflow under any mode are flagged in
    /// `exact` (sized to the spans) for the caller's exact path.
    fn span_probabilities(
        &self,
        modes: usize,
        omegas: &[f64],
        scratch: &mut Vec<f64>,
        exact: &mut [bool],
        store: impl FnMut(usize, usize, f64),
    ) {
        let level = crate::simd::level();
        crate::simd::at(
            level,
            SpanProbabilities {
                level,
                blocks: &self.blocks,
                modes,
                omegas,
                scratch,
                exact,
                store,
            },
        )
    }

    /// ln P(x_a | Q_a, ω) of every answer `a` under the single reward vector `omega` (one
    /// mixture component), written to `out` (one per answer): what a sampler that allocates
    /// answers to components needs.
    pub fn ln_answers_one_mode(
        &self,
        omega: &[f64],
        scratch: &mut LikelihoodScratch,
        out: &mut [f64],
    ) {
        assert_eq!(out.len(), self.answers.len(), "one output per answer");
        let n_spans = self.spans.len();
        scratch.per_span.clear();
        scratch.per_span.resize(n_spans, 0.0);
        scratch.exact.clear();
        scratch.exact.resize(n_spans, false);
        let per_span = &mut scratch.per_span;
        self.span_probabilities(
            1,
            omega,
            &mut scratch.weights,
            &mut scratch.exact,
            |t, _, p| per_span[t] = p,
        );
        for (a, &(first, count)) in self.answers.iter().enumerate() {
            let spans = first..first + count;
            let p: f64 = spans.clone().map(|t| scratch.per_span[t]).sum();
            let exact = spans.clone().any(|t| scratch.exact[t]);
            out[a] = if exact || p.partial_cmp(&1e-250) != Some(std::cmp::Ordering::Greater) {
                let one = Params {
                    alpha: vec![1.0],
                    omega: omega.to_vec(),
                    d: self.d,
                };
                self.ln_answer_exact(&one, a)
            } else {
                p.ln()
            };
        }
    }

    /// ln P(x_a | Q_a, Θ) of answer `a` in log space, exact for any finite rewards.
    fn ln_answer_exact(&self, params: &Params, a: usize) -> f64 {
        let (first_span, count) = self.answers[a];
        let mut terms = Vec::with_capacity(count * params.modes());
        for &(first, k, factors) in &self.spans[first_span..first_span + count] {
            let rows: Vec<Vec<f64>> = (first..first + k).map(|r| self.row(r)).collect();
            for m in 0..params.modes() {
                let r: Vec<f64> = rows.iter().map(|row| dot(row, params.omega(m))).collect();
                terms.push(params.alpha[m].ln() + ln_plackett_luce(&r, factors));
            }
        }
        ln_sum_exp(&terms)
    }

    /// Σ_t ln P(x_t | Q_t, Θ) and its gradient with respect to every ω_m (`grad_omega`, mode-major)
    /// and to the logits ln α_m of the mixing weights (`grad_logit`). Both buffers are overwritten.
    pub fn ln_likelihood_grad(
        &self,
        params: &Params,
        grad_omega: &mut [f64],
        grad_logit: &mut [f64],
    ) -> f64 {
        let modes = params.modes();
        let d = self.d;
        grad_omega.fill(0.0);
        grad_logit.fill(0.0);
        // Per (order, mode) of one answer: ln α_m + ln PL and the gradient of ln PL in ω_m.
        let mut ln_terms: Vec<f64> = Vec::new();
        let mut grads: Vec<f64> = Vec::new();
        let mut rewards = Vec::new();
        let mut lse = Vec::new();
        let mut total = 0.0;
        for &(first_span, count) in &self.answers {
            ln_terms.clear();
            ln_terms.resize(count * modes, 0.0);
            grads.clear();
            grads.resize(count * modes * d, 0.0);
            for (s, &(first, k, factors)) in self.spans[first_span..first_span + count]
                .iter()
                .enumerate()
            {
                let block: Vec<f64> = (first..first + k).flat_map(|r| self.row(r)).collect();
                let block = block.as_slice();
                for m in 0..modes {
                    rewards.clear();
                    rewards.extend(block.chunks_exact(d).map(|row| dot(row, params.omega(m))));
                    // lse[i] = ln Σ_{j≥i} exp r_j, by a running log-sum-exp from the end.
                    lse.clear();
                    lse.resize(k, 0.0);
                    let mut acc = f64::NEG_INFINITY;
                    for i in (0..k).rev() {
                        acc = ln_add_exp(acc, rewards[i]);
                        lse[i] = acc;
                    }
                    let cell = s * modes + m;
                    let g = &mut grads[cell * d..(cell + 1) * d];
                    let mut ln_pl = 0.0;
                    for i in 0..factors.min(k.saturating_sub(1)) {
                        ln_pl += rewards[i] - lse[i];
                        for (gf, xf) in g.iter_mut().zip(&block[i * d..(i + 1) * d]) {
                            *gf += xf;
                        }
                        for (j, row) in block.chunks_exact(d).enumerate().skip(i) {
                            let w = (rewards[j] - lse[i]).exp();
                            for (gf, xf) in g.iter_mut().zip(row) {
                                *gf -= w * xf;
                            }
                        }
                    }
                    ln_terms[cell] = params.alpha[m].ln() + ln_pl;
                }
            }
            let ln_p = ln_sum_exp(&ln_terms);
            total += ln_p;
            // Each (order, mode) contributes its gradient by its share of the probability.
            for (cell, &term) in ln_terms.iter().enumerate() {
                let m = cell % modes;
                let resp = (term - ln_p).exp();
                for (go, g) in grad_omega[m * d..(m + 1) * d]
                    .iter_mut()
                    .zip(&grads[cell * d..(cell + 1) * d])
                {
                    *go += resp * g;
                }
                grad_logit[m] += resp;
            }
            for (g, a) in grad_logit.iter_mut().zip(&params.alpha) {
                *g -= a;
            }
        }
        total
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Hand computation for three items with rewards (1, 0, −1) ranked in that order:
    /// P = e¹/(e¹+e⁰+e⁻¹) · e⁰/(e⁰+e⁻¹).
    #[test]
    fn hand_computed_three_items() {
        let e = std::f64::consts::E;
        let expected = (e / (e + 1.0 + 1.0 / e)) * (1.0 / (1.0 + 1.0 / e));
        let got = ln_plackett_luce(&[1.0, 0.0, -1.0], 2).exp();
        assert!((got - expected).abs() < 1e-14, "{got} vs {expected}");
        // The reverse order.
        let expected_rev = ((1.0 / e) / (e + 1.0 + 1.0 / e)) * (1.0 / (1.0 + e));
        let got_rev = ln_plackett_luce(&[-1.0, 0.0, 1.0], 2).exp();
        assert!((got_rev - expected_rev).abs() < 1e-14);
        // A top-1 answer is the first factor alone.
        let top1 = ln_plackett_luce(&[1.0, 0.0, -1.0], 1).exp();
        assert!((top1 - e / (e + 1.0 + 1.0 / e)).abs() < 1e-14);
    }

    #[test]
    fn hand_computed_mixture() {
        // Items on a line: φ = 1, 0, −1; modes ω = +1 and −1 with α = (0.25, 0.75).
        let features = Features::new(3, 1, vec![1.0, 0.0, -1.0]);
        let params = Params {
            alpha: vec![0.25, 0.75],
            omega: vec![1.0, -1.0],
            d: 1,
        };
        let answer = Answer {
            query: vec![0, 1, 2],
            ranking: vec![0, 1, 2],
            ties: Vec::new(),
        };
        let e = std::f64::consts::E;
        let p_up = (e / (e + 1.0 + 1.0 / e)) * (1.0 / (1.0 + 1.0 / e));
        let p_down = ((1.0 / e) / (e + 1.0 + 1.0 / e)) * (1.0 / (1.0 + e));
        let expected = 0.25 * p_up + 0.75 * p_down;
        let got = ln_mixture(&params, &features, &answer).exp();
        assert!((got - expected).abs() < 1e-14);
        let compiled = LnLikelihood::new(&features, &[answer]);
        assert!((compiled.ln_likelihood(&params).exp() - expected).abs() < 1e-14);
    }

    /// Every permutation of `items`.
    fn all_orders(items: &[usize]) -> Vec<Vec<usize>> {
        if items.len() <= 1 {
            return vec![items.to_vec()];
        }
        let mut out = Vec::new();
        for i in 0..items.len() {
            let mut rest = items.to_vec();
            let first = rest.remove(i);
            for mut p in all_orders(&rest) {
                p.insert(0, first);
                out.push(p);
            }
        }
        out
    }

    /// A tied answer's probability is the sum of the Plackett–Luce probabilities of every full
    /// ordering of the K items (all K! of them, by brute force) that keeps its tiers in order:
    /// the compiled likelihood, its exact path and `ln_mixture` all agree with it.
    #[test]
    fn ties_sum_over_the_orders_within_their_tiers_brute_force() {
        let mut rng = crate::rng::seeded(9);
        let (n, d) = (6, 3);
        let data: Vec<f64> = (0..n * d).map(|_| rng.gen_range(-1.5..1.5)).collect();
        let features = Features::new(n, d, data);
        let params = Params {
            alpha: vec![0.4, 0.6],
            omega: vec![1.0, -0.5, 0.3, -0.8, 0.9, 0.2],
            d,
        };
        let query: Vec<usize> = (0..6).collect();
        for (ranking, ties) in [
            (vec![3, 1, 4, 0, 5, 2], vec![1]),             // 3 = 1, then strict
            (vec![3, 1, 4, 0, 5, 2], vec![1, 2, 4]),       // 3 = 1 = 4, 0 = 5, 2
            (vec![5, 0, 1], vec![1, 2]),                   // top-3, all tied, the rest unranked
            (vec![2, 4, 1, 3, 0], vec![4]),                // the last explicit place tied
            (vec![3, 1, 4, 0, 5, 2], vec![5]),             // the last two tied: a top-4 answer
            (vec![3, 1, 4, 0, 5, 2], vec![1, 3, 4, 5]),    // 3 = 1, then the last four tied
            (vec![3, 1, 4, 0, 5, 2], vec![1, 2, 3, 4, 5]), // all six tied: probability 1
        ] {
            let answer = Answer {
                query: query.clone(),
                ranking: ranking.clone(),
                ties: ties.clone(),
            };
            answer.check_ties().unwrap();
            // Tier of each ranked item; unranked items come after every tier.
            let tier_of = |item: usize| -> usize {
                let pos = ranking.iter().position(|&r| r == item);
                match pos {
                    Some(p) => (0..=p).filter(|q| !ties.contains(q)).count() - 1,
                    None => usize::MAX,
                }
            };
            let ranked = ranking.len().min(query.len() - 1);
            let mut expected = 0.0;
            for order in all_orders(&query) {
                // Consistent: the first `ranking.len()` places hold the ranked items in
                // non-decreasing tier order; the unranked rest may come in any order (a top-k
                // answer says nothing of them), so only the ranked prefix is scored.
                let prefix = &order[..ranking.len()];
                if prefix.iter().any(|&i| tier_of(i) == usize::MAX) {
                    continue;
                }
                if prefix.windows(2).any(|w| tier_of(w[0]) > tier_of(w[1])) {
                    continue;
                }
                // Count each ranked prefix once: the rest in one fixed (query) order.
                let rest: Vec<usize> = order[ranking.len()..].to_vec();
                let mut sorted_rest = rest.clone();
                sorted_rest.sort_unstable();
                if rest != sorted_rest {
                    continue;
                }
                let p: f64 = (0..2)
                    .map(|m| {
                        let r: Vec<f64> = order
                            .iter()
                            .map(|&i| features.reward(i, params.omega(m)))
                            .collect();
                        params.alpha[m] * ln_plackett_luce(&r, ranked).exp()
                    })
                    .sum();
                expected += p;
            }
            let got = ln_mixture(&params, &features, &answer).exp();
            assert!(
                (got - expected).abs() < 1e-12,
                "{ranking:?} {ties:?}: {got} vs {expected}"
            );
            let compiled = LnLikelihood::new(&features, std::slice::from_ref(&answer));
            let fast = compiled.ln_likelihood(&params).exp();
            assert!(
                (fast - expected).abs() < 1e-12,
                "fast path {fast} vs {expected}"
            );
            let exact = compiled.ln_answer_exact(&params, 0).exp();
            assert!(
                (exact - expected).abs() < 1e-12,
                "exact path {exact} vs {expected}"
            );
        }
        // Bad tie positions are refused.
        let bad = Answer {
            query: query.clone(),
            ranking: vec![1, 2],
            ties: vec![2],
        };
        assert!(bad.check_ties().unwrap_err().contains("not a ranked place"));
    }

    #[test]
    fn finite_for_extreme_rewards() {
        for rewards in [
            [1e300, -1e300, 0.0],
            [-1e300, 1e300, 0.0],
            [-800.0, 800.0, 0.0],
            [0.0, 0.0, 0.0],
        ] {
            let v = ln_plackett_luce(&rewards, 2);
            assert!(v.is_finite() && v <= 0.0, "{rewards:?}: {v}");
        }
        let v = ln_plackett_luce(&[-800.0, 800.0, 0.0], 2);
        assert!(v.is_finite());
        assert!((v - (-1600.0)).abs() < 1e-6, "{v}");
    }

    #[test]
    fn gradient_matches_finite_differences() {
        let features = Features::new(
            5,
            2,
            vec![1.0, 0.5, -0.3, 0.2, 0.8, -1.0, 0.0, 0.4, -0.6, -0.9],
        );
        let answers = vec![
            Answer {
                query: vec![0, 1, 2, 3],
                ranking: vec![2, 0, 3, 1],
                ties: Vec::new(),
            },
            Answer {
                query: vec![1, 2, 3, 4],
                ranking: vec![4, 1],
                ties: Vec::new(),
            },
            // Tied: 2 and 0 equally good (a tier of two), then 3.
            Answer {
                query: vec![0, 1, 2, 3, 4],
                ranking: vec![1, 2, 0, 3],
                ties: vec![2],
            },
        ];
        let lik = LnLikelihood::new(&features, &answers);
        let params = Params {
            alpha: vec![0.3, 0.7],
            omega: vec![0.5, -1.0, 1.5, 0.2],
            d: 2,
        };
        let mut go = vec![0.0; 4];
        let mut gl = vec![0.0; 2];
        let f0 = lik.ln_likelihood_grad(&params, &mut go, &mut gl);
        assert!((f0 - lik.ln_likelihood(&params)).abs() < 1e-12);
        let h = 1e-6;
        for (i, &g) in go.iter().enumerate() {
            let mut p = params.clone();
            p.omega[i] += h;
            let num = (lik.ln_likelihood(&p) - f0) / h;
            assert!((num - g).abs() < 1e-4, "omega {i}: {num} vs {g}");
        }
        for m in 0..2 {
            let mut logits: Vec<f64> = params.alpha.iter().map(|a| a.ln()).collect();
            logits[m] += h;
            let z: f64 = logits.iter().map(|l| l.exp()).sum();
            let p = Params {
                alpha: logits.iter().map(|l| l.exp() / z).collect(),
                ..params.clone()
            };
            let num = (lik.ln_likelihood(&p) - f0) / h;
            assert!((num - gl[m]).abs() < 1e-4, "logit {m}: {num} vs {}", gl[m]);
        }
    }

    #[test]
    fn fast_and_exact_paths_agree() {
        let r = [0.3, -1.2, 2.5, 0.0, -0.7, 1.1];
        for f in 1..6 {
            let a = ln_plackett_luce(&r, f);
            let b = exact_ln_plackett_luce(&r, f);
            assert!((a - b).abs() < 1e-12);
        }
    }
}
