//! A trace file written under a temporary name and renamed into place when complete.
//!
//! What happens to the path given for a trace:
//! - a symbolic link is followed to the end of its chain (each relative link taken from its own
//!   folder), and the file is written there, so the link stays a link; the temporary file goes
//!   beside that final file, so that the rename stays on one filesystem;
//! - an existing regular file is replaced, and the new trace keeps its mode (its permission
//!   bits); its owner and other metadata are those of a new file;
//! - a new file gets the mode any new file gets: 0666 less the umask;
//! - anything else that exists there (a folder, a named pipe, a device, a socket) is refused
//!   before the trace is started, and checked again just before the rename, and left as it is.
//!
//! The check before the rename cannot be atomic with it: a path turned into something else in
//! that instant is replaced by the rename.

use std::fs::{File, Metadata, Permissions};
use std::io::ErrorKind;
use std::os::unix::fs::{FileTypeExt, PermissionsExt};
use std::path::{Path, PathBuf};

use super::error::TraceError;

/// Symbolic links followed before a path is taken for a loop (the limit Linux has).
const MAX_LINKS: usize = 40;

/// Bytes of the final file's name kept in its temporary name, `.NAME.XXXXXX.tmp`: with the
/// 12 bytes around it, the temporary name stays within the 255 bytes of a file name.
const MAX_TEMP_STEM: usize = 200;

/// Where a trace named by the user goes, its symbolic links followed.
#[derive(Debug)]
struct Target {
    /// The path as given, which messages name.
    given: PathBuf,
    /// The final file: `given` with its symbolic links resolved.
    path: PathBuf,
    /// The regular file at `path` when the trace was started, if any.
    existing: Option<Metadata>,
}

impl Target {
    /// The path as messages name it: the given one, and where a link leads if it is one.
    fn named(&self) -> String {
        if self.path == self.given {
            self.given.display().to_string()
        } else {
            format!(
                "{} (a link to {})",
                self.given.display(),
                self.path.display()
            )
        }
    }

    /// The folder the final file goes in.
    fn folder(&self) -> &Path {
        match self.path.parent() {
            Some(p) if !p.as_os_str().is_empty() => p,
            _ => Path::new("."),
        }
    }

    fn error(&self, reason: impl Into<String>) -> TraceError {
        TraceError::Target {
            path: self.named(),
            reason: reason.into(),
        }
    }

    /// A reason in words for `err`, met creating a file in the final folder.
    fn create_error(&self, err: &std::io::Error) -> TraceError {
        let folder = self.folder();
        let reason = match std::fs::metadata(folder) {
            Err(e) if e.kind() == ErrorKind::NotFound => {
                format!("the folder {} does not exist", folder.display())
            }
            Ok(meta) if !meta.is_dir() => format!("{} is not a folder", folder.display()),
            _ => match err.kind() {
                ErrorKind::PermissionDenied => format!(
                    "no permission to create a file in the folder {}",
                    folder.display()
                ),
                ErrorKind::ReadOnlyFilesystem => {
                    format!(
                        "the folder {} is on a read-only filesystem",
                        folder.display()
                    )
                }
                ErrorKind::StorageFull => {
                    format!("the disk of the folder {} is full", folder.display())
                }
                _ => format!("{} (in the folder {})", plain(err), folder.display()),
            },
        };
        self.error(reason)
    }
}

/// The system's reason for `err`, without the temporary name that tempfile adds to it.
fn plain(err: &std::io::Error) -> String {
    err.raw_os_error()
        .map_or_else(
            || std::io::Error::from(err.kind()),
            std::io::Error::from_raw_os_error,
        )
        .to_string()
}

/// What a file type is, in words, for one that is not a regular file.
fn kind_of(meta: &Metadata) -> &'static str {
    let t = meta.file_type();
    if t.is_dir() {
        "a folder"
    } else if t.is_fifo() {
        "a named pipe (FIFO)"
    } else if t.is_char_device() {
        "a character device"
    } else if t.is_block_device() {
        "a block device"
    } else if t.is_socket() {
        "a socket"
    } else if t.is_symlink() {
        "a symbolic link"
    } else {
        "a special file"
    }
}

/// The refusal of an existing `path` that is not a regular file.
fn not_regular(given: &Path, meta: &Metadata) -> TraceError {
    TraceError::Target {
        path: given.display().to_string(),
        reason: format!(
            "it is {}, not a regular file; a trace is written to a regular file or a new \
             name (it was left as it is; `--csv -` writes the CSV to stdout)",
            kind_of(meta)
        ),
    }
}

