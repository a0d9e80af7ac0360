//! The canvas's view: pan and zoom (world ⇄ screen), the handle under the pointer, the drag in
//! progress, where the legend and labels were drawn. State only, kept by the app; the canvas
//! view (`canvas`) reads and changes it. A leaf.

use egui::{Pos2, Rect, pos2};

/// A handle drag in progress.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Drag {
    pub(crate) index: usize,
    pub(crate) base: Vec<Vec<f64>>,
    /// World offset from the pointer to the handle centre when the drag began.
    pub(crate) grab: [f64; 2],
}

/// Pan/zoom and interaction state of the canvas.
#[derive(Debug, Clone, PartialEq)]
pub struct CanvasState {
    /// World point at the centre of the view.
    pub center: [f64; 2],
    /// Screen points per world unit (0 = not set yet).
    pub scale: f64,
    /// Fit the view to the data on the next frame.
    pub fit_requested: bool,
    /// The user panned or zoomed since the last fit: a resize then keeps their view (else it
    /// refits, so the movement stays in view when the window or the panels change size).
    pub user_moved: bool,
    /// The next fit includes every point, however far (else the movement and the points near
    /// it: see `canvas::view_box`).
    pub fit_all: bool,
    /// The handle under the pointer.
    pub hovered: Option<usize>,
    /// The last clicked handle.
    pub selected: Option<usize>,
    pub(crate) drag: Option<Drag>,
    /// The canvas rectangle last frame.
    pub rect: Rect,
    /// Where the legend was drawn last frame.
    pub legend_rect: Rect,
    /// Where the point labels were drawn last frame (when Labels is on).
    pub label_rects: Vec<Rect>,
}

impl Default for CanvasState {
    fn default() -> Self {
        Self {
            center: [0.0, 0.0],
            scale: 0.0,
            fit_requested: true,
            fit_all: false,
            user_moved: false,
            hovered: None,
            selected: None,
            drag: None,
            rect: Rect::NOTHING,
            legend_rect: Rect::NOTHING,
            label_rects: Vec::new(),
        }
    }
}

impl CanvasState {
    /// World → screen.
    pub fn screen_from_world(&self, w: [f64; 2]) -> Pos2 {
        let c = self.rect.center();
        pos2(
            c.x + ((w[0] - self.center[0]) * self.scale) as f32,
            c.y - ((w[1] - self.center[1]) * self.scale) as f32,
        )
    }

    /// Screen → world.
    pub fn world_from_screen(&self, p: Pos2) -> [f64; 2] {
        let c = self.rect.center();
        [
            self.center[0] + f64::from(p.x - c.x) / self.scale,
            self.center[1] - f64::from(p.y - c.y) / self.scale,
        ]
    }

    /// Centres the view on the box `lo`..`hi` and scales it to fill 85 % of the canvas.
    pub(crate) fn fit(&mut self, lo: [f64; 2], hi: [f64; 2]) {
        let w = (hi[0] - lo[0]).max(1e-12);
        let h = (hi[1] - lo[1]).max(1e-12);
        let avail = self.rect.size() * 0.85;
        let sx = f64::from(avail.x.max(10.0)) / w;
        let sy = f64::from(avail.y.max(10.0)) / h;
        let mut scale = sx.min(sy);
        if !(scale.is_finite() && scale > 0.0) {
            scale = 1.0;
        }
        self.scale = scale;
        self.center = [0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1])];
    }
}
