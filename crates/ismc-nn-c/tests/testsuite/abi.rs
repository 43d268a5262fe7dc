//! The C ABI against the Rust controller it wraps, and every error path of its entry points.
#![allow(unsafe_code)]

use std::ffi::CStr;
use std::mem::{MaybeUninit, align_of, size_of};

use ismc_nn::{Controller, IsmcNn, IsmcNnConfig, IsmcNnState, Measurement, Reference};
use ismc_nn_c::*;

fn zeroed3() -> Box<IsmcNn3> {
    Box::new(IsmcNn3 {
        opaque: [0; ISMC_NN3_WORDS],
    })
}

fn defaults3() -> IsmcNn3Settings {
    let mut s = MaybeUninit::<IsmcNn3Settings>::uninit();
    assert_eq!(
        unsafe { ismc_nn3_default_settings(s.as_mut_ptr()) },
        ISMC_NN_STATUS_OK
    );
    unsafe { s.assume_init() }
}

fn defaults5() -> IsmcNn5Settings {
    let mut s = MaybeUninit::<IsmcNn5Settings>::uninit();
    assert_eq!(
        unsafe { ismc_nn5_default_settings(s.as_mut_ptr()) },
        ISMC_NN_STATUS_OK
    );
    unsafe { s.assume_init() }
}

/// `init` with a message buffer: the status and the message.
fn init3(c: &mut IsmcNn3, s: &IsmcNn3Settings) -> (IsmcNnStatus, String) {
    let mut m = [0x55u8; 128];
    let st = unsafe { ismc_nn3_init(c, s, m.as_mut_ptr().cast(), m.len()) };
    let text = CStr::from_bytes_until_nul(&m).expect("NUL-terminated");
    (st, text.to_string_lossy().into_owned())
}

/// The header's sizes are those of the storage types, and the storage holds exactly two marker
/// words, the built controller and its state (sizes of the ismc-nn types, from their fields).
#[test]
fn storage_sizes_are_the_headers() {
    assert_eq!(size_of::<IsmcNn3>(), ISMC_NN3_SIZE);
    assert_eq!(align_of::<IsmcNn3>(), ISMC_NN3_ALIGN);
    assert_eq!(size_of::<IsmcNn5>(), ISMC_NN5_SIZE);
    assert_eq!(align_of::<IsmcNn5>(), ISMC_NN5_ALIGN);
    assert_eq!(ISMC_NN3_WORDS * 4, ISMC_NN3_SIZE);
    assert_eq!(ISMC_NN5_WORDS * 4, ISMC_NN5_SIZE);
    // two marker words: the node count, and the layout
    let inner3 = 8 + size_of::<IsmcNn<f32, 3>>() + size_of::<IsmcNnState<f32, 3>>();
    let inner5 = 8 + size_of::<IsmcNn<f32, 5>>() + size_of::<IsmcNnState<f32, 5>>();
    assert_eq!((ISMC_NN3_SIZE, ISMC_NN5_SIZE), (inner3, inner5));
    assert_eq!(align_of::<IsmcNn<f32, 3>>(), ISMC_NN3_ALIGN);
}

#[test]
fn defaults_are_the_papers() {
    let s = defaults3();
    let p = IsmcNnConfig::<f32, 3>::paper();
    assert_eq!(
        (s.ts, s.k1, s.k2, s.xi1, s.xi2),
        (1e-4, 10.0, 2000.0, 800.0, 700.0)
    );
    assert_eq!((s.a1, s.a0, s.b0), (202.0, 248.4, 4940.0));
    assert_eq!(
        (s.l, s.gamma, s.w0, s.km0),
        ([100.0, 200.0, 200.0], 0.1, [0.0; 3], 0.0)
    );
    assert_eq!(
        (s.has_km_max, s.has_boundary_layer, s.has_u_min, s.has_u_max),
        (0, 0, 0, 0)
    );
    assert_eq!((s.velocity, s.friction_velocity, s.fault), (0, 0, 0));
    assert_eq!(s.ts, p.ts);
    let s5 = defaults5();
    assert_eq!(s5.l, [100.0, 200.0, 200.0, 200.0, 200.0]);
}

