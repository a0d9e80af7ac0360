//! Skill features of a demonstration (docs/method.md §10, the paper's section III-A).
//!
//! One [`FeatureVector`] per demonstration, from its encoding F ≈ P·A (by default N-Bernstein,
//! automatic δ, order 20, pinned ends), in three groups ([`FeatureGroup`]):
//!
//! 1. **Deviation**, per component (dim) c: the residual E_c(t) = F_c(t) − (P·A)_c(t) on the
//!    samples, resampled by linear interpolation in normalised time to L uniform points
//!    u_k = k/(L−1) (columns `dev_<dim>_<k>`, k = 0…L−1; L = [`DEFAULT_DEVIATION_LEN`]). It is
//!    what the encoding leaves out: tremor, corrections, detail finer than the order resolves.
//!    With pinned ends `dev_<dim>_0` and `dev_<dim>_<L−1>` are exactly 0.
//! 2. **Range of log κ** (d ≥ 2): `log_kappa_min`, `log_kappa_max` of log κ on K points
//!    (K = [`DEFAULT_CURVATURE_LEN`] = 64, a power of two) spaced uniformly in arc length.
//! 3. **Spectrum of log κ** (d ≥ 2): the magnitudes |X_k|/K of the discrete Fourier transform
//!    of those K values for k = 0…F−1 (F = [`DEFAULT_FFT_BINS`]): `log_kappa_fft_<k>`.
//!    |X_0|/K is |mean log κ|; the higher bins say how curvature varies along the path,
//!    whatever the starting point of the variation (magnitudes drop the phase).
//!
//! # What "per component" means for curvature
//!
//! κ(t) = sqrt(‖F′‖²‖F″‖² − (F′·F″)²)/‖F′‖³ is one scalar per instant of the whole curve, not
//! one per dim, so the default is one set of curvature features for the full trajectory (for
//! d = 2 that is the only plane there is). With [`FeatureOptions::curvature_planes`] and d ≥ 3
//! one further set is added per coordinate plane (a, b), a < b — the curvature of the curve's
//! projection onto it, on the same grid (columns `log_kappa_<a>_<b>_min`, …) — d(d−1)/2 sets
//! in all, which is why it is not the default (JIGSAWS' 19-column groups would give 171).
//!
//! For d = 1 curvature is undefined (docs/method.md §8): the vector holds the deviation columns only,
//! and its [`FeatureVector::names`] say so. This is a choice, not an error, so that 1-D
//! signals (a gripper angle) can still be compared by their deviation; asking for curvature
//! groups alone of a 1-D demonstration is [`CoreError::CurvatureNeedsTwoDims`].
//!
//! # Where κ comes from, and where it is taken
//!
//! [`CurvatureSource::Encoding`] (default): the analytic first and second derivatives of the
//! encoding — smooth, and free of the noise that second differences of raw samples amplify.
//! [`CurvatureSource::Samples`]: second-order finite differences on the real timestamps
//! (docs/method.md §8's "finite differences on raw samples"), then log κ is interpolated linearly onto
//! the grid.
//!
//! The grid is uniform in arc length by default ([`CurvatureSpacing::ArcLength`]; measured
//! on the encoding by chord lengths on [`ARC_LENGTH_SAMPLES`] points): "along the trajectory",
//! κ(s) is a property of the path alone, and the slow starts and stops of a demonstration —
//! where a tiny hook has a huge κ — take the little room their length deserves instead of
//! the time they last. [`CurvatureSpacing::Time`] is uniform in normalised time.
//!
//! # The guard on log κ
//!
//! κ = 0 (a straight stretch, or rest) has no logarithm and κ = ∞ (a cusp: zero speed, non-zero
//! acceleration) none finite. log κ is clamped to [ln(1/(100ℓ)), ln(100/ℓ)], where ℓ is the
//! diagonal of the demonstration's bounding box (1 if that is 0): a radius of curvature beyond
//! 100ℓ is straight for every purpose here (its sagitta over a chord ℓ is ℓ/800), and one
//! below ℓ/100 is a detail at the scale of tremor and of the encoding's residual, where κ is
//! noise. (On the 210 LASA demonstrations this range gave a better nearest-neighbour shape
//! match of the features than 10⁶ either way, 30 % against 23 %.) A NaN (which the checked
//! inputs cannot produce) counts as straight. The range is relative, so scaling a
//! demonstration by s shifts every log κ feature by −ln s exactly and leaves the higher Fourier
//! bins unchanged; translating it changes nothing.
//!
//! # How well the groups tell shapes apart
//!
//! Nearest neighbours among the 210 LASA demonstrations (30 shapes × 7; features scaled by
//! group, see [`crate::embed::Scaling::Groups`]): all groups 30 % of demonstrations have a
//! neighbour of their own shape, the spectrum alone 60 %, the deviation alone 7 % (chance is
//! 3 %). The deviation describes how a movement was made (tremor, corrections), not its path,
//! and min and max are extreme values (the depth of an inflection, the tightest hook), so for
//! telling paths apart the spectrum carries the information; choose groups with
//! [`FeatureOptions::groups`].
//!
//! # Why no FFT library
//!
//! The first F bins of a K-point signal by direct summation cost F·K = 512 multiply-adds at the
//! defaults, less than setting up an FFT plan, and need no dependency: the core promises
//! nalgebra, serde and thiserror only. K need not be a power of two for this sum; the default
//! is one so the bins are exactly those an FFT of the same length would give.

