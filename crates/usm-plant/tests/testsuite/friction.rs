//! Friction models: passivity, stick-slip, LuGre steady state, the stiffness check, and a
//! friction brought by the test through the trait.

use usm_plant::friction::sign;
use usm_plant::{
    ConfigError, Disturbance, DisturbanceConfig, Friction, FrictionConfig, FrictionEval,
    FrictionSign, KarnoppParams, LinearPlant, LuGreParams, PlantParams, RandomStreams, SimConfig,
    Simulator, StribeckParams,
};

/// Eq. (2)'s magnitude with the paper's values, written out independently of the crate.
fn fmag_paper(v: f64) -> f64 {
    let s = v.abs();
    1.0 + 1.1 * (-20.0 * s).exp() + 0.5 * (1.0 - (-1.5 * s).exp())
}

fn speeds() -> Vec<f64> {
    let mut v = vec![0.0, 1e-12, -1e-12, 1e-4, -1e-4, 5e-4, -9.99e-4, 1e-3, -1e-3];
    for k in -60..=60 {
        v.push(f64::from(k) * 0.173);
    }
    v
}

fn forces_ext() -> Vec<f64> {
    (-40..=40).map(|k| f64::from(k) * 0.37).collect()
}

#[test]
fn stribeck_opposing_never_adds_energy_and_paper_sign_does() {
    let opposing = StribeckParams::default().build().expect("paper values");
    let paper = StribeckParams {
        sign: FrictionSign::Paper,
        ..StribeckParams::default()
    }
    .build()
    .expect("paper values");
    for v in speeds() {
        let f = opposing.eval(v, 0.0, 0.0).force;
        assert!(f * v <= 0.0, "opposing: F v = {} at v = {v}", f * v);
        // and it is eq. (2) with the minus sign
        assert!((f + fmag_paper(v) * sign(v)).abs() < 1e-14);
        let fp = paper.eval(v, 0.0, 0.0).force;
        assert!((fp - fmag_paper(v) * sign(v)).abs() < 1e-14);
        if v != 0.0 {
            assert!(fp * v > 0.0, "the paper's sign accelerates the mover");
        }
    }
    assert_eq!(opposing.eval(0.0, 0.0, 5.0).force, 0.0, "sign(0) = 0");
}

#[test]
fn karnopp_never_adds_energy() {
    let k = KarnoppParams::default().build().expect("defaults");
    for v in speeds() {
        for f_ext in forces_ext() {
            let f = k.eval(v, 0.0, f_ext).force;
            assert!(f * v <= 0.0, "F v = {} at v = {v}, f_ext = {f_ext}", f * v);
            // never more than static friction
            assert!(f.abs() <= 2.1 + 1e-12);
        }
    }
}

fn coast(friction: FrictionConfig, v0: f64, seconds: f64) -> Vec<(f64, f64)> {
    // No viscous damping (a1 = 0): only friction can take energy out of the spring-mass.
    let plant = PlantParams {
        a1: 0.0,
        v0,
        friction,
        ..PlantParams::default()
    };
    let mut sim = Simulator::new(
        &plant,
        &DisturbanceConfig::None,
        &SimConfig::default(),
        1e-4,
        &RandomStreams::new(0),
    )
    .expect("valid");
    let n = (seconds / 1e-4) as usize;
    (0..n)
        .map(|_| {
            let r = sim.step(0.0).expect("finite");
            (r.next.x, r.next.v)
        })
        .collect()
}

/// E = v^2 / 2 + a0 x^2 / 2 (mm^2/s^2 per unit mass).
fn energy(x: f64, v: f64) -> f64 {
    0.5 * v * v + 0.5 * 248.4 * x * x
}

