//! The one error type of vap-io.
//!
//! Every message is one line: the file first, then where (line and column, 1-based, or a byte
//! offset for binary files), then what is wrong, the offending value last, e.g.
//! `data.csv: line 7, column 3: not a number: "abc"`. Text taken from the file is quoted with
//! Rust's `{:?}` so a stray newline or control character in it cannot break the line.

use std::fmt;

use vap_core::CoreError;

/// Where in a `.mat` file something is: a byte offset in the file, or, for data that was stored
/// compressed, a byte offset in the decompressed data of the compressed element at `compressed_at`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MatPos {
    /// Byte offset (0-based) in the file, or in the decompressed data.
    pub offset: usize,
    /// File offset of the compressed element whose decompressed data `offset` points into.
    pub compressed_at: Option<usize>,
}

impl fmt::Display for MatPos {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.compressed_at {
            None => write!(f, "byte {}", self.offset),
            Some(at) => write!(
                f,
                "byte {} of the data decompressed from the element at byte {at}",
                self.offset
            ),
        }
    }
}

/// Everything that can go wrong reading or writing VAP Studio files.
///
/// The fields mean the same in every variant:
/// - `source_name`: whatever the caller named the input (a path, an uploaded file's name), with
///   control characters replaced; shown first in every message;
/// - `line`, `column`: 1-based; in tables and JIGSAWS files the column is the field number, in
///   JSON the character column;
/// - `value`, `name`, `first`, `second`: text from the file, at most 60 characters;
/// - `at`: where in a `.mat` file ([`MatPos`]);
/// - `what`, `problem`, `reason`, `detail`, `message`: what is wrong, in words;
/// - `expected`/`got`, `limit`/`got`, `previous`/`value`: the numbers compared.
///
/// [`IoError::source_name`], [`IoError::line`] and [`IoError::column`] read the common ones.
// The fields are documented once, above, rather than on each of the variants.
#[allow(missing_docs)]
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum IoError {
    // ----- any text file -----
    /// The input holds no bytes, or only whitespace.
    #[error("{source_name}: file is empty")]
    Empty { source_name: String },
    /// The input exceeds one of the limits in [`crate::limits`].
    ///
    /// `what` names the limit (e.g. `"data rows"`); `got` is the offending size where it is
    /// known (a reader that stops at the first value past the limit only knows it is over).
    #[error("{source_name}: too large: {what} over the limit of {limit}{}", got_suffix(*.got))]
    TooLarge {
        source_name: String,
        what: &'static str,
        limit: u64,
        got: Option<u64>,
    },
    /// UTF-16 text: a byte-order mark, or NUL bytes at every other position.
    #[error("{source_name}: file is UTF-16; save it as UTF-8")]
    Utf16 { source_name: String },
    /// UTF-32 text: a byte-order mark, or three NUL bytes beside each ASCII character.
    #[error("{source_name}: file is UTF-32; save it as UTF-8")]
    Utf32 { source_name: String },
    /// NUL bytes in a text file: most likely a binary file.
    #[error("{source_name}: line {line}: not a text file (NUL byte at byte offset {offset})")]
    NotText {
        source_name: String,
        line: usize,
        offset: usize,
    },
    /// Bytes that are not UTF-8.
    #[error(
        "{source_name}: line {line}, column {column}: not UTF-8 text (binary file, or saved in another encoding?): byte 0x{byte:02x}"
    )]
    InvalidUtf8 {
        source_name: String,
        line: usize,
        /// Byte column (1-based) within the line.
        column: usize,
        byte: u8,
    },

    // ----- tables (CSV/TSV) and JIGSAWS -----
    /// A header, but no data rows after it.
    #[error("{source_name}: line {line}: header only, no data rows")]
    NoDataRows { source_name: String, line: usize },
    /// Fewer data rows than a demonstration needs (2).
    #[error("{source_name}: need at least 2 data rows (samples), got {got}")]
    TooFewRows { source_name: String, got: usize },
    /// The first line holds only numbers: a table needs a header naming its columns.
    #[error(
        "{source_name}: line {line}: the first line looks like data, not a header; add a header line such as \"t,x,y\": {value:?}"
    )]
    MissingHeader {
        source_name: String,
        line: usize,
        value: String,
    },
    /// The first line is numbers separated by spaces, but not the 76 of a JIGSAWS file.
    #[error(
        "{source_name}: line {line}: {got} numbers separated by spaces, where a JIGSAWS kinematics file has 76 per line (a table needs a header line such as \"t,x,y\")"
    )]
    NumbersWithoutHeader {
        source_name: String,
        line: usize,
        got: usize,
    },
    /// A field that should hold a number holds something else.
    #[error("{source_name}: line {line}, column {column}: not a number: {value:?}")]
    NotANumber {
        source_name: String,
        line: usize,
        column: usize,
        value: String,
    },
    /// An empty field where a number belongs.
    #[error("{source_name}: line {line}, column {column}: missing value (empty field)")]
    MissingValue {
        source_name: String,
        line: usize,
        column: usize,
    },
    /// `nan`, `inf`, `infinity` (any case, any sign): trajectories must be finite.
    #[error("{source_name}: line {line}, column {column}: value must be finite: {value:?}")]
    NonFinite {
        source_name: String,
        line: usize,
        column: usize,
        value: String,
    },
    /// A number too large for f64 (e.g. `1e999`).
    #[error(
        "{source_name}: line {line}, column {column}: number out of range (beyond ±1.8e308): {value:?}"
    )]
    OutOfRange {
        source_name: String,
        line: usize,
        column: usize,
        value: String,
    },
    /// Nine values given as an orientation that are not (close to) a rotation matrix.
    #[error(
        "{source_name}: line {line}, columns {first_column}–{last_column}: not a rotation: its \
         columns are {distance:.3e} from orthonormal (at most {tolerance:e}){reflection}"
    )]
    NotARotation {
        source_name: String,
        line: usize,
        /// 1-based columns of the nine values.
        first_column: usize,
        last_column: usize,
        distance: f64,
        tolerance: f64,
        /// `", and it is a reflection (determinant −1)"` where it is one, else empty.
        reflection: &'static str,
    },
    /// A row with a different number of fields than expected.
    #[error("{source_name}: line {line}: expected {expected} fields, got {got}")]
    WrongFieldCount {
        source_name: String,
        line: usize,
        expected: usize,
        got: usize,
    },
    /// A timestamp not greater than the one on the previous data row.
    #[error(
        "{source_name}: line {line}, column {column}: time must strictly increase: {value} after {previous}"
    )]
    TimeNotIncreasing {
        source_name: String,
        line: usize,
        column: usize,
        previous: f64,
        value: f64,
    },
    /// No column named `t`, `time` or `timestamp`, and no sample rate given.
    #[error(
        "{source_name}: line 1: no time column (name one t, time or timestamp, or give a sample rate); columns found: {found}"
    )]
    NoTimeColumn { source_name: String, found: String },
    /// Two columns that both name the time.
    #[error(
        "{source_name}: line {line}: two time columns, {first:?} (column {first_column}) and {second:?} (column {second_column})"
    )]
    AmbiguousTimeColumn {
        source_name: String,
        line: usize,
        first: String,
        first_column: usize,
        second: String,
        second_column: usize,
    },
    /// Two label columns.
    #[error(
        "{source_name}: line {line}: two label columns, {first:?} (column {first_column}) and {second:?} (column {second_column})"
    )]
    AmbiguousLabelColumn {
        source_name: String,
        line: usize,
        first: String,
        first_column: usize,
        second: String,
        second_column: usize,
    },
    /// A label column whose value is empty or changes within the file (one file is one
    /// demonstration, with one label).
    #[error(
        "{source_name}: line {line}, column {column}: the label must be the same non-empty text on every row: {value:?} after {first:?}"
    )]
    LabelChanges {
        source_name: String,
        line: usize,
        column: usize,
        first: String,
        value: String,
    },
    /// Two columns with the same name.
    #[error("{source_name}: line {line}, column {column}: duplicate column name: {name:?}")]
    DuplicateColumn {
        source_name: String,
        line: usize,
        column: usize,
        name: String,
    },
    /// A header field with no name.
    #[error("{source_name}: line {line}, column {column}: empty column name")]
    EmptyColumnName {
        source_name: String,
        line: usize,
        column: usize,
    },
    /// A header with a time column and nothing else.
    #[error("{source_name}: line {line}: no data columns besides the time column")]
    NoDataColumns { source_name: String, line: usize },
    /// The table could not be split into records (e.g. an unclosed quote).
    #[error("{source_name}: line {line}: malformed table: {message}")]
    MalformedTable {
        source_name: String,
        line: usize,
        message: String,
    },
    /// The sample rate must be a positive finite number.
    #[error("{source_name}: sample rate must be positive and finite, got {value}")]
    InvalidSampleRate { source_name: String, value: f64 },

    // ----- MATLAB .mat -----
    /// Not a MATLAB v5 file.
    #[error("{source_name}: not a MATLAB 5 .mat file: {reason}")]
    NotMat { source_name: String, reason: String },
    /// A MATLAB v7.3 file, which is HDF5 underneath.
    #[error(
        "{source_name}: MATLAB v7.3 (HDF5) .mat files are not supported; save it with `save -v7`"
    )]
    MatV73 { source_name: String },
    /// The file ends inside a data element.
    #[error("{source_name}: truncated at {at}: {what}")]
    Truncated {
        source_name: String,
        at: MatPos,
        what: String,
    },
    /// A valid MAT v5 feature this reader does not handle (complex or sparse arrays, objects,
    /// function handles).
    #[error("{source_name}: {at}: unsupported in .mat files: {what}")]
    UnsupportedMat {
        source_name: String,
        at: MatPos,
        what: String,
    },
    /// A data element that breaks the MAT v5 format.
    #[error("{source_name}: {at}: malformed .mat: {problem}")]
    MalformedMat {
        source_name: String,
        at: MatPos,
        problem: String,
    },
    /// A compressed element that does not decompress.
    #[error("{source_name}: {at}: compressed data is corrupt: {detail}")]
    Decompress {
        source_name: String,
        at: MatPos,
        detail: String,
    },
    /// The variable a reader needs is not in the file.
    #[error("{source_name}: no variable {wanted:?}; variables found: {found}")]
    MissingVariable {
        source_name: String,
        wanted: &'static str,
        found: String,
    },
    /// The `.mat` has the right variable but not the LASA layout.
    #[error("{source_name}: not a LASA file: {problem}")]
    NotLasa {
        source_name: String,
        problem: String,
    },
    /// One LASA demo does not have the expected layout.
    #[error("{source_name}: demo {demo}: {problem}")]
    LasaDemo {
        source_name: String,
        /// 1-based demo number.
        demo: usize,
        problem: String,
    },
    /// One LASA demo fails a check of the core (e.g. time not increasing).
    #[error("{source_name}: demo {demo}: {source}")]
    LasaDemoCore {
        source_name: String,
        /// 1-based demo number.
        demo: usize,
        #[source]
        source: CoreError,
    },

    // ----- VAP documents (JSON) -----
    /// JSON syntax error, or a field of the wrong type.
    #[error("{source_name}: line {line}, column {column}: {message}")]
    Json {
        source_name: String,
        line: usize,
        column: usize,
        message: String,
    },
    /// JSON, but not a VAP document.
    #[error("{source_name}: not a VAP document: {problem}")]
    NotVapDocument {
        source_name: String,
        problem: String,
    },
    /// A document of a version this build does not know.
    #[error(
        "{source_name}: document version {version} is newer than this VAP Studio supports ({supported}); update VAP Studio"
    )]
    FutureVersion {
        source_name: String,
        version: u64,
        supported: u32,
    },
    /// A VAP document whose fields do not fit together.
    #[error("{source_name}: invalid VAP document: {problem}")]
    InvalidDocument {
        source_name: String,
        problem: String,
    },

    // ----- decoded trajectories -----
    /// A trajectory that cannot be decoded as asked: a time outside the movement, derivatives
    /// that overflow f64.
    #[error("{source_name}: {problem}")]
    Trajectory {
        source_name: String,
        problem: String,
    },

    // ----- share links -----
    /// A share link that is not a valid link of this format (see [`crate::share`]).
    #[error("{source_name}: not a valid VAP Studio link: {problem}")]
    BadLink {
        source_name: String,
        problem: String,
    },

    // ----- anything -----
    /// [`crate::load_any`] could tell neither from the name nor from the content what the file is.
    #[error(
        "{source_name}: unknown file format (expected CSV/TSV, JIGSAWS .txt, LASA .mat or a VAP document .json): {detail}"
    )]
    UnknownFormat { source_name: String, detail: String },
    /// The core refused the data.
    #[error("{source_name}: {source}")]
    Core {
        source_name: String,
        #[source]
        source: CoreError,
    },
}

