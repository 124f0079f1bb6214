//! Simulated experts answering queries (Sec. 5): per run, Θ* is drawn from the prior with
//! `true_modes` components and answers every query by the model (Eq. 2); each method learns from
//! its own answers with `modes` components and is scored after every query.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::PathBuf;
use std::sync::Arc;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::metrics::{auc, mse, EvalSet};
use super::shard::Shard;
use super::stats::{format_p, mean, paired_t_test, std_err, TTest};
use crate::engine::{identifiability_warning, Engine, EngineConfig};
use crate::model::Prior;
use crate::model::{Answer, Features, Params};
use crate::query::Method;
use crate::rng;
use crate::{Error, Result};

/// One learner compared in a simulation: a query method and its whole engine configuration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Arm {
    /// The name results are keyed by (e.g. `ig`, or `unimodal`).
    pub name: String,
    /// How it chooses queries.
    pub method: Method,
    /// How it learns (modes M, query size K, prior, sampler, annealing, MAP search).
    pub engine: EngineConfig,
}

impl Arm {
    /// An arm named after its method.
    pub fn method(method: Method, engine: EngineConfig) -> Self {
        Arm {
            name: method.name().to_string(),
            method,
            engine,
        }
    }

    /// Mixture components it fits.
    pub fn modes(&self) -> usize {
        self.engine.modes
    }
}

/// One simulation's settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SimConfig {
    /// The set's name (for the record).
    pub dataset: String,
    /// The set's content hash ([`crate::dataset::Dataset::content_hash`]), so that parts
    /// computed on different data are never merged; empty in files written before it was kept.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub dataset_hash: String,
    /// Learners compared, each on its own answers to its own queries.
    pub arms: Vec<Arm>,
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
    /// Items per query K, of every arm's queries and of the evaluation queries.
    pub query_size: usize,
    /// The prior the simulated truth Θ* is drawn from.
    pub truth_prior: Prior,
    /// Simulated experts who rank only their best k of each query, the rest unranked (top-k
    /// answers); `None`: full rankings.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub top_k: Option<usize>,
    /// The stopping rule: a run's arm stops asking once the query it would ask next carries
    /// less estimated information than this many nats; its curves then stay at their last
    /// values (the learner no longer changes). `None`: every run asks `queries`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stop_below: Option<f64>,
    /// Simulated experts who tie neighbours of their ranking whose rewards (under the mode
    /// they answer from, on standardised features) differ by less than this (tied answers);
    /// `None`: strict rankings.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tie_below: Option<f64>,
}

/// The most runs one simulation holds (`--shard` splits a larger sweep into simulations).
pub const MAX_RUNS: usize = 1_000_000;
/// The most queries per run, and evaluation queries.
pub const MAX_QUERIES: usize = 100_000;

impl SimConfig {
    /// Checks the settings against a set of `n_items`; returns warnings.
    pub fn validate(&self, n_items: usize) -> Result<Vec<String>> {
        if self.runs == 0 {
            return Err(Error::param("runs", "must be at least 1"));
        }
        if self.queries == 0 {
            return Err(Error::param("queries", "must be at least 1"));
        }
        // Far beyond any sweep, and small enough that the curves' memory can be allocated
        // (a larger count aborted with a failed allocation).
        for (count, name, most) in [
            (self.runs, "runs", MAX_RUNS),
            (self.queries, "queries", MAX_QUERIES),
            (self.eval_queries, "eval queries", MAX_QUERIES),
        ] {
            if count > most {
                return Err(Error::param(
                    name,
                    format!("{count} is more than the {most} one simulation holds"),
                ));
            }
        }
        if self.arms.is_empty() {
            return Err(Error::param("methods", "name at least one method"));
        }
        let mut names: Vec<&str> = self.arms.iter().map(|a| a.name.as_str()).collect();
        names.sort_unstable();
        if names.windows(2).any(|w| w[0] == w[1]) {
            return Err(Error::param("methods", "two arms share a name"));
        }
        if self.true_modes == 0 {
            return Err(Error::param("true modes", "must be at least 1"));
        }
        if self.eval_queries == 0 {
            return Err(Error::param("eval queries", "must be at least 1"));
        }
        if self.stop_below.is_some_and(|t| !(t.is_finite() && t > 0.0)) {
            return Err(Error::param(
                "stop below",
                "must be a positive, finite number of nats (information is never below 0)",
            ));
        }
        if self.tie_below.is_some_and(|t| !(t.is_finite() && t > 0.0)) {
            return Err(Error::param(
                "tie below",
                "must be a positive reward difference",
            ));
        }
        if let Some(k) = self.top_k {
            if k == 0 || k + 1 >= self.query_size {
                return Err(Error::param(
                    "top k",
                    format!(
                        "{k} must be from 1 to {} (K − 2: with K − 1 places the ranking is whole)",
                        self.query_size.saturating_sub(2)
                    ),
                ));
            }
        }
        let mut warnings = Vec::new();
        for arm in &self.arms {
            if arm.engine.query_size != self.query_size {
                return Err(Error::param(
                    "query size",
                    format!(
                        "arm `{}` asks queries of {} items, the simulation {}",
                        arm.name, arm.engine.query_size, self.query_size
                    ),
                ));
            }
            for w in arm.engine.validate(n_items)? {
                if !warnings.contains(&w) {
                    warnings.push(w);
                }
            }
        }
        self.truth_prior.validate()?;
        // Each run asks distinct queries of K items, and its evaluation queries are distinct too.
        let distinct = crate::query::binomial(n_items, self.query_size);
        for (count, name, what) in [
            (self.eval_queries, "eval queries", "evaluation queries"),
            (self.queries, "queries", "queries per run"),
        ] {
            if (count as u128) > distinct {
                return Err(Error::param(
                    name,
                    format!(
                        "{count} {what} need {count} distinct queries of {} items, but a set of \
                         {n_items} items has only {distinct}",
                        self.query_size
                    ),
                ));
            }
        }
        if self.arms.iter().all(|a| a.modes() != self.true_modes) {
            if let Some(w) = identifiability_warning(self.true_modes, self.query_size) {
                warnings.push(w.replace("modes", "true modes"));
            }
        }
        Ok(warnings)
    }

