//! The DMP baseline (docs/method.md §6, eq. 21): a discrete Dynamic Movement Primitive for every
//! dimension of a demonstration, fitted to it and rolled out again.
//!
//! Everything runs in phase time s = t ∈ [0, 1] (′ = d/ds). A movement of T seconds has the
//! real-time derivatives ẏ = y′/T and ÿ = y″/T²; the path as a function of s does not depend
//! on T. Per dimension c:
//!
//! y″ = α_y(β_y(g − y) − y′) + f(x),  x′ = −α_x·x  (so x(s) = e^{−α_x s}),
//!
//! f(x) = (Σ_k ψ_k(x)·w_k / Σ_k ψ_k(x)) · x · (g − y₀),  ψ_k(x) = exp(−h_k(x − c_k)²).
//!
//! # Basis
//!
//! The K centres sit at equally spaced *times* t_k = k/(K − 1) (t₀ = 0 when K = 1), so
//! c_k = e^{−α_x t_k}: c₀ = 1, c_{K−1} = e^{−α_x}. The width h_k makes ψ_k equal to `overlap`
//! (0.8) at the next centre in time, h_k = ln(1/overlap)/(c_k − c_{k+1})²; the last one uses the
//! gap to the previous centre. Because the centres crowd together as x decays, ψ_k is a little
//! below `overlap` at its earlier neighbour (0.70 for K = 20 at the defaults). The gaps are
//! c_k − c_{k+1} = −c_k·expm1(−α_x/(K − 1)), without cancellation. The normalised values
//! ψ_k/Σψ are evaluated in log space (a softmax of −h_k(x − c_k)²), so they are finite and sum
//! to one even where every ψ_k underflows.
//!
//! # Fit
//!
//! The target forcing term is f*(s_j) = y″_j − α_y(β_y(g − y_j) − y′_j), with y′ and y″ from
//! the demonstration's own samples: second-order finite differences on the real timestamps
//! ([`crate::geometry::finite_differences`]: central inside, one-sided three-point at the two
//! ends; a two-sample demonstration has a constant velocity and no acceleration), scaled to
//! phase time by T and T². Dividing by x·(g − y₀) leaves a linear least-squares problem in w
//! whose m × K design matrix Φ_jk = x_j·ψ_k(x_j)/Σψ(x_j) is the same for every dimension: one
//! Householder QR ([`crate::linalg`]) solves all d at once, never the normal equations.
//!
//! That is [`DmpFit::Acceleration`], the classical fit. [`DmpFit::Trajectory`] keeps the same
//! DMP (K, gains, centres, widths, start, goal, start velocity, rollout) and fits the weights
//! to what matters for a comparison of encodings: the rolled-out *positions* against the
//! samples. For a fixed start, goal and start velocity the system is linear in (y − y₀, y′)
//! with the forcing term as input, and so is each RK4 step, so the rollout is affine in the
//! weights: y_c(t_j) = y⁰_c(t_j) + s_c Σ_k R_k(t_j) w_ck, with y⁰ the rollout with zero weights,
//! s_c = g_c − y₀_c (1 for a closed dim) and R_k the rollout of the forcing term φ_k alone from
//! rest at 0 with g = y₀ — the same for every dim, and taken with the very steps of the real
//! rollout, so the relation holds to rounding. The m × K response matrix [R_k(t_j)] is then
//! solved against the samples less y⁰ by the same Householder QR (one factorisation, d
//! right-hand sides). It minimises the rollout error over all weights, so it is never worse
//! than the acceleration fit on the demonstration it was fitted to; it reproduces a
//! trajectory that a DMP of the same settings and start velocity generated.
//!
//! # Closed shapes
//!
//! Where |g − y₀| ≤ `closed_tolerance` × (max − min of that dimension over the demonstration)
//! (default 1 %, and always where the dimension is constant), the factor (g − y₀) would blow
//! the weights up and make goal changes meaningless: that dimension is fitted and rolled out
//! with f = x·Σψ_k w_k/Σψ_k instead, and [`Dmp::unscaled_dims`] lists it. The tolerance is
//! relative to the dimension's own extent, so the choice is invariant under scaling the data.
//!
//! # Rollout
//!
//! Classical RK4 on (y − y₀, y′) from the start position and start velocity (the demo's own,
//! by default), with x(s) = e^{−α_x s} evaluated exactly rather than integrated. The steps land
//! on every requested time, so positions compare with the samples like for like; between two
//! requested times the step is at most min(1/200, 1/(8K), 1/(4ρ)) with
//! ρ = α_y + sqrt(α_yβ_y) + α_x (a bound on the system's rates), at least one step per
//! interval. At the defaults and 201 samples or more that is one step per sample; on a
//! two-stroke test shape its positions are within 1e-9 of the extent of those with 32 steps per
//! sample (measured 5e-10). Integrating y − y₀ rather than y keeps large offsets (1e9) from
//! eating digits.

use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

