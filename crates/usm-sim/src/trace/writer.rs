//! The trace writer: a run's records are written on a thread of their own, beside the
//! simulation.
//!
//! The work is split so that both threads carry about the same load: the simulation's thread
//! encodes each record as its JSON message (float formatting is a third of a trace's cost) and
//! hands over batches through a bounded channel (memory stays constant however long the run);
//! the writer thread compresses and writes them, in order, and writes the CSV. The files are the
//! same bytes as if they were written in line: one thread writes each file, in sample order.

use std::path::{Path, PathBuf};
use std::sync::mpsc::{self, Receiver, Sender, SyncSender};
use std::thread::JoinHandle;

use super::csv_file::{CsvTrace, STDOUT};
use super::mcap_file::McapTrace;
use super::pending::{PendingFile, commit_all};
use usm_scenario::trace_settings::McapOptions;

use super::error::TraceError;
use super::mcap_file::encode_step;
use super::record::StepRecord;
use crate::metrics::Metrics;

/// Records per batch handed to the writer thread.
const BATCH: usize = 512;
/// Batches in flight (in the channel) before the simulation waits for the writer.
const IN_FLIGHT: usize = 4;

/// Records handed over together: for the MCAP file, each record's time stamp and JSON message;
/// for the CSV, the records themselves (only when there is one).
#[derive(Default)]
struct Batch {
    /// Each record's time stamp (simulated ns).
    times: Vec<u64>,
    /// The records' JSON messages back to back, when there is an MCAP file.
    json: Vec<u8>,
    /// Where each message ends in `json`.
    ends: Vec<usize>,
    /// The records, when there is a CSV file.
    records: Vec<StepRecord>,
}

impl Batch {
    fn with_capacity(records: usize, sinks: Kept) -> Self {
        // A message is about 500 bytes (18 numbers of up to 24 characters, and their names).
        let messages = if sinks.json { records } else { 0 };
        Self {
            times: Vec::with_capacity(records),
            json: Vec::with_capacity(messages * 640),
            ends: Vec::with_capacity(messages),
            records: Vec::with_capacity(if sinks.records { records } else { 0 }),
        }
    }

    fn len(&self) -> usize {
        self.times.len()
    }

    fn clear(&mut self) {
        self.times.clear();
        self.json.clear();
        self.ends.clear();
        self.records.clear();
    }
}

/// What a batch keeps of each record: its JSON (for an MCAP file), the record (for a CSV file).
#[derive(Clone, Copy, Debug)]
struct Kept {
    json: bool,
    records: bool,
}

enum Message {
    Records(Batch),
    Finish { time_ns: u64, metrics: Box<Metrics> },
}

/// The files a finished trace wrote.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Written {
    /// The MCAP file, if one was asked for.
    pub mcap: Option<PathBuf>,
    /// The CSV file, if one was asked for; [`STDOUT`] (`-`) when it went to stdout.
    pub csv: Option<PathBuf>,
}

/// The open trace files, owned by the writer thread.
struct Sinks {
    mcap: Option<McapTrace>,
    csv: Option<CsvTrace>,
}

impl Sinks {
    fn write(&mut self, batch: &Batch) -> Result<(), TraceError> {
        if let Some(mcap) = self.mcap.as_mut() {
            let mut start = 0;
            for (&time_ns, &end) in batch.times.iter().zip(&batch.ends) {
                mcap.write_encoded_step(time_ns, &batch.json[start..end])?;
                start = end;
            }
        }
        if let Some(csv) = self.csv.as_mut() {
            for record in &batch.records {
                csv.write_step(record)?;
            }
        }
        Ok(())
    }

