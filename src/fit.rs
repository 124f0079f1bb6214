//! Many annotators pooled (`mixrank fit`): one mixture of Plackett–Luce models learned from the
//! sessions of several annotators on one set, and each annotator's responsibility over its modes.
//!
//! Two models:
//! - [`PoolModel::PerAnnotator`] (the default): all of one annotator's rankings come from one
//!   mode, drawn with probability α: P(D) = Π_a Σ_m α_m Π_{x ∈ D_a} P(x | ω_m). This is the case
//!   of people who each have their own preference.
//! - [`PoolModel::PerRanking`]: the paper's mixture, each ranking drawing its own mode (as in its
//!   user study, where the instruction was drawn per query); an annotator's responsibility is the
//!   mean over its rankings.
//!
//! Both are fitted by expectation–maximisation to the MAP under the engine's prior (Gaussian on
//! ω, Dirichlet on α), from several random starts, keeping the best: the E-step gives each group
//! (an annotator, or a ranking) its responsibilities, the M-step refits α in closed form and each
//! ω_m by gradient ascent on its responsibility-weighted, concave log posterior. Responsibilities
//! are reported at the MAP. Modes come out sorted by decreasing α.

use rand::Rng;
use rand_distr::StandardNormal;
use serde::Serialize;

use crate::inference::{sample_allocations_until, MhParams, SparseModes};
use crate::model::features::permutations;
use crate::model::{ln_sum_exp, Answer, Features, LnLikelihood, Params, Prior};
use crate::{Error, Result};

/// Which mixture [`fit`] learns.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PoolModel {
    /// All of an annotator's rankings come from one mode.
    PerAnnotator,
    /// Each ranking draws its mode (the paper's model).
    PerRanking,
}

/// Settings of [`fit`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FitConfig {
    /// Mixture components M.
    pub modes: usize,
    /// Which mixture.
    pub model: PoolModel,
    /// The prior (the engine's by default).
    pub prior: Prior,
    /// Random starts of EM; the best log posterior wins.
    pub restarts: usize,
    /// EM iterations per start (it stops earlier once the log posterior settles).
    pub iterations: usize,
    /// Seed of the starts.
    pub seed: u64,
}

impl Default for FitConfig {
    fn default() -> Self {
        FitConfig {
            modes: 2,
            model: PoolModel::PerAnnotator,
            prior: Prior::default(),
            restarts: 10,
            iterations: 100,
            seed: 0,
        }
    }
}

/// The fitted mixture and each annotator's responsibilities.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Fit {
    /// The MAP mixture, modes by decreasing α.
    pub params: Params,
    /// Its unnormalised log posterior.
    pub ln_posterior: f64,
    /// Per annotator, P(mode m | its rankings) at the MAP (per-ranking model: the mean over
    /// its rankings).
    pub responsibilities: Vec<Vec<f64>>,
    /// Rankings that taught something, per annotator (skipped queries teach nothing).
    pub rankings: Vec<usize>,
}

impl Fit {
    /// Each annotator's most responsible mode.
    pub fn assignments(&self) -> Vec<usize> {
        self.responsibilities
            .iter()
            .map(|r| {
                r.iter()
                    .enumerate()
                    .max_by(|a, b| a.1.total_cmp(b.1))
                    .map_or(0, |(m, _)| m)
            })
            .collect()
    }
}

/// One EM group: the answers whose mode is shared.
struct Group {
    likelihood: LnLikelihood,
    annotator: usize,
}

/// Why sessions without an informative answer are refused.
const NOTHING_TO_LEARN: &str =
    "hold no ranking to learn from: no answer, or only answers that tie every trajectory shown";

