//! `vap features` end to end: the JSON and CSV shapes, the embeddings, the error contract (exit
//! status 1 and one stderr line `vap: <file>: <problem>`, 2 for usage errors) and 1-D input.
//!
//! Every test writes its inputs under its own folder of `CARGO_TARGET_TMPDIR`.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use std::path::Path;

use common::{assert_fails, assert_usage_error, csv_named, tmp, vap_json, vap_ok, write};

/// A loop-de-loop in the plane (or its first coordinate), varied by `k`.
fn curve(k: f64) -> impl Fn(usize, f64) -> f64 {
    move |c, t| {
        if c == 0 {
            10.0 * t + 3.0 * (k * t).sin()
        } else {
            5.0 * (k * t).cos() + t * t
        }
    }
}

#[test]
fn json_has_the_names_once_and_one_row_per_demonstration() {
    let dir = tmp("json");
    let a = write(&dir, "a.csv", csv_named(&["x", "y"], 300, curve(4.0)));
    let b = write(&dir, "b.csv", csv_named(&["x", "y"], 250, curve(6.0)));
    let v = vap_json(&["features", &a, &b, "--json"]);
    let obj = v.as_object().unwrap();
    let mut keys: Vec<&str> = obj.keys().map(String::as_str).collect();
    keys.sort_unstable();
    assert_eq!(keys, ["names", "rows"], "{v}");
    let names: Vec<&str> = v["names"]
        .as_array()
        .unwrap()
        .iter()
        .map(|n| n.as_str().unwrap())
        .collect();
    // 2 dims × 32 deviation points, min and max, 8 Fourier magnitudes.
    assert_eq!(names.len(), 2 * 32 + 2 + 8);
    assert_eq!(names[0], "dev_x_0");
    assert_eq!(names[32], "dev_y_0");
    assert_eq!(
        names[64..67],
        ["log_kappa_min", "log_kappa_max", "log_kappa_fft_0"]
    );
    assert_eq!(names[73], "log_kappa_fft_7");
    let rows = v["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 2);
    for (row, file) in rows.iter().zip([&a, &b]) {
        let mut keys: Vec<&str> = row
            .as_object()
            .unwrap()
            .keys()
            .map(String::as_str)
            .collect();
        keys.sort_unstable();
        assert_eq!(keys, ["demo", "file", "values"], "{row}");
        assert_eq!(row["file"].as_str(), Some(file.as_str()));
        assert_eq!(row["demo"].as_u64(), Some(1));
        let values = row["values"].as_array().unwrap();
        assert_eq!(values.len(), names.len());
        assert!(
            values.iter().all(|x| x.as_f64().unwrap().is_finite()),
            "{row}"
        );
        // Pinned ends: the deviation is exactly 0 at both ends.
        assert_eq!(values[0].as_f64(), Some(0.0));
        assert_eq!(values[63].as_f64(), Some(0.0));
    }
    // Different curves, different features.
    assert_ne!(rows[0]["values"], rows[1]["values"]);
    // Settings change the columns.
    let v = vap_json(&[
        "features",
        &a,
        "--json",
        "--deviation-len",
        "5",
        "--fft-bins",
        "3",
        "--feature-groups",
        "deviation,kappa-spectrum",
    ]);
    let names = v["names"].as_array().unwrap();
    assert_eq!(names.len(), 2 * 5 + 3, "{v}");
    assert_eq!(names[10], "log_kappa_fft_0");
}

#[test]
fn csv_output_has_a_header_and_a_line_per_row() {
    let dir = tmp("csv");
    let a = write(
        &dir,
        "shape,one.csv",
        csv_named(&["x", "y"], 200, curve(3.0)),
    );
    let text = vap_ok(&["features", &a, "--label-from-name"]);
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 2, "{text}");
    assert!(
        lines[0].starts_with("file,demo,label,dev_x_0,"),
        "{}",
        lines[0]
    );
    assert!(lines[0].ends_with(",log_kappa_fft_7"), "{}", lines[0]);
    // The file name holds a comma: it is quoted, so the row splits into header's many fields.
    let quoted = format!("\"{a}\",1,\"shape,one\",");
    assert!(lines[1].starts_with(&quoted), "{}", lines[1]);
    let fields = lines[1][quoted.len()..].split(',').count() + 3;
    assert_eq!(fields, lines[0].split(',').count());
    let embedded = vap_ok(&["features", &a, "--embed", "pca"]);
    assert_eq!(embedded.lines().next(), Some("file,demo,x,y"), "{embedded}");
    assert_eq!(
        embedded.lines().nth(1),
        Some(format!("\"{a}\",1,0,0").as_str())
    );
}

