//! C `printf` number formats, `%.Ne` and `%.Nf`, on `core::fmt` and without allocation, so that
//! the firmware's result line reads exactly as a C program printing the same numbers would.
//!
//! `core::fmt` already rounds as C does (to nearest, ties to even, on the exact binary value);
//! what differs is the spelling: Rust writes `1.277e-6`, `0.000e0`, `NaN`, where C writes
//! `1.277e-06`, `0.000e+00`, `nan`. These functions write C's spelling.

use core::fmt::{self, Write};

/// A fixed-capacity text buffer that [`core::fmt::Write`] can fill; writing past the capacity
/// is a [`fmt::Error`] (the text written so far is kept).
#[derive(Clone, Debug)]
pub struct LineBuf<const CAP: usize> {
    bytes: [u8; CAP],
    len: usize,
}

impl<const CAP: usize> LineBuf<CAP> {
    /// An empty buffer.
    pub const fn new() -> Self {
        Self {
            bytes: [0; CAP],
            len: 0,
        }
    }

    /// The text written so far.
    pub fn as_str(&self) -> &str {
        // Only whole `&str`s are ever copied in, so the bytes are valid UTF-8.
        core::str::from_utf8(&self.bytes[..self.len]).unwrap_or("")
    }
}

impl<const CAP: usize> Default for LineBuf<CAP> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const CAP: usize> Write for LineBuf<CAP> {
    fn write_str(&mut self, s: &str) -> fmt::Result {
        let end = self.len.checked_add(s.len()).ok_or(fmt::Error)?;
        if end > CAP {
            return Err(fmt::Error);
        }
        self.bytes[self.len..end].copy_from_slice(s.as_bytes());
        self.len = end;
        Ok(())
    }
}

/// Writes what C's `%f`/`%e` write for a NaN or an infinity (`nan`, `-nan`, `inf`, `-inf`, as
/// glibc does) and returns true, or returns false for a finite `x`.
fn write_non_finite(out: &mut impl Write, x: f64) -> Result<bool, fmt::Error> {
    if x.is_finite() {
        return Ok(false);
    }
    if x.is_sign_negative() {
        out.write_char('-')?;
    }
    out.write_str(if x.is_nan() { "nan" } else { "inf" })?;
    Ok(true)
}

/// Writes `x` as C's `printf("%.*e", precision, x)`: one digit, the point (none when
/// `precision` is 0), `precision` digits, `e`, the exponent's sign always and at least two
/// exponent digits. E.g. `1.277e-06`, `-3.000e+00`, `0.000e+00`, `1.000e-04` for 9.9996e-5.
pub fn write_exp(out: &mut impl Write, x: f64, precision: usize) -> fmt::Result {
    if write_non_finite(out, x)? {
        return Ok(());
    }
    // Sign, 1 + precision digits, the point, and an exponent of at most 4 characters: the
    // buffer holds any precision up to 70 (more is a fmt::Error).
    let mut rust = LineBuf::<80>::new();
    write!(rust, "{x:.precision$e}")?;
    let text = rust.as_str();
    let (mantissa, exponent) = text.split_once('e').ok_or(fmt::Error)?;
    out.write_str(mantissa)?;
    out.write_char('e')?;
    let digits = match exponent.strip_prefix('-') {
        Some(digits) => {
            out.write_char('-')?;
            digits
        }
        None => {
            out.write_char('+')?;
            exponent
        }
    };
    if digits.len() < 2 {
        out.write_char('0')?;
    }
    out.write_str(digits)
}

/// Writes `x` as C's `printf("%.*f", precision, x)`: e.g. `0.5119`, `-0.0001`, `-0.0000` for
/// -1e-5 (C keeps the sign of a negative number that rounds to zero, and so does Rust).
pub fn write_fixed(out: &mut impl Write, x: f64, precision: usize) -> fmt::Result {
    if write_non_finite(out, x)? {
        return Ok(());
    }
    write!(out, "{x:.precision$}")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn exp(x: f64, precision: usize) -> String {
        let mut s = String::new();
        write_exp(&mut s, x, precision).expect("a String takes any length");
        s
    }

    fn fixed(x: f64, precision: usize) -> String {
        let mut s = String::new();
        write_fixed(&mut s, x, precision).expect("a String takes any length");
        s
    }

    /// Each expected string is what glibc's printf gives for the same format and value.
    #[test]
    fn exp_matches_c() {
        let cases: &[(f64, &str)] = &[
            (1.277e-6, "1.277e-06"),
            (-1.277e-6, "-1.277e-06"),
            (2.406e-6, "2.406e-06"),
            (0.0, "0.000e+00"),
            (-0.0, "-0.000e+00"),
            (1.0, "1.000e+00"),
            (-3.0, "-3.000e+00"),
            (12345.0, "1.234e+04"),
            // rounds up across a power of ten: the exponent moves too
            (9.9996e-5, "1.000e-04"),
            (-9.99996e9, "-1.000e+10"),
            (9.9994e-5, "9.999e-05"),
            // ties on the exact binary value go to even, as in C
            (1.0625, "1.062e+00"),
            (1.0635, "1.063e+00"),
            (1.25e-1, "1.250e-01"),
            (1e300, "1.000e+300"),
            (1e-300, "1.000e-300"),
            (5e-324, "4.941e-324"),
            (f64::NAN, "nan"),
            (f64::INFINITY, "inf"),
            (f64::NEG_INFINITY, "-inf"),
        ];
        for &(x, c) in cases {
            assert_eq!(exp(x, 3), c, "%.3e of {x:e}");
        }
        assert_eq!(exp(1.5, 0), "2e+00");
        assert_eq!(exp(2.5, 0), "2e+00");
        assert_eq!(exp(1.277e-6, 1), "1.3e-06");
        // An f32 is formatted as C formats it promoted to double.
        assert_eq!(exp(f64::from(1.277e-6_f32), 3), "1.277e-06");
    }

    #[test]
    fn fixed_matches_c() {
        let cases: &[(f64, &str)] = &[
            (0.5119, "0.5119"),
            (0.51185, "0.5119"), // 5.1185000000000003e-01 in binary: above the tie
            (-0.0001, "-0.0001"),
            (-0.00001, "-0.0000"),
            (-0.0, "-0.0000"),
            (0.0, "0.0000"),
            (0.00005, "0.0001"), // 5.0000000000000002e-05: above the tie
            (0.00015, "0.0001"), // 1.4999999999999999e-04: below it
            (0.00025, "0.0003"), // 2.5000000000000001e-04: above it
            (0.125, "0.1250"),
            (-185.3442, "-185.3442"),
            (9.99996, "10.0000"),
            (123456789.0, "123456789.0000"),
            (f64::NAN, "nan"),
            (-f64::NAN, "-nan"),
            (f64::INFINITY, "inf"),
        ];
        for &(x, c) in cases {
            assert_eq!(fixed(x, 4), c, "%.4f of {x:e}");
        }
        assert_eq!(fixed(0.125, 2), "0.12");
        assert_eq!(fixed(0.375, 2), "0.38");
        assert_eq!(fixed(2.5, 0), "2");
        assert_eq!(fixed(f64::from(0.5119_f32), 4), "0.5119");
    }

    #[test]
    fn line_buf_refuses_overflow_and_keeps_what_fit() {
        let mut b = LineBuf::<8>::new();
        assert!(write!(b, "result").is_ok());
        assert!(write!(b, ": e").is_err());
        assert_eq!(b.as_str(), "result");
        assert!(write!(b, "12").is_ok());
        assert_eq!(b.as_str(), "result12");
    }
}
