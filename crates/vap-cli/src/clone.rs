//! `vap clone`: move the sink of encoded demonstrations and keep their local shape (docs/method.md §7).
//!
//! Each demonstration is encoded (the same options as `vap encode`), translated to the source
//! (`--source`, or for several demonstrations the mean of their sources, so a set starts at one
//! common point), then cloned to `--sink` with vap-core's shape-keeping clone (default), the paper's cosine
//! warp or the ramp. The output is a
//! VAP document (docs/method.md §12) per clone: the cloned points, the trajectory they decode to at the
//! demonstration's own sample times, the `clone` block (method, original sink, loss) and the
//! original samples as `demonstration`, so the editor re-opens the clone over its data.

use std::fmt::Write as _;

use nalgebra::DMatrix;
use rayon::prelude::*;
use serde_json::{Map, json};
use vap_core::clone::{CloneMethod, Cloned, clone_pose, shift_source};
use vap_core::near::Fit;
use vap_core::{Encoding, Real};
use vap_io::VapDocument;
use vap_io::document::{
    BasisBlock, CURRENT_VERSION, CloneBlock, FORMAT, FitBlock, OrientationBlock, TimingBlock,
    Trajectory,
};

use crate::cli::CloneArgs;
use crate::encode::{Settings, encode_demo};
use crate::error::{CliError, Result, collect_all};
use crate::input::{self, Job, Pick};
use crate::output::{fmt_num, json_controls_escaped, shown};
use crate::progress::Progress;

/// One demonstration's clone.
#[derive(Debug, Clone)]
struct Outcome {
    encoding: Encoding,
    cloned: Cloned,
    /// The source the clone starts at.
    source: Vec<Real>,
}

/// `vap clone`: the text (JSON documents or a summary) to print.
pub fn run(args: &CloneArgs) -> std::result::Result<String, Vec<CliError>> {
    let settings = Settings::from(&args.basis);
    let pick = Pick::new(args.demo, args.all_demos);
    let jobs = input::load_jobs(&args.files, &args.read.hints(), pick)?;
    let dims_ok: Vec<CliError> = jobs
        .iter()
        .filter_map(|job| check_sink(job, args).err())
        .chain(args.source.iter().flat_map(|source| {
            jobs.iter()
                .filter_map(|job| check_dims(job, "--source", &source.0).err())
        }))
        .collect();
    if !dims_ok.is_empty() {
        return Err(dims_ok);
    }
    let progress = Progress::new("clone", jobs.len(), args.progress);
    let encodings: Vec<Result<Encoding>> = jobs
        .par_iter()
        .map(|job| {
            let enc = encode_demo(&job.file, &job.demo, settings).map(|o| o.encoding);
            progress.step();
            enc
        })
        .collect();
    progress.finish();
    let encodings = collect_all(encodings)?;
    let source = match &args.source {
        Some(s) => Some(s.0.clone()),
        None if encodings.len() > 1 => Some(mean_source(&encodings)),
        None => None,
    };
    let method: CloneMethod = args.method.into();
    let outcomes: Vec<Result<Outcome>> = jobs
        .iter()
        .zip(encodings)
        .map(|(job, encoding)| {
            let sink = full_sink(job, &encoding, args)?;
            clone_one(job, encoding, source.as_deref(), &sink, method)
        })
        .collect();
    let outcomes = collect_all(outcomes)?;
    let as_array = jobs.len() > 1 || args.all_demos;
    if args.json {
        let docs = jobs
            .iter()
            .zip(&outcomes)
            .map(|(job, o)| document(job, o, method, settings))
            .collect::<Result<Vec<_>>>()
            .map_err(|e| vec![e])?;
        // Each document is written by vap-io, which refuses one it would not read back (over
        // its size limit); an array is those documents, comma-separated.
        let texts = docs
            .iter()
            .zip(&jobs)
            .map(|(doc, job)| {
                vap_io::document::to_json_compact(doc)
                    .map(json_controls_escaped)
                    .map_err(|e| CliError::other(&job.file, written_problem(&e)))
            })
            .collect::<Result<Vec<_>>>()
            .map_err(|e| vec![e])?;
        return Ok(match texts.as_slice() {
            [one] if !as_array => format!("{one}\n"),
            all => format!("[{}]\n", all.join(",")),
        });
    }
    let mut text = String::new();
    for (i, (job, o)) in jobs.iter().zip(&outcomes).enumerate() {
        if i > 0 {
            text.push('\n');
        }
        summary(&mut text, job, o, method);
    }
    Ok(text)
}

