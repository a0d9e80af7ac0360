//! Side, top, bottom panels: controls, readouts, the basis plot, the gallery and link windows,
//! the status bar. Each reads the model and its own view state through a [`PanelsCtx`] and says
//! what should change as [`Intent`]s; none changes the document or holds the app.

use egui::{Color32, RichText};
use egui_plot::{Line, Plot, PlotPoints};
use vap_core::Endpoints;
use vap_core::near::Fit;
use vap_io::{Arm, Group, JigsawsSelection};

use crate::analysis::Analysis;
use crate::app::{
    DemoChoice, ERROR_COLOR, Figure, JigsawsSource, Opening, Prefs, Status, Theme, basis_color,
    has_delta,
};
use crate::document::{Command, Family, TimingMode};
use crate::draw::Stroke as DrawnStroke;
use crate::format::short_num;
use crate::gallery::GALLERY;
use crate::style::HandleOnScreen;
use crate::view::{Intent, Intents};
use vap_editor::Editor;

/// What the panels read besides the model, and the view state they keep (the controls', the
/// gallery's and the link window's, draw mode); built by the frame for each panel.
#[derive(Debug)]
pub struct PanelsCtx<'a> {
    /// The model.
    pub editor: &'a Editor,
    /// Whether the controls are shown (`None`: not decided yet, by the screen's width).
    pub controls_open: &'a mut Option<bool>,
    /// The gallery window is open.
    pub gallery_open: &'a mut bool,
    /// The link window is open.
    pub link_open: &'a mut bool,
    /// The link being typed in the link window.
    pub link_input: &'a mut String,
    /// Draw mode, and the stroke it records (dropped when draw mode ends).
    pub draw_mode: &'a mut bool,
    /// The stroke being drawn.
    pub stroke: &'a mut Option<DrawnStroke>,
    /// The analysis windows (the Analysis menu opens them).
    pub analysis: &'a mut Analysis,
    /// The preferences.
    pub prefs: Prefs,
    /// The canvas's hovered and selected handle (the basis panel highlights it).
    pub highlight: Option<usize>,
    /// Where the handles were drawn last frame.
    pub handles_on_screen: &'a [HandleOnScreen],
    /// The area free for windows.
    pub free_rect: egui::Rect,
    /// Where the basis panel was drawn (written).
    pub plots_rect: &'a mut egui::Rect,
    /// The status bar's message.
    pub status: &'a Option<Status>,
    /// Files being opened.
    pub opening: &'a std::collections::VecDeque<Opening>,
    /// The demonstrations of a multi-demo file.
    pub choice: &'a Option<DemoChoice>,
    /// The JIGSAWS file and its selection.
    pub jigsaws: &'a Option<JigsawsSource>,
    /// The last link made.
    pub last_link: &'a Option<String>,
}