use crate::encode::{Decoded, ErrorMeasures};
use crate::linalg::{LsWorkspace, solve_least_squares_combined};
use crate::{CoreError, Demonstration, Real, Result};

/// The most weights (basis functions per dimension) a DMP may have; it bounds memory (m × K).
pub const MAX_WEIGHTS: usize = 1000;

/// The most RK4 steps per requested interval [`RolloutOptions::substeps`] may ask for.
pub const MAX_SUBSTEPS: usize = 10_000;

/// The settings of a DMP: the number of weights K and the gains.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DmpParams {
    /// K, the number of basis functions (weights) per dimension, 1 to [`MAX_WEIGHTS`].
    pub weights: usize,
    /// α_y > 0, the spring-damper's damping gain (default 25), at most 1e4.
    pub alpha_y: Real,
    /// β_y > 0, the stiffness gain relative to α_y (default α_y/4: critically damped), at
    /// most 1e4.
    pub beta_y: Real,
    /// α_x, the phase decay in [1e-3, 700] (default −ln 0.01 ≈ 4.605: x(1) = 0.01).
    pub alpha_x: Real,
    /// ψ_k's value at the next centre, in (0, 1) (default 0.8).
    pub overlap: Real,
    /// A dimension is *closed* (its forcing term not scaled by g − y₀) where
    /// |g − y₀| ≤ `closed_tolerance` × its extent; in [0, 1) (default 0.01).
    pub closed_tolerance: Real,
}

impl DmpParams {
    /// docs/method.md §6's defaults with K weights: α_y = 25, β_y = α_y/4, α_x = −ln 0.01, overlap 0.8,
    /// closed tolerance 1 %.
    pub fn new(weights: usize) -> Self {
        let alpha_y = 25.0;
        Self {
            weights,
            alpha_y,
            beta_y: alpha_y / 4.0,
            alpha_x: -(0.01 as Real).ln(),
            overlap: 0.8,
            closed_tolerance: 0.01,
        }
    }

    /// Checks every field against its documented range.
    pub fn validate(&self) -> Result<()> {
        if !(1..=MAX_WEIGHTS).contains(&self.weights) {
            return Err(CoreError::DmpWeightsOutOfRange {
                weights: self.weights,
                max: MAX_WEIGHTS,
            });
        }
        let check = |name, allowed, value: Real, ok: bool| {
            if value.is_finite() && ok {
                Ok(())
            } else {
                Err(CoreError::InvalidDmpParameter {
                    name,
                    allowed,
                    value,
                })
            }
        };
        let (ay, by, ax, ov, ct) = (
            self.alpha_y,
            self.beta_y,
            self.alpha_x,
            self.overlap,
            self.closed_tolerance,
        );
        check("alpha_y", "in (0, 1e4]", ay, ay > 0.0 && ay <= 1e4)?;
        check("beta_y", "in (0, 1e4]", by, by > 0.0 && by <= 1e4)?;
        check(
            "alpha_x",
            "in [1e-3, 700]",
            ax,
            (1e-3..=700.0).contains(&ax),
        )?;
        check("overlap", "in (0, 1)", ov, ov > 0.0 && ov < 1.0)?;
        check(
            "closed_tolerance",
            "in [0, 1)",
            ct,
            (0.0..1.0).contains(&ct),
        )
    }

    /// The largest RK4 step in phase time (see the module documentation).
    fn max_step(&self) -> Real {
        let rate = self.alpha_y + (self.alpha_y * self.beta_y).sqrt() + self.alpha_x;
        (1.0 as Real / 200.0)
            .min(1.0 / (8.0 * self.weights as Real))
            .min(0.25 / rate)
    }
}

/// The normalised, phase-weighted forcing basis φ_k(t) = x(t)·ψ_k(x(t))/Σ_l ψ_l(x(t)),
/// k = 0…K−1, on normalised time t ∈ [0, 1] (docs/method.md §2's "DMP forcing basis").
#[derive(Debug, Clone, PartialEq)]
pub struct ForcingBasis {
    alpha_x: Real,
    /// c_k = e^{−α_x t_k}.
    centers: Vec<Real>,
    /// The gap that sets h_k: c_k − c_{k+1} (the last: c_{K−2} − c_{K−1}); 1 when K = 1.
    gaps: Vec<Real>,
    /// ln(1/overlap) > 0: h_k = ln(1/overlap)/gap_k².
    log_inv_overlap: Real,
}

