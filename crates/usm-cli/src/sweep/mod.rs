//! `usm-cli sweep`: a scenario run over many samples of its uncertain settings, under several
//! controllers, in parallel; and `usm-cli merge`, which joins the parts of a sweep run apart.
//!
//! - **Samples.** Each varied setting (`--vary KEY=DIST` or `[sweep.vary]`, see [`dist`]) gets
//!   one value per sample. In Monte Carlo mode, sample `i`'s value of the `j`-th varied key is
//!   drawn from a generator seeded by (`seed`, `i`, `j`) only, so that a sample's parameters
//!   do not depend on the threads, the shards or the other samples. In grid mode the samples are
//!   the Cartesian product of every key's list, the first key varying slowest (sample `i`'s
//!   index into the last key's list is `i mod len`), and `seed` is not used.
//! - **Noise.** Every sample runs with the scenario's own `seed` (its sensor and disturbance
//!   noise): samples differ by their parameters only. To spread the noise too, vary it:
//!   `--vary seed=[0, 1, 2, 3]`.
//! - **Runs.** A sample's values become `--set`-style overrides after the scenario's own
//!   `--set`s; the scenario bytes are parsed again with them and run under each controller,
//!   without a trace. Every sample is parsed and checked before anything runs: a key that does
//!   not exist or a value of the wrong type is an error naming the `--vary` flag or the
//!   `[sweep.vary]` key. A run that diverges or fails is recorded as such (its status) and the
//!   sweep goes on.
//! - **Order.** The runs go in parallel (rayon) over samples and controllers; the results are
//!   collected in sample order, so the output is byte-identical for any number of threads.
//! - **Shards.** `--shard K/N` runs samples `K S / N .. (K + 1) S / N` (integer division) of the
//!   `S` samples: N disjoint, contiguous parts whose CSV files [`merge`] joins into the bytes
//!   of the whole sweep's CSV ([`csv`] gives the format).

pub mod cli;
pub mod csv;
pub mod dist;
pub mod merge;
pub mod summary;

use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use rayon::prelude::*;

use crate::metrics::Metrics;
use crate::parse::{self, Format, Override, ScenarioError, Source, WithScenario};
use crate::runner::{self, RunError, TraceTargets};
use crate::scenario::{ControllerKind, Scenario, SweepSection};

use dist::{Dist, Draw, SplitMix64};

/// The samples of a Monte Carlo sweep when neither `--samples` nor `[sweep] samples` says.
pub const DEFAULT_SAMPLES: u64 = 100;

/// The most samples a sweep may have (a grid's product included).
pub const MAX_SAMPLES: u64 = 10_000_000;

/// Why a sweep or a merge could not be done.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum SweepError {
    /// Bad input: a bad scenario, flag, distribution or shard file (exit status 2).
    #[error("{0}")]
    Usage(String),
    /// A file could not be read or written (exit status 1).
    #[error("{0}")]
    Io(String),
    /// Stopped by a signal; nothing was written.
    #[error("{0}")]
    Interrupted(String),
}

/// Which part of a sweep to run: the `k`-th (0-based) of `n`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// This part, `0 <= k < n`.
    pub k: u64,
    /// The number of parts, >= 1.
    pub n: u64,
}

impl Shard {
    /// The samples of this part among `samples`: `k S / n .. (k + 1) S / n`.
    pub fn range(&self, samples: u64) -> Range<u64> {
        let at = |k: u64| (u128::from(k) * u128::from(samples) / u128::from(self.n)) as u64;
        at(self.k)..at(self.k + 1)
    }

    /// A part from `K/N` text, checked; `what` names where it came from, for the message.
    fn parse(text: &str, what: &str) -> Result<Self, String> {
        let bad = || {
            format!(
                "{what}: found `{text}`, expected K/N with whole numbers 0 <= K < N, such as \
                 0/4 for the first of four parts"
            )
        };
        let (k, n) = text.split_once('/').ok_or_else(bad)?;
        let k: u64 = k.trim().parse().map_err(|_| bad())?;
        let n: u64 = n.trim().parse().map_err(|_| bad())?;
        if n == 0 || k >= n {
            return Err(bad());
        }
        Ok(Self { k, n })
    }
}

impl std::str::FromStr for Shard {
    type Err = String;

    fn from_str(text: &str) -> Result<Self, String> {
        Self::parse(text, "--shard")
    }
}

