//! The app: document + history + derived cache, and the frame function that lays out the views.

use std::sync::{Arc, mpsc};

use egui::{Key, KeyboardShortcut, Modifiers};
use serde::{Deserialize, Serialize};
use vap_core::Demonstration;
use vap_io::{JigsawsSelection, LoadHints, Loaded};

use crate::canvas::{CanvasState, HandleOnScreen};
use crate::derived::{Derived, now_secs};
use crate::document::{Command, DemoData, Document, Family};
use crate::figure::{PlotColors, Scene, Series};
use crate::gallery::GALLERY;
use crate::{draw, export, figure, share};

/// The storage key of the autosaved document (everything but its samples: [`Autosave`]).
pub const AUTOSAVE_KEY: &str = "vap-studio-document";

/// The storage key of the autosaved demonstration (its samples), written only when it changes.
pub const AUTOSAVE_DEMO_KEY: &str = "vap-studio-demonstration";

/// Browsers keep about 5 million characters per site; a demonstration whose packed text is
/// larger than this is not autosaved (the user is told to export instead), so the edits' key
/// always fits. Packed (deflated JSON), 100 000 samples of 3 dims take about 2 million.
pub const MAX_AUTOSAVED_DEMO_CHARS: usize = 4_000_000;

/// The autosaved samples: base64 of the deflated JSON (numbers as text compress about 2.5×).
fn pack(json: &str) -> String {
    use base64::Engine as _;
    use std::io::Write as _;
    let mut z = flate2::write::DeflateEncoder::new(Vec::new(), flate2::Compression::fast());
    // Writing into a Vec cannot fail.
    let _ = z.write_all(json.as_bytes());
    let bytes = z.finish().unwrap_or_default();
    base64::engine::general_purpose::STANDARD_NO_PAD.encode(bytes)
}

/// [`pack`] undone; `None` for text that is not packed samples (at most 1 GiB inflated).
fn unpack(text: &str) -> Option<String> {
    use base64::Engine as _;
    use std::io::Read as _;
    let bytes = base64::engine::general_purpose::STANDARD_NO_PAD
        .decode(text)
        .ok()?;
    let mut json = String::new();
    flate2::read::DeflateDecoder::new(bytes.as_slice())
        .take(1 << 30)
        .read_to_string(&mut json)
        .ok()?;
    Some(json)
}

/// What [`AUTOSAVE_KEY`] holds: the document with its samples left out, and a fingerprint of
/// the samples stored under [`AUTOSAVE_DEMO_KEY`]. A drag frame then writes a few hundred
/// bytes, not the whole recording (100 000 samples are ~4 MB of JSON).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Autosave {
    /// [`crate::analysis::demo_fingerprint`] of the demonstration.
    pub demo: u64,
    /// The document; its `demo` is empty.
    pub doc: Document,
}

impl Autosave {
    /// Writes `doc`; the samples only if they are not `saved_demo` (the ones written last).
    /// Returns the samples now stored, or an error message when they are too large to keep.
    pub fn store(
        storage: &mut dyn eframe::Storage,
        doc: &Document,
        saved_demo: Option<&Arc<DemoData>>,
    ) -> Result<Arc<DemoData>, String> {
        if !saved_demo.is_some_and(|d| Arc::ptr_eq(d, &doc.demo)) {
            let json = serde_json::to_string(&*doc.demo).map_err(|e| e.to_string())?;
            let text = pack(&json);
            if text.len() > MAX_AUTOSAVED_DEMO_CHARS {
                storage.remove_string(AUTOSAVE_DEMO_KEY);
                storage.remove_string(AUTOSAVE_KEY);
                return Err(format!(
                    "This demonstration ({} samples, {:.1} MB packed) is too large for the \
                     browser's autosave: export the document (Export JSON) to keep your edits.",
                    doc.demo.t.len(),
                    text.len() as f64 / 1e6
                ));
            }
            storage.set_string(AUTOSAVE_DEMO_KEY, text);
        }
        let empty = DemoData {
            name: String::new(),
            dims: Vec::new(),
            t: Vec::new(),
            positions: Vec::new(),
        };
        let edits = Self {
            demo: crate::analysis::demo_fingerprint(&doc.demo),
            doc: Document {
                demo: Arc::new(empty),
                ..doc.clone()
            },
        };
        store_json(storage, AUTOSAVE_KEY, &edits);
        Ok(doc.demo.clone())
    }

    /// The autosaved document, if both parts are there and belong together.
    pub fn load(storage: &dyn eframe::Storage) -> Option<Document> {
        let edits = load_json::<Self>(storage, AUTOSAVE_KEY)?;
        let demo: DemoData = storage
            .get_string(AUTOSAVE_DEMO_KEY)
            .and_then(|packed| unpack(&packed))
            .and_then(|json| serde_json::from_str(&json).ok())?;
        if crate::analysis::demo_fingerprint(&demo) != edits.demo {
            log::warn!("the autosaved edits belong to another demonstration; starting afresh");
            return None;
        }
        Some(Document {
            demo: Arc::new(demo),
            ..edits.doc
        })
    }
}

/// The longest file name the editor keeps, in characters.
pub const MAX_NAME_CHARS: usize = 120;
/// The longest status message, in characters.
pub const MAX_STATUS_CHARS: usize = 600;

/// At most `max` characters of `text` (`max` ≥ 3): its start and its end around an ellipsis.
/// Names and messages from outside can be of any length, and egui lays out every character of
/// a label each frame.
pub fn shortened(text: &str, max: usize) -> String {
    let count = text.chars().count();
    if count <= max {
        return text.to_string();
    }
    let tail = max / 3;
    let head = max.saturating_sub(tail + 1);
    let start: String = text.chars().take(head).collect();
    let end: String = text.chars().skip(count - tail).collect();
    format!("{start}…{end}")
}

