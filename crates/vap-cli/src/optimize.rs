//! `vap optimize`: one encoding for a set of demonstrations (docs/method.md §9, eq. 13), and Table I's
//! ablation.
//!
//! Every demonstration of every file forms one set (a LASA `.mat` holds 7). The JSON names of
//! docs/method.md §13 are fixed: `max_curvature` and `energy` ({`demos_mean`, `optimized`,
//! `reduction_pct`}), `recons` and `points` (n+1 arrays of d numbers, source first); the other
//! fields are extensions. `max_curvature` is `null` for one-dimensional data (run with
//! `--alpha 0`; curvature needs two dims). With `--ablation` the output is an array of three such
//! objects, for (α, β) = (5e-4, 50), (5e-4, 0), (0, 50), run in parallel.
//!
//! Progress goes to stderr — a line every [`PROGRESS_EVERY`] iterations and one at the end —
//! with `--progress`, or by default when stderr is a terminal; stdout carries only the result.

use std::fmt::Write as _;
use std::io::IsTerminal as _;
use std::ops::ControlFlow;
use std::time::Instant;

use rayon::prelude::*;
use serde::Serialize;
use vap_core::near::Fit;
use vap_core::optimize::{
    ABLATION, Comparison, OptimizeOptions, Optimized, SetBasis, SetProblem, Terms,
};
use vap_core::{Demonstration, Real};

use crate::args::{DeltaArg, check_basis_size};
use crate::cli::{FitName, OptimizeArgs, SetBasisName};
use crate::error::{CliError, Result};
use crate::input::{self, Job, Pick};
use crate::output::{fmt_num, shown, shown_list, to_json};

/// Iterations between two progress lines.
pub const PROGRESS_EVERY: usize = 25;

/// {`demos_mean`, `optimized`, `reduction_pct`} (docs/method.md §13).
#[derive(Debug, Clone, Copy, Serialize)]
struct ComparisonJson {
    demos_mean: Real,
    optimized: Real,
    reduction_pct: Real,
}

impl From<Comparison> for ComparisonJson {
    fn from(c: Comparison) -> Self {
        Self {
            demos_mean: c.demos_mean,
            optimized: c.optimized,
            reduction_pct: c.reduction_pct,
        }
    }
}

/// The terms of eq. 13 at one set of points.
#[derive(Debug, Clone, Copy, Serialize)]
struct TermsJson {
    recons: Real,
    energy: Real,
    max_curvature: Option<Real>,
    objective: Real,
}

impl From<Terms> for TermsJson {
    fn from(t: Terms) -> Self {
        Self {
            recons: t.recons,
            energy: t.energy,
            max_curvature: t.max_curvature,
            objective: t.objective,
        }
    }
}

/// One `vap optimize --json` object. The first four fields are docs/method.md §13's.
#[derive(Debug, Clone, Serialize)]
struct OptimizeJson {
    max_curvature: Option<ComparisonJson>,
    energy: ComparisonJson,
    recons: Real,
    points: Vec<Vec<Real>>,
    alpha: Real,
    beta: Real,
    min_speed: Real,
    basis: &'static str,
    order: usize,
    delta: Option<Real>,
    delta_auto: bool,
    clone_method: &'static str,
    /// `free` or `near`: how the members and the start were fitted.
    fit: &'static str,
    /// The optimum's farthest VAP from the path of the mean of the cloned demonstrations, over
    /// that path's extent.
    reach: Real,
    /// The reach asked of a near fit.
    #[serde(skip_serializing_if = "Option::is_none")]
    reach_limit: Option<Real>,
    files: Vec<String>,
    demos: usize,
    dims: Vec<String>,
    samples: usize,
    source: Vec<Real>,
    sink: Vec<Real>,
    /// The terms at the start (the encoding of the mean of the cloned demonstrations) and at
    /// the optimum.
    start: TermsJson,
    optimum: TermsJson,
    iterations: usize,
    evaluations: usize,
    converged: bool,
    stop: &'static str,
}

