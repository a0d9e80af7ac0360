//! The `vap` binary end to end: docs/method.md §13's JSON contract, the error contract (exit status, one
//! line on stderr naming the file and the problem, never a panic) and the input edge cases.
//!
//! Every test writes its inputs under its own folder of `CARGO_TARGET_TMPDIR` and runs the
//! built binary. Orders stay small so the whole file runs in about a second.

// The helpers below are test code too (clippy.toml allows unwrap only inside #[test] fns): a
// failing unwrap there is a failing test, with its message.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use std::path::Path;

use serde_json::Value;

use common::{assert_usage_error, csv, num, stderr, stdout, tmp, vap, vap_json, write_path};

/// `vap encode FILE --order 2 --json` must fail with status 1 and exactly one stderr line
/// `vap: <file>: …<problem>…`, nothing on stdout, no panic.
fn assert_refused(dir: &Path, name: &str, bytes: impl AsRef<[u8]>, problem: &str) {
    let path = write_path(dir, name, bytes);
    let file = path.to_str().unwrap();
    let out = vap(&["encode", file, "--order", "2", "--json"]);
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(1), "{name}: status; stderr {err:?}");
    assert!(out.stdout.is_empty(), "{name}: stdout {:?}", stdout(&out));
    assert!(!err.contains("panicked"), "{name}: {err}");
    assert_eq!(err.lines().count(), 1, "{name}: not one line: {err:?}");
    assert!(err.ends_with('\n'), "{name}: {err:?}");
    assert!(
        err.starts_with(&format!("vap: {file}: ")),
        "{name}: does not name the file: {err:?}"
    );
    assert!(
        err.contains(problem),
        "{name}: expected {problem:?} in {err:?}"
    );
}

fn curve(c: usize, t: f64) -> f64 {
    (t * (1.0 + c as f64)).sin() * 10.0 + c as f64
}

/// Asserts the docs/method.md §13 object for one encoding: exactly these keys (plus `extra`), the types,
/// n+1 points of d numbers, and returns the points.
fn check_encoding(v: &Value, order: usize, dims: &[&str], samples: usize, extra: &[&str]) {
    let obj = v
        .as_object()
        .unwrap_or_else(|| panic!("not an object: {v}"));
    let mut keys: Vec<&str> = obj.keys().map(String::as_str).collect();
    keys.sort_unstable();
    let mut want = vec![
        "basis",
        "order",
        "delta",
        "dims",
        "samples",
        "points",
        "error",
        "manipulability",
        "fit",
        "reach",
        "timing",
    ];
    want.extend_from_slice(extra);
    want.sort_unstable();
    assert_eq!(keys, want, "{v}");
    assert!(v["basis"].is_string(), "{v}");
    assert_eq!(v["order"].as_u64(), Some(order as u64), "{v}");
    assert!(v["delta"].is_null() || v["delta"].is_f64(), "{v}");
    let got_dims: Vec<&str> = v["dims"]
        .as_array()
        .unwrap()
        .iter()
        .map(|d| d.as_str().unwrap())
        .collect();
    assert_eq!(got_dims, dims, "{v}");
    assert_eq!(v["samples"].as_u64(), Some(samples as u64), "{v}");
    let points = v["points"].as_array().unwrap();
    assert_eq!(points.len(), order + 1, "{v}");
    for p in points {
        let p = p.as_array().unwrap();
        assert_eq!(p.len(), dims.len(), "{v}");
        assert!(p.iter().all(|x| num(x).is_finite()), "{v}");
    }
    let error = v["error"].as_object().unwrap();
    let mut error_keys: Vec<&str> = error.keys().map(String::as_str).collect();
    error_keys.sort_unstable();
    assert_eq!(error_keys, ["l2", "max", "rmse"], "{v}");
    for e in error.values() {
        assert!(num(e) >= 0.0, "{v}");
    }
    assert!(num(&v["manipulability"]) >= 1.0, "{v}");
    // The attention timing: uniform by default, n + 1 increasing times from 0 to 1.
    assert!(
        ["uniform", "warped"].contains(&v["timing"]["kind"].as_str().unwrap()),
        "{v}"
    );
    let tau: Vec<f64> = serde_json::from_value(v["timing"]["attention_times"].clone()).unwrap();
    assert_eq!(tau.len(), order + 1, "{v}");
    assert_eq!((tau[0], tau[order]), (0.0, 1.0), "{v}");
    assert!(tau.windows(2).all(|w| w[1] > w[0]), "{v}");
}

