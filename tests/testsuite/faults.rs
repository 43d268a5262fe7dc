//! Sensor and actuator faults (`[sensor.faults]`, `[actuator.faults]`) end to end: the shipped
//! `configs/faults.toml` run by the binary with every controller, its metrics' fault counts
//! against the counts its settings imply, its traces row by row, and bad fault settings.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use crate::support::{configs, text, usm};

fn faults_toml() -> PathBuf {
    configs().join("faults.toml")
}

// The settings of configs/faults.toml, restated: the test checks the program against them.
const TS: f64 = 1e-4;
const DURATION: f64 = 5.0;
const U_LIMIT: f64 = 10.0;
const STUCK: (f64, f64) = (1.5, 0.02);
const SATURATED: (f64, f64, f64) = (2.5, 0.002, 10.0);
const DEAD: (f64, f64) = (3.5, 0.01);
const SPIKE_RATE: f64 = 1e-3;
const SPIKE_AMPLITUDE: f64 = 0.05;
const NAN_RATE: f64 = 1e-3;
const MISSING_RATE: f64 = 1e-3;

// The trace's fault bits.
const BIT_STUCK: u64 = 1;
const BIT_SPIKE: u64 = 2;
const BIT_NAN: u64 = 4;
const BIT_MISSING: u64 = 8;
const BIT_SATURATED: u64 = 16;
const BIT_DEAD: u64 = 32;
const BIT_FAULT_INPUT: u64 = 64;

/// A CSV trace: its header and its rows as text cells.
struct Csv {
    columns: HashMap<String, usize>,
    rows: Vec<Vec<String>>,
}

impl Csv {
    fn read(path: &Path) -> Self {
        let text = std::fs::read_to_string(path).expect("the CSV trace");
        let mut lines = text.lines();
        let columns = lines
            .next()
            .expect("a header")
            .split(',')
            .enumerate()
            .map(|(i, name)| (name.to_owned(), i))
            .collect();
        let rows = lines
            .map(|l| l.split(',').map(str::to_owned).collect())
            .collect();
        Self { columns, rows }
    }

    fn cell<'a>(&self, row: &'a [String], name: &str) -> &'a str {
        &row[*self
            .columns
            .get(name)
            .unwrap_or_else(|| panic!("no column {name}"))]
    }

    fn number(&self, row: &[String], name: &str) -> f64 {
        let cell = self.cell(row, name);
        cell.parse()
            .unwrap_or_else(|_| panic!("{name}: {cell:?} is not a number"))
    }

    fn bits(&self, row: &[String]) -> u64 {
        self.cell(row, "faults").parse().expect("an integer")
    }
}

/// Runs `configs/faults.toml` with `controller` and a CSV trace in `dir`; returns the run's
/// `--json` report and the trace.
fn run(controller: &str, dir: &Path, extra: &[&str]) -> (serde_json::Value, Csv) {
    let file = faults_toml();
    let csv = format!("{controller}.csv");
    let mcap = format!("{controller}.mcap");
    let mut args = vec![
        "run",
        file.to_str().expect("utf-8"),
        "--controller",
        controller,
        "-o",
        &mcap,
        "--csv",
        &csv,
        "--json",
    ];
    args.extend(extra);
    let out = usm(&args, dir);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let stderr = text(&out.stderr);
    assert!(
        stderr.contains("warning:") && stderr.contains("safe value"),
        "the lost samples are reported: {stderr}"
    );
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    (report, Csv::read(&dir.join(csv)))
}

/// Samples of an interval `(t0, duration)`: `duration / Ts`, exactly.
fn samples_of(duration: f64) -> u64 {
    (duration / TS).round() as u64
}

/// Whether a binomial count of `n` trials at probability `p` is within 5 standard deviations
/// `sqrt(n p (1 - p))` of its mean `n p` (a false alarm about once in 1.7 million runs; the
/// seed is fixed, so the test is deterministic).
fn within_binomial(count: u64, n: u64, p: f64) -> bool {
    let (n, k) = (n as f64, count as f64);
    let sigma = (n * p * (1.0 - p)).sqrt();
    (k - n * p).abs() <= 5.0 * sigma
}

