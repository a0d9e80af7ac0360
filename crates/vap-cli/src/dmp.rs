//! `vap dmp`: fit the DMP baseline (docs/method.md §6) to demonstrations and report its reproduction
//! error, for comparison with the VAP encoding at equal parameters per dimension.
//!
//! The JSON names of docs/method.md §13 are fixed: `weights` (K) and `error` {`l2`, `rmse`, `max`}, the
//! error of the rollout from the demonstration's own start position and velocity at its own
//! sample times. Added: `dims`, `samples`, `duration_secs`, `unscaled_dims` (0-based indices
//! into `dims` of the closed dimensions, whose forcing term is not scaled by g − y₀), the gains
//! `alpha_y`, `beta_y`, `alpha_x`, `overlap`, and `manipulability` (μ of the forcing basis on
//! max(1000, K) uniform samples). One file, one demonstration and one K give one object;
//! otherwise an array in input order (files, demonstrations, then K) whose objects also have
//! `file` and `demo` (1-based). `--jsonl` gives those objects one a line, always with `file` and
//! `demo`.

use std::fmt::Write as _;
use std::sync::{Arc, OnceLock};

use serde::Serialize;
use vap_core::dmp::{Dmp, DmpFit, DmpParams};
use vap_core::manipulability::{DEFAULT_SAMPLES, dmp_manipulability};
use vap_core::{ErrorMeasures, Real};

use crate::args::{check_dmp_size, check_weights_fit};
use crate::batch::{self, Batch, Style, Work};
use crate::cli::DmpArgs;
use crate::encode::ErrorJson;
use crate::error::{CliError, Result};
use crate::input::{Job, Pick};
use crate::output::{demo_line, fmt_mu, fmt_num, json_text, mu_note};
use crate::progress::Progress;

/// One fitted DMP and its error.
#[derive(Debug, Clone)]
struct Outcome {
    dmp: Dmp,
    error: ErrorMeasures,
}

/// One `vap dmp --json` object (docs/method.md §13, extended). Non-finite numbers become `null`.
#[derive(Debug, Clone, Serialize)]
struct DmpJson {
    #[serde(skip_serializing_if = "Option::is_none")]
    file: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    demo: Option<usize>,
    weights: usize,
    /// `acceleration` or `trajectory`.
    fit: &'static str,
    error: ErrorJson,
    dims: Vec<String>,
    samples: usize,
    duration_secs: Real,
    unscaled_dims: Vec<usize>,
    alpha_y: Real,
    beta_y: Real,
    alpha_x: Real,
    overlap: Real,
    manipulability: Real,
    /// Why `manipulability` is `null`, where it is.
    #[serde(skip_serializing_if = "Option::is_none")]
    manipulability_note: Option<&'static str>,
}

/// The samples μ of the forcing basis is measured on.
fn manip_samples(weights: usize) -> usize {
    DEFAULT_SAMPLES.max(weights)
}

/// Fits K weights to one demonstration of `file` and measures the rollout.
fn fit_demo(job: &Job, weights: usize, method: DmpFit) -> Result<Outcome> {
    let file = &job.file;
    let demo = &job.demo;
    check_dmp_size(demo.sample_count(), weights).map_err(|e| CliError::other(file, e))?;
    let fit = || -> vap_core::Result<Outcome> {
        let dmp = Dmp::fit_with(demo, &DmpParams::new(weights), method)?;
        let error = dmp.error_against(&demo.t_norm(), demo.positions())?;
        Ok(Outcome { dmp, error })
    };
    fit().map_err(|e| CliError::core(file, e))
}

/// `vap dmp` on the demonstrations of a batch: one unit per number of weights K.
struct DmpWork {
    ks: Vec<usize>,
    method: DmpFit,
    /// μ per K, in the order of `ks`: it depends on K only, so it is measured once, by the
    /// first fit with that K (after the checks of its file, so a refused file costs no μ).
    mus: Vec<OnceLock<vap_core::Result<Real>>>,
    /// JSON (else summaries), and whether every object says where it is from.
    json: bool,
    with_file: bool,
}

impl DmpWork {
    /// μ of the `unit`-th K, measured on first use.
    fn mu(&self, unit: usize, k: usize) -> Result<Real> {
        let Some(cell) = self.mus.get(unit) else {
            return Ok(Real::NAN);
        };
        cell.get_or_init(|| dmp_manipulability(&DmpParams::new(k), manip_samples(k)))
            .clone()
            .map_err(|e| CliError::core(format!("--weights {k}"), e))
    }

    /// μ of the `unit`-th K once measured (every fit with it measured it first).
    fn measured_mu(&self, unit: usize) -> Real {
        self.mus
            .get(unit)
            .and_then(OnceLock::get)
            .and_then(|r| r.as_ref().ok().copied())
            .unwrap_or(Real::NAN)
    }

