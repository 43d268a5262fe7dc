//! A sweep's plan: the scenario read once, the variations, the samples and the controllers,
//! every sample checked before any runs, then the runs in parallel.

use super::dist::{Dist, Draw, SplitMix64};
use super::error::{SweepError, interrupted};
use super::result::{RunStatus, SampleRow, SweepResult};
use super::shard::Shard;
use super::variation::{Origin, Variation, naming};
use rayon::prelude::*;
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use usm_scenario::parse::{self, Format, Override, ScenarioError};
use usm_scenario::plan::Plan as RunPlan;
use usm_scenario::scenario::{ControllerKind, Scenario, SweepSection};
use usm_sim::metrics::Metrics;
use usm_sim::runner::{self, RunError};

/// The samples of a Monte Carlo sweep when neither `--samples` nor `[sweep] samples` says.
pub const DEFAULT_SAMPLES: u64 = 100;

/// The most samples a sweep may have (a grid's product included).
pub const MAX_SAMPLES: u64 = 10_000_000;

/// The simulated time (s) of each controller's probe run in [`Plan::estimate`].
pub const PROBE_SECONDS: f64 = 0.1;

/// How long a sweep will take, about ([`Plan::estimate`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Estimate {
    /// Wall-clock time of one sample under every controller, on one thread (s).
    pub per_sample: f64,
    /// Wall-clock time of the plan's samples on `threads` threads (s).
    pub total: f64,
    /// The worker threads the estimate assumes.
    pub threads: usize,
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
    /// The CSV file the scenario's reference reads, if any (an input the sweep's outputs must
    /// not overwrite).
    pub reference: Option<PathBuf>,
    /// What the results depend on besides the scenario and the sweep's settings, one line each
    /// (in the CSV file's identity, [`super::csv`], and in [`Self::id`]): the tool's version and
    /// the content of the CSV reference.
    pub sources: Vec<String>,
    /// Settings of the scenario (after `--set`, before the variations) that are legal but
    /// almost surely a mistake, as `run` warns of them ([`usm_scenario::warnings`]).
    pub warnings: Vec<String>,
}

/// What the first parse of the scenario gives.
struct Base {
    sweep: Option<SweepSection>,
    json: serde_json::Value,
    available: Vec<ControllerKind>,
    name: String,
    reference: Option<PathBuf>,
}

impl Base {
    /// What the first parse gives of `scenario` (its name defaulting to `stem`).
    fn read(mut scenario: Scenario, stem: &str, base_dir: &Path) -> Result<Self, ScenarioError> {
        if scenario.name.is_empty() {
            scenario.name = stem.to_owned();
        }
        let json = serde_json::to_value(&scenario)
            .map_err(|e| ScenarioError::at_path("", e.to_string()))?;
        Ok(Base {
            sweep: scenario.sweep.clone(),
            json,
            available: scenario.available(),
            name: scenario.name.clone(),
            reference: scenario.reference_file(base_dir),
        })
    }
}

