//! The distributions a sweep draws a setting from, and the generator that draws them.
//!
//! A distribution is written as `uniform(a, b)`, `normal(mean, std)`, `log-uniform(a, b)`
//! (`0 < a <= b`) or a list `[v1, v2, ...]`, in the unit of the setting it varies. Bounds
//! written with `%` are relative to the scenario's own value `v0` of that setting: a draw `x`
//! stands for `v0 * (1 + x / 100)`, so `uniform(-20%, +20%)` is +/-20 % of the scenario's value
//! and `[-10%, 0%, 10%]` three values around it. A distribution is either wholly relative or
//! not at all; `log-uniform` takes absolute bounds only.
//!
//! The generator is SplitMix64 (Steele, Lea and Flood, 2014), written out here so that a seed
//! gives the same draws on every platform and with every version of every dependency: uniform
//! draws take the top 53 bits of a 64-bit output, normal draws use the Box-Muller transform.

use std::fmt;

/// SplitMix64's golden-ratio increment.
const GOLDEN: u64 = 0x9E37_79B9_7F4A_7C15;

/// SplitMix64's output function: a bijective mix of 64 bits.
fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A SplitMix64 stream: a 64-bit state advanced by a constant, each output a mix of it.
#[derive(Clone, Debug)]
pub struct SplitMix64 {
    state: u64,
}

impl SplitMix64 {
    /// The stream for sample `sample`'s value of the `key`-th varied setting under `seed`: it
    /// depends on these three numbers only (not on threads, shards or the other settings).
    pub fn for_draw(seed: u64, sample: u64, key: u64) -> Self {
        let state = mix64(mix64(mix64(seed) ^ sample.wrapping_add(GOLDEN)) ^ key);
        Self { state }
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(GOLDEN);
        mix64(self.state)
    }

    /// A uniform draw from `[0, 1)`, a multiple of 2^-53.
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// A standard normal draw (Box-Muller, the cosine branch).
    pub fn normal(&mut self) -> f64 {
        // (0, 1]: the logarithm is finite
        let u1 = ((self.next_u64() >> 11) + 1) as f64 * (1.0 / (1u64 << 53) as f64);
        let u2 = self.unit();
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }
}

/// What a sample's draw stands for: a number, or one of a list's items as written.
#[derive(Clone, Debug, PartialEq)]
pub enum Draw {
    /// A number: absolute, or (for a relative distribution) the offset in percent.
    Number(f64),
    /// A list's item, by its position.
    Item(usize),
}

/// A distribution of one setting's values.
#[derive(Clone, Debug, PartialEq)]
pub enum Dist {
    /// Uniform on `[a, b)`.
    Uniform {
        /// Lower bound, in the setting's unit (or percent, when relative).
        a: f64,
        /// Upper bound.
        b: f64,
        /// Whether the bounds are percentages of the scenario's value.
        relative: bool,
    },
    /// Normal with mean `mean` and standard deviation `std` >= 0.
    Normal {
        /// Mean, in the setting's unit (or percent, when relative).
        mean: f64,
        /// Standard deviation, in the same unit.
        std: f64,
        /// Whether the parameters are percentages of the scenario's value.
        relative: bool,
    },
    /// Log-uniform on `[a, b)`, `0 < a <= b`: `ln x` uniform on `[ln a, ln b)`.
    LogUniform {
        /// Lower bound, in the setting's unit, > 0.
        a: f64,
        /// Upper bound, >= a.
        b: f64,
    },
    /// One of the items, each equally likely (enumerated in a grid).
    List(Vec<Item>),
}

/// A list's item: a TOML value as written (`0.5`, `3`, `"sine"`), or a percentage.
#[derive(Clone, Debug, PartialEq)]
pub enum Item {
    /// A value, as TOML text (re-written by the TOML writer: `1.0`, `"sine"`).
    Value(String),
    /// An offset in percent of the scenario's value.
    Percent(f64),
}