/// The storage key of the preferences (theme, labels).
pub const PREFS_KEY: &str = "vap-studio-prefs";

/// Stores `value` as JSON (exact for every f64: serde_json's float_roundtrip). JSON rather
/// than eframe's RON helpers: the web build then needs no RON code (about 460 KB of wasm).
pub fn store_json<T: Serialize>(storage: &mut dyn eframe::Storage, key: &str, value: &T) {
    match serde_json::to_string(value) {
        Ok(text) => storage.set_string(key, text),
        Err(e) => log::warn!("could not autosave {key}: {e}"),
    }
}

/// The value stored under `key` by [`store_json`], if it is there and reads.
pub fn load_json<T: serde::de::DeserializeOwned>(
    storage: &dyn eframe::Storage,
    key: &str,
) -> Option<T> {
    let text = storage.get_string(key)?;
    serde_json::from_str(&text)
        .map_err(|e| log::warn!("the autosaved {key} does not read ({e}); starting afresh"))
        .ok()
}

/// The example shown on first start (ours: generated by `vap example sharp-turn`).
pub const BUNDLED_EXAMPLE: (&str, &str) = (GALLERY[0].file, GALLERY[0].csv);

/// The bundled examples as (file name, CSV text), in gallery order (see [`crate::gallery`]).
pub const EXAMPLES: [(&str, &str); 5] = [
    BUNDLED_EXAMPLE,
    (GALLERY[1].file, GALLERY[1].csv),
    (GALLERY[2].file, GALLERY[2].csv),
    (GALLERY[3].file, GALLERY[3].csv),
    (GALLERY[4].file, GALLERY[4].csv),
];

/// The colour theme the user picked.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Theme {
    /// Follow the system (or the browser).
    #[default]
    System,
    /// Light: dark ink on white, best for printing.
    Light,
    /// Dark.
    Dark,
}

impl Theme {
    fn preference(self) -> egui::ThemePreference {
        match self {
            Self::System => egui::ThemePreference::System,
            Self::Light => egui::ThemePreference::Light,
            Self::Dark => egui::ThemePreference::Dark,
        }
    }
}

/// What the user chose once and expects to find again (autosaved with the document).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default)]
pub struct Prefs {
    /// Colour theme.
    pub theme: Theme,
    /// The labels overlay (source, sink, VAP k).
    pub labels: bool,
}

/// A figure the editor can save.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Figure {
    /// The canvas: demonstration, encoding, attention polygon, handles, legend.
    Canvas,
    /// The basis functions a_i(t).
    Basis,
    /// The error over time.
    Error,
    /// Both plots (PNG only: the panel as on screen).
    Plots,
}

impl Figure {
    /// The name used by the web API and in file names.
    pub fn name(self) -> &'static str {
        match self {
            Self::Canvas => "canvas",
            Self::Basis => "basis",
            Self::Error => "error",
            Self::Plots => "plots",
        }
    }

    /// The figure called `name`.
    pub fn from_name(name: &str) -> Option<Self> {
        [Self::Canvas, Self::Basis, Self::Error, Self::Plots]
            .into_iter()
            .find(|f| f.name() == name)
    }
}

/// A file the app saved last (for the tests and the web API).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Saved {
    /// Suggested file name.
    pub name: String,
    /// MIME type.
    pub mime: &'static str,
    /// Contents.
    pub bytes: Vec<u8>,
}

/// A message in the status bar.
#[derive(Debug, Clone, PartialEq)]
pub struct Status {
    /// The text.
    pub text: String,
    /// Errors are shown in red and stay until the next action.
    pub is_error: bool,
}

/// Several demonstrations from one file (a LASA `.mat`): the user picks one.
#[derive(Debug, Clone)]
pub struct DemoChoice {
    /// The file they came from.
    pub file: String,
    /// All of them.
    pub demos: Vec<Demonstration>,
    /// The one loaded now.
    pub current: usize,
}

/// The last JIGSAWS file, kept so the user can switch arm and group.
#[derive(Debug, Clone)]
pub struct JigsawsSource {
    /// File name.
    pub file: String,
    /// Its bytes.
    pub bytes: Vec<u8>,
    /// The current selection.
    pub selection: JigsawsSelection,
}

