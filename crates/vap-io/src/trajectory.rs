//! The trajectory a VAP document decodes to: positions at chosen times, with velocities and
//! accelerations, and its CSV and NumPy `.npy` forms. `vap decode`, the editor's "Export
//! trajectory (CSV)" and the Python package write the same columns from this one module.
//!
//! The columns are `t` (seconds on the movement's own clock: from its first sample's time to
//! that plus `duration_secs`), each dim, then `<dim>_vel` (units per second), then `<dim>_acc`
//! (units per second²). A document with an orientation can be written with its orientation
//! dims as rotations ([`Trajectory::with_rotations`]): the nine matrix entries,
//! the angular velocity and the angular acceleration.

use std::fmt::Write as _;

use nalgebra::DMatrix;
use vap_core::Real;
use vap_core::encode::Encoding;
use vap_core::periodic::PeriodicEncoding;
use vap_core::rotation::Orientation;

use crate::encoded::DocumentEncoding;
use crate::error::{IoError, Result, display_name, message_num};
use crate::limits::{MAX_BASIS_VALUES, check_basis_size};

/// How far past either end of the movement a time may lie and still count as that end (a
/// fraction of the duration): times built as start + k/rate overshoot the end by rounding.
pub const END_SLACK: Real = 1e-9;

/// A decoded trajectory: one column of each matrix (d rows, the dims in the document's order)
/// per time.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    /// Seconds on the movement's clock.
    pub t: Vec<Real>,
    /// d × m positions.
    pub positions: DMatrix<Real>,
    /// d × m velocities (per second), when asked for.
    pub velocities: Option<DMatrix<Real>>,
    /// d × m accelerations (per second²), when asked for.
    pub accelerations: Option<DMatrix<Real>>,
}

impl Trajectory {
    /// `t`, each of `dims`, `<dim>_vel` for each (with velocities), `<dim>_acc` (with
    /// accelerations).
    pub fn columns(&self, dims: &[String]) -> Vec<String> {
        let mut columns = vec!["t".to_owned()];
        columns.extend(dims.iter().cloned());
        if self.velocities.is_some() {
            columns.extend(dims.iter().map(|d| format!("{d}_vel")));
        }
        if self.accelerations.is_some() {
            columns.extend(dims.iter().map(|d| format!("{d}_acc")));
        }
        columns
    }

    /// The matrices in column order: positions, then velocities and accelerations if present.
    pub fn curves(&self) -> Vec<&DMatrix<Real>> {
        std::iter::once(&self.positions)
            .chain(self.velocities.as_ref())
            .chain(self.accelerations.as_ref())
            .collect()
    }

    /// A header line of [`Self::columns`] of `dims` (quoted where a name holds a comma, a quote or a
    /// line break), then one row per time; numbers in shortest round-trip form, so reading
    /// the CSV back gives the same f64 values.
    pub fn to_csv(&self, dims: &[String]) -> String {
        self.to_csv_with(&self.columns(dims))
    }

    /// As [`Self::to_csv`], with the header `columns` (one name per column, `t` first).
    pub fn to_csv_with(&self, columns: &[String]) -> String {
        let curves = self.curves();
        let mut out = columns
            .iter()
            .map(|c| csv_field(c))
            .collect::<Vec<_>>()
            .join(",");
        out.push('\n');
        for (j, t) in self.t.iter().enumerate() {
            let _ = write!(out, "{t}");
            for m in &curves {
                for v in m.column(j).iter() {
                    let _ = write!(out, ",{v}");
                }
            }
            out.push('\n');
        }
        out
    }

