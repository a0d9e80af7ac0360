//! CSV/TSV tables with a header (docs/method.md §11).
//!
//! ```text
//! t,x,y
//! 0.00,0.10,2.5
//! 0.01,0.12,2.4
//! ```
//!
//! - **Delimiter**: sniffed from the header line — the most frequent of tab, comma and semicolon
//!   outside quotes (ties: tab, then comma); a header with none of them is one column.
//! - **Header**: required. Fields may be quoted (`"x, mm"`) and are trimmed. Names must be
//!   non-empty and distinct. A first line of numbers is refused ([`IoError::MissingHeader`]).
//! - **Time column**: named `t`, `time` or `timestamp` in any case, optionally with a unit of
//!   seconds or milliseconds: `time_s`, `t_ms`, `time (s)`, `Time [ms]`, `timestamp_sec`.
//!   Milliseconds are converted to seconds. Times must strictly increase. Without a time column
//!   the caller must give a sample rate ([`TableOptions::sample_rate_hz`]), which is otherwise
//!   ignored.
//! - **Label column** (optional): named `label`, `class`, `skill`, `group` or `category` in
//!   any case; its text (the same, non-empty, on every row: one file is one demonstration) is the
//!   demonstration's label, e.g. `expert` or `novice` ([`read_table_labelled`]). It is not a dim.
//! - **Dims**: every other column, named by the header, in file order.
//! - **Text**: UTF-8 with or without a byte-order mark, LF or CRLF line ends; blank lines (also
//!   trailing ones) are skipped; numbers in Rust's syntax (`1.5`, `-2e-3`, `.5`); `nan` and
//!   `inf` are refused.

use nalgebra::DMatrix;
use vap_core::Demonstration;

use crate::error::{IoError, Result, display_name, snippet, too_large};
use crate::limits::{Limits, MAX_COLUMNS};
use crate::text::{decode_lines, number_error, parse_f64};

/// How to read a table.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct TableOptions {
    /// Sample rate in Hz for a table without a time column: sample j is at t = j / rate.
    /// Ignored when the table has a time column.
    pub sample_rate_hz: Option<f64>,
}

/// Reads a CSV/TSV table with a header into one demonstration named after the file's stem.
///
/// `source_name` is only used for the demonstration's name and in error messages. See the
/// [module documentation](self) for the accepted layout; every error names the line (1-based)
/// and, for a field, the column (the 1-based field number).
///
/// ```
/// use vap_io::table::{TableOptions, read_table};
/// let demo = read_table("pen.csv", b"time (s),x,y\n0,1,2\n0.5,3,4\n", &TableOptions::default())?;
/// assert_eq!(demo.name(), "pen");
/// assert_eq!(demo.dims(), ["x", "y"]);
/// assert_eq!(demo.times_secs(), [0.0, 0.5]);
/// assert_eq!(demo.positions()[(1, 1)], 4.0);
/// # Ok::<(), vap_io::IoError>(())
/// ```
pub fn read_table(source_name: &str, bytes: &[u8], opts: &TableOptions) -> Result<Demonstration> {
    read_table_labelled(source_name, bytes, opts).map(|(demo, _)| demo)
}

/// [`read_table`], and the text of the label column if the table has one.
///
/// ```
/// use vap_io::table::{TableOptions, read_table_labelled};
/// let text = b"t,x,skill\n0,1,expert\n0.5,3,expert\n";
/// let (demo, label) = read_table_labelled("trial.csv", text, &TableOptions::default())?;
/// assert_eq!((demo.dims(), label.as_deref()), (&["x".to_string()][..], Some("expert")));
/// # Ok::<(), vap_io::IoError>(())
/// ```
pub fn read_table_labelled(
    source_name: &str,
    bytes: &[u8],
    opts: &TableOptions,
) -> Result<(Demonstration, Option<String>)> {
    read_table_within(source_name, bytes, opts, &Limits::DEFAULT)
}

/// [`read_table_labelled`] within `limits` (each capped at its default, see [`Limits`]).
///
/// The cheap bounds come first: the input's size, then every line's length, then — once the
/// header is read — the count of data rows and of numbers (rows × dims), from one pass over
/// the bytes that allocates nothing. Only a table within all of them is parsed, into storage
/// sized from that count. It is [`TableParse`] run to its end in one go.
pub fn read_table_within(
    source_name: &str,
    bytes: &[u8],
    opts: &TableOptions,
    limits: &Limits,
) -> Result<(Demonstration, Option<String>)> {
    let mut parse = TableParse::start(source_name, bytes, opts, limits)?;
    while !parse.step(usize::MAX)? {}
    parse.finish()
}

/// A table being read a slice of rows at a time, for a host that must not block for the whole
/// parse (the browser, which has one thread): [`start`](Self::start) checks the cheap bounds
/// and reads the header, each [`step`](Self::step) parses up to a given number of rows, and
/// [`finish`](Self::finish) makes the demonstration. Run to its end it gives exactly what
/// [`read_table_within`] gives — that function is this one — whatever the slices.
///
/// The parse owns (or borrows) the bytes and remembers the reader's position between steps;
/// an error ends it (further steps repeat nothing and are not meant to be taken).
///
/// ```
/// use vap_io::{limits::Limits, table::{TableOptions, TableParse}};
/// let text = b"t,x\n0,1\n1,2\n2,4\n".to_vec();
/// let mut parse = TableParse::start("walk.csv", text, &TableOptions::default(), &Limits::DEFAULT)?;
/// assert!(!parse.step(2)?); // two rows read, one to go
/// assert!(parse.step(2)?);
/// assert_eq!(parse.progress(), 1.0);
/// let (demo, _) = parse.finish()?;
/// assert_eq!(demo.sample_count(), 3);
/// # Ok::<(), vap_io::IoError>(())
/// ```
pub struct TableParse<B> {
    source_name: String,
    bytes: B,
    /// The text's byte range in `bytes` (without a byte-order mark); checked to be UTF-8.
    text: std::ops::Range<usize>,
    delimiter: u8,
    /// Where the next record starts.
    position: csv::Position,
    lines: LinePlace,
    layout: Layout,
    header_at: usize,
    counted_rows: usize,
    limits: Limits,
    sample_rate_hz: Option<f64>,
    times: Vec<f64>,
    data: Vec<f64>,
    previous: Option<f64>,
    label: Option<String>,
    done: bool,
}

