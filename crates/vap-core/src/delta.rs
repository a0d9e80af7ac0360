//! Automatic δ (SPEC §3, eq. 7): δ* = argmin_δ ‖F − P(δ)·A(δ)‖_F.
//!
//! The error curve in log δ is not convex, so a coarse log-grid over [1e-2, 1e5] finds the
//! basin, and Brent's method (parabolic steps with golden-section safeguards) refines inside the
//! cells around the best grid points. The two best local minima of the grid are refined, since
//! the curve can have two basins of similar depth. Every evaluation is one QR of the same-size
//! design matrix, reusing one [`Encoder`]'s storage.

use nalgebra::DMatrix;

use crate::basis::Basis;
use crate::encode::{Encoder, Encoding, Endpoints};
use crate::{CoreError, Demonstration, Real, Result};

/// Settings of the δ search.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DeltaSearch {
    /// Lower end of the search interval (δ > 0).
    pub lo: Real,
    /// Upper end.
    pub hi: Real,
    /// Points of the coarse log-grid (≥ 3), ends included.
    pub grid: usize,
    /// Local minima of the grid that are refined.
    pub refine_minima: usize,
    /// Absolute tolerance of the refinement in log₁₀ δ.
    pub tol_log10: Real,
    /// Most evaluations per refined cell.
    pub max_refine_evals: usize,
}

impl Default for DeltaSearch {
    fn default() -> Self {
        Self {
            lo: 1e-2,
            hi: 1e5,
            grid: 22,
            refine_minima: 2,
            tol_log10: 2e-3,
            max_refine_evals: 12,
        }
    }
}

/// What the search found.
#[derive(Debug, Clone, PartialEq)]
pub struct DeltaResult {
    /// δ*.
    pub delta: Real,
    /// ‖F − P(δ*)·A(δ*)‖_F.
    pub l2: Real,
    /// Every (δ, l2) evaluated, in evaluation order (the grid first).
    pub evaluated: Vec<(Real, Real)>,
}

/// Searches δ for an N-Bernstein basis of order `order` on `f` (d × m) at `t_norm`.
///
/// ```
/// # use vap_core::{delta::{search_delta, DeltaSearch}, encode::{Encoder, Endpoints}};
/// # use nalgebra::DMatrix;
/// let t: Vec<f64> = (0..200).map(|j| j as f64 / 199.0).collect();
/// let f = DMatrix::from_fn(2, 200, |c, j| if c == 0 { t[j] } else { (t[j] - 0.5).abs() });
/// let found = search_delta(&mut Encoder::new(), 10, Endpoints::Pinned, &t, &f, &DeltaSearch::default())?;
/// assert!(found.delta >= 1e-2 && found.delta <= 1e5);
/// assert!(found.evaluated.iter().all(|&(_, e)| e >= found.l2));
/// # Ok::<(), vap_core::CoreError>(())
/// ```
pub fn search_delta(
    encoder: &mut Encoder,
    order: usize,
    endpoints: Endpoints,
    t_norm: &[Real],
    f: &DMatrix<Real>,
    opts: &DeltaSearch,
) -> Result<DeltaResult> {
    if !(opts.lo.is_finite() && opts.lo > 0.0 && opts.hi.is_finite() && opts.hi > opts.lo) {
        return Err(CoreError::InvalidDelta(opts.lo));
    }
    let grid = opts.grid.max(3);
    let (a, b) = (opts.lo.log10(), opts.hi.log10());
    let mut evaluated = Vec::with_capacity(grid + opts.refine_minima * opts.max_refine_evals);
    let mut eval = |x: Real, evaluated: &mut Vec<(Real, Real)>| -> Result<Real> {
        let delta = Real::powf(10.0, x);
        let e = encoder.l2_error(&Basis::nbernstein(order, delta)?, endpoints, t_norm, f)?;
        // A non-finite error (cannot happen on checked data) must never win.
        let e = if e.is_finite() { e } else { Real::INFINITY };
        evaluated.push((delta, e));
        Ok(e)
    };
    let xs: Vec<Real> = (0..grid)
        .map(|i| a + (b - a) * i as Real / (grid - 1) as Real)
        .collect();
    let mut ys = Vec::with_capacity(grid);
    for &x in &xs {
        ys.push(eval(x, &mut evaluated)?);
    }
    // Local minima of the grid, best first.
    let mut minima: Vec<usize> = (0..grid)
        .filter(|&i| (i == 0 || ys[i] <= ys[i - 1]) && (i + 1 == grid || ys[i] <= ys[i + 1]))
        .collect();
    minima.sort_by(|&i, &j| ys[i].total_cmp(&ys[j]));
    minima.truncate(opts.refine_minima.max(1));
    let mut best = (xs[minima[0]], ys[minima[0]]);
    for &i in &minima {
        let lo = xs[i.saturating_sub(1)];
        let hi = xs[(i + 1).min(grid - 1)];
        let (x, y) = brent(
            lo,
            hi,
            (xs[i], ys[i]),
            opts.tol_log10,
            opts.max_refine_evals,
            |x| eval(x, &mut evaluated),
        )?;
        if y < best.1 {
            best = (x, y);
        }
    }
    Ok(DeltaResult {
        delta: Real::powf(10.0, best.0),
        l2: best.1,
        evaluated,
    })
}

/// Encodes with an N-Bernstein basis at the automatic δ (default search settings).
pub fn encode_auto(
    demo: &Demonstration,
    order: usize,
    endpoints: Endpoints,
) -> Result<(Encoding, DeltaResult)> {
    let mut encoder = Encoder::new();
    let t = demo.t_norm();
    let found = search_delta(
        &mut encoder,
        order,
        endpoints,
        &t,
        demo.positions(),
        &DeltaSearch::default(),
    )?;
    let enc = encoder.encode(
        &Basis::nbernstein(order, found.delta)?,
        endpoints,
        &t,
        demo.positions(),
    )?;
    Ok((enc, found))
}

/// Brent's minimiser on [lo, hi] started at a known point (x₀, f(x₀)) — Brent (1973), ch. 5.
/// Returns the best point seen. At most `max_evals` new evaluations.
fn brent(
    lo: Real,
    hi: Real,
    start: (Real, Real),
    tol: Real,
    max_evals: usize,
    mut f: impl FnMut(Real) -> Result<Real>,
) -> Result<(Real, Real)> {
    const GOLD: Real = 0.381_966_011_250_105_1; // (3 − √5)/2
    let (mut a, mut b) = (lo, hi);
    let (mut x, mut fx) = start;
    let (mut w, mut fw) = (x, fx);
    let (mut v, mut fv) = (x, fx);
    let mut d: Real = 0.0;
    let mut e: Real = 0.0;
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
}
