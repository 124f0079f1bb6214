//! Multi-chain Metropolis–Hastings (App. C).
//!
//! N chains run H_MH steps each and only the last state of each chain is kept, which spreads the
//! samples over the modes of a multimodal posterior far better than one long chain. The proposal
//! is a Gaussian random walk on every ω_m with standard deviation σ_MH; α is redrawn from its
//! Dirichlet prior as an independence proposal (as in the paper's companion code), so the
//! prior-of-α terms cancel in the acceptance ratio.

use rand::{Rng, SeedableRng};
use rand_distr::StandardNormal;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::model::{LikelihoodScratch, LnLikelihood, Params, Prior};
use crate::rng;
use crate::{Error, Result};

/// Sampler settings; the defaults are the paper's (App. E, Table 2).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct MhParams {
    /// Number of chains N, which is also the number of posterior samples.
    pub chains: usize,
    /// Steps per chain H_MH; the last state is the sample.
    pub steps: usize,
    /// Standard deviation σ_MH of the random-walk proposal on each ω coordinate.
    pub step_size: f64,
    /// Start each chain from the previous posterior's sample instead of the prior (an option,
    /// not the paper's scheme; it needs fewer steps once the posterior concentrates).
    pub warm_start: bool,
    /// Which sampler moves the chains; `--modes auto` always uses [`Sampler::Allocations`].
    #[serde(skip_serializing_if = "Sampler::is_paper")]
    pub sampler: Sampler,
}

/// How the chains move. The allocation sweeps are [`crate::inference::sample_allocations_until`],
/// the elliptical chains [`super::elliptical`]. (The variants' comments are also their
/// command-line help, so they hold no links.)
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum Sampler {
    /// The paper's: a random walk on every ω at once, α redrawn from its prior (App. C).
    #[default]
    Paper,
    /// Gibbs sweeps with each answer's component made explicit: α drawn exactly, each ω_m
    /// stepping on its own answers.
    Allocations,
    /// Elliptical slice sampling of every ω at once under its Gaussian prior, then the paper's
    /// α move; no step size.
    Elliptical,
}

impl Sampler {
    /// Whether this is the paper's sampler (the default, left out of stored files).
    pub fn is_paper(&self) -> bool {
        *self == Sampler::Paper
    }

    /// Its name on the command line.
    pub fn name(&self) -> &'static str {
        match self {
            Sampler::Paper => "paper",
            Sampler::Allocations => "allocations",
            Sampler::Elliptical => "elliptical",
        }
    }
}

impl Default for MhParams {
    fn default() -> Self {
        MhParams {
            chains: 100,
            steps: 200,
            step_size: 0.15,
            warm_start: false,
            sampler: Sampler::Paper,
        }
    }
}

/// The most chains (posterior samples) one posterior holds.
pub const MAX_CHAINS: usize = 1_000_000;

/// The most steps one chain takes.
pub const MAX_STEPS: usize = 1_000_000;

impl MhParams {
    /// Checks every field.
    pub fn validate(&self) -> Result<()> {
        if self.chains == 0 {
            return Err(Error::param("mh chains", "must be at least 1"));
        }
        if self.steps == 0 {
            return Err(Error::param("mh steps", "must be at least 1"));
        }
        // 5000 times the paper's: more would run on for hours per query.
        if self.steps > MAX_STEPS {
            return Err(Error::param(
                "mh steps",
                format!("{} is more than the {MAX_STEPS} a chain takes", self.steps),
            ));
        }
        // Each chain keeps a sample in memory: beyond this, the allocation itself fails.
        if self.chains > MAX_CHAINS {
            return Err(Error::param(
                "mh chains",
                format!(
                    "{} is more than the {MAX_CHAINS} the sampler holds",
                    self.chains
                ),
            ));
        }
        if !(self.step_size.is_finite() && self.step_size > 0.0) {
            return Err(Error::param("mh step_size", "must be positive and finite"));
        }
        Ok(())
    }
}

