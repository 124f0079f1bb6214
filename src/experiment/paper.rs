//! The paper's experiments, each from one call (Sec. 5, App. J, K): settings, runs, and what
//! they write — `results.json`, `summary.md` and PNG figures.
//!
//! [`EXPERIMENTS`] is the one list: each entry carries its own steps and its progress count, so
//! an experiment cannot be listed without being runnable. Each runs in two steps: `compute`
//! (everything done run by run, which a shard does for its runs only) and `report` (figures,
//! summary and results from every run), so the parts of a sweep spread over machines merge
//! into exactly what one machine writes.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use serde::{Deserialize, Serialize};
use serde_json::{json, Map, Value};

use super::baseline::{ln_likelihood_of_point, top_choice_estimate};
use super::metrics::EvalSet;
use super::output::Output;
use super::policy_reward::{self, PolicyRewardConfig, PolicyRewards};
use super::shard::Shard;
use super::simulate::{run_truth, simulate_shard, Arm, Metric, SimConfig, SimResults};
use super::stats::{format_p, mean, paired_t_test, std_err};
use crate::dataset::{self, Dataset};
use crate::engine::EngineConfig;
use crate::fsutil::write_atomic;
use crate::model::{Answer, Features};
use crate::query::Method;
use crate::{Error, Result};

/// What the caller chooses.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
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
    /// Study sessions for `unimodal-baseline` (absolute paths: a merge may run elsewhere).
    pub sessions: Vec<PathBuf>,
    /// SHA-256 of each session's bytes when the experiment ran ([`session_file_hash`]), so a
    /// session edited before a merge is refused instead of silently scored as it is now.
    #[serde(default)]
    pub session_hashes: Vec<String>,
}

/// SHA-256 (hex) of a session file's bytes.
pub fn session_file_hash(path: &Path) -> Result<String> {
    use sha2::{Digest, Sha256};
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, "cannot read session", e))?;
    Ok(Sha256::digest(&bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect())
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
    /// Progress ticks of `runs` runs of `queries` queries (runs × arms, plus policy searches).
    ticks: fn(u64, usize) -> u64,
    /// Everything that is computed run by run: the simulations, and for `policy-reward` the
    /// policy searches. With a shard, only its runs.
    compute: fn(&Setup) -> Result<Computed>,
    /// Writes figures and summary text into the output, results into the JSON map, from every
    /// run's computation.
    report: fn(&Setup, &Computed, &mut Output, &mut Map<String, Value>) -> Result<()>,
}

/// What an experiment computed run by run, in the order it ran the simulations.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Computed {
    /// Each simulation under the name its results are stored by (usually the set).
    pub simulations: Vec<(String, SimResults)>,
    /// The policy searches of `policy-reward`.
    pub policy_reward: Option<PolicyRewards>,
}

