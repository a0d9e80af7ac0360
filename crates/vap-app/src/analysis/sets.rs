//! The Demonstration set window: the set's members, its controls, the optimisation's
//! progress and result, and the members drawn together with their clones (drag the common
//! sink). The set itself and its optimisation are the model's ([`vap_editor::set`]); this
//! window holds only what it shows and the files being added.

use std::sync::mpsc;

use egui::{Color32, RichText};
use egui_plot::{Legend, Line, MarkerShape, Plot, PlotPoint, PlotPoints, Points};

pub use vap_editor::set::{Prepared, SetMember, SetState, example_set, label_of};

use super::common::{AnalysisWindow, Shared, decimated, label_colour};
use crate::document::default_view_dims;
use crate::format::short_num;
use crate::view::{Intent, Intents, Model};

/// The set window's own state: files being added ("Add files…" delivers them later), and
/// whether the common sink is being dragged.
#[derive(Debug)]
pub struct SetWindow {
    dragging_sink: bool,
    file_tx: mpsc::Sender<crate::platform::Arrival>,
    file_rx: mpsc::Receiver<crate::platform::Arrival>,
}

impl Default for SetWindow {
    fn default() -> Self {
        let (file_tx, file_rx) = mpsc::channel();
        Self {
            dragging_sink: false,
            file_tx,
            file_rx,
        }
    }
}

impl SetWindow {
    /// Adds the files that arrived from "Add files…" to the set; true if any arrived.
    fn poll(&mut self, set: &mut SetState) -> bool {
        let mut any = false;
        while let Ok((name, read)) = self.file_rx.try_recv() {
            any = true;
            if let Err(e) = read.and_then(|bytes| set.add_file(&name, &bytes)) {
                set.error = Some(e);
            }
        }
        any
    }
}

impl AnalysisWindow for SetWindow {
    fn title(&self) -> &'static str {
        "Demonstration set"
    }

    fn hover(&self) -> &'static str {
        "Several demonstrations: clone to a common sink, optimise together"
    }

    fn size(&self) -> [f32; 2] {
        [480.0, 760.0]
    }

    fn scrolls(&self) -> bool {
        true
    }

    // Files added to the set arrive whether or not the window is open.
    fn needs_update(&self, _open: bool, _shared: &Shared<'_>) -> bool {
        true
    }

    fn update(&mut self, _model: &Model<'_>, shared: &mut Shared<'_>, _out: &mut Intents) -> bool {
        self.poll(shared.set)
    }

    fn ui(
        &mut self,
        ui: &mut egui::Ui,
        model: &Model<'_>,
        shared: &mut Shared<'_>,
        out: &mut Intents,
    ) {
        contents_ui(self, model, shared, out, ui);
    }
}

