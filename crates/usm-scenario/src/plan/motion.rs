//! The move a reference makes, scored by the run's metrics (docs/design.md §5).

/// A move found in a reference, and the band it is scored with: see [`Move::detect`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Move {
    /// The reference's position at `t = 0` (mm).
    pub start: f64,
    /// The reference's velocity `x_d'` (mm/s) and acceleration `x_d''` (mm/s^2) at `t = 0`.
    pub start_rates: (f64, f64),
    /// The position held at the end (mm).
    pub target: f64,
    /// The settling band (mm), > 0.
    pub band: f64,
}

/// The default settling band: this fraction of the move's length (1 %).
pub const DEFAULT_BAND_FRACTION: f64 = 0.01;

impl Move {
    /// The move a reference makes over a run, from its samples at `t = 0` (`first`: position
    /// mm, velocity mm/s, acceleration mm/s^2) and at the run's last sample (`last`): a move
    /// when the reference ends at rest (`x_d' = x_d'' = 0` exactly, as a point-to-point move or
    /// a CSV reference does after its end) at a position other than its start. A reference still
    /// moving at the end, or back at its start, is no move: `None`. `band` (mm, > 0): the
    /// settling band; `None`: [`DEFAULT_BAND_FRACTION`] of `|target - start|`.
    pub fn detect(first: [f64; 3], last: [f64; 3], band: Option<f64>) -> Option<Self> {
        let [start, v0, a0] = first;
        let [target, v, a] = last;
        let at_rest = v == 0.0 && a == 0.0;
        let distance = (target - start).abs();
        if !(at_rest && distance > 0.0 && distance.is_finite()) {
            return None;
        }
        Some(Self {
            start,
            start_rates: (v0, a0),
            target,
            band: band.unwrap_or(DEFAULT_BAND_FRACTION * distance),
        })
    }
}
