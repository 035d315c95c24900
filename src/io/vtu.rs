//! VTK XML unstructured grid (`.vtu`, ASCII) writer.
//!
//! Cells: the tetrahedra (VTK type 10) followed by the boundary and interface triangles
//! (type 5). Cell data `subdomain` (a tetrahedron's subdomain; a triangle's first side) and
//! `patch` (a triangle's patch id; 0 for tetrahedra); point data `dimension`.

use crate::mesh::Mesh;
use std::io::{self, Write};

/// Writes the mesh as a `.vtu` document into `w` (wrap a file in a `BufWriter`).
///
/// Preconditions: the mesh's arrays are consistent (see [`super::check_mesh`]).
///
/// # Errors
/// The first error of `w`.
pub fn write_vtu<W: Write>(mut w: W, m: &Mesh) -> io::Result<()> {
    let nt = m.num_tetrahedra();
    let nf = m.num_triangles();
    w.write_all(b"<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"0.1\" byte_order=\"LittleEndian\">\n<UnstructuredGrid>\n")?;
    writeln!(w, "<Piece NumberOfPoints=\"{}\" NumberOfCells=\"{}\">", m.num_vertices(), nt + nf)?;
    w.write_all(b"<Points>\n<DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">\n")?;
    for p in m.positions.chunks_exact(3) {
        writeln!(w, "{} {} {}", p[0], p[1], p[2])?;
    }
    w.write_all(b"</DataArray>\n</Points>\n<Cells>\n<DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n")?;
    for t in m.tetrahedra.chunks_exact(4) {
        writeln!(w, "{} {} {} {}", t[0], t[1], t[2], t[3])?;
    }
    for t in m.triangles.chunks_exact(3) {
        writeln!(w, "{} {} {}", t[0], t[1], t[2])?;
    }
    w.write_all(b"</DataArray>\n<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n")?;
    let mut off = 0usize;
    for _ in 0..nt {
        off += 4;
        writeln!(w, "{off}")?;
    }
    for _ in 0..nf {
        off += 3;
        writeln!(w, "{off}")?;
    }
    w.write_all(b"</DataArray>\n<DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">\n")?;
    for _ in 0..nt {
        w.write_all(b"10\n")?;
    }
    for _ in 0..nf {
        w.write_all(b"5\n")?;
    }
    w.write_all(b"</DataArray>\n</Cells>\n<CellData Scalars=\"subdomain\">\n<DataArray type=\"Int32\" Name=\"subdomain\" format=\"ascii\">\n")?;
    for l in &m.tetrahedron_labels {
        writeln!(w, "{l}")?;
    }
    for s in m.triangle_subdomains.chunks_exact(2) {
        writeln!(w, "{}", s[0])?;
    }
    w.write_all(b"</DataArray>\n<DataArray type=\"Int32\" Name=\"patch\" format=\"ascii\">\n")?;
    for _ in 0..nt {
        w.write_all(b"0\n")?;
    }
    for l in &m.triangle_labels {
        writeln!(w, "{l}")?;
    }
    w.write_all(b"</DataArray>\n</CellData>\n<PointData>\n<DataArray type=\"UInt8\" Name=\"dimension\" format=\"ascii\">\n")?;
    for d in &m.vertex_dimensions {
        writeln!(w, "{d}")?;
    }
    w.write_all(b"</DataArray>\n</PointData>\n</Piece>\n</UnstructuredGrid>\n</VTKFile>\n")?;
    w.flush()
}
