//! The number of modes learned from the answers (`--modes auto`): an over-sized mixture of
//! M_max components under a sparse Dirichlet prior on α, sampled with the answers' allocations
//! to components made explicit, so that unneeded components empty out (Malsiner-Walli,
//! Frühwirth-Schnatter & Grün, Stat. Comput. 2016, "sparse finite mixtures").
//!
//! A chain keeps, beside Θ = (α, ω), the component z_u of every unit u (one answer, or all the
//! answers of one annotator) and sweeps:
//!
//! 1. α | z ~ Dirichlet(e0 + n_1, …, e0 + n_M), exact (n_m: units allocated to m);
//! 2. per component m: an empty one draws ω_m from its prior, exactly; a used one takes one
//!    Gaussian random-walk step of σ_MH on ω_m, accepted on the likelihood of its own units;
//! 3. z_u | z_-u, ω ∝ (n_m,-u + e0) Π_{a ∈ u} P(x_a | ω_m), exact, α integrated out (a
//!    collapsed step: with α given, an emptied component would almost never refill);
//!
//! and after the last sweep α | z once more, so the sample's weights match its allocations.
//! Every chain starts with every component in use (units spread at random), so the sweeps
//! mostly empty components, and an empty one refills when some unit fits its fresh ω well
//! enough to outweigh the prior's e0. As in the paper's sampler, many short chains each give
//! their last state.
//!
//! With the paper's Dirichlet(1) in place of the sparse one, the same sweeps sample a mixture of
//! a fixed M ([`Sampler::Allocations`], an option beside the paper's sampler): α is then drawn
//! exactly instead of by an independence proposal, and each ω_m moves on its own answers.

use std::ops::Range;

use rand::{Rng, SeedableRng};
use rand_distr::{Distribution, Gamma, StandardNormal};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::metropolis::{Cancelled, MhParams, Posterior, CANCEL_CHECK_EVERY};
use crate::model::{ln_sum_exp, LikelihoodScratch, LnLikelihood, Params, Prior};
use crate::rng;
use crate::{Error, Result};

/// Settings of `--modes auto`; the number of components M_max is the engine's `modes`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct SparseModes {
    /// The sparse Dirichlet concentration e0 on α (replaces the prior's `concentration`).
    pub concentration: f64,
    /// A component is in use (non-empty) when its weight α_m exceeds this.
    pub threshold: f64,
}

impl Default for SparseModes {
    fn default() -> Self {
        SparseModes {
            concentration: 0.05,
            // α | z ~ Dirichlet(e0 + n_m): of 30 answers, a component given one or two has a
            // weight above 0.02 about half or nine times in ten, an empty one almost never;
            // at 0.05 the rarest mode of a truth went uncounted (measured in docs/modes.md).
            threshold: 0.02,
        }
    }
}

/// M_max of `--modes auto` unless told otherwise.
pub const DEFAULT_MAX_MODES: usize = 5;

impl SparseModes {
    /// Checks both values.
    pub fn validate(&self) -> Result<()> {
        if !(self.concentration.is_finite() && self.concentration > 0.0) {
            return Err(Error::param(
                "sparse concentration",
                "must be positive and finite",
            ));
        }
        if !(self.threshold > 0.0 && self.threshold < 0.5) {
            return Err(Error::param(
                "sparse threshold",
                "must lie strictly between 0 and 0.5",
            ));
        }
        Ok(())
    }

    /// Components of `params` in use: weight above the threshold.
    pub fn modes_in_use(&self, params: &Params) -> usize {
        params
            .alpha
            .iter()
            .filter(|&&a| a > self.threshold)
            .count()
            .max(1)
    }

    /// The posterior over the number of components in use: entry m is the share of samples
    /// with m + 1 components in use (`modes` entries).
    pub fn modes_posterior(&self, posterior: &Posterior, modes: usize) -> Vec<f64> {
        let mut counts = vec![0.0; modes.max(1)];
        for sample in &posterior.samples {
            counts[self.modes_in_use(sample).min(modes) - 1] += 1.0;
        }
        let n = posterior.samples.len().max(1) as f64;
        counts.iter().map(|c| c / n).collect()
    }

