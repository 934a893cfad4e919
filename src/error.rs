//! The prover's error type: every failure reaches the user as one line, and `main` maps it to an
//! exit code (2 for bad input or I/O; a claim that fails to prove is not an error, it is exit 1).

use std::path::PathBuf;

/// An error that stops a command before or while it writes its results.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Bad command-line input (a malformed α range, an unknown claim, …).
    #[error("{0}")]
    Input(String),
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating-system error.
        source: std::io::Error,
    },
    /// A certificate given to `inspect` could not be understood.
    #[error("{path}: {message}")]
    Certificate {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        message: String,
    },
}

impl Error {
    /// An input error with this message.
    pub fn input(message: impl Into<String>) -> Self {
        Error::Input(message.into())
    }

    /// The process exit code for this error.
    pub fn exit_code(&self) -> i32 {
        2
    }
}
