//! One chain of elliptical slice sampling (Murray, Adams & MacKay, AISTATS 2010) for ω under
//! its Gaussian prior, with the paper's independence move for α.
//!
//! Each step draws ν from the prior of ω, then a point on the ellipse ω cos θ + ν sin θ above
//! a random slice of the likelihood, shrinking the angle bracket towards the current state
//! until one is found. Every step moves ω (no rejections, no step size to tune), and each
//! step's prior draw reaches the whole prior's scale, where the paper's random walk moves each
//! coordinate by σ_MH = 0.15. After the ω step, α is redrawn from its Dirichlet prior and
//! accepted by the likelihood ratio, as in the paper's sampler.

use std::f64::consts::TAU;

use rand::Rng;
use rand_distr::StandardNormal;

use super::metropolis::{Cancelled, MhParams, CANCEL_CHECK_EVERY};
use crate::model::{LikelihoodScratch, LnLikelihood, Params, Prior};

/// At most this many shrinks of the angle bracket per step; it only binds if the likelihood is
/// not finite around the current state, which then stays put for the step.
const MAX_SHRINKS: usize = 200;

/// Runs one chain of `params.steps` steps from `start` (or a prior draw); returns its last
/// state, its log posterior (as [`super::Posterior`] stores it), and its accepted α moves.
#[allow(clippy::too_many_arguments)]
pub(super) fn run_chain<R: Rng>(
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
    let mut current_ll = likelihood.ln_likelihood_with(&current, &mut scratch);
    let mut proposal = current.clone();
    let mut nu = vec![0.0; current.omega.len()];
    let mut accepted = 0;
    for step in 0..params.steps {
        if step % CANCEL_CHECK_EVERY == 0 && cancelled() {
            return None;
        }
        // ω: a point on the ellipse through ω and a prior draw ν, above the slice.
        for v in nu.iter_mut() {
            *v = prior.omega_std * rng.sample::<f64, _>(StandardNormal);
        }
        let slice = current_ll + rng.gen::<f64>().ln();
        let mut theta = rng.gen::<f64>() * TAU;
        let (mut lo, mut hi) = (theta - TAU, theta);
        proposal.alpha.copy_from_slice(&current.alpha);
        for _ in 0..MAX_SHRINKS {
            let (sin, cos) = theta.sin_cos();
            for ((p, &w), &v) in proposal.omega.iter_mut().zip(&current.omega).zip(&nu) {
                *p = w * cos + v * sin;
            }
            let ll = likelihood.ln_likelihood_with(&proposal, &mut scratch);
            if ll > slice {
                std::mem::swap(&mut current, &mut proposal);
                current_ll = ll;
                break;
            }
            if theta < 0.0 {
                lo = theta;
            } else {
                hi = theta;
            }
            theta = lo + rng.gen::<f64>() * (hi - lo);
        }
        // α: the paper's independence proposal from its prior, which cancels in the ratio.
        // With one mode there is no α to move, and the step (which always moves ω) counts as
        // accepted.
        if modes == 1 {
            accepted += 1;
        } else {
            proposal.omega.copy_from_slice(&current.omega);
            prior.sample_alpha(modes, rng, &mut proposal.alpha);
            let ll = likelihood.ln_likelihood_with(&proposal, &mut scratch);
            if rng.gen::<f64>().ln() < ll - current_ll {
                std::mem::swap(&mut current, &mut proposal);
                current_ll = ll;
                accepted += 1;
            }
        }
        if let Some(trace) = trace.as_deref_mut() {
            trace.push(current.clone());
        }
    }
    let ln_post = current_ll + prior.ln_omega(&current.omega) + prior.ln_alpha(&current.alpha);
    Some((current, ln_post, accepted))
}
