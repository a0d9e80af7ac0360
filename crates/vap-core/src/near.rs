//! The near fit: the least-squares encoding whose inner VAPs all lie within reach of the
//! movement (docs/method.md, "The near fit").
//!
//! The free fit minimises ‖F − P·A‖_F alone. Where A's inner columns are nearly dependent
//! (N-Bernstein at a small δ, Bernstein at a high order) the minimum buys tiny error
//! reductions with huge, opposite VAP excursions, so the handles leave the screen. The near
//! fit adds one constraint per inner point:
//!
//! min_P ‖F − P·A‖_F  subject to  dist(p_k, path) ≤ ρ,  k = 1 … n−1,  ρ = r·extent,
//!
//! with the path the polyline through the samples and the extent its bounding-box diagonal
//! (r = [`DEFAULT_REACH`] by default). `dist(·, path)` is not convex, so each round solves a
//! convex restriction: p_k within ρ of one anchor point c_k on the path (a ball; every point
//! of the ball is within ρ of the path, so the result is feasible for the real constraint).
//!
//! - **Anchors.** Round one anchors VAP k at the sample where its basis function peaks (the
//!   path point it attends to). Each later round re-anchors every VAP at its nearest point on
//!   the path; the previous solution is feasible for the new balls, and a round is kept only
//!   when it lowers the error, so rounds never make the fit worse.
//! - **One round on k rows.** The free fit's Householder QR of the design (m × k) leaves R and
//!   Qᵀb; ‖F − P·A‖² = ‖E_free‖² + ‖R·X − Qᵀb‖² for the inner points X (k × d), so the
//!   constrained problem has k rows, not m, and never forms AᵀA. It is solved by ADMM with
//!   the splitting X = Z, Z in the balls: X ← (RᵀR + μI)⁻¹(RᵀQᵀb + μ(Z − U)) through one SVD
//!   of R (so changing μ costs nothing), Z ← the projection of X + U on the balls, U ← U + X − Z,
//!   with Boyd's residual balancing of μ, to a relative tolerance of 1e-7. The returned points
//!   are Z: inside the balls to rounding whatever the iteration count.
//! - **δ jointly** ([`encode_near_auto`]). The near error at δ is at least the free error at
//!   δ (a constrained minimum), so the free search's evaluations are lower bounds: the near fit
//!   is evaluated at them in ascending order of the free error, on the search's subsample,
//!   until the next bound is no better than the best near error found. Brent's method then
//!   refines log₁₀ δ within a grid cell of the best, and the result is the near fit on all
//!   samples there (or at the free δ* when the free fit already keeps its VAPs near: then the
//!   near fit is the free fit, bit for bit).
//!
//! **Endpoints.** Pinned: σ and ζ are the end samples and only the inner points move. Paper:
//! all n+1 points are fitted with the inner ones constrained, then σ and ζ are overwritten by
//! the end samples, as the paper's rule does.
//!
//! **Bases.** Bernstein and N-Bernstein (the power basis has no points on the path to speak
//! of, and is refused). For both the constrained problem is always feasible (the anchors
//! themselves are in it); what it costs is error: Bernstein at a high order needs its VAPs far
//! off to reproduce sharp turns, so its near fit trades much more error than N-Bernstein's,
//! which also has δ to trade with.

use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

use crate::basis::{Basis, BasisKind};
use crate::delta::{DeltaResult, DeltaSearch, brent, encode_auto, subsample_indices};
use crate::encode::{Encoding, Endpoints, ErrorMeasures};
use crate::linalg::{LsWorkspace, least_squares_triangle, solve_least_squares_combined};
use crate::{CoreError, Demonstration, Real, Result};

/// The default reach r: every inner VAP within 10 % of the path's extent.
pub const DEFAULT_REACH: Real = 0.1;

/// How the inner points are chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Fit {
    /// The plain least-squares fit (the paper's): the VAPs go wherever the error wants them.
    #[default]
    Free,
    /// The least-squares fit with every inner VAP within reach of the path.
    Near,
}

impl Fit {
    /// The name used in files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Self::Free => "free",
            Self::Near => "near",
        }
    }
}

