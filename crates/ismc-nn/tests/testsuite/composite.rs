//! The composite adaptation law against independent computations: the eigenvalue against
//! matrices built from their eigenvalues and against nalgebra's QR iteration, the filter and
//! the memory against their closed forms, and a closed loop whose friction is exactly a
//! network's, simulated here by RK4.

use crate::common::{Plant, Rng, TS, multisine};

use ismc_nn::{
    CompositeConfig, CompositeForm, CompositeIsmcNn, CompositeMemory, Controller, GateShape,
    IsmcNnConfig, Measurement, Problem, Reference, ResidualSource, SVector, Telemetry,
    VelocitySource, lambda_min,
};
use nalgebra::{SMatrix, SVector as Vector};

// ---------------------------------------------------------------------------------------------
// The smallest eigenvalue

/// A random orthogonal matrix: a product of plane rotations by random angles, two in every
/// plane.
fn rotation<const N: usize>(rng: &mut Rng) -> SMatrix<f64, N, N> {
    let mut r = SMatrix::<f64, N, N>::identity();
    for _ in 0..2 {
        for p in 0..N {
            for q in (p + 1)..N {
                let (s, c) = (2.0 * std::f64::consts::PI * rng.next()).sin_cos();
                let mut g = SMatrix::<f64, N, N>::identity();
                g[(p, p)] = c;
                g[(q, q)] = c;
                g[(p, q)] = -s;
                g[(q, p)] = s;
                r = g * r;
            }
        }
    }
    r
}

/// `R diag(lambda) R^T`: a symmetric matrix whose eigenvalues are `lambda` (to rounding).
fn with_eigenvalues<const N: usize>(rng: &mut Rng, lambda: [f64; N]) -> SMatrix<f64, N, N> {
    let r = rotation::<N>(rng);
    let m = r * SMatrix::from_diagonal(&Vector::from(lambda)) * r.transpose();
    // exactly symmetric, as Q is
    (m + m.transpose()) * 0.5
}

fn assert_lambda_min<const N: usize>(m: &SMatrix<f64, N, N>, want: f64, tol: f64, what: &str) {
    let got = lambda_min(m);
    assert!(
        (got - want).abs() <= tol,
        "{what}: lambda_min = {got:e}, expected {want:e} (error {:e} > {tol:e})",
        (got - want).abs()
    );
}

/// 3x3, the trigonometric method: on 2000 matrices built from eigenvalues drawn in
/// [1e-3, 1] (times a scale from 1e-6 to 1e6), within 1e-10 of the smallest, relatively.
/// Rounding when the matrix is formed moves its eigenvalues by about 1e-16 of the largest,
/// so 1e-13 of the smallest at a condition number of 1e3: the bound has room.
#[test]
fn lambda_min_3x3_against_matrices_built_from_their_eigenvalues() {
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    for case in 0..2000 {
        let scale = 10f64.powf(12.0 * rng.next() - 6.0);
        let lambda = [0.0; 3].map(|_| scale * 10f64.powf(-3.0 * rng.next()));
        let want = lambda.iter().copied().fold(f64::INFINITY, f64::min);
        let m = with_eigenvalues(&mut rng, lambda);
        assert_lambda_min(&m, want, 1e-10 * want, &format!("case {case}, {lambda:?}"));
    }
}

/// Where the trigonometric formula is weakest: two eigenvalues equal or nearly (the smallest
/// pair: `acos` at 1; the largest pair: at -1), a multiple of the identity, and diagonal
/// matrices (no rotation to find).
#[test]
fn lambda_min_3x3_on_near_double_eigenvalues() {
    let mut rng = Rng(7);
    for delta in [0.0, 1e-14, 1e-10, 1e-6, 1e-3, 1e-1] {
        for lambda in [
            [1.0, 0.5, 0.5 + delta],
            [1.0, 1.0 - delta, 0.3],
            [2.0, 2.0 + delta, 2.0],
        ] {
            let want = lambda.iter().copied().fold(f64::INFINITY, f64::min);
            for _ in 0..20 {
                let m = with_eigenvalues(&mut rng, lambda);
                assert_lambda_min(&m, want, 1e-10 * want, &format!("{lambda:?}"));
            }
            let d = SMatrix::<f64, 3, 3>::from_diagonal(&Vector::from(lambda));
            assert_eq!(lambda_min(&d), want, "diagonal {lambda:?}");
        }
    }
}

