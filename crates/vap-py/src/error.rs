//! The one error type of the Python layer; the bindings raise each as `ValueError` with
//! [`ApiError::one_line`] as the message.
//!
//! The messages are the `vap` command line's: one line that starts with what it is about — a
//! file as the caller named it, or the argument (`X`, `t`, `order`, …) — then the problem, the
//! offending value last. Errors of vap-io already start with the file; errors of vap-core do
//! not, so they are wrapped with it here, as the command line does.

use std::fmt;

/// Everything that can make a call of the Python API fail.
#[derive(Debug, thiserror::Error)]
pub enum ApiError {
    /// A file could not be read.
    #[error("{file}: cannot {action}: {source}")]
    File {
        file: String,
        action: &'static str,
        source: std::io::Error,
    },
    /// A file is over the input size limit (checked before reading it all).
    #[error("{file}: too large: {bytes} bytes, over the limit of {limit} bytes")]
    TooLarge {
        file: String,
        bytes: u64,
        limit: u64,
    },
    /// A file could not be parsed (the message names the file, line and column).
    #[error("{0}")]
    Io(#[from] vap_io::IoError),
    /// The numerics refused the data (e.g. fewer samples than the order needs).
    #[error("{what}: {source}")]
    Core {
        what: String,
        source: vap_core::CoreError,
    },
    /// A bad argument, in the words of the command line's value parser for the same option
    /// (e.g. `order must be from 1 to 1000, got 0`).
    #[error("{0}")]
    Argument(String),
    /// Anything else about one file or argument, e.g. an unknown basis name.
    #[error("{what}: {problem}")]
    Other { what: String, problem: String },
}

impl ApiError {
    /// A core error about `what` (a file or an argument).
    pub fn core(what: impl fmt::Display, source: vap_core::CoreError) -> Self {
        Self::Core {
            what: what.to_string(),
            source,
        }
    }

    /// Any other problem with `what`.
    pub fn other(what: impl fmt::Display, problem: impl Into<String>) -> Self {
        Self::Other {
            what: what.to_string(),
            problem: problem.into(),
        }
    }

    /// The message as one line, whatever the parts held (control characters become spaces).
    pub fn one_line(&self) -> String {
        self.to_string()
            .chars()
            .map(|c| if c.is_control() { ' ' } else { c })
            .collect()
    }
}

pub use vap_io::message_num as num;

/// `Result` with [`ApiError`].
pub type Result<T, E = ApiError> = std::result::Result<T, E>;
