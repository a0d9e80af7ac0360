//! What the editor opens: less than the readers accept ([`vap_io::limits`]), so that every
//! document it holds stays live (a drag re-decodes every sample, a refit runs on all of them)
//! and exports to a VAP document that it, and `vap`, reads back — never larger than
//! [`MAX_DOCUMENT_BYTES`].
//!
//! One place decides: [`check_size`] for a demonstration from anywhere (a file, a link, a
//! stroke, a restored session — [`crate::Document::apply`] calls it, through
//! [`crate::document::DemoData::check_size`], for every load), and
//! [`read_limits`] for the readers, so a file over these bounds is refused from its size and
//! its row count before it is parsed or inflated. What is refused here the command line still
//! reads: the messages say so.

use vap_io::limits::{Limits, MAX_DOCUMENT_BYTES};
use vap_io::{IoError, LoadHints, Loaded};

/// The largest order the editor offers (the core accepts more; beyond this the UI is unusable).
pub const MAX_EDITOR_ORDER: usize = 60;

/// Most samples of the editor's demonstration, whatever its dims: twice what the browser test
/// drags at interactive frame rates.
pub const MAX_EDITOR_SAMPLES: usize = 200_000;

/// Largest file the editor reads, in bytes: its own largest export.
pub const MAX_EDITOR_INPUT_BYTES: usize = MAX_DOCUMENT_BYTES;

/// Most bytes inflated from a `.mat` file the editor opens.
const MAT_INFLATED_BYTES: usize = 32 * 1024 * 1024;

/// Longest number in the export: `-1.2345678901234567e-308` (serde_json's shortest
/// round-trip form of an f64 has at most 17 digits, a sign, a point and a 4-character exponent).
const NUMBER_BYTES: usize = 24;

/// Bytes of an exported VAP document per sample of `dims` dims, at worst.
///
/// The export holds the samples twice — the trajectory decoded at the sample times and the
/// demonstration — as pretty JSON: a time at indent 6 (`6 + 24 + ",\n"`), and a row of `dims`
/// numbers at indent 8 (`8 + 24 + ",\n"` each) between brackets at indent 6 (`"[\n"`,
/// `"],\n"`: 17 bytes).
pub const fn worst_export_bytes_per_sample(dims: usize) -> usize {
    2 * ((6 + NUMBER_BYTES + 2) + 17 + dims * (8 + NUMBER_BYTES + 2))
}

/// Bytes of an exported VAP document beyond its samples, at worst: the fields and their names,
/// the points (up to [`MAX_EDITOR_ORDER`] + 1 rows) and a clone's original sink, and the
/// names, each character escaped (`\u001b`: 6 bytes).
fn worst_export_fixed_bytes(dims: usize, name_bytes: usize) -> usize {
    64 * 1024 + (MAX_EDITOR_ORDER + 2) * (17 + dims * (8 + NUMBER_BYTES + 2)) + 6 * name_bytes
}

/// Most samples of `dims` dims the editor opens: [`MAX_EDITOR_SAMPLES`], or fewer where the
/// export could pass [`MAX_DOCUMENT_BYTES`] (names of `name_bytes` bytes in all).
pub fn max_samples(dims: usize, name_bytes: usize) -> usize {
    let room = MAX_DOCUMENT_BYTES.saturating_sub(worst_export_fixed_bytes(dims, name_bytes));
    MAX_EDITOR_SAMPLES.min(room / worst_export_bytes_per_sample(dims))
}

/// Refuses a demonstration of `samples` of `dims` dims, names of `name_bytes`, that the editor
/// cannot hold live or export within [`MAX_DOCUMENT_BYTES`]; `source` names it in the message
/// (a file, "share link").
pub fn check_size(
    source: &str,
    samples: usize,
    dims: usize,
    name_bytes: usize,
) -> Result<(), String> {
    let most = max_samples(dims, name_bytes);
    if samples <= most {
        return Ok(());
    }
    Err(format!(
        "{source}: too large for the editor, which keeps every sample live and must export a \
         VAP document it opens again (at most {MAX_DOCUMENT_BYTES} bytes): at {dims} dims it \
         opens at most {most} samples; resample the data, or use the vap command line: \
         {samples} samples"
    ))
}

