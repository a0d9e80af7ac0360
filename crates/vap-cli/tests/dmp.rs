//! `vap dmp` and `vap manipulability --basis dmp` end to end: docs/method.md §13's JSON (`weights`,
//! `error` {`l2`, `rmse`, `max`} plus the documented extensions), the array forms, the text
//! summary, and the error contract (status 1 and one stderr line `vap: <file>: <problem>` for
//! bad data, status 2 for bad arguments, never a panic).

// Test helpers: a failing unwrap is a failing test, with its message.
#![allow(clippy::unwrap_used, clippy::expect_used)]
// The gains and the duration are exact values in the JSON.
#![allow(clippy::float_cmp)]

mod common;

use serde_json::Value;

use common::{assert_fails, assert_usage_error, num, stderr, stdout, tmp, vap, vap_json, write};

/// A CSV `t,x,y` of m rows over 2 s: a minimum-jerk reach from (1, 2) by (40, -15), at rest at
/// both ends.
fn reach_csv(m: usize) -> String {
    let mut s = String::from("t,x,y\n");
    for j in 0..m {
        let t = 2.0 * j as f64 / (m - 1) as f64;
        let u = ((t - 0.2) / 1.6).clamp(0.0, 1.0);
        let p = u * u * u * (10.0 - 15.0 * u + 6.0 * u * u);
        s.push_str(&format!("{t},{},{}\n", 1.0 + 40.0 * p, 2.0 - 15.0 * p));
    }
    s
}

/// A full circle of radius 10 (both dims closed), m rows over 3 s.
fn circle_csv(m: usize) -> String {
    let mut s = String::from("t,x,y\n");
    for j in 0..m {
        let a = std::f64::consts::TAU * j as f64 / (m - 1) as f64;
        s.push_str(&format!(
            "{},{},{}\n",
            3.0 * j as f64 / (m - 1) as f64,
            10.0 * a.cos(),
            10.0 * a.sin()
        ));
    }
    s
}

/// The keys of one `vap dmp --json` object, and its types.
fn check_object(v: &Value, weights: usize, samples: usize, extra: &[&str]) {
    let obj = v
        .as_object()
        .unwrap_or_else(|| panic!("not an object: {v}"));
    let mut keys: Vec<&str> = obj.keys().map(String::as_str).collect();
    keys.sort_unstable();
    let mut want = vec![
        "weights",
        "fit",
        "error",
        "dims",
        "samples",
        "duration_secs",
        "unscaled_dims",
        "alpha_y",
        "beta_y",
        "alpha_x",
        "overlap",
        "manipulability",
    ];
    want.extend_from_slice(extra);
    want.sort_unstable();
    assert_eq!(keys, want, "{v}");
    assert_eq!(v["weights"].as_u64(), Some(weights as u64), "{v}");
    assert!(
        v["fit"] == "acceleration" || v["fit"] == "trajectory",
        "{v}"
    );
    assert_eq!(v["samples"].as_u64(), Some(samples as u64), "{v}");
    let e = v["error"].as_object().unwrap();
    let mut ek: Vec<&str> = e.keys().map(String::as_str).collect();
    ek.sort_unstable();
    assert_eq!(ek, ["l2", "max", "rmse"], "{v}");
    let (l2, rmse, max) = (
        num(&v["error"]["l2"]),
        num(&v["error"]["rmse"]),
        num(&v["error"]["max"]),
    );
    assert!(0.0 <= rmse && rmse <= max && max <= l2, "{v}");
    assert!(v["unscaled_dims"].is_array(), "{v}");
    assert!(num(&v["manipulability"]) >= 1.0, "{v}");
}

#[test]
fn dmp_json_reproduces_a_reach_with_the_spec_keys() {
    let dir = tmp("reach");
    let f = write(&dir, "reach.csv", reach_csv(401));
    let v = vap_json(&["dmp", &f, "--weights", "20", "--json"]);
    check_object(&v, 20, 401, &[]);
    assert_eq!(v["dims"], serde_json::json!(["x", "y"]));
    assert_eq!(v["unscaled_dims"], serde_json::json!([]));
    assert_eq!(num(&v["duration_secs"]), 2.0);
    assert_eq!(num(&v["alpha_y"]), 25.0);
    assert_eq!(num(&v["beta_y"]), 6.25);
    assert!((num(&v["alpha_x"]) - 100f64.ln()).abs() < 1e-12);
    // The extent is 40: a DMP of 20 weights reproduces the reach within 1e-4 of it (measured
    // 8.6e-4, 2e-5 of the extent).
    assert!(num(&v["error"]["rmse"]) < 0.004, "{v}");
}