/// The menu/tool bar. Every control says what it does when hovered.
pub fn top_bar_ui(app: &mut PanelsCtx<'_>, out: &mut Intents, ui: &mut egui::Ui) {
    egui::Panel::top("top_bar").show(ui, |ui| {
        ui.horizontal_wrapped(|ui| {
            ui.strong("VAP Studio");
            ui.separator();
            let mut controls = app.controls_open.unwrap_or(true);
            if ui
                .toggle_value(&mut controls, "Controls")
                .on_hover_text("Show or fold the panel of settings and readouts on the left (folded at first on narrow screens)")
                .changed()
            {
                *app.controls_open = Some(controls);
            }
            if ui
                .button("Open…")
                .on_hover_text("Open a movement: a CSV/TSV table, a LASA .mat, a JIGSAWS .txt or a VAP document (.json). You can also drop a file on the window.")
                .clicked()
            {
                out.push(Intent::PickFile);
            }
            ui.toggle_value(app.gallery_open, "Gallery")
                .on_hover_text("Bundled example movements, each with a few words on what to try");
            if ui
                .button("Export JSON")
                .on_hover_text("Save the movement, its VAPs and your edits as a VAP document (Ctrl+S); opening it restores this view")
                .clicked()
            {
                out.push(Intent::SaveJson);
            }
            if ui
                .button("Export trajectory (CSV)")
                .on_hover_text("Save the movement the VAPs decode to, at its own times: columns t, each dimension, then <dim>_vel (per second) and <dim>_acc (per second²), ready for a robot or a spreadsheet")
                .clicked()
            {
                out.push(Intent::SaveTrajectoryCsv);
            }
            figure_menu_ui(out, ui);
            ui.separator();
            if ui
                .button("Copy link")
                .on_hover_text("Copy a link to exactly this view: the movement, basis, n, δ and your edits travel in the link itself, nothing is uploaded")
                .clicked()
            {
                out.push(Intent::CopyLink);
            }
            if ui
                .button("Open link…")
                .on_hover_text("Paste a VAP Studio link to see what it shows")
                .clicked()
            {
                *app.link_open = true;
            }
            ui.separator();
            let (undo, redo) = app.editor.history_len();
            if ui
                .add_enabled(undo > 0, egui::Button::new("Undo"))
                .on_hover_text("Take back the last change (Ctrl+Z)")
                .clicked()
            {
                out.push(Intent::Undo);
            }
            if ui
                .add_enabled(redo > 0, egui::Button::new("Redo"))
                .on_hover_text("Do the undone change again (Ctrl+Shift+Z)")
                .clicked()
            {
                out.push(Intent::Redo);
            }
            if ui
                .add_enabled(app.editor.doc().points.is_some(), egui::Button::new("Reset edits"))
                .on_hover_text("Put every VAP back where the fit placed it")
                .clicked()
            {
                out.run(Command::ResetEdits, false);
            }
            if ui
                .button("Fit view")
                .on_hover_text("Zoom to the movement and the points near it (or double-click the canvas)")
                .clicked()
            {
                out.push(Intent::FitView);
            }
            let off_view = app.handles_on_screen.iter().filter(|h| !h.visible).count();
            if ui
                .add_enabled(off_view > 0, egui::Button::new("Show all VAPs"))
                .on_hover_text("Zoom out until every point is in view, however far the fit put it")
                .on_disabled_hover_text("Every point is in view")
                .clicked()
            {
                out.push(Intent::FitAll);
            }
            ui.separator();
            let was_drawing = *app.draw_mode;
            ui.toggle_value(app.draw_mode, "Draw")
                .on_hover_text("Draw your own movement: press on the canvas, move the mouse, pen or finger, release. The timing is recorded too, so a careful and a hasty stroke encode differently. Click again to go back to dragging VAPs.");
            if was_drawing && !*app.draw_mode {
                *app.stroke = None;
            }
            crate::analysis::menu_ui(app.analysis, ui);
            let mut labels = app.prefs.labels;
            ui.checkbox(&mut labels, "Labels")
                .on_hover_text("Write source, sink and VAP 1, 2, … next to the points on the canvas");
            if labels != app.prefs.labels {
                out.push(Intent::SetPrefs(Prefs { labels, ..app.prefs }));
            }
            theme_ui(app, out, ui);
        });
    });
}

/// Save figures: the canvas and the plots, as PNG or SVG.
fn figure_menu_ui(out: &mut Intents, ui: &mut egui::Ui) {
    ui.menu_button("Figure", |ui| {
        ui.label(RichText::new("For slides, in the current theme").weak());
        if ui
            .button("Canvas as PNG")
            .on_hover_text("A picture of the canvas as on screen")
            .clicked()
        {
            out.push(Intent::RequestPng(Figure::Canvas));
            ui.close();
        }
        if ui
            .button("Canvas as SVG")
            .on_hover_text("The canvas as vector drawing: sharp at any size, editable in Inkscape or Illustrator")
            .clicked()
        {
            out.push(Intent::SaveFigureSvg(Figure::Canvas));
            ui.close();
        }
        if ui
            .button("Plots as PNG")
            .on_hover_text("A picture of the basis and error plots as on screen")
            .clicked()
        {
            out.push(Intent::RequestPng(Figure::Plots));
            ui.close();
        }
        if ui
            .button("Basis functions as SVG")
            .on_hover_text("The basis functions a_i(t) as a vector plot")
            .clicked()
        {
            out.push(Intent::SaveFigureSvg(Figure::Basis));
            ui.close();
        }
        if ui
            .button("Error over time as SVG")
            .on_hover_text("The distance between the movement and its encoding over time, as a vector plot")
            .clicked()
        {
            out.push(Intent::SaveFigureSvg(Figure::Error));
            ui.close();
        }
    })
    .response
    .on_hover_text("Save the canvas and the plots as PNG or SVG, for slides");
}

