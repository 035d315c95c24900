//! Point location and Bowyer-Watson insertion.

use super::*;
use crate::geometry::predicates::{self, orient3d, Sign};

/// Outcome of inserting an already stored point.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Outcome {
    Inserted,
    Duplicate(u32),
    Hidden,
}

impl Triangulation {
    /// Inserts an unweighted point.
    ///
    /// `hint`: a cell near `p` (e.g. the cell returned by the previous insertion) makes the
    /// location walk short; `None` starts from the last cell created.
    ///
    /// # Errors
    /// [`TriangulationError::InvalidPoint`] for NaN, infinite or too large coordinates.
    pub fn insert(&mut self, p: DVec3, hint: Option<CellId>) -> Result<Insertion, TriangulationError> {
        self.insert_weighted(p, 0.0, hint)
    }

    /// Inserts a weighted point (weight = squared radius of its ball).
    ///
    /// # Errors
    /// [`TriangulationError::InvalidPoint`], [`TriangulationError::InvalidWeight`].
    pub fn insert_weighted(
        &mut self,
        p: DVec3,
        w: f64,
        hint: Option<CellId>,
    ) -> Result<Insertion, TriangulationError> {
        let v = self.push_point(p, w)?;
        self.insert_stored(v, hint.map(|c| c.0).unwrap_or(NO_CELL))
    }

    /// Inserts the stored point `v` (state pending), making the triangulation 3D first if
    /// needed.
    pub(super) fn insert_stored(&mut self, v: u32, hint: u32) -> Result<Insertion, TriangulationError> {
        if !self.is_3d() {
            return self.insert_before_3d(v);
        }
        let hint = if hint == NO_CELL { self.grid_hint(self.pts[v as usize]) } else { hint };
        let out = self.insert_vertex(v, hint)?;
        if out == Outcome::Inserted {
            self.grid_record(self.pts[v as usize]);
        }
        Ok(self.record_outcome(v, out))
    }

    /// A start cell for locating `p` from the locate grid, or `NO_CELL`.
    #[inline]
    pub(super) fn grid_hint(&self, p: DVec3) -> u32 {
        match &self.grid {
            Some(g) => match g.near(p) {
                Some(c) if (c as usize) < self.cells.len() && self.cells[c as usize].v[0] != DEAD => c,
                _ => NO_CELL,
            },
            None => NO_CELL,
        }
    }

    /// Records the last created cell (which contains the new vertex at `p`) in the grid.
    #[inline]
    fn grid_record(&mut self, p: DVec3) {
        let c = self.last_cell;
        if let Some(g) = self.grid.as_mut() {
            g.record(c, p);
        }
    }

    pub(super) fn record_outcome(&mut self, v: u32, out: Outcome) -> Insertion {
        match out {
            Outcome::Inserted => Insertion::Inserted(VertexId(v)),
            Outcome::Duplicate(u) => {
                self.vcell[v as usize] = V_DUPLICATE;
                self.duplicates.push((v, u));
                Insertion::Duplicate {
                    id: VertexId(v),
                    existing: VertexId(u),
                }
            }
            Outcome::Hidden => {
                self.vcell[v as usize] = V_HIDDEN;
                self.hidden.push(v);
                Insertion::Hidden(VertexId(v))
            }
        }
    }

    /// Collects points until four of them are not coplanar, then builds the first
    /// tetrahedron and inserts the rest.
    fn insert_before_3d(&mut self, v: u32) -> Result<Insertion, TriangulationError> {
        // Exact duplicates among the pending points.
        let p = self.pts[v as usize];
        let w = self.wts[v as usize];
        if let Some(&u) = self
            .pending
            .iter()
            .find(|&&u| self.pts[u as usize] == p)
        {
            let wu = self.wts[u as usize];
            if wu == w || !self.weighted {
                return Ok(self.record_outcome(v, Outcome::Duplicate(u)));
            }
            if w < wu {
                return Ok(self.record_outcome(v, Outcome::Hidden));
            }
            // The new point hides the pending one.
            self.pending.retain(|&x| x != u);
            self.vcell[u as usize] = V_HIDDEN;
            self.hidden.push(u);
        }
        self.pending.push(v);
        let Some(simplex) = self.find_simplex() else {
            return Ok(Insertion::Pending(VertexId(v)));
        };
        self.build_first_cell(simplex)?;
        let rest: Vec<u32> = self
            .pending
            .iter()
            .copied()
            .filter(|u| !simplex.contains(u))
            .collect();
        self.pending.clear();
        let mut result = Insertion::Pending(VertexId(v));
        for u in rest {
            let out = self.insert_vertex(u, NO_CELL)?;
            let ins = self.record_outcome(u, out);
            if u == v {
                result = ins;
            }
        }
        if simplex.contains(&v) {
            result = Insertion::Inserted(VertexId(v));
        }
        Ok(result)
    }

