//! Scoring the paper's user study (Sec. 6, Fig. 6): each method's posterior after 1..15 of its
//! own answers, scored on the evaluation rankings. The protocol itself is [`super::protocol`].

use crate::engine::Engine;
use crate::model::{ln_mixture, ln_sum_exp, Answer, Features};
use crate::query::Method;
use crate::{rng, Result};

use super::format::SessionConfig;
use super::protocol::{Role, StudyCurve, StudyResult};

const EVAL_SALT: u64 = 0xE7A1_0000_0000_0003;

/// Scores the evaluation answers under each method's posterior after 1..=n of its answers:
/// the mean over evaluation rankings x of ln E_{θ ~ P(θ | D_t)} P(x | Q, θ).
pub fn evaluate(
    features: &std::sync::Arc<Features>,
    config: &SessionConfig,
    answers: &[(Role, Answer)],
    cancelled: &dyn Fn() -> bool,
) -> Result<Option<StudyResult>> {
    // A skipped evaluation query has no ranking to score; a top-k one scores its k places.
    let eval: Vec<&Answer> = answers
        .iter()
        .filter(|(r, a)| *r == Role::Eval && !a.ranking.is_empty())
        .map(|(_, a)| a)
        .collect();
    let mut curves = Vec::new();
    for (m, (role, method)) in [(Role::Ig, Method::InfoGain), (Role::Random, Method::Random)]
        .into_iter()
        .enumerate()
    {
        let own: Vec<&Answer> = answers
            .iter()
            .filter(|(r, _)| *r == role)
            .map(|(_, a)| a)
            .collect();
        let mut engine = Engine::new(features.clone(), config.engine.clone())?;
        let mut curve = Vec::new();
        let skipped: Vec<usize> = own
            .iter()
            .enumerate()
            .filter(|(_, a)| a.ranking.is_empty())
            .map(|(t, _)| t + 1)
            .collect();
        for (t, answer) in own.iter().enumerate() {
            if cancelled() {
                return Ok(None);
            }
            engine.add_answer((*answer).clone())?;
            let mut rng = rng::derive(config.seed ^ EVAL_SALT, (m * 1000 + t) as u64);
            let posterior = engine.update_posterior(&mut rng);
            let n = posterior.samples.len().max(1) as f64;
            let mut total = 0.0;
            for x in &eval {
                let terms: Vec<f64> = posterior
                    .samples
                    .iter()
                    .map(|s| ln_mixture(s, features, x))
                    .collect();
                total += ln_sum_exp(&terms) - n.ln();
            }
            curve.push(total / eval.len().max(1) as f64);
        }
        curves.push(StudyCurve {
            method,
            ln_likelihood: curve,
            skipped,
        });
    }
    Ok(Some(StudyResult {
        eval_queries: eval.len(),
        samples: config.engine.mh.chains,
        curves,
    }))
}
