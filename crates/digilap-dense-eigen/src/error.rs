//! The solver's errors.

/// Why a decomposition did not complete.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Error {
    /// An argument outside its domain (wrong buffer size, a non-finite entry).
    #[error("invalid argument: {0}")]
    InvalidArgument(String),
    /// A working set above the host's memory budget or beyond the size limits.
    #[error("too large: {0}")]
    TooLarge(String),
    /// The allocator refused `bytes` bytes.
    #[error("out of memory: {0} bytes")]
    OutOfMemory(usize),
    /// The host asked to stop.
    #[error("cancelled")]
    Cancelled,
}

/// The solver's result type.
pub type Result<T> = std::result::Result<T, Error>;
