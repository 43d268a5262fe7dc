//! Nothing in a controller step allocates: measured with a counting global allocator.
//!
//! The allocator counts every thread's allocations, so this test runs without the test harness
//! (`harness = false`): its `main` is the only thread.

use ismc_nn::{
    Controller, IsmcNnConfig, Measurement, NominalModel, PidConfig, Reference, VelocitySource,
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
        // The fault path too.
        sum += ismc.step(&mut s1, &r, &Measurement::full(f64::NAN, 0.0)).u;
    }
    let stats = region.change();
    assert!(sum.is_finite());
    assert_eq!(stats.allocations, 0, "{stats:?}");
    assert_eq!(stats.reallocations, 0, "{stats:?}");
}
