//! `vap` on the real LASA handwriting data set, end to end: every demonstration of a `.mat`,
//! N-Bernstein no worse than Bernstein at equal order, and at order 20 δ* inside docs/method.md §3's
//! "roughly 40–1100" (at order 10 some demonstrations find δ* ≈ 9, at 30 up to ≈ 1400).
//!
//! The data set may not be redistributed: vap-io's `lasa-download` fetches it once into
//! `$VAP_LASA_CACHE` or `~/.cache/vap-studio/lasa` (python3 + pip). If it can be neither found
//! nor downloaded the test fails and says why — it never skips silently.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::Value;

use common::shape;

fn encode_all(path: &Path, basis: &str, order: &str) -> Vec<Value> {
    let out = Command::new(env!("CARGO_BIN_EXE_vap"))
        .args(["encode", path.to_str().unwrap(), "--all-demos", "--json"])
        .args(["--basis", basis, "--order", order])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    v.as_array().unwrap().clone()
}

#[test]
fn lasa_shapes_encode_with_delta_in_the_papers_range_and_beat_bernstein() {
    for name in ["Sharpc", "Angle", "Worm"] {
        let path = shape(name);
        for order in ["10", "20"] {
            let nb = encode_all(&path, "nbernstein", order);
            let b = encode_all(&path, "bernstein", order);
            assert_eq!(nb.len(), 7, "{name}: 7 demonstrations");
            for (k, (nb, b)) in nb.iter().zip(&b).enumerate() {
                let what = format!("{name} demo {} order {order}", k + 1);
                assert_eq!(nb["demo"].as_u64(), Some(k as u64 + 1), "{what}");
                assert_eq!(nb["samples"].as_u64(), Some(1000), "{what}");
                assert_eq!(nb["dims"], serde_json::json!(["x", "y"]), "{what}");
                let delta = nb["delta"].as_f64().unwrap();
                if order == "20" {
                    assert!((40.0..=1100.0).contains(&delta), "{what}: δ* = {delta}");
                }
                let (e_nb, e_b) = (
                    nb["error"]["l2"].as_f64().unwrap(),
                    b["error"]["l2"].as_f64().unwrap(),
                );
                assert!(
                    e_nb <= e_b,
                    "{what}: N-Bernstein l2 {e_nb} > Bernstein {e_b}"
                );
                // Every LASA demonstration ends at the origin, and pinned keeps it exactly.
                assert_eq!(
                    nb["points"][nb["order"].as_u64().unwrap() as usize],
                    b["points"][b["order"].as_u64().unwrap() as usize],
                    "{what}"
                );
            }
        }
    }
}

#[test]
fn every_lasa_demo_encodes_to_the_spec_json_in_one_call() {
    shape("Sharpc");
    let dir = vap_io::lasa::cache::cache_dir().unwrap().join("DataSet");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "mat"))
        .collect();
    files.sort();
    assert_eq!(files.len(), 30, "30 LASA shapes in {}", dir.display());
    let out = Command::new(env!("CARGO_BIN_EXE_vap"))
        .arg("encode")
        .args(&files)
        .args(["--all-demos", "--json"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    let all = v.as_array().unwrap();
    assert_eq!(all.len(), 210, "30 shapes × 7 demos");
    let spec_keys = [
        "basis",
        "order",
        "delta",
        "dims",
        "samples",
        "points",
        "error",
        "manipulability",
    ];
    for (i, obj) in all.iter().enumerate() {
        let o = obj.as_object().unwrap();
        for key in spec_keys.iter().chain(&["file", "demo"]) {
            assert!(o.contains_key(*key), "object {i} lacks {key:?}");
        }
        // In input order: file i / 7, demo i % 7 + 1.
        assert_eq!(o["demo"].as_u64(), Some((i % 7) as u64 + 1));
        assert!(
            o["file"]
                .as_str()
                .unwrap()
                .ends_with(files[i / 7].file_name().unwrap().to_str().unwrap())
        );
        assert_eq!(o["basis"], "nbernstein");
        assert_eq!(o["order"].as_u64(), Some(20));
        let points = o["points"].as_array().unwrap();
        assert_eq!(points.len(), 21);
        assert!(points.iter().all(|p| p.as_array().unwrap().len() == 2));
        for k in ["l2", "rmse", "max"] {
            assert!(o["error"][k].as_f64().unwrap().is_finite());
        }
        assert!(o["manipulability"].as_f64().unwrap() >= 1.0);
    }
}
