//! What the tool prints from its inputs: no control character of a scenario's name (or of any
//! other text it quotes) reaches the terminal, where it could colour it, ring its bell or forge
//! a line of output.

use crate::support::{MINIMAL_SCENARIO, text, usm};

/// A name with an escape sequence, a bell, a carriage return and a line feed.
const NAME: &str = r#"name = "pa\u001b[31mRED\u0007per\r\nfake: line""#;

/// Whether `bytes` hold a control character other than a line feed or a tab.
fn has_control(bytes: &[u8]) -> bool {
    text(bytes)
        .chars()
        .any(|c| c.is_control() && c != '\n' && c != '\t')
}

#[test]
fn control_characters_of_the_name_are_printed_escaped() {
    let dir = tempfile::tempdir().expect("temp dir");
    let scenario = format!("{NAME}\n{MINIMAL_SCENARIO}[controller.pid]\npreset = \"paper\"\n");
    std::fs::write(dir.path().join("s.toml"), scenario).expect("write");
    for args in [
        &["run", "s.toml", "--no-trace"][..],
        &["compare", "s.toml"][..],
        &["sweep", "s.toml", "--samples", "2"][..],
        &[
            "sweep",
            "s.toml",
            "--samples",
            "2",
            "--vary",
            "plant.b0=uniform(-5%, 5%)",
        ][..],
    ] {
        let out = usm(args, dir.path());
        assert_eq!(
            out.status.code(),
            Some(0),
            "{args:?}: {}",
            text(&out.stderr)
        );
        assert!(
            !has_control(&out.stdout),
            "{args:?}: {:?}",
            text(&out.stdout)
        );
        assert!(
            !has_control(&out.stderr),
            "{args:?}: {:?}",
            text(&out.stderr)
        );
        let stdout = text(&out.stdout);
        assert!(
            stdout.contains(r"pa\u{1b}[31mRED\u{7}per\r\nfake: line"),
            "{args:?}: {stdout}"
        );
        // no line of the output starts with the forged text
        assert!(
            !stdout.lines().any(|l| l.starts_with("fake: line")),
            "{args:?}"
        );
    }
}

fn paper_in(dir: &std::path::Path) {
    crate::support::copy_shipped("paper.toml", dir, "p.toml");
}

/// Extreme numbers are printed in exponent form (Rust's `{}` writes 1e-300 as 300 digits), and
/// the `# composite = (unset: ...)` line of `check` keeps its whole text, parentheses and all.
#[test]
fn numbers_are_short_and_check_lines_whole() {
    let dir = tempfile::tempdir().expect("temp dir");
    paper_in(dir.path());
    let out = usm(
        &[
            "check",
            "p.toml",
            "--set",
            "duration=1e-300",
            "--set",
            "plant.b0=-1e300",
        ],
        dir.path(),
    );
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let (stdout, stderr) = (text(&out.stdout), text(&out.stderr));
    assert!(
        stdout.lines().any(|l| l.starts_with("duration = 1e-300")),
        "{stdout}"
    );
    assert!(stdout.contains("b0 = -1e300"), "{stdout}");
    assert!(stderr.contains("(duration = 1e-300 s)"), "{stderr}");
    for line in stdout.lines().chain(stderr.lines()) {
        assert!(!line.contains("00000000000000000000"), "{line}");
    }
    // the value printed reads back as the same number
    std::fs::write(dir.path().join("back.toml"), &stdout).expect("write");
    let again = usm(&["check", "back.toml", "--json"], dir.path());
    assert_eq!(again.status.code(), Some(0), "{}", text(&again.stderr));
    let json: serde_json::Value = serde_json::from_slice(&again.stdout).expect("json");
    assert_eq!(json["duration"], 1e-300);
    let out = usm(&["check", "p.toml"], dir.path());
    let stdout = text(&out.stdout);
    let line = stdout
        .lines()
        .find(|l| l.starts_with("# composite = "))
        .expect("the composite line");
    assert_eq!(
        line.matches('(').count(),
        line.matches(')').count(),
        "{line}"
    );
    assert!(line.ends_with(')'), "{line}");
}

