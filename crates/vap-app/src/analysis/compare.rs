//! Compare bases: N-Bernstein, Bernstein and DMP on the loaded demonstration at the same order
//! n (DMP with K = n + 1 weights per dim: as many parameters per dim as the n + 1 points), the
//! δ-error curve of N-Bernstein (log δ) with the current and automatic δ (and the near fit's δ
//! with its error, when the near fit is on), and manipulability
//! μ_A against n for the three bases (docs/method.md §5).
//!
//! For the periodic basis the three are its own fit, a Fourier series and the rhythmic DMP at
//! equal numbers per dim (k points against 2⌊(k − 1)/2⌋ + 1 Fourier coefficients and k − 1
//! weights with the anchor), as `vap reproduce` compares them (docs/method.md §17); the δ curve
//! is the periodic basis's; the manipulability plot is of the open bases and is left out.
//!
//! The three fits are computed at once when their inputs change (a few QRs and one RK4 rollout);
//! the δ curve and the manipulability table are filled a few points per frame.

use egui::{Color32, RichText};
use egui_plot::{Legend, Line, Plot, PlotPoints, Points, VLine};
use vap_core::basis::Basis;
use vap_core::delta::AutoDelta;
use vap_core::demo::uniform_grid;
use vap_core::dmp::{Dmp, DmpParams, RolloutOptions};
use vap_core::manipulability::{DEFAULT_SAMPLES, dmp_manipulability, manipulability};
use vap_core::near::Fit;
use vap_core::periodic::{PeriodicBasis, fit_points, phases_of, search_delta};
use vap_core::rhythm::{fourier_l2, rhythmic_dmp_l2};
use vap_core::{Encoder, Endpoints, ErrorMeasures, Real};

use super::common::{AnalysisWindow, FRAME_BUDGET_MS, Shared, decimated, run_budgeted};
use crate::document::{Command, Document};
use crate::format::short_num;
use crate::view::{Intent, Intents, Model};
use vap_editor::fingerprint::demo_fingerprint;

/// Points of the δ-error curve, uniform in log₁₀ δ over the search interval [1e-2, 1e5].
pub const DELTA_CURVE_POINTS: usize = 57;
/// Largest order of the manipulability plot.
pub const MANIP_MAX_ORDER: usize = 40;
/// Samples of the drawn reconstructions.
const CURVE_SAMPLES: usize = 500;

/// What a fit depends on.
#[derive(Debug, Clone, Copy, PartialEq)]
struct FitKey {
    demo: u64,
    order: usize,
    delta: u64,
    endpoints: Endpoints,
    /// The periodic family's cycle (bits; `None` for the whole recording), or `None` for the
    /// open bases.
    periodic: Option<Option<u64>>,
}

/// One basis's result.
#[derive(Debug, Clone)]
pub struct BasisFit {
    /// "N-Bernstein", "Bernstein" or "DMP"; for the periodic family "Periodic", "Fourier" or
    /// "Rhythmic DMP".
    pub name: &'static str,
    /// Error measures against the samples (docs/method.md §3), or why it could not be fitted.
    /// The periodic baselines report l2 and rmse only (max is NaN, shown as "—").
    pub error: Result<ErrorMeasures, String>,
    /// The reconstruction on a uniform grid, d × CURVE_SAMPLES (empty on error).
    pub curve: nalgebra::DMatrix<Real>,
}

/// The three fits at one (demo, n, δ, endpoints).
#[derive(Debug, Clone)]
pub struct Fits {
    key: FitKey,
    /// N-Bernstein (δ), Bernstein, DMP (K = n + 1).
    pub fits: [BasisFit; 3],
    /// δ of the N-Bernstein fit.
    pub delta: Real,
    /// K of the DMP (the rhythmic DMP's for the periodic family).
    pub weights: usize,
    /// For the periodic family: its cycle in seconds and the Fourier series' harmonics.
    pub periodic: Option<(Real, usize)>,
    /// Wall time of the three fits, ms.
    pub compute_ms: f64,
}

