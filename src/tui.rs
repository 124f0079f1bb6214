//! The annotation interface (paper Sec. 6): app state and actions, the keymap, one render file per
//! panel, and the event loop [`run`], which takes its terminal backend and its events from the
//! caller so tests drive the real loop with a `TestBackend` and injected keys. At 80×24, two
//! answers in and three places of the third picked (the `after_three_answers` snapshot):
//!
//! ```text
//!  mixrank lunar_lander · …ons/2025-01-01_12-00-00.json · query 3 · ig · 2 answers
//!  Task: Land softly on the landing pad  (drawn with p = 0.60)
//! ┌ Trajectories (6) ────────────────────────────────────────────────────────────┐
//! │key #  id      features         what it did                             replay│
//! │[1] 2  p3_r023 ▃ ▆ ▄ ▆ ▅ ▄ ▃ ▂  crashes, 4.9 s                          rerun↗│
//! │[2] 1  p3_r082 ▄ ▄ █ ▄ █ ▅ ▃ ▁  leaves screen, 5.6 s                    rerun↗│
//! │[3] 3  p2_r057 ▄ ▆ ▄ ▇ ▄ ▄ ▆ ▆  lands off pad, 19.0 s                   rerun↗│
//! │[4]    p9_r062 ▄ ▃ ▃ ▃ ▃ ▄ ▃ ▇  lands on pad, 5.0 s                     rerun↗│
//! │[5]    p8_r057 ▄ ▇ ▅ ▅ █ ▂ ▆ ▄  leaves screen, 17.0 s                   rerun↗│
//! │[6]    p3_r015 ▄ ▃ █ ▃ █ █ ▃ ▁  leaves screen, 4.8 s                    rerun↗│
//! └──────────────────────────────────────────────────────────────────────────────┘
//!  [5] p8_r057: mean_angle=0.149 total_angle=5.693 distance_to_goal=10.592
//! total_rotation=4.829 path_length=107.5 final_vertical_velocity=-6.881
//! completion_time=17.000 score=-328.4
//! ┌ Ranking (best first) ────────┐┌ Posterior (MAP) ─────────────────────────────┐
//! │1. [2] p3_r082                ││α̂1 0.98 +final_vert… −path_leng… +distance_…  │
//! │2. [1] p3_r023                ││α̂2 0.02 −mean_angle +completion_time +score   │
//! │3. [3] p2_r057                ││information (nats): last 1.92, max 2.06       │
//! │4. …                          ││ █▆                                           │
//! │5. …                          ││ ██                                           │
//! │6. …                          ││ ██                                           │
//! └──────────────────────────────┘└──────────────────────────────────────────────┘
//!  ● ready · last update 27 ms, compute 24 ms
//!  1-6 rank  Bksp undo  Enter submit  = tie  t top-k  x skip  ? help  q quit
//! ```

pub mod action;
pub mod app;
pub mod event;
pub mod keymap;
pub mod preview;
pub mod render;
pub mod replay;
pub mod terminal;

use std::sync::mpsc::Sender;
use std::sync::Arc;
use std::time::{Duration, Instant};

use ratatui::backend::Backend;
use ratatui::Terminal;

use crate::model::Answer;
use crate::session::{InstructionRecord, QueryRecord, Role, SessionStore};
use crate::worker::Worker;

pub use action::{Action, Effect, Submission};
pub use app::{App, SessionInfo, WorkerState};
pub use event::{ChannelEvents, Event, EventSource, Scripted, ScriptedEvents};
pub use replay::{FakeReplay, NoReplay, Replay, VizReplay};

/// Spinner frame interval while the worker is busy.
const TICK: Duration = Duration::from_millis(100);
/// Idle wait between redraws when nothing happens.
const IDLE: Duration = Duration::from_secs(5);

/// Something that computes the next query in the background.
pub trait Jobs {
    /// Asks for the step after `answers`; returns the request's generation.
    fn request(&mut self, answers: Vec<(Role, Answer)>) -> u64;
}

impl Jobs for Worker {
    fn request(&mut self, answers: Vec<(Role, Answer)>) -> u64 {
        Worker::request(self, answers)
    }
}

/// What the loop needs beyond the screen: where answers go and who computes.
pub struct Context<'a> {
    /// The session file.
    pub store: &'a mut SessionStore,
    /// The answers so far, in order (what the worker learns from).
    pub answers: Vec<(Role, Answer)>,
    /// The background worker.
    pub jobs: &'a mut dyn Jobs,
    /// The replay backend.
    pub replay: Arc<dyn Replay>,
    /// The loop's channel, for replay threads to report on.
    pub events: Sender<Event>,
}

/// Whether the terminal now shows the interface (see [`App::fits`]).
fn fits<B: Backend>(app: &App, terminal: &Terminal<B>) -> std::io::Result<bool> {
    let size = terminal.size()?;
    Ok(app.fits(size.width, size.height))
}

