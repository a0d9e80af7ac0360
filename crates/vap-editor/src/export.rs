//! The editor document ⇄ the VAP document of docs/method.md §12.
//!
//! Export writes the points exactly as shown (edited, cloned or fitted), the decoded trajectory
//! at the demonstration's own sample times, the demonstration itself (so the file re-opens with
//! its data), the fit (near or free, with the fitted points' reach) and an `"editor"` block with the editor-only settings. Import restores the same
//! state: the same demonstration, basis, δ, endpoints, points and clone, bit for bit.

use serde_json::{Map, Value, json};
use vap_core::Endpoints;
use vap_core::clone::CloneMethod;
use vap_core::near::{DEFAULT_REACH, Fit};
use vap_io::VapDocument;
use vap_io::document::{BasisBlock, CURRENT_VERSION, CloneBlock, FORMAT, FitBlock, Trajectory};

use crate::derived::Derived;
use crate::document::{CloneState, DemoData, Document, Family, TimingMode, default_view_dims};

/// The VAP document for the current state.
pub fn vap_from_document(doc: &Document, derived: &Derived) -> Result<VapDocument, String> {
    let demo = &derived.demo;
    let curve = derived.curve_at_samples();
    let mut extra = Map::new();
    extra.insert(
        "editor".into(),
        // `nbernstein_delta`: the δ the editor keeps for N-Bernstein while another basis is shown
        // (the basis block has none then), so switching back after a reload finds it again;
        // `reach` likewise keeps the near fit's setting while the free fit is shown.
        json!({ "delta_auto": doc.delta_auto, "view_dims": doc.view_dims, "edited": doc.points.is_some(),
                "nbernstein_delta": doc.delta, "reach": doc.reach }),
    );
    let closed = doc.family.is_closed();
    Ok(VapDocument {
        format: FORMAT.into(),
        version: CURRENT_VERSION,
        name: doc.demo.name.clone(),
        dims: doc.demo.dims.clone(),
        basis: BasisBlock {
            kind: match doc.family {
                Family::NBernstein => "nbernstein".into(),
                Family::Bernstein => "bernstein".into(),
                Family::Periodic => vap_io::document::PERIODIC_KIND.into(),
            },
            // A periodic basis is named by its number of points (the editor's order + 1).
            order: if closed { doc.order + 1 } else { doc.order },
            delta: doc.family.has_delta().then_some(doc.delta),
            extra: Map::new(),
        },
        endpoints: if closed {
            "closed".into()
        } else {
            doc.endpoints.name().into()
        },
        points: derived.points_rows(),
        duration_secs: demo.duration_secs(),
        trajectory: Trajectory {
            t: demo.times_secs().to_vec(),
            positions: curve
                .column_iter()
                .map(|c| c.iter().copied().collect())
                .collect(),
            extra: Map::new(),
        },
        fit: (!closed).then(|| {
            FitBlock::new(
                doc.fit.name(),
                derived.fitted_reach,
                (doc.fit == Fit::Near).then_some(doc.reach),
            )
        }),
        clone: doc.clone.as_ref().map(|c| CloneBlock {
            method: c.method.name().into(),
            original_sink: c.original_sink.clone(),
            loss: c.loss,
            extra: Map::new(),
        }),
        demonstration: Some(Trajectory {
            t: doc.demo.t.clone(),
            positions: doc.demo.positions.clone(),
            extra: Map::new(),
        }),
        orientation: doc.demo.orientation.clone(),
        timing: vap_io::document::TimingBlock::of(derived.timing),
        periodic: derived
            .periodic
            .as_ref()
            .map(|p| vap_io::document::PeriodicBlock {
                period_secs: p.period_secs(),
                start_secs: p.start_secs(),
                estimated: doc.period.is_some(),
                extra: Map::new(),
            }),
        extra,
    })
}