impl<B: AsRef<[u8]>> TableParse<B> {
    /// Checks the cheap bounds (size, line lengths, then rows and numbers counted after the
    /// header) and reads the header; no data row is parsed yet.
    pub fn start(
        source_name: &str,
        bytes: B,
        opts: &TableOptions,
        limits: &Limits,
    ) -> Result<Self> {
        let limits = limits.capped();
        let all = bytes.as_ref();
        let text = decode_lines(source_name, all, limits.input_bytes)?;
        // `text` is a slice of `all`: its offset is where the byte-order mark (if any) ends.
        let start = (text.as_ptr() as usize).saturating_sub(all.as_ptr() as usize);
        let range = start..start + text.len();
        let header_line = text.lines().find(|l| !l.trim().is_empty()).unwrap_or("");
        let delimiter = sniff_delimiter(header_line);
        let mut reader = table_reader(delimiter, text.as_bytes());
        let mut record = csv::StringRecord::new();
        let mut lines = LineTracker::new(text.as_bytes());

        // The header: the first non-blank record.
        let header_at = loop {
            if !read_record(source_name, &mut reader, &mut record, &mut lines)? {
                return Err(IoError::Empty {
                    source_name: display_name(source_name),
                });
            }
            if !is_blank(&record) {
                break lines.record_line(&record);
            }
        };
        let layout = Layout::from_header(source_name, &record, header_at, opts)?;
        let d = layout.dims.len();

        // Rows and numbers from a scan of the rest of the text, before any of it is parsed. The
        // scan counts the records that have any non-blank byte, so it never counts more rows
        // than the parse finds (a record of tabs between tab delimiters is one it may count
        // less).
        let position = reader.position().clone();
        let body_start = usize::try_from(position.byte()).unwrap_or(usize::MAX);
        let rows = count_records(text.as_bytes().get(body_start..).unwrap_or_default());
        if rows > limits.rows {
            return Err(too_large(source_name, "data rows", limits.rows, Some(rows)));
        }
        let values = rows.saturating_mul(d);
        if values > limits.values {
            return Err(too_large(
                source_name,
                "numbers (rows × dims)",
                limits.values,
                Some(values),
            ));
        }
        let lines = lines.place();
        let times = Vec::with_capacity(if layout.time.is_some() { rows } else { 0 });
        Ok(Self {
            source_name: source_name.to_owned(),
            bytes,
            text: range,
            delimiter,
            position,
            lines,
            layout,
            header_at,
            counted_rows: rows,
            limits,
            sample_rate_hz: opts.sample_rate_hz,
            times,
            data: Vec::with_capacity(values),
            previous: None,
            label: None,
            done: false,
        })
    }

    /// Parses up to `max_rows` more data rows; true once every row is read.
    pub fn step(&mut self, max_rows: usize) -> Result<bool> {
        if self.done {
            return Ok(true);
        }
        let source_name = self.source_name.as_str();
        let text = self
            .bytes
            .as_ref()
            .get(self.text.clone())
            .unwrap_or_default();
        let mut reader = table_reader(self.delimiter, std::io::Cursor::new(text));
        reader
            .seek(self.position.clone())
            .map_err(|e| IoError::MalformedTable {
                source_name: display_name(source_name),
                line: self.lines.line,
                message: e.to_string(),
            })?;
        let mut lines = LineTracker::at(text, self.lines);
        let mut record = csv::StringRecord::new();
        let layout = &self.layout;
        let d = layout.dims.len();
        let mut read = 0usize;
        while read < max_rows {
            if !read_record(source_name, &mut reader, &mut record, &mut lines)? {
                self.done = true;
                break;
            }
            if is_blank(&record) {
                continue;
            }
            read += 1;
            let line = lines.record_line(&record);
            if record.len() != layout.columns {
                return Err(IoError::WrongFieldCount {
                    source_name: display_name(source_name),
                    line,
                    expected: layout.columns,
                    got: record.len(),
                });
            }
            // The scan in `start` bounds these already; they stay as the parse's own guarantee.
            if self.data.len() / d >= self.limits.rows {
                return Err(too_large(source_name, "data rows", self.limits.rows, None));
            }
            if self.data.len() + d > self.limits.values {
                return Err(too_large(
                    source_name,
                    "numbers (rows × dims)",
                    self.limits.values,
                    None,
                ));
            }
            for (index, field) in record.iter().enumerate() {
                let column = index + 1;
                if layout.label == Some(index) {
                    let first = self.label.get_or_insert_with(|| field.to_owned());
                    if field.is_empty() || field != first.as_str() {
                        return Err(IoError::LabelChanges {
                            source_name: display_name(source_name),
                            line,
                            column,
                            first: snippet(first),
                            value: snippet(field),
                        });
                    }
                    continue;
                }
                let value = parse_f64(field)
                    .map_err(|problem| number_error(source_name, line, column, field, problem))?;
                match layout.time {
                    Some((time_index, scale)) if time_index == index => {
                        let t = value * scale;
                        if let Some(previous) = self.previous.filter(|&p| t <= p) {
                            return Err(IoError::TimeNotIncreasing {
                                source_name: display_name(source_name),
                                line,
                                column,
                                previous,
                                value: t,
                            });
                        }
                        self.previous = Some(t);
                        self.times.push(t);
                    }
                    _ => self.data.push(value),
                }
            }
        }
        self.position = reader.position().clone();
        self.lines = lines.place();
        Ok(self.done)
    }

