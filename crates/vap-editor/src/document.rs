//! The editor's model: a serde document (what autosave stores and undo snapshots), the commands
//! that change it, and the one function that applies them.
//!
//! Views never mutate the document; they return [`Command`]s and [`Document::apply`] is the only
//! place where it changes — so undo/redo, autosave and tests all hang off one function.

use std::sync::Arc;

use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};
use vap_core::clone::{CloneMethod, clone_to_sink_in, shift_source, total_cosine_loss};
use vap_core::near::{DEFAULT_REACH, Fit};
use vap_core::{Demonstration, Endpoints};

/// A demonstration as stored in the document (times in seconds, one position per sample).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DemoData {
    /// Display name (file and demo index).
    pub name: String,
    /// Dimension names.
    pub dims: Vec<String>,
    /// Strictly increasing times in seconds.
    pub t: Vec<f64>,
    /// One position (d values) per sample.
    pub positions: Vec<Vec<f64>>,
    /// The dims that are an orientation track (quaternions or rotation vectors), as a VAP
    /// document names them.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub orientation: Option<vap_io::document::OrientationBlock>,
}

impl DemoData {
    /// Refuses a demonstration the editor cannot hold live or export within the largest VAP
    /// document ([`crate::limits::check_size`]); `source` names it in the message.
    pub fn check_size(&self, source: &str) -> Result<(), String> {
        let name_bytes = self.name.len() + self.dims.iter().map(String::len).sum::<usize>();
        crate::limits::check_size(source, self.t.len(), self.dims.len(), name_bytes)
    }

    /// The bounding-box diagonal of the samples (0 for none).
    pub fn extent(&self) -> f64 {
        let d = self.dims.len();
        (0..d)
            .map(|i| {
                let (lo, hi) = self
                    .positions
                    .iter()
                    .filter_map(|p| p.get(i).copied())
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                        (lo.min(v), hi.max(v))
                    });
                if hi >= lo { (hi - lo).powi(2) } else { 0.0 }
            })
            .sum::<f64>()
            .sqrt()
    }

    /// The samples of a checked demonstration.
    pub fn from_demo(demo: &Demonstration) -> Self {
        let samples = vap_io::document::Trajectory::from_demonstration(demo);
        Self {
            name: demo.name().to_string(),
            dims: demo.dims().to_vec(),
            t: samples.t,
            positions: samples.positions,
            orientation: vap_io::document::OrientationBlock::of_demonstration(demo),
        }
    }

    /// The orientation track among the dims, where the data has a valid one.
    pub fn orientation(&self) -> Option<vap_core::rotation::Orientation> {
        self.orientation
            .as_ref()
            .and_then(|b| b.orientation(&self.dims).ok())
    }

    /// Back to a checked demonstration (fails on a hand-edited, inconsistent document).
    pub fn to_demo(&self) -> Result<Demonstration, String> {
        let d = self.dims.len();
        if self.positions.len() != self.t.len() || self.positions.iter().any(|p| p.len() != d) {
            return Err(format!(
                "demonstration {:?}: positions do not match {} times × {d} dims",
                self.name,
                self.t.len()
            ));
        }
        let data: Vec<f64> = self.positions.iter().flatten().copied().collect();
        let demo = Demonstration::new(
            self.name.clone(),
            self.dims.clone(),
            self.t.clone(),
            DMatrix::from_vec(d, self.t.len(), data),
        )
        .map_err(|e| format!("demonstration {:?}: {e}", self.name))?;
        let Some(block) = &self.orientation else {
            return Ok(demo);
        };
        block
            .orientation(&self.dims)
            .and_then(|o| demo.with_orientation(o).map_err(|e| e.to_string()))
            .map_err(|e| format!("demonstration {:?}: {e}", self.name))
    }
}

/// The basis families the editor offers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Family {
    /// The paper's N-Bernstein basis (δ applies).
    #[serde(rename = "nbernstein")]
    NBernstein,
    /// Plain Bernstein.
    Bernstein,
    /// The periodic basis of a repeated movement (docs/method.md §17): the points form a
    /// closed polygon with no source or sink. The document's `order` is the number of points
    /// minus one, so every point list holds `order + 1` points as for the open bases.
    Periodic,
}

impl Family {
    /// A label for the UI.
    pub fn label(self) -> &'static str {
        match self {
            Self::NBernstein => "N-Bernstein",
            Self::Bernstein => "Bernstein",
            Self::Periodic => "Periodic",
        }
    }

    /// Whether the family has a δ.
    pub fn has_delta(self) -> bool {
        matches!(self, Self::NBernstein | Self::Periodic)
    }

    /// Whether the points form a closed polygon (no source or sink).
    pub fn is_closed(self) -> bool {
        self == Self::Periodic
    }
}

