//! The coarse grid's fits, shared by demonstrations on one time grid.
//!
//! Every evaluation of the grid (its points and the midpoints of its cells) runs on the
//! subsample at a δ that does not depend on the data: the design A(δ) is the same for every
//! demonstration sampled at the same normalised times, as a dataset's demonstrations often are
//! (LASA's 210 all are). [`SharedGrid`] factors each such design once, A_inᵀ = Q·R by
//! Householder QR (no normal equations), and keeps the slope's weights; a demonstration's
//! evaluation there is then a projection onto Q's columns, O(m·n·d) instead of the fit's
//! O(m·n²)-class work and the basis' `exp`s. The projection is the same least-squares optimum,
//! so values and slopes agree with [`Encoder::l2_error_and_slope`] to rounding, amplified by
//! the design's conditioning where it is poor (`tests::shared_probes_match_the_encoder`), and
//! the search takes the same steps.
//!
//! A design whose QR finds a column close to dependent (|R_cc| ≤ 1e-11 of the largest, a
//! hundred times the Householder rank rule's 1e-13) is not shared: there the rank rule may
//! decide, so those points are fitted per demonstration by the encoder. So is a demonstration whose
//! data are so large or small that their squares leave the normal range.
//!
//! [`Encoder::l2_error_and_slope`]: crate::encode::Encoder::l2_error_and_slope

use std::sync::OnceLock;

use nalgebra::DMatrix;

use super::settings::{DeltaSearch, log_grid, subsample_indices};
use crate::basis::Basis;
use crate::linalg::{dot, lane_sum8};
use crate::solver::NEGLIGIBLE;
use crate::{Real, Result};

/// Normalised times this close are one time grid: the same sampling, normalised with
/// different rounding (LASA's 210 demonstrations differ from each other by up to 3.3e-16, 1.5
/// ulps of 1). Moving a sample by this changes the subsample's basis values by at most
/// |∂z/∂t|·2e-15 ≤ (n + δ)·2e-15 relative, far below what ranks the grid's basins.
pub const SAME_TIME: Real = 2e-15;

/// The grid's subsample designs for one order, time grid and search setting, factored on
/// first use (thread-safe: demonstrations may be searched in parallel).
///
/// ```
/// # use vap_core::delta::{AutoDelta, DeltaSearch, SharedGrid};
/// # use vap_core::encode::{Encoder, Endpoints};
/// # use nalgebra::DMatrix;
/// let t: Vec<f64> = (0..1000).map(|j| j as f64 / 999.0).collect();
/// let opts = DeltaSearch::default();
/// let shared = SharedGrid::new(12, &t, &opts).expect("a subsample and slopes");
/// for k in 1..4 {
///     let f = DMatrix::from_fn(2, 1000, |c, j| ((c + k) as f64 * t[j]).sin() + (t[j] - 0.4).abs());
///     let alone = AutoDelta::new(12).settings(opts).search(&mut Encoder::new(), &t, &f)?;
///     let with = AutoDelta::new(12).settings(opts).shared(Some(&shared)).search(&mut Encoder::new(), &t, &f)?;
///     assert!((with.l2 - alone.l2).abs() <= 1e-9 * alone.l2);
/// }
/// # Ok::<(), vap_core::CoreError>(())
/// ```
#[derive(Debug)]
pub struct SharedGrid {
    order: usize,
    opts: DeltaSearch,
    t_norm: Vec<Real>,
    /// The subsample: its samples' indices and times.
    idx: Vec<usize>,
    ts: Vec<Real>,
    /// The grid's points and its cells' midpoints, sorted by x = log₁₀δ.
    slots: Vec<Slot>,
}

#[derive(Debug)]
struct Slot {
    x: Real,
    fit: OnceLock<Option<SharedFit>>,
}

/// One δ's subsample design, factored.
#[derive(Debug)]
struct SharedFit {
    delta: Real,
    /// ms × k, orthonormal, spanning the inner columns A_inᵀ = Q·R.
    q: DMatrix<Real>,
    /// k × k, upper triangular.
    r: DMatrix<Real>,
    /// The sink's column a_n.
    sink: Vec<Real>,
    /// ms × n: column i − 1 is z_i ⊙ (t − i/n)², i = 1…n (the source's shifted point is 0).
    w: DMatrix<Real>,
    /// G = Σ_{i=0…n} z_i ⊙ (t − i/n)².
    g: Vec<Real>,
}

