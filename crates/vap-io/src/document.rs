//! The VAP document (docs/method.md §12): JSON that VAP Studio writes and reads back.
//!
//! ```json
//! { "format": "vap-document", "version": 1, "name": "Sharpc demo 1", "dims": ["x", "y"],
//!   "basis": { "kind": "nbernstein", "order": 20, "delta": 82.6 }, "endpoints": "pinned",
//!   "points": [[x, y], ...],
//!   "duration_secs": 3.56,
//!   "trajectory": { "t": [...], "positions": [[x, y], ...] },
//!   "fit": { "kind": "near", "reach": 0.083, "reach_limit": 0.1 },
//!   "clone": { "method": "shape", "original_sink": [x, y], "loss": 0.0 },
//!   "demonstration": { "t": [...], "positions": [[x, y], ...] },
//!   "orientation": { "dims": ["qw", "qx", "qy", "qz"], "chart": "quaternion",
//!                    "reference": [[1, 0, 0], [0, 1, 0], [0, 0, 1]] },
//!   "timing": { "kind": "warped", "skew": 0.8, "ends": -0.2 },
//!   "periodic": { "period_secs": 2.0, "start_secs": 0.0, "estimated": false } }
//! ```
//!
//! These structs are the file format, deliberately independent of vap-core's types so the
//! format changes only on purpose. The names above are fixed; fields this version does not
//! know are kept in `extra` (at the top level and in every block) and written back, so a
//! document round-trips through an older VAP Studio. `fit` says how the inner points were
//! chosen; a document without it reads as the free fit. `clone` is present for clones only;
//! `demonstration` optionally carries the source samples so the editor can re-open a document
//! with its data. `orientation` marks dims as an orientation relative to a reference rotation
//! (docs/method.md §15) — four quaternion dims, or three rotation vectors (`"chart":
//! "vector"`, what a block without `chart` means) — so a decoder turns them back into
//! rotations; `timing` is the attention timing (§16), uniform without it; `periodic` is the
//! cycle of a periodic encoding (basis kind `"periodic"`, n points forming a closed polygon,
//! §17).
//!
//! f64 values round-trip bit for bit (serde_json's `float_roundtrip`); NaN and infinities cannot
//! be written (JSON has none): [`to_json`] refuses them.
//!
//! **Versions.** [`CURRENT_VERSION`] is 1. Older versions keep loading (there are none yet);
//! newer ones are refused with [`IoError::FutureVersion`], asking the user to update.

use serde::{Deserialize, Serialize};
use serde_json::{Map, Value};
use vap_core::rotation::{Chart, Orientation};
use vap_core::timing::Timing;

use crate::error::{IoError, Result, display_name, too_large};
use crate::limits::{MAX_DOCUMENT_BYTES, MAX_JSON_DEPTH};
use crate::text::decode_text;

/// The value of the `"format"` field.
pub const FORMAT: &str = "vap-document";

/// The document version this build writes, and the newest it reads.
pub const CURRENT_VERSION: u32 = 1;

/// A VAP document, as stored.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct VapDocument {
    /// Always [`FORMAT`].
    pub format: String,
    /// The document version, [`CURRENT_VERSION`] when written by this build.
    pub version: u32,
    /// Display name, e.g. `"Sharpc demo 1"`.
    pub name: String,
    /// Names of the d dimensions.
    pub dims: Vec<String>,
    /// The basis of the encoding.
    pub basis: BasisBlock,
    /// How the end points are treated (e.g. `"pinned"`, `"paper"`).
    pub endpoints: String,
    /// The n + 1 points P, source first, sink last, each of d coordinates.
    pub points: Vec<Vec<f64>>,
    /// Duration of the trajectory in seconds.
    pub duration_secs: f64,
    /// The decoded trajectory, t in seconds.
    pub trajectory: Trajectory,
    /// How the encoding the points came from was fitted; `None` (absent) is the free fit.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fit: Option<FitBlock>,
    /// For clones: how the clone was made.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub clone: Option<CloneBlock>,
    /// The demonstration the encoding came from, so the document re-opens with its data.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub demonstration: Option<Samples>,
    /// Which three dims are an orientation track (rotation vectors, docs/method.md §15); absent
    /// when none is.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub orientation: Option<OrientationBlock>,
    /// When the VAPs are attended (docs/method.md §16); absent is the uniform timing.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub timing: Option<TimingBlock>,
    /// The cycle of a periodic encoding (basis kind `"periodic"`, docs/method.md §17).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub periodic: Option<PeriodicBlock>,
    /// Fields this version does not know, kept so that writing the document back keeps them.
    #[serde(flatten)]
    pub extra: Map<String, Value>,
}

/// `"basis"`: which basis, its order n and its δ.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BasisBlock {
    /// `"nbernstein"`, `"bernstein"`, `"power"`, …
    pub kind: String,
    /// The order n (n + 1 points).
    pub order: usize,
    /// δ of the N-Bernstein basis; `null` for bases without one.
    pub delta: Option<f64>,
    /// Unknown fields, kept.
    #[serde(flatten)]
    pub extra: Map<String, Value>,
}

/// `"trajectory"` (and `"demonstration"`): samples at times t in seconds.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Trajectory {
    /// Strictly increasing times in seconds.
    pub t: Vec<f64>,
    /// One position (d coordinates) per time.
    pub positions: Vec<Vec<f64>>,
    /// Unknown fields, kept.
    #[serde(flatten)]
    pub extra: Map<String, Value>,
}

/// The samples of a source demonstration: the same shape as a [`Trajectory`].
pub type Samples = Trajectory;

/// `"fit"`: how the inner points were chosen.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FitBlock {
    /// `"free"` (plain least squares) or `"near"` (every inner point within reach of the path).
    pub kind: String,
    /// The fitted inner points' farthest distance from the demonstration's path over its extent
    /// (before any edit or clone moved them).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reach: Option<f64>,
    /// The near fit's limit r on `reach`; absent for the free fit.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reach_limit: Option<f64>,
    /// Unknown fields, kept.
    #[serde(flatten)]
    pub extra: Map<String, Value>,
}

