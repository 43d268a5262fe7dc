//! Numbers as the fit's report prints them.

/// A number as the fit's table prints it: 4 decimals from 0.01 to 1e7 (and 0), else in
/// exponent form with 4 significant digits (a fit's error of 3e-5 is not 0.0000, a v_s of
/// 1e300 not 301 digits).
pub(super) fn num(x: f64) -> String {
    if x == 0.0 || !x.is_finite() || (1e-2..1e7).contains(&x.abs()) {
        format!("{x:.4}")
    } else {
        format!("{x:.3e}")
    }
}

/// A number to 4 significant digits (exponent form outside 1e-4 to 1e7).
pub(super) fn sig(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let magnitude = x.abs().log10().floor();
    if (-4.0..7.0).contains(&magnitude) {
        format!("{x:.*}", (3.0 - magnitude).max(0.0) as usize)
    } else {
        format!("{x:.3e}")
    }
}