/// Random symmetric positive semi-definite `B B^T` (B with uniform entries, so some are
/// badly conditioned and one of every rank-2 case below is singular) against nalgebra's
/// implicit QR iteration: within 1e-10 of the largest eigenvalue (the accuracy that the
/// matrix's own rounding allows), for N = 2 (closed form), 3 (trigonometric), 4 and 6 (Jacobi).
#[test]
fn lambda_min_against_nalgebra_on_random_psd_matrices() {
    macro_rules! check {
        ($rng:expr, $n:literal, $rank:literal) => {
            for case in 0..300 {
                let b = SMatrix::<f64, $n, $n>::from_fn(|_, j| {
                    if j < $rank { $rng.next() - 0.5 } else { 0.0 }
                });
                let m = b * b.transpose();
                let eig = m.symmetric_eigenvalues();
                let what = format!("N = {}, rank {}, case {case}", $n, $rank);
                assert_lambda_min(&m, eig.min(), 1e-10 * eig.max(), &what);
            }
        };
    }
    let mut rng = Rng(42);
    check!(rng, 2, 2);
    check!(rng, 3, 3);
    check!(rng, 3, 2);
    check!(rng, 4, 4);
    check!(rng, 6, 6);
    check!(rng, 6, 5);
}

/// The Jacobi sweeps (N = 5) on matrices built from eigenvalues in [1e-3, 1]: within 1e-10 of
/// the smallest, relatively.
#[test]
fn lambda_min_5x5_against_matrices_built_from_their_eigenvalues() {
    let mut rng = Rng(3);
    for case in 0..300 {
        let lambda = [0.0; 5].map(|_| 10f64.powf(-3.0 * rng.next()));
        let want = lambda.iter().copied().fold(f64::INFINITY, f64::min);
        let m = with_eigenvalues(&mut rng, lambda);
        assert_lambda_min(&m, want, 1e-10 * want, &format!("case {case}"));
    }
}

// ---------------------------------------------------------------------------------------------
// The filter and the memory

fn law(cc: &CompositeConfig<f64>) -> ismc_nn::CompositeLaw<f64, 3> {
    cc.build(&IsmcNnConfig::<f64, 3>::paper())
        .expect("valid settings")
}

/// A constant input `c` from rest: the continuous filter `f' = w (c - f)` gives
/// `f(t) = c (1 - e^(-w t))`, `w = 2 pi filter_hz`, and the discrete one must give it at every
/// sample, to rounding (it is exact for an input held over each sample interval). The same
/// filter runs on the residual and on every element of the regressor.
#[test]
fn filter_is_exact_on_a_constant_input() {
    let mut cc = CompositeConfig::recommended();
    cc.filter_hz = 37.0;
    let law = law(&cc);
    let w = 2.0 * std::f64::consts::PI * 37.0;
    let mut memory = CompositeMemory::<f64, 3>::empty();
    let input = 2.5;
    for k in 1..=20_000 {
        law.accumulate(
            &mut memory,
            input,
            &SVector::from([input, -input, 0.5 * input]),
        );
        let want = input * (1.0 - (-w * k as f64 * TS).exp());
        assert!(
            (memory.y_f - want).abs() <= 1e-13 * input,
            "k = {k}: {} vs {want}",
            memory.y_f
        );
        assert!((memory.phi_f[0] - want).abs() <= 1e-13 * input);
        assert!((memory.phi_f[1] + want).abs() <= 1e-13 * input);
        assert!((memory.phi_f[2] - 0.5 * want).abs() <= 1e-13 * input);
    }
}

/// An exponential input `e^(-mu t)`, fed as its mean over each sample interval (what the
/// residual is: the interval's mean friction), against the continuous filter's solution
/// `f(t) = w / (w - mu) (e^(-mu t) - e^(-w t))`.
///
/// The bound, by hand: over interval `j`, the input differs from its mean by at most
/// `mu Ts` (|f'| <= mu) with zero mean, and the filter's kernel `w e^(-w (t - s))` varies by at
/// most `w^2 e^(-w (t_k - t_(j+1))) |s - s_mid|`; so interval `j` contributes at most
/// `w^2 mu Ts (Ts^2 / 4) e^(-w (t_k - t_(j+1)))`, and the geometric sum of those is at most
/// `w^2 mu Ts^3 / (4 (1 - e^(-w Ts)))`. With w = 2 pi 50, mu = 20, Ts = 1e-4: 1.6e-5.
#[test]
fn filter_follows_the_continuous_one_on_an_exponential_input() {
    let law = law(&CompositeConfig {
        filter_hz: 50.0,
        ..CompositeConfig::recommended()
    });
    let w = 2.0 * std::f64::consts::PI * 50.0;
    let mu = 20.0;
    let bound = w * w * mu * TS.powi(3) / (4.0 * (1.0 - (-w * TS).exp()));
    let mut memory = CompositeMemory::<f64, 3>::empty();
    let (mut worst, mut peak): (f64, f64) = (0.0, 0.0);
    for k in 1..=5000 {
        let (t0, t1) = ((k - 1) as f64 * TS, k as f64 * TS);
        let mean = ((-mu * t0).exp() - (-mu * t1).exp()) / (mu * TS);
        law.accumulate(&mut memory, mean, &SVector::from([mean; 3]));
        let want = w / (w - mu) * ((-mu * t1).exp() - (-w * t1).exp());
        worst = worst.max((memory.y_f - want).abs());
        peak = peak.max(want);
    }
    println!("error {worst:e}, bound {bound:e}, peak {peak}");
    assert!(worst <= bound, "error {worst:e} above the bound {bound:e}");
    // The bound is not vacuous: the output peaks at 0.83 (at t = ln(w / mu) / (w - mu) = 9.4 ms).
    assert!(
        peak > 0.8 && bound < 2e-5 * peak,
        "peak {peak}, bound {bound:e}"
    );
}