/// System / light / dark, in words (egui's own buttons use emoji that the bundled fonts lack).
fn theme_ui(app: &mut PanelsCtx<'_>, out: &mut Intents, ui: &mut egui::Ui) {
    let mut theme = app.prefs.theme;
    ui.selectable_value(&mut theme, Theme::System, "System")
        .on_hover_text("Follow the system's light or dark setting");
    ui.selectable_value(&mut theme, Theme::Light, "Light")
        .on_hover_text("Dark ink on white: best for projectors in bright rooms and for printing");
    ui.selectable_value(&mut theme, Theme::Dark, "Dark")
        .on_hover_text("Light ink on dark grey: easy on the eyes in a dim room");
    if theme != app.prefs.theme {
        out.push(Intent::SetPrefs(Prefs { theme, ..app.prefs }));
    }
}

/// The gallery window: each bundled example with what to try and an Open button.
pub fn gallery_ui(app: &mut PanelsCtx<'_>, out: &mut Intents, ui: &mut egui::Ui) {
    let mut open = *app.gallery_open;
    let mut pick = None;
    crate::view::in_free_area(
        egui::Window::new("Gallery"),
        app.free_rect,
        // Wide and tall enough for every example at 1280 × 800 (the area caps it; it scrolls).
        egui::vec2(470.0, 900.0),
    )
    .open(&mut open)
    .collapsible(false)
    .show(ui.ctx(), |ui| {
        let max_height = (app.free_rect.height() - 60.0).max(200.0);
        egui::ScrollArea::vertical()
            .max_height(max_height)
            .show(ui, |ui| {
                for example in &GALLERY {
                    ui.horizontal(|ui| {
                        ui.strong(example.title);
                        ui.with_layout(egui::Layout::right_to_left(egui::Align::Center), |ui| {
                            let current = app.editor.doc().demo.name == example.name;
                            if ui
                                .add(egui::Button::new("Open").selected(current))
                                .on_hover_text(format!("Load {} ({})", example.title, example.file))
                                .clicked()
                            {
                                pick = Some(example.name);
                            }
                        });
                    });
                    ui.label(example.text);
                    ui.add_space(4.0);
                    ui.separator();
                }
            });
    });
    *app.gallery_open = open;
    if let Some(name) = pick {
        out.push(Intent::OpenExample(name));
    }
}

/// The link window: the link to this view (to copy by hand where the clipboard is not
/// allowed), and a field to open a pasted link.
pub fn link_ui(app: &mut PanelsCtx<'_>, out: &mut Intents, ui: &mut egui::Ui) {
    let mut open = *app.link_open;
    let mut to_open = None;
    let mut copy = false;
    crate::view::in_free_area(egui::Window::new("Link"), app.free_rect, egui::vec2(420.0, 240.0))
        .open(&mut open)
        .collapsible(false)
        .show(ui.ctx(), |ui| {
            ui.strong("A link to this view");
            match &app.last_link {
                Some(link) => {
                    let mut text = link.clone();
                    ui.add(
                        egui::TextEdit::multiline(&mut text)
                            .desired_rows(3)
                            .desired_width(f32::INFINITY)
                            .font(egui::TextStyle::Monospace),
                    )
                    .on_hover_text("Select and copy it if the clipboard did not work (some browsers allow copying on https:// pages only)");
                    ui.weak(format!(
                        "{} characters. The document travels in the link after the #: nothing is uploaded.",
                        link.len()
                    ));
                }
                None => {
                    ui.weak("Press Copy link to make one.");
                }
            }
            if ui
                .button("Copy link")
                .on_hover_text("Copy a link to the current view")
                .clicked()
            {
                copy = true;
            }
            ui.separator();
            ui.strong("Open a link");
            let r = ui.add(
                egui::TextEdit::singleline(app.link_input)
                    .hint_text("paste a VAP Studio link here")
                    .desired_width(f32::INFINITY),
            );
            let enter = r.lost_focus() && ui.input(|i| i.key_pressed(egui::Key::Enter));
            if (ui
                .add_enabled(!app.link_input.trim().is_empty(), egui::Button::new("Open"))
                .on_hover_text("Show what the link shows; Undo brings back what you had")
                .clicked()
                || enter)
                && !app.link_input.trim().is_empty()
            {
                to_open = Some(app.link_input.clone());
            }
        });
    *app.link_open = open;
    if copy {
        out.push(Intent::CopyLink);
    }
    if let Some(link) = to_open {
        out.push(Intent::OpenLink(link));
    }
}

