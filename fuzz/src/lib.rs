//! Fuzz targets: each takes arbitrary bytes and must not panic; a violated invariant (a
//! reader's output that disagrees with itself, a triangulation that fails `sanity_check`) is
//! a panic too. Each returns a small signature of what happened (an error's message with its
//! numbers stripped, or the kind and size of a success), which the mutation engine uses as
//! its guidance: an input with a new signature joins the pool.
//!
//! Targets: the readers (`off`, `stl`, `obj`, `ply`, `inr`, `nrrd`, `gzip`), the
//! triangulation (`triangulation`: insert / remove / move of arbitrary and near-degenerate
//! points, then `sanity_check`) and the command-line options (`cli_options`). The JavaScript
//! options target is `js_options.mjs` (run by node).

use delmesh::delaunay::{Triangulation, VertexState};
use delmesh::geometry::DVec3;
use delmesh::io::readers::{read_image_with_limits, read_surface, ImageFormat, ImageLimits, SurfaceFormat};
use delmesh::VertexId;

#[allow(dead_code, clippy::all)]
#[path = "../../src/bin/delmesh.rs"]
mod cli;

/// A fuzz target.
pub type Target = fn(&[u8]) -> u64;

/// Every target, by name.
pub const TARGETS: &[(&str, Target)] = &[
    ("off", off),
    ("stl", stl),
    ("obj", obj),
    ("ply", ply),
    ("inr", inr),
    ("nrrd", nrrd),
    ("gzip", gzip),
    ("triangulation", triangulation),
    ("cli_options", cli_options),
];

/// The target called `name`.
pub fn target(name: &str) -> Option<Target> {
    TARGETS.iter().find(|t| t.0 == name).map(|t| t.1)
}

/// FNV-1a of an error message's shape: digits dropped, and everything from the first to the
/// last quote (the input's own text, which may hold quotes itself), at most 80 characters:
/// messages that differ only in what they quote or count are one signature.
fn signature(s: &str) -> u64 {
    let mut t = s.to_string();
    for q in ['\'', '"', '`'] {
        if let (Some(i), Some(j)) = (t.find(q), t.rfind(q)) {
            if j > i {
                t.replace_range(i..=j, "Q");
            }
        }
    }
    let mut h = 0xcbf29ce484222325u64;
    for c in t.chars().filter(|c| !c.is_ascii_digit()).take(80) {
        h = (h ^ c as u64).wrapping_mul(0x100000001b3);
    }
    h
}

/// log2 bucket of a count.
fn bucket(n: usize) -> u64 {
    (usize::BITS - n.leading_zeros()) as u64
}

fn surface(data: &[u8], f: SurfaceFormat) -> u64 {
    match read_surface(data, Some(f)) {
        Err(e) => {
            assert!(!e.message.is_empty(), "an error without a message");
            signature(&e.message)
        }
        Ok(m) => {
            // Face ids: none (a format or file without groups), or one per triangle.
            assert!(m.patches.is_empty() || m.patches.len() == m.triangles.len(), "one patch per triangle, or none");
            for t in &m.triangles {
                for &v in t {
                    assert!((v as usize) < m.vertices.len(), "triangle {t:?} indexes past {} vertices", m.vertices.len());
                }
            }
            1 + bucket(m.vertices.len()) * 64 + bucket(m.triangles.len())
        }
    }
}

/// The OFF reader.
pub fn off(data: &[u8]) -> u64 {
    surface(data, SurfaceFormat::Off)
}

/// The STL reader (ASCII and binary).
pub fn stl(data: &[u8]) -> u64 {
    surface(data, SurfaceFormat::Stl)
}

/// The OBJ reader.
pub fn obj(data: &[u8]) -> u64 {
    surface(data, SurfaceFormat::Obj)
}

/// The PLY reader (ASCII and binary).
pub fn ply(data: &[u8]) -> u64 {
    surface(data, SurfaceFormat::Ply)
}

/// Small limits: a header may ask for anything, the fuzzer's memory is bounded.
const LIMITS: ImageLimits = ImageLimits { max_voxels: 1 << 22, max_bytes: 1 << 25 };

fn image(data: &[u8], f: Option<ImageFormat>) -> u64 {
    match read_image_with_limits(data, f, &LIMITS) {
        Err(e) => {
            assert!(!e.message.is_empty(), "an error without a message");
            signature(&e.message)
        }
        Ok(img) => {
            let n = img.dims[0] * img.dims[1] * img.dims[2];
            assert_eq!(img.voxels.len(), n, "voxel count against dims {:?}", img.dims);
            assert!(img.spacing.is_finite() && img.origin.is_finite(), "spacing {} origin {}", img.spacing, img.origin);
            2 + bucket(n)
        }
    }
}

