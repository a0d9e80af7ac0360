//! `vap optimize` on the real LASA handwriting data set (docs/method.md §9): on all 7 demonstrations of
//! a shape with sharp turns, at the paper's α = 5e-4, β = 50, the optimum's max curvature and
//! energy fall below the demonstrations' average and L_Recons stays finite.
//!
//! The data set may not be redistributed: vap-io's `lasa-download` fetches it once into
//! `$VAP_LASA_CACHE` or `~/.cache/vap-studio/lasa` (python3 + pip). If it can be neither found
//! nor downloaded the test fails and says why — it never skips silently.

#![allow(clippy::unwrap_used, clippy::expect_used)]
#![allow(clippy::float_cmp)] // the weights are exact literals

mod common;

use std::process::Command;
use std::time::Instant;

use serde_json::Value;

use common::{num, shape};

#[test]
fn lasa_sets_lose_curvature_and_energy_at_the_papers_weights() {
    for name in ["Sharpc", "Angle", "Zshape", "Snake"] {
        let path = shape(name);
        let started = Instant::now();
        let out = Command::new(env!("CARGO_BIN_EXE_vap"))
            .args(["optimize", path.to_str().unwrap(), "--json"])
            .output()
            .unwrap();
        let secs = started.elapsed().as_secs_f64();
        assert!(
            out.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let v: Value = serde_json::from_slice(&out.stdout).unwrap();
        let what = format!("{name} ({secs:.1} s): {v}");
        assert_eq!(v["demos"].as_u64(), Some(7), "{what}");
        assert_eq!(v["samples"].as_u64(), Some(1000), "{what}");
        assert_eq!((num(&v["alpha"]), num(&v["beta"])), (5e-4, 50.0));
        let (k, e) = (&v["max_curvature"], &v["energy"]);
        assert!(
            num(&k["optimized"]) < num(&k["demos_mean"]),
            "{what}: max κ not below the demonstrations' average"
        );
        assert!(
            num(&e["optimized"]) < num(&e["demos_mean"]),
            "{what}: energy not below the demonstrations' average"
        );
        let recons = num(&v["recons"]);
        assert!(recons.is_finite() && recons > 0.0, "{what}");
        // Every LASA demonstration ends at the origin: so does the optimum, exactly.
        assert_eq!(v["points"][20], serde_json::json!([0.0, 0.0]), "{what}");
        assert!(
            num(&v["optimum"]["objective"]) <= num(&v["start"]["objective"]),
            "{what}"
        );
    }
}
