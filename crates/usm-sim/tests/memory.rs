//! The runner streams its trace: peak heap use does not grow with the simulated duration.

use peak_alloc::PeakAlloc;
use usm_scenario::parse::{self, Format, Override, Parsed};
use usm_scenario::plan::{Plan, TraceTargets};
use usm_sim::runner;

#[global_allocator]
static HEAP: PeakAlloc = PeakAlloc;

/// Runs the parsed scenario with MCAP and CSV traces in `dir`; returns the peak heap use during
/// the run (bytes above what was in use before it) and the number of trace records.
fn measure(parsed: Parsed, dir: &std::path::Path) -> (usize, u64) {
    let Parsed {
        mut scenario,
        source,
    } = parsed;
    {
        scenario.resolve("paper", dir);
        let targets = TraceTargets {
            mcap: Some(dir.join("run.mcap")),
            csv: Some(dir.join("run.csv")),
        };
        let stop = std::sync::atomic::AtomicBool::new(false);
        HEAP.reset_peak_usage();
        let before = HEAP.current_usage();
        let plan = Plan::new(&scenario, &source, scenario.controller.kind, dir)
            .and_then(|plan| plan.trace_to(&source, targets))
            .expect("the paper scenario checks");
        let outcome = runner::run(plan, &stop).expect("the paper scenario runs");
        (HEAP.peak_usage() - before, outcome.records)
    }
}

fn peak(duration: f64) -> (usize, u64) {
    let dir = tempfile::tempdir().expect("temp dir");
    let bytes = std::fs::read(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../configs/paper.toml"
    ))
    .expect("paper.toml");
    let set: Override = format!("duration={duration}").parse().expect("override");
    measure(
        parse::parse(&bytes, Format::Toml, &[set]).expect("parses"),
        dir.path(),
    )
}

/// 1 s and 4 s of simulated time (10001 and 40001 records, 5 MB and 20 MB of JSON, 3.5 MB and
/// 14 MB of CSV): the peak heap of both runs stays below the same 6 MiB, a quarter of the longer
/// trace. The bound is what the pipeline holds whatever the duration: the MCAP writer's current
/// chunk (1 MiB, and its compressed copy), and the batches of records on their way to the trace
/// writer's thread (at most 6 of 512 records with their JSON, 0.45 MB each). How many batches are
/// queued at the peak depends on how the two threads are scheduled, so the two runs' peaks are
/// not compared with each other.
#[test]
fn peak_heap_does_not_grow_with_duration() {
    let (short, n_short) = peak(1.0);
    let (long, n_long) = peak(4.0);
    assert_eq!((n_short, n_long), (10001, 40001));
    eprintln!("peak heap: {short} B for 1 s, {long} B for 4 s");
    for (duration, bytes) in [(1, short), (4, long)] {
        assert!(bytes < 6 << 20, "peak heap {bytes} B for {duration} s");
    }
}