/// Follows `given`'s symbolic links to the file a trace at `given` goes to, and refuses an
/// existing one that is not a regular file.
fn resolve(given: &Path) -> Result<Target, TraceError> {
    let unreadable = |e: std::io::Error| TraceError::Target {
        path: given.display().to_string(),
        reason: format!("{} (cannot look at the path)", plain(&e)),
    };
    // What the path leads to, as the system follows it (`/proc/self/fd/N` included).
    match std::fs::metadata(given) {
        Ok(meta) if !meta.is_file() => return Err(not_regular(given, &meta)),
        // Not there, a dangling link, a loop: the walk below tells which.
        Ok(_) | Err(_) => {}
    }
    // `out/` names a folder even where none is (file_name() would read it as `out`, and the
    // rename would fail after the run).
    if given.as_os_str().as_encoded_bytes().ends_with(b"/") {
        return Err(TraceError::Target {
            path: given.display().to_string(),
            reason: "it ends in /, so it names a folder: expected a file name, such as \
                     out/trace.mcap"
                .to_owned(),
        });
    }
    if given.file_name().is_none() {
        return Err(TraceError::Target {
            path: format!("`{}`", given.display()),
            reason: "it names no file: expected a file name, such as trace.mcap".to_owned(),
        });
    }
    let mut path = given.to_owned();
    for _ in 0..MAX_LINKS {
        match std::fs::symlink_metadata(&path) {
            Ok(meta) if meta.file_type().is_symlink() => {
                let link = std::fs::read_link(&path).map_err(unreadable)?;
                // An absolute link replaces the path; a relative one is taken from its folder.
                path = match path.parent() {
                    Some(folder) => folder.join(link),
                    None => link,
                };
            }
            Ok(meta) if meta.is_file() => {
                return Ok(Target {
                    given: given.to_owned(),
                    path,
                    existing: Some(meta),
                });
            }
            Ok(meta) => return Err(not_regular(given, &meta)),
            // A dangling link to `out/` names a folder as the path itself would.
            Err(e)
                if e.kind() == ErrorKind::NotFound
                    && path.as_os_str().as_encoded_bytes().ends_with(b"/") =>
            {
                return Err(TraceError::Target {
                    path: given.display().to_string(),
                    reason: format!(
                        "it is a link to {}, which ends in /, so it names a folder: expected \
                         a link to a file name",
                        path.display()
                    ),
                });
            }
            Err(e) if e.kind() == ErrorKind::NotFound => {
                return Ok(Target {
                    given: given.to_owned(),
                    path,
                    existing: None,
                });
            }
            Err(e) => return Err(unreadable(e)),
        }
    }
    Err(TraceError::Target {
        path: given.display().to_string(),
        reason: format!("it is a chain of more than {MAX_LINKS} symbolic links (a loop?)"),
    })
}

/// Why a folder given for output files cannot take them.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum FolderProblem {
    /// It exists and is not a folder.
    NotAFolder,
    /// It does not exist, nor does the folder it would be created in (that folder).
    NoParent(PathBuf),
}

/// Checks, before anything runs, a folder that outputs are written into (`compare -o`,
/// `--plot DIR`): an existing folder (`Ok(false)`), or a new name in an existing folder, to be
/// created (`Ok(true)`).
pub fn output_folder(dir: &Path) -> Result<bool, FolderProblem> {
    match std::fs::metadata(dir) {
        Ok(meta) if meta.is_dir() => Ok(false),
        Ok(_) => Err(FolderProblem::NotAFolder),
        Err(_) => {
            let parent = match dir.parent() {
                Some(p) if !p.as_os_str().is_empty() => p,
                _ => Path::new("."),
            };
            if parent.is_dir() {
                Ok(true)
            } else {
                Err(FolderProblem::NoParent(parent.to_owned()))
            }
        }
    }
}

/// The file a trace written at `path` goes to: `path` with its symbolic links followed (as far
/// as they lead; `path` itself when they cannot be followed).
pub fn final_path(path: &Path) -> PathBuf {
    resolve(path).map_or_else(|_| path.to_owned(), |t| t.path)
}

/// A file being written under a unique temporary name beside its target (the given path, its
/// symbolic links followed), renamed to the target by [`commit_all`] and removed if dropped
/// before that. See the module's documentation for what happens to each kind of path.
#[derive(Debug)]
pub(super) struct PendingFile {
    temp: tempfile::TempPath,
    target: Target,
}

