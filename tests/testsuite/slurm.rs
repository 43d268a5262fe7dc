//! The shipped Slurm array script, `deploy/slurm/sweep.sbatch`, on a real Slurm cluster: a sweep
//! split over a four-task job array and merged gives, byte for byte, the file of the same sweep
//! run whole on one machine.
//!
//! The job runs the `usm-cli` this `cargo test` built: its folder is put first on the `PATH` that
//! `sbatch` passes to the job (`--export=ALL`). The job's files live in a folder under Cargo's
//! target directory, which the job, running as the submitting user, can read and write (on a
//! cluster of several machines the workspace must be on a file system the nodes share).
//!
//! Without `sbatch` and `sinfo`, or with a cluster that does not answer or has no node up, the
//! test says it is skipped and why, and passes, unless `USM_REQUIRE_SLURM=1`: then it fails.
//! `deploy/slurm/single-node.sh` (as root, on Debian) makes this machine a one-node cluster.

use std::io::Read;
use std::path::Path;
use std::process::{Child, Command, ExitStatus, Output, Stdio};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// The array's tasks, hence the sweep's shards.
const TASKS: usize = 4;

/// How long the whole array may take, queueing included (on an idle single-node cluster it
/// needs a few seconds).
const JOB_TIMEOUT: Duration = Duration::from_secs(300);

/// How long `sinfo` may take to answer.
const QUERY_TIMEOUT: Duration = Duration::from_secs(30);

/// The sweep, identical for the array and for the run on one machine.
const SWEEP_FLAGS: [&str; 6] = [
    "--samples",
    "10",
    "--seed",
    "7",
    "--vary",
    "plant.b0=uniform(4000,6000)",
];

/// Node states (`sinfo -o %T`) in which a node takes jobs.
const UP_STATES: [&str; 4] = ["idle", "mixed", "allocated", "completing"];

/// A child process whose standard output and error are read while it runs.
struct Watched {
    child: Child,
    stdout: Arc<Mutex<Vec<u8>>>,
    readers: Vec<JoinHandle<()>>,
    stderr: Arc<Mutex<Vec<u8>>>,
}

/// Copies everything `from` gives into `to`, in a thread of its own.
fn collect(mut from: impl Read + Send + 'static, to: Arc<Mutex<Vec<u8>>>) -> JoinHandle<()> {
    std::thread::spawn(move || {
        let mut chunk = [0u8; 4096];
        while let Ok(n) = from.read(&mut chunk) {
            if n == 0 {
                break;
            }
            to.lock()
                .expect("no reader panics")
                .extend_from_slice(&chunk[..n]);
        }
    })
}

impl Watched {
    fn spawn(command: &mut Command) -> std::io::Result<Self> {
        let mut child = command
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()?;
        let stdout = Arc::new(Mutex::new(Vec::new()));
        let stderr = Arc::new(Mutex::new(Vec::new()));
        let readers = vec![
            collect(child.stdout.take().expect("piped"), Arc::clone(&stdout)),
            collect(child.stderr.take().expect("piped"), Arc::clone(&stderr)),
        ];
        Ok(Self {
            child,
            stdout,
            readers,
            stderr,
        })
    }

    /// What it printed on standard output so far.
    fn stdout_so_far(&self) -> String {
        crate::support::text(&self.stdout.lock().expect("no reader panics"))
    }

    /// Waits for the end, at most `limit`: its output, or `Err(self)` if it still runs.
    fn wait(mut self, limit: Duration) -> Result<Output, Self> {
        let start = Instant::now();
        let status: ExitStatus = loop {
            match self.child.try_wait() {
                Ok(Some(status)) => break status,
                Ok(None) if start.elapsed() > limit => return Err(self),
                Ok(None) => std::thread::sleep(Duration::from_millis(50)),
                Err(e) => panic!("waiting for a child process: {e}"),
            }
        };
        for reader in self.readers.drain(..) {
            reader.join().expect("the reader does not panic");
        }
        let take = |b: &Arc<Mutex<Vec<u8>>>| std::mem::take(&mut *b.lock().expect("no panic"));
        Ok(Output {
            status,
            stdout: take(&self.stdout),
            stderr: take(&self.stderr),
        })
    }

