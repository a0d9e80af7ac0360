//! Helpers shared by the `vap` binary's integration tests: a scratch folder per test, running
//! the built binary, reading its output, the error contract's checks, CSV builders and the
//! LASA data set. Each test file uses only some of them.

// Each test crate uses only some of the helpers.
#![allow(dead_code)]
// The helpers are test code too (clippy.toml allows unwrap only inside #[test] fns): a failing
// unwrap there is a failing test, with its message.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use serde_json::Value;

const VAP: &str = env!("CARGO_BIN_EXE_vap");

// ----- files -----

/// A fresh, empty folder for one test: `CARGO_TARGET_TMPDIR/vap-cli/<test file>/<test>`, so
/// tests of different files may share a name.
pub fn tmp(test: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("vap-cli")
        .join(env!("CARGO_CRATE_NAME"))
        .join(test);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Writes `bytes` to `dir/name` and returns the path.
pub fn write_path(dir: &Path, name: &str, bytes: impl AsRef<[u8]>) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, bytes).unwrap();
    path
}

/// Writes `bytes` to `dir/name` and returns the path as a string, ready to pass to `vap`.
pub fn write(dir: &Path, name: &str, bytes: impl AsRef<[u8]>) -> String {
    write_path(dir, name, bytes).to_str().unwrap().to_owned()
}

// ----- running `vap` -----

/// Runs the built `vap args…` and returns what it did.
pub fn vap(args: &[&str]) -> Output {
    Command::new(VAP).args(args).output().unwrap()
}

/// What `vap` printed on stdout.
pub fn stdout(out: &Output) -> String {
    String::from_utf8(out.stdout.clone()).unwrap()
}

/// What `vap` printed on stderr.
pub fn stderr(out: &Output) -> String {
    String::from_utf8(out.stderr.clone()).unwrap()
}

/// Runs `vap args…`, asserts success and an empty stderr, returns stdout.
pub fn vap_ok(args: &[&str]) -> String {
    let out = vap(args);
    assert!(
        out.status.success(),
        "vap {args:?}: {}\n{}",
        out.status,
        stderr(&out)
    );
    assert!(stderr(&out).is_empty(), "vap {args:?}: {}", stderr(&out));
    stdout(&out)
}

/// Runs `vap args…`, asserts success and an empty stderr, parses stdout as JSON.
pub fn vap_json(args: &[&str]) -> Value {
    let text = vap_ok(args);
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("vap {args:?}: not JSON ({e}): {text}"))
}

/// Runs `vap args…`, asserts success — whatever it printed on stderr — and parses stdout as
/// JSON.
pub fn vap_json_any_stderr(args: &[&str]) -> Value {
    let out = vap(args);
    assert!(
        out.status.success(),
        "vap {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

// ----- the error contract -----

/// Status 1, nothing on stdout, and exactly one stderr line `vap: <file>: …<problem>…`.
pub fn assert_fails(args: &[&str], file: &str, problem: &str) {
    let out = vap(args);
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(1), "vap {args:?}: {err}");
    assert!(out.stdout.is_empty(), "vap {args:?}: {}", stdout(&out));
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(err.lines().count(), 1, "not one line: {err:?}");
    assert!(
        err.starts_with(&format!("vap: {file}: ")),
        "does not name {file}: {err:?}"
    );
    assert!(err.contains(problem), "expected {problem:?} in {err:?}");
}

/// A usage error: status 2, nothing on stdout, no panic, the message mentions `what`.
pub fn assert_usage_error(args: &[&str], what: &str) {
    let out = vap(args);
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(2), "vap {args:?}: {err}");
    assert!(out.stdout.is_empty(), "vap {args:?}");
    assert!(!err.contains("panicked"), "vap {args:?}: {err}");
    assert!(
        err.contains(what),
        "vap {args:?}: expected {what:?} in {err:?}"
    );
}

// ----- numbers -----

/// A JSON number as `f64`; anything else fails the test.
pub fn num(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

/// The median (the mean of the middle two for an even count).
pub fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

// ----- CSV -----

/// The header and rows of CSV that `vap` printed (every field a number after the header).
pub fn parse_csv(text: &str) -> (Vec<String>, Vec<Vec<f64>>) {
    let mut lines = text.lines();
    let header = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_owned)
        .collect();
    let rows = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    (header, rows)
}

/// A CSV `t,d0,d1,…` with `m` rows of a smooth curve; dim c of row j is `f(c, t_j)`.
pub fn csv(dims: usize, m: usize, f: impl Fn(usize, f64) -> f64) -> String {
    let names: Vec<String> = (0..dims).map(|c| format!("d{c}")).collect();
    let names: Vec<&str> = names.iter().map(String::as_str).collect();
    csv_named(&names, m, f)
}

/// A CSV `t,<dims>` of `m` rows over 2 s; dim c at time t is `f(c, t)`.
pub fn csv_named(dims: &[&str], m: usize, f: impl Fn(usize, f64) -> f64) -> String {
    let mut s = String::from("t");
    for name in dims {
        s.push(',');
        s.push_str(name);
    }
    s.push('\n');
    for j in 0..m {
        let t = j as f64 / (m - 1) as f64 * 2.0;
        s.push_str(&format!("{t}"));
        for c in 0..dims.len() {
            s.push_str(&format!(",{}", f(c, t)));
        }
        s.push('\n');
    }
    s
}

// ----- the LASA data set -----

/// The LASA `DataSet` folder, downloading the data set first if needed.
pub fn lasa_dataset() -> PathBuf {
    vap_io::lasa::cache::lasa_files()
        .unwrap_or_else(|e| panic!("the LASA data set is needed for this test: {e}"));
    vap_io::lasa::cache::cache_dir().unwrap().join("DataSet")
}

/// The path of one shape's `.mat`, downloading the data set first if needed.
pub fn shape(name: &str) -> PathBuf {
    let path = lasa_dataset().join(format!("{name}.mat"));
    assert!(path.is_file(), "{} missing", path.display());
    path
}
