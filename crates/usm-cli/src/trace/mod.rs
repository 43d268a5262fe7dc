//! Traces (docs/design.md §5): one record per kept controller sample, streamed to MCAP and CSV
//! files as the run goes, so memory does not grow with the simulated duration.
//!
//! Each file is written under a temporary name beside its final one and renamed only once it is
//! complete, so a failed or interrupted run never leaves a half trace under the final name. The
//! files are written by a thread of their own ([`TraceWriter`]), beside the simulation, whose
//! thread encodes each record's JSON.
//!
//! An output path that is a symbolic link is written through to the end of its chain (the
//! temporary file goes beside that final file; [`final_path`]); an existing regular file is
//! replaced and its mode kept; a new file gets 0666 less the umask; any other existing path (a
//! folder, a named pipe, a device, a socket) is refused with [`TraceError::Target`] before the
//! trace starts, checked again before the rename, and left as it is. The MCAP and CSV files are
//! renamed together, all or nothing as far as the filesystem allows ([`TraceWriter::finish`]).
//! A CSV path of [`STDOUT`] (`-`) streams the CSV to stdout.

mod csv_file;
mod mcap_file;
mod pending;
pub mod read;
mod whole;
mod writer;

pub use csv_file::{CsvTrace, STDOUT};
pub use mcap_file::{McapTrace, encode_step};
pub use pending::{FolderProblem, final_path, output_folder};
pub use whole::WholeFile;
pub use writer::{CompletedTrace, TraceWriter, Written, commit_together};

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use crate::scenario::MAX_NODES;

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
/// `[t_k, t_k + Ts)`. Fields a controller does not have are omitted from the trace; values it
/// did not compute at this sample (it output its safe value) are missing: `null` in JSON, an
/// empty cell in CSV, never a zero that looks real.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct StepRecord {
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
    /// Measured position, after the sensor model and its faults (mm); `None` (null) when no
    /// measurement arrived.
    pub x_meas: Option<f64>,
    /// The controller's velocity estimate (mm/s), when it estimates one.
    #[serde(skip_serializing_if = "Reported::is_absent")]
    pub v_est: Reported,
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
    #[serde(skip_serializing_if = "Reported::is_absent")]
    pub sigma1: Reported,
    /// Backstepping error `theta` (mm/s).
    #[serde(skip_serializing_if = "Reported::is_absent")]
    pub theta: Reported,
    /// Robust gain `km` (mm/s^2).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub km: Option<f64>,
    /// Network weights `W` (mm/s^2).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub w: Option<Weights>,
    /// Network output `F_NN = W.Phi` of eq. (19) (mm/s^2).
    #[serde(skip_serializing_if = "Reported::is_absent")]
    pub f_nn: Reported,
    /// The composite law's `lambda_min(Q)` (s: `Q` integrates `phi_f phi_f^T` over time), how
    /// well the data excite every direction of `W`; absent when the law is off.
    #[serde(skip_serializing_if = "Reported::is_absent")]
    pub lambda_min: Reported,
    /// The composite law's excitation gate `g`, in [0, 1]; absent when the law is off.
    #[serde(skip_serializing_if = "Reported::is_absent")]
    pub gate: Reported,
    /// The composite law's prediction error `|zeta| = |Q W - r|` (mm/s: mm/s^2 times s);
    /// absent when the law is off.
    #[serde(skip_serializing_if = "Reported::is_absent")]
    pub zeta: Reported,
    /// With the composite law's model-error regressors, the estimated error of the
    /// controller's `a1`, plant less model (1/s); absent without them.
    #[serde(skip_serializing_if = "Reported::is_absent")]
    pub da1: Reported,
    /// Likewise for `a0` (1/s^2).
    #[serde(skip_serializing_if = "Reported::is_absent")]
    pub da0: Reported,
    /// Likewise for `b0` (mm/(V s^2)).
    #[serde(skip_serializing_if = "Reported::is_absent")]
    pub db0: Reported,
    /// With the composite law's model-error compensation, the correction it added to the
    /// law's `u` before the limits (V); absent without it.
    #[serde(skip_serializing_if = "Reported::is_absent")]
    pub u_model: Reported,
    /// With the composite law's `residual_limit`, 1 when this sample's interval was left out
    /// of the memory (its prediction error `|s y - W.phi|` exceeded the limit), 0 when it was
    /// taken (dimensionless); absent without a limit.
    #[serde(skip_serializing_if = "Reported::is_absent")]
    pub rejected: Reported,
    /// The faults at this sample; omitted when there are none.
    #[serde(skip_serializing_if = "Faults::is_empty")]
    pub faults: Faults,
}