    fn complete(self, time_ns: u64, metrics: &Metrics) -> Result<CompletedTrace, TraceError> {
        // Both are complete before either is renamed into place: an error in writing either
        // leaves neither; then both are renamed together, all or nothing (`commit_all`). A CSV
        // on stdout has been written out by then, whatever happens to the MCAP file.
        let mcap = self
            .mcap
            .map(|m| m.complete(time_ns, metrics))
            .transpose()?;
        let has_mcap = mcap.is_some();
        // `None`: no CSV; `Some(None)`: the CSV went to stdout; `Some(Some(_))`: to a file.
        let csv = self.csv.map(CsvTrace::complete).transpose()?;
        let csv_on_stdout = matches!(csv, Some(None));
        let csv_file = matches!(csv, Some(Some(_)));
        Ok(CompletedTrace {
            files: mcap.into_iter().chain(csv.flatten()).collect(),
            has_mcap,
            csv_file,
            csv_on_stdout,
        })
    }
}

/// A trace whose files are complete under their temporary names, not yet under their final
/// ones ([`TraceWriter::complete`]): [`CompletedTrace::commit`] or [`commit_together`] renames
/// them into place; dropped, it removes them, and nothing appears under the final names.
#[derive(Debug)]
pub struct CompletedTrace {
    /// The MCAP file (if any), then the CSV file (if any, and not on stdout).
    files: Vec<PendingFile>,
    has_mcap: bool,
    /// A CSV file among `files`.
    csv_file: bool,
    csv_on_stdout: bool,
}

impl CompletedTrace {
    /// Renames the files into place, all or nothing as far as the filesystem allows (see
    /// [`TraceWriter::finish`]).
    pub fn commit(self) -> Result<Written, TraceError> {
        let mut written = commit_together(vec![self])?;
        Ok(written.pop().unwrap_or_default())
    }
}

/// Renames the files of several traces into place together (a comparison's set of traces):
/// every final name is checked before the first rename, and when a rename fails, the files
/// already renamed that were new are removed again, so that the set appears whole or not at
/// all, as far as the filesystem allows (a file that replaced an existing one cannot be
/// restored). Returns what each trace wrote, in order.
pub fn commit_together(traces: Vec<CompletedTrace>) -> Result<Vec<Written>, TraceError> {
    let shapes: Vec<(bool, bool, bool)> = traces
        .iter()
        .map(|t| (t.has_mcap, t.csv_file, t.csv_on_stdout))
        .collect();
    let files: Vec<PendingFile> = traces.into_iter().flat_map(|t| t.files).collect();
    let mut paths = commit_all(files)?.into_iter();
    Ok(shapes
        .into_iter()
        .map(|(has_mcap, csv_file, csv_on_stdout)| {
            let mcap = if has_mcap { paths.next() } else { None };
            let csv = if csv_on_stdout {
                Some(PathBuf::from(STDOUT))
            } else if csv_file {
                paths.next()
            } else {
                None
            };
            Written { mcap, csv }
        })
        .collect())
}

/// A run's trace files being written by a thread of their own.
///
/// [`TraceWriter::push`] queues a record; [`TraceWriter::finish`] writes the metrics, completes
/// both files and then renames them into place together: every final name is checked first,
/// and if the second rename fails, the first file is removed again unless it replaced an
/// existing file (which cannot be restored). Dropped before `finish` (a failed or interrupted
/// run), it stops the thread and waits for it, and the temporary files are removed: nothing
/// appears under the final names. A CSV to stdout ([`STDOUT`]) is streamed as it is written,
/// and what was written of it cannot be taken back.
pub struct TraceWriter {
    sender: Option<SyncSender<Message>>,
    recycled: Receiver<Batch>,
    batch: Batch,
    /// What a batch keeps of each record.
    kept: Kept,
    /// The files, as errors name them.
    files: String,
    thread: Option<JoinHandle<Result<CompletedTrace, TraceError>>>,
}

