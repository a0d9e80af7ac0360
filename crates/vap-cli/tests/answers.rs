//! Degenerate and extreme data get a clear refusal or a finite answer with words beside it —
//! never a silent `null`.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::{assert_fails, stdout, tmp, vap, vap_json, write};

/// A CSV `t,x,y` with the times and positions given.
fn table(rows: impl Iterator<Item = (String, f64, f64)>) -> String {
    let mut s = String::from("t,x,y\n");
    for (t, x, y) in rows {
        s.push_str(&format!("{t},{x:e},{y:e}\n"));
    }
    s
}

fn finite(v: &serde_json::Value) -> bool {
    v.as_f64().is_some_and(f64::is_finite)
}

#[test]
fn huge_values_give_finite_dmp_errors() {
    let dir = tmp("huge");
    let file = write(
        &dir,
        "huge.csv",
        table((0..50).map(|j| {
            let u = j as f64 / 10.0;
            (j.to_string(), 1e200 * u.sin(), 1e200 * u.cos())
        })),
    );
    let v = vap_json(&["dmp", &file, "--weights", "5", "--json"]);
    for k in ["l2", "rmse", "max"] {
        assert!(finite(&v["error"][k]), "{k}: {v}");
    }
}

#[test]
fn curvature_of_data_that_does_not_move_or_has_too_short_steps_is_refused() {
    let dir = tmp("curvature");
    let still = write(
        &dir,
        "still.csv",
        table((0..50).map(|j| (j.to_string(), 1.0, 1.0))),
    );
    assert_fails(
        &["curvature", &still, "--order", "5"],
        &still,
        "does not move (every sample at the same position): its curvature is undefined",
    );
    let short = write(
        &dir,
        "short.csv",
        table((0..50).map(|j| {
            let u = j as f64 / 10.0;
            (format!("{j}e-320"), u.sin(), u.cos())
        })),
    );
    for args in [
        vec!["curvature", &short, "--order", "5"],
        vec!["dmp", &short, "--weights", "5"],
    ] {
        assert_fails(
            &args,
            &short,
            "time steps are too short (velocities overflow f64): rescale the time, e.g. to seconds",
        );
    }
}

#[test]
fn a_time_span_beyond_f64_says_so() {
    let dir = tmp("span");
    let m = 200;
    let file = write(
        &dir,
        "span.csv",
        table((0..m).map(|j| {
            let a = j as f64 / (m - 1) as f64;
            let t = -1.7e308 * (1.0 - a) + 1.7e308 * a;
            (format!("{t:e}"), a, a * a)
        })),
    );
    assert_fails(
        &["encode", &file],
        &file,
        "the time span from -1.7e308 to 1.7e308 s is too large (its length overflows f64): \
         rescale the time",
    );
}

#[test]
fn a_numerically_singular_basis_says_so_beside_the_null() {
    let note = "numerically singular: its smallest singular value is 0 at f64 precision, so μ \
                is unbounded";
    let v = vap_json(&[
        "manipulability",
        "--basis",
        "power",
        "--order",
        "60",
        "--json",
    ]);
    assert_eq!(v, serde_json::json!({ "mu": null, "mu_note": note }));
    let table = vap_json(&[
        "manipulability",
        "--basis",
        "power",
        "--order",
        "2,60",
        "--json",
    ]);
    assert!(
        finite(&table[0]["mu"]) && table[0].get("mu_note").is_none(),
        "{table}"
    );
    assert_eq!(table[1]["mu_note"], note, "{table}");
    let text = stdout(&vap(&[
        "manipulability",
        "--basis",
        "power",
        "--order",
        "60",
    ]));
    assert!(text.contains("inf (numerically singular)"), "{text}");

    let dir = tmp("singular");
    let file = write(
        &dir,
        "curve.csv",
        common::csv(2, 2000, |c, t| (t + c as f64).sin()),
    );
    let v = vap_json(&[
        "encode", &file, "--basis", "power", "--order", "60", "--json",
    ]);
    assert!(v["manipulability"].is_null(), "{v}");
    assert_eq!(v["manipulability_note"], note);
    let text = stdout(&vap(&[
        "encode", &file, "--basis", "power", "--order", "60",
    ]));
    assert!(text.contains("μ = inf (numerically singular"), "{text}");
    let rows = vap_json(&["compare", &file, "--order", "60", "--json"]);
    let power = rows
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["basis"] == "power")
        .unwrap();
    assert!(power["manipulability"].is_null());
    assert_eq!(power["manipulability_note"], note);
    let text = stdout(&vap(&["compare", &file, "--order", "60"]));
    assert!(text.contains("numerically singular"), "{text}");
}
