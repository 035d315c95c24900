//! OFF and STL writers for the surface triangles of a mesh.

use crate::geometry::construct;
use crate::mesh::Mesh;
use std::fmt::Write as _;

/// The boundary and interface triangles as OFF (only the vertices they use).
pub fn mesh_to_off(m: &Mesh) -> String {
    let (pts, tris) = surface_only(m);
    let mut s = String::with_capacity(48 * pts.len() + 24 * tris.len());
    let _ = writeln!(s, "OFF\n{} {} 0", pts.len() / 3, tris.len() / 3);
    for p in pts.chunks_exact(3) {
        let _ = writeln!(s, "{} {} {}", p[0], p[1], p[2]);
    }
    for t in tris.chunks_exact(3) {
        let _ = writeln!(s, "3 {} {} {}", t[0], t[1], t[2]);
    }
    s
}

/// The boundary and interface triangles as binary STL.
pub fn mesh_to_stl(m: &Mesh) -> Vec<u8> {
    let nt = m.num_triangles();
    let mut b = Vec::with_capacity(84 + 50 * nt);
    let mut header = [0u8; 80];
    let h = b"binary STL written by delmesh";
    header[..h.len()].copy_from_slice(h);
    b.extend_from_slice(&header);
    b.extend_from_slice(&(nt as u32).to_le_bytes());
    for t in m.triangles.chunks_exact(3) {
        let (a, c, d) = (m.vertex(t[0]), m.vertex(t[1]), m.vertex(t[2]));
        let n = construct::triangle_normal(a, c, d);
        for v in [n, a, c, d] {
            for k in 0..3 {
                b.extend_from_slice(&(v[k] as f32).to_le_bytes());
            }
        }
        b.extend_from_slice(&0u16.to_le_bytes());
    }
    b
}

/// Positions and triangles restricted to the vertices the triangles use.
fn surface_only(m: &Mesh) -> (Vec<f64>, Vec<u32>) {
    let mut map = vec![u32::MAX; m.num_vertices()];
    let mut pts = Vec::new();
    let mut tris = Vec::with_capacity(m.triangles.len());
    for &v in &m.triangles {
        if map[v as usize] == u32::MAX {
            map[v as usize] = (pts.len() / 3) as u32;
            pts.extend_from_slice(&m.positions[3 * v as usize..3 * v as usize + 3]);
        }
        tris.push(map[v as usize]);
    }
    (pts, tris)
}
