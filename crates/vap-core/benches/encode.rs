//! Encoding speed at the target size: m = 1000, n = 30, d = 2 at fixed δ and automatic δ;
//! fixed δ = 5660 and 1e5 (banded designs); m = 5000, d = 76, n = 30 (a JIGSAWS trial); and
//! a sweep over m = 10³…10⁶.

// Bench inputs are constants: a failure here is a bug in the bench, not user data.
#![allow(clippy::expect_used)]
use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use nalgebra::DMatrix;
use std::hint::black_box;
use vap_core::basis::Basis;
use vap_core::delta::AutoDelta;
use vap_core::encode::{Encoder, Endpoints};
use vap_core::synth::bench_turn;

/// The sharp turn of [`bench_turn`].
fn demo(d: usize, m: usize) -> (Vec<f64>, DMatrix<f64>) {
    bench_turn(d, m)
}

fn benches(c: &mut Criterion) {
    let (t, f) = demo(2, 1000);
    let basis = Basis::nbernstein(30, 100.0).expect("valid basis");
    let mut enc = Encoder::new();
    c.bench_function("encode m=1000 n=30 d=2 fixed delta", |b| {
        b.iter(|| {
            enc.encode(&basis, Endpoints::Pinned, black_box(&t), black_box(&f))
                .expect("encodes")
        });
    });
    c.bench_function("basis eval m=1000 n=30", |b| {
        b.iter(|| basis.columns(black_box(&t)).expect("evaluates"));
    });
    c.bench_function("encode m=1000 n=30 d=2 auto delta", |b| {
        b.iter(|| {
            AutoDelta::new(30)
                .search(&mut enc, black_box(&t), black_box(&f))
                .expect("searches")
        });
    });
    // Large δ, where the design is banded and the Krylov path does not apply: the row-block
    // solver and (at 1e5) the per-sample walk.
    let mut group = c.benchmark_group("encode m=1000 n=30 d=2 large delta");
    for &delta in &[5660.0, 1e5] {
        let wide = Basis::nbernstein(30, delta).expect("valid basis");
        group.bench_with_input(BenchmarkId::from_parameter(delta), &delta, |b, _| {
            b.iter(|| {
                enc.encode(&wide, Endpoints::Pinned, black_box(&t), black_box(&f))
                    .expect("encodes")
            });
        });
    }
    group.finish();
    let (t76, f76) = demo(76, 5000);
    c.bench_function("encode m=5000 n=30 d=76 fixed delta", |b| {
        b.iter(|| {
            enc.encode(&basis, Endpoints::Pinned, black_box(&t76), black_box(&f76))
                .expect("encodes")
        });
    });
    let mut group = c.benchmark_group("sweep m (n=30 d=2 fixed delta)");
    group.sample_size(10);
    for &m in &[1_000usize, 10_000, 100_000, 1_000_000] {
        let (t, f) = demo(2, m);
        group.throughput(Throughput::Elements(m as u64));
        group.bench_with_input(BenchmarkId::from_parameter(m), &m, |b, _| {
            b.iter(|| {
                enc.encode(&basis, Endpoints::Pinned, &t, &f)
                    .expect("encodes")
            });
        });
    }
    group.finish();
}

criterion_group!(encode_benches, benches);
criterion_main!(encode_benches);
