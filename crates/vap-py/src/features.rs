//! `vap.features` and `Features.embed`: the skill features of a set of demonstrations and a 2-D
//! embedding of them, as `vap features` computes them (the same encoding, options, checks and
//! messages).

use nalgebra::DMatrix;
use vap_core::embed::{PcaOptions, Scaling, TsneOptions, pca_2d, tsne_2d};
use vap_core::features::{
    CurvatureSource, CurvatureSpacing, FeatureGroup, FeatureGroups, FeatureOptions, feature_matrix,
    features_of_encoding,
};
use vap_core::{Demonstration, FeatureVector, Real};

use crate::error::{ApiError, Result};
use crate::fit::{encode_all, encode_shared};
use crate::options::Settings;

/// The most rows the exact t-SNE takes (two N × N matrices, O(N²) per step), as on the command
/// line.
pub const MAX_TSNE_ROWS: usize = 5000;

/// The largest feature length or count (`deviation_len`, `curvature_grid`, `fft_bins`).
pub const MAX_FEATURE_LEN: usize = 10_000;

/// A name of `curvature_from=`, `curvature_along=` or a feature group, compared without case
/// and with `_` and `-` alike.
fn key(s: &str) -> String {
    s.trim().to_ascii_lowercase().replace('_', "-")
}

/// The feature options, checked as `vap features` checks them.
#[allow(clippy::too_many_arguments)]
pub fn feature_options(
    settings: &Settings,
    deviation_len: usize,
    curvature_grid: usize,
    fft_bins: usize,
    curvature_from: &str,
    curvature_along: &str,
    curvature_planes: bool,
    groups: Option<&[String]>,
) -> Result<FeatureOptions> {
    for (what, n) in [
        ("deviation_len", deviation_len),
        ("curvature_grid", curvature_grid),
        ("fft_bins", fft_bins),
    ] {
        if !(1..=MAX_FEATURE_LEN).contains(&n) {
            return Err(ApiError::Argument(format!(
                "{what} must be a whole number from 1 to {MAX_FEATURE_LEN}, got {n}"
            )));
        }
    }
    let curvature_from = match key(curvature_from).as_str() {
        "encoding" => CurvatureSource::Encoding,
        "samples" => CurvatureSource::Samples,
        _ => {
            return Err(ApiError::other(
                "curvature_from",
                format!("must be \"encoding\" or \"samples\", got {curvature_from:?}"),
            ));
        }
    };
    let curvature_along = match key(curvature_along).as_str() {
        "arc-length" => CurvatureSpacing::ArcLength,
        "time" => CurvatureSpacing::Time,
        _ => {
            return Err(ApiError::other(
                "curvature_along",
                format!("must be \"arc_length\" or \"time\", got {curvature_along:?}"),
            ));
        }
    };
    let groups = match groups {
        None => FeatureGroups::default(),
        Some(names) => {
            let chosen = names
                .iter()
                .map(|g| {
                    FeatureGroup::ALL
                        .into_iter()
                        .find(|f| f.name() == key(g))
                        .ok_or_else(|| {
                            ApiError::other(
                                "feature_groups",
                                format!(
                                    "each must be \"deviation\", \"kappa_range\" or \
                                     \"kappa_spectrum\", got {g:?}"
                                ),
                            )
                        })
                })
                .collect::<Result<Vec<_>>>()?;
            FeatureGroups::only(&chosen)
        }
    };
    let opts = FeatureOptions {
        order: settings.order,
        endpoints: settings.endpoints,
        deviation_len,
        curvature_len: curvature_grid,
        fft_bins,
        curvature_from,
        curvature_along,
        curvature_planes,
        groups,
    };
    opts.check().map_err(|e| {
        ApiError::Argument(format!("{e} (deviation_len, curvature_grid, fft_bins)"))
    })?;
    Ok(opts)
}

/// The features of every demonstration (each named by its `what`), in order. Every one must
/// have the first one's dims; one error per demonstration otherwise, as `vap features` reports.
pub fn features(
    demos: &[(String, Demonstration)],
    settings: &Settings,
    opts: &FeatureOptions,
) -> std::result::Result<Vec<FeatureVector>, Vec<ApiError>> {
    let Some((first_what, first)) = demos.first() else {
        return Err(vec![ApiError::other("demos", "holds no demonstrations")]);
    };
    let mismatched: Vec<ApiError> = demos
        .iter()
        .enumerate()
        .skip(1)
        .filter(|(_, (_, d))| d.dims() != first.dims())
        .map(|(k, (what, d))| {
            ApiError::other(
                what,
                format!(
                    "demos[{k}] has dims ({}) but demos[0] ({first_what}) has ({}): every \
                     demonstration of a feature set needs the same dims",
                    d.dims().join(", "),
                    first.dims().join(", ")
                ),
            )
        })
        .collect();
    if !mismatched.is_empty() {
        return Err(mismatched);
    }
    // The encodings as `vap encode` makes them for a batch (the δ grid shared).
    let encodings = encode_all(demos, settings);
    let mut rows = Vec::with_capacity(demos.len());
    let mut errors = Vec::new();
    for ((what, demo), enc) in demos.iter().zip(encodings) {
        let row = enc.and_then(|f| {
            features_of_encoding(demo, &f.encoding, opts).map_err(|e| ApiError::core(what, e))
        });
        match row {
            Ok(r) => rows.push(r),
            Err(e) => errors.push(e),
        }
    }
    if errors.is_empty() {
        Ok(rows)
    } else {
        Err(errors)
    }
}

