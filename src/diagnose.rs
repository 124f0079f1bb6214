//! `mixrank diagnose`: whether a learner's numbers can be trusted at its current answers.
//!
//! - The sampler: the chains are rerun exactly as the posterior update runs them, keeping every
//!   state; per parameter the split-R̂ (Gelman et al.; near 1 when the chains agree) and the
//!   effective sample size (Geyer's initial positive sequence over the chains) of the second
//!   half of the chains, after relabelling each state's modes to the MAP's (mixtures are only
//!   identified up to a permutation); and the acceptance rate of each chain.
//! - The MAP: the log posterior of the configured search against a much longer one.
//! - The query: the estimated information of the query information gain chooses against that
//!   of many random queries.
//! - The features: directions along which every item has the same value, where no ranking
//!   informs the reward (see [`crate::model::Features::blind_directions`]).

use rand::Rng;
use serde::Serialize;

use crate::engine::Engine;
use crate::experiment::stats::{mean, quantile};
use crate::inference::{map_estimate, mode_matching, trace_chains, MapParams, Sampler};
use crate::model::Params;
use crate::query::{random_query, Method, Objective, ObjectiveKind};
use crate::{Error, Result};

/// What to compare against.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DiagnoseConfig {
    /// Random queries the chosen one is compared with.
    pub random_queries: usize,
    /// The long MAP search.
    pub long_map: MapParams,
}

impl Default for DiagnoseConfig {
    fn default() -> Self {
        DiagnoseConfig {
            random_queries: 500,
            long_map: MapParams {
                starts: 50,
                iterations: 1000,
            },
        }
    }
}

/// One parameter's convergence.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ParameterCheck {
    /// `omega[mode][feature]` or `alpha[mode]`, modes as the MAP numbers them (from 1).
    pub name: String,
    /// Split-R̂ over the chains' second halves.
    pub split_rhat: f64,
    /// Effective sample size over the same draws.
    pub ess: f64,
}

/// Acceptance rates of the chains.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Acceptance {
    /// Over all chains and steps.
    pub overall: f64,
    /// The lowest chain's.
    pub min: f64,
    /// The median chain's.
    pub median: f64,
    /// The highest chain's.
    pub max: f64,
}

/// The MAP search against a longer one.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MapCheck {
    /// Log posterior (unnormalised) of the configured search's MAP.
    pub ln_posterior: f64,
    /// That of the long search.
    pub long_ln_posterior: f64,
    /// `long_ln_posterior − ln_posterior` (≥ 0 up to the searches' own noise).
    pub shortfall: f64,
    /// Euclidean norm of each mode's ω in the configured MAP (modes by decreasing α).
    pub omega_norms: Vec<f64>,
    /// The same in the long search's MAP.
    pub long_omega_norms: Vec<f64>,
}

/// The chosen query against random ones.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct QueryCheck {
    /// Estimated information (nats) of the query information gain chose.
    pub chosen: f64,
    /// The most informative of the random queries.
    pub random_best: f64,
    /// Their mean.
    pub random_mean: f64,
    /// How many random queries.
    pub random_queries: usize,
    /// Share of the random queries less informative than the chosen one.
    pub share_below_chosen: f64,
}

/// A direction of feature space that no ranking informs, as its terms (feature name, weight),
/// largest first, leaving out weights below 0.01.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BlindDirection {
    /// (feature, weight) of a unit vector.
    pub terms: Vec<(String, f64)>,
}

impl BlindDirection {
    fn new(direction: &[f64], feature_names: &[String]) -> Self {
        let mut terms: Vec<(String, f64)> = direction
            .iter()
            .enumerate()
            .filter(|(_, w)| w.abs() >= 0.01)
            .map(|(f, &w)| (feature_name(feature_names, f), w))
            .collect();
        // Weights equal to the printed digits keep the features' order (a stable sort).
        let printed = |w: f64| (w.abs() * 1000.0).round();
        terms.sort_by(|a, b| printed(b.1).total_cmp(&printed(a.1)));
        BlindDirection { terms }
    }