/// A value a controller computes at each sample, if it has it at all.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum Reported {
    /// The controller has no such value (the PID has no `sigma1`): omitted from the trace.
    #[default]
    Absent,
    /// The controller has it but did not compute it at this sample (it output its safe value):
    /// `null` in JSON, an empty cell in CSV.
    Missing,
    /// The value (in the field's unit).
    Value(f64),
}

impl Reported {
    /// `Absent` for `None`, `Missing` if `missing`, else the value.
    pub fn new(value: Option<f64>, missing: bool) -> Self {
        match value {
            None => Self::Absent,
            Some(_) if missing => Self::Missing,
            Some(x) => Self::Value(x),
        }
    }

    /// For a value only some runs have (the composite law's, or one of its options'): `Absent`
    /// when the run has none (`present` false); else `Missing` where the controller computed
    /// none at this sample (`None`, or `missing`), so that a CSV keeps the column, else the
    /// value.
    pub fn when(present: bool, value: Option<f64>, missing: bool) -> Self {
        match value {
            _ if !present => Self::Absent,
            Some(x) if !missing => Self::Value(x),
            _ => Self::Missing,
        }
    }

    /// Whether the controller has no such value.
    pub fn is_absent(&self) -> bool {
        matches!(self, Self::Absent)
    }

    /// The value, if there is one at this sample.
    pub fn value(self) -> Option<f64> {
        match self {
            Self::Value(x) => Some(x),
            Self::Absent | Self::Missing => None,
        }
    }
}

impl Serialize for Reported {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        match self {
            Self::Value(x) => serializer.serialize_f64(*x),
            Self::Absent | Self::Missing => serializer.serialize_none(),
        }
    }
}

/// The faults of one sample, as bits (an integer in the trace, 0 = none): what the sensor and
/// the actuator suffered, and whether the controller output its safe value.
///
/// | bit | value | name | meaning |
/// | --- | --- | --- | --- |
/// | 0 | 1 | `stuck` | the encoder held its last reading (`[sensor.faults] stuck`) |
/// | 1 | 2 | `spike` | a spike was added to the measured position |
/// | 2 | 4 | `sensor_nan` | the measurement arrived as NaN |
/// | 3 | 8 | `sensor_missing` | no measurement arrived |
/// | 4 | 16 | `actuator_saturated` | the applied voltage was stuck at a set value |
/// | 5 | 32 | `actuator_dead` | the applied voltage was 0 V (a dead actuator) |
/// | 6 | 64 | `fault_input` | the controller output its safe value: an input was not finite or missing |
/// | 7 | 128 | `fault_numeric` | the controller output its safe value: a computed value was not finite |
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct Faults(pub u8);

impl Faults {
    /// The encoder held its last reading.
    pub const STUCK: Self = Self(1 << 0);
    /// A spike was added to the measured position.
    pub const SPIKE: Self = Self(1 << 1);
    /// The measurement arrived as NaN.
    pub const SENSOR_NAN: Self = Self(1 << 2);
    /// No measurement arrived.
    pub const SENSOR_MISSING: Self = Self(1 << 3);
    /// The applied voltage was stuck at a set value.
    pub const ACTUATOR_SATURATED: Self = Self(1 << 4);
    /// The applied voltage was 0 V.
    pub const ACTUATOR_DEAD: Self = Self(1 << 5);
    /// The controller output its safe value: an input was not finite, or missing.
    pub const FAULT_INPUT: Self = Self(1 << 6);
    /// The controller output its safe value: a computed value was not finite.
    pub const FAULT_NUMERIC: Self = Self(1 << 7);

    /// Whether no fault happened.
    pub fn is_empty(&self) -> bool {
        self.0 == 0
    }

    /// Whether every fault of `other` happened.
    pub fn contains(self, other: Self) -> bool {
        self.0 & other.0 == other.0
    }

    /// `other` added if `on`.
    #[must_use]
    pub fn with(self, other: Self, on: bool) -> Self {
        if on { Self(self.0 | other.0) } else { self }
    }

