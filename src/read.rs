//! Reading the text files a user hands mixrank (sets, manifests, specs, motions, LeRobot and
//! Minari metadata): UTF-8 checked, with the first bad byte's line and column named; a leading
//! byte-order mark dropped (Windows editors and Excel write one, and serde_json refuses it at
//! "line 1 column 1"); and JSON syntax errors explained where a common writer caused them.

use std::path::Path;

use crate::{Error, Result};

/// U+FEFF at the start of a file marks its byte order; in UTF-8 it carries nothing.
const BYTE_ORDER_MARK: char = '\u{feff}';

/// The text of `path` without a leading byte-order mark; an error names the file, and the line
/// and column of the first byte that is not UTF-8.
pub fn read_text(path: &Path) -> Result<String> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, "cannot read", e))?;
    text_of(path, bytes)
}

/// `bytes` (read from `path`) as text, checked and without a byte-order mark.
pub fn text_of(path: &Path, bytes: Vec<u8>) -> Result<String> {
    let mut text = String::from_utf8(bytes).map_err(|e| {
        let at = e.utf8_error().valid_up_to();
        let before = &e.as_bytes()[..at];
        let line = before.iter().filter(|&&b| b == b'\n').count() + 1;
        let column = at
            - before
                .iter()
                .rposition(|&b| b == b'\n')
                .map_or(0, |i| i + 1)
            + 1;
        Error::data(
            path,
            format!(
                "line {line}, column {column}: not UTF-8 text (byte 0x{:02x})",
                e.as_bytes()[at]
            ),
        )
    })?;
    if text.starts_with(BYTE_ORDER_MARK) {
        text.drain(..BYTE_ORDER_MARK.len_utf8());
    }
    Ok(text)
}

/// `bytes` without a leading UTF-8 byte-order mark (for readers that parse bytes).
pub fn strip_byte_order_mark(bytes: &[u8]) -> &[u8] {
    bytes.strip_prefix("\u{feff}".as_bytes()).unwrap_or(bytes)
}

/// serde_json's message for `e`, parsing `text`, with what a user needs to fix it: at a NaN or
/// Infinity (which JSON does not allow but Python's `json.dump` writes by default), or a null
/// where a number belongs (Python's None), it says so, and names the `"id"` of the object
/// around it, which in a set's trajectory list is the trajectory's.
pub fn json_error(text: &str, e: &serde_json::Error) -> String {
    let plain = e.to_string();
    // serde's line and column (1-based, the column in bytes) point at the token it could not
    // read, or just past the value of the wrong type.
    let line_start: usize = text
        .split_inclusive('\n')
        .take(e.line().saturating_sub(1))
        .map(str::len)
        .sum();
    let at = floor_boundary(text, line_start + e.column().saturating_sub(1));
    if e.is_data() && plain.starts_with("invalid type: null, expected f64") {
        let whose = id_around(text, at).map_or(String::new(), |id| format!(" (trajectory `{id}`)"));
        return format!(
            "{plain}: a value there{whose} is null (Python's json writes None as null); every \
             value must be a finite number"
        );
    }
    if !e.is_syntax() {
        return plain;
    }
    let token = &text[floor_boundary(text, at.saturating_sub(1))..floor_boundary(text, at + 9)];
    if !["NaN", "Infinity"].iter().any(|t| token.contains(t)) {
        return plain;
    }
    let whose = id_around(text, at).map_or(String::new(), |id| format!(" (trajectory `{id}`)"));
    format!(
        "{plain}: a value there{whose} is NaN or Infinity, which JSON does not allow (Python's \
         json.dump writes them unless allow_nan=False); every value must be a finite number"
    )
}

/// The first position of `positions` (walked in their order) holding a `wanted` brace that no
/// `other` brace met before it pairs with: the edge of the object the walk starts in.
fn unmatched(
    bytes: &[u8],
    positions: impl Iterator<Item = usize>,
    wanted: u8,
    other: u8,
) -> Option<usize> {
    let mut depth = 0usize;
    for i in positions {
        match bytes[i] {
            b if b == other => depth += 1,
            b if b == wanted && depth == 0 => return Some(i),
            b if b == wanted => depth -= 1,
            _ => {}
        }
    }
    None
}

