//! `usm-cli`'s output side end to end: what it does with output paths that are not plain new
//! files (pipes, folders, sockets, symbolic links, `-`), the mode of the traces it writes,
//! signals during a run, a stdout closed under it, and write errors mid-run.

use std::io::Read;
use std::os::unix::fs::{FileTypeExt, PermissionsExt};
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use crate::support::{BIN, configs, mkfifo, text, usm, wait_at_most};

fn paper() -> String {
    configs()
        .join("paper.toml")
        .to_str()
        .expect("utf-8")
        .to_owned()
}

/// The names of the entries in `dir`, sorted.
fn names(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .expect("dir")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

/// A duration long enough that simulating it takes far longer than any test: a refusal that
/// comes back at once came before the simulation.
const FOREVER: &str = "duration=50000";

/// Few enough records for that duration to stay inside the trace's size limit (5e5 records).
const SPARSE: &str = "trace.every=1000";

/// An existing output path that is not a regular file (a named pipe, a folder, a socket, a
/// symbolic link to a pipe) is refused with exit 1 before anything is simulated, named with
/// what it is, and left as it was.
#[test]
fn an_output_that_is_not_a_regular_file_is_refused_and_left_untouched() {
    let dir = tempfile::tempdir().expect("temp dir");
    let d = dir.path();
    mkfifo(&d.join("pipe"));
    std::fs::create_dir(d.join("folder")).expect("mkdir");
    let _socket = std::os::unix::net::UnixListener::bind(d.join("sock")).expect("socket");
    std::os::unix::fs::symlink("pipe", d.join("to-pipe")).expect("symlink");
    let before = names(d);
    for (flag, path, what) in [
        ("-o", "pipe", "named pipe"),
        ("--csv", "pipe", "named pipe"),
        ("-o", "folder", "folder"),
        ("--csv", "folder", "folder"),
        ("-o", "sock", "socket"),
        ("--csv", "to-pipe", "named pipe"),
    ] {
        let child = Command::new(BIN)
            .args([
                "run",
                &paper(),
                flag,
                path,
                "--set",
                FOREVER,
                "--set",
                SPARSE,
            ])
            .current_dir(d)
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .expect("the binary runs");
        let (status, err) = wait_at_most(child, Duration::from_secs(60), path);
        assert_eq!(status.code(), Some(1), "{flag} {path}: {err}");
        assert!(
            err.contains(path) && err.contains(what) && err.contains("not a regular file"),
            "{flag} {path}: {err}"
        );
        assert!(!err.contains(".tmp"), "{err}");
        assert_eq!(names(d), before, "{flag} {path}");
        let meta = |p: &str| std::fs::symlink_metadata(d.join(p)).expect("still there");
        assert!(meta("pipe").file_type().is_fifo());
        assert!(meta("folder").is_dir());
        assert!(meta("sock").file_type().is_socket());
        assert!(meta("to-pipe").file_type().is_symlink());
        assert_eq!(names(&d.join("folder")), Vec::<String>::new());
    }
}

/// A symbolic link as the output path is written through: the file goes to the end of the link
/// chain (a link relative to its own folder, a link to a link, a dangling link), the links
/// stay links, and no temporary file is left in either folder.
#[test]
fn a_symlinked_output_is_written_through_its_link() {
    let dir = tempfile::tempdir().expect("temp dir");
    let d = dir.path();
    std::fs::create_dir_all(d.join("real")).expect("mkdir");
    std::fs::create_dir_all(d.join("links")).expect("mkdir");
    // links/t.csv -> links/hop.csv -> ../real/t.csv (existing); links/t.mcap -> ../real/t.mcap
    // (not there yet).
    std::fs::write(d.join("real/t.csv"), "old").expect("write");
    std::os::unix::fs::symlink("../real/t.csv", d.join("links/hop.csv")).expect("symlink");
    std::os::unix::fs::symlink("hop.csv", d.join("links/t.csv")).expect("symlink");
    std::os::unix::fs::symlink("../real/t.mcap", d.join("links/t.mcap")).expect("symlink");
    let out = usm(
        &[
            "run",
            &paper(),
            "-o",
            "links/t.mcap",
            "--csv",
            "links/t.csv",
            "--set",
            "duration=0.01",
        ],
        d,
    );
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    for link in ["links/t.csv", "links/hop.csv", "links/t.mcap"] {
        let meta = std::fs::symlink_metadata(d.join(link)).expect("link");
        assert!(meta.file_type().is_symlink(), "{link} is still a link");
    }
    assert_eq!(names(&d.join("links")), ["hop.csv", "t.csv", "t.mcap"]);
    assert_eq!(names(&d.join("real")), ["t.csv", "t.mcap"]);
    let csv = std::fs::read_to_string(d.join("real/t.csv")).expect("read");
    // ts = 1e-4 s over 0.01 s: samples 0..=100, a header and 101 rows.
    assert!(csv.starts_with("t,x_ref,"), "{csv:.40}");
    assert_eq!(csv.lines().count(), 102);
    let mcap = std::fs::read(d.join("real/t.mcap")).expect("read");
    assert!(mcap.starts_with(b"\x89MCAP0\r\n"), "an MCAP file");
}

/// A new trace gets the mode any new file gets, 0666 less the umask (not the 0600 of a
/// temporary file); a trace that replaces a regular file keeps that file's mode.
#[test]
fn traces_get_the_umask_mode_or_keep_the_replaced_file_mode() {
    let dir = tempfile::tempdir().expect("temp dir");
    let d = dir.path();
    std::fs::write(d.join("old.csv"), "old").expect("write");
    std::fs::set_permissions(d.join("old.csv"), std::fs::Permissions::from_mode(0o604))
        .expect("chmod");
    let script = format!(
        "umask 027; exec '{BIN}' run '{}' -o new.mcap --csv old.csv --set duration=0.01",
        paper()
    );
    let out = Command::new("sh")
        .args(["-c", &script])
        .current_dir(d)
        .output()
        .expect("sh runs");
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let mode = |p: &str| {
        std::fs::metadata(d.join(p))
            .expect("exists")
            .permissions()
            .mode()
            & 0o777
    };
    assert_eq!(mode("new.mcap"), 0o666 & !0o027, "0640");
    assert_eq!(mode("old.csv"), 0o604, "kept");
    assert!(
        std::fs::read_to_string(d.join("old.csv"))
            .expect("read")
            .starts_with("t,")
    );
}

/// An output in a folder that does not exist: the message names the path given and the
/// folder, not the hidden temporary name.
#[test]
fn a_missing_output_folder_is_named_in_plain_words() {
    let dir = tempfile::tempdir().expect("temp dir");
    for flag in ["-o", "--csv"] {
        let out = usm(
            &[
                "run",
                &paper(),
                flag,
                "out/x.trace",
                "--set",
                "duration=0.01",
            ],
            dir.path(),
        );
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{err}");
        assert!(
            err.contains("cannot create the trace out/x.trace: the folder out does not exist"),
            "{flag}: {err}"
        );
        assert!(!err.contains(".tmp"), "{err}");
    }
}

/// `--csv -` writes the CSV to stdout as it is produced, with no file; the report then goes to
/// stderr. `--json` with it, and `-o -` (an MCAP file cannot be streamed), are usage errors.
#[test]
fn csv_dash_is_stdout_and_the_report_moves_to_stderr() {
    let dir = tempfile::tempdir().expect("temp dir");
    let d = dir.path();
    let out = usm(
        &[
            "run",
            &paper(),
            "--no-trace",
            "--csv",
            "-",
            "--set",
            "duration=0.01",
        ],
        d,
    );
    let (stdout, stderr) = (text(&out.stdout), text(&out.stderr));
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    let mut lines = stdout.lines();
    assert!(lines.next().expect("header").starts_with("t,x_ref,"));
    let t: Vec<f64> = lines
        .map(|l| l.split(',').next().expect("t").parse().expect("a number"))
        .collect();
    assert_eq!(t.len(), 101, "samples 0..=100 at ts = 1e-4 s");
    assert_eq!(t[0], 0.0);
    assert!((t[100] - 0.01).abs() < 1e-12, "{}", t[100]);
    assert!(
        stderr.contains("e_rms"),
        "the report is on stderr: {stderr}"
    );
    assert!(!stdout.contains("e_rms"));
    assert_eq!(names(d), Vec::<String>::new(), "no file written");

    let out = usm(&["run", &paper(), "--csv", "-", "--json"], d);
    assert_eq!(out.status.code(), Some(2), "{}", text(&out.stderr));
    assert!(
        text(&out.stderr).contains("--json"),
        "{}",
        text(&out.stderr)
    );
    let out = usm(&["run", &paper(), "-o", "-"], d);
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("stdout") && err.contains("--csv -"), "{err}");
    assert_eq!(names(d), Vec::<String>::new());
}

