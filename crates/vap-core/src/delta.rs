//! Automatic δ (docs/method.md §3, eq. 7): δ* = argmin_δ ‖F − P(δ)·A(δ)‖_F.
//!
//! The error curve in log δ is not convex, so a coarse log-grid over [1e-2, 1e5] finds the
//! basins, and the cells around the best ones are refined; the two best basins are refined,
//! since the curve can have two of similar depth. Every evaluation is one QR of the same-size
//! design matrix, reusing one [`Encoder`]'s storage.
//!
//! # Slopes (pinned endpoints, the default)
//!
//! With pinned endpoints every evaluation also gives the exact slope d‖E‖/d log₁₀δ for
//! O(m·n·d) more work ([`Encoder::l2_error_and_slope`], the envelope theorem). Values and
//! slopes at both ends of a cell fix a cubic (Hermite), so the grid shows where each basin's
//! minimum is and how deep it is, including a minimum–maximum pair hidden between two slopes
//! of one sign. A basin is refined by cubic steps inside its bracket (slopes − and +), which
//! converge superlinearly, or by Newton steps on the slope when it has no bracket yet
//! (`descend`). The polish on all samples starts at the subsample's minimum with the
//! subsample's curvature, so its first step usually lands within the tolerance: 2.4
//! full-data evaluations per LASA demo instead of Brent's 5.95.
//!
//! # Cost
//!
//! The grid only has to rank basins, so by default it runs on a subsample of the data (every
//! s-th sample, both ends kept, at least [`DeltaSearch::coarse_samples`] and
//! [`DeltaSearch::coarse_per_function`]·(n+1) in all): the error curve of a smooth
//! demonstration sampled at 1000 points barely changes shape when sampled at 250, and each
//! evaluation costs a quarter. The cells next to the best basins are then bisected
//! ([`DeltaSearch::densify_cells`]), the basins ranked again, and refined on the subsample (to
//! [`DeltaSearch::coarse_tol_log10`], 2e-3). Only the polish runs on all samples, within a
//! cell's width of the basin, at most [`DeltaSearch::polish_evals`] further evaluations. The
//! polish is what the result reports.
//!
//! The default — 18 grid points (0.41 decade), one bisected cell on each side of a basin,
//! the best basin and any other within 1.1× of it refined — is tested to be no worse than a
//! 41-point full-data grid with Brent's refinement
//! (`tests::default_search_matches_fine_grid_reference`). On the 210 LASA demonstrations at
//! n = 10, 20, 30 (630 cases) it matched that reference (1e-6 relative) in all 630, with 2.38
//! full-data and 23.2 subsample evaluations on average, and in all 1050 at n = 5, 8, 15, 25,
//! 40 (2.41 and 23.2) — `vap-bench accuracy` in `tests/lasa`, `VAP_BENCH_ORDERS` for the
//! orders, `VAP_BENCH_TRIAL=grid=…` for the grid. The margin below it: 16 and 15 points also
//! miss none of the 1680 LASA cases (21.4 and 20.5 subsample evaluations), but 15 fails the
//! synthetic polynomial test here (its minimum sits on the grid's lower end), and 12 misses 4
//! LASA cases at n = 40 (up to 3 % worse). 22 points (⅓ decade) need 26.9. Rejected for
//! missing the reference: no bisections, 7 misses at n = 25 and 40 (two basins in one cell of
//! the first grid); subsamples of 4·(n+1) or 6·(n+1), 9 and 3 misses at n = 40 (too few
//! samples to rank basins at high order); 200 samples at n = 30 fails the noisy synthetic test
//! (the noise makes a basin at δ ≈ 6 that the full data does not have).
//!
//! # Batches on one time grid
//!
//! The grid's points and its cells' midpoints are the same δ for every demonstration, and
//! on the subsample of one time grid so is the design. [`SharedGrid`] factors those designs
//! once for a batch (Householder QR; module `shared`), and a demonstration's evaluation there
//! is then a projection onto the factored columns, with no basis evaluation (no `exp`) and no
//! factorisation, so it is cheaper than a fit (measured by `vap-bench encode --shared 0|1|2`
//! and the `probe` example's `shared` case; figures in docs/performance.md, "Shared grid").
//! [`AutoDelta::encode_all`] builds one on the first demonstration's times and probes the grid
//! points for the whole batch one design at a time; [`AutoDelta::shared`] hands one to each
//! search (the CLI does that from six demonstrations on). The refinement and the polish still fit each
//! demonstration. On LASA's 210 demonstrations at n = 20 a shared grid takes the same
//! evaluations as searching each demonstration alone, with results equal to rounding (Σ l2 to
//! 1e-15, Σ log₁₀δ* to 3e-10).
//!
//! # Brent (the paper's endpoints)
//!
//! Without slopes each cell is refined by Brent's method (parabolic steps with golden-section
//! safeguards) on the subsample, and polished by Brent on all samples, started at the
//! subsample's minimum, inside ±[`DeltaSearch::polish_bracket`] decades (widened to the whole
//! cell if it stops against the bracket's edge). On LASA, pinned (`slopes: false`), it needs
//! 5.95 full-data and 32.6 subsample evaluations per case with two bisected cells per side,
//! no misses; one bisected cell per side also has none (5.74 and 30.3). Rejected for more
//! evaluations or misses: Brent on all samples after the grid (10.5 full evaluations, 4
//! misses — narrow basins between grid points); 2 or 3 polish evaluations or a ±0.01–0.02
//! bracket, 1–101 misses (the subsample's minimum lies up to 0.02 decades from the full-data
//! one, and 1e-6 needs it within about 0.002).

use nalgebra::DMatrix;

use crate::basis::Basis;
use crate::encode::{Encoder, Encoding, Endpoints};
use crate::{CoreError, Demonstration, Real, Result};

mod settings;
mod shared;
pub use settings::DeltaSearch;
use settings::log_grid;
pub(crate) use settings::subsample_indices;
pub use shared::{SAME_TIME, SharedGrid};

