//! What the fuzz targets share: numbers drawn the way a fuzzer finds the interesting ones, and
//! the scenario checks.

use std::path::Path;

use arbitrary::{Result, Unstructured};
use usm_scenario::parse::{self, Format, Override, ScenarioError, Source};
use usm_scenario::plan::Plan;
use usm_scenario::scenario::{ControllerKind, Scenario};

/// A number as a fuzzer should try it: sometimes any bit pattern (NaN, infinities, subnormals,
/// huge values), mostly a signed power of ten between 1e-9 and 1e9 times a mantissa, and
/// sometimes a small integer (0, 1, -1, ...), so that both valid settings and every edge are
/// reached quickly.
pub fn num(u: &mut Unstructured<'_>) -> Result<f64> {
    Ok(match u.int_in_range(0u8..=7)? {
        0 => f64::from_bits(u.arbitrary()?),
        1 => f64::from(u.int_in_range(-3i8..=3)?),
        2 => [
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::MAX,
            f64::MIN_POSITIVE,
            -0.0,
        ][usize::from(u.int_in_range(0u8..=5)?)],
        _ => {
            let exponent = f64::from(u.int_in_range(-9i8..=9)?);
            let mantissa = 1.0 + f64::from(u.arbitrary::<u16>()?) / 7282.0; // [1, 10)
            let sign = if u.arbitrary()? { -1.0 } else { 1.0 };
            sign * mantissa * 10f64.powf(exponent)
        }
    })
}

/// A positive number in `[lo, hi]`, log-uniform (for settings that must be valid).
pub fn log_in(u: &mut Unstructured<'_>, lo: f64, hi: f64) -> Result<f64> {
    let f = f64::from(u.arbitrary::<u16>()?) / f64::from(u16::MAX);
    Ok(lo * (hi / lo).powf(f))
}

/// A number in `[lo, hi]`, uniform.
pub fn in_range(u: &mut Unstructured<'_>, lo: f64, hi: f64) -> Result<f64> {
    let f = f64::from(u.arbitrary::<u16>()?) / f64::from(u16::MAX);
    Ok(lo + (hi - lo) * f)
}

/// Builds every part of a parsed scenario for each controller kind, as `usm-cli check` does
/// (no simulation); `base_dir` is where a relative CSV reference path starts. Whatever the
/// scenario, this must return, never panic; when the scenario checks, its JSON form (what
/// `check --json` prints and a trace stores) must parse back to the same scenario.
pub fn check_all(scenario: &Scenario, source: &Source, base_dir: &Path) {
    {
        let mut any_ok = false;
        for kind in [
            ControllerKind::IsmcNn,
            ControllerKind::Ismc,
            ControllerKind::Pid,
        ] {
            if let Err(e) = Plan::new(scenario, source, kind, base_dir) {
                assert_readable(&e);
            } else {
                any_ok = true;
            }
        }
        if any_ok {
            let json = serde_json::to_string(scenario)
                .unwrap_or_else(|e| panic!("a checked scenario serializes: {e}"));
            let back = parse::parse(json.as_bytes(), Format::Json, &[])
                .unwrap_or_else(|e| panic!("a checked scenario's JSON parses back: {e}\n{json}"));
            // the same node count too: it is the variant of the ISMC-NN section
            assert!(
                back.scenario == *scenario,
                "the JSON form of a checked scenario parses to another scenario:\n{json}"
            );
        }
    }
}

/// An error message must say something.
pub fn assert_readable(e: &ScenarioError) {
    assert!(
        !e.to_string().trim().is_empty(),
        "an empty error message: {e:?}"
    );
}

/// Whether the text names a device, a process file or a FIFO-like path, which a CSV reference
/// could then read without end (a size limit on input files is the runner's, not the parser's).
pub fn names_a_special_file(bytes: &[u8]) -> bool {
    let text = String::from_utf8_lossy(bytes);
    ["/dev", "/proc", "/sys", "\\u", "\\U"]
        .iter()
        .any(|p| text.contains(p))
}

/// Parses `bytes` as a scenario in `format` with `overrides` and checks it.
pub fn check_bytes(bytes: &[u8], format: Format, overrides: &[Override]) {
    if names_a_special_file(bytes)
        || overrides
            .iter()
            .any(|o| names_a_special_file(o.value.to_string().as_bytes()))
    {
        return;
    }
    let base_dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs");
    match parse::parse(bytes, format, overrides) {
        Ok(parsed) => check_all(&parsed.scenario, &parsed.source, &base_dir),
        Err(e) => assert_readable(&e),
    }
}
