//! What a trace holds: one [`StepRecord`] per kept sample, and the JSON Schemas of its
//! messages (docs/design.md §5).

use serde::Serialize;
use usm_scenario::MAX_NODES;

use crate::faults::Faults;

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

/// A record of sample `k` with the weights `w`, for the tests of the trace files.
#[cfg(test)]
pub(crate) fn example(k: usize, w: &[f64]) -> StepRecord {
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