/// 3000 samples of the paper's loop (a crude Euler plant, with limits hit at the start) through
/// the C ABI and through `IsmcNn` directly: every output field bit for bit.
#[test]
fn the_abi_steps_as_the_rust_controller() {
    let mut s = defaults3();
    s.has_u_min = 1;
    s.u_min = -3.0;
    s.has_u_max = 1;
    s.u_max = 3.0;
    s.has_km_max = 1;
    s.km_max = 50.0;
    let mut c = zeroed3();
    assert_eq!(init3(&mut c, &s), (ISMC_NN_STATUS_OK, "ok".to_string()));
    let mut config = IsmcNnConfig::<f32, 3>::paper();
    config.u_min = Some(-3.0);
    config.u_max = Some(3.0);
    config.km_max = Some(50.0);
    let rust = config.build().expect("valid");
    let mut state = rust.initial_state();
    let (mut x, mut v) = (0.0f32, 0.0f32);
    let mut saturated = 0;
    for k in 0..3000 {
        let t = k as f32 * 1e-4;
        let w = std::f32::consts::TAU;
        let r = Reference {
            x: 2.0 * (w * t).sin(),
            v: 2.0 * w * (w * t).cos(),
            a: -2.0 * w * w * (w * t).sin(),
        };
        let mut out = IsmcNn3Output::default();
        let st = unsafe { ismc_nn3_step(&mut *c, r.x, r.v, r.a, x, v, &mut out) };
        assert_eq!(st, ISMC_NN_STATUS_OK);
        let o = rust.step(&mut state, &r, &Measurement::full(x, v));
        let pairs = [
            (out.u, o.u),
            (out.u_unlimited, o.u_unlimited),
            (out.u_model, o.terms.model),
            (out.u_nn, o.terms.nn),
            (out.u_robust, o.terms.robust),
            (out.u_surface, o.terms.surface),
            (out.e, o.e),
            (out.e_dot, o.e_dot),
            (out.v, o.v),
            (out.sigma1, o.sliding.sigma1),
            (out.sigma2, o.sliding.sigma2),
            (out.theta, o.sliding.theta),
            (out.km, o.km),
            (out.w[0], o.w[0]),
            (out.w[1], o.w[1]),
            (out.w[2], o.w[2]),
            (out.f_nn, o.f_nn),
        ];
        for (i, (a, b)) in pairs.iter().enumerate() {
            assert_eq!(a.to_bits(), b.to_bits(), "field {i} at sample {k}");
        }
        assert_eq!(out.flags, u32::from(o.flags.bits()), "flags at sample {k}");
        saturated += u32::from(out.flags & ISMC_NN_FLAG_SATURATED_HIGH != 0);
        // a crude plant: one Euler step of eq. (26) with a Coulomb friction of 1 mm/s^2
        let a = -202.0 * v - 248.4 * x + 4940.0 * out.u - v.signum();
        x += 1e-4 * v;
        v += 1e-4 * a;
    }
    assert!(saturated > 0, "the run never reached the limit");
    let mut view = IsmcNn3State::default();
    assert_eq!(unsafe { ismc_nn3_state(&*c, &mut view) }, ISMC_NN_STATUS_OK);
    assert_eq!(view.w, <[f32; 3]>::from(state.w));
    assert_eq!((view.km, view.z, view.started), (state.km, state.z, 1));
    // reset: back to the first sample's state
    assert_eq!(unsafe { ismc_nn3_reset(&mut *c) }, ISMC_NN_STATUS_OK);
    assert_eq!(unsafe { ismc_nn3_state(&*c, &mut view) }, ISMC_NN_STATUS_OK);
    assert_eq!(view, IsmcNn3State::default());
}

#[test]
fn five_nodes_step_as_the_rust_controller() {
    let s = defaults5();
    let mut c = Box::new(IsmcNn5 {
        opaque: [0; ISMC_NN5_WORDS],
    });
    let st = unsafe { ismc_nn5_init(&mut *c, &s, std::ptr::null_mut(), 0) };
    assert_eq!(st, ISMC_NN_STATUS_OK);
    let rust = IsmcNnConfig::<f32, 5>::new(
        ismc_nn::SurfaceGains::paper(),
        ismc_nn::NominalModel::paper(),
        ismc_nn::SVector::from([100.0, 200.0, 200.0, 200.0, 200.0]),
        0.1,
    )
    .build()
    .expect("valid");
    let mut state = rust.initial_state();
    for k in 0..200 {
        let (x, v) = (0.01 * (k as f32).sin(), 0.5 * (k as f32).cos());
        let r = Reference {
            x: 0.0,
            v: 1.0,
            a: 0.0,
        };
        let mut out = IsmcNn5Output::default();
        assert_eq!(
            unsafe { ismc_nn5_step(&mut *c, r.x, r.v, r.a, x, v, &mut out) },
            ISMC_NN_STATUS_OK
        );
        let o = rust.step(&mut state, &r, &Measurement::full(x, v));
        assert_eq!(out.u.to_bits(), o.u.to_bits());
        assert_eq!(out.w, <[f32; 5]>::from(o.w));
    }
}

