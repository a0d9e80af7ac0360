//! Fitting the attention timing (docs/method.md §16): the warp (s, k) of [`Timing`] searched
//! jointly with δ.

use nalgebra::DMatrix;

use crate::basis::Basis;
use crate::delta::AutoDelta;
use crate::encode::{Encoder, Encoding, Endpoints};
use crate::timing::{MAX_ENDS, MAX_SKEW, Timing};
use crate::{CoreError, Demonstration, Real, Result};

/// Fits a search makes at most by default (the uniform start included).
pub const DEFAULT_EVALUATIONS: usize = 40;

/// What [`search_timing`] found.
#[derive(Debug, Clone, PartialEq)]
pub struct TimingResult {
    /// The timing of least error.
    pub timing: Timing,
    /// δ at that timing (searched, or the δ given).
    pub delta: Option<Real>,
    /// ‖F − P·A(u(t))‖_F there.
    pub l2: Real,
    /// The error of the uniform timing (the search's start), for the gain.
    pub uniform_l2: Real,
    /// Fits made (each a δ search under automatic δ).
    pub evaluations: usize,
}

/// The warped timing of least error for `f` (d × m) at normalised times `t`: (s, k) by
/// Nelder–Mead from the uniform timing inside |s| ≤ [`MAX_SKEW`], |k| ≤ [`MAX_ENDS`], each
/// point's error the least over δ (`basis` = `None`: N-Bernstein of `order`, δ searched) or
/// that of the fixed `basis`. At most `max_evaluations` fits; deterministic.
///
/// The uniform timing is the first point evaluated, so the result is never worse than it.
pub fn search_timing(
    encoder: &mut Encoder,
    order: usize,
    basis: Option<&Basis>,
    endpoints: Endpoints,
    t: &[Real],
    f: &DMatrix<Real>,
    max_evaluations: usize,
) -> Result<TimingResult> {
    let evaluations = std::cell::Cell::new(0usize);
    let mut fit = |p: [Real; 2]| -> Result<(Real, Option<Real>)> {
        evaluations.set(evaluations.get() + 1);
        let timing = Timing::warped(
            p[0].clamp(-MAX_SKEW, MAX_SKEW),
            p[1].clamp(-MAX_ENDS, MAX_ENDS),
        )?;
        let u = timing.warp_all(t);
        match basis {
            Some(b) => Ok((encoder.l2_error(b, endpoints, &u, f)?, None)),
            None => {
                let found = AutoDelta::new(order)
                    .endpoints(endpoints)
                    .search(encoder, &u, f)?;
                Ok((found.l2, Some(found.delta)))
            }
        }
    };
    let clamp = |p: [Real; 2]| {
        [
            p[0].clamp(-MAX_SKEW, MAX_SKEW),
            p[1].clamp(-MAX_ENDS, MAX_ENDS),
        ]
    };
    let start = [0.0, 0.0];
    let (uniform_l2, uniform_delta) = fit(start)?;
    let mut simplex: Vec<([Real; 2], Real, Option<Real>)> =
        vec![(start, uniform_l2, uniform_delta)];
    for p in [[0.6, 0.0], [0.0, 0.3]] {
        let (e, d) = fit(p)?;
        simplex.push((p, e, d));
    }
    let order_simplex = |s: &mut Vec<([Real; 2], Real, Option<Real>)>| {
        s.sort_by(|a, b| a.1.total_cmp(&b.1));
    };
    order_simplex(&mut simplex);
    while evaluations.get() + 2 <= max_evaluations {
        let [best, mid, worst] = [simplex[0], simplex[1], simplex[2]];
        let size = (0..2)
            .map(|i| {
                (worst.0[i] - best.0[i])
                    .abs()
                    .max((mid.0[i] - best.0[i]).abs())
            })
            .fold(0.0, Real::max);
        if size < 1e-3 || worst.1 - best.1 <= 1e-9 * best.1.max(Real::MIN_POSITIVE) {
            break;
        }
        let centroid = [0.5 * (best.0[0] + mid.0[0]), 0.5 * (best.0[1] + mid.0[1])];
        let along = |a: Real| {
            clamp([
                centroid[0] + a * (centroid[0] - worst.0[0]),
                centroid[1] + a * (centroid[1] - worst.0[1]),
            ])
        };
        let reflected = along(1.0);
        let (er, dr) = fit(reflected)?;
        if er < best.1 {
            let expanded = along(2.0);
            let (ee, de) = fit(expanded)?;
            simplex[2] = if ee < er {
                (expanded, ee, de)
            } else {
                (reflected, er, dr)
            };
        } else if er < mid.1 {
            simplex[2] = (reflected, er, dr);
        } else {
            let contracted = along(if er < worst.1 { 0.5 } else { -0.5 });
            let (ec, dc) = fit(contracted)?;
            if ec < worst.1.min(er) {
                simplex[2] = (contracted, ec, dc);
            } else {
                // Shrink toward the best point.
                for vertex in simplex.iter_mut().skip(1) {
                    let p = vertex.0;
                    let shrunk = [0.5 * (p[0] + best.0[0]), 0.5 * (p[1] + best.0[1])];
                    let (e, d) = fit(shrunk)?;
                    *vertex = (shrunk, e, d);
                }
            }
        }
        order_simplex(&mut simplex);
    }
    let (p, l2, delta) = simplex[0];
    // The start is the one vertex with both parameters exactly zero.
    let timing = if p[0].to_bits() == 0 && p[1].to_bits() == 0 {
        Timing::Uniform
    } else {
        Timing::warped(p[0], p[1])?
    };
    Ok(TimingResult {
        timing,
        delta,
        l2,
        uniform_l2,
        evaluations: evaluations.get(),
    })
}

