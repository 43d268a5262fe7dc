//! Traces (DESIGN.md §5): one record per kept controller sample, streamed to MCAP and CSV files
//! as the run goes, so memory does not grow with the simulated duration.
//!
//! Each file is written under a temporary name beside its final one and renamed only once it is
//! complete, so a failed or interrupted run never leaves a half trace under the final name.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::metrics::Metrics;

/// The MCAP channel of the per-sample records.
pub const STEP_TOPIC: &str = "/usm/step";
/// The schema name of the per-sample records.
pub const STEP_SCHEMA: &str = "usm.Step";
/// The MCAP channel of the end-of-run metrics.
pub const METRICS_TOPIC: &str = "/usm/metrics";
/// The schema name of the end-of-run metrics.
pub const METRICS_SCHEMA: &str = "usm.Metrics";
/// The name of the metadata record that holds the fully resolved scenario.
pub const SCENARIO_METADATA: &str = "scenario";
/// The key, in that metadata record, of the scenario as JSON.
pub const SCENARIO_KEY: &str = "json";

/// One controller sample `k` of a trace: the state at `t_k` and the `u_k` applied on
/// `[t_k, t_k + Ts)`. Fields a controller does not have are `None` and omitted from the trace.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct StepRecord<'a> {
    /// Simulated time `t_k` (s).
    pub t: f64,
    /// Reference position `x_d` (mm).
    pub x_ref: f64,
    /// Reference velocity `x_d'` (mm/s).
    pub v_ref: f64,
    /// Reference acceleration `x_d''` (mm/s^2).
    pub a_ref: f64,
    /// True position `x` (mm).
    pub x: f64,
    /// True velocity `x'` (mm/s).
    pub v: f64,
    /// Measured position, after the sensor model (mm).
    pub x_meas: f64,
    /// The controller's velocity estimate (mm/s), when it estimates one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub v_est: Option<f64>,
    /// Tracking error `e = x - x_d` of eq. (7), on the true position (mm).
    pub e: f64,
    /// The control `u_k` applied to the plant on `[t_k, t_k + Ts)` (V), after the actuator.
    pub u: f64,
    /// The controller's command `u_k` (V), before the actuator (limits, dead zone, delay).
    pub u_cmd: f64,
    /// Friction force `F` at `t_k` (mm/s^2, as it enters eq. (1)).
    pub friction: f64,
    /// Disturbance `d(t_k)` (mm/s^2).
    pub disturbance: f64,
    /// Sliding variable `sigma1` of eq. (8) (mm).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sigma1: Option<f64>,
    /// Backstepping error `theta` (mm/s).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub theta: Option<f64>,
    /// Robust gain `km` (mm/s^2).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub km: Option<f64>,
    /// Network weights `W` (mm/s^2).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub w: Option<&'a [f64]>,
    /// Network output `F_NN = W.Phi` (mm/s^2).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub f_nn: Option<f64>,
}

/// The field names of [`StepRecord`], in order (`w` stands for the array).
pub const STEP_FIELDS: [&str; 18] = [
    "t",
    "x_ref",
    "v_ref",
    "a_ref",
    "x",
    "v",
    "x_meas",
    "v_est",
    "e",
    "u",
    "u_cmd",
    "friction",
    "disturbance",
    "sigma1",
    "theta",
    "km",
    "w",
    "f_nn",
];

