//! Integrators of eq. (1) over one controller sample with `u` held: fixed-step RK4 (the
//! default) and adaptive Dormand-Prince 5(4).

mod dopri;
mod rk4;

pub use dopri::DormandPrince;
pub use rk4::{Rk4, rk4_step};

use crate::error::{ConfigError, positive};

/// Counts of integrator work, cumulative over a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct IntegratorStats {
    /// Accepted steps (RK4: substeps).
    pub steps: u64,
    /// Rejected trial steps (Dormand-Prince only).
    pub rejected: u64,
    /// Steps accepted at the minimum step size although their error was above tolerance
    /// (Dormand-Prince only: a discontinuity such as `sign(v)` was crossed).
    pub forced: u64,
    /// Right-hand side evaluations (each evaluates friction and disturbance once).
    pub rhs_evals: u64,
}

/// Which integrator, `sim.integrator`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "kebab-case")
)]
pub enum IntegratorKind {
    /// Fixed-step RK4 with `substeps` per controller sample (`"rk4"`, the default).
    #[default]
    Rk4,
    /// Adaptive Dormand-Prince 5(4) (`"dopri"`, alias `"dopri5"`).
    #[cfg_attr(feature = "serde", serde(alias = "dopri5"))]
    Dopri,
}

/// Integration settings, `[sim]`; every field optional. A field that belongs to the other
/// integrator is an error (so a typo'd choice does not pass silently).
///
/// ```toml
/// [sim]
/// integrator = "rk4"
/// substeps = 10
/// max_speed = 10.0
/// ```
/// ```toml
/// [sim]
/// integrator = "dopri"
/// rtol = 1e-8
/// atol = 1e-10
/// h_min = 1e-7
/// ```
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields, default)
)]
pub struct SimConfig {
    /// `"rk4"` (default) or `"dopri"`.
    pub integrator: IntegratorKind,
    /// RK4 only: substeps per controller sample, `>= 1`; default 10.
    #[cfg_attr(feature = "serde", serde(skip_serializing_if = "Option::is_none"))]
    #[cfg_attr(feature = "schema", schemars(range(min = 1)))]
    pub substeps: Option<u32>,
    /// Dormand-Prince only: relative tolerance (dimensionless), `> 0`; default 1e-8.
    #[cfg_attr(feature = "serde", serde(skip_serializing_if = "Option::is_none"))]
    pub rtol: Option<f64>,
    /// Dormand-Prince only: absolute tolerance (mm, mm/s, and the friction state's unit),
    /// `> 0`; default 1e-10.
    #[cfg_attr(feature = "serde", serde(skip_serializing_if = "Option::is_none"))]
    pub atol: Option<f64>,
    /// Dormand-Prince only: minimum step (s), `0 < h_min <= Ts`; default `Ts / 1000`.
    #[cfg_attr(feature = "serde", serde(skip_serializing_if = "Option::is_none"))]
    pub h_min: Option<f64>,
    /// RK4 only: the speed (mm/s) up to which the substep is checked against the friction's
    /// stiffness (docs/design.md §6), `> 0`; default twice the reference's peak speed to three
    /// significant digits, at least 10.
    #[cfg_attr(feature = "serde", serde(skip_serializing_if = "Option::is_none"))]
    pub max_speed: Option<f64>,
}

impl Default for SimConfig {
    fn default() -> Self {
        Self {
            integrator: IntegratorKind::Rk4,
            substeps: None,
            rtol: None,
            atol: None,
            h_min: None,
            max_speed: None,
        }
    }
}

/// Default RK4 substeps per controller sample (docs/design.md §2).
pub const DEFAULT_SUBSTEPS: u32 = 10;
/// Default speed bound of the RK4 stiffness check (mm/s).
pub const DEFAULT_MAX_SPEED: f64 = 10.0;
/// Default relative tolerance of Dormand-Prince.
pub const DEFAULT_RTOL: f64 = 1e-8;
/// Default absolute tolerance of Dormand-Prince (mm, mm/s, and the friction state's unit).
pub const DEFAULT_ATOL: f64 = 1e-10;
/// Default minimum Dormand-Prince step, as a fraction of the sample time.
pub const DEFAULT_H_MIN_FRACTION: f64 = 1e-3;

impl SimConfig {
    /// RK4 with `substeps` per sample.
    pub fn rk4(substeps: u32) -> Self {
        Self {
            substeps: Some(substeps),
            ..Self::default()
        }
    }