/// What the search found.
#[derive(Debug, Clone, PartialEq)]
pub struct DeltaResult {
    /// δ*.
    pub delta: Real,
    /// ‖F − P(δ*)·A(δ*)‖_F.
    pub l2: Real,
    /// Every (δ, l2) evaluated on all samples, in evaluation order (the grid first when it ran
    /// on all samples).
    pub evaluated: Vec<(Real, Real)>,
    /// Every (δ, l2) evaluated on the subsample, the grid first, when the search used one (l2 of
    /// the subsample, not comparable with `l2`); empty otherwise.
    pub coarse: Vec<(Real, Real)>,
}

/// The automatic δ, one builder for every use: the order, then where wanted the endpoints
/// (default pinned), the search's settings (default [`DeltaSearch::default`]) and a grid shared
/// by a batch ([`SharedGrid`]; used with pinned endpoints where it
/// [serves](SharedGrid::serves) the demonstration's times, ignored otherwise); then
/// [`search`](Self::search) (δ* of given data, with an encoder's storage),
/// [`encode`](Self::encode) (a demonstration at its δ*) or [`encode_all`](Self::encode_all)
/// (a batch, with a grid shared inside). A shared grid changes the results only by rounding.
///
/// ```
/// # use vap_core::{delta::AutoDelta, encode::{Encoder, Endpoints}};
/// # use nalgebra::DMatrix;
/// let t: Vec<f64> = (0..200).map(|j| j as f64 / 199.0).collect();
/// let f = DMatrix::from_fn(2, 200, |c, j| if c == 0 { t[j] } else { (t[j] - 0.5).abs() });
/// let found = AutoDelta::new(10).search(&mut Encoder::new(), &t, &f)?;
/// assert!(found.delta >= 1e-2 && found.delta <= 1e5);
/// assert!(found.evaluated.iter().all(|&(_, e)| e >= found.l2));
/// let paper = AutoDelta::new(10).endpoints(Endpoints::Paper).search(&mut Encoder::new(), &t, &f)?;
/// assert!(paper.l2 >= found.l2 * (1.0 - 1e-9)); // pinned endpoints fit at least as well
/// # Ok::<(), vap_core::CoreError>(())
/// ```
#[derive(Debug, Clone, Copy)]
pub struct AutoDelta<'a> {
    order: usize,
    endpoints: Endpoints,
    settings: DeltaSearch,
    shared: Option<&'a SharedGrid>,
}

impl<'a> AutoDelta<'a> {
    /// The search for an N-Bernstein basis of order `order`, pinned endpoints, default
    /// settings, no shared grid.
    pub fn new(order: usize) -> Self {
        Self {
            order,
            endpoints: Endpoints::Pinned,
            settings: DeltaSearch::default(),
            shared: None,
        }
    }

    /// With these endpoints.
    #[must_use]
    pub fn endpoints(self, endpoints: Endpoints) -> Self {
        Self { endpoints, ..self }
    }

    /// With these settings.
    #[must_use]
    pub fn settings(self, settings: DeltaSearch) -> Self {
        Self { settings, ..self }
    }

    /// Taking the coarse grid's evaluations from `shared` where it serves (see the type).
    #[must_use]
    pub fn shared(self, shared: Option<&'a SharedGrid>) -> Self {
        Self { shared, ..self }
    }

    /// δ* of `f` (d × m) at the normalised times `t_norm`, fitted with `encoder`'s storage.
    pub fn search(
        &self,
        encoder: &mut Encoder,
        t_norm: &[Real],
        f: &DMatrix<Real>,
    ) -> Result<DeltaResult> {
        let sharing = self.shared.map(|grid| Sharing { grid, pre: None });
        search_delta_fitted(
            encoder,
            self.order,
            self.endpoints,
            t_norm,
            f,
            &self.settings,
            sharing,
        )
        .map(|(found, _)| found)
    }

    /// `demo` encoded at its δ*, and the search's result.
    pub fn encode(&self, demo: &Demonstration) -> Result<(Encoding, DeltaResult)> {
        let sharing = self.shared.map(|grid| Sharing { grid, pre: None });
        self.encode_with(demo, sharing)
    }

    /// [`encode`](Self::encode) for a batch, in input order. Unless a grid was given, one is
    /// built on the first demonstration's times (pinned endpoints, two or more
    /// demonstrations) and serves every demonstration sampled alike (to [`SAME_TIME`]); its
    /// grid points are probed for all of them one design at a time before the searches run
    /// (each design read once, not once per demonstration). The others are searched alone.
    pub fn encode_all(&self, demos: &[Demonstration]) -> Vec<Result<(Encoding, DeltaResult)>> {
        let built = match (self.shared, demos.first(), self.endpoints) {
            (None, Some(first), Endpoints::Pinned) if demos.len() > 1 => {
                SharedGrid::new(self.order, &first.t_norm(), &self.settings)
            }
            _ => None,
        };
        let Some(grid) = self.shared.or(built.as_ref()) else {
            return demos.iter().map(|d| self.encode(d)).collect();
        };
        let subs: Vec<Option<DMatrix<Real>>> = demos
            .iter()
            .map(|d| {
                (self.endpoints == Endpoints::Pinned
                    && grid.serves(self.order, &d.t_norm(), &self.settings))
                .then(|| grid.shifted_subsample(d.positions()))
            })
            .collect();
        let pre = grid.grid_probes(&subs);
        demos
            .iter()
            .zip(&pre)
            .map(|(d, pre)| {
                let sharing = Sharing {
                    grid,
                    pre: Some(pre),
                };
                self.encode_with(d, Some(sharing))
            })
            .collect()
    }

    fn encode_with(
        &self,
        demo: &Demonstration,
        sharing: Option<Sharing<'_>>,
    ) -> Result<(Encoding, DeltaResult)> {
        let mut encoder = Encoder::new();
        let t = demo.t_norm();
        let (found, points) = search_delta_fitted(
            &mut encoder,
            self.order,
            self.endpoints,
            &t,
            demo.positions(),
            &self.settings,
            sharing,
        )?;
        let basis = Basis::nbernstein(self.order, found.delta)?;
        // The search already fitted δ*: reuse its points rather than fit once more.
        let enc = match points {
            Some(points) => {
                encoder.encode_fitted(&basis, self.endpoints, &t, demo.positions(), points)?
            }
            None => encoder.encode(&basis, self.endpoints, &t, demo.positions())?,
        };
        Ok((enc, found))
    }
}

