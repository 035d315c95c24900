//! Bounded gzip decompression: output grows only as the stream produces it, and the decoder
//! is never asked for more than a declared size plus one byte, so a small file that inflates
//! to gigabytes (a "gzip bomb") is stopped with an error instead of exhausting memory.

use super::text::at_offset;
use crate::io::ReadError;
use flate2::bufread::MultiGzDecoder;
use std::io::Read;

/// Does `b` start with the gzip magic bytes `1f 8b`?
pub(crate) fn is_gzip(b: &[u8]) -> bool {
    b.len() >= 2 && b[0] == 0x1f && b[1] == 0x8b
}

/// A gzip stream being decompressed into `out`.
pub(crate) struct Inflater<'a> {
    input: &'a [u8],
    dec: MultiGzDecoder<&'a [u8]>,
    format: &'static str,
    /// Decompressed bytes so far.
    pub(crate) out: Vec<u8>,
    eof: bool,
}

impl<'a> Inflater<'a> {
    pub(crate) fn new(input: &'a [u8], format: &'static str) -> Self {
        Inflater {
            input,
            dec: MultiGzDecoder::new(input),
            format,
            out: Vec::new(),
            eof: false,
        }
    }

    /// Has the stream ended?
    pub(crate) fn at_end(&self) -> bool {
        self.eof
    }

    /// Decompresses until `out` holds `n` bytes or the stream ends. Memory grows with the
    /// output actually produced (doubling), never to `n` up front.
    pub(crate) fn fill_to(&mut self, n: usize) -> Result<(), ReadError> {
        while self.out.len() < n && !self.eof {
            let have = self.out.len();
            let want = (n - have).min(have.max(1 << 16));
            self.out.resize(have + want, 0);
            let mut filled = have;
            while filled < have + want {
                match self.dec.read(&mut self.out[filled..have + want]) {
                    Ok(0) => {
                        self.eof = true;
                        break;
                    }
                    Ok(k) => filled += k,
                    Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                    Err(e) => {
                        self.out.truncate(filled);
                        let consumed = self.input.len() - self.dec.get_ref().len();
                        return Err(at_offset(
                            self.format,
                            consumed as u64,
                            format!(
                                "gzip data is corrupt or truncated (compressed byte offset; {filled} bytes decompressed so far): {e}"
                            ),
                        ));
                    }
                }
            }
            self.out.truncate(filled);
        }
        Ok(())
    }

    /// Decompresses the rest, which must be exactly `total` bytes in all.
    pub(crate) fn finish_exact(mut self, total: usize, what: &str) -> Result<Vec<u8>, ReadError> {
        self.fill_to(total.saturating_add(1))?;
        if self.out.len() > total {
            return Err(at_offset(
                self.format,
                0,
                format!(
                    "the gzip stream starting here decompresses to more than the {total} bytes \
                     {what} declares: stopped there (a corrupt header or a gzip bomb)"
                ),
            ));
        }
        if self.out.len() < total {
            return Err(at_offset(
                self.format,
                0,
                format!(
                    "the gzip stream starting here decompresses to {} bytes but {what} declares \
                     {total}: truncated?",
                    self.out.len()
                ),
            ));
        }
        Ok(self.out)
    }
}

/// Decompresses `input`, which must inflate to exactly `total` bytes.
pub(crate) fn gunzip_exact(
    input: &[u8],
    total: usize,
    format: &'static str,
    what: &str,
) -> Result<Vec<u8>, ReadError> {
    Inflater::new(input, format).finish_exact(total, what)
}

/// Decompresses at most the first `n` bytes of `input`, ignoring errors (for format
/// detection).
pub(crate) fn peek(input: &[u8], n: usize) -> Vec<u8> {
    let mut inf = Inflater::new(input, "gzip");
    let _ = inf.fill_to(n);
    inf.out.truncate(n);
    inf.out
}
