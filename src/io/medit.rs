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
    // The protected sharp features: edges with their polyline ids.
    elements(&mut o, "Edges", &m.feature_edges, &m.edge_labels, &[0, 1]);
    elements(&mut o, "Triangles", &m.triangles, &m.triangle_labels, &[0, 1, 2]);
    elements(&mut o, "Tetrahedra", &m.tetrahedra, &m.tetrahedron_labels, &[0, 1, 2, 3]);
    corners(&mut o, m);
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
    elements(&mut o, "EdgesP2", &q.lines3, &m.edge_labels, &[0, 1, 2]);
    elements(&mut o, "TrianglesP2", &q.triangles6, &m.triangle_labels, &[0, 1, 2, 3, 4, 5]);
    elements(&mut o, "TetrahedraP2", &q.tetrahedra10, &m.tetrahedron_labels, &MEDIT_TET10_FROM_GMSH);
    corners(&mut o, m);
    o.str("End\n");
    o.finish()
}

/// A section of elements, left out when there is none: `keyword`, the count, then one line
/// per element of `nodes` (stride `order.len()`, its nodes written in `order`) with its
/// reference from `refs`.
fn elements<W: Write>(o: &mut Out<W>, keyword: &str, nodes: &[u32], refs: &[i32], order: &[usize]) {
    let count = nodes.len() / order.len();
    if count == 0 {
        return;
    }
    o.str(keyword);
    o.nl();
    o.uint(count as u64);
    o.nl();
    let mut line = [0u32; 10];
    for (e, &r) in nodes.chunks_exact(order.len()).zip(refs) {
        for (slot, &k) in line.iter_mut().zip(order) {
            *slot = e[k];
        }
        element(o, &line[..order.len()], r);
    }
}

/// `Corners`: the vertices of dimension 0, left out when there is none.
fn corners<W: Write>(o: &mut Out<W>, m: &Mesh) {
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