    /// Whether the controller output its safe value.
    pub fn is_safe_output(self) -> bool {
        self.0 & (Self::FAULT_INPUT.0 | Self::FAULT_NUMERIC.0) != 0
    }
}

impl Serialize for Faults {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.serialize_u8(self.0)
    }
}

/// The network weights `W` of one sample (mm/s^2), up to [`MAX_NODES`] of them, held by
/// value so that a record can be handed to the trace writer; serialized as an array.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Weights {
    len: usize,
    values: [f64; MAX_NODES],
}

impl Weights {
    /// The weights `w`; `None` when there are more than [`MAX_NODES`] of them.
    pub fn new(w: &[f64]) -> Option<Self> {
        let mut values = [0.0; MAX_NODES];
        values.get_mut(..w.len())?.copy_from_slice(w);
        Some(Self {
            len: w.len(),
            values,
        })
    }

    /// The weights.
    pub fn as_slice(&self) -> &[f64] {
        &self.values[..self.len]
    }
}

impl Serialize for Weights {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        self.as_slice().serialize(serializer)
    }
}

/// The field names of [`StepRecord`], in order (`w` stands for the array).
pub const STEP_FIELDS: [&str; 27] = [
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
    "lambda_min",
    "gate",
    "zeta",
    "da1",
    "da0",
    "db0",
    "u_model",
    "rejected",
    "faults",
];

