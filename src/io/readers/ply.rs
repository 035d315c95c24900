//! PLY (Stanford polygon format), ASCII and binary little/big endian.
//!
//! * The header (`ply`, `format ascii|binary_little_endian|binary_big_endian 1.0`,
//!   `element NAME COUNT`, `property TYPE NAME`, `property list COUNT_TYPE ITEM_TYPE NAME`,
//!   `comment ...`, `obj_info ...`, `end_header`) may use `\n` or `\r\n`.
//! * Types: `char uchar short ushort int uint float double` and their sized names
//!   `int8 uint8 int16 uint16 int32 uint32 float32 float64`; any other name is an error.
//! * Element `vertex` must have scalar properties `x`, `y`, `z` (of any numeric type);
//!   element `face` must have an integer list `vertex_indices` (or `vertex_index`), with any
//!   integer count type (usually `uchar` or `int`). Polygons are triangulated (fan, or ear clipping when concave); a face
//!   with fewer than 3 vertices is an error; indices are 0-based and checked against the
//!   vertex count.
//! * Every other property and element (normals, colors, `edge`, `material`, ...) is read
//!   and skipped by its declared size, lists by their own counts, so the data stays aligned.
//!   Bytes after the last element are ignored.
//! * A face property `patch` (a scalar of an integer type) is the face id of the face's
//!   triangles (a CAD model's faces: kept as the output's patches); without it the triangles
//!   carry no id.
//!
//! Declared element counts are checked against the bytes that remain (each instance takes
//! at least the size of its scalars and list counts in binary, 2 bytes per property in
//! ASCII) before anything is allocated. Vertices are merged exactly.

use super::text::{
    at_line, at_offset, bad_point, empty_file, fan_polygon, retriangulate, is_space, parse_f64, parse_i64, show, Tokens,
};
use super::weld::merged_mesh;
use crate::geometry::DVec3;
use crate::io::ReadError;
use crate::model::TriangleMesh;

const F: &str = "PLY";

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    fn parse(name: &[u8]) -> Option<Scalar> {
        Some(match name {
            b"char" | b"int8" => Scalar::I8,
            b"uchar" | b"uint8" => Scalar::U8,
            b"short" | b"int16" => Scalar::I16,
            b"ushort" | b"uint16" => Scalar::U16,
            b"int" | b"int32" => Scalar::I32,
            b"uint" | b"uint32" => Scalar::U32,
            b"float" | b"float32" => Scalar::F32,
            b"double" | b"float64" => Scalar::F64,
            _ => return None,
        })
    }

    fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::F64 => 8,
        }
    }

    fn is_int(self) -> bool {
        !matches!(self, Scalar::F32 | Scalar::F64)
    }
}

const TYPES: &str = "char, uchar, short, ushort, int, uint, float, double, int8, uint8, int16, \
                     uint16, int32, uint32, float32, float64";

#[derive(Clone, Debug)]
enum Prop {
    Scalar(Scalar),
    List(Scalar, Scalar),
}