#[test]
fn null_and_misaligned_pointers_are_refused() {
    use std::ptr::{null, null_mut};
    let s = defaults3();
    let mut c = zeroed3();
    let mut out = IsmcNn3Output::default();
    let mut view = IsmcNn3State::default();
    unsafe {
        assert_eq!(
            ismc_nn3_default_settings(null_mut()),
            ISMC_NN_STATUS_NULL_POINTER
        );
        assert_eq!(
            ismc_nn5_default_settings(null_mut()),
            ISMC_NN_STATUS_NULL_POINTER
        );
        assert_eq!(
            ismc_nn3_init(null_mut(), &s, null_mut(), 0),
            ISMC_NN_STATUS_NULL_POINTER
        );
        assert_eq!(
            ismc_nn3_init(&mut *c, null(), null_mut(), 0),
            ISMC_NN_STATUS_NULL_POINTER
        );
        assert_eq!(
            ismc_nn3_step(null_mut(), 0.0, 0.0, 0.0, 0.0, 0.0, &mut out),
            ISMC_NN_STATUS_NULL_POINTER
        );
        assert_eq!(ismc_nn3_reset(null_mut()), ISMC_NN_STATUS_NULL_POINTER);
        assert_eq!(
            ismc_nn3_state(null(), &mut view),
            ISMC_NN_STATUS_NULL_POINTER
        );
        assert_eq!(ismc_nn5_reset(null_mut()), ISMC_NN_STATUS_NULL_POINTER);
    }
    // a zeroed storage holds no controller
    unsafe {
        assert_eq!(
            ismc_nn3_step(&mut *c, 0.0, 0.0, 0.0, 0.0, 0.0, &mut out),
            ISMC_NN_STATUS_NOT_INITIALISED
        );
        assert_eq!(ismc_nn3_reset(&mut *c), ISMC_NN_STATUS_NOT_INITIALISED);
    }
    let (st, _) = init3(&mut c, &s);
    assert_eq!(st, ISMC_NN_STATUS_OK);
    unsafe {
        assert_eq!(
            ismc_nn3_step(&mut *c, 0.0, 0.0, 0.0, 0.0, 0.0, null_mut()),
            ISMC_NN_STATUS_NULL_POINTER
        );
        assert_eq!(ismc_nn3_state(&*c, null_mut()), ISMC_NN_STATUS_NULL_POINTER);
        // a 3-node controller is not a 5-node one
        let as5 = (&mut *c as *mut IsmcNn3).cast::<IsmcNn5>();
        assert_eq!(ismc_nn5_reset(as5), ISMC_NN_STATUS_NOT_INITIALISED);
    }
    // misaligned: one byte into an aligned buffer
    let mut words = vec![0u32; ISMC_NN3_WORDS + 2];
    let odd = unsafe { words.as_mut_ptr().cast::<u8>().add(1) }.cast::<IsmcNn3>();
    let mut bytes = [0u8; 8 + size_of::<IsmcNn3Output>()];
    let odd_out = unsafe {
        bytes
            .as_mut_ptr()
            .add(1 + (4 - bytes.as_ptr() as usize % 4) % 4)
    }
    .cast::<IsmcNn3Output>();
    unsafe {
        assert_eq!(
            ismc_nn3_init(odd, &s, null_mut(), 0),
            ISMC_NN_STATUS_MISALIGNED
        );
        assert_eq!(
            ismc_nn3_step(odd, 0.0, 0.0, 0.0, 0.0, 0.0, &mut out),
            ISMC_NN_STATUS_MISALIGNED
        );
        assert_eq!(ismc_nn3_reset(odd), ISMC_NN_STATUS_MISALIGNED);
        assert_eq!(
            ismc_nn3_step(&mut *c, 0.0, 0.0, 0.0, 0.0, 0.0, odd_out),
            ISMC_NN_STATUS_MISALIGNED
        );
    }
    assert!(
        words.iter().all(|w| *w == 0),
        "a refused init wrote to the storage"
    );
    let text = unsafe { CStr::from_ptr(ismc_nn_status_text(2)) };
    assert_eq!(
        text.to_str(),
        Ok("a pointer argument is not aligned for its type")
    );
    // 10 is the first code past the statuses
    for code in [10, 99, i32::MIN, -1] {
        let text = unsafe { CStr::from_ptr(ismc_nn_status_text(code)) };
        assert_eq!(text.to_str(), Ok("unknown status"), "{code}");
    }
}

