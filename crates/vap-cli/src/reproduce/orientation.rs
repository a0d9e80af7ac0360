//! Orientations in `vap reproduce` (docs/reproduction.md, "Orientations"; docs/method.md §15):
//! synthetic tool motions with known rotations, encoded as rotation vectors (the log map, what
//! `--group pose` does) and, for comparison, as the nine matrix entries as free dims; the
//! angle of each decoding against the truth, and how far the decoded matrices are from
//! rotations, at the samples and on a grid four times finer.

use std::fmt::Write as _;

use nalgebra::{DMatrix, Matrix3, Vector3};
use serde::Serialize;
use vap_core::delta::encode_auto;
use vap_core::encode::Endpoints;
use vap_core::rotation::{RotationTrack, angle_between, exp};
use vap_core::{Demonstration, Real};

use crate::error::{CliError, Result};

/// The orders compared.
pub const ORIENTATION_ORDERS: [usize; 3] = [10, 20, 30];
/// Frames of each motion (10 s at JIGSAWS's 30 Hz).
const FRAMES: usize = 300;

/// One motion at one order.
#[derive(Debug, Clone, Serialize)]
pub struct OrientationRow {
    pub motion: String,
    pub order: usize,
    /// Rotation vectors: the worst angle against the truth at the samples (rad), and the worst
    /// ‖RᵀR − I‖_F and |det R − 1| over the samples and the finer grid.
    pub log_angle: Real,
    pub log_orthonormal: Real,
    pub log_det: Real,
    /// Nine free dims: the same measures, the angle after replacing each decoded matrix by its
    /// nearest rotation.
    pub nine_angle: Real,
    pub nine_orthonormal: Real,
    pub nine_det: Real,
}

/// The orientation evidence.
#[derive(Debug, Clone, Serialize)]
pub struct OrientationEvidence {
    pub rows: Vec<OrientationRow>,
}

/// The motions: a wrist sweep, one and a half turns about a wandering axis, a slow drift with
/// a 1 Hz wobble. Each as rotations at s ∈ [0, 1].
/// A named motion: its rotation at s ∈ [0, 1].
type Motion = (&'static str, Box<dyn Fn(Real) -> Matrix3<Real>>);

fn motions() -> Vec<Motion> {
    vec![
        (
            "wrist sweep",
            Box::new(|s: Real| {
                exp(&Vector3::new(
                    1.2 * (3.0 * s).sin(),
                    0.8 * s * s,
                    2.5 * s - 0.6 * (5.0 * s).cos(),
                ))
            }),
        ),
        (
            "1.5 turns, wandering axis",
            Box::new(|s: Real| {
                let axis = Vector3::new(0.4 * (2.0 * s).sin(), 0.3, 1.0).normalize();
                exp(&(axis * (0.3 + 3.0 * std::f64::consts::PI * s)))
            }),
        ),
        (
            "drift with a 1 Hz wobble",
            Box::new(|s: Real| {
                let w = (std::f64::consts::TAU * 10.0 * s).sin();
                exp(&Vector3::new(0.4 * s + 0.08 * w, -0.2 * s, 0.3 + 0.05 * w))
            }),
        ),
    ]
}

fn orthonormal_error(r: &Matrix3<Real>) -> Real {
    (r.transpose() * r - Matrix3::identity()).norm()
}

/// The rotation nearest `m` (its polar factor), whatever its distance.
fn polar(m: &Matrix3<Real>) -> Matrix3<Real> {
    let svd = m.svd(true, true);
    match (svd.u, svd.v_t) {
        (Some(u), Some(v_t)) => {
            let d = (u * v_t).determinant().signum();
            u * Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, d)) * v_t
        }
        _ => Matrix3::identity(),
    }
}

fn demo(name: &str, t: &[Real], f: DMatrix<Real>) -> vap_core::Result<Demonstration> {
    let dims = (0..f.nrows()).map(|k| format!("q{k}")).collect();
    Demonstration::new(name, dims, t.to_vec(), f)
}