#[derive(Clone, Debug)]
struct Element {
    name: Vec<u8>,
    count: u64,
    props: Vec<(Vec<u8>, Prop)>,
    line: usize,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Encoding {
    Ascii,
    Little,
    Big,
}

struct Header {
    encoding: Encoding,
    elements: Vec<Element>,
    /// Byte offset of the data.
    data: usize,
    /// Line number of the first data line (ASCII).
    data_line: usize,
}

fn parse_header(b: &[u8]) -> Result<Header, ReadError> {
    let mut pos = 0usize;
    let mut ln = 0usize;
    let mut encoding = None;
    let mut elements: Vec<Element> = Vec::new();
    loop {
        if pos >= b.len() {
            return Err(at_line(F, ln, "file ends before 'end_header'"));
        }
        let end = b[pos..]
            .iter()
            .position(|&c| c == b'\n')
            .map_or(b.len(), |i| pos + i);
        let line = &b[pos..end];
        pos = (end + 1).min(b.len());
        ln += 1;
        let mut toks = line.split(|&c| is_space(c)).filter(|t| !t.is_empty());
        let kw = toks.next();
        if ln == 1 {
            if kw != Some(b"ply") || toks.next().is_some() {
                return Err(at_line(
                    F,
                    1,
                    "not a PLY file: the first line must be 'ply'",
                ));
            }
            continue;
        }
        match kw {
            None => {}
            Some(b"comment") | Some(b"obj_info") => {}
            Some(b"format") => {
                encoding = Some(match toks.next() {
                    Some(b"ascii") => Encoding::Ascii,
                    Some(b"binary_little_endian") => Encoding::Little,
                    Some(b"binary_big_endian") => Encoding::Big,
                    other => {
                        return Err(at_line(
                            F,
                            ln,
                            format!(
                                "unknown format '{}': expected ascii, binary_little_endian or binary_big_endian",
                                show(other.unwrap_or(b""))
                            ),
                        ))
                    }
                });
            }
            Some(b"element") => {
                let name = toks
                    .next()
                    .ok_or_else(|| at_line(F, ln, "'element' without a name"))?;
                let count = toks
                    .next()
                    .and_then(parse_i64)
                    .filter(|&c| c >= 0)
                    .ok_or_else(|| {
                        at_line(
                            F,
                            ln,
                            format!("element '{}' needs a non-negative count", show(name)),
                        )
                    })? as u64;
                elements.push(Element {
                    name: name.to_vec(),
                    count,
                    props: Vec::new(),
                    line: ln,
                });
            }
            Some(b"property") => {
                let Some(el) = elements.last_mut() else {
                    return Err(at_line(F, ln, "'property' before any 'element'"));
                };
                let ty = toks
                    .next()
                    .ok_or_else(|| at_line(F, ln, "'property' without a type"))?;
                let scalar = |t: Option<&[u8]>| -> Result<Scalar, ReadError> {
                    let t = t.ok_or_else(|| at_line(F, ln, "incomplete 'property' line"))?;
                    Scalar::parse(t).ok_or_else(|| {
                        at_line(
                            F,
                            ln,
                            format!("unknown PLY property type '{}' (known: {TYPES})", show(t)),
                        )
                    })
                };
                let prop = if ty == b"list" {
                    let count = scalar(toks.next())?;
                    let item = scalar(toks.next())?;
                    if !count.is_int() {
                        return Err(at_line(
                            F,
                            ln,
                            "a list's count type must be an integer type",
                        ));
                    }
                    Prop::List(count, item)
                } else {
                    Prop::Scalar(scalar(Some(ty))?)
                };
                let name = toks
                    .next()
                    .ok_or_else(|| at_line(F, ln, "'property' without a name"))?;
                el.props.push((name.to_vec(), prop));
            }
            Some(b"end_header") => {
                let encoding =
                    encoding.ok_or_else(|| at_line(F, ln, "no 'format' line in the header"))?;
                return Ok(Header {
                    encoding,
                    elements,
                    data: pos.min(b.len()),
                    data_line: ln + 1,
                });
            }
            Some(other) => {
                return Err(at_line(
                    F,
                    ln,
                    format!("unknown header line starting with '{}'", show(other)),
                ));
            }
        }
    }
}

/// Where the data is read: ASCII tokens or binary bytes (offsets are into the whole file).
enum Cursor<'a> {
    Ascii(Tokens<'a>),
    Binary {
        b: &'a [u8],
        pos: usize,
        /// Offset of the last value read.
        last: usize,
        big: bool,
    },
}

impl Cursor<'_> {
    /// Bytes left (an upper bound for ASCII).
    fn remaining(&self, ascii_total: usize) -> usize {
        match self {
            Cursor::Ascii(_) => ascii_total,
            Cursor::Binary { b, pos, .. } => b.len() - *pos,
        }
    }

    /// The current place: a byte offset (binary) or a line (ASCII).
    fn mark(&self) -> usize {
        match self {
            Cursor::Ascii(t) => t.line(),
            Cursor::Binary { pos, .. } => *pos,
        }
    }

