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

mod memory;

use crate::delaunay::{CellId, Journal, Triangulation, VertexId, INFINITE};
use crate::domain::{Aabb, Domain, DomainError, Label, SegmentQuery, SurfacePoint};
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

/// Segment `[a, b]` cut to `bbox`, each cut computed from the end inside the box (for its
/// precision when the other end is very far); `None` when it misses the box.
fn clip_segment(bbox: &Aabb, a: DVec3, b: DVec3) -> Option<(DVec3, DVec3)> {
    match (bbox.contains(a), bbox.contains(b)) {
        (true, true) => Some((a, b)),
        (false, true) => {
            let (_, t1) = bbox.clip_line(b, a - b)?;
            Some((b + (a - b) * t1.clamp(0.0, 1.0), b))
        }
        (true, false) => {
            let (_, t1) = bbox.clip_line(a, b - a)?;
            Some((a, a + (b - a) * t1.clamp(0.0, 1.0)))
        }
        (false, false) => {
            // From the end nearer the box (the other may be 1e15 away, where a unit in
            // the last place is 0.5).
            let mid = (bbox.min + bbox.max) * 0.5;
            let a_near = (a - mid).length_squared() <= (b - mid).length_squared();
            let (o, e) = if a_near { (a, b) } else { (b, a) };
            let (t0, t1) = bbox.clip_line(o, e - o)?;
            let (t0, t1) = (t0.max(0.0), t1.min(1.0));
            if t0 > t1 {
                return None;
            }
            let (p, q) = (o + (e - o) * t0, o + (e - o) * t1);
            Some(if a_near { (p, q) } else { (q, p) })
        }
    }
}

impl Complex {
    /// A complex over `tri` (which must be 3D) with nothing restricted yet: call
    /// [`Complex::rescan`] to compute both restrictions. The triangulation's journal is
    /// turned on. Every vertex gets dimension `dim`.
    pub fn new(mut tri: Triangulation, dim: u8, surface_only: bool) -> Complex {
        tri.ensure_incident_cells();
        tri.set_journal(true);
        let np = tri.num_points();
        let mut c = Complex {
            tri,
            clabel: Vec::new(),
            cflags: Vec::new(),
            vdim: vec![dim; np],
            vfeature: vec![-1; np],
            facets: Vec::new(),
            free_facets: Vec::new(),
            facet_of: FixedMap::default(),
            feature_edges: FixedMap::default(),
            domain_cells: 0,
            surface_only,
            patch_base: 0,
            hints: false,
            changes: Changes::default(),
            new_pts: Vec::new(),
            cell_pos: Vec::new(),
            new_labels: Vec::new(),
            queries: Vec::new(),
            query_facets: Vec::new(),
            results: Vec::new(),
        };
        c.ensure_side_arrays();
        c
    }

    // ----- accessors -----------------------------------------------------------------------

    /// The triangulation.
    #[inline]
    pub fn triangulation(&self) -> &Triangulation {
        &self.tri
    }

    /// The triangulation, to change it. Every change is recorded in its journal; call
    /// [`Complex::update`] before reading the restricted complexes again.
    #[inline]
    pub fn triangulation_mut(&mut self) -> &mut Triangulation {
        &mut self.tri
    }

    /// Gives up the complex and returns its triangulation (journal off).
    pub fn into_triangulation(mut self) -> Triangulation {
        self.tri.set_journal(false);
        self.tri
    }

    /// Is this a surface-only complex (no tetrahedra in the output)?
    #[inline]
    pub fn surface_only(&self) -> bool {
        self.surface_only
    }

    /// Side-pair patch ids (of output triangles without a domain patch) start above this.
    #[inline]
    pub fn patch_base(&self) -> i32 {
        self.patch_base
    }

    /// Sets [`Complex::patch_base`] (the domain's [`Domain::max_patch_id`]).
    pub fn set_patch_base(&mut self, base: i32) {
        self.patch_base = base.max(0);
    }

    /// The label of cell `c`'s orthocenter (0: outside, or infinite).
    #[inline]
    pub fn cell_label(&self, c: u32) -> Label {
        self.clabel[c as usize]
    }

    /// Number of cells in `Del|Ω`.
    #[inline]
    pub fn num_domain_cells(&self) -> usize {
        self.domain_cells
    }

    /// Number of facets in `Del|S`.
    #[inline]
    pub fn num_surface_facets(&self) -> usize {
        self.facet_of.len()
    }

    /// Dimension of vertex `v` (3 for ids the complex never saw).
    #[inline]
    pub fn vertex_dimension(&self, v: u32) -> u8 {
        self.vdim.get(v as usize).copied().unwrap_or(DIM_VOLUME)
    }

    /// Feature index (corner or curve id) of vertex `v`, -1 when it is on no feature.
    #[inline]
    pub fn vertex_feature(&self, v: u32) -> i32 {
        self.vfeature.get(v as usize).copied().unwrap_or(-1)
    }