/// Every experiment, in the paper's order.
pub const EXPERIMENTS: [Experiment; 6] = [
    Experiment {
        name: "unimodal-vs-bimodal",
        about: "Fig. 3: random querying, M = 2 truth, learner M = 1 vs M = 2; MSE mean and median with quartiles (lunar_lander)",
        runs: 100,
        quick_runs: 8,
        ticks: |runs, _| 2 * runs,
        compute: unimodal_vs_bimodal,
        report: unimodal_vs_bimodal_report,
    },
    Experiment {
        name: "querying",
        about: "Fig. 4: IG vs random vs volume removal, M = 2, K = 6; MSE and log-likelihood on lunar_lander and fetch",
        runs: 75,
        quick_runs: 6,
        ticks: |runs, _| 6 * runs,
        compute: querying,
        report: querying_report,
    },
    Experiment {
        name: "synthetic-m5",
        about: "Fig. 9 (App. J.1): the synthetic set with M = 5, K = 6; IG vs random vs volume removal",
        runs: 250,
        quick_runs: 6,
        ticks: |runs, _| 3 * runs,
        compute: synthetic_m5,
        report: synthetic_m5_report,
    },
    Experiment {
        name: "misspecified-m",
        about: "Fig. 10 (App. J.2): truth M = 5, IG learners with M = 1, 3, 5, 7; log-likelihood (synthetic)",
        runs: 100,
        quick_runs: 5,
        ticks: |runs, _| 4 * runs,
        compute: misspecified_m,
        report: misspecified_m_report,
    },
    Experiment {
        name: "policy-reward",
        about: "Fig. 5: policies found for each mode's MAP reward, scored under the matched true reward; IG vs random (lunar_lander)",
        runs: 75,
        quick_runs: 3,
        ticks: |runs, queries| 2 * runs + policy_reward::ticks(runs as usize, queries),
        compute: policy_reward,
        report: policy_reward_report,
    },
    Experiment {
        name: "unimodal-baseline",
        about: "App. K / Table 1: normalised sum of top-choice features vs the mixture MAP, log-likelihood on evaluation queries",
        runs: 75,
        quick_runs: 8,
        ticks: |runs, _| 2 * runs,
        compute: unimodal_baseline,
        report: unimodal_baseline_report,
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

/// One shard's part of an experiment, as `experiment NAME --shard I/N` writes it
/// ([`PART_FILE`]) and `merge` reads it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ExperimentPart {
    /// The experiment's name.
    pub experiment: String,
    /// The options it ran with (the output folder aside, the same for every part).
    pub options: ExperimentOptions,
    /// Which share of the runs.
    pub shard: Shard,
    /// What its runs computed.
    pub computed: Computed,
}

/// The file name of shard `shard`'s part in the output folder.
pub fn part_file(shard: Shard) -> String {
    format!("part-{}-of-{}.json", shard.index, shard.count)
}

/// The part files' name pattern, for messages.
pub const PART_FILE: &str = "part-I-of-N.json";

impl Experiment {
    /// The run count these options give.
    fn run_count(&self, options: &ExperimentOptions) -> usize {
        options.runs.unwrap_or(if options.quick {
            self.quick_runs
        } else {
            self.runs
        })
    }

    /// How many progress ticks a run with these options makes (of one shard's runs with one).
    pub fn ticks(&self, options: &ExperimentOptions, shard: Option<Shard>) -> u64 {
        let runs = self.run_count(options);
        let runs = shard.map_or(runs, |s| s.runs(runs).len());
        (self.ticks)(runs as u64, options.queries.unwrap_or(15))
    }

    fn setup<'a>(
        &self,
        options: &'a ExperimentOptions,
        shard: Option<Shard>,
        progress: &'a (dyn Fn(u64) + Sync),
    ) -> Setup<'a> {
        Setup {
            runs: self.run_count(options),
            queries: options.queries.unwrap_or(15),
            options,
            shard,
            progress,
        }
    }

    /// Runs the experiment; `progress(n)` is called as runs finish, `n` ticks at a time.
    pub fn run(
        &self,
        options: &ExperimentOptions,
        progress: &(dyn Fn(u64) + Sync),
    ) -> Result<Written> {
        let setup = self.setup(options, None, progress);
        create_folder(&options.out)?;
        let computed = (self.compute)(&setup)?;
        self.write(&setup, &computed)
    }

    /// Runs one shard's runs only and writes its part ([`part_file`]) into the output folder,
    /// for `merge` to join with the other parts.
    pub fn run_shard(
        &self,
        options: &ExperimentOptions,
        shard: Shard,
        progress: &(dyn Fn(u64) + Sync),
    ) -> Result<PathBuf> {
        let setup = self.setup(options, Some(shard), progress);
        create_folder(&options.out)?;
        let part = ExperimentPart {
            experiment: self.name.to_string(),
            options: options.clone(),
            shard,
            computed: (self.compute)(&setup)?,
        };
        let path = options.out.join(part_file(shard));
        let bytes = serde_json::to_vec(&part).map_err(Error::encode("the experiment part"))?;
        write_atomic(&path, &bytes)?;
        Ok(path)
    }

    /// Joins the parts of every shard (each with its file) and writes into `out` what one
    /// machine running all the runs would have written there, byte for byte.
    pub fn merge(parts: Vec<(PathBuf, ExperimentPart)>, out: &Path) -> Result<Written> {
        let Some((first_path, first)) = parts.first().cloned() else {
            return Err(Error::param("parts", "name at least one part to merge"));
        };
        let experiment =
            find(&first.experiment).map_err(|e| Error::data(&first_path, e.to_string()))?;
        let same = |a: &ExperimentOptions, b: &ExperimentOptions| {
            ExperimentOptions {
                out: PathBuf::new(),
                ..a.clone()
            } == ExperimentOptions {
                out: PathBuf::new(),
                ..b.clone()
            }
        };
        for (path, part) in &parts {
            if part.experiment != first.experiment || !same(&part.options, &first.options) {
                return Err(Error::data(
                    path,
                    format!(
                        "it is a part of `{}` with other options than {} (a part of `{}`): \
                         the parts of one run share every flag but --shard and --out",
                        part.experiment,
                        first_path.display(),
                        first.experiment
                    ),
                ));
            }
            if part.computed.simulations.len() != first.computed.simulations.len() {
                return Err(Error::data(path, "it holds another number of simulations"));
            }
        }
        let mut simulations = Vec::new();
        for (s, (name, _)) in first.computed.simulations.iter().enumerate() {
            let sims = parts
                .iter()
                .map(|(path, part)| (path.clone(), part.computed.simulations[s].1.clone()))
                .collect();
            simulations.push((name.clone(), SimResults::merge(sims)?));
        }
        let policy_reward = match (&first.computed.policy_reward, simulations.first()) {
            (Some(_), Some((_, sim))) => {
                let pieces: Vec<PolicyRewards> = parts
                    .iter()
                    .filter_map(|(_, p)| p.computed.policy_reward.clone())
                    .collect();
                Some(PolicyRewards::merge(&pieces, sim)?)
            }
            _ => None,
        };
        let options = ExperimentOptions {
            out: out.to_path_buf(),
            ..first.options
        };
        let setup = experiment.setup(&options, None, &|_| {});
        create_folder(out)?;
        experiment.write(
            &setup,
            &Computed {
                simulations,
                policy_reward,
            },
        )
    }

    /// Writes `results.json`, `summary.md` and the figures from every run's computation.
    fn write(&self, setup: &Setup, computed: &Computed) -> Result<Written> {
        let options = setup.options;
        let mut out = Output::new(&options.out);
        let _ = write!(
            out.summary,
            "# {}\n\n{}\n\nCommand: `mixrank experiment {} --runs {} --queries {} --seed {}{}{}`\n\n",
            self.name,
            self.about,
            self.name,
            setup.runs,
            setup.queries,
            options.seed,
            if options.quick { " --quick" } else { "" },
            if options.sessions.is_empty() {
                String::new()
            } else {
                let names: Vec<String> = options
                    .sessions
                    .iter()
                    .map(|p| crate::text::shell_word(&p.to_string_lossy()))
                    .collect();
                format!(" --sessions {}", names.join(" "))
            }
        );
        let mut json = Map::new();
        (self.report)(setup, computed, &mut out, &mut json)?;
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

fn create_folder(dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, "cannot create", e))
}

