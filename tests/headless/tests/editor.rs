//! The editor's main paths, driven headless through egui_kittest: the same `VapApp` as the
//! native and web builds, real widgets and simulated pointer/keyboard events.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::float_cmp)] // tests: failures are the output; exact moves

mod common;
use common::{current_points, drag};

use egui::{Modifiers, Pos2, Vec2};
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use vap_app::VapApp;
use vap_app::document::Command;

const SIZE: Vec2 = Vec2::new(1280.0, 820.0);

fn harness(app: VapApp) -> Harness<'static, VapApp> {
    common::harness_sized(app, SIZE)
}

fn handle(h: &Harness<'_, VapApp>, index: usize) -> Pos2 {
    let s = h
        .state()
        .handles_on_screen
        .iter()
        .find(|s| s.index == index)
        .copied()
        .unwrap_or_else(|| panic!("no handle {index}"));
    assert!(s.visible, "handle {index} is off-screen");
    Pos2::new(s.x, s.y)
}

/// The inner handle drawn inside the view that is closest to the middle index.
fn visible_vap_near_middle(h: &Harness<'_, VapApp>) -> usize {
    let n = h.state().doc().order;
    h.state()
        .handles_on_screen
        .iter()
        .filter(|s| s.visible && s.index > 0 && s.index < n)
        .min_by_key(|s| s.index.abs_diff(n / 2))
        .map(|s| s.index)
        .expect("a visible VAP")
}

#[test]
fn starts_with_the_bundled_example_encoded() {
    let h = harness(VapApp::with_document(None));
    let app = h.state();
    assert!(
        app.doc().demo.name.contains("sharp-turn"),
        "{}",
        app.doc().demo.name
    );
    let d = app.derived().as_ref().unwrap();
    assert!(d.error.rmse.is_finite() && d.error.rmse > 0.0);
    assert_eq!(app.handles_on_screen.len(), app.doc().order + 1);
    assert!(app.doc().delta_auto && app.doc().delta > 0.0);
    // The controls are there, by label.
    h.get_by_label("auto δ");
    h.get_by_label("Export JSON");
}

#[test]
fn dragging_a_vap_moves_exactly_that_vap_by_the_dragged_amount() {
    let mut h = harness(VapApp::with_document(None));
    let before = current_points(h.state());
    let n = h.state().doc().order;
    let k = visible_vap_near_middle(&h);
    let from = handle(&h, k);
    let delta = Vec2::new(40.0, -25.0);
    drag(&mut h, from, from + delta);
    let app = h.state();
    let after = current_points(app);
    let scale = app.canvas.scale;
    let [dx, dy] = app.doc().view_dims;
    let want_x = before[k][dx] + f64::from(delta.x) / scale;
    let want_y = before[k][dy] - f64::from(delta.y) / scale;
    assert!(
        (after[k][dx] - want_x).abs() < 1e-6 * (1.0 + want_x.abs()),
        "x {} vs {want_x}",
        after[k][dx]
    );
    assert!(
        (after[k][dy] - want_y).abs() < 1e-6 * (1.0 + want_y.abs()),
        "y {} vs {want_y}",
        after[k][dy]
    );
    for i in (0..=n).filter(|&i| i != k) {
        assert_eq!(after[i], before[i], "point {i} moved");
    }
    // The curve moved by Δ·a_k(t): the decoded curve changed, the error readout too.
    assert!(app.doc().points.is_some());
    let d = app.derived().as_ref().unwrap();
    assert!(
        d.error.l2 > d.fitted_error.l2,
        "an edit away from the fit must raise the error"
    );
    // One drag is one undo step.
    assert_eq!(h.state().history_len().0, 1);
    h.key_press_modifiers(Modifiers::COMMAND, egui::Key::Z);
    h.run();
    assert_eq!(
        h.state().doc().points,
        None,
        "undo restores the fitted points"
    );
    assert_eq!(current_points(h.state()), before);
    h.key_press_modifiers(Modifiers::COMMAND | Modifiers::SHIFT, egui::Key::Z);
    h.run();
    assert_eq!(
        current_points(h.state()),
        after,
        "redo brings the edit back"
    );
}

