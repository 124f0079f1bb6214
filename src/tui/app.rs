//! The interface's state and its one pure transition per action or worker event.

use std::sync::Arc;
use std::time::Instant;

use ratatui::crossterm::event::KeyCode;

use crate::dataset::{Dataset, MotionSet};
use crate::model::{Answer, Features, Params};
use crate::query::Method;
use crate::session::{SessionEngines, SessionStore, Stage, Step, StudyResult};
use crate::worker::WorkerEvent;

use super::action::{Action, Effect, Submission};

/// The status line after `=`, up to the place it ties with.
const TIE_PROMPT: &str = "the next pick ties with place ";
/// The status line after a second `=`.
const NO_TIE: &str = "no tie";
/// The start of the question `q` asks when picks would be lost.
const QUIT_PROMPT: &str = "quit? ";
/// The start of the question `x` asks when picks would be lost.
const SKIP_PROMPT: &str = "skip? ";
/// A pick while no query is on screen; gone once the next one shows.
/// Why a ranking that ties every trajectory shown is not submitted.
const ALL_TIED: &str =
    "every trajectory ties, which says nothing about which is better: = again unties the last \
     place, x skips the query";
const NO_QUERY_YET: &str = "no query on screen yet: the next one is being computed";

/// What the header shows about the session.
#[derive(Debug, Clone, PartialEq)]
pub struct SessionInfo {
    /// The set's name.
    pub dataset: String,
    /// The session file, as the user should read it.
    pub session_path: String,
    /// The configured method.
    pub method: Method,
    /// Whether it is a study session.
    pub study: bool,
    /// Queries of the whole session (a study), if bounded.
    pub total: Option<usize>,
    /// Items per query K.
    pub query_size: usize,
}

/// The worker's state as the status line shows it.
#[derive(Debug, Clone, PartialEq)]
pub enum WorkerState {
    /// Waiting for the worker's first answer.
    Starting,
    /// Working on a step.
    Busy(Stage),
    /// The current query is ready.
    Ready,
    /// The session is over (a study is complete).
    Done,
    /// The last step failed.
    Failed(String),
}

/// The query on screen.
#[derive(Debug, Clone, PartialEq)]
pub struct Shown {
    /// The step that chose it.
    pub step: Step,
    /// Trajectory ids, in display order.
    pub ids: Vec<String>,
    /// Raw features per row.
    pub raw: Vec<Vec<f64>>,
    /// Standardised features per row.
    pub z: Vec<Vec<f64>>,
    /// Link targets of each row's recording, when the replay backend knows one.
    pub links: Vec<Option<String>>,
    /// What each row's trajectory did, in a few words, where the set tells.
    pub did: Vec<Option<String>>,
    /// When it was shown.
    pub shown_at: Instant,
}

impl Shown {
    /// Raw feature `f` of row `r` (NaN when out of range).
    pub fn raw_value(&self, r: usize, f: usize) -> f64 {
        self.raw
            .get(r)
            .and_then(|v| v.get(f))
            .copied()
            .unwrap_or(f64::NAN)
    }
}

