//! Presets of the controllers' settings: `preset = "paper"` in `[controller.ismc-nn]` or
//! `[controller.pid]` fills the gains of the paper's scenario, and any key the section gives
//! itself wins over the preset's.
//!
//! A preset is resolved while the file is read: the scenario that results (the one `check`
//! prints and a trace stores) holds every value and no `preset` key, so it re-runs identically
//! without it. Without a preset, every required gain that is absent is named in one error.

use std::fmt;
use std::marker::PhantomData;

use ismc_nn::{CompositeConfig, IsmcNnConfig, NominalModel, PidConfig};
use serde::de::value::{MapAccessDeserializer, SeqDeserializer};
use serde::de::{self, DeserializeSeed, Deserializer, IntoDeserializer, MapAccess, Visitor};
use usm_plant::serde_table::TableOnly;
use usm_plant::serde_tagged::missing_keys_message;

/// A value a preset fills in.
#[derive(Clone, Debug, PartialEq)]
pub enum PresetValue {
    /// A number.
    Number(f64),
    /// A list of numbers (a per-node vector).
    Numbers(Vec<f64>),
}

/// The key that names a preset.
pub const PRESET_KEY: &str = "preset";

pub use crate::composite_section::COMPOSITE_KEY;

/// The presets' names: `"paper"`, the settings of the paper's scenario.
pub const PRESET_NAMES: &[&str] = &["paper"];

/// The keys `[controller.ismc-nn]` must give, itself or through its preset.
pub const ISMC_NN_REQUIRED: &[&str] = &["k1", "k2", "xi1", "xi2", "l", "gamma"];

/// The keys `[controller.pid]` must give, itself or through its preset: its three gains and
/// the derivative's set-point weight, none of which defaults to 0.
pub const PID_REQUIRED: &[&str] = &["kp", "ki", "kd", "derivative_setpoint_weight"];

/// The pole (rad/s, as `s = -p`) of the `"paper"` PID: the triple pole of
/// `configs/paper-pid.toml`, about the bandwidth of the paper's ISMC loop (xi1, xi2 = 800,
/// 700 1/s).
pub const PAPER_PID_POLE: f64 = 500.0;

/// `preset = "paper"` in `[controller.ismc-nn]`: the gains of section IV-B, from
/// [`IsmcNnConfig::paper`]: `ts = 1e-4` s, `k1 = 10`, `k2 = 2000` 1/s of eq. (8),
/// `xi1 = 800` 1/s of eq. (12), `xi2 = 700` 1/s of eq. (22), `L = diag(100, 200, 200)` of
/// eq. (20) and `gamma = 0.1` of eq. (21). `W(0)`, `km(0)` and the practical extensions keep
/// their defaults, which are the paper's; the model keeps its default, the plant's own.
pub fn paper_ismc_nn() -> Vec<(&'static str, PresetValue)> {
    let p = IsmcNnConfig::<f64, 3>::paper();
    vec![
        ("ts", PresetValue::Number(p.ts)),
        ("k1", PresetValue::Number(p.k1)),
        ("k2", PresetValue::Number(p.k2)),
        ("xi1", PresetValue::Number(p.xi1)),
        ("xi2", PresetValue::Number(p.xi2)),
        ("l", PresetValue::Numbers(p.l.iter().copied().collect())),
        ("gamma", PresetValue::Number(p.gamma)),
    ]
}

/// `preset = "paper"` in `[controller.pid]`: the pole-placement PID of
/// `configs/paper-pid.toml`, [`PidConfig::pole_placement`] with the triple pole at
/// `-`[`PAPER_PID_POLE`] rad/s on the paper's model (26): `kp = 151.77` V/mm,
/// `ki = 25304` V/(mm s), `kd = 0.26275` V s/mm (exactly, not rounded), the derivative on
/// the error (`derivative_setpoint_weight = 1`), `ts = 1e-4` s. The velocity source, limits
/// and feed-forward keep their defaults (measured velocity, the actuator's limits, none).
pub fn paper_pid() -> Vec<(&'static str, PresetValue)> {
    let p = PidConfig::<f64>::pole_placement(NominalModel::paper(), PAPER_PID_POLE);
    vec![
        ("ts", PresetValue::Number(p.ts)),
        ("kp", PresetValue::Number(p.kp)),
        ("ki", PresetValue::Number(p.ki)),
        ("kd", PresetValue::Number(p.kd)),
        (
            "derivative_setpoint_weight",
            PresetValue::Number(p.derivative_setpoint_weight),
        ),
    ]
}

/// How a section with presets is read.
struct Section {
    /// The keys the section must give, itself or through its preset.
    required: &'static [&'static str],
    /// What to say after the list of missing keys.
    hint: &'static str,
    /// The settings of the preset named (there is one so far, `"paper"`).
    fill: fn() -> Vec<(&'static str, PresetValue)>,
}