/// What every experiment's steps share: the run and query counts, the options, the shard, the
/// progress.
struct Setup<'a> {
    runs: usize,
    queries: usize,
    options: &'a ExperimentOptions,
    shard: Option<Shard>,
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
        let set = dataset::load_bundled(set)?;
        let features = Arc::new(set.features(&set.standardizer()));
        let config = SimConfig {
            dataset: set.name.clone(),
            dataset_hash: set.content_hash(),
            arms,
            runs: self.runs,
            queries: self.queries,
            true_modes,
            eval_queries,
            seed: self.options.seed,
            query_size: EngineConfig::default().query_size,
            truth_prior: EngineConfig::default().prior,
            top_k: None,
            stop_below: None,
            tie_below: None,
        };
        Ok((Arc::new(set), features, config))
    }

    /// Runs a simulation (this shard's runs), one progress tick per finished (run, arm).
    fn simulate(&self, features: Arc<Features>, config: &SimConfig) -> Result<SimResults> {
        simulate_shard(features, config, self.shard, &|| (self.progress)(1))
    }
}

impl Computed {
    fn one(name: &str, results: SimResults) -> Self {
        Computed {
            simulations: vec![(name.to_string(), results)],
            policy_reward: None,
        }
    }

    /// The simulation stored as `name`.
    fn get(&self, name: &str) -> Result<&SimResults> {
        self.simulations
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, r)| r)
            .ok_or_else(|| Error::invariant(format!("no simulation named `{name}`")))
    }
}

fn unimodal_vs_bimodal(x: &Setup) -> Result<Computed> {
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
    Ok(Computed::one(
        "lunar_lander",
        x.simulate(features, &config)?,
    ))
}

