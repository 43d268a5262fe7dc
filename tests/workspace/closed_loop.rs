//! The closed loop of the paper: ISMC-NN (crate `ismc-nn`) on the plant of eq. (1), (26)
//! (crate `usm-plant`), sampled at Ts with zero-order hold (docs/design.md §1-2).

use ismc_nn::{Controller, IsmcNnConfig, IsmcNnOutput, Measurement, Reference as Ref};
use usm_plant::friction::{Friction, FrictionEval, sign};
use usm_plant::{
    DisturbanceConfig, FrictionConfig, FrictionSign, LinearPlant, PlantParams, PlantState,
    RandomStreams, Reference, ReferenceConfig, SimConfig, Simulator, SineDisturbance,
    StribeckParams,
};

/// Runs `ctl` on `sim` for `duration` s with exact position and velocity measurement and the
/// paper's reference x_d = sin(2 pi t) mm, calling `observe` at every sample with the time,
/// the controller's output and the plant state at that sample.
fn run<F: Friction, const N: usize>(
    ctl: &ismc_nn::IsmcNn<f64, N>,
    sim: &mut Simulator<F>,
    duration: f64,
    mut observe: impl FnMut(f64, &IsmcNnOutput<f64, N>, &PlantState),
) {
    let reference = ReferenceConfig::default()
        .build()
        .expect("the paper's sine");
    let mut state = ctl.initial_state();
    let samples = (duration / ctl.sample_time()).round() as u64;
    for _ in 0..samples {
        let plant = sim.state();
        let r = reference.sample(plant.t);
        let out = ctl.step(
            &mut state,
            &Ref {
                x: r.x,
                v: r.v,
                a: r.a,
            },
            &Measurement::full(plant.x, plant.v),
        );
        observe(plant.t, &out, &plant);
        sim.step(out.u).expect("the simulation advances");
    }
}

fn paper_plant(sign: FrictionSign) -> PlantParams {
    PlantParams {
        friction: FrictionConfig::Stribeck(StribeckParams {
            sign,
            ..StribeckParams::default()
        }),
        ..PlantParams::default()
    }
}

/// max |e| over samples with t in [from, to).
struct Band {
    from: f64,
    to: f64,
    max: f64,
}

impl Band {
    fn new(from: f64, to: f64) -> Self {
        Self { from, to, max: 0.0 }
    }
    fn push(&mut self, t: f64, e: f64) {
        if t >= self.from && t < self.to {
            self.max = self.max.max(e.abs());
        }
    }
}

/// The paper scenario (IV-B): e_ss = max |e| for t >= 1 s, ISMC-NN against ISMC (L = 0), both
/// with the paper's gains, on eq. (26) with eq. (2) friction, in each sign convention. The
/// network must improve the steady-state band, and under ISMC-NN the error must settle: its band
/// over the last second is no wider than over the second after t = 1 s, and well below the
/// friction's open-loop effect (F / (b0 k) ~ 1e-3 mm scale for these gains).
#[test]
fn paper_scenario_ismc_nn_beats_ismc_and_settles() {
    for sign in [FrictionSign::Paper, FrictionSign::Opposing] {
        let streams = RandomStreams::new(0);
        let mut bands = Vec::new();
        for config in [
            IsmcNnConfig::<f64, 3>::paper(),
            IsmcNnConfig::paper().without_network(),
        ] {
            let ctl = config.build().expect("paper settings");
            let mut sim = Simulator::new(
                &paper_plant(sign),
                &DisturbanceConfig::None,
                &SimConfig::default(),
                ctl.sample_time(),
                &streams,
            )
            .expect("paper plant");
            let (mut ss, mut early, mut late) = (
                Band::new(1.0, 5.0),
                Band::new(1.0, 2.0),
                Band::new(4.0, 5.0),
            );
            run(&ctl, &mut sim, 5.0, |t, out, _| {
                ss.push(t, out.e);
                early.push(t, out.e);
                late.push(t, out.e);
            });
            bands.push((ss.max, early.max, late.max));
        }
        let (nn, ismc) = (bands[0], bands[1]);
        eprintln!(
            "{sign:?}: ISMC-NN e_ss = {:e} mm, ISMC e_ss = {:e} mm",
            nn.0, ismc.0
        );
        assert!(
            nn.0 < ismc.0,
            "{sign:?}: ISMC-NN {:e} vs ISMC {:e}",
            nn.0,
            ismc.0
        );
        assert!(
            nn.2 <= nn.1,
            "{sign:?}: the error settles: {:e} then {:e}",
            nn.1,
            nn.2
        );
        assert!(nn.0 < 1e-3, "{sign:?}: e_ss = {:e} mm", nn.0);
    }
}

/// A friction the network represents exactly: F = W* . Phi(v) sign(v), eq. (3)-(5), v_s = 1.
struct Representable([f64; 3]);

impl Friction for Representable {
    fn eval(&self, v: f64, _z: f64, _f_ext: f64) -> FrictionEval {
        let q = 1.0 - (-v.abs()).exp();
        let w = self.0;
        FrictionEval {
            force: (w[0] + w[1] * q + w[2] * q * q) * sign(v),
            z_rate: 0.0,
        }
    }
}

