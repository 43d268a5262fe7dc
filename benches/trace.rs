//! The trace's parts, on the paper scenario's own 50001 records (`configs/paper.toml` run once,
//! its CSV trace read back): encoding one record as its JSON message (and, for comparison, what
//! a single-precision encoding would cost), and writing them all to an MCAP file on one thread
//! with each compression, level and chunk size (the file sizes are printed).

use std::hint::black_box;
use std::path::Path;
use std::sync::atomic::AtomicBool;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use usm_scenario::parse::{self, Format};
use usm_scenario::plan::TraceTargets;
use usm_scenario::trace_settings::{Compression, McapOptions};
use usm_sim::faults::Faults;
use usm_sim::metrics::MetricsAccumulator;
use usm_sim::runner::Run;
use usm_sim::trace::{McapTrace, Reported, StepRecord, Weights, encode_step};

/// The paper scenario's trace records: `configs/paper.toml` run by the runner with a CSV trace,
/// read back (the CSV holds every number exactly).
fn paper_records() -> Vec<StepRecord> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let bytes = std::fs::read(root.join("configs/paper.toml")).expect("configs/paper.toml");
    let dir = tempfile::tempdir().expect("a temporary folder");
    let csv = dir.path().join("paper.csv");
    let stop = AtomicBool::new(false);
    let targets = TraceTargets {
        mcap: None,
        csv: Some(csv.clone()),
    };
    let run = Run {
        controller: None,
        base_dir: &root.join("configs"),
        targets: &targets,
        stop: &stop,
    };
    run.on(&parse::parse(&bytes, Format::Toml, &[]).expect("configs/paper.toml parses"))
        .expect("configs/paper.toml runs");
    let text = std::fs::read_to_string(&csv).expect("the CSV trace");
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().expect("a header").split(',').collect();
    let column = |name: &str| header.iter().position(|h| *h == name);
    let w: Vec<usize> = (0..).map_while(|i| column(&format!("w{i}"))).collect();
    lines
        .map(|line| {
            let row: Vec<f64> = line
                .split(',')
                .map(|x| x.parse().expect("a number"))
                .collect();
            let get = |name: &str| row[column(name).unwrap_or_else(|| panic!("no {name}"))];
            let opt =
                |name: &str| column(name).map_or(Reported::Absent, |i| Reported::Value(row[i]));
            let weights: Vec<f64> = w.iter().map(|&i| row[i]).collect();
            StepRecord {
                t: get("t"),
                x_ref: get("x_ref"),
                v_ref: get("v_ref"),
                a_ref: get("a_ref"),
                x: get("x"),
                v: get("v"),
                x_meas: Some(get("x_meas")),
                v_est: opt("v_est"),
                e: get("e"),
                u: get("u"),
                u_cmd: get("u_cmd"),
                friction: get("friction"),
                disturbance: get("disturbance"),
                sigma1: opt("sigma1"),
                theta: opt("theta"),
                km: opt("km").value(),
                w: (!weights.is_empty())
                    .then(|| Weights::new(&weights))
                    .flatten(),
                f_nn: opt("f_nn"),
                lambda_min: opt("lambda_min"),
                gate: opt("gate"),
                zeta: opt("zeta"),
                da1: opt("da1"),
                da0: opt("da0"),
                db0: opt("db0"),
                u_model: opt("u_model"),
                rejected: opt("rejected"),
                faults: Faults(get("faults") as u8),
            }
        })
        .collect()
}

