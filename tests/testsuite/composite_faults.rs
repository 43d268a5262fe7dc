//! The composite law under actuator faults the controller is not told of: its residual is
//! formed from the commanded output, so a dead amplifier makes it off by `b0 u`, thousands of
//! mm/s^2. `residual_limit` leaves such intervals out of the memory.

use std::path::Path;

use crate::support::{configs, json_stdout, mcap_messages, text, usm};

/// The amplifier gives 0 V over [3.5, 3.51) s (as in configs/faults.toml).
const DEAD: &str = "actuator.faults={ dead = [{ t0 = 3.5, duration = 0.01 }] }";

/// Runs configs/composite.toml with `set` (traced every 10th sample) and returns
/// `fit --from --at 5`'s range ratio (the learned curve's RMS error over |v| in [0, vmax]
/// against the least-squares floor there) and the trace's step records.
fn ratio_at_5_s(dir: &Path, name: &str, set: &[&str]) -> (f64, Vec<serde_json::Value>) {
    let scenario = configs().join("composite.toml");
    let mcap = dir.join(format!("{name}.mcap"));
    let mut args = vec![
        "run",
        scenario.to_str().expect("UTF-8 path"),
        "-o",
        mcap.to_str().expect("UTF-8 path"),
        "--set",
        "trace.every=10",
    ];
    for s in set {
        args.extend(["--set", s]);
    }
    let out = usm(&args, dir);
    assert_eq!(out.status.code(), Some(0), "{name}: {}", text(&out.stderr));
    let out = usm(
        &[
            "fit",
            "--from",
            mcap.to_str().expect("UTF-8 path"),
            "--at",
            "5",
            "--json",
        ],
        dir,
    );
    assert_eq!(out.status.code(), Some(0), "{name}: {}", text(&out.stderr));
    let ratio = json_stdout(&out)["range"]["ratio"]
        .as_f64()
        .expect("a range ratio");
    let bytes = std::fs::read(&mcap).expect("the trace");
    (ratio, mcap_messages(&bytes, "/usm/step"))
}

/// The times (s) of the records whose `rejected` is 1; panics on a record without the field
/// or with a value other than 0 and 1.
fn rejected_times(records: &[serde_json::Value]) -> Vec<f64> {
    records
        .iter()
        .filter(|r| match r["rejected"].as_f64() {
            Some(0.0) => false,
            Some(1.0) => true,
            // the first samples have no residual history yet: null, not computed
            None if r["rejected"].is_null() && r["t"].as_f64() == Some(0.0) => false,
            _ => panic!("rejected not 0 or 1: {r}"),
        })
        .map(|r| r["t"].as_f64().expect("t"))
        .collect()
}

/// A 10 ms dead amplifier at 3.5 s: without a limit the corrupted intervals stay in the
/// memory and the curve ends far from the friction (about 3000 times the floor); with
/// `residual_limit = 50` mm/s^2 (above the paper friction's 2.6 mm/s^2, below b0 times
/// 0.01 V) they are left out and the curve stays near the floor (1.11 times, against 1.005
/// without the fault).
#[test]
fn a_residual_limit_keeps_a_dead_amplifier_out_of_the_memory() {
    let dir = tempfile::tempdir().expect("temp dir");
    let d = dir.path();
    let (open, open_records) = ratio_at_5_s(d, "open", &[DEAD]);
    let (limited, records) = ratio_at_5_s(
        d,
        "limited",
        &[DEAD, "controller.ismc-nn.composite.residual_limit=50"],
    );
    eprintln!("dead amplifier: {open:.1} x the floor without a limit, {limited:.3} x with");
    assert!(open > 100.0, "without a limit: {open}");
    assert!(limited < 1.2, "with the limit: {limited}");
    // the trace says which intervals were left out: without a limit it has no such field;
    // with it, every sample of the dead amplifier after its first (whose interval ended
    // before it), then the recovery's first milliseconds, whose intervals the weights also
    // miss by more than the limit, and nothing else
    assert!(
        open_records.iter().all(|r| r.get("rejected").is_none()),
        "a rejected field without a limit"
    );
    let rejected = rejected_times(&records);
    eprintln!("rejected records (every 10th sample): {rejected:?}");
    let during: Vec<f64> = records
        .iter()
        .filter_map(|r| r["t"].as_f64())
        .filter(|t| (3.5005..3.5095).contains(t))
        .collect();
    assert_eq!(during.len(), 9, "records of the fault: {during:?}");
    assert!(
        during.iter().all(|t| rejected.contains(t)),
        "a sample of the fault taken: {rejected:?}"
    );
    assert!(
        rejected.iter().all(|&t| (3.5..3.53).contains(&t)),
        "a record rejected away from the fault: {rejected:?}"
    );
}

/// Without a fault the limit takes nothing away: the trace is the same, byte for byte, as
/// without it (the prediction error of the paper scenario stays below 50 mm/s^2).
#[test]
fn a_limit_no_interval_reaches_changes_nothing() {
    let dir = tempfile::tempdir().expect("temp dir");
    let d = dir.path();
    let scenario = configs().join("composite.toml");
    let csv = |name: &str, set: &[&str]| {
        let path = d.join(format!("{name}.csv"));
        let mut args = vec![
            "run",
            scenario.to_str().expect("UTF-8 path"),
            "--no-trace",
            "--csv",
            path.to_str().expect("UTF-8 path"),
            "--set",
            "duration=1",
        ];
        for s in set {
            args.extend(["--set", s]);
        }
        let out = usm(&args, d);
        assert_eq!(out.status.code(), Some(0), "{name}: {}", text(&out.stderr));
        std::fs::read(&path).expect("the CSV trace")
    };
    let plain = csv("plain", &[]);
    let limited = csv(
        "limited",
        &["controller.ismc-nn.composite.residual_limit=50"],
    );
    // the limited trace has one column more, `rejected`, just before `faults`: 0 on every
    // row (empty where the law computed nothing); without it, the bytes are the plain trace's
    let limited = String::from_utf8(limited).expect("UTF-8 CSV");
    let mut rows = limited.lines();
    let header: Vec<&str> = rows.next().expect("a header").split(',').collect();
    let column = header
        .iter()
        .position(|&h| h == "rejected")
        .expect("a rejected column");
    assert_eq!(header[column + 1], "faults", "{header:?}");
    let mut without = String::new();
    let mut taken = 0;
    for line in limited.lines() {
        let mut cells: Vec<&str> = line.split(',').collect();
        let cell = cells.remove(column);
        if cell != "rejected" {
            assert!(
                cell == "0.0" || cell.is_empty(),
                "rejected = {cell:?}: {line}"
            );
            taken += usize::from(cell == "0.0");
        }
        without.push_str(&cells.join(","));
        without.push('\n');
    }
    assert!(taken > 9000, "{taken} rows taken of 10001");
    assert!(
        plain == without.as_bytes(),
        "the limit changed the trace beyond its column"
    );
}

/// A limit that is not a positive number is refused with exit 2, naming the key.
#[test]
fn a_bad_residual_limit_is_named() {
    let dir = tempfile::tempdir().expect("temp dir");
    let d = dir.path();
    let scenario = configs().join("composite.toml");
    for bad in ["0", "-5", "\"50 mm/s^2\""] {
        let set = format!("controller.ismc-nn.composite.residual_limit={bad}");
        let out = usm(
            &[
                "check",
                scenario.to_str().expect("UTF-8 path"),
                "--set",
                &set,
            ],
            d,
        );
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{bad}: {err}");
        assert!(
            err.contains("controller.ismc-nn.composite.residual_limit"),
            "{bad}: {err}"
        );
    }
}
