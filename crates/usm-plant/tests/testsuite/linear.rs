//! The linear plant (no friction, d = 0) under a unit step, against its closed form.

use usm_plant::{
    DisturbanceConfig, IntegratorKind, PlantParams, RandomStreams, SimConfig, Simulator,
};

const A1: f64 = 202.0;
const A0: f64 = 248.4;
const B0: f64 = 4940.0;

/// Closed-form step response of x'' + a1 x' + a0 x = b0 u, u = 1, from rest: with the real
/// poles p1, p2 of s^2 + a1 s + a0 and x_ss = b0 / a0,
/// x = x_ss (1 + (p2 e^(p1 t) - p1 e^(p2 t)) / (p1 - p2)),
/// v = x_ss p1 p2 (e^(p1 t) - e^(p2 t)) / (p1 - p2).
fn exact(t: f64) -> (f64, f64) {
    let disc = A1 * A1 - 4.0 * A0;
    assert!(disc > 0.0, "the poles are real");
    // p2 = (-a1 - sqrt(disc)) / 2; p1 = a0 / p2 avoids cancellation
    let p2 = (-A1 - disc.sqrt()) / 2.0;
    let p1 = A0 / p2;
    let xss = B0 / A0;
    let (e1, e2) = ((p1 * t).exp(), (p2 * t).exp());
    (
        xss * (1.0 + (p2 * e1 - p1 * e2) / (p1 - p2)),
        xss * p1 * p2 * (e1 - e2) / (p1 - p2),
    )
}

fn sim(config: &SimConfig, ts: f64) -> Simulator {
    Simulator::new(
        &PlantParams::default(),
        &DisturbanceConfig::None,
        config,
        ts,
        &RandomStreams::new(0),
    )
    .expect("valid linear plant")
}

/// Max over samples of |x - x_exact| and |v - v_exact| after `duration` seconds.
fn max_errors(config: &SimConfig, ts: f64, duration: f64) -> (f64, f64, f64) {
    let mut s = sim(config, ts);
    let n = (duration / ts).round() as u64;
    let (mut ex, mut ev, mut rel) = (0.0f64, 0.0f64, 0.0f64);
    for _ in 0..n {
        let r = s.step(1.0).expect("finite");
        let (x, v) = exact(r.next.t);
        ex = ex.max((r.next.x - x).abs());
        ev = ev.max((r.next.v - v).abs());
        rel = rel.max((r.next.x - x).abs() / x.abs());
    }
    (ex, ev, rel)
}

#[test]
fn closed_form_is_a_solution() {
    // Independent check of the closed form itself: x'' + a1 x' + a0 x = b0 by central
    // differences of v, and x(0) = v(0) = 0.
    assert!(exact(0.0).0.abs() < 1e-15);
    assert!(exact(0.0).1.abs() < 1e-12);
    for &t in &[1e-3, 1e-2, 0.1, 1.0] {
        let h = 1e-6;
        let acc = (exact(t + h).1 - exact(t - h).1) / (2.0 * h);
        let (x, v) = exact(t);
        let dx = (exact(t + h).0 - exact(t - h).0) / (2.0 * h);
        assert!((acc + A1 * v + A0 * x - B0).abs() < 1e-4 * B0);
        assert!((dx - v).abs() < 1e-6 * v.abs().max(1.0));
    }
}

#[test]
fn rk4_matches_closed_form_to_1e9_relative() {
    // Default integrator: RK4, 10 substeps of a 1e-4 s sample, over 1 s.
    let (ex, ev, rel) = max_errors(&SimConfig::default(), 1e-4, 1.0);
    println!("rk4: max |dx| = {ex:e}, max |dv| = {ev:e}, max relative = {rel:e}");
    // Pointwise relative error at every sample, the first one (x ~ 1e-5 mm) included.
    assert!(rel < 1e-9, "relative error {rel:e}");
    assert!(ev < 1e-9 * exact(0.01).1, "velocity error {ev:e}");
}

