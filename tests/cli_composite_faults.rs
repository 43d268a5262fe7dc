//! The composite law under actuator faults the controller is not told of: its residual is
//! formed from the commanded output, so a dead amplifier makes it off by `b0 u`, thousands of
//! mm/s^2. `residual_limit` leaves such intervals out of the memory.

mod support;
use std::path::Path;

use support::{configs, json_stdout, text, usm};

/// The amplifier gives 0 V over [3.5, 3.51) s (as in configs/faults.toml).
const DEAD: &str = "actuator.faults={ dead = [{ t0 = 3.5, duration = 0.01 }] }";

/// Runs configs/composite.toml with `set` (traced every 10th sample) and returns
/// `fit --from --at 5`'s range ratio: the learned curve's RMS error over |v| in [0, vmax]
/// against the least-squares floor there.
fn ratio_at_5_s(dir: &Path, name: &str, set: &[&str]) -> f64 {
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
    json_stdout(&out)["range"]["ratio"]
        .as_f64()
        .expect("a range ratio")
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
    let open = ratio_at_5_s(d, "open", &[DEAD]);
    let limited = ratio_at_5_s(
        d,
        "limited",
        &[DEAD, "controller.ismc-nn.composite.residual_limit=50"],
    );
    eprintln!("dead amplifier: {open:.1} x the floor without a limit, {limited:.3} x with");
    assert!(open > 100.0, "without a limit: {open}");
    assert!(limited < 1.2, "with the limit: {limited}");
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
    assert!(plain == limited, "the limit changed the trace");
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
