//! Attention timing (docs/method.md §16): when along the movement each VAP is attended.
//!
//! The bases attend VAP i at t = i/n ([`Timing::Uniform`]). A warped timing evaluates the basis
//! at u(t) instead of t, for a smooth increasing u with u(0) = 0 and u(1) = 1, so VAP i is
//! attended at τ_i = u⁻¹(i/n): the VAPs crowd where u runs fast and spread where it runs
//! slowly, and the same n + 1 points follow a movement whose detail is not spread evenly in
//! time. The curve stays a convex combination of the points (the basis still sums to one),
//! so everything built on the points — handles, cloning, the near fit — is unchanged.
//!
//! The warp has two parameters, u = S_k ∘ M_c:
//!
//! - **skew** s: M_c(t) = t / (t + c(1 − t)), c = e^s, a Möbius map with slopes 1/c at the
//!   start and c at the end (s > 0 moves the attention times later, s < 0 earlier);
//! - **ends** k ∈ (−1, 1): S_k(v) = v − (k / 2π)·sin 2πv, slope 1 − k at both ends and 1 + k
//!   in the middle (k > 0 spreads the VAPs at the ends and crowds them in the middle, k < 0
//!   the reverse).
//!
//! Both are smooth with slopes bounded away from 0 (S′ ≥ 1 − |k|, M′ ≥ min(c, 1/c)), so the
//! decoded velocity and acceleration stay finite; s = k = 0 is the uniform timing exactly.
//! [`crate::attention::search_timing`] fits (s, k) jointly with δ.

use crate::{CoreError, Real, Result};

/// The largest |skew| the search considers: c = e^±3, end slopes 20 : 1.
pub const MAX_SKEW: Real = 3.0;
/// The largest |ends| the search considers (end and middle slopes 19 : 1 at 0.9).
pub const MAX_ENDS: Real = 0.9;

/// When the VAPs are attended.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Timing {
    /// VAP i at t = i/n (the paper's).
    #[default]
    Uniform,
    /// The basis evaluated at u(t) = S_ends(M_skew(t)) (see the module).
    Warped {
        /// s: the Möbius map's log slope ratio, |s| ≤ [`MAX_SKEW`] when searched.
        skew: Real,
        /// k: the sine term's weight, |k| < 1.
        ends: Real,
    },
}

impl Timing {
    /// The name used in files and on the command line: `"uniform"` or `"warped"`.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Uniform => "uniform",
            Self::Warped { .. } => "warped",
        }
    }

    /// A warped timing, checked: finite parameters, |ends| < 1.
    pub fn warped(skew: Real, ends: Real) -> Result<Self> {
        if !skew.is_finite() || skew.abs() > 50.0 {
            return Err(CoreError::NonFinite {
                what: "timing skew (|s| ≤ 50)",
                index: 0,
                value: skew,
            });
        }
        if !(ends.is_finite() && ends.abs() < 1.0) {
            return Err(CoreError::NonFinite {
                what: "timing ends (|k| < 1)",
                index: 1,
                value: ends,
            });
        }
        Ok(Self::Warped { skew, ends })
    }

    /// Whether this is the uniform timing (a warp with s = k = 0 counts as uniform).
    pub fn is_uniform(&self) -> bool {
        match *self {
            Self::Uniform => true,
            Self::Warped { skew, ends } => skew.abs() <= 0.0 && ends.abs() <= 0.0,
        }
    }

    /// u(t), u′(t) and u″(t) at one normalised time (t outside [0, 1] is clamped).
    pub fn warp(&self, t: Real) -> [Real; 3] {
        let Self::Warped { skew, ends } = *self else {
            return [t.clamp(0.0, 1.0), 1.0, 0.0];
        };
        let t = t.clamp(0.0, 1.0);
        let c = skew.exp();
        // M_c and its derivatives: q = t + c(1 − t), M = t/q, M′ = c/q², M″ = −2c(1 − c)/q³.
        let q = t + c * (1.0 - t);
        let m = t / q;
        let dm = c / (q * q);
        let ddm = -2.0 * c * (1.0 - c) / (q * q * q);
        let tau = std::f64::consts::TAU;
        let (sin, cos) = (tau * m).sin_cos();
        let s = m - ends / tau * sin;
        let ds = 1.0 - ends * cos;
        let dds = ends * tau * sin;
        // Exact ends: u(0) = 0 and u(1) = 1 whatever the rounding of sin 2π (t was clamped,
        // so `t >= 1.0` is t = 1 exactly and `t <= 0.0` is t = 0).
        let u = if t <= 0.0 {
            0.0
        } else if t >= 1.0 {
            1.0
        } else {
            s.clamp(0.0, 1.0)
        };
        [u, ds * dm, dds * dm * dm + ds * ddm]
    }

    /// u at every time of `t`.
    pub fn warp_all(&self, t: &[Real]) -> Vec<Real> {
        match self {
            Self::Uniform => t.to_vec(),
            Self::Warped { .. } => t.iter().map(|&t| self.warp(t)[0]).collect(),
        }
    }

    /// The attention times τ_i = u⁻¹(i/n), i = 0 … n (by bisection: u is increasing).
    pub fn attention_times(&self, order: usize) -> Vec<Real> {
        let n = order.max(1) as Real;
        (0..=order)
            .map(|i| {
                let target = i as Real / n;
                if self.is_uniform() || i == 0 || i == order {
                    return target;
                }
                let (mut lo, mut hi) = (0.0, 1.0);
                for _ in 0..60 {
                    let mid = 0.5 * (lo + hi);
                    if self.warp(mid)[0] < target {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                0.5 * (lo + hi)
            })
            .collect()
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

    #[test]
    fn a_warp_is_increasing_exact_at_the_ends_and_its_derivatives_are_right() {
        for (skew, ends) in [
            (0.0, 0.0),
            (1.3, 0.0),
            (-2.9, 0.4),
            (0.7, -0.85),
            (3.0, 0.9),
        ] {
            let w = Timing::warped(skew, ends).unwrap();
            assert_eq!(w.warp(0.0)[0], 0.0);
            assert_eq!(w.warp(1.0)[0], 1.0);
            let mut previous = 0.0;
            for j in 1..=2000 {
                let t = j as Real / 2000.0;
                let [u, du, ddu] = w.warp(t);
                assert!(u > previous, "({skew}, {ends}) at {t}");
                assert!(du > 0.0);
                previous = u;
                if j < 2000 {
                    let h = 1e-6;
                    let fd1 = (w.warp(t + h)[0] - w.warp(t - h)[0]) / (2.0 * h);
                    let fd2 = (w.warp(t + h)[1] - w.warp(t - h)[1]) / (2.0 * h);
                    assert!((du - fd1).abs() < 1e-6 * (1.0 + du), "u′ at {t}");
                    assert!((ddu - fd2).abs() < 1e-5 * (1.0 + ddu.abs()), "u″ at {t}");
                }
            }
            // The attention times invert the warp.
            let tau = w.attention_times(12);
            assert_eq!((tau[0], tau[12]), (0.0, 1.0));
            for (i, &t) in tau.iter().enumerate() {
                assert!((w.warp(t)[0] - i as Real / 12.0).abs() < 1e-12);
            }
        }
        // s = k = 0 is the uniform timing exactly.
        let flat = Timing::warped(0.0, 0.0).unwrap();
        assert!(flat.is_uniform());
        for j in 0..=100 {
            let t = j as Real / 100.0;
            assert_eq!(flat.warp(t)[0], t);
        }
        assert!(Timing::warped(0.0, 1.0).is_err());
        assert!(Timing::warped(Real::NAN, 0.0).is_err());
    }
}
