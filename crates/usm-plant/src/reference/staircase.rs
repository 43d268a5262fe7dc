//! A staircase of constant-speed moves with holds: round trips at a list of speeds.

use super::p2p::{MAX_BOUND, PointToPoint};
use super::{RefSample, Reference};
use crate::error::{ConfigError, finite, positive};

/// The most speeds a staircase takes.
pub const MAX_STAIRCASE_SPEEDS: usize = 1000;

/// A staircase of constant-speed moves with holds (`kind = "staircase"`); every field optional.
///
/// For each speed `v_i` of `speeds` in turn, a round trip: a move away from `start` at the
/// constant speed `v_i` for `cruise` seconds, a hold at rest for `hold` seconds, the same move
/// back to `start`, and another hold. Each move starts and ends at rest, its speed changes
/// within the bounds `a_max` and `j_max` (the jerk-limited profile of `kind = "point-to-point"`),
/// so that `x_d`, `x_d'` and `x_d''` are continuous. The position stays within
/// `[start, start + max_i v_i (T_a,i + cruise)]`, `T_a,i` the time to reach `v_i` and stop
/// again (see [`Staircase`]).
///
/// ```toml
/// [reference]
/// kind = "staircase"
/// speeds = [0.02, 0.1, 0.5, 2.0]   # mm/s
/// cruise = 0.2                      # s at each speed
/// hold = 0.05                       # s at rest after each move
/// repeat = true
/// ```
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields, default)
)]
pub struct StaircaseParams {
    /// The speeds of the moves (mm/s), in order, each finite and `> 0` (the direction
    /// alternates by itself: out and back at each speed), 1 to 1000 of them; default
    /// `[0.05, 0.2, 1, 4]`.
    pub speeds: Vec<f64>,
    /// Time each move spends at its constant speed (s), finite and `> 0`; default 0.2.
    pub cruise: f64,
    /// Time at rest after each move (s), finite and `>= 0`; default 0.1.
    pub hold: f64,
    /// Position the staircase starts from and returns to after each round trip (mm), finite;
    /// default 0.
    pub start: f64,
    /// Time the first move begins (s), finite; it holds `start` before; default 0.
    pub t_start: f64,
    /// Acceleration bound of the transitions (mm/s^2), finite and `> 0`; default 100.
    pub a_max: f64,
    /// Jerk bound of the transitions (mm/s^3), finite and `> 0`; default 1e4.
    pub j_max: f64,
    /// Whether the staircase starts over after its last round trip (`true`), or holds `start`
    /// from then on (`false`); default true.
    pub repeat: bool,
    /// Ramp-in duration (s), finite and `>= 0`; default 0 (none).
    pub ramp_in: f64,
}

impl Default for StaircaseParams {
    fn default() -> Self {
        Self {
            speeds: vec![0.05, 0.2, 1.0, 4.0],
            cruise: 0.2,
            hold: 0.1,
            start: 0.0,
            t_start: 0.0,
            a_max: 100.0,
            j_max: 1e4,
            repeat: true,
            ramp_in: 0.0,
        }
    }
}

impl StaircaseParams {
    /// Validates and plans the staircase (without its ramp-in). Errors name the key within the
    /// section, an element of `speeds` by its index from 0 (`speeds[2]`).
    pub fn build(&self) -> Result<Staircase, ConfigError> {
        if self.speeds.is_empty() || self.speeds.len() > MAX_STAIRCASE_SPEEDS {
            return Err(ConfigError::invalid(
                "speeds",
                if self.speeds.is_empty() {
                    "an empty list".to_owned()
                } else {
                    format!("a list of {} speeds", self.speeds.len())
                },
                format!(
                    "a list of 1 to {MAX_STAIRCASE_SPEEDS} speeds (mm/s), such as [0.05, 0.2, 1.0, 4.0]"
                ),
            ));
        }
        let bounded = |param: &str, x: f64, unit: &str| {
            let x = positive(param, x)?;
            if x <= MAX_BOUND {
                Ok(x)
            } else {
                Err(ConfigError::invalid(
                    param,
                    x,
                    format!("a value > 0 and <= {MAX_BOUND:e} ({unit})"),
                ))
            }
        };
        let speeds = self
            .speeds
            .iter()
            .enumerate()
            .map(|(i, &v)| {
                if v.is_finite() && v > 0.0 && v <= MAX_BOUND {
                    Ok(v)
                } else {
                    Err(ConfigError::invalid(
                        format!("speeds[{i}]"),
                        v,
                        format!(
                            "a speed > 0 and <= {MAX_BOUND:e} (mm/s): the direction alternates by \
                             itself, out and back at each speed"
                        ),
                    ))
                }
            })
            .collect::<Result<Vec<f64>, _>>()?;
        let cruise = bounded("cruise", self.cruise, "s")?;
        let hold = finite("hold", self.hold)?;
        if !(0.0..=MAX_BOUND).contains(&hold) {
            return Err(ConfigError::invalid(
                "hold",
                hold,
                format!("a time >= 0 and <= {MAX_BOUND:e} (s)"),
            ));
        }
        let start = finite("start", self.start)?;
        let t_start = finite("t_start", self.t_start)?;
        let a_max = bounded("a_max", self.a_max, "mm/s^2")?;
        let j_max = bounded("j_max", self.j_max, "mm/s^3")?;
        Ok(Staircase::plan(
            &speeds,
            cruise,
            hold,
            start,
            t_start,
            a_max,
            j_max,
            self.repeat,
        ))
    }
}

