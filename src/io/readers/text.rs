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
    /// The rest of the current line, blanks at both ends trimmed (and consumed with its end).
    pub(crate) fn rest_of_line(&mut self) -> &'a [u8] {
        let start = self.pos;
        self.skip_line();
        let mut line = &self.data[start..self.pos];
        while let [c, rest @ ..] = line {
            if !is_space(*c) {
                break;
            }
            line = rest;
        }
        while let [rest @ .., c] = line {
            if !is_space(*c) {
                break;
            }
            line = rest;
        }
        line
    }

    /// Skips to the start of the next line.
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

/// The polygons (more than 3 vertices) whose fans a reader appended: where each fan starts
/// in the triangle list, and the polygon. [`retriangulate`] replaces the fans of concave
/// polygons once every vertex is known.
pub(crate) type Polygons = Vec<(usize, Vec<u32>)>;

/// [`fan`], remembering a polygon of more than 3 vertices in `polys` for [`retriangulate`].
pub(crate) fn fan_polygon(poly: &[u32], out: &mut Vec<[u32; 3]>, polys: &mut Polygons) {
    if poly.len() > 3 {
        polys.push((out.len(), poly.to_vec()));
    }
    fan(poly, out);
}

/// Replaces the fan of each polygon in `polys` that is not convex (a fan triangle turned
/// against the polygon's normal, or flat) by an ear-clipping triangulation in the polygon's
/// plane, with the same number of triangles: a concave polygon's fan overlaps itself (and
/// would be reported as a self-intersecting surface). Convex polygons keep their fan.
pub(crate) fn retriangulate(verts: &[DVec3], out: &mut [[u32; 3]], polys: &Polygons) {
    for (start, poly) in polys {
        if poly.iter().any(|&i| i as usize >= verts.len()) {
            continue;
        }
        let p = |i: u32| verts[i as usize];
        // Newell's normal: robust for non-planar and concave polygons.
        let mut n = DVec3::ZERO;
        for k in 0..poly.len() {
            let (a, b) = (p(poly[k]), p(poly[(k + 1) % poly.len()]));
            n += DVec3::new((a.y - b.y) * (a.z + b.z), (a.z - b.z) * (a.x + b.x), (a.x - b.x) * (a.y + b.y));
        }
        let fan_ok = out[*start..*start + poly.len() - 2]
            .iter()
            .all(|t| (p(t[1]) - p(t[0])).cross(p(t[2]) - p(t[0])).dot(n) > 0.0);
        if fan_ok || n == DVec3::ZERO {
            continue;
        }
        // Project on the plane of the normal's largest coordinate, counter-clockwise.
        let ax = if n.x.abs() >= n.y.abs() && n.x.abs() >= n.z.abs() { 0 } else if n.y.abs() >= n.z.abs() { 1 } else { 2 };
        let sign = if n[ax] >= 0.0 { 1.0 } else { -1.0 };
        let q = |i: u32| {
            let v = p(i);
            match ax {
                0 => (v.y, v.z * sign),
                1 => (v.z, v.x * sign),
                _ => (v.x, v.y * sign),
            }
        };
        let cross = |a: (f64, f64), b: (f64, f64), c: (f64, f64)| (b.0 - a.0) * (c.1 - a.1) - (b.1 - a.1) * (c.0 - a.0);
        let mut ring: Vec<u32> = poly.clone();
        let mut tris = Vec::with_capacity(poly.len() - 2);
        while ring.len() > 3 {
            let m = ring.len();
            let mut ear = None;
            for k in 0..m {
                let (a, b, c) = (ring[(k + m - 1) % m], ring[k], ring[(k + 1) % m]);
                let (qa, qb, qc) = (q(a), q(b), q(c));
                if cross(qa, qb, qc) <= 0.0 {
                    continue;
                }
                let blocked = ring.iter().any(|&o| {
                    if o == a || o == b || o == c {
                        return false;
                    }
                    let qo = q(o);
                    cross(qa, qb, qo) >= 0.0 && cross(qb, qc, qo) >= 0.0 && cross(qc, qa, qo) >= 0.0
                });
                if !blocked {
                    ear = Some(k);
                    break;
                }
            }
            // No ear (a degenerate or self-overlapping polygon): cut at the first vertex.
            let k = ear.unwrap_or(0);
            tris.push([ring[(k + m - 1) % m], ring[k], ring[(k + 1) % m]]);
            ring.remove(k);
        }
        tris.push([ring[0], ring[1], ring[2]]);
        out[*start..*start + tris.len()].copy_from_slice(&tris);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn concave_polygons_are_ear_clipped_and_convex_ones_keep_their_fan() {
        // An L-shaped hexagon in the z = 0 plane, counter-clockwise seen from +z; its fan
        // from vertex 0 (the reflex corner is vertex 3) overlaps itself.
        let v: Vec<DVec3> = [(0., 0.), (2., 0.), (2., 1.), (1., 1.), (1., 2.), (0., 2.)]
            .iter()
            .map(|&(x, y)| DVec3::new(x, y, 0.0))
            .collect();
        for poly in [vec![0u32, 1, 2, 3, 4, 5], vec![2, 3, 4, 5, 0, 1]] {
            let (mut out, mut polys) = (Vec::new(), Vec::new());
            fan_polygon(&poly, &mut out, &mut polys);
            retriangulate(&v, &mut out, &polys);
            assert_eq!(out.len(), 4);
            let mut area = 0.0;
            for t in &out {
                let c = (v[t[1] as usize] - v[t[0] as usize]).cross(v[t[2] as usize] - v[t[0] as usize]);
                assert!(c.z > 0.0, "{poly:?}: triangle {t:?} is turned over or flat");
                area += c.z / 2.0;
            }
            assert!((area - 3.0).abs() < 1e-12, "{poly:?}: area {area}");
        }
        let (mut out, mut polys) = (Vec::new(), Vec::new());
        fan_polygon(&[0, 1, 2, 5], &mut out, &mut polys);
        retriangulate(&v, &mut out, &polys);
        assert_eq!(out, vec![[0, 1, 2], [0, 2, 5]]);
    }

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
