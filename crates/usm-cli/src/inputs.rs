//! The files a command reads, so that nothing it writes replaces one of them (through symbolic
//! links too): every command that writes checks its outputs against [`Inputs`] before it writes
//! anything, and refuses a clash as bad input (exit status 2).

use std::os::unix::fs::MetadataExt;
use std::path::{Path, PathBuf};

use usm_scenario::Scenario;

/// The same file, as far as can be told before one of them exists: the same file on the disk,
/// or the same absolute path once symbolic links are followed (an output is written through its
/// links).
pub fn same_file(a: &Path, b: &Path) -> bool {
    if let (Ok(ma), Ok(mb)) = (std::fs::metadata(a), std::fs::metadata(b))
        && ma.dev() == mb.dev()
        && ma.ino() == mb.ino()
    {
        return true;
    }
    let (a, b) = (usm_sim::trace::final_path(a), usm_sim::trace::final_path(b));
    match (std::path::absolute(&a), std::path::absolute(&b)) {
        (Ok(a), Ok(b)) => a == b,
        _ => a == b,
    }
}

/// Whether `a` and `b` name the same place: the same existing file or folder, or the same
/// absolute path once `.` components are dropped (for names that do not exist yet).
pub fn same_path(a: &Path, b: &Path) -> bool {
    let absolute = |p: &Path| {
        std::path::absolute(p)
            .map(|p| p.components().collect::<PathBuf>())
            .ok()
    };
    same_file(a, b) || matches!((absolute(a), absolute(b)), (Some(x), Some(y)) if x == y)
}

/// One file a command reads.
#[derive(Debug, Clone)]
pub struct Input {
    /// What it is, in words: "the scenario file", "the scenario's CSV reference
    /// (`reference.path`)", "the trace", "the shard file".
    pub what: String,
    /// Its path, as the command reads it.
    pub path: PathBuf,
}

/// The files a command reads.
#[derive(Debug, Clone, Default)]
pub struct Inputs(Vec<Input>);

impl Inputs {
    /// No input yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// A scenario file and the files it names: its CSV reference (`[reference] path`, relative
    /// to the scenario's folder `base_dir`, as the plan reads it).
    pub fn scenario(file: &Path, scenario: &Scenario, base_dir: &Path) -> Self {
        let mut inputs = Self::new().with("the scenario file", file);
        if let Some(reference) = scenario.reference_file(base_dir) {
            inputs.push(
                "the scenario's CSV reference (`reference.path`)",
                &reference,
            );
        }
        inputs
    }

    /// These inputs and `path`, which is `what`.
    pub fn with(mut self, what: &str, path: &Path) -> Self {
        self.push(what, path);
        self
    }

    /// Adds `path`, which is `what`.
    pub fn push(&mut self, what: &str, path: &Path) {
        self.0.push(Input {
            what: what.to_owned(),
            path: path.to_owned(),
        });
    }

    /// The input that a file written at `output` would replace, if any.
    pub fn replaced_by(&self, output: &Path) -> Option<&Input> {
        self.0.iter().find(|input| same_file(output, &input.path))
    }

    /// Refuses `output`, given to `flag` (e.g. "sweep --csv"), when it would replace one of the
    /// inputs: the message says which, and what to do.
    pub fn check(&self, flag: &str, output: &Path) -> Result<(), String> {
        match self.replaced_by(output) {
            Some(input) => Err(format!(
                "{flag} {}: it would overwrite {}, {}; give the output another name",
                output.display(),
                input.path.display(),
                input.what,
            )),
            None => Ok(()),
        }
    }
}
