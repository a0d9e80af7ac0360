//! A speed probe of the core inside the running build: the workload of vap-core's criterion
//! benches `encode m=1000 n=30 d=2 fixed delta` and `… auto delta` ([`bench_turn`]), timed
//! with the platform's clock. The browser test calls it through the page's `speedProbe()` and
//! logs it next to the native figures, so the wasm build's distance to native is measured on
//! the same work.

use serde::Serialize;
use vap_core::basis::Basis;
use vap_core::delta::AutoDelta;
use vap_core::encode::{Encoder, Endpoints};
use vap_core::synth::bench_turn;

use crate::derived::now_secs;

/// Milliseconds per encoding: the median over [`BATCHES`] timed batches of each batch's mean.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SpeedProbe {
    /// Encode at fixed δ = 100 (m = 1000, n = 30, d = 2).
    pub fixed_delta_ms: f64,
    /// Encode with the automatic δ search (same data).
    pub auto_delta_ms: f64,
    /// Repetitions of each.
    pub reps: usize,
}

/// Timed batches per encoding. A browser shares the machine with its own compositor and
/// rasteriser threads, whose bursts land in some batches; the median leaves them out, as the
/// native figures (median of rounds) do. One mean over all repetitions varied widely between
/// two runs of the same build (docs/performance.md, "Web build and editing large
/// demonstrations").
pub const BATCHES: usize = 10;

/// Runs each encoding `reps` times (at least [`BATCHES`]) after one warm-up run, in
/// [`BATCHES`] timed batches.
pub fn speed_probe(reps: usize) -> Result<SpeedProbe, String> {
    let per_batch = reps.div_ceil(BATCHES).max(1);
    let reps = per_batch * BATCHES;
    let (t, f) = bench_turn(2, 1000);
    let basis = Basis::nbernstein(30, 100.0).map_err(|e| e.to_string())?;
    let mut enc = Encoder::new();
    let mut time = |run: &mut dyn FnMut(&mut Encoder) -> Result<(), String>| {
        run(&mut enc)?;
        let mut batches = Vec::with_capacity(BATCHES);
        for _ in 0..BATCHES {
            let start = now_secs();
            for _ in 0..per_batch {
                run(&mut enc)?;
            }
            batches.push((now_secs() - start) * 1000.0 / per_batch as f64);
        }
        batches.sort_by(f64::total_cmp);
        Ok::<f64, String>(0.5 * (batches[BATCHES / 2 - 1] + batches[BATCHES / 2]))
    };
    let fixed_delta_ms = time(&mut |enc| {
        enc.encode(&basis, Endpoints::Pinned, &t, &f)
            .map(|_| ())
            .map_err(|e| e.to_string())
    })?;
    let auto_delta_ms = time(&mut |enc| {
        AutoDelta::new(30)
            .search(enc, &t, &f)
            .map(|_| ())
            .map_err(|e| e.to_string())
    })?;
    Ok(SpeedProbe {
        fixed_delta_ms,
        auto_delta_ms,
        reps,
    })
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_probe_times_both_encodings() {
        let p = super::speed_probe(2).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(p.reps, super::BATCHES, "at least one repetition per batch");
        assert!(p.fixed_delta_ms.is_finite() && p.fixed_delta_ms > 0.0);
        assert!(p.auto_delta_ms > p.fixed_delta_ms, "{p:?}");
    }
}