/// The editor document for a VAP document read from `file`.
///
/// Without a `"demonstration"` block (documents written by other tools), the decoded trajectory
/// becomes the demonstration.
pub fn document_from_vap(file: &str, vd: &VapDocument) -> Result<Document, String> {
    let samples = vd.demonstration.as_ref().unwrap_or(&vd.trajectory);
    let demo = DemoData {
        name: vd.name.clone(),
        dims: vd.dims.clone(),
        t: samples.t.clone(),
        positions: samples.positions.clone(),
        orientation: vd.orientation.clone(),
    };
    demo.to_demo().map_err(|e| format!("{file}: {e}"))?;
    let family = match vd.basis.kind.as_str() {
        "nbernstein" => Family::NBernstein,
        "bernstein" => Family::Bernstein,
        vap_io::document::PERIODIC_KIND => Family::Periodic,
        other => {
            return Err(format!(
                "{file}: the editor shows N-Bernstein and Bernstein encodings, not {other:?}"
            ));
        }
    };
    let endpoints = match vd.endpoints.as_str() {
        "pinned" => Endpoints::Pinned,
        "paper" => Endpoints::Paper,
        other => return Err(format!("{file}: unknown endpoints {other:?}")),
    };
    let editor = vd.extra.get("editor");
    let flag = |key: &str| editor.and_then(|e| e.get(key)).and_then(Value::as_bool);
    let d = vd.dims.len();
    let view_dims = editor
        .and_then(|e| e.get("view_dims"))
        .and_then(|v| serde_json::from_value::<[usize; 2]>(v.clone()).ok())
        .filter(|v| v.iter().all(|&i| i < d))
        .unwrap_or_else(|| default_view_dims(d));
    let kept_delta = editor
        .and_then(|e| e.get("nbernstein_delta"))
        .and_then(Value::as_f64)
        .filter(|d| d.is_finite() && *d > 0.0);
    let delta = vd.basis.delta.or(kept_delta).unwrap_or(100.0);
    let clone = vd.clone.as_ref().map(|c| CloneState {
        method: match c.method.as_str() {
            "ramp" => CloneMethod::Ramp,
            "shape" => CloneMethod::Shape,
            _ => CloneMethod::Cosine,
        },
        original_sink: c.original_sink.clone(),
        loss: c.loss,
    });
    // Without a fit block the points are the paper's free fit.
    let fit = match vd.fit.as_ref().map(|f| f.kind.as_str()) {
        Some("near") => Fit::Near,
        _ => Fit::Free,
    };
    let reach = vd
        .fit
        .as_ref()
        .and_then(|f| f.reach_limit)
        .or_else(|| editor.and_then(|e| e.get("reach")).and_then(Value::as_f64))
        .filter(|r| r.is_finite() && *r >= 0.0)
        .unwrap_or(DEFAULT_REACH);
    // Points are kept as written unless the file says they are the plain fit.
    let edited = flag("edited").unwrap_or(true) || clone.is_some();
    Ok(Document {
        demo: demo.into(),
        family,
        order: if family.is_closed() {
            vd.basis.order.saturating_sub(1).max(1)
        } else {
            vd.basis.order
        },
        delta,
        // A δ written by hand stays that δ; only documents that say so follow the search.
        delta_auto: flag("delta_auto").unwrap_or(false),
        endpoints,
        fit,
        reach,
        view_dims,
        points: edited.then(|| vd.points.clone()),
        clone,
        // The whole recording unless the cycle is shorter.
        period: vd
            .periodic
            .as_ref()
            .map(|p| p.period_secs)
            .filter(|&p| (p - vd.duration_secs).abs() > 1e-12 * vd.duration_secs),
        // The warp itself is fitted again from the samples (deterministic: the same samples
        // and settings give the same warp as the tool that wrote it).
        timing: match vd.timing.as_ref().map(|t| t.kind.as_str()) {
            Some("warped") => TimingMode::Warped,
            _ => TimingMode::Uniform,
        },
    })
}
