//! The near fit against the free fit, both with automatic δ: m = 1000, n = 30, d = 2 (the
//! sharp turn of `bench_turn`, whose free VAPs leave the path). Target: near ≤ 3 × free.

// Bench inputs are constants: a failure here is a bug in the bench, not user data.
#![allow(clippy::expect_used)]
use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use vap_core::Demonstration;
use vap_core::delta::encode_auto;
use vap_core::encode::Endpoints;
use vap_core::near::{NearOptions, encode_near_auto};
use vap_core::synth::bench_turn;

fn benches(c: &mut Criterion) {
    let (_, f) = bench_turn(2, 1000);
    let demo = Demonstration::uniform("turn", vec!["x".into(), "y".into()], 1.0, f)
        .expect("valid demonstration");
    c.bench_function("free fit m=1000 n=30 d=2 auto delta", |b| {
        b.iter(|| encode_auto(black_box(&demo), 30, Endpoints::Pinned).expect("encodes"));
    });
    let opts = NearOptions::default();
    c.bench_function("near fit m=1000 n=30 d=2 auto delta", |b| {
        b.iter(|| {
            encode_near_auto(black_box(&demo), 30, Endpoints::Pinned, &opts).expect("encodes")
        });
    });
}

criterion_group!(near_benches, benches);
criterion_main!(near_benches);
