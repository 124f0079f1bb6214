//! Drawing: the screen's layout and one file per panel. Every panel draws into the area it is
//! given and copes with any size, so the screen never panics however small the terminal is.

mod compare;
mod header;
mod help;
mod items;
mod posterior;
mod preview;
mod ranking;
mod status;

use ratatui::buffer::Buffer;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::style::{Color, Modifier, Style};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Paragraph, Widget, Wrap};

use super::app::App;
use crate::text::display_width;

/// Below this the screen shows only a note.
pub const MIN_WIDTH: u16 = 40;
/// Below this the screen shows only a note (and below the height that shows every row of a
/// query, K + 14 lines on narrow screens).
pub const MIN_HEIGHT: u16 = 12;
/// From this width on, the highlighted row's features get their own pane beside the rows.
pub const WIDE: u16 = 100;
/// From this width and this height of the bottom row on, a set with motion gets the preview
/// panel between the ranking and the posterior (narrower, the posterior needs the room).
pub const PREVIEW_WIDTH: u16 = 120;
/// See [`PREVIEW_WIDTH`].
pub const PREVIEW_HEIGHT: u16 = 8;
/// From this size on, every row's motion is drawn small in a strip above the bottom panels.
pub const STRIP_SIZE: (u16, u16) = (180, 50);
/// The strip's height.
const STRIP_HEIGHT: u16 = 12;

pub(crate) const TITLE: Style = Style::new().fg(Color::Cyan).add_modifier(Modifier::BOLD);
pub(crate) const DIM: Style = Style::new().fg(Color::DarkGray);
pub(crate) const KEY: Style = Style::new().fg(Color::Yellow).add_modifier(Modifier::BOLD);
pub(crate) const GOOD: Style = Style::new().fg(Color::Green);
pub(crate) const BAD: Style = Style::new().fg(Color::Red);
pub(crate) const TASK: Style = Style::new().fg(Color::Magenta).add_modifier(Modifier::BOLD);
pub(crate) const HIGHLIGHT: Style = Style::new().add_modifier(Modifier::REVERSED);

/// Spinner frames.
pub(crate) const SPINNER: [&str; 8] = ["⠋", "⠙", "⠹", "⠸", "⠼", "⠴", "⠦", "⠧"];

impl Widget for &App {
    fn render(self, area: Rect, buf: &mut Buffer) {
        let links = self.draw(area, buf);
        // Text from a set or a session file may hold control characters: never let one reach
        // the terminal. The hyperlinks, our own escape sequences, are written after this pass.
        show_controls(buf, area);
        if let (true, Some(list)) = (self.hyperlinks, links) {
            items::write_hyperlinks(self, list, buf);
        }
    }
}

/// Replaces every control character (and bidirectional control) in the drawn cells by a visible
/// one-column picture of it: the last guard, behind the escaping of every text drawn.
fn show_controls(buf: &mut Buffer, area: Rect) {
    for y in area.top()..area.bottom() {
        for x in area.left()..area.right() {
            let Some(cell) = buf.cell_mut((x, y)) else {
                continue;
            };
            if cell.symbol().chars().any(crate::text::needs_escape) {
                let shown: String = cell
                    .symbol()
                    .chars()
                    .map(|c| crate::text::control_picture(c).unwrap_or(c))
                    .collect();
                cell.set_symbol(&shown);
            }
        }
    }
}

impl App {
    /// The heights of the trajectory table and the detail pane at this size: a wide screen
    /// shows the details beside the rows, one feature a line, as many as fit (the pane says how
    /// many more there are); a narrow one below them. The rows always fit: only they set the
    /// smallest height, so a set of many features still opens on a wide screen.
    fn table_and_detail_heights(&self, width: u16, height: u16) -> (u16, u16) {
        let k = self.info.query_size as u16;
        let d = self.feature_names.len() as u16;
        if width >= WIDE {
            let every_feature = (k + 3).max(d + 2);
            if every_feature + 8 <= height {
                (every_feature, 0)
            } else {
                // Not all fit: the ranking below keeps room for its K picks.
                (height.saturating_sub(8 + k + 2).max(k + 3), 0)
            }
        } else {
            (k + 3, 3)
        }
    }

    /// The fewest rows that show every trajectory row at this width (the layout's own need).
    fn min_height(&self, width: u16) -> u16 {
        let (table_h, detail_h) = self.table_and_detail_heights(width, 0);
        MIN_HEIGHT.max(table_h + detail_h + 8)
    }

