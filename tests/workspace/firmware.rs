//! The firmware of `firmware/m4-demo` (ISMC-NN and the on-chip plant on an emulated Cortex-M4F)
//! against the same closed loop run here, on the host, from the same library (`m4_demo`).
//!
//! The loop is the paper scenario: ISMC-NN with the paper's gains and 3 nodes, `u` in +/-10 V,
//! plant (26) with friction (2) as printed, `x_d = sin(2 pi t)` mm, exact measurement,
//! `Ts = 1e-4` s, 5 s (see the library's documentation). QEMU runs all 50000 samples in a
//! fraction of a second, so every test here runs the whole 5 s.
//!
//! # How the firmware's line is compared with the host's
//!
//! The firmware's line must be identical to the line of the same loop run on the host by the
//! demo's example `host`, built in the demo's own workspace: both run the same Rust source in
//! IEEE-754 binary32, every `+ - * /` rounded to nearest on either FPU (the Cortex-M4F's FPv4-SP
//! at its reset settings: round to nearest, no flush-to-zero, no default NaN; x86-64's SSE
//! likewise), Rust never fuses `a * b + c` into an FMA nor reorders floating-point operations,
//! the start-up work in `f64` (the plant's discretisation, the reference's coefficients) is
//! IEEE-754 binary64 on both (in software on the M4), and the only transcendental function in
//! the loop, `expf`, is the same function, the `libm` crate's, which nalgebra calls in a
//! `no_std` build. So every value is bit for bit the same, and so is the printed line.
//!
//! The loop run inside this test binary is another matter: this workspace turns on `ismc-nn`'s
//! `std` feature, so nalgebra's `exp` here is the platform's (glibc's `expf`), which rounds
//! differently at some arguments (the test checks which `exp` it has). Then the two runs are two
//! f32 roundings of the same loop, neither more right than the other, and the test asserts that
//! the firmware's numbers are as close to the `f64` run as the host's `f32` run is: within twice
//! the host's distance from the `f64` run (each `f32` run is within about that distance of the
//! `f64` one, so two of them are within twice it of each other), plus the resolution of the
//! printed digits.
//!
//! Without QEMU (`qemu-system-arm`) or the `thumbv7em-none-eabihf` target the firmware test says
//! it is skipped and why, and passes, unless `USM_REQUIRE_QEMU=1`: then it fails.

use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use ismc_nn::Real;
use m4_demo::{Outcome, paper_config, run_ismc_nn, write_outcome};

/// Samples per run: the paper's 5 s at 10 kHz, as the firmware runs by default.
const STEPS: u32 = m4_demo::DEFAULT_STEPS;

/// How long QEMU may take for the run (it needs well under a second).
const QEMU_TIMEOUT: Duration = Duration::from_secs(120);

fn run<T: Real, const N: usize>(config: &ismc_nn::IsmcNnConfig<T, N>) -> Outcome<T, N> {
    run_ismc_nn(config, STEPS).expect("the demo's settings build")
}

fn f64_of<T: Real>(x: T) -> f64 {
    x.to_subset().expect("f32 and f64 convert to f64")
}

fn line<T: Real, const N: usize>(outcome: &Outcome<T, N>) -> String {
    let mut s = String::new();
    write_outcome(&mut s, outcome).expect("a String takes any length");
    s
}

/// The numbers of a `result: e_ss=... w=...,...` line.
fn parse(line: &str) -> (f64, Vec<f64>) {
    let rest = line
        .strip_prefix("result: e_ss=")
        .unwrap_or_else(|| panic!("not a result line: {line:?}"));
    let (e_ss, w) = rest
        .split_once(" w=")
        .unwrap_or_else(|| panic!("no weights in {line:?}"));
    let number = |s: &str| {
        s.parse::<f64>()
            .unwrap_or_else(|e| panic!("{s:?} in {line:?}: {e}"))
    };
    (number(e_ss), w.split(',').map(number).collect())
}