/// Settings of the near fit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NearOptions {
    /// r: the farthest an inner VAP may be from the path, as a fraction of the extent (≥ 0).
    pub reach: Real,
    /// Rounds that re-anchor each VAP at its nearest path point after the first (0: the
    /// attention-time anchors only, one convex problem).
    pub reanchor: usize,
    /// Most ADMM iterations per round.
    pub max_iters: usize,
    /// Relative tolerance of the ADMM residuals.
    pub tol: Real,
    /// Most near evaluations of the δ search at the free search's points (before Brent).
    pub max_candidates: usize,
    /// Most evaluations of each Brent refinement of δ.
    pub refine_evals: usize,
    /// Brent refines around this many of the best evaluated δ.
    pub refine_starts: usize,
}

impl Default for NearOptions {
    fn default() -> Self {
        Self {
            reach: DEFAULT_REACH,
            reanchor: 3,
            max_iters: 600,
            tol: 1e-7,
            max_candidates: 20,
            refine_evals: 8,
            refine_starts: 1,
        }
    }
}

impl NearOptions {
    /// The defaults with reach r.
    pub fn with_reach(reach: Real) -> Self {
        Self {
            reach,
            ..Self::default()
        }
    }

    fn check(&self) -> Result<()> {
        if !(self.reach.is_finite() && self.reach >= 0.0) {
            return Err(CoreError::InvalidParameter {
                what: "reach",
                rule: "finite and at least 0",
                value: self.reach,
            });
        }
        Ok(())
    }
}

/// What the near search did, beside the encoding.
#[derive(Debug, Clone, PartialEq)]
pub struct NearReport {
    /// The farthest inner VAP's distance from the path over the extent (≤ the reach asked).
    pub reach: Real,
    /// The free fit's error at its own automatic δ, for comparison (l2).
    pub free_l2: Real,
    /// The free fit's δ*.
    pub free_delta: Real,
    /// The free fit already kept every VAP within reach: the result is the free fit.
    pub free_was_near: bool,
    /// Near evaluations on the subsample (or all samples when the data is short).
    pub evaluations: usize,
}

/// The bounding-box diagonal of the samples (d × m): the path's extent.
pub fn extent(f: &DMatrix<Real>) -> Real {
    f.row_iter()
        .map(|row| {
            let (lo, hi) = row
                .iter()
                .fold((Real::INFINITY, Real::NEG_INFINITY), |(lo, hi), &v| {
                    (lo.min(v), hi.max(v))
                });
            if hi >= lo { (hi - lo).powi(2) } else { 0.0 }
        })
        .sum::<Real>()
        .sqrt()
}

