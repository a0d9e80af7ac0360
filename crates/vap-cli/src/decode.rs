//! `vap decode`: the trajectory a VAP document's points decode to, at the times asked for, with
//! velocities and accelerations, as CSV, JSON or NumPy's .npy (`vap encode --document` writes
//! such documents).
//!
//! The columns are `t` (seconds, on the movement's own clock: from its first sample's time to
//! that plus `duration_secs`), each dim, then `<dim>_vel` (units per second), then `<dim>_acc`
//! (units per second²). The times are the document's trajectory times by default, or from the
//! start to the end at `--rate` Hz (the end included when the rate divides the duration), or
//! read from `--times FILE`. A document with an orientation (docs/method.md §15) writes its
//! orientation dims (quaternions or rotation vectors) as the rotation matrix's nine entries, the
//! angular velocity and its derivative (`--orientation coordinates` keeps the stored dims). A
//! periodic document (docs/method.md §17) decodes at any times — it repeats — and with `--rate`
//! until `--until`.

use std::io::Read as _;
use std::path::{Path, PathBuf};

use clap::{Args, ValueEnum};
use nalgebra::DMatrix;
use serde::Serialize;
use vap_core::Real;
use vap_io::encoded::{encoding_of, periodic_of};
use vap_io::trajectory::{
    Trajectory, decode_periodic_trajectory, decode_trajectory, times_at_rate, times_until,
};

use crate::args::{self, check_basis_size};
use crate::error::{CliError, Result};
use crate::input::MAX_INPUT_BYTES;
use crate::output::to_json;

/// How `vap decode` writes a document's orientation dims.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum OrientationFormat {
    /// The rotation matrix's nine entries, row-major (`<base>r1` … `<base>r9`), the angular
    /// velocity in rad/s (`<base>wx` …) and its derivative (`<base>wx_acc` …).
    Matrix,
    /// The orientation's dims as stored (quaternions or rotation vectors), like any other dim.
    #[value(alias = "vector")]
    Coordinates,
}

/// How `vap decode` writes the trajectory.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum TrajectoryFormat {
    /// A header (`t,x,y,x_vel,…`) and one row per time; numbers in shortest round-trip form.
    Csv,
    /// {"name", "dims", "columns", "t", "positions", "velocities"?, "accelerations"?}, one
    /// array of d numbers per time.
    Json,
    /// NumPy's .npy: one float64 row per time, the CSV's columns in its order (needs
    /// --output: it is binary).
    Npy,
}

#[derive(Debug, Clone, Args)]
pub struct DecodeArgs {
    /// A VAP document (`vap encode --document`, `vap clone --json`, or the editor's export).
    #[arg(value_name = "DOC.json")]
    pub file: PathBuf,
    /// Samples per second, from the movement's start to its end [default: the document's
    /// trajectory times].
    #[arg(long, value_name = "HZ", allow_negative_numbers = true, value_parser = args::parse_rate,
          conflicts_with = "times")]
    pub rate: Option<f64>,
    /// Times in seconds on the movement's clock, one per line (blank lines, `#` comments and a
    /// header line such as `t` are skipped).
    #[arg(long, value_name = "FILE")]
    pub times: Option<PathBuf>,
    /// 0: positions; 1: and velocities (`<dim>_vel`, per second); 2: and accelerations
    /// (`<dim>_acc`, per second²).
    #[arg(long, value_name = "0|1|2", default_value_t = 0,
          value_parser = clap::value_parser!(u8).range(0..=2))]
    pub derivatives: u8,
    /// Output format.
    #[arg(long, value_enum, default_value_t = TrajectoryFormat::Csv)]
    pub format: TrajectoryFormat,
    /// A periodic document (`vap encode --periodic`) with --rate: decode until this time in
    /// seconds on the movement's clock, past the recording's end (the movement repeats).
    #[arg(
        long,
        value_name = "S",
        allow_negative_numbers = true,
        requires = "rate"
    )]
    pub until: Option<f64>,
    /// For a document with an orientation (`vap encode --group pose`): write it as rotation
    /// matrices (every one orthonormal with determinant 1) or as the stored coordinates.
    #[arg(long, value_enum, default_value_t = OrientationFormat::Matrix)]
    pub orientation: OrientationFormat,
    /// Write to this file instead of standard output.
    #[arg(long, short, value_name = "PATH")]
    pub output: Option<PathBuf>,
}

/// The JSON output of `vap decode --format json`.
#[derive(Debug, Serialize)]
struct TrajectoryJson<'a> {
    name: &'a str,
    dims: &'a [String],
    columns: Vec<String>,
    t: &'a [Real],
    positions: Vec<Vec<Real>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    velocities: Option<Vec<Vec<Real>>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    accelerations: Option<Vec<Vec<Real>>>,
}

