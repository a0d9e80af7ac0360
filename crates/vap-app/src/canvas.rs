//! The canvas: the demonstration, its encoding, the attention polygon and the VAP handles.
//!
//! World coordinates are data units of the two shown dims (y up); the view keeps an equal
//! aspect ratio. Dragging a VAP moves it; dragging the sink clones the trajectory (docs/method.md §7);
//! dragging the source shifts everything. Dragging the background pans, the wheel zooms. In
//! draw mode a press-move-release on the canvas records a new demonstration (`draw`).
//!
//! Everything is drawn through a [`Scene`] (the app keeps the last one), so figures export
//! exactly what is on screen.

use egui::{Align2, Color32, Pos2, Rect, Sense, Stroke, Vec2, pos2, vec2};

use crate::analysis::curvature::CurvatureState;
use crate::document::Command;
use crate::draw::Stroke as DrawnStroke;
use crate::figure::{Prim, Scene};
pub use crate::format::{nice_step, short_num};
pub use crate::style::{HANDLE_RADIUS, HandleOnScreen, Palette, palette, point_label};
use crate::view::{Intent, Intents};
pub use crate::viewport::CanvasState;
use crate::viewport::Drag;
use vap_editor::Editor;

/// At most this many raw samples are drawn (decimated for drawing, never for fitting).
const MAX_DRAWN_SAMPLES: usize = 5000;

/// What the legend says about each curve, in plain words.
const LEGEND: [(&str, &str); 3] = [
    (
        "demonstration",
        "The recorded movement: the samples the encoding tries to reproduce.",
    ),
    (
        "encoding",
        "The curve the points P make through the basis: F ≈ P·A. It starts at the source, ends at the sink and is pulled toward each VAP.",
    ),
    (
        "attention polygon",
        "The attention polygon joins source, VAPs and sink in order. The curve follows it like a rubber band: where the polygon bends, the movement turns.",
    ),
];

/// What the canvas reads besides the model, and what it keeps: its view (pan, zoom, the
/// drag), draw mode and the stroke being drawn, κ for colouring the curve, whether labels show;
/// it writes the scene it drew (figures export it) and where each handle went.
#[derive(Debug)]
pub struct CanvasCtx<'a> {
    /// The model.
    pub editor: &'a Editor,
    /// The canvas's view.
    pub canvas: &'a mut CanvasState,
    /// Draw mode: a press-move-release records a new demonstration.
    pub draw_mode: bool,
    /// The stroke being drawn.
    pub stroke: &'a mut Option<DrawnStroke>,
    /// Colour the curve by κ (from `kappa`).
    pub colour_by_kappa: bool,
    /// κ of the current encoding.
    pub kappa: &'a CurvatureState,
    /// Show the points' labels.
    pub labels: bool,
    /// The scene drawn (written).
    pub canvas_scene: &'a mut Scene,
    /// Where each handle was drawn (written).
    pub handles_on_screen: &'a mut Vec<HandleOnScreen>,
}

