//! The VAP document of an encoding, and the encoding a VAP document holds.
//!
//! [`document_of`] writes what the editor exports for a fresh fit: the points, the trajectory
//! they decode to at the demonstration's own sample times, the demonstration itself (so the
//! editor re-opens the document over its data), the `fit` block, and an `"editor"` block saying
//! the points are the plain fit (`"edited": false`) and whether δ was searched — the editor then
//! shows the same fit it would compute itself.
//!
//! [`encoding_of`] reads a document back into a [`vap_core::Encoding`]: basis, endpoints and
//! points exactly as written; the error measures are recomputed on the samples the document
//! carries (its `demonstration`, else its `trajectory`).

use nalgebra::DMatrix;
use serde_json::{Map, Value, json};
use vap_core::near::Fit;
use vap_core::{Basis, BasisKind, Demonstration, Encoding, Endpoints, ErrorMeasures, Real};

use vap_core::periodic::{PeriodicBasis, PeriodicEncoding};

use crate::document::{
    BasisBlock, CURRENT_VERSION, FORMAT, FitBlock, OrientationBlock, PERIODIC_KIND, PeriodicBlock,
    TimingBlock, Trajectory, VapDocument, validate,
};
use crate::error::{IoError, Result, display_name};

/// How an encoding's inner points were found: what a document's `fit` block and the editor's
/// settings record besides the points.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FitRecord {
    /// Free or near.
    pub fit: Fit,
    /// The fitted points' farthest distance from the path over the path's extent, where known.
    pub reach: Option<Real>,
    /// The near fit's limit on `reach`; `None` for the free fit.
    pub reach_limit: Option<Real>,
    /// Whether δ was searched (the editor searches it again when it refits).
    pub delta_auto: bool,
}

/// The VAP document of `encoding`, fitted to `demo`.
///
/// Fails with [`IoError::InvalidDocument`] (named after the demonstration) only if the result
/// would not pass [`validate`], e.g. dims and points that do not agree.
pub fn document_of(
    demo: &Demonstration,
    encoding: &Encoding,
    record: &FitRecord,
) -> Result<VapDocument> {
    let invalid = |problem: String| IoError::InvalidDocument {
        source_name: display_name(demo.name()),
        problem,
    };
    let basis = encoding.basis();
    let curve = encoding
        .decode(&demo.t_norm())
        .map_err(|e| invalid(e.to_string()))?;
    let mut extra = Map::new();
    extra.insert(
        "editor".into(),
        json!({ "delta_auto": record.delta_auto, "edited": false }),
    );
    let doc = VapDocument {
        format: FORMAT.into(),
        version: CURRENT_VERSION,
        name: demo.name().to_owned(),
        dims: demo.dims().to_vec(),
        basis: BasisBlock {
            kind: basis.kind().name().into(),
            order: basis.order(),
            delta: basis.kind().delta(),
            extra: Map::new(),
        },
        endpoints: encoding.endpoints().name().into(),
        points: columns(encoding.points()),
        duration_secs: demo.duration_secs(),
        trajectory: Trajectory {
            t: demo.times_secs().to_vec(),
            positions: columns(&curve),
            extra: Map::new(),
        },
        fit: Some(FitBlock::new(
            record.fit.name(),
            record.reach.unwrap_or(Real::NAN),
            record.reach_limit,
        )),
        clone: None,
        demonstration: Some(Trajectory::from_demonstration(demo)),
        orientation: OrientationBlock::of_demonstration(demo),
        timing: TimingBlock::of(encoding.timing()),
        periodic: None,
        extra,
    };
    validate(demo.name(), &doc)?;
    Ok(doc)
}

/// The encoding a document holds, with what it was fitted to.
#[derive(Debug, Clone, PartialEq)]
pub struct DocumentEncoding {
    /// Basis, endpoints and points as written; the error measured on `samples` (all zero when
    /// the document carries no samples).
    pub encoding: Encoding,
    /// The document's `demonstration`, else its `trajectory`; `None` when neither makes a
    /// demonstration (fewer than 2 samples).
    pub samples: Option<Demonstration>,
    /// When the movement starts: the first sample's time, 0 without samples.
    pub start_secs: Real,
    /// `duration_secs`.
    pub duration_secs: Real,
    /// The `fit` block (the free fit without one) and the editor's `delta_auto` (false
    /// without it: a δ written down stays that δ).
    pub record: FitRecord,
}

