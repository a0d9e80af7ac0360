//! The Rust side of `scripts/bench.sh`: the same work as the peers in `benches/peers/`, on the
//! 210 LASA demonstrations, on one thread or on rayon's pool, one JSON line per run.
//!
//! ```text
//! vap-bench encode [--order N] [--threads T]   automatic-δ N-Bernstein encoding (pinned)
//! vap-bench dmp [--weights K] [--threads T]    DMP fit + rollout on the demo's own grid
//! vap-bench fma                                scalar f64 multiply-add rate of this machine
//! vap-bench kernel                             fixed and automatic δ at m = 1000, n = 30, d = 2
//! vap-bench sweep OUT.json                     fixed-δ time over m = 10³…10⁶ and n = 5…100
//! vap-bench accuracy                           default δ search vs the docs/method.md §3 reference
//! vap-bench krylov                             Krylov fits vs Householder fits on LASA
//! ```
//!
//! `--threads 1` runs the demos one after the other on this thread; `--threads 0` (all cores)
//! runs them on rayon's global pool, each demo on one thread.
#![allow(clippy::print_stdout, clippy::expect_used)] // a bench binary: JSON on stdout

use rayon::prelude::*;
use std::hint::black_box;
use std::time::Instant;
use vap_core::basis::Basis;
use vap_core::delta::{AutoDelta, DeltaSearch, SharedGrid, encode_auto};
use vap_core::dmp::{Dmp, DmpParams, RolloutOptions};
use vap_core::encode::KRYLOV_MAX_DELTA;
use vap_core::encode::{Encoder, Endpoints};
use vap_core::{Demonstration, Real};

