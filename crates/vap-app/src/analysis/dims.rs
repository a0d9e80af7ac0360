//! Small multiples: every dim of the demonstration over time, the encoding on top, and the
//! pair of dims the canvas shows. For JIGSAWS-size data (76 dims × 5000 frames) only the
//! visible rows are drawn, and the raw samples are decimated for drawing (min and max per
//! pixel-wide bucket, so spikes stay visible) — never for fitting.

use egui::{Align2, Color32, Pos2, Rect, Sense, Shape, Stroke, pos2, vec2};

use super::common::{AnalysisWindow, Shared};
use crate::document::Command;
use crate::format::short_num;
use crate::view::{Intent, Intents, Model};
use vap_editor::fingerprint::demo_fingerprint;

/// Buckets of the decimated raw series (two points each: min and max).
const BUCKETS: usize = 300;
/// Height of one row.
const ROW_HEIGHT: f32 = 58.0;

/// Decimated series of every dim, cached by demonstration.
#[derive(Debug, Default)]
pub struct DimsState {
    key: Option<u64>,
    /// Per dim: (t_norm, value) points of the min/max decimation.
    pub raw: Vec<Vec<[f64; 2]>>,
    /// Per dim: the value range of the samples.
    pub range: Vec<(f64, f64)>,
}

fn refresh(st: &mut DimsState, model: &Model<'_>) {
    let key = demo_fingerprint(&model.editor.doc().demo);
    if st.key == Some(key) {
        return;
    }
    let Some(d) = model.editor.derived().as_ref() else {
        return;
    };
    let f = d.demo.positions();
    let (dims, m) = f.shape();
    let t = &d.t_norm;
    st.raw = (0..dims)
        .map(|c| {
            let mut out = Vec::with_capacity(2 * BUCKETS);
            let per = m.div_ceil(BUCKETS).max(1);
            for start in (0..m).step_by(per) {
                let end = (start + per).min(m);
                let (mut lo, mut hi) = (start, start);
                for j in start..end {
                    if f[(c, j)] < f[(c, lo)] {
                        lo = j;
                    }
                    if f[(c, j)] > f[(c, hi)] {
                        hi = j;
                    }
                }
                let (a, b) = if lo <= hi { (lo, hi) } else { (hi, lo) };
                out.push([t[a], f[(c, a)]]);
                if b != a {
                    out.push([t[b], f[(c, b)]]);
                }
            }
            out
        })
        .collect();
    st.range = (0..dims)
        .map(|c| {
            let row = f.row(c);
            (row.min(), row.max())
        })
        .collect();
    st.key = Some(key);
}