/// The part a Slurm array task runs, from its environment (`var` reads a variable): none
/// without `SLURM_ARRAY_TASK_COUNT` (an error if `SLURM_ARRAY_TASK_ID` or `_MIN` is set
/// without it); else `K = SLURM_ARRAY_TASK_ID - SLURM_ARRAY_TASK_MIN`
/// (MIN 0 when unset) and `N = SLURM_ARRAY_TASK_COUNT`. A value that is not a whole number,
/// or a K outside `0..N` (an array with gaps or a step), is an error naming the variables.
pub fn shard_from_env(var: impl Fn(&str) -> Option<String>) -> Result<Option<Shard>, String> {
    let Some(count) = var("SLURM_ARRAY_TASK_COUNT") else {
        // The rest of an array's environment without its size: every task would run the
        // whole sweep.
        return match ["SLURM_ARRAY_TASK_ID", "SLURM_ARRAY_TASK_MIN"]
            .into_iter()
            .find_map(|name| var(name).map(|v| (name, v)))
        {
            Some((name, value)) => Err(format!(
                "{name} = {value:?} is set, but SLURM_ARRAY_TASK_COUNT is not, so the number \
                 of parts is unknown: give --shard K/N (K the task's part, N the array's size)"
            )),
            None => Ok(None),
        };
    };
    let number = |name: &str, value: Option<String>| -> Result<u64, String> {
        let value = value.ok_or_else(|| {
            format!("{name} is not set, but SLURM_ARRAY_TASK_COUNT = {count} is: --shard K/N says which part to run")
        })?;
        value.trim().parse::<u64>().map_err(|_| {
            format!(
                "{name} = {value:?} is not a whole number >= 0 (from the Slurm array's environment)"
            )
        })
    };
    let n = number("SLURM_ARRAY_TASK_COUNT", Some(count.clone()))?;
    let id = number("SLURM_ARRAY_TASK_ID", var("SLURM_ARRAY_TASK_ID"))?;
    let min = match var("SLURM_ARRAY_TASK_MIN") {
        Some(v) => number("SLURM_ARRAY_TASK_MIN", Some(v))?,
        None => 0,
    };
    match id.checked_sub(min) {
        Some(k) if k < n => Ok(Some(Shard { k, n })),
        _ => Err(format!(
            "the Slurm array's environment gives SLURM_ARRAY_TASK_ID = {id}, \
             SLURM_ARRAY_TASK_MIN = {min}, SLURM_ARRAY_TASK_COUNT = {n}: part K = ID - MIN \
             must be 0 to COUNT - 1 (submit the array as --array=0-(N-1), without gaps or a \
             step, or give --shard K/N)"
        )),
    }
}

/// Where a varied setting was declared, for messages.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Origin {
    /// A `--vary KEY=DIST` flag.
    Flag,
    /// `[sweep.vary]` in the scenario file.
    File,
}

/// One varied setting.
#[derive(Clone, Debug, PartialEq)]
pub struct Variation {
    /// Its key path, as `--set` takes it.
    pub key: String,
    /// Its distribution.
    pub dist: Dist,
    /// The text it was given as.
    pub text: String,
    /// Where it was declared.
    pub origin: Origin,
    /// The scenario's value of the setting, for a relative distribution.
    pub base: Option<f64>,
}

impl Variation {
    /// How the user wrote it: `--vary KEY=DIST` or `[sweep.vary] "KEY" = "DIST"`.
    pub fn named(&self) -> String {
        naming(&self.origin, &self.key, &self.text)
    }
}

/// A variation as the user wrote it.
fn naming(origin: &Origin, key: &str, text: &str) -> String {
    match origin {
        Origin::Flag => format!("--vary {key}={text}"),
        Origin::File => format!("[sweep.vary] \"{key}\" = \"{text}\""),
    }
}

/// What the flags ask of a sweep (each overrides the file's `[sweep]`).
#[derive(Clone, Debug, Default)]
pub struct SweepFlags {
    /// `--samples`.
    pub samples: Option<u64>,
    /// `--seed`.
    pub seed: Option<u64>,
    /// `--vary KEY=DIST`, in order.
    pub vary: Vec<String>,
    /// `--controllers`; empty: the file's, or every controller with settings.
    pub controllers: Vec<ControllerKind>,
    /// `--grid`.
    pub grid: bool,
    /// `--shard` (or the Slurm array's environment).
    pub shard: Option<Shard>,
}

/// A sweep ready to run: the scenario, its varied settings and which samples to run.
#[derive(Clone, Debug)]
pub struct Plan {
    bytes: Vec<u8>,
    format: Format,
    set: Vec<Override>,
    base_dir: PathBuf,
    stem: String,
    /// The scenario file, as named.
    pub file: String,
    /// The scenario's name.
    pub name: String,
    /// The sweep's identity: 16 hex digits of a hash of all that defines it (the scenario after
    /// `--set`, without its `[sweep]`; the variations; the mode, seed, samples and controllers).
    pub id: String,
    /// Grid (`true`) or Monte Carlo.
    pub grid: bool,
    /// The seed of the draws.
    pub seed: u64,
    /// The number of samples of the whole sweep.
    pub samples: u64,
    /// The controllers each sample runs under.
    pub controllers: Vec<ControllerKind>,
    /// The varied settings, in the order of the columns: the file's keys in alphabetical
    /// order, then the flags' new keys in the order given (a flag for a key the file varies
    /// replaces it there).
    pub variations: Vec<Variation>,
    /// The part to run, if not all.
    pub shard: Option<Shard>,
    /// Settings of the scenario (after `--set`, before the variations) that are legal but
    /// almost surely a mistake, as `run` warns of them ([`crate::warnings`]).
    pub warnings: Vec<String>,
}

/// What the first parse of the scenario gives.
struct Base {
    sweep: Option<SweepSection>,
    json: serde_json::Value,
    available: Vec<ControllerKind>,
    name: String,
}

struct ReadBase<'a> {
    stem: &'a str,
}

impl WithScenario for ReadBase<'_> {
    type Output = Result<Base, ScenarioError>;

    fn call<const N: usize>(self, mut scenario: Scenario<N>, _source: &Source) -> Self::Output {
        if scenario.name.is_empty() {
            scenario.name = self.stem.to_owned();
        }
        let json = serde_json::to_value(&scenario)
            .map_err(|e| ScenarioError::at_path("", e.to_string()))?;
        Ok(Base {
            sweep: scenario.sweep.clone(),
            json,
            available: available(&scenario),
            name: scenario.name.clone(),
        })
    }
}

