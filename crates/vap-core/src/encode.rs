//! Encoding and decoding (docs/method.md §3–4): F ≈ P·A.
//!
//! F is d × m (column j = sample j at normalised time t_j), A is the (n+1) × m basis matrix and
//! P = [σ, p₁ … pₙ₋₁, ζ] is d × (n+1). Two ways to find P:
//!
//! - [`Endpoints::Pinned`] (default): σ = F(t₁), ζ = F(t_m) exactly; the inner points minimise
//!   ‖F − σa₀ − ζaₙ − P_in·A_in‖_F.
//! - [`Endpoints::Paper`]: P = F·A⁺ (eq. 4), then σ and ζ overwritten by the end samples.
//!
//! Either way one factorisation of the m × k design matrix serves all d dims (they are the
//! right-hand sides), chosen by [`crate::solver`]: for pinned N-Bernstein fits up to δ = 1000
//! the Krylov one, O(m·k) (it checks itself), otherwise Householder, O(m·k²), in row blocks
//! where the design is banded. The data is shifted by σ first: the Bernstein family sums to one, so the
//! shift moves every point by σ exactly and keeps large offsets (1e9) from eating digits.
//!
//! The power basis has no endpoint interpolation; it is always fitted by plain least squares
//! (both modes), which is all the manipulability comparison needs.

use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

use crate::basis::{Basis, BasisKind};
use crate::linalg::{lane_sum8, subtract_columns};
use crate::solver::{KrylovInputs, Solver};
use crate::timing::Timing;
use crate::{CoreError, Demonstration, Real, Result};

/// How the end points σ and ζ are chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Endpoints {
    /// σ and ζ are the first and last samples; the inner points are fitted around them.
    #[default]
    Pinned,
    /// The paper's eq. 4: fit all points, then overwrite σ and ζ by the end samples.
    Paper,
}

impl Endpoints {
    /// The name used in files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Self::Pinned => "pinned",
            Self::Paper => "paper",
        }
    }
}

/// The three error measures of E = F − P·A (docs/method.md §3).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct ErrorMeasures {
    /// ‖E‖_F.
    pub l2: Real,
    /// sqrt(mean_j ‖E_{:,j}‖²).
    pub rmse: Real,
    /// max_j ‖E_{:,j}‖.
    pub max: Real,
}

impl ErrorMeasures {
    /// The measures of a d × m error matrix (column j = error at sample j).
    ///
    /// Squares of residuals beyond ~1e154 overflow f64; then the sums are taken of the residual
    /// divided by its largest magnitude and scaled back, so the measures are finite wherever they
    /// fit in f64. Residuals whose squares fit keep the plain sums (and their exact values).
    pub fn of(residual: &DMatrix<Real>) -> Self {
        let plain = Self::scaled(residual, 1.0);
        if plain.l2.is_finite() {
            return plain;
        }
        let scale = residual.amax();
        if !(scale.is_finite() && scale > 0.0) {
            return plain;
        }
        let unit = Self::scaled(residual, scale.recip());
        Self {
            l2: unit.l2 * scale,
            rmse: unit.rmse * scale,
            max: unit.max * scale,
        }
    }

    /// The measures of `factor` × the residual.
    fn scaled(residual: &DMatrix<Real>, factor: Real) -> Self {
        let m = residual.ncols().max(1) as Real;
        let mut sum = 0.0;
        let mut max: Real = 0.0;
        for col in residual.column_iter() {
            let sq = col.iter().map(|v| (v * factor).powi(2)).sum::<Real>();
            sum += sq;
            max = max.max(sq);
        }
        Self {
            l2: sum.sqrt(),
            rmse: (sum / m).sqrt(),
            max: max.sqrt(),
        }
    }
}

/// An encoding: the basis, how the endpoints were chosen, and the points P (d × (n+1)).
#[derive(Debug, Clone, PartialEq)]
pub struct Encoding {
    basis: Basis,
    endpoints: Endpoints,
    points: DMatrix<Real>,
    error: ErrorMeasures,
    /// When the VAPs are attended: the basis is evaluated at the warped time u(t).
    timing: Timing,
}

/// Positions and their time derivatives on a grid, each d × m′.
#[derive(Debug, Clone, PartialEq)]
pub struct Decoded {
    /// P·A(t′).
    pub positions: DMatrix<Real>,
    /// d/dτ in units per second (τ the real time).
    pub velocity: DMatrix<Real>,
    /// d²/dτ² in units per second².
    pub acceleration: DMatrix<Real>,
}

impl Encoding {
    /// An encoding from given points (e.g. after the user dragged a VAP); `error` is whatever the
    /// caller measured (see [`Encoding::error_against`]).
    pub fn from_points(
        basis: Basis,
        endpoints: Endpoints,
        points: DMatrix<Real>,
        error: ErrorMeasures,
    ) -> Result<Self> {
        if points.ncols() != basis.len() {
            return Err(CoreError::SizeMismatch {
                what: "points vs basis functions",
                expected: basis.len(),
                got: points.ncols(),
            });
        }
        check_finite("point", &points)?;
        Ok(Self {
            basis,
            endpoints,
            points,
            error,
            timing: Timing::Uniform,
        })
    }