/// The δ-error curve, filled incrementally.
#[derive(Debug, Clone)]
pub struct DeltaCurve {
    key: (u64, usize, Endpoints, Option<Option<u64>>),
    /// (log₁₀ δ, l2) for the grid points done so far.
    pub points: Vec<(Real, Real)>,
    /// The automatic δ (eq. 7) for this demo and order, once known.
    pub auto: Option<Real>,
}

/// μ against n, filled incrementally: (n, μ N-Bernstein, μ Bernstein, μ DMP with K = n + 1).
/// Left empty for the periodic family (the plot is of the open bases).
#[derive(Debug, Clone)]
pub struct ManipCurve {
    delta: u64,
    /// Whether the document is periodic: nothing to fill.
    pub skipped: bool,
    /// One row per order done so far.
    pub rows: Vec<(usize, Real, Real, Real)>,
}

/// The cached comparison.
#[derive(Debug, Default)]
pub struct CompareState {
    /// The three fits.
    pub fits: Option<Fits>,
    /// The δ-error curve.
    pub delta_curve: Option<DeltaCurve>,
    /// Manipulability against n.
    pub manip: Option<ManipCurve>,
    /// Where the δ-error plot was drawn last frame (screen points), for tests and the browser.
    pub delta_plot_rect: Option<egui::Rect>,
}

impl CompareState {
    /// Whether the δ curve and the manipulability table are complete.
    pub fn is_complete(&self) -> bool {
        self.delta_curve
            .as_ref()
            .is_some_and(|c| c.points.len() == DELTA_CURVE_POINTS && c.auto.is_some())
            && self
                .manip
                .as_ref()
                .is_some_and(|m| m.skipped || m.rows.len() == MANIP_MAX_ORDER)
    }
}

/// The three fits of `doc` (what the Compare window shows), computed directly by vap-core.
pub fn compute_fits(doc: &Document) -> Result<Fits, String> {
    if doc.family.is_closed() {
        return compute_periodic_fits(doc);
    }
    let start = crate::derived::now_secs();
    let demo = doc.demo.to_demo()?;
    let t_norm = demo.t_norm();
    let f = demo.positions();
    let grid = uniform_grid(CURVE_SAMPLES);
    let n = doc.order;
    let mut encoder = Encoder::new();
    let mut vap_fit = |name, basis: Result<Basis, vap_core::CoreError>| -> BasisFit {
        let result = basis.and_then(|b| {
            let enc = encoder.encode(&b, doc.endpoints, &t_norm, f)?;
            Ok((enc.error(), enc.decode(&grid)?))
        });
        match result {
            Ok((error, curve)) => BasisFit {
                name,
                error: Ok(error),
                curve,
            },
            Err(e) => BasisFit {
                name,
                error: Err(e.to_string()),
                curve: nalgebra::DMatrix::zeros(0, 0),
            },
        }
    };
    let nb = vap_fit("N-Bernstein", Basis::nbernstein(n, doc.delta));
    let b = vap_fit("Bernstein", Basis::bernstein(n));
    let weights = n + 1;
    let dmp = match Dmp::fit(&demo, &DmpParams::new(weights)).and_then(|dmp| {
        let error = dmp.error_against(&t_norm, f)?;
        let curve = dmp.rollout(&grid, &RolloutOptions::default())?.positions;
        Ok((error, curve))
    }) {
        Ok((error, curve)) => BasisFit {
            name: "DMP",
            error: Ok(error),
            curve,
        },
        Err(e) => BasisFit {
            name: "DMP",
            error: Err(e.to_string()),
            curve: nalgebra::DMatrix::zeros(0, 0),
        },
    };
    Ok(Fits {
        key: key_of(doc),
        fits: [nb, b, dmp],
        delta: doc.delta,
        weights,
        periodic: None,
        compute_ms: (crate::derived::now_secs() - start) * 1000.0,
    })
}

