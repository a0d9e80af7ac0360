//! Periodic VAPs (docs/method.md §17): a closed attention polygon for repeated movements.
//!
//! One cycle is the phase φ ∈ [0, 1) of a circle; the n attention points sit at φ_i = i/n and
//! there is no source or sink. Each point is weighted by a von Mises bump of concentration
//! κ = δ/(4π²) — the circle's Gaussian: near its centre κ·cos 2π(φ − φ_i) ≈ κ − δ(φ − φ_i)²/2,
//! the Gaussian of precision δ of the open N-Bernstein basis — and the weights are normalised,
//!
//! ```text
//! z_i(φ) = exp(κ cos 2π(φ − φ_i)) / Σ_j exp(κ cos 2π(φ − φ_j)),
//! ```
//!
//! so the basis is positive and sums to one: the curve F(φ) = P·z(φ) stays inside the closed
//! polygon's hull and a dragged point pulls the curve near it, as the open VAPs do. Every z_i is
//! analytic and exactly periodic, so position, velocity and acceleration are continuous across
//! the wrap to rounding; a truncated sum of wrapped Gaussians would be periodic only up to its
//! truncation. The open basis's Bernstein factor exists to pin the ends; a cycle has none.
//! Evaluation is in log space (log-sum-exp), so no κ over- or underflows.
//!
//! Fitting is least squares by SVD (the design is ill-conditioned at small δ, where every bump
//! is nearly flat); δ is searched on a log grid over [0.1, 1e5] with Brent's refinement of the
//! best cell, as the open basis's automatic δ (§3). A demonstration of several cycles is
//! fitted with all its samples at their phase (t − t₀)/T mod 1.

use nalgebra::DMatrix;

use crate::{CoreError, Demonstration, Real, Result};

const TAU: Real = std::f64::consts::TAU;

/// The smallest and largest δ of the search.
pub const DELTA_RANGE: (Real, Real) = (0.1, 1e5);
/// Points of the search's log grid.
const DELTA_GRID: usize = 31;
/// Brent steps in the best cell, at most.
const DELTA_REFINE: usize = 30;
/// Brent's tolerance in log₁₀ δ.
const DELTA_TOL_LOG10: Real = 1e-6;

/// The periodic basis of n functions (n ≥ 3) at precision δ.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PeriodicBasis {
    order: usize,
    delta: Real,
}

/// Values and phase derivatives of the basis, each m × n (row j is phase j).
#[derive(Debug, Clone, PartialEq)]
pub struct PeriodicValues {
    pub values: DMatrix<Real>,
    pub d1: DMatrix<Real>,
    pub d2: DMatrix<Real>,
}

impl PeriodicBasis {
    /// n functions (the polygon's n points), δ > 0 and finite.
    pub fn new(order: usize, delta: Real) -> Result<Self> {
        if order < 3 {
            return Err(CoreError::SizeMismatch {
                what: "periodic order (at least 3 points for a closed polygon)",
                expected: 3,
                got: order,
            });
        }
        if !(delta.is_finite() && delta > 0.0) {
            return Err(CoreError::NonFinite {
                what: "periodic δ",
                index: 0,
                value: delta,
            });
        }
        Ok(Self { order, delta })
    }

    /// n, the number of points.
    pub fn order(&self) -> usize {
        self.order
    }

    /// δ.
    pub fn delta(&self) -> Real {
        self.delta
    }

    /// The von Mises concentration κ = δ/(4π²).
    pub fn kappa(&self) -> Real {
        self.delta / (TAU * TAU)
    }

    /// z(φ) at every phase (any real φ: the basis has period 1), m × n.
    pub fn columns(&self, phases: &[Real]) -> DMatrix<Real> {
        self.evaluate(phases, false).values
    }

    /// Values, d/dφ and d²/dφ² at every phase.
    pub fn eval_with_derivatives(&self, phases: &[Real]) -> PeriodicValues {
        self.evaluate(phases, true)
    }