impl FitBlock {
    /// The block for a fit of `kind` ("free" or "near") whose points have `reach`.
    pub fn new(kind: &str, reach: f64, reach_limit: Option<f64>) -> Self {
        Self {
            kind: kind.to_owned(),
            reach: reach.is_finite().then_some(reach),
            reach_limit,
            extra: Map::new(),
        }
    }
}

/// `"orientation"`: consecutive dims that are an orientation's chart coordinates c relative to
/// `reference`, each position's orientation being reference · R(c): four dims for the chart
/// `"quaternion"` (R(q/|q|)), three for `"vector"` (R = exp(ω); the chart of a block without
/// `chart`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OrientationBlock {
    /// The dims' names, consecutive in `dims`.
    pub dims: Vec<String>,
    /// The chart's name ([`vap_core::rotation::Chart::name`]); absent: `"vector"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub chart: Option<String>,
    /// The reference rotation, 3 rows of 3.
    pub reference: Vec<Vec<f64>>,
    /// Unknown fields, kept.
    #[serde(flatten)]
    pub extra: Map<String, Value>,
}

impl OrientationBlock {
    /// The block of a demonstration's orientation, `None` without one.
    pub fn of_demonstration(demo: &vap_core::Demonstration) -> Option<Self> {
        Self::of(demo.orientation()?, demo.dims())
    }

    /// The block of orientation `o` among `dims`; `None` where its dims are not all there.
    pub fn of(o: &Orientation, dims: &[String]) -> Option<Self> {
        Some(Self {
            dims: dims.get(o.dims())?.to_vec(),
            chart: Some(o.chart.name().to_owned()),
            reference: o
                .reference
                .row_iter()
                .map(|r| r.iter().copied().collect())
                .collect(),
            extra: Map::new(),
        })
    }

    /// The orientation this block names among `dims`, checked: a known chart, as many names
    /// as the chart has dims, consecutive in `dims`, and its reference a rotation to rounding.
    pub fn orientation(&self, dims: &[String]) -> std::result::Result<Orientation, String> {
        let chart = match self.chart.as_deref() {
            None => Chart::Vector,
            Some(name) => Chart::from_name(name).ok_or_else(|| {
                format!("\"orientation.chart\" must be \"quaternion\" or \"vector\", got {name:?}")
            })?,
        };
        let count = chart.dim_count();
        let [first, ..] = self.dims.as_slice() else {
            return Err(format!(
                "\"orientation.dims\" must name {count} dims (chart {:?}), got none",
                chart.name()
            ));
        };
        if self.dims.len() != count {
            return Err(format!(
                "\"orientation.dims\" must name {count} dims (chart {:?}), got {}",
                chart.name(),
                self.dims.len()
            ));
        }
        let first_dim = dims
            .iter()
            .position(|d| d == first)
            .filter(|&at| dims.get(at..at + count) == Some(self.dims.as_slice()))
            .ok_or_else(|| {
                format!(
                    "\"orientation.dims\" {:?} must be consecutive names of \"dims\"",
                    self.dims
                )
            })?;
        check_rows("orientation.reference", &self.reference, 3)?;
        if self.reference.len() != 3 {
            return Err(format!(
                "\"orientation.reference\" must hold 3 rows, got {}",
                self.reference.len()
            ));
        }
        let flat: Vec<f64> = self.reference.iter().flatten().copied().collect();
        let o = Orientation {
            first_dim,
            reference: nalgebra::Matrix3::from_row_slice(&flat),
            chart,
        };
        o.check(dims.len())
            .map_err(|e| format!("\"orientation.reference\" is not a rotation: {e}"))?;
        Ok(o)
    }
}

impl VapDocument {
    /// The orientation among the document's dims, if it names one (a document that passed
    /// [`validate`] names a valid one or none).
    pub fn orientation(&self) -> Option<Orientation> {
        self.orientation
            .as_ref()
            .and_then(|b| b.orientation(&self.dims).ok())
    }

    /// `samples` (the document's `demonstration` or `trajectory`) as a checked demonstration,
    /// named and with dims and orientation as the document's.
    pub fn demonstration_of(&self, samples: &Samples) -> vap_core::Result<vap_core::Demonstration> {
        let demo = samples.to_demonstration(self.name.clone(), self.dims.clone())?;
        match self.orientation() {
            Some(o) => demo.with_orientation(o),
            None => Ok(demo),
        }
    }

    /// The samples the document was made from (its `demonstration`, else its decoded
    /// `trajectory`) as a demonstration.
    pub fn samples(&self) -> vap_core::Result<vap_core::Demonstration> {
        self.demonstration_of(self.demonstration.as_ref().unwrap_or(&self.trajectory))
    }
}

/// `"timing"`: `"uniform"` (VAP i attended at i/n) or `"warped"` with the warp's `skew` and
/// `ends` (the basis evaluated at u(t), docs/method.md §16).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TimingBlock {
    /// `"uniform"` or `"warped"`.
    pub kind: String,
    /// The warp's skew s (warped only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub skew: Option<f64>,
    /// The warp's ends k, |k| < 1 (warped only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ends: Option<f64>,
    /// Unknown fields, kept.
    #[serde(flatten)]
    pub extra: Map<String, Value>,
}

impl TimingBlock {
    /// The block of a timing: `None` for the uniform one (a document without the block).
    pub fn of(timing: Timing) -> Option<Self> {
        match timing {
            Timing::Uniform => None,
            Timing::Warped { skew, ends } => Some(Self {
                kind: "warped".to_owned(),
                skew: Some(skew),
                ends: Some(ends),
                extra: Map::new(),
            }),
        }
    }

