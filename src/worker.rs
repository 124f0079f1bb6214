//! The background inference thread: a latest-wins job in the manner of gitui's
//! `asyncjob`. A named std thread owns the [`SessionEngines`]; each request carries the full list of
//! answers and a generation number, the thread keeps only the newest request, and every event it
//! sends back carries the generation it was computed for, so the UI drops stale ones. A cancel
//! flag and the newest generation are checked inside the sampler's and the annealing's loops
//! (every sixteen steps) and between the stages of a step, so quitting or a newer request stops
//! work in progress soon (`mixrank bench` measures how soon).

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc::{self, Receiver, Sender};
use std::sync::Arc;
use std::thread::JoinHandle;

use crate::model::Answer;
use crate::session::{Role, SessionEngines, Stage, Step, StudyResult};

/// What the worker reports.
#[derive(Debug, Clone, PartialEq)]
pub enum WorkerEvent {
    /// A stage of the step for `generation` began.
    Stage { generation: u64, stage: Stage },
    /// The next query is ready.
    Ready { generation: u64, step: Box<Step> },
    /// The MAP estimate of the learner of the query just sent (computed after it, so the
    /// query is not kept waiting); never sent during a study.
    Map {
        generation: u64,
        map: crate::model::Params,
        /// With `--modes auto`: the most probable number of modes in use and its probability.
        modes_in_use: Option<(usize, f64)>,
    },
    /// No query is left: a study is complete (with its evaluation).
    Complete {
        generation: u64,
        study: Option<StudyResult>,
    },
    /// The step failed (for instance every query was asked).
    Failed { generation: u64, message: String },
}

impl WorkerEvent {
    /// The generation the event belongs to.
    pub fn generation(&self) -> u64 {
        match self {
            WorkerEvent::Stage { generation, .. }
            | WorkerEvent::Ready { generation, .. }
            | WorkerEvent::Map { generation, .. }
            | WorkerEvent::Complete { generation, .. }
            | WorkerEvent::Failed { generation, .. } => *generation,
        }
    }
}

struct Job {
    generation: u64,
    answers: Vec<(Role, Answer)>,
}

/// The handle the UI holds. Dropping it cancels and joins the thread.
pub struct Worker {
    jobs: Option<Sender<Job>>,
    latest: Arc<AtomicU64>,
    cancel: Arc<AtomicBool>,
    handle: Option<JoinHandle<()>>,
    generation: u64,
}

impl Worker {
    /// Starts the thread; `notify` is called on it with every event.
    pub fn spawn(
        learner: SessionEngines,
        notify: impl Fn(WorkerEvent) + Send + 'static,
    ) -> std::io::Result<Worker> {
        let (tx, rx) = mpsc::channel();
        let latest = Arc::new(AtomicU64::new(0));
        let cancel = Arc::new(AtomicBool::new(false));
        let handle = std::thread::Builder::new()
            .name("mixrank-worker".into())
            .spawn({
                let latest = latest.clone();
                let cancel = cancel.clone();
                move || {
                    let mut learner = learner;
                    run_jobs(&mut learner, rx, &latest, &cancel, &notify);
                }
            })?;
        Ok(Worker {
            jobs: Some(tx),
            latest,
            cancel,
            handle: Some(handle),
            generation: 0,
        })
    }

    /// Asks for the step after `answers`; returns the request's generation. Older requests
    /// still running are abandoned.
    pub fn request(&mut self, answers: Vec<(Role, Answer)>) -> u64 {
        self.generation += 1;
        self.latest.store(self.generation, Ordering::SeqCst);
        if let Some(jobs) = &self.jobs {
            let _ = jobs.send(Job {
                generation: self.generation,
                answers,
            });
        }
        self.generation
    }

    /// The newest request's generation.
    pub fn generation(&self) -> u64 {
        self.generation
    }

    /// Stops work in progress and lets the thread end.
    pub fn cancel(&mut self) {
        self.cancel.store(true, Ordering::SeqCst);
        self.jobs = None;
    }
}

impl Drop for Worker {
    fn drop(&mut self) {
        self.cancel();
        if let Some(handle) = self.handle.take() {
            let _ = handle.join();
        }
    }
}

/// Serves jobs until the channel closes or the cancel flag is set.
fn run_jobs(
    learner: &mut SessionEngines,
    jobs: Receiver<Job>,
    latest: &AtomicU64,
    cancel: &AtomicBool,
    notify: &dyn Fn(WorkerEvent),
) {
    while let Ok(mut job) = jobs.recv() {
        // Latest wins: only the newest waiting request is worth computing.
        while let Ok(newer) = jobs.try_recv() {
            job = newer;
        }
        if cancel.load(Ordering::SeqCst) {
            return;
        }
        let generation = job.generation;
        let stale = || cancel.load(Ordering::SeqCst) || latest.load(Ordering::SeqCst) != generation;
        if let Err(e) = learner.sync(&job.answers) {
            notify(WorkerEvent::Failed {
                generation,
                message: e.to_string(),
            });
            continue;
        }
        if learner.is_complete() {
            // Only a study has an evaluation to run; an ordinary session is simply complete.
            if learner.total().is_some() {
                notify(WorkerEvent::Stage {
                    generation,
                    stage: Stage::Evaluating,
                });
            }
            match learner.study_result(&stale) {
                Ok(study) if !stale() => notify(WorkerEvent::Complete { generation, study }),
                Ok(_) => {}
                Err(e) => notify(WorkerEvent::Failed {
                    generation,
                    message: e.to_string(),
                }),
            }
            continue;
        }
        let mut progress = |stage| notify(WorkerEvent::Stage { generation, stage });
        match learner.step(&stale, &mut progress) {
            Ok(Some(step)) if !stale() => {
                let role = step.role;
                notify(WorkerEvent::Ready {
                    generation,
                    step: Box::new(step),
                });
                // A study keeps its learners' estimates to itself until it ends: how the one
                // shown moved would tell the annotator which method chose the query.
                let study = learner.total().is_some();
                if let Some(map) = learner.map_for(role).filter(|_| !study) {
                    if !stale() {
                        let modes_in_use = learner.modes_in_use_for(role);
                        notify(WorkerEvent::Map {
                            generation,
                            map,
                            modes_in_use,
                        });
                    }
                }
            }
            Ok(_) => {}
            Err(e) => notify(WorkerEvent::Failed {
                generation,
                message: e.to_string(),
            }),
        }
    }
}

/// A synchronous stand-in for [`Worker`] (tests, scripted runs): each request is computed at
/// once on the caller's thread and its events delivered through `notify` in order. Seeded like
/// the real worker, so it produces the same queries.
pub struct SyncWorker<F: Fn(WorkerEvent)> {
    learner: SessionEngines,
    notify: F,
    generation: u64,
}

impl<F: Fn(WorkerEvent)> SyncWorker<F> {
    /// Wraps a learner.
    pub fn new(learner: SessionEngines, notify: F) -> Self {
        SyncWorker {
            learner,
            notify,
            generation: 0,
        }
    }

    /// Computes the step after `answers` now; returns its generation.
    pub fn request(&mut self, answers: Vec<(Role, Answer)>) -> u64 {
        self.generation += 1;
        let generation = self.generation;
        let (tx, rx) = mpsc::channel();
        let _ = tx.send(Job {
            generation,
            answers,
        });
        drop(tx);
        let latest = AtomicU64::new(generation);
        let cancel = AtomicBool::new(false);
        run_jobs(&mut self.learner, rx, &latest, &cancel, &self.notify);
        generation
    }
}