/// As [`AutoDelta::search`], also handing back the points fitted at δ* (shifted, for
/// [`Encoder::encode_fitted`]) when that fit is among the evaluations.
fn search_delta_fitted(
    encoder: &mut Encoder,
    order: usize,
    endpoints: Endpoints,
    t_norm: &[Real],
    f: &DMatrix<Real>,
    opts: &DeltaSearch,
    shared: Option<Sharing<'_>>,
) -> Result<(DeltaResult, Option<DMatrix<Real>>)> {
    if !(opts.lo.is_finite() && opts.lo > 0.0 && opts.hi.is_finite() && opts.hi > opts.lo) {
        return Err(CoreError::InvalidDelta(opts.lo));
    }
    if opts.slopes && endpoints == Endpoints::Pinned {
        return search_slopes(encoder, order, t_norm, f, opts, shared);
    }
    let (_, _, xs) = log_grid(opts);
    let grid = xs.len();
    let mut evaluated = Vec::with_capacity(grid + opts.refine_minima * opts.max_refine_evals);
    let mut coarse = Vec::new();
    // The points of every full-data evaluation, parallel to `evaluated`.
    let mut fitted: Vec<DMatrix<Real>> = Vec::new();
    let eval = |encoder: &mut Encoder,
                t: &[Real],
                f: &DMatrix<Real>,
                x: Real,
                log: &mut Vec<(Real, Real)>,
                keep: Option<&mut Vec<DMatrix<Real>>>|
     -> Result<Real> {
        let delta = Real::powf(10.0, x);
        let (e, points) =
            encoder.l2_error_with_points(&Basis::nbernstein(order, delta)?, endpoints, t, f)?;
        Ok(record(delta, e, points, log, keep))
    };
    let sub = subsample(order, t_norm, f, opts);
    let mut coarse_encoder = Encoder::new();
    // One evaluation on the grid's data (the subsample, or all samples).
    let mut grid_eval = |x: Real| match &sub {
        Some((ts, fs)) => eval(&mut coarse_encoder, ts, fs, x, &mut coarse, None),
        None => eval(encoder, t_norm, f, x, &mut evaluated, Some(&mut fitted)),
    };
    let mut pts = Vec::with_capacity(grid + 4 * opts.densify_cells);
    for &x in &xs {
        pts.push((x, grid_eval(x)?));
    }
    let mut minima = best_minima(&pts, opts);
    if opts.densify_cells > 0 {
        let mut cells: Vec<usize> = minima
            .iter()
            .flat_map(|&i| {
                i.saturating_sub(opts.densify_cells)..(i + opts.densify_cells).min(grid - 1)
            })
            .collect();
        cells.sort_unstable();
        cells.dedup();
        for c in cells {
            let x = 0.5 * (xs[c] + xs[c + 1]);
            pts.push((x, grid_eval(x)?));
        }
        pts.sort_by(|p, q| p.0.total_cmp(&q.0));
        minima = best_minima(&pts, opts);
    }
    let (xs, ys): (Vec<Real>, Vec<Real>) = pts.into_iter().unzip();
    let grid = xs.len();
    // Below this the fit is exact to rounding: any δ is as good, refining chases noise.
    let exact = 1e-12 * f.norm();
    let mut best = (Real::NAN, Real::INFINITY);
    let keep = |best: &mut (Real, Real), found: (Real, Real)| {
        if found.1 < best.1 || best.0.is_nan() {
            *best = found;
        }
    };
    let cell = |i: usize| (xs[i.saturating_sub(1)], xs[(i + 1).min(grid - 1)]);
    match &sub {
        Some((ts, fs)) => {
            // Converge on the subsample, then polish on all samples in a narrow bracket.
            let mut refined = Vec::with_capacity(minima.len());
            for &i in &minima {
                let (lo, hi) = cell(i);
                let (x, y) = brent(
                    lo,
                    hi,
                    (xs[i], ys[i]),
                    opts.coarse_tol_log10,
                    opts.max_refine_evals,
                    |x| eval(&mut coarse_encoder, ts, fs, x, &mut coarse, None),
                )?;
                refined.push((x, y, lo, hi));
            }
            let first = refined.iter().fold(Real::INFINITY, |a, r| a.min(r.1));
            for &(x0, y0, lo, hi) in &refined {
                if y0 > first * opts.second_within {
                    continue;
                }
                let start = (
                    x0,
                    eval(encoder, t_norm, f, x0, &mut evaluated, Some(&mut fitted))?,
                );
                if start.1 <= exact {
                    keep(&mut best, start);
                    continue;
                }
                let (plo, phi) = (
                    (x0 - opts.polish_bracket).max(lo),
                    (x0 + opts.polish_bracket).min(hi),
                );
                let mut found = brent(plo, phi, start, opts.tol_log10, opts.polish_evals, |x| {
                    eval(encoder, t_norm, f, x, &mut evaluated, Some(&mut fitted))
                })?;
                // Stopped against an inner edge of the bracket: the full-data minimum lies
                // further out (flat, noisy curves), so refine over the whole cell.
                let edge = 3.0 * opts.tol_log10;
                if (found.0 - plo <= edge && plo > lo) || (phi - found.0 <= edge && phi < hi) {
                    found = brent(lo, hi, found, opts.tol_log10, opts.max_refine_evals, |x| {
                        eval(encoder, t_norm, f, x, &mut evaluated, Some(&mut fitted))
                    })?;
                }
                keep(&mut best, found);
            }
        }
        None => {
            for &i in &minima {
                let start = (xs[i], ys[i]);
                if start.1 <= exact {
                    keep(&mut best, start);
                    continue;
                }
                let (lo, hi) = cell(i);
                let found = brent(lo, hi, start, opts.tol_log10, opts.max_refine_evals, |x| {
                    eval(encoder, t_norm, f, x, &mut evaluated, Some(&mut fitted))
                })?;
                keep(&mut best, found);
            }
        }
    }
    Ok(result(best, evaluated, coarse, fitted))
}

