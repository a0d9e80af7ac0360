//! Warped attention timing end to end (docs/method.md §16): `vap encode --timing warped`, its
//! JSON and document, and `vap decode` of the document.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::float_cmp)]

mod common;

use serde_json::Value;

use common::{stderr, tmp, vap, vap_json, vap_ok, write};

/// A movement whose detail is late: a slow start, then fast wiggles before the end.
fn late_detail() -> String {
    let m = 500;
    let mut text = String::from("t,x,y\n");
    for j in 0..m {
        let s = j as f64 / (m - 1) as f64;
        let y = 0.2 * s + 0.3 * (14.0 * s * s * s).sin() * s * s;
        text.push_str(&format!("{},{},{}\n", 2.0 * s, s, y));
    }
    text
}

fn l2(v: &Value) -> f64 {
    v["error"]["l2"].as_f64().unwrap()
}

#[test]
fn a_warped_timing_fits_better_and_its_document_decodes_to_the_same_curve() {
    let dir = tmp("warped");
    let file = write(&dir, "late.csv", late_detail());
    for fit in ["free", "near"] {
        let uniform = vap_json(&["encode", &file, "--order", "12", "--fit", fit, "--json"]);
        let warped = vap_json(&[
            "encode", &file, "--order", "12", "--fit", fit, "--timing", "warped", "--json",
        ]);
        assert_eq!(uniform["timing"]["kind"], "uniform");
        assert_eq!(warped["timing"]["kind"], "warped");
        assert!(
            warped["timing"]["skew"].as_f64().unwrap() > 0.0,
            "{}",
            warped["timing"]
        );
        // Attention times: increasing from 0 to 1, crowded late.
        let tau: Vec<f64> =
            serde_json::from_value(warped["timing"]["attention_times"].clone()).unwrap();
        assert_eq!(tau.len(), 13);
        assert_eq!((tau[0], tau[12]), (0.0, 1.0));
        assert!(tau.windows(2).all(|w| w[1] > w[0]));
        assert!(tau[6] > 0.5, "{tau:?}");
        let uniform_tau: Vec<f64> =
            serde_json::from_value(uniform["timing"]["attention_times"].clone()).unwrap();
        assert_eq!(uniform_tau[6], 0.5);
        // Far better than the uniform timing at equal n (the free fit is never worse).
        assert!(
            l2(&warped) < 0.8 * l2(&uniform),
            "{fit}: {} vs {}",
            l2(&warped),
            l2(&uniform)
        );
        if fit == "near" {
            assert!(warped["reach"].as_f64().unwrap() <= 0.1 + 1e-9);
        }
    }
    // The document records the timing; decoding it at the samples gives back the fit's error.
    let text = vap_ok(&[
        "encode",
        &file,
        "--order",
        "12",
        "--timing",
        "warped",
        "--document",
    ]);
    let doc: Value = serde_json::from_str(&text).unwrap();
    assert_eq!(doc["timing"]["kind"], "warped");
    let path = write(&dir, "late.json", &text);
    let out = vap_ok(&["decode", &path]);
    let decoded: Vec<Vec<f64>> = out
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    let samples: Vec<Vec<f64>> =
        serde_json::from_value(doc["demonstration"]["positions"].clone()).unwrap();
    let sq: f64 = decoded
        .iter()
        .zip(&samples)
        .map(|(d, s)| (d[1] - s[0]).powi(2) + (d[2] - s[1]).powi(2))
        .sum();
    let warped = vap_json(&[
        "encode", &file, "--order", "12", "--timing", "warped", "--json",
    ]);
    assert!(
        (sq.sqrt() - l2(&warped)).abs() < 1e-9 * l2(&warped),
        "{} vs {}",
        sq.sqrt(),
        l2(&warped)
    );
    // Re-encoding the document (its samples) with the same options gives the same fit.
    let again = vap_json(&[
        "encode", &path, "--order", "12", "--timing", "warped", "--json",
    ]);
    assert_eq!(again["timing"], warped["timing"]);
    // A document whose timing is broken is refused with what is wrong.
    let mut bad = doc.clone();
    bad["timing"]["ends"] = serde_json::json!(1.5);
    let bad_path = write(&dir, "bad.json", bad.to_string());
    let err = stderr(&vap(&["decode", &bad_path]));
    assert!(
        err.contains("\"timing\" must have a finite \"skew\""),
        "{err}"
    );
}
