//! Encoding manipulability μ_A = s_max / s_min (docs/method.md §5, eq. 20), for the VAP bases and the
//! DMP forcing basis.

use nalgebra::DMatrix;

use crate::basis::Basis;
use crate::demo::uniform_grid;
use crate::dmp::{DmpParams, ForcingBasis};
use crate::{CoreError, Real, Result};

/// The number of uniform samples used unless told otherwise.
pub const DEFAULT_SAMPLES: usize = 1000;

/// μ_A = s_max/s_min of the basis matrix A on `samples` uniform points of [0, 1].
///
/// Computed from the singular values of Aᵀ (m × (n+1)) — no Gram matrix. An exactly singular
/// basis (fewer samples than functions) is [`CoreError::TooFewSamples`]; a numerically singular
/// one gives +∞.
///
/// ```
/// # use vap_core::{basis::Basis, manipulability::manipulability};
/// let mu_b = manipulability(&Basis::bernstein(20)?, 1000)?;
/// let mu_nb = manipulability(&Basis::nbernstein(20, 100.0)?, 1000)?;
/// assert!(mu_nb < mu_b); // the paper's claim: N-Bernstein is better conditioned
/// # Ok::<(), vap_core::CoreError>(())
/// ```
pub fn manipulability(basis: &Basis, samples: usize) -> Result<Real> {
    if samples < basis.len() {
        return Err(CoreError::TooFewSamples {
            order: basis.order(),
            needed: basis.len(),
            samples,
        });
    }
    condition_number(basis.columns(&uniform_grid(samples))?)
}

/// μ = s_max/s_min of the DMP forcing basis Φ (K × m, Φ_kj = x_j·ψ_k(x_j)/Σ_l ψ_l(x_j), docs/method.md §2
/// and §6) on `samples` uniform points of [0, 1], for comparing with VAP bases (Fig. 9).
///
/// Fewer samples than weights is [`CoreError::DmpTooFewSamples`]; a numerically singular basis
/// gives +∞. The phase factor x falls from 1 to e^{−α_x} (0.01 at the default α_x), so the last
/// functions are small and μ is at least of the order of 1/x(1).
///
/// ```
/// # use vap_core::{dmp::DmpParams, manipulability::dmp_manipulability};
/// let mu = dmp_manipulability(&DmpParams::new(20), 1000)?;
/// assert!(mu > 100.0 && mu.is_finite());
/// # Ok::<(), vap_core::CoreError>(())
/// ```
pub fn dmp_manipulability(params: &DmpParams, samples: usize) -> Result<Real> {
    let basis = ForcingBasis::new(params)?;
    if samples < basis.len() {
        return Err(CoreError::DmpTooFewSamples {
            weights: basis.len(),
            samples,
        });
    }
    condition_number(basis.columns(&uniform_grid(samples))?)
}

/// s_max/s_min of an m × k matrix (m ≥ k) from the singular values of its QR triangle.
fn condition_number(cols: DMatrix<Real>) -> Result<Real> {
    // QR first so the SVD works on the small k × k triangle.
    let r = cols.qr().r();
    let s = r.singular_values();
    let max = s.max();
    let min = s.min();
    if !(max.is_finite() && min.is_finite()) {
        return Err(CoreError::Numerical("singular values are not finite"));
    }
    Ok(if min > 0.0 { max / min } else { Real::INFINITY })
}
