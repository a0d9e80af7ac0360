//! The analysis windows, driven headless: each panel's main path, with the numbers it
//! reports checked against vap-core called directly.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::float_cmp)] // tests: exact equality is the claim

mod common;
use common::{current_points, drag, run_until};

use egui::{Pos2, Vec2};
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use vap_app::VapApp;
use vap_app::analysis::sets::example_set;
use vap_app::analysis::worker::Slicing;
use vap_core::basis::Basis;
use vap_core::dmp::{Dmp, DmpParams};
use vap_core::optimize::optimize;
use vap_core::{Demonstration, Encoder};

const SIZE: Vec2 = Vec2::new(1400.0, 900.0);

fn harness(app: VapApp) -> Harness<'static, VapApp> {
    common::harness_sized(app, SIZE)
}

fn set_demos(app: &VapApp) -> Vec<Demonstration> {
    app.analysis
        .set
        .members
        .iter()
        .map(|m| m.demo.clone())
        .collect()
}

/// The editor with the set window open and the example set loaded through its button.
fn example_set_harness() -> Harness<'static, VapApp> {
    let mut h = harness(VapApp::with_document(None));
    h.state_mut().analysis.open.set = true;
    h.run_ok();
    h.get_by_label("Example set").click();
    h.run_ok();
    h
}

#[test]
fn compare_reports_the_errors_vap_core_computes() {
    let mut h = harness(VapApp::with_document(None));
    h.get_by_label("Analysis").click();
    h.run_ok();
    h.get_by_label("Compare bases").click();
    h.run_ok();
    assert!(h.state().analysis.open.compare);
    let frames = run_until(&mut h, 400, |a| a.analysis.compare.is_complete());
    let app = h.state();
    let demo = app.doc().demo.to_demo().unwrap();
    let (t, f) = (demo.t_norm(), demo.positions());
    let n = app.doc().order;
    let mut enc = Encoder::new();
    let nb = enc
        .encode(
            &Basis::nbernstein(n, app.doc().delta).unwrap(),
            app.doc().endpoints,
            &t,
            f,
        )
        .unwrap()
        .error();
    let b = enc
        .encode(&Basis::bernstein(n).unwrap(), app.doc().endpoints, &t, f)
        .unwrap()
        .error();
    let dmp = Dmp::fit(&demo, &DmpParams::new(n + 1))
        .unwrap()
        .error_against(&t, f)
        .unwrap();
    let fits = app.analysis.compare.fits.as_ref().unwrap();
    assert_eq!(fits.fits[0].error.as_ref().unwrap(), &nb);
    assert_eq!(fits.fits[1].error.as_ref().unwrap(), &b);
    assert_eq!(fits.fits[2].error.as_ref().unwrap(), &dmp);
    assert_eq!(fits.weights, n + 1);
    // The shown N-Bernstein fit is the editor's own (automatic δ).
    assert_eq!(nb, app.derived().as_ref().unwrap().fitted_error);
    // The δ curve's automatic marker is the editor's δ*, and the curve's minimum is no lower.
    let curve = app.analysis.compare.delta_curve.as_ref().unwrap();
    assert_eq!(curve.auto, Some(app.doc().delta));
    let min = curve
        .points
        .iter()
        .map(|p| p.1)
        .fold(f64::INFINITY, f64::min);
    assert!(
        min >= nb.l2 * (1.0 - 1e-9),
        "grid min {min} < δ* error {}",
        nb.l2
    );
    let manip = app.analysis.compare.manip.as_ref().unwrap();
    assert_eq!(
        manip.rows.len(),
        vap_app::analysis::compare::MANIP_MAX_ORDER
    );
    let mu20 =
        vap_core::manipulability::manipulability(&Basis::bernstein(20).unwrap(), 1000).unwrap();
    assert_eq!(manip.rows[19].2, mu20);
    println!("compare complete after {frames} frames");
    // The readouts are on screen.
    assert!(h.get_all_by_label("DMP").next().is_some());
    // Clicking the δ curve sets δ by hand, at the clicked log δ.
    let rect = h.state().analysis.compare.delta_plot_rect.unwrap();
    let at = rect.lerp_inside(egui::vec2(0.25, 0.5));
    h.hover_at(at);
    h.run_ok();
    h.drag_at(at);
    h.run_ok();
    h.drop_at(at);
    h.run_ok();
    let app = h.state();
    assert!(!app.doc().delta_auto, "a click on the curve sets δ by hand");
    let want = 10f64.powf(-2.0 + 0.25 * 7.0);
    assert!(
        (app.doc().delta.log10() - want.log10()).abs() < 0.3,
        "δ {} vs about {want}",
        app.doc().delta
    );
    assert_eq!(
        app.derived().as_ref().unwrap().basis.kind().delta(),
        Some(app.doc().delta)
    );
}

