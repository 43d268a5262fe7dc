//! `[controller.ismc-nn.composite]`: the composite adaptation law of [`ismc_nn::composite`]
//! (docs/design.md §9) as a setting of the ISMC-NN section.
//!
//! ```toml
//! [controller.ismc-nn]
//! preset = "paper"
//! v_s = 0.19
//!
//! [controller.ismc-nn.composite]   # absent: eq. (20) alone, the paper's law
//! kappa = 2.0                      # every key left out takes CompositeConfig::recommended()'s
//! ```
//!
//! `model_errors = true` adds the model-error regressors ([`ismc_nn::composite::model_error`]):
//! the errors of the controller's `a1`, `a0`, `b0` are estimated beside `W`, and a trace
//! carries them as `da1`, `da0`, `db0` (plant less model, in 1/s, 1/s^2 and mm/(V s^2)).
//! `compensate_model_errors = true` (which needs `model_errors = true`) feeds them back into
//! the output (`ismc_nn::composite::model_error`, "Compensation"), and a trace carries the
//! correction as `u_model` (V).
//!
//! The settings stay beside [`IsmcNnConfig`] rather than in it, so that the controller the
//! firmware builds ([`ismc_nn::IsmcNn`]) keeps its size and its code. Without the table a run
//! builds [`ismc_nn::IsmcNn`] exactly as before; with it, `kind = "ismc-nn"` builds
//! [`ismc_nn::CompositeIsmcNn`]. The ISMC baseline (`kind = "ismc"`, `L = 0`) ignores the
//! table: its weights never move, so the law has nothing to act on, and `compare` can run both
//! on one file.

use std::ops::{Deref, DerefMut};

use ismc_nn::{CompositeConfig, CompositeIsmcNn, ConfigError, IsmcNnConfig};
use serde::Serialize;

/// The key of `[controller.ismc-nn]`'s composite law.
pub const COMPOSITE_KEY: &str = "composite";

/// `[controller.ismc-nn]` as a scenario holds it: the controller's settings and, if the file
/// gives one, its `composite` table. It dereferences to the settings.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct IsmcNnSection<const N: usize> {
    /// The ISMC-NN settings (every key of the section but `composite`).
    #[serde(flatten)]
    pub config: IsmcNnConfig<f64, N>,
    /// The composite law's settings; `None` (no `composite` table): eq. (20) alone.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub composite: Option<CompositeConfig<f64>>,
}

impl<const N: usize> IsmcNnSection<N> {
    /// The section without a composite law.
    pub fn new(config: IsmcNnConfig<f64, N>) -> Self {
        Self {
            config,
            composite: None,
        }
    }
}

/// [`IsmcNnSection`] at each node count.
pub struct Sections;

impl crate::nodes::Family for Sections {
    type At<const N: usize> = IsmcNnSection<N>;
}

/// `[controller.ismc-nn]` at the node count its file gives (the length of `l`).
pub type IsmcNnNodes = crate::nodes::ByNodes<Sections>;

impl IsmcNnNodes {
    /// The sample time `ts` (s).
    pub fn ts(&self) -> f64 {
        crate::nodes::with_nodes!(self, s => s.ts)
    }

    /// The velocity the controller uses.
    pub fn velocity(&self) -> ismc_nn::VelocitySource<f64> {
        crate::nodes::with_nodes!(self, s => s.velocity)
    }

    /// The nominal model, if the file gives one (resolved: the plant's when it does not).
    pub fn model(&self) -> Option<ismc_nn::NominalModel<f64>> {
        crate::nodes::with_nodes!(self, s => s.model)
    }

    /// The composite law's settings, if the section has a `composite` table.
    pub fn composite(&self) -> Option<CompositeConfig<f64>> {
        crate::nodes::with_nodes!(self, s => s.composite)
    }

    /// The output limits `(u_min, u_max)` (V), as the file gives them (or resolved: the
    /// actuator's when it gives neither).
    pub fn limits(&self) -> (Option<f64>, Option<f64>) {
        crate::nodes::with_nodes!(self, s => (s.u_min, s.u_max))
    }

    /// The velocity scale `v_s` of eq. (3) (mm/s).
    pub fn v_s(&self) -> f64 {
        crate::nodes::with_nodes!(self, s => s.v_s)
    }
}

