//! `vap.optimize`: one encoding for a set of demonstrations (min L_Recons + α·max κ +
//! β·L_Energy over the common points), as `vap optimize` runs it.

use std::ops::ControlFlow;

use vap_core::clone::CloneMethod;
use vap_core::optimize::{OptimizeOptions, Optimized, SetBasis, SetProblem};
use vap_core::{CoreError, Demonstration, Real};

use crate::error::{ApiError, Result};
use crate::options::{BasisName, DeltaChoice, check_basis_size, check_order};

/// The most L-BFGS iterations, as on the command line.
pub const MAX_ITERATIONS: usize = 1_000_000;

/// The set's settings, checked with the command line's messages.
#[derive(Debug, Clone, PartialEq)]
pub struct SetSettings {
    pub options: OptimizeOptions,
}

impl SetSettings {
    /// `basis` "nbernstein" or "bernstein", `method` "shape", "cosine" or "ramp" (the set's clone
    /// methods; "shape", the shape-keeping clone, is `vap optimize`'s default).
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        order: i64,
        basis: &str,
        delta: DeltaChoice,
        alpha: Real,
        beta: Real,
        method: &str,
        samples: Option<usize>,
        min_speed: Real,
        max_iterations: usize,
    ) -> Result<Self> {
        let order = check_order(order)?;
        let basis = match (BasisName::parse(basis)?, delta) {
            (BasisName::NBernstein, DeltaChoice::Auto) => SetBasis::NBernstein { delta: None },
            (BasisName::NBernstein, DeltaChoice::Fixed(d)) => {
                SetBasis::NBernstein { delta: Some(d) }
            }
            (BasisName::Bernstein, DeltaChoice::Auto) => SetBasis::Bernstein,
            (BasisName::Bernstein, DeltaChoice::Fixed(_)) => {
                return Err(ApiError::Argument(
                    "delta applies only to basis=\"nbernstein\"".to_owned(),
                ));
            }
            (BasisName::Power, _) => {
                return Err(ApiError::other(
                    "basis",
                    "must be \"nbernstein\" or \"bernstein\" for a set (the power basis has no \
                     endpoints to clone), got \"power\"",
                ));
            }
        };
        for (what, w) in [("alpha", alpha), ("beta", beta)] {
            if !(w.is_finite() && w >= 0.0) {
                return Err(ApiError::Argument(format!(
                    "{what}: weight must be a finite number, 0 or more: {w}"
                )));
            }
        }
        if !(0.0..=1.0).contains(&min_speed) {
            return Err(ApiError::Argument(format!(
                "min_speed must be a number from 0 to 1: {min_speed}"
            )));
        }
        if max_iterations > MAX_ITERATIONS {
            return Err(ApiError::Argument(format!(
                "iterations must be a whole number from 0 to {MAX_ITERATIONS}: {max_iterations}"
            )));
        }
        if let Some(m) = samples
            && !(2..=1_000_000).contains(&m)
        {
            return Err(ApiError::Argument(format!(
                "samples must be a whole number from 2 to 1000000: {m}"
            )));
        }
        let clone_method = match method.trim().to_ascii_lowercase().as_str() {
            "shape" => CloneMethod::Shape,
            "cosine" => CloneMethod::Cosine,
            "ramp" => CloneMethod::Ramp,
            _ => {
                return Err(ApiError::other(
                    "method",
                    format!("must be \"shape\", \"cosine\" or \"ramp\", got {method:?}"),
                ));
            }
        };
        Ok(Self {
            options: OptimizeOptions {
                order,
                basis,
                alpha,
                beta,
                clone_method,
                samples,
                max_iterations,
                min_speed,
                ..OptimizeOptions::default()
            },
        })
    }
}

/// The optimum of a set and what it was run on.
#[derive(Debug, Clone)]
pub struct SetOutcome {
    pub problem: SetProblem,
    pub out: Optimized,
}

