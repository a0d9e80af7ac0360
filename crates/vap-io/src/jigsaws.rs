//! JIGSAWS kinematics `.txt` files (docs/method.md §11).
//!
//! One frame per line, sampled at 30 Hz, no header: 76 whitespace-separated numbers, 19 for each
//! of four arms in the order master-left, master-right, slave-left, slave-right. Per arm:
//!
//! | columns (0-based within the arm) | group                     | dim names (slave-right)        |
//! |----------------------------------|---------------------------|--------------------------------|
//! | 0–2                              | position x, y, z          | `slave_right_x` …              |
//! | 3–11                             | rotation matrix, 9 values | `slave_right_r1` … `_r9`       |
//! | 12–14                            | linear velocity           | `slave_right_vx` …             |
//! | 15–17                            | angular velocity          | `slave_right_wx` …             |
//! | 18                               | gripper angle             | `slave_right_gripper`          |
//! | 0–11 (`Group::Pose`)             | position and orientation  | `slave_right_x` … `_qw` … `_qz` |
//!
//! The pose group reads the rotation matrix as a rotation track (docs/method.md §15): four dims
//! of unit quaternions relative to the first frame (hemisphere-continuous), marked as the
//! demonstration's orientation, so an encoding of them decodes to rotations.
//!
//! Every field of every line must be a finite number, selected or not, so a damaged file is
//! noticed. Blank lines (also trailing ones) are skipped; line ends may be CRLF.

use nalgebra::{DMatrix, Matrix3};
use vap_core::Demonstration;
use vap_core::rotation::{Chart, Orientation, RotationTrack};

use crate::error::{IoError, Result, display_name, too_large};
use crate::limits::Limits;
use crate::text::{decode_lines, number_error, parse_f64};

/// Numbers per line.
pub const COLUMNS: usize = 76;
/// Numbers per arm.
pub const COLUMNS_PER_ARM: usize = 19;
/// Frames per second.
pub const SAMPLE_RATE_HZ: f64 = 30.0;

/// One of the four arms, in file order.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash)]
pub enum Arm {
    /// The surgeon's left master tool manipulator (columns 1–19).
    MasterLeft,
    /// The surgeon's right master tool manipulator (columns 20–38).
    MasterRight,
    /// The left patient-side manipulator (columns 39–57).
    SlaveLeft,
    /// The right patient-side manipulator (columns 58–76).
    #[default]
    SlaveRight,
}

impl Arm {
    /// All four, in file order.
    pub const ALL: [Self; 4] = [
        Self::MasterLeft,
        Self::MasterRight,
        Self::SlaveLeft,
        Self::SlaveRight,
    ];

    /// 0-based index of the arm's first column.
    pub fn first_column(self) -> usize {
        COLUMNS_PER_ARM
            * match self {
                Self::MasterLeft => 0,
                Self::MasterRight => 1,
                Self::SlaveLeft => 2,
                Self::SlaveRight => 3,
            }
    }

    /// Prefix of the arm's dim names, e.g. `"slave_right"`.
    pub fn label(self) -> &'static str {
        match self {
            Self::MasterLeft => "master_left",
            Self::MasterRight => "master_right",
            Self::SlaveLeft => "slave_left",
            Self::SlaveRight => "slave_right",
        }
    }
}

/// A group of an arm's 19 columns.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash)]
pub enum Group {
    /// Tool-tip position x, y, z (3 columns).
    #[default]
    Position,
    /// Rotation matrix (9 columns, in file order).
    Rotation,
    /// Linear velocity (3 columns).
    LinearVelocity,
    /// Angular velocity (3 columns).
    AngularVelocity,
    /// Gripper angle (1 column).
    Gripper,
    /// All 19 columns of the arm.
    All,
    /// Position and orientation: x, y, z and the rotation matrix read as a rotation track
    /// (docs/method.md §15), seven dims `x, y, z, qw, qx, qy, qz` — the unit quaternions of the
    /// orientation relative to the first frame's, marked as the demonstration's orientation.
    Pose,
}

