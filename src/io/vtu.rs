//! VTK XML unstructured grid (`.vtu`, ASCII) writer.
//!
//! Cells: the tetrahedra (VTK type 10) followed by the boundary and interface triangles
//! (type 5). Cell data `subdomain` (a tetrahedron's subdomain; a triangle's first side) and
//! `patch` (a triangle's patch id; 0 for tetrahedra); point data `dimension`. When the input
//! names patches or subdomains, field data holds one `Int32` array per name, named by it, with
//! the id and the dimension (`[id, 2]` for a patch, `[id, 3]` for a subdomain: meshio's
//! `field_data` convention, as it reads gmsh's physical names); names are made unique as in
//! the MSH writer ([`crate::mesh::group_names`]).

use super::text::Out;
use crate::mesh::Mesh;
use std::io::{self, Write};

/// Writes the mesh as a `.vtu` document into `w` (streamed through a 64 KiB buffer).
///
/// Preconditions: the mesh's arrays are consistent (see [`super::check_mesh`]).
///
/// # Errors
/// The first error of `w`.
pub fn write_vtu<W: Write>(w: W, m: &Mesh) -> io::Result<()> {
    let nt = m.num_tetrahedra();
    let nf = m.num_triangles();
    // Feature edges as line cells (VTK_LINE), after the triangles.
    let ne = m.num_feature_edges();
    let mut o = Out::new(w);
    o.str("<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"0.1\" byte_order=\"LittleEndian\">\n<UnstructuredGrid>\n");
    field_data(&mut o, m);
    o.str("<Piece NumberOfPoints=\"");
    o.uint(m.num_vertices() as u64);
    o.str("\" NumberOfCells=\"");
    o.uint((nt + nf + ne) as u64);
    o.str("\">\n");
    o.str("<Points>\n<DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">\n");
    for p in m.positions.chunks_exact(3) {
        o.f64(p[0]);
        o.sp();
        o.f64(p[1]);
        o.sp();
        o.f64(p[2]);
        o.nl();
    }
    o.str("</DataArray>\n</Points>\n<Cells>\n<DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n");
    for t in m.tetrahedra.chunks_exact(4).chain(m.triangles.chunks_exact(3)).chain(m.feature_edges.chunks_exact(2)) {
        for (i, &x) in t.iter().enumerate() {
            if i > 0 {
                o.sp();
            }
            o.uint(x as u64);
        }
        o.nl();
    }
    cells_and_data(&mut o, m, [4, 3, 2], ["10\n", "5\n", "3\n"], &[]);
    o.finish()
}

/// The part both writers share after the connectivity: the cells' offsets and types (`nodes`
/// and `types` per cell kind: tetrahedra, triangles, feature edges), the cell data
/// `subdomain`, `patch` and `polyline`, and the point data `dimension` of the vertices then
/// of `extra_dims` (the edge nodes of a second-order mesh).
fn cells_and_data<W: Write>(o: &mut Out<W>, m: &Mesh, nodes: [u64; 3], types: [&str; 3], extra_dims: &[u8]) {
    let (nt, nf, ne) = (m.num_tetrahedra(), m.num_triangles(), m.num_feature_edges());
    o.str("</DataArray>\n<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n");
    let mut off = 0u64;
    for k in 0..nt + nf + ne {
        off += if k < nt {
            nodes[0]
        } else if k < nt + nf {
            nodes[1]
        } else {
            nodes[2]
        };
        o.uint(off);
        o.nl();
    }
    o.str("</DataArray>\n<DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">\n");
    for _ in 0..nt {
        o.str(types[0]);
    }
    for _ in 0..nf {
        o.str(types[1]);
    }
    for _ in 0..ne {
        o.str(types[2]);
    }
    o.str("</DataArray>\n</Cells>\n<CellData Scalars=\"subdomain\">\n<DataArray type=\"Int32\" Name=\"subdomain\" format=\"ascii\">\n");
    for &x in m.tetrahedron_labels.iter().chain(m.triangle_subdomains.iter().step_by(2)) {
        o.int(x as i64);
        o.nl();
    }
    for _ in 0..ne {
        o.str("0\n");
    }
    o.str("</DataArray>\n<DataArray type=\"Int32\" Name=\"patch\" format=\"ascii\">\n");
    for _ in 0..nt {
        o.str("0\n");
    }
    for &x in &m.triangle_labels {
        o.int(x as i64);
        o.nl();
    }
    for _ in 0..ne {
        o.str("0\n");
    }
    if ne > 0 {
        // The polyline id of each feature edge (0 for the other cells).
        o.str("</DataArray>\n<DataArray type=\"Int32\" Name=\"polyline\" format=\"ascii\">\n");
        for _ in 0..nt + nf {
            o.str("0\n");
        }
        for &x in &m.edge_labels {
            o.int(x as i64);
            o.nl();
        }
    }
    o.str("</DataArray>\n</CellData>\n<PointData>\n<DataArray type=\"UInt8\" Name=\"dimension\" format=\"ascii\">\n");
    for &d in m.vertex_dimensions.iter().chain(extra_dims) {
        o.uint(d as u64);
        o.nl();
    }
    o.str("</DataArray>\n</PointData>\n</Piece>\n</UnstructuredGrid>\n</VTKFile>\n");
}

/// The names of the patches and subdomains the input names, as field data (see the module
/// documentation); nothing without names.
fn field_data<W: Write>(o: &mut Out<W>, m: &Mesh) {
    if m.patch_names.is_empty() && m.subdomain_names.is_empty() {
        return;
    }
    let mut taken = Default::default();
    let ids = |names: &[(i32, String)]| names.iter().map(|(i, _)| *i).collect::<Vec<i32>>();
    let (p, s) = (ids(&m.patch_names), ids(&m.subdomain_names));
    let pn = crate::mesh::group_names(&p, &m.patch_names, "patch", &mut taken);
    let sn = crate::mesh::group_names(&s, &m.subdomain_names, "subdomain", &mut taken);
    o.str("<FieldData>\n");
    for (dim, ids, names) in [(2, &p, &pn), (3, &s, &sn)] {
        for (&id, name) in ids.iter().zip(names) {
            o.str("<DataArray type=\"Int32\" Name=\"");
            o.str(&xml_escape(name));
            o.str("\" NumberOfTuples=\"2\" format=\"ascii\">\n");
            o.int(id as i64);
            o.sp();
            o.int(dim);
            o.str("\n</DataArray>\n");
        }
    }
    o.str("</FieldData>\n");
}

/// `s` with the characters XML attributes cannot hold as such escaped.
fn xml_escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c => out.push(c),
        }
    }
    out
}

