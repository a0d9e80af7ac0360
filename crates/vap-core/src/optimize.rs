//! Multi-demonstration optimisation (docs/method.md §9, eq. 13): one encoding for a set of demonstrations,
//! close to all of them, with a low maximum curvature and a low energy.
//!
//! min over p₁ … pₙ₋₁ of  L_Recons + α·L_Curv + β·L_Energy,  σ and ζ fixed,
//!
//! with, on the decoded τ* = P·A sampled at m points of normalised time (docs/method.md §8):
//! - L_Recons = (1/N) Σᵢ ‖τ* − τᵢ‖²_F,
//! - L_Energy = ½ Σ_{j≥2} ‖τ*_j − τ*_{j−1}‖²,
//! - L_Curv = max_j κ_j, κ = ‖F″ − (F″·û)û‖ / ‖F′‖² (û = F′/‖F′‖; = docs/method.md §8's formula) from the
//!   analytic derivatives F′ = P·A′, F″ = P·A″.
//!
//! # The pipeline ([`SetProblem::new`])
//!
//! 1. **Common grid.** m uniform samples of normalised time ([`OptimizeOptions::samples`];
//!    default: the largest sample count of the set). Each raw demonstration is resampled onto it
//!    by linear interpolation in its own normalised time (exact where the grids agree, as for
//!    LASA's uniformly sampled files).
//! 2. **Common basis.** Order n for all; N-Bernstein δ is given, or — the default — δ* of eq. 7
//!    for the *mean of the resampled raw demonstrations* (one search for the set: every member
//!    must be encoded with the same basis for the mean, the clones and the optimum to be
//!    comparable, and the mean is the curve the optimum stays close to).
//! 3. **Encode** each demonstration on its own timestamps, endpoints pinned: the free fit, or
//!    with [`OptimizeOptions::fit`] = [`Fit::Near`] the near fit at the common basis (every
//!    VAP within [`OptimizeOptions::reach`] × extent of its path; docs/method.md §14).
//! 4. **Clone the set** to a common source and sink ([`crate::clone::clone_set_in`], each
//!    member weighed by its own path's extent; default: the mean of the sources and of the
//!    sinks, [`crate::clone::mean_endpoints`]). The default method is [`CloneMethod::Shape`]
//!    (docs/method.md §7): a similarity, so every member keeps its
//!    shape and its curvature scales by one factor. The paper's [`CloneMethod::Cosine`] scales
//!    a dim by λ = (ζ̄ − σ̄)/(ζ − σ), which is large where a member barely moves in that dim
//!    (LASA Sharpc, x: λ ≈ 4.6), and that stretch shows in L_Recons and in the
//!    demonstrations' energy.
//! 5. **Targets τᵢ.** The raw demonstrations warped the way their encodings were cloned: the
//!    clone moves the points by P̄ᵢ − Pᵢ, which moves the curve by (P̄ᵢ − Pᵢ)·A(t), and that
//!    displacement is added to the resampled raw samples. So τᵢ keeps the demonstration's detail
//!    (what the encoding missed) while starting at σ and ending at ζ exactly; L_Recons measures
//!    the distance to the demonstrations themselves, not to their encodings.
//! 6. **Start** at the pinned least-squares encoding of τ̄ = (1/N)Σ τᵢ, the mean of the cloned
//!    demonstrations. Since (1/N)Σ‖τ* − τᵢ‖² = ‖τ* − τ̄‖² + (1/N)Σ‖τᵢ − τ̄‖², this start is the
//!    exact minimiser of L_Recons: with α = β = 0 nothing moves. With [`Fit::Near`] the start
//!    is the near fit of τ̄ instead (the constrained minimiser). The optimiser itself moves the
//!    VAPs freely either way; [`Optimized::reach`] says how far from τ̄ they ended.
//!
//! # Scale
//!
//! Everything is in the data's own units, as in the paper: L_Recons and L_Energy in units², κ in
//! 1/unit, on m samples. α and β therefore depend on the data: L_Recons grows with m and with
//! the spread of the set, L_Energy falls with m (≈ ½·length²/m at uniform speed). The paper's
//! α = 5e-4, β = 50 are the defaults; the report gives every term so they can be tuned.
//! Dividing every length by s divides L_Recons and L_Energy by s² and multiplies κ by s, so
//! β's weight relative to L_Recons does not depend on the unit but α's grows by s³ (α = 5e-4
//! on data in mm weighs like α = 5e-13 on the same data in metres). On LASA (mm, m = 1000)
//! the averaging itself does most of the work; α = 5e-4 still matters where κ reaches
//! 10²–10³ /mm (the hooks at rest, below), and β = 50 lowers L_Energy by a further 0.2–0.6 %
//! of the demonstrations' average. Internally
//! the points are shifted by σ (as the encoder does), so large offsets cost no digits, and the
//! endpoints are restored bit for bit.
//!
//! # The smooth max
//!
//! max κ is not differentiable; L-BFGS minimises the log-sum-exp
//! S_T(κ) = T·ln Σⱼ exp(κⱼ/T), with max κ ≤ S_T ≤ max κ + T·ln m, at the fixed temperature
//! T = max κ(start)/[`OptimizeOptions::sharpness`] (default 100: S_T exceeds the max by at most
//! ln(m)/100 ≈ 7 % of the start's max at m = 1000). A fixed T keeps the objective one smooth
//! function for the whole run; the reports give the true max κ.
//!
//! # The optimiser
//!
//! [`crate::lbfgs`] (memory 10, strong-Wolfe line search), on the d·(n−1) inner coordinates,
//! minimising the objective less its lower bound (1/N)Σ‖τᵢ − τ̄‖², so the relative tests see
//! what can still be gained. It stops when an iteration gains at most 1e-13 of that, when
//! ‖∇‖_∞ ≤ 1e-9·f₀/extent (f₀ at the start, extent the largest |τ̄ − σ|), or at
//! [`OptimizeOptions::max_iterations`]. Every accepted step lowers the objective, so the result
//! is never worse than the start. Progress is reported after every iteration and may cancel
//! the run, which returns the best points so far.
//!
//! # Curvature at rest
//!
//! Where a curve nearly stops, κ = ‖aₙ‖/‖v‖² measures a hook of negligible size and is
//! dominated by it: LASA's demonstrations start and end at rest, and their encodings reach
//! κ of 10²–10⁴ /mm within the first and last 3 % of the samples, against 0.2–1.5 /mm along the
//! movement. docs/method.md §8 takes the max over every sample, and so does the default. With
//! [`OptimizeOptions::min_speed`] = r > 0, samples slower than r × the curve's median speed are
//! left out of max κ — for the demonstrations (each by its own speed), for the optimum (its
//! own), and in the smooth max (the start's, fixed for the run).
//!
//! # Gradients
//!
//! Analytic. L_Recons and L_Energy are quadratic in P: ∇L_Recons = 2(P·A − τ̄)·Aᵀ and
//! ∇L_Energy = (P·A·D)·(A·D)ᵀ with D the difference operator. For κ at one sample, with
//! v = F′, a = F″, û = v/‖v‖, aₙ = a − (û·a)û, n̂ = aₙ/‖aₙ‖:
//! ∂κ/∂a = n̂/‖v‖², ∂κ/∂v = −((û·a)·n̂ + 2‖aₙ‖·û)/‖v‖³, and ∂S_T/∂κⱼ = softmax(κ/T)ⱼ, so
//! ∇S_T = Gᵥ·A′ᵀ + Gₐ·A″ᵀ. Where κ = 0 (aₙ = 0) the subgradient 0 is used; where ‖v‖ = 0, κ is
//! 0 (rest) or +∞ (a cusp) and the gradient is 0. Tests check every term against central finite
//! differences.
//!
//! # Baselines
//!
//! The "average over the demonstrations" (docs/method.md §9) is computed the same way as for the optimum:
//! on each demonstration's *cloned encoding* P̄ᵢ decoded on the same m-sample grid, with the same
//! analytic κ — so the comparison is between curves of one basis, not between a smooth
//! encoding and noisy raw samples.