    /// The same points under `timing` (the basis evaluated at u(t)); the error measures are
    /// kept, so pass points fitted at the warped times ([`crate::timing`]).
    #[must_use]
    pub fn with_timing(self, timing: Timing) -> Self {
        Self { timing, ..self }
    }

    /// When the VAPs are attended.
    pub fn timing(&self) -> Timing {
        self.timing
    }

    /// The basis (with δ).
    pub fn basis(&self) -> &Basis {
        &self.basis
    }

    /// How the end points were chosen.
    pub fn endpoints(&self) -> Endpoints {
        self.endpoints
    }

    /// P, d × (n+1): column 0 is σ, column n is ζ, the others are the VAPs.
    pub fn points(&self) -> &DMatrix<Real> {
        &self.points
    }

    /// The error measures on the samples it was fitted to.
    pub fn error(&self) -> ErrorMeasures {
        self.error
    }

    /// The source σ.
    pub fn source(&self) -> Vec<Real> {
        self.points.column(0).iter().copied().collect()
    }

    /// The sink ζ.
    pub fn sink(&self) -> Vec<Real> {
        self.points
            .column(self.points.ncols() - 1)
            .iter()
            .copied()
            .collect()
    }

    /// The curve P·A(t′) on any normalised grid t′ ⊂ [0, 1], d × m′.
    pub fn decode(&self, t_norm: &[Real]) -> Result<DMatrix<Real>> {
        let cols = if self.timing.is_uniform() {
            self.basis.columns(t_norm)?
        } else {
            self.basis.columns(&self.timing.warp_all(t_norm))?
        };
        Ok(&self.points * cols.transpose())
    }

    /// Positions, velocities and accelerations on a normalised grid; derivatives are in real time
    /// for a movement lasting `duration_secs` (d/dτ = (1/T)·d/dt).
    pub fn decode_with_derivatives(&self, t_norm: &[Real], duration_secs: Real) -> Result<Decoded> {
        if !(duration_secs.is_finite() && duration_secs > 0.0) {
            return Err(CoreError::NonFinite {
                what: "duration",
                index: 0,
                value: duration_secs,
            });
        }
        let warps: Vec<[Real; 3]> = t_norm.iter().map(|&t| self.timing.warp(t)).collect();
        let u: Vec<Real> = if self.timing.is_uniform() {
            t_norm.to_vec()
        } else {
            warps.iter().map(|w| w[0]).collect()
        };
        let v = self.basis.eval_with_derivatives(&u)?;
        let inv = 1.0 / duration_secs;
        let mut d1 =
            v.d1.ok_or(CoreError::Numerical("missing first derivative"))?;
        let mut d2 =
            v.d2.ok_or(CoreError::Numerical("missing second derivative"))?;
        if !self.timing.is_uniform() {
            // d/dt a(u(t)) = a′(u)·u′, d²/dt² = a″(u)·u′² + a′(u)·u″ (row j is time j).
            for (j, &[_, du, ddu]) in warps.iter().enumerate() {
                for i in 0..d1.ncols() {
                    let (a1, a2) = (d1[(j, i)], d2[(j, i)]);
                    d1[(j, i)] = a1 * du;
                    d2[(j, i)] = a2 * du * du + a1 * ddu;
                }
            }
        }
        Ok(Decoded {
            positions: &self.points * v.values.transpose(),
            velocity: (&self.points * d1.transpose()) * inv,
            acceleration: (&self.points * d2.transpose()) * (inv * inv),
        })
    }

    /// Curvature κ(t) of the decoded curve on a normalised grid, from the analytic derivatives
    /// (docs/method.md §8): κ = sqrt(‖F′‖²‖F″‖² − (F′·F″)²)/‖F′‖³, in 1/length. Needs d ≥ 2.
    ///
    /// κ does not depend on the time scale, so no duration is needed.
    pub fn curvature(&self, t_norm: &[Real]) -> Result<Vec<Real>> {
        let d = self.decode_with_derivatives(t_norm, 1.0)?;
        crate::geometry::curvature(&d.velocity, &d.acceleration)
    }

    /// The error measures of this encoding against samples `f` (d × m) at `t_norm`.
    pub fn error_against(&self, t_norm: &[Real], f: &DMatrix<Real>) -> Result<ErrorMeasures> {
        if f.nrows() != self.points.nrows() {
            return Err(CoreError::SizeMismatch {
                what: "dims of samples vs points",
                expected: self.points.nrows(),
                got: f.nrows(),
            });
        }
        if f.ncols() != t_norm.len() {
            return Err(CoreError::SizeMismatch {
                what: "samples vs timestamps",
                expected: t_norm.len(),
                got: f.ncols(),
            });
        }
        let recon = self.decode(t_norm)?;
        Ok(ErrorMeasures::of(&(f - recon)))
    }
}

/// Reusable storage for repeated encodings of one demonstration (the δ search, live editing):
/// after the first call, encoding at another δ of the same size allocates only the result.
#[derive(Debug, Default, Clone)]
pub struct Encoder {
    /// Aᵀ, m × (n+1).
    cols: DMatrix<Real>,
    /// (F − σ·1ᵀ)ᵀ, m × d: the data shifted by the source, one column per dim.
    shifted: DMatrix<Real>,
    /// [design | right-hand sides], m × (k + d), handed to QR (overwritten by it).
    combined: DMatrix<Real>,
    /// Residuals (F − P·A)ᵀ, m × d, for the error measures.
    residual: DMatrix<Real>,
    /// Per-sample squared residual norms (or, for the slope, Σ_i z_i(t − i/n)²).
    row_sq: Vec<Real>,
    /// The basis' walk ratios from the last evaluation (first sample, q per sample).
    ratios: Option<(usize, Vec<Real>)>,
    /// The least-squares solver and its storage.
    solver: Solver,
}

