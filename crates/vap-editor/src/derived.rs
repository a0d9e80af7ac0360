//! What the views show, derived from the [`Document`] by vap-core and cached.
//!
//! Refitting (a QR, plus the δ search when δ is automatic; the near fit's constrained rounds)
//! happens only when the demonstration, the basis or the fit changes. Dragging a point only re-decodes: the basis is cached on the sample
//! times (for the error readouts) and on a display grid (for the curve), so a drag frame costs
//! two small matrix products.

use std::sync::Arc;

use nalgebra::DMatrix;
use vap_core::basis::{Basis, BasisKind};
use vap_core::delta::{DeltaResult, encode_auto};
use vap_core::near::{Fit, NearOptions, NearReport, encode_near, encode_near_auto, reach};
use vap_core::{Demonstration, Encoder, ErrorMeasures, Real};

use vap_core::attention::{TimingResult, encode_warped, warped_demonstration};
use vap_core::periodic::{PeriodicEncoding, encode_periodic, phases_of, search_delta};
use vap_core::timing::Timing;

use crate::document::{DemoData, Document, Family, TimingMode, to_matrix};

/// Samples of the display grid for the decoded curve and basis plots.
pub const DISPLAY_SAMPLES: usize = 1000;

/// The inputs of a fit; a change in any of them means refitting.
#[derive(Debug, Clone)]
struct FitKey {
    demo: Arc<DemoData>,
    family: Family,
    order: usize,
    /// δ, or `None` when automatic (the result does not depend on the stored value then).
    delta: Option<u64>,
    endpoints: vap_core::Endpoints,
    /// The near fit's reach (`None` for the free fit).
    near: Option<u64>,
    timing: TimingMode,
    period: Option<u64>,
}

impl PartialEq for FitKey {
    fn eq(&self, other: &Self) -> bool {
        // The same shared samples (every frame of a drag) need no comparison of their values.
        (Arc::ptr_eq(&self.demo, &other.demo) || self.demo == other.demo)
            && self.family == other.family
            && self.order == other.order
            && self.delta == other.delta
            && self.endpoints == other.endpoints
            && self.near == other.near
            && self.timing == other.timing
            && self.period == other.period
    }
}

impl FitKey {
    fn of(doc: &Document) -> Self {
        Self {
            demo: doc.demo.clone(),
            family: doc.family,
            order: doc.order,
            delta: (!doc.delta_auto).then(|| doc.delta.to_bits()),
            endpoints: doc.endpoints,
            near: (doc.fit == Fit::Near).then(|| doc.reach.to_bits()),
            timing: doc.timing,
            period: doc.period.map(f64::to_bits),
        }
    }
}