/// Starts a long run writing both traces into `dir` and waits until its temporary files exist.
fn start_long_run(dir: &Path, csv: &str, stdout: Stdio) -> Child {
    let child = Command::new(BIN)
        .args([
            "run",
            &paper(),
            "-o",
            "long.mcap",
            "--csv",
            csv,
            "--set",
            FOREVER,
            "--set",
            SPARSE,
        ])
        .current_dir(dir)
        .stdout(stdout)
        .stderr(Stdio::piped())
        .spawn()
        .expect("the binary runs");
    let started = Instant::now();
    while names(dir).iter().all(|n| !n.ends_with(".tmp")) {
        assert!(
            started.elapsed() < Duration::from_secs(30),
            "no temporary file"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    std::thread::sleep(Duration::from_millis(200));
    child
}

/// SIGINT, SIGTERM and SIGHUP during a run: exit 128 + the signal's number (130, 143, 129),
/// and neither a temporary nor a final trace file is left.
#[test]
fn signals_end_a_run_with_128_plus_the_signal_and_leave_nothing() {
    for (signal, code) in [("INT", 130), ("TERM", 143), ("HUP", 129)] {
        let dir = tempfile::tempdir().expect("temp dir");
        let child = start_long_run(dir.path(), "long.csv", Stdio::null());
        let sent = Command::new("kill")
            .args([&format!("-{signal}"), &child.id().to_string()])
            .status()
            .expect("kill runs");
        assert!(sent.success());
        let (status, err) = wait_at_most(child, Duration::from_secs(30), signal);
        assert_eq!(status.code(), Some(code), "SIG{signal}: {status:?} {err}");
        assert!(err.contains("interrupted"), "{err}");
        assert_eq!(names(dir.path()), Vec::<String>::new(), "SIG{signal}");
    }
}

/// A stdout whose reader has gone: every command ends quietly with 141 (the status of a
/// program ended by SIGPIPE), never a panic; `--help` ends quietly too.
#[test]
fn a_closed_stdout_ends_every_command_quietly() {
    let dir = tempfile::tempdir().expect("temp dir");
    // a short run, scored from its start (so that no warning on t_settle is due)
    let (short, settle) = ("duration=0.01", "metrics.t_settle=0");
    let cases: [&[&str]; 8] = [
        &["check", &paper()],
        &["check", &paper(), "--json"],
        &[
            "run",
            &paper(),
            "--no-trace",
            "--set",
            short,
            "--set",
            settle,
        ],
        &[
            "run",
            &paper(),
            "--no-trace",
            "--json",
            "--set",
            short,
            "--set",
            settle,
        ],
        &["compare", &paper(), "--set", short, "--set", settle],
        &[
            "compare",
            &paper(),
            "--json",
            "--set",
            short,
            "--set",
            settle,
        ],
        &["--help"],
        &["run", "--help"],
    ];
    for args in cases {
        let mut child = Command::new(BIN)
            .args(args)
            .current_dir(dir.path())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("the binary runs");
        // The reader goes before the program writes anything.
        drop(child.stdout.take());
        let (status, err) = wait_at_most(child, Duration::from_secs(60), args[0]);
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert!(err.is_empty(), "{args:?}: quietly: {err}");
        // The help is clap's, which ends with 0 whether or not it could be written.
        let expected = if args.contains(&"--help") { 0 } else { 141 };
        assert_eq!(status.code(), Some(expected), "{args:?}: {status:?}");
    }
}

/// A stdout closed before the start (`>&-`, which the Rust runtime hides behind /dev/null):
/// every command, `--help` too, ends with 141 and says why before it does anything; a run
/// writes no trace. A stdout on /dev/null is not closed: the run goes on (status 0).
#[test]
#[cfg(target_os = "linux")]
fn a_stdout_closed_at_the_start_stops_every_command_first() {
    let dir = tempfile::tempdir().expect("temp dir");
    let paper = paper();
    let shell = |line: &str| {
        let out = Command::new("sh")
            .args(["-c", line, "sh", BIN, &paper])
            .current_dir(dir.path())
            .output()
            .expect("sh runs");
        (out.status.code(), text(&out.stderr))
    };
    for line in [
        r#"exec "$1" check "$2" >&-"#,
        r#"exec "$1" run "$2" -o t.mcap --set duration=0.01 >&-"#,
        r#"exec "$1" --help >&-"#,
    ] {
        let (code, stderr) = shell(line);
        assert_eq!(code, Some(141), "{line}: {stderr}");
        assert!(
            stderr.contains("error: stdout is closed (`>&-`)")
                && stderr.contains("nothing was done"),
            "{line}: {stderr}"
        );
        assert!(!stderr.contains("panicked"), "{line}: {stderr}");
    }
    assert_eq!(
        names(dir.path()),
        Vec::<String>::new(),
        "no trace was written"
    );
    let (code, stderr) = shell(
        r#"exec "$1" run "$2" -o t.mcap --set duration=0.01 --set metrics.t_settle=0 > /dev/null"#,
    );
    assert_eq!(code, Some(0), "{stderr}");
    assert_eq!(names(dir.path()), vec!["t.mcap".to_owned()]);
}

/// `--csv -` into a pipe whose reader stops reading mid-run: the run ends (141, at once, not
/// after the whole simulation) and the MCAP trace is not left behind, under either name.
#[test]
fn a_csv_on_stdout_closed_mid_run_ends_the_run_and_leaves_nothing() {
    let dir = tempfile::tempdir().expect("temp dir");
    let mut child = start_long_run(dir.path(), "-", Stdio::piped());
    let mut stdout = child.stdout.take().expect("stdout");
    // The first bytes, read on a thread that then closes the pipe, so that a run that never
    // writes to stdout fails the test rather than hanging it.
    let (sender, start) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let mut start = [0_u8; 1024];
        let read = stdout.read_exact(&mut start).map(|()| start);
        let _ = sender.send(read);
    });
    let start = match start.recv_timeout(Duration::from_secs(30)) {
        Ok(read) => read,
        Err(_) => {
            let _ = child.kill();
            let _ = child.wait();
            panic!("nothing on stdout");
        }
    };
    assert!(start.expect("the CSV streams").starts_with(b"t,x_ref,"));
    let (status, err) = wait_at_most(child, Duration::from_secs(30), "csv -");
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(status.code(), Some(141), "{status:?} {err}");
    assert_eq!(names(dir.path()), Vec::<String>::new());
}