impl ForcingBasis {
    /// The basis of a DMP with these settings (checked).
    ///
    /// ```
    /// # use vap_core::dmp::{DmpParams, ForcingBasis};
    /// let basis = ForcingBasis::new(&DmpParams::new(10))?;
    /// let phi = basis.matrix(&[0.0, 0.5, 1.0])?; // K × m
    /// assert_eq!(phi.shape(), (10, 3));
    /// // Each column sums to the phase x(t) = e^{−α_x t}: 1 at the start, 0.01 at the end.
    /// assert!((phi.column(0).sum() - 1.0).abs() < 1e-14);
    /// assert!((phi.column(2).sum() - 0.01).abs() < 1e-14);
    /// # Ok::<(), vap_core::CoreError>(())
    /// ```
    pub fn new(params: &DmpParams) -> Result<Self> {
        params.validate()?;
        let k = params.weights;
        let dt = if k > 1 { 1.0 / (k - 1) as Real } else { 0.0 };
        let centers: Vec<Real> = (0..k)
            .map(|i| (-params.alpha_x * i as Real * dt).exp())
            .collect();
        // c_k − c_{k+1} = c_k·(1 − e^{−α_x Δt}), with expm1 so nothing cancels.
        let shrink = -(-params.alpha_x * dt).exp_m1();
        let gaps = (0..k)
            .map(|i| {
                if k == 1 {
                    1.0
                } else {
                    centers[i.min(k - 2)] * shrink
                }
            })
            .collect();
        Ok(Self {
            alpha_x: params.alpha_x,
            centers,
            gaps,
            log_inv_overlap: -params.overlap.ln(),
        })
    }

    /// K, the number of functions.
    pub fn len(&self) -> usize {
        self.centers.len()
    }

    /// Never true: a forcing basis has at least one function.
    pub fn is_empty(&self) -> bool {
        self.centers.is_empty()
    }

    /// The centres c_k in phase x (decreasing from 1 to e^{−α_x}).
    pub fn centers(&self) -> &[Real] {
        &self.centers
    }

    /// The widths h_k = ln(1/overlap)/gap_k² (+∞ where a gap is too small to square, which
    /// only extreme α_x reach; the evaluation does not use h_k directly).
    pub fn widths(&self) -> Vec<Real> {
        self.gaps
            .iter()
            .map(|g| self.log_inv_overlap / (g * g))
            .collect()
    }

    /// The phase x(t) = e^{−α_x t}.
    pub fn phase(&self, t_norm: Real) -> Real {
        (-self.alpha_x * t_norm).exp()
    }

    /// φ_k(t) for one t ∈ [0, 1] into `out` (K values). Unchecked t: callers check the grid.
    fn eval_into(&self, t_norm: Real, out: &mut [Real]) {
        let x = self.phase(t_norm);
        // −h_k(x − c_k)² = −ln(1/overlap)·((x − c_k)/gap_k)²: the ratio never multiplies an
        // overflowed h_k by a zero distance.
        let mut max = Real::NEG_INFINITY;
        for ((o, &c), &g) in out.iter_mut().zip(&self.centers).zip(&self.gaps) {
            let r = (x - c) / g;
            *o = -self.log_inv_overlap * r * r;
            max = max.max(*o);
        }
        if !max.is_finite() {
            // Unreachable for t ∈ [0, 1] (some centre is within one gap of x); be safe anyway:
            // all weight on the nearest centre.
            let nearest = self
                .centers
                .iter()
                .enumerate()
                .fold((0, Real::INFINITY), |best, (i, &c)| {
                    let dist = (x - c).abs();
                    if dist < best.1 { (i, dist) } else { best }
                })
                .0;
            for (i, o) in out.iter_mut().enumerate() {
                *o = if i == nearest { x } else { 0.0 };
            }
            return;
        }
        let mut sum = 0.0;
        for o in out.iter_mut() {
            *o = (*o - max).exp();
            sum += *o;
        }
        // sum ≥ 1 (the largest term is exp(0)).
        let scale = x / sum;
        for o in out.iter_mut() {
            *o *= scale;
        }
    }

    /// Φ: m × K, column k = φ_k on the grid (the layout the least-squares solver wants).
    pub fn columns(&self, t_norm: &[Real]) -> Result<DMatrix<Real>> {
        check_grid(t_norm, false)?;
        let (m, k) = (t_norm.len(), self.len());
        let mut out = DMatrix::zeros(m, k);
        let mut row = vec![0.0; k];
        for (j, &t) in t_norm.iter().enumerate() {
            self.eval_into(t, &mut row);
            for (i, &v) in row.iter().enumerate() {
                out[(j, i)] = v;
            }
        }
        Ok(out)
    }

    /// Φᵀ: K × m, Φᵀ_kj = φ_k(t_j) (the analogue of the paper's A, for manipulability).
    pub fn matrix(&self, t_norm: &[Real]) -> Result<DMatrix<Real>> {
        Ok(self.columns(t_norm)?.transpose())
    }
}

/// How to roll a DMP out; every field defaults to the demonstration it was fitted to.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RolloutOptions {
    /// The goal g (d values) [default: the demonstration's last sample].
    pub goal: Option<Vec<Real>>,
    /// The start position y₀ (d values) [default: the demonstration's first sample]. The
    /// forcing term scales with the new g − y₀.
    pub start: Option<Vec<Real>>,
    /// The start velocity ẏ(0) in units per second (d values). Default: the demonstration's,
    /// rescaled by T_demo/T so that the path is the same whatever the duration.
    pub start_velocity: Option<Vec<Real>>,
    /// The duration T in seconds [default: the demonstration's]. Positions at normalised time
    /// t do not depend on it (given the same phase velocity); velocities scale by 1/T,
    /// accelerations by 1/T².
    pub duration_secs: Option<Real>,
    /// The least number of RK4 steps per requested interval (0 counts as 1), at most
    /// [`MAX_SUBSTEPS`]; more are taken where the interval is longer than the largest step.
    pub substeps: usize,
}

