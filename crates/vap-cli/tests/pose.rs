//! Poses end to end (docs/method.md §15): a JIGSAWS-shaped file read with `--group pose`, its
//! document, `vap decode` writing rotations, and `vap clone` to a new end pose.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::float_cmp)]

mod common;

use std::path::Path;

use nalgebra::{Matrix3, Rotation3, Vector3};
use serde_json::Value;

use common::{parse_csv, stderr, tmp, vap, vap_json, vap_ok, write};

/// Frames of the slave-right arm at 30 Hz: a known position and a known orientation, which
/// turns by 0.3 + 3π·s rad (one and a half turns, where rotation vectors fail: method.md §15)
/// about a wandering axis.
const FRAMES: usize = 300;

fn truth(j: usize) -> (Vector3<f64>, Matrix3<f64>) {
    let s = j as f64 / (FRAMES - 1) as f64;
    let position = Vector3::new(0.04 * s, 0.015 * (3.0 * s).sin(), -0.008 * s * s);
    let axis = Vector3::new(0.4 * (2.0 * s).sin(), 0.3, 1.0).normalize();
    let r = *Rotation3::from_scaled_axis(axis * (0.3 + 3.0 * std::f64::consts::PI * s)).matrix();
    (position, r)
}

/// The file, each value printed with six decimals as JIGSAWS prints them.
fn jigsaws(dir: &Path) -> String {
    let mut text = String::new();
    for j in 0..FRAMES {
        let (p, r) = truth(j);
        let mut f = [0.0; 76];
        // The other arms hold the identity, as a resting arm would.
        for arm in 0..4 {
            for k in 0..3 {
                f[19 * arm + 3 + 4 * k] = 1.0;
            }
        }
        f[57..60].copy_from_slice(p.as_slice());
        for row in 0..3 {
            for col in 0..3 {
                f[60 + 3 * row + col] = r[(row, col)];
            }
        }
        let line: Vec<String> = f.iter().map(|v| format!("{v:.6}")).collect();
        text.push_str(&line.join("  "));
        text.push('\n');
    }
    write(dir, "Suturing_B001.txt", text)
}

/// The nine r-columns of a decoded row as a matrix (row-major), from the header's names.
fn rotation_of(header: &[String], row: &[f64]) -> Matrix3<f64> {
    let at = |name: &str| header.iter().position(|h| h == name).unwrap();
    Matrix3::from_fn(|i, k| row[at(&format!("slave_right_r{}", 3 * i + k + 1))])
}

/// The angle between two rotations: ‖A − B‖_F = 2√2·sin(θ/2), precise near 0.
fn angle(a: &Matrix3<f64>, b: &Matrix3<f64>) -> f64 {
    2.0 * ((a - b).norm() / (2.0 * 2f64.sqrt())).min(1.0).asin()
}

fn orthonormal_error(r: &Matrix3<f64>) -> f64 {
    (r.transpose() * r - Matrix3::identity()).norm()
}

#[test]
fn a_pose_encodes_and_decodes_to_rotations_near_the_truth() {
    let dir = tmp("decode");
    let file = jigsaws(&dir);
    let doc_text = vap_ok(&[
        "encode",
        &file,
        "--group",
        "pose",
        "--order",
        "20",
        "--document",
    ]);
    let doc: Value = serde_json::from_str(&doc_text).unwrap();
    let dims: Vec<String> = serde_json::from_value(doc["dims"].clone()).unwrap();
    assert_eq!(
        dims,
        ["x", "y", "z", "qw", "qx", "qy", "qz"].map(|c| format!("slave_right_{c}"))
    );
    assert_eq!(
        doc["orientation"]["dims"],
        serde_json::json!([
            "slave_right_qw",
            "slave_right_qx",
            "slave_right_qy",
            "slave_right_qz"
        ])
    );
    assert_eq!(doc["orientation"]["chart"], "quaternion");
    let reference: Vec<Vec<f64>> =
        serde_json::from_value(doc["orientation"]["reference"].clone()).unwrap();
    let first = Matrix3::from_fn(|i, k| reference[i][k]);
    assert!(angle(&first, &truth(0).1) < 2e-6);
    let path = write(&dir, "pose.json", &doc_text);

    // At the samples and on a grid 4× finer: every matrix a rotation to rounding, near the truth.
    let (header, rows) = parse_csv(&vap_ok(&["decode", &path, "--derivatives", "1"]));
    assert_eq!(
        header[..4],
        ["t", "slave_right_x", "slave_right_y", "slave_right_z"]
    );
    assert_eq!(header[4], "slave_right_r1");
    assert_eq!(header[12], "slave_right_r9");
    assert_eq!(header[13], "slave_right_x_vel");
    assert_eq!(
        header[16..19],
        ["slave_right_wx", "slave_right_wy", "slave_right_wz"]
    );
    assert_eq!(rows.len(), FRAMES);
    let mut worst: f64 = 0.0;
    for (j, row) in rows.iter().enumerate() {
        let r = rotation_of(&header, row);
        assert!(orthonormal_error(&r) < 1e-12, "frame {j}");
        assert!((r.determinant() - 1.0).abs() < 1e-12, "frame {j}");
        worst = worst.max(angle(&r, &truth(j).1));
    }
    assert!(worst < 5e-3, "worst angle error {worst} rad");
    // The angular velocity against the truth's (central differences of the true rotations).
    let dt = 1.0 / 30.0;
    for j in [40, 150, 260] {
        let (r0, r1) = (truth(j - 1).1, truth(j + 1).1);
        let w = (r1 - r0) / (2.0 * dt) * truth(j).1.transpose();
        let w = Vector3::new(w[(2, 1)], w[(0, 2)], w[(1, 0)]);
        let got = Vector3::new(rows[j][16], rows[j][17], rows[j][18]);
        assert!(
            (got - w).norm() < 0.02 * w.norm(),
            "frame {j}: {got} vs {w}"
        );
    }
    let (header, fine) = parse_csv(&vap_ok(&["decode", &path, "--rate", "120"]));
    assert!(fine.len() > 3 * FRAMES);
    for row in &fine {
        let r = rotation_of(&header, row);
        assert!(orthonormal_error(&r) < 1e-12 && (r.determinant() - 1.0).abs() < 1e-12);
    }
    // `--orientation coordinates` writes the stored quaternions instead.
    let (header, _) = parse_csv(&vap_ok(&["decode", &path, "--orientation", "coordinates"]));
    assert_eq!(header[1..], dims);
}

