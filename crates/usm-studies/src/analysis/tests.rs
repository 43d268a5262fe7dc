//! The loop analysis against loops computed by hand.

use ismc_nn::{Differentiator, LowPass, NominalModel, SlidingVariables, VelocitySource};
use nalgebra::{Complex, DMatrix, DVector};

use super::margins::margins;
use super::result::Pole;
use super::sampled::{Law, SampledLoop, Velocity, build_loop, eigenvalues, expm, zoh};
use ismc_nn::{Controller, IsmcNnConfig, Measurement, PidConfig, Reference};
use std::collections::VecDeque;

const TS: f64 = 1e-4;

/// A pure delay of `n` samples from rest (zeros).
struct Delay(VecDeque<f64>);
impl Delay {
    fn new(n: usize) -> Self {
        Self(std::iter::repeat_n(0.0, n).collect())
    }
    fn push(&mut self, x: f64) -> f64 {
        self.0.push_back(x);
        self.0.pop_front().unwrap_or(x)
    }
}

/// The controller itself, stepped on the ZOH plant with the sensor's delay on what it
/// measures and the actuator's on what it outputs, from rest, with a known input
/// disturbance `d_k` added to its output, against the loop's matrices iterated from the zero
/// state with the same `d_k`: the same outputs `u_k`, sample for sample.
fn same_as_the_controller<C: Controller<f64>>(
    controller: &C,
    model: &NominalModel<f64>,
    sampled: &SampledLoop,
    sensor_delay: usize,
    actuator_delay: usize,
) {
    let (ad, bd) = zoh(model, TS).expect("finite");
    let mut p = nalgebra::Vector2::zeros();
    let mut state = controller.initial_state();
    let (mut dx, mut dv, mut du) = (
        Delay::new(sensor_delay),
        Delay::new(sensor_delay),
        Delay::new(actuator_delay),
    );
    let mut xi = DVector::<f64>::zeros(sampled.m.nrows());
    let (mut peak, mut worst) = (0.0_f64, 0.0_f64);
    for k in 0..400 {
        let d = 0.01 * (0.05 * k as f64).sin() + if k >= 50 { 0.02 } else { 0.0 };
        let (xm, vm) = (dx.push(p[0]), dv.push(p[1]));
        let out = controller.step(
            &mut state,
            &Reference {
                x: 0.0,
                v: 0.0,
                a: 0.0,
            },
            &Measurement { x: xm, v: Some(vm) },
        );
        let u = ismc_nn::Telemetry::u(&out);
        let u_loop = sampled.c.dot(&xi);
        peak = peak.max(u.abs());
        worst = worst.max((u - u_loop).abs());
        let u_plant = du.push(u + d);
        p = ad * p + bd * u_plant;
        xi = &sampled.m * &xi + &sampled.n * (u_loop + d);
    }
    assert!(peak > 1e-3, "the test moved the loop: {peak}");
    // rounding only: a different order of operations or integral rule differs by percents
    assert!(
        worst <= 1e-10 * peak,
        "the controller and the loop's matrices differ by {worst} V (peak {peak} V)"
    );
}

fn ismc_law(config: &IsmcNnConfig<f64, 3>) -> Law {
    let built = config.build().expect("valid");
    let law = built.law();
    let g = *law.gains();
    let u = |x: f64, v: f64, z: f64| {
        let sv = SlidingVariables::new(&g, x, v, z);
        law.terms(x, v, 0.0, v, 0.0, 0.0, &sv).total()
    };
    Law::Ismc {
        cx: u(1.0, 0.0, 0.0),
        cv: u(0.0, 1.0, 0.0),
        cz: u(0.0, 0.0, 1.0),
    }
}

#[test]
fn the_loop_is_the_ismc_as_it_runs() {
    let model = NominalModel::<f64>::paper();
    // km = 0 as the analysis assumes: its rate gamma (> 0) too small to move it
    let mut config = IsmcNnConfig::paper().without_network();
    config.gamma = 1e-300;
    let law = ismc_law(&config);
    for (sd, ad) in [(0, 0), (2, 1)] {
        let sampled =
            build_loop(&model, TS, &law, &Velocity::Measured(None), sd, ad).expect("finite");
        same_as_the_controller(&config.build().expect("valid"), &model, &sampled, sd, ad);
    }
    let mut estimated = config;
    estimated.velocity = VelocitySource::Estimated { cutoff_hz: 800.0 };
    let pole = Differentiator::new(800.0, TS).expect("valid").pole();
    for (sd, ad) in [(0, 0), (1, 3)] {
        let sampled =
            build_loop(&model, TS, &law, &Velocity::Estimated(pole), sd, ad).expect("finite");
        same_as_the_controller(&estimated.build().expect("valid"), &model, &sampled, sd, ad);
    }
}