    /// Whether a terminal of this size shows the interface (else only "terminal too small",
    /// and keys other than quitting are not taken: the annotator could not see them act).
    pub fn fits(&self, width: u16, height: u16) -> bool {
        width >= MIN_WIDTH && height >= self.min_height(width)
    }

    /// Draws every panel; returns the trajectory table's area (where the links go), if drawn.
    fn draw(&self, area: Rect, buf: &mut Buffer) -> Option<Rect> {
        let k = self.info.query_size as u16;
        let wide = area.width >= WIDE;
        let (table_h, detail_h) = self.table_and_detail_heights(area.width, area.height);
        let min_height = self.min_height(area.width);
        if !self.fits(area.width, area.height) {
            let need = if area.width < MIN_WIDTH {
                format!("at least {MIN_WIDTH} columns")
            } else {
                format!("{min_height} lines at this width")
            };
            Paragraph::new(vec![
                Line::styled("terminal too small", BAD),
                Line::raw(format!(
                    "{}×{}, need {need} to show all {k} rows; q quits",
                    area.width, area.height
                )),
            ])
            .wrap(Wrap { trim: true })
            .render(area, buf);
            return None;
        }
        if self.help {
            help::render(self, area, buf);
            return None;
        }
        // A long status wraps into lines taken from the panels below the rows (4 lines at the
        // minimum height, of which 2 may go), never from the rows themselves.
        let base = (table_h + detail_h + 8).max(MIN_HEIGHT);
        let spare = area.height - base + 2;
        let state_h = status::height(self, area.width).min(1 + spare);
        // A long task wraps into the lines the screen has beyond the layout's need (what the
        // status left of them), as long as the ranking below keeps a line for each of its K
        // picks; what does not fit is in the help (`?`).
        let left = (area.height - base).saturating_sub((state_h - 1).saturating_sub(2));
        let ranking_needs = (k + 2).saturating_sub(4);
        let task_lines = header::task_lines(self, area.width).len() as u16;
        let task_h = task_lines.clamp(1, 1 + left.saturating_sub(ranking_needs));
        let [head, task, rows, detail, bottom, state, footer] = Layout::vertical([
            Constraint::Length(1),
            Constraint::Length(task_h),
            Constraint::Length(table_h),
            Constraint::Length(detail_h),
            Constraint::Min(2),
            Constraint::Length(state_h),
            Constraint::Length(1),
        ])
        .areas(area);
        header::render(self, head, buf);
        header::render_task(self, task, buf);
        if let (Some(result), None) = (&self.study, &self.query) {
            // The finished study gets the whole middle of the screen.
            let middle = Rect {
                height: bottom.bottom().saturating_sub(rows.y),
                ..rows
            };
            items::render_study(result, middle, buf);
            status::render(self, state, buf);
            status::render_footer(self, footer, buf, false);
            return None;
        }
        if self.compare && self.query.is_some() {
            // The comparison takes the whole middle of the screen.
            let middle = Rect {
                height: bottom.bottom().saturating_sub(rows.y),
                ..rows
            };
            compare::render(self, middle, buf);
            status::render(self, state, buf);
            status::render_footer(self, footer, buf, false);
            return None;
        }
        let list = if wide {
            // Rows that say what each trajectory did need the room more than the pane does;
            // what they leave goes to the pane, so its names are not cut beside empty columns.
            let pane_w = match items::wanted_width(self) {
                Some(rows_w) => area.width.saturating_sub(rows_w).clamp(34, 60),
                None if self.has_descriptions() && area.width < 140 => 34,
                None => 44,
            };
            let [list, pane] =
                Layout::horizontal([Constraint::Min(50), Constraint::Length(pane_w)]).areas(rows);
            items::render(self, list, buf);
            items::render_detail_pane(self, pane, buf);
            list
        } else {
            items::render(self, rows, buf);
            items::render_detail_lines(self, detail, buf);
            rows
        };
        let bottom = if self.has_motion()
            && area.width >= STRIP_SIZE.0
            && area.height >= STRIP_SIZE.1
            && bottom.height >= STRIP_HEIGHT + PREVIEW_HEIGHT
        {
            let [strip, rest] =
                Layout::vertical([Constraint::Length(STRIP_HEIGHT), Constraint::Min(0)])
                    .areas(bottom);
            preview::render_strip(self, strip, buf);
            rest
        } else {
            bottom
        };
        let preview_shown =
            self.has_motion() && area.width >= PREVIEW_WIDTH && bottom.height >= PREVIEW_HEIGHT;
        self.preview_shown.set(preview_shown);
        if preview_shown {
            // Room for the motion: ranking, the highlighted row's preview, the posterior.
            let [rank, motion, post] = Layout::horizontal([
                Constraint::Percentage(28),
                Constraint::Percentage(36),
                Constraint::Percentage(36),
            ])
            .areas(bottom);
            ranking::render(self, rank, buf);
            preview::render(self, motion, buf);
            posterior::render(self, post, buf);
        } else {
            let [rank, post] =
                Layout::horizontal([Constraint::Percentage(40), Constraint::Percentage(60)])
                    .areas(bottom);
            ranking::render(self, rank, buf);
            posterior::render(self, post, buf);
        }
        status::render(self, state, buf);
        status::render_footer(self, footer, buf, preview_shown);
        Some(list)
    }
}

