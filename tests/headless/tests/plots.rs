//! Every plot the editor draws shows readable ticks in data units: at least two distinct
//! numeric tick labels along its x axis and two along its y axis, each visible (the topmost
//! layer where it is painted is the plot's own). Checked for the canvas, the basis and error
//! plots, every analysis window's plots and each small multiple.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests

mod common;

use std::collections::BTreeSet;

use egui::{Pos2, Rect, Shape, Vec2};
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use vap_app::VapApp;
use vap_app::plots::PlotOnScreen;

const SIZE: Vec2 = Vec2::new(1280.0, 800.0);

/// A text painted this frame, visible inside its clip rectangle: what it says and where its
/// centre is.
struct Painted {
    text: String,
    centre: Pos2,
}

fn painted_texts(h: &Harness<'_, VapApp>) -> Vec<Painted> {
    fn walk(shape: &Shape, clip: Rect, out: &mut Vec<Painted>) {
        match shape {
            Shape::Vec(shapes) => {
                for s in shapes {
                    walk(s, clip, out);
                }
            }
            Shape::Text(t) => {
                let centre = t.visual_bounding_rect().center();
                if clip.contains(centre) {
                    out.push(Painted {
                        text: t.galley.text().to_owned(),
                        centre,
                    });
                }
            }
            _ => {}
        }
    }
    let mut out = Vec::new();
    for clipped in &h.output().shapes {
        walk(&clipped.shape, clipped.clip_rect, &mut out);
    }
    out
}

/// A tick label: short, with a digit, nothing but a number (and a unit of seconds).
fn is_tick(text: &str) -> bool {
    let body = text.trim().trim_end_matches(" s");
    !body.is_empty()
        && body.chars().count() <= 12
        && body.chars().any(|c| c.is_ascii_digit())
        && body
            .chars()
            .all(|c| c.is_ascii_digit() || "-−+.e·×⁰¹²³⁴⁵⁶⁷⁸⁹⁻ ".contains(c))
}

/// The distinct tick labels along the plot's bottom edge and along its left edge that are
/// visible: no other layer covers them.
fn ticks(h: &Harness<'_, VapApp>, plot: &PlotOnScreen) -> (BTreeSet<String>, BTreeSet<String>) {
    let f = plot.frame;
    let (mut xs, mut ys) = (BTreeSet::new(), BTreeSet::new());
    for p in painted_texts(h) {
        if !is_tick(&p.text) || h.ctx.layer_id_at(p.centre) != Some(plot.layer) {
            continue;
        }
        let c = p.centre;
        let along_x = (f.left() - 8.0..=f.right() + 8.0).contains(&c.x);
        let along_y = (f.top() - 8.0..=f.bottom() + 8.0).contains(&c.y);
        if along_x && (f.bottom() - 16.0..=f.bottom() + 24.0).contains(&c.y) {
            xs.insert(p.text.clone());
        }
        if along_y && (f.left() - 72.0..=f.left() + 48.0).contains(&c.x) {
            ys.insert(p.text);
        }
    }
    (xs, ys)
}

fn assert_readable(h: &Harness<'_, VapApp>, wanted: &[&str]) {
    let plots = vap_app::plots::on_screen(&h.ctx);
    for name in wanted {
        let matching: Vec<_> = plots.iter().filter(|p| p.name.starts_with(name)).collect();
        assert!(
            !matching.is_empty(),
            "{name} is not drawn (drawn: {:?})",
            plots.iter().map(|p| &p.name).collect::<Vec<_>>()
        );
        for plot in matching {
            let (xs, ys) = ticks(h, plot);
            assert!(
                xs.len() >= 2 && ys.len() >= 2,
                "{}: x ticks {xs:?}, y ticks {ys:?} (frame {:?})",
                plot.name,
                plot.frame
            );
        }
    }
}

/// A harness with the editor's defaults after a few frames.
fn fresh() -> Harness<'static, VapApp> {
    common::harness_sized(VapApp::with_document(None), SIZE)
}

fn settle(h: &mut Harness<'_, VapApp>) {
    for _ in 0..6 {
        h.step();
    }
}

#[test]
fn the_canvas_and_the_basis_and_error_plots_have_ticks() {
    let mut h = fresh();
    settle(&mut h);
    assert_readable(&h, &["canvas", "basis_plot", "error_plot"]);
}

#[test]
fn the_compare_window_plots_have_ticks() {
    let mut h = fresh();
    h.state_mut().analysis.open.compare = true;
    common::run_until(&mut h, 400, |a| a.analysis.compare.is_complete());
    settle(&mut h);
    assert_readable(&h, &["compare_overlay", "delta_curve"]);
    // The manipulability plot sits below the fold: scroll the window down to it.
    let r = h
        .ctx
        .memory(|m| m.area_rect(egui::Id::unique(Some("Compare bases"))))
        .expect("the compare window is shown");
    h.hover_at(r.center());
    h.event(egui::Event::MouseWheel {
        unit: egui::MouseWheelUnit::Point,
        delta: Vec2::new(0.0, -2000.0),
        modifiers: Default::default(),
        phase: egui::TouchPhase::Move,
        source: egui::MouseWheelSource::Wheel,
    });
    settle(&mut h);
    assert_readable(&h, &["manip_plot"]);
}

#[test]
fn the_curvature_window_plot_has_ticks() {
    let mut h = fresh();
    h.state_mut().analysis.open.curvature = true;
    settle(&mut h);
    assert_readable(&h, &["kappa_plot"]);
}

#[test]
fn the_set_and_skill_plots_have_ticks() {
    let mut h = fresh();
    h.state_mut().analysis.open.set = true;
    h.run_ok();
    h.get_by_label("Example set").click();
    settle(&mut h);
    assert_readable(&h, &["set_overlay"]);

    let mut h = fresh();
    h.state_mut().analysis.open.skills = true;
    h.state_mut().analysis.open.set = true;
    h.run_ok();
    h.get_by_label("Example set").click();
    h.run_ok();
    h.state_mut().analysis.open.set = false;
    common::run_until(&mut h, 200, |a| a.analysis.skills.embedding.is_some());
    settle(&mut h);
    assert_readable(&h, &["skill_embedding"]);
}

#[test]
fn every_small_multiple_has_ticks() {
    let mut h = fresh();
    let (name, text) = vap_app::app::EXAMPLES[3];
    h.state_mut().open_bytes(name, text.as_bytes()).unwrap();
    h.state_mut().analysis.open.dims = true;
    settle(&mut h);
    let cells = vap_app::plots::on_screen(&h.ctx)
        .iter()
        .filter(|p| p.name.starts_with("All dims:"))
        .count();
    assert_eq!(cells, h.state().doc().demo.dims.len(), "one cell per dim");
    assert_readable(&h, &["All dims:"]);
}
