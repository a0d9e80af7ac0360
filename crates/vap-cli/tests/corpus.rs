//! The input corpus (`tests/corpus/`, outcomes in `expected.json`) through the `vap` binary:
//! every good file encodes (exit 0, finite numbers), every bad one exits with status 1 and prints
//! exactly one line on stderr, `vap: ` and the reader's message — never a panic.
//!
//! And the command-line cases of `tests/corpus/cli/cases.json`: a command, its exit status and
//! what it must (or must not) print, each within [`CASE_SECONDS`]. Inputs too large to commit
//! are generated (`"generate"`, found under `$GEN/`).

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use serde_json::Value;

#[test]
fn every_corpus_file_gets_its_outcome_from_the_cli() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/corpus");
    let expected: serde_json::Map<String, Value> =
        serde_json::from_slice(&std::fs::read(dir.join("expected.json")).unwrap()).unwrap();
    assert!(expected.len() >= 40, "the corpus is all there");
    for (name, want) in &expected {
        let out = Command::new(env!("CARGO_BIN_EXE_vap"))
            .current_dir(&dir)
            .args(["encode", name, "--order", "2", "--json"])
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        if let Some(err) = want.get("error") {
            assert_eq!(out.status.code(), Some(1), "{name}: {stderr}");
            assert!(
                out.stdout.is_empty(),
                "{name}: nothing on stdout on failure"
            );
            let message = err["message"].as_str().unwrap();
            assert_eq!(stderr.trim_end(), format!("vap: {message}"), "{name}");
        } else {
            assert!(out.status.success(), "{name}: {stderr}");
            let v: Value = serde_json::from_slice(&out.stdout).unwrap();
            let finite = |x: &Value| x.as_f64().is_some_and(f64::is_finite);
            assert!(finite(&v["error"]["rmse"]), "{name}: {v}");
            assert!(
                v["points"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .flat_map(|p| p.as_array().unwrap())
                    .all(finite),
                "{name}: finite points"
            );
        }
    }
}

/// The longest a command-line case may run (debug build, loaded machine): what cannot succeed is
/// refused up front, not after minutes of work.
const CASE_SECONDS: u64 = 30;

/// Writes the generated input `name` into `dir`.
fn generate(dir: &Path, name: &str) -> PathBuf {
    let path = dir.join(name);
    match name {
        // A clone of 30 000 samples × 3 dims: compact JSON on one line of about 4.7 MB.
        "long-line.json" => {
            let m = 30_000;
            let mut csv = String::from("t,x,y,z\n");
            for j in 0..m {
                let u = j as f64 / (m - 1) as f64;
                csv.push_str(&format!(
                    "{},{},{},{u}\n",
                    3.0 * u,
                    (3.0 * u).sin(),
                    (2.0 * u).cos()
                ));
            }
            let csv_path = dir.join("long-line.csv");
            std::fs::write(&csv_path, csv).unwrap();
            let out = Command::new(env!("CARGO_BIN_EXE_vap"))
                .args([
                    "clone",
                    csv_path.to_str().unwrap(),
                    "--order",
                    "4",
                    "--sink",
                    "1,1,1",
                ])
                .arg("--json")
                .output()
                .unwrap();
            assert!(
                out.status.success(),
                "{}",
                String::from_utf8_lossy(&out.stderr)
            );
            assert!(out.stdout.len() > 4_000_000, "{}", out.stdout.len());
            std::fs::write(&path, out.stdout).unwrap();
        }
        other => panic!("cases.json: nothing generates {other:?}"),
    }
    path
}

