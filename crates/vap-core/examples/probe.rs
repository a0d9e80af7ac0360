//! Runs one encoding case many times (for `perf stat -e cycles:u`, which counts only the
//! cycles this process ran, so a shared machine's load does not enter): `probe CASE ITERS [δ] [m] [n]`.
#![allow(clippy::expect_used, clippy::print_stdout)]
use nalgebra::DMatrix;
use std::hint::black_box;
use vap_core::basis::Basis;
use vap_core::delta::{AutoDelta, DeltaSearch, SharedGrid};
use vap_core::encode::{Encoder, Endpoints};

fn demo(d: usize, m: usize) -> (Vec<f64>, DMatrix<f64>) {
    vap_core::synth::bench_turn(d, m)
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let case = args.get(1).map_or("fixed", String::as_str);
    let iters: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(1000);
    let delta: f64 = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(100.0);
    let m: usize = args.get(4).and_then(|s| s.parse().ok()).unwrap_or(1000);
    let n: usize = args.get(5).and_then(|s| s.parse().ok()).unwrap_or(30);
    let (t, f) = demo(2, m);
    let basis = Basis::nbernstein(n, delta).expect("basis");
    let mut enc = Encoder::new();
    let search = |enc: &mut Encoder| AutoDelta::new(n).search(enc, &t, &f).expect("search");
    let shared = SharedGrid::new(n, &t, &DeltaSearch::default()).expect("shared grid");
    let start = std::time::Instant::now();
    for _ in 0..iters {
        match case {
            "basis" => {
                black_box(basis.columns(black_box(&t)).expect("eval"));
            }
            "count" => {
                let r = search(&mut enc);
                println!(
                    "{} full + {} coarse, δ = {}, solvers {:?}",
                    r.evaluated.len(),
                    r.coarse.len(),
                    r.delta,
                    enc.solver_counts()
                );
                return;
            }
            "slope" => {
                black_box(enc.l2_error_and_slope(&basis, &t, &f).expect("slope"));
            }
            "auto" => {
                black_box(search(&mut enc));
            }
            "shared" => {
                black_box(
                    AutoDelta::new(n)
                        .shared(Some(&shared))
                        .search(&mut enc, &t, &f)
                        .expect("search"),
                );
            }
            _ => {
                black_box(enc.encode(&basis, Endpoints::Pinned, &t, &f).expect("enc"));
            }
        }
    }
    println!(
        "{case}: {:.2} µs/iter (wall)",
        start.elapsed().as_secs_f64() * 1e6 / iters as f64
    );
}