/// The readers' bounds for the editor: its input size, its samples, the most numbers any
/// demonstration it opens can have, and `.mat` files of at most 32 MiB once inflated (4 Mi
/// numbers; the LASA files inflate to a few hundred KiB).
pub fn read_limits() -> Limits {
    Limits {
        input_bytes: MAX_EDITOR_INPUT_BYTES,
        rows: MAX_EDITOR_SAMPLES,
        // Every number costs at least 2 × (8 + 24 + 2) bytes of export, whatever the dims.
        values: MAX_DOCUMENT_BYTES / (2 * (8 + NUMBER_BYTES + 2)),
        mat_decompressed_bytes: MAT_INFLATED_BYTES,
        mat_values: MAT_INFLATED_BYTES / 8,
        mat_arrays: 100_000,
    }
    .capped()
}

/// Refuses a file of `bytes` the editor will not read, before it is read (the browser knows a
/// picked or dropped file's size before its contents).
pub fn check_file_size(name: &str, bytes: u64) -> Result<(), String> {
    if bytes > MAX_EDITOR_INPUT_BYTES as u64 {
        return Err(format!(
            "{name}: too large for the editor, which opens files of at most \
             {MAX_EDITOR_INPUT_BYTES} bytes (its largest VAP document); resample the data, or \
             use the vap command line: {bytes} bytes"
        ));
    }
    Ok(())
}

/// What [`read_file`] gives: what was read and a table's label, or the message for the user.
pub type ReadResult = Result<(Loaded, Option<String>), String>;

/// Reads a file for the editor: its size first, then within [`read_limits`], and every
/// demonstration within [`check_size`]. A bound the editor has and the command line has not
/// says so. It is [`start_reading`] run to its end in one go.
pub fn read_file(name: &str, bytes: &[u8], hints: &LoadHints) -> ReadResult {
    let mut reading = start_reading(name, bytes, hints);
    loop {
        match reading {
            Reading::Done(result) => return result,
            Reading::Table(table) => reading = table.step(usize::MAX),
        }
    }
}

/// A file being read for the editor by [`start_reading`].
// One value per file being read, moved a few times: boxing would only add an allocation.
#[allow(clippy::large_enum_variant)]
#[derive(Debug)]
pub enum Reading<B> {
    /// Read, or refused.
    Done(ReadResult),
    /// A table whose rows are still to parse: [`TableReading::step`] goes on.
    Table(TableReading<B>),
}

/// A table within the editor's cheap bounds (size, line lengths, rows and numbers counted
/// after the header), its rows parsed a slice at a time so that the browser's one thread can
/// draw frames — with the progress and a Cancel button — between the slices.
#[derive(Debug)]
pub struct TableReading<B> {
    name: String,
    parse: vap_io::TableParse<B>,
}

impl<B: AsRef<[u8]>> TableReading<B> {
    /// Parses up to `max_rows` more rows: the reading goes on, or is done (with every check of
    /// [`read_file`] made).
    pub fn step(mut self, max_rows: usize) -> Reading<B> {
        match self.parse.step(max_rows) {
            Ok(false) => Reading::Table(self),
            Ok(true) => Reading::Done(
                self.parse
                    .finish()
                    .map(|(demo, label)| (Loaded::Demos(vec![demo]), label))
                    .map_err(editor_message)
                    .and_then(|read| checked(&self.name, read)),
            ),
            Err(e) => Reading::Done(Err(editor_message(e))),
        }
    }

    /// The share of the table read, 0 to 1.
    pub fn progress(&self) -> f64 {
        self.parse.progress()
    }

    /// The file's bytes.
    pub fn bytes(&self) -> &B {
        self.parse.bytes()
    }
}

/// Starts reading a file for the editor, as [`read_file`] does: every format but tables is read
/// (or refused) here; a table comes back with its cheap bounds checked and its header read.
pub fn start_reading<B: AsRef<[u8]>>(name: &str, bytes: B, hints: &LoadHints) -> Reading<B> {
    if let Err(e) = check_file_size(name, bytes.as_ref().len() as u64) {
        return Reading::Done(Err(e));
    }
    match vap_io::start_load(name, bytes, hints, &read_limits()) {
        vap_io::Load::Done(result) => Reading::Done(
            result
                .map_err(editor_message)
                .and_then(|r| checked(name, r)),
        ),
        vap_io::Load::Table(parse) => {
            // The parse finds at least the rows counted, and names of at least the dims'
            // lengths: a count over the bound here is a demonstration refused after the parse.
            let dims = parse.dims();
            let name_bytes = dims.iter().map(String::len).sum();
            match check_size(name, parse.counted_rows(), dims.len(), name_bytes) {
                Ok(()) => Reading::Table(TableReading {
                    name: name.to_owned(),
                    parse,
                }),
                Err(e) => Reading::Done(Err(e)),
            }
        }
    }
}

