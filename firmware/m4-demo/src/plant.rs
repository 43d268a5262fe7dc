//! The on-chip plant: eq. (1) with the numbers of eq. (26) and the friction of eq. (2),
//! discretised once at start-up, so that one sample costs a few multiply-adds and the two `exp`
//! of the friction.

use ismc_nn::{Real, sign};

/// Eq. (1) without disturbance, `x'' = -a1 x' - a0 x + b0 u + F(x')` (x in mm, u in V).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlantParams {
    /// Velocity coefficient `a1` (1/s). Eq. (26): 202.
    pub a1: f64,
    /// Position coefficient `a0` (1/s^2). Eq. (26): 248.4.
    pub a0: f64,
    /// Input gain `b0` (mm/(V s^2)). Eq. (26): 4940.
    pub b0: f64,
    /// The friction of eq. (2).
    pub friction: StribeckParams,
}

impl PlantParams {
    /// The plant of eq. (26) with the friction of eq. (2) at the paper's values.
    pub fn paper() -> Self {
        Self {
            a1: 202.0,
            a0: 248.4,
            b0: 4940.0,
            friction: StribeckParams::paper(),
        }
    }
}

/// The friction of eq. (2), as printed (the paper's sign):
///
/// ```text
/// F(v) = [alpha0 + alpha1 exp(-beta1 |v|) + alpha2 (1 - exp(-beta2 |v|))] sign(v),  sign(0) = 0
/// ```
///
/// `F` in mm/s^2 (eq. (1) is per unit mass), `v` in mm/s. With this sign the friction pushes
/// along the motion; the controller has to compensate it either way.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StribeckParams {
    /// Coulomb level `alpha0` (mm/s^2). Paper: 1.
    pub alpha0: f64,
    /// Stribeck excess `alpha1` (mm/s^2); the static level is `alpha0 + alpha1`. Paper: 1.1.
    pub alpha1: f64,
    /// Viscous-like level `alpha2` (mm/s^2). Paper: 0.5.
    pub alpha2: f64,
    /// Stribeck decay rate `beta1` (s/mm). Paper: 20.
    pub beta1: f64,
    /// Viscous rise rate `beta2` (s/mm). Paper: 1.5.
    pub beta2: f64,
}

impl StribeckParams {
    /// The paper's values: `alpha0 = 1, alpha1 = 1.1, alpha2 = 0.5, beta1 = 20, beta2 = 1.5`.
    pub fn paper() -> Self {
        Self {
            alpha0: 1.0,
            alpha1: 1.1,
            alpha2: 0.5,
            beta1: 20.0,
            beta2: 1.5,
        }
    }
}

/// Eq. (2) in the scalar `T`, ready to evaluate: `F(v) = [c0 + alpha1 exp(-beta1 |v|) -
/// alpha2 exp(-beta2 |v|)] sign(v)` with `c0 = alpha0 + alpha2`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Friction<T> {
    c0: T,
    alpha1: T,
    alpha2: T,
    beta1: T,
    beta2: T,
}

impl<T: Real> Friction<T> {
    /// Eq. (2) with these parameters, rounded to `T`.
    pub fn new(p: &StribeckParams) -> Self {
        Self {
            c0: T::from_subset(&(p.alpha0 + p.alpha2)),
            alpha1: T::from_subset(&p.alpha1),
            alpha2: T::from_subset(&p.alpha2),
            beta1: T::from_subset(&p.beta1),
            beta2: T::from_subset(&p.beta2),
        }
    }

    /// `F(v)` of eq. (2) (mm/s^2) at velocity `v` (mm/s); 0 at `v = 0`. Two `exp` at any `v`,
    /// so that every sample costs the same.
    #[inline]
    pub fn force(&self, v: T) -> T {
        let speed = v.abs();
        let magnitude = self.c0 + self.alpha1 * (-self.beta1 * speed).exp()
            - self.alpha2 * (-self.beta2 * speed).exp();
        magnitude * sign(v)
    }
}

/// The position and velocity of the plant at a sample.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PlantState<T> {
    /// Position `x` (mm).
    pub x: T,
    /// Velocity `x'` (mm/s).
    pub v: T,
}