/// The stability proof of eq. (23)-(24): with a representable friction (eps = 0), no
/// disturbance (d = 0, so km* = 0 satisfies km* >= d_m + eps_m) and a near-continuous controller
/// (Ts = 1e-5 s), V3 = 1/2 sigma1^2 + 1/2 theta^2 + k1/2 W~ L^-1 W~^T + k1/(2 gamma) km^2 with
/// W~ = W - W* does not increase. The sampled loop is not the continuous one: with a zero-order
/// hold each sample can raise V3 by O(Ts^2) through the sign(theta) switching, so an increase is
/// tolerated only up to 1e-9 of V3(0) per sample, and V3 must fall overall.
/// The conditions of a Lyapunov run.
struct Lyapunov {
    /// The friction's weights W* (mm/s^2): F = W* . Phi(v) sign(v).
    w_star: [f64; 3],
    /// The disturbance d(t) of eq. (1) (mm/s^2).
    disturbance: DisturbanceConfig,
    /// km* of eq. (23) (mm/s^2), >= the disturbance's bound d_m (eps_m = 0 here); also km(0).
    km_star: f64,
}

/// Runs the representable-friction loop at sample time `ts` for `duration` s, starting on the
/// reference (x(0) = x_d(0) = 0, x'(0) = x_d'(0) = 2 pi mm/s, so sigma1 = theta = 0 and V3(0) is
/// the weights' term alone), and returns V3 of eq. (23) at every sample.
fn lyapunov_run(ts: f64, duration: f64, case: &Lyapunov) -> Vec<f64> {
    let w_star = case.w_star;
    let mut config = IsmcNnConfig::<f64, 3>::paper();
    config.ts = ts;
    config.km0 = case.km_star;
    let ctl = config.build().expect("valid settings");
    let plant = LinearPlant::new(&PlantParams {
        v0: 2.0 * std::f64::consts::PI,
        ..PlantParams::default()
    })
    .expect("eq. (26)");
    let disturbance = case
        .disturbance
        .build(&RandomStreams::new(0))
        .expect("valid disturbance");
    let mut sim = Simulator::with_parts(
        plant,
        Representable(w_star),
        disturbance,
        &SimConfig::default(),
        ts,
    )
    .expect("valid simulator");
    let (k1, gamma, l) = (config.k1, config.gamma, config.l);
    let km_star = case.km_star;
    let v3 = |out: &IsmcNnOutput<f64, 3>| {
        let s = &out.sliding;
        let weights: f64 = (0..3).map(|i| (out.w[i] - w_star[i]).powi(2) / l[i]).sum();
        let km_tilde = out.km - km_star;
        0.5 * s.sigma1 * s.sigma1
            + 0.5 * s.theta * s.theta
            + 0.5 * k1 * weights
            + 0.5 * k1 / gamma * km_tilde * km_tilde
    };
    let mut v = Vec::new();
    run(&ctl, &mut sim, duration, |_, out, _| v.push(v3(out)));
    v
}

/// The stability proof of eq. (23)-(24): with a friction the network represents exactly
/// (eps = 0) on the nominal plant, V3 = 1/2 sigma1^2 + 1/2 theta^2 + k1/2 W~ L^-1 W~^T +
/// k1/(2 gamma) km~^2, with W~ = W - W* and km~ = km - km*, has V3' <= -xi1 sigma1^2 - xi2 theta^2
/// when km* >= d_m + eps_m. Two cases: no disturbance (km* = 0), where V3 is the weights' term
/// and only eq. (20) can keep it from growing; and a disturbance of bound 0.5 mm/s^2 with
/// km* = km(0) = 1, where the robust term of eq. (22) must dominate it.
///
/// The loop here is sampled: u is held over Ts and W, km move by Euler steps, so terms that
/// cancel in V3' (k1 theta W~.Phi sign(v) against the weights' term; k1 km |theta| against the
/// robust gain's) cancel only to first order in Ts, and V3 may rise by O(Ts^2) in one sample.
/// That is the numerical tolerance, and it is checked as such: halving Ts must cut the worst
/// rise per sample by well over 2 (a real positive V3' would make the rise O(Ts) and only halve
/// it), and at the finer Ts no rise may exceed 1e-6 of V3(0). A sign error in eq. (20), (21) or
/// (22) fails by orders of magnitude.
#[test]
fn lyapunov_v3_does_not_increase() {
    let cases = [
        Lyapunov {
            w_star: [1.5, -0.8, 0.6],
            disturbance: DisturbanceConfig::None,
            km_star: 0.0,
        },
        Lyapunov {
            w_star: [1.5, -0.8, 0.6],
            disturbance: DisturbanceConfig::Sine(SineDisturbance {
                amplitude: 0.5,
                frequency: 3.0,
                phase: 0.0,
            }),
            km_star: 1.0,
        },
    ];
    let duration = 0.5;
    for (n, case) in cases.iter().enumerate() {
        let mut worst = Vec::new();
        let mut v0 = 0.0;
        for ts in [1e-5, 5e-6] {
            let v = lyapunov_run(ts, duration, case);
            v0 = v[0];
            let rise = v.windows(2).map(|w| w[1] - w[0]).fold(0.0_f64, f64::max);
            let end = v[v.len() - 1];
            assert!(
                end <= v0,
                "case {n}, Ts = {ts:e}: V3 rose from {v0:e} to {end:e}"
            );
            worst.push(rise);
        }
        eprintln!(
            "case {n}: V3(0) = {v0:e}; worst rise per sample {:e} (Ts = 1e-5 s), {:e} (Ts = 5e-6 s)",
            worst[0], worst[1]
        );
        assert!(
            worst[1] < worst[0] / 3.0 || worst[1] < 1e-15 * v0,
            "case {n}: the rises must shrink like Ts^2: {:e} then {:e}",
            worst[0],
            worst[1]
        );
        assert!(
            worst[1] <= 1e-6 * v0,
            "case {n}: V3 rose by {:e} in one sample, against V3(0) = {v0:e}",
            worst[1]
        );
    }
}