/// The whole interface state.
#[derive(Debug, Clone)]
pub struct App {
    /// Header facts.
    pub info: SessionInfo,
    /// Feature names of the set.
    pub feature_names: Vec<String>,
    /// The current query, once ready.
    pub query: Option<Shown>,
    /// Rows picked so far, best first (positions in the query).
    pub picks: Vec<usize>,
    /// Places in `picks` tied with the place before (`=`).
    pub ties: Vec<usize>,
    /// `=` was pressed: the next pick ties with the previous one.
    pub tie_next: bool,
    /// The highlighted row.
    pub highlight: usize,
    /// `o` was pressed; a digit opens a row.
    pub pending_open: bool,
    /// The help screen is shown.
    pub help: bool,
    /// Lines the help is scrolled down by (↑ and ↓ move it; it may not fit a small screen).
    pub help_scroll: u16,
    /// Why the session stopped asking, when the stopping rule ended it (kept on screen after
    /// the status moves on).
    pub stopped: Option<String>,
    /// The furthest the help can scroll at the size it was last drawn (the drawing sets it).
    pub help_scroll_max: std::cell::Cell<u16>,
    /// The first feature row the comparison shows (PgUp/PgDn move it by a page); the last
    /// first row and the rows a page holds, as the renderer found them for the screen's height.
    pub compare_scroll: usize,
    pub compare_scroll_max: std::cell::Cell<usize>,
    pub compare_page: std::cell::Cell<usize>,
    /// Whether the last drawing had room for the motion preview (the drawing sets it).
    pub preview_shown: std::cell::Cell<bool>,
    /// The worker's state.
    pub worker: WorkerState,
    /// The generation of the newest request; other results are stale.
    pub generation: u64,
    /// Submit → next query ready, ms, of the last step.
    pub latency_ms: Option<f64>,
    /// The worker's own compute time of the last step, ms.
    pub compute_ms: Option<f64>,
    /// Answers so far (skipped queries included).
    pub answers: usize,
    /// Of those, queries skipped as "can't tell".
    pub skipped: usize,
    /// Estimated information of each query asked so far (0 where none was estimated).
    pub information: Vec<f64>,
    /// The latest MAP estimate.
    pub map: Option<Params>,
    /// With `--modes auto`: the most probable number of modes in use and its probability.
    pub modes_in_use: Option<(usize, f64)>,
    /// A one-line message (saved, opened, an error).
    pub status: Option<String>,
    /// Spinner frame.
    pub spinner: usize,
    /// The finished study's result.
    pub study: Option<StudyResult>,
    /// Whether links are written as OSC 8 hyperlinks (real terminals only).
    pub hyperlinks: bool,
    /// Set once the loop should end.
    pub quit: bool,
    /// A complete ranking whose save failed (shown as NOT SAVED until a retry succeeds).
    pub unsaved: bool,
    /// `q` was pressed once with an unsaved ranking: a second `q` quits without it.
    quit_asked: bool,
    /// `x` was pressed once with picks: a second `x` skips without them.
    skip_asked: bool,
    /// The comparison view (`c`) replaces the rows and the panels below them.
    pub compare: bool,
    /// Rows of the query last submitted (to word the saved message).
    rows_of_last: usize,
    /// The stopping rule (`annotate --stop-below`): end once the next query's estimated
    /// information falls below this many nats.
    pub stop_below: Option<f64>,
    /// What each trajectory of the set did ([`crate::dataset::describe::describe`]), by index.
    descriptions: Arc<Vec<Option<String>>>,
    /// The set's motion, for the preview panel (none: no panel).
    motion: Arc<Option<MotionSet>>,
    /// When the preview's playback started (`p`); none: the whole path is shown.
    playing: Option<Instant>,
    dataset: Arc<Dataset>,
    features: Arc<Features>,
    submitted_at: Option<Instant>,
}

impl App {
    /// The interface for a session as stored, with its answers so far, waiting for the next query.
    pub fn for_session(store: &SessionStore, learner: &SessionEngines) -> App {
        let c = &store.file().config;
        let info = SessionInfo {
            dataset: store.file().dataset.name.clone(),
            session_path: store.path().display().to_string(),
            method: c.method,
            study: c.study,
            total: learner.total(),
            query_size: c.engine.query_size,
        };
        let mut app = App::new(info, learner.dataset().clone(), learner.features().clone());
        app.answers = store.file().queries.len();
        app.skipped = store
            .file()
            .queries
            .iter()
            .filter(|q| q.ranking.is_empty())
            .count();
        app.information = store
            .file()
            .queries
            .iter()
            .map(|q| q.information.unwrap_or(0.0).max(0.0))
            .collect();
        app
    }

    /// A fresh interface waiting for the first query.
    pub fn new(info: SessionInfo, dataset: Arc<Dataset>, features: Arc<Features>) -> App {
        App {
            info,
            // Shown only: control characters written out (see `crate::text`).
            feature_names: dataset
                .feature_names
                .iter()
                .map(|n| crate::text::escape_control(n).into_owned())
                .collect(),
            query: None,
            picks: Vec::new(),
            ties: Vec::new(),
            tie_next: false,
            highlight: 0,
            pending_open: false,
            help: false,
            help_scroll: 0,
            stopped: None,
            help_scroll_max: std::cell::Cell::new(0),
            compare_scroll: 0,
            compare_scroll_max: std::cell::Cell::new(0),
            compare_page: std::cell::Cell::new(1),
            preview_shown: std::cell::Cell::new(false),
            worker: WorkerState::Starting,
            generation: 0,
            latency_ms: None,
            compute_ms: None,
            answers: 0,
            skipped: 0,
            information: Vec::new(),
            map: None,
            modes_in_use: None,
            status: None,
            spinner: 0,
            study: None,
            hyperlinks: false,
            quit: false,
            unsaved: false,
            quit_asked: false,
            skip_asked: false,
            compare: false,
            rows_of_last: 0,
            stop_below: None,
            descriptions: Arc::new(Vec::new()),
            motion: Arc::new(None),
            playing: None,
            dataset,
            features,
            submitted_at: None,
        }
    }