    /// The timing this block names, checked.
    pub fn timing(&self) -> std::result::Result<Timing, String> {
        match (self.kind.as_str(), self.skew, self.ends) {
            ("uniform", None, None) => Ok(Timing::Uniform),
            ("uniform", ..) => {
                Err("\"timing\" of kind \"uniform\" takes no \"skew\" or \"ends\"".to_owned())
            }
            ("warped", Some(skew), Some(ends)) => Timing::warped(skew, ends).map_err(|_| {
                format!(
                    "\"timing\" must have a finite \"skew\" (|s| ≤ 50) and \"ends\" of \
                     magnitude below 1, got {skew} and {ends}"
                )
            }),
            ("warped", ..) => {
                Err("\"timing\" of kind \"warped\" needs \"skew\" and \"ends\"".to_owned())
            }
            (other, ..) => Err(format!(
                "\"timing.kind\" must be \"uniform\" or \"warped\", got {other:?}"
            )),
        }
    }
}

/// `"periodic"`: the cycle of a periodic encoding, whose n points form a closed polygon
/// (`basis.kind` `"periodic"`, `points` n of them, none of them a source or sink).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PeriodicBlock {
    /// The period T in seconds.
    pub period_secs: f64,
    /// The time of phase 0, in seconds on the movement's clock.
    pub start_secs: f64,
    /// Whether the period was estimated from the samples (else given or the whole file).
    #[serde(default)]
    pub estimated: bool,
    /// Unknown fields, kept.
    #[serde(flatten)]
    pub extra: Map<String, Value>,
}

/// The basis kind of a periodic encoding.
pub const PERIODIC_KIND: &str = "periodic";

/// The fit kinds a document may name.
pub const FIT_KINDS: [&str; 2] = ["free", "near"];

/// `"clone"`: how a clone was made from an original encoding.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CloneBlock {
    /// `"cosine"` or `"ramp"`.
    pub method: String,
    /// The sink of the original before it was moved.
    pub original_sink: Vec<f64>,
    /// The cloning loss.
    pub loss: f64,
    /// Unknown fields, kept.
    #[serde(flatten)]
    pub extra: Map<String, Value>,
}

impl Trajectory {
    /// The samples as a checked demonstration (positions become the d × m matrix).
    pub fn to_demonstration(
        &self,
        name: impl Into<String>,
        dims: Vec<String>,
    ) -> vap_core::Result<vap_core::Demonstration> {
        let d = dims.len();
        let m = self.t.len();
        if let Some(bad) = self.positions.iter().find(|p| p.len() != d) {
            return Err(vap_core::CoreError::SizeMismatch {
                what: "coordinates of a position vs dimension names",
                expected: d,
                got: bad.len(),
            });
        }
        if self.positions.len() != m {
            return Err(vap_core::CoreError::SizeMismatch {
                what: "positions vs timestamps",
                expected: m,
                got: self.positions.len(),
            });
        }
        let data: Vec<f64> = self.positions.iter().flatten().copied().collect();
        vap_core::Demonstration::new(
            name,
            dims,
            self.t.clone(),
            nalgebra::DMatrix::from_vec(d, m, data),
        )
    }

    /// The samples of a demonstration.
    pub fn from_demonstration(demo: &vap_core::Demonstration) -> Self {
        Self {
            t: demo.times_secs().to_vec(),
            positions: demo
                .positions()
                .column_iter()
                .map(|c| c.iter().copied().collect())
                .collect(),
            extra: Map::new(),
        }
    }
}

/// The document as pretty-printed JSON.
///
/// Refuses (with [`IoError::InvalidDocument`], the document's name as the source) a document that
/// [`read_document`] would refuse: non-finite numbers — which JSON cannot hold and serde_json
/// would silently write as `null` — and shapes that do not fit together.
///
/// A document over [`MAX_DOCUMENT_BYTES`] once written is refused with [`IoError::TooLarge`]
/// (what is written must read back).
pub fn to_json(doc: &VapDocument) -> Result<String> {
    write_checked(doc, serde_json::to_string_pretty)
}

/// The document as compact JSON on one line, with the checks of [`to_json`].
pub fn to_json_compact(doc: &VapDocument) -> Result<String> {
    write_checked(doc, serde_json::to_string)
}

/// Validates, writes with `write`, and refuses a text that [`read_document`] would refuse by size.
fn write_checked(
    doc: &VapDocument,
    write: fn(&VapDocument) -> serde_json::Result<String>,
) -> Result<String> {
    validate(&doc.name, doc)?;
    let text = write(doc).map_err(|e| IoError::InvalidDocument {
        source_name: display_name(&doc.name),
        problem: e.to_string(),
    })?;
    if text.len() > MAX_DOCUMENT_BYTES {
        return Err(too_large(
            &doc.name,
            "document size in bytes",
            MAX_DOCUMENT_BYTES,
            Some(text.len()),
        ));
    }
    Ok(text)
}

