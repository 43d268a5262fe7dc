//! Nothing in a controller step allocates: measured with a counting global allocator.
//!
//! The allocator counts every thread's allocations, so this test runs without the test harness
//! (`harness = false`): its `main` is the only thread.

use ismc_nn::{
    CompositeConfig, CompositeForm, CompositeIsmcNn, Controller, IsmcNnConfig, Measurement,
    NominalModel, PidConfig, Reference, VelocitySource,
};
use stats_alloc::{INSTRUMENTED_SYSTEM, Region, StatsAlloc};
use std::alloc::System;

#[global_allocator]
static GLOBAL: &StatsAlloc<System> = &INSTRUMENTED_SYSTEM;

fn main() {
    steps_do_not_allocate();
    println!("test steps_do_not_allocate ... ok");
}

fn steps_do_not_allocate() {
    let mut config = IsmcNnConfig::<f64, 3>::paper();
    config.u_min = Some(-10.0);
    config.u_max = Some(10.0);
    config.velocity = VelocitySource::Estimated { cutoff_hz: 300.0 };
    let ismc = config.build().expect("valid");
    let mut pid_config = PidConfig::new(5.0, 100.0, 0.01);
    pid_config.feedforward = Some(NominalModel::paper());
    let pid = pid_config.build().expect("valid");
    // The composite law in both forms (the Newton form solves by Cholesky), 5 nodes (the
    // Jacobi sweeps) as well as 3 (the closed form).
    let newton = CompositeConfig::recommended();
    let gradient = CompositeConfig {
        form: CompositeForm::Gradient,
        ..newton
    };
    let c3 = CompositeIsmcNn::new(&config, Some(&newton)).expect("valid");
    let mut config5 = IsmcNnConfig::<f64, 5>::new(
        config.gains(),
        NominalModel::paper(),
        nalgebra::SVector::from_element(100.0),
        0.1,
    );
    config5.velocity = config.velocity;
    let c5 = CompositeIsmcNn::new(&config5, Some(&gradient)).expect("valid");
    // and with the model-error columns (two more Cholesky solves, 3 and N)
    let joint = CompositeConfig {
        model_errors: true,
        ..newton
    };
    let c5m = CompositeIsmcNn::new(&config5, Some(&joint)).expect("valid");
    let mut s5m = c5m.initial_state();
    // and with their compensation in the output and a residual limit (3 nodes)
    let compensated = CompositeConfig {
        model_errors: true,
        compensate_model_errors: true,
        residual_limit: Some(50.0),
        ..newton
    };
    let c3c = CompositeIsmcNn::new(&config, Some(&compensated)).expect("valid");
    let mut s3c = c3c.initial_state();
    let mut corrected = 0;
    let (mut s3, mut s5) = (c3.initial_state(), c5.initial_state());
    let (mut s1, mut s2) = (ismc.initial_state(), pid.initial_state());
    let mut sum = 0.0;

    let region = Region::new(GLOBAL);
    for k in 0..10_000 {
        let t = k as f64 * 1e-4;
        let w = 2.0 * std::f64::consts::PI;
        let r = Reference {
            x: (w * t).sin(),
            v: w * (w * t).cos(),
            a: -w * w * (w * t).sin(),
        };
        let m = Measurement::full(0.9 * r.x, 0.9 * r.v);
        sum += ismc.step(&mut s1, &r, &m).u + pid.step(&mut s2, &r, &m).u;
        sum += c3.step(&mut s3, &r, &m).base.u + c5.step(&mut s5, &r, &m).base.u;
        sum += c5m.step(&mut s5m, &r, &m).base.u;
        let out = c3c.step(&mut s3c, &r, &m);
        sum += out.base.u;
        corrected += usize::from(out.composite.and_then(|t| t.compensation).is_some());
        // The fault path too.
        sum += ismc.step(&mut s1, &r, &Measurement::full(f64::NAN, 0.0)).u;
        if k % 100 == 0 {
            sum += c3
                .step(&mut s3, &r, &Measurement::full(f64::NAN, 0.0))
                .base
                .u;
        }
    }
    let stats = region.change();
    assert!(sum.is_finite());
    assert!(
        s3.memory.q.trace() > 0.0 && s5.memory.q.trace() > 0.0 && s5m.model.q_mm.trace() > 0.0,
        "the memories filled"
    );
    assert!(
        corrected > 9_000,
        "the compensation ran at {corrected} samples"
    );
    assert_eq!(stats.allocations, 0, "{stats:?}");
    assert_eq!(stats.reallocations, 0, "{stats:?}");
}
