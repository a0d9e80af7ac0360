//! Automatic-δ encoding of all 210 LASA demonstrations (downloaded at run time).
#![allow(clippy::expect_used)] // a bench: missing data is a setup failure

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use vap_core::delta::encode_auto;
use vap_core::encode::Endpoints;

fn benches(c: &mut Criterion) {
    let shapes = vap_lasa_tests::shapes().expect("LASA data (pip download into the cache)");
    let demos: Vec<_> = shapes.iter().flat_map(|s| s.demos.iter()).collect();
    let mut group = c.benchmark_group("lasa");
    group.sample_size(10);
    group.bench_function("auto delta n=20, all 210 demos, one thread", |b| {
        b.iter(|| {
            for demo in &demos {
                black_box(encode_auto(demo, 20, Endpoints::Pinned).expect("encodes"));
            }
        });
    });
    group.finish();
}

criterion_group!(lasa_benches, benches);
criterion_main!(lasa_benches);
