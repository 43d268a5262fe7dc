//! One controller step: ISMC-NN (f64 and f32, 3 and 5 nodes, the paper's law and with the
//! practical options on), the paper's ISMC, and the PID baseline.
//!
//! Each controller is stepped through one second of its own closed loop on the paper scenario
//! (plant (26), eq. (2) with the paper's sign, `x_d = sin(2 pi t)` mm), recorded from `t = 1` s
//! on: the reference and measurements of that run, from the controller's state at `t = 1` s,
//! which is restored at the end of each pass. The controller thus works in the regime it is
//! built for (a converged loop, `theta` changing sign from sample to sample), however many
//! millions of steps the harness takes. The whole output (`u` and its parts) is made and kept.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use ismc_nn::{
    Controller, IsmcNnConfig, Measurement, NominalModel, PidConfig, Real, Reference, SVector,
    SurfaceGains, Telemetry, VelocitySource,
};
use usm_plant::{
    DisturbanceConfig, FrictionConfig, FrictionSign, PlantParams, RandomStreams, SimConfig,
    Simulator, StribeckParams,
};

/// Samples per second.
const RATE: usize = 10_000;

/// A recorded second of a controller's closed loop, and its state at the start of it.
struct Recording<T: Real, C: Controller<T>> {
    state: C::State,
    stream: Vec<(Reference<T>, Measurement<T>)>,
}

/// Runs `controller` for 2 s on the paper scenario and keeps the second second.
fn record<T: Real, C: Controller<T>>(controller: &C) -> Recording<T, C> {
    let plant = PlantParams {
        friction: FrictionConfig::Stribeck(StribeckParams {
            sign: FrictionSign::Paper,
            ..StribeckParams::default()
        }),
        ..PlantParams::default()
    };
    let streams = RandomStreams::new(0);
    let mut sim = Simulator::new(
        &plant,
        &DisturbanceConfig::None,
        &SimConfig::rk4(10),
        1e-4,
        &streams,
    )
    .expect("the paper's plant");
    let tau = std::f64::consts::TAU;
    let real = |x: f64| -> T { nalgebra::convert(x) };
    let mut state = controller.initial_state();
    let mut kept = None;
    let mut stream = Vec::with_capacity(RATE);
    for k in 0..2 * RATE {
        if k == RATE {
            kept = Some(state.clone());
        }
        let t = k as f64 * 1e-4;
        let (s, c) = (tau * t).sin_cos();
        let r = Reference {
            x: real(s),
            v: real(tau * c),
            a: real(-tau * tau * s),
        };
        let p = sim.state();
        let m = Measurement::full(real(p.x), real(p.v));
        let u = controller.step(&mut state, &r, &m).u();
        if k >= RATE {
            stream.push((r, m));
        }
        let u: f64 = u.to_subset().expect("an f32 or f64 is an f64");
        sim.step(u).expect("the loop stays finite");
    }
    Recording {
        state: kept.expect("two seconds"),
        stream,
    }
}

/// Steps `controller` through its recording, one sample per iteration.
fn bench_steps<T: Real, C: Controller<T>>(c: &mut Criterion, name: &str, controller: &C) {
    let Recording {
        state: start,
        stream,
    } = record(controller);
    let mut state = start.clone();
    let mut k = 0;
    c.bench_function(name, |b| {
        b.iter(|| {
            let (r, m) = &stream[k];
            let out = controller.step(&mut state, black_box(r), black_box(m));
            // The whole output is made (a firmware logs its parts); no copy of it is timed.
            black_box(&out);
            k += 1;
            if k == stream.len() {
                k = 0;
                state = start.clone();
            }
        })
    });
}

/// The paper's settings with `N` nodes: L = diag(100, 200, 200, ...).
fn paper<T: Real, const N: usize>() -> IsmcNnConfig<T, N> {
    let l = SVector::<T, N>::from_fn(|i, _| nalgebra::convert(if i == 0 { 100.0 } else { 200.0 }));
    IsmcNnConfig::new(
        SurfaceGains::paper(),
        NominalModel::paper(),
        l,
        nalgebra::convert(0.1),
    )
}

/// The paper's settings with the practical options on: +/-10 V limits with anti-windup, a
/// boundary layer, a bounded km, and the velocity estimated from position at 800 Hz.
fn practical<T: Real, const N: usize>() -> IsmcNnConfig<T, N> {
    let mut config = paper::<T, N>();
    config.u_min = Some(nalgebra::convert(-10.0));
    config.u_max = Some(nalgebra::convert(10.0));
    config.boundary_layer = Some(nalgebra::convert(0.5));
    config.km_max = Some(nalgebra::convert(50.0));
    config.velocity = VelocitySource::Estimated {
        cutoff_hz: nalgebra::convert(800.0),
    };
    config
}

fn ismc_nn<T: Real, const N: usize>(c: &mut Criterion, precision: &str) {
    for (options, config) in [
        ("paper", paper::<T, N>()),
        ("practical", practical::<T, N>()),
    ] {
        let controller = config.build().expect("valid settings");
        let name = format!("controller/ismc-nn/{precision}/{N}-nodes/{options}");
        bench_steps(c, &name, &controller);
    }
}

fn controllers(c: &mut Criterion) {
    ismc_nn::<f64, 3>(c, "f64");
    ismc_nn::<f64, 5>(c, "f64");
    ismc_nn::<f32, 3>(c, "f32");
    ismc_nn::<f32, 5>(c, "f32");

    let ismc = paper::<f64, 3>().without_network().build().expect("valid");
    bench_steps(c, "controller/ismc/f64/paper", &ismc);

    // configs/paper-pid.toml's PID
    let mut pid = PidConfig::new(151.77, 25304.0, 0.26275);
    pid.derivative_setpoint_weight = 1.0;
    let pid = pid.build().expect("valid");
    bench_steps(c, "controller/pid/f64", &pid);
}

criterion_group!(benches, controllers);
criterion_main!(benches);
