//! Curvature κ along the trajectory (docs/method.md §8): of the raw samples, from second-order finite
//! differences on their timestamps, and of the encoding, from the basis's analytic derivatives
//! on the display grid — plotted as log₁₀ κ against normalised time, and, on request, as the
//! colour of the canvas curve.

use egui::Color32;
use egui_plot::{Legend, Line, Plot, PlotPoints};
use vap_core::geometry::{curvature, finite_differences};
use vap_core::{Encoding, ErrorMeasures, Real};

use super::common::{AnalysisWindow, Shared, decimated};
use crate::view::{Intents, Model};
use vap_editor::fingerprint::{demo_fingerprint, matrix_fingerprint};

/// κ of the current demo and encoding.
#[derive(Debug)]
pub struct CurvatureState {
    raw_key: Option<u64>,
    /// κ of the raw samples at their times (empty for d = 1), or why not.
    pub raw: Result<Vec<Real>, String>,
    enc_key: Option<(u64, u64)>,
    /// κ of the encoding on the display grid (the canvas curve's samples).
    pub encoded: Result<Vec<Real>, String>,
    /// The 5th and 95th percentiles of log₁₀ κ (encoded), the colour scale of the canvas.
    pub log_range: Option<(Real, Real)>,
}

impl Default for CurvatureState {
    fn default() -> Self {
        Self {
            raw_key: None,
            raw: Ok(Vec::new()),
            enc_key: None,
            encoded: Ok(Vec::new()),
            log_range: None,
        }
    }
}

/// Brings κ up to date with the demo and the current points.
pub fn update_state(st: &mut CurvatureState, model: &Model<'_>) {
    let Some(d) = model.editor.derived().as_ref() else {
        return;
    };
    let raw_key = demo_fingerprint(&model.editor.doc().demo);
    if st.raw_key != Some(raw_key) {
        st.raw = finite_differences(d.demo.times_secs(), d.demo.positions())
            .and_then(|(d1, d2)| curvature(&d1, &d2))
            .map_err(|e| e.to_string());
        st.raw_key = Some(raw_key);
    }
    let enc_key = (
        raw_key ^ d.basis.order() as u64,
        matrix_fingerprint(&d.points)
            ^ d.basis.kind().delta().map_or(0, f64::to_bits)
            ^ match d.timing {
                vap_core::timing::Timing::Uniform => 0,
                vap_core::timing::Timing::Warped { skew, ends } => {
                    skew.to_bits().rotate_left(7) ^ ends.to_bits().rotate_left(13)
                }
            }
            ^ d.periodic
                .as_ref()
                .map_or(0, |p| p.period_secs().to_bits().rotate_left(21) ^ 1),
    );
    if st.enc_key != Some(enc_key) {
        st.encoded = match &d.periodic {
            // A closed polygon: κ over one cycle, from the periodic basis's own derivatives.
            Some(p) => periodic_curvature(p, &d.points, &d.grid),
            None => open_curvature(d, model),
        };
        st.log_range = st.encoded.as_ref().ok().and_then(|k| log_percentiles(k));
        st.enc_key = Some(enc_key);
    }
}

/// κ of the current points of a periodic encoding at the phases `grid` (one cycle).
fn periodic_curvature(
    p: &vap_core::periodic::PeriodicEncoding,
    points: &nalgebra::DMatrix<Real>,
    grid: &[Real],
) -> Result<Vec<Real>, String> {
    let enc = vap_core::periodic::PeriodicEncoding::from_points(
        *p.basis(),
        points.clone(),
        p.start_secs(),
        p.period_secs(),
    )
    .map_err(|e| e.to_string())?;
    let times: Vec<Real> = grid
        .iter()
        .map(|&phi| p.start_secs() + phi * p.period_secs())
        .collect();
    let d = enc
        .decode_with_derivatives(&times)
        .map_err(|e| e.to_string())?;
    curvature(&d.velocity, &d.acceleration).map_err(|e| e.to_string())
}

