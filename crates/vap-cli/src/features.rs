//! `vap features`: skill features of demonstrations (docs/method.md §10) and a 2-D embedding of the set.
//!
//! Every picked demonstration is encoded (as `vap encode` would: default N-Bernstein, order 20,
//! automatic δ, pinned) and turned into one row of [`vap_core::features`]' named columns; the
//! rows are computed in parallel and printed in input order (files, then demonstrations).
//!
//! What is printed (these names are a contract, like docs/method.md §13's: extend, rename nothing):
//!
//! - `--json`: `{"names": [p column names], "rows": [{"file", "demo", "label"?, "values":
//!   [p numbers]}]}` — the names once, since every row has the same columns.
//! - `--embed pca|tsne --json`: `[{"file", "demo", "x", "y", "label"?}]`, one object per row.
//! - without `--json`: CSV for spreadsheets, a header `file,demo[,label],<names…>` (or
//!   `…,x,y` with `--embed`) and one line per row; fields are quoted where needed.
//!
//! `demo` is 1-based; `label` (with `--label-from-name`) is the file name without its
//! extension — the shape, for LASA. All demonstrations of a set must have the same dims (same
//! names, same order), or the command fails naming each file that differs from the first.

use std::fmt::Write as _;
use std::path::Path;

use rayon::prelude::*;
use serde::Serialize;
use vap_core::embed::{PcaOptions, Scaling, TsneOptions, pca_2d, tsne_2d};
use vap_core::features::{
    FeatureGroup, FeatureGroups, FeatureOptions, feature_matrix, features_of_encoding,
};
use vap_core::{FeatureVector, Real};

use crate::cli::{EmbedName, FeaturesArgs, ScaleName};
use crate::encode::{Settings, fit_demo, shared_grid};
use crate::error::{CliError, Result, collect_all};
use crate::input::{self, Job, Pick};
use crate::output::to_json;
use crate::progress::Progress;

/// The most rows `--embed tsne` takes: the exact method holds two N × N matrices (N = 5000:
/// 400 MB) and costs O(N²) per step.
pub const MAX_TSNE_ROWS: usize = 5000;

/// The core's settings from the command line.
pub fn options(args: &FeaturesArgs) -> FeatureOptions {
    FeatureOptions {
        order: args.basis.order,
        endpoints: args.basis.endpoints.into(),
        deviation_len: args.deviation_len,
        curvature_len: args.curvature_grid,
        fft_bins: args.fft_bins,
        curvature_from: args.curvature_from.into(),
        curvature_along: args.curvature_along.into(),
        curvature_planes: args.curvature_planes,
        groups: if args.feature_groups.is_empty() {
            FeatureGroups::default()
        } else {
            let groups: Vec<FeatureGroup> = args.feature_groups.iter().map(|&g| g.into()).collect();
            FeatureGroups::only(&groups)
        },
    }
}

/// A combination of options that cannot work, as a usage message (exit status 2).
pub fn usage_problem(args: &FeaturesArgs) -> Option<String> {
    if let Err(e) = options(args).check() {
        return Some(format!(
            "{e} (--deviation-len, --curvature-grid, --fft-bins)"
        ));
    }
    let tsne_only = args.perplexity.is_some() || args.seed.is_some() || args.iterations.is_some();
    if tsne_only && args.embed != Some(EmbedName::Tsne) {
        return Some("--perplexity, --seed and --iterations apply only to --embed tsne".into());
    }
    if args.scale.is_some() && args.embed.is_none() {
        return Some("--scale applies only to --embed".into());
    }
    None
}

/// `--json` without `--embed`.
#[derive(Debug, Serialize)]
struct FeaturesJson<'a> {
    names: &'a [String],
    rows: Vec<RowJson<'a>>,
}

#[derive(Debug, Serialize)]
struct RowJson<'a> {
    file: &'a str,
    demo: usize,
    #[serde(skip_serializing_if = "Option::is_none")]
    label: Option<&'a str>,
    values: &'a [Real],
}