/// The periodic family's three fits: its own at the document's δ (the curve over one cycle),
/// the Fourier series and the rhythmic DMP (errors only), k numbers per dim or fewer each.
fn compute_periodic_fits(doc: &Document) -> Result<Fits, String> {
    let start = crate::derived::now_secs();
    let demo = doc.demo.to_demo()?;
    let (phases, period) = phases_of(&demo, doc.period).map_err(|e| e.to_string())?;
    let f = demo.positions();
    let k = doc.order + 1;
    // l2 and rmse as the periodic encoding reports them (rmse over every coordinate).
    let scale = ((f.nrows() * f.ncols()) as Real).sqrt();
    let measures = |l2: Real, max: Real| ErrorMeasures {
        l2,
        rmse: l2 / scale,
        max,
    };
    let failed = |name, e: vap_core::CoreError| BasisFit {
        name,
        error: Err(e.to_string()),
        curve: nalgebra::DMatrix::zeros(0, 0),
    };
    let own = PeriodicBasis::new(k, doc.delta).and_then(|basis| {
        let (points, l2) = fit_points(&basis, &phases, f)?;
        let residual = f - &points * basis.columns(&phases).transpose();
        let max = residual
            .column_iter()
            .map(|c| c.norm())
            .fold(0.0, Real::max);
        let grid = uniform_grid(CURVE_SAMPLES);
        Ok((
            measures(l2, max),
            &points * basis.columns(&grid).transpose(),
        ))
    });
    let own = match own {
        Ok((error, curve)) => BasisFit {
            name: "Periodic",
            error: Ok(error),
            curve,
        },
        Err(e) => failed("Periodic", e),
    };
    let harmonics = (k - 1) / 2;
    let baseline = |name, l2: vap_core::Result<Real>| match l2 {
        Ok(l2) => BasisFit {
            name,
            error: Ok(measures(l2, Real::NAN)),
            curve: nalgebra::DMatrix::zeros(0, 0),
        },
        Err(e) => failed(name, e),
    };
    let fourier = baseline("Fourier", fourier_l2(&phases, f, harmonics));
    let weights = k - 1;
    let dmp = baseline(
        "Rhythmic DMP",
        rhythmic_dmp_l2(&phases, f, weights).map(|(l2, _)| l2),
    );
    Ok(Fits {
        key: key_of(doc),
        fits: [own, fourier, dmp],
        delta: doc.delta,
        weights,
        periodic: Some((period, harmonics)),
        compute_ms: (crate::derived::now_secs() - start) * 1000.0,
    })
}

fn key_of(doc: &Document) -> FitKey {
    FitKey {
        demo: demo_fingerprint(&doc.demo),
        order: doc.order,
        delta: doc.delta.to_bits(),
        endpoints: doc.endpoints,
        periodic: doc.family.is_closed().then(|| doc.period.map(f64::to_bits)),
    }
}

/// log₁₀ δ of grid point k.
pub fn delta_curve_log10(k: usize) -> Real {
    let (lo, hi) = (-2.0, 5.0);
    lo + (hi - lo) * k as Real / (DELTA_CURVE_POINTS - 1) as Real
}

