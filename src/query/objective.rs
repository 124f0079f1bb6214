//! The query objectives, evaluated over fixed posterior samples (paper Eq. 5 and App. F.2).
//!
//! For samples θ_1..θ_N and one simulated answer x_i ~ P(X | Q, θ_i) per sample:
//! - information gain minimises L(Q) = Σ_i [ln Σ_j P(x_i | Q, θ_j) − ln P(x_i | Q, θ_i)]; the
//!   estimated mutual information is ln N − L/N;
//! - volume removal minimises (1/N²) Σ_i Σ_j P(x_i | Q, θ_j).
//!
//! The N² probabilities are the hot loop. Each (sample, mode) pair is a "lane"; with per-lane
//! shifted weights e_k = exp(r_k − max r) ∈ (0, 1], P_m(x) = Π_k e_k / Π_i S_i where S_i is the
//! suffix sum of the ranked weights, so one answer costs K additions and K multiplications per
//! lane, vectorised over lanes, with no exponential or logarithm. Queries whose rewards spread so
//! far that these products could underflow take an exact log-space path instead.

use rand::Rng;

use crate::inference::Posterior;
use crate::model::{exp_nonpositive_in_place, ln_sum_exp, Features};

/// Which objective to minimise.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ObjectiveKind {
    /// L(Q) of Eq. 5.
    InfoGain,
    /// The expected posterior predictive probability of the answer.
    Volume,
}

/// Posterior samples laid out for fast query evaluation.
pub struct Objective<'a> {
    features: &'a Features,
    kind: ObjectiveKind,
    samples: usize,
    modes: usize,
    /// ω of lane l = i·M + m, feature-major: feature f of lane l at `lanes[f * L + l]`.
    lanes: Vec<f64>,
    /// α of lane l.
    alpha: Vec<f64>,
}

/// Reusable buffers for one evaluation at a time.
#[derive(Default)]
pub struct Scratch {
    rewards: Vec<f64>,
    weights: Vec<f64>,
    lane_max: Vec<f64>,
    scaled: Vec<f64>,
    product: Vec<f64>,
    ranking: Vec<usize>,
    remaining: Vec<usize>,
    /// The answers already scored in this evaluation ([`ranking_key`]), with their lane sums
    /// and lane products: samples often draw the same answer, and its sum is the same.
    seen_keys: Vec<u64>,
    seen_sums: Vec<f64>,
    seen_products: Vec<f64>,
}

impl<'a> Objective<'a> {
    /// Lays out the posterior's samples.
    pub fn new(features: &'a Features, posterior: &Posterior, kind: ObjectiveKind) -> Self {
        let samples = posterior.samples.len();
        let modes = posterior.modes();
        let d = features.d();
        let n_lanes = samples * modes;
        let mut lanes = vec![0.0; n_lanes * d];
        let mut alpha = Vec::with_capacity(n_lanes);
        for (i, s) in posterior.samples.iter().enumerate() {
            for m in 0..modes {
                for (f, &w) in s.omega(m).iter().enumerate() {
                    lanes[f * n_lanes + i * modes + m] = w;
                }
            }
            alpha.extend_from_slice(&s.alpha);
        }
        Objective {
            features,
            kind,
            samples,
            modes,
            lanes,
            alpha,
        }
    }

    /// Number of posterior samples N.
    pub fn samples(&self) -> usize {
        self.samples
    }

    /// How many uniforms one evaluation consumes for a query of size `k`.
    pub fn noise_len(&self, k: usize) -> usize {
        self.samples * k
    }

    /// The loss to minimise for `query`, with the answers x_i simulated from `noise` (uniforms in
    /// [0, 1), `noise_len` of them): one picks the mode of sample i, the rest pick the ranking.
    pub fn loss(&self, query: &[usize], noise: &[f64], scratch: &mut Scratch) -> f64 {
        crate::simd::fast(Loss {
            objective: self,
            query,
            noise,
            scratch,
        })
    }

