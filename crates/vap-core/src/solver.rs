//! The encoder's least-squares solver: one place that chooses how a fit is solved, with the
//! storage of every method, so repeated fits of one size (the δ search, live editing) allocate
//! only their results.
//!
//! A fit is min ‖B − M·X‖_F with M the k fitted columns of Aᵀ (the inner ones when the
//! endpoints are pinned) and B the d shifted dims (less ζ′·aₙ when pinned), handed over as
//! [M | B] in one matrix (docs/numerics.md, "Least squares: which solver runs when"):
//!
//! 1. **Krylov** ([`crate::linalg::krylov_least_squares`], O(m·k)) for pinned Bernstein and
//!    N-Bernstein fits with δ ≤ [`KRYLOV_MAX_DELTA`], d ≤ [`KRYLOV_MAX_DIMS`] and k ≥ 2, where
//!    the basis' column sweep served the grid ([`KrylovInputs`]) and no sample outside the
//!    sweep, or with a vanishing first inner column, has inner values that count. It checks
//!    its own result and may decline.
//! 2. **Row-block Householder** ([`crate::band::banded_least_squares`]) where the design,
//!    with values below [`NEGLIGIBLE`] set to zero, is banded enough.
//! 3. **Blocked Householder** ([`crate::linalg::solve_least_squares_combined`]) otherwise,
//!    on the design with values below [`NEGLIGIBLE`] set to zero.
//!
//! All three agree to rounding (tests in `encode.rs`: `krylov_fits_equal_householder_fits`,
//! `banded_fits_equal_dense_fits`, …).

use nalgebra::DMatrix;

use crate::Real;
use crate::band::{BandWorkspace, banded_least_squares};
use crate::linalg::{
    KrylovWorkspace, LsSolution, LsWorkspace, krylov_least_squares, solve_least_squares_combined,
};

/// The Krylov solver is tried up to this δ. Beyond it the Gaussian factor spreads the walk's
/// ratios over so many decades that Lanczos loses orthogonality and its checks nearly always
/// decline (on LASA it serves nearly every fit up to δ = 1000 and few beyond), so Householder
/// is used at once.
pub const KRYLOV_MAX_DELTA: Real = 1000.0;

/// The Krylov solver is tried for data of at most this many dims. Each dim adds two passes
/// over the samples per Lanczos step (a dot and an update) and one per column to the residual
/// check, where Householder applies its reflectors to all dims in one blocked product. The
/// limit is where the two cross: Krylov is faster up to d = 8 and slower by d = 12, at
/// n = 30, δ = 100 and m = 250, 1000 and 5000 alike (`cargo run --profile bench -p vap-core
/// --example dims`). Above it (motion capture with dozens of markers) Householder serves at
/// once, which the criterion case `encode m=5000 n=30 d=76 fixed delta` measures. Figures:
/// docs/performance.md, "Fused Lanczos", item 7.
pub const KRYLOV_MAX_DIMS: usize = 8;

/// Basis values below this are set to zero before a Householder fit. Entries below 1e-20 (of
/// a partition of unity) perturb A by far less than the QR's own rounding
/// (‖ΔA‖ ≤ 1e-20·√(mk) against ε‖A‖), but zeroed they cost nothing: their products are no
/// longer subnormal (x86 takes a microcode assist for each, and at δ ≥ 1e4 most entries are
/// that small; docs/performance.md, "Slopes + Krylov", item 3), and at large δ the design turns
/// banded.
pub(crate) const NEGLIGIBLE: Real = 1e-20;

/// Which method solved a fit.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// Lanczos on the Krylov structure of the N-Bernstein columns.
    Krylov,
    /// Householder folding the rows in blocks (a banded design).
    Banded,
    /// Blocked (compact WY) Householder.
    Householder,
}

/// How many fits each method solved.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SolverCounts {
    /// By [`Method::Krylov`].
    pub krylov: usize,
    /// By [`Method::Banded`].
    pub banded: usize,
    /// By [`Method::Householder`].
    pub householder: usize,
}

/// What the Krylov method needs beyond [M | B]: the basis' per-sample ratios (the column
/// sweep's q from its first sample j0, which makes each column the previous one times a
/// ratio) and the log ratios of its column scales, for a pinned fit at `delta`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct KrylovInputs<'a> {
    /// The basis' δ (0 for Bernstein).
    pub delta: Real,
    /// `Basis::log_ratio`: log of column i's scale over column i − 1's.
    pub log_ratio: &'a [Real],
    /// The sweep's first sample and its ratios, where it served the grid.
    pub ratios: Option<&'a (usize, Vec<Real>)>,
}

