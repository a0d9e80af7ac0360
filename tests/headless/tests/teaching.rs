//! The teaching and sharing features, driven headless: draw mode with simulated
//! pointer events, the gallery, the labels overlay, the theme, share links, figures.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::float_cmp)] // tests: exact on purpose

mod common;

use egui::{Color32, Pos2, Vec2};
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use proptest::prelude::*;
use vap_app::VapApp;
use vap_app::app::{Figure, Theme};
use vap_app::document::{Command, DemoData, Document, Family};
use vap_app::figure::Prim;
use vap_app::gallery::GALLERY;
use vap_app::{draw, share};

const SIZE: Vec2 = Vec2::new(1280.0, 820.0);

fn app() -> VapApp {
    let mut app = VapApp::with_document(None);
    app.offer_downloads = false;
    app
}

fn harness(app: VapApp) -> Harness<'static, VapApp> {
    common::harness_sized(app, SIZE)
}

/// One frame at egui time `t` (seconds) with `event`.
fn step_at(h: &mut Harness<'_, VapApp>, t: f64, event: egui::Event) {
    h.input_mut().time = Some(t);
    h.event(event);
    h.step();
}

/// A stroke of `moves` pointer moves, `dt` seconds apart, along a curve across the canvas.
fn draw_stroke(h: &mut Harness<'_, VapApp>, moves: usize, dt: f64) -> (Pos2, Pos2) {
    let rect = h.state().canvas.rect;
    let at = |s: f32| {
        rect.left_center()
            + Vec2::new(
                rect.width() * (0.2 + 0.6 * s),
                -rect.height() * 0.25 * (std::f32::consts::PI * s).sin(),
            )
    };
    let t0 = 100.0;
    step_at(h, t0, egui::Event::PointerMoved(at(0.0)));
    step_at(
        h,
        t0,
        egui::Event::PointerButton {
            pos: at(0.0),
            button: egui::PointerButton::Primary,
            pressed: true,
            modifiers: egui::Modifiers::NONE,
        },
    );
    for k in 1..=moves {
        let s = k as f32 / moves as f32;
        step_at(h, t0 + k as f64 * dt, egui::Event::PointerMoved(at(s)));
    }
    step_at(
        h,
        t0 + (moves as f64 + 0.5) * dt,
        egui::Event::PointerButton {
            pos: at(1.0),
            button: egui::PointerButton::Primary,
            pressed: false,
            modifiers: egui::Modifiers::NONE,
        },
    );
    h.input_mut().time = None;
    h.run();
    (at(0.0), at(1.0))
}

#[test]
fn drawing_a_stroke_makes_an_encoded_demonstration_with_its_timing() {
    let mut h = harness(app());
    let before = h.state().doc().clone();
    h.get_by_label("Draw").click();
    h.run();
    assert!(h.state().draw_mode);
    let (from, to) = draw_stroke(&mut h, 60, 0.02);
    let app = h.state();
    let demo = &app.doc().demo;
    assert!(demo.name.starts_with("drawn stroke"), "{}", demo.name);
    // The press, one sample per move, and none extra at the release (it did not move).
    assert_eq!(demo.t.len(), 61, "one sample per frame that moved");
    assert_eq!(demo.t[0], 0.0);
    assert_eq!(demo.t[1], 0.02, "real time, whole milliseconds");
    assert_eq!(*demo.t.last().unwrap(), 1.2);
    // Where the pointer was, in world units.
    let [x0, y0] = app.canvas.world_from_screen(from);
    let [x1, y1] = app.canvas.world_from_screen(to);
    let step = 1.0 / app.canvas.scale; // one screen point
    assert!((demo.positions[0][0] - x0).abs() < step && (demo.positions[0][1] - y0).abs() < step);
    let last = demo.positions.last().unwrap();
    assert!((last[0] - x1).abs() < step && (last[1] - y1).abs() < step);
    // Encoded at once: n + 1 points, a finite error.
    let d = app.derived().as_ref().unwrap();
    assert_eq!(d.points.ncols(), app.doc().order + 1);
    assert!(d.error.rmse.is_finite(), "{}", d.error.rmse);
    assert!(
        app.status
            .as_ref()
            .unwrap()
            .text
            .starts_with("Drew 61 samples")
    );
    // One undo step back to what was there.
    assert_eq!(h.state().history_len().0, 1);
    h.state_mut().undo();
    h.run();
    assert_eq!(*h.state().doc(), before);
}