impl TraceWriter {
    /// Creates the files (so that an unwritable path, or one that is not a regular file, is an
    /// error before anything is simulated) and starts the writer thread; `None` when neither
    /// file is asked for. A `csv` of [`STDOUT`] (`-`) writes the CSV to stdout.
    pub fn start(
        mcap: Option<&Path>,
        csv: Option<&Path>,
        scenario_json: &str,
        options: &McapOptions,
    ) -> Result<Option<Self>, TraceError> {
        if mcap.is_none() && csv.is_none() {
            return Ok(None);
        }
        let sinks = Sinks {
            mcap: mcap
                .map(|path| McapTrace::create(path, scenario_json, options))
                .transpose()?,
            csv: csv.map(CsvTrace::create).transpose()?,
        };
        let kept = Kept {
            json: sinks.mcap.is_some(),
            records: sinks.csv.is_some(),
        };
        let files = mcap
            .into_iter()
            .chain(csv)
            .map(|p| p.display().to_string())
            .collect::<Vec<_>>()
            .join(" and ");
        let (sender, messages) = mpsc::sync_channel(IN_FLIGHT);
        let (recycle, recycled) = mpsc::channel();
        let thread = std::thread::Builder::new()
            .name("trace-writer".to_owned())
            .spawn(move || serve(sinks, &messages, &recycle))
            .map_err(TraceError::Thread)?;
        Ok(Some(Self {
            sender: Some(sender),
            recycled,
            batch: Batch::with_capacity(BATCH, kept),
            kept,
            files,
            thread: Some(thread),
        }))
    }

    /// Queues one record stamped `time_ns` (simulated ns). An error is the writer's: the trace
    /// cannot be completed.
    pub fn push(&mut self, time_ns: u64, record: StepRecord) -> Result<(), TraceError> {
        let batch = &mut self.batch;
        batch.times.push(time_ns);
        if self.kept.json {
            encode_step(&record, &mut batch.json)?;
            batch.ends.push(batch.json.len());
        }
        if self.kept.records {
            batch.records.push(record);
        }
        if batch.len() == BATCH {
            self.hand_over()?;
        }
        Ok(())
    }

    /// Sends the current batch to the writer thread and starts a new one (a recycled one when
    /// the thread has given one back).
    fn hand_over(&mut self) -> Result<(), TraceError> {
        let next = self
            .recycled
            .try_recv()
            .unwrap_or_else(|_| Batch::with_capacity(BATCH, self.kept));
        let full = std::mem::replace(&mut self.batch, next);
        self.send(Message::Records(full))
    }

    fn send(&mut self, message: Message) -> Result<(), TraceError> {
        let sent = match &self.sender {
            Some(sender) => sender.send(message).is_ok(),
            None => false,
        };
        if sent {
            Ok(())
        } else {
            // The thread has stopped: it failed, and says why.
            Err(self.stop().err().unwrap_or_else(|| self.stopped()))
        }
    }

    /// Closes the channel and waits for the thread's result.
    fn stop(&mut self) -> Result<CompletedTrace, TraceError> {
        self.sender = None;
        match self.thread.take().map(JoinHandle::join) {
            Some(Ok(result)) => result,
            Some(Err(_)) | None => Err(self.stopped()),
        }
    }

    fn stopped(&self) -> TraceError {
        TraceError::WriterStopped {
            files: self.files.clone(),
        }
    }

    /// Writes the metrics message (stamped `time_ns`), completes the files and moves them to
    /// their final names.
    pub fn finish(self, time_ns: u64, metrics: &Metrics) -> Result<Written, TraceError> {
        self.complete(time_ns, metrics)?.commit()
    }

    /// Writes the metrics message (stamped `time_ns`) and completes the files, leaving them
    /// under their temporary names until the [`CompletedTrace`] is committed.
    pub fn complete(
        mut self,
        time_ns: u64,
        metrics: &Metrics,
    ) -> Result<CompletedTrace, TraceError> {
        if self.batch.len() > 0 {
            self.hand_over()?;
        }
        self.send(Message::Finish {
            time_ns,
            metrics: Box::new(metrics.clone()),
        })?;
        self.stop()
    }
}

impl Drop for TraceWriter {
    fn drop(&mut self) {
        // Unfinished: the thread sees the channel close, drops the files (removing them) and
        // ends; wait for it so that nothing is left behind when the process exits.
        let _ = self.stop();
    }
}

