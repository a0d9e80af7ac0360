//! `vap curvature`: κ along a demonstration, raw and encoded (docs/method.md §8, eq. 10).
//!
//! Raw κ comes from second-order finite differences on the samples' real timestamps
//! ([`vap_core::geometry::finite_differences`]), encoded κ from the encoding's analytic
//! derivatives at the same instants; κ is in 1/length (the data's unit). Both series are printed
//! with their maxima (L_Curv), the energy ½Σ‖τ_j − τ_{j−1}‖² and the path length Σ‖τ_j − τ_{j−1}‖
//! of the samples and of the decoded trajectory. Where the speed is zero κ is undefined: a cusp
//! is +∞ (`null` in JSON), rest is 0.

use std::fmt::Write as _;
use std::sync::Arc;

use serde::Serialize;
use vap_core::geometry::{curvature, energy, finite_differences, path_length};
use vap_core::{Demonstration, Real};

use crate::batch::{self, Batch, Style, Work};
use crate::cli::CurvatureArgs;
use crate::encode::{Settings, fit_demo};
use crate::error::{CliError, Result};
use crate::input::{Job, Pick};
use crate::output::{fmt_num, json_text, shown};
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

/// `vap curvature` on the demonstrations of a batch.
struct CurvatureWork {
    settings: Settings,
    /// With the per-sample series.
    series: bool,
    /// JSON (else a summary), and whether every object says where it is from.
    json: bool,
    with_file: bool,
}

impl Work for CurvatureWork {
    type Unit = String;
    type Out = Vec<String>;

    fn unit(&self, job: &Job, _unit: usize) -> Result<String> {
        let mut row = measure(job, self.settings, self.series)?;
        if !self.json {
            return Ok(summary(job, &row));
        }
        if self.with_file {
            row.file = Some(job.file.clone());
            row.demo = Some(job.demo_index);
        }
        json_text(&row)
    }

    fn finish(&self, _jobs: &[Arc<Job>], units: Vec<String>) -> Result<Vec<String>> {
        Ok(units)
    }
}

/// `vap curvature`: the text (JSON or a summary) to print; with `--jsonl`, printed as it comes.
pub fn run(args: &CurvatureArgs) -> std::result::Result<String, Vec<CliError>> {
    let settings = Settings::from(&args.basis);
    let pick = Pick::new(args.demo, args.all_demos);
    let batch = Batch::new(&args.files, &args.batch, args.read.hints(), pick)?;
    let style = batch.style(args.json, args.all_demos, "");
    let json = !matches!(style, Style::Human { .. });
    let work = CurvatureWork {
        settings,
        series: json && !args.no_series,
        json,
        with_file: !matches!(style, Style::Json { array: false }),
    };
    let progress = Progress::new("curvature", batch.len(), args.progress);
    batch::run_pieces(batch, style, |_| work, &progress, 1)
}

/// A readable summary of one demonstration's curvature.
fn summary(job: &Job, row: &CurvatureJson) -> String {
    let mut out = String::new();
    let m = row.max_curvature;
    // Writing to a String cannot fail.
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
    out
}
