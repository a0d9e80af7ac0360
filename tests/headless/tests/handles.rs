//! VAPs that are handles: with the near fit (the editor's default) every handle of every
//! bundled example and of a LASA demonstration is inside the canvas after Fit view; with the
//! free fit, the handles the view cannot hold become grouped edge markers whose labels stay
//! inside the canvas and off the legend, and "Show all VAPs" brings every one into view.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use egui::{Pos2, Rect, Vec2, pos2, vec2};
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use vap_app::VapApp;
use vap_app::document::{Command, DemoData};
use vap_app::figure::Prim;
use vap_app::gallery::GALLERY;
use vap_core::near::Fit;

const SIZES: [Vec2; 2] = [Vec2::new(1280.0, 820.0), Vec2::new(1024.0, 640.0)];

fn fit_view(h: &mut Harness<'_, VapApp>) {
    h.state_mut().canvas.fit_requested = true;
    h.run();
    h.run();
}

fn off_view(app: &VapApp) -> Vec<usize> {
    app.handles_on_screen
        .iter()
        .filter(|s| !s.visible)
        .map(|s| s.index)
        .collect()
}

fn assert_all_in_view(h: &Harness<'_, VapApp>, what: &str) {
    let app = h.state();
    assert_eq!(app.doc().fit, Fit::Near, "{what}: the editor's default fit");
    assert_eq!(app.handles_on_screen.len(), app.doc().order + 1, "{what}");
    let rect = app.canvas.rect;
    for s in &app.handles_on_screen {
        assert!(
            s.visible && rect.contains(pos2(s.x, s.y)),
            "{what}: handle {} of {} at ({}, {}) is not inside the canvas {rect:?}",
            s.index,
            app.doc().order + 1,
            s.x,
            s.y
        );
    }
    let d = app.derived().as_ref().unwrap();
    assert!(
        d.fitted_reach <= app.doc().reach + 1e-12,
        "{what}: reach {} over the limit {}",
        d.fitted_reach,
        app.doc().reach
    );
}

#[test]
fn every_example_keeps_its_handles_in_view_at_the_default_fit() {
    for size in SIZES {
        for example in GALLERY {
            let mut h = common::harness_sized(VapApp::with_document(None), size);
            h.state_mut().open_example(example.name).unwrap();
            h.run();
            fit_view(&mut h);
            assert_all_in_view(&h, &format!("{} at n = 12, {size:?}", example.name));
            let n = h.state().doc().max_order().min(30);
            h.state_mut().apply(Command::SetOrder(n)).unwrap();
            h.run();
            fit_view(&mut h);
            assert_all_in_view(&h, &format!("{} at n = {n}, {size:?}", example.name));
        }
    }
}

/// LASA Sharpc, demonstration 1: the shape whose free fit at n = 30 throws about 20 VAPs off
/// the view.
fn sharpc() -> DemoData {
    let bytes = vap_io::lasa::cache::lasa_files()
        .unwrap()
        .into_iter()
        .find(|(name, _)| name == "Sharpc")
        .expect("Sharpc in the LASA data set")
        .1;
    let demos = vap_io::lasa::read_lasa("Sharpc.mat", &bytes).unwrap();
    DemoData::from_demo(&demos[0])
}

/// The edge markers' labels: the texts the canvas draws that name off-view points.
fn marker_labels(app: &VapApp) -> Vec<(Pos2, String)> {
    app.canvas_scene
        .prims
        .iter()
        .filter_map(|p| match p {
            Prim::Text { pos, text, .. }
                if text.starts_with('p') && text[1..].starts_with(|c: char| c.is_ascii_digit()) =>
            {
                Some((*pos, text.clone()))
            }
            _ => None,
        })
        .collect()
}

#[test]
fn a_lasa_demo_keeps_its_handles_in_view_and_free_markers_stay_readable() {
    let mut h = common::harness_sized(VapApp::with_document(None), SIZES[0]);
    h.state_mut()
        .apply(Command::LoadDemo(Box::new(sharpc())))
        .unwrap();
    h.state_mut().apply(Command::SetOrder(30)).unwrap();
    h.run();
    fit_view(&mut h);
    assert_all_in_view(&h, "Sharpc demo 1 at n = 30");

    // The free fit: its far VAPs are markers on the edge, grouped, labels readable.
    h.state_mut().apply(Command::SetFit(Fit::Free)).unwrap();
    h.run();
    fit_view(&mut h);
    let app = h.state();
    let off = off_view(app);
    assert!(
        off.len() >= 5,
        "the free fit puts VAPs off the view: {off:?}"
    );
    let mut spots: Vec<(i32, i32)> = app
        .handles_on_screen
        .iter()
        .filter(|s| !s.visible)
        .map(|s| (s.x.round() as i32, s.y.round() as i32))
        .collect();
    spots.sort_unstable();
    spots.dedup();
    let labels = marker_labels(app);
    assert_eq!(
        labels.len(),
        spots.len(),
        "one label per marker: {labels:?}"
    );
    assert!(
        spots.len() < off.len(),
        "{} off-view points share {} markers",
        off.len(),
        spots.len()
    );
    let rect = app.canvas.rect;
    let legend = app.canvas.legend_rect;
    assert!(
        rect.contains_rect(legend),
        "the legend {legend:?} is on the canvas {rect:?}"
    );
    for (pos, text) in &labels {
        // Labels are centred at `pos`, 11-point text: a generous box for the check.
        let half = vec2(3.5 * text.chars().count() as f32, 6.0);
        let r = Rect::from_center_size(*pos, 2.0 * half);
        assert!(
            rect.contains_rect(r),
            "label {text:?} at {pos:?} leaves the canvas {rect:?}"
        );
        assert!(
            !r.intersects(legend),
            "label {text:?} at {pos:?} covers the legend"
        );
    }
    for s in app.handles_on_screen.iter().filter(|s| !s.visible) {
        assert!(
            !legend.contains(pos2(s.x, s.y)),
            "marker of point {} under the legend",
            s.index
        );
    }

    // "Show all VAPs" zooms out to every point.
    h.get_by_label("Show all VAPs").click();
    h.run();
    h.run();
    assert!(
        off_view(h.state()).is_empty(),
        "after Show all VAPs: {:?}",
        off_view(h.state())
    );
}

#[test]
fn every_example_opens_with_its_own_settings() {
    let mut h = common::harness_sized(VapApp::with_document(None), SIZES[0]);
    for example in GALLERY {
        // Whatever the previous document was set to …
        h.state_mut().apply(Command::SetOrder(20)).unwrap();
        h.state_mut().apply(Command::SetDelta(3.5)).unwrap();
        h.state_mut().apply(Command::SetFit(Fit::Free)).unwrap();
        h.state_mut().open_example(example.name).unwrap();
        h.run();
        // … the example opens at its own n, with the automatic δ and the near fit.
        let doc = h.state().doc();
        assert_eq!(doc.order, example.order, "{}", example.name);
        assert!(doc.delta_auto, "{}: δ follows the search", example.name);
        assert_eq!(doc.fit, Fit::Near, "{}", example.name);
        let d = h.state().derived().as_ref().unwrap();
        assert!(
            d.fitted_reach <= doc.reach,
            "{}: the VAPs are near the stroke",
            example.name
        );
    }
}
