//! `vap encode` and `vap compare`: encode demonstrations and report the points and errors.
//!
//! The JSON names are docs/method.md §13's and must not change: `basis`, `order`, `delta` (null for bases
//! without one), `dims`, `samples`, `points` (n+1 arrays of d numbers, source first),
//! `error` {`l2`, `rmse`, `max`} and `manipulability` (μ of the basis at m = 1000 uniform
//! samples). With several files, and in every line of `--jsonl`, each object also has `file` and
//! `demo` (1-based).

use std::fmt::Write as _;
use std::sync::Arc;

use rayon::prelude::*;
use serde::Serialize;
use vap_core::attention::{encode_warped, warped_demonstration};
use vap_core::delta::{AutoDelta, DeltaSearch, SharedGrid};
use vap_core::encode::encode;
use vap_core::manipulability::{DEFAULT_SAMPLES, manipulability};
use vap_core::near::{Fit, NearOptions, encode_near, encode_near_auto, reach};
use vap_core::timing::Timing;
use vap_core::{Basis, Demonstration, Encoding, Endpoints, ErrorMeasures, Real};
use vap_io::encoded::{FitRecord, document_of};

use crate::args::{DeltaArg, PeriodArg, check_basis_size, check_orders_fit};
use crate::batch::{self, Batch, Style, Work};
use crate::cli::{BasisArgs, BasisName, CompareArgs, EncodeArgs, TimingName};
use crate::error::{CliError, Result};
use crate::input::{self, Job, Pick};
use crate::output::{
    SINGULAR_NOTE, demo_line, fmt_mu, fmt_num, json_text, mu_note, shown, to_json,
};
use crate::periodic;
use crate::progress::Progress;

/// What to encode with.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settings {
    pub basis: BasisName,
    pub order: usize,
    /// `None`: automatic for N-Bernstein, not applicable otherwise.
    pub delta: Option<DeltaArg>,
    pub endpoints: Endpoints,
    pub fit: Fit,
    /// The near fit's reach r (a fraction of the extent).
    pub reach: Real,
    /// Whether the attention timing is fitted (warped) or i/n.
    pub timing: TimingName,
}

impl From<&BasisArgs> for Settings {
    fn from(b: &BasisArgs) -> Self {
        Self {
            basis: b.basis,
            order: b.order,
            delta: b.delta,
            endpoints: b.endpoints.into(),
            fit: b.fit.into(),
            reach: b.reach,
            timing: b.timing,
        }
    }
}

/// The result of encoding one demonstration.
#[derive(Debug, Clone)]
pub struct Outcome {
    pub encoding: Encoding,
    /// Whether δ was searched (N-Bernstein with `--delta auto`).
    pub delta_auto: bool,
    /// μ of the basis on [`manip_samples`] uniform samples; +∞ if numerically singular.
    pub manipulability: Real,
    pub fit: Fit,
    /// The reach asked of a near fit.
    pub reach_limit: Option<Real>,
    /// The farthest inner VAP's distance from the path over the path's extent.
    pub reach: Real,
}

/// The docs/method.md §13 error object.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct ErrorJson {
    pub l2: Real,
    pub rmse: Real,
    pub max: Real,
}

impl From<ErrorMeasures> for ErrorJson {
    fn from(e: ErrorMeasures) -> Self {
        Self {
            l2: e.l2,
            rmse: e.rmse,
            max: e.max,
        }
    }
}

/// One `vap encode --json` object (docs/method.md §13). Non-finite numbers (an infinite μ) become `null`.
#[derive(Debug, Clone, Serialize)]
pub struct EncodeJson {
    #[serde(skip_serializing_if = "Option::is_none")]
    pub file: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub demo: Option<usize>,
    pub basis: &'static str,
    pub order: usize,
    pub delta: Option<Real>,
    pub dims: Vec<String>,
    pub samples: usize,
    pub points: Vec<Vec<Real>>,
    pub error: ErrorJson,
    pub manipulability: Real,
    /// Why `manipulability` is `null`, where it is.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub manipulability_note: Option<&'static str>,
    /// `free` or `near`.
    pub fit: &'static str,
    /// The farthest inner VAP's distance from the path over the path's extent.
    pub reach: Real,
    /// The reach asked of a near fit.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reach_limit: Option<Real>,
    /// When the VAPs are attended.
    pub timing: TimingJson,
}

/// `"timing"`: `kind` (`uniform` or `warped`), the warp's `skew` and `ends` (warped only) and
/// the n + 1 `attention_times` τ_i in normalised time.
#[derive(Debug, Clone, Serialize)]
pub struct TimingJson {
    pub kind: &'static str,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub skew: Option<Real>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ends: Option<Real>,
    pub attention_times: Vec<Real>,
}