/// Runs `vap args…` in `dir`, killing it after [`CASE_SECONDS`].
fn run_case(dir: &Path, args: &[String]) -> std::process::Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_vap"))
        .current_dir(dir)
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Drain the pipes while waiting, so a large output cannot stall the child.
    let stdout = child.stdout.take().unwrap();
    let stderr = child.stderr.take().unwrap();
    let read = |mut r: Box<dyn std::io::Read + Send>| {
        std::thread::spawn(move || {
            let mut v = Vec::new();
            r.read_to_end(&mut v).unwrap();
            v
        })
    };
    let (out, err) = (read(Box::new(stdout)), read(Box::new(stderr)));
    let started = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if started.elapsed() > Duration::from_secs(CASE_SECONDS) {
            let _ = child.kill();
            let _ = child.wait();
            panic!("vap {args:?} still running after {CASE_SECONDS} s");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    std::process::Output {
        status,
        stdout: out.join().unwrap(),
        stderr: err.join().unwrap(),
    }
}

#[test]
fn every_command_line_case_gets_its_outcome() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/corpus");
    let cases: Vec<Value> =
        serde_json::from_slice(&std::fs::read(dir.join("cli/cases.json")).unwrap()).unwrap();
    let generated = Path::new(env!("CARGO_TARGET_TMPDIR")).join("vap-cli-corpus");
    let _ = std::fs::remove_dir_all(&generated);
    std::fs::create_dir_all(&generated).unwrap();
    let strings = |v: &Value| -> Vec<String> {
        v.as_array()
            .map(|a| a.iter().map(|s| s.as_str().unwrap().to_owned()).collect())
            .unwrap_or_default()
    };
    // Every kind of the hostile corpus has a case.
    for kind in ["round trip", "terminal", "memory", "answer", "up front"] {
        assert!(
            cases.iter().any(|c| c["kind"] == kind),
            "no case of kind {kind:?}"
        );
    }
    for case in &cases {
        let name = case["name"].as_str().unwrap();
        if case["unix_only"] == true && !Path::new("/dev/zero").exists() {
            continue;
        }
        if let Some(g) = case["generate"].as_str() {
            generate(&generated, g);
        }
        let args: Vec<String> = strings(&case["args"])
            .into_iter()
            .map(|a| a.replace("$GEN", generated.to_str().unwrap()))
            .collect();
        let out = run_case(&dir, &args);
        let stdout = String::from_utf8_lossy(&out.stdout);
        let stderr = String::from_utf8_lossy(&out.stderr);
        let status = case["status"].as_i64().unwrap();
        assert_eq!(
            out.status.code().map(i64::from),
            Some(status),
            "{name}: {stderr}"
        );
        assert!(!stderr.contains("panicked"), "{name}: {stderr}");
        if status != 0 {
            assert!(stdout.is_empty(), "{name}: nothing on stdout on failure");
        }
        if let Some(want) = case["stdout"].as_str() {
            assert_eq!(stdout.trim_end(), want, "{name}");
        }
        if let Some(want) = case["stderr"].as_str() {
            assert_eq!(stderr.trim_end(), want, "{name}");
        }
        if let Some(n) = case["stderr_lines"].as_u64() {
            assert_eq!(stderr.lines().count() as u64, n, "{name}: {stderr}");
        }
        if let Some(want) = case["stderr_every_line"].as_str() {
            assert!(stderr.lines().all(|l| l == want), "{name}: {stderr}");
        }
        for want in strings(&case["stdout_has"]) {
            assert!(stdout.contains(&want), "{name}: {want:?} not in {stdout}");
        }
        for want in strings(&case["stderr_has"]) {
            assert!(stderr.contains(&want), "{name}: {want:?} not in {stderr}");
        }
        for unwanted in strings(&case["stdout_lacks"]) {
            assert!(
                !stdout.contains(&unwanted),
                "{name}: {unwanted:?} in {stdout}"
            );
        }
        if case["no_control"] == true {
            for (what, text) in [("stdout", &stdout), ("stderr", &stderr)] {
                let bad: Vec<char> = text
                    .chars()
                    .filter(|&c| c.is_control() && c != '\n')
                    .collect();
                assert!(bad.is_empty(), "{name}: raw controls {bad:?} on {what}");
            }
        }
    }
}