/// The JSON Schema of `usm.Step`, with every field's unit in its description.
pub fn step_schema() -> serde_json::Value {
    let number = |d: &str| serde_json::json!({ "type": "number", "description": d });
    serde_json::json!({
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": STEP_SCHEMA,
        "description": "One controller sample: the state at t and the u applied on [t, t + Ts).",
        "type": "object",
        "properties": {
            "t": number("simulated time (s)"),
            "x_ref": number("reference position x_d (mm)"),
            "v_ref": number("reference velocity x_d' (mm/s)"),
            "a_ref": number("reference acceleration x_d'' (mm/s^2)"),
            "x": number("true position (mm)"),
            "v": number("true velocity (mm/s)"),
            "x_meas": number("measured position (mm)"),
            "v_est": number("controller's velocity estimate (mm/s)"),
            "e": number("tracking error x - x_d (mm)"),
            "u": number("control applied to the plant, after the actuator (V)"),
            "u_cmd": number("controller's command, before the actuator (V)"),
            "friction": number("friction force F (mm/s^2)"),
            "disturbance": number("disturbance d (mm/s^2)"),
            "sigma1": number("sliding variable sigma1, eq. (8) (mm)"),
            "theta": number("backstepping error theta (mm/s)"),
            "km": number("robust gain km (mm/s^2)"),
            "w": { "type": "array", "items": { "type": "number" },
                   "description": "network weights W (mm/s^2)" },
            "f_nn": number("network output W.Phi (mm/s^2)"),
        },
        "required": ["t", "x_ref", "v_ref", "a_ref", "x", "v", "x_meas", "e", "u", "u_cmd",
                     "friction", "disturbance"],
    })
}

/// The JSON Schema of `usm.Metrics`.
pub fn metrics_schema() -> serde_json::Value {
    let number = |d: &str| serde_json::json!({ "type": "number", "description": d });
    serde_json::json!({
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": METRICS_SCHEMA,
        "description": "Scores of a run over its controller samples (DESIGN.md §5).",
        "type": "object",
        "properties": {
            "samples": { "type": "integer", "description": "controller samples scored" },
            "e_rms": number("RMS error (mm)"),
            "e_max": number("max |e| (mm)"),
            "e_ss": number("max |e| for t >= t_settle (mm)"),
            "iae": number("integral of |e| (mm s)"),
            "u_rms": number("RMS control (V)"),
            "u_max": number("max |u| (V)"),
            "u_tv": number("total variation of u per second (V/s)"),
            "sat_frac": number("fraction of samples with u limited"),
            "faults": { "type": "integer", "description": "samples with the controller's safe output" },
            "w": { "type": "array", "items": { "type": "number" },
                   "description": "final network weights (mm/s^2)" },
            "km": number("final robust gain (mm/s^2)"),
        },
        "required": ["samples", "e_rms", "e_max", "iae", "u_rms", "u_max", "u_tv", "sat_frac",
                     "faults"],
    })
}

/// Why a trace could not be written.
#[derive(Debug, thiserror::Error)]
pub enum TraceError {
    /// A file could not be created, written or renamed.
    #[error("cannot write {path}: {source}")]
    Io {
        /// The file at fault.
        path: PathBuf,
        /// What the system said.
        source: std::io::Error,
    },
    /// The MCAP writer failed.
    #[error("cannot write MCAP {path}: {source}")]
    Mcap {
        /// The file at fault.
        path: PathBuf,
        /// What the writer said.
        source: mcap::McapError,
    },
    /// A record could not be encoded as JSON.
    #[error("cannot encode a trace record: {0}")]
    Json(#[from] serde_json::Error),
}

/// A file being written under a unique temporary name in the target's folder, renamed to the
/// target by [`PendingFile::commit`] and removed if dropped before that.
#[derive(Debug)]
struct PendingFile {
    temp: tempfile::TempPath,
    target: PathBuf,
}

impl PendingFile {
    fn create(target: &Path) -> Result<(Self, File), TraceError> {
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

    fn commit(self) -> Result<PathBuf, TraceError> {
        let target = self.target;
        self.temp.persist(&target).map_err(|e| TraceError::Io {
            path: target.clone(),
            source: e.error,
        })?;
        Ok(target)
    }
}

/// An MCAP trace being written: zstd chunks, JSON messages with JSON Schemas, log and publish
/// time the simulated time in ns, and the resolved scenario as the `scenario` metadata record.
pub struct McapTrace {
    writer: mcap::Writer<BufWriter<File>>,
    pending: PendingFile,
    step_channel: u16,
    metrics_channel: u16,
    sequence: u32,
    buffer: Vec<u8>,
}

impl McapTrace {
    /// Starts the trace at `path` with the resolved scenario `scenario_json`.
    pub fn create(path: &Path, scenario_json: &str) -> Result<Self, TraceError> {
        let (pending, file) = PendingFile::create(path)?;
        let mcap_err = |source| TraceError::Mcap {
            path: path.to_owned(),
            source,
        };
        let mut writer = mcap::WriteOptions::new()
            .compression(Some(mcap::Compression::Zstd))
            // One thread: the compressed bytes then do not depend on the machine's core count.
            .compression_threads(0)
            .library(concat!("usm-cli ", env!("CARGO_PKG_VERSION")))
            .create(BufWriter::new(file))
            .map_err(mcap_err)?;
        let step_schema = writer
            .add_schema(
                STEP_SCHEMA,
                "jsonschema",
                step_schema().to_string().as_bytes(),
            )
            .map_err(mcap_err)?;
        let metrics_schema = writer
            .add_schema(
                METRICS_SCHEMA,
                "jsonschema",
                metrics_schema().to_string().as_bytes(),
            )
            .map_err(mcap_err)?;
        let none = BTreeMap::new();
        let step_channel = writer
            .add_channel(step_schema, STEP_TOPIC, "json", &none)
            .map_err(mcap_err)?;
        let metrics_channel = writer
            .add_channel(metrics_schema, METRICS_TOPIC, "json", &none)
            .map_err(mcap_err)?;
        writer
            .write_metadata(&mcap::records::Metadata {
                name: SCENARIO_METADATA.to_owned(),
                metadata: BTreeMap::from([(SCENARIO_KEY.to_owned(), scenario_json.to_owned())]),
            })
            .map_err(mcap_err)?;
        Ok(Self {
            writer,
            pending,
            step_channel,
            metrics_channel,
            sequence: 0,
            buffer: Vec::with_capacity(512),
        })
    }