use std::ops::ControlFlow;

use nalgebra::DMatrix;

use crate::basis::Basis;
use crate::clone::{CloneMethod, Cloned, clone_set_in, mean_endpoints};
use crate::delta::AutoDelta;
use crate::demo::uniform_grid;
use crate::encode::{Encoder, Encoding, Endpoints, ErrorMeasures};
use crate::lbfgs::{Lbfgs, LbfgsSettings, Stop};
use crate::near::{DEFAULT_REACH, Fit, NearOptions, encode_near};
use crate::{CoreError, Demonstration, Real, Result};

/// The paper's α (weight of the maximum curvature).
pub const PAPER_ALPHA: Real = 5e-4;
/// The paper's β (weight of the energy).
pub const PAPER_BETA: Real = 50.0;
/// Table I's ablation: (α, β) = (5e-4, 50), (5e-4, 0), (0, 50).
pub const ABLATION: [(Real, Real); 3] = [
    (PAPER_ALPHA, PAPER_BETA),
    (PAPER_ALPHA, 0.0),
    (0.0, PAPER_BETA),
];

/// The basis shared by the set (the power basis has no endpoints to clone, so it is not offered).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SetBasis {
    /// Bernstein of the order.
    Bernstein,
    /// N-Bernstein; `None`: δ* of the mean of the resampled demonstrations (eq. 7).
    NBernstein {
        /// A fixed δ, or `None` for the automatic one.
        delta: Option<Real>,
    },
}

/// Settings of the optimisation.
#[derive(Debug, Clone, PartialEq)]
pub struct OptimizeOptions {
    /// Order n of the basis (n+1 points).
    pub order: usize,
    /// The basis.
    pub basis: SetBasis,
    /// Weight α of L_Curv (≥ 0). Needs d ≥ 2 when positive.
    pub alpha: Real,
    /// Weight β of L_Energy (≥ 0).
    pub beta: Real,
    /// How the members are cloned to the common sink (default [`CloneMethod::Shape`]).
    pub clone_method: CloneMethod,
    /// How the members and the start are encoded (default [`Fit::Free`]).
    pub fit: Fit,
    /// With [`Fit::Near`]: the farthest a VAP may lie from its path, over the path's extent.
    pub reach: Real,
    /// The common source; `None`: the mean of the sources.
    pub source: Option<Vec<Real>>,
    /// The common sink; `None`: the mean of the sinks.
    pub sink: Option<Vec<Real>>,
    /// Samples m of the common grid; `None`: the largest sample count of the set.
    pub samples: Option<usize>,
    /// Most L-BFGS iterations.
    pub max_iterations: usize,
    /// T = max κ(start)/sharpness for the smooth max (> 0; larger is closer to the max and
    /// stiffer).
    pub sharpness: Real,
    /// Leave samples slower than `min_speed` × the curve's median speed out of max κ, in [0, 1]
    /// (module docs, "Curvature at rest"); 0 (the default, docs/method.md §8) keeps every sample.
    pub min_speed: Real,
}

impl Default for OptimizeOptions {
    fn default() -> Self {
        Self {
            order: 20,
            basis: SetBasis::NBernstein { delta: None },
            alpha: PAPER_ALPHA,
            beta: PAPER_BETA,
            clone_method: CloneMethod::Shape,
            fit: Fit::Free,
            reach: DEFAULT_REACH,
            source: None,
            sink: None,
            samples: None,
            max_iterations: 1000,
            sharpness: 100.0,
            min_speed: 0.0,
        }
    }
}

/// The terms of eq. 13 at one set of points.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Terms {
    /// L_Recons = (1/N) Σ ‖τ* − τᵢ‖²_F.
    pub recons: Real,
    /// L_Energy = ½ Σ ‖τ*_j − τ*_{j−1}‖².
    pub energy: Real,
    /// The smooth max S_T(κ) that is optimised (0 when α = 0 or d = 1).
    pub curvature_smooth: Real,
    /// The true max κ on the grid (over the samples [`OptimizeOptions::min_speed`] keeps);
    /// `None` for d = 1.
    pub max_curvature: Option<Real>,
    /// L_Recons + α·S_T + β·L_Energy.
    pub objective: Real,
}