impl PendingFile {
    /// Creates the temporary file beside `target`'s final file, with the mode the trace will
    /// have. An existing `target` that is not a regular file is an error, and left untouched.
    pub(super) fn create(target: &Path) -> Result<(Self, File), TraceError> {
        let target = resolve(target)?;
        let mut name = target
            .path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| "trace".to_owned());
        // `.NAME.XXXXXX.tmp` within the 255 bytes a file name may have, as NAME is.
        if name.len() > MAX_TEMP_STEM {
            let mut end = MAX_TEMP_STEM;
            while !name.is_char_boundary(end) {
                end -= 1;
            }
            name.truncate(end);
        }
        // open(2)'s mode: 0666 less the umask, as for any new file.
        let named = tempfile::Builder::new()
            .prefix(&format!(".{name}."))
            .suffix(".tmp")
            .permissions(Permissions::from_mode(0o666))
            .tempfile_in(target.folder())
            .map_err(|e| target.create_error(&e))?;
        let (file, temp) = named.into_parts();
        if let Some(meta) = &target.existing {
            // The replaced file's permission bits, exactly (fchmod is not subject to the umask).
            let mode = meta.permissions().mode() & 0o777;
            file.set_permissions(Permissions::from_mode(mode))
                .map_err(|e| target.error(format!("cannot set its mode {mode:o}: {e}")))?;
        }
        Ok((Self { temp, target }, file))
    }

    /// The path as given, which messages name.
    pub(super) fn target(&self) -> &Path {
        &self.target.given
    }

    /// An I/O error on this file.
    pub(super) fn io_error(&self, source: std::io::Error) -> TraceError {
        TraceError::Io {
            path: self.target.given.clone(),
            source,
        }
    }

    /// Renames the temporary file to the target (see [`commit_all`]) and returns the path as
    /// given.
    pub(super) fn commit(self) -> Result<PathBuf, TraceError> {
        let mut paths = commit_all(vec![self])?;
        Ok(paths.remove(0))
    }

    /// Checks that the final file can still be replaced: it is a regular file or not there.
    fn check(&self) -> Result<(), TraceError> {
        match std::fs::symlink_metadata(&self.target.path) {
            Ok(meta) if meta.is_file() => Ok(()),
            Ok(meta) => Err(not_regular(&self.target.given, &meta)),
            Err(e) if e.kind() == ErrorKind::NotFound => Ok(()),
            Err(e) => Err(self
                .target
                .error(format!("{} (cannot look at the path)", plain(&e)))),
        }
    }

    /// Renames the temporary file to the final file.
    fn rename(self) -> Result<Committed, TraceError> {
        let Self { temp, target } = self;
        match temp.persist(&target.path) {
            Ok(()) => Ok(Committed { target }),
            Err(e) => Err(TraceError::Io {
                path: target.given.clone(),
                source: e.error,
            }),
        }
    }
}

/// Exclusive advisory locks (flock(2)) on the folders of `files`, held while [`commit_all`]
/// renames them into place: two runs that write the same files (`run -o s.mcap --csv s.csv`
/// twice at once) commit one after the other, so that the set on disk is one run's, not the MCAP
/// of one and the CSV of the other. Taken in the order of the folders' device and inode numbers,
/// the same in every process, so that two commits over several folders cannot wait for each
/// other. Only commits take them: another program writing there is not held back. A folder that
/// cannot be opened for its lock (one without read permission) is committed without it.
fn lock_folders(files: &[PendingFile]) -> Vec<File> {
    let paths: Vec<&Path> = files.iter().map(|f| f.target.path.as_path()).collect();
    lock_folders_of(&paths)
}

/// The locks of the folders of the final paths `paths`, taken as a trace's commit takes them
/// (see `lock_folders`): a set of files (figures) renamed into place while they are held is
/// not interleaved with another commit of the same names. Dropping them releases them.
pub fn lock_folders_of(paths: &[&Path]) -> Vec<File> {
    use std::os::unix::fs::MetadataExt;
    let mut folders: Vec<((u64, u64), File)> = paths
        .iter()
        .filter_map(|path| {
            let dir = match path.parent() {
                Some(p) if !p.as_os_str().is_empty() => p,
                _ => Path::new("."),
            };
            let folder = File::open(dir).ok()?;
            let meta = folder.metadata().ok()?;
            Some(((meta.dev(), meta.ino()), folder))
        })
        .collect();
    folders.sort_by_key(|(id, _)| *id);
    folders.dedup_by_key(|(id, _)| *id);
    folders
        .into_iter()
        .filter_map(|(_, folder)| folder.lock().ok().map(|()| folder))
        .collect()
}

/// A file renamed into place by [`commit_all`].
struct Committed {
    target: Target,
}

impl Committed {
    /// Takes the file back out: removes it if there was no file there before. A file that was
    /// there before has been replaced and cannot be brought back; it is left as it now is.
    fn undo(self) {
        if self.target.existing.is_none() {
            let _ = std::fs::remove_file(&self.target.path);
        }
    }
}

