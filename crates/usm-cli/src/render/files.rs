//! Figure files written whole or not at all.
//!
//! Each figure is written under a temporary name (`.NAME.XXXXXX.tmp`) in the folder of its final
//! file and renamed into place once every figure of the set is complete. A symbolic link is
//! written through (the file it leads to is replaced, the link stays); an existing regular file
//! is replaced; anything else at the path (a folder, a pipe, a device) is refused before
//! anything is written, and left as it is. When a rename fails after others succeeded, the
//! files those created are removed again (a file they replaced cannot be brought back).

use std::fs::Permissions;
use std::io::Write;
use std::os::unix::fs::PermissionsExt;
use std::path::{Path, PathBuf};

use super::format::{ImageFormat, PlotError};
use crate::inputs::Inputs;

/// The folder a file at `path` goes in.
fn folder(path: &Path) -> &Path {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

/// Refuses a figure in `outputs` that would overwrite one of `inputs`.
pub fn check_inputs(outputs: &[PathBuf], inputs: &Inputs) -> Result<(), PlotError> {
    for path in outputs {
        if let Some(input) = inputs.replaced_by(path) {
            return Err(PlotError::Overwrite {
                path: path.clone(),
                what: input.what.clone(),
                input: input.path.clone(),
            });
        }
    }
    Ok(())
}

/// Checks, before the work that draws it, that a figure can be written at `path`: a `.svg`
/// or `.png` name in an existing folder, a regular file or a new name.
pub fn check_target(path: &Path) -> Result<(), PlotError> {
    ImageFormat::from_path(path)?;
    target(path).map(|_| ())
}

/// Checks that a figure can be written at `path`: its folder exists, and the path is a regular
/// file or a new name (its links followed). Returns the final file and whether it exists.
fn target(path: &Path) -> Result<(PathBuf, Option<u32>), PlotError> {
    let refuse = |reason: String| PlotError::Target {
        path: path.to_owned(),
        reason,
    };
    if path.as_os_str().as_encoded_bytes().ends_with(b"/") || path.file_name().is_none() {
        return Err(refuse(
            "it names a folder, not a file: expected a file name such as error.svg".to_owned(),
        ));
    }
    let final_path = usm_sim::trace::final_path(path);
    let dir = folder(&final_path);
    match std::fs::metadata(dir) {
        Ok(meta) if meta.is_dir() => {}
        Ok(_) => return Err(refuse(format!("{} is not a folder", dir.display()))),
        Err(_) => {
            return Err(refuse(format!(
                "the folder {} does not exist",
                dir.display()
            )));
        }
    }
    match std::fs::metadata(&final_path) {
        Ok(meta) if meta.is_file() => Ok((final_path, Some(meta.permissions().mode() & 0o777))),
        Ok(_) => Err(refuse(
            "it exists and is not a regular file (a folder, a pipe or a device); it was left \
             as it is"
                .to_owned(),
        )),
        Err(_) => Ok((final_path, None)),
    }
}

/// Writes each `(path, bytes)` whole or not at all (see the module's documentation): every
/// target is checked and every temporary file written before the first rename. Returns the
/// paths as given, in order.
pub fn write_all(files: Vec<(PathBuf, Vec<u8>)>) -> Result<Vec<PathBuf>, PlotError> {
    let mut staged = Vec::with_capacity(files.len());
    for (given, bytes) in files {
        let (final_path, mode) = target(&given)?;
        let io = |source| PlotError::Io {
            path: given.clone(),
            source,
        };
        let name = final_path
            .file_name()
            .map(|n| n.to_string_lossy().chars().take(200).collect::<String>())
            .unwrap_or_else(|| "figure".to_owned());
        let mut temp = tempfile::Builder::new()
            .prefix(&format!(".{name}."))
            .suffix(".tmp")
            .permissions(Permissions::from_mode(0o666))
            .tempfile_in(folder(&final_path))
            .map_err(|e| PlotError::Target {
                path: given.clone(),
                reason: format!(
                    "cannot create a file in the folder {}: {}",
                    folder(&final_path).display(),
                    std::io::Error::from(e.kind())
                ),
            })?;
        if let Some(mode) = mode {
            temp.as_file()
                .set_permissions(Permissions::from_mode(mode))
                .map_err(io)?;
        }
        temp.write_all(&bytes).map_err(io)?;
        temp.flush().map_err(io)?;
        // On the disk before it takes the final name, as a trace is.
        temp.as_file().sync_all().map_err(io)?;
        staged.push((given, final_path, mode.is_some(), temp.into_temp_path()));
    }
    // one set at a time in these folders, as a trace's MCAP and CSV (usm_sim::trace)
    let finals: Vec<&Path> = staged.iter().map(|(_, f, _, _)| f.as_path()).collect();
    let _locks = usm_sim::trace::lock_folders_of(&finals);
    let mut done: Vec<(PathBuf, bool)> = Vec::with_capacity(staged.len());
    let mut written = Vec::with_capacity(staged.len());
    for (given, final_path, existed, temp) in staged {
        if let Err(e) = temp.persist(&final_path) {
            for (path, existed) in done {
                if !existed {
                    let _ = std::fs::remove_file(path);
                }
            }
            return Err(PlotError::Io {
                path: given,
                source: e.error,
            });
        }
        done.push((final_path, existed));
        written.push(given);
    }
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A set with one bad target writes nothing, and leaves no temporary file.
    #[test]
    fn a_bad_target_writes_none_of_the_set() {
        let dir = tempfile::tempdir().expect("temp dir");
        let good = dir.path().join("a.svg");
        let bad = dir.path().join("b.svg");
        std::fs::create_dir(&bad).expect("mkdir");
        let err = write_all(vec![(good.clone(), b"a".to_vec()), (bad, b"b".to_vec())])
            .expect_err("refused");
        assert!(err.to_string().contains("not a regular file"), "{err}");
        assert!(!good.exists());
        assert_eq!(std::fs::read_dir(dir.path()).expect("dir").count(), 1);
    }

    #[test]
    fn a_missing_folder_is_named() {
        let dir = tempfile::tempdir().expect("temp dir");
        let path = dir.path().join("missing/a.svg");
        let err = write_all(vec![(path, b"a".to_vec())]).expect_err("refused");
        assert!(err.to_string().contains("does not exist"), "{err}");
    }

    #[test]
    fn a_link_is_written_through_and_an_existing_file_keeps_its_mode() {
        let dir = tempfile::tempdir().expect("temp dir");
        let real = dir.path().join("real.svg");
        std::fs::write(&real, "old").expect("write");
        std::fs::set_permissions(&real, Permissions::from_mode(0o640)).expect("chmod");
        let link = dir.path().join("link.svg");
        std::os::unix::fs::symlink(&real, &link).expect("symlink");
        write_all(vec![(link.clone(), b"new".to_vec())]).expect("written");
        assert!(std::fs::symlink_metadata(&link).expect("link").is_symlink());
        assert_eq!(std::fs::read(&real).expect("read"), b"new");
        let mode = std::fs::metadata(&real).expect("meta").permissions().mode() & 0o777;
        assert_eq!(mode, 0o640);
    }
}