/// How the user moved the sink: a clone of the encoding (docs/method.md §7).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CloneState {
    /// "cosine" or "ramp".
    pub method: CloneMethod,
    /// The sink of the fitted encoding before it was moved.
    pub original_sink: Vec<f64>,
    /// Σ cosine loss of the incidence rows against the fitted points.
    pub loss: f64,
}

/// Everything the user made. Serialised for autosave and undo.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Document {
    /// The demonstration being encoded. Shared: undo snapshots, the fit cache and autosave
    /// hold the same samples instead of copies (100 000 samples are ~5 MB).
    pub demo: Arc<DemoData>,
    /// Basis family.
    pub family: Family,
    /// Order n (n + 1 points).
    pub order: usize,
    /// δ of the N-Bernstein basis (the automatic result when `delta_auto`).
    pub delta: f64,
    /// Whether δ follows the automatic search (docs/method.md §3).
    pub delta_auto: bool,
    /// Pinned or paper endpoints.
    pub endpoints: Endpoints,
    /// How the inner points are fitted. Autosaves without it are free fits (what they showed).
    #[serde(default)]
    pub fit: Fit,
    /// The near fit's reach r: every VAP within r × the path's extent of the path.
    #[serde(default = "default_reach")]
    pub reach: f64,
    /// Which two dims the canvas shows (x, y).
    pub view_dims: [usize; 2],
    /// The edited points (n + 1, each d values), or `None` while they are the fitted ones.
    pub points: Option<Vec<Vec<f64>>>,
    /// Set when the sink was dragged.
    pub clone: Option<CloneState>,
    /// When the VAPs are attended: at i/n, or at a warp fitted with δ (docs/method.md §16).
    /// Autosaves without it are uniform (what they showed).
    #[serde(default)]
    pub timing: TimingMode,
    /// The periodic family's cycle in seconds; `None`: the whole recording is one cycle.
    #[serde(default)]
    pub period: Option<f64>,
}

/// The attention timings the editor offers: the warp's two numbers are fitted, not set by hand.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TimingMode {
    /// VAP i attended at i/n (the paper's).
    #[default]
    Uniform,
    /// The basis evaluated at a fitted smooth warp u(t).
    Warped,
}

impl TimingMode {
    /// `"uniform"` or `"warped"`, as in the VAP document.
    pub fn name(self) -> &'static str {
        match self {
            Self::Uniform => "uniform",
            Self::Warped => "warped",
        }
    }
}

pub use crate::limits::MAX_EDITOR_ORDER;

/// A change to the document. Built by the views, applied by [`Document::apply`].
#[derive(Debug, Clone, PartialEq)]
pub enum Command {
    /// Replace the demonstration (settings kept, edits dropped).
    LoadDemo(Box<DemoData>),
    /// Replace the whole document (a VAP document was opened, or autosave restored).
    LoadDocument(Box<Document>),
    /// Switch basis family.
    SetFamily(Family),
    /// Set the order n.
    SetOrder(usize),
    /// Set δ by hand (turns automatic δ off).
    SetDelta(f64),
    /// Follow the automatic δ (the editor records the δ the search finds).
    SetDeltaAuto,
    /// Pinned or paper endpoints.
    SetEndpoints(Endpoints),
    /// Near or free fit.
    SetFit(Fit),
    /// The near fit's reach r (a fraction of the extent, ≥ 0).
    SetReach(f64),
    /// Uniform or warped attention timing.
    SetTiming(TimingMode),
    /// The periodic family's cycle in seconds (`None`: the whole recording).
    SetPeriod(Option<f64>),
    /// Which dims to show.
    SetViewDims([usize; 2]),
    /// Drag point `index` to `to` (d values): a VAP moves alone, the source shifts everything
    /// with it, the sink clones the movement (the shape-keeping clone). The points the gesture
    /// started from are the editor's business ([`crate::editor::Editor`]), not the command's.
    DragPoint { index: usize, to: Vec<f64> },
    /// Back to the fitted points.
    ResetEdits,
}

impl Command {
    /// Whether a run of these commands in one gesture should be one undo step.
    pub fn coalesces_with(&self, previous: &Self) -> bool {
        match (self, previous) {
            (Self::SetDelta(_), Self::SetDelta(_))
            | (Self::SetOrder(_), Self::SetOrder(_))
            | (Self::SetReach(_), Self::SetReach(_))
            | (Self::SetPeriod(Some(_)), Self::SetPeriod(Some(_))) => true,
            (Self::DragPoint { index: a, .. }, Self::DragPoint { index: b, .. }) => a == b,
            _ => false,
        }
    }
}

