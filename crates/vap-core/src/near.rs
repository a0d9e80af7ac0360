//! The near fit: the least-squares encoding whose inner VAPs all lie within reach of the
//! movement (docs/method.md §14).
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
//!   when it lowers the error, so rounds never make the fit worse. A round whose dual bound
//!   reaches the best error so far is stopped there (it cannot be kept). Nearest points are
//!   exact: the polyline keeps the bounding box of every 16 segments, and a query reads only
//!   the boxes that can hold its nearest point.
//! - **One round on k rows.** The free fit's Householder QR of the design (m × k) leaves R and
//!   Qᵀb; ‖F − P·A‖² = ‖E_free‖² + ‖R·X − Qᵀb‖² for the inner points X (k × d), so the
//!   constrained problem has k rows, not m, and never forms AᵀA. It is solved on its dual, one
//!   multiplier λ_r ≥ 0 per ball. At given λ the Lagrangian's minimiser is a regularised
//!   least-squares solution (Givens rotations of R's triangle with the rows √λ_r·e_r), and its
//!   value φ(λ) is a lower bound on the optimum. Newton's method raises φ: its step solves the
//!   secular equations 1/ρ − 1/‖x_r − c_r‖ = 0 of the rows that are active or outside their
//!   ball (nearly linear in λ where the point is far out), a row the step would take below
//!   zero is fixed at zero and the system re-solved; a step that does not raise φ is halved
//!   once and then replaced by Newton's step on φ itself (an ascent direction) with Armijo
//!   backtracking. It stops when the minimiser pulled into the balls (always feasible: that is
//!   the point returned) is within a relative duality gap of `tol` of φ. Round one starts
//!   from the multipliers of round one at the nearest δ already evaluated, the later rounds
//!   from the round before.
//! - **δ jointly** ([`encode_near_auto`]). The near error at δ is at least the free error at
//!   δ (a constrained minimum), so the free search's evaluations are lower bounds: the near fit
//!   is evaluated at them in ascending order of the free error, on the search's subsample,
//!   until the next bound is no better than the best near error found. Brent's method then
//!   refines log₁₀ δ within a grid cell of the best, seeded with the candidates evaluated there
//!   (they cluster around the free δ*, so its first steps are parabolic and its bracket
//!   starts narrow), and the result is the near fit on all samples there (or at the free δ*
//!   when the free fit already keeps its VAPs near: then the near fit is the free fit, bit for
//!   bit).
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

use std::cmp::Ordering;

use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

use crate::basis::{Basis, BasisKind};
use crate::delta::{DeltaResult, DeltaSearch, brent_seeded, encode_auto, subsample_indices};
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
    /// Most Newton steps per round.
    pub max_iters: usize,
    /// Relative duality gap at which a round stops: (objective − dual bound) over the
    /// squared error ½‖F − P·A‖².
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
            max_iters: 50,
            tol: 1e-9,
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

/// Segments per box of [`Polyline`]: a query reads one box per this many segments and then
/// only the segments of boxes that could hold the nearest point.
const RUN: usize = 16;

/// The polyline through the columns of `f` (d × m, m ≥ 1), with the bounding box of every
/// run of [`RUN`] segments, for exact nearest-point queries.
struct Polyline {
    f: DMatrix<Real>,
    /// Box b's lower and upper corner (d entries each, box after box); box b holds segments
    /// b·RUN … (b+1)·RUN − 1, i.e. the vertices b·RUN … (b+1)·RUN.
    lo: Vec<Real>,
    hi: Vec<Real>,
    /// (1e-9 × the largest coordinate)²: below it squared distances are rounding.
    floor_sq: Real,
}

impl Polyline {
    fn new(f: DMatrix<Real>) -> Self {
        let (d, m) = f.shape();
        let boxes = m.saturating_sub(1).div_ceil(RUN);
        let (mut lo, mut hi) = (Vec::with_capacity(boxes * d), Vec::with_capacity(boxes * d));
        let mut big: Real = 0.0;
        for b in 0..boxes {
            let (j0, j1) = (b * RUN, ((b + 1) * RUN).min(m - 1));
            for i in 0..d {
                let (mut l, mut h) = (Real::INFINITY, Real::NEG_INFINITY);
                for j in j0..=j1 {
                    l = l.min(f[(i, j)]);
                    h = h.max(f[(i, j)]);
                }
                lo.push(l);
                hi.push(h);
                big = big.max(l.abs()).max(h.abs());
            }
        }
        Self {
            f,
            lo,
            hi,
            floor_sq: (1e-9 * big).powi(2),
        }
    }

