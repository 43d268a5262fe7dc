//! One plant step: one controller sample of eq. (1) (10 RK4 substeps, friction and disturbance
//! at every stage), per friction model, through `Simulator::specialise` as the runner steps it
//! (the model's own type, no dispatch at a stage).
//!
//! The plant is driven by the model feed-forward of the paper's reference `x_d = sin(2 pi t)`
//! mm on plant (26), cycled over one period, so that it moves back and forth through `v = 0`
//! as in a run. LuGre has the levels of `configs/realistic.toml` (its bristle stiffness needs
//! them for 10 substeps); the other models have eq. (2)'s paper values.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use usm_plant::{
    DisturbanceConfig, Friction, FrictionConfig, KarnoppParams, LuGreParams, PlantParams,
    RandomStreams, SimConfig, Simulator, Specialised, StribeckParams,
};

/// Benches the steps of a specialised simulator under the drive `u`, cycled.
struct Steps<'a> {
    c: &'a mut Criterion,
    name: String,
    u: &'a [f64],
}

impl Specialised for Steps<'_> {
    type Output = ();

    fn call<F: Friction>(self, mut sim: Simulator<F>) {
        let u = self.u;
        let mut k = 0;
        self.c.bench_function(&self.name, |b| {
            b.iter(|| {
                let report = sim.step(black_box(u[k])).expect("the plant stays finite");
                k = if k + 1 == u.len() { 0 } else { k + 1 };
                report
            })
        });
    }
}

fn feedforward() -> Vec<f64> {
    let tau = std::f64::consts::TAU;
    (0..10_000)
        .map(|k| {
            let (s, c) = (tau * k as f64 * 1e-4).sin_cos();
            // u = (x_d'' + a1 x_d' + a0 x_d) / b0
            (-tau * tau * s + 202.0 * tau * c + 248.4 * s) / 4940.0
        })
        .collect()
}

fn plant_steps(c: &mut Criterion) {
    let lugre = LuGreParams {
        alpha0: 250.0,
        alpha1: 250.0,
        alpha2: 100.0,
        sigma0: 5e5,
        sigma1: 1200.0,
        ..LuGreParams::default()
    };
    let models = [
        ("none", FrictionConfig::None),
        (
            "stribeck",
            FrictionConfig::Stribeck(StribeckParams::default()),
        ),
        ("karnopp", FrictionConfig::Karnopp(KarnoppParams::default())),
        ("lugre", FrictionConfig::Lugre(lugre)),
    ];
    let u = feedforward();
    for (name, friction) in models {
        let plant = PlantParams {
            friction,
            ..PlantParams::default()
        };
        let streams = RandomStreams::new(0);
        let sim = Simulator::new(
            &plant,
            &DisturbanceConfig::None,
            &SimConfig::rk4(10),
            1e-4,
            &streams,
        )
        .expect("a valid plant");
        sim.specialise(Steps {
            c,
            name: format!("plant/{name}"),
            u: &u,
        });
    }
}

/// One sample of a staircase reference of 1000 speeds (2000 moves), at times spread over its
/// cycle: the move that holds a time is found by a binary search, not a scan of the moves.
fn staircase_samples(c: &mut Criterion) {
    use usm_plant::reference::{Reference, StaircaseParams};
    let params = StaircaseParams {
        speeds: (1..=1000).map(|i| 0.01 * f64::from(i)).collect(),
        ..StaircaseParams::default()
    };
    let staircase = params.build().expect("a valid staircase");
    let period = staircase.period();
    let times: Vec<f64> = (0..1000).map(|k| period * f64::from(k) / 1000.0).collect();
    let mut k = 0;
    c.bench_function("reference/staircase-1000-speeds", |b| {
        b.iter(|| {
            k = (k + 1) % times.len();
            black_box(staircase.sample(black_box(times[k])))
        })
    });
}

criterion_group!(benches, plant_steps, staircase_samples);
criterion_main!(benches);
