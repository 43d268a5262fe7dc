//! Where a command's traces go, checked before anything runs: no trace over an input, no two
//! traces on one file, and `compare`'s folders.

use std::path::{Path, PathBuf};

use usm_scenario::ControllerKind;
use usm_scenario::plan::TraceTargets;
use usm_sim::trace::{FolderProblem, STDOUT};

use crate::inputs::{Inputs, same_file};
use crate::output::{Failure, note};

/// Where `compare -o DIR --csv DIR` writes each controller's traces.
pub struct TraceFolders {
    mcap: Option<PathBuf>,
    csv: Option<PathBuf>,
    /// The scenario's name, the first part of each file's name.
    name: String,
}

/// A folder `compare` created for its traces, removed again if it stays empty (a comparison
/// that failed).
pub struct Created(Vec<PathBuf>);

impl Created {
    pub fn remove_if_empty(&self) {
        for folder in &self.0 {
            // Fails, and leaves it, unless it is empty.
            let _ = std::fs::remove_dir(folder);
        }
    }
}

impl TraceFolders {
    /// The folders, after checking that the scenario's name can name a file in them.
    pub fn new(mcap: Option<PathBuf>, csv: Option<PathBuf>, name: &str) -> Result<Self, Failure> {
        if csv.as_deref() == Some(Path::new(STDOUT)) {
            return Err(Failure::usage(
                "compare --csv -: the CSV traces of several controllers cannot share stdout; \
                 give a folder (compare --csv DIR writes DIR/<scenario>-<controller>.csv)"
                    .to_owned(),
            ));
        }
        if (mcap.is_some() || csv.is_some()) && (name.contains('/') || name.contains('\0')) {
            return Err(Failure::usage(format!(
                "the scenario's `name` = {name:?} cannot be part of a file name (it holds a \
                 `/` or a NUL): compare -o DIR writes DIR/<name>-<controller>.mcap; expected a \
                 name without them"
            )));
        }
        Ok(Self {
            mcap,
            csv,
            name: name.to_owned(),
        })
    }

    /// Whether any trace is asked for.
    pub fn any(&self) -> bool {
        self.mcap.is_some() || self.csv.is_some()
    }

    /// The trace files of `kind`'s run.
    pub fn targets(&self, kind: ControllerKind) -> TraceTargets {
        let file = |dir: &Option<PathBuf>, ext: &str| {
            dir.as_ref()
                .map(|d| d.join(format!("{}-{}.{ext}", self.name, kind.name())))
        };
        TraceTargets {
            mcap: file(&self.mcap, "mcap"),
            csv: file(&self.csv, "csv"),
        }
    }

    /// No trace may overwrite an input (the scenario file, its CSV reference), nor two traces be the same file (through
    /// links); and each folder must be a folder, or a new name in one.
    pub fn check_paths(&self, targets: &[TraceTargets], inputs: &Inputs) -> Result<(), Failure> {
        for (flag, folder) in [("-o", &self.mcap), ("--csv", &self.csv)] {
            let Some(folder) = folder else { continue };
            match usm_sim::trace::output_folder(folder) {
                Ok(_) => {}
                Err(FolderProblem::NotAFolder) => {
                    return Err(Failure {
                        code: 1,
                        message: format!(
                            "compare {flag} {}: it is not a folder; compare writes one trace \
                             per controller into the folder it is given (an existing one, or \
                             a new one, created in an existing folder)",
                            folder.display()
                        ),
                    });
                }
                Err(FolderProblem::NoParent(parent)) => {
                    return Err(Failure {
                        code: 1,
                        message: format!(
                            "compare {flag} {}: neither it nor the folder {} it would be \
                             created in exists; create that first, or give an existing \
                             folder",
                            folder.display(),
                            parent.display()
                        ),
                    });
                }
            }
        }
        let paths: Vec<(&str, &PathBuf)> = targets
            .iter()
            .flat_map(|t| {
                let mcap = t.mcap.iter().map(|p| ("compare -o", p));
                mcap.chain(t.csv.iter().map(|p| ("compare --csv", p)))
            })
            .collect();
        for (i, &(flag, a)) in paths.iter().enumerate() {
            // Refused here, before any controller runs, as each run would refuse it at its start.
            if let Ok(meta) = std::fs::metadata(a)
                && !meta.is_file()
            {
                return Err(Failure {
                    code: 1,
                    message: format!(
                        "cannot create the trace {}: it exists and is not a regular file; a \
                         trace is written to a regular file or a new name (it was left as it is)",
                        a.display()
                    ),
                });
            }
            inputs.check(flag, a).map_err(Failure::usage)?;
            if let Some((_, b)) = paths[i + 1..].iter().find(|(_, b)| same_file(a, b)) {
                return Err(Failure::usage(format!(
                    "the traces {} and {} are the same file: give them different names",
                    a.display(),
                    b.display()
                )));
            }
        }
        Ok(())
    }

    /// Creates the folders that do not exist yet (in an existing parent, checked before), and
    /// says so on stderr.
    pub fn create(&self) -> Result<Created, Failure> {
        let mut created = Vec::new();
        for folder in [&self.mcap, &self.csv].into_iter().flatten() {
            if folder.is_dir() {
                continue;
            }
            match std::fs::create_dir(folder) {
                Ok(()) => {
                    note(&format!(
                        "note: created the folder {} for the traces",
                        folder.display()
                    ));
                    created.push(folder.clone());
                }
                Err(e) => {
                    Created(created).remove_if_empty();
                    return Err(Failure {
                        code: 1,
                        message: format!("cannot create the folder {}: {e}", folder.display()),
                    });
                }
            }
        }
        Ok(Created(created))
    }
}