/// The metrics count each fault kind: the interval faults exactly `duration / Ts` samples, the
/// seeded ones within a binomial bound of their rates; the controllers' safe outputs are the
/// lost samples (NaN or missing), and the trace's fault bits agree with the counts row by row.
#[test]
fn faults_toml_counts_each_fault_as_its_settings_imply() {
    let dir = tempfile::tempdir().expect("temp dir");
    let (report, csv) = run("ismc-nn", dir.path(), &[]);
    let m = &report["metrics"];
    let n = (DURATION / TS).round() as u64 + 1;
    assert_eq!(m["samples"], n);
    let count = |name: &str| {
        m["fault_samples"][name]
            .as_u64()
            .unwrap_or_else(|| panic!("fault_samples.{name} in {m}"))
    };
    assert_eq!(count("stuck_samples"), samples_of(STUCK.1));
    assert_eq!(count("actuator_saturated"), samples_of(SATURATED.1));
    assert_eq!(count("actuator_dead"), samples_of(DEAD.1));
    let (nan, missing, spikes) = (
        count("sensor_nan"),
        count("sensor_missing"),
        count("spikes"),
    );
    assert!(within_binomial(nan, n, NAN_RATE), "sensor_nan {nan}");
    assert!(
        within_binomial(missing, n, MISSING_RATE),
        "sensor_missing {missing}"
    );
    // A spike on a lost sample never arrives: p = rate (1 - nan_rate - missing_rate).
    let p_spike = SPIKE_RATE * (1.0 - NAN_RATE - MISSING_RATE);
    assert!(within_binomial(spikes, n, p_spike), "spikes {spikes}");
    assert_eq!(
        m["faults"].as_u64(),
        Some(nan + missing),
        "the controller outputs its safe value at each lost sample, and only there"
    );

    // Row by row: the bits, the times of the interval faults, what each fault did.
    assert_eq!(csv.rows.len() as u64, n);
    let mut bit_counts = HashMap::new();
    let inside = |t: f64, (t0, d): (f64, f64)| t >= t0 - TS / 2.0 && t < t0 + d - TS / 2.0;
    // The true position at the previous row: the exact sensor's reading there.
    let mut previous_x = f64::NAN;
    let mut held = None;
    for row in &csv.rows {
        let bits = csv.bits(row);
        for bit in [1, 2, 4, 8, 16, 32, 64, 128] {
            *bit_counts.entry(bit).or_insert(0u64) += u64::from(bits & bit != 0);
        }
        let t = csv.number(row, "t");
        assert_eq!(bits & BIT_STUCK != 0, inside(t, STUCK), "t = {t}");
        assert_eq!(
            bits & BIT_SATURATED != 0,
            inside(t, (SATURATED.0, SATURATED.1)),
            "t = {t}"
        );
        assert_eq!(bits & BIT_DEAD != 0, inside(t, DEAD), "t = {t}");
        let u = csv.number(row, "u");
        if bits & BIT_SATURATED != 0 {
            assert_eq!(u, SATURATED.2, "t = {t}");
        }
        if bits & BIT_DEAD != 0 {
            assert_eq!(u, 0.0, "t = {t}");
        }
        let lost = bits & (BIT_NAN | BIT_MISSING) != 0;
        assert_eq!(bits & BIT_FAULT_INPUT != 0, lost, "t = {t}");
        match csv.cell(row, "x_meas") {
            "" => assert!(bits & BIT_MISSING != 0, "t = {t}: no sample, no x_meas"),
            "NaN" => assert!(bits & BIT_NAN != 0, "t = {t}"),
            _ if bits & BIT_STUCK != 0 && !lost => {
                // The encoder holds one reading (plus a spike, if one came).
                let x = csv.number(row, "x_meas");
                let spike = if bits & BIT_SPIKE != 0 {
                    SPIKE_AMPLITUDE
                } else {
                    0.0
                };
                let h = *held.get_or_insert(previous_x);
                assert!(
                    (x - h).abs() == 0.0 || ((x - h).abs() - spike).abs() < 1e-12,
                    "t = {t}: {x} vs held {h}"
                );
            }
            _ => {
                // An exact sensor: the true position, or it plus or minus a spike.
                let (x, x_true) = (csv.number(row, "x_meas"), csv.number(row, "x"));
                let expected = if bits & BIT_SPIKE != 0 {
                    SPIKE_AMPLITUDE
                } else {
                    0.0
                };
                assert!(
                    ((x - x_true).abs() - expected).abs() < 1e-12,
                    "t = {t}: x_meas {x}, x {x_true}"
                );
            }
        }
        if bits & BIT_STUCK == 0 {
            held = None;
        }
        previous_x = csv.number(row, "x");
    }
    for (bit, name) in [
        (BIT_STUCK, "stuck_samples"),
        (BIT_SPIKE, "spikes"),
        (BIT_NAN, "sensor_nan"),
        (BIT_MISSING, "sensor_missing"),
        (BIT_SATURATED, "actuator_saturated"),
        (BIT_DEAD, "actuator_dead"),
    ] {
        assert_eq!(bit_counts[&bit], count(name), "{name}");
    }
    assert_eq!(bit_counts[&BIT_FAULT_INPUT], nan + missing);
}

