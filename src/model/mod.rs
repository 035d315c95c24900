//! The data that domains are built from, apart from the readers that produce it: indexed
//! triangle surfaces, 3D images and polylines. Readers ([`crate::io`]) build these; domains
//! ([`crate::domain`]) and feature detection ([`crate::features`]) use them.

pub mod image;

use crate::geometry::DVec3;

/// An indexed triangle surface as read from a file: vertex positions, triangles (indices into
/// `vertices`, counter-clockwise seen from outside when the file is consistently oriented)
/// and one patch id per triangle (none, an empty vector, when the format has no groups: the
/// ids given are a CAD model's faces, kept as the output's patches).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TriangleMesh {
    /// Vertex positions.
    pub vertices: Vec<DVec3>,
    /// Triangles.
    pub triangles: Vec<[u32; 3]>,
    /// Patch id per triangle.
    pub patches: Vec<i32>,
}

/// Names of patches (or subdomains): `(id, name)` pairs sorted by id, ids without a name left
/// out (e.g. OBJ groups, STL solids, JavaScript `surface.patchNames`).
pub type PatchNames = Vec<(i32, String)>;

/// Bytes a protecting ball costs until refinement starts (kept here, below the readers and
/// the refiner, which both budget with it): the protection's own arrays (the
/// ball, its chain slot, the rounds' per-ball arrays, grid and set entries: about 250) and the
/// weighted vertex it becomes in the initial triangulation with its cells and the complex's
/// per-cell and per-point arrays (about 450). The memory budget is checked against it before
/// the balls are placed and after every round.
pub const BYTES_PER_BALL: f64 = 700.0;

/// A polyline: a sequence of points, closed when its first and last points are equal (the
/// feature curves of a domain: creases, user polylines).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Polyline {
    /// The points, in order.
    pub points: Vec<DVec3>,
}

impl Polyline {
    /// Is the polyline a closed loop (first point repeated at the end)?
    pub fn is_closed(&self) -> bool {
        self.points.len() > 2 && self.points.first() == self.points.last()
    }

    /// Its length.
    pub fn length(&self) -> f64 {
        self.points.windows(2).map(|w| (w[1] - w[0]).length()).sum()
    }
}
