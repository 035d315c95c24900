//! OFF and STL writers for the surface triangles of a mesh.

use super::text::Out;
use crate::geometry::construct;
use crate::mesh::Mesh;
use std::io::{self, Write};

/// Writes the boundary and interface triangles as OFF, with only the vertices they use
/// (numbered in order of first use), into `w` (streamed through a 64 KiB buffer).
///
/// Preconditions: `m.positions` and `m.triangles` are consistent (see
/// [`super::check_mesh`]); the other arrays are not read.
///
/// # Errors
/// The first error of `w`.
pub fn write_off<W: Write>(w: W, m: &Mesh) -> io::Result<()> {
    // New numbers in order of first use: one u32 per vertex of the mesh.
    let mut map = vec![u32::MAX; m.num_vertices()];
    let mut n = 0u32;
    for &v in &m.triangles {
        if map[v as usize] == u32::MAX {
            map[v as usize] = n;
            n += 1;
        }
    }
    let mut o = Out::new(w);
    o.str("OFF\n");
    o.uint(n as u64);
    o.sp();
    o.uint(m.num_triangles() as u64);
    o.str(" 0\n");
    // The vertices in their new order: the first use of each, in triangle order.
    let mut next = 0u32;
    for &v in &m.triangles {
        if map[v as usize] == next {
            let p = &m.positions[3 * v as usize..3 * v as usize + 3];
            o.f64(p[0]);
            o.sp();
            o.f64(p[1]);
            o.sp();
            o.f64(p[2]);
            o.nl();
            next += 1;
        }
    }
    for t in m.triangles.chunks_exact(3) {
        o.byte(b'3');
        for &v in t {
            o.sp();
            o.uint(map[v as usize] as u64);
        }
        o.nl();
    }
    o.finish()
}

/// Writes the boundary and interface triangles as binary STL (normals from the vertex
/// order, single precision) into `w`.
///
/// Preconditions: as [`write_off`].
///
/// # Errors
/// The first error of `w`.
pub fn write_stl<W: Write>(w: W, m: &Mesh) -> io::Result<()> {
    let nt = m.num_triangles();
    let mut o = Out::new(w);
    let mut header = [0u8; 84];
    let h = b"binary STL written by delmesh";
    header[..h.len()].copy_from_slice(h);
    header[80..].copy_from_slice(&(nt as u32).to_le_bytes());
    o.bytes(&header);
    let mut rec = [0u8; 50];
    for t in m.triangles.chunks_exact(3) {
        let (a, c, d) = (m.vertex(t[0]), m.vertex(t[1]), m.vertex(t[2]));
        let n = construct::triangle_normal(a, c, d);
        for (j, v) in [n, a, c, d].iter().enumerate() {
            for k in 0..3 {
                let at = 12 * j + 4 * k;
                rec[at..at + 4].copy_from_slice(&(v[k] as f32).to_le_bytes());
            }
        }
        o.bytes(&rec);
    }
    o.finish()
}