/// The controllers a scenario has settings for, its own kind first (as `compare` runs them).
pub fn available<const N: usize>(scenario: &Scenario<N>) -> Vec<ControllerKind> {
    let mut kinds = vec![scenario.controller.kind];
    let has_ismc = scenario.controller.ismc_nn.is_some();
    for (kind, present) in [
        (ControllerKind::IsmcNn, has_ismc),
        (ControllerKind::Ismc, has_ismc),
        (ControllerKind::Pid, scenario.controller.pid.is_some()),
    ] {
        if present && !kinds.contains(&kind) {
            kinds.push(kind);
        }
    }
    kinds
}

/// Controller names separated by commas (`ismc-nn, ismc, pid`).
fn parse_controllers(names: &str) -> Result<Vec<ControllerKind>, String> {
    use clap::ValueEnum;
    names
        .split(',')
        .map(|name| {
            ControllerKind::from_str(name.trim(), false).map_err(|_| {
                format!(
                    "`{}` is not a controller: expected names among ismc-nn, ismc, pid, \
                     separated by commas",
                    name.trim()
                )
            })
        })
        .collect()
}

/// The value at a key path (`a.b[1].c`) of a JSON document.
fn lookup<'a>(doc: &'a serde_json::Value, key: &str) -> Option<&'a serde_json::Value> {
    let mut here = doc;
    for part in key.split('.') {
        let (name, rest) = part.split_once('[').unwrap_or((part, ""));
        here = here.get(name.trim())?;
        for index in rest.split('[') {
            let index = index.trim().trim_end_matches(']');
            if !index.is_empty() {
                here = here.get(index.parse::<usize>().ok()?)?;
            }
        }
    }
    Some(here)
}

/// FNV-1a, 64 bits: the sweep's identity (not a cryptographic hash: it tells sweeps apart, it
/// does not guard against forgery).
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xCBF2_9CE4_8422_2325, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01B3)
    })
}

