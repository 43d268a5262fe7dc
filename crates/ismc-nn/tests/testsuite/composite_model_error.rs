//! The composite law's model-error regressors (`CompositeConfig::model_errors`): the block
//! elimination against a direct solve of the joint system, the Lyapunov claim on the Schur
//! complement, and closed loops on a plant whose `a1`, `a0`, `b0` differ from the
//! controller's nominal model and whose friction is exactly a network's, simulated here by RK4.

use crate::common::{Plant, Rng, TS, multisine};

use core::mem::size_of;

use ismc_nn::{
    CompositeConfig, CompositeIsmcNn, CompositeMemory, Controller, Flags, IsmcNnConfig,
    Measurement, ModelErrorMemory, Reference, SVector, Telemetry,
};
use nalgebra::SMatrix;

/// The paper's nominal model (26), the controller's `a1`, `a0`, `b0`.
const NOMINAL: [f64; 3] = [202.0, 248.4, 4940.0];
/// The plant's errors, plant less model: `a1` 5 % high, `a0` 5 % low, `b0` 1 % low.
const ERRORS: [f64; 3] = [10.1, -12.42, -49.4];
const W_STAR: [f64; 3] = [1.0, 1.5, -0.8];
/// Persistently exciting for three nodes and for the model: three sines (0.4, 1.3, 2.9 Hz), so
/// that `x''` is not a multiple of `x`.
const EXCITING: [(f64, f64); 3] = [(0.3, 0.4), (0.15, 1.3), (0.06, 2.9)];

// ---------------------------------------------------------------------------------------------
// The elimination

fn law(model_errors: bool) -> ismc_nn::CompositeLaw<f64, 3> {
    CompositeConfig {
        model_errors,
        gate_threshold: 1e-12,
        ..CompositeConfig::recommended()
    }
    .build(&IsmcNnConfig::<f64, 3>::paper())
    .expect("valid settings")
}

/// A random joint memory `Q = B B^T` (6 x 6) and `r = Q [W*; rho*]`, split into the law's
/// blocks: `B` of rank `rank` with uniform entries, or (`rank` = 0) of full rank and well
/// conditioned, the identity plus uniform entries in [-0.2, 0.2).
fn joint_memory(
    rng: &mut Rng,
    rank: usize,
    theta: &SVector<f64, 6>,
) -> (
    SMatrix<f64, 6, 6>,
    CompositeMemory<f64, 3>,
    ModelErrorMemory<f64, 3>,
) {
    // the model columns 1000 times the network's, as in the paper's scenario
    let b = SMatrix::<f64, 6, 6>::from_fn(|i, j| {
        let scale = if i < 3 { 1.0 } else { 1e3 };
        let x = rng.next() - 0.5;
        if rank == 0 {
            scale * (f64::from(u8::from(i == j)) + 0.4 * x)
        } else if j < rank {
            scale * x
        } else {
            0.0
        }
    });
    let q = b * b.transpose();
    let r = q * theta;
    let memory = CompositeMemory {
        q: q.fixed_view::<3, 3>(0, 0).into_owned(),
        r: r.fixed_rows::<3>(0).into_owned(),
        ..CompositeMemory::empty()
    };
    let model = ModelErrorMemory {
        q_wm: q.fixed_view::<3, 3>(0, 3).into_owned(),
        q_mm: q.fixed_view::<3, 3>(3, 3).into_owned(),
        r_m: r.fixed_rows::<3>(3).into_owned(),
        ..ModelErrorMemory::empty()
    };
    (q, memory, model)
}

