//! A point-to-point move with bounded velocity, acceleration and jerk (7-segment S-curve).

use super::{RefSample, Reference};
use crate::error::{ConfigError, finite, positive};

/// A jerk-limited point-to-point move (`kind = "point-to-point"`); every field optional.
///
/// ```toml
/// [reference]
/// kind = "point-to-point"
/// start = 0.0
/// target = 1.0
/// t_start = 0.1
/// v_max = 5.0
/// a_max = 100.0
/// j_max = 10000.0
/// ```
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields, default)
)]
pub struct PointToPointParams {
    /// Start position (mm), finite; default 0.
    pub start: f64,
    /// Target position (mm), finite; default 1.
    pub target: f64,
    /// Time the move begins (s), finite; it holds `start` before; default 0.
    pub t_start: f64,
    /// Velocity bound (mm/s), finite and `> 0`; default 5.
    pub v_max: f64,
    /// Acceleration bound (mm/s^2), finite and `> 0`; default 100.
    pub a_max: f64,
    /// Jerk bound (mm/s^3), finite and `> 0`; default 1e4.
    pub j_max: f64,
    /// Ramp-in duration (s), finite and `>= 0`; default 0 (none).
    pub ramp_in: f64,
}

impl Default for PointToPointParams {
    fn default() -> Self {
        Self {
            start: 0.0,
            target: 1.0,
            t_start: 0.0,
            v_max: 5.0,
            a_max: 100.0,
            j_max: 1e4,
            ramp_in: 0.0,
        }
    }
}

impl PointToPointParams {
    /// Validates and plans the move.
    pub fn build(&self) -> Result<PointToPoint, ConfigError> {
        let start = finite("start", self.start)?;
        let target = finite("target", self.target)?;
        let t_start = finite("t_start", self.t_start)?;
        // The plan squares and multiplies these bounds: keep them where that cannot overflow.
        let bounded = |param: &str, x: f64| {
            let x = positive(param, x)?;
            if x <= MAX_BOUND {
                Ok(x)
            } else {
                Err(ConfigError::invalid(
                    param,
                    x,
                    format!("a bound <= {MAX_BOUND:e} (mm, s units)"),
                ))
            }
        };
        let v_max = bounded("v_max", self.v_max)?;
        let a_max = bounded("a_max", self.a_max)?;
        let j_max = bounded("j_max", self.j_max)?;
        Ok(PointToPoint::plan(
            start, target, t_start, v_max, a_max, j_max,
        ))
    }
}

/// The largest velocity, acceleration or jerk bound a move accepts (mm/s, mm/s^2, mm/s^3).
pub const MAX_BOUND: f64 = 1e12;

/// One polynomial piece: constant jerk from the state at its start.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Segment {
    t0: f64,
    x0: f64,
    v0: f64,
    a0: f64,
    jerk: f64,
}

/// A time-optimal 7-segment jerk-limited profile: jerk `+J, 0, -J, 0, -J, 0, +J` over
/// `T_j, T_a - 2 T_j, T_j, T_c, T_j, T_a - 2 T_j, T_j`.
///
/// For a peak speed `V_p`: if `V_p J >= A^2`, `T_j = A / J` and `T_a = T_j + V_p / A`;
/// otherwise the acceleration never reaches `A`: `T_j = sqrt(V_p / J)`, `T_a = 2 T_j`. The
/// acceleration and deceleration phases together cover `V_p T_a`. If `v_max T_a(v_max)` fits in
/// the distance `L`, `V_p = v_max` and the cruise lasts `T_c = L / v_max - T_a`; otherwise
/// `V_p < v_max` solves `V_p T_a(V_p) = L` (bisection) with no cruise. Within a piece
/// `a = a0 + J tau`, `v = v0 + a0 tau + J tau^2 / 2`, `x = x0 + v0 tau + a0 tau^2/2 + J tau^3/6`
/// (exact); it holds `start` before `t_start` and `target` after the end.
#[derive(Debug, Clone, PartialEq)]
pub struct PointToPoint {
    segments: [Segment; 7],
    t_start: f64,
    t_end: f64,
    start: f64,
    target: f64,
    peak_speed: f64,
}