    /// Four affinely independent pending points, if any.
    pub(super) fn find_simplex(&self) -> Option<[u32; 4]> {
        let pts = &self.pts;
        let pen = &self.pending;
        if pen.len() < 4 {
            return None;
        }
        let a = pen[0];
        let pa = pts[a as usize];
        // Second: any other point (pending points are pairwise distinct).
        let b = pen[1];
        let pb = pts[b as usize];
        let c = *pen[2..].iter().find(|&&c| !collinear(pa, pb, pts[c as usize]))?;
        let pc = pts[c as usize];
        let d = *pen[2..]
            .iter()
            .find(|&&d| d != c && orient3d(pa, pb, pc, pts[d as usize]) != Sign::Zero)?;
        if orient3d(pa, pb, pc, pts[d as usize]) == Sign::Positive {
            Some([a, b, c, d])
        } else {
            Some([b, a, c, d])
        }
    }

    /// Creates the first finite cell and the four infinite cells around it.
    fn build_first_cell(&mut self, s: [u32; 4]) -> Result<(), TriangulationError> {
        self.journal_rebuilt();
        let f = self.alloc_cell()?;
        self.set_cell(f, s);
        let mut cells = vec![f];
        for i in 0..4 {
            // Replace vertex i by the infinite vertex and flip the orientation (swap two of
            // the others) so that a point beyond face i makes the cell positive.
            let mut v = s;
            v[i] = INFINITE;
            let (x, y) = match i {
                0 => (1, 2),
                1 => (0, 2),
                2 => (0, 1),
                _ => (0, 1),
            };
            v.swap(x, y);
            let c = self.alloc_cell()?;
            self.set_cell(c, v);
            cells.push(c);
        }
        // Link every pair of cells sharing a face (five cells: brute force).
        for a in 0..cells.len() {
            for i in 0..4 {
                let va = self.cells[cells[a] as usize].v;
                for b in 0..cells.len() {
                    if a == b {
                        continue;
                    }
                    let vb = self.cells[cells[b] as usize].v;
                    // Face i of a is shared with b if b contains the three other vertices.
                    let shared = (0..4).filter(|&k| k != i).all(|k| vb.contains(&va[k]));
                    if shared {
                        let j = (0..4).find(|&k| !va.contains(&vb[k])).unwrap();
                        self.cells[cells[a] as usize].n[i] = (cells[b] << 2) | j as u32;
                    }
                }
            }
        }
        for &c in &cells {
            let v = self.cells[c as usize].v;
            for x in v {
                if x != INFINITE {
                    self.vcell[x as usize] = c;
                }
            }
        }
        self.live_vertices += 4;
        self.last_cell = f;
        Ok(())
    }

    // ----- location ----------------------------------------------------------------------

    /// Locates `p`, starting from `hint` when given.
    pub fn locate(&mut self, p: DVec3, hint: Option<CellId>) -> Location {
        if !self.is_3d() {
            return Location::NotThreeDimensional;
        }
        let h = match hint {
            Some(c) => c.0,
            None => self.grid_hint(p),
        };
        let c = self.locate_raw(p, h);
        if self.cells[c as usize].v.contains(&INFINITE) {
            Location::OutsideHull(CellId(c))
        } else {
            Location::Cell(CellId(c))
        }
    }

    #[inline]
    fn walk_random(&mut self) -> usize {
        let mut x = self.walk_rng;
        x ^= x << 13;
        x ^= x >> 17;
        x ^= x << 5;
        self.walk_rng = x;
        (x >> 7) as usize & 3
    }