/// Reads and checks a VAP document.
///
/// A document is bounded by its size and its nesting, not by the length of its lines: compact
/// JSON (what `vap clone --json` writes) puts it all on one line.
///
/// In order: size ([`MAX_DOCUMENT_BYTES`]) and UTF-8; JSON syntax and nesting
/// ([`MAX_JSON_DEPTH`]) → [`IoError::Json`] with line and column; `"format"` →
/// [`IoError::NotVapDocument`]; `"version"` → [`IoError::FutureVersion`] for newer ones; field
/// types → [`IoError::Json`]; shapes and values → [`IoError::InvalidDocument`].
pub fn read_document(source_name: &str, bytes: &[u8]) -> Result<VapDocument> {
    let name = || display_name(source_name);
    let text = decode_text(source_name, bytes, MAX_DOCUMENT_BYTES)?;
    check_depth(source_name, text)?;
    if !text.trim_start().starts_with('{') {
        return Err(IoError::NotVapDocument {
            source_name: name(),
            problem: "the top level is not a JSON object".to_owned(),
        });
    }

    // First only the format and version, so that a document of another kind or a newer version
    // gets that message, not one about a field it lacks.
    #[derive(Deserialize)]
    struct Head {
        format: Option<Value>,
        version: Option<Value>,
    }
    let head: Head = serde_json::from_str(text).map_err(|e| json_error(source_name, &e))?;
    match &head.format {
        Some(Value::String(f)) if f == FORMAT => {}
        Some(other) => {
            return Err(IoError::NotVapDocument {
                source_name: name(),
                problem: format!("\"format\" is {other}, expected \"{FORMAT}\""),
            });
        }
        None => {
            return Err(IoError::NotVapDocument {
                source_name: name(),
                problem: "no \"format\" field".to_owned(),
            });
        }
    }
    let version = match &head.version {
        Some(Value::Number(n)) => n.as_u64(),
        _ => None,
    };
    match version {
        Some(v) if v > u64::from(CURRENT_VERSION) => {
            return Err(IoError::FutureVersion {
                source_name: name(),
                version: v,
                supported: CURRENT_VERSION,
            });
        }
        Some(v) if v >= 1 => {}
        _ => {
            return Err(IoError::InvalidDocument {
                source_name: name(),
                problem: match &head.version {
                    None => "no \"version\" field".to_owned(),
                    Some(other) => format!("\"version\" must be a positive integer, got {other}"),
                },
            });
        }
    }

    let doc: VapDocument = serde_json::from_str(text).map_err(|e| json_error(source_name, &e))?;
    validate(source_name, &doc)?;
    Ok(doc)
}

/// Checks that a document's fields fit together: what [`read_document`] and [`to_json`] require.
///
/// - `format` is [`FORMAT`], `version` in 1 ..= [`CURRENT_VERSION`];
/// - at least one dim; `basis.order` ≥ 1; `basis.delta`, where given, positive and finite;
/// - `points`: order + 1 of them (a periodic basis: order, ≥ 3, with a `periodic` block of
///   positive finite period), each of `dims.len()` finite coordinates;
/// - `duration_secs` finite and > 0;
/// - `trajectory` (and `demonstration`): as many positions as times, each of `dims.len()`
///   finite coordinates, times finite and strictly increasing;
/// - `fit`: `kind` one of [`FIT_KINDS`], `reach` and `reach_limit` (where given) finite and ≥ 0;
/// - `clone`: `original_sink` of `dims.len()` finite coordinates, a finite `loss`;
/// - `orientation`: three consecutive names of `dims` and a 3 × 3 rotation as reference;
/// - `timing`: `uniform`, or `warped` with a finite `skew` and |`ends`| < 1.
pub fn validate(source_name: &str, doc: &VapDocument) -> Result<()> {
    let invalid = |problem: String| IoError::InvalidDocument {
        source_name: display_name(source_name),
        problem,
    };
    if doc.format != FORMAT {
        return Err(IoError::NotVapDocument {
            source_name: display_name(source_name),
            problem: format!("\"format\" is {:?}, expected \"{FORMAT}\"", doc.format),
        });
    }
    if doc.version > CURRENT_VERSION {
        return Err(IoError::FutureVersion {
            source_name: display_name(source_name),
            version: u64::from(doc.version),
            supported: CURRENT_VERSION,
        });
    }
    if doc.version == 0 {
        return Err(invalid(
            "\"version\" must be a positive integer, got 0".to_owned(),
        ));
    }
    let d = doc.dims.len();
    if d == 0 {
        return Err(invalid("\"dims\" is empty".to_owned()));
    }
    let order = doc.basis.order;
    if order == 0 {
        return Err(invalid(
            "\"basis.order\" must be at least 1, got 0".to_owned(),
        ));
    }
    if let Some(delta) = doc.basis.delta
        && !(delta.is_finite() && delta > 0.0)
    {
        return Err(invalid(format!(
            "\"basis.delta\" must be positive and finite, got {delta}"
        )));
    }
    let periodic = doc.basis.kind == PERIODIC_KIND;
    match (&doc.periodic, periodic) {
        (Some(block), true) => {
            if !(block.period_secs.is_finite() && block.period_secs > 0.0) {
                return Err(invalid(format!(
                    "\"periodic.period_secs\" must be positive and finite, got {}",
                    block.period_secs
                )));
            }
            if !block.start_secs.is_finite() {
                return Err(invalid(format!(
                    "\"periodic.start_secs\" must be finite, got {}",
                    block.start_secs
                )));
            }
            if order < 3 || doc.points.len() != order {
                return Err(invalid(format!(
                    "a periodic basis of order {order} must hold {order} points (at least 3), \
                     got {}",
                    doc.points.len()
                )));
            }
        }
        (None, true) => {
            return Err(invalid(
                "a \"periodic\" basis needs a \"periodic\" block with its period".to_owned(),
            ));
        }
        (Some(_), false) => {
            return Err(invalid(format!(
                "a \"periodic\" block belongs to a periodic basis, not {:?}",
                doc.basis.kind
            )));
        }
        (None, false) => {
            if doc.points.len() != order.saturating_add(1) {
                return Err(invalid(format!(
                    "\"points\" must hold order + 1 = {} points, got {}",
                    order.saturating_add(1),
                    doc.points.len()
                )));
            }
        }
    }
    check_rows("points", &doc.points, d).map_err(invalid)?;
    if !(doc.duration_secs.is_finite() && doc.duration_secs > 0.0) {
        return Err(invalid(format!(
            "\"duration_secs\" must be positive and finite, got {}",
            doc.duration_secs
        )));
    }
    check_samples("trajectory", &doc.trajectory, d).map_err(invalid)?;
    if let Some(demo) = &doc.demonstration {
        check_samples("demonstration", demo, d).map_err(invalid)?;
    }
    if let Some(fit) = &doc.fit {
        if !FIT_KINDS.contains(&fit.kind.as_str()) {
            return Err(invalid(format!(
                "\"fit.kind\" must be \"free\" or \"near\", got {:?}",
                fit.kind
            )));
        }
        for (what, value) in [("reach", fit.reach), ("reach_limit", fit.reach_limit)] {
            if let Some(v) = value
                && !(v.is_finite() && v >= 0.0)
            {
                return Err(invalid(format!(
                    "\"fit.{what}\" must be finite and at least 0, got {v}"
                )));
            }
        }
    }
    if let Some(block) = &doc.orientation {
        block.orientation(&doc.dims).map_err(invalid)?;
    }
    if let Some(block) = &doc.timing {
        block.timing().map_err(invalid)?;
    }
    if let Some(clone) = &doc.clone {
        check_rows(
            "clone.original_sink",
            std::slice::from_ref(&clone.original_sink),
            d,
        )
        .map_err(|p| invalid(p.replace("clone.original_sink[0]", "clone.original_sink")))?;
        if !clone.loss.is_finite() {
            return Err(invalid(format!(
                "\"clone.loss\" must be finite, got {}",
                clone.loss
            )));
        }
    }
    Ok(())
}

