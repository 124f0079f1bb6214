//! `annotate`, `export` and `report`: the annotation session commands.

use std::path::Path;
use std::sync::atomic::AtomicBool;
use std::sync::mpsc;
use std::sync::Arc;

use anyhow::{bail, Context as _, Result};
use ratatui::backend::CrosstermBackend;
use ratatui::Terminal;
use serde_json::{json, Value};

use crate::cli::{AnnotateArgs, ExportArgs, ReportArgs};
use crate::dataset::{self, Dataset};
use crate::engine::EngineConfig;
use crate::fsutil::write_atomic;
use crate::query::Method;
use crate::session::{
    default_session_path, load_dataset_for, study, Learner, Role, SessionConfig, SessionFile,
    SessionStore,
};
use crate::tui::terminal::{install_panic_hook, restore_stdout, Crossterm, TerminalGuard};
use crate::tui::{
    self, App, ChannelEvents, Context, Event, NoReplay, Replay, SessionInfo, VizReplay,
};
use crate::viz::Recorder;
use crate::worker::Worker;
use crate::{rng, Error};

/// The most items per query: one digit key per item.
const MAX_QUERY_SIZE: usize = 9;

/// Opens (resumes or creates) the session the flags name, without touching the terminal.
pub fn open_session(args: &AnnotateArgs) -> Result<(SessionStore, Arc<Dataset>)> {
    let method = args
        .method
        .as_deref()
        .map(str::parse::<Method>)
        .transpose()?;
    if let Some(path) = args.session.as_ref().filter(|p| p.exists()) {
        let file = SessionStore::read(path)?;
        check_flags(path, &file, args, method)?;
        let set = load_dataset_for(&file, args.dataset.as_deref()).with_context(|| {
            format!(
                "cannot load the set of session {} (stored source `{}`; pass --dataset)",
                path.display(),
                file.dataset.source
            )
        })?;
        let store = SessionStore::open(path, &set)?;
        return Ok((store, Arc::new(set)));
    }
    let spec = args
        .dataset
        .clone()
        .unwrap_or_else(|| "lunar_lander".into());
    let set = dataset::load(&spec)?;
    let engine = EngineConfig {
        modes: args.modes.unwrap_or(2),
        query_size: args.query_size.unwrap_or(6),
        ..Default::default()
    };
    if engine.query_size > MAX_QUERY_SIZE {
        bail!(
            "--query-size {} is more than {MAX_QUERY_SIZE}: each item is picked with one digit key",
            engine.query_size
        );
    }
    for warning in engine.validate(set.len())? {
        eprintln!("{warning}");
    }
    let seed = args.seed.unwrap_or_else(|| {
        std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_nanos() as u64)
    });
    let config = SessionConfig {
        method: method.unwrap_or(Method::InfoGain),
        study: args.study,
        seed,
        engine,
    };
    // A bundled set is stored by name so the session resumes from any checkout.
    let source = if dataset::bundled_names().contains(&spec) {
        spec.clone()
    } else {
        std::fs::canonicalize(&spec)
            .map(|p| p.to_string_lossy().into_owned())
            .unwrap_or(spec.clone())
    };
    let path = match &args.session {
        Some(p) => p.clone(),
        None => default_session_path(&args.sessions_dir),
    };
    let store = SessionStore::create(&path, &set, &source, config)?;
    Ok((store, Arc::new(set)))
}

/// On resume the stored configuration wins; a flag that disagrees with it is an error.
fn check_flags(
    path: &Path,
    file: &SessionFile,
    args: &AnnotateArgs,
    method: Option<Method>,
) -> Result<()> {
    let c = &file.config;
    let mut conflicts = Vec::new();
    if let Some(m) = method.filter(|m| *m != c.method) {
        conflicts.push(format!("--method {m} (the session uses {})", c.method));
    }
    if args.study && !c.study {
        conflicts.push("--study (the session is not a study session)".to_string());
    }
    if let Some(m) = args.modes.filter(|m| *m != c.engine.modes) {
        conflicts.push(format!("--modes {m} (the session uses {})", c.engine.modes));
    }
    if let Some(k) = args.query_size.filter(|k| *k != c.engine.query_size) {
        conflicts.push(format!(
            "--query-size {k} (the session uses {})",
            c.engine.query_size
        ));
    }
    if let Some(s) = args.seed.filter(|s| *s != c.seed) {
        conflicts.push(format!("--seed {s} (the session uses {})", c.seed));
    }
    if !conflicts.is_empty() {
        bail!(
            "{}: resuming keeps the stored configuration, but these flags conflict with it: {}. \
             Drop them to resume, or start a new session without --session.",
            path.display(),
            conflicts.join("; ")
        );
    }
    Ok(())
}