/// What a drag starts from: the points when the gesture began and the fitted points (the
/// clone's reference for its loss and its original sink).
#[derive(Debug, Clone, PartialEq)]
pub struct DragBase {
    /// The points when the drag began (n + 1 rows of d).
    pub base: Vec<Vec<f64>>,
    /// The fitted points (n + 1 rows of d).
    pub fitted: Vec<Vec<f64>>,
}

impl Document {
    /// A fresh document for a demonstration: N-Bernstein, n = 12 (less for short demos), auto δ,
    /// the near fit at the default reach.
    ///
    /// 12 rather than the CLI's 20: few enough handles to grab. The near fit keeps every handle
    /// beside the part of the movement it shapes (the free fit's VAPs can leave the view).
    pub fn new(demo: DemoData) -> Self {
        let m = demo.t.len();
        let order = 12.min(m.saturating_sub(1)).max(1);
        Self {
            view_dims: default_view_dims(demo.dims.len()),
            demo: Arc::new(demo),
            family: Family::NBernstein,
            order,
            delta: 100.0,
            delta_auto: true,
            endpoints: Endpoints::Pinned,
            fit: Fit::Near,
            reach: DEFAULT_REACH,
            points: None,
            clone: None,
            timing: TimingMode::Uniform,
            period: None,
        }
    }

    /// d.
    pub fn dim_count(&self) -> usize {
        self.demo.dims.len()
    }

    /// The largest order this demonstration allows (m − 1, capped for the editor).
    pub fn max_order(&self) -> usize {
        self.demo
            .t
            .len()
            .saturating_sub(1)
            .clamp(1, MAX_EDITOR_ORDER)
    }

    /// Applies a command that needs no fit ([`Command::DragPoint`] does: see
    /// [`Self::apply_drag`]). Returns an error message (and leaves the document unchanged) if
    /// the command does not fit the document.
    pub fn apply(&mut self, command: Command) -> Result<(), String> {
        self.apply_drag(command, None)
    }

    /// Applies a command; a [`Command::DragPoint`] starts from `drag`. Returns an error message
    /// (and leaves the document unchanged) if the command does not fit the document.
    pub fn apply_drag(&mut self, command: Command, drag: Option<&DragBase>) -> Result<(), String> {
        match command {
            Command::LoadDemo(demo) => {
                demo.check_size(&demo.name)?;
                demo.to_demo()?;
                let order = self.order.min(demo.t.len().saturating_sub(1)).max(1);
                self.view_dims = if self.view_dims.iter().all(|&v| v < demo.dims.len()) {
                    self.view_dims
                } else {
                    default_view_dims(demo.dims.len())
                };
                self.demo = Arc::new(*demo);
                self.order = order.min(self.max_order());
                self.clear_edits();
            }
            Command::LoadDocument(doc) => {
                doc.demo.check_size(&doc.demo.name)?;
                doc.demo.to_demo()?;
                doc.check_points()?;
                *self = *doc;
            }
            Command::SetFamily(family) => {
                self.family = family;
                // A closed polygon needs 3 points (order 2).
                if family.is_closed() && self.order < 2 {
                    self.order = 2.min(self.max_order());
                }
                self.clear_edits();
            }
            Command::SetOrder(order) => {
                if self.family.is_closed() && order < 2 {
                    return Err(format!(
                        "a closed polygon needs at least 3 points (order 2), got order {order}"
                    ));
                }
                if order < 1 || order > self.max_order() {
                    return Err(format!(
                        "order must be between 1 and {} for {} samples, got {order}",
                        self.max_order(),
                        self.demo.t.len()
                    ));
                }
                self.order = order;
                self.clear_edits();
            }
            Command::SetDelta(delta) => {
                if !(delta.is_finite() && delta > 0.0) {
                    return Err(format!("δ must be positive and finite, got {delta}"));
                }
                self.delta = delta;
                self.delta_auto = false;
                self.clear_edits();
            }
            Command::SetDeltaAuto => {
                self.delta_auto = true;
                self.clear_edits();
            }
            Command::SetEndpoints(endpoints) => {
                self.endpoints = endpoints;
                self.clear_edits();
            }
            Command::SetFit(fit) => {
                self.fit = fit;
                self.clear_edits();
            }
            Command::SetTiming(timing) => {
                self.timing = timing;
                self.clear_edits();
            }
            Command::SetPeriod(period) => {
                if let Some(p) = period
                    && !(p.is_finite() && p > 0.0)
                {
                    return Err(format!("the period must be positive and finite, got {p}"));
                }
                self.period = period;
                self.clear_edits();
            }
            Command::SetReach(reach) => {
                if !(reach.is_finite() && reach >= 0.0) {
                    return Err(format!(
                        "the reach must be finite and at least 0, got {reach}"
                    ));
                }
                self.reach = reach;
                self.clear_edits();
            }
            Command::SetViewDims(dims) => {
                if dims.iter().any(|&d| d >= self.dim_count()) {
                    return Err(format!("no such dimension: {dims:?}"));
                }
                self.view_dims = dims;
            }
            Command::DragPoint { index, to } => {
                let drag = drag.ok_or("a drag needs the points it starts from")?;
                self.drag(drag, index, to)?;
            }
            Command::ResetEdits => self.clear_edits(),
        }
        Ok(())
    }