    /// Gives the preview panel the set's motion.
    pub fn set_motion(&mut self, motion: Arc<Option<MotionSet>>) {
        self.motion = motion;
    }

    /// The highlighted row's motion preview, where the set has motion.
    pub fn preview(&self) -> Option<crate::tui::preview::Preview> {
        self.preview_of(self.highlight)
    }

    /// Row `row`'s motion preview, where the set has motion.
    pub fn preview_of(&self, row: usize) -> Option<crate::tui::preview::Preview> {
        let set = self.motion.as_ref().as_ref()?;
        let q = self.query.as_ref()?;
        let id = q.ids.get(row)?;
        Some(crate::tui::preview::preview(set.get(id)?, set))
    }

    /// Whether the set has motion to preview.
    pub fn has_motion(&self) -> bool {
        self.motion.is_some()
    }

    /// Seconds into the playback, where one runs (it loops with a one-second pause).
    pub fn playback_secs(&self, duration: f64) -> Option<f64> {
        let started = self.playing?;
        let cycle = duration + 1.0;
        Some(started.elapsed().as_secs_f64() % cycle)
    }

    /// Whether the screen changes by itself (a playback runs).
    pub fn animating(&self) -> bool {
        self.playing.is_some()
    }

    /// Gives each row a line of what its trajectory did (`descriptions[i]` for item i).
    pub fn set_descriptions(&mut self, descriptions: Arc<Vec<Option<String>>>) {
        self.descriptions = descriptions;
    }

    /// Whether the rows have lines of what their trajectories did.
    pub fn has_descriptions(&self) -> bool {
        self.descriptions.iter().any(Option::is_some)
    }

    /// Rows in the current query (0 while none is shown).
    pub fn rows(&self) -> usize {
        self.query.as_ref().map_or(0, |q| q.ids.len())
    }

    /// Whether every row is ranked.
    pub fn complete(&self) -> bool {
        self.rows() > 0 && self.picks.len() == self.rows()
    }

    /// Whether the picks tie every trajectory shown into one place, which Enter refuses to
    /// submit ([`ALL_TIED`]).
    pub fn all_tied(&self) -> bool {
        self.complete() && (1..self.rows()).all(|place| self.ties.contains(&place))
    }

