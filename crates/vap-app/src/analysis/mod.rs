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
//! Everything here reads the model and vap-core; the single-demo document only changes through
//! [`crate::document::Command`]s (δ from the curve, an optimised set opened as a document). The
//! set itself lives outside the undo document: it is input data like the loaded file, not an
//! edit, and keeping it out keeps undo snapshots and autosave small.
//!
//! Heavy work is cached by its inputs and done incrementally under a per-frame time budget
//! ([`common::FRAME_BUDGET_MS`]), with a "computing…" state until it is complete.
//!
//! Each window is one file implementing [`common::AnalysisWindow`], registered by one line of
//! `analysis_windows!` below: the line gives it its open flag, its place in the Analysis menu
//! and in [`Analysis::set_open`]'s names. Windows read the model ([`crate::view::Model`]) and
//! return [`crate::view::Intent`]s; none imports the app.

pub mod common;
pub mod compare;
pub mod curvature;
pub mod dims;
pub mod orbit;
pub mod sets;
pub mod skills;
pub mod worker;

pub use common::{FRAME_BUDGET_MS, decimated, label_colour, run_budgeted};
pub use vap_editor::fingerprint::{demo_fingerprint, matrix_fingerprint};

use common::{AnalysisWindow, Shared};
use vap_editor::set::SetState;

use crate::view::{Intents, Model};

/// Declares the analysis windows, one line each (`name / field: State`, in menu order): the
/// window's open flag `OpenWindows::name`, its state `Analysis::field`, its name for
/// [`Analysis::set_open`].
macro_rules! analysis_windows {
    ($($name:ident / $field:ident: $ty:ty),* $(,)?) => {
        /// Which analysis windows are open.
        #[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
        pub struct OpenWindows {
            $(
                #[doc = concat!("The `", stringify!($name), "` window.")]
                pub $name: bool,
            )*
        }

        /// All analysis state of the app (not part of the undo document): which windows are
        /// open, each window's state, and what they share.
        #[derive(Debug, Default)]
        pub struct Analysis {
            /// Open windows.
            pub open: OpenWindows,
            /// The demonstration set (input data like the loaded file; not in undo).
            pub set: SetState,
            /// Colour the canvas curve by κ.
            pub colour_by_kappa: bool,
            $(
                #[doc = concat!("The `", stringify!($name), "` window's state.")]
                pub $field: $ty,
            )*
        }

        impl Analysis {
            /// The names of the windows, in menu order.
            pub const NAMES: &'static [&'static str] = &[$(stringify!($name)),*];

            /// Every window with its open flag, in menu order, and what they share.
            fn windows(&mut self) -> (Vec<(&mut bool, &mut dyn AnalysisWindow)>, Shared<'_>) {
                let windows: Vec<(&mut bool, &mut dyn AnalysisWindow)> =
                    vec![$((&mut self.open.$name, &mut self.$field)),*];
                let shared = Shared {
                    set: &mut self.set,
                    colour_by_kappa: &mut self.colour_by_kappa,
                };
                (windows, shared)
            }

            /// Opens or closes the window `name` (one of [`Self::NAMES`]).
            pub fn set_open(&mut self, name: &str, open: bool) -> Result<(), String> {
                match name {
                    $(stringify!($name) => self.open.$name = open,)*
                    other => return Err(format!(
                        "no analysis window {other:?}: one of {}",
                        Self::NAMES.join(", ")
                    )),
                }
                Ok(())
            }
        }
    };
}

analysis_windows! {
    compare / compare: compare::CompareState,
    curvature / curvature: curvature::CurvatureState,
    set / set_window: sets::SetWindow,
    skills / skills: skills::SkillsState,
    dims / dims: dims::DimsState,
    orbit / orbit: orbit::OrbitState,
}

/// The "Analysis" menu of the top bar: one entry per window, then the κ colouring.
pub fn menu_ui(analysis: &mut Analysis, ui: &mut egui::Ui) {
    ui.menu_button("Analysis", |ui| {
        let (windows, shared) = analysis.windows();
        for (open, window) in windows {
            ui.checkbox(open, window.title())
                .on_hover_text(window.hover());
        }
        ui.separator();
        ui.checkbox(shared.colour_by_kappa, "Colour curve by κ")
            .on_hover_text("Colour the encoded curve on the canvas by its curvature (log scale)");
    });
}

/// One frame of analysis: advance the optimisation by one slice, bring the windows' caches up
/// to date within the time budget, and show the open windows. Returns what they asked for.
pub fn frame_ui(analysis: &mut Analysis, model: &Model<'_>, ui: &mut egui::Ui) -> Intents {
    let ctx = ui.ctx().clone();
    let mut out = Intents::default();
    let mut busy = false;
    // Natively (and in the headless tests) the run takes a slice of each frame; in the browser
    // it runs in tasks of its own between frames (`worker::pump`), which ask for the repaints;
    // a frame starts them, or restarts them should they have stopped while the app was
    // borrowed.
    #[cfg(not(target_arch = "wasm32"))]
    {
        busy |= worker::step(&mut analysis.set, &mut out);
    }
    #[cfg(target_arch = "wasm32")]
    if analysis.set.job.is_some() {
        worker::pump::ensure_running();
    }
    let (windows, mut shared) = analysis.windows();
    let mut windows = windows;
    for (open, window) in &mut windows {
        if window.needs_update(**open, &shared) {
            busy |= window.update(model, &mut shared, &mut out);
        }
    }
    for (open, window) in windows {
        if !*open {
            continue;
        }
        let [w, h] = window.size();
        crate::view::in_free_area(
            egui::Window::new(window.title()),
            model.free_rect,
            egui::vec2(w, h),
        )
        .open(open)
        .vscroll(window.scrolls())
        .show(&ctx, |ui| window.ui(ui, model, &mut shared, &mut out));
    }
    if busy {
        ctx.request_repaint();
    }
    out
}