impl SharedGrid {
    /// The shared grid for a search with `opts` at this order on `t_norm`; `None` when that
    /// search would not use it (no subsample, or the values-only Brent search).
    pub fn new(order: usize, t_norm: &[Real], opts: &DeltaSearch) -> Option<Self> {
        // (n = 1 has no inner points to fit.)
        if !opts.slopes || order < 2 {
            return None;
        }
        let idx = subsample_indices(order, t_norm.len(), opts)?;
        let ts = idx.iter().map(|&j| t_norm[j]).collect();
        let (_, _, xs) = log_grid(opts);
        let mut slots = Vec::with_capacity(2 * xs.len());
        for (c, &x) in xs.iter().enumerate() {
            slots.push(Slot::new(x));
            if let Some(&next) = xs.get(c + 1) {
                // The midpoint exactly as the search computes it.
                slots.push(Slot::new(0.5 * (x + next)));
            }
        }
        Some(Self {
            order,
            opts: *opts,
            t_norm: t_norm.to_vec(),
            idx,
            ts,
            slots,
        })
    }

    /// Whether this grid serves a search with these settings on these times: the same
    /// order, settings and number of samples, and every normalised time within
    /// [`SAME_TIME`] of the grid's.
    pub fn serves(&self, order: usize, t_norm: &[Real], opts: &DeltaSearch) -> bool {
        order == self.order
            && *opts == self.opts
            && t_norm.len() == self.t_norm.len()
            && t_norm
                .iter()
                .zip(&self.t_norm)
                .all(|(a, b)| (a - b).abs() <= SAME_TIME)
    }

    /// ‖E‖ and d‖E‖/d log₁₀δ of the subsample's pinned fit at x, from the shared design, for
    /// the shifted subsample `s` (ms × d, column c = F_c − σ_c), or from `pre` (per slot, see
    /// [`SharedGrid::grid_probes`]) where that has it; `None` where x is not a grid slot, its
    /// design is not shared, or the data's scale needs the encoder's care.
    pub(super) fn probe(
        &self,
        x: Real,
        s: &DMatrix<Real>,
        work: &mut Vec<Real>,
        pre: Option<&[Option<(Real, Real)>]>,
    ) -> Option<(Real, Real)> {
        let i = self
            .slots
            .binary_search_by(|slot| slot.x.total_cmp(&x))
            .ok()?;
        if let Some(found) = pre.and_then(|p| p.get(i).copied().flatten()) {
            return Some(found);
        }
        self.fit(i)?.probe(s, work)
    }

    /// Slot i's design, factored on first use; `None` when it is not shared.
    fn fit(&self, i: usize) -> Option<&SharedFit> {
        let slot = self.slots.get(i)?;
        slot.fit
            .get_or_init(|| {
                SharedFit::build(self.order, slot.x, &self.ts)
                    .ok()
                    .flatten()
            })
            .as_ref()
    }

    /// The subsample of `f` (d × m, on this grid's times) shifted by its source: ms × d, what
    /// [`SharedGrid::probe`] takes.
    pub(super) fn shifted_subsample(&self, f: &DMatrix<Real>) -> DMatrix<Real> {
        DMatrix::from_fn(self.idx.len(), f.nrows(), |j, c| {
            f[(c, self.idx[j])] - f[(c, 0)]
        })
    }

    /// The grid points' probes (not the cells' midpoints, which only some searches need) for
    /// many shifted subsamples, one slot at a time: each design is read once for all of them
    /// instead of once per demonstration (the grid's designs together outgrow L2: at n = 20
    /// on 200 samples, 35 × 67 KB). Per subsample, per slot.
    pub(super) fn grid_probes(
        &self,
        subs: &[Option<DMatrix<Real>>],
    ) -> Vec<Vec<Option<(Real, Real)>>> {
        let mut out = vec![vec![None; self.slots.len()]; subs.len()];
        let mut work = Vec::new();
        // Grid points and midpoints alternate; the grid's are the even slots.
        for i in (0..self.slots.len()).step_by(2) {
            let Some(fit) = self.fit(i) else {
                continue;
            };
            for (row, s) in out.iter_mut().zip(subs) {
                if let Some(s) = s {
                    row[i] = fit.probe(s, &mut work);
                }
            }
        }
        out
    }
}