    fn mcap_err(&self, source: mcap::McapError) -> TraceError {
        TraceError::Mcap {
            path: self.pending.target.clone(),
            source,
        }
    }

    /// Appends one sample, stamped `time_ns` (simulated ns).
    pub fn write_step(&mut self, time_ns: u64, record: &StepRecord<'_>) -> Result<(), TraceError> {
        self.buffer.clear();
        serde_json::to_writer(&mut self.buffer, record)?;
        let header = mcap::records::MessageHeader {
            channel_id: self.step_channel,
            sequence: self.sequence,
            log_time: time_ns,
            publish_time: time_ns,
        };
        self.sequence = self.sequence.wrapping_add(1);
        self.writer
            .write_to_known_channel(&header, &self.buffer)
            .map_err(|e| self.mcap_err(e))
    }

    /// Writes the metrics message (stamped `time_ns`), finishes the file and moves it to its final
    /// name, which it returns. The writer's `finish()` error is reported, not swallowed.
    pub fn finish(mut self, time_ns: u64, metrics: &Metrics) -> Result<PathBuf, TraceError> {
        self.buffer.clear();
        serde_json::to_writer(&mut self.buffer, metrics)?;
        let header = mcap::records::MessageHeader {
            channel_id: self.metrics_channel,
            sequence: 0,
            log_time: time_ns,
            publish_time: time_ns,
        };
        self.writer
            .write_to_known_channel(&header, &self.buffer)
            .map_err(|e| self.mcap_err(e))?;
        self.writer.finish().map_err(|e| self.mcap_err(e))?;
        let McapTrace {
            writer, pending, ..
        } = self;
        let io = |source| TraceError::Io {
            path: pending.target.clone(),
            source,
        };
        let mut file = writer
            .into_inner()
            .into_inner()
            .map_err(|e| io(e.into_error()))?;
        canonical_summary(&mut file).map_err(io)?;
        file.sync_all().map_err(io)?;
        drop(file);
        pending.commit()
    }
}

/// MCAP record opcodes (the MCAP specification, "Records").
const OP_FOOTER: u8 = 0x02;
const OP_SCHEMA: u8 = 0x03;
const OP_CHANNEL: u8 = 0x04;

/// Puts the summary section's schema and channel records in id order, so that the same run gives
/// the same bytes: the `mcap` writer emits them in hash-map order, which differs from process to
/// process. Each group keeps its place and length, so every offset stays valid; the footer's
/// summary CRC is recomputed.
fn canonical_summary<F: std::io::Read + Write + std::io::Seek>(
    file: &mut F,
) -> std::io::Result<()> {
    use std::io::SeekFrom;
    // Footer record: opcode (1), length (8), summary_start (8), summary_offset_start (8),
    // summary_crc (4); then the 8-byte magic.
    const FOOTER: u64 = 1 + 8 + 8 + 8 + 4;
    let len = file.seek(SeekFrom::End(0))?;
    if len < FOOTER + 8 {
        return Ok(());
    }
    let footer_start = len - 8 - FOOTER;
    let mut footer = [0u8; FOOTER as usize];
    file.seek(SeekFrom::Start(footer_start))?;
    file.read_exact(&mut footer)?;
    let field = |at: usize| {
        let mut b = [0u8; 8];
        b.copy_from_slice(&footer[at..at + 8]);
        u64::from_le_bytes(b)
    };
    let summary_start = field(9);
    if footer[0] != OP_FOOTER || summary_start == 0 || summary_start >= footer_start {
        return Ok(());
    }
    let mut summary = vec![0u8; (footer_start - summary_start) as usize];
    file.seek(SeekFrom::Start(summary_start))?;
    file.read_exact(&mut summary)?;

    // Split into records: (opcode, bytes of the whole record).
    let mut records: Vec<(u8, &[u8])> = Vec::new();
    let mut at = 0usize;
    while at + 9 <= summary.len() {
        let mut b = [0u8; 8];
        b.copy_from_slice(&summary[at + 1..at + 9]);
        let end = usize::try_from(u64::from_le_bytes(b))
            .ok()
            .and_then(|n| (at + 9).checked_add(n))
            .filter(|&end| end <= summary.len());
        let Some(end) = end else {
            return Ok(()); // not a layout this function knows: leave the file as written
        };
        records.push((summary[at], &summary[at..end]));
        at = end;
    }
    let id = |record: &[u8]| {
        record
            .get(9..11)
            .map_or(0, |b| u16::from_le_bytes([b[0], b[1]]))
    };
    let mut ordered: Vec<u8> = Vec::with_capacity(summary.len());
    let mut i = 0;
    while i < records.len() {
        let op = records[i].0;
        let mut j = i + 1;
        while j < records.len() && records[j].0 == op {
            j += 1;
        }
        let mut group: Vec<&[u8]> = records[i..j].iter().map(|r| r.1).collect();
        if op == OP_SCHEMA || op == OP_CHANNEL {
            group.sort_by_key(|r| id(r));
        }
        for r in group {
            ordered.extend_from_slice(r);
        }
        i = j;
    }
    ordered.extend_from_slice(&summary[at..]);
    if ordered == summary {
        return Ok(());
    }
    // The CRC covers the summary section and the footer up to its CRC field.
    let mut crc = crc32fast::Hasher::new();
    crc.update(&ordered);
    crc.update(&footer[..FOOTER as usize - 4]);
    file.seek(SeekFrom::Start(summary_start))?;
    file.write_all(&ordered)?;
    file.seek(SeekFrom::Start(footer_start + FOOTER - 4))?;
    file.write_all(&crc.finalize().to_le_bytes())?;
    file.flush()
}

/// A CSV trace being written: the columns of [`StepRecord`] that the run has, `w` as
/// `w0, w1, ...`, one row per kept sample.
pub struct CsvTrace {
    out: BufWriter<File>,
    pending: PendingFile,
    columns: Option<Columns>,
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
}

impl CsvTrace {
    /// Starts the CSV trace at `path`.
    pub fn create(path: &Path) -> Result<Self, TraceError> {
        let (pending, file) = PendingFile::create(path)?;
        Ok(Self {
            out: BufWriter::new(file),
            pending,
            columns: None,
        })
    }

