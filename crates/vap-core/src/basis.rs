//! Bases ("attention dynamics") on normalised time t ∈ [0, 1] (SPEC §2).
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
//! So each sample costs one `ln`, and the derivatives in ℓ are moments of the softmax:
//! ∂z_i/∂ℓ = z_i(i − ī), ∂²z_i/∂ℓ² = z_i((i − ī)² − V) with ī = Σ j z_j and V = Σ (j − ī)² z_j.
//! The chain rule with ℓ′ = 1/(t(1−t)) + δ/n and ℓ″ = (2t − 1)/(t²(1−t)²) gives d/dt. At the
//! ends (t = 0, 1) ℓ is infinite and the limits come from the expansion in q = e^ℓ (see
//! [`endpoint_derivatives`]). δ = 0 is the Bernstein basis, evaluated by the same code.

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
        Ok(Self {
            kind,
            order,
            log_weights,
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
        check_grid(t)?;
        if out.shape() != (t.len(), self.len()) {
            *out = DMatrix::zeros(t.len(), self.len());
        }
        let mut z = vec![0.0; self.len()];
        for (j, &tj) in t.iter().enumerate() {
            self.eval_at(tj, &mut z);
            for (i, &v) in z.iter().enumerate() {
                out[(j, i)] = v;
            }
        }
        Ok(())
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
        for (j, &tj) in t.iter().enumerate() {
            self.eval_derivs_at(tj, &mut z, &mut z1, &mut z2);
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

    /// All n+1 values at one t ∈ [0, 1] into `z`.
    fn eval_at(&self, t: Real, z: &mut [Real]) {
        match self.kind {
            BasisKind::Power => {
                let mut p = 1.0;
                for zi in z.iter_mut() {
                    *zi = p;
                    p *= t;
                }
            }
            BasisKind::Bernstein | BasisKind::NBernstein { .. } => self.softmax_at(t, z),
        }
    }

    /// z_i = softmax_i(κ_i + i·ℓ(t)), exact one-hot at the ends.
    fn softmax_at(&self, t: Real, z: &mut [Real]) {
        let n = self.order;
        if t <= 0.0 || t >= 1.0 {
            z.fill(0.0);
            z[if t <= 0.0 { 0 } else { n }] = 1.0;
            return;
        }
        let ell = self.ell(t);
        let mut max = Real::NEG_INFINITY;
        for (i, (zi, kappa)) in z.iter_mut().zip(&self.log_weights).enumerate() {
            *zi = ell.mul_add(i as Real, *kappa);
            max = max.max(*zi);
        }
        let mut sum = 0.0;
        for zi in z.iter_mut() {
            *zi = (*zi - max).exp();
            sum += *zi;
        }
        let inv = 1.0 / sum;
        for zi in z.iter_mut() {
            *zi *= inv;
        }
    }

    /// ℓ(t) = ln t − ln(1−t) + δt/n for t ∈ (0, 1).
    fn ell(&self, t: Real) -> Real {
        t.ln() - (-t).ln_1p() + self.delta_or_zero() * t / self.order as Real
    }

    fn eval_derivs_at(&self, t: Real, z: &mut [Real], z1: &mut [Real], z2: &mut [Real]) {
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
            return;
        }
        // Within 1e-100 of t = 0 the end-point expansion is exact in f64 (and ℓ′² would
        // overflow); 1 − t is never that small for t < 1 in f64.
        const END: Real = 1e-100;
        if t <= END || t >= 1.0 {
            let at_one = t >= 1.0;
            self.softmax_at(if at_one { 1.0 } else { 0.0 }, z);
            self.endpoint_derivatives(at_one, z1, z2);
            return;
        }
        self.softmax_at(t, z);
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

/// ln C(n, i) for i = 0…n from a running sum of logarithms (ln Γ at integers).
pub fn log_binomials(n: usize) -> Vec<Real> {
    let mut log_fact = Vec::with_capacity(n + 1);
    let mut acc = 0.0;
    log_fact.push(0.0);
    for k in 1..=n {
        acc += (k as Real).ln();
        log_fact.push(acc);
    }
    (0..=n)
        .map(|i| log_fact[n] - log_fact[i] - log_fact[n - i])
        .collect()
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
