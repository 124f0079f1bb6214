//! The redraw budget: one whole redraw of the annotation screen, with the motion preview (and,
//! at 200×60, every row's small motion), for each bundled set with motion, still and while `p`
//! plays. Run with `cargo bench --bench tui`.

use std::sync::{mpsc, Arc};

use criterion::{criterion_group, criterion_main, Criterion};
use mixrank::dataset;
use mixrank::engine::EngineConfig;
use mixrank::query::Method;
use mixrank::session::{SessionConfig, SessionEngines, SessionStore};
use mixrank::tui::{self, Action, App, Context, Event, FakeReplay, Jobs, ScriptedEvents};
use mixrank::worker::SyncWorker;
use ratatui::backend::TestBackend;
use ratatui::Terminal;

/// An app showing the first query of a new session on `name`, after a `w`×`h` loop ran.
fn ready_app(name: &str, w: u16, h: u16, dir: &std::path::Path) -> App {
    let set = Arc::new(dataset::load(name).expect("bundled set"));
    let motion = set.motion().expect("motion reads");
    let descriptions = dataset::describe::describe_with(&set, motion.as_ref());
    let config = SessionConfig {
        method: Method::InfoGain,
        study: false,
        seed: 3,
        engine: EngineConfig::default(),
    };
    let mut store = SessionStore::create(
        &dir.join(format!("{name}_{w}x{h}.json")),
        &set,
        name,
        config,
    )
    .unwrap();
    let learner = SessionEngines::from_file(set.clone(), store.file()).unwrap();
    let answers = learner.answers().to_vec();
    let mut app = App::for_session(&store, &learner);
    app.set_descriptions(Arc::new(descriptions));
    app.set_motion(Arc::new(motion));
    let (tx, rx) = mpsc::channel();
    let notify = tx.clone();
    let mut jobs = SyncWorker::new(learner, move |e| {
        let _ = notify.send(Event::Worker(e));
    });
    let mut events = ScriptedEvents::new(rx, Vec::new());
    let mut terminal = Terminal::new(TestBackend::new(w, h)).unwrap();
    let jobs: &mut dyn Jobs = &mut jobs;
    let mut ctx = Context {
        store: &mut store,
        answers,
        jobs,
        replay: Arc::new(FakeReplay::default()),
        events: tx,
    };
    tui::run(&mut terminal, &mut app, &mut events, &mut ctx).unwrap();
    app.quit = false;
    app
}

fn benches(c: &mut Criterion) {
    let dir = tempfile::tempdir().unwrap();
    let mut group = c.benchmark_group("redraw");
    group.sample_size(30);
    for name in ["lunar_lander", "fetch", "reach"] {
        for (w, h) in [(120u16, 36u16), (200, 60)] {
            let mut app = ready_app(name, w, h, dir.path());
            let mut terminal = Terminal::new(TestBackend::new(w, h)).unwrap();
            group.bench_function(format!("{name}_{w}x{h}"), |b| {
                b.iter(|| {
                    terminal.draw(|f| f.render_widget(&app, f.area())).unwrap();
                })
            });
            app.update(Action::Play);
            group.bench_function(format!("{name}_{w}x{h}_playing"), |b| {
                b.iter(|| {
                    terminal.draw(|f| f.render_widget(&app, f.area())).unwrap();
                })
            });
        }
    }
    group.finish();
}

criterion_group!(redraw, benches);
criterion_main!(redraw);