/// Smaller messages: a distribution with no numbers says none; a seed beyond TOML's integers
/// says so (not "the text"); an empty shard says it ran nothing; a long first line is quoted
/// briefly; `merge -o -` writes to stdout, not to a file named `-`.
#[test]
fn smaller_messages_say_what_happened() {
    let dir = tempfile::tempdir().expect("temp dir");
    let d = dir.path();
    paper_in(d);
    let out = usm(&["sweep", "p.toml", "--vary", "plant.b0=uniform()"], d);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        text(&out.stderr).contains("takes two numbers, found none"),
        "{}",
        text(&out.stderr)
    );
    let out = usm(
        &["check", "p.toml", "--set", "seed=18446744073709551616"],
        d,
    );
    assert_eq!(out.status.code(), Some(2));
    let err = text(&out.stderr);
    assert!(
        err.contains("beyond the largest whole number") && !err.contains("the text"),
        "{err}"
    );
    let short = ["--set", "duration=0.01", "--set", "metrics.t_settle=0.005"];
    let out = usm(
        &[
            &["sweep", "p.toml", "--samples", "2", "--shard", "0/4"][..],
            &short,
        ]
        .concat(),
        d,
    );
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let stdout = text(&out.stdout);
    assert!(
        stdout.contains("this part of the sweep is empty"),
        "{stdout}"
    );
    assert!(!stdout.contains("each diverged or failed"), "{stdout}");
    std::fs::write(
        d.join("long.csv"),
        format!("# usm-cli sweep {}\n", "z".repeat(500_000)),
    )
    .expect("write");
    let out = usm(&["merge", "long.csv", "-o", "o.csv"], d);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        out.stderr.len() < 1000,
        "{} bytes of stderr",
        out.stderr.len()
    );
    assert!(
        text(&out.stderr).contains("(500016 characters)"),
        "{}",
        text(&out.stderr)
    );
    for (k, name) in [("0/2", "a.csv"), ("1/2", "b.csv")] {
        let out = usm(
            &[
                &[
                    "sweep",
                    "p.toml",
                    "--samples",
                    "2",
                    "--shard",
                    k,
                    "--csv",
                    name,
                ][..],
                &short,
            ]
            .concat(),
            d,
        );
        assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    }
    let out = usm(&["merge", "a.csv", "b.csv", "-o", "-"], d);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    assert!(!d.join("-").exists());
    assert!(
        text(&out.stdout).starts_with("# usm-cli sweep "),
        "{}",
        text(&out.stdout)
    );
    assert!(text(&out.stderr).contains("merged 2 shards to stdout"));
    let whole = usm(
        &[
            &["sweep", "p.toml", "--samples", "2", "--csv", "all.csv"][..],
            &short,
        ]
        .concat(),
        d,
    );
    assert_eq!(whole.status.code(), Some(0));
    assert_eq!(
        out.stdout,
        std::fs::read(d.join("all.csv")).expect("all.csv")
    );
}

/// A grid of more than 2^64 combinations says so, rather than a size of 2^64 - 1.
#[test]
fn a_grid_beyond_2_64_combinations_says_so() {
    let dir = tempfile::tempdir().expect("temp dir");
    paper_in(dir.path());
    let list = format!(
        "[{}]",
        (0..2000)
            .map(|i| i.to_string())
            .collect::<Vec<_>>()
            .join(",")
    );
    let mut scenario = std::fs::read_to_string(dir.path().join("p.toml")).expect("read");
    scenario.push_str("\n[sweep]\ngrid = true\n[sweep.vary]\n");
    for key in [
        "plant.b0", "plant.a1", "plant.a0", "plant.x0", "plant.v0", "duration",
    ] {
        scenario.push_str(&format!("\"{key}\" = \"{list}\"\n"));
    }
    std::fs::write(dir.path().join("g.toml"), scenario).expect("write");
    let out = usm(&["sweep", "g.toml"], dir.path());
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("more than 2^64 combinations"), "{err}");
    assert!(!err.contains("18446744073709551615"), "{err}");
}

