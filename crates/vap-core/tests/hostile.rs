//! Numerical hostility: orders up to 200, δ from 1e-6 to 1e9, coincident and nearly constant
//! samples, offsets of 1e9 and scales of 1e-9, one sample per basis function. Every core
//! operation on these must give finite numbers — a refusal fails the test with its message —
//! and what the core does refuse (too few samples, a bad δ, values or time steps beyond f64)
//! it refuses with the error kind and the message users see.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::float_cmp)]

use nalgebra::DMatrix;
use proptest::prelude::*;
use vap_core::clone::{CloneMethod, clone_to_sink};
use vap_core::delta::encode_auto;
use vap_core::dmp::{Dmp, DmpParams};
use vap_core::encode::encode;
use vap_core::manipulability::manipulability;
use vap_core::{Basis, BasisKind, CoreError, Demonstration, Endpoints, Real};

fn finite(m: &DMatrix<Real>) -> bool {
    m.iter().all(|v| v.is_finite())
}

/// A demonstration of `shape` kind: 0 smooth, 1 constant, 2 nearly constant, 3 coincident
/// repeated positions, 4 a step, at `scale` and `offset`.
fn hostile_demo(shape: u8, m: usize, d: usize, scale: Real, offset: Real) -> Demonstration {
    let t: Vec<Real> = (0..m).map(|j| j as Real / (m - 1) as Real * 2.0).collect();
    let f = DMatrix::from_fn(d, m, |i, j| {
        let u = j as Real / (m - 1) as Real;
        let v = match shape {
            0 => (3.0 * u + i as Real).sin(),
            1 => 1.0,
            2 => 1.0 + 1e-13 * u,
            3 => ((j / 7) as Real).sin(),
            _ => {
                if u < 0.5 {
                    0.0
                } else {
                    1.0
                }
            }
        };
        offset + scale * v
    });
    let dims = (0..d).map(|i| format!("d{i}")).collect();
    Demonstration::new("hostile", dims, t, f).unwrap()
}

