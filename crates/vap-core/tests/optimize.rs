//! Multi-demonstration optimisation (docs/method.md §9, eq. 13): analytic gradients against finite
//! differences, the least-squares mean at α = β = 0, exact endpoints, a monotone optimiser, and
//! typed errors on every degenerate set.
#![allow(clippy::float_cmp)] // endpoints must be bit-exact
#![allow(clippy::unwrap_used)] // test helpers: a failure is a test failure

use std::ops::ControlFlow;

use nalgebra::DMatrix;
use vap_core::clone::CloneMethod;
use vap_core::lbfgs::Stop;
use vap_core::optimize::{OptimizeOptions, SetBasis, SetProblem, optimize};
use vap_core::{CoreError, Demonstration, Real};

/// A set of `count` 2-D demonstrations of one shape with a sharp (but smooth) turn: different
/// lengths, durations, uneven timestamps, offsets and scales, and a little wobble.
fn turn_set(count: usize) -> Vec<Demonstration> {
    (0..count)
        .map(|k| {
            let kf = k as Real;
            let m = 240 + 37 * k;
            let times: Vec<Real> = (0..m)
                .map(|j| {
                    let u = j as Real / (m - 1) as Real;
                    (2.0 + 0.3 * kf) * (u + 0.04 * (3.0 * u).sin() * u * (1.0 - u))
                })
                .collect();
            let f = DMatrix::from_fn(2, m, |c, j| {
                let s = j as Real / (m - 1) as Real;
                // Down, then a turn near s = 0.5 + wobble, then right.
                let turn = 0.5 + 0.03 * kf;
                let smooth = ((s - turn) / 0.04).tanh();
                let x = 40.0 * s + 8.0 * (s - turn) * smooth + 0.4 * (9.0 * s + kf).sin();
                let y = -30.0 * (1.0 - s) * (1.0 + 0.05 * kf) + 6.0 * smooth + 0.3 * kf;
                if c == 0 { x + 2.0 * kf } else { y }
            });
            Demonstration::new(format!("turn {k}"), vec!["x".into(), "y".into()], times, f).unwrap()
        })
        .collect()
}

fn opts(order: usize, alpha: Real, beta: Real) -> OptimizeOptions {
    OptimizeOptions {
        order,
        basis: SetBasis::NBernstein { delta: Some(60.0) },
        alpha,
        beta,
        samples: Some(300),
        ..OptimizeOptions::default()
    }
}

/// Inner points moved off the start by a smooth bump, so no gradient vanishes by symmetry.
fn perturbed(start: &DMatrix<Real>) -> DMatrix<Real> {
    let mut p = start.clone();
    let n = p.ncols() - 1;
    for i in 1..n {
        for c in 0..p.nrows() {
            p[(c, i)] += 1.5 * ((i * (c + 2)) as Real).sin();
        }
    }
    p
}

fn max_abs(m: &DMatrix<Real>) -> Real {
    m.amax()
}

#[test]
fn gradients_match_central_finite_differences() {
    // Every term active; every sample in the smooth max, then only the faster ones.
    for min_speed in [0.0, 0.8] {
        check_gradients(min_speed);
    }
}

