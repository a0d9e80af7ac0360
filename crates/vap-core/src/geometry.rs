//! Curvature, energy and path length (docs/method.md §8, eqs. 10–12).

use nalgebra::DMatrix;

use crate::{CoreError, Real, Result};

/// Curvature κ_j = sqrt(‖F′‖²‖F″‖² − (F′·F″)²) / ‖F′‖³ per sample, from first and second
/// derivatives (d × m each, any consistent time unit; κ is in 1/length).
///
/// Needs d ≥ 2 ([`CoreError::CurvatureNeedsTwoDims`]). Where the speed is zero κ is undefined:
/// it is `Real::INFINITY` when ‖F′‖ = 0 and ‖F″‖ > 0 (a cusp), and 0 when both vanish (rest).
///
/// ```
/// # use vap_core::geometry::curvature;
/// # use nalgebra::DMatrix;
/// // A circle of radius 2: F′ = (−2 sin, 2 cos), F″ = (−2 cos, −2 sin).
/// let s: Vec<f64> = (0..5).map(|j| j as f64).collect();
/// let d1 = DMatrix::from_fn(2, 5, |c, j| if c == 0 { -2.0 * s[j].sin() } else { 2.0 * s[j].cos() });
/// let d2 = DMatrix::from_fn(2, 5, |c, j| if c == 0 { -2.0 * s[j].cos() } else { -2.0 * s[j].sin() });
/// for k in curvature(&d1, &d2)? { assert!((k - 0.5).abs() < 1e-12); }
/// # Ok::<(), vap_core::CoreError>(())
/// ```
pub fn curvature(d1: &DMatrix<Real>, d2: &DMatrix<Real>) -> Result<Vec<Real>> {
    let d = d1.nrows();
    if d < 2 {
        return Err(CoreError::CurvatureNeedsTwoDims(d));
    }
    if d2.shape() != d1.shape() {
        return Err(CoreError::SizeMismatch {
            what: "second vs first derivative samples",
            expected: d1.ncols(),
            got: d2.ncols(),
        });
    }
    Ok(d1
        .column_iter()
        .zip(d2.column_iter())
        .map(|(v, a)| {
            // Scale out the speed first so huge or tiny units neither overflow nor underflow.
            let speed = v.norm();
            let acc = a.norm();
            if speed == 0.0 {
                return if acc == 0.0 { 0.0 } else { Real::INFINITY };
            }
            let u = v / speed;
            // ‖a‖² − (u·a)² is the squared normal acceleration.
            let along = u.dot(&a);
            let normal_sq = (acc * acc - along * along).max(0.0);
            normal_sq.sqrt() / (speed * speed)
        })
        .collect())
}

/// Why derivatives of finite samples overflowed: positions whose differences overflow (values
/// near f64::MAX), or else time steps so short (subnormal seconds) that dividing by them does.
fn overflowing_derivatives(f: &DMatrix<Real>) -> CoreError {
    let spans_finite = f.row_iter().all(|row| (row.max() - row.min()).is_finite());
    if spans_finite {
        CoreError::TimeStepsTooShort
    } else {
        CoreError::Numerical("positions are too large (differences overflow f64)")
    }
}