    // Inlined into the vector copies that `loss` runs.
    #[inline(always)]
    fn loss_of(
        &self,
        kind: ObjectiveKind,
        query: &[usize],
        noise: &[f64],
        scratch: &mut Scratch,
    ) -> f64 {
        debug_assert!(noise.len() >= self.noise_len(query.len()));
        let k = query.len();
        let n_lanes = self.samples * self.modes;
        if n_lanes == 0 {
            return 0.0;
        }
        let safe = self.prepare(query, scratch);
        let Scratch {
            rewards,
            weights,
            scaled,
            product,
            ranking,
            remaining,
            seen_keys,
            seen_sums,
            seen_products,
            ..
        } = scratch;
        seen_keys.clear();
        seen_sums.clear();

        let mut total = 0.0;
        let mut ratio_product = 1.0f64;
        for i in 0..self.samples {
            let u = &noise[i * k..(i + 1) * k];
            // The answer of sample i: a mode by α_i, then a ranking by that mode's weights.
            let alpha_i = &self.alpha[i * self.modes..(i + 1) * self.modes];
            let mode = pick(alpha_i, u[0]);
            let lane = i * self.modes + mode;
            draw_ranking(scaled, n_lanes, lane, &u[1..], k, ranking, remaining);

            let fast = if safe {
                // An answer drawn before in this evaluation has the same lane sum and
                // products, bit for bit: look them up instead of recomputing.
                let seen =
                    ranking_key(ranking).map(|key| (key, seen_keys.iter().position(|&k| k == key)));
                let (sum, products) = match seen {
                    Some((_, Some(s))) => (seen_sums[s], &seen_products[s * n_lanes..][..n_lanes]),
                    Some((key, None)) => {
                        let s = seen_keys.len();
                        if seen_products.len() < (s + 1) * n_lanes {
                            seen_products.resize((s + 1) * n_lanes, 0.0);
                        }
                        let out = &mut seen_products[s * n_lanes..][..n_lanes];
                        let sum = lane_sum(ranking, n_lanes, scaled, weights, out);
                        seen_keys.push(key);
                        seen_sums.push(sum);
                        (sum, &seen_products[s * n_lanes..][..n_lanes])
                    }
                    None => (
                        lane_sum(ranking, n_lanes, scaled, weights, product),
                        &product[..n_lanes],
                    ),
                };
                let own: f64 = (0..self.modes)
                    .map(|m| {
                        let l = i * self.modes + m;
                        weights[l] / products[l]
                    })
                    .sum();
                (own > 1e-280 && sum.is_finite()).then_some((sum, own))
            } else {
                None
            };
            match (kind, fast) {
                (ObjectiveKind::InfoGain, Some((sum, own))) => {
                    // Σ_i ln(sum_i / own_i) as the log of a product, renormalised now and then.
                    ratio_product *= sum / own;
                    if ratio_product > 1e200 {
                        total += ratio_product.ln();
                        ratio_product = 1.0;
                    }
                }
                (ObjectiveKind::Volume, Some((sum, _))) => total += sum,
                (_, None) => {
                    let (ln_sum, ln_own) = self.ln_probabilities(rewards, ranking, i);
                    total += match kind {
                        ObjectiveKind::InfoGain => ln_sum - ln_own,
                        ObjectiveKind::Volume => ln_sum.exp(),
                    };
                }
            }
        }
        let total = total + ratio_product.ln();
        match kind {
            ObjectiveKind::InfoGain => total,
            ObjectiveKind::Volume => total / (self.samples * self.samples) as f64,
        }
    }
    /// ln of the posterior predictive probability (1/N) Σ_j P(x | Q, θ_j) of each answer in
    /// `rankings` (each a full ranking of query positions `0..K`), written into `out`.
    pub fn ln_predictive(&self, query: &[usize], rankings: &[Vec<usize>], out: &mut Vec<f64>) {
        out.clear();
        let mut scratch = Scratch::default();
        let safe = self.prepare(query, &mut scratch);
        let ln_n = (self.samples as f64).ln();
        for ranking in rankings {
            let fast = if safe {
                let sum = self.fast_sum(ranking, &mut scratch);
                (sum > 1e-280 && sum.is_finite()).then(|| sum.ln())
            } else {
                None
            };
            let ln_sum =
                fast.unwrap_or_else(|| self.ln_probabilities(&scratch.rewards, ranking, 0).0);
            out.push(ln_sum - ln_n);
        }
    }