/// Samples from P(Θ | D): one per chain, with their unnormalised log posteriors.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Posterior {
    /// The last state of each chain.
    pub samples: Vec<Params>,
    /// ln P(D | θ) + ln P(θ) (up to a constant) of each sample.
    pub ln_posterior: Vec<f64>,
    /// Share of accepted proposals over all chains and steps.
    pub acceptance: f64,
}

impl Posterior {
    /// A posterior of one point, for scoring a point estimate with the posterior's metrics.
    pub fn point(params: Params) -> Self {
        Posterior {
            samples: vec![params],
            ln_posterior: vec![0.0],
            acceptance: 1.0,
        }
    }

    /// The posterior of chains' end states (state, log posterior, accepted proposals), with
    /// the acceptance over `proposals` proposals in all.
    pub(crate) fn from_chains(chains: Vec<(Params, f64, usize)>, proposals: usize) -> Self {
        let accepted: usize = chains.iter().map(|r| r.2).sum();
        let (samples, ln_posterior) = chains.into_iter().map(|(p, l, _)| (p, l)).unzip();
        Posterior {
            samples,
            ln_posterior,
            acceptance: accepted as f64 / proposals as f64,
        }
    }

    /// Number of modes of the samples.
    pub fn modes(&self) -> usize {
        self.samples.first().map_or(0, Params::modes)
    }
}

/// How many steps a chain takes between looks at the cancel flag: a look costs a relaxed atomic
/// load, a step about a microsecond, so cancelling takes effect within tens of microseconds.
pub(crate) const CANCEL_CHECK_EVERY: usize = 16;

/// A question that work in progress asks now and then: stop?
pub type Cancelled<'a> = &'a (dyn Fn() -> bool + Sync);

/// Runs the chains in parallel. Each chain has its own generator seeded from `rng`, so the result
/// is the same whatever the number of threads. `previous` is used for warm starts only.
pub fn sample_posterior<R: Rng + ?Sized>(
    likelihood: &LnLikelihood,
    prior: &Prior,
    modes: usize,
    d: usize,
    params: &MhParams,
    previous: Option<&Posterior>,
    rng: &mut R,
) -> Posterior {
    sample_posterior_until(likelihood, prior, modes, d, params, previous, rng, &|| {
        false
    })
    .expect("sampling that is never cancelled finishes")
}

