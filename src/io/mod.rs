//! Readers and writers.
//!
//! Every reader returns a typed [`ReadError`] naming the line (text formats) or byte offset
//! (binary formats) of malformed input; none panics.
//!
//! Every writer streams into an [`std::io::Write`] (wrap a file in a
//! [`std::io::BufWriter`]) from the [`Mesh`](crate::mesh::Mesh) it writes: no whole file is
//! built in memory. Medit `.mesh` ([`medit`]), VTU ([`vtu`]), OFF and binary STL ([`off`]),
//! Gmsh MSH 4.1 ASCII and binary ([`msh`]).

pub mod medit;
pub mod msh;
pub mod output;
pub mod off;
pub mod readers;
mod text;
pub mod vtu;
pub mod xyz;

use std::fmt;

/// A malformed input file.
#[derive(Clone, Debug, PartialEq)]
pub struct ReadError {
    /// The format being read, e.g. `"xyz"`.
    pub format: &'static str,
    /// 1-based line number for text formats, 0 when not applicable.
    pub line: usize,
    /// Byte offset for binary formats, when known.
    pub offset: Option<u64>,
    /// What is wrong and how to fix it.
    pub message: String,
}

impl ReadError {
    /// An error at a 1-based line of a text file.
    pub fn at_line(format: &'static str, line: usize, message: impl Into<String>) -> Self {
        ReadError {
            format,
            line,
            offset: None,
            message: message.into(),
        }
    }
}

impl fmt::Display for ReadError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match (self.line, self.offset) {
            (0, Some(o)) => write!(f, "{} file, byte {o}: {}", self.format, self.message),
            (0, None) => write!(f, "{} file: {}", self.format, self.message),
            (l, _) => write!(f, "{} file, line {l}: {}", self.format, self.message),
        }
    }
}

impl std::error::Error for ReadError {}

/// Checks that a mesh's arrays agree with each other, as the writers assume: strides
/// (positions 3, tetrahedra 4, triangles 3, triangle sides 2), one label per element, one
/// dimension per vertex, every index a vertex. With `surface` (for the OFF and STL writers,
/// which read positions and triangles only), `vertex_dimensions`, `tetrahedron_labels`,
/// `triangle_subdomains` and `triangle_labels` may be left empty.
///
/// # Errors
/// A message naming the first array that disagrees and how.
pub fn check_mesh(m: &crate::mesh::Mesh, surface: bool) -> Result<(), String> {
    let stride = |name: &str, len: usize, k: usize| -> Result<(), String> {
        if len % k != 0 {
            return Err(format!("{name}: {len} values, not a multiple of {k} (stride {k})"));
        }
        Ok(())
    };
    stride("positions", m.positions.len(), 3)?;
    stride("tetrahedra", m.tetrahedra.len(), 4)?;
    stride("triangles", m.triangles.len(), 3)?;
    let nv = m.num_vertices();
    let per = |name: &str, len: usize, want: usize, of: &str| -> Result<(), String> {
        if len != want {
            return Err(format!("{name}: {len} values for {want} {of} (one each)"));
        }
        Ok(())
    };
    if !(surface && m.vertex_dimensions.is_empty()) {
        per("vertex dimensions", m.vertex_dimensions.len(), nv, "vertices")?;
    }
    if !(surface && m.tetrahedron_labels.is_empty()) {
        per("tetrahedron labels", m.tetrahedron_labels.len(), m.num_tetrahedra(), "tetrahedra")?;
    }
    if !(surface && m.triangle_labels.is_empty()) {
        per("triangle labels", m.triangle_labels.len(), m.num_triangles(), "triangles")?;
    }
    if !(surface && m.triangle_subdomains.is_empty()) && m.triangle_subdomains.len() != 2 * m.num_triangles() {
        return Err(format!(
            "triangle subdomains: {} values for {} triangles (2 each)",
            m.triangle_subdomains.len(),
            m.num_triangles()
        ));
    }
    stride("feature edges", m.feature_edges.len(), 2)?;
    per("edge labels", m.edge_labels.len(), m.num_feature_edges(), "feature edges")?;
    for (name, a) in [("tetrahedra", &m.tetrahedra), ("triangles", &m.triangles), ("feature edges", &m.feature_edges)] {
        if let Some((i, &v)) = a.iter().enumerate().find(|(_, &v)| v as usize >= nv) {
            return Err(format!("{name}[{i}] = {v} is not a vertex (there are {nv})"));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::Mesh;

    fn tet() -> Mesh {
        Mesh {
            positions: vec![0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
            vertex_dimensions: vec![2; 4],
            tetrahedra: vec![0, 1, 2, 3],
            tetrahedron_labels: vec![1],
            triangles: vec![0, 2, 1],
            triangle_subdomains: vec![1, 0],
            triangle_labels: vec![1],
            ..Default::default()
        }
    }

    #[test]
    fn check_mesh_names_the_first_inconsistent_array() {
        assert_eq!(check_mesh(&tet(), false), Ok(()));
        assert_eq!(check_mesh(&Mesh::default(), false), Ok(()));
        // Each case breaks one array of the tetrahedron and names the message.
        type Break = fn(&mut Mesh);
        let cases: [(Break, &str); 6] = [
            (|m| m.positions.push(1.0), "positions: 13 values, not a multiple of 3"),
            (|m| m.tetrahedra.push(1), "tetrahedra: 5 values"),
            (|m| m.vertex_dimensions.pop().map(drop).unwrap_or(()), "vertex dimensions: 3 values for 4 vertices"),
            (|m| m.triangle_labels.clear(), "triangle labels: 0 values for 1 triangles"),
            (|m| m.triangle_subdomains.push(3), "triangle subdomains: 3 values for 1 triangles"),
            (|m| m.triangles[2] = 4, "triangles[2] = 4 is not a vertex (there are 4)"),
        ];
        for (f, want) in cases {
            let mut m = tet();
            f(&mut m);
            let e = check_mesh(&m, false).unwrap_err();
            assert!(e.contains(want), "{e} (want {want})");
        }
        // The surface writers need positions and triangles only.
        let m = Mesh { positions: tet().positions, triangles: tet().triangles, ..Default::default() };
        assert_eq!(check_mesh(&m, true), Ok(()));
        assert!(check_mesh(&m, false).is_err());
    }
}