/// Controller names separated by commas (`ismc-nn, ismc, pid`).
fn parse_controllers(names: &str) -> Result<Vec<ControllerKind>, String> {
    names
        .split(',')
        .map(|name| {
            name.trim().parse::<ControllerKind>().map_err(|_| {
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
pub(super) fn lookup<'a>(doc: &'a serde_json::Value, key: &str) -> Option<&'a serde_json::Value> {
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
pub(super) fn fnv1a(bytes: &[u8]) -> u64 {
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
        let base_dir = file.parent().map(Path::to_owned).unwrap_or_default();
        let base = parse::parse(bytes, format, set)
            .and_then(|p| Base::read(p.scenario, &stem, &base_dir))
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
                product = product.checked_mul(len as u64).ok_or_else(|| {
                    SweepError::Usage(format!(
                        "the grid's lists multiply to more than 2^64 combinations (by `{}`, \
                         with {len} values): a grid runs every combination, and a sweep at most \
                         {MAX_SAMPLES} samples; give shorter lists, or draw at random (no grid)",
                        v.key
                    ))
                })?;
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
            match section.controllers.as_ref().map(|c| c.joined()) {
                Some(names) => parse_controllers(&names).map_err(|e| {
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
        let sources = sources(base.reference.as_deref());
        for line in &sources {
            identity.push_str(&format!("{line}\n"));
        }
        let mut warnings: Vec<String> = parse::parse(bytes, format, set)
            .map(|p| {
                usm_scenario::warnings::warnings(&p.scenario, &controllers, &base_dir)
                    .iter()
                    .map(ToString::to_string)
                    .collect()
            })
            .unwrap_or_default();
        warnings.extend(model_follows_plant(&base.json, &controllers, &variations));
        warnings.extend(composite_added(&base.json, &variations));
        Ok(Self {
            reference: base.reference,
            sources,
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

    /// The first error of the scenario itself, without the variations, under the controllers.
    fn base_error(&self) -> Option<ScenarioError> {
        parse::parse(&self.bytes, self.format, &self.set)
            .and_then(|p| {
                for &kind in &self.controllers {
                    RunPlan::new(&p.scenario, &p.source, kind, &self.base_dir)?;
                }
                Ok(())
            })
            .err()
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
        let words = err.to_string();
        let message = err.in_file(self.file.clone()).to_string();
        SweepError::Usage(match culprit {
            Some((v, value)) => format!(
                "{}: sample {i} sets `{}` = {value}, and the scenario refuses it: {message}",
                v.named(),
                v.key
            ),
            None if values.is_empty() => message,
            // the scenario's own setting, which every sample has: not the sample's fault
            None if self.base_error().is_some_and(|e| e.to_string() == words) => {
                format!(
                    "{message} (the scenario's own setting, which no variation changes: every \
                     sample has it)"
                )
            }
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
                let checked = parse::parse(&self.bytes, self.format, &overrides).and_then(|p| {
                    for &kind in &self.controllers {
                        RunPlan::new(&p.scenario, &p.source, kind, &self.base_dir)?;
                    }
                    Ok(())
                });
                progress(done.fetch_add(1, Ordering::SeqCst) as u64 + 1);
                checked.map_err(|e| self.sample_error(i, &values, e))
            })
            .find_first(Result::is_err);
        first_error.unwrap_or(Ok(()))
    }

    /// Runs one sample (`parsed`) under `kind`, without a trace: its metrics, or how its run
    /// failed; an error of the sample's scenario apart.
    fn run_sample(
        &self,
        parsed: parse::Parsed,
        kind: ControllerKind,
        stop: &AtomicBool,
    ) -> Result<Result<Metrics, RunError>, ScenarioError> {
        let parse::Parsed {
            mut scenario,
            source,
        } = parsed;
        if scenario.name.is_empty() {
            scenario.name.clone_from(&self.stem);
        }
        let plan = RunPlan::new(&scenario, &source, kind, &self.base_dir)?;
        Ok(runner::run(plan, stop).map(|outcome| outcome.metrics))
    }

    /// How long this plan's runs will take, about, on `threads` worker threads: each
    /// controller runs the first sample of the range for a probe of its duration (at most
    /// [`PROBE_SECONDS`] of simulated time), timed and scaled to the whole duration and to every
    /// sample. `None` when the first sample does not run (the check says why) or nothing is
    /// to run. A clock, not a model: the figure is this machine's.
    pub fn estimate(&self, threads: usize, stop: &AtomicBool) -> Option<Estimate> {
        let range = self.range();
        let runs = range.end - range.start;
        if runs == 0 || self.controllers.is_empty() {
            return None;
        }
        let values = self.values(range.start);
        let mut overrides = self.overrides(range.start, &values).ok()?;
        let duration = parse::parse(&self.bytes, self.format, &overrides)
            .ok()?
            .scenario
            .duration;
        if !(duration.is_finite() && duration > 0.0) {
            return None;
        }
        let probe = duration.min(PROBE_SECONDS);
        overrides.push(format!("duration={probe:e}").parse().ok()?);
        let started = std::time::Instant::now();
        for &kind in &self.controllers {
            let parsed = parse::parse(&self.bytes, self.format, &overrides).ok()?;
            self.run_sample(parsed, kind, stop).ok()?.ok()?;
        }
        let per_sample = started.elapsed().as_secs_f64() * duration / probe;
        Some(Estimate {
            per_sample,
            total: per_sample * runs.div_ceil(threads.max(1) as u64) as f64,
            threads: threads.max(1),
        })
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
                let status = parse::parse(&self.bytes, self.format, overrides)
                    .and_then(|p| self.run_sample(p, self.controllers[c], stop))
                    .map_err(|e| self.sample_error(*i, values, e))?;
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
            sources: self.sources.clone(),
            rows,
        })
    }
}

/// The lines of [`Plan::sources`]: the version of the tool that runs the samples, and the
/// content of the CSV reference at `reference` (an unreadable file is left to the check of the
/// samples, which says why at the scenario's key).
fn sources(reference: Option<&Path>) -> Vec<String> {
    let mut lines = vec![format!("built by usm-cli {}", env!("CARGO_PKG_VERSION"))];
    if let Some(bytes) = reference.and_then(|path| usm_plant::reference::read_csv_file(path).ok()) {
        lines.push(format!(
            "reference.path data: {:016x} (FNV-1a of its {} bytes)",
            fnv1a(&bytes),
            bytes.len()
        ));
    }
    lines
}

/// A note for each variation of a key of `[controller.ismc-nn.composite]` when the scenario has
/// no such table: each sample then adds one and turns the composite law on (as `--set` of such
/// a key says), every other key of it at its recommended value.
fn composite_added(scenario: &serde_json::Value, variations: &[Variation]) -> Vec<String> {
    const TABLE: &str = "controller.ismc-nn.composite";
    if lookup(scenario, TABLE).is_some_and(|v| !v.is_null()) {
        return Vec::new();
    }
    variations
        .iter()
        .filter(|v| v.key.starts_with(&format!("{TABLE}.")))
        .map(|v| {
            format!(
                "{}: the scenario has no [{TABLE}] table, so each sample adds one and turns the \
                 composite law on, every other key of it at its recommended value",
                v.named()
            )
        })
        .collect()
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