impl TimingJson {
    pub fn of(enc: &Encoding) -> Self {
        let timing = enc.timing();
        let (skew, ends) = match timing {
            Timing::Warped { skew, ends } => (Some(skew), Some(ends)),
            Timing::Uniform => (None, None),
        };
        Self {
            kind: timing.name(),
            skew,
            ends,
            attention_times: timing.attention_times(enc.basis().order()),
        }
    }
}

impl EncodeJson {
    fn new(demo: &Demonstration, out: &Outcome) -> Self {
        let enc = &out.encoding;
        Self {
            file: None,
            demo: None,
            basis: enc.basis().kind().name(),
            order: enc.basis().order(),
            delta: enc.basis().kind().delta(),
            dims: demo.dims().to_vec(),
            samples: demo.sample_count(),
            points: points_rows(enc),
            error: enc.error().into(),
            manipulability: out.manipulability,
            manipulability_note: mu_note(out.manipulability),
            fit: out.fit.name(),
            reach: out.reach,
            reach_limit: out.reach_limit,
            timing: TimingJson::of(enc),
        }
    }
}

/// P as n+1 rows of d numbers, source first.
fn points_rows(enc: &Encoding) -> Vec<Vec<Real>> {
    enc.points()
        .column_iter()
        .map(|c| c.iter().copied().collect())
        .collect()
}

/// The samples μ is measured on: docs/method.md §5's 1000, or n+1 for the (only) order that needs more.
pub fn manip_samples(basis: &Basis) -> usize {
    DEFAULT_SAMPLES.max(basis.len())
}

/// Encodes one demonstration of `file`.
pub fn encode_demo(file: &str, demo: &Demonstration, s: Settings) -> Result<Outcome> {
    encode_demo_shared(file, demo, s, None)
}

/// As [`encode_demo`], with the δ search's grid fits taken from `shared` where it serves
/// (see [`shared_grid`]).
pub fn encode_demo_shared(
    file: &str,
    demo: &Demonstration,
    s: Settings,
    shared: Option<&SharedGrid>,
) -> Result<Outcome> {
    check_basis_size(demo.sample_count(), s.order).map_err(|e| CliError::other(file, e))?;
    encode_checked(demo, s, shared).map_err(|e| CliError::core(file, e))
}

/// Encodes one demonstration of `file` without measuring μ (what `vap features` needs).
pub fn fit_demo(
    file: &str,
    demo: &Demonstration,
    s: Settings,
    shared: Option<&SharedGrid>,
) -> Result<Encoding> {
    check_basis_size(demo.sample_count(), s.order).map_err(|e| CliError::other(file, e))?;
    fit(demo, s, shared)
        .map(|(encoding, _)| encoding)
        .map_err(|e| CliError::core(file, e))
}

/// Demonstrations searched in one batch from this many on share the δ grid's subsample fits
/// when their time grids agree. The break-even batch size: the first search on a shared grid
/// also factors the designs it uses (costing about two searches alone), and each later one is
/// cheaper than a search alone; measured with vap-core's `probe` example at n = 20, m = 1000,
/// six demonstrations break even (figures in docs/performance.md, "Shared grid").
const SHARE_FROM: usize = 6;

/// The δ grid shared by a batch of automatic-δ, pinned N-Bernstein encodings, built on the time
/// grid of `first`, the demonstrations of the batch's first input that reads well; the others
/// on another grid are searched alone. `inputs` is the number of inputs: each gives at least
/// one demonstration, so the batch has at least `inputs − 1 + first.len()`. `None` for small
/// batches and other settings.
pub fn shared_grid(first: &[Job], inputs: usize, s: Settings) -> Option<SharedGrid> {
    let auto = matches!(
        (s.basis, s.delta),
        (BasisName::Nbernstein, None | Some(DeltaArg::Auto))
    );
    let at_least = inputs.saturating_sub(1).saturating_add(first.len());
    if !auto
        || s.fit != Fit::Free
        || s.timing != TimingName::Uniform
        || s.endpoints != Endpoints::Pinned
        || at_least < SHARE_FROM
    {
        return None;
    }
    let t = first.first()?.demo.t_norm();
    SharedGrid::new(s.order, &t, &DeltaSearch::default())
}