/// How a DMP's weights are fitted (module docs, "Fit").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum DmpFit {
    /// Least squares on the target forcing term from the samples' finite-difference velocity
    /// and acceleration (the classical fit).
    #[default]
    Acceleration,
    /// Least squares on the rolled-out positions against the samples.
    Trajectory,
}

impl DmpFit {
    /// The name used in files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Self::Acceleration => "acceleration",
            Self::Trajectory => "trajectory",
        }
    }
}

/// A DMP fitted to one demonstration.
#[derive(Debug, Clone, PartialEq)]
pub struct Dmp {
    fit: DmpFit,
    params: DmpParams,
    basis: ForcingBasis,
    /// d × K: row c holds dimension c's weights.
    weights: DMatrix<Real>,
    start: Vec<Real>,
    goal: Vec<Real>,
    /// y′(0) = T·ẏ(0), the start velocity in phase time.
    start_velocity_phase: Vec<Real>,
    duration_secs: Real,
    unscaled_dims: Vec<usize>,
}

impl Dmp {
    /// Fits the weights to a demonstration (see the module documentation).
    ///
    /// Needs at least K samples ([`CoreError::DmpTooFewSamples`]); the settings are checked by
    /// [`DmpParams::validate`].
    ///
    /// ```
    /// # use vap_core::{Demonstration, dmp::{Dmp, DmpParams}};
    /// # use nalgebra::DMatrix;
    /// // A minimum-jerk reach of 100 mm in 1 s is reproduced within 0.1 % of its length.
    /// let m = 501;
    /// let f = DMatrix::from_fn(1, m, |_, j| {
    ///     let u = j as f64 / (m - 1) as f64;
    ///     100.0 * u * u * u * (10.0 - 15.0 * u + 6.0 * u * u)
    /// });
    /// let demo = Demonstration::uniform("reach", vec!["x".into()], 500.0, f)?;
    /// let dmp = Dmp::fit(&demo, &DmpParams::new(20))?;
    /// let err = dmp.error_against(&demo.t_norm(), demo.positions())?;
    /// assert!(err.rmse < 0.1, "rmse {}", err.rmse);
    /// # Ok::<(), vap_core::CoreError>(())
    /// ```
    pub fn fit(demo: &Demonstration, params: &DmpParams) -> Result<Self> {
        Self::fit_with(demo, params, DmpFit::Acceleration)
    }

    /// Fits the weights by the given method ([`DmpFit`]); the same checks as [`Dmp::fit`].
    ///
    /// ```
    /// # use vap_core::{Demonstration, dmp::{Dmp, DmpFit, DmpParams}};
    /// # use nalgebra::DMatrix;
    /// // An S-curve: the trajectory fit's rollout is never further from it than the classical's.
    /// let f = DMatrix::from_fn(2, 400, |c, j| {
    ///     let u = j as f64 / 399.0;
    ///     if c == 0 { 50.0 * u } else { 20.0 * (6.0 * u).sin() }
    /// });
    /// let demo = Demonstration::uniform("s", vec!["x".into(), "y".into()], 200.0, f)?;
    /// let t = demo.t_norm();
    /// let acc = Dmp::fit(&demo, &DmpParams::new(9))?.error_against(&t, demo.positions())?;
    /// let traj = Dmp::fit_with(&demo, &DmpParams::new(9), DmpFit::Trajectory)?
    ///     .error_against(&t, demo.positions())?;
    /// assert!(traj.rmse < acc.rmse, "{} vs {}", traj.rmse, acc.rmse);
    /// # Ok::<(), vap_core::CoreError>(())
    /// ```
    pub fn fit_with(demo: &Demonstration, params: &DmpParams, fit: DmpFit) -> Result<Self> {
        let dmp = Self::fit_acceleration(demo, params)?;
        match fit {
            DmpFit::Acceleration => Ok(dmp),
            DmpFit::Trajectory => dmp.refit_positions(&demo.t_norm(), demo.positions()),
        }
    }