    /// The data rows counted by [`start`](Self::start): the parse finds at least these.
    pub fn counted_rows(&self) -> usize {
        self.counted_rows
    }

    /// The dims' names, from the header.
    pub fn dims(&self) -> &[String] {
        &self.layout.dims
    }

    /// The share of the text read so far, 0 to 1.
    pub fn progress(&self) -> f64 {
        if self.done || self.text.is_empty() {
            return 1.0;
        }
        let read = usize::try_from(self.position.byte()).unwrap_or(usize::MAX);
        (read as f64 / self.text.len() as f64).clamp(0.0, 1.0)
    }

    /// The bytes the table is read from.
    pub fn bytes(&self) -> &B {
        &self.bytes
    }

    /// The demonstration and the label column's text, once [`step`](Self::step) has said every
    /// row is read (before that, the rows read so far).
    pub fn finish(self) -> Result<(Demonstration, Option<String>)> {
        let name = || display_name(&self.source_name);
        let d = self.layout.dims.len();
        let rows = self.data.len() / d;
        match rows {
            0 => {
                return Err(IoError::NoDataRows {
                    source_name: name(),
                    line: self.header_at,
                });
            }
            1 => {
                return Err(IoError::TooFewRows {
                    source_name: name(),
                    got: 1,
                });
            }
            _ => {}
        }
        // Sample-major data is exactly the column-major storage of the d × m matrix.
        let positions = DMatrix::from_vec(d, rows, self.data);
        let demo_name = crate::file_stem(&self.source_name);
        let dims = self.layout.dims;
        let demo = match (self.layout.time, self.sample_rate_hz) {
            (Some(_), _) => Demonstration::new(demo_name, dims, self.times, positions),
            (None, Some(rate)) => Demonstration::uniform(demo_name, dims, rate, positions),
            // Layout::from_header refuses a table with neither.
            (None, None) => {
                return Err(IoError::NoTimeColumn {
                    source_name: name(),
                    found: String::new(),
                });
            }
        };
        demo.map(|demo| (demo, self.label))
            .map_err(|source| IoError::Core {
                source_name: name(),
                source,
            })
    }
}

impl<B> std::fmt::Debug for TableParse<B> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TableParse")
            .field("source_name", &self.source_name)
            .field("text_bytes", &self.text.len())
            .field("read", &self.position.byte())
            .field("rows", &self.data.len().checked_div(self.layout.dims.len()))
            .field("done", &self.done)
            .finish_non_exhaustive()
    }
}

/// The reader every table is parsed with: no header row (the header is found by hand), rows of
/// any length (the count is checked with the line's number), fields trimmed.
fn table_reader<R: std::io::Read>(delimiter: u8, input: R) -> csv::Reader<R> {
    csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .delimiter(delimiter)
        .trim(csv::Trim::All)
        .from_reader(input)
}

/// Writes a demonstration as CSV: a header `t,<dims…>` and one row per sample, every number in
/// Rust's shortest round-trip form (`{:?}`), so [`read_table`] reads it back bit for bit.
///
/// Dim names are quoted where they hold a comma, a quote or a line break. Names with leading
/// or trailing spaces lose them on reading (fields are trimmed), and a dim itself named like a
/// time column makes the file ambiguous to read back.
pub fn write_table(demo: &Demonstration) -> String {
    use std::fmt::Write as _;
    let mut out = String::from("t");
    for dim in demo.dims() {
        out.push(',');
        if dim.contains([',', '"', '\n', '\r']) {
            out.push('"');
            out.push_str(&dim.replace('"', "\"\""));
            out.push('"');
        } else {
            out.push_str(dim);
        }
    }
    out.push('\n');
    for (t, column) in demo.times_secs().iter().zip(demo.positions().column_iter()) {
        // Writing to a String cannot fail.
        let _ = write!(out, "{t:?}");
        for v in column.iter() {
            let _ = write!(out, ",{v:?}");
        }
        out.push('\n');
    }
    out
}

/// What the header says: which column is time (and its scale to seconds), which the label,
/// the dims' names.
struct Layout {
    columns: usize,
    time: Option<(usize, f64)>,
    label: Option<usize>,
    dims: Vec<String>,
}

/// Whether a column's name makes it the label column.
pub fn is_label_column(column_name: &str) -> bool {
    ["label", "class", "skill", "group", "category"]
        .iter()
        .any(|n| column_name.eq_ignore_ascii_case(n))
}

