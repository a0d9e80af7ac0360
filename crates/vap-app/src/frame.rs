//! One frame of the editor: the host's inputs (files, screenshots, shortcuts), then every view
//! in its place — the top bar, the status bar, the controls, the basis panel, the analysis
//! windows, the canvas, the gallery and link windows — and the autosave. The only module that
//! knows every view: the app's state (`app`) knows none of them, so no view and the app import
//! each other.

use crate::app::{PREFS_KEY, VapApp, store_json};
use crate::derived::now_secs;
use crate::panels::PanelsCtx;
use crate::view::{Intents, Model};

impl VapApp {
    /// One frame of the whole UI (used by eframe and by the headless tests).
    pub fn frame_ui(&mut self, ui: &mut egui::Ui) {
        let ctx = ui.ctx().clone();
        if !self.fonts_installed {
            // Hosts that did not go through `new` (the headless tests) get them here.
            crate::fonts::install(&ctx);
            self.fonts_installed = true;
        }
        self.dark = ui.visuals().dark_mode;
        self.poll_files(&ctx);
        self.poll_screenshots(&ctx);
        self.shortcuts(&ctx);
        crate::plots::begin_frame(&ctx);
        let start = now_secs();
        self.panel(ui, crate::panels::top_bar_ui);
        self.panel(ui, crate::panels::status_bar_ui);
        self.panel(ui, crate::panels::controls_ui);
        self.free_rect = ui.available_rect_before_wrap();
        self.panel(ui, crate::panels::basis_panel_ui);
        let model = Model {
            editor: &self.editor,
            free_rect: self.free_rect,
            file_demos: self
                .choice
                .as_ref()
                .map(|c| (c.file.as_str(), c.demos.as_slice())),
        };
        let intents = crate::analysis::frame_ui(&mut self.analysis, &model, ui);
        self.apply_intents(intents, Some(ui.ctx()));
        let intents = egui::CentralPanel::no_frame()
            .show(ui, |ui| {
                let ctx = crate::canvas::CanvasCtx {
                    editor: &self.editor,
                    canvas: &mut self.canvas,
                    draw_mode: self.draw_mode,
                    stroke: &mut self.stroke,
                    colour_by_kappa: self.analysis.colour_by_kappa,
                    kappa: &self.analysis.curvature,
                    labels: self.prefs.labels,
                    canvas_scene: &mut self.canvas_scene,
                    handles_on_screen: &mut self.handles_on_screen,
                };
                crate::canvas::canvas_ui(ctx, ui)
            })
            .inner;
        self.apply_intents(intents, Some(ui.ctx()));
        self.panel(ui, crate::panels::gallery_ui);
        self.panel(ui, crate::panels::link_ui);
        self.flush_requests(&ctx);
        let frame_ms = (now_secs() - start) * 1000.0;
        if let Some(d) = &self.editor.derived() {
            self.timings.push((d.decode_ms, frame_ms));
            if self.timings.len() > 240 {
                self.timings.remove(0);
            }
        }
        self.ready = true;
    }

    /// Draws one panel with what it reads and keeps, then applies what it asked for.
    fn panel(
        &mut self,
        ui: &mut egui::Ui,
        view: impl FnOnce(&mut PanelsCtx<'_>, &mut Intents, &mut egui::Ui),
    ) {
        let mut out = Intents::default();
        let mut ctx = PanelsCtx {
            editor: &self.editor,
            controls_open: &mut self.controls_open,
            gallery_open: &mut self.gallery_open,
            link_open: &mut self.link_open,
            link_input: &mut self.link_input,
            draw_mode: &mut self.draw_mode,
            stroke: &mut self.stroke,
            analysis: &mut self.analysis,
            prefs: self.prefs,
            highlight: self.canvas.hovered.or(self.canvas.selected),
            handles_on_screen: &self.handles_on_screen,
            free_rect: self.free_rect,
            plots_rect: &mut self.plots_rect,
            status: &self.status,
            opening: &self.opening,
            choice: &self.choice,
            jigsaws: &self.jigsaws,
            last_link: &self.last_link,
        };
        view(&mut ctx, &mut out, ui);
        self.apply_intents(out, Some(ui.ctx()));
    }
}

impl eframe::App for VapApp {
    fn ui(&mut self, ui: &mut egui::Ui, frame: &mut eframe::Frame) {
        assert!(
            !self.panic_requested,
            "debugPanic(): a panic the page asked for, to test the panic message"
        );
        self.frame_ui(ui);
        // Autosave every committed change at once, not only every 30 s: a reload mid-drag must
        // keep the work.
        let doc_dirty = self.take_dirty();
        let prefs_dirty = std::mem::take(&mut self.prefs_dirty);
        if (doc_dirty || prefs_dirty)
            && let Some(storage) = frame.storage_mut()
        {
            if doc_dirty {
                self.autosave(storage);
            }
            if prefs_dirty {
                store_json(storage, PREFS_KEY, &self.prefs);
            }
            storage.flush();
        }
    }

    fn save(&mut self, storage: &mut dyn eframe::Storage) {
        self.autosave(storage);
        store_json(storage, PREFS_KEY, &self.prefs);
    }

    fn auto_save_interval(&self) -> std::time::Duration {
        std::time::Duration::from_secs(5)
    }

    fn persist_egui_memory(&self) -> bool {
        false
    }

    #[cfg(target_arch = "wasm32")]
    fn as_any_mut(&mut self) -> Option<&mut dyn std::any::Any> {
        Some(&mut *self)
    }
}