pub use crate::solver::{KRYLOV_MAX_DELTA, KRYLOV_MAX_DIMS, Method, SolverCounts};

/// Below this many dims [`Encoder::residual_into`] subtracts column by column (a general
/// product with a few columns spends its time packing); from it on, one product.
const AXPY_RESIDUAL_DIMS: usize = 8;

/// What one least-squares fit produced, before error measures.
struct Fit {
    /// P − σ·1ᵀ (Bernstein family) or P − σ·e₀ᵀ (power), d × (n+1).
    points_shifted: DMatrix<Real>,
    /// How it was solved (`None`: nothing to solve, n = 1 pinned). After a Krylov fit the
    /// solver holds its residual.
    method: Option<Method>,
    /// ‖F − P·A‖²_F for pinned and power fits; `None` when the endpoints were overwritten
    /// afterwards (paper), so the residual must be measured.
    residual_sq: Option<Real>,
}

impl Encoder {
    /// A fresh encoder.
    pub fn new() -> Self {
        Self::default()
    }

    /// An encoder that fits by Householder QR only, never trying the Krylov path (for
    /// comparisons; the results agree to rounding).
    pub fn householder_only() -> Self {
        Self {
            solver: Solver::householder_only(),
            ..Self::default()
        }
    }

    /// How many fits so far each least-squares method solved (see [`crate::solver`]).
    pub fn solver_counts(&self) -> SolverCounts {
        self.solver.counts()
    }

    /// Encodes `f` (d × m, finite) at normalised times `t_norm` (m values in [0, 1]).
    pub fn encode(
        &mut self,
        basis: &Basis,
        endpoints: Endpoints,
        t_norm: &[Real],
        f: &DMatrix<Real>,
    ) -> Result<Encoding> {
        check_inputs(basis, t_norm, f)?;
        let fit = self.fit(basis, endpoints, t_norm, f)?;
        self.finish(basis, endpoints, fit.points_shifted, f, fit.method)
    }

    /// The [`Encoding`] of points already fitted at this basis by
    /// [`Encoder::l2_error_with_points`] on the same `t_norm` and `f`: the same result, to the
    /// bit, as [`Encoder::encode`], without fitting again (the basis is evaluated once more for
    /// the error measures). The δ search uses it for its best δ.
    pub(crate) fn encode_fitted(
        &mut self,
        basis: &Basis,
        endpoints: Endpoints,
        t_norm: &[Real],
        f: &DMatrix<Real>,
        points_shifted: DMatrix<Real>,
    ) -> Result<Encoding> {
        check_inputs(basis, t_norm, f)?;
        if points_shifted.shape() != (f.nrows(), basis.len()) {
            return Err(CoreError::SizeMismatch {
                what: "fitted points vs basis functions",
                expected: basis.len(),
                got: points_shifted.ncols(),
            });
        }
        self.prepare(basis, t_norm, f)?;
        self.finish(basis, endpoints, points_shifted, f, None)
    }

    /// Error measures against the prepared caches (`method`: how the points were just fitted,
    /// if they were), unshifted points, checks.
    fn finish(
        &mut self,
        basis: &Basis,
        endpoints: Endpoints,
        points_shifted: DMatrix<Real>,
        f: &DMatrix<Real>,
        method: Option<Method>,
    ) -> Result<Encoding> {
        let error = self.measure(&points_shifted, f, method);
        let mut points = points_shifted;
        unshift(basis, &mut points, f);
        if !(points.iter().all(|v| v.is_finite()) && error.l2.is_finite()) {
            // Only reachable with values near f64::MAX, where differences overflow.
            return Err(CoreError::Numerical(
                "positions are too large to encode (differences overflow f64)",
            ));
        }
        Ok(Encoding {
            basis: basis.clone(),
            endpoints,
            points,
            error,
            timing: Timing::Uniform,
        })
    }

    /// ‖F − P·A‖_F of the encoding at this basis, without building the [`Encoding`]
    /// (the objective of the δ search).
    pub fn l2_error(
        &mut self,
        basis: &Basis,
        endpoints: Endpoints,
        t_norm: &[Real],
        f: &DMatrix<Real>,
    ) -> Result<Real> {
        Ok(self.l2_error_with_points(basis, endpoints, t_norm, f)?.0)
    }

    /// As [`Encoder::l2_error`], also handing back the fitted points, shifted (P − σ·1ᵀ, for
    /// [`Encoder::encode_fitted`]).
    pub(crate) fn l2_error_with_points(
        &mut self,
        basis: &Basis,
        endpoints: Endpoints,
        t_norm: &[Real],
        f: &DMatrix<Real>,
    ) -> Result<(Real, DMatrix<Real>)> {
        check_inputs(basis, t_norm, f)?;
        let fit = self.fit(basis, endpoints, t_norm, f)?;
        let l2 = match fit.residual_sq {
            Some(r) => r.max(0.0).sqrt(),
            None => self.measure(&fit.points_shifted, f, fit.method).l2,
        };
        Ok((l2, fit.points_shifted))
    }