/// VTK's node order of the quadratic tetrahedron (type 24): corners, then the edges (0,1),
/// (1,2), (2,0), (0,3), (1,3), (2,3); as indices into Gmsh's order
/// ([`crate::elevate::TET10_EDGES`]).
const VTK_TET10_FROM_GMSH: [usize; 10] = [0, 1, 2, 3, 4, 5, 6, 7, 9, 8];

/// Writes a second-order mesh as `.vtu`: points = the mesh's vertices, then the edge nodes of
/// `q`; cells = quadratic tetrahedra (VTK type 24), quadratic triangles (22: corners, then the
/// nodes of edges (0,1), (1,2), (2,0)) and the feature edges as quadratic edges (21: ends,
/// then the edge node); the same cell and point data as [`write_vtu`] (`dimension` of an
/// edge node: 1 on a feature curve, 2 on a surface, 3 inside) and the names' field data.
///
/// Preconditions: `q` is [`crate::elevate::elevate`]'s result for `m`.
///
/// # Errors
/// The first error of `w`.
pub fn write_vtu_order2<W: Write>(w: W, m: &Mesh, q: &crate::elevate::Order2) -> io::Result<()> {
    let (nt, nf, ne) = (m.num_tetrahedra(), m.num_triangles(), m.num_feature_edges());
    let mut o = Out::new(w);
    o.str("<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"0.1\" byte_order=\"LittleEndian\">\n<UnstructuredGrid>\n");
    field_data(&mut o, m);
    o.str("<Piece NumberOfPoints=\"");
    o.uint((m.num_vertices() + q.num_edge_nodes()) as u64);
    o.str("\" NumberOfCells=\"");
    o.uint((nt + nf + ne) as u64);
    o.str("\">\n");
    o.str("<Points>\n<DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">\n");
    for p in m.positions.chunks_exact(3).chain(q.edge_nodes.chunks_exact(3)) {
        o.f64(p[0]);
        o.sp();
        o.f64(p[1]);
        o.sp();
        o.f64(p[2]);
        o.nl();
    }
    o.str("</DataArray>\n</Points>\n<Cells>\n<DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n");
    let line = |o: &mut Out<W>, v: &mut dyn Iterator<Item = u32>| {
        for (i, x) in v.enumerate() {
            if i > 0 {
                o.sp();
            }
            o.uint(x as u64);
        }
        o.nl();
    };
    for t in q.tetrahedra10.chunks_exact(10) {
        line(&mut o, &mut VTK_TET10_FROM_GMSH.iter().map(|&k| t[k]));
    }
    for t in q.triangles6.chunks_exact(6).chain(q.lines3.chunks_exact(3)) {
        line(&mut o, &mut t.iter().copied());
    }
    cells_and_data(&mut o, m, [10, 6, 3], ["24\n", "22\n", "21\n"], &q.edge_dimensions);
    o.finish()
}
