//! A trace changed since it was written (one byte of a sample, one byte of its scenario) is
//! refused by every command that reads one (`plot`, `fit --from`), exit 2, naming the file and
//! the record whose CRC-32 fails: as the Python `mcap` reader refuses it ("crc validation
//! failed").

use std::path::Path;

use crate::support::{MINIMAL_SCENARIO, text, usm};

/// An uncompressed trace `s.mcap` in `dir` (its samples are plain JSON in its chunk).
fn write_trace(dir: &Path) -> Vec<u8> {
    let scenario = format!("{MINIMAL_SCENARIO}[trace]\ncompression = \"none\"\n");
    std::fs::write(dir.join("s.toml"), scenario).expect("write");
    let out = usm(&["run", "s.toml", "-o", "s.mcap"], dir);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    std::fs::read(dir.join("s.mcap")).expect("the trace")
}

/// `bytes` with the first digit after the first `after` changed to another digit.
fn one_digit_changed(bytes: &[u8], after: &str) -> Vec<u8> {
    let at = bytes
        .windows(after.len())
        .position(|w| w == after.as_bytes())
        .unwrap_or_else(|| panic!("`{after}` is in the trace"))
        + after.len();
    let digit = at
        + bytes[at..]
            .iter()
            .position(u8::is_ascii_digit)
            .expect("a digit after it");
    let mut changed = bytes.to_vec();
    changed[digit] = if bytes[digit] == b'7' { b'3' } else { b'7' };
    changed
}

/// `plot` and `fit --from` of `trace` (in `dir`) exit 2 and say `said`; nothing is drawn.
fn refused(dir: &Path, said: &str) {
    for args in [
        &["plot", "bad.mcap", "-o", "figs"][..],
        &["fit", "--from", "bad.mcap"][..],
    ] {
        let out = usm(args, dir);
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains("bad.mcap"), "{args:?}: {err}");
        assert!(err.contains("CRC-32"), "{args:?}: {err}");
        assert!(err.contains(said), "{args:?}: {err}");
        assert!(!dir.join("figs").exists(), "{args:?}");
    }
}

#[test]
fn a_changed_digit_in_a_sample_fails_its_chunks_crc() {
    let dir = tempfile::tempdir().expect("temp dir");
    let bytes = write_trace(dir.path());
    // the trace as written reads
    std::fs::write(dir.path().join("bad.mcap"), &bytes).expect("write");
    let out = usm(&["plot", "bad.mcap", "-o", "figs-ok"], dir.path());
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    // the third sample's `x` (the chunk's samples are JSON objects with "x":...)
    let third = bytes
        .windows(4)
        .enumerate()
        .filter(|(_, w)| *w == b"\"x\":")
        .nth(2)
        .map(|(i, _)| i)
        .expect("three samples");
    let changed = one_digit_changed(&bytes[third..], "\"x\":");
    let mut damaged = bytes[..third].to_vec();
    damaged.extend_from_slice(&changed);
    std::fs::write(dir.path().join("bad.mcap"), damaged).expect("write");
    refused(dir.path(), "the chunk of records after its first");
}

#[test]
fn a_changed_digit_in_the_scenario_fails_the_data_sections_crc() {
    let dir = tempfile::tempdir().expect("temp dir");
    let bytes = write_trace(dir.path());
    let damaged = one_digit_changed(&bytes, "\"duration\":");
    std::fs::write(dir.path().join("bad.mcap"), damaged).expect("write");
    refused(dir.path(), "its data section");
}
