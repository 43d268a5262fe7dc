//! The controller step: arbitrary settings through the validating `build()`, then arbitrary
//! inputs, NaN, infinities and missing velocities included, for ISMC-NN (3 and 5 nodes, f32 and
//! f64), ISMC and PID. No panic; `u` finite and inside `[u_min, u_max]`; `km` finite and in
//! `[0, km_max]`; `W` finite; a fault step leaves the state as it was but for its count.
#![no_main]

use arbitrary::{Result, Unstructured};
use ismc_nn::{
    Controller, FaultAction, FrictionVelocity, IsmcNnConfig, Measurement, NominalModel, PidConfig,
    Reference, SVector, SurfaceGains, Telemetry, VelocitySource,
};
use ismc_usm_fuzz::num;
use libfuzzer_sys::fuzz_target;

/// The scalar types the controller is built for.
trait Scalar: ismc_nn::Real {
    fn of(x: f64) -> Self;
}

impl Scalar for f64 {
    fn of(x: f64) -> Self {
        x
    }
}

impl Scalar for f32 {
    fn of(x: f64) -> Self {
        x as f32
    }
}

fn opt<T: Scalar>(u: &mut Unstructured<'_>) -> Result<Option<T>> {
    Ok(if u.arbitrary()? {
        Some(T::of(num(u)?))
    } else {
        None
    })
}

fn ismc_config<T: Scalar, const N: usize>(u: &mut Unstructured<'_>) -> Result<IsmcNnConfig<T, N>> {
    let n = |u: &mut Unstructured<'_>| num(u).map(T::of);
    let gains = SurfaceGains {
        k1: n(u)?,
        k2: n(u)?,
        xi1: n(u)?,
        xi2: n(u)?,
    };
    let model = NominalModel {
        a1: n(u)?,
        a0: n(u)?,
        b0: n(u)?,
    };
    let mut l = SVector::<T, N>::zeros();
    for i in 0..N {
        l[i] = n(u)?;
    }
    let mut c = IsmcNnConfig::new(gains, model, l, n(u)?);
    if u.arbitrary()? {
        c.ts = n(u)?;
    }
    if u.arbitrary()? {
        c.v_s = n(u)?;
    }
    for i in 0..N {
        if u.arbitrary()? {
            c.lambda[i] = n(u)?;
        }
        if u.arbitrary()? {
            c.w0[i] = n(u)?;
        }
    }
    if u.arbitrary()? {
        c.km0 = n(u)?;
    }
    c.km_max = opt(u)?;
    if u.arbitrary()? {
        c.km_leak = n(u)?;
    }
    c.boundary_layer = opt(u)?;
    if u.arbitrary()? {
        c.dead_zone = n(u)?;
    }
    if u.arbitrary()? {
        c.rest_velocity = n(u)?;
    }
    c.u_min = opt(u)?;
    c.u_max = opt(u)?;
    if u.arbitrary()? {
        c.velocity = VelocitySource::Estimated { cutoff_hz: n(u)? };
    }
    if u.arbitrary()? {
        c.friction_velocity = FrictionVelocity::Reference;
    }
    if u.arbitrary()? {
        c.fault = FaultAction::Hold;
    }
    Ok(c)
}

fn pid_config<T: Scalar>(u: &mut Unstructured<'_>) -> Result<PidConfig<T>> {
    let n = |u: &mut Unstructured<'_>| num(u).map(T::of);
    let mut c = PidConfig::new(n(u)?, n(u)?, n(u)?);
    if u.arbitrary()? {
        c.ts = n(u)?;
    }
    if u.arbitrary()? {
        c.derivative_setpoint_weight = n(u)?;
    }
    if u.arbitrary()? {
        c.velocity = VelocitySource::Estimated { cutoff_hz: n(u)? };
    }
    c.derivative_cutoff_hz = opt(u)?;
    c.integral_limit = opt(u)?;
    if u.arbitrary()? {
        c.feedforward = Some(NominalModel {
            a1: n(u)?,
            a0: n(u)?,
            b0: n(u)?,
        });
    }
    c.u_min = opt(u)?;
    c.u_max = opt(u)?;
    if u.arbitrary()? {
        c.fault = FaultAction::Hold;
    }
    Ok(c)
}

