//! `vap curvature` end to end: κ of a circle is 1/r (raw and encoded), of a line 0; energy and
//! path length of the samples follow their formulas; 1-D data is a clear error.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::float_cmp)]

mod common;

use std::path::Path;

use serde_json::Value;

use common::{tmp, vap, vap_json_any_stderr};

fn csv(
    dir: &Path,
    name: &str,
    rows: impl Iterator<Item = (f64, Vec<f64>)>,
    header: &str,
) -> String {
    let mut text = format!("{header}\n");
    for (t, p) in rows {
        let cols: Vec<String> = p.iter().map(|v| format!("{v:.17e}")).collect();
        text.push_str(&format!("{t},{}\n", cols.join(",")));
    }
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path.to_str().unwrap().to_owned()
}

fn series(v: &Value, which: &str) -> Vec<f64> {
    v["kappa"][which]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap_or(f64::INFINITY))
        .collect()
}

#[test]
fn a_circle_has_curvature_one_over_its_radius_raw_and_encoded() {
    let dir = tmp("circle");
    let r = 2.5;
    let m = 400;
    // Three quarters of a circle at uneven speed (time is not arc length).
    let file = csv(
        &dir,
        "arc.csv",
        (0..m).map(|j| {
            let u = j as f64 / (m - 1) as f64;
            let a = 1.5 * std::f64::consts::PI * (u + 0.2 * u * u) / 1.2;
            (u * 3.0, vec![r * a.cos(), r * a.sin()])
        }),
        "t,x,y",
    );
    let v = vap_json_any_stderr(&["curvature", &file, "--order", "20", "--json"]);
    let (raw, enc) = (series(&v, "raw"), series(&v, "encoded"));
    assert_eq!(raw.len(), m);
    assert_eq!(v["t"].as_array().unwrap().len(), m);
    for k in &raw {
        assert!((k - 1.0 / r).abs() < 2e-3, "raw κ {k}");
    }
    // The encoding's κ inside (the ends of a polynomial fit bend the most).
    for k in &enc[m / 10..m - m / 10] {
        assert!((k - 1.0 / r).abs() < 1e-2, "encoded κ {k}");
    }
    let max_raw = v["max_curvature"]["raw"].as_f64().unwrap();
    assert!((max_raw - raw.iter().copied().fold(0.0, f64::max)).abs() < 1e-15);
    // Path length of the samples: the chord sum of 3/4 of the circumference.
    let path = v["path_length"]["raw"].as_f64().unwrap();
    assert!(
        (path - 1.5 * std::f64::consts::PI * r).abs() < 1e-3,
        "{path}"
    );
}

#[test]
fn a_line_is_straight_and_its_energy_follows_the_formula() {
    let dir = tmp("line");
    let m = 101;
    let file = csv(
        &dir,
        "line.csv",
        (0..m).map(|j| (j as f64 * 0.01, vec![j as f64, 2.0 * j as f64])),
        "t,x,y",
    );
    let v = vap_json_any_stderr(&["curvature", &file, "--order", "6", "--json"]);
    for k in series(&v, "raw").into_iter().chain(series(&v, "encoded")) {
        assert!(k.abs() < 1e-6, "κ {k}");
    }
    // ½ Σ ‖Δ‖² = ½ · 100 · 5.
    assert!((v["energy"]["raw"].as_f64().unwrap() - 250.0).abs() < 1e-9);
    assert!((v["energy"]["encoded"].as_f64().unwrap() - 250.0).abs() < 1e-6);
    let summary = vap_json_any_stderr(&[
        "curvature",
        &file,
        &file,
        "--order",
        "6",
        "--json",
        "--no-series",
    ]);
    let rows = summary.as_array().unwrap();
    assert_eq!(rows.len(), 2);
    assert!(rows[0]["kappa"].is_null() && rows[0]["file"].is_string());
}

#[test]
fn one_dimensional_data_is_refused_with_the_reason() {
    let dir = tmp("one-d");
    let file = csv(
        &dir,
        "x.csv",
        (0..50).map(|j| (j as f64, vec![j as f64])),
        "t,x",
    );
    let out = vap(&["curvature", &file, "--order", "5"]);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8(out.stderr).unwrap();
    assert_eq!(err.lines().count(), 1);
    assert!(
        err.contains("x.csv") && err.contains("2 dimensions"),
        "{err}"
    );
}
