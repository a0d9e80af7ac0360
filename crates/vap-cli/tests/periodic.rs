//! `vap encode --periodic` and `vap decode` of a periodic document end to end (docs/method.md
//! §17): the JSON, the estimated period, decoding over any span with the wrap continuous, and
//! the refusals.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::float_cmp)]

mod common;

use common::{parse_csv, stderr, tmp, vap, vap_json, vap_ok, write};

fn example(dir: &std::path::Path, name: &str) -> String {
    let path = dir.join(format!("{name}.csv"));
    let out = vap(&["example", name, "--out", path.to_str().unwrap()]);
    assert!(out.status.success(), "{}", stderr(&out));
    path.to_str().unwrap().to_owned()
}

#[test]
fn a_loop_encodes_as_a_closed_polygon_that_decodes_continuously_over_any_span() {
    let dir = tmp("loop");
    let file = example(&dir, "figure-eight");
    let v = vap_json(&["encode", &file, "--periodic", "--order", "15", "--json"]);
    assert_eq!(v["basis"], "periodic");
    assert_eq!(v["order"], 15);
    assert_eq!(
        v["points"].as_array().unwrap().len(),
        15,
        "n points, no separate sink"
    );
    assert_eq!(v["period"], "whole");
    assert_eq!(v["period_secs"], 2.0);
    assert!(v["delta_auto"].as_bool().unwrap());
    // Better than the open fit with as many points.
    let open = vap_json(&["encode", &file, "--order", "14", "--json"]);
    assert!(v["error"]["rmse"].as_f64().unwrap() < open["error"]["rmse"].as_f64().unwrap());

    let doc = vap_ok(&["encode", &file, "--periodic", "--order", "15", "--document"]);
    let path = write(&dir, "eight.json", &doc);
    // Three periods at 50 Hz: each period's samples are the first period's, with velocity and
    // acceleration, to rounding.
    let (header, rows) = parse_csv(&vap_ok(&[
        "decode",
        &path,
        "--rate",
        "50",
        "--until",
        "6",
        "--derivatives",
        "2",
    ]));
    assert_eq!(header, ["t", "x", "y", "x_vel", "y_vel", "x_acc", "y_acc"]);
    assert_eq!(rows.len(), 301);
    for (j, first) in rows.iter().take(100).enumerate() {
        for k in [100, 200] {
            for (c, (&a, &b)) in first.iter().zip(&rows[j + k]).enumerate().skip(1) {
                assert!(
                    (a - b).abs() <= 1e-9 * (1.0 + a.abs()),
                    "row {j} col {c}: {a} vs {b}"
                );
            }
        }
    }
    // Any times, before the start too.
    let times = write(&dir, "times.txt", "t\n-2\n0\n4\n");
    let (_, at) = parse_csv(&vap_ok(&["decode", &path, "--times", &times]));
    assert!((at[0][1] - at[1][1]).abs() < 1e-9 && (at[2][2] - at[1][2]).abs() < 1e-9);
}

#[test]
fn the_period_of_several_cycles_is_estimated() {
    let dir = tmp("estimate");
    let file = example(&dir, "suture-loops");
    let v = vap_json(&[
        "encode",
        &file,
        "--periodic",
        "--period",
        "auto",
        "--order",
        "15",
        "--json",
    ]);
    assert_eq!(v["period"], "estimated");
    let p = v["period_secs"].as_f64().unwrap();
    assert!((p - 2.0).abs() < 2e-3, "{p}");
    assert!((v["cycles"].as_f64().unwrap() - 3.0).abs() < 0.01);
    // Fitting all three cycles to one: the error of tremor, not of misaligned cycles.
    assert!(v["error"]["rmse"].as_f64().unwrap() < 0.3, "{}", v["error"]);
    // Given, the same.
    let given = vap_json(&[
        "encode",
        &file,
        "--periodic",
        "--period",
        "2",
        "--order",
        "15",
        "--json",
    ]);
    assert_eq!(given["period"], "given");
    assert!(
        (given["error"]["rmse"].as_f64().unwrap() - v["error"]["rmse"].as_f64().unwrap()).abs()
            < 0.01
    );
}

#[test]
fn periodic_refusals_say_what_to_do() {
    let dir = tmp("refusals");
    let file = example(&dir, "circle-loop");
    let err = stderr(&vap(&["encode", &file, "--periodic", "--fit", "near"]));
    assert!(
        err.contains("--periodic") && err.contains("--fit near"),
        "{err}"
    );
    let err = stderr(&vap(&["encode", &file, "--period", "2"]));
    assert!(err.contains("--periodic"), "{err}");
    let err = stderr(&vap(&["encode", &file, "--periodic", "--period", "auto"]));
    assert!(err.contains("found no repetition"), "{err}");
    let err = stderr(&vap(&["encode", &file, "--periodic", "--order", "2"]));
    assert!(err.contains("at least 3"), "{err}");
    // --until on an open document.
    let open = write(&dir, "open.json", vap_ok(&["encode", &file, "--document"]));
    let err = stderr(&vap(&["decode", &open, "--rate", "10", "--until", "9"]));
    assert!(err.contains("--until") && err.contains("periodic"), "{err}");
    // A periodic document without its period block.
    let doc = vap_ok(&["encode", &file, "--periodic", "--order", "9", "--document"]);
    let mut v: serde_json::Value = serde_json::from_str(&doc).unwrap();
    v.as_object_mut().unwrap().remove("periodic");
    let bad = write(&dir, "bad.json", v.to_string());
    let err = stderr(&vap(&["decode", &bad]));
    assert!(err.contains("needs a \"periodic\" block"), "{err}");
    // A rate and a span too large to count: refused with the count, no overflow.
    let good = write(&dir, "loop.json", &doc);
    let out = vap(&["decode", &good, "--rate", "1e300", "--until", "1e300"]);
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    let err = stderr(&out);
    assert!(
        err.contains("--rate") && err.contains("at most 2000000"),
        "{err}"
    );
}