/// The fitted encoding and everything drawn from it.
#[derive(Debug)]
pub struct Derived {
    key: FitKey,
    /// The demonstration as the core sees it.
    pub demo: Demonstration,
    /// Its normalised times.
    pub t_norm: Vec<Real>,
    /// The basis of the fit.
    pub basis: Basis,
    /// The attention timing of the fit (the warp found, under the warped timing).
    pub timing: Timing,
    /// What the timing search did (warped timing only).
    pub timing_search: Option<TimingResult>,
    /// The periodic encoding (its basis and cycle) of the periodic family; `basis` is then
    /// the open N-Bernstein basis of the same order and δ, for views that know no other.
    pub periodic: Option<PeriodicEncoding>,
    /// Points of the fitted encoding (d × (n+1)).
    pub fitted_points: DMatrix<Real>,
    /// The fit's own error measures.
    pub fitted_error: ErrorMeasures,
    /// What the free automatic δ search found (free fit, δ automatic).
    pub auto: Option<DeltaResult>,
    /// What the near fit's joint search did (near fit, δ automatic).
    pub near: Option<NearReport>,
    /// The δ the automatic search chose (either fit), to record in the document.
    pub auto_delta: Option<Real>,
    /// The path's extent: the bounding-box diagonal of the samples in all d dims.
    pub extent: Real,
    /// The fitted points' reach: the farthest inner VAP's distance from the path over the
    /// path's extent.
    pub fitted_reach: Real,
    /// Manipulability μ_A = s_max / s_min of the basis on 1000 uniform samples (docs/method.md §5); +∞
    /// for a numerically singular basis, NaN if it could not be computed.
    pub manipulability: Real,
    /// Wall time of the last fit (and δ search), in milliseconds.
    pub fit_ms: f64,
    /// Aᵀ on the sample times, m × (n+1).
    cols_samples: DMatrix<Real>,
    /// The display grid in normalised time.
    pub grid: Vec<Real>,
    /// Aᵀ on the display grid, m_g × (n+1).
    pub cols_grid: DMatrix<Real>,
    /// The current points (edited or fitted), d × (n+1).
    pub points: DMatrix<Real>,
    points_key: Option<Vec<Vec<f64>>>,
    /// The decoded curve on the display grid, d × m_g.
    pub curve: DMatrix<Real>,
    /// Error measures of the current points against the samples.
    pub error: ErrorMeasures,
    /// The current points' reach (as [`Self::fitted_reach`]).
    pub reach: Real,
    /// ‖E_j‖ per sample of the current points.
    pub error_per_sample: Vec<Real>,
    /// Wall time of the last re-decode, in milliseconds.
    pub decode_ms: f64,
}

/// Where [`now_secs`] reads the time: set by the host (the web build has no `Instant`).
static CLOCK: std::sync::OnceLock<fn() -> f64> = std::sync::OnceLock::new();

/// Installs the clock of the timings (seconds since some fixed point); the first call wins.
/// Without one, native builds use `std::time::Instant` and the web build reads 0 (timings
/// then show 0 ms).
pub fn set_clock(clock: fn() -> f64) {
    // A clock set twice keeps the first: timings stay on one time base.
    let _ = CLOCK.set(clock);
}

/// Seconds since some fixed point, for timings.
pub fn now_secs() -> f64 {
    if let Some(clock) = CLOCK.get() {
        return clock();
    }
    #[cfg(target_arch = "wasm32")]
    {
        0.0
    }
    #[cfg(not(target_arch = "wasm32"))]
    {
        static START: std::sync::OnceLock<std::time::Instant> = std::sync::OnceLock::new();
        START
            .get_or_init(std::time::Instant::now)
            .elapsed()
            .as_secs_f64()
    }
}

/// The document's basis at its δ (N-Bernstein) or Bernstein's (the periodic family's open
/// stand-in: N-Bernstein at its δ).
fn fixed_basis_of(doc: &Document) -> Result<Basis, String> {
    let kind = match doc.family {
        Family::Bernstein => BasisKind::Bernstein,
        Family::NBernstein | Family::Periodic => BasisKind::NBernstein { delta: doc.delta },
    };
    Basis::new(kind, doc.order).map_err(|e| e.to_string())
}

impl Derived {
    /// Brings `cache` up to date with `doc`. Returns the automatic δ when a search ran, so the
    /// caller can record it in the document. On an error `cache` is left as it was.
    pub fn update(cache: &mut Option<Self>, doc: &Document) -> Result<Option<Real>, String> {
        let key = FitKey::of(doc);
        if let Some(c) = cache.as_mut().filter(|c| c.key == key) {
            // Fails before it changes anything.
            c.refresh_points(doc)?;
            return Ok(None);
        }
        let mut fresh = Self::fit(key, doc)?;
        fresh.refresh_points(doc)?;
        let found = fresh.auto_delta;
        *cache = Some(fresh);
        Ok(found)
    }