/// The canvas view: draws into `app`'s outputs and returns what the user asked for.
pub fn canvas_ui(mut app: CanvasCtx<'_>, ui: &mut egui::Ui) -> Intents {
    let mut out = Intents::default();
    let app = &mut app;
    let (response, painter) = ui.allocate_painter(ui.available_size(), Sense::click_and_drag());
    let rect = response.rect;
    let old = app.canvas.rect;
    if old.is_positive() && (old.size() - rect.size()).length() > 0.5 && !app.canvas.user_moved {
        app.canvas.fit_requested = true;
    }
    app.canvas.rect = rect;
    let pal = palette(ui);
    let mut scene = Scene::new(rect);
    scene.push(Prim::Rect {
        rect,
        fill: pal.background,
    });
    let Some(derived) = app.editor.derived().as_ref() else {
        scene.push(Prim::Text {
            pos: rect.center(),
            anchor: Align2::CENTER_CENTER,
            text: "No demonstration loaded".into(),
            size: 16.0,
            color: pal.text,
            monospace: false,
        });
        scene.paint(&painter);
        *app.canvas_scene = scene;
        return out;
    };
    let [dx, dy] = app.editor.doc().view_dims;
    let f = derived.demo.positions();
    let m = f.ncols();
    let world = |c: usize| [f[(dx, c)], f[(dy, c)]];

    // Bounding box of the samples (not of the points: Bernstein's fly far away).
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for j in 0..m {
        let w = world(j);
        for k in 0..2 {
            lo[k] = lo[k].min(w[k]);
            hi[k] = hi[k].max(w[k]);
        }
    }
    if app.canvas.fit_requested || app.canvas.scale <= 0.0 {
        let points = &derived.points;
        let pts: Vec<[f64; 2]> = (0..points.ncols())
            .map(|i| [points[(dx, i)], points[(dy, i)]])
            .collect();
        let (flo, fhi) = view_box(lo, hi, &pts, derived.extent, app.canvas.fit_all);
        app.canvas.fit(flo, fhi);
        app.canvas.fit_requested = false;
        app.canvas.fit_all = false;
        app.canvas.user_moved = false;
    }

    // Zoom around the pointer (wheel or pinch); pan by dragging the background (not while
    // drawing: then a drag is a stroke).
    if let Some(hover) = response.hover_pos() {
        let (scroll, zoom) = ui.input(|i| (i.smooth_scroll_delta.y, i.zoom_delta()));
        let factor = f64::from(zoom) * (f64::from(scroll) * 0.002).exp();
        if (factor - 1.0).abs() > 1e-6 {
            let before = app.canvas.world_from_screen(hover);
            app.canvas.scale = (app.canvas.scale * factor).clamp(1e-12, 1e15);
            let after = app.canvas.world_from_screen(hover);
            app.canvas.center[0] += before[0] - after[0];
            app.canvas.center[1] += before[1] - after[1];
            app.canvas.user_moved = true;
        }
    }
    if !app.draw_mode && response.dragged() && app.canvas.drag.is_none() {
        let d = response.drag_delta();
        app.canvas.center[0] -= f64::from(d.x) / app.canvas.scale;
        app.canvas.center[1] += f64::from(d.y) / app.canvas.scale;
        app.canvas.user_moved = true;
    }
    if !app.draw_mode && response.double_clicked() {
        app.canvas.fit_requested = true;
    }

    let view = app.canvas.clone();
    crate::plots::record_rect(ui, "canvas", view.rect);
    grid_scene(
        &mut scene,
        &view,
        &pal,
        &app.editor.doc().demo.dims,
        [dx, dy],
    );

    // Raw samples, decimated for drawing.
    let stride = m.div_ceil(MAX_DRAWN_SAMPLES).max(1);
    let sample_pts: Vec<Pos2> = (0..m)
        .step_by(stride)
        .chain(std::iter::once(m - 1))
        .map(|j| view.screen_from_world(world(j)))
        .collect();
    if app.draw_mode {
        // Dots at the samples: their spacing shows the speed of the movement.
        for p in sample_pts.iter().step_by((sample_pts.len() / 1500).max(1)) {
            scene.push(Prim::Circle {
                center: *p,
                radius: 1.8,
                fill: pal.samples,
                stroke: Stroke::NONE,
            });
        }
    }
    let mut data_pts = sample_pts.clone();
    scene.push(Prim::Line {
        points: sample_pts,
        width: 1.5,
        color: pal.samples,
        dash: None,
    });

    // The encoding.
    let curve = &derived.curve;
    let curve_pts: Vec<Pos2> = (0..curve.ncols())
        .map(|j| view.screen_from_world([curve[(dx, j)], curve[(dy, j)]]))
        .collect();
    data_pts.extend(curve_pts.iter().step_by(4));
    scene.push(Prim::Line {
        points: curve_pts,
        width: 2.5,
        color: pal.curve,
        dash: None,
    });
    if app.colour_by_kappa
        && let (Ok(kappa), Some(range)) = (app.kappa.encoded.as_ref(), app.kappa.log_range)
    {
        let to_screen = |p: [f64; 2]| view.screen_from_world(p);
        crate::kappa::paint_curve(&mut scene, to_screen, curve, [dx, dy], kappa, range);
        crate::kappa::paint_scale(&mut scene, range, pal.text, pal.background);
    }

    // Attention polygon σ → VAPs → ζ.
    let points = derived.points.clone();
    let n = points.ncols() - 1;
    let pts_world: Vec<[f64; 2]> = (0..=n)
        .map(|i| [points[(dx, i)], points[(dy, i)]])
        .collect();
    let pts_screen: Vec<Pos2> = pts_world
        .iter()
        .map(|&w| view.screen_from_world(w))
        .collect();
    let clip = rect.expand(2000.0);
    let poly: Vec<Pos2> = pts_screen
        .iter()
        .map(|p| {
            pos2(
                p.x.clamp(clip.min.x, clip.max.x),
                p.y.clamp(clip.min.y, clip.max.y),
            )
        })
        .collect();
    // A periodic encoding's polygon is closed: its last point joins its first.
    let closed = app.editor.doc().family.is_closed();
    let mut poly = poly;
    if closed && let Some(&first) = poly.first() {
        poly.push(first);
    }
    scene.push(Prim::Line {
        points: poly,
        width: 1.2,
        color: pal.polygon.gamma_multiply(0.8),
        dash: Some((6.0, 4.0)),
    });

    data_pts.extend(pts_screen.iter().copied());
    let legend = legend_ui(ui, &mut scene, &pal, app.draw_mode, &data_pts);
    app.canvas.legend_rect = legend;

    // Handles (later interactions win hit-testing over the background). In draw mode they are
    // shown but not grabbed: every press on the canvas starts a stroke.
    let current_rows = derived.points_rows();
    let inner = rect.shrink(HANDLE_RADIUS + 2.0);
    let visible: Vec<bool> = pts_screen
        .iter()
        .map(|p| inner.contains(*p) && p.x.is_finite() && p.y.is_finite())
        .collect();
    let groups = edge_groups(inner, legend, &pts_screen, &visible);
    let mut group_of = vec![None; n + 1];
    for (g, group) in groups.iter().enumerate() {
        for &i in &group.members {
            group_of[i] = Some(g);
        }
    }
    let mut on_screen = Vec::with_capacity(n + 1);
    let mut hovered = None;
    let mut command: Option<(Command, bool)> = None;
    let mut drag_ended = false;
    let mut labels = Vec::new();
    let mut point_labels: Vec<(usize, Pos2)> = Vec::new();
    let mut transient: Vec<(Pos2, f32, Color32, Stroke)> = Vec::new();
    // Draw VAPs first, then source and sink on top.
    let order: Vec<usize> = (1..n).chain([0, n]).collect();
    for &i in &order {
        let p = pts_screen[i];
        let group = group_of[i].map(|g| &groups[g]);
        let at = group.map_or(p, |g| g.at);
        on_screen.push(HandleOnScreen {
            index: i,
            x: at.x,
            y: at.y,
            visible: visible[i],
        });
        // A closed polygon has no source or sink: every point is a VAP.
        let colour = if closed { pal.vap } else { pal.handle(i, n) };
        let r = (!app.draw_mode).then(|| {
            let id = ui.scope_id().with(("vap-handle", i));
            let hit = Rect::from_center_size(at, Vec2::splat(2.0 * HANDLE_RADIUS + 4.0));
            ui.interact(hit, id, Sense::click_and_drag())
        });
        let active = r.as_ref().is_some_and(|r| r.hovered() || r.dragged());
        if active {
            hovered = Some(i);
        }
        if let Some(group) = group {
            // One marker and one label per group, drawn with its first member.
            if group.members.first() == Some(&i) {
                let colour = if group.members.iter().all(|&k| k == 0 || k == n) {
                    colour
                } else {
                    pal.vap
                };
                edge_marker(&mut scene, at, group.towards, colour, pal.outline);
                let far = distance_outside(pts_world[i], lo, hi);
                labels.push(group.label_prim(rect, legend, n, colour, far));
            }
        } else {
            // The scene (what figures export) holds the handle as it is; the hover and the
            // selection are transient and painted over it after the scene.
            let radius = HANDLE_RADIUS;
            let fill = if app.draw_mode {
                colour.gamma_multiply(0.5)
            } else {
                colour
            };
            scene.push(Prim::Circle {
                center: at,
                radius,
                fill,
                stroke: Stroke::new(1.5, pal.outline),
            });
            if active {
                transient.push((at, HANDLE_RADIUS + 2.0, fill, Stroke::new(1.5, pal.outline)));
            }
            if view.selected == Some(i) {
                transient.push((
                    at,
                    radius + 3.0,
                    Color32::TRANSPARENT,
                    Stroke::new(1.5, colour),
                ));
            }
            if app.labels {
                point_labels.push((i, at));
            }
        }
        let Some(r) = r else {
            continue;
        };
        let tip = match group {
            Some(g) => g.tooltip(n, &pts_world, lo, hi),
            None => handle_tooltip(i, n, &current_rows[i], [dx, dy]),
        };
        r.clone().on_hover_text(tip);
        if r.clicked() {
            app.canvas.selected = Some(i);
        }
        if r.drag_started() {
            // From where the button went down, not where the drag threshold was crossed: the
            // handle then follows the pointer's whole displacement.
            let pointer = ui
                .input(|inp| inp.pointer.press_origin())
                .or_else(|| r.interact_pointer_pos())
                .unwrap_or(at);
            let pw = view.world_from_screen(pointer);
            app.canvas.drag = Some(Drag {
                index: i,
                base: current_rows.clone(),
                grab: [pts_world[i][0] - pw[0], pts_world[i][1] - pw[1]],
            });
            app.canvas.selected = Some(i);
        }
        if r.dragged()
            && let (Some(drag), Some(pointer)) =
                (app.canvas.drag.as_ref(), r.interact_pointer_pos())
            && drag.index == i
        {
            let pw = view.world_from_screen(pointer);
            let target = [pw[0] + drag.grab[0], pw[1] + drag.grab[1]];
            let mut to = drag.base[i].clone();
            to[dx] = target[0];
            to[dy] = target[1];
            let cmd = Command::DragPoint { index: i, to };
            command = Some((cmd, !r.drag_started()));
        }
        if r.drag_stopped() {
            drag_ended = true;
        }
    }
    let handle_spots: Vec<Pos2> = (0..=n)
        .filter(|&i| visible[i])
        .map(|i| pts_screen[i])
        .collect();
    // Source and sink first: their labels take the best spots.
    point_labels.sort_by_key(|&(i, _)| (i != 0 && i != n, i));
    let placed = place_labels(&point_labels, n, closed, &handle_spots, legend, rect);
    for (r, text) in &placed {
        labels.push(Prim::Text {
            pos: r.min,
            anchor: Align2::LEFT_TOP,
            text: text.clone(),
            size: LABEL_SIZE,
            color: pal.text,
            monospace: false,
        });
    }
    app.canvas.label_rects = placed.into_iter().map(|(r, _)| r).collect();
    scene.prims.extend(labels);

    if app.draw_mode {
        let dims = &app.editor.doc().demo.dims;
        let names = if dx == dy {
            ["x".to_string(), "y".to_string()]
        } else {
            [dims[dx].clone(), dims[dy].clone()]
        };
        draw_stroke(app, &mut out, ui, &response, &view, names);
        if let Some(stroke) = app.stroke.as_ref() {
            let pts: Vec<Pos2> = stroke
                .positions()
                .iter()
                .map(|&w| view.screen_from_world(w))
                .collect();
            for p in &pts {
                scene.push(Prim::Circle {
                    center: *p,
                    radius: 2.2,
                    fill: pal.ink,
                    stroke: Stroke::NONE,
                });
            }
            scene.push(Prim::Line {
                points: pts,
                width: 2.0,
                color: pal.ink,
                dash: None,
            });
        }
        scene.push(Prim::Text {
            pos: pos2(rect.center().x, rect.top() + 8.0),
            anchor: Align2::CENTER_TOP,
            text: "Draw mode: press, draw a movement, release. Its timing counts too.".into(),
            size: 13.0,
            color: pal.ink,
            monospace: false,
        });
    }

    scene.paint(&painter);
    for (center, radius, fill, stroke) in transient {
        painter.circle(center, radius, fill, stroke);
    }
    *app.canvas_scene = scene;
    app.canvas.hovered = hovered;
    *app.handles_on_screen = on_screen;
    if let Some((cmd, continuing)) = command {
        out.run(cmd, continuing);
    }
    if drag_ended {
        match app.canvas.drag.take() {
            Some(drag) => out.push(Intent::DragEnded(drag.index)),
            None => out.push(Intent::EndGesture),
        }
    }
    out
}

