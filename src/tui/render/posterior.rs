//! The learner's view: per mode the MAP α̂ and its weights (every feature as a signed bar when the
//! panel is tall, the strongest one per line when it is less so, else the three strongest on
//! one line with their sign), and a sparkline of the estimated
//! information of each query asked so far (the one on screen included) against the first
//! queries'.

use ratatui::buffer::Buffer;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, Paragraph, Sparkline, Widget};

use super::{cut, cut_middle, cut_names, BAD, DIM, GOOD, TITLE};
use crate::text::pad_to_width;
use crate::tui::app::App;

/// Features listed per mode.
const TOP: usize = 3;

pub(super) fn render(app: &App, area: Rect, buf: &mut Buffer) {
    let block = Block::bordered().title(Span::styled(" Posterior (MAP) ", TITLE));
    let inner = block.inner(area);
    block.render(area, buf);
    if app.info.study {
        // How an estimate moved, or how much a query was worth, would tell the annotator which
        // of the two learners chose it: a study shows them when it ends.
        Paragraph::new(
            "hidden during a study: the estimates and the queries' information would tell which \
             method, information gain or random, chose each query; the result at the end shows \
             both learners",
        )
        .style(DIM)
        .wrap(ratatui::widgets::Wrap { trim: true })
        .render(inner, buf);
        return;
    }
    let mut lines = match &app.map {
        None => vec![Line::styled("prior only: no answers yet", DIM)],
        Some(map) => {
            let d = map.omega(0).len();
            // A tall panel shows every weight as a signed bar; a short one the strongest three.
            let extra = usize::from(app.modes_in_use.is_some());
            // Rows per mode, after the information label and a few lines of sparkline.
            let per_mode = (inner.height as usize).saturating_sub(4 + extra) / map.modes();
            if per_mode > d {
                full_weights(app, map, inner.width as usize)
            } else if per_mode > TOP {
                strongest_stacked(app, map, per_mode - 1, inner.width as usize)
            } else {
                strongest(app, map, inner.width as usize)
            }
        }
    };
    if let Some((modes, p)) = app.modes_in_use {
        lines.insert(
            0,
            Line::from(cut(
                &format!("modes in use: {modes} (p = {p:.2})"),
                inner.width as usize,
            )),
        );
    }
    // The sparkline is read by its shape: a few lines are enough.
    let [text, label, spark, _] = Layout::vertical([
        Constraint::Length(lines.len() as u16),
        Constraint::Length(1),
        Constraint::Max(6),
        Constraint::Min(0),
    ])
    .areas(inner);
    Paragraph::new(lines).render(text, buf);
    // The query on screen counts too: its information is known once it is chosen.
    let mut information = app.information.clone();
    if let Some(i) = app
        .query
        .as_ref()
        .and_then(|q| q.step.selection.information)
    {
        information.push(i.max(0.0));
    }
    Paragraph::new(Line::styled(
        information_label(&information, label.width as usize),
        DIM,
    ))
    .render(label, buf);
    // Sparkline data are integers: millinats. Show the newest that fit.
    let data: Vec<u64> = information
        .iter()
        .map(|v| (v * 1000.0).round().max(0.0) as u64)
        .collect();
    let skip = data.len().saturating_sub(spark.width as usize);
    Sparkline::default()
        .data(&data[skip..])
        .style(GOOD)
        .render(spark, buf);
}

