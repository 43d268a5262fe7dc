//! What the composite law's closed-loop tests share: a fixed random stream, a plant whose
//! friction is exactly a network's, and a multisine reference.

#![allow(dead_code)]

use ismc_nn::{JumpBasis, Reference};
use nalgebra::SVector;

/// The sample time of the tests' loops (s), the paper's.
pub const TS: f64 = 1e-4;

/// xorshift64*: a fixed stream of uniform numbers in [0, 1), the same on every run.
pub struct Rng(pub u64);

impl Rng {
    pub fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// `x'' = -a1 x' - a0 x + b0 u + F` with `model = [a1, a0, b0]` and a friction that is exactly
/// a network's, `F = W*.Phi(x') sign(x')` (`v_s` = 1, the paper's sign), integrated by RK4 with
/// 10 steps per sample under the held `u`.
pub struct Plant {
    pub x: f64,
    pub v: f64,
    model: [f64; 3],
    w_star: SVector<f64, 3>,
    basis: JumpBasis<f64>,
}

impl Plant {
    /// At rest at 0, with the coefficients `model` (1/s, 1/s^2, mm/(V s^2)) and the weights
    /// `w_star` (mm/s^2).
    pub fn new(model: [f64; 3], w_star: [f64; 3]) -> Self {
        Self {
            x: 0.0,
            v: 0.0,
            model,
            w_star: SVector::from(w_star),
            basis: JumpBasis::new(1.0).expect("v_s = 1"),
        }
    }

    fn accel(&self, x: f64, v: f64, u: f64) -> f64 {
        let f = self.basis.output(&self.w_star, v) * ismc_nn::sign(v);
        let [a1, a0, b0] = self.model;
        -a1 * v - a0 * x + b0 * u + f
    }

    /// One sample `TS` under the held `u` (V).
    pub fn advance(&mut self, u: f64) {
        let h = TS / 10.0;
        for _ in 0..10 {
            let (x, v) = (self.x, self.v);
            let (k1x, k1v) = (v, self.accel(x, v, u));
            let (k2x, k2v) = (
                v + 0.5 * h * k1v,
                self.accel(x + 0.5 * h * k1x, v + 0.5 * h * k1v, u),
            );
            let (k3x, k3v) = (
                v + 0.5 * h * k2v,
                self.accel(x + 0.5 * h * k2x, v + 0.5 * h * k2v, u),
            );
            let (k4x, k4v) = (v + h * k3v, self.accel(x + h * k3x, v + h * k3v, u));
            self.x += h / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x);
            self.v += h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
        }
    }
}

/// A sum of sines `sum A_i sin(2 pi f_i t)` (mm, Hz) and its derivatives.
pub fn multisine(t: f64, parts: &[(f64, f64)]) -> Reference<f64> {
    let mut r = Reference::default();
    for &(a, f) in parts {
        let w = 2.0 * std::f64::consts::PI * f;
        r.x += a * (w * t).sin();
        r.v += a * w * (w * t).cos();
        r.a -= a * w * w * (w * t).sin();
    }
    r
}