    /// "0.577 shelf_1 + 0.577 shelf_2 − 0.577 shelf_3".
    pub fn text(&self) -> String {
        let mut s = String::new();
        for (i, (name, w)) in self.terms.iter().enumerate() {
            match (i, *w < 0.0) {
                (0, false) => {}
                (0, true) => s.push('−'),
                (_, false) => s.push_str(" + "),
                (_, true) => s.push_str(" − "),
            }
            s.push_str(&format!("{:.3} {name}", w.abs()));
        }
        s
    }
}

/// Everything `diagnose` reports.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Diagnostics {
    /// Rankings the learner has (skipped queries left out).
    pub answers: usize,
    /// Chains (posterior samples).
    pub chains: usize,
    /// Steps per chain.
    pub steps: usize,
    /// Per parameter.
    pub parameters: Vec<ParameterCheck>,
    /// The largest split-R̂.
    pub worst_split_rhat: f64,
    /// The smallest effective sample size.
    pub min_ess: f64,
    /// The chains' acceptance.
    pub acceptance: Acceptance,
    /// The MAP search.
    pub map: MapCheck,
    /// The query search.
    pub query: QueryCheck,
    /// Directions of feature space that no ranking informs (empty when there are none).
    pub blind_directions: Vec<BlindDirection>,
}

/// Diagnoses `engine` (which needs at least one answer) with names for its features.
pub fn diagnose<R: Rng + ?Sized>(
    engine: &Engine,
    feature_names: &[String],
    config: &DiagnoseConfig,
    rng: &mut R,
) -> Result<Diagnostics> {
    // Skipped queries teach nothing, so they are not counted.
    let rankings = engine
        .answers()
        .iter()
        .filter(|a| !a.ranking.is_empty())
        .count();
    if rankings == 0 {
        return Err(Error::param(
            "answers",
            "diagnostics need at least one ranking (skipped queries teach nothing)",
        ));
    }
    if engine.config().auto_modes.is_some() {
        // R̂ and effective sample sizes per parameter assume fixed labels, which a mixture
        // that empties components does not have.
        return Err(Error::param(
            "modes",
            "diagnostics cover a fixed number of modes, not --modes auto",
        ));
    }
    if engine.config().mh.sampler == Sampler::Allocations {
        // Its sweeps keep no trace of their states to compute R̂ from.
        return Err(Error::param(
            "sampler",
            "diagnostics trace the paper's and the elliptical sampler's chains, not --sampler allocations",
        ));
    }
    let mut engine = engine.clone();
    let c = engine.config().clone();
    let d = engine.features().d();
    // A warm-started update starts from the posterior before it; the traced chains must too.
    let before = engine.posterior().cloned();
    engine.update_posterior(rng);
    let posterior = engine
        .posterior()
        .ok_or_else(|| Error::invariant("no posterior after an update"))?
        .clone();
    let (map, ln_map) = engine
        .map()
        .ok_or_else(|| Error::invariant("no MAP estimate"))?;
    let (long, ln_long) = map_estimate(engine.likelihood(), &c.prior, &posterior, &config.long_map)
        .ok_or_else(|| Error::invariant("no long MAP estimate"))?;

    let traces = trace_chains(
        engine.likelihood(),
        &c.prior,
        c.modes,
        d,
        &c.mh,
        before.as_ref(),
        rng,
    );
    let names = parameter_names(c.modes, feature_names, d);
    let half = c.mh.steps / 2;
    // draws[chain][step][parameter], second half of each chain, modes relabelled to the MAP's.
    let draws: Vec<Vec<Vec<f64>>> = traces
        .iter()
        .map(|(states, _)| states[half..].iter().map(|s| relabelled(s, &map)).collect())
        .collect();
    let parameters: Vec<ParameterCheck> = names
        .into_iter()
        .enumerate()
        .map(|(p, name)| {
            let chains: Vec<Vec<f64>> = draws
                .iter()
                .map(|chain| chain.iter().map(|state| state[p]).collect())
                .collect();
            ParameterCheck {
                name,
                split_rhat: split_rhat(&chains),
                ess: effective_sample_size(&chains),
            }
        })
        .collect();
    let rates: Vec<f64> = traces
        .iter()
        .map(|(_, accepted)| *accepted as f64 / c.mh.steps.max(1) as f64)
        .collect();

    let chosen = engine.next_query(Method::InfoGain, rng)?;
    let objective = Objective::new(engine.features(), &posterior, ObjectiveKind::InfoGain);
    let asked = crate::query::AskedQueries::default();
    let random: Vec<f64> = (0..config.random_queries)
        .map(|_| {
            let q = random_query(engine.features().n(), c.query_size, &asked, rng)?;
            Ok(objective.information(&q, rng))
        })
        .collect::<Result<_>>()?;
    let chosen_information = chosen.information.unwrap_or(f64::NAN);
    let norms = |p: &Params| -> Vec<f64> {
        (0..p.modes())
            .map(|m| p.omega(m).iter().map(|w| w * w).sum::<f64>().sqrt())
            .collect()
    };
    Ok(Diagnostics {
        answers: rankings,
        chains: c.mh.chains,
        steps: c.mh.steps,
        worst_split_rhat: parameters
            .iter()
            .map(|p| p.split_rhat)
            .fold(f64::NAN, f64::max),
        min_ess: parameters.iter().map(|p| p.ess).fold(f64::NAN, f64::min),
        parameters,
        // All four from the traced chains, so that the overall rate lies within the others.
        acceptance: Acceptance {
            overall: mean(&rates),
            min: rates.iter().copied().fold(f64::NAN, f64::min),
            median: quantile(&rates, 0.5),
            max: rates.iter().copied().fold(f64::NAN, f64::max),
        },
        map: MapCheck {
            ln_posterior: ln_map,
            long_ln_posterior: ln_long,
            shortfall: ln_long - ln_map,
            omega_norms: norms(&map),
            long_omega_norms: norms(&long),
        },
        query: QueryCheck {
            chosen: chosen_information,
            random_best: random.iter().copied().fold(f64::NAN, f64::max),
            random_mean: mean(&random),
            random_queries: random.len(),
            share_below_chosen: random.iter().filter(|&&v| v < chosen_information).count() as f64
                / random.len().max(1) as f64,
        },
        blind_directions: engine
            .features()
            .blind_directions()
            .iter()
            .map(|u| BlindDirection::new(u, feature_names))
            .collect(),
    })
}