    /// Sets the dimension (and feature index) of vertex `v`.
    pub fn set_vertex_dimension(&mut self, v: u32, dim: u8, feature: i32) {
        self.ensure_side_arrays();
        self.vdim[v as usize] = dim;
        self.vfeature[v as usize] = feature;
    }

    /// The surface facet record `id`.
    #[inline]
    pub fn facet(&self, id: u32) -> &SurfaceFacet {
        &self.facets[id as usize]
    }

    /// Marks facet `id` stuck (its ball center cannot be inserted).
    #[inline]
    pub fn set_facet_stuck(&mut self, id: u32) {
        self.facets[id as usize].stuck = true;
    }

    /// The id of the surface facet with these (any order) vertices, if it is in `Del|S`.
    #[inline]
    pub fn facet_id(&self, verts: [u32; 3]) -> Option<u32> {
        self.facet_of.get(&sorted3(verts)).copied()
    }

    /// Iterates over the ids of the facets of `Del|S` (in no particular order: do not let it
    /// decide output order).
    pub fn facet_ids(&self) -> impl Iterator<Item = u32> + '_ {
        self.facet_of.values().copied()
    }

    /// Bit mask of the faces of cell `c` that are in `Del|S` (bit `i`: face `i`).
    #[inline]
    pub fn surface_faces(&self, c: u32) -> u8 {
        self.cflags[c as usize] & 0xF
    }

    /// The surface facet record of face `i` of `c`, if it is in `Del|S`.
    pub fn surface_facet(&self, c: u32, i: usize) -> Option<&SurfaceFacet> {
        if self.cflags[c as usize] & (1 << i) == 0 {
            return None;
        }
        let key = face_key(self.tri.cell_raw(c), i);
        self.facet_of.get(&key).map(|&id| &self.facets[id as usize])
    }

    /// The surface facet id of face `i` of `c`, if it is in `Del|S`.
    pub fn surface_facet_id(&self, c: u32, i: usize) -> Option<u32> {
        if self.cflags[c as usize] & (1 << i) == 0 {
            return None;
        }
        self.facet_of.get(&face_key(self.tri.cell_raw(c), i)).copied()
    }

    /// Declares the edge `(a, b)` a feature edge of curve `curve`.
    pub fn add_feature_edge(&mut self, a: u32, b: u32, curve: i32) {
        self.feature_edges.insert((a.min(b), a.max(b)), curve);
    }

    /// Forgets the feature edge `(a, b)`.
    pub fn remove_feature_edge(&mut self, a: u32, b: u32) -> Option<i32> {
        self.feature_edges.remove(&(a.min(b), a.max(b)))
    }

    /// The curve id of the feature edge `(a, b)`, if it is one.
    pub fn feature_edge(&self, a: u32, b: u32) -> Option<i32> {
        self.feature_edges.get(&(a.min(b), a.max(b))).copied()
    }

    /// The feature edges (sorted pairs) with their curve ids, sorted by pair.
    pub fn feature_edges_sorted(&self) -> Vec<((u32, u32), i32)> {
        let mut v: Vec<((u32, u32), i32)> = self.feature_edges.iter().map(|(&k, &c)| (k, c)).collect();
        v.sort_unstable();
        v
    }

    /// Number of feature edges.
    pub fn num_feature_edges(&self) -> usize {
        self.feature_edges.len()
    }

    /// What the last [`Complex::update`] (or [`Complex::rescan`]) changed.
    #[inline]
    pub fn changes(&self) -> &Changes {
        &self.changes
    }

    /// Radius of the ball orthogonal to the weighted vertices of a facet centered at `c`
    /// (the surface Delaunay ball), from its first vertex.
    #[inline]
    fn ball_radius(&self, c: DVec3, v0: u32) -> f64 {
        let p0 = self.tri.point(VertexId(v0));
        let w0 = self.tri.weight(VertexId(v0));
        let d2 = (c - p0).length_squared();
        if w0 == 0.0 {
            d2.sqrt()
        } else {
            (d2 - w0).max(0.0).sqrt()
        }
    }

    fn ensure_side_arrays(&mut self) {
        let n = self.tri.cell_capacity();
        if self.clabel.len() < n {
            self.clabel.resize(n, 0);
            self.cflags.resize(n, 0);
            self.cell_pos.resize(n, 0);
        }
        let nv = self.tri.num_points();
        if self.vdim.len() < nv {
            self.vdim.resize(nv, DIM_VOLUME);
            self.vfeature.resize(nv, -1);
        }
    }

    // ----- updates ---------------------------------------------------------------------------

    /// Computes both restrictions from scratch (every cell labelled, every facet tested), as
    /// after the triangulation was built or rebuilt. [`Complex::changes`] then lists every
    /// cell and facet as new (and nothing removed).
    ///
    /// # Errors
    /// When the oracle fails; the complex is then incomplete and must not be used.
    pub fn rescan(&mut self, domain: &dyn Domain) -> Result<(), DomainError> {
        let j = self.tri.take_journal();
        self.tri.recycle_journal(j);
        self.changes.clear();
        self.ensure_side_arrays();
        self.clabel.iter_mut().for_each(|l| *l = 0);
        self.cflags.iter_mut().for_each(|f| *f = 0);
        self.facets.clear();
        self.free_facets.clear();
        self.facet_of.clear();
        self.domain_cells = 0;
        let cells: Vec<u32> = self.tri.cells().map(|c| c.0).collect();
        let hints = std::mem::replace(&mut self.hints, false);
        let r = self.label_cells(&cells, domain);
        self.hints = hints;
        r?;
        self.scan_facets(&cells, domain)?;
        self.changes.new_cells = cells;
        Ok(())
    }

    /// Lets new cells be labelled with hints from their old neighbours (after the first scan).
    pub fn enable_label_hints(&mut self) {
        self.hints = true;
    }

    /// Brings both restricted complexes up to date with the changes recorded in the
    /// triangulation's journal since the last update, and lists them in
    /// [`Complex::changes`].
    ///
    /// # Errors
    /// When the oracle fails. The complex is then inconsistent (the new cells are not all
    /// labelled) and must not be used again: drivers stop (the mesher marks itself failed).
    pub fn update(&mut self, domain: &dyn Domain) -> Result<(), DomainError> {
        self.trim_scratch();
        let j = self.tri.take_journal();
        if j.rebuilt {
            self.tri.recycle_journal(j);
            return self.rescan(domain);
        }
        self.changes.clear();
        self.ensure_side_arrays();
        self.forget_destroyed(&j);
        let mut new_cells = std::mem::take(&mut self.changes.new_cells);
        new_cells.clear();
        self.collect_created(&j, &mut new_cells);
        self.tri.recycle_journal(j);
        for &c in &new_cells {
            self.cflags[c as usize] = 0;
        }
        let r = self.label_cells(&new_cells, domain).and_then(|_| self.scan_facets(&new_cells, domain));
        self.changes.new_cells = new_cells;
        r
    }

    /// Releases scratch buffers left far larger than an update needs by a scan of the whole
    /// triangulation (the first scan or a rebuild: every cell at once), so they do not stay
    /// in the run's peak memory. Small buffers are kept (no reallocation per update).
    fn trim_scratch(&mut self) {
        fn trim<T>(v: &mut Vec<T>) {
            if v.capacity() * std::mem::size_of::<T>() > 1 << 18 && v.len() * 4 < v.capacity() {
                *v = Vec::new();
            }
        }
        trim(&mut self.new_pts);
        trim(&mut self.new_labels);
        trim(&mut self.queries);
        trim(&mut self.query_facets);
        trim(&mut self.results);
        let ch = &mut self.changes;
        trim(&mut ch.removed_cells);
        trim(&mut ch.removed_facets);
        trim(&mut ch.new_cells);
        trim(&mut ch.new_cell_centers);
        trim(&mut ch.new_facets);
    }

    /// Removes what the destroyed cells carried (labels, surface facets).
    fn forget_destroyed(&mut self, j: &Journal) {
        for &(c, v) in &j.destroyed {
            let ci = c as usize;
            self.changes.removed_cells.push(c);
            if self.clabel[ci] != 0 {
                self.domain_cells -= 1;
                self.clabel[ci] = 0;
            }
            let fl = self.cflags[ci] & 0xF;
            if fl != 0 {
                for i in 0..4 {
                    if fl & (1 << i) != 0 {
                        let key = face_key(v, i);
                        self.remove_surface_facet_key(&key);
                    }
                }
            }
            self.cflags[ci] = 0;
        }
    }

    /// The created cells that are still cells, each once, in creation order.
    fn collect_created(&mut self, j: &Journal, out: &mut Vec<u32>) {
        // A cell created and destroyed within the same journal, or created twice (an
        // in-place move after an insertion), appears more than once: keep the last.
        if j.ops <= 1 {
            // One elementary change (the common case, an insertion): its created cells are
            // distinct and alive.
            out.extend_from_slice(&j.created);
            return;
        }
        for &c in j.created.iter().rev() {
            if self.tri.is_cell(CellId(c)) && self.cflags[c as usize] & NEW == 0 {
                self.cflags[c as usize] |= NEW;
                out.push(c);
            }
        }
        out.reverse();
        for &c in out.iter() {
            self.cflags[c as usize] &= !NEW;
        }
    }

    /// Orthocenter labels of `cells` (one batch to the oracle); updates `domain_cells`.
    /// Also leaves each cell's orthocenter in `changes.new_cell_centers` (aligned with
    /// `cells`; NaN for infinite or flat cells) for the facet scan and the cell tests.
    fn label_cells(&mut self, cells: &[u32], domain: &dyn Domain) -> Result<(), DomainError> {
        self.new_pts.clear();
        let cell_cc = &mut self.changes.new_cell_centers;
        cell_cc.clear();
        let mut finite = Vec::with_capacity(cells.len());
        for &c in cells {
            let v = self.tri.cell_raw(c);
            let cc = if v.contains(&INFINITE) { None } else { self.tri.orthocenter(CellId(c)) };
            match cc {
                Some(cc) => {
                    self.new_pts.push(cc);
                    cell_cc.push(cc);
                    finite.push(c);
                }
                None => {
                    self.clabel[c as usize] = 0;
                    cell_cc.push(DVec3::NAN);
                }
            }
        }
        self.new_labels.clear();
        self.new_labels.resize(self.new_pts.len(), 0);
        if domain.uses_label_hints() && self.hints {
            // Each new cell has one face on the cavity boundary, towards an old cell (not
            // flagged NEW) whose label is known: its orthocenter is the hint.
            for &c in &finite {
                self.cflags[c as usize] |= NEW;
            }
            let bbox = domain.bbox();
            let mut known = Vec::with_capacity(finite.len());
            for &c in &finite {
                let mut hint = None;
                for i in 0..4 {
                    let (n, _) = self.tri.neighbor(CellId(c), i);
                    if self.cflags[n.0 as usize] & NEW != 0 {
                        continue;
                    }
                    if self.tri.cell_raw(n.0).contains(&INFINITE) {
                        // Outside the hull: the dual ray leaves the box (label 0).
                        if let crate::delaunay::Dual::Ray(o, d) = self.tri.dual(CellId(c), i) {
                            if let Some((_, t1)) = bbox.inflated(bbox.diagonal() * 0.01).clip_line(o, d) {
                                hint = Some((o + d * t1.max(0.0), 0));
                            }
                        }
                    } else if let Some(q) = self.tri.orthocenter(n) {
                        hint = Some((q, self.clabel[n.0 as usize]));
                    }
                    if hint.is_some() {
                        break;
                    }
                }
                // No usable neighbour (rare): a far point of the box, label 0.
                known.push(hint.unwrap_or((bbox.max + (bbox.max - bbox.min), 0)));
            }
            for &c in &finite {
                self.cflags[c as usize] &= !NEW;
            }
            domain.label_batch_near(&self.new_pts, &known, &mut self.new_labels)?;
        } else {
            domain.label_batch(&self.new_pts, &mut self.new_labels)?;
        }
        for (k, &c) in finite.iter().enumerate() {
            let l = self.new_labels[k];
            self.clabel[c as usize] = l;
            if l != 0 {
                self.domain_cells += 1;
            }
        }
        Ok(())
    }

    /// Tests the faces of `cells` for membership in `Del|S` (each face once: faces between
    /// two cells of the set are evaluated from the one with the larger id).
    fn scan_facets(&mut self, cells: &[u32], domain: &dyn Domain) -> Result<(), DomainError> {
        for &c in cells {
            self.cflags[c as usize] |= NEW;
        }
        // Position of each cell in `cells`, for its cached orthocenter.
        for (k, &c) in cells.iter().enumerate() {
            self.cell_pos[c as usize] = k as u32;
        }
        self.queries.clear();
        self.query_facets.clear();
        let bbox = domain.bbox();
        let bipolar = domain.bipolar();
        for &c in cells {
            let v = self.tri.cell_raw(c);
            for i in 0..4 {
                let (n, j) = self.tri.neighbor(CellId(c), i);
                let n = n.0;
                if self.cflags[n as usize] & NEW != 0 && n < c {
                    continue;
                }
                // Faces containing the infinite vertex are not facets of the complex.
                if (0..4).any(|k| k != i && v[k] == INFINITE) {
                    continue;
                }
                // Re-evaluated from scratch: clear both sides (an old neighbour may still
                // carry the flag of a facet the cavity replaced).
                self.cflags[c as usize] &= !(1 << i);
                self.cflags[n as usize] &= !(1 << j);
                if let Some(q) = self.dual_query(c, i, n, &bbox, bipolar) {
                    self.queries.push(q);
                    self.query_facets.push((c, i as u8));
                }
            }
        }
        for &c in cells {
            self.cflags[c as usize] &= !NEW;
        }
        let queries = std::mem::take(&mut self.queries);
        let mut results = std::mem::take(&mut self.results);
        let r = domain.intersect_segments(&queries, &mut results);
        if r.is_ok() {
            for (k, res) in results.iter().enumerate() {
                if let Some(sp) = res {
                    let (c, i) = self.query_facets[k];
                    self.add_surface_facet(c, i as usize, sp);
                }
            }
        }
        self.queries = queries;
        self.results = results;
        r
    }

    /// The orthocenter of cell `c`: cached for cells of the batch being scanned.
    #[inline]
    fn cc_of(&self, c: u32) -> Option<DVec3> {
        if self.cflags[c as usize] & NEW != 0 {
            let p = self.changes.new_cell_centers[self.cell_pos[c as usize] as usize];
            (!p.x.is_nan()).then_some(p)
        } else {
            self.tri.orthocenter(CellId(c))
        }
    }

    /// The dual segment of face `i` of `c` (neighbour `n`) as a query; a dual ray is cut
    /// where it leaves the domain's box (outside the domain, label 0). `None` when it cannot
    /// cross the surface: end labels equal for a bipolar domain, or a ray missing the box.
    fn dual_query(&self, c: u32, i: usize, n: u32, bbox: &Aabb, bipolar: bool) -> Option<SegmentQuery> {
        let inf_c = self.tri.cell_raw(c).contains(&INFINITE);
        let inf_n = self.tri.cell_raw(n).contains(&INFINITE);
        let (lc, ln) = (self.clabel[c as usize], self.clabel[n as usize]);
        if !inf_c && !inf_n {
            if bipolar && lc == ln {
                return None;
            }
            let (a, b) = match (self.cc_of(c), self.cc_of(n)) {
                (Some(a), Some(b)) => (a, b),
                // An exactly flat cell (four coplanar vertices, on a planar patch of the
                // surface: kept by the symbolic perturbation) has its orthocenter at
                // infinity, off its plane; it is outside (label 0). The dual of its face is
                // the ray from the other cell's orthocenter through the face's plane.
                (Some(a), None) => return self.flat_ray(c, i, a, lc, bbox),
                (None, Some(b)) => {
                    let (_, j) = self.tri.neighbor(CellId(c), i);
                    return self.flat_ray(n, j, b, ln, bbox);
                }
                (None, None) => return None,
            };
            // The circumcenter of a nearly flat cell can be 1e12 away, where neither it nor
            // the direction towards it is known to better than 1e-4: the segment is then
            // taken on the dual line itself, through the face's own orthocenter along its
            // normal, between the two ends' positions along it. The part of the segment
            // outside the domain's box has label 0 everywhere and no surface on it.
            let (a, b) = if bbox.contains(a) && bbox.contains(b) {
                (a, b)
            } else {
                match self.face_line(c, i) {
                    Some((q, d)) => {
                        let (ta, tb) = ((a - q).dot(d), (b - q).dot(d));
                        let (t0, t1) = bbox.clip_line(q, d)?;
                        let (lo, hi) = (ta.min(tb).max(t0), ta.max(tb).min(t1));
                        if lo > hi {
                            return None;
                        }
                        let (sa, sb) = if ta <= tb { (lo, hi) } else { (hi, lo) };
                        (q + d * sa, q + d * sb)
                    }
                    None => clip_segment(bbox, a, b)?,
                }
            };
            return Some(SegmentQuery { a, b, la: lc, lb: ln });
        }
        let lf = if inf_c { ln } else { lc };
        if bipolar && lf == 0 {
            return None;
        }
        let crate::delaunay::Dual::Ray(o, d) = self.tri.dual(CellId(c), i) else {
            return None;
        };
        if !bbox.contains(o) {
            // As for segments: a far origin, taken on the dual line through the face's
            // orthocenter, the ray cut to the box in that line's parameter.
            let fin = if inf_c { n } else { c };
            let face = if inf_c { self.tri.neighbor(CellId(c), i).1 } else { i };
            if let Some((q, _)) = self.face_line(fin, face) {
                let to = (o - q).dot(d);
                let (t0, t1) = bbox.clip_line(q, d)?;
                let start = to.max(t0);
                if start >= t1 {
                    return None;
                }
                return Some(SegmentQuery { a: q + d * start, b: q + d * t1, la: lf, lb: 0 });
            }
        }
        let (_, t1) = bbox.clip_line(o, d)?;
        if t1 <= 0.0 {
            return None;
        }
        Some(SegmentQuery { a: o, b: o + d * t1, la: lf, lb: 0 })
    }

    /// The dual line of face `i` of cell `c`: the face's orthocenter (in its plane, weighted)
    /// and its unit normal (outward from `c`).
    fn face_line(&self, c: u32, i: usize) -> Option<(DVec3, DVec3)> {
        let v = self.tri.cell_raw(c);
        let o = OUTWARD[i];
        let (a, b, cc) = (VertexId(v[o[0]]), VertexId(v[o[1]]), VertexId(v[o[2]]));
        if [a, b, cc].iter().any(|x| x.is_infinite()) {
            return None;
        }
        let (pa, pb, pc) = (self.tri.point(a), self.tri.point(b), self.tri.point(cc));
        let q = crate::geometry::construct::triangle_orthocenter(pa, self.tri.weight(a), pb, self.tri.weight(b), pc, self.tri.weight(cc))?;
        let d = (pb - pa).cross(pc - pa).normalize_or_zero();
        (d != DVec3::ZERO).then_some((q, d))
    }

    /// The dual of face `i` of cell `c` (orthocenter `o`, label `l`) towards an exactly flat
    /// neighbour: the ray from `o` along the face's outward normal, cut to the box.
    fn flat_ray(&self, c: u32, i: usize, o: DVec3, l: Label, bbox: &Aabb) -> Option<SegmentQuery> {
        let v = self.tri.cell_raw(c);
        let f = OUTWARD[i].map(|k| self.tri.point(VertexId(v[k])));
        let d = (f[1] - f[0]).cross(f[2] - f[0]).normalize_or_zero();
        if d == DVec3::ZERO {
            return None;
        }
        let (_, t1) = bbox.clip_line(o, d)?;
        if t1 <= 0.0 {
            return None;
        }
        Some(SegmentQuery { a: o, b: o + d * t1, la: l, lb: 0 })
    }

    fn add_surface_facet(&mut self, c: u32, i: usize, sp: &SurfacePoint) {
        let v = self.tri.cell_raw(c);
        let key = face_key(v, i);
        let o = OUTWARD[i];
        let verts = [v[o[0]], v[o[1]], v[o[2]]];
        let radius = self.ball_radius(sp.point, key[0]);
        let (n, j) = self.tri.neighbor(CellId(c), i);
        let f = SurfaceFacet {
            key,
            verts,
            center: sp.point,
            radius,
            sides: sp.sides,
            patch: sp.patch,
            stuck: false,
            equal_labels: self.clabel[c as usize] == self.clabel[n.0 as usize],
        };
        let id = match self.free_facets.pop() {
            Some(id) => {
                self.facets[id as usize] = f;
                id
            }
            None => {
                self.facets.push(f);
                (self.facets.len() - 1) as u32
            }
        };
        if let Some(old) = self.facet_of.insert(key, id) {
            // Re-evaluated facet (on a cavity boundary): drop the old record.
            self.changes.removed_facets.push(old);
            self.free_facets.push(old);
        }
        self.cflags[c as usize] |= 1 << i;
        self.cflags[n.0 as usize] |= 1 << j;
        self.changes.new_facets.push(id);
    }

    fn remove_surface_facet_key(&mut self, key: &[u32; 3]) {
        if let Some(id) = self.facet_of.remove(key) {
            self.changes.removed_facets.push(id);
            self.free_facets.push(id);
        }
    }

    // ----- validation --------------------------------------------------------------------------

    /// Checks the complex against its triangulation and the oracle; returns the first problem
    /// found.
    ///
    /// * the triangulation passes its own [`Triangulation::sanity_check`] and the journal is
    ///   empty (every change was processed);
    /// * `Del|Ω` recomputed from scratch (every finite cell's orthocenter labelled by the
    ///   oracle) equals the stored labels, and the count of domain cells agrees;
    /// * `Del|S` recomputed from scratch (every facet's dual tested) equals the stored facets
    ///   (the same set; centers within a small tolerance), each flagged on both its cells,
    ///   with a ball through its vertices (orthogonal to the weighted ones) and empty of other
    ///   vertices (power distance);
    /// * with `complete` (the refinement has finished), the output boundary (the faces
    ///   between cells of different labels, or the faces of `Del|S` for a surface-only
    ///   complex) is exactly `Del|S`, each facet's sides are the labels of its two cells, and
    ///   every feature edge is an edge of the triangulation.
    ///
    /// Costly (every vertex against every ball): for tests.
    pub fn sanity_check(&self, domain: &dyn Domain, complete: bool) -> Result<(), String> {
        self.tri.sanity_check()?;
        if !self.tri.journal().is_empty() {
            return Err("the triangulation changed since the last update (journal not empty)".into());
        }
        // Del|Ω from scratch.
        let mut cells = Vec::new();
        let mut pts = Vec::new();
        let mut count = 0;
        for (c, _) in self.tri.finite_cells() {
            if let Some(cc) = self.tri.orthocenter(c) {
                cells.push(c.0);
                pts.push(cc);
            } else if self.clabel[c.0 as usize] != 0 {
                return Err(format!("flat cell {} has label {}", c.0, self.clabel[c.0 as usize]));
            }
        }
        let mut labels = vec![0; pts.len()];
        domain.label_batch(&pts, &mut labels).map_err(|e| e.to_string())?;
        for (k, &c) in cells.iter().enumerate() {
            if labels[k] != self.clabel[c as usize] {
                return Err(format!(
                    "cell {c} {:?}: stored label {} but its orthocenter {:?} has label {}",
                    self.tri.cell_raw(c),
                    self.clabel[c as usize],
                    pts[k],
                    labels[k]
                ));
            }
            if labels[k] != 0 {
                count += 1;
            }
        }
        for c in self.tri.cells() {
            if self.tri.is_infinite(c) && self.clabel[c.0 as usize] != 0 {
                return Err(format!("infinite cell {} has a label", c.0));
            }
        }
        if count != self.domain_cells {
            return Err(format!("{count} cells in the domain, {} counted", self.domain_cells));
        }
        // Del|S from scratch: every face once.
        let bbox = domain.bbox();
        let bipolar = domain.bipolar();
        let mut queries = Vec::new();
        let mut faces = Vec::new();
        for c in self.tri.cells() {
            let c = c.0;
            let v = self.tri.cell_raw(c);
            for i in 0..4 {
                let (n, _) = self.tri.neighbor(CellId(c), i);
                if n.0 < c || (0..4).any(|k| k != i && v[k] == INFINITE) {
                    continue;
                }
                if let Some(q) = self.dual_query_fresh(c, i, n.0, &bbox, bipolar) {
                    queries.push(q);
                    faces.push((c, i));
                }
            }
        }
        let mut res = Vec::new();
        domain.intersect_segments(&queries, &mut res).map_err(|e| e.to_string())?;
        // The same segments the other way round: a segment that crosses the surface several
        // times gives the crossing nearest to its first end, and the update may have asked
        // from either side.
        let reversed: Vec<SegmentQuery> = queries.iter().map(|q| SegmentQuery { a: q.b, b: q.a, la: q.lb, lb: q.la }).collect();
        let mut res_rev = Vec::new();
        domain.intersect_segments(&reversed, &mut res_rev).map_err(|e| e.to_string())?;
        let mut found = 0;
        for (k, r) in res.iter().enumerate() {
            let (c, i) = faces[k];
            let key = face_key(self.tri.cell_raw(c), i);
            match (r, self.facet_of.get(&key)) {
                (Some(sp), Some(&id)) => {
                    found += 1;
                    let f = &self.facets[id as usize];
                    let tol = (1e-6 * (1.0 + f.radius)).max(1e-9 * bbox.diagonal());
                    let near = |p: DVec3| (f.center - p).length() <= tol;
                    if !near(sp.point) && !res_rev[k].is_some_and(|q| near(q.point)) {
                        return Err(format!(
                            "facet {key:?}: stored ball center {:?}, recomputed {:?} (or {:?} from the other end)",
                            f.center,
                            sp.point,
                            res_rev[k].map(|q| q.point)
                        ));
                    }
                }
                (Some(sp), None) => {
                    return Err(format!("facet {key:?} is restricted (dual meets the surface at {:?}) but not stored", sp.point));
                }
                (None, Some(_)) => return Err(format!("facet {key:?} is stored but its dual misses the surface")),
                (None, None) => {}
            }
        }
        if found != self.facet_of.len() {
            return Err(format!("{found} restricted facets recomputed, {} stored", self.facet_of.len()));
        }
        // Flags and balls.
        let mut flagged = 0;
        for c in self.tri.cells() {
            let c = c.0;
            for i in 0..4 {
                if let Some(f) = self.surface_facet(c, i) {
                    flagged += 1;
                    let v = self.tri.cell_raw(c);
                    if face_key(v, i) != f.key {
                        return Err(format!("facet record key mismatch at cell {c} face {i}"));
                    }
                    let pw: Vec<f64> = f
                        .key
                        .iter()
                        .map(|&x| (self.tri.point(VertexId(x)) - f.center).length_squared() - self.tri.weight(VertexId(x)))
                        .collect();
                    let tol = 1e-6 * (1.0 + f.radius * f.radius);
                    if (pw[0] - pw[1]).abs() > tol || (pw[0] - pw[2]).abs() > tol {
                        return Err(format!(
                            "surface ball of {:?} (center {:?}, stuck {}, dimensions {:?}) is not orthogonal to its vertices: {pw:?}",
                            f.key,
                            f.center,
                            f.stuck,
                            f.key.map(|x| self.vertex_dimension(x))
                        ));
                    }
                } else if self.cflags[c as usize] & (1 << i) != 0 {
                    return Err(format!("cell {c} face {i} is flagged without a facet record"));
                }
            }
        }
        if flagged != 2 * self.facet_of.len() {
            return Err(format!("{flagged} flagged faces for {} surface facets", self.facet_of.len()));
        }
        // Empty surface Delaunay balls (every vertex against every ball).
        for (&key, &id) in &self.facet_of {
            let f = &self.facets[id as usize];
            let r2 = f.radius * f.radius;
            for v in self.tri.vertices() {
                if key.contains(&v.0) {
                    continue;
                }
                let pw = (self.tri.point(v) - f.center).length_squared() - self.tri.weight(v);
                if pw < r2 * (1.0 - 2e-9) - 1e-24 {
                    return Err(format!(
                        "surface Delaunay ball of {key:?} (center {:?}, radius {}, stuck {}) contains vertex {} (power {pw})",
                        f.center, f.radius, f.stuck, v.0
                    ));
                }
            }
        }
        if complete {
            self.check_boundary_is_surface()?;
            for &(a, b) in self.feature_edges.keys() {
                if !self.is_edge(a, b) {
                    return Err(format!("feature edge ({a}, {b}) is not an edge of the triangulation"));
                }
            }
        }
        Ok(())
    }

    /// Is `(a, b)` an edge of the triangulation?
    pub fn is_edge(&self, a: u32, b: u32) -> bool {
        if !self.tri.is_vertex(VertexId(a)) || !self.tri.is_vertex(VertexId(b)) {
            return false;
        }
        // The star of a: breadth-first over cells containing a.
        let Some(start) = self.tri.incident_cell_ref(VertexId(a)) else { return false };
        let mut seen = std::collections::HashSet::new();
        let mut stack = vec![start.0];
        seen.insert(start.0);
        while let Some(c) = stack.pop() {
            let v = self.tri.cell_raw(c);
            if v.contains(&b) {
                return true;
            }
            for i in 0..4 {
                if v[i] == a {
                    continue;
                }
                let (n, _) = self.tri.neighbor(CellId(c), i);
                if seen.insert(n.0) {
                    stack.push(n.0);
                }
            }
        }
        false
    }

    /// The facets of `Del|S` between two cells of one label (see
    /// [`SurfaceFacet::equal_labels`]); none in surface-only mode, which has no cell labels.
    pub fn equal_label_facets(&self) -> impl Iterator<Item = &SurfaceFacet> + '_ {
        let on = !self.surface_only;
        self.facet_of.values().map(|&id| &self.facets[id as usize]).filter(move |f| on && f.equal_labels)
    }

    /// Number of boundary faces (between cells of different labels) whose surface facet
    /// records other sides than the labels of its two cells: places where the dual edge
    /// crosses more than one surface (a layer thinner than the sampling).
    pub fn mislabelled_facets(&self) -> usize {
        let mut n = 0;
        for c in self.tri.cells() {
            let c = c.0;
            let lc = self.clabel[c as usize];
            for i in 0..4 {
                let (nb, _) = self.tri.neighbor(CellId(c), i);
                let ln = self.clabel[nb.0 as usize];
                if nb.0 < c || lc == ln {
                    continue;
                }
                if let Some(f) = self.surface_facet(c, i) {
                    if (f.sides.0.min(f.sides.1), f.sides.0.max(f.sides.1)) != (lc.min(ln), lc.max(ln)) {
                        n += 1;
                    }
                }
            }
        }
        n
    }

    /// The dual query of a face with labels from the stored complex and orthocenters computed
    /// afresh (for [`Complex::sanity_check`]).
    fn dual_query_fresh(&self, c: u32, i: usize, n: u32, bbox: &Aabb, bipolar: bool) -> Option<SegmentQuery> {
        // No cell is flagged NEW outside an update: cc_of computes orthocenters afresh.
        self.dual_query(c, i, n, bbox, bipolar)
    }

    /// With the refinement finished: are the output boundary faces exactly `Del|S`, with the
    /// right sides?
    fn check_boundary_is_surface(&self) -> Result<(), String> {
        let mut boundary = 0usize;
        let mut equal = 0usize;
        for c in self.tri.cells() {
            let c = c.0;
            let lc = self.clabel[c as usize];
            for i in 0..4 {
                let (n, _) = self.tri.neighbor(CellId(c), i);
                if n.0 < c {
                    continue;
                }
                let ln = self.clabel[n.0 as usize];
                let rec = self.surface_facet(c, i);
                if self.surface_only {
                    continue;
                }
                if lc != ln {
                    boundary += 1;
                    // A facet's sides (from the surface point on its dual) may differ from
                    // its cells' labels where the dual crosses several surfaces (a layer
                    // thinner than the sampling): counted by `Complex::mislabelled_facets`,
                    // not an inconsistency of the complex. A missing facet is one.
                    if rec.is_none() {
                        return Err(format!(
                            "boundary face {:?} between labels {lc} and {ln} is not a facet of Del|S",
                            face_key(self.tri.cell_raw(c), i)
                        ));
                    }
                } else if let Some(f) = rec {
                    // A facet whose dual crosses the surface twice (a part thinner than the
                    // sampling): in Del|S, not on the boundary, and flagged so.
                    if !f.equal_labels {
                        return Err(format!(
                            "facet {:?} of Del|S (sides {:?}) lies between two cells labelled {lc} but is not flagged so",
                            f.key, f.sides
                        ));
                    }
                    equal += 1;
                }
            }
        }
        if !self.surface_only && boundary + equal != self.facet_of.len() {
            return Err(format!(
                "{boundary} boundary faces and {equal} between equal labels for {} facets of Del|S",
                self.facet_of.len()
            ));
        }
        Ok(())
    }
}