/// Under every fault, every controller's command stays finite and inside its limits
/// (+-10 V, the actuator's), and at a lost sample it is the default safe value, 0 V.
#[test]
fn every_controller_stays_bounded_under_every_fault() {
    let dir = tempfile::tempdir().expect("temp dir");
    for controller in ["ismc-nn", "ismc", "pid"] {
        let (report, csv) = run(controller, dir.path(), &[]);
        let mut seen = 0u64;
        for row in &csv.rows {
            let u_cmd = csv.number(row, "u_cmd");
            let t = csv.number(row, "t");
            assert!(
                u_cmd.is_finite() && u_cmd.abs() <= U_LIMIT,
                "{controller}: u_cmd {u_cmd} at t = {t}"
            );
            let bits = csv.bits(row);
            seen |= bits;
            if bits & BIT_FAULT_INPUT != 0 {
                assert_eq!(u_cmd, 0.0, "{controller}: the safe value at t = {t}");
            }
        }
        assert_eq!(
            seen & 63,
            63,
            "{controller}: every kind of fault happened in the run"
        );
        assert!(report["metrics"]["u_max"].as_f64().expect("u_max") <= U_LIMIT);
    }
}

/// At a sample where the controller output its safe value, the values it did not compute
/// (`sigma1`, `theta`, `v_est`, `f_nn`) are missing: null in the MCAP trace's JSON, empty in
/// the CSV, not zeros; everywhere else they are numbers.
#[test]
fn values_not_computed_at_a_fault_sample_are_missing_not_zero() {
    let dir = tempfile::tempdir().expect("temp dir");
    let (_, csv) = run(
        "ismc-nn",
        dir.path(),
        &[
            "--set",
            "sensor.measure_velocity=false",
            "--set",
            "controller.ismc-nn.velocity={ estimated = { cutoff_hz = 800.0 } }",
        ],
    );
    let computed = ["sigma1", "theta", "v_est", "f_nn"];
    let mut faulted = 0;
    for row in &csv.rows {
        let safe = csv.bits(row) & BIT_FAULT_INPUT != 0;
        faulted += usize::from(safe);
        for name in computed {
            let cell = csv.cell(row, name);
            if safe {
                assert_eq!(cell, "", "{name} at t = {}", csv.cell(row, "t"));
            } else {
                assert!(
                    cell.parse::<f64>().is_ok_and(f64::is_finite),
                    "{name}: {cell}"
                );
            }
        }
        // km and W are the controller's state, real at every sample.
        assert!(csv.number(row, "km").is_finite());
    }
    assert!(faulted > 50, "the run has lost samples: {faulted}");

    let bytes = std::fs::read(dir.path().join("ismc-nn.mcap")).expect("the MCAP trace");
    let mut nulls = 0;
    for message in mcap::MessageStream::new(&bytes).expect("an MCAP file") {
        let message = message.expect("a message");
        if message.channel.topic != "/usm/step" {
            continue;
        }
        let value: serde_json::Value = serde_json::from_slice(&message.data).expect("JSON");
        let safe = value["faults"].as_u64().unwrap_or(0) & BIT_FAULT_INPUT != 0;
        for name in computed {
            let field = value.get(name).expect("present at every sample");
            if safe {
                assert!(field.is_null(), "{name}: {field}");
            } else {
                assert!(field.is_f64(), "{name}: {field}");
            }
        }
        nulls += usize::from(safe);
    }
    assert_eq!(nulls, faulted, "the two traces agree");
}