impl Layout {
    fn from_header(
        source_name: &str,
        header: &csv::StringRecord,
        line: usize,
        opts: &TableOptions,
    ) -> Result<Self> {
        let name = || display_name(source_name);
        let columns = header.len();
        if columns > MAX_COLUMNS {
            return Err(too_large(
                source_name,
                "columns",
                MAX_COLUMNS,
                Some(columns),
            ));
        }
        // Any number counts here, `nan` and `1e999` too: a header of them is data all the same.
        let is_number = |f: &str| f.parse::<f64>().is_ok();
        if let [only] = header.iter().collect::<Vec<_>>().as_slice() {
            let fields: Vec<&str> = only.split_ascii_whitespace().collect();
            if fields.len() >= 2 && fields.iter().all(|f| is_number(f)) {
                return Err(IoError::NumbersWithoutHeader {
                    source_name: name(),
                    line,
                    got: fields.len(),
                });
            }
        }
        if header.iter().all(is_number) {
            return Err(IoError::MissingHeader {
                source_name: name(),
                line,
                value: snippet(header_line_text(header).as_str()),
            });
        }
        let mut time: Option<(usize, f64)> = None;
        let mut label: Option<usize> = None;
        let mut dims = Vec::with_capacity(columns);
        for (index, field) in header.iter().enumerate() {
            let column = index + 1;
            if field.is_empty() {
                return Err(IoError::EmptyColumnName {
                    source_name: name(),
                    line,
                    column,
                });
            }
            if header.iter().take(index).any(|f| f == field) {
                return Err(IoError::DuplicateColumn {
                    source_name: name(),
                    line,
                    column,
                    name: snippet(field),
                });
            }
            match (time_scale(field), time) {
                (Some(_), Some((first, _))) => {
                    return Err(IoError::AmbiguousTimeColumn {
                        source_name: name(),
                        line,
                        first: snippet(header.get(first).unwrap_or("")),
                        first_column: first + 1,
                        second: snippet(field),
                        second_column: column,
                    });
                }
                (Some(scale), None) => time = Some((index, scale)),
                (None, _) if is_label_column(field) => {
                    if let Some(first) = label {
                        return Err(IoError::AmbiguousLabelColumn {
                            source_name: name(),
                            line,
                            first: snippet(header.get(first).unwrap_or("")),
                            first_column: first + 1,
                            second: snippet(field),
                            second_column: column,
                        });
                    }
                    label = Some(index);
                }
                (None, _) => dims.push(field.to_owned()),
            }
        }
        if time.is_none() {
            match opts.sample_rate_hz {
                None => {
                    let found = header
                        .iter()
                        .map(|f| format!("{:?}", snippet(f)))
                        .collect::<Vec<_>>()
                        .join(", ");
                    return Err(IoError::NoTimeColumn {
                        source_name: name(),
                        found,
                    });
                }
                Some(rate) if !(rate.is_finite() && rate > 0.0) => {
                    return Err(IoError::InvalidSampleRate {
                        source_name: name(),
                        value: rate,
                    });
                }
                Some(_) => {}
            }
        }
        if dims.is_empty() {
            return Err(IoError::NoDataColumns {
                source_name: name(),
                line,
            });
        }
        Ok(Self {
            columns,
            time,
            label,
            dims,
        })
    }
}

/// The header record joined back with commas, for a message.
fn header_line_text(header: &csv::StringRecord) -> String {
    header.iter().collect::<Vec<_>>().join(",")
}

/// For a time column's name, the factor from its unit to seconds; `None` for any other name.
///
/// `t`, `time`, `timestamp` (any case), bare or with a unit of seconds (`s`, `sec`, `secs`,
/// `second`, `seconds`) or milliseconds (`ms`, `msec`) as `name_unit`, `name (unit)` or
/// `name [unit]`.
pub fn time_scale(column_name: &str) -> Option<f64> {
    let lower = column_name.trim().to_ascii_lowercase();
    let (base, unit) = split_unit(&lower);
    if !matches!(base, "t" | "time" | "timestamp") {
        return None;
    }
    match unit {
        None | Some("s" | "sec" | "secs" | "second" | "seconds") => Some(1.0),
        Some("ms" | "msec" | "msecs" | "millisecond" | "milliseconds") => Some(1e-3),
        Some(_) => None,
    }
}

/// `"time (s)"` → `("time", Some("s"))`, `"t_ms"` → `("t", Some("ms"))`, `"x"` → `("x", None)`.
fn split_unit(name: &str) -> (&str, Option<&str>) {
    for (open, close) in [('(', ')'), ('[', ']')] {
        if let Some(inner) = name.strip_suffix(close)
            && let Some((base, unit)) = inner.rsplit_once(open)
        {
            return (base.trim(), Some(unit.trim()));
        }
    }
    match name.rsplit_once('_') {
        Some((base, unit)) => (base, Some(unit)),
        None => (name, None),
    }
}

/// The most frequent of tab, comma and semicolon outside double quotes (ties: tab, comma,
/// semicolon); comma when there is none.
fn sniff_delimiter(header_line: &str) -> u8 {
    let mut counts = [0usize; 3];
    let mut quoted = false;
    for b in header_line.bytes() {
        match b {
            b'"' => quoted = !quoted,
            b'\t' if !quoted => counts[0] += 1,
            b',' if !quoted => counts[1] += 1,
            b';' if !quoted => counts[2] += 1,
            _ => {}
        }
    }
    let mut best = (b',', 0);
    for (delimiter, count) in [b'\t', b',', b';'].into_iter().zip(counts) {
        if count > best.1 {
            best = (delimiter, count);
        }
    }
    best.0
}

/// The records of CSV text that hold any byte other than spaces, tabs and line ends: line ends
/// inside double quotes do not end a record. One pass, nothing allocated.
fn count_records(text: &[u8]) -> usize {
    let mut records = 0usize;
    let mut quoted = false;
    let mut filled = false;
    for &b in text {
        match b {
            b'"' => {
                quoted = !quoted;
                filled = true;
            }
            b'\n' if !quoted => {
                records += usize::from(filled);
                filled = false;
            }
            b' ' | b'\t' | b'\r' | b'\n' => {}
            _ => filled = true,
        }
    }
    records + usize::from(filled)
}

/// A record that is an empty or whitespace-only line.
fn is_blank(record: &csv::StringRecord) -> bool {
    record.is_empty() || (record.len() == 1 && record.get(0).is_some_and(str::is_empty))
}