/// The paper's comparison, in f32 as on the chip: ISMC-NN holds a steady-state band well below
/// 1e-4 mm, ahead of ISMC (the same settings with `L = 0`), without a fault. Measured: 1.311e-6
/// mm against 2.444e-6 mm, a ratio of 0.54 (the paper's "about half").
#[test]
fn f32_loop_tracks_and_the_network_beats_ismc() {
    let nn = run(&paper_config::<f32>());
    let ismc = run(&paper_config::<f32>().without_network());
    println!("ISMC-NN: {}", line(&nn));
    println!("ISMC:    {}", line(&ismc));
    assert_eq!((nn.faults, ismc.faults), (0, 0));
    assert!(nn.e_ss > 0.0 && nn.e_ss < 1e-4, "e_ss = {:e} mm", nn.e_ss);
    assert!(
        nn.e_ss < 0.75 * ismc.e_ss,
        "ISMC-NN {:e} mm is not ahead of ISMC {:e} mm",
        nn.e_ss,
        ismc.e_ss
    );
    // The network learned a friction of the right size: eq. (2) is 1 to 2.1 mm/s^2.
    assert!(nn.w.iter().all(|w| (0.0..2.5).contains(w)), "{:?}", nn.w);
}

/// The f32 loop against the same loop in f64, within what f32 rounding explains.
///
/// - `e_ss`: the loop carries positions near the 1 mm amplitude to half an ulp, ulp(1) =
///   1.19e-7 mm in f32, and measures the band on them; the closed loop is contracting and does
///   not amplify rounding, so the band agrees with f64's to about an ulp: bound 2 ulp(1) =
///   2.4e-7 mm. Measured: 4.3e-8 mm (1.311e-6 against 1.268e-6).
/// - `W`: the rounding of `e` (half an ulp, 6e-8 mm) enters `theta` through
///   `k2 + xi1 k1 = 1e4` 1/s, a noise of about 6e-4 mm/s per sample, which eq. (20) integrates
///   as a random walk: `Ts L sqrt(K) 6e-4 = 1e-4 200 sqrt(50000) 6e-4 = 2.7e-3` mm/s^2 after
///   `K = 50000` samples. Bound: three times that, 8e-3. Measured: 2.7e-3, 0.9e-3, 3.4e-3.
#[test]
fn f32_loop_is_the_f64_loop_within_rounding() {
    let single = run(&paper_config::<f32>());
    let double = run(&paper_config::<f64>());
    println!("f32: {}", line(&single));
    println!("f64: {}", line(&double));
    let de = (f64_of(single.e_ss) - double.e_ss).abs();
    assert!(
        de <= 2.0 * f64::from(f32::EPSILON),
        "e_ss differs by {de:e} mm"
    );
    for i in 0..3 {
        let dw = (f64_of(single.w[i]) - double.w[i]).abs();
        assert!(dw <= 8e-3, "w{i} differs by {dw:e} mm/s^2");
    }
}

/// Whether nalgebra's `exp` of `f32`, here, is the `libm` crate's `expf`, the firmware's: the
/// same result bits on a dense sweep of the arguments the loop takes (`-|v| / v_s` of the basis,
/// `-beta1 |v|`, `-beta2 |v|` of the friction: `[-150, 0]`). Two different implementations
/// differ on a good part of such a sweep (std's, glibc's, already at -0.01755).
fn host_exp_is_the_firmwares() -> bool {
    (0..2_000_000u32).all(|i| {
        let x = -(i as f32) * 7.5e-5;
        <f32 as nalgebra::ComplexField>::exp(x).to_bits() == libm::expf(x).to_bits()
    })
}

