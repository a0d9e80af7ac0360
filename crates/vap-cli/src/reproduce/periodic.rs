//! Periodic VAPs in `vap reproduce` (docs/reproduction.md, "Periodic movements"; docs/method.md
//! §17): on the synthetic loops of [`vap_core::loops`] (LASA has no repeated movement), the
//! periodic fit with n points against the open N-Bernstein fit with as many points, a Fourier
//! series with (n − 1)/2 harmonics (n numbers per dim) and the trajectory-fitted rhythmic DMP
//! with n − 1 weights and its anchor (n per dim) — all at equal numbers per dim — and the
//! continuity of each fit across the wrap.

use std::fmt::Write as _;

use serde::Serialize;
use vap_core::delta::encode_auto;
use vap_core::encode::Endpoints;
use vap_core::periodic::{encode_periodic, estimate_period, phases_of};
use vap_core::rhythm::{fourier_l2, rhythmic_dmp_l2};
use vap_core::{Demonstration, Real};

use super::stats::{num, pct, table};
use crate::error::{CliError, Result};

/// The orders compared: odd, so a Fourier series has exactly n numbers per dim.
pub const PERIODIC_ORDERS: [usize; 3] = [9, 15, 21];

/// One loop at one n.
#[derive(Debug, Clone, Serialize)]
pub struct PeriodicRow {
    pub shape: String,
    pub order: usize,
    /// The period used (estimated for a file of several cycles).
    pub period_secs: Real,
    pub estimated: bool,
    /// rmse of each fit.
    pub periodic: Real,
    pub open: Real,
    pub fourier: Real,
    pub dmp: Real,
    /// The largest jump across the wrap of the periodic fit, over the curve's largest value:
    /// position, velocity, acceleration (100 periods on).
    pub periodic_jumps: [Real; 3],
    /// The same of the open fit (its end against its start), single-cycle files only.
    pub open_jumps: Option<[Real; 3]>,
}

/// The periodic evidence.
#[derive(Debug, Clone, Serialize)]
pub struct PeriodicEvidence {
    pub rows: Vec<PeriodicRow>,
}

fn rel(a: &nalgebra::DMatrix<Real>, j: usize, k: usize) -> Real {
    let size = a.amax().max(Real::MIN_POSITIVE);
    (a.column(j) - a.column(k)).amax() / size
}

fn row(demo: &Demonstration, cycles: usize, n: usize) -> vap_core::Result<PeriodicRow> {
    let period = if cycles > 1 {
        estimate_period(demo)
    } else {
        None
    };
    let enc = encode_periodic(demo, n, None, period)?;
    let (phases, _) = phases_of(demo, period)?;
    let f = demo.positions();
    let count = ((f.nrows() * f.ncols()) as Real).sqrt();
    let (open, _) = encode_auto(demo, n - 1, Endpoints::Pinned)?;
    let fourier = fourier_l2(&phases, f, (n - 1) / 2)? / count;
    let (dmp, _) = rhythmic_dmp_l2(&phases, f, n - 1)?;
    let t0 = enc.start_secs();
    let t = [t0, t0 + 100.0 * enc.period_secs()];
    let d = enc.decode_with_derivatives(&t)?;
    let periodic_jumps = [
        rel(&d.positions, 0, 1),
        rel(&d.velocity, 0, 1),
        rel(&d.acceleration, 0, 1),
    ];
    let open_jumps = if cycles == 1 {
        let od = open.decode_with_derivatives(&[0.0, 1.0], demo.duration_secs())?;
        Some([
            rel(&od.positions, 0, 1),
            rel(&od.velocity, 0, 1),
            rel(&od.acceleration, 0, 1),
        ])
    } else {
        None
    };
    Ok(PeriodicRow {
        shape: demo.name().to_owned(),
        order: n,
        period_secs: enc.period_secs(),
        estimated: period.is_some(),
        periodic: enc.error().1,
        open: open.error().rmse,
        fourier,
        dmp: dmp / count,
        periodic_jumps,
        open_jumps,
    })
}

/// The evidence on every loop at [`PERIODIC_ORDERS`].
pub fn periodic() -> Result<PeriodicEvidence> {
    let loops = vap_core::loops::all().map_err(|e| CliError::core("loops", e))?;
    let rows = loops
        .iter()
        .flat_map(|(demo, cycles)| PERIODIC_ORDERS.iter().map(move |&n| row(demo, *cycles, n)))
        .collect::<vap_core::Result<Vec<_>>>()
        .map_err(|e| CliError::core("loops", e))?;
    Ok(PeriodicEvidence { rows })
}

fn gain(a: Real, b: Real) -> Real {
    if b > 0.0 { 100.0 * (1.0 - a / b) } else { 0.0 }
}

fn sci(v: Real) -> String {
    format!("{v:.1e}")
}

/// The report's section.
pub fn report_periodic(s: &mut String, p: &PeriodicEvidence) {
    let _ = writeln!(s, "\n## Periodic movements\n");
    let _ = writeln!(
        s,
        "The synthetic loops of `vap example` (circle-loop, figure-eight, rounded-square, \
         suture-loops; LASA has no repeated movement), rmse in mm, n numbers per dim for every \
         fit: *periodic*: n points of a closed polygon, δ automatic (docs/method.md §17; the \
         multi-cycle file's period estimated); *open*: N-Bernstein of order n − 1 (n points, \
         pinned ends), on the whole file; *Fourier*: (n − 1)/2 harmonics; *rhythmic DMP*: n − 1 \
         weights and the anchor, fitted to the positions (its steady state), width tuned. Gain: \
         100·(1 − e_periodic/e_other).\n"
    );
    table(
        s,
        &[
            "loop",
            "n",
            "period (s)",
            "periodic",
            "open",
            "Fourier",
            "rhythmic DMP",
            "vs open",
            "vs Fourier",
            "vs DMP",
        ],
        p.rows.iter().map(|r| {
            [
                r.shape.clone(),
                r.order.to_string(),
                format!(
                    "{}{}",
                    num(r.period_secs),
                    if r.estimated { " (estimated)" } else { "" }
                ),
                num(r.periodic),
                num(r.open),
                num(r.fourier),
                num(r.dmp),
                pct(gain(r.periodic, r.open)),
                pct(gain(r.periodic, r.fourier)),
                pct(gain(r.periodic, r.dmp)),
            ]
        }),
    );
    let _ = writeln!(
        s,
        "\nAcross the wrap (the largest jump over the curve's largest value, position / velocity \
         / acceleration; the periodic fit 100 periods on, the open fit its end against its start):\n"
    );
    let j = |v: [Real; 3]| format!("{} / {} / {}", sci(v[0]), sci(v[1]), sci(v[2]));
    table(
        s,
        &["loop", "n", "periodic", "open"],
        p.rows.iter().map(|r| {
            [
                r.shape.clone(),
                r.order.to_string(),
                j(r.periodic_jumps),
                r.open_jumps
                    .map_or_else(|| "(not a loop: 3 cycles)".to_owned(), j),
            ]
        }),
    );
}