/// A constant regressor `phi` and residual `W*.phi` from rest: `phi_f,j = phi (1 - a^j)` and
/// `Q_k = Ts phi phi^T sum_(j=1..k) d^(k-j) (1 - a^j)^2`, a sum of three geometric series:
///
/// ```text
/// sum d^(k-j)         = (1 - d^k) / (1 - d)
/// sum d^(k-j) a^j     = a (d^k - a^k) / (d - a)
/// sum d^(k-j) a^(2j)  = a^2 (d^k - a^(2k)) / (d - a^2)
/// ```
///
/// and `r_k = Q_k W*` (the residual is `W*.phi` exactly); `zeta = Q_k (W - W*)`.
#[test]
fn memory_is_the_closed_form_sum_for_a_constant_regressor() {
    let law = law(&CompositeConfig {
        filter_hz: 50.0,
        ..CompositeConfig::recommended()
    });
    let (a, d) = (law.pole(), law.decay());
    assert!((a - (-2.0 * std::f64::consts::PI * 50.0 * TS).exp()).abs() < 1e-16);
    assert!((d - (-0.5 * TS).exp()).abs() < 1e-16);
    let phi = SVector::from([1.0, 0.6, 0.36]);
    let w_star = SVector::from([1.2, -0.7, 0.4]);
    let mut memory = CompositeMemory::<f64, 3>::empty();
    for k in 1..=30_000u32 {
        law.accumulate(&mut memory, w_star.dot(&phi), &phi);
        if [1, 10, 1000, 30_000].contains(&k) {
            let kf = f64::from(k);
            let sum = (1.0 - d.powf(kf)) / (1.0 - d)
                - 2.0 * a * (d.powf(kf) - a.powf(kf)) / (d - a)
                + a * a * (d.powf(kf) - a.powf(2.0 * kf)) / (d - a * a);
            let q_want = phi * phi.transpose() * (TS * sum);
            let r_want = q_want * w_star;
            let scale = q_want.norm();
            assert!(
                (memory.q - q_want).norm() <= 1e-12 * scale,
                "k = {k}: Q = {}",
                memory.q
            );
            assert!(
                (memory.r - r_want).norm() <= 1e-12 * r_want.norm(),
                "k = {k}: r = {}",
                memory.r
            );
            assert!(memory.q.transpose() == memory.q, "Q stays symmetric");
        }
    }
    // A constant regressor excites one direction only: Q has rank 1, lambda_min = 0.
    assert!(lambda_min(&memory.q).abs() < 1e-12 * memory.q.trace());
}