/// Gradients of the terms with respect to the points, each d × (n+1); the endpoint columns are
/// zero (σ and ζ are fixed).
#[derive(Debug, Clone, PartialEq)]
pub struct Gradients {
    /// ∇L_Recons.
    pub recons: DMatrix<Real>,
    /// ∇L_Energy.
    pub energy: DMatrix<Real>,
    /// ∇S_T (zero when d = 1).
    pub curvature: DMatrix<Real>,
    /// ∇(L_Recons + α·S_T + β·L_Energy).
    pub objective: DMatrix<Real>,
}

/// The terms and their gradients.
#[derive(Debug, Clone, PartialEq)]
pub struct Evaluation {
    /// The values.
    pub terms: Terms,
    /// Their gradients.
    pub gradients: Gradients,
}

/// A figure of the demonstrations against the optimum (docs/method.md §9).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Comparison {
    /// The average over the demonstrations' cloned encodings.
    pub demos_mean: Real,
    /// The optimum's.
    pub optimized: Real,
    /// 100·(demos_mean − optimized)/demos_mean; 0 when the mean is 0, 100 when only the mean
    /// is infinite.
    pub reduction_pct: Real,
}

impl Comparison {
    fn new(demos_mean: Real, optimized: Real) -> Self {
        let reduction_pct = if demos_mean.is_finite() && demos_mean > 0.0 {
            100.0 * (demos_mean - optimized) / demos_mean
        } else if demos_mean.is_infinite() && optimized.is_finite() {
            100.0
        } else {
            0.0
        };
        Self {
            demos_mean,
            optimized,
            reduction_pct,
        }
    }
}

/// What the progress callback sees (once at the start, then after every iteration).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Progress {
    /// Iterations done (0 at the start).
    pub iteration: usize,
    /// The budget ([`OptimizeOptions::max_iterations`]).
    pub max_iterations: usize,
    /// Objective evaluations so far.
    pub evaluations: usize,
    /// The current objective.
    pub objective: Real,
}

/// The optimum and how it compares with the demonstrations.
#[derive(Debug, Clone, PartialEq)]
pub struct Optimized {
    /// The optimised encoding (pinned at the common σ, ζ); its error is measured against the
    /// mean of the cloned demonstrations τ̄ on the grid.
    pub encoding: Encoding,
    /// Max κ: demonstrations' average vs the optimum (`None` for d = 1).
    pub max_curvature: Option<Comparison>,
    /// L_Energy: demonstrations' average vs the optimum.
    pub energy: Comparison,
    /// L_Recons of the optimum.
    pub recons: Real,
    /// The optimum's farthest VAP from τ̄'s path over that path's extent
    /// ([`crate::near::reach`]).
    pub reach: Real,
    /// The terms at the start (the encoding of τ̄).
    pub start: Terms,
    /// The terms at the optimum.
    pub terms: Terms,
    /// L-BFGS iterations.
    pub iterations: usize,
    /// Objective evaluations.
    pub evaluations: usize,
    /// Whether a tolerance was met (not the budget, a cancel or a failed line search).
    pub converged: bool,
    /// Why the optimiser stopped.
    pub stop: Stop,
}

/// One set of demonstrations, prepared for eq. 13: the common basis and grid, the clones, the
/// targets and the start. Build once, then [`SetProblem::optimize`] (or evaluate).
#[derive(Debug, Clone)]
pub struct SetProblem {
    basis: Basis,
    delta_searched: bool,
    grid: Vec<Real>,
    alpha: Real,
    beta: Real,
    max_iterations: usize,
    temperature: Real,
    min_speed: Real,
    /// Samples in the smooth max: those of the start at or above `min_speed` × its median
    /// speed, fixed for the run so the objective stays one smooth function.
    mask: Vec<bool>,
    source: Vec<Real>,
    sink: Vec<Real>,
    clones: Vec<Cloned>,
    /// A(t) as m × (n+1), and its transpose; the same for A′, A″ and the differences
    /// A(t_{j+1}) − A(t_j) ((m−1) × (n+1)).
    v: DMatrix<Real>,
    vt: DMatrix<Real>,
    d1: DMatrix<Real>,
    d1t: DMatrix<Real>,
    d2: DMatrix<Real>,
    d2t: DMatrix<Real>,
    diff: DMatrix<Real>,
    difft: DMatrix<Real>,
    /// τ̄ − σ, d × m.
    target: DMatrix<Real>,
    /// (1/N) Σ ‖τᵢ − τ̄‖².
    spread: Real,
    /// Start points − σ, d × (n+1) (endpoint columns 0 and ζ − σ).
    start: DMatrix<Real>,
    /// The sink − σ (the fixed last column in the shifted frame).
    sink_shifted: Vec<Real>,
    /// max(‖τ̄ − σ‖_∞) (> 0): the length scale of the tolerances.
    extent: Real,
    demo_max_curvature: Option<Vec<Real>>,
    demo_energy: Vec<Real>,
}

