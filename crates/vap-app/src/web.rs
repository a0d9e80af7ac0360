//! The browser entry point and `window.vapStudio`, the page's handle on the editor.
//!
//! `index.html` loads the wasm, calls [`WebHandle::start`] and wraps the handle into
//! `window.vapStudio` (see `web/vap-studio.js`). The same API drives the browser tests and lets
//! a teaching page embed and script the editor.

use wasm_bindgen::JsCast as _;
use wasm_bindgen::prelude::*;

use crate::VapApp;
use crate::document::Command;

/// The running editor, as seen from JavaScript.
#[wasm_bindgen]
pub struct WebHandle {
    runner: eframe::WebRunner,
}

impl std::fmt::Debug for WebHandle {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("WebHandle").finish_non_exhaustive()
    }
}

#[wasm_bindgen]
impl WebHandle {
    /// Installs the panic hook and logging; call [`Self::start`] next.
    #[wasm_bindgen(constructor)]
    #[expect(clippy::new_without_default)]
    pub fn new() -> Self {
        eframe::WebLogger::init(log::LevelFilter::Info).ok();
        Self {
            runner: eframe::WebRunner::new(),
        }
    }

    /// Starts the app on the canvas. `renderer` = "gl" forces the WebGL2 fallback and
    /// "webgpu" tries WebGPU whatever the adapter; otherwise the app draws through WebGPU where
    /// the browser offers a hardware adapter, else through WebGL2 (egui_glow). A *fallback*
    /// adapter (the browser's software WebGPU, e.g. headless Chromium's SwiftShader, which may
    /// never present a frame) counts as none. Should WebGPU fail to start after all, a fresh
    /// canvas takes the old one's place (a canvas keeps the first kind of context it gave out)
    /// and WebGL2 draws on it.
    #[wasm_bindgen]
    pub async fn start(
        &self,
        canvas: web_sys::HtmlCanvasElement,
        renderer: Option<String>,
    ) -> Result<(), JsValue> {
        vap_editor::set_clock(|| {
            web_sys::window()
                .and_then(|w| w.performance())
                .map_or(0.0, |p| p.now() / 1000.0)
        });
        let webgpu = match renderer.as_deref() {
            Some("gl") => false,
            Some("webgpu") => true,
            _ => hardware_webgpu_adapter().await,
        };
        if webgpu {
            let fresh = canvas
                .clone_node()?
                .dyn_into::<web_sys::HtmlCanvasElement>()?;
            match self
                .start_with(canvas.clone(), eframe::Renderer::Wgpu)
                .await
            {
                Ok(()) => return Ok(()),
                Err(err) => {
                    log::warn!("WebGPU did not start ({err:?}); drawing with WebGL2 instead");
                    canvas.replace_with_with_node_1(&fresh)?;
                    return self.start_with(fresh, eframe::Renderer::Glow).await;
                }
            }
        }
        self.start_with(canvas, eframe::Renderer::Glow).await
    }

    async fn start_with(
        &self,
        canvas: web_sys::HtmlCanvasElement,
        renderer: eframe::Renderer,
    ) -> Result<(), JsValue> {
        let options = eframe::WebOptions {
            renderer,
            ..Default::default()
        };
        self.runner
            .start(
                canvas,
                options,
                Box::new(|cc| Ok(Box::new(VapApp::new(cc)))),
            )
            .await?;
        let runner = self.runner.clone();
        crate::analysis::worker::pump::set_access(Box::new(move |f| {
            runner
                .app_mut::<VapApp>()
                .map(|mut app| f(&mut *app))
                .is_some()
        }));
        Ok(())
    }

    fn with_app<R>(&self, f: impl FnOnce(&mut VapApp) -> R) -> Option<R> {
        self.runner.app_mut::<VapApp>().map(|mut app| f(&mut app))
    }

    fn repaint(&self) {
        self.with_app(|a| a.request_repaint());
    }

    /// True once the first frame has been drawn.
    #[wasm_bindgen(getter)]
    pub fn ready(&self) -> bool {
        self.with_app(|a| a.ready).unwrap_or(false)
    }