/// `lambda_min_reach` bounds the memory the law accumulates: on random regressors in
/// [0, 1]^3 (as every node of eq. (3) is), at memories from one sample to never forgetting,
/// `lambda_min(Q)` never exceeds it; its closed forms hold (`d = 0`: a rank-1 memory, 0 for
/// three nodes; `d = 1`: `Ts min(k, 3 (k - 2))`); and for one node, whose regressor is 1
/// throughout, `Q` reaches it (the bound is tight).
#[test]
fn the_memorys_reach_bounds_lambda_min() {
    use ismc_nn::composite::lambda_min_reach;
    let mut rng = Rng(11);
    for forgetting in [0.0, 0.5, 50.0, 5e3, 5e4] {
        let law = law(&CompositeConfig {
            forgetting,
            gate_threshold: 1e-12,
            ..CompositeConfig::recommended()
        });
        let d = law.decay();
        let mut memory = CompositeMemory::<f64, 3>::empty();
        for k in 1..=20_000u64 {
            let phi = SVector::from([1.0, rng.next(), rng.next() * rng.next()]);
            law.accumulate(&mut memory, 0.0, &phi);
            if k % 997 == 0 || k < 5 {
                let most = lambda_min_reach(TS, d, 3, Some(k));
                let lambda = lambda_min(&memory.q);
                assert!(
                    // to rounding: a rank-deficient Q's lambda_min is 0 to about eps tr Q
                    lambda <= most * (1.0 + 1e-12) + 1e-12 * memory.q.trace(),
                    "forgetting {forgetting}, k = {k}: lambda_min {lambda} > {most}"
                );
            }
        }
        let ever = lambda_min_reach(TS, d, 3, None);
        assert!(
            lambda_min(&memory.q) <= ever * (1.0 + 1e-12),
            "{forgetting}"
        );
    }
    assert_eq!(lambda_min_reach(TS, 0.0, 3, None), 0.0);
    assert_eq!(lambda_min_reach(TS, 0.0, 1, None), TS);
    for k in [1u64, 2, 3, 10, 1000] {
        let want = TS * (k as f64).min(3.0 * (k as f64 - 2.0).max(0.0));
        assert!((lambda_min_reach(TS, 1.0, 3, Some(k)) - want).abs() <= 1e-15 * want.max(TS));
    }
    assert!(lambda_min_reach(TS, 1.0, 3, None).is_infinite());
    // one node: phi = 1 always, so Q = Ts sum d^j phi_f^2 -> Ts / (1 - d), the bound itself
    let paper = IsmcNnConfig::<f64, 3>::paper();
    let one = IsmcNnConfig::<f64, 1>::new(
        paper.gains(),
        paper.model.expect("the paper's model"),
        SVector::from([100.0]),
        paper.gamma,
    );
    let law = CompositeConfig::recommended()
        .build(&one)
        .expect("valid settings");
    let mut memory = CompositeMemory::<f64, 1>::empty();
    for _ in 0..200_000 {
        law.accumulate(&mut memory, 0.0, &SVector::from([1.0]));
    }
    let most = lambda_min_reach(TS, law.decay(), 1, None);
    let q = memory.q[(0, 0)];
    assert!(q <= most && q > 0.99 * most, "Q = {q}, bound {most}");
}

/// Settings that would switch the composite law off without a word are refused: a forgetting
/// rate that keeps one sample (a rank-1 `Q`, `lambda_min = 0`), a gate threshold above what
/// `lambda_min(Q)` can ever be, and a filter cutoff whose pole rounds to 1 (the filtered
/// signals stay 0).
#[test]
fn settings_that_switch_the_law_off_are_refused() {
    let paper = IsmcNnConfig::<f64, 3>::paper();
    let refused = |cc: CompositeConfig<f64>| cc.build(&paper).expect_err("refused");
    let recommended = CompositeConfig::recommended();
    let e = refused(CompositeConfig {
        forgetting: 1e300,
        ..recommended
    });
    assert_eq!(e.parameter, "gate_threshold");
    assert!(matches!(e.problem, Problem::NeverReached { most, .. } if most == 0.0));
    let e = refused(CompositeConfig {
        gate_threshold: 1e300,
        ..recommended
    });
    // Ts / (1 - exp(-0.5 Ts)), about 2 s
    let want = TS / -(-0.5 * TS).exp_m1();
    assert!(
        matches!(e.problem, Problem::NeverReached { most, .. } if (most - want).abs() < 1e-9 * want),
        "{e}"
    );
    // a threshold at the bound is taken
    assert!(
        CompositeConfig {
            gate_threshold: 1.9,
            ..recommended
        }
        .build(&paper)
        .is_ok()
    );
    let e = refused(CompositeConfig {
        filter_hz: 1e-300,
        ..recommended
    });
    assert_eq!(e.parameter, "filter_hz");
    // the lowest cutoff is eps / (2 pi Ts), about 3.5e-13 Hz, and it is taken
    let Problem::TooLowForSampleTime { min_hz } = e.problem else {
        panic!("{e}")
    };
    assert!((min_hz - f64::EPSILON / (2.0 * std::f64::consts::PI * TS)).abs() < 1e-25);
    assert!(
        CompositeConfig {
            filter_hz: min_hz,
            ..recommended
        }
        .build(&paper)
        .is_ok()
    );
}

// ---------------------------------------------------------------------------------------------
// The closed loop