    fn json(&self, job: &Job, k: usize, mu: Real, out: &Outcome) -> Result<String> {
        let p = out.dmp.params();
        json_text(&DmpJson {
            file: self.with_file.then(|| job.file.clone()),
            demo: self.with_file.then_some(job.demo_index),
            weights: k,
            fit: out.dmp.fit_method().name(),
            error: out.error.into(),
            dims: job.demo.dims().to_vec(),
            samples: job.demo.sample_count(),
            duration_secs: job.demo.duration_secs(),
            unscaled_dims: out.dmp.unscaled_dims().to_vec(),
            alpha_y: p.alpha_y,
            beta_y: p.beta_y,
            alpha_x: p.alpha_x,
            overlap: p.overlap,
            manipulability: mu,
            manipulability_note: mu_note(mu),
        })
    }
}

impl Work for DmpWork {
    type Unit = Outcome;
    type Out = Vec<String>;

    fn units(&self) -> usize {
        self.ks.len()
    }

    /// Every demonstration must carry every K before any fit of its file starts.
    fn check(&self, job: &Job) -> Result<()> {
        check_weights_fit(job.demo.sample_count(), &self.ks)
            .map_err(|e| CliError::other(&job.file, e))
    }

    fn unit(&self, job: &Job, unit: usize) -> Result<Outcome> {
        let k = self.ks.get(unit).copied().unwrap_or(1);
        self.mu(unit, k)?;
        fit_demo(job, k, self.method)
    }

    fn finish(&self, jobs: &[Arc<Job>], units: Vec<Outcome>) -> Result<Vec<String>> {
        let per_job = self.ks.len().max(1);
        let mut pieces = Vec::new();
        for (job, outs) in jobs.iter().zip(units.chunks(per_job)) {
            if self.json {
                for (unit, (&k, out)) in self.ks.iter().zip(outs).enumerate() {
                    pieces.push(self.json(job, k, self.measured_mu(unit), out)?);
                }
            } else {
                let rows: Vec<(usize, Real, &Outcome)> = self
                    .ks
                    .iter()
                    .zip(outs)
                    .enumerate()
                    .map(|(unit, (&k, out))| (k, self.measured_mu(unit), out))
                    .collect();
                let mut text = String::new();
                summary(&mut text, job, &rows);
                pieces.push(text);
            }
        }
        Ok(pieces)
    }
}

/// `vap dmp`: the text (JSON or summary) to print; with `--jsonl`, printed as it comes.
pub fn run(args: &DmpArgs) -> std::result::Result<String, Vec<CliError>> {
    let pick = Pick::new(args.demo, args.all_demos);
    let batch = Batch::new(&args.files, &args.batch, args.read.hints(), pick)?;
    let ks = args.weights.orders.clone();
    let style = batch.style(args.json, args.all_demos || !args.weights.single, "\n");
    let per_input = ks.len();
    let progress = Progress::new("dmp", batch.len().saturating_mul(per_input), args.progress);
    let work = DmpWork {
        mus: ks.iter().map(|_| OnceLock::new()).collect(),
        ks,
        method: args.fit.into(),
        json: !matches!(style, Style::Human { .. }),
        with_file: !matches!(style, Style::Json { array: false }),
    };
    batch::run_pieces(batch, style, |_| work, &progress, per_input)
}

/// A readable summary of the DMPs of one demonstration.
/// `rows`: K, μ and the fit.
fn summary(out: &mut String, job: &Job, rows: &[(usize, Real, &Outcome)]) {
    let demo = &job.demo;
    demo_line(out, &job.file, job.demo_index, demo);
    let Some((_, _, first)) = rows.first() else {
        return;
    };
    let p = first.dmp.params();
    let unscaled: Vec<&str> = first
        .dmp
        .unscaled_dims()
        .iter()
        .filter_map(|&c| demo.dims().get(c).map(String::as_str))
        .collect();
    let closed = if unscaled.is_empty() {
        "none".to_string()
    } else {
        unscaled.join(", ")
    };
    let _ = writeln!(
        out,
        "DMP: α_y = {}, β_y = {}, α_x = {}, overlap {}; weights fitted to the {}; closed dims (forcing not scaled by g − y₀): {closed}",
        fmt_num(p.alpha_y),
        fmt_num(p.beta_y),
        fmt_num(p.alpha_x),
        fmt_num(p.overlap),
        match first.dmp.fit_method() {
            DmpFit::Acceleration => "finite-difference acceleration",
            DmpFit::Trajectory => "rolled-out positions",
        },
    );
    let _ = writeln!(
        out,
        "{:>7} {:>12} {:>12} {:>12} {:>12}",
        "weights", "l2", "rmse", "max", "μ"
    );
    for (k, mu, o) in rows {
        let e = o.error;
        let _ = writeln!(
            out,
            "{k:>7} {:>12} {:>12} {:>12} {:>12}",
            fmt_num(e.l2),
            fmt_num(e.rmse),
            fmt_num(e.max),
            fmt_mu(*mu),
        );
    }
}