impl Group {
    /// 0-based offset of the group's first column within an arm.
    pub fn offset(self) -> usize {
        match self {
            Self::Position | Self::All | Self::Pose => 0,
            Self::Rotation => 3,
            Self::LinearVelocity => 12,
            Self::AngularVelocity => 15,
            Self::Gripper => 18,
        }
    }

    /// Number of columns in the group.
    pub fn len(self) -> usize {
        match self {
            Self::Position | Self::LinearVelocity | Self::AngularVelocity => 3,
            Self::Rotation => 9,
            Self::Pose => 12,
            Self::Gripper => 1,
            Self::All => COLUMNS_PER_ARM,
        }
    }

    /// Always false: every group has at least one column.
    pub fn is_empty(self) -> bool {
        false
    }
}

/// The dim-name suffixes of an arm's 19 columns.
const ARM_COLUMN_NAMES: [&str; COLUMNS_PER_ARM] = [
    "x", "y", "z", "r1", "r2", "r3", "r4", "r5", "r6", "r7", "r8", "r9", "vx", "vy", "vz", "wx",
    "wy", "wz", "gripper",
];

/// Which columns of a JIGSAWS file become the demonstration's dims.
///
/// The default is the slave-right position (3 dims), as docs/method.md §11 asks.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum JigsawsSelection {
    /// One group of one arm.
    Arm {
        /// The arm.
        arm: Arm,
        /// The group of its columns.
        group: Group,
    },
    /// All 76 columns.
    AllColumns,
}

impl Default for JigsawsSelection {
    fn default() -> Self {
        Self::Arm {
            arm: Arm::SlaveRight,
            group: Group::Position,
        }
    }
}

impl JigsawsSelection {
    /// One group of one arm.
    pub fn new(arm: Arm, group: Group) -> Self {
        Self::Arm { arm, group }
    }

    /// All 76 columns, arms in file order.
    pub fn all_columns() -> Self {
        Self::AllColumns
    }

    /// 0-based column indices of the selected dims, ascending.
    pub fn columns(&self) -> Vec<usize> {
        match *self {
            Self::Arm { arm, group } => {
                let first = arm.first_column() + group.offset();
                (first..first + group.len()).collect()
            }
            Self::AllColumns => (0..COLUMNS).collect(),
        }
    }

    /// Names of the selected dims, e.g. `["slave_right_x", "slave_right_y", "slave_right_z"]`;
    /// a pose's are its position's and `*_qw`, `*_qx`, `*_qy`, `*_qz`.
    pub fn dim_names(&self) -> Vec<String> {
        if let Self::Arm {
            arm,
            group: Group::Pose,
        } = *self
        {
            return ["x", "y", "z"]
                .iter()
                .chain(Chart::default().dim_suffixes())
                .map(|c| format!("{}_{c}", arm.label()))
                .collect();
        }
        self.columns()
            .into_iter()
            .map(|c| {
                let arm = Arm::ALL[c / COLUMNS_PER_ARM];
                format!("{}_{}", arm.label(), ARM_COLUMN_NAMES[c % COLUMNS_PER_ARM])
            })
            .collect()
    }
}

/// Reads a JIGSAWS kinematics file into one demonstration of the selected columns, sampled at
/// 30 Hz from t = 0, named after the file's stem.
///
/// Errors name the line and the column (the 1-based field number, 1–76).
///
/// ```
/// use vap_io::jigsaws::{JigsawsSelection, read_jigsaws};
/// let frame = |k: f64| (0..76).map(|c| (c as f64 + k).to_string()).collect::<Vec<_>>().join("  ");
/// let text = format!("{}\n{}\n", frame(0.0), frame(0.5));
/// let demo = read_jigsaws("Suturing_B001.txt", text.as_bytes(), &JigsawsSelection::default())?;
/// assert_eq!(demo.dims(), ["slave_right_x", "slave_right_y", "slave_right_z"]);
/// assert_eq!(demo.positions().column(1).as_slice(), [57.5, 58.5, 59.5]);
/// assert!((demo.times_secs()[1] - 1.0 / 30.0).abs() < 1e-15);
/// # Ok::<(), vap_io::IoError>(())
/// ```
pub fn read_jigsaws(
    source_name: &str,
    bytes: &[u8],
    sel: &JigsawsSelection,
) -> Result<Demonstration> {
    read_jigsaws_within(source_name, bytes, sel, &Limits::DEFAULT)
}