#[test]
fn rk4_is_fourth_order() {
    // A coarse sample (1 ms) so that the errors stay far above rounding; h = Ts / n.
    let ts = 1e-3;
    let errs: Vec<f64> = [1, 2, 4, 8]
        .iter()
        .map(|&n| max_errors(&SimConfig::rk4(n), ts, 0.1).0)
        .collect();
    for w in errs.windows(2) {
        let order = (w[0] / w[1]).log2();
        println!("errors {:e} -> {:e}: observed order {order:.3}", w[0], w[1]);
        assert!((3.8..=4.2).contains(&order), "observed order {order}");
    }
}

#[test]
fn dopri_meets_its_tolerance() {
    // A long sample (10 ms), so the adaptive steps, not the sample boundaries, set the error.
    let ts = 1e-2;
    let mut last = f64::INFINITY;
    for &(rtol, atol) in &[(1e-5, 1e-7), (1e-7, 1e-9), (1e-9, 1e-11)] {
        let config = SimConfig::dopri(rtol, atol);
        assert_eq!(config.integrator, IntegratorKind::Dopri);
        let mut s = sim(&config, ts);
        let mut ex = 0.0f64;
        let mut worst = 0.0f64;
        for _ in 0..100 {
            let r = s.step(1.0).expect("finite");
            let (x, _) = exact(r.next.t);
            ex = ex.max((r.next.x - x).abs());
            // pointwise: |x - x_exact| <= atol + rtol |x_exact| at every sample
            worst = worst.max((r.next.x - x).abs() / (atol + rtol * x.abs()));
            // lands exactly on the sample boundary
            assert_eq!(r.next.t, s.time());
        }
        let stats = s.stats();
        println!("rtol {rtol:e}: max |dx| = {ex:e}, worst error / tolerance {worst:.3}, {stats:?}");
        assert!(worst <= 1.0, "error {worst} times the tolerance");
        // more than one step per sample somewhere, and tighter tolerance, more steps
        assert!(stats.steps > 100);
        assert!(ex < last);
        last = ex;
    }
}

#[test]
fn disturbances_enter_eq_1_additively() {
    use usm_plant::disturbance::{ConstantDisturbance, StepDisturbance};
    // d = b0 (mm/s^2) with u = 0 is the same plant input as u = 1 V with d = 0.
    let streams = RandomStreams::new(0);
    let config = SimConfig::default();
    let plant = PlantParams::default();
    let d = DisturbanceConfig::Constant(ConstantDisturbance { value: B0 });
    let mut by_d = Simulator::new(&plant, &d, &config, 1e-4, &streams).expect("valid");
    let mut by_u = sim(&config, 1e-4);
    for _ in 0..2000 {
        let a = by_d.step(0.0).expect("finite");
        let b = by_u.step(1.0).expect("finite");
        assert_eq!(a.next, b.next);
        assert_eq!(a.disturbance, B0);
    }
    // A step of d = b0 at t = 0.05 s gives the step response delayed by 0.05 s. The jump sits
    // on a substep boundary, and the last RK4 stage of the substep ending there (weight 1/6)
    // already sees the new value: the response starts h/6 early (h = 1e-5 s), as documented.
    let d = DisturbanceConfig::Step(StepDisturbance {
        time: 0.05,
        value: B0,
    });
    let mut s = Simulator::new(&plant, &d, &config, 1e-4, &streams).expect("valid");
    let t_on = 0.05 - 1e-5 / 6.0;
    let mut worst = 0.0f64;
    for _ in 0..5000 {
        let r = s.step(0.0).expect("finite");
        let t = r.next.t;
        let x = if t > t_on { exact(t - t_on).0 } else { 0.0 };
        worst = worst.max((r.next.x - x).abs());
        assert_eq!(r.disturbance, if r.t >= 0.05 { B0 } else { 0.0 });
    }
    // without the h/6 shift the error would be about v h / 6 ~ 2e-5 mm
    assert!(worst < 1e-7, "worst {worst:e} mm");
}