    /// `params` reduced to its components in use, weights renormalised, heaviest first.
    pub fn in_use(&self, params: &Params) -> Params {
        let sorted = params.sorted_by_weight();
        let keep = self.modes_in_use(&sorted);
        let total: f64 = sorted.alpha[..keep].iter().sum();
        Params {
            alpha: sorted.alpha[..keep].iter().map(|a| a / total).collect(),
            omega: sorted.omega[..keep * sorted.d].to_vec(),
            d: sorted.d,
        }
    }
}

/// The most probable entry of a posterior over mode counts, as a count (ties: the fewer).
pub fn most_probable_modes(modes_posterior: &[f64]) -> usize {
    let mut best = 0;
    for (m, &p) in modes_posterior.iter().enumerate() {
        if p > modes_posterior[best] {
            best = m;
        }
    }
    best + 1
}

/// Samples a mixture's posterior with explicit allocations under a Dirichlet(`concentration`)
/// prior on α (the prior's own concentration is not used): one sample per chain, `modes`
/// components each (M_max for a sparse mixture), with its log posterior under the mixture
/// likelihood of `units`. `units` splits the answers into groups that share one component
/// (contiguous ranges covering every answer once); `None`: every answer is its own unit, the
/// paper's per-ranking mixture. With `params.warm_start`, chain c goes on from sample
/// c of `previous` (its ω and α, the units allocated afresh to them) instead of from the prior.
/// `None` is returned soon after `cancelled` turns true.
// The sampler's whole context, as in `sample_posterior_until`, plus the units.
#[allow(clippy::too_many_arguments)]
pub fn sample_allocations_until<R: Rng + ?Sized>(
    likelihood: &LnLikelihood,
    prior: &Prior,
    concentration: f64,
    modes: usize,
    d: usize,
    params: &MhParams,
    units: Option<&[Range<usize>]>,
    previous: Option<&Posterior>,
    rng: &mut R,
    cancelled: Cancelled<'_>,
) -> Option<Posterior> {
    let singletons: Vec<Range<usize>>;
    let units = match units {
        Some(u) => u,
        None => {
            singletons = (0..likelihood.len()).map(|a| a..a + 1).collect();
            &singletons
        }
    };
    let prior = &Prior {
        concentration,
        ..*prior
    };
    let seeds: Vec<u64> = (0..params.chains).map(|_| rng.gen()).collect();
    let starts: Vec<Option<&Params>> = (0..params.chains)
        .map(|c| match previous {
            Some(p) if params.warm_start && p.modes() == modes && !p.samples.is_empty() => {
                Some(&p.samples[c % p.samples.len()])
            }
            _ => None,
        })
        .collect();
    let results: Option<Vec<(Params, f64, usize)>> = seeds
        .par_iter()
        .zip(starts.par_iter())
        .map(|(&seed, start)| {
            let mut chain_rng = rng::Rng::seed_from_u64(seed);
            let mut chain = match start {
                Some(theta) => {
                    Chain::resume(likelihood, prior, (*theta).clone(), units, &mut chain_rng)
                }
                None => Chain::start(likelihood, prior, modes, d, units, &mut chain_rng),
            };
            let mut accepted = 0;
            for step in 0..params.steps {
                if step % CANCEL_CHECK_EVERY == 0 && cancelled() {
                    return None;
                }
                accepted += chain.sweep(params.step_size, &mut chain_rng);
            }
            // The last z moved after this sweep's α: draw α for it, so a sample's weights
            // say which components its answers use.
            let counts = chain.counts();
            chain.draw_alpha(&counts, &mut chain_rng);
            let ln_posterior = chain.ln_posterior();
            Some((chain.theta, ln_posterior, accepted))
        })
        .collect();
    // Per component update; an empty component's exact draw from its prior counts as not
    // accepted, so with components emptying this is below the random walk's own rate.
    Some(Posterior::from_chains(
        results?,
        params.chains * params.steps * modes,
    ))
}

