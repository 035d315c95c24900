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