    /// ‖F − P·A‖_F of the pinned encoding at this N-Bernstein basis and the slope d‖E‖/d log₁₀δ
    /// of the error curve there (what the δ search steps with).
    pub fn l2_error_and_slope(
        &mut self,
        basis: &Basis,
        t_norm: &[Real],
        f: &DMatrix<Real>,
    ) -> Result<(Real, Real)> {
        let (l2, slope, _) = self.l2_slope_with_points(basis, t_norm, f)?;
        Ok((l2, slope))
    }

    /// As [`Encoder::l2_error_and_slope`], also handing back the fitted points, shifted.
    ///
    /// The pinned points are the least-squares optimum for this δ, so by the envelope theorem
    /// the slope needs no derivative of the points: with E = F − P·A,
    /// d‖E‖²/dδ = −2⟨E, P·∂A/∂δ⟩. In the softmax form of the basis (see [`crate::basis`])
    /// ∂z_i/∂δ = z_i(g_i − ḡ) with g_i = −(t − i/n)²/2 and ḡ = Σ_k z_k g_k, so the slope costs
    /// O(m·n·d) on top of the fit (the QR is O(m·n²)): one pass over each column of A, and
    /// one over the samples (see the comments below).
    pub(crate) fn l2_slope_with_points(
        &mut self,
        basis: &Basis,
        t_norm: &[Real],
        f: &DMatrix<Real>,
    ) -> Result<(Real, Real, DMatrix<Real>)> {
        let Some(delta) = basis.kind().delta() else {
            return Err(CoreError::Numerical(
                "the error slope needs an N-Bernstein basis",
            ));
        };
        check_inputs(basis, t_norm, f)?;
        let fit = self.fit(basis, Endpoints::Pinned, t_norm, f)?;
        let l2 = fit.residual_sq.unwrap_or(0.0).max(0.0).sqrt();
        let m = f.ncols();
        let n = basis.order();
        let d = f.nrows();
        let points = &fit.points_shifted;
        // The residual E = (F − σ)ᵀ − Aᵀ·(P − σ)ᵀ, from the Krylov fit when it served.
        resize(&mut self.residual, m, d);
        if fit.method == Some(Method::Krylov) {
            self.residual
                .as_mut_slice()
                .copy_from_slice(&self.solver.krylov_residual()[..m * d]);
        } else {
            self.residual_into(points);
        }
        // −2·∂z_i/∂δ = z_i((t − i/n)² − G) with G = Σ_i z_i(t − i/n)², so
        // d‖E‖²/dδ = Σ_c [Σ_i P_ci⟨z_i(t − i/n)², E_c⟩ − ⟨G ⊙ R_c, E_c⟩], R = (F − σ)ᵀ − E
        // the fitted curve (Σ_i P_ci z_i = R_c). One pass per column forms z_i(t − i/n)², adds
        // it to G and dots it with two dims' residuals at a time.
        self.row_sq.clear();
        self.row_sq.resize(m, 0.0);
        let residual = self.residual.as_slice();
        let cols = self.cols.as_slice();
        let mut d_sq = 0.0;
        for (i, col) in cols.chunks_exact(m).enumerate() {
            let c = i as Real / n as Real;
            for pair in (0..d).step_by(2) {
                let p0 = points[(pair, i)];
                let p1 = if pair + 1 < d {
                    points[(pair + 1, i)]
                } else {
                    0.0
                };
                let e0 = &residual[pair * m..(pair + 1) * m];
                let e1 = &residual[(pair + 1).min(d - 1) * m..((pair + 1).min(d - 1) + 1) * m];
                let (s0, s1) = if pair == 0 {
                    slope_dots::<true>(col, t_norm, c, &mut self.row_sq, e0, e1)
                } else if p0 == 0.0 && p1 == 0.0 {
                    continue;
                } else {
                    slope_dots::<false>(col, t_norm, c, &mut self.row_sq, e0, e1)
                };
                d_sq += p0 * s0 + p1 * s1;
            }
        }
        let g = &self.row_sq[..];
        for (e, sh) in residual
            .chunks_exact(m)
            .zip(self.shifted.as_slice().chunks_exact(m))
        {
            let mut acc = [0.0; 8];
            for ((e, sh), g) in e
                .chunks_exact(8)
                .zip(sh.chunks_exact(8))
                .zip(g.chunks_exact(8))
            {
                for l in 0..8 {
                    acc[l] += g[l] * (sh[l] - e[l]) * e[l];
                }
            }
            let mut sum = lane_sum8(acc);
            for j in m / 8 * 8..m {
                sum += g[j] * (sh[j] - e[j]) * e[j];
            }
            d_sq -= sum;
        }
        // d‖E‖/d log₁₀δ = (d‖E‖²/dδ)·δ·ln 10 / (2‖E‖).
        let slope = if l2 > 0.0 {
            d_sq * delta * std::f64::consts::LN_10 / (2.0 * l2)
        } else {
            0.0
        };
        let slope = if slope.is_finite() { slope } else { 0.0 };
        Ok((l2, slope, fit.points_shifted))
    }

