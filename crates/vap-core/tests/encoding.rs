//! Encoding invariants (docs/method.md §3–4).
#![allow(clippy::float_cmp)] // pinned endpoints must be bit-exact
#![allow(clippy::unwrap_used)] // test helpers: a failure is a test failure

use nalgebra::DMatrix;
use proptest::prelude::*;
use vap_core::basis::{Basis, BasisKind};
use vap_core::encode::{Encoder, Endpoints, encode};
use vap_core::{CoreError, Demonstration};

/// A sharp-turn curve with a little wobble on a non-uniform grid.
fn sharp(d: usize, m: usize) -> (Vec<f64>, DMatrix<f64>) {
    let t: Vec<f64> = (0..m)
        .map(|j| {
            let u = j as f64 / (m - 1) as f64;
            u + 0.05 * (std::f64::consts::PI * u).sin().powi(2) * (u - 0.5) // still increasing
        })
        .collect();
    let f = DMatrix::from_fn(d, m, |c, j| {
        let s = t[j];
        let turn = (s - 0.45).abs();
        (c as f64 + 1.0) * turn + 0.02 * (13.0 * s + c as f64).sin()
    });
    (t, f)
}

fn nb(n: usize, delta: f64) -> Basis {
    Basis::nbernstein(n, delta).unwrap()
}

#[test]
fn pinned_interpolates_both_endpoints_bit_exactly() {
    let (t, mut f) = sharp(3, 400);
    f.add_scalar_mut(1e9); // large offsets must not matter
    for basis in [nb(15, 80.0), Basis::bernstein(15).unwrap()] {
        let enc = Encoder::new()
            .encode(&basis, Endpoints::Pinned, &t, &f)
            .unwrap();
        let p = enc.points();
        for c in 0..3 {
            assert_eq!(p[(c, 0)], f[(c, 0)]);
            assert_eq!(p[(c, 15)], f[(c, 399)]);
        }
        // The decoded curve passes through them too (z_0(0) = z_n(1) = 1 exactly).
        let ends = enc.decode(&[0.0, 1.0]).unwrap();
        assert_eq!(ends.column(0), f.column(0));
        assert_eq!(ends.column(1), f.column(399));
    }
}

#[test]
fn pinned_fit_is_optimal_among_pinned_fits() {
    // Residual orthogonal to the inner basis columns: the gradient of the pinned objective is 0.
    let (t, f) = sharp(2, 300);
    let basis = nb(12, 150.0);
    let enc = Encoder::new()
        .encode(&basis, Endpoints::Pinned, &t, &f)
        .unwrap();
    let a = basis.matrix(&t).unwrap();
    let resid = &f - enc.points() * &a;
    let grad = &resid * a.transpose();
    for i in 1..12 {
        for c in 0..2 {
            assert!(
                grad[(c, i)].abs() < 1e-10,
                "gradient at point {i} dim {c}: {}",
                grad[(c, i)]
            );
        }
    }
    // And the reported errors are those of the residual.
    let e = enc.error();
    assert!((e.l2 - resid.norm()).abs() < 1e-12);
    let max = resid.column_iter().map(|c| c.norm()).fold(0.0, f64::max);
    assert!((e.max - max).abs() < 1e-12);
    assert!((e.rmse - (resid.norm_squared() / 300.0).sqrt()).abs() < 1e-12);
}

#[test]
fn paper_mode_is_f_times_pseudo_inverse_with_overwritten_endpoints() {
    let (t, f) = sharp(2, 250);
    for basis in [nb(8, 50.0), Basis::bernstein(8).unwrap()] {
        let enc = Encoder::new()
            .encode(&basis, Endpoints::Paper, &t, &f)
            .unwrap();
        let a = basis.matrix(&t).unwrap();
        let pinv = a.clone().pseudo_inverse(1e-14).unwrap();
        let mut want = &f * pinv;
        for c in 0..2 {
            want[(c, 0)] = f[(c, 0)];
            want[(c, 8)] = f[(c, 249)];
        }
        let diff = (enc.points() - &want).amax();
        assert!(
            diff < 1e-8,
            "{:?}: paper points differ from F·A⁺ by {diff}",
            basis.kind()
        );
        // Its error is measured after the overwrite.
        let e = (&f - &want * &a).norm();
        assert!((enc.error().l2 - e).abs() < 1e-8 * (1.0 + e));
    }
}

#[test]
fn too_few_samples_is_a_typed_error_naming_both_numbers() {
    let (t, f) = sharp(2, 10);
    let err = Encoder::new()
        .encode(&nb(10, 5.0), Endpoints::Pinned, &t, &f)
        .unwrap_err();
    assert_eq!(
        err,
        CoreError::TooFewSamples {
            order: 10,
            needed: 11,
            samples: 10
        }
    );
    assert!(err.to_string().contains("11") && err.to_string().contains("10"));
    // Exactly n + 1 samples is enough.
    let (t, f) = sharp(2, 11);
    assert!(
        Encoder::new()
            .encode(&nb(10, 5.0), Endpoints::Pinned, &t, &f)
            .is_ok()
    );
}

