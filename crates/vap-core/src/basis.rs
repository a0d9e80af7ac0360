//! Bases ("attention dynamics") on normalised time t ∈ [0, 1] (docs/method.md §2).
//!
//! All three bases are evaluated sample by sample into an m × (n+1) matrix whose column i holds
//! a_i(t_j) — the transpose of the paper's A. Columns are contiguous in memory, which is what
//! the least-squares solver wants.
//!
//! # N-Bernstein in log space
//!
//! With g_i(t) = exp(−δ(t − i/n)²/2) and b_i(t) = C(n,i)(1−t)^{n−i}t^i, every factor common to
//! all i cancels in z_i = g_i b_i / Σ_j g_j b_j. What is left is a softmax over i:
//!
//! z_i(t) = exp(κ_i + i·ℓ(t)) / Σ_j exp(κ_j + j·ℓ(t)),
//! κ_i = ln C(n,i) − δ(i/n)²/2,  ℓ(t) = ln t − ln(1−t) + δt/n.
//!
//! The derivatives in ℓ are moments of the softmax:
//! ∂z_i/∂ℓ = z_i(i − ī), ∂²z_i/∂ℓ² = z_i((i − ī)² − V) with ī = Σ j z_j and V = Σ (j − ī)² z_j.
//! The chain rule with ℓ′ = 1/(t(1−t)) + δ/n and ℓ″ = (2t − 1)/(t²(1−t)²) gives d/dt. At the
//! ends (t = 0, 1) ℓ is infinite and the limits come from the expansion in q = e^ℓ (see
//! [`endpoint_derivatives`]). δ = 0 is the Bernstein basis, evaluated by the same code.
//!
//! # Fast evaluation: a walk over ratios
//!
//! Consecutive values have the ratio z_{i+1}/z_i = exp(a_i + ℓ) with
//! a_i = κ_{i+1} − κ_i = ln((n−i)/(i+1)) − δ(2i+1)/(2n²), decreasing in i (the exponent is concave
//! in i). With a per-basis shift ℓ₀ = −(a₀ + a_{n−1})/2 the ratio factors into
//! E_i = exp(a_i + ℓ₀), precomputed once per basis, and q = exp(ℓ − ℓ₀) = t/(1−t)·exp(δt/n − ℓ₀),
//! one `exp` per sample. The largest value sits at the first i with E_i·q < 1; from there the
//! walk multiplies outwards (z_{i+1} = z_i·E_i·q, z_{i−1} = z_i/(E_{i−1}·q)), every ratio ≤ 1 so
//! nothing overflows, and stops once a value falls below 1e-300 of the maximum: the rest are
//! set to 0 (their true values are smaller still, by concavity, and change no sum in f64).
//! The rounding error grows by a few ulp per step, far below 1e-13 for n ≤ 200 (tested against
//! the direct formula). The walk needs |a_i + ℓ₀| ≤ 700 for every i (δ ≲ 1400·n) and a normal q.
//! A sample within ~1e-300 of an end falls back to the direct log-sum-exp, written in the
//! Gaussian-centred form s_i = ln C(n,i) + i·(ln t − ln(1−t)) − δ(i/n − t)²/2
//! (= κ_i + iℓ − δt²/2), whose exponents stay small near the maximum even at δ = 1e6 (κ_i + iℓ
//! would cancel terms of size 1e6).
//!
//! # Large δ: a walk from each sample's own top
//!
//! Past δ ≈ 1400·n the factors E_i no longer fit in f64, but the walk does not need them: the
//! ratio z_{i+1}/z_i = e^{g_i} with g_i = ln((n−i)/(i+1)) + ln(t/(1−t)) + (δ/n)(t − (i + ½)/n)
//! (= a_i + ℓ, the δ terms grouped so that they do not cancel) is found at the sample's top
//! (the first i with g_i < 0) with one `exp`, and the next ones follow from
//! e^{g_{i+1}} = e^{g_i}·D_i, D_i = e^{g_{i+1} − g_i} = (n−i−1)(i+1)/((i+2)(n−i))·e^{−δ/n²}, one
//! constant per basis; downwards e^{−g_{top−1}} = D_{top−1}/e^{g_top}. Every factor is below 1
//! in its direction, so nothing overflows, and a D_i that underflows only ends the walk where
//! the values are negligible anyway. This costs one `exp` and a logarithm per sample instead
//! of one `exp` per function, which is why it replaces the direct formula there
//! (docs/performance.md, "Banded", item 2).
//!
//! On a sorted grid (every demonstration's, every decoding grid) the walk runs for all
//! samples at once, a column at a time ([`Basis::sweep`]): each step is then a loop over
//! contiguous samples that vectorises, and the matrix is written column by column instead of
//! a strided row per sample, which is faster than the per-sample walk (docs/performance.md,
//! "Slopes + Krylov", item 2); its values equal the per-sample walk's to 64 ulp (tested).

use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

use crate::{CoreError, Real, Result};

/// The largest order the core accepts. Values stay finite far beyond it; the limit bounds memory.
pub const MAX_ORDER: usize = 1000;

/// Which basis, with its parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum BasisKind {
    /// Bernstein polynomials b_i(t) = C(n,i)(1−t)^{n−i}t^i (eq. 5).
    Bernstein,
    /// The paper's N-Bernstein basis (eq. 6) with Gaussian precision δ = 1/σ².
    #[serde(rename = "nbernstein")]
    NBernstein {
        /// δ > 0; δ → 0 gives Bernstein.
        delta: Real,
    },
    /// Monomials t^i (for the manipulability comparison only).
    Power,
}

impl BasisKind {
    /// The δ of an N-Bernstein basis, `None` for the others.
    pub fn delta(&self) -> Option<Real> {
        match self {
            Self::NBernstein { delta } => Some(*delta),
            Self::Bernstein | Self::Power => None,
        }
    }

