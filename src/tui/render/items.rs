//! The query's trajectories as rows (key, rank, id, feature bars, replay link) and the
//! highlighted row's raw features (a pane when wide, lines below when narrow).

use ratatui::buffer::Buffer;
use ratatui::layout::{Constraint, Rect};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, Cell, Paragraph, Row, Table, Widget, Wrap};

use super::{bar, compact, cut_names, keep_ends, DIM, HIGHLIGHT, KEY, SPINNER, TITLE};
use crate::text::pad_to_width;
use crate::tui::app::{App, WorkerState};

/// The text of a row's replay link.
const LINK_TEXT: &str = "rerun↗";
/// The narrowest "what it did" column shown.
const DID_MIN: usize = 8;

pub(super) fn render(app: &App, area: Rect, buf: &mut Buffer) {
    let title = match &app.query {
        Some(q) => format!(" Trajectories ({}) ", q.ids.len()),
        None => " Trajectories ".to_string(),
    };
    let block = Block::bordered().title(Span::styled(title, TITLE));
    let Some(q) = &app.query else {
        let inner = block.inner(area);
        block.render(area, buf);
        waiting(app, inner, buf);
        return;
    };
    let Columns {
        did,
        link,
        id_w,
        bars_w,
        tight,
        did_w,
    } = Columns::at(app, q, area.width);
    let mut heads = vec![
        Cell::from("key"),
        Cell::from("#"),
        Cell::from("id"),
        // One bar per feature, in the order of the feature list beside or below (c compares).
        Cell::from("features"),
    ];
    if did {
        heads.push(Cell::from("what it did"));
    }
    if link {
        heads.push(Cell::from("replay"));
    }
    let header = Row::new(heads).style(DIM);
    let rows: Vec<Row> = q
        .ids
        .iter()
        .enumerate()
        .map(|(r, id)| {
            let rank = app
                .picks
                .iter()
                .position(|&p| p == r)
                // As in the ranking panel: a place tied with the one before shows `=`.
                .map_or(String::new(), |p| {
                    if app.ties.contains(&p) {
                        "=".to_string()
                    } else {
                        format!("{}", p + 1)
                    }
                });
            let bars: Vec<Span> = q.z[r]
                .iter()
                .flat_map(|&z| {
                    let (c, s) = bar(z);
                    [Span::styled(c, s), Span::raw(if tight { "" } else { " " })]
                })
                .collect();
            let link_text = if q.links.get(r).is_some_and(Option::is_some) {
                LINK_TEXT
            } else {
                "-"
            };
            let picked = app.picks.contains(&r);
            let mut cells = vec![
                Cell::from(Span::styled(format!("[{}]", r + 1), KEY)),
                Cell::from(rank),
                Cell::from(keep_ends(&crate::text::escape_control(id), id_w)),
                Cell::from(Line::from(bars)),
            ];
            if did {
                let words = q.did.get(r).cloned().flatten().unwrap_or_default();
                let words = crate::text::escape_control(&words).into_owned();
                cells.push(Cell::from(super::cut(&words, did_w.max(1))));
            }
            if link {
                cells.push(Cell::from(link_text));
            }
            let row = Row::new(cells);
            let row = if picked { row.style(DIM) } else { row };
            if r == app.highlight && !app.complete() {
                row.style(HIGHLIGHT)
            } else {
                row
            }
        })
        .collect();
    let mut widths = vec![
        Constraint::Length(3),
        Constraint::Length(2),
        Constraint::Length(id_w as u16),
        Constraint::Length(bars_w as u16),
    ];
    if did {
        widths.push(Constraint::Min(DID_MIN as u16));
    } else {
        widths[2] = Constraint::Min(id_w as u16);
    }
    if link {
        widths.push(Constraint::Length(
            crate::text::display_width(LINK_TEXT) as u16
        ));
    }
    let table = Table::new(rows, widths).header(header).block(block);
    Widget::render(table, area, buf);
}

/// Which of the rows' columns show at a width, and how wide the id, bars and words are.
struct Columns {
    /// What each did.
    did: bool,
    /// The replay link.
    link: bool,
    /// The id column (an id is cut to it, keeping its ends).
    id_w: usize,
    bars_w: usize,
    /// Bars side by side, without spaces.
    tight: bool,
    did_w: usize,
}