/// Optimises the set (each demonstration named by its `what`; `label` names the whole set in
/// messages). Every demonstration needs the first one's dim count and order + 1 samples.
pub fn optimize(
    demos: &[(String, Demonstration)],
    label: &str,
    s: &SetSettings,
) -> Result<SetOutcome> {
    let Some((first_what, first)) = demos.first() else {
        return Err(ApiError::other("demos", "holds no demonstrations"));
    };
    let order = s.options.order;
    let needed = order + 1;
    for (k, (what, d)) in demos.iter().enumerate() {
        if d.dim_count() != first.dim_count() {
            return Err(ApiError::other(
                what,
                format!(
                    "demos[{k}] has {} dims ({}), but demos[0] ({first_what}) has {} ({}): a set \
                     needs the same dims throughout",
                    d.dim_count(),
                    d.dims().join(", "),
                    first.dim_count(),
                    first.dims().join(", ")
                ),
            ));
        }
        if d.sample_count() < needed {
            return Err(ApiError::core(
                what,
                CoreError::TooFewSamples {
                    order,
                    needed,
                    samples: d.sample_count(),
                },
            ));
        }
    }
    let samples = s.options.samples.unwrap_or_else(|| {
        demos
            .iter()
            .map(|(_, d)| d.sample_count())
            .max()
            .unwrap_or(0)
    });
    check_basis_size(samples, order).map_err(|e| ApiError::other(label, e))?;
    if samples < needed {
        return Err(ApiError::core(
            format!("samples {samples}"),
            CoreError::TooFewSamples {
                order,
                needed,
                samples,
            },
        ));
    }
    let set: Vec<Demonstration> = demos.iter().map(|(_, d)| d.clone()).collect();
    let core = |e| ApiError::core(label, e);
    let problem = SetProblem::new(&set, &s.options).map_err(core)?;
    let out = problem
        .optimize(|_| ControlFlow::Continue(()))
        .map_err(core)?;
    Ok(SetOutcome { problem, out })
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::DMatrix;

    #[test]
    fn a_set_is_optimised_and_bad_settings_are_refused() {
        let demos: Vec<(String, Demonstration)> = (0..3)
            .map(|k| {
                let f = DMatrix::from_fn(2, 120, |c, j| {
                    let t = j as Real / 119.0;
                    if c == 0 {
                        t
                    } else {
                        (3.0 * t).sin() * (1.0 + 0.1 * k as Real)
                    }
                });
                let names = vec!["x".to_owned(), "y".to_owned()];
                let d = Demonstration::uniform("d", names, 60.0, f).unwrap();
                (format!("demo {k}"), d)
            })
            .collect();
        let s = SetSettings::new(
            8,
            "nbernstein",
            DeltaChoice::Auto,
            5e-4,
            50.0,
            "cosine",
            None,
            0.0,
            200,
        )
        .unwrap();
        let got = optimize(&demos, "set", &s).unwrap();
        assert_eq!(got.out.encoding.points().shape(), (2, 9));
        assert!(got.out.terms.objective <= got.out.start.objective);
        let bad = SetSettings::new(
            8,
            "power",
            DeltaChoice::Auto,
            5e-4,
            50.0,
            "cosine",
            None,
            0.0,
            10,
        );
        assert!(bad.unwrap_err().one_line().contains("power"));
        let bad = SetSettings::new(
            8,
            "bernstein",
            DeltaChoice::Auto,
            -1.0,
            50.0,
            "cosine",
            None,
            0.0,
            10,
        );
        assert!(bad.unwrap_err().one_line().starts_with("alpha: weight"));
        let s = SetSettings::new(
            200,
            "bernstein",
            DeltaChoice::Auto,
            0.0,
            0.0,
            "ramp",
            None,
            0.0,
            10,
        )
        .unwrap();
        let e = optimize(&demos, "set", &s).unwrap_err().one_line();
        assert_eq!(
            e,
            "demo 0: order 200 needs at least 201 samples (order + 1), got 120"
        );
    }
}
