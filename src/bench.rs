//! `mixrank bench`: the time of one learning step — the posterior update and the next
//! information-gain query — from a state with a given number of answered queries, in one process.

use std::sync::Arc;
use std::time::Instant;

use serde::Serialize;

use crate::diagnose::{diagnose, DiagnoseConfig, Diagnostics};
use crate::engine::{Engine, EngineConfig};
use crate::experiment::stats::quantile;
use crate::model::{Answer, Features};
use crate::query::{random_query, AskedQueries, Method};
use crate::{rng, Result};

/// What to time.
#[derive(Debug, Clone, Serialize)]
pub struct BenchConfig {
    /// Answered queries before the timed step.
    pub history: usize,
    /// The learner (posterior samples = `engine.mh.chains`).
    pub engine: EngineConfig,
    /// Timed repetitions.
    pub repeats: usize,
    /// Seed of the simulated expert and the answers.
    pub seed: u64,
}

/// Median and 95th percentile of repeated timings, in milliseconds.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Timing {
    /// Median.
    pub median: f64,
    /// 95th percentile.
    pub p95: f64,
}

impl Timing {
    fn of(ms: &[f64]) -> Self {
        Timing {
            median: quantile(ms, 0.5),
            p95: quantile(ms, 0.95),
        }
    }
}

/// The measurements.
#[derive(Debug, Clone, Serialize)]
pub struct BenchReport {
    /// Set name.
    pub dataset: String,
    /// Items in the set.
    pub items: usize,
    /// Features per item.
    pub features: usize,
    /// Answered queries before each timed step.
    pub history: usize,
    /// Posterior samples (Metropolis–Hastings chains).
    pub samples: usize,
    /// Mixture components (with `--modes auto`, the most it may use).
    pub modes: usize,
    /// The learner's M as the tables print it: `2`, or `auto (up to 5)`.
    pub modes_label: String,
    /// Items per query.
    pub query_size: usize,
    /// Timed repetitions.
    pub repeats: usize,
    /// Worker threads available.
    pub threads: usize,
    /// The vector instructions the hot loops ran with (`avx512`, `avx2` or `baseline`; the
    /// results are the same bits at each, the speed is not).
    pub vectors: String,
    /// The learner's departures from the paper ([`EngineConfig::departures`]; empty for the
    /// paper's learner).
    pub learner: Vec<String>,
    /// The posterior update.
    pub posterior_ms: Timing,
    /// The next information-gain query; `None` with no answers and `--first-query random`,
    /// where the first query is drawn, not searched.
    pub query_ms: Option<Timing>,
    /// Both, per repetition.
    pub total_ms: Timing,
    /// From raising the cancel flag (as quitting the TUI does) to the posterior update
    /// returning, over the repetitions where it was still running 5 ms after it started.
    pub cancel_posterior_ms: Option<Timing>,
    /// The same for the information-gain search.
    pub cancel_query_ms: Option<Timing>,
    /// Peak resident memory of the process (VmHWM), in MB.
    pub peak_rss_mb: Option<f64>,
    /// The sampler, MAP and query checks of `mixrank diagnose` at the same state (after the
    /// timings, so they do not disturb them); `None` without answers, with `--modes auto`
    /// (whose components have no fixed labels to diagnose) or with `--sampler allocations`
    /// (whose sweeps keep no trace).
    pub diagnostics: Option<Diagnostics>,
}

/// A learner that has `history` random queries answered by a simulated expert drawn from the
/// prior, and the generator that did it (seeded with `seed`).
pub fn simulated_engine(
    features: Arc<Features>,
    engine_config: &EngineConfig,
    history: usize,
    seed: u64,
) -> Result<(Engine, rng::Rng)> {
    if history > crate::experiment::simulate::MAX_QUERIES {
        return Err(crate::Error::param(
            "history",
            format!(
                "{history} is more than the {} answers a simulated learner holds",
                crate::experiment::simulate::MAX_QUERIES
            ),
        ));
    }
    let mut rng = rng::seeded(seed);
    let truth = engine_config
        .prior
        .sample(engine_config.modes, features.d(), &mut rng);
    let mut engine = Engine::new(features.clone(), engine_config.clone())?;
    let mut asked = AskedQueries::default();
    for _ in 0..history {
        let query = random_query(features.n(), engine_config.query_size, &asked, &mut rng)?;
        asked.insert(&query);
        let ranking = truth.sample_ranking(&features, &query, &mut rng);
        engine.add_answer(Answer {
            query,
            ranking,
            ties: Vec::new(),
        })?;
    }
    Ok((engine, rng))
}