/// Persistently exciting for three nodes: three sines whose velocities (0.75, 1.2, 1.1 mm/s)
/// add up to about 3 mm/s, so `|v|` visits the whole range over which the basis varies.
const EXCITING: [(f64, f64); 3] = [(0.3, 0.4), (0.15, 1.3), (0.06, 2.9)];
const W_STAR: [f64; 3] = [1.0, 1.5, -0.8];
/// The paper's nominal plant (26): a1 (1/s), a0 (1/s^2), b0 (mm/(V s^2)).
const NOMINAL: [f64; 3] = [202.0, 248.4, 4940.0];

struct Run {
    /// The largest `|W - W*|` (any element) over `t >= settle`.
    worst: f64,
    w: SVector<f64, 3>,
    memory: CompositeMemory<f64, 3>,
    gate_min: f64,
}

fn closed_loop(
    config: &IsmcNnConfig<f64, 3>,
    composite: Option<&CompositeConfig<f64>>,
    seconds: f64,
    settle: f64,
    position_only: bool,
) -> Run {
    let controller = CompositeIsmcNn::new(config, composite).expect("valid settings");
    let mut state = controller.initial_state();
    let mut plant = Plant::new(NOMINAL, W_STAR);
    let w_star = SVector::from(W_STAR);
    let (mut worst, mut gate_min) = (0.0f64, 1.0f64);
    for k in 0..(seconds / TS).round() as usize {
        let t = k as f64 * TS;
        let r = multisine(t, &EXCITING);
        let m = if position_only {
            Measurement::position(plant.x)
        } else {
            Measurement::full(plant.x, plant.v)
        };
        let out = controller.step(&mut state, &r, &m);
        assert!(!out.base.flags.is_fault(), "t = {t}: {:?}", out.base.flags);
        if t >= settle {
            worst = worst.max((out.base.w - w_star).amax());
            if let Some(g) = out.gate() {
                gate_min = gate_min.min(g);
            }
        }
        plant.advance(out.base.u);
    }
    Run {
        worst,
        w: state.base.w,
        memory: state.memory,
        gate_min,
    }
}

/// The settings of the identification runs: the recommended ones with `kappa = 10` s
/// (`Ts kappa max(L) = 0.2`), so that the data term holds `W` within about `|theta| / kappa`
/// of the data's fit against eq. (20)'s own term.
fn identifying() -> CompositeConfig<f64> {
    CompositeConfig {
        kappa: 10.0,
        ..CompositeConfig::recommended()
    }
}

/// With the composite law, the weights converge to the plant's `W*` and stay within 1e-3 of it,
/// relatively, from 2 s on; the data's own fit `Q^-1 r` is `W*` within 1e-5 (the residual is
/// the plant's friction to `O(Ts^2)`). Eq. (20) alone, on the same loop, is 0.5 off on the
/// second weight after the same 6 s: it does not identify the friction.
#[test]
fn composite_law_identifies_the_friction_and_the_papers_does_not() {
    let config = IsmcNnConfig::<f64, 3>::paper();
    let composite = closed_loop(&config, Some(&identifying()), 6.0, 2.0, false);
    let scale = 1.5; // max |W*|
    assert!(
        composite.worst <= 1e-3 * scale,
        "|W - W*| reaches {:e}",
        composite.worst
    );
    assert!(
        composite.gate_min == 1.0,
        "the data excite every direction: {}",
        composite.gate_min
    );
    let fit = composite
        .memory
        .q
        .cholesky()
        .expect("Q is positive definite")
        .solve(&composite.memory.r);
    let w_star = SVector::from(W_STAR);
    assert!((fit - w_star).amax() <= 1e-5 * scale, "Q^-1 r = {fit}");

    let paper = closed_loop(&config, None, 6.0, 2.0, false);
    assert!(
        (paper.w - w_star).amax() > 0.3 * scale,
        "eq. (20) alone: W = {}",
        paper.w
    );
    println!(
        "composite W = {}, eq. (20) alone W = {}",
        composite.w, paper.w
    );
}

/// The gradient form converges too (more slowly in the weakly excited directions: after 6 s,
/// within 1e-2).
#[test]
fn gradient_form_converges() {
    let cc = CompositeConfig {
        form: CompositeForm::Gradient,
        ..identifying()
    };
    let run = closed_loop(&IsmcNnConfig::paper(), Some(&cc), 6.0, 5.0, false);
    assert!(
        run.worst <= 1e-2 * 1.5,
        "|W - W*| reaches {:e}: {}",
        run.worst,
        run.w
    );
}