/// Each row has `d` finite values.
fn check_rows(what: &str, rows: &[Vec<f64>], d: usize) -> std::result::Result<(), String> {
    for (i, row) in rows.iter().enumerate() {
        if row.len() != d {
            return Err(format!(
                "\"{what}[{i}]\" must hold {d} coordinate{} (one per dim), got {}",
                if d == 1 { "" } else { "s" },
                row.len()
            ));
        }
        if let Some((k, v)) = row.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(format!("\"{what}[{i}][{k}]\" must be finite, got {v}"));
        }
    }
    Ok(())
}

/// Times and positions agree in length; times finite and strictly increasing.
fn check_samples(what: &str, samples: &Trajectory, d: usize) -> std::result::Result<(), String> {
    if samples.t.len() != samples.positions.len() {
        return Err(format!(
            "\"{what}\" has {} times but {} positions",
            samples.t.len(),
            samples.positions.len()
        ));
    }
    for (j, &t) in samples.t.iter().enumerate() {
        if !t.is_finite() {
            return Err(format!("\"{what}.t[{j}]\" must be finite, got {t}"));
        }
        if let Some(&previous) = j.checked_sub(1).and_then(|p| samples.t.get(p))
            && t <= previous
        {
            return Err(format!(
                "\"{what}.t[{j}]\": time must strictly increase: {t} after {previous}"
            ));
        }
    }
    check_rows(&format!("{what}.positions"), &samples.positions, d)
}

/// A serde_json error with its line and column.
fn json_error(source_name: &str, e: &serde_json::Error) -> IoError {
    // serde_json appends " at line L column C" to its message; the fields carry them already.
    let message = e.to_string();
    let message = match message.rfind(" at line ") {
        Some(cut) if e.line() > 0 => message.get(..cut).unwrap_or(&message).to_owned(),
        _ => message,
    };
    IoError::Json {
        source_name: display_name(source_name),
        line: e.line(),
        column: e.column(),
        message,
    }
}

