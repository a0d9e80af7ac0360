//! `vap example`: the bundled synthetic demonstrations of [`vap_core::synth`] as CSV.
//!
//! The files in `assets/examples/` are written by this command (see `assets/README.md`).

use std::fmt::Write as _;

use vap_core::Demonstration;
use vap_core::loops;
use vap_core::synth::{EXAMPLES, example, synthesize};

use crate::cli::ExampleArgs;
use crate::error::{CliError, Result};

/// What `vap example` does: `Ok(Some(text))` is printed, `Ok(None)` means a file was written.
pub fn run(args: &ExampleArgs) -> Result<Option<String>> {
    if args.list {
        return Ok(Some(
            EXAMPLES
                .iter()
                .map(|n| format!("{n}\n"))
                .chain(LOOPS.iter().map(|(n, _)| format!("{n}\n")))
                .collect(),
        ));
    }
    let name = args.name.as_deref().unwrap_or_default();
    let demo = match LOOPS.iter().find(|(n, _)| *n == name) {
        Some((_, make)) => make().map_err(|e| CliError::core(name, e))?,
        None => {
            let spec = example(name).ok_or_else(|| {
                let all: Vec<&str> = EXAMPLES
                    .iter()
                    .copied()
                    .chain(LOOPS.iter().map(|(n, _)| *n))
                    .collect();
                CliError::other(
                    name,
                    format!("no such example; the examples are {}", all.join(", ")),
                )
            })?;
            synthesize(&spec).map_err(|e| CliError::core(name, e))?
        }
    };
    let csv = to_csv(&demo);
    match &args.out {
        None => Ok(Some(csv)),
        Some(path) => {
            std::fs::write(path, csv).map_err(|source| CliError::File {
                file: path.display().to_string(),
                action: "write",
                source,
            })?;
            Ok(None)
        }
    }
}

/// The repeated movements of [`vap_core::loops`] (docs/method.md §17), by name: one cycle each
/// (its closing sample included), except `suture-loops`, three cycles whose period
/// `--period auto` estimates.
type MakeLoop = fn() -> vap_core::Result<Demonstration>;
const LOOPS: [(&str, MakeLoop); 4] = [
    ("circle-loop", loops::circle),
    ("figure-eight", loops::figure_eight),
    ("rounded-square", loops::rounded_square),
    ("suture-loops", loops::multi_cycle),
];

/// CSV with the header `t,<dims…>` and one row per sample. Numbers use Rust's `{}` for f64: the
/// shortest decimal that reads back to the same bits, never in exponent notation.
pub fn to_csv(demo: &Demonstration) -> String {
    let mut out = String::from("t");
    for dim in demo.dims() {
        out.push(',');
        if dim.contains([',', '"', '\n', '\r']) {
            let _ = write!(out, "\"{}\"", dim.replace('"', "\"\""));
        } else {
            out.push_str(dim);
        }
    }
    out.push('\n');
    for (t, col) in demo.times_secs().iter().zip(demo.positions().column_iter()) {
        // Writing to a String cannot fail.
        let _ = write!(out, "{t}");
        for v in col.iter() {
            let _ = write!(out, ",{v}");
        }
        out.push('\n');
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_example_round_trips_bit_exact() {
        for name in EXAMPLES {
            let demo = synthesize(&example(name).unwrap()).unwrap();
            let csv = to_csv(&demo);
            let back = vap_io::table::read_table(
                &format!("{name}.csv"),
                csv.as_bytes(),
                &vap_io::table::TableOptions::default(),
            )
            .unwrap();
            assert_eq!(back.dims(), demo.dims(), "{name}");
            let same = |a: &[f64], b: &[f64]| {
                a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
            };
            assert!(same(back.times_secs(), demo.times_secs()), "{name}: times");
            assert!(
                same(back.positions().as_slice(), demo.positions().as_slice()),
                "{name}: positions"
            );
        }
    }
}