/// Why the firmware test cannot run here, if it cannot.
fn missing_tools() -> Option<String> {
    let qemu = Command::new("qemu-system-arm")
        .arg("--version")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status();
    if !matches!(qemu, Ok(s) if s.success()) {
        return Some("qemu-system-arm is not installed (Debian: qemu-system-arm)".into());
    }
    let rustc = std::env::var_os("RUSTC").unwrap_or_else(|| "rustc".into());
    let sysroot = Command::new(rustc)
        .args(["--print", "sysroot"])
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| PathBuf::from(String::from_utf8_lossy(&o.stdout).trim()));
    match sysroot {
        Some(root) if root.join("lib/rustlib/thumbv7em-none-eabihf").is_dir() => None,
        Some(_) => Some(
            "the thumbv7em-none-eabihf target is not installed \
             (rustup target add thumbv7em-none-eabihf)"
                .into(),
        ),
        None => Some("rustc --print sysroot failed".into()),
    }
}

/// `cargo` in the demo's folder, with the environment of this `cargo test` cleared of what would
/// change the demo's build (host RUSTFLAGS, target and target-directory overrides).
fn demo_cargo() -> Command {
    let demo = Path::new(env!("CARGO_MANIFEST_DIR")).join("firmware/m4-demo");
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let mut command = Command::new(cargo);
    command.current_dir(demo);
    for var in [
        "RUSTFLAGS",
        "CARGO_ENCODED_RUSTFLAGS",
        "CARGO_BUILD_RUSTFLAGS",
        "CARGO_BUILD_TARGET",
        "CARGO_TARGET_DIR",
        "CARGO_BUILD_TARGET_DIR",
    ] {
        command.env_remove(var);
    }
    command
}