impl Plan {
    /// The sweep of the scenario `bytes` (from `file`, in `format`) with `set` applied and
    /// `flags` over its `[sweep]` section; every error is [`SweepError::Usage`], naming the
    /// file, flag or key.
    pub fn new(
        bytes: &[u8],
        format: Format,
        file: &Path,
        set: &[Override],
        flags: &SweepFlags,
    ) -> Result<Self, SweepError> {
        let shown = file.display().to_string();
        let stem = file
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "scenario".to_owned());
        let base = parse::parse(bytes, format, set, ReadBase { stem: &stem })
            .and_then(|r| r)
            .map_err(|e| SweepError::Usage(e.in_file(shown.clone()).to_string()))?;
        let section = base.sweep.clone().unwrap_or_default();
        let mut texts: Vec<(String, String, Origin)> = section
            .vary
            .iter()
            .map(|(k, v)| (k.clone(), v.clone(), Origin::File))
            .collect();
        for flag in &flags.vary {
            let (key, text) = flag.split_once('=').ok_or_else(|| {
                SweepError::Usage(format!(
                    "--vary {flag}: expected KEY.PATH=DIST, such as \
                     --vary plant.b0=uniform(4000, 6000)"
                ))
            })?;
            let key = key.trim().to_owned();
            if key.is_empty() || key.split('.').any(|p| p.trim().is_empty()) {
                return Err(SweepError::Usage(format!(
                    "--vary {flag}: `{key}` is not a key path (names separated by dots, as \
                     --set takes them)"
                )));
            }
            match texts.iter_mut().find(|(k, _, _)| *k == key) {
                Some((_, earlier, Origin::Flag)) => {
                    return Err(SweepError::Usage(format!(
                        "--vary {flag}: `{key}` is already varied by --vary {key}={earlier}; \
                         give each setting one --vary"
                    )));
                }
                Some(entry) => *entry = (key, text.trim().to_owned(), Origin::Flag),
                None => texts.push((key, text.trim().to_owned(), Origin::Flag)),
            }
        }
        let mut variations = Vec::new();
        for (key, text, origin) in texts {
            let where_ = match origin {
                Origin::Flag => naming(&origin, &key, &text),
                Origin::File => format!("{shown}: {}", naming(&origin, &key, &text)),
            };
            if key == "controller.kind" {
                return Err(SweepError::Usage(format!(
                    "{where_}: every sample runs under each controller of --controllers (or \
                     `[sweep] controllers`), whatever `controller.kind` says; choose the \
                     controllers there instead of varying the kind"
                )));
            }
            if key == "sweep" || key.starts_with("sweep.") || key.starts_with("sweep[") {
                return Err(SweepError::Usage(format!(
                    "{where_}: `[sweep]` describes the sweep and is not part of a sample's \
                     scenario, so varying it changes nothing; give its settings as flags \
                     (--samples, --seed, --controllers, --grid, --vary)"
                )));
            }
            let dist: Dist = text
                .parse()
                .map_err(|e| SweepError::Usage(format!("{where_}: {e}")))?;
            let base = if dist.is_relative() {
                let value = lookup(&base.json, &key);
                match value.and_then(serde_json::Value::as_f64) {
                    Some(v0) if v0 != 0.0 => Some(v0),
                    found => {
                        return Err(SweepError::Usage(format!(
                            "{where_}: a spread in % is relative to the scenario's value of \
                             `{key}`, and {}: give the values in the setting's unit instead",
                            match (found, value) {
                                (Some(_), _) => "it is 0, so every % of it is 0".to_owned(),
                                (None, None) => "the scenario has none (a key that does not \
                                                 exist, or a setting left unset)"
                                    .to_owned(),
                                (None, Some(other)) => format!("it is {other}, not a number"),
                            }
                        )));
                    }
                }
            } else {
                None
            };
            variations.push(Variation {
                key,
                dist,
                text,
                origin,
                base,
            });
        }
        let grid = flags.grid || section.grid.unwrap_or(false);
        let samples_from = |flag: Option<u64>| {
            if flag.is_some() {
                "--samples"
            } else {
                "[sweep] samples"
            }
        };
        let asked = flags.samples.or(section.samples);
        let samples = if grid {
            if variations.is_empty() {
                return Err(SweepError::Usage(
                    "--grid: no setting is varied; give lists with --vary KEY=[v1, v2, ...] \
                     or in [sweep.vary]"
                        .to_owned(),
                ));
            }
            let mut product: u64 = 1;
            for v in &variations {
                let Some(len) = v.dist.list_len() else {
                    return Err(SweepError::Usage(format!(
                        "{}: a grid enumerates lists of values, and this is a {} \
                         distribution; give a list such as [4000, 5000, 6000], or leave out \
                         --grid (and `grid = true`) to draw at random",
                        v.named(),
                        v.text.split('(').next().unwrap_or("continuous").trim()
                    )));
                };
                product = product.saturating_mul(len as u64);
            }
            if let Some(n) = asked
                && n != product
            {
                return Err(SweepError::Usage(format!(
                    "{} = {n}, but the grid has {product} combinations of the listed values: \
                     leave the sample count out with a grid (it is the product of the lists' \
                     lengths)",
                    samples_from(flags.samples)
                )));
            }
            product
        } else {
            asked.unwrap_or(DEFAULT_SAMPLES)
        };
        if !(1..=MAX_SAMPLES).contains(&samples) {
            return Err(SweepError::Usage(format!(
                "{} = {samples}: expected 1 to {MAX_SAMPLES} samples",
                if grid {
                    "the grid's size"
                } else {
                    samples_from(flags.samples)
                }
            )));
        }
        let seed = flags.seed.or(section.seed).unwrap_or(0);
        let controllers = if !flags.controllers.is_empty() {
            flags.controllers.clone()
        } else {
            match &section.controllers {
                Some(names) => parse_controllers(names).map_err(|e| {
                    SweepError::Usage(format!("{shown}: `sweep.controllers` = {names:?}: {e}"))
                })?,
                None => base.available,
            }
        };
        if controllers.is_empty() {
            return Err(SweepError::Usage(format!(
                "{shown}: `[sweep] controllers` is empty: name at least one controller"
            )));
        }
        for (i, c) in controllers.iter().enumerate() {
            if controllers[..i].contains(c) {
                return Err(SweepError::Usage(format!(
                    "the controllers {} name {c} twice: each controller runs once per sample",
                    controllers
                        .iter()
                        .map(|c| c.name())
                        .collect::<Vec<_>>()
                        .join(",")
                )));
            }
        }
        let mut scenario = base.json.clone();
        if let Some(map) = scenario.as_object_mut() {
            map.remove("sweep");
        }
        let mut identity = format!(
            "usm-cli sweep 1\nscenario {scenario}\nmode {}\nseed {seed}\nsamples {samples}\n\
             controllers {}\n",
            if grid { "grid" } else { "monte-carlo" },
            controllers
                .iter()
                .map(|c| c.name())
                .collect::<Vec<_>>()
                .join(",")
        );
        for v in &variations {
            identity.push_str(&format!("vary {}={}\n", v.key, v.dist));
        }
        let base_dir = file.parent().map(Path::to_owned).unwrap_or_default();
        let warnings = parse::parse(
            bytes,
            format,
            set,
            Warn {
                kinds: &controllers,
                base_dir: &base_dir,
            },
        )
        .unwrap_or_default();
        let mut warnings = warnings;
        warnings.extend(model_follows_plant(&base.json, &controllers, &variations));
        Ok(Self {
            warnings,
            bytes: bytes.to_vec(),
            format,
            set: set.to_vec(),
            base_dir,
            stem,
            file: shown,
            name: base.name,
            id: format!("{:016x}", fnv1a(identity.as_bytes())),
            grid,
            seed,
            samples,
            controllers,
            variations,
            shard: flags.shard,
        })
    }

    /// The samples this plan runs: its shard's, or all.
    pub fn range(&self) -> Range<u64> {
        match self.shard {
            Some(shard) => shard.range(self.samples),
            None => 0..self.samples,
        }
    }

    /// Sample `i`'s value of each varied setting, as `--set` value text.
    pub fn values(&self, i: u64) -> Vec<String> {
        let mut radix = self.samples;
        self.variations
            .iter()
            .enumerate()
            .map(|(j, v)| {
                let draw = if self.grid {
                    let len = v.dist.list_len().unwrap_or(1) as u64;
                    // first key slowest: sample i's digit in the mixed radix of the lengths
                    radix /= len.max(1);
                    Draw::Item(((i / radix.max(1)) % len.max(1)) as usize)
                } else {
                    v.dist
                        .draw(&mut SplitMix64::for_draw(self.seed, i, j as u64))
                };
                v.dist.value_text(&draw, v.base)
            })
            .collect()
    }

    /// Sample `i`'s overrides: the scenario's `--set`s, then its values.
    fn overrides(&self, i: u64, values: &[String]) -> Result<Vec<Override>, SweepError> {
        let mut all = self.set.clone();
        for (v, value) in self.variations.iter().zip(values) {
            let o = format!("{}={value}", v.key)
                .parse::<Override>()
                .map_err(|e| SweepError::Usage(format!("{}: sample {i}: {e}", v.named())))?;
            all.push(o);
        }
        Ok(all)
    }

    /// An error in sample `i` (with `values`), naming the variation whose key it is at.
    fn sample_error(&self, i: u64, values: &[String], err: ScenarioError) -> SweepError {
        let at = err.path.clone().unwrap_or_default();
        let culprit = self.variations.iter().zip(values).find(|(v, _)| {
            !at.is_empty()
                && (at == v.key
                    || at.starts_with(&format!("{}.", v.key))
                    || at.starts_with(&format!("{}[", v.key))
                    || v.key.starts_with(&format!("{at}."))
                    || v.key.starts_with(&format!("{at}[")))
        });
        let message = err.in_file(self.file.clone()).to_string();
        SweepError::Usage(match culprit {
            Some((v, value)) => format!(
                "{}: sample {i} sets `{}` = {value}, and the scenario refuses it: {message}",
                v.named(),
                v.key
            ),
            None if values.is_empty() => message,
            None => format!(
                "{message} (in sample {i}, with {})",
                self.variations
                    .iter()
                    .zip(values)
                    .map(|(v, value)| format!("{} = {value}", v.key))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        })
    }

    /// Parses and checks every sample of the whole sweep (not only this shard's) under every
    /// controller, as `run` would before its first step: an error names the sample and the
    /// variation at fault. In parallel; the error reported is that of the first sample.
    /// `progress` is called with the number of samples checked after each; `stop` ends the
    /// check with [`SweepError::Interrupted`].
    pub fn check(
        &self,
        stop: &AtomicBool,
        progress: &(dyn Fn(u64) + Sync),
    ) -> Result<(), SweepError> {
        let done = AtomicUsize::new(0);
        let first_error = (0..self.samples)
            .into_par_iter()
            .map(|i| {
                if stop.load(Ordering::SeqCst) {
                    return Err(interrupted());
                }
                let values = self.values(i);
                let overrides = self.overrides(i, &values)?;
                let checked = parse::parse(
                    &self.bytes,
                    self.format,
                    &overrides,
                    CheckSample {
                        kinds: &self.controllers,
                        base_dir: &self.base_dir,
                    },
                );
                progress(done.fetch_add(1, Ordering::SeqCst) as u64 + 1);
                checked
                    .and_then(|r| r)
                    .map_err(|e| self.sample_error(i, &values, e))
            })
            .find_first(Result::is_err);
        first_error.unwrap_or(Ok(()))
    }

    /// Runs this plan's samples under each controller, in parallel on the current rayon pool,
    /// calling `progress` with the number of runs done after each. `stop` (set by a signal)
    /// ends the sweep with [`SweepError::Interrupted`].
    pub fn run(
        &self,
        stop: &AtomicBool,
        progress: &(dyn Fn(u64) + Sync),
    ) -> Result<SweepResult, SweepError> {
        let range = self.range();
        let kinds = self.controllers.len() as u64;
        let done = AtomicUsize::new(0);
        let samples: Vec<(u64, Vec<String>, Vec<Override>)> = range
            .clone()
            .map(|i| {
                let values = self.values(i);
                let overrides = self.overrides(i, &values)?;
                Ok((i, values, overrides))
            })
            .collect::<Result<_, SweepError>>()?;
        let statuses: Vec<Result<RunStatus, SweepError>> = (0..samples.len() as u64 * kinds)
            .into_par_iter()
            .map(|task| {
                let (s, c) = ((task / kinds) as usize, (task % kinds) as usize);
                let (i, values, overrides) = &samples[s];
                if stop.load(Ordering::SeqCst) {
                    return Err(interrupted());
                }
                let status = parse::parse(
                    &self.bytes,
                    self.format,
                    overrides,
                    RunSample {
                        kind: self.controllers[c],
                        base_dir: &self.base_dir,
                        stem: &self.stem,
                        stop,
                    },
                )
                .map_err(|e| self.sample_error(*i, values, e))
                .and_then(|r| r.map_err(|e| self.sample_error(*i, values, e)))?;
                let status = match status {
                    Err(RunError::Interrupted { .. }) => Err(interrupted()),
                    other => Ok(RunStatus::from(other)),
                };
                progress(done.fetch_add(1, Ordering::SeqCst) as u64 + 1);
                status
            })
            .collect();
        let mut statuses = statuses.into_iter();
        let mut rows = Vec::with_capacity(samples.len());
        for (i, values, _) in samples {
            let runs = statuses
                .by_ref()
                .take(kinds as usize)
                .collect::<Result<Vec<_>, _>>()?;
            rows.push(SampleRow {
                sample: i,
                values,
                runs,
            });
        }
        Ok(SweepResult {
            id: self.id.clone(),
            name: self.name.clone(),
            grid: self.grid,
            seed: self.seed,
            samples: self.samples,
            shard: self.shard,
            keys: self.variations.iter().map(|v| v.key.clone()).collect(),
            dists: self.variations.iter().map(|v| v.dist.to_string()).collect(),
            controllers: self.controllers.clone(),
            rows,
        })
    }
}

