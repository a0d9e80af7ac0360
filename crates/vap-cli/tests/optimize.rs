//! `vap optimize` end to end (docs/method.md §9 and §13): the JSON contract, the ablation, the text
//! output, progress on stderr only when asked, and the error contract (one stderr line naming
//! the file, exit 1; usage errors exit 2). Small CSV sets keep it fast.

// The helpers below are test code too: a failing unwrap there is a failing test.
#![allow(clippy::unwrap_used, clippy::expect_used)]
#![allow(clippy::float_cmp)] // the weights are exact literals

mod common;

use std::path::Path;

use serde_json::Value;

use common::{assert_fails, assert_usage_error, num, stderr, stdout, tmp, vap, vap_json, write};

/// A CSV `t,x,y[,z]` of one demonstration of a turn: demo `k` is shifted, scaled and wobbled.
fn demo_csv(k: usize, dims: usize, m: usize) -> String {
    let kf = k as f64;
    let mut s = String::from("t");
    for name in ["x", "y", "z"].iter().take(dims) {
        s.push(',');
        s.push_str(name);
    }
    s.push('\n');
    for j in 0..m {
        let u = j as f64 / (m - 1) as f64;
        let turn = ((u - 0.5 - 0.02 * kf) / 0.05).tanh();
        let x = 30.0 * u + 6.0 * (u - 0.5) * turn + 0.3 * (8.0 * u + kf).sin() + kf;
        let y = -20.0 * (1.0 - u) + 5.0 * turn + 0.2 * kf;
        let z = 3.0 * u * u;
        let row = [x, y, z];
        s.push_str(&format!("{}", u * (1.5 + 0.1 * kf)));
        for v in row.iter().take(dims) {
            s.push_str(&format!(",{v}"));
        }
        s.push('\n');
    }
    s
}

/// Three demonstrations (different lengths) as three files.
fn set(dir: &Path) -> Vec<String> {
    (0..3)
        .map(|k| write(dir, &format!("demo{k}.csv"), demo_csv(k, 2, 150 + 20 * k)))
        .collect()
}