/// Records a stroke while the pointer is down on the canvas; on release it becomes the
/// demonstration (one undo step), encoded at once.
fn draw_stroke(
    app: &mut CanvasCtx<'_>,
    out: &mut Intents,
    ui: &egui::Ui,
    response: &egui::Response,
    view: &CanvasState,
    dims: [String; 2],
) {
    let (time, pos) = ui.input(|i| (i.time, i.pointer.latest_pos()));
    let down = response.is_pointer_button_down_on();
    let world = pos.map(|p| view.world_from_screen(p));
    match (app.stroke.as_mut(), down, world) {
        (None, true, Some(w)) => *app.stroke = Some(DrawnStroke::begin(time, w, view.scale)),
        (Some(stroke), true, Some(w)) => {
            stroke.push(time, w);
        }
        (Some(stroke), false, w) => {
            if let Some(w) = w {
                stroke.push(time, w);
            }
            if let Some(stroke) = app.stroke.take() {
                out.push(Intent::FinishStroke(Box::new(stroke), dims));
            }
        }
        _ => {}
    }
}

/// The legend (top right), each entry with a tooltip in plain words; drawn into the scene so
/// figures carry it too.
/// Returns the rectangle it covers.
///
/// It goes in the corner of the canvas that covers the fewest of `data` (screen points of the
/// samples, the curve and the handles): top right unless that hides the data.
fn legend_ui(
    ui: &egui::Ui,
    scene: &mut Scene,
    pal: &Palette,
    draw_mode: bool,
    data: &[Pos2],
) -> Rect {
    let rect = scene.rect;
    let row = 18.0;
    let width = 150.0;
    let size = vec2(width + 10.0, row * LEGEND.len() as f32 + 4.0);
    let top = rect.top() + if draw_mode { 28.0 } else { 8.0 };
    let corners = [
        pos2(rect.right() - 6.0 - size.x, top),
        pos2(rect.left() + 48.0, top),
        pos2(rect.right() - 6.0 - size.x, rect.bottom() - 28.0 - size.y),
        pos2(rect.left() + 48.0, rect.bottom() - 28.0 - size.y),
    ];
    let covered = |min: Pos2| {
        let r = Rect::from_min_size(min, size).expand(6.0);
        data.iter().filter(|p| r.contains(**p)).count()
    };
    let mut best = corners[0];
    let mut best_count = covered(best);
    for c in &corners[1..] {
        let n = covered(*c);
        if n < best_count {
            (best, best_count) = (*c, n);
        }
    }
    let veil = Rect::from_min_size(best, size);
    let top_right = pos2(veil.right() - 4.0, veil.top() + 2.0);
    // A veil under the legend keeps it readable over the curves.
    scene.push(Prim::Rect {
        rect: veil,
        fill: pal.background.gamma_multiply(0.8),
    });
    for (k, (name, help)) in LEGEND.iter().enumerate() {
        let y = top_right.y + row * k as f32 + row * 0.5;
        let x0 = top_right.x - width;
        let (color, dash, w) = match k {
            0 => (pal.samples, None, 1.5),
            1 => (pal.curve, None, 2.5),
            _ => (pal.polygon, Some((6.0, 4.0)), 1.2),
        };
        scene.push(Prim::Line {
            points: vec![pos2(x0, y), pos2(x0 + 26.0, y)],
            width: w,
            color,
            dash,
        });
        scene.push(Prim::Text {
            pos: pos2(x0 + 32.0, y),
            anchor: Align2::LEFT_CENTER,
            text: (*name).into(),
            size: 12.0,
            color: pal.text,
            monospace: false,
        });
        let hit = Rect::from_min_size(pos2(x0, y - row * 0.5), vec2(width, row));
        ui.interact(hit, ui.scope_id().with(("legend", k)), Sense::hover())
            .on_hover_text(*help);
    }
    veil
}