    /// The arm the others are tested against: information gain if present, else the first.
    pub fn reference_arm(&self) -> Option<&Arm> {
        self.arms
            .iter()
            .find(|a| a.method == Method::InfoGain)
            .or(self.arms.first())
    }
}

/// The curves of one arm over all runs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MethodCurves {
    /// `mse[run][t]` after t + 1 queries (`null` where undefined: mode counts differ).
    pub mse: Vec<Vec<Option<f64>>>,
    /// `ll[run][t]` after t + 1 queries: the paper's log-likelihood, ln of the posterior-mean
    /// probability of the evaluation answers.
    pub ll: Vec<Vec<f64>>,
    /// The companion code's log-likelihood after t + 1 queries: the mean over posterior samples
    /// of the log-probability (never above `ll`).
    #[serde(default)]
    pub ll_mean_of_logs: Vec<Vec<f64>>,
    /// Estimated information (nats) of each asked query, `info[run][t]` (`null` for a first
    /// query drawn at random).
    pub info: Vec<Vec<Option<f64>>>,
    /// Trapezoidal area under each run's MSE curve (`null` where MSE is undefined).
    pub auc_mse: Vec<Option<f64>>,
    /// Trapezoidal area under each run's log-likelihood curve.
    pub auc_ll: Vec<f64>,
    /// The same for `ll_mean_of_logs`.
    #[serde(default)]
    pub auc_ll_mean_of_logs: Vec<f64>,
    /// The point estimate after each query, `map[run][t]`: the MAP, or the posterior mean
    /// with `EngineConfig::estimate` (the field keeps its name for older files).
    pub map: Vec<Vec<Option<Params>>>,
    /// Every answered query, `answers[run][t]`.
    pub answers: Vec<Vec<Answer>>,
    /// The component of the run's truth (0-based) that gave each answer, `answer_modes[run][t]`:
    /// how many answers each true mode gave, which bounds what any learner can find out about it.
    #[serde(default)]
    pub answer_modes: Vec<Vec<usize>>,
    /// Queries each run asked before the stopping rule ended it (`queries` without one).
    #[serde(default)]
    pub queries_asked: Vec<usize>,
    /// With `--modes auto`, the posterior over the number of components in use after each
    /// query, `modes_posterior[run][t][m]`: the probability that m + 1 are in use. Empty for a
    /// learner with a fixed number of modes.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub modes_posterior: Vec<Vec<Vec<f64>>>,
}

/// Everything a simulation produced.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SimResults {
    /// The settings.
    pub config: SimConfig,
    /// Curves per arm name.
    pub methods: BTreeMap<String, MethodCurves>,
    /// The simulated truth Θ* of each run.
    pub truths: Vec<Params>,
    /// Set when these are one shard's runs only ([`Shard::runs`], in that order); `None` for
    /// every run of the configuration.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shard: Option<Shard>,
}

struct RunCurves {
    queries_asked: usize,
    modes_posterior: Vec<Vec<f64>>,
    mse: Vec<Option<f64>>,
    ll: Vec<f64>,
    ll_mean_of_logs: Vec<f64>,
    info: Vec<Option<f64>>,
    map: Vec<Option<Params>>,
    answers: Vec<Answer>,
    answer_modes: Vec<usize>,
}

/// The simulated truth Θ* of run `run` and its evaluation queries: both follow from the seed and
/// the run index alone, so every arm of a run is scored against the same ones.
pub fn run_truth(
    features: &Features,
    config: &SimConfig,
    run: u64,
) -> Result<(Params, EvalSet, u64)> {
    let mut run_rng = rng::derive(config.seed, run);
    let truth = config
        .truth_prior
        .sample(config.true_modes, features.d(), &mut run_rng);
    let eval = EvalSet::new(
        features,
        &truth,
        config.eval_queries,
        config.query_size,
        &mut run_rng,
    )?;
    let arm_seed: u64 = rand::Rng::gen(&mut run_rng);
    Ok((truth, eval, arm_seed))
}

