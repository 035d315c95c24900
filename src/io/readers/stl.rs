//! STL, ASCII and binary, told apart by content rather than by the header word `solid`
//! (many binary exporters start their 80-byte header with it).
//!
//! * Binary: an 80-byte header, a little-endian `u32` triangle count `n`, then `n` records of
//!   50 bytes (normal, three vertices as little-endian `f32`, a 2-byte attribute). A file is
//!   binary when its size is exactly `84 + 50 n`, or when it does not look like ASCII STL
//!   (starts with `solid` and holds only text in its first kilobyte); a binary file of any
//!   other size is an error naming the byte where the first incomplete triangle starts.
//!   Normals and attributes are ignored; the triangles carry no patch id.
//! * ASCII: `solid name`, then `facet normal nx ny nz / outer loop / vertex x y z (3 times) /
//!   endloop / endfacet` blocks, then `endsolid`. Keywords are case-insensitive; normals are
//!   ignored (not even parsed: exporters write `nan` there); a loop of more than 3 vertices is
//!   fan-triangulated. Several `solid ... endsolid` blocks may follow each other: the
//!   triangles of the `i`-th get patch `i`, from 1, and the name after `solid` is the patch's
//!   name ([`read_stl_named`]).
//!
//! Vertices are merged exactly, so a cube's 36 vertex records become 8 vertices.

use super::text::{
    at_line, at_offset, bad_point, empty_file, fan, is_space, parse_f64, show, Tokens,
};
use super::weld::merged_mesh;
use crate::geometry::DVec3;
use crate::io::ReadError;
use crate::model::{PatchNames, TriangleMesh};

const F: &str = "STL";

/// Does the file size match the binary STL rule `84 + 50 n`, `n` the count at byte 80?
pub(crate) fn binary_size_matches(bytes: &[u8]) -> bool {
    match bytes.get(80..84) {
        Some(c) => {
            let n = u32::from_le_bytes([c[0], c[1], c[2], c[3]]) as u64;
            84 + 50 * n == bytes.len() as u64
        }
        None => false,
    }
}

/// Does the file start (after blanks) with `solid` and hold only text in its first
/// kilobyte (no control characters other than whitespace)?
pub(crate) fn looks_ascii(bytes: &[u8]) -> bool {
    let start = bytes
        .iter()
        .position(|&c| !is_space(c))
        .unwrap_or(bytes.len());
    let rest = &bytes[start..];
    rest.len() >= 5
        && rest[..5].eq_ignore_ascii_case(b"solid")
        && rest.get(5).is_none_or(|&c| is_space(c))
        && bytes[..bytes.len().min(1024)]
            .iter()
            .all(|&c| (c >= 0x20 && c != 0x7f) || is_space(c))
}

/// Reads an STL surface (ASCII or binary, decided by content) with exact duplicate vertices
/// merged.
///
/// # Errors
/// A [`ReadError`] when the file is empty; for binary STL with the byte offset when the size
/// does not match the declared triangle count (truncated, or trailing bytes) or a coordinate
/// is not finite; for ASCII STL with the line number when a keyword is missing or unexpected,
/// a coordinate is not a number or not finite, or the file ends before `endsolid`.
pub fn read_stl(bytes: &[u8]) -> Result<TriangleMesh, ReadError> {
    read_stl_named(bytes).map(|(m, _)| m)
}

/// As [`read_stl`], with the names of the ASCII solids (id and name; solids without a name
/// are left out).
///
/// # Errors
/// As [`read_stl`].
pub fn read_stl_named(bytes: &[u8]) -> Result<(TriangleMesh, PatchNames), ReadError> {
    if bytes.is_empty() {
        return Err(empty_file(F));
    }
    if !binary_size_matches(bytes) && looks_ascii(bytes) {
        read_ascii(bytes)
    } else {
        read_binary(bytes).map(|m| (m, Vec::new()))
    }
}

fn read_binary(b: &[u8]) -> Result<TriangleMesh, ReadError> {
    let len = b.len() as u64;
    let Some(c) = b.get(80..84) else {
        return Err(at_offset(
            F,
            len,
            format!(
                "the file has {len} bytes: too short for binary STL (80-byte header and a 4-byte \
                 triangle count), and it is not ASCII STL (which starts with 'solid')"
            ),
        ));
    };
    let n = u32::from_le_bytes([c[0], c[1], c[2], c[3]]) as u64;
    let want = 84 + 50 * n;
    if len < want {
        let k = (len - 84) / 50;
        return Err(at_offset(
            F,
            84 + 50 * k,
            format!(
                "truncated binary STL: the header declares {n} triangles ({want} bytes) but the \
                 file has {len} bytes; triangle {k} (of 50 bytes at this offset) is incomplete"
            ),
        ));
    }
    if len > want {
        return Err(at_offset(
            F,
            want,
            format!(
                "binary STL with {} bytes after the {n} triangles its header declares: the count \
                 at byte 80 is wrong or the file is not STL",
                len - want
            ),
        ));
    }
    if 3 * n > u32::MAX as u64 {
        return Err(at_offset(
            F,
            80,
            format!("{n} triangles: more than (2^32 - 1) / 3 vertex records are not supported"),
        ));
    }
    let mut vertices = Vec::with_capacity(3 * n as usize);
    let mut triangles = Vec::with_capacity(n as usize);
    let f32_at = |o: usize| f32::from_le_bytes([b[o], b[o + 1], b[o + 2], b[o + 3]]) as f64;
    for i in 0..n as usize {
        let rec = 84 + 50 * i;
        for v in 0..3 {
            let o = rec + 12 + 12 * v;
            let p = DVec3::new(f32_at(o), f32_at(o + 4), f32_at(o + 8));
            if let Some(why) = bad_point(p) {
                return Err(at_offset(
                    F,
                    o as u64,
                    format!("triangle {i}, vertex {v}: {why}"),
                ));
            }
            vertices.push(p);
        }
        let k = 3 * i as u32;
        triangles.push([k, k + 1, k + 2]);
    }
    Ok(merged_mesh(&vertices, &triangles, Vec::new()))
}

