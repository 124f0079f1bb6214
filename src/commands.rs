//! What each subcommand does, one module per command: read its inputs, call the library, print
//! or write the result. Here: the dispatch and what several commands share.

pub mod annotate;
mod bench;
mod datasets;
mod diagnose;
mod experiment;
mod features;
mod fit;
mod generate;
mod import;
mod merge;
mod record;
mod simulate;

use anyhow::{bail, Context, Result};
use indicatif::{ProgressBar, ProgressStyle};

use crate::cli::{Cli, Command, SweepArgs};
use mixrank::dataset;
use mixrank::experiment::shard::ShardSource;
use mixrank::experiment::Shard;
use mixrank::fsutil::check_not_an_input;
use mixrank::query::Method;

/// `println!` for a command's output that returns an error when stdout is closed (`mixrank
/// diagnose ... | head -1`) instead of panicking; `main` ends such a run quietly.
/// Control characters in the text (which may come from a set or a session file) are written
/// out visibly ([`mixrank::text::escape_control_in_text`]), so they never reach the terminal.
macro_rules! out {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let text = format!($($arg)*);
        writeln!(
            std::io::stdout().lock(),
            "{}",
            mixrank::text::escape_control_in_text(&text)
        )?
    }};
}
pub(crate) use out;

/// [`out!`] without the newline.
macro_rules! out_text {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let text = format!($($arg)*);
        write!(
            std::io::stdout().lock(),
            "{}",
            mixrank::text::escape_control_in_text(&text)
        )?
    }};
}
pub(crate) use out_text;

/// Runs one parsed command line.
pub fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Simulate(args) => simulate::simulate_command(args),
        Command::Bench(args) => bench::bench_command(args),
        Command::Datasets(args) => datasets::datasets_command(args),
        Command::Generate(args) => generate::generate_command(args),
        Command::Experiment(args) => experiment::experiment_command(args),
        Command::Record(args) => record::record_command(args),
        Command::Merge(args) => merge::merge_command(args),
        Command::Diagnose(args) => diagnose::diagnose_command(args),
        Command::Import(args) => import::import_command(args),
        Command::Features(args) => features::features_command(args),
        Command::Fit(args) => fit::fit_command(args),
        Command::Annotate(args) => annotate::annotate_command(args),
        Command::Export(args) => annotate::export_command(args),
        Command::Rebase(args) => annotate::rebase_command(args),
        Command::Report(args) => annotate::report_command(args),
    }
}

/// The methods of `--methods` (clap has parsed each name), refusing a repeated one.
fn distinct_methods(methods: &[Method]) -> Result<Vec<Method>> {
    let mut distinct = Vec::new();
    for &m in methods {
        if distinct.contains(&m) {
            bail!("method `{m}` is listed twice in --methods");
        }
        distinct.push(m);
    }
    Ok(distinct)
}

/// The shard of a sweep: `--shard I/N`, else the batch system's (Slurm, Kubernetes), else none.
fn shard_of(sweep: &SweepArgs) -> Result<Option<Shard>> {
    let shard = match sweep.shard {
        Some(shard) => {
            if let Some(n) = sweep.shards.filter(|&n| n != shard.count) {
                bail!("--shard {shard} disagrees with --shards {n}");
            }
            Some((shard, ShardSource::Flag))
        }
        None => {
            Shard::from_env(sweep.shards, |k| std::env::var(k).ok()).map_err(anyhow::Error::msg)?
        }
    };
    // One shard of one is the whole sweep: full results, not a part (also the way out of a
    // batch system's shard when a job array sweeps something else, such as seeds).
    if let Some((shard, _)) = shard.as_ref().filter(|(s, _)| s.count == 1) {
        eprintln!("shard {shard} is the whole sweep: writing its full results, not a part");
        return Ok(None);
    }
    if let Some((shard, source)) = &shard {
        let from = match source {
            ShardSource::Flag => "",
            ShardSource::Slurm => " (from the Slurm job array)",
            ShardSource::Kubernetes => " (from the Kubernetes Indexed Job)",
        };
        eprintln!(
            "running shard {shard}{from}: runs r with r mod {} = {}",
            shard.count, shard.index
        );
    }
    Ok(shard.map(|(s, _)| s))
}

