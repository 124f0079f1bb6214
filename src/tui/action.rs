//! The verbs of the interface (what a key means) and the effects of a state transition (what
//! the event loop must do outside the pure state).

use crate::model::Answer;
use crate::session::{Role, StudyResult};

/// What the annotator asked for. Positions are 0-based rows of the current query.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Action {
    /// Rank row `n` next (digit `n + 1`).
    Pick(usize),
    /// Enter: submit a complete ranking, or pick the highlighted row.
    Confirm,
    /// Submit the picks so far as the best k, in order, the rest unranked (top-k).
    SubmitTop,
    /// "Can't tell": store the query as skipped; it is never asked again and teaches nothing.
    Skip,
    /// Take back the last pick within the query.
    Undo,
    /// `=`: the next pick ties with the previous one (joins its tier).
    Tie,
    /// Move the highlight up.
    Up,
    /// Move the highlight down.
    Down,
    /// `o`: the next digit opens that row in the viewer.
    OpenPrefix,
    /// Open row `n` in the viewer.
    Open(usize),
    /// Open the whole query as one synced recording.
    OpenQuery,
    /// Toggle the help screen.
    Help,
    /// Toggle the comparison view: features as rows, the query's trajectories as columns.
    Compare,
    /// Play the highlighted row's motion in the preview panel at real speed, or stop it.
    Play,
    /// Close the help or cancel a pending `o`.
    Back,
    /// Save and quit.
    Quit,
}

/// A ranking ready to be stored and learned from.
#[derive(Debug, Clone, PartialEq)]
pub struct Submission {
    /// The query's index in the session.
    pub index: usize,
    /// What the query was for.
    pub role: Role,
    /// The items and the ranking as item indices: full, top-k (the first places), or empty
    /// for a skip.
    pub answer: Answer,
    /// Seconds from showing the query to submitting.
    pub seconds: f64,
}

/// What the event loop must do after a transition.
#[derive(Debug, Clone, PartialEq)]
pub enum Effect {
    /// Nothing beyond redrawing.
    None,
    /// Store the ranking durably, then ask the worker for the next query.
    Submit(Submission),
    /// Replay one trajectory (by id).
    OpenTrajectory(String),
    /// Replay the whole query together (ids in display order).
    OpenQuery(Vec<String>),
    /// Store a completed study's evaluation.
    StoreStudy(StudyResult),
    /// Leave the loop (the session is already saved).
    Quit,
}
