//! `mixrank bench`: the time of one learning step — the posterior update and the next
//! information-gain query — from a state with a given number of answered queries, in one process.

use std::sync::Arc;
use std::time::Instant;

use serde::Serialize;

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
    /// Mixture components.
    pub modes: usize,
    /// Items per query.
    pub query_size: usize,
    /// Timed repetitions.
    pub repeats: usize,
    /// Worker threads available.
    pub threads: usize,
    /// The posterior update.
    pub posterior_ms: Timing,
    /// The next information-gain query.
    pub query_ms: Timing,
    /// Both, per repetition.
    pub total_ms: Timing,
    /// Peak resident memory of the process (VmHWM), in MB.
    pub peak_rss_mb: Option<f64>,
}

/// Runs the benchmark on `features`.
pub fn run(dataset: &str, features: Arc<Features>, config: &BenchConfig) -> Result<BenchReport> {
    let mut rng = rng::seeded(config.seed);
    let truth = config
        .engine
        .prior
        .sample(config.engine.modes, features.d(), &mut rng);
    let mut engine = Engine::new(features.clone(), config.engine.clone())?;
    let mut asked = AskedQueries::default();
    for _ in 0..config.history {
        let query = random_query(features.n(), config.engine.query_size, &asked, &mut rng)?;
        asked.insert(&query);
        let ranking = truth.sample_ranking(&features, &query, &mut rng);
        engine.add_answer(Answer { query, ranking })?;
    }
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
    Ok(BenchReport {
        dataset: dataset.to_string(),
        items: features.n(),
        features: features.d(),
        history: config.history,
        samples: config.engine.mh.chains,
        modes: config.engine.modes,
        query_size: config.engine.query_size,
        repeats: config.repeats.max(1),
        threads: rayon::current_num_threads(),
        posterior_ms: Timing::of(&post),
        query_ms: Timing::of(&query),
        total_ms: Timing::of(&total),
        peak_rss_mb: peak_rss_mb(),
    })
}

/// Peak resident set size of this process from `/proc/self/status` (Linux only).
pub fn peak_rss_mb() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb / 1024.0)
}
