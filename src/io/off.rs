//! OFF and STL writers for the surface triangles of a mesh.

use crate::geometry::construct;
use crate::mesh::Mesh;
use std::io::{self, Write};

/// Writes the boundary and interface triangles as OFF, with only the vertices they use
/// (numbered in order of first use), into `w` (wrap a file in a `BufWriter`).
///
/// Preconditions: `m.positions` and `m.triangles` are consistent (see
/// [`super::check_mesh`]); the other arrays are not read.
///
/// # Errors
/// The first error of `w`.
pub fn write_off<W: Write>(mut w: W, m: &Mesh) -> io::Result<()> {
    // New numbers in order of first use: one u32 per vertex of the mesh.
    let mut map = vec![u32::MAX; m.num_vertices()];
    let mut n = 0u32;
    for &v in &m.triangles {
        if map[v as usize] == u32::MAX {
            map[v as usize] = n;
            n += 1;
        }
    }
    writeln!(w, "OFF\n{n} {} 0", m.num_triangles())?;
    // The vertices in their new order: the first use of each, in triangle order.
    let mut next = 0u32;
    for &v in &m.triangles {
        if map[v as usize] == next {
            let p = &m.positions[3 * v as usize..3 * v as usize + 3];
            writeln!(w, "{} {} {}", p[0], p[1], p[2])?;
            next += 1;
        }
    }
    for t in m.triangles.chunks_exact(3) {
        writeln!(w, "3 {} {} {}", map[t[0] as usize], map[t[1] as usize], map[t[2] as usize])?;
    }
    w.flush()
}

/// Writes the boundary and interface triangles as binary STL (normals from the vertex
/// order, single precision) into `w`.
///
/// Preconditions: as [`write_off`].
///
/// # Errors
/// The first error of `w`.
pub fn write_stl<W: Write>(mut w: W, m: &Mesh) -> io::Result<()> {
    let nt = m.num_triangles();
    let mut header = [0u8; 84];
    let h = b"binary STL written by delmesh";
    header[..h.len()].copy_from_slice(h);
    header[80..].copy_from_slice(&(nt as u32).to_le_bytes());
    w.write_all(&header)?;
    let mut rec = [0u8; 50];
    for t in m.triangles.chunks_exact(3) {
        let (a, c, d) = (m.vertex(t[0]), m.vertex(t[1]), m.vertex(t[2]));
        let n = construct::triangle_normal(a, c, d);
        for (j, v) in [n, a, c, d].iter().enumerate() {
            for k in 0..3 {
                let o = 12 * j + 4 * k;
                rec[o..o + 4].copy_from_slice(&(v[k] as f32).to_le_bytes());
            }
        }
        w.write_all(&rec)?;
    }
    w.flush()
}