/// Reads the encoding of a document that passed [`validate`] (as [`crate::read_document`]'s
/// do); `source_name` names it in messages.
///
/// Refuses, with [`IoError::InvalidDocument`]: a basis kind other than `nbernstein`,
/// `bernstein` and `power`; an N-Bernstein basis without δ; an order the core does not
/// evaluate; endpoints other than `pinned` and `paper`.
pub fn encoding_of(source_name: &str, doc: &VapDocument) -> Result<DocumentEncoding> {
    validate(source_name, doc)?;
    let invalid = |problem: String| IoError::InvalidDocument {
        source_name: display_name(source_name),
        problem,
    };
    let kind = match (doc.basis.kind.as_str(), doc.basis.delta) {
        ("nbernstein", Some(delta)) => BasisKind::NBernstein { delta },
        ("nbernstein", None) => {
            return Err(invalid(
                "\"basis.delta\" is missing: the nbernstein basis needs one".to_owned(),
            ));
        }
        ("bernstein", _) => BasisKind::Bernstein,
        ("power", _) => BasisKind::Power,
        (other, _) => {
            return Err(invalid(format!(
                "\"basis.kind\" must be \"nbernstein\", \"bernstein\" or \"power\", got {other:?}"
            )));
        }
    };
    let basis =
        Basis::new(kind, doc.basis.order).map_err(|e| invalid(format!("\"basis\": {e}")))?;
    let endpoints = match doc.endpoints.as_str() {
        "pinned" => Endpoints::Pinned,
        "paper" => Endpoints::Paper,
        other => {
            return Err(invalid(format!(
                "\"endpoints\" must be \"pinned\" or \"paper\", got {other:?}"
            )));
        }
    };
    // `validate` checked n + 1 points of d finite coordinates each.
    let d = doc.dims.len();
    let flat: Vec<Real> = doc.points.iter().flatten().copied().collect();
    let points = DMatrix::from_vec(d, doc.points.len(), flat);
    let samples_block = doc.demonstration.as_ref().unwrap_or(&doc.trajectory);
    let samples = doc.demonstration_of(samples_block).ok();
    // `validate` checked the timing block.
    let timing = doc
        .timing
        .as_ref()
        .and_then(|b| b.timing().ok())
        .unwrap_or_default();
    let unmeasured = Encoding::from_points(
        basis.clone(),
        endpoints,
        points.clone(),
        ErrorMeasures::default(),
    )
    .map_err(|e| invalid(e.to_string()))?
    .with_timing(timing);
    let error = match &samples {
        Some(s) => unmeasured
            .error_against(&s.t_norm(), s.positions())
            .map_err(|e| invalid(format!("\"points\" against the samples: {e}")))?,
        None => ErrorMeasures::default(),
    };
    let encoding = Encoding::from_points(basis, endpoints, points, error)
        .map_err(|e| invalid(e.to_string()))?
        .with_timing(timing);
    let fit = match doc.fit.as_ref().map(|f| f.kind.as_str()) {
        Some("near") => Fit::Near,
        _ => Fit::Free,
    };
    let reach = doc.fit.as_ref().and_then(|f| f.reach).or_else(|| {
        samples
            .as_ref()
            .map(|s| vap_core::near::reach(encoding.points(), s.positions()))
    });
    let delta_auto = doc
        .extra
        .get("editor")
        .and_then(|e| e.get("delta_auto"))
        .and_then(Value::as_bool)
        .unwrap_or(false);
    Ok(DocumentEncoding {
        start_secs: samples_block.t.first().copied().unwrap_or(0.0),
        duration_secs: doc.duration_secs,
        record: FitRecord {
            fit,
            reach,
            reach_limit: doc.fit.as_ref().and_then(|f| f.reach_limit),
            delta_auto,
        },
        encoding,
        samples,
    })
}

/// The columns of a matrix as rows of numbers (points or positions, one per column).
fn columns(m: &DMatrix<Real>) -> Vec<Vec<Real>> {
    m.column_iter()
        .map(|c| c.iter().copied().collect())
        .collect()
}

/// The VAP document of a periodic encoding fitted to `demo` (docs/method.md §17): basis kind
/// `"periodic"`, its n points, the trajectory at the demonstration's own times, the samples, and
/// the `periodic` block (`estimated`: whether the period was estimated from the samples).
pub fn periodic_document_of(
    demo: &Demonstration,
    encoding: &PeriodicEncoding,
    estimated: bool,
) -> Result<VapDocument> {
    let invalid = |problem: String| IoError::InvalidDocument {
        source_name: display_name(demo.name()),
        problem,
    };
    let curve = encoding
        .decode(demo.times_secs())
        .map_err(|e| invalid(e.to_string()))?;
    let doc = VapDocument {
        format: FORMAT.into(),
        version: CURRENT_VERSION,
        name: demo.name().to_owned(),
        dims: demo.dims().to_vec(),
        basis: BasisBlock {
            kind: PERIODIC_KIND.into(),
            order: encoding.basis().order(),
            delta: Some(encoding.basis().delta()),
            extra: Map::new(),
        },
        endpoints: "closed".into(),
        points: columns(encoding.points()),
        duration_secs: demo.duration_secs(),
        trajectory: Trajectory {
            t: demo.times_secs().to_vec(),
            positions: columns(&curve),
            extra: Map::new(),
        },
        fit: None,
        clone: None,
        demonstration: Some(Trajectory::from_demonstration(demo)),
        orientation: OrientationBlock::of_demonstration(demo),
        timing: None,
        periodic: Some(PeriodicBlock {
            period_secs: encoding.period_secs(),
            start_secs: encoding.start_secs(),
            estimated,
            extra: Map::new(),
        }),
        extra: Map::new(),
    };
    validate(demo.name(), &doc)?;
    Ok(doc)
}

