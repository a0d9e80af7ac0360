//! The 3-D view: three dims of the demonstration under an orbit camera (glam), with the
//! encoding, the attention polygon and the handles.
//!
//! The projection is orthographic, so distances in the view plane are data units times one
//! scale and a handle follows the pointer exactly: dragging a handle moves its point in the
//! plane through it that faces the viewer (its depth stays), with the same edits as the canvas
//! (a VAP moves, the sink clones, the source shifts). Dragging the background orbits (yaw
//! about the third dim, pitch clamped to ±90°), the wheel zooms, a double click resets the view.

use std::f64::consts::FRAC_PI_2;

use egui::{Align2, Color32, FontId, Pos2, Rect, Sense, Shape, Stroke, Vec2, pos2, vec2};
use glam::{DMat3, DVec3};

use super::common::{AnalysisWindow, Shared, decimated};
use crate::document::Command;
use crate::format::short_num;
use crate::style::{HANDLE_RADIUS, HandleOnScreen, palette, point_label};
use crate::view::{Intent, Intents, Model};

/// The view when the window opens: a three-quarter view from above.
pub const DEFAULT_YAW: f64 = -0.6;
/// See [`DEFAULT_YAW`].
pub const DEFAULT_PITCH: f64 = 0.45;
/// Radians of orbit per point of background drag.
const ORBIT_SPEED: f64 = 0.01;
/// At most this many raw samples are drawn (decimated for drawing, never for fitting).
const MAX_DRAWN_SAMPLES: usize = 4000;

/// An orthographic orbit camera: world (data units of the three dims) → screen points.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    /// World → view rotation (view x right, y up, z toward the viewer).
    rotation: DMat3,
    /// The world point at the centre of the view.
    center: DVec3,
    /// Screen points per world unit.
    scale: f64,
    /// Where `center` appears on screen.
    origin: Pos2,
}

impl Camera {
    /// Looking at `center` from yaw (about world z) and pitch (0: level, π/2: from above).
    pub fn new(yaw: f64, pitch: f64, center: DVec3, scale: f64, origin: Pos2) -> Self {
        let rotation = DMat3::from_rotation_x(pitch - FRAC_PI_2) * DMat3::from_rotation_z(-yaw);
        Self {
            rotation,
            center,
            scale,
            origin,
        }
    }

    /// Screen position and depth (larger: nearer the viewer) of a world point.
    pub fn project(&self, w: DVec3) -> (Pos2, f64) {
        let v = self.rotation * (w - self.center);
        (
            pos2(
                self.origin.x + (v.x * self.scale) as f32,
                self.origin.y - (v.y * self.scale) as f32,
            ),
            v.z,
        )
    }

    /// The world displacement in the view plane that moves a point by `delta` on screen.
    pub fn world_delta(&self, delta: Vec2) -> DVec3 {
        let v = DVec3::new(
            f64::from(delta.x) / self.scale,
            -f64::from(delta.y) / self.scale,
            0.0,
        );
        self.rotation.transpose() * v
    }

    /// The unit world direction toward the viewer (a view-plane drag never moves along it).
    pub fn toward_viewer(&self) -> DVec3 {
        self.rotation.transpose() * DVec3::Z
    }
}

/// A handle drag in progress: the camera is frozen for its length.
#[derive(Debug, Clone, PartialEq)]
struct HandleDrag {
    index: usize,
    base: Vec<Vec<f64>>,
    camera: Camera,
    press: Pos2,
}

/// State of the 3-D view.
#[derive(Debug, Clone, PartialEq)]
pub struct OrbitState {
    /// The dims on the world x, y and z axes.
    pub dims: [usize; 3],
    /// Yaw about the z axis, radians.
    pub yaw: f64,
    /// Pitch, radians in [−π/2, π/2].
    pub pitch: f64,
    /// Zoom on top of the fit.
    pub zoom: f64,
    /// The camera of the last frame.
    pub camera: Option<Camera>,
    /// The handles as drawn last frame (screen points), source and sink included.
    pub handles_on_screen: Vec<HandleOnScreen>,
    /// The view's rectangle last frame.
    pub rect: Rect,
    /// The orientation frames drawn last frame (a pose's data only).
    pub frames: Vec<PoseFrame>,
    drag: Option<HandleDrag>,
}