    /// Applies an action; returns what the loop must do.
    pub fn update(&mut self, action: Action) -> Effect {
        if action == Action::Quit {
            if self.unsaved && !self.quit_asked {
                // Never drop an answer silently: ask once.
                self.quit_asked = true;
                self.status = Some(
                    "the last ranking is NOT SAVED: q again quits without it, Enter retries the save"
                        .into(),
                );
                return Effect::None;
            }
            if !self.picks.is_empty() && !self.quit_asked && self.query.is_some() {
                // Picks are saved only when submitted: say so once before dropping them.
                self.quit_asked = true;
                let n = self.picks.len();
                let submit = if self.complete() {
                    "Enter submits"
                } else {
                    "t submits them as the best"
                };
                self.status = Some(format!(
                    "{QUIT_PROMPT}{n} pick{} not submitted: q again quits without them, {submit}",
                    if n == 1 { "" } else { "s" }
                ));
                return Effect::None;
            }
            self.quit = true;
            return Effect::Quit;
        }
        if std::mem::take(&mut self.quit_asked)
            && self
                .status
                .as_deref()
                .is_some_and(|s| s.starts_with(QUIT_PROMPT))
        {
            // Another key answered the question: it no longer stands.
            self.status = None;
        }
        let skip_asked = std::mem::take(&mut self.skip_asked);
        if skip_asked
            && self
                .status
                .as_deref()
                .is_some_and(|s| s.starts_with(SKIP_PROMPT))
        {
            self.status = None;
        }
        if self.help {
            // ↑ and ↓ scroll it; any other key closes the help, `?` too.
            match action {
                Action::Down => {
                    self.help_scroll = (self.help_scroll + 1).min(self.help_scroll_max.get());
                }
                Action::Up => self.help_scroll = self.help_scroll.saturating_sub(1),
                _ => {
                    self.help = false;
                    self.help_scroll = 0;
                }
            }
            return Effect::None;
        }
        let action = match (self.pending_open, action) {
            (true, Action::Pick(n)) => Action::Open(n),
            (true, Action::Back) => {
                self.pending_open = false;
                self.status = None;
                return Effect::None;
            }
            _ => action,
        };
        self.pending_open = false;
        // A key's message answers that key: once another key changes the ranking or the
        // view without a word of its own, the old message no longer describes the screen.
        let before = (
            self.picks.clone(),
            self.ties.clone(),
            self.tie_next,
            self.highlight,
            self.compare,
        );
        let said = self.status.clone();
        let effect = self.act(action, skip_asked);
        let changed = before
            != (
                self.picks.clone(),
                self.ties.clone(),
                self.tie_next,
                self.highlight,
                self.compare,
            );
        if changed && self.status == said && !self.status_is_sticky() {
            self.status = None;
        }
        if self.tie_next && self.status.is_none() {
            // The pending tie stays in view until a pick uses it.
            self.status = Some(format!("{TIE_PROMPT}{}", self.picks.len()));
        }
        effect
    }

    /// Whether the status line says something that no key answers: an unsaved ranking, a
    /// stop, a finished study.
    fn status_is_sticky(&self) -> bool {
        self.unsaved || self.stopped.is_some() || self.worker == WorkerState::Done
    }

    /// A key no binding has: the help closes (or scrolls, for the paging keys); otherwise the
    /// status line says the key does nothing, so a stray key is not mistaken for a pick.
    pub fn unbound_key(&mut self, code: KeyCode) {
        if self.help {
            let page = 10;
            let max = self.help_scroll_max.get();
            match code {
                KeyCode::PageDown => self.help_scroll = (self.help_scroll + page).min(max),
                KeyCode::PageUp => self.help_scroll = self.help_scroll.saturating_sub(page),
                KeyCode::Home => self.help_scroll = 0,
                KeyCode::End => self.help_scroll = max,
                _ => {
                    self.help = false;
                    self.help_scroll = 0;
                }
            }
            return;
        }
        if self.compare {
            // A page is what the screen shows, so no row is skipped.
            let page = self.compare_page.get().max(1);
            let max = self.compare_scroll_max.get();
            let scroll = match code {
                KeyCode::PageDown => Some((self.compare_scroll + page).min(max)),
                KeyCode::PageUp => Some(self.compare_scroll.saturating_sub(page).min(max)),
                KeyCode::Home => Some(0),
                KeyCode::End => Some(max),
                _ => None,
            };
            if let Some(scroll) = scroll {
                self.compare_scroll = scroll;
                return;
            }
        }
        let key = match code {
            KeyCode::Char(' ') => "Space".to_string(),
            KeyCode::Char(c) => format!("`{c}`"),
            KeyCode::F(n) => format!("F{n}"),
            other => format!("{other:?}"),
        };
        // Nothing to say for a bare modifier, and an unsaved ranking's warning stays.
        if matches!(code, KeyCode::Modifier(_) | KeyCode::Null) || self.status_is_sticky() {
            return;
        }
        self.status = Some(format!("{key} does nothing here: ? lists the keys"));
    }

