//! A set of demonstrations: several files (or every demo of a LASA `.mat`), listed and drawn
//! together, cloned to a common source and sink (docs/method.md §7; the sink can be dragged) and
//! optimised together (docs/method.md §9) with α and β, in time slices ([`super::worker`]).
//!
//! The set is kept outside the undo document: it is input data, like the loaded file. The
//! optimised trajectory enters the document (and so undo and autosave) when the user opens it
//! in the editor; from there Export saves it as a VAP document.

use std::sync::mpsc;

use egui::{Color32, RichText};
use egui_plot::{Legend, Line, MarkerShape, Plot, PlotPoint, PlotPoints, Points};
use nalgebra::DMatrix;
use vap_core::optimize::{OptimizeOptions, PAPER_ALPHA, PAPER_BETA, SetBasis, SetProblem};
use vap_core::{Demonstration, Endpoints, Real};
use vap_io::Loaded;

use super::worker::{Job, Outcome, Slicing};
use super::{decimated, label_colour};
use crate::app::VapApp;
use crate::document::{Command, DemoData, Document, Family, default_view_dims, from_matrix};
use crate::format::short_num;

/// One demonstration of the set.
#[derive(Debug, Clone)]
pub struct SetMember {
    /// The file it came from.
    pub file: String,
    /// Its label: the table's label column (`label`, `skill`, `class`, …) where it has one,
    /// else the file name without extension and trailing numbering ("arc-a-2.csv" → "arc-a"),
    /// so the demos of one kind share a colour.
    pub label: String,
    /// The demonstration.
    pub demo: Demonstration,
}

/// The set's problem, prepared for the current options.
#[derive(Debug)]
pub struct Prepared {
    key: ProblemKey,
    /// The prepared problem (common grid, basis, clones, targets, start).
    pub problem: SetProblem,
    /// Each clone decoded on the grid, d × m.
    pub clones_decoded: Vec<DMatrix<Real>>,
    /// The options it was built with.
    pub options: OptimizeOptions,
    /// Wall time of the preparation, ms.
    pub prepare_ms: f64,
}

#[derive(Debug, Clone, PartialEq)]
struct ProblemKey {
    generation: u64,
    options: OptimizeOptions,
}

/// The set and its optimisation.
#[derive(Debug)]
pub struct SetState {
    /// The members.
    pub members: Vec<SetMember>,
    /// Bumped whenever the members change.
    pub generation: u64,
    /// Order n of the common basis.
    pub order: usize,
    /// α (weight of max κ).
    pub alpha: Real,
    /// β (weight of the energy).
    pub beta: Real,
    /// L-BFGS iteration budget.
    pub iterations: usize,
    /// The dragged common sink (`None`: the mean of the sinks).
    pub sink: Option<Vec<Real>>,
    /// How runs are sliced (tests set a fixed budget per slice).
    pub slicing: Slicing,
    /// The prepared problem.
    pub prepared: Option<Prepared>,
    /// δ searched for (generation, order), reused while the sink is dragged.
    searched_delta: Option<(u64, usize, Real)>,
    /// The run in progress.
    pub job: Option<Job>,
    /// The last finished run.
    pub outcome: Option<Outcome>,
    /// The last error.
    pub error: Option<String>,
    dragging_sink: bool,
    file_tx: mpsc::Sender<crate::platform::Arrival>,
    file_rx: mpsc::Receiver<crate::platform::Arrival>,
}

impl Default for SetState {
    fn default() -> Self {
        let (file_tx, file_rx) = mpsc::channel();
        Self {
            members: Vec::new(),
            generation: 0,
            order: 20,
            alpha: PAPER_ALPHA,
            beta: PAPER_BETA,
            iterations: 200,
            sink: None,
            slicing: Slicing::default(),
            prepared: None,
            searched_delta: None,
            job: None,
            outcome: None,
            error: None,
            dragging_sink: false,
            file_tx,
            file_rx,
        }
    }
}

/// "arc-a-2.csv" → "arc-a"; a stem of digits only stays as it is. A generic stem ("demo",
/// "trial", "run", "sample", "rec" …) in a folder takes the folder's name instead:
/// "Sharpc/demo1.csv" → "Sharpc", so LASA's CSVs, each folder's named demo1 … demo7, are told
/// apart by shape.
pub fn label_of(file: &str) -> String {
    let path = std::path::Path::new(file);
    let stem = path
        .file_stem()
        .map_or_else(|| file.to_string(), |s| s.to_string_lossy().into_owned());
    let trimmed = stem.trim_end_matches(|c: char| c.is_ascii_digit() || "-_ #".contains(c));
    let label = if trimmed.is_empty() { &stem } else { trimmed };
    const GENERIC: [&str; 7] = ["demo", "trial", "run", "sample", "rec", "recording", "data"];
    let folder = path
        .parent()
        .and_then(|p| p.file_name())
        .map(|f| f.to_string_lossy().into_owned())
        .filter(|f| !f.is_empty());
    match folder {
        Some(folder) if GENERIC.contains(&label.to_ascii_lowercase().as_str()) => folder,
        _ => label.to_string(),
    }
}

