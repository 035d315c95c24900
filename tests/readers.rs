//! Surface and image readers: synthetic files in every format written by the test itself and
//! read back exactly, every error class, CGAL's real data, and a fuzz-like loop asserting
//! that no input makes a reader panic.

use delmesh::geometry::DVec3;
use delmesh::model::image::{Image3, Voxels};
use delmesh::io::readers::*;
use delmesh::io::ReadError;
use delmesh::model::TriangleMesh;
use flate2::write::GzEncoder;
use flate2::Compression;
use std::collections::{BTreeMap, HashMap};
use std::fmt::Write as _;
use std::io::Write as _;

#[path = "common/support.rs"]
mod support;
use support::CUBE_QUADS as QUADS;

// ---------------------------------------------------------------------------------------
// A cube and hand-written writers for it.

/// Cube corners `i + 2 j + 4 k`, with coordinates exact in f32.
fn cube_vertices() -> Vec<[f64; 3]> {
    let (xs, ys, zs) = ([-1.5, 2.25], [0.5, 1.75], [-3.0, 0.125]);
    let mut v = Vec::new();
    for z in zs {
        for y in ys {
            for x in xs {
                v.push([x, y, z]);
            }
        }
    }
    v
}


/// The quads fan-triangulated, as every reader does.
fn cube_triangles() -> Vec<[u32; 3]> {
    QUADS
        .iter()
        .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
        .collect()
}

fn gzip(data: &[u8]) -> Vec<u8> {
    let mut e = GzEncoder::new(Vec::new(), Compression::default());
    e.write_all(data).unwrap();
    e.finish().unwrap()
}

fn off_cube(variant: &str) -> Vec<u8> {
    let mut s = String::new();
    let color = variant.starts_with('C');
    writeln!(s, "# a cube\n{variant}\n8 6 12 # counts").unwrap();
    for p in cube_vertices() {
        write!(s, "{} {} {}", p[0], p[1], p[2]).unwrap();
        if color {
            write!(s, " 0.5 0.25 1 1").unwrap();
        }
        if variant.contains('N') {
            write!(s, " 0 0 1").unwrap();
        }
        s.push('\n');
    }
    for q in QUADS {
        writeln!(s, "4 {} {} {} {}  255 0 0", q[0], q[1], q[2], q[3]).unwrap();
    }
    s.into_bytes()
}

fn stl_ascii(tris: &[[u32; 3]]) -> Vec<u8> {
    let v = cube_vertices();
    let mut s = String::from("solid cube\n");
    for t in tris {
        s.push_str("  facet normal 0 0 nan\n    outer loop\n");
        for &i in t {
            let p = v[i as usize];
            writeln!(s, "      vertex {:e} {} {}", p[0], p[1], p[2]).unwrap();
        }
        s.push_str("    endloop\n  endfacet\n");
    }
    s.push_str("endsolid cube\n");
    s.into_bytes()
}

fn stl_binary(header: &[u8], tris: &[[u32; 3]]) -> Vec<u8> {
    let v = cube_vertices();
    let mut b = vec![b' '; 80];
    b[..header.len()].copy_from_slice(header);
    b.extend_from_slice(&(tris.len() as u32).to_le_bytes());
    for t in tris {
        for _ in 0..3 {
            b.extend_from_slice(&0f32.to_le_bytes());
        }
        for &i in t {
            for c in v[i as usize] {
                b.extend_from_slice(&(c as f32).to_le_bytes());
            }
        }
        b.extend_from_slice(&[0, 0]);
    }
    b
}

fn obj_cube() -> Vec<u8> {
    let mut s = String::from("# cube\nmtllib cube.mtl\no cube\n");
    for p in cube_vertices() {
        writeln!(s, "v {} {} {} 1.0", p[0], p[1], p[2]).unwrap();
    }
    s.push_str("vt 0 0\nvn 0 0 1\ng bottom\nusemtl red\n");
    // Every reference form; the second face uses negative indices (8 vertices defined).
    let q = QUADS;
    writeln!(
        s,
        "f {} {} {} {}",
        q[0][0] + 1,
        q[0][1] + 1,
        q[0][2] + 1,
        q[0][3] + 1
    )
    .unwrap();
    s.push_str("g top\nusemtl blue\n");
    let neg = |i: u32| i as i64 - 8;
    writeln!(
        s,
        "f {} {} {} {}",
        neg(q[1][0]),
        neg(q[1][1]),
        neg(q[1][2]),
        neg(q[1][3])
    )
    .unwrap();
    s.push_str("g sides\ns 1\n");
    for (k, quad) in q[2..].iter().enumerate() {
        let refs: Vec<String> = quad
            .iter()
            .map(|&i| match k % 3 {
                0 => format!("{}/1", i + 1),
                1 => format!("{}//1", i + 1),
                _ => format!("{}/1/1", i + 1),
            })
            .collect();
        writeln!(s, "f {}", refs.join(" ")).unwrap();
    }
    s.into_bytes()
}

#[derive(Clone, Copy, PartialEq)]
enum PlyFmt {
    Ascii,
    Le,
    Be,
}

/// Writes a scalar of PLY type `ty` (binary).
fn put(b: &mut Vec<u8>, ty: &str, v: f64, big: bool) {
    macro_rules! w {
        ($t:ty) => {{
            let x = v as $t;
            b.extend_from_slice(&if big {
                x.to_be_bytes()
            } else {
                x.to_le_bytes()
            });
        }};
    }
    match ty {
        "char" => w!(i8),
        "uchar" => w!(u8),
        "short" => w!(i16),
        "ushort" => w!(u16),
        "int" => w!(i32),
        "uint" => w!(u32),
        "float" => w!(f32),
        "double" => w!(f64),
        _ => unreachable!(),
    }
}

/// A PLY cube with extra properties and elements to skip: normals and colors on vertices,
/// a texture-coordinate list before `vertex_indices`, a flags byte after it, and an `edge`
/// element after the faces.
fn ply_cube(fmt: PlyFmt, coord: &str, count: &str, index: &str) -> Vec<u8> {
    ply_cube_with(&cube_vertices(), fmt, coord, count, index)
}

