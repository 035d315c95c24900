//! Medit `.mesh` (ASCII, version 2) writer, the format CGAL writes: `Vertices` with a
//! reference each, `Triangles` with a patch reference, `Tetrahedra` with a subdomain
//! reference, 1-based indices.
//!
//! The writers stream into any [`std::io::Write`]; wrap a file in a
//! [`std::io::BufWriter`] (they issue one small write per number).

use crate::delaunay::{Triangulation, VertexId, VertexState};
use crate::mesh::Mesh;
use std::io::{self, Write};

/// Writes the finite tetrahedra of a triangulation. Every point given to it is written, in
/// input order (vertex `i` is line `i` of `Vertices`), so that ids match the input; the
/// vertex reference is 0 for vertices, 1 for hidden points, 2 for duplicates and 3 for
/// removed points, which no tetrahedron uses. Tetrahedra are positively oriented, with
/// reference 1.
///
/// # Errors
/// The first error of `w`.
pub fn write_triangulation_medit<W: Write>(mut w: W, t: &Triangulation) -> io::Result<()> {
    w.write_all(b"MeshVersionFormatted 2\nDimension 3\nVertices\n")?;
    writeln!(w, "{}", t.num_points())?;
    for (i, p) in t.points().iter().enumerate() {
        let r = match t.vertex_state(VertexId(i as u32)) {
            VertexState::Vertex | VertexState::Pending => 0,
            VertexState::Hidden => 1,
            VertexState::Duplicate => 2,
            VertexState::Removed => 3,
        };
        writeln!(w, "{} {} {} {r}", p.x, p.y, p.z)?;
    }
    w.write_all(b"Tetrahedra\n")?;
    writeln!(w, "{}", t.num_finite_cells())?;
    for (_, c) in t.finite_cells() {
        writeln!(w, "{} {} {} {} 1", c[0] + 1, c[1] + 1, c[2] + 1, c[3] + 1)?;
    }
    w.write_all(b"End\n")?;
    w.flush()
}

/// Writes a mesh as Medit `.mesh`: `Vertices` (reference = vertex dimension), `Triangles`
/// (reference = patch id), `Tetrahedra` (reference = subdomain), 1-based. A section with
/// no element is left out.
///
/// Preconditions: the mesh's arrays are consistent (see [`super::check_mesh`]).
///
/// # Errors
/// The first error of `w`.
pub fn write_medit<W: Write>(mut w: W, m: &Mesh) -> io::Result<()> {
    w.write_all(b"MeshVersionFormatted 2\nDimension 3\nVertices\n")?;
    writeln!(w, "{}", m.num_vertices())?;
    for (p, d) in m.positions.chunks_exact(3).zip(&m.vertex_dimensions) {
        writeln!(w, "{} {} {} {d}", p[0], p[1], p[2])?;
    }
    if m.num_triangles() > 0 {
        w.write_all(b"Triangles\n")?;
        writeln!(w, "{}", m.num_triangles())?;
        for (t, l) in m.triangles.chunks_exact(3).zip(&m.triangle_labels) {
            writeln!(w, "{} {} {} {l}", t[0] + 1, t[1] + 1, t[2] + 1)?;
        }
    }
    if m.num_tetrahedra() > 0 {
        w.write_all(b"Tetrahedra\n")?;
        writeln!(w, "{}", m.num_tetrahedra())?;
        for (t, l) in m.tetrahedra.chunks_exact(4).zip(&m.tetrahedron_labels) {
            writeln!(w, "{} {} {} {} {l}", t[0] + 1, t[1] + 1, t[2] + 1, t[3] + 1)?;
        }
    }
    w.write_all(b"End\n")?;
    w.flush()
}