/// Line numbers from byte offsets.
///
/// `csv::Position::line` is not usable for messages: in csv 1.4 it lags behind after blank
/// lines and counts a CRLF record end late. Its byte offset is right, but points to where the
/// reader started, before the line ends it skipped; so this skips them too and counts the
/// newlines since the previous record (records come in order, so the whole file is scanned
/// once).
struct LineTracker<'a> {
    text: &'a [u8],
    pos: usize,
    line: usize,
}

/// Where a [`LineTracker`] is: the byte it has counted up to and that byte's line.
#[derive(Debug, Clone, Copy)]
struct LinePlace {
    pos: usize,
    line: usize,
}

impl<'a> LineTracker<'a> {
    fn new(text: &'a [u8]) -> Self {
        Self::at(text, LinePlace { pos: 0, line: 1 })
    }

    /// A tracker that goes on from `place` (of the same text).
    fn at(text: &'a [u8], place: LinePlace) -> Self {
        Self {
            text,
            pos: place.pos,
            line: place.line,
        }
    }

    fn place(&self) -> LinePlace {
        LinePlace {
            pos: self.pos,
            line: self.line,
        }
    }

    /// The 1-based line of the first byte at or after `byte` that is not a line end.
    fn line_at(&mut self, byte: usize) -> usize {
        let rest = self.text.get(byte..).unwrap_or_default();
        let start = byte
            + rest
                .iter()
                .take_while(|&&b| b == b'\n' || b == b'\r')
                .count();
        if start >= self.pos {
            let between = self.text.get(self.pos..start).unwrap_or_default();
            self.line += between.iter().filter(|&&b| b == b'\n').count();
            self.pos = start;
        }
        self.line
    }

    /// The 1-based line a record starts on.
    fn record_line(&mut self, record: &csv::StringRecord) -> usize {
        let byte = record
            .position()
            .map_or(0, |p| usize::try_from(p.byte()).unwrap_or(usize::MAX));
        self.line_at(byte)
    }
}

