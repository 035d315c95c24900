//! OFF (Object File Format, Geomview): `OFF`, then `nv nf ne`, then `nv` lines `x y z`, then
//! `nf` lines `k i1 ... ik`.
//!
//! * The variants `COFF`, `NOFF`, `CNOFF`, `STOFF` (and any `[ST][C][N]OFF` combination) are
//!   read: the extra columns of a vertex line (colors, normals, texture coordinates) are
//!   ignored, as are face colors after the `k` indices. `nOFF` is read when its dimension
//!   is 3; `4OFF` and `OFF BINARY` are errors. The keyword may be missing (the file then
//!   starts with the counts).
//! * `#` starts a comment that runs to the end of its line.
//! * Polygons are triangulated (fan, or ear clipping when concave); a face with fewer than 3
//!   vertices is an error. Indices are 0-based and checked against `nv`.
//! * Tokens after the last face are ignored.

use super::text::{at_line, bad_point, empty_file, fan_polygon, retriangulate, parse_f64, parse_u64, show, Tokens};
use super::weld::merged_mesh;
use crate::geometry::DVec3;
use crate::io::ReadError;
use crate::model::TriangleMesh;

const F: &str = "OFF";

/// Is `t` an OFF keyword (`OFF`, `COFF`, `NOFF`, `STOFF`, `nOFF`, `4OFF`, ...)? Returns
/// `(has_n_dimension, is_4d)`.
pub(crate) fn off_keyword(t: &[u8]) -> Option<(bool, bool)> {
    let prefix = t.strip_suffix(b"OFF")?;
    let prefix = prefix.strip_prefix(b"ST").unwrap_or(prefix);
    let mut rest = prefix;
    for c in [b'C', b'N', b'4', b'n'] {
        rest = rest.strip_prefix(&[c][..]).unwrap_or(rest);
    }
    if !rest.is_empty() {
        return None;
    }
    Some((prefix.contains(&b'n'), prefix.contains(&b'4')))
}

/// Reads the next token as a count.
fn count(t: &mut Tokens, what: &str) -> Result<u64, ReadError> {
    let tok = t.next_token().ok_or_else(|| {
        at_line(
            F,
            t.line(),
            format!("file ends before the {what} in the header"),
        )
    })?;
    parse_u64(tok).ok_or_else(|| {
        at_line(
            F,
            t.line(),
            format!(
                "the {what} in the header is '{}', not a non-negative integer",
                show(tok)
            ),
        )
    })
}

/// Reads an OFF surface into an indexed triangle mesh with exact duplicate vertices merged.
///
/// # Errors
/// A [`ReadError`] with the line number when the file is empty, the header is not an OFF
/// header, a count is missing or not an integer, the file ends before the declared vertices
/// or faces, a coordinate is not a finite number (or beyond `1e30`), a face has fewer than 3
/// vertices, or an index is out of range.
pub fn read_off(bytes: &[u8]) -> Result<TriangleMesh, ReadError> {
    if bytes.is_empty() {
        return Err(empty_file(F));
    }
    let mut t = Tokens::new(bytes, 1, true);
    let nv = header(&mut t)?;
    let nf = count(&mut t, "face count")?;
    if t.more_on_line() {
        count(&mut t, "edge count")?;
    }
    t.skip_line();
    if nv > u32::MAX as u64 {
        return Err(at_line(F, t.line(), format!("{nv} vertices: more than 2^32 - 1 are not supported")));
    }
    // Capacities from the bytes that remain, never from the declared counts alone: a vertex
    // takes at least 6 bytes ("0 0 0\n"), a face at least 8.
    let mut vertices = Vec::with_capacity((nv as usize).min(bytes.len() / 6));
    for i in 0..nv {
        let mut c = [0.0f64; 3];
        for cj in &mut c {
            let tok = t
                .next_token()
                .ok_or_else(|| at_line(F, t.line(), format!("file ends after {i} of the {nv} vertices declared in the header")))?;
            *cj = parse_f64(tok).ok_or_else(|| at_line(F, t.line(), format!("vertex {i}: '{}' is not a number", show(tok))))?;
        }
        let p = DVec3::from_array(c);
        if let Some(why) = bad_point(p) {
            return Err(at_line(F, t.line(), format!("vertex {i}: {why}")));
        }
        vertices.push(p);
        t.skip_line();
    }
    let mut triangles = Vec::with_capacity((nf as usize).min(bytes.len() / 8));
    let mut polygons: super::text::Polygons = Vec::new();
    let mut poly: Vec<u32> = Vec::new();
    for f in 0..nf {
        face(&mut t, f, nf, nv, &mut poly)?;
        fan_polygon(&poly, &mut triangles, &mut polygons);
        t.skip_line();
    }
    debug_assert!(vertices.len() as u64 == nv);
    retriangulate(&vertices, &mut triangles, &polygons);
    // OFF has no face ids.
    Ok(merged_mesh(&vertices, &triangles, Vec::new()))
}

