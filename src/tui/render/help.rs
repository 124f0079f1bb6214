//! The full help screen, generated from the keymap.

use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, Paragraph, Widget, Wrap};

use super::{DIM, KEY, TITLE};
use crate::tui::app::App;
use crate::tui::keymap;

pub(super) fn render(app: &App, area: Rect, buf: &mut Buffer) {
    let block = Block::bordered().title(Span::styled(" Help · any key closes ", TITLE));
    let inner = block.inner(area);
    block.render(area, buf);
    let mut lines = vec![
        Line::raw("Rank the trajectories best first for the task shown. Pick them one by one;"),
        Line::raw("the last is implied. The session is saved after every submitted ranking."),
        Line::raw(""),
    ];
    let lines_k = keymap::help_lines(app.info.query_size);
    let w = lines_k
        .iter()
        .map(|(k, _)| k.chars().count())
        .max()
        .unwrap_or(0);
    for (keys, help) in lines_k {
        lines.push(Line::from(vec![
            Span::styled(format!("  {keys:<w$}  "), KEY),
            Span::raw(help),
        ]));
    }
    lines.push(Line::raw(""));
    lines.push(Line::styled(
        format!(
            "resume later: mixrank annotate --session {}",
            crate::text::shell_word(&app.info.session_path)
        ),
        DIM,
    ));
    Paragraph::new(lines)
        .wrap(Wrap { trim: false })
        .render(inner, buf);
}