use nalgebra::DMatrix;

use crate::delta::encode_auto;
use crate::demo::uniform_grid;
use crate::geometry::{curvature, finite_differences};
use crate::{CoreError, Demonstration, Encoding, Endpoints, Real, Result};

/// Resampled length of each deviation component (L).
pub const DEFAULT_DEVIATION_LEN: usize = 32;
/// Points of the normalised-time grid log κ is taken on (K, a power of two).
pub const DEFAULT_CURVATURE_LEN: usize = 64;
/// Fourier magnitudes of log κ kept (F).
pub const DEFAULT_FFT_BINS: usize = 8;
/// Encoding order used by [`features`] unless told otherwise.
pub const DEFAULT_ORDER: usize = 20;
/// log κ is clamped to ±ln of this factor around ln(1/ℓ) (ℓ: bounding-box diagonal).
pub const KAPPA_RANGE: Real = 100.0;

/// Fine grid on which the encoding's arc length is measured (chord lengths; the error is
/// O(1/M²), below 1e-6 of the length for smooth curves).
pub const ARC_LENGTH_SAMPLES: usize = 4096;

/// How the K points of the curvature grid are spaced.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum CurvatureSpacing {
    /// Uniformly in arc length: κ(s), a property of the path alone, whatever the speed.
    #[default]
    ArcLength,
    /// Uniformly in normalised time: κ(t), which also reflects the speed profile.
    Time,
}

/// Where the curvature is taken from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum CurvatureSource {
    /// Analytic derivatives of the encoding on the K-point grid.
    #[default]
    Encoding,
    /// Finite differences of the raw samples on their real timestamps (needs m ≥ 3).
    Samples,
}

/// The three kinds of columns, which can be chosen separately ([`FeatureOptions::groups`]) and
/// are scaled as blocks by [`crate::embed::Scaling::Groups`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum FeatureGroup {
    /// `dev_<dim>_<k>`: the deviation F − P·A, in the data's length unit.
    Deviation,
    /// `log_kappa[_<a>_<b>]_min`, `…_max`: the range of log κ.
    KappaRange,
    /// `log_kappa[_<a>_<b>]_fft_<k>`: the Fourier magnitudes of log κ.
    KappaSpectrum,
}

impl FeatureGroup {
    /// All groups, in column order.
    pub const ALL: [Self; 3] = [Self::Deviation, Self::KappaRange, Self::KappaSpectrum];

    /// The name used on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Self::Deviation => "deviation",
            Self::KappaRange => "kappa-range",
            Self::KappaSpectrum => "kappa-spectrum",
        }
    }
}

/// Which groups a feature vector holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FeatureGroups {
    /// [`FeatureGroup::Deviation`].
    pub deviation: bool,
    /// [`FeatureGroup::KappaRange`].
    pub kappa_range: bool,
    /// [`FeatureGroup::KappaSpectrum`].
    pub kappa_spectrum: bool,
}

impl Default for FeatureGroups {
    /// All of them (docs/method.md §10).
    fn default() -> Self {
        Self {
            deviation: true,
            kappa_range: true,
            kappa_spectrum: true,
        }
    }
}

impl FeatureGroups {
    /// Only the given groups.
    pub fn only(groups: &[FeatureGroup]) -> Self {
        Self {
            deviation: groups.contains(&FeatureGroup::Deviation),
            kappa_range: groups.contains(&FeatureGroup::KappaRange),
            kappa_spectrum: groups.contains(&FeatureGroup::KappaSpectrum),
        }
    }

    /// Whether `g` is chosen.
    pub fn contains(self, g: FeatureGroup) -> bool {
        match g {
            FeatureGroup::Deviation => self.deviation,
            FeatureGroup::KappaRange => self.kappa_range,
            FeatureGroup::KappaSpectrum => self.kappa_spectrum,
        }
    }
}

/// Settings of the features.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FeatureOptions {
    /// Order n of the N-Bernstein encoding made by [`features`] (δ automatic).
    pub order: usize,
    /// End points of the encoding made by [`features`].
    pub endpoints: Endpoints,
    /// L: points each deviation component is resampled to (≥ 2).
    pub deviation_len: usize,
    /// K: points of the normalised-time grid of log κ (≥ 4).
    pub curvature_len: usize,
    /// F: Fourier magnitudes of log κ kept (1 ≤ F ≤ K/2 + 1).
    pub fft_bins: usize,
    /// Where κ comes from.
    pub curvature_from: CurvatureSource,
    /// How the K points of log κ are spaced along the movement.
    pub curvature_along: CurvatureSpacing,
    /// For d ≥ 3, add a curvature set per coordinate plane (see the module docs).
    pub curvature_planes: bool,
    /// Which column groups to compute (default: all).
    pub groups: FeatureGroups,
}

impl Default for FeatureOptions {
    fn default() -> Self {
        Self {
            order: DEFAULT_ORDER,
            endpoints: Endpoints::Pinned,
            deviation_len: DEFAULT_DEVIATION_LEN,
            curvature_len: DEFAULT_CURVATURE_LEN,
            fft_bins: DEFAULT_FFT_BINS,
            curvature_from: CurvatureSource::Encoding,
            curvature_along: CurvatureSpacing::ArcLength,
            curvature_planes: false,
            groups: FeatureGroups::default(),
        }
    }
}

