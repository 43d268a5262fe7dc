//! References: derivatives against central finite differences of themselves, shapes, and
//! CSV parsing errors.

use usm_plant::reference::{
    CsvParams, CsvTrajectory, MultiSineParams, PointToPointParams, SineComponent, SineParams,
    TriangleParams,
};
use usm_plant::{ConfigError, RefSample, Reference, ReferenceConfig};

/// Checks x' against the central difference of x, and x'' against that of x', at `times`;
/// the tolerance is `rel` times the largest |x'| (resp. |x''|) seen.
fn check_derivatives(name: &str, r: &impl Reference, times: &[f64], rel: f64) {
    let h = 1e-6;
    let samples: Vec<RefSample> = times.iter().map(|&t| r.sample(t)).collect();
    let vmax = samples.iter().map(|s| s.v.abs()).fold(1e-3, f64::max);
    let amax = samples.iter().map(|s| s.a.abs()).fold(1e-3, f64::max);
    for (&t, s) in times.iter().zip(&samples) {
        let (p, m) = (r.sample(t + h), r.sample(t - h));
        let fd_v = (p.x - m.x) / (2.0 * h);
        let fd_a = (p.v - m.v) / (2.0 * h);
        assert!(
            (s.v - fd_v).abs() <= rel * vmax,
            "{name}: t = {t}: x' = {} but FD of x = {fd_v}",
            s.v
        );
        assert!(
            (s.a - fd_a).abs() <= rel * amax,
            "{name}: t = {t}: x'' = {} but FD of x' = {fd_a}",
            s.a
        );
    }
}

fn times(t0: f64, t1: f64) -> Vec<f64> {
    // an irrational-ish step, so the samples do not sit on the pieces' joints
    let step = 0.001_237_9;
    let n = ((t1 - t0) / step) as usize;
    (0..n).map(|k| t0 + k as f64 * step).collect()
}

fn build(cfg: ReferenceConfig) -> usm_plant::Trajectory {
    cfg.build().expect("valid reference")
}

#[test]
fn sine_derivatives_and_values() {
    let p = SineParams {
        amplitude: 0.7,
        frequency: 3.0,
        phase: 0.4,
        offset: -0.2,
        ramp_in: 0.0,
    };
    let r = build(ReferenceConfig::Sine(p.clone()));
    check_derivatives("sine", &r, &times(0.0, 1.0), 1e-6);
    let t = 0.123;
    let arg = std::f64::consts::TAU * 3.0 * t + 0.4;
    let s = r.sample(t);
    assert!((s.x - (-0.2 + 0.7 * arg.sin())).abs() < 1e-15);
    // the same sine ramped in over 0.3 s
    let r = build(ReferenceConfig::Sine(SineParams { ramp_in: 0.3, ..p }));
    check_derivatives("sine + ramp", &r, &times(0.0, 1.0), 1e-6);
}

#[test]
fn ramp_in_starts_at_rest_and_hands_over_exactly() {
    let p = SineParams {
        phase: 1.0,
        ramp_in: 0.25,
        ..SineParams::default()
    };
    let ramped = build(ReferenceConfig::Sine(p.clone()));
    let plain = build(ReferenceConfig::Sine(SineParams { ramp_in: 0.0, ..p }));
    let s0 = ramped.sample(0.0);
    assert_eq!(s0.x, plain.sample(0.0).x, "starts at r(0)");
    assert_eq!((s0.v, s0.a), (0.0, 0.0), "from rest");
    // just inside the window: velocity ~ 0, not the full-speed kick of the plain sine
    assert!(ramped.sample(1e-3).v.abs() < 1e-3 * plain.sample(1e-3).v.abs());
    for t in [0.25, 0.3, 0.9] {
        assert_eq!(ramped.sample(t), plain.sample(t));
    }
    // and the window is C2 at its end: derivatives continuous across t = T
    let (a, b) = (ramped.sample(0.25 - 1e-9), ramped.sample(0.25 + 1e-9));
    assert!((a.v - b.v).abs() < 1e-6 && (a.a - b.a).abs() < 1e-5);
}

#[test]
fn multi_sine_derivatives() {
    let r = build(ReferenceConfig::MultiSine(MultiSineParams {
        components: vec![
            SineComponent {
                amplitude: 1.0,
                frequency: 1.0,
                phase: 0.0,
            },
            SineComponent {
                amplitude: 0.2,
                frequency: 7.0,
                phase: 0.5,
            },
        ],
        offset: 0.1,
        ramp_in: 0.2,
    }));
    check_derivatives("multi-sine", &r, &times(0.0, 1.0), 1e-6);
    let s = r.sample(0.5);
    let by_hand =
        0.1 + (std::f64::consts::PI).sin() + 0.2 * (std::f64::consts::TAU * 3.5 + 0.5).sin();
    assert!((s.x - by_hand).abs() < 1e-12);
}

