//! The maximum a posteriori estimate: gradient ascent with backtracking from the best posterior
//! samples (multi-start, so a poor local optimum of the multimodal posterior is unlikely).

use serde::{Deserialize, Serialize};

use super::{most_probable_modes, Posterior, SparseModes};
use crate::model::{LnLikelihood, Params, Prior};
use crate::{Error, Result};

/// Settings of the MAP search.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct MapParams {
    /// How many of the best posterior samples start an ascent.
    pub starts: usize,
    /// Gradient steps per start.
    pub iterations: usize,
}

impl MapParams {
    /// Checks the settings.
    pub fn validate(&self) -> Result<()> {
        if self.starts == 0 {
            return Err(Error::param("map starts", "must be at least 1"));
        }
        if self.iterations == 0 {
            return Err(Error::param("map iterations", "must be at least 1"));
        }
        Ok(())
    }
}

impl Default for MapParams {
    fn default() -> Self {
        MapParams {
            starts: 5,
            iterations: 150,
        }
    }
}

/// The MAP Θ̂ (modes sorted by decreasing α) and its unnormalised log posterior.
/// Returns `None` only when the posterior holds no samples.
pub fn map_estimate(
    likelihood: &LnLikelihood,
    prior: &Prior,
    posterior: &Posterior,
    params: &MapParams,
) -> Option<(Params, f64)> {
    let mut order: Vec<usize> = (0..posterior.samples.len()).collect();
    order.sort_by(|&a, &b| posterior.ln_posterior[b].total_cmp(&posterior.ln_posterior[a]));
    order
        .into_iter()
        .take(params.starts.max(1))
        .map(|i| ascend(likelihood, prior, &posterior.samples[i], params.iterations))
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(p, v)| (p.sorted_by_weight(), v))
}

/// The MAP of a sparse mixture (`--modes auto`): the sparse Dirichlet's density has no finite
/// maximum (it grows without bound as a weight goes to 0), so the estimate is the MAP of the
/// most probable number of components in use, M̂, under a uniform Dirichlet on their weights,
/// started from the samples with M̂ components in use (reduced to those).
pub fn map_estimate_sparse(
    likelihood: &LnLikelihood,
    prior: &Prior,
    sparse: &SparseModes,
    posterior: &Posterior,
    params: &MapParams,
) -> Option<(Params, f64)> {
    let modes = most_probable_modes(&sparse.modes_posterior(posterior, posterior.modes()));
    let flat = Prior {
        concentration: 1.0,
        ..*prior
    };
    let samples: Vec<Params> = posterior
        .samples
        .iter()
        .filter(|s| sparse.modes_in_use(s) == modes)
        .map(|s| sparse.in_use(s))
        .collect();
    let ln_posterior = samples
        .iter()
        .map(|s| likelihood.ln_likelihood(s) + flat.ln_prior(s))
        .collect();
    let reduced = Posterior {
        samples,
        ln_posterior,
        acceptance: posterior.acceptance,
    };
    map_estimate(likelihood, &flat, &reduced, params)
}

/// The log posterior and its gradient in (ω, logits of α).
fn objective(
    likelihood: &LnLikelihood,
    prior: &Prior,
    params: &Params,
    grad_omega: &mut [f64],
    grad_logit: &mut [f64],
) -> f64 {
    let mut value = likelihood.ln_likelihood_grad(params, grad_omega, grad_logit);
    let var = prior.omega_std * prior.omega_std;
    for (g, w) in grad_omega.iter_mut().zip(&params.omega) {
        *g -= w / var;
    }
    value += prior.ln_prior(params);
    let c = prior.concentration;
    if c != 1.0 {
        let m = params.modes() as f64;
        for (g, a) in grad_logit.iter_mut().zip(&params.alpha) {
            *g += (c - 1.0) * (1.0 - m * a);
        }
    }
    value
}

fn ascend(
    likelihood: &LnLikelihood,
    prior: &Prior,
    start: &Params,
    iterations: usize,
) -> (Params, f64) {
    let modes = start.modes();
    let mut x = start.clone();
    let mut logits: Vec<f64> = x.alpha.iter().map(|a| a.ln()).collect();
    let mut go = vec![0.0; x.omega.len()];
    let mut gl = vec![0.0; modes];
    let mut value = objective(likelihood, prior, &x, &mut go, &mut gl);
    let mut step = 0.05;
    let mut trial = x.clone();
    let mut trial_logits = logits.clone();
    let (mut tgo, mut tgl) = (go.clone(), gl.clone());
    for _ in 0..iterations {
        for ((t, w), g) in trial.omega.iter_mut().zip(&x.omega).zip(&go) {
            *t = w + step * g;
        }
        if modes > 1 {
            for ((t, l), g) in trial_logits.iter_mut().zip(&logits).zip(&gl) {
                *t = l + step * g;
            }
            softmax_into(&trial_logits, &mut trial.alpha);
        }
        let trial_value = objective(likelihood, prior, &trial, &mut tgo, &mut tgl);
        if trial_value > value {
            std::mem::swap(&mut x, &mut trial);
            std::mem::swap(&mut logits, &mut trial_logits);
            std::mem::swap(&mut go, &mut tgo);
            std::mem::swap(&mut gl, &mut tgl);
            value = trial_value;
            step *= 1.3;
        } else {
            step *= 0.5;
            if step < 1e-10 {
                break;
            }
        }
    }
    (x, value)
}

fn softmax_into(logits: &[f64], out: &mut [f64]) {
    let mx = logits.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let mut total = 0.0;
    for (o, l) in out.iter_mut().zip(logits) {
        *o = (l - mx).exp().max(1e-300);
        total += *o;
    }
    for o in out.iter_mut() {
        *o /= total;
    }
}
