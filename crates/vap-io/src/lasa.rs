//! The LASA handwriting data set (`.mat`, docs/method.md §11).
//!
//! Each of its 30 files (one per shape: `Angle.mat`, `Sharpc.mat`, …) holds a variable `demos`,
//! a 1 × 7 cell of structs with fields `pos` (2 × 1000 double, mm), `t` (1 × 1000 double,
//! seconds), and also `vel`, `acc` and `dt`, which this reader ignores. Every demonstration ends
//! at the origin, the attractor of the data set.
//!
//! **Time.** In the published files `t` starts at 0 and is uniformly spaced by the file's `dt`,
//! strictly increasing. The reader does not rely on that: a demo whose `t` does not strictly
//! increase is refused with [`IoError::LasaDemoCore`] naming the demo and the sample.

use nalgebra::DMatrix;
use vap_core::Demonstration;

use crate::error::{IoError, Result, display_name};
use crate::limits::Limits;
use crate::mat::{MatValue, read_mat_within};

#[cfg(feature = "lasa-download")]
pub mod cache;

/// Reads the demonstrations of a LASA `.mat` file, named `"<stem> demo <k>"` (k from 1) with
/// dims `"x"` and `"y"`.
pub fn read_lasa(source_name: &str, bytes: &[u8]) -> Result<Vec<Demonstration>> {
    read_lasa_within(source_name, bytes, &Limits::DEFAULT)
}

/// [`read_lasa`] within `limits` (see [`crate::mat::read_mat_within`]).
pub fn read_lasa_within(
    source_name: &str,
    bytes: &[u8],
    limits: &Limits,
) -> Result<Vec<Demonstration>> {
    let variables = read_mat_within(source_name, bytes, limits)?;
    let name = || display_name(source_name);
    let Some((_, demos)) = variables.iter().find(|(n, _)| n == "demos") else {
        return Err(IoError::MissingVariable {
            source_name: name(),
            wanted: "demos",
            found: found_names(&variables),
        });
    };
    let MatValue::Cell { items, .. } = demos else {
        return Err(IoError::NotLasa {
            source_name: name(),
            problem: format!("\"demos\" is a {}, expected a cell array", demos.describe()),
        });
    };
    if items.is_empty() {
        return Err(IoError::NotLasa {
            source_name: name(),
            problem: "\"demos\" is an empty cell array".to_owned(),
        });
    }
    let stem = crate::file_stem(source_name);
    items
        .iter()
        .enumerate()
        .map(|(index, item)| demo(source_name, stem, index + 1, item))
        .collect()
}

/// One cell of `demos`: a struct with `pos` (2 × m) and `t` (m values).
fn demo(source_name: &str, stem: &str, number: usize, item: &MatValue) -> Result<Demonstration> {
    let problem = |problem: String| IoError::LasaDemo {
        source_name: display_name(source_name),
        demo: number,
        problem,
    };
    if !matches!(item, MatValue::Struct { .. }) {
        return Err(problem(format!(
            "is a {}, expected a struct with fields pos and t",
            item.describe()
        )));
    }
    let numeric = |field: &'static str| match item.field(0, field) {
        Some(MatValue::Numeric { dims, data }) => Ok((dims.as_slice(), data.as_slice())),
        Some(other) => Err(problem(format!(
            "field {field} is a {}, expected a numeric array",
            other.describe()
        ))),
        None => Err(problem(format!("has no field {field}"))),
    };
    let (pos_dims, pos) = numeric("pos")?;
    let (t_dims, t) = numeric("t")?;
    let m = match pos_dims {
        [2, m] => *m,
        _ => {
            return Err(problem(format!(
                "field pos is {}, expected 2 × m",
                dims_text(pos_dims)
            )));
        }
    };
    if t.len() != m {
        return Err(problem(format!(
            "field t is {}, expected {m} values (one per column of pos)",
            dims_text(t_dims)
        )));
    }
    // pos is 2 × m column-major: exactly the layout of the positions matrix.
    let positions = DMatrix::from_column_slice(2, m, pos);
    Demonstration::new(
        format!("{stem} demo {number}"),
        vec!["x".to_owned(), "y".to_owned()],
        t.to_vec(),
        positions,
    )
    .map_err(|source| IoError::LasaDemoCore {
        source_name: display_name(source_name),
        demo: number,
        source,
    })
}