/// Position only: the residual from the second difference of position, the regressor fed by
/// the reference velocity. The data's fit `Q^-1 r` is `W*` within 1e-4 (the residual is
/// `O(Ts^2)` and the regressor the tracking error away from the plant's friction), whether
/// the loop's own velocity is measured or estimated from position (300 Hz). The weights follow
/// it within 1e-3 with a measured velocity; with an estimated one, the differentiator's lag
/// raises `theta`, which eq. (20) passes into `W`: within 2e-2.
#[test]
fn position_only_preset_identifies_the_friction() {
    let cc = CompositeConfig {
        residual: ResidualSource::Position,
        ..identifying()
    };
    let w_star = SVector::from(W_STAR);
    let mut estimated = IsmcNnConfig::<f64, 3>::paper();
    estimated.velocity = VelocitySource::Estimated { cutoff_hz: 300.0 };
    for (config, position_only, bound) in [
        (IsmcNnConfig::paper(), false, 1e-3),
        (estimated, true, 2e-2),
    ] {
        let run = closed_loop(&config, Some(&cc), 6.0, 3.0, position_only);
        let fit = run
            .memory
            .q
            .cholesky()
            .expect("Q is positive definite")
            .solve(&run.memory.r);
        println!(
            "position only ({:?}): W = {}, fit {}, worst {:e}",
            config.velocity, run.w, fit, run.worst
        );
        assert!((fit - w_star).amax() <= 1e-4 * 1.5, "Q^-1 r = {fit}");
        assert!(
            run.worst <= bound * 1.5,
            "|W - W*| reaches {:e}: {}",
            run.worst,
            run.w
        );
    }
}

/// In f32, as on the chip: the same loop (the plant in f64, the controller in f32) identifies
/// the friction to within 2e-2. The residual's rounding is the limit: `(v_k - v_(k-1)) / Ts`
/// carries half an ulp of `v` (1.2e-7 mm/s near 1 mm/s) times 1e4, about 1e-3 mm/s^2 a
/// sample, which the filter and the memory average down.
#[test]
fn f32_composite_law_identifies_the_friction() {
    let config = IsmcNnConfig::<f32, 3>::paper();
    let cc = CompositeConfig::<f32> {
        forgetting: 0.5,
        filter_hz: 50.0,
        kappa: 10.0,
        gate_threshold: 1e-4,
        gate: GateShape::Ramp,
        trace_floor: 1e-3,
        form: CompositeForm::Newton { delta: 1e-3 },
        residual: ResidualSource::Velocity,
        model_errors: false,
        compensate_model_errors: false,
        residual_limit: None,
    };
    let controller = CompositeIsmcNn::new(&config, Some(&cc)).expect("valid settings");
    let mut state = controller.initial_state();
    let mut plant = Plant::new(NOMINAL, W_STAR);
    let mut worst = 0.0f64;
    for k in 0..60_000 {
        let t = k as f64 * TS;
        let r = multisine(t, &EXCITING);
        let r32 = Reference {
            x: r.x as f32,
            v: r.v as f32,
            a: r.a as f32,
        };
        let out = controller.step(
            &mut state,
            &r32,
            &Measurement::full(plant.x as f32, plant.v as f32),
        );
        assert!(!out.base.flags.is_fault());
        if t >= 3.0 {
            for (w, w_star) in out.base.w.iter().zip(W_STAR) {
                worst = worst.max((f64::from(*w) - w_star).abs());
            }
        }
        plant.advance(f64::from(out.base.u));
    }
    println!("f32: W = {}, worst {worst:e}", state.base.w);
    assert!(worst <= 2e-2 * 1.5, "|W - W*| reaches {worst:e}");
}

/// With the law off, the controller is `IsmcNn` to the bit: every output and every state over
/// 2 s of a closed loop with limits, an estimated velocity, a boundary layer and a faulted
/// sample. With it on, the weights (and so `u`) differ within the first 0.1 s.
#[test]
fn law_off_is_the_papers_controller_bit_for_bit() {
    let mut config = IsmcNnConfig::<f64, 3>::paper();
    config.u_min = Some(-10.0);
    config.u_max = Some(10.0);
    config.km_max = Some(50.0);
    config.boundary_layer = Some(0.01);
    config.velocity = VelocitySource::Estimated { cutoff_hz: 300.0 };
    let plain = config.build().expect("valid");
    let off = CompositeIsmcNn::new(&config, None).expect("valid");
    let on = CompositeIsmcNn::new(&config, Some(&identifying())).expect("valid");
    assert!(off.composite().is_none() && on.composite().is_some());
    let (mut s_plain, mut s_off, mut s_on) = (
        plain.initial_state(),
        off.initial_state(),
        on.initial_state(),
    );
    let mut plant = Plant::new(NOMINAL, W_STAR);
    let mut first_difference = None;
    for k in 0..20_000 {
        let t = k as f64 * TS;
        let r = multisine(t, &EXCITING);
        let m = if k == 5000 {
            Measurement::position(f64::NAN)
        } else {
            Measurement::position(plant.x)
        };
        let a = plain.step(&mut s_plain, &r, &m);
        let b = off.step(&mut s_off, &r, &m);
        let c = on.step(&mut s_on, &r, &m);
        assert_eq!(a, b.base, "output at k = {k}");
        assert_eq!(s_plain, s_off.base, "state at k = {k}");
        assert_eq!(
            s_off.memory,
            CompositeMemory::empty(),
            "the memory is untouched when off"
        );
        assert_eq!(
            (b.lambda_min(), b.gate(), b.prediction_error()),
            (None, None, None)
        );
        if first_difference.is_none() && c.base.u != a.u {
            first_difference = Some(t);
        }
        plant.advance(a.u);
    }
    let t = first_difference.expect("the law changes the loop");
    assert!(t < 0.1, "first difference at {t} s");
}