    /// The name used in files and on the command line.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Bernstein => "bernstein",
            Self::NBernstein { .. } => "nbernstein",
            Self::Power => "power",
        }
    }
}

/// A basis of order n (n+1 functions), checked on construction.
#[derive(Debug, Clone, PartialEq)]
pub struct Basis {
    kind: BasisKind,
    order: usize,
    /// κ_i = ln C(n,i) − δ(i/n)²/2 for the Bernstein family; unused for the power basis.
    log_weights: Vec<Real>,
    /// ln C(n,i) (the direct formula).
    log_binom: Vec<Real>,
    /// E_i = exp(a_i + ℓ₀), i = 0…n−1 (the ratio walk); empty when the walk is not usable.
    ratio: Vec<Real>,
    /// 1/E_i.
    ratio_inv: Vec<Real>,
    /// The shift ℓ₀ of the walk.
    ell0: Real,
    /// ln E_i = a_i + ℓ₀, i = 0…n−1 (with the walk).
    log_ratio: Vec<Real>,
    /// Without the shared walk (large δ): ln((n−i)/(i+1)), i = 0…n−1, and the steps
    /// D_i = exp(g_{i+1} − g_i), i = 0…n−2, of the walk from each sample's own top.
    local_log: Vec<Real>,
    local_step: Vec<Real>,
}

/// Basis values and, when asked for, the first and second derivatives in normalised time.
/// Each matrix is m × (n+1): column i is a_i (or a_i′, a_i″) on the grid.
#[derive(Debug, Clone, PartialEq)]
pub struct BasisValues {
    /// a_i(t_j).
    pub values: DMatrix<Real>,
    /// da_i/dt (t normalised).
    pub d1: Option<DMatrix<Real>>,
    /// d²a_i/dt².
    pub d2: Option<DMatrix<Real>>,
}

impl Basis {
    /// A basis of the given kind and order n ∈ [1, MAX_ORDER]; δ must be positive and finite.
    pub fn new(kind: BasisKind, order: usize) -> Result<Self> {
        if order < 1 {
            return Err(CoreError::OrderTooSmall(order));
        }
        if order > MAX_ORDER {
            return Err(CoreError::OrderTooLarge {
                order,
                max: MAX_ORDER,
            });
        }
        let delta = match kind {
            BasisKind::NBernstein { delta } => {
                if !(delta.is_finite() && delta > 0.0) {
                    return Err(CoreError::InvalidDelta(delta));
                }
                delta
            }
            BasisKind::Bernstein | BasisKind::Power => 0.0,
        };
        let n = order as Real;
        let log_binom = log_binomials(order);
        let log_weights = log_binom
            .iter()
            .enumerate()
            .map(|(i, lb)| {
                let c = i as Real / n;
                lb - 0.5 * delta * c * c
            })
            .collect();
        // a_i = κ_{i+1} − κ_i, computed directly (the difference of two κ of size δ/2 would
        // lose digits at large δ).
        let a: Vec<Real> = (0..order)
            .map(|i| {
                let fi = i as Real;
                ((n - fi) / (fi + 1.0)).ln() - delta * (2.0 * fi + 1.0) / (2.0 * n * n)
            })
            .collect();
        let ell0 = -0.5 * (a[0] + a[order - 1]);
        let (mut ratio, mut ratio_inv, mut log_ratio) = (Vec::new(), Vec::new(), Vec::new());
        let (mut local_log, mut local_step) = (Vec::new(), Vec::new());
        if matches!(kind, BasisKind::Power) {
            // No walk: the power basis has its own formula.
        } else if a.iter().any(|ai| (ai + ell0).abs() > 700.0) {
            // No shared walk: each sample walks from its own top.
            local_log = (0..order)
                .map(|i| ((n - i as Real) / (i as Real + 1.0)).ln())
                .collect();
            let curvature = delta / (n * n);
            local_step = local_log
                .windows(2)
                .map(|w: &[Real]| (w[1] - w[0] - curvature).exp())
                .collect();
        } else {
            log_ratio = a.iter().map(|ai| ai + ell0).collect();
            ratio = log_ratio.iter().map(|l: &Real| l.exp()).collect();
            ratio_inv = log_ratio.iter().map(|l: &Real| (-l).exp()).collect();
        }
        Ok(Self {
            kind,
            order,
            log_weights,
            log_binom,
            ratio,
            ratio_inv,
            ell0,
            log_ratio,
            local_log,
            local_step,
        })
    }

    /// N-Bernstein of order n with precision δ.
    pub fn nbernstein(order: usize, delta: Real) -> Result<Self> {
        Self::new(BasisKind::NBernstein { delta }, order)
    }

    /// Bernstein of order n.
    pub fn bernstein(order: usize) -> Result<Self> {
        Self::new(BasisKind::Bernstein, order)
    }

    /// The kind (and δ).
    pub fn kind(&self) -> BasisKind {
        self.kind
    }

    /// The order n; the basis has n+1 functions.
    pub fn order(&self) -> usize {
        self.order
    }

    /// n + 1.
    pub fn len(&self) -> usize {
        self.order + 1
    }

    /// Never true: a basis has at least two functions.
    pub fn is_empty(&self) -> bool {
        false
    }

    fn delta_or_zero(&self) -> Real {
        self.kind.delta().unwrap_or(0.0)
    }

    /// The paper's A: (n+1) × m, A_ij = a_i(t_j).
    ///
    /// ```
    /// # use vap_core::basis::Basis;
    /// let a = Basis::nbernstein(5, 100.0)?.matrix(&[0.0, 0.3, 1.0])?;
    /// assert_eq!(a.shape(), (6, 3));
    /// assert!((a.column(1).sum() - 1.0).abs() < 1e-14); // partition of unity
    /// assert_eq!(a[(0, 0)], 1.0); // z_0(0) = 1 exactly
    /// # Ok::<(), vap_core::CoreError>(())
    /// ```
    pub fn matrix(&self, t: &[Real]) -> Result<DMatrix<Real>> {
        Ok(self.columns(t)?.transpose())
    }

