//! Warped attention timing in `vap reproduce` (docs/reproduction.md, "Attention timing";
//! docs/method.md §16): on every demonstration and order, N-Bernstein with the uniform timing,
//! with the warped timing (two numbers more, fitted with δ), with the uniform timing and one
//! more VAP (d numbers more: where else the warp's numbers could go), and the trajectory-fitted
//! DMP with K = n weights (one weight per dim more than the VAPs' n − 1, for the warp's two
//! numbers on 2-D data). All pinned, rmse over all samples and dims.
//!
//! Whether freer timings pay: a four-number timing — a second two-number warp fitted on top of
//! the first, u = W₂(W₁(t)), by the same search on the warped times (never worse than W₁ alone)
//! — against the places its two extra numbers could go instead: one more VAP with the
//! two-number warp (warped n+1), or two more uniform VAPs (uniform n+2; four numbers on 2-D
//! data).

use std::fmt::Write as _;

use rayon::prelude::*;
use serde::Serialize;
use vap_core::attention::{DEFAULT_EVALUATIONS, encode_warped, search_timing};
use vap_core::basis::Basis;
use vap_core::delta::encode_auto;
use vap_core::dmp::{Dmp, DmpParams};
use vap_core::encode::Encoder;
use vap_core::timing::Timing;
use vap_core::{Demonstration, Endpoints, Real};

use super::stats::{median, num, pct, table};
use crate::error::{CliError, Result};

/// One demonstration at one order.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct TimingRow {
    pub uniform: Real,
    pub warped: Real,
    /// The uniform timing at order n + 1.
    pub uniform_next: Real,
    /// The trajectory-fitted DMP, K = n.
    pub dmp_traj: Real,
    pub skew: Real,
    pub ends: Real,
    /// Fits the timing search made.
    pub evaluations: usize,
    /// Four timing numbers: a second warp on top of the first.
    pub warped_twice: Real,
    /// The two-number warp at order n + 1.
    pub warped_next: Real,
    /// The uniform timing at order n + 2.
    pub uniform_next2: Real,
}

/// One order over every demonstration.
#[derive(Debug, Clone, Serialize)]
pub struct TimingOrder {
    pub order: usize,
    /// Median rmse.
    pub uniform: Real,
    pub warped: Real,
    pub uniform_next: Real,
    pub dmp_traj: Real,
    /// Median over demonstrations of 100·(1 − e_warped/e_other).
    pub vs_uniform_pct: Real,
    pub vs_uniform_next_pct: Real,
    pub vs_dmp_traj_pct: Real,
    /// Shapes whose median warped error is below the other's.
    pub wins_vs_uniform: usize,
    pub wins_vs_uniform_next: usize,
    pub wins_vs_dmp_traj: usize,
    /// Demonstrations where the warp gains less than 1 % over the uniform timing.
    pub no_gain: usize,
    /// Shapes whose median warped error is above uniform n + 1's, and above DMP's.
    pub losing_to_uniform_next: Vec<String>,
    pub losing_to_dmp_traj: Vec<String>,
    pub median_evaluations: Real,
    pub median_abs_skew: Real,
    pub median_abs_ends: Real,
    /// Freer timing: median rmse, and the four-number timing's median gains over the
    /// two-number warp at n, at n + 1, and the uniform timing at n + 2 (with shapes won).
    pub warped_twice: Real,
    pub warped_next: Real,
    pub uniform_next2: Real,
    pub twice_vs_warped_pct: Real,
    pub twice_vs_warped_next_pct: Real,
    pub twice_vs_uniform_next2_pct: Real,
    pub twice_wins_vs_warped_next: usize,
    pub twice_wins_vs_uniform_next2: usize,
    pub demos: usize,
    pub shapes: usize,
}

/// The timing evidence, per order.
#[derive(Debug, Clone, Serialize)]
pub struct TimingEvidence {
    pub orders: Vec<TimingOrder>,
}

fn dmp_traj_rmse(demo: &Demonstration, weights: usize) -> vap_core::Result<Real> {
    let t = demo.t_norm();
    let dmp = Dmp::fit(demo, &DmpParams::new(weights))?.refit_positions(&t, demo.positions())?;
    Ok(dmp.error_against(&t, demo.positions())?.rmse)
}