/// What a sweep stopped by a signal says.
fn interrupted() -> SweepError {
    SweepError::Interrupted(
        "interrupted: the sweep stopped before its end; no file was written".to_owned(),
    )
}

/// A warning when ISMC-NN or ISMC runs without a `model` (in `[controller.ismc-nn]`, which
/// both read) while the plant's `a1`, `a0` or `b0` is varied: their nominal model then
/// defaults to each sample's plant, so they know it exactly and the spread tests nothing.
fn model_follows_plant(
    scenario: &serde_json::Value,
    controllers: &[ControllerKind],
    variations: &[Variation],
) -> Vec<String> {
    let varied: Vec<&str> = variations
        .iter()
        .map(|v| v.key.as_str())
        .filter(|k| matches!(*k, "plant.a1" | "plant.a0" | "plant.b0"))
        .collect();
    if varied.is_empty() {
        return Vec::new();
    }
    let sliding = controllers
        .iter()
        .any(|k| matches!(k, ControllerKind::IsmcNn | ControllerKind::Ismc));
    // ISMC runs on the settings of [controller.ismc-nn], with L = 0.
    let unset = scenario
        .pointer("/controller/ismc-nn/model")
        .is_none_or(serde_json::Value::is_null);
    (sliding && unset)
        .then(|| {
            format!(
                "`controller.ismc-nn.model` is not set, so the nominal model of ISMC-NN and \
                 ISMC is each sample's plant: they know the varied {} exactly; give them a \
                 fixed model, e.g. `model = {{ a1 = ..., a0 = ..., b0 = ... }}` under \
                 [controller.ismc-nn]",
                varied.join(", ")
            )
        })
        .into_iter()
        .collect()
}

