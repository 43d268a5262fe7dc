//! Reference trajectories `x_d(t)` with exact first and second derivatives.
//!
//! Every reference returns `x_d` (mm), `x_d'` (mm/s) and `x_d''` (mm/s^2) in closed form (the
//! controller of eq. (22) needs `x_d''`). Any of them can ramp in smoothly from rest with
//! `ramp_in` (s), see [`RampIn`].

mod csv;
mod p2p;
mod ramp;
mod sine;
mod staircase;
mod triangle;

use std::path::Path;

pub use csv::{CsvParams, CsvTrajectory, MAX_CSV_BYTES, MAX_CSV_SAMPLES, read_csv_file};
pub use p2p::{PointToPoint, PointToPointParams};
pub use ramp::RampIn;
pub use sine::{MultiSine, MultiSineParams, Sine, SineComponent, SineParams};
pub use staircase::{MAX_STAIRCASE_SPEEDS, Staircase, StaircaseParams};
pub use triangle::{SmoothTriangle, TriangleParams};

use crate::error::ConfigError;

/// A reference sample at one time.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RefSample {
    /// Desired position `x_d` (mm).
    pub x: f64,
    /// Desired velocity `x_d'` (mm/s).
    pub v: f64,
    /// Desired acceleration `x_d''` (mm/s^2).
    pub a: f64,
}

/// A reference trajectory: `x_d`, `x_d'`, `x_d''` as functions of `t` (s).
pub trait Reference {
    /// The sample at time `t` (s).
    fn sample(&self, t: f64) -> RefSample;
}

/// Scenario choice of reference, `[reference]`, tagged by `kind`; default: the paper's
/// `x_d = sin(2 pi t)` mm.
///
/// ```toml
/// [reference]
/// kind = "sine"        # or "multi-sine", "triangle", "point-to-point", "staircase", "csv"
/// amplitude = 1.0
/// frequency = 1.0
/// ramp_in = 0.0
/// ```
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize),
    serde(tag = "kind", rename_all = "kebab-case")
)]
pub enum ReferenceConfig {
    /// See [`Sine`] (`kind = "sine"`).
    Sine(SineParams),
    /// See [`MultiSine`] (`kind = "multi-sine"`).
    MultiSine(MultiSineParams),
    /// See [`SmoothTriangle`] (`kind = "triangle"`).
    Triangle(TriangleParams),
    /// See [`PointToPoint`] (`kind = "point-to-point"`).
    PointToPoint(PointToPointParams),
    /// See [`Staircase`] (`kind = "staircase"`).
    Staircase(StaircaseParams),
    /// See [`CsvTrajectory`] (`kind = "csv"`).
    Csv(CsvParams),
}

/// Read in two steps (see [`crate::serde_tagged`]), so that an error names the key inside the
/// section and `kind` = a variant without settings takes no other key.
#[cfg(feature = "serde")]
impl<'de> serde::Deserialize<'de> for ReferenceConfig {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        const VARIANTS: &[&str] = &[
            "sine",
            "multi-sine",
            "triangle",
            "point-to-point",
            "staircase",
            "csv",
        ];
        crate::serde_tagged::deserialize_tagged(deserializer, "kind", VARIANTS, |name, body| {
            Ok(match name {
                "sine" => Self::Sine(body.settings()?),
                "multi-sine" => Self::MultiSine(body.settings()?),
                "triangle" => Self::Triangle(body.settings()?),
                "point-to-point" => Self::PointToPoint(body.settings()?),
                "staircase" => Self::Staircase(body.settings()?),
                "csv" => Self::Csv(body.settings()?),
                _ => return Err(body.unknown(VARIANTS)),
            })
        })
    }
}