fn arg(args: &[String], name: &str, default: usize) -> usize {
    args.iter()
        .position(|a| a == name)
        .and_then(|i| args.get(i + 1))
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

fn demos() -> Vec<Demonstration> {
    vap_lasa_tests::shapes()
        .expect("LASA data (pip download into the cache)")
        .into_iter()
        .flat_map(|s| s.demos)
        .collect()
}

/// Runs `work` on every demo (one thread, or rayon's pool) and sums its numbers.
fn over_demos<F>(demos: &[Demonstration], threads: usize, work: F) -> (f64, Vec<Real>)
where
    F: Fn(&Demonstration) -> Vec<Real> + Sync,
{
    let start = Instant::now();
    let rows: Vec<Vec<Real>> = if threads == 1 {
        demos.iter().map(&work).collect()
    } else {
        demos.par_iter().map(&work).collect()
    };
    let secs = start.elapsed().as_secs_f64();
    let mut sums = vec![0.0; rows.first().map_or(0, Vec::len)];
    for r in &rows {
        for (s, v) in sums.iter_mut().zip(r) {
            *s += v;
        }
    }
    (secs, sums)
}

/// One demo's numbers for `vap-bench encode`: l2, evaluations (full, coarse), log₁₀δ, samples.
fn summary(
    demo: &Demonstration,
    (enc, found): (vap_core::Encoding, vap_core::delta::DeltaResult),
) -> Vec<Real> {
    vec![
        enc.error().l2,
        found.evaluated.len() as Real,
        found.coarse.len() as Real,
        found.delta.log10(),
        demo.positions().ncols() as Real,
    ]
}

/// As [`over_demos`] for work on a batch of demos: all of them on one thread, or one
/// contiguous chunk per thread of rayon's pool.
fn over_batches<F>(demos: &[Demonstration], threads: usize, work: F) -> (f64, Vec<Real>)
where
    F: Fn(&[Demonstration]) -> Vec<Vec<Real>> + Sync,
{
    let start = Instant::now();
    let rows: Vec<Vec<Real>> = if threads == 1 {
        work(demos)
    } else {
        let chunk = demos
            .len()
            .div_ceil(rayon::current_num_threads().max(1))
            .max(1);
        demos.par_chunks(chunk).flat_map_iter(&work).collect()
    };
    let secs = start.elapsed().as_secs_f64();
    let mut sums = vec![0.0; rows.first().map_or(0, Vec::len)];
    for r in &rows {
        for (s, v) in sums.iter_mut().zip(r) {
            *s += v;
        }
    }
    (secs, sums)
}

fn set_threads(threads: usize) -> usize {
    if threads != 1 {
        let mut b = rayon::ThreadPoolBuilder::new();
        if threads > 1 {
            b = b.num_threads(threads);
        }
        b.build_global().expect("rayon pool");
    }
    if threads == 1 {
        1
    } else {
        rayon::current_num_threads()
    }
}

/// Scalar f64 multiply-adds per second: sixteen independent chains x ← x·a + b (enough to fill
/// both floating-point ports through the multiply and add latencies), each a separate scalar —
/// no FMA contraction (Rust never contracts), no vectorisation (on x86-64 an empty `asm!` pins
/// each value to its own register every step, which stops LLVM packing the chains into SIMD
/// lanes; elsewhere `black_box` every eight steps). One multiply-add is 2 flops.
fn fma_rate() -> f64 {
    const CHAINS: usize = 16;
    let iters: u64 = 80_000_000;
    let (a, b) = (black_box(0.999_999_9), black_box(1e-7));
    let mut best = 0.0_f64;
    for _ in 0..3 {
        let mut x: [f64; CHAINS] = black_box(std::array::from_fn(|i| 1.0 + 0.1 * i as f64));
        let rounds = iters / (8 * CHAINS as u64);
        let start = Instant::now();
        for _ in 0..rounds {
            for _ in 0..8 {
                for v in x.iter_mut() {
                    *v = *v * a + b;
                    scalar_barrier(v);
                }
            }
            x = black_box(x);
        }
        let secs = start.elapsed().as_secs_f64();
        black_box(x);
        best = best.max((rounds * 8 * CHAINS as u64) as f64 / secs);
    }
    best
}

/// Keeps `v` a lone scalar in a register (x86-64); a no-op elsewhere.
// One of the workspace's `#[allow(unsafe_code)]` sites, all listed with their safety argument in
// ARCHITECTURE.md ("`unsafe` code"): an empty asm! template, a measurement aid only.
#[allow(unsafe_code)]
#[inline(always)]
fn scalar_barrier(v: &mut f64) {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: an empty template; the operand only names the register that holds `v`.
    unsafe {
        std::arch::asm!(
            "/* {0} */",
            inout(xmm_reg) * v,
            options(pure, nomem, nostack)
        );
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = v;
}

/// The sharp-turn demo of the criterion benches (d × m).
fn synthetic(d: usize, m: usize) -> (Vec<Real>, nalgebra::DMatrix<Real>) {
    let t: Vec<Real> = (0..m).map(|j| j as Real / (m - 1) as Real).collect();
    let mj = |s: Real| {
        let s = s.clamp(0.0, 1.0);
        s * s * s * (10.0 - 15.0 * s + 6.0 * s * s)
    };
    let f = nalgebra::DMatrix::from_fn(d, m, |c, j| {
        let s = t[j];
        let (a, b) = (mj(2.0 * s), mj(2.0 * s - 1.0));
        let phase = c as Real * 0.7;
        match c % 2 {
            0 => a + 0.3 * b + 0.01 * (40.0 * s + phase).sin(),
            _ => 0.2 * a + b + 0.01 * (37.0 * s + phase).cos(),
        }
    });
    (t, f)
}

/// Median seconds per call of `f`, repeated for about `budget` seconds (at least 5 calls).
fn time_it(budget: f64, mut f: impl FnMut()) -> f64 {
    f();
    let mut times = Vec::new();
    let start = Instant::now();
    while times.len() < 5 || start.elapsed().as_secs_f64() < budget {
        let s = Instant::now();
        f();
        times.push(s.elapsed().as_secs_f64());
    }
    times.sort_by(f64::total_cmp);
    times[times.len() / 2]
}

fn fixed_time(n: usize, m: usize, budget: f64) -> f64 {
    let (t, f) = synthetic(2, m);
    let basis = Basis::nbernstein(n, 100.0).expect("basis");
    let mut enc = Encoder::new();
    time_it(budget, || {
        black_box(
            enc.encode(&basis, Endpoints::Pinned, &t, &f)
                .expect("encodes"),
        );
    })
}

/// The encoder's Krylov path against Householder QR on every LASA demo at n = 5…40 and
/// δ = 1e-2…1e5 (21 values): the largest relative difference of the
/// errors, of the fitted curves (relative to the data), and the share of fits Krylov served.
fn krylov(demos: &[Demonstration]) {
    let rows: Vec<(Real, Real, usize, usize)> = demos
        .par_iter()
        .flat_map_iter(|demo| {
            let t = demo.t_norm();
            let f = demo.positions().clone();
            let mut fast = Encoder::new();
            let mut reference = Encoder::householder_only();
            let mut out = Vec::new();
            for n in [5usize, 10, 15, 20, 25, 30, 40] {
                for k in 0..=20 {
                    let delta = Real::powf(10.0, -2.0 + 0.35 * k as Real);
                    let basis = Basis::nbernstein(n, delta).expect("basis");
                    let before = fast.solver_counts().krylov;
                    let a = fast.encode(&basis, Endpoints::Pinned, &t, &f).expect("fit");
                    let served = fast.solver_counts().krylov - before;
                    let b = reference.encode(&basis, Endpoints::Pinned, &t, &f).expect("fit");
                    let signed = (a.error().l2 - b.error().l2) / b.error().l2.max(1e-300);
                    let err = signed.abs();
                    let curve = (a.decode(&t).expect("decode") - b.decode(&t).expect("decode"))
                        .norm()
                        / f.norm();
                    if std::env::var("VAP_BENCH_VERBOSE").is_ok() && (err > 1e-9 || curve > 1e-9) {
                        eprintln!(
                            "{} n={n} δ={delta:.3e}: error {signed:.1e}, curve {curve:.1e}, krylov {served}",
                            demo.name()
                        );
                    }
                    out.push((err, curve, served, usize::from(delta <= KRYLOV_MAX_DELTA)));
                }
            }
            out
        })
        .collect();
    let worst_err = rows.iter().map(|r| r.0).fold(0.0, Real::max);
    let worst_curve = rows.iter().map(|r| r.1).fold(0.0, Real::max);
    let served: usize = rows.iter().map(|r| r.2).sum();
    let eligible: usize = rows.iter().map(|r| r.3).sum();
    println!(
        "{{\"task\": \"krylov\", \"fits\": {}, \"eligible\": {eligible}, \"krylov\": {served}, \
         \"worst_error_rel\": {worst_err:e}, \"worst_curve_rel\": {worst_curve:e}}}",
        rows.len()
    );
}

/// The default δ search against docs/method.md §3's reference (a 41-point log-grid on all samples plus
/// bounded Brent refinement of the best cell) on every LASA demo at n = 10, 20, 30: misses
/// (default worse by more than 1e-6 relative) and the evaluations each needed, on all cores.
/// The CPU time this thread has run, in seconds (Linux's schedstat; 0 elsewhere): on a machine
/// shared with other jobs it counts this work alone, where the wall clock also counts waits.
fn thread_cpu_secs() -> f64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse::<f64>().ok())
        .map_or(0.0, |ns| ns * 1e-9)
}