/// Expects the next token to be `word` (case-insensitive).
fn expect(t: &mut Tokens, word: &str, context: &str) -> Result<(), ReadError> {
    match t.next_token() {
        Some(tok) if tok.eq_ignore_ascii_case(word.as_bytes()) => Ok(()),
        Some(tok) => Err(at_line(
            F,
            t.line(),
            format!("expected '{word}' {context}, found '{}'", show(tok)),
        )),
        None => Err(at_line(
            F,
            t.line(),
            format!("file ends where '{word}' {context} was expected (truncated?)"),
        )),
    }
}

fn read_ascii(b: &[u8]) -> Result<(TriangleMesh, PatchNames), ReadError> {
    let mut t = Tokens::new(b, 1, false);
    let mut vertices: Vec<DVec3> = Vec::new();
    let mut triangles = Vec::new();
    let mut patches = Vec::new();
    let mut poly: Vec<u32> = Vec::new();
    let mut solid: i32 = 1;
    let mut names: PatchNames = Vec::new();
    let mut name_of = |solid: i32, name: &[u8]| {
        if !name.is_empty() {
            names.push((solid, String::from_utf8_lossy(name).into_owned()));
        }
    };
    expect(&mut t, "solid", "at the start")?;
    name_of(solid, t.rest_of_line());
    loop {
        let Some(tok) = t.next_token() else {
            return Err(at_line(
                F,
                t.line(),
                "file ends before 'endsolid' (truncated?)",
            ));
        };
        if tok.eq_ignore_ascii_case(b"endsolid") {
            t.skip_line();
            match t.next_token() {
                None => break,
                Some(tok) if tok.eq_ignore_ascii_case(b"solid") => {
                    solid = solid.saturating_add(1);
                    name_of(solid, t.rest_of_line());
                    continue;
                }
                Some(tok) => {
                    return Err(at_line(
                        F,
                        t.line(),
                        format!(
                            "expected 'solid' or the end of the file after 'endsolid', found '{}'",
                            show(tok)
                        ),
                    ))
                }
            }
        }
        if !tok.eq_ignore_ascii_case(b"facet") {
            return Err(at_line(
                F,
                t.line(),
                format!("expected 'facet' or 'endsolid', found '{}'", show(tok)),
            ));
        }
        let facet = triangles.len();
        expect(&mut t, "normal", "after 'facet'")?;
        for _ in 0..3 {
            if t.next_token().is_none() {
                return Err(at_line(
                    F,
                    t.line(),
                    "file ends inside a facet normal (truncated?)",
                ));
            }
        }
        expect(&mut t, "outer", "after the facet normal")?;
        expect(&mut t, "loop", "after 'outer'")?;
        poly.clear();
        loop {
            let Some(tok) = t.next_token() else {
                return Err(at_line(
                    F,
                    t.line(),
                    "file ends inside a facet loop (truncated?)",
                ));
            };
            if tok.eq_ignore_ascii_case(b"endloop") {
                break;
            }
            if !tok.eq_ignore_ascii_case(b"vertex") {
                return Err(at_line(
                    F,
                    t.line(),
                    format!(
                        "expected 'vertex' or 'endloop' in facet {facet}, found '{}'",
                        show(tok)
                    ),
                ));
            }
            let mut c = [0.0; 3];
            for cj in &mut c {
                let tok = t.next_token().ok_or_else(|| {
                    at_line(F, t.line(), "file ends inside a vertex (truncated?)")
                })?;
                *cj = parse_f64(tok).ok_or_else(|| {
                    at_line(
                        F,
                        t.line(),
                        format!("vertex coordinate '{}' is not a number", show(tok)),
                    )
                })?;
            }
            let p = DVec3::from_array(c);
            if let Some(why) = bad_point(p) {
                return Err(at_line(F, t.line(), why));
            }
            if vertices.len() >= u32::MAX as usize {
                return Err(at_line(F, t.line(), "more than 2^32 - 1 vertex records"));
            }
            poly.push(vertices.len() as u32);
            vertices.push(p);
        }
        if poly.len() < 3 {
            return Err(at_line(
                F,
                t.line(),
                format!("facet {facet} has {} vertices; a facet needs 3", poly.len()),
            ));
        }
        expect(&mut t, "endfacet", "after 'endloop'")?;
        fan(&poly, &mut triangles);
        patches.resize(triangles.len(), solid);
    }
    Ok((merged_mesh(&vertices, &triangles, patches), names))
}