/// The VAP Studio editor: one type for the native binary, the web entry point and the tests.
pub struct VapApp {
    /// What the user made.
    pub doc: Document,
    undo: Vec<Document>,
    redo: Vec<Document>,
    last_command: Option<Command>,
    /// Continuing gesture: the next command of the same kind joins the current undo step.
    gesture_open: bool,
    /// What the views draw (kept in sync with `doc`).
    pub derived: Option<Derived>,
    /// Status bar message.
    pub status: Option<Status>,
    /// Canvas view (pan/zoom, hover, drag).
    pub canvas: CanvasState,
    /// Demo choice for multi-demo files.
    pub choice: Option<DemoChoice>,
    /// JIGSAWS arm/group choice.
    pub jigsaws: Option<JigsawsSource>,
    /// Files picked or dropped, delivered asynchronously (web file picker).
    file_rx: mpsc::Receiver<(String, Vec<u8>)>,
    file_tx: mpsc::Sender<(String, Vec<u8>)>,
    /// Where handles were drawn last frame (screen points), for tests and the browser API.
    pub handles_on_screen: Vec<HandleOnScreen>,
    /// Whether a frame has been drawn.
    pub ready: bool,
    /// The document changed since the last autosave.
    dirty: bool,
    /// Re-encode / re-decode timings of the last few frames (ms), for the browser log.
    pub timings: Vec<(f64, f64)>,
    /// Show the labels overlay.
    pub show_labels: bool,
    /// What the frame is drawn with: the wgpu backend ("BrowserWebGpu", "Vulkan" …), or "Gl" for
    /// WebGL2 (egui_glow in the browser, wgpu's GL backend natively).
    pub backend: Option<String>,
    ctx: Option<egui::Context>,
    /// Draw mode: a stroke on the canvas becomes the demonstration.
    pub draw_mode: bool,
    /// The stroke being drawn.
    pub stroke: Option<draw::Stroke>,
    /// What the canvas drew last frame (for the SVG figure).
    pub canvas_scene: Scene,
    /// Where the plots panel was last frame (for its PNG).
    pub plots_rect: egui::Rect,
    /// Whether the last frame was dark (figures follow the theme).
    pub dark: bool,
    /// The gallery window is open.
    pub gallery_open: bool,
    /// The link window is open.
    pub link_open: bool,
    /// The text in the link window's "open a link" field.
    pub link_input: String,
    /// The last link made by "Copy link".
    pub last_link: Option<String>,
    /// Theme and overlay.
    pub prefs: Prefs,
    prefs_dirty: bool,
    /// The samples autosaved last (they are rewritten only when the document's differ).
    autosaved_demo: Option<Arc<DemoData>>,
    /// Samples found too large to autosave (not tried again).
    too_large_to_autosave: Option<Arc<DemoData>>,
    /// Save files through the platform (a dialog natively, a download in the browser); the
    /// tests turn it off and read [`Self::last_saved`].
    pub offer_downloads: bool,
    /// Set by the page's `debugPanic()` test hook: the next frame panics, so the browser test
    /// can check the panic message and that the autosaved work survives.
    pub panic_requested: bool,
    /// The file saved last.
    pub last_saved: Option<Saved>,
    /// The last PNG made from a screenshot.
    pub last_png: Option<Vec<u8>>,
    /// The PNG waiting for its screenshot: which figure, and whether to save it.
    pending_png: Option<(Figure, bool)>,
    /// A PNG asked for, to request at the next frame.
    png_request: Option<(Figure, bool)>,
    /// Text to put on the clipboard at the next frame.
    clipboard_pending: Option<String>,
    shot_tx: mpsc::Sender<Arc<egui::ColorImage>>,
    shot_rx: mpsc::Receiver<Arc<egui::ColorImage>>,
    /// Analysis windows and their caches (issue 6; outside the undo document).
    pub analysis: crate::analysis::Analysis,
    /// Whether [`crate::fonts`] is installed in the context.
    fonts_installed: bool,
}

impl std::fmt::Debug for VapApp {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("VapApp")
            .field("doc", &self.doc.demo.name)
            .field("undo", &self.undo.len())
            .field("redo", &self.redo.len())
            .finish_non_exhaustive()
    }
}

impl VapApp {
    /// The app, restoring the autosaved document if there is a valid one, else the example.
    pub fn new(cc: &eframe::CreationContext<'_>) -> Self {
        let restored = cc
            .storage
            .and_then(Autosave::load)
            .filter(|doc| doc.demo.to_demo().is_ok());
        let prefs = cc
            .storage
            .and_then(|s| load_json::<Prefs>(s, PREFS_KEY))
            .unwrap_or_default();
        let mut app = Self::with_document(restored);
        crate::fonts::install(&cc.egui_ctx);
        app.fonts_installed = true;
        app.set_prefs(&cc.egui_ctx, prefs);
        app.prefs_dirty = false;
        app.ctx = Some(cc.egui_ctx.clone());
        app.backend = cc
            .wgpu_render_state
            .as_ref()
            .map(|rs| format!("{:?}", rs.adapter.get_info().backend));
        // The web build's WebGL2 fallback draws through egui_glow, not wgpu.
        #[cfg(target_arch = "wasm32")]
        if app.backend.is_none() && cc.gl.is_some() {
            app.backend = Some("Gl".into());
        }
        if let Some(backend) = &app.backend {
            log::info!("VAP Studio renders with wgpu backend {backend}");
        }
        app
    }

    /// The egui context of the running app (none in the headless tests).
    pub fn egui_ctx(&self) -> Option<egui::Context> {
        self.ctx.clone()
    }

    /// Asks for a new frame (after a change from outside the UI, e.g. JavaScript).
    pub fn request_repaint(&self) {
        if let Some(ctx) = &self.ctx {
            ctx.request_repaint();
        }
    }

    /// The app with a given document (or the bundled example when `None`); for tests.
    pub fn with_document(doc: Option<Document>) -> Self {
        let (doc, status) = match doc {
            Some(doc) => (
                doc,
                Some(Status {
                    text: "Restored your last session.".into(),
                    is_error: false,
                }),
            ),
            None => (Self::example_document(0), None),
        };
        let (file_tx, file_rx) = mpsc::channel();
        let (shot_tx, shot_rx) = mpsc::channel();
        let mut app = Self {
            doc,
            undo: Vec::new(),
            redo: Vec::new(),
            last_command: None,
            gesture_open: false,
            derived: None,
            status,
            canvas: CanvasState::default(),
            choice: None,
            jigsaws: None,
            file_rx,
            file_tx,
            handles_on_screen: Vec::new(),
            ready: false,
            dirty: false,
            timings: Vec::new(),
            show_labels: false,
            backend: None,
            ctx: None,
            draw_mode: false,
            stroke: None,
            canvas_scene: Scene::default(),
            plots_rect: egui::Rect::NOTHING,
            dark: true,
            gallery_open: false,
            link_open: false,
            link_input: String::new(),
            last_link: None,
            prefs: Prefs::default(),
            prefs_dirty: false,
            autosaved_demo: None,
            too_large_to_autosave: None,
            offer_downloads: true,
            panic_requested: false,
            last_saved: None,
            last_png: None,
            pending_png: None,
            png_request: None,
            clipboard_pending: None,
            shot_tx,
            shot_rx,
            analysis: Default::default(),
            fonts_installed: false,
        };
        app.sync();
        app
    }

