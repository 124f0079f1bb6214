//! The paper's experiments, each from one call (Sec. 5, App. J, K): settings, runs, and what
//! they write — `results.json`, `summary.md` and PNG figures.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use serde_json::{json, Value};

use super::plot::{line_chart_at, Series};
use super::policy_reward::{self, PolicyRewardConfig};
use super::simulate::{run_truth, simulate, Arm, Metric, SimConfig, SimResults};
use super::stats::{format_p, mean, paired_t_test, quantile, std_err};
use crate::dataset::{self, Dataset};
use crate::engine::EngineConfig;
use crate::fsutil::write_atomic;
use crate::model::{Features, Params};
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
}

/// Every experiment, in the paper's order.
pub const EXPERIMENTS: [Experiment; 6] = [
    Experiment {
        name: "unimodal-vs-bimodal",
        about: "Fig. 3: random querying, M = 2 truth, learner M = 1 vs M = 2; MSE mean and median with quartiles (lunar_lander)",
        runs: 100,
        quick_runs: 8,
    },
    Experiment {
        name: "querying",
        about: "Fig. 4: IG vs random vs volume removal, M = 2, K = 6; MSE and log-likelihood on lunar_lander and fetch",
        runs: 75,
        quick_runs: 6,
    },
    Experiment {
        name: "synthetic-m5",
        about: "Fig. 9 (App. J.1): the synthetic set with M = 5, K = 6; IG vs random vs volume removal",
        runs: 250,
        quick_runs: 6,
    },
    Experiment {
        name: "misspecified-m",
        about: "Fig. 10 (App. J.2): truth M = 5, IG learners with M = 1, 3, 5, 7; log-likelihood (synthetic)",
        runs: 100,
        quick_runs: 5,
    },
    Experiment {
        name: "policy-reward",
        about: "Fig. 5: policies found for each mode's MAP reward, scored under the matched true reward; IG vs random (lunar_lander)",
        runs: 75,
        quick_runs: 3,
    },
    Experiment {
        name: "unimodal-baseline",
        about: "App. K / Table 1: normalised sum of top-choice features vs the mixture MAP, log-likelihood on evaluation queries",
        runs: 75,
        quick_runs: 8,
    },
];

/// Finds an experiment by name.
pub fn find(name: &str) -> Result<&'static Experiment> {
    EXPERIMENTS.iter().find(|e| e.name == name).ok_or_else(|| {
        Error::param(
            "experiment",
            format!(
                "unknown experiment `{name}` (expected one of {}, or all)",
                EXPERIMENTS.map(|e| e.name).join(", ")
            ),
        )
    })
}

/// What a finished experiment wrote.
pub struct Written {
    /// The files, in writing order.
    pub files: Vec<PathBuf>,
    /// The text of `summary.md`.
    pub summary: String,
}