/// Point k, coordinate c.
fn point(v: &Value, k: usize, c: usize) -> f64 {
    num(&v["points"][k][c])
}

// ----- the JSON contract -----

#[test]
fn encode_json_has_the_spec_keys_and_types() {
    let dir = tmp("spec_keys");
    let path = write_path(&dir, "curve.csv", csv(2, 60, curve));
    let file = path.to_str().unwrap();
    let v = vap_json(&["encode", file, "--order", "6", "--json"]);
    check_encoding(&v, 6, &["d0", "d1"], 60, &[]);
    assert_eq!(v["basis"], "nbernstein");
    let delta = num(&v["delta"]);
    assert!((1e-2..=1e5).contains(&delta), "automatic δ {delta}");
    let e = &v["error"];
    assert!(num(&e["max"]) >= num(&e["rmse"]), "{e}");
    assert!(num(&e["l2"]) >= num(&e["max"]), "{e}");
}

#[test]
fn near_fit_keeps_every_vap_within_reach_and_says_so() {
    let passage = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../assets/examples/passage.csv"
    );
    let free = vap_json(&["encode", passage, "--json"]);
    assert_eq!(free["fit"], "free");
    assert!(
        num(&free["reach"]) > 1.0,
        "the free fit's VAPs fly off: {}",
        free["reach"]
    );
    for (args, limit) in [
        (&["--fit", "near"][..], 0.1),
        (&["--fit", "near", "--reach", "0.25"][..], 0.25),
    ] {
        let mut all = vec!["encode", passage, "--json"];
        all.extend_from_slice(args);
        let near = vap_json(&all);
        check_encoding(&near, 20, &["x", "y"], 321, &["reach_limit"]);
        assert_eq!(near["fit"], "near");
        assert_eq!(near["reach_limit"], serde_json::json!(limit));
        assert!(
            num(&near["reach"]) <= limit,
            "{args:?}: reach {}",
            near["reach"]
        );
        assert!(num(&near["error"]["l2"]) >= num(&free["error"]["l2"]));
        assert!(
            num(&near["error"]["l2"]) <= 1.5 * num(&free["error"]["l2"]),
            "{near}"
        );
        assert_eq!(near["points"][0], free["points"][0]);
        assert_eq!(near["points"][20], free["points"][20]);
    }
    // A fixed δ and the Bernstein basis take the near fit too; the power basis does not.
    let fixed = vap_json(&[
        "encode", passage, "--json", "--fit", "near", "--delta", "30",
    ]);
    assert!(
        num(&fixed["reach"]) <= 0.1 && fixed["delta"] == serde_json::json!(30.0),
        "{fixed}"
    );
    let bern = vap_json(&[
        "encode",
        passage,
        "--json",
        "--fit",
        "near",
        "--basis",
        "bernstein",
        "--order",
        "12",
    ]);
    assert!(num(&bern["reach"]) <= 0.1, "{bern}");
    assert_usage_error(
        &["encode", passage, "--fit", "near", "--basis", "power"],
        "--fit near needs",
    );
    assert_usage_error(
        &["encode", passage, "--fit", "near", "--reach", "-0.1"],
        "reach must be",
    );
}

#[test]
fn pinned_endpoints_are_the_first_and_last_samples_bit_for_bit() {
    let dir = tmp("pinned");
    // Values with many digits, so a rounded copy would differ.
    let text = csv(3, 40, |c, t| (t + 0.1 * c as f64).exp() / 3.0);
    let path = write_path(&dir, "digits.csv", &text);
    let rows: Vec<Vec<f64>> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').skip(1).map(|x| x.parse().unwrap()).collect())
        .collect();
    for basis in ["nbernstein", "bernstein"] {
        let v = vap_json(&[
            "encode",
            path.to_str().unwrap(),
            "--order",
            "5",
            "--basis",
            basis,
            "--json",
        ]);
        for (c, (first, last)) in rows[0].iter().zip(&rows[39]).enumerate() {
            assert_eq!(
                point(&v, 0, c).to_bits(),
                first.to_bits(),
                "{basis} source dim {c}"
            );
            assert_eq!(
                point(&v, 5, c).to_bits(),
                last.to_bits(),
                "{basis} sink dim {c}"
            );
        }
    }
}

