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
use std::sync::Arc;

use serde::Serialize;
use vap_core::delta::SharedGrid;
use vap_core::embed::{PcaOptions, Scaling, TsneOptions, pca_2d, tsne_2d};
use vap_core::features::{
    FeatureGroup, FeatureGroups, FeatureOptions, feature_matrix, features_of_encoding,
};
use vap_core::{FeatureVector, Real};

use crate::batch::{Batch, Entry, ErrorJson, Printer, Style, Work};
use crate::cli::{EmbedName, FeaturesArgs, ScaleName};
use crate::encode::{Settings, fit_demo, shared_grid};
use crate::error::{CliError, Result};
use crate::input::{Job, Pick};
use crate::output::{json_text, to_json};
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

/// One demonstration's features, with where it came from.
#[derive(Debug)]
struct FeatureRow {
    file: String,
    demo: usize,
    label: Option<String>,
    features: FeatureVector,
}

/// `--json` without `--embed`.
#[derive(Debug, Serialize)]
struct FeaturesJson<'a> {
    names: &'a [String],
    rows: Vec<OrError<RowJson<'a>>>,
}

/// A row of `--json` without `--embed`.
#[derive(Debug, Serialize)]
struct RowJson<'a> {
    file: &'a str,
    demo: usize,
    #[serde(skip_serializing_if = "Option::is_none")]
    label: Option<&'a str>,
    values: &'a [Real],
}

/// A line of `--jsonl` without `--embed`: a row and its column names.
#[derive(Debug, Serialize)]
struct LineJson<'a> {
    file: &'a str,
    demo: usize,
    #[serde(skip_serializing_if = "Option::is_none")]
    label: Option<&'a str>,
    names: &'a [String],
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

/// `vap features` on the demonstrations of a batch.
struct FeaturesWork {
    settings: Settings,
    opts: FeatureOptions,
    shared: Option<SharedGrid>,
    label_from_name: bool,
    /// The first demonstration of the first input that reads well: every other must have its
    /// dims (its file, its index, its dims).
    first: Option<(String, usize, Vec<String>)>,
}

impl Work for FeaturesWork {
    type Unit = FeatureVector;
    type Out = Vec<FeatureRow>;

    /// Every demonstration must have the first one's dims.
    fn check(&self, job: &Job) -> Result<()> {
        let Some((file, index, want)) = &self.first else {
            return Ok(());
        };
        if job.demo.dims() == want.as_slice() {
            return Ok(());
        }
        Err(CliError::other(
            &job.file,
            format!(
                "demo {} has dims ({}) but demo {index} of {file} has ({}): every demonstration \
                 of a feature set needs the same dims",
                job.demo_index,
                job.demo.dims().join(", "),
                want.join(", "),
            ),
        ))
    }

    fn unit(&self, job: &Job, _unit: usize) -> Result<FeatureVector> {
        let enc = fit_demo(&job.file, &job.demo, self.settings, self.shared.as_ref())?;
        features_of_encoding(&job.demo, &enc, &self.opts).map_err(|e| CliError::core(&job.file, e))
    }

    fn finish(&self, jobs: &[Arc<Job>], units: Vec<FeatureVector>) -> Result<Vec<FeatureRow>> {
        Ok(jobs
            .iter()
            .zip(units)
            .map(|(job, features)| FeatureRow {
                file: job.file.clone(),
                demo: job.demo_index,
                label: self.label_from_name.then(|| label_of(&job.file)),
                features,
            })
            .collect())
    }
}

/// `vap features`: the text (JSON or CSV) to print; with `--jsonl` and no `--embed`, printed as
/// it comes.
pub fn run(args: &FeaturesArgs) -> std::result::Result<String, Vec<CliError>> {
    let settings = Settings::from(&args.basis);
    let opts = options(args);
    let pick = Pick::new(args.demo, args.all_demos);
    let batch = Batch::new(&args.files, &args.batch, args.read.hints(), pick)?;
    // The rows are written as they come only where nothing needs the whole set.
    let streamed = batch.jsonl() && args.embed.is_none();
    let style = if streamed {
        Style::Jsonl
    } else if args.json || batch.jsonl() {
        Style::Json { array: true }
    } else {
        Style::Human { separator: "" }
    };
    let inputs = batch.len();
    let progress = Progress::new("features", inputs, args.progress);
    let mut printer = Printer::new(style, &batch);
    batch.run(
        |first| FeaturesWork {
            settings,
            opts,
            shared: shared_grid(first, inputs, settings),
            label_from_name: args.label_from_name,
            first: first
                .first()
                .map(|j| (j.file.clone(), j.demo_index, j.demo.dims().to_vec())),
        },
        &progress,
        1,
        |name, result| printer.take(name, result, |rows| rows.iter().map(line).collect()),
    );
    progress.finish();
    if streamed {
        return printer.finish(String::new());
    }
    let (items, vectors) = split(printer.take_entries());
    let label = args.label_from_name;
    let text = match args.embed {
        None => print_features(&items, &vectors, label, args.json),
        Some(method) => {
            let coords = embed(args, method, &vectors)?;
            let form = if args.batch.jsonl {
                Form::Lines
            } else if args.json {
                Form::Json
            } else {
                Form::Csv
            };
            print_embedding(&items, &coords, label, form)
        }
    };
    printer.finish(text.map_err(|e| vec![e])?)
}