    fn kill(mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// `program ARGS...`, to its end within `limit`; `Err` says why it did not run or succeed.
fn query(program: &str, args: &[&str], limit: Duration) -> Result<String, String> {
    let watched = Watched::spawn(Command::new(program).args(args))
        .map_err(|e| format!("{program} cannot be run ({e})"))?;
    match watched.wait(limit) {
        Ok(out) if out.status.success() => Ok(crate::support::text(&out.stdout)),
        Ok(out) => Err(format!(
            "{program} {} exits with {}: {}",
            args.join(" "),
            out.status,
            crate::support::text(&out.stderr).trim()
        )),
        Err(running) => {
            running.kill();
            Err(format!(
                "{program} {} did not answer within {limit:?}",
                args.join(" ")
            ))
        }
    }
}

/// Whether `program` is an executable file in a folder of the `PATH`.
fn on_path(program: &str) -> bool {
    std::env::split_paths(&std::env::var_os("PATH").unwrap_or_default())
        .any(|dir| dir.join(program).is_file())
}

/// Why no job can run here, if none can.
fn slurm_unavailable() -> Option<String> {
    const SETUP: &str = "as root, deploy/slurm/single-node.sh installs, configures and starts \
                         a one-machine cluster";
    if let Some(missing) = ["sbatch", "sinfo"].into_iter().find(|p| !on_path(p)) {
        return Some(format!(
            "{missing} is not on the PATH: Slurm is not installed (Debian: slurm-wlm; {SETUP})"
        ));
    }
    let states = match query("sinfo", &["-h", "-o", "%T"], QUERY_TIMEOUT) {
        Ok(states) => states,
        Err(e) => {
            return Some(format!(
                "no Slurm cluster answers (not configured, or its controller is down): {e} \
                 ({SETUP})"
            ));
        }
    };
    if states.lines().any(|s| UP_STATES.contains(&s.trim())) {
        None
    } else {
        Some(format!(
            "no Slurm node takes jobs: sinfo reports {:?}",
            states.split_whitespace().collect::<Vec<_>>()
        ))
    }
}

/// `usm-cli ARGS...` in `dir`, on this machine: without the `SLURM_*` variables of an enclosing
/// job, which would make a sweep a shard.
fn local_usm(args: &[&str], dir: &Path) -> Output {
    let mut command = Command::new(crate::support::BIN);
    command.args(args).current_dir(dir);
    for (name, _) in std::env::vars_os() {
        if name.to_string_lossy().starts_with("SLURM_") {
            command.env_remove(name);
        }
    }
    command.output().expect("the binary runs")
}

/// The array's tasks as `scontrol show job -o` lists them: (task index, state, exit code), or
/// none if Slurm no longer keeps the finished job's record.
fn task_states(job: &str) -> Vec<(usize, String, String)> {
    let Ok(listing) = query("scontrol", &["show", "job", "-o", job], QUERY_TIMEOUT) else {
        return Vec::new();
    };
    let field = |line: &str, key: &str| {
        line.split_whitespace()
            .find_map(|f| f.strip_prefix(key))
            .map(str::to_owned)
    };
    let mut tasks: Vec<(usize, String, String)> = listing
        .lines()
        .filter_map(|line| {
            let index = field(line, "ArrayTaskId=")?.parse().ok()?;
            Some((
                index,
                field(line, "JobState=")?,
                field(line, "ExitCode=").unwrap_or_default(),
            ))
        })
        .collect();
    tasks.sort();
    tasks
}

/// Every task's log in `dir` (`log-<job>_<task>.txt`), for a failure's message.
fn logs(dir: &Path) -> String {
    let mut names: Vec<_> = crate::support::files_in(dir)
        .into_iter()
        .filter(|n| n.to_string_lossy().starts_with("log-"))
        .collect();
    names.sort();
    names
        .iter()
        .map(|n| {
            let body = std::fs::read_to_string(dir.join(n)).unwrap_or_else(|e| e.to_string());
            format!("--- {}\n{body}", n.to_string_lossy())
        })
        .collect()
}

/// `sbatch --wait --array=0-3 deploy/slurm/sweep.sbatch SCENARIO OUTDIR FLAGS...` writes four
/// shards, each a part of the sweep, which `usm-cli merge` joins into exactly the bytes of
/// `usm-cli sweep SCENARIO FLAGS... --csv` run whole here.
#[test]
fn slurm_array_of_shards_merges_to_the_unsharded_sweep() {
    if let Some(why) = slurm_unavailable() {
        if std::env::var("USM_REQUIRE_SLURM").as_deref() == Ok("1") {
            panic!("USM_REQUIRE_SLURM=1 but no Slurm job can run: {why}");
        }
        eprintln!("slurm_array_of_shards_merges_to_the_unsharded_sweep: SKIPPED: {why}");
        return;
    }

    let tmp = tempfile::Builder::new()
        .prefix("slurm-sweep-")
        .tempdir_in(env!("CARGO_TARGET_TMPDIR"))
        .expect("a temporary folder");
    let dir = tmp.path();
    std::fs::write(dir.join("scenario.toml"), crate::support::MINIMAL_SCENARIO).expect("write");
    let bin_dir = Path::new(crate::support::BIN)
        .parent()
        .expect("the binary's folder");
    let path = std::env::join_paths(std::iter::once(bin_dir.to_path_buf()).chain(
        std::env::split_paths(&std::env::var_os("PATH").unwrap_or_default()),
    ))
    .expect("a PATH");
    let script = crate::support::root().join("deploy/slurm/sweep.sbatch");

    let mut sbatch = Command::new("sbatch");
    sbatch
        .args(["--wait", "--parsable", "--export=ALL"])
        .arg(format!("--array=0-{}", TASKS - 1))
        .arg("--job-name=usm-sweep-test")
        .arg(format!("--chdir={}", dir.display()))
        .arg(format!("--output={}/log-%A_%a.txt", dir.display()))
        .arg(&script)
        .args(["scenario.toml", "shards"])
        .args(SWEEP_FLAGS)
        .env("PATH", path);
    let watched = Watched::spawn(&mut sbatch).expect("sbatch runs");
    let out = match watched.wait(JOB_TIMEOUT) {
        Ok(out) => out,
        Err(running) => {
            // --parsable prints the job's id at submission: "ID" or "ID;CLUSTER".
            let submitted = running.stdout_so_far();
            let job = submitted.trim().split(';').next().unwrap_or("").to_owned();
            running.kill();
            let states = if job.is_empty() {
                "the job was not even submitted".to_owned()
            } else {
                let states = query("scontrol", &["show", "job", "-o", &job], QUERY_TIMEOUT)
                    .unwrap_or_else(|e| e);
                let _ = query("scancel", &[&job], QUERY_TIMEOUT);
                format!("job {job} (now cancelled):\n{states}")
            };
            panic!(
                "the array did not finish within {JOB_TIMEOUT:?}; {states}\n{}",
                logs(dir)
            );
        }
    };
    let job = crate::support::text(&out.stdout)
        .trim()
        .split(';')
        .next()
        .unwrap_or("")
        .to_owned();
    assert!(
        out.status.success(),
        "sbatch --wait exits with {} (the highest exit status of the tasks): {}\n{}",
        out.status,
        crate::support::text(&out.stderr),
        logs(dir)
    );

    // Each task, if Slurm still keeps the record (it does for MinJobAge, 300 s by default).
    let tasks = task_states(&job);
    if !tasks.is_empty() {
        let expected: Vec<(usize, String, String)> = (0..TASKS)
            .map(|k| (k, "COMPLETED".to_owned(), "0:0".to_owned()))
            .collect();
        assert_eq!(tasks, expected, "the tasks of job {job}\n{}", logs(dir));
    }

    let mut shards: Vec<String> = crate::support::files_in(&dir.join("shards"))
        .into_iter()
        .map(|n| n.to_string_lossy().into_owned())
        .collect();
    shards.sort();
    let expected: Vec<String> = (0..TASKS).map(|k| format!("shard-{k}.csv")).collect();
    assert_eq!(shards, expected, "the array's output folder\n{}", logs(dir));
    let shard_paths: Vec<String> = shards.iter().map(|s| format!("shards/{s}")).collect();

    let mut merge: Vec<&str> = vec!["merge"];
    merge.extend(shard_paths.iter().map(String::as_str));
    merge.extend(["-o", "merged.csv"]);
    let merged = local_usm(&merge, dir);
    assert!(
        merged.status.success(),
        "usm-cli merge: {}",
        crate::support::text(&merged.stderr)
    );
    let mut sweep = vec!["sweep", "scenario.toml"];
    sweep.extend(SWEEP_FLAGS);
    sweep.extend(["--csv", "whole.csv"]);
    let whole = local_usm(&sweep, dir);
    assert!(
        whole.status.success(),
        "usm-cli sweep: {}",
        crate::support::text(&whole.stderr)
    );

    let read = |name: &str| std::fs::read(dir.join(name)).expect(name);
    let (merged, whole) = (read("merged.csv"), read("whole.csv"));
    assert!(
        merged == whole,
        "the merged shards differ from the sweep run whole\n--- merged.csv\n{}\n--- whole.csv\n{}",
        crate::support::text(&merged),
        crate::support::text(&whole)
    );
    // Each task ran a part of the sweep, not all of it: 10 samples in 4 parts are 2 or 3 each.
    for shard in &shard_paths {
        let part = read(shard);
        assert!(
            !part.is_empty() && part.len() < whole.len(),
            "{shard} has {} bytes, the whole sweep {}",
            part.len(),
            whole.len()
        );
    }
}

/// The script refuses sweep flags it sets itself, before anything runs and without a cluster
/// (run directly, as a task of an array of two): `--shard` would make every task run the same
/// part (merge then finds parts given twice), `--csv` write every task's file to one name.
#[test]
fn the_script_refuses_the_flags_it_sets_for_each_task() {
    let dir = tempfile::tempdir().expect("temp dir");
    let script = crate::support::root().join("deploy/slurm/sweep.sbatch");
    for flag in [
        &["--shard", "0/2"][..],
        &["--shard=1/2"][..],
        &["--csv", "x.csv"][..],
    ] {
        let out = Command::new("bash")
            .arg(&script)
            .args(["s.toml", "out"])
            .args(flag)
            .env("SLURM_ARRAY_TASK_ID", "0")
            .env("SLURM_ARRAY_TASK_COUNT", "2")
            .current_dir(dir.path())
            .output()
            .expect("bash runs");
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{flag:?}: {err}");
        let name = flag[0].split('=').next().unwrap_or_default();
        assert!(
            err.contains(&format!(
                "the sweep flags include {name}, which the script sets"
            )),
            "{flag:?}: {err}"
        );
        assert!(crate::support::files_in(dir.path()).is_empty(), "{flag:?}");
    }
}