/// What a distribution's text must look like, for errors.
pub const EXPECTED: &str = "expected uniform(a, b), normal(mean, std), log-uniform(a, b) or a \
    list [v1, v2, ...]; bounds written with % are relative to the scenario's value, as in \
    uniform(-20%, +20%)";

/// A number or a percentage (`-20%`, `+20 %`), and whether it was the latter.
fn number(text: &str) -> Result<(f64, bool), String> {
    let text = text.trim();
    let (body, percent) = match text.strip_suffix('%') {
        Some(body) => (body.trim(), true),
        None => (text, false),
    };
    match body.parse::<f64>() {
        Ok(x) if x.is_finite() => Ok((x, percent)),
        _ => Err(format!("`{text}` is not a finite number")),
    }
}

impl std::str::FromStr for Dist {
    type Err = String;

    fn from_str(text: &str) -> Result<Self, String> {
        let text = text.trim();
        if let Some(inner) = text.strip_prefix('[') {
            let inner = inner
                .strip_suffix(']')
                .ok_or_else(|| format!("the list `{text}` has no closing `]`; {EXPECTED}"))?;
            return list(inner, text);
        }
        let (name, args) = text
            .split_once('(')
            .and_then(|(name, rest)| Some((name.trim(), rest.trim().strip_suffix(')')?)))
            .ok_or_else(|| format!("`{text}` is not a distribution; {EXPECTED}"))?;
        let args: Vec<&str> = if args.is_empty() {
            Vec::new()
        } else {
            args.split(',').collect()
        };
        let [first, second] = args[..] else {
            return Err(format!(
                "`{text}`: {name}() takes two numbers, found {}; {EXPECTED}",
                match args.len() {
                    0 => "none".to_owned(),
                    n => n.to_string(),
                }
            ));
        };
        let (a, a_rel) = number(first).map_err(|e| format!("`{text}`: {e}"))?;
        let (b, b_rel) = number(second).map_err(|e| format!("`{text}`: {e}"))?;
        if a_rel != b_rel {
            return Err(format!(
                "`{text}`: give both numbers in % (relative to the scenario's value) or neither"
            ));
        }
        let relative = a_rel;
        match name {
            "uniform" if a <= b => Ok(Dist::Uniform { a, b, relative }),
            "uniform" => Err(format!(
                "`{text}`: the lower bound {a} is above the upper bound {b}; expected \
                 uniform(a, b) with a <= b"
            )),
            "normal" if b >= 0.0 => Ok(Dist::Normal {
                mean: a,
                std: b,
                relative,
            }),
            "normal" => Err(format!(
                "`{text}`: the standard deviation {b} is negative; expected normal(mean, std) \
                 with std >= 0"
            )),
            "log-uniform" if relative => Err(format!(
                "`{text}`: log-uniform takes absolute bounds, not percentages; expected \
                 log-uniform(a, b) with 0 < a <= b in the setting's unit"
            )),
            "log-uniform" if 0.0 < a && a <= b => Ok(Dist::LogUniform { a, b }),
            "log-uniform" => Err(format!(
                "`{text}`: expected log-uniform(a, b) with 0 < a <= b, found a = {a}, b = {b}"
            )),
            other => Err(format!(
                "`{text}`: unknown distribution `{other}`; {EXPECTED}"
            )),
        }
    }
}

/// A list's items (the text between the brackets).
fn list(inner: &str, text: &str) -> Result<Dist, String> {
    if inner.trim().is_empty() {
        return Err(format!(
            "the list `{text}` is empty: give at least one value"
        ));
    }
    if inner.contains('%') {
        let items = inner
            .split(',')
            .map(|item| match number(item) {
                Ok((x, true)) => Ok(Item::Percent(x)),
                Ok((_, false)) => Err(format!(
                    "`{text}`: give every item in % (relative to the scenario's value) or none"
                )),
                Err(e) => Err(format!("`{text}`: {e}")),
            })
            .collect::<Result<Vec<_>, _>>()?;
        return Ok(Dist::List(items));
    }
    let parsed = toml::from_str::<toml::Table>(&format!("v = [{inner}]"))
        .ok()
        .and_then(|mut t| t.remove("v"));
    let Some(toml::Value::Array(values)) = parsed else {
        return Err(format!(
            "the list `{text}` is not a list of values (numbers, \"quoted text\", true or \
             false, separated by commas); {EXPECTED}"
        ));
    };
    if values.is_empty() {
        return Err(format!(
            "the list `{text}` is empty: give at least one value"
        ));
    }
    Ok(Dist::List(
        values.iter().map(|v| Item::Value(v.to_string())).collect(),
    ))
}