#[test]
fn triangle_is_constant_speed_with_smooth_reversals() {
    let p = TriangleParams {
        amplitude: 0.5,
        period: 2.0,
        reversal: 0.2,
        offset: 0.1,
        ramp_in: 0.0,
    };
    let r = build(ReferenceConfig::Triangle(p));
    check_derivatives("triangle", &r, &times(0.0, 4.0), 1e-5);
    // extremes at P/4 and 3P/4, at rest there
    let peak = r.sample(0.5);
    let trough = r.sample(1.5);
    assert!((peak.x - 0.6).abs() < 1e-12 && peak.v.abs() < 1e-12);
    assert!((trough.x + 0.4).abs() < 1e-12 && trough.v.abs() < 1e-12);
    // constant speed between reversals: V = A / (P/4 - 3 T_r / 16) = 0.5 / 0.4625
    let v = 0.5 / (0.5 - 3.0 * 0.2 / 16.0);
    for t in [0.0, 0.2, 0.61, 1.0, 1.39, 1.61, 2.0] {
        let s = r.sample(t);
        assert!((s.v.abs() - v).abs() < 1e-12, "t {t}: v {}", s.v);
        assert_eq!(s.a, 0.0);
    }
    // it spans exactly [offset - A, offset + A], and |x''| <= 3 V / T_r
    let xs: Vec<RefSample> = times(0.0, 2.0).iter().map(|&t| r.sample(t)).collect();
    let xmax = xs.iter().map(|s| s.x).fold(f64::MIN, f64::max);
    let xmin = xs.iter().map(|s| s.x).fold(f64::MAX, f64::min);
    assert!(xmax <= 0.6 + 1e-12 && xmin >= -0.4 - 1e-12);
    assert!(xs.iter().all(|s| s.a.abs() <= 3.0 * v / 0.2 + 1e-9));
    // periodic
    assert!((r.sample(0.3).x - r.sample(2.3).x).abs() < 1e-12);
}

#[test]
fn point_to_point_respects_its_bounds() {
    // long (cruise at v_max), medium (no cruise) and short (never reaches a_max) moves
    // moves from 0.5 mm by `delta`
    for (delta, v_max, a_max, j_max, cruises) in [
        (2.0, 5.0, 100.0, 1e4, true),
        (0.2, 5.0, 100.0, 1e4, false),
        (-1e-3, 5.0, 100.0, 1e4, false),
        (-3.0, 2.0, 50.0, 2e3, true),
    ] {
        let target = 0.5 + delta;
        let p = PointToPointParams {
            start: 0.5,
            target,
            t_start: 0.1,
            v_max,
            a_max,
            j_max,
            ramp_in: 0.0,
        };
        let r = build(ReferenceConfig::PointToPoint(p.clone()));
        let plan = p.build().expect("valid");
        let t_end = plan.t_end();
        let ts = times(0.0, t_end + 0.1);
        check_derivatives("point-to-point", &r, &ts, 1e-4);
        let samples: Vec<RefSample> = ts.iter().map(|&t| r.sample(t)).collect();
        let vm = samples.iter().map(|s| s.v.abs()).fold(0.0, f64::max);
        let am = samples.iter().map(|s| s.a.abs()).fold(0.0, f64::max);
        assert!(vm <= v_max * (1.0 + 1e-12), "v {vm} > {v_max}");
        assert!(am <= a_max * (1.0 + 1e-12), "a {am} > {a_max}");
        // jerk: finite differences of x'' never exceed the bound
        for w in samples.windows(2) {
            let jerk = (w[1].a - w[0].a).abs() / 0.001_237_9;
            assert!(jerk <= j_max * (1.0 + 1e-9), "jerk {jerk} > {j_max}");
        }
        // it arrives, at rest, and holds before and after
        let end = r.sample(t_end);
        assert_eq!((end.x, end.v, end.a), (target, 0.0, 0.0));
        let near = r.sample(t_end - 1e-9);
        assert!(
            (near.x - target).abs() < 1e-9,
            "continuous at the end: {}",
            near.x - target
        );
        assert_eq!(r.sample(0.05).x, 0.5);
        // long move: it cruises at exactly v_max (mid-way, in the move's direction)
        if cruises {
            assert!((plan.peak_speed() - v_max).abs() < 1e-12);
            let mid = r.sample(0.5 * (0.1 + t_end));
            assert!((mid.v.abs() - v_max).abs() < 1e-9 && mid.v * (target - 0.5) > 0.0);
        } else {
            assert!(plan.peak_speed() < v_max);
        }
        if delta == -1e-3 {
            // so short that the acceleration peaks at sqrt(v_p J) < a_max
            assert!(am < 0.5 * a_max, "a {am}");
        }
    }
}