/// A feature's standardised value as one block character (−2σ … +2σ), styled by sign.
pub(crate) fn bar(z: f64) -> (&'static str, Style) {
    const LEVELS: [&str; 8] = ["▁", "▂", "▃", "▄", "▅", "▆", "▇", "█"];
    let t = ((z.clamp(-2.0, 2.0) + 2.0) / 4.0 * 7.0).round() as usize;
    let style = if z > 0.25 {
        GOOD
    } else if z < -0.25 {
        BAD
    } else {
        DIM
    };
    (LEVELS[t.min(7)], style)
}

/// `line` in lines of at most `width` columns, styles kept, broken between words (at
/// spaces; a word longer than a line, such as a path, is broken where the line ends). Exact, so
/// the count of lines is the height the text needs.
pub(crate) fn wrap_words(line: Line<'static>, width: u16) -> Vec<Line<'static>> {
    wrap_words_hanging(line, width, 0)
}

/// [`wrap_words`] with every line after the first indented by `indent` spaces (none where the
/// width leaves less than twice that), so a label's continuation lines stand under its text.
pub(crate) fn wrap_words_hanging(
    line: Line<'static>,
    width: u16,
    indent: usize,
) -> Vec<Line<'static>> {
    let width = usize::from(width.max(1));
    let indent = if 2 * indent < width { indent } else { 0 };
    let continuation = || {
        if indent == 0 {
            Line::default()
        } else {
            Line::from(Span::raw(" ".repeat(indent)))
        }
    };
    let mut lines = vec![Line::default()];
    let mut used = 0;
    for span in line.spans {
        for word in span.content.split_inclusive(' ') {
            // A word that does not fit starts a new line; its trailing space may overhang.
            let shown = display_width(word.trim_end_matches(' '));
            // Where the current line's text starts: after the indent but on the first line.
            let start = |lines: &Vec<Line>| if lines.len() > 1 { indent } else { 0 };
            if used > start(&lines) && used + shown > width {
                lines.push(continuation());
                used = indent;
            }
            let mut rest: &str = word;
            // Only a word longer than the room is broken; a trailing space never breaks a line.
            while display_width(rest) > width - used
                && width - used < display_width(rest.trim_end_matches(' '))
            {
                let mut piece = crate::text::take_width(rest, width - used);
                if piece.is_empty() {
                    if used > start(&lines) {
                        // A wide character with one column left: it starts the next line.
                        lines.push(continuation());
                        used = indent;
                        continue;
                    }
                    // Narrower than one character: it goes alone, and the terminal clips it.
                    piece = &rest[..rest.chars().next().map_or(0, char::len_utf8)];
                }
                if let Some(last) = lines.last_mut() {
                    last.spans.push(Span::styled(piece.to_string(), span.style));
                }
                rest = &rest[piece.len()..];
                lines.push(continuation());
                used = indent;
            }
            used = (used + display_width(rest)).min(width);
            if let Some(last) = lines.last_mut() {
                last.spans.push(Span::styled(rest.to_string(), span.style));
            }
        }
    }
    lines
}

/// Cuts `s` to at most `n` columns.
pub(crate) fn cut(s: &str, n: usize) -> String {
    if display_width(s) <= n {
        s.to_string()
    } else {
        let mut t = crate::text::take_width(s, n.saturating_sub(1)).to_string();
        t.push('…');
        t
    }
}