fn row(
    motion: &str,
    truth: &dyn Fn(Real) -> Matrix3<Real>,
    n: usize,
) -> vap_core::Result<OrientationRow> {
    let t: Vec<Real> = (0..FRAMES).map(|j| j as Real / 30.0).collect();
    let s: Vec<Real> = (0..FRAMES)
        .map(|j| j as Real / (FRAMES - 1) as Real)
        .collect();
    let fine: Vec<Real> = (0..=4 * (FRAMES - 1))
        .map(|j| j as Real / (4 * (FRAMES - 1)) as Real)
        .collect();
    let rotations: Vec<Matrix3<Real>> = s.iter().map(|&s| truth(s)).collect();
    // Rotation vectors.
    let track = RotationTrack::new(&rotations)?;
    let (log_enc, _) = encode_auto(
        &demo(motion, &t, track.vectors.clone())?,
        n,
        Endpoints::Pinned,
    )?;
    let (mut log_angle, mut log_orthonormal, mut log_det) = (0.0f64, 0.0f64, 0.0f64);
    for (on_samples, grid) in [(true, &s), (false, &fine)] {
        let decoded = log_enc.decode(grid)?;
        for (j, col) in decoded.column_iter().enumerate() {
            let r = track.rotation(&Vector3::new(col[0], col[1], col[2]));
            log_orthonormal = log_orthonormal.max(orthonormal_error(&r));
            log_det = log_det.max((r.determinant() - 1.0).abs());
            if on_samples {
                log_angle = log_angle.max(angle_between(&r, &rotations[j]));
            }
        }
    }
    // Nine free dims, row-major.
    let nine = DMatrix::from_fn(9, FRAMES, |k, j| rotations[j][(k / 3, k % 3)]);
    let (nine_enc, _) = encode_auto(&demo(motion, &t, nine)?, n, Endpoints::Pinned)?;
    let (mut nine_angle, mut nine_orthonormal, mut nine_det) = (0.0f64, 0.0f64, 0.0f64);
    for (on_samples, grid) in [(true, &s), (false, &fine)] {
        let decoded = nine_enc.decode(grid)?;
        for (j, col) in decoded.column_iter().enumerate() {
            let m = Matrix3::from_fn(|a, b| col[3 * a + b]);
            nine_orthonormal = nine_orthonormal.max(orthonormal_error(&m));
            nine_det = nine_det.max((m.determinant() - 1.0).abs());
            if on_samples {
                nine_angle = nine_angle.max(angle_between(&polar(&m), &rotations[j]));
            }
        }
    }
    Ok(OrientationRow {
        motion: motion.to_owned(),
        order: n,
        log_angle,
        log_orthonormal,
        log_det,
        nine_angle,
        nine_orthonormal,
        nine_det,
    })
}

/// The evidence on every motion at [`ORIENTATION_ORDERS`].
pub fn orientation() -> Result<OrientationEvidence> {
    let rows = motions()
        .iter()
        .flat_map(|(name, truth)| {
            ORIENTATION_ORDERS
                .iter()
                .map(move |&n| row(name, truth.as_ref(), n))
        })
        .collect::<vap_core::Result<Vec<_>>>()
        .map_err(|e| CliError::core("orientations", e))?;
    Ok(OrientationEvidence { rows })
}

fn sci(v: Real) -> String {
    format!("{v:.1e}")
}

/// The report's section.
pub fn report_orientation(s: &mut String, o: &OrientationEvidence) {
    let _ = writeln!(s, "\n## Orientations\n");
    let _ = writeln!(
        s,
        "Synthetic tool motions with known rotations (300 frames, as 10 s of JIGSAWS at 30 Hz), \
         N-Bernstein with automatic δ at order n: *rotation vectors* (the log map relative to \
         the first frame, unwrapped — `--group pose`, docs/method.md §15) against the *nine* \
         matrix entries encoded as free dims. Worst angle against the truth at the samples (rad; \
         for the nine dims after replacing each matrix by its nearest rotation), and the worst \
         ‖RᵀR − I‖_F and |det R − 1| of the decoded matrices at the samples and on a grid 4× \
         finer.\n"
    );
    let _ = writeln!(
        s,
        "| motion | n | vectors: angle | ‖RᵀR − I‖ | \\|det − 1\\| | nine dims: angle | ‖RᵀR − I‖ | \\|det − 1\\| |\n|---|---|---|---|---|---|---|---|"
    );
    for r in &o.rows {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} |",
            r.motion,
            r.order,
            sci(r.log_angle),
            sci(r.log_orthonormal),
            sci(r.log_det),
            sci(r.nine_angle),
            sci(r.nine_orthonormal),
            sci(r.nine_det),
        );
    }
}
