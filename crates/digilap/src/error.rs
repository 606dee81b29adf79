//! The crate-wide error type.
//!
//! Every fallible operation of digilap returns [`Result`]; nothing in the library panics on bad
//! input (malformed files, absurd sizes, NaN parameters). The C ABI maps each variant to a fixed
//! status code.

use std::fmt;

/// Errors reported by digilap.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A parameter is out of its documented domain (NaN, infinite, negative step, …).
    #[error("invalid argument: {0}")]
    InvalidArgument(String),
    /// Input text or bytes that do not follow the expected format (with the position when known).
    #[error("parse error: {0}")]
    Parse(String),
    /// A requested size exceeds the library's limits or would overflow.
    #[error("size limit exceeded: {0}")]
    TooLarge(String),
    /// Memory for a buffer of the given size could not be reserved.
    #[error("out of memory: could not reserve {0} bytes")]
    OutOfMemory(usize),
    /// An iterative solver (conjugate gradient, Krylov eigensolver) did not converge within its
    /// iteration budget (the message gives the budget and the residual reached).
    #[error("not converged: {0}")]
    NotConverged(String),
    /// The host asked the running call to stop (its progress callback returned "stop").
    #[error("cancelled by the caller")]
    Cancelled,
    /// An operating-system I/O error, with the path or operation concerned.
    #[error("i/o error ({context}): {source}")]
    Io {
        /// What was being done (usually a path).
        context: String,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
}

/// Result alias used throughout digilap.
pub type Result<T> = std::result::Result<T, Error>;

impl Error {
    /// Wraps an I/O error with a context string (typically the file path).
    pub fn io(context: impl fmt::Display, source: std::io::Error) -> Self {
        Error::Io {
            context: context.to_string(),
            source,
        }
    }

    /// The same error with `file` (the input it came from) prefixed to its message, keeping its
    /// kind, and so its C status: a reader's absurd size stays [`Error::TooLarge`], malformed
    /// bytes stay [`Error::Parse`].
    pub fn in_file(self, file: impl fmt::Display) -> Self {
        match self {
            Error::InvalidArgument(m) => Error::InvalidArgument(format!("{file}: {m}")),
            Error::Parse(m) => Error::Parse(format!("{file}: {m}")),
            Error::TooLarge(m) => Error::TooLarge(format!("{file}: {m}")),
            Error::NotConverged(m) => Error::NotConverged(format!("{file}: {m}")),
            Error::Io { context, source } => Error::Io {
                context: format!("{file}: {context}"),
                source,
            },
            other @ (Error::OutOfMemory(_) | Error::Cancelled) => other,
        }
    }
}

/// Checks that `value` is finite, naming it in the error otherwise.
pub fn ensure_finite(name: &str, value: f64) -> Result<f64> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(Error::InvalidArgument(format!(
            "{name} must be finite, got {value}"
        )))
    }
}

/// Checks that `value` is finite and strictly positive.
pub fn ensure_positive(name: &str, value: f64) -> Result<f64> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(Error::InvalidArgument(format!(
            "{name} must be finite and > 0, got {value}"
        )))
    }
}

impl From<digilap_dense_eigen::Error> for Error {
    fn from(e: digilap_dense_eigen::Error) -> Error {
        use digilap_dense_eigen::Error as Dense;
        match e {
            Dense::InvalidArgument(m) => Error::InvalidArgument(m),
            Dense::TooLarge(m) => Error::TooLarge(m),
            Dense::OutOfMemory(bytes) => Error::OutOfMemory(bytes),
            Dense::Cancelled => Error::Cancelled,
        }
    }
}