    fn fit(key: FitKey, doc: &Document) -> Result<Self, String> {
        if doc.family == Family::Periodic {
            return Self::fit_periodic(key, doc);
        }
        let start = now_secs();
        let original = doc.demo.to_demo()?;
        let auto_search = doc.family == Family::NBernstein && doc.delta_auto;
        // Under the warped timing the warp is searched (with δ, for the free fit), then every
        // fit below runs on the samples at their warped times (docs/method.md §16).
        let timing_search = match doc.timing {
            TimingMode::Uniform => None,
            TimingMode::Warped => {
                let fixed = if auto_search {
                    None
                } else {
                    Some(fixed_basis_of(doc)?)
                };
                let (_, found) = encode_warped(&original, doc.order, fixed.as_ref(), doc.endpoints)
                    .map_err(|e| e.to_string())?;
                Some(found)
            }
        };
        let timing = timing_search.as_ref().map_or(Timing::Uniform, |t| t.timing);
        let demo = warped_demonstration(&original, timing).map_err(|e| e.to_string())?;
        let t_norm = demo.t_norm();
        let f = demo.positions();
        let opts = NearOptions::with_reach(doc.reach);
        let fixed_basis = || fixed_basis_of(doc);
        let (enc, auto, near) = match (doc.fit, auto_search) {
            // The search's own fit at δ* is the encoding (no second fit).
            (Fit::Free, true) => {
                let (enc, found) =
                    encode_auto(&demo, doc.order, doc.endpoints).map_err(|e| e.to_string())?;
                (enc, Some(found), None)
            }
            (Fit::Near, true) => {
                let (enc, report) = encode_near_auto(&demo, doc.order, doc.endpoints, &opts)
                    .map_err(|e| e.to_string())?;
                (enc, None, Some(report))
            }
            (Fit::Free, false) => {
                let enc = Encoder::new()
                    .encode(&fixed_basis()?, doc.endpoints, &t_norm, f)
                    .map_err(|e| e.to_string())?;
                (enc, None, None)
            }
            (Fit::Near, false) => {
                let enc = encode_near(&demo, &fixed_basis()?, doc.endpoints, &opts)
                    .map_err(|e| e.to_string())?;
                (enc, None, None)
            }
        };
        let auto_delta = auto_search.then(|| enc.basis().kind().delta()).flatten();
        let fitted_reach = reach(enc.points(), f);
        let basis = enc.basis().clone();
        let cols_samples = basis.columns(&t_norm).map_err(|e| e.to_string())?;
        let grid: Vec<Real> = vap_core::demo::uniform_grid(DISPLAY_SAMPLES);
        let cols_grid = basis
            .columns(&timing.warp_all(&grid))
            .map_err(|e| e.to_string())?;
        let fitted_points = enc.points().clone();
        let manipulability = vap_core::manipulability::manipulability(
            &basis,
            vap_core::manipulability::DEFAULT_SAMPLES,
        )
        .unwrap_or(Real::NAN);
        let fit_ms = (now_secs() - start) * 1000.0;
        let d = demo.dim_count();
        Ok(Self {
            key,
            // The samples' own normalised times: what the views plot against.
            t_norm: original.t_norm(),
            basis,
            timing,
            timing_search,
            periodic: None,
            fitted_error: enc.error(),
            auto,
            near,
            auto_delta,
            fitted_reach,
            extent: vap_core::near::extent(f),
            manipulability,
            fit_ms,
            cols_samples,
            grid,
            cols_grid,
            points: fitted_points.clone(),
            fitted_points,
            points_key: Some(Vec::new()), // forces the first refresh
            curve: DMatrix::zeros(d, 0),
            error: ErrorMeasures::default(),
            reach: fitted_reach,
            error_per_sample: Vec::new(),
            decode_ms: 0.0,
            demo: original,
        })
    }