const ISMC_NN_SECTION: Section = Section {
    required: ISMC_NN_REQUIRED,
    hint: "or preset = \"paper\" for the paper's gains of section IV-B (k1 = 10, \
           k2 = 2000 1/s, xi1 = 800 1/s, xi2 = 700 1/s, l = [100, 200, 200], gamma = 0.1), any \
           of which the section may still set",
    fill: paper_ismc_nn,
};

const PID_SECTION: Section = Section {
    required: PID_REQUIRED,
    hint: "or preset = \"paper\" for the pole-placement PID of configs/paper-pid.toml (three \
           poles at -500 rad/s on the plant of eq. (26), derivative on the error), any of which \
           the section may still set",
    fill: paper_pid,
};

/// How a scenario file's `[controller.ismc-nn]` section is read: implemented by the section at
/// each node count, [`crate::composite_section::IsmcNnSection<N>`], through [`ismc_nn()`].
pub trait ReadSection: Sized {
    /// Reads the section.
    ///
    /// # Errors
    /// The reader's error, at the key at fault.
    fn read_section<'de, D: Deserializer<'de>>(deserializer: D) -> Result<Option<Self>, D::Error>;
}

impl<const N: usize> ReadSection for crate::composite_section::IsmcNnSection<N> {
    fn read_section<'de, D: Deserializer<'de>>(deserializer: D) -> Result<Option<Self>, D::Error> {
        ismc_nn(deserializer)
    }
}

/// Reads `[controller.ismc-nn]` with its preset, if it names one, and its `composite` table
/// (see [`crate::composite_section`]).
pub fn ismc_nn<'de, D: Deserializer<'de>, const N: usize>(
    deserializer: D,
) -> Result<Option<crate::composite_section::IsmcNnSection<N>>, D::Error> {
    let mut composite = None;
    let config = deserializer.deserialize_map(SectionVisitor::<IsmcNnConfig<f64, N>> {
        section: ISMC_NN_SECTION,
        composite: Some(&mut composite),
        out: PhantomData,
    })?;
    Ok(Some(crate::composite_section::IsmcNnSection {
        config,
        composite,
    }))
}

/// Reads `[controller.pid]` with its preset, if it names one.
pub fn pid<'de, D: Deserializer<'de>>(deserializer: D) -> Result<Option<PidConfig<f64>>, D::Error> {
    deserializer
        .deserialize_map(SectionVisitor::<PidConfig<f64>> {
            section: PID_SECTION,
            composite: None,
            out: PhantomData,
        })
        .map(Some)
}

/// Reads a section's table into `T` through [`WithPreset`].
struct SectionVisitor<'c, T> {
    section: Section,
    /// Where the section's `composite` table goes, for a section that has one.
    composite: Option<&'c mut Option<CompositeConfig<f64>>>,
    out: PhantomData<T>,
}

impl<'de, T: de::Deserialize<'de>> Visitor<'de> for SectionVisitor<'_, T> {
    type Value = T;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("a table")
    }

    fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<T, A::Error> {
        T::deserialize(MapAccessDeserializer::new(WithPreset {
            inner: map,
            section: self.section,
            composite: self.composite,
            seen: Vec::new(),
            preset: None,
            extra: None,
            pending: None,
        }))
    }
}

/// The section's own keys and values, read by the file's own reader (so that every error is
/// the one it gives without a preset, at the key's path), with `preset` taken out and, once the
/// section's keys are exhausted, the preset's settings for the keys it did not give.
struct WithPreset<'c, A> {
    inner: A,
    section: Section,
    /// Where the `composite` table goes, for a section that has one (taken out like `preset`).
    composite: Option<&'c mut Option<CompositeConfig<f64>>>,
    /// The keys the section gave.
    seen: Vec<String>,
    /// The preset named, if any.
    preset: Option<String>,
    /// The preset's settings still to give, once the section's own are read.
    extra: Option<std::vec::IntoIter<(&'static str, PresetValue)>>,
    /// The value of the preset's key just given.
    pending: Option<PresetValue>,
}

impl<'de, A: MapAccess<'de>> MapAccess<'de> for WithPreset<'_, A> {
    type Error = A::Error;

