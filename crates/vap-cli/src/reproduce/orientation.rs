//! Orientations in `vap reproduce` (docs/reproduction.md, "Orientations"; docs/method.md §15):
//! synthetic tool motions with known rotations, encoded as unit quaternions (what `--group
//! pose` does), as rotation vectors (the log map) and as the nine matrix entries as free dims;
//! the angle of each decoding against the truth, and how far the decoded matrices are from
//! rotations, at the samples and on a grid four times finer.

use std::fmt::Write as _;

use nalgebra::{DMatrix, Matrix3, Vector3};
use serde::Serialize;
use vap_core::delta::encode_auto;
use vap_core::encode::Endpoints;
use vap_core::rotation::{Chart, RotationTrack, angle_between, exp};
use vap_core::{Demonstration, Real};

use super::stats::table;
use crate::error::{CliError, Result};

/// The orders compared.
pub const ORIENTATION_ORDERS: [usize; 3] = [10, 20, 30];
/// Frames of each motion (10 s at JIGSAWS's 30 Hz).
const FRAMES: usize = 300;

/// How one encoding of a motion decodes: the worst angle against the truth at the samples
/// (rad; for the nine free dims after replacing each matrix by its nearest rotation), and the
/// worst of ‖RᵀR − I‖_F and |det R − 1| over the samples and the finer grid.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Decoded {
    pub angle: Real,
    pub rotation_error: Real,
}

/// One motion at one order.
#[derive(Debug, Clone, Serialize)]
pub struct OrientationRow {
    pub motion: String,
    pub order: usize,
    /// Unit quaternions (four dims, `--group pose`).
    pub quaternion: Decoded,
    /// Rotation vectors (three dims, the log map unwrapped).
    pub vector: Decoded,
    /// The nine matrix entries as free dims.
    pub nine: Decoded,
}

/// The orientation evidence.
#[derive(Debug, Clone, Serialize)]
pub struct OrientationEvidence {
    pub rows: Vec<OrientationRow>,
}

/// A named motion: its rotation at s ∈ [0, 1].
type Motion = (&'static str, Box<dyn Fn(Real) -> Matrix3<Real>>);

/// The motions: a wrist sweep, one and a half turns about a wandering axis, three turns about
/// a fixed axis, a slow drift with a 1 Hz wobble.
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
            "3 turns, fixed axis",
            Box::new(|s: Real| {
                let axis = Vector3::new(0.2, 0.1, 1.0).normalize();
                exp(&(axis * (3.0 * std::f64::consts::TAU * s)))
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

/// How far `r` is from a rotation: the worse of ‖RᵀR − I‖_F and |det R − 1|.
fn rotation_error(r: &Matrix3<Real>) -> Real {
    (r.transpose() * r - Matrix3::identity())
        .norm()
        .max((r.determinant() - 1.0).abs())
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

/// Encodes `coordinates` (k × m, one column per sample) at order `n` and measures what
/// `rotation` makes of each decoded column against `truth`.
fn decoded(
    name: &str,
    t: &[Real],
    coordinates: DMatrix<Real>,
    n: usize,
    truth: &[Matrix3<Real>],
    rotation: &dyn Fn(&[Real]) -> Matrix3<Real>,
    nearest: &dyn Fn(&Matrix3<Real>) -> Matrix3<Real>,
) -> vap_core::Result<Decoded> {
    let (encoding, _) = encode_auto(&demo(name, t, coordinates)?, n, Endpoints::Pinned)?;
    let s: Vec<Real> = (0..FRAMES)
        .map(|j| j as Real / (FRAMES - 1) as Real)
        .collect();
    let fine: Vec<Real> = (0..=4 * (FRAMES - 1))
        .map(|j| j as Real / (4 * (FRAMES - 1)) as Real)
        .collect();
    let mut out = Decoded {
        angle: 0.0,
        rotation_error: 0.0,
    };
    for (on_samples, grid) in [(true, &s), (false, &fine)] {
        let decoded = encoding.decode(grid)?;
        for (j, col) in decoded.column_iter().enumerate() {
            let r = rotation(col.as_slice());
            out.rotation_error = out.rotation_error.max(rotation_error(&r));
            if on_samples {
                out.angle = out.angle.max(angle_between(&nearest(&r), &truth[j]));
            }
        }
    }
    Ok(out)
}

fn row(
    motion: &str,
    truth: &dyn Fn(Real) -> Matrix3<Real>,
    n: usize,
) -> vap_core::Result<OrientationRow> {
    let t: Vec<Real> = (0..FRAMES).map(|j| j as Real / 30.0).collect();
    let rotations: Vec<Matrix3<Real>> = (0..FRAMES)
        .map(|j| truth(j as Real / (FRAMES - 1) as Real))
        .collect();
    let chart = |chart: Chart| -> vap_core::Result<Decoded> {
        let track = RotationTrack::in_chart(&rotations, chart)?;
        let coordinates = track.coordinates.clone();
        decoded(
            motion,
            &t,
            coordinates,
            n,
            &rotations,
            &|c| track.rotation(c),
            &|r| *r,
        )
    };
    // Nine free dims, row-major.
    let nine = DMatrix::from_fn(9, FRAMES, |k, j| rotations[j][(k / 3, k % 3)]);
    Ok(OrientationRow {
        motion: motion.to_owned(),
        order: n,
        quaternion: chart(Chart::Quaternion)?,
        vector: chart(Chart::Vector)?,
        nine: decoded(
            motion,
            &t,
            nine,
            n,
            &rotations,
            &|c| Matrix3::from_fn(|a, b| c[3 * a + b]),
            &polar,
        )?,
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
         N-Bernstein with automatic δ at order n, the orientation relative to the first frame as \
         *unit quaternions* (four dims, hemisphere-continuous, decoded through q/\\|q\\| — \
         `--group pose`, docs/method.md §15), as *rotation vectors* (three dims, the log map \
         unwrapped, decoded through exp) and as the *nine* matrix entries encoded as free dims. \
         Angle: the worst angle against the truth at the samples (rad; for the nine dims after \
         replacing each matrix by its nearest rotation). Off SO(3): the worst of ‖RᵀR − I‖_F and \
         \\|det R − 1\\| of the decoded matrices at the samples and on a grid 4× finer.\n"
    );
    table(
        s,
        &[
            "motion",
            "n",
            "quaternions: angle",
            "off SO(3)",
            "vectors: angle",
            "off SO(3)",
            "nine dims: angle",
            "off SO(3)",
        ],
        o.rows.iter().map(|r| {
            [
                r.motion.clone(),
                r.order.to_string(),
                sci(r.quaternion.angle),
                sci(r.quaternion.rotation_error),
                sci(r.vector.angle),
                sci(r.vector.rotation_error),
                sci(r.nine.angle),
                sci(r.nine.rotation_error),
            ]
        }),
    );
}
