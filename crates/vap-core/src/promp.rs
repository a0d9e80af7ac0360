//! A ProMP-style baseline: least squares on positions in a basis of normalised Gaussian radial
//! basis functions of time, with the width searched per trajectory (docs/reproduction.md,
//! "Baselines").
//!
//! Probabilistic movement primitives represent one trajectory by the weights of such a basis
//! (their distribution over demonstrations is what makes them probabilistic; one trajectory's
//! fit is this least-squares problem). With K functions, centres c_k = k/(K − 1) and the width
//! h = ω/(K − 1) (ω the *relative* width, in centre spacings):
//!
//! ```text
//! b_k(t) = exp(−(t − c_k)²/(2h²)) / Σ_l exp(−(t − c_l)²/(2h²)),   F ≈ W·B(t),
//! ```
//!
//! W d × K. The functions sum to one at every t (as the Bernstein bases do) and are evaluated
//! as a softmax of −(t − c_k)²/(2h²), so they are finite and sum to one even where every
//! Gaussian underflows.
//!
//! # Fits
//!
//! - [`RbfEnds::Free`]: min_W ‖F − W·B‖_F by Householder QR of the m × K design (one
//!   factorisation, d right-hand sides). All K weights are free.
//! - [`RbfEnds::Pinned`]: the same with the end samples reproduced exactly, W·b(0) = F(0) and
//!   W·b(1) = F(1) — the analogue of pinned endpoints, so K − 2 weights per dim are free. The
//!   constraints are eliminated, not penalised: with Cᵀ = [b(0) b(1)] = Q·[R; 0] (Householder
//!   QR, K × 2) and y = Qᵀw, the constraints fix y₁ = R⁻ᵀ·(F(0), F(1)) and the remaining K − 2
//!   coordinates y₂ are the least-squares solution against F less y₁'s part, on the m × (K − 2)
//!   design (QᵀB)₂ᵀ — again by QR, never the normal equations.
//!
//! # Width
//!
//! [`fit_rbf_auto`] minimises the rmse over log₁₀ ω ∈ [log₁₀ [`MIN_WIDTH`], log₁₀ [`MAX_WIDTH`]]:
//! a uniform grid of [`WidthSearch::grid`] values, then Brent's method within one grid cell of
//! the best, as the δ search does. Narrow widths make the basis a staircase of nearly
//! disjoint bumps, wide ones make its columns nearly dependent (the QR's rank rule then zeroes
//! the dependent weights, so the fit stays finite); the search takes whatever fits best.

use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

use crate::encode::ErrorMeasures;
use crate::linalg::{LsWorkspace, solve_least_squares_combined};
use crate::{CoreError, Real, Result};

/// The narrowest relative width ω searched.
pub const MIN_WIDTH: Real = 0.1;
/// The widest relative width ω searched.
pub const MAX_WIDTH: Real = 10.0;
/// The most basis functions (bounds memory: m × K).
pub const MAX_FUNCTIONS: usize = 1000;

/// Normalised Gaussian radial basis functions on normalised time [0, 1] (module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RbfBasis {
    count: usize,
    width: Real,
}

impl RbfBasis {
    /// K functions (2 to [`MAX_FUNCTIONS`]) of relative width ω ∈ [1e-3, 1e6] (the Gaussians'
    /// standard deviation in units of the centre spacing 1/(K − 1); the bounds keep every
    /// exponent finite).
    ///
    /// ```
    /// # use vap_core::promp::RbfBasis;
    /// let b = RbfBasis::new(5, 1.0)?.columns(&[0.0, 0.3, 1.0])?; // m × K
    /// for j in 0..3 {
    ///     assert!((b.row(j).sum() - 1.0).abs() < 1e-15);
    /// }
    /// assert!(b[(0, 0)] > b[(0, 1)]); // the first function leads at t = 0
    /// # Ok::<(), vap_core::CoreError>(())
    /// ```
    pub fn new(count: usize, width: Real) -> Result<Self> {
        if !(2..=MAX_FUNCTIONS).contains(&count) {
            return Err(CoreError::InvalidParameter {
                what: "number of RBF functions",
                rule: "from 2 to 1000",
                value: count as Real,
            });
        }
        if !(1e-3..=1e6).contains(&width) {
            return Err(CoreError::InvalidParameter {
                what: "RBF width",
                rule: "from 1e-3 to 1e6",
                value: width,
            });
        }
        Ok(Self { count, width })
    }