/// The header facts of a session.
pub fn session_info(store: &SessionStore, learner: &Learner) -> SessionInfo {
    let c = &store.file().config;
    SessionInfo {
        dataset: store.file().dataset.name.clone(),
        session_path: store.path().display().to_string(),
        method: c.method,
        study: c.study,
        total: learner.total(),
        query_size: c.engine.query_size,
    }
}

/// An app showing the state of a session that has `answers` answers.
pub fn app_for(store: &SessionStore, learner: &Learner) -> App {
    let mut app = App::new(
        session_info(store, learner),
        learner.dataset().clone(),
        learner.features().clone(),
    );
    app.answers = store.file().queries.len();
    app.information = store
        .file()
        .queries
        .iter()
        .map(|q| q.information.unwrap_or(0.0).max(0.0))
        .collect();
    app
}

pub(crate) fn annotate_command(args: AnnotateArgs) -> Result<()> {
    let (mut store, set) = open_session(&args)?;
    let set_for_replay = Arc::clone(&set);
    let learner = Learner::from_file(set, store.file())
        .with_context(|| format!("cannot rebuild the learner of {}", store.path().display()))?;
    let answers: Vec<(Role, _)> = learner.answers().to_vec();
    let mut app = app_for(&store, &learner);
    app.hyperlinks = crate::viz::terminal_supports_hyperlinks();
    let (tx, rx) = mpsc::channel();
    let notify_tx = tx.clone();
    let mut worker = Worker::spawn(learner, move |e| {
        let _ = notify_tx.send(Event::Worker(e));
    })
    .context("cannot start the worker thread")?;
    let replay: Arc<dyn Replay> = match Recorder::new(set_for_replay, None) {
        Ok(recorder) => Arc::new(VizReplay::new(recorder)),
        Err(e) => {
            eprintln!("note: replay is off: {e}");
            Arc::new(NoReplay)
        }
    };
    let result = {
        install_panic_hook(|| {
            let _ = restore_stdout();
        });
        let guard =
            TerminalGuard::enter(Crossterm).context("annotate needs an interactive terminal")?;
        let stop = Arc::new(AtomicBool::new(false));
        let input = tui::event::spawn_input(tx.clone(), stop.clone())
            .context("cannot start the input thread")?;
        let result = (|| -> std::io::Result<()> {
            let mut terminal = Terminal::new(CrosstermBackend::new(std::io::stdout()))?;
            terminal.clear()?;
            let mut events = ChannelEvents::new(rx);
            let mut ctx = Context {
                store: &mut store,
                answers,
                jobs: &mut worker,
                replay,
                events: tx,
            };
            tui::run(&mut terminal, &mut app, &mut events, &mut ctx)
        })();
        stop.store(true, std::sync::atomic::Ordering::SeqCst);
        let _ = input.join();
        let left = guard.leave();
        result.and(left)
    };
    // Cancels work in progress and joins the thread (at most one stage).
    worker.cancel();
    drop(worker);
    result.context("the terminal interface failed")?;
    let n = store.file().queries.len();
    println!("session saved: {} ({n} rankings)", store.path().display());
    println!(
        "resume with:   mixrank annotate --session {}",
        store.path().display()
    );
    println!(
        "export with:   mixrank export --session {}",
        store.path().display()
    );
    if store.file().study_result.is_some() {
        println!(
            "study result:  mixrank report --session {}",
            store.path().display()
        );
    }
    Ok(())
}

/// Reads a session and the set it refers to, checked.
fn read_checked(path: &Path) -> Result<(SessionStore, Arc<Dataset>)> {
    let file = SessionStore::read(path)?;
    let set = load_dataset_for(&file, None).with_context(|| {
        format!(
            "cannot load set `{}` of session {}",
            file.dataset.source,
            path.display()
        )
    })?;
    let store = SessionStore::open(path, &set)?;
    Ok((store, Arc::new(set)))
}

