//! Text from files made safe to print: control characters shown as escapes, so that a name
//! from a file can neither drive the terminal nor forge a line of output. A leaf: errors and
//! output both use it.

use std::borrow::Cow;

/// `s` with every control character (C0, DEL, C1: ESC, BEL, CR, line breaks, tabs…) shown as
/// its Rust escape, e.g. `\u{1b}`: a name from a file shown to people can neither drive the
/// terminal nor forge a line of output.
pub fn shown(s: &str) -> Cow<'_, str> {
    escaped_except(s, None)
}

/// Names shown as by [`shown`], comma-separated.
pub fn shown_list(names: &[String]) -> String {
    names
        .iter()
        .map(|n| shown(n))
        .collect::<Vec<_>>()
        .join(", ")
}

/// `s` with every control character but `keep` escaped as in [`shown`].
fn escaped_except(s: &str, keep: Option<char>) -> Cow<'_, str> {
    let escape = |c: char| c.is_control() && Some(c) != keep;
    if !s.chars().any(escape) {
        return Cow::Borrowed(s);
    }
    let mut out = String::with_capacity(s.len() + 16);
    for c in s.chars() {
        if escape(c) {
            out.extend(c.escape_unicode());
        } else {
            out.push(c);
        }
    }
    Cow::Owned(out)
}

/// Text for a terminal: every control character but the line break escaped as in [`shown`].
pub fn terminal_text(s: &str) -> Cow<'_, str> {
    escaped_except(s, Some('\n'))
}
