//! The trace's parts: encoding one record as its JSON message, and writing the paper
//! scenario's 50001 records to an MCAP file with each compression (the file sizes are printed).

use std::hint::black_box;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use usm_cli::metrics::MetricsAccumulator;
use usm_cli::trace::{Compression, McapOptions, McapTrace, StepRecord, Weights, encode_step};

/// Records shaped like the paper scenario's: smooth signals with full-precision values.
fn records(n: usize) -> Vec<StepRecord> {
    let tau = std::f64::consts::TAU;
    (0..n)
        .map(|k| {
            let t = k as f64 * 1e-4;
            let (s, c) = (tau * t).sin_cos();
            let e = 1.3e-6 * (7.0 * tau * t).sin();
            StepRecord {
                t,
                x_ref: s,
                v_ref: tau * c,
                a_ref: -tau * tau * s,
                x: s + e,
                v: tau * c + 1e-4 * s,
                x_meas: s + e,
                v_est: None,
                e,
                u: 0.2 * c + 1e-3 * s,
                u_cmd: 0.2 * c + 1e-3 * s,
                friction: 1.5 + 0.5 * c.abs(),
                disturbance: 0.0,
                sigma1: Some(3e-5 * s),
                theta: Some(1e-3 * c),
                km: Some(0.0178 * t / 5.0),
                w: Weights::new(&[0.51 * t / 5.0, 0.51 * t / 5.0, 0.38 * t / 5.0]),
                f_nn: Some(1.4 * t / 5.0),
            }
        })
        .collect()
}

fn trace(c: &mut Criterion) {
    let records = records(50_001);
    let mut buffer = Vec::with_capacity(1024);
    let mut k = 0;
    c.bench_function("trace/encode-step", |b| {
        b.iter(|| {
            buffer.clear();
            encode_step(black_box(&records[k]), &mut buffer).expect("encodes");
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
    for (name, compression, level) in [
        ("lz4-0", Compression::Lz4, 0),
        ("zstd-1", Compression::Zstd, 1),
        ("zstd-3", Compression::Zstd, 3),
        ("none", Compression::None, 0),
    ] {
        let options = McapOptions {
            compression,
            level,
            ..McapOptions::default()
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
