//! Why a sweep or a merge failed, and the exit status it gives.

/// Why a sweep or a merge could not be done.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum SweepError {
    /// Bad input: a bad scenario, flag, distribution or shard file (exit status 2).
    #[error("{0}")]
    Usage(String),
    /// A file could not be read or written (exit status 1).
    #[error("{0}")]
    Io(String),
    /// Stopped by a signal; nothing was written.
    #[error("{0}")]
    Interrupted(String),
}

/// What a sweep stopped by a signal says.
pub(super) fn interrupted() -> SweepError {
    SweepError::Interrupted(
        "interrupted: the sweep stopped before its end; no file was written".to_owned(),
    )
}