    /// The wgpu backend in use: "BrowserWebGpu" or "Gl" (WebGL2).
    #[wasm_bindgen]
    pub fn backend(&self) -> Option<String> {
        self.with_app(|a| a.backend.clone()).flatten()
    }

    /// Loads a file given as text; returns the error message, or `None` on success.
    #[wasm_bindgen(js_name = loadText)]
    pub fn load_text(&self, file_name: &str, text: &str) -> Option<String> {
        self.load_bytes(file_name, text.as_bytes())
    }

    /// Loads a file given as bytes; returns the error message, or `None` on success.
    #[wasm_bindgen(js_name = loadBytes)]
    pub fn load_bytes(&self, file_name: &str, bytes: &[u8]) -> Option<String> {
        let r = self
            .with_app(|a| a.open_bytes(file_name, bytes).err())
            .unwrap_or_else(|| Some("the editor is not running".into()));
        self.repaint();
        r
    }

    /// The current state as a VAP document (JSON text).
    #[wasm_bindgen]
    pub fn document(&self) -> Result<String, String> {
        self.with_app(|a| a.export_json())
            .unwrap_or_else(|| Err("the editor is not running".into()))
    }

    /// Same as [`Self::document`]: what Export would save.
    #[wasm_bindgen(js_name = exportJson)]
    pub fn export_json(&self) -> Result<String, String> {
        self.document()
    }

    /// What Export trajectory (CSV) saves: `t`, each dim, `<dim>_vel`, `<dim>_acc`.
    #[wasm_bindgen(js_name = exportTrajectoryCsv)]
    pub fn export_trajectory_csv(&self) -> Result<String, String> {
        self.with_app(|a| a.export_trajectory_csv())
            .unwrap_or_else(|| Err("the editor is not running".into()))
    }

    /// Sets the order n; returns the error message, or `None`.
    #[wasm_bindgen(js_name = setOrder)]
    pub fn set_order(&self, n: usize) -> Option<String> {
        self.command(Command::SetOrder(n))
    }

    /// Sets δ to a number, or to the automatic search with "auto".
    #[wasm_bindgen(js_name = setDelta)]
    // wasm-bindgen hands JS values over by value.
    #[allow(clippy::needless_pass_by_value)]
    pub fn set_delta(&self, value: JsValue) -> Option<String> {
        if value.as_string().as_deref() == Some("auto") {
            return self.command(Command::SetDeltaAuto);
        }
        match value.as_f64() {
            Some(x) => self.command(Command::SetDelta(x)),
            None => Some("setDelta takes a number or \"auto\"".into()),
        }
    }

    /// Chooses the fit, "near" or "free"; with a number, the near fit's reach limit too.
    #[wasm_bindgen(js_name = setFit)]
    pub fn set_fit(&self, name: &str, reach: Option<f64>) -> Option<String> {
        let fit = match name {
            "near" => vap_core::near::Fit::Near,
            "free" => vap_core::near::Fit::Free,
            other => return Some(format!("setFit takes \"near\" or \"free\", got {other:?}")),
        };
        if let Some(r) = reach
            && let Some(e) = self.command(Command::SetReach(r))
        {
            return Some(e);
        }
        self.command(Command::SetFit(fit))
    }

    /// Chooses the attention timing, "uniform" or "warped".
    #[wasm_bindgen(js_name = setTiming)]
    pub fn set_timing(&self, name: &str) -> Option<String> {
        let timing = match name {
            "uniform" => crate::document::TimingMode::Uniform,
            "warped" => crate::document::TimingMode::Warped,
            other => {
                return Some(format!(
                    "setTiming takes \"uniform\" or \"warped\", got {other:?}"
                ));
            }
        };
        self.command(Command::SetTiming(timing))
    }

    fn command(&self, c: Command) -> Option<String> {
        let r = self
            .with_app(|a| a.apply(c).err())
            .unwrap_or_else(|| Some("the editor is not running".into()));
        self.repaint();
        r
    }

