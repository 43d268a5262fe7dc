//! The figures a command writes: a folder checked before anything runs ([`PlotDir`], for
//! `plot -o`, `run --plot` and `compare --plot`), and one figure file (`fit --plot`).

use std::path::{Path, PathBuf};

use usm_sim::runner::RunOutcome;
use usm_sim::trace::FolderProblem;
use usm_sim::trace::read::{ReadTraceError, TraceFile, read_trace};

use crate::inputs::Inputs;
use crate::output::{Failure, note};
use crate::render::{self, ImageFormat, PlotError};
use crate::signals::Signals;

/// A signal caught while the trace was read (for a large trace, most of the time a plot
/// takes): nothing is drawn, and the program exits with the signal's status.
fn stopped(signals: &Signals) -> Result<(), Failure> {
    if signals.stopped() {
        return Err(Failure {
            code: signals.status(),
            message: "interrupted before the figures were drawn: none was written".to_owned(),
        });
    }
    Ok(())
}

pub(super) fn plot_failure(err: PlotError) -> Failure {
    Failure {
        code: if err.is_usage() { 2 } else { 1 },
        message: err.to_string(),
    }
}

pub(super) fn read_failure(err: ReadTraceError) -> Failure {
    Failure {
        // A file that cannot be read is an I/O failure; one that is no trace, bad input.
        code: if matches!(err, ReadTraceError::Io { .. }) {
            1
        } else {
            2
        },
        message: err.to_string(),
    }
}

/// Checks a figure file given to `flag` (e.g. "fit --plot") before anything is computed: its
/// format and folder, and that it overwrites none of `inputs`.
pub(super) fn check_figure_path(path: &Path, inputs: &Inputs) -> Result<(), Failure> {
    render::files::check_target(path).map_err(plot_failure)?;
    render::files::check_inputs(&[path.to_owned()], inputs).map_err(plot_failure)
}

/// Writes one figure, whole or not at all; returns the path written.
pub(super) fn write_figure(path: &Path, chart: &render::Chart) -> Result<PathBuf, Failure> {
    render::write_chart(path, chart).map_err(plot_failure)
}

/// A folder for figures, checked before anything runs: an existing folder, or a new name in
/// an existing one (created when the figures are written, and removed again if none is).
pub(super) struct PlotDir {
    dir: PathBuf,
    format: ImageFormat,
    /// Where traces go that a run writes only to plot them.
    temp: Option<tempfile::TempDir>,
}

impl PlotDir {
    /// Checks `dir`, given to `flag` (e.g. "run --plot").
    pub(super) fn new(dir: &Path, flag: &str, format: ImageFormat) -> Result<Self, Failure> {
        match usm_sim::trace::output_folder(dir) {
            Ok(_) => {}
            Err(FolderProblem::NotAFolder) => {
                return Err(Failure {
                    code: 1,
                    message: format!(
                        "{flag} {}: it is not a folder; the figures are written into a folder \
                         (an existing one, or a new one in an existing folder)",
                        dir.display()
                    ),
                });
            }
            Err(FolderProblem::NoParent(parent)) => {
                return Err(Failure {
                    code: 1,
                    message: format!(
                        "{flag} {}: neither it nor the folder {} it would be created in \
                         exists; create that first, or give an existing folder",
                        dir.display(),
                        parent.display()
                    ),
                });
            }
        }
        Ok(Self {
            dir: dir.to_owned(),
            format,
            temp: None,
        })
    }

    /// Refuses figures that would overwrite one of `inputs`, before anything runs.
    pub(super) fn check(&self, figures: &[PathBuf], inputs: &Inputs) -> Result<(), Failure> {
        render::files::check_inputs(figures, inputs).map_err(plot_failure)
    }

    /// The figure files of a trace with the file stem `stem`.
    pub(super) fn trace_paths(&self, stem: &str) -> Vec<PathBuf> {
        render::trace_figure_paths(&self.dir, stem, self.format)
    }

    /// The figure files of a comparison named `stem`.
    pub(super) fn comparison_paths(&self, stem: &str) -> Vec<PathBuf> {
        render::comparison_paths(&self.dir, stem, self.format)
    }

    /// An MCAP trace for a run that writes none (`mcap` is `None`): a file `name` in a
    /// temporary folder, read back for the figures and removed at the end.
    pub(super) fn trace_target(
        &mut self,
        mcap: &mut Option<PathBuf>,
        name: &str,
    ) -> Result<(), Failure> {
        if mcap.is_some() {
            return Ok(());
        }
        if self.temp.is_none() {
            self.temp = Some(tempfile::tempdir().map_err(|e| Failure {
                code: 1,
                message: format!("cannot create a temporary folder for the plotted trace: {e}"),
            })?);
        }
        if let Some(temp) = &self.temp {
            *mcap = Some(temp.path().join(name));
        }
        Ok(())
    }

    /// Reads the trace of a finished run back, and forgets it in `outcome` if it was only
    /// written to be plotted.
    fn read(&self, outcome: &mut RunOutcome) -> Result<TraceFile, Failure> {
        let Some(path) = outcome.mcap.clone() else {
            return Err(Failure {
                code: 1,
                message: format!("{}: the run wrote no trace to plot", outcome.kind),
            });
        };
        if let Some(temp) = &self.temp
            && path.starts_with(temp.path())
        {
            outcome.mcap = None;
        }
        read_trace(&path).map_err(read_failure)
    }

    /// Creates the folder if it is new.
    fn create(&self) -> Result<bool, Failure> {
        if self.dir.is_dir() {
            return Ok(false);
        }
        std::fs::create_dir(&self.dir).map_err(|e| Failure {
            code: 1,
            message: format!("cannot create the folder {}: {e}", self.dir.display()),
        })?;
        Ok(true)
    }

    /// Writes with `write` into the folder, created if new (and said so once the figures are
    /// written) and removed again if `write` fails.
    pub(super) fn write<T>(
        &self,
        signals: &Signals,
        write: impl FnOnce() -> Result<T, PlotError>,
    ) -> Result<T, Failure> {
        stopped(signals)?;
        let created = self.create()?;
        let written = write().map_err(|e| {
            if created {
                let _ = std::fs::remove_dir(&self.dir);
            }
            plot_failure(e)
        })?;
        if created {
            note(&format!(
                "note: created the folder {} for the figures",
                self.dir.display()
            ));
        }
        Ok(written)
    }

    /// The figures of a run (`run --plot`), their files named on stderr.
    pub(super) fn after_run(
        &self,
        outcome: &mut RunOutcome,
        stem: &str,
        signals: &Signals,
    ) -> Result<(), Failure> {
        let trace = self.read(outcome)?;
        let plots = self.write(signals, || {
            render::write_trace_figures(
                &trace,
                &self.dir,
                stem,
                self.format,
                render::DEFAULT_SIZE,
                &[],
                &Inputs::new(),
            )
        })?;
        note(plots.report().trim_end());
        Ok(())
    }

    /// The figures of a comparison (`compare --plot`), their files named on stderr.
    pub(super) fn after_compare(
        &self,
        outcomes: &mut [RunOutcome],
        stem: &str,
        signals: &Signals,
    ) -> Result<(), Failure> {
        let traces = outcomes
            .iter_mut()
            .map(|o| self.read(o))
            .collect::<Result<Vec<_>, _>>()?;
        let written = self.write(signals, || {
            render::write_comparison(
                &traces,
                &self.dir,
                stem,
                self.format,
                render::DEFAULT_SIZE,
                &Inputs::new(),
            )
        })?;
        for path in written {
            note(&format!("plot: {}", path.display()));
        }
        Ok(())
    }
}
