//! The drive a reference needs, against the actuator's range: `check` (and every command that
//! runs) warns when eq. (1) cannot follow the reference within it.

use crate::support::{copy_shipped, text, usm};

/// The paper's sine `x_d = sin(2 pi t)` mm on plant (26) without friction and with `a0 = 0`
/// needs `u = (x_d'' + a1 x_d') / b0`, whose peak is `A w sqrt(w^2 + a1^2) / b0` with
/// `w = 2 pi`: 0.257048 V. A drive limited to 10 % less is warned about, with the numbers; one
/// 10 % wider is not.
#[test]
fn a_reference_beyond_the_drive_is_warned_about_and_one_within_is_not() {
    let dir = tempfile::tempdir().expect("temp dir");
    copy_shipped("paper.toml", dir.path(), "p.toml");
    let w = 2.0 * std::f64::consts::PI;
    let peak = w * (w * w + 202.0_f64 * 202.0).sqrt() / 4940.0;
    assert!((peak - 0.257_048).abs() < 1e-6, "{peak}");
    let check = |u_max: f64| {
        let out = usm(
            &[
                "check",
                "p.toml",
                "--set",
                "plant.a0=0",
                "--set",
                "plant.friction={ model = \"none\" }",
                "--set",
                &format!("actuator.u_max={u_max}"),
                "--set",
                &format!("actuator.u_min={}", -u_max),
            ],
            dir.path(),
        );
        assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
        text(&out.stderr)
    };
    let stderr = check(0.9 * peak);
    assert!(
        stderr.contains("warning: `reference`: the plant cannot follow the reference"),
        "{stderr}"
    );
    // the drive it names is the peak, within the sampling of the run (every 0.1 ms)
    let needed: f64 = stderr
        .split(" / b0 = ")
        .nth(1)
        .and_then(|r| r.split(" V").next())
        .and_then(|n| n.trim().parse().ok())
        .expect("the drive needed");
    assert!(
        (needed.abs() - peak).abs() < 1e-5 * peak,
        "{needed} against {peak}"
    );
    assert!(
        stderr.contains("u_max") || stderr.contains("u_min"),
        "{stderr}"
    );
    let stderr = check(1.1 * peak);
    assert!(!stderr.contains("cannot follow"), "{stderr}");
    // analyze says it too: its linear loop does not see the limit
    let out = usm(
        &[
            "analyze",
            "p.toml",
            "--set",
            "actuator={ u_min = -0.2, u_max = 0.2 }",
        ],
        dir.path(),
    );
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    assert!(
        text(&out.stderr).contains("cannot follow the reference"),
        "{}",
        text(&out.stderr)
    );
}

/// The friction the drive must overcome counts: a Coulomb level of 1000 mm/s^2 (0.2 V at
/// `b0 = 4940`) on a slow sine that needs 0.05 V without it is beyond a 0.2 V drive.
#[test]
fn the_friction_counts_in_the_drive_needed() {
    let dir = tempfile::tempdir().expect("temp dir");
    copy_shipped("paper.toml", dir.path(), "p.toml");
    let check = |friction: &str| {
        let out = usm(
            &[
                "check",
                "p.toml",
                "--set",
                "reference.amplitude=0.2",
                "--set",
                "plant.friction={ model = \"stribeck\", sign = \"opposing\", alpha0 = 1000.0, alpha1 = 0.0, alpha2 = 0.0 }",
                "--set",
                "actuator={ u_min = -0.2, u_max = 0.2 }",
                "--set",
                friction,
            ],
            dir.path(),
        );
        text(&out.stderr)
    };
    assert!(check("plant.friction.alpha0=1000").contains("cannot follow"));
    assert!(!check("plant.friction.alpha0=10").contains("cannot follow"));
}

/// A run whose `u` sat at a limit for more than 1 % of its samples is marked in the table of
/// `run` (and `compare`) and counted in the sweep's summary, text and JSON; the paper's run,
/// which never reaches its +/-10 V, is not.
#[test]
fn runs_at_the_drives_limit_are_marked() {
    let dir = tempfile::tempdir().expect("temp dir");
    copy_shipped("paper.toml", dir.path(), "p.toml");
    let short = ["--set", "duration=0.5", "--set", "metrics.t_settle=0.2"];
    let limited = ["--set", "actuator={ u_min = -0.2, u_max = 0.2 }"];
    let run = |extra: &[&str]| {
        let out = usm(
            &[&["run", "p.toml", "--no-trace"], &short[..], extra].concat(),
            dir.path(),
        );
        assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
        text(&out.stdout)
    };
    let stdout = run(&limited);
    let line = stdout
        .lines()
        .find(|l| {
            l.starts_with("saturated: u sat at a limit for more than 1 % of the run (ismc-nn ")
        })
        .unwrap_or_else(|| panic!("{stdout}"));
    // the share it gives is sat_frac's (which the table rounds to 4 decimals)
    let sat_frac: f64 = stdout
        .lines()
        .find_map(|l| l.strip_prefix("sat_frac"))
        .and_then(|v| v.trim().parse().ok())
        .expect("sat_frac");
    let share: f64 = line
        .split("(ismc-nn ")
        .nth(1)
        .and_then(|r| r.split(" %").next())
        .and_then(|n| n.parse().ok())
        .expect("the share");
    assert!(
        sat_frac > 0.01 && (share / 100.0 - sat_frac).abs() <= 5e-5,
        "{line}: {sat_frac}"
    );
    assert!(
        !run(&[]).contains("saturated"),
        "the paper's run never saturates"
    );
    // --json says it as a flag, in run and compare
    let json = |args: &[&str]| -> serde_json::Value {
        let out = usm(&[args, &short[..], &["--json"]].concat(), dir.path());
        serde_json::from_slice(&out.stdout).expect("json")
    };
    assert_eq!(
        json(&[&["run", "p.toml", "--no-trace"], &limited[..]].concat())["saturated"],
        true
    );
    assert_eq!(json(&["run", "p.toml", "--no-trace"])["saturated"], false);
    assert_eq!(
        json(&[&["compare", "p.toml"], &limited[..]].concat())["results"][0]["saturated"],
        true
    );
    let out = usm(
        &[
            &["sweep", "p.toml", "--samples", "2", "--json"],
            &short[..],
            &limited[..],
        ]
        .concat(),
        dir.path(),
    );
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).expect("json");
    assert_eq!(json["controllers"][0]["saturated"], 2, "{json}");
    let out = usm(
        &[
            &["sweep", "p.toml", "--samples", "2"],
            &short[..],
            &limited[..],
        ]
        .concat(),
        dir.path(),
    );
    assert!(
        text(&out.stdout).contains(
            "saturated (u at a limit for more than 1 % of the run): ismc-nn in 2 of 2 runs"
        ),
        "{}",
        text(&out.stdout)
    );
}