    /// Evaluates the basis into `cols` and (F − σ)ᵀ into `shifted`, one contiguous column per
    /// dim: what [`Encoder::fit`] and [`Encoder::measure`] read.
    fn prepare(&mut self, basis: &Basis, t_norm: &[Real], f: &DMatrix<Real>) -> Result<()> {
        let (d, m) = f.shape();
        self.ratios = basis.columns_and_ratios_into(t_norm, &mut self.cols)?;
        resize(&mut self.shifted, m, d);
        let fs = f.as_slice();
        let out = self.shifted.as_mut_slice();
        for (c, col) in out.chunks_exact_mut(m).enumerate() {
            let s = fs[c];
            for (j, v) in col.iter_mut().enumerate() {
                *v = fs[j * d + c] - s;
            }
        }
        Ok(())
    }

    /// The least-squares fit of the points (shifted by σ): [M | B] built here, solved by the
    /// [`Solver`].
    fn fit(
        &mut self,
        basis: &Basis,
        endpoints: Endpoints,
        t_norm: &[Real],
        f: &DMatrix<Real>,
    ) -> Result<Fit> {
        let (d, m) = f.shape();
        let n = basis.order();
        self.prepare(basis, t_norm, f)?;
        let power = matches!(basis.kind(), BasisKind::Power);
        let pinned = endpoints == Endpoints::Pinned && !power;
        let (first, k) = if pinned { (1, n - 1) } else { (0, n + 1) };
        // [A_inᵀ | (F − σ)ᵀ − ζ′·aₙ (pinned sink)] for QR.
        resize(&mut self.combined, m, k + d);
        {
            let cols = self.cols.as_slice();
            let rhs = &mut self.combined.as_mut_slice()[m * k..];
            let last = &cols[n * m..(n + 1) * m];
            for (r, s) in rhs
                .chunks_exact_mut(m)
                .zip(self.shifted.as_slice().chunks_exact(m))
            {
                r.copy_from_slice(s);
                if pinned {
                    let sink = s[m - 1];
                    for (rj, aj) in r.iter_mut().zip(last) {
                        *rj -= sink * aj;
                    }
                }
            }
        }
        let mut shifted = DMatrix::zeros(d, n + 1);
        if pinned {
            for c in 0..d {
                shifted[(c, n)] = f[(c, m - 1)] - f[(c, 0)];
            }
        }
        if k == 0 {
            // n = 1 pinned: no inner points, the residual is the right-hand side itself.
            let r = self.combined.norm_squared();
            return Ok(Fit {
                points_shifted: shifted,
                method: None,
                residual_sq: Some(r),
            });
        }
        // The Krylov method's inputs: a pinned fit on a Bernstein-family basis.
        let krylov = pinned.then(|| KrylovInputs {
            delta: basis.kind().delta().unwrap_or(0.0),
            log_ratio: basis.log_ratio(),
            ratios: self.ratios.as_ref(),
        });
        let (sol, method) =
            self.solver
                .solve(self.cols.as_slice(), first, k, &mut self.combined, krylov);
        for c in 0..d {
            for i in 0..k {
                shifted[(c, first + i)] = sol.x[(i, c)];
            }
        }
        if endpoints == Endpoints::Paper && !power {
            for c in 0..d {
                shifted[(c, 0)] = 0.0;
                shifted[(c, n)] = f[(c, m - 1)] - f[(c, 0)];
            }
            return Ok(Fit {
                points_shifted: shifted,
                method: Some(method),
                residual_sq: None,
            });
        }
        Ok(Fit {
            points_shifted: shifted,
            method: Some(method),
            residual_sq: Some(sol.residual_sq),
        })
    }

    /// Error measures of the shifted points against the shifted data (the residual of
    /// [`Encoder::residual_into`]).
    /// After a Krylov fit its residual is used as it is: below [`AXPY_RESIDUAL_DIMS`] dims
    /// [`Encoder::residual_into`] forms the same one, to the bit (the same products,
    /// subtracted in the same order).
    fn measure(
        &mut self,
        points_shifted: &DMatrix<Real>,
        f: &DMatrix<Real>,
        method: Option<Method>,
    ) -> ErrorMeasures {
        let (d, m) = f.shape();
        let residual = if method == Some(Method::Krylov) && d < AXPY_RESIDUAL_DIMS {
            &self.solver.krylov_residual()[..m * d]
        } else {
            self.residual_into(points_shifted);
            self.residual.as_slice()
        };
        self.row_sq.clear();
        self.row_sq.resize(m, 0.0);
        for col in residual.chunks_exact(m) {
            for (s, e) in self.row_sq.iter_mut().zip(col) {
                *s += e * e;
            }
        }
        let sum: Real = self.row_sq.iter().sum();
        let max = self.row_sq.iter().fold(0.0, |a: Real, &b| a.max(b));
        ErrorMeasures {
            l2: sum.sqrt(),
            rmse: (sum / m as Real).sqrt(),
            max: max.sqrt(),
        }
    }

