//! `vap features` on the real LASA handwriting data set: one row per demonstration, and
//! demonstrations of one shape are each other's nearest neighbours — measured both in the
//! feature space and in the 2-D embeddings.
//!
//! The thresholds are the measured rates less one neighbour (the numerics are deterministic;
//! the margin is for other platforms' rounding). On Sharpc, Leaf_1, Sine and Snake (28 rows; a
//! random neighbour is of the same shape 6/27 = 22 % of the time), the fraction whose nearest
//! neighbour is of their own shape:
//!
//! | columns                  | feature space | PCA   | t-SNE |
//! |--------------------------|---------------|-------|-------|
//! | all (docs/method.md §10)           | 19/28 (68 %)  | 14/28 | 20/28 |
//! | spectrum of log κ        | 28/28         | 28/28 | 28/28 |
//!
//! (feature space and embeddings with the default group scaling.) The deviation and the range
//! of log κ describe how a movement was made rather than its path (see
//! `vap_core::features`), so the spectrum is what tells shapes apart. On all 30 shapes (210
//! rows, chance 3 %): all columns 30 % / 9 % / 33 %, spectrum 60 % / 21 % / 54 %.
//!
//! The data set may not be redistributed: vap-io's `lasa-download` fetches it once into
//! `$VAP_LASA_CACHE` or `~/.cache/vap-studio/lasa`. If it can be neither found nor downloaded
//! the test fails and says why — it never skips silently.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use std::process::Command;

use serde_json::Value;

use common::lasa_dataset;

const SHAPES: [&str; 4] = ["Sharpc", "Leaf_1", "Sine", "Snake"];

fn shape_files(shapes: &[&str]) -> Vec<String> {
    let dir = lasa_dataset();
    shapes
        .iter()
        .map(|s| {
            let p = dir.join(format!("{s}.mat"));
            assert!(p.is_file(), "{} missing", p.display());
            p.to_str().unwrap().to_string()
        })
        .collect()
}

fn vap_json(files: &[String], extra: &[&str]) -> Value {
    let out = Command::new(env!("CARGO_BIN_EXE_vap"))
        .arg("features")
        .args(files)
        .args(["--all-demos", "--json", "--label-from-name"])
        .args(extra)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

/// The fraction of points whose nearest other point (Euclidean) has the same label.
fn same_label_rate(points: &[Vec<f64>], labels: &[String]) -> f64 {
    let n = points.len();
    let hits = (0..n)
        .filter(|&i| {
            let nearest = (0..n)
                .filter(|&j| j != i)
                .min_by(|&a, &b| {
                    let d = |j: usize| -> f64 {
                        points[i]
                            .iter()
                            .zip(&points[j])
                            .map(|(x, y)| (x - y) * (x - y))
                            .sum()
                    };
                    d(a).total_cmp(&d(b))
                })
                .unwrap();
            labels[nearest] == labels[i]
        })
        .count();
    hits as f64 / n as f64
}

/// The rows of `vap features --json`, centred and scaled by group as the embeddings do:
/// each group (`dev_…`, the log κ range, the log κ spectrum) to unit total variance.
fn scaled_rows(v: &Value) -> (Vec<Vec<f64>>, Vec<String>) {
    let names: Vec<&str> = v["names"]
        .as_array()
        .unwrap()
        .iter()
        .map(|n| n.as_str().unwrap())
        .collect();
    let rows = v["rows"].as_array().unwrap();
    let labels = rows
        .iter()
        .map(|r| r["label"].as_str().unwrap().to_string())
        .collect();
    let mut x: Vec<Vec<f64>> = rows
        .iter()
        .map(|r| {
            r["values"]
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_f64().unwrap())
                .collect()
        })
        .collect();
    let n = x.len() as f64;
    let group = |name: &str| {
        if name.starts_with("dev_") {
            0
        } else if name.contains("_fft_") {
            2
        } else {
            1
        }
    };
    let mut var = [0.0; 3];
    for (c, name) in names.iter().enumerate() {
        let mean = x.iter().map(|r| r[c]).sum::<f64>() / n;
        for r in &mut x {
            r[c] -= mean;
        }
        var[group(name)] += x.iter().map(|r| r[c] * r[c]).sum::<f64>() / n;
    }
    for (c, name) in names.iter().enumerate() {
        let total = var[group(name)].sqrt();
        if total > 0.0 {
            for r in &mut x {
                r[c] /= total;
            }
        }
    }
    (x, labels)
}