fn unimodal_vs_bimodal_report(
    _: &Setup,
    c: &Computed,
    out: &mut Output,
    json: &mut Map<String, Value>,
) -> Result<()> {
    let results = c.get("lunar_lander")?;
    out.curves_table(results, false);
    out.quantile_figure(
        results,
        "mse.png",
        "Unimodal vs bimodal learner (random queries, lunar_lander)",
    )?;
    json.insert("lunar_lander".into(), results.to_json());
    Ok(())
}

fn querying(x: &Setup) -> Result<Computed> {
    let mut simulations = Vec::new();
    for set in ["lunar_lander", "fetch"] {
        let (_, features, config) = x.base(set, three_methods(2), 2, 20)?;
        simulations.push((set.to_string(), x.simulate(features, &config)?));
    }
    Ok(Computed {
        simulations,
        policy_reward: None,
    })
}

fn querying_report(
    _: &Setup,
    c: &Computed,
    out: &mut Output,
    json: &mut Map<String, Value>,
) -> Result<()> {
    for (set, results) in &c.simulations {
        let _ = writeln!(out.summary, "## {set}\n");
        out.curves_table(results, true);
        out.mean_figures(results, set)?;
        json.insert(set.clone(), results.to_json());
    }
    Ok(())
}

fn synthetic_m5(x: &Setup) -> Result<Computed> {
    let (_, features, config) = x.base("synthetic", three_methods(5), 5, 20)?;
    Ok(Computed::one("synthetic", x.simulate(features, &config)?))
}

fn synthetic_m5_report(
    _: &Setup,
    c: &Computed,
    out: &mut Output,
    json: &mut Map<String, Value>,
) -> Result<()> {
    let results = c.get("synthetic")?;
    out.curves_table(results, true);
    out.mean_figures(results, "synthetic_m5")?;
    json.insert("synthetic".into(), results.to_json());
    Ok(())
}

fn misspecified_m(x: &Setup) -> Result<Computed> {
    // The reference arm is the correctly specified one (listed first).
    let arms = [5, 1, 3, 7]
        .into_iter()
        .map(|m| Arm {
            // Named as `simulate --modes` names its fixed-M learners.
            name: format!("ig-m{m}"),
            method: Method::InfoGain,
            engine: EngineConfig::with_modes(m),
        })
        .collect();
    let (_, features, config) = x.base("synthetic", arms, 5, 20)?;
    Ok(Computed::one("synthetic", x.simulate(features, &config)?))
}

fn misspecified_m_report(
    _: &Setup,
    c: &Computed,
    out: &mut Output,
    json: &mut Map<String, Value>,
) -> Result<()> {
    let results = c.get("synthetic")?;
    out.curves_table(results, true);
    out.metric_figure(
        results,
        Metric::Ll,
        "ll.png",
        "Misspecified M (truth M = 5, synthetic)",
        "log-likelihood",
    )?;
    json.insert("synthetic".into(), results.to_json());
    Ok(())
}

fn policy_reward(x: &Setup) -> Result<Computed> {
    let arms = vec![
        Arm::method(Method::InfoGain, EngineConfig::with_modes(2)),
        Arm::method(Method::Random, EngineConfig::with_modes(2)),
    ];
    let (set, features, config) = x.base("lunar_lander", arms, 2, 20)?;
    let results = x.simulate(features, &config)?;
    let mut pr_config = if x.options.quick {
        PolicyRewardConfig::quick()
    } else {
        PolicyRewardConfig::default()
    };
    pr_config.checkpoints =
        policy_reward::checkpoints_within(&pr_config.checkpoints, config.queries);
    let pr = policy_reward::evaluate(&set, &results, &pr_config, &|| (x.progress)(1))?;
    Ok(Computed {
        simulations: vec![("lunar_lander".into(), results)],
        policy_reward: Some(pr),
    })
}

fn policy_reward_report(
    _: &Setup,
    c: &Computed,
    out: &mut Output,
    json: &mut Map<String, Value>,
) -> Result<()> {
    let results = c.get("lunar_lander")?;
    let pr = c
        .policy_reward
        .as_ref()
        .ok_or_else(|| Error::invariant("policy-reward computed no policy rewards"))?;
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
        serde_json::to_value(pr).map_err(Error::encode("the policy-reward results"))?,
    );
    Ok(())
}

