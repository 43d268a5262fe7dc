//! The paper scenario end to end (`configs/paper.toml`: parse, build, 50001 samples, metrics)
//! without a trace, with the MCAP trace and with the CSV trace, and `bare_loop`, the same run as
//! one flat function: the floor the runner is measured against, in the same `cargo bench` run.

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use ismc_usm::bare_loop;
use usm_scenario::parse::{self, Format};
use usm_scenario::plan::TraceTargets;
use usm_sim::runner::{Run, RunOutcome};

fn run(bytes: &[u8], base_dir: &Path, targets: &TraceTargets) -> RunOutcome {
    let stop = AtomicBool::new(false);
    let run = Run {
        controller: None,
        base_dir,
        targets,
        stop: &stop,
    };
    run.on(&parse::parse(bytes, Format::Toml, &[]).expect("configs/paper.toml parses"))
        .expect("configs/paper.toml runs")
}

fn scenario(c: &mut Criterion) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let base_dir = root.join("configs");
    let bytes = std::fs::read(base_dir.join("paper.toml")).expect("configs/paper.toml");
    let out = tempfile::tempdir().expect("a temporary folder");
    let file = |name: &str| -> Option<PathBuf> { Some(out.path().join(name)) };

    let mut group = c.benchmark_group("scenario");
    group.sample_size(20);
    group.measurement_time(Duration::from_secs(10));
    group.bench_function("bare_loop", |b| b.iter(bare_loop::paper_scenario));
    let cases = [
        ("no-trace", TraceTargets::default()),
        (
            "mcap",
            TraceTargets {
                mcap: file("paper.mcap"),
                csv: None,
            },
        ),
        (
            "csv",
            TraceTargets {
                mcap: None,
                csv: file("paper.csv"),
            },
        ),
    ];
    for (name, targets) in cases {
        group.bench_function(name, |b| b.iter(|| run(&bytes, &base_dir, &targets)));
    }
    group.finish();
}

criterion_group!(benches, scenario);
criterion_main!(benches);