/// A file size limit (`ulimit -f`) reached mid-run, with SIGXFSZ at its default action as a
/// shell leaves it: the write error ends the run with exit 1, naming the file, and no trace is
/// left under its final name nor a temporary one.
#[test]
fn a_write_failure_mid_run_leaves_no_trace() {
    let dir = tempfile::tempdir().expect("temp dir");
    let script = format!(
        "ulimit -f 2000; exec '{BIN}' run '{}' -o big.mcap --csv big.csv",
        paper()
    );
    let out = Command::new("sh")
        .args(["-c", &script])
        .current_dir(dir.path())
        .output()
        .expect("sh runs");
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{:?} {err}", out.status);
    assert!(err.contains("big."), "names the file: {err}");
    assert_eq!(names(dir.path()), Vec::<String>::new());
}

/// A trace named as the scenario's CSV reference, directly, through a symbolic link or with
/// another spelling of its path, is refused with exit 2 before anything is simulated: the
/// reference is an input of the run (and of the re-run of the trace's scenario), as the
/// scenario file is. The reference keeps its bytes.
#[test]
fn a_trace_over_the_csv_reference_is_refused() {
    let dir = tempfile::tempdir().expect("temp dir");
    let reference = "0,0\n1,1\n2,0\n";
    std::fs::write(dir.path().join("ref.csv"), reference).expect("write");
    std::os::unix::fs::symlink("ref.csv", dir.path().join("link.csv")).expect("symlink");
    let scenario = std::fs::read_to_string(paper())
        .expect("paper.toml")
        .replace(
            "[reference]             # x_d = sin(2 pi t) mm\nkind = \"sine\"\namplitude = 1.0         # mm\nfrequency = 1.0         # Hz\nphase = 0.0             # rad\noffset = 0.0            # mm\n",
            "[reference]\nkind = \"csv\"\npath = \"ref.csv\"\n",
        );
    assert!(
        scenario.contains("path = \"ref.csv\""),
        "the paper's reference section"
    );
    std::fs::write(dir.path().join("s.toml"), scenario).expect("write");
    for args in [
        &["--no-trace", "--csv", "ref.csv"][..],
        &["--no-trace", "--csv", "./ref.csv"],
        &["--no-trace", "--csv", "link.csv"],
        &["--csv", "x.csv", "-o", "ref.csv"],
    ] {
        let mut all = vec!["run", "s.toml", "--set", "duration=0.01"];
        all.extend_from_slice(args);
        let out = usm(&all, dir.path());
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains("CSV reference"), "{args:?}: {err}");
        assert_eq!(
            std::fs::read_to_string(dir.path().join("ref.csv")).expect("read"),
            reference,
            "{args:?}"
        );
        assert_eq!(
            names(dir.path()),
            ["link.csv", "ref.csv", "s.toml"],
            "{args:?}"
        );
    }
}

