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
//! `file` and `demo` (1-based).

use std::collections::BTreeMap;
use std::fmt::Write as _;

use rayon::prelude::*;
use serde::Serialize;
use vap_core::dmp::{Dmp, DmpFit, DmpParams};
use vap_core::manipulability::{DEFAULT_SAMPLES, dmp_manipulability};
use vap_core::{ErrorMeasures, Real};

use crate::args::{check_dmp_size, check_weights_fit};
use crate::cli::DmpArgs;
use crate::encode::ErrorJson;
use crate::error::{CliError, Result, collect_all};
use crate::input::{self, Job, Pick};
use crate::output::{fmt_mu, fmt_num, mu_note, shown, shown_list, to_json};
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

/// `vap dmp`: the text (JSON or summary) to print.
pub fn run(args: &DmpArgs) -> std::result::Result<String, Vec<CliError>> {
    let pick = Pick::new(args.demo, args.all_demos);
    let jobs = input::load_jobs(&args.files, &args.read.hints(), pick)?;
    let ks = &args.weights.orders;
    // Every demonstration must carry every K before any fit starts.
    collect_all(
        jobs.iter()
            .map(|job| {
                check_weights_fit(job.demo.sample_count(), ks)
                    .map_err(|e| CliError::other(&job.file, e))
            })
            .collect(),
    )?;
    let cases: Vec<(usize, usize)> = (0..jobs.len())
        .flat_map(|j| ks.iter().map(move |&k| (j, k)))
        .collect();
    let progress = Progress::new("dmp", ks.len() + cases.len(), args.progress);
    // μ depends on K only: once per K, not per demonstration.
    let mus: BTreeMap<usize, Real> = ks
        .par_iter()
        .map(|&k| {
            let mu = dmp_manipulability(&DmpParams::new(k), manip_samples(k))
                .map_err(|e| CliError::core(format!("--weights {k}"), e));
            progress.step();
            Ok((k, mu?))
        })
        .collect::<Result<_>>()
        .map_err(|e| vec![e])?;
    let results: Vec<Result<Outcome>> = cases
        .par_iter()
        .map(|&(j, k)| {
            let out = fit_demo(&jobs[j], k, args.fit.into());
            progress.step();
            out
        })
        .collect();
    progress.finish();
    let outcomes = collect_all(results)?;
    let mu = |k: usize| mus.get(&k).copied().unwrap_or(Real::NAN);
    // An array (several files, demonstrations or K): every object says where it is from.
    let with_file = args.files.len() > 1 || args.all_demos || !args.weights.single;
    if args.json {
        let objects: Vec<DmpJson> = cases
            .iter()
            .zip(&outcomes)
            .map(|(&(j, k), out)| {
                let job = &jobs[j];
                let p = out.dmp.params();
                DmpJson {
                    file: with_file.then(|| job.file.clone()),
                    demo: with_file.then_some(job.demo_index),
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
                    manipulability: mu(k),
                    manipulability_note: mu_note(mu(k)),
                }
            })
            .collect();
        return match objects.as_slice() {
            [one] if !with_file => to_json(one),
            all => to_json(&all),
        }
        .map_err(|e| vec![e]);
    }
    let mut text = String::new();
    for (j, job) in jobs.iter().enumerate() {
        if j > 0 {
            text.push('\n');
        }
        let rows: Vec<(usize, &Outcome)> = cases
            .iter()
            .zip(&outcomes)
            .filter(|((jj, _), _)| *jj == j)
            .map(|(&(_, k), o)| (k, o))
            .collect();
        summary(&mut text, job, &rows, &mu);
    }
    Ok(text)
}

/// A readable summary of the DMPs of one demonstration.
fn summary(out: &mut String, job: &Job, rows: &[(usize, &Outcome)], mu: &dyn Fn(usize) -> Real) {
    let demo = &job.demo;
    // Writing to a String cannot fail.
    let _ = writeln!(
        out,
        "{} (demo {}, \"{}\"): {} samples × {} dims ({}), {} s",
        shown(&job.file),
        job.demo_index,
        shown(demo.name()),
        demo.sample_count(),
        demo.dim_count(),
        shown_list(demo.dims()),
        fmt_num(demo.duration_secs()),
    );
    let Some((_, first)) = rows.first() else {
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
    for (k, o) in rows {
        let e = o.error;
        let _ = writeln!(
            out,
            "{k:>7} {:>12} {:>12} {:>12} {:>12}",
            fmt_num(e.l2),
            fmt_num(e.rmse),
            fmt_num(e.max),
            fmt_mu(mu(*k)),
        );
    }
}