impl Dist {
    /// Whether the values are relative to the scenario's value of the setting.
    pub fn is_relative(&self) -> bool {
        match self {
            Dist::Uniform { relative, .. } | Dist::Normal { relative, .. } => *relative,
            Dist::LogUniform { .. } => false,
            Dist::List(items) => items.iter().any(|i| matches!(i, Item::Percent(_))),
        }
    }

    /// The number of a list's items; none for a continuous distribution.
    pub fn list_len(&self) -> Option<usize> {
        match self {
            Dist::List(items) => Some(items.len()),
            _ => None,
        }
    }

    /// A draw from `rng`.
    pub fn draw(&self, rng: &mut SplitMix64) -> Draw {
        match *self {
            Dist::Uniform { a, b, .. } => {
                let u = rng.unit();
                // b - a overflows for bounds near +-f64::MAX (uniform(-1e308, 1e308)): then the
                // weighted mean, which cannot (the usual form elsewhere, for the same draws)
                let width = b - a;
                Draw::Number(if width.is_finite() {
                    a + width * u
                } else {
                    a * (1.0 - u) + b * u
                })
            }
            Dist::Normal { mean, std, .. } => Draw::Number(mean + std * rng.normal()),
            Dist::LogUniform { a, b } => {
                let (la, lb) = (a.ln(), b.ln());
                // exp(ln a) may differ from a in the last bit: keep within the bounds
                Draw::Number((la + (lb - la) * rng.unit()).exp().clamp(a, b))
            }
            Dist::List(ref items) => {
                let n = items.len();
                Draw::Item(((rng.unit() * n as f64) as usize).min(n - 1))
            }
        }
    }

    /// The `--set` value text of a draw; `base` is the scenario's value, for a relative
    /// distribution. Numbers are written so that they read back exactly (`{:?}` of an `f64`).
    pub fn value_text(&self, draw: &Draw, base: Option<f64>) -> String {
        let relative = |x: f64| match base {
            Some(v0) => v0 * (1.0 + x / 100.0),
            None => f64::NAN,
        };
        match (self, draw) {
            (Dist::List(items), Draw::Item(i)) => match &items[*i] {
                Item::Value(text) => text.clone(),
                Item::Percent(x) => format!("{:?}", relative(*x)),
            },
            (_, Draw::Number(x)) if self.is_relative() => format!("{:?}", relative(*x)),
            (_, Draw::Number(x)) => format!("{x:?}"),
            (_, Draw::Item(i)) => format!("{i}"),
        }
    }
}

/// A number as the distribution's text writes it, with `%` when relative.
fn written(x: f64, relative: bool) -> String {
    if relative {
        format!("{x:?}%")
    } else {
        format!("{x:?}")
    }
}