fn row(demo: &Demonstration, n: usize) -> vap_core::Result<TimingRow> {
    let (uniform, _) = encode_auto(demo, n, Endpoints::Pinned)?;
    let (next, _) = encode_auto(demo, n + 1, Endpoints::Pinned)?;
    let (warped, found) = encode_warped(demo, n, None, Endpoints::Pinned)?;
    let (skew, ends) = match found.timing {
        Timing::Warped { skew, ends } => (skew, ends),
        Timing::Uniform => (0.0, 0.0),
    };
    // The second warp, searched on the first's times; its own fit at the δ found.
    let mut encoder = Encoder::new();
    let first = found.timing.warp_all(&demo.t_norm());
    let f = demo.positions();
    let second = search_timing(
        &mut encoder,
        n,
        None,
        Endpoints::Pinned,
        &first,
        f,
        DEFAULT_EVALUATIONS,
    )?;
    let delta = second.delta.ok_or(vap_core::CoreError::Numerical(
        "the timing search found no δ",
    ))?;
    let twice = encoder.encode(
        &Basis::nbernstein(n, delta)?,
        Endpoints::Pinned,
        &second.timing.warp_all(&first),
        f,
    )?;
    let (warped_next, _) = encode_warped(demo, n + 1, None, Endpoints::Pinned)?;
    let (next2, _) = encode_auto(demo, n + 2, Endpoints::Pinned)?;
    Ok(TimingRow {
        uniform: uniform.error().rmse,
        warped: warped.error().rmse,
        uniform_next: next.error().rmse,
        dmp_traj: dmp_traj_rmse(demo, n)?,
        skew,
        ends,
        evaluations: found.evaluations,
        warped_twice: twice.error().rmse,
        warped_next: warped_next.error().rmse,
        uniform_next2: next2.error().rmse,
    })
}

/// 100·(1 − a/b); 0 when both are 0.
fn gain(a: Real, b: Real) -> Real {
    if b > 0.0 { 100.0 * (1.0 - a / b) } else { 0.0 }
}

/// The evidence on `demos` (shape, demonstration) at `orders`.
pub fn timing(demos: &[(String, Demonstration)], orders: &[usize]) -> Result<TimingEvidence> {
    let rows: Vec<Vec<TimingRow>> = demos
        .par_iter()
        .map(|(_, d)| orders.iter().map(|&n| row(d, n)).collect())
        .collect::<vap_core::Result<_>>()
        .map_err(|e| CliError::core("LASA", e))?;
    let mut shapes: Vec<&str> = demos.iter().map(|(s, _)| s.as_str()).collect();
    shapes.dedup();
    let orders = orders
        .iter()
        .enumerate()
        .map(|(o, &order)| {
            let col =
                |f: &dyn Fn(&TimingRow) -> Real| median(rows.iter().map(|r| f(&r[o])).collect());
            let shape_median = |shape: &str, f: &dyn Fn(&TimingRow) -> Real| {
                median(
                    demos
                        .iter()
                        .zip(&rows)
                        .filter(|((s, _), _)| s == shape)
                        .map(|(_, r)| f(&r[o]))
                        .collect(),
                )
            };
            let losing = |f: &dyn Fn(&TimingRow) -> Real| -> Vec<String> {
                shapes
                    .iter()
                    .filter(|s| shape_median(s, &|r| r.warped) >= shape_median(s, f))
                    .map(|s| (*s).to_owned())
                    .collect()
            };
            let twice_wins = |f: &dyn Fn(&TimingRow) -> Real| {
                shapes
                    .iter()
                    .filter(|s| shape_median(s, &|r| r.warped_twice) < shape_median(s, f))
                    .count()
            };
            let to_next = losing(&|r| r.uniform_next);
            let to_dmp = losing(&|r| r.dmp_traj);
            let to_uniform = losing(&|r| r.uniform);
            TimingOrder {
                order,
                uniform: col(&|r| r.uniform),
                warped: col(&|r| r.warped),
                uniform_next: col(&|r| r.uniform_next),
                dmp_traj: col(&|r| r.dmp_traj),
                vs_uniform_pct: col(&|r| gain(r.warped, r.uniform)),
                vs_uniform_next_pct: col(&|r| gain(r.warped, r.uniform_next)),
                vs_dmp_traj_pct: col(&|r| gain(r.warped, r.dmp_traj)),
                wins_vs_uniform: shapes.len() - to_uniform.len(),
                wins_vs_uniform_next: shapes.len() - to_next.len(),
                wins_vs_dmp_traj: shapes.len() - to_dmp.len(),
                no_gain: rows
                    .iter()
                    .filter(|r| gain(r[o].warped, r[o].uniform) < 1.0)
                    .count(),
                losing_to_uniform_next: to_next,
                losing_to_dmp_traj: to_dmp,
                median_evaluations: col(&|r| r.evaluations as Real),
                median_abs_skew: col(&|r| r.skew.abs()),
                median_abs_ends: col(&|r| r.ends.abs()),
                warped_twice: col(&|r| r.warped_twice),
                warped_next: col(&|r| r.warped_next),
                uniform_next2: col(&|r| r.uniform_next2),
                twice_vs_warped_pct: col(&|r| gain(r.warped_twice, r.warped)),
                twice_vs_warped_next_pct: col(&|r| gain(r.warped_twice, r.warped_next)),
                twice_vs_uniform_next2_pct: col(&|r| gain(r.warped_twice, r.uniform_next2)),
                twice_wins_vs_warped_next: twice_wins(&|r| r.warped_next),
                twice_wins_vs_uniform_next2: twice_wins(&|r| r.uniform_next2),
                demos: rows.len(),
                shapes: shapes.len(),
            }
        })
        .collect();
    Ok(TimingEvidence { orders })
}

fn names(v: &[String]) -> String {
    if v.is_empty() {
        "none".to_owned()
    } else {
        v.join(", ")
    }
}