/// The header up to the vertex count: the optional keyword (`OFF` and its variants, `nOFF`
/// with its dimension), then the vertex count.
fn header(t: &mut Tokens) -> Result<u64, ReadError> {
    let first = t.next_token().ok_or_else(|| at_line(F, t.line(), "the file holds only comments and blanks"))?;
    let Some((has_n, is_4d)) = off_keyword(first) else {
        return parse_u64(first).ok_or_else(|| {
            at_line(F, t.line(), format!("'{}' is neither the OFF keyword nor a vertex count: is this an OFF file?", show(first)))
        });
    };
    if is_4d {
        return Err(at_line(F, t.line(), "4D OFF (4OFF) is not supported: only 3D surfaces"));
    }
    if has_n {
        let d = count(t, "dimension of nOFF")?;
        if d != 3 {
            return Err(at_line(F, t.line(), format!("nOFF of dimension {d}: only 3 is supported")));
        }
    }
    let tok_line = t.line();
    let next = t.next_token();
    if next.is_some_and(|n| n.eq_ignore_ascii_case(b"BINARY")) {
        return Err(at_line(F, tok_line, "binary OFF is not supported: convert the file to ASCII OFF"));
    }
    let tok = next.ok_or_else(|| at_line(F, t.line(), "file ends before the vertex count"))?;
    parse_u64(tok).ok_or_else(|| at_line(F, t.line(), format!("the vertex count is '{}', not a non-negative integer", show(tok))))
}

/// Face `f` (of `nf`) into `poly`: its vertex count, then that many indices below `nv`.
fn face(t: &mut Tokens, f: u64, nf: u64, nv: u64, poly: &mut Vec<u32>) -> Result<(), ReadError> {
    let tok = t.next_token().ok_or_else(|| at_line(F, t.line(), format!("file ends after {f} of the {nf} faces declared in the header")))?;
    let k = parse_u64(tok)
        .ok_or_else(|| at_line(F, t.line(), format!("face {f}: the vertex count '{}' is not a non-negative integer", show(tok))))?;
    if k < 3 {
        return Err(at_line(F, t.line(), format!("face {f} has {k} vertices; a face needs at least 3")));
    }
    poly.clear();
    for j in 0..k {
        let tok = t.next_token().ok_or_else(|| at_line(F, t.line(), format!("file ends inside face {f} ({j} of its {k} indices)")))?;
        let idx = parse_u64(tok).ok_or_else(|| at_line(F, t.line(), format!("face {f}: index '{}' is not a non-negative integer", show(tok))))?;
        if idx >= nv {
            return Err(at_line(
                F,
                t.line(),
                format!("face {f}: vertex index {idx} is out of range (the file has {nv} vertices, numbered from 0)"),
            ));
        }
        poly.push(idx as u32);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keywords() {
        assert_eq!(off_keyword(b"OFF"), Some((false, false)));
        assert_eq!(off_keyword(b"CNOFF"), Some((false, false)));
        assert_eq!(off_keyword(b"STCNOFF"), Some((false, false)));
        assert_eq!(off_keyword(b"nOFF"), Some((true, false)));
        assert_eq!(off_keyword(b"4OFF"), Some((false, true)));
        assert_eq!(off_keyword(b"XOFF"), None);
        assert_eq!(off_keyword(b"OF"), None);
    }

    #[test]
    fn counts_on_the_keyword_line_and_no_edge_count() {
        let m = read_off(b"OFF 3 1\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n").unwrap();
        assert_eq!(m.triangles, vec![[0, 1, 2]]);
        let e = read_off(b"OFF BINARY\n").unwrap_err();
        assert!(e.message.contains("binary"), "{e}");
    }
}
