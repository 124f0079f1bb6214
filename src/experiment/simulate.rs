//! Simulated experts answering queries (Sec. 5): per run, Θ* is drawn from the prior with
//! `true_modes` components and answers every query by the model (Eq. 2); each method learns from
//! its own answers with `modes` components and is scored after every query.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::sync::Arc;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::metrics::{auc, mse, EvalSet};
use super::stats::{mean, paired_t_test, std_err, TTest};
use crate::engine::{identifiability_warning, Engine, EngineConfig};
use crate::model::{Answer, Features};
use crate::query::Method;
use crate::rng;
use crate::{Error, Result};

/// One simulation's settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SimConfig {
    /// The set's name (for the record).
    pub dataset: String,
    /// Methods compared, each on its own answers.
    pub methods: Vec<Method>,
    /// Independent runs (expert draws).
    pub runs: usize,
    /// Queries per run.
    pub queries: usize,
    /// Components of the simulated truth.
    pub true_modes: usize,
    /// Evaluation queries per run for the log-likelihood.
    pub eval_queries: usize,
    /// Seed of everything.
    pub seed: u64,
    /// The learner (its `modes` and `query_size` included).
    pub engine: EngineConfig,
}

impl SimConfig {
    /// Checks the settings against a set of `n_items`; returns warnings.
    pub fn validate(&self, n_items: usize) -> Result<Vec<String>> {
        if self.runs == 0 {
            return Err(Error::param("runs", "must be at least 1"));
        }
        if self.queries == 0 {
            return Err(Error::param("queries", "must be at least 1"));
        }
        if self.methods.is_empty() {
            return Err(Error::param("methods", "name at least one method"));
        }
        if self.true_modes == 0 {
            return Err(Error::param("true modes", "must be at least 1"));
        }
        if self.eval_queries == 0 {
            return Err(Error::param("eval queries", "must be at least 1"));
        }
        let mut warnings = self.engine.validate(n_items)?;
        if self.true_modes != self.engine.modes {
            if let Some(w) = identifiability_warning(self.true_modes, self.engine.query_size) {
                warnings.push(w.replace("modes", "true modes"));
            }
        }
        Ok(warnings)
    }
}

/// The curves of one method over all runs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MethodCurves {
    /// `mse[run][t]` after t + 1 queries (`null` where undefined: mode counts differ).
    pub mse: Vec<Vec<Option<f64>>>,
    /// `ll[run][t]` after t + 1 queries.
    pub ll: Vec<Vec<f64>>,
    /// Estimated information (nats) of each asked query, `info[run][t]` (`null` for the first).
    pub info: Vec<Vec<Option<f64>>>,
    /// Trapezoidal area under each run's MSE curve (`null` where MSE is undefined).
    pub auc_mse: Vec<Option<f64>>,
    /// Trapezoidal area under each run's log-likelihood curve.
    pub auc_ll: Vec<f64>,
}

/// Everything a simulation produced.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SimResults {
    /// The settings.
    pub config: SimConfig,
    /// Curves per method name.
    pub methods: BTreeMap<String, MethodCurves>,
}

struct RunCurves {
    mse: Vec<Option<f64>>,
    ll: Vec<f64>,
    info: Vec<Option<f64>>,
}

/// Runs the simulation in parallel over runs. The result depends only on the configuration and
/// the features, not on the thread count. `progress` is called once per finished (run, method).
pub fn simulate(
    features: Arc<Features>,
    config: &SimConfig,
    progress: &(dyn Fn() + Sync),
) -> Result<SimResults> {
    config.validate(features.n())?;
    let per_run: Vec<Vec<RunCurves>> = (0..config.runs)
        .into_par_iter()
        .map(|run| simulate_run(&features, config, run as u64, progress))
        .collect::<Result<_>>()?;
    let mut methods = BTreeMap::new();
    for (mi, method) in config.methods.iter().enumerate() {
        let runs: Vec<&RunCurves> = per_run.iter().map(|r| &r[mi]).collect();
        let mse: Vec<Vec<Option<f64>>> = runs.iter().map(|r| r.mse.clone()).collect();
        let ll: Vec<Vec<f64>> = runs.iter().map(|r| r.ll.clone()).collect();
        let auc_mse = mse
            .iter()
            .map(|c| {
                c.iter()
                    .copied()
                    .collect::<Option<Vec<f64>>>()
                    .map(|v| auc(&v))
            })
            .collect();
        let auc_ll = ll.iter().map(|c| auc(c)).collect();
        methods.insert(
            method.name().to_string(),
            MethodCurves {
                mse,
                ll,
                info: runs.iter().map(|r| r.info.clone()).collect(),
                auc_mse,
                auc_ll,
            },
        );
    }
    Ok(SimResults {
        config: config.clone(),
        methods,
    })
}

fn simulate_run(
    features: &Arc<Features>,
    config: &SimConfig,
    run: u64,
    progress: &(dyn Fn() + Sync),
) -> Result<Vec<RunCurves>> {
    let mut run_rng = rng::derive(config.seed, run);
    let truth = config
        .engine
        .prior
        .sample(config.true_modes, features.d(), &mut run_rng);
    let eval = EvalSet::new(
        features,
        &truth,
        config.eval_queries,
        config.engine.query_size,
        &mut run_rng,
    )?;
    let run_seed: u64 = rand::Rng::gen(&mut run_rng);
    let mut out = Vec::with_capacity(config.methods.len());
    for method in &config.methods {
        // A method's stream depends on the method, not on which others run beside it.
        let stream = Method::ALL.iter().position(|m| m == method).unwrap_or(0) as u64;
        let mut rng = rng::derive(run_seed, stream);
        let mut engine = Engine::new(features.clone(), config.engine.clone())?;
        let mut curves = RunCurves {
            mse: Vec::with_capacity(config.queries),
            ll: Vec::with_capacity(config.queries),
            info: Vec::with_capacity(config.queries),
        };
        for _ in 0..config.queries {
            let selection = engine.next_query(*method, &mut rng)?;
            let ranking = truth.sample_ranking(features, &selection.query, &mut rng);
            engine.add_answer(Answer {
                query: selection.query,
                ranking,
            })?;
            let posterior = engine.update_posterior(&mut rng).clone();
            curves.ll.push(eval.log_likelihood(features, &posterior));
            curves.mse.push(
                engine
                    .map()
                    .and_then(|(estimate, _)| mse(&truth, &estimate)),
            );
            curves.info.push(selection.information);
        }
        out.push(curves);
        progress();
    }
    Ok(out)
}

