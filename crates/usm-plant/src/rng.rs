//! One seeded random stream per scenario, split into independent sub-streams per consumer.
//!
//! The generator is ChaCha8 ([`rand_chacha::ChaCha8Rng`]), a stable, portable, seekable stream
//! cipher. The scenario's `seed` (a `u64`) is expanded to ChaCha's 256-bit key by SplitMix64
//! (four outputs, each little-endian), so the key does not depend on how a `rand_core` version
//! implements `seed_from_u64`. Each consumer gets its own ChaCha *stream* (the 64-bit nonce, set
//! with `set_stream`) of that one key: the [`StreamId`] constants below are fixed, so adding or
//! removing one noise source never changes the numbers another one draws.
//!
//! Gaussian samples use the Box-Muller transform on two 53-bit uniforms in (0, 1], documented
//! on [`box_muller`], so they do not depend on a distribution crate's algorithm either.

use rand_chacha::ChaCha8Rng;
use rand_core::{Rng, SeedableRng};

/// Identifier of an independent sub-stream of the scenario's seed (the ChaCha nonce).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct StreamId(pub u64);

impl StreamId {
    /// The sensor's position noise.
    pub const SENSOR_POSITION: Self = Self(1);
    /// The sensor's velocity noise.
    pub const SENSOR_VELOCITY: Self = Self(2);
    /// The sensor's position spikes (`[sensor.faults] spikes`).
    pub const SENSOR_SPIKES: Self = Self(3);
    /// The sensor's lost samples (`[sensor.faults] dropouts`).
    pub const SENSOR_DROPOUTS: Self = Self(4);
    /// The `k`-th random-noise disturbance term (0-based, in the order the terms appear in the
    /// disturbance tree, depth first) uses `DISTURBANCE_NOISE_BASE + k`.
    pub const DISTURBANCE_NOISE_BASE: u64 = 0x100;

    /// The stream of the `k`-th random-noise disturbance term.
    pub const fn disturbance_noise(k: u64) -> Self {
        Self(Self::DISTURBANCE_NOISE_BASE + k)
    }
}

/// The scenario's seed: the source of every random number in a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct RandomStreams {
    seed: u64,
}

impl RandomStreams {
    /// Streams derived from the scenario's `seed`.
    pub const fn new(seed: u64) -> Self {
        Self { seed }
    }

    /// The seed these streams derive from.
    pub const fn seed(&self) -> u64 {
        self.seed
    }

    /// The 256-bit ChaCha key: four SplitMix64 outputs of the seed, little-endian.
    pub fn key(&self) -> [u8; 32] {
        let mut state = self.seed;
        let mut key = [0u8; 32];
        for chunk in key.chunks_exact_mut(8) {
            chunk.copy_from_slice(&splitmix64(&mut state).to_le_bytes());
        }
        key
    }

    /// A fresh generator positioned at the start of sub-stream `id`.
    pub fn stream(&self, id: StreamId) -> ChaCha8Rng {
        let mut rng = ChaCha8Rng::from_seed(self.key());
        rng.set_stream(id.0);
        rng
    }
}

/// SplitMix64 (Steele, Lea, Flood 2014): `state += 0x9E3779B97F4A7C15`, then a mixing function.
fn splitmix64(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A uniform number in (0, 1] from the top 53 bits of `bits`.
pub fn unit_open0(bits: u64) -> f64 {
    // u = (floor(bits / 2^11) + 1) / 2^53
    ((bits >> 11) + 1) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// Box-Muller: two independent standard normals from two raw 64-bit words.
///
/// `u1, u2` uniform in (0, 1] ([`unit_open0`]); `r = sqrt(-2 ln u1)`, `phi = 2 pi u2`;
/// returns `(r cos phi, r sin phi)`.
pub fn box_muller(bits1: u64, bits2: u64) -> (f64, f64) {
    let u1 = unit_open0(bits1);
    let u2 = unit_open0(bits2);
    let r = (-2.0 * u1.ln()).sqrt();
    let phi = core::f64::consts::TAU * u2;
    (r * phi.cos(), r * phi.sin())
}

/// A sequential standard-normal source on one sub-stream (Box-Muller, both outputs used in turn).
#[derive(Debug, Clone)]
pub struct Gaussian {
    rng: ChaCha8Rng,
    spare: Option<f64>,
}

impl Gaussian {
    /// Normal samples from sub-stream `id` of `streams`.
    pub fn new(streams: &RandomStreams, id: StreamId) -> Self {
        Self {
            rng: streams.stream(id),
            spare: None,
        }
    }

    /// The next N(0, 1) sample.
    pub fn sample(&mut self) -> f64 {
        if let Some(s) = self.spare.take() {
            return s;
        }
        let (a, b) = box_muller(self.rng.next_u64(), self.rng.next_u64());
        self.spare = Some(b);
        a
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splitmix_reference_values() {
        // First outputs of SplitMix64 seeded with 0, from the reference implementation.
        let mut s = 0u64;
        assert_eq!(splitmix64(&mut s), 0xE220_A839_7B1D_CDAF);
        assert_eq!(splitmix64(&mut s), 0x6E78_9E6A_A1B9_65F4);
    }

    #[test]
    fn unit_interval_bounds() {
        assert_eq!(unit_open0(u64::MAX), 1.0);
        assert!(unit_open0(0) > 0.0);
    }

    #[test]
    fn gaussian_moments() {
        let mut g = Gaussian::new(&RandomStreams::new(7), StreamId(99));
        let n = 200_000;
        let (mut s1, mut s2) = (0.0, 0.0);
        for _ in 0..n {
            let x = g.sample();
            s1 += x;
            s2 += x * x;
        }
        let mean = s1 / n as f64;
        let var = s2 / n as f64 - mean * mean;
        // Standard errors: 1/sqrt(n) = 0.0022 for the mean, sqrt(2/n) = 0.0032 for the variance.
        assert!(mean.abs() < 0.01, "mean {mean}");
        assert!((var - 1.0).abs() < 0.015, "var {var}");
    }
}
