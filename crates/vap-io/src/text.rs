//! Shared helpers for the text formats: decoding bytes to UTF-8 text and parsing numbers.

use crate::error::{IoError, Result, display_name, snippet, too_large};
use crate::limits::MAX_LINE_BYTES;

const UTF8_BOM: &[u8] = b"\xEF\xBB\xBF";

/// The bytes as UTF-8 text, without a leading byte-order mark.
///
/// Refuses, in this order: more than `max_bytes`, no bytes or only whitespace, UTF-16/32 (by
/// byte-order mark, or NUL bytes between ASCII), NUL bytes (binary), and invalid UTF-8 (naming the
/// line and byte column).
pub(crate) fn decode_text<'a>(
    source_name: &str,
    bytes: &'a [u8],
    max_bytes: usize,
) -> Result<&'a str> {
    let name = || display_name(source_name);
    if bytes.len() > max_bytes {
        return Err(too_large(
            source_name,
            "input size in bytes",
            max_bytes,
            Some(bytes.len()),
        ));
    }
    if bytes.starts_with(b"\xFF\xFE") || bytes.starts_with(b"\xFE\xFF") {
        return Err(IoError::Utf16 {
            source_name: name(),
        });
    }
    let (body, skipped) = match bytes.strip_prefix(UTF8_BOM) {
        Some(rest) => (rest, UTF8_BOM.len()),
        None => (bytes, 0),
    };
    if let Some(first_nul) = body.iter().position(|&b| b == 0) {
        if looks_like_utf16(body) {
            return Err(IoError::Utf16 {
                source_name: name(),
            });
        }
        return Err(IoError::NotText {
            source_name: name(),
            line: line_of(body, first_nul),
            offset: first_nul + skipped,
        });
    }
    let text = match std::str::from_utf8(body) {
        Ok(text) => text,
        Err(e) => {
            let at = e.valid_up_to();
            let line_start = body
                .get(..at)
                .unwrap_or(body)
                .iter()
                .rposition(|&b| b == b'\n')
                .map_or(0, |p| p + 1);
            return Err(IoError::InvalidUtf8 {
                source_name: name(),
                line: line_of(body, at),
                column: at - line_start + 1,
                byte: body.get(at).copied().unwrap_or(0),
            });
        }
    };
    if text.trim().is_empty() {
        return Err(IoError::Empty {
            source_name: name(),
        });
    }
    Ok(text)
}

/// [`decode_text`] for the line-oriented formats (tables, JIGSAWS), which also refuse a line
/// longer than [`MAX_LINE_BYTES`]. JSON documents are bounded by size and nesting instead.
pub(crate) fn decode_lines<'a>(
    source_name: &str,
    bytes: &'a [u8],
    max_bytes: usize,
) -> Result<&'a str> {
    let text = decode_text(source_name, bytes, max_bytes)?;
    check_line_lengths(source_name, text, MAX_LINE_BYTES)?;
    Ok(text)
}

/// Refuses a line longer than `max_line_bytes` (terminator excluded), naming it.
fn check_line_lengths(source_name: &str, text: &str, max_line_bytes: usize) -> Result<()> {
    for line in text.split('\n') {
        let len = line.strip_suffix('\r').unwrap_or(line).len();
        if len > max_line_bytes {
            return Err(too_large(
                source_name,
                "line length in bytes",
                max_line_bytes,
                Some(len),
            ));
        }
    }
    Ok(())
}

/// UTF-16 without a byte-order mark: in the first KiB, at least 40 % of the bytes at even (or at
/// odd) positions are NUL — the high bytes of ASCII characters.
fn looks_like_utf16(bytes: &[u8]) -> bool {
    let sample = bytes.get(..1024).unwrap_or(bytes);
    if sample.len() < 2 {
        return false;
    }
    let zeros_at = |parity: usize| {
        sample
            .iter()
            .skip(parity)
            .step_by(2)
            .filter(|&&b| b == 0)
            .count()
    };
    let half = sample.len() / 2;
    let threshold = (half * 2).div_ceil(5).max(1);
    zeros_at(0) >= threshold || zeros_at(1) >= threshold
}

/// The 1-based line of byte `offset`.
pub(crate) fn line_of(bytes: &[u8], offset: usize) -> usize {
    1 + bytes
        .get(..offset)
        .unwrap_or(bytes)
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
}

/// Why a field is not a usable number.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum NumProblem {
    Empty,
    NotANumber,
    NonFinite,
    OutOfRange,
}

/// A finite f64 from a trimmed field. `nan` and `inf` are refused as non-finite; a number that
/// overflows f64 (`1e999`) as out of range.
pub(crate) fn parse_f64(field: &str) -> std::result::Result<f64, NumProblem> {
    if field.is_empty() {
        return Err(NumProblem::Empty);
    }
    match field.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(v) if v.is_nan() => Err(NumProblem::NonFinite),
        Ok(_) => {
            let unsigned = field.trim_start_matches(['+', '-']);
            if unsigned
                .get(..3)
                .is_some_and(|head| head.eq_ignore_ascii_case("inf"))
            {
                Err(NumProblem::NonFinite)
            } else {
                Err(NumProblem::OutOfRange)
            }
        }
        Err(_) => Err(NumProblem::NotANumber),
    }
}

/// The error for a field that failed [`parse_f64`].
pub(crate) fn number_error(
    source_name: &str,
    line: usize,
    column: usize,
    field: &str,
    problem: NumProblem,
) -> IoError {
    let source_name = display_name(source_name);
    let value = snippet(field);
    match problem {
        NumProblem::Empty => IoError::MissingValue {
            source_name,
            line,
            column,
        },
        NumProblem::NotANumber => IoError::NotANumber {
            source_name,
            line,
            column,
            value,
        },
        NumProblem::NonFinite => IoError::NonFinite {
            source_name,
            line,
            column,
            value,
        },
        NumProblem::OutOfRange => IoError::OutOfRange {
            source_name,
            line,
            column,
            value,
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parse_f64_classifies() {
        assert_eq!(parse_f64("1.5"), Ok(1.5));
        assert_eq!(parse_f64("-2e3"), Ok(-2000.0));
        assert_eq!(parse_f64("1e-999"), Ok(0.0));
        assert_eq!(parse_f64(""), Err(NumProblem::Empty));
        for s in ["nan", "NaN", "-nan", "inf", "-inf", "+Infinity", "INF"] {
            assert_eq!(parse_f64(s), Err(NumProblem::NonFinite), "{s}");
        }
        for s in ["1e999", "-1e400", "1.8e308"] {
            assert_eq!(parse_f64(s), Err(NumProblem::OutOfRange), "{s}");
        }
        for s in ["abc", "1,5", "0x10", "1 2", "--1", "in"] {
            assert_eq!(parse_f64(s), Err(NumProblem::NotANumber), "{s}");
        }
    }

    #[test]
    fn utf16_detected_without_bom() {
        let utf16: Vec<u8> = "t,x\n0,1\n"
            .encode_utf16()
            .flat_map(u16::to_le_bytes)
            .collect();
        assert!(looks_like_utf16(&utf16));
        assert!(!looks_like_utf16(b"t,x\n0,1\n\0"));
    }

    #[test]
    fn line_of_counts_newlines() {
        assert_eq!(line_of(b"a\nb\nc", 0), 1);
        assert_eq!(line_of(b"a\nb\nc", 2), 2);
        assert_eq!(line_of(b"a\nb\nc", 4), 3);
    }
}