    /// The action itself; `skip_asked` says whether `x` was asked about just before.
    fn act(&mut self, action: Action, skip_asked: bool) -> Effect {
        match action {
            Action::Help => {
                self.help = true;
                Effect::None
            }
            Action::Compare => {
                self.compare = !self.compare;
                self.compare_scroll = 0;
                Effect::None
            }
            Action::Play => {
                self.playing = match (self.playing, self.has_motion()) {
                    (None, true) if !self.preview_shown.get() => {
                        self.status = Some(
                            "the motion preview shows in windows of 120 × 36 and up; o then a \
                             digit replays a row in Rerun"
                                .into(),
                        );
                        None
                    }
                    (None, true) => Some(Instant::now()),
                    (None, false) => {
                        self.status = Some("this set has no motion to play".into());
                        None
                    }
                    (Some(_), _) => None,
                };
                Effect::None
            }
            Action::Back => {
                self.compare = false;
                self.compare_scroll = 0;
                Effect::None
            }
            Action::Pick(n) => {
                self.pick(n);
                Effect::None
            }
            Action::Confirm => {
                if self.complete() {
                    self.submit()
                } else {
                    self.pick(self.highlight);
                    Effect::None
                }
            }
            Action::SubmitTop => {
                if self.query.is_none() {
                    Effect::None
                } else if self.picks.is_empty() {
                    self.status = Some("top-k: pick the best first, then t (x skips)".into());
                    Effect::None
                } else {
                    self.submit()
                }
            }
            Action::Skip => {
                if self.query.is_none() {
                    return Effect::None;
                }
                if !self.picks.is_empty() && !skip_asked {
                    // A skip drops the picks: ask once, as quitting does.
                    self.skip_asked = true;
                    let n = self.picks.len();
                    self.status = Some(format!(
                        "{SKIP_PROMPT}x again skips this query and drops {n} pick{}",
                        if n == 1 { "" } else { "s" }
                    ));
                    return Effect::None;
                }
                self.picks.clear();
                self.ties.clear();
                self.tie_next = false;
                self.submit()
            }
            Action::Undo => {
                if self.tie_next {
                    // A pending tie is the last thing asked for: undo takes back that first.
                    self.tie_next = false;
                    self.status = Some(NO_TIE.into());
                } else if self.picks.is_empty() && self.query.is_some() {
                    self.status = Some("nothing to undo: no pick yet".into());
                } else {
                    self.undo();
                }
                Effect::None
            }
            Action::Tie => {
                if self.query.is_none() {
                    return Effect::None;
                }
                if self.picks.is_empty() {
                    self.status =
                        Some("= ties the next pick with the previous one: pick one first".into());
                } else if self.complete() {
                    // The last place is implied: `=` ties it with the one before (or unties).
                    let last = self.picks.len() - 1;
                    if let Some(at) = self.ties.iter().position(|&p| p == last) {
                        self.ties.remove(at);
                        self.status = Some(NO_TIE.into());
                    } else if let Some(why) = self.tie_refused(last) {
                        self.status = Some(why);
                    } else {
                        self.ties.push(last);
                        self.status = Some(format!("places {last} and {} tie", last + 1));
                    }
                } else if !self.tie_next {
                    if let Some(why) = self.tie_refused(self.picks.len()) {
                        self.status = Some(why);
                        return Effect::None;
                    }
                    self.tie_next = true;
                    self.status = Some(format!("{TIE_PROMPT}{}", self.picks.len()));
                } else {
                    // A second `=` takes the tie back.
                    self.tie_next = false;
                    self.status = Some(NO_TIE.into());
                }
                Effect::None
            }
            Action::Up => {
                self.highlight = self.highlight.saturating_sub(1);
                Effect::None
            }
            Action::Down => {
                if self.highlight + 1 < self.rows() {
                    self.highlight += 1;
                }
                Effect::None
            }
            Action::OpenPrefix => {
                if self.rows() > 0 {
                    self.pending_open = true;
                    self.status = Some(format!("open which? 1-{} (Esc cancels)", self.rows()));
                }
                Effect::None
            }
            Action::Open(n) => match self.query.as_ref().and_then(|q| q.ids.get(n)) {
                Some(id) => {
                    self.status = Some(format!("opening {id} …"));
                    Effect::OpenTrajectory(id.clone())
                }
                None => {
                    self.status = Some(format!("no row {}", n + 1));
                    Effect::None
                }
            },
            Action::OpenQuery => match &self.query {
                Some(q) => {
                    self.status = Some("opening the query as one synced recording …".into());
                    Effect::OpenQuery(q.ids.clone())
                }
                None => Effect::None,
            },
            Action::Quit => Effect::Quit,
        }
    }

