//! Analysis in the editor: what the CLI computes, live, in floating windows.
//!
//! - [`compare`]: N-Bernstein, Bernstein and DMP reconstructions at the same n (K = n + 1
//!   weights), their errors, the δ-error curve (drag it to set δ) and manipulability against n;
//! - [`curvature`]: κ along the trajectory (raw vs encoded, log scale) and the canvas coloured
//!   by κ;
//! - [`sets`]: a set of demonstrations (several files, or every demo of a LASA `.mat`), cloned
//!   to a common source and sink and optimised together (docs/method.md §9);
//! - [`worker`]: the optimisation, time-sliced (no threads on wasm32): natively a slice of each
//!   frame, in the browser slices in tasks of their own between frames, so that slow frames
//!   do not starve it; the UI never freezes;
//! - [`skills`]: the skill features of a set embedded in 2-D (PCA, t-SNE on request);
//! - [`dims`]: small multiples of every dim over time, and the pair of dims the canvas shows;
//! - [`orbit`]: three dims in an orbit view, the handles draggable in the view plane.
//!
//! Everything here reads the app and vap-core; the single-demo document only changes through
//! [`crate::document::Command`]s (δ from the curve, an optimised set opened as a document). The
//! set itself lives outside the undo document: it is input data like the loaded file, not an
//! edit, and keeping it out keeps undo snapshots and autosave small.
//!
//! Heavy work is cached by its inputs and done incrementally under a per-frame time budget
//! ([`FRAME_BUDGET_MS`]), with a "computing…" state until it is complete.

pub mod compare;
pub mod curvature;
pub mod dims;
pub mod orbit;
pub mod sets;
pub mod skills;
pub mod worker;

use crate::app::VapApp;

/// Milliseconds of incremental analysis work per frame (curves, manipulability, features).
pub const FRAME_BUDGET_MS: f64 = 6.0;

/// Which analysis windows are open.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct OpenWindows {
    /// Compare bases.
    pub compare: bool,
    /// Curvature.
    pub curvature: bool,
    /// Demonstration set and optimisation.
    pub set: bool,
    /// Skill embedding.
    pub skills: bool,
    /// Every dim over time.
    pub dims: bool,
    /// Three dims in 3-D.
    pub orbit: bool,
}

/// All analysis state of the app (not part of the undo document).
#[derive(Debug, Default)]
pub struct Analysis {
    /// Open windows.
    pub open: OpenWindows,
    /// Colour the canvas curve by κ.
    pub colour_by_kappa: bool,
    /// The comparison of bases.
    pub compare: compare::CompareState,
    /// Curvature of the current encoding.
    pub curvature: curvature::CurvatureState,
    /// The demonstration set.
    pub set: sets::SetState,
    /// The skill embedding of the set.
    pub skills: skills::SkillsState,
    /// Small multiples.
    pub dims: dims::DimsState,
    /// The 3-D view.
    pub orbit: orbit::OrbitState,
}

/// The "Analysis" menu of the top bar.
pub fn menu_ui(app: &mut VapApp, ui: &mut egui::Ui) {
    ui.menu_button("Analysis", |ui| {
        let open = &mut app.analysis.open;
        ui.checkbox(&mut open.compare, "Compare bases")
            .on_hover_text(
                "N-Bernstein, Bernstein and DMP at the same n; δ-error curve; manipulability",
            );
        ui.checkbox(&mut open.curvature, "Curvature")
            .on_hover_text("κ along the trajectory, raw vs encoded");
        ui.checkbox(&mut open.set, "Demonstration set")
            .on_hover_text("Several demonstrations: clone to a common sink, optimise together");
        ui.checkbox(&mut open.skills, "Skill embedding")
            .on_hover_text("The set's skill features in 2-D (PCA or t-SNE)");
        ui.checkbox(&mut open.dims, "All dims")
            .on_hover_text("Every dim over time with the encoding; pick the canvas dims");
        ui.checkbox(&mut open.orbit, "3-D view")
            .on_hover_text("Three dims under an orbit camera; drag handles in the view plane");
        ui.separator();
        ui.checkbox(&mut app.analysis.colour_by_kappa, "Colour curve by κ")
            .on_hover_text("Colour the encoded curve on the canvas by its curvature (log scale)");
    });
}

/// One frame of analysis: bring the caches up to date within the time budget, advance the
/// optimisation by one slice, and show the open windows.
pub fn frame_ui(app: &mut VapApp, ui: &mut egui::Ui) {
    let ctx = ui.ctx().clone();
    let mut busy = false;
    busy |= sets::poll(app);
    // Natively (and in the headless tests) the run takes a slice of each frame; in the browser
    // it runs in tasks of its own between frames (`worker::pump`), which ask for the repaints;
    // `start_optimize` starts them, and a frame restarts them should they have stopped while
    // the app was borrowed.
    #[cfg(not(target_arch = "wasm32"))]
    {
        busy |= worker::step(app);
    }
    #[cfg(target_arch = "wasm32")]
    if app.analysis.set.job.is_some() {
        worker::pump::ensure_running();
    }
    if app.analysis.open.compare {
        busy |= compare::update(app);
    }
    if app.analysis.open.curvature || app.analysis.colour_by_kappa {
        curvature::update(app);
    }
    if app.analysis.open.skills {
        busy |= skills::update(app);
    }
    if app.analysis.open.compare {
        compare::window_ui(app, &ctx);
    }
    if app.analysis.open.curvature {
        curvature::window_ui(app, &ctx);
    }
    if app.analysis.open.set {
        sets::window_ui(app, &ctx);
    }
    if app.analysis.open.skills {
        skills::window_ui(app, &ctx);
    }
    if app.analysis.open.dims {
        dims::window_ui(app, &ctx);
    }
    if app.analysis.open.orbit {
        orbit::window_ui(app, &ctx);
    }
    if busy {
        ctx.request_repaint();
    }
}

pub use vap_editor::fingerprint::{demo_fingerprint, matrix_fingerprint};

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
    let start = crate::derived::now_secs();
    loop {
        if !step() {
            return false;
        }
        if (crate::derived::now_secs() - start) * 1000.0 >= budget_ms {
            return true;
        }
    }
}