/// One optimisation and what it was run on.
#[derive(Debug, Clone)]
struct Run {
    alpha: Real,
    beta: Real,
    problem: SetProblem,
    out: Optimized,
    seconds: Real,
}

/// `vap optimize`: the text (JSON or summary) to print.
pub fn run(args: &OptimizeArgs) -> std::result::Result<String, Vec<CliError>> {
    let jobs = input::load_jobs(&args.files, &args.read.hints(), Pick::All)?;
    check_dims(&jobs).map_err(|e| vec![e])?;
    let label = files_label(args);
    let samples = args.samples.unwrap_or_else(|| {
        jobs.iter()
            .map(|j| j.demo.sample_count())
            .max()
            .unwrap_or(0)
    });
    check_basis_size(samples, args.order).map_err(|e| vec![CliError::other(&label, e)])?;
    check_samples(&jobs, args).map_err(|e| vec![e])?;
    let demos: Vec<Demonstration> = jobs.iter().map(|j| j.demo.clone()).collect();
    let weights: Vec<(Real, Real)> = if args.ablation {
        ABLATION.to_vec()
    } else {
        vec![(args.alpha, args.beta)]
    };
    let progress = args.progress || std::io::stderr().is_terminal();
    let runs = weights
        .par_iter()
        .map(|&(alpha, beta)| run_one(&demos, args, alpha, beta, progress))
        .collect::<vap_core::Result<Vec<Run>>>()
        .map_err(|e| vec![set_error(&label, e, args)])?;
    let files: Vec<String> = args.files.iter().map(|f| f.display().to_string()).collect();
    let dims = jobs
        .first()
        .map(|j| j.demo.dims().to_vec())
        .unwrap_or_default();
    if args.document {
        let run = runs
            .first()
            .ok_or_else(|| vec![CliError::other(&label, "no optimisation ran".to_owned())])?;
        return optimum_document(run, &demos, &dims, &label).map_err(|e| vec![e]);
    }
    if args.json {
        let objects: Vec<OptimizeJson> = runs
            .iter()
            .map(|r| to_object(r, args, &files, &dims, demos.len()))
            .collect();
        return match objects.as_slice() {
            [one] if !args.ablation => to_json(one),
            all => to_json(&all),
        }
        .map_err(|e| vec![e]);
    }
    let mut text = String::new();
    if let Some(first) = runs.first() {
        header(&mut text, first, &label, &dims, demos.len(), args);
    }
    if args.ablation {
        ablation_table(&mut text, &runs);
    } else {
        for r in &runs {
            summary(&mut text, r, &dims);
        }
    }
    Ok(text)
}

/// `vap optimize --document`: the optimum as a VAP document, as JSON text (no line break). Its
/// samples are the mean of the cloned demonstrations on the common grid, over their mean
/// duration — what the editor opens for an optimised set.
fn optimum_document(
    run: &Run,
    demos: &[Demonstration],
    dims: &[String],
    label: &str,
) -> Result<String> {
    let duration =
        demos.iter().map(Demonstration::duration_secs).sum::<Real>() / demos.len().max(1) as Real;
    let times = run.problem.grid().iter().map(|&u| u * duration).collect();
    let name = format!("optimised set ({} demos)", demos.len());
    let mean = Demonstration::new(&name, dims.to_vec(), times, run.problem.target())
        .map_err(|e| CliError::other(label, e.to_string()))?;
    let record = vap_io::encoded::FitRecord {
        // The optimum is a set of points, not a fit.
        fit: Fit::Free,
        reach: None,
        reach_limit: None,
        delta_auto: run.problem.delta_searched(),
    };
    let doc =
        vap_io::encoded::document_of(&mean, &run.out.encoding, &record).map_err(CliError::from)?;
    crate::output::json_text(&doc)
}