#[test]
fn coasting_energy_decreases_under_opposing_friction() {
    let v0 = 0.5;
    let e0 = energy(0.0, v0);
    for friction in [
        FrictionConfig::Stribeck(StribeckParams::default()),
        FrictionConfig::Karnopp(KarnoppParams::default()),
    ] {
        let traj = coast(friction.clone(), v0, 1.0);
        let mut prev = e0;
        for (k, &(x, v)) in traj.iter().enumerate() {
            let e = energy(x, v);
            // Non-increasing, up to rounding and the RK4 chatter of sign(v) at rest
            // (|v| ~ h Fs = 2e-5 mm/s, energy ~ 1e-10).
            assert!(
                e <= prev + 1e-9,
                "{friction:?}: energy rose at sample {k}: {prev} -> {e}"
            );
            prev = prev.min(e);
        }
        // It lost its energy but for the spring's at the position where static friction
        // holds it: a0 |x| <= Fs, so E <= Fs^2 / (2 a0) = 0.0089 (e0 = 0.125).
        let (x, v) = traj[traj.len() - 1];
        assert!(248.4 * x.abs() <= 2.1 + 1e-6, "{friction:?}: x = {x}");
        assert!(
            energy(x, v) <= 2.1 * 2.1 / (2.0 * 248.4) + 1e-6,
            "{friction:?}: E = {}",
            energy(x, v)
        );
    }
    // The paper's sign pumps energy in: the same test fails for it.
    let traj = coast(
        FrictionConfig::Stribeck(StribeckParams {
            sign: FrictionSign::Paper,
            ..StribeckParams::default()
        }),
        v0,
        1.0,
    );
    let (x, v) = traj[traj.len() - 1];
    assert!(energy(x, v) > 2.0 * e0);
}

fn mass_sim(friction: FrictionConfig) -> Simulator {
    // A pure mass (a1 = a0 = 0) from rest.
    let plant = PlantParams {
        a1: 0.0,
        a0: 0.0,
        friction,
        ..PlantParams::default()
    };
    Simulator::new(
        &plant,
        &DisturbanceConfig::None,
        &SimConfig::default(),
        1e-4,
        &RandomStreams::new(0),
    )
    .expect("valid")
}

#[test]
fn karnopp_sticks_below_breakaway_and_slides_above() {
    let fs = 1.0 + 1.1; // alpha0 + alpha1
    let b0 = 4940.0;
    // 90 % of static friction: stays put, friction balances the push exactly.
    let mut sim = mass_sim(FrictionConfig::Karnopp(KarnoppParams::default()));
    for _ in 0..5000 {
        let r = sim.step(0.9 * fs / b0).expect("finite");
        assert!((r.friction + 0.9 * fs).abs() < 1e-12);
    }
    let s = sim.state();
    assert!(s.x.abs() < 1e-12 && s.v.abs() < 1e-12, "moved: {s:?}");
    // 110 %: breaks away; past the band the kinetic friction Fmag(v) < Fs, so the net
    // acceleration is at least 0.1 Fs: x >= 0.1 Fs t^2 / 2.
    let mut sim = mass_sim(FrictionConfig::Karnopp(KarnoppParams::default()));
    for _ in 0..5000 {
        sim.step(1.1 * fs / b0).expect("finite");
    }
    let s = sim.state();
    assert!(
        s.v > 0.1 * fs * 0.5 && s.x > 0.1 * fs * 0.25 / 2.0,
        "stuck: {s:?}"
    );
    // and the friction is then eq. (2)'s kinetic value
    let r = sim.step(1.1 * fs / b0).expect("finite");
    assert!((r.friction + fmag_paper(s.v)).abs() < 1e-9);
}

#[test]
fn karnopp_sticks_at_a_reversal_with_no_drift() {
    // A spring-mass coasting to rest: once stuck, the position does not drift.
    let traj = coast(FrictionConfig::Karnopp(KarnoppParams::default()), 0.5, 1.5);
    let (x_end, v_end) = traj[traj.len() - 1];
    let (x_mid, _) = traj[traj.len() - 3000];
    assert!(v_end.abs() < 1e-9, "v = {v_end}");
    assert!((x_end - x_mid).abs() < 1e-9, "drifted {} mm", x_end - x_mid);
    assert!(x_end != 0.0, "stuck off-centre, held by static friction");
}

#[test]
fn lugre_steady_state_is_the_stribeck_curve() {
    for sigma2 in [0.0, 0.3] {
        let m = LuGreParams {
            sigma2,
            ..LuGreParams::default()
        }
        .build()
        .expect("defaults");
        for v in [-6.0, -1.0, -0.05, 0.01, 0.1, 0.5, 1.0, 3.0, 6.0] {
            // Hold v constant and let the bristle settle: explicit Euler, dt well below the
            // bristle time constant g / (sigma0 |v|), for 40 time constants.
            let tau = fmag_paper(v) / (1e5 * f64::abs(v));
            let dt = tau / 200.0;
            let mut z = 0.0;
            for _ in 0..8000 {
                z += dt * m.eval(v, z, 0.0).z_rate;
            }
            let f = m.eval(v, z, 0.0).force;
            let expected = -(fmag_paper(v) * sign(v) + sigma2 * v);
            assert!(
                (f - expected).abs() < 1e-9,
                "sigma2 {sigma2}, v {v}: F {f} vs {expected}"
            );
        }
    }
}