/// Cuts a feature name to at most `n` columns. A path-like name (`.` or `/` in it), such as
/// `observation.state.shoulder_pan.final` beside `action.shoulder_pan.change`, first shortens
/// its parts around the dimension to their initials (`o.s.shoulder_pan.f`, then
/// `o.shoulder_pan.f`), since the dimension is what tells an import's features apart; if even
/// that is too long it loses its middle (a third of the room for the head, two thirds for the
/// tail). A plain name (`distance_to_goal`) keeps its head, which reads best.
pub(crate) fn cut_middle(s: &str, n: usize) -> String {
    if display_width(s) <= n {
        return s.to_string();
    }
    if n < 5 || !s.contains(['.', '/']) {
        // In a tight space a snake_case name keeps its last word, its others as initials, so
        // `total_angle` and `total_rotation` do not both become `total_…`.
        let words: Vec<&str> = s.split('_').collect();
        if n <= 8 && words.len() >= 2 && words.iter().all(|w| !w.is_empty()) {
            let mut short: Vec<String> = words[..words.len() - 1]
                .iter()
                .map(|w| w.chars().take(1).collect())
                .collect();
            short.push(words[words.len() - 1].to_string());
            return cut(&short.join("_"), n);
        }
        return cut(s, n);
    }
    let sep = if s.contains('.') { '.' } else { '/' };
    let parts: Vec<&str> = s.split(sep).collect();
    if parts.len() >= 3 && parts.iter().all(|p| !p.is_empty()) {
        // A part that is itself a path (Minari's `observations/achieved_goal`) keeps an initial
        // per segment: `o/a`, not `o`, which `observations/desired_goal` would share.
        let initial = |p: &str| {
            p.split('/')
                .map(|w| w.chars().next().map(String::from).unwrap_or_default())
                .collect::<Vec<_>>()
                .join("/")
        };
        let (dim, last) = (parts[parts.len() - 2], parts[parts.len() - 1]);
        let lead: Vec<String> = parts[..parts.len() - 2]
            .iter()
            .map(|p| initial(p))
            .collect();
        let join = |lead: &[String], last: &str| {
            let mut words: Vec<&str> = lead.iter().map(String::as_str).collect();
            words.extend([dim, last]);
            words.join(&sep.to_string())
        };
        for candidate in [
            join(&lead, last),
            join(&lead, &initial(last)),
            join(&lead[..1], &initial(last)),
        ] {
            if display_width(&candidate) <= n {
                return candidate;
            }
        }
        // The same shape with the dimension cut.
        let (first, end) = (initial(parts[0]), initial(last));
        let room = n.saturating_sub(display_width(&first) + display_width(&end) + 2);
        if room >= 2 {
            return format!("{first}{sep}{}{sep}{end}", cut(dim, room));
        }
    }
    keep_ends(s, n)
}

/// Every name of a list cut by [`cut_middle`] to `n` columns, except that names whose cut
/// would read alike keep both ends instead ([`keep_ends`]), so that a table's rows stay told
/// apart wherever the ends differ.
pub(crate) fn cut_names(names: &[String], n: usize) -> Vec<String> {
    let mut cut: Vec<String> = names.iter().map(|s| cut_middle(s, n)).collect();
    let clashes: Vec<bool> = (0..cut.len())
        .map(|i| (0..cut.len()).any(|j| j != i && cut[j] == cut[i] && names[j] != names[i]))
        .collect();
    for (i, clash) in clashes.into_iter().enumerate() {
        if clash {
            cut[i] = keep_ends(&names[i], n);
        }
    }
    cut
}

/// `s` in at most `n` columns, its middle replaced by "…": a third of the room for the head,
/// the rest for the tail.
pub(crate) fn keep_ends(s: &str, n: usize) -> String {
    if display_width(s) <= n || n < 3 {
        return cut(s, n);
    }
    let head = (n - 1) / 3;
    let tail = n - 1 - head;
    format!(
        "{}…{}",
        crate::text::take_width(s, head),
        crate::text::take_width_end(s, tail)
    )
}

