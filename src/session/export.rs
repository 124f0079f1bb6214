//! The learned model of a session as one JSON document (`mixrank export`): per learner the MAP,
//! the posterior samples the session's next step would draw, and the query log; and the model
//! pooled from several sessions (`mixrank fit --out`).

use std::sync::Arc;

use serde_json::{json, Value};

use super::{Role, SessionEngines, SessionStore};
use crate::dataset::Dataset;
use crate::query::Method;
use crate::{rng, Error, Result};

/// The learned model of a session as JSON (see `mixrank export`).
pub fn export_json(store: &SessionStore, set: Arc<Dataset>) -> Result<Value> {
    let file = store.file();
    let learner = SessionEngines::from_file(set.clone(), file)?;
    // A model of no informative answer is the prior's: an arbitrary α split that would read as
    // a result.
    if !learner
        .engines()
        .any(|(_, _, e)| e.answers().iter().any(|a| a.factors() > 0))
    {
        return Err(Error::data(
            store.path(),
            "holds no ranking to learn from (no answer, or only skips and answers that tie \
             every trajectory shown), so there is no learned model to export",
        ));
    }
    let names = &set.feature_names;
    let n = file.queries.len();
    let mut models = Vec::new();
    let engines: Vec<(Role, Method)> = learner.engines().map(|(r, m, _)| (r, m)).collect();
    for (role, method) in engines {
        // The posterior the session's next step would sample, from the same stream.
        let mut rng = rng::derive(file.config.seed, n as u64);
        let mut engine = learner
            .engines()
            .find(|(r, _, _)| *r == role)
            .map(|(_, _, e)| e.clone())
            .ok_or_else(|| Error::invariant("the session has no learner of this role"))?;
        let posterior = engine.update_posterior(&mut rng).clone();
        let map = engine.map();
        let mode_json = |alpha: f64, omega: &[f64]| {
            let w: serde_json::Map<String, Value> = names
                .iter()
                .zip(omega)
                .map(|(k, v)| (k.clone(), json!(v)))
                .collect();
            json!({ "alpha": alpha, "omega": w })
        };
        models.push(json!({
            "learner": role,
            "method": method,
            "answers": engine.answers().iter().filter(|a| !a.ranking.is_empty()).count(),
            "skipped": engine.answers().iter().filter(|a| a.ranking.is_empty()).count(),
            "map": map.as_ref().map(|(p, ln)| json!({
                "ln_posterior": ln,
                "modes": (0..p.modes()).map(|m| mode_json(p.alpha[m], p.omega(m))).collect::<Vec<_>>(),
            })),
            "posterior_samples": posterior.samples.iter().zip(&posterior.ln_posterior).map(|(s, ln)| json!({
                "ln_posterior": ln,
                "alpha": s.alpha,
                "omega": (0..s.modes()).map(|m| s.omega(m).to_vec()).collect::<Vec<_>>(),
            })).collect::<Vec<_>>(),
            "acceptance": posterior.acceptance,
        }));
    }
    Ok(json!({
        "format": "mixrank-model",
        "version": 1,
        "session": store.path().display().to_string(),
        "dataset": file.dataset,
        "feature_names": names,
        "standardizer": file.standardizer,
        "config": file.config,
        "models": models,
        "queries": file.queries,
        "study_result": file.study_result,
    }))
}

/// The mixture `fit` learned from `sessions` (path and file, in the order fitted) with feature
/// names `names` as one JSON document (`mixrank fit --out`): the modes, and per session its
/// responsibilities and the state it was pooled in (when it began, its queries, the SHA-256 of
/// its bytes: a session may go on after the fit). `modes_posterior`: with `--modes auto`, the
/// posterior over the number of modes.
pub fn pooled_model_json(
    fit: &crate::fit::Fit,
    model: crate::fit::PoolModel,
    sessions: &[(std::path::PathBuf, super::SessionFile)],
    names: &[String],
    modes_posterior: Option<&[f64]>,
) -> Result<Value> {
    let modes: Vec<Value> = (0..fit.params.modes())
        .map(|m| {
            let w: serde_json::Map<String, Value> = names
                .iter()
                .zip(fit.params.omega(m))
                .map(|(k, v)| (k.clone(), json!(v)))
                .collect();
            json!({"alpha": fit.params.alpha[m], "omega": w})
        })
        .collect();
    let pooled = sessions
        .iter()
        .zip(fit.responsibilities.iter().zip(&fit.rankings))
        .map(|((path, file), (r, n))| {
            Ok(json!({
                "session": path.display().to_string(),
                "created": file.created,
                "seed": file.config.seed,
                "queries": file.queries.len(),
                "sha256": crate::experiment::paper::session_file_hash(path)?,
                "rankings": n,
                "responsibilities": r,
            }))
        })
        .collect::<Result<Vec<Value>>>()?;
    let first = sessions
        .first()
        .ok_or_else(|| Error::invariant("a fit pools at least one session"))?;
    let mut doc = json!({
        "format": "mixrank-pooled-model",
        "version": 1,
        "dataset": first.1.dataset,
        "feature_names": names,
        "model": model,
        "ln_posterior": fit.ln_posterior,
        "modes": modes,
        "sessions": pooled,
    });
    if let Some(posterior) = modes_posterior {
        doc["modes_posterior"] = json!(posterior);
    }
    Ok(doc)
}