/// Runs the simulation in parallel over runs. The result depends only on the configuration and
/// the features, not on the thread count. `progress` is called once per finished (run, method).
pub fn simulate(
    features: Arc<Features>,
    config: &SimConfig,
    progress: &(dyn Fn() + Sync),
) -> Result<SimResults> {
    simulate_shard(features, config, None, progress)
}

/// [`simulate`] for one shard's runs only (all runs with `None`); the parts of every shard join
/// with [`SimResults::merge`] into what [`simulate`] returns.
pub fn simulate_shard(
    features: Arc<Features>,
    config: &SimConfig,
    shard: Option<Shard>,
    progress: &(dyn Fn() + Sync),
) -> Result<SimResults> {
    config.validate(features.n())?;
    let runs = shard.map_or_else(|| (0..config.runs).collect(), |s| s.runs(config.runs));
    let per_run: Vec<(Params, Vec<RunCurves>)> = runs
        .into_par_iter()
        .map(|run| simulate_run(&features, config, run as u64, progress))
        .collect::<Result<_>>()?;
    let mut methods = BTreeMap::new();
    for (mi, arm) in config.arms.iter().enumerate() {
        let runs: Vec<&RunCurves> = per_run.iter().map(|r| &r.1[mi]).collect();
        let mse: Vec<Vec<Option<f64>>> = runs.iter().map(|r| r.mse.clone()).collect();
        let ll: Vec<Vec<f64>> = runs.iter().map(|r| r.ll.clone()).collect();
        let ll_mean_of_logs: Vec<Vec<f64>> =
            runs.iter().map(|r| r.ll_mean_of_logs.clone()).collect();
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
        let auc_ll_mean_of_logs = ll_mean_of_logs.iter().map(|c| auc(c)).collect();
        methods.insert(
            arm.name.clone(),
            MethodCurves {
                mse,
                ll,
                ll_mean_of_logs,
                info: runs.iter().map(|r| r.info.clone()).collect(),
                auc_mse,
                auc_ll,
                auc_ll_mean_of_logs,
                map: runs.iter().map(|r| r.map.clone()).collect(),
                answers: runs.iter().map(|r| r.answers.clone()).collect(),
                answer_modes: runs.iter().map(|r| r.answer_modes.clone()).collect(),
                queries_asked: runs.iter().map(|r| r.queries_asked).collect(),
                modes_posterior: if arm.engine.auto_modes.is_some() {
                    runs.iter().map(|r| r.modes_posterior.clone()).collect()
                } else {
                    Vec::new()
                },
            },
        );
    }
    Ok(SimResults {
        config: config.clone(),
        methods,
        truths: per_run.into_iter().map(|r| r.0).collect(),
        shard,
    })
}

fn simulate_run(
    features: &Arc<Features>,
    config: &SimConfig,
    run: u64,
    progress: &(dyn Fn() + Sync),
) -> Result<(Params, Vec<RunCurves>)> {
    let (truth, eval, arm_seed) = run_truth(features, config, run)?;
    let mut out = Vec::with_capacity(config.arms.len());
    for arm in &config.arms {
        // Every arm of a run starts from the same stream (common random numbers: the same first,
        // random, query and the same expert noise where their choices agree), and an arm's result
        // does not depend on which other arms run beside it.
        let mut rng = rng::derive(arm_seed, 0);
        let mut engine = Engine::new(features.clone(), arm.engine.clone())?;
        let mut curves = RunCurves {
            queries_asked: config.queries,
            modes_posterior: Vec::with_capacity(config.queries),
            mse: Vec::with_capacity(config.queries),
            ll: Vec::with_capacity(config.queries),
            ll_mean_of_logs: Vec::with_capacity(config.queries),
            info: Vec::with_capacity(config.queries),
            map: Vec::with_capacity(config.queries),
            answers: Vec::with_capacity(config.queries),
            answer_modes: Vec::with_capacity(config.queries),
        };
        for t in 0..config.queries {
            let selection = engine.next_query(arm.method, &mut rng)?;
            let below = |threshold: f64| selection.information.is_some_and(|i| i < threshold);
            // The rule reads the best query's information, which only an information-gain
            // search finds; a random query's information says nothing of what is left.
            let stops = arm.method == Method::InfoGain && config.stop_below.is_some_and(below);
            if t > 0 && stops {
                // Stopped: the learner keeps what it has for the rest of the budget.
                curves.queries_asked = t;
                for _ in t..config.queries {
                    curves.ll.push(curves.ll[t - 1]);
                    curves.ll_mean_of_logs.push(curves.ll_mean_of_logs[t - 1]);
                    curves.mse.push(curves.mse[t - 1]);
                    curves.map.push(curves.map[t - 1].clone());
                    curves.info.push(None);
                    if let Some(last) = curves.modes_posterior.last().cloned() {
                        curves.modes_posterior.push(last);
                    }
                }
                break;
            }
            let (mode, mut ranking) = truth.sample_answer(features, &selection.query, &mut rng);
            if let Some(k) = config.top_k {
                ranking.truncate(k);
            }
            let ties = match config.tie_below {
                Some(delta) => tie_close_neighbours(
                    features,
                    truth.omega(mode),
                    &selection.query,
                    &ranking,
                    delta,
                ),
                None => Vec::new(),
            };
            let answer = Answer {
                query: selection.query,
                ranking,
                ties,
            };
            engine.add_answer(answer.clone())?;
            engine.update_posterior(&mut rng);
            if let Some(posterior) = engine.posterior() {
                let both = eval.ln_likelihoods(features, posterior);
                curves.ll.push(both.paper);
                curves.ll_mean_of_logs.push(both.mean_of_logs);
            }
            if let Some(modes) = engine.modes_posterior() {
                curves.modes_posterior.push(modes);
            }
            let map = engine.estimate();
            curves
                .mse
                .push(map.as_ref().and_then(|estimate| mse(&truth, estimate)));
            curves.map.push(map);
            curves.info.push(selection.information);
            curves.answers.push(answer);
            curves.answer_modes.push(mode);
        }
        out.push(curves);
        progress();
    }
    Ok((truth, out))
}