    /// For each answer in `rankings` (full rankings of query positions), both log-likelihoods
    /// of the posterior: into `paper` ln (1/N) Σ_j P(x | Q, θ_j) (the paper's, as
    /// [`Objective::ln_predictive`]) and into `mean_of_logs` (1/N) Σ_j ln P(x | Q, θ_j) (the
    /// companion code's). The second is never larger (Jensen).
    pub fn ln_predictive_both(
        &self,
        query: &[usize],
        rankings: &[Vec<usize>],
        paper: &mut Vec<f64>,
        mean_of_logs: &mut Vec<f64>,
    ) {
        paper.clear();
        mean_of_logs.clear();
        let mut scratch = Scratch::default();
        let safe = self.prepare(query, &mut scratch);
        let n = self.samples as f64;
        for ranking in rankings {
            // The fast path of each, where its probabilities are representable; the paper's
            // value is computed exactly as `ln_predictive` does.
            let (mut fast_paper, mut fast_logs) = (None, None);
            if safe {
                let sum = self.fast_sum(ranking, &mut scratch);
                fast_paper = (sum > 1e-280 && sum.is_finite()).then(|| sum.ln() - n.ln());
                // Per sample j: Σ_m α_jm P_jm(x), each lane's term being weight / product.
                let mut logs = 0.0;
                let mut ok = true;
                for j in 0..self.samples {
                    let p: f64 = (0..self.modes)
                        .map(|m| {
                            let l = j * self.modes + m;
                            scratch.weights[l] / scratch.product[l]
                        })
                        .sum();
                    ok &= p > 1e-280 && p.is_finite();
                    logs += p.ln();
                }
                fast_logs = ok.then_some(logs / n);
            }
            let exact = || self.ln_per_sample(&scratch.rewards, ranking);
            let (a, b) = match (fast_paper, fast_logs) {
                (Some(a), Some(b)) => (a, b),
                (a, b) => {
                    let per_sample = exact();
                    (
                        a.unwrap_or_else(|| ln_sum_exp(&per_sample) - n.ln()),
                        b.unwrap_or_else(|| per_sample.iter().sum::<f64>() / n),
                    )
                }
            };
            paper.push(a);
            mean_of_logs.push(b);
        }
    }

    /// Σ_l α_l P_l(ranking) over all lanes by the fast path (after `prepare`).
    fn fast_sum(&self, ranking: &[usize], scratch: &mut Scratch) -> f64 {
        let n_lanes = self.samples * self.modes;
        lane_sum(
            ranking,
            n_lanes,
            &scratch.scaled,
            &scratch.weights,
            &mut scratch.product,
        )
    }

    /// The estimated mutual information ln N − L/N of `query`, in nats, from fresh answers.
    pub fn information<R: Rng + ?Sized>(&self, query: &[usize], rng: &mut R) -> f64 {
        let noise: Vec<f64> = (0..self.noise_len(query.len()))
            .map(|_| rng.gen())
            .collect();
        let loss = self.loss_of(
            ObjectiveKind::InfoGain,
            query,
            &noise,
            &mut Scratch::default(),
        );
        self.information_from_loss(loss)
    }

    /// Converts an information-gain loss into nats of information.
    pub fn information_from_loss(&self, loss: f64) -> f64 {
        (self.samples as f64).ln() - loss / self.samples as f64
    }

