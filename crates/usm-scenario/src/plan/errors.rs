//! Errors of the parts' own checks, turned into scenario errors at their key paths.

use usm_plant::ConfigError;

use crate::parse::{ScenarioError, Source};
use crate::scenario::Scenario;

/// Turns a plant-side configuration error into a scenario error at its key path.
pub(super) fn plant_error(source: &Source, err: ConfigError) -> ScenarioError {
    match &err {
        ConfigError::Invalid {
            param,
            found,
            expected,
        } => {
            // Numbers as a person reads them (1e300, not three hundred digits).
            let found = match (found.parse::<i128>(), found.parse::<f64>()) {
                (Err(_), Ok(x)) => ismc_nn::Number(x).to_string(),
                _ => found.clone(),
            };
            source.error_at(param, format!("found {found}, expected {expected}"))
        }
        ConfigError::TooStiff {
            param,
            substeps,
            h,
            stiffness,
            max_speed,
            h_max,
            needed,
        } => source.error_at(
            param,
            format!(
                "found {substeps}, an RK4 substep of {h:e} s, but the plant and friction \
                 stiffness bound {stiffness:e} 1/s (at speeds up to {max_speed} mm/s) needs \
                 a substep <= {h_max:e} s: expected {needed} or more, or integrator = \"dopri\""
            ),
        ),
        ConfigError::Csv { .. } | ConfigError::Io { .. } => {
            source.error_at("reference.path", err.to_string())
        }
    }
}

/// Turns a controller settings error into a scenario error under `section`.
pub(super) fn controller_error(
    source: &Source,
    section: &str,
    err: ismc_nn::ConfigError,
) -> ScenarioError {
    // Where the parameter sits in the section: the nominal model and the velocity source are
    // sub-tables.
    let key = match (section, err.parameter) {
        ("controller.ismc-nn", "a1" | "a0" | "b0") => format!("model.{}", err.parameter),
        ("controller.ismc-nn.composite", "delta") => "form.newton.delta".to_owned(),
        ("controller.pid", "a1" | "a0" | "b0") => format!("feedforward.{}", err.parameter),
        (_, "cutoff_hz") => "velocity.estimated.cutoff_hz".to_owned(),
        (_, p) => p.to_owned(),
    };
    let mut path = format!("{section}.{key}");
    if let Some(i) = err.index {
        path.push_str(&format!("[{i}]"));
    }
    let mut message = if matches!(
        err.problem,
        ismc_nn::Problem::Missing | ismc_nn::Problem::Requires { .. }
    ) {
        err.problem.to_string()
    } else {
        format!("found {}, {}", ismc_nn::Number(err.found), err.problem)
    };
    // a nominal model the file does not give is the plant's: say where the value came from
    if let Some((table, coefficient)) = key.split_once('.')
        && matches!(table, "model" | "feedforward")
        && !source.has(&format!("{section}.{table}"))
    {
        message.push_str(&format!(
            " (`{section}.{table}` is not given, so it is the plant's: `plant.{coefficient}`)"
        ));
    }
    source.error_at(&path, message)
}

/// A controller set to use the measured velocity needs a sensor that measures it: otherwise
/// every sample would be a fault and the run would drive nothing.
pub(super) fn check_velocity(
    source: &Source,
    scenario: &Scenario,
    section: &str,
    velocity: &ismc_nn::VelocitySource<f64>,
) -> Result<(), ScenarioError> {
    if matches!(velocity, ismc_nn::VelocitySource::Measured) && !scenario.sensor.measure_velocity {
        return Err(source.error_at(
            &format!("{section}.velocity"),
            "found \"measured\", but the sensor does not measure velocity \
             (sensor.measure_velocity = false): expected an estimate from position, \
             velocity = { estimated = { cutoff_hz = ... } }, or a sensor that measures it",
        ));
    }
    Ok(())
}