/// Logs one evaluation (δ, ‖E‖) and, for a full-data one, keeps its points; returns the error,
/// ∞ if it is not finite (cannot happen on checked data, and must never win).
fn record(
    delta: Real,
    e: Real,
    points: DMatrix<Real>,
    log: &mut Vec<(Real, Real)>,
    keep: Option<&mut Vec<DMatrix<Real>>>,
) -> Real {
    let e = if e.is_finite() { e } else { Real::INFINITY };
    log.push((delta, e));
    if let Some(keep) = keep {
        keep.push(points);
    }
    e
}

/// The result for the best point (x, l2) and the points fitted there, looked up among the
/// full-data evaluations (the same x gives the same δ to the bit).
fn result(
    best: (Real, Real),
    evaluated: Vec<(Real, Real)>,
    coarse: Vec<(Real, Real)>,
    mut fitted: Vec<DMatrix<Real>>,
) -> (DeltaResult, Option<DMatrix<Real>>) {
    let delta = Real::powf(10.0, best.0);
    let points = evaluated
        .iter()
        .position(|&(d, e)| d.to_bits() == delta.to_bits() && e.to_bits() == best.1.to_bits())
        .map(|i| fitted.swap_remove(i));
    (
        DeltaResult {
            delta,
            l2: best.1,
            evaluated,
            coarse,
        },
        points,
    )
}

/// One evaluation of the error curve: x = log₁₀δ, ‖E‖ and its slope d‖E‖/dx.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Probe {
    x: Real,
    f: Real,
    s: Real,
}

/// The minimiser of the cubic matching values and slopes at `a` and `b`; inside (a.x, b.x)
/// when a.s < 0 < b.s (Nocedal & Wright, eq. 3.59).
fn cubic_step(a: Probe, b: Probe) -> Real {
    let d1 = a.s + b.s - 3.0 * (a.f - b.f) / (a.x - b.x);
    let d2 = (d1 * d1 - a.s * b.s).max(0.0).sqrt().copysign(b.x - a.x);
    b.x - (b.x - a.x) * (b.s + d2 - d1) / (b.s - a.s + 2.0 * d2)
}

/// A local minimum of that cubic strictly inside (a.x, b.x), if it has one: x, the cubic's
/// value and its curvature there. Slopes of one sign at both ends can hide a minimum–maximum
/// pair inside a cell; the cubic shows it when the ends' slopes and the values disagree.
fn cubic_minimum(a: Probe, b: Probe) -> Option<(Real, Real, Real)> {
    let h = b.x - a.x;
    if h.is_nan() || h <= 0.0 {
        return None;
    }
    let x = if a.s < 0.0 && b.s > 0.0 {
        cubic_step(a, b)
    } else {
        // p(u) = f_a + h·s_a·u + c2·u² + c3·u³ on u ∈ [0, 1]; p′(u) = 0 where p″ > 0.
        let c2 = 3.0 * (b.f - a.f) - h * (2.0 * a.s + b.s);
        let c3 = 2.0 * (a.f - b.f) + h * (a.s + b.s);
        let u = if c3.abs() <= 1e-12 * c2.abs() {
            (c2 > 0.0).then(|| -h * a.s / (2.0 * c2))?
        } else {
            let disc = c2 * c2 - 3.0 * c3 * h * a.s;
            if disc <= 0.0 {
                return None;
            }
            // The root with p″ = 2c2 + 6c3·u = 2·sqrt(disc) > 0.
            (-c2 + disc.sqrt()) / (3.0 * c3)
        };
        a.x + u * h
    };
    if !(x.is_finite() && x > a.x && x < b.x) {
        return None;
    }
    let value = cubic_value(a, b, x);
    let u = (x - a.x) / h;
    let c2 = 3.0 * (b.f - a.f) - h * (2.0 * a.s + b.s);
    let c3 = 2.0 * (a.f - b.f) + h * (a.s + b.s);
    let curvature = (2.0 * c2 + 6.0 * c3 * u) / (h * h);
    (value.is_finite() && curvature > 0.0).then_some((x, value, curvature))
}

/// That cubic's value at x (Hermite form).
fn cubic_value(a: Probe, b: Probe, x: Real) -> Real {
    let h = b.x - a.x;
    let u = (x - a.x) / h;
    let (u2, u3) = (u * u, u * u * u);
    (2.0 * u3 - 3.0 * u2 + 1.0) * a.f
        + (u3 - 2.0 * u2 + u) * h * a.s
        + (3.0 * u2 - 2.0 * u3) * b.f
        + (u3 - u2) * h * b.s
}

/// Where [`descend`] ended: the best point, and what it learnt of the curve around it.
#[derive(Debug, Clone, Copy)]
struct Descent {
    best: Probe,
    /// d²‖E‖/dx² near the best point (secant of the slopes), when positive.
    curvature: Option<Real>,
}

/// A downhill search on [lo, hi] with values and slopes, from `start` (already evaluated).
///
/// With a bracket (a.s < 0 < b.s) every step is the cubic fitted to its ends (falling back to
/// bisection if that lands outside), and the bracket shrinks to the side the new slope points
/// to. Without one, a Newton step on the slope with the `curvature` estimate (or `max_step`
/// downhill when there is none), at most `max_step` long, until two slopes of opposite sign
/// bracket the minimum. The search stops when the next step would land within `tol` of the
/// last or the best point, at a bound it is pushed against, or after `max_evals` evaluations.
#[allow(clippy::too_many_arguments)]
fn descend(
    lo: Real,
    hi: Real,
    start: Probe,
    bracket: Option<(Probe, Probe)>,
    curvature: Option<Real>,
    max_step: Real,
    tol: Real,
    max_evals: usize,
    mut eval: impl FnMut(Real) -> Result<Probe>,
) -> Result<Descent> {
    let mut best = start;
    let mut bracket = bracket;
    if let Some((a, b)) = bracket {
        for p in [a, b] {
            if p.f < best.f {
                best = p;
            }
        }
    }
    let mut cur = start;
    let mut curvature = curvature.filter(|c| *c > 0.0 && c.is_finite());
    for _ in 0..max_evals {
        if cur.s == 0.0 {
            break;
        }
        let x = match bracket {
            Some((a, b)) => {
                let x = cubic_step(a, b);
                if x.is_finite() && x > a.x && x < b.x {
                    x
                } else {
                    0.5 * (a.x + b.x)
                }
            }
            None => {
                let step = match curvature {
                    Some(c) => -cur.s / c,
                    None => -max_step * cur.s.signum(),
                };
                (cur.x + step.clamp(-max_step, max_step)).clamp(lo, hi)
            }
        };
        if (x - cur.x).abs() < tol || (x - best.x).abs() < tol {
            break;
        }
        let p = eval(x)?;
        if p.f < best.f {
            best = p;
        }
        bracket = match bracket {
            Some((a, b)) => {
                if p.s < 0.0 {
                    Some((p, b))
                } else {
                    Some((a, p))
                }
            }
            None if cur.s * p.s < 0.0 => Some(if cur.x < p.x { (cur, p) } else { (p, cur) }),
            None => None,
        };
        let c = (p.s - cur.s) / (p.x - cur.x);
        if c > 0.0 && c.is_finite() {
            curvature = Some(c);
        }
        cur = p;
    }
    Ok(Descent { best, curvature })
}