#[test]
fn several_weights_give_an_array_in_order_with_falling_error() {
    let dir = tmp("weights");
    let f = write(&dir, "reach.csv", reach_csv(401));
    let v = vap_json(&["dmp", &f, "--weights", "3,6,12,24", "--json"]);
    let rows = v.as_array().unwrap();
    assert_eq!(rows.len(), 4);
    let mut last = f64::INFINITY;
    for (row, k) in rows.iter().zip([3, 6, 12, 24]) {
        check_object(row, k, 401, &["file", "demo"]);
        let rmse = num(&row["error"]["rmse"]);
        assert!(rmse < last, "K = {k}: rmse {rmse} not below {last}");
        last = rmse;
    }
    // A range works too.
    let v = vap_json(&["dmp", &f, "--weights", "2..=4", "--json"]);
    let ks: Vec<u64> = v
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["weights"].as_u64().unwrap())
        .collect();
    assert_eq!(ks, [2, 3, 4]);
}

#[test]
fn several_files_give_an_array_with_file_and_demo() {
    let dir = tmp("files");
    let a = write(&dir, "a.csv", reach_csv(101));
    let b = write(&dir, "b.csv", circle_csv(300));
    let v = vap_json(&["dmp", &a, &b, "--weights", "10", "--json"]);
    let rows = v.as_array().unwrap();
    assert_eq!(rows.len(), 2);
    check_object(&rows[0], 10, 101, &["file", "demo"]);
    check_object(&rows[1], 10, 300, &["file", "demo"]);
    assert_eq!(rows[0]["file"].as_str(), Some(a.as_str()));
    assert_eq!(rows[1]["file"].as_str(), Some(b.as_str()));
    assert_eq!(rows[1]["demo"].as_u64(), Some(1));
    // The circle ends where it starts in both dims: both are reported unscaled.
    assert_eq!(rows[1]["unscaled_dims"], serde_json::json!([0, 1]));
    // 10 weights for a whole turn: within 1 % of the extent (20).
    assert!(num(&rows[1]["error"]["rmse"]) < 0.2, "{}", rows[1]);
}