/// Runs one experiment; `progress(done, total)` is called as runs finish.
pub fn run(
    experiment: &Experiment,
    options: &ExperimentOptions,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<Written> {
    let runs = options.runs.unwrap_or(if options.quick {
        experiment.quick_runs
    } else {
        experiment.runs
    });
    let queries = options.queries.unwrap_or(15);
    std::fs::create_dir_all(&options.out)
        .map_err(|e| Error::io(&options.out, "cannot create", e))?;
    let mut out = Output::new(&options.out);
    let header = format!(
        "# {}\n\n{}\n\nCommand: `mixrank experiment {} --runs {runs} --queries {queries} --seed {}{}`\n\n",
        experiment.name,
        experiment.about,
        experiment.name,
        options.seed,
        if options.quick { " --quick" } else { "" }
    );
    out.summary.push_str(&header);
    let base = |set: &str,
                arms: Vec<Arm>,
                true_modes: usize,
                eval_queries: usize|
     -> Result<(Arc<Dataset>, Arc<Features>, SimConfig)> {
        let set = dataset::load(set)?;
        let features = Arc::new(set.features(&set.standardizer()));
        let config = SimConfig {
            dataset: set.name.clone(),
            arms,
            runs,
            queries,
            true_modes,
            eval_queries,
            seed: options.seed,
            engine: EngineConfig::default(),
        };
        Ok((Arc::new(set), features, config))
    };
    let tick = |_: ()| progress(1);
    let sim =
        |features: Arc<Features>, config: &SimConfig| simulate(features, config, &|| tick(()));
    let mut json = serde_json::Map::new();
    match experiment.name {
        "unimodal-vs-bimodal" => {
            let (_, features, config) = base(
                "lunar_lander",
                vec![
                    Arm {
                        name: "bimodal".into(),
                        method: Method::Random,
                        modes: 2,
                    },
                    Arm {
                        name: "unimodal".into(),
                        method: Method::Random,
                        modes: 1,
                    },
                ],
                2,
                20,
            )?;
            let results = sim(features, &config)?;
            out.curves_table(&results, false);
            out.quantile_figure(
                &results,
                "mse.png",
                "Unimodal vs bimodal learner (random queries, lunar_lander)",
            )?;
            json.insert("lunar_lander".into(), results.to_json());
        }
        "querying" => {
            for set in ["lunar_lander", "fetch"] {
                let (_, features, config) = base(set, three_methods(2), 2, 20)?;
                let results = sim(features, &config)?;
                let _ = writeln!(out.summary, "## {set}\n");
                out.curves_table(&results, true);
                out.mean_figures(&results, set)?;
                json.insert(set.into(), results.to_json());
            }
        }
        "synthetic-m5" => {
            let (_, features, config) = base("synthetic", three_methods(5), 5, 20)?;
            let results = sim(features, &config)?;
            out.curves_table(&results, true);
            out.mean_figures(&results, "synthetic_m5")?;
            json.insert("synthetic".into(), results.to_json());
        }
        "misspecified-m" => {
            let arms = [5, 1, 3, 7]
                .into_iter()
                .map(|m| Arm {
                    name: format!("ig_m{m}"),
                    method: Method::InfoGain,
                    modes: m,
                })
                .collect();
            let (_, features, mut config) = base("synthetic", arms, 5, 20)?;
            // The reference arm is the correctly specified one (listed first).
            config.arms.sort_by_key(|a| a.modes != 5);
            let results = sim(features, &config)?;
            out.curves_table(&results, true);
            out.metric_figure(
                &results,
                Metric::Ll,
                "ll.png",
                "Misspecified M (truth M = 5, synthetic)",
                "log-likelihood",
            )?;
            json.insert("synthetic".into(), results.to_json());
        }
        "policy-reward" => {
            let (set, features, config) = base(
                "lunar_lander",
                vec![
                    Arm::method(Method::InfoGain, 2),
                    Arm::method(Method::Random, 2),
                ],
                2,
                20,
            )?;
            let results = sim(features, &config)?;
            let pr_config = if options.quick {
                PolicyRewardConfig::quick()
            } else {
                PolicyRewardConfig::default()
            };
            let pr = policy_reward::evaluate(&set, &results, &pr_config, &|| progress(1))?;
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
                serde_json::to_value(&pr).map_err(|e| Error::param("results", e.to_string()))?,
            );
        }
        "unimodal-baseline" => {
            let mut table = String::from("| set | source | baseline LL | mixture MAP LL | p (paired t) |\n| --- | --- | --- | --- | --- |\n");
            for set in ["lunar_lander", "fetch"] {
                let (_, features, config) = base(set, vec![Arm::method(Method::Random, 2)], 2, 10)?;
                let results = sim(features.clone(), &config)?;
                let (baseline, mixture) = unimodal_baseline(&features, &config, &results)?;
                let p = paired_t_test(&mixture, &baseline).map_or(f64::NAN, |t| t.p);
                let _ = writeln!(
                    table,
                    "| {set} | simulated experts ({runs} runs) | {:.3} ± {:.3} | {:.3} ± {:.3} | {} |",
                    mean(&baseline), std_err(&baseline), mean(&mixture), std_err(&mixture), format_p(p)
                );
                json.insert(
                    set.into(),
                    json!({"baseline_ll": baseline, "mixture_ll": mixture, "p": p}),
                );
            }
            if !options.sessions.is_empty() {
                let scored = study_sessions_baseline(&options.sessions, options.seed)?;
                let mut sets: Vec<&str> = scored.iter().map(|s| s.0.as_str()).collect();
                sets.dedup();
                for set in sets {
                    let rows: Vec<&(String, f64, f64)> =
                        scored.iter().filter(|s| s.0 == set).collect();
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
        }
        other => {
            return Err(Error::param(
                "experiment",
                format!("no runner for `{other}`"),
            ))
        }
    }
    let results_path = options.out.join("results.json");
    let bytes = serde_json::to_vec(&Value::Object(json))
        .map_err(|e| Error::param("results", e.to_string()))?;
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

/// How many progress ticks an experiment makes (runs × arms, plus policy searches).
pub fn ticks(experiment: &Experiment, options: &ExperimentOptions) -> u64 {
    let runs = options.runs.unwrap_or(if options.quick {
        experiment.quick_runs
    } else {
        experiment.runs
    }) as u64;
    match experiment.name {
        "unimodal-vs-bimodal" => 2 * runs,
        "querying" => 6 * runs,
        "synthetic-m5" => 3 * runs,
        "misspecified-m" => 4 * runs,
        "policy-reward" => 2 * runs + policy_reward::ticks(runs as usize),
        "unimodal-baseline" => 2 * runs,
        _ => runs,
    }
}

fn three_methods(modes: usize) -> Vec<Arm> {
    [Method::InfoGain, Method::Random, Method::Volume]
        .into_iter()
        .map(|m| Arm::method(m, modes))
        .collect()
}

/// The App. K comparison on one simulation of random queries: per run, the log-likelihood of the
/// evaluation answers under the baseline point estimate and under the mixture MAP.
fn unimodal_baseline(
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
        let mut sum = vec![0.0; features.d()];
        for answer in &curves.answers[run] {
            if let Some(&top) = answer.ranking.first() {
                for (s, x) in sum.iter_mut().zip(features.row(top)) {
                    *s += x;
                }
            }
        }
        let norm = sum.iter().map(|x| x * x).sum::<f64>().sqrt();
        let omega = if norm > 0.0 {
            sum.iter().map(|x| x / norm).collect()
        } else {
            sum
        };
        let point = |p: Params| crate::inference::Posterior {
            samples: vec![p],
            ln_posterior: vec![0.0],
            acceptance: 1.0,
        };
        baseline.push(eval.log_likelihood(
            features,
            &point(Params {
                alpha: vec![1.0],
                omega,
                d: features.d(),
            }),
        ));
        let map = curves.map[run]
            .last()
            .cloned()
            .flatten()
            .ok_or_else(|| Error::param("results", "a run has no MAP estimate"))?;
        mixture.push(eval.log_likelihood(features, &point(map)));
    }
    Ok((baseline, mixture))
}

/// App. K on annotation sessions of the study protocol (`mixrank annotate --study`): per session,
/// the mean log-likelihood of its evaluation rankings under the baseline and under the mixture MAP,
/// both learned from the session's random-query answers. Returns (set, baseline, mixture) rows.
fn study_sessions_baseline(paths: &[PathBuf], seed: u64) -> Result<Vec<(String, f64, f64)>> {
    use crate::engine::Engine;
    use crate::model::{ln_mixture, Answer};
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
        let mut engine = Engine::new(features.clone(), file.config.engine.clone())?;
        for a in &train {
            engine.add_answer(a.clone())?;
        }
        engine.update_posterior(&mut crate::rng::seeded(seed));
        let (map, _) = engine
            .map()
            .ok_or_else(|| Error::data(path, "no posterior"))?;
        let mut sum = vec![0.0; features.d()];
        for a in &train {
            if let Some(&top) = a.ranking.first() {
                for (s, x) in sum.iter_mut().zip(features.row(top)) {
                    *s += x;
                }
            }
        }
        let norm = sum
            .iter()
            .map(|x| x * x)
            .sum::<f64>()
            .sqrt()
            .max(f64::MIN_POSITIVE);
        let baseline = Params {
            alpha: vec![1.0],
            omega: sum.iter().map(|x| x / norm).collect(),
            d: features.d(),
        };
        let ll = |p: &Params| {
            mean(
                &eval
                    .iter()
                    .map(|a| ln_mixture(p, &features, a))
                    .collect::<Vec<_>>(),
            )
        };
        rows.push((set.name.clone(), ll(&baseline), ll(&map)));
    }
    rows.sort_by(|a, b| a.0.cmp(&b.0));
    Ok(rows)
}

/// Collects the summary text and the files written.
struct Output {
    dir: PathBuf,
    summary: String,
    files: Vec<PathBuf>,
}

impl Output {
    fn new(dir: &Path) -> Self {
        Output {
            dir: dir.to_path_buf(),
            summary: String::new(),
            files: Vec::new(),
        }
    }

    fn figure(
        &mut self,
        series: Vec<Series>,
        file: &str,
        title: &str,
        y_label: &str,
    ) -> Result<()> {
        let n = series.iter().map(|s| s.center.len()).max().unwrap_or(1);
        let at: Vec<f64> = (1..n + 1).map(|x| x as f64).collect();
        self.figure_at(series, &at, file, title, y_label)
    }

    /// A figure whose points sit at the query counts `at`.
    fn figure_at(
        &mut self,
        series: Vec<Series>,
        at: &[f64],
        file: &str,
        title: &str,
        y_label: &str,
    ) -> Result<()> {
        let path = self.dir.join(file);
        line_chart_at(&path, title, "number of queries", y_label, at, &series)?;
        let _ = writeln!(self.summary, "\n![{title}]({file})\n");
        self.files.push(path);
        Ok(())
    }

    /// Mean ± s.e. curves of one metric, one series per arm.
    fn metric_figure(
        &mut self,
        results: &SimResults,
        metric: Metric,
        file: &str,
        title: &str,
        y_label: &str,
    ) -> Result<()> {
        let series = results
            .config
            .arms
            .iter()
            .enumerate()
            .map(|(i, arm)| {
                let c = &results.methods[&arm.name];
                let cols: Vec<Vec<f64>> = (0..results.config.queries)
                    .map(|t| c.column(metric, t))
                    .collect();
                let m: Vec<f64> = cols.iter().map(|v| mean(v)).collect();
                let se: Vec<f64> = cols.iter().map(|v| std_err(v)).collect();
                Series {
                    label: arm.name.clone(),
                    lower: m.iter().zip(&se).map(|(a, b)| a - b).collect(),
                    upper: m.iter().zip(&se).map(|(a, b)| a + b).collect(),
                    center: m,
                    dashed: false,
                    color: i,
                }
            })
            .collect();
        self.figure(series, file, title, y_label)
    }

    fn mean_figures(&mut self, results: &SimResults, prefix: &str) -> Result<()> {
        let set = &results.config.dataset;
        self.metric_figure(
            results,
            Metric::Mse,
            &format!("{prefix}_mse.png"),
            &format!("MSE ({set}, mean ± s.e.)"),
            "MSE",
        )?;
        self.metric_figure(
            results,
            Metric::Ll,
            &format!("{prefix}_ll.png"),
            &format!("Log-likelihood ({set}, mean ± s.e.)"),
            "log-likelihood",
        )
    }

    /// Fig. 3's style: the median with its quartile band (solid) and the mean (dashed).
    fn quantile_figure(&mut self, results: &SimResults, file: &str, title: &str) -> Result<()> {
        let mut series = Vec::new();
        for (i, arm) in results.config.arms.iter().enumerate() {
            let c = &results.methods[&arm.name];
            let cols: Vec<Vec<f64>> = (0..results.config.queries)
                .map(|t| c.column(Metric::Mse, t))
                .collect();
            series.push(Series {
                label: format!("{} median (quartiles)", arm.name),
                center: cols.iter().map(|v| quantile(v, 0.5)).collect(),
                lower: cols.iter().map(|v| quantile(v, 0.25)).collect(),
                upper: cols.iter().map(|v| quantile(v, 0.75)).collect(),
                dashed: false,
                color: i,
            });
            let m: Vec<f64> = cols.iter().map(|v| mean(v)).collect();
            series.push(Series {
                label: format!("{} mean", arm.name),
                lower: m.clone(),
                upper: m.clone(),
                center: m,
                dashed: true,
                color: i,
            });
        }
        self.figure(series, file, title, "MSE")
    }

    /// The per-arm table of final and AUC values, the t-tests, and IG's data efficiency.
    fn curves_table(&mut self, results: &SimResults, efficiency: bool) {
        let s = &mut self.summary;
        let c = &results.config;
        let _ = writeln!(s, "Set `{}`, {} runs, {} queries, K = {}, true M = {}, seed {}. Mean ± s.e. over runs; AUC is the trapezoidal area over queries 1..{}.\n", c.dataset, c.runs, c.queries, c.engine.query_size, c.true_modes, c.seed, c.queries);
        let _ = writeln!(s, "| arm | learner M | final MSE | final LL | AUC MSE | AUC LL |\n| --- | --- | --- | --- | --- | --- |");
        let na = || "n/a".to_string();
        for (m, arm) in results.summaries().iter().zip(&c.arms) {
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} | {} |",
                m.method,
                arm.modes,
                m.final_mse.map_or_else(na, |v| v.to_string()),
                m.final_ll,
                m.auc_mse.map_or_else(na, |v| v.to_string()),
                m.auc_ll
            );
        }
        let _ = writeln!(
            s,
            "\n| paired t-test | AUC MSE p | AUC LL p | final LL p |\n| --- | --- | --- | --- |"
        );
        let fmt = |t: Option<super::stats::TTest>| {
            t.map_or_else(na, |t| format!("{} (t = {:.2})", format_p(t.p), t.t))
        };
        for cmp in results.comparisons() {
            let _ = writeln!(
                s,
                "| {} vs {} | {} | {} | {} |",
                cmp.reference,
                cmp.against,
                fmt(cmp.auc_mse),
                fmt(cmp.auc_ll),
                fmt(cmp.final_ll)
            );
        }
        if efficiency {
            if let Some(reference) = c.reference_arm() {
                let _ = writeln!(s, "\nData efficiency: queries {} needs to reach each other arm's final mean log-likelihood (after {} queries).\n", reference.name, c.queries);
                let _ = writeln!(
                    s,
                    "| against | queries needed | fewer queries |\n| --- | --- | --- |"
                );
                for arm in c.arms.iter().filter(|a| a.name != reference.name) {
                    match results.queries_to_match(&arm.name) {
                        Some(q) => {
                            let _ = writeln!(
                                s,
                                "| {} | {q:.1} | {:.0}% |",
                                arm.name,
                                100.0 * (1.0 - q / c.queries as f64)
                            );
                        }
                        None => {
                            let _ =
                                writeln!(s, "| {} | not reached in {} | — |", arm.name, c.queries);
                        }
                    }
                }
            }
        }
        s.push('\n');
    }
}
