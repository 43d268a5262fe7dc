//! An analysis as text, for people.

use super::result::{Analysis, LoopFigures};
use std::fmt::Write as _;
use usm_scenario::scenario::ControllerKind;

/// A number in the report: 4 significant digits.
fn num(x: f64) -> String {
    if x == 0.0 {
        return "0".to_owned();
    }
    let a = x.abs();
    if (1e-3..1e6).contains(&a) {
        let digits = (3 - a.log10().floor() as i32).max(0) as usize;
        format!("{x:.digits$}")
    } else {
        format!("{x:.3e}")
    }
}

impl Analysis {
    /// The report as text, for a person.
    pub fn to_text(&self) -> String {
        let mut t = String::new();
        let _ = writeln!(
            t,
            "{}: {}, the linear sampled loop at Ts = {} s",
            self.scenario, self.controller, self.ts
        );
        let p = &self.plant;
        let _ = writeln!(
            t,
            "plant: a1 = {} 1/s, a0 = {} 1/s^2, b0 = {} mm/(V s^2), with a zero-order hold",
            p.a1, p.a0, p.b0
        );
        let why = match (p.source.as_str(), self.controller) {
            ("plant", ControllerKind::Pid) => " (the PID has no feedforward model)",
            ("plant", _) => " (controller.ismc-nn.model is unset and defaults to it)",
            _ => "",
        };
        let _ = writeln!(t, "       from {}{why}", p.source);
        for a in &self.assumptions {
            t.push_str(&wrap(&format!("assumed: {a}"), 96, "       "));
        }
        let _ = writeln!(t);
        self.nominal.write_text(&mut t);
        if let Some(actual) = &self.actual_plant {
            let _ = writeln!(t);
            let _ = writeln!(
                t,
                "on the scenario's plant (the controller's model differs from it):\n       \
                 a1 = {} 1/s, a0 = {} 1/s^2, b0 = {} mm/(V s^2)",
                actual.a1, actual.a0, actual.b0
            );
            actual.figures.write_text(&mut t);
        }
        if let Some(at) = &self.at_km_max {
            let _ = writeln!(t);
            let _ = writeln!(
                t,
                "at km = km_max = {} mm/s^2 (km/phi = {} on theta, inside the boundary \
                 layer phi = {} mm/s):",
                at.km,
                num(at.km / at.boundary_layer),
                at.boundary_layer
            );
            at.figures.write_text(&mut t);
        }
        t
    }
}

impl LoopFigures {
    /// The poles, then the margins or why there are none.
    fn write_text(&self, t: &mut String) {
        let outside = self.poles.iter().filter(|p| p.radius() >= 1.0).count();
        if self.stable {
            let _ = writeln!(
                t,
                "closed-loop poles ({}): stable, all inside the unit circle",
                self.poles.len()
            );
        } else {
            let _ = writeln!(
                t,
                "closed-loop poles ({}): UNSTABLE, {outside} on or outside the unit circle \
                 (marked *)",
                self.poles.len()
            );
        }
        let _ = writeln!(
            t,
            "  {:>24}  {:>28}  {:>10}  {:>7}",
            "z", "s = ln(z)/Ts (rad/s)", "wn (rad/s)", "zeta"
        );
        for pole in &self.poles {
            let z = format!(
                "{} {} {}i",
                num(pole.z[0]),
                sign(pole.z[1]),
                num(pole.z[1].abs())
            );
            let (s, wn, zeta) = match (pole.s, pole.wn, pole.zeta) {
                (Some(s), Some(wn), Some(zeta)) => (
                    format!("{} {} {}i", num(s[0]), sign(s[1]), num(s[1].abs())),
                    num(wn),
                    format!("{zeta:.3}"),
                ),
                _ => ("-inf (z = 0)".to_owned(), "-".to_owned(), "-".to_owned()),
            };
            let mark = if pole.radius() >= 1.0 { "*" } else { " " };
            let _ = writeln!(t, "{mark} {z:>24}  {s:>28}  {wn:>10}  {zeta:>7}");
        }
        let _ = writeln!(t);
        if !self.stable {
            let _ = writeln!(
                t,
                "margins and sensitivity peak: not defined, the closed loop is unstable"
            );
            return;
        }
        let _ = writeln!(t, "loop broken at the plant input:");
        match (self.gain_margin_db, self.gain_margin_w) {
            (Some(db), Some(w)) => {
                let _ = writeln!(
                    t,
                    "  gain margin            {} dB at {} rad/s (the gain may grow {}-fold)",
                    num(db),
                    num(w),
                    num(10f64.powf(db / 20.0))
                );
            }
            _ => {
                let _ = writeln!(
                    t,
                    "  gain margin            inf (no gain increase makes the loop unstable)"
                );
            }
        }
        if let (Some(db), Some(w)) = (self.gain_reduction_margin_db, self.gain_reduction_margin_w) {
            let _ = writeln!(
                t,
                "  gain reduction margin  {} dB at {} rad/s (unstable below {} times the gain)",
                num(db),
                num(w),
                num(10f64.powf(db / 20.0))
            );
        }
        match (self.phase_margin_deg, self.phase_margin_w) {
            (Some(pm), Some(w)) => {
                let _ = writeln!(
                    t,
                    "  phase margin           {} deg at {} rad/s",
                    num(pm),
                    num(w)
                );
            }
            _ => {
                let _ = writeln!(t, "  phase margin           inf (|L| never crosses 1)");
            }
        }
        if let (Some(ms), Some(w)) = (self.sensitivity_peak, self.sensitivity_peak_w) {
            let _ = writeln!(
                t,
                "  sensitivity peak Ms    {} at {} rad/s (max |1/(1+L)|)",
                num(ms),
                num(w)
            );
        }
    }
}

/// `text` wrapped at `width` columns, the lines after the first indented by `indent`.
fn wrap(text: &str, width: usize, indent: &str) -> String {
    let mut out = String::new();
    let mut line = String::new();
    for word in text.split_whitespace() {
        if !line.is_empty() && line.len() + 1 + word.len() > width {
            out.push_str(&line);
            out.push('\n');
            line = indent.to_owned();
        } else if !line.is_empty() && line != indent {
            line.push(' ');
        }
        line.push_str(word);
    }
    out.push_str(&line);
    out.push('\n');
    out
}

pub(super) fn sign(x: f64) -> char {
    if x < 0.0 { '-' } else { '+' }
}
