//! The optimisation and the clones of `vap reproduce`, measured so that the numbers say what
//! they seem to say (docs/reproduction.md, "The optimisation" and "Cloning").
//!
//! - [`optimisation`]: each shape's demonstrations as one set, optimised with `vap optimize`'s
//!   defaults (n = 20, N-Bernstein at the set's δ*, α = 5e-4, β = 50, the shape clone). Max κ
//!   is reported for the demonstrations' cloned encodings (their average), the optimiser's
//!   start (the encoding of the mean of the cloned demonstrations) and the optimum — over all
//!   samples, and over the samples that move: speed at least [`REST_SPEED`] × the curve's
//!   median speed (each curve by its own speed, as `vap optimize --min-speed` counts). The
//!   reduction against the demonstrations' average is what `vap optimize` reports; the
//!   optimiser's own gain is the reduction from its start; the rest are what is left of both
//!   when the hooks at rest (κ of 10²–10⁴ /mm within a few samples of the ends) are left out.
//!   The same run with the paper's cosine clone is given beside it.
//! - [`clone_moves`]: one demonstration per shape (and the bundled `passage` example) encoded at
//!   n = 20, its sink moved by [`SINK_STEP`] × its extent in 8 directions, and cloned by the
//!   shape-keeping and by the cosine method: the farthest any decoded curve point moves, over
//!   the extent, and whether both ends are where they must be to 1e-9 × the extent.

use std::fmt::Write as _;

use nalgebra::DMatrix;
use rayon::prelude::*;
use serde::Serialize;
use vap_core::clone::{CloneMethod, clone_to_sink_in};
use vap_core::delta::encode_auto;
use vap_core::demo::uniform_grid;
use vap_core::geometry::curvature;
use vap_core::near::extent;
use vap_core::optimize::{OptimizeOptions, SetProblem};
use vap_core::{Basis, Demonstration, Encoding, Endpoints, ErrorMeasures, Real};

use super::stats::{median, num, pct};
use crate::error::{CliError, Result};

/// The order of the optimisation and of the clones (`vap optimize`'s default).
pub const ORDER: usize = 20;
/// Samples slower than this × the curve's median speed are "at rest".
pub const REST_SPEED: Real = 0.05;
/// The sink moves by this × the extent.
pub const SINK_STEP: Real = 0.05;
/// Directions of the sink move, evenly spaced.
pub const DIRECTIONS: usize = 8;
/// The largest curve movement over the extent the shape clone should stay within, for a sink
/// move of [`SINK_STEP`] × extent.
pub const MOVE_TARGET: Real = 0.25;
/// Ends are exact when within this × the extent of where they must be.
pub const END_TOLERANCE: Real = 1e-9;

/// Max κ (1/mm) of the demonstrations (their average), the start and the optimum.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Kappas {
    pub demos: Real,
    pub start: Real,
    pub optimum: Real,
}

impl Kappas {
    /// 100·(1 − optimum/demos): what `vap optimize` reports as the reduction.
    pub fn vs_demos_pct(&self) -> Real {
        reduction(self.optimum, self.demos)
    }

    /// 100·(1 − optimum/start): what the optimiser itself gained.
    pub fn own_gain_pct(&self) -> Real {
        reduction(self.optimum, self.start)
    }

    /// 100·(1 − start/demos): what averaging the cloned demonstrations gained before it.
    pub fn averaging_pct(&self) -> Real {
        reduction(self.start, self.demos)
    }
}

fn reduction(a: Real, b: Real) -> Real {
    if b > 0.0 && b.is_finite() && a.is_finite() {
        100.0 * (1.0 - a / b)
    } else {
        Real::NAN
    }
}

/// Picks one of a row's [`Kappas`].
type KappasOf = fn(&OptRow) -> Kappas;

/// One shape's set.
#[derive(Debug, Clone, Serialize)]
pub struct OptRow {
    pub shape: String,
    /// Shape clone, every sample.
    pub all: Kappas,
    /// Shape clone, the samples that move.
    pub moving: Kappas,
    /// Cosine clone, every sample.
    pub cosine_all: Kappas,
    /// Cosine clone, the samples that move.
    pub cosine_moving: Kappas,
    /// L_Recons at the start and at the optimum (shape clone), mm².
    pub recons_start: Real,
    pub recons_optimum: Real,
    pub iterations: usize,
    pub converged: bool,
}