    /// The error at a place returned by [`Cursor::mark`] (binary; ASCII: the last token's line).
    fn err_at(&self, mark: usize, message: String) -> ReadError {
        match self {
            // Token lines are known only once a token is read: the last token's line.
            Cursor::Ascii(t) => at_line(F, t.line(), message),
            Cursor::Binary { .. } => at_offset(F, mark as u64, message),
        }
    }

    /// The error at the last value read.
    fn err(&self, message: String) -> ReadError {
        match self {
            Cursor::Ascii(t) => at_line(F, t.line(), message),
            Cursor::Binary { last, .. } => at_offset(F, *last as u64, message),
        }
    }

    /// The next value of type `ty`, as f64 (exact for every integer type).
    fn value(&mut self, ty: Scalar, what: &dyn Fn() -> String) -> Result<f64, ReadError> {
        match self {
            Cursor::Ascii(t) => {
                let tok = t.next_token().ok_or_else(|| {
                    at_line(
                        F,
                        t.line(),
                        format!("file ends before {} (truncated?)", what()),
                    )
                })?;
                let v = if ty.is_int() {
                    parse_i64(tok).map(|v| v as f64)
                } else {
                    parse_f64(tok)
                };
                v.ok_or_else(|| {
                    at_line(
                        F,
                        t.line(),
                        format!("{}: '{}' is not a number of type {ty:?}", what(), show(tok)),
                    )
                })
            }
            Cursor::Binary { b, pos, last, big } => {
                let n = ty.size();
                let Some(s) = b.get(*pos..*pos + n) else {
                    return Err(at_offset(
                        F,
                        *pos as u64,
                        format!(
                            "file ends before {} ({n} bytes needed, {} left: truncated?)",
                            what(),
                            b.len() - *pos
                        ),
                    ));
                };
                macro_rules! rd {
                    ($t:ty) => {{
                        let mut a = [0u8; std::mem::size_of::<$t>()];
                        a.copy_from_slice(s);
                        (if *big {
                            <$t>::from_be_bytes(a)
                        } else {
                            <$t>::from_le_bytes(a)
                        }) as f64
                    }};
                }
                let v = match ty {
                    Scalar::I8 => rd!(i8),
                    Scalar::U8 => rd!(u8),
                    Scalar::I16 => rd!(i16),
                    Scalar::U16 => rd!(u16),
                    Scalar::I32 => rd!(i32),
                    Scalar::U32 => rd!(u32),
                    Scalar::F32 => rd!(f32),
                    Scalar::F64 => rd!(f64),
                };
                *last = *pos;
                *pos += n;
                Ok(v)
            }
        }
    }
}