impl<const N: usize> From<IsmcNnConfig<f64, N>> for IsmcNnSection<N> {
    fn from(config: IsmcNnConfig<f64, N>) -> Self {
        Self::new(config)
    }
}

impl<const N: usize> Deref for IsmcNnSection<N> {
    type Target = IsmcNnConfig<f64, N>;

    fn deref(&self) -> &IsmcNnConfig<f64, N> {
        &self.config
    }
}

impl<const N: usize> DerefMut for IsmcNnSection<N> {
    fn deref_mut(&mut self) -> &mut IsmcNnConfig<f64, N> {
        &mut self.config
    }
}

/// The composite controller for `config` (already validated) with the law `composite`.
///
/// # Errors
/// The first [`ConfigError`] of the composite settings, named as in the table (`kappa`,
/// `forgetting`, ..., `delta` for `form.newton.delta`).
pub fn build<const N: usize>(
    config: &IsmcNnConfig<f64, N>,
    composite: &CompositeConfig<f64>,
) -> Result<CompositeIsmcNn<f64, N>, ConfigError> {
    composite.build(config)?;
    CompositeIsmcNn::new(config, Some(composite))
}

/// A note for an error of the composite settings whose value is the recommended one
/// ([`CompositeConfig::recommended`]), which a table takes for every key it leaves out: the
/// user may never have written it (`composite = {}`), so the note says where the value came
/// from and what to set instead. `ts` is the controller's sample time (s). `None` when the
/// value is not the recommended one (the error's own words then suffice).
pub fn recommended_note(
    composite: &CompositeConfig<f64>,
    err: &ConfigError,
    ts: f64,
) -> Option<String> {
    let recommended = CompositeConfig::<f64>::recommended();
    let (key, value, unit) = match err.parameter {
        "filter_hz" if composite.filter_hz == recommended.filter_hz => {
            ("filter_hz", recommended.filter_hz, "Hz")
        }
        "kappa" if composite.kappa == recommended.kappa => ("kappa", recommended.kappa, "s"),
        _ => return None,
    };
    let instead = match err.problem {
        ismc_nn::Problem::AboveNyquist { nyquist_hz } => format!(
            "at ts = {ts} s, set `{key}` below {nyquist_hz} Hz, e.g. {key} = {}",
            ismc_nn::Number(nyquist_hz / 2.0)
        ),
        ismc_nn::Problem::TooLargeForSampleTime { max, .. } => {
            // three digits, rounded down so that the value given is admissible
            // (dividing by a power of ten, exact, so that 1.66 prints as 1.66)
            let digits = max.log10().floor() - 2.0;
            let below = if digits < 0.0 {
                let scale = 10f64.powf(-digits);
                (max * scale).floor() / scale
            } else {
                let scale = 10f64.powf(digits);
                (max / scale).floor() * scale
            };
            format!(
                "at these ts and l, set `{key}` = {} or less",
                ismc_nn::Number(below)
            )
        }
        _ => format!("set `{key}` in the table"),
    };
    Some(format!(
        " ({} {unit} is the recommended value, which the table takes when it does not set \
         `{key}`; {instead})",
        ismc_nn::Number(value)
    ))
}

/// Adds the `composite` key to the JSON Schema of `[controller.ismc-nn]`.
pub fn add_to_schema(schema: &mut schemars::Schema, generator: &mut schemars::SchemaGenerator) {
    let mut composite = generator.subschema_for::<CompositeConfig<f64>>();
    composite.insert(
        "description".to_owned(),
        serde_json::Value::String(
            "The composite adaptation law (docs/design.md §9): a prediction-error term added to \
             eq. (20) so that the weights converge to the friction curve where the motion \
             excites them. Every key left out takes the recommended value (`composite = {}` is \
             the recommended law). Default none (eq. (20) alone, the paper's law). Only \
             kind = \"ismc-nn\" uses it; the ISMC baseline (L = 0) ignores it."
                .to_owned(),
        ),
    );
    let object = schema.ensure_object();
    if let Some(serde_json::Value::Object(properties)) = object.get_mut("properties") {
        properties.insert(COMPOSITE_KEY.to_owned(), composite.to_value());
    }
}