impl IoError {
    /// The file name the error is about.
    pub fn source_name(&self) -> &str {
        match self {
            Self::Empty { source_name }
            | Self::TooLarge { source_name, .. }
            | Self::Utf16 { source_name }
            | Self::Utf32 { source_name }
            | Self::NotText { source_name, .. }
            | Self::InvalidUtf8 { source_name, .. }
            | Self::NoDataRows { source_name, .. }
            | Self::TooFewRows { source_name, .. }
            | Self::MissingHeader { source_name, .. }
            | Self::NumbersWithoutHeader { source_name, .. }
            | Self::NotANumber { source_name, .. }
            | Self::MissingValue { source_name, .. }
            | Self::NonFinite { source_name, .. }
            | Self::OutOfRange { source_name, .. }
            | Self::WrongFieldCount { source_name, .. }
            | Self::NotARotation { source_name, .. }
            | Self::TimeNotIncreasing { source_name, .. }
            | Self::NoTimeColumn { source_name, .. }
            | Self::AmbiguousTimeColumn { source_name, .. }
            | Self::AmbiguousLabelColumn { source_name, .. }
            | Self::LabelChanges { source_name, .. }
            | Self::DuplicateColumn { source_name, .. }
            | Self::EmptyColumnName { source_name, .. }
            | Self::NoDataColumns { source_name, .. }
            | Self::MalformedTable { source_name, .. }
            | Self::InvalidSampleRate { source_name, .. }
            | Self::NotMat { source_name, .. }
            | Self::UnsupportedMat { source_name, .. }
            | Self::MatV73 { source_name }
            | Self::Truncated { source_name, .. }
            | Self::MalformedMat { source_name, .. }
            | Self::Decompress { source_name, .. }
            | Self::MissingVariable { source_name, .. }
            | Self::NotLasa { source_name, .. }
            | Self::LasaDemo { source_name, .. }
            | Self::LasaDemoCore { source_name, .. }
            | Self::Json { source_name, .. }
            | Self::NotVapDocument { source_name, .. }
            | Self::FutureVersion { source_name, .. }
            | Self::InvalidDocument { source_name, .. }
            | Self::Trajectory { source_name, .. }
            | Self::BadLink { source_name, .. }
            | Self::UnknownFormat { source_name, .. }
            | Self::Core { source_name, .. } => source_name,
        }
    }