fn check_gradients(min_speed: Real) {
    let demos = turn_set(4);
    let o = OptimizeOptions {
        min_speed,
        ..opts(12, 0.7, 3.0)
    };
    let problem = SetProblem::new(&demos, &o).unwrap();
    let p = perturbed(&problem.start());
    let at = problem.evaluate(&p).unwrap();
    let n = p.ncols() - 1;
    let scale = max_abs(&p);
    let h = 1e-6 * scale;
    type Pick = fn(&vap_core::optimize::Terms) -> Real;
    let terms: [(&str, Pick, &DMatrix<Real>); 4] = [
        ("recons", |t| t.recons, &at.gradients.recons),
        ("energy", |t| t.energy, &at.gradients.energy),
        ("curvature", |t| t.curvature_smooth, &at.gradients.curvature),
        ("objective", |t| t.objective, &at.gradients.objective),
    ];
    for (name, pick, grad) in terms {
        let mut fd = DMatrix::zeros(p.nrows(), p.ncols());
        for i in 1..n {
            for c in 0..p.nrows() {
                let mut plus = p.clone();
                plus[(c, i)] += h;
                let mut minus = p.clone();
                minus[(c, i)] -= h;
                let fp = pick(&problem.evaluate(&plus).unwrap().terms);
                let fm = pick(&problem.evaluate(&minus).unwrap().terms);
                fd[(c, i)] = (fp - fm) / (2.0 * h);
            }
        }
        let err = max_abs(&(&fd - grad));
        let size = max_abs(grad);
        assert!(size > 0.0, "{name}: zero gradient");
        assert!(
            err <= 1e-5 * size,
            "{name} (min_speed {min_speed}): analytic vs finite differences differ by {err:e} \
             (gradient size {size:e})\n\
             analytic {grad}\nfd {fd}"
        );
        // The endpoint columns are fixed: zero gradient there.
        assert!(
            grad.column(0)
                .iter()
                .chain(grad.column(n).iter())
                .all(|g| *g == 0.0)
        );
    }
    if min_speed > 0.0 {
        return;
    }
    // The smooth max bounds the true max from above, within T·ln m.
    let t = at.terms;
    let max = t.max_curvature.unwrap();
    assert!(t.curvature_smooth >= max, "{t:?}");
    assert!(
        t.curvature_smooth <= max + problem.temperature() * (300.0_f64).ln() + 1e-12,
        "{t:?}"
    );
}

#[test]
fn zero_weights_give_the_least_squares_mean_of_the_cloned_demos() {
    let demos = turn_set(5);
    let problem = SetProblem::new(&demos, &opts(14, 0.0, 0.0)).unwrap();
    // Direct least squares: τ̄ ≈ σ·a₀ + ζ·aₙ + P_in·A_in, solved by SVD of A_inᵀ.
    let tau = problem.target();
    let a = problem.basis().matrix(problem.grid()).unwrap(); // (n+1) × m
    let n = problem.basis().order();
    let (sigma, zeta) = (problem.source().to_vec(), problem.sink().to_vec());
    let m = tau.ncols();
    let rhs = DMatrix::from_fn(m, 2, |j, c| {
        tau[(c, j)] - sigma[c] * a[(0, j)] - zeta[c] * a[(n, j)]
    });
    let design = a.rows(1, n - 1).transpose();
    let inner = design.svd(true, true).solve(&rhs, 1e-14).unwrap(); // (n−1) × 2
    let start = problem.start();
    let scale = max_abs(&start);
    for i in 1..n {
        for c in 0..2 {
            let (got, want) = (start[(c, i)], inner[(i - 1, c)]);
            assert!(
                (got - want).abs() <= 1e-8 * scale,
                "start point {i} dim {c}: {got} vs least squares {want}"
            );
        }
    }
    // τ̄ is the mean of the clones' targets: the mean of the cloned encodings decoded, plus the
    // mean encoding residual; at least its ends are the common source and sink.
    assert_eq!(tau.column(0).as_slice(), &sigma[..]);
    assert_eq!(tau.column(m - 1).as_slice(), &zeta[..]);

    // The optimiser leaves it there …
    let out = problem.optimize(|_| ControlFlow::Continue(())).unwrap();
    assert!(out.converged, "{:?}", out.stop);
    assert!(
        max_abs(&(out.encoding.points() - &start)) <= 1e-8 * scale,
        "moved from the least-squares mean"
    );
    // … and comes back to it from elsewhere (L_Recons is a convex quadratic).
    let away = perturbed(&start);
    let back = problem
        .optimize_from(&away, |_| ControlFlow::Continue(()))
        .unwrap();
    let gap = max_abs(&(back.encoding.points() - &start));
    assert!(
        gap <= 1e-5 * scale,
        "L-BFGS ended {gap:e} from the minimiser ({:?}, {} iterations)",
        back.stop,
        back.iterations
    );
    assert!(back.terms.recons <= out.terms.recons * (1.0 + 1e-9));
}

