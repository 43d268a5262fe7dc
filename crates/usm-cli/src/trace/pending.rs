//! A trace file written under a temporary name and renamed when complete.

use std::fs::File;
use std::path::{Path, PathBuf};

use super::TraceError;

/// A file being written under a unique temporary name in the target's folder, renamed to the
/// target by [`PendingFile::commit`] and removed if dropped before that.
#[derive(Debug)]
pub(super) struct PendingFile {
    temp: tempfile::TempPath,
    target: PathBuf,
}

impl PendingFile {
    /// Creates the temporary file beside `target`.
    pub(super) fn create(target: &Path) -> Result<(Self, File), TraceError> {
        let io = |source| TraceError::Io {
            path: target.to_owned(),
            source,
        };
        let dir = match target.parent() {
            Some(p) if !p.as_os_str().is_empty() => p,
            _ => Path::new("."),
        };
        let name = target
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| "trace".to_owned());
        let named = tempfile::Builder::new()
            .prefix(&format!(".{name}."))
            .suffix(".tmp")
            .tempfile_in(dir)
            .map_err(io)?;
        let (file, temp) = named.into_parts();
        Ok((
            Self {
                temp,
                target: target.to_owned(),
            },
            file,
        ))
    }

    /// The final name.
    pub(super) fn target(&self) -> &Path {
        &self.target
    }

    /// An I/O error on this file.
    pub(super) fn io_error(&self, source: std::io::Error) -> TraceError {
        TraceError::Io {
            path: self.target.clone(),
            source,
        }
    }

    /// Renames the temporary file to the target, which it returns.
    pub(super) fn commit(self) -> Result<PathBuf, TraceError> {
        let target = self.target;
        self.temp.persist(&target).map_err(|e| TraceError::Io {
            path: target.clone(),
            source: e.error,
        })?;
        Ok(target)
    }
}
