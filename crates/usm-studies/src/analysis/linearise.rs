//! From a checked plan to the loop analysed: the controller's linear part with its model,
//! sample time and velocity, and the analysis assembled.

use super::margins::margins;
use super::result::{ActualPlant, AnalysedPlant, Analysis, AtKmMax, LoopFigures, Pole};
use super::sampled::{Law, SampledLoop, Velocity, build_loop, eigenvalues};
use crate::StudyError;
use ismc_nn::{
    Differentiator, FrictionVelocity, LowPass, NominalModel, SlidingVariables, VelocitySource,
};
use usm_scenario::composite_section::IsmcNnSection;
use usm_scenario::plan::Plan;
use usm_scenario::scenario::{ControllerKind, Scenario};
use usm_scenario::with_nodes;

/// The most samples of sensor plus actuator delay `analyze` handles (each is a state of the
/// loop).
pub const MAX_ANALYSED_DELAY: usize = 200;

/// Analyses the loop of `plan`, the checked plan of `scenario` (as read, before its defaults
/// were resolved: it says whether the file gives the controller's model) under `plan.kind`
/// (see the module's documentation).
///
/// # Errors
/// A [`StudyError`] at the key of a setting whose loop has no linearisation or is beyond the
/// analysis (a delay longer than [`MAX_ANALYSED_DELAY`]).
pub fn analyze(scenario: &Scenario, plan: &Plan) -> Result<Analysis, StudyError> {
    let kind = plan.kind;
    let s = &plan.resolved;
    let sensor_delay = s.sensor.delay;
    let actuator_delay = s.actuator.delay;
    if sensor_delay + actuator_delay > MAX_ANALYSED_DELAY {
        return Err(StudyError::new(
            "sensor.delay",
            format!(
                "found a sensor delay of {sensor_delay} and an actuator delay of \
                 {actuator_delay} samples: analyze handles at most {MAX_ANALYSED_DELAY} \
                 samples of delay in all (each sample of delay is a state of the loop)"
            ),
        ));
    }
    let mut assumptions = Vec::new();
    let mut boundary: Option<Boundary> = None;
    let plant_model = NominalModel {
        a1: s.plant.a1,
        a0: s.plant.a0,
        b0: s.plant.b0,
    };
    let missing = |section: &str| {
        StudyError::new(
            format!("controller.{section}"),
            format!("is missing: controller {kind} needs its settings in [controller.{section}]"),
        )
    };
    let (ts, model, plant_source, law, velocity) = match kind {
        ControllerKind::IsmcNn | ControllerKind::Ismc => {
            let section = s
                .controller
                .ismc_nn
                .as_ref()
                .ok_or_else(|| missing("ismc-nn"))?;
            let ismc = with_nodes!(section, c => ismc_loop(c, kind)?);
            assumptions.push(match &ismc.boundary {
                None => "the robust term is off (km = 0) and the weights W are frozen: the \
                         network term is outside the loop"
                    .to_owned(),
                Some(b) => format!(
                    "the robust term is inside its boundary layer, km sat(theta/phi) = \
                     (km/phi) theta with phi = {} mm/s, at km = km0 = {} mm/s^2{}; the \
                     weights W are frozen: the network term is outside the loop",
                    b.phi,
                    b.km0,
                    if b.at_km_max.is_some() {
                        " (and at km_max, below)"
                    } else {
                        " (km_max is unset: km may grow without bound)"
                    }
                ),
            });
            boundary = ismc.boundary;
            let (ts, model, law, velocity) = (ismc.ts, ismc.model, ismc.law, ismc.velocity);
            let plant_source = if scenario
                .controller
                .ismc_nn
                .as_ref()
                .is_some_and(|c| c.model().is_some())
            {
                "controller.ismc-nn.model"
            } else {
                "plant"
            };
            (ts, model, plant_source, law, velocity)
        }
        ControllerKind::Pid => {
            let config = s.controller.pid.ok_or_else(|| missing("pid"))?;
            let velocity = match (config.velocity, config.derivative_cutoff_hz) {
                (VelocitySource::Measured, None) => Velocity::Measured(None),
                (VelocitySource::Measured, Some(f)) => Velocity::Measured(Some(
                    LowPass::new("derivative_cutoff_hz", f, config.ts)
                        .map_err(|e| {
                            StudyError::new("controller.pid.derivative_cutoff_hz", e.to_string())
                        })?
                        .pole(),
                )),
                (VelocitySource::Estimated { cutoff_hz }, _) => Velocity::Estimated(
                    Differentiator::new(cutoff_hz, config.ts)
                        .map_err(|e| {
                            StudyError::new(
                                "controller.pid.velocity.estimated.cutoff_hz",
                                e.to_string(),
                            )
                        })?
                        .pole(),
                ),
            };
            let (model, plant_source) = match config.feedforward {
                Some(m) => (m, "controller.pid.feedforward"),
                None => (plant_model, "plant"),
            };
            if config.integral_limit.is_some() {
                assumptions.push("the PID's integral_limit is not in the linear loop".to_owned());
            }
            let law = Law::Pid {
                kp: config.kp,
                ki: config.ki,
                kd: config.kd,
            };
            (config.ts, model, plant_source, law, velocity)
        }
    };
    assumptions.push(
        "not in the linear loop: output limits and anti-windup, the actuator's limits and dead \
         zone, the sensor's quantisation and noise, friction, disturbances, faults"
            .to_owned(),
    );
    let key = format!("controller.{}", section(kind));
    let build = |plant: &NominalModel<f64>, law: &Law, plant_key: &str| {
        build_loop(plant, ts, law, &velocity, sensor_delay, actuator_delay).ok_or_else(|| {
            StudyError::new(
                format!("controller.{}.ts", section(kind)),
                format!(
                    "found {ts} s, at which the transition over one sample of {plant_key} \
                     (a1 = {}, a0 = {}, b0 = {}) is not finite: expected a smaller ts or \
                     smaller model coefficients",
                    plant.a1, plant.a0, plant.b0
                ),
            )
        })
    };
    let nominal = figures(&build(&model, &law, "the nominal plant")?, ts, &key)?;
    let actual_plant = if plant_model == model {
        None
    } else {
        let sampled = build(&plant_model, &law, "the scenario's [plant]")?;
        Some(ActualPlant {
            a1: plant_model.a1,
            a0: plant_model.a0,
            b0: plant_model.b0,
            figures: figures(&sampled, ts, "plant")?,
        })
    };
    let at_km_max = match boundary {
        Some(Boundary {
            phi,
            at_km_max: Some((km, law)),
            ..
        }) => Some(AtKmMax {
            km,
            boundary_layer: phi,
            figures: figures(&build(&model, &law, "the nominal plant")?, ts, &key)?,
        }),
        _ => None,
    };
    Ok(Analysis {
        scenario: s.name.clone(),
        controller: kind,
        ts,
        plant: AnalysedPlant {
            source: plant_source.to_owned(),
            a1: model.a1,
            a0: model.a0,
            b0: model.b0,
        },
        nominal,
        actual_plant,
        at_km_max,
        assumptions,
    })
}