impl SetProblem {
    /// Prepares the set (module docs, "The pipeline").
    ///
    /// Errors: an empty set, members of different d, a non-finite or negative α or β, α > 0
    /// with d = 1 ([`CoreError::CurvatureNeedsTwoDims`]), a member with fewer samples than
    /// n + 1, a common grid of fewer than n + 1 samples, a source or sink of the wrong size,
    /// and a start whose curvature is infinite while α > 0.
    pub fn new(demos: &[Demonstration], opts: &OptimizeOptions) -> Result<Self> {
        let Some(first) = demos.first() else {
            return Err(CoreError::SizeMismatch {
                what: "demonstrations in the set (at least one)",
                expected: 1,
                got: 0,
            });
        };
        let d = first.dim_count();
        if let Some(other) = demos.iter().find(|x| x.dim_count() != d) {
            return Err(CoreError::SizeMismatch {
                what: "dims of a demonstration vs the set's first",
                expected: d,
                got: other.dim_count(),
            });
        }
        check_weight("alpha", opts.alpha)?;
        check_weight("beta", opts.beta)?;
        if !(opts.sharpness.is_finite() && opts.sharpness > 0.0) {
            return Err(CoreError::InvalidParameter {
                what: "sharpness",
                rule: "positive and finite",
                value: opts.sharpness,
            });
        }
        if !(0.0..=1.0).contains(&opts.min_speed) {
            return Err(CoreError::InvalidParameter {
                what: "min_speed",
                rule: "in [0, 1] (a fraction of the median speed)",
                value: opts.min_speed,
            });
        }
        if opts.alpha > 0.0 && d < 2 {
            return Err(CoreError::CurvatureNeedsTwoDims(d));
        }
        let n = opts.order;
        let m = opts.samples.unwrap_or_else(|| {
            demos
                .iter()
                .map(Demonstration::sample_count)
                .max()
                .unwrap_or(0)
        });
        if m < n + 1 || m < 2 {
            return Err(CoreError::TooFewSamples {
                order: n,
                needed: (n + 1).max(2),
                samples: m,
            });
        }
        let grid = uniform_grid(m);
        let resampled: Vec<DMatrix<Real>> = demos
            .iter()
            .map(|x| resample(&x.t_norm(), x.positions(), &grid))
            .collect();
        let mut encoder = Encoder::new();
        let (basis, delta_searched) = match opts.basis {
            SetBasis::Bernstein => (Basis::bernstein(n)?, false),
            SetBasis::NBernstein { delta: Some(delta) } => (Basis::nbernstein(n, delta)?, false),
            SetBasis::NBernstein { delta: None } => {
                let mean = mean_of(&resampled);
                let found = AutoDelta::new(n).search(&mut encoder, &grid, &mean)?;
                (Basis::nbernstein(n, found.delta)?, true)
            }
        };
        let near = NearOptions::with_reach(opts.reach);
        let encodings: Vec<DMatrix<Real>> = demos
            .iter()
            .map(|x| match opts.fit {
                Fit::Free => encoder
                    .encode(&basis, Endpoints::Pinned, &x.t_norm(), x.positions())
                    .map(|e| e.points().clone()),
                Fit::Near => {
                    encode_near(x, &basis, Endpoints::Pinned, &near).map(|e| e.points().clone())
                }
            })
            .collect::<Result<_>>()?;
        let extents: Vec<Real> = resampled.iter().map(crate::near::extent).collect();
        let (mean_source, mean_sink) = mean_endpoints(&encodings)?;
        let source = opts.source.clone().unwrap_or(mean_source);
        let sink = opts.sink.clone().unwrap_or(mean_sink);
        if source.len() != d || sink.len() != d {
            return Err(CoreError::SizeMismatch {
                what: "common source and sink vs dims",
                expected: d,
                got: if source.len() == d {
                    sink.len()
                } else {
                    source.len()
                },
            });
        }
        if let Some((index, &value)) = sink.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(CoreError::NonFinite {
                what: "common sink",
                index,
                value,
            });
        }
        let clones = clone_set_in(
            &encodings,
            &source,
            &sink,
            opts.clone_method,
            Some(&extents),
        )?;

        let vals = basis.eval_with_derivatives(&grid)?;
        let v = vals.values;
        let d1 = vals
            .d1
            .ok_or(CoreError::Numerical("missing first derivative"))?;
        let d2 = vals
            .d2
            .ok_or(CoreError::Numerical("missing second derivative"))?;
        let k = n + 1;
        let diff = DMatrix::from_fn(m - 1, k, |j, i| v[(j + 1, i)] - v[(j, i)]);
        let vt = v.transpose();

        // τᵢ − σ: the resampled raw samples moved as the clone moved the points.
        let sink_shifted: Vec<Real> = (0..d).map(|c| sink[c] - source[c]).collect();
        let targets: Vec<DMatrix<Real>> = resampled
            .iter()
            .zip(&encodings)
            .zip(&clones)
            .map(|((raw, p), cl)| {
                let mut tau = raw + (&cl.points - p) * &vt;
                for c in 0..d {
                    for j in 0..m {
                        tau[(c, j)] -= source[c];
                    }
                    tau[(c, 0)] = 0.0;
                    tau[(c, m - 1)] = sink_shifted[c];
                }
                tau
            })
            .collect();
        let mut target = mean_of(&targets);
        for c in 0..d {
            target[(c, 0)] = 0.0;
            target[(c, m - 1)] = sink_shifted[c];
        }
        let spread = targets
            .iter()
            .map(|tau| (tau - &target).norm_squared())
            .sum::<Real>()
            / targets.len() as Real;
        if !(spread.is_finite() && target.iter().all(|x| x.is_finite())) {
            return Err(CoreError::Numerical(
                "positions are too large to optimise (differences overflow f64)",
            ));
        }
        let extent = target.amax().max(Real::MIN_POSITIVE);
        let mut start = match opts.fit {
            Fit::Free => encoder
                .encode(&basis, Endpoints::Pinned, &grid, &target)?
                .points()
                .clone(),
            Fit::Near => {
                // The near fit is translation invariant: fitting τ̄ − σ is fitting τ̄, shifted.
                let dims = (0..d).map(|c| format!("d{c}")).collect();
                let mean = Demonstration::new("mean", dims, grid.clone(), target.clone())?;
                encode_near(&mean, &basis, Endpoints::Pinned, &near)?
                    .points()
                    .clone()
            }
        };
        for c in 0..d {
            start[(c, 0)] = 0.0;
            start[(c, n)] = sink_shifted[c];
        }