#[test]
fn endpoints_stay_bit_exact_and_the_objective_never_increases() {
    let demos = turn_set(4);
    for (alpha, beta) in [(5e-4, 50.0), (5e-4, 0.0), (0.0, 50.0), (2.0, 0.5)] {
        let problem = SetProblem::new(&demos, &opts(15, alpha, beta)).unwrap();
        let mut trace = Vec::new();
        let out = problem
            .optimize(|p| {
                trace.push(p.objective);
                ControlFlow::Continue(())
            })
            .unwrap();
        let what = format!("α = {alpha}, β = {beta}");
        let p = out.encoding.points();
        let n = p.ncols() - 1;
        assert_eq!(p.column(0).as_slice(), problem.source(), "{what}");
        assert_eq!(p.column(n).as_slice(), problem.sink(), "{what}");
        for c in problem.clones() {
            assert_eq!(c.points.column(0).as_slice(), problem.source(), "{what}");
            assert_eq!(c.points.column(n).as_slice(), problem.sink(), "{what}");
        }
        // The decoded optimum starts and ends there too.
        let ends = out.encoding.decode(&[0.0, 1.0]).unwrap();
        assert_eq!(ends.column(0).as_slice(), problem.source(), "{what}");
        assert_eq!(ends.column(1).as_slice(), problem.sink(), "{what}");
        assert!(
            out.terms.objective <= out.start.objective,
            "{what}: {out:?}"
        );
        assert!(trace.windows(2).all(|w| w[1] <= w[0]), "{what}: {trace:?}");
        assert_eq!(trace.len(), out.iterations + 1, "{what}");
        assert!(out.iterations > 0, "{what}: did not move");
        assert!(out.recons.is_finite() && out.recons >= 0.0);
        // Energy and max κ fall below the demonstrations' average on this set.
        assert!(out.energy.reduction_pct > 0.0, "{what}: {:?}", out.energy);
        let k = out.max_curvature.unwrap();
        assert!(k.reduction_pct > 0.0, "{what}: {k:?}");
        if alpha > 0.0 {
            // With a weight on it, the max κ is no higher than at the start.
            assert!(
                out.terms.max_curvature.unwrap() <= out.start.max_curvature.unwrap() * (1.0 + 1e-9),
                "{what}: {:?} vs {:?}",
                out.terms,
                out.start
            );
        }
    }
}

#[test]
fn weights_pull_the_way_they_should() {
    // A large β lowers the energy more than a small one; a large α lowers the max κ more.
    let demos = turn_set(4);
    let run = |alpha, beta| optimize(&demos, &opts(15, alpha, beta)).unwrap().terms;
    let (base, energetic, smooth) = (run(0.0, 0.0), run(0.0, 500.0), run(200.0, 0.0));
    assert!(energetic.energy < base.energy, "{energetic:?} vs {base:?}");
    assert!(
        smooth.max_curvature.unwrap() < 0.9 * base.max_curvature.unwrap(),
        "{smooth:?} vs {base:?}"
    );
    assert!(energetic.recons >= base.recons && smooth.recons >= base.recons);
}

#[test]
fn progress_can_cancel_and_the_budget_is_kept() {
    let demos = turn_set(3);
    let problem = SetProblem::new(&demos, &opts(12, 5e-4, 50.0)).unwrap();
    let out = problem
        .optimize(|p| {
            if p.iteration == 2 {
                ControlFlow::Break(())
            } else {
                ControlFlow::Continue(())
            }
        })
        .unwrap();
    assert_eq!(
        (out.stop, out.iterations, out.converged),
        (Stop::Cancelled, 2, false)
    );
    let few = OptimizeOptions {
        max_iterations: 3,
        ..opts(12, 5e-4, 50.0)
    };
    let out = optimize(&demos, &few).unwrap();
    assert!(out.iterations <= 3 && out.terms.objective <= out.start.objective);
}