    /// Aᵀ: m × (n+1), column i = a_i on the grid.
    pub fn columns(&self, t: &[Real]) -> Result<DMatrix<Real>> {
        let mut out = DMatrix::zeros(t.len(), self.len());
        self.columns_into(t, &mut out)?;
        Ok(out)
    }

    /// Aᵀ into a caller-owned m × (n+1) matrix (reused across δ evaluations).
    pub fn columns_into(&self, t: &[Real], out: &mut DMatrix<Real>) -> Result<()> {
        self.columns_and_ratios_into(t, out).map(|_| ())
    }

    /// As [`Basis::columns_into`], also handing back the walk's ratios when the column sweep
    /// served the grid: (j0, q) with q_j for samples j0.. j0 + q.len(), where consecutive
    /// values are z_{i+1}(t_j) = z_i(t_j)·E_i·q_j (see [`Basis::log_ratio`]); the samples
    /// outside that run are t = 0, 1 or within ~1e-300 of them.
    pub(crate) fn columns_and_ratios_into(
        &self,
        t: &[Real],
        out: &mut DMatrix<Real>,
    ) -> Result<Option<(usize, Vec<Real>)>> {
        check_grid(t)?;
        if out.shape() != (t.len(), self.len()) {
            *out = DMatrix::zeros(t.len(), self.len());
        }
        let m = t.len();
        let data = out.as_mut_slice();
        // The walk's samples: a contiguous run of a sorted grid (the ends, t = 0 or 1 and
        // within ~1e-300 of them, take the per-sample path).
        let run = self.walk_run(t);
        let (j0, j1) = run.as_ref().map_or((m, m), |(j0, q)| (*j0, j0 + q.len()));
        let mut z = vec![0.0; self.len()];
        let mut hint = 0;
        for j in (0..j0).chain(j1..m) {
            hint = self.eval_at(t[j], &mut z, hint);
            for (col, &v) in data.chunks_exact_mut(m).zip(&z) {
                col[j] = v;
            }
        }
        if let Some((j0, q)) = &run {
            self.sweep(q, data, m, *j0);
        }
        Ok(run)
    }

    /// ln E_i (i = 0…n−1), the factors of the ratio walk; empty when the basis has none.
    pub(crate) fn log_ratio(&self) -> &[Real] {
        &self.log_ratio
    }

    /// The samples that [`Basis::sweep`] can take — those where the ratio walk applies, when
    /// they are one contiguous run of a non-decreasing grid: the first one's index and every
    /// one's q. `None` when there are none, the grid is not sorted or the basis has no walk.
    fn walk_run(&self, t: &[Real]) -> Option<(usize, Vec<Real>)> {
        if self.ratio.is_empty() || !t.windows(2).all(|w| w[0] <= w[1]) {
            return None;
        }
        let j0 = t.iter().position(|&tj| self.walk_ratio(tj).is_some())?;
        let mut q = Vec::with_capacity(t.len() - j0);
        let mut rest = t[j0..].iter();
        for &tj in rest.by_ref() {
            match self.walk_ratio(tj) {
                Some(v) => q.push(v),
                None => break,
            }
        }
        // Past the run every sample must be off the walk (it is, on a sorted grid: the walk
        // fails only near the ends); otherwise the samples go one by one.
        rest.all(|&tj| self.walk_ratio(tj).is_none())
            .then_some((j0, q))
    }

    /// The ratio walk of every sample at once, column by column (module docs): the q of a
    /// sorted run of samples (from [`Basis::walk_run`]), written to rows j0.. of the
    /// column-major m-row `data`.
    ///
    /// On a sorted grid q, and with it the index of each sample's largest value, never
    /// decreases along the samples. So in column i the samples whose top lies below i are a
    /// prefix, those with top i a middle run, and those above a suffix: an upward sweep over the
    /// columns multiplies the prefix by E_{i−1}·q from column i−1, a downward sweep multiplies
    /// the suffix by 1/(E_i·q) from column i+1, each a plain loop over contiguous samples that
    /// the compiler vectorises. The values are those of [`Basis::softmax_walk`] up to the
    /// order of rounding (products of the same factors, a sum in another order).
    fn sweep(&self, q: &[Real], data: &mut [Real], m: usize, j0: usize) {
        sweep_columns(self, q, data, m, j0);
    }

