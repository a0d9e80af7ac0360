//! What a view reads and what it asks for.
//!
//! A view (an analysis window, and the panels and canvas as they move over) reads the model
//! through a [`Model`] and its own state, and says what should change as [`Intent`]s; the app
//! applies them once the view has drawn (`VapApp::apply_intents`). A view never
//! holds the app, so the app imports the views and no view imports the app. A leaf: it
//! imports only the model crate and egui.

use serde::{Deserialize, Serialize};
use vap_editor::Editor;
use vap_editor::document::{Command, Document};
use vap_io::JigsawsSelection;

/// What a view reads: the model, and where on screen it may go.
#[derive(Clone, Copy)]
pub struct Model<'a> {
    /// The document, its fit and its history.
    pub editor: &'a Editor,
    /// The area free for windows: right of the controls, below the toolbar, above the status
    /// bar.
    pub free_rect: egui::Rect,
    /// The demonstrations of the file loaded last, where it held several (a LASA `.mat`), and
    /// its name.
    pub file_demos: Option<(&'a str, &'a [vap_core::Demonstration])>,
}

impl std::fmt::Debug for Model<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Model")
            .field("document", &self.editor.doc().demo.name)
            .field("free_rect", &self.free_rect)
            .finish_non_exhaustive()
    }
}

/// A change a view asks for.
#[derive(Debug)]
pub enum Intent {
    /// Apply a command to the document (`continuing`: it joins the open gesture's undo step).
    Run {
        /// The command.
        command: Command,
        /// Whether it continues the gesture in progress.
        continuing: bool,
    },
    /// The gesture in progress ended (the pointer was released).
    EndGesture,
    /// A drag of point `index` ended: the gesture ends, and a drag of the source or the sink
    /// (which moved the whole movement) is explained in the status bar.
    DragEnded(usize),
    /// A stroke drawn on the canvas (in these two dims) becomes the demonstration.
    FinishStroke(Box<crate::draw::Stroke>, [String; 2]),
    /// Open a document in the editor as if it were a file: one undo step, the view fitted,
    /// the file's demo and JIGSAWS choices dropped.
    OpenDocument(Box<Document>),
    /// Fit the canvas view to the data at the next frame.
    FitView,
    /// Save the current document as a VAP document named `name`.
    SaveDocument(String),
    /// Show a message in the status bar.
    Info(String),
    /// Fit the canvas view to every point, however far (Show all VAPs).
    FitAll,
    /// Undo the last edit.
    Undo,
    /// Redo the last undone edit.
    Redo,
    /// Save the document as a VAP document (Export JSON).
    SaveJson,
    /// Save the decoded movement with its derivatives (Export trajectory (CSV)).
    SaveTrajectoryCsv,
    /// Save a figure as SVG.
    SaveFigureSvg(Figure),
    /// Save a figure as PNG (a screenshot at the next frame).
    RequestPng(Figure),
    /// Copy the link to this view.
    CopyLink,
    /// Open a share link; the link field empties when it opened.
    OpenLink(String),
    /// Open a bundled example.
    OpenExample(&'static str),
    /// Ask the host for a file to open.
    PickFile,
    /// Pick demo `k` of a multi-demo file.
    ChooseDemo(usize),
    /// Re-read the JIGSAWS file with another arm or group.
    ChooseJigsaws(JigsawsSelection),
    /// Change the preferences (theme, labels).
    SetPrefs(Prefs),
    /// The status bar shows the file being opened (its reading may start).
    AnnounceOpening,
    /// Drop the files being opened.
    CancelOpening,
    /// Show an error in the status bar.
    Error(String),
}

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
    /// egui's preference for it.
    pub fn preference(self) -> egui::ThemePreference {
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

/// The intents of one frame, in order.
#[derive(Debug, Default)]
pub struct Intents(pub Vec<Intent>);

impl Intents {
    /// Asks for `command` (see [`Intent::Run`]).
    pub fn run(&mut self, command: Command, continuing: bool) {
        self.0.push(Intent::Run {
            command,
            continuing,
        });
    }

    /// Asks for `intent`.
    pub fn push(&mut self, intent: Intent) {
        self.0.push(intent);
    }

    /// Asks for `message` in the status bar, as an error.
    pub fn error(&mut self, message: impl Into<String>) {
        self.0.push(Intent::Error(message.into()));
    }
}

/// `window` placed in the free area `free` (right of the controls, below the toolbar, above
/// the status bar): at most `size`, never larger than the area, and never out of it.
pub fn in_free_area(
    window: egui::Window<'_>,
    free: egui::Rect,
    size: egui::Vec2,
) -> egui::Window<'_> {
    if !free.is_positive() {
        return window.default_size(size);
    }
    let room = (free.size() - egui::vec2(16.0, 16.0)).max(egui::vec2(160.0, 120.0));
    // No default position: egui cascades new windows, and the constraint keeps them in the area.
    window
        .constrain_to(free)
        .default_size(size.min(room))
        .max_size(room)
}
