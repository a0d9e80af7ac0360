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

/// Deepest nesting of cells and structs in a `.mat` file (a top-level variable is depth 0;
/// LASA needs 2: `demos{i}.pos`).
pub const MAX_MAT_DEPTH: usize = 32;

/// Most dimensions of one `.mat` array.
pub const MAX_MAT_DIMS: usize = 32;

/// Most fields of one `.mat` struct.
pub const MAX_MAT_FIELDS: usize = 4096;