/// SIGTERM during `compare`, which writes no trace: exit 143, the message names the
/// controller that was running and the time as the trace logs it (to the ns, not
/// `2.5877000000000003`), and says nothing of a trace.
#[test]
fn a_signal_during_compare_names_the_controller_and_no_trace() {
    let dir = tempfile::tempdir().expect("temp dir");
    let child = Command::new(BIN)
        .args(["compare", &paper(), "--set", FOREVER])
        .current_dir(dir.path())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the binary runs");
    // Long enough for the parse and the checks, far from the end of a 50 000 s run.
    std::thread::sleep(Duration::from_millis(1500));
    let sent = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .expect("kill runs");
    assert!(sent.success());
    let (status, err) = wait_at_most(child, Duration::from_secs(30), "compare");
    assert_eq!(status.code(), Some(143), "{status:?} {err}");
    assert!(err.contains("ismc-nn: interrupted at t = "), "{err}");
    assert!(!err.contains("trace"), "{err}");
    let t = err
        .split("t = ")
        .nth(1)
        .and_then(|rest| rest.split(' ').next())
        .expect("a time");
    let decimals = t.split('.').nth(1).map_or(0, str::len);
    assert!(decimals <= 9, "t = {t}: {err}");
    assert!(t.parse::<f64>().is_ok_and(|t| t > 0.0), "t = {t}: {err}");
    assert_eq!(names(dir.path()), Vec::<String>::new());
}