impl SetState {
    /// Replaces the set by the demonstrations in these files.
    pub fn load_files(&mut self, files: &[(String, Vec<u8>)]) -> Result<(), String> {
        let mut members = Vec::new();
        for (name, bytes) in files {
            members.extend(read_members(name, bytes)?);
        }
        self.replace(members)
    }

    /// Replaces the set by these demonstrations (all of one file, e.g. a LASA `.mat`).
    pub fn replace_with_demos(
        &mut self,
        file: &str,
        demos: &[Demonstration],
    ) -> Result<(), String> {
        let members = demos
            .iter()
            .map(|d| SetMember {
                file: file.to_string(),
                label: label_of(file),
                demo: d.clone(),
            })
            .collect();
        self.replace(members)
    }

    /// Adds the demonstrations of a file to the set.
    pub fn add_file(&mut self, name: &str, bytes: &[u8]) -> Result<(), String> {
        let new = read_members(name, bytes)?;
        // The same file twice (same name, same demonstrations) would weigh twice in the mean.
        let already: Vec<&SetMember> = self.members.iter().filter(|m| m.file == name).collect();
        if !already.is_empty()
            && already.len() == new.len()
            && already.iter().zip(&new).all(|(a, b)| a.demo == b.demo)
        {
            return Err(format!("{name} is already in the set"));
        }
        let mut members = self.members.clone();
        members.extend(new);
        self.replace(members)
    }

    fn replace(&mut self, members: Vec<SetMember>) -> Result<(), String> {
        if let Some(first) = members.first()
            && let Some(bad) = members.iter().find(|m| m.demo.dims() != first.demo.dims())
        {
            return Err(format!(
                "{}: dims ({}) differ from {}'s ({}); a set needs the same dims",
                bad.file,
                bad.demo.dims().join(", "),
                first.file,
                first.demo.dims().join(", ")
            ));
        }
        let min_samples = members.iter().map(|m| m.demo.sample_count()).min();
        self.members = members;
        self.generation += 1;
        self.sink = None;
        self.prepared = None;
        self.job = None;
        self.outcome = None;
        self.error = None;
        if let Some(m) = min_samples {
            self.order = self.order.clamp(1, m.saturating_sub(1).max(1));
        }
        Ok(())
    }

    /// d of the set (0 when empty).
    pub fn dim_count(&self) -> usize {
        self.members.first().map_or(0, |m| m.demo.dim_count())
    }

    /// The options of eq. 13 for the current controls.
    pub fn options(&self) -> OptimizeOptions {
        let delta = self
            .searched_delta
            .filter(|&(g, n, _)| g == self.generation && n == self.order && self.sink.is_some())
            .map(|(_, _, d)| d);
        OptimizeOptions {
            order: self.order,
            basis: SetBasis::NBernstein { delta },
            // κ needs two dims.
            alpha: if self.dim_count() >= 2 {
                self.alpha
            } else {
                0.0
            },
            beta: self.beta,
            sink: self.sink.clone(),
            max_iterations: self.iterations,
            ..OptimizeOptions::default()
        }
    }

    /// Prepares the problem (clones the set to the common source and sink) if the options
    /// changed.
    pub fn prepare(&mut self) -> Result<&Prepared, String> {
        if self.members.is_empty() {
            return Err("the set is empty: add demonstrations first".into());
        }
        let key = ProblemKey {
            generation: self.generation,
            options: self.options(),
        };
        if self.prepared.as_ref().is_none_or(|p| p.key != key) {
            let start = crate::derived::now_secs();
            let demos: Vec<Demonstration> = self.members.iter().map(|m| m.demo.clone()).collect();
            let problem = SetProblem::new(&demos, &key.options).map_err(|e| e.to_string())?;
            let vt = problem
                .basis()
                .columns(problem.grid())
                .map_err(|e| e.to_string())?
                .transpose();
            let clones_decoded = problem.clones().iter().map(|c| &c.points * &vt).collect();
            if problem.delta_searched()
                && let Some(delta) = problem.basis().kind().delta()
            {
                self.searched_delta = Some((self.generation, self.order, delta));
            }
            self.prepared = Some(Prepared {
                options: key.options.clone(),
                key,
                problem,
                clones_decoded,
                prepare_ms: (crate::derived::now_secs() - start) * 1000.0,
            });
        }
        self.prepared
            .as_ref()
            .ok_or_else(|| "the set could not be prepared".to_string())
    }