#[test]
fn dragging_the_sink_clones_the_trajectory() {
    let mut h = harness(VapApp::with_document(None));
    let before = current_points(h.state());
    let n = h.state().doc().order;
    let from = handle(&h, n);
    // Away from the source: the shape-keeping clone of an open movement is a similarity.
    let source = handle(&h, 0);
    let away = (from - source).normalized() * 60.0;
    drag(&mut h, from, from + away);
    let app = h.state();
    let after = current_points(app);
    let clone = app.doc().clone.as_ref().expect("a clone");
    assert_eq!(clone.method, vap_core::clone::CloneMethod::Shape);
    assert_eq!(after[0], before[0], "the clone starts at σ");
    assert_eq!(clone.original_sink, before[n]);
    // The status bar says what just happened.
    let status = app
        .status
        .as_ref()
        .map(|s| s.text.clone())
        .unwrap_or_default();
    assert!(status.starts_with("Cloned the movement"), "{status}");
    // The decoded clone ends exactly at the new sink.
    let d = app.derived().as_ref().unwrap();
    let last = d.curve.ncols() - 1;
    for (c, &v) in after[n].iter().enumerate() {
        assert_eq!(d.curve[(c, last)], v);
    }
    // Every distance between points scales by one factor: the shape is kept exactly.
    let dist = |q: &[Vec<f64>], i: usize, j: usize| {
        q[i].iter()
            .zip(&q[j])
            .map(|(a, b)| (a - b).powi(2))
            .sum::<f64>()
            .sqrt()
    };
    let s = dist(&after, 0, n) / dist(&before, 0, n);
    assert!(s > 1.0, "the sink moved away from the source: scale {s}");
    for i in 0..=n {
        for j in 0..i {
            let want = s * dist(&before, i, j);
            assert!(
                (dist(&after, i, j) - want).abs() < 1e-9 * (1.0 + want),
                "points {i}, {j}: {} against {want}",
                dist(&after, i, j)
            );
        }
    }
}

#[test]
fn order_and_delta_change_through_the_widgets() {
    let mut h = harness(VapApp::with_document(None));
    let n0 = h.state().doc().order;
    // The order slider: focus it and step with the keyboard.
    h.get_by_role_and_label(egui::accesskit::Role::Slider, "order n")
        .focus();
    h.run();
    h.key_press(egui::Key::ArrowRight);
    h.run();
    assert_eq!(h.state().doc().order, n0 + 1);
    assert_eq!(h.state().handles_on_screen.len(), n0 + 2);
    // Bernstein, then back to N-Bernstein with the automatic δ.
    h.get_by_label("Bernstein").click();
    h.run();
    assert_eq!(h.state().doc().family, vap_app::document::Family::Bernstein);
    h.get_by_label("N-Bernstein").click();
    h.run();
    // The δ slider: a keyboard step sets δ by hand.
    let auto_delta = h.state().doc().delta;
    h.get_by_role_and_label(egui::accesskit::Role::Slider, "δ")
        .focus();
    h.run();
    h.key_press(egui::Key::ArrowLeft);
    h.run();
    assert!(
        !h.state().doc().delta_auto,
        "moving the δ slider sets δ by hand"
    );
    assert!(
        h.state().doc().delta < auto_delta,
        "{} vs {auto_delta}",
        h.state().doc().delta
    );
    assert_eq!(
        h.state().derived().as_ref().unwrap().basis.kind().delta(),
        Some(h.state().doc().delta),
        "the encoding follows the slider"
    );
    h.get_by_label("auto δ").click();
    h.run();
    let app = h.state();
    assert!(app.doc().delta_auto);
    // The δ the (near) search chose is the one recorded.
    let found = app.derived().as_ref().unwrap().auto_delta.unwrap();
    assert_eq!(app.doc().delta, found);
}

#[test]
fn export_and_reimport_restore_the_same_state() {
    let mut h = harness(VapApp::with_document(None));
    let n = h.state().doc().order;
    let from = handle(&h, visible_vap_near_middle(&h));
    drag(&mut h, from, from + Vec2::new(15.0, 10.0));
    let sink = handle(&h, n);
    drag(&mut h, sink, sink + Vec2::new(30.0, 30.0));
    let json = h.state().export_json().unwrap();
    let doc = vap_io::read_document("export.json", json.as_bytes()).unwrap();
    assert_eq!(doc.points.len(), n + 1);
    assert!(doc.clone.is_some());
    let saved = h.state().doc().clone();
    // Load something else, then the export back.
    h.state_mut().run(Command::SetOrder(5), false);
    h.run();
    h.state_mut()
        .open_bytes("export.json", json.as_bytes())
        .unwrap();
    h.run();
    assert_eq!(
        *h.state().doc(),
        saved,
        "re-import must restore the exact document"
    );
    assert_eq!(
        h.state().export_json().unwrap(),
        json,
        "and export the same bytes again"
    );
}

#[test]
fn a_bad_file_shows_the_error_and_keeps_the_document() {
    let mut h = harness(VapApp::with_document(None));
    let saved = h.state().doc().clone();
    let err = h
        .state_mut()
        .open_bytes("broken.csv", b"t,x,y\n0,1,2\n0.1,abc,3\n")
        .unwrap_err();
    assert!(
        err.contains("broken.csv") && err.contains("line 3"),
        "{err}"
    );
    h.run();
    assert_eq!(*h.state().doc(), saved);
    let status = h.state().status.clone().unwrap();
    assert!(status.is_error && status.text.contains("broken.csv"));
    h.get_by_label_contains("broken.csv");
}

#[test]
fn three_dimensional_data_shows_a_chosen_pair() {
    let mut h = harness(VapApp::with_document(None));
    let (name, text) = vap_app::app::EXAMPLES[3];
    h.state_mut().open_bytes(name, text.as_bytes()).unwrap();
    h.run();
    assert_eq!(h.state().doc().dim_count(), 3);
    h.state_mut().run(Command::SetViewDims([0, 2]), false);
    h.run();
    let app = h.state();
    assert_eq!(app.doc().view_dims, [0, 2]);
    assert_eq!(app.handles_on_screen.len(), app.doc().order + 1);
}