/// Reads a PLY surface (ASCII or binary) with exact duplicate vertices merged.
///
/// # Errors
/// A [`ReadError`] with the line (header, ASCII data) or byte offset (binary data) when the
/// file is empty, the header is malformed (unknown type or format, property before element,
/// no `end_header`), `vertex` lacks `x y z` or `face` lacks `vertex_indices`, a declared count
/// does not fit in the remaining data, the data ends early, a coordinate is not a finite
/// number, a face has fewer than 3 vertices, an index is out of range, or a face's `patch` is
/// not an integer from 0 to 10^9.
pub fn read_ply(bytes: &[u8]) -> Result<TriangleMesh, ReadError> {
    if bytes.is_empty() {
        return Err(empty_file(F));
    }
    let h = parse_header(bytes)?;
    let data = &bytes[h.data..];
    let bin = |big| Cursor::Binary { b: bytes, pos: h.data, last: h.data, big };
    // The first `vertex` and the first `face` element; others of the same name are skipped.
    let vi = h
        .elements
        .iter()
        .position(|e| e.name == b"vertex")
        .ok_or_else(|| at_line(F, h.data_line - 1, "no 'vertex' element in the header"))?;
    let fi = h.elements.iter().position(|e| e.name == b"face");
    let nv = h.elements[vi].count;
    if nv > 0 && h.elements[vi].props.is_empty() {
        return Err(at_line(F, h.elements[vi].line, "element 'vertex' has no properties"));
    }
    if nv > u32::MAX as u64 {
        return Err(at_line(F, h.data_line - 1, format!("{nv} vertices: more than 2^32 - 1 are not supported")));
    }
    let mut cur = match h.encoding {
        Encoding::Ascii => Cursor::Ascii(Tokens::new(data, h.data_line, false)),
        Encoding::Little => bin(false),
        Encoding::Big => bin(true),
    };
    let mut r = Reading { nv, ..Default::default() };
    for (ei, el) in h.elements.iter().enumerate() {
        if el.props.is_empty() || el.count == 0 {
            continue;
        }
        let roles = Roles {
            xyz: if ei == vi { Some(xyz_props(el)?) } else { None },
            list: if Some(ei) == fi { Some(indices_prop(el)?) } else { None },
            patch: if Some(ei) == fi { patch_prop(el)? } else { None },
        };
        let min_size = check_count(&cur, el, data.len())?;
        let fixed = el.props.iter().all(|(_, p)| matches!(p, Prop::Scalar(_)));
        if roles.xyz.is_none() && roles.list.is_none() && fixed {
            if let Cursor::Binary { pos, .. } = &mut cur {
                *pos += el.count as usize * min_size; // checked above to fit in the data
                continue;
            }
        }
        if roles.xyz.is_some() {
            r.vertices.reserve(el.count as usize);
        }
        for i in 0..el.count {
            r.instance(&mut cur, el, i, &roles)?;
        }
    }
    debug_assert_eq!(r.vertices.len() as u64, nv);
    retriangulate(&r.vertices, &mut r.triangles, &r.polygons);
    Ok(merged_mesh(&r.vertices, &r.triangles, r.patches))
}

/// The indices of the `x y z` properties of the vertex element.
fn xyz_props(el: &Element) -> Result<[usize; 3], ReadError> {
    let mut idx = [0usize; 3];
    for (k, axis) in [&b"x"[..], b"y", b"z"].into_iter().enumerate() {
        idx[k] = match el.props.iter().position(|(pn, _)| pn == axis) {
            Some(i) if matches!(el.props[i].1, Prop::Scalar(_)) => i,
            _ => return Err(at_line(F, el.line, format!("element 'vertex' has no scalar property '{}'", show(axis)))),
        };
    }
    Ok(idx)
}

/// The index of the face element's `vertex_indices` (or `vertex_index`) list.
fn indices_prop(el: &Element) -> Result<usize, ReadError> {
    let find = |n: &[u8]| el.props.iter().position(|(pn, _)| pn == n);
    match find(b"vertex_indices").or_else(|| find(b"vertex_index")) {
        Some(i) => match el.props[i].1 {
            Prop::List(_, item) if item.is_int() => Ok(i),
            _ => Err(at_line(F, el.line, "the face property vertex_indices must be a list of an integer type")),
        },
        None => Err(at_line(F, el.line, "element 'face' has no list property 'vertex_indices' (or 'vertex_index')")),
    }
}

/// The index of the face element's `patch` property (a scalar of an integer type), if any.
fn patch_prop(el: &Element) -> Result<Option<usize>, ReadError> {
    match el.props.iter().position(|(pn, _)| pn == b"patch") {
        Some(i) => match el.props[i].1 {
            Prop::Scalar(t) if t.is_int() => Ok(Some(i)),
            _ => Err(at_line(F, el.line, "the face property 'patch' (the face id) must be a scalar of an integer type")),
        },
        None => Ok(None),
    }
}