/// Runs the benchmark on `features` (named `feature_names` in the diagnostics).
pub fn run(
    dataset: &str,
    features: Arc<Features>,
    feature_names: &[String],
    config: &BenchConfig,
) -> Result<BenchReport> {
    let (mut engine, mut rng) = simulated_engine(
        features.clone(),
        &config.engine,
        config.history,
        config.seed,
    )?;
    // One untimed step warms caches and the thread pool.
    engine.update_posterior(&mut rng);
    engine.next_query(Method::InfoGain, &mut rng)?;
    let (mut post, mut query, mut total) = (Vec::new(), Vec::new(), Vec::new());
    for _ in 0..config.repeats.max(1) {
        let t0 = Instant::now();
        engine.update_posterior(&mut rng);
        let t1 = Instant::now();
        engine.next_query(Method::InfoGain, &mut rng)?;
        let t2 = Instant::now();
        post.push((t1 - t0).as_secs_f64() * 1e3);
        query.push((t2 - t1).as_secs_f64() * 1e3);
        total.push((t2 - t0).as_secs_f64() * 1e3);
    }
    let (cancel_posterior, cancel_query) = cancel_latencies(&mut engine, config, &mut rng);
    let peak_rss = peak_rss_mb();
    let c = engine.config();
    let diagnostics = if engine.answers().is_empty()
        || c.auto_modes.is_some()
        || c.mh.sampler == crate::inference::Sampler::Allocations
    {
        None
    } else {
        Some(diagnose(
            &engine,
            feature_names,
            &DiagnoseConfig::default(),
            &mut rng,
        )?)
    };
    Ok(BenchReport {
        dataset: dataset.to_string(),
        items: features.n(),
        features: features.d(),
        history: config.history,
        samples: config.engine.mh.chains,
        modes: config.engine.modes,
        modes_label: config.engine.modes_label(),
        query_size: config.engine.query_size,
        repeats: config.repeats.max(1),
        threads: rayon::current_num_threads(),
        vectors: crate::simd::level().name().to_string(),
        learner: config.engine.departures(),
        posterior_ms: Timing::of(&post),
        query_ms: (!engine.answers().is_empty()
            || c.first_query == crate::query::FirstQuery::Prior)
            .then(|| Timing::of(&query)),
        total_ms: Timing::of(&total),
        cancel_posterior_ms: (!cancel_posterior.is_empty()).then(|| Timing::of(&cancel_posterior)),
        cancel_query_ms: (!cancel_query.is_empty()).then(|| Timing::of(&cancel_query)),
        peak_rss_mb: peak_rss,
        diagnostics,
    })
}

/// How long the posterior update and the query search take to stop once cancelled: each runs on
/// a second thread, the flag is raised 5 ms after it started, and the time until it returns is
/// kept when it really was cancelled (a stage that finished within 5 ms says nothing).
fn cancel_latencies<R: rand::Rng>(
    engine: &mut Engine,
    config: &BenchConfig,
    rng: &mut R,
) -> (Vec<f64>, Vec<f64>) {
    use std::sync::atomic::{AtomicBool, Ordering};
    let lead = std::time::Duration::from_millis(5);
    let (mut posterior, mut query) = (Vec::new(), Vec::new());
    for _ in 0..config.repeats.max(1) {
        let seed: u64 = rng.gen();
        let flag = AtomicBool::new(false);
        let cancelled = || flag.load(Ordering::Relaxed);
        let timed = std::thread::scope(|scope| {
            let worker = scope.spawn(|| {
                let stopped = engine
                    .update_posterior_until(&mut rng::seeded(seed), &cancelled)
                    .is_none();
                (stopped, Instant::now())
            });
            std::thread::sleep(lead);
            let raised = Instant::now();
            flag.store(true, Ordering::Relaxed);
            let (stopped, at) = worker.join().expect("the benchmark thread panicked");
            stopped.then(|| (at.saturating_duration_since(raised)).as_secs_f64() * 1e3)
        });
        posterior.extend(timed);
        let flag = AtomicBool::new(false);
        let cancelled = || flag.load(Ordering::Relaxed);
        let engine_ref = &*engine;
        let timed = std::thread::scope(|scope| {
            let worker = scope.spawn(|| {
                let stopped = matches!(
                    engine_ref.next_query_until(
                        Method::InfoGain,
                        &mut rng::seeded(seed),
                        &cancelled
                    ),
                    Ok(None)
                );
                (stopped, Instant::now())
            });
            std::thread::sleep(lead);
            let raised = Instant::now();
            flag.store(true, Ordering::Relaxed);
            let (stopped, at) = worker.join().expect("the benchmark thread panicked");
            stopped.then(|| (at.saturating_duration_since(raised)).as_secs_f64() * 1e3)
        });
        query.extend(timed);
    }
    (posterior, query)
}

/// Peak resident set size of this process from `/proc/self/status` (Linux only).
pub fn peak_rss_mb() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb / 1024.0)
}