/// Fits the pooled mixture to `annotators` (each a list of answers over `features`).
pub fn fit(features: &Features, annotators: &[Vec<Answer>], config: &FitConfig) -> Result<Fit> {
    config.prior.validate()?;
    if config.modes == 0 {
        return Err(Error::param("modes", "must be at least 1"));
    }
    if config.restarts == 0 || config.iterations == 0 {
        return Err(Error::param(
            "fit",
            "restarts and iterations must be at least 1",
        ));
    }
    let useful = |a: &&Answer| a.factors() > 0;
    let rankings: Vec<usize> = annotators
        .iter()
        .map(|a| a.iter().filter(useful).count())
        .collect();
    if rankings.iter().sum::<usize>() == 0 {
        return Err(Error::param("sessions", NOTHING_TO_LEARN));
    }
    let groups: Vec<Group> = match config.model {
        PoolModel::PerAnnotator => annotators
            .iter()
            .enumerate()
            .filter(|(_, a)| a.iter().any(|x| useful(&x)))
            .map(|(i, a)| Group {
                likelihood: LnLikelihood::new(
                    features,
                    &a.iter().filter(useful).cloned().collect::<Vec<_>>(),
                ),
                annotator: i,
            })
            .collect(),
        PoolModel::PerRanking => annotators
            .iter()
            .enumerate()
            .flat_map(|(i, a)| {
                a.iter().filter(useful).map(move |x| Group {
                    likelihood: LnLikelihood::new(features, std::slice::from_ref(x)),
                    annotator: i,
                })
            })
            .collect(),
    };
    let d = features.d();
    let mut rng = crate::rng::seeded(config.seed);
    let mut best: Option<(Params, f64)> = None;
    for _ in 0..config.restarts {
        let start = config.prior.sample(config.modes, d, &mut rng);
        let (params, value) = em(&groups, start, &config.prior, config.iterations);
        if best.as_ref().is_none_or(|(_, v)| value > *v) {
            best = Some((params, value));
        }
    }
    let (params, ln_posterior) = best.ok_or_else(|| Error::invariant("no EM start ran"))?;
    let params = params.sorted_by_weight();
    let mut sums = vec![vec![0.0; config.modes]; annotators.len()];
    let mut counts = vec![0usize; annotators.len()];
    for g in &groups {
        let r = responsibilities(&g.likelihood, &params);
        for (s, x) in sums[g.annotator].iter_mut().zip(&r) {
            *s += x;
        }
        counts[g.annotator] += 1;
    }
    let responsibilities = sums
        .into_iter()
        .zip(&counts)
        .map(|(s, &n)| {
            if n == 0 {
                // Nothing learned from this annotator: the prior weights.
                params.alpha.clone()
            } else {
                s.into_iter().map(|x| x / n as f64).collect()
            }
        })
        .collect();
    Ok(Fit {
        params,
        ln_posterior,
        responsibilities,
        rankings,
    })
}

/// Settings of [`modes_posterior`]: the posterior over how many modes the sessions use.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AutoModesConfig {
    /// The most components considered, M_max.
    pub max_modes: usize,
    /// The sparse prior on α and the threshold of a component in use.
    pub sparse: SparseModes,
    /// The sampler: chains (one sample each), sweeps per chain, random-walk step on ω.
    pub mh: MhParams,
}

impl Default for AutoModesConfig {
    fn default() -> Self {
        AutoModesConfig {
            max_modes: crate::inference::DEFAULT_MAX_MODES,
            sparse: SparseModes::default(),
            // Offline: longer chains than the annotation loop's.
            mh: MhParams {
                steps: 600,
                ..MhParams::default()
            },
        }
    }
}

/// The posterior over the number of modes the annotators' answers use, entry m the probability
/// that m + 1 components are in use: an over-sized mixture of `max_modes` under a sparse
/// Dirichlet prior ([`crate::inference::sample_allocations_until`]) whose units are the annotators
/// (per-annotator model) or the rankings (per-ranking model). `mixrank fit --modes auto`
/// then fits the most probable number with [`fit`].
pub fn modes_posterior(
    features: &Features,
    annotators: &[Vec<Answer>],
    model: PoolModel,
    prior: &Prior,
    config: &AutoModesConfig,
    seed: u64,
) -> Result<Vec<f64>> {
    prior.validate()?;
    config.sparse.validate()?;
    config.mh.validate()?;
    if config.max_modes < 2 {
        return Err(Error::param("max modes", "must be at least 2"));
    }
    let answers: Vec<Answer> = annotators
        .iter()
        .flat_map(|a| a.iter().filter(|x| x.factors() > 0).cloned())
        .collect();
    if answers.is_empty() {
        return Err(Error::param("sessions", NOTHING_TO_LEARN));
    }
    let mut units = Vec::new();
    let mut first = 0;
    for a in annotators {
        let n = a.iter().filter(|x| x.factors() > 0).count();
        if n > 0 {
            units.push(first..first + n);
        }
        first += n;
    }
    let likelihood = LnLikelihood::new(features, &answers);
    let units = match model {
        PoolModel::PerAnnotator => Some(units.as_slice()),
        PoolModel::PerRanking => None,
    };
    let posterior = sample_allocations_until(
        &likelihood,
        prior,
        config.sparse.concentration,
        config.max_modes,
        features.d(),
        &config.mh,
        units,
        None,
        &mut crate::rng::seeded(seed),
        &|| false,
    )
    .ok_or_else(|| Error::invariant("a sampler that is never cancelled stopped"))?;
    Ok(config.sparse.modes_posterior(&posterior, config.max_modes))
}

/// ln P(D_g | ω_m) per mode.
fn ln_per_mode(likelihood: &LnLikelihood, params: &Params) -> Vec<f64> {
    (0..params.modes())
        .map(|m| likelihood.ln_likelihood(&single(params.omega(m))))
        .collect()
}