#[test]
fn a_pose_clones_to_a_new_end_pose() {
    let dir = tmp("clone");
    let file = jigsaws(&dir);
    let (end_p, end_r) = truth(FRAMES - 1);
    let target = end_r * *Rotation3::from_scaled_axis(Vector3::new(0.0, 0.4, 0.0)).matrix();
    let entries: Vec<String> = (0..9)
        .map(|k| format!("{}", target[(k / 3, k % 3)]))
        .collect();
    let sink = format!("{},{},{}", end_p[0] + 0.01, end_p[1], end_p[2] - 0.005);
    let sink_rotation = entries.join(",");
    let args = [
        "clone",
        file.as_str(),
        "--group",
        "pose",
        "--sink",
        sink.as_str(),
        "--sink-rotation",
        sink_rotation.as_str(),
        "--json",
    ];
    let clone = vap_json(&args);
    assert_eq!(clone["orientation"]["dims"][0], "slave_right_qw");
    let path = write(&dir, "clone.json", clone.to_string());
    let (header, rows) = parse_csv(&vap_ok(&["decode", &path]));
    let last = rows.last().unwrap();
    let end = rotation_of(&header, last);
    assert!(angle(&end, &target) < 1e-12, "{}", angle(&end, &target));
    assert!((last[1] - (end_p[0] + 0.01)).abs() < 1e-12);
    assert!((last[3] - (end_p[2] - 0.005)).abs() < 1e-12);
    // The start keeps the first frame's pose, and every frame is a rotation.
    let start = rotation_of(&header, &rows[0]);
    assert!(angle(&start, &truth(0).1) < 2e-6);
    for row in &rows {
        let r = rotation_of(&header, row);
        assert!(orthonormal_error(&r) < 1e-12 && (r.determinant() - 1.0).abs() < 1e-12);
    }

    // --sink with all seven dims next to --sink-rotation, a sink rotation that is not one, and
    // data without an orientation: each refused with what to give.
    let seven = format!("{sink},1,0,0,0");
    let err = stderr(&vap(&[
        "clone",
        &file,
        "--group",
        "pose",
        "--sink",
        &seven,
        "--sink-rotation",
        &sink_rotation,
    ]));
    assert!(
        err.contains("--sink gives the dims other than the orientation's: 3 coordinates (slave_right_x, slave_right_y, slave_right_z), got 7"),
        "{err}"
    );
    let scaled = (0..9)
        .map(|k| format!("{}", 1.5 * target[(k / 3, k % 3)]))
        .collect::<Vec<_>>()
        .join(",");
    let err = stderr(&vap(&[
        "clone",
        &file,
        "--group",
        "pose",
        "--sink",
        &sink,
        "--sink-rotation",
        &scaled,
    ]));
    assert!(
        err.contains("--sink-rotation") && err.contains("is not a rotation"),
        "{err}"
    );
    let err = stderr(&vap(&[
        "clone",
        &file,
        "--sink",
        &sink,
        "--sink-rotation",
        &sink_rotation,
    ]));
    assert!(
        err.contains("--sink-rotation needs an orientation"),
        "{err}"
    );
}

#[test]
fn a_frame_far_from_a_rotation_is_refused_with_its_line() {
    let dir = tmp("refused");
    let file = jigsaws(&dir);
    let text = std::fs::read_to_string(&file).unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_owned).collect();
    let mut fields: Vec<String> = lines[41].split_whitespace().map(str::to_owned).collect();
    fields[60] = "2.000000".to_owned();
    lines[41] = fields.join("  ");
    let bad = write(&dir, "bad.txt", lines.join("\n"));
    let out = vap(&["encode", &bad, "--group", "pose"]);
    assert!(!out.status.success());
    let err = stderr(&out);
    assert!(err.contains("line 42") && err.contains("61"), "{err}");
}