#[test]
fn order_one_has_no_vaps_and_is_the_chord() {
    let (t, f) = sharp(2, 50);
    let enc = Encoder::new()
        .encode(&Basis::bernstein(1).unwrap(), Endpoints::Pinned, &t, &f)
        .unwrap();
    assert_eq!(enc.points().ncols(), 2);
    let mid = enc.decode(&[0.5]).unwrap();
    for c in 0..2 {
        assert!((mid[(c, 0)] - 0.5 * (f[(c, 0)] + f[(c, 49)])).abs() < 1e-12);
    }
}

#[test]
fn encoding_recovers_points_from_any_grid() {
    // Temporal invariance: a curve P·A(t) is recovered exactly from any sampling of it, and
    // decoding on another grid (any m′, any duration) gives the same curve.
    let basis = nb(9, 120.0);
    let p0 = DMatrix::from_fn(2, 10, |c, i| ((i * 3 + c) as f64 * 0.9).sin() * 10.0);
    for m in [10, 37, 500, 1234] {
        let t: Vec<f64> = (0..m)
            .map(|j| (j as f64 / (m - 1) as f64).powf(1.3))
            .collect();
        let f = &p0 * basis.matrix(&t).unwrap();
        let times: Vec<f64> = t.iter().map(|x| 5.0 + 42.0 * x).collect();
        let demo = Demonstration::new("c", vec!["x".into(), "y".into()], times, f).unwrap();
        let enc = encode(&demo, &basis, Endpoints::Pinned).unwrap();
        let diff = (enc.points() - &p0).amax();
        assert!(diff < 1e-8, "m = {m}: points differ by {diff}");
        let grid = [0.0, 0.1, 0.77, 1.0];
        let a = enc.decode(&grid).unwrap();
        let b = &p0 * basis.matrix(&grid).unwrap();
        assert!((a - b).amax() < 1e-8, "m = {m}");
    }
}

#[test]
fn time_reversal_reverses_the_points() {
    let (t, f) = sharp(2, 321);
    let m = t.len();
    let t_rev: Vec<f64> = t.iter().rev().map(|x| 1.0 - x).collect();
    let f_rev = DMatrix::from_fn(2, m, |c, j| f[(c, m - 1 - j)]);
    for endpoints in [Endpoints::Pinned, Endpoints::Paper] {
        for basis in [nb(14, 200.0), Basis::bernstein(10).unwrap()] {
            let n = basis.order();
            let fwd = Encoder::new().encode(&basis, endpoints, &t, &f).unwrap();
            let bwd = Encoder::new()
                .encode(&basis, endpoints, &t_rev, &f_rev)
                .unwrap();
            for i in 0..=n {
                for c in 0..2 {
                    let (x, y) = (fwd.points()[(c, i)], bwd.points()[(c, n - i)]);
                    assert!(
                        (x - y).abs() < 1e-7 * (1.0 + x.abs()),
                        "{endpoints:?} {:?} point {i}: {x} vs {y}",
                        basis.kind()
                    );
                }
            }
            assert!((fwd.error().l2 - bwd.error().l2).abs() < 1e-9);
        }
    }
}

#[test]
fn decode_with_derivatives_scales_by_duration() {
    let basis = nb(6, 30.0);
    let p = DMatrix::from_fn(2, 7, |c, i| (i * i + c) as f64);
    let enc = vap_core::Encoding::from_points(
        basis.clone(),
        Endpoints::Pinned,
        p.clone(),
        Default::default(),
    )
    .unwrap();
    let grid = [0.2, 0.5];
    let d1 = enc.decode_with_derivatives(&grid, 1.0).unwrap();
    let d4 = enc.decode_with_derivatives(&grid, 4.0).unwrap();
    assert!((&d1.positions - &d4.positions).amax() == 0.0);
    assert!((&d1.velocity / 4.0 - &d4.velocity).amax() < 1e-12);
    assert!((&d1.acceleration / 16.0 - &d4.acceleration).amax() < 1e-12);
    // Velocity agrees with a finite difference of the decoded curve.
    let h = 1e-6;
    let plus = enc.decode(&[0.2 + h]).unwrap();
    let minus = enc.decode(&[0.2 - h]).unwrap();
    let fd = (plus - minus) / (2.0 * h);
    assert!((fd.column(0) - d1.velocity.column(0)).amax() < 1e-5);
    assert!(enc.decode_with_derivatives(&grid, 0.0).is_err());
}

#[test]
fn non_finite_data_is_refused() {
    let (t, mut f) = sharp(2, 40);
    f[(1, 17)] = f64::NAN;
    let err = Encoder::new()
        .encode(&nb(5, 5.0), Endpoints::Pinned, &t, &f)
        .unwrap_err();
    assert!(
        matches!(err, CoreError::NonFinite { index: 17, .. }),
        "{err}"
    );
    let (t, mut f) = sharp(2, 40);
    f[(0, 3)] = f64::MAX;
    f[(0, 0)] = -f64::MAX;
    let r = Encoder::new().encode(&nb(5, 5.0), Endpoints::Pinned, &t, &f);
    assert!(
        r.is_err(),
        "overflowing differences must be an error, not NaN: {r:?}"
    );
}