fn ply_cube_with(v: &[[f64; 3]], fmt: PlyFmt, coord: &str, count: &str, index: &str) -> Vec<u8> {
    let name = match fmt {
        PlyFmt::Ascii => "ascii",
        PlyFmt::Le => "binary_little_endian",
        PlyFmt::Be => "binary_big_endian",
    };
    let mut b = format!(
        "ply\r\nformat {name} 1.0\r\ncomment a cube\r\nobj_info test\r\nelement vertex 8\r\n\
         property {coord} x\r\nproperty {coord} y\r\nproperty {coord} z\r\nproperty float nx\r\n\
         property uchar red\r\nelement face 6\r\nproperty list uchar float texcoord\r\n\
         property list {count} {index} vertex_indices\r\nproperty uchar flags\r\n\
         element edge 2\r\nproperty int vertex1\r\nproperty short vertex2\r\nend_header\r\n"
    )
    .into_bytes();
    let big = fmt == PlyFmt::Be;
    match fmt {
        PlyFmt::Ascii => {
            let mut s = String::new();
            for p in v {
                writeln!(s, "{} {} {} 0.5 255", p[0], p[1], p[2]).unwrap();
            }
            for q in QUADS {
                writeln!(s, "2 0.25 0.75 4 {} {} {} {} 7", q[0], q[1], q[2], q[3]).unwrap();
            }
            s.push_str("0 1\n1 2\n");
            b.extend_from_slice(s.as_bytes());
        }
        _ => {
            for p in v {
                for c in p {
                    put(&mut b, coord, *c, big);
                }
                put(&mut b, "float", 0.5, big);
                put(&mut b, "uchar", 255.0, big);
            }
            for q in QUADS {
                put(&mut b, "uchar", 2.0, big);
                put(&mut b, "float", 0.25, big);
                put(&mut b, "float", 0.75, big);
                put(&mut b, count, 4.0, big);
                for i in q {
                    put(&mut b, index, i as f64, big);
                }
                put(&mut b, "uchar", 7.0, big);
            }
            for (a, c) in [(0.0, 1.0), (1.0, 2.0)] {
                put(&mut b, "int", a, big);
                put(&mut b, "short", c, big);
            }
        }
    }
    b
}

/// An INR file: header padded to 256 bytes, then `data`.
fn inr(keys: &str, data: &[u8]) -> Vec<u8> {
    let mut h = format!("#INRIMAGE-4#{{\n{keys}");
    while (h.len() + 4) % 256 != 0 {
        h.push('\n');
    }
    h.push_str("##}\n");
    let mut b = h.into_bytes();
    b.extend_from_slice(data);
    b
}

fn nrrd(fields: &str, data: &[u8]) -> Vec<u8> {
    let mut b = format!("NRRD0004\n# a comment\n{fields}\n").into_bytes();
    b.extend_from_slice(data);
    b
}

// ---------------------------------------------------------------------------------------
// Checks.

/// The mesh has exactly the given triangles (compared by coordinates, in order), exactly
/// `nv` vertices, and every triangle's vertex is used.
fn assert_triangles(m: &TriangleMesh, verts: &[[f64; 3]], tris: &[[u32; 3]], nv: usize) {
    assert_eq!(m.triangles.len(), tris.len(), "triangle count");
    assert!(m.patches.is_empty() || m.patches.len() == tris.len(), "one patch per triangle, or none");
    assert_eq!(m.vertices.len(), nv, "vertex count");
    for (k, (got, want)) in m.triangles.iter().zip(tris).enumerate() {
        for c in 0..3 {
            assert_eq!(
                m.vertices[got[c] as usize],
                DVec3::from_array(verts[want[c] as usize]),
                "triangle {k} corner {c}"
            );
        }
    }
}

/// Every undirected edge is shared by exactly two triangles, oriented oppositely.
fn assert_closed_oriented(m: &TriangleMesh) {
    let mut edges: HashMap<(u32, u32), (u32, u32)> = HashMap::new();
    for t in &m.triangles {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            let e = edges.entry((a.min(b), a.max(b))).or_default();
            if a < b {
                e.0 += 1;
            } else {
                e.1 += 1;
            }
        }
    }
    let bad: Vec<_> = edges.iter().filter(|(_, &c)| c != (1, 1)).take(5).collect();
    assert!(
        bad.is_empty(),
        "edges not shared by exactly two opposite triangles: {bad:?}"
    );
}

fn euler(m: &TriangleMesh) -> i64 {
    let mut edges = std::collections::HashSet::new();
    for t in &m.triangles {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            edges.insert((a.min(b), a.max(b)));
        }
    }
    m.vertices.len() as i64 - edges.len() as i64 + m.triangles.len() as i64
}

/// The error, checked to say something and to name a place.
#[track_caller]
fn err<T: std::fmt::Debug>(r: Result<T, ReadError>) -> ReadError {
    let e = r.expect_err("malformed input was accepted");
    assert!(!e.message.is_empty());
    assert!(
        e.line > 0 || e.offset.is_some(),
        "error names no line or offset: {e}"
    );
    println!("{e}");
    e
}

#[track_caller]
fn assert_msg(e: &ReadError, word: &str) {
    assert!(e.message.contains(word), "'{word}' not in: {e}");
}

// ---------------------------------------------------------------------------------------
// Surfaces.

#[test]
fn off_cube_all_variants() {
    let v = cube_vertices();
    let t = cube_triangles();
    for variant in ["OFF", "COFF", "NOFF", "CNOFF"] {
        let m = read_off(&off_cube(variant)).unwrap();
        // No duplicates in the file: vertices in file order.
        let want: Vec<DVec3> = v.iter().map(|p| DVec3::from_array(*p)).collect();
        assert_eq!(m.vertices, want, "{variant}");
        assert_eq!(m.triangles, t, "{variant}");
        assert!(m.patches.is_empty(), "OFF has no face ids");
        assert_closed_oriented(&m);
        assert_eq!(
            detect_surface_format(&off_cube(variant), None),
            Some(SurfaceFormat::Off)
        );
    }
    // nOFF with dimension 3, and no keyword at all (format from the file name only).
    let s = String::from_utf8(off_cube("OFF")).unwrap();
    let m = read_off(s.replace("\nOFF\n", "\nnOFF 3\n").as_bytes()).unwrap();
    assert_eq!(m.triangles, t);
    let bare = s.replace("\nOFF\n", "\n");
    assert_eq!(read_off(bare.as_bytes()).unwrap().triangles, t);
    assert_eq!(detect_surface_format(bare.as_bytes(), None), None);
    assert_eq!(
        detect_surface_format(bare.as_bytes(), Some("cube.OFF")),
        Some(SurfaceFormat::Off)
    );
    assert_eq!(
        read_surface(bare.as_bytes(), Some(SurfaceFormat::Off))
            .unwrap()
            .triangles,
        t
    );
}