/// The settings warnings of the scenario for the controllers that run ([`crate::warnings`]).
struct Warn<'a> {
    kinds: &'a [ControllerKind],
    base_dir: &'a Path,
}

impl WithScenario for Warn<'_> {
    type Output = Vec<String>;

    fn call<const N: usize>(self, scenario: Scenario<N>, _source: &Source) -> Self::Output {
        crate::warnings::warnings(&scenario, self.kinds, self.base_dir)
            .iter()
            .map(ToString::to_string)
            .collect()
    }
}

/// Checks one sample under each controller.
struct CheckSample<'a> {
    kinds: &'a [ControllerKind],
    base_dir: &'a Path,
}

impl WithScenario for CheckSample<'_> {
    type Output = Result<(), ScenarioError>;

    fn call<const N: usize>(self, scenario: Scenario<N>, source: &Source) -> Self::Output {
        for &kind in self.kinds {
            runner::check(&scenario, source, kind, self.base_dir)?;
        }
        Ok(())
    }
}

/// Runs one sample under one controller, without a trace.
struct RunSample<'a> {
    kind: ControllerKind,
    base_dir: &'a Path,
    stem: &'a str,
    stop: &'a AtomicBool,
}

impl WithScenario for RunSample<'_> {
    type Output = Result<Result<Metrics, RunError>, ScenarioError>;

    fn call<const N: usize>(self, mut scenario: Scenario<N>, source: &Source) -> Self::Output {
        if scenario.name.is_empty() {
            scenario.name = self.stem.to_owned();
        }
        match runner::run(
            &scenario,
            source,
            self.kind,
            self.base_dir,
            &TraceTargets::default(),
            self.stop,
        ) {
            Ok(outcome) => Ok(Ok(outcome.metrics)),
            Err(RunError::Scenario(e)) => Err(e),
            Err(other) => Ok(Err(other)),
        }
    }
}

/// How one run of a sample ended.
#[derive(Clone, Debug, PartialEq)]
pub enum RunStatus {
    /// It ran to its end: its metrics.
    Ended(Box<Metrics>),
    /// The closed loop diverged at `t` (s).
    Diverged {
        /// Simulated time (s) of the divergence.
        t: f64,
    },
    /// The simulation failed otherwise (a non-finite state, an overflowing metric).
    Failed {
        /// What went wrong.
        message: String,
    },
}

impl From<Result<Metrics, RunError>> for RunStatus {
    fn from(result: Result<Metrics, RunError>) -> Self {
        match result {
            Ok(m) => RunStatus::Ended(Box::new(m)),
            Err(RunError::Diverged { t, .. }) => RunStatus::Diverged { t },
            Err(other) => RunStatus::Failed {
                message: other.to_string(),
            },
        }
    }
}

impl RunStatus {
    /// The status column's word: `ok`, `diverged` or `failed`.
    pub fn word(&self) -> &'static str {
        match self {
            RunStatus::Ended(_) => "ok",
            RunStatus::Diverged { .. } => "diverged",
            RunStatus::Failed { .. } => "failed",
        }
    }
}

/// One sample's values and runs.
#[derive(Clone, Debug, PartialEq)]
pub struct SampleRow {
    /// Its index in the whole sweep.
    pub sample: u64,
    /// Its value of each varied setting, as `--set` value text.
    pub values: Vec<String>,
    /// Its run under each controller, in the sweep's order.
    pub runs: Vec<RunStatus>,
}