/// The first place where two JSON values differ, as "path: a against b" (for messages).
fn first_difference(a: &serde_json::Value, b: &serde_json::Value, at: &str) -> Option<String> {
    use serde_json::Value;
    let here = || if at.is_empty() { "config" } else { at }.to_string();
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            let mut keys: Vec<&String> = x.keys().chain(y.keys()).collect();
            keys.sort();
            keys.dedup();
            keys.into_iter().find_map(|k| {
                let null = Value::Null;
                let path = if at.is_empty() {
                    k.clone()
                } else {
                    format!("{at}.{k}")
                };
                first_difference(x.get(k).unwrap_or(&null), y.get(k).unwrap_or(&null), &path)
            })
        }
        (Value::Array(x), Value::Array(y)) if x.len() == y.len() => x
            .iter()
            .zip(y)
            .enumerate()
            .find_map(|(i, (p, q))| first_difference(p, q, &format!("{at}[{i}]"))),
        _ if a == b => None,
        _ => Some(format!("{}: {a} against {b}", here())),
    }
}

/// Mean ± standard error of a metric.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MeanSe {
    /// Mean over runs.
    pub mean: f64,
    /// Standard error of the mean.
    pub se: f64,
    /// Values it is of (one has no standard error).
    #[serde(skip)]
    pub values: usize,
}

impl MeanSe {
    fn of(xs: &[f64]) -> Self {
        MeanSe {
            mean: mean(xs),
            se: std_err(xs),
            values: xs.len(),
        }
    }
}

impl std::fmt::Display for MeanSe {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        // + 0.0 prints −0.0 (a sum of negative zeros) as 0.000.
        if self.values < 2 {
            write!(f, "{:.3} ± n/a", self.mean + 0.0)
        } else {
            write!(f, "{:.3} ± {:.3}", self.mean + 0.0, self.se)
        }
    }
}

/// The per-method summary that tables print.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MethodSummary {
    /// Method name.
    pub method: String,
    /// MSE after the last query (None when undefined).
    pub final_mse: Option<MeanSe>,
    /// Log-likelihood after the last query (the paper's definition).
    pub final_ll: MeanSe,
    /// The same with the companion code's definition (mean over samples of the log).
    pub final_ll_mean_of_logs: MeanSe,
    /// Area under the MSE curve.
    pub auc_mse: Option<MeanSe>,
    /// Area under the log-likelihood curve.
    pub auc_ll: MeanSe,
    /// Area under the mean-of-logs log-likelihood curve.
    pub auc_ll_mean_of_logs: MeanSe,
}

/// A paired comparison of the reference arm (information gain if present) against another.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Comparison {
    /// The reference arm.
    pub reference: String,
    /// The other arm.
    pub against: String,
    /// The t-test on AUC of MSE (reference − other; negative favours the reference).
    pub auc_mse: Option<TTest>,
    /// The t-test on AUC of log-likelihood (reference − other; positive favours the reference).
    pub auc_ll: Option<TTest>,
    /// The same on the mean-of-logs log-likelihood.
    pub auc_ll_mean_of_logs: Option<TTest>,
    /// The t-test on the final log-likelihood.
    pub final_ll: Option<TTest>,
}

/// Which curve.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Metric {
    /// Hungarian-matched MSE.
    Mse,
    /// Log-likelihood of the true answers.
    Ll,
}

/// The first (fractional) query count 1..T at which an increasing `curve` reaches `target`.
pub fn queries_to_reach(curve: &[f64], target: f64) -> Option<f64> {
    if curve.first()? >= &target {
        return Some(1.0);
    }
    curve.windows(2).enumerate().find_map(|(i, w)| {
        (w[1] >= target).then(|| i as f64 + 1.0 + (target - w[0]) / (w[1] - w[0]))
    })
}

