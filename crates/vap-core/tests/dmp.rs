//! The DMP baseline (docs/method.md §6): what its users rely on — it reproduces a demonstration, more
//! weights fit better, a new goal scales the movement, a new duration only stretches time, the
//! start velocity is kept, closed shapes stay finite and say so, and bad input is a typed error.
#![allow(clippy::float_cmp)] // some results must be bit-identical
#![allow(clippy::unwrap_used)] // test helpers: a failure is a test failure

use nalgebra::DMatrix;
use proptest::prelude::*;
use vap_core::dmp::{Dmp, DmpFit, DmpParams, ForcingBasis, MAX_WEIGHTS, RolloutOptions};
use vap_core::manipulability::dmp_manipulability;
use vap_core::synth::{Submovement, SynthSpec, synthesize};
use vap_core::{CoreError, Demonstration, Real};

/// A clean (no tremor, no noise) synthetic demonstration from minimum-jerk strokes.
fn strokes(
    start: &[Real],
    subs: &[(Real, Real, &[Real])],
    duration: Real,
    rate: Real,
) -> Demonstration {
    let d = start.len();
    synthesize(&SynthSpec {
        name: "synthetic".into(),
        dims: (0..d).map(|c| format!("d{c}")).collect(),
        start: start.to_vec(),
        submovements: subs
            .iter()
            .map(|&(start_secs, duration_secs, disp)| Submovement {
                start_secs,
                duration_secs,
                displacement: disp.to_vec(),
            })
            .collect(),
        rate_hz: rate,
        duration_secs: duration,
        tremor_amplitude: 0.0,
        tremor_hz: 9.0,
        noise_std: 0.0,
        seed: 1,
    })
    .unwrap()
}

/// One minimum-jerk reach that starts and ends at rest (0.1 s still at either end).
fn reach(start: &[Real], disp: &[Real]) -> Demonstration {
    strokes(start, &[(0.1, 0.8, disp)], 1.0, 500.0)
}

/// The largest extent (max − min) over the dims.
fn extent(f: &DMatrix<Real>) -> Real {
    f.row_iter().map(|r| r.max() - r.min()).fold(0.0, Real::max)
}

fn demo_from(f: DMatrix<Real>, duration: Real) -> Demonstration {
    let m = f.ncols();
    let d = f.nrows();
    let t = (0..m)
        .map(|j| duration * j as Real / (m - 1) as Real)
        .collect();
    Demonstration::new("demo", (0..d).map(|c| format!("d{c}")).collect(), t, f).unwrap()
}

fn rmse(dmp: &Dmp, demo: &Demonstration) -> Real {
    dmp.error_against(&demo.t_norm(), demo.positions())
        .unwrap()
        .rmse
}

#[test]
fn a_minimum_jerk_reach_is_reproduced_almost_exactly() {
    let demo = reach(&[10.0, -5.0], &[80.0, 30.0]);
    let dmp = Dmp::fit(&demo, &DmpParams::new(20)).unwrap();
    let err = dmp.error_against(&demo.t_norm(), demo.positions()).unwrap();
    let ext = extent(demo.positions());
    eprintln!(
        "min-jerk K=20: rmse/extent = {:e}, max/extent = {:e}",
        err.rmse / ext,
        err.max / ext
    );
    assert!(err.rmse < 1e-3 * ext, "rmse {} of extent {ext}", err.rmse);
    assert!(err.max < 3e-3 * ext, "max {} of extent {ext}", err.max);
    assert!(dmp.unscaled_dims().is_empty());
    // It ends at rest near the goal.
    let out = dmp.rollout(&[1.0], &RolloutOptions::default()).unwrap();
    for c in 0..2 {
        assert!(
            (out.positions[(c, 0)] - dmp.goal()[c]).abs() < 1e-3 * ext,
            "dim {c}"
        );
    }
}