    /// K, the number of functions.
    pub fn count(&self) -> usize {
        self.count
    }

    /// ω, the relative width.
    pub fn width(&self) -> Real {
        self.width
    }

    /// The centres c_k = k/(K − 1).
    pub fn centers(&self) -> Vec<Real> {
        let k = self.count;
        (0..k).map(|i| i as Real / (k - 1) as Real).collect()
    }

    /// B(t)ᵀ: m × K, row j = (b_0(t_j) … b_{K−1}(t_j)), each row summing to one.
    pub fn columns(&self, t_norm: &[Real]) -> Result<DMatrix<Real>> {
        let k = self.count;
        let centers = self.centers();
        // −(t − c)²/(2h²) with h = ω/(K − 1): −((t − c)(K − 1)/ω)²/2.
        let inv = (k - 1) as Real / self.width;
        let mut out = DMatrix::zeros(t_norm.len(), k);
        let mut row = vec![0.0; k];
        for (j, &t) in t_norm.iter().enumerate() {
            if !(0.0..=1.0).contains(&t) {
                return Err(CoreError::TimeOutOfRange { index: j, value: t });
            }
            let mut max = Real::NEG_INFINITY;
            for (r, &c) in row.iter_mut().zip(&centers) {
                let z = (t - c) * inv;
                *r = -0.5 * z * z;
                max = max.max(*r);
            }
            // The nearest centre is within half a spacing, z ≤ 1/(2ω) ≤ 500: max is finite.
            let mut sum = 0.0;
            for r in &mut row {
                *r = (*r - max).exp();
                sum += *r;
            }
            for (i, r) in row.iter().enumerate() {
                out[(j, i)] = r / sum;
            }
        }
        Ok(out)
    }
}

/// Whether the fit reproduces the end samples exactly.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RbfEnds {
    /// All K weights free.
    #[default]
    Free,
    /// W·b(0) = F(0) and W·b(1) = F(1): K − 2 free weights per dim.
    Pinned,
}

/// A fitted RBF representation of one trajectory.
#[derive(Debug, Clone, PartialEq)]
pub struct RbfFit {
    basis: RbfBasis,
    ends: RbfEnds,
    weights: DMatrix<Real>,
    error: ErrorMeasures,
}

impl RbfFit {
    /// The basis.
    pub fn basis(&self) -> &RbfBasis {
        &self.basis
    }

    /// How the ends were treated.
    pub fn ends(&self) -> RbfEnds {
        self.ends
    }

    /// W, d × K.
    pub fn weights(&self) -> &DMatrix<Real> {
        &self.weights
    }

    /// The error against the samples it was fitted to.
    pub fn error(&self) -> ErrorMeasures {
        self.error
    }

    /// W·B(t) on a grid of normalised times in [0, 1], d × m′.
    pub fn decode(&self, t_norm: &[Real]) -> Result<DMatrix<Real>> {
        Ok(&self.weights * self.basis.columns(t_norm)?.transpose())
    }
}