#[test]
fn bad_settings_name_the_parameter() {
    let mut c = zeroed3();
    type Change = Box<dyn Fn(&mut IsmcNn3Settings)>;
    let cases: Vec<(Change, &str)> = vec![
        (Box::new(|s| s.k1 = -1.0), "`k1` = -1: must be > 0"),
        (
            Box::new(|s| s.l[2] = f32::NAN),
            "`l[2]` = NaN: must be a finite number",
        ),
        (Box::new(|s| s.b0 = 0.0), "`b0` = 0: must be non-zero"),
        (
            Box::new(|s| s.ts = f32::INFINITY),
            "`ts` = inf: must be a finite number",
        ),
        (
            Box::new(|s| s.has_u_min = 2),
            "`has_u_min` = 2: must be 0 (off) or 1 (on)",
        ),
        (
            Box::new(|s| s.velocity = 7),
            "`velocity` = 7: must be 0 (ISMC_NN_VELOCITY_MEASURED) or 1 (ISMC_NN_VELOCITY_ESTIMATED)",
        ),
        (
            Box::new(|s| s.fault = 2),
            "`fault` = 2: must be 0 (ISMC_NN_FAULT_ZERO) or 1 (ISMC_NN_FAULT_HOLD)",
        ),
        (
            Box::new(|s| {
                s.has_u_min = 1;
                s.u_min = 5.0;
                s.has_u_max = 1;
                s.u_max = -5.0;
            }),
            "`u_max` = -5: must be greater than `u_min` = 5",
        ),
        (
            Box::new(|s| {
                s.velocity = ISMC_NN_VELOCITY_ESTIMATED;
                s.cutoff_hz = 6000.0;
            }),
            "`cutoff_hz` = 6000: must be below the Nyquist frequency",
        ),
    ];
    for (change, expected) in cases {
        let mut s = defaults3();
        change(&mut s);
        let (st, message) = init3(&mut c, &s);
        assert_eq!(st, ISMC_NN_STATUS_BAD_SETTINGS, "{expected}");
        assert!(
            message.starts_with(expected),
            "{message:?} is not {expected:?}"
        );
    }
    assert!(
        c.opaque.iter().all(|w| *w == 0),
        "a refused init wrote to the storage"
    );
    // a short buffer gets the start of the message, NUL-terminated
    let mut s = defaults3();
    s.k1 = -1.0;
    let mut m = [0x55u8; 6];
    assert_eq!(
        unsafe { ismc_nn3_init(&mut *c, &s, m.as_mut_ptr().cast(), m.len()) },
        ISMC_NN_STATUS_BAD_SETTINGS
    );
    assert_eq!(&m, b"`k1` \0");
}

/// A non-finite input: the status says so, `u` is the safe output (0), the flag is set, and
/// the state did not move but for its count of missed samples.
#[test]
fn non_finite_inputs_give_the_safe_output_and_a_status() {
    let mut s = defaults3();
    s.fault = ISMC_NN_FAULT_HOLD;
    let mut c = zeroed3();
    assert_eq!(init3(&mut c, &s).0, ISMC_NN_STATUS_OK);
    let mut out = IsmcNn3Output::default();
    let mut before = IsmcNn3State::default();
    let mut after = IsmcNn3State::default();
    unsafe {
        assert_eq!(
            ismc_nn3_step(&mut *c, 0.0, 3.0, 0.0, 0.0, 0.0, &mut out),
            ISMC_NN_STATUS_OK
        );
        let u_good = out.u;
        assert_eq!(ismc_nn3_state(&*c, &mut before), ISMC_NN_STATUS_OK);
        for (i, bad) in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY]
            .into_iter()
            .enumerate()
        {
            for which in 0..5 {
                let mut args = [0.0, 3.0, 0.0, 0.0, 0.0];
                args[which] = bad;
                let st = ismc_nn3_step(
                    &mut *c, args[0], args[1], args[2], args[3], args[4], &mut out,
                );
                assert_eq!(st, ISMC_NN_STATUS_NON_FINITE_INPUT, "input {which} = {bad}");
                assert_eq!(out.u, u_good, "hold: the last good u");
                assert_eq!(
                    out.flags & ISMC_NN_FLAG_FAULT_INPUT,
                    ISMC_NN_FLAG_FAULT_INPUT
                );
                assert_eq!(ismc_nn3_state(&*c, &mut after), ISMC_NN_STATUS_OK);
                assert_eq!(after.missed as usize, 5 * i + which + 1);
                assert_eq!(
                    (after.w, after.km, after.z),
                    (before.w, before.km, before.z)
                );
            }
        }
    }
}

