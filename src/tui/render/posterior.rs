//! The learner's view: per mode the MAP α̂ and its most strongly weighted features with sign,
//! and a sparkline of the estimated information of each query asked so far.

use ratatui::buffer::Buffer;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, Paragraph, Sparkline, Widget};

use super::{cut, BAD, DIM, GOOD, TITLE};
use crate::tui::app::App;

/// Features listed per mode.
const TOP: usize = 3;

pub(super) fn render(app: &App, area: Rect, buf: &mut Buffer) {
    let block = Block::bordered().title(Span::styled(" Posterior (MAP) ", TITLE));
    let inner = block.inner(area);
    block.render(area, buf);
    let modes = app.map.as_ref().map_or(1, |m| m.modes()) as u16;
    let [text, label, spark] = Layout::vertical([
        Constraint::Length(modes),
        Constraint::Length(1),
        Constraint::Min(1),
    ])
    .areas(inner);
    let lines: Vec<Line> = match &app.map {
        None => vec![Line::styled("prior only: no answers yet", DIM)],
        Some(map) => (0..map.modes())
            .map(|m| {
                let w = map.omega(m);
                let mut order: Vec<usize> = (0..w.len()).collect();
                order.sort_by(|&a, &b| w[b].abs().total_cmp(&w[a].abs()));
                let name_w = ((inner.width as usize).saturating_sub(12) / TOP).clamp(4, 18) - 2;
                let mut spans = vec![Span::raw(format!("α̂{} {:.2} ", m + 1, map.alpha[m]))];
                for &f in order.iter().take(TOP) {
                    let (sign, style) = if w[f] >= 0.0 {
                        ("+", GOOD)
                    } else {
                        ("−", BAD)
                    };
                    let name = app.feature_names.get(f).map_or("?", String::as_str);
                    spans.push(Span::styled(format!("{sign}{} ", cut(name, name_w)), style));
                }
                Line::from(spans)
            })
            .collect(),
    };
    Paragraph::new(lines).render(text, buf);
    let last = app
        .information
        .last()
        .map_or("-".to_string(), |v| format!("{v:.2}"));
    Paragraph::new(Line::styled(
        format!("information per query (nats), last {last}"),
        DIM,
    ))
    .render(label, buf);
    // Sparkline data are integers: millinats. Show the newest that fit.
    let data: Vec<u64> = app
        .information
        .iter()
        .map(|v| (v * 1000.0).round().max(0.0) as u64)
        .collect();
    let skip = data.len().saturating_sub(spark.width as usize);
    Sparkline::default()
        .data(&data[skip..])
        .style(GOOD)
        .render(spark, buf);
}
