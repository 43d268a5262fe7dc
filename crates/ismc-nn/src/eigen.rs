//! The smallest eigenvalue of a small symmetric matrix, without allocation: closed form for
//! `N <= 3`, a fixed number of Jacobi sweeps otherwise. The composite law's excitation gate
//! ([`crate::composite`]) reads it from the regressor memory `Q`.

use nalgebra::SMatrix;

use crate::real::{Real, c};

/// The most cyclic Jacobi sweeps [`lambda_min`] makes (each sweep zeroes every off-diagonal
/// element once; convergence is quadratic, so 6 to 8 reach the rounding level of `f64` for
/// `N <= 10`). The iteration stops earlier once the off-diagonal part is below rounding.
pub const JACOBI_SWEEPS: usize = 12;

/// Below this distance of `det(B) / 2` from +1 (the two smallest eigenvalues nearly equal), the
/// trigonometric formula loses accuracy (`acos` is ill-conditioned at 1) and [`lambda_min`] of a
/// 3x3 matrix takes the Jacobi sweeps instead.
const TRIG_MARGIN: f64 = 1e-2;

/// The smallest eigenvalue of the symmetric matrix `a` (only its lower triangle is read for
/// `N = 2, 3`; the Jacobi sweeps read all of it and assume it symmetric).
///
/// - `N = 1`: the element; `N = 2`: the closed form `m - sqrt(((a00 - a11) / 2)^2 + a10^2)`,
///   `m = (a00 + a11) / 2`, as `det / lambda_max` when `lambda_max > 0` (no cancellation);
/// - `N = 3`: the trigonometric method (Smith 1961): with `q = tr(A) / 3`,
///   `p = sqrt(tr((A - q I)^2) / 6)`, `B = (A - q I) / p` and `r = det(B) / 2` in [-1, 1],
///   the eigenvalues are `q + 2 p cos(acos(r) / 3 + 2 pi j / 3)`, `j = 0, 1, 2`, the smallest
///   at `j = 1`. Where `1 - r < 1e-2` (the two smallest nearly equal, where `acos` loses half
///   the digits) it takes the Jacobi sweeps instead;
/// - `N > 3`: at most [`JACOBI_SWEEPS`] cyclic Jacobi sweeps on a copy of `a`, then the smallest
///   diagonal element.
///
/// Accurate to a few units of rounding times the largest eigenvalue's magnitude, which is as
/// well as the matrix's elements determine it. A matrix with a non-finite element gives a
/// non-finite or meaningless result (the caller checks).
pub fn lambda_min<T: Real, const N: usize>(a: &SMatrix<T, N, N>) -> T {
    match N {
        0 => T::zero(),
        1 => a[(0, 0)],
        2 => lambda_min_2(a[(0, 0)], a[(1, 0)], a[(1, 1)]),
        3 => lambda_min_3(a).unwrap_or_else(|| lambda_min_jacobi(a)),
        _ => lambda_min_jacobi(a),
    }
}

/// The closed form for a 2x2 symmetric matrix `[[a00, a10], [a10, a11]]`.
fn lambda_min_2<T: Real>(a00: T, a10: T, a11: T) -> T {
    let half = c::<T>(0.5);
    let m = half * (a00 + a11);
    let d = half * (a00 - a11);
    let h = (d * d + a10 * a10).sqrt();
    let max = m + h;
    if max > T::zero() {
        // lambda_min lambda_max = det: no cancellation in m - h when both are positive
        (a00 * a11 - a10 * a10) / max
    } else {
        m - h
    }
}

/// The trigonometric method for a 3x3 symmetric matrix; `None` where it would be inaccurate
/// (`1 - r < 1e-2`).
fn lambda_min_3<T: Real, const N: usize>(a: &SMatrix<T, N, N>) -> Option<T> {
    let (a00, a11, a22) = (a[(0, 0)], a[(1, 1)], a[(2, 2)]);
    let (a10, a20, a21) = (a[(1, 0)], a[(2, 0)], a[(2, 1)]);
    let p1 = a10 * a10 + a20 * a20 + a21 * a21;
    if p1 == T::zero() {
        return Some(a00.min(a11).min(a22));
    }
    let q = (a00 + a11 + a22) / c(3.0);
    let (b00, b11, b22) = (a00 - q, a11 - q, a22 - q);
    let p = ((b00 * b00 + b11 * b11 + b22 * b22 + p1 + p1) / c(6.0)).sqrt();
    if p == T::zero() {
        return Some(q);
    }
    // B = (A - q I) / p;  r = det(B) / 2
    let inv_p = T::one() / p;
    let (b00, b11, b22) = (b00 * inv_p, b11 * inv_p, b22 * inv_p);
    let (b10, b20, b21) = (a10 * inv_p, a20 * inv_p, a21 * inv_p);
    let det = b00 * (b11 * b22 - b21 * b21) - b10 * (b10 * b22 - b21 * b20)
        + b20 * (b10 * b21 - b11 * b20);
    let r = (det * c(0.5)).clamp(-T::one(), T::one());
    if T::one() - r < c(TRIG_MARGIN) {
        return None;
    }
    // the smallest: q + 2 p cos(acos(r) / 3 + 2 pi / 3)
    let phi = r.acos() / c(3.0);
    Some(q + (p + p) * (phi + T::two_pi() / c(3.0)).cos())
}

