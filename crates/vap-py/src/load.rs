//! `vap.load`: every demonstration in a file, read as `vap encode` reads its inputs (the same
//! size limit, the same formats, the same messages).

use std::io::Read;
use std::path::Path;

use vap_core::Demonstration;
use vap_io::{Arm, Group, JigsawsSelection, LoadHints, TableOptions};

use crate::error::{ApiError, Result};

/// Largest input file read (the limit vap-io applies to the bytes it is given).
pub const MAX_INPUT_BYTES: u64 = vap_io::limits::MAX_INPUT_BYTES as u64;

/// `arm=` of a JIGSAWS file: `master_left`, `master_right`, `slave_left`, `slave_right` (`-`
/// for `_` too, as on the command line).
pub fn parse_arm(s: &str) -> Result<Arm> {
    match s.trim().to_ascii_lowercase().replace('-', "_").as_str() {
        "master_left" => Ok(Arm::MasterLeft),
        "master_right" => Ok(Arm::MasterRight),
        "slave_left" => Ok(Arm::SlaveLeft),
        "slave_right" => Ok(Arm::SlaveRight),
        _ => Err(ApiError::other(
            "arm",
            format!(
                "must be \"master_left\", \"master_right\", \"slave_left\" or \"slave_right\", \
                 got {s:?}"
            ),
        )),
    }
}

/// `group=` of a JIGSAWS arm: `position`, `rotation`, `linear_velocity`, `angular_velocity`,
/// `gripper`, `all` or `pose`.
pub fn parse_group(s: &str) -> Result<Group> {
    match s.trim().to_ascii_lowercase().replace('-', "_").as_str() {
        "position" => Ok(Group::Position),
        "rotation" => Ok(Group::Rotation),
        "linear_velocity" => Ok(Group::LinearVelocity),
        "angular_velocity" => Ok(Group::AngularVelocity),
        "gripper" => Ok(Group::Gripper),
        "all" => Ok(Group::All),
        "pose" => Ok(Group::Pose),
        _ => Err(ApiError::other(
            "group",
            format!(
                "must be \"position\", \"rotation\", \"linear_velocity\", \"angular_velocity\", \
                 \"gripper\", \"all\" or \"pose\", got {s:?}"
            ),
        )),
    }
}

/// What vap-io needs to know: a table's sample rate (when it has no time column), a JIGSAWS
/// file's arm and group.
pub fn hints(rate_hz: Option<f64>, arm: Arm, group: Group) -> Result<LoadHints> {
    if let Some(r) = rate_hz
        && !(r.is_finite() && r > 0.0)
    {
        return Err(ApiError::Argument(format!(
            "sample rate must be a positive number of Hz: {}",
            crate::error::num(r)
        )));
    }
    Ok(LoadHints {
        table: TableOptions {
            sample_rate_hz: rate_hz,
        },
        jigsaws: JigsawsSelection::new(arm, group),
    })
}

/// Every demonstration in the file at `path` (`file` names it in messages, as the caller
/// wrote it): a table or a JIGSAWS file gives one, a LASA `.mat` seven, a VAP document the
/// samples it was made from (else its decoded trajectory).
pub fn read_demos(path: &Path, file: &str, hints: &LoadHints) -> Result<Vec<Demonstration>> {
    let bytes = read_bytes(path, file)?;
    let demos = match vap_io::load_any(file, &bytes, hints)? {
        vap_io::Loaded::Demos(demos) => demos,
        vap_io::Loaded::Document(doc) => {
            let demo = doc.samples().map_err(|e| ApiError::core(file, e))?;
            vec![demo]
        }
    };
    if demos.is_empty() {
        return Err(ApiError::other(file, "holds no demonstrations"));
    }
    Ok(demos)
}

/// The bytes of a file, refusing one over [`MAX_INPUT_BYTES`] before reading it all.
fn read_bytes(path: &Path, file: &str) -> Result<Vec<u8>> {
    let open_err = |source| ApiError::File {
        file: file.to_string(),
        action: "read",
        source,
    };
    let f = std::fs::File::open(path).map_err(open_err)?;
    let meta = f.metadata().map_err(open_err)?;
    if meta.is_dir() {
        return Err(ApiError::other(file, "is a directory, not a file"));
    }
    let too_large = |bytes| ApiError::TooLarge {
        file: file.to_string(),
        bytes,
        limit: MAX_INPUT_BYTES,
    };
    if meta.len() > MAX_INPUT_BYTES {
        return Err(too_large(meta.len()));
    }
    let mut bytes = Vec::new();
    // `take` bounds what is read even if the file grows while it is read (or is a pipe).
    f.take(MAX_INPUT_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(open_err)?;
    if bytes.len() as u64 > MAX_INPUT_BYTES {
        return Err(too_large(bytes.len() as u64));
    }
    Ok(bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_a_bundled_example_and_names_missing_files() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/examples");
        let path = root.join("passage.csv");
        let hints = hints(None, Arm::SlaveRight, Group::Position).unwrap();
        let demos = read_demos(&path, "passage.csv", &hints).unwrap();
        assert_eq!(demos.len(), 1);
        assert!(demos[0].sample_count() > 10);
        let e = read_demos(&root.join("missing.csv"), "missing.csv", &hints)
            .unwrap_err()
            .one_line();
        assert!(e.starts_with("missing.csv: cannot read: "), "{e}");
        let e = read_demos(&root, "examples", &hints)
            .unwrap_err()
            .one_line();
        assert_eq!(e, "examples: is a directory, not a file");
        assert!(parse_arm("slave-left").is_ok() && parse_arm("left").is_err());
        assert!(parse_group("Linear_Velocity").is_ok() && parse_group("speed").is_err());
        assert!(super::hints(Some(0.0), Arm::SlaveRight, Group::Position).is_err());
    }
}