/// Why the clone's document cannot be written, without vap-io's source name (the document's
/// name): the caller names the input file instead.
fn written_problem(e: &vap_io::IoError) -> String {
    match e {
        vap_io::IoError::TooLarge {
            limit,
            got: Some(got),
            ..
        } => format!(
            "the clone's VAP document would be {got} bytes, over the limit of {limit} that vap \
             reads back: resample to fewer samples"
        ),
        other => other.to_string(),
    }
}

/// `--sink` has one coordinate per dim, or with `--sink-rotation` one per dim other than the
/// orientation's, and the data has an orientation then.
fn check_sink(job: &Job, args: &CloneArgs) -> Result<()> {
    let Some(rotation) = &args.sink_rotation else {
        return check_dims(job, "--sink", &args.sink.0);
    };
    let Some(o) = job.demo.orientation() else {
        return Err(CliError::other(
            &job.file,
            "--sink-rotation needs an orientation, which this data has none of (read a JIGSAWS \
             file with --group pose)",
        ));
    };
    if rotation.0.len() != 9 {
        return Err(CliError::other(
            "--sink-rotation",
            format!(
                "must hold the 9 entries of a rotation matrix (row by row), got {}",
                rotation.0.len()
            ),
        ));
    }
    let others: Vec<&str> = job
        .demo
        .dims()
        .iter()
        .enumerate()
        .filter(|(i, _)| !o.dims().contains(i))
        .map(|(_, d)| d.as_str())
        .collect();
    if args.sink.0.len() == others.len() {
        return Ok(());
    }
    Err(CliError::other(
        &job.file,
        format!(
            "with --sink-rotation, --sink gives the dims other than the orientation's: {} \
             coordinate{} ({}), got {}",
            others.len(),
            if others.len() == 1 { "" } else { "s" },
            others.join(", "),
            args.sink.0.len()
        ),
    ))
}

/// The new sink in every dim: `--sink`, with `--sink-rotation` the orientation's dims from
/// that rotation (checked by [`check_sink`]).
fn full_sink(job: &Job, encoding: &Encoding, args: &CloneArgs) -> Result<Vec<Real>> {
    let (Some(rotation), Some(o)) = (&args.sink_rotation, job.demo.orientation()) else {
        return Ok(args.sink.0.clone());
    };
    let r = nalgebra::Matrix3::from_row_slice(&rotation.0);
    let old = encoding.sink();
    let coordinates = o.coordinates_of(&r, &old[o.dims()], 0).map_err(|e| {
        CliError::other(
            "--sink-rotation",
            e.to_string().replacen("sample 0 is", "is", 1),
        )
    })?;
    let mut others = args.sink.0.iter().copied();
    Ok((0..job.demo.dim_count())
        .map(|i| match i.checked_sub(o.first_dim) {
            Some(k) if k < coordinates.len() => coordinates[k],
            _ => others.next().unwrap_or(Real::NAN),
        })
        .collect())
}

/// A point given on the command line must have one coordinate per dim of the data.
fn check_dims(job: &Job, option: &str, point: &[Real]) -> Result<()> {
    let d = job.demo.dim_count();
    if point.len() == d {
        return Ok(());
    }
    Err(CliError::other(
        &job.file,
        format!(
            "{option} has {} coordinate{} but the data has {d} dim{} ({})",
            point.len(),
            if point.len() == 1 { "" } else { "s" },
            if d == 1 { "" } else { "s" },
            job.demo.dims().join(", ")
        ),
    ))
}

/// The mean of the encodings' sources (all have the same dims, checked against `--sink`).
fn mean_source(encodings: &[Encoding]) -> Vec<Real> {
    let d = encodings.first().map_or(0, |e| e.points().nrows());
    let mut mean = vec![0.0; d];
    for e in encodings {
        for (m, s) in mean.iter_mut().zip(e.source()) {
            *m += s;
        }
    }
    let count = encodings.len().max(1) as Real;
    mean.iter_mut().for_each(|m| *m /= count);
    mean
}

fn clone_one(
    job: &Job,
    encoding: Encoding,
    source: Option<&[Real]>,
    sink: &[Real],
    method: CloneMethod,
) -> Result<Outcome> {
    let core = |e| CliError::core(&job.file, e);
    let shifted: DMatrix<Real> = match source {
        Some(s) => shift_source(encoding.points(), s).map_err(core)?,
        None => encoding.points().clone(),
    };
    // A pose's extent is its position's: the orientation's radians are cloned by the ramp.
    let orientation = job.demo.orientation();
    let others: Vec<usize> = (0..job.demo.dim_count())
        .filter(|i| orientation.is_none_or(|o| !o.dims().contains(i)))
        .collect();
    let extent = vap_core::near::extent(&job.demo.positions().select_rows(&others));
    let cloned = clone_pose(&shifted, sink, method, Some(extent), orientation).map_err(core)?;
    Ok(Outcome {
        source: shifted.column(0).iter().copied().collect(),
        encoding,
        cloned,
    })
}

