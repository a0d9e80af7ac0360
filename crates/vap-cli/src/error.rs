//! The one error type of the command line.
//!
//! Every message is one line that starts with the file it is about (or with what it is about,
//! e.g. `stdout`), then says what is wrong; `main` prints it after `vap: `. Errors from vap-io
//! already start with the file; errors from vap-core do not, so they are wrapped with it here.

use std::fmt;

/// Everything that can make a `vap` command fail after its arguments were parsed.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// A file could not be read or written.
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
    /// The numerics refused the data of a file (e.g. fewer samples than the order needs).
    #[error("{file}: {source}")]
    Core {
        file: String,
        source: vap_core::CoreError,
    },
    /// Anything else about one file or argument, e.g. a demo index out of range.
    #[error("{file}: {problem}")]
    Other { file: String, problem: String },
    /// Writing the output failed (other than a closed pipe, which is not an error).
    #[error("stdout: cannot write: {0}")]
    Stdout(std::io::Error),
    /// A file named by a `--files-from` list could not be read: where the list named it.
    #[error("{error}; listed on line {line} of {list}")]
    Listed {
        error: Box<CliError>,
        list: String,
        line: usize,
    },
}

impl CliError {
    /// A core error about `file`.
    pub fn core(file: impl fmt::Display, source: vap_core::CoreError) -> Self {
        Self::Core {
            file: file.to_string(),
            source,
        }
    }

    /// Any other problem with `file`.
    pub fn other(file: impl fmt::Display, problem: impl Into<String>) -> Self {
        Self::Other {
            file: file.to_string(),
            problem: problem.into(),
        }
    }

    /// The message as one line for a terminal, whatever the parts held: every control character
    /// (a line break, ESC, BEL) is shown as its escape, e.g. `\u{1b}`.
    pub fn one_line(&self) -> String {
        crate::escape::shown(&self.to_string()).into_owned()
    }
}

/// Prints one line per error on stderr, `vap: <message>`.
pub fn report(errors: &[CliError]) {
    use std::io::Write as _;
    let mut err = std::io::stderr().lock();
    for e in errors {
        // Nothing sensible is left to do if stderr itself is gone.
        let _ = writeln!(err, "vap: {}", e.one_line());
    }
}

/// Every value, or every error (in input order) if any result failed: a command reports all the
/// files that failed, not only the first.
pub fn collect_all<T>(results: Vec<Result<T>>) -> std::result::Result<Vec<T>, Vec<CliError>> {
    let mut ok = Vec::with_capacity(results.len());
    let mut errors = Vec::new();
    for r in results {
        match r {
            Ok(v) => ok.push(v),
            Err(e) => errors.push(e),
        }
    }
    if errors.is_empty() {
        Ok(ok)
    } else {
        Err(errors)
    }
}

/// `Result` with [`CliError`].
pub type Result<T, E = CliError> = std::result::Result<T, E>;