    fn evaluate(&self, phases: &[Real], derivatives: bool) -> PeriodicValues {
        let (m, n) = (phases.len(), self.order);
        let kappa = self.kappa();
        let mut values = DMatrix::zeros(m, n);
        let (mut d1, mut d2) = if derivatives {
            (DMatrix::zeros(m, n), DMatrix::zeros(m, n))
        } else {
            (DMatrix::zeros(0, 0), DMatrix::zeros(0, 0))
        };
        let mut s = vec![0.0; n];
        let mut s1 = vec![0.0; n];
        let mut s2 = vec![0.0; n];
        for (j, &phi) in phases.iter().enumerate() {
            let phi = phi.rem_euclid(1.0);
            let mut top = Real::NEG_INFINITY;
            for i in 0..n {
                let (sin, cos) = (TAU * (phi - i as Real / n as Real)).sin_cos();
                s[i] = kappa * cos;
                s1[i] = -TAU * kappa * sin;
                s2[i] = -TAU * TAU * kappa * cos;
                top = top.max(s[i]);
            }
            let total: Real = s.iter().map(|&v| (v - top).exp()).sum();
            let mut mean1 = 0.0;
            for i in 0..n {
                let z = (s[i] - top).exp() / total;
                values[(j, i)] = z;
                mean1 += z * s1[i];
            }
            if derivatives {
                // z′ = z (s′ − m₁), m₁ = Σ z s′; z″ = z ((s′ − m₁)² + s″ − m₂),
                // m₂ = Σ z ((s′ − m₁)² + s″) (the derivative of m₁).
                let mut mean2 = 0.0;
                for i in 0..n {
                    let c = s1[i] - mean1;
                    mean2 += values[(j, i)] * (c * c + s2[i]);
                }
                for i in 0..n {
                    let z = values[(j, i)];
                    let c = s1[i] - mean1;
                    d1[(j, i)] = z * c;
                    d2[(j, i)] = z * (c * c + s2[i] - mean2);
                }
            }
        }
        PeriodicValues { values, d1, d2 }
    }
}

/// A periodic encoding: the closed polygon P (d × n) of a basis, and the clock that maps time
/// to phase.
#[derive(Debug, Clone, PartialEq)]
pub struct PeriodicEncoding {
    basis: PeriodicBasis,
    points: DMatrix<Real>,
    start_secs: Real,
    period_secs: Real,
    /// ‖F − P·Z‖_F on the samples it was fitted to.
    l2: Real,
    rmse: Real,
}

/// Positions and time derivatives (per second, per second²), each d × m.
#[derive(Debug, Clone, PartialEq)]
pub struct PeriodicDecoded {
    pub positions: DMatrix<Real>,
    pub velocity: DMatrix<Real>,
    pub acceleration: DMatrix<Real>,
}

impl PeriodicEncoding {
    /// An encoding from given points (d × n), period and start.
    pub fn from_points(
        basis: PeriodicBasis,
        points: DMatrix<Real>,
        start_secs: Real,
        period_secs: Real,
    ) -> Result<Self> {
        if points.ncols() != basis.order() || points.nrows() == 0 {
            return Err(CoreError::SizeMismatch {
                what: "periodic points vs basis functions",
                expected: basis.order(),
                got: points.ncols(),
            });
        }
        if let Some(&v) = points.iter().find(|v| !v.is_finite()) {
            return Err(CoreError::NonFinite {
                what: "point",
                index: 0,
                value: v,
            });
        }
        check_period(period_secs)?;
        if !start_secs.is_finite() {
            return Err(CoreError::NonFinite {
                what: "start time",
                index: 0,
                value: start_secs,
            });
        }
        Ok(Self {
            basis,
            points,
            start_secs,
            period_secs,
            l2: 0.0,
            rmse: 0.0,
        })
    }

    /// The basis.
    pub fn basis(&self) -> &PeriodicBasis {
        &self.basis
    }

    /// P, d × n: the closed polygon, point i attended at phase i/n.
    pub fn points(&self) -> &DMatrix<Real> {
        &self.points
    }

    /// The period T in seconds.
    pub fn period_secs(&self) -> Real {
        self.period_secs
    }

    /// The time of phase 0.
    pub fn start_secs(&self) -> Real {
        self.start_secs
    }

    /// ‖F − P·Z‖_F and the rmse over all samples and dims of the fit.
    pub fn error(&self) -> (Real, Real) {
        (self.l2, self.rmse)
    }

    /// The phase of a time: (t − t₀)/T mod 1.
    pub fn phase(&self, t_secs: Real) -> Real {
        ((t_secs - self.start_secs) / self.period_secs).rem_euclid(1.0)
    }

    /// The curve at any times in seconds (it repeats every period), d × m.
    pub fn decode(&self, times_secs: &[Real]) -> Result<DMatrix<Real>> {
        check_finite_times(times_secs)?;
        let phases: Vec<Real> = times_secs.iter().map(|&t| self.phase(t)).collect();
        Ok(&self.points * self.basis.columns(&phases).transpose())
    }