    /// Fills rewards, shifted weights and lane weights; returns whether the fast path is safe.
    #[inline(always)]
    fn prepare(&self, query: &[usize], scratch: &mut Scratch) -> bool {
        let k = query.len();
        let n_lanes = self.samples * self.modes;
        scratch.rewards.resize(k * n_lanes, 0.0);
        scratch.scaled.resize(k * n_lanes, 0.0);
        scratch.lane_max.clear();
        scratch.lane_max.resize(n_lanes, f64::NEG_INFINITY);
        scratch.weights.resize(n_lanes, 0.0);
        scratch.product.resize(n_lanes, 0.0);
        for (pos, &item) in query.iter().enumerate() {
            let phi = self.features.row(item);
            let out = &mut scratch.rewards[pos * n_lanes..(pos + 1) * n_lanes];
            out.fill(0.0);
            for (&x, omega_f) in phi.iter().zip(self.lanes.chunks_exact(n_lanes)) {
                for (r, w) in out.iter_mut().zip(omega_f) {
                    *r += x * w;
                }
            }
            for (mx, &r) in scratch.lane_max.iter_mut().zip(out.iter()) {
                *mx = mx.max(r);
            }
        }
        let floor = -600.0 / k as f64;
        let mut safe = true;
        for pos in 0..k {
            let range = pos * n_lanes..(pos + 1) * n_lanes;
            for ((e, &r), &mx) in scratch.scaled[range.clone()]
                .iter_mut()
                .zip(&scratch.rewards[range])
                .zip(&scratch.lane_max)
            {
                let shifted = r - mx;
                safe &= shifted > floor;
                *e = shifted;
            }
        }
        exp_nonpositive_in_place(&mut scratch.scaled[..k * n_lanes]);
        // Lane weight α_l Π_k e_k: the permutation-invariant numerator of every answer's probability.
        for (l, w) in scratch.weights.iter_mut().enumerate() {
            *w = self.alpha[l];
        }
        for pos in 0..k {
            let row = &scratch.scaled[pos * n_lanes..(pos + 1) * n_lanes];
            for (w, e) in scratch.weights.iter_mut().zip(row) {
                *w *= e;
            }
        }
        safe
    }

    /// Exact log-space (ln Σ_j P(x | θ_j), ln P(x | θ_i)) for the answer `ranking` (positions).
    fn ln_probabilities(&self, rewards: &[f64], ranking: &[usize], own: usize) -> (f64, f64) {
        let per_sample = self.ln_per_sample(rewards, ranking);
        let own_value = per_sample.get(own).copied().unwrap_or(f64::NEG_INFINITY);
        (ln_sum_exp(&per_sample), own_value)
    }

    /// Exact ln P(x | Q, θ_j) of every sample j for the answer `ranking` (positions).
    fn ln_per_sample(&self, rewards: &[f64], ranking: &[usize]) -> Vec<f64> {
        let n_lanes = self.samples * self.modes;
        let k = ranking.len();
        let mut r = vec![0.0; k];
        (0..self.samples)
            .map(|j| {
                let terms: Vec<f64> = (0..self.modes)
                    .map(|m| {
                        let l = j * self.modes + m;
                        for (rv, &pos) in r.iter_mut().zip(ranking) {
                            *rv = rewards[pos * n_lanes + l];
                        }
                        self.alpha[l].ln() + crate::model::ln_plackett_luce(&r, k - 1)
                    })
                    .collect();
                ln_sum_exp(&terms)
            })
            .collect()
    }
}

/// [`Objective::loss`]'s arguments, for its vector copies.
struct Loss<'o, 'a> {
    objective: &'o Objective<'a>,
    query: &'o [usize],
    noise: &'o [f64],
    scratch: &'o mut Scratch,
}

impl crate::simd::Kernel for Loss<'_, '_> {
    type Output = f64;

    #[inline(always)]
    fn run(self) -> f64 {
        let o = self.objective;
        o.loss_of(o.kind, self.query, self.noise, self.scratch)
    }
}