    /// NumPy's .npy format, version 1.0: the magic, a header dict padded so the data starts at
    /// a multiple of 64 bytes, then the m × [`Self::columns`] float64 values in C order,
    /// little-endian.
    pub fn to_npy(&self) -> Vec<u8> {
        let curves = self.curves();
        let cols = 1 + curves.iter().map(|m| m.nrows()).sum::<usize>();
        let mut header = format!(
            "{{'descr': '<f8', 'fortran_order': False, 'shape': ({}, {cols}), }}",
            self.t.len()
        );
        // magic (6) + version (2) + header length (2) + header, ending in '\n'.
        let unpadded = 10 + header.len() + 1;
        header.push_str(&" ".repeat((64 - unpadded % 64) % 64));
        header.push('\n');
        // A header of a few dozen characters always fits the u16 length field.
        let len = u16::try_from(header.len()).unwrap_or(u16::MAX);
        let mut out = Vec::with_capacity(10 + header.len() + 8 * cols * self.t.len());
        out.extend_from_slice(b"\x93NUMPY\x01\x00");
        out.extend_from_slice(&len.to_le_bytes());
        out.extend_from_slice(header.as_bytes());
        for (j, t) in self.t.iter().enumerate() {
            out.extend_from_slice(&t.to_le_bytes());
            for m in &curves {
                for v in m.column(j).iter() {
                    out.extend_from_slice(&v.to_le_bytes());
                }
            }
        }
        out
    }
}

/// A trajectory whose orientation dims are written as rotations (docs/method.md §15), and the
/// names of its columns.
#[derive(Debug, Clone, PartialEq)]
pub struct PoseTrajectory {
    /// Positions: the other dims, with the orientation's dims replaced by the nine entries of
    /// the rotation matrix (row-major, `<base>r1` … `<base>r9`); velocities and accelerations:
    /// the other dims, with the orientation's replaced by the angular velocity (rad/s, in the
    /// reference's frame, `<base>wx` …) and its derivative (`<base>wx_acc` …).
    pub trajectory: Trajectory,
    /// The position columns' names (without `t`).
    pub position_names: Vec<String>,
    /// Every column's name, `t` first.
    pub columns: Vec<String>,
}

impl Trajectory {
    /// This trajectory of `dims` with `orientation`'s dims turned into rotations.
    ///
    /// The prefix `<base>` of the new columns is the first orientation dim's name without its
    /// chart's first suffix (`slave_right_qw` → `slave_right_`, `slave_right_rx` →
    /// `slave_right_`), else that name and `_`.
    pub fn with_rotations(&self, dims: &[String], orientation: &Orientation) -> PoseTrajectory {
        let turn = orientation.dims();
        let first = dims.get(turn.start).map_or("", String::as_str);
        let suffix = orientation
            .chart
            .dim_suffixes()
            .first()
            .copied()
            .unwrap_or("");
        let base = first
            .strip_suffix(suffix)
            .filter(|_| !suffix.is_empty())
            .map_or_else(|| format!("{first}_"), str::to_owned);
        let names = |suffixes: &[&str]| -> Vec<String> {
            suffixes.iter().map(|s| format!("{base}{s}")).collect()
        };
        let spliced = |inner: Vec<String>, outer: &dyn Fn(&String) -> String| -> Vec<String> {
            dims[..turn.start]
                .iter()
                .map(outer)
                .chain(inner)
                .chain(dims[turn.end..].iter().map(outer))
                .collect()
        };
        // Each column j of `mat` with the orientation's rows replaced by `inner[j]`.
        let splice = |mat: &DMatrix<Real>, inner: &[Vec<Real>]| {
            let rows = inner.first().map_or(0, Vec::len);
            let kept = mat.nrows() - turn.len();
            DMatrix::from_fn(kept + rows, mat.ncols(), |i, j| {
                if i < turn.start {
                    mat[(i, j)]
                } else if i < turn.start + rows {
                    inner[j][i - turn.start]
                } else {
                    mat[(i - rows + turn.len(), j)]
                }
            })
        };
        let column = |mat: &DMatrix<Real>, j: usize| -> Vec<Real> {
            mat.column(j).iter().copied().collect()
        };
        let entries = ["r1", "r2", "r3", "r4", "r5", "r6", "r7", "r8", "r9"];
        let position_names = spliced(names(&entries), &|d| d.clone());
        // Row-major entries: nalgebra stores columns, so the transpose's.
        let rotations: Vec<Vec<Real>> = (0..self.t.len())
            .map(|j| {
                let r = orientation
                    .rotation_at(&column(&self.positions, j))
                    .transpose();
                r.iter().copied().collect()
            })
            .collect();
        let positions = splice(&self.positions, &rotations);
        let mut columns = vec!["t".to_owned()];
        columns.extend(position_names.iter().cloned());
        let velocities = self.velocities.as_ref().map(|vel| {
            let w: Vec<Vec<Real>> = (0..self.t.len())
                .map(|j| {
                    let w = orientation
                        .angular_velocity_at(&column(&self.positions, j), &column(vel, j));
                    w.as_slice().to_vec()
                })
                .collect();
            columns.extend(spliced(names(&["wx", "wy", "wz"]), &|d| format!("{d}_vel")));
            splice(vel, &w)
        });
        let accelerations = self.accelerations.as_ref().and_then(|acc| {
            let vel = self.velocities.as_ref()?;
            let alpha: Vec<Vec<Real>> = (0..self.t.len())
                .map(|j| {
                    let a = orientation.angular_acceleration_at(
                        &column(&self.positions, j),
                        &column(vel, j),
                        &column(acc, j),
                    );
                    a.as_slice().to_vec()
                })
                .collect();
            columns.extend(spliced(names(&["wx_acc", "wy_acc", "wz_acc"]), &|d| {
                format!("{d}_acc")
            }));
            Some(splice(acc, &alpha))
        });
        PoseTrajectory {
            trajectory: Trajectory {
                t: self.t.clone(),
                positions,
                velocities,
                accelerations,
            },
            position_names,
            columns,
        }
    }
}

