//! `mixrank experiment`: the paper's experiments, their summaries and figures.

use anyhow::{bail, Context, Result};

use crate::cli::ExperimentArgs;
use mixrank::experiment::paper::{self, ExperimentOptions, EXPERIMENTS};
use mixrank::fsutil::check_writable_folder;

use super::{out, progress_bar, shard_of, with_threads};

pub(super) fn experiment_command(args: ExperimentArgs) -> Result<()> {
    if !args.sessions.is_empty() && !["unimodal-baseline", "all"].contains(&args.name.as_str()) {
        bail!(
            "--sessions is read only by unimodal-baseline (and all), not by {}",
            args.name
        );
    }
    if args.name == "list" {
        let s = &args.sweep;
        let given = s.runs.is_some()
            || s.queries.is_some()
            || s.shard.is_some()
            || s.shards.is_some()
            || s.threads.is_some()
            || s.seed != 0
            || args.out.is_some()
            || args.quick
            || !args.sessions.is_empty();
        if given {
            bail!("`experiment list` only lists the experiments: it takes no other flag");
        }
        for e in &EXPERIMENTS {
            out!(
                "{:<20} {} runs (--quick {})  {}",
                e.name,
                e.runs,
                e.quick_runs,
                e.about
            );
        }
        return Ok(());
    }
    let chosen: Vec<&paper::Experiment> = if args.name == "all" {
        EXPERIMENTS.iter().collect()
    } else {
        vec![paper::find(&args.name)?]
    };
    let root = args.out.clone().unwrap_or_else(|| "results".into());
    let out_of = |experiment: &paper::Experiment| {
        if args.name == "all" || args.out.is_none() {
            root.join(experiment.name)
        } else {
            root.clone()
        }
    };
    let shard = shard_of(&args.sweep)?;
    // Absolute, and fingerprinted, so that a merge elsewhere or later reads the same sessions.
    let sessions = args
        .sessions
        .iter()
        .map(|p| {
            std::fs::canonicalize(p)
                .with_context(|| format!("{}: cannot read session", p.display()))
        })
        .collect::<Result<Vec<_>>>()?;
    let session_hashes = sessions
        .iter()
        .map(|p| paper::session_file_hash(p))
        .collect::<std::result::Result<Vec<_>, _>>()?;
    // Every output folder is checked before the first run starts, not after the last.
    for experiment in &chosen {
        check_writable_folder(&out_of(experiment))?;
    }
    for experiment in chosen {
        let out = out_of(experiment);
        let options = ExperimentOptions {
            runs: args.sweep.runs,
            queries: args.sweep.queries,
            seed: args.sweep.seed,
            out,
            quick: args.quick,
            sessions: sessions.clone(),
            session_hashes: session_hashes.clone(),
        };
        let bar = progress_bar(experiment.ticks(&options, shard), experiment.name);
        let started = std::time::Instant::now();
        if let Some(shard) = shard {
            let part = with_threads(args.sweep.threads, || {
                experiment.run_shard(&options, shard, &|n| bar.inc(n))
            })??;
            bar.finish_and_clear();
            eprintln!(
                "{} shard {shard} finished in {:.0} s; wrote {} (join the parts with `mixrank \
                 merge OUT {}...`)",
                experiment.name,
                started.elapsed().as_secs_f64(),
                part.display(),
                paper::PART_FILE
            );
            continue;
        }
        // The experiment writes into a copy of its folder made beside it, which then replaces
        // the folder: a kill or a full disk midway leaves the results of the run before.
        let mut written = None;
        let mut staging_root = std::path::PathBuf::new();
        let run_into = |copy: &std::path::Path| -> mixrank::Result<()> {
            staging_root = copy.to_path_buf();
            let options = ExperimentOptions {
                out: copy.to_path_buf(),
                ..options.clone()
            };
            written = Some(experiment.run(&options, &|n| bar.inc(n))?);
            Ok(())
        };
        with_threads(args.sweep.threads, || {
            if options.out.is_dir() {
                mixrank::fsutil::update_folder(&options.out, run_into)
            } else {
                mixrank::fsutil::replace_folder(&options.out, run_into)
            }
        })??;
        let written = written.context("the experiment wrote nothing")?;
        bar.finish_and_clear();
        out!("{}", written.summary);
        eprintln!(
            "{} finished in {:.0} s; wrote {}",
            experiment.name,
            started.elapsed().as_secs_f64(),
            written
                .files
                .iter()
                .map(|p| {
                    let relative = p.strip_prefix(&staging_root).unwrap_or(p);
                    options.out.join(relative).display().to_string()
                })
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    Ok(())
}