/// A row of the output, its features aside, or a bad input in its place (`--keep-going`).
#[derive(Debug)]
enum Item {
    Row {
        file: String,
        demo: usize,
        label: Option<String>,
    },
    Bad {
        file: String,
        error: CliError,
    },
}

/// The items in input order and the features of their rows, in the same order.
fn split(entries: Vec<Entry<Vec<FeatureRow>>>) -> (Vec<Item>, Vec<FeatureVector>) {
    let mut items = Vec::new();
    let mut vectors = Vec::new();
    for entry in entries {
        match entry {
            Entry::Good(rows) => {
                for r in rows {
                    items.push(Item::Row {
                        file: r.file,
                        demo: r.demo,
                        label: r.label,
                    });
                    vectors.push(r.features);
                }
            }
            Entry::Bad { file, error } => items.push(Item::Bad { file, error }),
        }
    }
    (items, vectors)
}

/// How the embedding is printed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Form {
    Csv,
    Json,
    Lines,
}

/// A row or a bad input, in JSON.
#[derive(Debug, Serialize)]
#[serde(untagged)]
enum OrError<T> {
    Good(T),
    Bad(ErrorJson),
}

/// The `--jsonl` line of one row.
fn line(row: &FeatureRow) -> Result<String> {
    json_text(&LineJson {
        file: &row.file,
        demo: row.demo,
        label: row.label.as_deref(),
        names: row.features.names(),
        values: row.features.values(),
    })
}

/// The rows' 2-D coordinates (N × 2); none for no rows.
fn embed(
    args: &FeaturesArgs,
    method: EmbedName,
    rows: &[FeatureVector],
) -> std::result::Result<Vec<[Real; 2]>, Vec<CliError>> {
    if rows.is_empty() {
        return Ok(Vec::new());
    }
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

/// The file name without its extension.
fn label_of(file: &str) -> String {
    Path::new(file)
        .file_stem()
        .map_or_else(|| file.to_string(), |s| s.to_string_lossy().into_owned())
}

/// The features as CSV or `--json` ({"names", "rows"}); a bad input (`--keep-going`) is
/// `{"file", "error"}` in "rows" (CSV has it on stderr only).
fn print_features(
    items: &[Item],
    vectors: &[FeatureVector],
    label: bool,
    json: bool,
) -> Result<String> {
    let names: &[String] = vectors.first().map_or(&[], |r| r.names());
    let mut rows = vectors.iter();
    if json {
        let rows: Vec<OrError<RowJson>> = items
            .iter()
            .map(|item| match item {
                Item::Row { file, demo, label } => OrError::Good(RowJson {
                    file,
                    demo: *demo,
                    label: label.as_deref(),
                    values: rows.next().map_or(&[], |fv| fv.values()),
                }),
                Item::Bad { file, error } => OrError::Bad(ErrorJson::new(file, error)),
            })
            .collect();
        return to_json(&FeaturesJson { names, rows });
    }
    let header: Vec<&str> = names.iter().map(String::as_str).collect();
    let mut out = csv_header(label, &header);
    for item in items {
        if let Item::Row { file, demo, label } = item {
            let values = rows.next().map_or(&[][..], |fv| fv.values());
            csv_row(&mut out, file, *demo, label.as_deref(), values);
        }
    }
    Ok(out)
}

/// The embedding as CSV, a JSON array of points or JSON Lines; a bad input (`--keep-going`) is
/// `{"file", "error"}` in its place (CSV has it on stderr only).
fn print_embedding(
    items: &[Item],
    coords: &[[Real; 2]],
    label: bool,
    form: Form,
) -> Result<String> {
    let mut points = coords.iter();
    if form == Form::Csv {
        let mut out = csv_header(label, &["x", "y"]);
        for item in items {
            if let Item::Row { file, demo, label } = item {
                let xy = points.next().map_or(&[][..], |p| &p[..]);
                csv_row(&mut out, file, *demo, label.as_deref(), xy);
            }
        }
        return Ok(out);
    }
    let values: Vec<OrError<PointJson>> = items
        .iter()
        .map(|item| match item {
            Item::Row { file, demo, label } => {
                let [x, y] = points.next().copied().unwrap_or([Real::NAN; 2]);
                OrError::Good(PointJson {
                    file,
                    demo: *demo,
                    x,
                    y,
                    label: label.as_deref(),
                })
            }
            Item::Bad { file, error } => OrError::Bad(ErrorJson::new(file, error)),
        })
        .collect();
    if form == Form::Json {
        return to_json(&values);
    }
    let mut out = String::new();
    for v in &values {
        out.push_str(&json_text(v)?);
        out.push('\n');
    }
    Ok(out)
}

/// `file,demo[,label],<columns…>`.
fn csv_header(label: bool, columns: &[&str]) -> String {
    let mut out = String::from("file,demo");
    if label {
        out.push_str(",label");
    }
    for c in columns {
        out.push(',');
        out.push_str(&csv_field(c));
    }
    out.push('\n');
    out
}

fn csv_row(out: &mut String, file: &str, demo: usize, label: Option<&str>, values: &[Real]) {
    out.push_str(&csv_field(file));
    // Writing to a String cannot fail.
    let _ = write!(out, ",{demo}");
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