#[test]
fn stl_ascii_and_binary_merge_36_records_into_8_vertices() {
    let v = cube_vertices();
    let t = cube_triangles();
    let ascii = stl_ascii(&t);
    let m = read_stl(&ascii).unwrap();
    assert_triangles(&m, &v, &t, 8);
    assert_closed_oriented(&m);
    assert_eq!(
        detect_surface_format(&ascii, None),
        Some(SurfaceFormat::Stl)
    );

    // A binary file whose header starts with "solid" (as many exporters write) is still binary.
    for header in [&b"binary cube"[..], b"solid cube written as binary"] {
        let bin = stl_binary(header, &t);
        assert_eq!(bin.len(), 84 + 50 * 12);
        let m = read_stl(&bin).unwrap();
        assert_triangles(&m, &v, &t, 8);
        assert_eq!(m.triangles, read_stl(&ascii).unwrap().triangles);
        assert_eq!(detect_surface_format(&bin, None), Some(SurfaceFormat::Stl));
        assert_eq!(read_surface(&bin, None).unwrap(), m);
    }

    // Two solids: two patches.
    let mut two = stl_ascii(&t[..6]);
    two.extend_from_slice(&stl_ascii(&t[6..]));
    let m = read_stl(&two).unwrap();
    assert_triangles(&m, &v, &t, 8);
    assert_eq!(m.patches, [vec![1; 6], vec![2; 6]].concat(), "solids are numbered from 1");

    // Empty solid.
    assert!(read_stl(b"solid empty\nendsolid empty\n")
        .unwrap()
        .triangles
        .is_empty());
}

#[test]
fn obj_polygons_negative_indices_and_groups() {
    let v = cube_vertices();
    let t = cube_triangles();
    let bytes = obj_cube();
    let m = read_obj(&bytes).unwrap();
    assert_triangles(&m, &v, &t, 8);
    assert_eq!(
        m.vertices,
        v.iter().map(|p| DVec3::from_array(*p)).collect::<Vec<_>>()
    );
    assert_eq!(m.triangles, t);
    // `g bottom`, `g top`, `g sides` in order of first use; usemtl does not split.
    assert_eq!(m.patches, vec![1, 1, 2, 2, 3, 3, 3, 3, 3, 3, 3, 3], "groups are numbered from 1");
    assert_closed_oriented(&m);
    assert_eq!(
        detect_surface_format(&bytes, None),
        Some(SurfaceFormat::Obj)
    );

    // A group name coming back reuses its id; faces before any group form group "".
    let s =
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\ng a\nf 1 2 4\ng b\nf 1 3 4\ng a\nf 2 3 4\n";
    assert_eq!(read_obj(s.as_bytes()).unwrap().patches, vec![1, 2, 3, 2]);
    let (_, names) = delmesh::io::readers::read_obj_named(s.as_bytes()).unwrap();
    assert_eq!(names, vec![(2, "a".to_string()), (3, "b".to_string())], "the group with the empty name has none");
    // Forward references are allowed.
    let s = "f 1 2 3\nv 0 0 0\nv 1 0 0\nv 0 1 0\n";
    assert_eq!(read_obj(s.as_bytes()).unwrap().triangles, vec![[0, 1, 2]]);
}

#[test]
fn ply_ascii_and_binary_both_endians() {
    let v = cube_vertices();
    let t = cube_triangles();
    let cases = [
        (PlyFmt::Ascii, "float", "uchar", "int"),
        (PlyFmt::Le, "float", "uchar", "int"),
        (PlyFmt::Le, "double", "int", "uint"),
        (PlyFmt::Be, "float", "uchar", "int"),
        (PlyFmt::Be, "double", "int", "ushort"),
        (PlyFmt::Be, "short", "ushort", "uchar"),
    ];
    for (fmt, coord, count, index) in cases {
        let mut v = v.clone();
        if coord == "short" {
            for p in &mut v {
                for c in p.iter_mut() {
                    *c = (*c * 4.0).round();
                }
            }
        }
        let bytes = ply_cube_with(&v, fmt, coord, count, index);
        let m = read_ply(&bytes).unwrap_or_else(|e| panic!("{coord} {count} {index}: {e}"));
        assert_triangles(&m, &v, &t, 8);
        assert_eq!(m.triangles, t);
        assert_closed_oriented(&m);
        assert_eq!(
            detect_surface_format(&bytes, None),
            Some(SurfaceFormat::Ply)
        );
        assert_eq!(read_surface(&bytes, None).unwrap(), m);
    }
}

#[test]
fn exact_merging_weld_and_degenerate_count() {
    let v = cube_vertices();
    let t = cube_triangles();
    // An STL-like soup where each triangle's corners are jittered by less than 1e-6: exact
    // merging keeps them apart, a weld of 1e-5 closes the cube.
    let mut soup = TriangleMesh::default();
    for (k, tri) in t.iter().enumerate() {
        for (c, &i) in tri.iter().enumerate() {
            let jitter = ((k * 3 + c) % 7) as f64 * 1e-7;
            let p = v[i as usize];
            soup.vertices
                .push(DVec3::new(p[0] + jitter, p[1] - jitter, p[2]));
        }
        let b = 3 * k as u32;
        soup.triangles.push([b, b + 1, b + 2]);
        soup.patches.push(k as i32 % 2);
    }
    let exact = merge_exact(&soup);
    assert!(exact.vertices.len() > 8, "{}", exact.vertices.len());
    let welded = weld(&soup, 1e-5);
    assert_eq!(welded.vertices.len(), 8);
    assert_eq!(welded.patches, soup.patches);
    assert_closed_oriented(&welded);
    assert!(degenerate_triangles(&welded).is_empty());
    // Deterministic: same input, same output; representatives keep their coordinates.
    assert_eq!(weld(&soup, 1e-5), welded);
    for p in &welded.vertices {
        assert!(soup.vertices.contains(p));
    }
    // Too coarse a weld collapses the cube: degenerate triangles are kept and counted.
    let coarse = weld(&soup, 10.0);
    assert_eq!(coarse.vertices.len(), 1);
    assert_eq!(coarse.triangles.len(), 12);
    assert_eq!(degenerate_triangles(&coarse).len(), 12);

    // Duplicate coordinates in an indexed file are merged; the triangle that loses a corner
    // is kept and reported.
    let off = "OFF\n4 2 0\n0 0 0\n1 0 0\n0 1 0\n1 0 0\n3 0 1 2\n3 0 1 3\n";
    let m = read_off(off.as_bytes()).unwrap();
    assert_eq!(m.vertices.len(), 3);
    assert_eq!(m.triangles, vec![[0, 1, 2], [0, 1, 1]]);
    assert_eq!(degenerate_triangles(&m), vec![1]);
}

