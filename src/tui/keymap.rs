//! The keymap: one table that both the key handler and the help text are generated from.

use ratatui::crossterm::event::{KeyCode, KeyEvent, KeyModifiers};

use super::action::Action;

/// The keys of one binding.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Keys {
    /// A plain character.
    Char(char),
    /// A character with Ctrl.
    Ctrl(char),
    /// A special key.
    Code(KeyCode),
    /// The digits 1..9 (row n).
    Digits,
    /// Shift+digit: the characters a US keyboard sends for Shift+1..9.
    ShiftDigits,
}

/// What a binding does (digit bindings are parametrised by the row).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Does {
    /// The same action whatever the key.
    Fixed(Action),
    /// [`Action::Pick`] of the digit's row.
    Pick,
    /// [`Action::Open`] of the digit's row.
    Open,
}

/// One line of the keymap.
#[derive(Debug, Clone, Copy)]
pub struct Binding {
    /// The keys.
    pub keys: &'static [Keys],
    /// What they do.
    pub does: Does,
    /// The help text.
    pub help: &'static str,
    /// The word in the footer, if the binding is shown there.
    pub hint: Option<&'static str>,
}

/// Shift+1..9 on a US layout.
const SHIFTED_DIGITS: [char; 9] = ['!', '@', '#', '$', '%', '^', '&', '*', '('];

/// Every binding, in help order.
pub const KEYMAP: &[Binding] = &[
    Binding {
        keys: &[Keys::Digits],
        does: Does::Pick,
        help: "rank that trajectory next (best first; the last one is implied)",
        hint: Some("rank"),
    },
    Binding {
        keys: &[Keys::Code(KeyCode::Backspace), Keys::Char('u')],
        does: Does::Fixed(Action::Undo),
        help: "undo the last pick of this query",
        hint: Some("undo"),
    },
    Binding {
        keys: &[Keys::Code(KeyCode::Enter)],
        does: Does::Fixed(Action::Confirm),
        help: "submit a complete ranking, or rank the highlighted row",
        hint: Some("submit"),
    },
    Binding {
        keys: &[Keys::Char('=')],
        does: Does::Fixed(Action::Tie),
        help: "tie the next pick with the previous one (on a full ranking: the last two)",
        hint: Some("tie"),
    },
    Binding {
        keys: &[Keys::Char('t')],
        does: Does::Fixed(Action::SubmitTop),
        help: "submit the picks so far as the best ones, in order; the rest stay unranked",
        hint: Some("top-k"),
    },
    Binding {
        keys: &[Keys::Char('x')],
        does: Does::Fixed(Action::Skip),
        help: "can't tell: skip this query, never asked again (asks first if picked)",
        hint: Some("skip"),
    },
    Binding {
        keys: &[Keys::Code(KeyCode::Up), Keys::Char('k')],
        does: Does::Fixed(Action::Up),
        help: "move the highlight up",
        hint: None,
    },
    Binding {
        keys: &[Keys::Code(KeyCode::Down), Keys::Char('j')],
        does: Does::Fixed(Action::Down),
        help: "move the highlight down",
        hint: Some("move"),
    },
    Binding {
        keys: &[Keys::Char('o')],
        does: Does::Fixed(Action::OpenPrefix),
        help: "then a digit: open that trajectory in Rerun",
        hint: Some("open"),
    },
    Binding {
        keys: &[Keys::ShiftDigits],
        does: Does::Open,
        help: "open that trajectory in Rerun",
        hint: None,
    },
    Binding {
        keys: &[Keys::Char('s')],
        does: Does::Fixed(Action::OpenQuery),
        help: "open the whole query as one synced recording",
        hint: Some("sync"),
    },
    Binding {
        keys: &[Keys::Char('c')],
        does: Does::Fixed(Action::Compare),
        help: "compare: every feature of the query's trajectories side by side (PgDn / PgUp page through them)",
        hint: Some("compare"),
    },
    Binding {
        keys: &[Keys::Char('p')],
        does: Does::Fixed(Action::Play),
        help: "play the highlighted trajectory's motion in the preview, or stop it",
        hint: Some("play"),
    },
    Binding {
        keys: &[Keys::Char('?')],
        does: Does::Fixed(Action::Help),
        help: "show or hide this help",
        hint: Some("help"),
    },
    Binding {
        keys: &[Keys::Code(KeyCode::Esc)],
        does: Does::Fixed(Action::Back),
        help: "close the help or the comparison, cancel a pending `o`",
        hint: None,
    },
    Binding {
        keys: &[Keys::Char('q'), Keys::Ctrl('c')],
        does: Does::Fixed(Action::Quit),
        help: "save and quit (the session is saved after every ranking anyway)",
        hint: Some("quit"),
    },
];