    /// Remembering stochastic walk. Returns a finite cell whose closure contains `p`, or an
    /// infinite cell whose hull facet has `p` strictly beyond it.
    #[inline(never)]
    pub(super) fn locate_raw(&mut self, p: DVec3, hint: u32) -> u32 {
        let mut c = if hint != NO_CELL
            && (hint as usize) < self.cells.len()
            && self.cells[hint as usize].v[0] != DEAD
        {
            hint
        } else {
            self.any_cell()
        };
        // The static filter needs a box containing the query point too.
        self.cover(p);
        let mut prev = NO_CELL;
        'walk: loop {
            let v = self.cell_at(c);
            if let Some(k) = v.iter().position(|&x| x == INFINITE) {
                let mut t = [DVec3::ZERO; 4];
                for j in 0..4 {
                    t[j] = if j == k { p } else { self.pts[v[j] as usize] };
                }
                if predicates::orient3d_static(t[0], t[1], t[2], t[3], self.static_orient) == Sign::Positive {
                    return c;
                }
                prev = c;
                c = (self.cells[c as usize].n[k] & LINK) >> 2;
                continue 'walk;
            }
            let links = self.links_at(c);
            // The next cell is one of the neighbours: start loading them during the tests.
            for &l in &links {
                self.prefetch_cell((l & LINK) >> 2);
            }
            let r = self.walk_random();
            for k in 0..4 {
                let i = (r + k) & 3;
                let n = (links[i] & LINK) >> 2;
                if n == prev {
                    continue;
                }
                // The cell with vertex i replaced by p, as the face opposite i (ordered to
                // keep the sign) and p. The face's points are read from the point array (not
                // from a local array: indexed loads from one would stall store forwarding),
                // and no `match i` (a jump table whose target is a coin toss).
                let f = WALK_FACE[i];
                let (a, b, cc) = (self.pt(v[f[0] as usize]), self.pt(v[f[1] as usize]), self.pt(v[f[2] as usize]));
                if predicates::orient3d_static(a, b, cc, p, self.static_orient) == Sign::Negative {
                    prev = c;
                    c = n;
                    continue 'walk;
                }
            }
            return c;
        }
    }

    // ----- conflict tests ----------------------------------------------------------------

    /// The symbolic-perturbation rank of vertex `v` (its id, or its final id while a bulk
    /// construction works on reordered points).
    #[inline]
    pub(super) fn rank(&self, v: u32) -> u32 {
        if self.ranks.is_empty() || v == INFINITE {
            v
        } else {
            self.ranks[v as usize]
        }
    }

    /// Is the point (position `p`, weight `wp`, vertex id `rp`) in conflict with cell `c`?
    #[inline(always)]
    pub(super) fn conflict(&self, c: u32, p: DVec3, wp: f64, rp: u32) -> bool {
        let v = self.cell_at(c);
        if v[0].max(v[1]).max(v[2]).max(v[3]) == INFINITE {
            return self.hull_conflict(v, p, wp, rp);
        }
        if !self.weighted {
            let (a, b, c, d) = (self.pt(v[0]), self.pt(v[1]), self.pt(v[2]), self.pt(v[3]));
            return match predicates::insphere_conflict_static_filter(a, b, c, d, p, self.static_bound) {
                Some(b) => b,
                None => self.conflict_unweighted_slow(v, p, rp),
            };
        }
        let q = [self.pt(v[0]), self.pt(v[1]), self.pt(v[2]), self.pt(v[3]), p];
        let w = [
            self.wts[v[0] as usize],
            self.wts[v[1] as usize],
            self.wts[v[2] as usize],
            self.wts[v[3] as usize],
            wp,
        ];
        match predicates::power_conflict_unperturbed(&q, &w) {
            Some(b) => b,
            None => self.conflict_tie(v, &q, &w, rp),
        }
    }

    /// The unweighted conflict test past the static filter: semi-static filter, exact
    /// arithmetic, then symbolic perturbation.
    #[cold]
    #[inline(never)]
    fn conflict_unweighted_slow(&self, v: [u32; 4], p: DVec3, rp: u32) -> bool {
        let q = [self.pt(v[0]), self.pt(v[1]), self.pt(v[2]), self.pt(v[3]), p];
        match predicates::insphere_conflict_unperturbed(&q) {
            Some(b) => b,
            None => self.conflict_tie(v, &q, &[0.0; 5], rp),
        }
    }

    #[cold]
    #[inline(never)]
    fn conflict_tie(&self, v: [u32; 4], q: &[DVec3; 5], w: &[f64; 5], rp: u32) -> bool {
        let r = [self.rank(v[0]), self.rank(v[1]), self.rank(v[2]), self.rank(v[3]), self.rank(rp)];
        predicates::conflict_sos(q, w, &r)
    }

    /// Position of vertex `v` (finite, valid: an invariant of every live cell).
    #[inline(always)]
    pub(super) fn pt(&self, v: u32) -> DVec3 {
        debug_assert!((v as usize) < self.pts.len());
        // SAFETY: live cells only hold ids of stored points (checked by sanity_check and by
        // the debug assertion above in tests); callers pass finite vertex ids.
        unsafe { *self.pts.get_unchecked(v as usize) }
    }

    /// Hints the processor to load cell `c` (no effect where unsupported).
    #[inline(always)]
    pub(super) fn prefetch_cell(&self, c: u32) {
        #[cfg(target_arch = "x86_64")]
        {
            debug_assert!((c as usize) < self.cells.len());
            // SAFETY: prefetching is only a hint; the address is within the cell array.
            unsafe {
                use std::arch::x86_64::{_mm_prefetch, _MM_HINT_T0};
                _mm_prefetch::<_MM_HINT_T0>(self.cells.as_ptr().add(c as usize) as *const i8);
            }
        }
        // Elsewhere (WebAssembly has no prefetch instruction): a load whose value is not
        // used, which the processor issues early and does not wait for.
        #[cfg(not(target_arch = "x86_64"))]
        {
            debug_assert!((c as usize) < self.cells.len());
            // SAFETY: as above; the read is of a plain `u32` inside the cell array.
            unsafe {
                let _ = std::ptr::read_volatile(&(*self.cells.as_ptr().add(c as usize)).n[0]);
            }
        }
    }

    /// Vertices of live cell `c`.
    #[inline(always)]
    pub(super) fn cell_at(&self, c: u32) -> [u32; 4] {
        debug_assert!((c as usize) < self.cells.len());
        // SAFETY: neighbour links and cavity lists only hold ids of allocated cells.
        unsafe { self.cells.get_unchecked(c as usize).v }
    }

    /// Neighbour links of live cell `c`.
    #[inline(always)]
    pub(super) fn links_at(&self, c: u32) -> [u32; 4] {
        debug_assert!((c as usize) < self.cells.len());
        // SAFETY: as for `cell_at`.
        unsafe { self.cells.get_unchecked(c as usize).n }
    }

    #[cold]
    fn hull_conflict(&self, v: [u32; 4], p: DVec3, wp: f64, rp: u32) -> bool {
        let k = v.iter().position(|&x| x == INFINITE).unwrap();
        let mut pos = [DVec3::ZERO; 4];
        let mut w = [0.0; 4];
        let mut r = [u32::MAX; 4];
        for j in 0..4 {
            if j != k {
                pos[j] = self.pts[v[j] as usize];
                w[j] = self.wts[v[j] as usize];
                r[j] = self.rank(v[j]);
            }
        }
        predicates::hull_conflict(&pos, &w, &r, k, p, wp, self.rank(rp))
    }

    // ----- insertion ---------------------------------------------------------------------

    /// Inserts stored point `v` into the 3D triangulation.
    pub(super) fn insert_vertex(&mut self, v: u32, hint: u32) -> Result<Outcome, TriangulationError> {
        let p = self.pts[v as usize];
        let wp = self.wts[v as usize];
        let c = self.locate_raw(p, hint);
        let cvs = self.cells[c as usize].v;
        if !cvs.contains(&INFINITE) {
            for &u in &cvs {
                if self.pts[u as usize] == p {
                    let wu = self.wts[u as usize];
                    if !self.weighted || wu == wp {
                        return Ok(Outcome::Duplicate(u));
                    }
                    if wp < wu {
                        return Ok(Outcome::Hidden);
                    }
                }
            }
            if self.weighted && !self.conflict(c, p, wp, v) {
                return Ok(Outcome::Hidden);
            }
        }
        self.find_cavity(c, p, wp, v);
        self.star_cavity(v)?;
        Ok(Outcome::Inserted)
    }

    /// Grows the conflict zone of the point from `c` (which must be in conflict): fills
    /// `self.cavity` (cells) and `self.bnd` (boundary facets). Cells of the zone are marked
    /// with the returned stamp, tested non-conflicting neighbours with stamp + 1.
    #[inline(never)]
    pub(super) fn find_cavity(&mut self, c: u32, p: DVec3, wp: f64, rp: u32) -> u32 {
        self.clear_marks();
        self.cover(p);
        let s = self.next_stamp();
        let mut cavity = std::mem::take(&mut self.cavity);
        let mut from = std::mem::take(&mut self.cavity_from);
        let mut bnd = std::mem::take(&mut self.bnd);
        let mut tested = std::mem::take(&mut self.tested);
        cavity.clear();
        from.clear();
        bnd.clear();
        tested.clear();
        self.cells[c as usize].n[0] |= FLAG;
        cavity.push(c);
        from.push(0);
        // The first cell has four faces to look through; every later one is entered
        // through a face whose far side is in the cavity, and looks through the other
        // three only (fewer of the "already in the cavity?" branches, a coin toss each).
        macro_rules! look_through {
            ($c:expr, $links:expr, $j:expr) => {{
                let j: usize = $j;
                let nb = $links[j] & LINK;
                let n = nb >> 2;
                let ln = self.links_at(n);
                if ln[0] & FLAG != 0 {
                    continue;
                }
                if ln[1] & FLAG == 0 {
                    if self.conflict(n, p, wp, rp) {
                        // SAFETY: n is a live cell id (a neighbour link).
                        unsafe { self.cells.get_unchecked_mut(n as usize).n[0] |= FLAG };
                        cavity.push(n);
                        from.push((nb & 3) as u8);
                        // Its neighbours are tested when it is popped: start loading them.
                        for &l in &ln {
                            self.prefetch_cell((l & LINK) >> 2);
                        }
                        continue;
                    }
                    unsafe { self.cells.get_unchecked_mut(n as usize).n[1] |= FLAG };
                    tested.push(n);
                }
                // The facet's cell with the new point in place of the far vertex. The
                // replacement is written in the pushed record, not in a local array: a
                // 4-byte store into an array then read as 16 bytes stalls store forwarding.
                bnd.push(Bnd {
                    verts: self.cell_at($c),
                    outer: nb,
                    j: j as u8,
                });
                if let Some(b) = bnd.last_mut() {
                    b.verts[j] = rp;
                }
            }};
        }
        let links = self.links_at(c);
        for j in 0..4 {
            look_through!(c, links, j);
        }
        let mut k = 1;
        while k < cavity.len() {
            let c = cavity[k];
            let faces = OTHER3[from[k] as usize];
            k += 1;
            let links = self.links_at(c);
            for j in faces {
                look_through!(c, links, j as usize);
            }
        }
        self.cavity_from = from;
        self.cavity = cavity;
        self.bnd = bnd;
        self.tested = tested;
        self.marked = true;
        s
    }

    /// Vertices of the cavity cells that are on no boundary facet: the vertices the new
    /// point hides (only possible in a weighted triangulation). Fills `self.newly_hidden`.
    fn swallowed_vertices(&mut self, rp: u32) {
        self.newly_hidden.clear();
        if !self.weighted {
            return;
        }
        let s = self.next_vstamp();
        for b in &self.bnd {
            for &x in &b.verts {
                if x != INFINITE && x != rp {
                    self.vmark[x as usize] = s;
                }
            }
        }
        for &c in &self.cavity {
            for x in self.cells[c as usize].v {
                if x != INFINITE && self.vmark[x as usize] != s {
                    self.vmark[x as usize] = s;
                    self.newly_hidden.push(x);
                }
            }
        }
    }

    /// Replaces the cavity by the cells joining the new vertex `v` to the boundary facets.
    /// The cavity's cells are recycled for the first new cells.
    #[inline(never)]
    fn star_cavity(&mut self, v: u32) -> Result<(), TriangulationError> {
        self.swallowed_vertices(v);
        let nb = self.bnd.len();
        let ncav = self.cavity.len();
        self.new_cells.clear();
        if self.journal_on && !self.journal.rebuilt {
            for k in 0..ncav {
                let c = self.cavity[k];
                self.journal.destroyed.push((c, self.cells[c as usize].v));
            }
        }
        for k in 0..ncav {
            let c = self.cavity[k] as usize;
            if !self.cells[c].v.contains(&INFINITE) {
                self.finite_cells -= 1;
            }
        }
        let bnd = std::mem::take(&mut self.bnd);
        for (k, b) in bnd.iter().enumerate() {
            let nc = if k < ncav {
                self.cavity[k]
            } else {
                self.alloc_cell()?
            };
            let vs = b.verts;
            if vs[0].max(vs[1]).max(vs[2]).max(vs[3]) != INFINITE {
                self.finite_cells += 1;
            }
            let j = b.j as usize;
            let (o, m) = (b.outer >> 2, (b.outer & 3) as usize);
            debug_assert!((nc as usize) < self.cells.len() && (o as usize) < self.cells.len());
            // SAFETY: nc was just allocated or recycled, o is a live neighbour; both index
            // the cell array.
            unsafe {
                let cell = self.cells.get_unchecked_mut(nc as usize);
                cell.v = vs;
                cell.n[j] = b.outer;
                self.cells.get_unchecked_mut(o as usize).n[m] = (nc << 2) | j as u32;
            }
            if self.vcell_fresh {
                for &x in &vs {
                    if x != INFINITE {
                        debug_assert!((x as usize) < self.vcell.len());
                        // SAFETY: finite ids of cell vertices are stored points.
                        unsafe { *self.vcell.get_unchecked_mut(x as usize) = nc };
                    }
                }
            }
            self.new_cells.push(nc);
        }
        if !self.link_new_cells_local(&bnd) {
            self.link_new_cells_hashed(&bnd);
        }
        // The cavity cells were overwritten (their marks with them); unmark the others.
        for &t in &self.tested {
            // SAFETY: tested cells are live cells outside the cavity.
            unsafe { self.cells.get_unchecked_mut(t as usize).n[1] &= LINK };
        }
        self.marked = false;
        // A weighted insertion can swallow more cells than it creates.
        for k in nb..ncav {
            let c = self.cavity[k];
            self.cells[c as usize].v = [DEAD; 4];
            self.cells[c as usize].n[0] = self.free_head;
            self.free_head = c;
            self.live_cells -= 1;
        }
        self.bnd = bnd;
        for k in 0..self.newly_hidden.len() {
            let h = self.newly_hidden[k];
            self.vcell[h as usize] = V_HIDDEN;
            self.hidden.push(h);
            self.live_vertices -= 1;
        }
        self.live_vertices += 1;
        self.last_cell = *self.new_cells.last().unwrap();
        self.vcell[v as usize] = self.last_cell;
        if self.journal_on && !self.journal.rebuilt {
            self.journal.created.extend_from_slice(&self.new_cells);
            self.journal.ops += 1;
        }
        Ok(())
    }

    /// First half of a two-phase insertion: locates `p`, and when it would become a vertex,
    /// computes its conflict zone ([`Triangulation::cavity`]) without changing anything.
    /// Follow with [`Triangulation::commit_insertion`] (or just drop the preparation); the
    /// triangulation must not be modified in between.
    ///
    /// # Errors
    /// [`TriangulationError::InvalidPoint`], [`TriangulationError::InvalidWeight`].
    pub fn prepare_insertion(&mut self, p: DVec3, w: f64, hint: Option<CellId>) -> Result<Prepared, TriangulationError> {
        self.prepared = None;
        self.clear_marks();
        if !crate::geometry::is_valid_point(p) {
            return Err(TriangulationError::InvalidPoint { index: self.pts.len(), point: p.to_array() });
        }
        if !(w.is_finite() && (0.0..=1e60).contains(&w)) {
            return Err(TriangulationError::InvalidWeight { index: self.pts.len(), weight: w });
        }
        if !self.is_3d() {
            return Ok(Prepared::NotThreeDimensional);
        }
        if w != 0.0 {
            self.weighted = true;
        }
        let rank = self.pts.len() as u32;
        let h = match hint {
            Some(c) => c.0,
            None => self.grid_hint(p),
        };
        let c = self.locate_raw(p, h);
        let cvs = self.cells[c as usize].v;
        if !cvs.contains(&INFINITE) {
            for &u in &cvs {
                if self.pts[u as usize] == p {
                    let wu = self.wts[u as usize];
                    if !self.weighted || wu == w {
                        return Ok(Prepared::Duplicate(VertexId(u)));
                    }
                    if w < wu {
                        return Ok(Prepared::Hidden);
                    }
                }
            }
            if self.weighted && !self.conflict(c, p, w, rank) {
                return Ok(Prepared::Hidden);
            }
        }
        self.find_cavity(c, p, w, rank);
        self.prepared = Some((p, w, self.stamp));
        Ok(Prepared::Cavity)
    }

    /// The cells of the prepared insertion's conflict zone.
    pub fn cavity(&self) -> &[u32] {
        &self.cavity
    }

    /// Second half of a two-phase insertion: inserts the prepared point, which gets the next
    /// vertex id. The new cells are then in [`Triangulation::last_new_cells`].
    ///
    /// # Panics
    /// When no insertion is prepared, or the triangulation changed since it was.
    pub fn commit_insertion(&mut self) -> Result<VertexId, TriangulationError> {
        let (p, w, stamp) = self.prepared.take().expect("commit_insertion without prepare_insertion");
        assert_eq!(stamp, self.stamp, "the triangulation changed between prepare and commit");
        let v = self.push_point(p, w)?;
        self.star_cavity(v)?;
        self.grid_record(p);
        Ok(VertexId(v))
    }

    /// Links the new cells of a cavity to each other through their faces containing the new
    /// vertex. Each such face is identified by its oriented edge on the cavity boundary (the
    /// two cells sharing it see the edge in opposite directions), indexed in a small dense
    /// table by local numbers of the boundary vertices: one pass writes every half-edge, a
    /// second reads every partner, without a branch on "already seen". Returns false (and
    /// does nothing) when the cavity boundary has more than 64 vertices.
    fn link_new_cells_local(&mut self, bnd: &[Bnd]) -> bool {
        const W: usize = 64;
        // Local numbers in a table by vertex id (entry `id + 1`; the infinite vertex wraps
        // to entry 0), valid for the entries stamped with this insertion's stamp: no
        // probing, and no branch on whether a vertex was seen (a coin toss).
        let need = self.pts.len() + 1;
        if self.vloc.len() < need {
            self.vloc.resize(need.max(self.vloc.len() * 3 / 2), 0);
        }
        if self.etable.len() < W * W {
            self.etable.resize(W * W, 0);
        }
        self.lstamp = (self.lstamp + 1) & 0x00FF_FFFF;
        if self.lstamp == 0 {
            self.vloc.iter_mut().for_each(|x| *x = 0);
            self.lstamp = 1;
        }
        let stamp = self.lstamp << 8;
        let mut nloc = 0u32;
        self.locs.clear();
        let vloc = &mut self.vloc;
        let table = &mut self.etable;
        let locs = &mut self.locs;
        // Pass 1: number the facet vertices and write every half-edge. The local numbers
        // are written bytewise into their record in place and read back bytewise (a local
        // array written bytewise and then copied whole would stall store forwarding). The
        // loops run on tables indexed by the facet's `j`, not on code specialised per `j`:
        // that branch is unpredictable (tried: 5% slower with 4% fewer instructions).
        for (k, b) in bnd.iter().enumerate() {
            let j = b.j as usize;
            locs.push([0u8; 4]);
            let l = locs.last_mut().expect("just pushed");
            for &x in &OTHER3[j] {
                let slot = b.verts[x as usize].wrapping_add(1) as usize;
                debug_assert!(slot < vloc.len());
                // SAFETY: ids of stored points are < pts.len() (and INFINITE wraps to 0).
                let e = unsafe { vloc.get_unchecked_mut(slot) };
                let fresh = *e & !0xFF != stamp;
                let li = if fresh { nloc } else { *e & 0xFF };
                *e = stamp | li;
                nloc += fresh as u32;
                l[x as usize] = li as u8;
            }
            if nloc as usize > W {
                return false;
            }
            let nc = self.new_cells[k];
            for &(i, a, bb) in &ORIENTED_EDGE[j] {
                let slot = l[a as usize] as usize * W + l[bb as usize] as usize;
                // SAFETY: local numbers are < W (checked above), so slot < W * W.
                unsafe { *table.get_unchecked_mut(slot) = (nc << 2) | i as u32 };
            }
        }
        // Pass 2: every face reads its partner's half-edge, written in place (not through a
        // local copy of the links: the same stall).
        for (k, b) in bnd.iter().enumerate() {
            let nc = self.new_cells[k] as usize;
            let l = &self.locs[k];
            let links = &mut self.cells[nc].n;
            for &(i, a, bb) in &ORIENTED_EDGE[b.j as usize] {
                let slot = l[bb as usize] as usize * W + l[a as usize] as usize;
                // SAFETY: as above; i < 4.
                unsafe { *links.get_unchecked_mut(i as usize) = *table.get_unchecked(slot) };
            }
        }
        true
    }

    /// [`Triangulation::link_new_cells_local`] for large cavities: an edge hash map.
    fn link_new_cells_hashed(&mut self, bnd: &[Bnd]) {
        let mut edges = std::mem::take(&mut self.edges);
        edges.reset(bnd.len() * 3 / 2 + 4);
        for (k, b) in bnd.iter().enumerate() {
            let nc = self.new_cells[k];
            let vs = b.verts;
            for &(i, x, y) in &FACES_WITH[b.j as usize] {
                let key = edge_key(vs[x as usize], vs[y as usize]);
                if let Some(l) = edges.take_or_put(key, (nc << 2) | i as u32) {
                    let (oc, oi) = (l >> 2, (l & 3) as usize);
                    self.cells[nc as usize].n[i as usize] = l;
                    self.cells[oc as usize].n[oi] = (nc << 2) | i as u32;
                }
            }
        }
        self.edges = edges;
    }

    /// The cells created by the last successful insertion (or removal).
    pub fn last_new_cells(&self) -> &[u32] {
        &self.new_cells
    }

    /// Vertices hidden by the last insertion.
    pub fn last_hidden(&self) -> &[u32] {
        &self.newly_hidden
    }

    /// The conflict zone of a point without inserting it.
    ///
    /// Returns `None` when the point would not be inserted: it is a duplicate of a vertex or
    /// (weighted) hidden, or the triangulation is not 3D.
    pub fn conflict_zone(
        &mut self,
        p: DVec3,
        w: f64,
        hint: Option<CellId>,
    ) -> Result<Option<ConflictZone>, TriangulationError> {
        if !crate::geometry::is_valid_point(p) {
            return Err(TriangulationError::InvalidPoint {
                index: self.pts.len(),
                point: p.to_array(),
            });
        }
        if !self.is_3d() {
            return Ok(None);
        }
        let rank = self.pts.len() as u32; // the rank the point would get if inserted
        let c = self.locate_raw(p, hint.map(|c| c.0).unwrap_or(NO_CELL));
        let cvs = self.cells[c as usize].v;
        if !cvs.contains(&INFINITE) {
            // A point on a vertex is that vertex again unless it is heavier (a weighted
            // point, even in a triangulation that has none yet).
            let weighted = self.weighted || w != 0.0;
            if cvs.iter().any(|&u| self.pts[u as usize] == p && (w <= self.wts[u as usize] || !weighted)) {
                return Ok(None);
            }
            let was_weighted = self.weighted;
            self.weighted |= w != 0.0;
            let hidden = !self.conflict(c, p, w, rank);
            self.weighted = was_weighted;
            if hidden {
                return Ok(None);
            }
        }
        let was_weighted = self.weighted;
        self.weighted |= w != 0.0;
        self.find_cavity(c, p, w, rank);
        self.swallowed_vertices(rank);
        self.weighted = was_weighted;
        let zone = self.conflict_zone_result();
        self.clear_marks();
        Ok(Some(zone))
    }

    fn conflict_zone_result(&self) -> ConflictZone {
        ConflictZone {
            cells: self.cavity.iter().map(|&c| CellId(c)).collect(),
            boundary: self
                .bnd
                .iter()
                .map(|b| {
                    // The boundary facet as seen from the conflicting cell.
                    let outer = b.outer;
                    let n = (outer >> 2) as usize;
                    let m = (outer & 3) as usize;
                    let back = self.cells[n].n[m] & LINK;
                    (CellId(back >> 2), (back & 3) as u8)
                })
                .collect(),
            hidden_vertices: self.newly_hidden.iter().map(|&v| VertexId(v)).collect(),
        }
    }
}