/// Feature `f`'s name, safe for a terminal (its index when the set names none).
fn feature_name(feature_names: &[String], f: usize) -> String {
    feature_names.get(f).map_or_else(
        || f.to_string(),
        |n| crate::text::escape_control(n).into_owned(),
    )
}

/// `omega[m][feature]` for every mode and feature, then `alpha[m]`.
fn parameter_names(modes: usize, feature_names: &[String], d: usize) -> Vec<String> {
    let mut names = Vec::with_capacity(modes * (d + 1));
    for m in 0..modes {
        for f in 0..d {
            let feature = feature_name(feature_names, f);
            names.push(format!("omega[{}][{feature}]", m + 1));
        }
    }
    names.extend((0..modes).map(|m| format!("alpha[{}]", m + 1)));
    names
}

/// `state` flattened as [ω of each mode, α of each mode], its modes permuted to match
/// `reference`'s (Hungarian matching of the ω).
fn relabelled(state: &Params, reference: &Params) -> Vec<f64> {
    let order = mode_matching(reference, state);
    let mut flat: Vec<f64> = order
        .iter()
        .flat_map(|&j| state.omega(j).iter().copied())
        .collect();
    flat.extend(order.iter().map(|&j| state.alpha[j]));
    flat
}

/// Each chain cut into its two halves (the "split" of split-R̂).
fn halves(chains: &[Vec<f64>]) -> Vec<&[f64]> {
    chains
        .iter()
        .flat_map(|c| {
            let n = c.len() / 2;
            [&c[..n], &c[n..2 * n]]
        })
        .filter(|c| !c.is_empty())
        .collect()
}

fn variance(xs: &[f64]) -> f64 {
    let m = mean(xs);
    xs.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (xs.len().max(2) - 1) as f64
}

