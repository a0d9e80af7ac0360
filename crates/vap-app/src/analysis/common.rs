//! What the analysis windows share: the [`AnalysisWindow`] trait they implement, the state
//! more than one of them reads ([`Shared`]), the frame's work budget and small helpers. A leaf
//! of the analysis module: the windows import it, it imports none of them.

use vap_editor::set::SetState;

use crate::view::{Intents, Model};

/// Milliseconds of incremental analysis work per frame (curves, manipulability, features).
pub const FRAME_BUDGET_MS: f64 = 6.0;

/// What several windows read or change: the demonstration set (input data like the loaded
/// file, outside the undo document) and whether the canvas colours its curve by κ.
#[derive(Debug)]
pub struct Shared<'a> {
    /// The demonstration set and its optimisation.
    pub set: &'a mut SetState,
    /// Colour the canvas curve by κ.
    pub colour_by_kappa: &'a mut bool,
}

/// An analysis window: its own state, how it keeps up with the model, and how it draws. It
/// reads the model and says what should change as intents; it never holds the app.
/// Registered in one place, `analysis_windows!` in `analysis/mod.rs`.
pub trait AnalysisWindow {
    /// Its title, also its entry in the Analysis menu.
    fn title(&self) -> &'static str;
    /// What the menu entry says on hover.
    fn hover(&self) -> &'static str;
    /// The size it opens at, points.
    fn size(&self) -> [f32; 2];
    /// Whether its contents scroll.
    fn scrolls(&self) -> bool {
        false
    }
    /// Whether [`update`](Self::update) runs this frame (by default: while it is open).
    fn needs_update(&self, open: bool, _shared: &Shared<'_>) -> bool {
        open
    }
    /// Brings its caches up to date with the model within [`FRAME_BUDGET_MS`]; true while
    /// work remains (the frame then asks for another).
    fn update(&mut self, _model: &Model<'_>, _shared: &mut Shared<'_>, _out: &mut Intents) -> bool {
        false
    }
    /// Draws its contents.
    fn ui(
        &mut self,
        ui: &mut egui::Ui,
        model: &Model<'_>,
        shared: &mut Shared<'_>,
        out: &mut Intents,
    );
}

/// Every `stride`-th index of 0..len, the last one included.
pub fn decimated(len: usize, max: usize) -> impl Iterator<Item = usize> {
    let stride = len.div_ceil(max.max(1)).max(1);
    (0..len)
        .step_by(stride)
        .chain((len > 0 && !(len - 1).is_multiple_of(stride)).then(|| len - 1))
}

/// A colour for label `k` of `count` (distinct hues, readable on light and dark).
pub fn label_colour(k: usize) -> egui::Color32 {
    const HUES: [egui::Color32; 8] = [
        egui::Color32::from_rgb(31, 119, 180),
        egui::Color32::from_rgb(255, 127, 14),
        egui::Color32::from_rgb(44, 160, 44),
        egui::Color32::from_rgb(214, 39, 40),
        egui::Color32::from_rgb(148, 103, 189),
        egui::Color32::from_rgb(140, 86, 75),
        egui::Color32::from_rgb(227, 119, 194),
        egui::Color32::from_rgb(23, 190, 207),
    ];
    HUES[k % HUES.len()]
}

/// Runs `step` until it returns false or `budget_ms` has passed; true if work remains.
pub fn run_budgeted(budget_ms: f64, mut step: impl FnMut() -> bool) -> bool {
    let start = vap_editor::derived::now_secs();
    loop {
        if !step() {
            return false;
        }
        if (vap_editor::derived::now_secs() - start) * 1000.0 >= budget_ms {
            return true;
        }
    }
}
