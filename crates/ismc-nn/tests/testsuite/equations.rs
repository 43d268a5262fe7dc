//! Each equation of the controller against values derived by hand.

use ismc_nn::{
    Controller, IsmcNnConfig, JumpBasis, Measurement, Reference, SVector, SlidingVariables,
    SurfaceGains, sign,
};

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * (1.0 + b.abs())
}

macro_rules! assert_close {
    ($a:expr, $b:expr, $tol:expr) => {{
        let (a, b): (f64, f64) = ($a, $b);
        assert!(close(a, b, $tol), "{} = {a}, expected {b}", stringify!($a));
    }};
}

/// Eq. (3): with v_s = 1 and |v| = ln 2, exp(-|v|) = 1/2, so q = 1 - 1/2 = 1/2 and
/// Phi = [1, q, q^2, q^3] = [1, 0.5, 0.25, 0.125], the same for -ln 2 (the nodes are even).
/// With v_s = 2 the same q needs |v| = 2 ln 2. At v = 0, q = 0: Phi = [1, 0, 0, 0].
#[test]
fn jump_basis_eq3_by_hand() {
    let ln2 = core::f64::consts::LN_2;
    let unit = JumpBasis::new(1.0).expect("v_s = 1 is valid");
    for v in [ln2, -ln2] {
        let phi: SVector<f64, 4> = unit.eval(v);
        for (got, want) in phi.iter().zip([1.0, 0.5, 0.25, 0.125]) {
            assert_close!(*got, want, 1e-15);
        }
    }
    let phi: SVector<f64, 4> = unit.eval(0.0);
    assert_eq!(phi.as_slice(), &[1.0, 0.0, 0.0, 0.0]);

    let wide = JumpBasis::new(2.0).expect("v_s = 2 is valid");
    let phi: SVector<f64, 3> = wide.eval(2.0 * ln2);
    assert_close!(phi[1], 0.5, 1e-15);
    assert_close!(phi[2], 0.25, 1e-15);

    // F_NN = W . Phi: [2, -2.68, 2.05] . [1, 0.5, 0.25] = 2 - 1.34 + 0.5125 = 1.1725.
    let w = SVector::from([2.0, -2.68, 2.05]);
    assert_close!(unit.output(&w, ln2), 1.1725, 1e-15);

    // Far from rest q -> 1: every node -> 1.
    let phi: SVector<f64, 3> = unit.eval(50.0);
    assert!(phi.iter().all(|p| (p - 1.0).abs() < 1e-15));
}

#[test]
fn jump_basis_rejects_bad_scale() {
    for v_s in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let err = JumpBasis::new(v_s).expect_err("invalid v_s");
        assert_eq!(err.parameter, "v_s");
    }
}

/// Eq. (8)-(12) with the paper's gains, e = 0.001 mm, e' = 0.02 mm/s, z = 1e-5 mm s:
/// sigma1 = 10 * 0.001 + 2000 * 1e-5 = 0.01 + 0.02 = 0.03
/// sigma2 = 10 * 0.02 + 2000 * 0.001 = 0.2 + 2 = 2.2
/// sigma2d = -800 * 0.03 = -24;  sigma2d' = -800 * 2.2 = -1760
/// theta = sigma2 - sigma2d = 2.2 + 24 = 26.2
#[test]
fn sliding_variables_eq8_to_12_by_hand() {
    let sv = SlidingVariables::new(&SurfaceGains::paper(), 0.001, 0.02, 1e-5);
    assert_close!(sv.sigma1, 0.03, 1e-14);
    assert_close!(sv.sigma2, 2.2, 1e-14);
    assert_close!(sv.sigma2d, -24.0, 1e-14);
    assert_close!(sv.sigma2d_dot, -1760.0, 1e-14);
    assert_close!(sv.theta, 26.2, 1e-14);
}

#[test]
fn sign_of_zero_is_zero() {
    assert_eq!(sign(0.0_f64), 0.0);
    assert_eq!(sign(-0.0_f64), 0.0);
    assert_eq!(sign(3.0_f64), 1.0);
    assert_eq!(sign(-1e-300_f64), -1.0);
    assert_eq!(sign(f64::NAN), 0.0);
}