    /// Dormand-Prince with tolerances `rtol`, `atol`.
    pub fn dopri(rtol: f64, atol: f64) -> Self {
        Self {
            integrator: IntegratorKind::Dopri,
            rtol: Some(rtol),
            atol: Some(atol),
            ..Self::default()
        }
    }

    /// The same settings with every default of its integrator filled in for sample time `ts`
    /// (s), so that a resolved scenario states them; the other integrator's fields stay absent.
    pub fn resolved(&self, ts: f64) -> Self {
        match self.integrator {
            IntegratorKind::Rk4 => Self {
                substeps: Some(self.substeps.unwrap_or(DEFAULT_SUBSTEPS)),
                max_speed: Some(self.max_speed()),
                ..self.clone()
            },
            IntegratorKind::Dopri => Self {
                rtol: Some(self.rtol.unwrap_or(DEFAULT_RTOL)),
                atol: Some(self.atol.unwrap_or(DEFAULT_ATOL)),
                h_min: Some(self.h_min.unwrap_or(ts * DEFAULT_H_MIN_FRACTION)),
                ..self.clone()
            },
        }
    }

    /// The speed bound of the RK4 stiffness check (mm/s).
    pub fn max_speed(&self) -> f64 {
        self.max_speed.unwrap_or(DEFAULT_MAX_SPEED)
    }

    /// Validates against the controller sample time `ts` (s) and builds the integrator.
    /// Errors name the parameter relative to `[sim]`.
    pub fn build(&self, ts: f64) -> Result<Integrator, ConfigError> {
        let misplaced = |param: &str, value: String, other: &str| {
            Err(ConfigError::invalid(
                param,
                value,
                format!(
                    "no `{param}` with this integrator (it applies to integrator = \"{other}\")"
                ),
            ))
        };
        match self.integrator {
            IntegratorKind::Rk4 => {
                if let Some(v) = self.rtol {
                    return misplaced("rtol", v.to_string(), "dopri");
                }
                if let Some(v) = self.atol {
                    return misplaced("atol", v.to_string(), "dopri");
                }
                if let Some(v) = self.h_min {
                    return misplaced("h_min", v.to_string(), "dopri");
                }
                let substeps = self.substeps.unwrap_or(DEFAULT_SUBSTEPS);
                if substeps == 0 {
                    return Err(ConfigError::invalid("substeps", 0, "an integer >= 1"));
                }
                positive("max_speed", self.max_speed())?;
                Ok(Integrator::Rk4(Rk4 { substeps }))
            }
            IntegratorKind::Dopri => {
                if let Some(v) = self.substeps {
                    return misplaced("substeps", v.to_string(), "rk4");
                }
                if let Some(v) = self.max_speed {
                    return misplaced("max_speed", v.to_string(), "rk4");
                }
                let rtol = positive("rtol", self.rtol.unwrap_or(DEFAULT_RTOL))?;
                let atol = positive("atol", self.atol.unwrap_or(DEFAULT_ATOL))?;
                let h_min = positive("h_min", self.h_min.unwrap_or(ts * DEFAULT_H_MIN_FRACTION))?;
                if h_min > ts {
                    return Err(ConfigError::invalid(
                        "h_min",
                        h_min,
                        format!("a step <= the sample time {ts} s"),
                    ));
                }
                Ok(Integrator::Dopri(DormandPrince::new(rtol, atol, h_min)))
            }
        }
    }
}

/// A built integrator.
#[derive(Debug, Clone, PartialEq)]
pub enum Integrator {
    /// See [`Rk4`].
    Rk4(Rk4),
    /// See [`DormandPrince`].
    Dopri(DormandPrince),
}

impl Integrator {
    /// Advances `y` from `t0` to `t1` (`u` held inside `f`). Both integrators call `f` first
    /// at `(t0, y)`, which [`crate::Simulator::step`] relies on to report the forces at `t0`.
    pub fn advance<const N: usize, F>(
        &mut self,
        f: &mut F,
        t0: f64,
        t1: f64,
        y: &mut [f64; N],
        stats: &mut IntegratorStats,
    ) where
        F: FnMut(f64, &[f64; N]) -> [f64; N],
    {
        match self {
            Self::Rk4(m) => m.advance(f, t0, t1, y, stats),
            Self::Dopri(m) => m.advance(f, t0, t1, y, stats),
        }
    }
}