    /// Positions, velocities and accelerations at any times (d/dt = (1/T)·d/dφ).
    pub fn decode_with_derivatives(&self, times_secs: &[Real]) -> Result<PeriodicDecoded> {
        check_finite_times(times_secs)?;
        let phases: Vec<Real> = times_secs.iter().map(|&t| self.phase(t)).collect();
        let v = self.basis.eval_with_derivatives(&phases);
        let inv = 1.0 / self.period_secs;
        Ok(PeriodicDecoded {
            positions: &self.points * v.values.transpose(),
            velocity: (&self.points * v.d1.transpose()) * inv,
            acceleration: (&self.points * v.d2.transpose()) * (inv * inv),
        })
    }
}

fn check_period(period_secs: Real) -> Result<()> {
    if period_secs.is_finite() && period_secs > 0.0 {
        Ok(())
    } else {
        Err(CoreError::NonFinite {
            what: "period (seconds, > 0)",
            index: 0,
            value: period_secs,
        })
    }
}

fn check_finite_times(times: &[Real]) -> Result<()> {
    match times.iter().enumerate().find(|(_, t)| !t.is_finite()) {
        Some((index, &value)) => Err(CoreError::NonFinite {
            what: "time",
            index,
            value,
        }),
        None => Ok(()),
    }
}

/// The least-squares points P (d × n) of `f` (d × m) at `phases`, and ‖F − P·Z‖_F, by SVD.
pub fn fit_points(
    basis: &PeriodicBasis,
    phases: &[Real],
    f: &DMatrix<Real>,
) -> Result<(DMatrix<Real>, Real)> {
    if f.ncols() != phases.len() {
        return Err(CoreError::SizeMismatch {
            what: "samples vs phases",
            expected: phases.len(),
            got: f.ncols(),
        });
    }
    if phases.len() < basis.order() {
        return Err(CoreError::SizeMismatch {
            what: "samples vs periodic order (need at least one sample per point)",
            expected: basis.order(),
            got: phases.len(),
        });
    }
    let z = basis.columns(phases); // m × n
    let svd = z.clone().svd(true, true);
    let eps = Real::EPSILON * phases.len().max(basis.order()) as Real;
    let tolerance = eps * svd.singular_values.max();
    let pt = svd
        .solve(&f.transpose(), tolerance)
        .map_err(|_| CoreError::Numerical("the periodic least-squares solve failed"))?;
    let points = pt.transpose();
    let residual = f - &points * z.transpose();
    let l2 = residual.norm();
    if !(l2.is_finite() && points.iter().all(|v| v.is_finite())) {
        return Err(CoreError::Numerical(
            "positions are too large to encode (differences overflow f64)",
        ));
    }
    Ok((points, l2))
}

/// δ* of the periodic basis of order n for `f` at `phases`: the least l2 over a log grid of
/// [`DELTA_RANGE`], refined by Brent's method in the best grid cell. Returns (δ*, l2).
pub fn search_delta(order: usize, phases: &[Real], f: &DMatrix<Real>) -> Result<(Real, Real)> {
    let (lo, hi) = (DELTA_RANGE.0.log10(), DELTA_RANGE.1.log10());
    let at = |x: Real| -> Result<Real> {
        let basis = PeriodicBasis::new(order, 10f64.powf(x))?;
        Ok(fit_points(&basis, phases, f)?.1)
    };
    let grid: Vec<Real> = (0..DELTA_GRID)
        .map(|k| lo + (hi - lo) * k as Real / (DELTA_GRID - 1) as Real)
        .collect();
    let values = grid.iter().map(|&x| at(x)).collect::<Result<Vec<_>>>()?;
    let best = (0..DELTA_GRID)
        .min_by(|&a, &b| values[a].total_cmp(&values[b]))
        .unwrap_or(0);
    // Brent's method in the best grid cell, started at the grid's best point.
    let (x, l2) = crate::delta::brent(
        grid[best.saturating_sub(1)],
        grid[(best + 1).min(DELTA_GRID - 1)],
        (grid[best], values[best]),
        DELTA_TOL_LOG10,
        DELTA_REFINE,
        at,
    )?;
    Ok((10f64.powf(x), l2))
}

/// The phases of a demonstration's samples for period `period_secs` (the whole file one cycle
/// when `None`: (t − t₀)/(t_m − t₀), the last sample at phase 1 ≡ 0, as a closed recording
/// whose first sample is its last).
pub fn phases_of(demo: &Demonstration, period_secs: Option<Real>) -> Result<(Vec<Real>, Real)> {
    let period = match period_secs {
        Some(p) => {
            check_period(p)?;
            p
        }
        None => demo.duration_secs(),
    };
    let t0 = demo.times_secs()[0];
    let phases = demo
        .times_secs()
        .iter()
        .map(|&t| ((t - t0) / period).rem_euclid(1.0))
        .collect();
    Ok((phases, period))
}