impl FeatureOptions {
    /// Refuses sizes the features cannot be computed with.
    pub fn check(&self) -> Result<()> {
        let bad = |what, value: usize| {
            Err(CoreError::InvalidOption {
                what,
                value: value as Real,
            })
        };
        if self.deviation_len < 2 {
            return bad("deviation length must be at least 2", self.deviation_len);
        }
        if self.curvature_len < 4 {
            return bad(
                "curvature grid must have at least 4 points",
                self.curvature_len,
            );
        }
        if !FeatureGroup::ALL.iter().any(|&g| self.groups.contains(g)) {
            return bad("at least one feature group must be chosen", 0);
        }
        if self.fft_bins == 0 || self.fft_bins > self.curvature_len / 2 + 1 {
            return bad(
                "Fourier bins must be from 1 to half the curvature grid plus 1",
                self.fft_bins,
            );
        }
        Ok(())
    }
}

/// Named feature values of one demonstration: `names()[i]` names `values()[i]`.
#[derive(Debug, Clone, PartialEq)]
pub struct FeatureVector {
    names: Vec<String>,
    groups: Vec<FeatureGroup>,
    values: Vec<Real>,
}

impl FeatureVector {
    /// The column names (see the module docs), in the order of [`FeatureVector::values`].
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// The group of each column.
    pub fn groups(&self) -> &[FeatureGroup] {
        &self.groups
    }

    /// The values, all finite.
    pub fn values(&self) -> &[Real] {
        &self.values
    }

    /// Number of features.
    pub fn len(&self) -> usize {
        self.values.len()
    }

    /// Whether there are none (never, for a vector made by this module).
    pub fn is_empty(&self) -> bool {
        self.values.is_empty()
    }

    /// The value of the column called `name`.
    pub fn get(&self, name: &str) -> Option<Real> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|i| self.values[i])
    }

    /// The values, giving up the names.
    pub fn into_values(self) -> Vec<Real> {
        self.values
    }

    fn push(&mut self, group: FeatureGroup, name: String, value: Real) {
        self.names.push(name);
        self.groups.push(group);
        self.values.push(value);
    }
}

/// The features of a demonstration, encoding it first (N-Bernstein of order
/// [`FeatureOptions::order`], automatic δ).
///
/// ```
/// # use vap_core::{Demonstration, features::{features, FeatureOptions}};
/// # use nalgebra::DMatrix;
/// // A quarter circle of radius 2: log κ ≈ −ln 2 everywhere.
/// let m = 200;
/// let f = DMatrix::from_fn(2, m, |c, j| {
///     let a = std::f64::consts::FRAC_PI_2 * j as f64 / (m - 1) as f64;
///     2.0 * if c == 0 { a.cos() } else { a.sin() }
/// });
/// let demo = Demonstration::uniform("arc", vec!["x".into(), "y".into()], 100.0, f)?;
/// let fv = features(&demo, &FeatureOptions::default())?;
/// assert!((fv.get("log_kappa_max").unwrap() + 2f64.ln()).abs() < 1e-3);
/// assert_eq!(fv.len(), 2 * 32 + 2 + 8);
/// # Ok::<(), vap_core::CoreError>(())
/// ```
pub fn features(demo: &Demonstration, opts: &FeatureOptions) -> Result<FeatureVector> {
    opts.check()?;
    let (enc, _) = encode_auto(demo, opts.order, opts.endpoints)?;
    features_of_encoding(demo, &enc, opts)
}