/// The largest character boundary of `text` at or below `i`.
fn floor_boundary(text: &str, i: usize) -> usize {
    let mut i = i.min(text.len());
    while !text.is_char_boundary(i) {
        i -= 1;
    }
    i
}

/// The value of the `"id": "..."` of the innermost object around byte `at` of `text`, if it
/// has one that is a plain string. Braces inside strings are not told apart: a guess for an
/// error message, never for the data.
fn id_around(text: &str, at: usize) -> Option<&str> {
    let bytes = text.as_bytes();
    let start = unmatched(bytes, (0..at).rev(), b'{', b'}')?;
    let end = unmatched(bytes, at..bytes.len(), b'}', b'{').unwrap_or(bytes.len());
    let object = &text[start..end];
    let key = object.find("\"id\"")?;
    let rest = object[key + 4..]
        .trim_start()
        .strip_prefix(':')?
        .trim_start();
    let rest = rest.strip_prefix('"')?;
    let id = &rest[..rest.find('"')?];
    (!id.contains('\\')).then_some(id)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_byte_order_mark_is_dropped_and_bad_bytes_are_placed() {
        let path = Path::new("set.json");
        let text = text_of(path, b"\xef\xbb\xbf{\"a\": 1}".to_vec()).unwrap();
        assert_eq!(text, "{\"a\": 1}");
        // Only at the start: one inside the text is the user's.
        let inner = text_of(path, "x\u{feff}".as_bytes().to_vec()).unwrap();
        assert_eq!(inner, "x\u{feff}");
        let err = text_of(path, b"ok\nab\xffc".to_vec())
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("set.json") && err.contains("line 2, column 3"),
            "{err}"
        );
        assert_eq!(strip_byte_order_mark(b"\xef\xbb\xbf{}"), b"{}");
        assert_eq!(strip_byte_order_mark(b"{}"), b"{}");
    }

    #[test]
    fn nan_names_the_trajectory_it_is_in() {
        let text = "{\"trajectories\": [{\"id\": \"a\", \"features\": [1, 2]},\n \
                    {\"id\": \"b\", \"features\": [NaN, 2]}]}";
        let e = serde_json::from_str::<serde_json::Value>(text).unwrap_err();
        let message = json_error(text, &e);
        assert!(message.contains("trajectory `b`"), "{message}");
        assert!(message.contains("NaN or Infinity"), "{message}");
        // The id after the value, in its own object, not the one before it.
        let text =
            "[{\"id\": \"a\", \"features\": [1]}, {\"features\": [NaN], \"éé\": 1, \"id\": \"b\"}]";
        let e = serde_json::from_str::<serde_json::Value>(text).unwrap_err();
        assert!(json_error(text, &e).contains("trajectory `b`"));
        // Two-byte characters wherever the look-around window may end: every prefix past the
        // NaN (serde stops there first) is explained, none panics.
        let text = "[{\"features\": [NaN]}, \"éééééééééé\"]";
        let from = text.find("NaN").unwrap();
        for end in (from + 3..=text.len()).filter(|&i| text.is_char_boundary(i)) {
            let cut = &text[..end];
            let e = serde_json::from_str::<serde_json::Value>(cut).unwrap_err();
            let message = json_error(cut, &e);
            assert!(message.contains("NaN or Infinity"), "{end}: {message}");
        }
        let text = "{\"x\": -Infinity}";
        let e = serde_json::from_str::<serde_json::Value>(text).unwrap_err();
        let message = json_error(text, &e);
        assert!(message.contains("NaN or Infinity") && !message.contains("trajectory"));
        // Any other error is serde's own.
        let text = "{\"x\": tru}";
        let e = serde_json::from_str::<serde_json::Value>(text).unwrap_err();
        assert_eq!(json_error(text, &e), e.to_string());
    }
}