#[test]
fn lugre_in_the_simulator_reaches_the_curve_at_terminal_speed() {
    // a0 = 0: under constant u the mover reaches the speed where b0 u = a1 v + Fmag(v).
    for target in [0.2, 2.0, 5.0] {
        let u = (202.0 * target + fmag_paper(target)) / 4940.0;
        let plant = PlantParams {
            a0: 0.0,
            friction: FrictionConfig::Lugre(LuGreParams::default()),
            ..PlantParams::default()
        };
        let mut sim = Simulator::new(
            &plant,
            &DisturbanceConfig::None,
            &SimConfig::dopri(1e-9, 1e-12),
            1e-4,
            &RandomStreams::new(0),
        )
        .expect("valid");
        let mut r = sim.step(u).expect("finite");
        for _ in 0..3000 {
            r = sim.step(u).expect("finite");
        }
        // The terminal speed is where a1 v + Fmag(v) = b0 u: the friction in the dynamics is
        // eq. (2)'s (a friction error dF moves v by dF / a1).
        assert!(
            (r.next.v - target).abs() < 1e-8 * target,
            "v {} vs {target}",
            r.next.v
        );
        // The reported F at one sample amplifies the bristle's integration error dz by
        // sigma0 (sigma1 |v| / g - 1), about 4e7 at 2 mm/s: a looser bound.
        assert!(
            (r.friction + fmag_paper(target)).abs() < 1e-4,
            "F {} vs {}",
            r.friction,
            -fmag_paper(target)
        );
    }
}

#[test]
fn lugre_rk4_substep_is_checked_against_the_bristle_stiffness() {
    let plant = PlantParams {
        friction: FrictionConfig::Lugre(LuGreParams::default()),
        ..PlantParams::default()
    };
    let build = |sim: &SimConfig| {
        Simulator::new(
            &plant,
            &DisturbanceConfig::None,
            sim,
            1e-4,
            &RandomStreams::new(0),
        )
    };
    let err = build(&SimConfig::default()).expect_err("10 substeps are too few for sigma0 = 1e5");
    let needed = match &err {
        ConfigError::TooStiff { param, needed, .. } => {
            assert_eq!(param, "sim.substeps");
            *needed
        }
        other => panic!("wrong error: {other:?}"),
    };
    let msg = err.to_string();
    assert!(
        msg.contains(&format!(">= {needed}")) && msg.contains("dopri"),
        "{msg}"
    );
    // Bristle rate alone at 10 mm/s: sigma0 v / Fmag(v) = 1e5 * 10 / 1.5 -> h <= 2.5 / 6.7e5.
    assert!(needed as f64 >= 1e-4 * 1e5 * 10.0 / fmag_paper(10.0) / 2.5);
    // With the substeps it asks for, RK4 runs a fast open-loop sine drive (|v| up to a few
    // mm/s, through the reversals) stably, and agrees with the adaptive integrator.
    let mut rk4 = build(&SimConfig::rk4(u32::try_from(needed).expect("small"))).expect("stable");
    let mut dopri = build(&SimConfig::dopri(1e-10, 1e-13)).expect("valid");
    let (mut vmax, mut dx): (f64, f64) = (0.0, 0.0);
    for k in 0..20_000 {
        let u = 0.3 * (std::f64::consts::TAU * 2.0 * k as f64 * 1e-4).sin();
        let a = rk4.step(u).expect("finite");
        let b = dopri.step(u).expect("finite");
        vmax = vmax.max(a.next.v.abs());
        dx = dx.max((a.next.x - b.next.x).abs());
    }
    assert!(vmax > 1.0, "it moved: {vmax}");
    assert!(dx < 1e-6, "RK4 and Dormand-Prince differ by {dx} mm");
    // The adaptive integrator needs no such check.
    assert!(build(&SimConfig::dopri(1e-8, 1e-10)).is_ok());
}

/// F = W* . Phi(v) sign(v), phi_i(v) = (1 - exp(-|v|))^(i-1): a friction that the jump-basis
/// network represents exactly, brought by the test through the trait.
struct JumpBasis([f64; 3]);

impl Friction for JumpBasis {
    fn eval(&self, v: f64, _z: f64, _f_ext: f64) -> FrictionEval {
        let p = 1.0 - (-v.abs()).exp();
        FrictionEval {
            force: (self.0[0] + self.0[1] * p + self.0[2] * p * p) * sign(v),
            z_rate: 0.0,
        }
    }
}