    /// Clones to the common sink and starts the optimisation: its first slice at once (a short
    /// run ends here), then one slice a frame (natively) or a task (in the browser).
    pub fn start_optimize(&mut self) -> Result<(), String> {
        self.outcome = None;
        self.job = None;
        let slicing = self.slicing;
        let problem = &self.prepare()?.problem;
        let mut job = Job::new(problem, slicing)?;
        if job.run_slice(problem)? {
            self.outcome = job.outcome(false);
        } else {
            self.job = Some(job);
            #[cfg(target_arch = "wasm32")]
            super::worker::pump::ensure_running();
        }
        Ok(())
    }

    /// Stops the run, keeping the best points so far.
    pub fn cancel(&mut self) {
        if let Some(job) = self.job.take() {
            self.outcome = job.outcome(true);
        }
    }

    /// Whether a run is in progress.
    pub fn is_running(&self) -> bool {
        self.job.is_some()
    }

    /// The optimised trajectory as an editor document: the demonstration is τ̄ (the mean of
    /// the cloned demonstrations on the common grid, over the members' mean duration), the
    /// points are the optimum, δ fixed to the set's.
    pub fn optimized_document(&self, view_dims: [usize; 2]) -> Result<Document, String> {
        let (Some(out), Some(prep)) = (&self.outcome, &self.prepared) else {
            return Err("optimise the set first".into());
        };
        let problem = &prep.problem;
        let target = problem.target();
        let duration = self
            .members
            .iter()
            .map(|m| m.demo.duration_secs())
            .sum::<Real>()
            / self.members.len().max(1) as Real;
        let dims = self.members[0].demo.dims().to_vec();
        let demo = DemoData {
            name: format!("optimised set ({} demos)", self.members.len()),
            t: problem.grid().iter().map(|&u| u * duration).collect(),
            positions: from_matrix(&target),
            dims,
        };
        let d = demo.dims.len();
        let (family, delta) = match problem.basis().kind().delta() {
            Some(delta) => (Family::NBernstein, delta),
            None => (Family::Bernstein, 100.0),
        };
        Ok(Document {
            view_dims: if view_dims.iter().all(|&v| v < d) {
                view_dims
            } else {
                default_view_dims(d)
            },
            demo: demo.into(),
            family,
            order: problem.basis().order(),
            delta,
            delta_auto: false,
            endpoints: Endpoints::Pinned,
            // The optimum is a set of points, not a fit; refitting it is the free fit's job.
            fit: vap_core::near::Fit::Free,
            reach: vap_core::near::DEFAULT_REACH,
            points: Some(from_matrix(out.optimized.encoding.points())),
            clone: None,
        })
    }
}

/// The members in a file, labelled by the table's label column where it has one, else by
/// the file name ([`label_of`]).
fn read_members(name: &str, bytes: &[u8]) -> Result<Vec<SetMember>, String> {
    let (loaded, label) =
        vap_io::load_labelled(name, bytes, &Default::default()).map_err(|e| e.to_string())?;
    let label = label.unwrap_or_else(|| label_of(name));
    match loaded {
        Loaded::Demos(demos) => Ok(demos
            .into_iter()
            .map(|demo| SetMember {
                file: name.to_string(),
                label: label.clone(),
                demo,
            })
            .collect()),
        Loaded::Document(_) => Err(format!(
            "{name}: a VAP document, not a demonstration; a set is made of demonstrations"
        )),
    }
}

/// Receives files picked with "Add files…"; true if any arrived.
pub fn poll(app: &mut VapApp) -> bool {
    let set = &mut app.analysis.set;
    let mut any = false;
    while let Ok((name, read)) = set.file_rx.try_recv() {
        any = true;
        if let Err(e) = read.and_then(|bytes| set.add_file(&name, &bytes)) {
            set.error = Some(e);
        }
    }
    any
}

/// A small bundled set: five variants of the sharp-turn example (different tremor seeds and
/// stroke sizes) and four of the reach, labelled by kind.
pub fn example_set() -> Vec<(String, Vec<u8>)> {
    let mut out = Vec::new();
    for (kind, count) in [("sharp-turn", 5), ("reach", 4)] {
        let Some(base) = vap_core::synth::example(kind) else {
            continue;
        };
        for k in 0..count {
            let mut spec = base.clone();
            spec.seed = 100 + k as u64;
            let scale = 1.0 + 0.05 * k as Real;
            for s in &mut spec.submovements {
                for v in &mut s.displacement {
                    *v *= scale;
                }
            }
            if let Ok(demo) = vap_core::synth::synthesize(&spec) {
                let name = format!("{kind}-{}.csv", k + 1);
                out.push((name, demo_csv(&demo).into_bytes()));
            }
        }
    }
    out
}