/// The near fit against the free fit on every demonstration at n = 10, 20, 30: demonstrations
/// whose every VAP lies within 0.1 × extent of the path, the worst reach, the error ratio
/// near / free (median and worst over the demonstrations, and the ratio of the two median
/// errors) and the time of each (one thread; wall clock and CPU).
fn near_table(
    demos: &[Demonstration],
    paper: bool,
    orders: &[usize],
    opts: &vap_core::near::NearOptions,
) {
    use vap_core::near::{encode_near_auto, reach};
    let endpoints = if paper {
        Endpoints::Paper
    } else {
        Endpoints::Pinned
    };
    for &order in orders {
        let (mut free_ok, mut near_ok) = (0, 0);
        let (mut free_worst, mut near_worst): (Real, Real) = (0.0, 0.0);
        let mut ratios = Vec::new();
        let (mut free_l2, mut near_l2) = (Vec::new(), Vec::new());
        let (mut free_s, mut near_s, mut evals) = (0.0, 0.0, 0);
        let (mut free_cpu, mut near_cpu) = (0.0, 0.0);
        for demo in demos {
            let f = demo.positions();
            let (start, cpu) = (Instant::now(), thread_cpu_secs());
            let (free, _) = encode_auto(demo, order, endpoints).expect("encodes");
            free_s += start.elapsed().as_secs_f64();
            free_cpu += thread_cpu_secs() - cpu;
            let (start, cpu) = (Instant::now(), thread_cpu_secs());
            let (near, report) = encode_near_auto(demo, order, endpoints, opts).expect("near");
            near_s += start.elapsed().as_secs_f64();
            near_cpu += thread_cpu_secs() - cpu;
            evals += report.evaluations;
            let (rf, rn) = (reach(free.points(), f), reach(near.points(), f));
            free_ok += usize::from(rf <= 0.1);
            near_ok += usize::from(rn <= 0.1);
            free_worst = free_worst.max(rf);
            near_worst = near_worst.max(rn);
            ratios.push(near.error().l2 / free.error().l2);
            free_l2.push(free.error().l2);
            near_l2.push(near.error().l2);
        }
        let median_of = |v: &mut Vec<Real>| {
            v.sort_by(Real::total_cmp);
            v[v.len() / 2]
        };
        let median = median_of(&mut ratios);
        let of_medians = median_of(&mut near_l2) / median_of(&mut free_l2);
        let worst = ratios.last().copied().unwrap_or(Real::NAN);
        println!(
            "{{\"task\": \"near n={order}\", \"endpoints\": \"{}\", \"demos\": {}, \
             \"free_near\": {free_ok}, \"near_near\": {near_ok}, \"free_worst_reach\": {free_worst}, \
             \"near_worst_reach\": {near_worst}, \"median_ratio\": {median}, \"ratio_of_medians\": {of_medians}, \"worst_ratio\": {worst}, \
             \"free_ms_per_demo\": {}, \"near_ms_per_demo\": {}, \"free_cpu_ms_per_demo\": {}, \
             \"near_cpu_ms_per_demo\": {}, \"near_evals_per_demo\": {}}}",
            endpoints.name(),
            demos.len(),
            1e3 * free_s / demos.len() as f64,
            1e3 * near_s / demos.len() as f64,
            1e3 * free_cpu / demos.len() as f64,
            1e3 * near_cpu / demos.len() as f64,
            evals as f64 / demos.len() as f64,
        );
    }
}