/// The status bar with the last message.
pub fn status_bar_ui(app: &mut PanelsCtx<'_>, out: &mut Intents, ui: &mut egui::Ui) {
    egui::Panel::bottom("status_bar").show(ui, |ui| {
        ui.horizontal(|ui| {
            if let Some(first) = app.opening.front() {
                let text = first.describe();
                out.push(Intent::AnnounceOpening);
                ui.spinner();
                ui.label(text);
                if ui.button("Cancel").clicked() {
                    out.push(Intent::CancelOpening);
                }
                return;
            }
            match &app.status {
                Some(s) if s.is_error => {
                    ui.label(
                        RichText::new(format!("Error: {}", s.text))
                            .color(Color32::from_rgb(220, 60, 60)),
                    );
                }
                Some(s) => {
                    ui.label(&s.text);
                }
                None => {
                    ui.label(
                        "Drag a VAP to reshape the curve; drag the sink ζ to clone the trajectory.",
                    );
                }
            }
            if let Some(d) = &app.editor.derived() {
                ui.with_layout(egui::Layout::right_to_left(egui::Align::Center), |ui| {
                    ui.weak(format!(
                        "fit {:.1} ms · decode {:.2} ms",
                        d.fit_ms, d.decode_ms
                    ));
                });
            }
        });
    });
}

/// The controls: data, basis, order, δ, endpoints, readouts.
pub fn controls_ui(app: &mut PanelsCtx<'_>, out: &mut Intents, ui: &mut egui::Ui) {
    let width = ui.ctx().content_rect().width();
    let mut open = *app
        .controls_open
        .get_or_insert(width >= crate::app::NARROW_SCREEN);
    egui::Panel::left("controls")
        .resizable(true)
        .default_size(if width < crate::app::NARROW_SCREEN {
            210.0
        } else {
            250.0
        })
        .show_collapsible(ui, &mut open, |ui| {
            egui::ScrollArea::vertical().show(ui, |ui| {
                data_section_ui(app, out, ui);
                ui.separator();
                encoding_section_ui(app, out, ui);
                ui.separator();
                readouts_ui(app, ui);
            });
        });
    // Dragged closed (or open) by its edge.
    *app.controls_open = Some(open);
}

fn data_section_ui(app: &mut PanelsCtx<'_>, out: &mut Intents, ui: &mut egui::Ui) {
    ui.heading("Demonstration").on_hover_text(
        "The recorded movement being encoded: a file, a gallery example or a stroke you drew",
    );
    ui.label(RichText::new(&app.editor.doc().demo.name).strong());
    ui.label(format!(
        "{} samples × {} dims, {:.2} s",
        app.editor.doc().demo.t.len(),
        app.editor.doc().dim_count(),
        app.editor
            .derived()
            .as_ref()
            .map_or(0.0, |d| d.demo.duration_secs())
    ));
    let mut pick = None;
    if let Some(choice) = &app.choice {
        let current = choice.current;
        egui::ComboBox::from_label("demo")
            .selected_text(format!("{} of {}", current + 1, choice.demos.len()))
            .show_ui(ui, |ui| {
                for k in 0..choice.demos.len() {
                    if ui
                        .selectable_label(k == current, format!("demo {}", k + 1))
                        .clicked()
                    {
                        pick = Some(k);
                    }
                }
            })
            .response
            .on_hover_text("This file holds several demonstrations of the same movement: pick one");
    }
    if let Some(k) = pick {
        out.push(Intent::ChooseDemo(k));
    }
    let mut jig = None;
    if let Some(src) = &app.jigsaws {
        let (arm, group) = match src.selection {
            JigsawsSelection::Arm { arm, group } => (arm, group),
            JigsawsSelection::AllColumns => (Arm::SlaveRight, Group::All),
        };
        egui::ComboBox::from_label("arm")
            .selected_text(arm.label())
            .show_ui(ui, |ui| {
                for a in Arm::ALL {
                    if ui.selectable_label(a == arm, a.label()).clicked() {
                        jig = Some(JigsawsSelection::new(a, group));
                    }
                }
            })
            .response
            .on_hover_text("Which arm of the surgical robot to show: the surgeon's masters or the patient-side slaves");
        egui::ComboBox::from_label("group")
            .selected_text(format!("{group:?}"))
            .show_ui(ui, |ui| {
                for g in [
                    Group::Position,
                    Group::Rotation,
                    Group::LinearVelocity,
                    Group::AngularVelocity,
                    Group::Gripper,
                    Group::All,
                    Group::Pose,
                ] {
                    if ui.selectable_label(g == group, format!("{g:?}")).clicked() {
                        jig = Some(JigsawsSelection::new(arm, g));
                    }
                }
            })
            .response
            .on_hover_text("Which of the arm's recorded quantities to encode: position, rotation, velocities, the gripper angle, or Pose: position and orientation, the rotation as four unit-quaternion dims that always decode to rotations (the 3-D view draws its frames)");
    }
    if let Some(sel) = jig {
        out.push(Intent::ChooseJigsaws(sel));
    }
    let d = app.editor.doc().dim_count();
    if d > 2 {
        let mut dims = app.editor.doc().view_dims;
        let names = app.editor.doc().demo.dims.clone();
        for (axis, label) in [(0, "x axis"), (1, "y axis")] {
            egui::ComboBox::from_label(label)
                .selected_text(names[dims[axis]].clone())
                .show_ui(ui, |ui| {
                    for (k, name) in names.iter().enumerate() {
                        ui.selectable_value(&mut dims[axis], k, name);
                    }
                })
                .response
                .on_hover_text("Which dimension the canvas shows across (x) or up (y); the encoding uses all of them");
        }
        if dims != app.editor.doc().view_dims {
            out.run(Command::SetViewDims(dims), false);
            out.push(Intent::FitView);
        }
    }
}

