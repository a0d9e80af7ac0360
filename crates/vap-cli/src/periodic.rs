//! `vap encode --periodic`: a repeated movement on the periodic basis (docs/method.md §17).
//!
//! The JSON object: {`basis`: "periodic", `order` (n, the number of points), `delta`,
//! `delta_auto`, `period_secs`, `period` ("whole", "given" or "estimated"), `cycles` (the
//! file's duration over the period), `dims`, `samples`, `points` (n arrays of d numbers, point
//! i attended at phase i/n), `error` {`l2`, `rmse`, `max`}}; with several files, `file` and
//! `demo`. `--document` writes the VAP document with its `periodic` block, which `vap decode`
//! decodes over any time span.

use std::fmt::Write as _;

use serde::Serialize;
use vap_core::periodic::{PeriodicEncoding, encode_periodic, estimate_period};
use vap_core::{Demonstration, Real};

use crate::args::{DeltaArg, PeriodArg};
use crate::error::{CliError, Result};
use crate::input::Job;
use crate::output::{demo_line, fmt_num, json_text};

/// How the period of one encoding was found.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum PeriodSource {
    /// The whole file is one cycle.
    Whole,
    /// `--period S`.
    Given,
    /// `--period auto`.
    Estimated,
}

/// One periodic encoding.
#[derive(Debug, Clone)]
pub struct Outcome {
    pub encoding: PeriodicEncoding,
    pub delta_auto: bool,
    pub period: PeriodSource,
    /// The largest distance of a sample from the curve.
    pub max: Real,
}

/// Encodes `demo` of `file` on the periodic basis.
pub fn encode(
    file: &str,
    demo: &Demonstration,
    order: usize,
    delta: Option<DeltaArg>,
    period: Option<PeriodArg>,
) -> Result<Outcome> {
    let core = |e| CliError::core(file, e);
    let (period_secs, source) = match period {
        None => (None, PeriodSource::Whole),
        Some(PeriodArg::Secs(s)) => (Some(s), PeriodSource::Given),
        Some(PeriodArg::Auto) => match estimate_period(demo) {
            Some(p) => (Some(p), PeriodSource::Estimated),
            None => {
                return Err(CliError::other(
                    file,
                    "--period auto found no repetition in the samples (one cycle? then leave \
                     --period out: the whole file is taken as one cycle)",
                ));
            }
        },
    };
    crate::args::check_basis_size(demo.sample_count(), order)
        .map_err(|e| CliError::other(file, e))?;
    if demo.sample_count() < order {
        return Err(CliError::other(
            file,
            format!(
                "--periodic --order {order} needs at least {order} samples, the data has {}",
                demo.sample_count()
            ),
        ));
    }
    let fixed = match delta {
        Some(DeltaArg::Fixed(d)) => Some(d),
        _ => None,
    };
    let encoding = encode_periodic(demo, order, fixed, period_secs).map_err(core)?;
    let decoded = encoding.decode(demo.times_secs()).map_err(core)?;
    let max = (demo.positions() - decoded)
        .column_iter()
        .map(|c| c.norm())
        .fold(0.0, Real::max);
    Ok(Outcome {
        encoding,
        delta_auto: fixed.is_none(),
        period: source,
        max,
    })
}

/// `"error"`: the docs/method.md §13 error object.
#[derive(Debug, Clone, Copy, Serialize)]
struct ErrorJson {
    l2: Real,
    rmse: Real,
    max: Real,
}

/// The `vap encode --periodic --json` object.
#[derive(Debug, Clone, Serialize)]
struct PeriodicJson {
    #[serde(skip_serializing_if = "Option::is_none")]
    file: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    demo: Option<usize>,
    basis: &'static str,
    order: usize,
    delta: Real,
    delta_auto: bool,
    period_secs: Real,
    period: PeriodSource,
    cycles: Real,
    dims: Vec<String>,
    samples: usize,
    points: Vec<Vec<Real>>,
    error: ErrorJson,
}

/// The JSON text of one encoding (with `file` and `demo` when `with_file`).
pub fn json(job: &Job, o: &Outcome, with_file: bool) -> Result<String> {
    let enc = &o.encoding;
    let (l2, rmse) = enc.error();
    json_text(&PeriodicJson {
        file: with_file.then(|| job.file.clone()),
        demo: with_file.then_some(job.demo_index),
        basis: "periodic",
        order: enc.basis().order(),
        delta: enc.basis().delta(),
        delta_auto: o.delta_auto,
        period_secs: enc.period_secs(),
        period: o.period,
        cycles: job.demo.duration_secs() / enc.period_secs(),
        dims: job.demo.dims().to_vec(),
        samples: job.demo.sample_count(),
        points: enc
            .points()
            .column_iter()
            .map(|c| c.iter().copied().collect())
            .collect(),
        error: ErrorJson {
            l2,
            rmse,
            max: o.max,
        },
    })
}

/// The VAP document of one encoding.
pub fn document(job: &Job, o: &Outcome) -> Result<String> {
    let doc = vap_io::encoded::periodic_document_of(
        &job.demo,
        &o.encoding,
        o.period == PeriodSource::Estimated,
    )
    .map_err(CliError::from)?;
    json_text(&doc)
}

/// A readable summary of one encoding.
pub fn summary(out: &mut String, job: &Job, o: &Outcome) {
    let demo = &job.demo;
    let enc = &o.encoding;
    demo_line(out, &job.file, job.demo_index, demo);
    let _ = writeln!(
        out,
        "basis: periodic, {} points (a closed polygon), δ = {}{}",
        enc.basis().order(),
        fmt_num(enc.basis().delta()),
        if o.delta_auto { " (automatic)" } else { "" }
    );
    let _ = writeln!(
        out,
        "period: {} s ({}), {} cycles",
        fmt_num(enc.period_secs()),
        match o.period {
            PeriodSource::Whole => "the whole file",
            PeriodSource::Given => "given",
            PeriodSource::Estimated => "estimated",
        },
        fmt_num(demo.duration_secs() / enc.period_secs())
    );
    let (l2, rmse) = enc.error();
    let _ = writeln!(
        out,
        "error: l2 = {}, rmse = {}, max = {}",
        fmt_num(l2),
        fmt_num(rmse),
        fmt_num(o.max)
    );
}