fn demo_csv(demo: &Demonstration) -> String {
    let mut s = format!("t,{}\n", demo.dims().join(","));
    let f = demo.positions();
    for (j, t) in demo.times_secs().iter().enumerate() {
        s.push_str(&t.to_string());
        for c in 0..f.nrows() {
            s.push(',');
            s.push_str(&f[(c, j)].to_string());
        }
        s.push('\n');
    }
    s
}

/// The set window.
pub fn window_ui(app: &mut VapApp, ctx: &egui::Context) {
    let mut open = app.analysis.open.set;
    let free = app.free_rect;
    crate::app::in_free_area(
        egui::Window::new("Demonstration set"),
        free,
        egui::Vec2::from([480.0, 760.0]),
    )
    .open(&mut open)
    .vscroll(true)
    .show(ctx, |ui| contents_ui(app, ui));
    app.analysis.open.set = open;
}

fn contents_ui(app: &mut VapApp, ui: &mut egui::Ui) {
    ui.horizontal_wrapped(|ui| {
        if ui
            .button("Add files…")
            .on_hover_text("Add demonstration files to the set (CSV, TSV, LASA .mat, JIGSAWS)")
            .clicked()
        {
            crate::platform::pick_files(crate::platform::FileSink::new(
                app.analysis.set.file_tx.clone(),
                app.egui_ctx(),
            ));
        }
        let from_file = app
            .choice
            .as_ref()
            .map(|c| (c.file.clone(), c.demos.clone()));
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
                Some((file, demos)) => app.analysis.set.replace_with_demos(&file, &demos),
                None => app.editor.doc().demo.to_demo().and_then(|d| {
                    app.analysis
                        .set
                        .replace_with_demos(&app.editor.doc().demo.name, &[d])
                }),
            };
            if let Err(e) = r {
                app.analysis.set.error = Some(e);
            }
        }
        if ui
            .button("Example set")
            .on_hover_text("Nine generated demos of two kinds (sharp turn, reach)")
            .clicked()
            && let Err(e) = app.analysis.set.load_files(&example_set())
        {
            app.analysis.set.error = Some(e);
        }
        if ui
            .add_enabled(
                !app.analysis.set.members.is_empty(),
                egui::Button::new("Clear"),
            )
            .clicked()
        {
            let _ = app.analysis.set.load_files(&[]);
        }
    });
    if let Some(e) = &app.analysis.set.error {
        ui.label(RichText::new(format!("Error: {e}")).color(Color32::from_rgb(220, 60, 60)));
    }
    let set = &app.analysis.set;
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
    controls_ui(app, ui);
    results_ui(app, ui);
    overlay_ui(app, ui);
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

fn controls_ui(app: &mut VapApp, ui: &mut egui::Ui) {
    let set = &mut app.analysis.set;
    let running = set.is_running();
    let max_order = set
        .members
        .iter()
        .map(|m| m.demo.sample_count().saturating_sub(1))
        .min()
        .unwrap_or(1)
        .clamp(1, crate::document::MAX_EDITOR_ORDER);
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

fn overlay_ui(app: &mut VapApp, ui: &mut egui::Ui) {
    let set = &app.analysis.set;
    let d = set.dim_count();
    let [dx, dy] = if app.editor.doc().dim_count() == d {
        app.editor.doc().view_dims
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
    let set = &mut app.analysis.set;
    if let (Some(s), false) = (&sink, set.is_running()) {
        let at = response
            .transform
            .position_from_point(&PlotPoint::new(s[dx], s[dy]));
        if r.drag_started()
            && let Some(origin) = ui.input(|i| i.pointer.press_origin())
            && origin.distance(at) < 12.0
        {
            set.dragging_sink = true;
        }
        if set.dragging_sink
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
        set.dragging_sink = false;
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

fn results_ui(app: &mut VapApp, ui: &mut egui::Ui) {
    let Some(out) = app.analysis.set.outcome.clone() else {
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
            open_in_editor(app);
        }
        if ui
            .button("Export optimised")
            .on_hover_text("Save the optimised trajectory as a VAP document")
            .clicked()
        {
            open_in_editor(app);
            match app.export_json() {
                Ok(json) => {
                    app.save_bytes("optimised-set.vap.json", "application/json", json.into_bytes());
                }
                Err(e) => app.set_error(e),
            }
        }
    });
}

/// Replaces the document by the optimised trajectory (one undo step).
pub fn open_in_editor(app: &mut VapApp) {
    match app
        .analysis
        .set
        .optimized_document(app.editor.doc().view_dims)
    {
        Ok(doc) => {
            app.run(Command::LoadDocument(Box::new(doc)), false);
            app.canvas.fit_requested = true;
            app.choice = None;
            app.jigsaws = None;
        }
        Err(e) => app.analysis.set.error = Some(e),
    }
}