fn encoding_section_ui(app: &mut PanelsCtx<'_>, out: &mut Intents, ui: &mut egui::Ui) {
    ui.heading("Encoding")
        .on_hover_text("How the movement is turned into points: the basis, how many points (n) and how local each one is (δ)");
    let mut family = app.editor.doc().family;
    ui.horizontal(|ui| {
        ui.label("basis").on_hover_text("The family of blending curves that turns points into a movement");
        ui.selectable_value(&mut family, Family::NBernstein, Family::NBernstein.label())
            .on_hover_text("The paper's basis: each point's pull is focused in time by δ, so the VAPs stay near the part of the movement they shape.");
        ui.selectable_value(&mut family, Family::Bernstein, Family::Bernstein.label())
            .on_hover_text("Plain Bernstein, a Bézier curve: every point pulls on the whole movement, so as n grows the inner points fly far away.");
        ui.selectable_value(&mut family, Family::Periodic, Family::Periodic.label())
            .on_hover_text("For a repeated movement (a loop, a suturing cycle): the points form a closed polygon with no source or sink, and the curve closes smoothly on itself. Each point pulls on the part of the cycle near it, focused by δ.");
    });
    if family != app.editor.doc().family {
        out.run(Command::SetFamily(family), false);
    }

    let mut order = app.editor.doc().order;
    let max = app.editor.doc().max_order();
    // A closed polygon needs at least 3 points (order 2).
    let min = if app.editor.doc().family.is_closed() {
        2
    } else {
        1
    };
    let r = ui
        .add(egui::Slider::new(&mut order, min..=max.max(min)).text("order n"))
        .on_hover_text("How many points encode the movement: n + 1 of them, the source, n − 1 VAPs and the sink. More points follow the movement more closely but each one matters less.");
    if order != app.editor.doc().order {
        out.run(Command::SetOrder(order), r.dragged());
    }
    if r.drag_stopped() {
        out.push(Intent::EndGesture);
    }
    let closed = app.editor.doc().family.is_closed();
    if closed {
        ui.weak(format!(
            "{} points in a closed polygon",
            app.editor.doc().order + 1
        ));
    }

    if has_delta(app.editor.doc().family) {
        let mut delta = app.editor.doc().delta;
        ui.horizontal(|ui| {
            let r = ui
                .add(
                    egui::Slider::new(&mut delta, 1e-2..=1e5)
                        .logarithmic(true)
                        // A δ from a file outside the slider's range stays as it is.
                        .clamping(egui::SliderClamping::Edits)
                        .text("δ")
                        .custom_formatter(|v, _| short_num(v)),
                )
                .on_hover_text("How local each VAP's pull is. Small δ: every VAP bends the whole curve a little (like Bernstein). Large δ: each VAP bends only the part of the movement passing near it. Technically δ = 1/σ² of Gaussian weights in time.");
            if (delta - app.editor.doc().delta).abs() > 0.0 {
                out.run(Command::SetDelta(delta), r.dragged());
            }
            if r.drag_stopped() {
                out.push(Intent::EndGesture);
            }
        });
        ui.horizontal(|ui| {
            let auto = app.editor.doc().delta_auto;
            // A toggle shown selected while δ follows the search; moving the slider turns it off.
            if ui
                .add(egui::Button::selectable(auto, "auto δ"))
                .on_hover_text("Let the editor choose δ: it tries many values and keeps the one whose curve comes closest to the movement (the near fit's δ with the near fit). Move the δ slider to set it by hand.")
                .clicked()
                && !auto
            {
                out.run(Command::SetDeltaAuto, false);
            }
            if auto {
                ui.weak("following the automatic δ");
            } else {
                ui.weak("set by hand");
            }
        });
    }

    if closed {
        period_ui(app, out, ui);
        return;
    }
    fit_ui(app, out, ui);

    let mut endpoints = app.editor.doc().endpoints;
    ui.horizontal(|ui| {
        ui.label("endpoints")
            .on_hover_text("How the source and sink are found");
        ui.selectable_value(&mut endpoints, Endpoints::Pinned, "pinned")
            .on_hover_text(
                "Source and sink sit exactly on the first and last samples; the VAPs are fitted around them",
            );
        ui.selectable_value(&mut endpoints, Endpoints::Paper, "paper")
            .on_hover_text("As in the paper: fit all points at once, then move source and sink onto the first and last samples");
    });
    if endpoints != app.editor.doc().endpoints {
        out.run(Command::SetEndpoints(endpoints), false);
    }
}

