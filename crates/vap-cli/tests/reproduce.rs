//! `vap reproduce` end to end on two LASA shapes: the files it writes, well-formed SVG, and
//! numbers that agree with `vap encode`, `vap dmp` and `vap manipulability` run on their own —
//! the report is made of the same computations a user can repeat one by one.
//!
//! The data set is fetched into the cache of `vap_io::lasa::cache` if needed (never committed);
//! if it can be neither found nor downloaded the test fails and says why.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::float_cmp)]

mod common;

use std::path::Path;

use serde_json::Value;

use common::{lasa_dataset, median, vap, vap_json_any_stderr};

#[test]
fn reproduce_writes_a_report_whose_numbers_the_other_commands_confirm() {
    let sharpc = lasa_dataset().join("Sharpc.mat");
    let out_dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("vap-reproduce");
    let _ = std::fs::remove_dir_all(&out_dir);
    let out = vap(&[
        "reproduce",
        "--shapes",
        "Sharpc,Angle",
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    let stdout = String::from_utf8(out.stdout).unwrap();
    assert!(
        stdout.contains("REPORT.md") && stdout.contains("n = 20"),
        "{stdout}"
    );

    for fig in [
        "fig_sharp_turn.svg",
        "fig_error_vs_dmp.svg",
        "fig_manipulability.svg",
        "fig_delta_curves.svg",
    ] {
        let svg = std::fs::read_to_string(out_dir.join(fig)).unwrap();
        assert!(
            svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"),
            "{fig}"
        );
        assert!(svg.matches("<polyline").count() > 10, "{fig} has its lines");
    }
    let report = std::fs::read_to_string(out_dir.join("REPORT.md")).unwrap();
    for needle in [
        "## Headline",
        "## The paper's claims, on LASA",
        "| Sharpc |",
        "| Angle |",
        "fig_manipulability.svg",
        "## Against the strongest fair baselines",
        "## VAP excursions",
        "## The optimisation, read honestly",
        "## Attention timing: uniform vs warped",
        "## Periodic movements",
        "## Orientations",
        "| figure-eight | 15 |",
        "## Cloning: 24 sink moves",
        "| passage (example) |",
        "**Against a ProMP-style RBF basis",
    ] {
        assert!(report.contains(needle), "REPORT.md lacks {needle:?}");
    }
    let r: Value =
        serde_json::from_slice(&std::fs::read(out_dir.join("results.json")).unwrap()).unwrap();
    assert_eq!(r["demos"].as_array().unwrap().len(), 14);
    assert_eq!(r["orders"], serde_json::json!([10, 20, 30]));

    // The Sharpc medians at n = 20 are what `vap encode` and `vap dmp` give on their own.
    let shapes = r["shapes"].as_array().unwrap();
    let sharpc_row = shapes.iter().find(|s| s[0] == "Sharpc").unwrap();
    let m20 = &sharpc_row[1][1];
    let path = sharpc.to_str().unwrap();
    let rmse_of = |v: &Value| -> f64 {
        median(
            v.as_array()
                .unwrap()
                .iter()
                .map(|o| o["error"]["rmse"].as_f64().unwrap())
                .collect(),
        )
    };
    let nb = vap_json_any_stderr(&["encode", path, "--all-demos", "--order", "20", "--json"]);
    // `vap encode` searches the file's seven demos as a batch (one shared δ grid), the report
    // each alone: the same result to rounding.
    let (report_nb, encode_nb) = (m20["nbernstein"].as_f64().unwrap(), rmse_of(&nb));
    assert!(
        (report_nb / encode_nb - 1.0).abs() < 1e-9,
        "report {report_nb}, vap encode {encode_nb}"
    );
    let b = vap_json_any_stderr(&[
        "encode",
        path,
        "--all-demos",
        "--order",
        "20",
        "--basis",
        "bernstein",
        "--json",
    ]);
    assert_eq!(m20["bernstein"].as_f64().unwrap(), rmse_of(&b));
    let dmp = vap_json_any_stderr(&["dmp", path, "--all-demos", "--weights", "19", "--json"]);
    assert_eq!(m20["dmp_equal"].as_f64().unwrap(), rmse_of(&dmp));
    let traj = vap_json_any_stderr(&[
        "dmp",
        path,
        "--all-demos",
        "--weights",
        "19",
        "--fit",
        "trajectory",
        "--json",
    ]);
    assert_eq!(m20["dmp_traj_equal"].as_f64().unwrap(), rmse_of(&traj));
    assert!(
        rmse_of(&traj) < rmse_of(&dmp),
        "the trajectory fit is the better DMP"
    );

    // The near fit keeps every VAP within 0.1 × extent; the free fit's may lie far off.
    for d in r["demos"].as_array().unwrap() {
        for e in d["by_order"].as_array().unwrap() {
            assert!(e["reach_near"].as_f64().unwrap() <= 0.1 + 1e-9, "{e}");
            assert!(e["near_l2_ratio"].as_f64().unwrap() >= 1.0 - 1e-9, "{e}");
        }
    }
    // The clones: 8 moves each of the two shapes and of the passage example; the shape clone
    // keeps every curve point within 0.25 × extent and both ends exact.
    let rows = r["clones"]["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 3);
    for row in rows {
        assert_eq!(row["shape_exact"], 8, "{row}");
        for m in row["shape_moved"].as_array().unwrap() {
            let m = m.as_f64().unwrap();
            assert!((0.05 - 1e-9..=0.25).contains(&m), "{row}");
        }
    }
    // The optimisation: one row per shape, the optimiser never ends above its start (the
    // objective falls; max κ of all samples with it on these sets).
    let opt = r["optimisation"]["rows"].as_array().unwrap();
    assert_eq!(opt.len(), 2);
    for o in opt {
        let k = &o["all"];
        assert!(
            k["optimum"].as_f64().unwrap() <= k["start"].as_f64().unwrap(),
            "{o}"
        );
    }

    // μ at n = 20 as `vap manipulability` reports it.
    let row = r["manipulability"]
        .as_array()
        .unwrap()
        .iter()
        .find(|m| m["order"] == 20)
        .unwrap()
        .clone();
    let mu = vap_json_any_stderr(&[
        "manipulability",
        "--basis",
        "bernstein",
        "--order",
        "20",
        "--json",
    ]);
    assert_eq!(row["bernstein"], mu["mu"]);
    let mu = vap_json_any_stderr(&[
        "manipulability",
        "--basis",
        "dmp",
        "--order",
        "20",
        "--json",
    ]);
    assert_eq!(row["dmp"], mu["mu"]);

    // The headline is computed from the per-demonstration errors.
    let h20 = &r["headline"][1];
    assert_eq!(h20["order"], 20);
    let demos = r["demos"].as_array().unwrap();
    let want = median(
        demos
            .iter()
            .map(|d| {
                let e = &d["by_order"][1];
                100.0 * (1.0 - e["nbernstein"].as_f64().unwrap() / e["bernstein"].as_f64().unwrap())
            })
            .collect(),
    );
    assert!((h20["vs_bernstein_pct"].as_f64().unwrap() - want).abs() < 1e-9);
}

#[test]
fn unknown_shapes_and_empty_folders_are_refused() {
    let out = vap(&[
        "reproduce",
        "--shapes",
        "Sharpc,NoSuchShape",
        "--out",
        "/dev/null/x",
    ]);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(err.contains("NoSuchShape"), "{err}");

    let empty = Path::new(env!("CARGO_TARGET_TMPDIR")).join("vap-reproduce-empty");
    std::fs::create_dir_all(&empty).unwrap();
    let out = vap(&[
        "reproduce",
        "--data",
        empty.to_str().unwrap(),
        "--out",
        "/dev/null/x",
    ]);
    assert_eq!(out.status.code(), Some(1));
    assert!(
        String::from_utf8(out.stderr)
            .unwrap()
            .contains("no demonstrations")
    );
}