/// Prepares and optimises the set at one (α, β).
fn run_one(
    demos: &[Demonstration],
    args: &OptimizeArgs,
    alpha: Real,
    beta: Real,
    show_progress: bool,
) -> vap_core::Result<Run> {
    let started = Instant::now();
    let basis = match (args.basis, args.delta) {
        (SetBasisName::Bernstein, _) => SetBasis::Bernstein,
        (SetBasisName::Nbernstein, Some(DeltaArg::Fixed(delta))) => {
            SetBasis::NBernstein { delta: Some(delta) }
        }
        (SetBasisName::Nbernstein, None | Some(DeltaArg::Auto)) => {
            SetBasis::NBernstein { delta: None }
        }
    };
    let opts = OptimizeOptions {
        order: args.order,
        basis,
        alpha,
        beta,
        clone_method: args.method.into(),
        fit: args.fit.into(),
        reach: args.reach,
        samples: args.samples,
        max_iterations: args.max_iterations,
        min_speed: args.min_speed,
        ..OptimizeOptions::default()
    };
    let problem = SetProblem::new(demos, &opts)?;
    let out = problem.optimize(|p| {
        if show_progress && p.iteration > 0 && p.iteration % PROGRESS_EVERY == 0 {
            progress_line(
                &format!(
                    "iteration {}/{}, objective {}",
                    p.iteration,
                    p.max_iterations,
                    fmt_num(p.objective)
                ),
                alpha,
                beta,
            );
        }
        ControlFlow::Continue(())
    })?;
    let seconds = started.elapsed().as_secs_f64();
    if show_progress {
        progress_line(
            &format!(
                "done: {} iterations ({}), objective {}, {} s",
                out.iterations,
                out.stop.name(),
                fmt_num(out.terms.objective),
                fmt_num(seconds)
            ),
            alpha,
            beta,
        );
    }
    Ok(Run {
        alpha,
        beta,
        problem,
        out,
        seconds,
    })
}

/// One progress line on stderr (whole lines, so parallel runs do not interleave mid-line).
fn progress_line(what: &str, alpha: Real, beta: Real) {
    use std::io::Write as _;
    let line = format!(
        "optimize (α = {}, β = {}): {what}\n",
        fmt_num(alpha),
        fmt_num(beta)
    );
    // Progress is a courtesy: a closed stderr is not a reason to stop.
    let _ = std::io::stderr().lock().write_all(line.as_bytes());
}

/// All demonstrations must have the dims of the first; the error names the file that differs.
fn check_dims(jobs: &[Job]) -> Result<()> {
    let Some(first) = jobs.first() else {
        return Ok(());
    };
    let want = first.demo.dim_count();
    if let Some(bad) = jobs.iter().find(|j| j.demo.dim_count() != want) {
        return Err(CliError::other(
            &bad.file,
            format!(
                "demonstration {} has {} dims ({}), but {} demonstration {} has {} ({}): a set \
                 needs the same dims throughout",
                bad.demo_index,
                bad.demo.dim_count(),
                bad.demo.dims().join(", "),
                first.file,
                first.demo_index,
                want,
                first.demo.dims().join(", "),
            ),
        ));
    }
    Ok(())
}

/// Every demonstration, and the common grid, needs n + 1 samples; the error names the file (or
/// the option).
fn check_samples(jobs: &[Job], args: &OptimizeArgs) -> Result<()> {
    let needed = args.order + 1;
    if let Some(bad) = jobs.iter().find(|j| j.demo.sample_count() < needed) {
        return Err(CliError::core(
            &bad.file,
            vap_core::CoreError::TooFewSamples {
                order: args.order,
                needed,
                samples: bad.demo.sample_count(),
            },
        ));
    }
    match args.samples {
        Some(m) if m < needed => Err(CliError::core(
            format!("--samples {m}"),
            vap_core::CoreError::TooFewSamples {
                order: args.order,
                needed,
                samples: m,
            },
        )),
        _ => Ok(()),
    }
}

/// An error of the set's optimisation; where the user can do something about it, the options
/// that do it.
fn set_error(label: &str, e: vap_core::CoreError, args: &OptimizeArgs) -> CliError {
    match e {
        vap_core::CoreError::MeanStopsAndTurns => CliError::other(
            label,
            format!(
                "the mean of the set stops and turns (zero speed, non-zero acceleration) at \
                 order {}, so its curvature is infinite: leave the slowest samples out of max κ \
                 (--min-speed 0.01), give curvature no weight (--alpha 0), or choose another \
                 --order",
                args.order
            ),
        ),
        other => CliError::core(label, other),
    }
}