/// The learned model of a session as JSON (see `mixrank export`).
pub fn export_json(store: &SessionStore, set: Arc<Dataset>) -> crate::Result<Value> {
    let file = store.file();
    let learner = Learner::from_file(set.clone(), file)?;
    let names = &set.feature_names;
    let n = file.queries.len();
    let mut models = Vec::new();
    let engines: Vec<(Role, Method)> = learner.engines().map(|(r, m, _)| (r, m)).collect();
    for (role, method) in engines {
        // The posterior the session's next step would sample, from the same stream.
        let mut rng = rng::derive(file.config.seed, n as u64);
        let mut engine = learner
            .engines()
            .find(|(r, _, _)| *r == role)
            .map(|(_, _, e)| e.clone())
            .ok_or_else(|| Error::param("session", "no learner"))?;
        let posterior = engine.update_posterior(&mut rng).clone();
        let map = engine.map();
        let mode_json = |alpha: f64, omega: &[f64]| {
            let w: serde_json::Map<String, Value> = names
                .iter()
                .zip(omega)
                .map(|(k, v)| (k.clone(), json!(v)))
                .collect();
            json!({ "alpha": alpha, "omega": w })
        };
        models.push(json!({
            "learner": role,
            "method": method,
            "answers": engine.answers().len(),
            "map": map.as_ref().map(|(p, ln)| json!({
                "ln_posterior": ln,
                "modes": (0..p.modes()).map(|m| mode_json(p.alpha[m], p.omega(m))).collect::<Vec<_>>(),
            })),
            "posterior_samples": posterior.samples.iter().zip(&posterior.ln_posterior).map(|(s, ln)| json!({
                "ln_posterior": ln,
                "alpha": s.alpha,
                "omega": (0..s.modes()).map(|m| s.omega(m).to_vec()).collect::<Vec<_>>(),
            })).collect::<Vec<_>>(),
            "acceptance": posterior.acceptance,
        }));
    }
    Ok(json!({
        "format": "mixrank-model",
        "version": 1,
        "session": store.path().display().to_string(),
        "dataset": file.dataset,
        "feature_names": names,
        "standardizer": file.standardizer,
        "config": file.config,
        "models": models,
        "queries": file.queries,
        "study_result": file.study_result,
    }))
}

pub(crate) fn export_command(args: ExportArgs) -> Result<()> {
    let (store, set) = read_checked(&args.session)?;
    let value = export_json(&store, set)?;
    let bytes = serde_json::to_vec_pretty(&value)?;
    match &args.out {
        Some(out) => {
            write_atomic(out, &bytes)?;
            eprintln!(
                "wrote {} ({} queries)",
                out.display(),
                store.file().queries.len()
            );
        }
        None => println!("{}", String::from_utf8_lossy(&bytes)),
    }
    Ok(())
}

pub(crate) fn report_command(args: ReportArgs) -> Result<()> {
    let (mut store, set) = read_checked(&args.session)?;
    let file = store.file().clone();
    if !file.config.study {
        bail!(
            "{} is not a study session (start one with `mixrank annotate --study`)",
            args.session.display()
        );
    }
    let result = match file.study_result.clone() {
        Some(r) => r,
        None => {
            let learner = Learner::from_file(set, &file)?;
            let total = learner.total().unwrap_or(0);
            if !learner.is_complete() {
                bail!(
                    "{}: the study is not complete: {} of {total} queries answered; resume it with \
                     `mixrank annotate --session {}`",
                    args.session.display(),
                    file.queries.len(),
                    args.session.display()
                );
            }
            let r = learner
                .study_result(&|| false)?
                .context("the study evaluation did not run")?;
            store.set_study_result(r.clone())?;
            r
        }
    };
    print!("{}", study::table(&result));
    if let Some(path) = &args.plot {
        let note = study::plot(&result, path)?;
        eprintln!("wrote {}", path.display());
        if let Some(note) = note {
            eprintln!("{note}");
        }
    }
    Ok(())
}
