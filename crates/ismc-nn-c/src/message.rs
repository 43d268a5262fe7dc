//! The messages written into a caller's buffer: NUL-terminated, cut to fit.
//!
//! They are written without `core::fmt`: its float formatting would add some 26 KB of flash to
//! every firmware (for the value in a settings message), and its dynamic dispatch would hide
//! from a call-graph check whether `init` can reach a panic. The text is the one
//! [`ismc_nn::ConfigError`]'s `Display` gives, with numbers to 7 significant digits (the
//! settings are `f32`, which holds about 7).

use ismc_nn::{ConfigError, Problem};

/// Text into a byte buffer that always leaves room for the terminating NUL; what does not fit
/// is dropped.
pub(crate) struct MessageBuf<'a> {
    bytes: &'a mut [u8],
    len: usize,
}

impl<'a> MessageBuf<'a> {
    /// A writer into `bytes`, which must hold at least one byte (for the NUL).
    pub(crate) fn new(bytes: &'a mut [u8]) -> Self {
        Self { bytes, len: 0 }
    }

    /// Writes the NUL after what was written.
    pub(crate) fn terminate(self) {
        if let Some(b) = self.bytes.get_mut(self.len) {
            *b = 0;
        }
    }

    /// Appends `s` (or as much of it as fits). Not inlined: messages are rare and many, flash
    /// is not.
    #[inline(never)]
    pub(crate) fn text(&mut self, s: &str) {
        self.bytes_in(s.as_bytes());
    }

    #[inline(never)]
    fn bytes_in(&mut self, s: &[u8]) {
        for &b in s {
            let room = self.bytes.len().saturating_sub(1);
            if self.len >= room {
                return;
            }
            if let Some(slot) = self.bytes.get_mut(self.len) {
                *slot = b;
                self.len += 1;
            }
        }
    }

    /// Appends `n` in decimal (32 bits: the M4 divides them in hardware).
    #[inline(never)]
    pub(crate) fn unsigned(&mut self, mut n: u32) {
        let mut digits = [0u8; 10];
        let mut i = digits.len();
        loop {
            i -= 1;
            if let Some(d) = digits.get_mut(i) {
                *d = b'0' + (n % 10) as u8;
            }
            n /= 10;
            if n == 0 || i == 0 {
                break;
            }
        }
        if let Some(s) = digits.get(i..) {
            self.bytes_in(s);
        }
    }

    /// Appends `x` as a person reads it, as `ismc_nn::Number` does: plain between 1e-4 and 1e7
    /// (and 0), in exponent form outside (`1.5e-7`, `3e38`), `NaN`, `inf`, `-inf`; 7
    /// significant digits, trailing zeros dropped.
    #[inline(never)]
    pub(crate) fn number(&mut self, x: f64) {
        if x.is_nan() {
            return self.text("NaN");
        }
        if x.is_sign_negative() && x != 0.0 {
            self.text("-");
        }
        let a = x.abs();
        if a.is_infinite() {
            return self.text("inf");
        }
        if a == 0.0 {
            return self.text("0");
        }
        // a = m 10^e with 1 <= m < 10, then the 7 digits of m rounded
        let mut e: i32 = 0;
        let mut m = a;
        while m >= 10.0 && e < 400 {
            m /= 10.0;
            e += 1;
        }
        while m < 1.0 && e > -400 {
            m *= 10.0;
            e -= 1;
        }
        let mut digits = (m * 1e6 + 0.5) as u32; // 1_000_000 ..= 10_000_000
        if digits >= 10_000_000 {
            digits /= 10;
            e += 1;
        }
        let mut d = [0u8; 7];
        for slot in d.iter_mut().rev() {
            *slot = b'0' + (digits % 10) as u8;
            digits /= 10;
        }
        let significant = d.iter().rposition(|&c| c != b'0').map_or(1, |i| i + 1);
        let d = d.get(..significant).unwrap_or(&[]);
        if (-4..7).contains(&e) {
            if e < 0 {
                self.text("0.");
                for _ in 0..(-e - 1) {
                    self.text("0");
                }
                self.bytes_in(d);
            } else {
                let int_digits = (e + 1) as usize;
                for i in 0..int_digits.max(d.len()) {
                    if i == int_digits {
                        self.text(".");
                    }
                    self.bytes_in(&[d.get(i).copied().unwrap_or(b'0')]);
                }
            }
        } else {
            self.bytes_in(d.get(..1).unwrap_or(&[]));
            if let Some(rest) = d.get(1..).filter(|r| !r.is_empty()) {
                self.text(".");
                self.bytes_in(rest);
            }
            self.text("e");
            if e < 0 {
                self.text("-");
            }
            self.unsigned(e.unsigned_abs());
        }
    }

