//! What each subcommand does: read its inputs, call the library, print or write the result.

pub mod annotate;

use std::sync::Arc;

use anyhow::{bail, Context, Result};
use indicatif::{ProgressBar, ProgressStyle};

use crate::cli::{
    BenchArgs, Cli, Command, DatasetsAction, DatasetsArgs, DiagnoseArgs, ExperimentArgs,
    FeaturesArgs, FitArgs, FitModel, GenerateArgs, ImportArgs, ImportFormat, MergeArgs, Modes,
    RecordArgs, SimulateArgs, SweepArgs,
};
use mixrank::bench::{self, BenchConfig};
use mixrank::dataset::{self, Dataset};
use mixrank::diagnose::{diagnose, DiagnoseConfig, Diagnostics};
use mixrank::engine::EngineConfig;
use mixrank::experiment::paper::{self, ExperimentOptions, ExperimentPart, EXPERIMENTS};
use mixrank::experiment::part::{read_part, Part};
use mixrank::experiment::shard::ShardSource;
use mixrank::experiment::stats::quantile;
use mixrank::experiment::{simulate_shard, Arm, Shard, SimConfig, SimResults};
use mixrank::fsutil::{
    check_not_an_input, check_writable_file, check_writable_folder, folder_of, write_atomic,
};
use mixrank::model::Prior;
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
        Command::Simulate(args) => simulate_command(args),
        Command::Bench(args) => bench_command(args),
        Command::Datasets(args) => datasets_command(args),
        Command::Generate(args) => generate_command(args),
        Command::Experiment(args) => experiment_command(args),
        Command::Record(args) => record_command(args),
        Command::Merge(args) => merge_command(args),
        Command::Diagnose(args) => diagnose_command(args),
        Command::Import(args) => import_command(args),
        Command::Features(args) => features_command(args),
        Command::Fit(args) => fit_command(args),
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

/// `--modes auto` always samples with its allocation sweeps: a `--sampler` other than the
/// default or `allocations` itself would be ignored, so it is refused rather than recorded as
/// if it ran.
pub(crate) fn refuse_sampler_with_auto_modes(sampler: mixrank::inference::Sampler) -> Result<()> {
    if !sampler.is_paper() && sampler != mixrank::inference::Sampler::Allocations {
        bail!(
            "--sampler {} has no effect with --modes auto, which always runs its allocation \
             sweeps (give a fixed --modes too, e.g. --modes auto,2, to use it there)",
            sampler.name()
        );
    }
    Ok(())
}

