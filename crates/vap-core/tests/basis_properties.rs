//! Properties of the bases that every caller relies on (docs/method.md §2).
#![allow(clippy::float_cmp)] // exact endpoint values are the property under test
#![allow(clippy::unwrap_used)] // test helpers: a failure is a test failure

use nalgebra::DMatrix;
use proptest::prelude::*;
use vap_core::basis::{Basis, BasisKind};

/// δ log-uniform in [1e-3, 1e6].
fn delta_strategy() -> impl Strategy<Value = f64> {
    (-3.0f64..=6.0).prop_map(|e| 10f64.powf(e))
}

fn grid_strategy() -> impl Strategy<Value = Vec<f64>> {
    prop::collection::vec(0.0f64..=1.0, 1..40).prop_map(|mut t| {
        // Always include the ends and points extremely close to them.
        t.extend_from_slice(&[0.0, 1.0, 1e-300, 1e-12, 1.0 - 1e-12, 0.5]);
        t
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn nbernstein_partition_of_unity_nonnegative_finite(
        n in 1usize..=200, delta in delta_strategy(), t in grid_strategy()
    ) {
        let a = Basis::nbernstein(n, delta).unwrap().matrix(&t).unwrap();
        for (j, col) in a.column_iter().enumerate() {
            let sum: f64 = col.iter().sum();
            prop_assert!((sum - 1.0).abs() <= 1e-12, "n={n} delta={delta} t={}: sum {sum}", t[j]);
            for (i, &v) in col.iter().enumerate() {
                prop_assert!(v.is_finite() && v >= 0.0, "n={n} delta={delta} t={} z_{i} = {v}", t[j]);
            }
        }
    }

    #[test]
    fn endpoints_are_exact_one_hot(n in 1usize..=200, delta in delta_strategy()) {
        for kind in [BasisKind::NBernstein { delta }, BasisKind::Bernstein] {
            let a = Basis::new(kind, n).unwrap().matrix(&[0.0, 1.0]).unwrap();
            for i in 0..=n {
                prop_assert_eq!(a[(i, 0)], if i == 0 { 1.0 } else { 0.0 }, "{:?} n={} i={}", kind, n, i);
                prop_assert_eq!(a[(i, 1)], if i == n { 1.0 } else { 0.0 }, "{:?} n={} i={}", kind, n, i);
            }
        }
    }

    #[test]
    fn bernstein_partition_of_unity(n in 1usize..=200, t in grid_strategy()) {
        let a = Basis::bernstein(n).unwrap().matrix(&t).unwrap();
        for (j, col) in a.column_iter().enumerate() {
            let sum: f64 = col.iter().sum();
            prop_assert!((sum - 1.0).abs() <= 1e-12, "n={n} t={}: sum {sum}", t[j]);
            prop_assert!(col.iter().all(|v| v.is_finite() && *v >= 0.0));
        }
    }

    #[test]
    fn symmetry_in_time(n in 1usize..=60, delta in delta_strategy(), t in 0.0f64..=1.0) {
        // z_i(t) = z_{n−i}(1 − t): the Gaussian means i/n mirror with the Bernstein factors.
        // The exponents are O(δ), so their rounding (and the tolerance) grows with δ.
        let b = Basis::nbernstein(n, delta).unwrap();
        let a = b.matrix(&[t, 1.0 - t]).unwrap();
        let tol = 1e-13 + 1e-16 * delta;
        for i in 0..=n {
            let (x, y) = (a[(i, 0)], a[(n - i, 1)]);
            prop_assert!((x - y).abs() <= tol, "n={n} δ={delta} t={t} i={i}: {x} vs {y}");
        }
    }
}

/// Bernstein values straight from the definition, for small n.
fn bernstein_direct(n: usize, i: usize, t: f64) -> f64 {
    let mut c = 1.0;
    for k in 0..i {
        c = c * (n - k) as f64 / (k + 1) as f64;
    }
    c * (1.0 - t).powi((n - i) as i32) * t.powi(i as i32)
}

#[test]
fn bernstein_matches_its_definition() {
    for n in [1, 2, 3, 7, 15] {
        let t: Vec<f64> = (0..=50).map(|j| j as f64 / 50.0).collect();
        let a = Basis::bernstein(n).unwrap().matrix(&t).unwrap();
        for (j, &tj) in t.iter().enumerate() {
            for i in 0..=n {
                let want = bernstein_direct(n, i, tj);
                assert!(
                    (a[(i, j)] - want).abs() < 1e-14,
                    "n={n} i={i} t={tj}: {} vs {want}",
                    a[(i, j)]
                );
            }
        }
    }
}

#[test]
fn nbernstein_matches_the_papers_formula() {
    // z_i = N(i/n, 1/δ)·b_i / Σ_j N(j/n, 1/δ)·b_j, computed naively where that is safe.
    for (n, delta) in [(5, 2.0), (10, 50.0), (20, 300.0)] {
        let b = Basis::nbernstein(n, delta).unwrap();
        for j in 0..=40 {
            let t = j as f64 / 40.0;
            let g = |i: usize| (-delta * (t - i as f64 / n as f64).powi(2) / 2.0).exp();
            let denom: f64 = (0..=n).map(|i| g(i) * bernstein_direct(n, i, t)).sum();
            let a = b.matrix(&[t]).unwrap();
            for i in 0..=n {
                let want = g(i) * bernstein_direct(n, i, t) / denom;
                assert!(
                    (a[(i, 0)] - want).abs() < 1e-13,
                    "n={n} δ={delta} t={t} i={i}"
                );
            }
        }
    }
}

#[test]
fn nbernstein_tends_to_bernstein_as_delta_vanishes() {
    let t: Vec<f64> = (0..=100).map(|j| j as f64 / 100.0).collect();
    let bern = Basis::bernstein(12).unwrap().matrix(&t).unwrap();
    let mut prev = f64::INFINITY;
    for delta in [1.0, 1e-2, 1e-4, 1e-6, 1e-8] {
        let nb = Basis::nbernstein(12, delta).unwrap().matrix(&t).unwrap();
        let diff = (&nb - &bern).amax();
        assert!(
            diff < prev,
            "δ={delta}: difference {diff} did not shrink (was {prev})"
        );
        assert!(
            diff < 0.5 * delta.max(1e-12) + 1e-15,
            "δ={delta}: difference {diff} not O(δ)"
        );
        prev = diff;
    }
}

#[test]
fn bernstein_reproduces_polynomials_of_degree_at_most_n() {
    // A degree-k polynomial trajectory is exactly in the span of Bernstein of order n ≥ k.
    let m = 200;
    let t: Vec<f64> = (0..m).map(|j| j as f64 / (m - 1) as f64).collect();
    for k in 1..=6 {
        let f = DMatrix::from_fn(2, m, |c, j| {
            let x = t[j];
            (0..=k)
                .map(|p| ((p + c + 1) as f64 * 0.7).sin() * x.powi(p as i32))
                .sum()
        });
        for n in k..=k + 4 {
            let enc = vap_core::Encoder::new()
                .encode(
                    &Basis::bernstein(n).unwrap(),
                    vap_core::Endpoints::Pinned,
                    &t,
                    &f,
                )
                .unwrap();
            assert!(
                enc.error().max < 1e-11,
                "degree {k} order {n}: max error {}",
                enc.error().max
            );
        }
        // And order k − 1 cannot (the top coefficient is non-zero).
        if k >= 2 {
            let enc = vap_core::Encoder::new()
                .encode(
                    &Basis::bernstein(k - 1).unwrap(),
                    vap_core::Endpoints::Pinned,
                    &t,
                    &f,
                )
                .unwrap();
            assert!(
                enc.error().max > 1e-6,
                "degree {k} fitted by order {}",
                k - 1
            );
        }
    }
}

/// Checks d1 against central differences of the values and d2 against those of d1.
fn check_derivatives(kind: BasisKind, n: usize, ts: &[f64], h: f64, rel: f64) {
    let b = Basis::new(kind, n).unwrap();
    for &t in ts {
        let v = b.eval_with_derivatives(&[t - h, t, t + h]).unwrap();
        let (z, d1, d2) = (&v.values, v.d1.as_ref().unwrap(), v.d2.as_ref().unwrap());
        let scale1 = d1.row(1).amax().max(1.0);
        let scale2 = d2.row(1).amax().max(1.0);
        for i in 0..=n {
            let fd1 = (z[(2, i)] - z[(0, i)]) / (2.0 * h);
            let fd2 = (d1[(2, i)] - d1[(0, i)]) / (2.0 * h);
            assert!(
                (d1[(1, i)] - fd1).abs() <= rel * scale1,
                "{kind:?} n={n} t={t} i={i}: d1 {} vs fd {fd1}",
                d1[(1, i)]
            );
            assert!(
                (d2[(1, i)] - fd2).abs() <= rel * scale2,
                "{kind:?} n={n} t={t} i={i}: d2 {} vs fd {fd2}",
                d2[(1, i)]
            );
        }
    }
}

#[test]
fn derivatives_match_finite_differences_inside() {
    let ts = [0.01, 0.1, 0.25, 0.5, 0.63, 0.9, 0.99];
    for n in [1, 2, 3, 10, 30] {
        for kind in [
            BasisKind::Bernstein,
            BasisKind::Power,
            BasisKind::NBernstein { delta: 1e-3 },
            BasisKind::NBernstein { delta: 2.0 },
            BasisKind::NBernstein { delta: 100.0 },
            BasisKind::NBernstein { delta: 1000.0 },
        ] {
            check_derivatives(kind, n, &ts, 1e-6, 1e-5);
        }
    }
}

#[test]
fn derivatives_at_the_ends_match_one_sided_differences() {
    for n in [1, 2, 3, 10, 30] {
        for kind in [
            BasisKind::Bernstein,
            BasisKind::NBernstein { delta: 0.5 },
            BasisKind::NBernstein { delta: 100.0 },
        ] {
            let b = Basis::new(kind, n).unwrap();
            let h = 1e-5;
            for (t0, sign) in [(0.0, 1.0), (1.0, -1.0)] {
                let grid = [t0, t0 + sign * h, t0 + sign * 2.0 * h];
                let v = b.eval_with_derivatives(&grid).unwrap();
                let (z, d1, d2) = (&v.values, v.d1.as_ref().unwrap(), v.d2.as_ref().unwrap());
                let s1 = d1.row(0).amax().max(1.0);
                let s2 = d2.row(0).amax().max(1.0);
                for i in 0..=n {
                    // Second-order one-sided difference.
                    let fd1 = sign * (-3.0 * z[(0, i)] + 4.0 * z[(1, i)] - z[(2, i)]) / (2.0 * h);
                    let fd2 =
                        sign * (-3.0 * d1[(0, i)] + 4.0 * d1[(1, i)] - d1[(2, i)]) / (2.0 * h);
                    assert!(
                        (d1[(0, i)] - fd1).abs() <= 1e-4 * s1,
                        "{kind:?} n={n} t={t0} i={i}: d1 {} vs {fd1}",
                        d1[(0, i)]
                    );
                    assert!(
                        (d2[(0, i)] - fd2).abs() <= 1e-3 * s2,
                        "{kind:?} n={n} t={t0} i={i}: d2 {} vs {fd2}",
                        d2[(0, i)]
                    );
                }
            }
        }
    }
}

#[test]
fn invalid_construction_is_a_typed_error() {
    use vap_core::CoreError;
    assert_eq!(Basis::bernstein(0), Err(CoreError::OrderTooSmall(0)));
    assert!(matches!(
        Basis::bernstein(100_000),
        Err(CoreError::OrderTooLarge { .. })
    ));
    for d in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert!(
            matches!(Basis::nbernstein(5, d), Err(CoreError::InvalidDelta(_))),
            "δ = {d}"
        );
    }
    let b = Basis::bernstein(3).unwrap();
    assert!(matches!(
        b.matrix(&[0.5, 1.5]),
        Err(CoreError::TimeOutOfRange { index: 1, .. })
    ));
    assert!(matches!(
        b.matrix(&[f64::NAN]),
        Err(CoreError::TimeOutOfRange { index: 0, .. })
    ));
}
