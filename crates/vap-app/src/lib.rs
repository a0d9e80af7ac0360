//! # vap-app — the VAP Studio editor
//!
//! One egui/eframe app for three hosts: the native binary (`vap-studio`), the browser (wasm,
//! wgpu: WebGPU where available, WebGL2 otherwise) and the headless tests (egui_kittest).
//!
//! The model — the document, its commands, the fit cache, the gallery, share links and VAP
//! documents — is the UI-free crate `vap_editor`, re-exported here under the same module names.
//! This crate holds the views and the host:
//!
//! - [`canvas`], `panels`, [`analysis`]: views — each reads the model ([`view::Model`] or its
//!   context) and its own state, and returns [`view::Intent`]s;
//! - [`app`]: [`VapApp`], the state and the host adapters, where intents are applied; it imports
//!   no view. [`frame`]: one frame, the one module that calls every view;
//! - [`view`], [`viewport`], [`style`]: leaves the views and the app share;
//! - [`draw`]: draw mode, a stroke on the canvas as a demonstration;
//! - [`figure`]: the canvas and the plots as SVG and PNG;
//! - [`fonts`]: the bundled fonts (egui's defaults cut to what the UI shows);
//! - [`format`](mod@format), [`kappa`]: leaves — number formatting, the κ-coloured curve and its scale.

pub mod analysis;
pub mod app;
pub mod canvas;
pub mod draw;
pub mod figure;
pub mod fonts;
pub mod format;
pub mod frame;
pub mod kappa;
mod panels;
mod platform;
pub mod plots;
pub mod probe;
pub mod style;
pub mod view;
pub mod viewport;
pub use vap_editor::{derived, document, export, gallery, share};
#[cfg(target_arch = "wasm32")]
pub mod web;

pub use app::VapApp;

#[cfg(test)]
mod tests {
    /// Every character in the UI's string literals must be in the bundled fonts
    /// ([`crate::fonts`]): a missing glyph draws as a box.
    #[test]
    fn ui_text_uses_only_bundled_glyphs() {
        let sources = [
            include_str!("app.rs"),
            include_str!("canvas.rs"),
            include_str!("panels.rs"),
            include_str!("../../vap-editor/src/document.rs"),
            include_str!("../../vap-editor/src/export.rs"),
            include_str!("draw.rs"),
            include_str!("../../vap-editor/src/gallery.rs"),
            include_str!("../../vap-editor/src/share.rs"),
            include_str!("figure.rs"),
            include_str!("analysis/mod.rs"),
            include_str!("analysis/compare.rs"),
            include_str!("analysis/curvature.rs"),
            include_str!("analysis/sets.rs"),
            include_str!("analysis/skills.rs"),
            include_str!("analysis/dims.rs"),
            include_str!("analysis/worker.rs"),
            include_str!("analysis/orbit.rs"),
            include_str!("fonts.rs"),
            // Their messages reach the status bar.
            include_str!("../../vap-core/src/error.rs"),
            include_str!("../../vap-io/src/error.rs"),
        ];
        let mut chars = Vec::new();
        for src in sources {
            for line in src.lines().filter(|l| !l.trim_start().starts_with("//")) {
                // Characters inside string literals only.
                let mut inside = false;
                for c in line.chars() {
                    if c == '"' {
                        inside = !inside;
                    } else if inside && !c.is_ascii() {
                        chars.push(c);
                    }
                }
            }
        }
        let fonts = [
            egui::FontId::proportional(14.0),
            egui::FontId::monospace(14.0),
        ];
        let mut missing: Vec<char> = Vec::new();
        let ctx = egui::Context::default();
        crate::fonts::install(&ctx);
        let mut out = ctx.run_ui(egui::RawInput::default(), |_| {});
        out.textures_delta.clear();
        out = ctx.run_ui(egui::RawInput::default(), |ui| {
            ui.fonts_mut(|f| {
                for font in &fonts {
                    missing.extend(chars.iter().copied().filter(|&c| !f.has_glyph(font, c)));
                }
            });
        });
        out.textures_delta.clear();
        missing.sort_unstable();
        missing.dedup();
        assert!(
            missing.is_empty(),
            "glyphs missing from the bundled fonts: {missing:?}"
        );
    }
}
