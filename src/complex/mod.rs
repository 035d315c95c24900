//! The mesh complex: a triangulation with its restricted Delaunay complexes (CGAL's
//! `Mesh_complex_3_in_triangulation_3`, CGALmesh sections 2.1 and 3.3).
//!
//! [`Complex`] owns the regular (weighted Delaunay) triangulation of the mesh vertices and
//! keeps, in step with it:
//! * `Del|Ω`: the label of every cell's orthocenter (0 outside the domain), so the cells of
//!   each subdomain are known;
//! * `Del|S`: the facets whose dual Voronoi (power diagram) edge crosses the surface, each
//!   with its surface Delaunay ball (center on the surface, orthogonal to the facet's
//!   weighted vertices), the labels on its two sides and the domain's patch id;
//! * the dimension of every vertex's feature (0 corner, 1 curve, 2 surface, 3 volume) and the
//!   feature index (corner or curve id) of the vertices of dimension 0 and 1;
//! * the feature edges: edges between consecutive vertices on a curve, with the curve id.
//!
//! The triangulation records the cells every operation destroys and creates in its journal
//! ([`crate::delaunay::Journal`]); [`Complex::update`] brings both restricted complexes up to
//! date from it, whatever changed the triangulation (an insertion by the refiner, a move by an
//! optimizer, a weight change by the exuder, a rebuild), and lists what it removed and added
//! ([`Changes`]) for the driver's queues. [`Complex::sanity_check`] recomputes both
//! restrictions from scratch and compares.
//!
//! The refiner ([`crate::refine`]), the protecting balls ([`crate::refine::protect`]) and the
//! optimizers work on one `Complex`; the output [`crate::mesh::Mesh`] is extracted from it.
//!
//! This file holds the types; the methods of [`Complex`] are in `storage.rs` (construction,
//! accessors, the facet slab and feature edges), `update.rs` (the journal update: labels of
//! new cells, the facet scan), `dual.rs` (the dual segment of a face as an oracle query),
//! `check.rs` (`sanity_check`, diagnostics) and `memory.rs` (memory accounting).

mod check;
mod dual;
mod memory;
mod storage;
mod update;

use crate::delaunay::Triangulation;
use crate::domain::{Label, SegmentQuery, SurfacePoint};
use crate::geometry::DVec3;
use crate::util::{FixedMap, OUTWARD};

/// Dimension of a vertex on a corner.
pub const DIM_CORNER: u8 = 0;
/// Dimension of a vertex on a curve (a crease or a user polyline).
pub const DIM_CURVE: u8 = 1;
/// Dimension of a vertex on the surface.
pub const DIM_SURFACE: u8 = 2;
/// Dimension of a vertex inside a subdomain.
pub const DIM_VOLUME: u8 = 3;

/// A facet of `Del|S`.
#[derive(Clone, Copy, Debug)]
pub struct SurfaceFacet {
    /// Sorted vertex ids.
    pub key: [u32; 3],
    /// The vertices in the outward order of the cell face that found the facet (the order
    /// the criteria see them in).
    pub verts: [u32; 3],
    /// Surface Delaunay ball center.
    pub center: DVec3,
    /// Surface Delaunay ball radius (of the ball orthogonal to the weighted vertices).
    pub radius: f64,
    /// Labels on the two sides.
    pub sides: (Label, Label),
    /// The domain's patch id (-1: by side pair).
    pub patch: i32,
    /// Its surface Delaunay ball center could not be inserted (it coincides with a vertex):
    /// it is not refined again and does not block cell refinement.
    pub stuck: bool,
    /// Its two cells have the same label: its dual crosses the surface an even number of
    /// times (through a part or a gap thinner than the sampling), so it is in `Del|S` but not
    /// a face of the output's boundary. Refinement removes such facets down to a bound (see
    /// `refine`); [`Complex::equal_label_facets`] lists those left.
    pub equal_labels: bool,
}

/// Per-cell flag bits: bits 0-3 mark faces in `Del|S`; `NEW` marks cells created by the
/// update being processed.
const NEW: u8 = 1 << 4;

/// What the last [`Complex::update`] changed, for the driver's queues. Ids are recycled:
/// process removals before additions.
#[derive(Clone, Debug, Default)]
pub struct Changes {
    /// Cells destroyed (ids, some now reused by new cells).
    pub removed_cells: Vec<u32>,
    /// Surface facet ids removed from `Del|S` (some now reused by new facets).
    pub removed_facets: Vec<u32>,
    /// New cells, in creation order.
    pub new_cells: Vec<u32>,
    /// The orthocenter of each new cell (aligned with `new_cells`; NaN for infinite or flat
    /// cells).
    pub new_cell_centers: Vec<DVec3>,
    /// Surface facet ids added to `Del|S`.
    pub new_facets: Vec<u32>,
}

impl Changes {
    fn clear(&mut self) {
        self.removed_cells.clear();
        self.removed_facets.clear();
        self.new_cells.clear();
        self.new_cell_centers.clear();
        self.new_facets.clear();
    }
}

/// The mesh complex. See the module documentation.
pub struct Complex {
    tri: Triangulation,
    /// Orthocenter label per cell (0 for infinite cells and cells outside).
    clabel: Vec<Label>,
    cflags: Vec<u8>,
    /// Dimension of each vertex's input feature.
    vdim: Vec<u8>,
    /// Feature index of each vertex of dimension 0 or 1 (corner or curve id; -1 otherwise).
    vfeature: Vec<i32>,
    facets: Vec<SurfaceFacet>,
    free_facets: Vec<u32>,
    facet_of: FixedMap<[u32; 3], u32>,
    /// Feature edges (sorted vertex pair) with their curve id.
    feature_edges: FixedMap<(u32, u32), i32>,
    domain_cells: usize,
    surface_only: bool,
    /// Patch ids of output triangles defined by their side pair start above this (the
    /// domain's largest patch id).
    patch_base: i32,
    /// Is the labelling of new cells past initialization (label hints may be used)?
    hints: bool,
    changes: Changes,
    // Scratch.
    new_pts: Vec<DVec3>,
    /// Position of each cell flagged `NEW` in the batch being scanned (by cell id; other
    /// entries are stale).
    cell_pos: Vec<u32>,
    new_labels: Vec<Label>,
    queries: Vec<SegmentQuery>,
    query_facets: Vec<(u32, u8)>,
    results: Vec<Option<SurfacePoint>>,
}

#[inline]
pub(crate) fn sorted3(mut a: [u32; 3]) -> [u32; 3] {
    if a[0] > a[1] {
        a.swap(0, 1);
    }
    if a[1] > a[2] {
        a.swap(1, 2);
    }
    if a[0] > a[1] {
        a.swap(0, 1);
    }
    a
}

/// The sorted vertex triple of face `i` of a cell with vertices `cell`.
#[inline]
pub fn face_key(cell: [u32; 4], i: usize) -> [u32; 3] {
    let o = OUTWARD[i];
    sorted3([cell[o[0]], cell[o[1]], cell[o[2]]])
}
