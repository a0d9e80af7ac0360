//! Real human demonstrations: every LASA shape, Bernstein vs N-Bernstein with automatic δ.
//!
//! Run with `--nocapture` to see the table (median over the 7 demos of each shape).
#![allow(clippy::unwrap_used, clippy::print_stderr)] // a test: failures and tables are the output

use vap_core::basis::Basis;
use vap_core::delta::encode_auto;
use vap_core::encode::{Encoder, Endpoints};
use vap_lasa_tests::{shapes, vap_excursion};

const ORDERS: [usize; 3] = [10, 20, 30];

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let k = v.len();
    if k % 2 == 1 {
        v[k / 2]
    } else {
        0.5 * (v[k / 2 - 1] + v[k / 2])
    }
}

#[test]
fn nbernstein_beats_bernstein_on_every_lasa_shape() {
    let shapes = shapes().unwrap_or_else(|e| panic!("LASA data unavailable: {e}"));
    assert_eq!(shapes.len(), 30, "expected 30 LASA shapes");
    let mut failures = Vec::new();
    let mut ties = Vec::new();
    let mut table = String::from(
        "| shape | n | rmse Bernstein | rmse N-Bernstein | δ* (median) | VAP excursion B (median / max) | VAP excursion NB (median / max) |\n|---|---|---|---|---|---|---|\n",
    );
    let mut all: Vec<(usize, f64, f64)> = Vec::new();
    let mut max_excursion_nb = [0.0f64; 3];
    let mut excursions: Vec<(usize, f64, f64)> = Vec::new();
    let mut max_excursion_b = [0.0f64; 3];
    for shape in &shapes {
        assert_eq!(shape.demos.len(), 7, "{}: demos", shape.name);
        for (oi, &n) in ORDERS.iter().enumerate() {
            let (mut rb, mut rnb, mut deltas, mut xb, mut xnb) =
                (vec![], vec![], vec![], vec![], vec![]);
            for (k, demo) in shape.demos.iter().enumerate() {
                let t = demo.t_norm();
                let f = demo.positions();
                let b = Encoder::new()
                    .encode(&Basis::bernstein(n).unwrap(), Endpoints::Pinned, &t, f)
                    .unwrap();
                let (nb, found) = encode_auto(demo, n, Endpoints::Pinned).unwrap();
                // δ → 0 is Bernstein, so where δ* sits at the bottom of the search range the
                // two are equal up to O(δ); anything worse than that is a search failure.
                if nb.error().l2 > b.error().l2 * (1.0 + 1e-4) {
                    failures.push(format!(
                        "{} demo {} n={n}: N-Bernstein l2 {} (δ={}) > Bernstein {}",
                        shape.name,
                        k + 1,
                        nb.error().l2,
                        found.delta,
                        b.error().l2
                    ));
                }
                if nb.error().l2 >= b.error().l2 {
                    ties.push(format!(
                        "{} demo {} n={n} (δ* = {})",
                        shape.name,
                        k + 1,
                        found.delta
                    ));
                }
                assert!(nb.points().iter().all(|v| v.is_finite()));
                rb.push(b.error().rmse);
                rnb.push(nb.error().rmse);
                deltas.push(found.delta);
                xb.push(vap_excursion(b.points(), f));
                xnb.push(vap_excursion(nb.points(), f));
                all.push((n, b.error().rmse, nb.error().rmse));
            }
            let (mxb, mxnb) = (
                xb.iter().copied().fold(0.0, f64::max),
                xnb.iter().copied().fold(0.0, f64::max),
            );
            max_excursion_b[oi] = max_excursion_b[oi].max(mxb);
            max_excursion_nb[oi] = max_excursion_nb[oi].max(mxnb);
            let (mb, mnb) = (median(rb), median(rnb));
            if mnb >= mb {
                failures.push(format!(
                    "{} n={n}: median rmse N-Bernstein {mnb} ≥ Bernstein {mb}",
                    shape.name
                ));
            }
            table.push_str(&format!(
                "| {} | {n} | {mb:.3} | {mnb:.3} | {:.0} | {:.2} / {:.2} | {:.2} / {:.2} |\n",
                shape.name,
                median(deltas),
                median(xb.clone()),
                mxb,
                median(xnb.clone()),
                mxnb
            ));
            excursions.extend(xb.iter().zip(&xnb).map(|(b, nb)| (oi, *b, *nb)));
        }
    }
    for n in ORDERS {
        let b: Vec<f64> = all.iter().filter(|r| r.0 == n).map(|r| r.1).collect();
        let nb: Vec<f64> = all.iter().filter(|r| r.0 == n).map(|r| r.2).collect();
        table.push_str(&format!(
            "| **all 210 demos** | {n} | {:.3} | {:.3} | | | |\n",
            median(b),
            median(nb)
        ));
    }
    let med_b: Vec<f64> = (0..3)
        .map(|oi| {
            median(
                excursions
                    .iter()
                    .filter(|e| e.0 == oi)
                    .map(|e| e.1)
                    .collect(),
            )
        })
        .collect();
    let med_nb: Vec<f64> = (0..3)
        .map(|oi| {
            median(
                excursions
                    .iter()
                    .filter(|e| e.0 == oi)
                    .map(|e| e.2)
                    .collect(),
            )
        })
        .collect();
    eprintln!("{table}");
    eprintln!(
        "VAP excursion outside the data's bounding box (× box diagonal), n = 10/20/30, over 210 demos:"
    );
    eprintln!("  Bernstein    median {med_b:.3?}  max {max_excursion_b:.1?}");
    eprintln!("  N-Bernstein  median {med_nb:.3?}  max {max_excursion_nb:.1?}");
    eprintln!(
        "demos where N-Bernstein did not beat Bernstein (δ* at the bottom of the range): {ties:?}"
    );
    assert!(
        failures.is_empty(),
        "N-Bernstein lost to Bernstein:\n{}",
        failures.join("\n")
    );
    assert!(
        ties.len() <= 2,
        "N-Bernstein only tied Bernstein on too many demos: {ties:?}"
    );
    // Bernstein's inner points fly away from the curve as n grows; N-Bernstein's stay near it
    // on typical demos (its median excursion is small and far below Bernstein's).
    assert!(
        med_b[0] < med_b[1] && med_b[1] < med_b[2] && med_b[2] > 1e4,
        "Bernstein excursion should grow with n: {med_b:?}"
    );
    for oi in 0..3 {
        assert!(
            med_nb[oi] < 0.1 * med_b[oi] && med_nb[oi] < 20.0,
            "N-Bernstein VAPs at n = {} are not near the curve: median excursion {} (Bernstein {})",
            ORDERS[oi],
            med_nb[oi],
            med_b[oi]
        );
    }
}