/// The point labels' text size.
const LABEL_SIZE: f32 = 13.0;

/// Places the labels of `points` (index, handle centre) beside their handles: each at the first
/// of a ring of spots around its handle (right, left, above, below; then farther out) that
/// stays in `canvas` and overlaps no label placed before, no handle in `handles` and not the
/// legend. A label with no free spot takes its first spot on the canvas.
fn place_labels(
    points: &[(usize, Pos2)],
    n: usize,
    closed: bool,
    handles: &[Pos2],
    legend: Rect,
    canvas: Rect,
) -> Vec<(Rect, String)> {
    let mut placed: Vec<(Rect, String)> = Vec::with_capacity(points.len());
    let handle_box = |c: Pos2| Rect::from_center_size(c, Vec2::splat(2.0 * HANDLE_RADIUS));
    for &(i, at) in points {
        let text = if closed {
            format!("point {i}")
        } else {
            point_label(i, n)
        };
        // Width of proportional 13-point text, a little generous.
        let size = vec2(7.4 * text.chars().count() as f32 + 2.0, LABEL_SIZE + 3.0);
        let gap = HANDLE_RADIUS + 3.0;
        let mut spots = Vec::new();
        for ring in [0.0, 12.0, 26.0] {
            let g = gap + ring;
            spots.extend([
                at + vec2(g, -size.y - 2.0),
                at + vec2(g, 2.0),
                at + vec2(-g - size.x, -size.y - 2.0),
                at + vec2(-g - size.x, 2.0),
                at + vec2(-0.5 * size.x, -g - size.y),
                at + vec2(-0.5 * size.x, g),
                at + vec2(g, -0.5 * size.y),
                at + vec2(-g - size.x, -0.5 * size.y),
            ]);
        }
        let rects: Vec<Rect> = spots
            .into_iter()
            .map(|min| Rect::from_min_size(min, size))
            .filter(|r| canvas.contains_rect(*r))
            .collect();
        let free = |r: &Rect| {
            !r.intersects(legend)
                && placed.iter().all(|(p, _)| !p.intersects(*r))
                && handles.iter().all(|h| !handle_box(*h).intersects(*r))
        };
        let chosen = rects
            .iter()
            .find(|r| free(r))
            .or_else(|| rects.first())
            .copied()
            .unwrap_or_else(|| Rect::from_min_size(at + vec2(gap, 2.0), size));
        placed.push((chosen, text));
    }
    placed
}

