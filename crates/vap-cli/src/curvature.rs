//! `vap curvature`: κ along a demonstration, raw and encoded (docs/method.md §8, eq. 10).
//!
//! Raw κ comes from second-order finite differences on the samples' real timestamps
//! ([`vap_core::geometry::finite_differences`]), encoded κ from the encoding's analytic
//! derivatives at the same instants; κ is in 1/length (the data's unit). Both series are printed
//! with their maxima (L_Curv), the energy ½Σ‖τ_j − τ_{j−1}‖² and the path length Σ‖τ_j − τ_{j−1}‖
//! of the samples and of the decoded trajectory. Where the speed is zero κ is undefined: a cusp
//! is +∞ (`null` in JSON), rest is 0.

use std::fmt::Write as _;

use rayon::prelude::*;
use serde::Serialize;
use vap_core::geometry::{curvature, energy, finite_differences, path_length};
use vap_core::{Demonstration, Real};

use crate::cli::CurvatureArgs;
use crate::encode::{Settings, fit_demo};
use crate::error::{CliError, Result, collect_all};
use crate::input::{self, Job, Pick};
use crate::output::{fmt_num, shown, to_json};
use crate::progress::Progress;

/// A raw and an encoded value.
#[derive(Debug, Clone, Copy, Serialize)]
struct Pair {
    raw: Real,
    encoded: Real,
}

/// The largest κ of each series and when it happens (seconds).
#[derive(Debug, Clone, Copy, Serialize)]
struct MaxJson {
    raw: Real,
    encoded: Real,
    raw_t: Real,
    encoded_t: Real,
}

#[derive(Debug, Clone, Serialize)]
struct Series {
    raw: Vec<Real>,
    encoded: Vec<Real>,
}

/// One `vap curvature --json` object.
#[derive(Debug, Clone, Serialize)]
struct CurvatureJson {
    #[serde(skip_serializing_if = "Option::is_none")]
    file: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    demo: Option<usize>,
    basis: &'static str,
    order: usize,
    delta: Option<Real>,
    dims: Vec<String>,
    samples: usize,
    max_curvature: MaxJson,
    energy: Pair,
    path_length: Pair,
    #[serde(skip_serializing_if = "Option::is_none")]
    t: Option<Vec<Real>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    kappa: Option<Series>,
}

/// The largest value (NaN ignored; +∞ wins) and its index.
fn argmax(v: &[Real]) -> (Real, usize) {
    v.iter().enumerate().filter(|(_, x)| !x.is_nan()).fold(
        (Real::NEG_INFINITY, 0),
        |best, (i, &x)| {
            if x > best.0 { (x, i) } else { best }
        },
    )
}

fn measure(job: &Job, s: Settings, series: bool) -> Result<CurvatureJson> {
    let demo: &Demonstration = &job.demo;
    let core = |e| CliError::core(&job.file, e);
    if path_length(demo.positions()) == 0.0 {
        return Err(CliError::other(
            &job.file,
            "does not move (every sample at the same position): its curvature is undefined",
        ));
    }
    let enc = fit_demo(&job.file, demo, s, None)?;
    let times = demo.times_secs();
    let (d1, d2) = finite_differences(times, demo.positions()).map_err(core)?;
    let raw = curvature(&d1, &d2).map_err(core)?;
    let t_norm = demo.t_norm();
    let encoded = enc.curvature(&t_norm).map_err(core)?;
    let decoded = enc.decode(&t_norm).map_err(core)?;
    let (raw_max, ri) = argmax(&raw);
    let (enc_max, ei) = argmax(&encoded);
    let at = |i: usize| times.get(i).copied().unwrap_or(0.0);
    Ok(CurvatureJson {
        file: None,
        demo: None,
        basis: enc.basis().kind().name(),
        order: enc.basis().order(),
        delta: enc.basis().kind().delta(),
        dims: demo.dims().to_vec(),
        samples: demo.sample_count(),
        max_curvature: MaxJson {
            raw: raw_max,
            encoded: enc_max,
            raw_t: at(ri),
            encoded_t: at(ei),
        },
        energy: Pair {
            raw: energy(demo.positions()),
            encoded: energy(&decoded),
        },
        path_length: Pair {
            raw: path_length(demo.positions()),
            encoded: path_length(&decoded),
        },
        t: series.then(|| times.to_vec()),
        kappa: series.then_some(Series { raw, encoded }),
    })
}

/// `vap curvature`: the text (JSON or a summary) to print.
pub fn run(args: &CurvatureArgs) -> std::result::Result<String, Vec<CliError>> {
    let settings = Settings::from(&args.basis);
    let pick = Pick::new(args.demo, args.all_demos);
    let jobs = input::load_jobs(&args.files, &args.read.hints(), pick)?;
    let progress = Progress::new("curvature", jobs.len(), args.progress);
    let results: Vec<Result<CurvatureJson>> = jobs
        .par_iter()
        .map(|job| {
            let row = measure(job, settings, args.json && !args.no_series);
            progress.step();
            row
        })
        .collect();
    progress.finish();
    let mut rows = collect_all(results)?;
    let as_array = jobs.len() > 1 || args.all_demos;
    if args.json {
        for (row, job) in rows.iter_mut().zip(&jobs) {
            if as_array {
                row.file = Some(job.file.clone());
                row.demo = Some(job.demo_index);
            }
        }
        return match rows.as_slice() {
            [one] if !as_array => to_json(one),
            all => to_json(&all),
        }
        .map_err(|e| vec![e]);
    }
    let mut out = String::new();
    for (row, job) in rows.iter().zip(&jobs) {
        let m = row.max_curvature;
        let _ = writeln!(
            out,
            "{} (demo {}): {} order {}{}",
            shown(&job.file),
            job.demo_index,
            row.basis,
            row.order,
            row.delta
                .map_or_else(String::new, |d| format!(", δ = {}", fmt_num(d)))
        );
        let _ = writeln!(
            out,
            "  max κ (1/length)  raw {} at t = {} s   encoded {} at t = {} s",
            fmt_num(m.raw),
            fmt_num(m.raw_t),
            fmt_num(m.encoded),
            fmt_num(m.encoded_t)
        );
        let _ = writeln!(
            out,
            "  energy            raw {}   encoded {}",
            fmt_num(row.energy.raw),
            fmt_num(row.energy.encoded)
        );
        let _ = writeln!(
            out,
            "  path length       raw {}   encoded {}",
            fmt_num(row.path_length.raw),
            fmt_num(row.path_length.encoded)
        );
    }
    Ok(out)
}
