//! Helpers the headless test files share (each file is its own crate and uses some of them).
#![allow(dead_code, clippy::unwrap_used)]

use egui::{Pos2, Vec2};
use egui_kittest::Harness;
use vap_app::VapApp;

/// The editor in a window of `size` points, one frame run.
pub fn harness_sized(app: VapApp, size: Vec2) -> Harness<'static, VapApp> {
    let mut h = Harness::builder()
        .with_size(size)
        .build_ui_state(|ui, app: &mut VapApp| app.frame_ui(ui), app);
    h.run();
    h
}

/// Steps frames until `done` holds (at most `max` frames); returns the frames taken.
pub fn run_until(h: &mut Harness<'_, VapApp>, max: usize, done: impl Fn(&VapApp) -> bool) -> usize {
    for k in 0..max {
        if done(h.state()) {
            return k;
        }
        h.step();
    }
    assert!(done(h.state()), "not done after {max} frames");
    max
}

/// Press at `from`, move in steps to `to`, release.
pub fn drag(h: &mut Harness<'_, VapApp>, from: Pos2, to: Pos2) {
    h.hover_at(from);
    h.run();
    h.drag_at(from);
    h.run();
    for k in 1..=5 {
        let p = from + (to - from) * (k as f32 / 5.0);
        h.hover_at(p);
        h.run();
    }
    h.drop_at(to);
    h.run();
}

/// The current points, one row per point.
pub fn current_points(app: &VapApp) -> Vec<Vec<f64>> {
    app.derived().as_ref().unwrap().points_rows()
}
