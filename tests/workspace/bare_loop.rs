//! The flat loop that `cargo bench` measures the runner against computes the same run: its
//! `e_ss`, final weights and `km` on the paper scenario equal the runner's on
//! `configs/paper.toml` to the last digit the metrics table prints, and to the bit.

use std::path::Path;
use std::sync::atomic::AtomicBool;

use ismc_usm::bare_loop;
use usm_scenario::parse::{self, Format};
use usm_scenario::plan::TraceTargets;
use usm_sim::report::number;
use usm_sim::runner::{Run, RunOutcome};

fn run_paper_toml() -> RunOutcome {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let path = root.join("configs/paper.toml");
    let bytes = std::fs::read(&path).expect("configs/paper.toml is readable");
    let stop = AtomicBool::new(false);
    let run = Run {
        controller: None,
        base_dir: &root.join("configs"),
        targets: &TraceTargets::default(),
        stop: &stop,
    };
    run.on(&parse::parse(&bytes, Format::Toml, &[]).expect("configs/paper.toml parses"))
        .expect("configs/paper.toml runs")
}

#[test]
fn bare_loop_computes_the_runners_paper_scenario() {
    let product = run_paper_toml();
    let bare = bare_loop::paper_scenario();
    let m = &product.metrics;
    assert_eq!(m.samples, 50_001);
    let e_ss = m.e_ss.expect("the run reaches t_settle");
    assert_eq!(number(Some(bare.e_ss)), number(Some(e_ss)), "e_ss");
    let w = m.w.as_deref().expect("ISMC-NN has weights");
    for (i, (b, p)) in bare.w.iter().zip(w).enumerate() {
        assert_eq!(number(Some(*b)), number(Some(*p)), "w{i}");
    }
    let km = m.km.expect("km");
    assert_eq!(number(Some(bare.km)), number(Some(km)), "km");
    // The same evaluation order and functions: not only the printed digits agree.
    assert_eq!(bare.e_ss.to_bits(), e_ss.to_bits(), "e_ss to the bit");
    for (i, (b, p)) in bare.w.iter().zip(w).enumerate() {
        assert_eq!(b.to_bits(), p.to_bits(), "w{i} to the bit: {b} vs {p}");
    }
    assert_eq!(bare.km.to_bits(), km.to_bits(), "km to the bit");
}

/// The loop is the paper's: e_ss is in the band the project reports for the paper scenario
/// (1e-6 mm), far below the paper's 0.005 mm, and ISMC-NN's weights have moved from 0.
#[test]
fn bare_loop_tracks() {
    let bare = bare_loop::paper_scenario();
    assert!(
        bare.e_ss > 1e-7 && bare.e_ss < 1e-5,
        "e_ss = {:e}",
        bare.e_ss
    );
    assert!(bare.w.iter().all(|w| *w > 0.1), "w = {:?}", bare.w);
}