/// The VAP document of one clone.
fn document(job: &Job, o: &Outcome, method: CloneMethod, s: Settings) -> Result<VapDocument> {
    let demo = &job.demo;
    let core = |e| CliError::core(&job.file, e);
    let basis = o.encoding.basis().clone();
    let clone_encoding = Encoding::from_points(
        basis.clone(),
        o.encoding.endpoints(),
        o.cloned.points.clone(),
        o.encoding.error(),
    )
    .map_err(core)?
    .with_timing(o.encoding.timing());
    let curve = clone_encoding.decode(&demo.t_norm()).map_err(core)?;
    let columns = |m: &DMatrix<Real>| -> Vec<Vec<Real>> {
        m.column_iter()
            .map(|c| c.iter().copied().collect())
            .collect()
    };
    let mut clone_extra = Map::new();
    clone_extra.insert("fallback_dims".into(), json!(o.cloned.fallback_rows));
    clone_extra.insert("original_source".into(), json!(o.encoding.source()));
    let mut extra = Map::new();
    // The editor shows the clone as edited points over the original samples.
    extra.insert(
        "editor".into(),
        json!({ "delta_auto": false, "edited": true }),
    );
    let doc = VapDocument {
        format: FORMAT.into(),
        version: CURRENT_VERSION,
        name: format!("{} (clone)", demo.name()),
        dims: demo.dims().to_vec(),
        basis: BasisBlock {
            kind: basis.kind().name().into(),
            order: basis.order(),
            delta: basis.kind().delta(),
            extra: Map::new(),
        },
        endpoints: o.encoding.endpoints().name().into(),
        points: columns(&o.cloned.points),
        duration_secs: demo.duration_secs(),
        trajectory: Trajectory {
            t: demo.times_secs().to_vec(),
            positions: columns(&curve),
            extra: Map::new(),
        },
        // The fit of the encoding that was cloned: its points' reach over the demonstration.
        fit: Some(FitBlock::new(
            s.fit.name(),
            vap_core::near::reach(o.encoding.points(), demo.positions()),
            (s.fit == Fit::Near).then_some(s.reach),
        )),
        clone: Some(CloneBlock {
            method: method.name().into(),
            original_sink: o.encoding.sink(),
            loss: o.cloned.loss,
            extra: clone_extra,
        }),
        demonstration: Some(Trajectory::from_demonstration(demo)),
        orientation: OrientationBlock::of_demonstration(demo),
        timing: TimingBlock::of(o.encoding.timing()),
        periodic: None,
        extra,
    };
    vap_io::document::validate(&job.file, &doc)
        .map_err(|e| CliError::other(&job.file, e.to_string()))?;
    Ok(doc)
}

fn point_text(p: &[Real]) -> String {
    let parts: Vec<String> = p.iter().map(|&v| fmt_num(v)).collect();
    format!("({})", parts.join(", "))
}

/// A readable summary of one clone.
fn summary(out: &mut String, job: &Job, o: &Outcome, method: CloneMethod) {
    let n = o.cloned.points.ncols().saturating_sub(1);
    let _ = writeln!(
        out,
        "{} (demo {}): {} order {n}, {} clone",
        shown(&job.file),
        job.demo_index,
        o.encoding.basis().kind().name(),
        method.name()
    );
    let sink: Vec<Real> = o.cloned.points.column(n).iter().copied().collect();
    let _ = writeln!(
        out,
        "  source {}  sink {} → {}",
        point_text(&o.source),
        point_text(&o.encoding.sink()),
        point_text(&sink)
    );
    let _ = writeln!(out, "  cosine loss {}", fmt_num(o.cloned.loss));
    if !o.cloned.fallback_rows.is_empty() {
        let dims: Vec<&str> = o
            .cloned
            .fallback_rows
            .iter()
            .filter_map(|&i| job.demo.dims().get(i).map(String::as_str))
            .collect();
        let _ = writeln!(
            out,
            "  no positive scale in {}: ramp used there (the bounded cosine optimum)",
            dims.join(", ")
        );
    }
}