/// On 300 random well-conditioned joint memories with `r = Q [W*; rho*]`: the Schur
/// complement's fit `S^-1 r_S` is the W block of the direct 6 x 6 solve `Q^-1 r` (nalgebra's
/// LU), and the reported model errors are `rho*` taken back to `a1`, `a0`, `b0` (the columns
/// are `[c1, c0, cb + c1 + c0]`: `da1 = (rho*_0 + rho*_2) a1`, `da0 = (rho*_1 + rho*_2) a0`,
/// `db0 = rho*_2 b0`), both within 1e-5 relatively (the regularisation, `1e-6` of the
/// diagonal, bounds the bias by about 1e-6 times the condition number).
#[test]
fn elimination_is_the_joint_solve() {
    let law = law(true);
    let mut rng = Rng(5);
    let mut worst = [0.0f64; 2];
    for case in 0..300 {
        let theta = SVector::<f64, 6>::from_fn(|i, _| {
            if i < 3 {
                4.0 * rng.next() - 2.0
            } else {
                0.1 * rng.next() - 0.05
            }
        });
        let (q, memory, model) = joint_memory(&mut rng, 0, &theta);
        let direct = q.lu().solve(&(q * theta)).expect("Q has full rank");
        let e = law.eliminate(&memory, &model);
        let w_fit =
            e.s.cholesky()
                .expect("S is positive definite")
                .solve(&e.r_s);
        let w_direct = direct.fixed_rows::<3>(0).into_owned();
        let err = (w_fit - w_direct).amax() / w_direct.amax();
        worst[0] = worst[0].max(err);
        assert!(err <= 1e-5, "case {case}: {w_fit} vs {w_direct}");
        let w = SVector::from([0.0; 3].map(|_| rng.next()));
        let (_, t) = law.joint_data_term(&memory, &model, &w);
        let d = t.model_errors.expect("model errors on");
        let rho = [theta[3] + theta[5], theta[4] + theta[5], theta[5]];
        for i in 0..3 {
            let want = rho[i] * NOMINAL[i];
            let err = (d[i] - want).abs() / (0.05 * NOMINAL[i]);
            worst[1] = worst[1].max(err);
            assert!(err <= 1e-5, "case {case}, column {i}: {} vs {want}", d[i]);
        }
    }
    println!(
        "worst relative errors: W {:e}, model errors {:e}",
        worst[0], worst[1]
    );
}

/// The Lyapunov claim: with `r = Q [W*; 0]` (no model error, so that the regularisation adds
/// no bias: `r_S = S W*` exactly), `S` is positive semi-definite and the data term's direction
/// has `W~ . (g kappa M S W~) >= 0`, on 300 random joint memories of rank 1 to 6 and random
/// weights.
#[test]
fn joint_data_term_never_raises_the_lyapunov_function() {
    let law = law(true);
    let mut rng = Rng(17);
    for case in 0..300 {
        let rank = 1 + case % 6;
        let theta =
            SVector::<f64, 6>::from_fn(|i, _| if i < 3 { 4.0 * rng.next() - 2.0 } else { 0.0 });
        let (_, memory, model) = joint_memory(&mut rng, rank, &theta);
        let w = SVector::from([0.0; 3].map(|_| 4.0 * rng.next() - 2.0));
        let w_err = w - theta.fixed_rows::<3>(0);
        let (direction, t) = law.joint_data_term(&memory, &model, &w);
        let e = law.eliminate(&memory, &model);
        assert!(
            ismc_nn::lambda_min(&e.s) >= -1e-12 * memory.q.trace(),
            "case {case}: S is not positive semi-definite: {}",
            e.s
        );
        let slack = 1e-9 * w_err.norm() * direction.norm().max(1e-300);
        assert!(
            w_err.dot(&direction) >= -slack,
            "case {case}, rank {rank}: {}",
            w_err.dot(&direction)
        );
        assert!((0.0..=1.0).contains(&t.gate));
    }
}

