//! The corpus of malformed and edge-case inputs (`tests/corpus/`), each with its exact expected
//! outcome in `tests/corpus/expected.json`: an error (its kind, line and column where it has
//! them, and the one-line message) or a success (what was read, all numbers finite).
//!
//! Every file of the corpus must be listed and every listed file must exist. After a deliberate
//! change of behaviour, `VAP_BLESS=1 cargo test -p vap-io --test corpus` rewrites the expected
//! outcomes; review the diff before committing it.
//!
//! Hostile sizes are generated here rather than committed: a 5 MB single line, 10⁴ + 1 columns,
//! 10⁷ + 1 rows, a `.mat` cell of 10⁶ items and JSON nested 10⁵ deep each get a "too large"
//! error naming the limit.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde_json::{Value, json};
use vap_io::{IoError, LoadHints, Loaded, load_any};

fn corpus_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/corpus")
}

/// The variant name of an error (`NotANumber`, …), from its Debug form.
fn kind(e: &IoError) -> String {
    format!("{e:?}")
        .chars()
        .take_while(char::is_ascii_alphanumeric)
        .collect()
}

fn outcome(name: &str, bytes: &[u8]) -> Value {
    match load_any(name, bytes, &LoadHints::default()) {
        Ok(Loaded::Demos(demos)) => {
            for d in &demos {
                assert!(
                    d.positions().iter().all(|v| v.is_finite())
                        && d.times_secs().iter().all(|v| v.is_finite()),
                    "{name}: non-finite numbers in a successful read"
                );
            }
            json!({ "ok": {
                "demos": demos.len(),
                "dims": demos.first().map(|d| d.dims().to_vec()),
                "samples": demos.iter().map(|d| d.sample_count()).collect::<Vec<_>>(),
                "duration_secs": demos.first().map(|d| d.duration_secs()),
            }})
        }
        Ok(Loaded::Document(doc)) => {
            vap_io::document::validate(name, &doc).unwrap();
            json!({ "ok": {
                "document": doc.name,
                "version": doc.version,
                "dims": doc.dims,
                "points": doc.points.len(),
                "extra_fields": doc.extra.keys().collect::<Vec<_>>(),
            }})
        }
        Err(e) => {
            let message = e.to_string();
            assert!(
                !message.contains('\n'),
                "{name}: a message of one line: {message:?}"
            );
            assert!(
                message.starts_with(name),
                "{name}: the message names the file: {message}"
            );
            json!({ "error": {
                "kind": kind(&e),
                "line": e.line(),
                "column": e.column(),
                "message": message,
            }})
        }
    }
}

/// Every corpus input, as `format/file`, sorted.
fn inputs() -> Vec<String> {
    let mut out = Vec::new();
    for group in ["table", "jigsaws", "mat", "document"] {
        for entry in std::fs::read_dir(corpus_dir().join(group)).unwrap() {
            let name = entry.unwrap().file_name().to_string_lossy().into_owned();
            if !name.ends_with(".py") {
                out.push(format!("{group}/{name}"));
            }
        }
    }
    out.sort();
    out
}