/// Where a ray from the centre of `rect` to `p` leaves `rect`.
fn edge_point(rect: Rect, p: Pos2) -> Pos2 {
    let c = rect.center();
    let d = p - c;
    if !(d.x.is_finite() && d.y.is_finite()) || d.length() < 1e-3 {
        return c;
    }
    let tx = if d.x.abs() > 1e-6 {
        (rect.width() * 0.5) / d.x.abs()
    } else {
        f32::INFINITY
    };
    let ty = if d.y.abs() > 1e-6 {
        (rect.height() * 0.5) / d.y.abs()
    } else {
        f32::INFINITY
    };
    c + d * tx.min(ty).min(1.0)
}

fn edge_marker(scene: &mut Scene, at: Pos2, towards: Pos2, colour: Color32, outline: Color32) {
    let dir = (towards - at).normalized();
    let dir = if dir.x.is_finite() {
        dir
    } else {
        vec2(1.0, 0.0)
    };
    let side = vec2(-dir.y, dir.x);
    let tip = at + dir * 7.0;
    let a = at - dir * 5.0 + side * 6.0;
    let b = at - dir * 5.0 - side * 6.0;
    scene.push(Prim::Polygon {
        points: vec![tip, a, b],
        fill: colour,
        stroke: Stroke::new(1.0, outline),
    });
}