/// One demonstration's features (no shared grid).
pub fn features_one(
    what: &str,
    demo: &Demonstration,
    settings: &Settings,
    opts: &FeatureOptions,
) -> Result<FeatureVector> {
    let f = encode_shared(what, demo, settings, None)?;
    features_of_encoding(demo, &f.encoding, opts).map_err(|e| ApiError::core(what, e))
}

/// How to embed: `"pca"` or `"tsne"`, and the t-SNE settings.
#[derive(Debug, Clone, PartialEq)]
pub struct EmbedSettings {
    pub tsne: bool,
    /// `"none"`, `"columns"` or `"groups"`.
    pub scale: String,
    pub perplexity: Real,
    pub seed: u64,
    pub iterations: usize,
}

/// The rows' 2-D coordinates (N × 2), as `vap features --embed` computes them.
pub fn embed(rows: &[FeatureVector], s: &EmbedSettings) -> Result<DMatrix<Real>> {
    let what = if s.tsne { "tsne" } else { "pca" };
    let fail = |e: vap_core::CoreError| ApiError::other(what, e.to_string());
    let data = feature_matrix(rows).map_err(fail)?;
    let scaling = match key(&s.scale).as_str() {
        "none" => Scaling::None,
        "columns" => Scaling::Columns,
        "groups" => Scaling::Groups(
            rows.first()
                .map_or(&[][..], |r| r.groups())
                .iter()
                .map(|&g| g as usize)
                .collect(),
        ),
        _ => {
            return Err(ApiError::other(
                "scale",
                format!(
                    "must be \"none\", \"columns\" or \"groups\", got {:?}",
                    s.scale
                ),
            ));
        }
    };
    if !s.tsne {
        return Ok(pca_2d(&data, &PcaOptions { scaling }).map_err(fail)?.coords);
    }
    if data.nrows() > MAX_TSNE_ROWS {
        return Err(ApiError::other(
            what,
            format!(
                "{} rows, over the limit of {MAX_TSNE_ROWS} for the exact t-SNE: use method=\"pca\"",
                data.nrows()
            ),
        ));
    }
    if !(s.perplexity.is_finite() && s.perplexity > 0.0) {
        return Err(ApiError::Argument(format!(
            "perplexity must be a positive number: {}",
            s.perplexity
        )));
    }
    if !(1..=100_000).contains(&s.iterations) {
        return Err(ApiError::Argument(format!(
            "iterations must be a whole number from 1 to 100000: {}",
            s.iterations
        )));
    }
    let opts = TsneOptions {
        perplexity: s.perplexity,
        iterations: s.iterations,
        seed: s.seed,
        scaling,
        ..TsneOptions::default()
    };
    Ok(tsne_2d(&data, &opts).map_err(fail)?.coords)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::options::DeltaChoice;

    fn demo(k: usize, dims: &[&str]) -> (String, Demonstration) {
        let m = 150;
        let f = DMatrix::from_fn(dims.len(), m, |c, j| {
            let t = j as Real / (m - 1) as Real;
            ((c + 1) as Real * t * (3.0 + k as Real)).sin() + t
        });
        let names = dims.iter().map(|s| (*s).to_owned()).collect();
        let d = Demonstration::uniform(format!("d{k}"), names, 50.0, f).unwrap();
        (format!("demo {k}"), d)
    }

    #[test]
    fn features_match_one_by_one_and_refuse_mixed_dims() {
        let s = Settings::new("nbernstein", 10, DeltaChoice::Auto, "pinned", "free", 0.1).unwrap();
        let opts = feature_options(&s, 16, 32, 4, "encoding", "arc_length", false, None).unwrap();
        let demos: Vec<_> = (0..3).map(|k| demo(k, &["x", "y"])).collect();
        let rows = features(&demos, &s, &opts).unwrap();
        for ((what, d), row) in demos.iter().zip(&rows) {
            let alone = features_one(what, d, &s, &opts).unwrap();
            assert_eq!(alone.names(), row.names());
            for (a, b) in alone.values().iter().zip(row.values()) {
                assert!(
                    (a - b).abs() <= 1e-6 * (1.0 + a.abs()),
                    "{what}: {a} vs {b}"
                );
            }
        }
        let coords = embed(
            &rows,
            &EmbedSettings {
                tsne: false,
                scale: "groups".into(),
                perplexity: 30.0,
                seed: 1,
                iterations: 1000,
            },
        )
        .unwrap();
        assert_eq!(coords.shape(), (3, 2));
        let mixed = vec![demo(0, &["x", "y"]), demo(1, &["x", "z"])];
        let errs = features(&mixed, &s, &opts).unwrap_err();
        assert_eq!(errs.len(), 1);
        assert!(
            errs[0]
                .one_line()
                .starts_with("demo 1: demos[1] has dims (x, z)"),
            "{}",
            errs[0]
        );
        let bad = feature_options(&s, 16, 32, 40, "encoding", "time", false, None);
        assert!(bad.unwrap_err().one_line().contains("Fourier bins"));
        let g = ["kappa_spectrum".to_owned(), "size".to_owned()];
        assert!(feature_options(&s, 16, 32, 4, "encoding", "time", false, Some(&g)).is_err());
    }
}