/// [`read_jigsaws`] within `limits` (each capped at its default). The rows (non-blank lines)
/// and the numbers they give are counted before any line is parsed.
pub fn read_jigsaws_within(
    source_name: &str,
    bytes: &[u8],
    sel: &JigsawsSelection,
    limits: &Limits,
) -> Result<Demonstration> {
    let limits = limits.capped();
    let text = decode_lines(source_name, bytes, limits.input_bytes)?;
    let columns = sel.columns();
    let d = columns.len();
    let lines = text
        .split('\n')
        .filter(|l| l.bytes().any(|b| !b.is_ascii_whitespace()))
        .count();
    if lines > limits.rows {
        return Err(too_large(
            source_name,
            "data rows",
            limits.rows,
            Some(lines),
        ));
    }
    if lines.saturating_mul(d) > limits.values {
        return Err(too_large(
            source_name,
            "numbers (rows × dims)",
            limits.values,
            Some(lines.saturating_mul(d)),
        ));
    }
    let mut selected = [false; COLUMNS];
    for &c in &columns {
        if let Some(s) = selected.get_mut(c) {
            *s = true;
        }
    }
    let mut data = Vec::with_capacity(lines.saturating_mul(d));
    let mut rows = 0usize;
    for (index, raw) in text.split('\n').enumerate() {
        let line = index + 1;
        let mut fields = raw.split_ascii_whitespace().peekable();
        if fields.peek().is_none() {
            continue;
        }
        if rows >= limits.rows {
            return Err(too_large(source_name, "data rows", limits.rows, None));
        }
        if data.len() + d > limits.values {
            return Err(too_large(
                source_name,
                "numbers (rows × dims)",
                limits.values,
                None,
            ));
        }
        let mut got = 0usize;
        for (c, field) in fields.enumerate() {
            got = c + 1;
            if c >= COLUMNS {
                continue; // counted, refused below
            }
            let value = parse_f64(field)
                .map_err(|problem| number_error(source_name, line, c + 1, field, problem))?;
            if selected.get(c).copied().unwrap_or(false) {
                data.push(value);
            }
        }
        if got != COLUMNS {
            return Err(IoError::WrongFieldCount {
                source_name: display_name(source_name),
                line,
                expected: COLUMNS,
                got,
            });
        }
        rows += 1;
    }
    if rows < 2 {
        return Err(IoError::TooFewRows {
            source_name: display_name(source_name),
            got: rows,
        });
    }
    let mut positions = DMatrix::from_vec(d, rows, data);
    let core = |source| IoError::Core {
        source_name: display_name(source_name),
        source,
    };
    let mut orientation = None;
    if let JigsawsSelection::Arm {
        arm,
        group: Group::Pose,
    } = *sel
    {
        let matrices = positions.rows(3, 9).into_owned();
        let track = rotation_track(source_name, text, arm, &matrices)?;
        let count = track.chart.dim_count();
        positions = positions.remove_rows(3, 9).insert_rows(3, count, 0.0);
        positions.rows_mut(3, count).copy_from(&track.coordinates);
        orientation = Some(Orientation::of_track(&track, 3));
    }
    let demo = Demonstration::uniform(
        crate::file_stem(source_name),
        sel.dim_names(),
        SAMPLE_RATE_HZ,
        positions,
    )
    .map_err(core)?;
    match orientation {
        Some(o) => demo.with_orientation(o).map_err(core),
        None => Ok(demo),
    }
}