#[test]
fn a_hasty_stroke_has_fewer_samples_than_a_careful_one() {
    let mut careful = harness(app());
    careful.state_mut().draw_mode = true;
    draw_stroke(&mut careful, 90, 0.033);
    let mut hasty = harness(app());
    hasty.state_mut().draw_mode = true;
    draw_stroke(&mut hasty, 20, 0.016);
    let (c, h) = (&careful.state().doc().demo, &hasty.state().doc().demo);
    assert!(c.t.len() > 4 * h.t.len(), "{} vs {}", c.t.len(), h.t.len());
    assert!(c.t.last().unwrap() > &(8.0 * h.t.last().unwrap()));
}

#[test]
fn a_click_in_draw_mode_is_not_a_demonstration() {
    let mut h = harness(app());
    let before = h.state().doc().clone();
    h.state_mut().draw_mode = true;
    draw_stroke(&mut h, 3, 0.02);
    assert_eq!(*h.state().doc(), before);
    let status = h.state().status.clone().unwrap();
    assert!(
        !status.is_error && status.text.contains("4 samples"),
        "{}",
        status.text
    );
    h.get_by_label_contains("at least 10");
}

#[test]
fn the_gallery_lists_every_example_and_opens_each() {
    let mut h = harness(app());
    h.get_by_label("Gallery").click();
    h.run();
    assert!(h.state().gallery_open);
    for e in &GALLERY {
        h.get_by_label(e.title);
        h.get_by_label_contains(&e.text[..30]);
    }
    for (k, e) in GALLERY.iter().enumerate().rev() {
        h.get_all_by_label("Open").nth(k).unwrap().scroll_to_me();
        h.run();
        h.get_all_by_label("Open").nth(k).unwrap().click();
        h.run();
        let app = h.state();
        assert_eq!(app.doc().demo.name, e.name);
        assert_eq!(*app.doc().demo, vap_app::gallery::demo(e.name).unwrap());
        assert_eq!(
            app.derived().as_ref().unwrap().points.ncols(),
            app.doc().order + 1
        );
        assert!(app.status.as_ref().unwrap().text.contains(e.title));
    }
    // From the last to the first: every open changed the document, one undo step each.
    assert_eq!(
        h.state().history_len().0,
        GALLERY.len(),
        "each open is an undo step"
    );
}

fn texts(app: &VapApp) -> Vec<String> {
    app.canvas_scene
        .prims
        .iter()
        .filter_map(|p| match p {
            Prim::Text { text, .. } => Some(text.clone()),
            _ => None,
        })
        .collect()
}

#[test]
fn the_labels_overlay_names_source_sink_and_vaps() {
    let mut h = harness(app());
    assert!(!texts(h.state()).iter().any(|t| t == "source"));
    h.get_by_label("Labels").click();
    h.run();
    let app = h.state();
    assert!(app.prefs.labels);
    let t = texts(app);
    assert!(
        t.iter().any(|t| t == "source") && t.iter().any(|t| t == "sink"),
        "{t:?}"
    );
    let visible_vaps = app
        .handles_on_screen
        .iter()
        .filter(|s| s.visible && s.index > 0 && s.index < app.doc().order)
        .count();
    let vap_labels = t.iter().filter(|t| t.starts_with("VAP ")).count();
    assert_eq!(vap_labels, visible_vaps);
    assert!(visible_vaps > 0);
    // The legend explains the curves, and the figure carries the labels too.
    for name in ["demonstration", "encoding", "attention polygon"] {
        assert!(t.iter().any(|t| t == name), "{name}");
    }
    let svg = app.figure_svg(Figure::Canvas).unwrap();
    assert!(svg.contains(">source</text>") && svg.contains(">VAP 1</text>"));
}