/// Handles outside the view, drawn as one marker on the canvas edge where the ray from the
/// centre toward them leaves it. Handles whose markers would be closer than
/// [`GROUP_SPACING`] share one, so a crowd of far VAPs is one readable marker.
#[derive(Debug, Clone, PartialEq)]
struct EdgeGroup {
    /// Point indices, in increasing order.
    members: Vec<usize>,
    /// The marker's centre, on the border of the inner rectangle, never under the legend.
    at: Pos2,
    /// Where the marker points: the first member's screen position.
    towards: Pos2,
}

/// Markers closer than this (screen points, along the edge) are one group.
const GROUP_SPACING: f32 = 22.0;

/// The position of `p` (on the border of `r`) along the border, clockwise from the top left.
fn perimeter_position(r: Rect, p: Pos2) -> f32 {
    let (w, h) = (r.width(), r.height());
    let near = |a: f32, b: f32| (a - b).abs() < 0.5;
    if near(p.y, r.top()) {
        p.x - r.left()
    } else if near(p.x, r.right()) {
        w + (p.y - r.top())
    } else if near(p.y, r.bottom()) {
        w + h + (r.right() - p.x)
    } else {
        2.0 * w + h + (r.bottom() - p.y)
    }
}

/// Moves a marker on the border of `inner` out from under the legend: along its edge to the
/// nearer side of the legend that is on the canvas.
fn clear_of_legend(inner: Rect, legend: Rect, at: Pos2) -> Pos2 {
    let k = legend.expand(HANDLE_RADIUS + 4.0);
    if !k.contains(at) {
        return at;
    }
    let nearer = |v: f32, lo: f32, hi: f32, min: f32, max: f32| {
        let lo_ok = lo >= min;
        let hi_ok = hi <= max;
        let go_lo = match (lo_ok, hi_ok) {
            (true, false) => true,
            (false, true) => false,
            _ => (v - lo).abs() <= (hi - v).abs(),
        };
        (if go_lo { lo } else { hi }).clamp(min, max)
    };
    let on_vertical_edge = (at.x - inner.right()).abs() < 0.5 || (at.x - inner.left()).abs() < 0.5;
    if on_vertical_edge {
        pos2(
            at.x,
            nearer(at.y, k.top(), k.bottom(), inner.top(), inner.bottom()),
        )
    } else {
        pos2(
            nearer(at.x, k.left(), k.right(), inner.left(), inner.right()),
            at.y,
        )
    }
}

/// The groups of the handles that are not `visible`.
fn edge_groups(inner: Rect, legend: Rect, screen: &[Pos2], visible: &[bool]) -> Vec<EdgeGroup> {
    let mut out: Vec<(f32, usize, Pos2)> = screen
        .iter()
        .zip(visible)
        .enumerate()
        .filter(|(_, (_, v))| !**v)
        .map(|(i, (p, _))| {
            let at = clear_of_legend(inner, legend, edge_point(inner, *p));
            (perimeter_position(inner, at), i, at)
        })
        .collect();
    out.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    let mut groups: Vec<(Vec<(f32, usize, Pos2)>,)> = Vec::new();
    for item in out {
        match groups.last_mut() {
            Some((g,)) if g.last().is_some_and(|last| item.0 - last.0 < GROUP_SPACING) => {
                g.push(item);
            }
            _ => groups.push((vec![item],)),
        }
    }
    groups
        .into_iter()
        .map(|(g,)| {
            let (_, _, at) = g[g.len() / 2];
            let mut members: Vec<usize> = g.iter().map(|x| x.1).collect();
            members.sort_unstable();
            EdgeGroup {
                towards: screen[members[0]],
                members,
                at,
            }
        })
        .collect()
}