/// A staircase of jerk-limited round trips (see [`StaircaseParams`]).
///
/// A move at speed `v` with cruise time `T_c` is the 7-segment profile of [`PointToPoint`]
/// over the distance `v (T_a(v) + T_c)`, `T_a(v)` its acceleration phase's duration: for
/// `v J >= A^2`, `T_a = A / J + v / A`; otherwise `T_a = 2 sqrt(v / J)`. Its acceleration and
/// deceleration phases cover `v T_a`, so it cruises at exactly `v` for `T_c`, and lasts
/// `2 T_a + T_c`. One round trip takes `2 (2 T_a + T_c + T_hold)`; the cycle, the sum over the
/// speeds. Before `t_start`, and after the cycle when it does not repeat, `x_d = start` at rest.
#[derive(Debug, Clone, PartialEq)]
pub struct Staircase {
    /// The moves, their times relative to the cycle's start, each followed by a hold.
    moves: Vec<PointToPoint>,
    start: f64,
    t_start: f64,
    period: f64,
    repeat: bool,
}

impl Staircase {
    /// Plans the staircase (values must be valid; use [`StaircaseParams::build`]).
    #[allow(clippy::too_many_arguments)]
    pub fn plan(
        speeds: &[f64],
        cruise: f64,
        hold: f64,
        start: f64,
        t_start: f64,
        a_max: f64,
        j_max: f64,
        repeat: bool,
    ) -> Self {
        let mut moves = Vec::with_capacity(2 * speeds.len());
        let mut t = 0.0;
        for &v in speeds {
            let ta = if v * j_max >= a_max * a_max {
                a_max / j_max + v / a_max
            } else {
                2.0 * (v / j_max).sqrt()
            };
            let distance = v * (ta + cruise);
            for (from, to) in [(start, start + distance), (start + distance, start)] {
                let m = PointToPoint::plan(from, to, t, v, a_max, j_max);
                t = m.t_end() + hold;
                moves.push(m);
            }
        }
        Self {
            moves,
            start,
            t_start,
            period: t,
            repeat,
        }
    }

    /// Duration of one cycle of round trips, holds included (s).
    pub fn period(&self) -> f64 {
        self.period
    }

    /// The time at which each speed's round trip of the first cycle is back at `start` (s,
    /// from t = 0, `t_start` included; the hold after it not), in the order of `speeds`.
    pub fn round_trip_ends(&self) -> impl Iterator<Item = f64> + '_ {
        self.moves
            .iter()
            .skip(1)
            .step_by(2)
            .map(|m| self.t_start + m.t_end())
    }
}

