//! `vap manipulability`: μ_A = s_max/s_min of a basis matrix on uniform samples (docs/method.md §5), for
//! the VAP bases and the DMP forcing basis (`--basis dmp`, `--order` = K weights).

use std::fmt::Write as _;

use rayon::prelude::*;
use serde::Serialize;
use vap_core::{Basis, DmpParams, Real};

use crate::cli::{ManipulabilityArgs, ManipulabilityBasis};
use crate::error::{CliError, Result};
use crate::output::{fmt_mu, fmt_num, mu_note, to_json};
use crate::progress::Progress;

/// `{"mu"}` (docs/method.md §13); an unbounded μ is `null` with `mu_note` saying why.
#[derive(Debug, Clone, Copy, Serialize)]
struct MuJson {
    mu: Real,
    #[serde(skip_serializing_if = "Option::is_none")]
    mu_note: Option<&'static str>,
}

/// One row of a table of orders.
#[derive(Debug, Clone, Copy, Serialize)]
struct OrderMuJson {
    order: usize,
    mu: Real,
    #[serde(skip_serializing_if = "Option::is_none")]
    mu_note: Option<&'static str>,
}

/// μ of one basis; errors are about the arguments, so they are named after the option.
fn mu(
    basis: ManipulabilityBasis,
    order: usize,
    delta: Option<Real>,
    samples: usize,
) -> Result<Real> {
    let what = || format!("--order {order}");
    let Some(basis) = basis.vap() else {
        // The DMP forcing basis: `order` is the number of weights K.
        crate::args::check_dmp_size(samples, order).map_err(|e| CliError::other(what(), e))?;
        return vap_core::manipulability::dmp_manipulability(&DmpParams::new(order), samples)
            .map_err(|e| CliError::core(what(), e));
    };
    crate::args::check_basis_size(samples, order).map_err(|e| CliError::other(what(), e))?;
    let basis = Basis::new(basis.kind(delta.unwrap_or(0.0)), order)
        .map_err(|e| CliError::core(what(), e))?;
    vap_core::manipulability::manipulability(&basis, samples).map_err(|e| CliError::core(what(), e))
}

/// The text (JSON or a table) to print.
pub fn run(args: &ManipulabilityArgs) -> Result<String> {
    let orders = &args.order.orders;
    // Every order must fit the samples before any μ is computed; the message names the largest.
    let max = orders.iter().max().copied().unwrap_or(0);
    match args.basis {
        ManipulabilityBasis::Dmp => crate::args::check_weights_fit(args.samples, orders),
        _ => crate::args::check_orders_fit(args.samples, orders),
    }
    .map_err(|e| CliError::other(format!("--order {max}"), e))?;
    let progress = Progress::new("manipulability", orders.len(), args.progress);
    let mus: Vec<Result<Real>> = orders
        .par_iter()
        .map(|&n| {
            let mu = mu(args.basis, n, args.delta, args.samples);
            progress.step();
            mu
        })
        .collect();
    progress.finish();
    let mus = mus.into_iter().collect::<Result<Vec<_>>>()?;
    if args.json {
        return match (args.order.single, mus.as_slice()) {
            (true, [mu]) => to_json(&MuJson {
                mu: *mu,
                mu_note: mu_note(*mu),
            }),
            _ => to_json(
                &orders
                    .iter()
                    .zip(&mus)
                    .map(|(&order, &mu)| OrderMuJson {
                        order,
                        mu,
                        mu_note: mu_note(mu),
                    })
                    .collect::<Vec<_>>(),
            ),
        };
    }
    let delta = args
        .delta
        .map_or_else(String::new, |d| format!(", δ = {}", fmt_num(d)));
    let mut out = String::new();
    let _ = writeln!(
        out,
        "basis {}{delta}, m = {} uniform samples",
        args.basis.name(),
        args.samples
    );
    let label = if args.basis == ManipulabilityBasis::Dmp {
        "K"
    } else {
        "order"
    };
    let _ = writeln!(out, "{label:>5} {:>14}", "μ");
    for (n, mu) in orders.iter().zip(&mus) {
        let _ = writeln!(out, "{n:>5} {:>14}", fmt_mu(*mu));
    }
    Ok(out)
}
