//! The plant stays finite for bounded inputs under every friction model, and inside the speed
//! bound its energy gives: a stable plant (a1, a0 >= 0), bounded friction parameters,
//! |u| <= 10 V, a bounded disturbance, RK4 with the substeps its stiffness check asks for or
//! Dormand-Prince with h_min inside the same stability bound.

use proptest::prelude::*;
use usm_plant::sim::RK4_STABILITY_LIMIT;
use usm_plant::{
    ConfigError, ConstantDisturbance, DisturbanceConfig, Friction, FrictionConfig, FrictionSign,
    KarnoppParams, LinearPlant, LuGreParams, PlantParams, RandomStreams, SimConfig, Simulator,
    StribeckParams,
};

fn friction() -> impl Strategy<Value = FrictionConfig> {
    let curve = (
        0.01..10.0f64,
        0.0..10.0f64,
        0.0..10.0f64,
        0.0..50.0f64,
        0.0..10.0f64,
    );
    prop_oneof![
        Just(FrictionConfig::None),
        (curve.clone(), any::<bool>()).prop_map(
            |((alpha0, alpha1, alpha2, beta1, beta2), paper)| {
                FrictionConfig::Stribeck(StribeckParams {
                    sign: if paper {
                        FrictionSign::Paper
                    } else {
                        FrictionSign::Opposing
                    },
                    alpha0,
                    alpha1,
                    alpha2,
                    beta1,
                    beta2,
                })
            }
        ),
        (curve.clone(), 1e-4..1e-2f64, 1.0..1e4f64).prop_map(
            |((alpha0, alpha1, alpha2, beta1, beta2), v_stick, stick_rate)| {
                FrictionConfig::Karnopp(KarnoppParams {
                    alpha0,
                    alpha1,
                    alpha2,
                    beta1,
                    beta2,
                    v_stick,
                    stick_rate,
                })
            }
        ),
        (curve, 1e3..1e5f64, 0.0..1.0f64, 0.0..10.0f64).prop_map(
            |((alpha0, alpha1, alpha2, beta1, beta2), sigma0, damping, sigma2)| {
                FrictionConfig::Lugre(LuGreParams {
                    alpha0,
                    alpha1,
                    alpha2,
                    beta1,
                    beta2,
                    sigma0,
                    sigma1: damping * 2.0 * sigma0.sqrt(),
                    sigma2,
                })
            }
        ),
    ]
}

/// A bound on |v| over [0, T]: with E = v^2/2 + a0 x^2/2 (a1, a0 >= 0),
/// dE/dt = v (-a1 v + b0 u + d + F) <= |v| (M + c |v|), so S = sqrt(2E) >= |v| obeys
/// dS/dt <= M + c S and S(T) <= (S0 + M/c) e^(cT) - M/c (S0 + M T for c = 0). For a static
/// model |F| <= alpha0 + alpha1 + alpha2 and c = 0; for LuGre |sigma0 z| <= g_max (z starts at
/// 0), |dz/dt| <= |v| (1 + g_max / g_min), so c = sigma2 + sigma1 (1 + g_max / g_min).
fn speed_bound(plant: &PlantParams, u_max: f64, d_max: f64, t_end: f64) -> f64 {
    let (f_max, c) = match &plant.friction {
        FrictionConfig::None => (0.0, 0.0),
        FrictionConfig::Stribeck(p) => (p.alpha0 + p.alpha1 + p.alpha2, 0.0),
        FrictionConfig::Karnopp(p) => (p.alpha0 + p.alpha1 + p.alpha2, 0.0),
        FrictionConfig::Lugre(p) => {
            let g_max = p.alpha0 + p.alpha1 + p.alpha2;
            (g_max, p.sigma2 + p.sigma1 * (1.0 + g_max / p.alpha0))
        }
    };
    let m = plant.b0.abs() * u_max + d_max + f_max;
    let s0 = (plant.v0 * plant.v0 + plant.a0 * plant.x0 * plant.x0).sqrt();
    if c * t_end < 1e-12 {
        s0 + m * t_end
    } else {
        (s0 + m / c) * (c * t_end).exp() - m / c
    }
}

/// `cases` cases from a fixed seed, so that every run of the suite tries the same inputs and a
/// failure is reproduced by running the test again; `PROPTEST_RNG_SEED=N` tries other inputs.
fn seeded(cases: u32) -> ProptestConfig {
    let mut config = ProptestConfig::with_cases(cases);
    if std::env::var_os("PROPTEST_RNG_SEED").is_none() {
        config.rng_seed = proptest::test_runner::RngSeed::Fixed(0x5eed_2026);
    }
    config
}

proptest! {
    #![proptest_config(seeded(256))]

    #[test]
    fn the_plant_stays_finite_and_inside_its_speed_bound(
        a1 in 0.0..500.0f64, a0 in 0.0..1e4f64,
        b0 in prop_oneof![100.0..1e4f64, -1e4..-100.0f64],
        x0 in -1.0..1.0f64, v0 in -1.0..1.0f64,
        friction in friction(),
        d in -100.0..100.0f64,
        dopri in any::<bool>(),
        inputs in proptest::collection::vec(-10.0..10.0f64, 1..100),
    ) {
        let ts = 1e-4;
        let plant = PlantParams { a1, a0, b0, x0, v0, friction };
        let disturbance = DisturbanceConfig::Constant(ConstantDisturbance { value: d });
        let bound = speed_bound(&plant, 10.0, d.abs(), inputs.len() as f64 * ts);
        // A stiff LuGre bristle (large sigma1 / alpha0) over a long input sequence gives a bound
        // beyond f64 (e^(cT) overflows): no speed bound to check, nor a finite max_speed to give.
        prop_assume!(bound.is_finite(), "no finite speed bound");
        let max_speed = bound.max(1.0);
        let sim_config = if dopri {
            let model = plant.friction.build().expect("valid");
            let linear = LinearPlant::new(&plant).expect("valid");
            let stiffness = linear.pole_magnitude() + model.stiffness(max_speed);
            let h_min = ts.min(RK4_STABILITY_LIMIT / stiffness);
            SimConfig { h_min: Some(h_min), ..SimConfig::dopri(1e-6, 1e-9) }
        } else {
            SimConfig { max_speed: Some(max_speed), ..SimConfig::rk4(10) }
        };
        let streams = RandomStreams::new(0);
        let mut sim = match Simulator::new(&plant, &disturbance, &sim_config, ts, &streams) {
            Ok(sim) => sim,
            Err(ConfigError::TooStiff { needed, .. }) => {
                prop_assume!(needed <= 400, "too many substeps for a test");
                let sim_config = SimConfig { max_speed: Some(max_speed), ..SimConfig::rk4(needed as u32) };
                Simulator::new(&plant, &disturbance, &sim_config, ts, &streams).expect("the substeps the check asked for")
            }
            Err(e) => return Err(TestCaseError::fail(format!("valid parameters refused: {e}"))),
        };
        for u in inputs {
            let report = sim.step(u).map_err(|e| TestCaseError::fail(format!("{e}: {plant:?}")))?;
            let s = report.next;
            prop_assert!(s.x.is_finite() && s.v.is_finite() && s.z.is_finite(), "{s:?}");
            prop_assert!(s.v.abs() <= bound * 1.001 + 1e-9, "|v| = {} above {bound}", s.v.abs());
            prop_assert!(report.friction.is_finite() && report.accel.is_finite());
        }
    }
}
