//! The trace files written and read back.

use super::record::example;
use super::*;
use crate::faults::Faults;
use crate::metrics::MetricsAccumulator;
use usm_scenario::trace_settings::McapOptions;

/// A value only some runs have: absent in a run without it whatever the sample says;
/// in a run with it, missing where the controller computed none or was at fault.
#[test]
fn a_value_of_some_runs_is_absent_missing_or_itself() {
    use Reported::{Absent, Missing, Value};
    for (present, value, missing, expected) in [
        (false, Some(2.0), false, Absent),
        (false, None, true, Absent),
        (true, Some(2.0), false, Value(2.0)),
        (true, Some(2.0), true, Missing),
        (true, None, false, Missing),
        (true, None, true, Missing),
    ] {
        assert_eq!(
            Reported::when(present, value, missing),
            expected,
            "{present} {value:?} {missing}"
        );
    }
}

#[test]
fn mcap_trace_reads_back_with_its_schema_channels_metadata_and_messages() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("run.mcap");
    let w = [1.0, -2.0, 0.5];
    let mut trace =
        McapTrace::create(&path, r#"{"name":"test"}"#, &McapOptions::default()).expect("create");
    assert!(!path.exists(), "nothing under the final name before finish");
    for k in 0..100 {
        trace
            .write_step(k as u64 * 1_000_000, &example(k, &w))
            .expect("write");
    }
    let metrics = MetricsAccumulator::new(1e-3, 0.0).finish(None, None);
    let written = trace.finish(100_000_000, &metrics).expect("finish");
    assert_eq!(written, path);
    let leftovers: Vec<_> = std::fs::read_dir(dir.path()).expect("dir").collect();
    assert_eq!(leftovers.len(), 1, "the temporary file is gone");

    let bytes = std::fs::read(&path).expect("read back");
    let summary = mcap::Summary::read(&bytes)
        .expect("summary")
        .expect("has a summary");
    let topics: Vec<_> = summary.channels.values().map(|c| c.topic.clone()).collect();
    assert!(topics.contains(&STEP_TOPIC.to_owned()) && topics.contains(&METRICS_TOPIC.to_owned()));
    for channel in summary.channels.values() {
        let schema = channel.schema.as_ref().expect("every channel has a schema");
        assert_eq!(channel.message_encoding, "json");
        assert_eq!(schema.encoding, "jsonschema");
        let parsed: serde_json::Value = serde_json::from_slice(&schema.data).expect("JSON");
        assert_eq!(
            parsed["title"],
            serde_json::Value::from(schema.name.as_str())
        );
    }
    let index = &summary.metadata_indexes[0];
    let meta = mcap::read::metadata(&bytes, index).expect("metadata");
    assert_eq!(meta.name, SCENARIO_METADATA);
    assert_eq!(meta.metadata[SCENARIO_KEY], r#"{"name":"test"}"#);

    let mut steps = 0;
    for message in mcap::MessageStream::new(&bytes).expect("stream") {
        let message = message.expect("message");
        let value: serde_json::Value = serde_json::from_slice(&message.data).expect("JSON");
        if message.channel.topic == STEP_TOPIC {
            assert_eq!(message.log_time, steps * 1_000_000);
            assert_eq!(message.publish_time, message.log_time);
            assert_eq!(value["w"], serde_json::json!([1.0, -2.0, 0.5]));
            assert!(value.get("v_est").is_none(), "absent fields are omitted");
            steps += 1;
        } else {
            assert_eq!(value["samples"], 0);
        }
    }
    assert_eq!(steps, 100);
}

/// The hand-written encoder writes exactly the bytes of serde_json's `Serialize` of the
/// record: for every combination of optional fields, and for awkward numbers (zero of both
/// signs, subnormals, the extremes, integers, non-finite values, which JSON has as null).
#[test]
fn encode_step_is_serde_json_to_the_byte() {
    let awkward = [
        0.0,
        -0.0,
        5e-324,
        -2.2250738585072014e-308,
        f64::MAX,
        f64::MIN_POSITIVE,
        1.0,
        -3.0,
        1e21,
        1e-7,
        0.1 + 0.2,
        std::f64::consts::PI,
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
    ];
    let mut buffer = Vec::new();
    for k in 0..1024_usize {
        let pick = |i: usize| awkward[(k * 7 + i * 3) % awkward.len()];
        let some = |bit: usize, x: f64| (k >> bit & 1 == 1).then_some(x);
        // Absent, missing, or a value, by two bits of k.
        let reported = |bit: usize, x: f64| match (k >> bit & 1, k >> (bit + 4) & 1) {
            (0, _) => Reported::Absent,
            (1, 0) => Reported::Value(x),
            _ => Reported::Missing,
        };
        let w: Vec<f64> = (0..k % 9).map(pick).collect();
        let mut r = example(k, &w);
        r.x = pick(0);
        r.e = pick(1);
        r.u = pick(2);
        r.friction = pick(3);
        r.v_est = reported(0, pick(4));
        r.sigma1 = reported(1, pick(5));
        r.theta = reported(2, pick(6));
        r.km = some(3, pick(7));
        r.f_nn = reported(4, pick(8));
        // the composite law's values: absent, a value or missing, by k's base-3 digits
        let ternary = |digit: u32, x: f64| match k / 3_usize.pow(digit) % 3 {
            0 => Reported::Absent,
            1 => Reported::Value(x),
            _ => Reported::Missing,
        };
        r.lambda_min = ternary(1, pick(10));
        r.gate = ternary(2, pick(11));
        r.zeta = ternary(3, pick(12));
        r.da1 = ternary(4, pick(13));
        r.da0 = ternary(5, pick(14));
        r.db0 = ternary(6, pick(15));
        r.u_model = ternary(0, pick(16));
        r.rejected = ternary(7, [0.0, 1.0][k % 2]);
        r.x_meas = (k % 5 != 0).then(|| pick(9));
        if k >> 5 & 1 == 1 {
            r.w = None;
        }
        if k >> 6 & 1 == 1 {
            // Every width of the integer: 1, 2 and 3 digits.
            r.faults = Faults([1, 64, 255, 8, 130, 37][k % 6]);
        }
        buffer.clear();
        encode_step(&r, &mut buffer).expect("encodes");
        let expected = serde_json::to_vec(&r).expect("serde_json");
        assert_eq!(
            String::from_utf8_lossy(&buffer),
            String::from_utf8_lossy(&expected),
            "record {k}"
        );
    }
}

/// A trace writer dropped before `finish` (a failed or interrupted run) leaves no file;
/// finished, it writes both, with every record in order.
#[test]
fn trace_writer_commits_only_when_finished() {
    let dir = tempfile::tempdir().expect("temp dir");
    let (mcap, csv) = (dir.path().join("a.mcap"), dir.path().join("a.csv"));
    let w = [1.0, 2.0];
    let options = McapOptions::default();
    {
        let mut writer = TraceWriter::start(Some(&mcap), Some(&csv), "{}", &options)
            .expect("starts")
            .expect("two files");
        for k in 0..2000 {
            writer.push(k as u64, example(k, &w)).expect("queued");
        }
    }
    assert_eq!(std::fs::read_dir(dir.path()).expect("dir").count(), 0);

    let mut writer = TraceWriter::start(Some(&mcap), Some(&csv), "{}", &options)
        .expect("starts")
        .expect("two files");
    for k in 0..2000 {
        writer
            .push(k as u64 * 1000, example(k, &w))
            .expect("queued");
    }
    let metrics = MetricsAccumulator::new(1e-3, 0.0).finish(None, None);
    let written = writer.finish(2_000_000, &metrics).expect("finishes");
    assert_eq!(written.mcap.as_deref(), Some(mcap.as_path()));
    assert_eq!(written.csv.as_deref(), Some(csv.as_path()));
    assert_eq!(std::fs::read_dir(dir.path()).expect("dir").count(), 2);
    let bytes = std::fs::read(&mcap).expect("read");
    let times: Vec<u64> = mcap::MessageStream::new(&bytes)
        .expect("stream")
        .map(|m| m.expect("message"))
        .filter(|m| m.channel.topic == STEP_TOPIC)
        .map(|m| m.log_time)
        .collect();
    assert_eq!(times, (0..2000).map(|k| k * 1000).collect::<Vec<u64>>());
    let rows = std::fs::read_to_string(&csv).expect("read").lines().count();
    assert_eq!(rows, 2001, "a header and 2000 rows");
    assert!(
        TraceWriter::start(None, None, "{}", &options)
            .expect("nothing to start")
            .is_none()
    );
}

#[test]
fn an_unfinished_trace_leaves_nothing_behind() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("half.mcap");
    {
        let mut trace = McapTrace::create(&path, "{}", &McapOptions::default()).expect("create");
        trace.write_step(0, &example(0, &[0.0])).expect("write");
        let mut csv = CsvTrace::create(&dir.path().join("half.csv")).expect("create");
        csv.write_step(&example(0, &[0.0])).expect("write");
        // Dropped without finish: a failed run.
    }
    assert_eq!(std::fs::read_dir(dir.path()).expect("dir").count(), 0);
}