        let mut problem = Self {
            basis,
            delta_searched,
            grid,
            alpha: opts.alpha,
            beta: opts.beta,
            max_iterations: opts.max_iterations,
            temperature: 1.0,
            min_speed: opts.min_speed,
            mask: vec![true; m],
            source,
            sink,
            clones,
            d1t: d1.transpose(),
            d2t: d2.transpose(),
            difft: diff.transpose(),
            v,
            vt,
            d1,
            d2,
            diff,
            target,
            spread,
            start,
            sink_shifted,
            extent,
            demo_max_curvature: None,
            demo_energy: Vec::new(),
        };
        let shifted_clones: Vec<DMatrix<Real>> = problem
            .clones
            .iter()
            .map(|c| problem.shift(&c.points))
            .collect();
        problem.demo_energy = shifted_clones.iter().map(|p| problem.energy(p)).collect();
        if d >= 2 {
            problem.demo_max_curvature = Some(
                shifted_clones
                    .iter()
                    .map(|p| problem.max_kappa(p))
                    .collect(),
            );
            problem.mask = problem.speed_mask(&(&problem.start * &problem.d1t));
            let start_max = problem.max_kappa(&problem.start);
            if start_max.is_infinite() && problem.alpha > 0.0 {
                return Err(CoreError::MeanStopsAndTurns);
            }
            problem.temperature = if start_max > 0.0 && start_max.is_finite() {
                start_max / opts.sharpness
            } else {
                1.0 / (opts.sharpness * problem.extent)
            };
        }
        Ok(problem)
    }

    /// The common basis (with δ).
    pub fn basis(&self) -> &Basis {
        &self.basis
    }

    /// Whether δ was searched (on the mean of the resampled demonstrations).
    pub fn delta_searched(&self) -> bool {
        self.delta_searched
    }

    /// The iteration budget ([`OptimizeOptions::max_iterations`]).
    pub fn max_iterations(&self) -> usize {
        self.max_iterations
    }

    /// The common grid of normalised time (m values, 0 and 1 exactly at the ends).
    pub fn grid(&self) -> &[Real] {
        &self.grid
    }

    /// The common source σ.
    pub fn source(&self) -> &[Real] {
        &self.source
    }

    /// The common sink ζ.
    pub fn sink(&self) -> &[Real] {
        &self.sink
    }

    /// The members' encodings cloned to σ and ζ.
    pub fn clones(&self) -> &[Cloned] {
        &self.clones
    }

    /// τ̄, the mean of the cloned demonstrations on the grid, d × m.
    pub fn target(&self) -> DMatrix<Real> {
        self.unshift(&self.target)
    }

    /// The start: the pinned least-squares encoding of τ̄, d × (n+1).
    pub fn start(&self) -> DMatrix<Real> {
        self.unshift(&self.start)
    }

    /// The temperature T of the smooth max, in 1/unit.
    pub fn temperature(&self) -> Real {
        self.temperature
    }

    /// Each member's max κ (cloned encoding, on the grid); `None` for d = 1.
    pub fn demo_max_curvature(&self) -> Option<&[Real]> {
        self.demo_max_curvature.as_deref()
    }

    /// Each member's L_Energy (cloned encoding, on the grid).
    pub fn demo_energy(&self) -> &[Real] {
        &self.demo_energy
    }

    /// The terms and gradients at `points` (d × (n+1)); its first and last columns are ignored
    /// (σ and ζ are fixed).
    pub fn evaluate(&self, points: &DMatrix<Real>) -> Result<Evaluation> {
        let p = self.shifted_input(points)?;
        let (terms, gradients) = self.eval(&p, true);
        let gradients = gradients.ok_or(CoreError::Numerical("missing gradients"))?;
        Ok(Evaluation { terms, gradients })
    }

    /// Optimises from the start ([`SetProblem::start`]); `progress` may stop the run.
    pub fn optimize(
        &self,
        progress: impl FnMut(&Progress) -> ControlFlow<()>,
    ) -> Result<Optimized> {
        self.optimize_from(&self.start(), progress)
    }

    /// Optimises from given points (d × (n+1); the endpoint columns are ignored).
    pub fn optimize_from(
        &self,
        start: &DMatrix<Real>,
        progress: impl FnMut(&Progress) -> ControlFlow<()>,
    ) -> Result<Optimized> {
        let mut run = self.start_run(start)?;
        run.advance(self, progress);
        run.result(self)
    }

    /// A run from given points that goes in pieces ([`OptimizeRun::advance`]); every piece of
    /// it must be given this problem.
    pub fn start_run(&self, start: &DMatrix<Real>) -> Result<OptimizeRun> {
        let p0 = self.shifted_input(start)?;
        let start_terms = self.eval(&p0, false).0;
        let f0 = start_terms.objective - self.spread;
        let settings = LbfgsSettings {
            max_iterations: self.max_iterations,
            max_evaluations: self.max_iterations.saturating_mul(4).saturating_add(20),
            f_tol: 1e-13,
            g_tol: 1e-9 * f0.max(Real::MIN_POSITIVE) / self.extent,
            first_step: 0.01 * self.extent,
            ..LbfgsSettings::default()
        };
        Ok(OptimizeRun {
            lbfgs: Lbfgs::new(inner(&p0).to_vec(), settings),
            scratch: p0.clone(),
            p0,
            start: start_terms,
        })
    }

    /// Terms (and gradients if asked) at shifted points p (d × (n+1)).
    fn eval(&self, p: &DMatrix<Real>, gradients: bool) -> (Terms, Option<Gradients>) {
        let (d, k) = p.shape();
        let resid = p * &self.vt - &self.target;
        let recons = resid.norm_squared() + self.spread;
        let steps = p * &self.difft;
        let energy = 0.5 * steps.norm_squared();
        let curv = (d >= 2).then(|| self.curvature_parts(p, gradients && self.alpha > 0.0));
        let max_curvature = curv.as_ref().map(|c| c.max);
        let curvature_smooth = match &curv {
            Some(c) if self.alpha > 0.0 => c.smooth,
            _ => 0.0,
        };
        let objective = recons + self.alpha * curvature_smooth + self.beta * energy;
        let terms = Terms {
            recons,
            energy,
            curvature_smooth,
            max_curvature,
            objective: if objective.is_nan() {
                Real::INFINITY
            } else {
                objective
            },
        };
        if !gradients {
            return (terms, None);
        }
        let mut g_recons = (resid * &self.v) * 2.0;
        let mut g_energy = steps * &self.diff;
        let mut g_curv = match curv.and_then(|c| c.gradient) {
            Some(g) => g,
            None => DMatrix::zeros(d, k),
        };
        for g in [&mut g_recons, &mut g_energy, &mut g_curv] {
            g.column_mut(0).fill(0.0);
            g.column_mut(k - 1).fill(0.0);
        }
        let objective = &g_recons + &g_curv * self.alpha + &g_energy * self.beta;
        (
            terms,
            Some(Gradients {
                recons: g_recons,
                energy: g_energy,
                curvature: g_curv,
                objective,
            }),
        )
    }

    /// max κ on the grid at shifted points, over the samples the speed rule keeps.
    fn max_kappa(&self, p: &DMatrix<Real>) -> Real {
        let (v, a) = (p * &self.d1t, p * &self.d2t);
        let mask = self.speed_mask(&v);
        (0..v.ncols())
            .filter(|&j| mask[j])
            .map(|j| kappa_and_gradient(v.column(j).as_slice(), a.column(j).as_slice(), None))
            .fold(0.0, Real::max)
    }

    /// Which samples of a curve with velocities `v` (d × m) count for max κ: those at or above
    /// `min_speed` × the median speed (all when `min_speed` is 0; at least half otherwise).
    fn speed_mask(&self, v: &DMatrix<Real>) -> Vec<bool> {
        if self.min_speed <= 0.0 {
            return vec![true; v.ncols()];
        }
        let speeds: Vec<Real> = v.column_iter().map(|c| c.norm()).collect();
        let mut sorted = speeds.clone();
        let mid = sorted.len() / 2;
        sorted.select_nth_unstable_by(mid, Real::total_cmp);
        let floor = self.min_speed * sorted[mid];
        speeds.iter().map(|&s| s >= floor).collect()
    }

    fn energy(&self, p: &DMatrix<Real>) -> Real {
        0.5 * (p * &self.difft).norm_squared()
    }

    /// The max, the smooth max and (if asked) its gradient.
    fn curvature_parts(&self, p: &DMatrix<Real>, gradient: bool) -> CurvatureParts {
        let (v, a) = (p * &self.d1t, p * &self.d2t);
        let (d, m) = v.shape();
        let mut kappa = vec![0.0; m];
        let (mut gv, mut ga) = if gradient {
            (DMatrix::zeros(d, m), DMatrix::zeros(d, m))
        } else {
            (DMatrix::zeros(0, 0), DMatrix::zeros(0, 0))
        };
        let mut gvj = vec![0.0; d];
        let mut gaj = vec![0.0; d];
        for (j, kj) in kappa.iter_mut().enumerate() {
            let grads = gradient.then_some((&mut gvj[..], &mut gaj[..]));
            *kj = kappa_and_gradient(v.column(j).as_slice(), a.column(j).as_slice(), grads);
            if gradient {
                gv.column_mut(j).copy_from_slice(&gvj);
                ga.column_mut(j).copy_from_slice(&gaj);
            }
        }
        // The true max under the speed rule of this curve (what is reported) …
        let own = self.speed_mask(&v);
        let fold_max = |mask: &[bool]| {
            kappa
                .iter()
                .zip(mask)
                .filter(|(_, keep)| **keep)
                .fold(0.0, |m: Real, (k, _)| m.max(*k))
        };
        let max = fold_max(&own);
        // … and the smooth max over the run's fixed samples (what is optimised).
        let top = fold_max(&self.mask);
        if !top.is_finite() {
            return CurvatureParts {
                max,
                smooth: Real::INFINITY,
                gradient: gradient.then(|| DMatrix::zeros(d, p.ncols())),
            };
        }
        let t = self.temperature;
        let mut sum = 0.0;
        for (k, keep) in kappa.iter_mut().zip(&self.mask) {
            // Reuse the buffer for the softmax weights.
            *k = if *keep { ((*k - top) / t).exp() } else { 0.0 };
            sum += *k;
        }
        let smooth = top + t * sum.ln();
        let gradient = gradient.then(|| {
            for (j, w) in kappa.iter().enumerate() {
                let w = w / sum;
                for c in 0..d {
                    gv[(c, j)] *= w;
                    ga[(c, j)] *= w;
                }
            }
            gv * &self.d1 + ga * &self.d2
        });
        CurvatureParts {
            max,
            smooth,
            gradient,
        }
    }

    /// Points − σ (every column).
    fn shift(&self, points: &DMatrix<Real>) -> DMatrix<Real> {
        let mut p = points.clone();
        for c in 0..p.nrows() {
            for i in 0..p.ncols() {
                p[(c, i)] -= self.source[c];
            }
        }
        p
    }

    /// Checked input points, shifted, with the fixed endpoints put in.
    fn shifted_input(&self, points: &DMatrix<Real>) -> Result<DMatrix<Real>> {
        if points.shape() != self.start.shape() {
            return Err(CoreError::SizeMismatch {
                what: "points vs the set's (d × (n+1)) entries",
                expected: self.start.len(),
                got: points.len(),
            });
        }
        if let Some((index, &value)) = points.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(CoreError::NonFinite {
                what: "point",
                index,
                value,
            });
        }
        let mut p = self.shift(points);
        let n = p.ncols() - 1;
        for c in 0..p.nrows() {
            p[(c, 0)] = 0.0;
            p[(c, n)] = self.sink_shifted[c];
        }
        Ok(p)
    }

    /// Shifted points (or samples) back to σ's frame, with σ and ζ exact in the first and last
    /// columns.
    fn unshift(&self, p: &DMatrix<Real>) -> DMatrix<Real> {
        let mut out = self.unshift_samples(p);
        let n = out.ncols() - 1;
        for c in 0..out.nrows() {
            out[(c, 0)] = self.source[c];
            out[(c, n)] = self.sink[c];
        }
        out
    }

    fn unshift_samples(&self, p: &DMatrix<Real>) -> DMatrix<Real> {
        let mut out = p.clone();
        for c in 0..out.nrows() {
            for i in 0..out.ncols() {
                out[(c, i)] += self.source[c];
            }
        }
        out
    }
}