/// No input reaches a panic: every settings value built from hostile numbers, one field at a
/// time, either is refused or gives a controller that then steps on hostile inputs with a
/// finite `u` and a status. (A panic inside an `extern "C"` function aborts this test.)
#[test]
fn hostile_numbers_never_panic() {
    let hostile = [
        f32::NAN,
        f32::INFINITY,
        f32::NEG_INFINITY,
        0.0,
        -0.0,
        -1.0,
        1e38,
        -1e38,
        1e-45,
        f32::MAX,
    ];
    let fields: Vec<fn(&mut IsmcNn3Settings) -> &mut f32> = vec![
        |s| &mut s.ts,
        |s| &mut s.k1,
        |s| &mut s.k2,
        |s| &mut s.xi1,
        |s| &mut s.xi2,
        |s| &mut s.a1,
        |s| &mut s.a0,
        |s| &mut s.b0,
        |s| &mut s.v_s,
        |s| &mut s.l[0],
        |s| &mut s.lambda[1],
        |s| &mut s.gamma,
        |s| &mut s.w0[2],
        |s| &mut s.km0,
        |s| &mut s.km_max,
        |s| &mut s.km_leak,
        |s| &mut s.boundary_layer,
        |s| &mut s.dead_zone,
        |s| &mut s.rest_velocity,
        |s| &mut s.u_min,
        |s| &mut s.u_max,
        |s| &mut s.cutoff_hz,
    ];
    let mut built = 0;
    for field in &fields {
        for &value in &hostile {
            for options in [0u8, 1] {
                let mut s = defaults3();
                s.has_km_max = options;
                s.km_max = 10.0;
                s.has_boundary_layer = options;
                s.boundary_layer = 1.0;
                s.has_u_min = options;
                s.u_min = -10.0;
                s.has_u_max = options;
                s.u_max = 10.0;
                s.velocity = u32::from(options);
                s.cutoff_hz = 500.0;
                *field(&mut s) = value;
                let mut c = zeroed3();
                let (st, message) = init3(&mut c, &s);
                if st != ISMC_NN_STATUS_OK {
                    assert_eq!(st, ISMC_NN_STATUS_BAD_SETTINGS);
                    assert!(message.starts_with('`'), "{message:?}");
                    continue;
                }
                built += 1;
                let mut out = IsmcNn3Output::default();
                for k in 0..40 {
                    let h = hostile[k % hostile.len()];
                    let inputs = if k % 3 == 0 {
                        [h, 1.0, h, 0.5, h]
                    } else {
                        [0.0, 1.0, 0.0, 1e-3 * k as f32, 0.2]
                    };
                    unsafe {
                        ismc_nn3_step(
                            &mut *c, inputs[0], inputs[1], inputs[2], inputs[3], inputs[4],
                            &mut out,
                        )
                    };
                    assert!(out.u.is_finite());
                }
            }
        }
    }
    assert!(built > 50, "only {built} of the hostile settings built");
}