/// `"2×1000"`.
fn dims_text(dims: &[usize]) -> String {
    dims.iter()
        .map(usize::to_string)
        .collect::<Vec<_>>()
        .join("×")
}

/// The variables' names for a message: `"a", "b"` or `none`.
fn found_names(variables: &[(String, MatValue)]) -> String {
    if variables.is_empty() {
        return "none".to_owned();
    }
    variables
        .iter()
        .map(|(n, _)| format!("{n:?}"))
        .collect::<Vec<_>>()
        .join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mat::testing::{MatWriter, cell, double, empty_struct_row, structure};

    fn lasa_like(demos: usize, m: usize, duplicate_time: bool) -> Vec<u8> {
        let items: Vec<_> = (0..demos)
            .map(|k| {
                let pos: Vec<f64> = (0..2 * m).map(|i| (i + k) as f64).collect();
                let mut t: Vec<f64> = (0..m).map(|j| j as f64 * 0.01).collect();
                if duplicate_time && k == 1 {
                    t[3] = t[2];
                }
                structure(
                    &[1, 1],
                    &["pos", "t", "dt"],
                    &[vec![
                        double(&[2, m], &pos),
                        double(&[1, m], &t),
                        double(&[1, 1], &[0.01]),
                    ]],
                )
            })
            .collect();
        let mut w = MatWriter::little();
        w.variable("dt", &double(&[1, 1], &[0.01]), true);
        w.variable("demos", &cell(&[1, demos], &items), true);
        w.finish()
    }

    #[test]
    fn reads_demos() {
        let demos = read_lasa("shapes/Sharpc.mat", &lasa_like(3, 5, false)).unwrap();
        assert_eq!(demos.len(), 3);
        assert_eq!(demos[0].name(), "Sharpc demo 1");
        assert_eq!(demos[2].name(), "Sharpc demo 3");
        assert_eq!(demos[0].dims(), ["x", "y"]);
        assert_eq!(demos[1].sample_count(), 5);
        assert_eq!(demos[1].positions().column(0).as_slice(), [1.0, 2.0]);
        assert_eq!(demos[1].times_secs()[4], 0.04);
    }

    #[test]
    fn repeated_time_names_demo_and_sample() {
        let err = read_lasa("S.mat", &lasa_like(3, 5, true)).unwrap_err();
        assert!(
            matches!(
                &err,
                IoError::LasaDemoCore {
                    demo: 2,
                    source: vap_core::CoreError::TimeNotIncreasing { index: 3, .. },
                    ..
                }
            ),
            "{err:?}"
        );
        assert_eq!(
            err.to_string(),
            "S.mat: demo 2: time must strictly increase: sample 3 has t = 0.02 after 0.02"
        );
    }

    #[test]
    fn missing_variable_and_wrong_layout() {
        let mut w = MatWriter::little();
        w.variable("x", &double(&[1, 1], &[1.0]), false);
        let err = read_lasa("a.mat", &w.finish()).unwrap_err();
        assert_eq!(
            err,
            IoError::MissingVariable {
                source_name: "a.mat".to_owned(),
                wanted: "demos",
                found: "\"x\"".to_owned()
            }
        );

        let mut w = MatWriter::little();
        w.variable("demos", &double(&[1, 2], &[1.0, 2.0]), false);
        let err = read_lasa("a.mat", &w.finish()).unwrap_err();
        assert_eq!(
            err.to_string(),
            "a.mat: not a LASA file: \"demos\" is a 1×2 numeric array, expected a cell array"
        );

        let mut w = MatWriter::little();
        let no_pos = empty_struct_row(&["t"], &[double(&[1, 2], &[0.0, 1.0])]);
        w.variable("demos", &cell(&[1, 1], &[no_pos]), false);
        let err = read_lasa("a.mat", &w.finish()).unwrap_err();
        assert_eq!(
            err,
            IoError::LasaDemo {
                source_name: "a.mat".to_owned(),
                demo: 1,
                problem: "has no field pos".to_owned()
            }
        );

        let mut w = MatWriter::little();
        let bad = empty_struct_row(
            &["pos", "t"],
            &[double(&[3, 1], &[0.0, 1.0, 2.0]), double(&[1, 1], &[0.0])],
        );
        w.variable("demos", &cell(&[1, 1], &[bad]), false);
        let err = read_lasa("a.mat", &w.finish()).unwrap_err();
        assert_eq!(
            err.to_string(),
            "a.mat: demo 1: field pos is 3×1, expected 2 × m"
        );
    }
}