    fn io(&self, source: std::io::Error) -> TraceError {
        TraceError::Io {
            path: self.pending.target.clone(),
            source,
        }
    }

    fn header(columns: &Columns) -> String {
        let mut names: Vec<String> = Vec::new();
        for name in STEP_FIELDS {
            let present = match name {
                "v_est" => columns.v_est,
                "sigma1" => columns.sigma1,
                "theta" => columns.theta,
                "km" => columns.km,
                "f_nn" => columns.f_nn,
                "w" => {
                    for i in 0..columns.w.unwrap_or(0) {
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

    /// Appends one sample. The first sample fixes the columns.
    pub fn write_step(&mut self, record: &StepRecord<'_>) -> Result<(), TraceError> {
        let columns = match self.columns {
            Some(c) => c,
            None => {
                let c = Columns {
                    v_est: record.v_est.is_some(),
                    sigma1: record.sigma1.is_some(),
                    theta: record.theta.is_some(),
                    km: record.km.is_some(),
                    w: record.w.map(<[f64]>::len),
                    f_nn: record.f_nn.is_some(),
                };
                let header = Self::header(&c);
                writeln!(self.out, "{header}").map_err(|e| self.io(e))?;
                self.columns = Some(c);
                c
            }
        };
        let r = record;
        let mut line = String::with_capacity(256);
        let mut push = |x: f64| {
            if !line.is_empty() {
                line.push(',');
            }
            // Shortest round-trip representation, as in the MCAP's JSON.
            line.push_str(ryu_like(x).as_str());
        };
        for x in [r.t, r.x_ref, r.v_ref, r.a_ref, r.x, r.v, r.x_meas] {
            push(x);
        }
        if columns.v_est {
            push(r.v_est.unwrap_or(f64::NAN));
        }
        for x in [r.e, r.u, r.u_cmd, r.friction, r.disturbance] {
            push(x);
        }
        for (present, x) in [
            (columns.sigma1, r.sigma1),
            (columns.theta, r.theta),
            (columns.km, r.km),
        ] {
            if present {
                push(x.unwrap_or(f64::NAN));
            }
        }
        if let Some(n) = columns.w {
            for i in 0..n {
                push(r.w.and_then(|w| w.get(i).copied()).unwrap_or(f64::NAN));
            }
        }
        if columns.f_nn {
            push(r.f_nn.unwrap_or(f64::NAN));
        }
        writeln!(self.out, "{line}").map_err(|e| self.io(e))
    }

    /// Flushes the file and moves it to its final name, which it returns.
    pub fn finish(self) -> Result<PathBuf, TraceError> {
        let CsvTrace { out, pending, .. } = self;
        let file = out.into_inner().map_err(|e| TraceError::Io {
            path: pending.target.clone(),
            source: e.into_error(),
        })?;
        file.sync_all().map_err(|source| TraceError::Io {
            path: pending.target.clone(),
            source,
        })?;
        drop(file);
        pending.commit()
    }
}

/// A number as serde_json writes it (shortest representation that reads back exactly), so that
/// the CSV and the MCAP agree to the bit.
fn ryu_like(x: f64) -> String {
    if x.is_finite() {
        serde_json::Number::from_f64(x)
            .map(|n| n.to_string())
            .unwrap_or_else(|| x.to_string())
    } else {
        x.to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metrics::MetricsAccumulator;

    fn record(k: usize, w: &[f64]) -> StepRecord<'_> {
        let t = k as f64 * 1e-3;
        StepRecord {
            t,
            x_ref: t.sin(),
            v_ref: t.cos(),
            a_ref: -t.sin(),
            x: 0.9 * t.sin(),
            v: 0.9 * t.cos(),
            x_meas: 0.9 * t.sin(),
            v_est: None,
            e: -0.1 * t.sin(),
            u: 0.1 * k as f64,
            u_cmd: 0.1 * k as f64,
            friction: -1.0,
            disturbance: 0.0,
            sigma1: Some(1.0 / 3.0),
            theta: Some(-2.5),
            km: Some(0.01),
            w: Some(w),
            f_nn: Some(1.5),
        }
    }

    #[test]
    fn mcap_trace_reads_back_with_its_schema_channels_metadata_and_messages() {
        let dir = tempfile::tempdir().expect("temp dir");
        let path = dir.path().join("run.mcap");
        let w = [1.0, -2.0, 0.5];
        let mut trace = McapTrace::create(&path, r#"{"name":"test"}"#).expect("create");
        assert!(!path.exists(), "nothing under the final name before finish");
        for k in 0..100 {
            trace
                .write_step(k as u64 * 1_000_000, &record(k, &w))
                .expect("write");
        }
        let metrics = MetricsAccumulator::new(1e-3, 0.0).finish(None, None);
        let written = trace.finish(100_000_000, &metrics).expect("finish");
        assert_eq!(written, path);
        let leftovers: Vec<_> = std::fs::read_dir(dir.path()).expect("dir").collect();
        assert_eq!(leftovers.len(), 1, "the temporary file is gone");

        let bytes = std::fs::read(&path).expect("read back");
        let summary = mcap::Summary::read(&bytes)
            .expect("summary")
            .expect("has a summary");
        let topics: Vec<_> = summary.channels.values().map(|c| c.topic.clone()).collect();
        assert!(
            topics.contains(&STEP_TOPIC.to_owned()) && topics.contains(&METRICS_TOPIC.to_owned())
        );
        for channel in summary.channels.values() {
            let schema = channel.schema.as_ref().expect("every channel has a schema");
            assert_eq!(channel.message_encoding, "json");
            assert_eq!(schema.encoding, "jsonschema");
            let parsed: serde_json::Value = serde_json::from_slice(&schema.data).expect("JSON");
            assert_eq!(
                parsed["title"],
                serde_json::Value::from(schema.name.as_str())
            );
        }
        let index = &summary.metadata_indexes[0];
        let meta = mcap::read::metadata(&bytes, index).expect("metadata");
        assert_eq!(meta.name, SCENARIO_METADATA);
        assert_eq!(meta.metadata[SCENARIO_KEY], r#"{"name":"test"}"#);

        let mut steps = 0;
        for message in mcap::MessageStream::new(&bytes).expect("stream") {
            let message = message.expect("message");
            let value: serde_json::Value = serde_json::from_slice(&message.data).expect("JSON");
            if message.channel.topic == STEP_TOPIC {
                assert_eq!(message.log_time, steps * 1_000_000);
                assert_eq!(message.publish_time, message.log_time);
                assert_eq!(value["w"], serde_json::json!([1.0, -2.0, 0.5]));
                assert!(value.get("v_est").is_none(), "absent fields are omitted");
                steps += 1;
            } else {
                assert_eq!(value["samples"], 0);
            }
        }
        assert_eq!(steps, 100);
    }

    #[test]
    fn an_unfinished_trace_leaves_nothing_behind() {
        let dir = tempfile::tempdir().expect("temp dir");
        let path = dir.path().join("half.mcap");
        {
            let mut trace = McapTrace::create(&path, "{}").expect("create");
            trace.write_step(0, &record(0, &[0.0])).expect("write");
            let mut csv = CsvTrace::create(&dir.path().join("half.csv")).expect("create");
            csv.write_step(&record(0, &[0.0])).expect("write");
            // Dropped without finish: a failed run.
        }
        assert_eq!(std::fs::read_dir(dir.path()).expect("dir").count(), 0);
    }

    #[test]
    fn unwritable_path_is_an_error_that_names_it() {
        let err = McapTrace::create(Path::new("/nonexistent-dir/x.mcap"), "{}")
            .err()
            .expect("cannot create");
        assert!(err.to_string().contains("/nonexistent-dir/x.mcap"), "{err}");
    }

    #[test]
    fn csv_columns_follow_the_record_and_numbers_round_trip() {
        let dir = tempfile::tempdir().expect("temp dir");
        let path = dir.path().join("run.csv");
        let w = [0.1, 0.2];
        let mut csv = CsvTrace::create(&path).expect("create");
        for k in 0..3 {
            csv.write_step(&record(k, &w)).expect("write");
        }
        csv.finish().expect("finish");
        let text = std::fs::read_to_string(&path).expect("read");
        let mut lines = text.lines();
        assert_eq!(
            lines.next(),
            Some(
                "t,x_ref,v_ref,a_ref,x,v,x_meas,e,u,u_cmd,friction,disturbance,sigma1,theta,km,w0,w1,f_nn"
            )
        );
        let row: Vec<f64> = lines
            .nth(1)
            .expect("second row")
            .split(',')
            .map(|s| s.parse().expect("a number"))
            .collect();
        let r = record(1, &w);
        assert_eq!(row[0], r.t);
        assert_eq!(row[1], r.x_ref);
        assert_eq!(
            row[12],
            1.0 / 3.0,
            "shortest round-trip digits read back exactly"
        );
        assert_eq!(&row[15..17], &w);
    }
}