/// The nearest point to `p` on the polyline through the columns of `f` (d × m, m ≥ 1), and
/// the squared distance to it.
fn nearest_on_path(f: &DMatrix<Real>, p: &[Real]) -> (Vec<Real>, Real) {
    let d = f.nrows();
    let m = f.ncols();
    let dist_sq = |j: usize| -> Real { (0..d).map(|i| (f[(i, j)] - p[i]).powi(2)).sum() };
    let (mut best_j, mut best_u, mut best) = (0, 0.0, dist_sq(0));
    for j in 0..m.saturating_sub(1) {
        let (mut ab2, mut apab) = (0.0, 0.0);
        for i in 0..d {
            let ab = f[(i, j + 1)] - f[(i, j)];
            ab2 += ab * ab;
            apab += (p[i] - f[(i, j)]) * ab;
        }
        let u = if ab2 > 0.0 {
            (apab / ab2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let dd: Real = (0..d)
            .map(|i| {
                let q = f[(i, j)] + u * (f[(i, j + 1)] - f[(i, j)]);
                (q - p[i]).powi(2)
            })
            .sum();
        if dd < best {
            (best_j, best_u, best) = (j, u, dd);
        }
    }
    let q = (0..d)
        .map(|i| {
            if best_j + 1 < m {
                f[(i, best_j)] + best_u * (f[(i, best_j + 1)] - f[(i, best_j)])
            } else {
                f[(i, best_j)]
            }
        })
        .collect();
    (q, best)
}

/// Each inner point's distance (columns 1 … n−1 of `points`, d × (n+1)) from the polyline of
/// the samples `f` (d × m).
pub fn vap_distances(points: &DMatrix<Real>, f: &DMatrix<Real>) -> Vec<Real> {
    let k = points.ncols();
    if k < 3 || f.ncols() == 0 || points.nrows() != f.nrows() {
        return Vec::new();
    }
    (1..k - 1)
        .map(|c| {
            let p: Vec<Real> = points.column(c).iter().copied().collect();
            nearest_on_path(f, &p).1.sqrt()
        })
        .collect()
}

/// The reach of an encoding: its farthest inner VAP's distance from the path over the path's
/// extent. 0 without inner VAPs; for a path of zero extent, 0 when every VAP is on it and ∞
/// otherwise.
///
/// ```
/// # use vap_core::near::reach;
/// # use nalgebra::DMatrix;
/// let path = DMatrix::from_row_slice(2, 3, &[0.0, 3.0, 3.0, 0.0, 0.0, 4.0]); // extent 5
/// let points = DMatrix::from_row_slice(2, 3, &[0.0, 2.0, 3.0, 0.0, 1.0, 4.0]);
/// assert!((reach(&points, &path) - 0.2).abs() < 1e-15); // (2, 1) is 1 from the first leg
/// ```
pub fn reach(points: &DMatrix<Real>, f: &DMatrix<Real>) -> Real {
    let far = vap_distances(points, f).into_iter().fold(0.0, Real::max);
    let ext = extent(f);
    if far == 0.0 {
        0.0
    } else if ext > 0.0 {
        far / ext
    } else {
        Real::INFINITY
    }
}

/// The near encoding at a fixed basis (δ as given): see the module docs. Where the free fit
/// already keeps every VAP within reach it is the result, bit for bit.
///
/// ```
/// # use vap_core::{Demonstration, basis::Basis, encode::{encode, Endpoints}};
/// # use vap_core::near::{encode_near, reach, NearOptions};
/// # use nalgebra::DMatrix;
/// // A sharp turn at order 12: the free Bernstein fit throws its VAPs far off the path.
/// let f = DMatrix::from_fn(2, 200, |c, j| {
///     let t = j as f64 / 199.0;
///     if c == 0 { t.min(0.5) } else { (t - 0.5).max(0.0) }
/// });
/// let demo = Demonstration::uniform("turn", vec!["x".into(), "y".into()], 10.0, f)?;
/// let basis = Basis::bernstein(12)?;
/// let free = encode(&demo, &basis, Endpoints::Pinned)?;
/// let near = encode_near(&demo, &basis, Endpoints::Pinned, &NearOptions::default())?;
/// assert!(reach(free.points(), demo.positions()) > 0.1);
/// assert!(reach(near.points(), demo.positions()) <= 0.1);
/// assert!(near.error().l2 >= free.error().l2);
/// # Ok::<(), vap_core::CoreError>(())
/// ```
pub fn encode_near(
    demo: &Demonstration,
    basis: &Basis,
    endpoints: Endpoints,
    opts: &NearOptions,
) -> Result<Encoding> {
    opts.check()?;
    let t = demo.t_norm();
    let f = demo.positions();
    if basis.kind() != BasisKind::Power {
        let free = crate::encode::encode(demo, basis, endpoints)?;
        if reach(free.points(), f) <= opts.reach {
            return Ok(free);
        }
    }
    let problem = Problem::new(f, extent(f) * opts.reach);
    let (points, _) = problem.solve(basis, endpoints, &t, f, opts)?;
    finish(basis, endpoints, points, &t, f)
}

/// The near encoding with δ searched jointly (N-Bernstein): see the module docs.
///
/// When the free fit at its automatic δ already keeps every VAP within reach, that is the
/// result, bit for bit ([`NearReport::free_was_near`]).
pub fn encode_near_auto(
    demo: &Demonstration,
    order: usize,
    endpoints: Endpoints,
    opts: &NearOptions,
) -> Result<(Encoding, NearReport)> {
    opts.check()?;
    let (free, found) = encode_auto(demo, order, endpoints)?;
    let f = demo.positions();
    let free_reach = reach(free.points(), f);
    let mut report = NearReport {
        reach: free_reach,
        free_l2: free.error().l2,
        free_delta: found.delta,
        free_was_near: free_reach <= opts.reach,
        evaluations: 0,
    };
    if report.free_was_near {
        return Ok((free, report));
    }
    let t = demo.t_norm();
    let rho = extent(f) * opts.reach;
    let delta = search(order, endpoints, &t, f, rho, &found, opts, &mut report)?;
    let basis = Basis::nbernstein(order, delta)?;
    let problem = Problem::new(f, rho);
    let (points, _) = problem.solve(&basis, endpoints, &t, f, opts)?;
    let enc = finish(&basis, endpoints, points, &t, f)?;
    report.reach = reach(enc.points(), f);
    Ok((enc, report))
}

/// The δ of the joint search (module docs), on the free search's subsample.
#[allow(clippy::too_many_arguments)]
fn search(
    order: usize,
    endpoints: Endpoints,
    t: &[Real],
    f: &DMatrix<Real>,
    rho: Real,
    found: &DeltaResult,
    opts: &NearOptions,
    report: &mut NearReport,
) -> Result<Real> {
    let search_opts = DeltaSearch::default();
    let idx = subsample_indices(order, t.len(), &search_opts);
    // Lower bounds on the same data the near fit is evaluated on.
    let (ts, fs, bounds) = match &idx {
        Some(idx) if !found.coarse.is_empty() => (
            idx.iter().map(|&j| t[j]).collect::<Vec<_>>(),
            DMatrix::from_fn(f.nrows(), idx.len(), |c, j| f[(c, idx[j])]),
            found.coarse.clone(),
        ),
        _ => (t.to_vec(), f.clone(), found.evaluated.clone()),
    };
    let problem = Problem::new(&fs, rho);
    let mut cache: Vec<(Real, Real)> = Vec::new();
    let mut eval = |x: Real, report: &mut NearReport| -> Result<Real> {
        if let Some(&(_, e)) = cache.iter().find(|(cx, _)| cx.to_bits() == x.to_bits()) {
            return Ok(e);
        }
        let basis = Basis::nbernstein(order, Real::powf(10.0, x))?;
        let (_, l2) = problem.solve(&basis, endpoints, &ts, &fs, opts)?;
        report.evaluations += 1;
        cache.push((x, l2));
        Ok(l2)
    };
    let mut candidates: Vec<(Real, Real)> = bounds
        .iter()
        .filter(|(d, e)| d.is_finite() && *d > 0.0 && e.is_finite())
        .map(|&(d, e)| (d.log10(), e))
        .collect();
    candidates.sort_by(|a, b| a.1.total_cmp(&b.1));
    let mut seen: Vec<(Real, Real)> = Vec::new();
    let mut best = Real::INFINITY;
    for &(x, bound) in candidates.iter().take(opts.max_candidates.max(1)) {
        if bound >= best {
            break;
        }
        let e = eval(x, report)?;
        best = best.min(e);
        seen.push((x, e));
    }
    if !best.is_finite() {
        return Ok(found.delta);
    }
    // Brent within a grid cell of each of the best `refine_starts` points, inside the search
    // range; the best of all.
    seen.sort_by(|a, b| a.1.total_cmp(&b.1));
    let cell = (search_opts.hi.log10() - search_opts.lo.log10()) / (search_opts.grid - 1) as Real;
    let mut result = seen[0];
    for &start in seen.iter().take(opts.refine_starts.max(1)) {
        let lo = (start.0 - cell).max(search_opts.lo.log10());
        let hi = (start.0 + cell).min(search_opts.hi.log10());
        let found = brent(lo, hi, start, 0.01, opts.refine_evals, |x| eval(x, report))?;
        if found.1 < result.1 {
            result = found;
        }
    }
    Ok(Real::powf(10.0, result.0))
}

/// The encoding of fitted points: their error measured on all samples.
fn finish(
    basis: &Basis,
    endpoints: Endpoints,
    points: DMatrix<Real>,
    t: &[Real],
    f: &DMatrix<Real>,
) -> Result<Encoding> {
    let enc = Encoding::from_points(basis.clone(), endpoints, points, ErrorMeasures::default())?;
    let error = enc.error_against(t, f)?;
    if !error.l2.is_finite() {
        return Err(CoreError::Numerical(
            "positions are too large to encode (differences overflow f64)",
        ));
    }
    Encoding::from_points(basis.clone(), endpoints, enc.points().clone(), error)
}

/// The path (shifted by the source) and the radius ρ, for the fits of one demonstration.
struct Problem {
    /// F − σ·1ᵀ.
    path: DMatrix<Real>,
    rho: Real,
}

impl Problem {
    fn new(f: &DMatrix<Real>, rho: Real) -> Self {
        let mut path = f.clone();
        for i in 0..f.nrows() {
            let s = f[(i, 0)];
            path.row_mut(i).add_scalar_mut(-s);
        }
        Self { path, rho }
    }

    /// The near points (d × (n+1), unshifted) at this basis on (t, f), and ‖F − P·A‖_F of the
    /// constrained optimum before the paper rule overwrites its ends.
    fn solve(
        &self,
        basis: &Basis,
        endpoints: Endpoints,
        t: &[Real],
        f: &DMatrix<Real>,
        opts: &NearOptions,
    ) -> Result<(DMatrix<Real>, Real)> {
        if basis.kind() == BasisKind::Power {
            return Err(CoreError::InvalidOption {
                what: "the near fit needs a Bernstein or N-Bernstein basis (the power basis has no points on the path)",
                value: basis.order() as Real,
            });
        }
        let (d, m) = f.shape();
        let n = basis.order();
        if m < n + 1 {
            return Err(CoreError::TooFewSamples {
                order: n,
                needed: n + 1,
                samples: m,
            });
        }
        if t.len() != m {
            return Err(CoreError::SizeMismatch {
                what: "samples vs timestamps",
                expected: m,
                got: t.len(),
            });
        }
        let cols = basis.columns(t)?; // m × (n+1)
        let pinned = endpoints == Endpoints::Pinned;
        // Design columns: the inner ones (pinned) or all (paper); right-hand sides: the data
        // shifted by σ, minus ζ's column when it is pinned.
        let first = usize::from(pinned);
        let k = if pinned { n - 1 } else { n + 1 };
        let sink: Vec<Real> = (0..d).map(|i| self.path[(i, m - 1)]).collect();
        let mut w = DMatrix::zeros(m, k + d);
        for c in 0..k {
            w.column_mut(c).copy_from(&cols.column(first + c));
        }
        for i in 0..d {
            for j in 0..m {
                let pinned_sink = if pinned { sink[i] * cols[(j, n)] } else { 0.0 };
                w[(j, k + i)] = self.path[(i, j)] - pinned_sink;
            }
        }
        let mut points = DMatrix::zeros(d, n + 1);
        for i in 0..d {
            points[(i, n)] = sink[i];
        }
        if k == 0 {
            let l2 = residual_l2(&cols, &points, &self.path);
            return Ok((unshift(points, f), l2));
        }
        let mut ws = LsWorkspace::default();
        let sol = solve_least_squares_combined(&mut w, k, &mut ws);
        // Constrained rows of X (k × d): the inner points.
        let inner: Vec<usize> = if pinned {
            (0..k).collect()
        } else {
            (1..k - 1).collect()
        };
        let x_free = sol.x.clone();
        let free_ok = inner.iter().all(|&r| {
            let p: Vec<Real> = x_free.row(r).iter().copied().collect();
            nearest_on_path(&self.path, &p).1.sqrt() <= self.rho
        });
        let x = if free_ok {
            x_free
        } else {
            let (g, y) = least_squares_triangle(&w, k, &ws);
            let admm = Admm::new(&g, &y)?;
            // Round one: each VAP anchored at the sample where its basis function peaks.
            let mut anchors = DMatrix::zeros(k, d);
            for &r in &inner {
                let col = cols.column(first + r);
                let j = col.iamax();
                for i in 0..d {
                    anchors[(r, i)] = self.path[(i, j)];
                }
            }
            let radius = self.rho * (1.0 - 1e-9);
            let mut best = admm.solve(&anchors, &inner, radius, &x_free, opts);
            let mut best_obj = admm.objective(&best);
            for _ in 0..opts.reanchor {
                let mut moved = false;
                for &r in &inner {
                    let p: Vec<Real> = best.row(r).iter().copied().collect();
                    let (q, _) = nearest_on_path(&self.path, &p);
                    for i in 0..d {
                        moved |= anchors[(r, i)].to_bits() != q[i].to_bits();
                        anchors[(r, i)] = q[i];
                    }
                }
                if !moved {
                    break;
                }
                let next = admm.solve(&anchors, &inner, radius, &best, opts);
                let obj = admm.objective(&next);
                if obj < best_obj {
                    (best, best_obj) = (next, obj);
                } else {
                    break;
                }
            }
            best
        };
        for c in 0..k {
            for i in 0..d {
                points[(i, first + c)] = x[(c, i)];
            }
        }
        if !pinned {
            // Paper: fit with free ends, then the ends are the end samples.
            let l2 = residual_l2(&cols, &points, &self.path);
            for i in 0..d {
                points[(i, 0)] = 0.0;
                points[(i, n)] = sink[i];
            }
            return Ok((unshift(points, f), l2));
        }
        let l2 = residual_l2(&cols, &points, &self.path);
        Ok((unshift(points, f), l2))
    }
}

/// ‖F_shifted − P_shifted·A‖_F with A given as its columns (m × (n+1)).
fn residual_l2(cols: &DMatrix<Real>, points: &DMatrix<Real>, path: &DMatrix<Real>) -> Real {
    let recon = points * cols.transpose();
    (path - recon).norm()
}

/// Points shifted by σ back to the data's coordinates, with σ and ζ the end samples exactly.
fn unshift(mut points: DMatrix<Real>, f: &DMatrix<Real>) -> DMatrix<Real> {
    let (n, m) = (points.ncols() - 1, f.ncols());
    for i in 0..f.nrows() {
        let s = f[(i, 0)];
        points.row_mut(i).add_scalar_mut(s);
        points[(i, 0)] = s;
        points[(i, n)] = f[(i, m - 1)];
    }
    points
}

/// ADMM on min ½‖G·X − Y‖²_F over X (k × d) with some rows in balls (module docs).
struct Admm {
    /// Vᵀ of G = U·Σ·Vᵀ (k × k) and σ², for (GᵀG + μI)⁻¹ = V·diag(1/(σ² + μ))·Vᵀ.
    v_t: DMatrix<Real>,
    sigma_sq: Vec<Real>,
    /// Vᵀ·Gᵀ·Y (k × d).
    vt_gty: DMatrix<Real>,
    g: DMatrix<Real>,
    y: DMatrix<Real>,
}

impl Admm {
    fn new(g: &DMatrix<Real>, y: &DMatrix<Real>) -> Result<Self> {
        let k = g.ncols();
        let svd = g
            .clone()
            .try_svd(false, true, Real::EPSILON, 10_000)
            .ok_or(CoreError::Numerical(
                "the SVD of the near fit's triangle did not converge",
            ))?;
        let v_t = svd.v_t.ok_or(CoreError::Numerical(
            "the SVD of the near fit's triangle has no V",
        ))?;
        if v_t.nrows() != k {
            return Err(CoreError::Numerical(
                "the near fit's triangle is not square",
            ));
        }
        let sigma_sq = svd.singular_values.iter().map(|s| s * s).collect();
        let vt_gty = &v_t * (g.transpose() * y);
        Ok(Self {
            v_t,
            sigma_sq,
            vt_gty,
            g: g.clone(),
            y: y.clone(),
        })
    }

    fn objective(&self, x: &DMatrix<Real>) -> Real {
        (&self.g * x - &self.y).norm_squared()
    }

    /// Z in the balls (row r of `rows` within `radius` of row r of `anchors`) minimising the
    /// objective, started at `start`.
    fn solve(
        &self,
        anchors: &DMatrix<Real>,
        rows: &[usize],
        radius: Real,
        start: &DMatrix<Real>,
        opts: &NearOptions,
    ) -> DMatrix<Real> {
        let (k, d) = start.shape();
        let project = |v: &mut DMatrix<Real>| {
            for &r in rows {
                let norm = (0..d)
                    .map(|i| (v[(r, i)] - anchors[(r, i)]).powi(2))
                    .sum::<Real>()
                    .sqrt();
                if norm.is_nan() || norm > radius {
                    let s = if norm.is_finite() && norm > 0.0 {
                        radius / norm
                    } else {
                        0.0
                    };
                    for i in 0..d {
                        v[(r, i)] = anchors[(r, i)] + s * (v[(r, i)] - anchors[(r, i)]);
                    }
                }
            }
        };
        let mut z = start.clone();
        project(&mut z);
        let mut u = DMatrix::zeros(k, d);
        let mean_sq = self.sigma_sq.iter().sum::<Real>() / k.max(1) as Real;
        let mut mu = if mean_sq > 0.0 { 1e-2 * mean_sq } else { 1.0 };
        let scale = (k * d) as Real;
        for _ in 0..opts.max_iters {
            // X = V·diag(1/(σ² + μ))·Vᵀ·(GᵀY + μ(Z − U)).
            let mut c = &self.vt_gty + (&self.v_t * (&z - &u)) * mu;
            for (r, s2) in self.sigma_sq.iter().enumerate() {
                let w = 1.0 / (s2 + mu);
                c.row_mut(r).scale_mut(w);
            }
            let x = self.v_t.tr_mul(&c);
            let mut z_new = &x + &u;
            project(&mut z_new);
            let primal = (&x - &z_new).norm();
            let dual = mu * (&z_new - &z).norm();
            u += &x - &z_new;
            z = z_new;
            let eps_pri = opts.tol * (x.norm().max(z.norm()) + radius * scale.sqrt());
            let eps_dual = opts.tol * (mu * u.norm()).max(Real::MIN_POSITIVE);
            if primal <= eps_pri && dual <= eps_dual {
                break;
            }
            if primal > 10.0 * dual {
                mu *= 2.0;
                u /= 2.0;
            } else if dual > 10.0 * primal {
                mu /= 2.0;
                u *= 2.0;
            }
        }
        z
    }
}
