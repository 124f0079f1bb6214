//! The header line (set, session file, query number, method, answers) and the task line.

use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::text::{Line, Span};
use ratatui::widgets::{Paragraph, Widget};

use super::{DIM, TASK, TITLE};
use crate::tui::app::{App, WorkerState};

pub(super) fn render(app: &App, area: Rect, buf: &mut Buffer) {
    let finished = app.query.is_none() && matches!(app.worker, WorkerState::Done);
    let query = match (app.query.as_ref(), app.info.total) {
        // No query is coming: say so instead of numbering one.
        _ if finished && app.stopped.is_some() => "stopped".to_string(),
        _ if finished => "finished".to_string(),
        (Some(q), Some(t)) => format!("query {}/{t}", q.step.index + 1),
        (Some(q), None) => format!("query {}", q.step.index + 1),
        (None, Some(t)) => format!("query {}/{t}", (app.answers + 1).min(t)),
        (None, None) => format!("query {}", app.answers + 1),
    };
    // The first queries are random until there is data, as in the paper.
    let random_first = !app.info.study
        && app.info.method != crate::query::Method::Random
        && app
            .query
            .as_ref()
            .is_some_and(|q| q.step.selection.information.is_none());
    let method = if app.info.study {
        "study (ig+random)".to_string()
    } else if random_first {
        format!("{} (random: no data yet)", app.info.method)
    } else {
        app.info.method.to_string()
    };
    let dataset = crate::text::escape_control(&app.info.dataset).into_owned();
    // A skip teaches nothing, so it is not counted as an answer.
    let ranked = app.answers - app.skipped;
    let plural = if ranked == 1 { "" } else { "s" };
    let answers = match app.skipped {
        0 => format!("{ranked} answer{plural}"),
        s => format!("{ranked} answer{plural}, {s} skipped"),
    };
    let sep = Span::styled(" · ", DIM);
    // Everything but the session path, which is cut to the room left (and left out below 4).
    let fixed = |method: &str| {
        [" mixrank ", &dataset, &query, method, &answers]
            .iter()
            .map(|s| crate::text::display_width(s))
            .sum::<usize>()
            + 4 * crate::text::display_width(&sep.content)
    };
    let width = area.width as usize;
    // The session's file name matters more than why the first query is random.
    let file_name = std::path::Path::new(&app.info.session_path)
        .file_name()
        .map_or(0, |n| crate::text::display_width(&n.to_string_lossy()));
    let method = if random_first && width.saturating_sub(fixed(&method)) < (file_name + 1).min(24) {
        app.info.method.to_string()
    } else {
        method
    };
    let room = width.saturating_sub(fixed(&method));
    // Where even that is too wide (the line without the path has one separator fewer than
    // `fixed` counts), the program's name goes, then a study says only "study", then the set's
    // name is cut in the middle, then the method goes: the query and the answers stay.
    let sep_w = crate::text::display_width(&sep.content);
    let mut over = (fixed(&method) - sep_w).saturating_sub(width);
    let title = if over > 0 { " " } else { " mixrank " };
    over = over.saturating_sub(" mixrank ".len() - title.len());
    let method = if over > 0 && app.info.study {
        over = over.saturating_sub(crate::text::display_width(&method) - "study".len());
        "study".to_string()
    } else {
        method
    };
    let dataset_len = crate::text::display_width(&dataset);
    let dataset = if over > 0 {
        let kept = dataset_len.saturating_sub(over).max(5.min(dataset_len));
        over = over.saturating_sub(dataset_len - kept);
        super::cut_middle(&dataset, kept)
    } else {
        dataset
    };
    let mut spans = vec![Span::styled(title, TITLE), Span::raw(dataset)];
    if room >= 4 {
        let path = crate::text::escape_control(&app.info.session_path);
        spans.extend([sep.clone(), Span::styled(cut_front(&path, room), DIM)]);
    }
    spans.extend([sep.clone(), Span::raw(query)]);
    if over == 0 {
        spans.extend([sep.clone(), Span::raw(method)]);
    }
    spans.extend([sep, Span::raw(answers)]);
    let mut line = Line::from(spans);
    if line.width() > width {
        // Too narrow for it all: cut where it ends, and say so.
        let text: String = line.spans.iter().map(|s| s.content.as_ref()).collect();
        line = Line::raw(super::cut(&text, width));
    }
    Paragraph::new(line).render(area, buf);
}

/// A path cut to `n` columns from the front, so the file name stays.
fn cut_front(path: &str, n: usize) -> String {
    if crate::text::display_width(path) <= n {
        return path.to_string();
    }
    format!("…{}", crate::text::take_width_end(path, n.max(1) - 1))
}

const TASK_LABEL: &str = " Task: ";

/// The task line: the instruction drawn for this query, or the plain one.
pub(super) fn task_line(app: &App) -> Line<'static> {
    match app.query.as_ref().and_then(|q| q.step.instruction.as_ref()) {
        Some(i) => Line::from(vec![
            Span::raw(TASK_LABEL),
            Span::styled(crate::text::escape_control(&i.text).into_owned(), TASK),
            Span::styled(format!("  (drawn with p = {:.2})", i.probability), DIM),
        ]),
        None if app.query.is_some() => {
            Line::styled(" Task: rank the trajectories best first", TASK)
        }
        None => Line::raw(""),
    }
}

/// The task line wrapped to `width`, its continuation lines under the text after "Task:".
pub(super) fn task_lines(app: &App, width: u16) -> Vec<Line<'static>> {
    super::wrap_words_hanging(
        task_line(app),
        width,
        crate::text::display_width(TASK_LABEL),
    )
}

/// The task, wrapped between words into the lines the layout gave it (a long instruction, such
/// as Fetch's three shelves, needs several).
pub(super) fn render_task(app: &App, area: Rect, buf: &mut Buffer) {
    let mut lines = task_lines(app, area.width);
    let room = usize::from(area.height.max(1));
    if lines.len() > room {
        // The last line shown says where the rest is.
        const MORE: &str = " … (? shows it all)";
        lines.truncate(room);
        if let Some(last) = lines.last_mut() {
            let keep = usize::from(area.width).saturating_sub(crate::text::display_width(MORE));
            let mut text: String = last.spans.iter().map(|s| s.content.as_ref()).collect();
            text = crate::text::take_width(&text, keep).to_string();
            *last = Line::from(vec![Span::styled(text, TASK), Span::styled(MORE, DIM)]);
        }
    }
    Paragraph::new(lines).render(area, buf);
}