    /// The periodic family (docs/method.md §17): `order + 1` points of a closed polygon at the
    /// document's period (the whole recording without one), δ searched when automatic; the
    /// display grid is one cycle, φ from 0 to 1 (the curve closes).
    fn fit_periodic(key: FitKey, doc: &Document) -> Result<Self, String> {
        let start = now_secs();
        let demo = doc.demo.to_demo()?;
        let err = |e: vap_core::CoreError| e.to_string();
        let points_count = doc.order + 1;
        let (phases, _) = phases_of(&demo, doc.period).map_err(err)?;
        let f = demo.positions();
        let delta_auto = doc.delta_auto;
        let delta = if delta_auto {
            search_delta(points_count, &phases, f).map_err(err)?.0
        } else {
            doc.delta
        };
        let encoding =
            encode_periodic(&demo, points_count, Some(delta), doc.period).map_err(err)?;
        let periodic_basis = *encoding.basis();
        let fitted_points = encoding.points().clone();
        let cols_samples = periodic_basis.columns(&phases);
        let residual = f - &fitted_points * cols_samples.transpose();
        let grid: Vec<Real> = vap_core::demo::uniform_grid(DISPLAY_SAMPLES);
        let cols_grid = periodic_basis.columns(&grid);
        // μ on 1000 phases of one cycle, by SVD (+∞ when numerically singular).
        let probe = periodic_basis.columns(&vap_core::demo::uniform_grid(
            vap_core::manipulability::DEFAULT_SAMPLES,
        ));
        let sv = probe.singular_values();
        let manipulability = match (sv.max(), sv.min()) {
            (hi, lo) if lo > 0.0 => hi / lo,
            _ => Real::INFINITY,
        };
        let fitted_reach = reach(&fitted_points, f);
        let d = demo.dim_count();
        Ok(Self {
            key,
            t_norm: demo.t_norm(),
            basis: fixed_basis_of(&Document {
                delta,
                ..doc.clone()
            })?,
            timing: Timing::Uniform,
            timing_search: None,
            periodic: Some(encoding),
            fitted_error: ErrorMeasures::of(&residual),
            auto: None,
            near: None,
            auto_delta: delta_auto.then_some(delta),
            fitted_reach,
            extent: vap_core::near::extent(f),
            manipulability,
            fit_ms: (now_secs() - start) * 1000.0,
            cols_samples,
            grid,
            cols_grid,
            points: fitted_points.clone(),
            fitted_points,
            points_key: Some(Vec::new()), // forces the first refresh
            curve: DMatrix::zeros(d, 0),
            error: ErrorMeasures::default(),
            reach: fitted_reach,
            error_per_sample: Vec::new(),
            decode_ms: 0.0,
            demo,
        })
    }

    fn refresh_points(&mut self, doc: &Document) -> Result<(), String> {
        if self.points_key.as_ref() == doc.points.as_ref() && self.curve.ncols() > 0 {
            return Ok(());
        }
        let start = now_secs();
        let points = match &doc.points {
            Some(p) => {
                let m = to_matrix(p);
                if m.shape() != self.fitted_points.shape() {
                    return Err("edited points do not match the basis".into());
                }
                m
            }
            None => self.fitted_points.clone(),
        };
        self.curve = &points * self.cols_grid.transpose();
        let recon = &points * self.cols_samples.transpose();
        let resid = self.demo.positions() - recon;
        self.error_per_sample = resid.column_iter().map(|c| c.norm()).collect();
        self.error = ErrorMeasures::of(&resid);
        self.reach = if doc.points.is_some() {
            reach(&points, self.demo.positions())
        } else {
            self.fitted_reach
        };
        self.points = points;
        self.points_key = doc.points.clone();
        self.decode_ms = (now_secs() - start) * 1000.0;
        Ok(())
    }

    /// The points in the document's stored form (edited or fitted).
    pub fn points_rows(&self) -> Vec<Vec<f64>> {
        crate::document::from_matrix(&self.points)
    }

    /// The fitted points in stored form.
    pub fn fitted_rows(&self) -> Vec<Vec<f64>> {
        crate::document::from_matrix(&self.fitted_points)
    }

    /// The curve decoded at the sample times (for export), d × m.
    pub fn curve_at_samples(&self) -> DMatrix<Real> {
        &self.points * self.cols_samples.transpose()
    }
}