/// The latest query's information against the first queries' (the mean of the first three
/// that were estimated): when it has fallen far, more queries pay less. The longest wording
/// that fits `width` characters.
fn information_label(information: &[f64], width: usize) -> String {
    let estimated: Vec<f64> = information.iter().copied().filter(|&v| v > 0.0).collect();
    let Some(&last) = estimated.last() else {
        return cut("information per query (nats), last -", width);
    };
    let first: Vec<f64> = estimated.iter().copied().take(3).collect();
    let first_mean = first.iter().sum::<f64>() / first.len() as f64;
    let peak = estimated.iter().copied().fold(0.0, f64::max);
    let wordings = if estimated.len() <= 3 {
        vec![
            format!("information per query (nats), last {last:.2}, max {peak:.2}"),
            format!("information (nats): last {last:.2}, max {peak:.2}"),
            format!("last {last:.2} nats, max {peak:.2}"),
        ]
    } else {
        let share = 100.0 * last / first_mean;
        vec![
            format!(
                "information per query (nats), last {last:.2} = {share:.0}% of the first \
                 queries' {first_mean:.2}, max {peak:.2}"
            ),
            // The first queries' value matters more than the peak, so it goes last.
            format!(
                "information (nats): last {last:.2} = {share:.0}% of the first queries' \
                 {first_mean:.2}"
            ),
            format!("last {last:.2} nats = {share:.0}% of the first queries' {first_mean:.2}"),
            // Short, but never "of the first", which reads as the first query alone.
            format!("last {last:.2} = {share:.0}% of first 3 ({first_mean:.2})"),
            format!("last {last:.2} ({share:.0}% of first 3)"),
            format!("last {last:.2} nats"),
        ]
    };
    let fits = wordings
        .iter()
        .find(|w| crate::text::display_width(w) <= width);
    fits.cloned()
        .unwrap_or_else(|| cut(wordings.last().expect("wordings"), width))
}

/// The features of mode `m` by decreasing |ω|.
fn by_strength(map: &crate::model::Params, m: usize) -> Vec<usize> {
    let w = map.omega(m);
    let mut order: Vec<usize> = (0..w.len()).collect();
    order.sort_by(|&a, &b| w[b].abs().total_cmp(&w[a].abs()));
    order
}

fn sign_style(w: f64) -> (&'static str, ratatui::style::Style) {
    if w >= 0.0 {
        ("+", GOOD)
    } else {
        ("−", BAD)
    }
}

/// Per mode on one line: α̂ and the three most strongly weighted features with their sign,
/// the names sharing the width (a short name leaves its room to the long ones).
fn strongest(app: &App, map: &crate::model::Params, width: usize) -> Vec<Line<'static>> {
    (0..map.modes())
        .map(|m| {
            let w = map.omega(m);
            let head = format!("α̂{} {:.2} ", m + 1, map.alpha[m]);
            // As many of the strongest as get 4 characters of name each.
            let room = width.saturating_sub(crate::text::display_width(&head));
            let fit = (room / 6).clamp(1, TOP);
            let top: Vec<usize> = by_strength(map, m).into_iter().take(fit).collect();
            let names: Vec<&str> = top
                .iter()
                .map(|&f| app.feature_names.get(f).map_or("?", String::as_str))
                .collect();
            // Each name takes its sign and a space besides.
            let budget = width.saturating_sub(crate::text::display_width(&head) + 2 * top.len());
            let widths = share_width(&names, budget);
            let mut spans = vec![Span::raw(head)];
            for ((&f, name), name_w) in top.iter().zip(&names).zip(widths) {
                let (sign, style) = sign_style(w[f]);
                spans.push(Span::styled(
                    format!("{sign}{} ", cut_middle(name, name_w)),
                    style,
                ));
            }
            Line::from(spans)
        })
        .collect()
}

/// Per mode: α̂, then its `rows` most strongly weighted features one per line with their
/// weights, for a panel too short for every feature's bar but with room for whole names.
fn strongest_stacked(
    app: &App,
    map: &crate::model::Params,
    rows: usize,
    width: usize,
) -> Vec<Line<'static>> {
    let mut lines = Vec::new();
    for m in 0..map.modes() {
        let w = map.omega(m);
        let order = by_strength(map, m);
        let shown = rows.min(order.len());
        let title = if shown < order.len() {
            format!(
                "mode {}  α̂ {:.2} · strongest {shown} of {}",
                m + 1,
                map.alpha[m],
                w.len()
            )
        } else {
            format!("mode {}  α̂ {:.2}", m + 1, map.alpha[m])
        };
        lines.push(Line::styled(cut(&title, width), TITLE));
        // Cut together for the usual value width (" +0.42 "), so names stay told apart.
        let names = cut_names(&app.feature_names, width.saturating_sub(7));
        for &f in &order[..shown] {
            let (sign, style) = sign_style(w[f]);
            let value = format!(" {sign}{:.2} ", w[f].abs());
            let room = width.saturating_sub(crate::text::display_width(&value));
            let name = match names.get(f) {
                Some(cut) if crate::text::display_width(cut) <= room => cut.clone(),
                _ => cut_middle(app.feature_names.get(f).map_or("?", String::as_str), room),
            };
            lines.push(Line::from(vec![
                Span::styled(value, style),
                Span::raw(name),
            ]));
        }
    }
    lines
}