/// One sample's inputs.
fn inputs<T: Scalar>(u: &mut Unstructured<'_>) -> Result<(Reference<T>, Measurement<T>)> {
    let n = |u: &mut Unstructured<'_>| num(u).map(T::of);
    let r = Reference {
        x: n(u)?,
        v: n(u)?,
        a: n(u)?,
    };
    let m = Measurement {
        x: n(u)?,
        v: opt(u)?,
    };
    Ok((r, m))
}

fn inside<T: Scalar>(x: T, lo: Option<T>, hi: Option<T>) -> bool {
    x.is_finite() && lo.is_none_or(|lo| x >= lo) && hi.is_none_or(|hi| x <= hi)
}

fn ismc_nn<T: Scalar, const N: usize>(
    u: &mut Unstructured<'_>,
    without_network: bool,
) -> Result<()> {
    let mut config = ismc_config::<T, N>(u)?;
    if without_network {
        config = config.without_network();
    }
    let Ok(ctl) = config.build() else {
        return Ok(());
    };
    let mut state = ctl.initial_state();
    while !u.is_empty() {
        let (r, m) = inputs::<T>(u)?;
        let before = state;
        let out = ctl.step(&mut state, &r, &m);
        assert!(
            inside(out.u, config.u_min, config.u_max),
            "u = {:?} outside [{:?}, {:?}]",
            out.u,
            config.u_min,
            config.u_max
        );
        let km_max = config.km_max.unwrap_or(T::of(f64::INFINITY));
        assert!(
            state.km.is_finite() && state.km >= T::zero() && state.km <= km_max,
            "km = {:?}",
            state.km
        );
        assert!(state.w.iter().all(|w| w.is_finite()), "W = {:?}", state.w);
        assert!(state.z.is_finite() && state.e_prev.is_finite() && state.u_prev.is_finite());
        if without_network {
            assert!(out.weights().is_none() && out.f_nn().is_none());
            assert!(state.w.iter().all(|w| *w == T::zero()));
        }
        if out.flags.is_fault() {
            assert_eq!(
                ismc_nn::IsmcNnState {
                    missed: before.missed,
                    ..state
                },
                before
            );
        }
    }
    Ok(())
}

fn pid<T: Scalar>(u: &mut Unstructured<'_>) -> Result<()> {
    let config = pid_config::<T>(u)?;
    let Ok(ctl) = config.build() else {
        return Ok(());
    };
    let limit = config.integral_limit.unwrap_or(T::of(f64::INFINITY));
    let mut state = ctl.initial_state();
    while !u.is_empty() {
        let (r, m) = inputs::<T>(u)?;
        let before = state;
        let out = ctl.step(&mut state, &r, &m);
        assert!(
            inside(out.u, config.u_min, config.u_max),
            "u = {:?} outside [{:?}, {:?}]",
            out.u,
            config.u_min,
            config.u_max
        );
        assert!(
            state.integral.is_finite() && state.integral.abs() <= limit,
            "I = {:?}",
            state.integral
        );
        if out.flags.is_fault() {
            assert_eq!(
                ismc_nn::PidState {
                    missed: before.missed,
                    ..state
                },
                before
            );
        }
    }
    Ok(())
}

fuzz_target!(|bytes: &[u8]| {
    let mut u = Unstructured::new(bytes);
    let Ok(which) = u.int_in_range(0u8..=7) else {
        return;
    };
    let _ = match which {
        0 => ismc_nn::<f64, 3>(&mut u, false),
        1 => ismc_nn::<f32, 3>(&mut u, false),
        2 => ismc_nn::<f64, 5>(&mut u, false),
        3 => ismc_nn::<f32, 5>(&mut u, false),
        4 => ismc_nn::<f64, 3>(&mut u, true),
        5 => ismc_nn::<f32, 3>(&mut u, true),
        6 => pid::<f64>(&mut u),
        _ => pid::<f32>(&mut u),
    };
});