/// What errors about the whole set are prefixed with: the file, or the files.
fn files_label(args: &OptimizeArgs) -> String {
    args.files
        .iter()
        .map(|f| f.display().to_string())
        .collect::<Vec<_>>()
        .join(", ")
}

fn to_object(
    r: &Run,
    args: &OptimizeArgs,
    files: &[String],
    dims: &[String],
    demos: usize,
) -> OptimizeJson {
    let enc = &r.out.encoding;
    OptimizeJson {
        max_curvature: r.out.max_curvature.map(Into::into),
        energy: r.out.energy.into(),
        recons: r.out.recons,
        points: enc
            .points()
            .column_iter()
            .map(|c| c.iter().copied().collect())
            .collect(),
        alpha: r.alpha,
        beta: r.beta,
        min_speed: args.min_speed,
        basis: enc.basis().kind().name(),
        order: enc.basis().order(),
        delta: enc.basis().kind().delta(),
        delta_auto: r.problem.delta_searched(),
        clone_method: vap_core::clone::CloneMethod::from(args.method).name(),
        fit: Fit::from(args.fit).name(),
        reach: r.out.reach,
        reach_limit: (args.fit == FitName::Near).then_some(args.reach),
        files: files.to_vec(),
        demos,
        dims: dims.to_vec(),
        samples: r.problem.grid().len(),
        source: r.problem.source().to_vec(),
        sink: r.problem.sink().to_vec(),
        start: r.out.start.into(),
        optimum: r.out.terms.into(),
        iterations: r.out.iterations,
        evaluations: r.out.evaluations,
        converged: r.out.converged,
        stop: r.out.stop.name(),
    }
}

/// The set and the basis (shared by every run).
fn header(
    out: &mut String,
    r: &Run,
    label: &str,
    dims: &[String],
    demos: usize,
    args: &OptimizeArgs,
) {
    let basis = r.out.encoding.basis();
    // Writing to a String cannot fail.
    let _ = writeln!(
        out,
        "set: {demos} demonstration{} from {}, {} dims ({}), grid of {} samples",
        if demos == 1 { "" } else { "s" },
        shown(label),
        dims.len(),
        shown_list(dims),
        r.problem.grid().len(),
    );
    let delta = match basis.kind().delta() {
        Some(d) if r.problem.delta_searched() => {
            format!(
                ", δ = {} (automatic, of the mean demonstration)",
                fmt_num(d)
            )
        }
        Some(d) => format!(", δ = {}", fmt_num(d)),
        None => String::new(),
    };
    let _ = writeln!(
        out,
        "basis: {}, order {}{delta}; cloned ({}) to source [{}], sink [{}]",
        basis.kind().name(),
        basis.order(),
        vap_core::clone::CloneMethod::from(args.method).name(),
        join_nums(r.problem.source()),
        join_nums(r.problem.sink()),
    );
    let _ = match args.fit {
        FitName::Near => writeln!(
            out,
            "fit: near (members and start with every VAP within {} × their path's extent)",
            fmt_num(args.reach)
        ),
        FitName::Free => writeln!(out, "fit: free"),
    };
}