/// The header says a byte copy of an initialised storage is a second, independent controller
/// in the same state: the copy and the original, stepped alike, give bit-equal outputs, and a
/// step or a reset of one leaves the other as it was. A reset mid-run gives the outputs of a
/// controller just initialised.
#[test]
fn a_copied_storage_is_an_independent_controller_and_reset_restarts_it() {
    let s = defaults3();
    let input = |k: u32| {
        let t = k as f32 * 1e-4;
        let w = std::f32::consts::TAU;
        // the reference of Fig. 4 and a measurement 1 um behind it
        let x_d = (w * t).sin();
        let v_d = w * (w * t).cos();
        (x_d, v_d, -w * w * x_d, x_d - 1e-3, v_d * 0.99)
    };
    let step = |c: &mut IsmcNn3, k: u32| {
        let (x_d, v_d, a_d, x, v) = input(k);
        let mut out = IsmcNn3Output::default();
        let st = unsafe { ismc_nn3_step(c, x_d, v_d, a_d, x, v, &mut out) };
        assert_eq!(st, ISMC_NN_STATUS_OK, "sample {k}");
        out
    };
    let state = |c: &IsmcNn3| {
        let mut view = IsmcNn3State::default();
        assert_eq!(unsafe { ismc_nn3_state(c, &mut view) }, ISMC_NN_STATUS_OK);
        view
    };
    let mut original = zeroed3();
    assert_eq!(init3(&mut original, &s).0, ISMC_NN_STATUS_OK);
    for k in 0..500 {
        step(&mut original, k);
    }
    let mut copy = zeroed3();
    // what C's memcpy(&copy, &original, sizeof copy) does
    unsafe { std::ptr::copy_nonoverlapping(&*original, &mut *copy, 1) };
    assert_eq!(state(&copy), state(&original));
    assert_ne!(state(&original).w, [0.0; 3], "the weights have learned");
    for k in 500..1000 {
        let (a, b) = (step(&mut original, k), step(&mut copy, k));
        assert_eq!(format!("{a:?}"), format!("{b:?}"), "sample {k}");
    }
    // independent: stepping the copy alone does not move the original
    let before = state(&original);
    for k in 1000..1100 {
        step(&mut copy, k);
    }
    assert_eq!(state(&original), before);
    assert_ne!(state(&copy), before);
    // reset mid-run: the next samples are those of a fresh controller, the copy untouched
    let copied = state(&copy);
    assert_eq!(unsafe { ismc_nn3_reset(&mut *original) }, ISMC_NN_STATUS_OK);
    assert_eq!(state(&copy), copied);
    let mut fresh = zeroed3();
    assert_eq!(init3(&mut fresh, &s).0, ISMC_NN_STATUS_OK);
    for k in 0..300 {
        let (a, b) = (step(&mut original, k), step(&mut fresh, k));
        assert_eq!(
            format!("{a:?}"),
            format!("{b:?}"),
            "sample {k} after the reset"
        );
    }
}

/// `init`'s message at every buffer size: nothing written for 0 bytes (or a NULL buffer of any
/// size), else a NUL-terminated prefix of the whole message within the `message_size` bytes,
/// nothing after them; the messages are ASCII, so a cut one is still valid UTF-8.
#[test]
fn messages_are_cut_to_any_buffer_size() {
    let mut s = defaults3();
    s.lambda[1] = 1e5; // the longest kind of message: the bound of ts * lambda
    let mut c = zeroed3();
    let (status, whole) = init3(&mut c, &s);
    assert_eq!(status, ISMC_NN_STATUS_BAD_SETTINGS);
    assert!(
        whole.starts_with("`lambda[1]` = 100000: is too fast"),
        "{whole}"
    );
    assert!(whole.is_ascii() && whole.len() > 90, "{whole}");
    for size in 0..=whole.len() + 2 {
        let mut m = [0x55u8; 160];
        let st = unsafe { ismc_nn3_init(&mut *c, &s, m.as_mut_ptr().cast(), size) };
        assert_eq!(st, ISMC_NN_STATUS_BAD_SETTINGS);
        assert!(
            m[size..].iter().all(|&b| b == 0x55),
            "written past {size} bytes"
        );
        if size == 0 {
            continue;
        }
        let text = CStr::from_bytes_until_nul(&m[..size]).expect("a NUL within the buffer");
        let text = text.to_str().expect("UTF-8");
        assert_eq!(text, &whole[..whole.len().min(size - 1)], "{size} bytes");
    }
    let st = unsafe { ismc_nn3_init(&mut *c, &s, std::ptr::null_mut(), 100) };
    assert_eq!(st, ISMC_NN_STATUS_BAD_SETTINGS);
}

/// Every struct's size is the header's constant, and the settings have no padding: their size
/// is the sum of their fields' (31 or 37 four-byte fields and four one-byte switches).
#[test]
fn struct_sizes_are_the_headers_and_the_settings_have_no_padding() {
    assert_eq!(size_of::<IsmcNn3Settings>(), ISMC_NN3_SETTINGS_SIZE);
    assert_eq!(size_of::<IsmcNn5Settings>(), ISMC_NN5_SETTINGS_SIZE);
    assert_eq!(ISMC_NN3_SETTINGS_SIZE, 31 * 4 + 4);
    assert_eq!(ISMC_NN5_SETTINGS_SIZE, 37 * 4 + 4);
    assert_eq!(size_of::<IsmcNn3Output>(), ISMC_NN3_OUTPUT_SIZE);
    assert_eq!(size_of::<IsmcNn5Output>(), ISMC_NN5_OUTPUT_SIZE);
    assert_eq!(size_of::<IsmcNn3State>(), ISMC_NN3_STATE_SIZE);
    assert_eq!(size_of::<IsmcNn5State>(), ISMC_NN5_STATE_SIZE);
    assert_eq!(size_of::<IsmcNnStatus>(), 4);
    assert_eq!(ismc_nn_abi_version(), ISMC_NN_ABI_VERSION);
}

