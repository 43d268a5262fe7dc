//! The MCAP trace: JSON messages with JSON Schemas in compressed chunks.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use serde_json::ser::{CompactFormatter, Formatter};

use usm_scenario::trace_settings::{Compression, McapOptions};

use super::error::TraceError;
use super::pending::PendingFile;
use super::record::{
    METRICS_SCHEMA, METRICS_TOPIC, Reported, SCENARIO_KEY, SCENARIO_METADATA, STEP_SCHEMA,
    STEP_TOPIC, StepRecord, metrics_schema, step_schema,
};
use crate::metrics::Metrics;

/// An MCAP trace being written: compressed chunks, JSON messages with JSON Schemas, log and
/// publish time the simulated time in ns, and the resolved scenario as the `scenario` metadata
/// record.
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
    pub fn create(
        path: &Path,
        scenario_json: &str,
        options: &McapOptions,
    ) -> Result<Self, TraceError> {
        let (pending, file) = PendingFile::create(path)?;
        let mcap_err = |source| TraceError::from_mcap(path, source);
        let compression = match options.compression {
            Compression::Zstd => Some(mcap::Compression::Zstd),
            Compression::Lz4 => Some(mcap::Compression::Lz4),
            Compression::None => None,
        };
        let mut writer = mcap::WriteOptions::new()
            .compression(compression)
            .compression_level(options.level)
            // One thread: the compressed bytes then do not depend on the machine's core count
            // (the trace's encoding already runs beside the simulation, on a thread of its own).
            .compression_threads(0)
            .chunk_size(Some(options.chunk_size))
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
            buffer: Vec::with_capacity(1024),
        })
    }

    fn mcap_err(&self, source: mcap::McapError) -> TraceError {
        TraceError::from_mcap(self.pending.target(), source)
    }

    /// Appends one sample, stamped `time_ns` (simulated ns).
    pub fn write_step(&mut self, time_ns: u64, record: &StepRecord) -> Result<(), TraceError> {
        let mut buffer = std::mem::take(&mut self.buffer);
        buffer.clear();
        encode_step(record, &mut buffer)?;
        let written = self.write_encoded_step(time_ns, &buffer);
        self.buffer = buffer;
        written
    }

    /// Appends one sample already encoded by [`encode_step`], stamped `time_ns` (simulated ns).
    pub fn write_encoded_step(&mut self, time_ns: u64, json: &[u8]) -> Result<(), TraceError> {
        let header = mcap::records::MessageHeader {
            channel_id: self.step_channel,
            sequence: self.sequence,
            log_time: time_ns,
            publish_time: time_ns,
        };
        self.sequence = self.sequence.wrapping_add(1);
        self.writer
            .write_to_known_channel(&header, json)
            .map_err(|e| self.mcap_err(e))
    }

    /// Writes the metrics message (stamped `time_ns`), finishes the file and moves it to its
    /// final name, which it returns. The writer's `finish()` error is reported, not swallowed.
    pub fn finish(self, time_ns: u64, metrics: &Metrics) -> Result<PathBuf, TraceError> {
        self.complete(time_ns, metrics)?.commit()
    }

    /// As [`McapTrace::finish`], but leaves the complete file under its temporary name.
    pub(super) fn complete(
        mut self,
        time_ns: u64,
        metrics: &Metrics,
    ) -> Result<PendingFile, TraceError> {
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
        let file = writer
            .into_inner()
            .into_inner()
            .map_err(|e| pending.io_error(e.into_error()))?;
        file.sync_all().map_err(|e| pending.io_error(e))?;
        Ok(pending)
    }
}

/// Appends `record` to `out` as the JSON message of `/usm/step`: the bytes `serde_json` writes
/// for [`StepRecord`]'s `Serialize` (a test holds the two equal), without its per-key escaping
/// and dispatch, since a run encodes 10 000 records a simulated second. Numbers are the
/// shortest decimal that reads back to the same `f64` (serde_json's formatter); non-finite
/// ones are `null`.
pub fn encode_step(record: &StepRecord, out: &mut Vec<u8>) -> Result<(), TraceError> {
    let r = record;
    let mut json = Object { out };
    json.field(b"{\"t\":", r.t);
    json.field(b",\"x_ref\":", r.x_ref);
    json.field(b",\"v_ref\":", r.v_ref);
    json.field(b",\"a_ref\":", r.a_ref);
    json.field(b",\"x\":", r.x);
    json.field(b",\"v\":", r.v);
    json.nullable(b",\"x_meas\":", r.x_meas);
    json.reported(b",\"v_est\":", r.v_est);
    json.field(b",\"e\":", r.e);
    json.field(b",\"u\":", r.u);
    json.field(b",\"u_cmd\":", r.u_cmd);
    json.field(b",\"friction\":", r.friction);
    json.field(b",\"disturbance\":", r.disturbance);
    json.reported(b",\"sigma1\":", r.sigma1);
    json.reported(b",\"theta\":", r.theta);
    json.optional(b",\"km\":", r.km);
    if let Some(w) = &r.w {
        json.out.extend_from_slice(b",\"w\":[");
        for (i, &x) in w.as_slice().iter().enumerate() {
            if i > 0 {
                json.out.push(b',');
            }
            json.number(x);
        }
        json.out.push(b']');
    }
    json.reported(b",\"f_nn\":", r.f_nn);
    json.reported(b",\"lambda_min\":", r.lambda_min);
    json.reported(b",\"gate\":", r.gate);
    json.reported(b",\"zeta\":", r.zeta);
    json.reported(b",\"da1\":", r.da1);
    json.reported(b",\"da0\":", r.da0);
    json.reported(b",\"db0\":", r.db0);
    json.reported(b",\"u_model\":", r.u_model);
    json.reported(b",\"rejected\":", r.rejected);
    if !r.faults.is_empty() {
        json.out.extend_from_slice(b",\"faults\":");
        // An integer below 256: at most three digits.
        let n = r.faults.0;
        if n >= 100 {
            json.out.push(b'0' + n / 100);
        }
        if n >= 10 {
            json.out.push(b'0' + n / 10 % 10);
        }
        json.out.push(b'0' + n % 10);
    }
    json.out.push(b'}');
    Ok(())
}

/// A JSON object being appended to a buffer.
struct Object<'a> {
    out: &'a mut Vec<u8>,
}

impl Object<'_> {
    /// `key` is the separator, the quoted name and the colon. (Always inlined, so that the
    /// key's copy is a few moves of a known length rather than a call.)
    #[inline(always)]
    fn field(&mut self, key: &[u8], x: f64) {
        self.out.extend_from_slice(key);
        self.number(x);
    }

    #[inline(always)]
    fn optional(&mut self, key: &[u8], x: Option<f64>) {
        if let Some(x) = x {
            self.field(key, x);
        }
    }

    /// `null` for `None`.
    #[inline(always)]
    fn nullable(&mut self, key: &[u8], x: Option<f64>) {
        self.field(key, x.unwrap_or(f64::NAN));
    }

    /// Omitted when absent, `null` when missing.
    #[inline(always)]
    fn reported(&mut self, key: &[u8], x: Reported) {
        match x {
            Reported::Absent => {}
            Reported::Missing => self.field(key, f64::NAN),
            Reported::Value(x) => self.field(key, x),
        }
    }

    #[inline]
    fn number(&mut self, x: f64) {
        if x.is_finite() {
            // Writing into a Vec cannot fail.
            let _ = CompactFormatter.write_f64(self.out, x);
        } else {
            self.out.extend_from_slice(b"null");
        }
    }
}