    #[inline(always)]
    fn sweep_lanes(&self, q: &[Real], data: &mut [Real], m: usize, j0: usize) {
        /// Values below this (relative to the maximum, 1) are set to 0, as in the walk.
        const TINY: Real = 1e-300;
        let n = self.order;
        let len = q.len();
        let mut tops = Vec::with_capacity(len);
        let mut top = 0;
        for &qj in q {
            top = self.walk_top(qj, top);
            tops.push(top);
        }
        let qi: Vec<Real> = q.iter().map(|v| 1.0 / v).collect();
        // first[i]: the first sample whose top is ≥ i (tops never decrease); first[n+1] = len.
        let mut first = vec![len; n + 2];
        let mut j = 0;
        for (i, f) in first.iter_mut().enumerate().take(n + 1) {
            while j < len && tops[j] < i {
                j += 1;
            }
            *f = j;
        }
        let flush = |v: Real| if v < TINY { 0.0 } else { v };
        // The normaliser Σ_i z̃_i, summed as the values are made (1 for each sample's top).
        let mut sum = vec![1.0; len];
        // Upwards: column i holds 1 where top = i and E_{i−1}·q times column i−1 where top < i.
        // Two columns per pass (i and i+1 from i−1): the same products in the same order as
        // one column at a time, with one read of column i and of the sums fewer.
        let up = |i: usize, data: &mut [Real], sum: &mut [Real]| {
            let (before, rest) = data.split_at_mut(i * m);
            let col = &mut rest[j0..j0 + len];
            let (lo, hi) = (first[i], first[i + 1]);
            if i > 0 {
                let prev = &before[(i - 1) * m + j0..(i - 1) * m + j0 + len];
                let e = self.ratio[i - 1];
                for (((o, s), &p), &qj) in col[..lo]
                    .iter_mut()
                    .zip(&mut sum[..lo])
                    .zip(&prev[..lo])
                    .zip(&q[..lo])
                {
                    let v = flush(p * (e * qj));
                    *o = v;
                    *s += v;
                }
            }
            col[lo..hi].fill(1.0);
        };
        up(0, data, &mut sum);
        let mut i = 1;
        while i < n {
            let (before, rest) = data.split_at_mut(i * m);
            let (col_a, col_b) = rest.split_at_mut(m);
            let prev = &before[(i - 1) * m + j0..(i - 1) * m + j0 + len];
            let col_a = &mut col_a[j0..j0 + len];
            let col_b = &mut col_b[j0..j0 + len];
            let (lo, mid, hi) = (first[i], first[i + 1], first[i + 2]);
            let (ea, eb) = (self.ratio[i - 1], self.ratio[i]);
            let (a_lo, b_lo) = (&mut col_a[..lo], &mut col_b[..lo]);
            for ((((oa, ob), s), &p), &qj) in a_lo
                .iter_mut()
                .zip(b_lo.iter_mut())
                .zip(&mut sum[..lo])
                .zip(&prev[..lo])
                .zip(&q[..lo])
            {
                let va = flush(p * (ea * qj));
                *oa = va;
                *s += va;
                let vb = flush(va * (eb * qj));
                *ob = vb;
                *s += vb;
            }
            col_a[lo..mid].fill(1.0);
            for ((ob, s), &qj) in col_b[lo..mid]
                .iter_mut()
                .zip(&mut sum[lo..mid])
                .zip(&q[lo..mid])
            {
                // Column i is 1 here (p = 1 in the one-column form, the same bits).
                let vb = flush(eb * qj);
                *ob = vb;
                *s += vb;
            }
            col_b[mid..hi].fill(1.0);
            i += 2;
        }
        if i <= n {
            up(i, data, &mut sum);
        }
        // Downwards: where top > i, column i is column i+1 over E_i·q; two columns per pass
        // (i and i−1 from i+1) as above.
        let down = |i: usize, data: &mut [Real], sum: &mut [Real]| {
            let (head, next) = data.split_at_mut((i + 1) * m);
            let col = &mut head[i * m + j0..i * m + j0 + len];
            let next = &next[j0..j0 + len];
            let lo = first[i + 1];
            let e = self.ratio_inv[i];
            for (((o, s), &p), &qj) in col[lo..]
                .iter_mut()
                .zip(&mut sum[lo..])
                .zip(&next[lo..])
                .zip(&qi[lo..])
            {
                let v = flush(p * (e * qj));
                *o = v;
                *s += v;
            }
        };
        let mut i = n; // columns i−1 and i−2 next, from column i
        while i >= 2 {
            let (head, next) = data.split_at_mut(i * m);
            let next = &next[j0..j0 + len];
            let (head, col_a) = head.split_at_mut((i - 1) * m);
            let col_b = &mut head[(i - 2) * m + j0..(i - 2) * m + j0 + len];
            let col_a = &mut col_a[j0..j0 + len];
            // Column i−1 where top > i−1 (from first[i]), column i−2 where top > i−2.
            let (lo_a, lo_b) = (first[i], first[i - 1]);
            let (ea, eb) = (self.ratio_inv[i - 1], self.ratio_inv[i - 2]);
            for ((((oa, ob), s), &p), &qj) in col_a[lo_a..]
                .iter_mut()
                .zip(col_b[lo_a..].iter_mut())
                .zip(&mut sum[lo_a..])
                .zip(&next[lo_a..])
                .zip(&qi[lo_a..])
            {
                let va = flush(p * (ea * qj));
                *oa = va;
                *s += va;
                let vb = flush(va * (eb * qj));
                *ob = vb;
                *s += vb;
            }
            for (((ob, s), &pa), &qj) in col_b[lo_b..lo_a]
                .iter_mut()
                .zip(&mut sum[lo_b..lo_a])
                .zip(&col_a[lo_b..lo_a])
                .zip(&qi[lo_b..lo_a])
            {
                let vb = flush(pa * (eb * qj));
                *ob = vb;
                *s += vb;
            }
            i -= 2;
        }
        if i == 1 {
            down(0, data, &mut sum);
        }
        for s in &mut sum {
            *s = 1.0 / *s;
        }
        for col in data.chunks_exact_mut(m) {
            for (v, &inv) in col[j0..j0 + len].iter_mut().zip(&sum) {
                *v *= inv;
            }
        }
    }

    /// Values and analytic first and second derivatives in normalised time.
    pub fn eval_with_derivatives(&self, t: &[Real]) -> Result<BasisValues> {
        check_grid(t)?;
        let (m, k) = (t.len(), self.len());
        let mut values = DMatrix::zeros(m, k);
        let mut d1 = DMatrix::zeros(m, k);
        let mut d2 = DMatrix::zeros(m, k);
        let mut z = vec![0.0; k];
        let mut z1 = vec![0.0; k];
        let mut z2 = vec![0.0; k];
        let mut hint = 0;
        for (j, &tj) in t.iter().enumerate() {
            hint = self.eval_derivs_at(tj, &mut z, &mut z1, &mut z2, hint);
            for i in 0..k {
                values[(j, i)] = z[i];
                d1[(j, i)] = z1[i];
                d2[(j, i)] = z2[i];
            }
        }
        Ok(BasisValues {
            values,
            d1: Some(d1),
            d2: Some(d2),
        })
    }

