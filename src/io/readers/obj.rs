//! Wavefront OBJ: the `v` and `f` statements of a polygonal model.
//!
//! * `v x y z [w | r g b]`: a vertex; only `x y z` are used.
//! * `f a b c ...`: a polygon, triangulated as the readers do (fan or ear clipping). Each reference is `i`,
//!   `i/t`, `i//n` or `i/t/n`; only `i` is used. Indices start at 1; a negative index counts
//!   back from the last vertex defined so far (`-1` is the latest); 0 is an error, and so is
//!   an index beyond the vertices of the whole file (checked at the end, so forward
//!   references are allowed).
//! * Patch ids come from groups: each distinct name given by `g` (the names of a `g` line
//!   joined by one space) or `o` gets an id, in the order in which the names first carry a
//!   face, starting at 1; faces before any `g`/`o` form the group with the empty name (which
//!   has no name: [`read_obj_named`] gives the others' names). `o`
//!   and `g` share one namespace, each statement replacing the current name. `usemtl` does
//!   not change the patch (materials describe appearance, not the surfaces of a domain).
//! * Every other statement whose keyword is a plain word (`vt`, `vn`, `s`, `l`, `mtllib`,
//!   `usemtl`, free-form geometry, ...) is ignored. `#` starts a comment that runs to the
//!   end of its line. Line continuation with a trailing `\` is not supported.
//!
//! Vertices are merged exactly.

use super::text::{
    at_line, bad_point, empty_file, fan_polygon, retriangulate, is_space, lines, parse_f64, parse_i64, show,
};
use super::weld::merged_mesh;
use crate::geometry::DVec3;
use crate::io::ReadError;
use crate::model::{PatchNames, TriangleMesh};
use std::collections::HashMap;

const F: &str = "OBJ";

/// Is `t` a plausible OBJ statement keyword (a plain ASCII word)?
pub(crate) fn is_keyword(t: &[u8]) -> bool {
    !t.is_empty() && t.iter().all(|&c| c.is_ascii_alphanumeric() || c == b'_')
}

/// Reads an OBJ surface with exact duplicate vertices merged.
///
/// # Errors
/// A [`ReadError`] with the line number when the file is empty or holds no `v` or `f`
/// statement, a line does not start with a statement keyword, a vertex has fewer than 3
/// coordinates or one that is not a finite number, a face has fewer than 3 vertices, or an
/// index is 0, not an integer, or out of range.
pub fn read_obj(bytes: &[u8]) -> Result<TriangleMesh, ReadError> {
    read_obj_named(bytes).map(|(m, _)| m)
}

