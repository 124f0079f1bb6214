//! `mixrank simulate`: simulated experts answer the queries of each method; the table and the JSON.

use std::sync::Arc;

use anyhow::{bail, Context, Result};

use crate::cli::{LearnerFlags, Modes, SimulateArgs};
use mixrank::dataset;
use mixrank::experiment::{simulate_shard, Arm, SimConfig, SimResults};
use mixrank::fsutil::{check_writable_file, write_atomic};
use mixrank::model::Prior;
use mixrank::query::Method;

use super::{
    distinct_methods, out, out_text, progress_bar, refuse_sampler_with_auto_modes,
    refuse_writing_over_the_set, shard_of, with_threads,
};

pub(super) fn simulate_command(args: SimulateArgs) -> Result<()> {
    let shard = shard_of(&args.sweep)?;
    if shard.is_some() && args.out.is_none() {
        bail!("a shard's results are a part for `mixrank merge`: give --out PART.json");
    }
    if let Some(out) = &args.out {
        check_writable_file(out)?;
    }
    let set = dataset::load(&args.set.dataset)?;
    if let Some(out) = &args.out {
        refuse_writing_over_the_set("--out", out, &set.source)?;
        // The results are JSON, and `merge` reads its parts by that name.
        if out.extension().is_none_or(|e| e != "json") {
            bail!(
                "{}: --out writes the results as JSON; name a file ending in .json",
                out.display()
            );
        }
    }
    let methods = distinct_methods(&args.methods)?;
    if methods.iter().all(|&m| m == Method::Random) {
        // Random queries are drawn, not chosen: these settings of the choice would be ignored.
        if args.first_query == mixrank::query::FirstQuery::Prior {
            bail!("--first-query prior: random queries are not chosen, so it changes nothing");
        }
        if args.fresh_answers {
            bail!("--fresh-answers: random queries are not searched for, so it changes nothing");
        }
    }
    let learners = &args.modes;
    let mut named: Vec<String> = learners.iter().map(Modes::to_string).collect();
    named.sort();
    if named.windows(2).any(|w| w[0] == w[1]) {
        bail!("--modes names a value twice");
    }
    if learners.iter().all(|m| *m == Modes::Auto) {
        refuse_sampler_with_auto_modes(args.sampler)?;
    }
    args.auto
        .check_used(learners.contains(&Modes::Auto))
        .map_err(anyhow::Error::msg)?;
    let mut arms = Vec::new();
    for &modes in learners {
        let mut engine = modes.learner(
            &args.auto,
            &LearnerFlags {
                query_size: args.query_size,
                sampler: args.sampler,
                warm_start: args.warm_start,
                samples: args.samples,
                mh_steps: args.mh_steps,
                estimate: args.estimate,
                first_query: args.first_query,
            },
        );
        engine.anneal.common_random_numbers = !args.fresh_answers;
        for &method in &methods {
            let mut arm = Arm::method(method, engine.clone());
            if learners.len() > 1 {
                arm.name = match modes {
                    Modes::Auto => format!("{}-auto", method.name()),
                    Modes::Fixed(m) => format!("{}-m{m}", method.name()),
                };
            }
            arms.push(arm);
        }
    }
    let config = SimConfig {
        dataset: set.name.clone(),
        dataset_hash: set.content_hash(),
        query_size: args.query_size,
        truth_prior: Prior::default(),
        top_k: args.top_k,
        stop_below: args.stop_below,
        tie_below: args.tie_below,
        arms,
        runs: args.sweep.runs.unwrap_or(75),
        queries: args.sweep.queries.unwrap_or(15),
        true_modes: args.true_modes,
        eval_queries: args.eval_queries,
        seed: args.sweep.seed,
    };
    let warnings = config
        .validate(set.len())
        .with_context(|| format!("cannot simulate on {}", set.source.display()))?;
    for warning in warnings {
        eprintln!("{warning}");
    }
    let features = Arc::new(set.features(&set.standardizer()));
    let runs = shard.map_or(config.runs, |s| s.runs(config.runs).len());
    let bar = progress_bar((runs * config.arms.len()) as u64, "simulate");
    let results = with_threads(args.sweep.threads, || {
        simulate_shard(features, &config, shard, &|| bar.inc(1))
    })??;
    bar.finish_and_clear();
    if let Some(shard) = shard {
        out!("shard {shard}: {runs} of the {} runs", config.runs);
    }
    if runs == 0 {
        // More shards than runs: an empty part, which merges as nothing; no table of NaNs.
        out!("(no runs in this shard: its part adds nothing to the merge)");
    } else {
        out_text!("{}", results.table());
    }
    if let Some(out) = &args.out {
        write_simulation(&results, out)?;
    }
    Ok(())
}

/// The JSON of `simulate --out` (and of `merge` for simulation parts).
pub(super) fn write_simulation(results: &SimResults, out: &std::path::Path) -> Result<()> {
    let json = serde_json::to_vec_pretty(&results.to_json())?;
    write_atomic(out, &json)?;
    eprintln!("wrote {}", out.display());
    Ok(())
}

/// Whether `path` holds what `simulate --out` or `merge` writes (a JSON object with the run's
/// `config` and its `methods`), so merging may replace it.
pub(super) fn is_simulation_result(path: &std::path::Path) -> bool {
    std::fs::read_to_string(path)
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        .is_some_and(|v| v.get("config").is_some() && v.get("methods").is_some())
}
