//! What an analysis gives: the closed loop's poles, the margins and the sensitivity peak.

use nalgebra::Complex;
use serde::Serialize;
use usm_scenario::scenario::ControllerKind;

/// A closed-loop pole.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Pole {
    /// The pole in the z-plane `[re, im]`.
    pub z: [f64; 2],
    /// Its s-plane equivalent `ln(z) / Ts` `[re, im]` (rad/s); none for `z = 0`.
    pub s: Option<[f64; 2]>,
    /// Natural frequency `wn = |s|` (rad/s).
    pub wn: Option<f64>,
    /// Damping ratio `zeta = -Re(s) / |s|`.
    pub zeta: Option<f64>,
}

impl Pole {
    pub(super) fn new(z: Complex<f64>, ts: f64) -> Self {
        let (s, wn, zeta) = if z.norm() == 0.0 {
            (None, None, None)
        } else {
            let s = z.ln() / ts;
            let wn = s.norm();
            let zeta = if wn > 0.0 { -s.re / wn } else { 1.0 };
            (Some([s.re, s.im]), Some(wn), Some(zeta))
        };
        Self {
            z: [z.re, z.im],
            s,
            wn,
            zeta,
        }
    }

    /// `|z|`.
    pub fn radius(&self) -> f64 {
        self.z[0].hypot(self.z[1])
    }
}

/// The nominal plant the loop was analysed on, and where it came from.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AnalysedPlant {
    /// The scenario key it was taken from: `controller.ismc-nn.model`, `controller.pid.feedforward`
    /// or `plant` (the default of the first, and the PID's plant without a feed-forward model).
    pub source: String,
    /// `a1` (1/s).
    pub a1: f64,
    /// `a0` (1/s^2).
    pub a0: f64,
    /// `b0` (mm/(V s^2)).
    pub b0: f64,
}

/// The closed loop of one plant and one law: its poles, margins and sensitivity peak.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LoopFigures {
    /// Whether every closed-loop pole is strictly inside the unit circle.
    pub stable: bool,
    /// Every closed-loop pole, slowest (smallest `wn`) first, the poles at `z = 0` last.
    pub poles: Vec<Pole>,
    /// Gain margin (dB) at the plant input: how much the loop gain may grow; none when it may
    /// grow without bound, or when the loop is unstable.
    pub gain_margin_db: Option<f64>,
    /// The frequency of that phase crossover (rad/s).
    pub gain_margin_w: Option<f64>,
    /// Gain reduction margin (dB, negative): how much the loop gain may shrink; none when it
    /// may shrink to 0, or when the loop is unstable.
    pub gain_reduction_margin_db: Option<f64>,
    /// The frequency of that phase crossover (rad/s).
    pub gain_reduction_margin_w: Option<f64>,
    /// Phase margin (deg) at the plant input; none when `|L|` never crosses 1, or when the loop
    /// is unstable.
    pub phase_margin_deg: Option<f64>,
    /// The gain crossover frequency of the phase margin (rad/s).
    pub phase_margin_w: Option<f64>,
    /// The sensitivity peak `Ms = max |1 / (1 + L)|`; none when the loop is unstable.
    pub sensitivity_peak: Option<f64>,
    /// The frequency of the peak (rad/s).
    pub sensitivity_peak_w: Option<f64>,
}

/// The controller's law closed around the scenario's own `[plant]`, when its nominal model is
/// another: the loop a run simulates (without friction and the other nonlinear parts).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ActualPlant {
    /// `a1` (1/s) of the scenario's `[plant]`.
    pub a1: f64,
    /// `a0` (1/s^2).
    pub a0: f64,
    /// `b0` (mm/(V s^2)).
    pub b0: f64,
    /// Its loop.
    #[serde(flatten)]
    pub figures: LoopFigures,
}

/// The loop with the robust term at its largest gain: inside the boundary layer `phi`,
/// `km sat(theta / phi)` is `(km / phi) theta`, a gain on `theta` that grows with `km` up to
/// `km_max`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AtKmMax {
    /// `km_max` (mm/s^2).
    pub km: f64,
    /// The boundary layer `phi` (mm/s).
    pub boundary_layer: f64,
    /// Its loop.
    #[serde(flatten)]
    pub figures: LoopFigures,
}

/// What `usm-cli analyze` reports.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Analysis {
    /// The scenario's name.
    pub scenario: String,
    /// The controller analysed.
    pub controller: ControllerKind,
    /// Its sample time `Ts` (s).
    pub ts: f64,
    /// The nominal plant, discretised with a zero-order hold at `Ts`.
    pub plant: AnalysedPlant,
    /// The loop on the nominal plant, with the robust term at `km0` (inside a boundary layer;
    /// off without one).
    #[serde(flatten)]
    pub nominal: LoopFigures,
    /// The same law on the scenario's `[plant]`, when the nominal model differs from it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub actual_plant: Option<ActualPlant>,
    /// The loop at `km = km_max`, when a boundary layer and `km_max` are set.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub at_km_max: Option<AtKmMax>,
    /// What the linear loop leaves out, in words.
    pub assumptions: Vec<String>,
}