impl MethodCurves {
    /// The values of a metric after query `t` over all runs (undefined ones left out).
    pub fn column(&self, metric: Metric, t: usize) -> Vec<f64> {
        match metric {
            Metric::Mse => self
                .mse
                .iter()
                .filter_map(|r| r.get(t).copied().flatten())
                .collect(),
            Metric::Ll => self.ll.iter().filter_map(|r| r.get(t).copied()).collect(),
        }
    }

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

impl MethodCurves {
    /// Run `at` of these curves only.
    fn run(&self, at: usize) -> MethodCurves {
        MethodCurves {
            mse: vec![self.mse[at].clone()],
            ll: vec![self.ll[at].clone()],
            ll_mean_of_logs: self.ll_mean_of_logs.get(at).cloned().into_iter().collect(),
            info: vec![self.info[at].clone()],
            auc_mse: vec![self.auc_mse[at]],
            auc_ll: vec![self.auc_ll[at]],
            auc_ll_mean_of_logs: self
                .auc_ll_mean_of_logs
                .get(at)
                .copied()
                .into_iter()
                .collect(),
            map: vec![self.map[at].clone()],
            answers: vec![self.answers[at].clone()],
            answer_modes: self.answer_modes.get(at).cloned().into_iter().collect(),
            queries_asked: self.queries_asked.get(at).copied().into_iter().collect(),
            modes_posterior: self.modes_posterior.get(at).cloned().into_iter().collect(),
        }
    }

    fn append(&mut self, mut other: MethodCurves) {
        self.mse.append(&mut other.mse);
        self.ll.append(&mut other.ll);
        self.ll_mean_of_logs.append(&mut other.ll_mean_of_logs);
        self.info.append(&mut other.info);
        self.auc_mse.append(&mut other.auc_mse);
        self.auc_ll.append(&mut other.auc_ll);
        self.auc_ll_mean_of_logs
            .append(&mut other.auc_ll_mean_of_logs);
        self.map.append(&mut other.map);
        self.answers.append(&mut other.answers);
        self.answer_modes.append(&mut other.answer_modes);
        self.queries_asked.append(&mut other.queries_asked);
        self.modes_posterior.append(&mut other.modes_posterior);
    }

    /// With `--modes auto`: the mean posterior over the number of components in use after the
    /// last query, and the share of runs whose most probable number equals `truth`.
    pub fn final_modes(&self, truth: usize) -> Option<(Vec<f64>, f64)> {
        let finals: Vec<&Vec<f64>> = self
            .modes_posterior
            .iter()
            .filter_map(|r| r.last())
            .collect();
        let first = finals.first()?;
        let mut mean_posterior = vec![0.0; first.len()];
        for f in &finals {
            for (m, p) in mean_posterior.iter_mut().zip(f.iter()) {
                *m += p / finals.len() as f64;
            }
        }
        let right = finals
            .iter()
            .filter(|f| crate::inference::most_probable_modes(f) == truth)
            .count();
        Some((mean_posterior, right as f64 / finals.len() as f64))
    }

    /// With `--modes auto`: runs right (most probable number in use = `truth`) and runs, grouped
    /// by how many answers the run's rarest true mode gave: none, one or two, three or more.
    /// `None` without the posteriors or the answers' modes (files written before 2026-12-21).
    pub fn modes_right_by_rarest(&self, truth: usize) -> Option<[(usize, usize); 3]> {
        if self.modes_posterior.is_empty() || self.answer_modes.len() != self.modes_posterior.len()
        {
            return None;
        }
        let mut groups = [(0, 0); 3];
        for (posterior, modes) in self.modes_posterior.iter().zip(&self.answer_modes) {
            let final_posterior = posterior.last()?;
            let rarest = (0..truth)
                .map(|m| modes.iter().filter(|&&a| a == m).count())
                .min()
                .unwrap_or(0);
            let group = &mut groups[match rarest {
                0 => 0,
                1 | 2 => 1,
                _ => 2,
            }];
            group.1 += 1;
            if crate::inference::most_probable_modes(final_posterior) == truth {
                group.0 += 1;
            }
        }
        Some(groups)
    }

    fn runs(&self) -> usize {
        self.ll.len()
    }