/// One point of `--embed … --json`.
#[derive(Debug, Serialize)]
struct PointJson<'a> {
    file: &'a str,
    demo: usize,
    x: Real,
    y: Real,
    #[serde(skip_serializing_if = "Option::is_none")]
    label: Option<&'a str>,
}

/// `vap features`: the text (JSON or CSV) to print.
pub fn run(args: &FeaturesArgs) -> std::result::Result<String, Vec<CliError>> {
    let settings = Settings::from(&args.basis);
    let opts = options(args);
    let pick = Pick::new(args.demo, args.all_demos);
    let jobs = input::load_jobs(&args.files, &args.read.hints(), pick)?;
    check_same_dims(&jobs)?;
    let shared = shared_grid(&jobs, settings);
    let progress = Progress::new("features", jobs.len(), args.progress);
    let results: Vec<Result<FeatureVector>> = jobs
        .par_iter()
        .map(|job| {
            let row = fit_demo(&job.file, &job.demo, settings, shared.as_ref()).and_then(|enc| {
                features_of_encoding(&job.demo, &enc, &opts)
                    .map_err(|e| CliError::core(&job.file, e))
            });
            progress.step();
            row
        })
        .collect();
    progress.finish();
    let rows = collect_all(results)?;
    let labels: Vec<Option<String>> = jobs
        .iter()
        .map(|job| args.label_from_name.then(|| label_of(&job.file)))
        .collect();
    let text = match args.embed {
        None => print_features(&jobs, &labels, &rows, args.json),
        Some(method) => {
            let coords = embed(args, method, &rows)?;
            print_embedding(&jobs, &labels, &coords, args.json)
        }
    };
    text.map_err(|e| vec![e])
}

/// The rows' 2-D coordinates (N × 2).
fn embed(
    args: &FeaturesArgs,
    method: EmbedName,
    rows: &[FeatureVector],
) -> std::result::Result<Vec<[Real; 2]>, Vec<CliError>> {
    let what = match method {
        EmbedName::Pca => "pca",
        EmbedName::Tsne => "tsne",
    };
    let fail = |e: vap_core::CoreError| vec![CliError::other(what, e.to_string())];
    let data = feature_matrix(rows).map_err(fail)?;
    let scaling = match args.scale.unwrap_or(ScaleName::Groups) {
        ScaleName::None => Scaling::None,
        ScaleName::Columns => Scaling::Columns,
        ScaleName::Groups => Scaling::Groups(
            rows.first()
                .map_or(&[][..], |r| r.groups())
                .iter()
                .map(|&g| g as usize)
                .collect(),
        ),
    };
    let coords = match method {
        EmbedName::Pca => pca_2d(&data, &PcaOptions { scaling }).map_err(fail)?.coords,
        EmbedName::Tsne => {
            if data.nrows() > MAX_TSNE_ROWS {
                return Err(vec![CliError::other(
                    what,
                    format!(
                        "{} rows, over the limit of {MAX_TSNE_ROWS} for the exact t-SNE: use \
                         --embed pca",
                        data.nrows()
                    ),
                )]);
            }
            let defaults = TsneOptions::default();
            let opts = TsneOptions {
                perplexity: args.perplexity.unwrap_or(defaults.perplexity),
                iterations: args.iterations.unwrap_or(defaults.iterations),
                seed: args.seed.unwrap_or(defaults.seed),
                scaling,
                ..defaults
            };
            tsne_2d(&data, &opts).map_err(fail)?.coords
        }
    };
    Ok(coords.row_iter().map(|r| [r[0], r[1]]).collect())
}

