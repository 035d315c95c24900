//! VTK XML unstructured grid (`.vtu`, ASCII) writer.
//!
//! Cells: the tetrahedra (VTK type 10) followed by the boundary and interface triangles
//! (type 5). Cell data `subdomain` (a tetrahedron's subdomain; a triangle's first side) and
//! `patch` (a triangle's patch id; 0 for tetrahedra); point data `dimension`.

use crate::mesh::Mesh;
use std::fmt::Write as _;

/// The mesh as a `.vtu` document.
pub fn mesh_to_vtu(m: &Mesh) -> String {
    let nt = m.num_tetrahedra();
    let nf = m.num_triangles();
    let mut s = String::with_capacity(48 * m.num_vertices() + 64 * (nt + nf));
    s.push_str("<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"0.1\" byte_order=\"LittleEndian\">\n<UnstructuredGrid>\n");
    let _ = writeln!(s, "<Piece NumberOfPoints=\"{}\" NumberOfCells=\"{}\">", m.num_vertices(), nt + nf);
    s.push_str("<Points>\n<DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">\n");
    for p in m.positions.chunks_exact(3) {
        let _ = writeln!(s, "{} {} {}", p[0], p[1], p[2]);
    }
    s.push_str("</DataArray>\n</Points>\n<Cells>\n<DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n");
    for t in m.tetrahedra.chunks_exact(4) {
        let _ = writeln!(s, "{} {} {} {}", t[0], t[1], t[2], t[3]);
    }
    for t in m.triangles.chunks_exact(3) {
        let _ = writeln!(s, "{} {} {}", t[0], t[1], t[2]);
    }
    s.push_str("</DataArray>\n<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n");
    let mut off = 0usize;
    for _ in 0..nt {
        off += 4;
        let _ = writeln!(s, "{off}");
    }
    for _ in 0..nf {
        off += 3;
        let _ = writeln!(s, "{off}");
    }
    s.push_str("</DataArray>\n<DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">\n");
    for _ in 0..nt {
        s.push_str("10\n");
    }
    for _ in 0..nf {
        s.push_str("5\n");
    }
    s.push_str("</DataArray>\n</Cells>\n<CellData Scalars=\"subdomain\">\n<DataArray type=\"Int32\" Name=\"subdomain\" format=\"ascii\">\n");
    for l in &m.tetrahedron_labels {
        let _ = writeln!(s, "{l}");
    }
    for k in 0..nf {
        let _ = writeln!(s, "{}", m.triangle_subdomains[2 * k]);
    }
    s.push_str("</DataArray>\n<DataArray type=\"Int32\" Name=\"patch\" format=\"ascii\">\n");
    for _ in 0..nt {
        s.push_str("0\n");
    }
    for l in &m.triangle_labels {
        let _ = writeln!(s, "{l}");
    }
    s.push_str("</DataArray>\n</CellData>\n<PointData>\n<DataArray type=\"UInt8\" Name=\"dimension\" format=\"ascii\">\n");
    for d in &m.vertex_dimensions {
        let _ = writeln!(s, "{d}");
    }
    s.push_str("</DataArray>\n</PointData>\n</Piece>\n</UnstructuredGrid>\n</VTKFile>\n");
    s
}