/// What a sweep (or one shard of it) produced.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepResult {
    /// The sweep's identity ([`Plan::id`]).
    pub id: String,
    /// The scenario's name.
    pub name: String,
    /// Grid or Monte Carlo.
    pub grid: bool,
    /// The seed of the draws.
    pub seed: u64,
    /// The whole sweep's sample count.
    pub samples: u64,
    /// The part run, if not all.
    pub shard: Option<Shard>,
    /// The varied keys, in column order.
    pub keys: Vec<String>,
    /// Their distributions' canonical texts.
    pub dists: Vec<String>,
    /// The controllers, in column order.
    pub controllers: Vec<ControllerKind>,
    /// The samples run, in order.
    pub rows: Vec<SampleRow>,
}

/// `n` and the noun, plural unless `n` is 1.
fn count(n: usize, noun: &str) -> String {
    if n == 1 {
        format!("1 {noun}")
    } else {
        format!("{n} {noun}s")
    }
}

/// One metric's distribution over a sweep's samples, per controller, for a figure.
#[derive(Clone, Debug, PartialEq)]
pub struct Distribution {
    /// The metric's name, e.g. `e_ss`.
    pub metric: &'static str,
    /// The figure's title.
    pub title: String,
    /// The value axis' label, with the unit, e.g. `e_ss (mm)`.
    pub value_label: &'static str,
    /// Per controller, its name and the metric of every sample whose run scored it.
    pub groups: Vec<(String, Vec<f64>)>,
}

impl SweepResult {
    /// Per controller, the e_ss (mm) of every sample whose run ended with one, in sample order
    /// (diverged and failed runs are left out): what a plot of its distribution draws.
    pub fn e_ss_by_controller(&self) -> Vec<(ControllerKind, Vec<f64>)> {
        self.metric_by_controller(|m| m.e_ss)
    }

    /// Per controller, `metric` of every sample whose run ended with it, in sample order
    /// (diverged and failed runs are left out).
    pub fn metric_by_controller(
        &self,
        metric: impl Fn(&crate::metrics::Metrics) -> Option<f64>,
    ) -> Vec<(ControllerKind, Vec<f64>)> {
        self.controllers
            .iter()
            .enumerate()
            .map(|(c, &kind)| {
                let values = self
                    .rows
                    .iter()
                    .filter_map(|row| match &row.runs[c] {
                        RunStatus::Ended(m) => metric(m),
                        _ => None,
                    })
                    .collect();
                (kind, values)
            })
            .collect()
    }

    /// The figures of `sweep --plot`: per metric (e_ss, e_rms, u_tv), its distribution under
    /// each controller.
    pub fn distributions(&self) -> Vec<Distribution> {
        type Metric = fn(&crate::metrics::Metrics) -> Option<f64>;
        let metrics: [(&'static str, &str, &'static str, Metric); 3] = [
            ("e_ss", "steady-state error e_ss", "e_ss (mm)", |m| m.e_ss),
            ("e_rms", "RMS error e_rms", "e_rms (mm)", |m| Some(m.e_rms)),
            (
                "u_tv",
                "total variation of the control u_tv",
                "u_tv (V/s)",
                |m| Some(m.u_tv),
            ),
        ];
        metrics
            .into_iter()
            .map(|(metric, what, value_label, values)| Distribution {
                metric,
                title: format!("{}: {what} over {} samples", self.name, self.rows.len()),
                value_label,
                groups: self
                    .metric_by_controller(values)
                    .into_iter()
                    .map(|(kind, values)| (kind.to_string(), values))
                    .collect(),
            })
            .collect()
    }

    /// The percentiles and wins ([`summary`]).
    pub fn summary(&self) -> summary::Summary {
        summary::summarize(self)
    }

    /// The CSV file's text ([`csv`]).
    pub fn csv(&self) -> String {
        csv::write(self)
    }

    /// The report `sweep` prints: a title line, then the summary's table.
    pub fn table(&self) -> String {
        let runs = self.rows.len();
        let mut text = format!(
            "{}: {} sweep of {}{}, {} ({})\n\n",
            self.name,
            if self.grid { "grid" } else { "Monte Carlo" },
            count(self.samples as usize, "sample"),
            match self.shard {
                Some(s) => {
                    let r = s.range(self.samples);
                    format!(", shard {}/{} (samples {}..{})", s.k, s.n, r.start, r.end)
                }
                None if self.grid => String::new(),
                None => format!(", seed {}", self.seed),
            },
            count(self.controllers.len(), "controller"),
            count(runs * self.controllers.len(), "run")
        );
        text.push_str(&self.summary().table(runs));
        text
    }