/// The solver and the storage of every method.
#[derive(Debug, Default, Clone)]
pub(crate) struct Solver {
    dense: LsWorkspace,
    krylov: KrylovWorkspace,
    band: BandWorkspace,
    /// The Krylov method's per-sample x and the columns' log scales.
    x: Vec<Real>,
    log_scale: Vec<Real>,
    /// Never try the Krylov method (for comparisons).
    householder_only: bool,
    counts: SolverCounts,
}

impl Solver {
    /// A solver that never tries the Krylov method.
    pub(crate) fn householder_only() -> Self {
        Self {
            householder_only: true,
            ..Self::default()
        }
    }

    /// How many fits each method solved so far.
    pub(crate) fn counts(&self) -> SolverCounts {
        self.counts
    }

    /// B − M·X of the last fit [`Method::Krylov`] solved, m × d column-major.
    pub(crate) fn krylov_residual(&self) -> &[Real] {
        self.krylov.residual()
    }

    /// Solves min ‖B − M·X‖_F for `combined` = [M | B] (m × (k + d); overwritten), where M is
    /// columns `first..first + k` of `cols` (Aᵀ, all n + 1 columns of m samples) with small
    /// values not yet zeroed. `krylov`: the Krylov inputs of a pinned Bernstein-family fit.
    pub(crate) fn solve(
        &mut self,
        cols: &[Real],
        first: usize,
        k: usize,
        combined: &mut DMatrix<Real>,
        krylov: Option<KrylovInputs<'_>>,
    ) -> (LsSolution, Method) {
        let m = combined.nrows();
        let d = combined.ncols() - k;
        if let Some(sol) = krylov.and_then(|inputs| self.try_krylov(cols, k, d, combined, inputs)) {
            self.counts.krylov += 1;
            return (sol, Method::Krylov);
        }
        // Rows that each touch a few columns fold into R in blocks; a design not banded
        // enough for that, or rank-deficient, goes to the dense QR, which skips the zero rows
        // it can.
        let design_cols = &cols[first * m..(first + k) * m];
        let (design, rhs) = combined.as_mut_slice().split_at_mut(m * k);
        if let Some(sol) = banded_least_squares(design_cols, rhs, m, k, NEGLIGIBLE, &mut self.band)
        {
            self.counts.banded += 1;
            return (sol, Method::Banded);
        }
        for (d, &c) in design.iter_mut().zip(design_cols) {
            *d = if c < NEGLIGIBLE { 0.0 } else { c };
        }
        self.counts.householder += 1;
        (
            solve_least_squares_combined(combined, k, &mut self.dense),
            Method::Householder,
        )
    }

    /// The pinned inner points by the Krylov method where it applies (see the module docs);
    /// `None` sends the fit to Householder.
    fn try_krylov(
        &mut self,
        cols: &[Real],
        k: usize,
        d: usize,
        combined: &DMatrix<Real>,
        inputs: KrylovInputs<'_>,
    ) -> Option<LsSolution> {
        if self.householder_only || d > KRYLOV_MAX_DIMS || k < 2 || inputs.delta > KRYLOV_MAX_DELTA
        {
            return None;
        }
        let log_ratio = inputs.log_ratio;
        let (j0, q) = inputs.ratios?;
        let (j0, j1) = (*j0, j0 + q.len());
        let m = combined.nrows();
        if log_ratio.len() < k + 1 || q.is_empty() {
            return None;
        }
        let design = &cols[m..(k + 1) * m];
        // Outside the sweep (t = 0, 1 and within ~1e-300 of them) the inner values must be
        // negligible (the QR zeroes them too); inside, u = a₁ must not have underflowed.
        let outside = (0..j0).chain(j1..m);
        if outside
            .clone()
            .any(|j| design.chunks_exact(m).any(|c| c[j] >= NEGLIGIBLE))
        {
            return None;
        }
        if design[j0..j1].iter().any(|&u| u < 1e-290) {
            return None;
        }
        // a_{1+i} = a₁ ⊙ qⁱ·Π_{l=1..i} E_l; x = q/ρ with ρ the middle sample's q.
        let rho = q[q.len() / 2];
        let log_rho = rho.ln();
        self.x.clear();
        self.x.resize(m, 0.0);
        for (x, &qj) in self.x[j0..j1].iter_mut().zip(q) {
            *x = qj / rho;
        }
        self.log_scale.clear();
        let mut s = 0.0;
        self.log_scale.push(0.0);
        for &l in &log_ratio[1..k] {
            s += log_rho + l;
            self.log_scale.push(s);
        }
        let rhs = &combined.as_slice()[k * m..(k + d) * m];
        krylov_least_squares(design, &self.x, &self.log_scale, rhs, &mut self.krylov)
    }
}