/// Brings the comparison up to date; true while work remains.
pub fn update(st: &mut CompareState, model: &Model<'_>, out: &mut Intents) -> bool {
    let doc = &model.editor.doc();
    let key = key_of(doc);
    if st.fits.as_ref().is_none_or(|f| f.key != key) {
        match compute_fits(doc) {
            Ok(f) => st.fits = Some(f),
            Err(e) => {
                st.fits = None;
                out.error(e);
                return false;
            }
        }
    }
    let ckey = (key.demo, doc.order, doc.endpoints, key.periodic);
    if st.delta_curve.as_ref().is_none_or(|c| c.key != ckey) {
        st.delta_curve = Some(DeltaCurve {
            key: ckey,
            points: Vec::new(),
            auto: None,
        });
    }
    let manip_delta = doc.delta.to_bits();
    let skipped = doc.family.is_closed();
    if st
        .manip
        .as_ref()
        .is_none_or(|m| m.delta != manip_delta || m.skipped != skipped)
    {
        st.manip = Some(ManipCurve {
            delta: manip_delta,
            skipped,
            rows: Vec::new(),
        });
    }
    if st.is_complete() {
        return false;
    }
    let Some(derived) = model.editor.derived().as_ref() else {
        return false;
    };
    let (t_norm, f) = (&derived.t_norm, derived.demo.positions());
    let (order, endpoints, delta) = (doc.order, doc.endpoints, doc.delta);
    // The periodic family's phases (its δ curve is of its own basis, k = n + 1 points).
    let phases = match doc.family.is_closed() {
        true => Some(
            phases_of(&derived.demo, doc.period)
                .map_err(|e| e.to_string())
                .map(|(p, _)| p),
        ),
        false => None,
    };
    let phases = match phases.transpose() {
        Ok(p) => p,
        Err(e) => {
            out.error(e);
            return false;
        }
    };
    let auto_known = (doc.delta_auto).then(|| derived.auto.as_ref().map(|a| a.delta));
    let auto_known = match &phases {
        // The periodic fit records its δ as the document's when automatic.
        Some(_) => doc.delta_auto.then_some(Some(delta)),
        None => auto_known,
    };
    let mut encoder = Encoder::new();
    let curve = st.delta_curve.as_mut();
    let manip = st.manip.as_mut();
    let (Some(curve), Some(manip)) = (curve, manip) else {
        return false;
    };
    run_budgeted(FRAME_BUDGET_MS, || {
        if curve.points.len() < DELTA_CURVE_POINTS {
            let x = delta_curve_log10(curve.points.len());
            let l2 = match &phases {
                Some(phases) => PeriodicBasis::new(order + 1, 10f64.powf(x))
                    .and_then(|b| fit_points(&b, phases, f).map(|(_, l2)| l2)),
                None => Basis::nbernstein(order, 10f64.powf(x))
                    .and_then(|b| encoder.l2_error(&b, endpoints, t_norm, f)),
            }
            .unwrap_or(Real::NAN);
            curve.points.push((x, l2));
            return true;
        }
        if curve.auto.is_none() {
            curve.auto = match (auto_known, &phases) {
                (Some(Some(a)), _) => Some(a),
                (_, Some(phases)) => search_delta(order + 1, phases, f)
                    .map(|(d, _)| d)
                    .ok()
                    .or(Some(Real::NAN)),
                (_, None) => AutoDelta::new(order)
                    .endpoints(endpoints)
                    .search(&mut encoder, t_norm, f)
                    .map(|r| r.delta)
                    .ok()
                    .or(Some(Real::NAN)),
            };
            return true;
        }
        if !manip.skipped && manip.rows.len() < MANIP_MAX_ORDER {
            let n = manip.rows.len() + 1;
            let mu = |b: Result<Basis, vap_core::CoreError>| {
                b.and_then(|b| manipulability(&b, DEFAULT_SAMPLES))
                    .unwrap_or(Real::NAN)
            };
            let nb = mu(Basis::nbernstein(n, delta));
            let bern = mu(Basis::bernstein(n));
            let dmp =
                dmp_manipulability(&DmpParams::new(n + 1), DEFAULT_SAMPLES).unwrap_or(Real::NAN);
            manip.rows.push((n, nb, bern, dmp));
            return true;
        }
        false
    })
}

/// The near fit's marks on the δ-error curve.
const NEAR_COLOUR: Color32 = Color32::from_rgb(20, 150, 110);

const COLOURS: [Color32; 3] = [
    Color32::from_rgb(30, 110, 220),
    Color32::from_rgb(220, 120, 20),
    Color32::from_rgb(40, 160, 70),
];

impl AnalysisWindow for CompareState {
    fn title(&self) -> &'static str {
        "Compare bases"
    }

    fn hover(&self) -> &'static str {
        "N-Bernstein, Bernstein and DMP at the same n (a periodic document: its basis, a \
         Fourier series and the rhythmic DMP); δ-error curve; manipulability"
    }

    fn size(&self) -> [f32; 2] {
        [460.0, 620.0]
    }

    fn scrolls(&self) -> bool {
        true
    }

    fn update(&mut self, model: &Model<'_>, _shared: &mut Shared<'_>, out: &mut Intents) -> bool {
        update(self, model, out)
    }

    fn ui(
        &mut self,
        ui: &mut egui::Ui,
        model: &Model<'_>,
        _shared: &mut Shared<'_>,
        out: &mut Intents,
    ) {
        contents_ui(self, model, out, ui);
    }
}