    /// Point `index` of `drag.base` to `to`: a VAP alone, the source with everything, the sink
    /// by cloning.
    fn drag(&mut self, drag: &DragBase, index: usize, to: Vec<f64>) -> Result<(), String> {
        let n = self.order;
        self.check_shape(&drag.base)?;
        self.check_shape(&drag.fitted)?;
        if index > n || to.len() != self.dim_count() {
            return Err(format!("cannot move point {index} of {}", n + 1));
        }
        if !to.iter().all(|v| v.is_finite()) {
            return Err("a point must have finite coordinates".into());
        }
        if self.family.is_closed() {
            // A closed polygon has no source or sink: every point moves alone.
            let mut points = drag.base.clone();
            points[index] = to;
            self.points = Some(points);
        } else if index == 0 {
            let shifted = shift_source(&to_matrix(&drag.base), &to).map_err(|e| e.to_string())?;
            if !shifted.iter().all(|v| v.is_finite()) {
                return Err("the shifted points are not finite".into());
            }
            self.points = Some(from_matrix(&shifted));
        } else if index == n {
            let cloned = clone_to_sink_in(
                &to_matrix(&drag.base),
                &to,
                CloneMethod::Shape,
                Some(self.demo.extent()),
            )
            .map_err(|e| e.to_string())?;
            let original_sink = self
                .clone
                .as_ref()
                .map_or_else(|| drag.fitted[n].clone(), |c| c.original_sink.clone());
            let loss = total_cosine_loss(&to_matrix(&drag.fitted), &cloned.points);
            self.points = Some(from_matrix(&cloned.points));
            self.clone = Some(CloneState {
                method: CloneMethod::Shape,
                original_sink,
                loss,
            });
        } else {
            let mut points = drag.base.clone();
            points[index] = to;
            self.points = Some(points);
        }
        Ok(())
    }

    fn clear_edits(&mut self) {
        self.points = None;
        self.clone = None;
    }

    fn check_shape(&self, points: &[Vec<f64>]) -> Result<(), String> {
        let d = self.dim_count();
        if points.len() != self.order + 1 || points.iter().any(|p| p.len() != d) {
            return Err(format!(
                "expected {} points of {d} coordinates",
                self.order + 1
            ));
        }
        Ok(())
    }

    fn check_points(&self) -> Result<(), String> {
        match &self.points {
            Some(p) => self.check_shape(p),
            None => Ok(()),
        }
    }
}

fn default_reach() -> f64 {
    DEFAULT_REACH
}

/// x = dim 0, y = dim 1 (or dim 0 again for 1-D data).
pub fn default_view_dims(d: usize) -> [usize; 2] {
    [0, if d > 1 { 1 } else { 0 }]
}

/// Points (n+1 × d, as stored) to the core's d × (n+1) matrix.
pub fn to_matrix(points: &[Vec<f64>]) -> DMatrix<f64> {
    let d = points.first().map_or(0, Vec::len);
    DMatrix::from_fn(d, points.len(), |c, i| points[i][c])
}

/// The core's d × (n+1) matrix to stored points.
pub fn from_matrix(points: &DMatrix<f64>) -> Vec<Vec<f64>> {
    points
        .column_iter()
        .map(|c| c.iter().copied().collect())
        .collect()
}

#[cfg(test)]
#[allow(clippy::float_cmp)] // exact values are the point: settings and fits are copied, not recomputed
mod tests {
    use super::*;
    use crate::derived::Derived;

    fn example() -> Document {
        Document::new(crate::gallery::demo("sharp-turn").unwrap())
    }