#[test]
fn controls_explain_themselves_on_hover() {
    let mut h = harness(app());
    use egui::accesskit::Role;
    for (role, label, words) in [
        (Role::Slider, "order n", "How many points"),
        (Role::Slider, "δ", "How local each VAP"),
        (
            Role::Label,
            "manipulability μ",
            "How evenly the points control",
        ),
        (Role::Button, "Copy link", "exactly this view"),
        (Role::Button, "Draw", "careful and a hasty stroke"),
    ] {
        h.get_by_role_and_label(role, label).hover();
        // Tooltips show after a short rest of the pointer.
        for _ in 0..4 {
            h.step();
        }
        h.run();
        h.get_by_label_contains(words);
    }
    // The attention polygon, in the canvas legend.
    let rect = h.state().canvas.rect;
    let legend = egui::pos2(rect.right() - 80.0, rect.top() + 10.0 + 18.0 * 2.5);
    h.hover_at(legend);
    for _ in 0..4 {
        h.step();
    }
    h.run();
    h.get_by_label_contains("rubber band");
}

#[test]
fn the_theme_toggle_switches_the_canvas_and_is_kept() {
    let mut h = harness(app());
    h.get_by_label("Light").click();
    h.run();
    h.run();
    let app = h.state();
    assert_eq!(app.prefs.theme, Theme::Light);
    assert_eq!(h.ctx.theme(), egui::Theme::Light);
    assert!(!app.dark);
    let bg = |app: &VapApp| match &app.canvas_scene.prims[0] {
        Prim::Rect { fill, .. } => *fill,
        other => panic!("{other:?}"),
    };
    assert_eq!(bg(app), Color32::WHITE);
    assert!(
        app.figure_svg(Figure::Canvas)
            .unwrap()
            .contains(r##"fill="#ffffff""##)
    );
    assert!(
        app.figure_svg(Figure::Basis)
            .unwrap()
            .contains(r##"fill="#ffffff""##)
    );
    h.get_by_label("Dark").click();
    h.run();
    h.run();
    assert_eq!(h.state().prefs.theme, Theme::Dark);
    assert!(h.state().dark);
    assert_ne!(bg(h.state()), Color32::WHITE);
}

#[test]
fn a_link_restores_the_view_and_undo_brings_back_the_previous_document() {
    let mut h = harness(app());
    // An edited example: move a VAP, change δ by hand.
    h.state_mut().run(Command::SetDelta(77.25), false);
    let base = h.state().derived().as_ref().unwrap().points_rows();
    let mut to = base[4].clone();
    to[0] += 3.5;
    h.state_mut()
        .run(Command::DragPoint { index: 4, to }, false);
    h.run();
    let shown = h.state().doc().clone();
    let json = h.state().export_json().unwrap();
    // "Copy link": the link goes to the clipboard and into the link window.
    h.get_by_label("Copy link").click();
    h.run();
    let link = h.state().last_link.clone().unwrap();
    assert!(
        link.starts_with("#v1."),
        "natively, without VAP_STUDIO_URL: {link}"
    );
    assert!(
        link.len() < 400,
        "an edited example is short: {} characters",
        link.len()
    );
    h.get_by_label_contains(&format!("{} characters. The document travels", link.len()));

    // Someone else, with other work open, opens it.
    let mut other = harness(app());
    other.state_mut().open_example("tremor").unwrap();
    other.run();
    let theirs = other.state().doc().clone();
    other
        .state_mut()
        .open_link(&format!("https://teach.example/vap/?renderer=gl{link}"))
        .unwrap();
    other.run();
    assert_eq!(*other.state().doc(), shown);
    assert_eq!(
        other.state().export_json().unwrap(),
        json,
        "the same document, bit for bit"
    );
    other.state_mut().undo();
    other.run();
    assert_eq!(*other.state().doc(), theirs, "undo brings back their work");

    // A broken link changes nothing and says so.
    let err = other.state_mut().open_link("#v1.garbage!").unwrap_err();
    assert!(err.starts_with("share link:"), "{err}");
    assert_eq!(*other.state().doc(), theirs);
    let err = other.state_mut().open_link("#v7.AAAA").unwrap_err();
    assert!(err.contains("update VAP Studio"), "{err}");
}

#[test]
fn the_link_window_opens_a_pasted_link() {
    let mut source = harness(app());
    source.state_mut().open_example("loop-3d").unwrap();
    source.state_mut().run(Command::SetViewDims([0, 2]), false);
    source
        .state_mut()
        .run(Command::SetFamily(Family::Bernstein), false);
    let link = source.state().share_link().unwrap();
    let mut h = harness(app());
    h.get_by_label("Open link…").click();
    h.run();
    h.get_by_role(egui::accesskit::Role::TextInput).focus();
    h.run();
    h.state_mut().link_input = link;
    h.run();
    h.get_by_label("Open").click();
    h.run();
    assert_eq!(h.state().doc(), source.state().doc());
    assert!(h.state().link_input.is_empty());
}

#[test]
fn a_document_too_large_for_a_link_says_so_with_the_size() {
    let mut h = harness(app());
    // 5000 samples of irrational values: no grid, raw doubles.
    let t: Vec<f64> = (0..5000).map(|j| f64::from(j) / 100.0).collect();
    let positions = t
        .iter()
        .map(|&s| vec![s.sin() * 3.1, s.cos() * 2.7])
        .collect();
    let demo = DemoData {
        name: "big".into(),
        dims: vec!["x".into(), "y".into()],
        t,
        positions,
        orientation: None,
    };
    h.state_mut().run(Command::LoadDemo(Box::new(demo)), false);
    let err = h.state().share_link().unwrap_err();
    assert!(
        err.contains("too large for a link") && err.contains("at most 8192"),
        "{err}"
    );
    h.state_mut().copy_link();
    h.run();
    let status = h.state().status.clone().unwrap();
    assert!(status.is_error && status.text.contains("bytes long"));
}

#[test]
fn figures_export_as_svg_and_png() {
    let size = Vec2::new(900.0, 600.0);
    let mut app = app();
    app.apply(Command::SetDelta(150.0)).unwrap();
    let mut h = Harness::builder()
        .with_size(size)
        .with_pixels_per_point(1.5)
        .wgpu()
        .build_ui_state(|ui, app: &mut VapApp| app.frame_ui(ui), app);
    h.run();
    let rect = h.state().canvas.rect;
    let svg = h.state().figure_svg(Figure::Canvas).unwrap();
    assert!(svg.starts_with("<?xml") && svg.trim_end().ends_with("</svg>"));
    let view_box: Vec<f32> = svg
        .split("viewBox=\"0 0 ")
        .nth(1)
        .and_then(|s| s.split('"').next())
        .unwrap()
        .split(' ')
        .map(|v| v.parse().unwrap())
        .collect();
    assert!(
        (view_box[0] - rect.width()).abs() < 0.01 && (view_box[1] - rect.height()).abs() < 0.01,
        "{view_box:?} vs {rect:?}"
    );
    assert!(svg.matches("<polyline").count() >= 3);
    assert!(svg.matches("<circle").count() > h.state().doc().order);
    let basis = h.state().figure_svg(Figure::Basis).unwrap();
    // One polyline per basis function, plus grid lines and the frame.
    assert!(basis.matches("<polyline").count() > h.state().doc().order + 1);
    assert!(
        h.state()
            .figure_svg(Figure::Error)
            .unwrap()
            .contains("rmse")
    );

    // The PNG of the canvas: a screenshot of the next frame, cropped.
    h.state_mut().request_png(Figure::Canvas, true);
    for _ in 0..4 {
        h.step();
    }
    let png = h.state().last_png.clone().expect("a PNG");
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    let w = u32::from_be_bytes(png[16..20].try_into().unwrap());
    let hh = u32::from_be_bytes(png[20..24].try_into().unwrap());
    // Pixel edges are rounded: within one pixel of the canvas size at 1.5 pixels per point.
    assert!(
        w.abs_diff((rect.width() * 1.5).round() as u32) <= 1,
        "{w} for {rect:?}"
    );
    assert!(
        hh.abs_diff((rect.height() * 1.5).round() as u32) <= 1,
        "{hh} for {rect:?}"
    );
    let saved = h.state().last_saved.clone().unwrap();
    assert!(saved.name.ends_with("-canvas.png") && saved.mime == "image/png");
    assert_eq!(saved.bytes, png);
    // And of the plots.
    h.state_mut().request_png(Figure::Plots, false);
    for _ in 0..4 {
        h.step();
    }
    let plots = h.state().last_png.clone().expect("a PNG of the plots");
    let w = u32::from_be_bytes(plots[16..20].try_into().unwrap());
    let want = (h.state().plots_rect.width() * 1.5).round() as u32;
    assert!(w.abs_diff(want) <= 1, "{w} vs {want}");
}

/// Link lengths for the closing note: `cargo test -p vap-headless-tests link_lengths -- --nocapture`.
#[test]
fn link_lengths() {
    for e in &GALLERY {
        let doc = Document::new(vap_app::gallery::demo(e.name).unwrap());
        let plain = share::fragment_of(&doc).unwrap();
        let mut app = VapApp::with_document(Some(doc));
        let base = app.derived().as_ref().unwrap().points_rows();
        let mut to = base[3].clone();
        to[0] += 1.25;
        app.apply(Command::DragPoint { index: 3, to }).unwrap();
        let edited = share::fragment_of(app.doc()).unwrap();
        println!(
            "link length: example {:<10} {:>4} characters, with one VAP moved {:>4}",
            e.name,
            plain.len() + 1,
            edited.len() + 1
        );
        assert!(plain.len() < 64 && edited.len() < 500);
    }
    // Drawn strokes at 60 Hz with a jittery frame clock, 1 to 10 s.
    for secs in [1.0, 2.0, 3.0, 4.0, 10.0] {
        let demo = synthetic_stroke(secs, 7);
        let doc = Document::new(demo);
        let link = share::fragment_of(&doc).unwrap();
        assert_eq!(share::document_of_link(&link).unwrap(), doc);
        println!(
            "link length: drawn stroke {secs:>4} s, {:>4} samples: {:>5} characters",
            doc.demo.t.len(),
            link.len() + 1
        );
        if secs <= 4.0 {
            assert!(link.len() < 2048, "{secs} s: {}", link.len());
        }
    }
}

/// A hand-like stroke through the recorder: a figure-of-eight-ish path with varying speed,
/// sampled at a 60 Hz frame clock with jitter, at 4 points per world unit.
fn synthetic_stroke(secs: f64, seed: u64) -> DemoData {
    let mut state = seed;
    let mut rand = move || {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let path = |s: f64| {
        let u = s * s * (3.0 - 2.0 * s); // slow start and end
        [
            60.0 * (2.0 * std::f64::consts::PI * u).sin() + 10.0 * u,
            25.0 * (4.0 * std::f64::consts::PI * u).sin(),
        ]
    };
    let mut stroke = draw::Stroke::begin(5.0, path(0.0), 4.0);
    let mut t = 0.0;
    while t < secs {
        t += 1.0 / 60.0 + (rand() - 0.5) * 0.004;
        let wobble = [(rand() - 0.5) * 0.3, (rand() - 0.5) * 0.3];
        let p = path((t / secs).min(1.0));
        stroke.push(5.0 + t, [p[0] + wobble[0], p[1] + wobble[1]]);
    }
    stroke.finish(["x".into(), "y".into()]).unwrap()
}

fn arb_document() -> impl Strategy<Value = Document> {
    (
        prop::sample::select(GALLERY.iter().map(|e| e.name).collect::<Vec<_>>()),
        any::<bool>(),
        0.5f64..12.0,
        any::<u64>(),
        1usize..20,
        any::<bool>(),
        any::<bool>(),
        1e-2f64..1e5,
        any::<bool>(),
        -50.0f64..50.0,
    )
        .prop_map(
            |(example, drawn, secs, seed, order, bern, auto, delta, edited, shift)| {
                let demo = if drawn {
                    synthetic_stroke(secs, seed)
                } else {
                    vap_app::gallery::demo(example).unwrap()
                };
                let mut doc = Document::new(demo);
                doc.order = order.min(doc.max_order());
                doc.family = if bern {
                    Family::Bernstein
                } else {
                    Family::NBernstein
                };
                doc.delta = delta;
                doc.delta_auto = auto;
                doc.view_dims = [doc.dim_count() - 1, 0];
                if edited {
                    let d = doc.dim_count();
                    doc.points = Some(
                        (0..=doc.order)
                            .map(|i| {
                                (0..d)
                                    .map(|c| shift * (i as f64 + 1.0) / (c as f64 + 3.0))
                                    .collect()
                            })
                            .collect(),
                    );
                }
                doc
            },
        )
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, failure_persistence: None, ..ProptestConfig::default() })]

    /// Every editor document (bundled examples by name, drawn strokes by their samples, any
    /// settings and edits) comes back from its link bit for bit.
    #[test]
    fn editor_documents_round_trip_through_links(doc in arb_document()) {
        let link = share::fragment_of(&doc).unwrap();
        prop_assert!(link.starts_with("v1."));
        let back = share::document_of_link(&format!("#{link}")).unwrap();
        prop_assert_eq!(back, doc);
    }
}