#[test]
fn unwritable_path_is_an_error_that_names_it() {
    let err = McapTrace::create(
        std::path::Path::new("/nonexistent-dir/x.mcap"),
        "{}",
        &McapOptions::default(),
    )
    .err()
    .expect("cannot create");
    assert!(err.to_string().contains("/nonexistent-dir/x.mcap"), "{err}");
}

#[test]
fn csv_columns_follow_the_record_and_numbers_round_trip() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("run.csv");
    let w = [0.1, 0.2];
    let mut csv = CsvTrace::create(&path).expect("create");
    for k in 0..3 {
        csv.write_step(&example(k, &w)).expect("write");
    }
    csv.finish().expect("finish");
    let text = std::fs::read_to_string(&path).expect("read");
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some(
            "t,x_ref,v_ref,a_ref,x,v,x_meas,e,u,u_cmd,friction,disturbance,sigma1,theta,km,w0,w1,f_nn,faults"
        )
    );
    let row: Vec<f64> = lines
        .nth(1)
        .expect("second row")
        .split(',')
        .map(|s| s.parse().expect("a number"))
        .collect();
    let r = example(1, &w);
    assert_eq!(row[0], r.t);
    assert_eq!(row[1], r.x_ref);
    assert_eq!(
        row[12],
        1.0 / 3.0,
        "shortest round-trip digits read back exactly"
    );
    assert_eq!(&row[15..17], &w);
}
