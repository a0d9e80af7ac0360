//! A small L-BFGS minimiser with a strong-Wolfe line search (Nocedal & Wright, *Numerical
//! Optimization*, 2nd ed., Alg. 7.4 for the two-loop recursion, Alg. 3.5/3.6 for the line search).
//!
//! # Why not a crate
//!
//! argmin (0.11, with argmin-math) is the maintained choice, but it depends on `web-time`
//! unconditionally, which on `wasm32-unknown-unknown` pulls in `wasm-bindgen` and `js-sys` — a
//! dependency the core must not have (ARCHITECTURE.md's dependency rules, checked by
//! `scripts/check.sh` with `cargo tree --target all`) — and its `vec` backend needs `rand`.
//! The `lbfgs` crate computes only the two-loop direction, not the line search. What is needed
//! here is about two hundred lines with no dependencies, so it lives here and is tested on
//! quadratics and Rosenbrock's function.
//!
//! # Behaviour
//!
//! - Every accepted step satisfies the Armijo condition f(x + αd) ≤ f(x) + c₁α∇f·d, so the
//!   objective never increases; [`Minimum::x`] is the last (and best) iterate.
//! - A non-finite objective (NaN or ±∞) at a trial point is treated as +∞: the line search
//!   backtracks. A non-finite objective at the start stops at once ([`Stop::NonFiniteStart`]).
//! - A curvature pair with sᵀy ≤ 1e-12‖s‖‖y‖ is skipped, so the implicit Hessian stays positive
//!   definite; a direction that is not downhill resets the memory to steepest descent.
//! - If the line search fails (no Armijo point within its evaluations), the memory is cleared
//!   and steepest descent is tried once; failing again ends the run ([`Stop::LineSearch`]),
//!   which near a minimum usually means round-off has the last word.

use std::collections::VecDeque;
use std::ops::ControlFlow;

use crate::Real;

/// Settings of [`minimize`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LbfgsSettings {
    /// Curvature pairs kept (the "limited memory").
    pub memory: usize,
    /// Most iterations (accepted steps).
    pub max_iterations: usize,
    /// Most objective evaluations in all (the start included).
    pub max_evaluations: usize,
    /// Converged when an iteration lowers f by at most `f_tol`·max(|f_old|, |f_new|).
    pub f_tol: Real,
    /// Converged when ‖∇f‖_∞ ≤ `g_tol` (absolute, in the objective's units per unit of x).
    pub g_tol: Real,
    /// Length ‖αd‖_∞ of the first trial step (steepest descent has no natural scale).
    pub first_step: Real,
    /// Armijo constant c₁.
    pub c1: Real,
    /// Curvature constant c₂ of the strong Wolfe conditions.
    pub c2: Real,
    /// Most evaluations of one line search.
    pub line_search_evaluations: usize,
}

impl Default for LbfgsSettings {
    fn default() -> Self {
        Self {
            memory: 10,
            max_iterations: 500,
            max_evaluations: 5000,
            f_tol: 1e-12,
            g_tol: 0.0,
            first_step: 1.0,
            c1: 1e-4,
            c2: 0.9,
            line_search_evaluations: 30,
        }
    }
}

/// Why [`minimize`] stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stop {
    /// The gradient test held.
    Gradient,
    /// The relative decrease of f fell below the tolerance.
    Decrease,
    /// The iteration budget was used up.
    MaxIterations,
    /// The evaluation budget was used up.
    MaxEvaluations,
    /// The progress callback asked to stop.
    Cancelled,
    /// No acceptable step, even along steepest descent.
    LineSearch,
    /// f(x₀) was not finite; nothing was done.
    NonFiniteStart,
}

impl Stop {
    /// Whether this counts as convergence (a tolerance was met).
    pub fn converged(self) -> bool {
        matches!(self, Self::Gradient | Self::Decrease)
    }

    /// A short name for reports.
    pub fn name(self) -> &'static str {
        match self {
            Self::Gradient => "gradient",
            Self::Decrease => "decrease",
            Self::MaxIterations => "max-iterations",
            Self::MaxEvaluations => "max-evaluations",
            Self::Cancelled => "cancelled",
            Self::LineSearch => "line-search",
            Self::NonFiniteStart => "non-finite-start",
        }
    }
}