/// Where the grid says a minimum is: inside a cell whose slopes change from − to + (the cubic
/// through its ends estimates it), or at a grid point that is a local minimum of the values
/// with no such cell next to it (the ends of the range, slopes blurred by rounding).
#[derive(Debug, Clone, Copy)]
enum Basin {
    /// Cell i (between points i and i+1), the cubic's minimum and curvature there.
    Cell(usize, Real, Option<Real>),
    Point(usize),
}

/// The basins of a sampled curve (sorted by x), best first by their estimated minimum: at most
/// `refine_minima`, and only those within `second_within` of the best.
fn slope_basins(pts: &[Probe], opts: &DeltaSearch) -> Vec<(Real, Basin)> {
    let n = pts.len();
    let inside = |i: usize| {
        if i + 1 >= n {
            return None;
        }
        let (p, q) = (pts[i], pts[i + 1]);
        match cubic_minimum(p, q) {
            Some((x, value, curvature)) => Some((x, value.min(p.f).min(q.f), Some(curvature))),
            // Slopes − then + always bracket a minimum, however poor the cubic.
            None if p.s < 0.0 && q.s > 0.0 => Some((0.5 * (p.x + q.x), p.f.min(q.f), None)),
            None => None,
        }
    };
    let mut basins: Vec<(Real, Basin)> = Vec::new();
    for i in 0..n {
        let cell = inside(i);
        if let Some((x, est, curvature)) = cell {
            basins.push((est, Basin::Cell(i, x, curvature)));
        }
        let local =
            (i == 0 || pts[i].f <= pts[i - 1].f) && (i + 1 == n || pts[i].f <= pts[i + 1].f);
        if local && cell.is_none() && !(i > 0 && inside(i - 1).is_some()) {
            basins.push((pts[i].f, Basin::Point(i)));
        }
    }
    basins.sort_by(|p, q| p.0.total_cmp(&q.0));
    basins.truncate(opts.refine_minima.max(1));
    let first = basins.first().map_or(Real::INFINITY, |b| b.0);
    // (The first always stays, even when its estimate is negative or ∞.)
    let mut k = 0;
    basins.retain(|b| {
        k += 1;
        k == 1 || b.0 <= first * opts.second_within
    });
    basins
}