/// The optimisation of every shape's set.
#[derive(Debug, Clone, Serialize)]
pub struct Optimisation {
    pub order: usize,
    pub rest_speed: Real,
    pub rows: Vec<OptRow>,
    /// Sets the core refused (shape, message).
    pub failed: Vec<(String, String)>,
}

/// The farthest [`REST_SPEED`]-filtered (or, with `rest` = 0, plain) max κ of a curve given by
/// its points in `basis`, on the grid.
fn max_kappa(
    basis: &Basis,
    points: &DMatrix<Real>,
    grid: &[Real],
    rest: Real,
) -> vap_core::Result<Real> {
    let enc = Encoding::from_points(
        basis.clone(),
        Endpoints::Pinned,
        points.clone(),
        ErrorMeasures::of(&DMatrix::zeros(points.nrows(), 1)),
    )?;
    let dec = enc.decode_with_derivatives(grid, 1.0)?;
    let kappa = curvature(&dec.velocity, &dec.acceleration)?;
    let speeds: Vec<Real> = dec.velocity.column_iter().map(|c| c.norm()).collect();
    // The floor as `vap optimize --min-speed` takes it: rest × the upper median speed.
    let mut sorted = speeds.clone();
    sorted.sort_by(Real::total_cmp);
    let floor = rest * sorted.get(sorted.len() / 2).copied().unwrap_or(0.0);
    Ok(kappa
        .iter()
        .zip(&speeds)
        .filter(|(_, s)| **s >= floor)
        .map(|(k, _)| *k)
        .fold(0.0, Real::max))
}

/// Optimises one set with one clone method: max κ over all samples and over the moving ones.
fn optimise_set(
    set: &[Demonstration],
    method: CloneMethod,
) -> vap_core::Result<(Kappas, Kappas, Real, Real, usize, bool)> {
    let opts = OptimizeOptions {
        order: ORDER,
        clone_method: method,
        ..OptimizeOptions::default()
    };
    let problem = SetProblem::new(set, &opts)?;
    let out = problem.optimize(|_| std::ops::ControlFlow::Continue(()))?;
    let grid = problem.grid();
    let basis = problem.basis();
    let measure = |rest: Real| -> vap_core::Result<Kappas> {
        let demos = problem
            .clones()
            .iter()
            .map(|c| max_kappa(basis, &c.points, grid, rest))
            .collect::<vap_core::Result<Vec<_>>>()?;
        Ok(Kappas {
            demos: demos.iter().sum::<Real>() / demos.len().max(1) as Real,
            start: max_kappa(basis, &problem.start(), grid, rest)?,
            optimum: max_kappa(basis, out.encoding.points(), grid, rest)?,
        })
    };
    Ok((
        measure(0.0)?,
        measure(REST_SPEED)?,
        out.start.recons,
        out.recons,
        out.iterations,
        out.converged,
    ))
}

/// [`Optimisation`] of each (shape, demonstrations) set (module docs).
pub fn optimisation(sets: &[(String, Vec<Demonstration>)]) -> Result<Optimisation> {
    let results: Vec<(String, vap_core::Result<OptRow>)> = sets
        .par_iter()
        .map(|(shape, set)| {
            let row = (|| {
                let (all, moving, recons_start, recons_optimum, iterations, converged) =
                    optimise_set(set, CloneMethod::Shape)?;
                let (cosine_all, cosine_moving, ..) = optimise_set(set, CloneMethod::Cosine)?;
                Ok(OptRow {
                    shape: shape.clone(),
                    all,
                    moving,
                    cosine_all,
                    cosine_moving,
                    recons_start,
                    recons_optimum,
                    iterations,
                    converged,
                })
            })();
            (shape.clone(), row)
        })
        .collect();
    let mut rows = Vec::new();
    let mut failed = Vec::new();
    for (shape, r) in results {
        match r {
            Ok(row) => rows.push(row),
            Err(e) => failed.push((shape, e.to_string())),
        }
    }
    Ok(Optimisation {
        order: ORDER,
        rest_speed: REST_SPEED,
        rows,
        failed,
    })
}

