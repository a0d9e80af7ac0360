//! `vap manipulability`: μ_A = s_max/s_min of a basis matrix on uniform samples (SPEC §5).

use std::fmt::Write as _;

use rayon::prelude::*;
use serde::Serialize;
use vap_core::{Basis, Real};

use crate::cli::{BasisName, ManipulabilityArgs};
use crate::error::{CliError, Result};
use crate::output::{fmt_num, to_json};

/// `{"mu"}` (SPEC §13).
#[derive(Debug, Clone, Copy, Serialize)]
struct MuJson {
    mu: Real,
}

/// One row of a table of orders.
#[derive(Debug, Clone, Copy, Serialize)]
struct OrderMuJson {
    order: usize,
    mu: Real,
}

/// μ of one basis; errors are about the arguments, so they are named after the option.
fn mu(basis: BasisName, order: usize, delta: Option<Real>, samples: usize) -> Result<Real> {
    let what = || format!("--order {order}");
    crate::args::check_basis_size(samples, order).map_err(|e| CliError::other(what(), e))?;
    let basis = Basis::new(basis.kind(delta.unwrap_or(0.0)), order)
        .map_err(|e| CliError::core(what(), e))?;
    vap_core::manipulability::manipulability(&basis, samples).map_err(|e| CliError::core(what(), e))
}

/// The text (JSON or a table) to print.
pub fn run(args: &ManipulabilityArgs) -> Result<String> {
    let orders = &args.order.orders;
    let mus: Vec<Result<Real>> = orders
        .par_iter()
        .map(|&n| mu(args.basis, n, args.delta, args.samples))
        .collect();
    let mus = mus.into_iter().collect::<Result<Vec<_>>>()?;
    if args.json {
        return match (args.order.single, mus.as_slice()) {
            (true, [mu]) => to_json(&MuJson { mu: *mu }),
            _ => to_json(
                &orders
                    .iter()
                    .zip(&mus)
                    .map(|(&order, &mu)| OrderMuJson { order, mu })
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
        args.basis.kind(0.0).name(),
        args.samples
    );
    let _ = writeln!(out, "{:>5} {:>14}", "order", "μ");
    for (n, mu) in orders.iter().zip(&mus) {
        let _ = writeln!(out, "{n:>5} {:>14}", fmt_num(*mu));
    }
    Ok(out)
}