/// The paper's controller, with W(0) = [1, 2, 3] and km(0) = 0.4, at its first sample (z = 0):
/// x = 0.1 mm, v = ln 2 mm/s, x_d = 0.2 mm, x_d' = 0.5 mm/s, x_d'' = 3 mm/s^2.
///
/// e = -0.1, e' = ln 2 - 0.5 = 0.1931471805599453
/// sigma1 = 10 (-0.1) = -1;  sigma2 = 10 e' + 2000 (-0.1) = -198.06852819440056
/// sigma2d = 800;  sigma2d' = -800 sigma2 = 158454.82255552046;  theta = sigma2 - 800 = -998.0685281944005
/// Phi(ln 2) = [1, 0.5, 0.25], F_NN = 1 + 1 + 0.75 = 2.75, sign(v) = 1, sign(theta) = -1
/// model   = (202 ln 2 + 248.4 * 0.1 + 3) / 4940                         = 0.03397889280832165
/// nn      = -2.75 / 4940                                                = -0.0005566801619433198
/// robust  = -0.4 * (-1) / 4940                                          = 8.097165991902834e-05
/// surface = -(-1 + 2000 e' - 158454.8225555 + 700 theta) / (4940 * 10)  = 17.342459472276943
/// u = 17.37596265658324
///
/// Then eq. (20), (21) by Euler with Ts = 1e-4, L = [100, 200, 200], gamma = 0.1:
/// W1 = W0 + Ts L Phi theta = [1 - 9.98068528, 2 - 9.98068528, 3 - 4.99034264]
/// km1 = 0.4 + Ts 0.1 |theta| = 0.40998068528194404
#[test]
fn law_eq22_and_adaptation_eq20_21_by_hand() {
    let mut config = IsmcNnConfig::<f64, 3>::paper();
    config.w0 = SVector::from([1.0, 2.0, 3.0]);
    config.km0 = 0.4;
    let ctl = config.build().expect("paper settings are valid");
    let mut state = ctl.initial_state();
    let ln2 = core::f64::consts::LN_2;
    let r = Reference {
        x: 0.2,
        v: 0.5,
        a: 3.0,
    };
    let out = ctl.step(&mut state, &r, &Measurement::full(0.1, ln2));

    assert_close!(out.e, -0.1, 1e-15);
    assert_close!(out.e_dot, 0.1931471805599453, 1e-15);
    assert_close!(out.sliding.sigma1, -1.0, 1e-15);
    assert_close!(out.sliding.sigma2, -198.06852819440056, 1e-14);
    assert_close!(out.sliding.theta, -998.0685281944005, 1e-14);
    assert_close!(out.f_nn, 2.75, 1e-15);
    assert_close!(out.terms.model, 0.03397889280832165, 1e-14);
    assert_close!(out.terms.nn, -0.0005566801619433198, 1e-14);
    assert_close!(out.terms.robust, 8.097165991902834e-05, 1e-14);
    assert_close!(out.terms.surface, 17.342459472276943, 1e-13);
    assert_close!(out.u, 17.37596265658324, 1e-13);
    assert_eq!(out.u, out.u_unlimited, "no limits were set");
    // The output reports the W_k and km_k it used, not the updated ones.
    assert_eq!(out.w.as_slice(), &[1.0, 2.0, 3.0]);
    assert_eq!(out.km, 0.4);

    let w1 = [-8.980685281944005, -7.980685281944005, -1.9903426409720026];
    for (got, want) in state.w.iter().zip(w1) {
        assert_close!(*got, want, 1e-13);
    }
    assert_close!(state.km, 0.40998068528194404, 1e-14);
}

/// The integral is the trapezoid of docs/design.md §2: z_0 = 0, z_1 = Ts (e_0 + e_1) / 2.
/// With e_0 = -0.1 and e_1 = -0.3 at Ts = 1e-4: z_1 = 1e-4 * (-0.4) / 2 = -2e-5, so
/// sigma1 at the second sample = 10 (-0.3) + 2000 (-2e-5) = -3 - 0.04 = -3.04.
#[test]
fn error_integral_is_a_trapezoid() {
    let ctl = IsmcNnConfig::<f64, 3>::paper()
        .build()
        .expect("paper settings are valid");
    let mut state = ctl.initial_state();
    let r = Reference {
        x: 0.2,
        v: 0.0,
        a: 0.0,
    };
    let first = ctl.step(&mut state, &r, &Measurement::full(0.1, 0.0));
    assert_eq!(first.sliding.sigma1, -1.0, "z_0 = 0");
    let second = ctl.step(&mut state, &r, &Measurement::full(-0.1, 0.0));
    assert_close!(state.z, -2e-5, 1e-12);
    assert_close!(second.sliding.sigma1, -3.04, 1e-14);
}

