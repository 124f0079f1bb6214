//! The paper's experiments, each from one call (Sec. 5, App. J, K): settings, runs, and what
//! they write — `results.json`, `summary.md` and PNG figures.
//!
//! [`EXPERIMENTS`] is the one list: each entry carries its own runner and its progress count, so
//! an experiment cannot be listed without being runnable.

use std::fmt::Write as _;
use std::path::PathBuf;
use std::sync::Arc;

use serde_json::{json, Map, Value};

use super::baseline::{ln_likelihood_of_point, top_choice_estimate};
use super::metrics::EvalSet;
use super::output::Output;
use super::policy_reward::{self, PolicyRewardConfig};
use super::simulate::{run_truth, simulate, Arm, Metric, SimConfig, SimResults};
use super::stats::{format_p, mean, paired_t_test, std_err};
use crate::dataset::{self, Dataset};
use crate::engine::EngineConfig;
use crate::fsutil::write_atomic;
use crate::model::{Answer, Features};
use crate::query::Method;
use crate::{Error, Result};

/// What the caller chooses.
#[derive(Debug, Clone)]
pub struct ExperimentOptions {
    /// Runs (default: the paper's count, or the quick count).
    pub runs: Option<usize>,
    /// Queries per run (default 15).
    pub queries: Option<usize>,
    /// Seed of everything.
    pub seed: u64,
    /// Folder the experiment's files go into.
    pub out: PathBuf,
    /// Few runs, to finish in about a minute.
    pub quick: bool,
    /// Study sessions for `unimodal-baseline`.
    pub sessions: Vec<PathBuf>,
}

/// One experiment of the paper.
pub struct Experiment {
    /// Command-line name.
    pub name: &'static str,
    /// What it reproduces.
    pub about: &'static str,
    /// The paper's run count.
    pub runs: usize,
    /// Runs with `--quick`.
    pub quick_runs: usize,
    /// Progress ticks of `runs` runs (runs × arms, plus policy searches).
    ticks: fn(u64) -> u64,
    /// Runs it: writes figures and summary text into the output, results into the JSON map.
    body: fn(&Setup, &mut Output, &mut Map<String, Value>) -> Result<()>,
}

/// Every experiment, in the paper's order.
pub const EXPERIMENTS: [Experiment; 6] = [
    Experiment {
        name: "unimodal-vs-bimodal",
        about: "Fig. 3: random querying, M = 2 truth, learner M = 1 vs M = 2; MSE mean and median with quartiles (lunar_lander)",
        runs: 100,
        quick_runs: 8,
        ticks: |runs| 2 * runs,
        body: unimodal_vs_bimodal,
    },
    Experiment {
        name: "querying",
        about: "Fig. 4: IG vs random vs volume removal, M = 2, K = 6; MSE and log-likelihood on lunar_lander and fetch",
        runs: 75,
        quick_runs: 6,
        ticks: |runs| 6 * runs,
        body: querying,
    },
    Experiment {
        name: "synthetic-m5",
        about: "Fig. 9 (App. J.1): the synthetic set with M = 5, K = 6; IG vs random vs volume removal",
        runs: 250,
        quick_runs: 6,
        ticks: |runs| 3 * runs,
        body: synthetic_m5,
    },
    Experiment {
        name: "misspecified-m",
        about: "Fig. 10 (App. J.2): truth M = 5, IG learners with M = 1, 3, 5, 7; log-likelihood (synthetic)",
        runs: 100,
        quick_runs: 5,
        ticks: |runs| 4 * runs,
        body: misspecified_m,
    },
    Experiment {
        name: "policy-reward",
        about: "Fig. 5: policies found for each mode's MAP reward, scored under the matched true reward; IG vs random (lunar_lander)",
        runs: 75,
        quick_runs: 3,
        ticks: |runs| 2 * runs + policy_reward::ticks(runs as usize),
        body: policy_reward,
    },
    Experiment {
        name: "unimodal-baseline",
        about: "App. K / Table 1: normalised sum of top-choice features vs the mixture MAP, log-likelihood on evaluation queries",
        runs: 75,
        quick_runs: 8,
        ticks: |runs| 2 * runs,
        body: unimodal_baseline,
    },
];

/// The experiments' names, in the paper's order.
pub fn names() -> impl Iterator<Item = &'static str> {
    EXPERIMENTS.iter().map(|e| e.name)
}

/// Finds an experiment by name.
pub fn find(name: &str) -> Result<&'static Experiment> {
    EXPERIMENTS
        .iter()
        .find(|e| e.name == name)
        .ok_or_else(|| Error::UnknownName {
            kind: "experiment",
            name: name.to_string(),
            expected: format!("one of {}, or all", names().collect::<Vec<_>>().join(", ")),
        })
}

