//! DMP baseline speed (docs/method.md §6): fit and rollout at m = 1000, d = 2, K = 20, apart and together.

// Bench inputs are constants: a failure here is a bug in the bench, not user data.
#![allow(clippy::expect_used)]
use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use vap_core::Demonstration;
use vap_core::dmp::{Dmp, DmpParams, RolloutOptions};
use vap_core::synth::bench_turn;

/// The sharp turn of the encoding bench ([`bench_turn`]), over 2 s.
fn demo(d: usize, m: usize) -> Demonstration {
    let (t, f) = bench_turn(d, m);
    let dims = (0..d).map(|c| format!("d{c}")).collect();
    Demonstration::new("sharp", dims, t.iter().map(|s| 2.0 * s).collect(), f).expect("valid demo")
}

fn benches(c: &mut Criterion) {
    let demo = demo(2, 1000);
    let t = demo.t_norm();
    let params = DmpParams::new(20);
    c.bench_function("dmp fit+rollout m=1000 d=2 K=20", |b| {
        b.iter(|| {
            let dmp = Dmp::fit(black_box(&demo), &params).expect("fits");
            dmp.rollout(&t, &RolloutOptions::default())
                .expect("rolls out")
        });
    });
    c.bench_function("dmp fit m=1000 d=2 K=20", |b| {
        b.iter(|| Dmp::fit(black_box(&demo), &params).expect("fits"));
    });
    let dmp = Dmp::fit(&demo, &params).expect("fits");
    c.bench_function("dmp rollout m=1000 d=2 K=20", |b| {
        b.iter(|| {
            dmp.rollout(black_box(&t), &RolloutOptions::default())
                .expect("rolls out")
        });
    });
}

criterion_group!(dmp_benches, benches);
criterion_main!(dmp_benches);