fn contents_ui(
    win: &mut SetWindow,
    model: &Model<'_>,
    shared: &mut Shared<'_>,
    out: &mut Intents,
    ui: &mut egui::Ui,
) {
    ui.horizontal_wrapped(|ui| {
        if ui
            .button("Add files…")
            .on_hover_text("Add demonstration files to the set (CSV, TSV, LASA .mat, JIGSAWS)")
            .clicked()
        {
            crate::platform::pick_files(crate::platform::FileSink::new(
                win.file_tx.clone(),
                Some(ui.ctx().clone()),
            ));
        }
        let from_file = model.file_demos;
        let label = match &from_file {
            Some((file, demos)) => format!("All {} demos of {file}", demos.len()),
            None => "Current demo".to_string(),
        };
        if ui
            .button(label)
            .on_hover_text("Make the set from the loaded file")
            .clicked()
        {
            let r = match from_file {
                Some((file, demos)) => shared.set.replace_with_demos(file, demos),
                None => model.editor.doc().demo.to_demo().and_then(|d| {
                    shared
                        .set
                        .replace_with_demos(&model.editor.doc().demo.name, &[d])
                }),
            };
            if let Err(e) = r {
                shared.set.error = Some(e);
            }
        }
        if ui
            .button("Example set")
            .on_hover_text("Nine generated demos of two kinds (sharp turn, reach)")
            .clicked()
            && let Err(e) = shared.set.load_files(&example_set())
        {
            shared.set.error = Some(e);
        }
        if ui
            .add_enabled(!shared.set.members.is_empty(), egui::Button::new("Clear"))
            .clicked()
        {
            let _ = shared.set.load_files(&[]);
        }
    });
    if let Some(e) = &shared.set.error {
        ui.label(RichText::new(format!("Error: {e}")).color(Color32::from_rgb(220, 60, 60)));
    }
    let set = &shared.set;
    if set.members.is_empty() {
        ui.weak("No demonstrations in the set yet.");
        return;
    }
    let labels = distinct_labels(&set.members);
    let count = set.members.len();
    egui::CollapsingHeader::new(format!(
        "{count} demonstration{}",
        if count == 1 { "" } else { "s" }
    ))
    .id_salt("set_list")
    .default_open(set.members.len() <= 10)
    .show(ui, |ui| {
        for (k, m) in set.members.iter().enumerate() {
            let colour = label_colour(labels.iter().position(|l| *l == m.label).unwrap_or(0));
            ui.label(
                RichText::new(format!(
                    "{}. {} ({} samples)",
                    k + 1,
                    m.demo.name(),
                    m.demo.sample_count()
                ))
                .color(colour),
            );
        }
    });
    controls_ui(shared, ui);
    results_ui(model, shared, out, ui);
    overlay_ui(win, model, shared, ui);
}

fn distinct_labels(members: &[SetMember]) -> Vec<String> {
    let mut labels: Vec<String> = Vec::new();
    for m in members {
        if !labels.contains(&m.label) {
            labels.push(m.label.clone());
        }
    }
    labels
}

fn controls_ui(shared: &mut Shared<'_>, ui: &mut egui::Ui) {
    let set = &mut shared.set;
    let running = set.is_running();
    let max_order = set
        .members
        .iter()
        .map(|m| m.demo.sample_count().saturating_sub(1))
        .min()
        .unwrap_or(1)
        .clamp(1, vap_editor::limits::MAX_EDITOR_ORDER);
    ui.add_enabled_ui(!running, |ui| {
        egui::Grid::new("set_controls")
            .num_columns(2)
            .show(ui, |ui| {
                let l = ui.label("order n");
                ui.add(egui::Slider::new(&mut set.order, 1..=max_order))
                    .labelled_by(l.id);
                ui.end_row();
                let l = ui
                    .label("α")
                    .on_hover_text("weight of max κ (docs/method.md §9, eq. 13)");
                ui.add(
                    egui::DragValue::new(&mut set.alpha)
                        .range(0.0..=1e6)
                        .speed(1e-5)
                        .custom_formatter(|v, _| short_num(v)),
                )
                .labelled_by(l.id);
                ui.end_row();
                let l = ui.label("β").on_hover_text("weight of the energy");
                ui.add(
                    egui::DragValue::new(&mut set.beta)
                        .range(0.0..=1e6)
                        .speed(0.5)
                        .custom_formatter(|v, _| short_num(v)),
                )
                .labelled_by(l.id);
                ui.end_row();
                let l = ui
                    .label("iterations")
                    .on_hover_text("L-BFGS iteration budget");
                ui.add(egui::DragValue::new(&mut set.iterations).range(1..=100_000))
                    .labelled_by(l.id);
                ui.end_row();
            });
    });
    ui.horizontal(|ui| {
        if ui
            .add_enabled(!running, egui::Button::new("Clone to common sink"))
            .on_hover_text(
                "Clone every demo to the mean source and sink (drag the sink in the plot)",
            )
            .clicked()
            && let Err(e) = set.prepare()
        {
            set.error = Some(e);
        }
        if ui
            .add_enabled(!running, egui::Button::new("Optimise"))
            .on_hover_text("Run the multi-demo optimisation (docs/method.md §9) in the background")
            .clicked()
            && let Err(e) = set.start_optimize()
        {
            set.error = Some(e);
        }
        if ui
            .add_enabled(running, egui::Button::new("Cancel"))
            .clicked()
        {
            set.cancel();
        }
        if set.sink.is_some()
            && ui
                .add_enabled(!running, egui::Button::new("Mean sink"))
                .clicked()
        {
            set.sink = None;
            if set.prepared.is_some() {
                let _ = set.prepare();
            }
        }
    });
    if let Some(job) = &set.job {
        let frac = job.done() as f32 / job.budget.max(1) as f32;
        ui.add(
            egui::ProgressBar::new(frac)
                .text(format!(
                    "optimising… {} of {} iterations, objective {}",
                    job.done(),
                    job.budget,
                    short_num(job.objective)
                ))
                // An animated bar repaints every frame; in the browser the run's own tasks ask
                // for the repaints, so that drawing leaves the run most of the time.
                .animate(cfg!(not(target_arch = "wasm32"))),
        );
    }
    if let Some(p) = &set.prepared {
        ui.weak(format!(
            "common basis: {}, n = {}{}; m = {} samples; prepared in {:.0} ms",
            p.problem.basis().kind().name(),
            p.problem.basis().order(),
            p.problem
                .basis()
                .kind()
                .delta()
                .map_or(String::new(), |d| format!(", δ = {}", short_num(d))),
            p.problem.grid().len(),
            p.prepare_ms
        ));
    }
}

