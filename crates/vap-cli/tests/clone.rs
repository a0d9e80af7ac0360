//! `vap clone` end to end (docs/method.md §7, §12, §13): the VAP document it prints, exact endpoints,
//! the identity clone, the ramp formula, a set cloned to one common source and sink, and the
//! error contract.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::float_cmp)]

mod common;

use std::path::Path;

use serde_json::Value;

use common::{tmp, vap, vap_json, vap_ok};

/// A bundled example written as CSV.
fn example(dir: &Path, name: &str) -> String {
    let path = dir.join(format!("{name}.csv"));
    let out = vap(&["example", name, "--out", path.to_str().unwrap()]);
    assert!(out.status.success());
    path.to_str().unwrap().to_owned()
}

fn points(v: &Value) -> Vec<Vec<f64>> {
    serde_json::from_value(v["points"].clone()).unwrap()
}

#[test]
fn clone_document_starts_at_source_and_ends_exactly_at_new_sink() {
    let dir = tmp("document");
    let file = example(&dir, "sharp-turn");
    let enc = vap_json(&["encode", &file, "--order", "12", "--delta", "50", "--json"]);
    let doc = vap_json(&[
        "clone", &file, "--order", "12", "--delta", "50", "--sink", "90,120", "--method", "cosine",
        "--json",
    ]);
    assert_eq!(doc["format"], "vap-document");
    assert_eq!(doc["version"], 1);
    assert_eq!(doc["basis"]["kind"], "nbernstein");
    assert_eq!(doc["basis"]["delta"], 50.0);
    let (p0, p) = (points(&enc), points(&doc));
    assert_eq!(p.len(), 13);
    assert_eq!(p[0], p0[0], "the source stays put");
    assert_eq!(p[12], vec![90.0, 120.0], "ends exactly at the new sink");
    assert_eq!(doc["clone"]["method"], "cosine");
    assert_eq!(
        serde_json::from_value::<Vec<f64>>(doc["clone"]["original_sink"].clone()).unwrap(),
        p0[12]
    );
    // The sink moved away from the source on the same side in both dims: rows scale exactly.
    assert!(doc["clone"]["loss"].as_f64().unwrap() < 1e-12);
    for i in 0..2 {
        let lambda = (p[12][i] - p[0][i]) / (p0[12][i] - p0[0][i]);
        for k in 0..13 {
            let want = p0[0][i] + lambda * (p0[k][i] - p0[0][i]);
            assert!((p[k][i] - want).abs() < 1e-9 * (1.0 + want.abs()));
        }
    }
    // The decoded trajectory runs from the source to the new sink, at the samples' times.
    let traj: Vec<Vec<f64>> =
        serde_json::from_value(doc["trajectory"]["positions"].clone()).unwrap();
    let t: Vec<f64> = serde_json::from_value(doc["trajectory"]["t"].clone()).unwrap();
    assert_eq!(traj.len(), enc["samples"].as_u64().unwrap() as usize);
    assert_eq!(t.len(), traj.len());
    for i in 0..2 {
        assert!((traj[0][i] - p[0][i]).abs() < 1e-9);
        assert!((traj[traj.len() - 1][i] - p[12][i]).abs() < 1e-9);
    }
    assert!(
        doc["demonstration"]["t"].is_array(),
        "the original samples travel along"
    );

    // The document is a valid input: re-encoding it reads its samples back.
    let path = dir.join("clone.json");
    std::fs::write(&path, serde_json::to_string(&doc).unwrap()).unwrap();
    let again = vap_json(&[
        "encode",
        path.to_str().unwrap(),
        "--order",
        "12",
        "--delta",
        "50",
        "--json",
    ]);
    assert_eq!(again["samples"], enc["samples"]);
}

#[test]
fn cloning_to_the_same_sink_is_the_identity_and_ramp_follows_its_formula() {
    let dir = tmp("identity");
    let file = example(&dir, "reach");
    let enc = vap_json(&["encode", &file, "--order", "8", "--json"]);
    let p0 = points(&enc);
    let sink = format!("{},{}", p0[8][0], p0[8][1]);
    let same = vap_json(&["clone", &file, "--order", "8", "--sink", &sink, "--json"]);
    for (a, b) in points(&same).iter().zip(&p0) {
        for i in 0..2 {
            assert!((a[i] - b[i]).abs() < 1e-12 * (1.0 + b[i].abs()));
        }
    }
    assert!(same["clone"]["loss"].as_f64().unwrap() < 1e-12);

    let ramp = vap_json(&[
        "clone", &file, "--order", "8", "--sink", "-3,7", "--method", "ramp", "--json",
    ]);
    assert_eq!(ramp["clone"]["method"], "ramp");
    let pr = points(&ramp);
    let shift = [-3.0 - p0[8][0], 7.0 - p0[8][1]];
    for k in 0..9 {
        for i in 0..2 {
            let want = p0[k][i] + (k as f64 / 8.0) * shift[i];
            assert!(
                (pr[k][i] - want).abs() < 1e-9 * (1.0 + want.abs()),
                "k {k} dim {i}"
            );
        }
    }
}