/// The next record into `record`; false at the end.
fn read_record<R: std::io::Read>(
    source_name: &str,
    reader: &mut csv::Reader<R>,
    record: &mut csv::StringRecord,
    lines: &mut LineTracker<'_>,
) -> Result<bool> {
    reader.read_record(record).map_err(|e| {
        let line = e.position().map_or(0, |p| {
            lines.line_at(usize::try_from(p.byte()).unwrap_or(usize::MAX))
        });
        IoError::MalformedTable {
            source_name: display_name(source_name),
            line,
            message: e.to_string(),
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn read(text: &str) -> Result<Demonstration> {
        read_table("data.csv", text.as_bytes(), &TableOptions::default())
    }

    fn read_err(text: &str) -> IoError {
        match read(text) {
            Ok(demo) => panic!("expected an error for {text:?}, got {demo:?}"),
            Err(e) => e,
        }
    }

    fn name() -> String {
        "data.csv".to_owned()
    }

    fn labelled(text: &str) -> Result<(Demonstration, Option<String>)> {
        read_table_labelled("data.csv", text.as_bytes(), &TableOptions::default())
    }

    #[test]
    fn a_label_column_labels_the_demonstration_and_is_not_a_dim() {
        let (demo, label) = labelled("t,x,Skill,y\n0,1,novice,2\n1,3,novice,4\n").unwrap();
        assert_eq!(label.as_deref(), Some("novice"));
        assert_eq!(demo.dims(), ["x", "y"]);
        assert_eq!(demo.positions()[(1, 1)], 4.0);
        // Quoted text with the delimiter in it, numbers as labels, any of the names.
        let (_, label) = labelled("time;group;x\n0;\"a; b\";1\n1;\"a; b\";2\n").unwrap();
        assert_eq!(label.as_deref(), Some("a; b"));
        let (_, label) = labelled("t,CLASS,x\n0,3,1\n1,3,2\n").unwrap();
        assert_eq!(label.as_deref(), Some("3"));
        // No label column: none, and read_table reads the same demonstration.
        let (demo, label) = labelled("t,x\n0,1\n1,2\n").unwrap();
        assert_eq!((label, demo), (None, read("t,x\n0,1\n1,2\n").unwrap()));
    }

    #[test]
    fn a_label_that_changes_or_is_empty_is_refused_with_its_place() {
        let err = labelled("t,x,label\n0,1,expert\n1,2,expert\n2,3,novice\n").unwrap_err();
        assert_eq!(
            err,
            IoError::LabelChanges {
                source_name: name(),
                line: 4,
                column: 3,
                first: "expert".into(),
                value: "novice".into(),
            }
        );
        assert_eq!((err.line(), err.column()), (Some(4), Some(3)));
        assert!(
            err.to_string()
                .starts_with("data.csv: line 4, column 3: the label")
        );
        let err = labelled("t,label,x\n0,,1\n1,,2\n").unwrap_err();
        assert!(
            matches!(
                err,
                IoError::LabelChanges {
                    line: 2,
                    column: 2,
                    ..
                }
            ),
            "{err}"
        );
        let err = labelled("t,label,x,skill\n0,a,1,a\n").unwrap_err();
        assert!(
            matches!(
                err,
                IoError::AmbiguousLabelColumn {
                    first_column: 2,
                    second_column: 4,
                    ..
                }
            ),
            "{err}"
        );
        // A table of a label and time only has no dims.
        let err = labelled("t,label\n0,a\n1,a\n").unwrap_err();
        assert!(matches!(err, IoError::NoDataColumns { .. }), "{err}");
    }

    #[test]
    fn reads_comma_table() {
        let demo = read("t,x,y\n0,1,2\n0.5,3,4\n1,5,6\n").unwrap();
        assert_eq!(demo.name(), "data");
        assert_eq!(demo.dims(), ["x", "y"]);
        assert_eq!(demo.times_secs(), [0.0, 0.5, 1.0]);
        assert_eq!(demo.positions().shape(), (2, 3));
        assert_eq!(demo.positions().column(2).as_slice(), [5.0, 6.0]);
    }

    #[test]
    fn sniffs_tab_and_semicolon_and_handles_bom_crlf_quotes_blank_lines() {
        let tsv = "\u{feff}Time\tpos x\tpos y\r\n0\t1\t2\r\n1\t3\t4\r\n\r\n\r\n";
        let demo = read(tsv).unwrap();
        assert_eq!(demo.dims(), ["pos x", "pos y"]);
        assert_eq!(demo.positions().column(1).as_slice(), [3.0, 4.0]);

        let semi = "\"timestamp\";\"x; mm\";\"y, mm\"\n0;1;2\n1;3;4\n  \n";
        let demo = read(semi).unwrap();
        assert_eq!(demo.dims(), ["x; mm", "y, mm"]);

        let spaced = " t , x \n 0 , 1 \n 1 , 2 \n";
        assert_eq!(read(spaced).unwrap().dims(), ["x"]);
    }

    #[test]
    fn time_column_names_and_units() {
        for (col, scale) in [
            ("t", Some(1.0)),
            ("T", Some(1.0)),
            ("time", Some(1.0)),
            ("TimeStamp", Some(1.0)),
            ("time_s", Some(1.0)),
            ("t_s", Some(1.0)),
            ("time (s)", Some(1.0)),
            ("Time [sec]", Some(1.0)),
            ("t_ms", Some(1e-3)),
            ("time (ms)", Some(1e-3)),
            ("x", None),
            ("time_x", None),
            ("times", None),
            ("tt", None),
            ("time (min)", None),
        ] {
            assert_eq!(time_scale(col), scale, "{col:?}");
        }
        let demo = read("t_ms,x\n0,1\n500,2\n").unwrap();
        assert_eq!(demo.times_secs(), [0.0, 0.5]);
    }

    #[test]
    fn sample_rate_without_time_column() {
        let opts = TableOptions {
            sample_rate_hz: Some(4.0),
        };
        let demo = read_table("a/b/walk.tsv", b"x\ty\n1\t2\n3\t4\n5\t6\n", &opts).unwrap();
        assert_eq!(demo.name(), "walk");
        assert_eq!(demo.times_secs(), [0.0, 0.25, 0.5]);
        // With a time column the rate is ignored.
        let demo = read_table("d.csv", b"t,x\n0,1\n3,2\n", &opts).unwrap();
        assert_eq!(demo.times_secs(), [0.0, 3.0]);
        for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            let opts = TableOptions {
                sample_rate_hz: Some(bad),
            };
            let err = read_table("d.csv", b"x\n1\n2\n", &opts).unwrap_err();
            assert!(
                matches!(err, IoError::InvalidSampleRate { .. }),
                "{bad}: {err}"
            );
        }
    }

    #[test]
    fn no_time_column() {
        let err = read_err("x,y\n1,2\n3,4\n");
        assert_eq!(
            err,
            IoError::NoTimeColumn {
                source_name: name(),
                found: "\"x\", \"y\"".to_owned()
            }
        );
        assert_eq!(
            err.to_string(),
            "data.csv: line 1: no time column (name one t, time or timestamp, or give a sample rate); columns found: \"x\", \"y\""
        );
    }

    #[test]
    fn number_errors_name_line_and_column() {
        let err = read_err("t,x,y\n0,1,2\n1,abc,3\n");
        assert_eq!(
            err,
            IoError::NotANumber {
                source_name: name(),
                line: 3,
                column: 2,
                value: "abc".to_owned()
            }
        );
        assert_eq!(
            err.to_string(),
            "data.csv: line 3, column 2: not a number: \"abc\""
        );
        assert_eq!(
            read_err("t,x\n\n0,1\n1,\n"),
            IoError::MissingValue {
                source_name: name(),
                line: 4,
                column: 2
            }
        );
        assert_eq!(
            read_err("t,x\n0,1\n1,NaN\n"),
            IoError::NonFinite {
                source_name: name(),
                line: 3,
                column: 2,
                value: "NaN".to_owned()
            }
        );
        assert_eq!(
            read_err("t,x\n0,1\n1,-inf\n"),
            IoError::NonFinite {
                source_name: name(),
                line: 3,
                column: 2,
                value: "-inf".to_owned()
            }
        );
        assert_eq!(
            read_err("t,x\n0,1e999\n1,2\n"),
            IoError::OutOfRange {
                source_name: name(),
                line: 2,
                column: 2,
                value: "1e999".to_owned()
            }
        );
    }

    #[test]
    fn wrong_field_count() {
        let err = read_err("t,x,y\r\n0,1,2\r\n1,2\r\n");
        assert_eq!(
            err,
            IoError::WrongFieldCount {
                source_name: name(),
                line: 3,
                expected: 3,
                got: 2
            }
        );
        assert_eq!(
            err.to_string(),
            "data.csv: line 3: expected 3 fields, got 2"
        );
    }

    #[test]
    fn line_numbers_survive_blank_lines_crlf_and_quoted_newlines() {
        let err = read_err("\r\n\"t\",\"x\r\nmm\"\r\n\r\n0,1\r\n\r\n\r\n1,2\r\n2,x\r\n");
        assert_eq!(
            err,
            IoError::NotANumber {
                source_name: name(),
                line: 9,
                column: 2,
                value: "x".to_owned()
            }
        );
    }

    #[test]
    fn time_not_increasing() {
        let err = read_err("x,time\n1,0\n2,0.5\n3,0.5\n");
        assert_eq!(
            err,
            IoError::TimeNotIncreasing {
                source_name: name(),
                line: 4,
                column: 2,
                previous: 0.5,
                value: 0.5
            }
        );
        assert_eq!(
            err.to_string(),
            "data.csv: line 4, column 2: time must strictly increase: 0.5 after 0.5"
        );
    }

    #[test]
    fn header_errors() {
        assert_eq!(
            read_err("t,x,x\n0,1,2\n1,2,3\n"),
            IoError::DuplicateColumn {
                source_name: name(),
                line: 1,
                column: 3,
                name: "x".to_owned()
            }
        );
        assert_eq!(
            read_err("\n\nt,,y\n0,1,2\n"),
            IoError::EmptyColumnName {
                source_name: name(),
                line: 3,
                column: 2
            }
        );
        assert_eq!(
            read_err("t,time\n0,1\n"),
            IoError::AmbiguousTimeColumn {
                source_name: name(),
                line: 1,
                first: "t".to_owned(),
                first_column: 1,
                second: "time".to_owned(),
                second_column: 2
            }
        );
        assert_eq!(
            read_err("time\n0\n1\n"),
            IoError::NoDataColumns {
                source_name: name(),
                line: 1
            }
        );
        assert_eq!(
            read_err("0,1,2\n1,2,3\n"),
            IoError::MissingHeader {
                source_name: name(),
                line: 1,
                value: "0,1,2".to_owned()
            }
        );
    }

    #[test]
    fn header_only_and_too_few_rows_and_empty() {
        assert_eq!(
            read_err("t,x\n\n\n"),
            IoError::NoDataRows {
                source_name: name(),
                line: 1
            }
        );
        assert_eq!(
            read_err("t,x\n0,1\n"),
            IoError::TooFewRows {
                source_name: name(),
                got: 1
            }
        );
        assert_eq!(
            read_err(" \n\n"),
            IoError::Empty {
                source_name: name()
            }
        );
        assert!(matches!(
            read_table("data.csv", b"t,x\n0,\xff\n", &TableOptions::default()),
            Err(IoError::InvalidUtf8 {
                line: 2,
                column: 3,
                byte: 0xff,
                ..
            })
        ));
    }

    #[test]
    fn utf16_binary_and_long_lines_refused() {
        let utf16: Vec<u8> = "\u{feff}t,x\n0,1\n1,2\n"
            .encode_utf16()
            .flat_map(u16::to_le_bytes)
            .collect();
        let err = read_table("w.csv", &utf16, &TableOptions::default()).unwrap_err();
        assert_eq!(
            err,
            IoError::Utf16 {
                source_name: "w.csv".to_owned()
            }
        );
        assert_eq!(err.to_string(), "w.csv: file is UTF-16; save it as UTF-8");
        let err =
            read_table("b.csv", b"t,x\n0,1\n\0\x01\x02", &TableOptions::default()).unwrap_err();
        assert_eq!(
            err,
            IoError::NotText {
                source_name: "b.csv".to_owned(),
                line: 3,
                offset: 8
            }
        );
        let long = format!("t,x\n0,{}\n", "1".repeat(crate::limits::MAX_LINE_BYTES));
        assert_eq!(
            read_err(&long),
            IoError::TooLarge {
                source_name: name(),
                what: "line length in bytes",
                limit: crate::limits::MAX_LINE_BYTES as u64,
                got: Some(crate::limits::MAX_LINE_BYTES as u64 + 2)
            }
        );
    }

    fn within(text: &str, limits: &Limits) -> Result<(Demonstration, Option<String>)> {
        read_table_within(
            "data.csv",
            text.as_bytes(),
            &TableOptions::default(),
            limits,
        )
    }

    #[test]
    fn rows_and_numbers_are_counted_before_any_row_is_parsed() {
        let limits = Limits {
            rows: 3,
            values: 4,
            ..Limits::DEFAULT
        };
        // Four rows, the second not a number: the count refuses the table before the parse
        // would reach that row.
        let err = within("t,x\n0,1\n1,oops\n2,3\n3,4\n", &limits).unwrap_err();
        assert_eq!(
            err,
            IoError::TooLarge {
                source_name: name(),
                what: "data rows",
                limit: 3,
                got: Some(4),
            }
        );
        assert_eq!(
            err.to_string(),
            "data.csv: too large: data rows over the limit of 3: 4"
        );
        // Three rows of two dims: six numbers, over four.
        let err = within("t,x,y\n0,1,2\n1,2,3\n2,3,4\n", &limits).unwrap_err();
        assert_eq!(
            err,
            IoError::TooLarge {
                source_name: name(),
                what: "numbers (rows × dims)",
                limit: 4,
                got: Some(6),
            }
        );
    }

    #[test]
    fn the_row_count_is_exact_at_the_limit() {
        // Blank lines, CRLF, whitespace-only lines and a quoted line break in the header are
        // not rows: three data rows pass a limit of three.
        let limits = Limits {
            rows: 3,
            ..Limits::DEFAULT
        };
        let text = "\r\n\"t\",\"x\r\nmm\"\r\n\r\n0,1\r\n  \r\n1,2\r\n\t\r\n2,3\r\n\r\n";
        let (demo, _) = within(text, &limits).unwrap();
        assert_eq!(demo.sample_count(), 3);
        // A label with a quoted line break is one row.
        let (demo, label) = within("t,x,label\n0,1,\"a\nb\"\n1,2,\"a\nb\"\n", &limits).unwrap();
        assert_eq!((demo.sample_count(), label.as_deref()), (2, Some("a\nb")));
        assert_eq!(count_records(b""), 0);
        assert_eq!(count_records(b"1,2"), 1);
        assert_eq!(count_records(b"1,2\n\n \n3,4\n"), 2);
        assert_eq!(count_records(b"\"a\n\n\nb\"\n"), 1);
    }

    #[test]
    fn limits_above_the_defaults_are_not_lifted() {
        let raised = Limits {
            input_bytes: usize::MAX,
            rows: usize::MAX,
            ..Limits::DEFAULT
        };
        assert_eq!(raised.capped(), Limits::DEFAULT);
    }

    #[test]
    fn error_accessors() {
        let err = read_err("t,x\n0,1\n1,abc\n");
        assert_eq!(err.source_name(), "data.csv");
        assert_eq!(err.line(), Some(3));
        assert_eq!(err.column(), Some(2));
        // A control character in the file name cannot break the one-line message.
        let err = read_table("a\nb.csv", b"x\n1\n2\n", &TableOptions::default()).unwrap_err();
        assert!(
            err.to_string()
                .starts_with("a\u{fffd}b.csv: line 1: no time column"),
            "{err}"
        );
    }

    #[test]
    fn too_many_columns() {
        let header: Vec<String> = (0..=MAX_COLUMNS).map(|i| format!("c{i}")).collect();
        let text = format!("t,{}\n", header.join(","));
        let err = read_err(&text);
        assert_eq!(
            err,
            IoError::TooLarge {
                source_name: name(),
                what: "columns",
                limit: MAX_COLUMNS as u64,
                got: Some(MAX_COLUMNS as u64 + 2)
            }
        );
        assert_eq!(
            err.to_string(),
            format!(
                "data.csv: too large: columns over the limit of {MAX_COLUMNS}: {}",
                MAX_COLUMNS + 2
            )
        );
    }

    #[test]
    fn write_then_read_with_quoted_dim_names() {
        let demo = Demonstration::new(
            "d",
            vec!["a, b".to_owned(), "say \"hi\"".to_owned()],
            vec![0.0, 1.0],
            DMatrix::from_vec(2, 2, vec![1.0, 2.0, 3.0, 4.0]),
        )
        .unwrap();
        let text = write_table(&demo);
        let back = read_table("d.csv", text.as_bytes(), &TableOptions::default()).unwrap();
        assert_eq!(back, demo);
    }

    fn finite_f64() -> impl Strategy<Value = f64> {
        prop_oneof![
            any::<f64>().prop_filter("finite", |v| v.is_finite()),
            Just(-0.0),
            Just(f64::MIN_POSITIVE / 8.0),
            Just(f64::MAX),
            Just(-1e308),
            Just(5e-324),
        ]
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]

        /// write_table → read_table reproduces every bit of times and positions.
        #[test]
        fn csv_round_trip_is_bit_exact(
            d in 1usize..4,
            steps in proptest::collection::vec(1e-9f64..1e3, 1..40),
            t0 in -1e6f64..1e6,
            values in proptest::collection::vec(finite_f64(), 160),
        ) {
            let m = steps.len() + 1;
            let mut times = vec![t0];
            for s in &steps {
                let next = times[times.len() - 1] + s;
                prop_assume!(next > times[times.len() - 1]);
                times.push(next);
            }
            let data: Vec<f64> = values.iter().copied().cycle().take(d * m).collect();
            let dims = (0..d).map(|k| format!("q{k}")).collect();
            let demo = Demonstration::new("r", dims, times, DMatrix::from_vec(d, m, data)).unwrap();
            let text = write_table(&demo);
            let back = read_table("r.csv", text.as_bytes(), &TableOptions::default()).unwrap();
            let bits = |x: &[f64]| x.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
            prop_assert_eq!(bits(back.times_secs()), bits(demo.times_secs()), "{}", text);
            prop_assert_eq!(
                bits(back.positions().as_slice()),
                bits(demo.positions().as_slice()),
                "{}", text
            );
        }

        /// A table parsed a few rows at a time gives what one go gives: the same
        /// demonstration, or the same error with the same line and column; its progress only
        /// grows and ends at 1.
        #[test]
        fn a_table_parsed_in_steps_is_the_table_parsed_at_once(
            bom in any::<bool>(),
            crlf in any::<bool>(),
            header in prop::sample::select(vec![
                "t,x,y", "time (ms);x;y", "x\ty\tt", "t,\"x, mm\",label", "t,x,x",
            ]),
            rows in proptest::collection::vec(prop::sample::select(vec![
                "", "  ", "0.5,1,2", "1.5,3,4", "2.5,-1e-3,.5", "3.5,\"7\",8", "4.5,nan,1",
                "0.1,1", "9,1,2,3", "5.5,1,a", "5,1,2", "6.5,\"2\n\",3",
            ]), 0..24),
            step in 1usize..5,
        ) {
            let end = if crlf { "\r\n" } else { "\n" };
            // Rows numbered so that times increase unless a row repeats or goes back.
            let mut text = String::from(if bom { "\u{feff}" } else { "" });
            text.push_str(header);
            text.push_str(end);
            for (k, row) in rows.iter().enumerate() {
                let row = if header.starts_with("x\t") {
                    row.replace(',', "\t")
                } else if header.contains(';') {
                    row.replace(',', ";")
                } else {
                    (*row).to_owned()
                };
                text.push_str(&row.replacen('5', &format!("{k}5"), 1));
                text.push_str(end);
            }
            let opts = TableOptions::default();
            let at_once = read_table_within("s.csv", text.as_bytes(), &opts, &Limits::DEFAULT);
            let stepped = (|| {
                let mut parse =
                    TableParse::start("s.csv", text.as_bytes(), &opts, &Limits::DEFAULT)?;
                let mut last = parse.progress();
                while !parse.step(step)? {
                    let now = parse.progress();
                    assert!(now >= last, "{now} after {last}");
                    last = now;
                }
                assert_eq!(parse.progress(), 1.0);
                parse.finish()
            })();
            prop_assert_eq!(stepped, at_once, "{:?}", text);
        }
    }
}
