//! Why a trace could not be written.

use std::path::PathBuf;

/// Why a trace could not be written.
#[derive(Debug, thiserror::Error)]
pub enum TraceError {
    /// A file could not be created, written or renamed.
    #[error("cannot write {path}: {source}")]
    Io {
        /// The file at fault.
        path: PathBuf,
        /// What the system said.
        source: std::io::Error,
    },
    /// An output path cannot take a trace: not a regular file, or its folder cannot take a new
    /// file. Found before the trace is started (and checked again before it is renamed).
    #[error("cannot create the trace {path}: {reason}")]
    Target {
        /// The path as given (and where its symbolic links lead).
        path: String,
        /// Why, in words.
        reason: String,
    },
    /// The MCAP writer failed.
    #[error("cannot write MCAP {path}: {source}")]
    Mcap {
        /// The file at fault.
        path: PathBuf,
        /// What the writer said.
        source: mcap::McapError,
    },
    /// A record could not be encoded as JSON.
    #[error("cannot encode a trace record: {0}")]
    Json(#[from] serde_json::Error),
    /// The thread that writes the trace could not be started.
    #[error("cannot start the trace writer: {0}")]
    Thread(std::io::Error),
    /// The thread that writes the trace stopped before the trace was complete (it panicked).
    #[error("cannot write {files}: the trace writer stopped before the trace was complete")]
    WriterStopped {
        /// The trace files.
        files: String,
    },
}

impl TraceError {
    /// The MCAP writer's error on `path`; an I/O error keeps the system's reason (the writer's own
    /// message for it does not say it).
    pub(super) fn from_mcap(path: &std::path::Path, source: mcap::McapError) -> Self {
        match source {
            mcap::McapError::Io(source) => TraceError::Io {
                path: path.to_owned(),
                source,
            },
            source => TraceError::Mcap {
                path: path.to_owned(),
                source,
            },
        }
    }
}