/// A CSV header field, quoted where it holds a comma, a quote or a line break.
fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_owned()
    }
}

/// The times start + k/`rate` for every k with k/rate ≤ the duration (up to [`END_SLACK`]):
/// from the movement's start to its end, the end included when the rate divides the duration.
/// `source_name` names the rate in messages (`--rate`, `rate`).
///
/// Refuses, with [`IoError::Trajectory`]: a rate that is not a positive number; more times than
/// an order-`order` basis may be evaluated at ([`check_basis_size`]).
pub fn times_at_rate(
    source_name: &str,
    clock: Clock,
    rate: Real,
    order: usize,
) -> Result<Vec<Real>> {
    let refuse = |problem: String| IoError::Trajectory {
        source_name: display_name(source_name),
        problem,
    };
    if !(rate.is_finite() && rate > 0.0) {
        return Err(refuse(format!(
            "sample rate must be a positive number of Hz: {}",
            message_num(rate)
        )));
    }
    let steps = (clock.duration_secs * rate * (1.0 + END_SLACK)).floor();
    // ≥ 0, maybe +∞; from 1e12 samples on no order fits the basis size limit, so the count is
    // reported without converting it.
    if steps.is_nan() || steps >= 1e12 {
        return Err(refuse(format!(
            "{} Hz over {} s gives {:.3e} samples, over the limit of {MAX_BASIS_VALUES} basis \
             values: lower the rate",
            message_num(rate),
            message_num(clock.duration_secs),
            steps + 1.0
        )));
    }
    let count = steps as usize + 1;
    check_basis_size(count, order).map_err(refuse)?;
    Ok((0..count)
        .map(|k| clock.start_secs + k as Real / rate)
        .collect())
}

/// The most times a periodic encoding is decoded at in one call (an open basis is bounded by
/// its basis matrix instead, [`check_basis_size`]).
pub const MAX_PERIODIC_TIMES: usize = 2_000_000;

/// The times `start_secs + k/rate` from a periodic movement's start to `until_secs` (up to
/// [`END_SLACK`] of the span): a periodic encoding decodes past its recording, it repeats.
/// `names` are the rate's and the end's names in messages (`("--rate", "--until")`,
/// `("rate", "until")`).
///
/// Refuses, with [`IoError::Trajectory`]: a rate that is not a positive number, an end not
/// after the start, more than [`MAX_PERIODIC_TIMES`] times (counted in f64 first: a span times
/// a rate can overflow any integer).
pub fn times_until(
    names: (&str, &str),
    start_secs: Real,
    until_secs: Real,
    rate: Real,
) -> Result<Vec<Real>> {
    let refuse = |name: &str, problem: String| IoError::Trajectory {
        source_name: display_name(name),
        problem,
    };
    if !(rate.is_finite() && rate > 0.0) {
        return Err(refuse(
            names.0,
            format!(
                "sample rate must be a positive number of Hz: {}",
                message_num(rate)
            ),
        ));
    }
    if !(until_secs.is_finite() && until_secs > start_secs) {
        return Err(refuse(
            names.1,
            format!(
                "must be after the start, {}, got {}",
                message_num(start_secs),
                message_num(until_secs)
            ),
        ));
    }
    let steps = ((until_secs - start_secs) * rate * (1.0 + END_SLACK)).floor();
    if steps.is_nan() || steps >= MAX_PERIODIC_TIMES as Real {
        return Err(refuse(
            names.0,
            format!(
                "{:.0} times from {} to {}: at most {MAX_PERIODIC_TIMES}",
                steps + 1.0,
                message_num(start_secs),
                message_num(until_secs)
            ),
        ));
    }
    // 0 ≤ steps < MAX_PERIODIC_TIMES: the conversion is exact.
    let count = steps as usize + 1;
    Ok((0..count).map(|k| start_secs + k as Real / rate).collect())
}