/// The periodic encoding a document holds (basis kind `"periodic"`), its error measured on the
/// samples it carries; `None` for a document of an open basis.
pub fn periodic_of(source_name: &str, doc: &VapDocument) -> Result<Option<PeriodicEncoding>> {
    validate(source_name, doc)?;
    let Some(block) = doc.periodic.as_ref() else {
        return Ok(None);
    };
    let invalid = |problem: String| IoError::InvalidDocument {
        source_name: display_name(source_name),
        problem,
    };
    let delta = doc
        .basis
        .delta
        .ok_or_else(|| invalid("a periodic basis needs \"basis.delta\"".to_owned()))?;
    let basis = PeriodicBasis::new(doc.basis.order, delta).map_err(|e| invalid(e.to_string()))?;
    let d = doc.dims.len();
    let flat: Vec<Real> = doc.points.iter().flatten().copied().collect();
    let points = DMatrix::from_vec(d, doc.points.len(), flat);
    PeriodicEncoding::from_points(basis, points, block.start_secs, block.period_secs)
        .map(Some)
        .map_err(|e| invalid(e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use vap_core::encode::encode;

    fn demo() -> Demonstration {
        let m = 60;
        let f = DMatrix::from_fn(2, m, |c, j| {
            let t = j as Real / (m - 1) as Real;
            if c == 0 { t.sin() * 3.0 } else { t * t - 0.5 }
        });
        Demonstration::uniform("wave", vec!["x".into(), "y".into()], 20.0, f).unwrap()
    }

    #[test]
    fn a_document_reads_back_to_the_same_encoding() {
        let demo = demo();
        let enc = encode(
            &demo,
            &Basis::nbernstein(8, 37.5).unwrap(),
            Endpoints::Pinned,
        )
        .unwrap();
        let record = FitRecord {
            fit: Fit::Free,
            reach: Some(0.25),
            reach_limit: None,
            delta_auto: true,
        };
        let doc = document_of(&demo, &enc, &record).unwrap();
        let text = crate::to_json(&doc).unwrap();
        let back = crate::read_document("wave.json", text.as_bytes()).unwrap();
        let read = encoding_of("wave.json", &back).unwrap();
        assert_eq!(read.encoding.points(), enc.points());
        assert_eq!(read.encoding.basis(), enc.basis());
        assert_eq!(read.record, record);
        assert_eq!(read.samples.as_ref(), Some(&demo));
        assert_eq!(read.duration_secs, demo.duration_secs());
        let (a, b) = (read.encoding.error(), enc.error());
        assert!((a.l2 - b.l2).abs() <= 1e-12 * b.l2, "{a:?} vs {b:?}");
    }

    #[test]
    fn unknown_bases_and_endpoints_are_named() {
        let demo = demo();
        let enc = encode(&demo, &Basis::bernstein(4).unwrap(), Endpoints::Pinned).unwrap();
        let record = FitRecord {
            fit: Fit::Free,
            reach: None,
            reach_limit: None,
            delta_auto: false,
        };
        let mut doc = document_of(&demo, &enc, &record).unwrap();
        doc.basis.kind = "spline".into();
        let e = encoding_of("d.json", &doc).unwrap_err().to_string();
        assert!(
            e.starts_with("d.json: invalid VAP document") && e.contains("\"spline\""),
            "{e}"
        );
        doc.basis.kind = "nbernstein".into();
        let e = encoding_of("d.json", &doc).unwrap_err().to_string();
        assert!(e.contains("\"basis.delta\" is missing"), "{e}");
        doc.basis.kind = "bernstein".into();
        doc.endpoints = "loose".into();
        let e = encoding_of("d.json", &doc).unwrap_err().to_string();
        assert!(
            e.contains("\"endpoints\"") && e.contains("\"loose\""),
            "{e}"
        );
    }
}
