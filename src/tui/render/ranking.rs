//! The ranking built so far, best first.

use ratatui::buffer::Buffer;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, Paragraph, Widget};

use super::{DIM, GOOD, KEY, TITLE};
use crate::tui::app::App;

pub(super) fn render(app: &App, area: Rect, buf: &mut Buffer) {
    // The hint sits in the bottom border, so it never takes a pick's line.
    let hint = if app.all_tied() {
        Some(Line::styled(" all tied: = unties · x skips ", super::BAD))
    } else if app.complete() {
        Some(Line::styled(" Enter submits · u undoes ", GOOD))
    } else if app.tie_next {
        Some(Line::styled(
            format!(" = next pick ties with place {} ", app.picks.len()),
            GOOD,
        ))
    } else {
        None
    };
    let mut block = Block::bordered().title(Span::styled(" Ranking (best first) ", TITLE));
    if let Some(hint) = hint {
        block = block.title_bottom(hint);
    }
    let inner = block.inner(area);
    block.render(area, buf);
    let Some(q) = &app.query else { return };
    let k = q.ids.len();
    let picked: Vec<Line> = app
        .picks
        .iter()
        .enumerate()
        .map(|(place, &row)| {
            let implied = app.complete() && place + 1 == k;
            // A tied place shows `=` where its number would be: as good as the one above.
            let number = if app.ties.contains(&place) {
                "=  ".to_string()
            } else {
                format!("{}. ", place + 1)
            };
            let key = format!("[{}] ", row + 1);
            let suffix = if implied { " (implied)" } else { "" };
            // An id longer than the line keeps both ends, as in the table: ids of one set
            // often differ only at the end.
            let room = usize::from(inner.width).saturating_sub(
                crate::text::display_width(&number)
                    + crate::text::display_width(&key)
                    + crate::text::display_width(suffix),
            );
            let id = super::keep_ends(&crate::text::escape_control(&q.ids[row]), room);
            Line::from(vec![
                Span::raw(number),
                Span::styled(key, KEY),
                Span::raw(id),
                Span::styled(suffix, DIM),
            ])
        })
        .collect();
    let open: Vec<Line> = (app.picks.len()..k)
        .map(|place| Line::styled(format!("{}. …", place + 1), DIM))
        .collect();
    let h = inner.height as usize;
    if picked.len() + open.len() <= h {
        Paragraph::new([picked, open].concat()).render(inner, buf);
        return;
    }
    // Short of room: the places still open share one line, and the picks (which the person
    // checks before submitting, the best first) go into columns where one is too short.
    let mut lines = picked;
    if !open.is_empty() {
        let first = app.picks.len() + 1;
        lines.push(Line::styled(
            if first == k {
                format!("{k}. …")
            } else {
                format!("{first}.–{k}. …")
            },
            DIM,
        ));
    }
    if lines.len() <= h || h == 0 {
        Paragraph::new(lines).render(inner, buf);
        return;
    }
    // As many columns as it takes. Where a column is narrower than its lines, they keep only
    // the place and the row's key, which say the whole ranking; the ids are in the table.
    let columns = lines.len().div_ceil(h);
    let rows = lines.len().div_ceil(columns);
    let width = usize::from(inner.width) / columns;
    if lines.iter().any(|l| l.width() + 1 > width) {
        for line in &mut lines {
            line.spans.truncate(2);
        }
    }
    let areas =
        Layout::horizontal(vec![Constraint::Ratio(1, columns as u32); columns]).split(inner);
    for (chunk, area) in lines.chunks(rows).zip(areas.iter()) {
        Paragraph::new(chunk.to_vec()).render(*area, buf);
    }
}
