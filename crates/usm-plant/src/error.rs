//! Typed errors: configuration errors that name the offending parameter, and run-time errors.

use thiserror::Error;

/// A configuration that cannot be built into a runnable model.
///
/// Every variant names the parameter by its key path (`friction.beta1`, `sim.substeps`), so that a
/// scenario file's author can find it. Paths are relative to the value that was validated;
/// [`ConfigError::within`] prefixes a parent key. The `build`/`new` functions that take a whole
/// section (for example [`crate::Simulator::new`]) prefix the section names of docs/design.md §4
/// (`plant`, `disturbance`, `reference`, `sensor`, `actuator`, `sim`).
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ConfigError {
    /// A parameter is out of its valid range.
    #[error("invalid `{param}`: found {found}, expected {expected}")]
    Invalid {
        /// Key path of the parameter, e.g. `friction.beta1`.
        param: String,
        /// The value found, as text.
        found: String,
        /// What a valid value looks like.
        expected: String,
    },
    /// The fixed-step RK4 substep is too large for the stiffness of the plant and friction
    /// (docs/design.md §6): the explicit integrator would blow up.
    #[error(
        "`{param}` = {substeps} gives an RK4 substep of {h:e} s, but the plant and friction \
         stiffness bound {stiffness:e} 1/s (at speeds up to {max_speed} mm/s) needs a substep \
         <= {h_max:e} s: use `{param}` >= {needed}, or integrator = \"dopri\""
    )]
    TooStiff {
        /// Key path of the substep count, e.g. `sim.substeps`.
        param: String,
        /// Substeps per controller sample that were asked for.
        substeps: u32,
        /// The resulting substep (s).
        h: f64,
        /// Bound on the magnitude of the Jacobian's eigenvalues (1/s).
        stiffness: f64,
        /// Speed up to which the bound holds (mm/s), `sim.max_speed`.
        max_speed: f64,
        /// The largest stable substep (s).
        h_max: f64,
        /// The smallest substep count that is stable.
        needed: u64,
    },
    /// A CSV trajectory could not be parsed.
    #[error(
        "CSV trajectory, {}: {message}",
        if *.line == 0 { "an empty file".to_owned() } else { format!("line {line}") }
    )]
    Csv {
        /// 1-based line number in the input; 0 for a file without lines.
        line: usize,
        /// What is wrong on that line.
        message: String,
    },
    /// A file could not be read.
    #[error("cannot read `{path}`: {message}")]
    Io {
        /// The path as given.
        path: String,
        /// The operating system's message.
        message: String,
    },
}

impl ConfigError {
    /// An [`ConfigError::Invalid`] error for `param`, with the value found and what is expected.
    pub fn invalid(
        param: impl Into<String>,
        found: impl std::fmt::Display,
        expected: impl Into<String>,
    ) -> Self {
        Self::Invalid {
            param: param.into(),
            found: found.to_string(),
            expected: expected.into(),
        }
    }

    /// Prefixes the key path with a parent key: `friction.beta1` within `plant` becomes
    /// `plant.friction.beta1`. CSV and I/O errors are returned unchanged.
    #[must_use]
    pub fn within(self, parent: &str) -> Self {
        let join = |p: String| {
            if p.is_empty() {
                parent.to_string()
            } else {
                format!("{parent}.{p}")
            }
        };
        match self {
            Self::Invalid {
                param,
                found,
                expected,
            } => Self::Invalid {
                param: join(param),
                found,
                expected,
            },
            Self::TooStiff {
                param,
                substeps,
                h,
                stiffness,
                max_speed,
                h_max,
                needed,
            } => Self::TooStiff {
                param: join(param),
                substeps,
                h,
                stiffness,
                max_speed,
                h_max,
                needed,
            },
            other => other,
        }
    }

    /// The key path of the parameter this error is about, if it names one.
    pub fn param(&self) -> Option<&str> {
        match self {
            Self::Invalid { param, .. } | Self::TooStiff { param, .. } => Some(param),
            Self::Csv { .. } | Self::Io { .. } => None,
        }
    }
}

/// An error while the simulation runs.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SimError {
    /// The held control input is NaN or infinite; the state was not advanced.
    #[error("non-finite control input u = {u} at t = {t} s")]
    NonFiniteInput {
        /// Simulated time (s) of the sample.
        t: f64,
        /// The input (V).
        u: f64,
    },
    /// The state became NaN or infinite (a diverging integration); the state was not advanced.
    #[error("non-finite state after the sample starting at t = {t} s (x = {x}, v = {v}, z = {z})")]
    NonFiniteState {
        /// Simulated time (s) at the start of the sample.
        t: f64,
        /// Position it reached (mm).
        x: f64,
        /// Velocity it reached (mm/s).
        v: f64,
        /// Friction state it reached.
        z: f64,
    },
}

/// Checks that `value` is finite.
pub(crate) fn finite(param: &str, value: f64) -> Result<f64, ConfigError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(ConfigError::invalid(param, value, "a finite number"))
    }
}

/// Checks that `value` is finite and `>= 0`.
pub(crate) fn non_negative(param: &str, value: f64) -> Result<f64, ConfigError> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(ConfigError::invalid(param, value, "a finite number >= 0"))
    }
}

/// Checks that `value` is finite and `> 0`.
pub(crate) fn positive(param: &str, value: f64) -> Result<f64, ConfigError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(ConfigError::invalid(param, value, "a finite number > 0"))
    }
}