    /// The 1-based line the error is on, where it has one.
    pub fn line(&self) -> Option<usize> {
        match self {
            Self::NotText { line, .. }
            | Self::InvalidUtf8 { line, .. }
            | Self::NoDataRows { line, .. }
            | Self::MissingHeader { line, .. }
            | Self::NumbersWithoutHeader { line, .. }
            | Self::NotANumber { line, .. }
            | Self::MissingValue { line, .. }
            | Self::NonFinite { line, .. }
            | Self::OutOfRange { line, .. }
            | Self::WrongFieldCount { line, .. }
            | Self::NotARotation { line, .. }
            | Self::TimeNotIncreasing { line, .. }
            | Self::AmbiguousTimeColumn { line, .. }
            | Self::AmbiguousLabelColumn { line, .. }
            | Self::LabelChanges { line, .. }
            | Self::DuplicateColumn { line, .. }
            | Self::EmptyColumnName { line, .. }
            | Self::NoDataColumns { line, .. }
            | Self::MalformedTable { line, .. }
            | Self::Json { line, .. } => Some(*line),
            Self::NoTimeColumn { .. } => Some(1),
            _ => None,
        }
    }

    /// The 1-based column the error is at, where it has one.
    pub fn column(&self) -> Option<usize> {
        match self {
            Self::InvalidUtf8 { column, .. }
            | Self::NotANumber { column, .. }
            | Self::MissingValue { column, .. }
            | Self::NonFinite { column, .. }
            | Self::OutOfRange { column, .. }
            | Self::TimeNotIncreasing { column, .. }
            | Self::LabelChanges { column, .. }
            | Self::DuplicateColumn { column, .. }
            | Self::EmptyColumnName { column, .. }
            | Self::Json { column, .. } => Some(*column),
            _ => None,
        }
    }
}

