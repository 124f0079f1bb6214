//! The full help screen, generated from the keymap.

use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, Paragraph, Widget};

use super::{DIM, KEY, TITLE};
use crate::tui::app::App;
use crate::tui::keymap;

pub(super) fn render(app: &App, area: Rect, buf: &mut Buffer) {
    let inner = Block::bordered().inner(area);
    // The task in full (the main screen may have cut a long one), then the keys.
    let mut lines = if super::header::task_line(app).spans.is_empty() {
        Vec::new()
    } else {
        let mut t = super::header::task_lines(app, inner.width);
        t.push(Line::raw(""));
        t
    };
    let keys_and_resume = keymap::help_lines(app.info.query_size).len() + 2;
    // The introduction only where everything else fits too.
    if lines.len() + keys_and_resume + 3 <= usize::from(inner.height) {
        lines.extend([
            Line::raw("Rank the trajectories best first for the task shown. Pick them one by one;"),
            Line::raw("the last is implied. The session is saved after every submitted ranking."),
            Line::raw(""),
        ]);
    }
    let lines_k = keymap::help_lines(app.info.query_size);
    let w = lines_k
        .iter()
        .map(|(k, _)| crate::text::display_width(k))
        .max()
        .unwrap_or(0);
    // Each key's line wraps under its description, not under the keys.
    let mut key_lines = Vec::new();
    for (keys, help) in lines_k {
        let line = Line::from(vec![
            Span::styled(format!("  {keys:<w$}  "), KEY),
            Span::raw(help),
        ]);
        key_lines.extend(super::wrap_words_hanging(line, inner.width, w + 4));
    }
    lines.push(Line::raw(""));
    lines.push(Line::styled(
        format!(
            "resume later: mixrank annotate --session {}",
            crate::text::shell_word(&app.info.session_path)
        ),
        DIM,
    ));
    // Wrapped here, so the count of lines is exact (scrolling stops at the end).
    let resume = lines.split_off(lines.len() - 2);
    let mut lines: Vec<Line> = lines
        .into_iter()
        .flat_map(|l| super::wrap_words(l, inner.width))
        .collect();
    lines.extend(key_lines);
    lines.extend(
        resume
            .into_iter()
            .flat_map(|l| super::wrap_words(l, inner.width)),
    );
    let total = lines.len() as u16;
    let text = Paragraph::new(lines);
    let last_top = total.saturating_sub(inner.height);
    app.help_scroll_max.set(last_top);
    let top = app.help_scroll.min(last_top);
    let title = if last_top == 0 {
        " Help · any key closes ".to_string()
    } else {
        format!(
            " Help · ↑↓ PgUp PgDn scroll (lines {}–{} of {total}) · other keys close ",
            top + 1,
            (top + inner.height).min(total)
        )
    };
    Block::bordered()
        .title(Span::styled(title, TITLE))
        .render(area, buf);
    text.scroll((top, 0)).render(inner, buf);
}