impl EdgeGroup {
    /// "p4 12.3" for one point (how far it lies beyond the movement's box); "p3, p5" for two;
    /// "p3…p9 ×5" for more.
    fn label(&self, n: usize, far: f64) -> String {
        match self.members.as_slice() {
            [one] => format!("{} {}", point_name(*one, n), short_num(far)),
            [a, b] => format!("{}, {}", point_name(*a, n), point_name(*b, n)),
            [first, .., last] => format!(
                "{}…{} ×{}",
                point_name(*first, n),
                point_name(*last, n),
                self.members.len()
            ),
            [] => String::new(),
        }
    }

    /// The label beside the marker, inward from the edge it sits on, kept inside `rect` and off
    /// the legend.
    /// `far`: how far the first member lies beyond the movement's box.
    fn label_prim(&self, rect: Rect, legend: Rect, n: usize, colour: Color32, far: f64) -> Prim {
        let text = self.label(n, far);
        let size = 11.0;
        // Width estimate of proportional 11-point text; the clamp below needs no exact value.
        let width = 6.2 * text.chars().count() as f32;
        let height = size + 2.0;
        let inner = rect.shrink(HANDLE_RADIUS + 2.0);
        let side = if (self.at.x - inner.right()).abs() < 0.5 {
            vec2(-1.0, 0.0)
        } else if (self.at.x - inner.left()).abs() < 0.5 {
            vec2(1.0, 0.0)
        } else if (self.at.y - inner.top()).abs() < 0.5 {
            vec2(0.0, 1.0)
        } else {
            vec2(0.0, -1.0)
        };
        let centre =
            self.at + side * (14.0 + 0.5 * width * side.x.abs() + 0.5 * height * side.y.abs());
        let half = vec2(0.5 * width, 0.5 * height);
        let room = rect.shrink2(half + vec2(2.0, 2.0));
        let mut c = pos2(
            centre.x.clamp(room.left(), room.right().max(room.left())),
            centre.y.clamp(room.top(), room.bottom().max(room.top())),
        );
        if Rect::from_center_size(c, 2.0 * half).intersects(legend) {
            // Below the legend when there is room, else above it.
            let below = legend.bottom() + half.y + 4.0;
            c.y = if below <= room.bottom() {
                below
            } else {
                legend.top() - half.y - 4.0
            };
        }
        Prim::Text {
            pos: c,
            anchor: Align2::CENTER_CENTER,
            text,
            size,
            color: colour,
            monospace: false,
        }
    }

    /// Which points the marker stands for and how far each is beyond the movement's box.
    fn tooltip(&self, n: usize, world: &[[f64; 2]], lo: [f64; 2], hi: [f64; 2]) -> String {
        let mut lines = vec![if self.members.len() == 1 {
            "Outside the view, in the direction of the arrow. The number is how far it lies beyond the box around the movement, in the movement's units:".to_string()
        } else {
            format!(
                "{} points outside the view, in the direction of the arrow, with how far each lies beyond the box around the movement (in the movement's units):",
                self.members.len()
            )
        }];
        for &i in &self.members {
            lines.push(format!(
                "  {}: {}",
                point_label(i, n),
                short_num(distance_outside(world[i], lo, hi))
            ));
        }
        lines.push("Drag the arrow to pull the point in, or use \"Show all VAPs\" to zoom out to every point. The near fit keeps every VAP beside the movement.".into());
        lines.join("\n")
    }
}

/// The box "Fit view" shows: the samples' box (`lo`, `hi`) grown to hold each point within half
/// the larger of the path's extent and the box's diagonal of it — every point of the near
/// fit, whose reach is at most half the extent — or every finite point when `all`.
pub fn view_box(
    lo: [f64; 2],
    hi: [f64; 2],
    points: &[[f64; 2]],
    extent: f64,
    all: bool,
) -> ([f64; 2], [f64; 2]) {
    let diag = ((hi[0] - lo[0]).powi(2) + (hi[1] - lo[1]).powi(2)).sqrt();
    let allowed = 0.5 * extent.max(diag);
    let (mut flo, mut fhi) = (lo, hi);
    for p in points {
        if !(p[0].is_finite() && p[1].is_finite()) {
            continue;
        }
        if all || distance_outside(*p, lo, hi) <= allowed {
            for k in 0..2 {
                flo[k] = flo[k].min(p[k]);
                fhi[k] = fhi[k].max(p[k]);
            }
        }
    }
    (flo, fhi)
}