    /// All n+1 values at one t ∈ [0, 1] into `z`. `hint` is a guess of the index of the
    /// largest value (the previous sample's); returns this sample's.
    fn eval_at(&self, t: Real, z: &mut [Real], hint: usize) -> usize {
        match self.kind {
            BasisKind::Power => {
                let mut p = 1.0;
                for zi in z.iter_mut() {
                    *zi = p;
                    p *= t;
                }
                0
            }
            BasisKind::Bernstein | BasisKind::NBernstein { .. } => self.softmax_at(t, z, hint),
        }
    }

    /// z_i = softmax_i(κ_i + i·ℓ(t)), exact one-hot at the ends: the ratio walk where it
    /// applies, else the direct formula. Returns the index of the largest value.
    fn softmax_at(&self, t: Real, z: &mut [Real], hint: usize) -> usize {
        let n = self.order;
        if t <= 0.0 || t >= 1.0 {
            z.fill(0.0);
            let i = if t <= 0.0 { 0 } else { n };
            z[i] = 1.0;
            return i;
        }
        self.softmax_walk(t, z, hint)
            .or_else(|| self.softmax_local(t, z, hint))
            .unwrap_or_else(|| self.softmax_direct(t, z))
    }

    /// The walk's q = t/(1−t)·exp(δt/n − ℓ₀) at t ∈ (0, 1); `None` where the walk does not
    /// apply (no walk for this basis, or q not safely inside the normal range).
    fn walk_ratio(&self, t: Real) -> Option<Real> {
        /// q must lie in (TINY, 1/TINY).
        const TINY: Real = 1e-300;
        if self.ratio.is_empty() || !(t > 0.0 && t < 1.0) {
            return None;
        }
        let w = self.delta_or_zero() * t / self.order as Real - self.ell0;
        // (Also rejects a NaN w.)
        if w.is_nan() || w.abs() > 700.0 {
            return None;
        }
        let q = t / (1.0 - t) * w.exp();
        (q > TINY && q < 1.0 / TINY).then_some(q)
    }

    /// The index of the largest value at this q: the first i with E_i·q < 1 (E is
    /// decreasing), searched from the hint.
    fn walk_top(&self, q: Real, hint: usize) -> usize {
        let n = self.order;
        let mut top = hint.min(n);
        while top < n && self.ratio[top] * q >= 1.0 {
            top += 1;
        }
        while top > 0 && self.ratio[top - 1] * q < 1.0 {
            top -= 1;
        }
        top
    }

    /// The ratio walk (module docs); `None` where it does not apply.
    fn softmax_walk(&self, t: Real, z: &mut [Real], hint: usize) -> Option<usize> {
        /// Values below this (relative to the maximum, 1) are set to 0.
        const TINY: Real = 1e-300;
        let n = self.order;
        let q = self.walk_ratio(t)?;
        let qi = 1.0 / q;
        let top = self.walk_top(q, hint);
        z[top] = 1.0;
        // Two multiplication chains per direction: the even steps advance by the product of
        // two ratios (computed off the chain), the odd ones hang off the even ones, so the
        // latency of the walk is about half its length. Every ratio is ≤ 1 in its direction,
        // so the values fall monotonically away from the top; the first one below TINY ends
        // the walk (the rest are 0).
        let ratio = &self.ratio[..n];
        let ratio_inv = &self.ratio_inv[..n];
        let (mut sum_up, mut sum_down) = (0.0, 0.0);
        // Upwards: z[i+1] = z[i]·E_i·q.
        let mut v = 1.0;
        let mut i = top; // the last index written
        while i < n {
            let ua = ratio[i] * q;
            let o = v * ua;
            if o < TINY {
                break;
            }
            z[i + 1] = o;
            sum_up += o;
            if i + 1 == n {
                i += 1;
                break;
            }
            let e = v * (ua * (ratio[i + 1] * q));
            if e < TINY {
                i += 1;
                break;
            }
            z[i + 2] = e;
            sum_up += e;
            v = e;
            i += 2;
        }
        z[i + 1..].fill(0.0);
        // Downwards: z[i−1] = z[i]/(E_{i−1}·q).
        let mut v = 1.0;
        let mut i = top; // the last index written
        while i > 0 {
            let da = ratio_inv[i - 1] * qi;
            let o = v * da;
            if o < TINY {
                break;
            }
            z[i - 1] = o;
            sum_down += o;
            if i == 1 {
                i = 0;
                break;
            }
            let e = v * (da * (ratio_inv[i - 2] * qi));
            if e < TINY {
                i -= 1;
                break;
            }
            z[i - 2] = e;
            sum_down += e;
            v = e;
            i -= 2;
        }
        z[..i].fill(0.0);
        let inv = 1.0 / (1.0 + sum_up + sum_down);
        for zi in z.iter_mut() {
            *zi *= inv;
        }
        Some(top)
    }

