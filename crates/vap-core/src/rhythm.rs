//! Baselines for periodic movements (docs/method.md §17): a Fourier series and the rhythmic DMP,
//! fitted to the same phases as the periodic VAPs, so the comparison is at equal parameters.
//!
//! - **Fourier**: a₀ + Σ_{k≤K} (a_k cos 2πkφ + b_k sin 2πkφ), 2K + 1 numbers per dim, least
//!   squares by SVD.
//! - **Rhythmic DMP** (Ijspeert et al. 2013): τ²ÿ + α τẏ + αβ (y − g) = f(φ), φ̇ = 1/τ,
//!   τ = T/2π, f = Σ ψ_i w_i / Σ ψ_i with ψ_i = exp(h (cos(φ − c_i) − 1)), K centres c_i = 2πi/K,
//!   α = 25, β = α/4; K weights and g per dim. Its steady state — what the DMP traces once its
//!   transient has died out — is linear in (w, g): y = g + Σ w_i (L ψ̃_i), L the periodic
//!   inverse of the operator (in phase: y″ + α y′ + αβ y), applied to each normalised basis
//!   function through its Fourier series (harmonic k scaled by 1/(αβ − k² + iαk)). The weights
//!   are fitted to the positions (the trajectory fit, the strongest fair variant: fitting the
//!   forcing term to finite-difference accelerations is worse for the same parameters), and
//!   the width h is the best of a small grid per demonstration.

use nalgebra::DMatrix;

use crate::{CoreError, Real, Result};

const TAU: Real = std::f64::consts::TAU;

/// The rhythmic DMP's gains (the discrete DMP's defaults, docs/method.md §6).
pub const ALPHA: Real = 25.0;
/// β = α/4: critically damped.
pub const BETA: Real = ALPHA / 4.0;
/// Uniform phases on which each forcing basis function's Fourier series is taken.
const GRID: usize = 512;
/// Widths h / K tried for the rhythmic DMP.
const WIDTHS: [Real; 4] = [0.5, 1.0, 2.5, 5.0];

/// Least squares of `f` (d × m) on the columns of `design` (m × k) by SVD: ‖F − C·designᵀ‖_F.
fn least_squares(design: &DMatrix<Real>, f: &DMatrix<Real>) -> Result<Real> {
    let svd = design.clone().svd(true, true);
    let tolerance =
        Real::EPSILON * design.nrows().max(design.ncols()) as Real * svd.singular_values.max();
    let coeffs = svd
        .solve(&f.transpose(), tolerance)
        .map_err(|_| CoreError::Numerical("a baseline's least-squares solve failed"))?;
    let l2 = (f - (design * coeffs).transpose()).norm();
    if l2.is_finite() {
        Ok(l2)
    } else {
        Err(CoreError::Numerical("a baseline's fit overflowed"))
    }
}

/// The l2 error of the Fourier series with `harmonics` harmonics fitted to `f` at `phases`.
pub fn fourier_l2(phases: &[Real], f: &DMatrix<Real>, harmonics: usize) -> Result<Real> {
    let k = 2 * harmonics + 1;
    if phases.len() < k || f.ncols() != phases.len() {
        return Err(CoreError::SizeMismatch {
            what: "samples vs Fourier coefficients",
            expected: k,
            got: phases.len(),
        });
    }
    let design = DMatrix::from_fn(phases.len(), k, |j, c| match c {
        0 => 1.0,
        c if c % 2 == 1 => (TAU * c.div_ceil(2) as Real * phases[j]).cos(),
        c => (TAU * (c / 2) as Real * phases[j]).sin(),
    });
    least_squares(&design, f)
}