/// An output path ending in `/` names a folder, even one that does not exist (and so does a
/// dangling link to `nodir/`): it is refused
/// before the run (here one of 50 000 s, which would not end), with exit 1 and in words, not
/// after the simulation when the rename fails with "Not a directory".
#[test]
fn an_output_path_ending_in_a_slash_is_refused_before_the_run() {
    for args in [["-o", "nodir/"], ["--csv", "nodir/"], ["-o", "link"]] {
        let dir = tempfile::tempdir().expect("temp dir");
        let link = dir.path().join("link");
        if args[1] == "link" {
            std::os::unix::fs::symlink("nodir/", &link).expect("symlink");
        }
        let child = Command::new(BIN)
            .args(["run", &paper(), "--set", FOREVER, "--set", SPARSE])
            .args(args)
            .current_dir(dir.path())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .expect("the binary runs");
        let (status, err) = wait_at_most(child, Duration::from_secs(30), "nodir/");
        assert_eq!(status.code(), Some(1), "{args:?}: {err}");
        assert!(
            err.contains("nodir/") && err.contains("folder"),
            "{args:?}: {err}"
        );
        assert!(!err.contains("os error"), "{args:?}: {err}");
        let _ = std::fs::remove_file(&link);
        assert_eq!(names(dir.path()), Vec::<String>::new(), "{args:?}");
    }
}

/// A trace name as long as a file name may be (250 of the 255 bytes of NAME_MAX) is written:
/// its temporary name beside it, `.NAME.XXXXXX.tmp`, must not exceed the limit the final name
/// keeps (it was refused with "invalid filename").
#[test]
fn a_trace_name_near_the_name_limit_is_written() {
    let dir = tempfile::tempdir().expect("temp dir");
    let name = format!("{}.mcap", "a".repeat(245));
    let out = usm(
        &["run", &paper(), "--set", "duration=0.01", "-o", &name],
        dir.path(),
    );
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    assert_eq!(names(dir.path()), [name]);
}
