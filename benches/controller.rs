//! One controller step: ISMC-NN (f64 and f32, 3 and 5 nodes, the paper's law and with the
//! practical options on), the paper's ISMC, and the PID baseline.
//!
//! Each step is fed the next sample of one period of a recorded-like stream (the paper's
//! reference `x_d = sin(2 pi t)` mm at 10 kHz, and a position and velocity a few um off it), so
//! that the signs of `v` and `theta` change as they do in a run and the branches are not
//! trained on one input. The whole output (u and its parts) is made and kept.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use ismc_nn::{
    Controller, IsmcNnConfig, Measurement, NominalModel, PidConfig, Real, Reference, SVector,
    SurfaceGains, VelocitySource,
};

/// One period of the paper's reference at Ts = 1e-4 s, with a measurement near it.
fn stream<T: Real>() -> Vec<(Reference<T>, Measurement<T>)> {
    let tau = std::f64::consts::TAU;
    (0..10_000)
        .map(|k| {
            let t = k as f64 * 1e-4;
            let (s, c) = (tau * t).sin_cos();
            // A tracking error of a few um that changes sign at 7 Hz.
            let (es, ec) = (7.0 * tau * t).sin_cos();
            let x = s + 3e-3 * es;
            let v = tau * c + 3e-3 * 7.0 * tau * ec;
            let r = Reference {
                x: nalgebra::convert(s),
                v: nalgebra::convert(tau * c),
                a: nalgebra::convert(-tau * tau * s),
            };
            (
                r,
                Measurement::full(nalgebra::convert(x), nalgebra::convert(v)),
            )
        })
        .collect()
}

/// Steps `controller` through `stream`, one sample per iteration.
fn bench_steps<T: Real, C: Controller<T>>(
    c: &mut Criterion,
    name: &str,
    controller: &C,
    stream: &[(Reference<T>, Measurement<T>)],
) {
    let mut state = controller.initial_state();
    let mut k = 0;
    c.bench_function(name, |b| {
        b.iter(|| {
            let (r, m) = &stream[k];
            k = if k + 1 == stream.len() { 0 } else { k + 1 };
            let out = controller.step(&mut state, black_box(r), black_box(m));
            // The whole output is made (a firmware logs its parts); no copy of it is timed.
            black_box(&out);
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
    let stream = stream::<T>();
    for (options, config) in [
        ("paper", paper::<T, N>()),
        ("practical", practical::<T, N>()),
    ] {
        let controller = config.build().expect("valid settings");
        let name = format!("controller/ismc-nn/{precision}/{N}-nodes/{options}");
        bench_steps(c, &name, &controller, &stream);
    }
}

fn controllers(c: &mut Criterion) {
    ismc_nn::<f64, 3>(c, "f64");
    ismc_nn::<f64, 5>(c, "f64");
    ismc_nn::<f32, 3>(c, "f32");
    ismc_nn::<f32, 5>(c, "f32");

    let stream = stream::<f64>();
    let ismc = paper::<f64, 3>().without_network().build().expect("valid");
    bench_steps(c, "controller/ismc/f64/paper", &ismc, &stream);

    // configs/paper-pid.toml's PID
    let mut pid = PidConfig::new(151.77, 25304.0, 0.26275);
    pid.derivative_setpoint_weight = 1.0;
    let pid = pid.build().expect("valid");
    bench_steps(c, "controller/pid/f64", &pid, &stream);
}

criterion_group!(benches, controllers);
criterion_main!(benches);