/// A one-mode mixture with weights `omega`.
fn single(omega: &[f64]) -> Params {
    Params {
        alpha: vec![1.0],
        omega: omega.to_vec(),
        d: omega.len(),
    }
}

/// P(mode m | D_g) under `params`.
fn responsibilities(likelihood: &LnLikelihood, params: &Params) -> Vec<f64> {
    let terms: Vec<f64> = ln_per_mode(likelihood, params)
        .iter()
        .zip(&params.alpha)
        .map(|(l, a)| a.ln() + l)
        .collect();
    let total = ln_sum_exp(&terms);
    terms.iter().map(|t| (t - total).exp()).collect()
}

/// The log posterior of the grouped mixture: Σ_g ln Σ_m α_m P(D_g | ω_m) + ln P(Θ).
fn ln_posterior(groups: &[Group], params: &Params, prior: &Prior) -> f64 {
    let lik: f64 = groups
        .iter()
        .map(|g| {
            let terms: Vec<f64> = ln_per_mode(&g.likelihood, params)
                .iter()
                .zip(&params.alpha)
                .map(|(l, a)| a.ln() + l)
                .collect();
            ln_sum_exp(&terms)
        })
        .sum();
    lik + prior.ln_prior(params)
}

/// EM from `start`; returns the result and its log posterior.
fn em(groups: &[Group], start: Params, prior: &Prior, iterations: usize) -> (Params, f64) {
    let modes = start.modes();
    let d = start.d;
    let mut params = start;
    let mut value = ln_posterior(groups, &params, prior);
    for _ in 0..iterations {
        // E-step.
        let resp: Vec<Vec<f64>> = groups
            .iter()
            .map(|g| responsibilities(&g.likelihood, &params))
            .collect();
        // M-step: α by the Dirichlet MAP (floored so no mode dies numerically), ω by ascent.
        let c = prior.concentration;
        let totals: Vec<f64> = (0..modes)
            .map(|m| resp.iter().map(|r| r[m]).sum())
            .collect();
        let denominator = groups.len() as f64 + modes as f64 * (c - 1.0);
        let mut next = params.clone();
        for (a, total) in next.alpha.iter_mut().zip(&totals) {
            *a = ((total + c - 1.0) / denominator).max(1e-6);
        }
        let norm: f64 = next.alpha.iter().sum();
        next.alpha.iter_mut().for_each(|a| *a /= norm);
        for m in 0..modes {
            let weights: Vec<f64> = resp.iter().map(|r| r[m]).collect();
            let omega = ascend(groups, &weights, params.omega(m), prior, 60);
            next.omega[m * d..(m + 1) * d].copy_from_slice(&omega);
        }
        let next_value = ln_posterior(groups, &next, prior);
        let settled = (next_value - value).abs() < 1e-7 * (1.0 + value.abs());
        if next_value >= value - 1e-9 {
            params = next;
            value = next_value;
        }
        if settled {
            break;
        }
    }
    (params, value)
}

/// Maximises Σ_g w_g ln P(D_g | ω) + ln P(ω) by gradient ascent with backtracking (the
/// objective is concave: a Plackett–Luce log likelihood of linear rewards plus a Gaussian).
fn ascend(
    groups: &[Group],
    weights: &[f64],
    start: &[f64],
    prior: &Prior,
    steps: usize,
) -> Vec<f64> {
    let d = start.len();
    let s2 = prior.omega_std * prior.omega_std;
    let objective = |omega: &[f64], grad: Option<&mut Vec<f64>>| -> f64 {
        let p = single(omega);
        let mut total = prior.ln_omega(omega);
        let mut g_total = vec![0.0; d];
        let (mut g, mut gl) = (vec![0.0; d], vec![0.0; 1]);
        for (group, &w) in groups.iter().zip(weights) {
            if w < 1e-12 {
                continue;
            }
            total += w * group.likelihood.ln_likelihood_grad(&p, &mut g, &mut gl);
            for (t, x) in g_total.iter_mut().zip(&g) {
                *t += w * x;
            }
        }
        if let Some(out) = grad {
            *out = g_total
                .iter()
                .zip(omega)
                .map(|(gt, o)| gt - o / s2)
                .collect();
        }
        total
    };
    let mut omega = start.to_vec();
    let mut grad = vec![0.0; d];
    let mut value = objective(&omega, Some(&mut grad));
    let mut rate = 0.1;
    for _ in 0..steps {
        let norm: f64 = grad.iter().map(|g| g * g).sum::<f64>().sqrt();
        if norm < 1e-8 {
            break;
        }
        let mut improved = false;
        for _ in 0..30 {
            let trial: Vec<f64> = omega.iter().zip(&grad).map(|(o, g)| o + rate * g).collect();
            let v = objective(&trial, None);
            if v > value {
                omega = trial;
                value = objective(&omega, Some(&mut grad));
                rate *= 1.5;
                improved = true;
                break;
            }
            rate *= 0.5;
        }
        if !improved {
            break;
        }
    }
    omega
}

