//! The closed loop of the paper: ISMC-NN (crate `ismc-nn`) on the plant of eq. (1), (26)
//! (crate `usm-plant`), sampled at Ts with zero-order hold (DESIGN.md §1-2).

use ismc_nn::{Controller, IsmcNnConfig, IsmcNnOutput, Measurement, Reference as Ref};
use usm_plant::friction::{Friction, FrictionEval, sign};
use usm_plant::{
    DisturbanceConfig, FrictionConfig, FrictionSign, LinearPlant, PlantParams, PlantState,
    RandomStreams, Reference, ReferenceConfig, SimConfig, Simulator, StribeckParams,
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
/// Runs the representable-friction loop at sample time `ts` for `duration` s and returns V3 at
/// every sample.
fn lyapunov_run(ts: f64, duration: f64, w_star: [f64; 3]) -> Vec<f64> {
    let mut config = IsmcNnConfig::<f64, 3>::paper();
    config.ts = ts;
    let ctl = config.build().expect("valid settings");
    let plant = LinearPlant::new(&PlantParams::default()).expect("eq. (26)");
    let disturbance = DisturbanceConfig::None
        .build(&RandomStreams::new(0))
        .expect("no disturbance");
    let mut sim = Simulator::with_parts(
        plant,
        Representable(w_star),
        disturbance,
        &SimConfig::default(),
        ts,
    )
    .expect("valid simulator");
    let (k1, gamma, l) = (config.k1, config.gamma, config.l);
    let v3 = |out: &IsmcNnOutput<f64, 3>| {
        let s = &out.sliding;
        let weights: f64 = (0..3).map(|i| (out.w[i] - w_star[i]).powi(2) / l[i]).sum();
        0.5 * s.sigma1 * s.sigma1
            + 0.5 * s.theta * s.theta
            + 0.5 * k1 * weights
            + 0.5 * k1 / gamma * out.km * out.km
    };
    let mut v = Vec::new();
    run(&ctl, &mut sim, duration, |_, out, _| v.push(v3(out)));
    v
}

/// The stability proof of eq. (23)-(24): with a friction the network represents exactly
/// (eps = 0), no disturbance (d = 0, so km* = 0 meets km* >= d_m + eps_m) and the nominal
/// plant, V3 = 1/2 sigma1^2 + 1/2 theta^2 + k1/2 W~ L^-1 W~^T + k1/(2 gamma) km^2 with
/// W~ = W - W* has V3' = -xi1 sigma1^2 - xi2 theta^2 <= 0.
///
/// The loop here is sampled: u is held over Ts and W, km move by Euler steps, so the large
/// cross terms that cancel in V3' (k1 theta W~.Phi sign(v) in V2' against the weights' term)
/// cancel only to first order in Ts, and V3 may rise by O(Ts^2) in one sample. That is the
/// numerical tolerance, and it is checked as such: (1) halving Ts must cut the worst rise per
/// sample by well over 2 (a real positive V3' would make the rise O(Ts) and only halve it), and
/// (2) at the finer Ts the worst rate of rise (rise / Ts) must be below 1e-3 of V3's mean rate of
/// fall. A sign error in eq. (20)-(22) fails both by orders of magnitude.
#[test]
fn lyapunov_v3_does_not_increase() {
    let w_star = [1.5, -0.8, 0.6];
    let duration = 0.5;
    let mut worst = Vec::new();
    let mut fall_rate = 0.0;
    for ts in [1e-5, 5e-6] {
        let v = lyapunov_run(ts, duration, w_star);
        let worst_rise = v.windows(2).map(|w| w[1] - w[0]).fold(0.0_f64, f64::max);
        let (v0, end) = (v[0], v[v.len() - 1]);
        assert!(
            end < 1e-3 * v0,
            "Ts = {ts:e}: V3 fell from {v0:e} to {end:e}"
        );
        fall_rate = (v0 - end) / duration;
        worst.push(worst_rise);
    }
    eprintln!(
        "worst V3 rise per sample: {:e} (Ts = 1e-5 s), {:e} (Ts = 5e-6 s); mean fall {fall_rate:e} /s",
        worst[0], worst[1]
    );
    assert!(
        worst[1] < worst[0] / 3.0,
        "the rises must shrink like Ts^2: {:e} then {:e}",
        worst[0],
        worst[1]
    );
    assert!(
        worst[1] / 5e-6 < 1e-3 * fall_rate,
        "worst rate of rise {:e} /s against a mean fall of {fall_rate:e} /s",
        worst[1] / 5e-6
    );
}