/// Moves complete files to their final names, all or nothing as far as the filesystem allows:
/// every final name is checked before the first rename (a name that has become a folder, a
/// pipe or another special file since the trace started fails the commit with nothing
/// renamed), and when a rename fails after others succeeded, the files they created are
/// removed again. A file they replaced cannot be restored: it then holds its new trace (the
/// error says which file failed). Returns the paths as given, in order.
pub(super) fn commit_all(files: Vec<PendingFile>) -> Result<Vec<PathBuf>, TraceError> {
    // Held until the set is renamed (or taken back).
    let _locks = lock_folders(&files);
    for file in &files {
        file.check()?;
    }
    let mut done: Vec<Committed> = Vec::with_capacity(files.len());
    for file in files {
        match file.rename() {
            Ok(committed) => done.push(committed),
            Err(err) => {
                for committed in done {
                    committed.undo();
                }
                return Err(err);
            }
        }
    }
    Ok(done.into_iter().map(|c| c.target.given).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An output folder: existing (kept), new in an existing folder (to create), a file, or a
    /// name whose folder is missing (named).
    #[test]
    fn an_output_folder_exists_or_is_a_new_name_in_one() {
        let dir = tempfile::tempdir().expect("a temporary folder");
        let file = dir.path().join("f");
        std::fs::write(&file, b"x").expect("written");
        assert_eq!(output_folder(dir.path()), Ok(false));
        assert_eq!(output_folder(&dir.path().join("new")), Ok(true));
        assert_eq!(output_folder(&file), Err(FolderProblem::NotAFolder));
        let missing = dir.path().join("missing");
        assert_eq!(
            output_folder(&missing.join("new")),
            Err(FolderProblem::NoParent(missing))
        );
    }

    /// When the second of two renames fails, the first file, new, is removed again: neither
    /// trace appears. A first file that replaced an existing one stays (it cannot be restored).
    #[test]
    fn a_failed_second_rename_takes_the_first_file_back() {
        let dir = tempfile::tempdir().expect("temp dir");
        let (a, b) = (dir.path().join("a.mcap"), dir.path().join("b.csv"));
        let (first, _) = PendingFile::create(&a).expect("create");
        let (second, _) = PendingFile::create(&b).expect("create");
        // The second temporary file vanishes: its rename fails, which no check can foresee.
        std::fs::remove_file(&second.temp).expect("remove");
        let err = commit_all(vec![first, second]).expect_err("fails");
        assert!(err.to_string().contains("b.csv"), "{err}");
        assert!(!a.exists(), "the new first file is taken back");
        assert_eq!(std::fs::read_dir(dir.path()).expect("dir").count(), 0);

        std::fs::write(&a, "old").expect("write");
        let (first, mut file) = PendingFile::create(&a).expect("create");
        std::io::Write::write_all(&mut file, b"new").expect("write");
        let (second, _) = PendingFile::create(&b).expect("create");
        std::fs::remove_file(&second.temp).expect("remove");
        assert!(commit_all(vec![first, second]).is_err());
        assert_eq!(std::fs::read_to_string(&a).expect("read"), "new");
    }

    /// A final name that has become a folder during the run fails the commit before any
    /// rename: the other file does not appear either.
    #[test]
    fn every_target_is_checked_before_the_first_rename() {
        let dir = tempfile::tempdir().expect("temp dir");
        let (a, b) = (dir.path().join("a.mcap"), dir.path().join("b.csv"));
        let (first, _) = PendingFile::create(&a).expect("create");
        let (second, _) = PendingFile::create(&b).expect("create");
        std::fs::create_dir(&b).expect("mkdir");
        let err = commit_all(vec![first, second]).expect_err("refused");
        assert!(
            err.to_string().contains("b.csv") && err.to_string().contains("a folder"),
            "{err}"
        );
        assert!(!a.exists());
        assert!(b.is_dir());
    }

    /// A path that names no file (empty, or ending in `..` where no folder is) is refused before
    /// anything is written, not after the run, when the rename would fail.
    #[test]
    fn a_path_without_a_file_name_is_refused_at_once() {
        let dir = tempfile::tempdir().expect("temp dir");
        for path in [PathBuf::new(), dir.path().join("missing/..")] {
            let err = PendingFile::create(&path).expect_err("refused");
            assert!(err.to_string().contains("names no file"), "{err}");
        }
        assert_eq!(std::fs::read_dir(dir.path()).expect("dir").count(), 0);
    }

    /// A symbolic link loop is an error that says so, not a hang.
    #[test]
    fn a_link_loop_is_an_error() {
        let dir = tempfile::tempdir().expect("temp dir");
        let (a, b) = (dir.path().join("a"), dir.path().join("b"));
        std::os::unix::fs::symlink(&b, &a).expect("symlink");
        std::os::unix::fs::symlink(&a, &b).expect("symlink");
        let err = PendingFile::create(&a).expect_err("refused");
        assert!(err.to_string().contains("symbolic links"), "{err}");
    }
}