/// Least squares in the basis (module docs, "Fits"): samples `f` (d × m) at normalised times
/// `t_norm` (m values in [0, 1]; for [`RbfEnds::Pinned`] the first and last samples are the
/// ends).
///
/// Errors: sizes that disagree, fewer samples than functions, non-finite samples, and — pinned
/// only — a basis so wide that b(0) and b(1) are numerically parallel (the ends cannot both be
/// met).
///
/// ```
/// # use vap_core::promp::{fit_rbf, RbfBasis, RbfEnds};
/// # use nalgebra::DMatrix;
/// let t: Vec<f64> = (0..200).map(|j| j as f64 / 199.0).collect();
/// let f = DMatrix::from_fn(2, 200, |c, j| if c == 0 { t[j] } else { (3.0 * t[j]).sin() });
/// let fit = fit_rbf(&t, &f, &RbfBasis::new(8, 1.0)?, RbfEnds::Pinned)?;
/// let back = fit.decode(&[0.0, 1.0])?;
/// assert!((back[(1, 1)] - f[(1, 199)]).abs() < 1e-12); // the end is met
/// assert!(fit.error().rmse < 0.01, "rmse {}", fit.error().rmse);
/// # Ok::<(), vap_core::CoreError>(())
/// ```
pub fn fit_rbf(
    t_norm: &[Real],
    f: &DMatrix<Real>,
    basis: &RbfBasis,
    ends: RbfEnds,
) -> Result<RbfFit> {
    let (d, m) = f.shape();
    let k = basis.count();
    if m != t_norm.len() {
        return Err(CoreError::SizeMismatch {
            what: "samples vs timestamps",
            expected: t_norm.len(),
            got: m,
        });
    }
    if m < k || d == 0 {
        return Err(CoreError::TooFewSamples {
            order: k - 1,
            needed: k,
            samples: m,
        });
    }
    if let Some((index, &value)) = f.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(CoreError::NonFinite {
            what: "samples",
            index,
            value,
        });
    }
    let design = basis.columns(t_norm)?;
    let weights = match ends {
        RbfEnds::Free => {
            let mut combined = DMatrix::zeros(m, k + d);
            combined.columns_mut(0, k).copy_from(&design);
            combined.columns_mut(k, d).copy_from(&f.transpose());
            let sol = solve_least_squares_combined(&mut combined, k, &mut LsWorkspace::default());
            sol.x.transpose()
        }
        RbfEnds::Pinned => pinned_weights(&design, f)?,
    };
    if !weights.iter().all(|w| w.is_finite()) {
        return Err(CoreError::Numerical("the RBF weights overflow f64"));
    }
    let error = ErrorMeasures::of(&(f - &weights * design.transpose()));
    Ok(RbfFit {
        basis: *basis,
        ends,
        weights,
        error,
    })
}

/// The weights (d × K) of the fit that meets the first and last samples (module docs).
fn pinned_weights(design: &DMatrix<Real>, f: &DMatrix<Real>) -> Result<DMatrix<Real>> {
    let (m, k) = design.shape();
    let d = f.nrows();
    // Cᵀ = [b(0) b(1)], K × 2.
    let ct = DMatrix::from_fn(k, 2, |i, c| design[(if c == 0 { 0 } else { m - 1 }, i)]);
    let qr = ct.qr();
    let r = qr.r();
    let (r11, r12, r22) = (r[(0, 0)], r[(0, 1)], r[(1, 1)]);
    // Nearly parallel ends would need weights of 1/|r22| and more: refused from 1e9 on.
    // (NaN cannot reach here: the design is finite, so R is.)
    if r22.abs() <= 1e-9 * r11.abs().max(r12.abs()) {
        return Err(CoreError::Numerical(
            "the RBF basis is too wide to meet both ends (b(0) and b(1) are parallel)",
        ));
    }
    // Qᵀ, K × K, from the reflectors.
    let mut qt = DMatrix::<Real>::identity(k, k);
    qr.q_tr_mul(&mut qt);
    // y₁ = R⁻ᵀ·e per dim: Rᵀ is lower triangular, [r11 0; r12 r22].
    let mut y = DMatrix::zeros(k, d);
    for c in 0..d {
        let (e0, e1) = (f[(c, 0)], f[(c, m - 1)]);
        let a = e0 / r11;
        y[(0, c)] = a;
        y[(1, c)] = (e1 - r12 * a) / r22;
    }
    if k > 2 {
        // Positions = (B·Q)·y; the columns 2.. of B·Q are the free design.
        let bq = design * qt.transpose();
        let free = k - 2;
        let mut combined = DMatrix::zeros(m, free + d);
        combined
            .columns_mut(0, free)
            .copy_from(&bq.columns(2, free));
        let fixed = bq.columns(0, 2) * y.rows(0, 2);
        for c in 0..d {
            for j in 0..m {
                combined[(j, free + c)] = f[(c, j)] - fixed[(j, c)];
            }
        }
        let sol = solve_least_squares_combined(&mut combined, free, &mut LsWorkspace::default());
        y.rows_mut(2, free).copy_from(&sol.x);
    }
    // w = Q·y.
    Ok((qt.transpose() * y).transpose())
}