impl AnalysisWindow for DimsState {
    fn title(&self) -> &'static str {
        "All dims"
    }

    fn hover(&self) -> &'static str {
        "Every dim over time with the encoding; pick the canvas dims"
    }

    fn size(&self) -> [f32; 2] {
        [420.0, 520.0]
    }

    fn update(&mut self, model: &Model<'_>, _shared: &mut Shared<'_>, _out: &mut Intents) -> bool {
        refresh(self, model);
        false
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

fn contents_ui(st: &mut DimsState, model: &Model<'_>, out: &mut Intents, ui: &mut egui::Ui) {
    let d = model.editor.doc().dim_count();
    let [vx, vy] = model.editor.doc().view_dims;
    ui.label(format!(
        "{d} dims × {} samples; canvas shows {} (x) and {} (y)",
        model.editor.doc().demo.t.len(),
        model.editor.doc().demo.dims[vx],
        model.editor.doc().demo.dims[vy]
    ));
    let mut pick = None;
    let names = model.editor.doc().demo.dims.clone();
    egui::ScrollArea::vertical()
        .auto_shrink([false, false])
        .show_rows(ui, ROW_HEIGHT, d, |ui, rows| {
            for c in rows {
                ui.horizontal(|ui| {
                    ui.vertical(|ui| {
                        ui.set_width(90.0);
                        ui.label(&names[c]);
                        ui.horizontal(|ui| {
                            if ui
                                .selectable_label(vx == c, "to x")
                                .on_hover_text(format!("Show {} on the canvas's x axis", names[c]))
                                .clicked()
                            {
                                pick = Some([c, vy]);
                            }
                            if ui
                                .selectable_label(vy == c, "to y")
                                .on_hover_text(format!("Show {} on the canvas's y axis", names[c]))
                                .clicked()
                            {
                                pick = Some([vx, c]);
                            }
                        });
                    });
                    let size = vec2(ui.available_width().max(60.0), ROW_HEIGHT - 6.0);
                    let (rect, _) = ui.allocate_exact_size(size, Sense::hover());
                    paint_cell(st, model, ui, rect, c);
                });
            }
        });
    if let Some(dims) = pick {
        out.run(Command::SetViewDims(dims), false);
        out.push(Intent::FitView);
    }
}

fn paint_cell(st: &DimsState, model: &Model<'_>, ui: &egui::Ui, rect: Rect, c: usize) {
    let painter = ui.painter_at(rect);
    painter.rect_filled(rect, 2.0, ui.visuals().extreme_bg_color);
    let (Some(raw), Some(&(lo, hi))) = (st.raw.get(c), st.range.get(c)) else {
        return;
    };
    let span = if hi > lo { hi - lo } else { 1.0 };
    // Axes: the value range at the left, the time in seconds below.
    let plot = Rect::from_min_max(rect.min + vec2(46.0, 3.0), rect.max - vec2(6.0, 13.0));
    let name = model
        .editor
        .doc()
        .demo
        .dims
        .get(c)
        .map_or("", String::as_str);
    crate::plots::record_rect(ui, &format!("All dims: {name}"), plot);
    let weak = ui.visuals().weak_text_color();
    let font = egui::FontId::proportional(10.0);
    let axis = Stroke::new(1.0, weak.gamma_multiply(0.6));
    painter.line_segment([plot.left_top(), plot.left_bottom()], axis);
    painter.line_segment([plot.left_bottom(), plot.right_bottom()], axis);
    for (v, y, anchor) in [
        (hi, plot.top(), Align2::RIGHT_TOP),
        (lo, plot.bottom(), Align2::RIGHT_BOTTOM),
    ] {
        painter.text(
            pos2(plot.left() - 3.0, y),
            anchor,
            short_num(v),
            font.clone(),
            weak,
        );
    }
    let t = &model.editor.doc().demo.t;
    let duration = match (t.first(), t.last()) {
        (Some(a), Some(b)) => b - a,
        _ => 0.0,
    };
    for (u, anchor) in [
        (0.0f32, Align2::LEFT_TOP),
        (0.5, Align2::CENTER_TOP),
        (1.0, Align2::RIGHT_TOP),
    ] {
        let x = plot.left() + u * plot.width();
        painter.line_segment([pos2(x, plot.bottom()), pos2(x, plot.bottom() + 3.0)], axis);
        let label = format!("{} s", short_num(f64::from(u) * duration));
        painter.text(
            pos2(x, plot.bottom() + 1.0),
            anchor,
            label,
            font.clone(),
            weak,
        );
    }
    let to_screen = |t: f64, v: f64| -> Pos2 {
        pos2(
            plot.left() + (t as f32) * plot.width(),
            plot.bottom() - (((v - lo) / span) as f32) * plot.height(),
        )
    };
    let pts: Vec<Pos2> = raw.iter().map(|p| to_screen(p[0], p[1])).collect();
    painter.add(Shape::line(pts, Stroke::new(1.0, Color32::GRAY)));
    if let Some(d) = &model.editor.derived() {
        let curve = &d.curve;
        let stride = (curve.ncols() / BUCKETS).max(1);
        let pts: Vec<Pos2> = (0..curve.ncols())
            .step_by(stride)
            .map(|j| to_screen(d.grid[j], curve[(c, j)]))
            .collect();
        painter.add(Shape::line(
            pts,
            Stroke::new(1.5, Color32::from_rgb(30, 110, 220)),
        ));
    }
}