fn overlay_ui(win: &mut SetWindow, model: &Model<'_>, shared: &mut Shared<'_>, ui: &mut egui::Ui) {
    let set = &shared.set;
    let d = set.dim_count();
    let [dx, dy] = if model.editor.doc().dim_count() == d {
        model.editor.doc().view_dims
    } else {
        default_view_dims(d)
    };
    let labels = distinct_labels(&set.members);
    let sink = set.prepared.as_ref().map(|p| p.problem.sink().to_vec());
    let optimum = set
        .outcome
        .as_ref()
        .map(|o| o.optimized.encoding.points().clone())
        .or_else(|| set.job.as_ref().map(|j| j.best.clone()));
    let response = crate::plots::readable(Plot::new("set_overlay"))
        .height(260.0)
        .data_aspect(1.0)
        .allow_drag(false)
        .legend(Legend::default())
        .show(ui, |plot| {
            for m in &set.members {
                let f = m.demo.positions();
                let colour = label_colour(labels.iter().position(|l| *l == m.label).unwrap_or(0));
                let pts: PlotPoints = decimated(f.ncols(), 400)
                    .map(|j| [f[(dx, j)], f[(dy, j)]])
                    .collect();
                plot.line(Line::new(m.label.clone(), pts).color(colour.gamma_multiply(0.4)));
            }
            if let Some(p) = &set.prepared {
                for (k, c) in p.clones_decoded.iter().enumerate() {
                    let m = &set.members[k];
                    let colour =
                        label_colour(labels.iter().position(|l| *l == m.label).unwrap_or(0));
                    let pts: PlotPoints = decimated(c.ncols(), 400)
                        .map(|j| [c[(dx, j)], c[(dy, j)]])
                        .collect();
                    plot.line(Line::new("clones", pts).color(colour).width(1.5));
                }
                if let Some(points) = &optimum {
                    let vt = p.problem.basis().columns(p.problem.grid()).ok();
                    if let Some(vt) = vt {
                        let curve = points * vt.transpose();
                        let pts: PlotPoints = (0..curve.ncols())
                            .map(|j| [curve[(dx, j)], curve[(dy, j)]])
                            .collect();
                        plot.line(
                            Line::new("optimised", pts)
                                .color(plot_strong(plot.ctx()))
                                .width(2.5),
                        );
                    }
                }
            }
            if let Some(s) = &sink {
                plot.points(
                    Points::new("common sink", vec![[s[dx], s[dy]]])
                        .shape(MarkerShape::Circle)
                        .radius(6.0)
                        .color(Color32::from_rgb(215, 50, 50)),
                );
            }
            plot.pointer_coordinate()
        });
    crate::plots::record(ui, "set_overlay", &response);
    // Drag the common sink.
    let r = &response.response;
    let set = &mut shared.set;
    if let (Some(s), false) = (&sink, set.is_running()) {
        let at = response
            .transform
            .position_from_point(&PlotPoint::new(s[dx], s[dy]));
        if r.drag_started()
            && let Some(origin) = ui.input(|i| i.pointer.press_origin())
            && origin.distance(at) < 12.0
        {
            win.dragging_sink = true;
        }
        if win.dragging_sink
            && r.dragged()
            && let Some(p) = response.inner
        {
            let mut new_sink = s.clone();
            new_sink[dx] = p.x;
            new_sink[dy] = p.y;
            set.sink = Some(new_sink);
            set.outcome = None;
            if let Err(e) = set.prepare() {
                set.error = Some(e);
            }
        }
    }
    if r.drag_stopped() {
        win.dragging_sink = false;
    }
    if sink.is_some() {
        ui.weak("Drag the red common sink to clone every demo to it.");
    }
}

