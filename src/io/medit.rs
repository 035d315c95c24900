//! Medit `.mesh` (ASCII, version 2) writer, the format CGAL writes: `Vertices` with a
//! reference each, `Triangles` with a patch reference, `Tetrahedra` with a subdomain
//! reference, 1-based indices.

use crate::delaunay::{Triangulation, VertexId, VertexState};
use std::fmt::Write as _;

/// Writes the finite tetrahedra of a triangulation. Every point given to it is written, in
/// input order (vertex `i` is line `i` of `Vertices`), so that ids match the input; the
/// vertex reference is 0 for vertices, 1 for hidden points, 2 for duplicates and 3 for
/// removed points, which no tetrahedron uses. Tetrahedra are positively oriented, with
/// reference 1.
pub fn triangulation_to_medit(t: &Triangulation) -> String {
    let mut s = String::with_capacity(64 * t.num_points() + 48 * t.num_finite_cells());
    s.push_str("MeshVersionFormatted 2\nDimension 3\nVertices\n");
    let _ = writeln!(s, "{}", t.num_points());
    for (i, p) in t.points().iter().enumerate() {
        let r = match t.vertex_state(VertexId(i as u32)) {
            VertexState::Vertex | VertexState::Pending => 0,
            VertexState::Hidden => 1,
            VertexState::Duplicate => 2,
            VertexState::Removed => 3,
        };
        let _ = writeln!(s, "{} {} {} {r}", p.x, p.y, p.z);
    }
    s.push_str("Tetrahedra\n");
    let _ = writeln!(s, "{}", t.num_finite_cells());
    for (_, c) in t.finite_cells() {
        let _ = writeln!(s, "{} {} {} {} 1", c[0] + 1, c[1] + 1, c[2] + 1, c[3] + 1);
    }
    s.push_str("End\n");
    s
}

/// Writes a mesh as Medit `.mesh`: `Vertices` (reference = vertex dimension), `Triangles`
/// (reference = patch id), `Tetrahedra` (reference = subdomain), 1-based.
pub fn mesh_to_medit(m: &crate::mesh::Mesh) -> String {
    let mut s = String::with_capacity(64 * m.num_vertices() + 40 * m.num_tetrahedra() + 32 * m.num_triangles());
    s.push_str("MeshVersionFormatted 2\nDimension 3\nVertices\n");
    let _ = writeln!(s, "{}", m.num_vertices());
    for (i, p) in m.positions.chunks_exact(3).enumerate() {
        let _ = writeln!(s, "{} {} {} {}", p[0], p[1], p[2], m.vertex_dimensions[i]);
    }
    if m.num_triangles() > 0 {
        s.push_str("Triangles\n");
        let _ = writeln!(s, "{}", m.num_triangles());
        for (k, t) in m.triangles.chunks_exact(3).enumerate() {
            let _ = writeln!(s, "{} {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1, m.triangle_labels[k]);
        }
    }
    if m.num_tetrahedra() > 0 {
        s.push_str("Tetrahedra\n");
        let _ = writeln!(s, "{}", m.num_tetrahedra());
        for (k, t) in m.tetrahedra.chunks_exact(4).enumerate() {
            let _ = writeln!(s, "{} {} {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1, t[3] + 1, m.tetrahedron_labels[k]);
        }
    }
    s.push_str("End\n");
    s
}