/// What the model-error columns add to the state: Q_wm (3 N), Q_mm (9), r_m and psi_f (3
/// each), `3 N + 15` words: 96 bytes in f32 with 3 nodes, 120 with 5.
#[test]
fn model_error_memory_is_three_n_plus_fifteen_words() {
    assert_eq!(size_of::<ModelErrorMemory<f32, 3>>(), 4 * (3 * 3 + 15));
    assert_eq!(size_of::<ModelErrorMemory<f32, 3>>(), 96);
    assert_eq!(size_of::<ModelErrorMemory<f32, 5>>(), 4 * (3 * 5 + 15));
    assert_eq!(size_of::<ModelErrorMemory<f64, 3>>(), 8 * 24);
}

// ---------------------------------------------------------------------------------------------
// The closed loop

fn mismatched_plant() -> Plant {
    Plant::new([0, 1, 2].map(|i| NOMINAL[i] + ERRORS[i]), W_STAR)
}

/// The settings of the identification runs: the recommended ones with `kappa = 10` s, as in
/// tests/testsuite/composite.rs, with or without the model-error columns.
fn identifying(model_errors: bool) -> CompositeConfig<f64> {
    CompositeConfig {
        kappa: 10.0,
        model_errors,
        ..CompositeConfig::recommended()
    }
}

struct Run {
    /// The largest `|W - W*|` (any element) over `t >= settle`.
    worst_w: f64,
    /// The largest `|d_i - d*_i| / |d*_i|` of the reported model errors over `t >= settle`.
    worst_model: f64,
    w: SVector<f64, 3>,
    model_errors: Option<[f64; 3]>,
    memory: CompositeMemory<f64, 3>,
    model: ModelErrorMemory<f64, 3>,
}

fn closed_loop(composite: &CompositeConfig<f64>, seconds: f64, settle: f64) -> Run {
    let controller =
        CompositeIsmcNn::new(&IsmcNnConfig::<f64, 3>::paper(), Some(composite)).expect("valid");
    let mut state = controller.initial_state();
    let mut plant = mismatched_plant();
    let w_star = SVector::from(W_STAR);
    let (mut worst_w, mut worst_model) = (0.0f64, 0.0f64);
    let mut model_errors = None;
    for k in 0..(seconds / TS).round() as usize {
        let t = k as f64 * TS;
        let out = controller.step(
            &mut state,
            &multisine(t, &EXCITING),
            &Measurement::full(plant.x, plant.v),
        );
        assert!(!out.base.flags.is_fault(), "t = {t}: {:?}", out.base.flags);
        if t >= settle {
            worst_w = worst_w.max((out.base.w - w_star).amax());
            if let Some(d) = out.model_errors() {
                for i in 0..3 {
                    worst_model = worst_model.max((d[i] - ERRORS[i]).abs() / ERRORS[i].abs());
                }
            }
        }
        model_errors = out.model_errors().or(model_errors);
        plant.advance(out.base.u);
    }
    Run {
        worst_w,
        worst_model,
        w: state.base.w,
        model_errors,
        memory: state.memory,
        model: state.model,
    }
}

/// The joint fit of the whole memory, `Q^-1 r` for the 6 x 6 `Q` assembled from the blocks
/// (nalgebra's LU): `[W; rho]`.
fn joint_fit(
    memory: &CompositeMemory<f64, 3>,
    model: &ModelErrorMemory<f64, 3>,
) -> SVector<f64, 6> {
    let mut q = SMatrix::<f64, 6, 6>::zeros();
    q.fixed_view_mut::<3, 3>(0, 0).copy_from(&memory.q);
    q.fixed_view_mut::<3, 3>(0, 3).copy_from(&model.q_wm);
    q.fixed_view_mut::<3, 3>(3, 0)
        .copy_from(&model.q_wm.transpose());
    q.fixed_view_mut::<3, 3>(3, 3).copy_from(&model.q_mm);
    let mut r = SVector::<f64, 6>::zeros();
    r.fixed_rows_mut::<3>(0).copy_from(&memory.r);
    r.fixed_rows_mut::<3>(3).copy_from(&model.r_m);
    q.lu().solve(&r).expect("the joint memory has full rank")
}

