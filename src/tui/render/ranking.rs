//! The ranking built so far, best first.

use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, Paragraph, Widget};

use super::{DIM, GOOD, KEY, TITLE};
use crate::tui::app::App;

pub(super) fn render(app: &App, area: Rect, buf: &mut Buffer) {
    let block = Block::bordered().title(Span::styled(" Ranking (best first) ", TITLE));
    let inner = block.inner(area);
    block.render(area, buf);
    let Some(q) = &app.query else { return };
    let k = q.ids.len();
    let mut lines: Vec<Line> = (0..k)
        .map(|place| match app.picks.get(place) {
            Some(&row) => {
                let implied = app.complete() && place + 1 == k;
                // A tied place shows `=` where its number would be: as good as the one above.
                let number = if app.ties.contains(&place) {
                    "=  ".to_string()
                } else {
                    format!("{}. ", place + 1)
                };
                Line::from(vec![
                    Span::raw(number),
                    Span::styled(format!("[{}] ", row + 1), KEY),
                    Span::raw(crate::text::escape_control(&q.ids[row]).into_owned()),
                    Span::styled(if implied { " (implied)" } else { "" }, DIM),
                ])
            }
            None => Line::styled(format!("{}. …", place + 1), DIM),
        })
        .collect();
    if app.complete() {
        lines.push(Line::styled("Enter submits · u undoes", GOOD));
    } else if app.tie_next {
        lines.push(Line::styled(
            format!("= next pick ties with place {}", app.picks.len()),
            GOOD,
        ));
    }
    // Keep the newest pick visible when the panel is short.
    let h = inner.height as usize;
    let skip = if lines.len() > h {
        app.picks
            .len()
            .saturating_sub(h.saturating_sub(1))
            .min(lines.len() - h)
    } else {
        0
    };
    Paragraph::new(lines.into_iter().skip(skip).collect::<Vec<_>>()).render(inner, buf);
}