    /// Appends what `ConfigError`'s `Display` says: "`k1` = -1: must be > 0".
    pub(crate) fn config_error(&mut self, e: &ConfigError) {
        self.text("`");
        self.text(e.parameter);
        if let Some(i) = e.index {
            self.text("[");
            self.unsigned(u32::try_from(i).unwrap_or(u32::MAX));
            self.text("]");
        }
        if e.problem == Problem::Missing {
            return self.text("` is required but was not given");
        }
        self.text("` = ");
        self.number(e.found);
        self.text(": ");
        self.problem(&e.problem);
    }

    fn problem(&mut self, p: &Problem) {
        match *p {
            Problem::NotFinite => self.text("must be a finite number"),
            Problem::NotPositive => self.text("must be > 0"),
            Problem::Negative => self.text("must be >= 0"),
            Problem::Zero => self.text("must be non-zero"),
            Problem::Missing => self.text("is required but was not given"),
            Problem::AboveNyquist { nyquist_hz } => {
                self.text("must be below the Nyquist frequency 1/(2 ts) = ");
                self.number(nyquist_hz);
                self.text(" Hz");
            }
            Problem::TooFastForSampleTime { max } => {
                self.text("is too fast for the sample time: ts * value must be <= 1, so at most ");
                self.number(max);
            }
            Problem::TooLargeForSampleTime { product, max } => {
                self.text("is too large for the sample time: ");
                self.text(product);
                self.text(" must be <= 1, so at most ");
                self.number(max);
            }
            Problem::OutOfRange { lo, hi } => {
                self.text("must lie in [");
                self.number(lo);
                self.text(", ");
                self.number(hi);
                self.text("]");
            }
            Problem::Excludes { other } => {
                self.text("cannot be set together with `");
                self.text(other);
                self.text("`");
            }
            Problem::Requires { other } => {
                self.text("needs `");
                self.text(other);
                self.text("`, which is not set");
            }
            Problem::NotAbove { other, bound } => {
                self.text("must be greater than `");
                self.text(other);
                self.text("` = ");
                self.number(bound);
            }
            Problem::Above { other, bound } => {
                self.text("must not exceed `");
                self.text(other);
                self.text("` = ");
                self.number(bound);
            }
            Problem::TooLowForSampleTime { min_hz } => {
                self.text(
                    "is too low for the sample time: the pole exp(-2 pi value ts) rounds to 1 and \
                     the filter never moves, so at least ",
                );
                self.number(min_hz);
                self.text(" Hz");
            }
            Problem::MagnitudeOutOfRange { lo, hi } => {
                self.text("must have a magnitude in [");
                self.number(lo);
                self.text(", ");
                self.number(hi);
                self.text("], so that it and its reciprocal are normal numbers");
            }
            Problem::NeverReached {
                quantity,
                most,
                why,
            } => {
                self.text("is above the most ");
                self.text(quantity);
                self.text(" can be, ");
                self.number(most);
                self.text(" = ");
                self.text(why);
            }
            _ => self.text("is not admissible"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn number(x: f64) -> String {
        let mut b = [0u8; 64];
        let mut w = MessageBuf::new(&mut b);
        w.number(x);
        w.terminate();
        let end = b.iter().position(|&c| c == 0).unwrap_or(b.len());
        String::from_utf8_lossy(&b[..end]).into_owned()
    }

    #[test]
    fn numbers_read_as_ismc_nn_number_writes_them() {
        let cases: &[(f64, &str)] = &[
            (-1.0, "-1"),
            (0.0, "0"),
            (-0.0, "0"),
            (6000.0, "6000"),
            (5000.0, "5000"),
            (f64::from(248.4f32), "248.4"),
            (f64::from(0.1f32), "0.1"),
            (1e-4, "0.0001"),
            (1.5e-7, "1.5e-7"),
            (1e7, "1e7"),
            (9_999_999.0, "9999999"),
            (9_999_999.6, "1e7"),
            (3.0e38, "3e38"),
            (f64::from(f32::MAX), "3.402823e38"),
            (f64::from(1e-45f32), "1.401298e-45"),
            (123.456_789, "123.4568"),
            (f64::NAN, "NaN"),
            (f64::INFINITY, "inf"),
            (f64::NEG_INFINITY, "-inf"),
            (1e300, "1e300"),
            (f64::MIN_POSITIVE / 4.0, "5.562685e-309"),
        ];
        for &(x, text) in cases {
            assert_eq!(number(x), text, "{x:e}");
        }
    }

    #[test]
    fn cuts_and_terminates() {
        let mut b = [0xffu8; 6];
        let mut w = MessageBuf::new(&mut b);
        w.text("`k1` = -1");
        w.terminate();
        assert_eq!(&b, b"`k1` \0");
        let mut one = [0xffu8; 1];
        let mut w = MessageBuf::new(&mut one);
        w.text("abc");
        w.terminate();
        assert_eq!(one, [0]);
    }

    /// The same text as the crate's `Display` wherever its numbers are short.
    #[test]
    fn messages_are_the_crates() {
        let config = ismc_nn::IsmcNnConfig::<f32, 3> {
            k1: -1.0,
            ..ismc_nn::IsmcNnConfig::paper()
        };
        let e = config.build().expect_err("k1 < 0 is refused");
        let mut b = [0u8; 128];
        let mut w = MessageBuf::new(&mut b);
        w.config_error(&e);
        w.terminate();
        let end = b.iter().position(|&c| c == 0).unwrap_or(b.len());
        assert_eq!(std::str::from_utf8(&b[..end]), Ok(e.to_string().as_str()));
        use ismc_nn::{ConfigError, Problem};
        let problems = [
            Problem::NotFinite,
            Problem::NotPositive,
            Problem::Negative,
            Problem::Zero,
            Problem::Missing,
            Problem::AboveNyquist { nyquist_hz: 5000.0 },
            Problem::TooFastForSampleTime { max: 1e4 },
            Problem::TooLargeForSampleTime {
                product: "ts * kappa * max(l)",
                max: 25.0,
            },
            Problem::OutOfRange { lo: 0.0, hi: 1.0 },
            Problem::Excludes {
                other: "velocity = estimated",
            },
            Problem::Requires {
                other: "model_errors = true",
            },
            Problem::NotAbove {
                other: "u_min",
                bound: -1.5,
            },
            Problem::Above {
                other: "u_max",
                bound: 2.5,
            },
            Problem::TooLowForSampleTime { min_hz: 0.25 },
            Problem::MagnitudeOutOfRange { lo: 0.5, hi: 2.0 },
            Problem::NeverReached {
                quantity: "lambda_min(Q)",
                most: 2.5,
                why: "the reason",
            },
        ];
        for problem in problems {
            let e = ConfigError {
                parameter: "x",
                index: Some(2),
                found: 1.5,
                problem,
            };
            let mut b = [0u8; 512];
            let mut w = MessageBuf::new(&mut b);
            w.config_error(&e);
            w.terminate();
            let end = b.iter().position(|&c| c == 0).unwrap_or(b.len());
            assert_eq!(std::str::from_utf8(&b[..end]), Ok(e.to_string().as_str()));
        }
    }
}