/// A reader's error as the editor says it: a bound the command line does not have says so.
fn editor_message(e: IoError) -> String {
    match e {
        IoError::TooLarge { what, limit, .. } if is_editor_bound(what, limit) => format!(
            "{e} (the editor's limit: resample the data, or use the vap command line, \
             which reads more)"
        ),
        e => e.to_string(),
    }
}

/// What was read, if every demonstration in it is within [`check_size`].
fn checked(name: &str, read: (Loaded, Option<String>)) -> ReadResult {
    if let Loaded::Demos(demos) = &read.0 {
        for demo in demos {
            let name_bytes = demo.name().len() + demo.dims().iter().map(String::len).sum::<usize>();
            check_size(name, demo.sample_count(), demo.dims().len(), name_bytes)?;
        }
    }
    Ok(read)
}

/// Whether a "too large" refusal (`what` over `limit`) comes from a bound of the editor's that
/// is lower than the readers' own (where `vap` reads the file).
fn is_editor_bound(what: &str, limit: u64) -> bool {
    let (editor, readers) = (read_limits(), Limits::DEFAULT);
    let pair = match what {
        "input size in bytes" => (editor.input_bytes, readers.input_bytes),
        "data rows" => (editor.rows, readers.rows),
        "numbers (rows × dims)" => (editor.values, readers.values),
        "decompressed .mat data in bytes" => (
            editor.mat_decompressed_bytes,
            readers.mat_decompressed_bytes,
        ),
        "numbers and characters in the .mat file" => (editor.mat_values, readers.mat_values),
        "arrays in the .mat file" => (editor.mat_arrays, readers.mat_arrays),
        _ => return false,
    };
    pair.0 < pair.1 && u64::try_from(pair.0).is_ok_and(|v| v == limit)
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use std::io::Write as _;

    use proptest::prelude::*;
    use vap_core::near::Fit;
    use vap_io::share::{SharedBasis, SharedDocument, SharedSource};

    use super::*;
    use crate::derived::Derived;
    use crate::document::{Command, DemoData, Document};

    /// `m` samples of `d` dims whose numbers are long (17 significant digits).
    fn long_numbers(m: usize, d: usize) -> DemoData {
        DemoData {
            name: "long".into(),
            dims: (0..d).map(|k| format!("q{k}")).collect(),
            t: (0..m)
                .map(|j| 1000.0 + j as f64 * 0.123_456_789_012_345_67)
                .collect(),
            positions: (0..m)
                .map(|j| {
                    (0..d)
                        .map(|k| -1_234.567_890_123_456_7 * ((j + 7 * k) as f64 * 0.01).sin())
                        .collect()
                })
                .collect(),
            orientation: None,
        }
    }

    #[test]
    fn the_worst_case_export_bound_holds() {
        for d in [1, 2, 5] {
            let m = 3000;
            let mut doc = Document::new(long_numbers(m, d));
            doc.fit = Fit::Free;
            doc.delta_auto = false;
            doc.order = 8;
            let mut derived = None;
            Derived::update(&mut derived, &doc).unwrap();
            let vd = crate::export::vap_from_document(&doc, derived.as_ref().unwrap()).unwrap();
            let json = vap_io::to_json(&vd).unwrap();
            let bound = m * worst_export_bytes_per_sample(d) + worst_export_fixed_bytes(d, 64);
            assert!(json.len() <= bound, "d = {d}: {} > {bound}", json.len());
            // The bound is not loose by much for long numbers: within a factor of 1.6.
            assert!(
                json.len() * 16 >= (m * worst_export_bytes_per_sample(d)) * 10,
                "d = {d}: {} vs {bound}",
                json.len()
            );
        }
    }

    #[test]
    fn the_longest_number_is_24_bytes() {
        let worst = serde_json::to_string(&-1.234_567_890_123_456_7e-308_f64).unwrap();
        assert_eq!(worst.len(), NUMBER_BYTES, "{worst}");
    }

    proptest! {
        #[test]
        fn no_f64_is_written_longer(bits in any::<u64>()) {
            let v = f64::from_bits(bits);
            prop_assume!(v.is_finite());
            let text = serde_json::to_string(&v).unwrap();
            prop_assert!(text.len() <= NUMBER_BYTES, "{}", text);
        }
    }

    #[test]
    fn the_sample_bound_falls_with_the_dims_so_every_export_fits() {
        assert_eq!(max_samples(2, 0), MAX_EDITOR_SAMPLES);
        for d in [1, 2, 3, 4, 8, 39, 64, 1000, 10_000] {
            let m = max_samples(d, 100);
            let worst = m * worst_export_bytes_per_sample(d) + worst_export_fixed_bytes(d, 100);
            assert!(
                worst <= MAX_DOCUMENT_BYTES,
                "d = {d}: {m} samples, {worst} bytes"
            );
            assert!(m * d <= read_limits().values, "d = {d}");
        }
        assert!(check_size("a.csv", MAX_EDITOR_SAMPLES, 2, 10).is_ok());
        let e = check_size("a.csv", MAX_EDITOR_SAMPLES + 1, 2, 10).unwrap_err();
        assert!(e.starts_with("a.csv: too large for the editor"), "{e}");
        assert!(
            e.contains("opens at most 200000 samples")
                && e.ends_with("command line: 200001 samples"),
            "{e}"
        );
    }

    #[test]
    fn a_link_the_editor_could_not_export_is_refused_when_opened() {
        // 100 000 samples of 39 dims: within the link format's bounds, but its export would be
        // over 100 MB, beyond what the editor (and vap) read back.
        let (m, d) = (100_000, 39);
        let shared = SharedDocument {
            source: SharedSource::Samples {
                name: "wide".into(),
                dims: (0..d).map(|k| format!("q{k}")).collect(),
                t: (0..m).map(|j| j as f64).collect(),
                positions: vec![vec![0.0; d]; m],
            },
            basis: SharedBasis::NBernstein,
            order: 5,
            delta: 10.0,
            delta_auto: false,
            endpoints: vap_core::Endpoints::Pinned,
            fit: Fit::Free,
            reach: 0.1,
            view_dims: [0, 1],
            points: None,
            clone: None,
            warped: false,
            period: None,
            orientation: None,
        };
        let e = crate::share::document_of(&shared).unwrap_err();
        assert!(e.starts_with("share link: too large for the editor"), "{e}");
        let name_bytes = "wide".len() + (0..d).map(|k| format!("q{k}").len()).sum::<usize>();
        let most = max_samples(d, name_bytes);
        assert!(
            e.contains(&format!("at {d} dims it opens at most {most} samples")),
            "{e}"
        );
        assert!(e.ends_with(": 100000 samples"), "{e}");
    }

    #[test]
    fn a_load_over_the_bound_leaves_the_document_as_it_was() {
        let mut doc = Document::new(long_numbers(50, 2));
        let before = doc.clone();
        let e = doc
            .apply(Command::LoadDemo(Box::new(long_numbers(
                MAX_EDITOR_SAMPLES + 1,
                1,
            ))))
            .unwrap_err();
        assert!(e.contains("too large for the editor"), "{e}");
        assert_eq!(doc, before);
        let mut big = before.clone();
        big.demo = std::sync::Arc::new(long_numbers(MAX_EDITOR_SAMPLES + 1, 1));
        let e = doc.apply(Command::LoadDocument(Box::new(big))).unwrap_err();
        assert!(e.contains("too large for the editor"), "{e}");
        assert_eq!(doc, before);
    }

    #[test]
    fn a_table_of_too_many_rows_is_refused_from_its_count_with_the_editor_s_hint() {
        // 1.6 million valid rows: vap reads them; the editor refuses them before parsing one.
        let rows = 1_600_000;
        let mut text = String::with_capacity(rows * 12);
        text.push_str("t,x\n");
        for j in 0..rows {
            use std::fmt::Write as _;
            let _ = writeln!(text, "{j},{}", j % 7);
        }
        let e = read_file("tall.csv", text.as_bytes(), &LoadHints::default()).unwrap_err();
        assert_eq!(
            e,
            "tall.csv: too large: data rows over the limit of 200000: 1600000 (the editor's \
             limit: resample the data, or use the vap command line, which reads more)"
        );
        // A file over the editor's input size is refused from its length alone.
        let e = read_file(
            "huge.csv",
            &vec![b'1'; MAX_EDITOR_INPUT_BYTES + 1],
            &LoadHints::default(),
        )
        .unwrap_err();
        assert!(e.starts_with("huge.csv: too large for the editor"), "{e}");
        assert!(
            e.ends_with(&format!(": {} bytes", MAX_EDITOR_INPUT_BYTES + 1)),
            "{e}"
        );
    }

    /// Reads `text` as the browser does: a slice of `rows` at a time, counting the slices.
    fn read_in_slices(name: &str, text: &[u8], rows: usize) -> (ReadResult, usize) {
        let mut reading = start_reading(name, text, &LoadHints::default());
        let mut slices = 0;
        loop {
            match reading {
                Reading::Done(result) => return (result, slices),
                Reading::Table(table) => {
                    slices += 1;
                    reading = table.step(rows);
                }
            }
        }
    }

    #[test]
    fn a_table_read_in_slices_is_the_file_read_at_once() {
        use std::fmt::Write as _;
        let mut good = String::from("t,x,y\n");
        for j in 0..2500 {
            let _ = writeln!(good, "{j},{},{}", j % 7, j % 3);
        }
        // A bad number near the end: found in the last slices, with its line.
        let mut bad = good.clone();
        bad.push_str("2500,1,x\n");
        // Within the readers' counts, but too many samples at 2000 dims for the export bound:
        // refused from the count, before a row is parsed.
        let header: Vec<String> = (0..2000).map(|k| format!("q{k}")).collect();
        let mut wide = format!("t,{}\n", header.join(","));
        let row = vec!["1"; 2000].join(",");
        for j in 0..(max_samples(2000, 0) + 1) {
            let _ = writeln!(wide, "{j},{row}");
        }
        for (name, text, slices) in [
            ("good.csv", &good, 26),
            ("bad.csv", &bad, 26),
            ("wide.csv", &wide, 0),
        ] {
            let at_once = read_file(name, text.as_bytes(), &LoadHints::default());
            let (stepped, taken) = read_in_slices(name, text.as_bytes(), 100);
            assert_eq!(stepped, at_once, "{name}");
            assert_eq!(taken, slices, "{name}");
        }
        assert!(read_file("good.csv", good.as_bytes(), &LoadHints::default()).is_ok());
        assert_eq!(
            read_file("bad.csv", bad.as_bytes(), &LoadHints::default()).unwrap_err(),
            "bad.csv: line 2502, column 3: not a number: \"x\""
        );
        let e = read_file("wide.csv", wide.as_bytes(), &LoadHints::default()).unwrap_err();
        assert!(e.starts_with("wide.csv: too large for the editor"), "{e}");
        // Other formats are read (or refused) at the start, in no slice.
        let (json, taken) = read_in_slices("doc.json", b"{", 100);
        assert!(json.is_err());
        assert_eq!(taken, 0);
    }

    #[test]
    fn a_mat_bomb_is_refused_from_its_declared_size() {
        // A compressed miMATRIX declaring 48 MiB of zeros: over the editor's 32 MiB, refused
        // after its 8-byte tag is inflated.
        let declared: u32 = 48 << 20;
        let mut stream = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::best());
        stream.write_all(&14u32.to_le_bytes()).unwrap();
        stream.write_all(&declared.to_le_bytes()).unwrap();
        stream.write_all(&vec![0u8; declared as usize]).unwrap();
        let z = stream.finish().unwrap();
        let mut file = b"MATLAB 5.0 MAT-file".to_vec();
        file.resize(116, b' ');
        file.extend_from_slice(&[0; 8]);
        file.extend_from_slice(&[0, 1, b'I', b'M']);
        file.extend_from_slice(&15u32.to_le_bytes());
        file.extend_from_slice(&u32::try_from(z.len()).unwrap().to_le_bytes());
        file.extend_from_slice(&z);
        let e = read_file("bomb.mat", &file, &LoadHints::default()).unwrap_err();
        assert_eq!(
            e,
            format!(
                "bomb.mat: too large: decompressed .mat data in bytes over the limit of {}: {} \
                 (the editor's limit: resample the data, or use the vap command line, which \
                 reads more)",
                MAT_INFLATED_BYTES,
                8 + (48 << 20)
            )
        );
    }

    #[test]
    fn files_within_the_bounds_read_as_before() {
        let (loaded, _) = read_file("a.csv", b"t,x\n0,1\n1,2\n", &LoadHints::default()).unwrap();
        assert!(matches!(loaded, Loaded::Demos(d) if d[0].sample_count() == 2));
    }
}