impl PointToPoint {
    /// Plans the move (bounds must be finite and `> 0`; use [`PointToPointParams::build`]).
    pub fn plan(start: f64, target: f64, t_start: f64, v_max: f64, a_max: f64, j_max: f64) -> Self {
        let dist = (target - start).abs();
        let dir = if target >= start { 1.0 } else { -1.0 };
        // (T_j, T_a) for a peak speed vp
        let phase = |vp: f64| -> (f64, f64) {
            if vp * j_max >= a_max * a_max {
                let tj = a_max / j_max;
                (tj, tj + vp / a_max)
            } else {
                let tj = (vp / j_max).sqrt();
                (tj, 2.0 * tj)
            }
        };
        let (vp, tc) = {
            let (_, ta) = phase(v_max);
            if v_max * ta <= dist {
                (v_max, dist / v_max - ta)
            } else {
                // bisection on vp in (0, v_max): vp T_a(vp) is increasing
                let (mut lo, mut hi) = (0.0, v_max);
                for _ in 0..200 {
                    let mid = 0.5 * (lo + hi);
                    if mid * phase(mid).1 < dist {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                (0.5 * (lo + hi), 0.0)
            }
        };
        let (tj, ta) = phase(vp);
        let tca = (ta - 2.0 * tj).max(0.0);
        let j = dir * j_max;
        let plan = [
            (j, tj),
            (0.0, tca),
            (-j, tj),
            (0.0, tc),
            (-j, tj),
            (0.0, tca),
            (j, tj),
        ];
        let mut segments = [Segment {
            t0: t_start,
            x0: start,
            v0: 0.0,
            a0: 0.0,
            jerk: 0.0,
        }; 7];
        let (mut t, mut x, mut v, mut a) = (t_start, start, 0.0, 0.0);
        for (seg, &(jerk, dur)) in segments.iter_mut().zip(plan.iter()) {
            *seg = Segment {
                t0: t,
                x0: x,
                v0: v,
                a0: a,
                jerk,
            };
            let (nx, nv, na) = eval(seg, dur);
            (x, v, a) = (nx, nv, na);
            t += dur;
        }
        Self {
            segments,
            t_start,
            t_end: t,
            start,
            target,
            peak_speed: vp,
        }
    }

    /// Time the move begins (s).
    pub fn t_start(&self) -> f64 {
        self.t_start
    }

    /// Time the move ends (s).
    pub fn t_end(&self) -> f64 {
        self.t_end
    }

    /// The peak speed reached (mm/s), `<= v_max`.
    pub fn peak_speed(&self) -> f64 {
        self.peak_speed
    }
}

/// State `(x, v, a)` after `tau` seconds into a segment.
fn eval(s: &Segment, tau: f64) -> (f64, f64, f64) {
    // a = a0 + J tau; v = v0 + a0 tau + J tau^2/2; x = x0 + v0 tau + a0 tau^2/2 + J tau^3/6
    let a = s.a0 + s.jerk * tau;
    let v = s.v0 + tau * (s.a0 + 0.5 * s.jerk * tau);
    let x = s.x0 + tau * (s.v0 + tau * (0.5 * s.a0 + s.jerk * tau / 6.0));
    (x, v, a)
}

impl Reference for PointToPoint {
    fn sample(&self, t: f64) -> RefSample {
        if t <= self.t_start {
            return RefSample {
                x: self.start,
                v: 0.0,
                a: 0.0,
            };
        }
        if t >= self.t_end {
            return RefSample {
                x: self.target,
                v: 0.0,
                a: 0.0,
            };
        }
        let seg = self
            .segments
            .iter()
            .rev()
            .find(|s| t >= s.t0)
            .unwrap_or(&self.segments[0]);
        let (x, v, a) = eval(seg, t - seg.t0);
        RefSample { x, v, a }
    }
}
