//! Simulated annealing over queries (App. D): N_SA chains of H_SA steps from random queries; a
//! move swaps one item of the query for one outside it; a proposal is accepted with probability
//! min(1, exp((L_cur − L_prop)/T)) with T = T0·γ^h; the best query seen by any chain is returned.
//! Unlike the public companion code, the proposal itself is scored.

use rand::{Rng, SeedableRng};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::objective::{Objective, Scratch};
use super::{random_query, AskedQueries};
use crate::inference::Cancelled;
use crate::rng;
use crate::{Error, Result};

/// Annealing settings; the defaults are the paper's (App. E, Table 2).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct AnnealParams {
    /// Number of chains N_SA.
    pub chains: usize,
    /// Steps per chain H_SA.
    pub steps: usize,
    /// Start temperature T0.
    pub start_temperature: f64,
    /// Cooling factor γ per step.
    pub cooling: f64,
    /// Score every query of one search against the same simulated answers (common random
    /// numbers), so comparisons between queries are not swamped by Monte-Carlo noise. The paper
    /// draws fresh answers at every evaluation (`false`).
    pub common_random_numbers: bool,
}

impl Default for AnnealParams {
    fn default() -> Self {
        AnnealParams {
            chains: 10,
            steps: 30,
            start_temperature: 10.0,
            cooling: 0.9,
            common_random_numbers: true,
        }
    }
}

impl AnnealParams {
    /// Checks every field.
    pub fn validate(&self) -> Result<()> {
        if self.chains == 0 {
            return Err(Error::param("annealing chains", "must be at least 1"));
        }
        if !(self.start_temperature.is_finite() && self.start_temperature > 0.0) {
            return Err(Error::param(
                "annealing start_temperature",
                "must be positive and finite",
            ));
        }
        if !(self.cooling > 0.0 && self.cooling <= 1.0) {
            return Err(Error::param("annealing cooling", "must be in (0, 1]"));
        }
        Ok(())
    }
}

/// The outcome of one annealing search.
#[derive(Debug, Clone, PartialEq)]
pub struct Annealed {
    /// The best query seen by any chain.
    pub query: Vec<usize>,
    /// Its loss.
    pub loss: f64,
    /// Every scored query with its loss, chain by chain (only when tracing was asked for).
    pub scored: Vec<(Vec<usize>, f64)>,
}

/// Runs the chains in parallel (each with its own seeded generator, so the result does not depend
/// on the thread count) and returns the best query seen. With `trace`, every scored query is
/// kept too (for tests and diagnostics).
pub fn anneal<R: Rng + ?Sized>(
    objective: &Objective,
    n_items: usize,
    query_size: usize,
    asked: &AskedQueries,
    params: &AnnealParams,
    trace: bool,
    rng: &mut R,
) -> Result<Annealed> {
    anneal_until(
        objective,
        n_items,
        query_size,
        asked,
        params,
        trace,
        rng,
        &|| false,
    )?
    .ok_or_else(|| Error::invariant("an annealing search that is never cancelled stopped"))
}

/// [`anneal`] that every chain abandons at its next step once `cancelled` turns true (then
/// `Ok(None)`); looking draws nothing, so an uncancelled search returns what [`anneal`] does.
#[allow(clippy::too_many_arguments)]
pub fn anneal_until<R: Rng + ?Sized>(
    objective: &Objective,
    n_items: usize,
    query_size: usize,
    asked: &AskedQueries,
    params: &AnnealParams,
    trace: bool,
    rng: &mut R,
    cancelled: Cancelled<'_>,
) -> Result<Option<Annealed>> {
    let shared_noise: Option<Vec<f64>> = params.common_random_numbers.then(|| {
        (0..objective.noise_len(query_size))
            .map(|_| rng.gen())
            .collect()
    });
    let starts: Vec<(Vec<usize>, u64)> = (0..params.chains)
        .map(|_| Ok((random_query(n_items, query_size, asked, rng)?, rng.gen())))
        .collect::<Result<_>>()?;
    let best = starts
        .into_par_iter()
        .map(|(start, seed)| {
            let mut chain_rng = rng::Rng::seed_from_u64(seed);
            run_chain(
                objective,
                n_items,
                start,
                asked,
                params,
                shared_noise.as_deref(),
                trace,
                &mut chain_rng,
                cancelled,
            )
        })
        .collect::<Option<Vec<_>>>();
    let Some(chains) = best else {
        return Ok(None);
    };
    let best = chains.into_iter().reduce(|mut a, mut b| {
        // Ties keep the earlier chain, so the result does not depend on scheduling.
        let mut scored = std::mem::take(&mut a.scored);
        scored.append(&mut b.scored);
        let mut winner = if b.loss < a.loss { b } else { a };
        winner.scored = scored;
        winner
    });
    best.map(Some)
        .ok_or_else(|| Error::param("annealing chains", "must be at least 1"))
}

// The arguments are one chain's whole context; bundling them in a struct would only rename them.
#[allow(clippy::too_many_arguments)]
fn run_chain<R: Rng>(
    objective: &Objective,
    n_items: usize,
    start: Vec<usize>,
    asked: &AskedQueries,
    params: &AnnealParams,
    shared_noise: Option<&[f64]>,
    trace: bool,
    rng: &mut R,
    cancelled: Cancelled<'_>,
) -> Option<Annealed> {
    let k = start.len();
    let mut scratch = Scratch::default();
    let mut fresh = vec![0.0; objective.noise_len(k)];
    let mut score = |q: &[usize], rng: &mut R, scratch: &mut Scratch| -> f64 {
        match shared_noise {
            Some(noise) => objective.loss(q, noise, scratch),
            None => {
                fresh.iter_mut().for_each(|u| *u = rng.gen());
                objective.loss(q, &fresh, scratch)
            }
        }
    };
    let mut current = start;
    let mut current_loss = score(&current, rng, &mut scratch);
    let mut scored = Vec::new();
    if trace {
        scored.push((current.clone(), current_loss));
    }
    let mut best = (current.clone(), current_loss);
    let done = |best: (Vec<usize>, f64), scored| Annealed {
        query: best.0,
        loss: best.1,
        scored,
    };
    if n_items <= k {
        return Some(done(best, scored));
    }
    let mut temperature = params.start_temperature;
    let mut proposal = current.clone();
    for _ in 0..params.steps {
        // One step scores one query (~60 µs at N = 100): look every step.
        if cancelled() {
            return None;
        }
        proposal.copy_from_slice(&current);
        let pos = rng.gen_range(0..k);
        let item = loop {
            let candidate = rng.gen_range(0..n_items);
            if !current.contains(&candidate) {
                break candidate;
            }
        };
        proposal[pos] = item;
        if !asked.contains(&proposal) {
            let loss = score(&proposal, rng, &mut scratch);
            if trace {
                scored.push((proposal.clone(), loss));
            }
            if loss < best.1 {
                best = (proposal.clone(), loss);
            }
            let accept = loss <= current_loss
                || rng.gen::<f64>() < ((current_loss - loss) / temperature).exp();
            if accept {
                std::mem::swap(&mut current, &mut proposal);
                current_loss = loss;
            }
        }
        temperature *= params.cooling;
    }
    Some(done(best, scored))
}