/// An optimisation in pieces ([`SetProblem::start_run`]): each [`OptimizeRun::advance`] goes
/// on until its progress callback breaks or the run ends, keeping L-BFGS's curvature memory, so
/// the pieces together take exactly the steps of one [`SetProblem::optimize_from`]. The editor
/// runs one piece per frame.
#[derive(Debug, Clone)]
pub struct OptimizeRun {
    lbfgs: Lbfgs,
    /// Shifted start points (the endpoint columns stay as they are).
    p0: DMatrix<Real>,
    /// Shifted points of the objective's last evaluation.
    scratch: DMatrix<Real>,
    start: Terms,
}

impl OptimizeRun {
    /// Runs until `progress` breaks (`false`: call again to go on) or the run ends (`true`).
    /// `progress` sees the iterations of the whole run, once at the very start (iteration 0).
    pub fn advance(
        &mut self,
        problem: &SetProblem,
        mut progress: impl FnMut(&Progress) -> ControlFlow<()>,
    ) -> bool {
        // L-BFGS sees the objective less its lower bound, the spread (1/N)Σ‖τᵢ − τ̄‖² (the other
        // parts are ≥ 0): its relative tests then measure what can still be gained, not a
        // constant.
        let spread = problem.spread;
        let max_iterations = problem.max_iterations;
        let p = &mut self.scratch;
        let fg = |x: &[Real], g: &mut [Real]| -> Real {
            set_inner(p, x);
            let (terms, grads) = problem.eval(p, true);
            match grads {
                Some(gr) => g.copy_from_slice(inner(&gr.objective)),
                None => g.fill(0.0),
            }
            terms.objective - spread
        };
        self.lbfgs.run(fg, |it| {
            progress(&Progress {
                iteration: it.iteration,
                max_iterations,
                evaluations: it.evaluations,
                objective: it.f + spread,
            })
        });
        self.lbfgs.finished().is_some()
    }

