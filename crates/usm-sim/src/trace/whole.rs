//! A file written whole or not at all, for outputs that are not traces (a sweep's CSV): the
//! same temporary file beside the target and rename as a trace ([`super::pending`]).

use std::io::Write;
use std::path::{Path, PathBuf};

use super::error::TraceError;
use super::pending::PendingFile;

/// An output file under a temporary name beside its target, created before the work that
/// fills it (so that a path that cannot take it is refused at once), renamed into place by
/// [`WholeFile::write`], and removed if dropped before that (an error or a signal). Paths are
/// treated as for a trace: links followed, an existing regular file replaced with its mode
/// kept, anything else refused.
#[derive(Debug)]
pub struct WholeFile {
    pending: PendingFile,
    file: std::fs::File,
}

impl WholeFile {
    /// Creates the temporary file for `path`.
    pub fn create(path: &Path) -> Result<Self, TraceError> {
        let (pending, file) = PendingFile::create(path)?;
        Ok(Self { pending, file })
    }

    /// Writes `bytes` and renames the file into place; returns the path as given.
    pub fn write(mut self, bytes: &[u8]) -> Result<PathBuf, TraceError> {
        if let Err(e) = self.file.write_all(bytes).and_then(|()| self.file.flush()) {
            return Err(self.pending.io_error(e));
        }
        let Self { pending, file } = self;
        drop(file);
        pending.commit()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Dropped, it leaves nothing; written, the file holds exactly the bytes.
    #[test]
    fn written_whole_or_not_at_all() {
        let dir = tempfile::tempdir().expect("temp dir");
        let path = dir.path().join("out.csv");
        drop(WholeFile::create(&path).expect("create"));
        assert_eq!(std::fs::read_dir(dir.path()).expect("dir").count(), 0);
        let file = WholeFile::create(&path).expect("create");
        assert!(!path.exists());
        file.write(b"a,b\n1,2\n").expect("write");
        assert_eq!(std::fs::read(&path).expect("read"), b"a,b\n1,2\n");
        assert_eq!(std::fs::read_dir(dir.path()).expect("dir").count(), 1);
    }
}