/// Runs `command` (a `demo_cargo`); returns its standard output, or fails with its errors.
fn demo_output(mut command: Command, what: &str) -> String {
    let out = command
        .output()
        .unwrap_or_else(|e| panic!("cannot run cargo for the demo: {e}"));
    assert!(
        out.status.success(),
        "{what} fails:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// Builds the firmware for `steps` samples, in a target directory of its own (not the
/// workspace's, whose lock the running `cargo test` may hold). Returns the ELF.
fn build_firmware(steps: u32) -> PathBuf {
    let target_dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("m4-demo");
    let mut build = demo_cargo();
    build
        .args(["build", "--release", "--target-dir"])
        .arg(&target_dir)
        .env("M4_DEMO_STEPS", steps.to_string());
    demo_output(build, "the firmware's build");
    target_dir.join("thumbv7em-none-eabihf/release/m4-demo")
}

/// The demo's example `host` (the firmware's loop on the host, in the demo's own workspace, with
/// the firmware's `expf`), built and run for `steps` samples; returns its result line.
fn demo_host_line(steps: u32) -> String {
    let target_dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("m4-demo-host");
    let rustc = std::env::var_os("RUSTC").unwrap_or_else(|| "rustc".into());
    let version = Command::new(rustc).arg("-vV").output().expect("rustc runs");
    let version = String::from_utf8_lossy(&version.stdout).into_owned();
    let host = version
        .lines()
        .find_map(|l| l.strip_prefix("host: "))
        .expect("rustc -vV names the host");
    let mut run = demo_cargo();
    run.args([
        "run",
        "--quiet",
        "--release",
        "--example",
        "host",
        "--target",
        host,
    ])
    .arg("--target-dir")
    .arg(&target_dir)
    .arg("--")
    .arg(steps.to_string());
    demo_output(run, "the demo's host example")
        .trim_end()
        .to_owned()
}

/// Runs `elf` under QEMU (mps2-an386, semihosting) with a timeout; returns its exit status and
/// its standard output.
fn run_qemu(elf: &Path) -> (std::process::ExitStatus, String) {
    let mut child = Command::new("qemu-system-arm")
        .args(["-cpu", "cortex-m4", "-machine", "mps2-an386", "-nographic"])
        .args(["-semihosting-config", "enable=on,target=native", "-kernel"])
        .arg(elf)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .unwrap_or_else(|e| panic!("cannot start qemu-system-arm: {e}"));
    let mut stdout = child.stdout.take().expect("stdout is piped");
    let reader = std::thread::spawn(move || {
        let mut s = String::new();
        stdout.read_to_string(&mut s).map(|_| s)
    });
    let start = Instant::now();
    let status = loop {
        match child.try_wait() {
            Ok(Some(status)) => break status,
            Ok(None) if start.elapsed() > QEMU_TIMEOUT => {
                let _ = child.kill();
                let _ = child.wait();
                panic!("QEMU did not finish within {QEMU_TIMEOUT:?}");
            }
            Ok(None) => std::thread::sleep(Duration::from_millis(20)),
            Err(e) => panic!("waiting for QEMU: {e}"),
        }
    };
    let text = reader
        .join()
        .expect("the reader thread does not panic")
        .unwrap_or_else(|e| panic!("reading QEMU's output: {e}"));
    (status, text)
}

/// The firmware on QEMU prints, to the character, the line of the same loop on the host with the
/// same `expf` (the demo's example), exits with success, and is within rounding of the loop run
/// here with the platform's `exp` (see the module documentation).
#[test]
fn firmware_on_qemu_prints_the_host_line() {
    if let Some(why) = missing_tools() {
        if std::env::var("USM_REQUIRE_QEMU").as_deref() == Ok("1") {
            panic!("USM_REQUIRE_QEMU=1 but the firmware cannot run: {why}");
        }
        eprintln!("firmware_on_qemu_prints_the_host_line: SKIPPED: {why}");
        return;
    }
    // The host example's build and run, meanwhile: the two builds are separate cargo runs
    // (each in its own target directory), and together take about as long as the longer one.
    let demo_host = std::thread::spawn(|| demo_host_line(STEPS));
    let elf = build_firmware(STEPS);
    let (status, stdout) = run_qemu(&elf);
    assert!(status.success(), "QEMU exited with {status}:\n{stdout}");
    let results: Vec<&str> = stdout
        .lines()
        .map(str::trim_end)
        .filter(|l| l.starts_with("result:"))
        .collect();
    assert_eq!(results.len(), 1, "one result line expected:\n{stdout}");
    let m4 = results[0];
    let demo_host = demo_host
        .join()
        .unwrap_or_else(|e| std::panic::resume_unwind(e));
    println!("M4F (QEMU):                 {m4}");
    println!("host, the firmware's expf:  {demo_host}");
    assert_eq!(
        m4, demo_host,
        "the firmware's line and the host's, with the same expf"
    );

    let single = run(&paper_config::<f32>());
    let host = line(&single);
    println!("host, this build's exp:     {host}");
    if host_exp_is_the_firmwares() {
        println!("the host's exp is the firmware's: the lines must be identical");
        assert_eq!(m4, host);
        return;
    }
    println!("the host's exp is not the firmware's: comparing within rounding");
    let double = run(&paper_config::<f64>());
    let (e_m4, w_m4) = parse(m4);
    assert_eq!(w_m4.len(), 3, "{m4}");
    // The printed digits: e_ss to a unit in its 4th significant digit, w to 1e-4 (each rounded
    // to half of that, twice: the host's and the firmware's).
    let e_unit = 10f64.powf(e_m4.abs().log10().floor() - 3.0);
    let e_tol = 2.0 * (f64_of(single.e_ss) - double.e_ss).abs() + e_unit;
    assert!(
        (e_m4 - double.e_ss).abs() <= e_tol,
        "e_ss on the M4F {e_m4:e} is {:e} mm from the f64 run's, more than {e_tol:e}",
        (e_m4 - double.e_ss).abs()
    );
    for (i, w) in w_m4.iter().enumerate() {
        let tol = 2.0 * (f64_of(single.w[i]) - double.w[i]).abs() + 1e-4;
        let d = (w - double.w[i]).abs();
        assert!(
            d <= tol,
            "w{i} on the M4F is {d:e} from the f64 run's, more than {tol:e}"
        );
    }
}