fn plot_strong(ctx: &egui::Context) -> Color32 {
    if ctx.global_style().visuals.dark_mode {
        Color32::WHITE
    } else {
        Color32::BLACK
    }
}

fn results_ui(
    model: &Model<'_>,
    shared: &mut Shared<'_>,
    intents: &mut Intents,
    ui: &mut egui::Ui,
) {
    let Some(out) = shared.set.outcome.clone() else {
        return;
    };
    ui.separator();
    ui.strong(format!(
        "Optimised: {} iterations in {} slices ({:.0} ms busy, {:.0} ms wall), stop: {}",
        out.iterations, out.slices, out.busy_ms, out.wall_ms, out.stop
    ));
    let o = &out.optimized;
    egui::Grid::new("set_results")
        .num_columns(4)
        .striped(true)
        .show(ui, |ui| {
            ui.strong("");
            ui.strong("demos' average");
            ui.strong("optimised");
            ui.strong("change");
            ui.end_row();
            if let Some(k) = &o.max_curvature {
                ui.label("max κ");
                ui.monospace(short_num(k.demos_mean));
                ui.monospace(short_num(k.optimized));
                ui.monospace(format!("{:+.1} %", -k.reduction_pct));
                ui.end_row();
            }
            ui.label("energy");
            ui.monospace(short_num(o.energy.demos_mean));
            ui.monospace(short_num(o.energy.optimized));
            ui.monospace(format!("{:+.1} %", -o.energy.reduction_pct));
            ui.end_row();
            ui.label("L_Recons").on_hover_text(
                "(1/N) Σ |τ* − τ_i|²; the reference is the start, the encoding of the demos' mean",
            );
            ui.monospace(short_num(out.start.recons));
            ui.monospace(short_num(o.recons));
            ui.monospace(if out.start.recons > 0.0 {
                format!(
                    "{:+.1} %",
                    100.0 * (o.recons - out.start.recons) / out.start.recons
                )
            } else {
                String::new()
            });
            ui.end_row();
        });
    ui.horizontal(|ui| {
        if ui
            .button("Open in editor")
            .on_hover_text("Make the optimised trajectory the editor's document (undo brings the old one back)")
            .clicked()
        {
            open_in_editor(model, shared, intents);
        }
        if ui
            .button("Export optimised")
            .on_hover_text("Save the optimised trajectory as a VAP document")
            .clicked()
        {
            open_in_editor(model, shared, intents);
            intents.push(Intent::SaveDocument("optimised-set.vap.json".into()));
        }
    });
}

/// Replaces the document by the optimised trajectory (one undo step).
pub fn open_in_editor(model: &Model<'_>, shared: &mut Shared<'_>, out: &mut Intents) {
    match shared.set.optimized_document(model.editor.doc().view_dims) {
        Ok(doc) => out.push(Intent::OpenDocument(Box::new(doc))),
        Err(e) => shared.set.error = Some(e),
    }
}