    /// The bundled example `index` as a fresh document.
    pub fn example_document(index: usize) -> Document {
        let (name, text) = EXAMPLES[index.min(EXAMPLES.len() - 1)];
        let demo = vap_io::read_table(name, text.as_bytes(), &Default::default())
            .map(|d| DemoData::from_demo(&d))
            .unwrap_or_else(|_| fallback_demo());
        Document::new(demo)
    }

    /// Opens the bundled example `name` (see [`crate::gallery`]), as one undo step.
    pub fn open_example(&mut self, name: &str) -> Result<(), String> {
        let demo = crate::gallery::demo(name)
            .ok_or_else(|| format!("there is no example called {name:?}"))?;
        self.apply(Command::LoadDemo(Box::new(demo)))
            .inspect_err(|e| self.set_error(e.clone()))?;
        self.canvas.fit_requested = true;
        self.choice = None;
        self.jigsaws = None;
        let title = crate::gallery::example(name).map_or(name, |e| e.title);
        self.set_info(format!("Opened the example \"{title}\"."));
        Ok(())
    }

    /// Theme and overlay; applies the theme to `ctx`.
    pub fn set_prefs(&mut self, ctx: &egui::Context, prefs: Prefs) {
        if prefs.theme != self.prefs.theme
            || ctx.options(|o| o.theme_preference) != prefs.theme.preference()
        {
            ctx.set_theme(prefs.theme.preference());
        }
        self.show_labels = prefs.labels;
        if prefs != self.prefs {
            self.prefs = prefs;
            self.prefs_dirty = true;
        }
    }

    // ----- drawing -----

    /// Turns a finished stroke into the demonstration (one undo step), or says why not.
    pub fn finish_stroke(&mut self, stroke: draw::Stroke, dims: [String; 2]) {
        let samples = stroke.len();
        let secs = stroke.duration_secs();
        let demo = match stroke.finish(dims) {
            Ok(demo) => demo,
            Err(e) => {
                self.set_info(format!("Not used: {e}."));
                return;
            }
        };
        match self.apply(Command::LoadDemo(Box::new(demo))) {
            Ok(()) => {
                self.choice = None;
                self.jigsaws = None;
                let rmse = self.derived.as_ref().map_or(f64::NAN, |d| d.error.rmse);
                self.set_info(format!(
                    "Drew {samples} samples in {secs:.2} s, encoded with n = {}: rmse {}. Draw again to replace it, or Undo.",
                    self.doc.order,
                    crate::canvas::short_num(rmse)
                ));
            }
            Err(e) => self.set_error(format!("the stroke could not be encoded: {e}")),
        }
    }

    // ----- links -----

    /// The share link of the current document: the page's address with the document in its
    /// fragment (in the browser), or `VAP_STUDIO_URL` plus the fragment natively (the fragment
    /// alone without it).
    pub fn share_link(&self) -> Result<String, String> {
        let fragment = share::fragment_of(&self.doc)?;
        let base = crate::platform::page_url_without_fragment().unwrap_or_default();
        Ok(format!("{base}#{fragment}"))
    }

    /// Copies the share link to the clipboard (at the next frame) and shows it in the link
    /// window.
    pub fn copy_link(&mut self) {
        match self.share_link() {
            Ok(link) => {
                self.clipboard_pending = Some(link.clone());
                self.set_info(format!(
                    "Link copied ({} characters). Whoever opens it sees this view.",
                    link.len()
                ));
                self.last_link = Some(link);
                self.link_open = true;
            }
            Err(e) => {
                self.last_link = None;
                self.set_error(e);
            }
        }
    }

    /// Opens a share link (a whole URL or its fragment): its document becomes the current one,
    /// as one undo step, so Undo brings back what was there before. On failure the document is
    /// unchanged and the message is returned (and shown).
    pub fn open_link(&mut self, link: &str) -> Result<(), String> {
        let result = share::document_of_link(link)
            .and_then(|doc| self.apply(Command::LoadDocument(Box::new(doc))));
        match &result {
            Ok(()) => {
                self.canvas.fit_requested = true;
                self.choice = None;
                self.jigsaws = None;
                let undo = if self.undo.is_empty() {
                    ""
                } else {
                    " Undo brings back what you had before."
                };
                self.set_info(format!(
                    "Opened a shared link: {}, n = {}.{undo}",
                    self.doc.demo.name, self.doc.order
                ));
            }
            Err(e) => self.set_error(e.clone()),
        }
        result
    }

    // ----- figures -----

