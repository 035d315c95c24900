//! Medit `.mesh` (ASCII, version 2) writer, the format CGAL writes: `Vertices` with a
//! reference each, `Triangles` with a patch reference, `Tetrahedra` with a subdomain
//! reference, 1-based indices.
//!
//! The writers stream into any [`std::io::Write`] through a 64 KiB buffer of their own
//! (a `BufWriter` around a file costs nothing more).

use super::text::Out;
use crate::delaunay::{Triangulation, VertexId, VertexState};
use crate::elevate::Order2;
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
pub fn write_triangulation_medit<W: Write>(w: W, t: &Triangulation) -> io::Result<()> {
    let mut o = Out::new(w);
    o.str("MeshVersionFormatted 2\nDimension 3\nVertices\n");
    o.uint(t.num_points() as u64);
    o.nl();
    for (i, p) in t.points().iter().enumerate() {
        let r = match t.vertex_state(VertexId(i as u32)) {
            VertexState::Vertex | VertexState::Pending => 0,
            VertexState::Hidden => 1,
            VertexState::Duplicate => 2,
            VertexState::Removed => 3,
        };
        vertex(&mut o, [p.x, p.y, p.z], r);
    }
    o.str("Tetrahedra\n");
    o.uint(t.num_finite_cells() as u64);
    o.nl();
    for (_, c) in t.finite_cells() {
        element(&mut o, &c, 1);
    }
    o.str("End\n");
    o.finish()
}

/// Writes a mesh as Medit `.mesh`: `Vertices` (reference = vertex dimension), `Triangles`
/// (reference = patch id), `Tetrahedra` (reference = subdomain), 1-based. A section with
/// no element is left out.
///
/// Preconditions: the mesh's arrays are consistent (see [`super::check_mesh`]).
///
/// # Errors
/// The first error of `w`.
pub fn write_medit<W: Write>(w: W, m: &Mesh) -> io::Result<()> {
    let mut o = Out::new(w);
    o.str("MeshVersionFormatted 2\nDimension 3\nVertices\n");
    o.uint(m.num_vertices() as u64);
    o.nl();
    for (p, &d) in m.positions.chunks_exact(3).zip(&m.vertex_dimensions) {
        vertex(&mut o, [p[0], p[1], p[2]], d as i64);
    }
    if m.num_feature_edges() > 0 {
        // The protected sharp features: edges with their polyline ids.
        o.str("Edges\n");
        o.uint(m.num_feature_edges() as u64);
        o.nl();
        for (e, &r) in m.feature_edges.chunks_exact(2).zip(&m.edge_labels) {
            element(&mut o, e, r);
        }
    }
    if m.num_triangles() > 0 {
        o.str("Triangles\n");
        o.uint(m.num_triangles() as u64);
        o.nl();
        for (t, &r) in m.triangles.chunks_exact(3).zip(&m.triangle_labels) {
            element(&mut o, t, r);
        }
    }
    if m.num_tetrahedra() > 0 {
        o.str("Tetrahedra\n");
        o.uint(m.num_tetrahedra() as u64);
        o.nl();
        for (t, &r) in m.tetrahedra.chunks_exact(4).zip(&m.tetrahedron_labels) {
            element(&mut o, t, r);
        }
    }
    let corners = m.num_corners();
    if corners > 0 {
        o.str("Corners\n");
        o.uint(corners as u64);
        o.nl();
        for (i, &d) in m.vertex_dimensions.iter().enumerate() {
            if d == 0 {
                o.uint(i as u64 + 1);
                o.nl();
            }
        }
    }
    o.str("End\n");
    o.finish()
}

/// Libmeshb's (and Medit's) node order of the P2 tetrahedron's edges: `(0,1) (1,2) (2,0)
/// (0,3) (1,3) (2,3)`, as indices into Gmsh's order ([`crate::elevate::TET10_EDGES`]).
const MEDIT_TET10_FROM_GMSH: [usize; 10] = [0, 1, 2, 3, 4, 5, 6, 7, 9, 8];

/// Writes a second-order mesh as Medit `.mesh`: `Vertices` (the mesh's vertices, then the
/// edge nodes of `q`; reference = dimension), `EdgesP2` (feature edges: ends, then the edge
/// node; reference = polyline id), `TrianglesP2` (corners, then the nodes of edges (0,1),
/// (1,2), (2,0); reference = patch id), `TetrahedraP2` (corners, then the nodes of edges
/// (0,1), (1,2), (2,0), (0,3), (1,3), (2,3); reference = subdomain), `Corners`; 1-based.
///
/// Preconditions: `q` is [`crate::elevate::elevate`]'s result for `m`.
///
/// # Errors
/// The first error of `w`.
pub fn write_medit_order2<W: Write>(w: W, m: &Mesh, q: &Order2) -> io::Result<()> {
    let mut o = Out::new(w);
    o.str("MeshVersionFormatted 2\nDimension 3\nVertices\n");
    o.uint((m.num_vertices() + q.num_edge_nodes()) as u64);
    o.nl();
    for (p, &d) in m.positions.chunks_exact(3).zip(&m.vertex_dimensions) {
        vertex(&mut o, [p[0], p[1], p[2]], d as i64);
    }
    for (p, &d) in q.edge_nodes.chunks_exact(3).zip(&q.edge_dimensions) {
        vertex(&mut o, [p[0], p[1], p[2]], d as i64);
    }
    if m.num_feature_edges() > 0 {
        o.str("EdgesP2\n");
        o.uint(m.num_feature_edges() as u64);
        o.nl();
        for (e, &r) in q.lines3.chunks_exact(3).zip(&m.edge_labels) {
            element(&mut o, e, r);
        }
    }
    if m.num_triangles() > 0 {
        o.str("TrianglesP2\n");
        o.uint(m.num_triangles() as u64);
        o.nl();
        for (t, &r) in q.triangles6.chunks_exact(6).zip(&m.triangle_labels) {
            element(&mut o, t, r);
        }
    }
    if m.num_tetrahedra() > 0 {
        o.str("TetrahedraP2\n");
        o.uint(m.num_tetrahedra() as u64);
        o.nl();
        for (t, &r) in q.tetrahedra10.chunks_exact(10).zip(&m.tetrahedron_labels) {
            element(&mut o, &MEDIT_TET10_FROM_GMSH.map(|k| t[k]), r);
        }
    }
    let corners = m.num_corners();
    if corners > 0 {
        o.str("Corners\n");
        o.uint(corners as u64);
        o.nl();
        for (i, &d) in m.vertex_dimensions.iter().enumerate() {
            if d == 0 {
                o.uint(i as u64 + 1);
                o.nl();
            }
        }
    }
    o.str("End\n");
    o.finish()
}

/// A vertex line: `x y z reference`.
#[inline]
fn vertex<W: Write>(o: &mut Out<W>, p: [f64; 3], r: i64) {
    for x in p {
        o.f64(x);
        o.sp();
    }
    o.int(r);
    o.nl();
}

/// An element line: its 0-based vertices written 1-based, then its reference.
#[inline]
fn element<W: Write>(o: &mut Out<W>, v: &[u32], r: i32) {
    for &x in v {
        o.uint(x as u64 + 1);
        o.sp();
    }
    o.int(r as i64);
    o.nl();
}
