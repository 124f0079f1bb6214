//! `annotate`, `export`, `report` and `rebase`: the annotation session commands.

use std::path::Path;
use std::sync::atomic::{AtomicBool, AtomicI32, Ordering};

use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
use signal_hook::iterator::Signals;
use std::sync::mpsc;
use std::sync::Arc;

use anyhow::{bail, Context as _, Result};
use ratatui::backend::CrosstermBackend;
use ratatui::Terminal;

use crate::cli::{AnnotateArgs, ExportArgs, LearnerFlags, Modes, ReportArgs};
use mixrank::dataset::{self, Dataset};
use mixrank::fsutil::{check_not_an_input, check_writable_file, write_atomic};
use mixrank::query::Method;
use mixrank::session::{
    self, default_session_path, load_dataset_for, report, Rebased, Role, SessionConfig,
    SessionEngines, SessionFile, SessionStore,
};
use mixrank::tui::terminal::{install_panic_hook, restore_stdout, Crossterm, TerminalGuard};
use mixrank::tui::{self, App, ChannelEvents, Context, Event, NoReplay, Replay, VizReplay};
use mixrank::viz::Recorder;
use mixrank::worker::Worker;

/// Opens (resumes or creates) the session the flags name, without touching the terminal.
pub fn open_session(args: &AnnotateArgs) -> Result<(SessionStore, Arc<Dataset>)> {
    refuse_method_with_study(args)?;
    if let Some(path) = args.session.as_ref().filter(|p| p.exists()) {
        let file = SessionStore::read(path)?;
        refuse_read_only(path)?;
        check_resume_flags(path, &file, args)?;
        check_stop_below(args, file.config.study, file.config.method)
            .with_context(|| format!("cannot resume {}", path.display()))?;
        let set = load_dataset_for(path, &file, args.dataset.as_deref())
            .map_err(|e| super::where_is_the_set(e, path, args.dataset.is_some(), true))?;
        let store = SessionStore::open(path, &set)?;
        return Ok((store, Arc::new(set)));
    }
    let (spec, set) = match &args.dataset {
        Some(spec) => (spec.clone(), dataset::load(spec)?),
        // The default is the bundled set, whatever the working directory holds.
        None => (
            "lunar_lander".to_string(),
            dataset::load_bundled("lunar_lander")?,
        ),
    };
    let paper = LearnerFlags::default();
    let sampler = args.sampler.unwrap_or(paper.sampler);
    if args.modes == Some(Modes::Auto) {
        super::refuse_sampler_with_auto_modes(sampler)?;
    }
    check_new_session_flags(args)?;
    let engine = args.modes.unwrap_or(Modes::Fixed(2)).learner(
        &args.auto,
        &LearnerFlags {
            query_size: args.query_size.unwrap_or(paper.query_size),
            sampler,
            warm_start: args.warm_start,
            first_query: args.first_query.unwrap_or(paper.first_query),
            ..paper
        },
    );
    let shown = set.source.display().to_string();
    for warning in engine
        .validate(set.len())
        .with_context(|| format!("cannot annotate {shown}"))?
    {
        eprintln!("{warning}");
    }
    if args.study {
        // A set with too few distinct queries would strand the study before its end.
        let too_few = session::protocol::too_few_queries(
            set.len(),
            engine.query_size,
            crate::cli::MAX_QUERY_SIZE,
        );
        if let Some(why) = too_few {
            bail!("cannot run a study on {shown}: {why}");
        }
    }
    let seed = args.seed.unwrap_or_else(|| {
        std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_nanos() as u64)
    });
    let config = SessionConfig {
        method: args.method.unwrap_or(Method::InfoGain),
        study: args.study,
        seed,
        engine,
    };
    let source = session::stored_source(&spec);
    let path = match &args.session {
        Some(p) => p.clone(),
        None => default_session_path(&args.sessions_dir),
    };
    let store = SessionStore::create(&path, &set, &source, config)?;
    Ok((store, Arc::new(set)))
}

