//! The CSV trace: the columns of [`StepRecord`], `w` as `w0, w1, ...`; a value missing at a
//! sample is an empty cell.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use serde_json::ser::{CompactFormatter, Formatter};

use super::error::TraceError;
use super::pending::PendingFile;
use super::record::{STEP_FIELDS, StepRecord};

/// A CSV trace being written: the columns of [`StepRecord`] that the run has, `w` as
/// `w0, w1, ...`, one row per kept sample. Numbers are written as the MCAP trace's JSON writes
/// them (the shortest decimal that reads back to the same `f64`), so the two agree to the bit.
///
/// The file is written under a temporary name and renamed when complete; to [`STDOUT`] it is
/// streamed as it is written, with no file.
pub struct CsvTrace {
    out: BufWriter<Sink>,
    /// The temporary file; `None` when the CSV goes to stdout.
    pending: Option<PendingFile>,
    columns: Option<Columns>,
}

/// The path that stands for stdout as a CSV trace's path: `-`. (A file named `-` is `./-`.)
pub const STDOUT: &str = "-";

/// Where a CSV trace's bytes go.
enum Sink {
    /// The temporary file.
    File(File),
    /// Stdout.
    Stdout(std::io::Stdout),
}

impl Write for Sink {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        match self {
            Sink::File(f) => f.write(buf),
            Sink::Stdout(s) => s.write(buf),
        }
    }

    fn flush(&mut self) -> std::io::Result<()> {
        match self {
            Sink::File(f) => f.flush(),
            Sink::Stdout(s) => s.flush(),
        }
    }
}

/// Where a CSV trace's errors point.
fn io_error(pending: Option<&PendingFile>, source: std::io::Error) -> TraceError {
    match pending {
        Some(p) => p.io_error(source),
        None => TraceError::Io {
            path: PathBuf::from("stdout"),
            source,
        },
    }
}

/// Which optional columns a CSV trace has, fixed by its first row.
#[derive(Clone, Copy, Debug)]
struct Columns {
    v_est: bool,
    sigma1: bool,
    theta: bool,
    km: bool,
    w: Option<usize>,
    f_nn: bool,
    lambda_min: bool,
    gate: bool,
    zeta: bool,
    model_errors: bool,
    u_model: bool,
    rejected: bool,
}

impl Columns {
    fn of(record: &StepRecord) -> Self {
        Self {
            v_est: !record.v_est.is_absent(),
            sigma1: !record.sigma1.is_absent(),
            theta: !record.theta.is_absent(),
            km: record.km.is_some(),
            w: record.w.map(|w| w.as_slice().len()),
            f_nn: !record.f_nn.is_absent(),
            lambda_min: !record.lambda_min.is_absent(),
            gate: !record.gate.is_absent(),
            zeta: !record.zeta.is_absent(),
            model_errors: !(record.da1.is_absent()
                && record.da0.is_absent()
                && record.db0.is_absent()),
            u_model: !record.u_model.is_absent(),
            rejected: !record.rejected.is_absent(),
        }
    }

    fn header(&self) -> String {
        let mut names: Vec<String> = Vec::new();
        for name in STEP_FIELDS {
            let present = match name {
                "v_est" => self.v_est,
                "sigma1" => self.sigma1,
                "theta" => self.theta,
                "km" => self.km,
                "f_nn" => self.f_nn,
                "lambda_min" => self.lambda_min,
                "gate" => self.gate,
                "zeta" => self.zeta,
                "da1" | "da0" | "db0" => self.model_errors,
                "u_model" => self.u_model,
                "rejected" => self.rejected,
                "w" => {
                    for i in 0..self.w.unwrap_or(0) {
                        names.push(format!("w{i}"));
                    }
                    false
                }
                _ => true,
            };
            if present {
                names.push(name.to_owned());
            }
        }
        names.join(",")
    }
}

impl CsvTrace {
    /// Starts the CSV trace at `path`, or on stdout when `path` is [`STDOUT`] (`-`). An existing
    /// `path` that is not a regular file is refused (see [`super::final_path`] for links).
    pub fn create(path: &Path) -> Result<Self, TraceError> {
        let (out, pending) = if path == Path::new(STDOUT) {
            (Sink::Stdout(std::io::stdout()), None)
        } else {
            let (pending, file) = PendingFile::create(path)?;
            (Sink::File(file), Some(pending))
        };
        Ok(Self {
            out: BufWriter::with_capacity(1 << 16, out),
            pending,
            columns: None,
        })
    }