#[test]
fn the_error_falls_as_the_weights_grow() {
    // A curved path: three overlapping strokes in different directions.
    let demo = strokes(
        &[0.0, 0.0],
        &[
            (0.05, 0.6, &[60.0, 10.0]),
            (0.45, 0.6, &[-10.0, 50.0]),
            (0.9, 0.6, &[40.0, -20.0]),
        ],
        1.6,
        400.0,
    );
    let ext = extent(demo.positions());
    let errs: Vec<Real> = [5, 10, 20, 40]
        .iter()
        .map(|&k| rmse(&Dmp::fit(&demo, &DmpParams::new(k)).unwrap(), &demo))
        .collect();
    eprintln!(
        "curved: rmse/extent for K = 5, 10, 20, 40: {:?}",
        errs.iter().map(|e| e / ext).collect::<Vec<_>>()
    );
    for w in errs.windows(2) {
        assert!(w[1] < w[0], "not falling: {errs:?}");
    }
    assert!(
        errs[3] < 0.05 * errs[0],
        "K = 40 not much better than K = 5: {errs:?}"
    );
    assert!(
        errs[3] < 1e-3 * ext,
        "K = 40: rmse {} of extent {ext}",
        errs[3]
    );
}

#[test]
fn a_new_goal_scales_a_one_dimensional_reach() {
    let demo = reach(&[5.0], &[50.0]);
    let dmp = Dmp::fit(&demo, &DmpParams::new(20)).unwrap();
    let t = demo.t_norm();
    let y = dmp
        .rollout(&t, &RolloutOptions::default())
        .unwrap()
        .positions;
    let (y0, g) = (dmp.start()[0], dmp.goal()[0]);
    for g_new in [80.0, 30.0, -20.0] {
        let opts = RolloutOptions {
            goal: Some(vec![g_new]),
            ..Default::default()
        };
        let y_new = dmp.rollout(&t, &opts).unwrap().positions;
        let lambda = (g_new - y0) / (g - y0);
        let worst = (0..t.len())
            .map(|j| (y_new[(0, j)] - (y0 + lambda * (y[(0, j)] - y0))).abs())
            .fold(0.0, Real::max);
        // The demo starts at rest, so the rollout is exactly linear in g − y₀ (rounding only).
        assert!(
            worst < 1e-10 * (g_new - y0).abs(),
            "goal {g_new}: off by {worst}"
        );
        // And the scaled rollout is the scaled demonstration, up to the fit's error.
        let f = demo.positions();
        let vs_demo = (0..t.len())
            .map(|j| (y_new[(0, j)] - (y0 + lambda * (f[(0, j)] - y0))).abs())
            .fold(0.0, Real::max);
        assert!(
            vs_demo < 3e-3 * (g_new - y0).abs(),
            "goal {g_new}: {vs_demo} from the scaled demo"
        );
        let end = y_new[(0, t.len() - 1)];
        assert!(
            (end - g_new).abs() < 1e-3 * (g_new - y0).abs(),
            "goal {g_new}: ends at {end}"
        );
    }
}

#[test]
fn a_new_start_is_where_the_rollout_begins() {
    let demo = reach(&[5.0], &[50.0]);
    let dmp = Dmp::fit(&demo, &DmpParams::new(20)).unwrap();
    let t = demo.t_norm();
    let y = dmp
        .rollout(&t, &RolloutOptions::default())
        .unwrap()
        .positions;
    let opts = RolloutOptions {
        start: Some(vec![25.0]),
        ..Default::default()
    };
    let y_new = dmp.rollout(&t, &opts).unwrap().positions;
    assert_eq!(y_new[(0, 0)], 25.0);
    // From rest, the movement is the demo's, scaled to the new span g − y₀′ = 30 (of 50).
    for j in 0..t.len() {
        let want = 25.0 + 30.0 / 50.0 * (y[(0, j)] - 5.0);
        assert!((y_new[(0, j)] - want).abs() < 1e-10 * 30.0, "sample {j}");
    }
}

#[test]
fn a_new_goal_in_two_dimensions_is_reached() {
    let demo = reach(&[0.0, 0.0], &[80.0, 30.0]);
    let dmp = Dmp::fit(&demo, &DmpParams::new(20)).unwrap();
    let goal = vec![40.0, 90.0];
    let opts = RolloutOptions {
        goal: Some(goal.clone()),
        ..Default::default()
    };
    let out = dmp.rollout(&demo.t_norm(), &opts).unwrap();
    let last = out.positions.ncols() - 1;
    for c in 0..2 {
        assert!(
            (out.positions[(c, last)] - goal[c]).abs() < 0.1,
            "dim {c}: {}",
            out.positions[(c, last)]
        );
        // Per dim the path is the demo's scaled by the dim's own ratio.
        let lambda = goal[c] / [80.0, 30.0][c];
        let f = demo.positions();
        for j in 0..=last {
            assert!(
                (out.positions[(c, j)] - lambda * f[(c, j)]).abs() < 3e-3 * goal[c],
                "dim {c} sample {j}"
            );
        }
    }
}