#[test]
fn curvature_window_and_colour_toggle() {
    let mut h = harness(VapApp::with_document(None));
    h.state_mut().analysis.open.curvature = true;
    h.run_ok();
    h.get_by_label("Colour curve by κ").click();
    h.run_ok();
    let app = h.state();
    assert!(app.analysis.colour_by_kappa);
    let st = &app.analysis.curvature;
    let d = app.derived().as_ref().unwrap();
    let enc = st.encoded.as_ref().unwrap();
    assert_eq!(enc.len(), d.grid.len());
    let direct = vap_core::Encoding::from_points(
        d.basis.clone(),
        app.doc().endpoints,
        d.points.clone(),
        Default::default(),
    )
    .unwrap()
    .curvature(&d.grid)
    .unwrap();
    assert_eq!(enc, &direct);
    assert_eq!(st.raw.as_ref().unwrap().len(), d.demo.sample_count());
    assert!(st.log_range.is_some());
}

#[test]
fn a_set_loads_lists_and_clones_to_the_common_sink() {
    let mut h = example_set_harness();
    let count = h.state().analysis.set.members.len();
    assert_eq!(count, 9);
    h.get_by_label(&format!("{count} demonstrations"));
    h.get_by_label("Clone to common sink").click();
    h.run_ok();
    let set = &h.state().analysis.set;
    let prep = set.prepared.as_ref().expect("cloned");
    let (source, sink) = (prep.problem.source(), prep.problem.sink());
    assert_eq!(prep.problem.clones().len(), count);
    for (k, c) in prep.problem.clones().iter().enumerate() {
        let last = c.points.ncols() - 1;
        assert_eq!(c.points.column(0).as_slice(), source, "clone {k} source");
        assert_eq!(c.points.column(last).as_slice(), sink, "clone {k} sink");
        let dec = &prep.clones_decoded[k];
        for (i, &s) in sink.iter().enumerate() {
            let end = dec[(i, dec.ncols() - 1)];
            assert!(
                (end - s).abs() < 1e-9 * (1.0 + s.abs()),
                "clone {k} ends at {end}, sink {s}"
            );
        }
    }
    // The default common sink is the mean of the members' sinks.
    let demos = set_demos(h.state());
    for (i, &s) in sink.iter().enumerate() {
        let mean: f64 = demos
            .iter()
            .map(|d| d.positions()[(i, d.sample_count() - 1)])
            .sum::<f64>()
            / demos.len() as f64;
        assert!(
            (s - mean).abs() < 1e-6 * (1.0 + mean.abs()),
            "sink {s} vs mean {mean}"
        );
    }
}

#[test]
fn every_demo_of_a_multi_demo_file_makes_a_set() {
    let mut h = harness(VapApp::with_document(None));
    let demos: Vec<Demonstration> = example_set()
        .iter()
        .take(7)
        .map(|(name, bytes)| vap_io::read_table(name, bytes, &Default::default()).unwrap())
        .collect();
    h.state_mut().choice = Some(vap_app::app::DemoChoice {
        file: "Like-LASA.mat".into(),
        demos,
        current: 0,
    });
    h.state_mut().analysis.open.set = true;
    h.run_ok();
    h.get_by_label("All 7 demos of Like-LASA.mat").click();
    h.run_ok();
    let set = &h.state().analysis.set;
    assert_eq!(set.members.len(), 7);
    assert!(set.members.iter().all(|m| m.label == "Like-LASA"));
}

