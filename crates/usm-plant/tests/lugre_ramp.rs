//! LuGre under a slowly ramped force, not only in its steady state: pre-sliding (the mover
//! sits on its bristles, displaced elastically by F / sigma0), creep below the breakaway force
//! and sliding above it at the speed of the steady-state curve.
//!
//! The plant: eq. (1) with a0 = 0, a1 = 202 1/s, b0 = 4940 mm/(V s^2), the default LuGre
//! (the paper's curve, sigma0 = 1e5 1/s^2, sigma1 = 300 1/s), from rest, with `b0 u` ramped at
//! 1 mm/s^2 per second. The friction's breakaway level is g(0) = alpha0 + alpha1 = 2.1 mm/s^2,
//! and a1 - alpha1 beta1 = 180 > 0, so below 2.1 mm/s^2 no sliding speed balances the force.

use usm_plant::{
    DisturbanceConfig, FrictionConfig, LuGreParams, PlantParams, RandomStreams, SimConfig,
    Simulator,
};

/// g(v) of eq. (2) with the paper's values (mm/s^2).
fn g(v: f64) -> f64 {
    let s = v.abs();
    1.0 + 1.1 * (-20.0 * s).exp() + 0.5 * (1.0 - (-1.5 * s).exp())
}

/// The sliding speed where a1 v + g(v) = f (f > 2.1 mm/s^2), by bisection.
fn sliding_speed(f: f64) -> f64 {
    let (mut lo, mut hi) = (0.0, 1.0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if 202.0 * mid + g(mid) < f {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}

#[test]
fn lugre_sticks_on_its_bristles_then_breaks_away_under_a_ramp() {
    let ts = 1e-3;
    let plant = PlantParams {
        a0: 0.0,
        friction: FrictionConfig::Lugre(LuGreParams::default()),
        ..PlantParams::default()
    };
    let mut sim = Simulator::new(
        &plant,
        &DisturbanceConfig::None,
        &SimConfig::dopri(1e-9, 1e-14),
        ts,
        &RandomStreams::new(0),
    )
    .expect("valid");
    let b0 = 4940.0;
    let rate = 1.0; // mm/s^2 of b0 u per second
    let (mut checked_elastic, mut checked_creep, mut checked_sliding) = (false, false, false);
    for k in 0..2600_u32 {
        let t = f64::from(k) * ts;
        let force = rate * t;
        let r = sim.step(force / b0).expect("finite");
        let (x, v) = (r.next.x, r.next.v);
        // The force at the end of the sample, where the state is reported.
        let f = rate * (t + ts);
        if (f - 0.1).abs() < 1e-9 {
            // Pre-sliding: x = F / sigma0 = 1e-6 mm, to a few % (the bristle's nonlinearity
            // sigma0 |z| / g is 5 % here).
            let elastic = f / 1e5;
            assert!((x / elastic - 1.0).abs() < 0.06, "x {x} vs {elastic}");
            checked_elastic = true;
        }
        if f <= 1.9 {
            // Stuck: the bristles load as z = F / sigma0, and the mover creeps at the rate
            // that keeps them loading, z' = v (1 - sigma0 z / g(0)) = ramp / sigma0, so
            // v = (ramp / sigma0) / (1 - F / g(0)): 1.05e-5 mm/s at 0.1 mm/s^2, 1.05e-4 at 1.9
            // (20 % for the speed's own effect on g). The displacement stays a few bristle
            // deflections, g(0) / sigma0 = 2.1e-5 mm.
            let creep = (rate / 1e5) / (1.0 - f / g(0.0));
            // after the start's transient (the bristles' period, 2 pi / sqrt(sigma0) = 0.02 s)
            assert!(
                f < 0.05 || (v / creep - 1.0).abs() < 0.2,
                "t {t}: v {v} vs {creep} mm/s at F {f}"
            );
            assert!(x.abs() < 2.5 * 2.1e-5, "t {t}: x {x} mm at F {f}");
            checked_creep |= (f - 1.9).abs() < 1e-9;
        }
        if (f - 2.5).abs() < 1e-9 {
            // Sliding at the steady-state speed of the force, 2.2e-3 mm/s, to 5 % (the speed
            // lags the ramp by about 1 / 180 s).
            let expected = sliding_speed(f);
            assert!(
                (v / expected - 1.0).abs() < 0.05,
                "v {v} vs {expected} mm/s at F {f}"
            );
            assert!(v > 10.0 * 1.05e-4, "sliding, far above the creep: {v}");
            checked_sliding = true;
        }
    }
    assert!(checked_elastic && checked_creep && checked_sliding);
}
