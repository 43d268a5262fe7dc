//! The trace's parts: encoding one record as its JSON message (and, for comparison, what a
//! single-precision encoding would cost), and writing the paper scenario's 50001 records to an
//! MCAP file with each compression, level and chunk size (the file sizes are printed).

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
        ("x_meas", Some(r.x_meas)),
        ("v_est", r.v_est),
        ("e", Some(r.e)),
        ("u", Some(r.u)),
        ("u_cmd", Some(r.u_cmd)),
        ("friction", Some(r.friction)),
        ("disturbance", Some(r.disturbance)),
        ("sigma1", r.sigma1),
        ("theta", r.theta),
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
    if let Some(x) = r.f_nn {
        out.extend_from_slice(b",\"f_nn\":");
        let _ = CompactFormatter.write_f32(out, x as f32);
    }
    out.push(b'}');
}

fn trace(c: &mut Criterion) {
    let records = records(50_001);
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