/// On the plant with `a1` 5 % high, `a0` 5 % low and `b0` 1 % low: with the model-error
/// columns the joint data fit (`Q^-1 r` of the assembled 6 x 6 memory) is `W*` within 1e-5
/// and the model errors within 1e-3 of themselves, the law's own fit of `W` (`S^-1 r_S`) is
/// `W*` within 1e-5, and the reported errors are the plant's within 1e-3 relatively from 3 s
/// on (measured: 1.8e-4). The weights themselves stay within 5e-2 of `W*`, relatively
/// (measured: 3.2e-2): eq. (20)'s own term moves them by about `|theta| / kappa`, and with the
/// model off `theta` reaches 0.4 mm/s. Without the columns, the law
/// learns the lumped model error as friction: after the same 6 s its weights are more than
/// 10 off `W*` (measured: W = [-2.07, 10.0, -38.9]), and so is the fit of its own memory,
/// `Q^-1 r`.
#[test]
fn model_error_columns_remove_the_bias_of_the_weights() {
    let w_star = SVector::from(W_STAR);
    let scale = 1.5; // max |W*|
    let joint = closed_loop(&identifying(true), 6.0, 3.0);
    let fit = joint_fit(&joint.memory, &joint.model);
    println!(
        "joint: W = {}, model errors {:?}, worst |W - W*| {:e}, worst model error {:e}, fit {}",
        joint.w, joint.model_errors, joint.worst_w, joint.worst_model, fit
    );
    // the columns are [c1, c0, cb + c1 + c0]: rho' = [rho_a1 - rho_b0, rho_a0 - rho_b0, rho_b0]
    let rho = [0, 1, 2].map(|i| ERRORS[i] / NOMINAL[i]);
    let rho_columns = [rho[0] - rho[2], rho[1] - rho[2], rho[2]];
    for i in 0..3 {
        assert!((fit[i] - W_STAR[i]).abs() <= 1e-5 * scale, "fit {fit}");
        let want = rho_columns[i];
        assert!((fit[3 + i] - want).abs() <= 1e-3 * want.abs(), "fit {fit}");
    }
    // the law's own fit of W, S^-1 r_S, is the joint one
    let law = identifying(true)
        .build(&IsmcNnConfig::paper())
        .expect("valid");
    let e = law.eliminate(&joint.memory, &joint.model);
    let w_s =
        e.s.cholesky()
            .expect("S is positive definite")
            .solve(&e.r_s);
    assert!((w_s - w_star).amax() <= 1e-5 * scale, "S^-1 r_S = {w_s}");
    // W itself follows it within about max |theta| / kappa (eq. (20)'s own term; theta reaches
    // 0.4 mm/s with the model off, kappa = 10 s)
    assert!(
        joint.worst_w <= 5e-2 * scale,
        "|W - W*| reaches {:e}",
        joint.worst_w
    );
    assert!(
        joint.worst_model <= 1e-3,
        "the model errors are off by {:e} of themselves: {:?}",
        joint.worst_model,
        joint.model_errors
    );

    let alone = closed_loop(&identifying(false), 6.0, 3.0);
    let own_fit = alone
        .memory
        .q
        .cholesky()
        .expect("Q is positive definite")
        .solve(&alone.memory.r);
    println!("W alone: W = {}, its fit {own_fit}", alone.w);
    assert!(alone.model_errors.is_none());
    assert!((alone.w - w_star).amax() > 10.0, "W = {}", alone.w);
    assert!((own_fit - w_star).amax() > 10.0, "Q^-1 r = {own_fit}");
    assert_eq!(alone.model, ModelErrorMemory::empty(), "untouched when off");
}