/// The action of a key press, if it is bound.
pub fn action_for(key: KeyEvent) -> Option<Action> {
    let ctrl = key.modifiers.contains(KeyModifiers::CONTROL);
    KEYMAP.iter().find_map(|b| {
        b.keys.iter().find_map(|k| {
            let row = match (k, key.code) {
                (Keys::Ctrl(c), KeyCode::Char(x)) if ctrl && x.eq_ignore_ascii_case(c) => None,
                (Keys::Char(c), KeyCode::Char(x)) if !ctrl && x == *c => None,
                (Keys::Code(c), code) if !ctrl && code == *c => None,
                (Keys::Digits, KeyCode::Char(x @ '1'..='9')) if !ctrl => {
                    Some(x as usize - '1' as usize)
                }
                (Keys::ShiftDigits, KeyCode::Char(x)) if !ctrl => {
                    Some(SHIFTED_DIGITS.iter().position(|s| *s == x)?)
                }
                _ => return None,
            };
            Some(match (b.does, row) {
                (Does::Fixed(a), _) => a,
                (Does::Pick, Some(r)) => Action::Pick(r),
                (Does::Open, Some(r)) => Action::Open(r),
                _ => return None,
            })
        })
    })
}

/// How a binding's keys are written, with `k` rows in the query.
pub fn keys_label(b: &Binding, k: usize) -> String {
    b.keys
        .iter()
        .map(|key| match key {
            Keys::Char(c) => c.to_string(),
            Keys::Ctrl(c) => format!("Ctrl-{}", c.to_ascii_uppercase()),
            Keys::Code(KeyCode::Backspace) => "Bksp".into(),
            Keys::Code(KeyCode::Enter) => "Enter".into(),
            Keys::Code(KeyCode::Up) => "↑".into(),
            Keys::Code(KeyCode::Down) => "↓".into(),
            Keys::Code(KeyCode::Esc) => "Esc".into(),
            Keys::Code(other) => format!("{other:?}"),
            Keys::Digits => format!("1-{}", k.clamp(1, 9)),
            Keys::ShiftDigits => format!("Shift+1-{}", k.clamp(1, 9)),
        })
        .collect::<Vec<_>>()
        .join("/")
}

/// The footer: `key word` pairs of the bindings that have a hint.
pub fn hints(k: usize) -> Vec<(String, &'static str)> {
    KEYMAP
        .iter()
        .filter_map(|b| {
            let hint = b.hint?;
            // The footer is short: the first key only, except arrows with j/k.
            let label = match b.does {
                Does::Fixed(Action::Down) => "↑↓".to_string(),
                Does::Fixed(Action::OpenPrefix) => "o+#".to_string(),
                _ => keys_label(b, k).split('/').next().unwrap_or("").to_string(),
            };
            Some((label, hint))
        })
        .collect()
}

/// The help screen's lines: keys and what they do.
pub fn help_lines(k: usize) -> Vec<(String, &'static str)> {
    KEYMAP.iter().map(|b| (keys_label(b, k), b.help)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn key(code: KeyCode) -> KeyEvent {
        KeyEvent::new(code, KeyModifiers::NONE)
    }

    #[test]
    fn key_table() {
        let shift = |c| KeyEvent::new(KeyCode::Char(c), KeyModifiers::SHIFT);
        let table: Vec<(KeyEvent, Option<Action>)> = vec![
            (key(KeyCode::Char('1')), Some(Action::Pick(0))),
            (key(KeyCode::Char('6')), Some(Action::Pick(5))),
            (key(KeyCode::Char('9')), Some(Action::Pick(8))),
            (key(KeyCode::Char('0')), None),
            (key(KeyCode::Backspace), Some(Action::Undo)),
            (key(KeyCode::Char('u')), Some(Action::Undo)),
            (key(KeyCode::Enter), Some(Action::Confirm)),
            (key(KeyCode::Up), Some(Action::Up)),
            (key(KeyCode::Char('k')), Some(Action::Up)),
            (key(KeyCode::Down), Some(Action::Down)),
            (key(KeyCode::Char('j')), Some(Action::Down)),
            (key(KeyCode::Char('o')), Some(Action::OpenPrefix)),
            (shift('!'), Some(Action::Open(0))),
            (shift('^'), Some(Action::Open(5))),
            (key(KeyCode::Char('s')), Some(Action::OpenQuery)),
            (key(KeyCode::Char('?')), Some(Action::Help)),
            (key(KeyCode::Esc), Some(Action::Back)),
            (key(KeyCode::Char('q')), Some(Action::Quit)),
            (
                KeyEvent::new(KeyCode::Char('c'), KeyModifiers::CONTROL),
                Some(Action::Quit),
            ),
            (
                KeyEvent::new(KeyCode::Char('q'), KeyModifiers::CONTROL),
                None,
            ),
            (key(KeyCode::Char('x')), Some(Action::Skip)),
            (key(KeyCode::Char('t')), Some(Action::SubmitTop)),
            (key(KeyCode::Char('z')), None),
        ];
        for (k, expected) in table {
            assert_eq!(action_for(k), expected, "{k:?}");
        }
    }

    #[test]
    fn help_covers_every_binding() {
        let lines = help_lines(6);
        assert_eq!(lines.len(), KEYMAP.len());
        assert!(lines.iter().any(|(k, _)| k == "1-6"));
        assert!(lines.iter().any(|(k, _)| k == "q/Ctrl-C"));
        let footer = hints(6);
        assert_eq!(footer[0], ("1-6".to_string(), "rank"));
    }
}