#[test]
fn embeddings_give_one_point_per_row_with_labels() {
    let dir = tmp("embed");
    let files: Vec<String> = (0..6)
        .map(|i| {
            let name = if i < 3 {
                format!("loop{i}.csv")
            } else {
                format!("wave{i}.csv")
            };
            let k = if i < 3 {
                4.0 + 0.05 * i as f64
            } else {
                9.0 + 0.05 * i as f64
            };
            write(&dir, &name, csv_named(&["x", "y"], 300, curve(k)))
        })
        .collect();
    let mut args = vec!["features"];
    args.extend(files.iter().map(String::as_str));
    for method in ["pca", "tsne"] {
        let mut a = args.clone();
        a.extend(["--embed", method, "--json", "--label-from-name"]);
        let v = vap_json(&a);
        let points = v.as_array().unwrap();
        assert_eq!(points.len(), 6, "{method}: {v}");
        for (i, p) in points.iter().enumerate() {
            let mut keys: Vec<&str> = p.as_object().unwrap().keys().map(String::as_str).collect();
            keys.sort_unstable();
            assert_eq!(keys, ["demo", "file", "label", "x", "y"], "{p}");
            assert_eq!(p["file"].as_str(), Some(files[i].as_str()));
            let stem = Path::new(&files[i]).file_stem().unwrap().to_str().unwrap();
            assert_eq!(p["label"].as_str(), Some(stem));
            assert!(p["x"].as_f64().unwrap().is_finite() && p["y"].as_f64().unwrap().is_finite());
        }
        // Without --label-from-name there is no label.
        let mut a = args.clone();
        a.extend(["--embed", method, "--json"]);
        assert!(vap_json(&a)[0].get("label").is_none());
    }
    // t-SNE is deterministic for a seed, and the seed matters.
    let run = |seed: &str| {
        let mut a = args.clone();
        a.extend([
            "--embed",
            "tsne",
            "--json",
            "--seed",
            seed,
            "--iterations",
            "300",
        ]);
        vap_ok(&a)
    };
    assert_eq!(run("5"), run("5"));
    assert_ne!(run("5"), run("6"));
}

#[test]
fn bad_files_fail_with_one_line_each() {
    let dir = tmp("bad");
    let good = write(&dir, "good.csv", csv_named(&["x", "y"], 200, curve(3.0)));
    let bad = write(&dir, "bad.csv", "t,x,y\n0,1,2\n1,oops,3\n");
    assert_fails(&["features", &bad, "--json"], &bad, "oops");
    assert_fails(&["features", &good, &bad, "--embed", "pca"], &bad, "oops");
    let missing = dir.join("missing.csv").to_str().unwrap().to_string();
    assert_fails(&["features", &missing], &missing, "cannot read");
    // Too few samples for the order: the core's message, prefixed with the file.
    let short = write(&dir, "short.csv", csv_named(&["x", "y"], 10, curve(3.0)));
    assert_fails(
        &["features", &short],
        &short,
        "order 20 needs at least 21 samples",
    );
    // Dims must agree across the set; the error names the file that differs.
    let three = write(
        &dir,
        "three.csv",
        csv_named(&["x", "y", "z"], 200, |c, t| t * c as f64),
    );
    assert_fails(&["features", &good, &three, "--json"], &three, "same dims");
    let renamed = write(&dir, "renamed.csv", csv_named(&["u", "v"], 200, curve(3.0)));
    assert_fails(&["features", &good, &renamed], &renamed, "has dims (u, v)");
}

#[test]
fn one_dimensional_input_has_deviation_columns_only() {
    let dir = tmp("one_dim");
    let one = write(
        &dir,
        "one.csv",
        csv_named(&["angle"], 200, |_, t| (3.0 * t).sin()),
    );
    let v = vap_json(&["features", &one, "--json"]);
    let names = v["names"].as_array().unwrap();
    assert_eq!(names.len(), 32, "{v}");
    assert!(
        names
            .iter()
            .all(|n| n.as_str().unwrap().starts_with("dev_angle_"))
    );
    // An embedding of 1-D rows works on the deviation.
    let two = write(
        &dir,
        "two.csv",
        csv_named(&["angle"], 200, |_, t| (5.0 * t).sin()),
    );
    let e = vap_json(&["features", &one, &two, "--embed", "pca", "--json"]);
    assert_eq!(e.as_array().unwrap().len(), 2);
    // Asking for curvature alone of 1-D data is an error that says why.
    assert_fails(
        &["features", &one, "--feature-groups", "kappa-spectrum"],
        &one,
        "curvature needs at least 2 dimensions, got 1",
    );
}

#[test]
fn bad_combinations_are_usage_errors() {
    let dir = tmp("usage");
    let a = write(&dir, "a.csv", csv_named(&["x", "y"], 200, curve(3.0)));
    assert_usage_error(&["features", &a, "--perplexity", "5"], "--embed tsne");
    assert_usage_error(
        &["features", &a, "--embed", "pca", "--seed", "3"],
        "--embed tsne",
    );
    assert_usage_error(
        &["features", &a, "--scale", "columns"],
        "--scale applies only",
    );
    assert_usage_error(&["features", &a, "--fft-bins", "40"], "Fourier bins");
    assert_usage_error(
        &["features", &a, "--deviation-len", "1"],
        "deviation length",
    );
    assert_usage_error(&["features", &a, "--deviation-len", "0"], "from 1 to 10000");
    assert_usage_error(&["features", &a, "--embed", "umap"], "umap");
    assert_usage_error(&["features", &a, "--feature-groups", "colour"], "colour");
    assert_usage_error(
        &["features", &a, "--embed", "tsne", "--perplexity", "-1"],
        "perplexity",
    );
    assert_usage_error(
        &["features", &a, "--basis", "bernstein", "--delta", "5"],
        "--delta applies only",
    );
    assert_usage_error(
        &["features", &a, "--demo", "2", "--all-demos"],
        "--all-demos",
    );
    assert_usage_error(&["features"], "FILE");
}
