//! Reading a trace back: the MCAP file that `run` writes ([`super::McapTrace`]), for plots and
//! fits over what a run visited.

use std::path::{Path, PathBuf};

use serde::Deserialize;

use super::record::{METRICS_TOPIC, SCENARIO_KEY, SCENARIO_METADATA, STEP_TOPIC};

/// The largest trace file read back (bytes): the file is read whole. A longer run can be
/// traced decimated (`trace.every`) to stay below it.
pub const MAX_TRACE_FILE_BYTES: u64 = 1 << 30;

/// One sample of a trace as read back: the fields of [`super::StepRecord`] that plots and fits
/// use. A value the controller does not have, or did not compute at that sample, is `None`.
/// JSON has no NaN: a number written as `null` (a NaN or an infinity, or a writer's missing
/// value) reads as NaN, so that one such sample does not refuse the whole trace; each reader
/// decides what to do with a sample that is not finite where it needs it.
#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
#[serde(default)]
pub struct TraceStep {
    /// Simulated time `t_k` (s).
    #[serde(deserialize_with = "null_as_nan")]
    pub t: f64,
    /// Reference position `x_d` (mm).
    #[serde(deserialize_with = "null_as_nan")]
    pub x_ref: f64,
    /// Reference velocity `x_d'` (mm/s).
    #[serde(deserialize_with = "null_as_nan")]
    pub v_ref: f64,
    /// True position `x` (mm).
    #[serde(deserialize_with = "null_as_nan")]
    pub x: f64,
    /// True velocity `x'` (mm/s).
    #[serde(deserialize_with = "null_as_nan")]
    pub v: f64,
    /// Measured position (mm), `None` when no measurement arrived.
    pub x_meas: Option<f64>,
    /// The controller's velocity estimate (mm/s), when it estimates one.
    pub v_est: Option<f64>,
    /// Tracking error `e = x - x_d` of eq. (7) (mm).
    #[serde(deserialize_with = "null_as_nan")]
    pub e: f64,
    /// The control applied to the plant (V).
    #[serde(deserialize_with = "null_as_nan")]
    pub u: f64,
    /// The controller's command, before the actuator (V).
    #[serde(deserialize_with = "null_as_nan")]
    pub u_cmd: f64,
    /// True friction `F` as it enters eq. (1) (mm/s^2).
    #[serde(deserialize_with = "null_as_nan")]
    pub friction: f64,
    /// Disturbance `d` (mm/s^2).
    #[serde(deserialize_with = "null_as_nan")]
    pub disturbance: f64,
    /// Sliding variable `sigma1` of eq. (8) (mm).
    pub sigma1: Option<f64>,
    /// Backstepping error `theta` (mm/s).
    pub theta: Option<f64>,
    /// Robust gain `km` (mm/s^2).
    pub km: Option<f64>,
    /// Network weights `W` (mm/s^2); a weight written as `null` reads as NaN.
    #[serde(deserialize_with = "weights_null_as_nan")]
    pub w: Option<Vec<f64>>,
    /// Network output `F_NN = W.Phi` of eq. (19) (mm/s^2).
    pub f_nn: Option<f64>,
    /// The composite law's `lambda_min(Q)` (s), when the law is on.
    pub lambda_min: Option<f64>,
    /// The composite law's excitation gate, in [0, 1], when the law is on.
    pub gate: Option<f64>,
    /// The composite law's prediction error `|Q W - r|` (mm/s), when the law is on.
    pub zeta: Option<f64>,
    /// With the composite law's model-error regressors, the estimated error of the
    /// controller's `a1`, plant less model (1/s).
    pub da1: Option<f64>,
    /// Likewise for `a0` (1/s^2).
    pub da0: Option<f64>,
    /// Likewise for `b0` (mm/(V s^2)).
    pub db0: Option<f64>,
    /// With the composite law's model-error compensation, the correction added to the law's
    /// `u` before the limits (V).
    pub u_model: Option<f64>,
    /// With the composite law's `residual_limit`, 1 when the sample's interval was left out
    /// of the memory, 0 when it was taken.
    pub rejected: Option<f64>,
}

/// A number of a sample, `null` read as NaN.
fn null_as_nan<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

/// The weights of a sample, a `null` weight read as NaN.
fn weights_null_as_nan<'de, D: serde::Deserializer<'de>>(
    d: D,
) -> Result<Option<Vec<f64>>, D::Error> {
    Ok(Option::<Vec<Option<f64>>>::deserialize(d)?
        .map(|w| w.into_iter().map(|x| x.unwrap_or(f64::NAN)).collect()))
}

/// A trace read back.
#[derive(Clone, Debug)]
pub struct TraceFile {
    /// The resolved scenario the run stored (the `scenario` metadata record), as JSON.
    pub scenario: serde_json::Value,
    /// The samples, in the order written.
    pub steps: Vec<TraceStep>,
    /// The metrics message (`/usm/metrics`), if the trace has one.
    pub metrics: Option<serde_json::Value>,
}