/// sign(0) = 0 in the friction compensation: at v = 0 the network term is 0 and eq. (20)
/// does not move W (its drive Phi sign(v) theta is 0), while km still adapts on |theta|.
/// With Lambda = 10 /s the leakage alone acts: W1 = (1 - Ts 10) W0 = 0.999 W0.
#[test]
fn rest_velocity_zero_gives_no_compensation_and_leakage_acts_alone() {
    let mut config = IsmcNnConfig::<f64, 3>::paper();
    config.w0 = SVector::from([1.0, -2.0, 4.0]);
    config.lambda = SVector::from([10.0, 10.0, 10.0]);
    let ctl = config.build().expect("valid settings");
    let mut state = ctl.initial_state();
    let r = Reference {
        x: 0.05,
        v: 0.0,
        a: 0.0,
    };
    let out = ctl.step(&mut state, &r, &Measurement::full(0.0, 0.0));
    assert_eq!(out.terms.nn, 0.0);
    for (got, want) in state.w.iter().zip([0.999, -1.998, 3.996]) {
        assert_close!(*got, want, 1e-15);
    }
    // theta = sigma2 + xi1 sigma1 = 2000 (-0.05) + 800 * 10 (-0.05) = -100 - 400 = -500
    assert_close!(out.sliding.theta, -500.0, 1e-14);
    assert_close!(state.km, 1e-4 * 0.1 * 500.0, 1e-14);
}

/// km leakage, eq. (21) with `km' = gamma |theta| - km_leak km`: with km0 = 2, km_leak = 100 /s,
/// theta = -500 (as above): km1 = (1 - 1e-4 * 100) 2 + 1e-4 * 0.1 * 500 = 1.98 + 0.005 = 1.985.
#[test]
fn km_leakage_by_hand() {
    let mut config = IsmcNnConfig::<f64, 3>::paper();
    config.km0 = 2.0;
    config.km_leak = 100.0;
    let ctl = config.build().expect("valid settings");
    let mut state = ctl.initial_state();
    let r = Reference {
        x: 0.05,
        v: 0.0,
        a: 0.0,
    };
    ctl.step(&mut state, &r, &Measurement::full(0.0, 0.0));
    assert_close!(state.km, 1.985, 1e-14);
}

/// The ISMC baseline has no network: L = 0 keeps W at 0, and its telemetry omits w and f_nn.
#[test]
fn ismc_baseline_keeps_w_zero() {
    use ismc_nn::Telemetry;
    let ctl = IsmcNnConfig::<f64, 3>::paper()
        .without_network()
        .build()
        .expect("valid settings");
    let mut state = ctl.initial_state();
    let r = Reference {
        x: 0.3,
        v: 1.0,
        a: 0.0,
    };
    for k in 0..100 {
        let out = ctl.step(&mut state, &r, &Measurement::full(0.01 * k as f64, 0.5));
        assert_eq!(out.terms.nn, 0.0);
        assert!(out.weights().is_none() && out.f_nn().is_none());
        assert!(out.km().is_some() && out.sigma1().is_some());
    }
    assert_eq!(state.w, SVector::<f64, 3>::zeros());
    assert!(state.km > 0.0, "km adapts in ISMC too");
}

/// Substituting eq. (22) into the error dynamics must give theta' = -sigma1 - xi2 theta when the
/// plant is the nominal model without friction: the derivation behind eq. (18). Check it
/// numerically: from a state, compute u, the plant's x'' = -a1 v - a0 x + b0 u, and then
/// theta' = sigma2' - sigma2d' = k1 e'' + k2 e' + xi1 sigma2, with km = 0 and W = 0.
#[test]
fn law_closes_the_loop_as_eq18_says() {
    let mut config = IsmcNnConfig::<f64, 3>::paper();
    config.l = SVector::zeros();
    let ctl = config.build().expect("valid settings");
    let mut state = ctl.initial_state();
    state.started = true;
    state.z = 3e-5;
    state.e_prev = 0.02;
    let (x, v) = (0.12, -0.7);
    let r = Reference {
        x: 0.1,
        v: 0.4,
        a: -2.5,
    };
    let out = ctl.step(&mut state, &r, &Measurement::full(x, v));
    let (a1, a0, b0) = (202.0, 248.4, 4940.0);
    let e_ddot = -a1 * v - a0 * x + b0 * out.u - r.a;
    let sv = out.sliding;
    let theta_dot = 10.0 * e_ddot + 2000.0 * out.e_dot + 800.0 * sv.sigma2;
    assert_close!(theta_dot, -sv.sigma1 - 700.0 * sv.theta, 1e-9);
}