    /// Handle centres in CSS pixels relative to the canvas, as JSON
    /// `[{"index", "x", "y", "visible"}]`, source and sink included.
    #[wasm_bindgen]
    pub fn handles(&self) -> String {
        self.with_app(|a| serde_json::to_string(&a.handles_on_screen).unwrap_or_default())
            .unwrap_or_else(|| "[]".into())
    }

    /// The 3-D view's handles as drawn last frame, in CSS pixels like [`Self::handles`].
    #[wasm_bindgen(js_name = orbitHandles)]
    pub fn orbit_handles(&self) -> String {
        self.with_app(|a| {
            serde_json::to_string(&a.analysis.orbit.handles_on_screen).unwrap_or_default()
        })
        .unwrap_or_else(|| "[]".into())
    }

    /// Times vap-core's bench workload in this build ([`crate::probe`]) as JSON
    /// `{"fixed_delta_ms", "auto_delta_ms", "reps"}`, or `{"error"}`.
    #[wasm_bindgen(js_name = speedProbe)]
    pub fn speed_probe(&self, reps: usize) -> String {
        match crate::probe::speed_probe(reps) {
            Ok(p) => serde_json::to_string(&p).unwrap_or_default(),
            Err(e) => serde_json::json!({ "error": e }).to_string(),
        }
    }

    /// Recent (re-decode ms, frame ms) pairs as JSON, for the browser test's log.
    #[wasm_bindgen]
    pub fn timings(&self) -> String {
        self.with_app(|a| {
            serde_json::to_string(&serde_json::json!({
                "frames": a.timings,
                "fit_ms": a.derived().as_ref().map(|d| d.fit_ms),
            }))
            .unwrap_or_default()
        })
        .unwrap_or_else(|| "{}".into())
    }

    // ----- teaching and sharing -----

    /// The share link of the current view (the page's address, the document after `#`).
    #[wasm_bindgen(js_name = shareLink)]
    pub fn share_link(&self) -> Result<String, String> {
        self.with_app(|a| a.share_link())
            .unwrap_or_else(|| Err("the editor is not running".into()))
    }

    /// Presses "Copy link": the link goes to the clipboard at the next frame and shows in the
    /// link window; returns the link (or why there is none).
    #[wasm_bindgen(js_name = copyLink)]
    pub fn copy_link(&self) -> Result<String, String> {
        let r = self
            .with_app(|a| {
                a.copy_link();
                a.last_link.clone().ok_or_else(|| {
                    a.status
                        .as_ref()
                        .map_or_else(String::new, |s| s.text.clone())
                })
            })
            .unwrap_or_else(|| Err("the editor is not running".into()));
        self.repaint();
        r
    }

    /// Opens a share link (a whole URL or its fragment); returns the error message, or `None`.
    #[wasm_bindgen(js_name = openLink)]
    pub fn open_link(&self, link: &str) -> Option<String> {
        let r = self
            .with_app(|a| a.open_link(link).err())
            .unwrap_or_else(|| Some("the editor is not running".into()));
        self.repaint();
        r
    }

    /// The gallery as JSON `[{"name", "title", "text"}]`.
    #[wasm_bindgen]
    pub fn gallery(&self) -> String {
        let list: Vec<_> = crate::gallery::GALLERY
            .iter()
            .map(|e| serde_json::json!({ "name": e.name, "title": e.title, "text": e.text }))
            .collect();
        serde_json::to_string(&list).unwrap_or_default()
    }

    /// Opens the bundled example `name`; returns the error message, or `None`.
    #[wasm_bindgen(js_name = openExample)]
    pub fn open_example(&self, name: &str) -> Option<String> {
        let r = self
            .with_app(|a| a.open_example(name).err())
            .unwrap_or_else(|| Some("the editor is not running".into()));
        self.repaint();
        r
    }

    /// The file being opened (a picked or dropped one), or `None`: JSON
    /// `{status, slices, longest_slice_ms}` — what the status bar says, and the slices of a
    /// table's rows parsed so far, one per frame.
    #[wasm_bindgen]
    pub fn opening(&self) -> Option<String> {
        self.with_app(|a| {
            a.opening.front().map(|o| {
                serde_json::json!({
                    "status": o.describe(),
                    "slices": o.slices,
                    "longest_slice_ms": o.longest_slice_ms,
                })
                .to_string()
            })
        })
        .flatten()
    }