/// For a new cell whose boundary facet is opposite index `j` (the new vertex is at `j`): the
/// three faces containing the new vertex, as (face index i, x, y) with x, y the two indices
/// other than i and j (the face's edge on the cavity boundary).
const FACES_WITH: [[(u8, u8, u8); 3]; 4] = {
    let mut t = [[(0u8, 0u8, 0u8); 3]; 4];
    let mut j = 0;
    while j < 4 {
        let mut n = 0;
        let mut i = 0;
        while i < 4 {
            if i != j {
                let mut o = [0u8; 2];
                let mut m = 0;
                let mut x = 0;
                while x < 4 {
                    if x != i && x != j {
                        o[m] = x as u8;
                        m += 1;
                    }
                    x += 1;
                }
                t[j][n] = (i as u8, o[0], o[1]);
                n += 1;
            }
            i += 1;
        }
        j += 1;
    }
    t
};

/// For a new cell whose new vertex is at index `j`: its three faces containing the new
/// vertex, as (face index i, a, b) where `(v_j, v_a, v_b)` is the face's outward orientation
/// ([`crate::util::OUTWARD`]'s convention, rotated to start at `j`): the boundary edge
/// `a -> b` is seen as `b -> a` by the other new cell on that face.
const ORIENTED_EDGE: [[(u8, u8, u8); 3]; 4] = {
    // Outward orientation of face i of a positively oriented cell.
    const OUT: [[u8; 3]; 4] = [[1, 2, 3], [0, 3, 2], [0, 1, 3], [0, 2, 1]];
    let mut t = [[(0u8, 0u8, 0u8); 3]; 4];
    let mut j = 0;
    while j < 4 {
        let mut n = 0;
        let mut i = 0;
        while i < 4 {
            if i != j {
                let o = OUT[i];
                let (a, b) = if o[0] as usize == j {
                    (o[1], o[2])
                } else if o[1] as usize == j {
                    (o[2], o[0])
                } else {
                    (o[0], o[1])
                };
                t[j][n] = (i as u8, a, b);
                n += 1;
            }
            i += 1;
        }
        j += 1;
    }
    t
};