/// Widths for `names` that add up to at most `budget`: every name whole if they fit, else the
/// shorter ones whole and the room left shared evenly among the longer (at least 4 each).
fn share_width(names: &[&str], budget: usize) -> Vec<usize> {
    let mut by_length: Vec<usize> = (0..names.len()).collect();
    by_length.sort_by_key(|&i| crate::text::display_width(names[i]));
    let mut widths = vec![0; names.len()];
    let mut left = budget;
    for (done, &i) in by_length.iter().enumerate() {
        let fair = left / (names.len() - done);
        widths[i] = crate::text::display_width(names[i]).min(fair).max(4);
        left = left.saturating_sub(widths[i]);
    }
    widths
}

/// Per mode: α̂ as a bar, then every feature's weight as a bar growing right (+) or left (−)
/// from the centre, scaled to the largest |ω| of the MAP.
fn full_weights(app: &App, map: &crate::model::Params, width: usize) -> Vec<Line<'static>> {
    let scale = (0..map.modes())
        .flat_map(|m| map.omega(m).iter().map(|w| w.abs()).collect::<Vec<_>>())
        .fold(0.0f64, f64::max)
        .max(1e-12);
    let name_w = (width / 3).clamp(6, 24);
    let half = (width.saturating_sub(name_w + 10) / 2).min(24);
    let names = cut_names(&app.feature_names, name_w);
    let mut lines = Vec::new();
    for m in 0..map.modes() {
        let alpha_bar = "█".repeat((map.alpha[m] * 20.0).round() as usize);
        lines.push(Line::from(vec![
            Span::styled(format!("mode {}  α̂ {:.2} ", m + 1, map.alpha[m]), TITLE),
            Span::styled(alpha_bar, DIM),
        ]));
        for (f, &w) in map.omega(m).iter().enumerate() {
            let name = names.get(f).map_or("?", String::as_str);
            let len = ((w.abs() / scale) * half as f64).round() as usize;
            let (left, right, style) = if w >= 0.0 {
                (" ".repeat(half), "█".repeat(len), GOOD)
            } else {
                (
                    format!(
                        "{}{}",
                        " ".repeat(half - len.min(half)),
                        "█".repeat(len.min(half))
                    ),
                    String::new(),
                    BAD,
                )
            };
            lines.push(Line::from(vec![
                Span::raw(format!(" {} ", pad_to_width(name, name_w))),
                Span::styled(left, style),
                Span::styled("│", DIM),
                Span::styled(format!("{right:<half$}"), style),
                Span::raw(format!(" {w:+.2}")),
            ]));
        }
    }
    lines
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The label says the most that fits: all of it when wide, the share of the first
    /// queries' information when narrow, never more than the width.
    #[test]
    fn the_information_label_fits_its_width() {
        let info = [2.0, 2.2, 2.4, 1.1];
        let wide = information_label(&info, 200);
        assert_eq!(
            wide,
            "information per query (nats), last 1.10 = 50% of the first queries' 2.20, max 2.40"
        );
        assert_eq!(
            information_label(&info, 60),
            "last 1.10 nats = 50% of the first queries' 2.20"
        );
        assert_eq!(
            information_label(&info, 40),
            "last 1.10 = 50% of first 3 (2.20)"
        );
        assert_eq!(information_label(&info, 26), "last 1.10 (50% of first 3)");
        assert_eq!(information_label(&info, 20), "last 1.10 nats");
        for width in [10, 25, 40, 60, 90] {
            assert!(crate::text::display_width(&information_label(&info, width)) <= width);
        }
    }

    /// Short names stay whole and leave their room to the long ones.
    #[test]
    fn names_share_the_width() {
        let names = ["final_vertical_velocity", "path_length", "score"];
        assert_eq!(share_width(&names, 60), [23, 11, 5], "all whole");
        assert_eq!(share_width(&names, 30), [14, 11, 5]);
        assert_eq!(share_width(&names, 21), [8, 8, 5]);
        assert_eq!(share_width(&names, 6), [4, 4, 4], "at least 4 each");
    }
}
