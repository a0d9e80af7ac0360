//! The layout at the sizes a class uses (a laptop, a small laptop, a tablet upright): windows
//! open inside the free area below the toolbar and fit the viewport; the legend stays off the
//! data; a resize refits until the user pans; narrow screens start with the controls folded.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::float_cmp)] // tests: a kept view is the same bits

mod common;

use egui::{Id, Pos2, Rect, Vec2, pos2};
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use vap_app::VapApp;
use vap_app::gallery::GALLERY;

const SIZES: [Vec2; 3] = [
    Vec2::new(1280.0, 800.0),
    Vec2::new(1024.0, 640.0),
    Vec2::new(768.0, 1024.0),
];

/// The titles of every window the editor opens.
const WINDOWS: [&str; 8] = [
    "Compare bases",
    "Curvature",
    "Demonstration set",
    "Skill embedding",
    "All dims",
    "3-D view",
    "Gallery",
    "Link",
];

fn open_all(app: &mut VapApp) {
    let open = &mut app.analysis.open;
    open.compare = true;
    open.curvature = true;
    open.set = true;
    open.skills = true;
    open.dims = true;
    open.orbit = true;
    app.gallery_open = true;
    app.link_open = true;
}

fn window_rect(h: &Harness<'_, VapApp>, title: &str) -> Option<Rect> {
    // egui ids a window by its title text, as an `Option<&str>`.
    h.ctx.memory(|m| m.area_rect(Id::unique(Some(title))))
}

#[test]
fn every_window_opens_inside_the_free_area_and_fits_the_viewport() {
    for size in SIZES {
        // One window at a time: each opens where a user would first see it.
        for title in WINDOWS {
            let mut h = common::harness_sized(VapApp::with_document(None), size);
            {
                let app = h.state_mut();
                open_all(app);
                let open = &mut app.analysis.open;
                open.compare &= title == "Compare bases";
                open.curvature &= title == "Curvature";
                open.set &= title == "Demonstration set";
                open.skills &= title == "Skill embedding";
                open.dims &= title == "All dims";
                open.orbit &= title == "3-D view";
                app.gallery_open &= title == "Gallery";
                app.link_open &= title == "Link";
            }
            // Analysis windows compute in slices; a few frames place them.
            for _ in 0..6 {
                h.step();
            }
            let free = h.state().free_rect;

            let r = window_rect(&h, title).unwrap_or_else(|| panic!("{title} is not shown"));
            let viewport = Rect::from_min_size(Pos2::ZERO, size);
            assert!(
                viewport.contains_rect(r),
                "{title} at {size:?}: {r:?} leaves the viewport"
            );
            assert!(
                r.top() >= free.top() - 0.5 && r.left() >= free.left() - 0.5,
                "{title} at {size:?}: {r:?} covers the toolbar or the controls ({free:?})"
            );
            assert!(
                r.bottom() <= free.bottom() + 0.5,
                "{title} at {size:?}: {r:?} is cut off at the bottom ({free:?})"
            );
        }
    }
}

#[test]
fn the_legend_stays_off_the_data() {
    for size in SIZES {
        for example in GALLERY {
            let mut h = common::harness_sized(VapApp::with_document(None), size);
            h.state_mut().open_example(example.name).unwrap();
            h.run();
            h.run();
            let app = h.state();
            let legend = app.canvas.legend_rect;
            assert!(app.canvas.rect.contains_rect(legend));
            for s in &app.handles_on_screen {
                assert!(
                    !legend.contains(pos2(s.x, s.y)),
                    "{} at {size:?}: the legend {legend:?} covers point {}",
                    example.name,
                    s.index
                );
            }
            let d = app.derived().as_ref().unwrap();
            let [dx, dy] = app.doc().view_dims;
            let covered = (0..d.curve.ncols())
                .map(|j| {
                    app.canvas
                        .screen_from_world([d.curve[(dx, j)], d.curve[(dy, j)]])
                })
                .filter(|p| legend.contains(*p))
                .count();
            assert_eq!(
                covered, 0,
                "{} at {size:?}: the legend {legend:?} covers {covered} points of the curve",
                example.name
            );
        }
    }
}

#[test]
fn a_resize_refits_until_the_user_pans() {
    let mut h = common::harness_sized(VapApp::with_document(None), SIZES[0]);
    h.set_size(SIZES[2]);
    h.run();
    h.run();
    let all_in = |h: &Harness<'_, VapApp>| h.state().handles_on_screen.iter().all(|s| s.visible);
    assert!(all_in(&h), "after the resize every handle is in view");
    // A pan: from then on a resize keeps the user's view.
    h.state_mut().canvas.user_moved = true;
    let centre = h.state().canvas.center;
    h.set_size(SIZES[1]);
    h.run();
    assert_eq!(h.state().canvas.center, centre, "the user's view is kept");
}

#[test]
fn a_narrow_screen_starts_with_the_controls_folded() {
    let h = common::harness_sized(VapApp::with_document(None), SIZES[2]);
    let app = h.state();
    assert_eq!(app.controls_open, Some(false));
    assert!(
        app.canvas.rect.width() > 0.9 * SIZES[2].x,
        "the canvas takes the width: {:?}",
        app.canvas.rect
    );
    let wide = common::harness_sized(VapApp::with_document(None), SIZES[0]);
    assert_eq!(wide.state().controls_open, Some(true));
}

#[test]
fn point_labels_do_not_collide() {
    for example in GALLERY {
        let mut h = common::harness_sized(VapApp::with_document(None), SIZES[0]);
        h.state_mut().open_example(example.name).unwrap();
        h.state_mut().set_labels(true);
        h.run();
        h.run();
        let app = h.state();
        let labels = &app.canvas.label_rects;
        assert_eq!(labels.len(), app.doc().order + 1, "{}", example.name);
        let legend = app.canvas.legend_rect;
        let handles: Vec<Rect> = app
            .handles_on_screen
            .iter()
            .filter(|s| s.visible)
            .map(|s| Rect::from_center_size(pos2(s.x, s.y), Vec2::splat(14.0)))
            .collect();
        for (k, a) in labels.iter().enumerate() {
            assert!(
                app.canvas.rect.contains_rect(*a),
                "{}: label {k} off the canvas",
                example.name
            );
            assert!(
                !a.intersects(legend),
                "{}: label {k} covers the legend",
                example.name
            );
            for (j, b) in labels.iter().enumerate().skip(k + 1) {
                assert!(
                    !a.intersects(*b),
                    "{}: labels {k} and {j} overlap: {a:?} {b:?}",
                    example.name
                );
            }
            let covered = handles.iter().filter(|hr| hr.intersects(*a)).count();
            assert_eq!(covered, 0, "{}: label {k} covers a handle", example.name);
        }
    }
}

#[test]
fn the_gallery_shows_every_example_without_scrolling() {
    let mut h = common::harness_sized(VapApp::with_document(None), SIZES[0]);
    h.state_mut().gallery_open = true;
    for _ in 0..4 {
        h.step();
    }
    let window = window_rect(&h, "Gallery").expect("the gallery is shown");
    for example in GALLERY {
        let title = h.get_by_label(example.title).rect();
        assert!(
            window.contains_rect(title) && title.bottom() < window.bottom() - 20.0,
            "{} at {title:?} is not in view in the gallery {window:?}",
            example.title
        );
    }
}