/// The checks of a new session's flags that need neither the set nor a terminal, so that a
/// mistake is named before the terminal is asked for.
fn check_new_session_flags(args: &AnnotateArgs) -> Result<()> {
    refuse_method_with_study(args)?;
    if args.modes != Some(Modes::Auto) {
        args.auto.check_used(false).map_err(anyhow::Error::msg)?;
    }
    if args.method == Some(Method::Random)
        && args.first_query == Some(mixrank::query::FirstQuery::Prior)
    {
        // Random queries are drawn, not chosen: the setting would be stored but never used.
        bail!("--first-query prior: random queries are not chosen, so it changes nothing");
    }
    check_stop_below(args, args.study, args.method.unwrap_or(Method::InfoGain))
}

/// A study's queries follow the paper's protocol (information gain and random, shuffled), so a
/// method given beside `--study` would be stored without being used.
fn refuse_method_with_study(args: &AnnotateArgs) -> Result<()> {
    if args.study && args.method.is_some() {
        bail!(
            "--study asks information-gain and random queries by the paper's protocol: drop \
             --method"
        );
    }
    Ok(())
}

/// `--stop-below` ends a session whose information-gain search finds too little to ask: a study
/// asks its queries by protocol, and random and volume-removal queries are not chosen for their
/// information, so for them it is refused rather than stopping them early.
fn check_stop_below(args: &AnnotateArgs, study: bool, method: Method) -> Result<()> {
    let Some(t) = args.stop_below else {
        return Ok(());
    };
    if study {
        bail!("--stop-below {t}: a study asks all of its queries by the paper's protocol");
    }
    if method != Method::InfoGain {
        bail!(
            "--stop-below {t}: the stopping rule follows the information of the best query \
             that information gain finds, and this session's queries are {method}"
        );
    }
    Ok(())
}