/// The slope-guided search (module docs, "Slopes"); pinned endpoints only.
fn search_slopes(
    encoder: &mut Encoder,
    order: usize,
    t_norm: &[Real],
    f: &DMatrix<Real>,
    opts: &DeltaSearch,
    shared: Option<Sharing<'_>>,
) -> Result<(DeltaResult, Option<DMatrix<Real>>)> {
    let (a, b, xs) = log_grid(opts);
    let grid = xs.len();
    let mut evaluated = Vec::with_capacity(opts.refine_minima * (opts.polish_evals + 1));
    let mut coarse = Vec::new();
    let mut fitted: Vec<DMatrix<Real>> = Vec::new();
    let eval = |encoder: &mut Encoder,
                t: &[Real],
                f: &DMatrix<Real>,
                x: Real,
                log: &mut Vec<(Real, Real)>,
                keep: Option<&mut Vec<DMatrix<Real>>>|
     -> Result<Probe> {
        let delta = Real::powf(10.0, x);
        let (e, s, points) =
            encoder.l2_slope_with_points(&Basis::nbernstein(order, delta)?, t, f)?;
        Ok(Probe {
            x,
            f: record(delta, e, points, log, keep),
            s,
        })
    };
    let sub = subsample(order, t_norm, f, opts);
    let mut coarse_encoder = Encoder::new();
    // The shared grid's designs take the subsample shifted by the source, one column per dim.
    let shared = shared.filter(|g| sub.is_some() && g.grid.serves(order, t_norm, opts));
    let shifted_sub = shared.map_or_else(|| DMatrix::zeros(0, 0), |g| g.grid.shifted_subsample(f));
    let mut work = Vec::new();
    let mut grid_eval = |x: Real| match &sub {
        Some((ts, fs)) => {
            if let Some((e, s)) =
                shared.and_then(|g| g.grid.probe(x, &shifted_sub, &mut work, g.pre))
            {
                coarse.push((Real::powf(10.0, x), e));
                return Ok(Probe { x, f: e, s });
            }
            eval(&mut coarse_encoder, ts, fs, x, &mut coarse, None)
        }
        None => eval(encoder, t_norm, f, x, &mut evaluated, Some(&mut fitted)),
    };
    let mut pts = Vec::with_capacity(grid);
    for &x in &xs {
        pts.push(grid_eval(x)?);
    }
    // Below this the fit is exact to rounding: any δ is as good, refining chases noise.
    let exact = 1e-12 * f.norm();
    if sub.is_none()
        && let Some(p) = pts.iter().find(|p| p.f <= exact)
    {
        return Ok(result((p.x, p.f), evaluated, coarse, fitted));
    }
    let mut basins = slope_basins(&pts, opts);
    if opts.densify_cells > 0 {
        // Bisect the cells around each selected basin (two minima can share one cell, slopes
        // of one sign at both ends), then rank again on the denser grid.
        let k = opts.densify_cells;
        let mut cells: Vec<usize> = basins
            .iter()
            .flat_map(|&(_, basin)| {
                let (i, j) = match basin {
                    Basin::Cell(i, ..) => (i, i + 1),
                    Basin::Point(i) => (i, i),
                };
                i.saturating_sub(k)..(j + k).min(grid - 1)
            })
            .collect();
        cells.sort_unstable();
        cells.dedup();
        for c in cells {
            pts.push(grid_eval(0.5 * (xs[c] + xs[c + 1]))?);
        }
        pts.sort_by(|p, q| p.x.total_cmp(&q.x));
        basins = slope_basins(&pts, opts);
    }
    // Refine each on the grid's data; (descent, cell) per basin.
    let mut refined = Vec::with_capacity(basins.len());
    let grid_tol = if sub.is_some() {
        opts.coarse_tol_log10
    } else {
        opts.tol_log10
    };
    let last = pts.len() - 1;
    for &(_, basin) in &basins {
        let (lo, hi, start, bracket, curvature) = match basin {
            Basin::Cell(i, _, _) if pts[i].s < 0.0 && pts[i + 1].s > 0.0 => {
                let (p, q) = (pts[i], pts[i + 1]);
                (p.x, q.x, if p.f <= q.f { p } else { q }, Some((p, q)), None)
            }
            Basin::Cell(i, x, curvature) => {
                // A minimum hidden between slopes of one sign: look where the cubic puts it,
                // then bracket it with the end whose slope points the other way.
                let (p, q) = (pts[i], pts[i + 1]);
                let r = grid_eval(x)?;
                let bracket = if p.s < 0.0 && r.s > 0.0 {
                    Some((p, r))
                } else if r.s < 0.0 && q.s > 0.0 {
                    Some((r, q))
                } else {
                    None
                };
                (p.x, q.x, r, bracket, curvature)
            }
            Basin::Point(i) => {
                let (l, r) = (pts[i.saturating_sub(1)], pts[(i + 1).min(last)]);
                // The parabola through the three values: a first Newton step of the right size
                // (the slopes alone give no scale).
                let curvature = (i > 0 && i < last).then(|| {
                    let p = pts[i];
                    2.0 * ((r.f - p.f) / (r.x - p.x) - (p.f - l.f) / (p.x - l.x)) / (r.x - l.x)
                });
                (l.x, r.x, pts[i], None, curvature)
            }
        };
        let width = hi - lo;
        let found = descend(
            lo,
            hi,
            start,
            bracket,
            curvature,
            0.5 * width,
            grid_tol,
            opts.max_refine_evals,
            &mut grid_eval,
        )?;
        // The polish may leave the cell by at most its width on either side.
        refined.push((found, (lo - width).max(a), (hi + width).min(b)));
    }
    let mut best = (Real::NAN, Real::INFINITY);
    let keep = |best: &mut (Real, Real), p: Probe| {
        if p.f < best.1 || best.0.is_nan() {
            *best = (p.x, p.f);
        }
    };
    match &sub {
        None => {
            for (found, _, _) in &refined {
                keep(&mut best, found.best);
            }
        }
        Some(_) => {
            let top = refined
                .iter()
                .fold(Real::INFINITY, |acc, r| acc.min(r.0.best.f));
            for &(found, lo, hi) in &refined {
                if found.best.f > top * opts.second_within {
                    continue;
                }
                let x0 = found.best.x;
                let start = eval(encoder, t_norm, f, x0, &mut evaluated, Some(&mut fitted))?;
                if start.f <= exact {
                    keep(&mut best, start);
                    continue;
                }
                // The subsample's curvature, in the full data's units (‖E‖ scales with the
                // number of samples; the shape of the curve barely does).
                let curvature = found
                    .curvature
                    .map(|c| c * start.f / found.best.f.max(Real::MIN_POSITIVE));
                let polished = descend(
                    lo,
                    hi,
                    start,
                    None,
                    curvature,
                    opts.polish_bracket,
                    opts.tol_log10,
                    opts.polish_evals,
                    |x| eval(encoder, t_norm, f, x, &mut evaluated, Some(&mut fitted)),
                )?;
                keep(&mut best, polished.best);
            }
        }
    }
    Ok(result(best, evaluated, coarse, fitted))
}

/// Local minima of the sampled curve (sorted by x), best first: at most `refine_minima`, and
/// only those within `second_within` of the best.
fn best_minima(pts: &[(Real, Real)], opts: &DeltaSearch) -> Vec<usize> {
    let n = pts.len();
    let y = |i: usize| pts[i].1;
    let mut minima: Vec<usize> = (0..n)
        .filter(|&i| (i == 0 || y(i) <= y(i - 1)) && (i + 1 == n || y(i) <= y(i + 1)))
        .collect();
    minima.sort_by(|&i, &j| y(i).total_cmp(&y(j)));
    minima.truncate(opts.refine_minima.max(1));
    let first = y(minima[0]);
    minima.retain(|&i| y(i) <= first * opts.second_within);
    minima
}

/// Every s-th sample with both ends kept, about `target` in all; `None` when the data is too
/// short to gain (fewer than 2·target samples) or the subsample would be under 4(n+1).
fn subsample(
    order: usize,
    t: &[Real],
    f: &DMatrix<Real>,
    opts: &DeltaSearch,
) -> Option<(Vec<Real>, DMatrix<Real>)> {
    let idx = subsample_indices(order, t.len(), opts)?;
    let ts = idx.iter().map(|&j| t[j]).collect();
    let fs = DMatrix::from_fn(f.nrows(), idx.len(), |c, j| f[(c, idx[j])]);
    Some((ts, fs))
}

/// Encodes with an N-Bernstein basis at the automatic δ (default search settings): the
/// shorthand of `AutoDelta::new(order).endpoints(endpoints).encode(demo)`.
pub fn encode_auto(
    demo: &Demonstration,
    order: usize,
    endpoints: Endpoints,
) -> Result<(Encoding, DeltaResult)> {
    AutoDelta::new(order).endpoints(endpoints).encode(demo)
}