// ---------------------------------------------------------------------------------------
// Surface errors.

#[test]
fn empty_files_are_errors_in_every_reader() {
    let lim = ImageLimits::default();
    for e in [
        err(read_off(b"")),
        err(read_stl(b"")),
        err(read_obj(b"")),
        err(read_ply(b"")),
        err(read_surface(b"", None)),
    ] {
        assert_eq!(e.offset, Some(0));
        assert_msg(&e, "empty");
    }
    for e in [
        err(read_inr(b"", &lim)),
        err(read_nrrd(b"", &lim)),
        err(read_image(b"", None)),
    ] {
        assert_msg(&e, "empty");
    }
    // Comments only, blanks only.
    err(read_off(b"# nothing\n\n"));
    err(read_obj(b"# nothing\n\n"));
    err(read_stl(b"   \n"));
}

#[test]
fn truncated_binary_stl_names_the_offset() {
    let t = cube_triangles();
    let full = stl_binary(b"solid cube", &t);
    for cut in [100, 84 + 50 * 5 + 17, full.len() - 1] {
        let e = err(read_stl(&full[..cut]));
        let k = (cut - 84) / 50;
        assert_eq!(e.offset, Some(84 + 50 * k as u64), "cut at {cut}");
        assert_msg(&e, "truncated");
        assert!(e.to_string().contains("byte"), "{e}");
    }
    // Shorter than the header (a header of only "solid ..." text would read as ASCII STL, and
    // fail as such).
    let e = err(read_stl(&stl_binary(b"binary", &t)[..50]));
    assert_msg(&e, "too short");
    let e = err(read_stl(&full[..50]));
    assert_msg(&e, "endsolid");
    // Trailing bytes.
    let mut long = full.clone();
    long.extend_from_slice(&[0; 7]);
    let e = err(read_stl(&long));
    assert_eq!(e.offset, Some(full.len() as u64));
    // A truncated ASCII file.
    let ascii = stl_ascii(&t);
    let e = err(read_stl(&ascii[..ascii.len() / 2]));
    assert!(e.line > 1);
}