fn contents_ui(st: &mut CompareState, model: &Model<'_>, out: &mut Intents, ui: &mut egui::Ui) {
    let Some(fits) = st.fits.clone() else {
        ui.label("computing…");
        return;
    };
    match fits.periodic {
        Some((period, harmonics)) => ui.label(format!(
            "periodic: {} points, δ = {}, a cycle of {} s; Fourier: {harmonics} harmonics ({} \
             numbers per dim), rhythmic DMP: {} weights and its anchor",
            fits.weights + 1,
            short_num(fits.delta),
            short_num(period),
            2 * harmonics + 1,
            fits.weights
        )),
        None => ui.label(format!(
            "n = {} (DMP: K = {} weights per dim), δ = {}, {} endpoints",
            model.editor.doc().order,
            fits.weights,
            short_num(fits.delta),
            model.editor.doc().endpoints.name()
        )),
    };
    egui::Grid::new("compare_errors")
        .num_columns(4)
        .striped(true)
        .show(ui, |ui| {
            ui.strong("basis");
            ui.strong("l2");
            ui.strong("rmse");
            ui.strong("max");
            ui.end_row();
            for (k, fit) in fits.fits.iter().enumerate() {
                ui.label(RichText::new(fit.name).color(COLOURS[k]));
                match &fit.error {
                    Ok(e) => {
                        ui.monospace(short_num(e.l2));
                        ui.monospace(short_num(e.rmse));
                        if e.max.is_nan() {
                            ui.monospace("—")
                                .on_hover_text("this baseline reports l2 and rmse only");
                        } else {
                            ui.monospace(short_num(e.max));
                        }
                    }
                    Err(e) => {
                        ui.label(RichText::new(e).color(Color32::from_rgb(220, 60, 60)));
                    }
                }
                ui.end_row();
            }
        });
    ui.weak(format!("fits computed in {:.1} ms", fits.compute_ms));

    // The three reconstructions over the samples, in the canvas dims.
    let [dx, dy] = model.editor.doc().view_dims;
    let compare_overlay = crate::plots::readable(Plot::new("compare_overlay"))
        .height(220.0)
        .data_aspect(1.0)
        .legend(Legend::default())
        .show(ui, |plot| {
            if let Some(d) = &model.editor.derived() {
                let f = d.demo.positions();
                let pts: PlotPoints = decimated(f.ncols(), 2000)
                    .map(|j| [f[(dx, j)], f[(dy, j)]])
                    .collect();
                plot.line(
                    Line::new("demonstration", pts)
                        .color(Color32::GRAY)
                        .width(1.0),
                );
            }
            for (k, fit) in fits.fits.iter().enumerate() {
                if fit.curve.ncols() == 0 {
                    continue;
                }
                let c = &fit.curve;
                let pts: PlotPoints = (0..c.ncols()).map(|j| [c[(dx, j)], c[(dy, j)]]).collect();
                plot.line(Line::new(fit.name, pts).color(COLOURS[k]).width(1.5));
            }
        });
    crate::plots::record(ui, "compare_overlay", &compare_overlay);

    delta_curve_ui(st, model, out, ui);
    manip_ui(st, model, ui);
}

