//! The shape-keeping clone (`CloneMethod::Shape`): a similarity for open movements, the ramp
//! for closed ones, and a sink move that never explodes.
#![allow(clippy::unwrap_used)] // test helpers: a failure is a test failure
#![allow(clippy::float_cmp)] // the ends are exact to the bit

use nalgebra::DMatrix;
use proptest::prelude::*;
use vap_core::basis::Basis;
use vap_core::clone::{CloneMethod, clone_shape, clone_to_sink_in};
use vap_core::encode::{Endpoints, encode};
use vap_core::near::extent;
use vap_core::synth;
use vap_core::{Demonstration, Encoding};

fn dist(p: &DMatrix<f64>, i: usize, j: usize) -> f64 {
    (p.column(i) - p.column(j)).norm()
}

fn points_strategy() -> impl Strategy<Value = DMatrix<f64>> {
    (2usize..4, 3usize..12).prop_flat_map(|(d, k)| {
        prop::collection::vec(-10.0f64..10.0, d * k)
            .prop_map(move |v| DMatrix::from_column_slice(d, k, &v))
    })
}

/// A random smooth open or closed movement, encoded at order 12.
fn encoding(coef: &[f64], closed: f64) -> (Demonstration, Encoding) {
    let m = 300;
    let f = DMatrix::from_fn(2, m, |c, j| {
        let t = j as f64 / (m - 1) as f64;
        let mut v = if c == 0 {
            (1.0 - closed) * 3.0 * t
        } else {
            0.0
        };
        for (h, a) in coef.iter().enumerate() {
            let w = (h + 1) as f64 * std::f64::consts::PI;
            v += if c == 0 {
                a * (2.0 * w * t).sin()
            } else {
                a * (1.0 - (2.0 * w * t).cos())
            };
        }
        v
    });
    let demo = Demonstration::uniform("random", vec!["x".into(), "y".into()], 1.0, f).unwrap();
    let enc = encode(
        &demo,
        &Basis::nbernstein(12, 60.0).unwrap(),
        Endpoints::Pinned,
    )
    .unwrap();
    (demo, enc)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn an_open_movement_is_cloned_to_an_exact_similarity_image(
        p in points_strategy(), sink in prop::collection::vec(-20.0f64..20.0, 3),
    ) {
        let (d, k) = p.shape();
        let n = k - 1;
        let span = (p.column(n) - p.column(0)).norm();
        let ext = extent(&p);
        let sink = &sink[..d];
        let new_span = (0..d).map(|i| (sink[i] - p[(i, 0)]).powi(2)).sum::<f64>().sqrt();
        // Open: the span at least 0.4 of the extent (the similarity alone), both spans clear of 0.
        prop_assume!(span >= 0.4 * ext && new_span > 1e-3);
        let c = clone_shape(&p, sink, None).unwrap();
        let s = new_span / span;
        for i in 0..k {
            for j in 0..i {
                let (a, b) = (dist(&p, i, j) * s, dist(&c.points, i, j));
                prop_assert!((a - b).abs() <= 1e-9 * (1.0 + a), "|p{i} − p{j}|·s = {a}, cloned {b}");
            }
        }
        prop_assert_eq!(c.points.column(0), p.column(0));
        let end: Vec<f64> = c.points.column(n).iter().copied().collect();
        prop_assert_eq!(end.as_slice(), sink);
    }

    #[test]
    fn a_five_percent_sink_move_moves_no_point_of_the_curve_by_a_quarter_extent(
        coef in prop::collection::vec(-1.0f64..1.0, 1..5), closed in 0.0f64..=1.0,
        angle in 0.0f64..std::f64::consts::TAU,
    ) {
        let (demo, enc) = encoding(&coef, closed);
        let ext = extent(demo.positions());
        prop_assume!(ext > 1e-6);
        let mut sink = enc.sink();
        sink[0] += 0.05 * ext * angle.cos();
        sink[1] += 0.05 * ext * angle.sin();
        let c = clone_to_sink_in(enc.points(), &sink, CloneMethod::Shape, Some(ext)).unwrap();
        let t: Vec<f64> = (0..=400).map(|j| j as f64 / 400.0).collect();
        let before = enc.decode(&t).unwrap();
        let cloned = Encoding::from_points(enc.basis().clone(), Endpoints::Pinned, c.points.clone(), enc.error()).unwrap();
        let after = cloned.decode(&t).unwrap();
        let worst = (0..t.len()).map(|j| (after.column(j) - before.column(j)).norm()).fold(0.0, f64::max);
        prop_assert!(worst <= 0.25 * ext, "moved {} extents (closed {closed})", worst / ext);
        let end = after.column(t.len() - 1);
        prop_assert!((end[0] - sink[0]).abs() <= 1e-9 * ext && (end[1] - sink[1]).abs() <= 1e-9 * ext);
    }
}

#[test]
fn the_passage_examples_sink_drag_keeps_the_curve_in_bounds() {
    // The paper's per-axis scaling sends this curve to |y| ≈ 2400 for a sink moved 7.6 units.
    let demo = synth::synthesize(&synth::example("passage").unwrap()).unwrap();
    let enc = encode(
        &demo,
        &Basis::nbernstein(20, 100.0).unwrap(),
        Endpoints::Pinned,
    )
    .unwrap();
    let ext = extent(demo.positions());
    let mut sink = enc.sink();
    sink[1] += 7.6;
    let t: Vec<f64> = (0..=500).map(|j| j as f64 / 500.0).collect();
    let before = enc.decode(&t).unwrap();
    let decode = |method| {
        let c = clone_to_sink_in(enc.points(), &sink, method, Some(ext)).unwrap();
        Encoding::from_points(
            enc.basis().clone(),
            Endpoints::Pinned,
            c.points,
            enc.error(),
        )
        .unwrap()
        .decode(&t)
        .unwrap()
    };
    let moved = |after: &DMatrix<f64>| {
        (0..t.len())
            .map(|j| (after.column(j) - before.column(j)).norm())
            .fold(0.0, f64::max)
    };
    let shape = moved(&decode(CloneMethod::Shape));
    assert!(
        shape <= 2.6 * 7.6 + 1e-9,
        "shape clone moved the curve by {shape}"
    );
    let cosine = moved(&decode(CloneMethod::Cosine));
    assert!(
        cosine > 10.0 * shape,
        "cosine {cosine} against shape {shape}"
    );
}