/// What a finished experiment wrote.
pub struct Written {
    /// The files, in writing order.
    pub files: Vec<PathBuf>,
    /// The text of `summary.md`.
    pub summary: String,
}

impl Experiment {
    /// The run count these options give.
    fn run_count(&self, options: &ExperimentOptions) -> usize {
        options.runs.unwrap_or(if options.quick {
            self.quick_runs
        } else {
            self.runs
        })
    }

    /// How many progress ticks a run with these options makes.
    pub fn ticks(&self, options: &ExperimentOptions) -> u64 {
        (self.ticks)(self.run_count(options) as u64)
    }

    /// Runs the experiment; `progress(n)` is called as runs finish, `n` ticks at a time.
    pub fn run(
        &self,
        options: &ExperimentOptions,
        progress: &(dyn Fn(u64) + Sync),
    ) -> Result<Written> {
        let setup = Setup {
            runs: self.run_count(options),
            queries: options.queries.unwrap_or(15),
            options,
            progress,
        };
        std::fs::create_dir_all(&options.out)
            .map_err(|e| Error::io(&options.out, "cannot create", e))?;
        let mut out = Output::new(&options.out);
        let _ = write!(
            out.summary,
            "# {}\n\n{}\n\nCommand: `mixrank experiment {} --runs {} --queries {} --seed {}{}`\n\n",
            self.name,
            self.about,
            self.name,
            setup.runs,
            setup.queries,
            options.seed,
            if options.quick { " --quick" } else { "" }
        );
        let mut json = Map::new();
        (self.body)(&setup, &mut out, &mut json)?;
        let results_path = options.out.join("results.json");
        let bytes = serde_json::to_vec(&Value::Object(json)).map_err(Error::encode("results"))?;
        write_atomic(&results_path, &bytes)?;
        out.files.insert(0, results_path);
        let summary_path = options.out.join("summary.md");
        write_atomic(&summary_path, out.summary.as_bytes())?;
        out.files.insert(1, summary_path);
        Ok(Written {
            files: out.files,
            summary: out.summary,
        })
    }
}

/// What every experiment's body shares: the run and query counts, the options, the progress.
struct Setup<'a> {
    runs: usize,
    queries: usize,
    options: &'a ExperimentOptions,
    progress: &'a (dyn Fn(u64) + Sync),
}

impl Setup<'_> {
    /// Loads a bundled set and the simulation of `arms` on it.
    fn base(
        &self,
        set: &str,
        arms: Vec<Arm>,
        true_modes: usize,
        eval_queries: usize,
    ) -> Result<(Arc<Dataset>, Arc<Features>, SimConfig)> {
        let set = dataset::load(set)?;
        let features = Arc::new(set.features(&set.standardizer()));
        let config = SimConfig {
            dataset: set.name.clone(),
            arms,
            runs: self.runs,
            queries: self.queries,
            true_modes,
            eval_queries,
            seed: self.options.seed,
            query_size: EngineConfig::default().query_size,
            truth_prior: EngineConfig::default().prior,
        };
        Ok((Arc::new(set), features, config))
    }

    /// Runs a simulation, one progress tick per finished (run, arm).
    fn simulate(&self, features: Arc<Features>, config: &SimConfig) -> Result<SimResults> {
        simulate(features, config, &|| (self.progress)(1))
    }
}

fn unimodal_vs_bimodal(x: &Setup, out: &mut Output, json: &mut Map<String, Value>) -> Result<()> {
    let arms = vec![
        Arm {
            name: "bimodal".into(),
            method: Method::Random,
            engine: EngineConfig::with_modes(2),
        },
        Arm {
            name: "unimodal".into(),
            method: Method::Random,
            engine: EngineConfig::with_modes(1),
        },
    ];
    let (_, features, config) = x.base("lunar_lander", arms, 2, 20)?;
    let results = x.simulate(features, &config)?;
    out.curves_table(&results, false);
    out.quantile_figure(
        &results,
        "mse.png",
        "Unimodal vs bimodal learner (random queries, lunar_lander)",
    )?;
    json.insert("lunar_lander".into(), results.to_json());
    Ok(())
}

fn querying(x: &Setup, out: &mut Output, json: &mut Map<String, Value>) -> Result<()> {
    for set in ["lunar_lander", "fetch"] {
        let (_, features, config) = x.base(set, three_methods(2), 2, 20)?;
        let results = x.simulate(features, &config)?;
        let _ = writeln!(out.summary, "## {set}\n");
        out.curves_table(&results, true);
        out.mean_figures(&results, set)?;
        json.insert(set.into(), results.to_json());
    }
    Ok(())
}