/// At most [`JACOBI_SWEEPS`] cyclic Jacobi sweeps on a copy of `a`; the smallest diagonal
/// element of the result.
fn lambda_min_jacobi<T: Real, const N: usize>(a: &SMatrix<T, N, N>) -> T {
    let mut m = *a;
    let eps = T::default_epsilon();
    for _ in 0..JACOBI_SWEEPS {
        let mut off = T::zero();
        let mut diag = T::zero();
        for i in 0..N {
            diag += m[(i, i)] * m[(i, i)];
            for j in 0..i {
                off += m[(i, j)] * m[(i, j)];
            }
        }
        // converged (or not a number: nothing to gain from more sweeps)
        if off <= eps * eps * diag || !off.is_finite() {
            break;
        }
        for p in 0..N {
            for q in (p + 1)..N {
                let apq = m[(p, q)];
                if apq == T::zero() {
                    continue;
                }
                // the rotation that zeroes m[p][q]: theta = (a_qq - a_pp) / (2 a_pq),
                // t = sign(theta) / (|theta| + sqrt(theta^2 + 1)), c = 1 / sqrt(t^2 + 1), s = t c
                let theta = (m[(q, q)] - m[(p, p)]) / (apq + apq);
                let t = if theta >= T::zero() {
                    T::one() / (theta + (theta * theta + T::one()).sqrt())
                } else {
                    -T::one() / (-theta + (theta * theta + T::one()).sqrt())
                };
                let cs = T::one() / (t * t + T::one()).sqrt();
                let sn = t * cs;
                // M <- P^T M P, P the rotation in the (p, q) plane
                for k in 0..N {
                    let (mkp, mkq) = (m[(k, p)], m[(k, q)]);
                    m[(k, p)] = cs * mkp - sn * mkq;
                    m[(k, q)] = sn * mkp + cs * mkq;
                }
                for k in 0..N {
                    let (mpk, mqk) = (m[(p, k)], m[(q, k)]);
                    m[(p, k)] = cs * mpk - sn * mqk;
                    m[(q, k)] = sn * mpk + cs * mqk;
                }
            }
        }
    }
    let mut min = m[(0, 0)];
    for i in 1..N {
        min = min.min(m[(i, i)]);
    }
    min
}

#[cfg(test)]
mod tests {
    use super::*;

    /// By hand: diag(3, 1, 2) rotated by 45 degrees in the (0, 1) plane is
    /// [[2, 1, 0], [1, 2, 0], [0, 0, 2]]: eigenvalues 3, 1, 2 (the trigonometric path: r = 0).
    /// [[2, 1], [1, 2]] has 1 and 3. diag(5, 4, 7, 6) has 4 (Jacobi: nothing to rotate).
    #[test]
    fn small_cases_by_hand() {
        let a = SMatrix::<f64, 3, 3>::new(2.0, 1.0, 0.0, 1.0, 2.0, 0.0, 0.0, 0.0, 2.0);
        assert!((lambda_min(&a) - 1.0).abs() < 1e-15, "{}", lambda_min(&a));
        let b = SMatrix::<f64, 2, 2>::new(2.0, 1.0, 1.0, 2.0);
        assert!((lambda_min(&b) - 1.0).abs() < 1e-15);
        let d = SMatrix::<f64, 4, 4>::from_diagonal(&nalgebra::Vector4::new(5.0, 4.0, 7.0, 6.0));
        assert_eq!(lambda_min(&d), 4.0);
        // [[2, 1, 1, 1], ...]: J + I (J all ones) has eigenvalues 5, 1, 1, 1.
        let j = SMatrix::<f64, 4, 4>::from_element(1.0) + SMatrix::<f64, 4, 4>::identity();
        assert!((lambda_min(&j) - 1.0).abs() < 1e-14, "{}", lambda_min(&j));
        assert_eq!(lambda_min(&SMatrix::<f64, 1, 1>::new(-2.5)), -2.5);
    }
}
