//! The messages written into a caller's buffer: NUL-terminated, cut to fit.

use core::fmt::{self, Write};

/// A [`fmt::Write`] into a byte buffer that always leaves room for the terminating NUL; what does
/// not fit is dropped (the formatting itself goes on, so it never fails).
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
}

impl Write for MessageBuf<'_> {
    fn write_str(&mut self, s: &str) -> fmt::Result {
        let room = self.bytes.len().saturating_sub(1).saturating_sub(self.len);
        let n = room.min(s.len());
        if let (Some(dst), Some(src)) = (
            self.bytes.get_mut(self.len..self.len + n),
            s.as_bytes().get(..n),
        ) {
            dst.copy_from_slice(src);
            self.len += n;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cuts_and_terminates() {
        let mut b = [0xffu8; 6];
        let mut w = MessageBuf::new(&mut b);
        let _ = write!(w, "`k1` = -1");
        w.terminate();
        assert_eq!(&b, b"`k1` \0");
        let mut one = [0xffu8; 1];
        let mut w = MessageBuf::new(&mut one);
        let _ = write!(w, "abc");
        w.terminate();
        assert_eq!(one, [0]);
    }
}