    /// Iterations so far.
    pub fn iterations(&self) -> usize {
        self.lbfgs.iterations()
    }

    /// Whether it has ended.
    pub fn finished(&self) -> bool {
        self.lbfgs.finished().is_some()
    }

    /// The terms at the start.
    pub fn start(&self) -> Terms {
        self.start
    }

    /// The best points so far as an [`Optimized`] (its `stop` is [`Stop::Cancelled`] while
    /// the run can go on).
    ///
    /// Errors: the start's objective was not finite (infinite curvature), the points overflow
    /// f64, or `problem` is not the one the run was started on (different sizes).
    pub fn result(&self, problem: &SetProblem) -> Result<Optimized> {
        let stop = self.lbfgs.finished().unwrap_or(Stop::Cancelled);
        if stop == Stop::NonFiniteStart {
            return Err(CoreError::Numerical(
                "the objective is not finite at the start (infinite curvature)",
            ));
        }
        if self.p0.shape() != problem.start.shape() {
            return Err(CoreError::Numerical(
                "the run was started on another problem (sizes differ)",
            ));
        }
        let mut best = self.p0.clone();
        set_inner(&mut best, self.lbfgs.x());
        let terms = problem.eval(&best, false).0;
        let points = problem.unshift(&best);
        if !points.iter().all(|x| x.is_finite()) {
            return Err(CoreError::Numerical("optimised points overflow f64"));
        }
        let decoded = &best * &problem.vt;
        let error = ErrorMeasures::of(&(decoded - &problem.target));
        let reach = crate::near::reach(&best, &problem.target);
        let encoding =
            Encoding::from_points(problem.basis.clone(), Endpoints::Pinned, points, error)?;
        let mean = |v: &[Real]| v.iter().sum::<Real>() / v.len().max(1) as Real;
        let max_curvature = match (&problem.demo_max_curvature, terms.max_curvature) {
            (Some(demos), Some(opt)) => Some(Comparison::new(mean(demos), opt)),
            _ => None,
        };
        Ok(Optimized {
            encoding,
            max_curvature,
            energy: Comparison::new(mean(&problem.demo_energy), terms.energy),
            recons: terms.recons,
            reach,
            start: self.start,
            terms,
            iterations: self.lbfgs.iterations(),
            evaluations: self.lbfgs.evaluations(),
            converged: stop.converged(),
            stop,
        })
    }
}

/// Prepares the set and optimises it without a progress callback.
///
/// ```
/// # use vap_core::{Demonstration, optimize::{optimize, OptimizeOptions, SetBasis}};
/// # use nalgebra::DMatrix;
/// // Three noisy quarter circles.
/// let demos: Vec<Demonstration> = (0..3).map(|k| {
///     let f = DMatrix::from_fn(2, 200, |c, j| {
///         let a = 1.5 * j as f64 / 199.0;
///         let r = 10.0 + k as f64 + 0.3 * (7.0 * a + k as f64).sin();
///         if c == 0 { r * a.cos() } else { r * a.sin() }
///     });
///     Demonstration::uniform(format!("demo {k}"), vec!["x".into(), "y".into()], 100.0, f)
/// }).collect::<Result<_, _>>()?;
/// let opts = OptimizeOptions { order: 10, basis: SetBasis::Bernstein, ..Default::default() };
/// let out = optimize(&demos, &opts)?;
/// assert!(out.energy.optimized < out.energy.demos_mean);
/// assert!(out.terms.objective <= out.start.objective);
/// # Ok::<(), vap_core::CoreError>(())
/// ```
pub fn optimize(demos: &[Demonstration], opts: &OptimizeOptions) -> Result<Optimized> {
    SetProblem::new(demos, opts)?.optimize(|_| ControlFlow::Continue(()))
}

struct CurvatureParts {
    max: Real,
    smooth: Real,
    gradient: Option<DMatrix<Real>>,
}