/// Eq. (1) sampled at `Ts` with zero-order hold: the linear part exactly, the input
/// `b0 u_k + F(v_k)` (friction of eq. (2) evaluated once, at the sample) held over the sample.
///
/// With the state `s = (x, x')`, `A = [[0, 1], [-a0, -a1]]` and `B = [0, 1]^T`:
///
/// ```text
/// s_(k+1) = s_k + (Ad - I) s_k + Bd (b0 u_k + F(v_k)),   Ad = e^(A Ts),  Bd = ∫_0^Ts e^(A s) ds B
/// ```
///
/// `Ad` and `Bd` are computed once, in `f64`, and kept as `Ad - I`: the position's own entry of
/// `Ad` is `1 - a0 Ts^2 / 2 ~ 1 - 1.2e-6` at 10 kHz, and in `f32` storing it would round its
/// small part by up to 2.4 %, a wrong `a0`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plant<T> {
    /// `Ad - I`, row-major.
    ad_minus_i: [[T; 2]; 2],
    /// `Bd`: what one sample of input (mm/s^2) adds to `x` (s^2, about `Ts^2 / 2`) and to `x'`
    /// (s, about `Ts`).
    bd: [T; 2],
    b0: T,
    friction: Friction<T>,
}

impl<T: Real> Plant<T> {
    /// The plant `params` sampled at `ts` (s). `None` when `ts` is not finite and positive or a
    /// coefficient is not finite.
    pub fn new(params: &PlantParams, ts: f64) -> Option<Self> {
        let (ad_minus_i, bd) = zoh(params.a1, params.a0, ts)?;
        let t = |x: f64| T::from_subset(&x);
        Some(Self {
            ad_minus_i: [
                [t(ad_minus_i[0][0]), t(ad_minus_i[0][1])],
                [t(ad_minus_i[1][0]), t(ad_minus_i[1][1])],
            ],
            bd: [t(bd[0]), t(bd[1])],
            b0: t(params.b0),
            friction: Friction::new(&params.friction),
        })
    }

    /// The friction model of the plant.
    pub fn friction(&self) -> &Friction<T> {
        &self.friction
    }

    /// One sample: the state at `t_(k+1)` from the state at `t_k` and the voltage `u` (V) held
    /// over `[t_k, t_(k+1))`.
    #[inline]
    pub fn step(&self, s: &mut PlantState<T>, u: T) {
        // input (mm/s^2) held over the sample: b0 u_k + F(v_k)
        let input = self.b0 * u + self.friction.force(s.v);
        let e = &self.ad_minus_i;
        // s_(k+1) = s_k + (Ad - I) s_k + Bd input
        let dx = e[0][0] * s.x + e[0][1] * s.v + self.bd[0] * input;
        let dv = e[1][0] * s.x + e[1][1] * s.v + self.bd[1] * input;
        s.x += dx;
        s.v += dv;
    }
}

/// A 3x3 matrix in `f64`, for the discretisation.
type M3 = [[f64; 3]; 3];