/// As [`read_obj`], with the names of the groups (id and name; the group with the empty
/// name, faces before any `g`/`o`, has none).
///
/// # Errors
/// As [`read_obj`].
pub fn read_obj_named(bytes: &[u8]) -> Result<(TriangleMesh, PatchNames), ReadError> {
    if bytes.is_empty() {
        return Err(empty_file(F));
    }
    let mut vertices: Vec<DVec3> = Vec::new();
    let mut triangles: Vec<[u32; 3]> = Vec::new();
    let mut polygons: super::text::Polygons = Vec::new();
    let mut patches: Vec<i32> = Vec::new();
    let mut groups: HashMap<Vec<u8>, i32> = HashMap::new();
    let mut group: Vec<u8> = Vec::new();
    let mut group_id: Option<i32> = None;
    let mut poly: Vec<u32> = Vec::new();
    // The largest 1-based index referenced, and its line, checked once all vertices are known.
    let mut max_ref: Option<(u64, usize)> = None;
    let mut statements = 0usize;
    for (ln, line) in lines(bytes) {
        let line = match line.iter().position(|&c| c == b'#') {
            Some(i) => &line[..i],
            None => line,
        };
        let mut toks = line.split(|&c| is_space(c)).filter(|t| !t.is_empty());
        let Some(kw) = toks.next() else { continue };
        match kw {
            b"v" => {
                statements += 1;
                if vertices.len() >= u32::MAX as usize {
                    return Err(at_line(F, ln, "more than 2^32 - 1 vertices"));
                }
                vertices.push(vertex(&mut toks, ln)?);
            }
            b"f" | b"fo" => {
                statements += 1;
                face(toks, ln, vertices.len(), &mut poly, &mut max_ref)?;
                // Groups are numbered from 1 in the order in which they first carry a face.
                let id = *group_id.get_or_insert_with(|| {
                    let next = groups.len() as i32 + 1;
                    *groups.entry(group.clone()).or_insert(next)
                });
                fan_polygon(&poly, &mut triangles, &mut polygons);
                patches.resize(triangles.len(), id);
            }
            b"g" | b"o" => {
                statements += 1;
                group.clear();
                for (j, tok) in toks.enumerate() {
                    if j > 0 {
                        group.push(b' ');
                    }
                    group.extend_from_slice(tok);
                }
                group_id = groups.get(&group).copied();
            }
            kw if is_keyword(kw) => {}
            kw => return Err(at_line(F, ln, format!("'{}' is not an OBJ statement: is this an OBJ file?", show(kw)))),
        }
    }
    if statements == 0 {
        return Err(at_line(F, 1, "no 'v', 'f', 'g' or 'o' statement: is this an OBJ file?"));
    }
    if let Some((i, ln)) = max_ref {
        if i > vertices.len() as u64 {
            return Err(at_line(F, ln, format!("vertex index {i} is out of range: the file defines {} vertices", vertices.len())));
        }
    }
    retriangulate(&vertices, &mut triangles, &polygons);
    let mut names: PatchNames =
        groups.into_iter().filter(|(n, _)| !n.is_empty()).map(|(n, id)| (id, String::from_utf8_lossy(&n).into_owned())).collect();
    names.sort_unstable();
    Ok((merged_mesh(&vertices, &triangles, patches), names))
}

/// The point of a `v` statement (its first three coordinates).
fn vertex<'a>(toks: &mut impl Iterator<Item = &'a [u8]>, ln: usize) -> Result<DVec3, ReadError> {
    let mut c = [0.0; 3];
    for (j, cj) in c.iter_mut().enumerate() {
        let tok = toks.next().ok_or_else(|| at_line(F, ln, format!("vertex with {j} coordinates; 'v' needs x y z")))?;
        *cj = parse_f64(tok).ok_or_else(|| at_line(F, ln, format!("vertex coordinate '{}' is not a number", show(tok))))?;
    }
    let p = DVec3::from_array(c);
    if let Some(why) = bad_point(p) {
        return Err(at_line(F, ln, why));
    }
    Ok(p)
}

/// The vertex indices (0-based) of an `f` statement into `poly`; `max_ref` keeps the largest
/// positive index referenced (checked at the end: forward references are allowed).
fn face<'a>(
    toks: impl Iterator<Item = &'a [u8]>,
    ln: usize,
    defined: usize,
    poly: &mut Vec<u32>,
    max_ref: &mut Option<(u64, usize)>,
) -> Result<(), ReadError> {
    poly.clear();
    for tok in toks {
        let head = tok.split(|&c| c == b'/').next().unwrap_or(tok);
        let i = parse_i64(head)
            .ok_or_else(|| at_line(F, ln, format!("face vertex '{}' does not start with an integer index", show(tok))))?;
        let idx = if i > 0 {
            let i = i as u64;
            if max_ref.is_none_or(|(m, _)| m < i) {
                *max_ref = Some((i, ln));
            }
            if i > u32::MAX as u64 {
                return Err(at_line(F, ln, format!("vertex index {i} is out of range")));
            }
            (i - 1) as u32
        } else if i < 0 {
            let back = i.unsigned_abs();
            if back > defined as u64 {
                return Err(at_line(
                    F,
                    ln,
                    format!("relative vertex index {i} is out of range: only {defined} vertices are defined before this line"),
                ));
            }
            (defined as u64 - back) as u32
        } else {
            return Err(at_line(F, ln, "vertex index 0: OBJ indices start at 1 (or -1 for the last vertex)"));
        };
        poly.push(idx);
    }
    if poly.len() < 3 {
        return Err(at_line(F, ln, format!("face with {} vertices; a face needs at least 3", poly.len())));
    }
    Ok(())
}