/// The periodic family's cycle: the whole recording, or a period estimated from its repeats.
fn period_ui(app: &mut PanelsCtx<'_>, out: &mut Intents, ui: &mut egui::Ui) {
    let period = app.editor.doc().period;
    ui.horizontal(|ui| {
        ui.label("cycle").on_hover_text(
            "How long one repetition lasts. The whole recording: it is one cycle that ends where it \
             began. Estimated: the recording holds several cycles, all fitted together to one.",
        );
        if ui
            .selectable_label(period.is_none(), "whole recording")
            .on_hover_text("The recording is one cycle: its last sample closes the loop")
            .clicked()
            && period.is_some()
        {
            out.run(Command::SetPeriod(None), false);
        }
        if ui
            .selectable_label(period.is_some(), "estimate")
            .on_hover_text("Find the period from the recording's repeats (its autocorrelation, refined by the fit)")
            .clicked()
        {
            let found = app
                .editor
                .derived()
                .as_ref()
                .and_then(|d| vap_core::periodic::estimate_period(&d.demo));
            match found {
                Some(p) => out.run(Command::SetPeriod(Some(p)), false),
                None => out.push(Intent::Info(
                    "No repetition found: the recording looks like one cycle.".to_owned(),
                )),
            }
        }
    });
    let Some(d) = app.editor.derived().as_ref() else {
        return;
    };
    let duration = d.demo.duration_secs();
    let shown = d.periodic.as_ref().map(|p| p.period_secs());
    ui.horizontal(|ui| match (period, shown) {
        (Some(p), _) => {
            // The estimate is where a hand-set cycle starts: typed or dragged from there,
            // within what the recording can show (one cycle to a thousand).
            let mut v = p;
            let r = ui
                .add(
                    egui::DragValue::new(&mut v)
                        .range(duration * 1e-3..=duration)
                        .speed(p * 2e-3)
                        .max_decimals(4)
                        .prefix("period ")
                        .suffix(" s"),
                )
                .on_hover_text(
                    "The cycle's length: drag or type to set it by hand. All cycles of the \
                     recording are fitted to one, so the right period makes the loops line up.",
                );
            if v.to_bits() != p.to_bits() && v.is_finite() && v > 0.0 {
                out.run(Command::SetPeriod(Some(v)), r.dragged());
            }
            if r.drag_stopped() {
                out.push(Intent::EndGesture);
            }
            ui.weak(format!("{} cycles", short_num(duration / p)));
        }
        (None, Some(p)) => {
            ui.weak(format!("period {} s, 1 cycle", short_num(p)));
        }
        (None, None) => {}
    });
}

/// What the reach readout means, for its tooltip.
const REACH_HELP: &str = "How far the VAP farthest from the movement is from it, as a fraction of the movement's size (the diagonal of its bounding box). The near fit keeps every VAP within the limit, so each handle sits beside the part of the movement it shapes; the free fit puts the VAPs wherever the error is smallest, which can be far off the view.";