/// The answer `ranking` (positions below 16, at most 16 of them) as one number, four bits a
/// position; `None` for a longer query.
#[inline(always)]
fn ranking_key(ranking: &[usize]) -> Option<u64> {
    if ranking.len() > 16 {
        return None;
    }
    ranking
        .iter()
        .try_fold(0u64, |key, &p| (p < 16).then_some(key << 4 | p as u64))
}

/// Σ_l w_l / Π_i S_i,l for the answer `ranking` (positions), over all lanes; leaves each lane's
/// Π_i S_i in `product`. Lanes go in blocks whose suffix sums and products stay in registers;
/// eight partial sums keep the reduction vectorisable.
#[inline(always)]
fn lane_sum(
    ranking: &[usize],
    n_lanes: usize,
    scaled: &[f64],
    weights: &[f64],
    product: &mut [f64],
) -> f64 {
    // Blocks of 32 lanes, one of 16 and one of 8 for what is left (N = 100 with M = 2
    // leaves 8), then single lanes.
    let widest = n_lanes / 32 * 32;
    for start in (0..widest).step_by(32) {
        suffix_products::<32>(ranking, n_lanes, scaled, start, &mut product[start..][..32]);
    }
    let wide = n_lanes / 16 * 16;
    for start in (widest..wide).step_by(16) {
        suffix_products::<16>(ranking, n_lanes, scaled, start, &mut product[start..][..16]);
    }
    let narrow = n_lanes / 8 * 8;
    for start in (wide..narrow).step_by(8) {
        suffix_products::<8>(ranking, n_lanes, scaled, start, &mut product[start..][..8]);
    }
    for start in narrow..n_lanes {
        suffix_products::<1>(ranking, n_lanes, scaled, start, &mut product[start..][..1]);
    }
    let mut acc = [0.0f64; 8];
    let chunks = n_lanes / 8 * 8;
    for (w8, p8) in weights[..chunks]
        .chunks_exact(8)
        .zip(product[..chunks].chunks_exact(8))
    {
        for j in 0..8 {
            acc[j] += w8[j] / p8[j];
        }
    }
    let tail: f64 = weights[chunks..]
        .iter()
        .zip(&product[chunks..])
        .map(|(w, p)| w / p)
        .sum();
    acc.iter().sum::<f64>() + tail
}

/// Π_i S_i of lanes `start..start + B` for the answer `ranking` into `out`, the suffix sums
/// and products held in registers across the positions.
#[inline(always)]
fn suffix_products<const B: usize>(
    ranking: &[usize],
    n_lanes: usize,
    scaled: &[f64],
    start: usize,
    out: &mut [f64],
) {
    let mut s = [0.0f64; B];
    let mut p = [1.0f64; B];
    for &pos in ranking.iter().rev() {
        let row = &scaled[pos * n_lanes + start..][..B];
        for j in 0..B {
            s[j] += row[j];
            p[j] *= s[j];
        }
    }
    out.copy_from_slice(&p);
}

/// The answer of `lane` into `ranking` (query positions, best first): each of the K − 1 picks
/// takes the remaining position whose cumulative weight (`scaled`, in the order the positions
/// remain) first exceeds its uniform times the remaining total. Queries of up to 16 items keep
/// the positions left and their weights in arrays on the stack (a `Vec::remove` calls memmove).
#[inline(always)]
fn draw_ranking(
    scaled: &[f64],
    n_lanes: usize,
    lane: usize,
    uniforms: &[f64],
    k: usize,
    ranking: &mut Vec<usize>,
    remaining: &mut Vec<usize>,
) {
    if k > 16 {
        return draw_ranking_long(scaled, n_lanes, lane, uniforms, k, ranking, remaining);
    }
    ranking.clear();
    let (mut left, mut weight) = ([0usize; 16], [0.0f64; 16]);
    for p in 0..k {
        left[p] = p;
        weight[p] = scaled[p * n_lanes + lane];
    }
    let mut len = k;
    for &uj in uniforms {
        // Summed from −0 in order, as f64's `Sum` does.
        let total_w = weight[..len].iter().fold(-0.0, |a, &w| a + w);
        let mut target = uj * total_w;
        let mut chosen = len - 1;
        for (idx, &w) in weight[..len].iter().enumerate() {
            target -= w;
            if target < 0.0 {
                chosen = idx;
                break;
            }
        }
        ranking.push(left[chosen]);
        for j in chosen..len - 1 {
            left[j] = left[j + 1];
            weight[j] = weight[j + 1];
        }
        len -= 1;
    }
    ranking.extend_from_slice(&left[..len]);
}