/// One shape's 8 sink moves.
#[derive(Debug, Clone, Serialize)]
pub struct CloneRow {
    pub shape: String,
    /// The farthest curve movement over the extent, per direction: shape clone, cosine clone.
    pub shape_moved: Vec<Real>,
    pub cosine_moved: Vec<Real>,
    /// Moves whose clone starts at the source and ends at the new sink to 1e-9 × extent.
    pub shape_exact: usize,
    pub cosine_exact: usize,
}

impl CloneRow {
    pub fn worst_shape(&self) -> Real {
        self.shape_moved.iter().copied().fold(0.0, Real::max)
    }

    pub fn worst_cosine(&self) -> Real {
        self.cosine_moved.iter().copied().fold(0.0, Real::max)
    }
}

/// The sink moves of every shape.
#[derive(Debug, Clone, Serialize)]
pub struct CloneMoves {
    pub order: usize,
    pub step: Real,
    pub rows: Vec<CloneRow>,
}

impl CloneMoves {
    /// Every move's movement, shape clone then cosine.
    fn all(&self) -> (Vec<Real>, Vec<Real>) {
        (
            self.rows
                .iter()
                .flat_map(|r| r.shape_moved.iter().copied())
                .collect(),
            self.rows
                .iter()
                .flat_map(|r| r.cosine_moved.iter().copied())
                .collect(),
        )
    }
}

/// Distance of a decoded end from where it must be, over the extent.
fn end_miss(curve: &DMatrix<Real>, j: usize, want: &[Real], ext: Real) -> Real {
    let miss = (0..curve.nrows())
        .map(|c| (curve[(c, j)] - want[c]).powi(2))
        .sum::<Real>()
        .sqrt();
    if ext > 0.0 { miss / ext } else { miss }
}

/// The 8 moves of one demonstration.
fn moves_of(shape: &str, demo: &Demonstration) -> vap_core::Result<CloneRow> {
    let (enc, _) = encode_auto(demo, ORDER, Endpoints::Pinned)?;
    let p = enc.points();
    let (d, n) = (p.nrows(), p.ncols() - 1);
    let ext = extent(demo.positions());
    let grid = uniform_grid(1000);
    let before = enc.decode(&grid)?;
    let source: Vec<Real> = p.column(0).iter().copied().collect();
    let mut row = CloneRow {
        shape: shape.to_owned(),
        shape_moved: Vec::new(),
        cosine_moved: Vec::new(),
        shape_exact: 0,
        cosine_exact: 0,
    };
    for k in 0..DIRECTIONS {
        let angle = std::f64::consts::TAU * k as Real / DIRECTIONS as Real;
        let mut sink: Vec<Real> = p.column(n).iter().copied().collect();
        // Moves in the plane of the first two dims (LASA and the examples are planar).
        sink[0] += SINK_STEP * ext * angle.cos();
        if d > 1 {
            sink[1] += SINK_STEP * ext * angle.sin();
        }
        for method in [CloneMethod::Shape, CloneMethod::Cosine] {
            // The shape clone weighs its similarity by the movement's extent (the editor and
            // `vap clone` do the same); the cosine clone has no such input.
            let given = (method == CloneMethod::Shape).then_some(ext);
            let cloned = clone_to_sink_in(p, &sink, method, given)?;
            let moved = Encoding::from_points(
                enc.basis().clone(),
                Endpoints::Pinned,
                cloned.points,
                enc.error(),
            )?
            .decode(&grid)?;
            let far = (&moved - &before)
                .column_iter()
                .map(|c| c.norm())
                .fold(0.0, Real::max);
            let far = if ext > 0.0 { far / ext } else { far };
            let exact = end_miss(&moved, 0, &source, ext) <= END_TOLERANCE
                && end_miss(&moved, grid.len() - 1, &sink, ext) <= END_TOLERANCE;
            if method == CloneMethod::Shape {
                row.shape_moved.push(far);
                row.shape_exact += usize::from(exact);
            } else {
                row.cosine_moved.push(far);
                row.cosine_exact += usize::from(exact);
            }
        }
    }
    Ok(row)
}