#[test]
fn optimising_with_a_fixed_budget_reports_what_vap_core_computes() {
    let mut h = example_set_harness();
    {
        let set = &mut h.state_mut().analysis.set;
        set.iterations = 15;
        set.order = 12;
        // One slice for the whole run: exactly `vap_core::optimize`.
        set.slicing = Slicing {
            slice_ms: f64::INFINITY,
            iterations_per_slice: None,
        };
    }
    h.get_by_label("Optimise").click();
    h.step();
    let frames = run_until(&mut h, 50, |a| !a.analysis.set.is_running());
    let app = h.state();
    let out = app.analysis.set.outcome.as_ref().expect("a result");
    let opts = app.analysis.set.options();
    assert_eq!(opts.max_iterations, 15);
    let direct = optimize(&set_demos(app), &opts).unwrap();
    assert_eq!(out.optimized.max_curvature, direct.max_curvature);
    assert_eq!(out.optimized.energy, direct.energy);
    assert_eq!(out.optimized.recons, direct.recons);
    assert_eq!(out.optimized.encoding.points(), direct.encoding.points());
    assert_eq!(out.iterations, direct.iterations);
    assert!(out.iterations <= 15 && frames <= 3);
    h.get_by_label_contains("Optimised:");
    h.get_by_label("max κ");
    h.get_by_label("L_Recons");
    // Open in the editor: the document now holds the optimum; undo restores the example.
    let before = h.state().doc().clone();
    h.get_by_label("Open in editor").click();
    h.run_ok();
    let app = h.state();
    assert!(
        app.status.as_ref().is_none_or(|s| !s.is_error),
        "{:?}",
        app.status
    );
    let points = app.derived().as_ref().unwrap().points.clone();
    assert_eq!(&points, direct.encoding.points());
    assert!(app.doc().demo.name.starts_with("optimised set"));
    let json = app.export_json().unwrap();
    let vd = vap_io::read_document("opt.json", json.as_bytes()).unwrap();
    assert_eq!(vd.points.len(), 13);
    h.state_mut().undo();
    assert_eq!(*h.state().doc(), before);
}

#[test]
fn a_time_sliced_run_takes_several_frames_and_is_the_one_shot_run() {
    let mut h = example_set_harness();
    let per_slice = 3;
    {
        let set = &mut h.state_mut().analysis.set;
        set.iterations = 12;
        set.order = 12;
        set.slicing = Slicing {
            slice_ms: f64::INFINITY,
            iterations_per_slice: Some(per_slice),
        };
    }
    h.get_by_label("Optimise").click();
    h.step();
    assert!(
        h.state().analysis.set.is_running(),
        "runs in the background"
    );
    // Progress and Cancel are shown while it runs.
    h.get_by_label_contains("optimising…");
    h.get_by_label("Cancel");
    let t0 = std::time::Instant::now();
    let frames = run_until(&mut h, 50, |a| !a.analysis.set.is_running());
    println!(
        "{frames} frames, {:.1} ms per frame in the harness",
        t0.elapsed().as_secs_f64() * 1000.0 / frames.max(1) as f64
    );
    let app = h.state();
    let out = app.analysis.set.outcome.as_ref().unwrap();
    assert!(out.slices >= 2, "{} slices", out.slices);
    // L-BFGS keeps its memory across slices: the sliced run is the one-shot run, exactly.
    let direct = optimize(&set_demos(app), &app.analysis.set.options()).unwrap();
    assert_eq!(out.iterations, direct.iterations);
    assert_eq!(out.optimized.encoding.points(), direct.encoding.points());
    assert_eq!(out.optimized.energy, direct.energy);
    assert_eq!(out.optimized.max_curvature, direct.max_curvature);
    assert_eq!(out.slices, direct.iterations.div_ceil(per_slice));
    assert!(out.optimized.terms.objective <= out.start.objective);
    assert!(out.optimized.recons.is_finite() && out.optimized.energy.optimized.is_finite());
}

#[test]
fn cancel_keeps_the_best_points_so_far() {
    let mut h = example_set_harness();
    {
        let set = &mut h.state_mut().analysis.set;
        set.iterations = 1000;
        set.slicing = Slicing {
            slice_ms: f64::INFINITY,
            iterations_per_slice: Some(1),
        };
    }
    h.get_by_label("Optimise").click();
    h.step();
    h.step();
    assert!(h.state().analysis.set.is_running());
    h.get_by_label("Cancel").click();
    h.run_ok();
    let set = &h.state().analysis.set;
    assert!(!set.is_running());
    let out = set.outcome.as_ref().unwrap();
    assert!(out.cancelled && out.iterations < 1000);
    assert!(out.optimized.terms.objective <= out.start.objective);
}