    /// A figure as SVG ([`Figure::Plots`] has none: ask for its PNG).
    pub fn figure_svg(&self, figure: Figure) -> Result<String, String> {
        let d = self
            .derived
            .as_ref()
            .ok_or_else(|| "nothing to draw yet".to_string())?;
        let colors = PlotColors::for_theme(self.dark);
        match figure {
            Figure::Canvas => {
                if self.canvas_scene.prims.is_empty() {
                    return Err("the canvas has not been drawn yet".into());
                }
                Ok(self.canvas_scene.to_svg())
            }
            Figure::Basis => {
                let highlight = self.canvas.hovered.or(self.canvas.selected);
                let stride = (d.grid.len() / 400).max(1);
                let series: Vec<Series> = (0..d.cols_grid.ncols())
                    .map(|i| Series {
                        points: (0..d.grid.len())
                            .step_by(stride)
                            .chain(std::iter::once(d.grid.len() - 1))
                            .map(|j| [d.grid[j], d.cols_grid[(j, i)]])
                            .collect(),
                        color: basis_color(highlight == Some(i)),
                        width: if highlight == Some(i) { 3.0 } else { 1.5 },
                    })
                    .collect();
                let top = series
                    .iter()
                    .flat_map(|s| s.points.iter().map(|p| p[1]))
                    .fold(1.0f64, f64::max);
                Ok(figure::plot_svg(
                    &format!(
                        "Basis functions a_i(t): {}, n = {}{}",
                        self.doc.family.label(),
                        self.doc.order,
                        if crate::app::has_delta(self.doc.family) {
                            format!(", δ = {}", crate::canvas::short_num(self.doc.delta))
                        } else {
                            String::new()
                        }
                    ),
                    "normalised time t",
                    "a_i(t)",
                    &series,
                    [0.0, 1.0],
                    [0.0, top],
                    colors,
                ))
            }
            Figure::Error => {
                let stride = (d.t_norm.len() / 2000).max(1);
                let points: Vec<[f64; 2]> = (0..d.t_norm.len())
                    .step_by(stride)
                    .map(|j| [d.t_norm[j], d.error_per_sample[j]])
                    .collect();
                let top = points.iter().map(|p| p[1]).fold(0.0f64, f64::max);
                Ok(figure::plot_svg(
                    &format!(
                        "Error |F - P·A| over time (rmse {})",
                        crate::canvas::short_num(d.error.rmse)
                    ),
                    "normalised time t",
                    "error",
                    &[Series {
                        points,
                        color: ERROR_COLOR,
                        width: 1.5,
                    }],
                    [0.0, 1.0],
                    [0.0, if top > 0.0 { top * 1.05 } else { 1.0 }],
                    colors,
                ))
            }
            Figure::Plots => Err("the plots are saved as PNG only".into()),
        }
    }

    /// Saves a figure as SVG.
    pub fn save_figure_svg(&mut self, figure: Figure) {
        match self.figure_svg(figure) {
            Ok(svg) => {
                let name = format!("{}-{}.svg", self.file_stem(), figure.name());
                self.save_bytes(&name, "image/svg+xml", svg.into_bytes());
            }
            Err(e) => self.set_error(e),
        }
    }

    /// Asks for a PNG of `figure` ([`Figure::Canvas`], or the plots for any other): a
    /// screenshot is requested at the next frame, and the PNG of the figure's region follows a
    /// frame or two later in [`Self::last_png`] (and is saved when `save`).
    pub fn request_png(&mut self, figure: Figure, save: bool) {
        let figure = if figure == Figure::Canvas {
            figure
        } else {
            Figure::Plots
        };
        self.png_request = Some((figure, save));
        self.last_png = None;
        self.request_repaint();
    }

    /// Sends what the last commands asked of the context: clipboard text, a screenshot.
    fn flush_requests(&mut self, ctx: &egui::Context) {
        if let Some(text) = self.clipboard_pending.take() {
            ctx.copy_text(text);
        }
        if let Some(request) = self.png_request.take() {
            self.pending_png = Some(request);
            let tx = self.shot_tx.clone();
            let repaint = ctx.clone();
            ctx.request_screenshot(move |image| {
                let _ = tx.send(image);
                repaint.request_repaint();
            });
        }
    }

    fn poll_screenshots(&mut self, ctx: &egui::Context) {
        while let Ok(image) = self.shot_rx.try_recv() {
            let Some((figure, save)) = self.pending_png.take() else {
                continue;
            };
            let rect = match figure {
                Figure::Canvas => self.canvas.rect,
                _ => self.plots_rect,
            };
            match figure::png_of_region(&image, rect, ctx.pixels_per_point()) {
                Ok(png) => {
                    self.last_png = Some(png.clone());
                    if save {
                        let name = format!("{}-{}.png", self.file_stem(), figure.name());
                        self.save_bytes(&name, "image/png", png);
                    }
                }
                Err(e) => self.set_error(e),
            }
        }
    }

    /// Saves a file: a dialog natively, a download in the browser (unless
    /// [`Self::offer_downloads`] is off); kept in [`Self::last_saved`] either way.
    pub fn save_bytes(&mut self, name: &str, mime: &'static str, bytes: Vec<u8>) {
        if self.offer_downloads {
            crate::platform::save_bytes(name, mime, &bytes);
        }
        self.set_info(format!("Saved {name} ({} bytes).", bytes.len()));
        self.last_saved = Some(Saved {
            name: name.to_string(),
            mime,
            bytes,
        });
    }

    /// A sender for files that arrive later (web file picker, drag and drop).
    pub fn file_sender(&self) -> crate::platform::FileSink {
        crate::platform::FileSink::new(self.file_tx.clone(), self.ctx.clone())
    }

    // ----- commands -----

    /// Applies a command as its own undo step.
    pub fn apply(&mut self, command: Command) -> Result<(), String> {
        self.apply_gesture(command, false)
    }

    /// Applies a command; with `continuing`, commands of the same kind as the previous one
    /// join its undo step (a drag, a slider being moved).
    pub fn apply_gesture(&mut self, command: Command, continuing: bool) -> Result<(), String> {
        let before = self.doc.clone();
        let joins = continuing
            && self.gesture_open
            && self
                .last_command
                .as_ref()
                .is_some_and(|prev| command.coalesces_with(prev));
        let undoable = command.is_undoable();
        let mut next = self.doc.clone();
        next.apply(command.clone())?;
        // Fit first: a document the core cannot encode is refused as a whole.
        let mut derived = self.derived.take();
        match Derived::update(&mut derived, &next) {
            Ok(found) => {
                if let (Some(delta), true) = (found, next.delta_auto) {
                    next.delta = delta;
                }
            }
            Err(e) => {
                // Restore the previous derived state for the unchanged document.
                let mut old = None;
                let _ = Derived::update(&mut old, &self.doc);
                self.derived = old;
                return Err(e);
            }
        }
        self.derived = derived;
        if next == before {
            return Ok(());
        }
        if undoable && !joins {
            self.undo.push(before);
            if self.undo.len() > 500 {
                self.undo.remove(0);
            }
        }
        if undoable {
            self.redo.clear();
            self.last_command = Some(command);
            self.gesture_open = true;
        }
        self.doc = next;
        self.dirty = true;
        Ok(())
    }