/// The INR reader.
pub fn inr(data: &[u8]) -> u64 {
    image(data, Some(ImageFormat::Inr))
}

/// The NRRD reader (raw and gzip encodings).
pub fn nrrd(data: &[u8]) -> u64 {
    image(data, Some(ImageFormat::Nrrd))
}

/// Gzip-compressed images (`.inr.gz`; the format detected from the content).
pub fn gzip(data: &[u8]) -> u64 {
    image(data, None)
}

/// Bytes read as a stream of operations on a weighted triangulation.
struct Ops<'a>(&'a [u8]);

impl Ops<'_> {
    fn byte(&mut self) -> Option<u8> {
        let (&b, rest) = self.0.split_first()?;
        self.0 = rest;
        Some(b)
    }

    fn f64(&mut self) -> Option<f64> {
        if self.0.len() < 8 {
            return None;
        }
        let (b, rest) = self.0.split_at(8);
        self.0 = rest;
        Some(f64::from_le_bytes(b.try_into().unwrap()))
    }

    /// A point of a coarse grid (cospherical and coplanar subsets abound), sometimes moved
    /// by a few ulps: the near-degenerate configurations the predicates must get right.
    fn grid_point(&mut self) -> Option<DVec3> {
        let (a, b, c) = (self.byte()?, self.byte()?, self.byte()?);
        let g = |x: u8| (x & 7) as f64 * 0.25;
        let mut p = DVec3::new(g(a), g(b), g(c));
        if a & 0x80 != 0 {
            let k = ((b >> 3) & 3) as usize % 3;
            let ulp = |x: f64| f64::from_bits(x.to_bits() + 1) - x;
            p[k] += ulp(p[k].abs().max(0.25)) * ((c >> 3) as f64 - 16.0);
        }
        Some(p)
    }
}

/// Inserts, removes and moves (weighted) points as the bytes say, then checks the
/// triangulation with `sanity_check` (a failure panics).
pub fn triangulation(data: &[u8]) -> u64 {
    let mut ops = Ops(data);
    let mut t = Triangulation::new();
    let mut verts: Vec<VertexId> = Vec::new();
    let mut sig = 0u64;
    let mut steps = 0;
    while let Some(op) = ops.byte() {
        steps += 1;
        if steps > 200 {
            break;
        }
        let weight = |ops: &mut Ops, on: bool| -> Option<f64> {
            Some(if on { (ops.byte()? as f64) * (0.25f64 * 0.25 / 255.0) } else { 0.0 })
        };
        let r = match op % 5 {
            0 | 1 => {
                let Some(p) = ops.grid_point() else { break };
                let Some(w) = weight(&mut ops, op & 0x10 != 0) else { break };
                t.insert_weighted(p, w, None).map(|ins| {
                    if let delmesh::delaunay::Insertion::Inserted(v) = ins {
                        verts.push(v);
                    }
                })
            }
            2 => {
                // Arbitrary doubles: NaN, infinities, huge and tiny values are errors or
                // points like any other.
                let (Some(x), Some(y), Some(z)) = (ops.f64(), ops.f64(), ops.f64()) else { break };
                t.insert(DVec3::new(x, y, z), None).map(|ins| {
                    if let delmesh::delaunay::Insertion::Inserted(v) = ins {
                        verts.push(v);
                    }
                })
            }
            3 => {
                let Some(i) = ops.byte() else { break };
                if verts.is_empty() {
                    continue;
                }
                let v = verts[i as usize % verts.len()];
                t.remove(v)
            }
            _ => {
                let Some(i) = ops.byte() else { break };
                let Some(p) = ops.grid_point() else { break };
                if verts.is_empty() {
                    continue;
                }
                let v = verts[i as usize % verts.len()];
                t.move_vertex(v, p).map(drop)
            }
        };
        // Which operations failed, and how (a coarse signature: the set of outcomes).
        sig |= match r {
            Ok(()) => 1 << (op % 5),
            Err(e) => 1 << (5 + signature(&e.to_string()) % 11),
        };
        verts.retain(|&v| t.vertex_state(v) == VertexState::Vertex);
    }
    if let Err(e) = t.sanity_check() {
        panic!("sanity_check failed after {steps} operations: {e}");
    }
    sig | (bucket(t.num_vertices()) << 16)
}

/// The command line's flags, parsed and checked without running (arguments: the bytes
/// split at NUL and newline, as UTF-8 with replacement).
pub fn cli_options(data: &[u8]) -> u64 {
    let args: Vec<String> = data
        .split(|&b| b == 0 || b == b'\n')
        .map(|a| String::from_utf8_lossy(a).into_owned())
        .collect();
    match cli::check_command_line(args) {
        Ok(()) => 1,
        Err(cli::UsageError(m)) => {
            assert!(!m.is_empty(), "a usage error without a message");
            signature(&m)
        }
    }
}
