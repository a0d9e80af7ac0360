//! Hard limits on what the readers accept.
//!
//! Every reader checks these before (or while) it allocates, so a hostile or broken file costs at
//! most a bounded amount of memory and time, on native and in the browser alike. A file over a
//! limit is refused with [`IoError::TooLarge`](crate::IoError::TooLarge), which names the limit
//! and, where known, the offending size.
//!
//! The numbers are generous for trajectories (a 10 kHz recording of an hour is 36 million samples
//! of one dimension: beyond them; a 30 Hz JIGSAWS trial of ten minutes is 18 000 rows: far below).

/// Largest input accepted by any reader, in bytes (256 MiB).
pub const MAX_INPUT_BYTES: usize = 256 * 1024 * 1024;

/// Largest VAP document (JSON) accepted, in bytes (64 MiB).
///
/// Lower than [`MAX_INPUT_BYTES`] because parsing JSON costs several times its size in memory.
pub const MAX_DOCUMENT_BYTES: usize = 64 * 1024 * 1024;

/// Most data rows (samples) in a table or JIGSAWS file.
pub const MAX_ROWS: usize = 10_000_000;

/// Most columns in a table (time column included).
pub const MAX_COLUMNS: usize = 10_000;

/// Most numbers read from one table or JIGSAWS file (rows × dims): 32 Mi values, 256 MiB as f64.
pub const MAX_VALUES: usize = 32 * 1024 * 1024;

/// Longest line of a text file, in bytes (1 MiB), line terminator excluded.
pub const MAX_LINE_BYTES: usize = 1024 * 1024;

/// Deepest nesting of JSON arrays and objects in a VAP document.
///
/// A document needs 3 (`trajectory.positions[i][k]`); extra fields may nest deeper.
pub const MAX_JSON_DEPTH: usize = 64;

/// Largest declared size of one `.mat` data element, in bytes (256 MiB).
pub const MAX_MAT_ELEMENT_BYTES: usize = 256 * 1024 * 1024;

/// Most bytes inflated from the compressed elements of one `.mat` file, all together (256 MiB).
///
/// This is what stops a "zip bomb": inflation stops one byte past the limit.
pub const MAX_MAT_DECOMPRESSED_BYTES: usize = 256 * 1024 * 1024;

/// Most numbers and characters decoded from one `.mat` file, all variables together
/// (32 Mi values, 256 MiB as f64).
pub const MAX_MAT_VALUES: usize = 32 * 1024 * 1024;

/// Most arrays (matrices, cells, structs and their elements) in one `.mat` file.
pub const MAX_MAT_ARRAYS: usize = 1_000_000;

/// The most values of one basis matrix, m samples × (n+1) functions (2²⁴, 128 MiB of f64): it
/// bounds the memory of an encoding, a decoding or a μ, whatever the order and the number of
/// samples. The command line and the Python package refuse larger work with
/// [`check_basis_size`].
pub const MAX_BASIS_VALUES: usize = 1 << 24;

/// Refuses an m × (n+1) basis matrix over [`MAX_BASIS_VALUES`], saying what to change.
pub fn check_basis_size(samples: usize, order: usize) -> Result<(), String> {
    let values = samples.saturating_mul(order.saturating_add(1));
    if values > MAX_BASIS_VALUES {
        return Err(format!(
            "order {order} on {samples} samples needs a basis matrix of {values} values, over \
             the limit of {MAX_BASIS_VALUES}: lower the order or resample to fewer samples"
        ));
    }
    Ok(())
}

/// Deepest nesting of cells and structs in a `.mat` file (a top-level variable is depth 0;
/// LASA needs 2: `demos{i}.pos`).
pub const MAX_MAT_DEPTH: usize = 32;

/// Most dimensions of one `.mat` array.
pub const MAX_MAT_DIMS: usize = 32;

/// Most fields of one `.mat` struct.
pub const MAX_MAT_FIELDS: usize = 4096;

/// The bounds of one read, for a host that needs lower ones than the constants above.
///
/// [`Limits::DEFAULT`] is the constants (what [`crate::load_any`] and every `read_*` function
/// use). A host that can hold less reads through [`crate::load_within`] with lower ones: the
/// editor does, so that a file it could not open is refused from its size and its row count
/// before anything of it is parsed or inflated. Values above the defaults are not lifted: each
/// field is capped at its constant.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Limits {
    /// Largest input, in bytes (a VAP document is also bounded by [`MAX_DOCUMENT_BYTES`]).
    pub input_bytes: usize,
    /// Most data rows (samples) of a table or JIGSAWS file.
    pub rows: usize,
    /// Most numbers of a table or JIGSAWS file (rows × dims).
    pub values: usize,
    /// Most bytes inflated from the compressed elements of a `.mat` file, all together.
    pub mat_decompressed_bytes: usize,
    /// Most numbers and characters decoded from a `.mat` file.
    pub mat_values: usize,
    /// Most arrays (matrices, cells, structs and their elements) of a `.mat` file.
    pub mat_arrays: usize,
}

impl Limits {
    /// The constants of this module.
    pub const DEFAULT: Self = Self {
        input_bytes: MAX_INPUT_BYTES,
        rows: MAX_ROWS,
        values: MAX_VALUES,
        mat_decompressed_bytes: MAX_MAT_DECOMPRESSED_BYTES,
        mat_values: MAX_MAT_VALUES,
        mat_arrays: MAX_MAT_ARRAYS,
    };

    /// Each field at most its default: a host can lower the bounds, never raise them.
    #[must_use]
    pub fn capped(self) -> Self {
        let d = Self::DEFAULT;
        Self {
            input_bytes: self.input_bytes.min(d.input_bytes),
            rows: self.rows.min(d.rows),
            values: self.values.min(d.values),
            mat_decompressed_bytes: self.mat_decompressed_bytes.min(d.mat_decompressed_bytes),
            mat_values: self.mat_values.min(d.mat_values),
            mat_arrays: self.mat_arrays.min(d.mat_arrays),
        }
    }
}

impl Default for Limits {
    fn default() -> Self {
        Self::DEFAULT
    }
}