#[test]
fn a_new_duration_stretches_time_and_keeps_the_path() {
    let demo = reach(&[0.0, 3.0], &[80.0, 30.0]);
    let dmp = Dmp::fit(&demo, &DmpParams::new(15)).unwrap();
    let t = demo.t_norm();
    let base = dmp.rollout(&t, &RolloutOptions::default()).unwrap();
    for factor in [0.25, 3.0] {
        let opts = RolloutOptions {
            duration_secs: Some(demo.duration_secs() * factor),
            ..Default::default()
        };
        let slow = dmp.rollout(&t, &opts).unwrap();
        // The same positions at the stretched times t·T′ …
        assert_eq!(slow.positions, base.positions, "factor {factor}");
        // … passed through 1/factor as fast.
        for (a, b) in slow.velocity.iter().zip(base.velocity.iter()) {
            assert!(
                (a * factor - b).abs() <= 1e-12 * b.abs().max(1.0),
                "factor {factor}: {a} vs {b}"
            );
        }
        for (a, b) in slow.acceleration.iter().zip(base.acceleration.iter()) {
            assert!(
                (a * factor * factor - b).abs() <= 1e-10 * b.abs().max(1.0),
                "factor {factor}: {a} vs {b}"
            );
        }
    }
}

#[test]
fn the_start_velocity_is_the_demonstrations() {
    // Starts in mid-motion: y = 10·sin(2τ + 0.3) for τ ∈ [0, 2] s, ẏ(0) = 20·cos(0.3).
    let m = 401;
    let f = DMatrix::from_fn(2, m, |c, j| {
        let tau = 2.0 * j as Real / (m - 1) as Real;
        if c == 0 {
            10.0 * (2.0 * tau + 0.3).sin()
        } else {
            3.0 * tau * tau + tau
        }
    });
    let demo = demo_from(f, 2.0);
    let dmp = Dmp::fit(&demo, &DmpParams::new(25)).unwrap();
    let v0 = dmp.start_velocity();
    assert!(
        (v0[0] - 20.0 * 0.3_f64.cos()).abs() < 1e-3,
        "ẏ₀ = {}",
        v0[0]
    );
    assert!((v0[1] - 1.0).abs() < 1e-9, "ẏ₁ = {}", v0[1]);
    let t = demo.t_norm();
    let out = dmp.rollout(&t, &RolloutOptions::default()).unwrap();
    assert_eq!(out.velocity[(0, 0)], v0[0]);
    assert_eq!(out.velocity[(1, 0)], v0[1]);
    let with_v = rmse(&dmp, &demo);
    let at_rest = RolloutOptions {
        start_velocity: Some(vec![0.0, 0.0]),
        ..Default::default()
    };
    let still = dmp.rollout(&t, &at_rest).unwrap();
    assert_eq!(
        still.velocity.column(0).iter().copied().collect::<Vec<_>>(),
        vec![0.0, 0.0]
    );
    let without_v = vap_core::ErrorMeasures::of(&(demo.positions() - &still.positions)).rmse;
    eprintln!("start velocity: rmse {with_v:e} with, {without_v:e} from rest");
    assert!(with_v < 1e-3 * extent(demo.positions()), "rmse {with_v}");
    assert!(
        without_v > 10.0 * with_v,
        "from rest {without_v} vs {with_v}"
    );
}