/// Runs the interface until the user quits or the events end. Every submitted ranking is
/// durable in the session file before the worker hears of it.
pub fn run<B: Backend>(
    terminal: &mut Terminal<B>,
    app: &mut App,
    events: &mut dyn EventSource,
    ctx: &mut Context<'_>,
) -> std::io::Result<()> {
    app.generation = ctx.jobs.request(ctx.answers.clone());
    loop {
        terminal.draw(|frame| frame.render_widget(&*app, frame.area()))?;
        if app.quit {
            return Ok(());
        }
        let timeout = if app.busy() || app.animating() {
            TICK
        } else {
            IDLE
        };
        let effect = match events.next(timeout) {
            None => {
                app.tick();
                Effect::None
            }
            Some(Event::Key(key)) => match keymap::action_for(key) {
                // A terminal too small to show the query takes no key but quitting.
                Some(action) if action != Action::Quit && !fits(app, terminal)? => Effect::None,
                Some(action) => app.update(action),
                None => {
                    if fits(app, terminal)? {
                        app.unbound_key(key.code);
                    }
                    Effect::None
                }
            },
            Some(Event::Resize) => Effect::None,
            Some(Event::Worker(e)) => {
                let effect = app.apply(e, Instant::now());
                if let Some(q) = &app.query {
                    if q.links.iter().all(Option::is_none) {
                        let links = q.ids.iter().map(|id| ctx.replay.link(id)).collect();
                        app.set_links(links);
                    }
                }
                effect
            }
            Some(Event::Status(s)) => {
                app.status = Some(s);
                Effect::None
            }
            Some(Event::Closed) => {
                app.quit = true;
                Effect::Quit
            }
        };
        perform(effect, app, ctx);
    }
}

/// Runs a replay request off the UI thread (recording may take a while); its status line
/// comes back as an event.
fn replay_in_background(
    app: &mut App,
    ctx: &Context<'_>,
    open: impl FnOnce(&dyn Replay) -> String + Send + 'static,
) {
    let replay = ctx.replay.clone();
    let tx = ctx.events.clone();
    let spawned = std::thread::Builder::new()
        .name("mixrank-replay".into())
        .spawn(move || {
            let _ = tx.send(Event::Status(open(replay.as_ref())));
        });
    if let Err(e) = spawned {
        app.status = Some(format!("cannot start replay: {e}"));
    }
}

fn perform(effect: Effect, app: &mut App, ctx: &mut Context<'_>) {
    match effect {
        Effect::None | Effect::Quit => {}
        Effect::Submit(submission) => submit(submission, app, ctx),
        Effect::OpenTrajectory(id) => {
            replay_in_background(app, ctx, move |r| r.open_trajectory(&id))
        }
        Effect::OpenQuery(ids) => replay_in_background(app, ctx, move |r| r.open_query(&ids)),
        Effect::StoreStudy(result) => match ctx.store.set_study_result(result) {
            Ok(()) if app.study.as_ref().is_some_and(|s| s.eval_queries == 0) => {
                app.status = Some(
                    "study complete; every evaluation query was skipped, so nothing could be \
                     scored (q quits)"
                        .into(),
                )
            }
            Ok(()) => app.status = Some("study complete; result saved (q quits)".into()),
            Err(e) => app.status = Some(format!("NOT SAVED: {e}")),
        },
    }
}

fn submit(submission: Submission, app: &mut App, ctx: &mut Context<'_>) {
    let started = Instant::now();
    let Some(q) = &app.query else { return };
    if submission.index != ctx.answers.len() {
        app.status = Some(format!(
            "internal: query {} answered but {} answers stored; not saved",
            submission.index,
            ctx.answers.len()
        ));
        return;
    }
    // Map item indices back to the ids shown (rankings hold items of this query only).
    let id = |i: &usize| {
        let row = q
            .step
            .selection
            .query
            .iter()
            .position(|x| x == i)
            .unwrap_or(0);
        q.ids[row].clone()
    };
    let record = QueryRecord {
        index: submission.index,
        role: submission.role,
        method: q.step.selection.method,
        items: q.ids.clone(),
        instruction: q.step.instruction.as_ref().map(|i| InstructionRecord {
            text: i.text.clone(),
            probability: i.probability,
        }),
        information: q.step.selection.information,
        ranking: submission.answer.ranking.iter().map(id).collect(),
        ties: submission.answer.ties.clone(),
        seconds: submission.seconds,
        timestamp: chrono::Local::now().to_rfc3339(),
    };
    // Durable first: only a saved ranking reaches the learner.
    match ctx.store.record(record) {
        Ok(()) => {
            ctx.answers.push((submission.role, submission.answer));
            let generation = ctx.jobs.request(ctx.answers.clone());
            app.submitted(generation, started);
        }
        Err(e) => {
            app.unsaved = true;
            app.status = Some(format!("NOT SAVED: {e} (Enter retries)"));
        }
    }
}

impl<F: Fn(crate::worker::WorkerEvent)> Jobs for crate::worker::SyncWorker<F> {
    fn request(&mut self, answers: Vec<(Role, Answer)>) -> u64 {
        crate::worker::SyncWorker::request(self, answers)
    }
}