/// [`sample_posterior`] that every chain abandons within [`CANCEL_CHECK_EVERY`] steps of
/// `cancelled` turning true (then `None`). Looking does not draw from any generator, so an
/// uncancelled run returns exactly what [`sample_posterior`] does.
// The sampler's whole context, as in `sample_posterior`, plus the flag.
#[allow(clippy::too_many_arguments)]
pub fn sample_posterior_until<R: Rng + ?Sized>(
    likelihood: &LnLikelihood,
    prior: &Prior,
    modes: usize,
    d: usize,
    params: &MhParams,
    previous: Option<&Posterior>,
    rng: &mut R,
    cancelled: Cancelled<'_>,
) -> Option<Posterior> {
    if params.sampler == Sampler::Allocations {
        return super::sample_allocations_until(
            likelihood,
            prior,
            prior.concentration,
            modes,
            d,
            params,
            None,
            previous,
            rng,
            cancelled,
        );
    }
    let seeds: Vec<u64> = (0..params.chains).map(|_| rng.gen()).collect();
    let starts: Vec<Option<&Params>> = (0..params.chains)
        .map(|c| match previous {
            Some(p) if params.warm_start && !p.samples.is_empty() => {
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
            chain_of(params.sampler)(
                likelihood,
                prior,
                modes,
                d,
                params,
                start.cloned(),
                &mut chain_rng,
                cancelled,
                None,
            )
        })
        .collect();
    Some(Posterior::from_chains(
        results?,
        params.chains * params.steps,
    ))
}

/// One chain's run: the likelihood, prior, modes, d, settings, start, generator, cancel flag and
/// an optional trace of every state; returns the last state, its log posterior and the
/// accepted moves.
type ChainRun = fn(
    &LnLikelihood,
    &Prior,
    usize,
    usize,
    &MhParams,
    Option<Params>,
    &mut rng::Rng,
    Cancelled<'_>,
    Option<&mut Vec<Params>>,
) -> Option<(Params, f64, usize)>;

/// The chain of a sampler that moves chain by chain (the allocation sweeps run in
/// [`super::sparse`], and [`trace_chains`] does not cover them).
fn chain_of(sampler: Sampler) -> ChainRun {
    match sampler {
        Sampler::Elliptical => super::elliptical::run_chain,
        Sampler::Paper | Sampler::Allocations => run_chain,
    }
}

#[allow(clippy::too_many_arguments)]
fn run_chain<R: Rng>(
    likelihood: &LnLikelihood,
    prior: &Prior,
    modes: usize,
    d: usize,
    params: &MhParams,
    start: Option<Params>,
    rng: &mut R,
    cancelled: Cancelled<'_>,
    mut trace: Option<&mut Vec<Params>>,
) -> Option<(Params, f64, usize)> {
    let mut current = start.unwrap_or_else(|| prior.sample(modes, d, rng));
    let mut scratch = LikelihoodScratch::default();
    // The acceptance target leaves out ln P(α): it cancels against the independence proposal.
    let mut current_target =
        likelihood.ln_likelihood_with(&current, &mut scratch) + prior.ln_omega(&current.omega);
    let mut proposal = current.clone();
    let mut accepted = 0;
    for step in 0..params.steps {
        if step % CANCEL_CHECK_EVERY == 0 && cancelled() {
            return None;
        }
        for (p, c) in proposal.omega.iter_mut().zip(&current.omega) {
            *p = c + params.step_size * rng.sample::<f64, _>(StandardNormal);
        }
        if modes > 1 {
            prior.sample_alpha(modes, rng, &mut proposal.alpha);
        }
        let target = likelihood.ln_likelihood_with(&proposal, &mut scratch)
            + prior.ln_omega(&proposal.omega);
        // ln u < 0 for every u in [0, 1), so a step that does not lower the target is taken
        // without the logarithm (u is drawn all the same, keeping the stream).
        let (u, gain) = (rng.gen::<f64>(), target - current_target);
        if gain >= 0.0 || u.ln() < gain {
            std::mem::swap(&mut current, &mut proposal);
            current_target = target;
            accepted += 1;
        }
        if let Some(trace) = trace.as_deref_mut() {
            trace.push(current.clone());
        }
    }
    let ln_post = current_target + prior.ln_alpha(&current.alpha);
    Some((current, ln_post, accepted))
}

/// Every chain's state after each of its steps, and its accepted proposals: the sampler exactly
/// as [`sample_posterior`] runs it (same seeds from `rng`; with `warm_start`, from `previous`'s
/// samples), for diagnostics. Not for [`Sampler::Allocations`], whose sweeps keep no trace
/// (`diagnose` refuses it).
pub fn trace_chains<R: Rng + ?Sized>(
    likelihood: &LnLikelihood,
    prior: &Prior,
    modes: usize,
    d: usize,
    params: &MhParams,
    previous: Option<&Posterior>,
    rng: &mut R,
) -> Vec<(Vec<Params>, usize)> {
    let seeds: Vec<u64> = (0..params.chains).map(|_| rng.gen()).collect();
    seeds
        .par_iter()
        .enumerate()
        .map(|(c, &seed)| {
            let mut chain_rng = rng::Rng::seed_from_u64(seed);
            let mut trace = Vec::with_capacity(params.steps);
            let start = match previous {
                Some(p) if params.warm_start && !p.samples.is_empty() => {
                    Some(p.samples[c % p.samples.len()].clone())
                }
                _ => None,
            };
            let (_, _, accepted) = chain_of(params.sampler)(
                likelihood,
                prior,
                modes,
                d,
                params,
                start,
                &mut chain_rng,
                &|| false,
                Some(&mut trace),
            )
            .expect("a chain that is never cancelled finishes");
            (trace, accepted)
        })
        .collect()
}