fn simulate_command(args: SimulateArgs) -> Result<()> {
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
        let mut engine = EngineConfig {
            query_size: args.query_size,
            ..modes.engine_config(&args.auto)
        };
        engine.anneal.common_random_numbers = !args.fresh_answers;
        // `--sampler` is for the fixed-M learners; `--modes auto` runs its own sweeps.
        if modes != Modes::Auto {
            engine.mh.sampler = args.sampler;
        }
        engine.mh.warm_start = args.warm_start;
        engine.mh.chains = args.samples;
        engine.mh.steps = args.mh_steps;
        engine.estimate = args.estimate;
        engine.first_query = args.first_query;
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

/// The JSON of `simulate --out` (and of `merge` for simulation parts).
fn write_simulation(results: &SimResults, out: &std::path::Path) -> Result<()> {
    let json = serde_json::to_vec_pretty(&results.to_json())?;
    write_atomic(out, &json)?;
    eprintln!("wrote {}", out.display());
    Ok(())
}

/// Whether `path` holds what `simulate --out` or `merge` writes (a JSON object with the run's
/// `config` and its `methods`), so merging may replace it.
fn is_simulation_result(path: &std::path::Path) -> bool {
    std::fs::read_to_string(path)
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        .is_some_and(|v| v.get("config").is_some() && v.get("methods").is_some())
}

fn merge_command(args: MergeArgs) -> Result<()> {
    // Writing over a part would lose it (and a second merge would read the merge as a part).
    let out = std::fs::canonicalize(&args.out).ok();
    if let Some(part) = args
        .parts
        .iter()
        .find(|p| out.is_some() && std::fs::canonicalize(p).ok() == out)
    {
        bail!(
            "{}: OUT is one of the parts; name a new file or folder to merge into",
            part.display()
        );
    }
    let mut simulations = Vec::new();
    let mut experiments: Vec<(std::path::PathBuf, ExperimentPart)> = Vec::new();
    for path in &args.parts {
        match read_part(path)? {
            Part::Simulation(part) => simulations.push((path.clone(), part)),
            Part::Experiment(part) => experiments.push((path.clone(), part)),
        }
    }
    if !simulations.is_empty() && !experiments.is_empty() {
        bail!("the parts mix `simulate` and `experiment` parts: merge each kind on its own");
    }
    if !simulations.is_empty() {
        // As `simulate --out`: a results JSON, written over an earlier one at most.
        if args.out.extension().is_none_or(|e| e != "json") {
            bail!(
                "{}: OUT of `simulate` parts is a results JSON; name a file ending in .json",
                args.out.display()
            );
        }
        if args.out.is_file() && !is_simulation_result(&args.out) {
            bail!(
                "{}: exists and is not a `simulate` or `merge` result, which merging would \
                 replace; name a new file",
                args.out.display()
            );
        }
        check_writable_file(&args.out)?;
        let results = SimResults::merge(simulations)?;
        out_text!("{}", results.table());
        return write_simulation(&results, &args.out);
    }
    let mut names: Vec<String> = experiments
        .iter()
        .map(|(_, p)| p.experiment.clone())
        .collect();
    names.sort();
    names.dedup();
    if args.out.is_file() || args.out.join("manifest.json").is_file() {
        bail!(
            "{}: OUT of `experiment` parts is a folder of results, and this is a file or a \
             trajectory set; name a new folder",
            args.out.display()
        );
    }
    // Every experiment is merged into a copy of OUT made beside it (hard links of what OUT
    // already holds), which then replaces OUT: a part missing from any of them, a full disk
    // or a kill leaves OUT as it was, never half merged (nor created empty).
    check_writable_folder(folder_of(&args.out))?;
    let mut staged: Vec<(String, mixrank::experiment::paper::Written)> = Vec::new();
    let mut staging_root = std::path::PathBuf::new();
    let mut merging = String::new();
    let merge_into = |root: &std::path::Path| -> mixrank::Result<()> {
        staging_root = root.to_path_buf();
        for name in &names {
            merging.clone_from(name);
            let out = if names.len() == 1 {
                root.to_path_buf()
            } else {
                root.join(name)
            };
            mixrank::fsutil::check_writable_folder(&out)?;
            let parts: Vec<_> = experiments
                .iter()
                .filter(|(_, p)| &p.experiment == name)
                .cloned()
                .collect();
            let written = paper::Experiment::merge(parts, &out)?;
            staged.push((name.clone(), written));
        }
        Ok(())
    };
    let merged = if args.out.is_dir() {
        mixrank::fsutil::update_folder(&args.out, merge_into)
    } else {
        mixrank::fsutil::replace_folder(&args.out, merge_into)
    };
    merged.with_context(|| {
        format!(
            "experiment {merging}: nothing was written ({} is as it was)",
            args.out.display()
        )
    })?;
    for (name, written) in staged {
        let files: Vec<String> = written
            .files
            .iter()
            .map(|file| {
                let relative = file.strip_prefix(&staging_root).unwrap_or(file);
                args.out.join(relative).display().to_string()
            })
            .collect();
        out!("{}", written.summary);
        eprintln!("{name}: merged; wrote {}", files.join(", "));
    }
    Ok(())
}

fn bench_command(args: BenchArgs) -> Result<()> {
    let set = match &args.dataset {
        Some(name) => dataset::load(name)?,
        // The default is the bundled set, whatever the working directory holds.
        None if dataset::bundled_names().iter().any(|n| n == "lunar_lander") => {
            dataset::load_bundled("lunar_lander")?
        }
        None => dataset::load_bundled("synthetic")?,
    };
    let mut engine = EngineConfig {
        query_size: args.query_size,
        ..args.modes.engine_config(&args.auto)
    };
    engine.mh.chains = args.samples;
    if args.modes == Modes::Auto {
        refuse_sampler_with_auto_modes(args.sampler)?;
    }
    args.auto
        .check_used(args.modes == Modes::Auto)
        .map_err(anyhow::Error::msg)?;
    engine.mh.sampler = args.sampler;
    engine.mh.warm_start = args.warm_start;
    for warning in engine.validate(set.len())? {
        eprintln!("{warning}");
    }
    let config = BenchConfig {
        history: args.history,
        engine,
        repeats: args.repeats,
        seed: args.seed,
    };
    let features = Arc::new(set.features(&set.standardizer()));
    let report = bench::run(&set.name, features, &set.feature_names, &config)?;
    if args.json {
        out!("{}", serde_json::to_string(&report)?);
    } else {
        out!(
            "{}: {} items × {} features · history {} · N = {} · M = {} · K = {} · {} repeats · {} threads",
            report.dataset,
            report.items,
            report.features,
            report.history,
            report.samples,
            report.modes_label,
            report.query_size,
            report.repeats,
            report.threads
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

fn diagnose_command(args: DiagnoseArgs) -> Result<()> {
    let config = DiagnoseConfig {
        random_queries: args.random_queries,
        ..DiagnoseConfig::default()
    };
    let mut rng = mixrank::rng::seeded(args.seed);
    // Which learner of a study session is checked, for the heading.
    let mut learner = String::new();
    let (set, engine) = match (&args.session, &args.dataset) {
        (Some(path), _) => {
            use mixrank::session::{load_dataset_for, SessionEngines, SessionStore};
            let file = SessionStore::read(path)?;
            let set = load_dataset_for(path, &file, None)
                .map_err(|e| where_is_the_set(e, path, false, false))?;
            file.check_against(path, &set)?;
            let set = Arc::new(set);
            let engines = SessionEngines::from_file(set.clone(), &file)?;
            let (method, engine) = engines
                .engines()
                .find(|(_, method, e)| *method == Method::InfoGain && !e.answers().is_empty())
                .or_else(|| engines.engines().find(|(_, _, e)| !e.answers().is_empty()))
                .map(|(_, method, e)| (method, e.clone()))
                .with_context(|| format!("{}: no answered query to diagnose", path.display()))?;
            if file.config.study {
                learner = format!(
                    " · the study's {method} learner (its own answers, of {} in the session)",
                    file.held()
                );
            }
            (set, engine)
        }
        (None, Some(name)) => {
            let set = Arc::new(dataset::load(name)?);
            let mut engine_config = EngineConfig {
                modes: args.modes,
                query_size: args.query_size,
                ..Default::default()
            };
            engine_config.mh.chains = args.samples;
            for warning in engine_config.validate(set.len())? {
                eprintln!("{warning}");
            }
            let features = Arc::new(set.features(&set.standardizer()));
            let (engine, state) =
                bench::simulated_engine(features, &engine_config, args.history, args.seed)?;
            rng = state;
            (set, engine)
        }
        (None, None) => bail!("name a --session or a --dataset"),
    };
    let d = diagnose(&engine, &set.feature_names, &config, &mut rng).with_context(|| {
        match &args.session {
            // The settings come from the file, not from flags the user typed.
            Some(path) => format!(
                "{}: the session's learner, as stored in it, cannot be diagnosed",
                path.display()
            ),
            None => "cannot diagnose this learner".to_string(),
        }
    })?;
    if args.json {
        out!("{}", serde_json::to_string(&d)?);
    } else {
        out!(
            "{}: {} answers{learner} · N = {} chains × {} steps",
            set.name,
            d.answers,
            d.chains,
            d.steps
        );
        out_text!("{}", diagnostics_text(&d, true));
    }
    Ok(())
}

/// The diagnostics as text; `every` lists every parameter, else the worst few.
/// The split-R̂ below which chains count as mixed (the usual reading's threshold).
const RHAT_MIXED: f64 = 1.1;

fn diagnostics_text(d: &Diagnostics, every: bool) -> String {
    use std::fmt::Write as _;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "sampler           split-R̂ worst {:.3} · ESS lowest {:.0} of {} draws · acceptance {:.3} (chains {:.3} to {:.3}, median {:.3})",
        d.worst_split_rhat,
        d.min_ess,
        d.chains * (d.steps - d.steps / 2),
        d.acceptance.overall,
        d.acceptance.min,
        d.acceptance.max,
        d.acceptance.median
    );
    if d.worst_split_rhat > RHAT_MIXED {
        // Read as "not converged", this would condemn the paper's sampler, which never asks
        // a chain to mix: it keeps each chain's last state, spread by their starts.
        let _ = writeln!(
            s,
            "                  R̂ above {RHAT_MIXED}: each chain stays near where it went, so the samples are \
             the chains' end states, spread by their different starts (as the paper's sampler \
             intends), not draws of one mixing chain; docs/engine.md#diagnostics"
        );
    }
    let mut worst: Vec<&mixrank::diagnose::ParameterCheck> = d.parameters.iter().collect();
    worst.sort_by(|a, b| b.split_rhat.total_cmp(&a.split_rhat));
    let shown = if every {
        worst.len()
    } else {
        worst.len().min(3)
    };
    for p in &worst[..shown] {
        let _ = writeln!(
            s,
            "  {:<40} split-R̂ {:>7.3}   ESS {:>7.0}",
            p.name, p.split_rhat, p.ess
        );
    }
    let norms = |v: &[f64]| {
        v.iter()
            .map(|n| format!("{n:.2}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let _ = writeln!(
        s,
        "MAP               ln posterior {:.3}; a 50 × 1000-step search {:.3} (short by {:.3}); ‖ω‖ {} vs {}",
        d.map.ln_posterior,
        d.map.long_ln_posterior,
        d.map.shortfall,
        norms(&d.map.omega_norms),
        norms(&d.map.long_omega_norms)
    );
    let _ = writeln!(
        s,
        "query             information {:.3} nats; {} random queries: best {:.3}, mean {:.3}; {} of them below the chosen",
        d.query.chosen,
        d.query.random_queries,
        d.query.random_best,
        d.query.random_mean,
        // A count, not a rounded share: 499 of 500 must not read as 100%.
        (d.query.share_below_chosen * d.query.random_queries as f64).round()
    );
    if d.query.share_below_chosen < 0.5 {
        let _ = writeln!(
            s,
            "                  most random queries score above the chosen one: the search found a \
             poor query here (compare `--samples` and the annealing's settings)"
        );
    }
    // A set with fewer items than features has many: the first few tell the story.
    const SHOWN: usize = 3;
    let blind = &d.blind_directions;
    let shown = if blind.len() > SHOWN + 1 {
        SHOWN
    } else {
        blind.len()
    };
    for direction in &blind[..shown] {
        let _ = writeln!(
            s,
            "blind direction   {} (standardised features)",
            direction.text()
        );
    }
    if shown < blind.len() {
        let _ = writeln!(
            s,
            "                  and {} more blind directions (all in --json)",
            blind.len() - shown
        );
    }
    if !blind.is_empty() {
        let _ = writeln!(
            s,
            "                  every item has the same value along these, so no ranking informs the reward there: its posterior stays the prior \
             (n items span at most n - 1 directions: fewer items than features leave the rest blind)"
        );
    }
    s
}

fn datasets_command(args: DatasetsArgs) -> Result<()> {
    match args.action {
        None | Some(DatasetsAction::List) => {
            // A mistyped folder in the variable would otherwise be passed over unseen.
            let dirs = dataset::bundled_dirs();
            // The last is this checkout's own `trajectories/`.
            for dir in &dirs[..dirs.len() - 1] {
                if !dir.is_dir() {
                    eprintln!(
                        "note: {} (from MIXRANK_TRAJECTORIES) is not a folder; no sets are \
                         found there",
                        dir.display()
                    );
                }
            }
            let names = dataset::bundled_names();
            if names.is_empty() {
                let dirs: Vec<String> = dataset::bundled_dirs()
                    .iter()
                    .map(|d| d.display().to_string())
                    .collect();
                out!("no bundled sets under {}", dirs.join(", "));
            }
            out!(
                "{:<14} {:>6} {:>9}  description",
                "name",
                "items",
                "features"
            );
            // The name to type is the folder's; a copied folder keeps its manifest's name.
            let mut unreadable = 0;
            for name in names {
                // One broken set is flagged in its row; the others are still listed.
                let set = match dataset::load_bundled(&name) {
                    Ok(set) => set,
                    Err(e) => {
                        unreadable += 1;
                        out!("{name:<14} {:>6} {:>9}  cannot be read: {e}", "-", "-");
                        continue;
                    }
                };
                let first_line = set.description.lines().next().unwrap_or("");
                let manifest = if set.name == name {
                    String::new()
                } else {
                    format!("(its manifest names it `{}`) ", set.name)
                };
                out!(
                    "{:<14} {:>6} {:>9}  {manifest}{}",
                    name,
                    set.len(),
                    set.dim(),
                    first_line
                );
            }
            if unreadable > 0 {
                bail!("{unreadable} of the sets listed cannot be read (see their rows)");
            }
            Ok(())
        }
        Some(DatasetsAction::Show { name }) => {
            let set = dataset::load(&name)?;
            out_text!("{}", describe(&set));
            Ok(())
        }
        Some(DatasetsAction::Export { name, out }) => {
            if let Some(path) = out
                .as_ref()
                .filter(|p| p.extension().is_none_or(|e| e != "json"))
            {
                bail!(
                    "{}: --out writes the single-file JSON set format; name a file ending in .json",
                    path.display()
                );
            }
            let set = dataset::load(&name)?;
            if let Some(path) = &out {
                refuse_writing_over_the_set("--out", path, &set.source)?;
            }
            let json = serde_json::to_vec_pretty(&set.to_json())?;
            match out {
                Some(path) => {
                    write_atomic(&path, &json)?;
                    eprintln!("wrote {} ({} trajectories)", path.display(), set.len());
                }
                None => out!("{}", String::from_utf8_lossy(&json)),
            }
            Ok(())
        }
    }
}

fn experiment_command(args: ExperimentArgs) -> Result<()> {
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

fn generate_command(args: GenerateArgs) -> Result<()> {
    if args.check {
        if args.name != "lunar_lander" {
            bail!("--check is the LunarLander fidelity check; it needs `generate lunar_lander`");
        }
        let check = mixrank::sim::lunar_lander::check(args.episodes, args.seed);
        out!(
            "{}",
            serde_json::json!({
                "episodes": check.episodes,
                "heuristic_mean_return": check.mean_return,
                "heuristic_success_rate": check.success_rate,
            })
        );
        return Ok(());
    }
    let started = std::time::Instant::now();
    let generated = dataset::bundle::generate(&args.name, args.seed)?;
    let dir = match args.out {
        Some(out) => {
            mixrank::fsutil::check_replaceable_set(&out, args.force)?;
            out
        }
        None => dataset::bundled_dir().join(&args.name),
    };
    // Read back through the one loader before it replaces anything, so what was written is
    // known to load.
    mixrank::fsutil::replace_folder(&dir, |tmp| {
        dataset::bundle::write(tmp, &generated)?;
        dataset::load_path(tmp)?.motion()?;
        Ok(())
    })?;
    let set = dataset::load_path(&dir)?;
    eprintln!(
        "wrote {} ({} trajectories) in {:.1} s",
        dir.display(),
        set.len(),
        started.elapsed().as_secs_f64()
    );
    Ok(())
}

fn import_command(args: ImportArgs) -> Result<()> {
    use mixrank::import;
    let started = std::time::Instant::now();
    // Before the reading, which can take a while.
    mixrank::fsutil::check_names_a_folder(&args.out)?;
    let imported = match args.format {
        ImportFormat::Lerobot => {
            if args.fps.is_some() {
                bail!("--fps is for Minari; a LeRobot dataset has its own rate in meta/info.json");
            }
            import::lerobot::read(&args.path, args.episodes.as_ref())?
        }
        ImportFormat::Minari => import::minari::read(&args.path, args.episodes.as_ref(), args.fps)?,
    };
    let read_s = started.elapsed().as_secs_f64();
    let summary = import::write_set(imported, args.spec.as_deref(), &args.out, args.force)?;
    for note in &summary.notes {
        eprintln!("note: {}", mixrank::text::escape_control(note));
    }
    eprintln!(
        "wrote {} ({} trajectories, {}) in {:.2} s (reading {:.2} s)\n\
         features from {}: edit it and run `mixrank features --dataset {}` to recompute\n\
         next: mixrank annotate --dataset {}{}",
        summary.out.display(),
        summary.trajectories,
        mixrank::text::count(summary.feature_names.len(), "feature"),
        started.elapsed().as_secs_f64(),
        read_s,
        summary.spec.display(),
        mixrank::text::shell_word(&dataset_arg(&summary.out)),
        mixrank::text::shell_word(&dataset_arg(&summary.out)),
        // A query of the default 6 needs 6 trajectories.
        if summary.trajectories < 6 {
            format!(" --query-size {}", summary.trajectories)
        } else {
            String::new()
        },
    );
    Ok(())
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

fn fit_command(args: FitArgs) -> Result<()> {
    use mixrank::fit::{fit, modes_posterior, AutoModesConfig, FitConfig, PoolModel};
    use mixrank::session::{SessionEngines, SessionStore};
    if let Some(out) = &args.out {
        check_writable_file(out)?;
        check_not_an_input("--out", out, &args.sessions)?;
    }
    // Each session is one annotator: the same file twice would count one person twice.
    // A file is known by its device and inode, so hard links and symbolic links are caught.
    let mut seen = std::collections::HashMap::new();
    for p in &args.sessions {
        use std::os::unix::fs::MetadataExt;
        let key = std::fs::metadata(p)
            .map(|m| (m.dev(), m.ino(), std::path::PathBuf::new()))
            .unwrap_or_else(|_| (0, 0, p.clone()));
        if let Some(earlier) = seen.insert(key, p) {
            bail!(
                "{} and {} are the same session file: each session counts as one annotator",
                earlier.display(),
                p.display()
            );
        }
    }
    let files = args
        .sessions
        .iter()
        .map(|p| SessionStore::read(p).map(|f| (p.clone(), f)))
        .collect::<mixrank::Result<Vec<_>>>()?;
    for (path, file) in &files {
        if let Some(holder) = SessionStore::held_elsewhere(path) {
            eprintln!(
                "note: {} is open in mixrank annotate ({holder}): fitting the {} saved so far",
                path.display(),
                mixrank::text::count(file.queries.len(), "query")
            );
        }
    }
    // A copy of a session, resumed or not, is a second path to the same annotator: created at
    // the same moment with the same seed, and the same answers from the first on (a copy
    // resumed apart, from a backup or by two people, differs only after them).
    for (i, (a_path, a)) in files.iter().enumerate() {
        for (b_path, b) in &files[i + 1..] {
            let shared = a
                .queries
                .iter()
                .zip(&b.queries)
                .take_while(|(x, y)| x == y)
                .count();
            if shared > 0 && (&a.created, a.config.seed) == (&b.created, b.config.seed) {
                let how = if shared == a.queries.len().min(b.queries.len()) {
                    "hold the same answers, query by query, as far as both go".to_string()
                } else {
                    format!(
                        "share their first {} (then differ)",
                        mixrank::text::count(shared, "answer")
                    )
                };
                bail!(
                    "{} and {} {how}, and began as one session (created {}, seed {}): a copy \
                     of one session counts one annotator twice",
                    a_path.display(),
                    b_path.display(),
                    a.created,
                    a.config.seed
                );
            }
        }
    }
    let (first_path, first) = &files[0];
    for (path, file) in &files[1..] {
        if file.dataset.name != first.dataset.name
            || file.dataset.content_hash != first.dataset.content_hash
        {
            if file.dataset.name == first.dataset.name {
                bail!(
                    "{} and {} are sessions of set `{}` on two versions of its features: fit \
                     pools sessions of one set (`mixrank rebase --sessions FILE...` moves \
                     sessions onto the set's current features)",
                    first_path.display(),
                    path.display(),
                    file.dataset.name,
                );
            }
            bail!(
                "{} is a session of set `{}` and {} of set `{}`: fit pools sessions of one set",
                first_path.display(),
                first.dataset.name,
                path.display(),
                file.dataset.name,
            );
        }
    }
    // Every session names the same set, but maybe at different places (made on different
    // machines): the first place that loads serves them all.
    let set = files
        .iter()
        .find_map(|(path, file)| mixrank::session::load_dataset_for(path, file, None).ok())
        .map_or_else(
            || {
                mixrank::session::load_dataset_for(first_path, first, None)
                    .map_err(|e| where_is_the_set(e, first_path, false, false))
            },
            Ok,
        )?;
    let set = Arc::new(set);
    let mut annotators = Vec::with_capacity(files.len());
    for (path, file) in &files {
        file.check_against(path, &set)?;
        let learner = SessionEngines::new(set.clone(), file.config.clone())?;
        let answers = file
            .queries
            .iter()
            .map(|q| learner.answer_of(q))
            .collect::<mixrank::Result<Vec<_>>>()
            .with_context(|| format!("reading the answers of {}", path.display()))?;
        annotators.push(answers);
    }
    if annotators.iter().flatten().all(|a| a.ranking.is_empty()) {
        let names: Vec<String> = files.iter().map(|(p, _)| p.display().to_string()).collect();
        bail!(
            "{}: {} no ranking to learn from (only skipped queries, or none)",
            names.join(", "),
            if names.len() == 1 { "holds" } else { "hold" }
        );
    }
    let features = set.features(&first.standardizer);
    let model = match args.model {
        FitModel::Annotator => PoolModel::PerAnnotator,
        FitModel::Ranking => PoolModel::PerRanking,
    };
    let started = std::time::Instant::now();
    args.auto
        .check_used(args.modes == Modes::Auto)
        .map_err(anyhow::Error::msg)?;
    let (modes, modes_in_use) = match args.modes {
        Modes::Fixed(m) => (m, None),
        Modes::Auto => {
            let auto = AutoModesConfig {
                max_modes: args.auto.max_modes,
                sparse: args.auto.sparse(),
                ..AutoModesConfig::default()
            };
            let posterior = modes_posterior(
                &features,
                &annotators,
                model,
                &FitConfig::default().prior,
                &auto,
                args.seed,
            )?;
            let m = mixrank::inference::most_probable_modes(&posterior);
            let shares: Vec<String> = posterior
                .iter()
                .enumerate()
                .map(|(m, p)| format!("{}: {p:.2}", m + 1))
                .collect();
            out!(
                "modes in use (posterior, up to {}): {} → fitting M = {m}",
                args.auto.max_modes,
                shares.join(", ")
            );
            (m, Some(posterior))
        }
    };
    let config = FitConfig {
        modes,
        model,
        restarts: args.restarts,
        seed: args.seed,
        ..FitConfig::default()
    };
    let result = fit(&features, &annotators, &config)?;
    out!(
        "{} session{} of `{}`, {} rankings, M = {}, {}: fitted in {:.2} s",
        files.len(),
        if files.len() == 1 { "" } else { "s" },
        set.name,
        result.rankings.iter().sum::<usize>(),
        modes,
        match config.model {
            PoolModel::PerAnnotator => "one mode per annotator",
            PoolModel::PerRanking => "each ranking its own mode",
        },
        started.elapsed().as_secs_f64()
    );
    let names = &set.feature_names;
    let with_rankings = result.rankings.iter().filter(|&&n| n > 0).count();
    if model == PoolModel::PerAnnotator && with_rankings < modes {
        // One mode per annotator: fewer annotators than modes leave modes empty.
        out!(
            "note: {with_rankings} session{} with rankings can fill at most {with_rankings} of \
             the M = {modes} modes when each annotator has one mode; --modes {} fits just those, \
             --model ranking lets each ranking draw its mode",
            if with_rankings == 1 { "" } else { "s" },
            with_rankings.max(1)
        );
    }
    for m in 0..result.params.modes() {
        // The sessions' share of this mode: none means its weights are only the prior's.
        let share: f64 = result.responsibilities.iter().map(|r| r[m]).sum();
        if share < 0.005 && result.params.alpha[m] < 0.005 {
            out!(
                "mode {}: α = {:.2}; empty, no session's rankings come from it",
                m + 1,
                result.params.alpha[m]
            );
            continue;
        }
        let omega = result.params.omega(m);
        let mut order: Vec<usize> = (0..omega.len()).collect();
        order.sort_by(|&a, &b| omega[b].abs().total_cmp(&omega[a].abs()));
        let strongest: Vec<String> = order
            .iter()
            .take(3)
            .map(|&f| format!("{:+.2} {}", omega[f], names[f]))
            .collect();
        out!(
            "mode {}: α = {:.2}; strongest weights {}",
            m + 1,
            result.params.alpha[m],
            strongest.join(", ")
        );
    }
    for ((path, _), (r, n)) in files
        .iter()
        .zip(result.responsibilities.iter().zip(&result.rankings))
    {
        let (m, p) = r
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.total_cmp(b.1))
            .map(|(m, p)| (m, *p))
            .unwrap_or((0, 0.0));
        if *n == 0 {
            // Only skipped queries: the answers say nothing of this annotator's mode.
            out!("{}: no rankings, no mode", path.display());
        } else {
            out!(
                "{}: mode {} with p = {p:.2} ({n} ranking{})",
                path.display(),
                m + 1,
                if *n == 1 { "" } else { "s" }
            );
        }
    }
    if let Some(out) = &args.out {
        let mode_docs: Vec<serde_json::Value> = (0..result.params.modes())
            .map(|m| {
                let w: serde_json::Map<String, serde_json::Value> = names
                    .iter()
                    .zip(result.params.omega(m))
                    .map(|(k, v)| (k.clone(), serde_json::json!(v)))
                    .collect();
                serde_json::json!({"alpha": result.params.alpha[m], "omega": w})
            })
            .collect();
        // Which state of each session was pooled: when it began, how many queries it held, and
        // the hash of its bytes (a session may go on after the fit).
        let sessions = files
            .iter()
            .zip(result.responsibilities.iter().zip(&result.rankings))
            .map(|((path, file), (r, n))| {
                Ok(serde_json::json!({
                    "session": path.display().to_string(),
                    "created": file.created,
                    "seed": file.config.seed,
                    "queries": file.queries.len(),
                    "sha256": mixrank::experiment::paper::session_file_hash(path)?,
                    "rankings": n,
                    "responsibilities": r,
                }))
            })
            .collect::<mixrank::Result<Vec<serde_json::Value>>>()?;
        let mut doc = serde_json::json!({
            "format": "mixrank-pooled-model",
            "version": 1,
            "dataset": first.dataset,
            "feature_names": names,
            "model": config.model,
            "ln_posterior": result.ln_posterior,
            "modes": mode_docs,
            "sessions": sessions,
        });
        if let Some(posterior) = &modes_in_use {
            doc["modes_posterior"] = serde_json::json!(posterior);
        }
        let mut bytes = serde_json::to_vec_pretty(&doc)?;
        bytes.push(b'\n');
        write_atomic(out, &bytes)?;
        eprintln!("wrote {}", out.display());
    }
    Ok(())
}

fn features_command(mut args: FeaturesArgs) -> Result<()> {
    // A bundled set may be named like everywhere else (`--dataset reach`), by the same rule.
    if let Some(bundled) = dataset::bundled_folder(&args.dataset.to_string_lossy())? {
        args.dataset = bundled;
    }
    let spec_path = args
        .spec
        .clone()
        .unwrap_or_else(|| args.dataset.join(dataset::feature_spec::SPEC_FILE));
    if !spec_path.is_file() {
        if args.spec.is_some() {
            bail!(
                "{}: the feature spec given by --spec is not a file",
                spec_path.display()
            );
        }
        bail!(
            "{}: no feature spec (pass --spec FILE; the README's \"Your own data\" documents the format)",
            spec_path.display()
        );
    }
    let recomputed = dataset::feature_spec::recompute(&args.dataset, &spec_path)?;
    let spec = &recomputed.spec;
    let spec_dir = spec_path.parent().unwrap_or(std::path::Path::new("."));
    // What the table was computed from: the spec and the CSV of extra columns it names.
    let mut inputs = vec![spec_path.clone()];
    inputs.extend(
        spec.extra_columns
            .as_ref()
            .map(|p| dataset::generic::media_path(spec_dir, p)),
    );
    let table = &recomputed.set;
    for note in &recomputed.notes {
        eprintln!("note: {}", mixrank::text::escape_control(note));
    }
    match &args.out {
        Some(out) => {
            if !out.extension().is_some_and(|e| e == "csv" || e == "json") {
                bail!(
                    "{}: --out writes a feature table as TABLE.json or TABLE.csv; name a file \
                     ending in one of those",
                    out.display()
                );
            }
            refuse_writing_over_the_set("--out", out, &args.dataset)?;
            check_not_an_input("--out", out, &inputs)?;
            let bytes = if out.extension().is_some_and(|e| e == "csv") {
                table.to_csv().into_bytes()
            } else {
                let mut v = serde_json::to_vec_pretty(&table.to_json())?;
                v.push(b'\n');
                v
            };
            check_writable_file(out)?;
            write_atomic(out, &bytes)?;
            eprintln!(
                "wrote {} ({} trajectories, {})",
                out.display(),
                table.len(),
                mixrank::text::count(table.dim(), "feature")
            );
        }
        None => {
            // The set's own spec is the one its table came from: settled (its CSV copied
            // beside the set, which may refuse) before anything of the set is replaced.
            let own = args.dataset.join(dataset::feature_spec::SPEC_FILE);
            let same = std::fs::canonicalize(&spec_path).ok() == std::fs::canonicalize(&own).ok();
            // Table, manifest, spec and CSV change together: a kill or a full disk midway
            // leaves the set as it was, never a table that its manifest does not describe.
            mixrank::fsutil::update_folder(&args.dataset, |copy| {
                let settled = if same {
                    None
                } else {
                    Some(spec.settle_into(spec_dir, copy)?)
                };
                dataset::bundle::write_table(copy, table, &recomputed.notes)?;
                if let Some(settled) = settled {
                    write_atomic(
                        &copy.join(dataset::feature_spec::SPEC_FILE),
                        settled.to_toml()?.as_bytes(),
                    )?;
                }
                Ok(())
            })?;
            if table.content_hash() != recomputed.previous_hash {
                eprintln!(
                    "note: the features changed, so sessions recorded on this set before now \
                     are refused with it until moved onto the new features: `mixrank rebase \
                     --sessions FILE...`"
                );
            }
            eprintln!(
                "updated {} ({} trajectories, {} from {})",
                args.dataset.display(),
                table.len(),
                mixrank::text::count(table.dim(), "feature"),
                spec_path.display()
            );
        }
    }
    Ok(())
}

fn record_command(args: RecordArgs) -> Result<()> {
    use mixrank::viz::{self, OpenOutcome, Recorder};
    if let Some(out) = &args.out {
        // The viewer opens a recording by its name's ending.
        if out.extension().is_none_or(|e| e != "rrd") {
            bail!(
                "{}: --out writes a Rerun recording, which the viewer opens as FILE.rrd; name a \
                 file ending in .rrd",
                out.display()
            );
        }
        check_writable_file(out)?;
    }
    let set = Arc::new(dataset::load(&args.set.dataset)?);
    if let Some(out) = &args.out {
        refuse_writing_over_the_set("--out", out, &set.source)?;
    }
    let loaded = std::time::Instant::now();
    let recorder = Recorder::new(set, args.cache_dir.clone())?;
    let motion_s = loaded.elapsed().as_secs_f64();
    let started = std::time::Instant::now();
    let (recording, cached, what) = match (&args.id, &args.query) {
        (Some(id), None) => {
            let cached = recorder.trajectory_cache_path(id)?.is_file();
            (
                recorder.record_trajectory(id)?,
                cached,
                format!("trajectory `{id}`"),
            )
        }
        (None, Some(ids)) => {
            let ids: Vec<String> = ids.iter().map(|s| s.trim().to_string()).collect();
            if ids.iter().any(String::is_empty) {
                // `a,,b` is a typo, not a query of two.
                bail!(
                    "--query {}: an id is empty; give ids separated by single commas",
                    ids.join(",")
                );
            }
            let cached = recorder.query_cache_path(&ids)?.is_file();
            let what = format!("query of {} ({})", ids.len(), ids.join(", "));
            (recorder.record_query(&ids)?, cached, what)
        }
        _ => bail!("give exactly one of --id or --query"),
    };
    let made_ms = started.elapsed().as_secs_f64() * 1e3;
    if let Some(note) = &recording.note {
        eprintln!("note: {}", mixrank::text::escape_control(note));
    }
    let path = match &args.out {
        Some(out) => {
            let bytes = std::fs::read(&recording.path)
                .with_context(|| format!("cannot read {}", recording.path.display()))?;
            write_atomic(out, &bytes)?;
            out.clone()
        }
        None => recording.path.clone(),
    };
    let text = mixrank::text::escape_control(&path.display().to_string()).into_owned();
    let shown = if viz::terminal_supports_hyperlinks() {
        viz::hyperlink(&path, &text)
    } else {
        text
    };
    let how = if cached {
        format!("reused from the cache in {made_ms:.0} ms")
    } else {
        format!("made in {made_ms:.0} ms")
    };
    // Written as it is: a hyperlink is an escape sequence (the path was escaped inside it).
    {
        use std::io::Write as _;
        writeln!(std::io::stdout().lock(), "{shown}")?;
    }
    eprintln!(
        "{} of `{}`: {how} (set and motion loaded in {motion_s:.2} s)",
        mixrank::text::escape_control(&what),
        mixrank::text::escape_control(&recorder.dataset().name)
    );
    if args.open {
        match viz::open_in_viewer(&path) {
            OpenOutcome::Spawned { pid } => eprintln!("opened in the Rerun viewer (pid {pid})"),
            OpenOutcome::SentToRunningViewer => {
                eprintln!("sent to the Rerun viewer already running")
            }
            OpenOutcome::NoViewer { message } => eprintln!("{message}"),
        }
    }
    Ok(())
}

/// A statistic in an 11-character column: four decimals, or scientific notation where that
/// would not fit.
fn table_number(v: f64) -> String {
    let fixed = format!("{v:.4}");
    if fixed.len() <= 11 {
        fixed
    } else {
        format!("{v:.4e}")
    }
}

/// The text of `mixrank datasets show`.
pub fn describe(set: &Dataset) -> String {
    use std::fmt::Write as _;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{} ({} items, {})",
        set.name,
        set.len(),
        mixrank::text::count(set.dim(), "feature")
    );
    let _ = writeln!(s, "source: {}", set.source.display());
    if !set.description.is_empty() {
        let _ = writeln!(s, "\n{}", set.description.trim_end());
    }
    if !set.instructions.is_empty() {
        let _ = writeln!(s, "\ninstructions:");
        for i in &set.instructions {
            let _ = writeln!(s, "  {:>4.0}%  {}", i.probability * 100.0, i.text);
        }
    }
    // The name column fits the longest name (imported names such as
    // `observation.state.shoulder.final` run long), so the numbers stay in line; a name longer
    // than any screen is printed whole and pushes its own line's numbers along.
    let width = set
        .feature_names
        .iter()
        .map(|n| mixrank::text::escape_control(n).chars().count())
        .max()
        .unwrap_or(0)
        .clamp(26, 96);
    let _ = writeln!(
        s,
        "\n{:<width$} {:>11} {:>11} {:>11} {:>11} {:>11}",
        "feature", "mean", "std", "min", "median", "max"
    );
    // The model's own statistics, which stay finite for values near the largest double; the
    // table gives the sample standard deviation (the model z-scores by the population one).
    let stats = set.standardizer();
    let n = set.len() as f64;
    let sample = if n > 1.0 { (n / (n - 1.0)).sqrt() } else { 0.0 };
    for (f, name) in set.feature_names.iter().enumerate() {
        let col: Vec<f64> = set.trajectories.iter().map(|t| t.features[f]).collect();
        let name = mixrank::text::escape_control(name);
        let _ = writeln!(
            s,
            "{:<width$} {:>11} {:>11} {:>11} {:>11} {:>11}",
            name,
            table_number(stats.mean[f]),
            table_number(stats.std[f] * sample),
            table_number(quantile(&col, 0.0)),
            table_number(quantile(&col, 0.5)),
            table_number(quantile(&col, 1.0))
        );
    }
    let motion = match &set.motion_path {
        Some(p) => format!("motion: {}", p.display()),
        None => "motion: none (items can be shown as points only)".into(),
    };
    let _ = writeln!(s, "\n{motion}");
    s
}