    /// Appends one sample. The first sample fixes the columns.
    pub fn write_step(&mut self, record: &StepRecord) -> Result<(), TraceError> {
        let columns = match self.columns {
            Some(c) => c,
            None => {
                let c = Columns::of(record);
                writeln!(self.out, "{}", c.header())
                    .map_err(|e| io_error(self.pending.as_ref(), e))?;
                self.columns = Some(c);
                c
            }
        };
        let r = record;
        let mut row = Row {
            out: &mut self.out,
            first: true,
        };
        let result = (|| {
            for x in [r.t, r.x_ref, r.v_ref, r.a_ref, r.x, r.v] {
                row.number(x)?;
            }
            // No measurement: an empty cell (a NaN measurement is `NaN`).
            row.value(r.x_meas)?;
            if columns.v_est {
                row.value(r.v_est.value())?;
            }
            for x in [r.e, r.u, r.u_cmd, r.friction, r.disturbance] {
                row.number(x)?;
            }
            for (present, x) in [
                (columns.sigma1, r.sigma1.value()),
                (columns.theta, r.theta.value()),
                (columns.km, r.km),
            ] {
                if present {
                    row.value(x)?;
                }
            }
            if let Some(n) = columns.w {
                let w = r.w.as_ref().map_or(&[][..], |w| w.as_slice());
                for i in 0..n {
                    row.value(w.get(i).copied())?;
                }
            }
            for (present, x) in [
                (columns.f_nn, r.f_nn),
                (columns.lambda_min, r.lambda_min),
                (columns.gate, r.gate),
                (columns.zeta, r.zeta),
                (columns.model_errors, r.da1),
                (columns.model_errors, r.da0),
                (columns.model_errors, r.db0),
                (columns.u_model, r.u_model),
                (columns.rejected, r.rejected),
            ] {
                if present {
                    row.value(x.value())?;
                }
            }
            writeln!(row.out, ",{}", r.faults.0)
        })();
        result.map_err(|e| io_error(self.pending.as_ref(), e))
    }

    /// Flushes the file and moves it to its final name, which it returns ([`STDOUT`] for
    /// stdout).
    pub fn finish(self) -> Result<PathBuf, TraceError> {
        match self.complete()? {
            Some(pending) => pending.commit(),
            None => Ok(PathBuf::from(STDOUT)),
        }
    }

    /// As [`CsvTrace::finish`], but leaves the complete file under its temporary name, synced
    /// to the disk; `None` for stdout, flushed.
    pub(super) fn complete(self) -> Result<Option<PendingFile>, TraceError> {
        let CsvTrace { out, pending, .. } = self;
        let sink = out
            .into_inner()
            .map_err(|e| io_error(pending.as_ref(), e.into_error()))?;
        match (sink, &pending) {
            (Sink::File(file), Some(p)) => file.sync_all().map_err(|e| p.io_error(e))?,
            (mut sink, p) => sink.flush().map_err(|e| io_error(p.as_ref(), e))?,
        }
        Ok(pending)
    }
}

/// One CSV row being written.
struct Row<'a> {
    out: &'a mut BufWriter<Sink>,
    first: bool,
}

impl Row<'_> {
    /// Appends a number, or an empty cell for a value missing at this sample.
    fn value(&mut self, x: Option<f64>) -> std::io::Result<()> {
        match x {
            Some(x) => self.number(x),
            None => {
                if !self.first {
                    self.out.write_all(b",")?;
                }
                self.first = false;
                Ok(())
            }
        }
    }

    /// Appends a number: finite ones as serde_json writes them (shortest round trip), others as
    /// `NaN`, `inf`, `-inf`.
    fn number(&mut self, x: f64) -> std::io::Result<()> {
        if !self.first {
            self.out.write_all(b",")?;
        }
        self.first = false;
        if x.is_finite() {
            CompactFormatter.write_f64(self.out, x)
        } else {
            write!(self.out, "{x}")
        }
    }
}