/// Telemetry: absent before the history holds a residual (one sample) and on a faulted
/// sample, where the state is left as `IsmcNn` leaves it and the residual history starts
/// again; present otherwise, with the gate in [0, 1] and `|zeta| >= 0`.
#[test]
fn telemetry_and_faults() {
    let config = IsmcNnConfig::<f64, 3>::paper();
    let controller = CompositeIsmcNn::new(&config, Some(&identifying())).expect("valid");
    let mut state = controller.initial_state();
    let r = |k: usize| multisine(k as f64 * TS, &EXCITING);
    let m = |k: usize| {
        let r = multisine(k as f64 * TS, &EXCITING);
        Measurement::full(0.99 * r.x, 0.99 * r.v)
    };
    let first = controller.step(&mut state, &r(0), &m(0));
    assert_eq!(first.composite, None, "no residual from one sample");
    for k in 1..100 {
        let out = controller.step(&mut state, &r(k), &m(k));
        let t = out
            .composite
            .expect("a residual every sample from the second on");
        assert!(
            (0.0..=1.0).contains(&t.gate) && t.zeta_norm >= 0.0 && t.trace >= 0.0,
            "{t:?}"
        );
        assert_eq!(out.lambda_min(), Some(t.lambda_min));
        assert_eq!(out.gate(), Some(t.gate));
        assert_eq!(out.prediction_error(), Some(t.zeta_norm));
    }
    let before = state;
    let out = controller.step(&mut state, &r(100), &Measurement::full(f64::NAN, 0.0));
    assert!(out.base.flags.is_fault() && out.composite.is_none());
    assert_eq!(state.base.w, before.base.w);
    assert_eq!(state.memory.q, before.memory.q);
    assert_eq!(state.memory.history, 0);
    let out = controller.step(&mut state, &r(101), &m(101));
    assert!(out.composite.is_none(), "the history starts again");
    let out = controller.step(&mut state, &r(102), &m(102));
    assert!(out.composite.is_some());
}

/// Every composite setting is checked when the law is built, and the error names it.
#[test]
fn bad_settings_are_named() {
    let base = IsmcNnConfig::<f64, 3>::paper();
    let good = CompositeConfig::recommended();
    assert!(good.build(&base).is_ok());
    let cases: [(CompositeConfig<f64>, &str, Problem); 8] = [
        (
            CompositeConfig {
                forgetting: -1.0,
                ..good
            },
            "forgetting",
            Problem::Negative,
        ),
        (
            CompositeConfig {
                forgetting: f64::NAN,
                ..good
            },
            "forgetting",
            Problem::NotFinite,
        ),
        (
            CompositeConfig {
                filter_hz: 0.0,
                ..good
            },
            "filter_hz",
            Problem::NotPositive,
        ),
        (
            CompositeConfig {
                filter_hz: 6000.0,
                ..good
            },
            "filter_hz",
            Problem::AboveNyquist { nyquist_hz: 5000.0 },
        ),
        (
            CompositeConfig {
                kappa: 51.0,
                ..good
            },
            "kappa",
            Problem::TooLargeForSampleTime {
                product: "ts * kappa * max(l)",
                max: 50.0,
            },
        ),
        (
            CompositeConfig {
                gate_threshold: 0.0,
                ..good
            },
            "gate_threshold",
            Problem::NotPositive,
        ),
        (
            CompositeConfig {
                trace_floor: f64::INFINITY,
                ..good
            },
            "trace_floor",
            Problem::NotFinite,
        ),
        (
            CompositeConfig {
                form: CompositeForm::Newton { delta: 0.0 },
                ..good
            },
            "delta",
            Problem::NotPositive,
        ),
    ];
    for (cc, parameter, problem) in cases {
        let err = cc.build(&base).expect_err(parameter);
        assert_eq!((err.parameter, err.problem), (parameter, problem), "{err}");
    }
    // ts * kappa * max(l) = 1e-4 * 50 * 200 = 1 is the largest admissible kappa.
    assert!(
        CompositeConfig {
            kappa: 50.0,
            ..good
        }
        .build(&base)
        .is_ok()
    );
    let err = CompositeConfig {
        kappa: 51.0,
        ..good
    }
    .build(&base)
    .expect_err("too large");
    assert_eq!(
        err.to_string(),
        "`kappa` = 51: is too large for the sample time: ts * kappa * max(l) must be <= 1, so at most 50"
    );
    // The base settings' own errors come first.
    let mut no_model = base;
    no_model.model = None;
    assert_eq!(
        good.build(&no_model).expect_err("no model").parameter,
        "model"
    );
}

