//! The Krylov and Householder fits side by side over the number of dims (n = 30, δ = 100,
//! m = 250, 1000, 5000; best of 5 runs each): where `encode::KRYLOV_MAX_DIMS` comes from.
//! `cargo run --profile bench -p vap-core --example dims` (set the constant high to see the
//! Krylov side above it).
#![allow(clippy::expect_used, clippy::print_stdout)]
use std::hint::black_box;
use vap_core::basis::Basis;
use vap_core::encode::{Encoder, Endpoints};
fn main() {
    for &m in &[250usize, 1000, 5000] {
        for &d in &[1usize, 2, 3, 4, 6, 8, 12, 16, 24] {
            let (t, f) = vap_core::synth::bench_turn(d, m);
            let basis = Basis::nbernstein(30, 100.0).expect("basis");
            let mut best = [f64::INFINITY; 2];
            for (slot, mut enc) in [Encoder::new(), Encoder::householder_only()]
                .into_iter()
                .enumerate()
            {
                for _ in 0..5 {
                    let iters = (200_000 / (m * d)).max(3);
                    let s = std::time::Instant::now();
                    for _ in 0..iters {
                        black_box(enc.encode(&basis, Endpoints::Pinned, &t, &f).expect("enc"));
                    }
                    best[slot] = best[slot].min(s.elapsed().as_secs_f64() * 1e6 / iters as f64);
                }
            }
            println!(
                "m={m} d={d}: krylov {:.1} µs, householder {:.1} µs, ratio {:.2}",
                best[0],
                best[1],
                best[1] / best[0]
            );
        }
    }
}