    /// Presses the status bar's Cancel: the files being opened are dropped, the document stays.
    #[wasm_bindgen(js_name = cancelOpening)]
    pub fn cancel_opening(&self) {
        self.with_app(VapApp::cancel_opening);
        self.repaint();
    }

    /// Number of samples of the current demonstration.
    #[wasm_bindgen(js_name = demoLength)]
    pub fn demo_length(&self) -> usize {
        self.with_app(|a| a.doc().demo.t.len()).unwrap_or(0)
    }

    /// Turns draw mode on or off.
    #[wasm_bindgen(js_name = setDrawMode)]
    pub fn set_draw_mode(&self, on: bool) {
        self.with_app(|a| {
            a.draw_mode = on;
            if !on {
                a.stroke = None;
            }
        });
        self.repaint();
    }

    /// Whether draw mode is on.
    #[wasm_bindgen(js_name = drawMode)]
    pub fn draw_mode(&self) -> bool {
        self.with_app(|a| a.draw_mode).unwrap_or(false)
    }

    /// Shows or hides a window ("gallery", "link"); returns the error message, or `None`.
    #[wasm_bindgen(js_name = showWindow)]
    pub fn show_window(&self, name: &str, open: bool) -> Option<String> {
        let r = self.with_app(|a| match name {
            "gallery" => {
                a.gallery_open = open;
                None
            }
            "link" => {
                a.link_open = open;
                None
            }
            other => Some(format!("unknown window {other:?}: gallery or link")),
        });
        self.repaint();
        r.unwrap_or_else(|| Some("the editor is not running".into()))
    }

    /// The labels overlay on or off.
    #[wasm_bindgen(js_name = setLabels)]
    pub fn set_labels(&self, on: bool) {
        self.with_app(|a| a.set_labels(on));
        self.repaint();
    }

    /// The canvas area in CSS pixels relative to the page's canvas element, as JSON
    /// `{"x", "y", "width", "height"}`.
    #[wasm_bindgen(js_name = canvasRect)]
    pub fn canvas_rect(&self) -> String {
        self.with_app(|a| {
            let r = a.canvas.rect;
            serde_json::json!({ "x": r.min.x, "y": r.min.y, "width": r.width(), "height": r.height() })
                .to_string()
        })
        .unwrap_or_else(|| "{}".into())
    }

    /// The status bar's message, if any.
    #[wasm_bindgen]
    pub fn status(&self) -> Option<String> {
        self.with_app(|a| a.status.as_ref().map(|s| s.text.clone()))
            .flatten()
    }

    /// Sets the theme: "system", "light" or "dark"; returns the error message, or `None`.
    #[wasm_bindgen(js_name = setTheme)]
    pub fn set_theme(&self, name: &str) -> Option<String> {
        let theme = match name {
            "system" => crate::app::Theme::System,
            "light" => crate::app::Theme::Light,
            "dark" => crate::app::Theme::Dark,
            other => return Some(format!("unknown theme {other:?}: system, light or dark")),
        };
        let r = self
            .with_app(|a| {
                let ctx = a.egui_ctx()?;
                let prefs = crate::app::Prefs { theme, ..a.prefs };
                a.set_prefs(&ctx, prefs);
                Some(())
            })
            .flatten();
        self.repaint();
        r.is_none().then(|| "the editor is not running".into())
    }

    /// A figure as SVG text: "canvas", "basis" or "error".
    #[wasm_bindgen(js_name = exportSvg)]
    pub fn export_svg(&self, figure: &str) -> Result<String, String> {
        let figure = crate::app::Figure::from_name(figure)
            .ok_or_else(|| format!("unknown figure {figure:?}: canvas, basis or error"))?;
        self.with_app(|a| a.figure_svg(figure))
            .unwrap_or_else(|| Err("the editor is not running".into()))
    }