/// The linear part of ISMC-NN (ISMC for `kind = ismc`) with the settings of `section`: its
/// sample time, nominal model, law and velocity, after checking that the network is outside
/// the loop.
fn ismc_loop<const N: usize>(
    section: &IsmcNnSection<N>,
    kind: ControllerKind,
) -> Result<IsmcLoop, StudyError> {
    let mut config = section.config;
    if kind == ControllerKind::Ismc {
        config = config.without_network();
    }
    let network_in_loop = config.friction_velocity == FrictionVelocity::Feedback
        && config.w0.iter().any(|w| *w != 0.0);
    if network_in_loop {
        return Err(StudyError::new(
            "controller.ismc-nn.w0",
            format!(
                "found {:?} with friction_velocity = \"feedback\": the network term \
                 W.Phi(v) sign(v) then depends on the feedback velocity and jumps at \
                 v = 0, so the loop has no linearisation; expected w0 = 0, \
                 friction_velocity = \"reference\" (the network as a feed-forward), \
                 or --controller ismc (the network off)",
                config.w0.as_slice()
            ),
        ));
    }
    let built = config
        .build()
        .map_err(|e| StudyError::new("controller.ismc-nn", format!("cannot be built: {e}")))?;
    let law = built.law();
    let g = *law.gains();
    // u of eq. (22) with the reference at 0 (e = x, e' = v) and W frozen out of the loop:
    // linear in (x, v, z), its coefficients the law's own numbers. The robust term is
    // `km sat(theta / phi)`, inside a boundary layer `(km / phi) theta`, linear too; without
    // one it is a relay, left out (km = 0).
    let linear_at = |km: f64| {
        let robust_gain = config.boundary_layer.map_or(0.0, |phi| km / phi);
        let u = |x: f64, v: f64, z: f64| {
            let sv = SlidingVariables::new(&g, x, v, z);
            law.terms(x, v, 0.0, v, 0.0, robust_gain * sv.theta, &sv)
                .total()
        };
        Law::Ismc {
            cx: u(1.0, 0.0, 0.0),
            cv: u(0.0, 1.0, 0.0),
            cz: u(0.0, 0.0, 1.0),
        }
    };
    let linear = linear_at(config.km0);
    let boundary = config.boundary_layer.map(|phi| Boundary {
        phi,
        km0: config.km0,
        at_km_max: config.km_max.map(|km| (km, linear_at(km))),
    });
    let velocity = match config.velocity {
        VelocitySource::Measured => Velocity::Measured(None),
        VelocitySource::Estimated { cutoff_hz } => Velocity::Estimated(
            Differentiator::new(cutoff_hz, config.ts)
                .map_err(|e| {
                    StudyError::new(
                        "controller.ismc-nn.velocity.estimated.cutoff_hz",
                        e.to_string(),
                    )
                })?
                .pole(),
        ),
    };
    Ok(IsmcLoop {
        ts: config.ts,
        model: *built.law().model(),
        law: linear,
        velocity,
        boundary,
    })
}

