//! A fixed-length delay line (a ring buffer sized once).

use crate::error::ConfigError;

/// The longest delay a sensor or actuator may have (samples): 10 s at Ts = 1e-5 s. A delay is
/// a buffer of this many samples, allocated when the scenario is built.
pub const MAX_DELAY: usize = 1_000_000;

/// Checks a delay in samples against [`MAX_DELAY`].
pub(crate) fn check_delay(param: &str, n: usize) -> Result<usize, ConfigError> {
    if n <= MAX_DELAY {
        Ok(n)
    } else {
        Err(ConfigError::invalid(
            param,
            n,
            format!("a delay of at most {MAX_DELAY} samples"),
        ))
    }
}

/// Delays values by `n` samples: [`DelayLine::push`] returns the value pushed `n` calls earlier.
///
/// The buffer is allocated once, when built (or filled on the first push), and never grows.
#[derive(Debug, Clone, PartialEq)]
pub struct DelayLine<T> {
    buf: Vec<T>,
    len: usize,
    head: usize,
    initial: Option<T>,
}

impl<T: Copy> DelayLine<T> {
    /// A delay of `n` samples whose output, until `n` values have been pushed, is `initial`,
    /// or (for `None`) the first value pushed.
    pub fn new(n: usize, initial: Option<T>) -> Self {
        let mut buf = Vec::with_capacity(n);
        if let Some(v) = initial {
            buf.resize(n, v);
        }
        Self {
            buf,
            len: n,
            head: 0,
            initial,
        }
    }

    /// The delay (samples).
    pub fn delay(&self) -> usize {
        self.len
    }

    /// Pushes `value` and returns the value from `n` pushes ago.
    #[inline]
    pub fn push(&mut self, value: T) -> T {
        if self.len == 0 {
            return value;
        }
        self.push_delayed(value)
    }

    /// `push` with a delay of at least one sample.
    fn push_delayed(&mut self, value: T) -> T {
        if self.buf.len() < self.len {
            // first push without an initial value: fill with it (capacity reserved in new)
            self.buf.resize(self.len, value);
        }
        let out = self.buf[self.head];
        self.buf[self.head] = value;
        self.head = (self.head + 1) % self.len;
        out
    }

    /// Forgets the history (back to the state after [`DelayLine::new`]).
    pub fn reset(&mut self) {
        self.head = 0;
        self.buf.clear();
        if let Some(v) = self.initial {
            self.buf.resize(self.len, v);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn delays_by_n() {
        let mut d = DelayLine::new(3, Some(0));
        let out: Vec<i32> = (1..=6).map(|k| d.push(k)).collect();
        assert_eq!(out, [0, 0, 0, 1, 2, 3]);
        let mut d = DelayLine::new(2, None);
        let out: Vec<i32> = (5..=8).map(|k| d.push(k)).collect();
        assert_eq!(out, [5, 5, 5, 6]);
        let mut d = DelayLine::new(0, None);
        assert_eq!(d.push(9), 9);
    }
}