/// Settings of the width search.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WidthSearch {
    /// Grid values of log₁₀ ω, uniform over [log₁₀ MIN_WIDTH, log₁₀ MAX_WIDTH] (at least 2).
    pub grid: usize,
    /// Most evaluations of the Brent refinement.
    pub refine_evals: usize,
}

impl Default for WidthSearch {
    fn default() -> Self {
        Self {
            grid: 21,
            refine_evals: 12,
        }
    }
}

/// The fit of K functions whose width ω minimises the rmse (module docs, "Width").
///
/// Widths at which a pinned fit cannot meet both ends are skipped; if none can, that error is
/// returned.
///
/// ```
/// # use vap_core::promp::{fit_rbf, fit_rbf_auto, RbfBasis, RbfEnds, WidthSearch};
/// # use nalgebra::DMatrix;
/// let t: Vec<f64> = (0..300).map(|j| j as f64 / 299.0).collect();
/// let f = DMatrix::from_fn(1, 300, |_, j| (7.0 * t[j]).sin());
/// let best = fit_rbf_auto(&t, &f, 10, RbfEnds::Free, &WidthSearch::default())?;
/// for w in [0.3, 1.0, 3.0] {
///     let other = fit_rbf(&t, &f, &RbfBasis::new(10, w)?, RbfEnds::Free)?;
///     assert!(best.error().rmse <= other.error().rmse * (1.0 + 1e-9));
/// }
/// # Ok::<(), vap_core::CoreError>(())
/// ```
pub fn fit_rbf_auto(
    t_norm: &[Real],
    f: &DMatrix<Real>,
    count: usize,
    ends: RbfEnds,
    search: &WidthSearch,
) -> Result<RbfFit> {
    let (lo, hi) = (MIN_WIDTH.log10(), MAX_WIDTH.log10());
    let n = search.grid.max(2);
    let step = (hi - lo) / (n - 1) as Real;
    let rmse_at = |log_w: Real| -> Result<Real> {
        match fit_rbf(t_norm, f, &RbfBasis::new(count, 10f64.powf(log_w))?, ends) {
            Ok(fit) => Ok(fit.error().rmse),
            Err(CoreError::Numerical(_)) => Ok(Real::INFINITY),
            Err(e) => Err(e),
        }
    };
    let mut best = (lo, Real::INFINITY);
    for i in 0..n {
        let x = lo + step * i as Real;
        let e = rmse_at(x)?;
        if e < best.1 {
            best = (x, e);
        }
    }
    if best.1.is_finite() && search.refine_evals > 0 {
        let (a, b) = ((best.0 - step).max(lo), (best.0 + step).min(hi));
        best = crate::delta::brent(a, b, best, 1e-3, search.refine_evals, rmse_at)?;
    }
    fit_rbf(t_norm, f, &RbfBasis::new(count, 10f64.powf(best.0))?, ends)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(m: usize) -> Vec<Real> {
        (0..m).map(|j| j as Real / (m - 1) as Real).collect()
    }

    #[test]
    fn rows_sum_to_one_for_every_width() {
        let t = grid(101);
        for w in [1e-3, MIN_WIDTH, 0.5, 2.0, MAX_WIDTH, 1e6] {
            for k in [2, 7, 31] {
                let b = RbfBasis::new(k, w).unwrap().columns(&t).unwrap();
                for (j, tj) in t.iter().enumerate() {
                    let s: Real = b.row(j).sum();
                    assert!((s - 1.0).abs() < 1e-14, "K = {k}, ω = {w}, t = {tj}");
                    assert!(b.row(j).iter().all(|v| *v >= 0.0 && v.is_finite()));
                }
            }
        }
    }

    #[test]
    fn a_combination_of_the_functions_is_reproduced_exactly() {
        let t = grid(400);
        let basis = RbfBasis::new(9, 0.8).unwrap();
        let w = DMatrix::from_fn(2, 9, |c, i| ((c + 1) * (i * i + 3)) as Real % 7.0 - 3.0);
        let f = &w * basis.columns(&t).unwrap().transpose();
        for ends in [RbfEnds::Free, RbfEnds::Pinned] {
            let fit = fit_rbf(&t, &f, &basis, ends).unwrap();
            assert!(fit.error().max < 1e-10, "{ends:?}: {}", fit.error().max);
            assert!((fit.weights() - &w).amax() < 1e-8, "{ends:?}");
        }
    }

    #[test]
    fn pinned_meets_the_ends_and_costs_error_against_free() {
        let t = grid(500);
        let f = DMatrix::from_fn(2, 500, |c, j| {
            let u = t[j];
            if c == 0 {
                u + 0.3 * (11.0 * u).sin()
            } else {
                (u - 0.4).abs()
            }
        });
        for k in [2, 3, 6, 15] {
            let basis = RbfBasis::new(k, 1.2).unwrap();
            let pinned = fit_rbf(&t, &f, &basis, RbfEnds::Pinned).unwrap();
            let free = fit_rbf(&t, &f, &basis, RbfEnds::Free).unwrap();
            let ends = pinned.decode(&[0.0, 1.0]).unwrap();
            for c in 0..2 {
                assert!((ends[(c, 0)] - f[(c, 0)]).abs() < 1e-12, "K = {k}");
                assert!((ends[(c, 1)] - f[(c, 499)]).abs() < 1e-12, "K = {k}");
            }
            assert!(
                free.error().l2 <= pinned.error().l2 * (1.0 + 1e-12),
                "K = {k}: free {} vs pinned {}",
                free.error().l2,
                pinned.error().l2
            );
        }
    }

    #[test]
    fn the_searched_width_beats_the_grid() {
        let t = grid(300);
        let f = DMatrix::from_fn(2, 300, |c, j| {
            let u = t[j];
            if c == 0 { 5.0 * u } else { (u - 0.5).abs() }
        });
        let search = WidthSearch::default();
        for ends in [RbfEnds::Free, RbfEnds::Pinned] {
            let best = fit_rbf_auto(&t, &f, 12, ends, &search).unwrap();
            assert!((MIN_WIDTH..=MAX_WIDTH).contains(&best.basis().width()));
            for i in 0..search.grid {
                let w = 10f64.powf(-1.0 + 2.0 * i as Real / (search.grid - 1) as Real);
                let e = fit_rbf(&t, &f, &RbfBasis::new(12, w).unwrap(), ends)
                    .map_or(Real::INFINITY, |x| x.error().rmse);
                assert!(best.error().rmse <= e * (1.0 + 1e-9), "{ends:?}, ω = {w}");
            }
        }
    }

    #[test]
    fn bad_input_is_a_typed_error() {
        let t = grid(10);
        let f = DMatrix::from_element(2, 10, 1.0);
        assert!(RbfBasis::new(1, 1.0).is_err());
        assert!(RbfBasis::new(5, 0.0).is_err());
        assert!(RbfBasis::new(5, 2e6).is_err());
        assert!(RbfBasis::new(5, Real::NAN).is_err());
        let basis = RbfBasis::new(11, 1.0).unwrap();
        assert!(matches!(
            fit_rbf(&t, &f, &basis, RbfEnds::Free),
            Err(CoreError::TooFewSamples { .. })
        ));
        let basis = RbfBasis::new(4, 1.0).unwrap();
        assert!(matches!(
            fit_rbf(&t[1..], &f, &basis, RbfEnds::Free),
            Err(CoreError::SizeMismatch { .. })
        ));
        let mut bad = f.clone();
        bad[(0, 3)] = Real::INFINITY;
        assert!(matches!(
            fit_rbf(&t, &bad, &basis, RbfEnds::Pinned),
            Err(CoreError::NonFinite { index: 6, .. })
        ));
        assert!(matches!(
            basis.columns(&[0.5, 1.5]),
            Err(CoreError::TimeOutOfRange { index: 1, .. })
        ));
        // So wide that b(0) and b(1) agree to rounding: the ends cannot both be met.
        let flat = RbfBasis::new(4, 1e6).unwrap();
        assert!(matches!(
            fit_rbf(&t, &f, &flat, RbfEnds::Pinned),
            Err(CoreError::Numerical(_))
        ));
    }
}