fn distance_outside(w: [f64; 2], lo: [f64; 2], hi: [f64; 2]) -> f64 {
    let ox = (lo[0] - w[0]).max(w[0] - hi[0]).max(0.0);
    let oy = (lo[1] - w[1]).max(w[1] - hi[1]).max(0.0);
    (ox * ox + oy * oy).sqrt()
}

fn point_name(i: usize, n: usize) -> String {
    if i == 0 {
        "σ".into()
    } else if i == n {
        "ζ".into()
    } else {
        format!("p{i}")
    }
}

fn handle_tooltip(i: usize, n: usize, p: &[f64], dims: [usize; 2]) -> String {
    let what = if i == 0 {
        "The source: where the movement starts. Drag it to move the whole movement."
    } else if i == n {
        "The sink: where the movement ends. Drag it to clone the movement to a new end point; its shape is kept."
    } else {
        "A virtual attention point (VAP): the movement is pulled toward it while it passes by. Drag it to reshape the curve nearby."
    };
    format!(
        "{} ({}, {})\n{what}",
        point_label(i, n),
        short_num(p[dims[0]]),
        short_num(p[dims[1]])
    )
}

fn grid_scene(
    scene: &mut Scene,
    view: &CanvasState,
    pal: &Palette,
    dims: &[String],
    dd: [usize; 2],
) {
    let rect = view.rect;
    let a = view.world_from_screen(rect.left_bottom());
    let b = view.world_from_screen(rect.right_top());
    let tick = |scene: &mut Scene, pos: Pos2, v: f64| {
        scene.push(Prim::Text {
            pos,
            anchor: Align2::LEFT_BOTTOM,
            text: short_num(v),
            size: 10.0,
            color: pal.samples,
            monospace: true,
        });
    };
    for axis in 0..2 {
        let (lo, hi) = (a[axis].min(b[axis]), a[axis].max(b[axis]));
        let px = if axis == 0 {
            rect.width()
        } else {
            rect.height()
        };
        let step = nice_step(hi - lo, f64::from(px / 90.0));
        let first = (lo / step).ceil() as i64;
        let last = (hi / step).floor() as i64;
        if last - first > 200 {
            continue;
        }
        for k in first..=last {
            let v = k as f64 * step;
            if axis == 0 {
                let x = view.screen_from_world([v, 0.0]).x;
                scene.push(Prim::Line {
                    points: vec![pos2(x, rect.top()), pos2(x, rect.bottom())],
                    width: 1.0,
                    color: pal.grid,
                    dash: None,
                });
                tick(scene, pos2(x + 2.0, rect.bottom() - 2.0), v);
            } else {
                let y = view.screen_from_world([0.0, v]).y;
                scene.push(Prim::Line {
                    points: vec![pos2(rect.left(), y), pos2(rect.right(), y)],
                    width: 1.0,
                    color: pal.grid,
                    dash: None,
                });
                tick(scene, pos2(rect.left() + 2.0, y - 2.0), v);
            }
        }
    }
    let name = |i: usize| dims.get(i).cloned().unwrap_or_default();
    scene.push(Prim::Text {
        pos: pos2(rect.right() - 4.0, rect.bottom() - 14.0),
        anchor: Align2::RIGHT_BOTTOM,
        text: name(dd[0]),
        size: 12.0,
        color: pal.text,
        monospace: false,
    });
    scene.push(Prim::Text {
        pos: pos2(rect.left() + 4.0, rect.top() + 4.0),
        anchor: Align2::LEFT_TOP,
        text: name(dd[1]),
        size: 12.0,
        color: pal.text,
        monospace: false,
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn transforms_round_trip() {
        let mut v = CanvasState {
            rect: Rect::from_min_size(pos2(10.0, 20.0), vec2(400.0, 300.0)),
            ..Default::default()
        };
        v.fit([0.0, 0.0], [4.0, 3.0]);
        let w = [1.25, 2.5];
        let back = v.world_from_screen(v.screen_from_world(w));
        assert!((back[0] - w[0]).abs() < 1e-4 && (back[1] - w[1]).abs() < 1e-4);
        // y is up.
        assert!(v.screen_from_world([0.0, 3.0]).y < v.screen_from_world([0.0, 0.0]).y);
    }

    #[test]
    fn edge_point_stays_on_the_border() {
        let r = Rect::from_min_size(pos2(0.0, 0.0), vec2(100.0, 50.0));
        let e = edge_point(r, pos2(1e9, 25.0));
        assert!((e.x - 100.0).abs() < 1e-3 && (e.y - 25.0).abs() < 1e-3);
        assert_eq!(short_num(1234.5), "1234.5");
        assert_eq!(short_num(2.0e7), "2.00e7");
    }
}
