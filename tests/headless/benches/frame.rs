//! Per-frame cost of the editor without a GPU: run the whole UI and tessellate, while a VAP is
//! being dragged: on a 10 000-sample demonstration with n = 30 (target: ≤ 4 ms per frame), on
//! 100 000 samples, and on JIGSAWS-size data, 76 dims × 5000 frames, with the small
//! multiples and the 3-D view open.
#![allow(clippy::unwrap_used, clippy::expect_used)] // a bench: setup failures are bugs

use criterion::{Criterion, criterion_group, criterion_main};
use egui::{Event, PointerButton, Pos2, RawInput, Rect, pos2, vec2};
use vap_app::VapApp;
use vap_app::document::{Command, DemoData};

fn big_demo(samples: usize) -> DemoData {
    let mut spec = vap_core::synth::example("passage").expect("example");
    spec.rate_hz = samples as f64 / spec.duration_secs;
    let demo = vap_core::synth::synthesize(&spec).expect("synthesizes");
    DemoData::from_demo(&demo)
}

fn input(events: Vec<Event>, time: f64) -> RawInput {
    RawInput {
        screen_rect: Some(Rect::from_min_size(Pos2::ZERO, vec2(1280.0, 820.0))),
        time: Some(time),
        events,
        ..Default::default()
    }
}

/// A JIGSAWS-size recording: 76 kinematic channels × 5000 frames at 30 Hz, smooth and
/// different per channel.
fn jigsaws_size_demo() -> DemoData {
    let (d, m) = (76, 5000);
    let t: Vec<f64> = (0..m).map(|j| j as f64 / 30.0).collect();
    let positions = (0..m)
        .map(|j| {
            let s = j as f64 / (m - 1) as f64;
            (0..d)
                .map(|c| {
                    let cf = c as f64;
                    0.05 * (1.0 + cf % 7.0) * (6.0 * s + 0.4 * cf).sin() + 0.01 * cf * s
                })
                .collect()
        })
        .collect();
    DemoData {
        name: "jigsaws-size (76 × 5000)".into(),
        dims: (0..d).map(|c| format!("k{c}")).collect(),
        t,
        positions,
        orientation: None,
    }
}

/// Frames while the VAP nearest `n/2` is dragged on the canvas; `setup` opens windows and the
/// like once the drag has started, because windows open over the free canvas and may cover
/// every handle.
fn drag_bench(
    c: &mut Criterion,
    name: &str,
    demo: DemoData,
    order: usize,
    delta: f64,
    setup: impl FnOnce(&mut VapApp),
) {
    let ctx = egui::Context::default();
    let mut app = VapApp::with_document(None);
    let m = demo.t.len();
    app.run(Command::LoadDemo(Box::new(demo)), false);
    app.run(Command::SetDelta(delta), false);
    app.run(Command::SetOrder(order), false);
    assert_eq!(app.doc().demo.t.len(), m);
    let mut time = 0.0;
    let mut frame = |app: &mut VapApp, events: Vec<Event>| {
        time += 1.0 / 60.0;
        let mut out = ctx.run_ui(input(events, time), |ui| app.frame_ui(ui));
        out.textures_delta.clear();
        ctx.tessellate(out.shapes, out.pixels_per_point)
    };
    // A few frames to lay out (windows size themselves), then press on the middle VAP.
    for _ in 0..4 {
        frame(&mut app, vec![]);
    }
    // A VAP on the canvas that no window covers.
    let uncovered = |h: &vap_app::canvas::HandleOnScreen| {
        ctx.layer_id_at(pos2(h.x, h.y))
            .is_none_or(|layer| layer.order == egui::Order::Background)
    };
    let h = app
        .handles_on_screen
        .iter()
        .filter(|h| h.visible && h.index > 0 && h.index < order && uncovered(h))
        .min_by_key(|h| h.index.abs_diff(order / 2))
        .copied()
        .expect("a visible VAP no window covers");
    let start = pos2(h.x, h.y);
    frame(&mut app, vec![Event::PointerMoved(start)]);
    frame(
        &mut app,
        vec![Event::PointerButton {
            pos: start,
            button: PointerButton::Primary,
            pressed: true,
            modifiers: Default::default(),
        }],
    );
    frame(&mut app, vec![Event::PointerMoved(start + vec2(6.0, 4.0))]);
    setup(&mut app);
    for _ in 0..4 {
        frame(&mut app, vec![]);
    }
    let before = app.doc().points.clone();
    let mut k = 0u32;
    c.bench_function(name, |b| {
        b.iter(|| {
            k += 1;
            let wiggle = vec2((k % 40) as f32 - 20.0, ((k / 3) % 30) as f32 - 15.0);
            frame(&mut app, vec![Event::PointerMoved(start + wiggle)])
        });
    });
    assert!(
        app.doc().points.is_some() && app.doc().points != before,
        "the bench must actually drag"
    );
}

fn benches(c: &mut Criterion) {
    drag_bench(
        c,
        "editor frame while dragging a VAP (m=10000, n=30)",
        big_demo(10_000),
        30,
        300.0,
        |_| {},
    );
    // A 100 000-sample demonstration stays interactive (decimated for drawing only).
    drag_bench(
        c,
        "editor frame while dragging a VAP (m=100000, n=30)",
        big_demo(100_000),
        30,
        300.0,
        |_| {},
    );
    // JIGSAWS-size data with the small multiples and the 3-D view open.
    drag_bench(
        c,
        "editor frame while dragging a VAP (76 dims x 5000, n=20, all dims + 3-D view open)",
        jigsaws_size_demo(),
        20,
        50.0,
        |app| {
            app.analysis.open.dims = true;
            app.analysis.open.orbit = true;
        },
    );
}

criterion_group!(frame_benches, benches);
criterion_main!(frame_benches);