impl Columns {
    /// Where the rows are too narrow for every column, what each did goes first (it needs
    /// DID_MIN or more), then the replay link (`o` and a digit still open it), then ids are
    /// cut, keeping their ends: the keys and places keep their widths, and the bars as many
    /// as they can.
    fn at(app: &App, q: &crate::tui::app::Shown, width: u16) -> Columns {
        let d = app.feature_names.len();
        let full_id = id_width(q);
        let bars_min = d.max(8);
        let link_w = crate::text::display_width(LINK_TEXT);
        // Inside the border, less one space between each of `columns` columns.
        let room = |columns: usize| usize::from(width).saturating_sub(2 + columns - 1);
        let did = q.did.iter().any(Option::is_some)
            && room(6) >= 5 + full_id + bars_min + DID_MIN + link_w;
        let link = did || room(5) >= 5 + full_id + bars_min + link_w;
        let inner = room(4 + usize::from(did) + usize::from(link));
        let link_w = if link { link_w } else { 0 };
        // Ids give way to the bars down to 8 characters; bars that still do not fit are cut.
        let id_w = full_id
            .min(inner.saturating_sub(5 + bars_min + link_w))
            .max(full_id.min(8));
        let fixed = 3 + 2 + id_w + link_w;
        // A bar and a space per feature; where that leaves too little room, bars side by side.
        let spaced = (2 * d).max(8);
        let tight = inner < fixed + spaced + if did { DID_MIN } else { 0 };
        let bars_w = if tight { bars_min } else { spaced }.min(inner.saturating_sub(fixed));
        let rest = inner.saturating_sub(fixed + bars_w);
        Columns {
            did,
            link,
            // Without words beside them, ids take the room left (an id longer than 20 shows
            // whole where it fits).
            id_w: if did { id_w } else { id_w + rest },
            bars_w,
            tight,
            did_w: if did { rest } else { 0 },
        }
    }
}

/// The id column: as wide as the longest id (up to 20); the rest goes to what each did.
fn id_width(q: &crate::tui::app::Shown) -> usize {
    q.ids
        .iter()
        .map(|id| crate::text::display_width(&crate::text::escape_control(id)))
        .max()
        .unwrap_or(2)
        .clamp(2, 20)
}

/// The width the rows take to show every row's whole description (border included); without
/// a query or descriptions, `None`.
pub(super) fn wanted_width(app: &App) -> Option<u16> {
    let q = app.query.as_ref()?;
    let did = q
        .did
        .iter()
        .flatten()
        .map(|w| crate::text::display_width(&crate::text::escape_control(w)))
        .max()?;
    let id_w = id_width(q);
    let bars = (2 * app.feature_names.len()).max(8);
    // Border, five spaces between the six columns, key, rank, id, bars, words, link.
    let width = 2 + 5 + 3 + 2 + id_w + bars + did + crate::text::display_width(LINK_TEXT);
    Some(width.min(usize::from(u16::MAX)) as u16)
}

/// Rewrites each row's link text as an OSC 8 hyperlink. The text is written two characters per
/// cell (ratatui's hyperlink recipe) because the escape sequence has no width of its own.
pub(crate) fn write_hyperlinks(app: &App, area: Rect, buf: &mut Buffer) {
    let Some(q) = &app.query else { return };
    if !Columns::at(app, q, area.width).link {
        // Too narrow for the link column: the bars are there.
        return;
    }
    let width = crate::text::display_width(LINK_TEXT) as u16;
    // Inside the border, after the header row; the link column is the last, right-aligned by
    // the table layout when there is room.
    let inner = Rect {
        x: area.x + 1,
        y: area.y + 1,
        width: area.width.saturating_sub(2),
        height: area.height.saturating_sub(2),
    };
    if inner.width < width {
        return;
    }
    let x0 = inner.x + inner.width - width;
    let chars: Vec<char> = LINK_TEXT.chars().collect();
    for (r, link) in q.links.iter().enumerate() {
        let y = inner.y + 1 + r as u16;
        let Some(url) = link else { continue };
        if y >= inner.y + inner.height {
            break;
        }
        for (i, pair) in chars.chunks(2).enumerate() {
            let text: String = pair.iter().collect();
            if let Some(cell) = buf.cell_mut((x0 + 2 * i as u16, y)) {
                cell.set_symbol(&format!("\x1b]8;;{url}\x1b\\{text}\x1b]8;;\x1b\\"));
            }
        }
    }
}

fn waiting(app: &App, area: Rect, buf: &mut Buffer) {
    let spin = SPINNER[app.spinner % SPINNER.len()];
    let lines = match &app.worker {
        WorkerState::Done => match &app.study {
            Some(result) => crate::session::report::table(result)
                .lines()
                .map(|l| Line::raw(l.to_string()))
                .collect(),
            None => match &app.stopped {
                Some(why) => vec![
                    Line::raw(format!(
                        "Stopped: {why} (the search's estimate for this one query; later \
                         ones may carry more)."
                    )),
                    Line::raw(
                        "Every answer is saved. Press q to quit; resume with a lower \
                         --stop-below, or without it, to go on.",
                    ),
                ],
                None => vec![Line::raw(
                    "Session complete: every distinct query of this set has been asked, and \
                     every answer is saved. Press q to quit.",
                )],
            },
        },
        WorkerState::Failed(m) => vec![Line::styled(format!("error: {m}"), super::BAD)],
        // The same stage as the status line names.
        WorkerState::Busy(crate::session::Stage::Sampling) | WorkerState::Starting => {
            vec![Line::raw(format!("{spin} updating the posterior …"))]
        }
        WorkerState::Busy(crate::session::Stage::Evaluating) => {
            vec![Line::raw(format!("{spin} evaluating the study …"))]
        }
        _ => vec![Line::raw(format!("{spin} choosing the next query …"))],
    };
    Paragraph::new(lines)
        .wrap(Wrap { trim: false })
        .render(area, buf);
}