/// [`CloneMoves`] of the given (name, demonstration) pairs and the bundled `passage` example.
pub fn clone_moves(demos: &[(String, Demonstration)]) -> Result<CloneMoves> {
    let mut all: Vec<(String, Demonstration)> = demos.to_vec();
    if let Some(spec) = vap_core::synth::example("passage") {
        let passage =
            vap_core::synth::synthesize(&spec).map_err(|e| CliError::core("passage", e))?;
        all.push(("passage (example)".to_owned(), passage));
    }
    let rows = all
        .par_iter()
        .map(|(name, demo)| moves_of(name, demo).map_err(|e| CliError::core(name, e)))
        .collect::<Result<Vec<_>>>()?;
    Ok(CloneMoves {
        order: ORDER,
        step: SINK_STEP,
        rows,
    })
}

/// The report's section on the optimisation.
pub fn report_optimisation(s: &mut String, o: &Optimisation) {
    let rows = &o.rows;
    let med = |f: &dyn Fn(&OptRow) -> Real| median(rows.iter().map(f).collect());
    let _ = writeln!(
        s,
        "\n## The optimisation, read honestly (n = {}, α = 5e-4, β = 50)\n",
        o.order
    );
    let _ = writeln!(
        s,
        "Each shape's demonstrations form one set, optimised as `vap optimize` does by default \
         (N-Bernstein at the set's δ*, the shape clone to the mean source and sink). Max κ in 1/mm \
         on the 1000-sample grid: the demonstrations' cloned encodings (their average), the \
         optimiser's start (the encoding of the mean of the cloned demonstrations, the exact \
         minimiser of L_Recons) and the optimum. *Moving*: samples at rest — speed below {} × \
         the curve's own median speed — are left out. `vs demos` = 100·(1 − κ_opt/κ_demos), the \
         figure `vap optimize` reports; `own` = 100·(1 − κ_opt/κ_start), what the optimiser \
         itself gained.\n",
        o.rest_speed
    );
    let _ = writeln!(
        s,
        "| median over {} shapes | κ demos | κ start | κ optimum | vs demos | start vs demos (averaging alone) | own (start → optimum) |\n|---|---|---|---|---|---|---|",
        rows.len()
    );
    let lines: [(&str, KappasOf); 4] = [
        ("shape clone, all samples", |r| r.all),
        ("shape clone, moving samples", |r| r.moving),
        ("cosine clone, all samples", |r| r.cosine_all),
        ("cosine clone, moving samples", |r| r.cosine_moving),
    ];
    for (name, k) in lines {
        let _ = writeln!(
            s,
            "| {name} | {} | {} | {} | {} | {} | {} |",
            num(med(&|r| k(r).demos)),
            num(med(&|r| k(r).start)),
            num(med(&|r| k(r).optimum)),
            pct(med(&|r| k(r).vs_demos_pct())),
            pct(med(&|r| k(r).averaging_pct())),
            pct(med(&|r| k(r).own_gain_pct())),
        );
    }
    let _ = writeln!(
        s,
        "\nPer shape (shape clone): max κ demos → start → optimum, all samples | moving samples; \
         L_Recons start → optimum (mm²).\n"
    );
    let _ = writeln!(
        s,
        "| shape | all: demos | start | optimum | vs demos | own | moving: demos | start | optimum | vs demos | own | L_Recons start → optimum | iterations |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|"
    );
    for r in rows {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} → {} | {}{} |",
            r.shape,
            num(r.all.demos),
            num(r.all.start),
            num(r.all.optimum),
            pct(r.all.vs_demos_pct()),
            pct(r.all.own_gain_pct()),
            num(r.moving.demos),
            num(r.moving.start),
            num(r.moving.optimum),
            pct(r.moving.vs_demos_pct()),
            pct(r.moving.own_gain_pct()),
            num(r.recons_start),
            num(r.recons_optimum),
            r.iterations,
            if r.converged { "" } else { " (budget)" },
        );
    }
    for (shape, e) in &o.failed {
        let _ = writeln!(s, "\n{shape}: not optimised ({e}).");
    }
}