/// The features of a demonstration from a given encoding of it (any basis; `opts.order` and
/// `opts.endpoints` are not used).
pub fn features_of_encoding(
    demo: &Demonstration,
    enc: &Encoding,
    opts: &FeatureOptions,
) -> Result<FeatureVector> {
    opts.check()?;
    let d = demo.dim_count();
    if enc.points().nrows() != d {
        return Err(CoreError::SizeMismatch {
            what: "dims of the encoding vs the demonstration",
            expected: d,
            got: enc.points().nrows(),
        });
    }
    let dims = demo.dims();
    let t = demo.t_norm();
    let mut out = FeatureVector {
        names: Vec::new(),
        groups: Vec::new(),
        values: Vec::new(),
    };
    if opts.groups.deviation {
        let residual = demo.positions() - enc.decode(&t)?;
        let mut row = vec![0.0; t.len()];
        for (c, name) in dims.iter().enumerate() {
            for (j, v) in row.iter_mut().enumerate() {
                *v = residual[(c, j)];
            }
            let resampled = resample_linear(&t, &row, opts.deviation_len)?;
            for (k, v) in resampled.into_iter().enumerate() {
                out.push(FeatureGroup::Deviation, format!("dev_{name}_{k}"), v);
            }
        }
    }
    if !(opts.groups.kappa_range || opts.groups.kappa_spectrum) {
        return Ok(out);
    }
    if d < 2 {
        // Curvature is undefined; only an empty vector is an error.
        return if out.is_empty() {
            Err(CoreError::CurvatureNeedsTwoDims(d))
        } else {
            Ok(out)
        };
    }
    let grid = uniform_grid(opts.curvature_len);
    let by_arc = opts.curvature_along == CurvatureSpacing::ArcLength;
    // Derivatives on the grid (encoding) or on the samples (raw); κ is taken from them. `at`:
    // for raw samples, where each sample lies on the grid's axis (normalised time or length).
    let (d1, d2, at) = match opts.curvature_from {
        CurvatureSource::Encoding => {
            let t_grid = if by_arc {
                let fine = uniform_grid(ARC_LENGTH_SAMPLES.max(8 * opts.curvature_len));
                let along = normalised_arc_length(&enc.decode(&fine)?);
                along.map_or_else(|| grid.clone(), |s| interp_sorted(&s, &fine, &grid))
            } else {
                grid.clone()
            };
            let dec = enc.decode_with_derivatives(&t_grid, demo.duration_secs())?;
            (dec.velocity, dec.acceleration, None)
        }
        CurvatureSource::Samples => {
            if demo.sample_count() < 3 {
                return Err(CoreError::InvalidOption {
                    what: "curvature from samples needs at least 3 samples",
                    value: demo.sample_count() as Real,
                });
            }
            let (d1, d2) = finite_differences(demo.times_secs(), demo.positions())?;
            let along = if by_arc {
                normalised_arc_length(demo.positions())
            } else {
                None
            };
            (d1, d2, Some(along.unwrap_or_else(|| t.clone())))
        }
    };
    let extent = bounding_diagonal(demo.positions());
    let mut sets = vec![(String::new(), curvature(&d1, &d2)?)];
    if opts.curvature_planes && d >= 3 {
        for a in 0..d {
            for b in a + 1..d {
                let rows = [a, b];
                let k = curvature(&d1.select_rows(&rows), &d2.select_rows(&rows))?;
                sets.push((format!("_{}_{}", dims[a], dims[b]), k));
            }
        }
    }
    for (suffix, kappa) in sets {
        let mut log_k = log_curvature(&kappa, extent);
        if let Some(axis) = &at {
            log_k = interp_sorted(axis, &log_k, &grid);
        }
        let (lo, hi) = log_k
            .iter()
            .fold((Real::INFINITY, Real::NEG_INFINITY), |(lo, hi), &v| {
                (lo.min(v), hi.max(v))
            });
        if opts.groups.kappa_range {
            out.push(
                FeatureGroup::KappaRange,
                format!("log_kappa{suffix}_min"),
                lo,
            );
            out.push(
                FeatureGroup::KappaRange,
                format!("log_kappa{suffix}_max"),
                hi,
            );
        }
        if opts.groups.kappa_spectrum {
            let magnitudes = dft_magnitudes(&log_k, opts.fft_bins);
            for (k, v) in magnitudes.into_iter().enumerate() {
                let name = format!("log_kappa{suffix}_fft_{k}");
                out.push(FeatureGroup::KappaSpectrum, name, v);
            }
        }
    }
    Ok(out)
}

/// The rows of a set, N × p, checking that every vector has the first one's columns.
pub fn feature_matrix(rows: &[FeatureVector]) -> Result<DMatrix<Real>> {
    let Some(first) = rows.first() else {
        return Ok(DMatrix::zeros(0, 0));
    };
    let p = first.len();
    for (i, r) in rows.iter().enumerate().skip(1) {
        if r.len() != p {
            return Err(CoreError::SizeMismatch {
                what: "feature columns of a row vs the first row",
                expected: p,
                got: r.len(),
            });
        }
        if let Some(c) = (0..p).find(|&c| r.names[c] != first.names[c]) {
            return Err(CoreError::FeatureColumnsDiffer {
                row: i,
                column: c,
                expected: first.names[c].clone(),
                got: r.names[c].clone(),
            });
        }
    }
    Ok(DMatrix::from_fn(rows.len(), p, |i, c| rows[i].values[c]))
}

/// log κ, clamped to [ln(1/(100ℓ)), ln(100/ℓ)] (ℓ: `extent`, 1 if not positive and finite);
/// κ ≤ 0 and NaN map to the floor, +∞ to the ceiling.
///
/// ```
/// # use vap_core::features::log_curvature;
/// let l = log_curvature(&[0.5, 0.0, f64::INFINITY], 1.0);
/// assert!((l[0] - 0.5f64.ln()).abs() < 1e-15);
/// assert!((l[1] - 0.01f64.ln()).abs() < 1e-12 && (l[2] - 100f64.ln()).abs() < 1e-12);
/// ```
pub fn log_curvature(kappa: &[Real], extent: Real) -> Vec<Real> {
    let scale = if extent.is_finite() && extent > 0.0 {
        extent
    } else {
        1.0
    };
    let lo = (1.0 / (KAPPA_RANGE * scale)).ln();
    let hi = (KAPPA_RANGE / scale).ln();
    kappa
        .iter()
        .map(|&k| {
            if k > 0.0 {
                // ln(+∞) = +∞ is clamped too.
                k.ln().clamp(lo, hi)
            } else {
                lo
            }
        })
        .collect()
}

