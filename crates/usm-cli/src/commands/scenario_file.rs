//! The scenario file a command is given: read (at most `MAX_SCENARIO_BYTES`), parsed with its
//! `--set` overrides, its name defaulting to the file's stem.

use std::path::{Path, PathBuf};

use usm_scenario::Scenario;
use usm_scenario::parse::{self, Format, Override, Source};

use crate::inputs::Inputs;
use crate::output::{Failure, note};
use crate::signals::Signals;

/// A scenario read from its file, and where it came from.
pub struct ScenarioFile {
    /// The scenario, its name defaulting to the file's stem.
    pub scenario: Scenario,
    /// Where its keys are in the file.
    pub source: Source,
    /// The file, as given.
    pub file: PathBuf,
    /// The file's stem: the name of what a command writes for it.
    pub stem: String,
    /// The file's folder, where a relative CSV reference path starts.
    pub base_dir: PathBuf,
}

impl ScenarioFile {
    /// Reads and parses `path` with `set`; stops if a signal came meanwhile.
    pub fn read(path: &Path, set: &[Override], signals: &Signals) -> Result<Self, Failure> {
        let owned = path.to_owned();
        let read = signals.wait_for(
            &format!("reading the scenario {}", path.display()),
            move || parse::read_scenario_file(&owned),
        )?;
        let bytes = read.map_err(|e| Failure {
            // too large: a bad scenario (2); unreadable: an I/O failure (1)
            code: if matches!(e, parse::ReadError::TooLarge) {
                2
            } else {
                1
            },
            message: format!("cannot read the scenario {}: {e}", path.display()),
        })?;
        let format = Format::from_path(path);
        if let Some(key) = parse::added_by_override(&bytes, format, set) {
            note(&format!(
                "note: --set {key}: {} has no [controller.ismc-nn.composite] table, so this adds \
                 one and turns the composite law on, every other key of it at its recommended \
                 value",
                path.display()
            ));
        }
        let parsed = parse::parse(&bytes, format, set).map_err(|e| Failure::scenario(e, path))?;
        let stem = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "scenario".to_owned());
        let mut scenario = parsed.scenario;
        // Only the name here: the plan resolves the other defaults for the controller that
        // runs (those depending on its sample time differ between controllers).
        if scenario.name.is_empty() {
            scenario.name.clone_from(&stem);
        }
        signals.check()?;
        Ok(Self {
            scenario,
            source: parsed.source,
            file: path.to_owned(),
            stem,
            base_dir: path.parent().map(Path::to_owned).unwrap_or_default(),
        })
    }

    /// A scenario error, located in this file.
    pub fn failure(&self, err: usm_scenario::parse::ScenarioError) -> Failure {
        Failure::scenario(err, &self.file)
    }

    /// The files this scenario makes a command read: the file itself and its CSV reference.
    pub fn inputs(&self) -> Inputs {
        Inputs::scenario(&self.file, &self.scenario, &self.base_dir)
    }

    /// The controllers the scenario has settings for, its own kind first.
    pub fn available(&self) -> Vec<usm_scenario::ControllerKind> {
        self.scenario.available()
    }
}