#[test]
fn closed_shapes_are_finite_and_report_the_unscaled_dims() {
    // A full circle: both dims end where they start.
    let m = 600;
    let circle = DMatrix::from_fn(2, m, |c, j| {
        let a = std::f64::consts::TAU * j as Real / (m - 1) as Real;
        if c == 0 {
            20.0 * a.cos() + 5.0
        } else {
            20.0 * a.sin()
        }
    });
    let demo = demo_from(circle, 3.0);
    let dmp = Dmp::fit(&demo, &DmpParams::new(30)).unwrap();
    assert_eq!(dmp.unscaled_dims(), &[0, 1]);
    let err = rmse(&dmp, &demo);
    eprintln!("circle K=30: rmse/extent = {:e}", err / 40.0);
    assert!(err < 0.01 * 40.0, "circle rmse {err}");
    // A goal change moves the end there and keeps everything finite.
    let opts = RolloutOptions {
        goal: Some(vec![30.0, 10.0]),
        ..Default::default()
    };
    let out = dmp.rollout(&demo.t_norm(), &opts).unwrap();
    assert!(out.positions.iter().all(|v| v.is_finite()));
    assert!((out.positions[(0, m - 1)] - 30.0).abs() < 1.0);
    assert!((out.positions[(1, m - 1)] - 10.0).abs() < 1.0);
    // Only the closed dim of an open-and-closed shape is unscaled: x goes 0 → 50, y out and back.
    let half = DMatrix::from_fn(2, m, |c, j| {
        let u = j as Real / (m - 1) as Real;
        if c == 0 {
            50.0 * u
        } else {
            10.0 * (std::f64::consts::PI * u).sin() + 0.05
        }
    });
    let dmp = Dmp::fit(&demo_from(half, 1.0), &DmpParams::new(10)).unwrap();
    assert_eq!(dmp.unscaled_dims(), &[1]);
    // Near-closed just beyond the tolerance is scaled: y ends 2 % of its extent away.
    let near = DMatrix::from_fn(1, m, |_, j| {
        let u = j as Real / (m - 1) as Real;
        10.0 * (std::f64::consts::PI * u).sin() + 0.2 * u
    });
    let dmp = Dmp::fit(&demo_from(near, 1.0), &DmpParams::new(10)).unwrap();
    assert!(dmp.unscaled_dims().is_empty());
}

#[test]
fn degenerate_demonstrations_give_finite_results() {
    // Two samples: a straight line at constant speed.
    let two = demo_from(DMatrix::from_row_slice(2, 2, &[0.0, 4.0, 1.0, -1.0]), 0.5);
    for k in [1, 2] {
        let dmp = Dmp::fit(&two, &DmpParams::new(k)).unwrap();
        let out = dmp
            .rollout(&[0.0, 0.5, 1.0], &RolloutOptions::default())
            .unwrap();
        assert!(out.positions.iter().all(|v| v.is_finite()), "K = {k}");
        assert_eq!(
            out.positions.column(0),
            two.positions().column(0),
            "K = {k}"
        );
    }
    // A constant demonstration stays put (to rounding: finite differences of a constant are
    // ~1e-13, not exactly 0), and every dim is unscaled.
    let still = demo_from(DMatrix::from_element(3, 50, 7.5), 1.0);
    let dmp = Dmp::fit(&still, &DmpParams::new(10)).unwrap();
    assert_eq!(dmp.unscaled_dims(), &[0, 1, 2]);
    let out = dmp
        .rollout(&still.t_norm(), &RolloutOptions::default())
        .unwrap();
    assert!(
        out.positions.iter().all(|&v| (v - 7.5).abs() < 1e-12),
        "{}",
        out.positions
    );
    // As many weights as samples, and the most weights on a long demonstration.
    let demo = strokes(&[0.0], &[(0.1, 0.8, &[1.0])], 1.0, 1500.0);
    for (k, m) in [
        (30, 30),
        (MAX_WEIGHTS, MAX_WEIGHTS),
        (MAX_WEIGHTS, demo.sample_count()),
    ] {
        let total = demo.sample_count();
        let idx: Vec<usize> = (0..m).map(|j| j * (total - 1) / (m - 1)).collect();
        let sub = demo_from(demo.positions().select_columns(&idx), 1.0);
        let dmp = Dmp::fit(&sub, &DmpParams::new(k)).unwrap();
        assert!(dmp.weights().iter().all(|w| w.is_finite()), "K = {k}");
        let err = dmp.error_against(&sub.t_norm(), sub.positions()).unwrap();
        eprintln!("K = {k}, m = {m}: {err:?}");
        // K = m interpolates the finite-difference target exactly and over-fits (weights of
        // 1e7 between the samples): finite, but no promise of accuracy.
        assert!(err.l2.is_finite(), "K = {k}, m = {m}: {err:?}");
        if m > k {
            assert!(err.max < 1e-3, "K = {k}, m = {m}: {err:?}");
        }
    }
    // Extreme but valid settings.
    let params = DmpParams {
        alpha_x: 700.0,
        alpha_y: 1e4,
        beta_y: 1e-3,
        ..DmpParams::new(50)
    };
    let dmp = Dmp::fit(&demo, &params).unwrap();
    let out = dmp
        .rollout(&demo.t_norm(), &RolloutOptions::default())
        .unwrap();
    assert!(
        out.positions
            .iter()
            .chain(out.acceleration.iter())
            .all(|v| v.is_finite())
    );
}