#[test]
fn delta_is_null_for_other_bases_and_as_given_when_fixed() {
    let dir = tmp("delta");
    let path = write_path(&dir, "c.csv", csv(2, 50, curve));
    let file = path.to_str().unwrap();
    for basis in ["bernstein", "power"] {
        let v = vap_json(&["encode", file, "--basis", basis, "--order", "4", "--json"]);
        check_encoding(&v, 4, &["d0", "d1"], 50, &[]);
        assert_eq!(v["basis"], basis);
        assert!(v["delta"].is_null(), "{v}");
    }
    let v = vap_json(&["encode", file, "--delta", "50", "--order", "4", "--json"]);
    assert_eq!(num(&v["delta"]).to_bits(), 50.0_f64.to_bits());
    // The paper's endpoint mode encodes too, with the same keys.
    let v = vap_json(&[
        "encode",
        file,
        "--endpoints",
        "paper",
        "--order",
        "4",
        "--json",
    ]);
    check_encoding(&v, 4, &["d0", "d1"], 50, &[]);
}

#[test]
fn bernstein_reproduces_a_polynomial_exactly() {
    let dir = tmp("polynomial");
    let path = write_path(
        &dir,
        "cubic.csv",
        csv(1, 30, |_, t| 1.0 + t - 2.0 * t * t * t),
    );
    let v = vap_json(&[
        "encode",
        path.to_str().unwrap(),
        "--basis",
        "bernstein",
        "--order",
        "3",
        "--json",
    ]);
    assert!(num(&v["error"]["max"]) < 1e-9, "{v}");
}

#[test]
fn several_files_give_an_array_in_input_order() {
    let dir = tmp("several");
    let names = ["b.csv", "a.csv", "c.csv"];
    let files: Vec<String> = names
        .iter()
        .enumerate()
        .map(|(i, n)| {
            let text = csv(i + 1, 20 + 10 * i, curve);
            write_path(&dir, n, text).to_str().unwrap().to_owned()
        })
        .collect();
    let mut args = vec!["encode", "--order", "3", "--json"];
    args.extend(files.iter().map(String::as_str));
    let v = vap_json(&args);
    let items = v.as_array().unwrap();
    assert_eq!(items.len(), 3);
    for (i, item) in items.iter().enumerate() {
        assert_eq!(item["file"].as_str(), Some(files[i].as_str()));
        assert_eq!(item["demo"].as_u64(), Some(1));
        let dims: Vec<String> = (0..=i).map(|c| format!("d{c}")).collect();
        let dims: Vec<&str> = dims.iter().map(String::as_str).collect();
        check_encoding(item, 3, &dims, 20 + 10 * i, &["file", "demo"]);
    }
}

#[test]
fn one_bad_file_among_several_fails_the_command() {
    let dir = tmp("several_bad");
    let good = write_path(&dir, "good.csv", csv(2, 20, curve));
    let bad = write_path(&dir, "bad.csv", "t,x\n0,1\n1,oops\n");
    let out = vap(&[
        "encode",
        good.to_str().unwrap(),
        bad.to_str().unwrap(),
        "--order",
        "2",
        "--json",
    ]);
    assert_eq!(out.status.code(), Some(1));
    assert!(out.stdout.is_empty());
    let err = stderr(&out);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("bad.csv: line 3, column 2"), "{err}");
}

#[test]
fn all_demos_and_demo_index_on_a_lasa_mat() {
    let dir = tmp("lasa");
    let demos: Vec<(Vec<f64>, Vec<f64>)> = (0..3)
        .map(|k| {
            let m = 30 + k;
            let t: Vec<f64> = (0..m).map(|j| j as f64 * 0.01).collect();
            let pos: Vec<f64> = t
                .iter()
                .flat_map(|&t| [(t * 3.0 + k as f64).cos() * 20.0, t * t * 10.0])
                .collect();
            (t, pos)
        })
        .collect();
    let path = write_path(&dir, "Shape.mat", lasa_mat(&demos));
    let file = path.to_str().unwrap();

    let v = vap_json(&["encode", file, "--order", "4", "--all-demos", "--json"]);
    let items = v.as_array().unwrap();
    assert_eq!(items.len(), 3);
    for (k, item) in items.iter().enumerate() {
        check_encoding(item, 4, &["x", "y"], 30 + k, &["file", "demo"]);
        assert_eq!(item["demo"].as_u64(), Some(k as u64 + 1));
        assert_eq!(item["file"].as_str(), Some(file));
    }
    // --demo picks one (a single object), and it is the same encoding as in the array.
    let one = vap_json(&["encode", file, "--order", "4", "--demo", "2", "--json"]);
    check_encoding(&one, 4, &["x", "y"], 31, &[]);
    assert_eq!(one["points"], items[1]["points"]);
    let first = vap_json(&["encode", file, "--order", "4", "--json"]);
    assert_eq!(first["points"], items[0]["points"]);

    let out = vap(&["encode", file, "--demo", "9"]);
    assert_eq!(out.status.code(), Some(1));
    let err = stderr(&out);
    assert!(
        err.starts_with(&format!("vap: {file}: no demonstration 9")),
        "{err}"
    );
    assert!(err.contains("3 demonstrations"), "{err}");
}