/// On resume the stored configuration wins; a flag that disagrees with it is an error.
fn check_resume_flags(path: &Path, file: &SessionFile, args: &AnnotateArgs) -> Result<()> {
    let c = &file.config;
    let mut conflicts = Vec::new();
    if let Some(m) = args.method.filter(|m| *m != c.method) {
        conflicts.push(if c.study {
            // A study's learners follow its protocol: saying "uses ig" would misdescribe it.
            format!("--method {m} (a study session asks ig and random queries by its protocol)")
        } else {
            format!("--method {m} (the session uses {})", c.method)
        });
    }
    if args.study && !c.study {
        conflicts.push("--study (the session is not a study session)".to_string());
    }
    // The settings of --modes auto are compared one by one, so the message names the one
    // that differs: (value given, value stored, whether they differ).
    let (auto, stored) = (&args.auto, c.engine.auto_modes);
    let sparse = |value: f64, of: fn(&mixrank::inference::SparseModes) -> f64| {
        (
            value.to_string(),
            stored.map_or(String::new(), |s| of(&s).to_string()),
            stored.is_none_or(|s| of(&s) != value),
        )
    };
    let compared = [
        (
            auto.max_modes.to_string(),
            c.engine.modes.to_string(),
            auto.max_modes != c.engine.modes,
        ),
        sparse(auto.modes_concentration, |s| s.concentration),
        sparse(auto.modes_threshold, |s| s.threshold),
    ];
    for ((flag, typed), (value, stored, differs)) in auto.given().into_iter().zip(compared) {
        if typed && differs {
            conflicts.push(match c.engine.auto_modes {
                Some(_) => format!("{flag} {value} (the session uses {stored})"),
                None => format!(
                    "{flag} {value} (a setting of --modes auto; the session learns M = {})",
                    c.engine.modes
                ),
            });
        }
    }
    if let Some(m) = args.modes {
        let wanted = m.learner(&args.auto, &LearnerFlags::default());
        let stored_auto = c.engine.auto_modes.is_some();
        let differs = match m {
            // Its settings were compared above.
            Modes::Auto => !stored_auto,
            Modes::Fixed(_) => {
                (wanted.modes, wanted.auto_modes) != (c.engine.modes, c.engine.auto_modes)
            }
        };
        if differs {
            conflicts.push(format!(
                "--modes {m} (the session uses {})",
                c.engine.modes_label()
            ));
        }
    }
    if let Some(k) = args.query_size.filter(|k| *k != c.engine.query_size) {
        conflicts.push(format!(
            "--query-size {k} (the session uses {})",
            c.engine.query_size
        ));
    }
    // `--modes auto` runs its own allocation sweeps, whatever sampler its session stores.
    if let Some(s) = args.sampler.filter(|s| *s != c.engine.mh.sampler) {
        if c.engine.auto_modes.is_none() {
            conflicts.push(format!(
                "--sampler {} (the session uses {})",
                s.name(),
                c.engine.mh.sampler.name()
            ));
        } else if !super::auto_modes_runs(s) {
            conflicts.push(format!(
                "--sampler {} (the session learns --modes auto, which runs its own allocation \
                 sweeps)",
                s.name()
            ));
        }
    }
    if args.warm_start && !c.engine.mh.warm_start {
        conflicts.push("--warm-start (the session starts its chains from the prior)".to_string());
    }
    if let Some(f) = args.first_query.filter(|f| *f != c.engine.first_query) {
        conflicts.push(format!(
            "--first-query {} (the session uses {})",
            f.name(),
            c.engine.first_query.name()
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

pub(crate) fn annotate_command(args: AnnotateArgs) -> Result<()> {
    if let Some(t) = args.stop_below.filter(|t| !(t.is_finite() && *t > 0.0)) {
        // Information is never below 0: such a threshold would never stop the session.
        bail!("--stop-below {t}: must be a positive, finite number of nats");
    }
    // A new session is created only where it can be annotated; a stored one is checked first,
    // so a bad file is reported as such (reading it writes nothing).
    let resuming = args.session.as_ref().is_some_and(|p| p.exists());
    if !resuming {
        check_new_session_flags(&args)?;
        require_terminal()?;
    }
    let (mut store, set) = open_session(&args)?;
    let lock = store.lock()?;
    store.keep_lock(lock);
    require_terminal()?;
    for stray in store.remove_stray_temporaries() {
        eprintln!(
            "removed {} (a temporary file of an interrupted save)",
            stray.display()
        );
    }
    let set_for_replay = Arc::clone(&set);
    let learner = SessionEngines::from_file(set, store.file())
        .with_context(|| format!("cannot rebuild the learner of {}", store.path().display()))?;
    let answers: Vec<(Role, _)> = learner.answers().to_vec();
    let mut app = App::for_session(&store, &learner);
    app.hyperlinks = mixrank::viz::terminal_supports_hyperlinks();
    app.stop_below = args.stop_below;
    // A line of what each trajectory did and the motion preview; a motion file that cannot be
    // read only costs them and the replay, and the status line says why from the start.
    match set_for_replay.motion_and_missing() {
        Ok((motion, missing)) => {
            let descriptions =
                mixrank::dataset::describe::describe_with(&set_for_replay, motion.as_ref());
            app.set_descriptions(Arc::new(descriptions));
            app.set_motion(Arc::new(motion));
            // One line: paths are long, and `record` names them.
            let files: std::collections::BTreeSet<&String> = missing.values().flatten().collect();
            if let Some((id, _)) = missing.iter().next() {
                app.status = Some(format!(
                    "{} media file(s) missing; replay goes on without them \
                     (`mixrank record --dataset {} --id {}` names that trajectory's)",
                    files.len(),
                    mixrank::text::shell_word(&super::dataset_arg(&set_for_replay.source)),
                    mixrank::text::shell_word(id)
                ));
            }
        }
        Err(e) => app.status = Some(format!("replay is off: {e}")),
    }
    if app.status.is_none() {
        // Printed before the screen took over, where nobody sees it: say it here too.
        let config = &store.file().config.engine;
        app.status = config.validate(set_for_replay.len())?.into_iter().next();
    }
    if let Some(path) = args
        .session
        .as_ref()
        .filter(|_| !resuming && app.status.is_none())
    {
        // A mistyped path to resume would otherwise start afresh without a word (a warning about
        // the configuration, above, matters more).
        app.status = Some(format!(
            "new session: there was no file at {} (to resume, give an existing session's path)",
            mixrank::text::escape_control(&path.display().to_string())
        ));
    }
    let (tx, rx) = mpsc::channel();
    // SIGTERM, SIGHUP (terminal closed) and SIGINT end the loop like `q`: every answer is
    // already saved, the terminal is restored, and the exit status is 128 + the signal.
    let caught = Arc::new(AtomicI32::new(0));
    let mut signals = Signals::new([SIGTERM, SIGHUP, SIGINT]).context("cannot watch signals")?;
    let signal_handle = signals.handle();
    {
        let (caught, tx) = (Arc::clone(&caught), tx.clone());
        std::thread::Builder::new()
            .name("signals".into())
            .spawn(move || {
                if let Some(signal) = signals.forever().next() {
                    caught.store(signal, Ordering::SeqCst);
                    let _ = tx.send(Event::Closed);
                }
            })
            .context("cannot start the signal thread")?;
    }
    let notify_tx = tx.clone();
    let mut worker = Worker::spawn(learner, move |e| {
        let _ = notify_tx.send(Event::Worker(e));
    })
    .context("cannot start the worker thread")?;
    let replay: Arc<dyn Replay> = match Recorder::new(set_for_replay, None) {
        Ok(recorder) => Arc::new(VizReplay::new(recorder)),
        Err(e) => {
            eprintln!("note: replay is off: {e}");
            Arc::new(NoReplay {
                reason: e.to_string(),
            })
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
        stop.store(true, Ordering::SeqCst);
        // It looks at the flag every 50 ms, unless the terminal is gone and crossterm's poll
        // spins for good: then it is left to end with the process.
        tui::event::join_within(input, std::time::Duration::from_millis(500));
        let left = guard.leave();
        result.and(left)
    };
    // Cancels work in progress and joins the thread (the loops look at the flag often).
    worker.cancel();
    drop(worker);
    signal_handle.close();
    result.context("the terminal interface failed")?;
    let held = store.file().held();
    let mut caught_changed = false;
    if app.unsaved {
        // Said from what the file holds now: the save may have failed because another program
        // wrote it.
        let path = store.path().display();
        let kept = store.kept_aside_path();
        match SessionStore::read(store.path()) {
            Ok(now) if now.queries == store.file().queries => super::out!(
                "NOT saved: the last ranking (its save failed); {path} holds the answers before \
                 it ({held})"
            ),
            Ok(now) if kept.is_file() => super::out!(
                "NOT saved in {path}, which holds what another program wrote there ({}); this \
                 session's answers, the last one too, are in {}",
                now.held(),
                kept.display()
            ),
            Ok(now) => super::out!(
                "NOT saved: the last ranking (its save failed); {path} holds what another \
                 program wrote there ({}), not this session's answers",
                now.held()
            ),
            Err(e) => super::out!("NOT saved: the last ranking (its save failed); {e}"),
        }
    } else if store.changed_on_disk() {
        // Every answer was saved, but another program wrote the file since: what it holds now
        // is not this session's, so this session's answers go beside it.
        let kept = store.keep_aside()?;
        super::out!(
            "{} was changed by another program after the last save; this session's answers \
             ({held}) are kept in {} (rename it to .json to resume it)",
            store.path().display(),
            kept.display()
        );
        caught_changed = true;
    } else {
        super::out!("session saved: {} ({held})", store.path().display());
    }
    if !app.unsaved && !app.picks.is_empty() && app.query.is_some() {
        // Quit, or a signal, with picks of the query on screen: only submitted ones are kept.
        let n = app.picks.len();
        super::out!(
            "not kept: {n} pick{} of the query on screen, never submitted",
            if n == 1 { "" } else { "s" }
        );
    }
    // A finished study asks nothing more: no resume to offer.
    if store.file().study_result.is_none() {
        super::out!(
            "resume with:   mixrank annotate --session {}",
            shell_path(store.path())
        );
    }
    super::out!(
        "export with:   mixrank export --session {}",
        shell_path(store.path())
    );
    if store.file().study_result.is_some() {
        super::out!(
            "study result:  mixrank report --session {}",
            shell_path(store.path())
        );
    }
    match caught.load(Ordering::SeqCst) {
        // A lost ranking is a failure a script can see.
        0 if app.unsaved => bail!(
            "the last ranking is not in {}: its save failed (see above)",
            store.path().display()
        ),
        0 if caught_changed => bail!(
            "{} no longer holds this session's answers (see above)",
            store.path().display()
        ),
        0 => Ok(()),
        signal => {
            // The exit runs no destructors: the lock file goes now.
            store.release_lock();
            std::process::exit(128 + signal)
        }
    }
}

/// Fails, before the terminal is touched, when standard input or output is not a terminal.
fn require_terminal() -> Result<()> {
    use std::io::IsTerminal;
    if !std::io::stdin().is_terminal() || !std::io::stdout().is_terminal() {
        bail!(
            "annotate needs an interactive terminal (standard input and output are not one); \
             nothing was created or changed"
        );
    }
    Ok(())
}

/// A session file without write permission was made read-only on purpose (a finished
/// session kept as it is): resuming would replace it with every new answer, so it is refused.
fn refuse_read_only(path: &Path) -> Result<()> {
    let meta = std::fs::metadata(path)
        .with_context(|| format!("{}: cannot read session", path.display()))?;
    if meta.permissions().readonly() {
        bail!(
            "{}: the session file is read-only, and resuming writes every answer into it; make \
             it writable (chmod u+w) to go on, or resume a copy",
            path.display()
        );
    }
    Ok(())
}

/// Reads a session and the set it refers to, checked.
fn read_checked(path: &Path) -> Result<(SessionStore, Arc<Dataset>)> {
    let file = SessionStore::read(path)?;
    let set = load_dataset_for(path, &file, None)
        .map_err(|e| super::where_is_the_set(e, path, false, false))?;
    let store = SessionStore::open(path, &set)?;
    Ok((store, Arc::new(set)))
}

pub(crate) fn export_command(args: ExportArgs) -> Result<()> {
    if let Some(out) = &args.out {
        check_not_an_input("--out", out, [&args.session])?;
        check_writable_file(out)?;
    }
    let (store, set) = read_checked(&args.session)?;
    if let Some(holder) = SessionStore::held_elsewhere(store.path()) {
        eprintln!(
            "note: {} is open in mixrank annotate ({holder}): exporting the {} saved so far",
            store.path().display(),
            mixrank::text::count(store.file().queries.len(), "query")
        );
    }
    let value = session::export_json(&store, set)?;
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
        None => super::out!("{}", String::from_utf8_lossy(&bytes)),
    }
    Ok(())
}

pub(crate) fn report_command(args: ReportArgs) -> Result<()> {
    if let Some(plot) = &args.plot {
        if !plot
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("png"))
        {
            bail!(
                "{}: --plot draws a PNG image; name a file ending in .png",
                plot.display()
            );
        }
        check_not_an_input("--plot", plot, [&args.session])?;
        check_writable_file(plot)?;
    }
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
            let learner = SessionEngines::from_file(set, &file)?;
            let total = learner.total().unwrap_or(0);
            if !learner.is_complete() {
                bail!(
                    "{}: the study is not complete: {} of {total} queries answered; resume it with \
                     `mixrank annotate --session {}`",
                    args.session.display(),
                    file.queries.len(),
                    shell_path(&args.session)
                );
            }
            let r = learner
                .study_result(&|| false)?
                .context("the study evaluation did not run")?;
            store.set_study_result(r.clone())?;
            r
        }
    };
    super::out_text!("{}", report::table(&result));
    if let Some(path) = &args.plot {
        report::plot(&result, path)?;
        eprintln!("wrote {}", path.display());
    }
    Ok(())
}

/// `mixrank rebase`: each session moved onto its set's current features, the file before kept.
pub fn rebase_command(args: crate::cli::RebaseArgs) -> Result<()> {
    for path in &args.sessions {
        let file = SessionStore::read(path)?;
        let set = load_dataset_for(path, &file, args.dataset.as_deref())
            .map_err(|e| super::where_is_the_set(e, path, args.dataset.is_some(), true))?;
        // The set is found where --dataset says from now on.
        let source = match &args.dataset {
            Some(spec) => session::stored_source(spec),
            None => file.dataset.source.clone(),
        };
        match SessionStore::rebase(path, &set, &source)? {
            Rebased::Moved(backup) => super::out!(
                "{}: moved onto the features of {} ({} kept; the file before is {})",
                path.display(),
                set.source.display(),
                file.held(),
                backup.display()
            ),
            Rebased::Relocated => super::out!(
                "{}: already on these features; the set is now found at {}",
                path.display(),
                source
            ),
            Rebased::Unchanged => super::out!(
                "{}: already on the features of {}",
                path.display(),
                set.source.display()
            ),
        }
    }
    Ok(())
}

/// A path as a word of a command printed for the user to paste.
fn shell_path(path: &std::path::Path) -> String {
    mixrank::text::shell_word(&path.to_string_lossy())
}