fn args<'a>(files: &'a [String], rest: &[&'a str]) -> Vec<&'a str> {
    let mut a = vec!["optimize"];
    a.extend(files.iter().map(String::as_str));
    a.extend_from_slice(rest);
    a
}

/// The docs/method.md §13 object: `max_curvature` and `energy` with their three fields, `recons`,
/// `points` (n+1 × d); returns nothing, asserts the numbers are consistent.
fn check_object(v: &Value, order: usize, d: usize) {
    for key in ["max_curvature", "energy"] {
        let c = &v[key];
        let obj = c.as_object().unwrap_or_else(|| panic!("{key}: {v}"));
        let mut keys: Vec<&str> = obj.keys().map(String::as_str).collect();
        keys.sort_unstable();
        assert_eq!(keys, ["demos_mean", "optimized", "reduction_pct"], "{key}");
        let (mean, opt, pct) = (
            num(&c["demos_mean"]),
            num(&c["optimized"]),
            num(&c["reduction_pct"]),
        );
        assert!(mean > 0.0 && opt >= 0.0, "{key}: {c}");
        assert!(
            (pct - 100.0 * (mean - opt) / mean).abs() < 1e-9 * pct.abs().max(1.0),
            "{key}: {c}"
        );
    }
    assert!(num(&v["recons"]).is_finite() && num(&v["recons"]) >= 0.0);
    let points = v["points"].as_array().unwrap();
    assert_eq!(points.len(), order + 1, "{v}");
    for p in points {
        assert_eq!(p.as_array().unwrap().len(), d);
    }
    // Pinned at the common source and sink, bit for bit.
    assert_eq!(points[0], v["source"], "{v}");
    assert_eq!(points[order], v["sink"], "{v}");
    assert!(num(&v["optimum"]["objective"]) <= num(&v["start"]["objective"]));
}

#[test]
fn optimize_json_has_the_spec_keys_and_uses_every_demonstration() {
    let dir = tmp("json");
    let files = set(&dir);
    let v = vap_json(&args(&files, &["--order", "10", "--json"]));
    check_object(&v, 10, 2);
    assert_eq!(v["demos"].as_u64(), Some(3));
    assert_eq!(
        v["samples"].as_u64(),
        Some(190),
        "the longest demonstration"
    );
    assert_eq!(v["files"].as_array().unwrap().len(), 3);
    assert_eq!(v["files"][2].as_str(), Some(files[2].as_str()));
    assert_eq!(num(&v["alpha"]), 5e-4);
    assert_eq!(num(&v["beta"]), 50.0);
    assert_eq!(v["basis"], "nbernstein");
    assert_eq!(v["delta_auto"], true);
    assert!(v["converged"].is_boolean() && v["stop"].is_string());
    // The turn is smoothed and the energy lowered relative to the demonstrations' average.
    assert!(num(&v["energy"]["reduction_pct"]) > 0.0, "{v}");
    assert!(num(&v["max_curvature"]["reduction_pct"]) > 0.0, "{v}");

    // Options reach the core: a fixed δ, Bernstein, a grid size, ramp cloning.
    let fixed = vap_json(&args(
        &files,
        &[
            "--order",
            "8",
            "--delta",
            "70",
            "--samples",
            "120",
            "--method",
            "ramp",
            "--json",
        ],
    ));
    check_object(&fixed, 8, 2);
    assert_eq!(num(&fixed["delta"]), 70.0);
    assert_eq!(fixed["delta_auto"], false);
    assert_eq!(fixed["samples"].as_u64(), Some(120));
    assert_eq!(fixed["clone_method"], "ramp");
    let bern = vap_json(&args(
        &files,
        &["--order", "8", "--basis", "bernstein", "--json"],
    ));
    assert!(bern["delta"].is_null());
    let zero = vap_json(&args(
        &files,
        &["--order", "8", "--max-iterations", "0", "--json"],
    ));
    assert_eq!(zero["iterations"].as_u64(), Some(0));
    assert_eq!(zero["start"], zero["optimum"]);
}

#[test]
fn ablation_runs_table_one() {
    let dir = tmp("ablation");
    let files = set(&dir);
    let v = vap_json(&args(&files, &["--order", "10", "--ablation", "--json"]));
    let runs = v.as_array().unwrap();
    assert_eq!(runs.len(), 3);
    let weights: Vec<(f64, f64)> = runs
        .iter()
        .map(|r| (num(&r["alpha"]), num(&r["beta"])))
        .collect();
    assert_eq!(weights, [(5e-4, 50.0), (5e-4, 0.0), (0.0, 50.0)]);
    for r in runs {
        check_object(r, 10, 2);
        // The same set: the same demonstrations' averages.
        assert_eq!(r["energy"]["demos_mean"], runs[0]["energy"]["demos_mean"]);
        assert_eq!(
            r["max_curvature"]["demos_mean"],
            runs[0]["max_curvature"]["demos_mean"]
        );
    }
    // Without β the energy is no lower than with it.
    assert!(num(&runs[1]["energy"]["optimized"]) >= num(&runs[0]["energy"]["optimized"]) - 1e-9);

    let out = vap(&args(&files, &["--order", "10", "--ablation"]));
    assert!(out.status.success());
    let table = stdout(&out);
    let lines: Vec<&str> = table.lines().collect();
    assert!(lines[0].starts_with("set: 3 demonstrations"), "{table}");
    let header = lines.iter().position(|l| l.contains("κmax demos")).unwrap();
    assert_eq!(lines.len(), header + 4, "header and three rows:\n{table}");
    for (row, (a, b)) in lines[header + 1..].iter().zip(
        ["0.0005 50", "0.0005 0", "0 50"]
            .iter()
            .map(|s| s.split_once(' ').unwrap()),
    ) {
        let cells: Vec<&str> = row.split_whitespace().collect();
        assert_eq!((cells[0], cells[1]), (a, b), "{row}");
    }
}

#[test]
fn text_summary_and_progress_on_stderr_only() {
    let dir = tmp("text");
    let files = set(&dir);
    let out = vap(&args(&files, &["--order", "10"]));
    assert!(out.status.success());
    let summary = stdout(&out);
    for want in [
        "max curvature",
        "energy",
        "recons",
        "source",
        "sink",
        "iterations",
    ] {
        assert!(summary.contains(want), "{want} missing from\n{summary}");
    }
    assert!(
        out.stderr.is_empty(),
        "no progress unless asked (stderr is a pipe)"
    );
    let out = vap(&args(&files, &["--order", "10", "--json", "--progress"]));
    assert!(out.status.success());
    let err = stderr(&out);
    assert!(err.lines().any(|l| l.contains("done:")), "{err}");
    assert!(
        err.lines().all(|l| l.starts_with("optimize (α = ")),
        "{err}"
    );
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    check_object(&v, 10, 2);
}

#[test]
fn bad_files_and_mismatched_dims_are_one_line_errors() {
    let dir = tmp("errors");
    let mut files = set(&dir);
    let bad = write(&dir, "bad.csv", "t,x,y\n0,1,2\n1,oops,3\n");
    files.push(bad.clone());
    assert_fails(&args(&files, &["--json"]), &bad, "line 3");
    let missing = dir.join("missing.csv").to_str().unwrap().to_owned();
    assert_fails(&["optimize", &missing, "--json"], &missing, "cannot read");

    let mut files = set(&dir);
    let three = write(&dir, "three.csv", demo_csv(0, 3, 150));
    files.push(three.clone());
    assert_fails(
        &args(&files, &["--json"]),
        &three,
        "demonstration 1 has 3 dims (x, y, z), but",
    );

    // One dim: no curvature, so α must be 0.
    let one = write(&dir, "one.csv", demo_csv(1, 1, 150));
    assert_fails(
        &["optimize", &one, "--order", "6", "--json"],
        &one,
        "curvature needs at least 2 dimensions",
    );
    let v = vap_json(&["optimize", &one, "--order", "6", "--alpha", "0", "--json"]);
    assert!(v["max_curvature"].is_null(), "{v}");
    assert!(num(&v["recons"]).is_finite());
    // Too high an order for a demonstration's samples names the file and both numbers; too
    // small a grid names the option.
    let files = set(&dir);
    assert_fails(
        &args(&files, &["--order", "160", "--json"]),
        &files[0],
        "order 160 needs at least 161 samples (order + 1), got 150",
    );
    assert_fails(
        &args(&files, &["--order", "20", "--samples", "10", "--json"]),
        "--samples 10",
        "order 20 needs at least 21 samples",
    );
}

#[test]
fn bad_options_are_usage_errors() {
    let dir = tmp("usage");
    let files = set(&dir);
    for (extra, what) in [
        (&["--alpha", "-1"][..], "weight"),
        (&["--beta", "nan"][..], "weight"),
        (&["--ablation", "--alpha", "1"][..], "--ablation"),
        (&["--basis", "bernstein", "--delta", "5"][..], "--delta"),
        (&["--basis", "power"][..], "power"),
        (&["--min-speed", "2"][..], "0 to 1"),
        (&["--order", "0"][..], "order"),
        (&["--max-iterations", "x"][..], "iterations"),
    ] {
        let out = vap(&args(&files, extra));
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(2), "{extra:?}: {err}");
        assert!(out.stdout.is_empty(), "{extra:?}");
        assert!(err.contains(what), "{extra:?}: expected {what:?} in {err}");
    }
}

