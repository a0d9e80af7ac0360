//! Encoding manipulability μ_A = s_max / s_min (SPEC §5, eq. 20).

use crate::basis::Basis;
use crate::demo::uniform_grid;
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
    let cols = basis.columns(&uniform_grid(samples))?;
    // QR first so the SVD works on the small (n+1)² triangle.
    let r = cols.qr().r();
    let s = r.singular_values();
    let max = s.max();
    let min = s.min();
    if !(max.is_finite() && min.is_finite()) {
        return Err(CoreError::Numerical("singular values are not finite"));
    }
    Ok(if min > 0.0 { max / min } else { Real::INFINITY })
}