/// κ of the current points of an open encoding on the display grid.
fn open_curvature(
    d: &vap_editor::derived::Derived,
    model: &Model<'_>,
) -> Result<Vec<Real>, String> {
    Encoding::from_points(
        d.basis.clone(),
        model.editor.doc().endpoints,
        d.points.clone(),
        ErrorMeasures::default(),
    )
    .map(|e| e.with_timing(d.timing))
    .and_then(|e| e.curvature(&d.grid))
    .map_err(|e| e.to_string())
}

/// The 5th and 95th percentiles of log₁₀ κ over the finite, positive values.
fn log_percentiles(kappa: &[Real]) -> Option<(Real, Real)> {
    let mut logs: Vec<Real> = kappa
        .iter()
        .filter(|k| k.is_finite() && **k > 0.0)
        .map(|k| k.log10())
        .collect();
    if logs.is_empty() {
        return None;
    }
    logs.sort_by(Real::total_cmp);
    let at = |q: f64| logs[((logs.len() - 1) as f64 * q).round() as usize];
    let (lo, hi) = (at(0.05), at(0.95));
    Some((lo, if hi > lo { hi } else { lo + 1.0 }))
}

/// The Curvature window.
impl AnalysisWindow for CurvatureState {
    fn title(&self) -> &'static str {
        "Curvature"
    }

    fn hover(&self) -> &'static str {
        "κ along the trajectory, raw vs encoded"
    }

    fn size(&self) -> [f32; 2] {
        [460.0, 300.0]
    }

    // The canvas colours its curve by κ whether or not the window is open.
    fn needs_update(&self, open: bool, shared: &Shared<'_>) -> bool {
        open || *shared.colour_by_kappa
    }

    fn update(&mut self, model: &Model<'_>, _shared: &mut Shared<'_>, _out: &mut Intents) -> bool {
        update_state(self, model);
        false
    }

    fn ui(
        &mut self,
        ui: &mut egui::Ui,
        model: &Model<'_>,
        shared: &mut Shared<'_>,
        _out: &mut Intents,
    ) {
        contents_ui(self, model, shared, ui);
    }
}

fn contents_ui(
    st: &mut CurvatureState,
    model: &Model<'_>,
    shared: &mut Shared<'_>,
    ui: &mut egui::Ui,
) {
    ui.checkbox(shared.colour_by_kappa, "Colour curve by κ")
        .on_hover_text("Colour the encoded curve on the canvas by log κ (blue low, red high)");
    let (Some(d), st) = (model.editor.derived().as_ref(), &*st) else {
        return;
    };
    if let Err(e) = &st.encoded {
        ui.label(format!("κ is not defined here: {e}"));
        return;
    }
    let max = |k: &[Real]| {
        k.iter()
            .copied()
            .filter(|v| v.is_finite())
            .fold(0.0, Real::max)
    };
    if let (Ok(raw), Ok(enc)) = (&st.raw, &st.encoded) {
        ui.label(format!(
            "max κ: raw {} · encoded {} (1/unit)",
            crate::format::short_num(max(raw)),
            crate::format::short_num(max(enc))
        ));
    }
    let t_norm = &d.t_norm;
    let kappa_plot = crate::plots::readable(Plot::new("kappa_plot"))
        .height(220.0)
        .legend(Legend::default())
        .x_axis_label("t (normalised)")
        .y_axis_label("log10 κ")
        .show(ui, |plot| {
            if let Ok(raw) = &st.raw {
                let pts: PlotPoints = decimated(raw.len(), 2000)
                    .filter(|&j| raw[j].is_finite() && raw[j] > 0.0)
                    .map(|j| [t_norm[j], raw[j].log10()])
                    .collect();
                plot.line(Line::new("raw (finite differences)", pts).color(Color32::GRAY));
            }
            if let Ok(enc) = &st.encoded {
                let pts: PlotPoints = (0..enc.len())
                    .filter(|&j| enc[j].is_finite() && enc[j] > 0.0)
                    .map(|j| [d.grid[j], enc[j].log10()])
                    .collect();
                plot.line(
                    Line::new("encoded (analytic)", pts)
                        .color(Color32::from_rgb(30, 110, 220))
                        .width(2.0),
                );
            }
        });
    crate::plots::record(ui, "kappa_plot", &kappa_plot);
}