/// An index drawn with probability ∝ exp(`ln_weights`), which it overwrites.
fn draw_from_logs<R: Rng>(ln_weights: &mut [f64], rng: &mut R) -> usize {
    let mx = ln_weights.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    for w in ln_weights.iter_mut() {
        *w = (*w - mx).exp();
    }
    crate::model::sample_index(ln_weights, rng)
}

/// One chain's state: Θ, the allocations, and ln P(x_a | ω_m) of every answer under every
/// component's current ω (`ln_p[m][a]`).
struct Chain<'a> {
    likelihood: &'a LnLikelihood,
    /// Its concentration is the Dirichlet's on α.
    prior: &'a Prior,
    units: &'a [Range<usize>],
    theta: Params,
    z: Vec<usize>,
    ln_p: Vec<Vec<f64>>,
    proposal_ln_p: Vec<f64>,
    scratch: LikelihoodScratch,
}

impl<'a> Chain<'a> {
    fn start<R: Rng>(
        likelihood: &'a LnLikelihood,
        prior: &'a Prior,
        modes: usize,
        d: usize,
        units: &'a [Range<usize>],
        rng: &mut R,
    ) -> Self {
        let omega = (0..modes * d)
            .map(|_| prior.omega_std * rng.sample::<f64, _>(StandardNormal))
            .collect();
        let theta = Params {
            alpha: vec![1.0 / modes as f64; modes],
            omega,
            d,
        };
        let z = units.iter().map(|_| rng.gen_range(0..modes)).collect();
        Self::with(likelihood, prior, units, theta, z)
    }

    /// A chain in state (`theta`, `z`), its `ln_p` computed.
    fn with(
        likelihood: &'a LnLikelihood,
        prior: &'a Prior,
        units: &'a [Range<usize>],
        theta: Params,
        z: Vec<usize>,
    ) -> Self {
        let (modes, n) = (theta.modes(), likelihood.len());
        let mut chain = Chain {
            likelihood,
            prior,
            units,
            theta,
            z,
            ln_p: vec![vec![0.0; n]; modes],
            proposal_ln_p: vec![0.0; n],
            scratch: LikelihoodScratch::default(),
        };
        for m in 0..modes {
            chain.refresh(m);
        }
        chain
    }

    /// A chain that goes on from `theta`, a sample of the posterior before the newest answers:
    /// every unit is allocated to a component with probability ∝ α_m Π_{a ∈ u} P(x_a | ω_m),
    /// so the first sweep starts from allocations that fit the sample.
    fn resume<R: Rng>(
        likelihood: &'a LnLikelihood,
        prior: &'a Prior,
        theta: Params,
        units: &'a [Range<usize>],
        rng: &mut R,
    ) -> Self {
        let mut chain = Self::with(likelihood, prior, units, theta, vec![0; units.len()]);
        let mut weights = vec![0.0; chain.theta.modes()];
        for (u, unit) in units.iter().enumerate() {
            for (m, w) in weights.iter_mut().enumerate() {
                *w = chain.theta.alpha[m].ln() + Self::unit_ln_p(&chain.ln_p[m], unit);
            }
            chain.z[u] = draw_from_logs(&mut weights, rng);
        }
        chain
    }

    /// Recomputes `ln_p[m]` for the current ω_m.
    fn refresh(&mut self, m: usize) {
        let omega = self.theta.omega(m);
        self.likelihood
            .ln_answers_one_mode(omega, &mut self.scratch, &mut self.ln_p[m]);
    }

    fn unit_ln_p(ln_p: &[f64], unit: &Range<usize>) -> f64 {
        ln_p[unit.clone()].iter().sum()
    }

    /// The units allocated to each component.
    fn counts(&self) -> Vec<usize> {
        let mut counts = vec![0usize; self.theta.modes()];
        for &m in &self.z {
            counts[m] += 1;
        }
        counts
    }

