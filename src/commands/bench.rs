//! `mixrank bench`: one learning step timed.

use std::sync::Arc;

use anyhow::{Context as _, Result};

use crate::cli::BenchArgs;
use mixrank::bench::{self, BenchConfig};
use mixrank::dataset;

use super::diagnose::diagnostics_text;
use super::{out, out_text};

pub(super) fn bench_command(args: BenchArgs) -> Result<()> {
    let set = match &args.dataset {
        Some(name) => dataset::load(name)?,
        // The default is the bundled set, whatever the working directory holds.
        None if dataset::bundled_names().iter().any(|n| n == "lunar_lander") => {
            dataset::load_bundled("lunar_lander")?
        }
        None => dataset::load_bundled("synthetic")?,
    };
    let engine = super::checked_learner(args.modes, &args.auto, &args.learner)?;
    let shown = set.source.display().to_string();
    for warning in engine
        .validate(set.len())
        .with_context(|| format!("cannot bench on {shown}"))?
    {
        eprintln!("{warning}");
    }
    let config = BenchConfig {
        history: args.history,
        engine,
        repeats: args.repeats,
        seed: args.seed,
    };
    let features = Arc::new(set.features(&set.standardizer()));
    let report = match bench::run(&set.name, features, &set.feature_names, &config) {
        // The simulated answers before the timed step are distinct queries too.
        Err(e @ mixrank::Error::QueriesExhausted(_)) => {
            return Err(anyhow::Error::new(e).context(format!(
                "cannot bench on {shown} with --history {}: a smaller --history fits",
                args.history
            )))
        }
        report => report.with_context(|| format!("cannot bench on {shown}"))?,
    };
    if args.json {
        out!("{}", serde_json::to_string(&report)?);
    } else {
        out!(
            "{}: {} items × {} features · history {} · N = {} · M = {} · K = {} · {} repeats · {} threads · {} vectors",
            report.dataset,
            report.items,
            report.features,
            report.history,
            report.samples,
            report.modes_label,
            report.query_size,
            report.repeats,
            report.threads,
            report.vectors
        );
        if !report.learner.is_empty() {
            out!("learner: {}", report.learner.join(" · "));
        }
        for (what, t) in [
            ("posterior update", Some(report.posterior_ms)),
            ("next IG query", report.query_ms),
            ("total", Some(report.total_ms)),
        ] {
            let Some(t) = t else {
                out!("{what:<17} none: with no answers yet the first query is drawn at random");
                continue;
            };
            out!(
                "{what:<17} median {:>8.2} ms   p95 {:>8.2} ms",
                t.median,
                t.p95
            );
        }
        for (what, t) in [
            ("cancel update", report.cancel_posterior_ms),
            ("cancel query", report.cancel_query_ms),
        ] {
            match t {
                Some(t) => out!(
                    "{what:<17} median {:>8.2} ms   p95 {:>8.2} ms   (flag raised → stage returns)",
                    t.median,
                    t.p95
                ),
                None => out!("{what:<17} n/a (the stage finished within 5 ms)"),
            }
        }
        match report.peak_rss_mb {
            Some(mb) => out!("peak memory       {mb:.1} MB"),
            None => out!("peak memory       unknown (no /proc/self/status)"),
        }
        match &report.diagnostics {
            Some(d) => out_text!("{}", diagnostics_text(d, false)),
            None if report.history > 0 => out!(
                "diagnostics       none: the allocation sweeps (--modes auto, --sampler \
                 allocations) keep no chain trace, and auto's components no fixed labels"
            ),
            None => out!("diagnostics       none: there is no answer yet (--history 0)"),
        }
    }
    Ok(())
}