fn accuracy(demos: &[Demonstration]) {
    let reference = DeltaSearch {
        grid: 41,
        refine_minima: 1,
        second_within: Real::INFINITY,
        tol_log10: 2e-3,
        max_refine_evals: 12,
        coarse_samples: 0,
        densify_cells: 0,
        slopes: false,
        ..DeltaSearch::default()
    };
    // VAP_BENCH_TRIAL="field=value,…" tries other settings (grid, coarse_samples,
    // coarse_tol_log10, polish_evals, polish_bracket, densify_cells, second_within,
    // refine_minima).
    let mut trial = DeltaSearch::default();
    for kv in std::env::var("VAP_BENCH_TRIAL")
        .unwrap_or_default()
        .split(',')
    {
        let Some((k, v)) = kv.split_once('=') else {
            continue;
        };
        let x: Real = v.parse().expect("a number");
        match k {
            "grid" => trial.grid = x as usize,
            "coarse_samples" => trial.coarse_samples = x as usize,
            "coarse_per_function" => trial.coarse_per_function = x as usize,
            "coarse_tol_log10" => trial.coarse_tol_log10 = x,
            "polish_evals" => trial.polish_evals = x as usize,
            "polish_bracket" => trial.polish_bracket = x,
            "densify_cells" => trial.densify_cells = x as usize,
            "second_within" => trial.second_within = x,
            "refine_minima" => trial.refine_minima = x as usize,
            "max_refine_evals" => trial.max_refine_evals = x as usize,
            "tol_log10" => trial.tol_log10 = x,
            "slopes" => trial.slopes = x != 0.0,
            other => panic!("unknown setting {other}"),
        }
    }
    // VAP_BENCH_ORDERS="5,15,…" tries other orders than n = 10, 20, 30.
    let orders: Vec<usize> = std::env::var("VAP_BENCH_ORDERS").map_or_else(
        |_| vec![10, 20, 30],
        |v| {
            v.split(',')
                .map(|n| n.trim().parse().expect("an order"))
                .collect()
        },
    );
    let cases: Vec<(usize, &Demonstration)> = orders
        .iter()
        .flat_map(|&n| demos.iter().map(move |d| (n, d)))
        .collect();
    // VAP_BENCH_SHARED=1 takes the grid's subsample fits from one shared grid per order, as
    // `vap-bench encode` does (LASA's demos share one time grid, to rounding).
    let shared: Vec<(usize, SharedGrid)> = if std::env::var_os("VAP_BENCH_SHARED").is_some() {
        orders
            .iter()
            .filter_map(|&n| Some((n, SharedGrid::new(n, &demos[0].t_norm(), &trial)?)))
            .collect()
    } else {
        Vec::new()
    };
    let rows: Vec<(bool, Real, usize, usize)> = cases
        .par_iter()
        .map(|&(n, demo)| {
            let t = demo.t_norm();
            let f = demo.positions();
            // The reference fits by Householder only, so the Krylov path is checked too.
            let mut enc = Encoder::new();
            let r = AutoDelta::new(n)
                .settings(reference)
                .search(&mut Encoder::householder_only(), &t, f)
                .expect("ref");
            let d = match shared.iter().find(|(order, _)| *order == n) {
                Some((_, grid)) => AutoDelta::new(n)
                    .settings(trial)
                    .shared(Some(grid))
                    .search(&mut enc, &t, f),
                None => AutoDelta::new(n).settings(trial).search(&mut enc, &t, f),
            }
            .expect("default");
            let worse = d.l2 / r.l2 - 1.0;
            let miss = d.l2 > r.l2 * (1.0 + 1e-6) + 1e-12 * f.norm();
            if miss {
                eprintln!(
                    "miss: {} n={n}: δ {:.6e} l2 {:.9e} vs reference δ {:.6e} l2 {:.9e}",
                    demo.name(),
                    d.delta,
                    d.l2,
                    r.delta,
                    r.l2
                );
            }
            (miss, worse, d.evaluated.len(), d.coarse.len())
        })
        .collect();
    let misses = rows.iter().filter(|r| r.0).count();
    let worst = rows.iter().map(|r| r.1).fold(Real::NEG_INFINITY, Real::max);
    let full = rows.iter().map(|r| r.2).sum::<usize>() as Real / rows.len() as Real;
    let coarse = rows.iter().map(|r| r.3).sum::<usize>() as Real / rows.len() as Real;
    println!(
        "{{\"task\": \"accuracy\", \"cases\": {}, \"misses\": {misses}, \"worst_rel\": {worst}, \
         \"mean_full_evals\": {full}, \"mean_coarse_evals\": {coarse}}}",
        rows.len()
    );
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let task = args.get(1).map_or("encode", String::as_str);
    match task {
        "encode" => {
            let order = arg(&args, "--order", 20);
            let threads = set_threads(arg(&args, "--threads", 1));
            let demos = demos();
            // LASA's demos share one time grid (to rounding). `--shared 2` (the default)
            // encodes them as a batch (`AutoDelta::encode_all`: the grid probed one design at a
            // time for all demos; on all cores one batch per thread), `1` searches each demo
            // with one shared grid, `0` each demo alone.
            let mode = arg(&args, "--shared", 2);
            let (secs, sums) = if mode == 2 {
                over_batches(&demos, threads, |batch| {
                    AutoDelta::new(order)
                        .encode_all(batch)
                        .into_iter()
                        .zip(batch)
                        .map(|(r, demo)| summary(demo, r.expect("encodes")))
                        .collect()
                })
            } else {
                let shared = (mode == 1)
                    .then(|| SharedGrid::new(order, &demos[0].t_norm(), &DeltaSearch::default()))
                    .flatten();
                over_demos(&demos, threads, |demo| {
                    let r = AutoDelta::new(order).shared(shared.as_ref()).encode(demo);
                    summary(demo, r.expect("encodes"))
                })
            };
            println!(
                "{{\"task\": \"nbernstein-auto n={order}\", \"jobs\": {threads}, \"demos\": {}, \
                 \"compute_s\": {secs}, \"sum_l2\": {}, \"sum_full_evals\": {}, \
                 \"sum_coarse_evals\": {}, \"sum_log10_delta\": {}, \"sum_samples\": {}}}",
                demos.len(),
                sums[0],
                sums[1],
                sums[2],
                sums[3],
                sums[4]
            );
        }
        "dmp" => {
            let weights = arg(&args, "--weights", 20);
            let threads = set_threads(arg(&args, "--threads", 1));
            let demos = demos();
            let params = DmpParams::new(weights);
            let (secs, sums) = over_demos(&demos, threads, |demo| {
                let dmp = Dmp::fit(demo, &params).expect("fits");
                let t = demo.t_norm();
                let out = dmp
                    .rollout(&t, &RolloutOptions::default())
                    .expect("rolls out");
                let err = (demo.positions() - out.positions).norm();
                vec![err]
            });
            println!(
                "{{\"task\": \"dmp K={weights}\", \"jobs\": {threads}, \"demos\": {}, \
                 \"compute_s\": {secs}, \"sum_l2\": {}}}",
                demos.len(),
                sums[0]
            );
        }
        "fma" => {
            println!(
                "{{\"task\": \"fma\", \"scalar_madd_per_s\": {}}}",
                fma_rate()
            );
        }
        "kernel" => {
            let (t, f) = synthetic(2, 1000);
            let mut enc = Encoder::new();
            let fixed = fixed_time(30, 1000, 2.0);
            let (mut evals, mut full) = (0, 0);
            let auto = time_it(2.0, || {
                let r = AutoDelta::new(30)
                    .search(&mut enc, &t, &f)
                    .expect("searches");
                evals = r.evaluated.len() + r.coarse.len();
                full = r.evaluated.len();
                black_box(r);
            });
            let basis = Basis::nbernstein(30, 100.0).expect("basis");
            let basis_only = time_it(1.0, || {
                black_box(basis.columns(&t).expect("evaluates"));
            });
            println!(
                "{{\"task\": \"kernel m=1000 n=30 d=2\", \"fixed_s\": {fixed}, \"auto_s\": {auto}, \
                 \"auto_evals\": {evals}, \"auto_full_evals\": {full}, \"basis_s\": {basis_only}}}"
            );
        }
        "sweep" => {
            let out = args.get(2).map_or("sweep.json", String::as_str);
            let mut rows = Vec::new();
            for &m in &[
                1_000usize, 3_000, 10_000, 30_000, 100_000, 300_000, 1_000_000,
            ] {
                let s = fixed_time(30, m, 0.5);
                rows.push(format!("{{\"m\": {m}, \"n\": 30, \"s\": {s}}}"));
            }
            for &n in &[5usize, 10, 20, 30, 50, 75, 100] {
                let s = fixed_time(n, 1000, 0.5);
                rows.push(format!("{{\"m\": 1000, \"n\": {n}, \"s\": {s}}}"));
            }
            let json = format!("[{}]\n", rows.join(",\n "));
            std::fs::write(out, &json).expect("writes the sweep");
            print!("{json}");
        }
        "accuracy" => accuracy(&demos()),
        "near" => {
            let mut opts = vap_core::near::NearOptions::default();
            opts.max_iters = arg(&args, "--iters", opts.max_iters);
            opts.reanchor = arg(&args, "--reanchor", opts.reanchor);
            opts.max_candidates = arg(&args, "--candidates", opts.max_candidates);
            opts.refine_evals = arg(&args, "--refine", opts.refine_evals);
            opts.refine_starts = arg(&args, "--starts", opts.refine_starts);
            opts.reach = arg(&args, "--reach-pct", 10) as Real / 100.0;
            let orders: Vec<usize> = match arg(&args, "--order", 0) {
                0 => vec![10, 20, 30],
                n => vec![n],
            };
            near_table(&demos(), arg(&args, "--paper", 0) == 1, &orders, &opts);
        }
        "krylov" => krylov(&demos()),
        other => {
            eprintln!("vap-bench: unknown task {other}");
            std::process::exit(2);
        }
    }
}