    /// What does not fit `runs` runs of `queries` queries each, as a simulation writes them
    /// (a field that older files lack may be empty); `None` when everything fits.
    fn shape_error(&self, runs: usize, queries: usize) -> Option<String> {
        let per_run: [(&str, usize, bool); 12] = [
            ("mse", self.mse.len(), false),
            ("ll", self.ll.len(), false),
            ("info", self.info.len(), false),
            ("auc_mse", self.auc_mse.len(), false),
            ("auc_ll", self.auc_ll.len(), false),
            ("map", self.map.len(), false),
            ("answers", self.answers.len(), false),
            ("ll_mean_of_logs", self.ll_mean_of_logs.len(), true),
            ("auc_ll_mean_of_logs", self.auc_ll_mean_of_logs.len(), true),
            ("answer_modes", self.answer_modes.len(), true),
            ("queries_asked", self.queries_asked.len(), true),
            ("modes_posterior", self.modes_posterior.len(), true),
        ];
        for (field, len, optional) in per_run {
            if len != runs && !(optional && len == 0) {
                return Some(format!("`{field}` holds {len} runs, not {runs}"));
            }
        }
        let per_query: [(&str, Vec<usize>); 4] = [
            ("mse", self.mse.iter().map(Vec::len).collect()),
            ("ll", self.ll.iter().map(Vec::len).collect()),
            ("info", self.info.iter().map(Vec::len).collect()),
            ("map", self.map.iter().map(Vec::len).collect()),
        ];
        for (field, lens) in per_query {
            if let Some((run, len)) = lens.iter().enumerate().find(|(_, &l)| l != queries) {
                return Some(format!(
                    "`{field}` of its run {} holds {len} values, not one per query ({queries})",
                    run + 1
                ));
            }
        }
        None
    }
}

impl SimResults {
    /// The results one machine would have computed, from the parts of every shard (each with
    /// the file it came from, for the errors): same configuration, every shard of `I/N` once.
    pub fn merge(parts: Vec<(PathBuf, SimResults)>) -> Result<SimResults> {
        let Some((first_path, first)) = parts.first() else {
            return Err(Error::param("parts", "name at least one part to merge"));
        };
        let config = first.config.clone();
        let mut by_index: BTreeMap<usize, (PathBuf, SimResults)> = BTreeMap::new();
        let mut count = None;
        for (path, part) in parts.iter().cloned() {
            let Some(shard) = part.shard else {
                return Err(Error::data(
                    &path,
                    "not a shard's part (it was not written with --shard I/N)",
                ));
            };
            if part.config.dataset_hash != config.dataset_hash {
                return Err(Error::data(
                    &path,
                    format!(
                        "it ran on other data than {} (set `{}`, content hash {} against {}): \
                         parts of one sweep run on the same set",
                        first_path.display(),
                        part.config.dataset,
                        short_hash(&part.config.dataset_hash),
                        short_hash(&config.dataset_hash)
                    ),
                ));
            }
            if part.config != config {
                let which = first_difference(
                    &serde_json::to_value(&part.config).unwrap_or_default(),
                    &serde_json::to_value(config).unwrap_or_default(),
                    "",
                )
                .map_or_else(String::new, |d| format!(" ({d})"));
                return Err(Error::data(
                    &path,
                    format!(
                        "its settings differ from those of {}{which}: parts of one sweep share \
                         every flag but --shard",
                        first_path.display()
                    ),
                ));
            }
            if *count.get_or_insert(shard.count) != shard.count {
                return Err(Error::data(
                    &path,
                    format!(
                        "it is shard {shard}, but {} is of {} shards",
                        first_path.display(),
                        count.unwrap_or(0)
                    ),
                ));
            }
            if let Some(arm) = config
                .arms
                .iter()
                .find(|a| !part.methods.contains_key(&a.name))
            {
                return Err(Error::data(
                    &path,
                    format!("not a whole part: method `{}` is missing", arm.name),
                ));
            }
            let expected = shard.runs(config.runs).len();
            let held = part.truths.len();
            if held != expected
                || config
                    .arms
                    .iter()
                    .any(|a| part.methods.get(&a.name).map(MethodCurves::runs) != Some(expected))
            {
                return Err(Error::data(
                    &path,
                    format!(
                        "shard {shard} of {} runs should hold {expected} runs",
                        config.runs
                    ),
                ));
            }
            for (name, curves) in &part.methods {
                if let Some(wrong) = curves.shape_error(expected, config.queries) {
                    return Err(Error::data(
                        &path,
                        format!("not a whole part: method `{name}`: {wrong}"),
                    ));
                }
            }
            if let Some((other, _)) = by_index.get(&shard.index) {
                return Err(Error::data(
                    &path,
                    format!("shard {shard} is given twice (also {})", other.display()),
                ));
            }
            by_index.insert(shard.index, (path, part));
        }
        let count = count.unwrap_or(1);
        let missing: Vec<String> = (0..count)
            .filter(|i| !by_index.contains_key(i))
            .map(|i| format!("{i}/{count}"))
            .collect();
        if !missing.is_empty() {
            return Err(Error::param(
                "parts",
                format!(
                    "shard {} missing: merge needs every part",
                    missing.join(", ")
                ),
            ));
        }
        let mut methods: BTreeMap<String, MethodCurves> = config
            .arms
            .iter()
            .map(|a| {
                let empty = MethodCurves {
                    mse: vec![],
                    ll: vec![],
                    ll_mean_of_logs: vec![],
                    info: vec![],
                    auc_mse: vec![],
                    auc_ll: vec![],
                    auc_ll_mean_of_logs: vec![],
                    map: vec![],
                    answers: vec![],
                    answer_modes: vec![],
                    queries_asked: vec![],
                    modes_posterior: vec![],
                };
                (a.name.clone(), empty)
            })
            .collect();
        let mut truths = Vec::with_capacity(config.runs);
        for run in 0..config.runs {
            let part = &by_index[&(run % count)].1;
            let at = run / count;
            truths.push(part.truths[at].clone());
            for (name, curves) in methods.iter_mut() {
                curves.append(part.methods[name].run(at));
            }
        }
        Ok(SimResults {
            config,
            methods,
            truths,
            shard: None,
        })
    }

