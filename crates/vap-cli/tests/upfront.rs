//! What cannot succeed is refused before any work starts, and long work shows progress.
//!
//! Each refusal must come within seconds: a run still going after [`PATIENCE`] is killed and
//! fails the test (before these checks, `vap dmp --weights 1..=1000` on 161 samples refused after
//! minutes of fits).

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use common::{csv, stderr, tmp, write};

/// How long a refusal may take (debug build, loaded machine).
const PATIENCE: Duration = Duration::from_secs(20);

/// Runs `vap args…`, killing it after [`PATIENCE`].
fn vap_within(args: &[&str]) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_vap"))
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let started = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if started.elapsed() > PATIENCE {
            let _ = child.kill();
            let _ = child.wait();
            panic!("vap {args:?} still running after {PATIENCE:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    child.wait_with_output().unwrap()
}

fn assert_refused(args: &[&str], want: &str) {
    let out = vap_within(args);
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(1), "vap {args:?}: {err}");
    assert!(out.stdout.is_empty(), "vap {args:?}");
    assert_eq!(err.trim_end(), want, "vap {args:?}");
}

#[test]
fn weights_and_orders_beyond_the_samples_are_refused_up_front() {
    let dir = tmp("beyond");
    let file = write(&dir, "short.csv", csv(2, 161, |c, t| (t + c as f64).sin()));
    assert_refused(
        &["dmp", &file, "--weights", "1..=1000"],
        &format!(
            "vap: {file}: 1000 DMP weights need at least 1000 samples, got 161: ask for at most \
             161 weights (839 of the 1000 asked for are more)"
        ),
    );
    assert_refused(
        &["compare", &file, "--order", "1..1000"],
        &format!(
            "vap: {file}: order 999 needs at least 1000 samples (order + 1), got 161: ask for \
             orders up to 160 (839 of the 999 asked for are higher)"
        ),
    );
    assert_refused(
        &[
            "manipulability",
            "--basis",
            "bernstein",
            "--order",
            "1..1000",
            "--samples",
            "500",
        ],
        "vap: --order 999: order 999 needs at least 1000 samples (order + 1), got 500: ask for \
         orders up to 499 (500 of the 999 asked for are higher)",
    );
    assert_refused(
        &[
            "manipulability",
            "--basis",
            "dmp",
            "--order",
            "1..=1000",
            "--samples",
            "900",
        ],
        "vap: --order 1000: 1000 DMP weights need at least 1000 samples, got 900: ask for at \
         most 900 weights (100 of the 1000 asked for are more)",
    );
}

#[test]
fn progress_is_shown_when_asked_and_only_then() {
    let dir = tmp("progress");
    let file = write(&dir, "curve.csv", csv(2, 300, |c, t| (t + c as f64).sin()));
    for (args, what, steps) in [
        (vec!["compare", &file, "--order", "2..=4"], "compare", 9),
        // Two fits (each K's μ is measured with its first fit).
        (vec!["dmp", &file, "--weights", "5,10"], "dmp", 2),
        (
            vec!["manipulability", "--basis", "bernstein", "--order", "2..=4"],
            "manipulability",
            3,
        ),
        (vec!["encode", &file, &file, "--order", "4"], "encode", 2),
        (vec!["curvature", &file, "--order", "4"], "curvature", 1),
        (
            vec!["clone", &file, "--order", "4", "--sink", "1,1"],
            "clone",
            1,
        ),
        (
            vec!["features", &file, &file, "--order", "4"],
            "features",
            2,
        ),
    ] {
        let quiet = common::vap(&args);
        assert!(quiet.status.success(), "vap {args:?}: {}", stderr(&quiet));
        assert!(
            stderr(&quiet).is_empty(),
            "vap {args:?}: not a terminal, nothing on stderr"
        );
        let mut loud = args.clone();
        loud.push("--progress");
        let out = common::vap(&loud);
        let err = stderr(&out);
        assert!(out.status.success(), "vap {loud:?}: {err}");
        assert_eq!(out.stdout, quiet.stdout, "vap {loud:?}: the same result");
        let lines: Vec<&str> = err.lines().collect();
        assert_eq!(
            lines.first(),
            Some(&format!("{what}: 0/{steps}").as_str()),
            "{err}"
        );
        let last = lines.last().unwrap();
        assert!(
            last.starts_with(&format!("{what}: {steps}/{steps} done in ")),
            "{err}"
        );
    }
}