/// The schema of what the reader above accepts (see `serde_tagged::tagged_schema`).
#[cfg(feature = "schema")]
impl schemars::JsonSchema for ReferenceConfig {
    fn schema_name() -> std::borrow::Cow<'static, str> {
        "ReferenceConfig".into()
    }

    fn json_schema(generator: &mut schemars::SchemaGenerator) -> schemars::Schema {
        use crate::serde_tagged::{SchemaVariant, tagged_schema};
        tagged_schema(
            "kind",
            "The reference trajectory x_d(t) (mm), chosen by `kind`; default \"sine\" (sin(2 pi t) mm).",
            vec![
                SchemaVariant::with::<SineParams>(
                    generator,
                    "sine",
                    "x_d = offset + amplitude sin(2 pi frequency t + phase).",
                ),
                SchemaVariant::with::<MultiSineParams>(
                    generator,
                    "multi-sine",
                    "x_d = offset + the sum of the sines in `components`.",
                ),
                SchemaVariant::with::<TriangleParams>(
                    generator,
                    "triangle",
                    "A triangle wave between offset - amplitude and offset + amplitude, its reversals smoothed.",
                ),
                SchemaVariant::with::<PointToPointParams>(
                    generator,
                    "point-to-point",
                    "A time-optimal move from `start` to `target` within velocity, acceleration and jerk bounds.",
                ),
                SchemaVariant::with::<StaircaseParams>(
                    generator,
                    "staircase",
                    "Round trips at each of `speeds` in turn: a move out at that constant speed for `cruise` s, a hold, the move back, a hold; jerk-limited transitions.",
                ),
                SchemaVariant::with::<CsvParams>(
                    generator,
                    "csv",
                    "x_d through the `time, position` samples (s, mm) of a CSV file: a cubic spline, at rest at both ends.",
                ),
            ],
        )
    }
}

impl Default for ReferenceConfig {
    fn default() -> Self {
        Self::Sine(SineParams::default())
    }
}

impl ReferenceConfig {
    /// Validates and builds the trajectory; a CSV path is read as given (relative to the
    /// working directory). Errors name the parameter relative to this section (`frequency`).
    pub fn build(&self) -> Result<Trajectory, ConfigError> {
        self.build_with_base(Path::new(""))
    }

    /// As [`ReferenceConfig::build`], with a relative CSV path taken relative to `base` (for
    /// example the scenario file's folder).
    pub fn build_with_base(&self, base: &Path) -> Result<Trajectory, ConfigError> {
        let (shape, ramp_in) = match self {
            Self::Sine(p) => (Shape::Sine(p.build()?), p.ramp_in),
            Self::MultiSine(p) => (Shape::MultiSine(p.build()?), p.ramp_in),
            Self::Triangle(p) => (Shape::Triangle(p.build()?), p.ramp_in),
            Self::PointToPoint(p) => (Shape::PointToPoint(Box::new(p.build()?)), p.ramp_in),
            Self::Staircase(p) => (Shape::Staircase(p.build()?), p.ramp_in),
            Self::Csv(p) => (Shape::Csv(p.build_with_base(base)?), p.ramp_in),
        };
        Trajectory::new(shape, ramp_in)
    }
}

/// The shape of a built reference, before its ramp-in.
#[derive(Debug, Clone, PartialEq)]
pub enum Shape {
    /// See [`Sine`].
    Sine(Sine),
    /// See [`MultiSine`].
    MultiSine(MultiSine),
    /// See [`SmoothTriangle`].
    Triangle(SmoothTriangle),
    /// See [`PointToPoint`] (boxed: it carries its seven segments).
    PointToPoint(Box<PointToPoint>),
    /// See [`Staircase`].
    Staircase(Staircase),
    /// See [`CsvTrajectory`].
    Csv(CsvTrajectory),
}

impl Reference for Shape {
    fn sample(&self, t: f64) -> RefSample {
        match self {
            Self::Sine(r) => r.sample(t),
            Self::MultiSine(r) => r.sample(t),
            Self::Triangle(r) => r.sample(t),
            Self::PointToPoint(r) => r.sample(t),
            Self::Staircase(r) => r.sample(t),
            Self::Csv(r) => r.sample(t),
        }
    }
}

/// A built reference: a [`Shape`] with an optional [`RampIn`].
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    ramp: RampIn<Shape>,
}

impl Trajectory {
    /// `shape` ramped in over `ramp_in` seconds (`0` = no ramp; finite and `>= 0`).
    pub fn new(shape: Shape, ramp_in: f64) -> Result<Self, ConfigError> {
        Ok(Self {
            ramp: RampIn::new(shape, ramp_in)?,
        })
    }

    /// The shape before the ramp-in.
    pub fn shape(&self) -> &Shape {
        self.ramp.inner()
    }
}

impl Reference for Trajectory {
    fn sample(&self, t: f64) -> RefSample {
        self.ramp.sample(t)
    }
}
