//! The paper's closed loop on a Cortex-M4F: ISMC-NN (crate `ismc-nn`) against an on-chip model of
//! the plant of eq. (1), (26) with the friction of eq. (2), all in one `no_std` library so that
//! the firmware (`src/main.rs`, under QEMU) and a host test run the same code.
//!
//! The loop, at `Ts = 1e-4` s for [`DEFAULT_STEPS`] samples (5 s) from `x = x' = 0`:
//!
//! - the reference `x_d = sin(2 pi t)` mm with exact `x_d'`, `x_d''` ([`SineReference`]);
//! - exact measurement of position and velocity ([`ismc_nn::Measurement::full`]);
//! - ISMC-NN with the paper's gains (IV-B) and `u` limited to +/-10 V ([`paper_config`]), or 5
//!   nodes ([`five_node_config`]);
//! - the plant of eq. (26) with eq. (2), zero-order hold ([`Plant`]).
//!
//! The result is the steady-state band `e_ss = max |x - x_d|` over `t >= 1` s (mm), the paper's
//! "stable range", and the final weights `W` (mm/s^2), printed by [`write_result`] as
//! `result: e_ss=%.3e w=%.4f,%.4f,%.4f` with C's `printf` spelling ([`cfmt`]).
//!
//! Everything is generic over [`ismc_nn::Real`], so the same loop runs in `f32` (as on the chip)
//! and in `f64`.
#![cfg_attr(not(test), no_std)]

pub mod cfmt;
pub mod plant;
pub mod reference;

use core::fmt::{self, Write};

use ismc_nn::{
    ConfigError, Controller, IsmcNnConfig, Measurement, NominalModel, Real, Reference, SVector,
    SurfaceGains,
};

pub use plant::{Plant, PlantParams, PlantState, StribeckParams};
pub use reference::SineReference;

/// Samples per second, `1 / Ts` (Hz).
pub const SAMPLE_RATE: u32 = 10_000;
/// The sample time `Ts` (s).
pub const TS: f64 = 1.0 / SAMPLE_RATE as f64;
/// Samples per period of the 1 Hz reference.
pub const PERIOD_SAMPLES: u32 = SAMPLE_RATE;
/// The first sample of the steady-state band: `t >= 1` s.
pub const SETTLE_SAMPLES: u32 = SAMPLE_RATE;
/// The number of samples when none is asked for: the paper's 5 s.
pub const DEFAULT_STEPS: u32 = 5 * SAMPLE_RATE;
/// The output limits (V).
pub const U_LIMIT: f64 = 10.0;

/// What can stop the loop before it starts: the settings, checked once.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SetupError {
    /// The controller's settings, with the parameter at fault.
    Controller(ConfigError),
    /// The controller's `ts` is not the loop's [`TS`].
    SampleTime,
    /// The plant cannot be sampled at `Ts` (a coefficient or `Ts` not finite).
    Plant,
    /// The reference cannot be built (the period is not a multiple of 4 samples).
    Reference,
}

impl fmt::Display for SetupError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SetupError::Controller(e) => write!(f, "controller settings: {e}"),
            SetupError::SampleTime => write!(f, "the controller's ts must be the loop's {TS} s"),
            SetupError::Plant => f.write_str("the plant cannot be discretised at this Ts"),
            SetupError::Reference => {
                f.write_str("the reference needs a period of a multiple of 4 samples")
            }
        }
    }
}

impl From<ConfigError> for SetupError {
    fn from(e: ConfigError) -> Self {
        SetupError::Controller(e)
    }
}

/// What a run of the loop gives.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Outcome<T, const N: usize> {
    /// `e_ss = max |x - x_d|` over the samples at `t >= 1` s (mm); 0 when the run is shorter.
    /// NaN when the plant's state did not stay finite.
    pub e_ss: T,
    /// The weights `W` after the last sample (mm/s^2).
    pub w: [T; N],
    /// Samples at which the controller flagged a fault and output its safe value.
    pub faults: u32,
}

fn t<T: Real>(x: f64) -> T {
    T::from_subset(&x)
}

/// The paper's ISMC-NN (IV-B: `k1 = 10, k2 = 2000, xi1 = 800, xi2 = 700`, model (26),
/// `L = diag(100, 200, 200)`, `gamma = 0.1`, `Ts = 1e-4` s) with `u` limited to +/-10 V.
pub fn paper_config<T: Real>() -> IsmcNnConfig<T, 3> {
    let mut config = IsmcNnConfig::<T, 3>::paper();
    config.ts = t(TS);
    config.u_min = Some(t(-U_LIMIT));
    config.u_max = Some(t(U_LIMIT));
    config
}

/// [`paper_config`] with 5 nodes: `L = diag(100, 200, 200, 200, 200)` (the paper's rates, the
/// two new nodes at the rate of the other higher ones), everything else the same.
pub fn five_node_config<T: Real>() -> IsmcNnConfig<T, 5> {
    let l = SVector::<T, 5>::from([t(100.0), t(200.0), t(200.0), t(200.0), t(200.0)]);
    let mut config = IsmcNnConfig::new(SurfaceGains::paper(), NominalModel::paper(), l, t(0.1));
    config.ts = t(TS);
    config.u_min = Some(t(-U_LIMIT));
    config.u_max = Some(t(U_LIMIT));
    config
}

