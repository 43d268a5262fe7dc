//! When a run counts as diverged: [`DivergenceBounds`].

use usm_plant::{Reference, Trajectory};

/// The bounds beyond which a run counts as diverged (docs/design.md §5): the plant's state must
/// stay finite with
///
/// ```text
/// |x| <= 1e6 (1 mm   + max |x_d| + |x0|)
/// |x'| <= 1e6 (1 mm/s + max |x_d'| + |v0|)
/// ```
///
/// the peaks taken over the run at 100 001 evenly spaced times. A loop that tracks
/// its reference stays orders of magnitude inside; one that does not grows without bound (an
/// unstable sample time or gain) and would otherwise overflow the metrics to `inf`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DivergenceBounds {
    /// Bound on `|x|` (mm).
    pub x: f64,
    /// Bound on `|x'|` (mm/s).
    pub v: f64,
}

/// How many times the reference's peak a state may reach before the run counts as diverged.
pub const DIVERGENCE_FACTOR: f64 = 1e6;

impl DivergenceBounds {
    /// The bounds for `reference` over `duration` (s), from the initial state `x0` (mm),
    /// `v0` (mm/s).
    pub fn new(reference: &Trajectory, duration: f64, x0: f64, v0: f64) -> Self {
        // Independent of the sample time, so that every controller of a scenario has the same
        // bounds.
        let points = 100_000_u64;
        let (mut x_peak, mut v_peak) = (0.0_f64, 0.0_f64);
        for i in 0..=points {
            let r = reference.sample(duration * i as f64 / points as f64);
            // f64::max ignores a NaN sample of the reference
            x_peak = x_peak.max(r.x.abs());
            v_peak = v_peak.max(r.v.abs());
        }
        Self {
            x: DIVERGENCE_FACTOR * (1.0 + x_peak + x0.abs()),
            v: DIVERGENCE_FACTOR * (1.0 + v_peak + v0.abs()),
        }
    }

    /// Which part of the state `(x, v)` is out of bounds, if any: its name, value and unit,
    /// and the bound.
    pub fn check(&self, x: f64, v: f64) -> Option<(&'static str, f64, &'static str, f64)> {
        // A NaN is out of bounds: it is not <= anything.
        let inside = |value: f64, bound: f64| value.abs() <= bound;
        if !inside(x, self.x) {
            Some(("position x", x, "mm", self.x))
        } else if !inside(v, self.v) {
            Some(("velocity x'", v, "mm/s", self.v))
        } else {
            None
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    /// The default reference x_d = sin(2 pi t) mm has peaks 1 mm and 2 pi mm/s; from x0 = 0.5 mm,
    /// v0 = -1 mm/s the bounds are 1e6 (1 + 1 + 0.5) mm and 1e6 (1 + 2 pi + 1) mm/s. A NaN or an
    /// infinite state is out of them, a state just inside is not.
    #[test]
    fn divergence_bounds_of_the_default_sine() {
        let reference = usm_plant::ReferenceConfig::default()
            .build_with_base(Path::new("."))
            .expect("the default reference");
        let b = DivergenceBounds::new(&reference, 5.0, 0.5, -1.0);
        assert!((b.x - 2.5e6).abs() < 1e-3, "{b:?}");
        let v = 1e6 * (2.0 + 2.0 * std::f64::consts::PI);
        // 100 000 points over 5 periods hit the sine's peak speed (at t = k / 2) exactly.
        assert!((b.v - v).abs() < 1e-3, "{b:?}");
        assert_eq!(b.check(2.4e6, -v * 0.999), None);
        assert_eq!(b.check(-2.6e6, 0.0).map(|c| c.0), Some("position x"));
        assert_eq!(b.check(f64::NAN, 0.0).map(|c| c.0), Some("position x"));
        assert_eq!(
            b.check(0.0, f64::NEG_INFINITY).map(|c| c.0),
            Some("velocity x'")
        );
        assert_eq!(b.check(0.0, f64::NAN).map(|c| c.0), Some("velocity x'"));
    }
}