    /// Writes the document to `storage` ([`Autosave`]); says so (once) when it is too large.
    pub fn autosave(&mut self, storage: &mut dyn eframe::Storage) {
        if self
            .too_large_to_autosave
            .as_ref()
            .is_some_and(|d| Arc::ptr_eq(d, &self.doc.demo))
        {
            return;
        }
        match Autosave::store(storage, &self.doc, self.autosaved_demo.as_ref()) {
            Ok(demo) => self.autosaved_demo = Some(demo),
            Err(message) => {
                self.set_error(message);
                self.too_large_to_autosave = Some(self.doc.demo.clone());
                self.autosaved_demo = None;
            }
        }
    }

    /// Ends the current gesture: the next command starts a new undo step.
    pub fn end_gesture(&mut self) {
        self.gesture_open = false;
    }

    /// Undo the last edit.
    pub fn undo(&mut self) {
        if let Some(prev) = self.undo.pop() {
            self.redo.push(std::mem::replace(&mut self.doc, prev));
            self.after_history_move();
        }
    }

    /// Redo the last undone edit.
    pub fn redo(&mut self) {
        if let Some(next) = self.redo.pop() {
            self.undo.push(std::mem::replace(&mut self.doc, next));
            self.after_history_move();
        }
    }

    /// How many steps can be undone / redone.
    pub fn history_len(&self) -> (usize, usize) {
        (self.undo.len(), self.redo.len())
    }

    fn after_history_move(&mut self) {
        self.gesture_open = false;
        self.last_command = None;
        self.dirty = true;
        self.sync();
    }

    /// Brings the derived cache up to date (after undo, restore, …).
    fn sync(&mut self) {
        match Derived::update(&mut self.derived, &self.doc) {
            Ok(found) => {
                if let (Some(delta), true) = (found, self.doc.delta_auto) {
                    self.doc.delta = delta;
                }
            }
            Err(e) => self.set_error(e),
        }
    }

    /// Shows an error in the status bar.
    pub fn set_error(&mut self, text: impl Into<String>) {
        self.status = Some(Status {
            text: shortened(&text.into(), MAX_STATUS_CHARS),
            is_error: true,
        });
    }

    pub fn set_info(&mut self, text: impl Into<String>) {
        self.status = Some(Status {
            text: shortened(&text.into(), MAX_STATUS_CHARS),
            is_error: false,
        });
    }

    /// Applies a command from a view; an error goes to the status bar.
    pub fn run(&mut self, command: Command, continuing: bool) {
        if let Err(e) = self.apply_gesture(command, continuing) {
            self.set_error(e);
        }
    }

    // ----- files -----

    /// Opens a file's bytes. On failure the document is unchanged and the error is returned
    /// (and shown).
    pub fn open_bytes(&mut self, name: &str, bytes: &[u8]) -> Result<(), String> {
        // A file's name is shown in the panel and in messages; its end (the extension, which
        // picks the reader) is kept.
        let name = &shortened(name, MAX_NAME_CHARS);
        let result = self.open_bytes_inner(name, bytes);
        match &result {
            Ok(()) => self.set_info(format!("Opened {name}.")),
            Err(e) => self.set_error(e.clone()),
        }
        result
    }

    fn open_bytes_inner(&mut self, name: &str, bytes: &[u8]) -> Result<(), String> {
        let hints = LoadHints::default();
        let loaded = vap_io::load_any(name, bytes, &hints).map_err(|e| e.to_string())?;
        let is_jigsaws = is_jigsaws(name, bytes);
        match loaded {
            Loaded::Demos(demos) => {
                let first = demos
                    .first()
                    .ok_or_else(|| format!("{name}: no demonstrations in the file"))?;
                self.apply(Command::LoadDemo(Box::new(DemoData::from_demo(first))))?;
                self.canvas.fit_requested = true;
                self.choice = (demos.len() > 1).then(|| DemoChoice {
                    file: name.to_string(),
                    demos,
                    current: 0,
                });
                self.jigsaws = is_jigsaws.then(|| JigsawsSource {
                    file: name.to_string(),
                    bytes: bytes.to_vec(),
                    selection: hints.jigsaws,
                });
            }
            Loaded::Document(vd) => {
                let doc = export::document_from_vap(name, &vd)?;
                self.apply(Command::LoadDocument(Box::new(doc)))?;
                self.canvas.fit_requested = true;
                self.choice = None;
                self.jigsaws = None;
            }
        }
        Ok(())
    }

    /// Picks demo `index` of the current multi-demo file.
    pub fn choose_demo(&mut self, index: usize) {
        let Some(choice) = self.choice.as_mut() else {
            return;
        };
        let Some(demo) = choice.demos.get(index) else {
            return;
        };
        choice.current = index;
        let data = DemoData::from_demo(demo);
        self.run(Command::LoadDemo(Box::new(data)), false);
    }

    /// Re-reads the JIGSAWS file with another arm/group.
    pub fn choose_jigsaws(&mut self, selection: JigsawsSelection) {
        let Some(src) = self.jigsaws.as_mut() else {
            return;
        };
        src.selection = selection;
        let result = vap_io::read_jigsaws(&src.file, &src.bytes, &selection);
        match result {
            Ok(demo) => {
                self.run(
                    Command::LoadDemo(Box::new(DemoData::from_demo(&demo))),
                    false,
                );
                self.canvas.fit_requested = true;
            }
            Err(e) => self.set_error(e.to_string()),
        }
    }

