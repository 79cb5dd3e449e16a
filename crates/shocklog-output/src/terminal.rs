//! Control characters from input, made visible instead of obeyed.
//!
//! A terminal acts on ESC sequences (`\x1b[2J` clears the screen, `\x1b]52;c;...` sets
//! the clipboard), on C1 controls (U+0080..U+009F, which some terminals take as ESC +
//! letter), on carriage return and backspace (which overwrite what was printed). Every
//! string that comes from input is printed through [`escape`] (or [`Escaped`] in a
//! `format!`), which writes each such character as Rust writes it in a string
//! literal: `\u{1b}`, `\r`, `\n`, `\t`. Printable text, non-ASCII letters included,
//! passes unchanged.

use std::borrow::Cow;
use std::fmt;

/// True for a character a terminal may act on: C0 controls (newline and tab
/// included: a name from input must not break or forge a line), DEL, the C1
/// controls, and the Unicode line and paragraph separators and bidirectional
/// overrides that reorder what the reader sees.
pub fn is_unsafe(c: char) -> bool {
    c.is_control()
        || matches!(c, '\u{2028}' | '\u{2029}' | '\u{202a}'..='\u{202e}' | '\u{2066}'..='\u{2069}')
}

/// `text` with every [unsafe](is_unsafe) character written as an escape; borrowed when
/// there is none.
pub fn escape(text: &str) -> Cow<'_, str> {
    if !text.chars().any(is_unsafe) {
        return Cow::Borrowed(text);
    }
    Cow::Owned(Escaped(text).to_string())
}

/// A string from input for `format!`/`println!`: displays as [`escape`] does, without
/// allocating.
#[derive(Debug, Clone, Copy)]
pub struct Escaped<'a>(pub &'a str);

impl fmt::Display for Escaped<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        use fmt::Write;
        for c in self.0.chars() {
            match c {
                '\n' => f.write_str("\\n")?,
                '\r' => f.write_str("\\r")?,
                '\t' => f.write_str("\\t")?,
                c if is_unsafe(c) => write!(f, "\\u{{{:x}}}", c as u32)?,
                c => f.write_char(c)?,
            }
        }
        Ok(())
    }
}

/// A path for a message: its display form [escaped](escape), so a file name holding a
/// line break or an ESC sequence cannot forge a line or drive the terminal wherever the
/// message is printed (messages keep their own line breaks, see [`escape_message`]).
pub fn shown_path(path: &std::path::Path) -> String {
    escape(&path.display().to_string()).into_owned()
}

/// A whole diagnostic for the terminal: like [`escape`], but the message's own line
/// breaks (`\n`) stay. For messages put together by the tool, where any string from
/// input inside was not escaped at its source.
pub fn escape_message(text: &str) -> Cow<'_, str> {
    if !text.chars().any(|c| c != '\n' && is_unsafe(c)) {
        return Cow::Borrowed(text);
    }
    let mut out = String::with_capacity(text.len() + 8);
    for (i, line) in text.split('\n').enumerate() {
        if i > 0 {
            out.push('\n');
        }
        out.push_str(&escape(line));
    }
    Cow::Owned(out)
}

/// JSON text (as serde_json writes it, compact or pretty) made safe for a terminal
/// without changing the value: serde_json escapes the C0 controls inside strings but
/// leaves DEL, the C1 controls and the other [unsafe](is_unsafe) characters raw; each is
/// written here as a `\uXXXX` escape. C0 characters are left alone: raw, they can only
/// be the whitespace between tokens. Outside its strings JSON text is ASCII, so every
/// character escaped is inside a string, and all are in the Basic Multilingual Plane
/// (one `\u` escape each).
pub fn escape_json(json: &str) -> Cow<'_, str> {
    let escaped = |c: char| c >= '\u{7f}' && is_unsafe(c);
    if !json.chars().any(escaped) {
        return Cow::Borrowed(json);
    }
    let mut out = String::with_capacity(json.len() + 16);
    for c in json.chars() {
        if escaped(c) {
            use fmt::Write as _;
            let _ = write!(out, "\\u{:04x}", c as u32);
        } else {
            out.push(c);
        }
    }
    Cow::Owned(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escape_sequences_are_shown_not_obeyed() {
        assert_eq!(escape("\x1b[2Jtopic"), "\\u{1b}[2Jtopic");
        assert_eq!(escape("\x1b]52;c;aGk=\x07"), "\\u{1b}]52;c;aGk=\\u{7}");
        assert_eq!(escape("a\nb\r\tc"), "a\\nb\\r\\tc");
        assert_eq!(escape("\u{9b}31m"), "\\u{9b}31m");
        assert_eq!(escape("x\u{202e}gnp.exe"), "x\\u{202e}gnp.exe");
        assert_eq!(escape("\u{7f}"), "\\u{7f}");
    }

    #[test]
    fn printable_text_passes_borrowed() {
        for text in ["Susp Pos FL", "Zürich °C µs", "", "a b"] {
            assert!(matches!(escape(text), Cow::Borrowed(t) if t == text));
        }
    }

    #[test]
    fn json_keeps_its_value_and_loses_the_raw_controls() {
        let json = "{\"topic\":\"\\u001b[2J \u{9b}31m \u{7f} x\u{202e}y Zürich\"}";
        assert_eq!(
            escape_json(json),
            "{\"topic\":\"\\u001b[2J \\u009b31m \\u007f x\\u202ey Zürich\"}"
        );
        let pretty = "{\n  \"a\": \"µs\"\n}\n";
        assert!(matches!(escape_json(pretty), Cow::Borrowed(t) if t == pretty));
    }

    #[test]
    fn messages_keep_their_own_line_breaks() {
        assert_eq!(escape_message("one\ntwo \x1b[1m"), "one\ntwo \\u{1b}[1m");
        assert_eq!(escape_message("a\r\nb"), "a\\r\nb");
    }
}
