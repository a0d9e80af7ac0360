//! The canvas curve coloured by its curvature κ, and the colour scale beside it. The canvas
//! calls it with the Curvature window's results and its own view transform; it pushes
//! `figure::Prim`s into a `figure::Scene` and knows nothing of the canvas.

use egui::{Align2, Color32, Pos2, Rect, pos2, vec2};
use nalgebra::DMatrix;

use crate::figure::{Prim, Scene};
use crate::format::short_num;

/// Blue (low κ) → yellow → red (high κ), for u in [0, 1].
pub fn ramp(u: f32) -> Color32 {
    let u = u.clamp(0.0, 1.0);
    let lerp = |a: f32, b: f32, t: f32| (a + (b - a) * t) as u8;
    if u < 0.5 {
        let t = u * 2.0;
        Color32::from_rgb(
            lerp(40.0, 240.0, t),
            lerp(90.0, 200.0, t),
            lerp(220.0, 40.0, t),
        )
    } else {
        let t = (u - 0.5) * 2.0;
        Color32::from_rgb(
            lerp(240.0, 215.0, t),
            lerp(200.0, 40.0, t),
            lerp(40.0, 40.0, t),
        )
    }
}

/// Where `log10 κ` falls on the scale `(lo, hi)`, in [0, 1] (0 for κ ≤ 0 or not finite).
fn position(k: f64, (lo, hi): (f64, f64)) -> f32 {
    if k.is_finite() && k > 0.0 && hi > lo {
        ((k.log10() - lo) / (hi - lo)) as f32
    } else {
        0.0
    }
}

/// The decoded `curve` (d × m, the display grid) drawn in segments coloured by `kappa` (m
/// values), dims `view_dims` shown at `to_screen` of their world coordinates; into the scene,
/// so the SVG figure carries it too.
pub fn paint_curve(
    scene: &mut Scene,
    to_screen: impl Fn([f64; 2]) -> Pos2,
    curve: &DMatrix<f64>,
    [dx, dy]: [usize; 2],
    kappa: &[f64],
    range: (f64, f64),
) {
    if kappa.len() != curve.ncols() || dx >= curve.nrows() || dy >= curve.nrows() {
        return;
    }
    let at = |j: usize| -> Pos2 { to_screen([curve[(dx, j)], curve[(dy, j)]]) };
    for j in 1..curve.ncols() {
        let k = 0.5 * (kappa[j - 1] + kappa[j]);
        scene.push(Prim::Line {
            points: vec![at(j - 1), at(j)],
            width: 3.5,
            color: ramp(position(k, range)),
            dash: None,
        });
    }
}

/// The colour scale: a vertical bar at the canvas's bottom left, κ at its ends and middle
/// (the ends are the 5th and 95th percentiles of log₁₀ κ; beyond them the colour saturates).
pub fn paint_scale(scene: &mut Scene, (lo, hi): (f64, f64), text: Color32, background: Color32) {
    let rect = scene.rect;
    let (w, h) = (12.0, 120.0_f32.min(rect.height() * 0.4));
    let bar = Rect::from_min_size(
        pos2(rect.left() + 14.0, rect.bottom() - h - 40.0),
        vec2(w, h),
    );
    scene.push(Prim::Rect {
        rect: Rect::from_min_max(bar.min - vec2(6.0, 22.0), bar.max + vec2(64.0, 6.0)),
        fill: background.gamma_multiply(0.8),
    });
    let steps = 24;
    for k in 0..steps {
        let (a, b) = (k as f32 / steps as f32, (k + 1) as f32 / steps as f32);
        scene.push(Prim::Rect {
            rect: Rect::from_min_max(
                pos2(bar.left(), bar.bottom() - b * h),
                pos2(bar.right(), bar.bottom() - a * h + 0.5),
            ),
            fill: ramp(0.5 * (a + b)),
        });
    }
    scene.push(Prim::Text {
        pos: pos2(bar.left(), bar.top() - 4.0),
        anchor: Align2::LEFT_BOTTOM,
        text: "κ".into(),
        size: 12.0,
        color: text,
        monospace: false,
    });
    for u in [0.0, 0.5, 1.0] {
        let log = lo + (hi - lo) * f64::from(u);
        scene.push(Prim::Text {
            pos: pos2(bar.right() + 4.0, bar.bottom() - u * h),
            anchor: Align2::LEFT_CENTER,
            text: short_num(10f64.powf(log)),
            size: 11.0,
            color: text,
            monospace: false,
        });
    }
}

#[cfg(test)]
#[allow(clippy::float_cmp)] // exact: 0, ½ and 1 are representable
mod tests {
    use super::*;

    #[test]
    fn the_scale_runs_from_blue_to_red_and_saturates() {
        assert_eq!(ramp(0.0), Color32::from_rgb(40, 90, 220));
        assert_eq!(ramp(1.0), Color32::from_rgb(215, 40, 40));
        assert_eq!(ramp(-3.0), ramp(0.0));
        assert_eq!(position(10.0, (0.0, 2.0)), 0.5);
        assert_eq!(position(f64::NAN, (0.0, 2.0)), 0.0);
        assert_eq!(position(-1.0, (0.0, 2.0)), 0.0);
    }
}