/// The JSON Schema of `usm.Step`, with every field's unit in its description.
pub fn step_schema() -> serde_json::Value {
    let number = |d: &str| serde_json::json!({ "type": "number", "description": d });
    // null: not computed at this sample (a fault), or, for x_meas, no measurement arrived.
    let nullable = |d: &str| serde_json::json!({ "type": ["number", "null"], "description": d });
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
            "x_meas": nullable("measured position (mm); null: no measurement arrived"),
            "v_est": nullable("controller's velocity estimate (mm/s); null: not computed"),
            "e": number("tracking error x - x_d (mm)"),
            "u": number("control applied to the plant, after the actuator (V)"),
            "u_cmd": number("controller's command, before the actuator (V)"),
            "friction": number("friction force F (mm/s^2)"),
            "disturbance": number("disturbance d (mm/s^2)"),
            "sigma1": nullable("sliding variable sigma1, eq. (8) (mm); null: not computed"),
            "theta": nullable("backstepping error theta (mm/s); null: not computed"),
            "km": number("robust gain km (mm/s^2)"),
            "w": { "type": "array", "items": { "type": "number" },
                   "description": "network weights W (mm/s^2)" },
            "f_nn": nullable("network output W.Phi (mm/s^2); null: not computed"),
            "lambda_min": nullable("composite law: smallest eigenvalue of the regressor \
                memory Q (s), omitted when the law is off; null: not computed at this sample"),
            "gate": nullable("composite law: excitation gate, 0 to 1 (dimensionless), omitted \
                when the law is off; null: not computed at this sample"),
            "zeta": nullable("composite law: norm of the prediction error Q W - r (mm/s), \
                omitted when the law is off; null: not computed at this sample"),
            "da1": nullable("composite law's model-error regressors: estimated error of the \
                controller's a1, plant less model (1/s), omitted without them; null: not \
                computed at this sample"),
            "da0": nullable("composite law's model-error regressors: estimated error of the \
                controller's a0, plant less model (1/s^2), omitted without them; null: not \
                computed at this sample"),
            "db0": nullable("composite law's model-error regressors: estimated error of the \
                controller's b0, plant less model (mm/(V s^2)), omitted without them; null: \
                not computed at this sample"),
            "u_model": nullable("composite law's model-error compensation: the correction \
                added to the law's u before the limits (V), omitted without it; null: not \
                computed at this sample"),
            "rejected": { "type": ["number", "null"], "enum": [0.0, 1.0, null],
                "description": "composite law's residual_limit: 1 when the sample's interval was \
                left out of the memory (its prediction error exceeded the limit), 0 when it was \
                taken (dimensionless), omitted without a limit; null: not computed at this \
                sample" },
            "faults": { "type": "integer", "minimum": 1, "maximum": 255,
                        "description": "faults at this sample, bits (omitted when none): \
                            1 encoder stuck, 2 spike, 4 measurement NaN, 8 measurement missing, \
                            16 actuator stuck at a voltage, 32 actuator dead, \
                            64 controller safe output on a bad input, \
                            128 controller safe output on a numeric fault" },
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
        "description": "Scores of a run over its controller samples.",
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
            "fault_samples": { "type": "object",
                               "description": "samples with each injected fault",
                               "additionalProperties": { "type": "integer" } },
            "w": { "type": "array", "items": { "type": "number" },
                   "description": "final network weights (mm/s^2)" },
            "km": number("final robust gain (mm/s^2)"),
            "move": { "type": "object",
                      "description": "scores of the move, when the reference ends at rest \
                          away from its start (omitted otherwise); times from the \
                          reference's departure t_start",
                      "properties": {
                          "start": number("reference position at t = 0 (mm)"),
                          "target": number("position the reference holds at the end (mm)"),
                          "band": number("settling band (mm)"),
                          "t_start": number("time the reference leaves its start (s)"),
                          "move_time": number("time from t_start until the reference holds \
                              its target (s)"),
                          "settling_time": { "type": ["number", "null"],
                              "description": "time from t_start until |x - target| <= band \
                                  to the end (s); null: not settled by the end of the run" },
                          "overshoot": number("farthest x passes the target, in the \
                              direction of the move (mm)"),
                          "overshoot_pct": number("overshoot as a percentage of \
                              |target - start| (%)"),
                          "final_error": number("x - target at the last sample (mm)"),
                      },
                      "required": ["start", "target", "band", "t_start", "move_time",
                                   "settling_time", "overshoot", "overshoot_pct",
                                   "final_error"] },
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
    /// An output path cannot take a trace: not a regular file, or its folder cannot take a new
    /// file. Found before the trace is started (and checked again before it is renamed).
    #[error("cannot create the trace {path}: {reason}")]
    Target {
        /// The path as given (and where its symbolic links lead).
        path: String,
        /// Why, in words.
        reason: String,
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
    /// The thread that writes the trace could not be started.
    #[error("cannot start the trace writer: {0}")]
    Thread(std::io::Error),
    /// The thread that writes the trace stopped before the trace was complete (it panicked).
    #[error("cannot write {files}: the trace writer stopped before the trace was complete")]
    WriterStopped {
        /// The trace files.
        files: String,
    },
}

impl TraceError {
    /// The MCAP writer's error on `path`; an I/O error keeps the system's reason (the writer's own
    /// message for it does not say it).
    fn from_mcap(path: &std::path::Path, source: mcap::McapError) -> Self {
        match source {
            mcap::McapError::Io(source) => TraceError::Io {
                path: path.to_owned(),
                source,
            },
            source => TraceError::Mcap {
                path: path.to_owned(),
                source,
            },
        }
    }
}

/// How the MCAP trace's chunks are compressed, `[trace] compression`.
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "kebab-case")]
pub enum Compression {
    /// Zstandard (`"zstd"`, the default, at level 1): files about 40 % smaller than LZ4's, as
    /// fast to write beside the simulation.
    #[default]
    Zstd,
    /// LZ4 (`"lz4"`): the fastest to compress and to read.
    Lz4,
    /// None (`"none"`): the largest files.
    None,
}

impl Compression {
    /// The name scenario files use.
    pub fn name(self) -> &'static str {
        match self {
            Compression::Zstd => "zstd",
            Compression::Lz4 => "lz4",
            Compression::None => "none",
        }
    }

    /// The level a trace uses when the scenario gives none: zstd's 1 (its fastest level that
    /// the MCAP writer can ask for) and LZ4's 0 (fast mode; higher levels are LZ4-HC).
    pub fn default_level(self) -> u32 {
        match self {
            Compression::Zstd => 1,
            Compression::Lz4 | Compression::None => 0,
        }
    }
}

/// The MCAP writer's settings: chunk compression, its level, and the chunk size.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct McapOptions {
    /// Chunk compression.
    pub compression: Compression,
    /// Compression level (zstd 1..=22; LZ4 0 fast, 1..=12 high compression; ignored for none).
    pub level: u32,
    /// Target uncompressed size of a chunk (bytes).
    pub chunk_size: u64,
}

/// The default chunk size: 1 MiB (uncompressed), the `mcap` writer's own. Larger chunks
/// compress no better with LZ4 (its blocks are 64 KiB) and make seeking coarser.
pub const DEFAULT_CHUNK_SIZE: u64 = 1 << 20;