/// The linear part of ISMC-NN or ISMC.
struct IsmcLoop {
    ts: f64,
    model: NominalModel<f64>,
    /// The law with the robust term at `km0`.
    law: Law,
    velocity: Velocity,
    /// The boundary layer, when the robust term has one.
    boundary: Option<Boundary>,
}

/// A robust term with a boundary layer, linear inside it.
struct Boundary {
    /// `phi` (mm/s).
    phi: f64,
    /// `km0` (mm/s^2), at which the main loop is analysed.
    km0: f64,
    /// `km_max` (mm/s^2) and the law at it, when `km` is bounded.
    at_km_max: Option<(f64, Law)>,
}

/// The closed loop of `sampled` (sample time `ts`): its poles, and its margins when stable.
/// Errors name `key`, the settings whose loop it is.
fn figures(sampled: &SampledLoop, ts: f64, key: &str) -> Result<LoopFigures, StudyError> {
    let closed = sampled.closed(1.0);
    let Some(eig) = eigenvalues(&closed) else {
        return Err(StudyError::new(
            key,
            "the closed loop's poles could not be computed (its matrix is not finite or its \
             eigenvalue iteration did not converge): expected finite gains and model",
        ));
    };
    let mut poles: Vec<Pole> = eig.into_iter().map(|z| Pole::new(z, ts)).collect();
    poles.sort_by(|a, b| {
        let key = |p: &Pole| (p.wn.unwrap_or(f64::INFINITY), p.z[1]);
        key(a)
            .partial_cmp(&key(b))
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    let stable = poles.iter().all(|p| p.radius() < 1.0);
    let mut f = LoopFigures {
        stable,
        poles,
        gain_margin_db: None,
        gain_margin_w: None,
        gain_reduction_margin_db: None,
        gain_reduction_margin_w: None,
        phase_margin_deg: None,
        phase_margin_w: None,
        sensitivity_peak: None,
        sensitivity_peak_w: None,
    };
    if stable {
        let m = margins(sampled);
        f.gain_margin_db = m.gain_up.map(|(g, _)| 20.0 * g.log10());
        f.gain_margin_w = m.gain_up.map(|(_, w)| w);
        f.gain_reduction_margin_db = m.gain_down.map(|(g, _)| 20.0 * g.log10());
        f.gain_reduction_margin_w = m.gain_down.map(|(_, w)| w);
        f.phase_margin_deg = m.phase.map(|(p, _)| p);
        f.phase_margin_w = m.phase.map(|(_, w)| w);
        f.sensitivity_peak = m.sensitivity.map(|(p, _)| p);
        f.sensitivity_peak_w = m.sensitivity.map(|(_, w)| w);
    }
    Ok(f)
}

/// The scenario section of a controller's settings.
pub(super) fn section(kind: ControllerKind) -> &'static str {
    match kind {
        ControllerKind::IsmcNn | ControllerKind::Ismc => "ismc-nn",
        ControllerKind::Pid => "pid",
    }
}
