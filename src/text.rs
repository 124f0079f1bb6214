//! Untrusted text (ids, feature names, instructions, paths, anything from a set or a session
//! file) made safe to show: control characters would otherwise reach the terminal raw, where
//! `ESC ] 2 ;` retitles it, `ESC [2J` clears it and `\r` overwrites what was drawn.

use std::borrow::Cow;

use unicode_width::{UnicodeWidthChar, UnicodeWidthStr};

/// Whether `c` must be written out rather than shown: a control character, or one of the
/// bidirectional controls (U+202E and its kin), which would reorder the rest of a line on the
/// terminal so that an id or name reads as another.
pub fn needs_escape(c: char) -> bool {
    c.is_control()
        || matches!(c, '\u{061c}' | '\u{200e}' | '\u{200f}' | '\u{202a}'..='\u{202e}' | '\u{2066}'..='\u{2069}')
}

/// `s` with every control character (C0, DEL, C1) and bidirectional control written out visibly
/// as `\xNN` (or `\u{…}`). Text without them is returned as it is, without copying.
pub fn escape_control(s: &str) -> Cow<'_, str> {
    if !s.chars().any(needs_escape) {
        return Cow::Borrowed(s);
    }
    let mut out = String::with_capacity(s.len() + 8);
    for c in s.chars() {
        if needs_escape(c) {
            let code = c as u32;
            if code <= 0xff {
                out.push_str(&format!("\\x{code:02x}"));
            } else {
                out.push_str(&format!("\\u{{{code:x}}}"));
            }
        } else {
            out.push(c);
        }
    }
    Cow::Owned(out)
}

/// `s` as one word of a POSIX shell command line, so that a command printed for the user to
/// paste runs as printed: as it is when every character is safe, else in single quotes (a `'`
/// inside as `'\''`). Control characters are written out as by [`escape_control`].
pub fn shell_word(s: &str) -> String {
    let safe = |c: char| c.is_ascii_alphanumeric() || "_-./:@%+=,".contains(c);
    if !s.is_empty() && s.chars().all(safe) {
        return s.to_string();
    }
    format!("'{}'", escape_control(&s.replace('\'', "'\\''")))
}

/// [`escape_control`] for a whole block of output: line breaks and tabs stay as they are.
pub fn escape_control_in_text(s: &str) -> Cow<'_, str> {
    let keep = |c: char| c == '\n' || c == '\t';
    if !s.chars().any(|c| needs_escape(c) && !keep(c)) {
        return Cow::Borrowed(s);
    }
    let mut out = String::with_capacity(s.len() + 8);
    for (i, line) in s.split('\n').enumerate() {
        if i > 0 {
            out.push('\n');
        }
        for (j, part) in line.split('\t').enumerate() {
            if j > 0 {
                out.push('\t');
            }
            out.push_str(&escape_control(part));
        }
    }
    Cow::Owned(out)
}

/// One visible, one-column stand-in for a character [`needs_escape`] names (the Unicode
/// "control pictures" ␛ ␇ ␍ … for C0 and DEL, `�` for C1 and the bidirectional controls), for a
/// terminal cell that holds exactly one character.
pub fn control_picture(c: char) -> Option<char> {
    match c as u32 {
        code @ 0x00..=0x1f => char::from_u32(0x2400 + code),
        0x7f => Some('\u{2421}'),
        _ if needs_escape(c) => Some('\u{fffd}'),
        _ => None,
    }
}

/// The terminal columns `s` takes: two for a wide (CJK) character, none for a combining mark.
/// Widths, not character counts, decide what fits, so that ids and names in any script are cut
/// where they meet their column instead of clipped without a mark.
pub fn display_width(s: &str) -> usize {
    s.width()
}

/// `s` padded with spaces to `n` columns (`format!`'s `{:<n$}` counts characters, so a name in a
/// wide script would push its line's numbers out of their columns).
pub fn pad_to_width(s: &str, n: usize) -> String {
    format!("{s}{}", " ".repeat(n.saturating_sub(display_width(s))))
}