/// A number in at most about 8 characters.
pub(crate) fn compact(x: f64) -> String {
    if !x.is_finite() {
        return "-".into();
    }
    let a = x.abs();
    if a != 0.0 && !(1e-3..1e5).contains(&a) {
        format!("{x:.2e}")
    } else if a >= 100.0 {
        format!("{x:.1}")
    } else {
        format!("{x:.3}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn words_wrap_between_words_and_long_ones_break() {
        let text = |lines: Vec<Line>| -> Vec<String> {
            lines
                .iter()
                .map(|l| l.spans.iter().map(|s| s.content.as_ref()).collect())
                .collect()
        };
        assert_eq!(text(wrap_words(Line::raw("aa bb cc"), 5)), ["aa bb ", "cc"]);
        assert_eq!(
            text(wrap_words(Line::raw("abcdefghij"), 4)),
            ["abcd", "efgh", "ij"]
        );
        assert_eq!(
            text(wrap_words(Line::raw("ab abcdefg"), 4)),
            ["ab ", "abcd", "efg"]
        );
        // Styles carry over, span by span.
        let styled = Line::from(vec![Span::raw("one "), Span::styled("two three", BAD)]);
        let lines = wrap_words(styled, 8);
        assert_eq!(text(lines.clone()), ["one two ", "three"]);
        assert_eq!(lines[1].spans[0].style, BAD);
        // A hanging indent: continuation lines stand under the text after the label.
        let hung = wrap_words_hanging(Line::raw("Task: put it on the top shelf"), 14, 6);
        assert_eq!(
            text(hung),
            [
                "Task: put it ",
                "      on the ",
                "      top ",
                "      shelf"
            ]
        );
        let long = wrap_words_hanging(Line::raw("Task: abcdefghijkl"), 14, 6);
        assert_eq!(text(long), ["Task: ", "      abcdefgh", "      ijkl"]);
        // Too narrow for the indent: none.
        assert_eq!(
            text(wrap_words_hanging(Line::raw("Task: it"), 10, 6)),
            ["Task: it"]
        );
    }

    #[test]
    fn path_like_names_keep_both_ends() {
        let names = [
            "observation.state.shoulder_pan.final",
            "observation.state.shoulder_lift.final",
            "action.shoulder_pan.change",
        ];
        let cut: Vec<String> = names.iter().map(|n| cut_middle(n, 16)).collect();
        assert_eq!(
            cut,
            ["o.shoulder_pan.f", "o.shoulder_li….f", "a.shoulder_pan.c"]
        );
        assert!(cut.iter().all(|c| c.chars().count() <= 16));
        // The parts around the dimension shrink first, then the dimension itself.
        let long = "observation.state.shoulder_pan.final";
        assert_eq!(cut_middle(long, 22), "o.s.shoulder_pan.final");
        assert_eq!(cut_middle(long, 8), "o.sho….f");
        // Two parts, or a name too short to shape: both ends, as before.
        assert_eq!(cut_middle("observations/achieved_goal", 12), "obs…ved_goal");
        // Plain names keep their head; short ones stay whole; in a tight space, snake_case
        // words but the last become initials.
        assert_eq!(cut_middle("distance_to_goal", 12), "distance_to…");
        assert_eq!(cut_middle("total_angle", 7), "t_angle");
        assert_eq!(cut_middle("total_rotation", 7), "t_rota…");
        assert_eq!(cut_middle("score", 12), "score");
        // A lead that is a path keeps an initial per segment (Minari's names).
        assert_eq!(
            cut_middle("observations/achieved_goal.0.final", 14),
            "o/a.0.final"
        );
    }

    #[test]
    fn names_that_would_cut_alike_keep_their_ends() {
        let names: Vec<String> = [
            "observation.state.shoulder_pan.final",
            "observation.state.shoulder_pad.final",
            "score",
        ]
        .map(String::from)
        .to_vec();
        // Alone, both lose the letter that tells them apart.
        assert_eq!(cut_middle(&names[0], 12), "o.shoulde….f");
        assert_eq!(cut_middle(&names[1], 12), "o.shoulde….f");
        let cut = cut_names(&names, 12);
        assert_eq!(cut[..2], ["obs…an.final", "obs…ad.final"]);
        assert_eq!(cut[2], "score");
        assert!(cut.iter().all(|c| crate::text::display_width(c) <= 12));
    }

    #[test]
    fn no_control_character_survives_the_drawing() {
        let area = Rect::new(0, 0, 30, 1);
        let mut buf = Buffer::empty(area);
        Paragraph::new("id\x1b]2;owned\x07 \x1b[2J\rX").render(area, &mut buf);
        assert!(
            buf.content().iter().any(|c| c.symbol().contains('\x1b')),
            "ratatui keeps them in the cells, so the pass is needed"
        );
        show_controls(&mut buf, area);
        let text: String = buf.content().iter().map(|c| c.symbol()).collect();
        assert!(!text.chars().any(char::is_control), "{text:?}");
        assert!(
            text.contains('␛') && text.contains('␇') && text.contains('␍'),
            "{text}"
        );
    }
}
