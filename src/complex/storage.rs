//! The complex's storage: construction, accessors, the slab of surface facets (keyed by
//! their sorted vertex triple) and the feature edges.

use crate::util::sort::CompactSort;
use super::{face_key, sorted3, Changes, Complex, SurfaceFacet, DIM_VOLUME};
use crate::delaunay::{CellId, Triangulation, VertexId};
use crate::domain::{Label, SurfacePoint};
use crate::geometry::DVec3;
use crate::util::{FixedMap, OUTWARD};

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

    /// Sets [`Complex::patch_base`] (the domain's [`Domain::max_patch_id`](crate::domain::Domain::max_patch_id)).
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
        v.compact_sort();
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

    pub(super) fn ensure_side_arrays(&mut self) {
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

    pub(super) fn add_surface_facet(&mut self, c: u32, i: usize, sp: &SurfacePoint) {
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

    pub(super) fn remove_surface_facet_key(&mut self, key: &[u32; 3]) {
        if let Some(id) = self.facet_of.remove(key) {
            self.changes.removed_facets.push(id);
            self.free_facets.push(id);
        }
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
}