/// |X_k|/K for k = 0…bins−1, X_k = Σ_j x_j·e^{−2πi·jk/K} the DFT of the K values `signal`
/// (bins beyond K are not computed). |X_0|/K is |mean x|.
///
/// The phase jk/K is reduced modulo K in integers, so the twiddles are accurate for any K.
///
/// ```
/// # use vap_core::features::dft_magnitudes;
/// // cos(2π·3j/16) has |X_3|/K = 1/2 and nothing else.
/// let x: Vec<f64> = (0..16).map(|j| (std::f64::consts::TAU * 3.0 * j as f64 / 16.0).cos()).collect();
/// let m = dft_magnitudes(&x, 5);
/// assert!((m[3] - 0.5).abs() < 1e-12 && m[0] < 1e-12 && m[4] < 1e-12);
/// ```
pub fn dft_magnitudes(signal: &[Real], bins: usize) -> Vec<Real> {
    let n = signal.len();
    if n == 0 {
        return vec![0.0; bins];
    }
    (0..bins)
        .map(|k| {
            let (mut re, mut im) = (0.0, 0.0);
            for (j, &x) in signal.iter().enumerate() {
                let phase = ((j * k) % n) as Real / n as Real;
                let (s, c) = (std::f64::consts::TAU * phase).sin_cos();
                re += x * c;
                im -= x * s;
            }
            re.hypot(im) / n as Real
        })
        .collect()
}

/// `values` at strictly increasing `t` (in [0, 1], first 0 and last 1, as normalised time is)
/// linearly interpolated onto `len` uniform points u_k = k/(len−1) of [0, 1].
///
/// ```
/// # use vap_core::features::resample_linear;
/// let r = resample_linear(&[0.0, 0.25, 1.0], &[0.0, 1.0, 4.0], 5)?;
/// assert_eq!(r, vec![0.0, 1.0, 2.0, 3.0, 4.0]);
/// # Ok::<(), vap_core::CoreError>(())
/// ```
pub fn resample_linear(t: &[Real], values: &[Real], len: usize) -> Result<Vec<Real>> {
    if t.len() != values.len() {
        return Err(CoreError::SizeMismatch {
            what: "values vs times",
            expected: t.len(),
            got: values.len(),
        });
    }
    if t.len() < 2 {
        return Err(CoreError::EmptyDemonstration {
            samples: t.len(),
            dims: 1,
        });
    }
    crate::demo::check_times(t)?;
    Ok(interp_sorted(t, values, &uniform_grid(len)))
}

/// `values` at non-decreasing `xs` (at least 2) linearly interpolated at sorted `queries`;
/// constant beyond the ends. On a plateau (equal xs) the later value is taken.
fn interp_sorted(xs: &[Real], values: &[Real], queries: &[Real]) -> Vec<Real> {
    let last = xs.len() - 1;
    let mut j = 0;
    queries
        .iter()
        .map(|&u| {
            while j + 1 < last && xs[j + 1] < u {
                j += 1;
            }
            let (x0, x1) = (xs[j], xs[j + 1]);
            // The ends are the values themselves, bit for bit.
            if u >= x1 {
                values[j + 1]
            } else if u <= x0 {
                values[j]
            } else {
                values[j] + (u - x0) / (x1 - x0) * (values[j + 1] - values[j])
            }
        })
        .collect()
}

/// Cumulative chord length of the columns of `f` divided by the total, from exactly 0 to
/// exactly 1 (non-decreasing); `None` if the total is 0 or not finite.
fn normalised_arc_length(f: &DMatrix<Real>) -> Option<Vec<Real>> {
    let m = f.ncols();
    let mut s = Vec::with_capacity(m);
    let mut total = 0.0;
    s.push(0.0);
    for j in 1..m {
        total += (f.column(j) - f.column(j - 1)).norm();
        s.push(total);
    }
    if !(total.is_finite() && total > 0.0) {
        return None;
    }
    for v in &mut s {
        *v /= total;
    }
    s[m - 1] = 1.0;
    Some(s)
}

