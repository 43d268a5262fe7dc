//! One seed for everything random: reproducible, seed-sensitive, and with independent
//! sub-streams per consumer.

use rand_core_check::first_words;
use usm_plant::disturbance::{NoiseDisturbance, SumDisturbance};
use usm_plant::{
    DisturbanceConfig, FrictionConfig, PlantParams, RandomStreams, Sensor, SensorParams, SimConfig,
    Simulator, StreamId, StribeckParams,
};

mod rand_core_check {
    use usm_plant::{RandomStreams, StreamId};

    /// The first few 64-bit words of a sub-stream, through the crate's own generator.
    pub fn first_words(seed: u64, id: StreamId, n: usize) -> Vec<u64> {
        use rand_core::Rng;
        let mut rng = RandomStreams::new(seed).stream(id);
        (0..n).map(|_| rng.next_u64()).collect()
    }
}

fn noisy_sensor() -> SensorParams {
    SensorParams {
        noise_std: 1e-3,
        velocity_noise_std: 0.1,
        ..SensorParams::default()
    }
}

fn sensor_noise(seed: u64, params: &SensorParams, n: usize) -> Vec<(f64, f64)> {
    let mut s = Sensor::new(params, &RandomStreams::new(seed)).expect("valid");
    (0..n)
        .map(|_| {
            let m = s.measure(0.0, 0.0);
            (m.x, m.v.unwrap_or(f64::NAN))
        })
        .collect()
}

#[test]
fn same_seed_same_noise_other_seed_other_noise() {
    let a = sensor_noise(7, &noisy_sensor(), 1000);
    let b = sensor_noise(7, &noisy_sensor(), 1000);
    let c = sensor_noise(8, &noisy_sensor(), 1000);
    assert_eq!(a, b);
    let differing = a.iter().zip(&c).filter(|(p, q)| p.0 != q.0).count();
    assert_eq!(
        differing, 1000,
        "another seed gives other numbers at every sample"
    );
    // the noise has the asked-for spread (std error of the std: 1/sqrt(2n) = 2.2 %)
    let std = (a.iter().map(|p| p.0 * p.0).sum::<f64>() / 1000.0).sqrt();
    assert!((std - 1e-3).abs() < 0.1e-3, "std {std}");
}

#[test]
fn sub_streams_are_independent() {
    // The position noise does not change when the velocity noise is switched off ...
    let with_v = sensor_noise(3, &noisy_sensor(), 500);
    let without_v = sensor_noise(
        3,
        &SensorParams {
            velocity_noise_std: 0.0,
            ..noisy_sensor()
        },
        500,
    );
    for (a, b) in with_v.iter().zip(&without_v) {
        assert_eq!(a.0, b.0);
        assert_eq!(b.1, 0.0);
    }
    // ... position and velocity noise are different streams ...
    let pos: Vec<f64> = with_v.iter().map(|p| p.0 / 1e-3).collect();
    let vel: Vec<f64> = with_v.iter().map(|p| p.1 / 0.1).collect();
    assert!(pos.iter().zip(&vel).all(|(a, b)| a != b));
    // ... and the sub-streams of one seed are distinct generators.
    assert_ne!(
        first_words(3, StreamId::SENSOR_POSITION, 4),
        first_words(3, StreamId::SENSOR_VELOCITY, 4)
    );
    assert_ne!(
        first_words(3, StreamId::disturbance_noise(0), 4),
        first_words(3, StreamId::disturbance_noise(1), 4)
    );
}

fn noise_term(std: f64, bandwidth: f64) -> DisturbanceConfig {
    DisturbanceConfig::Noise(NoiseDisturbance { std, bandwidth })
}

