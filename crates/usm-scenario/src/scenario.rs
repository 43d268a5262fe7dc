//! The scenario file (docs/design.md §4): one schema for TOML and JSON, unknown keys rejected.
//!
//! Each section deserializes straight into the settings type of the crate that owns it
//! (`usm_plant::PlantParams`, `ismc_nn::IsmcNnConfig`, ...), so every field is defined, documented
//! and defaulted in one place. The scenario is generic over the network's node count `N`, which
//! the file fixes by the length of `controller.ismc-nn.l`.

use ismc_nn::PidConfig;
use serde::{Deserialize, Serialize};
use std::path::Path;

use crate::composite_section::{IsmcNnNodes, IsmcNnSection};
pub use crate::trace_settings::TraceConfig;
use usm_plant::{
    ActuatorParams, DisturbanceConfig, IntegratorKind, PlantParams, Reference, ReferenceConfig,
    SensorParams, SimConfig, Trajectory,
};

pub use crate::nodes::MAX_NODES;

/// Which controller drives the plant.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize, schemars::JsonSchema)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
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

impl ControllerKind {
    /// Every controller, in the order of their names.
    pub const ALL: [ControllerKind; 3] = [
        ControllerKind::IsmcNn,
        ControllerKind::Ismc,
        ControllerKind::Pid,
    ];
}

impl std::str::FromStr for ControllerKind {
    type Err = String;

    /// The controller named `name` ([`ControllerKind::name`]), exactly.
    fn from_str(name: &str) -> Result<Self, String> {
        Self::ALL
            .into_iter()
            .find(|k| k.name() == name)
            .ok_or_else(|| format!("`{name}` is not a controller: expected ismc-nn, ismc or pid"))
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
/// preset = "paper"            # the paper's gains (section IV-B); each key below overrides
/// k1 = 10.0
/// # ... model = { a1, a0, b0 } defaults to the plant's: mismatch is a one-line change
///
/// [controller.pid]            # ismc_nn::PidConfig: ts, kp, ki, kd, ...
/// preset = "paper"            # the pole-placement PID of configs/paper-pid.toml
/// kp = 200.0
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(
    deny_unknown_fields,
    bound(deserialize = "S: crate::preset::ReadSection")
)]
#[schemars(rename = "ControllerSection", bound = "")]
pub struct ControllerSection<S = IsmcNnNodes> {
    /// The controller `run` uses.
    pub kind: ControllerKind,
    /// Settings of ISMC-NN, and of ISMC (which zeroes `l`, `lambda` and `w0`). The sample time
    /// `ts` is the loop's. `k1, k2, xi1, xi2, l, gamma` are required, or
    /// `preset = "paper"` fills the paper's gains of section IV-B
    /// (see [`crate::preset::paper_ismc_nn`]); a key the section gives wins over the preset's.
    /// Its `composite` table turns on the composite law (see [`crate::composite_section`]).
    #[schemars(schema_with = "crate::preset::ismc_nn_schema::<3>")]
    #[serde(
        rename = "ismc-nn",
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "S::read_section"
    )]
    pub ismc_nn: Option<S>,
    /// Settings of the PID baseline. `kp, ki, kd, derivative_setpoint_weight` are required, or
    /// `preset = "paper"` fills the pole-placement PID of `configs/paper-pid.toml` (see
    /// [`crate::preset::paper_pid`]); a key the section gives wins over the preset's.
    #[schemars(schema_with = "crate::preset::pid_schema")]
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "crate::preset::pid"
    )]
    pub pid: Option<PidConfig<f64>>,
}

/// `[metrics]`: how the run is scored (docs/design.md §5).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct MetricsConfig {
    /// Time from which `e_ss` takes the band of the error (s), finite and >= 0; default 1.
    pub t_settle: f64,
    /// Settling band of a move (mm), finite and > 0: the settling time is the time from the
    /// reference's departure until the true position stays within `band` of the target to the
    /// end of the run. Used only when the reference is a move (it ends at rest away from its
    /// start, as `kind = "point-to-point"` does); default: 1 % of the move's length.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub band: Option<f64>,
}