/// Runs every operation and asserts each gives finite numbers. Every input made here is within
/// what the core encodes (m ≥ n + 1, |values| ≤ 2e9, δ in [1e-6, 1e9], n ≤ 200): a refusal of
/// any of them is a bug, and fails with the error the user would see.
fn exercise(demo: &Demonstration, order: usize, delta: Real) {
    let kinds = [
        BasisKind::Bernstein,
        BasisKind::NBernstein { delta },
        BasisKind::Power,
    ];
    let m = demo.sample_count();
    for kind in kinds {
        let at = format!("{kind:?}, n = {order}, m = {m}");
        let basis = Basis::new(kind, order).unwrap_or_else(|e| panic!("{at}: basis refused: {e}"));
        for endpoints in [Endpoints::Pinned, Endpoints::Paper] {
            let at = format!("{at}, {endpoints:?}");
            let enc = encode(demo, &basis, endpoints)
                .unwrap_or_else(|e| panic!("{at}: encoding refused: {e}"));
            assert!(finite(enc.points()), "{at}: points");
            let e = enc.error();
            assert!(
                e.l2.is_finite() && e.rmse.is_finite() && e.max.is_finite(),
                "{at}: {e:?}"
            );
            let curve = enc.decode(&demo.t_norm()).unwrap();
            assert!(finite(&curve), "{at}: decoded");
            if demo.dim_count() >= 2 {
                let k = enc.curvature(&demo.t_norm()).unwrap();
                assert!(k.iter().all(|v| !v.is_nan()), "{at}: κ is never NaN");
            } else {
                // One dim has no curvature: that refusal, and its message.
                let e = enc.curvature(&demo.t_norm()).unwrap_err();
                assert_eq!(e, CoreError::CurvatureNeedsTwoDims(1), "{at}");
                assert_eq!(
                    e.to_string(),
                    "curvature needs at least 2 dimensions, got 1"
                );
            }
            let sink: Vec<Real> = enc.sink().iter().map(|v| -v + 1.0).collect();
            let c = clone_to_sink(enc.points(), &sink, CloneMethod::Cosine)
                .unwrap_or_else(|e| panic!("{at}: clone refused: {e}"));
            assert!(finite(&c.points) && c.loss.is_finite(), "{at}: clone");
        }
        let mu = manipulability(&basis, m.max(order + 1))
            .unwrap_or_else(|e| panic!("{at}: μ refused: {e}"));
        assert!(
            !mu.is_nan() && mu >= 1.0 - 1e-9,
            "{at}: μ ≥ 1 or +∞, got {mu}"
        );
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn every_operation_gives_finite_numbers(
        shape in 0u8..5,
        d in 1usize..4,
        order in prop_oneof![1usize..12, 190usize..=200],
        extra in 0usize..40,
        delta_exp in -6.0f64..9.0,
        scale_exp in prop_oneof![Just(-9.0f64), Just(0.0), Just(9.0)],
        offset in prop_oneof![Just(0.0f64), Just(1e9), Just(-1e9)],
    ) {
        // From one sample per basis function (m = n + 1) up.
        let m = order + 1 + extra;
        let demo = hostile_demo(shape, m, d, 10f64.powf(scale_exp), offset);
        exercise(&demo, order, 10f64.powf(delta_exp));
    }
}

#[test]
fn delta_extremes_and_the_automatic_search_on_degenerate_data() {
    for shape in 0..5 {
        for (scale, offset) in [(1e-9, 0.0), (1.0, 1e9), (1e9, -1e9)] {
            let demo = hostile_demo(shape, 60, 2, scale, offset);
            for delta in [1e-6, 1e9] {
                exercise(&demo, 20, delta);
            }
            let at = format!("shape {shape}, scale {scale}, offset {offset}");
            let (enc, found) = encode_auto(&demo, 20, Endpoints::Pinned)
                .unwrap_or_else(|e| panic!("{at}: automatic δ refused: {e}"));
            assert!(found.delta.is_finite() && found.delta > 0.0, "{at}");
            assert!(finite(enc.points()), "{at}");
            let dmp = Dmp::fit(&demo, &DmpParams::new(10))
                .unwrap_or_else(|e| panic!("{at}: DMP fit refused: {e}"));
            let e = dmp
                .error_against(&demo.t_norm(), demo.positions())
                .unwrap_or_else(|e| panic!("{at}: DMP error refused: {e}"));
            assert!(e.rmse.is_finite(), "{at}: DMP rmse finite");
        }
    }
    // What the core does refuse, it refuses with its kind and message: too few samples for
    // the order, and a δ that is not positive.
    let demo = hostile_demo(0, 10, 2, 1.0, 0.0);
    let e = encode(&demo, &Basis::bernstein(20).unwrap(), Endpoints::Pinned).unwrap_err();
    assert_eq!(
        e,
        CoreError::TooFewSamples {
            order: 20,
            needed: 21,
            samples: 10
        }
    );
    assert_eq!(
        e.to_string(),
        "order 20 needs at least 21 samples (order + 1), got 10"
    );
    let e = Basis::nbernstein(20, -1.0).unwrap_err();
    assert_eq!(e, CoreError::InvalidDelta(-1.0));
    assert_eq!(e.to_string(), "delta must be positive and finite, got -1");
    let e = Dmp::fit(&demo, &DmpParams::new(20)).unwrap_err();
    assert_eq!(
        e,
        CoreError::DmpTooFewSamples {
            weights: 20,
            samples: 10
        }
    );
    assert_eq!(
        e.to_string(),
        "20 DMP weights need at least 20 samples, got 10"
    );
}

#[test]
fn order_two_hundred_on_exactly_two_hundred_and_one_samples() {
    let demo = hostile_demo(0, 201, 2, 1.0, 0.0);
    for delta in [1e-6, 1.0, 1e3, 1e9] {
        let basis = Basis::nbernstein(200, delta).unwrap();
        let enc = encode(&demo, &basis, Endpoints::Pinned)
            .unwrap_or_else(|e| panic!("δ = {delta}: encoding refused: {e}"));
        assert!(finite(enc.points()), "δ = {delta}");
    }
}

/// A 2-D demonstration at times `t` of a quarter circle of radius `radius`.
fn arc(t: Vec<Real>, radius: Real) -> Demonstration {
    let m = t.len();
    let f = DMatrix::from_fn(2, m, |i, j| {
        let u = j as Real / (m - 1) as Real * std::f64::consts::FRAC_PI_2;
        radius * if i == 0 { u.cos() } else { u.sin() }
    });
    Demonstration::new("arc", vec!["x".into(), "y".into()], t, f).unwrap()
}

#[test]
fn error_measures_of_huge_residuals_do_not_overflow() {
    // Squares of 1e200 overflow f64; the measures themselves do not.
    let r = DMatrix::from_fn(2, 4, |i, _| if i == 0 { 3e200 } else { 4e200 });
    let e = vap_core::ErrorMeasures::of(&r);
    let close = |a: Real, b: Real| (a - b).abs() <= 1e-12 * b;
    assert!(
        close(e.max, 5e200) && close(e.rmse, 5e200) && close(e.l2, 1e201),
        "{e:?}"
    );
    // Ordinary residuals keep their exact values.
    let small = DMatrix::from_fn(1, 2, |_, j| j as Real + 1.0);
    assert_eq!(vap_core::ErrorMeasures::of(&small).l2, 5f64.sqrt());
}

#[test]
fn a_dmp_of_values_near_1e200_has_finite_errors() {
    let demo = arc((0..50).map(|j| j as Real).collect(), 1e200);
    let dmp = Dmp::fit(&demo, &DmpParams::new(5)).unwrap();
    let e = dmp.error_against(&demo.t_norm(), demo.positions()).unwrap();
    assert!(
        e.l2.is_finite() && e.rmse.is_finite() && e.max.is_finite(),
        "{e:?}"
    );
}

#[test]
fn a_time_span_beyond_f64_is_refused_as_such() {
    let m = 200;
    let t: Vec<Real> = (0..m)
        .map(|j| {
            let a = j as Real / (m - 1) as Real;
            -1.7e308 * (1.0 - a) + 1.7e308 * a
        })
        .collect();
    let f = DMatrix::from_fn(1, m, |_, j| j as Real);
    let e = Demonstration::new("wide", vec!["x".into()], t, f).unwrap_err();
    assert_eq!(
        e,
        vap_core::CoreError::TimeSpanTooLarge {
            first: -1.7e308,
            last: 1.7e308
        }
    );
    assert_eq!(
        e.to_string(),
        "the time span from -1.7e308 to 1.7e308 s is too large (its length overflows f64): \
         rescale the time"
    );
}

#[test]
fn subnormal_time_steps_are_called_too_short() {
    let demo = arc((0..50).map(|j| j as Real * 1e-320).collect(), 1.0);
    let want = CoreError::TimeStepsTooShort;
    assert_eq!(
        want.to_string(),
        "time steps are too short (velocities overflow f64): rescale the time, e.g. to seconds"
    );
    let fd = vap_core::geometry::finite_differences(demo.times_secs(), demo.positions());
    assert_eq!(fd.err(), Some(want.clone()), "finite differences");
    assert_eq!(
        Dmp::fit(&demo, &DmpParams::new(5)).err(),
        Some(want),
        "DMP fit"
    );
}