    /// The walk from this sample's own top (module docs, "Large δ"); `None` for a basis with
    /// the shared walk, whose samples off it (within ~1e-300 of the ends) take the direct
    /// formula.
    fn softmax_local(&self, t: Real, z: &mut [Real], hint: usize) -> Option<usize> {
        /// Values below this (relative to the maximum, 1) are set to 0, as in the walk.
        const TINY: Real = 1e-300;
        if self.local_log.is_empty() {
            return None;
        }
        let n = self.order;
        let nf = n as Real;
        // ln(t/(1−t)): 1 − t is exact from t = ½ up, and the quotient rounds once.
        let lambda = (t / (1.0 - t)).ln();
        let slope = self.delta_or_zero() / nf;
        // g_i = ln(z_{i+1}/z_i), decreasing in i; t − (i + ½)/n first, so that δ/n multiplies
        // a small number near the top instead of cancelling two large ones.
        let g = |i: usize| self.local_log[i] + lambda + slope * (t - (i as Real + 0.5) / nf);
        let mut top = hint.min(n);
        while top < n && g(top) >= 0.0 {
            top += 1;
        }
        while top > 0 && g(top - 1) < 0.0 {
            top -= 1;
        }
        z.fill(0.0);
        z[top] = 1.0;
        let mut sum = 1.0;
        // e^{g_top} < 1 and e^{−g_{top−1}} ≤ 1: the second is D_{top−1}/e^{g_top} unless one
        // of the two has underflowed.
        let up = if top < n { g(top).exp() } else { 0.0 };
        let down = match top {
            0 => 0.0,
            _ if top < n && up >= TINY && self.local_step[top - 1] >= TINY => {
                self.local_step[top - 1] / up
            }
            _ => (-g(top - 1)).exp(),
        };
        // Upwards: z_{i+1} = z_i·e^{g_i}, with e^{g_{i+1}} = e^{g_i}·D_i; every factor is < 1.
        if top < n {
            let (mut r, mut v) = (up, 1.0);
            for i in top..n {
                v *= r;
                if v < TINY {
                    break;
                }
                z[i + 1] = v;
                sum += v;
                if i + 1 < n {
                    r *= self.local_step[i];
                }
            }
        }
        // Downwards: z_{i−1} = z_i·e^{−g_{i−1}}, with e^{−g_{i−2}} = e^{−g_{i−1}}·D_{i−2}.
        if top > 0 {
            let (mut r, mut v) = (down, 1.0);
            for i in (1..=top).rev() {
                v *= r;
                if v < TINY {
                    break;
                }
                z[i - 1] = v;
                sum += v;
                if i >= 2 {
                    r *= self.local_step[i - 2];
                }
            }
        }
        let inv = 1.0 / sum;
        for zi in z.iter_mut() {
            *zi *= inv;
        }
        Some(top)
    }

    /// The direct log-sum-exp over s_i = ln C(n,i) + i·(ln t − ln(1−t)) − δ(i/n − t)²/2 for
    /// t ∈ (0, 1). Returns the index of the largest value.
    fn softmax_direct(&self, t: Real, z: &mut [Real]) -> usize {
        let n = self.order as Real;
        let half_delta = 0.5 * self.delta_or_zero();
        let nt = n * t;
        let lambda = t.ln() - (-t).ln_1p();
        let mut max = Real::NEG_INFINITY;
        let mut top = 0;
        for (i, (zi, lb)) in z.iter_mut().zip(&self.log_binom).enumerate() {
            let c = (i as Real - nt) / n;
            *zi = lb + i as Real * lambda - half_delta * c * c;
            if *zi > max {
                max = *zi;
                top = i;
            }
        }
        let mut sum = 0.0;
        for zi in z.iter_mut() {
            // exp underflows to 0 below −745 anyway; skipping it is cheaper.
            let x = *zi - max;
            *zi = if x > -746.0 { x.exp() } else { 0.0 };
            sum += *zi;
        }
        let inv = 1.0 / sum;
        for zi in z.iter_mut() {
            *zi *= inv;
        }
        top
    }

    /// Values and derivatives at one t; `hint` as in [`Self::eval_at`].
    fn eval_derivs_at(
        &self,
        t: Real,
        z: &mut [Real],
        z1: &mut [Real],
        z2: &mut [Real],
        hint: usize,
    ) -> usize {
        if let BasisKind::Power = self.kind {
            for i in 0..z.len() {
                let fi = i as Real;
                z[i] = t.powi(i as i32);
                z1[i] = if i >= 1 {
                    fi * t.powi(i as i32 - 1)
                } else {
                    0.0
                };
                z2[i] = if i >= 2 {
                    fi * (fi - 1.0) * t.powi(i as i32 - 2)
                } else {
                    0.0
                };
            }
            return 0;
        }
        // Within 1e-100 of t = 0 the end-point expansion is exact in f64 (and ℓ′² would
        // overflow); 1 − t is never that small for t < 1 in f64.
        const END: Real = 1e-100;
        if t <= END || t >= 1.0 {
            let at_one = t >= 1.0;
            let top = self.softmax_at(if at_one { 1.0 } else { 0.0 }, z, hint);
            self.endpoint_derivatives(at_one, z1, z2);
            return top;
        }
        let top = self.softmax_at(t, z, hint);
        let mean: Real = z.iter().enumerate().map(|(i, zi)| i as Real * zi).sum();
        let var: Real = z
            .iter()
            .enumerate()
            .map(|(i, zi)| {
                let c = i as Real - mean;
                c * c * zi
            })
            .sum();
        let u = t * (1.0 - t);
        let l1 = 1.0 / u + self.delta_or_zero() / self.order as Real;
        let l2 = (2.0 * t - 1.0) / (u * u);
        for i in 0..z.len() {
            let c = i as Real - mean;
            let dz = z[i] * c;
            let ddz = z[i] * (c * c - var);
            z1[i] = dz * l1;
            z2[i] = ddz * l1 * l1 + dz * l2;
        }
        top
    }

    /// Exact first and second derivatives at t = 0 (or t = 1 by the symmetry
    /// z_i(t) = z_{n−i}(1−t)).
    ///
    /// In q = e^ℓ = t/(1−t)·e^{δt/n}, z_i = K_i qⁱ / Σ_j K_j q^j with K_i = e^{κ_i}; at q = 0,
    /// with r₁ = K₁/K₀ and r₂ = K₂/K₀: z₀ ≈ 1 − r₁q + (r₁² − r₂)q², z₁ ≈ r₁q − r₁²q²,
    /// z₂ ≈ r₂q². With q′(0) = 1 and q″(0) = 2(1 + δ/n): z′ = ∂_q z, z″ = ∂²_q z + q″·∂_q z.
    fn endpoint_derivatives(&self, at_one: bool, z1: &mut [Real], z2: &mut [Real]) {
        let n = self.order;
        z1.fill(0.0);
        z2.fill(0.0);
        let r1 = (self.log_weights[1] - self.log_weights[0]).exp();
        let r2 = if n >= 2 {
            (self.log_weights[2] - self.log_weights[0]).exp()
        } else {
            0.0
        };
        let qpp = 2.0 * (1.0 + self.delta_or_zero() / n as Real);
        let dq = [-r1, r1, 0.0];
        let ddq = [2.0 * (r1 * r1 - r2), -2.0 * r1 * r1, 2.0 * r2];
        for i in 0..3.min(n + 1) {
            let (d1, d2) = (dq[i], ddq[i] + qpp * dq[i]);
            if at_one {
                z1[n - i] = -d1;
                z2[n - i] = d2;
            } else {
                z1[i] = d1;
                z2[i] = d2;
            }
        }
    }
}