fn synthetic_m5(x: &Setup, out: &mut Output, json: &mut Map<String, Value>) -> Result<()> {
    let (_, features, config) = x.base("synthetic", three_methods(5), 5, 20)?;
    let results = x.simulate(features, &config)?;
    out.curves_table(&results, true);
    out.mean_figures(&results, "synthetic_m5")?;
    json.insert("synthetic".into(), results.to_json());
    Ok(())
}

fn misspecified_m(x: &Setup, out: &mut Output, json: &mut Map<String, Value>) -> Result<()> {
    // The reference arm is the correctly specified one (listed first).
    let arms = [5, 1, 3, 7]
        .into_iter()
        .map(|m| Arm {
            name: format!("ig_m{m}"),
            method: Method::InfoGain,
            engine: EngineConfig::with_modes(m),
        })
        .collect();
    let (_, features, config) = x.base("synthetic", arms, 5, 20)?;
    let results = x.simulate(features, &config)?;
    out.curves_table(&results, true);
    out.metric_figure(
        &results,
        Metric::Ll,
        "ll.png",
        "Misspecified M (truth M = 5, synthetic)",
        "log-likelihood",
    )?;
    json.insert("synthetic".into(), results.to_json());
    Ok(())
}

fn policy_reward(x: &Setup, out: &mut Output, json: &mut Map<String, Value>) -> Result<()> {
    let arms = vec![
        Arm::method(Method::InfoGain, EngineConfig::with_modes(2)),
        Arm::method(Method::Random, EngineConfig::with_modes(2)),
    ];
    let (set, features, config) = x.base("lunar_lander", arms, 2, 20)?;
    let results = x.simulate(features, &config)?;
    let pr_config = if x.options.quick {
        PolicyRewardConfig::quick()
    } else {
        PolicyRewardConfig::default()
    };
    let pr = policy_reward::evaluate(&set, &results, &pr_config, &|| (x.progress)(1))?;
    out.summary.push_str(&pr.summary());
    let at: Vec<f64> = pr.config.checkpoints.iter().map(|&c| c as f64).collect();
    out.figure_at(
        pr.figure_series(),
        &at,
        "policy_reward.png",
        "Learned policy reward (lunar_lander, mean ± s.e.)",
        "true reward of the learned policy",
    )?;
    json.insert("lunar_lander".into(), results.to_json());
    json.insert(
        "policy_reward".into(),
        serde_json::to_value(&pr).map_err(Error::encode("the policy-reward results"))?,
    );
    Ok(())
}

fn unimodal_baseline(x: &Setup, out: &mut Output, json: &mut Map<String, Value>) -> Result<()> {
    let mut table = String::from("| set | source | baseline LL | mixture MAP LL | p (paired t) |\n| --- | --- | --- | --- | --- |\n");
    for set in ["lunar_lander", "fetch"] {
        let arms = vec![Arm::method(Method::Random, EngineConfig::with_modes(2))];
        let (_, features, config) = x.base(set, arms, 2, 10)?;
        let results = x.simulate(features.clone(), &config)?;
        let (baseline, mixture) = simulated_baseline(&features, &config, &results)?;
        let p = paired_t_test(&mixture, &baseline).map_or(f64::NAN, |t| t.p);
        let _ = writeln!(
            table,
            "| {set} | simulated experts ({} runs) | {:.3} ± {:.3} | {:.3} ± {:.3} | {} |",
            x.runs,
            mean(&baseline),
            std_err(&baseline),
            mean(&mixture),
            std_err(&mixture),
            format_p(p)
        );
        json.insert(
            set.into(),
            json!({"baseline_ll": baseline, "mixture_ll": mixture, "p": p}),
        );
    }
    if !x.options.sessions.is_empty() {
        let scored = study_sessions_baseline(&x.options.sessions, x.options.seed)?;
        let mut sets: Vec<&str> = scored.iter().map(|s| s.0.as_str()).collect();
        sets.dedup();
        for set in sets {
            let rows: Vec<&(String, f64, f64)> = scored.iter().filter(|s| s.0 == set).collect();
            let baseline: Vec<f64> = rows.iter().map(|r| r.1).collect();
            let mixture: Vec<f64> = rows.iter().map(|r| r.2).collect();
            let p = paired_t_test(&mixture, &baseline)
                .map_or("n/a (needs 2 sessions)".to_string(), |t| format_p(t.p));
            let _ = writeln!(
                table,
                "| {set} | study sessions ({}) | {:.3} ± {:.3} | {:.3} ± {:.3} | {p} |",
                rows.len(),
                mean(&baseline),
                std_err(&baseline),
                mean(&mixture),
                std_err(&mixture)
            );
        }
        json.insert(
            "sessions".into(),
            json!(scored
                .iter()
                .map(|(set, b, m)| json!({"set": set, "baseline_ll": b, "mixture_ll": m}))
                .collect::<Vec<_>>()),
        );
    }
    out.summary.push_str("Log-likelihood of the evaluation rankings under a point estimate: the baseline ω = Σ_t φ(top choice of query t) / ‖·‖ (one mode, α = 1) against the bimodal MAP, both from the same 15 random queries; 10 random evaluation queries per run (App. K). Mean ± s.e. over runs.\n\n");
    out.summary.push_str(&table);
    Ok(())
}

