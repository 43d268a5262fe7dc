//! The simulator: plant state, friction, disturbance and integrator, advanced one controller
//! sample at a time with `u` held (docs/design.md §2).

use crate::disturbance::{Disturbance, DisturbanceConfig};
use crate::error::{ConfigError, SimError, positive};
use crate::friction::{Friction, FrictionModel, NoFriction};
use crate::integrate::{Integrator, IntegratorStats, SimConfig};
use crate::plant::{LinearPlant, PlantParams};
use crate::rng::RandomStreams;

/// `h |lambda|` up to which the simulator accepts fixed-step RK4 (its real-axis stability
/// limit is 2.785; the margin covers the stiffness bounds being estimates).
pub const RK4_STABILITY_LIMIT: f64 = 2.5;

/// The plant's state at one time.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PlantState {
    /// Time (s).
    pub t: f64,
    /// Position `x` (mm).
    pub x: f64,
    /// Velocity `x'` (mm/s).
    pub v: f64,
    /// The friction model's internal state (LuGre: bristle deflection, mm; 0 for static models).
    pub z: f64,
}

/// The terms of eq. (1) at one time, state and input.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Forces {
    /// Friction `F` (mm/s^2).
    pub friction: f64,
    /// Disturbance `d` (mm/s^2).
    pub disturbance: f64,
    /// Acceleration `x''` (mm/s^2), eq. (1)'s whole right-hand side.
    pub accel: f64,
}

/// What one controller sample did.
///
/// Aligned with a trace row `k` (docs/design.md §2), which holds the state at `t_k` and the `u_k`
/// applied on `[t_k, t_k + Ts)`: `t`, `friction`, `disturbance` and `accel` are taken at `t_k`
/// (the state before the step, with `u_k`); `next` is the state at `t_k + Ts`, the start of
/// row `k + 1`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StepReport {
    /// `t_k` (s), the start of the sample.
    pub t: f64,
    /// Friction `F(t_k)` (mm/s^2) under `u_k`.
    pub friction: f64,
    /// Disturbance `d(t_k)` (mm/s^2).
    pub disturbance: f64,
    /// Acceleration `x''(t_k)` (mm/s^2) under `u_k`.
    pub accel: f64,
    /// The state at `t_k + Ts`.
    pub next: PlantState,
    /// The integrator's work on this sample.
    pub stats: IntegratorStats,
}

/// Simulates eq. (1), `x'' = -a1 x' - a0 x + b0 u + F(x', z, ...) + d(t)`, with the state
/// `y = (x, v, z)`:
///
/// ```text
/// x' = v
/// v' = f_ext + F(v, z, f_ext),   f_ext = -a1 v - a0 x + b0 u + d(t)
/// z' = dz/dt of the friction model (0 for static models)
/// ```
///
/// Friction and disturbance are evaluated at every integrator stage. Time is `k Ts` (from the
/// sample count, so it does not drift). Generic over the friction model, so a test can bring
/// its own; [`Simulator::new`] builds one from scenario sections with the built-in models.
#[derive(Debug, Clone)]
pub struct Simulator<F = FrictionModel> {
    plant: LinearPlant,
    friction: F,
    disturbance: Disturbance,
    integrator: Integrator,
    ts: f64,
    k: u64,
    y: [f64; 3],
    stats: IntegratorStats,
}

impl Simulator<FrictionModel> {
    /// Builds a simulator from the scenario sections `[plant]` (with `[plant.friction]`),
    /// `[disturbance]` and `[sim]`, for controller sample time `ts` (s). Random disturbances
    /// draw from `streams`. Errors name the parameter with its section (`plant.b0`,
    /// `plant.friction.beta1`, `disturbance.bandwidth`, `sim.substeps`, `sample_time`).
    pub fn new(
        plant: &PlantParams,
        disturbance: &DisturbanceConfig,
        sim: &SimConfig,
        ts: f64,
        streams: &RandomStreams,
    ) -> Result<Self, ConfigError> {
        let linear = LinearPlant::new(plant).map_err(|e| e.within("plant"))?;
        let friction = plant
            .friction
            .build()
            .map_err(|e| e.within("plant.friction"))?;
        let disturbance = disturbance
            .build(streams)
            .map_err(|e| e.within("disturbance"))?;
        Self::with_parts(linear, friction, disturbance, sim, ts)
    }
}