/// `demo` encoded on the periodic basis of `order` points: δ searched when `delta` is `None`;
/// one cycle of `period_secs` (the whole file when `None`), all its cycles fitted together.
pub fn encode_periodic(
    demo: &Demonstration,
    order: usize,
    delta: Option<Real>,
    period_secs: Option<Real>,
) -> Result<PeriodicEncoding> {
    let (phases, period) = phases_of(demo, period_secs)?;
    let f = demo.positions();
    let delta = match delta {
        Some(d) => d,
        None => search_delta(order, &phases, f)?.0,
    };
    let basis = PeriodicBasis::new(order, delta)?;
    let (points, l2) = fit_points(&basis, &phases, f)?;
    let mut enc = PeriodicEncoding::from_points(basis, points, demo.times_secs()[0], period)?;
    enc.l2 = l2;
    enc.rmse = l2 / ((f.nrows() * f.ncols()) as Real).sqrt();
    Ok(enc)
}

/// The period of a demonstration of several cycles, in seconds: the lag of the first peak of
/// the autocorrelation (summed over dims, of the samples resampled uniformly and centred) after
/// it first falls below zero, refined by a parabola through the peak and its neighbours, then
/// to the period of least periodic-fit error within ±5 %. `None` when there is no such peak (a
/// single cycle, or no repetition).
pub fn estimate_period(demo: &Demonstration) -> Option<Real> {
    let times = demo.times_secs();
    let f = demo.positions();
    let m = f.ncols();
    if m < 8 {
        return None;
    }
    let (t0, span) = (times[0], demo.duration_secs());
    let dt = span / (m - 1) as Real;
    // Uniform resampling by linear interpolation, each dim centred.
    let mut rows: Vec<Vec<Real>> = Vec::with_capacity(f.nrows());
    for r in 0..f.nrows() {
        let mut k = 0usize;
        let mut row: Vec<Real> = (0..m)
            .map(|j| {
                let t = t0 + j as Real * dt;
                while k + 2 < m && times[k + 1] < t {
                    k += 1;
                }
                let (ta, tb) = (times[k], times[k + 1]);
                let w = ((t - ta) / (tb - ta)).clamp(0.0, 1.0);
                f[(r, k)] * (1.0 - w) + f[(r, k + 1)] * w
            })
            .collect();
        let mean = row.iter().sum::<Real>() / m as Real;
        row.iter_mut().for_each(|v| *v -= mean);
        rows.push(row);
    }
    let acf = |lag: usize| -> Real {
        rows.iter()
            .map(|row| {
                (0..m - lag).map(|j| row[j] * row[j + lag]).sum::<Real>() / (m - lag) as Real
            })
            .sum()
    };
    let max_lag = m * 3 / 4;
    let values: Vec<Real> = (0..=max_lag).map(acf).collect();
    let first_negative = values.iter().position(|&v| v < 0.0)?;
    let peak = (first_negative..max_lag)
        .filter(|&k| k > 0 && values[k] >= values[k - 1] && values[k] >= values[k + 1])
        .find(|&k| values[k] > 0.0)?;
    let (a, b, c) = (values[peak - 1], values[peak], values[peak + 1]);
    let denom = a - 2.0 * b + c;
    let shift = if denom.abs() > 0.0 {
        (0.5 * (a - c) / denom).clamp(-0.5, 0.5)
    } else {
        0.0
    };
    let rough = (peak as Real + shift) * dt;
    // The autocorrelation's peak is biased by the shape and the tremor (about 1 %), which over
    // several cycles misaligns their phases; the period is refined to the one whose periodic
    // fit (order REFINE_ORDER, δ searched once at the rough period) has the least error, by
    // Brent's method within ±5 %.
    Some(refine_period(demo, rough).unwrap_or(rough))
}

/// The order of the fit that refines an estimated period.
const REFINE_ORDER: usize = 15;
/// Brent steps refining an estimated period, at most.
const REFINE_EVALS: usize = 40;