fn encode_checked(
    demo: &Demonstration,
    s: Settings,
    shared: Option<&SharedGrid>,
) -> vap_core::Result<Outcome> {
    let (encoding, delta_auto) = fit(demo, s, shared)?;
    let manipulability = manipulability(encoding.basis(), manip_samples(encoding.basis()))?;
    let reach = reach(encoding.points(), demo.positions());
    Ok(Outcome {
        encoding,
        delta_auto,
        manipulability,
        fit: s.fit,
        reach_limit: (s.fit == Fit::Near).then_some(s.reach),
        reach,
    })
}

/// The encoding, and whether δ was searched.
fn fit(
    demo: &Demonstration,
    s: Settings,
    shared: Option<&SharedGrid>,
) -> vap_core::Result<(Encoding, bool)> {
    if s.timing == TimingName::Warped {
        return fit_warped(demo, s);
    }
    fit_uniform(demo, s, shared)
}

/// The warped timing (docs/method.md §16): searched with δ for the free fit; a near fit is then
/// made at that timing (its δ searched again under the reach where δ is automatic).
fn fit_warped(demo: &Demonstration, s: Settings) -> vap_core::Result<(Encoding, bool)> {
    let auto = matches!(
        (s.basis, s.delta),
        (BasisName::Nbernstein, None | Some(DeltaArg::Auto))
    );
    let fixed = match (s.basis, s.delta) {
        (BasisName::Nbernstein, Some(DeltaArg::Fixed(delta))) => {
            Some(Basis::nbernstein(s.order, delta)?)
        }
        (BasisName::Nbernstein, _) => None,
        (basis, _) => Some(Basis::new(basis.kind(0.0), s.order)?),
    };
    let (free, found) = encode_warped(demo, s.order, fixed.as_ref(), s.endpoints)?;
    if s.fit == Fit::Free || found.timing.is_uniform() {
        return match s.fit {
            Fit::Free => Ok((free, auto)),
            Fit::Near => fit_uniform(demo, s, None),
        };
    }
    // The near fit at the found timing: the same samples at the warped times.
    let warped = warped_demonstration(demo, found.timing)?;
    let (near, delta_auto) = fit_uniform(&warped, s, None)?;
    Ok((near.with_timing(found.timing), delta_auto))
}

/// The encoding at the uniform timing, and whether δ was searched.
fn fit_uniform(
    demo: &Demonstration,
    s: Settings,
    shared: Option<&SharedGrid>,
) -> vap_core::Result<(Encoding, bool)> {
    if s.fit == Fit::Near {
        let opts = NearOptions::with_reach(s.reach);
        return Ok(match (s.basis, s.delta) {
            (BasisName::Nbernstein, None | Some(DeltaArg::Auto)) => {
                (encode_near_auto(demo, s.order, s.endpoints, &opts)?.0, true)
            }
            (BasisName::Nbernstein, Some(DeltaArg::Fixed(delta))) => (
                encode_near(
                    demo,
                    &Basis::nbernstein(s.order, delta)?,
                    s.endpoints,
                    &opts,
                )?,
                false,
            ),
            (basis, _) => (
                encode_near(
                    demo,
                    &Basis::new(basis.kind(0.0), s.order)?,
                    s.endpoints,
                    &opts,
                )?,
                false,
            ),
        });
    }
    Ok(match (s.basis, s.delta) {
        (BasisName::Nbernstein, None | Some(DeltaArg::Auto)) => (
            AutoDelta::new(s.order)
                .endpoints(s.endpoints)
                .shared(shared)
                .encode(demo)?
                .0,
            true,
        ),
        (BasisName::Nbernstein, Some(DeltaArg::Fixed(delta))) => (
            encode(demo, &Basis::nbernstein(s.order, delta)?, s.endpoints)?,
            false,
        ),
        // A δ with another basis is refused while parsing the arguments; ignore it here.
        (basis, _) => (
            encode(demo, &Basis::new(basis.kind(0.0), s.order)?, s.endpoints)?,
            false,
        ),
    })
}

/// What `vap encode` prints of each encoding.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Piece {
    Summary,
    /// The docs/method.md §13 object, with "file" and "demo" where asked.
    Json {
        with_file: bool,
    },
    Document,
}

/// `vap encode` on the demonstrations of a batch.
struct EncodeWork {
    settings: Settings,
    shared: Option<SharedGrid>,
    piece: Piece,
    /// `--periodic` (with its `--period`), else `None`.
    periodic: Option<Option<PeriodArg>>,
}

impl Work for EncodeWork {
    type Unit = String;
    type Out = Vec<String>;