/// One run: the comparison with the demonstrations and the points.
fn summary(out: &mut String, r: &Run, dims: &[String]) {
    let o = &r.out;
    let _ = writeln!(
        out,
        "α = {}, β = {}: {} iterations, {} ({}), {} s",
        fmt_num(r.alpha),
        fmt_num(r.beta),
        o.iterations,
        if o.converged {
            "converged"
        } else {
            "not converged"
        },
        o.stop.name(),
        fmt_num(r.seconds),
    );
    let _ = writeln!(
        out,
        "{:<16} {:>14} {:>14} {:>10}",
        "", "demos (mean)", "optimized", "reduction"
    );
    let mut row = |name: &str, c: Comparison| {
        let _ = writeln!(
            out,
            "{name:<16} {:>14} {:>14} {:>9}%",
            fmt_num(c.demos_mean),
            fmt_num(c.optimized),
            fmt_pct(c.reduction_pct),
        );
    };
    if let Some(k) = o.max_curvature {
        row("max curvature", k);
    }
    row("energy", o.energy);
    let _ = writeln!(
        out,
        "recons: {} (start {}); objective {} (start {})",
        fmt_num(o.recons),
        fmt_num(o.start.recons),
        fmt_num(o.terms.objective),
        fmt_num(o.start.objective),
    );
    let _ = writeln!(
        out,
        "reach: the farthest VAP at {} × the mean path's extent from it",
        fmt_num(o.reach)
    );
    let n = o.encoding.basis().order();
    let _ = write!(out, "{:>5}  {:<6}", "k", "role");
    for dim in dims {
        let _ = write!(out, " {:>14}", shown(dim));
    }
    out.push('\n');
    for (k, col) in o.encoding.points().column_iter().enumerate() {
        let role = match k {
            0 => "source",
            _ if k == n => "sink",
            _ => "vap",
        };
        let _ = write!(out, "{k:>5}  {role:<6}");
        for v in col.iter() {
            let _ = write!(out, " {:>14}", fmt_num(*v));
        }
        out.push('\n');
    }
}

/// Table I: one row per (α, β).
fn ablation_table(out: &mut String, runs: &[Run]) {
    let _ = writeln!(
        out,
        "{:>8} {:>6} | {:>11} {:>11} {:>7} | {:>11} {:>11} {:>7} | {:>11} {:>6} {:>8}",
        "α",
        "β",
        "κmax demos",
        "κmax opt",
        "red. %",
        "energy demos",
        "energy opt",
        "red. %",
        "recons",
        "iter",
        "time s"
    );
    for r in runs {
        let o = &r.out;
        let k = o.max_curvature;
        let cell = |v: Option<Real>| v.map_or_else(|| "-".to_string(), fmt_num);
        let _ = writeln!(
            out,
            "{:>8} {:>6} | {:>11} {:>11} {:>7} | {:>11} {:>11} {:>7} | {:>11} {:>6} {:>8}",
            fmt_num(r.alpha),
            fmt_num(r.beta),
            cell(k.map(|c| c.demos_mean)),
            cell(k.map(|c| c.optimized)),
            k.map_or_else(|| "-".to_string(), |c| fmt_pct(c.reduction_pct)),
            fmt_num(o.energy.demos_mean),
            fmt_num(o.energy.optimized),
            fmt_pct(o.energy.reduction_pct),
            fmt_num(o.recons),
            o.iterations,
            fmt_num(r.seconds),
        );
    }
}

fn fmt_pct(v: Real) -> String {
    format!("{v:.2}")
}

fn join_nums(v: &[Real]) -> String {
    v.iter().map(|x| fmt_num(*x)).collect::<Vec<_>>().join(", ")
}

#[cfg(test)]
mod tests {
    use clap::Parser as _;

    use super::*;
    use crate::cli::{Cli, Command};

    #[test]
    fn a_mean_that_stops_and_turns_names_the_options_that_help() {
        let cli = Cli::try_parse_from(["vap", "optimize", "a.csv", "--order", "1"]).unwrap();
        let Command::Optimize(args) = cli.command else {
            panic!("not optimize");
        };
        let e = set_error("a.csv", vap_core::CoreError::MeanStopsAndTurns, &args);
        assert_eq!(
            e.to_string(),
            "a.csv: the mean of the set stops and turns (zero speed, non-zero acceleration) at \
             order 1, so its curvature is infinite: leave the slowest samples out of max κ \
             (--min-speed 0.01), give curvature no weight (--alpha 0), or choose another --order"
        );
        // Other errors are the core's, named after the files.
        let e = set_error("a.csv", vap_core::CoreError::OrderTooSmall(0), &args);
        assert_eq!(
            e.to_string(),
            "a.csv: basis order must be at least 1, got 0"
        );
    }
}
