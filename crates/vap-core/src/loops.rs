//! Synthetic repeated movements for the periodic encoding (docs/method.md §17): what its tests,
//! `vap reproduce`'s periodic table and the gallery's loop example are measured on.
//!
//! Each is sampled at [`RATE_HZ`] with a period of [`PERIOD_SECS`]; a single cycle includes its
//! closing sample (the first sample repeated at t = T), as a closed recording is stored.
//! Tremor is a sum of three incommensurate sines at 8–12 Hz (tenths of a millimetre), the same
//! every run.

use nalgebra::DMatrix;

use crate::{Demonstration, Real, Result};

/// Samples per second.
pub const RATE_HZ: Real = 100.0;
/// The period of every loop, in seconds.
pub const PERIOD_SECS: Real = 2.0;
/// Cycles of the multi-cycle loop.
pub const MULTI_CYCLES: usize = 3;

const TAU: Real = std::f64::consts::TAU;

/// Physiological tremor at time t (mm), different per dim.
fn tremor(t: Real, dim: usize, amplitude: Real) -> Real {
    let s = dim as Real * 1.7;
    amplitude
        * (0.5 * (TAU * 9.3 * t + s).sin()
            + 0.3 * (TAU * 11.1 * t + 2.0 * s).sin()
            + 0.2 * (TAU * 8.2 * t + 0.5 + s).sin())
}

/// A loop given by its position at phase φ ∈ [0, 1): `cycles` cycles, plus the closing sample.
fn sampled(
    name: &str,
    cycles: usize,
    tremor_mm: Real,
    at: impl Fn(Real) -> [Real; 2],
) -> Result<Demonstration> {
    let m = (cycles as Real * PERIOD_SECS * RATE_HZ).round() as usize + 1;
    let t: Vec<Real> = (0..m).map(|j| j as Real / RATE_HZ).collect();
    let f = DMatrix::from_fn(2, m, |c, j| {
        let phase = (t[j] / PERIOD_SECS).rem_euclid(1.0);
        // The closing sample of a cycle is its first: phase 1 ≡ 0 exactly.
        let p = at(if j + 1 == m { 0.0 } else { phase });
        let wobble = if j + 1 == m {
            tremor(0.0, c, tremor_mm)
        } else {
            tremor(t[j], c, tremor_mm)
        };
        p[c] + wobble
    });
    Demonstration::new(name, vec!["x".into(), "y".into()], t, f)
}

/// A circle of radius 30 mm with tremor.
pub fn circle() -> Result<Demonstration> {
    sampled("circle with tremor", 1, 0.3, |p| {
        [30.0 * (TAU * p).cos(), 30.0 * (TAU * p).sin()]
    })
}

/// A figure-eight (Gerono's lemniscate), 60 × 30 mm.
pub fn figure_eight() -> Result<Demonstration> {
    sampled("figure-eight", 1, 0.1, |p| {
        [30.0 * (TAU * p).sin(), 15.0 * (2.0 * TAU * p).sin()]
    })
}

/// A rounded square (a superellipse of exponent 10, 50 mm across): near-sharp corners.
pub fn rounded_square() -> Result<Demonstration> {
    sampled("rounded square", 1, 0.1, |p| {
        let (s, c) = (TAU * p).sin_cos();
        let e = 2.0 / 10.0;
        [
            25.0 * c.signum() * c.abs().powf(e),
            25.0 * s.signum() * s.abs().powf(e),
        ]
    })
}

/// A suturing-like loop (a circle with a second-harmonic bulge) repeated
/// [`MULTI_CYCLES`] times, with tremor: the period is to be estimated.
pub fn multi_cycle() -> Result<Demonstration> {
    sampled("multi-cycle loop", MULTI_CYCLES, 0.3, |p| {
        let a = TAU * p;
        [
            20.0 * a.cos() + 6.0 * (2.0 * a).cos(),
            14.0 * a.sin() + 4.0 * (2.0 * a).sin(),
        ]
    })
}

/// All four, with the number of cycles each holds.
pub fn all() -> Result<Vec<(Demonstration, usize)>> {
    Ok(vec![
        (circle()?, 1),
        (figure_eight()?, 1),
        (rounded_square()?, 1),
        (multi_cycle()?, MULTI_CYCLES),
    ])
}