/// ln C(n, i) for i = 0…n.
///
/// From ln C(n, i+1) = ln C(n, i) + ln((n−i)/(i+1)), summed with Kahan's compensation up to
/// n/2 and mirrored: each value is within a few ulp of its own size. (Differences of ln i!
/// would lose ε·ln n! ≈ 1e-13 absolute at n = 200.)
pub fn log_binomials(n: usize) -> Vec<Real> {
    let mut out = vec![0.0; n + 1];
    let (mut sum, mut comp) = (0.0, 0.0);
    let nf = n as Real;
    for i in 0..n / 2 {
        let fi = i as Real;
        // Kahan: `comp` carries what the last addition rounded away.
        let y = ((nf - fi) / (fi + 1.0)).ln() - comp;
        let next = sum + y;
        comp = (next - sum) - y;
        sum = next;
        out[i + 1] = sum;
    }
    for i in 0..=n / 2 {
        out[n - i] = out[i];
    }
    out
}

/// Checks that every t lies in [0, 1] (and is not NaN).
fn check_grid(t: &[Real]) -> Result<()> {
    for (index, &value) in t.iter().enumerate() {
        if !(0.0..=1.0).contains(&value) {
            return Err(CoreError::TimeOutOfRange { index, value });
        }
    }
    Ok(())
}

