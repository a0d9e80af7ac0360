//! `vap encode --document` and `vap decode` end to end: the document is the encoding's, the
//! decoded columns and times, derivatives against finite differences, the formats, `--output`,
//! clones, and the error contract.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::float_cmp)]

mod common;

use std::path::Path;

use serde_json::Value;

use common::{parse_csv, stderr, tmp, vap, vap_json, vap_ok, write};

/// A bundled example written as CSV.
fn example(dir: &Path, name: &str) -> String {
    let path = dir.join(format!("{name}.csv"));
    let out = vap(&["example", name, "--out", path.to_str().unwrap()]);
    assert!(out.status.success());
    path.to_str().unwrap().to_owned()
}

fn matrix(v: &Value) -> Vec<Vec<f64>> {
    serde_json::from_value(v.clone()).unwrap()
}

/// `vap encode FILE --document` into `dir/name.json`.
fn document(dir: &Path, file: &str, extra: &[&str]) -> (String, Value) {
    let mut args = vec!["encode", file, "--document"];
    args.extend_from_slice(extra);
    let text = vap_ok(&args);
    let path = write(dir, "doc.json", &text);
    (path, serde_json::from_str(&text).unwrap())
}

#[test]
fn encode_document_holds_the_encoding_and_its_samples() {
    let dir = tmp("document");
    let file = example(&dir, "sharp-turn");
    let enc = vap_json(&["encode", &file, "--order", "12", "--json"]);
    let (path, doc) = document(&dir, &file, &["--order", "12"]);
    assert_eq!(doc["format"], "vap-document");
    assert_eq!(doc["basis"]["kind"], "nbernstein");
    assert_eq!(doc["basis"]["order"], 12);
    assert_eq!(doc["basis"]["delta"], enc["delta"]);
    assert_eq!(doc["points"], enc["points"]);
    assert_eq!(doc["fit"]["kind"], "free");
    assert_eq!(doc["fit"]["reach"], enc["reach"]);
    assert_eq!(doc["editor"]["delta_auto"], true);
    assert_eq!(doc["editor"]["edited"], false);
    let samples = matrix(&doc["demonstration"]["positions"]);
    assert_eq!(samples.len(), enc["samples"].as_u64().unwrap() as usize);
    // Encoding the document again reads its samples: the same encoding.
    let again = vap_json(&["encode", &path, "--order", "12", "--json"]);
    assert_eq!(again["points"], enc["points"]);
    // --document and --json do not go together (a usage error).
    let out = vap(&["encode", &file, "--document", "--json"]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    // Several files: an array of documents.
    let both: Value = serde_json::from_str(&vap_ok(&[
        "encode",
        &file,
        &file,
        "--order",
        "5",
        "--document",
    ]))
    .unwrap();
    assert_eq!(both.as_array().map(Vec::len), Some(2));
}

#[test]
fn decode_at_the_documents_times_reproduces_its_trajectory() {
    let dir = tmp("own-times");
    let file = example(&dir, "passage");
    let (path, doc) = document(&dir, &file, &[]);
    let (header, rows) = parse_csv(&vap_ok(&["decode", &path]));
    assert_eq!(header, ["t", "x", "y"]);
    let t: Vec<f64> = serde_json::from_value(doc["trajectory"]["t"].clone()).unwrap();
    let want = matrix(&doc["trajectory"]["positions"]);
    assert_eq!(rows.len(), t.len());
    for (j, row) in rows.iter().enumerate() {
        assert_eq!(row[0], t[j], "row {j}: time");
        for c in 0..2 {
            assert!(
                (row[1 + c] - want[j][c]).abs() <= 1e-12 * (1.0 + want[j][c].abs()),
                "row {j}, dim {c}"
            );
        }
    }
}

#[test]
fn decode_at_a_rate_with_derivatives_matches_finite_differences() {
    let dir = tmp("rate");
    let file = example(&dir, "sharp-turn");
    let (path, doc) = document(&dir, &file, &["--order", "15"]);
    let duration = doc["duration_secs"].as_f64().unwrap();
    let rate = 1000.0;
    let (header, rows) = parse_csv(&vap_ok(&[
        "decode",
        &path,
        "--rate",
        "1000",
        "--derivatives",
        "2",
    ]));
    assert_eq!(header, ["t", "x", "y", "x_vel", "y_vel", "x_acc", "y_acc"]);
    assert_eq!(
        rows.len(),
        (duration * rate).round() as usize + 1,
        "both ends, every 1 ms"
    );
    assert_eq!(rows[0][0], 0.0);
    assert!((rows.last().unwrap()[0] - duration).abs() < 1e-9);
    let sink = matrix(&doc["points"]).pop().unwrap();
    assert_eq!(rows.last().unwrap()[1..3], sink[..], "ends at the sink");
    let h = 1.0 / rate;
    for j in (50..rows.len() - 50).step_by(97) {
        for c in 0..2 {
            let v = (rows[j + 1][1 + c] - rows[j - 1][1 + c]) / (2.0 * h);
            let a = (rows[j + 1][3 + c] - rows[j - 1][3 + c]) / (2.0 * h);
            let (vel, acc) = (rows[j][3 + c], rows[j][5 + c]);
            assert!(
                (v - vel).abs() <= 1e-3 * (1.0 + vel.abs()),
                "t = {}: {v} vs {vel}",
                rows[j][0]
            );
            assert!(
                (a - acc).abs() <= 1e-2 * (1.0 + acc.abs()),
                "t = {}: {a} vs {acc}",
                rows[j][0]
            );
        }
    }
}

#[test]
fn decode_reads_times_from_a_file_and_writes_json_or_a_file() {
    let dir = tmp("times");
    let file = example(&dir, "reach");
    let (path, doc) = document(&dir, &file, &["--order", "10"]);
    let times = write(&dir, "times.txt", "t\n0\n# the middle\n0.5\n\n1.25\n");
    let json = vap_json(&[
        "decode",
        &path,
        "--times",
        &times,
        "--derivatives",
        "1",
        "--format",
        "json",
    ]);
    assert_eq!(json["t"], serde_json::json!([0.0, 0.5, 1.25]));
    assert_eq!(
        json["columns"],
        serde_json::json!(["t", "x", "y", "x_vel", "y_vel"])
    );
    assert_eq!(json["dims"], doc["dims"]);
    assert_eq!(
        matrix(&json["positions"])[0],
        matrix(&doc["points"])[0],
        "starts at the source"
    );
    assert_eq!(matrix(&json["velocities"]).len(), 3);
    assert!(json.get("accelerations").is_none());
    let out = dir.join("out.csv");
    let printed = vap_ok(&[
        "decode",
        &path,
        "--times",
        &times,
        "--output",
        out.to_str().unwrap(),
    ]);
    assert!(printed.is_empty());
    let (header, rows) = parse_csv(&std::fs::read_to_string(&out).unwrap());
    assert_eq!((header.len(), rows.len()), (3, 3));
    // The same rows as .npy: the header dict, data from a multiple of 64 bytes, C order.
    let npy_path = dir.join("out.npy");
    let npy_path = npy_path.to_str().unwrap();
    vap_ok(&[
        "decode", &path, "--times", &times, "--format", "npy", "-o", npy_path,
    ]);
    let bytes = std::fs::read(npy_path).unwrap();
    assert_eq!(&bytes[..8], b"\x93NUMPY\x01\x00");
    let len = usize::from(u16::from_le_bytes([bytes[8], bytes[9]]));
    let header = std::str::from_utf8(&bytes[10..10 + len]).unwrap();
    assert!(
        header.contains("'shape': (3, 3)") && header.ends_with('\n'),
        "{header}"
    );
    assert_eq!((10 + len) % 64, 0);
    let values: Vec<f64> = bytes[10 + len..]
        .chunks_exact(8)
        .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
        .collect();
    assert_eq!(values, rows.concat());
    let out = vap(&["decode", &path, "--format", "npy"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(stderr(&out).starts_with("vap: --format npy: writes a binary file"));
}

#[test]
fn decode_of_a_clone_ends_at_its_new_sink() {
    let dir = tmp("clone");
    let file = example(&dir, "reach");
    let clone = vap_ok(&["clone", &file, "--sink", "50,30", "--json"]);
    let path = write(&dir, "clone.json", clone);
    let (_, rows) = parse_csv(&vap_ok(&["decode", &path, "--rate", "10"]));
    let last = rows.last().unwrap();
    assert!(
        (last[1] - 50.0).abs() < 1e-9 && (last[2] - 30.0).abs() < 1e-9,
        "{last:?}"
    );
}

#[test]
fn decode_errors_name_the_file_and_the_problem() {
    let dir = tmp("errors");
    let file = example(&dir, "passage");
    let (path, _) = document(&dir, &file, &[]);
    let fails = |args: &[&str]| {
        let out = vap(args);
        assert_eq!(out.status.code(), Some(1), "vap {args:?}");
        let err = stderr(&out);
        assert_eq!(err.lines().count(), 1, "one line: {err}");
        err
    };
    let late = write(&dir, "late.txt", "0\n1e6\n");
    let e = fails(&["decode", &path, "--times", &late]);
    assert!(
        e.starts_with(&format!(
            "vap: {late}: time 2 of 2 is 1000000 s, outside the movement's"
        )),
        "{e}"
    );
    let bad = write(&dir, "bad.txt", "t\n0\nsoon\n");
    let e = fails(&["decode", &path, "--times", &bad]);
    assert_eq!(
        e.trim(),
        format!("vap: {bad}: line 3: not a number: \"soon\"")
    );
    let e = fails(&["decode", &file]);
    assert!(
        e.starts_with(&format!("vap: {file}: ")),
        "a CSV is not a document: {e}"
    );
    let e = fails(&["decode", &path, "--rate", "1e7"]);
    assert!(e.starts_with("vap: --rate: order 20 on "), "{e}");
    let e = fails(&["decode", &path, "--rate", "1e300"]);
    assert!(
        e.starts_with("vap: --rate: 1e300 Hz over 3.2 s gives 3.200e300 samples"),
        "{e}"
    );
    let e = fails(&["decode", &dir.join("missing.json").to_string_lossy()]);
    assert!(e.contains("missing.json: cannot read"), "{e}");
    let out = vap(&["decode", &path, "--derivatives", "3"]);
    assert_eq!(out.status.code(), Some(2));
    let out = vap(&["decode", &path, "--rate", "10", "--times", &late]);
    assert_eq!(out.status.code(), Some(2));
}