#[test]
fn automatic_delta_ramp_cloning_and_default_grid() {
    let demos = turn_set(3);
    let o = OptimizeOptions {
        order: 10,
        basis: SetBasis::NBernstein { delta: None },
        clone_method: CloneMethod::Ramp,
        samples: None,
        ..OptimizeOptions::default()
    };
    let problem = SetProblem::new(&demos, &o).unwrap();
    assert!(problem.delta_searched());
    let delta = problem.basis().kind().delta().unwrap();
    assert!((1e-2..=1e5).contains(&delta), "δ = {delta}");
    // The grid defaults to the longest demonstration.
    let longest = demos.iter().map(Demonstration::sample_count).max().unwrap();
    assert_eq!(problem.grid().len(), longest);
    let out = problem.optimize(|_| ControlFlow::Continue(())).unwrap();
    assert!(out.terms.objective <= out.start.objective);
    let bern = OptimizeOptions {
        basis: SetBasis::Bernstein,
        ..o
    };
    assert!(optimize(&demos, &bern).is_ok());
}

#[test]
fn a_given_source_and_sink_are_used_exactly() {
    let demos = turn_set(3);
    let o = OptimizeOptions {
        source: Some(vec![1e9 + 0.1, -3.0]),
        sink: Some(vec![1e9 + 50.3, -7.0]),
        ..opts(10, 5e-4, 50.0)
    };
    let out = optimize(&demos, &o).unwrap();
    let p = out.encoding.points();
    assert_eq!(p.column(0).as_slice(), &[1e9 + 0.1, -3.0]);
    assert_eq!(p.column(10).as_slice(), &[1e9 + 50.3, -7.0]);
    assert!(out.recons.is_finite() && out.terms.objective <= out.start.objective);
}

#[test]
fn degenerate_sets_give_typed_errors_or_finite_results() {
    let demos = turn_set(2);
    let e = |r: vap_core::Result<_>| r.map(|_: vap_core::optimize::Optimized| ()).unwrap_err();
    assert!(matches!(
        e(optimize(&[], &opts(5, 5e-4, 50.0))),
        CoreError::SizeMismatch { .. }
    ));
    // Different d.
    let three = Demonstration::uniform(
        "3d",
        vec!["x".into(), "y".into(), "z".into()],
        10.0,
        DMatrix::from_fn(3, 100, |c, j| (c * j) as Real),
    )
    .unwrap();
    assert_eq!(
        e(optimize(&[demos[0].clone(), three], &opts(5, 5e-4, 50.0))),
        CoreError::SizeMismatch {
            what: "dims of a demonstration vs the set's first",
            expected: 2,
            got: 3
        }
    );
    // d = 1: no curvature with α > 0, fine without.
    let line = |k: usize| {
        Demonstration::uniform(
            "1d",
            vec!["x".into()],
            10.0,
            DMatrix::from_fn(1, 120, |_, j| (j as Real * 0.1).sin() + k as Real),
        )
        .unwrap()
    };
    let ones = [line(0), line(1)];
    assert_eq!(
        e(optimize(&ones, &opts(6, 5e-4, 50.0))),
        CoreError::CurvatureNeedsTwoDims(1)
    );
    let out = optimize(&ones, &opts(6, 0.0, 50.0)).unwrap();
    assert!(out.max_curvature.is_none() && out.recons.is_finite());
    // Bad weights and sizes.
    for (alpha, beta) in [(-1.0, 0.0), (Real::NAN, 0.0), (0.0, Real::INFINITY)] {
        assert!(matches!(
            e(optimize(&demos, &opts(5, alpha, beta))),
            CoreError::InvalidParameter { .. }
        ));
    }
    let bad_sharp = OptimizeOptions {
        sharpness: 0.0,
        ..opts(5, 5e-4, 50.0)
    };
    assert!(matches!(
        e(optimize(&demos, &bad_sharp)),
        CoreError::InvalidParameter { .. }
    ));
    let few = OptimizeOptions {
        samples: Some(5),
        ..opts(5, 5e-4, 50.0)
    };
    assert!(matches!(
        e(optimize(&demos, &few)),
        CoreError::TooFewSamples { .. }
    ));
    assert!(matches!(
        e(optimize(&demos, &opts(400, 5e-4, 50.0))),
        CoreError::TooFewSamples { .. }
    ));
    let wrong_sink = OptimizeOptions {
        sink: Some(vec![1.0]),
        ..opts(5, 5e-4, 50.0)
    };
    assert!(matches!(
        e(optimize(&demos, &wrong_sink)),
        CoreError::SizeMismatch { .. }
    ));
    assert!(matches!(
        e(optimize(&demos, &opts(0, 5e-4, 50.0))),
        CoreError::OrderTooSmall(0)
    ));

    // One demonstration: the optimum is that demonstration's own smoothing.
    let one = optimize(&demos[..1], &opts(12, 5e-4, 50.0)).unwrap();
    assert!(one.recons.is_finite() && one.terms.objective <= one.start.objective);
    // Order 1: nothing to optimise, the straight line. (Bernstein: N-Bernstein of order 1 at
    // δ = 60 has a speed of ~1e-13 near the ends, where κ is round-off over speed².)
    let order_one = OptimizeOptions {
        basis: SetBasis::Bernstein,
        ..opts(1, 5e-4, 50.0)
    };
    let line_only = optimize(&demos, &order_one).unwrap();
    assert_eq!(line_only.iterations, 0);
    let k = line_only.max_curvature.unwrap().optimized;
    assert!(k.abs() < 1e-12, "max κ of a straight line: {k}");

    // Constant demonstrations: everything is zero, nothing is NaN.
    let still = |v: Real| {
        Demonstration::uniform(
            "still",
            vec!["x".into(), "y".into()],
            10.0,
            DMatrix::from_element(2, 50, v),
        )
        .unwrap()
    };
    for set in [vec![still(2.0), still(2.0)], vec![still(1.0), still(3.0)]] {
        let out = optimize(&set, &opts(8, 5e-4, 50.0)).unwrap();
        let k = out.max_curvature.unwrap();
        for v in [
            k.demos_mean,
            k.optimized,
            k.reduction_pct,
            out.energy.demos_mean,
            out.energy.optimized,
            out.energy.reduction_pct,
            out.recons,
        ] {
            assert!(v.is_finite(), "{out:?}");
        }
        assert!(out.encoding.points().iter().all(|v| v.is_finite()));
    }
}