    fn pick(&mut self, n: usize) {
        let k = self.rows();
        if self.all_tied() {
            self.status = Some(ALL_TIED.into());
            return;
        }
        if self.complete() {
            let last = self.picks.last().map_or(k, |r| r + 1);
            self.status = Some(format!(
                "the ranking is complete (row {last} last, implied): Enter submits, u takes \
                 back the last pick"
            ));
            return;
        }
        if k == 0 {
            self.status = Some(if self.worker == WorkerState::Done {
                "no query: this session asks no more (q quits)".into()
            } else {
                NO_QUERY_YET.into()
            });
            return;
        }
        if n >= k {
            self.status = Some(format!("no row {} (the rows are 1-{k})", n + 1));
            return;
        }
        if self.picks.contains(&n) {
            self.status = Some(format!("row {} is ranked already", n + 1));
            return;
        }
        if std::mem::take(&mut self.tie_next) && !self.picks.is_empty() {
            self.ties.push(self.picks.len());
        }
        self.clear_tie_prompt();
        self.picks.push(n);
        // The last place is implied once K − 1 are ranked.
        if self.picks.len() + 1 == k {
            if let Some(last) = (0..k).find(|r| !self.picks.contains(r)) {
                self.picks.push(last);
            }
        }
        if let Some(next) = (0..k).find(|r| !self.picks.contains(r)) {
            self.highlight = next;
        }
    }

    /// Why place `at` (0-based) may not tie with the place before, if it may not: the
    /// likelihood sums over every order within the tiers, up to [`MAX_TIED_ORDERS`] of them.
    ///
    /// [`MAX_TIED_ORDERS`]: crate::model::MAX_TIED_ORDERS
    fn tie_refused(&self, at: usize) -> Option<String> {
        let mut ties = self.ties.clone();
        ties.push(at);
        // The query's real size: a last tier is free only when it holds every item left.
        let placed = at.max(1) + 1;
        let probe = Answer {
            query: (0..self.rows().max(placed)).collect(),
            ranking: (0..placed).collect(),
            ties,
        };
        probe.check_ties().err().map(|why| {
            format!("no tie: {why} (a tier of up to 6 trajectories; rank the rest in order)")
        })
    }

    fn undo(&mut self) {
        let k = self.rows();
        // Undoing a completed ranking also takes back the implied last place.
        if self.complete() && k >= 2 {
            self.picks.pop();
        }
        if let Some(row) = self.picks.pop() {
            self.highlight = row;
        }
        let n = self.picks.len();
        self.ties.retain(|&p| p < n);
        self.tie_next = false;
        self.clear_tie_prompt();
    }

    /// Drops the status line of `=` once the tie it announced is used or undone.
    fn clear_tie_prompt(&mut self) {
        if self.status.as_deref().is_some_and(|s| {
            s.starts_with(TIE_PROMPT)
                || s == NO_TIE
                || (s.starts_with("places ") && s.ends_with(" tie"))
        }) {
            self.status = None;
        }
    }

    fn submit(&mut self) -> Effect {
        let Some(q) = &self.query else {
            return Effect::None;
        };
        self.rows_of_last = q.ids.len();
        let items = &q.step.selection.query;
        let answer = Answer {
            query: items.clone(),
            ranking: self.picks.iter().map(|&p| items[p]).collect(),
            ties: self.ties.clone(),
        };
        if !answer.ranking.is_empty() && answer.factors() == 0 {
            // One tier of every trajectory shown says nothing about which is better.
            self.status = Some(ALL_TIED.into());
            return Effect::None;
        }
        Effect::Submit(Submission {
            index: q.step.index,
            role: q.step.role,
            answer,
            seconds: q.shown_at.elapsed().as_secs_f64(),
        })
    }

    /// The loop stored the submission durably and asked the worker for `generation`.
    pub fn submitted(&mut self, generation: u64, now: Instant) {
        if let Some(q) = self.query.take() {
            self.information
                .push(q.step.selection.information.unwrap_or(0.0).max(0.0));
        }
        self.answers += 1;
        let (picked, rows) = (self.picks.len(), self.rows_of_last);
        if picked == 0 {
            self.skipped += 1;
        }
        self.picks.clear();
        self.ties.clear();
        self.tie_next = false;
        self.highlight = 0;
        self.generation = generation;
        self.worker = WorkerState::Busy(Stage::Sampling);
        self.submitted_at = Some(now);
        self.unsaved = false;
        // Rankings are counted apart from skips, as the header counts them.
        let ranking = self.answers - self.skipped;
        self.status = Some(match picked {
            0 => format!("saved query {} as skipped", self.answers),
            k if k < rows => format!("saved ranking {ranking} (top {k})"),
            _ => format!("saved ranking {ranking}"),
        });
    }

