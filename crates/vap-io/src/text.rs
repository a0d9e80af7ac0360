//! Shared helpers for the text formats: decoding bytes to UTF-8 text and parsing numbers.

use crate::error::{IoError, Result, display_name, snippet, too_large};
use crate::limits::MAX_LINE_BYTES;

const UTF8_BOM: &[u8] = b"\xEF\xBB\xBF";

/// The bytes as UTF-8 text, without a leading byte-order mark.
///
/// Refuses, in this order: more than `max_bytes`, UTF-32 and UTF-16 (by byte-order mark, or by
/// where the NUL bytes between ASCII characters are), other NUL bytes (binary, or all NUL), invalid
/// UTF-8 (naming the line and byte column), and no bytes or only whitespace.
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
    // The UTF-32 little-endian mark begins with the UTF-16 one: test it first.
    if bytes.starts_with(b"\xFF\xFE\0\0") || bytes.starts_with(b"\0\0\xFE\xFF") {
        return Err(IoError::Utf32 {
            source_name: name(),
        });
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
        match wide_encoding(body) {
            Some(Wide::Utf32) => {
                return Err(IoError::Utf32 {
                    source_name: name(),
                });
            }
            Some(Wide::Utf16) => {
                return Err(IoError::Utf16 {
                    source_name: name(),
                });
            }
            None => {}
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

/// A text encoding of code units wider than a byte.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Wide {
    Utf16,
    Utf32,
}

/// UTF-16 or UTF-32 without a byte-order mark, judged on the first KiB: ASCII text in them puts
/// its non-NUL bytes at one position in four (UTF-32) or in two (UTF-16), and NUL bytes at the
/// others. Where at least 40 % of the bytes at the other positions are NUL and most of the
/// non-NUL bytes are at those one (or two) positions, that is the encoding. Bytes that are all
/// NUL are neither: they are not text.
fn wide_encoding(bytes: &[u8]) -> Option<Wide> {
    let sample = bytes.get(..1024).unwrap_or(bytes);
    let mut nonzero = [0usize; 4];
    let mut zero = [0usize; 4];
    for (i, &b) in sample.iter().enumerate() {
        if b == 0 {
            zero[i % 4] += 1;
        } else {
            nonzero[i % 4] += 1;
        }
    }
    let total_nonzero: usize = nonzero.iter().sum();
    if total_nonzero == 0 {
        return None;
    }
    // Most non-NUL bytes at the positions `at`, and many NUL bytes at the others.
    let fits = |at: &[usize]| {
        let inside: usize = at.iter().map(|&r| nonzero[r]).sum();
        let (zeros, slots) = (0..4)
            .filter(|r| !at.contains(r))
            .fold((0, 0), |(z, n), r| (z + zero[r], n + zero[r] + nonzero[r]));
        inside * 10 >= total_nonzero * 9 && slots > 0 && zeros * 5 >= slots * 2
    };
    if fits(&[0]) || fits(&[3]) {
        Some(Wide::Utf32)
    } else if fits(&[0, 2]) || fits(&[1, 3]) {
        Some(Wide::Utf16)
    } else {
        None
    }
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
        assert_eq!(wide_encoding(&utf16), Some(Wide::Utf16));
        assert_eq!(wide_encoding(b"t,x\n0,1\n\0"), None);
    }

    #[test]
    fn utf32_and_nul_bytes_are_told_from_utf16() {
        let text = "t,x\n0,1\n1,2\n";
        let utf32_le: Vec<u8> = text
            .chars()
            .flat_map(|c| (c as u32).to_le_bytes())
            .collect();
        let utf32_be: Vec<u8> = text
            .chars()
            .flat_map(|c| (c as u32).to_be_bytes())
            .collect();
        let utf16_be: Vec<u8> = text.encode_utf16().flat_map(u16::to_be_bytes).collect();
        let with_bom = |bom: &[u8], body: &[u8]| -> Vec<u8> { [bom, body].concat() };
        let utf32 = IoError::Utf32 {
            source_name: "a.csv".to_owned(),
        };
        let utf16 = IoError::Utf16 {
            source_name: "a.csv".to_owned(),
        };
        for (what, bytes, want) in [
            ("UTF-32 LE", utf32_le.clone(), &utf32),
            ("UTF-32 BE", utf32_be.clone(), &utf32),
            (
                "UTF-32 LE, BOM",
                with_bom(b"\xFF\xFE\0\0", &utf32_le),
                &utf32,
            ),
            (
                "UTF-32 BE, BOM",
                with_bom(b"\0\0\xFE\xFF", &utf32_be),
                &utf32,
            ),
            ("UTF-16 BE", utf16_be.clone(), &utf16),
            ("UTF-16 BE, BOM", with_bom(b"\xFE\xFF", &utf16_be), &utf16),
        ] {
            assert_eq!(
                decode_text("a.csv", &bytes, 1 << 20).as_ref(),
                Err(want),
                "{what}"
            );
        }
        assert_eq!(utf32.to_string(), "a.csv: file is UTF-32; save it as UTF-8");
        // Only NUL bytes: not text at all, and not UTF-16 either.
        assert_eq!(
            decode_text("zeros.csv", &[0; 1000], 1 << 20),
            Err(IoError::NotText {
                source_name: "zeros.csv".to_owned(),
                line: 1,
                offset: 0
            })
        );
    }

    #[test]
    fn line_of_counts_newlines() {
        assert_eq!(line_of(b"a\nb\nc", 0), 1);
        assert_eq!(line_of(b"a\nb\nc", 2), 2);
        assert_eq!(line_of(b"a\nb\nc", 4), 3);
    }
}