/// `[sweep] controllers` takes a list of names as well as one text of them, and `describe
/// sweep` prints its default whole (a dotted key, `controller.kind`, did not end it).
#[test]
fn sweep_controllers_take_a_list_and_describe_says_the_default_whole() {
    let dir = tempfile::tempdir().expect("temp dir");
    let pid = crate::support::shipped("paper-pid.toml");
    let short = ["--set", "duration=0.01", "--set", "metrics.t_settle=0.005"];
    for (name, value) in [("list", r#"["pid"]"#), ("text", r#""pid""#)] {
        let file = format!("{name}.toml");
        std::fs::write(
            dir.path().join(&file),
            format!("{pid}\n[sweep]\nsamples = 1\ncontrollers = {value}\n"),
        )
        .expect("write");
        let out = usm(&[&["sweep", &file][..], &short].concat(), dir.path());
        assert_eq!(out.status.code(), Some(0), "{name}: {}", text(&out.stderr));
        assert!(
            text(&out.stdout).contains("1 controller (1 run)"),
            "{}",
            text(&out.stdout)
        );
    }
    std::fs::write(
        dir.path().join("bad.toml"),
        format!("{pid}\n[sweep]\ncontrollers = 5\n"),
    )
    .expect("write");
    let out = usm(&["sweep", "bad.toml"], dir.path());
    assert_eq!(out.status.code(), Some(2));
    assert!(
        text(&out.stderr).contains("as a list ([\"ismc-nn\", \"pid\"])"),
        "{}",
        text(&out.stderr)
    );
    let out = usm(&["describe", "sweep"], dir.path());
    let stdout = text(&out.stdout);
    assert!(
        stdout.contains("`controller.kind` first (as `compare`)  "),
        "{stdout}"
    );
}

/// `--vary` of a key of a composite table the scenario does not have says that every sample
/// turns the composite law on, as `--set` of such a key does.
#[test]
fn varying_a_composite_key_of_a_scenario_without_one_says_so() {
    let dir = tempfile::tempdir().expect("temp dir");
    paper_in(dir.path());
    let out = usm(
        &[
            "sweep",
            "p.toml",
            "--samples",
            "1",
            "--vary",
            "controller.ismc-nn.composite.kappa=[2]",
            "--set",
            "duration=0.01",
        ],
        dir.path(),
    );
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    assert!(
        text(&out.stderr)
            .contains("has no [controller.ismc-nn.composite] table, so each sample adds one"),
        "{}",
        text(&out.stderr)
    );
    // a scenario that has the table: no such note
    crate::support::copy_shipped("composite.toml", dir.path(), "c.toml");
    let out = usm(
        &[
            "sweep",
            "c.toml",
            "--samples",
            "1",
            "--vary",
            "controller.ismc-nn.composite.kappa=[2]",
            "--set",
            "duration=0.01",
        ],
        dir.path(),
    );
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    assert!(!text(&out.stderr).contains("so each sample adds one"));
}

/// A setting of the scenario that no variation touches, and that every sample therefore has,
/// is the scenario's error, not sample 0's.
#[test]
fn a_bad_setting_of_the_scenario_itself_is_not_blamed_on_sample_0() {
    let dir = tempfile::tempdir().expect("temp dir");
    paper_in(dir.path());
    let out = usm(
        &[
            "sweep",
            "p.toml",
            "--samples",
            "2",
            "--vary",
            "plant.a1=uniform(-5%, 5%)",
            "--set",
            "controller.ismc-nn.k1=-1",
        ],
        dir.path(),
    );
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("`controller.ismc-nn.k1`: found -1"), "{err}");
    assert!(err.contains("the scenario's own setting"), "{err}");
    assert!(!err.contains("in sample 0"), "{err}");
}

/// A whole number below its setting's least value is told that value (`sim.substeps` takes 1
/// and more), not its type's 0, and the schema says the same.
#[test]
fn a_whole_number_is_told_its_settings_least_value() {
    let dir = tempfile::tempdir().expect("temp dir");
    paper_in(dir.path());
    let out = usm(&["check", "p.toml", "--set", "sim.substeps=-1"], dir.path());
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("expected a whole number from 1 to 4294967295"),
        "{err}"
    );
    let out = usm(&["schema"], dir.path());
    let schema: serde_json::Value = serde_json::from_slice(&out.stdout).expect("the schema");
    let substeps = &schema["definitions"]["SimConfig"]["properties"]["substeps"];
    assert_eq!(substeps["minimum"], 1, "{substeps}");
}

/// The default `sim.max_speed` is twice the reference's peak speed to three significant
/// digits: the paper's sine (1 mm at 1 Hz) peaks at 2 pi mm/s, so 4 pi = 12.566... prints
/// as 12.6; a sine of 15/(2 pi) mm at 1 Hz peaks at 15 mm/s (15.000000000000002 in f64) and
/// gives 30.0, not 30.000000000000004.
#[test]
fn the_default_speed_bound_is_a_short_number() {
    let dir = tempfile::tempdir().expect("temp dir");
    paper_in(dir.path());
    let max_speed = |set: &[&str]| {
        let mut args = vec!["check", "p.toml"];
        for s in set {
            args.extend(["--set", s]);
        }
        let out = usm(&args, dir.path());
        assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
        let stdout = text(&out.stdout);
        stdout
            .lines()
            .find_map(|l| l.strip_prefix("max_speed = "))
            .map(|v| v.split_whitespace().next().unwrap_or("").to_owned())
            .expect("a max_speed line")
    };
    assert_eq!(max_speed(&[]), "12.6");
    let amplitude = format!(
        "reference.amplitude={}",
        15.0 / (2.0 * std::f64::consts::PI)
    );
    assert_eq!(max_speed(&[&amplitude]), "30.0");
    // a slow reference keeps the floor of 10 mm/s
    assert_eq!(max_speed(&["reference.amplitude=0.1"]), "10.0");
}