impl TraceFile {
    /// The controller kind that ran (the scenario's `controller.kind`), e.g. `"ismc-nn"`.
    pub fn controller(&self) -> Option<&str> {
        self.scenario.get("controller")?.get("kind")?.as_str()
    }
}

/// Why a trace could not be read.
#[derive(Debug, thiserror::Error)]
pub enum ReadTraceError {
    /// The file could not be opened or read.
    #[error("cannot read the trace {}: {source}", path.display())]
    Io {
        /// The trace file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// Not a regular file (a folder, a FIFO, a device).
    #[error("the trace {} is not a regular file", path.display())]
    NotAFile {
        /// The path given.
        path: PathBuf,
    },
    /// Larger than [`MAX_TRACE_FILE_BYTES`].
    #[error(
        "the trace {} is {size} bytes, more than the {limit} bytes read back; write a \
         decimated trace (`trace.every`) for plots and fits",
        path.display()
    )]
    TooLarge {
        /// The trace file.
        path: PathBuf,
        /// Its size (bytes).
        size: u64,
        /// The limit (bytes).
        limit: u64,
    },
    /// Not an MCAP file, or a damaged one.
    #[error("the trace {} is not a readable MCAP file: {message}", path.display())]
    NotMcap {
        /// The trace file.
        path: PathBuf,
        /// What the MCAP reader said.
        message: String,
    },
    /// An MCAP file, but not one written by `usm-cli run`.
    #[error("{} is not a usm-cli trace: {message}", path.display())]
    NotATrace {
        /// The trace file.
        path: PathBuf,
        /// What is missing or wrong.
        message: String,
    },
}

/// Reads the MCAP trace at `path`: its scenario, every `/usm/step` sample and its metrics.
pub fn read_trace(path: &Path) -> Result<TraceFile, ReadTraceError> {
    let io = |source| ReadTraceError::Io {
        path: path.to_owned(),
        source,
    };
    let meta = std::fs::metadata(path).map_err(io)?;
    if !meta.is_file() {
        return Err(ReadTraceError::NotAFile {
            path: path.to_owned(),
        });
    }
    if meta.len() > MAX_TRACE_FILE_BYTES {
        return Err(ReadTraceError::TooLarge {
            path: path.to_owned(),
            size: meta.len(),
            limit: MAX_TRACE_FILE_BYTES,
        });
    }
    let bytes = std::fs::read(path).map_err(io)?;
    parse_trace(&bytes).map_err(|e| e.at(path))
}

/// Why bytes are not a trace, before the file is named.
#[derive(Debug)]
enum BytesError {
    NotMcap(String),
    NotATrace(String),
}

impl BytesError {
    fn at(self, path: &Path) -> ReadTraceError {
        let path = path.to_owned();
        match self {
            Self::NotMcap(message) => ReadTraceError::NotMcap { path, message },
            Self::NotATrace(message) => ReadTraceError::NotATrace { path, message },
        }
    }
}

/// Whether `bytes` start as the CSV trace `run --csv` writes: its header line begins with `t,`
/// and names `x_ref`.
fn looks_like_csv_trace(bytes: &[u8]) -> bool {
    let head = &bytes[..bytes.len().min(4096)];
    let line = head.split(|&b| b == b'\n').next().unwrap_or_default();
    line.starts_with(b"t,") && line.windows(6).any(|w| w == b",x_ref")
}

/// Checks every CRC-32 an MCAP file holds: each chunk's (over its records, uncompressed), the
/// data section's (over every byte before the summary: the metadata, such as the scenario, as
/// well as the chunks) and the summary section's. A file changed since it was written fails,
/// with the damaged record in words: which check failed, after how many messages, and the two
/// values. A CRC written as 0 means "not computed" and is not checked (MCAP's rule).
fn check_crcs(bytes: &[u8]) -> Result<(), String> {
    use mcap::McapError;
    use mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};
    let mut reader = LinearReader::new_with_options(
        LinearReaderOptions::default()
            .with_validate_chunk_crcs(true)
            .with_validate_data_section_crc(true)
            .with_validate_summary_section_crc(true)
            .with_record_length_limit(bytes.len()),
    );
    let mut rest = bytes;
    let mut messages: u64 = 0;
    while let Some(event) = reader.next_event() {
        match event {
            Ok(LinearReadEvent::ReadRequest(need)) => {
                let n = need.min(rest.len());
                reader.insert(n).copy_from_slice(&rest[..n]);
                reader.notify_read(n);
                rest = &rest[n..];
            }
            Ok(LinearReadEvent::Record { opcode, .. }) => {
                if opcode == mcap::records::op::MESSAGE {
                    messages += 1;
                }
            }
            Err(McapError::BadChunkCrc { saved, calculated }) => {
                return Err(format!(
                    "the chunk of records after its first {messages} messages fails its CRC-32 \
                     check (recorded {saved:08x}, its bytes give {calculated:08x})"
                ));
            }
            Err(McapError::BadDataCrc { saved, calculated }) => {
                return Err(format!(
                    "its data section (the records before the summary, the scenario's \
                     metadata among them) fails its CRC-32 check (recorded {saved:08x}, its \
                     bytes give {calculated:08x})"
                ));
            }
            Err(McapError::BadSummaryCrc { saved, calculated }) => {
                return Err(format!(
                    "its summary section (the index at its end) fails its CRC-32 check \
                     (recorded {saved:08x}, its bytes give {calculated:08x})"
                ));
            }
            // not a CRC: the parse that follows names it (a file cut short, a bad record)
            Err(_) => return Ok(()),
        }
    }
    Ok(())
}