/// `vap decode`: the text to print (empty when written to `--output`).
pub fn run(args: &DecodeArgs) -> Result<String> {
    if args.format == TrajectoryFormat::Npy && args.output.is_none() {
        return Err(CliError::other(
            "--format npy",
            "writes a binary file: give --output PATH",
        ));
    }
    let file = args.file.display().to_string();
    let bytes = read_bounded(&args.file, &file)?;
    let doc = vap_io::read_document(&file, &bytes)?;
    if let Some(periodic) = periodic_of(&file, &doc)? {
        let tr = decode_periodic(args, &doc, &periodic)?;
        let columns = tr.columns(&doc.dims);
        return write_out(args, &doc, &tr, &doc.dims, columns);
    } else if args.until.is_some() {
        return Err(CliError::other(
            "--until",
            "decodes past the end of a periodic document only; this one is open (it has an end)",
        ));
    }
    let read = encoding_of(&file, &doc)?;
    let order = read.encoding.basis().order();
    let (times, what) = match (&args.times, args.rate) {
        (Some(path), _) => {
            let name = path.display().to_string();
            (read_times(path, &name)?, name)
        }
        (None, Some(rate)) => (
            times_at_rate("--rate", (&read).into(), rate, order)?,
            "--rate".to_owned(),
        ),
        (None, None) => (doc.trajectory.t.clone(), file.clone()),
    };
    check_basis_size(times.len(), order).map_err(|e| CliError::other(&what, e))?;
    let tr = decode_trajectory(
        &what,
        &read.encoding,
        (&read).into(),
        &times,
        args.derivatives,
    )?;
    let (tr, dims, columns) = match doc.orientation() {
        Some(o) if args.orientation == OrientationFormat::Matrix => {
            let pose = tr.with_rotations(&doc.dims, &o);
            (pose.trajectory, pose.position_names, pose.columns)
        }
        _ => {
            let columns = tr.columns(&doc.dims);
            (tr, doc.dims.clone(), columns)
        }
    };
    write_out(args, &doc, &tr, &dims, columns)
}

/// A periodic document's trajectory at the times asked for: `--times` (any times: the movement
/// repeats), `--rate` from the start to `--until` (default: the end of the recording), or the
/// document's trajectory times.
fn decode_periodic(
    args: &DecodeArgs,
    doc: &vap_io::VapDocument,
    enc: &vap_core::periodic::PeriodicEncoding,
) -> Result<Trajectory> {
    let start = doc
        .trajectory
        .t
        .first()
        .copied()
        .unwrap_or(enc.start_secs());
    let (times, what) = match (&args.times, args.rate) {
        (Some(path), _) => {
            let name = path.display().to_string();
            (read_times(path, &name)?, name)
        }
        (None, Some(rate)) => {
            let end = args.until.unwrap_or(start + doc.duration_secs);
            (
                times_until(("--rate", "--until"), start, end, rate)?,
                "--rate".to_owned(),
            )
        }
        (None, None) => (doc.trajectory.t.clone(), doc.name.clone()),
    };
    Ok(decode_periodic_trajectory(
        &what,
        enc,
        &times,
        args.derivatives,
    )?)
}

/// Writes the trajectory in the format asked for, to `--output` or as the text to print.
fn write_out(
    args: &DecodeArgs,
    doc: &vap_io::VapDocument,
    tr: &Trajectory,
    dims: &[String],
    columns: Vec<String>,
) -> Result<String> {
    let bytes = match args.format {
        TrajectoryFormat::Npy => tr.to_npy(),
        TrajectoryFormat::Json => to_json(&TrajectoryJson {
            name: &doc.name,
            dims,
            columns,
            t: &tr.t,
            positions: rows(&tr.positions),
            velocities: tr.velocities.as_ref().map(rows),
            accelerations: tr.accelerations.as_ref().map(rows),
        })?
        .into_bytes(),
        TrajectoryFormat::Csv => tr.to_csv_with(&columns).into_bytes(),
    };
    match &args.output {
        Some(path) => {
            std::fs::write(path, bytes).map_err(|source| CliError::File {
                file: path.display().to_string(),
                action: "write",
                source,
            })?;
            Ok(String::new())
        }
        // CSV and JSON are text (npy without --output was refused above).
        None => String::from_utf8(bytes).map_err(|e| CliError::other("stdout", e.to_string())),
    }
}

/// Columns of a d × m matrix as m rows of d numbers.
fn rows(m: &DMatrix<Real>) -> Vec<Vec<Real>> {
    m.column_iter()
        .map(|c| c.iter().copied().collect())
        .collect()
}

/// The times of a `--times` file: one number per line; blank lines, `#` comments and a first
/// line that is not a number (a header) are skipped.
fn read_times(path: &Path, file: &str) -> Result<Vec<Real>> {
    let bytes = read_bounded(path, file)?;
    let text = std::str::from_utf8(&bytes)
        .map_err(|e| CliError::other(file, format!("not UTF-8 text: {e}")))?;
    let mut times = Vec::new();
    let mut seen_line = false;
    for (i, line) in text.lines().enumerate() {
        let field = line.split('#').next().unwrap_or("").trim();
        if field.is_empty() {
            continue;
        }
        match field.parse::<Real>() {
            Ok(t) if t.is_finite() => times.push(t),
            Ok(_) => {
                return Err(CliError::other(
                    file,
                    format!("line {}: time must be finite: {field:?}", i + 1),
                ));
            }
            Err(_) if !seen_line => {}
            Err(_) => {
                return Err(CliError::other(
                    file,
                    format!("line {}: not a number: {field:?}", i + 1),
                ));
            }
        }
        seen_line = true;
    }
    if times.is_empty() {
        return Err(CliError::other(file, "holds no times"));
    }
    Ok(times)
}

/// The bytes of a file, refusing one over the input limit before reading it all.
fn read_bounded(path: &Path, file: &str) -> Result<Vec<u8>> {
    let err = |source| CliError::File {
        file: file.to_owned(),
        action: "read",
        source,
    };
    let f = std::fs::File::open(path).map_err(err)?;
    let meta = f.metadata().map_err(err)?;
    if meta.is_dir() {
        return Err(CliError::other(file, "is a directory, not a file"));
    }
    let mut bytes = Vec::new();
    // `take` bounds what is read even if the file grows meanwhile (or is a pipe).
    f.take(MAX_INPUT_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(err)?;
    if bytes.len() as u64 > MAX_INPUT_BYTES {
        return Err(CliError::TooLarge {
            file: file.to_owned(),
            bytes: meta.len().max(bytes.len() as u64),
            limit: MAX_INPUT_BYTES,
        });
    }
    Ok(bytes)
}