/// Mean ± standard error of a metric.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MeanSe {
    /// Mean over runs.
    pub mean: f64,
    /// Standard error of the mean.
    pub se: f64,
}

impl MeanSe {
    fn of(xs: &[f64]) -> Self {
        MeanSe {
            mean: mean(xs),
            se: std_err(xs),
        }
    }
}

impl std::fmt::Display for MeanSe {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{:.3} ± {:.3}", self.mean, self.se)
    }
}

/// The per-method summary that tables print.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MethodSummary {
    /// Method name.
    pub method: String,
    /// MSE after the last query (None when undefined).
    pub final_mse: Option<MeanSe>,
    /// Log-likelihood after the last query.
    pub final_ll: MeanSe,
    /// Area under the MSE curve.
    pub auc_mse: Option<MeanSe>,
    /// Area under the log-likelihood curve.
    pub auc_ll: MeanSe,
}

/// A paired comparison of one method against information gain.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Comparison {
    /// The other method.
    pub against: String,
    /// The t-test on AUC of MSE (IG − other; negative favours IG).
    pub auc_mse: Option<TTest>,
    /// The t-test on AUC of log-likelihood (IG − other; positive favours IG).
    pub auc_ll: Option<TTest>,
}

impl MethodCurves {
    fn finals_mse(&self) -> Option<Vec<f64>> {
        self.mse
            .iter()
            .map(|c| c.last().copied().flatten())
            .collect()
    }
    fn auc_mse_values(&self) -> Option<Vec<f64>> {
        self.auc_mse.iter().copied().collect()
    }
}

impl SimResults {
    /// Per-method summaries, in the configured order.
    pub fn summaries(&self) -> Vec<MethodSummary> {
        self.config
            .methods
            .iter()
            .filter_map(|m| {
                let c = self.methods.get(m.name())?;
                let finals_ll: Vec<f64> = c.ll.iter().filter_map(|r| r.last().copied()).collect();
                Some(MethodSummary {
                    method: m.name().to_string(),
                    final_mse: c.finals_mse().map(|v| MeanSe::of(&v)),
                    final_ll: MeanSe::of(&finals_ll),
                    auc_mse: c.auc_mse_values().map(|v| MeanSe::of(&v)),
                    auc_ll: MeanSe::of(&c.auc_ll),
                })
            })
            .collect()
    }

    /// Paired t-tests of information gain against each other method (empty without IG).
    pub fn comparisons(&self) -> Vec<Comparison> {
        let Some(ig) = self.methods.get(Method::InfoGain.name()) else {
            return Vec::new();
        };
        self.config
            .methods
            .iter()
            .filter(|m| **m != Method::InfoGain)
            .filter_map(|m| {
                let other = self.methods.get(m.name())?;
                let auc_mse = match (ig.auc_mse_values(), other.auc_mse_values()) {
                    (Some(a), Some(b)) => paired_t_test(&a, &b),
                    _ => None,
                };
                Some(Comparison {
                    against: m.name().to_string(),
                    auc_mse,
                    auc_ll: paired_t_test(&ig.auc_ll, &other.auc_ll),
                })
            })
            .collect()
    }

    /// The printed table: per method final and AUC values (mean ± s.e.), then the t-tests.
    pub fn table(&self) -> String {
        let mut s = String::new();
        let c = &self.config;
        let _ = writeln!(
            s,
            "dataset {} · {} runs · {} queries · K = {} · learner M = {} · true M = {} · seed {}",
            c.dataset, c.runs, c.queries, c.engine.query_size, c.engine.modes, c.true_modes, c.seed
        );
        let _ = writeln!(
            s,
            "{:<8} {:>18} {:>18} {:>20} {:>20}",
            "method", "final MSE", "final LL", "AUC MSE", "AUC LL"
        );
        let na = || "n/a".to_string();
        for m in self.summaries() {
            let _ = writeln!(
                s,
                "{:<8} {:>18} {:>18} {:>20} {:>20}",
                m.method,
                m.final_mse.map_or_else(na, |v| v.to_string()),
                m.final_ll.to_string(),
                m.auc_mse.map_or_else(na, |v| v.to_string()),
                m.auc_ll.to_string()
            );
        }
        for cmp in self.comparisons() {
            let fmt = |t: Option<TTest>| {
                t.map_or_else(na, |t| format!("p = {:.3e} (t = {:.2})", t.p, t.t))
            };
            let _ = writeln!(
                s,
                "paired t-test ig vs {}: AUC MSE {} · AUC LL {}",
                cmp.against,
                fmt(cmp.auc_mse),
                fmt(cmp.auc_ll)
            );
        }
        s
    }

    /// The JSON written by `--out`: the config, every curve, the summaries and the t-tests.
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::json!({
            "config": self.config,
            "methods": self.methods,
            "summary": self.summaries(),
            "tests": self.comparisons(),
        })
    }
}
