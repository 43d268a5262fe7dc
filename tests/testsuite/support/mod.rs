//! What the end-to-end tests of `usm-cli` share: the binary, the shipped configs, running the
//! one on the other and reading what it printed.
//!
//! Each module of the test suite uses part of it (`crate::support`).

#![allow(dead_code)]

pub mod composite;
pub mod svg;

use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Output};
use std::time::{Duration, Instant};

/// A minimal valid scenario: 0.01 s of ISMC-NN with three nodes and the paper's gains, on the
/// default plant without friction, disturbance or reference settings.
pub const MINIMAL_SCENARIO: &str = r#"duration = 0.01
[controller]
kind = "ismc-nn"
[controller.ismc-nn]
k1 = 10.0
k2 = 2000.0
xi1 = 800.0
xi2 = 700.0
l = [100.0, 200.0, 200.0]
gamma = 0.1
"#;

/// The `usm-cli` binary Cargo built for the tests.
pub const BIN: &str = env!("CARGO_BIN_EXE_usm-cli");

/// The workspace's root folder.
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The shipped scenarios' folder, `configs/`.
pub fn configs() -> PathBuf {
    root().join("configs")
}

/// The text of the shipped config `name` (`paper.toml`).
pub fn shipped(name: &str) -> String {
    std::fs::read_to_string(configs().join(name)).unwrap_or_else(|e| panic!("configs/{name}: {e}"))
}

/// Copies the shipped config `name` into `dir` as `as_name`.
pub fn copy_shipped(name: &str, dir: &Path, as_name: &str) {
    std::fs::write(dir.join(as_name), shipped(name)).expect("write the copy");
}

/// The text of a page of the documentation: `README.md`, or `docs/NAME`.
pub fn doc(page: &str) -> String {
    let path = if page == "README.md" {
        root().join(page)
    } else {
        root().join("docs").join(page)
    };
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The README and every page of `docs/`, in one text.
pub fn all_docs() -> String {
    let mut pages: Vec<std::path::PathBuf> = std::fs::read_dir(root().join("docs"))
        .expect("docs/")
        .filter_map(|e| e.ok())
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|e| e == "md"))
        .collect();
    pages.sort();
    let mut text = doc("README.md");
    for page in pages {
        text.push_str(&std::fs::read_to_string(&page).expect("a docs page"));
    }
    text
}

/// `usm-cli ARGS...` run in `dir`, to its end.
pub fn usm(args: &[&str], dir: &Path) -> Output {
    Command::new(BIN)
        .args(args)
        .current_dir(dir)
        .output()
        .expect("the binary runs")
}

/// Bytes the binary printed, as text (invalid UTF-8 replaced).
pub fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

/// The names of the files in `dir`, hidden ones included (none: a failed run left nothing
/// behind).
pub fn files_in(dir: &Path) -> Vec<std::ffi::OsString> {
    std::fs::read_dir(dir)
        .expect("dir")
        .filter_map(|e| e.ok())
        .map(|e| e.file_name())
        .collect()
}

/// The `json` entry of the MCAP trace's `scenario` metadata: the scenario that ran, as JSON text.
pub fn mcap_scenario(bytes: &[u8]) -> String {
    let summary = mcap::Summary::read(bytes)
        .expect("a readable summary")
        .expect("a summary section");
    let index = summary
        .metadata_indexes
        .iter()
        .find(|m| m.name == "scenario")
        .expect("scenario metadata");
    let meta = mcap::read::metadata(bytes, index).expect("metadata");
    meta.metadata["json"].clone()
}

/// The MCAP trace's messages on `topic`, in log order, each parsed as JSON.
pub fn mcap_messages(bytes: &[u8], topic: &str) -> Vec<serde_json::Value> {
    mcap::MessageStream::new(bytes)
        .expect("an MCAP file")
        .map(|m| m.expect("a message"))
        .filter(|m| m.channel.topic == topic)
        .map(|m| serde_json::from_slice(&m.data).expect("JSON"))
        .collect()
}

/// The JSON the binary printed on stdout.
pub fn json_stdout(out: &Output) -> serde_json::Value {
    serde_json::from_slice(&out.stdout).expect("JSON on stdout")
}

/// A named pipe at `path` (mkfifo(1)).
pub fn mkfifo(path: &Path) {
    let made = Command::new("mkfifo")
        .arg(path)
        .status()
        .expect("mkfifo runs");
    assert!(made.success(), "mkfifo {}", path.display());
}

/// Waits for `child` at most `limit`: its exit status and stderr. A child still running then is
/// killed, and the test fails naming `what`.
pub fn wait_at_most(mut child: Child, limit: Duration, what: &str) -> (ExitStatus, String) {
    let started = Instant::now();
    loop {
        if let Some(status) = child.try_wait().expect("try_wait") {
            let mut err = String::new();
            if let Some(mut e) = child.stderr.take() {
                e.read_to_string(&mut err).expect("stderr");
            }
            return (status, err);
        }
        if started.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            panic!("{what}: still running after {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}