#[test]
fn min_speed_leaves_slow_samples_out_of_max_curvature() {
    let demos = turn_set(4);
    let run = |min_speed| {
        let o = OptimizeOptions {
            min_speed,
            ..opts(12, 5e-4, 50.0)
        };
        optimize(&demos, &o).unwrap().max_curvature.unwrap()
    };
    let (all, fast) = (run(0.0), run(1.0));
    // Fewer samples, no higher a max, for the demonstrations and for the optimum.
    assert!(fast.demos_mean <= all.demos_mean, "{fast:?} vs {all:?}");
    assert!(
        fast.demos_mean < all.demos_mean,
        "the turn is slow: {fast:?} vs {all:?}"
    );
    assert!(fast.optimized > 0.0);
    for bad in [-0.1, 1.5, Real::NAN] {
        let o = OptimizeOptions {
            min_speed: bad,
            ..opts(12, 5e-4, 50.0)
        };
        assert!(matches!(
            optimize(&demos, &o),
            Err(CoreError::InvalidParameter { .. })
        ));
    }
}

/// The editor runs the optimisation in slices: a run in pieces must be the one-shot
/// run, step for step (L-BFGS keeps its memory across pieces).
#[test]
fn a_run_in_pieces_is_the_one_shot_run() {
    let demos = turn_set(3);
    let problem = SetProblem::new(&demos, &opts(12, 5e-4, 50.0)).unwrap();
    let whole = problem.optimize(|_| ControlFlow::Continue(())).unwrap();
    assert!(whole.iterations > 10, "{} iterations", whole.iterations);
    for every in [1, 3, 7] {
        let mut run = problem.start_run(&problem.start()).unwrap();
        let mut pieces = 0;
        let mut seen = Vec::new();
        while !run.advance(&problem, |p| {
            seen.push(p.iteration);
            if p.iteration > 0 && p.iteration % every == 0 {
                ControlFlow::Break(())
            } else {
                ControlFlow::Continue(())
            }
        }) {
            pieces += 1;
            // Between pieces the best points so far are a valid encoding, pinned at the ends.
            let so_far = run.result(&problem).unwrap();
            assert_eq!(so_far.stop, Stop::Cancelled);
            assert!(so_far.terms.objective <= so_far.start.objective);
            assert!(pieces <= whole.iterations, "no progress");
        }
        assert_eq!(pieces, whole.iterations / every, "pieces of {every}");
        // The callback saw every iteration once, in order.
        assert_eq!(seen, (0..=whole.iterations).collect::<Vec<_>>());
        let pieced = run.result(&problem).unwrap();
        assert_eq!(pieced, whole, "pieces of {every} iterations");
    }
    // A run from one problem cannot be finished against another.
    let other = SetProblem::new(&demos, &opts(9, 5e-4, 50.0)).unwrap();
    let run = problem.start_run(&problem.start()).unwrap();
    assert!(run.result(&other).is_err());
}