/// The report's section on the clones.
pub fn report_clones(s: &mut String, c: &CloneMoves) {
    let (shape, cosine) = c.all();
    let moves = shape.len();
    let worst = |v: &[Real]| v.iter().copied().fold(0.0, Real::max);
    let within = |v: &[Real]| v.iter().filter(|x| **x <= MOVE_TARGET).count();
    let exact_shape: usize = c.rows.iter().map(|r| r.shape_exact).sum();
    let exact_cosine: usize = c.rows.iter().map(|r| r.cosine_exact).sum();
    let _ = writeln!(
        s,
        "\n## Cloning: {moves} sink moves of {} × the extent\n",
        c.step
    );
    let _ = writeln!(
        s,
        "Demo 1 of every shape and the bundled `passage` example, encoded at n = {} (N-Bernstein, \
         δ*, pinned); the sink moved by {} × the path's extent (its bounding-box diagonal) in {} \
         directions 45° apart, then cloned by the shape clone (the default) and by the paper's \
         cosine clone. *Moved*: the farthest any point of the decoded curve moves, over the \
         extent (the sink itself moves {}). *Ends exact*: the clone starts at the source and \
         ends at the new sink to {:e} × the extent.\n",
        c.order, c.step, DIRECTIONS, c.step, END_TOLERANCE
    );
    let _ = writeln!(
        s,
        "| all {moves} moves | worst moved | median moved | moves within {MOVE_TARGET} | ends exact |\n|---|---|---|---|---|"
    );
    let _ = writeln!(
        s,
        "| shape clone | {} | {} | {}/{moves} | {exact_shape}/{moves} |",
        num(worst(&shape)),
        num(median(shape.clone())),
        within(&shape)
    );
    let _ = writeln!(
        s,
        "| cosine clone | {} | {} | {}/{moves} | {exact_cosine}/{moves} |",
        num(worst(&cosine)),
        num(median(cosine.clone())),
        within(&cosine)
    );
    let _ = writeln!(
        s,
        "\n| shape | worst moved, shape | worst moved, cosine | ends exact shape / cosine |\n|---|---|---|---|"
    );
    for r in &c.rows {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {}/{} · {}/{} |",
            r.shape,
            num(r.worst_shape()),
            num(r.worst_cosine()),
            r.shape_exact,
            r.shape_moved.len(),
            r.cosine_exact,
            r.cosine_moved.len()
        );
    }
}

/// Plain words on the optimisation and the clones, for the verdicts.
pub fn verdicts(s: &mut String, o: &Optimisation, c: &CloneMoves) {
    let rows = &o.rows;
    let med = |f: &dyn Fn(&OptRow) -> Real| median(rows.iter().map(f).collect());
    if !rows.is_empty() {
        let _ = writeln!(
            s,
            "- **The optimisation lowers max κ** (Table I): against the demonstrations' average \
             the median reduction over the sets is {} (mean {}; cosine clone: {}), but averaging \
             the cloned demonstrations alone, before the optimiser moves, already gives {}; the \
             optimiser's own gain is {}. With the samples at rest left out (speed < {} × median), \
             the reduction is {} and the optimiser's own gain {}, and on {} of {} sets the \
             optimum's max κ over the moving samples is higher than its start's — the large \
             figures are mostly the hooks at rest.",
            pct(med(&|r| r.all.vs_demos_pct())),
            pct(rows.iter().map(|r| r.all.vs_demos_pct()).sum::<Real>() / rows.len() as Real),
            pct(med(&|r| r.cosine_all.vs_demos_pct())),
            pct(med(&|r| r.all.averaging_pct())),
            pct(med(&|r| r.all.own_gain_pct())),
            o.rest_speed,
            pct(med(&|r| r.moving.vs_demos_pct())),
            pct(med(&|r| r.moving.own_gain_pct())),
            rows.iter()
                .filter(|r| r.moving.optimum > r.moving.start)
                .count(),
            rows.len(),
        );
    }
    let (shape, cosine) = c.all();
    let worst = |v: &[Real]| v.iter().copied().fold(0.0, Real::max);
    let exact: usize = c.rows.iter().map(|r| r.shape_exact).sum();
    let _ = writeln!(
        s,
        "- **Cloning keeps the shape** ({} sink moves of {} × extent): the shape clone moves no \
         curve point by more than {} × the extent ({} the target {MOVE_TARGET}), ends exact on \
         {exact}/{}; the cosine clone's worst is {} × the extent.",
        shape.len(),
        c.step,
        num(worst(&shape)),
        if worst(&shape) <= MOVE_TARGET {
            "within"
        } else {
            "over"
        },
        shape.len(),
        num(worst(&cosine)),
    );
}