/// The [`IoError::TooLarge`] for `what` over `limit` (`got` where known).
pub(crate) fn too_large(
    source_name: &str,
    what: &'static str,
    limit: usize,
    got: Option<usize>,
) -> IoError {
    IoError::TooLarge {
        source_name: display_name(source_name),
        what,
        limit: limit as u64,
        got: got.map(|n| n as u64),
    }
}

/// `": N"` for a known size, nothing for an unknown one.
fn got_suffix(got: Option<u64>) -> String {
    got.map(|n| format!(": {n}")).unwrap_or_default()
}

/// `Result` with [`IoError`].
pub type Result<T, E = IoError> = std::result::Result<T, E>;

/// A number for a message: shortest round-trip digits, in scientific notation outside
/// [1e-4, 1e9) so that 1e300 is not three hundred digits long.
pub fn message_num(v: f64) -> String {
    let a = v.abs();
    if a.is_finite() && a > 0.0 && !(1e-4..1e9).contains(&a) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// The caller's file name made safe for a one-line message: control characters (a newline in an
/// uploaded file's name) become U+FFFD.
pub(crate) fn display_name(source_name: &str) -> String {
    source_name
        .chars()
        .map(|c| if c.is_control() { '\u{FFFD}' } else { c })
        .collect()
}

/// At most 60 characters of a value taken from a file, for an error message.
pub(crate) fn snippet(value: &str) -> String {
    const MAX_CHARS: usize = 60;
    let mut chars = value.chars();
    let head: String = chars.by_ref().take(MAX_CHARS).collect();
    if chars.next().is_some() {
        format!("{head}…")
    } else {
        head
    }
}