    /// This DMP with its weights refitted by least squares so that its default rollout comes
    /// closest to the samples `f` (d × m) at the normalised times `t_norm` (strictly
    /// increasing, in [0, 1]); start, goal, start velocity, duration and closed dims are kept
    /// (module docs, "Fit"). [`DmpFit::Trajectory`] is this on the demonstration itself.
    ///
    /// Errors: `f` of other dims than the DMP or other samples than `t_norm`, fewer samples
    /// than weights, a bad grid, or a rollout that overflows.
    pub fn refit_positions(&self, t_norm: &[Real], f: &DMatrix<Real>) -> Result<Self> {
        let (d, m) = f.shape();
        let k = self.params.weights;
        if d != self.dim_count() {
            return Err(CoreError::SizeMismatch {
                what: "dims of samples vs DMP",
                expected: self.dim_count(),
                got: d,
            });
        }
        if m != t_norm.len() {
            return Err(CoreError::SizeMismatch {
                what: "samples vs timestamps",
                expected: t_norm.len(),
                got: m,
            });
        }
        if m < k {
            return Err(CoreError::DmpTooFewSamples {
                weights: k,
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
        let defaults = RolloutOptions::default();
        let mut out = self.clone();
        out.weights = DMatrix::zeros(d, k);
        let free = out.rollout(t_norm, &defaults)?.positions;
        // R_k: K "dims" with weights I, each at rest at 0 with its goal there and its forcing
        // term unscaled, so dim k integrates φ_k alone with the real rollout's steps.
        let unit = Self {
            fit: DmpFit::Trajectory,
            params: self.params,
            basis: self.basis.clone(),
            weights: DMatrix::identity(k, k),
            start: vec![0.0; k],
            goal: vec![0.0; k],
            start_velocity_phase: vec![0.0; k],
            duration_secs: self.duration_secs,
            unscaled_dims: (0..k).collect(),
        };
        let response = unit.rollout(t_norm, &defaults)?.positions;
        let mut combined = DMatrix::zeros(m, k + d);
        for j in 0..m {
            for i in 0..k {
                combined[(j, i)] = response[(i, j)];
            }
            for c in 0..d {
                combined[(j, k + c)] = f[(c, j)] - free[(c, j)];
            }
        }
        let sol = solve_least_squares_combined(&mut combined, k, &mut LsWorkspace::default());
        for c in 0..d {
            // The scale of the forcing term, as in the rollout: g − y₀, or 1 for a closed dim
            // (whose |g − y₀| is at most the closed tolerance of its extent; a scaled dim's is
            // above it, so never 0).
            let scale = if self.unscaled_dims.contains(&c) {
                1.0
            } else {
                self.goal[c] - self.start[c]
            };
            for i in 0..k {
                out.weights[(c, i)] = sol.x[(i, c)] / scale;
            }
        }
        if !out.weights.iter().all(|w| w.is_finite()) {
            return Err(CoreError::Numerical(
                "the trajectory fit of the DMP weights overflowed f64",
            ));
        }
        out.fit = DmpFit::Trajectory;
        Ok(out)
    }

    /// [`DmpFit::Acceleration`].
    fn fit_acceleration(demo: &Demonstration, params: &DmpParams) -> Result<Self> {
        params.validate()?;
        let f = demo.positions();
        let (d, m) = f.shape();
        let k = params.weights;
        if m < k {
            return Err(CoreError::DmpTooFewSamples {
                weights: k,
                samples: m,
            });
        }
        let basis = ForcingBasis::new(params)?;
        let t_norm = demo.t_norm();
        let duration = demo.duration_secs();
        let (velocity, acceleration) = derivatives(demo)?;
        let start: Vec<Real> = f.column(0).iter().copied().collect();
        let goal: Vec<Real> = f.column(m - 1).iter().copied().collect();
        let mut unscaled_dims = Vec::new();
        let mut scale = vec![1.0; d];
        for c in 0..d {
            let row = f.row(c);
            let extent = row.max() - row.min();
            let offset = goal[c] - start[c];
            // `<=` so that a constant dim (extent 0) is closed too.
            if offset.abs() <= params.closed_tolerance * extent {
                unscaled_dims.push(c);
            } else {
                scale[c] = offset;
            }
        }
        // [Φ | f*/(g − y₀)], m × (K + d), for one QR.
        let mut combined = DMatrix::zeros(m, k + d);
        let mut row = vec![0.0; k];
        for (j, &t) in t_norm.iter().enumerate() {
            basis.eval_into(t, &mut row);
            for (i, &v) in row.iter().enumerate() {
                combined[(j, i)] = v;
            }
        }
        let (ay, by) = (params.alpha_y, params.beta_y);
        for c in 0..d {
            let offset = goal[c] - start[c];
            for j in 0..m {
                let vel = duration * velocity[(c, j)];
                let acc = duration * duration * acceleration[(c, j)];
                // g − y_j = (g − y₀) − (y_j − y₀): differences of nearby values only.
                let to_goal = offset - (f[(c, j)] - start[c]);
                combined[(j, k + c)] = (acc - ay * (by * to_goal - vel)) / scale[c];
            }
        }
        let sol = solve_least_squares_combined(&mut combined, k, &mut LsWorkspace::default());
        let weights = sol.x.transpose();
        let start_velocity_phase: Vec<Real> =
            velocity.column(0).iter().map(|v| v * duration).collect();
        if !(weights.iter().all(|w| w.is_finite())
            && start_velocity_phase.iter().all(|v| v.is_finite()))
        {
            // Only reachable with values near f64::MAX, where differences overflow, or time
            // steps of subnormal seconds, where velocities do.
            let spans_finite = f.row_iter().all(|row| (row.max() - row.min()).is_finite());
            return Err(if spans_finite {
                CoreError::TimeStepsTooShort
            } else {
                CoreError::Numerical(
                    "positions are too large to fit a DMP (differences overflow f64)",
                )
            });
        }
        Ok(Self {
            fit: DmpFit::Acceleration,
            params: *params,
            basis,
            weights,
            start,
            goal,
            start_velocity_phase,
            duration_secs: duration,
            unscaled_dims,
        })
    }

    /// How its weights were fitted.
    pub fn fit_method(&self) -> DmpFit {
        self.fit
    }

    /// The settings it was fitted with.
    pub fn params(&self) -> &DmpParams {
        &self.params
    }

    /// The forcing basis.
    pub fn basis(&self) -> &ForcingBasis {
        &self.basis
    }

    /// The weights, d × K: row c holds dimension c's.
    pub fn weights(&self) -> &DMatrix<Real> {
        &self.weights
    }

    /// Number of dimensions d.
    pub fn dim_count(&self) -> usize {
        self.start.len()
    }

    /// The demonstration's first sample y₀.
    pub fn start(&self) -> &[Real] {
        &self.start
    }

    /// The demonstration's last sample g.
    pub fn goal(&self) -> &[Real] {
        &self.goal
    }

    /// The demonstration's start velocity ẏ(0) in units per second (from its samples).
    pub fn start_velocity(&self) -> Vec<Real> {
        self.start_velocity_phase
            .iter()
            .map(|v| v / self.duration_secs)
            .collect()
    }

    /// The demonstration's duration T in seconds.
    pub fn duration_secs(&self) -> Real {
        self.duration_secs
    }

    /// The dimensions (0-based, increasing) whose forcing term is not scaled by g − y₀
    /// because |g − y₀| was within the closed tolerance of their extent.
    pub fn unscaled_dims(&self) -> &[usize] {
        &self.unscaled_dims
    }

    /// Rolls the DMP out on a strictly increasing normalised grid t′ ⊂ [0, 1] (it need not
    /// start at 0: the integration always starts there). Positions, and velocities and
    /// accelerations in real time, each d × m′.
    ///
    /// ```
    /// # use vap_core::{Demonstration, dmp::{Dmp, DmpParams, RolloutOptions}};
    /// # use nalgebra::DMatrix;
    /// let f = DMatrix::from_fn(2, 200, |c, j| (c + 1) as f64 * (j as f64 / 199.0).powi(2));
    /// let demo = Demonstration::uniform("arc", vec!["x".into(), "y".into()], 100.0, f)?;
    /// let dmp = Dmp::fit(&demo, &DmpParams::new(15))?;
    /// let opts = RolloutOptions { goal: Some(vec![3.0, -1.0]), ..Default::default() };
    /// let out = dmp.rollout(&[0.0, 0.5, 1.0], &opts)?;
    /// // The spring pulls the end to within a few per cent of the new goal (x(1) = 0.01).
    /// assert!((out.positions[(0, 2)] - 3.0).abs() < 0.1);
    /// assert!((out.positions[(1, 2)] + 1.0).abs() < 0.1);
    /// # Ok::<(), vap_core::CoreError>(())
    /// ```
    pub fn rollout(&self, t_norm: &[Real], opts: &RolloutOptions) -> Result<Decoded> {
        check_grid(t_norm, true)?;
        let d = self.dim_count();
        let start = self.vector(
            "start",
            "start values vs DMP dims",
            opts.start.as_deref(),
            &self.start,
        )?;
        let goal = self.vector(
            "goal",
            "goal values vs DMP dims",
            opts.goal.as_deref(),
            &self.goal,
        )?;
        let duration = match opts.duration_secs {
            None => self.duration_secs,
            Some(t) if t.is_finite() && t > 0.0 => t,
            Some(t) => {
                return Err(CoreError::NonFinite {
                    what: "duration",
                    index: 0,
                    value: t,
                });
            }
        };
        let v0 = match &opts.start_velocity {
            None => self.start_velocity_phase.clone(),
            Some(v) => self
                .vector(
                    "start velocity",
                    "start velocity values vs DMP dims",
                    Some(v.as_slice()),
                    &self.start,
                )?
                .iter()
                .map(|v| v * duration)
                .collect(),
        };
        if opts.substeps > MAX_SUBSTEPS {
            return Err(CoreError::InvalidDmpParameter {
                name: "substeps",
                allowed: "at most 10000",
                value: opts.substeps as Real,
            });
        }
        let offsets: Vec<Real> = goal.iter().zip(&start).map(|(g, s)| g - s).collect();
        let mut scale = offsets.clone();
        for &c in &self.unscaled_dims {
            scale[c] = 1.0;
        }
        let mut rk = Rk4 {
            dmp: self,
            offsets: &offsets,
            scale: &scale,
            psi: vec![0.0; self.basis.len()],
        };
        let m = t_norm.len();
        let mut positions = DMatrix::zeros(d, m);
        let mut velocity = DMatrix::zeros(d, m);
        let mut acceleration = DMatrix::zeros(d, m);
        // State: e = y − y₀ and v = y′, in phase time.
        let mut e = vec![0.0; d];
        let mut v = v0;
        let mut s = 0.0;
        let mut f_s = vec![0.0; d];
        rk.forcing(0.0, &mut f_s);
        let h_max = self.params.max_step();
        let min_steps = opts.substeps.max(1);
        let mut work = Work::new(d);
        let inv_t = 1.0 / duration;
        for (j, &target) in t_norm.iter().enumerate() {
            let span = target - s;
            if span > 0.0 {
                // ≥ 1 and ≤ 1/h_max + MAX_SUBSTEPS: the cast cannot truncate.
                let steps = ((span / h_max).ceil() as usize).max(min_steps);
                for i in 0..steps {
                    let s_end = if i + 1 == steps {
                        target
                    } else {
                        s + span * ((i + 1) as Real / steps as Real)
                    };
                    let s_begin = if i == 0 {
                        s
                    } else {
                        s + span * (i as Real / steps as Real)
                    };
                    rk.step(s_begin, s_end, &mut e, &mut v, &mut f_s, &mut work);
                }
                s = target;
            }
            for c in 0..d {
                positions[(c, j)] = start[c] + e[c];
                velocity[(c, j)] = v[c] * inv_t;
                acceleration[(c, j)] = rk.accel(c, e[c], v[c], f_s[c]) * inv_t * inv_t;
            }
        }
        let finite = |x: &DMatrix<Real>| x.iter().all(|v| v.is_finite());
        if !(finite(&positions) && finite(&velocity) && finite(&acceleration)) {
            return Err(CoreError::Numerical(
                "the DMP rollout overflowed f64 (positions or goal too large)",
            ));
        }
        Ok(Decoded {
            positions,
            velocity,
            acceleration,
        })
    }

    /// The error measures (docs/method.md §3: l2, rmse, max) of the default rollout against samples `f`
    /// (d × m) at normalised times `t_norm` — for the demonstration itself,
    /// `error_against(&demo.t_norm(), demo.positions())`.
    pub fn error_against(&self, t_norm: &[Real], f: &DMatrix<Real>) -> Result<ErrorMeasures> {
        if f.nrows() != self.dim_count() {
            return Err(CoreError::SizeMismatch {
                what: "dims of samples vs DMP",
                expected: self.dim_count(),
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
        let out = self.rollout(t_norm, &RolloutOptions::default())?;
        Ok(ErrorMeasures::of(&(f - out.positions)))
    }

    /// A user-given vector of d finite values, or the default. `what` names it in a
    /// [`CoreError::NonFinite`], `sizes` in a [`CoreError::SizeMismatch`].
    fn vector(
        &self,
        what: &'static str,
        sizes: &'static str,
        given: Option<&[Real]>,
        default: &[Real],
    ) -> Result<Vec<Real>> {
        let Some(v) = given else {
            return Ok(default.to_vec());
        };
        if v.len() != self.dim_count() {
            return Err(CoreError::SizeMismatch {
                what: sizes,
                expected: self.dim_count(),
                got: v.len(),
            });
        }
        if let Some((index, &value)) = v.iter().enumerate().find(|(_, x)| !x.is_finite()) {
            return Err(CoreError::NonFinite { what, index, value });
        }
        Ok(v.to_vec())
    }
}

/// The transformation system of one rollout.
struct Rk4<'a> {
    dmp: &'a Dmp,
    /// g − y₀ per dim.
    offsets: &'a [Real],
    /// g − y₀, or 1 for the unscaled dims.
    scale: &'a [Real],
    psi: Vec<Real>,
}

/// RK4 temporaries (the forcing term at the midpoint and the end).
struct Work {
    f_mid: Vec<Real>,
    f_end: Vec<Real>,
}

impl Work {
    fn new(d: usize) -> Self {
        Self {
            f_mid: vec![0.0; d],
            f_end: vec![0.0; d],
        }
    }
}

impl Rk4<'_> {
    /// f_c(s) for every dim into `out`: the forcing term does not depend on the state, so it
    /// is evaluated once per stage time for all dims.
    fn forcing(&mut self, s: Real, out: &mut [Real]) {
        self.dmp.basis.eval_into(s, &mut self.psi);
        for (c, o) in out.iter_mut().enumerate() {
            let mut acc = 0.0;
            for (k, p) in self.psi.iter().enumerate() {
                acc += p * self.dmp.weights[(c, k)];
            }
            *o = acc * self.scale[c];
        }
    }

    /// y″ = α_y(β_y(g − y) − y′) + f with e = y − y₀.
    fn accel(&self, c: usize, e: Real, v: Real, f: Real) -> Real {
        let p = &self.dmp.params;
        p.alpha_y * (p.beta_y * (self.offsets[c] - e) - v) + f
    }

    /// One classical RK4 step from s0 to s1; `f_s` holds the forcing at s0 on entry and at s1
    /// on return.
    fn step(
        &mut self,
        s0: Real,
        s1: Real,
        e: &mut [Real],
        v: &mut [Real],
        f_s: &mut [Real],
        w: &mut Work,
    ) {
        let h = s1 - s0;
        self.forcing(0.5 * (s0 + s1), &mut w.f_mid);
        self.forcing(s1, &mut w.f_end);
        for c in 0..e.len() {
            let (e0, v0) = (e[c], v[c]);
            let k1e = v0;
            let k1v = self.accel(c, e0, v0, f_s[c]);
            let k2e = v0 + 0.5 * h * k1v;
            let k2v = self.accel(c, e0 + 0.5 * h * k1e, k2e, w.f_mid[c]);
            let k3e = v0 + 0.5 * h * k2v;
            let k3v = self.accel(c, e0 + 0.5 * h * k2e, k3e, w.f_mid[c]);
            let k4e = v0 + h * k3v;
            let k4v = self.accel(c, e0 + h * k3e, k4e, w.f_end[c]);
            e[c] = e0 + h / 6.0 * (k1e + 2.0 * k2e + 2.0 * k3e + k4e);
            v[c] = v0 + h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
        }
        f_s.copy_from_slice(&w.f_end);
    }
}

/// Real-time velocity and acceleration of the samples (d × m each).
fn derivatives(demo: &Demonstration) -> Result<(DMatrix<Real>, DMatrix<Real>)> {
    let f = demo.positions();
    if f.ncols() >= 3 {
        return crate::geometry::finite_differences(demo.times_secs(), f);
    }
    // Two samples: the straight line through them.
    let (d, m) = f.shape();
    let t = demo.duration_secs();
    let vel = DMatrix::from_fn(d, m, |c, _| (f[(c, m - 1)] - f[(c, 0)]) / t);
    Ok((vel, DMatrix::zeros(d, m)))
}

/// Every t in [0, 1] (not NaN); strictly increasing where `increasing`.
fn check_grid(t: &[Real], increasing: bool) -> Result<()> {
    for (index, &value) in t.iter().enumerate() {
        if !(0.0..=1.0).contains(&value) {
            return Err(CoreError::TimeOutOfRange { index, value });
        }
        if increasing && index > 0 && value <= t[index - 1] {
            return Err(CoreError::TimeNotIncreasing {
                index,
                previous: t[index - 1],
                value,
            });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn widths_give_the_overlap_at_the_next_centre() {
        for k in [2, 5, 20, 100] {
            let basis = ForcingBasis::new(&DmpParams::new(k)).unwrap();
            let h = basis.widths();
            let c = basis.centers();
            assert_eq!(c[0], 1.0);
            assert!(
                (c[k - 1] - 0.01).abs() < 1e-15,
                "K = {k}: last centre {}",
                c[k - 1]
            );
            for i in 0..k - 1 {
                let psi = (-h[i] * (c[i + 1] - c[i]).powi(2)).exp();
                assert!(
                    (psi - 0.8).abs() < 1e-12,
                    "K = {k}, ψ_{i} at c_{} = {psi}",
                    i + 1
                );
            }
            let psi_last = (-h[k - 1] * (c[k - 2] - c[k - 1]).powi(2)).exp();
            assert!((psi_last - 0.8).abs() < 1e-12, "K = {k}: last {psi_last}");
        }
    }

    #[test]
    fn basis_rows_sum_to_the_phase_even_where_every_gaussian_underflows() {
        let params = DmpParams {
            alpha_x: 700.0,
            ..DmpParams::new(1000)
        };
        let basis = ForcingBasis::new(&params).unwrap();
        let t: Vec<Real> = (0..=997).map(|j| j as Real / 997.0).collect();
        let phi = basis.columns(&t).unwrap();
        for (j, &tj) in t.iter().enumerate() {
            let x = basis.phase(tj);
            let sum: Real = phi.row(j).iter().sum();
            assert!(
                phi.row(j).iter().all(|v| v.is_finite() && *v >= 0.0),
                "t = {tj}"
            );
            assert!((sum - x).abs() <= 1e-13 * x, "t = {tj}: {sum} vs {x}");
        }
    }

    #[test]
    fn one_weight_is_the_phase_itself() {
        let basis = ForcingBasis::new(&DmpParams::new(1)).unwrap();
        let phi = basis.columns(&[0.0, 0.3, 1.0]).unwrap();
        for (j, t) in [0.0, 0.3, 1.0].iter().enumerate() {
            assert!((phi[(j, 0)] - basis.phase(*t)).abs() < 1e-15);
        }
    }
}