/// A periodic encoding's positions at `times` (any seconds: it repeats) and, for `derivatives`
/// 1 or 2, velocities and accelerations; `source_name` names the times in messages.
///
/// Refuses, with [`IoError::Trajectory`]: more than [`MAX_PERIODIC_TIMES`] times, or more than
/// the basis size limit allows ([`check_basis_size`]); with [`IoError::Core`] what the core
/// refuses.
pub fn decode_periodic_trajectory(
    source_name: &str,
    encoding: &PeriodicEncoding,
    times: &[Real],
    derivatives: u8,
) -> Result<Trajectory> {
    let refuse = |problem: String| IoError::Trajectory {
        source_name: display_name(source_name),
        problem,
    };
    if times.len() > MAX_PERIODIC_TIMES {
        return Err(refuse(format!(
            "{} times: at most {MAX_PERIODIC_TIMES}",
            times.len()
        )));
    }
    check_basis_size(times.len(), encoding.basis().order()).map_err(refuse)?;
    let d = encoding
        .decode_with_derivatives(times)
        .map_err(|source| IoError::Core {
            source_name: display_name(source_name),
            source,
        })?;
    Ok(Trajectory {
        t: times.to_vec(),
        positions: d.positions,
        velocities: (derivatives >= 1).then_some(d.velocity),
        accelerations: (derivatives >= 2).then_some(d.acceleration),
    })
}

/// The times a movement starts and lasts, on its own clock.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Clock {
    /// The first sample's time.
    pub start_secs: Real,
    /// From the first sample to the last.
    pub duration_secs: Real,
}

impl From<&DocumentEncoding> for Clock {
    fn from(read: &DocumentEncoding) -> Self {
        Self {
            start_secs: read.start_secs,
            duration_secs: read.duration_secs,
        }
    }
}