/// What the progress callback sees after each accepted step (and once at the start, with
/// `iteration` 0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Iterate<'a> {
    /// Accepted steps so far.
    pub iteration: usize,
    /// Objective evaluations so far.
    pub evaluations: usize,
    /// f at `x`.
    pub f: Real,
    /// ‖∇f(x)‖_∞.
    pub grad_inf: Real,
    /// The current point.
    pub x: &'a [Real],
}

/// The result of [`minimize`].
#[derive(Debug, Clone, PartialEq)]
pub struct Minimum {
    /// The last accepted point (the lowest f seen at an accepted point).
    pub x: Vec<Real>,
    /// f(x).
    pub f: Real,
    /// ∇f(x).
    pub gradient: Vec<Real>,
    /// Accepted steps.
    pub iterations: usize,
    /// Objective evaluations.
    pub evaluations: usize,
    /// Why it stopped.
    pub stop: Stop,
}

/// Minimises f from `x0`. `fg(x, g)` returns f(x) and writes ∇f(x) into `g`; `progress` is
/// called at the start and after every accepted step and may stop the run with
/// `ControlFlow::Break(())`. The same as one [`Lbfgs::run`].
///
/// ```
/// # use vap_core::lbfgs::{minimize, LbfgsSettings};
/// # use std::ops::ControlFlow;
/// // f = (x − 3)² + 10(y + 1)²
/// let fg = |x: &[f64], g: &mut [f64]| {
///     g[0] = 2.0 * (x[0] - 3.0);
///     g[1] = 20.0 * (x[1] + 1.0);
///     (x[0] - 3.0).powi(2) + 10.0 * (x[1] + 1.0).powi(2)
/// };
/// let min = minimize(vec![0.0, 0.0], fg, &LbfgsSettings::default(), |_| ControlFlow::Continue(()));
/// assert!((min.x[0] - 3.0).abs() < 1e-6 && (min.x[1] + 1.0).abs() < 1e-6);
/// ```
pub fn minimize(
    x0: Vec<Real>,
    fg: impl FnMut(&[Real], &mut [Real]) -> Real,
    settings: &LbfgsSettings,
    progress: impl FnMut(&Iterate<'_>) -> ControlFlow<()>,
) -> Minimum {
    let mut run = Lbfgs::new(x0, *settings);
    run.run(fg, progress);
    run.into_minimum()
}

/// Where a paused [`Lbfgs`] goes on.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Phase {
    /// f(x₀) is not evaluated yet.
    Fresh,
    /// The start was reported; its tests come next.
    AfterStart,
    /// A step that lowered f from `f_old` was reported; the convergence tests come next.
    AfterStep { f_old: Real },
    /// Finished for this reason.
    Done(Stop),
}

/// (s, y, 1/(yᵀs)), oldest first.
type Pairs = VecDeque<(Vec<Real>, Vec<Real>, Real)>;

/// A minimisation that can pause and go on: [`Lbfgs::run`] returns [`Stop::Cancelled`] when
/// the progress callback breaks, and the next `run` continues from there with the curvature
/// memory and the counters intact. A run split into any number of calls takes exactly the
/// steps of one uninterrupted run (the editor runs the optimisation in slices this way).
///
/// Every call must pass the same objective.
#[derive(Debug, Clone)]
pub struct Lbfgs {
    settings: LbfgsSettings,
    x: Vec<Real>,
    f: Real,
    g: Vec<Real>,
    iteration: usize,
    evaluations: usize,
    pairs: Pairs,
    d: Vec<Real>,
    x_new: Vec<Real>,
    g_new: Vec<Real>,
    alphas: Vec<Real>,
    retried: bool,
    phase: Phase,
}

impl Lbfgs {
    /// A run from `x0`; nothing is evaluated until [`Lbfgs::run`].
    pub fn new(x0: Vec<Real>, settings: LbfgsSettings) -> Self {
        let k = x0.len();
        let memory = settings.memory.max(1);
        Self {
            settings,
            x: x0,
            f: Real::NAN,
            g: vec![0.0; k],
            iteration: 0,
            evaluations: 0,
            pairs: VecDeque::with_capacity(memory),
            d: vec![0.0; k],
            x_new: vec![0.0; k],
            g_new: vec![0.0; k],
            alphas: vec![0.0; memory],
            retried: false,
            phase: Phase::Fresh,
        }
    }