    /// Asks for a PNG of "canvas" or "plots" (taken from the next frame); fetch it with
    /// [`Self::take_png`]. With `save`, it is also offered as a download.
    #[wasm_bindgen(js_name = requestPng)]
    pub fn request_png(&self, figure: &str, save: bool) -> Option<String> {
        let Some(figure) = crate::app::Figure::from_name(figure) else {
            return Some(format!("unknown figure {figure:?}: canvas or plots"));
        };
        let r = self.with_app(|a| a.request_png(figure, save));
        self.repaint();
        r.is_none().then(|| "the editor is not running".into())
    }

    /// The PNG asked for by [`Self::request_png`], once it is there.
    #[wasm_bindgen(js_name = takePng)]
    pub fn take_png(&self) -> Option<Vec<u8>> {
        self.with_app(|a| a.last_png.take()).flatten()
    }

    /// Whether the app panicked (the page then shows the message).
    #[wasm_bindgen(js_name = hasPanicked)]
    pub fn has_panicked(&self) -> bool {
        self.runner.has_panicked()
    }

    /// Test hook: the next frame panics (the browser test checks the message the page shows and
    /// that the autosaved document survives the reload).
    #[wasm_bindgen(js_name = debugPanic)]
    pub fn debug_panic(&self) {
        self.with_app(|a| a.panic_requested = true);
        self.repaint();
    }

    /// The panic message, if any.
    #[wasm_bindgen(js_name = panicMessage)]
    pub fn panic_message(&self) -> Option<String> {
        self.runner.panic_summary().map(|s| s.message())
    }

    /// Stops the app.
    #[wasm_bindgen]
    pub fn destroy(&self) {
        self.runner.destroy();
    }
}

// ----- analysis: test and scripting hooks -----

#[wasm_bindgen]
impl WebHandle {
    /// Replaces the demonstration set by these files (names and texts, in the same order);
    /// returns the error message, or `None`.
    #[wasm_bindgen(js_name = loadSet)]
    pub fn load_set(&self, names: Vec<String>, texts: Vec<String>) -> Option<String> {
        if names.len() != texts.len() {
            return Some(format!(
                "loadSet: {} file names but {} texts; give one text per name",
                names.len(),
                texts.len()
            ));
        }
        let files: Vec<(String, Vec<u8>)> = names
            .into_iter()
            .zip(texts)
            .map(|(n, t)| (n, t.into_bytes()))
            .collect();
        let r = self
            .with_app(|a| a.analysis.set.load_files(&files).err())
            .unwrap_or_else(|| Some("the editor is not running".into()));
        self.repaint();
        r
    }

    /// Opens or closes an analysis window: "compare", "curvature", "set", "skills", "dims" or
    /// "orbit".
    #[wasm_bindgen(js_name = showAnalysis)]
    pub fn show_analysis(&self, window: &str, open: bool) -> Option<String> {
        let r = self
            .with_app(|a| a.analysis.set_open(window, open).err())
            .unwrap_or_else(|| Some("the editor is not running".into()));
        self.repaint();
        r
    }

    /// Clones the set and starts the optimisation with this iteration budget (it then runs in
    /// time slices between frames); returns the error message, or `None`.
    #[wasm_bindgen(js_name = startOptimize)]
    pub fn start_optimize(&self, iterations: usize) -> Option<String> {
        let r = self
            .with_app(|a| {
                a.analysis.set.iterations = iterations.max(1);
                let err = a.analysis.set.start_optimize().err();
                if a.analysis.set.is_running() {
                    crate::analysis::worker::pump::ensure_running();
                }
                err
            })
            .unwrap_or_else(|| Some("the editor is not running".into()));
        self.repaint();
        r
    }