#[test]
fn a_test_can_bring_its_own_friction() {
    let w = [2.0, -2.68, 2.05];
    let plant = LinearPlant::new(&PlantParams {
        v0: 1.0,
        ..PlantParams::default()
    })
    .expect("valid");
    let mut sim = Simulator::with_parts(
        plant,
        JumpBasis(w),
        Disturbance::None,
        &SimConfig::default(),
        1e-4,
    )
    .expect("valid");
    for k in 0..1000 {
        let before = sim.state();
        let u = 0.01 * (k as f64 * 1e-3).sin();
        let r = sim.step(u).expect("finite");
        let p = 1.0 - (-before.v.abs()).exp();
        let expected = (w[0] + w[1] * p + w[2] * p * p) * sign(before.v);
        assert_eq!(r.friction, expected);
        // and the reported acceleration is eq. (1) at the start of the sample
        let acc = -202.0 * before.v - 248.4 * before.x + 4940.0 * u + expected;
        assert!((r.accel - acc).abs() < 1e-9 * acc.abs().max(1.0));
    }
}

#[test]
fn dopri_does_not_stall_at_the_sign_discontinuity() {
    // A pure mass from rest pushed at half of static friction: with eq. (2) the right-hand
    // side flips between +-Fmag at v = 0 (a Filippov sliding motion). The adaptive step
    // shrinks to h_min there and is then accepted, so each sample costs at most Ts / h_min
    // steps, and the mover stays (numerically) at rest.
    for friction in [
        FrictionConfig::Stribeck(StribeckParams::default()),
        FrictionConfig::Karnopp(KarnoppParams::default()),
    ] {
        let plant = PlantParams {
            a1: 0.0,
            a0: 0.0,
            friction: friction.clone(),
            ..PlantParams::default()
        };
        let ts = 1e-4;
        let mut sim = Simulator::new(
            &plant,
            &DisturbanceConfig::None,
            &SimConfig::dopri(1e-8, 1e-10),
            ts,
            &RandomStreams::new(0),
        )
        .expect("valid");
        for _ in 0..200 {
            let r = sim.step(1.05 / 4940.0).expect("finite");
            assert!(r.stats.steps <= 1000 + 1, "{friction:?}: {:?}", r.stats);
        }
        let s = sim.state();
        let stats = sim.stats();
        println!("{friction:?}: {stats:?}, x = {:e}, v = {:e}", s.x, s.v);
        // h_min = Ts / 1000 and |x''| <= 2 Fs: |v| <= 2 * 2.1 * 1e-7 per chatter cycle
        assert!(s.v.abs() < 1e-6 && s.x.abs() < 1e-8, "{friction:?}: {s:?}");
    }
}

/// Steps a simulator `n` samples under a feed-forward drive that reverses at 1 Hz; returns every
/// report.
struct Drive {
    n: usize,
}

impl usm_plant::Specialised for Drive {
    type Output = Vec<usm_plant::StepReport>;

    fn call<F: Friction>(self, mut sim: Simulator<F>) -> Self::Output {
        drive(&mut sim, self.n)
    }
}

fn drive<F: Friction>(sim: &mut Simulator<F>, n: usize) -> Vec<usm_plant::StepReport> {
    (0..n)
        .map(|_| {
            let t = sim.time();
            let u = 0.3 * (std::f64::consts::TAU * t).cos();
            sim.step(u).expect("finite")
        })
        .collect()
}

/// The simulator specialised to its friction model's own type computes what the general one
/// does, to the bit, from whatever state it is in, for every model (LuGre with its state).
#[test]
fn a_specialised_simulator_is_the_same_simulator() {
    let lugre = LuGreParams {
        alpha0: 250.0,
        alpha1: 250.0,
        alpha2: 100.0,
        sigma0: 5e5,
        sigma1: 1200.0,
        ..LuGreParams::default()
    };
    for friction in [
        FrictionConfig::None,
        FrictionConfig::Stribeck(StribeckParams::default()),
        FrictionConfig::Karnopp(KarnoppParams::default()),
        FrictionConfig::Lugre(lugre),
    ] {
        let plant = PlantParams {
            friction: friction.clone(),
            ..PlantParams::default()
        };
        let make = || {
            Simulator::new(
                &plant,
                &DisturbanceConfig::None,
                &SimConfig::rk4(10),
                1e-4,
                &RandomStreams::new(0),
            )
            .expect("valid")
        };
        let mut general = make();
        let expected = drive(&mut general, 3000);
        let mut part = make();
        let mut got = drive(&mut part, 1000);
        got.extend(part.specialise(Drive { n: 2000 }));
        assert_eq!(got, expected, "{friction:?}");
    }
}