fn three_methods(modes: usize) -> Vec<Arm> {
    [Method::InfoGain, Method::Random, Method::Volume]
        .into_iter()
        .map(|m| Arm::method(m, EngineConfig::with_modes(modes)))
        .collect()
}

/// App. K on one simulation of random queries: per run, the log-likelihood of the evaluation
/// answers under the baseline point estimate and under the mixture MAP.
fn simulated_baseline(
    features: &Features,
    config: &SimConfig,
    results: &SimResults,
) -> Result<(Vec<f64>, Vec<f64>)> {
    let arm = &config.arms[0];
    let curves = &results.methods[&arm.name];
    let mut baseline = Vec::new();
    let mut mixture = Vec::new();
    for run in 0..config.runs {
        let (_, eval, _) = run_truth(features, config, run as u64)?;
        let estimate = top_choice_estimate(features, &curves.answers[run]);
        baseline.push(ln_likelihood_of_point(features, &eval, estimate));
        let map = curves.map[run]
            .last()
            .cloned()
            .flatten()
            .ok_or_else(|| Error::invariant(format!("run {run} has no MAP estimate")))?;
        mixture.push(ln_likelihood_of_point(features, &eval, map));
    }
    Ok((baseline, mixture))
}

/// App. K on annotation sessions of the study protocol (`mixrank annotate --study`): per session,
/// the mean log-likelihood of its evaluation rankings under the baseline and under the mixture MAP,
/// both learned from the session's random-query answers. Returns (set, baseline, mixture) rows.
fn study_sessions_baseline(paths: &[PathBuf], seed: u64) -> Result<Vec<(String, f64, f64)>> {
    use crate::engine::Engine;
    use crate::session::{load_dataset_for, Role, SessionStore};
    let mut rows = Vec::new();
    for path in paths {
        let file = SessionStore::read(path)?;
        let set = load_dataset_for(&file, None)?;
        file.check_against(path, &set)?;
        let features = Arc::new(set.features(&set.standardizer()));
        let answer = |items: &[String], ranking: &[String]| -> Result<Answer> {
            let index = |id: &String| {
                set.index_of(id)
                    .ok_or_else(|| Error::data(path, format!("unknown trajectory id `{id}`")))
            };
            Ok(Answer {
                query: items.iter().map(index).collect::<Result<_>>()?,
                ranking: ranking.iter().map(index).collect::<Result<_>>()?,
            })
        };
        let of_role = |role: Role| -> Result<Vec<Answer>> {
            file.queries
                .iter()
                .filter(|q| q.role == role && !q.ranking.is_empty())
                .map(|q| answer(&q.items, &q.ranking))
                .collect()
        };
        let train = of_role(Role::Random)?;
        let eval = of_role(Role::Eval)?;
        if train.is_empty() || eval.is_empty() {
            return Err(Error::data(
                path,
                "not a finished study session: it needs answered random and evaluation queries",
            ));
        }
        let eval = EvalSet::from_answers(&eval).map_err(|e| Error::data(path, e.to_string()))?;
        let mut engine = Engine::new(features.clone(), file.config.engine.clone())?;
        for a in &train {
            engine.add_answer(a.clone())?;
        }
        engine.update_posterior(&mut crate::rng::seeded(seed));
        let (map, _) = engine
            .map()
            .ok_or_else(|| Error::invariant(format!("{}: no posterior", path.display())))?;
        let estimate = top_choice_estimate(&features, &train);
        rows.push((
            set.name.clone(),
            ln_likelihood_of_point(&features, &eval, estimate),
            ln_likelihood_of_point(&features, &eval, map),
        ));
    }
    rows.sort_by(|a, b| a.0.cmp(&b.0));
    Ok(rows)
}