    /// Applies a worker event; stale generations are dropped.
    pub fn apply(&mut self, event: WorkerEvent, now: Instant) -> Effect {
        if event.generation() != self.generation {
            return Effect::None;
        }
        match event {
            WorkerEvent::Stage { stage, .. } => {
                self.worker = WorkerState::Busy(stage);
                Effect::None
            }
            WorkerEvent::Ready { step, .. } => {
                self.compute_ms = Some(step.posterior_ms + step.query_ms);
                self.latency_ms = self
                    .submitted_at
                    .take()
                    .map(|t| now.saturating_duration_since(t).as_secs_f64() * 1e3);
                let low = step.selection.information.zip(self.stop_below);
                if let Some((information, threshold)) = low.filter(|(i, t)| i < t) {
                    // The stopping rule: more queries would pay too little.
                    self.query = None;
                    self.worker = WorkerState::Done;
                    let why = format!(
                        "the next query carries {information:.2} nats, below --stop-below \
                         {threshold}"
                    );
                    self.status = Some(format!(
                        "{why}: done. q quits; resume with a lower threshold to go on"
                    ));
                    self.stopped = Some(why);
                    return Effect::None;
                }
                self.show(*step, now);
                self.worker = WorkerState::Ready;
                Effect::None
            }
            WorkerEvent::Map {
                map, modes_in_use, ..
            } => {
                self.map = Some(map);
                self.modes_in_use = modes_in_use;
                Effect::None
            }
            WorkerEvent::Complete { study, .. } => {
                self.worker = WorkerState::Done;
                self.query = None;
                match study {
                    Some(result) => {
                        self.study = Some(result.clone());
                        Effect::StoreStudy(result)
                    }
                    None => {
                        self.status = Some(
                            "every distinct query of this set has been asked: the session is \
                             complete (q quits)"
                                .into(),
                        );
                        Effect::None
                    }
                }
            }
            WorkerEvent::Failed { message, .. } => {
                self.worker = WorkerState::Failed(message);
                Effect::None
            }
        }
    }

    fn show(&mut self, step: Step, now: Instant) {
        let items = &step.selection.query;
        let ids = items
            .iter()
            .map(|&i| {
                self.dataset
                    .trajectories
                    .get(i)
                    .map_or_else(|| format!("#{i}"), |t| t.id.clone())
            })
            .collect();
        let raw = items
            .iter()
            .map(|&i| {
                self.dataset
                    .trajectories
                    .get(i)
                    .map_or_else(Vec::new, |t| t.features.clone())
            })
            .collect();
        let z = items
            .iter()
            .map(|&i| {
                if i < self.features.n() {
                    self.features.row(i).to_vec()
                } else {
                    Vec::new()
                }
            })
            .collect();
        let did = items
            .iter()
            .map(|&i| self.descriptions.get(i).cloned().flatten())
            .collect();
        self.query = Some(Shown {
            links: vec![None; items.len()],
            did,
            step,
            ids,
            raw,
            z,
            shown_at: now,
        });
        self.picks.clear();
        self.ties.clear();
        self.tie_next = false;
        self.highlight = 0;
        if self.status.as_deref() == Some(NO_QUERY_YET) {
            self.status = None;
        }
        if self.playing.is_some() {
            // A playback goes on with the new rows, from their start.
            self.playing = Some(now);
        }
    }

    /// Sets the recording links of the current rows.
    pub fn set_links(&mut self, links: Vec<Option<String>>) {
        if let Some(q) = &mut self.query {
            if links.len() == q.ids.len() {
                q.links = links;
            }
        }
    }

    /// Advances the spinner (called on idle ticks while the worker is busy).
    pub fn tick(&mut self) {
        self.spinner = self.spinner.wrapping_add(1);
    }

    /// Whether the worker is computing.
    pub fn busy(&self) -> bool {
        matches!(self.worker, WorkerState::Starting | WorkerState::Busy(_))
    }
}
