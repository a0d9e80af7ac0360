//! Per-frame cost of the editor without a GPU: run the whole UI and tessellate, while a VAP is
//! being dragged on a 10 000-sample demonstration with n = 30 (issue 5: ≤ 4 ms per frame).
#![allow(clippy::unwrap_used, clippy::expect_used)] // a bench: setup failures are bugs

use criterion::{Criterion, criterion_group, criterion_main};
use egui::{Event, PointerButton, Pos2, RawInput, Rect, pos2, vec2};
use vap_app::VapApp;
use vap_app::document::{Command, DemoData};

fn big_demo() -> DemoData {
    let mut spec = vap_core::synth::example("passage").expect("example");
    spec.rate_hz = 10_000.0 / spec.duration_secs;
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

fn benches(c: &mut Criterion) {
    let ctx = egui::Context::default();
    let mut app = VapApp::with_document(None);
    app.run(Command::LoadDemo(Box::new(big_demo())), false);
    app.run(Command::SetDelta(300.0), false);
    app.run(Command::SetOrder(30), false);
    assert_eq!(app.doc.demo.t.len(), 10_001);
    let mut time = 0.0;
    let mut frame = |app: &mut VapApp, events: Vec<Event>| {
        time += 1.0 / 60.0;
        let mut out = ctx.run_ui(input(events, time), |ui| app.frame_ui(ui));
        out.textures_delta.clear();
        ctx.tessellate(out.shapes, out.pixels_per_point)
    };
    // Two frames to lay out, then press on VAP 15.
    frame(&mut app, vec![]);
    frame(&mut app, vec![]);
    let h = app
        .handles_on_screen
        .iter()
        .find(|h| h.index == 15)
        .copied()
        .expect("handle 15");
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
    let mut k = 0u32;
    c.bench_function("editor frame while dragging a VAP (m=10000, n=30)", |b| {
        b.iter(|| {
            k += 1;
            let wiggle = vec2((k % 40) as f32 - 20.0, ((k / 3) % 30) as f32 - 15.0);
            frame(&mut app, vec![Event::PointerMoved(start + wiggle)])
        });
    });
    assert!(app.doc.points.is_some(), "the bench must actually drag");
}

criterion_group!(frame_benches, benches);
criterion_main!(frame_benches);