    /// The current encoding (or clone) as a VAP document (SPEC §12), pretty JSON.
    pub fn export_json(&self) -> Result<String, String> {
        let derived = self
            .derived
            .as_ref()
            .ok_or_else(|| "nothing to export yet".to_string())?;
        let vd = export::vap_from_document(&self.doc, derived)?;
        vap_io::to_json(&vd).map_err(|e| e.to_string())
    }

    /// The file name for an export.
    pub fn export_file_name(&self) -> String {
        format!("{}.vap.json", self.file_stem())
    }

    /// The document's name made safe for a file name.
    pub fn file_stem(&self) -> String {
        self.doc
            .demo
            .name
            .chars()
            .map(|c| {
                if c.is_alphanumeric() || c == '-' {
                    c
                } else {
                    '_'
                }
            })
            .collect()
    }

    fn poll_files(&mut self, ctx: &egui::Context) {
        while let Ok((name, bytes)) = self.file_rx.try_recv() {
            let _ = self.open_bytes(&name, &bytes);
        }
        let dropped = ctx.input(|i| i.raw.dropped_files.clone());
        for file in dropped {
            let name = file
                .path()
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_else(|| file.path().display().to_string());
            #[cfg(target_arch = "wasm32")]
            crate::platform::read_dropped(file, name, self.file_sender());
            #[cfg(not(target_arch = "wasm32"))]
            crate::platform::read_dropped(&file, name, &self.file_sender());
        }
    }

    fn shortcuts(&mut self, ctx: &egui::Context) {
        let redo_a = KeyboardShortcut::new(Modifiers::COMMAND | Modifiers::SHIFT, Key::Z);
        let redo_b = KeyboardShortcut::new(Modifiers::COMMAND, Key::Y);
        let undo = KeyboardShortcut::new(Modifiers::COMMAND, Key::Z);
        // Most specific first: Ctrl+Shift+Z must not be eaten as Ctrl+Z.
        if ctx.input_mut(|i| i.consume_shortcut(&redo_a) || i.consume_shortcut(&redo_b)) {
            self.redo();
        } else if ctx.input_mut(|i| i.consume_shortcut(&undo)) {
            self.undo();
        }
        let save = KeyboardShortcut::new(Modifiers::COMMAND, Key::S);
        if ctx.input_mut(|i| i.consume_shortcut(&save)) {
            self.save_json();
        }
        let open = KeyboardShortcut::new(Modifiers::COMMAND, Key::O);
        if ctx.input_mut(|i| i.consume_shortcut(&open)) {
            crate::platform::pick_file(self.file_sender());
        }
    }