impl Slot {
    fn new(x: Real) -> Self {
        Self {
            x,
            fit: OnceLock::new(),
        }
    }
}

impl SharedFit {
    /// Factors the design at δ = 10^x; `Ok(None)` when a column is close to dependent.
    fn build(order: usize, x: Real, ts: &[Real]) -> Result<Option<Self>> {
        let delta = Real::powf(10.0, x);
        let n = order;
        let k = n - 1;
        let ms = ts.len();
        let cols = Basis::nbernstein(n, delta)?.columns(ts)?;
        let design = DMatrix::from_fn(ms, k, |j, i| {
            let v = cols[(j, i + 1)];
            if v < NEGLIGIBLE { 0.0 } else { v }
        });
        let qr = design.qr();
        let r = qr.r();
        let mut largest: Real = 0.0;
        for c in 0..k {
            let d = r[(c, c)].abs();
            largest = largest.max(d);
            // (NaN fails too.)
            if d.is_nan() || d <= 1e-11 * largest {
                return Ok(None);
            }
        }
        let q = qr.q();
        let sink = cols.column(n).iter().copied().collect();
        let mut g = vec![0.0; ms];
        let mut w = DMatrix::zeros(ms, n);
        for i in 0..=n {
            let c = i as Real / n as Real;
            for (j, g) in g.iter_mut().enumerate() {
                let v = cols[(j, i)] * (ts[j] - c) * (ts[j] - c);
                *g += v;
                if i > 0 {
                    w[(j, i - 1)] = v;
                }
            }
        }
        Ok(Some(Self {
            delta,
            q,
            r,
            sink,
            w,
            g,
        }))
    }

    /// See [`SharedGrid::probe`].
    fn probe(&self, s: &DMatrix<Real>, work: &mut Vec<Real>) -> Option<(Real, Real)> {
        probe_fit(self, s, work)
    }

    /// One dim at a time: γ = Qᵀb with b = S_c − (ζ_c − σ_c)·a_n, E = b − Q·γ, the inner
    /// points x = R⁻¹γ, then the encoder's slope formula, Σ_i P_ci⟨z_i(t − i/n)², E⟩ −
    /// ⟨G ⊙ (S − E), E⟩ (see `Encoder::l2_slope_with_points`), with the columns z_i(t − i/n)²
    /// kept. (Expanding (t − i/n)² to read only Q instead, and dropping the terms that
    /// vanish since E ⊥ Q, is faster but leaves 1e-4 of rounding in the slope near a minimum
    /// at δ ≈ 100, where it is small, against 1e-7 this way; docs/performance.md, "Shared
    /// grid".)
    #[inline(always)]
    fn probe_lanes(&self, s: &DMatrix<Real>, work: &mut Vec<Real>) -> Option<(Real, Real)> {
        let ms = s.nrows();
        let k = self.q.ncols();
        let n = k + 1;
        if ms != self.sink.len() {
            return None;
        }
        work.clear();
        work.resize(ms + 2 * k, 0.0);
        let (e, rest) = work.split_at_mut(ms);
        let (gamma, x) = rest.split_at_mut(k);
        let (q, w, r) = (self.q.as_slice(), self.w.as_slice(), &self.r);
        let mut e_sq = 0.0;
        let mut d_sq = 0.0;
        for sc in s.as_slice().chunks_exact(ms) {
            let z = sc[ms - 1];
            for ((e, &v), &a) in e.iter_mut().zip(sc).zip(&self.sink) {
                *e = v - z * a;
            }
            if !SAFE_SQ.contains(&dot(e, e)) {
                return None;
            }
            for (g, qi) in gamma.iter_mut().zip(q.chunks_exact(ms)) {
                *g = dot(qi, e);
            }
            for (qi, &g) in q.chunks_exact(ms).zip(gamma.iter()) {
                for (e, &q) in e.iter_mut().zip(qi) {
                    *e -= g * q;
                }
            }
            // R·x = γ.
            for i in (0..k).rev() {
                let mut v = gamma[i];
                for l in i + 1..k {
                    v -= r[(i, l)] * x[l];
                }
                x[i] = v / r[(i, i)];
            }
            for (i, wi) in w.chunks_exact(ms).enumerate() {
                let p = if i + 1 < n { x[i] } else { z };
                d_sq += p * dot(wi, e);
            }
            let (sq, gterm) = finish(&self.g, sc, e);
            e_sq += sq;
            d_sq -= gterm;
        }
        let l2 = e_sq.max(0.0).sqrt();
        let slope = if l2 > 0.0 {
            d_sq * self.delta * std::f64::consts::LN_10 / (2.0 * l2)
        } else {
            0.0
        };
        l2.is_finite()
            .then_some((l2, if slope.is_finite() { slope } else { 0.0 }))
    }
}