/// How many orientation frames are drawn along a pose's decoded curve.
pub const POSE_FRAMES: usize = 8;

/// One orientation frame along a pose's curve: where it is and its axes in world coordinates
/// (the columns of the decoded rotation, in the view's axis order).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseFrame {
    /// The normalised time t ∈ [0, 1] of the curve point it is drawn at.
    pub t: f64,
    /// The origin, in world (data) coordinates.
    pub origin: DVec3,
    /// The rotation's x, y and z axes in world coordinates.
    pub axes: [DVec3; 3],
}

impl Default for OrbitState {
    fn default() -> Self {
        Self {
            dims: [0, 1, 2],
            yaw: DEFAULT_YAW,
            pitch: DEFAULT_PITCH,
            zoom: 1.0,
            camera: None,
            handles_on_screen: Vec::new(),
            rect: Rect::NOTHING,
            frames: Vec::new(),
            drag: None,
        }
    }
}

impl OrbitState {
    /// Orbits by a background drag of `delta` screen points.
    pub fn orbit(&mut self, delta: Vec2) {
        self.yaw += f64::from(delta.x) * ORBIT_SPEED;
        self.pitch = (self.pitch + f64::from(delta.y) * ORBIT_SPEED).clamp(-FRAC_PI_2, FRAC_PI_2);
    }

    /// Back to the default view.
    pub fn reset_view(&mut self) {
        self.yaw = DEFAULT_YAW;
        self.pitch = DEFAULT_PITCH;
        self.zoom = 1.0;
    }
}

impl AnalysisWindow for OrbitState {
    fn title(&self) -> &'static str {
        "3-D view"
    }

    fn hover(&self) -> &'static str {
        "Three dims under an orbit camera; drag handles in the view plane"
    }

    fn size(&self) -> [f32; 2] {
        [460.0, 460.0]
    }

    fn ui(
        &mut self,
        ui: &mut egui::Ui,
        model: &Model<'_>,
        _shared: &mut Shared<'_>,
        out: &mut Intents,
    ) {
        contents_ui(self, model, out, ui);
    }
}

/// The colours of a frame's x, y and z axes (red, green, blue, muted for both themes).
const FRAME_COLOURS: [Color32; 3] = [
    Color32::from_rgb(214, 69, 65),
    Color32::from_rgb(60, 160, 80),
    Color32::from_rgb(66, 120, 214),
];

/// [`POSE_FRAMES`] frames evenly along the decoded `curve` (at the normalised times `grid`), for a pose whose position dims (the
/// three before its orientation's, as a pose is read) are the view's three dims in any order;
/// none otherwise. Each axis is the decoded rotation's column, its entries ordered as the
/// view's axes.
pub fn pose_frames(
    orientation: Option<&vap_core::rotation::Orientation>,
    dims: [usize; 3],
    grid: &[f64],
    curve: &nalgebra::DMatrix<f64>,
) -> Vec<PoseFrame> {
    let Some(o) = orientation else {
        return Vec::new();
    };
    let Some(first) = o.first_dim.checked_sub(3) else {
        return Vec::new();
    };
    let Some(rows) = dims
        .iter()
        .map(|&k| k.checked_sub(first).filter(|&r| r < 3))
        .collect::<Option<Vec<usize>>>()
    else {
        return Vec::new();
    };
    if rows[0] == rows[1] || rows[1] == rows[2] || rows[0] == rows[2] {
        return Vec::new();
    }
    let m = curve.ncols();
    if m < 2 || curve.nrows() < o.dims().end || grid.len() != m {
        return Vec::new();
    }
    (0..POSE_FRAMES)
        .map(|k| {
            let j = k * (m - 1) / (POSE_FRAMES - 1);
            let column: Vec<f64> = curve.column(j).iter().copied().collect();
            let r = o.rotation_at(&column);
            let axes =
                [0, 1, 2].map(|c| DVec3::new(r[(rows[0], c)], r[(rows[1], c)], r[(rows[2], c)]));
            PoseFrame {
                t: grid[j],
                origin: DVec3::new(column[dims[0]], column[dims[1]], column[dims[2]]),
                axes,
            }
        })
        .collect()
}