impl Default for MetricsConfig {
    fn default() -> Self {
        Self {
            t_settle: 1.0,
            band: None,
        }
    }
}

/// A whole scenario file.
///
/// `N` is the network's node count, the length of `controller.ismc-nn.l`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(
    deny_unknown_fields,
    bound(deserialize = "S: crate::preset::ReadSection")
)]
#[schemars(rename = "Scenario", bound = "")]
pub struct Scenario<S = IsmcNnNodes> {
    /// The scenario's name; default: the file's stem.
    #[serde(default)]
    pub name: String,
    /// Simulated duration (s), finite and > 0. The run has `duration / Ts + 1` samples.
    pub duration: f64,
    /// Seed of every random stream in the run (sensor noise, random disturbances); default 0.
    #[serde(default)]
    pub seed: u64,
    /// `[plant]`: eq. (1) and `[plant.friction]`; defaults to eq. (26) without friction.
    #[serde(default, deserialize_with = "usm_plant::serde_table::table")]
    pub plant: PlantParams,
    /// `[disturbance]`: `d(t)` of eq. (1); default none.
    #[serde(default)]
    pub disturbance: DisturbanceConfig,
    /// `[reference]`: the trajectory `x_d(t)`; default `sin(2 pi t)` mm.
    #[serde(default)]
    pub reference: ReferenceConfig,
    /// `[sensor]`: what the controller measures; default exact position and velocity.
    #[serde(default, deserialize_with = "usm_plant::serde_table::table")]
    pub sensor: SensorParams,
    /// `[actuator]`: the amplifier between controller and plant; default ideal.
    #[serde(default, deserialize_with = "usm_plant::serde_table::table")]
    pub actuator: ActuatorParams,
    /// `[controller]`: which controller, and the settings of each.
    pub controller: ControllerSection<S>,
    /// `[sim]`: the integrator; default RK4 with 10 substeps per sample.
    #[serde(default, deserialize_with = "usm_plant::serde_table::table")]
    pub sim: SimConfig,
    /// `[trace]`: decimation of the trace.
    #[serde(default, deserialize_with = "usm_plant::serde_table::table")]
    pub trace: TraceConfig,
    /// `[metrics]`: scoring.
    #[serde(default, deserialize_with = "usm_plant::serde_table::table")]
    pub metrics: MetricsConfig,
    /// `[sweep]`: the Monte Carlo or grid study `usm-cli sweep` runs on this scenario; ignored
    /// by `run`, `compare` and `analyze`; default none.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "usm_plant::serde_table::optional_table"
    )]
    pub sweep: Option<SweepSection>,
}

/// `[sweep]`: what `usm-cli sweep` varies and how often (its flags override each key).
///
/// ```toml
/// [sweep]
/// samples = 64                 # Monte Carlo samples
/// seed = 1                     # seeds the draws of the parameters (not the scenario's noise)
/// controllers = "ismc-nn, ismc, pid"
///
/// [sweep.vary]                 # key path = distribution
/// "plant.b0" = "uniform(-20%, +20%)"      # +/-20 % of the scenario's value
/// "plant.friction.alpha0" = "normal(250, 50)"
/// "controller.ismc-nn.k1" = "[5, 10, 20]"
/// ```
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SweepSection {
    /// Number of Monte Carlo samples (dimensionless), >= 1; default 100. With `grid = true`
    /// the samples are the lists' Cartesian product, and a `samples` given must equal its size.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(range(min = 1))]
    pub samples: Option<u64>,
    /// Seed of the parameters' draws (dimensionless); default 0. Sample `i`'s values depend on
    /// this seed and `i` only; the scenario's own `seed` still drives its noise.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
    /// The controllers each sample runs under, as one text of names separated by commas
    /// (`"ismc-nn, ismc, pid"`, as `--controllers` takes them) or a list of names
    /// (`["ismc-nn", "pid"]`); default: every one the scenario has settings for,
    /// `controller.kind` first (as `compare`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub controllers: Option<ControllerNames>,
    /// Enumerate every combination of the listed values instead of drawing at random; default
    /// false. Every distribution must then be a list.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub grid: Option<bool>,
    /// The varied settings: key path (as `--set` takes it) = distribution, one of
    /// `uniform(a, b)`, `normal(mean, std)`, `log-uniform(a, b)` (0 < a <= b) or a list
    /// `[v1, v2, ...]`, in the key's own unit; bounds written with `%` (`uniform(-20%, +20%)`,
    /// `[-10%, 0%, 10%]`) are relative: the scenario's value times (1 + x/100). Default none.
    #[serde(default, skip_serializing_if = "std::collections::BTreeMap::is_empty")]
    pub vary: std::collections::BTreeMap<String, String>,
}