#[test]
fn large_offsets_cost_no_accuracy() {
    let demo = reach(&[0.0, 0.0], &[80.0, 30.0]);
    let shifted = demo_from(demo.positions().add_scalar(1e9), demo.duration_secs());
    let t = demo.t_norm();
    let a = Dmp::fit(&demo, &DmpParams::new(20)).unwrap();
    let b = Dmp::fit(&shifted, &DmpParams::new(20)).unwrap();
    let ya = a.rollout(&t, &RolloutOptions::default()).unwrap().positions;
    let yb = b.rollout(&t, &RolloutOptions::default()).unwrap().positions;
    let worst = (yb.add_scalar(-1e9) - &ya).amax();
    eprintln!("offset 1e9: rollouts differ by {worst:e}");
    assert!(worst < 1e-3, "{worst}");
    assert!(rmse(&b, &shifted) < 1e-3 * 80.0);
}

#[test]
fn rk4_with_one_step_per_sample_has_converged() {
    let demo = strokes(
        &[0.0, 0.0],
        &[(0.0, 0.7, &[60.0, 10.0]), (0.5, 0.6, &[-10.0, 50.0])],
        1.2,
        500.0,
    );
    let t = demo.t_norm();
    let dmp = Dmp::fit(&demo, &DmpParams::new(40)).unwrap();
    let coarse = dmp.rollout(&t, &RolloutOptions::default()).unwrap();
    let fine = dmp
        .rollout(
            &t,
            &RolloutOptions {
                substeps: 32,
                ..Default::default()
            },
        )
        .unwrap();
    let diff = (&coarse.positions - &fine.positions).amax();
    eprintln!(
        "RK4 1 vs 32 steps per sample: {diff:e} (extent {})",
        extent(demo.positions())
    );
    assert!(diff < 1e-9 * extent(demo.positions()), "{diff}");
    // A sparse grid takes the same path: the steps adapt to the interval.
    let sparse = dmp
        .rollout(&[0.25, 0.5, 1.0], &RolloutOptions::default())
        .unwrap();
    let m = t.len();
    for (col, j) in [(0, (m - 1) / 4), (1, (m - 1) / 2), (2, m - 1)] {
        let d = (sparse.positions.column(col) - fine.positions.column(j)).amax();
        assert!(d < 1e-8 * extent(demo.positions()), "t = {}: {d}", t[j]);
    }
}