/// The rotation track of an arm's rotation columns (9 × m, each column a row-major matrix),
/// a frame far from a rotation refused with its line and columns.
fn rotation_track(
    source_name: &str,
    text: &str,
    arm: Arm,
    matrices: &DMatrix<f64>,
) -> Result<RotationTrack> {
    let rotations: Vec<Matrix3<f64>> = matrices
        .column_iter()
        .map(|col| Matrix3::from_row_slice(col.as_slice()))
        .collect();
    RotationTrack::new(&rotations).map_err(|e| match e {
        vap_core::CoreError::NotARotation {
            index,
            distance,
            tolerance,
            reflection,
        } => {
            let first_column = arm.first_column() + Group::Rotation.offset() + 1;
            IoError::NotARotation {
                source_name: display_name(source_name),
                line: data_line(text.as_bytes(), index),
                first_column,
                last_column: first_column + Group::Rotation.len() - 1,
                distance,
                tolerance,
                reflection,
            }
        }
        source => IoError::Core {
            source_name: display_name(source_name),
            source,
        },
    })
}

/// An arm's orientation track: each frame's nine rotation values (columns 4–12 of the arm,
/// read row by row: r1 r2 r3 is the matrix's first row) as a rotation matrix, checked to be
/// one (`vap_core::rotation::ROTATION_TOLERANCE`) and replaced by the nearest rotation; with
/// the frames' times. A frame whose values are far from a rotation, or a reflection, is refused
/// with its line and columns (docs/method.md §15).
///
/// ```
/// use vap_io::jigsaws::{Arm, read_jigsaws_rotations};
/// let frame = |a: f64| {
///     let (c, s) = (a.cos(), a.sin());
///     let mut f = vec![0.0; 76];
///     // Slave-right rotation (columns 61–69): a turn of `a` about z.
///     f[60..69].copy_from_slice(&[c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0]);
///     f.iter().map(|v| format!("{v:.6}")).collect::<Vec<_>>().join(" ")
/// };
/// let text = format!("{}\n{}\n", frame(0.0), frame(0.1));
/// let (t, rotations) = read_jigsaws_rotations("knot.txt", text.as_bytes(), Arm::SlaveRight)?;
/// assert_eq!(t.len(), 2);
/// assert!((rotations[1][(1, 0)] - 0.1f64.sin()).abs() < 1e-6);
/// # Ok::<(), vap_io::IoError>(())
/// ```
pub fn read_jigsaws_rotations(
    source_name: &str,
    bytes: &[u8],
    arm: Arm,
) -> Result<(Vec<f64>, Vec<nalgebra::Matrix3<f64>>)> {
    let sel = JigsawsSelection::new(arm, Group::Rotation);
    let demo = read_jigsaws(source_name, bytes, &sel)?;
    let f = demo.positions();
    let mut rotations = Vec::with_capacity(f.ncols());
    for (j, col) in f.column_iter().enumerate() {
        let m = nalgebra::Matrix3::from_row_slice(col.as_slice());
        match vap_core::rotation::nearest_rotation(&m, j) {
            Ok(r) => rotations.push(r),
            Err(vap_core::CoreError::NotARotation {
                distance,
                tolerance,
                reflection,
                ..
            }) => {
                let first_column = arm.first_column() + Group::Rotation.offset() + 1;
                return Err(IoError::NotARotation {
                    source_name: display_name(source_name),
                    line: data_line(bytes, j),
                    first_column,
                    last_column: first_column + Group::Rotation.len() - 1,
                    distance,
                    tolerance,
                    reflection,
                });
            }
            Err(source) => {
                return Err(IoError::Core {
                    source_name: display_name(source_name),
                    source,
                });
            }
        }
    }
    Ok((demo.times_secs().to_vec(), rotations))
}

/// The 1-based line of the `row`-th (0-based) non-blank line of the text.
fn data_line(bytes: &[u8], row: usize) -> usize {
    String::from_utf8_lossy(bytes)
        .split('\n')
        .enumerate()
        .filter(|(_, l)| l.bytes().any(|b| !b.is_ascii_whitespace()))
        .nth(row)
        .map_or(0, |(index, _)| index + 1)
}

