//! How handles and the canvas look, shared by the canvas and the 3-D view: the handle size,
//! the palette of each theme, the points' labels, where a handle was drawn. A leaf.

use egui::Color32;
use serde::{Deserialize, Serialize};

/// Radius of a handle in points.
pub const HANDLE_RADIUS: f32 = 7.0;
/// A handle as drawn last frame, in screen points (CSS pixels on the web).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct HandleOnScreen {
    /// Point index: 0 = source, n = sink.
    pub index: usize,
    /// Centre x.
    pub x: f32,
    /// Centre y.
    pub y: f32,
    /// Whether it is inside the view (else it is an edge marker at this position).
    pub visible: bool,
}

/// Colours of the canvas, readable in light and dark themes (and on paper in both).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Palette {
    /// Canvas background.
    pub background: Color32,
    /// The demonstration's samples.
    pub samples: Color32,
    /// The decoded curve.
    pub curve: Color32,
    /// The attention polygon.
    pub polygon: Color32,
    /// VAP handles.
    pub vap: Color32,
    /// The source handle.
    pub source: Color32,
    /// The sink handle.
    pub sink: Color32,
    /// Grid lines.
    pub grid: Color32,
    /// Labels.
    pub text: Color32,
    /// A stroke being drawn.
    pub ink: Color32,
    /// Handle outlines.
    pub outline: Color32,
}

impl Palette {
    /// The fill of handle `i` of points 0..=n: the source, the sink, or a VAP.
    pub fn handle(&self, i: usize, n: usize) -> Color32 {
        if i == 0 {
            self.source
        } else if i == n {
            self.sink
        } else {
            self.vap
        }
    }

    /// The palette of a dark or light theme.
    pub fn for_theme(dark: bool) -> Self {
        if dark {
            Self {
                background: Color32::from_gray(22),
                samples: Color32::from_gray(150),
                curve: Color32::from_rgb(90, 170, 255),
                polygon: Color32::from_rgb(230, 140, 30),
                vap: Color32::from_rgb(240, 150, 40),
                source: Color32::from_rgb(60, 190, 100),
                sink: Color32::from_rgb(235, 80, 80),
                grid: Color32::from_gray(50),
                text: Color32::from_gray(225),
                ink: Color32::from_rgb(200, 120, 255),
                outline: Color32::WHITE,
            }
        } else {
            Self {
                background: Color32::WHITE,
                samples: Color32::from_gray(110),
                curve: Color32::from_rgb(20, 90, 200),
                polygon: Color32::from_rgb(210, 120, 10),
                vap: Color32::from_rgb(235, 140, 30),
                source: Color32::from_rgb(30, 150, 70),
                sink: Color32::from_rgb(205, 40, 40),
                grid: Color32::from_gray(225),
                text: Color32::from_gray(25),
                ink: Color32::from_rgb(130, 40, 190),
                outline: Color32::from_gray(40),
            }
        }
    }
}

/// The palette of the current theme.
pub fn palette(ui: &egui::Ui) -> Palette {
    Palette::for_theme(ui.visuals().dark_mode)
}

/// The label of point `i` of `n + 1` in the overlay: "source", "sink" or "VAP i".
pub fn point_label(i: usize, n: usize) -> String {
    if i == 0 {
        "source".into()
    } else if i == n {
        "sink".into()
    } else {
        format!("VAP {i}")
    }
}