const CSV: &str = "# a test trajectory\n\
time,position\n\
0.0, 0.0\n\
0.1, 0.05\n\
\n\
0.2, 0.2\n\
0.35, 0.4\n\
0.5, 0.45\n\
0.6, 0.45\n";

#[test]
fn csv_spline_passes_through_samples_with_smooth_derivatives() {
    let r = CsvTrajectory::parse_str(CSV).expect("valid CSV");
    assert_eq!(r.len(), 6);
    for (t, x) in [
        (0.0, 0.0),
        (0.1, 0.05),
        (0.2, 0.2),
        (0.35, 0.4),
        (0.5, 0.45),
        (0.6, 0.45),
    ] {
        assert!((r.sample(t).x - x).abs() < 1e-14, "through ({t}, {x})");
    }
    check_derivatives("csv", &r, &times(0.001, 0.599), 1e-5);
    // x' is continuous at the knots; x'' too (C2)
    for t in [0.1, 0.2, 0.35, 0.5] {
        let (a, b) = (r.sample(t - 1e-10), r.sample(t + 1e-10));
        assert!((a.v - b.v).abs() < 1e-6 && (a.a - b.a).abs() < 1e-6);
    }
    // at rest at both ends and outside the span
    assert!(r.sample(0.0).v.abs() < 1e-12 && r.sample(0.6).v.abs() < 1e-12);
    assert_eq!(
        r.sample(-1.0),
        RefSample {
            x: 0.0,
            v: 0.0,
            a: 0.0
        }
    );
    assert_eq!(r.sample(9.0).x, 0.45);
    // the bytes entry point and the file reader agree
    assert_eq!(
        CsvTrajectory::parse_bytes(CSV.as_bytes()).expect("valid"),
        r
    );
    let dir = std::env::temp_dir().join(format!("usm-plant-csv-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    std::fs::write(dir.join("traj.csv"), CSV).expect("write");
    let cfg = ReferenceConfig::Csv(CsvParams {
        path: "traj.csv".to_string(),
        ramp_in: 0.0,
    });
    let built = cfg.build_with_base(&dir).expect("readable");
    assert_eq!(built.sample(0.27), r.sample(0.27));
    let missing = ReferenceConfig::Csv(CsvParams {
        path: "nope.csv".to_string(),
        ramp_in: 0.0,
    })
    .build_with_base(&dir)
    .expect_err("no such file");
    assert!(matches!(missing, ConfigError::Io { ref path, .. } if path.ends_with("nope.csv")));
    std::fs::remove_dir_all(&dir).expect("clean up");
}

fn csv_error_line(text: &str) -> (usize, String) {
    match CsvTrajectory::parse_str(text) {
        Err(ConfigError::Csv { line, message }) => (line, message),
        other => panic!("expected a CSV error, got {other:?}"),
    }
}

#[test]
fn csv_errors_give_the_line() {
    let (line, msg) = csv_error_line("t,x\n0,0\n0.1,1\n0.2,abc\n0.3,1\n");
    assert_eq!(line, 4, "{msg}");
    assert!(msg.contains("abc"));
    let (line, msg) = csv_error_line("0,0\n0.1,1\n# note\n0.1,2\n");
    assert_eq!(line, 4);
    assert!(msg.contains("increase"), "{msg}");
    let (line, msg) = csv_error_line("0,0\n0.1,1,7\n");
    assert_eq!(line, 2);
    assert!(msg.contains("2 comma-separated fields"), "{msg}");
    let (line, _) = csv_error_line("0,0\nx,1\n");
    assert_eq!(line, 2, "a header is only allowed first");
    let (line, msg) = csv_error_line("time,position\n0,0\n");
    assert!(line == 2 && msg.contains("at least 2"), "{line}: {msg}");
    let (line, msg) = csv_error_line("0,0\n0.1,inf\n");
    assert!(line == 2 && msg.contains("finite"), "{msg}");
    let bad_utf8 = b"0,0\n0.1,1\n0.2,\xff\n";
    match CsvTrajectory::parse_bytes(bad_utf8) {
        Err(ConfigError::Csv { line, .. }) => assert_eq!(line, 3),
        other => panic!("expected a CSV error, got {other:?}"),
    }
}