/// Refuses JSON nested deeper than [`MAX_JSON_DEPTH`] before serde recurses into it.
fn check_depth(source_name: &str, text: &str) -> Result<()> {
    let mut depth = 0usize;
    let mut in_string = false;
    let mut escaped = false;
    for b in text.bytes() {
        if in_string {
            match (escaped, b) {
                (true, _) => escaped = false,
                (false, b'\\') => escaped = true,
                (false, b'"') => in_string = false,
                _ => {}
            }
            continue;
        }
        match b {
            b'"' => in_string = true,
            b'[' | b'{' => {
                depth += 1;
                if depth > MAX_JSON_DEPTH {
                    return Err(too_large(
                        source_name,
                        "JSON nesting depth",
                        MAX_JSON_DEPTH,
                        None,
                    ));
                }
            }
            b']' | b'}' => depth = depth.saturating_sub(1),
            _ => {}
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn doc() -> VapDocument {
        VapDocument {
            format: FORMAT.to_owned(),
            version: CURRENT_VERSION,
            name: "Sharpc demo 1".to_owned(),
            dims: vec!["x".to_owned(), "y".to_owned()],
            basis: BasisBlock {
                kind: "nbernstein".to_owned(),
                order: 2,
                delta: Some(82.6),
                extra: Map::new(),
            },
            endpoints: "pinned".to_owned(),
            points: vec![vec![0.0, 1.0], vec![0.5, 0.5], vec![1.0, 0.0]],
            duration_secs: 3.56,
            trajectory: Trajectory {
                t: vec![0.0, 1.78, 3.56],
                positions: vec![vec![0.0, 1.0], vec![0.5, 0.5], vec![1.0, 0.0]],
                extra: Map::new(),
            },
            fit: None,
            clone: None,
            demonstration: None,
            orientation: None,
            timing: None,
            periodic: None,
            extra: Map::new(),
        }
    }

    fn read_str(text: &str) -> Result<VapDocument> {
        read_document("d.json", text.as_bytes())
    }

    fn json_of(d: &VapDocument) -> Value {
        serde_json::from_str(&to_json(d).unwrap()).unwrap()
    }

    fn with(edit: impl FnOnce(&mut Value)) -> String {
        let mut v = json_of(&doc());
        edit(&mut v);
        v.to_string()
    }

    fn invalid(text: &str) -> String {
        match read_str(text) {
            Err(IoError::InvalidDocument { problem, .. }) => problem,
            other => panic!("expected InvalidDocument, got {other:?}"),
        }
    }

    #[test]
    fn round_trip_and_spec_field_names() {
        let mut d = doc();
        d.clone = Some(CloneBlock {
            method: "cosine".to_owned(),
            original_sink: vec![1.0, 0.0],
            loss: 0.0,
            extra: Map::new(),
        });
        d.demonstration = Some(d.trajectory.clone());
        let text = to_json(&d).unwrap();
        let v: Value = serde_json::from_str(&text).unwrap();
        for key in [
            "format",
            "version",
            "name",
            "dims",
            "basis",
            "endpoints",
            "points",
            "duration_secs",
            "trajectory",
            "clone",
            "demonstration",
        ] {
            assert!(v.get(key).is_some(), "{key} missing in {text}");
        }
        assert_eq!(v["basis"]["delta"], 82.6);
        assert_eq!(v["clone"]["original_sink"], serde_json::json!([1.0, 0.0]));
        assert_eq!(read_str(&text).unwrap(), d);
        // Without clone and demonstration the fields are left out; delta null stays null.
        let mut plain = doc();
        plain.basis.delta = None;
        let v = json_of(&plain);
        assert!(v.get("clone").is_none() && v.get("demonstration").is_none());
        assert_eq!(v["basis"]["delta"], Value::Null);
        assert_eq!(read_str(&v.to_string()).unwrap(), plain);
    }

    #[test]
    fn the_fit_block_round_trips_and_is_checked() {
        let mut d = doc();
        d.fit = Some(FitBlock::new("near", 0.083, Some(0.1)));
        let v = json_of(&d);
        assert_eq!(
            v["fit"],
            serde_json::json!({"kind": "near", "reach": 0.083, "reach_limit": 0.1})
        );
        assert_eq!(read_str(&v.to_string()).unwrap(), d);
        // Absent: the free fit (documents written before the near fit existed).
        assert_eq!(read_str(&json_of(&doc()).to_string()).unwrap().fit, None);
        let p = invalid(&with(|v| v["fit"] = serde_json::json!({"kind": "tight"})));
        assert!(p.contains("fit.kind") && p.contains("tight"), "{p}");
        let p = invalid(&with(|v| {
            v["fit"] = serde_json::json!({"kind": "near", "reach_limit": -0.5});
        }));
        assert!(p.contains("fit.reach_limit") && p.contains("-0.5"), "{p}");
        d.fit = Some(FitBlock::new("near", 0.05, Some(f64::NAN)));
        assert!(to_json(&d).is_err());
    }

    #[test]
    fn unknown_fields_survive_a_round_trip() {
        let text = with(|v| {
            v["future_field"] = serde_json::json!({"a": [1, 2.5, "x"]});
            v["basis"]["knots"] = serde_json::json!([0.0, 1.0]);
            v["trajectory"]["velocities"] = serde_json::json!([[0.0, 0.0]]);
        });
        let d = read_str(&text).unwrap();
        assert_eq!(d.extra["future_field"]["a"][1], 2.5);
        assert!(d.basis.extra.contains_key("knots"));
        let again: Value = serde_json::from_str(&to_json(&d).unwrap()).unwrap();
        let orig: Value = serde_json::from_str(&text).unwrap();
        assert_eq!(again, orig);
    }

    #[test]
    fn demonstration_samples_become_a_demonstration() {
        let samples = doc().trajectory;
        let demo = samples
            .to_demonstration("d", vec!["x".to_owned(), "y".to_owned()])
            .unwrap();
        assert_eq!(demo.positions().column(1).as_slice(), [0.5, 0.5]);
        assert_eq!(Trajectory::from_demonstration(&demo), samples);
        assert!(samples.to_demonstration("d", vec!["x".to_owned()]).is_err());
    }

    #[test]
    fn format_checked_first() {
        let err = read_str(r#"{"format": "geojson", "version": 99}"#).unwrap_err();
        assert_eq!(
            err,
            IoError::NotVapDocument {
                source_name: "d.json".to_owned(),
                problem: "\"format\" is \"geojson\", expected \"vap-document\"".to_owned()
            }
        );
        assert_eq!(
            err.to_string(),
            "d.json: not a VAP document: \"format\" is \"geojson\", expected \"vap-document\""
        );
        assert!(matches!(
            read_str(r#"{"name": "x"}"#),
            Err(IoError::NotVapDocument { problem, .. }) if problem == "no \"format\" field"
        ));
        assert!(matches!(
            read_str("[1, 2]"),
            Err(IoError::NotVapDocument { .. })
        ));
    }

    #[test]
    fn future_version_refused_before_fields() {
        let err = read_str(r#"{"format": "vap-document", "version": 7, "new": {}}"#).unwrap_err();
        assert_eq!(
            err,
            IoError::FutureVersion {
                source_name: "d.json".to_owned(),
                version: 7,
                supported: 1
            }
        );
        assert_eq!(
            err.to_string(),
            "d.json: document version 7 is newer than this VAP Studio supports (1); update VAP Studio"
        );
        assert_eq!(
            invalid(r#"{"format": "vap-document", "version": 0}"#),
            "\"version\" must be a positive integer, got 0"
        );
        assert_eq!(
            invalid(r#"{"format": "vap-document", "version": "1"}"#),
            "\"version\" must be a positive integer, got \"1\""
        );
        assert_eq!(
            invalid(r#"{"format": "vap-document"}"#),
            "no \"version\" field"
        );
    }

    #[test]
    fn json_errors_have_line_and_column() {
        let err = read_str("{\n  \"format\": \"vap-document\",\n  \"version\": 1,\n  oops\n}")
            .unwrap_err();
        assert!(
            matches!(
                &err,
                IoError::Json {
                    line: 4,
                    column: 3,
                    ..
                }
            ),
            "{err:?}"
        );
        assert_eq!(
            err.to_string(),
            "d.json: line 4, column 3: key must be a string"
        );
        // A field of the wrong type.
        let text = with(|v| v["basis"]["order"] = serde_json::json!("twenty"));
        assert!(
            matches!(read_str(&text), Err(IoError::Json { .. })),
            "{text}"
        );
        let text = with(|v| {
            v.as_object_mut().unwrap().remove("points");
        });
        match read_str(&text) {
            Err(IoError::Json { message, .. }) => assert!(message.contains("points"), "{message}"),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn shapes_are_validated() {
        assert_eq!(
            invalid(&with(|v| v["points"].as_array_mut().unwrap().truncate(2))),
            "\"points\" must hold order + 1 = 3 points, got 2"
        );
        assert_eq!(
            invalid(&with(|v| v["points"][1] = serde_json::json!([1.0]))),
            "\"points[1]\" must hold 2 coordinates (one per dim), got 1"
        );
        assert_eq!(
            invalid(&with(
                |v| v["trajectory"]["t"] = serde_json::json!([0.0, 2.0, 1.0])
            )),
            "\"trajectory.t[2]\": time must strictly increase: 1 after 2"
        );
        assert_eq!(
            invalid(&with(
                |v| v["trajectory"]["t"] = serde_json::json!([0.0, 1.0])
            )),
            "\"trajectory\" has 2 times but 3 positions"
        );
        assert_eq!(
            invalid(&with(
                |v| v["trajectory"]["positions"][2] = serde_json::json!([1.0, 2.0, 3.0])
            )),
            "\"trajectory.positions[2]\" must hold 2 coordinates (one per dim), got 3"
        );
        assert_eq!(
            invalid(&with(|v| v["basis"]["delta"] = serde_json::json!(-1.0))),
            "\"basis.delta\" must be positive and finite, got -1"
        );
        assert_eq!(
            invalid(&with(|v| v["dims"] = serde_json::json!([]))),
            "\"dims\" is empty"
        );
        assert_eq!(
            invalid(&with(|v| v["duration_secs"] = serde_json::json!(0.0))),
            "\"duration_secs\" must be positive and finite, got 0"
        );
        assert_eq!(
            invalid(&with(
                |v| v["clone"] =
                    serde_json::json!({"method": "ramp", "original_sink": [1.0], "loss": 0.5})
            )),
            "\"clone.original_sink\" must hold 2 coordinates (one per dim), got 1"
        );
    }

    #[test]
    fn non_finite_refused_on_write() {
        let mut d = doc();
        d.points[1][0] = f64::NAN;
        let err = to_json(&d).unwrap_err();
        assert_eq!(
            err,
            IoError::InvalidDocument {
                source_name: "Sharpc demo 1".to_owned(),
                problem: "\"points[1][0]\" must be finite, got NaN".to_owned()
            }
        );
        let mut d = doc();
        d.trajectory.positions[0][1] = f64::INFINITY;
        assert!(to_json(&d).is_err());
        let mut d = doc();
        d.duration_secs = f64::NAN;
        assert!(to_json(&d).is_err());
    }

    #[test]
    fn nesting_and_size_limits() {
        let deep = format!(
            "{{\"format\": \"vap-document\", \"x\": {}{}}}",
            "[".repeat(MAX_JSON_DEPTH),
            "]".repeat(MAX_JSON_DEPTH)
        );
        let err = read_str(&deep).unwrap_err();
        assert_eq!(
            err,
            IoError::TooLarge {
                source_name: "d.json".to_owned(),
                what: "JSON nesting depth",
                limit: MAX_JSON_DEPTH as u64,
                got: None
            }
        );
        // Brackets inside strings do not count.
        let text = with(|v| v["note"] = Value::String("[[[[".repeat(100)));
        assert!(read_str(&text).is_ok());
    }

    /// A document whose trajectory and demonstration hold `m` samples of 3 dims.
    fn doc_of_samples(m: usize) -> VapDocument {
        let mut d = doc();
        d.dims = vec!["x".to_owned(), "y".to_owned(), "z".to_owned()];
        d.points = vec![
            vec![0.0, 1.0, 2.0],
            vec![0.5, 0.5, 0.5],
            vec![1.0, 0.0, 2.5],
        ];
        let t: Vec<f64> = (0..m).map(|j| j as f64 * 0.001_234_567_890_123).collect();
        let positions: Vec<Vec<f64>> = t
            .iter()
            .map(|&u| vec![u.sin(), (0.7 * u).cos(), u / 3.0])
            .collect();
        d.trajectory = Trajectory {
            t: t.clone(),
            positions: positions.clone(),
            extra: Map::new(),
        };
        d.demonstration = Some(Trajectory {
            t,
            positions,
            extra: Map::new(),
        });
        d
    }

    #[test]
    fn an_orientation_block_names_three_consecutive_dims_and_a_rotation() {
        let mut d = doc_of_samples(4);
        let (c, s) = (0.6f64.cos(), 0.6f64.sin());
        // Without `chart`: rotation vectors (what older documents wrote), three dims.
        d.orientation = Some(OrientationBlock {
            dims: vec!["y".to_owned(), "z".to_owned()],
            chart: None,
            reference: vec![vec![c, -s, 0.0], vec![s, c, 0.0], vec![0.0, 0.0, 1.0]],
            extra: Map::new(),
        });
        let problem = |d: &VapDocument| match validate("d.json", d) {
            Err(IoError::InvalidDocument { problem, .. }) => problem,
            other => panic!("expected InvalidDocument, got {other:?}"),
        };
        assert_eq!(
            problem(&d),
            "\"orientation.dims\" must name 3 dims (chart \"vector\"), got 2"
        );
        let block = d.orientation.as_mut().unwrap();
        block.dims = vec!["y".to_owned(), "x".to_owned(), "z".to_owned()];
        assert!(
            problem(&d).contains("must be consecutive names"),
            "{}",
            problem(&d)
        );
        // A quaternion chart needs four dims; an unknown chart is named.
        let block = d.orientation.as_mut().unwrap();
        block.dims = vec!["x".to_owned(), "y".to_owned(), "z".to_owned()];
        block.chart = Some("quaternion".to_owned());
        assert_eq!(
            problem(&d),
            "\"orientation.dims\" must name 4 dims (chart \"quaternion\"), got 3"
        );
        d.orientation.as_mut().unwrap().chart = Some("euler".to_owned());
        assert_eq!(
            problem(&d),
            "\"orientation.chart\" must be \"quaternion\" or \"vector\", got \"euler\""
        );
        d.orientation.as_mut().unwrap().chart = None;
        // Read back bit for bit, and its orientation is the rotation written.
        let back = read_str(&to_json(&d).unwrap()).unwrap();
        assert_eq!(back, d);
        let o = back.orientation().unwrap();
        assert_eq!((o.first_dim, o.reference[(1, 0)]), (0, s));
        assert_eq!(o.chart, Chart::Vector);
        let demo = back.samples().unwrap();
        assert_eq!(demo.orientation(), Some(&o));
        // A reference that is not a rotation (scaled, or a reflection): refused.
        let block = d.orientation.as_mut().unwrap();
        block.reference[2][2] = -1.0;
        assert!(
            problem(&d).starts_with("\"orientation.reference\" is not a rotation"),
            "{}",
            problem(&d)
        );
        let block = d.orientation.as_mut().unwrap();
        block.reference.pop();
        assert_eq!(
            problem(&d),
            "\"orientation.reference\" must hold 3 rows, got 2"
        );
    }

    #[test]
    fn a_document_on_one_long_line_reads_back() {
        // `vap clone --json` writes compact JSON: 30 000 samples make one line of about 4.7 MB,
        // far beyond the line limit of the line-oriented tables, and well within the document
        // limits.
        let d = doc_of_samples(30_000);
        let text = to_json_compact(&d).unwrap();
        assert!(!text.trim_end().contains('\n'));
        assert!(
            text.len() > 4 * crate::limits::MAX_LINE_BYTES,
            "{}",
            text.len()
        );
        assert_eq!(read_str(&text).unwrap(), d);
    }

    #[test]
    fn documents_at_the_size_limit_round_trip_and_larger_ones_are_not_written() {
        // A document just under MAX_DOCUMENT_BYTES in each form (the sample count found by a few
        // proportional steps on the written size): it is written, and read back equal.
        type Write = fn(&VapDocument) -> Result<String>;
        let forms: [(&str, Write); 2] = [("pretty", to_json), ("compact", to_json_compact)];
        let target = MAX_DOCUMENT_BYTES - 32 * 1024;
        for (form, write) in forms {
            // The written size, over the limit too (the error carries it).
            let size = |m: usize| match write(&doc_of_samples(m)) {
                Ok(text) => text.len(),
                Err(IoError::TooLarge { got: Some(got), .. }) => got as usize,
                Err(e) => panic!("{form}: {e}"),
            };
            let (mut m, mut len) = (1_000, size(1_000));
            for _ in 0..8 {
                if (target - 32 * 1024..=target).contains(&len) {
                    break;
                }
                m = m * target / len;
                len = size(m);
            }
            let d = doc_of_samples(m);
            let text = write(&d).unwrap();
            assert!(
                text.len() <= MAX_DOCUMENT_BYTES && text.len() > MAX_DOCUMENT_BYTES - 64 * 1024,
                "{form}: {} bytes of {MAX_DOCUMENT_BYTES}",
                text.len()
            );
            assert_eq!(read_str(&text).unwrap(), d, "{form}");
            drop(text);
            // A few hundred samples more: refused on writing, naming the limit and the size.
            let bigger = doc_of_samples(m + 2_000);
            match write(&bigger) {
                Err(IoError::TooLarge {
                    source_name,
                    what: "document size in bytes",
                    limit,
                    got: Some(got),
                }) => {
                    assert_eq!(source_name, "Sharpc demo 1", "{form}");
                    assert_eq!(limit, MAX_DOCUMENT_BYTES as u64, "{form}");
                    assert!(got > limit, "{form}: {got}");
                }
                Ok(text) => panic!("{form}: {} bytes written, over the limit", text.len()),
                Err(e) => panic!("{form}: expected a too-large error, got {e:?}"),
            }
        }
    }

    fn any_finite() -> impl Strategy<Value = f64> {
        prop_oneof![
            any::<f64>().prop_filter("finite", |v| v.is_finite()),
            // Subnormals, signed zero and the extremes.
            (1u64..(1 << 52)).prop_map(f64::from_bits),
            Just(-0.0),
            Just(0.0),
            Just(1e308),
            Just(-1e308),
            Just(f64::MAX),
            Just(f64::MIN_POSITIVE),
            Just(5e-324),
        ]
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(128))]

        /// to_json → read_document reproduces every f64 bit for bit.
        #[test]
        fn f64_round_trip_is_bit_exact(
            values in proptest::collection::vec(any_finite(), 6..40),
            delta in any_finite(),
            times in proptest::collection::vec(any_finite(), 1..20),
        ) {
            let mut d = doc();
            let mut it = values.iter().copied().cycle();
            d.basis.order = 2;
            d.points = (0..3).map(|_| vec![it.next().unwrap(), it.next().unwrap()]).collect();
            d.basis.delta = (delta > 0.0).then_some(delta);
            let mut t = times.clone();
            t.sort_by(f64::total_cmp);
            t.dedup_by(|a, b| a <= b);
            d.trajectory.positions = t.iter().map(|_| vec![it.next().unwrap(), it.next().unwrap()]).collect();
            d.trajectory.t = t;
            d.clone = Some(CloneBlock {
                method: "cosine".to_owned(),
                original_sink: vec![it.next().unwrap(), it.next().unwrap()],
                loss: it.next().unwrap(),
                extra: Map::new(),
            });
            let text = to_json(&d).unwrap();
            let back = read_str(&text).unwrap();
            let bits = |rows: &[Vec<f64>]| rows.iter().flatten().map(|v| v.to_bits()).collect::<Vec<_>>();
            prop_assert_eq!(bits(&back.points), bits(&d.points), "{}", text);
            prop_assert_eq!(bits(&back.trajectory.positions), bits(&d.trajectory.positions));
            prop_assert_eq!(
                back.trajectory.t.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                d.trajectory.t.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
            );
            prop_assert_eq!(back.basis.delta.map(f64::to_bits), d.basis.delta.map(f64::to_bits));
            let (bc, dc) = (back.clone.unwrap(), d.clone.unwrap());
            prop_assert_eq!(bits(&[bc.original_sink]), bits(&[dc.original_sink]));
            prop_assert_eq!(bc.loss.to_bits(), dc.loss.to_bits());
        }
    }
}