fn unimodal_baseline(x: &Setup) -> Result<Computed> {
    let mut simulations = Vec::new();
    for set in ["lunar_lander", "fetch"] {
        let arms = vec![Arm::method(Method::Random, EngineConfig::with_modes(2))];
        let (_, features, config) = x.base(set, arms, 2, 10)?;
        simulations.push((set.to_string(), x.simulate(features, &config)?));
    }
    Ok(Computed {
        simulations,
        policy_reward: None,
    })
}

fn unimodal_baseline_report(
    x: &Setup,
    c: &Computed,
    out: &mut Output,
    json: &mut Map<String, Value>,
) -> Result<()> {
    let mut table = String::from("| set | source | baseline LL | mixture MAP LL | p (paired t) |\n| --- | --- | --- | --- | --- |\n");
    for (set, results) in &c.simulations {
        let loaded = dataset::load_bundled(set)?;
        let features = loaded.features(&loaded.standardizer());
        let (baseline, mixture) = simulated_baseline(&features, results)?;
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
            set.clone(),
            json!({"baseline_ll": baseline, "mixture_ll": mixture, "p": p}),
        );
    }
    if !x.options.sessions.is_empty() {
        let scored = study_sessions_baseline(
            &x.options.sessions,
            &x.options.session_hashes,
            x.options.seed,
        )?;
        let mut sets: Vec<&str> = scored.iter().map(|s| s.0.as_str()).collect();
        sets.dedup();
        for set in sets {
            let rows: Vec<&(String, f64, f64)> = scored.iter().filter(|s| s.0 == set).collect();
            let baseline: Vec<f64> = rows.iter().map(|r| r.1).collect();
            let mixture: Vec<f64> = rows.iter().map(|r| r.2).collect();
            let p = paired_t_test(&mixture, &baseline)
                .map_or("n/a (needs 2 sessions)".to_string(), |t| format_p(t.p));
            // One session has no spread to estimate.
            let se = |xs: &[f64]| {
                if xs.len() < 2 {
                    "n/a".to_string()
                } else {
                    format!("{:.3}", std_err(xs))
                }
            };
            let _ = writeln!(
                table,
                "| {set} | study sessions ({}) | {:.3} ± {} | {:.3} ± {} | {p} |",
                rows.len(),
                mean(&baseline),
                se(&baseline),
                mean(&mixture),
                se(&mixture)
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
    let queries = c
        .simulations
        .first()
        .map_or(15, |(_, results)| results.config.queries);
    let _ = write!(
        out.summary,
        "Log-likelihood of the evaluation rankings under a point estimate: the baseline ω = Σ_t φ(top choice of query t) / ‖·‖ (one mode, α = 1) against the bimodal MAP, both from the same {queries} random queries; 10 random evaluation queries per run (App. K). Mean ± s.e. over runs.\n\n"
    );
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
fn simulated_baseline(features: &Features, results: &SimResults) -> Result<(Vec<f64>, Vec<f64>)> {
    let config = &results.config;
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
fn study_sessions_baseline(
    paths: &[PathBuf],
    hashes: &[String],
    seed: u64,
) -> Result<Vec<(String, f64, f64)>> {
    use crate::engine::Engine;
    use crate::session::{load_dataset_for, Role, SessionStore};
    let mut rows = Vec::new();
    for (i, path) in paths.iter().enumerate() {
        if let Some(hash) = hashes.get(i) {
            if session_file_hash(path)? != *hash {
                return Err(Error::data(
                    path,
                    "the session changed since the experiment ran (its content hash differs); \
                     run the experiment (or every shard) again",
                ));
            }
        }
        let file = SessionStore::read(path)?;
        let set = load_dataset_for(path, &file, None)?;
        file.check_against(path, &set)?;
        let features = Arc::new(set.features(&set.standardizer()));
        let answer = |q: &crate::session::QueryRecord| -> Result<Answer> {
            q.answer_in(&set)
                .map_err(|e| Error::data(path, e.to_string()))
        };
        // Skipped queries teach nothing. The learners learn from ties as given; the evaluation
        // scores whole rankings of one order only (an answer with ties or a top-k one is not
        // a single ranking to score).
        let of_role = |role: Role| -> Result<Vec<Answer>> {
            file.queries
                .iter()
                .filter(|q| q.role == role && !q.ranking.is_empty())
                .filter(|q| {
                    role != Role::Eval || (q.ranking.len() == q.items.len() && q.ties.is_empty())
                })
                .map(answer)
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