pub(super) fn render_study(result: &crate::session::StudyResult, area: Rect, buf: &mut Buffer) {
    let block = Block::bordered().title(Span::styled(" Study result · q quits ", TITLE));
    let inner = block.inner(area);
    block.render(area, buf);
    let lines: Vec<Line> = crate::session::report::table(result)
        .lines()
        .map(|l| Line::raw(l.to_string()))
        .collect();
    Paragraph::new(lines).render(inner, buf);
}

fn feature_lines(app: &App, width: usize) -> Vec<Line<'static>> {
    let Some(q) = &app.query else {
        return Vec::new();
    };
    let r = app.highlight.min(q.ids.len().saturating_sub(1));
    let name_w = width.saturating_sub(20).clamp(6, 24);
    let names = cut_names(&app.feature_names, name_w);
    names
        .iter()
        .enumerate()
        .map(|(f, name)| {
            let raw = q.raw_value(r, f);
            let z = q.z.get(r).and_then(|v| v.get(f)).copied().unwrap_or(0.0);
            let (c, s) = bar(z);
            Line::from(vec![
                Span::styled(c, s),
                Span::raw(format!(" {} ", pad_to_width(name, name_w))),
                Span::raw(format!("{:>9} ", compact(raw))),
                Span::styled(format!("{z:+.1}σ"), DIM),
            ])
        })
        .collect()
}

pub(super) fn render_detail_pane(app: &App, area: Rect, buf: &mut Buffer) {
    let title = match &app.query {
        Some(q) => format!(
            " [{}] {} ",
            app.highlight + 1,
            crate::text::escape_control(q.ids.get(app.highlight).map_or("", String::as_str))
        ),
        None => " Features ".to_string(),
    };
    let block = Block::bordered().title(Span::styled(title, TITLE));
    let inner = block.inner(area);
    block.render(area, buf);
    let mut lines = feature_lines(app, inner.width as usize);
    let room = inner.height as usize;
    if lines.len() > room && room > 0 {
        // The last line that fits says how many did not (`c` shows more, side by side).
        let more = lines.len() - room + 1;
        lines.truncate(room - 1);
        lines.push(Line::styled(
            format!("… {more} more (c: side by side)"),
            DIM,
        ));
    }
    Paragraph::new(lines).render(inner, buf);
}

pub(super) fn render_detail_lines(app: &App, area: Rect, buf: &mut Buffer) {
    let Some(q) = &app.query else { return };
    let r = app.highlight.min(q.ids.len().saturating_sub(1));
    let spans = vec![Span::styled(
        format!(
            " [{}] {}: ",
            r + 1,
            crate::text::escape_control(q.ids.get(r).map_or("", String::as_str))
        ),
        KEY,
    )];
    // Narrow screens: names and raw values only (the bars above show the z-scores), packed
    // into the lines there are; what does not fit is counted, never dropped in silence.
    let width = usize::from(area.width);
    let rows = usize::from(area.height).max(1);
    let items: Vec<(String, String)> = app
        .feature_names
        .iter()
        .enumerate()
        .map(|(f, name)| {
            (
                format!("{name}="),
                format!("{} ", compact(q.raw_value(r, f))),
            )
        })
        .collect();
    let more = |n: usize| format!("… {n} more (c)");
    let mut lines: Vec<Vec<Span>> = vec![spans];
    let mut used = lines[0]
        .iter()
        .map(|s| crate::text::display_width(&s.content))
        .sum::<usize>();
    for (i, (name, value)) in items.iter().enumerate() {
        let w = crate::text::display_width(name) + crate::text::display_width(value);
        let last_line = lines.len() == rows;
        // On the last line, keep room to say how many are left after this one.
        let reserve = if last_line && i + 1 < items.len() {
            crate::text::display_width(&more(items.len() - i - 1))
        } else {
            0
        };
        if used + w + reserve > width && used > 0 {
            if last_line {
                lines
                    .last_mut()
                    .expect("a line")
                    .push(Span::styled(more(items.len() - i), DIM));
                break;
            }
            lines.push(Vec::new());
            used = 0;
        }
        let line = lines.last_mut().expect("a line");
        line.push(Span::styled(name.clone(), DIM));
        line.push(Span::raw(value.clone()));
        used += w;
    }
    Paragraph::new(lines.into_iter().map(Line::from).collect::<Vec<_>>()).render(area, buf);
}