#[test]
fn constant_and_one_dimensional_data_encode() {
    let t: Vec<f64> = (0..30).map(|j| j as f64 / 29.0).collect();
    let f = DMatrix::from_element(1, 30, 3.5);
    let enc = Encoder::new()
        .encode(&nb(5, 5.0), Endpoints::Pinned, &t, &f)
        .unwrap();
    assert!(enc.points().iter().all(|&v| (v - 3.5).abs() < 1e-12));
    assert_eq!(enc.error().max, 0.0);
}

#[test]
fn power_basis_fits_by_least_squares() {
    let t: Vec<f64> = (0..50).map(|j| j as f64 / 49.0).collect();
    let f = DMatrix::from_fn(1, 50, |_, j| 1.0 + 2.0 * t[j] - t[j] * t[j]);
    let b = Basis::new(BasisKind::Power, 3).unwrap();
    let enc = Encoder::new()
        .encode(&b, Endpoints::Pinned, &t, &f)
        .unwrap();
    let want = [1.0, 2.0, -1.0, 0.0];
    for (i, w) in want.iter().enumerate() {
        assert!(
            (enc.points()[(0, i)] - w).abs() < 1e-9,
            "coefficient {i}: {}",
            enc.points()[(0, i)]
        );
    }
}

fn affine_case() -> impl Strategy<Value = (f64, f64, f64, f64, f64, f64, usize, f64)> {
    (
        -5.0f64..5.0,
        -5.0f64..5.0,
        -5.0f64..5.0,
        -5.0f64..5.0,
        -1e6f64..1e6,
        -1e6f64..1e6,
        2usize..25,
        (0.0f64..4.0).prop_map(|e| 10f64.powf(e)),
    )
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// encode(M·F + b) = M·P + b·1ᵀ for any linear map M and offset b, both modes.
    #[test]
    fn affine_invariance((m00, m01, m10, m11, b0, b1, n, delta) in affine_case()) {
        prop_assume!((m00 * m11 - m01 * m10).abs() > 1e-3);
        let (t, f) = sharp(2, 200);
        let mm = DMatrix::from_row_slice(2, 2, &[m00, m01, m10, m11]);
        let mut g = &mm * &f;
        for j in 0..200 {
            g[(0, j)] += b0;
            g[(1, j)] += b1;
        }
        for endpoints in [Endpoints::Pinned, Endpoints::Paper] {
            let basis = nb(n, delta);
            let pf = Encoder::new().encode(&basis, endpoints, &t, &f).unwrap();
            let pg = Encoder::new().encode(&basis, endpoints, &t, &g).unwrap();
            let mut want = &mm * pf.points();
            for i in 0..=n {
                want[(0, i)] += b0;
                want[(1, i)] += b1;
            }
            let scale = 1.0 + want.amax();
            let diff = (pg.points() - &want).amax();
            prop_assert!(diff <= 1e-9 * scale, "{endpoints:?} n={n} δ={delta}: diff {diff}");
        }
    }
}

#[test]
fn encoded_circle_has_curvature_one_over_radius() {
    let r = 2.5;
    let m = 800;
    let t: Vec<f64> = (0..m).map(|j| j as f64 / (m - 1) as f64).collect();
    // Half a circle: well inside what order 20 reproduces.
    let f = DMatrix::from_fn(2, m, |c, j| {
        let a = std::f64::consts::PI * t[j];
        if c == 0 { r * a.cos() } else { r * a.sin() }
    });
    let enc = Encoder::new()
        .encode(&nb(20, 50.0), Endpoints::Pinned, &t, &f)
        .unwrap();
    let grid: Vec<f64> = (10..=90).map(|k| k as f64 / 100.0).collect();
    for (k, kappa) in grid.iter().zip(enc.curvature(&grid).unwrap()) {
        assert!((kappa - 1.0 / r).abs() < 1e-3, "t = {k}: κ = {kappa}");
    }
    // A straight line has zero curvature, and 1-D data is a typed error.
    let line = DMatrix::from_fn(2, m, |c, j| (c as f64 + 1.0) * t[j]);
    let enc = Encoder::new()
        .encode(&Basis::bernstein(5).unwrap(), Endpoints::Pinned, &t, &line)
        .unwrap();
    assert!(enc.curvature(&grid).unwrap().iter().all(|k| k.abs() < 1e-9));
    let one = DMatrix::from_fn(1, m, |_, j| t[j]);
    let enc = Encoder::new()
        .encode(&nb(5, 5.0), Endpoints::Pinned, &t, &one)
        .unwrap();
    assert_eq!(
        enc.curvature(&grid),
        Err(CoreError::CurvatureNeedsTwoDims(1))
    );
}