fn embedded(v: &Value) -> (Vec<Vec<f64>>, Vec<String>) {
    let points = v.as_array().unwrap();
    (
        points
            .iter()
            .map(|p| vec![p["x"].as_f64().unwrap(), p["y"].as_f64().unwrap()])
            .collect(),
        points
            .iter()
            .map(|p| p["label"].as_str().unwrap().to_string())
            .collect(),
    )
}

#[test]
fn four_lasa_shapes_give_28_rows_and_separate() {
    let files = shape_files(&SHAPES);
    let pca = vap_json(&files, &["--embed", "pca"]);
    let points = pca.as_array().unwrap();
    assert_eq!(points.len(), 28, "4 shapes × 7 demos");
    for (i, p) in points.iter().enumerate() {
        assert_eq!(p["demo"].as_u64(), Some((i % 7) as u64 + 1), "{p}");
        assert_eq!(p["label"].as_str(), Some(SHAPES[i / 7]), "{p}");
        assert!(
            p["file"]
                .as_str()
                .unwrap()
                .ends_with(&format!("{}.mat", SHAPES[i / 7]))
        );
        assert!(p["x"].as_f64().unwrap().is_finite() && p["y"].as_f64().unwrap().is_finite());
    }
    // (columns, feature space, PCA, t-SNE): the measured rates less one neighbour. t-SNE of
    // all columns on 28 points moves by a neighbour with last-digit changes of the features:
    // 20/28 when written, 19/28 after the basis sweep, 18/28 after the slope-guided δ search
    // (other δ*, better fits); chance is 6/27.
    let cases: [(&[&str], f64, f64, f64); 2] = [
        (&[], 0.64, 0.46, 0.60),
        (&["--feature-groups", "kappa-spectrum"], 0.96, 0.96, 0.96),
    ];
    for (groups, want_features, want_pca, want_tsne) in cases {
        let what = if groups.is_empty() {
            "all columns"
        } else {
            groups[1]
        };
        let features = vap_json(&files, groups);
        assert_eq!(features["rows"].as_array().unwrap().len(), 28);
        let (x, labels) = scaled_rows(&features);
        let rate = same_label_rate(&x, &labels);
        assert!(rate >= want_features, "{what}: feature space {rate}");
        let (p, labels) = embedded(&vap_json(&files, &[groups, &["--embed", "pca"]].concat()));
        let rate = same_label_rate(&p, &labels);
        assert!(rate >= want_pca, "{what}: PCA {rate}");
        let (p, labels) = embedded(&vap_json(&files, &[groups, &["--embed", "tsne"]].concat()));
        let rate = same_label_rate(&p, &labels);
        assert!(rate >= want_tsne, "{what}: t-SNE {rate}");
    }
}

#[test]
fn all_210_lasa_demonstrations_embed_and_shapes_stay_neighbours() {
    let dir = lasa_dataset();
    let mut shapes: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "mat"))
        .map(|p| p.file_stem().unwrap().to_str().unwrap().to_string())
        .collect();
    shapes.sort();
    assert_eq!(shapes.len(), 30);
    let names: Vec<&str> = shapes.iter().map(String::as_str).collect();
    let files = shape_files(&names);
    let spectrum = ["--feature-groups", "kappa-spectrum"];
    let (x, labels) = scaled_rows(&vap_json(&files, &spectrum));
    assert_eq!(x.len(), 210);
    let rate = same_label_rate(&x, &labels);
    // Measured 0.595 (125/210); chance is 6/209.
    assert!(rate >= 0.55, "spectrum, feature space: {rate}");
    let (p, labels) = embedded(&vap_json(
        &files,
        &[&spectrum[..], &["--embed", "tsne"]].concat(),
    ));
    assert_eq!(p.len(), 210);
    assert!(p.iter().flatten().all(|v| v.is_finite()));
    let rate = same_label_rate(&p, &labels);
    // Measured 0.543.
    assert!(rate >= 0.5, "spectrum, t-SNE: {rate}");
}