/// Sums of squares in this range are safe from overflow and underflow in the probe.
const SAFE_SQ: std::ops::Range<Real> = 1e-280..1e280;

/// One dim's (‖E‖², ⟨G ⊙ (S − E), E⟩), S − E the fitted curve; eight lanes each.
#[inline(always)]
fn finish(g: &[Real], s: &[Real], e: &[Real]) -> (Real, Real) {
    const L: usize = 8;
    let m = g.len();
    let (s, e) = (&s[..m], &e[..m]);
    let (mut sq, mut gt) = ([0.0; L], [0.0; L]);
    let mut j = 0;
    while j + L <= m {
        for l in 0..L {
            let ej = e[j + l];
            sq[l] += ej * ej;
        }
        for l in 0..L {
            let ej = e[j + l];
            gt[l] += g[j + l] * (s[j + l] - ej) * ej;
        }
        j += L;
    }
    let (mut a, mut b) = (lane_sum8(sq), lane_sum8(gt));
    for i in m / L * L..m {
        let ej = e[i];
        a += ej * ej;
        b += g[i] * (s[i] - ej) * ej;
    }
    (a, b)
}

crate::simd::avx2_dispatch! {
    /// [`SharedFit::probe`], compiled for AVX2 where the CPU has it.
    fn probe_fit(fit: &SharedFit, s: &DMatrix<Real>, work: &mut Vec<Real>) -> Option<(Real, Real)> =
        SharedFit::probe_lanes
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::delta::{AutoDelta, subsample};
    use crate::encode::{Encoder, Endpoints};

    fn curves(m: usize) -> (Vec<Real>, Vec<DMatrix<Real>>) {
        let t: Vec<Real> = (0..m).map(|j| j as Real / (m - 1) as Real).collect();
        let wave = |c: usize, j: usize, k: usize| {
            let x = t[j];
            ((k + 1) as Real * 3.0 * x + c as Real).sin() + 0.3 * (x - 0.5).abs().powf(1.5)
        };
        let noise = |j: usize| ((j * 7919 % 1009) as Real / 1009.0 - 0.5) * 1e-3;
        let fs = vec![
            DMatrix::from_fn(2, m, |c, j| wave(c, j, 0)),
            DMatrix::from_fn(2, m, |c, j| wave(c, j, 2) + noise(j)),
            DMatrix::from_fn(1, m, |_, j| (t[j] - 0.3).abs()),
            DMatrix::from_fn(3, m, |c, j| 1e3 * wave(c, j, 1) - 40.0),
        ];
        (t, fs)
    }

    #[test]
    fn shared_probes_match_the_encoder() {
        let opts = DeltaSearch::default();
        let (t, fs) = curves(1000);
        for order in [2, 5, 12, 20, 30] {
            let grid = SharedGrid::new(order, &t, &opts).expect("shared grid");
            let mut work = Vec::new();
            for (k, f) in fs.iter().enumerate() {
                let (ts, sub) = subsample(order, &t, f, &opts).expect("a subsample");
                let shifted =
                    DMatrix::from_fn(sub.ncols(), sub.nrows(), |j, c| sub[(c, j)] - sub[(c, 0)]);
                let mut served = 0;
                for slot in &grid.slots {
                    let delta = Real::powf(10.0, slot.x);
                    let basis = Basis::nbernstein(order, delta).expect("basis");
                    let (e, s) = Encoder::new()
                        .l2_error_and_slope(&basis, &ts, &sub)
                        .expect("encoder");
                    let Some((pe, ps)) = grid.probe(slot.x, &shifted, &mut work, None) else {
                        continue;
                    };
                    served += 1;
                    // Both fits are least-squares optima; they differ by the design's
                    // conditioning (near δ → 0 at n = 30, Householder, Krylov and this probe
                    // are 6e-10, 2e-10 and 5e-9 from an SVD solution).
                    assert!(
                        (pe - e).abs() <= 2e-8 * e + 1e-12,
                        "n = {order}, demo {k}, δ = {delta:e}: ‖E‖ {pe} against {e}"
                    );
                    // The slope is a small difference of larger terms: where the design is
                    // ill-conditioned (n = 30, δ ≈ 3) the encoder's and this one part from each
                    // other, and from finite differences, by up to 4e-5.
                    let scale = e.abs().max(1e-9) + 1e-7 * s.abs();
                    assert!(
                        (ps - s).abs() <= 1e-5 * scale.max(s.abs()),
                        "n = {order}, demo {k}, δ = {delta:e}: slope {ps} against {s}"
                    );
                }
                assert!(
                    served >= grid.slots.len() / 2,
                    "n = {order}, demo {k}: only {served} of {} slots shared",
                    grid.slots.len()
                );
            }
        }
    }

    /// The probe's AVX2 copy gives the plain copy's ‖E‖ and slope to the bit, at every shared
    /// slot, in 1 to 3 dims, on subsamples whose length is no multiple of the lanes: the
    /// dispatching `probe` runs the AVX2 copy on a CPU that has it (on one without, the plain
    /// copy, and the equality is trivial there).
    #[test]
    fn probe_avx2_copy_gives_the_same_bits() {
        let opts = DeltaSearch::default();
        let bits = |p: Option<(Real, Real)>| p.map(|(e, s)| (e.to_bits(), s.to_bits()));
        for (order, m) in [(2, 1000), (7, 997), (20, 1000), (30, 1001)] {
            let (t, fs) = curves(m);
            let grid = SharedGrid::new(order, &t, &opts).expect("shared grid");
            let subs: Vec<_> = fs.iter().map(|f| grid.shifted_subsample(f)).collect();
            let (mut w_plain, mut w_other) = (Vec::new(), Vec::new());
            let mut compared = 0;
            for i in 0..grid.slots.len() {
                let Some(fit) = grid.fit(i) else { continue };
                for (k, s) in subs.iter().enumerate() {
                    let plain = fit.probe_lanes(s, &mut w_plain);
                    let context = format!("n = {order}, m = {m}, slot {i}, demo {k}");
                    assert_eq!(bits(plain), bits(fit.probe(s, &mut w_other)), "{context}");
                    compared += usize::from(plain.is_some());
                }
            }
            assert!(
                compared >= grid.slots.len(),
                "n = {order}, m = {m}: only {compared} probes compared"
            );
        }
    }

    #[test]
    fn shared_search_finds_what_the_search_alone_finds() {
        let opts = DeltaSearch::default();
        let (t, fs) = curves(1000);
        for order in [8, 20] {
            let grid = SharedGrid::new(order, &t, &opts).expect("shared grid");
            for (k, f) in fs.iter().enumerate() {
                let alone = AutoDelta::new(order)
                    .settings(opts)
                    .search(&mut Encoder::new(), &t, f)
                    .expect("search");
                let with = AutoDelta::new(order)
                    .settings(opts)
                    .shared(Some(&grid))
                    .search(&mut Encoder::new(), &t, f)
                    .expect("shared search");
                assert!(
                    (with.l2 - alone.l2).abs() <= 1e-9 * alone.l2,
                    "n = {order}, demo {k}: l2 {} against {}",
                    with.l2,
                    alone.l2
                );
                assert!(
                    (with.delta.log10() - alone.delta.log10()).abs() <= 1e-4,
                    "n = {order}, demo {k}: δ {} against {}",
                    with.delta,
                    alone.delta
                );
                assert_eq!(with.evaluated.len(), alone.evaluated.len());
                assert_eq!(with.coarse.len(), alone.coarse.len());
            }
        }
    }

    #[test]
    fn a_batch_encodes_as_each_demonstration_alone() {
        use crate::Demonstration;
        use crate::delta::encode_auto;
        let (_, fs) = curves(1000);
        let mut demos: Vec<Demonstration> = fs
            .iter()
            .map(|f| {
                let dims = (0..f.nrows()).map(|c| format!("x{c}")).collect();
                Demonstration::uniform("case", dims, 3.0, f.clone()).expect("demo")
            })
            .collect();
        // One on another time grid: searched alone, to the bit.
        let (_, short) = curves(700);
        demos.push(
            Demonstration::uniform("short", vec!["a".into(), "b".into()], 3.0, short[1].clone())
                .expect("demo"),
        );
        for endpoints in [Endpoints::Pinned, Endpoints::Paper] {
            let batch = AutoDelta::new(15).endpoints(endpoints).encode_all(&demos);
            assert_eq!(batch.len(), demos.len());
            for (k, (demo, got)) in demos.iter().zip(batch).enumerate() {
                let (enc, found) = got.expect("batch");
                let (enc0, found0) = encode_auto(demo, 15, endpoints).expect("alone");
                if endpoints == Endpoints::Paper || k + 1 == demos.len() {
                    assert_eq!(found, found0, "{endpoints:?}, demo {k}");
                    assert_eq!(enc.points(), enc0.points(), "{endpoints:?}, demo {k}");
                    continue;
                }
                assert!(
                    (found.l2 - found0.l2).abs() <= 1e-9 * found0.l2,
                    "demo {k}: l2 {} against {}",
                    found.l2,
                    found0.l2
                );
                assert!((found.delta.log10() - found0.delta.log10()).abs() <= 1e-4);
                assert!(
                    (enc.error().l2 - enc0.error().l2).abs() <= 1e-9 * enc0.error().l2,
                    "demo {k}"
                );
            }
        }
        assert!(AutoDelta::new(15).encode_all(&[]).is_empty());
    }

    #[test]
    fn another_grid_order_or_setting_is_not_served() {
        let opts = DeltaSearch::default();
        let (t, fs) = curves(1000);
        let grid = SharedGrid::new(12, &t, &opts).expect("shared grid");
        assert!(grid.serves(12, &t, &opts));
        // Rounding of the same sampling is one grid; a shifted sample is not.
        let mut rounded = t.clone();
        rounded[500] = Real::from_bits(rounded[500].to_bits() + 1);
        assert!(grid.serves(12, &rounded, &opts));
        let mut moved = t.clone();
        moved[500] += 1e-9;
        assert!(!grid.serves(12, &moved, &opts));
        assert!(!grid.serves(13, &t, &opts));
        assert!(!grid.serves(12, &t[..999], &opts));
        let other = DeltaSearch { grid: 17, ..opts };
        assert!(!grid.serves(12, &t, &other));
        // Not served, the search is the search alone, to the bit.
        let f = &fs[0];
        let alone = AutoDelta::new(12)
            .settings(opts)
            .search(&mut Encoder::new(), &moved, f)
            .expect("search");
        let with = AutoDelta::new(12)
            .settings(opts)
            .shared(Some(&grid))
            .search(&mut Encoder::new(), &moved, f)
            .expect("search");
        assert_eq!(alone, with);
        // No subsample (short data) or no slopes: no shared grid at all.
        assert!(SharedGrid::new(12, &t[..200], &opts).is_none());
        let brent = DeltaSearch {
            slopes: false,
            ..opts
        };
        assert!(SharedGrid::new(12, &t, &brent).is_none());
    }

    #[test]
    fn extreme_scales_agree_or_fall_back() {
        let opts = DeltaSearch::default();
        let (t, fs) = curves(1000);
        let grid = SharedGrid::new(10, &t, &opts).expect("shared grid");
        for scale in [1e-160, 1e-100, 1e100, 1e160] {
            let f = &fs[0] * scale;
            let alone = AutoDelta::new(10)
                .settings(opts)
                .search(&mut Encoder::new(), &t, &f)
                .expect("search");
            let with = AutoDelta::new(10)
                .settings(opts)
                .shared(Some(&grid))
                .search(&mut Encoder::new(), &t, &f)
                .expect("shared search");
            if !(1e-150..1e150).contains(&scale) {
                // Squares out of range: the probe declines, the encoder decides (its l2 there
                // is 0 or ∞, as in the search alone).
                assert_eq!(with, alone, "scale {scale:e}");
                continue;
            }
            assert!(
                (with.l2 - alone.l2).abs() <= 1e-9 * alone.l2,
                "scale {scale:e}: l2 {} against {}",
                with.l2,
                alone.l2
            );
        }
    }
}