    /// Per-arm summaries, in the configured order.
    pub fn summaries(&self) -> Vec<MethodSummary> {
        self.config
            .arms
            .iter()
            .filter_map(|arm| {
                let c = self.methods.get(&arm.name)?;
                let finals = |curves: &[Vec<f64>]| -> Vec<f64> {
                    curves.iter().filter_map(|r| r.last().copied()).collect()
                };
                Some(MethodSummary {
                    method: arm.name.clone(),
                    final_mse: c.finals_mse().map(|v| MeanSe::of(&v)),
                    final_ll: MeanSe::of(&finals(&c.ll)),
                    final_ll_mean_of_logs: MeanSe::of(&finals(&c.ll_mean_of_logs)),
                    auc_mse: c.auc_mse_values().map(|v| MeanSe::of(&v)),
                    auc_ll: MeanSe::of(&c.auc_ll),
                    auc_ll_mean_of_logs: MeanSe::of(&c.auc_ll_mean_of_logs),
                })
            })
            .collect()
    }

    /// Paired t-tests of the reference arm against each other arm.
    pub fn comparisons(&self) -> Vec<Comparison> {
        let Some(reference) = self.config.reference_arm() else {
            return Vec::new();
        };
        let Some(ig) = self.methods.get(&reference.name) else {
            return Vec::new();
        };
        let finals = |c: &MethodCurves| -> Vec<f64> {
            c.ll.iter().filter_map(|r| r.last().copied()).collect()
        };
        self.config
            .arms
            .iter()
            .filter(|a| a.name != reference.name)
            .filter_map(|arm| {
                let other = self.methods.get(&arm.name)?;
                let auc_mse = match (ig.auc_mse_values(), other.auc_mse_values()) {
                    (Some(a), Some(b)) => paired_t_test(&a, &b),
                    _ => None,
                };
                Some(Comparison {
                    reference: reference.name.clone(),
                    against: arm.name.clone(),
                    auc_mse,
                    auc_ll: paired_t_test(&ig.auc_ll, &other.auc_ll),
                    auc_ll_mean_of_logs: paired_t_test(
                        &ig.auc_ll_mean_of_logs,
                        &other.auc_ll_mean_of_logs,
                    ),
                    final_ll: paired_t_test(&finals(ig), &finals(other)),
                })
            })
            .collect()
    }

    /// The mean curve of a metric for one arm (`None` entries are skipped per query).
    pub fn mean_curve(&self, arm: &str, metric: Metric) -> Option<Vec<f64>> {
        let c = self.methods.get(arm)?;
        Some(
            (0..self.config.queries)
                .map(|t| mean(&c.column(metric, t)))
                .collect(),
        )
    }

    /// How many queries the reference arm needs to reach `other`'s final mean log-likelihood
    /// (linear interpolation between queries; `None` if it never does).
    pub fn queries_to_match(&self, other: &str) -> Option<f64> {
        let reference = self.config.reference_arm()?;
        let ig = self.mean_curve(&reference.name, Metric::Ll)?;
        let target = *self.mean_curve(other, Metric::Ll)?.last()?;
        queries_to_reach(&ig, target)
    }