    /// α | z ~ Dirichlet(e0 + n_1, …, e0 + n_M), exact.
    fn draw_alpha<R: Rng>(&mut self, counts: &[usize], rng: &mut R) {
        let mut total = 0.0;
        for (a, &n) in self.theta.alpha.iter_mut().zip(counts) {
            let g = Gamma::new(self.prior.concentration + n as f64, 1.0)
                .map(|g| g.sample(rng))
                .unwrap_or(f64::MIN_POSITIVE);
            *a = g.max(f64::MIN_POSITIVE);
            total += *a;
        }
        for a in self.theta.alpha.iter_mut() {
            *a = (*a / total).max(f64::MIN_POSITIVE);
        }
    }

    /// One sweep (α, every ω_m, every z_u); returns the accepted ω proposals.
    fn sweep<R: Rng>(&mut self, step_size: f64, rng: &mut R) -> usize {
        let modes = self.theta.modes();
        let d = self.theta.d;
        let mut counts = self.counts();
        // 1. α | z. Steps 2 and 3 do not read it (step 3 integrates α out), so this only
        // keeps the chain's state whole; it stays so that the seeded runs measured in
        // docs/modes.md reproduce.
        self.draw_alpha(&counts, rng);
        // 2. ω_m | z, x.
        let mut accepted = 0;
        let mut proposal = vec![0.0; d];
        for (m, &count) in counts.iter().enumerate() {
            if count == 0 {
                for w in &mut self.theta.omega[m * d..(m + 1) * d] {
                    *w = self.prior.omega_std * rng.sample::<f64, _>(StandardNormal);
                }
                self.refresh(m);
                continue;
            }
            for (p, c) in proposal.iter_mut().zip(self.theta.omega(m)) {
                *p = c + step_size * rng.sample::<f64, _>(StandardNormal);
            }
            self.likelihood.ln_answers_one_mode(
                &proposal,
                &mut self.scratch,
                &mut self.proposal_ln_p,
            );
            let mut current = self.prior.ln_omega(self.theta.omega(m));
            let mut proposed = self.prior.ln_omega(&proposal);
            for (unit, &zu) in self.units.iter().zip(&self.z) {
                if zu == m {
                    current += Self::unit_ln_p(&self.ln_p[m], unit);
                    proposed += Self::unit_ln_p(&self.proposal_ln_p, unit);
                }
            }
            let ln_u = rng.gen::<f64>().ln();
            // A NaN proposal (non-finite features) is never accepted.
            if ln_u < proposed - current {
                self.theta.omega[m * d..(m + 1) * d].copy_from_slice(&proposal);
                std::mem::swap(&mut self.ln_p[m], &mut self.proposal_ln_p);
                accepted += 1;
            }
        }
        // 3. z | ω with α integrated out, one unit at a time: P(z_u = m | z_-u) ∝ n_m,-u + e0.
        // Given α instead, an empty component's weight is a Beta(e0, ·) draw, almost always
        // far below its mean e0 / (n + M e0), so an emptied component would hardly ever refill
        // even where the answers call for it.
        let mut weights = vec![0.0; modes];
        for (u, unit) in self.units.iter().enumerate() {
            counts[self.z[u]] -= 1;
            for (m, w) in weights.iter_mut().enumerate() {
                *w = (counts[m] as f64 + self.prior.concentration).ln()
                    + Self::unit_ln_p(&self.ln_p[m], unit);
            }
            self.z[u] = draw_from_logs(&mut weights, rng);
            counts[self.z[u]] += 1;
        }
        accepted
    }

