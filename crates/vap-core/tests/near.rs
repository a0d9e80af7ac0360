//! The near fit: every inner VAP within reach of its path (docs/method.md §14).
#![allow(clippy::unwrap_used)] // test helpers: a failure is a test failure
#![allow(clippy::float_cmp)] // the reported reach is the measured one, to the bit

use nalgebra::DMatrix;
use proptest::prelude::*;
use vap_core::basis::Basis;
use vap_core::encode::{Endpoints, encode};
use vap_core::near::{NearOptions, encode_near, encode_near_auto, reach};
use vap_core::{CoreError, Demonstration};

/// A random smooth 2-D curve: a sum of sinusoids plus a sharp kink at `kink`.
fn curve(m: usize, coef: &[f64], kink: f64) -> Demonstration {
    let f = DMatrix::from_fn(2, m, |c, j| {
        let t = j as f64 / (m - 1) as f64;
        let mut v = if c == 0 { t } else { 0.0 };
        for (h, a) in coef.iter().enumerate() {
            let w = (h + 1) as f64 * std::f64::consts::PI;
            v += if c == 0 {
                a * (w * t).sin()
            } else {
                a * (w * t + 0.3 * h as f64).cos()
            };
        }
        if c == 1 {
            v += 2.0 * (t - kink).abs();
        }
        v
    });
    Demonstration::uniform("random", vec!["x".into(), "y".into()], 2.0, f).unwrap()
}

fn coef_strategy() -> impl Strategy<Value = Vec<f64>> {
    prop::collection::vec(-0.5f64..0.5, 1..6)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(40))]

    #[test]
    fn near_fit_keeps_every_vap_within_reach(
        coef in coef_strategy(), kink in 0.1f64..0.9, n in 3usize..16,
        log_delta in -1.0f64..3.5, r in 0.02f64..0.3, paper in any::<bool>(), bern in any::<bool>(),
    ) {
        let demo = curve(240, &coef, kink);
        let basis = if bern { Basis::bernstein(n) } else { Basis::nbernstein(n, 10f64.powf(log_delta)) }.unwrap();
        let endpoints = if paper { Endpoints::Paper } else { Endpoints::Pinned };
        let enc = encode_near(&demo, &basis, endpoints, &NearOptions::with_reach(r)).unwrap();
        let got = reach(enc.points(), demo.positions());
        prop_assert!(got <= r * (1.0 + 1e-9), "reach {got} > {r} (n={n}, basis {basis:?}, {endpoints:?})");
        let free = encode(&demo, &basis, endpoints).unwrap();
        // Pinned: a constrained least-squares optimum cannot beat the free one.
        if !paper {
            prop_assert!(enc.error().l2 >= free.error().l2 * (1.0 - 1e-9));
        }
        // The ends are the end samples either way.
        let f = demo.positions();
        prop_assert_eq!(enc.source(), vec![f[(0, 0)], f[(1, 0)]]);
        prop_assert_eq!(enc.sink(), vec![f[(0, 239)], f[(1, 239)]]);
    }

    #[test]
    fn near_fit_is_the_free_fit_when_that_is_near(
        coef in coef_strategy(), kink in 0.1f64..0.9, n in 3usize..16, log_delta in -1.0f64..3.5,
    ) {
        let demo = curve(200, &coef, kink);
        let basis = Basis::nbernstein(n, 10f64.powf(log_delta)).unwrap();
        let free = encode(&demo, &basis, Endpoints::Pinned).unwrap();
        let r = reach(free.points(), demo.positions());
        let near = encode_near(&demo, &basis, Endpoints::Pinned, &NearOptions::with_reach(r)).unwrap();
        prop_assert_eq!(near, free);
    }

    #[test]
    fn error_does_not_rise_as_the_reach_grows(
        coef in coef_strategy(), kink in 0.1f64..0.9, n in 3usize..14, log_delta in -1.0f64..3.0,
        r1 in 0.01f64..0.2, grow in 1.0f64..3.0,
    ) {
        // One convex problem per reach (no re-anchoring): the larger reach's set contains the
        // smaller one's, so its optimum is at least as good (to the solver's tolerance).
        let demo = curve(200, &coef, kink);
        let basis = Basis::nbernstein(n, 10f64.powf(log_delta)).unwrap();
        let opts = |r| NearOptions { reanchor: 0, max_iters: 20_000, tol: 1e-10, ..NearOptions::with_reach(r) };
        let small = encode_near(&demo, &basis, Endpoints::Pinned, &opts(r1)).unwrap();
        let large = encode_near(&demo, &basis, Endpoints::Pinned, &opts(r1 * grow)).unwrap();
        prop_assert!(
            large.error().l2 <= small.error().l2 * (1.0 + 1e-6),
            "r {r1} → {}: l2 {} → {}", r1 * grow, small.error().l2, large.error().l2
        );
    }
}

#[test]
fn near_auto_is_near_and_close_to_the_free_error_on_a_sharp_turn() {
    let demo = curve(600, &[0.3, -0.2, 0.1], 0.55);
    let (free, _) = vap_core::delta::encode_auto(&demo, 20, Endpoints::Pinned).unwrap();
    let (near, report) =
        encode_near_auto(&demo, 20, Endpoints::Pinned, &NearOptions::default()).unwrap();
    assert!(report.reach <= 0.1, "reach {}", report.reach);
    assert_eq!(report.reach, reach(near.points(), demo.positions()));
    assert!(near.error().l2 >= free.error().l2 * (1.0 - 1e-9));
    assert!(
        near.error().l2 <= 1.5 * free.error().l2,
        "near {} against free {}",
        near.error().l2,
        free.error().l2
    );
}

#[test]
fn near_auto_returns_the_free_fit_when_it_is_near() {
    // A gentle arc at low order: the free fit's VAPs sit near the path already.
    let f = DMatrix::from_fn(2, 300, |c, j| {
        let a = j as f64 / 299.0 * 1.2;
        if c == 0 { a.cos() } else { a.sin() }
    });
    let demo = Demonstration::uniform("arc", vec!["x".into(), "y".into()], 1.0, f).unwrap();
    let (free, _) = vap_core::delta::encode_auto(&demo, 4, Endpoints::Pinned).unwrap();
    assert!(reach(free.points(), demo.positions()) <= 0.1);
    let (near, report) =
        encode_near_auto(&demo, 4, Endpoints::Pinned, &NearOptions::default()).unwrap();
    assert!(report.free_was_near);
    assert_eq!(near, free);
}

#[test]
fn the_power_basis_and_a_bad_reach_are_refused_with_their_reason() {
    let demo = curve(100, &[0.2], 0.5);
    let power = Basis::new(vap_core::BasisKind::Power, 8).unwrap();
    let err = encode_near(&demo, &power, Endpoints::Pinned, &NearOptions::default()).unwrap_err();
    assert!(
        matches!(err, CoreError::InvalidOption { .. }) && err.to_string().contains("power basis"),
        "{err}"
    );
    let basis = Basis::bernstein(8).unwrap();
    let err = encode_near(
        &demo,
        &basis,
        Endpoints::Pinned,
        &NearOptions::with_reach(f64::NAN),
    )
    .unwrap_err();
    assert!(
        matches!(err, CoreError::InvalidParameter { what: "reach", .. }),
        "{err}"
    );
}
