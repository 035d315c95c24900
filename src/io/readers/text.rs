//! Shared helpers of the readers: a whitespace tokenizer over bytes that tracks line numbers,
//! number parsing, and error constructors.

use crate::geometry::{is_valid_point, DVec3, MAX_COORDINATE};
use crate::io::ReadError;

/// Whitespace as the text formats understand it (ASCII space, tab, CR, LF, VT, FF).
#[inline]
pub(crate) fn is_space(c: u8) -> bool {
    matches!(c, b' ' | b'\t' | b'\n' | b'\r' | 0x0b | 0x0c)
}

/// Whitespace-separated tokens of a byte buffer, with the 1-based line of each.
///
/// With `hash_comments`, `#` starts a comment that runs to the end of its line.
pub(crate) struct Tokens<'a> {
    data: &'a [u8],
    pos: usize,
    line: usize,
    hash_comments: bool,
}

impl<'a> Tokens<'a> {
    /// Tokens of `data`, whose first byte is on line `first_line`.
    pub(crate) fn new(data: &'a [u8], first_line: usize, hash_comments: bool) -> Self {
        Tokens {
            data,
            pos: 0,
            line: first_line,
            hash_comments,
        }
    }

    /// The line of the last token returned (or of the current position).
    #[inline]
    pub(crate) fn line(&self) -> usize {
        self.line
    }

    /// Skips whitespace and comments, counting lines.
    fn skip_blank(&mut self) {
        while let Some(&c) = self.data.get(self.pos) {
            if c == b'\n' {
                self.line += 1;
                self.pos += 1;
            } else if is_space(c) {
                self.pos += 1;
            } else if self.hash_comments && c == b'#' {
                while let Some(&c) = self.data.get(self.pos) {
                    if c == b'\n' {
                        break;
                    }
                    self.pos += 1;
                }
            } else {
                break;
            }
        }
    }

    /// The next token, or `None` at the end of the data.
    pub(crate) fn next_token(&mut self) -> Option<&'a [u8]> {
        self.skip_blank();
        let start = self.pos;
        while let Some(&c) = self.data.get(self.pos) {
            if is_space(c) || (self.hash_comments && c == b'#') {
                break;
            }
            self.pos += 1;
        }
        if self.pos > start {
            Some(&self.data[start..self.pos])
        } else {
            None
        }
    }

    /// Is there another token before the end of the current line?
    pub(crate) fn more_on_line(&self) -> bool {
        let mut p = self.pos;
        while let Some(&c) = self.data.get(p) {
            if c == b'\n' || (self.hash_comments && c == b'#') {
                return false;
            }
            if !is_space(c) {
                return true;
            }
            p += 1;
        }
        false
    }

    /// Skips the rest of the current line (including its newline).
    pub(crate) fn skip_line(&mut self) {
        while let Some(&c) = self.data.get(self.pos) {
            self.pos += 1;
            if c == b'\n' {
                self.line += 1;
                return;
            }
        }
    }
}

/// Lines of `data` with their 1-based numbers, without the `\n` and a trailing `\r`.
pub(crate) fn lines(data: &[u8]) -> impl Iterator<Item = (usize, &[u8])> {
    let mut rest = data;
    let mut n = 0usize;
    std::iter::from_fn(move || {
        if rest.is_empty() {
            return None;
        }
        n += 1;
        let (line, next) = match rest.iter().position(|&c| c == b'\n') {
            Some(i) => (&rest[..i], &rest[i + 1..]),
            None => (rest, &rest[rest.len()..]),
        };
        rest = next;
        Some((n, line.strip_suffix(b"\r").unwrap_or(line)))
    })
}

/// A token or line quoted for an error message: at most 40 characters, control characters
/// replaced.
pub(crate) fn show(t: &[u8]) -> String {
    let s = String::from_utf8_lossy(t);
    let mut out: String = s
        .chars()
        .take(40)
        .map(|c| if c.is_control() { '?' } else { c })
        .collect();
    if s.chars().count() > 40 {
        out.push_str("...");
    }
    out
}

/// Parses a decimal floating-point number (Rust syntax: `1`, `-2.5e3`, `inf`, `nan`, ...).
pub(crate) fn parse_f64(t: &[u8]) -> Option<f64> {
    std::str::from_utf8(t).ok()?.parse().ok()
}

/// Parses a decimal integer, with an optional sign.
pub(crate) fn parse_i64(t: &[u8]) -> Option<i64> {
    std::str::from_utf8(t).ok()?.parse().ok()
}

/// Parses a non-negative decimal integer.
pub(crate) fn parse_u64(t: &[u8]) -> Option<u64> {
    let t = t.strip_prefix(b"+").unwrap_or(t);
    std::str::from_utf8(t).ok()?.parse().ok()
}

/// An error at a byte offset of a binary file.
pub(crate) fn at_offset(
    format: &'static str,
    offset: u64,
    message: impl Into<String>,
) -> ReadError {
    ReadError {
        format,
        line: 0,
        offset: Some(offset),
        message: message.into(),
    }
}

/// An error at a 1-based line of a text file.
pub(crate) fn at_line(format: &'static str, line: usize, message: impl Into<String>) -> ReadError {
    ReadError::at_line(format, line, message)
}

/// The error for a file of 0 bytes.
pub(crate) fn empty_file(format: &'static str) -> ReadError {
    at_offset(format, 0, "the file is empty (0 bytes)")
}

/// Why a vertex is rejected, or `None` when it is a valid input point.
pub(crate) fn bad_point(p: DVec3) -> Option<String> {
    if is_valid_point(p) {
        None
    } else if !p.is_finite() {
        Some(format!(
            "vertex ({} {} {}) has a coordinate that is not a finite number (NaN or infinity): fix or remove it",
            p.x, p.y, p.z
        ))
    } else {
        Some(format!(
            "vertex ({} {} {}) has a coordinate beyond +-{MAX_COORDINATE:e}, the largest accepted: scale the model down",
            p.x, p.y, p.z
        ))
    }
}

/// Appends the fan triangulation `(p0, p_i, p_i+1)` of a polygon.
pub(crate) fn fan(poly: &[u32], out: &mut Vec<[u32; 3]>) {
    if let Some((&first, rest)) = poly.split_first() {
        for w in rest.windows(2) {
            out.push([first, w[0], w[1]]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tokens_track_lines_and_comments() {
        let mut t = Tokens::new(b"a b # c d\n\n  e\r\nf", 1, true);
        assert_eq!(t.next_token(), Some(&b"a"[..]));
        assert!(t.more_on_line());
        assert_eq!(t.next_token(), Some(&b"b"[..]));
        assert!(!t.more_on_line());
        assert_eq!(t.next_token(), Some(&b"e"[..]));
        assert_eq!(t.line(), 3);
        t.skip_line();
        assert_eq!(t.line(), 4);
        assert_eq!(t.next_token(), Some(&b"f"[..]));
        assert_eq!(t.next_token(), None);
    }

    #[test]
    fn lines_strip_cr() {
        let v: Vec<_> = lines(b"a\r\nb\n\nc").collect();
        assert_eq!(
            v,
            vec![
                (1, &b"a"[..]),
                (2, &b"b"[..]),
                (3, &b""[..]),
                (4, &b"c"[..])
            ]
        );
    }

    #[test]
    fn fan_triangulates() {
        let mut out = Vec::new();
        fan(&[0, 1, 2, 3], &mut out);
        assert_eq!(out, vec![[0, 1, 2], [0, 2, 3]]);
    }
}
