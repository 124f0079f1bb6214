//! Helpers shared by the session and interface tests.
#![allow(dead_code)]

use std::path::Path;
use std::sync::mpsc;
use std::sync::{Arc, OnceLock};

use mixrank::dataset::{self, Dataset};
use mixrank::engine::EngineConfig;
use mixrank::query::Method;
use mixrank::session::{SessionConfig, SessionEngines, SessionStore};
use mixrank::tui::{self, App, Context, Event, FakeReplay, Jobs, Scripted, ScriptedEvents};
use mixrank::worker::{SyncWorker, Worker};
use ratatui::backend::TestBackend;
use ratatui::crossterm::event::{KeyCode, KeyEvent, KeyModifiers};
use ratatui::Terminal;

/// The bundled LunarLander set, loaded once.
/// What each trajectory of the bundled LunarLander set did, as the annotate command shows it.
pub fn descriptions() -> Arc<Vec<Option<String>>> {
    static DID: OnceLock<Arc<Vec<Option<String>>>> = OnceLock::new();
    DID.get_or_init(|| Arc::new(mixrank::dataset::describe::describe(&lunar()).expect("describes")))
        .clone()
}

/// The bundled LunarLander set's motion, read once (the preview panel draws it).
pub fn lunar_motion() -> Arc<Option<dataset::MotionSet>> {
    static MOTION: OnceLock<Arc<Option<dataset::MotionSet>>> = OnceLock::new();
    MOTION
        .get_or_init(|| Arc::new(lunar().motion().expect("bundled motion reads")))
        .clone()
}

pub fn lunar() -> Arc<Dataset> {
    static SET: OnceLock<Arc<Dataset>> = OnceLock::new();
    SET.get_or_init(|| Arc::new(dataset::load("lunar_lander").expect("bundled set loads")))
        .clone()
}

/// A new session file in `dir`.
pub fn new_session(dir: &Path, name: &str, study: bool, seed: u64) -> SessionStore {
    new_session_with(dir, name, study, seed, EngineConfig::default())
}

/// [`new_session`] with its own engine configuration.
pub fn new_session_with(
    dir: &Path,
    name: &str,
    study: bool,
    seed: u64,
    engine: EngineConfig,
) -> SessionStore {
    let config = SessionConfig {
        method: Method::InfoGain,
        study,
        seed,
        engine,
    };
    SessionStore::create(&dir.join(name), &lunar(), "lunar_lander", config).expect("create")
}

/// Keys from a string: digits and letters as typed, `\n` Enter, `\x08` Backspace, `^` Down,
/// `~` Up, `|` waits for the worker's next step.
pub fn keys(s: &str) -> Vec<Scripted> {
    s.chars()
        .map(|c| {
            let code = match c {
                '\n' => KeyCode::Enter,
                '\x08' => KeyCode::Backspace,
                '^' => KeyCode::Down,
                '~' => KeyCode::Up,
                '|' => return Scripted::WaitWorker,
                c => KeyCode::Char(c),
            };
            Scripted::Key(KeyEvent::new(code, KeyModifiers::NONE))
        })
        .collect()
}

/// Which worker drives a scripted run.
#[derive(Clone, Copy, PartialEq, Eq)]
pub enum Drive {
    /// The synchronous seeded fake (deterministic event order).
    Sync,
    /// The real background thread.
    Thread,
}

/// Runs the real event loop on a `w`×`h` test terminal with scripted keys (the LunarLander set).
pub fn run_script(
    store: &mut SessionStore,
    w: u16,
    h: u16,
    script: Vec<Scripted>,
    drive: Drive,
) -> (App, Terminal<TestBackend>, Arc<FakeReplay>) {
    let set = Bundled {
        set: lunar(),
        motion: lunar_motion(),
        descriptions: descriptions(),
    };
    run_script_on(&set, store, w, h, script, drive)
}

/// A bundled set as the annotate command prepares it: the set, its motion, what each did.
pub struct Bundled {
    pub set: Arc<Dataset>,
    pub motion: Arc<Option<dataset::MotionSet>>,
    pub descriptions: Arc<Vec<Option<String>>>,
}

impl Bundled {
    /// Loads bundled set `name`.
    pub fn load(name: &str) -> Bundled {
        let set = Arc::new(dataset::load(name).expect("bundled set loads"));
        let motion = set.motion().expect("motion reads");
        let descriptions = dataset::describe::describe_with(&set, motion.as_ref());
        Bundled {
            set,
            motion: Arc::new(motion),
            descriptions: Arc::new(descriptions),
        }
    }

    /// A new session on it in `dir`.
    pub fn new_session(&self, dir: &Path, name: &str, seed: u64) -> SessionStore {
        let config = SessionConfig {
            method: Method::InfoGain,
            study: false,
            seed,
            engine: EngineConfig::default(),
        };
        SessionStore::create(&dir.join(name), &self.set, &self.set.name, config).expect("create")
    }
}

/// [`run_script`] on any prepared set.
pub fn run_script_on(
    set: &Bundled,
    store: &mut SessionStore,
    w: u16,
    h: u16,
    script: Vec<Scripted>,
    drive: Drive,
) -> (App, Terminal<TestBackend>, Arc<FakeReplay>) {
    let learner = SessionEngines::from_file(set.set.clone(), store.file()).expect("learner");
    let answers = learner.answers().to_vec();
    let mut app = App::for_session(store, &learner);
    app.set_descriptions(set.descriptions.clone());
    app.set_motion(set.motion.clone());
    let (tx, rx) = mpsc::channel();
    let notify = tx.clone();
    let replay = Arc::new(FakeReplay::default());
    let mut terminal = Terminal::new(TestBackend::new(w, h)).expect("terminal");
    let mut events = ScriptedEvents::new(rx, script);
    let notify_fn = move |e| {
        let _ = notify.send(Event::Worker(e));
    };
    // Both workers are declared here so the chosen one outlives the loop that borrows it.
    let mut sync_jobs;
    let mut thread_jobs;
    let jobs: &mut dyn Jobs = match drive {
        Drive::Sync => {
            sync_jobs = SyncWorker::new(learner, notify_fn);
            &mut sync_jobs
        }
        Drive::Thread => {
            thread_jobs = Worker::spawn(learner, notify_fn).expect("worker");
            &mut thread_jobs
        }
    };
    let mut ctx = Context {
        store,
        answers,
        jobs,
        replay: replay.clone(),
        events: tx,
    };
    tui::run(&mut terminal, &mut app, &mut events, &mut ctx).expect("loop");
    (app, terminal, replay)
}

/// Redraws `app` with fixed timings and path so a snapshot does not depend on the machine.
pub fn stable_screen(app: &mut App, terminal: &mut Terminal<TestBackend>) -> String {
    app.info.session_path = "sessions/2025-01-01_12-00-00.json".into();
    if app.latency_ms.is_some() {
        app.latency_ms = Some(27.0);
        app.compute_ms = Some(24.0);
    }
    terminal
        .draw(|f| f.render_widget(&*app, f.area()))
        .expect("draw");
    terminal.backend().to_string()
}