/// `demo`'s samples at their warped times u(t) (same start and duration, orientation kept):
/// fitting any basis to it fits that basis under `timing` — how the near fit (§14) is made at a
/// found timing.
pub fn warped_demonstration(demo: &Demonstration, timing: Timing) -> Result<Demonstration> {
    if timing.is_uniform() {
        return Ok(demo.clone());
    }
    let start = demo.times_secs()[0];
    let span = demo.duration_secs();
    let u = timing.warp_all(&demo.t_norm());
    let warped = Demonstration::new(
        demo.name(),
        demo.dims().to_vec(),
        u.iter().map(|&u| start + u * span).collect(),
        demo.positions().clone(),
    )?;
    match demo.orientation() {
        Some(o) => warped.with_orientation(*o),
        None => Ok(warped),
    }
}

/// `demo` encoded with the warped timing of least error ([`search_timing`], at most
/// [`DEFAULT_EVALUATIONS`] fits): N-Bernstein of `order` with δ searched jointly when `basis`
/// is `None`, else the fixed `basis`.
pub fn encode_warped(
    demo: &Demonstration,
    order: usize,
    basis: Option<&Basis>,
    endpoints: Endpoints,
) -> Result<(Encoding, TimingResult)> {
    let mut encoder = Encoder::new();
    let t = demo.t_norm();
    let f = demo.positions();
    let found = search_timing(
        &mut encoder,
        order,
        basis,
        endpoints,
        &t,
        f,
        DEFAULT_EVALUATIONS,
    )?;
    let fitted_basis = match (basis, found.delta) {
        (Some(b), _) => b.clone(),
        (None, Some(delta)) => Basis::nbernstein(order, delta)?,
        (None, None) => return Err(CoreError::Numerical("the timing search found no δ")),
    };
    let u = found.timing.warp_all(&t);
    let encoding = encoder
        .encode(&fitted_basis, endpoints, &u, f)?
        .with_timing(found.timing);
    Ok((encoding, found))
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

    /// A movement whose detail is all late: a slow approach, then fast wiggles near the end.
    fn late_detail(m: usize) -> (Vec<Real>, DMatrix<Real>) {
        let t: Vec<Real> = (0..m).map(|j| j as Real / (m - 1) as Real).collect();
        let f = DMatrix::from_fn(2, m, |c, j| {
            let s = t[j];
            if c == 0 {
                s
            } else {
                0.2 * s + 0.3 * (14.0 * s * s * s).sin() * s * s
            }
        });
        (t, f)
    }

    #[test]
    fn the_warped_timing_is_never_worse_than_uniform_and_helps_late_detail() {
        let (t, f) = late_detail(600);
        let mut encoder = Encoder::new();
        let found = search_timing(&mut encoder, 12, None, Endpoints::Pinned, &t, &f, 40).unwrap();
        assert!(found.l2 <= found.uniform_l2);
        assert!(found.evaluations <= 40);
        // Detail late: the VAPs crowd late, which a uniform timing cannot do, and the error
        // falls by far.
        let Timing::Warped { skew, .. } = found.timing else {
            panic!("expected a warp, got {:?}", found.timing);
        };
        assert!(skew > 0.0, "skew {skew}");
        let tau = found.timing.attention_times(12);
        assert!(tau[6] > 0.5, "{tau:?}");
        assert!(
            found.l2 < 0.7 * found.uniform_l2,
            "{} vs {}",
            found.l2,
            found.uniform_l2
        );
        // Deterministic.
        let again =
            search_timing(&mut Encoder::new(), 12, None, Endpoints::Pinned, &t, &f, 40).unwrap();
        assert_eq!(again, found);
        // The encoding decodes to the error the search found, at the samples.
        let demo =
            Demonstration::new("late", vec!["x".into(), "y".into()], t.clone(), f.clone()).unwrap();
        let (enc, result) = encode_warped(&demo, 12, None, Endpoints::Pinned).unwrap();
        assert_eq!(result, found);
        let measured = enc.error_against(&t, &f).unwrap();
        assert!((measured.l2 - found.l2).abs() < 1e-9 * found.l2);
        // Ends pinned exactly.
        let curve = enc.decode(&[0.0, 1.0]).unwrap();
        assert_eq!(curve.column(0), f.column(0));
        assert_eq!(curve.column(1), f.column(t.len() - 1));
        // A fixed Bernstein basis gets a warp too, never worse than uniform.
        let bern = Basis::bernstein(12).unwrap();
        let fixed = search_timing(
            &mut Encoder::new(),
            12,
            Some(&bern),
            Endpoints::Pinned,
            &t,
            &f,
            40,
        )
        .unwrap();
        assert!(fixed.l2 <= fixed.uniform_l2 && fixed.delta.is_none());
    }

    #[test]
    fn warped_derivatives_match_finite_differences_of_the_curve() {
        let (t, f) = late_detail(300);
        let demo = Demonstration::new("late", vec!["x".into(), "y".into()], t, f).unwrap();
        let (enc, _) = encode_warped(&demo, 10, None, Endpoints::Pinned).unwrap();
        let grid: Vec<Real> = (1..100).map(|j| j as Real / 100.0).collect();
        let d = enc.decode_with_derivatives(&grid, 2.0).unwrap();
        let h = 1e-5;
        for (j, &s) in grid.iter().enumerate() {
            let p = enc.decode(&[s - h, s, s + h]).unwrap();
            for c in 0..2 {
                let v = (p[(c, 2)] - p[(c, 0)]) / (2.0 * h) / 2.0;
                let a = (p[(c, 2)] - 2.0 * p[(c, 1)] + p[(c, 0)]) / (h * h) / 4.0;
                assert!(
                    (d.velocity[(c, j)] - v).abs() < 1e-5 * (1.0 + v.abs()),
                    "v at {s}"
                );
                assert!(
                    (d.acceleration[(c, j)] - a).abs() < 1e-2 * (1.0 + a.abs()),
                    "a at {s}"
                );
            }
        }
    }
}
