//! The scenario file (DESIGN.md §4): one schema for TOML and JSON, unknown keys rejected.
//!
//! Each section deserializes straight into the settings type of the crate that owns it
//! (`usm_plant::PlantParams`, `ismc_nn::IsmcNnConfig`, ...), so every field is defined, documented
//! and defaulted in one place. The scenario is generic over the network's node count `N`, which
//! the file fixes by the length of `controller.ismc-nn.l`.

use ismc_nn::{IsmcNnConfig, PidConfig};
use serde::{Deserialize, Serialize};
use usm_plant::{
    ActuatorParams, DisturbanceConfig, PlantParams, ReferenceConfig, SensorParams, SimConfig,
};

/// The most network nodes a scenario may ask for.
pub const MAX_NODES: usize = 8;

/// Which controller drives the plant.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum ControllerKind {
    /// ISMC with the jump-basis network, eq. (22) with eq. (20), (21), (25).
    IsmcNn,
    /// The paper's ISMC baseline: the `[controller.ismc-nn]` settings with `L = 0`.
    Ismc,
    /// The PID baseline of `[controller.pid]`.
    Pid,
}

impl ControllerKind {
    /// The name used in scenario files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            ControllerKind::IsmcNn => "ismc-nn",
            ControllerKind::Ismc => "ismc",
            ControllerKind::Pid => "pid",
        }
    }
}

impl std::fmt::Display for ControllerKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// `[controller]`: which controller `run` uses, and the settings of each controller the scenario
/// can be run with (`compare` runs several).
///
/// ```toml
/// [controller]
/// kind = "ismc-nn"            # or "ismc" (the same settings with L = 0), or "pid"
///
/// [controller.ismc-nn]        # ismc_nn::IsmcNnConfig: ts, k1, k2, xi1, xi2, l, gamma, ...
/// k1 = 10.0
/// # ... model = { a1, a0, b0 } defaults to the plant's: mismatch is a one-line change
///
/// [controller.pid]            # ismc_nn::PidConfig: ts, kp, ki, kd, ...
/// kp = 20.0
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerSection<const N: usize> {
    /// The controller `run` uses.
    pub kind: ControllerKind,
    /// Settings of ISMC-NN, and of ISMC (which zeroes `l`, `lambda` and `w0`). The sample time
    /// `ts` (s) is the loop's.
    #[serde(rename = "ismc-nn", default, skip_serializing_if = "Option::is_none")]
    pub ismc_nn: Option<IsmcNnConfig<f64, N>>,
    /// Settings of the PID baseline.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pid: Option<PidConfig<f64>>,
}

/// `[trace]`: what the trace keeps.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TraceConfig {
    /// Keep every `every`-th controller sample (>= 1); default 1 (all). The metrics always use
    /// every sample.
    pub every: u64,
}

impl Default for TraceConfig {
    fn default() -> Self {
        Self { every: 1 }
    }
}

/// `[metrics]`: how the run is scored (DESIGN.md §5).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MetricsConfig {
    /// Time from which `e_ss` takes the band of the error (s), finite and >= 0; default 1.
    pub t_settle: f64,
}

impl Default for MetricsConfig {
    fn default() -> Self {
        Self { t_settle: 1.0 }
    }
}

/// A whole scenario file with network node count `N`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario<const N: usize> {
    /// The scenario's name; default: the file's stem.
    #[serde(default)]
    pub name: String,
    /// Simulated duration (s), finite and > 0. The run has `duration / Ts + 1` samples.
    pub duration: f64,
    /// Seed of every random stream in the run (sensor noise, random disturbances); default 0.
    #[serde(default)]
    pub seed: u64,
    /// `[plant]`: eq. (1) and `[plant.friction]`; defaults to eq. (26) without friction.
    #[serde(default)]
    pub plant: PlantParams,
    /// `[disturbance]`: `d(t)` of eq. (1); default none.
    #[serde(default)]
    pub disturbance: DisturbanceConfig,
    /// `[reference]`: the trajectory `x_d(t)`; default `sin(2 pi t)` mm.
    #[serde(default)]
    pub reference: ReferenceConfig,
    /// `[sensor]`: what the controller measures; default exact position and velocity.
    #[serde(default)]
    pub sensor: SensorParams,
    /// `[actuator]`: the amplifier between controller and plant; default ideal.
    #[serde(default)]
    pub actuator: ActuatorParams,
    /// `[controller]`: which controller, and the settings of each.
    pub controller: ControllerSection<N>,
    /// `[sim]`: the integrator; default RK4 with 10 substeps per sample.
    #[serde(default)]
    pub sim: SimConfig,
    /// `[trace]`: decimation of the trace.
    #[serde(default)]
    pub trace: TraceConfig,
    /// `[metrics]`: scoring.
    #[serde(default)]
    pub metrics: MetricsConfig,
}

impl<const N: usize> Scenario<N> {
    /// Fills in every default that depends on other fields, so that the scenario printed by
    /// `check` and stored in a trace is complete and re-runs identically:
    /// the name (from `stem`), the controllers' nominal models (the plant's), and the
    /// integrator's defaults.
    pub fn resolve(&mut self, stem: &str) {
        if self.name.is_empty() {
            self.name = stem.to_owned();
        }
        let plant_model = ismc_nn::NominalModel {
            a1: self.plant.a1,
            a0: self.plant.a0,
            b0: self.plant.b0,
        };
        if let Some(c) = self.controller.ismc_nn.as_mut() {
            c.model.get_or_insert(plant_model);
        }
        // The loop's sample time is the controller's that `controller.kind` names.
        let ts = match self.controller.kind {
            ControllerKind::Pid => self.controller.pid.map(|c| c.ts),
            ControllerKind::IsmcNn | ControllerKind::Ismc => self.controller.ismc_nn.map(|c| c.ts),
        };
        if let Some(ts) = ts.filter(|ts| ts.is_finite() && *ts > 0.0) {
            self.sim = self.sim.resolved(ts);
        }
    }
}