impl Reference for Staircase {
    fn sample(&self, t: f64) -> RefSample {
        let rest = RefSample {
            x: self.start,
            v: 0.0,
            a: 0.0,
        };
        let mut tau = t - self.t_start;
        if tau.is_nan() || tau <= 0.0 {
            return rest;
        }
        if tau >= self.period {
            if !self.repeat {
                return rest;
            }
            tau %= self.period;
        }
        // the last move begun by tau: in it, or in the hold after it (where it holds its target);
        // the moves are in time order, so a binary search finds it among up to 2000
        match self.moves.partition_point(|m| m.t_start() <= tau) {
            0 => rest,
            n => self.moves[n - 1].sample(tau),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params() -> StaircaseParams {
        StaircaseParams {
            speeds: vec![0.5, 3.0],
            cruise: 0.2,
            hold: 0.1,
            start: 1.0,
            t_start: 0.5,
            a_max: 100.0,
            j_max: 1e4,
            repeat: true,
            ramp_in: 0.0,
        }
    }

    /// By hand, with A = 100 mm/s^2, J = 1e4 mm/s^3 (A^2 / J = 1 mm/s): at 0.5 mm/s the
    /// acceleration never reaches A, T_j = sqrt(0.5 / 1e4) s, T_a = 2 T_j = 0.014142 s; at
    /// 3 mm/s, T_a = 0.01 + 0.03 = 0.04 s. A move lasts 2 T_a + 0.2 s, a round trip twice that
    /// plus two holds of 0.1 s.
    #[test]
    fn timing_and_distances_by_hand() {
        let s = params().build().expect("valid");
        let ta1 = 2.0 * (0.5_f64 / 1e4).sqrt();
        let ta2 = 0.04;
        let trip = |ta: f64| 2.0 * (2.0 * ta + 0.2 + 0.1);
        let period = trip(ta1) + trip(ta2);
        assert!((s.period() - period).abs() < 1e-12, "{}", s.period());
        // the first move ends at start + 0.5 (T_a + 0.2) mm, at rest through its hold
        let d1 = 0.5 * (ta1 + 0.2);
        let end1 = 0.5 + 2.0 * ta1 + 0.2;
        for t in [end1 + 1e-9, end1 + 0.05, end1 + 0.1 - 1e-9] {
            let r = s.sample(t);
            assert!((r.x - (1.0 + d1)).abs() < 1e-12, "{t}: {r:?}");
            assert!(r.v.abs() < 1e-9 && r.a.abs() < 1e-5, "{t}: {r:?}");
        }
        // the second speed's outward move: 3 (0.04 + 0.2) = 0.72 mm, at rest after it
        let t2 = 0.5 + trip(ta1) + 2.0 * ta2 + 0.2 + 0.05;
        let r = s.sample(t2);
        assert!((r.x - 1.72).abs() < 1e-12 && r.v == 0.0, "{r:?}");
        // before t_start and at the end of each cycle: start, at rest
        for t in [0.0, 0.5, 0.5 + period - 1e-9, 0.5 + 2.0 * period - 1e-9] {
            let r = s.sample(t);
            assert!((r.x - 1.0).abs() < 1e-12 && r.v.abs() < 1e-9, "{t}: {r:?}");
        }
    }

    /// Each round trip ends 2 (2 T_a + 0.2) + 0.1 s after its start (the hold between its two
    /// moves), the next one starts a hold of 0.1 s later; all from t_start = 0.5 s.
    #[test]
    fn round_trips_end_by_hand() {
        let s = params().build().expect("valid");
        let ta1 = 2.0 * (0.5_f64 / 1e4).sqrt();
        let ta2 = 0.04;
        let end1 = 0.5 + 2.0 * (2.0 * ta1 + 0.2) + 0.1;
        let end2 = end1 + 0.1 + 2.0 * (2.0 * ta2 + 0.2) + 0.1;
        let ends: Vec<f64> = s.round_trip_ends().collect();
        assert_eq!(ends.len(), 2);
        assert!((ends[0] - end1).abs() < 1e-12, "{ends:?}");
        assert!((ends[1] - end2).abs() < 1e-12, "{ends:?}");
    }

    /// The move that holds a time is the last one begun by it, as a scan of every move from
    /// the last finds it, over 1000 speeds and with holds of 0 (moves end to end) too.
    #[test]
    fn the_move_found_is_the_last_begun() {
        for hold in [0.0, 0.01] {
            let s = StaircaseParams {
                speeds: (1..=1000).map(|i| 0.003 * f64::from(i)).collect(),
                hold,
                t_start: 0.0,
                ..params()
            }
            .build()
            .expect("valid");
            for k in 0..20_000 {
                let tau = s.period() * f64::from(k) / 20_000.0 + 1e-7;
                let expected = match s.moves.iter().rev().find(|m| tau >= m.t_start()) {
                    Some(m) => m.sample(tau),
                    None => RefSample {
                        x: s.start,
                        v: 0.0,
                        a: 0.0,
                    },
                };
                assert_eq!(s.sample(tau), expected, "{tau}");
            }
            // every move's start itself
            for m in &s.moves {
                assert_eq!(s.sample(m.t_start()), m.sample(m.t_start()));
            }
        }
    }

    /// During each move's cruise the speed is the one asked for, in the direction of the trip's
    /// leg; and the cycle repeats (or, without `repeat`, holds start).
    #[test]
    fn cruises_at_the_speeds_and_repeats() {
        let s = params().build().expect("valid");
        let ta1 = 2.0 * (0.5_f64 / 1e4).sqrt();
        let ta2 = 0.04;
        let trip1 = 2.0 * (2.0 * ta1 + 0.3);
        // cruise of move k spans [t0 + T_a, t0 + T_a + 0.2]
        let cruises = [
            (0.5 + ta1, 0.5),
            (0.5 + (2.0 * ta1 + 0.3) + ta1, -0.5),
            (0.5 + trip1 + ta2, 3.0),
            (0.5 + trip1 + (2.0 * ta2 + 0.3) + ta2, -3.0),
        ];
        for (begin, v) in cruises {
            for f in [1e-6, 0.25, 0.5, 0.75, 1.0 - 1e-6] {
                for cycle in [0.0, 1.0, 3.0] {
                    let t = begin + 0.2 * f + cycle * s.period();
                    let r = s.sample(t);
                    assert!((r.v - v).abs() < 1e-9, "{t}: {r:?} vs {v}");
                    assert!(r.a.abs() < 1e-6, "{t}: {r:?}");
                }
            }
        }
        let once = StaircaseParams {
            repeat: false,
            ..params()
        }
        .build()
        .expect("valid");
        let r = once.sample(cruises[0].0 + 0.1 + once.period());
        assert_eq!((r.x, r.v, r.a), (1.0, 0.0, 0.0));
    }

    /// x, v and a are continuous across every joint: the change over 2e-9 s around each move's
    /// start and end is within what the bounds allow (|dx| <= 4 mm/s dt, |dv| <= A dt,
    /// |da| <= J dt, with rounding).
    #[test]
    fn continuous_at_the_joints() {
        let s = params().build().expect("valid");
        let mut joints: Vec<f64> = vec![0.5];
        for m in &s.moves {
            joints.push(0.5 + m.t_start());
            joints.push(0.5 + m.t_end());
        }
        joints.push(0.5 + s.period());
        let dt = 1e-9;
        for t in joints {
            let (a, b) = (s.sample(t - dt), s.sample(t + dt));
            assert!((a.x - b.x).abs() <= 3.0 * 2.0 * dt + 1e-12, "x at {t}");
            assert!((a.v - b.v).abs() <= 100.0 * 2.0 * dt + 1e-9, "v at {t}");
            assert!((a.a - b.a).abs() <= 1e4 * 2.0 * dt + 1e-6, "a at {t}");
        }
        // and everywhere within the bounds: |v| <= 3, |a| <= 100
        for k in 0..20_000 {
            let r = s.sample(0.5 + s.period() * k as f64 / 20_000.0);
            assert!(
                r.v.abs() <= 3.0 + 1e-9 && r.a.abs() <= 100.0 + 1e-6,
                "{r:?}"
            );
            assert!((1.0 - 1e-12..=1.72 + 1e-12).contains(&r.x), "{r:?}");
        }
    }

    #[test]
    fn bad_settings_are_named() {
        let err = |p: StaircaseParams| p.build().expect_err("invalid").to_string();
        let e = err(StaircaseParams {
            speeds: vec![0.5, -1.0],
            ..params()
        });
        assert!(e.contains("`speeds[1]`") && e.contains("found -1"), "{e}");
        let e = err(StaircaseParams {
            speeds: vec![0.5, 0.0, f64::NAN],
            ..params()
        });
        assert!(e.contains("`speeds[1]`") && e.contains("found 0"), "{e}");
        let e = err(StaircaseParams {
            speeds: vec![],
            ..params()
        });
        assert!(e.contains("`speeds`") && e.contains("1 to 1000"), "{e}");
        let e = err(StaircaseParams {
            cruise: 0.0,
            ..params()
        });
        assert!(e.contains("`cruise`"), "{e}");
        let e = err(StaircaseParams {
            hold: -0.1,
            ..params()
        });
        assert!(e.contains("`hold`") && e.contains(">= 0"), "{e}");
        let e = err(StaircaseParams {
            j_max: f64::INFINITY,
            ..params()
        });
        assert!(e.contains("`j_max`"), "{e}");
    }
}