    /// Eᵀ = (F − σ)ᵀ − Aᵀ·(P − σ)ᵀ into `residual` (m × d), from the cached Aᵀ and (F − σ)ᵀ.
    fn residual_into(&mut self, points_shifted: &DMatrix<Real>) {
        let (m, d) = self.shifted.shape();
        resize(&mut self.residual, m, d);
        self.residual.copy_from(&self.shifted);
        if d < AXPY_RESIDUAL_DIMS {
            // Eᵀ[:, c] −= Σ_i Aᵀ[:, i]·P[c, i]: contiguous axpys, two dims per read of a
            // column (a general product with a few columns spends its time packing). The
            // sink's column goes first and alone, as in the pinned fit's right-hand side,
            // then the source's (its shifted point is 0), then the inner columns in the
            // Krylov check's groups of four, so a Krylov fit's residual comes out the same to
            // the bit.
            let n = self.cols.ncols() - 1;
            for run in [n..n + 1, 0..1, 1..n] {
                subtract_columns(
                    self.residual.as_mut_slice(),
                    m,
                    self.cols.as_slice(),
                    &run,
                    |i, c| points_shifted[(c, i)],
                );
            }
        } else {
            self.residual
                .gemm(-1.0, &self.cols, &points_shifted.transpose(), 1.0);
        }
    }
}

/// Encodes a demonstration with a given basis (δ fixed). See [`crate::delta`] for automatic δ.
///
/// ```
/// # use vap_core::{Demonstration, basis::Basis, encode::{encode, Endpoints}};
/// # use nalgebra::DMatrix;
/// // Bernstein reproduces a straight line exactly, and pinned mode keeps both ends.
/// let f = DMatrix::from_fn(2, 50, |c, j| (c + 1) as f64 * j as f64);
/// let demo = Demonstration::uniform("line", vec!["x".into(), "y".into()], 10.0, f)?;
/// let enc = encode(&demo, &Basis::bernstein(6)?, Endpoints::Pinned)?;
/// assert!(enc.error().max < 1e-9);
/// assert_eq!(enc.sink(), vec![49.0, 98.0]);
/// # Ok::<(), vap_core::CoreError>(())
/// ```
pub fn encode(demo: &Demonstration, basis: &Basis, endpoints: Endpoints) -> Result<Encoding> {
    Encoder::new().encode(basis, endpoints, &demo.t_norm(), demo.positions())
}

crate::simd::avx2_dispatch! {
    /// Σ_j w_j·e0_j and Σ_j w_j·e1_j with w_j = z_j(t_j − c)², also adding w to `g` when
    /// `ADD` is set; eight lanes each (so the loop vectorises and pipelines; the sums are
    /// reassociated).
    fn slope_dots<const ADD: bool>(
        z: &[Real],
        t: &[Real],
        c: Real,
        g: &mut [Real],
        e0: &[Real],
        e1: &[Real],
    ) -> (Real, Real) = slope_dots_lanes::<ADD>
}

#[inline(always)]
fn slope_dots_lanes<const ADD: bool>(
    z: &[Real],
    t: &[Real],
    c: Real,
    g: &mut [Real],
    e0: &[Real],
    e1: &[Real],
) -> (Real, Real) {
    const L: usize = 8;
    let m = z.len();
    let (t, g, e0, e1) = (&t[..m], &mut g[..m], &e0[..m], &e1[..m]);
    let (mut a0, mut a1) = ([0.0; L], [0.0; L]);
    for ((((z, t), g), x0), x1) in z
        .chunks_exact(L)
        .zip(t.chunks_exact(L))
        .zip(g.chunks_exact_mut(L))
        .zip(e0.chunks_exact(L))
        .zip(e1.chunks_exact(L))
    {
        for l in 0..L {
            let u = t[l] - c;
            let w = z[l] * (u * u);
            if ADD {
                g[l] += w;
            }
            a0[l] += w * x0[l];
            a1[l] += w * x1[l];
        }
    }
    let (mut s0, mut s1) = (lane_sum8(a0), lane_sum8(a1));
    for j in m / L * L..m {
        let u = t[j] - c;
        let w = z[j] * (u * u);
        if ADD {
            g[j] += w;
        }
        s0 += w * e0[j];
        s1 += w * e1[j];
    }
    (s0, s1)
}

fn resize(mat: &mut DMatrix<Real>, rows: usize, cols: usize) {
    if mat.shape() != (rows, cols) {
        *mat = DMatrix::zeros(rows, cols);
    }
}

/// Adds the shift back: σ to every point (Bernstein family), or to p₀ only (power).
fn unshift(basis: &Basis, points: &mut DMatrix<Real>, f: &DMatrix<Real>) {
    let power = matches!(basis.kind(), BasisKind::Power);
    for c in 0..f.nrows() {
        let s = f[(c, 0)];
        if power {
            points[(c, 0)] += s;
        } else {
            for i in 0..points.ncols() {
                points[(c, i)] += s;
            }
        }
    }
    // The ends are the samples themselves, bit for bit (x − s + s may round).
    if !power {
        let last = points.ncols() - 1;
        for c in 0..f.nrows() {
            points[(c, 0)] = f[(c, 0)];
            if points.ncols() > 1 {
                points[(c, last)] = f[(c, f.ncols() - 1)];
            }
        }
    }
}

fn check_inputs(basis: &Basis, t_norm: &[Real], f: &DMatrix<Real>) -> Result<()> {
    let (d, m) = f.shape();
    if d == 0 || m < 2 {
        return Err(CoreError::EmptyDemonstration {
            samples: m,
            dims: d,
        });
    }
    if t_norm.len() != m {
        return Err(CoreError::SizeMismatch {
            what: "timestamps vs samples",
            expected: m,
            got: t_norm.len(),
        });
    }
    if m < basis.len() {
        return Err(CoreError::TooFewSamples {
            order: basis.order(),
            needed: basis.len(),
            samples: m,
        });
    }
    check_finite("position", f)
}