fn delta_curve_ui(st: &mut CompareState, model: &Model<'_>, out: &mut Intents, ui: &mut egui::Ui) {
    ui.separator();
    ui.label(if model.editor.doc().family.is_closed() {
        "Periodic error against δ (click or drag to set δ)"
    } else {
        "N-Bernstein error against δ (click or drag to set δ)"
    });
    let Some(curve) = st.delta_curve.clone() else {
        return;
    };
    if curve.points.len() < DELTA_CURVE_POINTS {
        ui.weak(format!(
            "computing… {} of {DELTA_CURVE_POINTS}",
            curve.points.len()
        ));
    }
    let current = model.editor.doc().delta.log10();
    // The near fit's δ and its own error there (the curve is the free fit's error).
    let near = (model.editor.doc().fit == Fit::Near)
        .then_some(model.editor.derived().as_ref())
        .flatten()
        .and_then(|d| Some((d.basis.kind().delta()?, d.fitted_error.l2)))
        .filter(|(delta, l2)| delta.is_finite() && *delta > 0.0 && l2.is_finite());
    let response = crate::plots::readable(Plot::new("delta_curve"))
        .height(160.0)
        .allow_drag(false)
        .allow_zoom(false)
        .allow_scroll(false)
        .allow_boxed_zoom(false)
        .allow_double_click_reset(false)
        .include_x(-2.0)
        .include_x(5.0)
        .x_axis_label("log10 δ")
        .y_axis_label("l2")
        .show(ui, |plot| {
            let pts: PlotPoints = curve
                .points
                .iter()
                .filter(|(_, e)| e.is_finite())
                .map(|&(x, e)| [x, e])
                .collect();
            plot.line(Line::new("l2", pts).color(COLOURS[0]));
            plot.vline(
                VLine::new("current δ", current)
                    .color(Color32::from_rgb(240, 150, 40))
                    .width(2.0),
            );
            if let Some(a) = curve.auto.filter(|a| a.is_finite()) {
                plot.vline(
                    VLine::new("automatic δ", a.log10())
                        .color(Color32::from_rgb(150, 80, 200))
                        .style(egui_plot::LineStyle::dashed_loose()),
                );
            }
            if let Some((delta, l2)) = near {
                plot.vline(
                    VLine::new("near fit's δ", delta.log10())
                        .color(NEAR_COLOUR)
                        .style(egui_plot::LineStyle::dotted_dense()),
                );
                plot.points(
                    Points::new("near fit's l2", vec![[delta.log10(), l2]])
                        .radius(4.0)
                        .color(NEAR_COLOUR),
                );
            }
            plot.pointer_coordinate()
        });
    crate::plots::record(ui, "delta_curve", &response);
    let r = &response.response;
    st.delta_plot_rect = Some(*response.transform.frame());
    if let Some((delta, l2)) = near {
        ui.weak(format!(
            "near fit: δ = {}, l2 {} (the curve is the free fit's l2)",
            short_num(delta),
            short_num(l2)
        ));
    }
    if let Some(a) = curve.auto.filter(|a| a.is_finite()) {
        ui.horizontal(|ui| {
            ui.weak(format!("automatic δ* = {}", short_num(a)));
            if !model.editor.doc().delta_auto && ui.small_button("use automatic δ").clicked() {
                out.run(Command::SetDeltaAuto, false);
            }
        });
    }
    if (r.clicked() || r.dragged())
        && let Some(p) = response.inner
    {
        let delta = 10f64.powf(p.x.clamp(-2.0, 5.0));
        out.run(Command::SetDelta(delta), r.dragged() && !r.drag_started());
    }
    if r.drag_stopped() {
        out.push(Intent::EndGesture);
    }
}

fn manip_ui(st: &CompareState, model: &Model<'_>, ui: &mut egui::Ui) {
    ui.separator();
    ui.label(format!(
        "Manipulability μ = s_max/s_min against n (log10; N-Bernstein at δ = {})",
        short_num(model.editor.doc().delta)
    ));
    let Some(m) = &st.manip else {
        return;
    };
    if m.skipped {
        ui.weak("(of the open bases: switch the family to N-Bernstein or Bernstein to see it)");
        return;
    }
    if m.rows.len() < MANIP_MAX_ORDER {
        ui.weak(format!(
            "computing… n = {} of {MANIP_MAX_ORDER}",
            m.rows.len()
        ));
    }
    let series = |pick: fn(&(usize, Real, Real, Real)) -> Real| -> PlotPoints<'static> {
        m.rows
            .iter()
            .filter(|r| pick(r).is_finite() && pick(r) > 0.0)
            .map(|r| [r.0 as f64, pick(r).log10()])
            .collect()
    };
    let manip_plot = crate::plots::readable(Plot::new("manip_plot"))
        .height(160.0)
        .legend(Legend::default())
        .x_axis_label("n")
        .y_axis_label("log10 μ")
        .show(ui, |plot| {
            plot.line(Line::new("N-Bernstein", series(|r| r.1)).color(COLOURS[0]));
            plot.line(Line::new("Bernstein", series(|r| r.2)).color(COLOURS[1]));
            plot.line(Line::new("DMP (K = n + 1)", series(|r| r.3)).color(COLOURS[2]));
            plot.vline(VLine::new("n", model.editor.doc().order as f64).color(Color32::GRAY));
        });
    crate::plots::record(ui, "manip_plot", &manip_plot);
}