    fn unit(&self, job: &Job, _unit: usize) -> Result<String> {
        if let Some(period) = self.periodic {
            let s = self.settings;
            let out = periodic::encode(&job.file, &job.demo, s.order, s.delta, period)?;
            return match self.piece {
                Piece::Summary => {
                    let mut text = String::new();
                    periodic::summary(&mut text, job, &out);
                    Ok(text)
                }
                Piece::Json { with_file } => periodic::json(job, &out, with_file),
                Piece::Document => periodic::document(job, &out),
            };
        }
        let out = encode_demo_shared(&job.file, &job.demo, self.settings, self.shared.as_ref())?;
        match self.piece {
            Piece::Summary => {
                let mut text = String::new();
                summary(&mut text, job, &out);
                Ok(text)
            }
            Piece::Json { with_file } => {
                let mut obj = EncodeJson::new(&job.demo, &out);
                if with_file {
                    obj.file = Some(job.file.clone());
                    obj.demo = Some(job.demo_index);
                }
                json_text(&obj)
            }
            Piece::Document => document(job, &out),
        }
    }

    fn finish(&self, _jobs: &[Arc<Job>], units: Vec<String>) -> Result<Vec<String>> {
        Ok(units)
    }
}

/// `vap encode`: the text (JSON or summary) to print; with `--jsonl`, printed as it comes.
pub fn run(args: &EncodeArgs) -> std::result::Result<String, Vec<CliError>> {
    let settings = Settings::from(&args.basis);
    if args.periodic {
        // The periodic basis is its own: the open basis's options do not apply to it.
        let refused = [
            (settings.basis != BasisName::Nbernstein, "--basis"),
            (settings.fit != Fit::Free, "--fit near"),
            (settings.timing != TimingName::Uniform, "--timing warped"),
            (settings.endpoints != Endpoints::Pinned, "--endpoints paper"),
        ];
        if let Some((_, option)) = refused.iter().find(|(bad, _)| *bad) {
            return Err(vec![CliError::other(
                "--periodic",
                format!(
                    "a closed polygon has no {option} (the periodic basis has no ends, no near \
                     fit and no warp)"
                ),
            )]);
        }
    }
    let pick = Pick::new(args.demo, args.all_demos);
    let batch = Batch::new(&args.files, &args.batch, args.read.hints(), pick)?;
    let style = batch.style(args.json || args.document, args.all_demos, "\n");
    let piece = match style {
        _ if args.document => Piece::Document,
        Style::Human { .. } => Piece::Summary,
        Style::Json { array } => Piece::Json { with_file: array },
        Style::Jsonl => Piece::Json { with_file: true },
    };
    let inputs = batch.len();
    let progress = Progress::new("encode", inputs, args.progress);
    batch::run_pieces(
        batch,
        style,
        |first| EncodeWork {
            settings,
            shared: if args.periodic {
                None
            } else {
                shared_grid(first, inputs, settings)
            },
            piece,
            periodic: args.periodic.then_some(args.period),
        },
        &progress,
        1,
    )
}