/// First and second derivatives of samples (d × m) with respect to real time, by second-order
/// finite differences on non-uniform timestamps (three-point formulas; one-sided at the ends).
///
/// Needs m ≥ 3 and strictly increasing times. Derivatives that overflow f64 (time steps of
/// subnormal seconds, positions near f64::MAX) are a [`CoreError::Numerical`] saying which.
pub fn finite_differences(
    times_secs: &[Real],
    f: &DMatrix<Real>,
) -> Result<(DMatrix<Real>, DMatrix<Real>)> {
    let (d, m) = f.shape();
    if times_secs.len() != m {
        return Err(CoreError::SizeMismatch {
            what: "timestamps vs samples",
            expected: m,
            got: times_secs.len(),
        });
    }
    if m < 3 {
        return Err(CoreError::EmptyDemonstration {
            samples: m,
            dims: d,
        });
    }
    crate::demo::check_times(times_secs)?;
    let mut d1 = DMatrix::zeros(d, m);
    let mut d2 = DMatrix::zeros(d, m);
    let t = times_secs;
    for j in 0..m {
        // The three points used: centred inside, the first/last three at the ends.
        let c = j.clamp(1, m - 2);
        let (t0, t1, t2) = (t[c - 1], t[c], t[c + 1]);
        let (h0, h1) = (t1 - t0, t2 - t1);
        let x = t[j];
        // Derivatives of the Lagrange interpolant through (t0, t1, t2) at x.
        let w0 = (2.0 * x - t1 - t2) / (h0 * (h0 + h1));
        let w1 = -(2.0 * x - t0 - t2) / (h0 * h1);
        let w2 = (2.0 * x - t0 - t1) / (h1 * (h0 + h1));
        let s0 = 2.0 / (h0 * (h0 + h1));
        let s1 = -2.0 / (h0 * h1);
        let s2 = 2.0 / (h1 * (h0 + h1));
        for r in 0..d {
            let (y0, y1, y2) = (f[(r, c - 1)], f[(r, c)], f[(r, c + 1)]);
            d1[(r, j)] = w0 * y0 + w1 * y1 + w2 * y2;
            d2[(r, j)] = s0 * y0 + s1 * y1 + s2 * y2;
        }
    }
    if !(d1.iter().all(|v| v.is_finite()) && d2.iter().all(|v| v.is_finite())) {
        return Err(overflowing_derivatives(f));
    }
    Ok((d1, d2))
}

/// L_Energy = ½ Σ_{j≥2} ‖F_j − F_{j−1}‖² (docs/method.md §8, Appendix C form).
pub fn energy(f: &DMatrix<Real>) -> Real {
    0.5 * steps(f).map(|s| s * s).sum::<Real>()
}

/// L_Path = Σ_{j≥2} ‖F_j − F_{j−1}‖.
pub fn path_length(f: &DMatrix<Real>) -> Real {
    steps(f).sum()
}

fn steps(f: &DMatrix<Real>) -> impl Iterator<Item = Real> + '_ {
    (1..f.ncols()).map(move |j| (f.column(j) - f.column(j - 1)).norm())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finite_differences_exact_on_quadratics_with_uneven_steps() {
        let t = [0.0, 0.1, 0.35, 0.4, 1.0];
        let f = DMatrix::from_fn(1, 5, |_, j| 3.0 * t[j] * t[j] - t[j] + 2.0);
        let (d1, d2) = finite_differences(&t, &f).unwrap();
        for j in 0..5 {
            assert!((d1[(0, j)] - (6.0 * t[j] - 1.0)).abs() < 1e-12, "d1 at {j}");
            assert!((d2[(0, j)] - 6.0).abs() < 1e-10, "d2 at {j}");
        }
    }

    #[test]
    fn circle_raw_curvature_is_inverse_radius() {
        let r = 3.0;
        let m = 2001;
        let t: Vec<Real> = (0..m).map(|j| j as Real / (m - 1) as Real).collect();
        let f = DMatrix::from_fn(2, m, |c, j| {
            let a = 2.0 * std::f64::consts::PI * t[j];
            if c == 0 { r * a.cos() } else { r * a.sin() }
        });
        let (d1, d2) = finite_differences(&t, &f).unwrap();
        let k = curvature(&d1, &d2).unwrap();
        for (j, kj) in k.iter().enumerate().skip(1).take(m - 2) {
            assert!((kj - 1.0 / r).abs() < 1e-4, "kappa at {j} = {kj}");
        }
    }

    #[test]
    fn line_has_zero_curvature_and_known_energy() {
        let f = DMatrix::from_fn(2, 11, |c, j| (c as Real + 1.0) * j as Real);
        let t: Vec<Real> = (0..11).map(|j| j as Real).collect();
        let (d1, d2) = finite_differences(&t, &f).unwrap();
        assert!(curvature(&d1, &d2).unwrap().iter().all(|k| k.abs() < 1e-12));
        assert!((path_length(&f) - 10.0 * 5f64.sqrt()).abs() < 1e-12);
        assert!((energy(&f) - 0.5 * 10.0 * 5.0).abs() < 1e-12);
        assert_eq!(
            curvature(&DMatrix::zeros(1, 3), &DMatrix::zeros(1, 3)),
            Err(CoreError::CurvatureNeedsTwoDims(1))
        );
    }
}