/// The same seed gives the same trace bytes; another seed, other spikes and lost samples.
#[test]
fn faults_are_deterministic_under_the_seed() {
    let dir = tempfile::tempdir().expect("temp dir");
    let file = faults_toml();
    let file = file.to_str().expect("utf-8");
    let mut traces = Vec::new();
    for (name, seed) in [("a", "8"), ("b", "8"), ("c", "9")] {
        let csv = format!("{name}.csv");
        let set = format!("seed={seed}");
        let out = usm(
            &["run", file, "--no-trace", "--csv", &csv, "--set", &set],
            dir.path(),
        );
        assert!(out.status.success(), "{}", text(&out.stderr));
        traces.push(std::fs::read(dir.path().join(csv)).expect("written"));
    }
    assert!(traces[0] == traces[1], "the same seed, the same bytes");
    assert!(traces[0] != traces[2], "another seed, another trace");
}

/// Bad fault settings are refused before any run (exit 2), naming the key, what was found and
/// what is expected.
#[test]
fn bad_fault_settings_are_refused_with_the_key() {
    let dir = tempfile::tempdir().expect("temp dir");
    let file = faults_toml();
    let file = file.to_str().expect("utf-8");
    for (set, key, expected) in [
        (
            "sensor.faults.spikes.rate=1.5",
            "sensor.faults.spikes.rate",
            "[0, 1]",
        ),
        (
            "sensor.faults.spikes.amplitude=-1.0",
            "sensor.faults.spikes.amplitude",
            "> 0",
        ),
        (
            "sensor.faults.dropouts={ nan_rate = 0.7, missing_rate = 0.5 }",
            "sensor.faults.dropouts.missing_rate",
            "at most 1 - nan_rate",
        ),
        (
            "sensor.faults.stuck=[{ t0 = 4.99, duration = 0.5 }]",
            "sensor.faults.stuck[0].duration",
            "end of the run",
        ),
        (
            "actuator.faults.saturated=[{ t0 = 1.0, duration = 0.01, u = 12.0 }]",
            "actuator.faults.saturated[0].u",
            "inside the actuator's limits",
        ),
        (
            "actuator.faults.dead=[{ t0 = 2.5, duration = 0.01 }]",
            "actuator.faults.dead[0].t0",
            "does not overlap",
        ),
        (
            "sensor.faults.spikes={ rate = 0.1, amplitude = 1.0, sign = 1 }",
            "sign",
            "",
        ),
        (
            "sensor.faults.spikes=0.1",
            "sensor.faults.spikes",
            "{ rate = ..., amplitude = ... }",
        ),
    ] {
        let out = usm(&["check", file, "--set", set], dir.path());
        let stderr = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{set}: {stderr}");
        assert!(
            stderr.contains(key) && stderr.contains(expected),
            "{set}: {stderr}"
        );
        assert!(!stderr.contains("panicked"), "{stderr}");
    }
}

/// With `fault = "hold"` a controller repeats its last output at a lost sample, instead of 0 V.
#[test]
fn hold_repeats_the_last_output_at_a_lost_sample() {
    let dir = tempfile::tempdir().expect("temp dir");
    for (controller, section) in [("ismc-nn", "ismc-nn"), ("pid", "pid")] {
        let set = format!("controller.{section}.fault=\"hold\"");
        let (_, csv) = run(controller, dir.path(), &["--set", &set]);
        let mut held = 0;
        let mut previous = 0.0;
        for row in &csv.rows {
            let u_cmd = csv.number(row, "u_cmd");
            if csv.bits(row) & BIT_FAULT_INPUT != 0 {
                assert_eq!(
                    u_cmd,
                    previous,
                    "{controller} at t = {}",
                    csv.cell(row, "t")
                );
                held += usize::from(u_cmd != 0.0);
            }
            previous = u_cmd;
        }
        assert!(held > 50, "{controller}: held non-zero outputs {held}");
    }
}

/// A fault interval that starts far beyond the run is refused with its numbers as a person
/// reads them: `t0 = 1e300 s`, not the three hundred digits of its plain decimal form.
#[test]
fn a_far_fault_start_is_named_in_exponent_form() {
    let dir = tempfile::tempdir().expect("temp dir");
    let file = faults_toml();
    let set = "actuator.faults.dead=[{ t0 = 1e300, duration = 0.01 }]";
    let out = usm(
        &["check", file.to_str().expect("utf-8"), "--set", set],
        dir.path(),
    );
    let stderr = text(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("actuator.faults.dead[0]"), "{stderr}");
    assert!(stderr.contains("t0 = 1e300 s"), "{stderr}");
    assert!(!stderr.contains("00000000"), "{stderr}");
}
