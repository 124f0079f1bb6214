//! The status line (worker state, last update's time, messages) and the key-hint footer.

use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::text::{Line, Span};
use ratatui::widgets::{Paragraph, Widget};

use super::{BAD, DIM, GOOD, KEY, SPINNER};
use crate::session::Stage;
use crate::tui::app::{App, WorkerState};
use crate::tui::keymap;

/// The most lines the status may take; a longer message (a path, an install command) wraps
/// into them instead of being cut at the screen's edge.
const MAX_LINES: u16 = 3;

/// How many lines the status needs at `width` (1 to [`MAX_LINES`]).
pub(super) fn height(app: &App, width: u16) -> u16 {
    (status_lines(app, width).len() as u16).clamp(1, MAX_LINES)
}

pub(super) fn render(app: &App, area: Rect, buf: &mut Buffer) {
    Paragraph::new(status_lines(app, area.width)).render(area, buf);
}

/// The status wrapped to `width`, its continuation lines under the text after the state's dot.
/// A message too long for [`MAX_LINES`] goes without the update's times beside it, then without
/// the indent, so that its end (often a path or a command to run) is cut only when even that
/// does not fit.
fn status_lines(app: &App, width: u16) -> Vec<Line<'static>> {
    let fits = |lines: &Vec<Line<'static>>| lines.len() <= MAX_LINES as usize;
    let lines = super::wrap_words_hanging(status_line(app, true), width, 3);
    if fits(&lines) || app.status.is_none() {
        return lines;
    }
    let untimed = super::wrap_words_hanging(status_line(app, false), width, 3);
    if fits(&untimed) {
        return untimed;
    }
    super::wrap_words_hanging(status_line(app, false), width, 0)
}

fn status_line(app: &App, times: bool) -> Line<'static> {
    let spin = SPINNER[app.spinner % SPINNER.len()];
    let mut spans = match &app.worker {
        WorkerState::Starting => vec![Span::raw(format!(" {spin} starting"))],
        WorkerState::Busy(Stage::Sampling) => vec![Span::raw(format!(" {spin} sampling"))],
        WorkerState::Busy(Stage::Choosing) => {
            vec![Span::raw(format!(" {spin} choosing next query"))]
        }
        WorkerState::Busy(Stage::Evaluating) => {
            vec![Span::raw(format!(" {spin} evaluating the study"))]
        }
        WorkerState::Ready => vec![Span::styled(" ● ready", GOOD)],
        WorkerState::Done => vec![Span::styled(" ● done", GOOD)],
        WorkerState::Failed(_) => vec![Span::styled(" ● failed", BAD)],
    };
    // In a study the times would tell apart the two learners' queries (a learner whose
    // posterior did not change answers at once), as the posterior panel would.
    if let Some(ms) = app.latency_ms.filter(|_| times && !app.info.study) {
        let compute = app
            .compute_ms
            .map_or(String::new(), |c| format!(", compute {c:.0} ms"));
        spans.push(Span::styled(
            format!(" · last update {ms:.0} ms{compute}"),
            DIM,
        ));
    }
    if let Some(s) = &app.status {
        spans.push(Span::raw(" · "));
        spans.push(Span::raw(crate::text::escape_control(s).into_owned()));
    }
    Line::from(spans)
}

/// Footer hints dropped first when the line is too narrow; rank, submit, help and quit stay,
/// and the answers a person can give (tie, top-k, skip) go last.
const DROPPED_FIRST: [&str; 9] = [
    "play", "move", "sync", "compare", "open", "undo", "tie", "top-k", "skip",
];

/// The footer; `preview` says whether the motion preview is on screen (else `p` is not hinted).
pub(super) fn render_footer(app: &App, area: Rect, buf: &mut Buffer, preview: bool) {
    let mut hints = keymap::hints(app.info.query_size);
    if app.query.is_none() {
        // No query on screen (one is coming, or none will): only the keys that do something.
        hints.retain(|(_, w)| matches!(*w, "help" | "quit"));
    }
    if !preview {
        hints.retain(|(_, w)| *w != "play");
    }
    let width = |hints: &[(String, &str)]| -> usize {
        1 + hints
            .iter()
            .map(|(key, word)| {
                crate::text::display_width(key) + crate::text::display_width(word) + 3
            })
            .sum::<usize>()
    };
    for word in DROPPED_FIRST {
        if width(&hints) <= area.width as usize {
            break;
        }
        hints.retain(|(_, w)| *w != word);
    }
    let mut spans = vec![Span::raw(" ")];
    for (key, word) in hints {
        spans.push(Span::styled(key, KEY));
        spans.push(Span::styled(format!(" {word}  "), DIM));
    }
    Paragraph::new(Line::from(spans)).render(area, buf);
}