/// Checks the declared count against the bytes left before allocating anything; returns the
/// smallest size of one instance (exact for binary elements of scalars only).
fn check_count(cur: &Cursor, el: &Element, data_len: usize) -> Result<usize, ReadError> {
    let min_size: usize = match cur {
        Cursor::Ascii(_) => 2 * el.props.len(),
        Cursor::Binary { .. } => el
            .props
            .iter()
            .map(|(_, p)| match p {
                Prop::Scalar(t) => t.size(),
                Prop::List(c, _) => c.size(),
            })
            .sum(),
    };
    let left = cur.remaining(data_len);
    let slack = matches!(cur, Cursor::Ascii(_)) as u64; // last token without a newline
    if el.count.checked_mul(min_size as u64).is_none_or(|need| need > left as u64 + slack) {
        return Err(cur.err_at(
            cur.mark(),
            format!(
                "element '{}' declares {} instances of at least {min_size} bytes each, but only {left} bytes of data remain (header line {})",
                show(&el.name),
                el.count,
                el.line
            ),
        ));
    }
    Ok(min_size)
}

/// What an element's properties are for: vertex coordinates, face indices, face ids.
struct Roles {
    xyz: Option<[usize; 3]>,
    list: Option<usize>,
    patch: Option<usize>,
}

/// The surface as it is read.
#[derive(Default)]
struct Reading {
    nv: u64,
    vertices: Vec<DVec3>,
    triangles: Vec<[u32; 3]>,
    polygons: super::text::Polygons,
    poly: Vec<u32>,
    /// One id per triangle when the faces have a `patch` property, else empty.
    patches: Vec<i32>,
}

impl Reading {
    /// Reads instance `i` of element `el`.
    fn instance(&mut self, cur: &mut Cursor, el: &Element, i: u64, roles: &Roles) -> Result<(), ReadError> {
        let name = show(&el.name);
        let start = cur.mark();
        let mut c = [0.0f64; 3];
        let mut patch = None;
        for (pi, (pname, prop)) in el.props.iter().enumerate() {
            let what = || format!("{name} {i}, property '{}'", show(pname));
            match *prop {
                Prop::Scalar(ty) => {
                    let v = cur.value(ty, &what)?;
                    if let Some(k) = roles.xyz.and_then(|idx| idx.iter().position(|&j| j == pi)) {
                        c[k] = v;
                    }
                    if roles.patch == Some(pi) {
                        if !(0.0..=1e9).contains(&v) {
                            return Err(cur.err(format!("face {i}: patch {v} is not a face id (an integer from 0 to 10^9)")));
                        }
                        patch = Some(v as i32);
                    }
                }
                Prop::List(cty, ity) => self.list(cur, i, cty, ity, roles.list == Some(pi), &what)?,
            }
        }
        if let Some(p) = patch {
            self.patches.resize(self.triangles.len(), p);
        }
        if roles.xyz.is_some() {
            let p = DVec3::from_array(c);
            if let Some(why) = bad_point(p) {
                return Err(cur.err_at(start, format!("vertex {i}: {why}")));
            }
            self.vertices.push(p);
        }
        Ok(())
    }

    /// Reads a list property; the face's vertex indices (`is_indices`) are triangulated.
    fn list(&mut self, cur: &mut Cursor, i: u64, cty: Scalar, ity: Scalar, is_indices: bool, what: &dyn Fn() -> String) -> Result<(), ReadError> {
        let n = cur.value(cty, what)?;
        if n < 0.0 {
            return Err(cur.err(format!("{}: negative list length {n}", what())));
        }
        let n = n as u64;
        if is_indices {
            if n < 3 {
                return Err(cur.err(format!("face {i} has {n} vertices; a face needs at least 3")));
            }
            self.poly.clear();
        }
        for _ in 0..n {
            let v = cur.value(ity, what)?;
            if is_indices {
                if !(v >= 0.0 && v < self.nv as f64) {
                    return Err(cur.err(format!(
                        "face {i}: vertex index {v} is out of range (the file has {} vertices, numbered from 0)",
                        self.nv
                    )));
                }
                self.poly.push(v as u32);
            }
        }
        if is_indices {
            fan_polygon(&self.poly, &mut self.triangles, &mut self.polygons);
        }
        Ok(())
    }
}