    /// The optimisation's state as JSON: `{"running", "done", "budget", "slices",
    /// "prepare_ms", "result": {"iterations", "slices", "busy_ms", "wall_ms", "stop",
    /// "max_kappa": [demos, optimised], "energy": [demos, optimised], "recons": [start,
    /// optimised]} | null}`.
    #[wasm_bindgen(js_name = optimizeStatus)]
    pub fn optimize_status(&self) -> String {
        self.with_app(|a| {
            let set = &a.analysis.set;
            let result = set.outcome.as_ref().map(|o| {
                let opt = &o.optimized;
                serde_json::json!({
                    "iterations": o.iterations,
                    "slices": o.slices,
                    "busy_ms": o.busy_ms,
                    "wall_ms": o.wall_ms,
                    "stop": o.stop,
                    "max_kappa": opt.max_curvature.map(|k| [k.demos_mean, k.optimized]),
                    "energy": [opt.energy.demos_mean, opt.energy.optimized],
                    "recons": [o.start.recons, opt.recons],
                })
            });
            serde_json::json!({
                "members": set.members.len(),
                "running": set.is_running(),
                "done": set.job.as_ref().map_or(0, |j| j.done()),
                "budget": set.iterations,
                "slices": set.job.as_ref().map_or(0, |j| j.slices),
                "prepare_ms": set.prepared.as_ref().map(|p| p.prepare_ms),
                "frames_drawn": a.frames_drawn(),
                "result": result,
            })
            .to_string()
        })
        .unwrap_or_else(|| "{}".into())
    }

    /// The Compare window's errors for the current document, as JSON
    /// `{"nbernstein": {l2, rmse, max} | {"error"}, "bernstein": …, "dmp": …, "weights"}`.
    #[wasm_bindgen]
    pub fn compare(&self) -> String {
        self.with_app(|a| match crate::analysis::compare::compute_fits(a.doc()) {
            Ok(f) => {
                let e = |k: usize| match &f.fits[k].error {
                    Ok(e) => serde_json::json!({ "l2": e.l2, "rmse": e.rmse, "max": e.max }),
                    Err(msg) => serde_json::json!({ "error": msg }),
                };
                serde_json::json!({
                    "nbernstein": e(0), "bernstein": e(1), "dmp": e(2), "weights": f.weights,
                    "compute_ms": f.compute_ms,
                })
                .to_string()
            }
            Err(msg) => serde_json::json!({ "error": msg }).to_string(),
        })
        .unwrap_or_else(|| "{}".into())
    }
}

/// Whether `navigator.gpu.requestAdapter()` gives an adapter that is not a fallback (software)
/// one, without touching any canvas.
async fn hardware_webgpu_adapter() -> bool {
    let Some(window) = web_sys::window() else {
        return false;
    };
    let gpu = js_sys::Reflect::get(&window.navigator(), &JsValue::from_str("gpu"))
        .unwrap_or(JsValue::UNDEFINED);
    if gpu.is_undefined() || gpu.is_null() {
        return false;
    }
    let Ok(request) = js_sys::Reflect::get(&gpu, &JsValue::from_str("requestAdapter")) else {
        return false;
    };
    let Ok(request) = request.dyn_into::<js_sys::Function>() else {
        return false;
    };
    let Ok(promise) = request.call0(&gpu) else {
        return false;
    };
    let Ok(promise) = promise.dyn_into::<js_sys::Promise>() else {
        return false;
    };
    let adapter = match wasm_bindgen_futures::JsFuture::from(promise).await {
        Ok(adapter) if !adapter.is_null() && !adapter.is_undefined() => adapter,
        _ => return false,
    };
    // `adapter.info.isFallbackAdapter` (current), or `adapter.isFallbackAdapter` (older).
    let flag = |obj: &JsValue| {
        js_sys::Reflect::get(obj, &JsValue::from_str("isFallbackAdapter"))
            .ok()
            .and_then(|v| v.as_bool())
    };
    let info =
        js_sys::Reflect::get(&adapter, &JsValue::from_str("info")).unwrap_or(JsValue::UNDEFINED);
    let fallback = flag(&info).or_else(|| flag(&adapter)).unwrap_or(false);
    if fallback {
        log::info!("the browser's WebGPU adapter is a software fallback: drawing with WebGL2");
    }
    !fallback
}

impl crate::analysis::worker::pump::Host for VapApp {
    fn set(&mut self) -> &mut vap_editor::set::SetState {
        &mut self.analysis.set
    }

    fn apply(&mut self, intents: crate::view::Intents) {
        self.apply_intents(intents, None);
    }

    fn repaint(&self) {
        self.request_repaint();
    }
}
