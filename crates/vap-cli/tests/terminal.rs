//! Names from files never drive the terminal: a dim name, a document name or a file name holding
//! ESC, BEL, CR or a C1 control reaches stdout and stderr only as an escape (`\u{1b}`), in every
//! human-readable summary and error; JSON keeps the names exactly, with the controls as `\u`
//! escapes.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::{stderr, stdout, tmp, vap, write};

/// An OSC sequence that would retitle the terminal, a CSI that would clear it, and a C1 CSI.
const HOSTILE: &str = "\u{1b}]0;pwned\u{7}x\u{1b}[2J\u{9b}31m";

/// [`HOSTILE`] and a carriage return that would overwrite the line (a CSV field cannot hold one
/// unquoted; a JSON string can).
const HOSTILE_CR: &str = "\u{1b}]0;pwned\u{7}x\r\u{1b}[2J\u{9b}31m";

/// No control character but the line break.
fn assert_clean(what: &str, text: &str) {
    let bad: Vec<char> = text
        .chars()
        .filter(|&c| c.is_control() && c != '\n')
        .collect();
    assert!(
        bad.is_empty(),
        "{what}: raw control characters {bad:?} in {text:?}"
    );
}

fn curve_csv(dims: &[&str], m: usize) -> String {
    common::csv_named(dims, m, |c, t| ((c + 1) as f64 * t).sin() + c as f64 * t)
}

#[test]
fn summaries_escape_control_characters_from_the_data() {
    let dir = tmp("summaries");
    let file = write(&dir, "data.csv", curve_csv(&[HOSTILE, "y"], 200));
    let named = write(
        &dir,
        "named\u{1b}]0;file\u{7}.csv",
        curve_csv(&["x", "y"], 200),
    );
    let runs: Vec<Vec<&str>> = vec![
        vec!["encode", &file, "--order", "5"],
        vec!["encode", &named, "--order", "5"],
        vec!["compare", &named, "--order", "5"],
        vec!["dmp", &file, "--weights", "5"],
        vec!["dmp", &named, "--weights", "5"],
        vec!["curvature", &named, "--order", "5"],
        vec!["clone", &named, "--order", "5", "--sink", "1,1"],
        vec!["features", &file, &file, "--order", "5"],
        vec!["optimize", &file, "--order", "5", "--max-iterations", "3"],
        vec!["optimize", &named, "--order", "5", "--max-iterations", "3"],
    ];
    for args in &runs {
        let out = vap(args);
        let (text, err) = (stdout(&out), stderr(&out));
        assert!(out.status.success(), "vap {args:?}: {err}");
        assert_clean(&format!("vap {args:?} stdout"), &text);
        assert_clean(&format!("vap {args:?} stderr"), &err);
        assert!(
            text.contains("\\u{1b}]0;"),
            "vap {args:?}: the name is shown, escaped: {text}"
        );
    }
}

#[test]
fn a_document_name_is_escaped_in_summaries_and_kept_in_json() {
    let dir = tmp("document");
    let file = write(&dir, "data.csv", curve_csv(&["x", "y"], 100));
    let doc = stdout(&vap(&[
        "clone", &file, "--order", "5", "--sink", "1,1", "--json",
    ]));
    let mut v: serde_json::Value = serde_json::from_str(&doc).unwrap();
    v["name"] = serde_json::Value::String(HOSTILE_CR.to_owned());
    let doc_path = write(&dir, "hostile.json", v.to_string());
    let out = vap(&["encode", &doc_path, "--order", "5"]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert_clean("encode summary", &stdout(&out));
    assert!(
        stdout(&out).contains("\\u{1b}]0;pwned\\u{7}x"),
        "{}",
        stdout(&out)
    );

    // JSON: no raw controls, and the names read back exactly.
    let csv = write(&dir, "dims.csv", curve_csv(&[HOSTILE, "y"], 100));
    for args in [
        vec!["encode", &csv, "--order", "5", "--json"],
        vec!["clone", &csv, "--order", "5", "--sink", "1,1", "--json"],
    ] {
        let text = stdout(&vap(&args));
        assert_clean(&format!("vap {args:?}"), &text);
        let v: serde_json::Value = serde_json::from_str(&text).unwrap();
        assert_eq!(v["dims"][0], HOSTILE, "vap {args:?}");
    }
}

#[test]
fn error_messages_escape_control_characters() {
    let dir = tmp("errors");
    // An error of vap-io (which shows such a name with U+FFFD) and one of the command line.
    let bad = write(&dir, "bad\u{1b}]0;pwned\u{7}.csv", "t,x\n0,abc\n1,2\n");
    let folder = dir.join("folder\u{1b}]0;pwned\u{7}");
    std::fs::create_dir_all(&folder).unwrap();
    let folder = folder.to_str().unwrap();
    let out = vap(&["encode", &bad, folder]);
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert_clean("stderr", &err);
    assert_eq!(err.lines().count(), 2, "{err:?}");
    assert!(
        err.contains("bad\u{fffd}]0;pwned\u{fffd}.csv: line 2"),
        "{err}"
    );
    assert!(
        // An empty directory is an input that names no file.
        err.contains("folder\\u{1b}]0;pwned\\u{7}: no trajectory files under"),
        "{err}"
    );

    // A usage error echoes the arguments: no raw control character there either.
    let out = vap(&["encode", "x.csv", "--basis", "\u{1b}]0;pwned\u{7}"]);
    assert_eq!(out.status.code(), Some(2));
    assert_clean("usage error", &stderr(&out));
}