#[test]
fn every_corpus_input_gets_its_expected_outcome() {
    let expected_path = corpus_dir().join("expected.json");
    let actual: BTreeMap<String, Value> = inputs()
        .into_iter()
        .map(|name| {
            let bytes = std::fs::read(corpus_dir().join(&name)).unwrap();
            let got = outcome(&name, &bytes);
            (name, got)
        })
        .collect();
    if std::env::var_os("VAP_BLESS").is_some() {
        let text = serde_json::to_string_pretty(&actual).unwrap() + "\n";
        std::fs::write(&expected_path, text).unwrap();
        return;
    }
    let expected: BTreeMap<String, Value> =
        serde_json::from_slice(&std::fs::read(&expected_path).expect("tests/corpus/expected.json"))
            .unwrap();
    let listed: Vec<&String> = expected.keys().collect();
    let present: Vec<&String> = actual.keys().collect();
    assert_eq!(
        listed, present,
        "expected.json must list exactly the corpus files"
    );
    let mut wrong = Vec::new();
    for (name, want) in &expected {
        if &actual[name] != want {
            wrong.push(format!(
                "{name}:\n  expected {want}\n  got      {}",
                actual[name]
            ));
        }
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
}

fn too_large(name: &str, bytes: &[u8]) -> String {
    match load_any(name, bytes, &LoadHints::default()) {
        Err(e @ IoError::TooLarge { .. }) => e.to_string(),
        other => panic!("{name}: expected a too-large error, got {other:?}"),
    }
}

#[test]
fn hostile_sizes_are_refused_with_the_limit() {
    // A 5 MB single line.
    let line = format!("t,x\n0,{}\n", "7".repeat(5_000_000));
    let msg = too_large("long-line.csv", line.as_bytes());
    assert!(
        msg.contains(&vap_io::limits::MAX_LINE_BYTES.to_string()),
        "{msg}"
    );

    // 10⁴ + 1 columns.
    let header: Vec<String> = (0..=vap_io::limits::MAX_COLUMNS)
        .map(|i| format!("c{i}"))
        .collect();
    let wide = format!("t,{}\n", header.join(","));
    let msg = too_large("wide.csv", wide.as_bytes());
    assert!(
        msg.contains(&vap_io::limits::MAX_COLUMNS.to_string()),
        "{msg}"
    );

    // 10⁷ + 1 rows (about 90 MB).
    let rows = vap_io::limits::MAX_ROWS + 1;
    let mut tall = String::with_capacity(rows * 9 + 8);
    tall.push_str("t,x\n");
    for j in 0..rows {
        use std::fmt::Write as _;
        let _ = writeln!(tall, "{j},0");
    }
    let msg = too_large("tall.csv", tall.as_bytes());
    assert!(msg.contains(&vap_io::limits::MAX_ROWS.to_string()), "{msg}");
    drop(tall);

    // A .mat cell of 10⁶ items (each an empty matrix, 8 bytes): refused from its dims, before
    // any item is read.
    let items = vap_io::limits::MAX_MAT_ARRAYS;
    let mut body = Vec::new();
    let dims: Vec<u8> = [1i32, i32::try_from(items).unwrap()]
        .iter()
        .flat_map(|v| v.to_le_bytes())
        .collect();
    // (type, declared size, data padded to 8 bytes): flags (a cell), dims 1 × 10⁶, the name.
    let parts: [(u32, u32, Vec<u8>); 3] = [
        (6, 8, vec![1, 0, 0, 0, 0, 0, 0, 0]),
        (5, 8, dims),
        (1, 5, b"demos\0\0\0".to_vec()),
    ];
    for (ty, declared, data) in parts {
        body.extend(ty.to_le_bytes());
        body.extend(declared.to_le_bytes());
        body.extend(data);
    }
    for _ in 0..items {
        body.extend(14u32.to_le_bytes());
        body.extend(0u32.to_le_bytes());
    }
    let mut mat = b"MATLAB 5.0 MAT-file".to_vec();
    mat.resize(116, b' ');
    mat.extend_from_slice(&[0, 0, 0, 0, 0, 0, 0, 0, 0, 1, b'I', b'M']);
    mat.extend(14u32.to_le_bytes());
    mat.extend(u32::try_from(body.len()).unwrap().to_le_bytes());
    mat.extend(body);
    let msg = too_large("cells.mat", &mat);
    assert_eq!(
        msg,
        format!(
            "cells.mat: too large: arrays in the .mat file over the limit of {}: {}",
            vap_io::limits::MAX_MAT_ARRAYS,
            vap_io::limits::MAX_MAT_ARRAYS + 1
        )
    );

    // JSON nested 10⁵ deep: refused before serde recurses (no stack overflow).
    let deep = format!(
        "{{\"format\":\"vap-document\",\"x\":{}{}}}",
        "[".repeat(100_000),
        "]".repeat(100_000)
    );
    let msg = too_large("deep.json", deep.as_bytes());
    assert!(
        msg.contains(&vap_io::limits::MAX_JSON_DEPTH.to_string()),
        "{msg}"
    );
}