#[test]
fn the_skill_embedding_has_one_point_per_demo() {
    let mut h = harness(VapApp::with_document(None));
    h.state_mut().analysis.open.set = true;
    h.state_mut().analysis.open.skills = true;
    h.run_ok();
    h.get_by_label("Example set").click();
    h.run_ok();
    run_until(&mut h, 200, |a| a.analysis.skills.embedding.is_some());
    h.run_ok();
    let app = h.state();
    let n = app.analysis.set.members.len();
    let emb = app.analysis.skills.embedding.as_ref().unwrap();
    assert_eq!(emb.coords.len(), n);
    // PCA of vap-core's features, directly.
    let rows: Vec<_> = set_demos(app)
        .iter()
        .map(|d| vap_core::features::features(d, &Default::default()).unwrap())
        .collect();
    let direct =
        vap_app::analysis::skills::embed(&rows, vap_app::analysis::skills::Method::Pca).unwrap();
    assert_eq!(emb.coords, direct);
    // Hovering a point names its file.
    let at = app.analysis.skills.points_on_screen[4];
    let file = app.analysis.set.members[4].file.clone();
    h.hover_at(at);
    h.run_ok();
    h.run_ok();
    assert_eq!(h.state().analysis.skills.hovered, Some(4));
    assert!(h.get_all_by_label_contains(&file).next().is_some());
    // t-SNE on request.
    h.get_by_label("t-SNE").click();
    run_until(&mut h, 20, |a| {
        a.analysis
            .skills
            .embedding
            .as_ref()
            .is_some_and(|e| e.method == vap_app::analysis::skills::Method::Tsne)
    });
    assert_eq!(
        h.state()
            .analysis
            .skills
            .embedding
            .as_ref()
            .unwrap()
            .coords
            .len(),
        n
    );
}

#[test]
fn small_multiples_switch_the_canvas_dims() {
    let mut h = harness(VapApp::with_document(None));
    let (name, text) = vap_app::app::EXAMPLES[3];
    h.state_mut().open_bytes(name, text.as_bytes()).unwrap();
    h.state_mut().analysis.open.dims = true;
    h.run_ok();
    assert_eq!(h.state().doc().view_dims, [0, 1]);
    assert_eq!(h.state().analysis.dims.raw.len(), 3);
    // The third row's "y" button.
    h.get_all_by_label("to y").nth(2).unwrap().click();
    h.run_ok();
    assert_eq!(h.state().doc().view_dims, [0, 2]);
    assert_eq!(h.state().handles_on_screen.len(), h.state().doc().order + 1);
    h.get_all_by_label("to x").nth(1).unwrap().click();
    h.run_ok();
    assert_eq!(h.state().doc().view_dims, [1, 2]);
}

/// Frame times with every analysis window open and the optimisation running on a LASA-size
/// set (9 demos × 201–301 samples, n = 20; the LASA files have 1000): printed, not asserted —
/// the shared CI machine's timings vary too much for a bound (see the browser test's frames/s).
#[test]
fn frame_times_with_every_window_open() {
    let mut h = harness(VapApp::with_document(None));
    {
        let a = &mut h.state_mut().analysis;
        a.open.compare = true;
        a.open.curvature = true;
        a.open.set = true;
        a.open.skills = true;
        a.open.dims = true;
        a.colour_by_kappa = true;
        a.set.load_files(&example_set()).unwrap();
        a.set.iterations = 400;
    }
    let timed = |h: &mut Harness<'_, VapApp>| {
        let t0 = std::time::Instant::now();
        h.step();
        t0.elapsed().as_secs_f64() * 1000.0
    };
    let warm: Vec<f64> = (0..60).map(|_| timed(&mut h)).collect();
    let mut times = Vec::new();
    h.state_mut().analysis.set.start_optimize().unwrap();
    let mut frames = 0;
    while h.state().analysis.set.is_running() && frames < 400 {
        times.push(timed(&mut h));
        frames += 1;
    }
    let stats = |v: &[f64]| {
        let mut s = v.to_vec();
        s.sort_by(f64::total_cmp);
        (s[s.len() / 2], s[s.len() - 1])
    };
    let (wm, wx) = stats(&warm);
    println!(
        "filling caches (compare, features): median {wm:.1} ms, max {wx:.1} ms over 60 frames"
    );
    if !times.is_empty() {
        let (om, ox) = stats(&times);
        println!(
            "optimising: median {om:.1} ms, max {ox:.1} ms over {} frames",
            times.len()
        );
    }
    assert!(h.state().analysis.skills.embedding.is_some());
    assert!(h.state().analysis.compare.is_complete());
}