/// The steady-state responses of the rhythmic DMP's K normalised forcing functions at `phases`
/// (m × K), width h.
fn dmp_responses(phases: &[Real], weights: usize, h: Real) -> DMatrix<Real> {
    // ψ̃_i on the uniform grid, normalised (log-sum-exp for any h).
    let psi = DMatrix::from_fn(GRID, weights, |g, i| {
        let phi = TAU * g as Real / GRID as Real;
        let s: Vec<Real> = (0..weights)
            .map(|c| h * ((phi - TAU * c as Real / weights as Real).cos() - 1.0))
            .collect();
        let top = s.iter().copied().fold(Real::NEG_INFINITY, Real::max);
        let total: Real = s.iter().map(|v| (v - top).exp()).sum();
        (s[i] - top).exp() / total
    });
    let half = GRID / 2;
    let mut out = DMatrix::zeros(phases.len(), weights);
    for i in 0..weights {
        // Fourier coefficients c_k of ψ̃_i, k = 0 … GRID/2 (real signal).
        let coeffs: Vec<(Real, Real)> = (0..=half)
            .map(|k| {
                let (mut re, mut im) = (0.0, 0.0);
                for g in 0..GRID {
                    let a = TAU * (k * g) as Real / GRID as Real;
                    re += psi[(g, i)] * a.cos();
                    im -= psi[(g, i)] * a.sin();
                }
                (re / GRID as Real, im / GRID as Real)
            })
            .collect();
        // Each harmonic through H_k = 1/(αβ − k² + iαk); the response summed at each phase.
        let response: Vec<(Real, Real)> = coeffs
            .iter()
            .enumerate()
            .map(|(k, &(re, im))| {
                let k = k as Real;
                let (hr, hi) = (ALPHA * BETA - k * k, ALPHA * k);
                let den = hr * hr + hi * hi;
                // (re + i im) / (hr + i hi)
                ((re * hr + im * hi) / den, (im * hr - re * hi) / den)
            })
            .collect();
        for (j, &phase) in phases.iter().enumerate() {
            let phi = TAU * phase;
            let mut y = response[0].0;
            for (k, &(re, im)) in response.iter().enumerate().skip(1) {
                // Both ±k (a real signal); the Nyquist term once.
                let factor = if 2 * k == GRID { 1.0 } else { 2.0 };
                let a = k as Real * phi;
                y += factor * (re * a.cos() - im * a.sin());
            }
            out[(j, i)] = y;
        }
    }
    out
}

/// The l2 error of the trajectory-fitted rhythmic DMP with `weights` forcing weights per dim (and
/// its anchor g) at `phases`, the best over a few widths; returns (l2, h).
pub fn rhythmic_dmp_l2(phases: &[Real], f: &DMatrix<Real>, weights: usize) -> Result<(Real, Real)> {
    if weights < 2 || phases.len() < weights + 1 || f.ncols() != phases.len() {
        return Err(CoreError::SizeMismatch {
            what: "samples vs rhythmic DMP weights (at least 2)",
            expected: weights + 1,
            got: phases.len(),
        });
    }
    let mut best = (Real::INFINITY, 0.0);
    for &w in &WIDTHS {
        let h = w * weights as Real;
        let responses = dmp_responses(phases, weights, h);
        // The anchor g: a constant column (the response to αβ·g is g).
        let design = DMatrix::from_fn(phases.len(), weights + 1, |j, c| {
            if c == 0 { 1.0 } else { responses[(j, c - 1)] }
        });
        let l2 = least_squares(&design, f)?;
        if l2 < best.0 {
            best = (l2, h);
        }
    }
    Ok(best)
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

    #[test]
    fn fourier_reproduces_its_own_harmonics_and_the_dmp_its_own_steady_state() {
        let phases: Vec<Real> = (0..300).map(|j| j as Real / 300.0).collect();
        let f = DMatrix::from_fn(2, 300, |c, j| {
            let p = TAU * phases[j];
            if c == 0 {
                1.0 + p.cos() - 0.3 * (3.0 * p).sin()
            } else {
                0.5 * (2.0 * p).sin()
            }
        });
        assert!(fourier_l2(&phases, &f, 3).unwrap() < 1e-10);
        assert!(fourier_l2(&phases, &f, 2).unwrap() > 0.1);
        // A curve the DMP makes itself (its steady state under some weights) is fitted exactly.
        let r = dmp_responses(&phases, 6, 2.5 * 6.0);
        let w = [1.0, -2.0, 0.5, 3.0, 0.0, -1.0];
        let y = DMatrix::from_fn(1, 300, |_, j| {
            0.7 + (0..6).map(|i| w[i] * r[(j, i)]).sum::<Real>()
        });
        let (l2, _) = rhythmic_dmp_l2(&phases, &y, 6).unwrap();
        assert!(l2 < 1e-9, "{l2}");
        // The response satisfies the DMP's equation: y″ + αy′ + αβ y = ψ̃ (central differences).
        let fine: Vec<Real> = (0..2000).map(|j| j as Real / 2000.0).collect();
        let r = dmp_responses(&fine, 5, 12.5);
        let dphi = TAU / 2000.0;
        let h = 12.5;
        for j in [10, 500, 1500] {
            let y = |k: usize| r[(k, 2)];
            let d1 = (y(j + 1) - y(j - 1)) / (2.0 * dphi);
            let d2 = (y(j + 1) - 2.0 * y(j) + y(j - 1)) / (dphi * dphi);
            let phi = TAU * fine[j];
            let s: Vec<Real> = (0..5)
                .map(|c| h * ((phi - TAU * c as Real / 5.0).cos() - 1.0))
                .collect();
            let total: Real = s.iter().map(|v| v.exp()).sum();
            let psi = s[2].exp() / total;
            let lhs = d2 + ALPHA * d1 + ALPHA * BETA * y(j);
            assert!((lhs - psi).abs() < 1e-4, "{lhs} vs {psi}");
        }
    }
}
