//! What every plot shares: tick labels in data units that stay readable at any magnitude and
//! range, and a per-frame list of the plots on screen with their data rectangles, so that tests
//! and probes can check each plot's axes. A helper: it imports only `format` (for
//! `tick_label`) of vap-app's modules.
//!
//! egui_plot's default grid steps by powers of ten: over 0…9·10⁴ its only labelled step that
//! fits is 10⁵, so the axis shows "0" alone, and its default formatter rounds 2·10⁻⁵ to "0".
//! [`readable`] steps by 1, 2 and 5 × 10ᵏ instead and picks the label step from the plot's
//! size, so every axis at least [`X_LABEL_PX`] wide (or [`Y_LABEL_PX`] tall) has two labels.

use std::collections::BTreeMap;

use egui::{Context, Id, LayerId, Rect, Ui};
use egui_plot::{GridInput, GridMark, Plot, PlotResponse};

use crate::format::tick_label;

/// The least distance, in points, between two labelled x ticks: egui_plot fades x labels in
/// between 60 and 80 points apart, so 80 shows them at full strength.
pub const X_LABEL_PX: f64 = 80.0;
/// The same for y, whose labels egui_plot fades in between 20 and 30 points apart.
pub const Y_LABEL_PX: f64 = 30.0;
/// egui_plot's smallest grid spacing in points: its [`GridInput::base_step_size`] is the
/// value span of this many points.
const GRID_MIN_PX: f64 = 8.0;
/// No axis draws more marks than this, whatever the bounds a spacer is handed.
const MAX_MARKS: f64 = 2000.0;

