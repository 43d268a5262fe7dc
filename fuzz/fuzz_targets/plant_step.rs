//! The plant step. Two modes, picked by the first byte:
//!
//! - anything: every parameter any number (NaN and infinities included) through the validating
//!   `Simulator::new`, then any `u`. No panic; a non-finite `u` is an error that leaves the
//!   state as it was; an accepted step ends in a finite state.
//! - bounded: a stable plant (`a1, a0 >= 0`), every friction model with bounded parameters, a
//!   bounded constant or sine disturbance and `|u| <= 10 V`, RK4 with the substeps the
//!   stiffness check asks for, or Dormand-Prince with an `h_min` inside the same bound. Every
//!   step succeeds with a finite state, for as long as the speed stays inside the
//!   `sim.max_speed` the stiffness was bounded for.
#![no_main]

use arbitrary::{Result, Unstructured};
use ismc_usm_fuzz::{in_range, log_in, num};
use libfuzzer_sys::fuzz_target;
use usm_plant::sim::RK4_STABILITY_LIMIT;
use usm_plant::{
    ConfigError, ConstantDisturbance, DisturbanceConfig, Friction, FrictionConfig, FrictionSign,
    KarnoppParams, LinearPlant, LuGreParams, PlantParams, RandomStreams, SimConfig, SimError,
    Simulator, SineDisturbance, StribeckParams,
};