fn refine_period(demo: &Demonstration, rough: Real) -> Result<Real> {
    let f = demo.positions();
    let order = REFINE_ORDER.min(f.ncols() / 2).max(3);
    let (phases, _) = phases_of(demo, Some(rough))?;
    let (delta, _) = search_delta(order, &phases, f)?;
    let basis = PeriodicBasis::new(order, delta)?;
    let error = |period: Real| -> Result<Real> {
        let (phases, _) = phases_of(demo, Some(period))?;
        Ok(fit_points(&basis, &phases, f)?.1)
    };
    let start = (rough, error(rough)?);
    let (period, _) = crate::delta::brent(
        0.95 * rough,
        1.05 * rough,
        start,
        1e-7 * rough,
        REFINE_EVALS,
        error,
    )?;
    Ok(period)
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

    #[test]
    fn the_basis_is_positive_sums_to_one_and_its_derivatives_are_right() {
        for &delta in &[0.1, 30.0, 400.0, 1e5] {
            let basis = PeriodicBasis::new(9, delta).unwrap();
            let phases: Vec<Real> = (0..=400).map(|j| j as Real / 400.0 - 0.3).collect();
            let v = basis.eval_with_derivatives(&phases);
            for j in 0..phases.len() {
                let row = v.values.row(j);
                assert!(row.iter().all(|&z| z >= 0.0 && z.is_finite()));
                assert!((row.sum() - 1.0).abs() < 1e-14);
                assert!(v.d1.row(j).sum().abs() < 1e-9 * (1.0 + delta));
            }
            if delta <= 400.0 {
                let h = 1e-6;
                for &phi in &[0.0, 0.13, 0.5, 0.999] {
                    let a = basis.eval_with_derivatives(&[phi - h]);
                    let b = basis.eval_with_derivatives(&[phi + h]);
                    let c = basis.eval_with_derivatives(&[phi]);
                    for i in 0..9 {
                        let d1 = (b.values[(0, i)] - a.values[(0, i)]) / (2.0 * h);
                        let d2 = (b.d1[(0, i)] - a.d1[(0, i)]) / (2.0 * h);
                        assert!((c.d1[(0, i)] - d1).abs() < 1e-5 * (1.0 + d1.abs()));
                        assert!((c.d2[(0, i)] - d2).abs() < 1e-4 * (1.0 + d2.abs()));
                    }
                }
            }
        }
        assert!(PeriodicBasis::new(2, 10.0).is_err());
        assert!(PeriodicBasis::new(5, Real::NAN).is_err());
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod loop_tests {
    use super::*;
    use crate::loops;

    #[test]
    fn a_periodic_fit_is_continuous_across_the_wrap_and_beats_the_open_fit() {
        for (demo, cycles) in loops::all().unwrap() {
            let period = (cycles > 1).then(|| estimate_period(&demo).unwrap());
            if let Some(p) = period {
                assert!(
                    (p - loops::PERIOD_SECS).abs() < 0.01 * loops::PERIOD_SECS,
                    "{p}"
                );
            }
            let enc = encode_periodic(&demo, 15, None, period).unwrap();
            // Across the wrap: position, velocity and acceleration agree to rounding, also many
            // periods later.
            let t0 = enc.start_secs();
            let p = enc.period_secs();
            let ends: Vec<Real> = [0.0, 1.0, 7.0, 100.0].iter().map(|k| t0 + k * p).collect();
            let d = enc.decode_with_derivatives(&ends).unwrap();
            for k in 1..ends.len() {
                for (m, scale) in [
                    (&d.positions, 1e-11),
                    (&d.velocity, 1e-9),
                    (&d.acceleration, 1e-7),
                ] {
                    let gap = (m.column(k) - m.column(0)).amax();
                    let size = m.column(0).amax().max(1.0);
                    assert!(gap <= scale * size, "{}: {gap} at period {k}", demo.name());
                }
            }
            // The open N-Bernstein fit with as many points has its ends pinned but its velocity
            // jumps at the wrap; the periodic fit is at least as accurate here.
            let (open, _) =
                crate::delta::encode_auto(&demo, 14, crate::encode::Endpoints::Pinned).unwrap();
            if cycles == 1 {
                let od = open
                    .decode_with_derivatives(&[0.0, 1.0], demo.duration_secs())
                    .unwrap();
                let jump = (od.velocity.column(1) - od.velocity.column(0)).amax();
                assert!(
                    jump > 1e-3 * od.velocity.column(0).amax(),
                    "{}: {jump}",
                    demo.name()
                );
                assert!(enc.error().1 <= open.error().rmse * 1.05, "{}", demo.name());
            }
        }
    }

    #[test]
    fn bad_input_is_refused_not_panicked() {
        let demo = loops::circle().unwrap();
        assert!(encode_periodic(&demo, 2, None, None).is_err());
        assert!(encode_periodic(&demo, 10, Some(-1.0), None).is_err());
        assert!(encode_periodic(&demo, 10, None, Some(0.0)).is_err());
        assert!(encode_periodic(&demo, 10, None, Some(Real::NAN)).is_err());
        let enc = encode_periodic(&demo, 10, None, None).unwrap();
        assert!(enc.decode(&[Real::INFINITY]).is_err());
        // A file of one cycle has no repeat to find.
        assert_eq!(estimate_period(&demo), None);
    }
}