    /// The summary as JSON, for scripts: the sweep's identity and size, and per controller the
    /// runs that ended, diverged and failed, the wins and the spreads (p50, p95, max) of e_ss,
    /// e_rms and u_tv.
    pub fn json(&self) -> String {
        let summary = self.summary();
        let range = self.rows.first().map(|r| r.sample).unwrap_or(0)
            ..self.rows.last().map(|r| r.sample + 1).unwrap_or(0);
        let value = serde_json::json!({
            "scenario": self.name,
            "sweep": self.id,
            "mode": if self.grid { "grid" } else { "monte-carlo" },
            "seed": self.seed,
            "samples": self.samples,
            "shard": self.shard.map(|s| serde_json::json!({"k": s.k, "n": s.n})),
            "ran": { "first": range.start, "end": range.end },
            "vary": self.keys.iter().zip(&self.dists)
                .map(|(k, d)| serde_json::json!({"key": k, "dist": d}))
                .collect::<Vec<_>>(),
            "controllers": summary.controllers,
            "ties": summary.ties,
            "no_winner": summary.no_winner,
        });
        format!("{value:#}\n")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The N parts of S samples are disjoint, contiguous, in order and cover 0..S, and their
    /// sizes differ by at most one (S = 7, N = 3: 0..2, 2..4, 4..7).
    #[test]
    fn shards_partition_the_samples() {
        assert_eq!(
            (0..3)
                .map(|k| Shard { k, n: 3 }.range(7))
                .collect::<Vec<_>>(),
            [0..2, 2..4, 4..7]
        );
        for samples in 0..40 {
            for n in 1..12 {
                let mut next = 0;
                for k in 0..n {
                    let r = Shard { k, n }.range(samples);
                    assert_eq!(r.start, next, "{samples} {k}/{n}");
                    assert!(r.end - r.start <= samples / n + 1);
                    next = r.end;
                }
                assert_eq!(next, samples);
            }
        }
        assert_eq!("2/4".parse(), Ok(Shard { k: 2, n: 4 }));
        for bad in ["4/4", "1/0", "-1/4", "1", "a/b", "1/2/3"] {
            assert!(bad.parse::<Shard>().is_err(), "{bad}");
        }
    }

    /// The Slurm array's environment: K = ID - MIN, N = COUNT; none without any of them; a value
    /// that is not a whole number, a missing ID, an ID or MIN without COUNT or a K outside 0..N
    /// is an error naming the variable.
    #[test]
    fn the_slurm_environment_gives_the_part() {
        let env = |pairs: &'static [(&'static str, &'static str)]| {
            move |name: &str| {
                pairs
                    .iter()
                    .find(|(k, _)| *k == name)
                    .map(|(_, v)| (*v).to_owned())
            }
        };
        assert_eq!(shard_from_env(env(&[])), Ok(None));
        assert_eq!(
            shard_from_env(env(&[
                ("SLURM_ARRAY_TASK_COUNT", "4"),
                ("SLURM_ARRAY_TASK_ID", "3")
            ])),
            Ok(Some(Shard { k: 3, n: 4 }))
        );
        assert_eq!(
            shard_from_env(env(&[
                ("SLURM_ARRAY_TASK_COUNT", "4"),
                ("SLURM_ARRAY_TASK_ID", "12"),
                ("SLURM_ARRAY_TASK_MIN", "10")
            ])),
            Ok(Some(Shard { k: 2, n: 4 }))
        );
        for (pairs, says) in [
            (
                &[("SLURM_ARRAY_TASK_COUNT", "4")][..],
                "SLURM_ARRAY_TASK_ID is not set",
            ),
            (
                &[("SLURM_ARRAY_TASK_ID", "1")][..],
                "SLURM_ARRAY_TASK_ID = \"1\" is set, but SLURM_ARRAY_TASK_COUNT is not",
            ),
            (
                &[("SLURM_ARRAY_TASK_MIN", "0")][..],
                "SLURM_ARRAY_TASK_MIN = \"0\" is set, but SLURM_ARRAY_TASK_COUNT is not",
            ),
            (
                &[
                    ("SLURM_ARRAY_TASK_COUNT", "four"),
                    ("SLURM_ARRAY_TASK_ID", "0"),
                ][..],
                "SLURM_ARRAY_TASK_COUNT = \"four\"",
            ),
            (
                &[
                    ("SLURM_ARRAY_TASK_COUNT", "4"),
                    ("SLURM_ARRAY_TASK_ID", "4"),
                ][..],
                "must be 0 to COUNT - 1",
            ),
            (
                &[
                    ("SLURM_ARRAY_TASK_COUNT", "4"),
                    ("SLURM_ARRAY_TASK_ID", "1"),
                    ("SLURM_ARRAY_TASK_MIN", "2"),
                ][..],
                "must be 0 to COUNT - 1",
            ),
        ] {
            let pairs: &'static [(&str, &str)] = pairs;
            let err = shard_from_env(env(pairs)).expect_err(says);
            assert!(err.contains(says), "{err}");
        }
    }

    /// Key paths into the scenario's JSON form, with list elements.
    #[test]
    fn lookup_follows_key_paths() {
        let doc = serde_json::json!({"plant": {"b0": 4940.0}, "d": {"terms": [{"std": 1.0}, {"std": 2.0}]}});
        assert_eq!(lookup(&doc, "plant.b0"), Some(&serde_json::json!(4940.0)));
        assert_eq!(
            lookup(&doc, "d.terms[1].std"),
            Some(&serde_json::json!(2.0))
        );
        assert_eq!(lookup(&doc, "d.terms[2].std"), None);
        assert_eq!(lookup(&doc, "plant.b00"), None);
    }

    /// FNV-1a's published test values.
    #[test]
    fn fnv1a_matches_its_test_values() {
        assert_eq!(fnv1a(b""), 0xCBF2_9CE4_8422_2325);
        assert_eq!(fnv1a(b"a"), 0xAF63_DC4C_8601_EC8C);
        assert_eq!(fnv1a(b"foobar"), 0x8594_4171_F739_67E8);
    }
}