#[test]
fn the_default_shape_clones_start_and_end_exactly_at_the_common_ends() {
    assert_eq!(
        OptimizeOptions::default().clone_method,
        CloneMethod::Shape,
        "the shape clone is the default"
    );
    let demos = turn_set(4);
    // A sink moved off the mean, so every member really is warped.
    for sink in [None, Some(vec![55.0, 12.0]), Some(vec![-20.0, 30.0])] {
        let o = OptimizeOptions {
            sink: sink.clone(),
            ..opts(12, 5e-4, 50.0)
        };
        let problem = SetProblem::new(&demos, &o).unwrap();
        let (source, sink) = (problem.source().to_vec(), problem.sink().to_vec());
        let ext = vap_core::near::extent(&problem.target());
        for (i, c) in problem.clones().iter().enumerate() {
            let n = c.points.ncols() - 1;
            let enc = vap_core::Encoding::from_points(
                problem.basis().clone(),
                vap_core::Endpoints::Pinned,
                c.points.clone(),
                vap_core::ErrorMeasures::of(&DMatrix::zeros(2, 1)),
            )
            .unwrap();
            let curve = enc.decode(&[0.0, 1.0]).unwrap();
            for k in 0..2 {
                assert_eq!(c.points[(k, 0)], source[k], "member {i}: source");
                assert_eq!(c.points[(k, n)], sink[k], "member {i}: sink");
                assert!(
                    (curve[(k, 0)] - source[k]).abs() <= 1e-9 * ext,
                    "member {i}, sink {sink:?}: the curve starts {} from the source",
                    curve[(k, 0)] - source[k]
                );
                assert!(
                    (curve[(k, 1)] - sink[k]).abs() <= 1e-9 * ext,
                    "member {i}, sink {sink:?}: the curve ends {} from the sink",
                    curve[(k, 1)] - sink[k]
                );
            }
        }
    }
}

#[test]
fn the_near_fit_keeps_the_start_near_its_path() {
    use vap_core::near::{Fit, reach};
    let demos = turn_set(3);
    // Bernstein at a high order throws VAPs off a sharp turn.
    let o = |fit| OptimizeOptions {
        order: 25,
        basis: SetBasis::Bernstein,
        fit,
        reach: 0.1,
        samples: Some(300),
        ..OptimizeOptions::default()
    };
    let free = SetProblem::new(&demos, &o(Fit::Free)).unwrap();
    let near = SetProblem::new(&demos, &o(Fit::Near)).unwrap();
    let r_free = reach(&free.start(), &free.target());
    let r_near = reach(&near.start(), &near.target());
    assert!(r_free > 0.1, "the free start's reach {r_free}");
    assert!(r_near <= 0.1 + 1e-9, "the near start's reach {r_near}");
    let out = near.optimize(|_| ControlFlow::Continue(())).unwrap();
    assert!(out.reach.is_finite() && out.terms.objective <= out.start.objective);
    let bad = OptimizeOptions {
        reach: -1.0,
        ..o(Fit::Near)
    };
    assert!(matches!(
        SetProblem::new(&demos, &bad),
        Err(CoreError::InvalidParameter { what: "reach", .. })
    ));
}