/// The 3-D view of a 3-D demonstration: a handle dragged in the view plane follows the
/// pointer, its point moves by the camera's view-plane displacement in all three dims (none
/// along the view direction), nothing else moves, and it is one undo step.
#[test]
fn the_3d_view_drags_a_vap_in_the_view_plane_and_orbits() {
    let mut h = harness(VapApp::with_document(None));
    let (name, text) = vap_app::app::EXAMPLES[3];
    h.state_mut().open_bytes(name, text.as_bytes()).unwrap();
    h.state_mut().analysis.open.orbit = true;
    h.run_ok();
    h.get_by_label("Reset view");
    let n = h.state().doc().order;
    let handles = h.state().analysis.orbit.handles_on_screen.clone();
    assert_eq!(handles.len(), n + 1);
    // A VAP drawn inside the view, clear of every other handle.
    let clear = |k: &vap_app::canvas::HandleOnScreen| {
        handles.iter().all(|o| {
            o.index == k.index || (Pos2::new(o.x, o.y) - Pos2::new(k.x, k.y)).length() > 20.0
        })
    };
    let k = handles
        .iter()
        .filter(|s| s.visible && s.index > 0 && s.index < n && clear(s))
        .min_by_key(|s| s.index.abs_diff(n / 2))
        .copied()
        .expect("a VAP clear of the others");
    let camera = h.state().analysis.orbit.camera.unwrap();
    let before = current_points(h.state());
    let history = h.state().history_len().0;
    let from = Pos2::new(k.x, k.y);
    let delta = Vec2::new(30.0, -20.0);
    drag(&mut h, from, from + delta);
    let app = h.state();
    let after = current_points(app);
    let want = camera.world_delta(delta);
    let dims = app.analysis.orbit.dims;
    let extent = 100.0;
    for (i, (a, b)) in after.iter().zip(&before).enumerate() {
        for c in 0..a.len() {
            let expected = if i == k.index {
                dims.iter()
                    .position(|&dd| dd == c)
                    .map_or(b[c], |axis| b[c] + want[axis])
            } else {
                b[c]
            };
            assert!(
                (a[c] - expected).abs() <= 1e-9 * extent,
                "point {i} dim {c}: {} vs {expected}",
                a[c]
            );
        }
    }
    let moved: f64 = (0..3)
        .map(|c| (after[k.index][c] - before[k.index][c]).powi(2))
        .sum();
    assert!(moved.sqrt() > 1e-3, "the VAP moved");
    let toward = camera.toward_viewer();
    let along: f64 = (0..3)
        .map(|axis| (after[k.index][dims[axis]] - before[k.index][dims[axis]]) * toward[axis])
        .sum();
    assert!(
        along.abs() <= 1e-9 * extent,
        "no move along the view: {along}"
    );
    // The handle is under the pointer.
    let now = app
        .analysis
        .orbit
        .handles_on_screen
        .iter()
        .find(|s| s.index == k.index)
        .copied()
        .unwrap();
    let drop = from + delta;
    assert!(
        (Pos2::new(now.x, now.y) - drop).length() < 0.5,
        "handle at ({}, {}), pointer at {drop:?}",
        now.x,
        now.y
    );
    assert_eq!(app.history_len().0, history + 1, "one undo step");
    h.state_mut().undo();
    assert_eq!(current_points(h.state()), before);

    // Dragging the background orbits; the canvas's document is untouched.
    let yaw = h.state().analysis.orbit.yaw;
    let free = {
        // A point of the view far from every handle.
        let st = &h.state().analysis.orbit;
        let view = st.rect.shrink(30.0);
        let hs = st.handles_on_screen.clone();
        (0..20)
            .flat_map(|a| (0..20).map(move |b| (a, b)))
            .map(|(a, b)| view.lerp_inside(Vec2::new(a as f32 / 19.0, b as f32 / 19.0)))
            .find(|p| {
                hs.iter()
                    .all(|o| (Pos2::new(o.x, o.y) - *p).length() > 25.0)
            })
            .unwrap()
    };
    drag(&mut h, free, free + Vec2::new(50.0, 0.0));
    assert!((h.state().analysis.orbit.yaw - (yaw + 0.5)).abs() < 1e-6);
    assert_eq!(current_points(h.state()), before);
}

#[test]
fn the_3d_view_explains_itself_for_2d_data() {
    let mut h = harness(VapApp::with_document(None));
    h.state_mut().analysis.open.orbit = true;
    h.run_ok();
    h.get_by_label_contains("needs three dims");
    assert!(h.state().analysis.orbit.handles_on_screen.is_empty());
}