/// The writer thread: writes every batch in order until told to finish. The channel closing
/// without a `Finish` means the run was abandoned: the files are dropped, which removes them.
fn serve(
    mut sinks: Sinks,
    messages: &Receiver<Message>,
    recycle: &Sender<Batch>,
) -> Result<CompletedTrace, TraceError> {
    for message in messages {
        match message {
            Message::Records(mut batch) => {
                sinks.write(&batch)?;
                batch.clear();
                // The simulation may have finished already: then nobody wants it back.
                let _ = recycle.send(batch);
            }
            Message::Finish { time_ns, metrics } => return sinks.complete(time_ns, &metrics),
        }
    }
    // Nobody reads this: the run that dropped the channel has its own error.
    Err(TraceError::WriterStopped {
        files: String::new(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metrics::MetricsAccumulator;

    /// The CSV's final name turned into a folder during the run: `finish` fails, naming it, and
    /// the MCAP file does not appear either (all or nothing).
    #[test]
    fn a_trace_whose_second_file_cannot_be_committed_leaves_neither() {
        let dir = tempfile::tempdir().expect("temp dir");
        let (mcap, csv) = (dir.path().join("a.mcap"), dir.path().join("a.csv"));
        let mut writer = TraceWriter::start(Some(&mcap), Some(&csv), "{}", &McapOptions::default())
            .expect("starts")
            .expect("two files");
        for k in 0..100 {
            writer
                .push(k as u64, crate::trace::record::example(k, &[1.0]))
                .expect("queued");
        }
        std::fs::create_dir(&csv).expect("mkdir");
        let metrics = MetricsAccumulator::new(1e-3, 0.0).finish(None, None);
        let err = writer.finish(100, &metrics).expect_err("cannot commit");
        assert!(err.to_string().contains("a.csv"), "{err}");
        assert!(!mcap.exists(), "the MCAP file is not left alone");
        let left: Vec<_> = std::fs::read_dir(dir.path())
            .expect("dir")
            .map(|e| e.expect("entry").file_name())
            .collect();
        assert_eq!(left, ["a.csv"], "only the folder");
    }

    /// Two traces committed together, the second's CSV name turned into a folder during the
    /// run: neither trace appears (the set is all or nothing); and a completed trace dropped
    /// without a commit leaves nothing either.
    #[test]
    fn traces_committed_together_appear_together_or_not_at_all() {
        let dir = tempfile::tempdir().expect("temp dir");
        let path = |name: &str| dir.path().join(name);
        let metrics = MetricsAccumulator::new(1e-3, 0.0).finish(None, None);
        let trace = |mcap: &str, csv: &str| {
            let mut writer = TraceWriter::start(
                Some(&path(mcap)),
                Some(&path(csv)),
                "{}",
                &McapOptions::default(),
            )
            .expect("starts")
            .expect("two files");
            for k in 0..10 {
                writer
                    .push(k as u64, crate::trace::record::example(k, &[1.0]))
                    .expect("queued");
            }
            writer.complete(10, &metrics).expect("complete")
        };
        let (a, b) = (trace("a.mcap", "a.csv"), trace("b.mcap", "b.csv"));
        assert_eq!(
            std::fs::read_dir(dir.path()).expect("dir").count(),
            4,
            "temporary"
        );
        std::fs::create_dir(path("b.csv")).expect("mkdir");
        let err = commit_together(vec![a, b]).expect_err("cannot commit b.csv");
        assert!(err.to_string().contains("b.csv"), "{err}");
        let left: Vec<_> = std::fs::read_dir(dir.path())
            .expect("dir")
            .map(|e| e.expect("entry").file_name())
            .collect();
        assert_eq!(left, ["b.csv"], "only the folder");

        std::fs::remove_dir(path("b.csv")).expect("rmdir");
        drop(trace("c.mcap", "c.csv"));
        assert_eq!(std::fs::read_dir(dir.path()).expect("dir").count(), 0);
        let written = commit_together(vec![trace("a.mcap", "a.csv"), trace("b.mcap", "b.csv")])
            .expect("commits");
        assert_eq!(written[1].mcap.as_deref(), Some(path("b.mcap").as_path()));
        assert_eq!(written[1].csv.as_deref(), Some(path("b.csv").as_path()));
        assert_eq!(std::fs::read_dir(dir.path()).expect("dir").count(), 4);
    }
}