/// `plot` with 1-2-5 grid steps and tick labels written by [`tick_label`] on both axes.
pub fn readable(plot: Plot<'_>) -> Plot<'_> {
    plot.x_grid_spacer(nice_spacer(X_LABEL_PX))
        .y_grid_spacer(nice_spacer(Y_LABEL_PX))
        .x_axis_formatter(|mark, _| tick_label(mark.value, mark.step_size))
        .y_axis_formatter(|mark, _| tick_label(mark.value, mark.step_size))
}

/// The three grid steps for an axis whose value span per point is `per_point`: the label step,
/// the smallest 1, 2 or 5 × 10ᵏ at least `label_px` points long, and two finer steps that
/// divide it (so every coarser mark is also a finer one).
pub fn nice_steps(per_point: f64, label_px: f64) -> Option<[f64; 3]> {
    let want = per_point * label_px;
    if !(want.is_finite() && want > 0.0) {
        return None;
    }
    let mag = 10f64.powf(want.log10().floor());
    let (label, mantissa) = [(1.0, 1), (2.0, 2), (5.0, 5), (10.0, 1)]
        .into_iter()
        .map(|(m, k)| (m * mag, k))
        .find(|&(step, _)| step >= want * (1.0 - 1e-12))?;
    let (mid, fine) = match mantissa {
        1 => (label / 2.0, label / 10.0),
        2 => (label / 2.0, label / 4.0),
        _ => (label / 5.0, label / 10.0),
    };
    Some([fine, mid, label])
}

fn nice_spacer(label_px: f64) -> impl Fn(GridInput) -> Vec<GridMark> {
    move |input: GridInput| {
        let (lo, hi) = input.bounds;
        let Some(steps) = nice_steps(input.base_step_size / GRID_MIN_PX, label_px) else {
            return Vec::new();
        };
        let fine = steps[0];
        if !(lo.is_finite() && hi.is_finite()) || (hi - lo) / fine > MAX_MARKS {
            return Vec::new();
        }
        // Marks keyed by their index on the finest grid; a coarser step overwrites, so each
        // value keeps the largest step it belongs to.
        let mut marks = BTreeMap::new();
        for step in steps {
            let ratio = (step / fine).round() as i64;
            let (first, last) = ((lo / step).ceil() as i64, (hi / step).floor() as i64);
            for k in first..=last {
                marks.insert(
                    k * ratio,
                    GridMark {
                        value: k as f64 * step,
                        step_size: step,
                    },
                );
            }
        }
        marks.into_values().collect()
    }
}

/// A plot drawn this frame: its name, its data rectangle and the layer it is painted on. Its x
/// tick labels lie along the rectangle's bottom edge and its y tick labels along its left
/// edge, inside or just outside.
#[derive(Clone, Debug, PartialEq)]
pub struct PlotOnScreen {
    pub name: String,
    pub frame: Rect,
    pub layer: LayerId,
}

fn key() -> Id {
    Id::unique("vap_plots_on_screen")
}

/// Starts the frame's list; the editor calls it before any view draws.
pub fn begin_frame(ctx: &Context) {
    ctx.data_mut(|d| d.insert_temp(key(), Vec::<PlotOnScreen>::new()));
}

/// Adds an egui_plot plot, shown in `ui`, to the frame's list.
pub fn record<R>(ui: &Ui, name: &str, response: &PlotResponse<R>) {
    record_rect(ui, name, response.response.rect);
}

/// Adds a plot painted by hand in `ui` (the canvas, the small multiples) to the frame's list.
pub fn record_rect(ui: &Ui, name: &str, frame: Rect) {
    let layer = ui.layer_id();
    ui.ctx().data_mut(|d| {
        d.get_temp_mut_or_default::<Vec<PlotOnScreen>>(key())
            .push(PlotOnScreen {
                name: name.to_owned(),
                frame,
                layer,
            });
    });
}

/// The plots drawn in the last frame, in drawing order.
pub fn on_screen(ctx: &Context) -> Vec<PlotOnScreen> {
    ctx.data(|d| d.get_temp::<Vec<PlotOnScreen>>(key()))
        .unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_label_step_is_the_least_nice_step_that_fits_and_the_finer_steps_divide_it() {
        // 0…9·10⁴ over 400 points: 225 per point, labels at least 80 points apart.
        let [fine, mid, label] = nice_steps(225.0, 80.0).unwrap();
        assert!((label - 20_000.0).abs() < 1e-9, "{label}");
        assert!((label / mid).fract() == 0.0 && (mid / fine).fract() == 0.0);
        assert!(label / 225.0 >= 80.0 && label / 2.5 / 225.0 < 80.0);
        for per_point in [1e-9, 3.7e-3, 0.5, 1.0, 7.0, 12_345.0, 1e12] {
            let [fine, mid, label] = nice_steps(per_point, 30.0).unwrap();
            let px = label / per_point;
            assert!((30.0..75.0 + 1e-6).contains(&px), "{per_point}: {px}");
            assert!(fine < mid && mid < label);
        }
        assert_eq!(nice_steps(0.0, 80.0), None);
        assert_eq!(nice_steps(f64::NAN, 80.0), None);
    }

    #[test]
    fn marks_cover_the_bounds_once_each_with_the_largest_step() {
        let spacer = nice_spacer(X_LABEL_PX);
        // 0…1 over 400 points.
        let marks = spacer(GridInput {
            bounds: (0.0, 1.0),
            base_step_size: GRID_MIN_PX / 400.0,
        });
        let labelled: Vec<f64> = marks
            .iter()
            .filter(|m| (m.step_size - 0.2).abs() < 1e-12)
            .map(|m| m.value)
            .collect();
        assert_eq!(labelled.len(), 6, "{marks:?}");
        for w in marks.windows(2) {
            assert!(w[1].value > w[0].value + 1e-9, "one mark per value");
        }
        // Degenerate input draws nothing rather than looping or panicking.
        for (bounds, base) in [
            ((0.0, 1.0), 0.0),
            ((f64::NEG_INFINITY, 1.0), 0.1),
            ((0.0, 1e300), 1e-300),
        ] {
            assert!(
                spacer(GridInput {
                    bounds,
                    base_step_size: base
                })
                .is_empty()
            );
        }
    }
}