/// Split-R̂ (Gelman et al., BDA3 §11.4): √(var⁺ / W) over the halves of the chains; 1 when
/// every half samples the same distribution. NaN with fewer than two halves of two draws.
pub fn split_rhat(chains: &[Vec<f64>]) -> f64 {
    let parts = halves(chains);
    let (m, n) = (parts.len(), parts.first().map_or(0, |p| p.len()));
    if m < 2 || n < 2 {
        return f64::NAN;
    }
    let means: Vec<f64> = parts.iter().map(|p| mean(p)).collect();
    let w = mean(&parts.iter().map(|p| variance(p)).collect::<Vec<_>>());
    let b = n as f64 * variance(&means);
    let var_plus = (n as f64 - 1.0) / n as f64 * w + b / n as f64;
    if w <= 0.0 {
        // Chains that never moved: equal (R̂ 1) or stuck apart (R̂ ∞).
        return if b <= 0.0 { 1.0 } else { f64::INFINITY };
    }
    (var_plus / w).sqrt()
}

/// Effective sample size of the draws of all chains (the halves of split-R̂), from the
/// multi-chain autocorrelation with Geyer's initial positive sequence (Stan's estimator,
/// without rank normalisation).
pub fn effective_sample_size(chains: &[Vec<f64>]) -> f64 {
    let parts = halves(chains);
    let (m, n) = (parts.len(), parts.first().map_or(0, |p| p.len()));
    if m < 1 || n < 4 {
        return f64::NAN;
    }
    let total = (m * n) as f64;
    let means: Vec<f64> = parts.iter().map(|p| mean(p)).collect();
    let w = mean(&parts.iter().map(|p| variance(p)).collect::<Vec<_>>());
    let b = if m > 1 {
        n as f64 * variance(&means)
    } else {
        0.0
    };
    let var_plus = (n as f64 - 1.0) / n as f64 * w + b / n as f64;
    if var_plus <= 0.0 {
        return total;
    }
    // Mean over chains of the lag-t autocovariance (biased, divided by n, as Stan does).
    let autocov = |t: usize| -> f64 {
        parts
            .iter()
            .zip(&means)
            .map(|(p, &mu)| {
                (0..n - t)
                    .map(|i| (p[i] - mu) * (p[i + t] - mu))
                    .sum::<f64>()
                    / n as f64
            })
            .sum::<f64>()
            / m as f64
    };
    let rho = |t: usize| 1.0 - (w - autocov(t)) / var_plus;
    let mut tau = -1.0;
    let mut t = 0;
    while t + 1 < n {
        let pair = rho(t) + rho(t + 1);
        if pair <= 0.0 {
            break;
        }
        tau += 2.0 * pair;
        t += 2;
    }
    total / tau.max(1.0 / total.log10().max(1.0))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand_distr::StandardNormal;

    /// `m` chains, chain `c` drawn by `f(c, rng)`.
    fn chains(
        m: usize,
        seed: u64,
        f: impl Fn(usize, &mut crate::rng::Rng) -> Vec<f64>,
    ) -> Vec<Vec<f64>> {
        let mut rng = crate::rng::seeded(seed);
        (0..m).map(|c| f(c, &mut rng)).collect()
    }

    #[test]
    fn independent_draws_have_rhat_one_and_full_ess() {
        let c = chains(8, 1, |_, r| {
            (0..400).map(|_| r.sample(StandardNormal)).collect()
        });
        let rhat = split_rhat(&c);
        assert!((rhat - 1.0).abs() < 0.02, "R̂ {rhat}");
        let ess = effective_sample_size(&c);
        assert!(ess > 2400.0 && ess < 4000.0, "ESS {ess} of 3200");
    }

    #[test]
    fn chains_apart_have_large_rhat() {
        let c = chains(4, 2, |i, r| {
            (0..200)
                .map(|_| i as f64 * 3.0 + r.sample::<f64, _>(StandardNormal))
                .collect()
        });
        assert!(split_rhat(&c) > 2.0);
    }

    #[test]
    fn autocorrelated_chains_have_the_ar1_ess() {
        // AR(1) with ρ = 0.9: ESS ≈ N (1 − ρ) / (1 + ρ) ≈ N / 19.
        let c = chains(8, 3, |_, r| {
            let mut x = 0.0;
            (0..2000)
                .map(|_| {
                    x = 0.9 * x + (1.0f64 - 0.81).sqrt() * r.sample::<f64, _>(StandardNormal);
                    x
                })
                .collect()
        });
        let ess = effective_sample_size(&c);
        let expected = 16000.0 / 19.0;
        assert!(
            (ess / expected - 1.0).abs() < 0.3,
            "ESS {ess}, expected ≈ {expected:.0}"
        );
    }
}