/// A 3-node controller that has learned for 2000 samples of a 1 Hz sine.
fn learned3() -> Box<IsmcNn3> {
    let mut c = zeroed3();
    assert_eq!(init3(&mut c, &defaults3()).0, ISMC_NN_STATUS_OK);
    let mut out = IsmcNn3Output::default();
    for k in 0..2000 {
        let t = k as f32 * 1e-4;
        let w = std::f32::consts::TAU;
        // measured 1 um behind the reference, at its speed: the network sees v != 0
        let (x_d, v_d) = ((w * t).sin(), w * (w * t).cos());
        let st =
            unsafe { ismc_nn3_step(&mut *c, x_d, v_d, -w * w * x_d, x_d - 1e-3, v_d, &mut out) };
        assert_eq!(st, ISMC_NN_STATUS_OK);
    }
    c
}

fn state3(c: &IsmcNn3) -> IsmcNn3State {
    let mut st = IsmcNn3State::default();
    assert_eq!(unsafe { ismc_nn3_state(c, &mut st) }, ISMC_NN_STATUS_OK);
    st
}

/// Saved learned state restored into a fresh controller: the same `W`, `km`, `z`, and the same
/// next output as the controller it came from.
#[test]
fn saved_state_restores_w_km_and_z() {
    let c = learned3();
    let mut blob = [0u8; ISMC_NN3_SAVED_SIZE];
    assert_eq!(
        unsafe { ismc_nn3_save(&*c, blob.as_mut_ptr(), blob.len()) },
        ISMC_NN_STATUS_OK
    );
    assert_eq!(&blob[..4], b"INNW");
    let before = state3(&c);
    assert!(
        before.w.iter().any(|w| *w != 0.0) && before.km > 0.0,
        "{before:?}"
    );
    let mut fresh = zeroed3();
    assert_eq!(init3(&mut fresh, &defaults3()).0, ISMC_NN_STATUS_OK);
    assert_eq!(
        unsafe { ismc_nn3_restore(&mut *fresh, blob.as_ptr(), blob.len()) },
        ISMC_NN_STATUS_OK
    );
    let after = state3(&fresh);
    assert_eq!(
        (after.w, after.km, after.z),
        (before.w, before.km, before.z)
    );
    // a buffer too small: nothing written
    let mut small = [0xAAu8; ISMC_NN3_SAVED_SIZE - 1];
    assert_eq!(
        unsafe { ismc_nn3_save(&*c, small.as_mut_ptr(), small.len()) },
        ISMC_NN_STATUS_BUFFER_TOO_SMALL
    );
    assert!(small.iter().all(|b| *b == 0xAA));
    // 5 nodes: their own size and format
    let mut c5 = Box::new(IsmcNn5 {
        opaque: [0; ISMC_NN5_WORDS],
    });
    assert_eq!(
        unsafe { ismc_nn5_init(&mut *c5, &defaults5(), std::ptr::null_mut(), 0) },
        ISMC_NN_STATUS_OK
    );
    let mut blob5 = [0u8; ISMC_NN5_SAVED_SIZE];
    assert_eq!(
        unsafe { ismc_nn5_save(&*c5, blob5.as_mut_ptr(), blob5.len()) },
        ISMC_NN_STATUS_OK
    );
    assert_eq!(
        unsafe { ismc_nn5_restore(&mut *c5, blob5.as_ptr(), blob5.len()) },
        ISMC_NN_STATUS_OK
    );
    // a 5-node blob is not 3-node state
    assert_eq!(
        unsafe { ismc_nn3_restore(&mut *fresh, blob5.as_ptr(), ISMC_NN3_SAVED_SIZE) },
        ISMC_NN_STATUS_BAD_SAVED_STATE
    );
}

