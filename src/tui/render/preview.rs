//! The highlighted row's motion in braille ([`crate::tui::preview`]): each projection of its
//! scene in grey, its path in cyan, and the body (the lander's hull) or a marker where it ends,
//! or, while `p` plays it, where it is at that moment (real speed, looping).

use ratatui::buffer::Buffer;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::style::Color;
use ratatui::symbols::Marker;
use ratatui::text::Span;
use ratatui::widgets::canvas::{Canvas, Line as CanvasLine, Points};
use ratatui::widgets::{Block, Paragraph, Widget};

use super::{cut, DIM, TITLE};
use crate::tui::app::App;
use crate::tui::preview::Projection;

/// Narrower than this, a projection is not drawn (the panel says so).
const MIN_VIEW_WIDTH: u16 = 12;

pub(super) fn render(app: &App, area: Rect, buf: &mut Buffer) {
    let row = app.highlight + 1;
    let Some(preview) = app.preview() else {
        let block = Block::bordered().title(Span::styled(" Motion ", TITLE));
        let inner = block.inner(area);
        block.render(area, buf);
        // Without a query there is no row to show, which is not the row's fault.
        if app.query.is_some() {
            Paragraph::new(Span::styled("no motion for this row", DIM)).render(inner, buf);
        }
        return;
    };
    let duration = preview.duration();
    let now = app.playback_secs(duration);
    let frame = preview.frame_at(now.unwrap_or(duration));
    let (clock, key) = match now {
        Some(t) => (format!("{:.1}/{duration:.1} s", t.min(duration)), "p stops"),
        None => (format!("{duration:.1} s"), "p plays"),
    };
    // The row's key as the table shows it, then its id (ids are often numbers too).
    let id = app
        .query
        .as_ref()
        .and_then(|q| q.ids.get(app.highlight))
        .map(|id| format!(" {}", crate::text::escape_control(id)))
        .unwrap_or_default();
    // The longest wording that fits: the key's hint goes first, then the words.
    let room = (area.width as usize).saturating_sub(2);
    let wordings = [
        format!(" Motion of [{row}]{id} · {clock}, {key} "),
        format!(" Motion of [{row}]{id} · {clock} "),
        format!(" [{row}]{id} · {clock} "),
    ];
    let title = wordings
        .iter()
        .find(|w| crate::text::display_width(w) <= room)
        .cloned()
        .unwrap_or_else(|| cut(&wordings[2], room));
    let block = Block::bordered().title(Span::styled(title, TITLE));
    let inner = block.inner(area);
    block.render(area, buf);
    let n = preview.projections.len().max(1) as u16;
    let fitting = (inner.width / MIN_VIEW_WIDTH).clamp(1, n);
    let areas = Layout::horizontal(vec![
        Constraint::Ratio(1, u32::from(fitting));
        fitting as usize
    ])
    .split(inner);
    for (p, &view) in preview.projections.iter().zip(areas.iter()) {
        draw(p, frame, view, buf);
    }
}

/// Every row's motion, small, side by side (large screens): each row's first projection with
/// its number and id, the highlighted one's title in colour.
pub(super) fn render_strip(app: &App, area: Rect, buf: &mut Buffer) {
    let Some(q) = &app.query else { return };
    let k = q.ids.len().max(1) as u32;
    let cells = Layout::horizontal(vec![Constraint::Ratio(1, k); k as usize]).split(area);
    for (row, cell) in cells.iter().enumerate().take(q.ids.len()) {
        let style = if row == app.highlight {
            super::HIGHLIGHT
        } else {
            TITLE
        };
        let title = format!(
            " [{}] {} ",
            row + 1,
            crate::text::escape_control(&q.ids[row])
        );
        let block =
            Block::bordered().title(Span::styled(cut(&title, cell.width as usize - 2), style));
        let inner = block.inner(*cell);
        block.render(*cell, buf);
        if let Some(p) = app.preview_of(row) {
            if let Some(first) = p.projections.first() {
                let frame = p.frame_at(p.duration());
                draw(first, frame, inner, buf);
            }
        }
    }
}

/// One projection: its title on the first line, the drawing below.
fn draw(p: &Projection, frame: usize, area: Rect, buf: &mut Buffer) {
    if area.height < 3 {
        return;
    }
    let [title, body] = Layout::vertical([Constraint::Length(1), Constraint::Min(1)]).areas(area);
    Paragraph::new(Span::styled(cut(&p.title, title.width as usize), DIM)).render(title, buf);
    let shown = &p.path[..(frame + 1).min(p.path.len())];
    Canvas::default()
        .marker(Marker::Braille)
        .x_bounds(p.x)
        .y_bounds(p.y)
        .paint(|ctx| {
            for line in &p.scenery {
                for w in line.windows(2) {
                    ctx.draw(&CanvasLine::new(
                        w[0].0,
                        w[0].1,
                        w[1].0,
                        w[1].1,
                        Color::DarkGray,
                    ));
                }
            }
            ctx.layer();
            for w in shown.windows(2) {
                ctx.draw(&CanvasLine::new(
                    w[0].0,
                    w[0].1,
                    w[1].0,
                    w[1].1,
                    Color::Cyan,
                ));
            }
            ctx.layer();
            match p.body.get(frame) {
                // The body at the frame shown: the final pose when nothing plays.
                Some(outline) => {
                    for w in outline.windows(2) {
                        ctx.draw(&CanvasLine::new(
                            w[0].0,
                            w[0].1,
                            w[1].0,
                            w[1].1,
                            Color::Yellow,
                        ));
                    }
                }
                None => {
                    if let Some(&(x, y)) = shown.last() {
                        let marker =
                            Span::styled("●", ratatui::style::Style::new().fg(Color::Yellow));
                        ctx.print(x, y, marker);
                    }
                }
            }
            if shown.len() == 1 {
                ctx.draw(&Points {
                    coords: shown,
                    color: Color::Cyan,
                });
            }
        })
        .render(body, buf);
}