fn mul(a: &M3, b: &M3) -> M3 {
    let mut c = [[0.0; 3]; 3];
    for (i, row) in c.iter_mut().enumerate() {
        for (j, cij) in row.iter_mut().enumerate() {
            *cij = (0..3).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    c
}

/// The zero-order-hold discretisation of `x'' = -a1 x' - a0 x + w`: `(Ad - I, Bd)` with
/// `Ad = e^(A ts)` and `Bd = ∫_0^ts e^(A s) ds [0, 1]^T`, from the exponential of the augmented
/// matrix `M = ts [[A, B], [0, 0]]`, `e^M = [[Ad, Bd], [0, 1]]`.
///
/// `e^M - I` by scaling and squaring: a Taylor series for `E = e^(M / 2^s) - I` with `|M| / 2^s
/// <= 1/2` (22 terms: the remainder is below 1e-23 of `E`), then `s` times `E <- 2 E + E^2`,
/// which is `(I + E)^2 - I` without ever forming `I + E`, so the small entries keep their
/// relative precision. `None` for a `ts` that is not finite and positive, or coefficients that
/// are not finite.
pub fn zoh(a1: f64, a0: f64, ts: f64) -> Option<([[f64; 2]; 2], [f64; 2])> {
    if !(ts.is_finite() && ts > 0.0 && a1.is_finite() && a0.is_finite()) {
        return None;
    }
    let m: M3 = [[0.0, ts, 0.0], [-a0 * ts, -a1 * ts, ts], [0.0, 0.0, 0.0]];
    let norm = m
        .iter()
        .map(|row| row.iter().map(|x| x.abs()).sum::<f64>())
        .fold(0.0, f64::max);
    let mut squarings = 0;
    let mut scale = 1.0;
    while norm * scale > 0.5 {
        scale *= 0.5;
        squarings += 1;
        if squarings > 1100 {
            return None;
        }
    }
    let ms = m.map(|row| row.map(|x| x * scale));
    // E = sum_(k >= 1) Ms^k / k!
    let mut term = ms;
    let mut e = ms;
    for k in 2..=22 {
        term = mul(&term, &ms).map(|row| row.map(|x| x / f64::from(k)));
        for (ei, ti) in e.iter_mut().zip(&term) {
            for (eij, tij) in ei.iter_mut().zip(ti) {
                *eij += tij;
            }
        }
    }
    for _ in 0..squarings {
        let e2 = mul(&e, &e);
        for (ei, e2i) in e.iter_mut().zip(&e2) {
            for (eij, e2ij) in ei.iter_mut().zip(e2i) {
                *eij = 2.0 * *eij + e2ij;
            }
        }
    }
    if !e.iter().flatten().all(|x| x.is_finite()) {
        return None;
    }
    Some(([[e[0][0], e[0][1]], [e[1][0], e[1][1]]], [e[0][2], e[1][2]]))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Against the closed form: `A` has the real eigenvalues `p, q` (roots of `s^2 + a1 s + a0`),
    /// `e^(A t) = (p e^(q t) - q e^(p t)) / (p - q) I + (e^(p t) - e^(q t)) / (p - q) A`.
    #[test]
    fn zoh_matches_the_closed_form() {
        let (a1, a0) = (202.0_f64, 248.4_f64);
        let root = (a1 * a1 / 4.0 - a0).sqrt();
        let (p, q) = (-a1 / 2.0 + root, -a1 / 2.0 - root);
        for ts in [1e-4, 1e-3, 0.05, 2.0] {
            let (ep, eq) = ((p * ts).exp(), (q * ts).exp());
            let c0 = (p * eq - q * ep) / (p - q);
            let c1 = (ep - eq) / (p - q);
            let ad = [[c0, c1], [-a0 * c1, c0 - a1 * c1]];
            let (ad_minus_i, bd) = zoh(a1, a0, ts).expect("valid");
            for i in 0..2 {
                for j in 0..2 {
                    let exact = ad[i][j] - if i == j { 1.0 } else { 0.0 };
                    let err = (ad_minus_i[i][j] - exact).abs();
                    assert!(
                        err <= 1e-12 * exact.abs().max(1e-300) + 1e-15,
                        "{ts} {i}{j}"
                    );
                }
            }
            // Bd = A^-1 (Ad - I) B, checked as A Bd = (Ad - I) B, the second column of Ad - I
            let a_bd = [bd[1], -a0 * bd[0] - a1 * bd[1]];
            let rhs = [ad[0][1], ad[1][1] - 1.0];
            for i in 0..2 {
                assert!(
                    (a_bd[i] - rhs[i]).abs() <= 1e-12 * rhs[i].abs() + 1e-15,
                    "{ts} Bd{i}"
                );
            }
        }
    }

    #[test]
    fn zoh_refuses_bad_sample_times() {
        for ts in [0.0, -1e-4, f64::NAN, f64::INFINITY] {
            assert!(zoh(202.0, 248.4, ts).is_none());
        }
    }

    #[test]
    fn friction_is_eq_2_with_the_paper_sign() {
        let f = Friction::<f64>::new(&StribeckParams::paper());
        assert_eq!(f.force(0.0), 0.0);
        let v: f64 = 0.3;
        let magnitude = 1.0 + 1.1 * (-20.0 * v).exp() + 0.5 * (1.0 - (-1.5 * v).exp());
        assert!((f.force(v) - magnitude).abs() < 1e-15);
        assert!((f.force(-v) + magnitude).abs() < 1e-15);
        // just off rest: the static level alpha0 + alpha1, along the motion
        assert!((f.force(1e-12) - 2.1).abs() < 1e-9);
    }

    /// A free response against the closed form of the unforced linear part.
    #[test]
    fn plant_without_input_or_friction_follows_e_at() {
        let params = PlantParams {
            friction: StribeckParams {
                alpha0: 0.0,
                alpha1: 0.0,
                alpha2: 0.0,
                beta1: 0.0,
                beta2: 0.0,
            },
            ..PlantParams::paper()
        };
        let plant = Plant::<f64>::new(&params, 1e-4).expect("valid");
        let mut s = PlantState { x: 1.0, v: 0.0 };
        for _ in 0..10_000 {
            plant.step(&mut s, 0.0);
        }
        let (a1, a0) = (202.0_f64, 248.4_f64);
        let root = (a1 * a1 / 4.0 - a0).sqrt();
        let (p, q) = (-a1 / 2.0 + root, -a1 / 2.0 - root);
        let x = (p * (q * 1.0).exp() - q * (p * 1.0).exp()) / (p - q);
        assert!((s.x - x).abs() < 1e-11, "{} vs {x}", s.x);
    }
}