/// Reads a trace from the bytes of an MCAP file.
fn parse_trace(bytes: &[u8]) -> Result<TraceFile, BytesError> {
    // A file that starts as MCAP but does not read as one was cut short or altered: say so
    // in words before the reader's own.
    let damaged = bytes.starts_with(mcap::MAGIC);
    let mcap_err = |e: mcap::McapError| {
        BytesError::NotMcap(if damaged {
            format!(
                "it starts as an MCAP file but is cut short or damaged (a run writes its trace \
                 whole or not at all, so the file was truncated or changed since; run the \
                 scenario again): {e}"
            )
        } else if looks_like_csv_trace(bytes) {
            format!(
                "it is a CSV trace (`run --csv`), which holds no scenario: expected the MCAP \
                 trace of the same run (`usm-cli run SCENARIO -o TRACE.mcap`) ({e})"
            )
        } else {
            e.to_string()
        })
    };
    if damaged {
        check_crcs(bytes).map_err(|damage| {
            BytesError::NotMcap(format!(
                "it is damaged: {damage} (a run writes its trace whole, so the file was changed \
                 since; run the scenario again)"
            ))
        })?;
    }
    // The scenario is a metadata record outside the chunks, where a linear scan finds it.
    let mut scenario = None;
    for record in mcap::read::LinearReader::new(bytes).map_err(mcap_err)? {
        if let mcap::records::Record::Metadata(m) = record.map_err(mcap_err)?
            && m.name == SCENARIO_METADATA
        {
            scenario = m.metadata.get(SCENARIO_KEY).cloned();
        }
    }
    let scenario = scenario.ok_or_else(|| {
        BytesError::NotATrace(format!(
            "it has no `{SCENARIO_METADATA}` metadata record (the scenario that ran)"
        ))
    })?;
    let scenario: serde_json::Value = serde_json::from_str(&scenario)
        .map_err(|e| BytesError::NotATrace(format!("its scenario is not JSON: {e}")))?;
    let mut steps = Vec::new();
    let mut metrics = None;
    for message in mcap::MessageStream::new(bytes).map_err(mcap_err)? {
        let message = message.map_err(mcap_err)?;
        if message.channel.topic == STEP_TOPIC {
            let step: TraceStep = serde_json::from_slice(&message.data).map_err(|e| {
                BytesError::NotATrace(format!("sample {} of {STEP_TOPIC}: {e}", steps.len()))
            })?;
            steps.push(step);
        } else if message.channel.topic == METRICS_TOPIC {
            metrics =
                Some(serde_json::from_slice(&message.data).map_err(|e| {
                    BytesError::NotATrace(format!("its {METRICS_TOPIC} message: {e}"))
                })?);
        }
    }
    if steps.is_empty() {
        return Err(BytesError::NotATrace(format!(
            "it has no {STEP_TOPIC} samples"
        )));
    }
    Ok(TraceFile {
        scenario,
        steps,
        metrics,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_that_is_not_mcap_is_named_so() {
        let err = parse_trace(b"not an mcap file at all").expect_err("refused");
        assert!(matches!(err, BytesError::NotMcap(_)), "{err:?}");
    }

    /// A trace cut short is named as such, not only by the MCAP reader's words.
    #[test]
    fn a_trace_cut_short_is_named_so() {
        let mut bytes = mcap::MAGIC.to_vec();
        bytes.extend_from_slice(&[0x01, 0xff, 0xff, 0xff, 0x7f, 0, 0, 0, 0]);
        let err = parse_trace(&bytes).expect_err("refused");
        let BytesError::NotMcap(message) = err else {
            panic!("{err:?}")
        };
        assert!(message.starts_with("it starts as an MCAP file but is cut short or damaged"));
    }

    #[test]
    fn a_folder_is_not_a_trace() {
        let dir = tempfile::tempdir().expect("a temporary folder");
        let err = read_trace(dir.path()).expect_err("refused");
        assert!(matches!(err, ReadTraceError::NotAFile { .. }), "{err}");
    }
}
