//! The encodings beyond the paper at the target size (m = 1000, d = 2): the warped attention
//! timing's search (n = 30, δ searched at each warp) against the uniform automatic δ it
//! starts from, and the periodic basis's fit (n = 21) at fixed and automatic δ.

// Bench inputs are constants: a failure here is a bug in the bench, not user data.
#![allow(clippy::expect_used)]
use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::DMatrix;
use std::hint::black_box;
use vap_core::attention::{DEFAULT_EVALUATIONS, search_timing};
use vap_core::delta::AutoDelta;
use vap_core::encode::{Encoder, Endpoints};
use vap_core::periodic::{PeriodicBasis, fit_points, search_delta};
use vap_core::synth::bench_turn;

fn benches(c: &mut Criterion) {
    let (t, f) = bench_turn(2, 1000);
    let mut enc = Encoder::new();
    c.bench_function("timing m=1000 n=30 d=2 uniform auto delta", |b| {
        b.iter(|| {
            AutoDelta::new(30)
                .search(&mut enc, black_box(&t), black_box(&f))
                .expect("searches")
        });
    });
    c.bench_function("timing m=1000 n=30 d=2 warped (searched with delta)", |b| {
        b.iter(|| {
            search_timing(
                &mut enc,
                30,
                None,
                Endpoints::Pinned,
                black_box(&t),
                black_box(&f),
                DEFAULT_EVALUATIONS,
            )
            .expect("searches")
        });
    });
    // A loop: one cycle of 1000 samples.
    let phases: Vec<f64> = (0..1000).map(|j| j as f64 / 1000.0).collect();
    let loop_f = DMatrix::from_fn(2, 1000, |c, j| {
        let a = std::f64::consts::TAU * phases[j];
        if c == 0 {
            20.0 * a.cos() + 6.0 * (2.0 * a).cos()
        } else {
            14.0 * a.sin()
        }
    });
    let basis = PeriodicBasis::new(21, 300.0).expect("valid basis");
    c.bench_function("periodic m=1000 n=21 d=2 fixed delta", |b| {
        b.iter(|| fit_points(&basis, black_box(&phases), black_box(&loop_f)).expect("fits"));
    });
    let mut group = c.benchmark_group("periodic search");
    group.sample_size(10);
    group.bench_function("periodic m=1000 n=21 d=2 auto delta", |b| {
        b.iter(|| search_delta(21, black_box(&phases), black_box(&loop_f)).expect("searches"));
    });
    group.finish();
}

criterion_group!(timing_benches, benches);
criterion_main!(timing_benches);