/// Skill labels from a label column (else from the file name) colour the embedding: a set of
/// tables with a `skill` column shows one legend entry per skill.
#[test]
fn set_members_take_their_label_from_a_label_column() {
    let table = |skill: Option<&str>, wobble: f64| {
        let mut text = String::from(if skill.is_some() {
            "t,x,y,skill\n"
        } else {
            "t,x,y\n"
        });
        for j in 0..60 {
            let s = j as f64 / 59.0;
            let x = 10.0 * s + wobble * (9.0 * s).sin();
            let y = 5.0 * (3.0 * s).sin() + wobble * (13.0 * s).cos();
            text.push_str(&format!("{},{x},{y}", j as f64 * 0.02));
            if let Some(k) = skill {
                text.push_str(&format!(",{k}"));
            }
            text.push('\n');
        }
        text.into_bytes()
    };
    let files = vec![
        ("trial-1.csv".to_string(), table(Some("expert"), 0.1)),
        ("trial-2.csv".to_string(), table(Some("novice"), 0.8)),
        ("trial-3.csv".to_string(), table(Some("expert"), 0.15)),
        ("reach-4.csv".to_string(), table(None, 0.3)),
    ];
    let mut h = harness(VapApp::with_document(None));
    h.state_mut().analysis.set.load_files(&files).unwrap();
    let labels: Vec<_> = h
        .state()
        .analysis
        .set
        .members
        .iter()
        .map(|m| m.label.clone())
        .collect();
    assert_eq!(labels, ["expert", "novice", "expert", "reach"]);
    h.state_mut().analysis.open.skills = true;
    run_until(&mut h, 200, |a| a.analysis.skills.embedding.is_some());
    h.run_ok();
    for label in ["expert", "novice", "reach"] {
        h.get_by_label(label);
    }
    // A label that changes within a file is refused with its place, and the set is kept.
    let mut bad = table(Some("expert"), 0.1);
    bad.extend_from_slice(b"2.0,1,1,novice\n");
    let err = h
        .state_mut()
        .analysis
        .set
        .add_file("mixed.csv", &bad)
        .unwrap_err();
    assert!(err.starts_with("mixed.csv: line 62, column 4"), "{err}");
    assert_eq!(h.state().analysis.set.members.len(), 4);
}

/// A JIGSAWS file read as a pose: the 3-D view draws the decoded orientation as frames along
/// the curve (each a rotation: orthonormal axes, right-handed), the export carries the
/// orientation, and its trajectory CSV writes rotation matrices.
#[test]
fn the_3d_view_draws_a_poses_orientation_frames() {
    use vap_io::{Arm, Group, JigsawsSelection};
    let frames = 240;
    let mut text = String::new();
    for j in 0..frames {
        let s = j as f64 / (frames - 1) as f64;
        let mut f = [0.0f64; 76];
        for arm in 0..4 {
            for k in 0..3 {
                f[19 * arm + 3 + 4 * k] = 1.0;
            }
        }
        f[57..60].copy_from_slice(&[40.0 * s, 15.0 * (3.0 * s).sin(), -8.0 * s * s]);
        // A turn of 2.5 s rad about z.
        let (sin, cos) = (2.5 * s).sin_cos();
        f[60..69].copy_from_slice(&[cos, -sin, 0.0, sin, cos, 0.0, 0.0, 0.0, 1.0]);
        let line: Vec<String> = f.iter().map(|v| format!("{v:.6}")).collect();
        text.push_str(&line.join(" "));
        text.push('\n');
    }
    let mut h = harness(VapApp::with_document(None));
    h.state_mut()
        .open_bytes("Suturing_B001.txt", text.as_bytes())
        .unwrap();
    h.state_mut()
        .choose_jigsaws(JigsawsSelection::new(Arm::SlaveRight, Group::Pose));
    h.state_mut().analysis.open.orbit = true;
    h.run_ok();
    assert_eq!(h.state().doc().demo.dims.len(), 7);
    let drawn = h.state().analysis.orbit.frames.clone();
    assert_eq!(drawn.len(), vap_app::analysis::orbit::POSE_FRAMES);
    for frame in &drawn {
        let [x, y, z] = frame.axes;
        for (a, b) in [(x, y), (y, z), (x, z)] {
            assert!(a.dot(b).abs() < 1e-12);
        }
        assert!((x.cross(y) - z).length() < 1e-12, "right-handed");
        // Near the true orientation at its time (a turn about z by 2.5·s).
        let s = frame.t;
        let angle = y.x.atan2(x.x).rem_euclid(std::f64::consts::TAU);
        let want = (-2.5 * s).rem_euclid(std::f64::consts::TAU);
        let diff = (angle - want).abs();
        assert!(
            diff.min(std::f64::consts::TAU - diff) < 0.02,
            "{angle} vs {want} at s = {s}"
        );
    }
    h.get_by_label_contains("Frames: the decoded orientation");
    // The export carries the orientation and re-opens with it.
    let json = h.state().export_json().unwrap();
    let doc = vap_io::read_document("pose.vap.json", json.as_bytes()).unwrap();
    assert_eq!(
        doc.orientation.as_ref().map(|o| o.dims.clone()),
        Some(
            ["qw", "qx", "qy", "qz"]
                .map(|c| format!("slave_right_{c}"))
                .to_vec()
        )
    );
    let csv = h.state().export_trajectory_csv().unwrap();
    let header = csv.lines().next().unwrap();
    assert!(
        header.contains("slave_right_r1") && header.contains("slave_right_wz_acc"),
        "{header}"
    );
    // Viewing other dims: no frames, and the view says why.
    h.state_mut().analysis.orbit.dims = [0, 1, 3];
    h.run_ok();
    assert!(h.state().analysis.orbit.frames.is_empty());
    h.get_by_label_contains("shows as frames when x, y and z are its three");
}

