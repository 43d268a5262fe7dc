//! The runner streams its trace: peak heap use does not grow with the simulated duration.

use peak_alloc::PeakAlloc;
use usm_cli::parse::{self, Format, Override, Source, WithScenario};
use usm_cli::runner::{self, TraceTargets};
use usm_cli::scenario::Scenario;

#[global_allocator]
static HEAP: PeakAlloc = PeakAlloc;

/// Runs the parsed scenario with MCAP and CSV traces in `dir`; returns the peak heap use during
/// the run (bytes above what was in use before it) and the number of trace records.
struct Measure<'a> {
    dir: &'a std::path::Path,
}

impl WithScenario for Measure<'_> {
    type Output = (usize, u64);

    fn call<const N: usize>(self, mut scenario: Scenario<N>, source: &Source) -> (usize, u64) {
        scenario.resolve("paper", self.dir);
        let targets = TraceTargets {
            mcap: Some(self.dir.join("run.mcap")),
            csv: Some(self.dir.join("run.csv")),
        };
        let stop = std::sync::atomic::AtomicBool::new(false);
        HEAP.reset_peak_usage();
        let before = HEAP.current_usage();
        let outcome = runner::run(
            &scenario,
            source,
            scenario.controller.kind,
            self.dir,
            &targets,
            &stop,
        )
        .expect("the paper scenario runs");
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
    parse::parse(&bytes, Format::Toml, &[set], Measure { dir: dir.path() }).expect("parses")
}

/// 0.3 s and 3 s of simulated time (3001 and 30001 records, 1 MB and 10 MB of CSV): the peak
/// heap of the longer run stays within 25 % (plus 64 KiB) of the shorter one's. It is bounded by
/// the MCAP writer's current chunk, not by the trace.
#[test]
fn peak_heap_does_not_grow_with_duration() {
    let (short, n_short) = peak(0.3);
    let (long, n_long) = peak(3.0);
    assert_eq!((n_short, n_long), (3001, 30001));
    eprintln!("peak heap: {short} B for 0.3 s, {long} B for 3 s");
    assert!(
        long as f64 <= 1.25 * short as f64 + 65536.0,
        "peak heap grew with duration: {short} B for 0.3 s, {long} B for 3 s"
    );
}