impl Default for McapOptions {
    fn default() -> Self {
        let compression = Compression::default();
        Self {
            compression,
            level: compression.default_level(),
            chunk_size: DEFAULT_CHUNK_SIZE,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metrics::MetricsAccumulator;

    /// A value only some runs have: absent in a run without it whatever the sample says;
    /// in a run with it, missing where the controller computed none or was at fault.
    #[test]
    fn a_value_of_some_runs_is_absent_missing_or_itself() {
        use Reported::{Absent, Missing, Value};
        for (present, value, missing, expected) in [
            (false, Some(2.0), false, Absent),
            (false, None, true, Absent),
            (true, Some(2.0), false, Value(2.0)),
            (true, Some(2.0), true, Missing),
            (true, None, false, Missing),
            (true, None, true, Missing),
        ] {
            assert_eq!(
                Reported::when(present, value, missing),
                expected,
                "{present} {value:?} {missing}"
            );
        }
    }

    pub(super) fn record(k: usize, w: &[f64]) -> StepRecord {
        let t = k as f64 * 1e-3;
        StepRecord {
            t,
            x_ref: t.sin(),
            v_ref: t.cos(),
            a_ref: -t.sin(),
            x: 0.9 * t.sin(),
            v: 0.9 * t.cos(),
            x_meas: Some(0.9 * t.sin()),
            v_est: Reported::Absent,
            e: -0.1 * t.sin(),
            u: 0.1 * k as f64,
            u_cmd: 0.1 * k as f64,
            friction: -1.0,
            disturbance: 0.0,
            sigma1: Reported::Value(1.0 / 3.0),
            theta: Reported::Value(-2.5),
            km: Some(0.01),
            w: Weights::new(w),
            f_nn: Reported::Value(1.5),
            lambda_min: Reported::Absent,
            gate: Reported::Absent,
            zeta: Reported::Absent,
            da1: Reported::Absent,
            da0: Reported::Absent,
            db0: Reported::Absent,
            u_model: Reported::Absent,
            rejected: Reported::Absent,
            faults: Faults::default(),
        }
    }

    #[test]
    fn mcap_trace_reads_back_with_its_schema_channels_metadata_and_messages() {
        let dir = tempfile::tempdir().expect("temp dir");
        let path = dir.path().join("run.mcap");
        let w = [1.0, -2.0, 0.5];
        let mut trace = McapTrace::create(&path, r#"{"name":"test"}"#, &McapOptions::default())
            .expect("create");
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

    /// The hand-written encoder writes exactly the bytes of serde_json's `Serialize` of the
    /// record: for every combination of optional fields, and for awkward numbers (zero of both
    /// signs, subnormals, the extremes, integers, non-finite values, which JSON has as null).
    #[test]
    fn encode_step_is_serde_json_to_the_byte() {
        let awkward = [
            0.0,
            -0.0,
            5e-324,
            -2.2250738585072014e-308,
            f64::MAX,
            f64::MIN_POSITIVE,
            1.0,
            -3.0,
            1e21,
            1e-7,
            0.1 + 0.2,
            std::f64::consts::PI,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ];
        let mut buffer = Vec::new();
        for k in 0..1024_usize {
            let pick = |i: usize| awkward[(k * 7 + i * 3) % awkward.len()];
            let some = |bit: usize, x: f64| (k >> bit & 1 == 1).then_some(x);
            // Absent, missing, or a value, by two bits of k.
            let reported = |bit: usize, x: f64| match (k >> bit & 1, k >> (bit + 4) & 1) {
                (0, _) => Reported::Absent,
                (1, 0) => Reported::Value(x),
                _ => Reported::Missing,
            };
            let w: Vec<f64> = (0..k % 9).map(pick).collect();
            let mut r = record(k, &w);
            r.x = pick(0);
            r.e = pick(1);
            r.u = pick(2);
            r.friction = pick(3);
            r.v_est = reported(0, pick(4));
            r.sigma1 = reported(1, pick(5));
            r.theta = reported(2, pick(6));
            r.km = some(3, pick(7));
            r.f_nn = reported(4, pick(8));
            // the composite law's values: absent, a value or missing, by k's base-3 digits
            let ternary = |digit: u32, x: f64| match k / 3_usize.pow(digit) % 3 {
                0 => Reported::Absent,
                1 => Reported::Value(x),
                _ => Reported::Missing,
            };
            r.lambda_min = ternary(1, pick(10));
            r.gate = ternary(2, pick(11));
            r.zeta = ternary(3, pick(12));
            r.da1 = ternary(4, pick(13));
            r.da0 = ternary(5, pick(14));
            r.db0 = ternary(6, pick(15));
            r.u_model = ternary(0, pick(16));
            r.rejected = ternary(7, [0.0, 1.0][k % 2]);
            r.x_meas = (k % 5 != 0).then(|| pick(9));
            if k >> 5 & 1 == 1 {
                r.w = None;
            }
            if k >> 6 & 1 == 1 {
                // Every width of the integer: 1, 2 and 3 digits.
                r.faults = Faults([1, 64, 255, 8, 130, 37][k % 6]);
            }
            buffer.clear();
            encode_step(&r, &mut buffer).expect("encodes");
            let expected = serde_json::to_vec(&r).expect("serde_json");
            assert_eq!(
                String::from_utf8_lossy(&buffer),
                String::from_utf8_lossy(&expected),
                "record {k}"
            );
        }
    }

    /// A trace writer dropped before `finish` (a failed or interrupted run) leaves no file;
    /// finished, it writes both, with every record in order.
    #[test]
    fn trace_writer_commits_only_when_finished() {
        let dir = tempfile::tempdir().expect("temp dir");
        let (mcap, csv) = (dir.path().join("a.mcap"), dir.path().join("a.csv"));
        let w = [1.0, 2.0];
        let options = McapOptions::default();
        {
            let mut writer = TraceWriter::start(Some(&mcap), Some(&csv), "{}", &options)
                .expect("starts")
                .expect("two files");
            for k in 0..2000 {
                writer.push(k as u64, record(k, &w)).expect("queued");
            }
        }
        assert_eq!(std::fs::read_dir(dir.path()).expect("dir").count(), 0);

        let mut writer = TraceWriter::start(Some(&mcap), Some(&csv), "{}", &options)
            .expect("starts")
            .expect("two files");
        for k in 0..2000 {
            writer.push(k as u64 * 1000, record(k, &w)).expect("queued");
        }
        let metrics = MetricsAccumulator::new(1e-3, 0.0).finish(None, None);
        let written = writer.finish(2_000_000, &metrics).expect("finishes");
        assert_eq!(written.mcap.as_deref(), Some(mcap.as_path()));
        assert_eq!(written.csv.as_deref(), Some(csv.as_path()));
        assert_eq!(std::fs::read_dir(dir.path()).expect("dir").count(), 2);
        let bytes = std::fs::read(&mcap).expect("read");
        let times: Vec<u64> = mcap::MessageStream::new(&bytes)
            .expect("stream")
            .map(|m| m.expect("message"))
            .filter(|m| m.channel.topic == STEP_TOPIC)
            .map(|m| m.log_time)
            .collect();
        assert_eq!(times, (0..2000).map(|k| k * 1000).collect::<Vec<u64>>());
        let rows = std::fs::read_to_string(&csv).expect("read").lines().count();
        assert_eq!(rows, 2001, "a header and 2000 rows");
        assert!(
            TraceWriter::start(None, None, "{}", &options)
                .expect("nothing to start")
                .is_none()
        );
    }

    #[test]
    fn an_unfinished_trace_leaves_nothing_behind() {
        let dir = tempfile::tempdir().expect("temp dir");
        let path = dir.path().join("half.mcap");
        {
            let mut trace =
                McapTrace::create(&path, "{}", &McapOptions::default()).expect("create");
            trace.write_step(0, &record(0, &[0.0])).expect("write");
            let mut csv = CsvTrace::create(&dir.path().join("half.csv")).expect("create");
            csv.write_step(&record(0, &[0.0])).expect("write");
            // Dropped without finish: a failed run.
        }
        assert_eq!(std::fs::read_dir(dir.path()).expect("dir").count(), 0);
    }

    #[test]
    fn unwritable_path_is_an_error_that_names_it() {
        let err = McapTrace::create(
            std::path::Path::new("/nonexistent-dir/x.mcap"),
            "{}",
            &McapOptions::default(),
        )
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
                "t,x_ref,v_ref,a_ref,x,v,x_meas,e,u,u_cmd,friction,disturbance,sigma1,theta,km,w0,w1,f_nn,faults"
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
