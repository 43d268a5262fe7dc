//! What fuzzing found (`fuzz/`, see docs/checks.md, "Fuzzing"), each as the smallest input that
//! showed it, run through the binary as a user would.

use std::time::{Duration, Instant};

use crate::support::usm;

/// A scenario of 11 samples (1 ms at Ts = 1e-4 s) whose `[sim]` section is `extra`.
fn dopri_scenario(extra: &str) -> String {
    format!(
        "duration = 0.001\n\
         [controller]\nkind = \"ismc-nn\"\n\
         [controller.ismc-nn]\nk1 = 10.0\nk2 = 2000.0\nxi1 = 800.0\nxi2 = 700.0\n\
         l = [100.0, 200.0, 200.0]\ngamma = 0.1\n\
         [sim]\nintegrator = \"dopri\"\n{extra}"
    )
}

/// Found by `plant_step`: with tolerances it can never meet, Dormand-Prince takes every step at
/// `h_min`, Ts / h_min of them a sample: 1e296 for `h_min = 1e-300`, so an 11-sample run
/// never ended (and `check` passed it). The runner now bounds that work as it bounds RK4's
/// (1e10 steps in all): here 11 x 1e-4 / 1e-300 = 1.1e297 is refused before any simulation,
/// naming `sim.h_min`.
#[test]
fn dormand_prince_work_is_bounded_before_the_run() {
    let dir = tempfile::tempdir().expect("temp dir");
    std::fs::write(
        dir.path().join("tiny.toml"),
        dopri_scenario("rtol = 1e-300\natol = 1e-300\nh_min = 1e-300\n"),
    )
    .expect("write");
    let commands: [&[&str]; 2] = [&["check", "tiny.toml"], &["run", "tiny.toml", "--no-trace"]];
    for args in commands {
        let command = args[0];
        let start = Instant::now();
        let out = usm(args, dir.path());
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{command}: {stderr}");
        assert!(stderr.contains("sim.h_min"), "{command}: {stderr}");
        assert!(stderr.contains("1.1e297"), "{command}: {stderr}");
        assert!(
            start.elapsed() < Duration::from_secs(30),
            "{command} took {:?}",
            start.elapsed()
        );
    }
    // The bound is on the work, not on h_min: 11 samples at h_min = 1e-12 s are 1.1e9 steps
    // at most, which pass.
    std::fs::write(
        dir.path().join("fine.toml"),
        dopri_scenario("h_min = 1e-12\n"),
    )
    .expect("write");
    let out = usm(&["check", "fine.toml"], dir.path());
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}