/// κ at one sample from v = F′ and a = F″ (d values each), and optionally ∂κ/∂v, ∂κ/∂a
/// (module docs). κ = 0 at rest, +∞ at a cusp (zero speed, non-zero acceleration); the
/// gradient is 0 there and where κ = 0.
fn kappa_and_gradient(v: &[Real], a: &[Real], grads: Option<(&mut [Real], &mut [Real])>) -> Real {
    let speed = v.iter().map(|x| x * x).sum::<Real>().sqrt();
    let zero = |grads: Option<(&mut [Real], &mut [Real])>| {
        if let Some((gv, ga)) = grads {
            gv.fill(0.0);
            ga.fill(0.0);
        }
    };
    if speed == 0.0 || !speed.is_finite() {
        zero(grads);
        let acc = a.iter().any(|x| *x != 0.0);
        return if acc { Real::INFINITY } else { 0.0 };
    }
    let inv = 1.0 / speed;
    let along: Real = v.iter().zip(a).map(|(vi, ai)| vi * inv * ai).sum();
    // aₙ = a − (û·a)û, accumulated directly (more accurate than ‖a‖² − (û·a)²).
    let normal_sq: Real = v
        .iter()
        .zip(a)
        .map(|(vi, ai)| {
            let x = ai - along * vi * inv;
            x * x
        })
        .sum();
    let normal = normal_sq.sqrt();
    let kappa = normal * inv * inv;
    if let Some((gv, ga)) = grads {
        if normal > 0.0 && kappa.is_finite() {
            let inv3 = inv * inv * inv;
            for c in 0..v.len() {
                let u = v[c] * inv;
                let nh = (a[c] - along * u) / normal;
                ga[c] = nh * inv * inv;
                gv[c] = -(along * nh + 2.0 * normal * u) * inv3;
            }
        } else {
            gv.fill(0.0);
            ga.fill(0.0);
        }
    }
    kappa
}

fn check_weight(what: &'static str, value: Real) -> Result<()> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(CoreError::InvalidParameter {
            what,
            rule: "finite and non-negative",
            value,
        })
    }
}

/// The inner columns 1 … n−1 of a d × (n+1) column-major matrix, as one slice.
fn inner(p: &DMatrix<Real>) -> &[Real] {
    let d = p.nrows();
    let k = p.ncols();
    &p.as_slice()[d..d * (k - 1)]
}

fn set_inner(p: &mut DMatrix<Real>, x: &[Real]) {
    let d = p.nrows();
    p.as_mut_slice()[d..d + x.len()].copy_from_slice(x);
}

/// The mean of equally sized matrices (at least one).
fn mean_of(ms: &[DMatrix<Real>]) -> DMatrix<Real> {
    let mut sum = ms[0].clone();
    for m in &ms[1..] {
        sum += m;
    }
    sum / ms.len() as Real
}

/// Samples `f` (d × m, at strictly increasing `t` from 0 to 1) at `grid` ⊂ [0, 1] by linear
/// interpolation.
fn resample(t: &[Real], f: &DMatrix<Real>, grid: &[Real]) -> DMatrix<Real> {
    let (d, m) = f.shape();
    let mut out = DMatrix::zeros(d, grid.len());
    let mut seg = 0;
    for (j, &g) in grid.iter().enumerate() {
        while seg + 2 < m && t[seg + 1] < g {
            seg += 1;
        }
        let (t0, t1) = (t[seg], t[seg + 1]);
        let w = if t1 > t0 {
            ((g - t0) / (t1 - t0)).clamp(0.0, 1.0)
        } else {
            0.0
        };
        for c in 0..d {
            let (a, b) = (f[(c, seg)], f[(c, seg + 1)]);
            // w = 1 takes the sample itself (a + (b − a) may round).
            out[(c, j)] = if w >= 1.0 { b } else { a + w * (b - a) };
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn resample_is_exact_on_the_same_grid_and_linear_between() {
        let t = [0.0, 0.25, 0.5, 1.0];
        let f = DMatrix::from_row_slice(1, 4, &[0.0, 1.0, 3.0, 5.0]);
        let same = resample(&t, &f, &t);
        assert_eq!(same, f);
        let r = resample(&t, &f, &[0.0, 0.125, 0.75, 1.0]);
        assert_eq!(r.as_slice(), &[0.0, 0.5, 4.0, 5.0]);
    }

    #[test]
    fn kappa_gradient_matches_finite_differences() {
        let v = [1.3, -0.4, 0.7];
        let a = [0.2, 2.1, -1.1];
        let (mut gv, mut ga) = ([0.0; 3], [0.0; 3]);
        let k = kappa_and_gradient(&v, &a, Some((&mut gv, &mut ga)));
        assert!(k > 0.0);
        let h = 1e-6;
        for c in 0..3 {
            let bump = |x: &[Real; 3], s: Real| {
                let mut y = *x;
                y[c] += s;
                y
            };
            let fd_v = (kappa_and_gradient(&bump(&v, h), &a, None)
                - kappa_and_gradient(&bump(&v, -h), &a, None))
                / (2.0 * h);
            let fd_a = (kappa_and_gradient(&v, &bump(&a, h), None)
                - kappa_and_gradient(&v, &bump(&a, -h), None))
                / (2.0 * h);
            assert!((fd_v - gv[c]).abs() < 1e-7, "dv {c}: {fd_v} vs {}", gv[c]);
            assert!((fd_a - ga[c]).abs() < 1e-7, "da {c}: {fd_a} vs {}", ga[c]);
        }
        // A circle of radius 2: κ = 1/2; rest and cusp.
        assert!((kappa_and_gradient(&[0.0, 2.0], &[-2.0, 0.0], None) - 0.5).abs() < 1e-15);
        assert_eq!(kappa_and_gradient(&[0.0, 0.0], &[0.0, 0.0], None), 0.0);
        assert_eq!(
            kappa_and_gradient(&[0.0, 0.0], &[1.0, 0.0], None),
            Real::INFINITY
        );
    }

    #[test]
    fn comparison_handles_zero_and_infinite_means() {
        assert_eq!(Comparison::new(4.0, 1.0).reduction_pct, 75.0);
        assert_eq!(Comparison::new(0.0, 0.0).reduction_pct, 0.0);
        assert_eq!(Comparison::new(Real::INFINITY, 1.0).reduction_pct, 100.0);
    }
}