fn check_finite(what: &'static str, f: &DMatrix<Real>) -> Result<()> {
    for (j, col) in f.column_iter().enumerate() {
        if let Some(&v) = col.iter().find(|v| !v.is_finite()) {
            return Err(CoreError::NonFinite {
                what,
                index: j,
                value: v,
            });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The slope's AVX2 copy gives the SSE2 copy's sums and G to the bit.
    #[test]
    fn slope_dots_avx2_copy_gives_the_same_bits() {
        #[cfg(target_arch = "x86_64")]
        if crate::simd::avx2() {
            let m = 1001;
            let v = |k: usize| -> Vec<Real> {
                (0..m)
                    .map(|j| ((j * (k + 2)) as Real * 0.29).cos().abs())
                    .collect()
            };
            let (z, t, e0, e1) = (v(1), v(2), v(3), v(4));
            let (mut g_plain, mut g_avx) = (v(5), v(5));
            let plain = slope_dots_lanes::<true>(&z, &t, 0.4, &mut g_plain, &e0, &e1);
            // On this CPU (it has AVX2) the dispatching function runs the AVX2 copy.
            let avx = slope_dots::<true>(&z, &t, 0.4, &mut g_avx, &e0, &e1);
            assert_eq!(
                (plain.0.to_bits(), plain.1.to_bits()),
                (avx.0.to_bits(), avx.1.to_bits())
            );
            let bits = |a: &[Real]| a.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&g_plain), bits(&g_avx));
        }
    }

    /// The Krylov path gives Householder's fit, on smooth, sharp and noisy curves, n = 3…60,
    /// δ = 0.01…1e4, m from 70 to 3000: the error to 1e-8 and the fitted curve to 1e-7 of the
    /// data (measured: 4e-10 and 4e-12 up to n = 30; 1.7e-9 and 5.7e-9 at n = 45, where
    /// cond(A) puts both methods' rounding there). It serves at least 9 in 10 of the fits with
    /// n ≤ 30 and δ ≤ 1000; above, and where its checks fail, Householder does.
    #[test]
    fn krylov_fits_equal_householder_fits() {
        let mut curves = vec![
            crate::synth::bench_turn(2, 1000),
            crate::synth::bench_turn(3, 3000),
            crate::synth::bench_turn(2, 70),
        ];
        let (t, mut noisy) = crate::synth::bench_turn(2, 500);
        let mut state: u64 = 0x9e37_79b9_7f4a_7c15;
        for v in noisy.iter_mut() {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            *v += 0.01 * ((state >> 11) as Real / (1u64 << 53) as Real - 0.5);
        }
        curves.push((t, noisy));
        let mut fast = Encoder::new();
        let mut reference = Encoder::householder_only();
        let (mut eligible, mut served) = (0, 0);
        for (t, f) in &curves {
            for &n in &[3usize, 5, 10, 20, 30, 45, 60] {
                if t.len() < 2 * (n + 1) {
                    continue;
                }
                for &delta in &[0.01, 0.3, 3.0, 30.0, 100.0, 250.0, 400.0, 1000.0, 1e4] {
                    let basis = Basis::nbernstein(n, delta).unwrap();
                    let before = fast.solver_counts().krylov;
                    let a = fast.encode(&basis, Endpoints::Pinned, t, f).unwrap();
                    if n <= 30 && delta <= KRYLOV_MAX_DELTA {
                        eligible += 1;
                        served += fast.solver_counts().krylov - before;
                    }
                    let b = reference.encode(&basis, Endpoints::Pinned, t, f).unwrap();
                    let (ea, eb) = (a.error().l2, b.error().l2);
                    let scale = f.norm();
                    let curve = (a.decode(t).unwrap() - b.decode(t).unwrap()).norm();
                    let m = t.len();
                    // Beyond n = 30 at small δ, cond(A) nears 1e13 and Householder's rank
                    // rule flips with the last bits of its dot products (an error 5e-6 apart
                    // after a change of summation order); there Krylov must not be worse.
                    let gap = if n <= 30 { (ea - eb).abs() } else { ea - eb };
                    assert!(
                        gap <= 1e-8 * eb + 1e-13 * scale,
                        "n={n} δ={delta} m={m}: error {ea} vs Householder {eb}"
                    );
                    assert!(
                        curve <= 1e-7 * scale,
                        "n={n} δ={delta} m={m}: curves differ by {curve} (data {scale})"
                    );
                }
            }
        }
        assert!(
            10 * served >= 9 * eligible,
            "Krylov served {served} of {eligible} fits with n ≤ 30, δ ≤ {KRYLOV_MAX_DELTA}"
        );
        assert_eq!(reference.solver_counts().krylov, 0);
    }

    /// A Krylov fit's error measures come from its own residual; measuring the same points
    /// afresh (as `encode_fitted` does) gives them to the bit, in 1, 2 and 3 dims.
    #[test]
    fn krylov_residual_equals_the_measured_one_to_the_bit() {
        for d in 1..=3 {
            let (t, f) = crate::synth::bench_turn(d, 600);
            let basis = Basis::nbernstein(20, 100.0).unwrap();
            let mut enc = Encoder::new();
            let direct = enc.encode(&basis, Endpoints::Pinned, &t, &f).unwrap();
            let (_, points) = enc
                .l2_error_with_points(&basis, Endpoints::Pinned, &t, &f)
                .unwrap();
            assert_eq!(
                enc.solver_counts(),
                SolverCounts {
                    krylov: 2,
                    ..SolverCounts::default()
                },
                "d = {d}: Krylov served both fits"
            );
            let again = enc
                .encode_fitted(&basis, Endpoints::Pinned, &t, &f, points)
                .unwrap();
            let bits = |e: &Encoding| {
                let m = e.error();
                [m.l2.to_bits(), m.rmse.to_bits(), m.max.to_bits()]
            };
            assert_eq!(bits(&direct), bits(&again), "d = {d}");
            assert_eq!(direct.points(), again.points());
        }
        // Above KRYLOV_MAX_DIMS Householder serves (it is faster there).
        let (t, f) = crate::synth::bench_turn(KRYLOV_MAX_DIMS + 1, 600);
        let mut enc = Encoder::new();
        enc.encode(
            &Basis::nbernstein(20, 100.0).unwrap(),
            Endpoints::Pinned,
            &t,
            &f,
        )
        .unwrap();
        let counts = enc.solver_counts();
        assert_eq!((counts.krylov, counts.banded + counts.householder), (0, 1));
    }

    /// The pinned fit's error equals an SVD least-squares solve of the same system on the
    /// exact basis values, from Bernstein-like δ to δ = 1e5, where most entries lie below the
    /// 1e-20 that the QR's copy zeroes and the banded solver serves.
    #[test]
    fn pinned_error_matches_svd_least_squares_at_every_delta() {
        let (t, f) = crate::synth::bench_turn(2, 400);
        let (d, m) = f.shape();
        let n = 30;
        let mut enc = Encoder::new();
        for &delta in &[0.1, 100.0, 1e4, 1e5] {
            let banded = enc.solver_counts().banded;
            let basis = Basis::nbernstein(n, delta).unwrap();
            let cols = basis.columns(&t).unwrap();
            let tiny = cols.iter().filter(|&&v| v > 0.0 && v < 1e-20).count();
            let design = cols.columns(1, n - 1).into_owned();
            let rhs = DMatrix::from_fn(m, d, |j, c| {
                f[(c, j)] - f[(c, 0)] - cols[(j, n)] * (f[(c, m - 1)] - f[(c, 0)])
            });
            let x = design.clone().svd(true, true).solve(&rhs, 1e-15).unwrap();
            let svd_l2 = (&rhs - &design * x).norm();
            let l2 = enc.l2_error(&basis, Endpoints::Pinned, &t, &f).unwrap();
            assert!(
                (l2 - svd_l2).abs() <= 1e-9 * svd_l2,
                "δ = {delta} ({tiny} entries below 1e-20): QR {l2} vs SVD {svd_l2}"
            );
            if delta >= 1e4 {
                assert!(tiny > m, "δ = {delta}: only {tiny} tiny entries");
                assert_eq!(
                    enc.solver_counts().banded,
                    banded + 1,
                    "δ = {delta}: not banded"
                );
            }
        }
    }

    /// The analytic slope d‖E‖/d log₁₀δ agrees with finite differences of the error curve, from
    /// Bernstein-like δ = 0.05 to banded δ = 3e4, at n = 6, 15, 30, on 2 and 3 dims: to 1e-5 of
    /// |slope| + ‖E‖ (measured: 1e-10–2e-7 relative, up to 8e-5 at n = 30 and small δ, where
    /// cond(A) ≈ 1e8 blurs both sides).
    #[test]
    fn error_slope_matches_finite_differences() {
        let cases = [
            crate::synth::bench_turn(2, 400),
            crate::synth::bench_turn(3, 700),
        ];
        let mut enc = Encoder::new();
        for (t, f) in &cases {
            for &n in &[6usize, 15, 30] {
                for &x in &[-1.3, 0.0, 1.0, 2.0, 2.6, 3.3, 4.5] {
                    let basis = Basis::nbernstein(n, Real::powf(10.0, x)).unwrap();
                    let (l2, slope, _) = enc.l2_slope_with_points(&basis, t, f).unwrap();
                    let mut at = |x: Real| {
                        enc.l2_error(
                            &Basis::nbernstein(n, Real::powf(10.0, x)).unwrap(),
                            Endpoints::Pinned,
                            t,
                            f,
                        )
                        .unwrap()
                    };
                    // Richardson's extrapolation of two central differences (error O(h⁴));
                    // smaller steps drown in the rounding of ‖E‖ at small δ.
                    let h = 0.01;
                    let d = |at: &mut dyn FnMut(Real) -> Real, h: Real| {
                        (at(x + h) - at(x - h)) / (2.0 * h)
                    };
                    let fd = (4.0 * d(&mut at, h / 2.0) - d(&mut at, h)) / 3.0;
                    assert!(
                        (slope - fd).abs() <= 1e-5 * (fd.abs() + l2),
                        "n={n} log δ={x}: slope {slope} vs difference {fd} (l2 {l2})"
                    );
                    assert_eq!(l2, at(x), "the value is the plain fit's");
                }
            }
        }
    }
}