/// Runs `f` on a pool of `threads` workers (all cores when `None`; clap bounds the count).
fn with_threads<T: Send>(threads: Option<usize>, f: impl FnOnce() -> T + Send) -> Result<T> {
    match threads {
        Some(n) => Ok(rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .context("cannot start the worker threads")?
            .install(f)),
        None => Ok(f()),
    }
}

fn progress_bar(len: u64, what: &str) -> ProgressBar {
    let bar = ProgressBar::new(len);
    bar.set_style(
        ProgressStyle::with_template(&format!(
            "{what} [{{elapsed_precise}}] {{bar:40}} {{pos}}/{{len}} (eta {{eta}})"
        ))
        .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    bar
}

/// A session's set that cannot be loaded: unless `--dataset` named it (`given`), say how to
/// name where it is now: with this command's `--dataset` when it has one, else with `rebase`.
pub(crate) fn where_is_the_set(
    e: mixrank::Error,
    session: &std::path::Path,
    given: bool,
    has_flag: bool,
) -> anyhow::Error {
    if given {
        e.into()
    } else if has_flag {
        anyhow::anyhow!("{e}; pass --dataset NAME|PATH to say where it is now")
    } else {
        anyhow::anyhow!(
            "{e}; `mixrank rebase --sessions {} --dataset PATH` records where it is now",
            session.display()
        )
    }
}

/// Whether `--modes auto` may be given this `--sampler`: it runs its own allocation sweeps,
/// which the paper's default and `allocations` name.
pub(crate) fn auto_modes_runs(sampler: mixrank::inference::Sampler) -> bool {
    sampler.is_paper() || sampler == mixrank::inference::Sampler::Allocations
}

/// `--modes auto` always samples with its allocation sweeps: a `--sampler` other than the
/// default or `allocations` itself would be ignored, so it is refused rather than recorded as
/// if it ran.
pub(crate) fn refuse_sampler_with_auto_modes(sampler: mixrank::inference::Sampler) -> Result<()> {
    if !auto_modes_runs(sampler) {
        bail!(
            "--sampler {} has no effect with --modes auto, which always runs its allocation \
             sweeps (give a fixed --modes too, e.g. --modes auto,2, to use it there)",
            sampler.name()
        );
    }
    Ok(())
}

/// The learner of `modes` that `learner` and `auto` name, its flags checked together.
pub(crate) fn checked_learner(
    modes: crate::cli::Modes,
    auto: &crate::cli::AutoArgs,
    learner: &crate::cli::LearnerArgs,
) -> Result<mixrank::engine::EngineConfig> {
    let is_auto = modes == crate::cli::Modes::Auto;
    if is_auto {
        refuse_sampler_with_auto_modes(learner.sampler)?;
    }
    auto.check_used(is_auto).map_err(anyhow::Error::msg)?;
    Ok(learner.learner(modes, auto))
}

/// How to name the set folder `dir` on the command line so that it loads that folder: a bare
/// name that is also a bundled set's gets `./` (a bare name alone would be refused as
/// ambiguous, see [`dataset::bundled_folder`]).
fn dataset_arg(dir: &std::path::Path) -> String {
    let shown = dir.display().to_string();
    if dataset::bundled_set_named(&shown).is_some() {
        format!("./{shown}")
    } else {
        shown
    }
}

/// Refuses an output file that is one of the files the set at `source` is read from (the file,
/// or a file in its folder).
fn refuse_writing_over_the_set(
    flag: &str,
    out: &std::path::Path,
    source: &std::path::Path,
) -> Result<()> {
    Ok(check_not_an_input(
        flag,
        out,
        mixrank::fsutil::set_files(source),
    )?)
}

/// Whether this process works inside `dir`, so that a shell there is left in the removed old
/// folder once `dir` is replaced whole ([`mixrank::fsutil::update_folder`]) and sees nothing
/// until it changes folder again.
fn working_inside(dir: &std::path::Path) -> bool {
    match (std::env::current_dir(), std::fs::canonicalize(dir)) {
        (Ok(here), Ok(dir)) => here.starts_with(dir),
        _ => false,
    }
}

/// The note for a shell left in a replaced folder (see [`working_inside`]).
fn note_replaced_around_the_shell(dir: &std::path::Path) {
    eprintln!(
        "note: {} was replaced whole, so a shell working inside it now sees the removed old \
         folder: `cd \"$PWD\"` to see the new one",
        dir.display()
    );
}