/// The Lyapunov claim: with `r = Q W*`, the data term's direction `g kappa M zeta` (before
/// `Ts L`) has `W~ . (g kappa M Q W~) >= 0` in both forms, so it adds
/// `-k1 g kappa W~^T M Q W~ <= 0` to `V3'`; on 500 random memories (of rank 1 to 3) and errors.
#[test]
fn data_term_never_raises_the_lyapunov_function() {
    let mut rng = Rng(11);
    for form in [
        CompositeForm::Gradient,
        CompositeForm::Newton { delta: 1e-3 },
    ] {
        let cc = CompositeConfig {
            form,
            gate_threshold: 1e-12,
            ..CompositeConfig::recommended()
        };
        let law = law(&cc);
        for case in 0..500 {
            let rank = 1 + case % 3;
            let b =
                SMatrix::<f64, 3, 3>::from_fn(|_, j| if j < rank { rng.next() - 0.5 } else { 0.0 });
            let q = b * b.transpose();
            let w_star = SVector::from([0.0; 3].map(|_| 4.0 * rng.next() - 2.0));
            let w = SVector::from([0.0; 3].map(|_| 4.0 * rng.next() - 2.0));
            let memory = CompositeMemory {
                q,
                r: q * w_star,
                ..CompositeMemory::empty()
            };
            let (direction, t) = law.data_term(&memory, &w);
            let w_err = w - w_star;
            let quadratic = w_err.dot(&(q * w_err));
            // exact arithmetic gives >= 0; rounding, a few ulps of the terms' size
            let slack = 1e-12 * w_err.norm() * direction.norm().max(quadratic);
            assert!(
                w_err.dot(&direction) >= -slack,
                "{form:?}, case {case}: {}",
                w_err.dot(&direction)
            );
            assert!((0.0..=1.0).contains(&t.gate));
        }
    }
}

/// While the reference holds still for a second (after 3 s of the exciting reference and a
/// 0.1 s transient), the composite law holds the weights within 1e-3 of where they were
/// (measured: 7e-5): the memory keeps them at the data's fit. Eq. (20) alone drifts by more
/// than 1e-2 in the same second (measured: 0.085), as every law driven by `theta` alone does.
#[test]
fn weights_hold_while_the_reference_rests() {
    let mut drifts = [0.0f64; 2];
    for (composite, drift) in [Some(identifying()), None].iter().zip(drifts.iter_mut()) {
        let config = IsmcNnConfig::<f64, 3>::paper();
        let controller = CompositeIsmcNn::new(&config, composite.as_ref()).expect("valid");
        let mut state = controller.initial_state();
        let mut plant = Plant::new(NOMINAL, W_STAR);
        let hold = multisine(3.0, &EXCITING).x;
        let mut w_hold = None;
        for k in 0..41_000 {
            let t = k as f64 * TS;
            let r = if t < 3.0 {
                multisine(t, &EXCITING)
            } else {
                Reference {
                    x: hold,
                    v: 0.0,
                    a: 0.0,
                }
            };
            let out = controller.step(&mut state, &r, &Measurement::full(plant.x, plant.v));
            if t >= 3.1 {
                let w0 = *w_hold.get_or_insert(out.base.w);
                *drift = drift.max((out.base.w - w0).amax());
            }
            plant.advance(out.base.u);
        }
    }
    let [composite, paper] = drifts;
    assert!(
        composite <= 1e-3,
        "the composite law's weights moved by {composite:e}"
    );
    assert!(paper > 1e-2, "eq. (20) alone moved by {paper:e} only");
}