#[test]
fn the_shape_clone_is_the_default_and_fit_near_reaches_the_core() {
    let dir = tmp("shape-near");
    let files = set(&dir);
    let v = vap_json(&args(&files, &["--order", "10", "--json"]));
    check_object(&v, 10, 2);
    assert_eq!(v["clone_method"], "shape", "{v}");
    assert_eq!(v["fit"], "free", "{v}");
    assert!(v.get("reach_limit").is_none(), "{v}");
    assert!(num(&v["reach"]).is_finite(), "{v}");
    let cosine = vap_json(&args(
        &files,
        &["--order", "10", "--method", "cosine", "--json"],
    ));
    assert_eq!(cosine["clone_method"], "cosine");
    assert_ne!(cosine["points"], v["points"], "the method reaches the core");
    // Bernstein at a high order: the near fit changes the members and the start.
    let free = vap_json(&args(
        &files,
        &["--order", "24", "--basis", "bernstein", "--json"],
    ));
    let near = vap_json(&args(
        &files,
        &[
            "--order",
            "24",
            "--basis",
            "bernstein",
            "--fit",
            "near",
            "--reach",
            "0.05",
            "--json",
        ],
    ));
    check_object(&near, 24, 2);
    assert_eq!(near["fit"], "near");
    assert_eq!(num(&near["reach_limit"]), 0.05);
    assert_ne!(near["start"], free["start"], "{near}");
    let text = stdout(&vap(&args(&files, &["--order", "10", "--fit", "near"])));
    assert!(
        text.contains("fit: near (members and start with every VAP within 0.1"),
        "{text}"
    );
    assert!(text.contains("cloned (shape)"), "{text}");
    assert_usage_error(
        &args(&files, &["--fit", "near", "--reach", "-1"]),
        "reach must be finite and at least 0",
    );
}

#[test]
fn the_optimum_is_written_as_a_document_that_decodes() {
    let dir = tmp("document");
    let files = set(&dir);
    let rest = ["--order", "10", "--max-iterations", "40"];
    let json = vap_json(&args(&files, &[&rest[..], &["--json"]].concat()));
    let out = vap(&args(&files, &[&rest[..], &["--document"]].concat()));
    assert!(out.status.success(), "{}", stderr(&out));
    let text = stdout(&out);
    let doc: Value = serde_json::from_str(&text).unwrap();
    assert_eq!(doc["name"], "optimised set (3 demos)");
    // Its points are the optimum's; its samples the common grid's.
    let points = doc["points"].as_array().unwrap();
    let want = json["points"].as_array().unwrap();
    assert_eq!(points.len(), want.len());
    for (p, w) in points.iter().zip(want) {
        for (a, b) in p.as_array().unwrap().iter().zip(w.as_array().unwrap()) {
            assert!(
                (num(a) - num(b)).abs() <= 1e-12 * (1.0 + num(b).abs()),
                "{a} vs {b}"
            );
        }
    }
    assert_eq!(
        doc["demonstration"]["t"].as_array().unwrap().len() as u64,
        json["samples"].as_u64().unwrap()
    );
    // `vap decode` reads it back.
    let path = write(&dir, "optimum.vap.json", text);
    let decoded = vap(&["decode", &path, "--rate", "50"]);
    assert!(decoded.status.success(), "{}", stderr(&decoded));
    assert!(
        stdout(&decoded).starts_with("t,x,y\n"),
        "{}",
        stdout(&decoded)
    );
    // With --json or --ablation it is refused as a usage error.
    assert_usage_error(
        &args(&files, &["--document", "--json"]),
        "cannot be used with",
    );
    assert_usage_error(
        &args(&files, &["--document", "--ablation"]),
        "cannot be used with",
    );
}