/// `[sweep] controllers`: names separated by commas in one text, or a list of names.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(untagged)]
pub enum ControllerNames {
    /// `"ismc-nn, ismc, pid"`.
    Text(String),
    /// `["ismc-nn", "pid"]`.
    List(Vec<String>),
}

impl ControllerNames {
    /// The names as one text separated by commas, as `--controllers` takes them.
    pub fn joined(&self) -> String {
        match self {
            Self::Text(text) => text.clone(),
            Self::List(names) => names.join(","),
        }
    }
}

impl<const N: usize> Scenario<IsmcNnSection<N>> {
    /// The scenario with its `[controller.ismc-nn]` section held at any node count: `nodes` is
    /// the variant of [`IsmcNnNodes`] for `N` (`Nodes::N3` for `N = 3`).
    pub fn erase(self, nodes: fn(IsmcNnSection<N>) -> IsmcNnNodes) -> Scenario {
        let Scenario {
            name,
            duration,
            seed,
            plant,
            disturbance,
            reference,
            sensor,
            actuator,
            controller,
            sim,
            trace,
            metrics,
            sweep,
        } = self;
        Scenario {
            name,
            duration,
            seed,
            plant,
            disturbance,
            reference,
            sensor,
            actuator,
            controller: ControllerSection {
                kind: controller.kind,
                ismc_nn: controller.ismc_nn.map(nodes),
                pid: controller.pid,
            },
            sim,
            trace,
            metrics,
            sweep,
        }
    }
}

impl Scenario {
    /// Fills in every default that depends on other fields, so that the scenario printed by
    /// `check` and stored in a trace is complete and re-runs identically. The one place where
    /// these defaults live; the runner applies it too.
    ///
    /// - `name`: `stem` (the file's stem) when empty;
    /// - `controller.ismc-nn.model`: the plant's `a1, a0, b0` (so mismatch is a one-line change);
    /// - each controller's `u_min`, `u_max`: the actuator's, when the controller sets neither
    ///   (so that its anti-windup knows the limits the amplifier imposes);
    /// - `[sim]`: every default of its integrator; for RK4, `max_speed` (up to which the substep
    ///   is checked against the friction's stiffness) is twice the reference's peak speed, at
    ///   least 10 mm/s. `base_dir` is where a CSV reference's relative path starts.
    pub fn resolve(&mut self, stem: &str, base_dir: &Path) {
        let config = self.reference.clone();
        let built = std::cell::OnceCell::new();
        self.resolve_with(stem, || {
            built
                .get_or_init(|| config.build_with_base(base_dir).ok())
                .as_ref()
        });
    }

