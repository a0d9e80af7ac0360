//! Formatting and writing what the commands print.

use std::fmt::Write as _;
use std::io::Write as _;

use serde::Serialize;

use crate::error::CliError;
pub use crate::escape::{shown, shown_list, terminal_text};

/// Compact JSON on one line (f64 in shortest round-trip form; non-finite numbers as `null`),
/// with no control character left raw (see [`json_controls_escaped`]), and a line break.
pub fn to_json(value: &impl Serialize) -> Result<String, CliError> {
    json_text(value).map(|mut s| {
        s.push('\n');
        s
    })
}

/// [`to_json`] without the line break: one value of a JSON array or a JSON Lines line.
pub fn json_text(value: &impl Serialize) -> Result<String, CliError> {
    serde_json::to_string(value)
        .map(json_controls_escaped)
        .map_err(|e| CliError::other("json", e.to_string()))
}

/// JSON text with DEL and the C1 controls (U+0080–U+009F; U+009B is a terminal's CSI) written as
/// `\uXXXX` escapes. serde_json escapes the C0 controls only; JSON allows the others raw, but a
/// terminal may act on them. They can only stand inside strings, where the escape is the same
/// character.
pub fn json_controls_escaped(json: String) -> String {
    if !json.chars().any(char::is_control) {
        return json;
    }
    let mut out = String::with_capacity(json.len() + 16);
    for c in json.chars() {
        if c.is_control() {
            // Writing to a String cannot fail.
            let _ = write!(out, "\\u{:04x}", u32::from(c));
        } else {
            out.push(c);
        }
    }
    out
}

/// What stands beside a μ of `null` (+∞) in JSON, and in words in a summary.
pub const SINGULAR_NOTE: &str = "numerically singular: its smallest singular value is 0 at f64 \
                                 precision, so μ is unbounded";

/// [`SINGULAR_NOTE`] for an infinite μ, `None` otherwise.
pub fn mu_note(mu: f64) -> Option<&'static str> {
    (!mu.is_finite()).then_some(SINGULAR_NOTE)
}

/// μ for people: the number, and "(numerically singular)" where it is unbounded.
pub fn fmt_mu(mu: f64) -> String {
    if mu.is_finite() {
        fmt_num(mu)
    } else {
        "inf (numerically singular)".to_owned()
    }
}

/// The first line of a summary: `FILE (demo K, "NAME"): m samples × d dims (DIMS), T s`.
pub fn demo_line(out: &mut String, file: &str, demo_index: usize, demo: &vap_core::Demonstration) {
    // Writing to a String cannot fail.
    let _ = writeln!(
        out,
        "{} (demo {demo_index}, \"{}\"): {} samples × {} dims ({}), {} s",
        shown(file),
        shown(demo.name()),
        demo.sample_count(),
        demo.dim_count(),
        shown_list(demo.dims()),
        fmt_num(demo.duration_secs()),
    );
}

/// A number for people: 6 significant digits, plain notation from 1e-4 to 1e9, scientific
/// outside, `inf`/`NaN` as Rust writes them.
pub fn fmt_num(v: f64) -> String {
    if !v.is_finite() {
        return format!("{v}");
    }
    if v == 0.0 {
        return "0".to_string();
    }
    let a = v.abs();
    if (1e-4..1e9).contains(&a) {
        // Decimals so that 6 significant digits show; then drop trailing zeros.
        let magnitude = a.log10().floor() as i32;
        let decimals = usize::try_from(5 - magnitude).unwrap_or(0);
        let s = format!("{v:.decimals$}");
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    } else {
        format!("{v:.5e}")
    }
}

/// Writes `text` to stdout. A closed pipe (`vap … | head`) is not an error: the reader has what
/// it wanted.
///
/// Whatever a command built, no control character but the line break reaches the terminal
/// (see [`terminal_text`]): JSON holds none raw ([`to_json`]), and summaries escape the names
/// they show ([`shown`]), so this only catches what those missed.
pub fn write_stdout(text: &str) -> Result<(), CliError> {
    let text = terminal_text(text);
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => Err(CliError::Stdout(e)),
        _ => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use std::borrow::Cow;

    use super::*;

    #[test]
    fn numbers() {
        assert_eq!(fmt_num(0.0), "0");
        assert_eq!(fmt_num(82.612_345_678), "82.6123");
        assert_eq!(fmt_num(-1.5), "-1.5");
        assert_eq!(fmt_num(1e9), "1.00000e9");
        assert_eq!(fmt_num(123_456.7), "123457");
        assert_eq!(fmt_num(0.000_123_456_78), "0.000123457");
        assert_eq!(fmt_num(1e-12), "1.00000e-12");
        assert_eq!(fmt_num(f64::INFINITY), "inf");
    }

    #[test]
    fn control_characters_are_escaped_for_the_terminal() {
        let osc = "\u{1b}]0;pwned\u{7}x";
        assert_eq!(shown(osc), "\\u{1b}]0;pwned\\u{7}x");
        assert_eq!(
            shown("a\nb\tc\rd\u{9b}e\u{7f}"),
            "a\\u{a}b\\u{9}c\\u{d}d\\u{9b}e\\u{7f}"
        );
        assert!(matches!(shown("plain δ, x"), Cow::Borrowed("plain δ, x")));
        assert_eq!(
            terminal_text("line 1\u{1b}[2J\nline 2\n"),
            "line 1\\u{1b}[2J\nline 2\n"
        );
        // JSON: serde_json escapes the C0 controls; DEL and C1 become \u escapes of the same
        // characters, so the value reads back unchanged.
        let name = format!("{osc}\u{7f}\u{9b}31m");
        let json = to_json(&vec![name.clone()]).unwrap();
        assert!(!json.trim_end().chars().any(char::is_control), "{json:?}");
        assert_eq!(
            serde_json::from_str::<Vec<String>>(&json).unwrap(),
            vec![name]
        );
    }
}