    /// ln P(x | Θ) + ln P(Θ) of the current Θ, allocations summed out, with α's Dirichlet
    /// density (up to constants).
    fn ln_posterior(&self) -> f64 {
        let modes = self.theta.modes();
        let mut terms = vec![0.0; modes];
        let mut ln_lik = 0.0;
        for unit in self.units {
            for (m, t) in terms.iter_mut().enumerate() {
                *t = self.theta.alpha[m].ln() + Self::unit_ln_p(&self.ln_p[m], unit);
            }
            ln_lik += ln_sum_exp(&terms);
        }
        ln_lik + self.prior.ln_prior(&self.theta)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{Answer, Features};

    /// Warm chains go on from the previous samples: after one sweep each chain's heaviest
    /// component, which holds the answers, is one random-walk step from where it was; cold
    /// chains start from the prior and land elsewhere.
    #[test]
    fn warm_chains_go_on_from_the_previous_samples() {
        let (n, d) = (40, 3);
        let data = (0..n * d)
            .map(|i| ((i * 37 % 17) as f64 - 8.0) / 4.0)
            .collect();
        let features = Features::new(n, d, data);
        // Answers that follow ω = (1, −1, 2) exactly; the previous samples' first component
        // lies near it, the others point the other way.
        let reward = |i: usize| features.row(i)[0] - features.row(i)[1] + 2.0 * features.row(i)[2];
        let answers: Vec<Answer> = (0..10)
            .map(|t| {
                let query: Vec<usize> = (0..6).map(|k| (t * 6 + k) % n).collect();
                let mut ranking = query.clone();
                ranking.sort_by(|&a, &b| reward(b).total_cmp(&reward(a)));
                Answer::strict(query, ranking)
            })
            .collect();
        let likelihood = LnLikelihood::new(&features, &answers);
        let previous: Vec<(Params, f64, usize)> = (0..4)
            .map(|c| {
                let mut omega = [-2.0, 2.0, -4.0].repeat(3);
                omega[..d].copy_from_slice(&[1.0 + 0.1 * c as f64, -1.0, 2.0]);
                let theta = Params {
                    alpha: vec![1.0 - 2e-9, 1e-9, 1e-9],
                    omega,
                    d,
                };
                (theta, 0.0, 0)
            })
            .collect();
        let previous = Posterior::from_chains(previous, 4);
        let distances = |warm_start: bool| -> Vec<f64> {
            let params = MhParams {
                chains: 4,
                steps: 1,
                warm_start,
                ..MhParams::default()
            };
            let posterior = sample_allocations_until(
                &likelihood,
                &Prior::default(),
                0.05,
                3,
                d,
                &params,
                None,
                Some(&previous),
                &mut crate::rng::seeded(5),
                &|| false,
            )
            .expect("not cancelled");
            (0..4)
                .map(|c| {
                    let was = previous.samples[c].omega(0);
                    let sample = &posterior.samples[c];
                    let heaviest = (0..3)
                        .max_by(|&a, &b| sample.alpha[a].total_cmp(&sample.alpha[b]))
                        .expect("components");
                    crate::num::squared_distance(was, sample.omega(heaviest)).sqrt()
                })
                .collect()
        };
        // One step of σ = 0.15 on 3 coordinates, or none if it was refused.
        assert!(
            distances(true).iter().all(|&x| x < 0.8),
            "{:?}",
            distances(true)
        );
        assert!(
            distances(false).iter().any(|&x| x > 0.8),
            "{:?}",
            distances(false)
        );
    }

    #[test]
    fn in_use_drops_light_components_and_renormalises() {
        let sparse = SparseModes::default();
        let p = Params {
            alpha: vec![0.01, 0.6, 0.39],
            omega: vec![9.0, 1.0, 2.0],
            d: 1,
        };
        assert_eq!(sparse.modes_in_use(&p), 2);
        let kept = sparse.in_use(&p);
        assert_eq!(kept.omega, vec![1.0, 2.0]);
        assert!((kept.alpha[0] - 0.6 / 0.99).abs() < 1e-12);
        assert_eq!(most_probable_modes(&[0.2, 0.5, 0.3]), 2);
        assert_eq!(most_probable_modes(&[0.5, 0.5]), 1);
        assert!(SparseModes {
            threshold: 0.6,
            ..SparseModes::default()
        }
        .validate()
        .is_err());
    }
}