#[test]
fn text_summary_without_json() {
    let dir = tmp("text");
    let f = write(&dir, "circle.csv", circle_csv(200));
    let out = vap(&["dmp", &f, "--weights", "5,10"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = String::from_utf8(out.stdout).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert!(lines[0].starts_with(&format!("{f} (demo 1, ")), "{text}");
    assert!(
        lines[0].contains("200 samples × 2 dims (x, y), 3 s"),
        "{text}"
    );
    assert!(lines[1].contains("α_y = 25, β_y = 6.25"), "{text}");
    assert!(
        lines[1].ends_with("closed dims (forcing not scaled by g − y₀): x, y"),
        "{text}"
    );
    assert!(
        lines[2]
            .split_whitespace()
            .eq(["weights", "l2", "rmse", "max", "μ"]),
        "{text}"
    );
    assert!(lines[3].trim_start().starts_with("5 "), "{text}");
    assert!(lines[4].trim_start().starts_with("10 "), "{text}");
    assert_eq!(lines.len(), 5, "{text}");
}

#[test]
fn bad_files_are_refused_with_one_line() {
    let dir = tmp("bad_files");
    let missing = dir.join("missing.csv").to_str().unwrap().to_string();
    assert_fails(
        &["dmp", &missing, "--weights", "5", "--json"],
        &missing,
        "cannot read",
    );
    let bad = write(&dir, "bad.csv", "t,x\n0,1\n1,oops\n2,3\n");
    assert_fails(&["dmp", &bad, "--weights", "2"], &bad, "line 3, column 2");
    let nan = write(&dir, "nan.csv", "t,x\n0,1\n1,NaN\n2,3\n");
    assert_fails(&["dmp", &nan, "--weights", "2"], &nan, "finite");
    // More weights than samples.
    let short = write(&dir, "short.csv", reach_csv(10));
    assert_fails(
        &["dmp", &short, "--weights", "50", "--json"],
        &short,
        "50 DMP weights need at least 50 samples, got 10",
    );
    // A demonstration the file does not hold.
    assert_fails(
        &["dmp", &short, "--weights", "3", "--demo", "2"],
        &short,
        "no demonstration 2",
    );
    // One bad file among good ones fails the command and prints nothing.
    let good = write(&dir, "good.csv", reach_csv(50));
    assert_fails(
        &["dmp", &good, &bad, "--weights", "3", "--json"],
        &bad,
        "line 3",
    );
}

#[test]
fn bad_weights_are_usage_errors() {
    let dir = tmp("bad_weights");
    let f = write(&dir, "reach.csv", reach_csv(50));
    assert_usage_error(&["dmp", &f], "--weights");
    assert_usage_error(
        &["dmp", &f, "--weights", "0"],
        "weights must be from 1 to 1000, got 0",
    );
    assert_usage_error(
        &["dmp", &f, "--weights", "1001"],
        "weights must be from 1 to 1000",
    );
    assert_usage_error(&["dmp", &f, "--weights", "-4"], "weights");
    assert_usage_error(&["dmp", &f, "--weights", "2.5"], "whole number");
    assert_usage_error(&["dmp", &f, "--weights", "5..5"], "empty");
    assert_usage_error(&["dmp", &f, "--weights", "3", "--demo", "0"], "demo");
    assert_usage_error(
        &["dmp", &f, "--weights", "3", "--demo", "2", "--all-demos"],
        "--all-demos",
    );
    assert_usage_error(&["dmp", "--weights", "3"], "FILE");
}

#[test]
fn manipulability_of_the_dmp_forcing_basis() {
    let v = vap_json(&[
        "manipulability",
        "--basis",
        "dmp",
        "--order",
        "20",
        "--json",
    ]);
    assert_eq!(v.as_object().unwrap().keys().collect::<Vec<_>>(), ["mu"]);
    let mu20 = num(&v["mu"]);
    let v = vap_json(&[
        "manipulability",
        "--basis",
        "dmp",
        "--order",
        "1,5,50",
        "--json",
    ]);
    let rows = v.as_array().unwrap();
    let mus: Vec<f64> = rows.iter().map(|r| num(&r["mu"])).collect();
    assert_eq!(rows[2]["order"].as_u64(), Some(50));
    assert!((mus[0] - 1.0).abs() < 1e-12, "{mus:?}");
    assert!(mus[1] < mu20 && mu20 < mus[2], "{mus:?} vs {mu20}");
    // δ belongs to N-Bernstein only.
    assert_usage_error(
        &[
            "manipulability",
            "--basis",
            "dmp",
            "--order",
            "5",
            "--delta",
            "3",
        ],
        "--delta applies only to --basis nbernstein",
    );
    // Fewer samples than weights: the order is named, status 1.
    let out = vap(&[
        "manipulability",
        "--basis",
        "dmp",
        "--order",
        "20",
        "--samples",
        "10",
    ]);
    assert_eq!(out.status.code(), Some(1));
    assert_eq!(
        stderr(&out),
        "vap: --order 20: 20 DMP weights need at least 20 samples, got 10: ask for at most 10 weights\n"
    );
    let out = vap(&["manipulability", "--basis", "dmp", "--order", "3"]);
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.starts_with("basis dmp, m = 1000 uniform samples\n"),
        "{text}"
    );
    // dmp is not a basis of the encoder.
    assert_usage_error(&["encode", "x.csv", "--basis", "dmp"], "dmp");
}

#[test]
fn the_trajectory_fit_is_the_same_dmp_with_a_smaller_error() {
    let dir = tmp("dmp-trajectory");
    let path = write(&dir, "reach.csv", reach_csv(300));
    let acc = vap_json(&["dmp", &path, "--weights", "9", "--json"]);
    let traj = vap_json(&[
        "dmp",
        &path,
        "--weights",
        "9",
        "--fit",
        "trajectory",
        "--json",
    ]);
    assert_eq!(acc["fit"], "acceleration");
    assert_eq!(traj["fit"], "trajectory");
    for key in ["unscaled_dims", "alpha_y", "manipulability", "samples"] {
        assert_eq!(acc[key], traj[key], "{key}");
    }
    assert!(
        num(&traj["error"]["rmse"]) < num(&acc["error"]["rmse"]),
        "{acc} vs {traj}"
    );
    let text = stdout(&vap(&[
        "dmp",
        &path,
        "--weights",
        "9",
        "--fit",
        "trajectory",
    ]));
    assert!(
        text.contains("weights fitted to the rolled-out positions"),
        "{text}"
    );
}