/// Diagonal of the bounding box of the columns of `f`.
fn bounding_diagonal(f: &DMatrix<Real>) -> Real {
    f.row_iter()
        .map(|r| {
            let (lo, hi) = r
                .iter()
                .fold((Real::INFINITY, Real::NEG_INFINITY), |(a, b), &v| {
                    (a.min(v), b.max(v))
                });
            let side = hi - lo;
            side * side
        })
        .sum::<Real>()
        .sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::basis::Basis;
    use crate::encode::encode;

    fn demo(name: &str, f: DMatrix<Real>) -> Demonstration {
        let dims = (0..f.nrows()).map(|c| format!("d{c}")).collect();
        Demonstration::uniform(name, dims, 100.0, f).unwrap()
    }

    /// A circle of radius r about (cx, cy), sampled uniformly in angle over `turns`.
    fn circle(r: Real, cx: Real, cy: Real, m: usize, turns: Real) -> DMatrix<Real> {
        DMatrix::from_fn(2, m, |c, j| {
            let a = std::f64::consts::TAU * turns * j as Real / (m - 1) as Real;
            if c == 0 {
                cx + r * a.cos()
            } else {
                cy + r * a.sin()
            }
        })
    }

    #[test]
    fn circle_has_min_and_max_log_curvature_minus_ln_r() {
        for r in [0.5, 3.0, 40.0] {
            for from in [CurvatureSource::Encoding, CurvatureSource::Samples] {
                let opts = FeatureOptions {
                    curvature_from: from,
                    ..FeatureOptions::default()
                };
                let fv = features(&demo("circle", circle(r, 1.0, -2.0, 1000, 1.0)), &opts).unwrap();
                // Order 20 reproduces a circle to ~1e-12 in log κ; the three-point differences
                // of 1000 samples to ~5e-5 (one-sided at the ends).
                let tol = match from {
                    CurvatureSource::Encoding => 1e-9,
                    CurvatureSource::Samples => 2e-4,
                };
                for col in ["log_kappa_min", "log_kappa_max"] {
                    let v = fv.get(col).unwrap();
                    assert!(
                        (v + r.ln()).abs() < tol,
                        "r = {r}, {from:?}: {col} = {v}, −ln r = {}",
                        -r.ln()
                    );
                }
            }
        }
    }

    #[test]
    fn polynomial_of_degree_at_most_n_has_zero_deviation() {
        // Degree 5 in normalised time, encoded by Bernstein of order 8: exact.
        let m = 300;
        let f = DMatrix::from_fn(3, m, |c, j| {
            let t = j as Real / (m - 1) as Real;
            let c = c as Real;
            1.0 + c - 2.0 * t + (3.0 + c) * t * t - 4.0 * t.powi(3) + 0.5 * t.powi(5)
        });
        let demo = demo("poly", f);
        let enc = encode(&demo, &Basis::bernstein(8).unwrap(), Endpoints::Pinned).unwrap();
        let fv = features_of_encoding(&demo, &enc, &FeatureOptions::default()).unwrap();
        let devs: Vec<(&String, Real)> = fv
            .names()
            .iter()
            .zip(fv.values())
            .filter(|(n, _)| n.starts_with("dev_"))
            .map(|(n, &v)| (n, v))
            .collect();
        assert_eq!(devs.len(), 3 * DEFAULT_DEVIATION_LEN);
        for (n, v) in devs {
            assert!(v.abs() < 1e-10, "{n} = {v}");
        }
    }

    #[test]
    fn fourier_magnitudes_of_constant_log_curvature_vanish_beyond_bin_zero() {
        let c = -1.7;
        let m = dft_magnitudes(&[c; 64], 8);
        assert!((m[0] - c.abs()).abs() < 1e-14, "bin 0 = {}", m[0]);
        for (k, v) in m.iter().enumerate().skip(1) {
            assert!(*v < 1e-14, "bin {k} = {v}");
        }
        // And through the whole pipeline: a circle's log κ is constant.
        let fv = features(
            &demo("circle", circle(2.0, 0.0, 0.0, 1000, 0.75)),
            &FeatureOptions::default(),
        )
        .unwrap();
        assert!((fv.get("log_kappa_fft_0").unwrap() - 2f64.ln()).abs() < 1e-9);
        for k in 1..DEFAULT_FFT_BINS {
            let v = fv.get(&format!("log_kappa_fft_{k}")).unwrap();
            assert!(v < 1e-9, "circle: log_kappa_fft_{k} = {v}");
        }
    }

    #[test]
    fn dft_matches_direct_complex_sum_on_a_random_signal() {
        let x: Vec<Real> = (0..64)
            .map(|j| ((j * j) as Real * 0.37).sin() + 0.1 * j as Real)
            .collect();
        let m = dft_magnitudes(&x, 33);
        for (k, got) in m.iter().enumerate() {
            let (mut re, mut im) = (0.0, 0.0);
            for (j, &v) in x.iter().enumerate() {
                let a = -std::f64::consts::TAU * (j * k) as Real / 64.0;
                re += v * a.cos();
                im += v * a.sin();
            }
            let want = re.hypot(im) / 64.0;
            assert!((got - want).abs() < 1e-12, "bin {k}: {got} vs {want}");
        }
    }

    /// A wiggly 2-D demonstration with uneven timestamps.
    fn wiggle(offset: [Real; 2], scale: Real) -> Demonstration {
        let m = 400;
        let times: Vec<Real> = (0..m)
            .map(|j| {
                let s = j as Real / (m - 1) as Real;
                3.0 * (s + 0.05 * (7.0 * s).sin())
            })
            .collect();
        let f = DMatrix::from_fn(2, m, |c, j| {
            let s = j as Real / (m - 1) as Real;
            let v = if c == 0 {
                s + 0.3 * (9.0 * s).sin() + 0.01 * (80.0 * s).sin()
            } else {
                (4.0 * s).cos() - s * s
            };
            offset[c] + scale * v
        });
        Demonstration::new("w", vec!["x".into(), "y".into()], times, f).unwrap()
    }

    #[test]
    fn features_are_invariant_under_translation() {
        let opts = FeatureOptions::default();
        let base = features(&wiggle([0.0, 0.0], 1.0), &opts).unwrap();
        let moved = features(&wiggle([1e3, -250.0], 1.0), &opts).unwrap();
        assert_eq!(base.names(), moved.names());
        for ((n, a), b) in base.names().iter().zip(base.values()).zip(moved.values()) {
            assert!((a - b).abs() < 1e-7 * (1.0 + a.abs()), "{n}: {a} vs {b}");
        }
        let samples = FeatureOptions {
            curvature_from: CurvatureSource::Samples,
            ..opts
        };
        let base = features(&wiggle([0.0, 0.0], 1.0), &samples).unwrap();
        let moved = features(&wiggle([1e3, -250.0], 1.0), &samples).unwrap();
        for ((n, a), b) in base.names().iter().zip(base.values()).zip(moved.values()) {
            assert!(
                (a - b).abs() < 1e-6 * (1.0 + a.abs()),
                "samples, {n}: {a} vs {b}"
            );
        }
    }

    #[test]
    fn scaling_shifts_log_curvature_by_minus_ln_s_and_keeps_higher_bins() {
        let opts = FeatureOptions::default();
        let s = 25.0;
        let base = features(&wiggle([0.0, 0.0], 1.0), &opts).unwrap();
        let big = features(&wiggle([0.0, 0.0], s), &opts).unwrap();
        for col in ["log_kappa_min", "log_kappa_max"] {
            let (a, b) = (base.get(col).unwrap(), big.get(col).unwrap());
            assert!((b - (a - s.ln())).abs() < 1e-6, "{col}: {a} → {b}");
        }
        for k in 1..DEFAULT_FFT_BINS {
            let col = format!("log_kappa_fft_{k}");
            let (a, b) = (base.get(&col).unwrap(), big.get(&col).unwrap());
            assert!((a - b).abs() < 1e-6, "{col}: {a} vs {b}");
        }
    }

    #[test]
    fn columns_are_named_and_one_dim_has_no_curvature() {
        let opts = FeatureOptions {
            deviation_len: 4,
            fft_bins: 2,
            ..FeatureOptions::default()
        };
        let fv = features(&wiggle([0.0, 0.0], 1.0), &opts).unwrap();
        let want = [
            "dev_x_0",
            "dev_x_1",
            "dev_x_2",
            "dev_x_3",
            "dev_y_0",
            "dev_y_1",
            "dev_y_2",
            "dev_y_3",
            "log_kappa_min",
            "log_kappa_max",
            "log_kappa_fft_0",
            "log_kappa_fft_1",
        ];
        assert_eq!(fv.names(), want);
        assert!(fv.values().iter().all(|v| v.is_finite()));
        // Pinned ends: the deviation is exactly 0 there.
        assert_eq!(fv.get("dev_x_0"), Some(0.0));
        assert_eq!(fv.get("dev_y_3"), Some(0.0));

        let one = wiggle([0.0, 0.0], 1.0).select_dims(&[1]).unwrap();
        let fv = features(&one, &opts).unwrap();
        assert_eq!(fv.names(), ["dev_y_0", "dev_y_1", "dev_y_2", "dev_y_3"]);
    }

    #[test]
    fn planes_add_one_set_per_pair_of_dims() {
        let m = 200;
        let f = DMatrix::from_fn(3, m, |c, j| {
            let a = 3.0 * j as Real / (m - 1) as Real;
            [a.cos(), a.sin(), 0.2 * a][c]
        });
        let opts = FeatureOptions {
            curvature_planes: true,
            ..FeatureOptions::default()
        };
        let fv = features(&demo("helix", f), &opts).unwrap();
        assert_eq!(fv.len(), 3 * 32 + 4 * (2 + 8));
        // The projection onto (d0, d1) is the unit circle; the helix itself is less curved,
        // κ = 1/(1 + 0.2²).
        let plane = fv.get("log_kappa_d0_d1_max").unwrap();
        assert!(plane.abs() < 2e-3, "plane d0–d1: {plane}");
        let full = fv.get("log_kappa_max").unwrap();
        assert!((full + 1.04f64.ln()).abs() < 2e-3, "helix: {full}");
        assert!(fv.get("log_kappa_d0_d2_min").is_some());
        assert!(fv.get("log_kappa_d1_d2_fft_7").is_some());
    }

    #[test]
    fn straight_line_and_rest_hit_the_documented_floor() {
        // A straight line: κ = 0 → ln(1/(100ℓ)), ℓ the bounding-box diagonal (here 5).
        let f = DMatrix::from_fn(2, 50, |c, j| [3.0, 4.0][c] * j as Real / 49.0);
        let fv = features(&demo("line", f), &FeatureOptions::default()).unwrap();
        let floor = (1.0 / (KAPPA_RANGE * 5.0)).ln();
        assert!((fv.get("log_kappa_max").unwrap() - floor).abs() < 1e-9);
        // A demonstration that never moves: every feature finite.
        let still = DMatrix::from_element(2, 30, 7.0);
        let fv = features(&demo("still", still), &FeatureOptions::default()).unwrap();
        assert!(fv.values().iter().all(|v| v.is_finite()), "{fv:?}");
        assert!((fv.get("log_kappa_min").unwrap() + KAPPA_RANGE.ln()).abs() < 1e-9);
    }

    #[test]
    fn bad_options_and_mismatched_rows_are_typed_errors() {
        let d = wiggle([0.0, 0.0], 1.0);
        for opts in [
            FeatureOptions {
                deviation_len: 1,
                ..FeatureOptions::default()
            },
            FeatureOptions {
                curvature_len: 3,
                ..FeatureOptions::default()
            },
            FeatureOptions {
                fft_bins: 0,
                ..FeatureOptions::default()
            },
            FeatureOptions {
                fft_bins: 34,
                ..FeatureOptions::default()
            },
        ] {
            assert!(
                matches!(features(&d, &opts), Err(CoreError::InvalidOption { .. })),
                "{opts:?}"
            );
        }
        let a = features(&d, &FeatureOptions::default()).unwrap();
        let b = features(&d.select_dims(&[0]).unwrap(), &FeatureOptions::default()).unwrap();
        assert!(matches!(
            feature_matrix(&[a.clone(), b]),
            Err(CoreError::SizeMismatch { .. })
        ));
        let mut renamed = d.clone();
        renamed = Demonstration::new(
            renamed.name().to_string(),
            vec!["x".into(), "z".into()],
            renamed.times_secs().to_vec(),
            renamed.positions().clone(),
        )
        .unwrap();
        let c = features(&renamed, &FeatureOptions::default()).unwrap();
        assert!(matches!(
            feature_matrix(&[a.clone(), c]),
            Err(CoreError::FeatureColumnsDiffer {
                row: 1,
                column: 32,
                ..
            })
        ));
        let m = feature_matrix(&[a.clone(), a]).unwrap();
        assert_eq!(m.shape(), (2, 74));
    }

    /// The path (s, sin 3s + s²/2), s ∈ [0, 2], traversed with timing s(τ) on τ ∈ [0, 1].
    fn path_with_timing(timing: impl Fn(Real) -> Real) -> Demonstration {
        let m = 500;
        let f = DMatrix::from_fn(2, m, |c, j| {
            let s = 2.0 * timing(j as Real / (m - 1) as Real);
            if c == 0 {
                s
            } else {
                (3.0 * s).sin() + 0.5 * s * s
            }
        });
        demo("path", f)
    }

    #[test]
    fn arc_length_spacing_makes_curvature_features_independent_of_timing() {
        let even = path_with_timing(|u| u);
        // Slow start, fast end (speed never 0).
        let uneven = path_with_timing(|u| 0.3 * u + 0.7 * u * u);
        let curvature_cols = |fv: &FeatureVector| -> Vec<(String, Real)> {
            fv.names()
                .iter()
                .zip(fv.values())
                .filter(|(n, _)| n.starts_with("log_kappa"))
                .map(|(n, &v)| (n.clone(), v))
                .collect()
        };
        let largest_change = |opts: &FeatureOptions| {
            let a = curvature_cols(&features(&even, opts).unwrap());
            let b = curvature_cols(&features(&uneven, opts).unwrap());
            a.iter()
                .zip(&b)
                .map(|((_, x), (_, y))| (x - y).abs())
                .fold(0.0, Real::max)
        };
        let by_arc = largest_change(&FeatureOptions::default());
        assert!(
            by_arc < 1e-4,
            "arc length: curvature features moved by {by_arc}"
        );
        let by_time = largest_change(&FeatureOptions {
            curvature_along: CurvatureSpacing::Time,
            ..FeatureOptions::default()
        });
        assert!(
            by_time > 0.05,
            "time: curvature features moved by only {by_time}"
        );
    }

    #[test]
    fn groups_choose_the_columns() {
        let d = wiggle([0.0, 0.0], 1.0);
        let only = |groups: &[FeatureGroup]| FeatureOptions {
            groups: FeatureGroups::only(groups),
            ..FeatureOptions::default()
        };
        let all = features(&d, &FeatureOptions::default()).unwrap();
        let spectrum = features(&d, &only(&[FeatureGroup::KappaSpectrum])).unwrap();
        assert_eq!(spectrum.len(), DEFAULT_FFT_BINS);
        assert!(
            spectrum
                .groups()
                .iter()
                .all(|&g| g == FeatureGroup::KappaSpectrum)
        );
        for (n, v) in spectrum.names().iter().zip(spectrum.values()) {
            assert_eq!(all.get(n), Some(*v), "{n}");
        }
        let range = features(&d, &only(&[FeatureGroup::KappaRange])).unwrap();
        assert_eq!(range.names(), ["log_kappa_min", "log_kappa_max"]);
        let groups = all.groups();
        assert_eq!(groups.len(), all.len());
        assert!(groups[..64].iter().all(|&g| g == FeatureGroup::Deviation));
        assert_eq!(groups[64], FeatureGroup::KappaRange);
        assert_eq!(groups[66], FeatureGroup::KappaSpectrum);

        let one = d.select_dims(&[0]).unwrap();
        assert_eq!(
            features(&one, &only(&[FeatureGroup::KappaSpectrum])),
            Err(CoreError::CurvatureNeedsTwoDims(1))
        );
        assert!(matches!(
            features(&d, &only(&[])),
            Err(CoreError::InvalidOption { .. })
        ));
        // Finite differences need three samples.
        let two = demo("two", DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 1.0]));
        let enc = encode(&two, &Basis::bernstein(1).unwrap(), Endpoints::Pinned).unwrap();
        let samples = FeatureOptions {
            curvature_from: CurvatureSource::Samples,
            ..FeatureOptions::default()
        };
        assert!(matches!(
            features_of_encoding(&two, &enc, &samples),
            Err(CoreError::InvalidOption { .. })
        ));
        assert!(features_of_encoding(&two, &enc, &FeatureOptions::default()).is_ok());
    }

    #[test]
    fn resampling_is_linear_and_keeps_the_ends() {
        let t = [0.0, 0.1, 0.5, 1.0];
        let y = [2.0, 3.0, -1.0, 5.0];
        let r = resample_linear(&t, &y, 11).unwrap();
        assert_eq!(r[0], 2.0);
        assert_eq!(r[10], 5.0);
        assert!((r[1] - 3.0).abs() < 1e-15);
        assert!((r[3] - 1.0).abs() < 1e-12, "{r:?}");
        assert!((r[7] - 1.4).abs() < 1e-12, "{r:?}");
    }
}