#[test]
fn bad_indices_name_the_line_or_offset() {
    // OFF: index 8 of 8 vertices, on line 13 (2 header lines, 8 vertices, 2 good faces).
    let s = String::from_utf8(off_cube("OFF")).unwrap();
    let bad = s.replace("4 0 4 6 2", "4 0 4 8 2");
    let e = err(read_off(bad.as_bytes()));
    assert_eq!(e.line, 16);
    assert_msg(&e, "out of range");
    // OBJ: 0, beyond the file, relative before the first vertex.
    let obj = String::from_utf8(obj_cube()).unwrap();
    let lines: Vec<&str> = obj.lines().collect();
    let fline = lines.iter().position(|l| l.starts_with("f ")).unwrap() + 1;
    for (from, to) in [
        ("f 1 3 4 2", "f 1 3 0 2"),
        ("f 1 3 4 2", "f 1 3 9 2"),
        ("f -4 -3", "f -9 -3"),
    ] {
        let bad = obj.replace(from, to);
        assert_ne!(bad, obj, "{from}");
        let e = err(read_obj(bad.as_bytes()));
        let want = if from.starts_with("f -") {
            fline + 3
        } else {
            fline
        };
        assert_eq!(e.line, want, "{to}: {e}");
    }
    // PLY ascii and binary.
    let ply = String::from_utf8(ply_cube(PlyFmt::Ascii, "float", "uchar", "int")).unwrap();
    let bad = ply.replace("4 0 2 3 1", "4 0 2 3 8");
    let e = err(read_ply(bad.as_bytes()));
    assert_eq!(e.line, 18 + 8 + 1, "{e}");
    let mut bin = ply_cube(PlyFmt::Le, "float", "uchar", "int");
    let data = bin
        .windows(12)
        .position(|w| w == b"end_header\r\n")
        .unwrap()
        + 12;
    // First face: count(1) + 2 floats(8) + count(1) + 4 ints: the 4th index.
    let at = data + 8 * (12 + 4 + 1) + 1 + 8 + 1 + 12;
    bin[at..at + 4].copy_from_slice(&(-1i32).to_le_bytes());
    let e = err(read_ply(&bin));
    assert_eq!(e.offset, Some(at as u64), "{e}");
    // Faces with fewer than 3 vertices.
    err(read_off(b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n2 0 1\n"));
    err(read_obj(b"v 0 0 0\nv 1 0 0\nf 1 2\n"));
}

#[test]
fn wrong_counts_are_errors() {
    let s = String::from_utf8(off_cube("OFF")).unwrap();
    // More vertices declared than present: the faces are read as vertices until the file ends.
    let e = err(read_off(s.replace("8 6 12", "9 6 12").as_bytes()));
    assert_msg(&e, "faces");
    let e = err(read_off(s.replace("8 6 12", "8 7 12").as_bytes()));
    assert_msg(&e, "6 of the 7 faces");
    // A huge count does not allocate: it is an error at the end of the data.
    let e = err(read_off(
        s.replace("8 6 12", "8 4000000000000 12").as_bytes(),
    ));
    assert_msg(&e, "faces");
    let e = err(read_off(b"OFF\n99999999999 1 0\n"));
    assert_msg(&e, "vertices");
    // PLY: an element count the data cannot hold is refused before reading.
    let ply = ply_cube(PlyFmt::Le, "float", "uchar", "int");
    let text =
        String::from_utf8_lossy(&ply).replace("element vertex 8", "element vertex 4000000000");
    let e = err(read_ply(text.as_bytes()));
    assert_msg(&e, "declares");
    let ascii = String::from_utf8(ply_cube(PlyFmt::Ascii, "float", "uchar", "int")).unwrap();
    let e = err(read_ply(
        ascii.replace("element face 6", "element face 7").as_bytes(),
    ));
    assert!(e.line > 18);
    // STL binary count that does not match the size.
    let mut bin = stl_binary(b"x", &cube_triangles());
    bin[80..84].copy_from_slice(&13u32.to_le_bytes());
    err(read_stl(&bin));
    // Missing coordinates.
    let e = err(read_obj(b"v 1 2\n"));
    assert_eq!(e.line, 1);
}

#[test]
fn non_finite_coordinates_are_errors() {
    let s = String::from_utf8(off_cube("OFF")).unwrap();
    let e = err(read_off(
        s.replacen("2.25 0.5 -3", "2.25 nan -3", 1).as_bytes(),
    ));
    assert_eq!(e.line, 5);
    assert_msg(&e, "finite");
    let e = err(read_off(
        s.replacen("2.25 0.5 -3", "2.25 1e31 -3", 1).as_bytes(),
    ));
    assert_msg(&e, "1e30");
    let e = err(read_obj(b"v 0 0 0\nv inf 0 0\n"));
    assert_eq!(e.line, 2);
    let ascii = String::from_utf8(stl_ascii(&cube_triangles())).unwrap();
    let e = err(read_stl(
        ascii
            .replacen("vertex -1.5e0", "vertex -infinity", 1)
            .as_bytes(),
    ));
    assert_eq!(e.line, 4);
    let mut bin = stl_binary(b"b", &cube_triangles());
    let at = 84 + 50 * 3 + 12 + 12 + 4; // triangle 3, vertex 1, y
    bin[at..at + 4].copy_from_slice(&f32::NAN.to_le_bytes());
    let e = err(read_stl(&bin));
    assert_eq!(e.offset, Some((at - 4) as u64));
    let ply = String::from_utf8(ply_cube(PlyFmt::Ascii, "float", "uchar", "int")).unwrap();
    let e = err(read_ply(
        ply.replacen("-1.5 0.5 -3", "-1.5 0.5 inf", 1).as_bytes(),
    ));
    assert_eq!(e.line, 19);
    let mut bin = ply_cube(PlyFmt::Be, "double", "int", "uint");
    let data = bin
        .windows(12)
        .position(|w| w == b"end_header\r\n")
        .unwrap()
        + 12;
    bin[data + 8..data + 16].copy_from_slice(&f64::NEG_INFINITY.to_be_bytes());
    let e = err(read_ply(&bin));
    assert_eq!(e.offset, Some(data as u64), "vertex 0 starts the data");
}

#[test]
fn ply_header_errors() {
    let ply = String::from_utf8(ply_cube(PlyFmt::Ascii, "float", "uchar", "int")).unwrap();
    let e = err(read_ply(
        ply.replace("property float nx", "property float128 nx")
            .as_bytes(),
    ));
    assert_eq!(e.line, 9);
    assert_msg(&e, "unknown PLY property type 'float128'");
    let e = err(read_ply(ply.replace("property float x\r\n", "").as_bytes()));
    assert_msg(&e, "'x'");
    let e = err(read_ply(
        ply.replace("vertex_indices", "vertex_ids").as_bytes(),
    ));
    assert_msg(&e, "vertex_indices");
    let e = err(read_ply(ply.replace("end_header", "end_headr").as_bytes()));
    assert_eq!(e.line, 18);
    let e = err(read_ply(
        ply.replace("format ascii", "format utf8").as_bytes(),
    ));
    assert_eq!(e.line, 2);
    let e = err(read_ply(
        b"ply\nformat ascii 1.0\nproperty float x\nend_header\n",
    ));
    assert_msg(&e, "before any 'element'");
    let e = err(read_ply(&ply.as_bytes()[..ply.find("end_header").unwrap()]));
    assert_msg(&e, "end_header");
    err(read_ply(b"plyx\n"));
    // Regression: a second `vertex` element (the first empty) used to be read as the vertex
    // element while indices were checked against the first one's count.
    let two = b"ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\nproperty float y\n\
                property float z\nelement vertex 3\nproperty float x\nproperty float y\n\
                property float z\nelement face 1\nproperty list uchar int vertex_indices\n\
                end_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
    let e = err(read_ply(two));
    assert_msg(&e, "out of range");
}

// ---------------------------------------------------------------------------------------
// Images.

fn voxels_u8(img: &Image3) -> &[u8] {
    match &img.voxels {
        Voxels::U8(v) => v,
        other => panic!(
            "expected u8 voxels, got {:?}",
            std::mem::discriminant(other)
        ),
    }
}

#[test]
fn inr_types_endians_spacing_origin_and_gzip() {
    let vals: Vec<u8> = (0..12).map(|i| i * 20).collect();
    let keys = "XDIM=3\nYDIM=2\nZDIM=2\nVDIM=1\nTYPE=unsigned fixed\nPIXSIZE=8 bits\nSCALE=2**0\nCPU=decm\nVX=0.5\nVY=0.25\nVZ=2\nXO=1\nYO=-2\nZO=3.5\n";
    let file = inr(keys, &vals);
    assert_eq!(file.len(), 256 + 12);
    for bytes in [file.clone(), gzip(&file)] {
        let img = read_inr(&bytes, &ImageLimits::default()).unwrap();
        assert_eq!(img.dims, [3, 2, 2]);
        assert_eq!(img.spacing, DVec3::new(0.5, 0.25, 2.0));
        assert_eq!(img.origin, DVec3::new(1.0, -2.0, 3.5));
        assert_eq!(voxels_u8(&img), &vals[..]);
        assert_eq!(img.at(2, 1, 1), 11.0 * 20.0);
        assert_eq!(detect_image_format(&bytes, None), Some(ImageFormat::Inr));
        assert_eq!(read_image(&bytes, None).unwrap(), img);
    }
    // Big-endian 16-bit signed, TX origin keys, default spacing.
    let v: Vec<i16> = vec![-300, 2, 3, 700, -5, 6, 7, 8];
    let data: Vec<u8> = v.iter().flat_map(|x| x.to_be_bytes()).collect();
    let img = read_inr(
        &inr("XDIM=2\nYDIM=2\nZDIM=2\nTYPE=signed fixed\nPIXSIZE=16 bits\nCPU=sun\nTX=4\nTY=5\nTZ=6\n", &data),
        &ImageLimits::default(),
    )
    .unwrap();
    assert_eq!(img.voxels, Voxels::I16(v));
    assert_eq!(img.origin, DVec3::new(4.0, 5.0, 6.0));
    assert_eq!(img.spacing, DVec3::ONE);
    // Little-endian float.
    let f: Vec<f32> = vec![0.5, -1.0, 2.5, 1e-3];
    let data: Vec<u8> = f.iter().flat_map(|x| x.to_le_bytes()).collect();
    let img = read_inr(
        &inr(
            "XDIM=4\nYDIM=1\nZDIM=1\nTYPE=float\nPIXSIZE=32 bits\nCPU=pc\n",
            &data,
        ),
        &ImageLimits::default(),
    )
    .unwrap();
    assert_eq!(img.voxels, Voxels::F32(f));
    let d: Vec<f64> = vec![0.5, -1.0];
    let data: Vec<u8> = d.iter().flat_map(|x| x.to_be_bytes()).collect();
    let img = read_inr(
        &inr(
            "XDIM=2\nYDIM=1\nZDIM=1\nTYPE=float\nPIXSIZE=64 bits\nCPU=sgi\n",
            &data,
        ),
        &ImageLimits::default(),
    )
    .unwrap();
    assert_eq!(img.voxels, Voxels::F64(d));
}

#[test]
fn inr_errors() {
    let lim = ImageLimits::default();
    let keys = "XDIM=3\nYDIM=2\nZDIM=2\nTYPE=unsigned fixed\nPIXSIZE=8 bits\nCPU=decm\n";
    let good = inr(keys, &[0; 12]);
    // Header size mismatch, both ways, plain and gzipped.
    let e = err(read_inr(&good[..good.len() - 1], &lim));
    assert_eq!(e.offset, Some(256));
    assert_msg(&e, "truncated");
    let mut long = good.clone();
    long.push(0);
    let e = err(read_inr(&long, &lim));
    assert_msg(&e, "trailing");
    err(read_inr(&gzip(&good[..good.len() - 1]), &lim));
    err(read_inr(&gzip(&long), &lim));
    // Truncated gzip stream.
    let gz = gzip(&good);
    err(read_inr(&gz[..gz.len() - 9], &lim));
    // Unsupported values, each naming its header line.
    for (from, to, line) in [
        ("TYPE=unsigned fixed", "TYPE=complex", 5),
        ("PIXSIZE=8 bits", "PIXSIZE=12 bits", 6),
        ("CPU=decm", "CPU=vax", 7),
        ("ZDIM=2", "ZDIM=0", 4),
        ("ZDIM=2", "ZDIM=two", 4),
    ] {
        let e = err(read_inr(&inr(&keys.replace(from, to), &[0; 12]), &lim));
        assert_eq!(e.line, line, "{to}: {e}");
    }
    let e = err(read_inr(&inr(&format!("{keys}VDIM=3\n"), &[0; 36]), &lim));
    assert_msg(&e, "VDIM");
    let e = err(read_inr(&inr(&format!("{keys}VX=-1\n"), &[0; 12]), &lim));
    assert_msg(&e, "positive");
    err(read_inr(
        &inr("YDIM=2\nTYPE=float\nPIXSIZE=32 bits\n", &[0; 8]),
        &lim,
    ));
    // No closing line; not INR at all.
    let e = err(read_inr(b"#INRIMAGE-4#{\nXDIM=1\n", &lim));
    assert_msg(&e, "##}");
    err(read_inr(b"P5 2 2 255\n", &lim));
    err(read_inr(&gzip(b"P5 2 2 255\n"), &lim));
    // Memory cap: checked from the header before any allocation (the data is tiny).
    let huge = inr(
        "XDIM=100000\nYDIM=100000\nZDIM=100000\nTYPE=float\nPIXSIZE=32 bits\n",
        &[0; 4],
    );
    let e = err(read_inr(&huge, &lim));
    assert_msg(&e, "max_voxels");
    let e = err(read_inr(&gzip(&huge), &lim));
    assert_msg(&e, "max_voxels");
    let small = ImageLimits {
        max_voxels: 11,
        ..ImageLimits::default()
    };
    err(read_inr(&good, &small));
    let small = ImageLimits {
        max_bytes: 11,
        ..ImageLimits::default()
    };
    let e = err(read_inr(&good, &small));
    assert_msg(&e, "max_bytes");
}

#[test]
fn gzip_bomb_is_stopped_at_the_declared_size() {
    let lim = ImageLimits::default();
    // A header declaring 8 voxels followed by 200 MB of zeros: about 200 KB compressed.
    let keys = "XDIM=2\nYDIM=2\nZDIM=2\nTYPE=unsigned fixed\nPIXSIZE=8 bits\n";
    let mut e = GzEncoder::new(Vec::new(), Compression::best());
    e.write_all(&inr(keys, &[0; 8])).unwrap();
    let zeros = vec![0u8; 1 << 20];
    for _ in 0..200 {
        e.write_all(&zeros).unwrap();
    }
    let bomb = e.finish().unwrap();
    assert!(bomb.len() < 1 << 20, "{}", bomb.len());
    let t = std::time::Instant::now();
    let err1 = err(read_inr(&bomb, &lim));
    assert_msg(&err1, "more than");
    // Stopping early is fast: far less than inflating 200 MB.
    assert!(t.elapsed().as_secs_f64() < 0.5, "{:?}", t.elapsed());
    // The same inside NRRD's gzip encoding, and for a gzipped NRRD file.
    let mut e = GzEncoder::new(Vec::new(), Compression::best());
    for _ in 0..200 {
        e.write_all(&zeros).unwrap();
    }
    let data = e.finish().unwrap();
    let file = nrrd(
        "type: uchar\ndimension: 3\nsizes: 2 2 2\nencoding: gzip\n",
        &data,
    );
    let err2 = err(read_nrrd(&file, &lim));
    assert_msg(&err2, "more than");
    let mut e = GzEncoder::new(Vec::new(), Compression::best());
    e.write_all(&nrrd(
        "type: uchar\ndimension: 3\nsizes: 2 2 2\nencoding: raw\n",
        &[0; 8],
    ))
    .unwrap();
    for _ in 0..200 {
        e.write_all(&zeros).unwrap();
    }
    let err3 = err(read_nrrd(&e.finish().unwrap(), &lim));
    assert_msg(&err3, "beyond");
}

#[test]
fn nrrd_raw_gzip_endians_directions_and_origin() {
    let lim = ImageLimits::default();
    let v: Vec<u16> = (0..24).map(|i| i * 1000).collect();
    for (endian, big) in [("little", false), ("big", true)] {
        let data: Vec<u8> = v
            .iter()
            .flat_map(|x| {
                if big {
                    x.to_be_bytes()
                } else {
                    x.to_le_bytes()
                }
            })
            .collect();
        let fields = format!(
            "type: unsigned short\ndimension: 3\nspace: left-posterior-superior\nsizes: 4 3 2\n\
             endian: {endian}\nencoding: raw\nspacings: 0.5 0.75 2\nkinds: domain domain domain\n\
             space origin: (1,2,3)\nfoo:=bar\n"
        );
        let file = nrrd(&fields, &data);
        let img = read_nrrd(&file, &lim).unwrap();
        assert_eq!(img.dims, [4, 3, 2]);
        assert_eq!(img.voxels, Voxels::U16(v.clone()));
        assert_eq!(img.spacing, DVec3::new(0.5, 0.75, 2.0));
        assert_eq!(img.origin, DVec3::new(1.0, 2.0, 3.0));
        assert_eq!(detect_image_format(&file, None), Some(ImageFormat::Nrrd));
        // gzip encoding, and the whole file gzipped.
        let gz = nrrd(
            &fields.replace("encoding: raw", "encoding: gzip"),
            &gzip(&data),
        );
        assert_eq!(read_nrrd(&gz, &lim).unwrap(), img);
        let gz = nrrd(
            &fields.replace("encoding: raw", "encoding: gz"),
            &gzip(&data),
        );
        assert_eq!(read_image(&gz, None).unwrap(), img);
        assert_eq!(read_nrrd(&gzip(&file), &lim).unwrap(), img);
        assert_eq!(
            detect_image_format(&gzip(&file), None),
            Some(ImageFormat::Nrrd)
        );
    }
    // Diagonal space directions; a negative entry flips that axis.
    let data: Vec<u8> = (0..8).collect();
    let fields = "type: uint8\ndimension: 3\nsizes: 2 2 2\nencoding: raw\n\
                  space directions: (0.5,0,0) (0, -2, 0) (0,0,3)\nspace origin: (10, 20, 30)\n";
    let img = read_nrrd(&nrrd(fields, &data), &lim).unwrap();
    assert_eq!(img.spacing, DVec3::new(0.5, 2.0, 3.0));
    assert_eq!(img.origin, DVec3::new(10.0, 18.0, 30.0));
    // Voxel (i, j, k) of the file is at y = 20 - 2 j; after the flip it is voxel (i, 1-j, k).
    assert_eq!(voxels_u8(&img), &[2, 3, 0, 1, 6, 7, 4, 5]);
    // Float, big endian, gzip.
    let f: Vec<f32> = vec![1.5; 8];
    let data: Vec<u8> = f.iter().flat_map(|x| x.to_be_bytes()).collect();
    let img = read_nrrd(
        &nrrd(
            "type: float\ndimension: 3\nsizes: 2 2 2\nendian: big\nencoding: gzip\n",
            &gzip(&data),
        ),
        &lim,
    )
    .unwrap();
    assert_eq!(img.voxels, Voxels::F32(f));
}

#[test]
fn nrrd_errors() {
    let lim = ImageLimits::default();
    let base = "type: short\ndimension: 3\nsizes: 2 2 2\nendian: little\nencoding: raw\n";
    let good = nrrd(base, &[0; 16]);
    read_nrrd(&good, &lim).unwrap();
    // Header size mismatch.
    let e = err(read_nrrd(&good[..good.len() - 2], &lim));
    assert_eq!(e.offset, Some((good.len() - 16) as u64));
    let e = err(read_nrrd(
        &nrrd(
            &base.replace("encoding: raw", "encoding: gzip"),
            &gzip(&[0; 15]),
        ),
        &lim,
    ));
    assert_msg(&e, "truncated");
    // Each unsupported or malformed field names its line (line 1 is NRRD0004, line 2 a comment).
    for (from, to, line, word) in [
        ("type: short", "type: int64", 3, "not supported"),
        ("dimension: 3", "dimension: 4", 4, "3D"),
        ("sizes: 2 2 2", "sizes: 2 2", 5, "three"),
        ("endian: little", "endian: middle", 6, "little or big"),
        ("encoding: raw", "encoding: bzip2", 7, "raw or gzip"),
        (
            "encoding: raw",
            "encoding: raw\ndata file: image.raw",
            8,
            "detached",
        ),
        (
            "encoding: raw",
            "encoding: raw\nspace directions: (1,0.5,0) (0,1,0) (0,0,1)",
            8,
            "axis-aligned",
        ),
        (
            "encoding: raw",
            "encoding: raw\nspace directions: none (1,0,0) (0,1,0)",
            8,
            "none",
        ),
        (
            "encoding: raw",
            "encoding: raw\nspacings: 1 nan 1",
            8,
            "positive",
        ),
        (
            "encoding: raw",
            "encoding: raw\nspace origin: (1,2)",
            8,
            "origin",
        ),
        (
            "encoding: raw",
            "encoding: raw\nbyte skip: 4",
            8,
            "not supported",
        ),
    ] {
        let e = err(read_nrrd(&nrrd(&base.replace(from, to), &[0; 16]), &lim));
        assert_eq!(e.line, line, "{to}: {e}");
        assert_msg(&e, word);
    }
    let e = err(read_nrrd(
        &nrrd(&base.replace("endian: little\n", ""), &[0; 16]),
        &lim,
    ));
    assert_msg(&e, "endian");
    let e = err(read_nrrd(
        &nrrd(
            &base.replace("sizes: 2 2 2", "sizes: 100000 100000 100000"),
            &[0; 16],
        ),
        &lim,
    ));
    assert_msg(&e, "max_voxels");
    // A detached header (no blank line, no data).
    let e = err(read_nrrd(
        b"NRRD0004\ntype: uchar\ndimension: 3\nsizes: 1 1 1\ndata file: x.raw\n",
        &lim,
    ));
    assert_msg(&e, "detached");
    err(read_nrrd(b"NRRDX\n\n", &lim));
    // The generic entry point refuses what it does not recognise.
    let e = err(read_image(b"GIF89a", None));
    assert_msg(&e, "unrecognised");
    let e = err(read_surface(b"\x00\x01binary junk", None));
    assert_msg(&e, "unrecognised");
    let e = err(read_surface(&gzip(b"OFF\n0 0 0\n"), None));
    assert_msg(&e, "gzip");
}

// ---------------------------------------------------------------------------------------
// Real data from CGAL.

fn data(name: &str) -> Vec<u8> {
    std::fs::read(format!("{}/tests/data/{name}", env!("CARGO_MANIFEST_DIR"))).unwrap()
}

/// The `nv nf` of an OFF header.
fn off_counts(bytes: &[u8]) -> (usize, usize) {
    let text = std::str::from_utf8(bytes).unwrap();
    let mut it = text.split_whitespace().skip(1);
    let nv = it.next().unwrap().parse().unwrap();
    let nf = it.next().unwrap().parse().unwrap();
    (nv, nf)
}

fn check_closed_off(name: &str) -> TriangleMesh {
    let bytes = data(name);
    let (nv, nf) = off_counts(&bytes);
    assert_eq!(
        detect_surface_format(&bytes, Some(name)),
        Some(SurfaceFormat::Off)
    );
    let m = read_surface(&bytes, None).unwrap();
    assert_eq!(
        m.vertices.len(),
        nv,
        "{name}: no duplicate vertices to merge"
    );
    assert_eq!(m.triangles.len(), nf, "{name}: all faces are triangles");
    assert!(degenerate_triangles(&m).is_empty());
    assert_closed_oriented(&m);
    println!(
        "{name}: {nv} vertices, {nf} triangles, Euler characteristic {}",
        euler(&m)
    );
    m
}

#[test]
fn elephant_is_closed() {
    let m = check_closed_off("elephant.off");
    assert_eq!((m.vertices.len(), m.triangles.len()), (2775, 5558));
    // Closed, so E = 3F/2: V - E + F = -4, a genus-3 surface (the elephant is not a sphere).
    assert_eq!(euler(&m), -4);
}

#[test]
fn fandisk_is_closed() {
    let m = check_closed_off("fandisk.off");
    assert_eq!((m.vertices.len(), m.triangles.len()), (6475, 12946));
    assert_eq!(euler(&m), 2);
}

#[test]
fn liver_dims_spacing_and_labels() {
    let bytes = data("liver.inr.gz");
    assert_eq!(
        detect_image_format(&bytes, Some("liver.inr.gz")),
        Some(ImageFormat::Inr)
    );
    let img = read_image(&bytes, None).unwrap();
    assert_eq!(img.dims, [438, 353, 165]);
    assert_eq!(img.spacing, DVec3::new(0.617188, 0.617188, 1.33333));
    assert_eq!(img.origin, DVec3::ZERO);
    let v = voxels_u8(&img);
    assert_eq!(v.len(), 438 * 353 * 165);
    let mut hist: BTreeMap<u8, usize> = BTreeMap::new();
    for &x in v {
        *hist.entry(x).or_default() += 1;
    }
    println!("liver.inr.gz labels (label: voxels): {hist:?}");
    for l in [0, 84, 85, 127, 255] {
        assert!(hist.contains_key(&l), "label {l} missing: {hist:?}");
    }
    assert_eq!(hist[&84], 2, "label 84 has 2 voxels");
    assert_eq!(hist.values().sum::<usize>(), v.len());
}

// ---------------------------------------------------------------------------------------
// No input panics.

struct XorShift(u64);

impl XorShift {
    fn next(&mut self) -> u64 {
        let mut x = self.0;
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        self.0 = x;
        x
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

/// Every reader and detector on `bytes`; the results do not matter, only that none panics.
fn read_all(bytes: &[u8]) {
    let lim = ImageLimits {
        max_voxels: 1 << 24,
        max_bytes: 1 << 26,
    };
    let _ = read_off(bytes);
    let _ = read_stl(bytes);
    let _ = read_obj(bytes);
    let _ = read_ply(bytes);
    let _ = read_surface(bytes, None);
    let _ = read_inr(bytes, &lim);
    let _ = read_nrrd(bytes, &lim);
    let _ = read_image_with_limits(bytes, None, &lim);
    let _ = detect_surface_format(bytes, Some("x.stl"));
    let _ = detect_image_format(bytes, Some("x.inr"));
}

#[test]
fn no_reader_panics_on_random_truncated_or_mutated_input() {
    let t = cube_triangles();
    let small_inr = inr(
        "XDIM=3\nYDIM=2\nZDIM=2\nTYPE=signed fixed\nPIXSIZE=16 bits\nCPU=sun\nVX=0.5\n",
        &[7; 24],
    );
    let small_nrrd = nrrd(
        "type: short\ndimension: 3\nsizes: 3 2 2\nendian: big\nencoding: gzip\nspace directions: (1,0,0) (0,-1,0) (0,0,1)\n",
        &gzip(&[7; 24]),
    );
    let samples: Vec<Vec<u8>> = vec![
        off_cube("OFF"),
        off_cube("CNOFF"),
        stl_ascii(&t),
        stl_binary(b"solid x", &t),
        obj_cube(),
        ply_cube(PlyFmt::Ascii, "float", "uchar", "int"),
        ply_cube(PlyFmt::Le, "double", "int", "uint"),
        ply_cube(PlyFmt::Be, "float", "uchar", "ushort"),
        small_inr.clone(),
        gzip(&small_inr),
        nrrd(
            "type: uchar\ndimension: 3\nsizes: 2 2 2\nencoding: raw\n",
            &[1; 8],
        ),
        small_nrrd.clone(),
        gzip(&small_nrrd),
    ];
    let prefixes: [&[u8]; 8] = [
        b"OFF\n",
        b"solid ",
        b"ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n",
        b"ply\nformat ascii 1.0\nelement vertex 2\nproperty double x\nproperty double y\nproperty double z\nend_header\n",
        b"v ",
        b"#INRIMAGE-4#{\n",
        b"NRRD0004\n",
        &[0x1f, 0x8b, 8, 0],
    ];
    let mut rng = XorShift(0x9e37_79b9_7f4a_7c15);
    let mut cases = 0usize;
    let mut run = |bytes: Vec<u8>, what: &str| {
        cases += 1;
        let r = std::panic::catch_unwind(|| read_all(&bytes));
        if r.is_err() {
            panic!(
                "a reader panicked on {what}: {:?}",
                String::from_utf8_lossy(&bytes[..bytes.len().min(400)])
            );
        }
    };
    for round in 0..150 {
        for (s, sample) in samples.iter().enumerate() {
            // A random truncation.
            let cut = rng.below(sample.len() + 1);
            run(sample[..cut].to_vec(), &format!("sample {s} cut at {cut}"));
            // A few random byte changes (digits and separators too, to hit the counts).
            let mut m = sample.clone();
            for _ in 0..1 + rng.below(4) {
                let i = rng.below(m.len());
                m[i] = match rng.below(4) {
                    0 => rng.next() as u8,
                    1 => b"0123456789"[rng.below(10)],
                    2 => b" \n-.e/#"[rng.below(7)],
                    _ => 0xff,
                };
            }
            run(m, &format!("sample {s} mutated (round {round})"));
        }
        // Random bytes, raw and behind a format's opening.
        let len = rng.below(600);
        let noise: Vec<u8> = (0..len).map(|_| rng.next() as u8).collect();
        run(noise.clone(), "random bytes");
        let p = prefixes[rng.below(prefixes.len())];
        run([p, &noise[..]].concat(), "random bytes after a header");
        let text: Vec<u8> = (0..len)
            .map(|_| b"0123456789 \n-.e#/vfOFsolidfacetvertex"[rng.below(37)])
            .collect();
        run([p, &text[..]].concat(), "random text after a header");
    }
    // Every truncation of the small binary files.
    for s in [3usize, 6, 8, 9, 11] {
        for cut in 0..samples[s].len() {
            run(
                samples[s][..cut].to_vec(),
                &format!("sample {s} cut at {cut}"),
            );
        }
    }
    assert!(cases > 3000, "{cases}");
    println!("{cases} inputs, no panic");
}