#[test]
fn bad_settings_and_inputs_are_typed_errors() {
    let demo = reach(&[0.0, 0.0], &[8.0, 3.0]);
    for k in [0, MAX_WEIGHTS + 1] {
        assert_eq!(
            Dmp::fit(&demo, &DmpParams::new(k)),
            Err(CoreError::DmpWeightsOutOfRange {
                weights: k,
                max: MAX_WEIGHTS
            })
        );
    }
    let short = demo_from(DMatrix::from_element(1, 9, 1.0), 1.0);
    assert_eq!(
        Dmp::fit(&short, &DmpParams::new(10)),
        Err(CoreError::DmpTooFewSamples {
            weights: 10,
            samples: 9
        })
    );
    let bad_params = [
        DmpParams {
            alpha_y: 0.0,
            ..DmpParams::new(5)
        },
        DmpParams {
            alpha_y: Real::NAN,
            ..DmpParams::new(5)
        },
        DmpParams {
            beta_y: -1.0,
            ..DmpParams::new(5)
        },
        DmpParams {
            alpha_x: Real::INFINITY,
            ..DmpParams::new(5)
        },
        DmpParams {
            alpha_x: 1e-9,
            ..DmpParams::new(5)
        },
        DmpParams {
            alpha_x: 701.0,
            ..DmpParams::new(5)
        },
        DmpParams {
            overlap: 1.0,
            ..DmpParams::new(5)
        },
        DmpParams {
            overlap: 0.0,
            ..DmpParams::new(5)
        },
        DmpParams {
            closed_tolerance: -0.1,
            ..DmpParams::new(5)
        },
    ];
    for p in bad_params {
        let err = Dmp::fit(&demo, &p).unwrap_err();
        assert!(
            matches!(err, CoreError::InvalidDmpParameter { .. }),
            "{p:?}: {err}"
        );
        assert!(
            ForcingBasis::new(&p).is_err() || p.closed_tolerance < 0.0,
            "{p:?}"
        );
    }
    let dmp = Dmp::fit(&demo, &DmpParams::new(5)).unwrap();
    let t = [0.0, 0.5, 1.0];
    let roll = |opts: RolloutOptions| dmp.rollout(&t, &opts).unwrap_err();
    assert!(matches!(
        roll(RolloutOptions {
            goal: Some(vec![1.0]),
            ..Default::default()
        }),
        CoreError::SizeMismatch {
            expected: 2,
            got: 1,
            ..
        }
    ));
    assert!(matches!(
        roll(RolloutOptions {
            goal: Some(vec![1.0, Real::NAN]),
            ..Default::default()
        }),
        CoreError::NonFinite {
            what: "goal",
            index: 1,
            ..
        }
    ));
    assert!(matches!(
        roll(RolloutOptions {
            start: Some(vec![Real::INFINITY, 0.0]),
            ..Default::default()
        }),
        CoreError::NonFinite {
            what: "start",
            index: 0,
            ..
        }
    ));
    assert!(matches!(
        roll(RolloutOptions {
            start_velocity: Some(vec![0.0; 3]),
            ..Default::default()
        }),
        CoreError::SizeMismatch {
            expected: 2,
            got: 3,
            ..
        }
    ));
    for bad in [0.0, -1.0, Real::NAN, Real::INFINITY] {
        assert!(matches!(
            roll(RolloutOptions {
                duration_secs: Some(bad),
                ..Default::default()
            }),
            CoreError::NonFinite {
                what: "duration",
                ..
            }
        ));
    }
    assert!(matches!(
        roll(RolloutOptions {
            substeps: 10_001,
            ..Default::default()
        }),
        CoreError::InvalidDmpParameter {
            name: "substeps",
            ..
        }
    ));
    let opts = RolloutOptions::default();
    assert!(matches!(
        dmp.rollout(&[0.0, 1.5], &opts),
        Err(CoreError::TimeOutOfRange { index: 1, .. })
    ));
    assert!(matches!(
        dmp.rollout(&[Real::NAN], &opts),
        Err(CoreError::TimeOutOfRange { index: 0, .. })
    ));
    assert!(matches!(
        dmp.rollout(&[0.5, 0.5], &opts),
        Err(CoreError::TimeNotIncreasing { index: 1, .. })
    ));
    assert!(matches!(
        dmp.rollout(&[0.6, 0.2], &opts),
        Err(CoreError::TimeNotIncreasing { index: 1, .. })
    ));
    assert_eq!(dmp.rollout(&[], &opts).unwrap().positions.shape(), (2, 0));
    assert!(matches!(
        dmp.error_against(&t, &DMatrix::zeros(3, 3)),
        Err(CoreError::SizeMismatch { .. })
    ));
    assert!(matches!(
        dmp.error_against(&t, &DMatrix::zeros(2, 4)),
        Err(CoreError::SizeMismatch { .. })
    ));
    // Forcing-basis grids are checked too.
    let basis = ForcingBasis::new(&DmpParams::new(4)).unwrap();
    assert!(matches!(
        basis.columns(&[-0.1]),
        Err(CoreError::TimeOutOfRange { .. })
    ));
    // The messages name the offending value last.
    assert_eq!(
        CoreError::DmpTooFewSamples {
            weights: 10,
            samples: 9
        }
        .to_string(),
        "10 DMP weights need at least 10 samples, got 9"
    );
}

#[test]
fn forcing_basis_manipulability() {
    let mus: Vec<Real> = [1, 2, 5, 10, 20, 50]
        .iter()
        .map(|&k| dmp_manipulability(&DmpParams::new(k), 1000).unwrap())
        .collect();
    eprintln!("DMP forcing-basis μ for K = 1, 2, 5, 10, 20, 50: {mus:?}");
    assert!(
        (mus[0] - 1.0).abs() < 1e-12,
        "one function: μ = 1, got {}",
        mus[0]
    );
    for w in mus.windows(2) {
        assert!(w[1] > w[0] && w[1].is_finite(), "{mus:?}");
    }
    assert_eq!(
        dmp_manipulability(&DmpParams::new(20), 19),
        Err(CoreError::DmpTooFewSamples {
            weights: 20,
            samples: 19
        })
    );
    assert!(matches!(
        dmp_manipulability(&DmpParams::new(0), 1000),
        Err(CoreError::DmpWeightsOutOfRange { .. })
    ));
}

