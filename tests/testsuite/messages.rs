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
