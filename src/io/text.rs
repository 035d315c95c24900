//! The writers' output buffer: numbers are formatted straight into a fixed 64 KiB buffer
//! (integers two digits at a time, floats by `Display`, exactly as `write!` prints them),
//! which goes to the writer whenever it is nearly full. Formatting through `write!` and
//! `BufWriter` number by number cost the Medit writer twice as much (sphere_s0.025: 1.2M
//! tetrahedra, 6M integers).
//!
//! Errors are kept, not returned per call: after the first failed write nothing more is
//! written, and [`Out::finish`] returns that error.

use std::io::{self, Write};

/// Pairs of decimal digits, "00" to "99".
const DIGITS: &[u8; 200] = b"\
0001020304050607080910111213141516171819\
2021222324252627282930313233343536373839\
4041424344454647484950515253545556575859\
6061626364656667686970717273747576777879\
8081828384858687888990919293949596979899";

/// Buffer size.
const CAPACITY: usize = 1 << 16;
/// Room kept for one item: the longest `Display` of a double (`5e-324` written out: 326
/// characters) with margin.
const ITEM: usize = 400;

/// Buffered output of text and bytes into `W`.
pub(crate) struct Out<W: Write> {
    w: W,
    b: Box<[u8]>,
    n: usize,
    err: Option<io::Error>,
}

impl<W: Write> Out<W> {
    pub(crate) fn new(w: W) -> Out<W> {
        Out { w, b: vec![0u8; CAPACITY].into_boxed_slice(), n: 0, err: None }
    }

    /// Makes room for `k <= ITEM` more bytes.
    #[inline]
    fn room(&mut self, k: usize) {
        debug_assert!(k <= ITEM);
        if self.n + k > CAPACITY {
            self.flush();
        }
    }

    /// Sends the buffer to the writer.
    fn flush(&mut self) {
        if self.err.is_none() {
            if let Err(e) = self.w.write_all(&self.b[..self.n]) {
                self.err = Some(e);
            }
        }
        self.n = 0;
    }

    /// An unsigned integer in decimal.
    #[inline]
    pub(crate) fn uint(&mut self, mut x: u64) {
        self.room(20);
        let len = x.checked_ilog10().unwrap_or(0) as usize + 1;
        let end = self.n + len;
        let b = &mut self.b[self.n..end];
        let mut i = len;
        while x >= 100 {
            let r = (x % 100) as usize;
            x /= 100;
            i -= 2;
            b[i] = DIGITS[2 * r];
            b[i + 1] = DIGITS[2 * r + 1];
        }
        if x >= 10 {
            b[0] = DIGITS[2 * x as usize];
            b[1] = DIGITS[2 * x as usize + 1];
        } else {
            b[0] = b'0' + x as u8;
        }
        self.n = end;
    }

    /// A signed integer in decimal.
    #[inline]
    pub(crate) fn int(&mut self, x: i64) {
        if x < 0 {
            self.byte(b'-');
        }
        self.uint(x.unsigned_abs());
    }

    /// A double as `Display` prints it: the shortest decimal that reads back to the same
    /// value, never in exponent notation.
    pub(crate) fn f64(&mut self, x: f64) {
        self.room(ITEM);
        let mut c = io::Cursor::new(&mut self.b[self.n..]);
        // Cannot fail: ITEM bytes are free.
        let _ = write!(c, "{x}");
        self.n += c.position() as usize;
    }

    /// One byte.
    #[inline]
    pub(crate) fn byte(&mut self, c: u8) {
        self.room(1);
        self.b[self.n] = c;
        self.n += 1;
    }

    /// `' '`.
    #[inline]
    pub(crate) fn sp(&mut self) {
        self.byte(b' ');
    }

    /// `'\n'`.
    #[inline]
    pub(crate) fn nl(&mut self) {
        self.byte(b'\n');
    }

    /// Bytes (text or binary data).
    #[inline]
    pub(crate) fn bytes(&mut self, s: &[u8]) {
        if s.len() > ITEM {
            self.flush();
            if self.err.is_none() {
                if let Err(e) = self.w.write_all(s) {
                    self.err = Some(e);
                }
            }
            return;
        }
        self.room(s.len());
        self.b[self.n..self.n + s.len()].copy_from_slice(s);
        self.n += s.len();
    }

    /// Text.
    #[inline]
    pub(crate) fn str(&mut self, s: &str) {
        self.bytes(s.as_bytes());
    }

    /// Writes out what is buffered and flushes the writer.
    ///
    /// # Errors
    /// The first error of the writer.
    pub(crate) fn finish(mut self) -> io::Result<()> {
        self.flush();
        match self.err.take() {
            Some(e) => Err(e),
            None => self.w.flush(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn text(f: impl FnOnce(&mut Out<&mut Vec<u8>>)) -> String {
        let mut v = Vec::new();
        let mut o = Out::new(&mut v);
        f(&mut o);
        o.finish().unwrap();
        String::from_utf8(v).unwrap()
    }

    #[test]
    fn numbers_print_as_display_prints_them() {
        let ints = [0u64, 1, 9, 10, 11, 99, 100, 101, 999, 1000, 12345, 4294967295, u64::MAX];
        for x in ints {
            assert_eq!(text(|o| o.uint(x)), x.to_string());
        }
        for x in [0i64, -1, -10, -99, -100, 7, i64::MIN, i64::MAX] {
            assert_eq!(text(|o| o.int(x)), x.to_string());
        }
        let floats = [
            0.0, -0.0, 1.0, -2.5, 0.1 + 0.2, 1e21, 1.5e-7, 1e-300, -1e300, 5e-324, -f64::MAX, f64::MIN_POSITIVE,
            f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 123456.789, 1e-30, 1e30,
        ];
        for x in floats {
            assert_eq!(text(|o| o.f64(x)), x.to_string(), "{x:e}");
        }
    }

    #[test]
    fn output_longer_than_the_buffer_comes_out_whole_and_in_order() {
        let s = text(|o| {
            for k in 0..20000u64 {
                o.uint(k * 1_000_003);
                o.sp();
                o.f64(k as f64 / 7.0);
                o.str(" x ");
                if k % 1000 == 0 {
                    o.bytes(&[b'y'; 1000]);
                }
                o.nl();
            }
        });
        let mut want = String::new();
        for k in 0..20000u64 {
            want += &format!("{} {} x ", k * 1_000_003, k as f64 / 7.0);
            if k % 1000 == 0 {
                want += &"y".repeat(1000);
            }
            want += "\n";
        }
        assert_eq!(s, want);
    }

    #[test]
    fn the_first_write_error_is_returned() {
        struct Full(usize);
        impl Write for Full {
            fn write(&mut self, b: &[u8]) -> io::Result<usize> {
                if self.0 == 0 {
                    return Err(io::Error::new(io::ErrorKind::StorageFull, "disk full"));
                }
                self.0 -= 1;
                Ok(b.len())
            }
            fn flush(&mut self) -> io::Result<()> {
                Ok(())
            }
        }
        let mut o = Out::new(Full(1));
        for k in 0..100000 {
            o.uint(k);
        }
        assert_eq!(o.finish().unwrap_err().kind(), io::ErrorKind::StorageFull);
    }
}