/// Whether the first non-blank line of `text` is 76 numbers: what [`crate::load_any`] takes
/// for JIGSAWS.
///
/// Any number counts (`nan`, `1e999`): such a file is JIGSAWS with a bad value, which the reader
/// then names by line and column.
pub(crate) fn looks_like_jigsaws(text: &str) -> bool {
    text.lines()
        .find(|l| !l.trim().is_empty())
        .is_some_and(|l| {
            let mut n = 0usize;
            l.split_ascii_whitespace().all(|f| {
                n += 1;
                f.parse::<f64>().is_ok()
            }) && n == COLUMNS
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(k: usize) -> String {
        (0..COLUMNS)
            .map(|c| format!("{}", (100 * k + c) as f64 * 0.5))
            .collect::<Vec<_>>()
            .join(" \t ")
    }

    fn file(frames: usize) -> String {
        (0..frames).map(|k| frame(k) + "\r\n").collect()
    }

    #[test]
    fn default_is_slave_right_position() {
        let demo = read_jigsaws(
            "k/Knot_Tying_B001.txt",
            file(3).as_bytes(),
            &JigsawsSelection::default(),
        )
        .unwrap();
        assert_eq!(demo.name(), "Knot_Tying_B001");
        assert_eq!(
            demo.dims(),
            ["slave_right_x", "slave_right_y", "slave_right_z"]
        );
        assert_eq!(demo.sample_count(), 3);
        assert_eq!(demo.positions().column(2).as_slice(), [128.5, 129.0, 129.5]);
        assert_eq!(demo.times_secs()[0], 0.0);
        assert!((demo.duration_secs() - 2.0 / 30.0).abs() < 1e-15);
    }

    #[test]
    fn groups_and_all_columns() {
        let text = file(2) + "\n\n";
        let sel = JigsawsSelection::new(Arm::MasterLeft, Group::Rotation);
        let demo = read_jigsaws("a.txt", text.as_bytes(), &sel).unwrap();
        assert_eq!(demo.dims()[0], "master_left_r1");
        assert_eq!(demo.dims()[8], "master_left_r9");
        assert_eq!(demo.positions()[(0, 0)], 1.5);

        let sel = JigsawsSelection::new(Arm::SlaveLeft, Group::Gripper);
        assert_eq!(sel.columns(), [56]);
        assert_eq!(sel.dim_names(), ["slave_left_gripper"]);
        let sel = JigsawsSelection::new(Arm::MasterRight, Group::AngularVelocity);
        assert_eq!(sel.columns(), [34, 35, 36]);
        assert_eq!(sel.dim_names()[2], "master_right_wz");
        let sel = JigsawsSelection::new(Arm::SlaveRight, Group::LinearVelocity);
        assert_eq!(sel.columns(), [69, 70, 71]);
        assert_eq!(
            JigsawsSelection::new(Arm::SlaveRight, Group::All)
                .columns()
                .len(),
            19
        );

        let all = JigsawsSelection::all_columns();
        let demo = read_jigsaws("a.txt", text.as_bytes(), &all).unwrap();
        assert_eq!(demo.dim_count(), 76);
        assert_eq!(demo.dims()[75], "slave_right_gripper");
        assert_eq!(demo.positions()[(75, 1)], 87.5);
    }

    #[test]
    fn wrong_field_count_names_line() {
        let text = format!("{}\n{} 1\n", frame(0), frame(1));
        let err = read_jigsaws("a.txt", text.as_bytes(), &JigsawsSelection::default()).unwrap_err();
        assert_eq!(
            err,
            IoError::WrongFieldCount {
                source_name: "a.txt".to_owned(),
                line: 2,
                expected: 76,
                got: 77
            }
        );
        let text = format!("{}\n1 2 3\n", frame(0));
        let err = read_jigsaws("a.txt", text.as_bytes(), &JigsawsSelection::default()).unwrap_err();
        assert_eq!(err.to_string(), "a.txt: line 2: expected 76 fields, got 3");
    }

    #[test]
    fn bad_number_names_line_and_column() {
        let mut second: Vec<String> = frame(1).split_whitespace().map(str::to_owned).collect();
        second[4] = "1.2.3".to_owned();
        let text = format!("{}\n{}\n", frame(0), second.join(" "));
        let err = read_jigsaws("a.txt", text.as_bytes(), &JigsawsSelection::default()).unwrap_err();
        assert_eq!(
            err,
            IoError::NotANumber {
                source_name: "a.txt".to_owned(),
                line: 2,
                column: 5,
                value: "1.2.3".to_owned()
            }
        );
        second[4] = "nan".to_owned();
        let text = format!("{}\n{}\n", frame(0), second.join(" "));
        let err = read_jigsaws("a.txt", text.as_bytes(), &JigsawsSelection::default()).unwrap_err();
        assert!(
            matches!(
                err,
                IoError::NonFinite {
                    line: 2,
                    column: 5,
                    ..
                }
            ),
            "{err}"
        );
    }

    #[test]
    fn too_few_rows_and_empty() {
        let err =
            read_jigsaws("a.txt", frame(0).as_bytes(), &JigsawsSelection::default()).unwrap_err();
        assert_eq!(
            err,
            IoError::TooFewRows {
                source_name: "a.txt".to_owned(),
                got: 1
            }
        );
        let err = read_jigsaws("a.txt", b"\n \n", &JigsawsSelection::default()).unwrap_err();
        assert!(matches!(err, IoError::Empty { .. }), "{err}");
    }

    #[test]
    fn sniffing() {
        assert!(looks_like_jigsaws(&file(1)));
        assert!(!looks_like_jigsaws("t,x\n0,1\n"));
        assert!(!looks_like_jigsaws("1 2 3\n"));
    }

    #[test]
    fn an_arm_s_rotations_are_read_as_rotations_and_far_ones_refused_by_line() {
        use nalgebra::{Matrix3, Vector3};
        let rotation = |k: usize| {
            let w = Vector3::new(0.1 * k as f64, 0.3, -0.05 * k as f64);
            vap_core::rotation::exp(&w)
        };
        let line = |r: &Matrix3<f64>| {
            let mut f: Vec<f64> = (0..COLUMNS).map(|c| c as f64).collect();
            let at = Arm::SlaveLeft.first_column() + 3;
            for (i, v) in f[at..at + 9].iter_mut().enumerate() {
                *v = r[(i / 3, i % 3)];
            }
            // Four decimals, as a file prints them.
            f.iter()
                .map(|v| format!("{v:.4}"))
                .collect::<Vec<_>>()
                .join(" ")
        };
        let good: String = (0..5).map(|k| line(&rotation(k)) + "\n").collect();
        let (t, rotations) =
            read_jigsaws_rotations("a.txt", good.as_bytes(), Arm::SlaveLeft).unwrap();
        assert_eq!(t.len(), 5);
        for (k, r) in rotations.iter().enumerate() {
            assert!((r.transpose() * r - Matrix3::identity()).norm() < 1e-14);
            assert!((r.determinant() - 1.0).abs() < 1e-14);
            assert!(vap_core::rotation::angle_between(r, &rotation(k)) < 2e-4);
        }
        // A blank line, then a frame whose second column is scaled: refused at its line, with
        // the arm's rotation columns (slave-left: 42–50).
        let mut bad = rotation(2);
        bad.set_column(1, &(bad.column(1) * 1.5));
        let text = format!(
            "{}\n\n{}\n{}\n",
            line(&rotation(0)),
            line(&rotation(1)),
            line(&bad)
        );
        let err = read_jigsaws_rotations("b.txt", text.as_bytes(), Arm::SlaveLeft).unwrap_err();
        assert_eq!(err.line(), Some(4));
        let message = err.to_string();
        assert!(
            message.starts_with("b.txt: line 4, columns 42–50: not a rotation: its columns are"),
            "{message}"
        );
        // A reflection says so.
        let mirror = rotation(1) * Matrix3::from_diagonal(&Vector3::new(1.0, -1.0, 1.0));
        let text = format!("{}\n{}\n", line(&rotation(0)), line(&mirror));
        let err = read_jigsaws_rotations("c.txt", text.as_bytes(), Arm::SlaveLeft).unwrap_err();
        assert!(
            err.to_string()
                .ends_with("and it is a reflection (determinant −1)"),
            "{err}"
        );
    }
}