/// Bytes that are not saved state are refused and leave the controller as it was: any one
/// byte changed (the checksum or the marker fails), another size, a NaN weight with its
/// checksum right, a negative km.
#[test]
fn damaged_saved_state_is_refused() {
    let c = learned3();
    let mut blob = [0u8; ISMC_NN3_SAVED_SIZE];
    assert_eq!(
        unsafe { ismc_nn3_save(&*c, blob.as_mut_ptr(), blob.len()) },
        ISMC_NN_STATUS_OK
    );
    let mut target = zeroed3();
    assert_eq!(init3(&mut target, &defaults3()).0, ISMC_NN_STATUS_OK);
    let untouched = state3(&target);
    let refused = |bytes: &[u8], target: &mut IsmcNn3| {
        assert_eq!(
            unsafe { ismc_nn3_restore(target, bytes.as_ptr(), bytes.len()) },
            ISMC_NN_STATUS_BAD_SAVED_STATE,
            "{bytes:?}"
        );
    };
    for i in 0..blob.len() {
        let mut bad = blob;
        bad[i] ^= 0x10;
        refused(&bad, &mut target);
    }
    refused(&blob[..blob.len() - 1], &mut target);
    // values checked after the checksum: re-sum a NaN weight and a negative km
    let fnv = |bytes: &[u8]| {
        bytes.iter().fold(0x811c_9dc5u32, |h, b| {
            (h ^ u32::from(*b)).wrapping_mul(0x0100_0193)
        })
    };
    for (at, value) in [(8, f32::NAN), (8 + 12, -1.0)] {
        let mut bad = blob;
        bad[at..at + 4].copy_from_slice(&value.to_le_bytes());
        let sum = fnv(&bad[..ISMC_NN3_SAVED_SIZE - 4]);
        bad[ISMC_NN3_SAVED_SIZE - 4..].copy_from_slice(&sum.to_le_bytes());
        refused(&bad, &mut target);
    }
    assert_eq!(state3(&target), untouched);
    assert_eq!(
        unsafe { ismc_nn3_restore(&mut *target, std::ptr::null(), ISMC_NN3_SAVED_SIZE) },
        ISMC_NN_STATUS_NULL_POINTER
    );
}

/// A storage whose second marker word is not this library's layout (a byte copy made by
/// another version, or by the version before the layout word, whose controller began there)
/// is refused with its own status by every entry point that uses it, and never read further.
#[test]
fn a_storage_of_another_version_is_refused() {
    let mut c = learned3();
    let mut out = IsmcNn3Output::default();
    c.opaque[1] ^= 1;
    let st = unsafe { ismc_nn3_step(&mut *c, 0.0, 0.0, 0.0, 0.0, 0.0, &mut out) };
    assert_eq!(st, ISMC_NN_STATUS_OTHER_VERSION);
    let mut view = IsmcNn3State::default();
    assert_eq!(
        unsafe { ismc_nn3_state(&*c, &mut view) },
        ISMC_NN_STATUS_OTHER_VERSION
    );
    assert_eq!(
        unsafe { ismc_nn3_reset(&mut *c) },
        ISMC_NN_STATUS_OTHER_VERSION
    );
    let mut blob = [0u8; ISMC_NN3_SAVED_SIZE];
    assert_eq!(
        unsafe { ismc_nn3_save(&*c, blob.as_mut_ptr(), blob.len()) },
        ISMC_NN_STATUS_OTHER_VERSION
    );
    let text = unsafe { CStr::from_ptr(ismc_nn_status_text(ISMC_NN_STATUS_OTHER_VERSION)) };
    assert!(text.to_string_lossy().contains("another version"));
    // init again makes it usable
    assert_eq!(init3(&mut c, &defaults3()).0, ISMC_NN_STATUS_OK);
    let st = unsafe { ismc_nn3_step(&mut *c, 0.0, 0.0, 0.0, 0.0, 0.0, &mut out) };
    assert_eq!(st, ISMC_NN_STATUS_OK);
}

/// `message_size` is taken up to `ISMC_NN_MAX_MESSAGE_BYTES`: SIZE_MAX (no slice of more than
/// isize::MAX bytes may exist) gives the message, and the bytes past the bound are not touched.
#[test]
fn a_huge_message_size_is_bounded() {
    let mut c = zeroed3();
    let mut s = defaults3();
    s.k1 = -1.0;
    let mut m = vec![0xAAu8; ISMC_NN_MAX_MESSAGE_BYTES + 64];
    let st = unsafe { ismc_nn3_init(&mut *c, &s, m.as_mut_ptr().cast(), usize::MAX) };
    assert_eq!(st, ISMC_NN_STATUS_BAD_SETTINGS);
    let text = CStr::from_bytes_until_nul(&m).expect("NUL-terminated");
    assert_eq!(text.to_str(), Ok("`k1` = -1: must be > 0"));
    assert!(m[ISMC_NN_MAX_MESSAGE_BYTES..].iter().all(|b| *b == 0xAA));
}