    /// Squared distance from `p` to segment j (j + 1 < m), and the segment's parameter
    /// u ∈ [0, 1] of the nearest point.
    fn segment(&self, j: usize, p: &[Real]) -> (Real, Real) {
        let d = p.len();
        let data = self.f.as_slice();
        let (a, b) = (&data[j * d..(j + 1) * d], &data[(j + 1) * d..(j + 2) * d]);
        let (mut ab2, mut apab) = (0.0, 0.0);
        for i in 0..d {
            let ab = b[i] - a[i];
            ab2 += ab * ab;
            apab += (p[i] - a[i]) * ab;
        }
        let u = if ab2 > 0.0 {
            (apab / ab2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let dd = (0..d)
            .map(|i| (a[i] + u * (b[i] - a[i]) - p[i]).powi(2))
            .sum();
        (dd, u)
    }

    /// A lower bound on the squared distance from `p` to the segments of box b.
    fn box_bound(&self, b: usize, p: &[Real]) -> Real {
        let d = p.len();
        let (lo, hi) = (&self.lo[b * d..(b + 1) * d], &self.hi[b * d..(b + 1) * d]);
        (0..d)
            .map(|i| (lo[i] - p[i]).max(p[i] - hi[i]).max(0.0).powi(2))
            .sum()
    }

    /// The nearest point to `p` (d entries) on the polyline and the squared distance to it.
    ///
    /// The same point as a scan of vertex 0 and then every segment in order keeping the first
    /// least distance: the least (distance, index) over the segments of the boxes that can
    /// hold it. The box with the least bound is read first; the others only where their
    /// bound is within rounding of the best distance so far (their segments are all
    /// farther).
    fn nearest(&self, p: &[Real]) -> (Vec<Real>, Real) {
        let f = &self.f;
        let (d, m) = f.shape();
        let data = f.as_slice();
        let boxes = self.lo.len() / d.max(1);
        // None: vertex 0, which precedes every segment.
        let (mut best_j, mut best_u): (Option<usize>, Real) = (None, 0.0);
        let mut best: Real = (0..d).map(|i| (data[i] - p[i]).powi(2)).sum();
        if boxes > 0 {
            let bounds: Vec<Real> = (0..boxes).map(|b| self.box_bound(b, p)).collect();
            let first = (0..boxes).fold(0, |a, b| if bounds[b] < bounds[a] { b } else { a });
            let mut scan = |b: usize, best: &mut Real| {
                for j in b * RUN..((b + 1) * RUN).min(m - 1) {
                    let (dd, u) = self.segment(j, p);
                    let first = match dd.total_cmp(best) {
                        Ordering::Less => true,
                        Ordering::Equal => best_j.is_some_and(|bj| j < bj),
                        Ordering::Greater => false,
                    };
                    if first {
                        (best_j, best_u, *best) = (Some(j), u, dd);
                    }
                }
            };
            scan(first, &mut best);
            for (b, &lb) in bounds.iter().enumerate() {
                if b != first && lb <= best * (1.0 + 1e-9) + self.floor_sq {
                    scan(b, &mut best);
                }
            }
        }
        let q = match best_j {
            Some(j) => (0..d)
                .map(|i| {
                    let (a, b) = (data[j * d + i], data[(j + 1) * d + i]);
                    a + best_u * (b - a)
                })
                .collect(),
            None => data[..d].to_vec(),
        };
        (q, best)
    }
}

/// Each inner point's distance (columns 1 … n−1 of `points`, d × (n+1)) from the polyline of
/// the samples `f` (d × m).
pub fn vap_distances(points: &DMatrix<Real>, f: &DMatrix<Real>) -> Vec<Real> {
    let k = points.ncols();
    if k < 3 || f.ncols() == 0 || points.nrows() != f.nrows() {
        return Vec::new();
    }
    let path = Polyline::new(f.clone());
    (1..k - 1)
        .map(|c| {
            let p: Vec<Real> = points.column(c).iter().copied().collect();
            path.nearest(&p).1.sqrt()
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
    let mut problem = Problem::new(f, extent(f) * opts.reach);
    let solved = problem.solve(basis, endpoints, &t, f, opts, None)?;
    problem.finish(basis, endpoints, solved.points, f)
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
    let (delta, warm) = search(order, endpoints, &t, f, rho, &found, opts, &mut report)?;
    let basis = Basis::nbernstein(order, delta)?;
    let mut problem = Problem::new(f, rho);
    let solved = problem.solve(&basis, endpoints, &t, f, opts, warm.as_deref())?;
    let enc = problem.finish(&basis, endpoints, solved.points, f)?;
    report.reach = reach(enc.points(), f);
    Ok((enc, report))
}

/// The δ of the joint search (module docs), on the free search's subsample, and the
/// multipliers there scaled to all samples (a warm start for the final fit).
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
) -> Result<(Real, Option<Vec<Real>>)> {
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
    let mut problem = Problem::new(&fs, rho);
    // Every evaluation: log₁₀ δ, the error and the multipliers. A new one starts from the
    // multipliers of the nearest δ evaluated (they change the work, not the optimum).
    let mut cache: Vec<(Real, Real, Vec<Real>)> = Vec::new();
    let mut eval = |x: Real, report: &mut NearReport| -> Result<Real> {
        if let Some((_, e, _)) = cache.iter().find(|(cx, _, _)| cx.to_bits() == x.to_bits()) {
            return Ok(*e);
        }
        let basis = Basis::nbernstein(order, Real::powf(10.0, x))?;
        let warm = cache
            .iter()
            .filter(|(_, _, l)| !l.is_empty())
            .min_by(|a, b| (a.0 - x).abs().total_cmp(&(b.0 - x).abs()))
            .map(|(_, _, l)| l.as_slice());
        let solved = problem.solve(&basis, endpoints, &ts, &fs, opts, warm)?;
        report.evaluations += 1;
        cache.push((x, solved.l2, solved.lambda));
        Ok(solved.l2)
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
        return Ok((found.delta, None));
    }
    // Brent within a grid cell of each of the best `refine_starts` points, inside the search
    // range; the best of all.
    seen.sort_by(|a, b| a.1.total_cmp(&b.1));
    let cell = (search_opts.hi.log10() - search_opts.lo.log10()) / (search_opts.grid - 1) as Real;
    let mut result = seen[0];
    for &start in seen.iter().take(opts.refine_starts.max(1)) {
        let lo = (start.0 - cell).max(search_opts.lo.log10());
        let hi = (start.0 + cell).min(search_opts.hi.log10());
        // Seeded with every evaluation inside the cell (the candidates cluster there).
        let mut seeds = vec![start];
        seeds.extend(
            seen.iter()
                .copied()
                .filter(|p| p.0.to_bits() != start.0.to_bits()),
        );
        let found = brent_seeded(lo, hi, &seeds, 0.01, opts.refine_evals, |x| eval(x, report))?;
        if found.1 < result.1 {
            result = found;
        }
    }
    // GᵀG grows with the samples, and with it the multipliers.
    let scale = t.len() as Real / ts.len() as Real;
    let warm = cache
        .iter()
        .find(|(x, _, _)| x.to_bits() == result.0.to_bits())
        .filter(|(_, _, l)| !l.is_empty())
        .map(|(_, _, l)| l.iter().map(|v| v * scale).collect());
    Ok((Real::powf(10.0, result.0), warm))
}

/// The path (shifted by the source), the radius ρ and the buffers of the fits of one
/// demonstration (reused from δ to δ).
struct Problem {
    /// The polyline of F − σ·1ᵀ.
    path: Polyline,
    rho: Real,
    /// Aᵀ (m × (n+1)) and the design with its right-hand sides (m × (k + d)).
    cols: DMatrix<Real>,
    w: DMatrix<Real>,
    ls: LsWorkspace,
}

/// One near fit: the points, the error and the multipliers of its last round (empty when
/// no round ran: the free fit was near, or nothing was constrained).
struct Solved {
    /// d × (n+1), unshifted.
    points: DMatrix<Real>,
    /// ‖F − P·A‖_F of the constrained optimum before the paper rule overwrites its ends.
    l2: Real,
    /// λ per row of X reached by round one (empty when no round ran: the free fit was
    /// near, or nothing was constrained).
    lambda: Vec<Real>,
}

impl Problem {
    fn new(f: &DMatrix<Real>, rho: Real) -> Self {
        let mut path = f.clone();
        for i in 0..f.nrows() {
            let s = f[(i, 0)];
            path.row_mut(i).add_scalar_mut(-s);
        }
        Self {
            path: Polyline::new(path),
            rho,
            cols: DMatrix::zeros(0, 0),
            w: DMatrix::zeros(0, 0),
            ls: LsWorkspace::default(),
        }
    }

    /// The near fit at this basis on (t, f) (module docs), started from the multipliers
    /// `warm` when given (they change the work, not the optimum).
    fn solve(
        &mut self,
        basis: &Basis,
        endpoints: Endpoints,
        t: &[Real],
        f: &DMatrix<Real>,
        opts: &NearOptions,
        warm: Option<&[Real]>,
    ) -> Result<Solved> {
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
        basis.columns_into(t, &mut self.cols)?;
        let (cols, path) = (&self.cols, &self.path.f);
        let pinned = endpoints == Endpoints::Pinned;
        // Design columns: the inner ones (pinned) or all (paper); right-hand sides: the data
        // shifted by σ, minus ζ's column when it is pinned.
        let first = usize::from(pinned);
        let k = if pinned { n - 1 } else { n + 1 };
        let sink: Vec<Real> = (0..d).map(|i| path[(i, m - 1)]).collect();
        let mut points = DMatrix::zeros(d, n + 1);
        for i in 0..d {
            points[(i, n)] = sink[i];
        }
        if k == 0 {
            let l2 = residual_l2(cols, &points, path);
            return Ok(Solved {
                points: unshift(points, f),
                l2,
                lambda: Vec::new(),
            });
        }
        if self.w.shape() != (m, k + d) {
            self.w = DMatrix::zeros(m, k + d);
        }
        let w = &mut self.w;
        for c in 0..k {
            w.column_mut(c).copy_from(&cols.column(first + c));
        }
        for i in 0..d {
            for j in 0..m {
                let pinned_sink = if pinned { sink[i] * cols[(j, n)] } else { 0.0 };
                w[(j, k + i)] = path[(i, j)] - pinned_sink;
            }
        }
        let sol = solve_least_squares_combined(w, k, &mut self.ls);
        // Constrained rows of X (k × d): the inner points.
        let inner: Vec<usize> = if pinned {
            (0..k).collect()
        } else {
            (1..k - 1).collect()
        };
        let x_free = sol.x;
        let row = |x: &DMatrix<Real>, r: usize| -> Vec<Real> { x.row(r).iter().copied().collect() };
        let free_ok = inner
            .iter()
            .all(|&r| self.path.nearest(&row(&x_free, r)).1.sqrt() <= self.rho);
        let (g, y) = least_squares_triangle(w, k, &self.ls);
        let balls = Balls::new(&g, &y, &inner, 0.5 * sol.residual_sq);
        let mut round_one = Vec::new();
        let x = if free_ok {
            x_free
        } else {
            // Round one: each VAP anchored at the sample where its basis function peaks;
            // the unconstrained rows (the paper's ends) keep their free values as anchors.
            let mut anchors = x_free.clone();
            for &r in &inner {
                let j = cols.column(first + r).iamax();
                for i in 0..d {
                    anchors[(r, i)] = path[(i, j)];
                }
            }
            let radius = self.rho * (1.0 - 1e-9);
            // Round one starts from `warm` (the multipliers of round one at a nearby δ), the
            // later ones from the round before (their anchors moved a little).
            let mut lambda = warm
                .filter(|l| l.len() == k)
                .map_or_else(|| vec![0.0; k], <[Real]>::to_vec);
            // Round one beats anything: the anchors themselves are feasible.
            let mut best = balls
                .solve(&anchors, radius, &mut lambda, Real::INFINITY, opts)
                .unwrap_or_else(|| anchors.clone());
            round_one.clone_from(&lambda);
            let mut best_obj = balls.objective(&best);
            for _ in 0..opts.reanchor {
                let mut moved = false;
                for &r in &inner {
                    let (q, _) = self.path.nearest(&row(&best, r));
                    for i in 0..d {
                        moved |= anchors[(r, i)].to_bits() != q[i].to_bits();
                        anchors[(r, i)] = q[i];
                    }
                }
                if !moved {
                    break;
                }
                let mut next_lambda = lambda.clone();
                // A round whose dual bound reaches the best error cannot improve on it.
                let Some(next) = balls.solve(&anchors, radius, &mut next_lambda, best_obj, opts)
                else {
                    break;
                };
                let obj = balls.objective(&next);
                if obj < best_obj {
                    (best, best_obj, lambda) = (next, obj, next_lambda);
                } else {
                    break;
                }
            }
            best
        };
        // ‖F − P·A‖² = ‖E_free‖² + ‖G·X − Y‖² (the triangle's identity).
        let l2 = (sol.residual_sq + 2.0 * balls.objective(&x))
            .max(0.0)
            .sqrt();
        for c in 0..k {
            for i in 0..d {
                points[(i, first + c)] = x[(c, i)];
            }
        }
        if !pinned {
            // Paper: fit with free ends, then the ends are the end samples.
            for i in 0..d {
                points[(i, 0)] = 0.0;
                points[(i, n)] = sink[i];
            }
        }
        Ok(Solved {
            points: unshift(points, f),
            l2,
            lambda: round_one,
        })
    }

    /// The encoding of points fitted by the last [`Problem::solve`] on (basis, f): its error
    /// measured on those samples with the basis columns that solve left.
    fn finish(
        &self,
        basis: &Basis,
        endpoints: Endpoints,
        points: DMatrix<Real>,
        f: &DMatrix<Real>,
    ) -> Result<Encoding> {
        let recon = &self.cols * points.transpose(); // m × d
        let (d, m) = f.shape();
        let (mut sum, mut max): (Real, Real) = (0.0, 0.0);
        for j in 0..m {
            let sq: Real = (0..d).map(|i| (f[(i, j)] - recon[(j, i)]).powi(2)).sum();
            sum += sq;
            max = max.max(sq);
        }
        if !sum.is_finite() {
            return Err(CoreError::Numerical(
                "positions are too large to encode (differences overflow f64)",
            ));
        }
        let error = ErrorMeasures {
            l2: sum.sqrt(),
            rmse: (sum / m.max(1) as Real).sqrt(),
            max: max.sqrt(),
        };
        Encoding::from_points(basis.clone(), endpoints, points, error)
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

/// One round's convex problem (module docs): min ½‖G·X − Y‖²_F over X (k × d) with row r of
/// X within ρ of row r of the anchors C for every constrained row r, solved on its dual.
///
/// With Δ = X − C and Y′ = Y − G·C, the Lagrangian's minimiser at multipliers λ ≥ 0 is
/// Δ(λ) = (GᵀG + Λ)⁻¹GᵀY′, taken from the QR of [G; Λ^½] (Givens rotations of G's triangle,
/// never GᵀG), and φ(λ) = ½‖G·Δ − Y′‖² + ½Σ λ_r(‖Δ_r‖² − ρ²) is a lower bound on the
/// optimum. The iteration stops when the rows of Δ pulled into their balls (a feasible point)
/// are within the tolerance of φ.
struct Balls {
    k: usize,
    d: usize,
    /// G, row-major (k × k, upper triangular; zero rows from its rank down).
    g: Vec<Real>,
    /// Y, row-major (k × d).
    y: Vec<Real>,
    /// The constrained rows, ascending.
    rows: Vec<usize>,
    /// λ's least value per row: 0, or where G's diagonal is zero (a dependent column, or the
    /// row of the next pivot in R's staircase) 1e-8 × G's largest squared entry, which keeps
    /// GᵀG + Λ definite and the Newton system along G's null space within what f64 resolves
    /// (a smaller floor left rounding to stop Newton's method short). On an unconstrained row
    /// (the paper's ends) it is a regularisation toward the anchor there, the free value, and
    /// its λ stays at the floor.
    floor: Vec<Real>,
    /// ½‖E_free‖²: the error every X has beside ½‖G·X − Y‖², the tolerance's scale.
    base: Real,
    /// The mean of G's squared nonzero diagonal entries: a multiplier's natural scale.
    typical: Real,
}

/// The dual at one λ: the inner minimiser and what the Newton step needs of it.
struct DualPoint {
    lambda: Vec<Real>,
    /// T (k × k, row-major upper triangular) with TᵀT = GᵀG + Λ.
    t: Vec<Real>,
    /// Δ(λ) (k × d, row-major).
    delta: Vec<Real>,
    /// ‖Δ_r‖ per row.
    norm: Vec<Real>,
    /// φ(λ).
    phi: Real,
    /// Δ with every constrained row pulled into its ball, and ½‖G·Δ − Y′‖² there.
    feasible: Vec<Real>,
    objective: Real,
}

impl Balls {
    fn new(g: &DMatrix<Real>, y: &DMatrix<Real>, rows: &[usize], base: Real) -> Self {
        let (k, d) = (g.ncols(), y.ncols());
        let g_rows: Vec<Real> = (0..k)
            .flat_map(|i| g.row(i).iter().copied().collect::<Vec<_>>())
            .collect();
        let y_rows: Vec<Real> = (0..k)
            .flat_map(|i| y.row(i).iter().copied().collect::<Vec<_>>())
            .collect();
        let big = g_rows.iter().fold(0.0, |a: Real, v| a.max(v.abs()));
        let tiny = 1e-8 * big * big;
        // A zero diagonal (every dependent column has one, and so may the row of the pivot
        // after it in R's staircase) gets the floor, constrained row or not: then every
        // triangle of [G; Λ^½] has a nonzero diagonal.
        let floor = (0..k)
            .map(|r| {
                if g_rows[r * k + r] != 0.0 {
                    0.0
                } else if tiny > 0.0 {
                    tiny
                } else {
                    1.0
                }
            })
            .collect();
        let diag: Vec<Real> = (0..k)
            .map(|r| g_rows[r * k + r].powi(2))
            .filter(|&v| v > 0.0)
            .collect();
        let typical = diag.iter().sum::<Real>() / diag.len().max(1) as Real;
        Self {
            k,
            d,
            g: g_rows,
            y: y_rows,
            rows: rows.to_vec(),
            floor,
            base,
            typical,
        }
    }

    /// ½‖G·X − Y‖²_F.
    fn objective(&self, x: &DMatrix<Real>) -> Real {
        let (k, d) = (self.k, self.d);
        let mut sum = 0.0;
        for c in 0..k {
            for i in 0..d {
                let gx: Real = (c..k).map(|j| self.g[c * k + j] * x[(j, i)]).sum();
                sum += (gx - self.y[c * d + i]).powi(2);
            }
        }
        0.5 * sum
    }

    /// ½‖G·Δ − Y′‖²_F for Δ row-major.
    fn shifted_objective(&self, delta: &[Real], yc: &[Real]) -> Real {
        let (k, d) = (self.k, self.d);
        let mut sum = 0.0;
        for c in 0..k {
            let g = &self.g[c * k..(c + 1) * k];
            for i in 0..d {
                let gx: Real = (c..k).map(|j| g[j] * delta[j * d + i]).sum();
                sum += (gx - yc[c * d + i]).powi(2);
            }
        }
        0.5 * sum
    }

    /// The dual at λ (see [`Balls`]).
    fn point(&self, yc: &[Real], radius: Real, lambda: Vec<Real>) -> DualPoint {
        let (k, d) = (self.k, self.d);
        let mut t = self.g.clone();
        let mut z = yc.to_vec();
        let mut extra = vec![0.0; k];
        let mut extra_z = vec![0.0; d];
        // Each row √λ_r·e_rᵀ of [G; Λ^½] rotated into the triangle, columns r … k−1; what is
        // left of its right-hand side is its part of the residual.
        let mut residual = 0.0;
        for r in 0..k {
            if lambda[r] <= 0.0 {
                continue;
            }
            extra.fill(0.0);
            extra[r] = lambda[r].sqrt();
            extra_z.fill(0.0);
            for c in r..k {
                let b = extra[c];
                if b == 0.0 {
                    continue;
                }
                let a = t[c * k + c];
                let mut h = (a * a + b * b).sqrt();
                if !(h.is_finite() && h > 0.0) {
                    h = a.hypot(b);
                }
                let (cs, sn) = (a / h, b / h);
                for (tv, ev) in t[c * k + c..(c + 1) * k].iter_mut().zip(&mut extra[c..k]) {
                    let (tt, ee) = (*tv, *ev);
                    *tv = cs * tt + sn * ee;
                    *ev = cs * ee - sn * tt;
                }
                for (zv, ev) in z[c * d..(c + 1) * d].iter_mut().zip(&mut extra_z) {
                    let (zz, ee) = (*zv, *ev);
                    *zv = cs * zz + sn * ee;
                    *ev = cs * ee - sn * zz;
                }
            }
            residual += extra_z.iter().map(|v| v * v).sum::<Real>();
        }
        // Δ = T⁻¹z; a zero diagonal (a dependent, unconstrained column) gives a zero row.
        let mut delta = vec![0.0; k * d];
        for c in (0..k).rev() {
            let diag = t[c * k + c];
            for i in 0..d {
                let mut acc = z[c * d + i];
                for j in c + 1..k {
                    acc -= t[c * k + j] * delta[j * d + i];
                }
                delta[c * d + i] = if diag == 0.0 { 0.0 } else { acc / diag };
            }
        }
        for c in 0..k {
            if t[c * k + c] == 0.0 {
                residual += z[c * d..(c + 1) * d].iter().map(|v| v * v).sum::<Real>();
            }
        }
        // φ = ½‖[G; Λ^½]·Δ − [Y′; 0]‖² − ½ρ²Σλ_r over the constrained rows.
        let mut norm = vec![0.0; k];
        let mut feasible = delta.clone();
        let mut weight = 0.0;
        for &r in &self.rows {
            let row = &mut feasible[r * d..(r + 1) * d];
            let nr = row.iter().map(|v| v * v).sum::<Real>().sqrt();
            norm[r] = nr;
            weight += lambda[r];
            if nr > radius {
                let s = if nr.is_finite() { radius / nr } else { 0.0 };
                row.iter_mut().for_each(|v| *v *= s);
            }
        }
        let phi = 0.5 * (residual - weight * radius * radius);
        let objective = self.shifted_objective(&feasible, yc);
        DualPoint {
            lambda,
            t,
            delta,
            norm,
            phi,
            feasible,
            objective,
        }
    }

    /// The constrained minimiser, started at the multipliers `lambda` (left at the last ones
    /// reached). At most `opts.max_iters` Newton steps, to a duality gap of `opts.tol` ×
    /// (½‖E_free‖² + the objective); the point returned is always inside the balls.
    fn solve(
        &self,
        anchors: &DMatrix<Real>,
        radius: Real,
        lambda: &mut Vec<Real>,
        beat: Real,
        opts: &NearOptions,
    ) -> Option<DMatrix<Real>> {
        let (k, d) = (self.k, self.d);
        let c: Vec<Real> = (0..k * d).map(|e| anchors[(e / d, e % d)]).collect();
        let mut yc = self.y.clone();
        for row in 0..k {
            for i in 0..d {
                yc[row * d + i] -= (row..k)
                    .map(|j| self.g[row * k + j] * c[j * d + i])
                    .sum::<Real>();
            }
        }
        let to_x = |delta: &[Real]| DMatrix::from_fn(k, d, |r, i| c[r * d + i] + delta[r * d + i]);
        if radius <= 0.0 {
            return Some(self.pinned_to_anchors(anchors, &yc));
        }
        let start: Vec<Real> = (0..k)
            .map(|r| {
                let l = lambda.get(r).copied().unwrap_or(0.0);
                let constrained = self.rows.binary_search(&r).is_ok();
                if constrained && l.is_finite() && l > self.floor[r] {
                    l
                } else if constrained && self.floor[r] > 0.0 {
                    // A dependent column's row at its floor would sit on its anchor, where λ
                    // has no first-order effect (∂Δ/∂λ_r = −M·e_r·Δ_r = 0) and Newton's step
                    // cannot move it: it starts at the scale of G's diagonal instead.
                    self.typical.max(self.floor[r])
                } else {
                    self.floor[r]
                }
            })
            .collect();
        let mut cur = self.point(&yc, radius, start);
        // The best feasible point seen (the anchors themselves to begin with); every step
        // raises φ, so the gap between the two bounds how far that point is from the optimum.
        let mut best = (
            vec![0.0; k * d],
            self.shifted_objective(&vec![0.0; k * d], &yc),
        );
        for _ in 0..opts.max_iters {
            if cur.objective.is_finite() && cur.objective < best.1 {
                best = (cur.feasible.clone(), cur.objective);
            }
            if cur.phi >= beat {
                return None;
            }
            let gap = best.1 - cur.phi;
            if gap.is_nan() || gap <= opts.tol * (self.base + best.1) || !cur.phi.is_finite() {
                break;
            }
            let Some(next) = self.step(&cur, &yc, radius) else {
                break;
            };
            cur = next;
        }
        if cur.objective.is_finite() && cur.objective < best.1 {
            best = (cur.feasible.clone(), cur.objective);
        }
        *lambda = cur.lambda;
        Some(to_x(&best.0))
    }

    /// ρ = 0: every constrained row is its anchor; the others (the paper's ends) their least
    /// squares given those, through an SVD of their columns of G.
    fn pinned_to_anchors(&self, anchors: &DMatrix<Real>, yc: &[Real]) -> DMatrix<Real> {
        let (k, d) = (self.k, self.d);
        let free: Vec<usize> = (0..k)
            .filter(|r| self.rows.binary_search(r).is_err())
            .collect();
        let mut x = anchors.clone();
        if free.is_empty() {
            return x;
        }
        let a = DMatrix::from_fn(k, free.len(), |row, j| self.g[row * k + free[j]]);
        let b = DMatrix::from_fn(k, d, |row, i| yc[row * d + i]);
        if let Ok(sol) = a.svd(true, true).solve(&b, 1e-13) {
            for (j, &r) in free.iter().enumerate() {
                for i in 0..d {
                    x[(r, i)] += sol[(j, i)];
                }
            }
        }
        x
    }

    /// The Newton system at `cur` on the rows it moves: those with λ_r above its floor or Δ_r
    /// outside its ball. With M = (GᵀG + Λ)⁻¹ (from T), ∂Δ_r/∂λ_s = −M_rs·Δ_s, so the
    /// Hessian of φ there is −H with H = M ∘ ΔΔᵀ, and its gradient g_r = ½(‖Δ_r‖² − ρ²).
    fn system(&self, cur: &DualPoint, radius: Real) -> Option<NewtonSystem> {
        let (k, d) = (self.k, self.d);
        let moved: Vec<usize> = self
            .rows
            .iter()
            .copied()
            .filter(|&r| {
                cur.norm[r] > 0.0 && (cur.lambda[r] > self.floor[r] || cur.norm[r] > radius)
            })
            .collect();
        let a = moved.len();
        if a == 0 {
            return None;
        }
        // Column s of W = T⁻ᵀ·e_s (zero above s), so M_rs = w_r·w_s.
        let mut w = vec![0.0; a * k];
        for (col, &s) in moved.iter().enumerate() {
            let wc = &mut w[col * k..(col + 1) * k];
            wc[s] = 1.0;
            for i in s..k {
                let diag = cur.t[i * k + i];
                let v = if diag == 0.0 { 0.0 } else { wc[i] / diag };
                wc[i] = v;
                if v != 0.0 {
                    for (wj, tij) in wc[i + 1..]
                        .iter_mut()
                        .zip(&cur.t[i * k + i + 1..(i + 1) * k])
                    {
                        *wj -= tij * v;
                    }
                }
            }
        }
        let mut h = vec![0.0; a * a];
        for p in 0..a {
            for q in 0..=p {
                let from = moved[p].max(moved[q]);
                let m_pq: Real = w[p * k + from..(p + 1) * k]
                    .iter()
                    .zip(&w[q * k + from..(q + 1) * k])
                    .map(|(x, y)| x * y)
                    .sum();
                let (rp, rq) = (moved[p], moved[q]);
                let dd: Real = (0..d)
                    .map(|i| cur.delta[rp * d + i] * cur.delta[rq * d + i])
                    .sum();
                h[p * a + q] = m_pq * dd;
                h[q * a + p] = m_pq * dd;
            }
        }
        let grad = moved
            .iter()
            .map(|&r| 0.5 * (cur.norm[r] * cur.norm[r] - radius * radius))
            .collect();
        let secular = moved
            .iter()
            .map(|&r| cur.norm[r] * cur.norm[r] * (cur.norm[r] - radius) / radius)
            .collect();
        Some(NewtonSystem {
            moved,
            h,
            grad,
            secular,
        })
    }

    /// Newton's step on the secular equations 1/ρ − 1/‖Δ_r‖ = 0 of the moved rows (as in
    /// trust-region methods: nearly linear in λ where ‖Δ_r‖ ≫ ρ), H·s = ‖Δ_r‖²(‖Δ_r‖ − ρ)/ρ,
    /// projected: a row the step would take below its floor is fixed there and the system
    /// re-solved for the others (the fixed rows' steps on the right).
    fn secular_direction(
        &self,
        cur: &DualPoint,
        sys: &NewtonSystem,
        q: &[Real],
    ) -> Option<Vec<Real>> {
        let (moved, h) = (&sys.moved, &sys.h);
        let a = moved.len();
        let floor_step = |j: usize| self.floor[moved[j]] - cur.lambda[moved[j]];
        let mut fixed = vec![false; a];
        let mut dir = vec![0.0; a];
        loop {
            let free: Vec<usize> = (0..a).filter(|&j| !fixed[j]).collect();
            if free.is_empty() {
                return Some(dir);
            }
            let f = free.len();
            let mut sub = vec![0.0; f * f];
            let mut rhs = vec![0.0; f];
            for (p, &jp) in free.iter().enumerate() {
                for (r, &jq) in free.iter().enumerate() {
                    sub[p * f + r] = h[jp * a + jq];
                }
                rhs[p] = q[jp]
                    - (0..a)
                        .filter(|&j| fixed[j])
                        .map(|j| h[jp * a + j] * dir[j])
                        .sum::<Real>();
            }
            let s = cholesky(&mut sub, f)?.solve(&rhs);
            let mut newly = false;
            for (p, &j) in free.iter().enumerate() {
                dir[j] = s[p];
                if s[p] < floor_step(j) {
                    fixed[j] = true;
                    dir[j] = floor_step(j);
                    newly = true;
                }
            }
            if !newly {
                return Some(dir);
            }
        }
    }

    /// The dual at λ + α·dir on the moved rows (clamped to the floors), and gᵀ of the move.
    fn trial(
        &self,
        cur: &DualPoint,
        sys: &NewtonSystem,
        dir: &[Real],
        alpha: Real,
        yc: &[Real],
        radius: Real,
    ) -> (DualPoint, Real) {
        let mut lambda = cur.lambda.clone();
        let mut rise = 0.0;
        for (j, &r) in sys.moved.iter().enumerate() {
            let l = (cur.lambda[r] + alpha * dir[j]).max(self.floor[r]);
            rise += sys.grad[j] * (l - cur.lambda[r]);
            lambda[r] = l;
        }
        (self.point(yc, radius, lambda), rise)
    }

    /// A step that raises φ, or None when none does: the projected secular step or half of
    /// it if either raises φ, else Newton's step on φ (H·s = g, an ascent direction) halved
    /// until φ rises by at least 1e-4 of its first-order estimate (Armijo).
    fn step(&self, cur: &DualPoint, yc: &[Real], radius: Real) -> Option<DualPoint> {
        let sys = self.system(cur, radius)?;
        if let Some(dir) = self.secular_direction(cur, &sys, &sys.secular) {
            for alpha in [1.0, 0.5] {
                let (next, _) = self.trial(cur, &sys, &dir, alpha, yc, radius);
                if next.phi > cur.phi {
                    return Some(next);
                }
            }
        }
        let a = sys.moved.len();
        let mut h = sys.h.clone();
        let newton = cholesky(&mut h, a).map(|c| c.solve(&sys.grad));
        // Where rounding spoils Newton's direction (H near singular, as along the null
        // space of a rank-deficient G), the gradient scaled by H's diagonal still rises.
        let scaled: Vec<Real> = (0..a).map(|j| sys.grad[j] / sys.h[j * a + j]).collect();
        for dir in newton.iter().chain(std::iter::once(&scaled)) {
            let mut alpha = 1.0;
            for _ in 0..30 {
                let (next, rise) = self.trial(cur, &sys, dir, alpha, yc, radius);
                if next.phi >= cur.phi + 1e-4 * rise && next.phi > cur.phi {
                    return Some(next);
                }
                alpha *= 0.5;
            }
        }
        None
    }
}

/// The Newton system of the dual at one point (see [`Balls::system`]).
struct NewtonSystem {
    /// The rows moved, ascending.
    moved: Vec<usize>,
    /// H = M ∘ ΔΔᵀ on them (row-major, symmetric positive definite when every Δ_r ≠ 0).
    h: Vec<Real>,
    /// g_r = ½(‖Δ_r‖² − ρ²) on them.
    grad: Vec<Real>,
    /// ‖Δ_r‖²(‖Δ_r‖ − ρ)/ρ on them (see [`Balls::secular_direction`]).
    secular: Vec<Real>,
}

/// The Cholesky factor L (lower, row-major a × a) of a symmetric positive definite matrix.
struct Cholesky {
    l: Vec<Real>,
    a: usize,
}

impl Cholesky {
    /// x with L·Lᵀ·x = b.
    fn solve(&self, b: &[Real]) -> Vec<Real> {
        let (l, a) = (&self.l, self.a);
        let mut x = b.to_vec();
        for i in 0..a {
            let s: Real = (0..i).map(|j| l[i * a + j] * x[j]).sum();
            x[i] = (x[i] - s) / l[i * a + i];
        }
        for i in (0..a).rev() {
            let s: Real = (i + 1..a).map(|j| l[j * a + i] * x[j]).sum();
            x[i] = (x[i] - s) / l[i * a + i];
        }
        x
    }
}

/// The Cholesky factor of the Newton system H (a × a, row-major, overwritten); where
/// rounding leaves H not numerically definite, of H + τ·diag(H) with the least
/// τ ∈ {1e-12, 1e-10, …, 1e-2} that works (a damped Newton step); None when none does.
fn cholesky(h: &mut [Real], a: usize) -> Option<Cholesky> {
    let diag: Vec<Real> = (0..a).map(|i| h[i * a + i]).collect();
    if diag.iter().any(|v| !(v.is_finite() && *v > 0.0)) {
        return None;
    }
    let original = h.to_vec();
    for tau in [0.0, 1e-12, 1e-10, 1e-8, 1e-6, 1e-4, 1e-2] {
        h.copy_from_slice(&original);
        for i in 0..a {
            h[i * a + i] += tau * diag[i];
        }
        if factor_in_place(h, a) {
            return Some(Cholesky { l: h.to_vec(), a });
        }
    }
    None
}

/// In-place Cholesky (lower triangle, row-major); false at a pivot that is not positive.
fn factor_in_place(h: &mut [Real], a: usize) -> bool {
    for j in 0..a {
        let s: Real = (0..j).map(|p| h[j * a + p] * h[j * a + p]).sum();
        let pivot = h[j * a + j] - s;
        if !(pivot > 0.0 && pivot.is_finite()) {
            return false;
        }
        let ljj = pivot.sqrt();
        h[j * a + j] = ljj;
        for i in j + 1..a {
            let s: Real = (0..j).map(|p| h[i * a + p] * h[j * a + p]).sum();
            h[i * a + j] = (h[i * a + j] - s) / ljj;
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// A deterministic stream of numbers in [−1, 1).
    fn stream(seed: u64) -> impl FnMut() -> Real {
        let mut state = seed | 1;
        move || {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (state >> 11) as Real / (1u64 << 52) as Real - 1.0
        }
    }

    /// Vertex 0, then every segment in order, keeping the first least distance.
    fn scan(f: &DMatrix<Real>, p: &[Real]) -> (Vec<Real>, Real) {
        let (d, m) = f.shape();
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
                .map(|i| (f[(i, j)] + u * (f[(i, j + 1)] - f[(i, j)]) - p[i]).powi(2))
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

    /// How far a round's result X is from the optimum, certified: X in the balls, and
    /// ½‖G·X − Y‖² minus the dual value φ(λ̂) at the multipliers its gradient implies
    /// (λ̂_r = max(0, −g_r·(x_r − c_r))/ρ² on the rows on their sphere, 0 elsewhere), over
    /// ½‖E_free‖² + ½‖G·X − Y‖². φ comes from an SVD of [G; Λ̂^½], independent of the solver.
    fn certified_gap(
        g: &DMatrix<Real>,
        y: &DMatrix<Real>,
        x: &DMatrix<Real>,
        anchors: &DMatrix<Real>,
        rows: &[usize],
        radius: Real,
        base: Real,
    ) -> std::result::Result<Real, String> {
        let (k, d) = x.shape();
        let grad = g.transpose() * (g * x - y);
        let mut lambda = vec![0.0; k];
        for &r in rows {
            let dr: Vec<Real> = (0..d).map(|i| x[(r, i)] - anchors[(r, i)]).collect();
            let n = dr.iter().map(|v| v * v).sum::<Real>().sqrt();
            if n > radius * (1.0 + 1e-12) {
                return Err(format!("row {r}: {n} outside the radius {radius}"));
            }
            if n >= radius * (1.0 - 1e-6) && n > 0.0 {
                let gd: Real = (0..d).map(|i| grad[(r, i)] * dr[i]).sum();
                lambda[r] = (-gd).max(0.0) / (n * n);
            }
        }
        let stacked = DMatrix::from_fn(2 * k, k, |i, j| {
            if i < k {
                g[(i, j)]
            } else if i - k == j {
                lambda[j].sqrt()
            } else {
                0.0
            }
        });
        let rhs = DMatrix::from_fn(2 * k, d, |i, c| {
            if i < k {
                y[(i, c)]
            } else {
                lambda[i - k].sqrt() * anchors[(i - k, c)]
            }
        });
        let inner = stacked
            .clone()
            .svd(true, true)
            .solve(&rhs, 1e-14)
            .map_err(str::to_string)?;
        let phi = 0.5 * (&stacked * inner - rhs).norm_squared()
            - 0.5 * radius * radius * lambda.iter().sum::<Real>();
        let objective = 0.5 * (g * x - y).norm_squared();
        Ok((objective - phi) / (base + objective).max(Real::MIN_POSITIVE))
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(200))]

        #[test]
        fn the_nearest_point_is_the_scan_of_every_segment(
            m in 1usize..150, d in 1usize..4, seed in any::<u64>(), repeat in 0usize..4,
        ) {
            let mut next = stream(seed);
            // A random walk; every `repeat`-th vertex repeated (zero-length segments).
            let mut f = DMatrix::zeros(d, m);
            for j in 1..m {
                let same = repeat > 0 && j % (repeat + 1) == 0;
                for i in 0..d {
                    f[(i, j)] = f[(i, j - 1)] + if same { 0.0 } else { next() };
                }
            }
            let path = Polyline::new(f.clone());
            for _ in 0..20 {
                let p: Vec<Real> = (0..d).map(|_| 4.0 * next()).collect();
                let (q, dd) = path.nearest(&p);
                let (q0, dd0) = scan(&f, &p);
                prop_assert_eq!(dd.to_bits(), dd0.to_bits(), "m {} d {} p {:?}", m, d, p);
                prop_assert_eq!(q, q0);
            }
        }

        #[test]
        fn a_round_meets_the_optimality_conditions(
            k in 2usize..14, d in 1usize..4, seed in any::<u64>(), dependent in any::<bool>(),
            free_ends in any::<bool>(), radius in 0.01f64..2.0,
        ) {
            let mut next = stream(seed);
            // The triangle of a random design (a duplicated column: rank deficient).
            let m = 3 * k + 5;
            let mut w = DMatrix::from_fn(m, k + d, |_, _| next());
            if dependent {
                let c = w.column(0).into_owned();
                w.column_mut(k / 2).copy_from(&c);
            }
            let mut ws = LsWorkspace::default();
            let sol = solve_least_squares_combined(&mut w, k, &mut ws);
            let (g, y) = least_squares_triangle(&w, k, &ws);
            let rows: Vec<usize> = if free_ends && k > 2 { (1..k - 1).collect() } else { (0..k).collect() };
            let balls = Balls::new(&g, &y, &rows, 0.5 * sol.residual_sq);
            let mut anchors = sol.x.clone();
            for &r in &rows {
                for i in 0..d {
                    anchors[(r, i)] = 0.3 * next();
                }
            }
            let opts = NearOptions { tol: 1e-14, max_iters: 200, ..NearOptions::default() };
            let mut lambda = vec![0.0; k];
            let x = balls.solve(&anchors, radius, &mut lambda, Real::INFINITY, &opts).unwrap();
            prop_assert!(x.iter().all(|v| v.is_finite()));
            // Exactly dependent columns leave a null space along which only the floors' tiny
            // multipliers act, and there rounding stops Newton's method earlier.
            let tol = if dependent { 1e-4 } else { 1e-7 };
            match certified_gap(&g, &y, &x, &anchors, &rows, radius, 0.5 * sol.residual_sq) {
                Ok(gap) => prop_assert!(
                    gap <= tol,
                    "gap {} (k {}, d {}, dependent {}, ends free {})", gap, k, d, dependent, free_ends
                ),
                Err(why) => prop_assert!(false, "{}", why),
            }
            // Never worse than the anchors themselves (feasible).
            prop_assert!(balls.objective(&x) <= balls.objective(&anchors) * (1.0 + 1e-12));
        }
    }

    #[test]
    fn a_zero_radius_puts_every_constrained_row_on_its_anchor() {
        let mut next = stream(7);
        let (k, d) = (6, 2);
        let mut w = DMatrix::from_fn(20, k + d, |_, _| next());
        let mut ws = LsWorkspace::default();
        solve_least_squares_combined(&mut w, k, &mut ws);
        let (g, y) = least_squares_triangle(&w, k, &ws);
        let rows: Vec<usize> = (1..k - 1).collect();
        let balls = Balls::new(&g, &y, &rows, 0.0);
        let anchors = DMatrix::from_fn(k, d, |r, i| (r + i) as Real);
        let mut lambda = vec![0.0; k];
        let opts = NearOptions::default();
        let x = balls
            .solve(&anchors, 0.0, &mut lambda, Real::INFINITY, &opts)
            .unwrap();
        for &r in &rows {
            for i in 0..d {
                assert_eq!(x[(r, i)].to_bits(), anchors[(r, i)].to_bits());
            }
        }
        // The free rows are the least squares given the others: zero gradient there.
        let grad = g.transpose() * (&g * &x - &y);
        for r in [0, k - 1] {
            for i in 0..d {
                assert!(grad[(r, i)].abs() < 1e-10, "row {r}: {}", grad[(r, i)]);
            }
        }
    }
}