    /// Accepted steps so far.
    pub fn iterations(&self) -> usize {
        self.iteration
    }

    /// Objective evaluations so far.
    pub fn evaluations(&self) -> usize {
        self.evaluations
    }

    /// The current (best accepted) point.
    pub fn x(&self) -> &[Real] {
        &self.x
    }

    /// f at [`Lbfgs::x`] (NaN before the first run).
    pub fn f(&self) -> Real {
        self.f
    }

    /// Why it finished, or `None` while it can go on.
    pub fn finished(&self) -> Option<Stop> {
        match self.phase {
            Phase::Done(stop) => Some(stop),
            _ => None,
        }
    }

    /// The run so far as a [`Minimum`] (`stop` is [`Stop::Cancelled`] while paused).
    pub fn into_minimum(self) -> Minimum {
        Minimum {
            stop: self.finished().unwrap_or(Stop::Cancelled),
            x: self.x,
            f: self.f,
            gradient: self.g,
            iterations: self.iteration,
            evaluations: self.evaluations,
        }
    }

    fn finish(&mut self, stop: Stop) -> Stop {
        self.phase = Phase::Done(stop);
        stop
    }

    fn report(&self, progress: &mut impl FnMut(&Iterate<'_>) -> ControlFlow<()>) -> bool {
        progress(&Iterate {
            iteration: self.iteration,
            evaluations: self.evaluations,
            f: self.f,
            grad_inf: inf_norm(&self.g),
            x: &self.x,
        })
        .is_break()
    }

    /// The tests after an accepted step from f_old.
    fn converged(&self, f_old: Real) -> Option<Stop> {
        if inf_norm(&self.g) <= self.settings.g_tol {
            Some(Stop::Gradient)
        } else if f_old - self.f <= self.settings.f_tol * f_old.abs().max(self.f.abs()) {
            Some(Stop::Decrease)
        } else {
            None
        }
    }

    /// Runs until a stopping test holds (returned, and kept: later calls return it again) or
    /// `progress` breaks ([`Stop::Cancelled`]: call again to go on).
    pub fn run(
        &mut self,
        mut fg: impl FnMut(&[Real], &mut [Real]) -> Real,
        mut progress: impl FnMut(&Iterate<'_>) -> ControlFlow<()>,
    ) -> Stop {
        match self.phase {
            Phase::Done(stop) => return stop,
            Phase::Fresh => {
                self.f = fg(&self.x, &mut self.g);
                self.evaluations = 1;
                if !self.f.is_finite() || self.g.iter().any(|v| !v.is_finite()) {
                    return self.finish(Stop::NonFiniteStart);
                }
                self.phase = Phase::AfterStart;
                if self.report(&mut progress) {
                    return Stop::Cancelled;
                }
            }
            _ => {}
        }
        match self.phase {
            Phase::AfterStart if self.x.is_empty() || inf_norm(&self.g) <= self.settings.g_tol => {
                return self.finish(Stop::Gradient);
            }
            Phase::AfterStep { f_old } => {
                if let Some(stop) = self.converged(f_old) {
                    return self.finish(stop);
                }
            }
            _ => {}
        }
        let settings = self.settings;
        let memory = settings.memory.max(1);
        loop {
            if self.iteration >= settings.max_iterations {
                return self.finish(Stop::MaxIterations);
            }
            if self.evaluations >= settings.max_evaluations {
                return self.finish(Stop::MaxEvaluations);
            }
            let Self {
                x,
                f,
                g,
                pairs,
                d,
                x_new,
                g_new,
                alphas,
                ..
            } = self;
            two_loop(g, pairs, alphas, d);
            let mut slope = dot(g, d);
            if !(slope < 0.0 && slope.is_finite()) {
                pairs.clear();
                two_loop(g, pairs, alphas, d);
                slope = dot(g, d);
            }
            let first = if pairs.is_empty() {
                settings.first_step / inf_norm(d).max(Real::MIN_POSITIVE)
            } else {
                1.0
            };
            let budget = settings
                .line_search_evaluations
                .min(settings.max_evaluations - self.evaluations)
                .max(1);
            let mut used = 0;
            let found = {
                let mut phi = |a: Real, g_out: &mut [Real]| -> (Real, Real) {
                    used += 1;
                    for ((xn, xi), di) in x_new.iter_mut().zip(x.iter()).zip(d.iter()) {
                        *xn = xi + a * di;
                    }
                    let fa = fg(x_new, g_out);
                    let fa = if fa.is_finite() { fa } else { Real::INFINITY };
                    (fa, dot(g_out, d))
                };
                line_search(&mut phi, *f, slope, first, &settings, budget, g_new)
            };
            self.evaluations += used;
            let Some((a, f_new)) = found else {
                if self.retried || self.pairs.is_empty() {
                    return self.finish(Stop::LineSearch);
                }
                self.pairs.clear();
                self.retried = true;
                continue;
            };
            self.retried = false;
            // x_new and g_new hold the accepted point (see `line_search`).
            for ((xn, xi), di) in self.x_new.iter_mut().zip(&self.x).zip(&self.d) {
                *xn = xi + a * di;
            }
            let s: Vec<Real> = self.x_new.iter().zip(&self.x).map(|(a, b)| a - b).collect();
            let y: Vec<Real> = self.g_new.iter().zip(&self.g).map(|(a, b)| a - b).collect();
            let sy = dot(&s, &y);
            if sy > 1e-12 * norm(&s) * norm(&y) && sy.is_finite() {
                if self.pairs.len() == memory {
                    self.pairs.pop_front();
                }
                self.pairs.push_back((s, y, 1.0 / sy));
            }
            let f_old = self.f;
            std::mem::swap(&mut self.x, &mut self.x_new);
            std::mem::swap(&mut self.g, &mut self.g_new);
            self.f = f_new;
            self.iteration += 1;
            self.phase = Phase::AfterStep { f_old };
            if self.report(&mut progress) {
                return Stop::Cancelled;
            }
            if let Some(stop) = self.converged(f_old) {
                return self.finish(stop);
            }
        }
    }
}

/// d = −H·g by the two-loop recursion, H₀ = γI with γ = sᵀy/yᵀy of the newest pair.
fn two_loop(g: &[Real], pairs: &Pairs, alphas: &mut [Real], d: &mut [Real]) {
    for (di, gi) in d.iter_mut().zip(g) {
        *di = -gi;
    }
    for (i, (s, y, rho)) in pairs.iter().enumerate().rev() {
        let a = rho * dot(s, d);
        alphas[i] = a;
        for (di, yi) in d.iter_mut().zip(y) {
            *di -= a * yi;
        }
    }
    if let Some((s, y, _)) = pairs.back() {
        let gamma = dot(s, y) / dot(y, y);
        for di in d.iter_mut() {
            *di *= gamma;
        }
    }
    for (i, (s, y, rho)) in pairs.iter().enumerate() {
        let b = rho * dot(y, d);
        for (di, si) in d.iter_mut().zip(s) {
            *di += (alphas[i] - b) * si;
        }
    }
}

/// A step length satisfying the strong Wolfe conditions (Nocedal & Wright Alg. 3.5 with the
/// zoom of Alg. 3.6, cubic interpolation safeguarded to the middle 80 % of the bracket,
/// bisection where a value is infinite). `phi(a, g)` evaluates f and f′ along the direction
/// and writes the gradient into `g`. On success `g_at` holds the gradient at the returned step.
/// If the evaluations run out, the best Armijo point seen is returned (its gradient
/// re-evaluated if needed); `None` if there was none.
fn line_search(
    phi: &mut impl FnMut(Real, &mut [Real]) -> (Real, Real),
    f0: Real,
    slope0: Real,
    first: Real,
    s: &LbfgsSettings,
    budget: usize,
    g_at: &mut [Real],
) -> Option<(Real, Real)> {
    let armijo = |a: Real, fa: Real| fa <= f0 + s.c1 * a * slope0;
    let curvature = |da: Real| da.abs() <= -s.c2 * slope0;
    let mut evals = 0;
    // The best Armijo point seen (step, f); the gradient buffer holds the last evaluation's.
    let mut best: Option<(Real, Real)> = None;
    let mut last = Real::NAN;
    let note = |a: Real, fa: Real, best: &mut Option<(Real, Real)>| {
        if armijo(a, fa) && best.is_none_or(|(_, fb)| fa < fb) {
            *best = Some((a, fa));
        }
    };
    let (mut a_prev, mut f_prev, mut d_prev) = (0.0, f0, slope0);
    let mut a = first;
    let mut bracket = None;
    while evals < budget {
        let (fa, da) = phi(a, g_at);
        evals += 1;
        last = a;
        note(a, fa, &mut best);
        if !armijo(a, fa) || (evals > 1 && fa >= f_prev) {
            bracket = Some(((a_prev, f_prev, d_prev), (a, fa, da)));
            break;
        }
        if curvature(da) {
            return Some((a, fa));
        }
        if da >= 0.0 {
            bracket = Some(((a, fa, da), (a_prev, f_prev, d_prev)));
            break;
        }
        (a_prev, f_prev, d_prev) = (a, fa, da);
        a *= 4.0;
    }
    if let Some((mut lo, mut hi)) = bracket {
        // lo: the Armijo end with the lower f; hi: the other end.
        while evals < budget {
            let (a_lo, a_hi) = (lo.0, hi.0);
            let width = (a_hi - a_lo).abs();
            if width <= 1e-16 * a_lo.abs().max(a_hi.abs()) {
                break;
            }
            let a_try = cubic_min(lo, hi)
                .filter(|c| {
                    let (l, h) = (a_lo.min(a_hi), a_lo.max(a_hi));
                    *c > l + 0.1 * width && *c < h - 0.1 * width
                })
                .unwrap_or(0.5 * (a_lo + a_hi));
            let (fa, da) = phi(a_try, g_at);
            evals += 1;
            last = a_try;
            note(a_try, fa, &mut best);
            if !armijo(a_try, fa) || fa >= lo.1 {
                hi = (a_try, fa, da);
            } else {
                if curvature(da) {
                    return Some((a_try, fa));
                }
                if da * (a_hi - a_lo) >= 0.0 {
                    hi = lo;
                }
                lo = (a_try, fa, da);
            }
        }
    }
    let (a_best, f_best) = best?;
    if a_best.to_bits() != last.to_bits() {
        let (fa, _) = phi(a_best, g_at);
        // `phi` maps NaN to +∞, so this refuses any worse value.
        if fa > f_best {
            return None;
        }
    }
    Some((a_best, f_best))
}

/// The minimiser of the cubic through (a, f, f′) at both ends, if it exists and is finite.
fn cubic_min(p: (Real, Real, Real), q: (Real, Real, Real)) -> Option<Real> {
    let ((a, fa, da), (b, fb, db)) = (p, q);
    if !(fa.is_finite() && fb.is_finite() && da.is_finite() && db.is_finite()) {
        return None;
    }
    let d1 = da + db - 3.0 * (fa - fb) / (a - b);
    let disc = d1 * d1 - da * db;
    if disc.is_nan() || disc < 0.0 {
        return None;
    }
    let d2 = (b - a).signum() * disc.sqrt();
    let c = b - (b - a) * (db + d2 - d1) / (db - da + 2.0 * d2);
    c.is_finite().then_some(c)
}

fn dot(a: &[Real], b: &[Real]) -> Real {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn norm(a: &[Real]) -> Real {
    dot(a, a).sqrt()
}

fn inf_norm(a: &[Real]) -> Real {
    a.iter().fold(0.0, |m: Real, v| m.max(v.abs()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn go(
        x0: Vec<Real>,
        fg: impl FnMut(&[Real], &mut [Real]) -> Real,
        settings: &LbfgsSettings,
    ) -> Minimum {
        minimize(x0, fg, settings, |_| ControlFlow::Continue(()))
    }

    fn rosenbrock(x: &[Real], g: &mut [Real]) -> Real {
        let mut f = 0.0;
        g.fill(0.0);
        for i in 0..x.len() - 1 {
            let (a, b) = (x[i], x[i + 1]);
            f += 100.0 * (b - a * a).powi(2) + (1.0 - a).powi(2);
            g[i] += -400.0 * a * (b - a * a) - 2.0 * (1.0 - a);
            g[i + 1] += 200.0 * (b - a * a);
        }
        f
    }

    #[test]
    fn rosenbrock_converges_and_never_goes_uphill() {
        let settings = LbfgsSettings {
            g_tol: 1e-9,
            f_tol: 0.0,
            ..LbfgsSettings::default()
        };
        let mut trace = Vec::new();
        let min = minimize(vec![-1.2, 1.0, -0.5, 0.8], rosenbrock, &settings, |it| {
            trace.push(it.f);
            ControlFlow::Continue(())
        });
        assert!(min.stop.converged(), "{:?}", min.stop);
        for xi in &min.x {
            assert!((xi - 1.0).abs() < 1e-6, "x = {:?}", min.x);
        }
        assert!(trace.windows(2).all(|w| w[1] <= w[0]), "{trace:?}");
        assert!(min.iterations < 200, "{} iterations", min.iterations);
    }

    #[test]
    fn ill_conditioned_quadratic() {
        // f = Σ 10^(i) x_i² / 2, condition 1e6.
        let fg = |x: &[Real], g: &mut [Real]| {
            let mut f = 0.0;
            for (i, (xi, gi)) in x.iter().zip(g.iter_mut()).enumerate() {
                let c = 10f64.powi(i as i32);
                *gi = c * xi;
                f += 0.5 * c * xi * xi;
            }
            f
        };
        let settings = LbfgsSettings {
            g_tol: 1e-10,
            f_tol: 0.0,
            ..LbfgsSettings::default()
        };
        let min = go(vec![1.0; 7], fg, &settings);
        assert!(min.stop.converged(), "{:?}", min.stop);
        assert!(min.x.iter().all(|v| v.abs() < 1e-8), "{:?}", min.x);
    }

    #[test]
    fn infinite_values_are_avoided_and_nan_start_stops() {
        // f = x + 1/x on x > 0, +∞ (NaN) elsewhere; minimum at 1. A first step of 10 overshoots.
        let fg = |x: &[Real], g: &mut [Real]| {
            g[0] = 1.0 - 1.0 / (x[0] * x[0]);
            if x[0] > 0.0 {
                x[0] + 1.0 / x[0]
            } else {
                Real::NAN
            }
        };
        let settings = LbfgsSettings {
            first_step: 10.0,
            g_tol: 1e-10,
            ..LbfgsSettings::default()
        };
        let min = go(vec![0.2], fg, &settings);
        assert!((min.x[0] - 1.0).abs() < 1e-6, "{:?} {:?}", min.x, min.stop);
        let min = go(vec![-1.0], fg, &settings);
        assert_eq!(min.stop, Stop::NonFiniteStart);
        assert_eq!(min.x, vec![-1.0]);
    }

    #[test]
    fn budget_cancel_and_empty() {
        let settings = LbfgsSettings {
            max_iterations: 3,
            ..LbfgsSettings::default()
        };
        let min = go(vec![-1.2, 1.0], rosenbrock, &settings);
        assert_eq!((min.stop, min.iterations), (Stop::MaxIterations, 3));
        let mut calls = 0;
        let min = minimize(
            vec![-1.2, 1.0],
            rosenbrock,
            &LbfgsSettings::default(),
            |it| {
                calls += 1;
                if it.iteration == 2 {
                    ControlFlow::Break(())
                } else {
                    ControlFlow::Continue(())
                }
            },
        );
        assert_eq!((min.stop, min.iterations, calls), (Stop::Cancelled, 2, 3));
        let min = go(Vec::new(), |_, _| 1.0, &LbfgsSettings::default());
        assert_eq!((min.stop, min.f), (Stop::Gradient, 1.0));
    }

    #[test]
    fn a_run_paused_at_every_step_takes_the_steps_of_one_run() {
        let settings = LbfgsSettings::default();
        let whole = go(vec![-1.2, 1.0], rosenbrock, &settings);
        assert!(whole.stop.converged() && whole.iterations > 20);
        let mut run = Lbfgs::new(vec![-1.2, 1.0], settings);
        let mut calls = 0;
        // Break at the first report of every call: at the start, then after each step.
        while run.finished().is_none() {
            calls += 1;
            let stop = run.run(rosenbrock, |_| ControlFlow::Break(()));
            assert!(stop == Stop::Cancelled || run.finished() == Some(stop));
            assert!(calls <= whole.iterations + 2, "no progress across calls");
        }
        // The start, one call per step, and one that runs the tests after the last step.
        assert_eq!(calls, whole.iterations + 2);
        assert_eq!(
            run.run(rosenbrock, |_| ControlFlow::Continue(())),
            whole.stop
        );
        let paused = run.into_minimum();
        assert_eq!(paused, whole, "bit-identical to the uninterrupted run");
    }
}