#[test]
fn plain_text_summary() {
    let dir = tmp("text");
    let path = write_path(&dir, "c.csv", csv(2, 40, curve));
    let out = vap(&["encode", path.to_str().unwrap(), "--order", "4"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = stdout(&out);
    for want in [
        "basis: nbernstein, order 4, δ = ",
        "(automatic)",
        "error: l2 = ",
        "manipulability: μ = ",
        "source",
        "sink",
        "d0",
    ] {
        assert!(text.contains(want), "{want:?} missing from\n{text}");
    }
    // n + 1 rows of points.
    assert_eq!(
        text.lines().filter(|l| l.contains(" vap ")).count(),
        3,
        "{text}"
    );
}

#[test]
fn compare_lists_every_basis_per_order() {
    let dir = tmp("compare");
    let path = write_path(&dir, "c.csv", csv(2, 60, curve));
    let v = vap_json(&[
        "compare",
        path.to_str().unwrap(),
        "--order",
        "3,5",
        "--json",
    ]);
    let rows = v.as_array().unwrap();
    assert_eq!(rows.len(), 6);
    for r in rows {
        assert!(
            r["error"]["l2"].is_f64() && r["manipulability"].is_number(),
            "{r}"
        );
        assert_eq!(r["delta"].is_null(), r["basis"] != "nbernstein", "{r}");
    }
}

#[test]
fn a_vap_document_is_encoded_from_its_samples() {
    let dir = tmp("document");
    let t: Vec<f64> = (0..20).map(|j| j as f64 * 0.1).collect();
    let positions: Vec<[f64; 2]> = t.iter().map(|&t| [t.sin(), t * t]).collect();
    let doc = serde_json::json!({
        "format": "vap-document", "version": 1, "name": "doc", "dims": ["x", "y"],
        "basis": {"kind": "bernstein", "order": 1, "delta": null}, "endpoints": "pinned",
        "points": [positions[0], positions[19]],
        "duration_secs": 1.9,
        "trajectory": {"t": t, "positions": positions},
    });
    let path = write_path(&dir, "doc.json", doc.to_string());
    let v = vap_json(&["encode", path.to_str().unwrap(), "--order", "3", "--json"]);
    check_encoding(&v, 3, &["x", "y"], 20, &[]);
}

// ----- manipulability and examples -----

#[test]
fn manipulability_json() {
    let v = vap_json(&[
        "manipulability",
        "--basis",
        "bernstein",
        "--order",
        "10",
        "--json",
    ]);
    let obj = v.as_object().unwrap();
    assert_eq!(obj.keys().collect::<Vec<_>>(), ["mu"]);
    let mu_b = num(&v["mu"]);
    let v = vap_json(&[
        "manipulability",
        "--basis",
        "nbernstein",
        "--delta",
        "100",
        "--order",
        "10",
        "--samples",
        "500",
        "--json",
    ]);
    let mu_nb = num(&v["mu"]);
    assert!(
        1.0 <= mu_nb && mu_nb < mu_b,
        "μ N-Bernstein {mu_nb}, Bernstein {mu_b}"
    );
    let v = vap_json(&[
        "manipulability",
        "--basis",
        "power",
        "--order",
        "2..=4",
        "--json",
    ]);
    let rows = v.as_array().unwrap();
    assert_eq!(rows.len(), 3);
    for (r, n) in rows.iter().zip(2..) {
        assert_eq!(r["order"].as_u64(), Some(n));
        assert!(num(&r["mu"]) > 1.0);
    }
    // μ grows with the order for the power basis.
    assert!(num(&rows[2]["mu"]) > num(&rows[0]["mu"]));
}

#[test]
fn examples_list_and_bundled_assets_are_up_to_date() {
    let out = vap(&["example", "--list"]);
    assert!(out.status.success());
    let names: Vec<String> = stdout(&out).lines().map(str::to_owned).collect();
    assert!(names.iter().any(|n| n == "sharp-turn"), "{names:?}");
    let assets = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/examples");
    let dir = tmp("examples");
    for name in &names {
        let path = dir.join(format!("{name}.csv"));
        let out = vap(&["example", name, "--out", path.to_str().unwrap()]);
        assert!(out.status.success(), "{name}: {}", stderr(&out));
        let written = std::fs::read_to_string(&path).unwrap();
        assert!(written.starts_with("t,x,y"), "{name}");
        let bundled = std::fs::read_to_string(assets.join(format!("{name}.csv")))
            .unwrap_or_else(|e| panic!("assets/examples/{name}.csv: {e}"));
        assert!(
            written == bundled,
            "assets/examples/{name}.csv is stale: rerun the command in assets/README.md"
        );
        // And it encodes.
        vap_json(&["encode", path.to_str().unwrap(), "--order", "8", "--json"]);
    }
    let out = vap(&["example", "no-such-example"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(stderr(&out).starts_with("vap: no-such-example: no such example"));
}

// ----- refused input: one line naming the file and the problem -----

#[test]
fn refused_files() {
    let dir = tmp("refused");
    let cases: &[(&str, &[u8], &str)] = &[
        ("empty.csv", b"", "empty"),
        ("blank.csv", b"\n  \n", "empty"),
        ("header_only.csv", b"t,x,y\n", "header only"),
        (
            "nan.csv",
            b"t,x\n0,1\n1,NaN\n2,3\n",
            "line 3, column 2: value must be finite",
        ),
        (
            "inf.csv",
            b"t,x\n0,1\n1,2\n2,-inf\n",
            "line 4, column 2: value must be finite",
        ),
        (
            "text.csv",
            b"t,x\n0,1\n1,abc\n2,3\n",
            "line 3, column 2: not a number: \"abc\"",
        ),
        ("ragged.csv", b"t,x,y\n0,1,2\n1,3\n2,3,4\n", "line 3"),
        (
            "decreasing.csv",
            b"t,x\n0,1\n2,2\n1,3\n",
            "line 4, column 1: time must strictly increase",
        ),
        (
            "duplicate.csv",
            b"t,x\n0,1\n1,2\n1,3\n",
            "line 4, column 1: time must strictly increase",
        ),
        ("no_time.csv", b"x,y\n0,1\n1,2\n2,3\n", "no time column"),
        (
            "overflow.csv",
            b"t,x\n0,1\n1,1e999\n2,3\n",
            "line 3, column 2: number out of range",
        ),
        ("one_row.csv", b"t,x\n0,1\n", "2"),
        (
            "garbage.csv",
            b"\x00\xff\xfe\x13\x37PK\x03\x04\x00\x00binary\x00",
            "not a text file",
        ),
        ("latin1.csv", b"t,x\n0,1\n1,\xe9\n", "not UTF-8"),
        (
            "truncated.mat",
            b"MATLAB 5.0 MAT-file, Platform: GLNXA64",
            "truncated",
        ),
        (
            "truncated.json",
            br#"{"format": "vap-document", "version": 1, "na"#,
            "line 1",
        ),
        (
            "future.json",
            br#"{"format": "vap-document", "version": 99}"#,
            "version",
        ),
    ];
    for (name, bytes, problem) in cases {
        assert_refused(&dir, name, bytes, problem);
    }
    // UTF-16 with and without a byte-order mark.
    let utf16 = |bom: bool| {
        let mut b: Vec<u8> = if bom { vec![0xFF, 0xFE] } else { Vec::new() };
        b.extend("t,x\n0,1\n1,2\n".encode_utf16().flat_map(u16::to_le_bytes));
        b
    };
    assert_refused(&dir, "utf16_bom.csv", utf16(true), "UTF-16");
    assert_refused(&dir, "utf16.csv", utf16(false), "UTF-16");
}

#[test]
fn too_few_samples_for_the_order_names_both_numbers() {
    let dir = tmp("few_samples");
    let path = write_path(&dir, "short.csv", csv(2, 5, curve));
    let file = path.to_str().unwrap();
    let out = vap(&["encode", file, "--order", "10"]);
    assert_eq!(out.status.code(), Some(1));
    let err = stderr(&out);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.starts_with(&format!("vap: {file}: ")), "{err}");
    assert!(err.contains("11") && err.contains('5'), "{err}");
}

#[test]
fn a_basis_matrix_over_the_memory_limit_is_refused_before_encoding() {
    let dir = tmp("basis_limit");
    // 20 000 samples × 1001 functions is over 2²⁴ values.
    let path = write_path(&dir, "long.csv", csv(1, 20_000, curve));
    let file = path.to_str().unwrap();
    let out = vap(&["encode", file, "--order", "1000", "--json"]);
    assert_eq!(out.status.code(), Some(1));
    let err = stderr(&out);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.starts_with(&format!("vap: {file}: order 1000 on 20000 samples")),
        "{err}"
    );
    assert!(err.contains("over the limit"), "{err}");
}

#[test]
fn missing_file_and_directory() {
    let dir = tmp("missing");
    let missing = dir.join("nope.csv");
    let out = vap(&["encode", missing.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    let err = stderr(&out);
    assert!(
        err.starts_with(&format!("vap: {}: cannot read", missing.display())),
        "{err}"
    );
    assert_eq!(err.lines().count(), 1);
    let out = vap(&["encode", dir.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    assert!(stderr(&out).contains("directory"), "{}", stderr(&out));
}

#[test]
fn bad_numbers_are_usage_errors() {
    let dir = tmp("bad_numbers");
    let path = write_path(&dir, "c.csv", csv(1, 30, curve));
    let f = path.to_str().unwrap();
    assert_usage_error(
        &["encode", f, "--order", "0"],
        "order must be from 1 to 1000",
    );
    assert_usage_error(
        &["encode", f, "--order", "5000"],
        "order must be from 1 to 1000",
    );
    assert_usage_error(&["encode", f, "--order", "-3"], "order");
    assert_usage_error(&["encode", f, "--order", "2.5"], "whole number");
    assert_usage_error(&["encode", f, "--delta", "-1"], "delta must be positive");
    assert_usage_error(&["encode", f, "--delta", "0"], "delta must be positive");
    assert_usage_error(&["encode", f, "--delta", "nan"], "delta must be positive");
    assert_usage_error(&["encode", f, "--delta", "1e999"], "delta must be positive");
    assert_usage_error(&["encode", f, "--delta", "big"], "auto");
    assert_usage_error(
        &["encode", f, "--basis", "bernstein", "--delta", "5"],
        "--delta",
    );
    assert_usage_error(&["encode", f, "--basis", "spline"], "spline");
    assert_usage_error(&["encode", f, "--demo", "0"], "demo");
    assert_usage_error(&["encode", f, "--demo", "2", "--all-demos"], "--all-demos");
    assert_usage_error(&["encode", f, "--rate", "-30"], "sample rate");
    assert_usage_error(&["encode"], "FILE");
    assert_usage_error(
        &["manipulability", "--basis", "nbernstein", "--order", "5"],
        "--delta",
    );
    assert_usage_error(
        &["manipulability", "--basis", "power", "--order", "9..3"],
        "empty",
    );
    assert_usage_error(
        &[
            "manipulability",
            "--basis",
            "power",
            "--order",
            "5",
            "--samples",
            "1",
        ],
        "samples",
    );
}

// ----- valid edge cases -----

#[test]
fn edge_cases_that_must_encode() {
    let dir = tmp("edge_ok");
    let base = csv(2, 40, curve);
    let crlf = base.replace('\n', "\r\n");
    let bom = format!("\u{feff}{base}");
    let time_header = base.replacen("t,", "Time,", 1);
    let timestamp_tab = base.replacen("t,", "timestamp,", 1).replace(',', "\t");
    // Non-uniform time: t_j = (j/39)² · 2.
    let mut nonuniform = String::from("t,x,y\n");
    for j in 0..40 {
        let t = (j as f64 / 39.0).powi(2) * 2.0;
        nonuniform.push_str(&format!("{t},{},{}\n", t.sin(), t.cos()));
    }
    let mut constant = String::from("t,x,y\n");
    for j in 0..40 {
        constant.push_str(&format!("{},3.5,-2\n", j as f64 * 0.1));
    }
    let offset = csv(2, 40, |c, t| 1e9 + curve(c, t));
    let one_dim = csv(1, 40, curve);
    let many = csv(20, 40, curve);
    let trailing_blank = format!("{base}\n\n");
    let cases: Vec<(&str, String, Vec<String>)> = vec![
        ("crlf.csv", crlf, dims(&["d0", "d1"])),
        ("bom.csv", bom, dims(&["d0", "d1"])),
        ("time_header.csv", time_header, dims(&["d0", "d1"])),
        ("timestamp.tsv", timestamp_tab, dims(&["d0", "d1"])),
        ("nonuniform.csv", nonuniform, dims(&["x", "y"])),
        ("constant.csv", constant, dims(&["x", "y"])),
        ("offset.csv", offset, dims(&["d0", "d1"])),
        ("one_dim.csv", one_dim, dims(&["d0"])),
        ("trailing_blank.csv", trailing_blank, dims(&["d0", "d1"])),
        ("many.csv", many, (0..20).map(|c| format!("d{c}")).collect()),
    ];
    for (name, text, want_dims) in &cases {
        let path = write_path(&dir, name, text);
        let want: Vec<&str> = want_dims.iter().map(String::as_str).collect();
        for basis in ["nbernstein", "bernstein"] {
            let v = vap_json(&[
                "encode",
                path.to_str().unwrap(),
                "--order",
                "5",
                "--basis",
                basis,
                "--json",
            ]);
            check_encoding(&v, 5, &want, 40, &[]);
        }
    }
    // A constant trajectory is encoded exactly, every point at the constant.
    let v = vap_json(&[
        "encode",
        dir.join("constant.csv").to_str().unwrap(),
        "--order",
        "5",
        "--json",
    ]);
    assert!(num(&v["error"]["max"]) < 1e-12, "{v}");
    for k in 0..=5 {
        assert!(
            (point(&v, k, 0) - 3.5).abs() < 1e-9 && (point(&v, k, 1) + 2.0).abs() < 1e-9,
            "{v}"
        );
    }
    // Large offsets cost no accuracy: the error is that of the same curve without the offset.
    let plain = write_path(&dir, "plain.csv", &base);
    let e0 = vap_json(&[
        "encode",
        plain.to_str().unwrap(),
        "--order",
        "5",
        "--basis",
        "bernstein",
        "--json",
    ]);
    let e1 = vap_json(&[
        "encode",
        dir.join("offset.csv").to_str().unwrap(),
        "--order",
        "5",
        "--basis",
        "bernstein",
        "--json",
    ]);
    let (l0, l1) = (num(&e0["error"]["l2"]), num(&e1["error"]["l2"]));
    assert!(
        (l0 - l1).abs() < 1e-5 * l0.max(1.0),
        "l2 {l0} vs {l1} with a 1e9 offset"
    );
    // No time column, but a sample rate.
    let path = write_path(&dir, "rate.csv", "x,y\n0,1\n1,2\n2,3\n3,5\n");
    let v = vap_json(&[
        "encode",
        path.to_str().unwrap(),
        "--rate",
        "30",
        "--order",
        "2",
        "--json",
    ]);
    check_encoding(&v, 2, &["x", "y"], 4, &[]);
}

fn dims(names: &[&str]) -> Vec<String> {
    names.iter().map(|s| (*s).to_owned()).collect()
}

#[test]
fn help_explains_the_method_and_names_defaults() {
    let out = vap(&["--help"]);
    assert!(out.status.success());
    let help = stdout(&out);
    assert!(
        help.contains("Virtual Attention Points") && help.contains("N-Bernstein"),
        "{help}"
    );
    let out = vap(&["encode", "--help"]);
    let help = stdout(&out);
    for default in [
        "[default: nbernstein]",
        "[default: 20]",
        "[default: auto]",
        "[default: pinned]",
    ] {
        assert!(help.contains(default), "{default} missing from\n{help}");
    }
}

// ----- a minimal MATLAB level-5 writer for LASA-shaped files -----

/// A `.mat` holding `demos`, a 1 × k cell of structs with `pos` (2 × m) and `t` (1 × m).
fn lasa_mat(demos: &[(Vec<f64>, Vec<f64>)]) -> Vec<u8> {
    let mut out = b"MATLAB 5.0 MAT-file, written by the vap-cli tests".to_vec();
    out.resize(116, b' ');
    out.extend_from_slice(&[0; 8]);
    out.extend_from_slice(&0x0100_u16.to_le_bytes());
    out.extend_from_slice(b"IM");
    let cells: Vec<Vec<u8>> = demos
        .iter()
        .map(|(t, pos)| {
            let m = t.len();
            let fields = [
                ("pos", double_matrix("", 2, m, pos)),
                ("t", double_matrix("", 1, m, t)),
            ];
            struct_matrix(&fields)
        })
        .collect();
    let mut body = Vec::new();
    body.extend(array_header(1, &[1, demos.len()], "demos"));
    for c in cells {
        body.extend(c);
    }
    out.extend(element(14, &body));
    out
}

const MI_INT8: u32 = 1;
const MI_INT32: u32 = 5;
const MI_UINT32: u32 = 6;
const MI_DOUBLE: u32 = 9;
const MI_MATRIX: u32 = 14;

/// A tagged data element, padded to 8 bytes.
fn element(ty: u32, data: &[u8]) -> Vec<u8> {
    let mut out = Vec::new();
    out.extend_from_slice(&ty.to_le_bytes());
    out.extend_from_slice(&u32::try_from(data.len()).unwrap().to_le_bytes());
    out.extend_from_slice(data);
    while out.len() % 8 != 0 {
        out.push(0);
    }
    out
}

/// Array flags, dimensions and name of an miMATRIX.
fn array_header(class: u32, dims: &[usize], name: &str) -> Vec<u8> {
    let mut out = element(
        MI_UINT32,
        &[class.to_le_bytes(), 0_u32.to_le_bytes()].concat(),
    );
    let dims: Vec<u8> = dims
        .iter()
        .flat_map(|&d| i32::try_from(d).unwrap().to_le_bytes())
        .collect();
    out.extend(element(MI_INT32, &dims));
    out.extend(element(MI_INT8, name.as_bytes()));
    out
}

fn double_matrix(name: &str, rows: usize, cols: usize, data: &[f64]) -> Vec<u8> {
    let mut body = array_header(6, &[rows, cols], name);
    let bytes: Vec<u8> = data.iter().flat_map(|v| v.to_le_bytes()).collect();
    body.extend(element(MI_DOUBLE, &bytes));
    element(MI_MATRIX, &body)
}

fn struct_matrix(fields: &[(&str, Vec<u8>)]) -> Vec<u8> {
    const NAME_LEN: usize = 32;
    let mut body = array_header(2, &[1, 1], "");
    body.extend(element(
        MI_INT32,
        &i32::try_from(NAME_LEN).unwrap().to_le_bytes(),
    ));
    let mut names = Vec::new();
    for (name, _) in fields {
        let mut n = name.as_bytes().to_vec();
        n.resize(NAME_LEN, 0);
        names.extend(n);
    }
    body.extend(element(MI_INT8, &names));
    for (_, value) in fields {
        body.extend_from_slice(value);
    }
    element(MI_MATRIX, &body)
}

/// A batch on one time grid shares the δ search's grid fits; each result is the one its file
/// gets alone, to rounding (and one file on another grid is searched alone).
#[test]
fn batch_encoding_equals_encoding_each_file_alone() {
    let dir = tmp("batch_shared");
    let mut files: Vec<String> = (0..6)
        .map(|k| {
            let text = csv(2, 1000, |c, t| {
                ((k + 1) as f64 * 1.7 * t + c as f64).sin() + 0.2 * (t - 0.8).abs().powf(1.5)
            });
            common::write(&dir, &format!("demo{k}.csv"), text)
        })
        .collect();
    files.push(common::write(
        &dir,
        "other.csv",
        csv(2, 700, |c, t| (2.0 * t + c as f64).cos()),
    ));
    let mut args = vec!["encode", "--order", "15", "--json"];
    args.extend(files.iter().map(String::as_str));
    let batch = vap_json(&args);
    let items = batch.as_array().unwrap();
    assert_eq!(items.len(), files.len());
    for (file, item) in files.iter().zip(items) {
        let alone = vap_json(&["encode", file, "--order", "15", "--json"]);
        let (d, d0) = (num(&item["delta"]), num(&alone["delta"]));
        let (e, e0) = (num(&item["error"]["l2"]), num(&alone["error"]["l2"]));
        assert!(
            (d / d0 - 1.0).abs() < 1e-6,
            "{file}: δ {d} in the batch, {d0} alone"
        );
        assert!(
            (e / e0 - 1.0).abs() < 1e-9,
            "{file}: l2 {e} in the batch, {e0} alone"
        );
    }
}