/// One small rendered snapshot of the main view (wgpu on lavapipe where there is no GPU).
/// δ is fixed (the search's last digits could differ with the CPU's SIMD width) and the status
/// bar, which shows timings, is masked. Regenerate with
/// `UPDATE_SNAPSHOTS=1 cargo test -p vap-headless-tests main_view`.
#[test]
fn main_view_snapshot() {
    let size = Vec2::new(720.0, 460.0);
    let mut app = VapApp::with_document(None);
    app.apply(Command::SetDelta(150.0)).unwrap();
    // The small window would fold the controls; the snapshot shows them.
    app.controls_open = Some(true);
    let mut h = Harness::builder()
        .with_size(size)
        .wgpu()
        .build_ui_state(|ui, app: &mut VapApp| app.frame_ui(ui), app);
    h.run();
    h.mask(egui::Rect::from_min_max(
        egui::pos2(0.0, size.y - 26.0),
        egui::pos2(size.x, size.y),
    ));
    h.snapshot("main_view");
}

#[test]
fn figures_leave_out_the_hover_highlight() {
    let mut h = harness(VapApp::with_document(None));
    let at = handle(&h, visible_vap_near_middle(&h));
    h.hover_at(at);
    h.run();
    h.run();
    assert!(h.state().canvas.hovered.is_some(), "a handle is hovered");
    // Every handle in the scene (what the SVG and PNG figures are made of) has its plain size.
    let radii: Vec<f32> = h
        .state()
        .canvas_scene
        .prims
        .iter()
        .filter_map(|p| match p {
            vap_app::figure::Prim::Circle { radius, .. } if *radius > 5.0 => Some(*radius),
            _ => None,
        })
        .collect();
    assert!(!radii.is_empty());
    assert!(
        radii
            .iter()
            .all(|&r| (r - vap_app::canvas::HANDLE_RADIUS).abs() < 1e-6),
        "{radii:?}"
    );
}

/// Export trajectory (CSV): the edited movement at the demo's own times, positions exactly the
/// curve on the canvas, velocities and accelerations per second that agree with finite
/// differences of the exported columns themselves.
#[test]
fn export_trajectory_csv_is_the_edited_movement_with_its_derivatives() {
    let mut h = harness(VapApp::with_document(None));
    let k = visible_vap_near_middle(&h);
    let from = handle(&h, k);
    drag(&mut h, from, from + Vec2::new(30.0, -20.0));
    assert!(h.state().doc().points.is_some(), "the drag edited a VAP");
    h.get_by_label("Export trajectory (CSV)").click();
    h.run();
    let app = h.state();
    let saved = app.last_saved.clone().expect("a saved file");
    assert!(saved.name.ends_with(".trajectory.csv"), "{}", saved.name);
    assert_eq!(saved.mime, "text/csv");
    let text = String::from_utf8(saved.bytes).unwrap();
    let mut lines = text.lines();
    let dims = &app.doc().demo.dims;
    let mut want_header = vec!["t".to_owned()];
    for suffix in ["", "_vel", "_acc"] {
        want_header.extend(dims.iter().map(|d| format!("{d}{suffix}")));
    }
    assert_eq!(lines.next().unwrap(), want_header.join(","));
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    let d = dims.len();
    let t = &app.doc().demo.t;
    assert_eq!(rows.len(), t.len());
    let curve = app.derived().as_ref().unwrap().curve_at_samples();
    let extent = app.derived().as_ref().unwrap().extent;
    for (j, row) in rows.iter().enumerate() {
        assert_eq!(row.len(), 1 + 3 * d);
        assert_eq!(row[0], t[j], "time {j} is the demo's own");
        for i in 0..d {
            assert!(
                (row[1 + i] - curve[(i, j)]).abs() <= 1e-12 * extent,
                "position {i} at {j}: {} vs the canvas's {}",
                row[1 + i],
                curve[(i, j)]
            );
        }
    }
    // Central differences of position give velocity, of velocity acceleration, to a few percent
    // of each column's largest magnitude.
    for (of, der) in [(1, 1 + d), (1 + d, 1 + 2 * d)] {
        for i in 0..d {
            let peak = rows.iter().map(|r| r[der + i].abs()).fold(0.0, f64::max);
            assert!(peak > 0.0, "column {} is all zero", want_header[der + i]);
            for j in 1..rows.len() - 1 {
                let fd = (rows[j + 1][of + i] - rows[j - 1][of + i]) / (t[j + 1] - t[j - 1]);
                assert!(
                    (fd - rows[j][der + i]).abs() <= 0.03 * peak,
                    "{} at {j}: {} vs finite difference {fd}",
                    want_header[der + i],
                    rows[j][der + i]
                );
            }
        }
    }
}