/// The report's section.
pub fn report_timing(s: &mut String, t: &TimingEvidence) {
    let _ = writeln!(s, "\n## Attention timing: uniform vs warped\n");
    let _ = writeln!(
        s,
        "Median rmse (mm) over the demonstrations. *uniform*: VAP i attended at i/n (the \
         paper's); *warped*: the basis evaluated at a smooth two-parameter warp u(t) fitted \
         jointly with δ (docs/method.md §16) — 2 numbers more; *uniform n+1*: one more VAP \
         instead — d numbers more (2 on LASA), the other place the warp's numbers could go; \
         *DMP traj K=n*: the trajectory-fitted DMP with n weights per dim, one more per dim than \
         the VAPs' n − 1. Gains are medians over demonstrations of 100·(1 − e_warped/e_other), \
         with the shapes whose median warped error is the lower.\n"
    );
    let won = |pct_value: Real, wins: usize, shapes: usize| {
        format!("{} ({wins}/{shapes})", pct(pct_value))
    };
    table(
        s,
        &[
            "n",
            "uniform",
            "warped",
            "uniform n+1",
            "DMP traj K=n",
            "warped vs uniform",
            "warped vs uniform n+1",
            "warped vs DMP traj K=n",
            "fits per search",
        ],
        t.orders.iter().map(|o| {
            [
                o.order.to_string(),
                num(o.uniform),
                num(o.warped),
                num(o.uniform_next),
                num(o.dmp_traj),
                won(o.vs_uniform_pct, o.wins_vs_uniform, o.shapes),
                won(o.vs_uniform_next_pct, o.wins_vs_uniform_next, o.shapes),
                won(o.vs_dmp_traj_pct, o.wins_vs_dmp_traj, o.shapes),
                num(o.median_evaluations),
            ]
        }),
    );
    let _ = writeln!(
        s,
        "\nFreer timing: *warped twice* is a second two-number warp fitted on top of the first \
         (four timing numbers, u = W₂(W₁(t))); its two extra numbers could instead buy one more \
         VAP with the two-number warp (*warped n+1*, d = 2 numbers) or, with the warp's own two, \
         two more uniform VAPs (*uniform n+2*, 4 numbers).\n"
    );
    table(
        s,
        &[
            "n",
            "warped",
            "warped twice",
            "warped n+1",
            "uniform n+2",
            "twice vs warped",
            "twice vs warped n+1",
            "twice vs uniform n+2",
        ],
        t.orders.iter().map(|o| {
            [
                o.order.to_string(),
                num(o.warped),
                num(o.warped_twice),
                num(o.warped_next),
                num(o.uniform_next2),
                pct(o.twice_vs_warped_pct),
                won(
                    o.twice_vs_warped_next_pct,
                    o.twice_wins_vs_warped_next,
                    o.shapes,
                ),
                won(
                    o.twice_vs_uniform_next2_pct,
                    o.twice_wins_vs_uniform_next2,
                    o.shapes,
                ),
            ]
        }),
    );
    let _ = writeln!(s, "\nWhere warped timing loses:\n");
    for o in &t.orders {
        let _ = writeln!(
            s,
            "- n = {}: {} of {} demonstrations gain under 1 % from the warp (median |skew| {}, \
             |ends| {}); shapes where one more uniform VAP does at least as well: {}; where the \
             trajectory-fitted DMP with K = n does: {}.",
            o.order,
            o.no_gain,
            o.demos,
            num(o.median_abs_skew),
            num(o.median_abs_ends),
            names(&o.losing_to_uniform_next),
            names(&o.losing_to_dmp_traj),
        );
    }
}

/// The plain-words verdict.
pub fn verdicts(s: &mut String, t: &TimingEvidence) {
    let range = |f: &dyn Fn(&TimingOrder) -> Real| {
        let v: Vec<Real> = t.orders.iter().map(f).collect();
        let lo = v.iter().copied().fold(Real::INFINITY, Real::min);
        let hi = v.iter().copied().fold(Real::NEG_INFINITY, Real::max);
        format!("{lo:.1}% to {hi:.1}%")
    };
    let _ = writeln!(
        s,
        "- **Warped attention timing**: two fitted numbers lower the median error by {} at equal \
         n; against one more uniform VAP (as many or more numbers) the warp's median margin is {}, \
         and against the trajectory-fitted DMP with K = n it is {}.",
        range(&|o| o.vs_uniform_pct),
        range(&|o| o.vs_uniform_next_pct),
        range(&|o| o.vs_dmp_traj_pct),
    );
    let _ = writeln!(
        s,
        "- **Freer timing**: a second warp on top (four timing numbers) lowers the median error \
         by a further {} at equal n; spent instead on one more VAP with the two-number warp the \
         same numbers give a margin of {} to the four-number timing (negative: the VAP is the \
         better use), and against two more uniform VAPs its margin is {}.",
        range(&|o| o.twice_vs_warped_pct),
        range(&|o| o.twice_vs_warped_next_pct),
        range(&|o| o.twice_vs_uniform_next2_pct),
    );
}