/// The timing switch beside the fit switch: "warped" fits the warp with δ, says what it found
/// and how much lower the error is, and the basis plot's functions peak at the warped times.
#[test]
fn the_timing_switch_fits_a_warp_and_reports_it() {
    let mut h = harness(VapApp::with_document(None));
    h.run_ok();
    let uniform_l2 = h.state().derived().as_ref().unwrap().error.l2;
    h.get_by_label("warped").click();
    h.run_ok();
    let d = h.state().derived().as_ref().unwrap();
    assert!(!d.timing.is_uniform(), "{:?}", d.timing);
    assert!(d.error.l2 < uniform_l2, "{} vs {uniform_l2}", d.error.l2);
    let search = d.timing_search.clone().unwrap();
    h.get_by_label_contains("below uniform");
    // Undo returns to the uniform timing and its fit.
    h.state_mut().undo();
    h.run_ok();
    let d = h.state().derived().as_ref().unwrap();
    assert!(d.timing.is_uniform());
    assert!((d.error.l2 - uniform_l2).abs() <= 1e-12 * uniform_l2);
    assert!(search.l2 <= search.uniform_l2);
}

/// The periodic gallery example: a closed polygon of 15 points at the estimated period; a
/// dragged point moves alone and the curve stays closed; the export is a periodic document
/// that decodes, outside the editor, to the curve shown.
#[test]
fn the_periodic_example_is_a_closed_polygon_that_stays_closed_when_dragged() {
    use vap_app::document::{Command, Family};
    let mut h = harness(VapApp::with_document(None));
    h.state_mut().open_example("suture-loops").unwrap();
    h.run_ok();
    let doc = h.state().doc().clone();
    assert_eq!(doc.family, Family::Periodic);
    let period = doc.period.unwrap();
    assert!((period - 2.0).abs() < 2e-3, "{period}");
    let d = h.state().derived().as_ref().unwrap();
    assert_eq!(d.points.ncols(), 15);
    let closes = |c: &nalgebra::DMatrix<f64>| (c.column(0) - c.column(c.ncols() - 1)).amax();
    assert!(closes(&d.curve) < 1e-9, "the curve closes");
    assert!(d.error.rmse < 0.3, "{}", d.error.rmse);
    let fitted = d.points.clone();
    // Drag point 0 (an open basis's source, which would move everything): only it moves.
    let mut to: Vec<f64> = fitted.column(0).iter().copied().collect();
    to[0] += 4.0;
    h.state_mut()
        .apply(Command::DragPoint { index: 0, to })
        .unwrap();
    h.run_ok();
    let d = h.state().derived().as_ref().unwrap();
    assert!((d.points[(0, 0)] - fitted[(0, 0)] - 4.0).abs() < 1e-12);
    assert_eq!(d.points.columns(1, 14), fitted.columns(1, 14));
    assert!(closes(&d.curve) < 1e-9, "still closed after the drag");
    // The export decodes outside the editor to the curve the editor shows.
    let json = h.state().export_json().unwrap();
    let vd = vap_io::read_document("loops.vap.json", json.as_bytes()).unwrap();
    assert_eq!(vd.basis.kind, "periodic");
    assert_eq!(vd.points.len(), 15);
    let enc = vap_io::encoded::periodic_of("loops.vap.json", &vd)
        .unwrap()
        .unwrap();
    let at = enc.decode(&vd.trajectory.t).unwrap();
    let shown = d.curve_at_samples();
    assert!((at - shown).amax() < 1e-9);
    // The curvature window measures the closed curve: κ finite, the same at both ends of the
    // cycle.
    h.state_mut().analysis.open.curvature = true;
    h.run_ok();
    let kappa = h.state().analysis.curvature.encoded.clone().unwrap();
    assert!(kappa.iter().all(|k| k.is_finite() && *k >= 0.0));
    let (first, last) = (kappa[0], kappa[kappa.len() - 1]);
    assert!(
        (first - last).abs() <= 1e-9 * first.max(1e-12),
        "{first} vs {last}"
    );
    // Its share link reopens the same periodic document, cycle and points included.
    let link = h.state().share_link().unwrap();
    let before = h.state().doc().clone();
    h.state_mut().open_link(&link).unwrap();
    assert_eq!(h.state().doc(), &before);
}