    /// [`Scenario::resolve`] with the reference built by `reference` (`None` when it is
    /// invalid), called only when a default needs it: so that a caller that builds the
    /// reference anyway reads a CSV reference once.
    pub fn resolve_with<'a>(
        &mut self,
        stem: &str,
        reference: impl FnOnce() -> Option<&'a Trajectory>,
    ) {
        if self.name.is_empty() {
            self.name = stem.to_owned();
        }
        let plant_model = ismc_nn::NominalModel {
            a1: self.plant.a1,
            a0: self.plant.a0,
            b0: self.plant.b0,
        };
        let (u_min, u_max) = (self.actuator.u_min, self.actuator.u_max);
        if let Some(section) = self.controller.ismc_nn.as_mut() {
            crate::nodes::with_nodes!(section, c => {
                c.model.get_or_insert(plant_model);
                if c.u_min.is_none() && c.u_max.is_none() {
                    (c.u_min, c.u_max) = (u_min, u_max);
                }
            });
        }
        if let Some(c) = self.controller.pid.as_mut()
            && c.u_min.is_none()
            && c.u_max.is_none()
        {
            (c.u_min, c.u_max) = (u_min, u_max);
        }
        let Some(ts) = self.sample_time().filter(|ts| ts.is_finite() && *ts > 0.0) else {
            return;
        };
        if self.sim.integrator == IntegratorKind::Rk4
            && self.sim.max_speed.is_none()
            && let Some(peak) = self.reference_peak_speed(reference, ts)
        {
            let bound = significant3(2.0 * peak);
            self.sim.max_speed = Some(usm_plant::integrate::DEFAULT_MAX_SPEED.max(bound));
        }
        self.sim = self.sim.resolved(ts);
    }

    /// The CSV file the reference reads (`[reference] kind = "csv"`, its `path` taken from
    /// `base_dir` when relative), if it is a CSV reference: an input of every command that runs
    /// the scenario.
    pub fn reference_file(&self, base_dir: &Path) -> Option<std::path::PathBuf> {
        match &self.reference {
            ReferenceConfig::Csv(p) => Some(base_dir.join(&p.path)),
            _ => None,
        }
    }

    /// The controllers the scenario has settings for, its own `controller.kind` first (as
    /// `compare` and `sweep` run them).
    pub fn available(&self) -> Vec<ControllerKind> {
        let mut kinds = vec![self.controller.kind];
        let has_ismc = self.controller.ismc_nn.is_some();
        for (kind, present) in [
            (ControllerKind::IsmcNn, has_ismc),
            (ControllerKind::Ismc, has_ismc),
            (ControllerKind::Pid, self.controller.pid.is_some()),
        ] {
            if present && !kinds.contains(&kind) {
                kinds.push(kind);
            }
        }
        kinds
    }

    /// The loop's sample time (s): that of the controller `controller.kind` names, if it has
    /// settings.
    pub fn sample_time(&self) -> Option<f64> {
        match self.controller.kind {
            ControllerKind::Pid => self.controller.pid.map(|c| c.ts),
            ControllerKind::IsmcNn | ControllerKind::Ismc => {
                self.controller.ismc_nn.as_ref().map(IsmcNnNodes::ts)
            }
        }
    }

    /// The largest reference speed `|x_d'|` (mm/s) over the run, sampled at up to 100 000 points
    /// (every sample when there are fewer); none when the reference or duration is invalid.
    fn reference_peak_speed<'a>(
        &self,
        reference: impl FnOnce() -> Option<&'a Trajectory>,
        ts: f64,
    ) -> Option<f64> {
        if !(self.duration.is_finite() && self.duration > 0.0) {
            return None;
        }
        let reference = reference()?;
        let points = (self.duration / ts).clamp(1.0, 1e5) as u64;
        let peak = (0..=points)
            .map(|i| {
                let t = self.duration * i as f64 / points as f64;
                reference.sample(t).v.abs()
            })
            .fold(0.0_f64, f64::max);
        peak.is_finite().then_some(peak)
    }
}

/// `x` rounded to three significant digits (the nearest, as `{:.2e}` prints it): the default
/// `sim.max_speed` is a margin of twice the peak speed, and 12.6 reads better than
/// 12.566370614359172 or 30.000000000000004 in `check` and in a trace's scenario.
fn significant3(x: f64) -> f64 {
    format!("{x:.2e}").parse().unwrap_or(x)
}