/// A shared grid, and a demonstration's probes of it computed ahead (per slot).
#[derive(Debug, Clone, Copy)]
struct Sharing<'a> {
    grid: &'a SharedGrid,
    pre: Option<&'a [Option<(Real, Real)>]>,
}

/// Brent's minimiser on [lo, hi] started at a known point (x₀, f(x₀)) — Brent (1973), ch. 5.
/// Returns the best point seen. At most `max_evals` new evaluations.
pub(crate) fn brent(
    lo: Real,
    hi: Real,
    start: (Real, Real),
    tol: Real,
    max_evals: usize,
    f: impl FnMut(Real) -> Result<Real>,
) -> Result<(Real, Real)> {
    brent_seeded(lo, hi, &[start], tol, max_evals, f)
}

/// [`brent`] started from points already evaluated (`seen`, at least one; those outside
/// [lo, hi] are ignored unless none is inside): x, w and v are the best three, the bracket
/// [a, b] is narrowed to the nearest seen points either side of x that are no lower
/// (a unimodal f has its minimum between them), and with three distinct points the first
/// step may be parabolic. With one point it is [`brent`] exactly.
pub(crate) fn brent_seeded(
    lo: Real,
    hi: Real,
    seen: &[(Real, Real)],
    tol: Real,
    max_evals: usize,
    mut f: impl FnMut(Real) -> Result<Real>,
) -> Result<(Real, Real)> {
    const GOLD: Real = 0.381_966_011_250_105_1; // (3 − √5)/2
    let mut inside: Vec<(Real, Real)> = seen
        .iter()
        .copied()
        .filter(|&(x, fx)| x >= lo && x <= hi && !fx.is_nan())
        .collect();
    if inside.is_empty() {
        inside = seen.iter().copied().take(1).collect();
    }
    inside.sort_by(|p, q| p.1.total_cmp(&q.1));
    let Some(&(mut x, mut fx)) = inside.first() else {
        return Err(CoreError::Numerical(
            "Brent's search needs a starting point",
        ));
    };
    let (mut w, mut fw) = inside.get(1).copied().unwrap_or((x, fx));
    let (mut v, mut fv) = inside.get(2).copied().unwrap_or((w, fw));
    let (mut a, mut b) = (lo, hi);
    for &(s, fs) in &inside[1..] {
        if fs >= fx {
            if s < x {
                a = a.max(s);
            } else if s > x {
                b = b.min(s);
            }
        }
    }
    let mut d: Real = 0.0;
    // Three distinct points: let the first step be parabolic.
    let mut e: Real = if same(x, w) || same(x, v) || same(w, v) {
        0.0
    } else {
        b - a
    };
    for _ in 0..max_evals {
        let mid = 0.5 * (a + b);
        let tol1 = tol;
        let tol2 = 2.0 * tol1;
        if (x - mid).abs() <= tol2 - 0.5 * (b - a) {
            break;
        }
        let mut golden = true;
        if e.abs() > tol1 {
            // Parabola through x, w, v.
            let r = (x - w) * (fx - fv);
            let mut q = (x - v) * (fx - fw);
            let mut p = (x - v) * q - (x - w) * r;
            q = 2.0 * (q - r);
            if q > 0.0 {
                p = -p;
            }
            q = q.abs();
            let e_prev = e;
            if p.abs() < (0.5 * q * e_prev).abs() && p > q * (a - x) && p < q * (b - x) {
                e = d;
                d = p / q;
                let u = x + d;
                if u - a < tol2 || b - u < tol2 {
                    d = if mid >= x { tol1 } else { -tol1 };
                }
                golden = false;
            }
        }
        if golden {
            e = if x >= mid { a - x } else { b - x };
            d = GOLD * e;
        }
        let u = if d.abs() >= tol1 {
            x + d
        } else if d >= 0.0 {
            x + tol1
        } else {
            x - tol1
        };
        let fu = f(u)?;
        if fu <= fx {
            if u >= x {
                a = x;
            } else {
                b = x;
            }
            (v, fv) = (w, fw);
            (w, fw) = (x, fx);
            (x, fx) = (u, fu);
        } else {
            if u < x {
                a = u;
            } else {
                b = u;
            }
            // Identity tests, as in Brent's algorithm: was w (or v) never moved off x?
            if fu <= fw || same(w, x) {
                (v, fv) = (w, fw);
                (w, fw) = (u, fu);
            } else if fu <= fv || same(v, x) || same(v, w) {
                (v, fv) = (u, fu);
            }
        }
    }
    Ok((x, fx))
}