    fn next_key_seed<K: DeserializeSeed<'de>>(
        &mut self,
        seed: K,
    ) -> Result<Option<K::Value>, A::Error> {
        if self.extra.is_none() {
            loop {
                let Some(key) = self.inner.next_key::<String>()? else {
                    break;
                };
                if key == COMPOSITE_KEY
                    && let Some(slot) = self.composite.as_deref_mut()
                {
                    if slot.is_some() {
                        return Err(de::Error::custom(format_args!(
                            "at `{COMPOSITE_KEY}`: the key is given twice"
                        )));
                    }
                    *slot = Some(self.inner.next_value_seed(TableOnly(PhantomData))?);
                    continue;
                }
                if key != PRESET_KEY {
                    let composite = self.composite.is_some();
                    let read = seed
                        .deserialize(key.as_str().into_deserializer())
                        .map_err(|e: A::Error| unknown_key(&key, e, composite))?;
                    self.seen.push(key);
                    return Ok(Some(read));
                }
                let name: String = self.inner.next_value()?;
                if self.preset.is_some() {
                    return Err(de::Error::custom(format_args!(
                        "at `{PRESET_KEY}`: the key is given twice"
                    )));
                }
                if !PRESET_NAMES.contains(&name.as_str()) {
                    return Err(de::Error::custom(format_args!(
                        "at `{PRESET_KEY}`: found \"{name}\", expected one of: {}",
                        PRESET_NAMES.join(", ")
                    )));
                }
                self.preset = Some(name);
            }
            // the section's own keys are read: add the preset's for the others
            let fill = match self.preset {
                Some(_) => (self.section.fill)(),
                None => Vec::new(),
            };
            let fill: Vec<_> = fill
                .into_iter()
                .filter(|(k, _)| !self.seen.iter().any(|s| s == k))
                .collect();
            let missing: Vec<&str> = self
                .section
                .required
                .iter()
                .copied()
                .filter(|r| !self.seen.iter().any(|s| s == r) && !fill.iter().any(|(k, _)| k == r))
                .collect();
            if let Some(message) = missing_keys_message(&missing, self.section.hint) {
                return Err(de::Error::custom(message));
            }
            self.extra = Some(fill.into_iter());
        }
        let Some((key, value)) = self.extra.as_mut().and_then(Iterator::next) else {
            return Ok(None);
        };
        self.pending = Some(value);
        seed.deserialize(key.into_deserializer()).map(Some)
    }

    fn next_value_seed<V: DeserializeSeed<'de>>(&mut self, seed: V) -> Result<V::Value, A::Error> {
        match self.pending.take() {
            None => self.inner.next_value_seed(seed),
            Some(PresetValue::Number(x)) => seed.deserialize(x.into_deserializer()),
            Some(PresetValue::Numbers(xs)) => {
                seed.deserialize(SeqDeserializer::new(xs.into_iter()))
            }
        }
    }
}

/// An unknown key's error, at the key (so that the message is located at it, not at the
/// section) and with `preset` (and `composite`, for a section that has it) among the keys
/// expected.
fn unknown_key<E: de::Error>(key: &str, e: E, composite: bool) -> E {
    let message = e.to_string();
    if !message.starts_with("unknown field `") {
        return e;
    }
    let preset = match (message.contains(", expected "), composite) {
        (true, true) => format!(", `{COMPOSITE_KEY}`, `{PRESET_KEY}`"),
        (true, false) => format!(", `{PRESET_KEY}`"),
        (false, _) => String::new(),
    };
    E::custom(format_args!("at `{key}`: {message}{preset}"))
}

/// The JSON Schema of `[controller.ismc-nn]` as [`ismc_nn()`] reads it: the settings of
/// [`IsmcNnConfig`], plus `preset`, with [`ISMC_NN_REQUIRED`] required only when no preset is
/// named.
pub fn ismc_nn_schema<const N: usize>(
    generator: &mut schemars::SchemaGenerator,
) -> schemars::Schema {
    let mut schema = <IsmcNnConfig<f64, N> as schemars::JsonSchema>::json_schema(generator);
    crate::composite_section::add_to_schema(&mut schema, generator);
    with_preset(
        schema,
        ISMC_NN_REQUIRED,
        "the paper's gains of section IV-B (ts = 1e-4 s, k1 = 10, k2 = 2000 1/s, \
         xi1 = 800 1/s, xi2 = 700 1/s, l = [100, 200, 200], gamma = 0.1)",
    )
}

/// The JSON Schema of `[controller.pid]` as [`pid`] reads it: the settings of [`PidConfig`],
/// plus `preset`, with [`PID_REQUIRED`] required only when no preset is named.
pub fn pid_schema(generator: &mut schemars::SchemaGenerator) -> schemars::Schema {
    let schema = <PidConfig<f64> as schemars::JsonSchema>::json_schema(generator);
    with_preset(
        schema,
        PID_REQUIRED,
        "the pole-placement PID of configs/paper-pid.toml (three poles at -500 rad/s on the \
         plant of eq. (26), derivative on the error, ts = 1e-4 s)",
    )
}

/// A section's schema with the `preset` key added (one of [`PRESET_NAMES`]) and `required`
/// replaced by "`preset`, or every one of `required`" (`anyOf`, which draft-07 validators and
/// editors read).
fn with_preset(mut schema: schemars::Schema, required: &[&str], paper: &str) -> schemars::Schema {
    let object = schema.ensure_object();
    let preset = serde_json::json!({
        "type": "string",
        "enum": PRESET_NAMES,
        "description": format!(
            "A preset of the section's settings: \"paper\" gives {paper}. Every key the section \
             gives itself wins over the preset's; with a preset, no gain is required. Default \
             none (every required gain given in the section)."
        ),
    });
    if let Some(serde_json::Value::Object(properties)) = object.get_mut("properties") {
        properties.insert(PRESET_KEY.to_owned(), preset);
    }
    object.remove("required");
    object.insert(
        "anyOf".to_owned(),
        serde_json::json!([
            { "required": [PRESET_KEY] },
            { "required": required },
        ]),
    );
    schema
}