impl fmt::Display for Dist {
    /// The canonical text, which reads back to the same distribution: what the sweep's
    /// identity and its CSV's header record.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Dist::Uniform { a, b, relative } => write!(
                f,
                "uniform({}, {})",
                written(*a, *relative),
                written(*b, *relative)
            ),
            Dist::Normal {
                mean,
                std,
                relative,
            } => write!(
                f,
                "normal({}, {})",
                written(*mean, *relative),
                written(*std, *relative)
            ),
            Dist::LogUniform { a, b } => write!(f, "log-uniform({a:?}, {b:?})"),
            Dist::List(items) => {
                let items: Vec<String> = items
                    .iter()
                    .map(|i| match i {
                        Item::Value(text) => text.clone(),
                        Item::Percent(x) => written(*x, true),
                    })
                    .collect();
                write!(f, "[{}]", items.join(", "))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dist(text: &str) -> Dist {
        text.parse().unwrap_or_else(|e| panic!("{text}: {e}"))
    }

    fn numbers(d: &Dist, n: u64) -> Vec<f64> {
        (0..n)
            .map(|i| match d.draw(&mut SplitMix64::for_draw(7, i, 0)) {
                Draw::Number(x) => x,
                Draw::Item(_) => panic!("a number"),
            })
            .collect()
    }

    fn mean_std(xs: &[f64]) -> (f64, f64) {
        let n = xs.len() as f64;
        let mean = xs.iter().sum::<f64>() / n;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
        (mean, var.sqrt())
    }

    /// SplitMix64's published first outputs for the state 0 (the reference implementation's
    /// `next()` from x = 0), so the generator is the one named.
    #[test]
    fn splitmix64_matches_its_reference_outputs() {
        let mut rng = SplitMix64 { state: 0 };
        assert_eq!(rng.next_u64(), 0xE220_A839_7B1D_CDAF);
        assert_eq!(rng.next_u64(), 0x6E78_9E6A_A1B9_65F4);
        assert_eq!(rng.next_u64(), 0x06C4_5D18_8009_454F);
    }

    /// Uniform draws stay within their bounds and their mean is within 4 standard errors of
    /// (a + b) / 2, their standard deviation within 3 % of (b - a) / sqrt(12).
    #[test]
    fn uniform_draws_are_within_bounds_with_the_right_moments() {
        let xs = numbers(&dist("uniform(4000, 6000)"), 20_000);
        assert!(xs.iter().all(|x| (4000.0..6000.0).contains(x)));
        let (mean, std) = mean_std(&xs);
        let sd = 2000.0 / 12f64.sqrt();
        assert!(
            (mean - 5000.0).abs() < 4.0 * sd / (20_000f64).sqrt(),
            "{mean}"
        );
        assert!((std / sd - 1.0).abs() < 0.03, "{std}");
    }

    /// Normal draws: mean within 4 standard errors, standard deviation within 3 %, and about
    /// 68.3 % of them within one standard deviation (binomial: +/-1.5 %).
    #[test]
    fn normal_draws_have_the_right_moments() {
        let xs = numbers(&dist("normal(250, 50)"), 20_000);
        let (mean, std) = mean_std(&xs);
        assert!(
            (mean - 250.0).abs() < 4.0 * 50.0 / (20_000f64).sqrt(),
            "{mean}"
        );
        assert!((std / 50.0 - 1.0).abs() < 0.03, "{std}");
        let inside = xs.iter().filter(|x| (**x - 250.0).abs() < 50.0).count() as f64;
        assert!((inside / 20_000.0 - 0.6827).abs() < 0.015, "{inside}");
    }

    /// Log-uniform draws: within the bounds, and their logarithm uniform: its mean is that of
    /// ln a .. ln b, and each decade of 1 .. 1000 holds a third of them.
    #[test]
    fn log_uniform_draws_have_a_uniform_logarithm() {
        let xs = numbers(&dist("log-uniform(1, 1000)"), 30_000);
        assert!(xs.iter().all(|x| (1.0..=1000.0).contains(x)));
        let logs: Vec<f64> = xs.iter().map(|x| x.log10()).collect();
        let (mean, _) = mean_std(&logs);
        assert!((mean - 1.5).abs() < 4.0 * (3.0 / 12f64.sqrt()) / (30_000f64).sqrt());
        for decade in 0..3 {
            let share = logs.iter().filter(|l| l.floor() as i32 == decade).count() as f64;
            assert!(
                (share / 30_000.0 - 1.0 / 3.0).abs() < 0.015,
                "{decade}: {share}"
            );
        }
    }

    /// A list's items are each drawn about equally often.
    #[test]
    fn list_items_are_drawn_equally_often() {
        let d = dist("[1, 2.5, \"sine\", 4]");
        let mut counts = [0u32; 4];
        for i in 0..8000 {
            match d.draw(&mut SplitMix64::for_draw(3, i, 2)) {
                Draw::Item(k) => counts[k] += 1,
                Draw::Number(_) => panic!("an item"),
            }
        }
        // binomial sd sqrt(8000 * 0.25 * 0.75) = 39
        assert!(
            counts.iter().all(|&c| (c as i32 - 2000).abs() < 160),
            "{counts:?}"
        );
        assert_eq!(d.value_text(&Draw::Item(2), None), "\"sine\"");
        assert_eq!(d.value_text(&Draw::Item(1), None), "2.5");
    }

    /// Relative bounds scale the scenario's value: -20 % of 5000 is 4000, and a list of
    /// percentages gives the values around it.
    #[test]
    fn percentages_are_relative_to_the_scenario_value() {
        let d = dist("uniform(-20%, +20%)");
        assert!(d.is_relative());
        assert_eq!(d.value_text(&Draw::Number(-20.0), Some(5000.0)), "4000.0");
        let xs: Vec<f64> = (0..1000)
            .map(|i| {
                let draw = d.draw(&mut SplitMix64::for_draw(1, i, 0));
                d.value_text(&draw, Some(5000.0)).parse().expect("a number")
            })
            .collect();
        assert!(xs.iter().all(|x| (4000.0..=6000.0).contains(x)), "{xs:?}");
        let l = dist("[-10%, 0%, 10 %]");
        assert_eq!(
            l.value_text(&Draw::Item(2), Some(200.0)),
            "220.00000000000003"
        );
        assert_eq!(l.value_text(&Draw::Item(1), Some(200.0)), "200.0");
        assert_eq!(l.to_string(), "[-10.0%, 0.0%, 10.0%]");
    }

    /// Each bad text is refused saying what is wrong.
    #[test]
    fn bad_distributions_are_refused_with_a_reason() {
        for (text, says) in [
            ("uniform(6000, 4000)", "above the upper bound"),
            ("normal(1, -1)", "negative"),
            ("log-uniform(0, 10)", "0 < a <= b"),
            ("log-uniform(-10%, 10%)", "absolute bounds"),
            ("uniform(1)", "takes two numbers"),
            ("uniform(1, x)", "`x` is not a finite number"),
            ("gauss(1, 2)", "unknown distribution `gauss`"),
            ("uniform(-20%, 20)", "in % "),
            ("[]", "empty"),
            ("[1, 2", "no closing"),
            ("[1, 2%]", "every item in %"),
            ("5000", "not a distribution"),
        ] {
            let err = text.parse::<Dist>().expect_err(text);
            assert!(err.contains(says), "{text}: {err}");
        }
    }

    /// The canonical text reads back to the same distribution.
    #[test]
    fn the_canonical_text_reads_back() {
        for text in [
            "uniform(1, 2)",
            "normal(-5%, 10%)",
            "log-uniform(1e-3, 10)",
            "[1, \"a\", true]",
            "[-20%, 20%]",
        ] {
            let d = dist(text);
            assert_eq!(dist(&d.to_string()), d, "{text} -> {d}");
        }
    }

    /// Bounds near +-f64::MAX, whose width overflows: every draw finite and within them, and
    /// about as many below 0 as above (a uniform on the symmetric range).
    #[test]
    fn uniform_draws_stay_finite_at_the_largest_bounds() {
        let xs = numbers(&dist("uniform(-1e308, 1e308)"), 2000);
        assert!(
            xs.iter().all(|x| x.is_finite() && x.abs() <= 1e308),
            "{xs:?}"
        );
        let below = xs.iter().filter(|x| **x < 0.0).count();
        assert!((900..1100).contains(&below), "{below} of 2000 below 0");
        let edge = numbers(
            &dist("uniform(-1.7976931348623157e308, 1.7976931348623157e308)"),
            100,
        );
        assert!(edge.iter().all(|x| x.is_finite()));
    }
}