/// A readable summary of one encoding.
fn summary(out: &mut String, job: &Job, o: &Outcome) {
    let demo = &job.demo;
    let enc = &o.encoding;
    let n = enc.basis().order();
    demo_line(out, &job.file, job.demo_index, demo);
    let delta = match enc.basis().kind().delta() {
        Some(d) if o.delta_auto => format!(", δ = {} (automatic)", fmt_num(d)),
        Some(d) => format!(", δ = {}", fmt_num(d)),
        None => String::new(),
    };
    let _ = writeln!(
        out,
        "basis: {}, order {n}{delta}, endpoints {}",
        enc.basis().kind().name(),
        enc.endpoints().name(),
    );
    let e = enc.error();
    let _ = writeln!(
        out,
        "error: l2 = {}, rmse = {}, max = {}",
        fmt_num(e.l2),
        fmt_num(e.rmse),
        fmt_num(e.max)
    );
    let _ = match o.reach_limit {
        Some(limit) => writeln!(
            out,
            "fit: near (every VAP within {} × the path's extent; the farthest at {})",
            fmt_num(limit),
            fmt_num(o.reach)
        ),
        None => writeln!(
            out,
            "fit: free (the farthest VAP at {} × the path's extent from it)",
            fmt_num(o.reach)
        ),
    };
    let _ = writeln!(
        out,
        "manipulability: μ = {} (m = {})",
        fmt_mu(o.manipulability),
        manip_samples(enc.basis())
    );
    let vaps = n.saturating_sub(1);
    let _ = writeln!(
        out,
        "points (source, {vaps} VAP{}, sink):",
        if vaps == 1 { "" } else { "s" }
    );
    let _ = write!(out, "{:>5}  {:<6}", "k", "role");
    for dim in demo.dims() {
        let _ = write!(out, " {:>14}", shown(dim));
    }
    out.push('\n');
    for (k, col) in enc.points().column_iter().enumerate() {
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

/// One row of `vap compare`.
#[derive(Debug, Clone, Serialize)]
pub struct CompareJson {
    pub order: usize,
    pub basis: &'static str,
    pub delta: Option<Real>,
    pub error: ErrorJson,
    pub manipulability: Real,
    /// Why `manipulability` is `null`, where it is.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub manipulability_note: Option<&'static str>,
}

/// `vap compare`: Bernstein, N-Bernstein (automatic δ) and power on one demonstration.
pub fn compare(args: &CompareArgs) -> std::result::Result<String, Vec<CliError>> {
    let jobs = input::load_jobs(
        std::slice::from_ref(&args.file),
        &args.read.hints(),
        Pick::One(args.demo.unwrap_or(1)),
    )?;
    let Some(job) = jobs.into_iter().next() else {
        return Err(vec![CliError::other(
            args.file.display(),
            "holds no demonstrations",
        )]);
    };
    // Every order must fit the samples before any encoding starts.
    check_orders_fit(job.demo.sample_count(), &args.order.orders)
        .map_err(|e| vec![CliError::other(&job.file, e)])?;
    let bases = [
        BasisName::Bernstein,
        BasisName::Nbernstein,
        BasisName::Power,
    ];
    let cases: Vec<(usize, BasisName)> = args
        .order
        .orders
        .iter()
        .flat_map(|&n| bases.iter().map(move |&b| (n, b)))
        .collect();
    let progress = Progress::new("compare", cases.len(), args.progress);
    let results: Vec<Result<Outcome>> = cases
        .par_iter()
        .map(|&(order, basis)| {
            let s = Settings {
                basis,
                order,
                delta: None,
                endpoints: args.endpoints.into(),
                fit: Fit::Free,
                reach: vap_core::near::DEFAULT_REACH,
                timing: TimingName::Uniform,
            };
            let out = encode_demo(&job.file, &job.demo, s);
            progress.step();
            out
        })
        .collect();
    progress.finish();
    // The first error (in order) is the one to report: the others are the same file's.
    let outcomes = results
        .into_iter()
        .collect::<Result<Vec<_>>>()
        .map_err(|e| vec![e])?;
    let rows: Vec<CompareJson> = outcomes
        .iter()
        .map(|o| CompareJson {
            order: o.encoding.basis().order(),
            basis: o.encoding.basis().kind().name(),
            delta: o.encoding.basis().kind().delta(),
            error: o.encoding.error().into(),
            manipulability: o.manipulability,
            manipulability_note: mu_note(o.manipulability),
        })
        .collect();
    if args.json {
        return to_json(&rows).map_err(|e| vec![e]);
    }
    let demo = &job.demo;
    let mut out = String::new();
    let _ = writeln!(
        out,
        "{} (demo {}, \"{}\"): {} samples × {} dims, endpoints {}",
        shown(&job.file),
        job.demo_index,
        shown(demo.name()),
        demo.sample_count(),
        demo.dim_count(),
        Endpoints::from(args.endpoints).name(),
    );
    let _ = writeln!(
        out,
        "{:>5}  {:<10} {:>10} {:>12} {:>12} {:>12} {:>12}",
        "order", "basis", "δ", "l2", "rmse", "max", "μ"
    );
    for r in &rows {
        let delta = r.delta.map_or_else(|| "-".to_string(), fmt_num);
        let _ = writeln!(
            out,
            "{:>5}  {:<10} {:>10} {:>12} {:>12} {:>12} {:>12}",
            r.order,
            r.basis,
            delta,
            fmt_num(r.error.l2),
            fmt_num(r.error.rmse),
            fmt_num(r.error.max),
            fmt_num(r.manipulability),
        );
    }
    if rows.iter().any(|r| !r.manipulability.is_finite()) {
        let _ = writeln!(out, "μ = inf: {SINGULAR_NOTE}");
    }
    Ok(out)
}

/// `vap encode --document`: the VAP document of one encoding, as JSON text (no line break).
pub fn document(job: &Job, out: &Outcome) -> Result<String> {
    let record = FitRecord {
        fit: out.fit,
        reach: Some(out.reach),
        reach_limit: out.reach_limit,
        delta_auto: out.delta_auto,
    };
    let doc = document_of(&job.demo, &out.encoding, &record).map_err(CliError::from)?;
    json_text(&doc)
}