/// The near / free switch, the near fit's reach limit and the reach of the points shown.
fn fit_ui(app: &mut PanelsCtx<'_>, out: &mut Intents, ui: &mut egui::Ui) {
    let mut fit = app.editor.doc().fit;
    ui.horizontal(|ui| {
        ui.label("fit").on_hover_text("How the VAPs are placed");
        ui.selectable_value(&mut fit, Fit::Near, "near")
            .on_hover_text("Every VAP stays within the reach limit of the movement: the handles sit by the part of the curve they shape, at a small cost in error.");
        ui.selectable_value(&mut fit, Fit::Free, "free")
            .on_hover_text("The paper's fit: the smallest error, wherever that puts the VAPs (at large n some fly far off the movement).");
    });
    if fit != app.editor.doc().fit {
        out.run(Command::SetFit(fit), false);
    }
    if app.editor.doc().fit == Fit::Near {
        let mut limit = app.editor.doc().reach;
        let r = ui
            .add(
                egui::Slider::new(&mut limit, 0.0..=0.5)
                    .clamping(egui::SliderClamping::Edits)
                    .text("reach limit")
                    .custom_formatter(|v, _| short_num(v)),
            )
            .on_hover_text("The farthest a VAP may be from the movement, as a fraction of its size. Smaller: handles closer to the curve, a larger error.");
        if (limit - app.editor.doc().reach).abs() > 0.0 {
            out.run(Command::SetReach(limit), r.dragged());
        }
        if r.drag_stopped() {
            out.push(Intent::EndGesture);
        }
    }
    timing_ui(app, out, ui);
    if let Some(d) = &app.editor.derived() {
        ui.horizontal(|ui| {
            ui.label("VAP reach").on_hover_text(REACH_HELP);
            ui.monospace(if d.reach.is_finite() {
                short_num(d.reach)
            } else {
                "infinite".into()
            })
            .on_hover_text(REACH_HELP);
            if app.editor.doc().fit == Fit::Near {
                ui.weak(format!("limit {}", short_num(app.editor.doc().reach)));
            }
        });
    }
}

/// What warped timing does, for its tooltip.
const TIMING_HELP: &str = "When along the movement each VAP is attended. Uniform: VAP i at the i-th n-th of the time (the paper's). Warped: a smooth time warp with two numbers, fitted with δ, moves the attention times to where the movement has its detail (its turns, its slow approach), usually a clearly smaller error for the same n; the fit takes about 40 δ searches.";

/// The uniform / warped attention-timing switch and the warp found.
fn timing_ui(app: &mut PanelsCtx<'_>, out: &mut Intents, ui: &mut egui::Ui) {
    let mut timing = app.editor.doc().timing;
    ui.horizontal(|ui| {
        ui.label("timing").on_hover_text(TIMING_HELP);
        ui.selectable_value(&mut timing, TimingMode::Uniform, "uniform")
            .on_hover_text("VAP i attended at i/n: evenly spread in time.");
        ui.selectable_value(&mut timing, TimingMode::Warped, "warped")
            .on_hover_text(TIMING_HELP);
    });
    if timing != app.editor.doc().timing {
        out.run(Command::SetTiming(timing), false);
    }
    if let Some(found) = app
        .editor
        .derived()
        .as_ref()
        .and_then(|d| d.timing_search.as_ref())
    {
        let (skew, ends) = match found.timing {
            vap_core::timing::Timing::Warped { skew, ends } => (skew, ends),
            vap_core::timing::Timing::Uniform => (0.0, 0.0),
        };
        let gain = if found.uniform_l2 > 0.0 {
            100.0 * (1.0 - found.l2 / found.uniform_l2)
        } else {
            0.0
        };
        // The search measures the free fit; the near fit is made at the warp it found.
        let which = if app.editor.doc().fit == Fit::Near {
            "free-fit "
        } else {
            ""
        };
        ui.weak(format!(
            "warp: skew {} · ends {} · {which}l2 {gain:.1}% below uniform",
            short_num(skew),
            short_num(ends)
        ))
        .on_hover_text("Skew > 0 moves the attention times later, < 0 earlier; ends > 0 spreads the VAPs at the ends and crowds them in the middle, < 0 the reverse. The basis plot shows the warped functions.");
    }
}