/// Every demonstration must have the first one's dims: one error per file that differs.
fn check_same_dims(jobs: &[Job]) -> std::result::Result<(), Vec<CliError>> {
    let Some(first) = jobs.first() else {
        return Ok(());
    };
    let want = first.demo.dims();
    let mut errors: Vec<CliError> = Vec::new();
    let mut reported: Vec<&str> = Vec::new();
    for job in jobs.iter().skip(1) {
        if job.demo.dims() != want && !reported.contains(&job.file.as_str()) {
            reported.push(&job.file);
            errors.push(CliError::other(
                &job.file,
                format!(
                    "demo {} has dims ({}) but demo {} of {} has ({}): every demonstration of \
                     a feature set needs the same dims",
                    job.demo_index,
                    job.demo.dims().join(", "),
                    first.demo_index,
                    first.file,
                    want.join(", "),
                ),
            ));
        }
    }
    if errors.is_empty() {
        Ok(())
    } else {
        Err(errors)
    }
}

/// The file name without its extension.
fn label_of(file: &str) -> String {
    Path::new(file)
        .file_stem()
        .map_or_else(|| file.to_string(), |s| s.to_string_lossy().into_owned())
}

fn print_features(
    jobs: &[Job],
    labels: &[Option<String>],
    rows: &[FeatureVector],
    json: bool,
) -> Result<String> {
    let names: &[String] = rows.first().map_or(&[], |r| r.names());
    if json {
        let rows = jobs
            .iter()
            .zip(labels)
            .zip(rows)
            .map(|((job, label), fv)| RowJson {
                file: &job.file,
                demo: job.demo_index,
                label: label.as_deref(),
                values: fv.values(),
            })
            .collect();
        return to_json(&FeaturesJson { names, rows });
    }
    let header: Vec<&str> = names.iter().map(String::as_str).collect();
    let mut out = csv_header(labels, &header);
    for ((job, label), fv) in jobs.iter().zip(labels).zip(rows) {
        csv_row(&mut out, job, label.as_deref(), fv.values());
    }
    Ok(out)
}

fn print_embedding(
    jobs: &[Job],
    labels: &[Option<String>],
    coords: &[[Real; 2]],
    json: bool,
) -> Result<String> {
    if json {
        let points: Vec<PointJson> = jobs
            .iter()
            .zip(labels)
            .enumerate()
            .map(|(i, (job, label))| PointJson {
                file: &job.file,
                demo: job.demo_index,
                x: coords[i][0],
                y: coords[i][1],
                label: label.as_deref(),
            })
            .collect();
        return to_json(&points);
    }
    let mut out = csv_header(labels, &["x", "y"]);
    for (i, (job, label)) in jobs.iter().zip(labels).enumerate() {
        csv_row(&mut out, job, label.as_deref(), &coords[i]);
    }
    Ok(out)
}

/// `file,demo[,label],<columns…>`.
fn csv_header(labels: &[Option<String>], columns: &[&str]) -> String {
    let mut out = String::from("file,demo");
    if labels.iter().any(Option::is_some) {
        out.push_str(",label");
    }
    for c in columns {
        out.push(',');
        out.push_str(&csv_field(c));
    }
    out.push('\n');
    out
}

fn csv_row(out: &mut String, job: &Job, label: Option<&str>, values: &[Real]) {
    out.push_str(&csv_field(&job.file));
    // Writing to a String cannot fail.
    let _ = write!(out, ",{}", job.demo_index);
    if let Some(l) = label {
        out.push(',');
        out.push_str(&csv_field(l));
    }
    for v in values {
        // Shortest representation that reads back to the same f64.
        let _ = write!(out, ",{v}");
    }
    out.push('\n');
}

/// RFC 4180: quoted (quotes doubled) if it holds a comma, a quote or a line break.
fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_fields_are_quoted_only_when_needed() {
        assert_eq!(csv_field("a.csv"), "a.csv");
        assert_eq!(csv_field("a,b.csv"), "\"a,b.csv\"");
        assert_eq!(csv_field("say \"hi\""), "\"say \"\"hi\"\"\"");
        assert_eq!(label_of("/data/LASA/Sharpc.mat"), "Sharpc");
        assert_eq!(label_of("noext"), "noext");
    }
}