/// Something to do with a simulator whose friction model is a type of its own: see
/// [`Simulator::specialise`].
pub trait Specialised {
    /// What it returns.
    type Output;
    /// Called with the simulator.
    fn call<F: Friction>(self, sim: Simulator<F>) -> Self::Output;
}

impl Simulator<FrictionModel> {
    /// Calls `task` with this simulator, in the same state, with its friction model as a type of
    /// its own ([`NoFriction`], [`crate::Stribeck`], [`crate::Karnopp`], [`crate::LuGre`]),
    /// so that a sample loop is compiled for that model alone: the model is chosen once, not at
    /// every integrator stage, and its evaluation is inlined into the integrator's.
    pub fn specialise<T: Specialised>(self, task: T) -> T::Output {
        let Simulator {
            plant,
            friction,
            disturbance,
            integrator,
            ts,
            k,
            y,
            stats,
        } = self;
        macro_rules! with {
            ($friction:expr) => {
                task.call(Simulator {
                    plant,
                    friction: $friction,
                    disturbance,
                    integrator,
                    ts,
                    k,
                    y,
                    stats,
                })
            };
        }
        match friction {
            FrictionModel::None => with!(NoFriction),
            FrictionModel::Stribeck(m) => with!(m),
            FrictionModel::Karnopp(m) => with!(m),
            FrictionModel::LuGre(m) => with!(m),
        }
    }
}

impl<F: Friction> Simulator<F> {
    /// Builds a simulator from built parts: any [`Friction`] model and [`Disturbance`].
    ///
    /// Checks `ts` (finite, `> 0`; error names `sample_time`), builds the integrator from `sim`
    /// (errors name `sim.<param>`), and for RK4 checks the substep against the stiffness of
    /// the plant (its largest pole) plus the friction ([`Friction::stiffness`] up to
    /// `sim.max_speed`): `h (|p|max + stiffness) <= 2.5`, else [`ConfigError::TooStiff`] with
    /// the substep count that would do.
    pub fn with_parts(
        plant: LinearPlant,
        friction: F,
        disturbance: Disturbance,
        sim: &SimConfig,
        ts: f64,
    ) -> Result<Self, ConfigError> {
        let ts = positive("sample_time", ts)?;
        let integrator = sim.build(ts).map_err(|e| e.within("sim"))?;
        if let Integrator::Rk4(rk4) = &integrator {
            let max_speed = sim.max_speed();
            let stiffness = plant.pole_magnitude() + friction.stiffness(max_speed);
            let h = ts / f64::from(rk4.substeps);
            if h * stiffness > RK4_STABILITY_LIMIT {
                let needed = (ts * stiffness / RK4_STABILITY_LIMIT).ceil();
                return Err(ConfigError::TooStiff {
                    param: "sim.substeps".to_string(),
                    substeps: rk4.substeps,
                    h,
                    stiffness,
                    max_speed,
                    h_max: RK4_STABILITY_LIMIT / stiffness,
                    needed: if needed.is_finite() && needed < 1e18 {
                        needed as u64
                    } else {
                        u64::MAX
                    },
                });
            }
        }
        let z0 = friction.initial_state();
        Ok(Self {
            y: [plant.x0, plant.v0, z0],
            plant,
            friction,
            disturbance,
            integrator,
            ts,
            k: 0,
            stats: IntegratorStats::default(),
        })
    }