    /// Saves the VAP document (Export JSON, Ctrl+S).
    pub fn save_json(&mut self) {
        match self.export_json() {
            Ok(json) => {
                let name = self.export_file_name();
                self.save_bytes(&name, "application/json", json.into_bytes());
            }
            Err(e) => self.set_error(e),
        }
    }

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
        let start = now_secs();
        crate::panels::top_bar_ui(self, ui);
        crate::panels::status_bar_ui(self, ui);
        crate::panels::controls_ui(self, ui);
        crate::panels::basis_panel_ui(self, ui);
        crate::analysis::frame_ui(self, ui);
        egui::CentralPanel::no_frame().show(ui, |ui| {
            crate::canvas::canvas_ui(self, ui);
        });
        crate::panels::gallery_ui(self, ui);
        crate::panels::link_ui(self, ui);
        self.flush_requests(&ctx);
        let labels = self.show_labels;
        if labels != self.prefs.labels {
            self.prefs.labels = labels;
            self.prefs_dirty = true;
        }
        let frame_ms = (now_secs() - start) * 1000.0;
        if let Some(d) = &self.derived {
            self.timings.push((d.decode_ms, frame_ms));
            if self.timings.len() > 240 {
                self.timings.remove(0);
            }
        }
        self.ready = true;
    }

    /// Whether the document changed since the last call (for autosave).
    pub fn take_dirty(&mut self) -> bool {
        std::mem::take(&mut self.dirty)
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

/// JIGSAWS by the same rule as `load_any`: a `.txt` whose first line has 76 numbers.
fn is_jigsaws(name: &str, bytes: &[u8]) -> bool {
    let lower = name.to_ascii_lowercase();
    if !lower.ends_with(".txt") {
        return false;
    }
    let text = String::from_utf8_lossy(&bytes[..bytes.len().min(64 * 1024)]);
    text.lines()
        .find(|l| !l.trim().is_empty())
        .is_some_and(|l| l.split_whitespace().count() == vap_io::jigsaws::COLUMNS)
}

/// A tiny built-in demonstration, should the bundled example ever fail to parse.
fn fallback_demo() -> DemoData {
    let m = 200;
    let t: Vec<f64> = (0..m).map(|j| j as f64 / 100.0).collect();
    let positions = t
        .iter()
        .map(|&s| vec![s.min(1.0), (s - 1.0).max(0.0)])
        .collect();
    DemoData {
        name: "fallback".into(),
        dims: vec!["x".into(), "y".into()],
        t,
        positions,
    }
}

/// The colour of a basis function in the plots (the highlighted one stands out).
pub fn basis_color(strong: bool) -> egui::Color32 {
    if strong {
        egui::Color32::from_rgb(235, 140, 30)
    } else {
        egui::Color32::from_rgb(70, 120, 210).gamma_multiply(0.7)
    }
}

/// The colour of the error curve.
pub const ERROR_COLOR: egui::Color32 = egui::Color32::from_rgb(205, 40, 40);

/// Whether the family has a δ.
pub fn has_delta(family: Family) -> bool {
    family == Family::NBernstein
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]

    use std::collections::HashMap;

    use eframe::Storage as _;

    use super::*;

    /// Browser-like storage that counts the writes per key.
    #[derive(Default)]
    struct Memory {
        values: HashMap<String, String>,
        writes: HashMap<String, usize>,
    }

    impl eframe::Storage for Memory {
        fn get_string(&self, key: &str) -> Option<String> {
            self.values.get(key).cloned()
        }
        fn set_string(&mut self, key: &str, value: String) {
            *self.writes.entry(key.to_string()).or_default() += 1;
            self.values.insert(key.to_string(), value);
        }
        fn remove_string(&mut self, key: &str) {
            self.values.remove(key);
        }
        fn flush(&mut self) {}
    }

    fn demo(m: usize) -> DemoData {
        DemoData {
            name: format!("demo of {m}"),
            dims: vec!["x".into(), "y".into()],
            t: (0..m).map(|j| j as f64 * 0.01).collect(),
            positions: (0..m)
                .map(|j| vec![(j as f64 * 0.37).sin() * 1e3, 1.0 / 3.0 + j as f64])
                .collect(),
        }
    }

    #[test]
    fn long_names_and_messages_are_shortened_keeping_both_ends() {
        assert_eq!(shortened("passage.csv", 20), "passage.csv");
        let long = format!("{}.csv", "a".repeat(1_000_000));
        let s = shortened(&long, MAX_NAME_CHARS);
        assert_eq!(s.chars().count(), MAX_NAME_CHARS);
        assert!(
            s.starts_with("aaa") && s.ends_with("aaa.csv") && s.contains('…'),
            "{s}"
        );
        let mut app = VapApp::with_document(None);
        let before = app.doc.clone();
        let e = app.open_bytes(&long, b"t,x\n0,1\n1,oops\n").unwrap_err();
        assert!(e.chars().count() < 400 && e.contains("line 3"), "{e}");
        let status = &app.status.as_ref().unwrap().text;
        assert!(status.chars().count() <= MAX_STATUS_CHARS, "{status}");
        assert_eq!(app.doc, before, "the refused file changed nothing");
        app.open_bytes(&long, b"t,x\n0,1\n1,2\n2,4\n").unwrap();
        let name = &app.doc.demo.name;
        assert!(
            name.chars().count() <= MAX_NAME_CHARS && name.contains('…'),
            "{name}"
        );
    }

    #[test]
    fn autosave_writes_the_samples_once_and_reads_back_exactly() {
        let mut storage = Memory::default();
        let mut app = VapApp::with_document(Some(Document::new(demo(500))));
        app.autosave(&mut storage);
        assert_eq!(Autosave::load(&storage).as_ref(), Some(&app.doc));
        // A drag: edits change, the samples are the same — only the small key is written.
        let rows = app.derived.as_ref().unwrap().points_rows();
        let mut to = rows[3].clone();
        to[0] += 1.5;
        app.run(
            Command::MoveVap {
                base: rows,
                index: 3,
                to,
            },
            false,
        );
        app.autosave(&mut storage);
        app.autosave(&mut storage);
        assert_eq!(storage.writes[AUTOSAVE_DEMO_KEY], 1);
        assert_eq!(storage.writes[AUTOSAVE_KEY], 3);
        assert!(storage.values[AUTOSAVE_KEY].len() < 2000);
        assert!(
            unpack(&storage.values[AUTOSAVE_DEMO_KEY]).is_some_and(|j| j.contains("demo of 500"))
        );
        assert_eq!(unpack("not base64 ~"), None);
        let restored = Autosave::load(&storage).unwrap();
        assert_eq!(restored, app.doc);
        assert!(restored.points.is_some());
        // Another demonstration: its samples are written.
        app.run(Command::LoadDemo(Box::new(demo(80))), false);
        app.autosave(&mut storage);
        assert_eq!(storage.writes[AUTOSAVE_DEMO_KEY], 2);
        assert_eq!(Autosave::load(&storage).unwrap(), app.doc);
    }

    #[test]
    fn edits_of_another_demonstration_are_not_restored() {
        let mut storage = Memory::default();
        let doc = Document::new(demo(300));
        Autosave::store(&mut storage, &doc, None).unwrap();
        let other = pack(&serde_json::to_string(&demo(301)).unwrap());
        storage.set_string(AUTOSAVE_DEMO_KEY, other);
        assert_eq!(Autosave::load(&storage), None);
    }

    #[test]
    fn a_demonstration_too_large_to_autosave_says_so_once() {
        let mut storage = Memory::default();
        let mut app = VapApp::with_document(Some(Document::new(demo(200))));
        app.autosave(&mut storage);
        assert!(Autosave::load(&storage).is_some());
        // Random digits do not compress: 200 000 samples of noise overflow the limit.
        let mut noisy = demo(200_000);
        let mut x = 0x9e37_79b9_7f4a_7c15_u64;
        for p in &mut noisy.positions {
            for v in p.iter_mut() {
                x ^= x << 13;
                x ^= x >> 7;
                x ^= x << 17;
                *v = (x >> 11) as f64 / (1u64 << 53) as f64;
            }
        }
        app.run(Command::LoadDemo(Box::new(noisy)), false);
        app.autosave(&mut storage);
        let status = app.status.clone().unwrap();
        assert!(
            status.is_error && status.text.contains("too large"),
            "{}",
            status.text
        );
        assert!(status.text.contains("200000 samples"), "{}", status.text);
        // Nothing stale is left to be restored, and later frames do not try again.
        assert_eq!(Autosave::load(&storage), None);
        let writes = storage.writes.clone();
        app.set_info("next");
        app.autosave(&mut storage);
        assert_eq!(storage.writes, writes);
        assert!(!app.status.as_ref().unwrap().is_error);
    }
}