/// The three indices in 0..4 other than `j`.
/// For each vertex i of a cell, the other three in an order such that
/// `orient3d(q[f0], q[f1], q[f2], x)` is the orientation of the cell with `q[i]` replaced
/// by `x` (an even permutation of the arguments).
const WALK_FACE: [[u8; 3]; 4] = [[1, 3, 2], [0, 2, 3], [0, 3, 1], [0, 1, 2]];

const OTHER3: [[u8; 3]; 4] = [[1, 2, 3], [0, 2, 3], [0, 1, 3], [0, 1, 2]];

/// Are three points exactly collinear (in 3D)?
pub(super) fn collinear(a: DVec3, b: DVec3, c: DVec3) -> bool {
    use robust::{orient2d, Coord};
    let o = |ax: f64, ay: f64, bx: f64, by: f64, cx: f64, cy: f64| {
        orient2d(Coord { x: ax, y: ay }, Coord { x: bx, y: by }, Coord { x: cx, y: cy })
    };
    o(a.x, a.y, b.x, b.y, c.x, c.y) == 0.0
        && o(a.y, a.z, b.y, b.z, c.y, c.z) == 0.0
        && o(a.z, a.x, b.z, b.x, c.z, c.x) == 0.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn walk_faces_keep_the_orientation_of_the_replaced_cell() {
        let mut r = crate::rng::Rng::new(11);
        let mut pt = || DVec3::new(r.next_f64(), r.next_f64(), r.next_f64());
        for _ in 0..200 {
            let q = [pt(), pt(), pt(), pt()];
            let x = pt();
            for (i, f) in WALK_FACE.iter().enumerate() {
                let mut t = q;
                t[i] = x;
                let want = predicates::orient3d(t[0], t[1], t[2], t[3]);
                let got = predicates::orient3d(q[f[0] as usize], q[f[1] as usize], q[f[2] as usize], x);
                assert_eq!(got, want, "vertex {i}");
                assert!(!f.contains(&(i as u8)));
            }
        }
    }
}