#[test]
fn a_set_goes_to_one_common_source_and_sink() {
    let dir = tmp("set");
    let a = example(&dir, "reach");
    let b = example(&dir, "passage");
    let enc = vap_json(&["encode", &a, &b, "--order", "10", "--json"]);
    let docs = vap_json(&["clone", &a, &b, "--order", "10", "--sink", "5,5", "--json"]);
    let docs = docs.as_array().unwrap();
    assert_eq!(docs.len(), 2);
    let sources: Vec<Vec<f64>> = enc
        .as_array()
        .unwrap()
        .iter()
        .map(|e| points(e)[0].clone())
        .collect();
    let mean = [
        f64::midpoint(sources[0][0], sources[1][0]),
        f64::midpoint(sources[0][1], sources[1][1]),
    ];
    for doc in docs {
        let p = points(doc);
        for i in 0..2 {
            assert!((p[0][i] - mean[i]).abs() < 1e-12 * (1.0 + mean[i].abs()));
        }
        assert_eq!(p[10], vec![5.0, 5.0]);
    }
    // An explicit source is used exactly.
    let docs = vap_json(&[
        "clone", &a, &b, "--order", "10", "--sink", "5,5", "--source", "-1,2", "--json",
    ]);
    for doc in docs.as_array().unwrap() {
        assert_eq!(points(doc)[0], vec![-1.0, 2.0]);
    }
}

#[test]
fn the_default_clone_keeps_the_shape_exactly() {
    let dir = tmp("shape");
    let file = example(&dir, "sharp-turn");
    let enc = vap_json(&["encode", &file, "--order", "12", "--delta", "50", "--json"]);
    let doc = vap_json(&[
        "clone", &file, "--order", "12", "--delta", "50", "--sink", "-40,130", "--json",
    ]);
    assert_eq!(doc["clone"]["method"], "shape");
    let (p0, p) = (points(&enc), points(&doc));
    assert_eq!(p[0], p0[0]);
    assert_eq!(p[12], vec![-40.0, 130.0]);
    // An open movement: every distance between points scales by one factor.
    let dist = |q: &[Vec<f64>], i: usize, j: usize| {
        ((q[i][0] - q[j][0]).powi(2) + (q[i][1] - q[j][1]).powi(2)).sqrt()
    };
    let s = dist(&p, 0, 12) / dist(&p0, 0, 12);
    for i in 0..13 {
        for j in 0..i {
            let want = s * dist(&p0, i, j);
            assert!(
                (dist(&p, i, j) - want).abs() < 1e-9 * (1.0 + want),
                "{i}, {j}"
            );
        }
    }
}

#[test]
fn a_sink_across_the_source_is_reported_with_its_loss() {
    let dir = tmp("across");
    let file = example(&dir, "reach");
    let out = vap(&[
        "clone", &file, "--order", "8", "--sink", "-50,-50", "--method", "cosine",
    ]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("cosine loss"), "{text}");
    assert!(text.contains("ramp used there"), "{text}");
    let doc = vap_json(&[
        "clone", &file, "--order", "8", "--sink", "-50,-50", "--method", "cosine", "--json",
    ]);
    assert!(doc["clone"]["loss"].as_f64().unwrap() > 0.0);
    assert_eq!(doc["clone"]["fallback_dims"], serde_json::json!([0, 1]));
    assert_eq!(points(&doc)[8], vec![-50.0, -50.0]);
}

#[test]
fn bad_sinks_are_refused_with_the_reason() {
    let dir = tmp("bad");
    let file = example(&dir, "reach");
    let out = vap(&["clone", &file, "--sink", "1,2,3"]);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8(out.stderr).unwrap();
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains(&file) && err.contains("3 coordinates") && err.contains("2 dims"),
        "{err}"
    );

    let out = vap(&["clone", &file, "--sink", "1,nan"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        String::from_utf8(out.stderr)
            .unwrap()
            .contains("coordinate 2")
    );

    let out = vap(&["clone", &file]);
    assert_eq!(out.status.code(), Some(2), "--sink is required");

    let missing = dir.join("missing.csv");
    let out = vap(&["clone", missing.to_str().unwrap(), "--sink", "1,2"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(
        String::from_utf8(out.stderr)
            .unwrap()
            .contains("missing.csv")
    );
}

#[test]
fn a_clone_of_thirty_thousand_samples_reads_back() {
    // Compact JSON on one line of about 4.7 MB: vap reads its own documents back whatever
    // their line length (they are bounded by size and nesting).
    let dir = tmp("long-line");
    let file = common::write(
        &dir,
        "long.csv",
        common::csv(3, 30_000, |c, t| (t * (c + 1) as f64).sin()),
    );
    let out = vap_ok(&["clone", &file, "--order", "8", "--sink", "1,2,3", "--json"]);
    assert!(
        out.len() > 4_000_000 && out.lines().count() == 1,
        "{}",
        out.len()
    );
    let doc_path = common::write(&dir, "clone.json", &out);
    let enc = vap_json(&["encode", &doc_path, "--order", "8", "--json"]);
    assert_eq!(enc["samples"], 30_000);
    let again = vap_json(&[
        "clone", &doc_path, "--order", "8", "--sink", "0,0,0", "--json",
    ]);
    assert_eq!(again["format"], "vap-document");
}