#[test]
fn adding_a_noise_source_leaves_the_others_unchanged() {
    let streams = RandomStreams::new(11);
    let mut one = DisturbanceConfig::Sum(SumDisturbance {
        terms: vec![noise_term(1.0, 50.0)],
    })
    .build(&streams)
    .expect("valid");
    let mut two = DisturbanceConfig::Sum(SumDisturbance {
        terms: vec![noise_term(1.0, 50.0), noise_term(0.5, 200.0)],
    })
    .build(&streams)
    .expect("valid");
    let mut alone = noise_term(0.5, 200.0).build(&streams).expect("valid");
    let mut second_only = DisturbanceConfig::Sum(SumDisturbance {
        terms: vec![noise_term(0.0, 50.0), noise_term(0.5, 200.0)],
    })
    .build(&streams)
    .expect("valid");
    let mut same_as_alone = 0;
    for k in 0..2000 {
        let t = k as f64 * 3.1e-4;
        let d1 = one.value(t);
        let d2 = two.value(t);
        let d_second = second_only.value(t);
        // appending a term leaves the first one's numbers unchanged: two = one + second
        assert!((d2 - d1 - d_second).abs() < 1e-12, "t {t}");
        // the second term draws from its own stream (noise #1), not from noise #0's
        if alone.value(t) == d_second {
            same_as_alone += 1;
        }
    }
    assert_eq!(same_as_alone, 0);
    // A sensor on the same seed draws the same numbers whether or not a disturbance noise
    // is also drawing.
    let mut sensor_a = Sensor::new(&noisy_sensor(), &streams).expect("valid");
    let mut sensor_b = Sensor::new(&noisy_sensor(), &streams).expect("valid");
    let mut dist = noise_term(1.0, 50.0).build(&streams).expect("valid");
    for k in 0..500 {
        let _ = dist.value(k as f64 * 1e-4);
        assert_eq!(sensor_a.measure(0.0, 0.0), sensor_b.measure(0.0, 0.0));
    }
}

fn run(seed: u64) -> Vec<(f64, f64, f64)> {
    let plant = PlantParams {
        friction: FrictionConfig::Stribeck(StribeckParams::default()),
        ..PlantParams::default()
    };
    let disturbance = DisturbanceConfig::Sum(SumDisturbance {
        terms: vec![noise_term(5.0, 100.0), noise_term(1.0, 1000.0)],
    });
    let streams = RandomStreams::new(seed);
    let mut sim =
        Simulator::new(&plant, &disturbance, &SimConfig::default(), 1e-4, &streams).expect("valid");
    let mut sensor = Sensor::new(&noisy_sensor(), &streams).expect("valid");
    (0..3000)
        .map(|k| {
            let s = sim.state();
            let m = sensor.measure(s.x, s.v);
            let u = 1e-3 * (k as f64 * 1e-3).sin() - 0.1 * m.x;
            let r = sim.step(u).expect("finite");
            (r.next.x, r.disturbance, m.x)
        })
        .collect()
}

#[test]
fn a_seed_reproduces_a_run_bit_for_bit() {
    let a = run(2024);
    let b = run(2024);
    assert_eq!(a, b);
    let c = run(2025);
    assert!(a.iter().zip(&c).filter(|(p, q)| p.1 != q.1).count() > 2900);
    assert_ne!(a.last(), c.last());
}

#[test]
fn seed_expansion_is_pinned() {
    // The key is four SplitMix64 outputs of the seed, little-endian; for seed 0 the first is
    // 0xE220A8397B1DCDAF (the SplitMix64 reference sequence).
    let key = RandomStreams::new(0).key();
    assert_eq!(key[..8], 0xE220_A839_7B1D_CDAFu64.to_le_bytes());
    // Regression pin of the generator itself (ChaCha8, stream 1, seed 0): a change here means
    // a dependency update changed every noise sequence.
    let words = first_words(0, StreamId::SENSOR_POSITION, 2);
    assert_eq!(words, PINNED, "ChaCha8 output changed: {words:#x?}");
}

const PINNED: [u64; 2] = [0x040f_9883_ab9f_594a, 0xa036_7242_560a_4383];