crate::simd::avx2_dispatch! {
    /// [`Basis::sweep`], compiled for AVX2 where the CPU has it.
    fn sweep_columns(basis: &Basis, q: &[Real], data: &mut [Real], m: usize, j0: usize) =
        Basis::sweep_lanes
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The column sweep's AVX2 copy writes the SSE2 copy's values to the bit, over orders and
    /// δ where the sweep serves and grids whose length is no multiple of the lanes.
    #[test]
    fn sweep_avx2_copy_gives_the_same_bits() {
        #[cfg(target_arch = "x86_64")]
        if crate::simd::avx2() {
            for &(n, delta, m) in &[
                (1, 10.0, 9),
                (2, 1.0, 250),
                (7, 100.0, 1001),
                (30, 300.0, 997),
            ] {
                let b = Basis::nbernstein(n, delta).unwrap();
                let t: Vec<Real> = (0..m).map(|j| j as Real / (m - 1) as Real).collect();
                let (j0, q) = b.walk_run(&t).expect("the sweep serves");
                let mut plain = vec![0.0; m * (n + 1)];
                let mut avx = plain.clone();
                b.sweep_lanes(&q, &mut plain, m, j0);
                // On this CPU (it has AVX2) the sweep runs its AVX2 copy.
                b.sweep(&q, &mut avx, m, j0);
                let bits = |a: &[Real]| a.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&plain), bits(&avx), "n = {n}, δ = {delta}, m = {m}");
            }
        }
    }

    /// Test grid: the awkward points plus a uniform grid.
    fn grid() -> Vec<Real> {
        let mut t = vec![1e-300, 1e-200, 1e-12, 1e-6, 0.5, 1.0 - 1e-6, 1.0 - 1e-12];
        t.extend((1..200).map(|j| j as Real / 200.0));
        t.push(0.5 + 1e-9);
        t
    }

    /// The ratio walks (the shared one, and from each sample's own top where δ is too large for
    /// the shared one) against the direct log-space formula, value by value.
    ///
    /// Both carry the conditioning of the exponents, which no f64 method escapes: a value
    /// z_i = e^{−L} (relative to the maximum, at index i*) has ln z_i = Σ_{k between i* and i}
    /// (a_k + ℓ), a sum of |i − i*| terms each known to about ε·(|a_k| + |ℓ| + t·ℓ′) — ℓ′ from
    /// the rounding of t itself, δt/n from δ·t — and the normaliser adds the average of these,
    /// s̄ = Σ_k z_k·|k − i*|. The direct formula adds its own ε·|λ| per step (i·λ, λ = ln t −
    /// ln(1−t)). The tolerance is 1e-13 + 8ε·(L + (|i − i*| + s̄)·(1 + |λ| + 1/(1−t) + δ/n));
    /// the differences measured are printed with `--nocapture`.
    #[test]
    fn ratio_walk_matches_direct_formula() {
        let mut worst: Real = 0.0;
        let (mut walked, mut local) = (0usize, 0usize);
        let mut worst_rel = Vec::new();
        for &n in &[1usize, 2, 5, 30, 200] {
            for &delta in &[1e-3, 1.0, 100.0, 1e4, 1e5, 1e6, 1e9] {
                let b = Basis::nbernstein(n, delta).unwrap();
                let mut fast = vec![0.0; n + 1];
                let mut direct = vec![0.0; n + 1];
                let (mut worst_here, mut worst_big): (Real, Real) = (0.0, 0.0);
                for &t in &grid() {
                    let top_direct = b.softmax_direct(t, &mut direct);
                    let top = match b.softmax_walk(t, &mut fast, 0) {
                        Some(top) => {
                            walked += 1;
                            top
                        }
                        None => match b.softmax_local(t, &mut fast, 0) {
                            Some(top) => {
                                local += 1;
                                top
                            }
                            None => continue,
                        },
                    };
                    assert!(
                        direct[top] >= direct[top_direct] * (1.0 - 1e-12),
                        "n={n} δ={delta} t={t}: argmax {top} vs {top_direct}"
                    );
                    let max = direct[top_direct];
                    // The normaliser carries the others' errors: Σ_k z_k·|k − i*|.
                    let spread: Real = direct
                        .iter()
                        .enumerate()
                        .map(|(k, z)| z * k.abs_diff(top) as Real)
                        .sum();
                    for i in 0..=n {
                        let (f, d) = (fast[i], direct[i]);
                        assert!(
                            f.is_finite() && f >= 0.0,
                            "n={n} δ={delta} t={t} i={i}: {f}"
                        );
                        if d < 1e-290 * max {
                            assert!(f <= 1e-290 * max, "n={n} δ={delta} t={t} i={i}: {f} vs {d}");
                            continue;
                        }
                        let l = (max / d).ln();
                        let rel = (f - d).abs() / d;
                        let steps = i.abs_diff(top) as Real + spread;
                        // |λ|: the direct formula's own rounding of i·λ.
                        let lambda = (t.ln() - (-t).ln_1p()).abs();
                        let per_step = 1.0 + lambda + 1.0 / (1.0 - t) + delta / n as Real;
                        let cond = l + steps * per_step;
                        let tol = 1e-13 + 8.0 * Real::EPSILON * cond;
                        worst = worst.max(rel / tol);
                        worst_here = worst_here.max(rel);
                        if d >= 1e-16 {
                            worst_big = worst_big.max(rel);
                        }
                        assert!(
                            rel <= tol,
                            "n={n} δ={delta} t={t} i={i}: fast {f:e} direct {d:e} rel {rel:e}"
                        );
                    }
                    let sum: Real = fast.iter().sum();
                    assert!(
                        (sum - 1.0).abs() < 1e-12,
                        "n={n} δ={delta} t={t}: sum {sum}"
                    );
                }
                worst_rel.push((n, delta, worst_here, worst_big));
            }
        }
        for (n, delta, w, big) in &worst_rel {
            println!(
                "n={n:4} δ={delta:8.0e}: worst relative difference {w:.2e}, {big:.2e} on z ≥ 1e-16"
            );
        }
        // The shared walk must serve most of these cases (it is the fast path), the local one
        // every sample of the 13 bases without it (n = 2, 5 from δ = 1e4, n = 30 from 1e5,
        // n = 200 from 1e6).
        assert!(walked > 3000, "walk used {walked} times");
        assert_eq!(local, 13 * grid().len(), "local walk");
        assert!(worst <= 1.0, "worst error/tolerance {worst}");
    }

    /// The column sweep (sorted grids) gives the per-sample walk's values up to the order of
    /// rounding: within 64 ulp (the normaliser's sum in another order, a product per step
    /// associated differently), zeros where the walk has zeros; the unsorted grid and the
    /// samples off the walk go one by one, so they agree exactly.
    #[test]
    fn column_sweep_matches_the_walk_per_sample() {
        let mut sorted = grid();
        sorted.extend((0..1000).map(|j| j as Real / 999.0));
        sorted.sort_by(Real::total_cmp);
        let mut swept = 0;
        for &n in &[1usize, 2, 5, 30, 200] {
            for &delta in &[1e-3, 1.0, 100.0, 1e4, 1e6] {
                let b = Basis::nbernstein(n, delta).unwrap();
                for t in [&sorted, &grid()] {
                    let c = b.columns(t).unwrap();
                    if b.walk_run(t).is_some() {
                        swept += 1;
                    }
                    let mut z = vec![0.0; n + 1];
                    let mut hint = 0;
                    for (j, &tj) in t.iter().enumerate() {
                        hint = b.eval_at(tj, &mut z, hint);
                        for (i, &expect) in z.iter().enumerate() {
                            let got = c[(j, i)];
                            let ok = if expect < 1e-290 {
                                got < 1e-290
                            } else {
                                (got - expect).abs() <= 64.0 * Real::EPSILON * expect
                            };
                            assert!(ok, "n={n} δ={delta} t={tj} i={i}: {got:e} vs {expect:e}");
                        }
                    }
                }
            }
        }
        assert!(swept >= 15, "the sweep served {swept} grids");
    }

    /// Where the walk applies for the bases the δ search uses.
    #[test]
    fn ratio_walk_covers_the_search_range() {
        for &n in &[5usize, 10, 20, 30, 100, 200] {
            for &delta in &[1e-3, 1e-2, 1.0, 100.0, 1e3, 1000.0 * n as Real] {
                let b = Basis::nbernstein(n, delta).unwrap();
                assert!(!b.ratio.is_empty(), "n={n} δ={delta}");
            }
        }
    }

    /// Partition of unity, non-negativity and exact end values over the whole range, through
    /// the public path (walk or fallback).
    #[test]
    fn columns_are_a_partition_of_unity_everywhere() {
        let mut t = grid();
        t.sort_by(Real::total_cmp);
        t.insert(0, 0.0);
        t.push(1.0);
        for &n in &[1usize, 2, 5, 30, 200] {
            for &delta in &[1e-3, 1.0, 100.0, 1e4, 1e6] {
                let c = Basis::nbernstein(n, delta).unwrap().columns(&t).unwrap();
                for (j, tj) in t.iter().enumerate() {
                    let row = c.row(j);
                    assert!(row.iter().all(|v| v.is_finite() && *v >= 0.0));
                    let s: Real = row.iter().sum();
                    assert!((s - 1.0).abs() < 1e-12, "n={n} δ={delta} t={tj}: {s}");
                }
                assert_eq!(c[(0, 0)], 1.0);
                assert_eq!(c[(t.len() - 1, n)], 1.0);
            }
        }
    }
}
