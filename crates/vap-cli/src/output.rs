//! Formatting and writing what the commands print.

use std::io::Write as _;

use serde::Serialize;

use crate::error::CliError;

/// Compact JSON on one line (f64 in shortest round-trip form; non-finite numbers as `null`).
pub fn to_json(value: &impl Serialize) -> Result<String, CliError> {
    serde_json::to_string(value)
        .map(|mut s| {
            s.push('\n');
            s
        })
        .map_err(|e| CliError::other("json", e.to_string()))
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
pub fn write_stdout(text: &str) -> Result<(), CliError> {
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => Err(CliError::Stdout(e)),
        _ => Ok(()),
    }
}

#[cfg(test)]
mod tests {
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
}