/// An unquoted date or time is a TOML datetime, which the reader receives as a table: the
/// message names the date, in the file and through `--set`, not "a table".
#[test]
fn a_toml_date_is_called_a_date() {
    let dir = tempfile::tempdir().expect("temp dir");
    paper_in(dir.path());
    let paper = std::fs::read_to_string(dir.path().join("p.toml")).expect("read");
    let dated: String = paper
        .lines()
        .map(|l| {
            if l.starts_with("duration") {
                "duration = 1979-05-27".to_owned()
            } else {
                l.to_owned()
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    std::fs::write(dir.path().join("d.toml"), dated).expect("write");
    let out = usm(&["check", "d.toml"], dir.path());
    assert_eq!(out.status.code(), Some(2));
    let stderr = text(&out.stderr);
    assert!(
        stderr.contains("`duration`: found the date or time 1979-05-27")
            && !stderr.contains("a table"),
        "{stderr}"
    );
    let out = usm(&["check", "p.toml", "--set", "name=07:32:00"], dir.path());
    assert_eq!(out.status.code(), Some(2));
    let stderr = text(&out.stderr);
    assert!(
        stderr.contains("`name`: found the date or time 07:32:00")
            && stderr.contains("expected text in quotes"),
        "{stderr}"
    );
    // a real table is still a table
    let out = usm(&["check", "p.toml", "--set", "duration={a=1}"], dir.path());
    assert!(
        text(&out.stderr).contains("found a table"),
        "{}",
        text(&out.stderr)
    );
}

/// Composite settings that would keep the law off are refused (a rank-1 memory, a gate above
/// what `lambda_min(Q)` can be, a filter whose pole rounds to 1) or warned about (a filter
/// slower than the run; a gate `lambda_min(Q)` cannot reach by the run's end:
/// `(1 - e^(-0.5 * 0.5)) / 0.5 = 0.44` s for forgetting 0.5 1/s over 0.5 s).
#[test]
fn composite_settings_that_keep_the_law_off_are_told() {
    let dir = tempfile::tempdir().expect("temp dir");
    crate::support::copy_shipped("composite.toml", dir.path(), "c.toml");
    let check = |set: &[&str]| {
        let mut args = vec!["check", "c.toml"];
        for s in set {
            args.extend(["--set", s]);
        }
        let out = usm(&args, dir.path());
        (out.status.code(), text(&out.stderr))
    };
    let key = "controller.ismc-nn.composite";
    for (setting, blamed, words) in [
        (
            "forgetting=1e300",
            "gate_threshold",
            "lambda_min(Q) can be, 0 ",
        ),
        (
            "gate_threshold=1e300",
            "gate_threshold",
            "lambda_min(Q) can be, 2.00005",
        ),
        ("filter_hz=1e-300", "filter_hz", "rounds to 1"),
    ] {
        let (code, stderr) = check(&[&format!("{key}.{setting}")]);
        assert_eq!(code, Some(2), "{setting}: {stderr}");
        assert!(
            stderr.contains(&format!("`{key}.{blamed}`")) && stderr.contains(words),
            "{setting}: {stderr}"
        );
    }
    let (code, stderr) = check(&[&format!("{key}.filter_hz=0.01")]);
    assert_eq!(code, Some(0), "{stderr}");
    assert!(
        stderr.contains("warning: `controller.ismc-nn.composite.filter_hz`")
            && stderr.contains("15.91549 s is longer than the run"),
        "{stderr}"
    );
    let (code, stderr) = check(&[
        "duration=0.5",
        "metrics.t_settle=0.2",
        &format!("{key}.gate_threshold=0.6"),
    ]);
    assert_eq!(code, Some(0), "{stderr}");
    assert!(
        stderr.contains("warning: `controller.ismc-nn.composite.gate_threshold`")
            && stderr.contains("at most 0.44240"),
        "{stderr}"
    );
    // the shipped settings draw neither
    let (code, stderr) = check(&[]);
    assert_eq!(code, Some(0));
    assert!(!stderr.contains("composite"), "{stderr}");
}

/// A plant gain whose reciprocal is subnormal (b0 = 8e307) is refused where the controller
/// divides by it, and the message says the model was the plant's.
#[test]
fn a_b0_whose_reciprocal_is_subnormal_is_refused() {
    let dir = tempfile::tempdir().expect("temp dir");
    paper_in(dir.path());
    let out = usm(&["check", "p.toml", "--set", "plant.b0=8e307"], dir.path());
    assert_eq!(out.status.code(), Some(2));
    let stderr = text(&out.stderr);
    assert!(
        stderr.contains("`controller.ismc-nn.model.b0`: found 8e307")
            && stderr.contains("reciprocal are normal numbers")
            && stderr.contains("so it is the plant's: `plant.b0`"),
        "{stderr}"
    );
    let out = usm(&["check", "p.toml", "--set", "plant.b0=4e307"], dir.path());
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
}