fn contents_ui(st: &mut OrbitState, model: &Model<'_>, out: &mut Intents, ui: &mut egui::Ui) {
    let d = model.editor.doc().dim_count();
    if d < 3 {
        ui.label(format!(
            "The 3-D view needs three dims; this demonstration has {d}. Open one with 3 or more \
             (the gallery's \"A suturing loop in 3-D\", or a JIGSAWS file)."
        ));
        st.handles_on_screen.clear();
        return;
    }
    let names = model.editor.doc().demo.dims.clone();
    if st.dims.iter().any(|&k| k >= d) {
        st.dims = [0, 1, 2];
    }
    ui.horizontal(|ui| {
        for (axis, label) in ["x", "y", "z"].iter().enumerate() {
            egui::ComboBox::new(("orbit-dim", axis), *label)
                .width(80.0)
                .selected_text(&names[st.dims[axis]])
                .show_ui(ui, |ui| {
                    for (k, name) in names.iter().enumerate() {
                        ui.selectable_value(&mut st.dims[axis], k, name);
                    }
                });
        }
        if ui.button("Reset view").clicked() {
            st.reset_view();
        }
    });
    ui.weak("Drag: orbit · wheel: zoom · drag a handle: move it in the view plane");
    view_ui(st, model, out, ui);
    if let Some(o) = model
        .editor
        .derived()
        .as_ref()
        .and_then(|d| d.demo.orientation())
    {
        let turn = o.dims();
        let names = &model.editor.doc().demo.dims[turn];
        if st.frames.is_empty() {
            ui.weak(format!(
                "This pose's orientation ({}) shows as frames when x, y and z are its three \
                 position dims.",
                names.join(", ")
            ));
        } else {
            ui.weak(format!(
                "Frames: the decoded orientation ({}) at {POSE_FRAMES} points, x red, y green, \
                 z blue; dragging a handle's orientation dims turns them, and they stay rotations.",
                names.join(", ")
            ));
        }
    }
}