/// The loop around any control law: `steps` samples of the reference, the law
/// `control(reference, x, v) -> u` (V) and the plant, from rest; returns `e_ss` (mm).
fn simulate<T: Real>(
    steps: u32,
    mut control: impl FnMut(&Reference<T>, T, T) -> T,
) -> Result<T, SetupError> {
    // Start-up: discretise the plant (in f64), build the reference.
    let plant = Plant::<T>::new(&PlantParams::paper(), TS).ok_or(SetupError::Plant)?;
    let mut reference =
        SineReference::<T>::new(1.0, PERIOD_SAMPLES, TS).ok_or(SetupError::Reference)?;
    let mut s = PlantState::<T>::default();
    let mut e_ss = T::zero();
    for k in 0..steps {
        let r = reference.next_sample();
        let u = control(&r, s.x, s.v);
        if k >= SETTLE_SAMPLES {
            let e = (s.x - r.x).abs();
            if e > e_ss {
                e_ss = e;
            }
        }
        plant.step(&mut s, u);
    }
    // A NaN in the state stays there to the end (and the comparison above skips it).
    if !(s.x.is_finite() && s.v.is_finite()) {
        e_ss = t(f64::NAN);
    }
    Ok(e_ss)
}

/// The closed loop with the ISMC-NN built from `config`, for `steps` samples of `Ts` (the
/// config's `ts` must be [`TS`]).
///
/// # Errors
/// A [`SetupError`] when the config does not build (it names the parameter) or its `ts` is not
/// [`TS`].
pub fn run_ismc_nn<T: Real, const N: usize>(
    config: &IsmcNnConfig<T, N>,
    steps: u32,
) -> Result<Outcome<T, N>, SetupError> {
    let controller = config.build()?;
    if controller.sample_time() != t::<T>(TS) {
        return Err(SetupError::SampleTime);
    }
    let mut state = controller.initial_state();
    let mut faults = 0;
    let e_ss = simulate(steps, |r, x, v| {
        let out = controller.step(&mut state, r, &Measurement::full(x, v));
        faults += u32::from(out.flags.is_fault());
        out.u
    })?;
    Ok(Outcome {
        e_ss,
        w: core::array::from_fn(|i| state.w[i]),
        faults,
    })
}

/// The same loop with no controller: `u` is the model feed-forward `(x_d'' + a1 x_d' + a0 x_d) /
/// b0` of eq. (26), a few operations, so that a build of this alone measures the plant, the
/// reference and the loop without the controller.
///
/// # Errors
/// [`SetupError::Plant`] or [`SetupError::Reference`] (neither happens with the built-in
/// numbers).
pub fn run_plant_only<T: Real>(steps: u32) -> Result<Outcome<T, 0>, SetupError> {
    let p = PlantParams::paper();
    let (a1, a0, inv_b0) = (t::<T>(p.a1), t::<T>(p.a0), t::<T>(1.0 / p.b0));
    let e_ss = simulate(steps, |r: &Reference<T>, _, _| {
        (r.a + a1 * r.v + a0 * r.x) * inv_b0
    })?;
    Ok(Outcome {
        e_ss,
        w: [],
        faults: 0,
    })
}

/// Writes the result line, `result: e_ss=%.3e w=%.4f,%.4f,...` (C's `printf` formats, one
/// `%.4f` per weight), or `result: e_ss=%.3e plant-only` when there are no weights.
pub fn write_result(out: &mut impl Write, e_ss: f64, w: &[f64]) -> fmt::Result {
    out.write_str("result: e_ss=")?;
    cfmt::write_exp(out, e_ss, 3)?;
    if w.is_empty() {
        return out.write_str(" plant-only");
    }
    out.write_str(" w=")?;
    for (i, wi) in w.iter().enumerate() {
        if i > 0 {
            out.write_char(',')?;
        }
        cfmt::write_fixed(out, *wi, 4)?;
    }
    Ok(())
}

/// [`write_result`] of an [`Outcome`] in any [`Real`].
pub fn write_outcome<T: Real, const N: usize>(
    out: &mut impl Write,
    outcome: &Outcome<T, N>,
) -> fmt::Result {
    let f = |x: T| x.to_subset().unwrap_or(f64::NAN);
    let w: [f64; N] = core::array::from_fn(|i| f(outcome.w[i]));
    write_result(out, f(outcome.e_ss), &w)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn result_line_reads_as_c_printf() {
        let mut s = String::new();
        write_result(&mut s, 1.277e-6, &[0.5119, 0.5118, -0.0001]).expect("a String");
        assert_eq!(s, "result: e_ss=1.277e-06 w=0.5119,0.5118,-0.0001");
        s.clear();
        write_result(&mut s, 0.0, &[]).expect("a String");
        assert_eq!(s, "result: e_ss=0.000e+00 plant-only");
    }

    #[test]
    fn the_configs_build() {
        assert!(paper_config::<f32>().build().is_ok());
        assert!(five_node_config::<f32>().build().is_ok());
    }

    #[test]
    fn a_short_run_tracks() {
        let out = run_ismc_nn(&paper_config::<f64>(), 12_000).expect("builds");
        assert_eq!(out.faults, 0);
        assert!(out.e_ss > 0.0 && out.e_ss < 1e-4, "{:e}", out.e_ss);
    }
}
