//! The δ search's settings ([`DeltaSearch`]) and the grids they define: the coarse log-grid
//! and the subsample the grid runs on. A leaf of the search: `delta` and `delta::shared` both
//! use it.

use crate::Real;

/// Settings of the δ search.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DeltaSearch {
    /// Lower end of the search interval (δ > 0).
    pub lo: Real,
    /// Upper end.
    pub hi: Real,
    /// Points of the coarse log-grid (≥ 3), ends included.
    pub grid: usize,
    /// Local minima of the grid that are refined (the best, and further ones whose grid error
    /// is within `second_within` of the best).
    pub refine_minima: usize,
    /// A further local minimum is refined only if its grid error is at most this factor times
    /// the best grid error (∞: always).
    pub second_within: Real,
    /// Absolute tolerance of the refinement in log₁₀ δ.
    pub tol_log10: Real,
    /// With a subsample: the tolerance of Brent on the subsample, in log₁₀ δ. The full-data
    /// polish starts from its result and converges to `tol_log10`, so this only has to land
    /// well inside the polish bracket.
    pub coarse_tol_log10: Real,
    /// Most evaluations per refined cell.
    pub max_refine_evals: usize,
    /// The coarse grid runs on about this many samples (every s-th, ends kept) when the data
    /// has at least twice as many; 0 runs it on all samples. Never fewer than 4(n+1).
    pub coarse_samples: usize,
    /// The subsample has at least this many samples per basis function (n+1), whatever
    /// `coarse_samples` says: a higher order needs a finer grid to rank its basins.
    pub coarse_per_function: usize,
    /// Cells of the grid on each side of each selected local minimum that are bisected (one
    /// more evaluation each, on the grid's data) before the basins are ranked again: the grid's
    /// density near the best basins then matches a grid of twice as many points.
    pub densify_cells: usize,
    /// With a subsample: half-width in log₁₀ δ of the full-data polish around the subsample's
    /// minimum (clipped to the grid cells around it).
    pub polish_bracket: Real,
    /// With a subsample: most full-data evaluations of the polish per minimum, after the one
    /// at the subsample's minimum.
    pub polish_evals: usize,
    /// Pinned endpoints: use the analytic slope of the error curve (module docs, "Slopes")
    /// instead of Brent's values-only steps and the grid bisections. The paper's endpoints
    /// always use Brent (its points are not a least-squares optimum, so the slope has no
    /// closed form).
    pub slopes: bool,
}

impl Default for DeltaSearch {
    fn default() -> Self {
        Self {
            lo: 1e-2,
            hi: 1e5,
            grid: 18,
            refine_minima: 2,
            second_within: 1.1,
            tol_log10: 2e-4,
            coarse_tol_log10: 2e-3,
            max_refine_evals: 12,
            coarse_samples: 125,
            coarse_per_function: 8,
            densify_cells: 1,
            polish_bracket: 0.05,
            polish_evals: 4,
            slopes: true,
        }
    }
}

/// The coarse grid: log₁₀ of the range's ends and `grid` (≥ 3) evenly spaced points between.
pub(crate) fn log_grid(opts: &DeltaSearch) -> (Real, Real, Vec<Real>) {
    let grid = opts.grid.max(3);
    let (a, b) = (opts.lo.log10(), opts.hi.log10());
    let xs = (0..grid)
        .map(|i| a + (b - a) * i as Real / (grid - 1) as Real)
        .collect();
    (a, b, xs)
}

/// The samples the search's subsample keeps out of m (`None`: it runs on all of them).
pub(crate) fn subsample_indices(order: usize, m: usize, opts: &DeltaSearch) -> Option<Vec<usize>> {
    if opts.coarse_samples == 0 {
        return None;
    }
    let target = opts
        .coarse_samples
        .max(opts.coarse_per_function.max(4) * (order + 1));
    if m < 2 * target {
        return None;
    }
    // At least `target` samples (a stride rounded up would give 200 for a target of 248).
    let stride = m / target;
    let mut idx: Vec<usize> = (0..m).step_by(stride).collect();
    if idx.last() != Some(&(m - 1)) {
        idx.push(m - 1);
    }
    Some(idx)
}