#[test]
fn the_loop_is_the_pid_as_it_runs() {
    let model = NominalModel::<f64>::paper();
    let config = PidConfig::new(151.77, 25304.0, 0.26275);
    let law = Law::Pid {
        kp: config.kp,
        ki: config.ki,
        kd: config.kd,
    };
    let sampled = build_loop(&model, TS, &law, &Velocity::Measured(None), 1, 2).expect("finite");
    same_as_the_controller(&config.build().expect("valid"), &model, &sampled, 1, 2);
    let mut filtered = config;
    filtered.derivative_cutoff_hz = Some(1500.0);
    let p = LowPass::new("f", 1500.0, TS).expect("valid").pole();
    let sampled = build_loop(&model, TS, &law, &Velocity::Measured(Some(p)), 0, 0).expect("finite");
    same_as_the_controller(&filtered.build().expect("valid"), &model, &sampled, 0, 0);
    let mut estimated = config;
    estimated.velocity = VelocitySource::Estimated { cutoff_hz: 700.0 };
    let p = Differentiator::new(700.0, TS).expect("valid").pole();
    let sampled = build_loop(&model, TS, &law, &Velocity::Estimated(p), 2, 0).expect("finite");
    same_as_the_controller(&estimated.build().expect("valid"), &model, &sampled, 2, 0);
    // without integral action: no integral state, and still the PID as it runs
    let pd = PidConfig::new(151.77, 0.0, 0.26275);
    let law = Law::Pid {
        kp: pd.kp,
        ki: 0.0,
        kd: pd.kd,
    };
    let sampled = build_loop(&model, TS, &law, &Velocity::Measured(None), 0, 1).expect("finite");
    assert_eq!(sampled.m.nrows(), 3);
    same_as_the_controller(&pd.build().expect("valid"), &model, &sampled, 0, 1);
}

/// The ZOH of `b0 / ((s - p1)(s - p2))` with distinct real poles in closed form: the
/// position's response to a unit step held over one sample, from rest, is
/// `b0 / (p1 p2) + b0 / (p1 - p2) (e^(p1 Ts) / p1 - e^(p2 Ts) / p2)`, and the state
/// transition's trace is `e^(p1 Ts) + e^(p2 Ts)`, its determinant `e^(-a1 Ts)`.
#[test]
fn zoh_against_the_closed_form() {
    let m = NominalModel::<f64>::paper();
    let disc = (m.a1 * m.a1 - 4.0 * m.a0).sqrt();
    let (p1, p2) = ((-m.a1 + disc) / 2.0, (-m.a1 - disc) / 2.0);
    for ts in [1e-5, 1e-4, 1e-3, 1e-2] {
        let (ad, bd) = zoh(&m, ts).expect("finite");
        let (e1, e2) = ((p1 * ts).exp(), (p2 * ts).exp());
        let x1 = m.b0 / (p1 * p2) + m.b0 / (p1 - p2) * (e1 / p1 - e2 / p2);
        let v1 = m.b0 / (p1 - p2) * (e1 - e2);
        // the closed form cancels two terms of about b0 / (p1 p2) = 20 mm/V at small ts
        let tol = 1e-10 * x1.abs() + 1e-14 * (m.b0 / (p1 * p2)).abs();
        assert!((bd[0] - x1).abs() <= tol, "{ts}: {} vs {x1}", bd[0]);
        assert!(
            (bd[1] - v1).abs() <= 1e-10 * v1.abs(),
            "{ts}: {} vs {v1}",
            bd[1]
        );
        assert!((ad.trace() - (e1 + e2)).abs() < 1e-12);
        assert!((ad.determinant() - (-m.a1 * ts).exp()).abs() < 1e-12);
    }
}

/// The exponential of a rotation by 50 rad (many squarings) beside a decay: cos, sin and
/// e^-3; an overflowing one is none, not inf.
#[test]
fn matrix_exponential() {
    let (theta, lambda) = (50.0_f64, 3.0_f64);
    let a = nalgebra::Matrix3::new(0.0, theta, 0.0, -theta, 0.0, 0.0, 0.0, 0.0, -lambda);
    let e = expm(&a).expect("finite");
    let exact = nalgebra::Matrix3::new(
        theta.cos(),
        theta.sin(),
        0.0,
        -theta.sin(),
        theta.cos(),
        0.0,
        0.0,
        0.0,
        (-lambda).exp(),
    );
    assert!((e - exact).abs().max() < 1e-12, "{e} vs {exact}");
    assert_eq!(expm(&(nalgebra::Matrix3::identity() * 1e300)), None);
    assert_eq!(expm(&(nalgebra::Matrix3::identity() * f64::NAN)), None);
}