fn readouts_ui(app: &mut PanelsCtx<'_>, ui: &mut egui::Ui) {
    ui.heading("Error").on_hover_text(
        "How far the encoding is from the movement, and how well the points can steer it",
    );
    let Some(d) = &app.editor.derived() else {
        return;
    };
    egui::Grid::new("errors").num_columns(2).show(ui, |ui| {
        ui.label("l2")
            .on_hover_text("The total distance between the movement and its encoding, over all samples: |F − P·A|");
        ui.monospace(short_num(d.error.l2));
        ui.end_row();
        ui.label("rmse")
            .on_hover_text("The typical distance of a sample from the curve (root mean square), in the movement's units");
        ui.monospace(short_num(d.error.rmse));
        ui.end_row();
        ui.label("max")
            .on_hover_text("The largest distance of any sample from the curve");
        ui.monospace(short_num(d.error.max));
        ui.end_row();
        ui.label("manipulability μ").on_hover_text(
            "How evenly the points control the curve: the ratio of the strongest to the weakest \
             way the basis can move it. Near 1, every VAP has its own clear effect; large, some \
             VAPs barely matter or cancel each other, and small drags give big, surprising \
             changes. It depends on the basis, n and δ only, not on the movement.",
        );
        ui.monospace(if d.manipulability.is_finite() {
            short_num(d.manipulability)
        } else {
            "infinite".into()
        });
        ui.end_row();
    });
    if app.editor.doc().points.is_some() {
        ui.weak(format!("fitted: l2 {}", short_num(d.fitted_error.l2)));
    }
    if let Some(c) = &app.editor.doc().clone {
        ui.label(format!("clone: cosine loss {}", short_num(c.loss)))
            .on_hover_text("How much the clone bent the movement's shape: 0 when every VAP kept its direction from the source (docs/method.md §7)");
    }
    if let Some(a) = &d.auto {
        ui.weak(format!(
            "δ* = {} ({} evaluations)",
            short_num(a.delta),
            a.evaluated.len()
        ));
    }
    if let (Some(r), Some(delta)) = (&d.near, d.auto_delta) {
        ui.weak(format!("near δ* = {}", short_num(delta)));
        if !r.free_was_near {
            ui.weak(format!(
                "free fit: δ* = {}, l2 {}",
                short_num(r.free_delta),
                short_num(r.free_l2)
            ))
            .on_hover_text("What the free fit at its own automatic δ would give: a smaller error, VAPs farther from the movement");
        }
    }
}

/// The basis curves over t, the hovered VAP's highlighted, and the error over time.
pub fn basis_panel_ui(app: &mut PanelsCtx<'_>, _out: &mut Intents, ui: &mut egui::Ui) {
    let Some(d) = &app.editor.derived() else {
        return;
    };
    let highlight = app.highlight;
    let panel = egui::Panel::bottom("basis_panel")
        .resizable(true)
        .default_size(200.0)
        .show(ui, |ui| {
            ui.columns(2, |cols| {
                cols[0].label("Basis functions a_i(t)").on_hover_text(
                    "How strongly each point pulls on the movement over time: the curve at time t is the sum of the points weighted by these. The hovered VAP's function is highlighted.",
                );
                let k = d.cols_grid.ncols();
                let stride = (d.grid.len() / 300).max(1);
                let basis_plot = crate::plots::readable(Plot::new("basis_plot"))
                    .allow_drag(false)
                    .allow_zoom(false)
                    .include_y(0.0)
                    .include_y(1.0)
                    .show(&mut cols[0], |plot| {
                        for i in 0..k {
                            let pts: PlotPoints = (0..d.grid.len())
                                .step_by(stride)
                                .map(|j| [d.grid[j], d.cols_grid[(j, i)]])
                                .collect();
                            let strong = highlight == Some(i);
                            let colour = basis_color(strong);
                            plot.line(
                                Line::new(format!("a{i}"), pts)
                                    .color(colour)
                                    .width(if strong { 3.0 } else { 1.0 }),
                            );
                        }
                    });
                crate::plots::record(&cols[0], "basis_plot", &basis_plot);
                cols[1].label("Error |F − P·A| over t").on_hover_text(
                    "How far the encoding is from the movement at each moment: peaks show where more points (a higher n) or another δ would help",
                );
                let stride = (d.t_norm.len() / 2000).max(1);
                let pts: PlotPoints = (0..d.t_norm.len())
                    .step_by(stride)
                    .map(|j| [d.t_norm[j], d.error_per_sample[j]])
                    .collect();
                let error_plot = crate::plots::readable(Plot::new("error_plot"))
                    .allow_drag(false)
                    .allow_zoom(false)
                    .include_y(0.0)
                    .show(&mut cols[1], |plot| {
                        plot.line(Line::new("error", pts).color(ERROR_COLOR));
                    });
                crate::plots::record(&cols[1], "error_plot", &error_plot);
            });
        });
    *app.plots_rect = panel.response.rect;
}
