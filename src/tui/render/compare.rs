//! The comparison view (`c`): the query's trajectories as columns and every feature as a named
//! row of raw values, the highest of each row marked ▲ and the lowest ▼, since ranking is
//! comparing.

use ratatui::buffer::Buffer;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, Cell, Paragraph, Row, Table, Widget};

use super::{compact, cut, cut_names, keep_ends, BAD, DIM, GOOD, KEY, TITLE};
use crate::tui::app::App;

/// Characters of one value column.
const COLUMN: u16 = 10;

pub(super) fn render(app: &App, area: Rect, buf: &mut Buffer) {
    let Some(q) = &app.query else { return };
    let block = Block::bordered().title(Span::styled(
        " Compare · ▲ highest ▼ lowest of each feature · c or Esc back ",
        TITLE,
    ));
    let inner_w = area.width.saturating_sub(2);
    let k = q.ids.len() as u16;
    // Names get the room the value columns leave, up to the longest name.
    let longest = app
        .feature_names
        .iter()
        .map(|n| crate::text::display_width(n))
        .max()
        .unwrap_or(0) as u16;
    let name_w = inner_w.saturating_sub(k * (COLUMN + 1)).min(longest).max(6);
    // Room the names leave goes to the columns, up to the longest id (Fetch's ids are 20
    // characters: cut to 10, they hid which shelf and speed each column is).
    let longest_id = q
        .ids
        .iter()
        .map(|id| crate::text::display_width(id))
        .max()
        .unwrap_or(0) as u16;
    let spare = inner_w.saturating_sub(name_w + k * (COLUMN + 1)) / k.max(1);
    let column = (COLUMN + spare).min(longest_id.max(COLUMN));
    let rank_of = |r: usize| app.picks.iter().position(|&p| p == r);
    let mut header = vec![Cell::from("")];
    header.extend((0..q.ids.len()).map(|r| {
        // A place tied with the one before is marked as the ranking panel marks it.
        let rank = rank_of(r).map_or(String::new(), |p| {
            let tie = if app.ties.contains(&p) { "=" } else { "" };
            format!(" {tie}#{}", p + 1)
        });
        Cell::from(Span::styled(format!("[{}]{rank}", r + 1), KEY))
    }));
    // Ids cut to the column; where that leaves two alike (Fetch's `middle_s0…`), they keep
    // both ends instead, which is where such ids differ.
    let ids: Vec<String> = q
        .ids
        .iter()
        .map(|id| crate::text::escape_control(id).into_owned())
        .collect();
    let mut shown: Vec<String> = ids.iter().map(|id| cut(id, column as usize)).collect();
    let mut distinct = shown.clone();
    distinct.sort();
    distinct.dedup();
    if distinct.len() < shown.len() {
        shown = ids
            .iter()
            .map(|id| keep_ends(id, column as usize))
            .collect();
    }
    let mut rows = vec![Row::new(
        std::iter::once(Cell::from(Span::styled("id", DIM)))
            .chain(shown.into_iter().map(Cell::from)),
    )];
    for (f, name) in cut_names(&app.feature_names, name_w as usize)
        .into_iter()
        .enumerate()
    {
        let values: Vec<f64> = (0..q.ids.len()).map(|r| q.raw_value(r, f)).collect();
        let finite = values.iter().copied().filter(|v| v.is_finite());
        let hi = finite.clone().fold(f64::NEG_INFINITY, f64::max);
        let lo = finite.fold(f64::INFINITY, f64::min);
        let mut cells = vec![Cell::from(name)];
        cells.extend(values.iter().map(|&v| {
            let text = compact(v);
            let cell = if hi > lo && v == hi {
                Span::styled(format!("{text}▲"), GOOD)
            } else if hi > lo && v == lo {
                Span::styled(format!("{text}▼"), BAD)
            } else {
                Span::raw(text)
            };
            Cell::from(Line::from(cell))
        }));
        rows.push(Row::new(cells));
    }
    let widths: Vec<Constraint> = std::iter::once(Constraint::Length(name_w))
        .chain((0..k).map(|_| Constraint::Length(column)))
        .collect();
    let inner = block.inner(area);
    block.render(area, buf);
    // What each did, one line each below the table (too long for a column), cut with "…".
    let did_w = (inner_w as usize).saturating_sub(4);
    let mut did: Vec<Line> = q
        .did
        .iter()
        .enumerate()
        .filter_map(|(r, d)| {
            let d = d.as_deref()?;
            Some(Line::from(vec![
                Span::styled(format!("[{}] ", r + 1), KEY),
                Span::raw(cut(&crate::text::escape_control(d), did_w)),
            ]))
        })
        .collect();
    // The ids' row stays; the feature rows that fit (the header and a line for the count take
    // two more) start at the scroll, and the line below the table says which are shown.
    let room = (inner.height.saturating_sub(2) as usize).max(1);
    let features = rows.len() - 1;
    let feature_room = room - 1;
    let last_top = features.saturating_sub(feature_room);
    app.compare_scroll_max.set(last_top);
    app.compare_page.set(feature_room);
    let top = app.compare_scroll.min(last_top);
    let shown_features = features.min(feature_room);
    // The ids' row, then the page.
    rows.drain(1..1 + top);
    rows.truncate(room);
    let table_h = (rows.len() as u16 + 1).min(inner.height);
    let [table_area, note_area, did_area] = Layout::vertical([
        Constraint::Length(table_h),
        Constraint::Length(1),
        Constraint::Min(0),
    ])
    .areas(inner);
    Widget::render(
        Table::new(rows, widths).header(Row::new(header).style(DIM)),
        table_area,
        buf,
    );
    if last_top > 0 {
        let range = if shown_features == 0 {
            format!("{features} features")
        } else {
            format!(
                "features {}–{} of {features}",
                top + 1,
                top + shown_features
            )
        };
        Paragraph::new(Line::styled(
            cut(
                &format!("{range}: PgDn / PgUp show the others"),
                inner.width as usize,
            ),
            DIM,
        ))
        .render(note_area, buf);
    }
    // Rows' lines that do not fit are counted, not dropped without a word.
    let room = did_area.height as usize;
    if did.len() > room && room > 0 {
        let hidden = did.len() - (room - 1);
        did.truncate(room - 1);
        did.push(Line::styled(
            format!("… what {hidden} more did: a taller terminal shows it"),
            DIM,
        ));
    }
    Paragraph::new(did).render(did_area, buf);
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Fetch's ids differ at their ends: cut from the end, four of them read `middle_s0…`.
    #[test]
    fn ids_keep_both_ends() {
        assert_eq!(keep_ends("middle_s0_g0.5_p06", 10), "mid….5_p06");
        assert_eq!(keep_ends("middle_s0_g1_p03", 10), "mid…g1_p03");
        assert_eq!(keep_ends("short", 10), "short");
        for n in 3..20 {
            assert!(crate::text::display_width(&keep_ends("middle_s0_g0.5_p06", n)) <= n);
        }
    }
}