    /// Advances one controller sample, `[t_k, t_k + Ts]`, with `u` (V) held.
    ///
    /// A non-finite `u`, or an integration that ends in a non-finite state, is an error and
    /// leaves the state unchanged.
    pub fn step(&mut self, u: f64) -> Result<StepReport, SimError> {
        let t0 = self.time();
        if !u.is_finite() {
            return Err(SimError::NonFiniteInput { t: t0, u });
        }
        let t1 = (self.k + 1) as f64 * self.ts;
        let mut y = self.y;
        let mut stats = IntegratorStats::default();
        // The forces at t_k are those of the integrator's first stage, which is at (t_k, y_k):
        // taken from it rather than evaluated a second time.
        let mut start = None;
        {
            let plant = &self.plant;
            let friction = &self.friction;
            let disturbance = &mut self.disturbance;
            let y0 = self.y;
            let mut f = |t: f64, y: &[f64; 3]| {
                let (rate, forces) = rhs(plant, friction, disturbance, u, t, y);
                if start.is_none() {
                    debug_assert!(t == t0 && *y == y0, "the first stage is at (t_k, y_k)");
                    start = Some(forces);
                }
                rate
            };
            self.integrator.advance(&mut f, t0, t1, &mut y, &mut stats);
        }
        let start = match start {
            Some(forces) => forces,
            None => self.forces_at(t0, self.y, u),
        };
        if !y.iter().all(|c| c.is_finite()) {
            return Err(SimError::NonFiniteState {
                t: t0,
                x: y[0],
                v: y[1],
                z: y[2],
            });
        }
        self.y = y;
        self.k += 1;
        self.stats.steps += stats.steps;
        self.stats.rejected += stats.rejected;
        self.stats.forced += stats.forced;
        self.stats.rhs_evals += stats.rhs_evals;
        Ok(StepReport {
            t: t0,
            friction: start.friction,
            disturbance: start.disturbance,
            accel: start.accel,
            next: self.state(),
            stats,
        })
    }

    /// Friction, disturbance and acceleration at the current time and state under `u` (V).
    pub fn forces(&mut self, u: f64) -> Forces {
        self.forces_at(self.time(), self.y, u)
    }

    fn forces_at(&mut self, t: f64, y: [f64; 3], u: f64) -> Forces {
        rhs(&self.plant, &self.friction, &mut self.disturbance, u, t, &y).1
    }

    /// The current state.
    pub fn state(&self) -> PlantState {
        PlantState {
            t: self.time(),
            x: self.y[0],
            v: self.y[1],
            z: self.y[2],
        }
    }

    /// Overwrites the state at the current time: position (mm), velocity (mm/s) and friction
    /// state.
    pub fn set_state(&mut self, x: f64, v: f64, z: f64) {
        self.y = [x, v, z];
    }

    /// The current time `k Ts` (s).
    pub fn time(&self) -> f64 {
        self.k as f64 * self.ts
    }

    /// Samples taken so far, `k`.
    pub fn sample_index(&self) -> u64 {
        self.k
    }

    /// The controller sample time `Ts` (s).
    pub fn sample_time(&self) -> f64 {
        self.ts
    }

    /// Integrator work so far.
    pub fn stats(&self) -> IntegratorStats {
        self.stats
    }

    /// The friction model.
    pub fn friction(&self) -> &F {
        &self.friction
    }

    /// The linear plant.
    pub fn plant(&self) -> &LinearPlant {
        &self.plant
    }

    /// The integrator (with its current step-size proposal, for Dormand-Prince).
    pub fn integrator(&self) -> &Integrator {
        &self.integrator
    }
}

/// Eq. (1)'s right-hand side for the state `y = (x, v, z)`, and the forces in it.
#[inline]
fn rhs<F: Friction>(
    plant: &LinearPlant,
    friction: &F,
    disturbance: &mut Disturbance,
    u: f64,
    t: f64,
    y: &[f64; 3],
) -> ([f64; 3], Forces) {
    let [x, v, z] = *y;
    let d = disturbance.value(t);
    // f_ext = -a1 v - a0 x + b0 u + d
    let f_ext = plant.external(x, v, u, d);
    let fr = friction.eval(v, z, f_ext);
    let accel = f_ext + fr.force;
    // (x', v', z') = (v, f_ext + F, dz/dt)
    let forces = Forces {
        friction: fr.force,
        disturbance: d,
        accel,
    };
    ([v, accel, fr.z_rate], forces)
}