/// The Compare window on a periodic document compares the periodic basis with a Fourier series
/// and the rhythmic DMP at equal numbers per dim, its δ curve is the periodic basis's, and the
/// open bases' manipulability plot is left out.
#[test]
fn compare_on_the_periodic_basis_reports_its_own_baselines() {
    use vap_core::periodic::{PeriodicBasis, fit_points, phases_of};
    let mut h = harness(VapApp::with_document(None));
    h.state_mut().open_example("suture-loops").unwrap();
    h.run_ok();
    h.state_mut().analysis.open.compare = true;
    h.run_ok();
    let frames = run_until(&mut h, 400, |a| a.analysis.compare.is_complete());
    let app = h.state();
    let doc = app.doc();
    let demo = doc.demo.to_demo().unwrap();
    let (phases, period) = phases_of(&demo, doc.period).unwrap();
    let f = demo.positions();
    let k = doc.order + 1;
    let fits = app.analysis.compare.fits.as_ref().unwrap();
    let names: Vec<&str> = fits.fits.iter().map(|b| b.name).collect();
    assert_eq!(names, ["Periodic", "Fourier", "Rhythmic DMP"]);
    assert_eq!(fits.periodic, Some((period, (k - 1) / 2)));
    // The periodic fit is the editor's own, to rounding.
    let own = fits.fits[0].error.as_ref().unwrap();
    let shown = app.derived().as_ref().unwrap().fitted_error;
    assert!(
        (own.l2 - shown.l2).abs() <= 1e-9 * shown.l2,
        "{own:?} vs {shown:?}"
    );
    let fourier = vap_core::rhythm::fourier_l2(&phases, f, (k - 1) / 2).unwrap();
    assert_eq!(fits.fits[1].error.as_ref().unwrap().l2, fourier);
    let dmp = vap_core::rhythm::rhythmic_dmp_l2(&phases, f, k - 1)
        .unwrap()
        .0;
    assert_eq!(fits.fits[2].error.as_ref().unwrap().l2, dmp);
    assert!(fits.fits[1].error.as_ref().unwrap().max.is_nan());
    // The δ curve: the periodic basis's error, no lower anywhere than at the automatic δ.
    let curve = app.analysis.compare.delta_curve.as_ref().unwrap();
    assert_eq!(curve.auto, Some(doc.delta));
    let (x, l2) = curve.points[30];
    let want = fit_points(&PeriodicBasis::new(k, 10f64.powf(x)).unwrap(), &phases, f)
        .unwrap()
        .1;
    assert_eq!(l2, want);
    let min = curve
        .points
        .iter()
        .map(|p| p.1)
        .fold(f64::INFINITY, f64::min);
    assert!(
        min >= own.l2 * (1.0 - 1e-9),
        "grid min {min} < δ* error {}",
        own.l2
    );
    assert!(app.analysis.compare.manip.as_ref().unwrap().skipped);
    println!("periodic compare complete after {frames} frames");
    assert!(h.get_all_by_label("Rhythmic DMP").next().is_some());
}

/// The periodic family's cycle can be set by hand from its estimate: a keyboard step on the
/// period field changes the cycle the fit uses, and Undo brings the estimate back.
#[test]
fn the_periodic_cycle_is_set_by_hand_from_its_estimate() {
    let mut h = harness(VapApp::with_document(None));
    h.state_mut().open_example("suture-loops").unwrap();
    h.run_ok();
    let estimate = h.state().doc().period.unwrap();
    let field = h.get_by(|n| {
        n.role() == egui::accesskit::Role::SpinButton
            && n.value().is_some_and(|v| v.starts_with("period "))
    });
    field.focus();
    h.run_ok();
    h.key_press(egui::Key::ArrowUp);
    h.run_ok();
    let set = h.state().doc().period.unwrap();
    assert!(
        set > estimate && set < 1.01 * estimate,
        "{estimate} → {set}"
    );
    let shown = h.state().derived().as_ref().unwrap();
    assert_eq!(shown.periodic.as_ref().unwrap().period_secs(), set);
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::Z);
    h.run_ok();
    assert_eq!(h.state().doc().period, Some(estimate));
}