/// Positions of `encoding` at `times` (seconds on the movement's `clock`) and, for
/// `derivatives` 1 or 2, velocities and accelerations; `source_name` names the times in
/// messages.
///
/// Refuses, with [`IoError::Trajectory`]: a time outside the movement (beyond [`END_SLACK`] of
/// its duration; "time k of m" counts from 1), derivatives that overflow f64 (a very short
/// movement divides by T and T²); with [`IoError::Core`] what the core refuses.
pub fn decode_trajectory(
    source_name: &str,
    encoding: &Encoding,
    clock: Clock,
    times: &[Real],
    derivatives: u8,
) -> Result<Trajectory> {
    let Clock {
        start_secs: start,
        duration_secs: duration,
    } = clock;
    let end = start + duration;
    let refuse = |problem: String| IoError::Trajectory {
        source_name: display_name(source_name),
        problem,
    };
    let t_norm = times
        .iter()
        .enumerate()
        .map(|(j, &t)| {
            let u = (t - start) / duration;
            if u.is_finite() && (-END_SLACK..=1.0 + END_SLACK).contains(&u) {
                Ok(u.clamp(0.0, 1.0))
            } else {
                Err(refuse(format!(
                    "time {} of {} is {} s, outside the movement's {} s to {} s",
                    j + 1,
                    times.len(),
                    message_num(t),
                    message_num(start),
                    message_num(end)
                )))
            }
        })
        .collect::<Result<Vec<_>>>()?;
    let core = |source| IoError::Core {
        source_name: display_name(source_name),
        source,
    };
    let trajectory = |positions, velocities, accelerations| Trajectory {
        t: times.to_vec(),
        positions,
        velocities,
        accelerations,
    };
    if derivatives == 0 {
        let positions = encoding.decode(&t_norm).map_err(core)?;
        return Ok(trajectory(positions, None, None));
    }
    let d = encoding
        .decode_with_derivatives(&t_norm, duration)
        .map_err(core)?;
    let overflow = d.velocity.iter().any(|v| !v.is_finite())
        || (derivatives >= 2 && d.acceleration.iter().any(|v| !v.is_finite()));
    if overflow {
        return Err(refuse(format!(
            "the derivatives overflow f64 over a movement of {} s",
            message_num(duration)
        )));
    }
    Ok(trajectory(
        d.positions,
        Some(d.velocity),
        (derivatives >= 2).then_some(d.acceleration),
    ))
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]

    use super::*;
    use crate::encoded::{FitRecord, document_of, encoding_of};
    use vap_core::basis::Basis;
    use vap_core::encode::Endpoints;

    fn document() -> (DocumentEncoding, Vec<String>) {
        let spec = vap_core::synth::example("passage").unwrap();
        let demo = vap_core::synth::synthesize(&spec).unwrap();
        let basis = Basis::nbernstein(12, 80.0).unwrap();
        let enc = vap_core::encode::encode(&demo, &basis, Endpoints::Pinned).unwrap();
        let record = FitRecord {
            fit: vap_core::near::Fit::Free,
            reach: None,
            reach_limit: None,
            delta_auto: false,
        };
        let doc = document_of(&demo, &enc, &record).unwrap();
        (encoding_of("doc.json", &doc).unwrap(), doc.dims.clone())
    }

    #[test]
    fn columns_csv_and_npy_agree_and_the_csv_round_trips() {
        let (read, dims) = document();
        let order = read.encoding.basis().order();
        let times = times_at_rate("--rate", (&read).into(), 50.0, order).unwrap();
        assert!((times[0] - read.start_secs).abs() < 1e-12);
        assert!(*times.last().unwrap() <= read.start_secs + read.duration_secs * (1.0 + 1e-9));
        let tr = decode_trajectory("--rate", &read.encoding, (&read).into(), &times, 2).unwrap();
        let columns = tr.columns(&dims);
        assert_eq!(columns.len(), 1 + 3 * dims.len());
        assert_eq!(columns[1 + dims.len()], format!("{}_vel", dims[0]));
        assert_eq!(columns[1 + 2 * dims.len()], format!("{}_acc", dims[0]));
        let csv = tr.to_csv(&dims);
        let mut lines = csv.lines();
        assert_eq!(lines.next().unwrap(), columns.join(","));
        let rows: Vec<Vec<f64>> = lines
            .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
            .collect();
        assert_eq!(rows.len(), times.len());
        for (j, row) in rows.iter().enumerate() {
            assert_eq!(row[0].to_bits(), times[j].to_bits());
            assert_eq!(row[1].to_bits(), tr.positions[(0, j)].to_bits());
            let acc = tr.accelerations.as_ref().unwrap();
            assert_eq!(
                row[row.len() - 1].to_bits(),
                acc[(dims.len() - 1, j)].to_bits()
            );
        }
        let npy = tr.to_npy();
        let header_len = usize::from(u16::from_le_bytes([npy[8], npy[9]]));
        assert_eq!((10 + header_len) % 64, 0);
        assert_eq!(npy.len(), 10 + header_len + 8 * times.len() * columns.len());
    }

    #[test]
    fn times_outside_the_movement_and_bad_rates_are_refused() {
        let (read, _) = document();
        let late = read.start_secs + 2.0 * read.duration_secs;
        let clock = Clock::from(&read);
        let err = decode_trajectory("t.txt", &read.encoding, clock, &[read.start_secs, late], 0)
            .unwrap_err()
            .to_string();
        assert!(err.starts_with("t.txt: time 2 of 2 is "), "{err}");
        assert!(decode_trajectory("t", &read.encoding, clock, &[f64::NAN], 1).is_err());
        let tiny = Clock {
            start_secs: 0.0,
            duration_secs: 1e-300,
        };
        let err = decode_trajectory("t", &read.encoding, tiny, &[0.5e-300], 2).unwrap_err();
        assert!(err.to_string().contains("overflow"), "{err}");
        let rate = |hz| {
            times_at_rate("rate", clock, hz, read.encoding.basis().order())
                .unwrap_err()
                .to_string()
        };
        assert_eq!(
            rate(0.0),
            "rate: sample rate must be a positive number of Hz: 0"
        );
        assert_eq!(
            rate(f64::INFINITY),
            "rate: sample rate must be a positive number of Hz: inf"
        );
        assert!(
            rate(1e300).starts_with("rate: 1e300 Hz over "),
            "{}",
            rate(1e300)
        );
        assert!(
            rate(1e9).contains("needs a basis matrix of"),
            "{}",
            rate(1e9)
        );
    }

    #[test]
    fn both_charts_write_the_same_rotations_velocities_and_names() {
        use nalgebra::{Matrix3, Vector3};
        use vap_core::rotation::{Chart, RotationTrack, exp};
        // A gripper dim after the orientation, so the splice keeps what follows it.
        let truth = |s: Real| exp(&Vector3::new(0.3 * s, -0.5 * s * s, 2.0 * s));
        let (m, h) = (201, 1e-3);
        let t: Vec<Real> = (0..m).map(|j| j as Real / (m - 1) as Real).collect();
        let rotations: Vec<Matrix3<Real>> = t.iter().map(|&s| truth(s)).collect();
        let mut written = Vec::new();
        for chart in Chart::ALL {
            let track = RotationTrack::in_chart(&rotations, chart).unwrap();
            let k = chart.dim_count();
            let positions = DMatrix::from_fn(k + 2, m, |i, j| match i {
                0 => 5.0 * t[j],
                i if i <= k => track.coordinates[(i - 1, j)],
                _ => 0.25,
            });
            // Derivatives of the coordinates by central differences, the ends one-sided.
            let derivative = |f: &DMatrix<Real>| {
                DMatrix::from_fn(f.nrows(), m, |i, j| {
                    let (a, b) = (j.saturating_sub(1), (j + 1).min(m - 1));
                    (f[(i, b)] - f[(i, a)]) / (t[b] - t[a])
                })
            };
            let velocities = derivative(&positions);
            let trajectory = Trajectory {
                t: t.clone(),
                positions: positions.clone(),
                velocities: Some(velocities),
                accelerations: None,
            };
            let dims: Vec<String> = std::iter::once("arm_x".to_owned())
                .chain(chart.dim_suffixes().iter().map(|s| format!("arm_{s}")))
                .chain(["grip".to_owned()])
                .collect();
            let o = vap_core::rotation::Orientation::of_track(&track, 1);
            let pose = trajectory.with_rotations(&dims, &o);
            assert_eq!(pose.position_names[1], "arm_r1");
            assert_eq!(pose.position_names[10], "grip");
            assert_eq!(pose.columns[13], "arm_wx");
            assert_eq!(pose.columns.last().map(String::as_str), Some("grip_vel"));
            let p = &pose.trajectory.positions;
            assert_eq!(p.nrows(), 11);
            for j in 0..m {
                let r = Matrix3::from_fn(|a, b| p[(1 + 3 * a + b, j)]);
                assert!(vap_core::rotation::angle_between(&r, &rotations[j]) < 1e-12);
                assert_eq!((p[(0, j)], p[(10, j)]), (5.0 * t[j], 0.25));
            }
            // The angular velocity of the true motion (differences of the rotations), at
            // interior samples: the coordinates' differences give it to O(h²).
            let v = pose.trajectory.velocities.unwrap();
            assert_eq!(v.nrows(), 5);
            for j in [40, 100, 160] {
                let s = t[j];
                let d = (truth(s + h) - truth(s - h)) / (2.0 * h) * truth(s).transpose();
                let w = Vector3::new(d[(2, 1)], d[(0, 2)], d[(1, 0)]);
                let got = Vector3::new(v[(1, j)], v[(2, j)], v[(3, j)]);
                assert!(
                    (got - w).norm() < 1e-3 * w.norm(),
                    "{chart:?} at {s}: {got} vs {w}"
                );
            }
            written.push(pose.trajectory.positions);
        }
        assert!((&written[0] - &written[1]).amax() < 1e-12);
    }
}