/// [`draw_ranking`] for a query of any size, the positions left in a `Vec`.
fn draw_ranking_long(
    scaled: &[f64],
    n_lanes: usize,
    lane: usize,
    uniforms: &[f64],
    k: usize,
    ranking: &mut Vec<usize>,
    remaining: &mut Vec<usize>,
) {
    ranking.clear();
    remaining.clear();
    remaining.extend(0..k);
    for &uj in uniforms {
        let total_w: f64 = remaining.iter().map(|&p| scaled[p * n_lanes + lane]).sum();
        let mut target = uj * total_w;
        let mut chosen = remaining.len() - 1;
        for (idx, &p) in remaining.iter().enumerate() {
            target -= scaled[p * n_lanes + lane];
            if target < 0.0 {
                chosen = idx;
                break;
            }
        }
        ranking.push(remaining.remove(chosen));
    }
    ranking.extend(remaining.iter().copied());
}

/// The index whose cumulative weight first exceeds `u` times the total. Not
/// [`crate::model::sample_index`] (rand's `WeightedIndex`): `u` is a stored uniform, shared by
/// every query of a search (common random numbers), and this runs in the search's hot loop.
#[inline]
fn pick(weights: &[f64], u: f64) -> usize {
    let total: f64 = weights.iter().sum();
    let mut target = u * total;
    for (i, w) in weights.iter().enumerate() {
        target -= w;
        if target < 0.0 {
            return i;
        }
    }
    weights.len() - 1
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Params;
    use crate::simd::Level;

    #[test]
    fn the_vector_copies_give_the_same_bits_as_the_baseline() {
        let (n, d, k) = (40, 4, 6);
        let mut rng = crate::rng::seeded(5);
        let features = Features::new(n, d, (0..n * d).map(|_| rng.gen_range(-2.0..2.0)).collect());
        // 13 samples × 2 modes = 26 lanes: a block of 16, one of 8 and two single lanes.
        let samples = (0..13)
            .map(|_| {
                let a: f64 = rng.gen_range(0.1..0.9);
                Params {
                    alpha: vec![a, 1.0 - a],
                    omega: (0..2 * d).map(|_| rng.gen_range(-3.0..3.0)).collect(),
                    d,
                }
            })
            .collect();
        let posterior = Posterior {
            samples,
            ln_posterior: vec![0.0; 13],
            acceptance: 1.0,
        };
        for kind in [ObjectiveKind::InfoGain, ObjectiveKind::Volume] {
            let objective = Objective::new(&features, &posterior, kind);
            for _ in 0..20 {
                let query = rand::seq::index::sample(&mut rng, n, k).into_vec();
                let noise: Vec<f64> = (0..objective.noise_len(k)).map(|_| rng.gen()).collect();
                let at = |level| {
                    let loss = Loss {
                        objective: &objective,
                        query: &query,
                        noise: &noise,
                        scratch: &mut Scratch::default(),
                    };
                    crate::simd::at(level, loss).to_bits()
                };
                // At the baseline the kernel is compiled for the build's target.
                let baseline = at(Level::Baseline);
                for level in Level::available() {
                    assert_eq!(at(level), baseline, "{level:?}, {kind:?} {query:?}");
                }
            }
        }
    }

    /// The stack-array draw of queries up to 16 items picks what the `Vec` draw picks, for
    /// uniforms anywhere in [0, 1) and weights of many scales (one is 1, as after the shift).
    #[test]
    fn both_answer_draws_pick_the_same_ranking() {
        let mut rng = crate::rng::seeded(21);
        let n_lanes = 3;
        for k in 2..=16 {
            for _ in 0..200 {
                let mut scaled: Vec<f64> = (0..k * n_lanes)
                    .map(|_| (-rng.gen_range(0.0..30.0f64)).exp())
                    .collect();
                scaled[rng.gen_range(0..k) * n_lanes + 1] = 1.0;
                let uniforms: Vec<f64> = (0..k - 1).map(|_| rng.gen()).collect();
                let (mut short, mut long, mut rest) = (Vec::new(), Vec::new(), Vec::new());
                draw_ranking(&scaled, n_lanes, 1, &uniforms, k, &mut short, &mut rest);
                draw_ranking_long(&scaled, n_lanes, 1, &uniforms, k, &mut long, &mut rest);
                assert_eq!(short, long, "k = {k}");
                let mut sorted = short.clone();
                sorted.sort_unstable();
                assert_eq!(sorted, (0..k).collect::<Vec<_>>());
            }
        }
    }

    /// Answers drawn twice in one evaluation reuse the first one's lane sums: the loss equals
    /// the exact log-space sum over every sample's own answer. The posterior here has a few
    /// sharp samples repeated, so most of the 40 answers repeat an earlier one.
    #[test]
    fn repeated_answers_reuse_their_sums_and_match_the_exact_loss() {
        let (n, d, k) = (30, 3, 5);
        let mut rng = crate::rng::seeded(9);
        let features = Features::new(n, d, (0..n * d).map(|_| rng.gen_range(-2.0..2.0)).collect());
        let distinct: Vec<Params> = (0..3)
            .map(|_| Params {
                alpha: vec![0.7, 0.3],
                omega: (0..2 * d).map(|_| rng.gen_range(-6.0..6.0)).collect(),
                d,
            })
            .collect();
        let samples: Vec<Params> = (0..40).map(|i| distinct[i % 3].clone()).collect();
        let posterior = Posterior {
            ln_posterior: vec![0.0; samples.len()],
            samples,
            acceptance: 1.0,
        };
        let objective = Objective::new(&features, &posterior, ObjectiveKind::InfoGain);
        for _ in 0..10 {
            let query = rand::seq::index::sample(&mut rng, n, k).into_vec();
            let noise: Vec<f64> = (0..objective.noise_len(k)).map(|_| rng.gen()).collect();
            let mut scratch = Scratch::default();
            let fast = objective.loss(&query, &noise, &mut scratch);
            assert!(
                scratch.seen_keys.len() < 40,
                "{} distinct answers of 40: nothing repeated, nothing reused",
                scratch.seen_keys.len()
            );
            // The same answers, each scored on its own in log space.
            let mut exact = 0.0;
            for i in 0..objective.samples {
                let u = &noise[i * k..(i + 1) * k];
                let mode = pick(&objective.alpha[i * 2..i * 2 + 2], u[0]);
                let lane = i * 2 + mode;
                let (mut ranking, mut remaining) = (Vec::new(), (0..k).collect::<Vec<_>>());
                for &uj in &u[1..] {
                    let w = |p: usize| scratch.scaled[p * 80 + lane];
                    let mut target = uj * remaining.iter().map(|&p| w(p)).sum::<f64>();
                    let mut chosen = remaining.len() - 1;
                    for (idx, &p) in remaining.iter().enumerate() {
                        target -= w(p);
                        if target < 0.0 {
                            chosen = idx;
                            break;
                        }
                    }
                    ranking.push(remaining.remove(chosen));
                }
                ranking.extend(remaining);
                let (ln_sum, ln_own) = objective.ln_probabilities(&scratch.rewards, &ranking, i);
                exact += ln_sum - ln_own;
            }
            assert!(
                (fast - exact).abs() < 1e-9 * exact.abs().max(1.0),
                "{fast} vs {exact}"
            );
        }
    }
}