fn friction(
    u: &mut Unstructured<'_>,
    n: &mut dyn FnMut(&mut Unstructured<'_>) -> Result<f64>,
    bounded: bool,
) -> Result<FrictionConfig> {
    let alpha = |u: &mut Unstructured<'_>,
                 n: &mut dyn FnMut(&mut Unstructured<'_>) -> Result<f64>| {
        if bounded {
            in_range(u, 0.0, 100.0)
        } else {
            n(u)
        }
    };
    Ok(match u.int_in_range(0u8..=3)? {
        0 => FrictionConfig::None,
        1 => FrictionConfig::Stribeck(StribeckParams {
            sign: if u.arbitrary()? {
                FrictionSign::Paper
            } else {
                FrictionSign::Opposing
            },
            alpha0: alpha(u, n)?,
            alpha1: alpha(u, n)?,
            alpha2: alpha(u, n)?,
            beta1: alpha(u, n)?,
            beta2: alpha(u, n)?,
        }),
        2 => FrictionConfig::Karnopp(KarnoppParams {
            alpha0: alpha(u, n)?,
            alpha1: alpha(u, n)?,
            alpha2: alpha(u, n)?,
            beta1: alpha(u, n)?,
            beta2: alpha(u, n)?,
            v_stick: if bounded {
                log_in(u, 1e-4, 1.0)?
            } else {
                n(u)?
            },
            stick_rate: if bounded { log_in(u, 1.0, 1e5)? } else { n(u)? },
        }),
        _ => {
            let sigma0 = if bounded { log_in(u, 1e2, 1e6)? } else { n(u)? };
            FrictionConfig::Lugre(LuGreParams {
                alpha0: if bounded {
                    in_range(u, 0.01, 100.0)?
                } else {
                    n(u)?
                },
                alpha1: alpha(u, n)?,
                alpha2: alpha(u, n)?,
                beta1: alpha(u, n)?,
                beta2: alpha(u, n)?,
                sigma0,
                sigma1: if bounded {
                    in_range(u, 0.0, 2.0 * sigma0.sqrt())?
                } else {
                    n(u)?
                },
                sigma2: alpha(u, n)?,
            })
        }
    })
}

fn anything(u: &mut Unstructured<'_>) -> Result<()> {
    let mut n = |u: &mut Unstructured<'_>| num(u);
    let plant = PlantParams {
        a1: n(u)?,
        a0: n(u)?,
        b0: n(u)?,
        x0: n(u)?,
        v0: n(u)?,
        friction: friction(u, &mut n, false)?,
    };
    let disturbance = match u.int_in_range(0u8..=2)? {
        0 => DisturbanceConfig::None,
        1 => DisturbanceConfig::Constant(ConstantDisturbance { value: n(u)? }),
        _ => DisturbanceConfig::Sine(SineDisturbance {
            amplitude: n(u)?,
            frequency: n(u)?,
            phase: n(u)?,
        }),
    };
    let sim_config = if u.arbitrary()? {
        SimConfig {
            substeps: Some(u.int_in_range(0..=64)?),
            max_speed: if u.arbitrary()? { Some(n(u)?) } else { None },
            ..SimConfig::default()
        }
    } else {
        SimConfig {
            h_min: if u.arbitrary()? { Some(n(u)?) } else { None },
            ..SimConfig::dopri(n(u)?, n(u)?)
        }
    };
    let ts = n(u)?;
    // Dormand-Prince takes up to Ts / h_min steps a sample; the simulator leaves bounding that
    // work to its caller (the runner refuses more than 1e10 in all), so this run bounds it too.
    if let Some(h_min) = sim_config.h_min
        && !(ts / h_min <= 1e4)
    {
        return Ok(());
    }
    if std::env::var_os("USM_FUZZ_DEBUG").is_some() {
        eprintln!("{plant:?}\n{disturbance:?}\n{sim_config:?}, ts = {ts}");
    }
    let Ok(mut sim) = Simulator::new(
        &plant,
        &disturbance,
        &sim_config,
        ts,
        &RandomStreams::new(0),
    ) else {
        return Ok(());
    };
    // Dormand-Prince's work per sample is bounded by Ts / h_min; keep a run short, and inside
    // the times f64 holds (Dormand-Prince does not end a sample whose end time is infinite).
    let samples = u.int_in_range(0u8..=16)?;
    if !((f64::from(samples) + 1.0) * ts).is_finite() {
        return Ok(());
    }
    for _ in 0..samples {
        let input = n(u)?;
        let before = sim.state();
        match sim.step(input) {
            Ok(report) => {
                let s = report.next;
                assert!(
                    s.x.is_finite() && s.v.is_finite() && s.z.is_finite(),
                    "{s:?}"
                );
            }
            Err(SimError::NonFiniteInput { .. }) => {
                assert!(!input.is_finite());
                assert_eq!(sim.state(), before);
            }
            Err(_) => {
                assert_eq!(sim.state(), before);
                break;
            }
        }
    }
    Ok(())
}

fn bounded(u: &mut Unstructured<'_>) -> Result<()> {
    let mut n = |u: &mut Unstructured<'_>| num(u);
    let b0 = log_in(u, 1.0, 1e4)? * if u.arbitrary()? { -1.0 } else { 1.0 };
    let plant = PlantParams {
        a1: in_range(u, 0.0, 1e3)?,
        a0: in_range(u, 0.0, 1e5)?,
        b0,
        x0: in_range(u, -10.0, 10.0)?,
        v0: in_range(u, -10.0, 10.0)?,
        friction: friction(u, &mut n, true)?,
    };
    let (disturbance, d_max) = match u.int_in_range(0u8..=2)? {
        0 => (DisturbanceConfig::None, 0.0),
        1 => {
            let value = in_range(u, -1e3, 1e3)?;
            (
                DisturbanceConfig::Constant(ConstantDisturbance { value }),
                value.abs(),
            )
        }
        _ => {
            let amplitude = in_range(u, 0.0, 1e3)?;
            let d = SineDisturbance {
                amplitude,
                frequency: in_range(u, 0.0, 100.0)?,
                phase: in_range(u, -4.0, 4.0)?,
            };
            (DisturbanceConfig::Sine(d), amplitude)
        }
    };
    let ts = log_in(u, 1e-5, 1e-3)?;
    let samples = u.int_in_range(1u32..=64)?;
    let u_max = 10.0;
    // A speed bound for the whole run. With E = v^2/2 + a0 x^2/2 (a1, a0 >= 0),
    // dE/dt = v (-a1 v + b0 u + d + F) <= |v| (M + c |v|), so S = sqrt(2E) >= |v| obeys
    // dS/dt <= M + c S: S(T) <= (S0 + M/c) e^(cT) - M/c (S0 + M T for c = 0). Static models:
    // |F| <= alpha0 + alpha1 + alpha2, c = 0. LuGre: |sigma0 z| <= g_max (z starts at 0),
    // |dz/dt| <= |v| (1 + g_max / g_min), so c = sigma2 + sigma1 (1 + g_max / g_min).
    let (f_max, c) = match &plant.friction {
        FrictionConfig::None => (0.0, 0.0),
        FrictionConfig::Stribeck(p) => (p.alpha0 + p.alpha1 + p.alpha2, 0.0),
        FrictionConfig::Karnopp(p) => (p.alpha0 + p.alpha1 + p.alpha2, 0.0),
        FrictionConfig::Lugre(p) => {
            let g_max = p.alpha0 + p.alpha1 + p.alpha2;
            (g_max, p.sigma2 + p.sigma1 * (1.0 + g_max / p.alpha0))
        }
    };
    let m = b0.abs() * u_max + d_max + f_max;
    let s0 = (plant.v0 * plant.v0 + plant.a0 * plant.x0 * plant.x0).sqrt();
    let t_end = f64::from(samples) * ts;
    let speed_bound = if c * t_end < 1e-12 {
        s0 + m * t_end
    } else {
        (s0 + m / c) * (c * t_end).exp() - m / c
    };
    if !(speed_bound.is_finite() && speed_bound < 1e5) {
        return Ok(()); // a run that would need an unaffordable number of steps
    }
    let max_speed = speed_bound.max(1.0);
    let dopri = u.arbitrary()?;
    let sim_config = if dopri {
        // Dormand-Prince accepts a step at h_min whatever its error: h_min must be inside the
        // explicit method's stability bound for the stiffness up to max_speed, as RK4's substep.
        let Ok(model) = plant.friction.build() else {
            panic!("bounded valid friction parameters are refused: {plant:?}");
        };
        let linear = LinearPlant::new(&plant).expect("a bounded plant is valid");
        let stiffness = linear.pole_magnitude() + model.stiffness(max_speed);
        let h_min = ts.min(RK4_STABILITY_LIMIT / stiffness);
        if h_min < ts * 1e-4 {
            return Ok(());
        }
        SimConfig {
            h_min: Some(h_min),
            ..SimConfig::dopri(1e-6, 1e-9)
        }
    } else {
        SimConfig {
            max_speed: Some(max_speed),
            ..SimConfig::rk4(10)
        }
    };
    let streams = RandomStreams::new(0);
    let mut sim = match Simulator::new(&plant, &disturbance, &sim_config, ts, &streams) {
        Ok(sim) => sim,
        Err(ConfigError::TooStiff { needed, .. }) if !dopri => {
            // the substeps the check asks for, if a run with them stays affordable
            let Ok(substeps) = u32::try_from(needed) else {
                return Ok(());
            };
            if substeps > 2000 {
                return Ok(());
            }
            let sim_config = SimConfig {
                max_speed: Some(max_speed),
                ..SimConfig::rk4(substeps)
            };
            Simulator::new(&plant, &disturbance, &sim_config, ts, &streams)
                .unwrap_or_else(|e| panic!("the substeps the check asked for are refused: {e}"))
        }
        Err(e) => panic!("bounded valid parameters are refused: {e}\n{plant:?}"),
    };
    for _ in 0..samples {
        let input = in_range(u, -u_max, u_max)?;
        let report = sim.step(input).unwrap_or_else(|e| {
            panic!(
                "a bounded input failed: {e}\n{plant:?}\n{disturbance:?}\n{sim_config:?}, ts = {ts}"
            )
        });
        let s = report.next;
        assert!(
            s.x.is_finite() && s.v.is_finite() && s.z.is_finite(),
            "{s:?}"
        );
        assert!(
            s.v.abs() <= speed_bound * 1.01 + 1e-9,
            "|v| = {} above the bound {speed_bound}",
            s.v.abs()
        );
    }
    Ok(())
}

fuzz_target!(|bytes: &[u8]| {
    let mut u = Unstructured::new(bytes);
    let _ = if u.arbitrary::<bool>().unwrap_or(false) {
        bounded(&mut u)
    } else {
        anything(&mut u)
    };
});