/// The largest pole radius of the closed loop with the controller's output scaled by `g`.
fn radius(sampled: &SampledLoop, g: f64) -> f64 {
    eigenvalues(&sampled.closed(g))
        .expect("converges")
        .iter()
        .map(|z| z.norm())
        .fold(0.0, f64::max)
}

/// At the gain margins found on the frequency grid, the closed loop recomputed by its
/// eigenvalues has a pole on the unit circle; a little inside them it is stable, a little
/// outside unstable. At the phase margin, the loop rotated by that phase (the matrix
/// `M + e^(-j pm) N C`) has the eigenvalue `e^(j w_c Ts)`.
#[test]
fn margins_against_the_eigenvalues() {
    let model = NominalModel::<f64>::paper();
    let pid = Law::Pid {
        kp: 341.55,
        ki: 85400.0,
        kd: 0.41457,
    };
    let p = Differentiator::new(700.0, TS).expect("valid").pole();
    let ismc = ismc_law(&IsmcNnConfig::paper());
    let loops = [
        build_loop(&model, TS, &pid, &Velocity::Estimated(p), 0, 0).expect("finite"),
        build_loop(&model, TS, &pid, &Velocity::Measured(None), 1, 1).expect("finite"),
        build_loop(&model, TS, &ismc, &Velocity::Measured(None), 0, 0).expect("finite"),
        build_loop(&model, TS, &ismc, &Velocity::Estimated(p), 0, 2).expect("finite"),
    ];
    for (i, sampled) in loops.iter().enumerate() {
        assert!(radius(sampled, 1.0) < 1.0, "loop {i} is stable");
        let m = margins(sampled);
        let (g, _) = m.gain_up.expect("a finite gain margin");
        assert!((radius(sampled, g) - 1.0).abs() < 1e-6, "loop {i}: {g}");
        assert!(radius(sampled, g * 0.999) < 1.0, "loop {i}: {g}");
        assert!(radius(sampled, g * 1.001) > 1.0, "loop {i}: {g}");
        if let Some((g, _)) = m.gain_down {
            assert!((radius(sampled, g) - 1.0).abs() < 1e-6, "loop {i}: {g}");
            assert!(radius(sampled, g * 1.001) < 1.0, "loop {i}: {g}");
            assert!(radius(sampled, g * 0.999) > 1.0, "loop {i}: {g}");
        }
        let (pm, wc) = m.phase.expect("a phase margin");
        assert!(pm > 0.0 && pm < 180.0, "loop {i}: {pm}");
        let rot = Complex::from_polar(1.0, -pm.to_radians());
        let dim = sampled.m.nrows();
        let rotated = DMatrix::from_fn(dim, dim, |r, c| {
            Complex::new(sampled.m[(r, c)], 0.0) + rot * (sampled.n[r] * sampled.c[c])
        });
        let eig = rotated
            .schur()
            .eigenvalues()
            .expect("a complex matrix has complex eigenvalues");
        let target = Complex::from_polar(1.0, wc * TS);
        let nearest = eig
            .iter()
            .map(|z| (z - target).norm())
            .fold(f64::INFINITY, f64::min);
        assert!(nearest < 1e-6, "loop {i}: nearest {nearest}");
    }
}

/// z = 0 has no s-plane equivalent; a real negative z is an oscillation at the Nyquist
/// frequency; z = e^(s Ts) gives s back.
#[test]
fn poles_in_the_s_plane() {
    let p = Pole::new(Complex::new(0.0, 0.0), TS);
    assert_eq!((p.s, p.wn, p.zeta), (None, None, None));
    let s = Complex::new(-300.0, 400.0);
    let p = Pole::new((s * TS).exp(), TS);
    let [re, im] = p.s.expect("s");
    assert!(
        (re + 300.0).abs() < 1e-6 && (im - 400.0).abs() < 1e-6,
        "{re} {im}"
    );
    assert!((p.wn.expect("wn") - 500.0).abs() < 1e-6);
    assert!((p.zeta.expect("zeta") - 0.6).abs() < 1e-9);
    let p = Pole::new(Complex::new(-0.5, 0.0), TS);
    let [re, im] = p.s.expect("s");
    assert!((re - 0.5f64.ln() / TS).abs() < 1e-6);
    assert!((im - std::f64::consts::PI / TS).abs() < 1e-6);
}