/// Simulated annotators, for tests and measurements: `count` annotators, each of one of the
/// `truth`'s modes (drawn by its α), each answering `rankings` random queries of `query_size`
/// items with a ranking sampled from its mode. Returns the answers and each annotator's mode.
pub fn simulated_annotators<R: Rng + ?Sized>(
    features: &Features,
    truth: &Params,
    count: usize,
    rankings: usize,
    query_size: usize,
    rng: &mut R,
) -> (Vec<Vec<Answer>>, Vec<usize>) {
    let mut modes = Vec::with_capacity(count);
    let mut all = Vec::with_capacity(count);
    for _ in 0..count {
        let u: f64 = rng.gen();
        let mut acc = 0.0;
        let mut mode = truth.modes() - 1;
        for (m, a) in truth.alpha.iter().enumerate() {
            acc += a;
            if u < acc {
                mode = m;
                break;
            }
        }
        let omega = truth.omega(mode);
        let answers = (0..rankings)
            .map(|_| {
                let query = rand::seq::index::sample(rng, features.n(), query_size).into_vec();
                let rewards: Vec<f64> = query
                    .iter()
                    .map(|&i| features.row(i).iter().zip(omega).map(|(x, w)| x * w).sum())
                    .collect();
                let order = crate::model::sample_plackett_luce(&rewards, rng);
                let ranking = order.iter().map(|&p| query[p]).collect();
                Answer {
                    query,
                    ranking,
                    ties: Vec::new(),
                }
            })
            .collect();
        modes.push(mode);
        all.push(answers);
    }
    (all, modes)
}

/// The share of annotators whose most responsible mode is their true one, under the best
/// matching of fitted to true modes (labels are arbitrary).
pub fn assignment_accuracy(assigned: &[usize], truth: &[usize], modes: usize) -> f64 {
    if truth.is_empty() {
        return 1.0;
    }
    let mut best = 0;
    for perm in permutations(&(0..modes).collect::<Vec<_>>()) {
        let right = assigned
            .iter()
            .zip(truth)
            .filter(|(a, t)| perm[**a] == **t)
            .count();
        best = best.max(right);
    }
    best as f64 / truth.len() as f64
}

/// Draws a random truth for [`simulated_annotators`]: `modes` reward vectors from the prior,
/// equal weights.
pub fn random_truth<R: Rng + ?Sized>(modes: usize, d: usize, rng: &mut R) -> Params {
    Params {
        alpha: vec![1.0 / modes as f64; modes],
        omega: (0..modes * d).map(|_| rng.sample(StandardNormal)).collect(),
        d,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn features() -> Features {
        let mut rng = crate::rng::seeded(3);
        let data: Vec<f64> = (0..200 * 4).map(|_| rng.sample(StandardNormal)).collect();
        Features::new(200, 4, data)
    }

    #[test]
    fn permutations_cover_every_order_once() {
        let p = permutations(&[0, 1, 2]);
        assert_eq!(p.len(), 6);
        let mut sorted = p.clone();
        sorted.sort();
        sorted.dedup();
        assert_eq!(sorted.len(), 6);
    }

    #[test]
    fn two_clear_groups_of_annotators_are_told_apart() {
        let f = features();
        let truth = Params {
            alpha: vec![0.5, 0.5],
            omega: vec![2.0, 0.0, 0.0, 0.0, -2.0, 0.0, 0.0, 0.0],
            d: 4,
        };
        let mut rng = crate::rng::seeded(5);
        let (answers, modes) = simulated_annotators(&f, &truth, 8, 10, 6, &mut rng);
        let pooled = fit(&f, &answers, &FitConfig::default()).unwrap();
        assert_eq!(assignment_accuracy(&pooled.assignments(), &modes, 2), 1.0);
        // Confident, and the modes point where the truth does.
        for r in &pooled.responsibilities {
            assert!(r.iter().copied().fold(0.0, f64::max) > 0.95, "{r:?}");
        }
        let first: Vec<f64> = pooled.params.omega(0).to_vec();
        assert!(first[0].abs() > 1.0, "{first:?}");
        // The per-ranking model learns the same two directions.
        let per_ranking = FitConfig {
            model: PoolModel::PerRanking,
            ..FitConfig::default()
        };
        let per_ranking = fit(&f, &answers, &per_ranking).unwrap();
        assert!(per_ranking.params.omega(0)[0].abs() > 1.0);
    }

    #[test]
    fn sessions_without_rankings_are_refused() {
        let f = features();
        let skipped = vec![vec![Answer {
            query: vec![0, 1, 2],
            ranking: vec![],
            ties: Vec::new(),
        }]];
        assert!(fit(&f, &skipped, &FitConfig::default()).is_err());
    }
}
