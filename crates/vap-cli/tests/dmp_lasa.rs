//! `vap dmp` on the real LASA handwriting data set: on curved shapes the DMP baseline's error
//! falls as the number of weights grows (K = 5, 10, 20, 50), for the median over the 7
//! demonstrations and for every demonstration alone, and reaches docs/method.md §6's accuracy range.
//!
//! Measured medians of the rmse (mm) for K = 5, 10, 20, 50: Sharpc 1.99, 0.320, 0.082, 0.0107;
//! Angle 1.26, 0.254, 0.083, 0.0140; GShape 2.18, 0.466, 0.115, 0.0159; Snake 4.06, 0.704,
//! 0.097, 0.0117.
//!
//! The data set may not be redistributed: vap-io's `lasa-download` fetches it once into
//! `$VAP_LASA_CACHE` or `~/.cache/vap-studio/lasa` (python3 + pip). If it can be neither found
//! nor downloaded the test fails and says why — it never skips silently.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use std::process::Command;

use serde_json::Value;

use common::{median, shape};

const WEIGHTS: [usize; 4] = [5, 10, 20, 50];

#[test]
fn lasa_dmp_error_falls_as_the_weights_grow() {
    for name in ["Sharpc", "Angle", "GShape", "Snake"] {
        let path = shape(name);
        let out = Command::new(env!("CARGO_BIN_EXE_vap"))
            .args(["dmp", path.to_str().unwrap(), "--all-demos", "--json"])
            .args(["--weights", "5,10,20,50"])
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let v: Value = serde_json::from_slice(&out.stdout).unwrap();
        let rows = v.as_array().unwrap();
        assert_eq!(rows.len(), 7 * WEIGHTS.len(), "{name}");
        // rmse[demo][i] for K = WEIGHTS[i]; rows are in order demo, then K.
        let mut rmse = vec![vec![0.0; WEIGHTS.len()]; 7];
        for (r, row) in rows.iter().enumerate() {
            let (demo, i) = (r / WEIGHTS.len(), r % WEIGHTS.len());
            let what = format!("{name} demo {} K = {}", demo + 1, WEIGHTS[i]);
            assert_eq!(row["demo"].as_u64(), Some(demo as u64 + 1), "{what}");
            assert_eq!(row["weights"].as_u64(), Some(WEIGHTS[i] as u64), "{what}");
            assert_eq!(row["samples"].as_u64(), Some(1000), "{what}");
            assert_eq!(row["dims"], serde_json::json!(["x", "y"]), "{what}");
            for key in ["l2", "rmse", "max"] {
                assert!(row["error"][key].as_f64().unwrap().is_finite(), "{what}");
            }
            rmse[demo][i] = row["error"]["rmse"].as_f64().unwrap();
        }
        for (demo, e) in rmse.iter().enumerate() {
            for i in 1..WEIGHTS.len() {
                assert!(
                    e[i] < e[i - 1],
                    "{name} demo {}: rmse {e:?} does not fall with K = {WEIGHTS:?}",
                    demo + 1
                );
            }
        }
        let medians: Vec<f64> = (0..WEIGHTS.len())
            .map(|i| median(rmse.iter().map(|e| e[i]).collect()))
            .collect();
        // Each step of K buys at least a factor 2 (measured 3–8), and 50 weights reproduce the
        // handwriting (strokes of ~40 mm) within 0.05 mm (measured 0.011–0.016).
        for i in 1..WEIGHTS.len() {
            assert!(
                medians[i] < 0.5 * medians[i - 1],
                "{name}: medians {medians:?} for K = {WEIGHTS:?}"
            );
        }
        assert!(medians[3] < 0.05, "{name}: medians {medians:?}");
    }
}