/// Bitwise identity of two points (Brent's "not yet moved" tests).
fn same(a: Real, b: Real) -> bool {
    a.to_bits() == b.to_bits()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Reusing the search's own fit at δ* changes nothing: `encode_auto` gives, to the bit, the
    /// encoding a fresh fit at δ* gives — with a subsample (m = 1000) and without (m = 300),
    /// both endpoint modes, 3 dims, and an exact fit (a straight line, where the search stops
    /// at its first point).
    #[test]
    fn encode_auto_equals_a_fresh_fit_at_the_found_delta() {
        let line = DMatrix::from_fn(2, 400, |c, j| (c + 1) as Real * j as Real / 399.0);
        let cases = [
            crate::synth::bench_turn(2, 1000).1,
            crate::synth::bench_turn(2, 300).1,
            crate::synth::bench_turn(3, 1000).1,
            line,
        ];
        for (k, f) in cases.iter().enumerate() {
            let dims: Vec<String> = (0..f.nrows()).map(|c| format!("x{c}")).collect();
            let demo = Demonstration::uniform("case", dims, 2.0, f.clone()).unwrap();
            for endpoints in [Endpoints::Pinned, Endpoints::Paper] {
                let (enc, found) = encode_auto(&demo, 12, endpoints).unwrap();
                let t = demo.t_norm();
                let mut fresh = Encoder::new();
                let again = AutoDelta::new(12)
                    .endpoints(endpoints)
                    .search(&mut fresh, &t, f)
                    .unwrap();
                assert_eq!(found, again, "case {k}: the search itself is unchanged");
                let (_, kept) = search_delta_fitted(
                    &mut Encoder::new(),
                    12,
                    endpoints,
                    &t,
                    f,
                    &DeltaSearch::default(),
                    None,
                )
                .unwrap();
                assert!(
                    kept.is_some(),
                    "case {k}, {endpoints:?}: δ*'s fit was not kept"
                );
                let expect = fresh
                    .encode(
                        &Basis::nbernstein(12, found.delta).unwrap(),
                        endpoints,
                        &t,
                        f,
                    )
                    .unwrap();
                let bits = |e: &Encoding| {
                    let mut v: Vec<u64> = e.points().iter().map(|x| x.to_bits()).collect();
                    let m = e.error();
                    v.extend([m.l2.to_bits(), m.rmse.to_bits(), m.max.to_bits()]);
                    v
                };
                assert_eq!(bits(&enc), bits(&expect), "case {k}, {endpoints:?}");
                assert_eq!(enc.basis(), expect.basis());
            }
        }
    }

    #[test]
    fn brent_finds_parabola_minimum() {
        let (x, fx) = brent(-1.0, 2.0, (2.0, 4.0), 1e-8, 60, |x| {
            Ok((x - 0.3) * (x - 0.3) + 1.0)
        })
        .unwrap();
        assert!((x - 0.3).abs() < 1e-6, "x = {x}");
        assert!((fx - 1.0).abs() < 1e-12);
    }

    #[test]
    fn brent_never_returns_worse_than_start() {
        let (_, fx) = brent(0.0, 1.0, (0.5, -10.0), 1e-6, 20, |x| Ok(x.sin())).unwrap();
        assert!(fx <= -10.0);
    }

    /// Synthetic demonstrations (2-D, m samples): smooth, polynomial, sharp, strokes, zig-zag,
    /// noisy.
    fn curves(m: usize) -> Vec<(&'static str, Vec<Real>, DMatrix<Real>)> {
        let t: Vec<Real> = (0..m).map(|j| j as Real / (m - 1) as Real).collect();
        let mj = |s: Real| {
            let s = s.clamp(0.0, 1.0);
            s * s * s * (10.0 - 15.0 * s + 6.0 * s * s)
        };
        // A deterministic pseudo-random sequence in [−0.5, 0.5).
        let mut state: u64 = 0x2545_f491_4f6c_dd1d;
        let mut noise = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as Real / (1u64 << 53) as Real - 0.5
        };
        let mut out = Vec::new();
        let make = |g: &dyn Fn(Real, usize) -> Real| DMatrix::from_fn(2, m, |c, j| g(t[j], c));
        out.push((
            "sin/cos",
            t.clone(),
            make(&|s, c| {
                if c == 0 {
                    (3.0 * s).sin()
                } else {
                    (5.0 * s).cos()
                }
            }),
        ));
        out.push((
            "polynomial",
            t.clone(),
            make(&|s, c| {
                if c == 0 {
                    s * s * s - s
                } else {
                    2.0 * s * s - 0.5 * s
                }
            }),
        ));
        out.push((
            "|t - 0.5|",
            t.clone(),
            make(&|s, c| if c == 0 { s } else { (s - 0.5).abs() }),
        ));
        out.push((
            "two strokes",
            t.clone(),
            make(&|s, c| {
                if c == 0 {
                    mj(2.0 * s)
                } else {
                    mj(2.0 * s - 1.0)
                }
            }),
        ));
        out.push((
            "zig-zag",
            t.clone(),
            make(&|s, c| {
                if c == 0 {
                    s
                } else {
                    // Corners at 1/4, 1/2, 3/4.
                    let u = 4.0 * s;
                    let k = u.floor().min(3.0);
                    let frac = u - k;
                    if (k as i32) % 2 == 0 {
                        frac
                    } else {
                        1.0 - frac
                    }
                }
            }),
        ));
        let noisy = DMatrix::from_fn(2, m, |c, j| {
            let s = t[j];
            let base = if c == 0 { (2.0 * s).sin() } else { mj(s) };
            base + 0.02 * noise()
        });
        out.push(("noisy", t, noisy));
        out
    }

    /// docs/method.md §3: the default search is no worse than a 41-point log-grid over [1e-2, 1e5] on all
    /// samples plus Brent refinement of the best cell (up to rounding: 1e-6 relative, or
    /// 1e-12·‖F‖ where both fits are exact to rounding).
    #[test]
    fn default_search_matches_fine_grid_reference() {
        let reference = DeltaSearch {
            grid: 41,
            refine_minima: 1,
            second_within: Real::INFINITY,
            tol_log10: 2e-3,
            max_refine_evals: 12,
            coarse_samples: 0,
            densify_cells: 0,
            slopes: false,
            ..DeltaSearch::default()
        };
        let mut enc = Encoder::new();
        let mut total_full = 0;
        let mut cases = 0;
        for (name, t, f) in curves(1000) {
            for &n in &[5usize, 10, 20, 30] {
                let r = AutoDelta::new(n)
                    .settings(reference)
                    .search(&mut enc, &t, &f)
                    .unwrap();
                let found = AutoDelta::new(n).search(&mut enc, &t, &f).unwrap();
                total_full += found.evaluated.len();
                cases += 1;
                println!(
                    "{name:12} n={n:2}: default δ={:10.4e} l2={:.9e} ({} full + {} coarse), \
                     reference δ={:10.4e} l2={:.9e} ({} evals)",
                    found.delta,
                    found.l2,
                    found.evaluated.len(),
                    found.coarse.len(),
                    r.delta,
                    r.l2,
                    r.evaluated.len()
                );
                // Below 1e-12·‖F‖ both fits are exact to rounding and the comparison is noise.
                let floor = 1e-12 * f.norm();
                assert!(
                    found.l2 <= r.l2 * (1.0 + 1e-6) + floor,
                    "{name} n={n}: default l2 {} at δ={} vs reference {} at δ={}",
                    found.l2,
                    found.delta,
                    r.l2,
                    r.delta
                );
            }
        }
        println!(
            "mean full-data evaluations: {}",
            total_full as Real / cases as Real
        );
    }
}