/// The record as `encode_step` writes it, but each number the shortest decimal of its nearest
/// `f32` (about 9 significant digits instead of up to 17): an alternative the trace does not
/// take, since it would not hold the run's values exactly; measured here for what it would
/// save.
fn encode_step_f32(r: &StepRecord, out: &mut Vec<u8>) {
    use serde_json::ser::{CompactFormatter, Formatter};
    let fields = [
        ("t", Some(r.t)),
        ("x_ref", Some(r.x_ref)),
        ("v_ref", Some(r.v_ref)),
        ("a_ref", Some(r.a_ref)),
        ("x", Some(r.x)),
        ("v", Some(r.v)),
        ("x_meas", r.x_meas),
        ("v_est", r.v_est.value()),
        ("e", Some(r.e)),
        ("u", Some(r.u)),
        ("u_cmd", Some(r.u_cmd)),
        ("friction", Some(r.friction)),
        ("disturbance", Some(r.disturbance)),
        ("sigma1", r.sigma1.value()),
        ("theta", r.theta.value()),
        ("km", r.km),
    ];
    let mut first = true;
    out.push(b'{');
    for (name, x) in fields {
        if let Some(x) = x {
            out.extend_from_slice(if first { b"\"" } else { b",\"" });
            out.extend_from_slice(name.as_bytes());
            out.extend_from_slice(b"\":");
            let _ = CompactFormatter.write_f32(out, x as f32);
            first = false;
        }
    }
    if let Some(w) = &r.w {
        out.extend_from_slice(b",\"w\":[");
        for (i, x) in w.as_slice().iter().enumerate() {
            if i > 0 {
                out.push(b',');
            }
            let _ = CompactFormatter.write_f32(out, *x as f32);
        }
        out.push(b']');
    }
    if let Some(x) = r.f_nn.value() {
        out.extend_from_slice(b",\"f_nn\":");
        let _ = CompactFormatter.write_f32(out, x as f32);
    }
    out.push(b'}');
}

fn trace(c: &mut Criterion) {
    let records = paper_records();
    assert_eq!(records.len(), 50_001);
    let mut buffer = Vec::with_capacity(1024);
    let mut k = 0;
    let (mut f64_bytes, mut f32_bytes) = (0, 0);
    for r in &records {
        buffer.clear();
        encode_step(r, &mut buffer).expect("encodes");
        f64_bytes += buffer.len();
        buffer.clear();
        encode_step_f32(r, &mut buffer);
        f32_bytes += buffer.len();
    }
    eprintln!(
        "trace/encode: {:.0} B a record exact (f64), {:.0} B in f32",
        f64_bytes as f64 / records.len() as f64,
        f32_bytes as f64 / records.len() as f64
    );
    c.bench_function("trace/encode-step", |b| {
        b.iter(|| {
            buffer.clear();
            encode_step(black_box(&records[k]), &mut buffer).expect("encodes");
            k = (k + 1) % records.len();
            buffer.len()
        })
    });
    c.bench_function("trace/encode-step-f32", |b| {
        b.iter(|| {
            buffer.clear();
            encode_step_f32(black_box(&records[k]), &mut buffer);
            k = (k + 1) % records.len();
            buffer.len()
        })
    });

    let dir = tempfile::tempdir().expect("a temporary folder");
    let path = dir.path().join("trace.mcap");
    let metrics = MetricsAccumulator::new(1e-4, 1.0).finish(None, None);
    let mut group = c.benchmark_group("trace/mcap-50001");
    group.sample_size(10);
    group.measurement_time(Duration::from_secs(10));
    let mib = 1 << 20;
    for (name, compression, level, chunk_size) in [
        ("lz4-0", Compression::Lz4, 0, mib),
        ("lz4-0-chunk-256KiB", Compression::Lz4, 0, mib / 4),
        ("lz4-0-chunk-4MiB", Compression::Lz4, 0, 4 * mib),
        ("lz4-9", Compression::Lz4, 9, mib),
        ("zstd-1", Compression::Zstd, 1, mib),
        ("zstd-1-chunk-4MiB", Compression::Zstd, 1, 4 * mib),
        ("zstd-3", Compression::Zstd, 3, mib),
        ("none", Compression::None, 0, mib),
    ] {
        let options = McapOptions {
            compression,
            level,
            chunk_size,
        };
        let write = || {
            let mut trace = McapTrace::create(&path, "{}", &options).expect("creates");
            for (k, r) in records.iter().enumerate() {
                trace.write_step(k as u64 * 100_000, r).expect("writes");
            }
            trace.finish(5_000_000_000, &metrics).expect("finishes");
        };
        write();
        let size = std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0);
        eprintln!("trace/mcap-50001/{name}: {size} bytes");
        group.bench_function(name, |b| b.iter(write));
    }
    group.finish();
}

criterion_group!(benches, trace);
criterion_main!(benches);