    /// The printed table: per method final and AUC values (mean ± s.e.), then the t-tests.
    pub fn table(&self) -> String {
        let mut s = String::new();
        let c = &self.config;
        // A shard's table covers its own runs.
        let runs = match self.shard {
            Some(shard) => format!("{} of {} runs", shard.runs(c.runs).len(), c.runs),
            None => crate::text::count(c.runs, "run"),
        };
        let _ = writeln!(
            s,
            "dataset {} · {runs} · {} · K = {} · learner M = {} · true M = {} · seed {}",
            c.dataset,
            crate::text::count(c.queries, "query"),
            c.query_size,
            {
                let mut modes: Vec<String> =
                    c.arms.iter().map(|a| a.engine.modes_label()).collect();
                modes.dedup();
                modes.join("/")
            },
            c.true_modes,
            c.seed
        );
        let mut departures: Vec<String> = Vec::new();
        // The chains' size is the bench's own setting there (`samples`), so it is named here.
        let paper = crate::inference::MhParams::default();
        let chains = c
            .arms
            .iter()
            .map(|a| &a.engine.mh)
            .filter(|mh| (mh.chains, mh.steps) != (paper.chains, paper.steps))
            .map(|mh| format!("{} chains × {} steps", mh.chains, mh.steps));
        for departure in chains.chain(c.arms.iter().flat_map(|a| a.engine.departures())) {
            if !departures.contains(&departure) {
                departures.push(departure);
            }
        }
        if !departures.is_empty() {
            let _ = writeln!(s, "learner: {}", departures.join(" · "));
        }
        // How the simulated experts answer changes every number below, so it is named.
        let mut experts = Vec::new();
        if let Some(k) = c.top_k {
            experts.push(format!("rank only their best {k} of each query"));
        }
        if let Some(delta) = c.tie_below {
            experts.push(format!(
                "tie items whose rewards differ by less than {delta}"
            ));
        }
        if !experts.is_empty() {
            let _ = writeln!(s, "experts: {}", experts.join(" · "));
        }
        let summaries = self.summaries();
        let mean_estimate = c
            .arms
            .iter()
            .any(|a| a.engine.estimate == crate::inference::Estimate::Mean);
        if mean_estimate && summaries.iter().all(|m| m.final_mse.is_none()) {
            let _ = writeln!(
                s,
                "(the estimate is scored by the MSE only, and there is none here: the learner's M \
                 is not the true M)"
            );
        }
        // The first column as wide as the longest arm name (`random-auto`), at least 8.
        let w = summaries
            .iter()
            .map(|m| m.method.chars().count())
            .max()
            .unwrap_or(0)
            .max(8);
        let _ = writeln!(
            s,
            "{:<w$} {:>18} {:>18} {:>20} {:>20} {:>20}",
            "method", "final MSE", "final LL", "AUC MSE", "AUC LL", "AUC LL mean-of-logs"
        );
        let na = || "n/a".to_string();
        for m in summaries {
            let _ = writeln!(
                s,
                "{:<w$} {:>18} {:>18} {:>20} {:>20} {:>20}",
                m.method,
                m.final_mse.map_or_else(na, |v| v.to_string()),
                m.final_ll.to_string(),
                m.auc_mse.map_or_else(na, |v| v.to_string()),
                m.auc_ll.to_string(),
                m.auc_ll_mean_of_logs.to_string()
            );
        }
        for cmp in self.comparisons() {
            let fmt = |t: Option<TTest>| {
                t.map_or_else(na, |t| format!("p = {} (t = {:.2})", format_p(t.p), t.t))
            };
            let _ = writeln!(
                s,
                "paired t-test {} vs {}: AUC MSE {} · AUC LL {} · AUC LL mean-of-logs {}",
                cmp.reference,
                cmp.against,
                fmt(cmp.auc_mse),
                fmt(cmp.auc_ll),
                fmt(cmp.auc_ll_mean_of_logs)
            );
        }
        for arm in &c.arms {
            let Some((posterior, right)) = self
                .methods
                .get(&arm.name)
                .and_then(|m| m.final_modes(c.true_modes))
            else {
                continue;
            };
            let shares: Vec<String> = posterior
                .iter()
                .enumerate()
                .map(|(m, p)| format!("{}: {p:.2}", m + 1))
                .collect();
            let _ = write!(
                s,
                "{} modes in use after query {} (mean posterior) {} · most probable = true M {} in {:.0}% of runs",
                arm.name,
                c.queries,
                shares.join(", "),
                c.true_modes,
                100.0 * right
            );
            // Where the truth has several modes, how often its rarest one answered bounds
            // what any learner could find: a mode that gave no answer is invisible.
            match self.methods[&arm.name].modes_right_by_rarest(c.true_modes) {
                Some([none, few, more]) if c.true_modes > 1 => {
                    let _ = writeln!(
                        s,
                        " (by the answers of the rarest true mode: none {}/{}, one or two {}/{}, \
                         three or more {}/{})",
                        none.0, none.1, few.0, few.1, more.0, more.1
                    );
                }
                _ => s.push('\n'),
            }
        }
        if let Some(threshold) = c.stop_below {
            let _ = write!(
                s,
                "stopping below {threshold} nats (information-gain learners only; the others \
                 ask every query): mean queries asked of {} per run",
                c.queries
            );
            for arm in &c.arms {
                if let Some(m) = self.methods.get(&arm.name) {
                    let asked: Vec<f64> = m.queries_asked.iter().map(|&q| q as f64).collect();
                    let _ = write!(s, " · {} {:.2}", arm.name, mean(&asked));
                }
            }
            s.push('\n');
        }
        s.push_str(
            "LL: the paper's log-likelihood, ln of the posterior-mean probability of the evaluation \
             answers; mean-of-logs: the companion code's, the posterior mean of the log-probability\n",
        );
        s
    }

    /// The JSON written by `--out`: the config, every curve, the summaries and the t-tests.
    pub fn to_json(&self) -> serde_json::Value {
        let mut json = serde_json::json!({
            "config": self.config,
            "methods": self.methods,
            "truths": self.truths,
            "summary": self.summaries(),
            "tests": self.comparisons(),
        });
        if let Some(shard) = self.shard {
            json["shard"] = serde_json::json!(shard);
        }
        json
    }
}

/// The ties of a simulated expert's `ranking` of `query`: each neighbour whose reward under
/// `omega` is within `delta` of the one before joins its tier, while the answer stays within
/// [`crate::model::MAX_TIED_ORDERS`] orders.
pub fn tie_close_neighbours(
    features: &Features,
    omega: &[f64],
    query: &[usize],
    ranking: &[usize],
    delta: f64,
) -> Vec<usize> {
    let rewards: Vec<f64> = ranking.iter().map(|&i| features.reward(i, omega)).collect();
    let mut ties = Vec::new();
    for p in 1..ranking.len() {
        if (rewards[p] - rewards[p - 1]).abs() < delta {
            ties.push(p);
            let probe = Answer {
                query: query.to_vec(),
                ranking: ranking.to_vec(),
                ties: ties.clone(),
            };
            if probe.check_ties().is_err() {
                ties.pop();
            }
        }
    }
    ties
}

/// A content hash as a merge error shows it, or a word when none was kept.
fn short_hash(hash: &str) -> String {
    if hash.is_empty() {
        "(not kept)".into()
    } else {
        format!("{}…", crate::dataset::Dataset::short_hash(hash))
    }
}