/// Random smooth-ish data: a few random harmonics per dim, with a random scale and offset.
fn random_demo(d: usize, m: usize, seed: &[Real]) -> DMatrix<Real> {
    DMatrix::from_fn(d, m, |c, j| {
        let u = j as Real / (m - 1) as Real;
        let a = seed[c % seed.len()];
        a * (3.0 * u + c as Real).sin() + (1.0 - a) * u * u + 0.1 * (17.0 * u * a).cos()
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// Affine invariance per dim: the DMP of a·F + b rolls out to a·(DMP of F) + b, whether a
    /// dim is scaled by g − y₀ or closed.
    #[test]
    fn rollout_is_affine_invariant(
        seed in prop::collection::vec(-2.0f64..2.0, 1..4),
        m in 20usize..200,
        k in 1usize..20,
        scale in prop::collection::vec(prop_oneof![-10.0f64..-0.1, 0.1f64..10.0], 3),
        offset in prop::collection::vec(-1e6f64..1e6, 3),
    ) {
        let d = seed.len();
        let f = random_demo(d, m, &seed);
        let g = DMatrix::from_fn(d, m, |c, j| scale[c] * f[(c, j)] + offset[c]);
        let (df, dg) = (demo_from(f.clone(), 1.3), demo_from(g, 1.3));
        let (a, b) = (Dmp::fit(&df, &DmpParams::new(k)).unwrap(), Dmp::fit(&dg, &DmpParams::new(k)).unwrap());
        prop_assert_eq!(a.unscaled_dims(), b.unscaled_dims());
        let t = df.t_norm();
        let ya = a.rollout(&t, &RolloutOptions::default()).unwrap().positions;
        let yb = b.rollout(&t, &RolloutOptions::default()).unwrap().positions;
        let ext = extent(&f).max(1e-300);
        for c in 0..d {
            for j in 0..m {
                let want = scale[c] * ya[(c, j)] + offset[c];
                let tol = 1e-9 * scale[c].abs() * ext + 1e-13 * offset[c].abs();
                prop_assert!((yb[(c, j)] - want).abs() <= tol, "dim {} sample {}: {} vs {}", c, j, yb[(c, j)], want);
            }
        }
    }

    /// Whatever the data and the number of weights, the result is finite or a typed error.
    #[test]
    fn never_nan_never_panics(
        values in prop::collection::vec(-1e6f64..1e6, 2..90),
        d in 1usize..4,
        k in 0usize..40,
    ) {
        let m = (values.len() / d).max(2);
        let f = DMatrix::from_fn(d, m, |c, j| values[(j * d + c) % values.len()]);
        let demo = demo_from(f, 0.7);
        match Dmp::fit(&demo, &DmpParams::new(k)) {
            Ok(dmp) => {
                prop_assert!(k >= 1 && k <= m);
                let out = dmp.rollout(&demo.t_norm(), &RolloutOptions::default()).unwrap();
                prop_assert!(out.positions.iter().chain(out.velocity.iter()).all(|v| v.is_finite()));
                let err = dmp.error_against(&demo.t_norm(), demo.positions()).unwrap();
                prop_assert!(err.l2.is_finite());
            }
            Err(e) => prop_assert!(
                matches!(e, CoreError::DmpWeightsOutOfRange { .. } | CoreError::DmpTooFewSamples { .. }),
                "{}", e
            ),
        }
    }
}

/// Demonstrations of several kinds: a reach, three curved strokes, a closed loop (a closed
/// dim), and a 3-D zig-zag.
fn trajectory_fit_cases() -> Vec<(&'static str, Demonstration)> {
    let loop_f = DMatrix::from_fn(2, 600, |c, j| {
        let a = std::f64::consts::TAU * j as Real / 599.0;
        if c == 0 {
            30.0 * (1.0 - a.cos())
        } else {
            20.0 * a.sin() + 5.0 * (3.0 * a).sin()
        }
    });
    let zig = DMatrix::from_fn(3, 500, |c, j| {
        let u = j as Real / 499.0;
        match c {
            0 => 40.0 * u,
            1 => 8.0 * (9.0 * u).sin(),
            _ => 15.0 * u * u - 3.0 * (4.0 * u).cos(),
        }
    });
    vec![
        ("reach", reach(&[10.0, -5.0], &[80.0, 30.0])),
        (
            "curved",
            strokes(
                &[0.0, 0.0],
                &[
                    (0.05, 0.6, &[60.0, 10.0]),
                    (0.45, 0.6, &[-10.0, 50.0]),
                    (0.9, 0.6, &[40.0, -20.0]),
                ],
                1.6,
                400.0,
            ),
        ),
        ("loop", demo_from(loop_f, 2.0)),
        ("zig-zag", demo_from(zig, 1.5)),
    ]
}

#[test]
fn the_trajectory_fit_is_never_worse_than_the_acceleration_fit() {
    let mut gains = Vec::new();
    for (name, demo) in trajectory_fit_cases() {
        for k in [1, 3, 9, 19, 29, 50] {
            let params = DmpParams::new(k);
            let acc = Dmp::fit(&demo, &params).unwrap();
            let traj = Dmp::fit_with(&demo, &params, DmpFit::Trajectory).unwrap();
            assert_eq!(traj.fit_method(), DmpFit::Trajectory);
            assert_eq!(acc.fit_method(), DmpFit::Acceleration);
            // Same DMP apart from the weights.
            assert_eq!(traj.start(), acc.start());
            assert_eq!(traj.goal(), acc.goal());
            assert_eq!(traj.unscaled_dims(), acc.unscaled_dims());
            assert_eq!(traj.start_velocity(), acc.start_velocity());
            let (ea, et) = (rmse(&acc, &demo), rmse(&traj, &demo));
            assert!(
                et <= ea * (1.0 + 1e-9) + 1e-12 * extent(demo.positions()),
                "{name}, K = {k}: trajectory fit {et} > acceleration fit {ea}"
            );
            gains.push((name, k, 1.0 - et / ea));
        }
    }
    eprintln!("trajectory fit's gain over the acceleration fit: {gains:?}");
    // It is not just as good: on the curved strokes at K = 9 it is clearly better.
    let curved = gains
        .iter()
        .find(|(n, k, _)| *n == "curved" && *k == 9)
        .unwrap()
        .2;
    assert!(curved > 0.05, "curved K = 9: gain {curved}");
}

#[test]
fn the_trajectory_fit_reproduces_a_trajectory_its_dmp_generated() {
    for (name, demo) in trajectory_fit_cases() {
        for k in [5, 12] {
            let t = demo.t_norm();
            let generator = Dmp::fit(&demo, &DmpParams::new(k)).unwrap();
            let generated = generator
                .rollout(&t, &RolloutOptions::default())
                .unwrap()
                .positions;
            let refit = generator.refit_positions(&t, &generated).unwrap();
            let err = refit.error_against(&t, &generated).unwrap();
            let ext = extent(&generated);
            assert!(
                err.max <= 1e-9 * ext,
                "{name}, K = {k}: max error {} of extent {ext}",
                err.max
            );
            let scale = generator.weights().amax();
            let dw = (refit.weights() - generator.weights()).amax();
            assert!(
                dw <= 1e-6 * scale,
                "{name}, K = {k}: weights differ by {dw} (largest {scale})"
            );
        }
    }
}

#[test]
fn refitting_checks_its_input() {
    let demo = reach(&[0.0, 0.0], &[10.0, 5.0]);
    let dmp = Dmp::fit(&demo, &DmpParams::new(8)).unwrap();
    let t = demo.t_norm();
    let f = demo.positions();
    let wrong_dims = DMatrix::zeros(3, f.ncols());
    assert!(matches!(
        dmp.refit_positions(&t, &wrong_dims),
        Err(CoreError::SizeMismatch { .. })
    ));
    assert!(matches!(
        dmp.refit_positions(&t[1..], f),
        Err(CoreError::SizeMismatch { .. })
    ));
    let mut bad = f.clone();
    bad[(1, 7)] = Real::NAN;
    assert!(matches!(
        dmp.refit_positions(&t, &bad),
        Err(CoreError::NonFinite { index: 15, .. })
    ));
    let few = f.columns(0, 5).into_owned();
    assert!(matches!(
        dmp.refit_positions(&[0.0, 0.25, 0.5, 0.75, 1.0], &few),
        Err(CoreError::DmpTooFewSamples { .. })
    ));
}