/// The longest start of `s` that fits in `n` columns.
pub fn take_width(s: &str, n: usize) -> &str {
    let mut used = 0;
    for (at, c) in s.char_indices() {
        used += c.width().unwrap_or(0);
        if used > n {
            return &s[..at];
        }
    }
    s
}

/// The longest end of `s` that fits in `n` columns.
pub fn take_width_end(s: &str, n: usize) -> &str {
    let mut used = 0;
    for (at, c) in s.char_indices().rev() {
        used += c.width().unwrap_or(0);
        if used > n {
            return &s[at + c.len_utf8()..];
        }
    }
    s
}

/// `n` and a noun in the number `n` asks for: "1 run", "2 runs", "1 query", "15 queries".
pub fn count(n: usize, singular: &str) -> String {
    if n == 1 {
        return format!("1 {singular}");
    }
    match singular.strip_suffix('y') {
        Some(stem) => format!("{n} {stem}ies"),
        None => format!("{n} {singular}s"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shell_words_paste_back_as_one_argument() {
        assert_eq!(shell_word("sets/pick_2.json"), "sets/pick_2.json");
        assert_eq!(shell_word("sets/koch stack"), "'sets/koch stack'");
        assert_eq!(shell_word("it's"), "'it'\\''s'");
        assert_eq!(shell_word(""), "''");
        assert_eq!(shell_word("a\x1bb"), "'a\\x1bb'");
    }

    #[test]
    fn a_block_of_output_keeps_its_lines_and_tabs() {
        assert_eq!(
            escape_control_in_text("a\tb\nset \x1b[2Jx\r\n"),
            "a\tb\nset \\x1b[2Jx\\x0d\n"
        );
        assert!(matches!(
            escape_control_in_text("plain\n"),
            Cow::Borrowed(_)
        ));
    }

    #[test]
    fn control_characters_are_written_out() {
        assert_eq!(escape_control("p9_r099"), "p9_r099");
        assert!(matches!(escape_control("plain"), Cow::Borrowed(_)));
        assert_eq!(
            escape_control("a\x1b]2;title\x07b\rc\u{9b}"),
            "a\\x1b]2;title\\x07b\\x0dc\\x9b"
        );
        assert_eq!(escape_control("tab\there"), "tab\\x09here");
        // A right-to-left override would show `f\u{202e}LTR` as `fRTL`; other scripts pass.
        assert_eq!(escape_control("f\u{202e}LTR"), "f\\u{202e}LTR");
        assert_eq!(escape_control("a\u{2067}b\u{200f}"), "a\\u{2067}b\\u{200f}");
        assert!(matches!(escape_control("着陆 שלום"), Cow::Borrowed(_)));
    }

    #[test]
    fn counts_agree_with_their_number() {
        assert_eq!(count(1, "run"), "1 run");
        assert_eq!(count(75, "run"), "75 runs");
        assert_eq!(count(1, "query"), "1 query");
        assert_eq!(count(15, "query"), "15 queries");
    }

    #[test]
    fn control_pictures_are_one_visible_character() {
        assert_eq!(control_picture('\x1b'), Some('␛'));
        assert_eq!(control_picture('\r'), Some('␍'));
        assert_eq!(control_picture('\x7f'), Some('␡'));
        assert_eq!(control_picture('\u{85}'), Some('�'));
        assert_eq!(control_picture('\u{202e}'), Some('�'));
        assert_eq!(control_picture('a'), None);
    }

    #[test]
    fn widths_count_columns_not_characters() {
        assert_eq!(display_width("p9_r099"), 7);
        assert_eq!(display_width("着陆成功"), 8);
        assert_eq!(take_width("着陆成功", 5), "着陆");
        assert_eq!(take_width("a着陆", 2), "a");
        assert_eq!(take_width_end("着陆成功", 5), "成功");
        assert_eq!(take_width_end("着陆b", 2), "b");
        assert_eq!(take_width("abc", 9), "abc");
        assert_eq!(take_width_end("abc", 0), "");
        assert_eq!(pad_to_width("着陆", 6), "着陆  ");
        assert_eq!(pad_to_width("long", 2), "long");
    }
}