fn view_ui(st: &mut OrbitState, model: &Model<'_>, out: &mut Intents, ui: &mut egui::Ui) {
    let size = ui.available_size().max(vec2(240.0, 240.0));
    let (response, painter) = ui.allocate_painter(size, Sense::click_and_drag());
    let rect = response.rect;
    st.rect = rect;
    let pal = palette(ui);
    painter.rect_filled(rect, 0.0, pal.background);
    let Some(derived) = model.editor.derived().as_ref() else {
        return;
    };
    let dims = st.dims;
    let f = derived.demo.positions();
    let m = f.ncols();
    let world = |c: usize| DVec3::new(f[(dims[0], c)], f[(dims[1], c)], f[(dims[2], c)]);
    let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
    for j in 0..m {
        lo = lo.min(world(j));
        hi = hi.max(world(j));
    }
    let radius = (0.5 * (hi - lo).length()).max(1e-12);

    // Orbit, zoom and reset (the camera of a handle drag stays frozen).
    if st.drag.is_none() && response.dragged() {
        st.orbit(response.drag_delta());
    }
    if response.hovered() {
        let (scroll, zoom) = ui.input(|i| (i.smooth_scroll_delta.y, i.zoom_delta()));
        let factor = f64::from(zoom) * (f64::from(scroll) * 0.002).exp();
        st.zoom = (st.zoom * factor).clamp(1e-3, 1e6);
    }
    if response.double_clicked() {
        st.reset_view();
    }
    let scale = 0.45 * f64::from(rect.width().min(rect.height())) / radius * st.zoom;
    let camera = match &st.drag {
        Some(drag) => drag.camera,
        None => Camera::new(st.yaw, st.pitch, 0.5 * (lo + hi), scale, rect.center()),
    };
    st.camera = Some(camera);
    let painter = painter.with_clip_rect(rect);

    // A grid on the floor of the box (the lowest z), four cells a side.
    let floor = Stroke::new(0.6, pal.grid);
    for k in 0..=4 {
        let u = f64::from(k) / 4.0;
        let x = lo.x + u * (hi.x - lo.x);
        let y = lo.y + u * (hi.y - lo.y);
        painter.line_segment(
            [
                camera.project(DVec3::new(x, lo.y, lo.z)).0,
                camera.project(DVec3::new(x, hi.y, lo.z)).0,
            ],
            floor,
        );
        painter.line_segment(
            [
                camera.project(DVec3::new(lo.x, y, lo.z)).0,
                camera.project(DVec3::new(hi.x, y, lo.z)).0,
            ],
            floor,
        );
    }
    // Axes from the low corner of the box, one per dim, labelled with the range they span.
    let corner = camera.project(lo).0;
    for (axis, unit) in [DVec3::X, DVec3::Y, DVec3::Z].into_iter().enumerate() {
        let end = camera.project(lo + unit * (hi - lo)).0;
        painter.line_segment(
            [corner, end],
            Stroke::new(1.0, pal.grid.gamma_multiply(2.0)),
        );
        let (a, b) = (lo.to_array()[axis], hi.to_array()[axis]);
        painter.text(
            end,
            Align2::LEFT_BOTTOM,
            format!(
                "{} {} … {}",
                model.editor.doc().demo.dims[dims[axis]],
                short_num(a),
                short_num(b)
            ),
            FontId::proportional(12.0),
            pal.text,
        );
    }

    let sample_pts: Vec<Pos2> = decimated(m, MAX_DRAWN_SAMPLES)
        .map(|j| camera.project(world(j)).0)
        .collect();
    painter.add(Shape::line(sample_pts, Stroke::new(1.5, pal.samples)));
    let curve = &derived.curve;
    let curve_pts: Vec<Pos2> = (0..curve.ncols())
        .map(|j| {
            let w = DVec3::new(
                curve[(dims[0], j)],
                curve[(dims[1], j)],
                curve[(dims[2], j)],
            );
            camera.project(w).0
        })
        .collect();
    painter.add(Shape::line(curve_pts, Stroke::new(2.5, pal.curve)));
    st.frames = pose_frames(derived.demo.orientation(), dims, &derived.grid, curve);
    let length = 0.16 * radius;
    for frame in &st.frames {
        let origin = camera.project(frame.origin).0;
        for (axis, colour) in frame.axes.iter().zip(FRAME_COLOURS) {
            let end = camera.project(frame.origin + *axis * length).0;
            painter.line_segment([origin, end], Stroke::new(2.0, colour));
        }
    }

    let points = &derived.points;
    let n = points.ncols() - 1;
    let projected: Vec<(Pos2, f64)> = (0..=n)
        .map(|i| {
            let w = DVec3::new(
                points[(dims[0], i)],
                points[(dims[1], i)],
                points[(dims[2], i)],
            );
            camera.project(w)
        })
        .collect();
    let clip = rect.expand(2000.0);
    let poly: Vec<Pos2> = projected
        .iter()
        .map(|(p, _)| {
            pos2(
                p.x.clamp(clip.min.x, clip.max.x),
                p.y.clamp(clip.min.y, clip.max.y),
            )
        })
        .collect();
    painter.extend(Shape::dashed_line(
        &poly,
        Stroke::new(1.2, pal.polygon.gamma_multiply(0.8)),
        6.0,
        4.0,
    ));

    // Handles, far to near (nearer ones win hit-testing: egui gives the last interaction).
    let mut order: Vec<usize> = (0..=n).collect();
    order.sort_by(|&a, &b| projected[a].1.total_cmp(&projected[b].1));
    let base = derived.points_rows();
    let mut on_screen = Vec::with_capacity(n + 1);
    let mut command = None;
    let mut drag_ended = false;
    let inner = rect.shrink(HANDLE_RADIUS + 2.0);
    for &i in &order {
        let at = projected[i].0;
        let visible = inner.contains(at);
        on_screen.push(HandleOnScreen {
            index: i,
            x: at.x,
            y: at.y,
            visible,
        });
        if !visible {
            continue;
        }
        let colour = pal.handle(i, n);
        let id = ui.scope_id().with(("orbit-handle", i));
        let hit = Rect::from_center_size(at, Vec2::splat(2.0 * HANDLE_RADIUS + 4.0));
        let r = ui.interact(hit, id, Sense::click_and_drag());
        let active = r.hovered() || r.dragged();
        let radius = if active {
            HANDLE_RADIUS + 2.0
        } else {
            HANDLE_RADIUS
        };
        painter.circle(at, radius, colour, Stroke::new(1.5, pal.outline));
        if active {
            painter.text(
                at + vec2(9.0, -9.0),
                Align2::LEFT_BOTTOM,
                point_label(i, n),
                FontId::proportional(13.0),
                pal.text,
            );
        }
        if r.drag_started() {
            let press = ui
                .input(|inp| inp.pointer.press_origin())
                .or_else(|| r.interact_pointer_pos())
                .unwrap_or(at);
            st.drag = Some(HandleDrag {
                index: i,
                base: base.clone(),
                camera,
                press,
            });
        }
        if r.dragged()
            && let (Some(drag), Some(pointer)) = (st.drag.as_ref(), r.interact_pointer_pos())
            && drag.index == i
        {
            let delta = drag.camera.world_delta(pointer - drag.press);
            let mut to = drag.base[i].clone();
            for (axis, &k) in dims.iter().enumerate() {
                to[k] += delta[axis];
            }
            command = Some((Command::DragPoint { index: i, to }, !r.drag_started()));
        }
        if r.drag_stopped() {
            drag_ended = true;
        }
    }
    if order.len() > 1 {
        let hint = Color32::from_gray(128);
        painter.text(
            rect.left_bottom() + vec2(6.0, -6.0),
            Align2::LEFT_BOTTOM,
            format!(
                "yaw {:.0}°  pitch {:.0}°",
                st.yaw.to_degrees(),
                st.pitch.to_degrees()
            ),
            FontId::proportional(11.0),
            hint,
        );
    }
    st.handles_on_screen = on_screen;
    if let Some((cmd, continuing)) = command {
        out.run(cmd, continuing);
    }
    if drag_ended {
        st.drag = None;
        out.push(Intent::EndGesture);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn camera(yaw: f64, pitch: f64) -> Camera {
        Camera::new(
            yaw,
            pitch,
            DVec3::new(1.0, 2.0, 3.0),
            10.0,
            pos2(100.0, 100.0),
        )
    }

    #[test]
    fn level_view_shows_x_right_and_z_up_and_top_view_shows_x_y() {
        let c = camera(0.0, 0.0);
        let (p, _) = c.project(DVec3::new(2.0, 2.0, 3.0));
        assert!(
            (p.x - 110.0).abs() < 1e-4 && (p.y - 100.0).abs() < 1e-4,
            "{p:?}"
        );
        let (p, _) = c.project(DVec3::new(1.0, 2.0, 4.0));
        assert!(
            (p.x - 100.0).abs() < 1e-4 && (p.y - 90.0).abs() < 1e-4,
            "{p:?}"
        );
        let top = camera(0.0, FRAC_PI_2);
        let (p, depth) = top.project(DVec3::new(1.0, 3.0, 3.0));
        assert!((p.y - 90.0).abs() < 1e-4, "y is up from above: {p:?}");
        assert!(depth.abs() < 1e-12);
        assert!((top.toward_viewer() - DVec3::Z).length() < 1e-12);
    }

    #[test]
    fn a_view_plane_drag_follows_the_pointer_and_keeps_depth() {
        for (yaw, pitch) in [(DEFAULT_YAW, DEFAULT_PITCH), (2.0, -1.2), (-3.0, 1.5)] {
            let c = camera(yaw, pitch);
            let w = DVec3::new(0.3, -4.0, 7.5);
            let (p, depth) = c.project(w);
            let delta = vec2(37.0, -12.5);
            let moved = w + c.world_delta(delta);
            let (q, depth2) = c.project(moved);
            assert!(
                (q - p - delta).length() < 1e-3,
                "{yaw} {pitch}: {:?}",
                q - p
            );
            assert!((depth2 - depth).abs() < 1e-12);
            assert!(c.world_delta(delta).dot(c.toward_viewer()).abs() < 1e-12);
        }
    }

    #[test]
    #[allow(clippy::float_cmp)] // clamped to the constant itself
    fn pitch_is_clamped() {
        let mut st = OrbitState::default();
        st.orbit(vec2(0.0, 1e6));
        assert_eq!(st.pitch, FRAC_PI_2);
        st.orbit(vec2(50.0, -1e6));
        assert_eq!(st.pitch, -FRAC_PI_2);
        assert!((st.yaw - (DEFAULT_YAW + 0.5)).abs() < 1e-12);
        st.reset_view();
        assert_eq!(st, OrbitState::default());
    }
}
