//! LuGre under a slowly ramped force: elastic pre-sliding below breakaway, with the
//! displacement and the residual after unloading that the LuGre equations give, and breakaway
//! at the static level Fs = alpha0 + alpha1, not at the Coulomb level alpha0.
//!
//! The plant is a free mass, x'' = u + F (a1 = a0 = 0, b0 = 1: u is the applied force per
//! mass, mm/s^2). At a speed small enough that g(v) = Fs, monotone loading from rest gives
//! dz/dx = 1 - sigma0 z / Fs, so z = (Fs / sigma0)(1 - exp(-sigma0 x / Fs)), and the
//! quasi-static balance sigma0 z = u (the other terms of F vanish with v) gives
//!
//! ```text
//! x(u) = -(Fs / sigma0) ln(1 - u / Fs)                 loading, u < Fs
//! ```
//!
//! (~ u / sigma0 for u << Fs; no finite x balances u >= Fs: breakaway). Unloading from u0 to
//! 0 with v < 0, z > 0: dz/dx = 1 + sigma0 z / Fs, so the mover comes back by
//! (Fs / sigma0) ln(1 + u0 / Fs) and stays at
//!
//! ```text
//! x_residual = -(Fs / sigma0) ln(1 - (u0 / Fs)^2)
//! ```

use usm_plant::{
    DisturbanceConfig, FrictionConfig, LuGreParams, PlantParams, RandomStreams, SimConfig,
    Simulator,
};

const SIGMA0: f64 = 1e5;
const TS: f64 = 1e-4;

fn lugre(alpha1: f64) -> LuGreParams {
    LuGreParams {
        alpha0: 1.0,
        alpha1,
        alpha2: 0.5,
        beta1: 20.0,
        beta2: 1.5,
        sigma0: SIGMA0,
        // critically damped bristle: sigma1 = 2 sqrt(sigma0)
        sigma1: 2.0 * SIGMA0.sqrt(),
        sigma2: 0.0,
    }
}

fn free_mass(friction: LuGreParams) -> Simulator {
    let plant = PlantParams {
        a1: 0.0,
        a0: 0.0,
        b0: 1.0,
        x0: 0.0,
        v0: 0.0,
        friction: FrictionConfig::Lugre(friction),
    };
    let sim = SimConfig {
        max_speed: Some(1.0),
        ..SimConfig::rk4(10)
    };
    Simulator::new(
        &plant,
        &DisturbanceConfig::None,
        &sim,
        TS,
        &RandomStreams::new(0),
    )
    .expect("valid")
}

/// Ramps u at `rate` (mm/s^2 per s) from `from` to `to`, returns the state at the end.
fn ramp(sim: &mut Simulator, from: f64, to: f64, rate: f64) -> (f64, f64) {
    let samples = ((to - from).abs() / rate / TS).round() as u64;
    for k in 0..=samples {
        let u = from + (to - from) * k as f64 / samples as f64;
        sim.step(u).expect("finite");
    }
    let s = sim.state();
    (s.x, s.v)
}

/// Holds u for `seconds`, returns the state at the end.
fn hold(sim: &mut Simulator, u: f64, seconds: f64) -> (f64, f64) {
    for _ in 0..(seconds / TS).round() as u64 {
        sim.step(u).expect("finite");
    }
    let s = sim.state();
    (s.x, s.v)
}

#[test]
fn below_breakaway_the_displacement_is_elastic_and_follows_the_lugre_curve() {
    let fs = 2.1;
    let mut sim = free_mass(lugre(1.1));
    let mut u0 = 0.0;
    for fraction in [0.1, 0.3, 0.5, 0.7] {
        let u = fraction * fs;
        let (x, v) = ramp(&mut sim, u0, u, 0.5);
        u0 = u;
        let expected = -(fs / SIGMA0) * (1.0 - fraction).ln();
        assert!(
            (x - expected).abs() < 0.02 * expected,
            "u = {u}: x = {x:e} mm, LuGre gives {expected:e} mm"
        );
        // small: about u / sigma0, micrometres or less, and creeping, not sliding
        assert!(x < 3.0 * u / SIGMA0, "x = {x:e}");
        assert!(v.abs() < 1e-4, "v = {v:e} mm/s");
    }
    // Unload from 0.7 Fs to 0: back by (Fs/sigma0) ln(1.7), to the residual.
    let (x, _) = ramp(&mut sim, u0, 0.0, 0.5);
    // let the bristle settle with no force
    let (x_settled, v) = hold(&mut sim, 0.0, 0.5);
    let residual = -(fs / SIGMA0) * (1.0 - 0.7f64 * 0.7).ln();
    assert!(
        (x_settled - residual).abs() < 0.03 * residual,
        "x = {x:e}, settled {x_settled:e} mm, LuGre gives {residual:e} mm"
    );
    assert!(v.abs() < 1e-6);
}

/// The breakaway force: the applied force at which the displacement leaves the elastic
/// range, x > 10 Fs / sigma0 (the loading curve reaches it only at u = Fs (1 - e^-10), so
/// elastic creep alone cannot), under a ramp of 0.1 mm/s^2 per s. With the Stribeck excess
/// (Fs = 2.1) it is Fs to within a few percent; without it (alpha1 = 0) it is the Coulomb
/// level alpha0 = 1.
#[test]
fn breakaway_is_at_the_static_level() {
    for (alpha1, fs) in [(1.1, 2.1), (0.0, 1.0)] {
        let mut sim = free_mass(lugre(alpha1));
        let rate = 0.1;
        let mut breakaway = None;
        for k in 0.. {
            let u = rate * k as f64 * TS;
            if u > 1.5 * fs {
                break;
            }
            sim.step(u).expect("finite");
            if sim.state().x > 10.0 * fs / SIGMA0 {
                breakaway = Some(u);
                break;
            }
        }
        let u = breakaway.expect("the mover breaks away below 1.5 Fs");
        assert!(
            (0.97 * fs..1.04 * fs).contains(&u),
            "alpha1 = {alpha1}: breakaway at {u}, Fs = {fs}"
        );
    }
}
