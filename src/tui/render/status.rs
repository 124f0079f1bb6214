//! The status line (worker state, last update's time, messages) and the key-hint footer.

use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::text::{Line, Span};
use ratatui::widgets::{Paragraph, Widget};

use super::{BAD, DIM, GOOD, KEY, SPINNER};
use crate::session::Stage;
use crate::tui::app::{App, WorkerState};
use crate::tui::keymap;

pub(super) fn render(app: &App, area: Rect, buf: &mut Buffer) {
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
    if let Some(ms) = app.latency_ms {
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
    Paragraph::new(Line::from(spans)).render(area, buf);
}

pub(super) fn render_footer(app: &App, area: Rect, buf: &mut Buffer) {
    let mut spans = vec![Span::raw(" ")];
    for (key, word) in keymap::hints(app.info.query_size) {
        spans.push(Span::styled(key, KEY));
        spans.push(Span::styled(format!(" {word}  "), DIM));
    }
    Paragraph::new(Line::from(spans)).render(area, buf);
}