/// In f32, as on the chip (the plant in f64): from 3 s on, the model errors within 2e-2 of
/// themselves (measured: 7e-3) and the weights within 0.3 of `W*`, relatively (measured:
/// 0.29; W alone is 38 off in f64). Rounding is the limit: here the model error's share of the
/// residual is about 40 times the friction's, and the memories, sums of 1e4 samples rounded at
/// 6e-8 each, must cancel it in `r_S = r_w - Q_wm z`.
#[test]
fn f32_model_error_columns_identify() {
    let config = IsmcNnConfig::<f32, 3>::paper();
    let cc = CompositeConfig::<f32> {
        kappa: 10.0,
        model_errors: true,
        ..CompositeConfig::recommended()
    };
    let controller = CompositeIsmcNn::new(&config, Some(&cc)).expect("valid settings");
    let mut state = controller.initial_state();
    let mut plant = mismatched_plant();
    let (mut worst_w, mut worst_model) = (0.0f64, 0.0f64);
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
                worst_w = worst_w.max((f64::from(*w) - w_star).abs());
            }
            let d = out.model_errors().expect("model errors on");
            for i in 0..3 {
                worst_model =
                    worst_model.max((f64::from(d[i]) - ERRORS[i]).abs() / ERRORS[i].abs());
            }
        }
        plant.advance(f64::from(out.base.u));
    }
    println!(
        "f32: W = {}, worst {worst_w:e}, model errors worst {worst_model:e}",
        state.base.w
    );
    assert!(worst_w <= 0.3 * 1.5, "|W - W*| reaches {worst_w:e}");
    assert!(worst_model <= 2e-2, "model errors off by {worst_model:e}");
}

/// With the columns off, the controller is the composite law of tests/testsuite/composite.rs exactly:
/// over 2 s of the mismatched loop, every output and state equals, to the bit, the law
/// composed here from its public steps (`IsmcNn::step`, `residual`, `accumulate`, `data_term`
/// and the history), and the model-error memory stays empty with no model errors reported.
#[test]
fn columns_off_is_the_composite_law_bit_for_bit() {
    let config = IsmcNnConfig::<f64, 3>::paper();
    let cc = identifying(false);
    let controller = CompositeIsmcNn::new(&config, Some(&cc)).expect("valid");
    let plain = config.build().expect("valid");
    let law = cc.build(&config).expect("valid");
    let mut state = controller.initial_state();
    let (mut base, mut memory) = (plain.initial_state(), CompositeMemory::<f64, 3>::empty());
    let ts_l = config.l * TS;
    let mut plant = mismatched_plant();
    for k in 0..20_000 {
        let r = multisine(k as f64 * TS, &EXCITING);
        let m = Measurement::full(plant.x, plant.v);
        let out = controller.step(&mut state, &r, &m);
        // the same step, from the public pieces
        let b = plain.step(&mut base, &r, &m);
        assert!(!b.flags.is_fault());
        if let Some((sy, phi)) = law.residual(&memory, m.x, b.v, r.v) {
            law.accumulate(&mut memory, sy, &phi);
            let (direction, t) = law.data_term(&memory, &b.w);
            let adapted = !b
                .flags
                .intersects(Flags::DEAD_ZONE | Flags::AT_REST | Flags::ADAPTATION_HELD);
            if adapted && t.gate > 0.0 {
                base.w -= ts_l.component_mul(&direction);
            }
            assert_eq!(out.composite.map(|t| t.zeta_norm), Some(t.zeta_norm));
        }
        memory.x_prev = [m.x, memory.x_prev[0]];
        memory.v_prev = [b.v, memory.v_prev[0]];
        memory.u_prev = [b.u, memory.u_prev[0]];
        memory.v_ref_prev = [r.v, memory.v_ref_prev[0]];
        memory.history = (memory.history + 1).min(2);
        assert_eq!(out.base, b, "output at k = {k}");
        assert_eq!(state.base, base, "state at k = {k}");
        assert_eq!(state.memory, memory, "memory at k = {k}");
        assert_eq!(state.model, ModelErrorMemory::empty());
        assert_eq!(out.model_errors(), None);
        plant.advance(b.u);
    }
}