    #[test]
    fn a_new_document_is_the_near_fit_and_the_switch_drops_edits() {
        let mut doc = example();
        assert_eq!((doc.fit, doc.reach), (Fit::Near, DEFAULT_REACH));
        doc.points = Some(vec![vec![0.0, 0.0]; doc.order + 1]);
        doc.apply(Command::SetFit(Fit::Free)).unwrap();
        assert_eq!((doc.fit, doc.points.as_ref()), (Fit::Free, None));
        doc.apply(Command::SetReach(0.05)).unwrap();
        assert_eq!(doc.reach, 0.05);
        let before = doc.clone();
        for bad in [-0.1, f64::NAN, f64::INFINITY] {
            let e = doc.apply(Command::SetReach(bad)).unwrap_err();
            assert!(e.contains("reach"), "{e}");
            assert_eq!(doc, before, "a refused command changes nothing");
        }
        assert!(Command::SetReach(0.2).coalesces_with(&Command::SetReach(0.1)));
    }

    #[test]
    fn autosaves_without_a_fit_read_as_the_free_fit() {
        let mut v = serde_json::to_value(example()).unwrap();
        let o = v.as_object_mut().unwrap();
        o.remove("fit");
        o.remove("reach");
        let doc: Document = serde_json::from_value(v).unwrap();
        assert_eq!((doc.fit, doc.reach), (Fit::Free, DEFAULT_REACH));
    }

    #[test]
    fn the_near_fit_keeps_every_vap_within_the_limit_at_a_small_cost() {
        let mut doc = example();
        doc.order = 30;
        let mut near = None;
        Derived::update(&mut near, &doc).unwrap();
        let near = near.unwrap();
        doc.apply(Command::SetFit(Fit::Free)).unwrap();
        let mut free = None;
        Derived::update(&mut free, &doc).unwrap();
        let free = free.unwrap();
        assert!(free.fitted_reach > DEFAULT_REACH, "{}", free.fitted_reach);
        assert!(near.fitted_reach <= DEFAULT_REACH, "{}", near.fitted_reach);
        assert_eq!(near.reach, near.fitted_reach);
        assert!(near.fitted_error.l2 >= free.fitted_error.l2);
        assert!(near.near.is_some() && near.auto_delta.is_some());
        // The δ recorded in the document is the near search's.
        assert_eq!(near.auto_delta, near.basis.kind().delta());
    }

    #[test]
    fn the_warped_timing_fits_as_the_core_does_and_round_trips_through_export() {
        let mut doc = example();
        doc.apply(Command::SetFit(Fit::Free)).unwrap();
        let mut uniform = None;
        Derived::update(&mut uniform, &doc).unwrap();
        let uniform = uniform.unwrap();
        doc.points = Some(vec![vec![0.0, 0.0]; doc.order + 1]);
        doc.apply(Command::SetTiming(TimingMode::Warped)).unwrap();
        assert_eq!(doc.points, None, "switching the timing refits");
        let mut warped = None;
        // The editor records the δ the search found, as it does for the uniform timing.
        doc.delta = Derived::update(&mut warped, &doc).unwrap().unwrap();
        let warped = warped.unwrap();
        // The core's warped fit of the same samples, exactly.
        let demo = doc.demo.to_demo().unwrap();
        let (core, found) =
            vap_core::attention::encode_warped(&demo, doc.order, None, doc.endpoints).unwrap();
        assert_eq!(warped.timing, found.timing);
        assert_eq!(warped.fitted_points, *core.points());
        assert!(warped.fitted_error.l2 < uniform.fitted_error.l2);
        assert!((warped.error.l2 - warped.fitted_error.l2).abs() < 1e-12 * warped.error.l2);
        // The curve shown is the encoding's decode on the display grid.
        assert!((&warped.curve - core.decode(&warped.grid).unwrap()).amax() < 1e-12);
        // Export writes the warp; import restores the warped timing and the same fit.
        let vd = crate::export::vap_from_document(&doc, &warped).unwrap();
        let block = vd.timing.as_ref().unwrap();
        assert_eq!(block.timing().unwrap(), found.timing);
        let back = crate::export::document_from_vap("sharp.vap.json", &vd).unwrap();
        assert_eq!(back.timing, TimingMode::Warped);
        let mut again = None;
        Derived::update(&mut again, &back).unwrap();
        assert_eq!(again.unwrap().points, warped.points);
        // And the document decodes, outside the editor, to the curve the editor shows.
        let read = vap_io::encoded::encoding_of("sharp.vap.json", &vd).unwrap();
        assert_eq!(read.encoding.timing(), found.timing);
        let at_samples = read.encoding.decode(&demo.t_norm()).unwrap();
        let gap = (at_samples - warped.curve_at_samples()).amax();
        assert!(gap < 1e-12, "{gap}");
    }
}
