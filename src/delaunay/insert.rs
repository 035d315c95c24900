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
        let out = self.insert_vertex(v, hint)?;
        Ok(self.record_outcome(v, out))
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
                let va = self.cv[cells[a] as usize];
                for b in 0..cells.len() {
                    if a == b {
                        continue;
                    }
                    let vb = self.cv[cells[b] as usize];
                    // Face i of a is shared with b if b contains the three other vertices.
                    let shared = (0..4).filter(|&k| k != i).all(|k| vb.contains(&va[k]));
                    if shared {
                        let j = (0..4).find(|&k| !va.contains(&vb[k])).unwrap();
                        self.cn[cells[a] as usize][i] = (cells[b] << 2) | j as u32;
                    }
                }
            }
        }
        for &c in &cells {
            let v = self.cv[c as usize];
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
        let c = self.locate_raw(p, hint.map(|c| c.0).unwrap_or(NO_CELL));
        if self.cv[c as usize].contains(&INFINITE) {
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
    pub(super) fn locate_raw(&mut self, p: DVec3, hint: u32) -> u32 {
        let mut c = if hint != NO_CELL
            && (hint as usize) < self.cv.len()
            && self.cv[hint as usize][0] != DEAD
        {
            hint
        } else {
            self.any_cell()
        };
        let mut prev = NO_CELL;
        'walk: loop {
            let v = self.cv[c as usize];
            if let Some(k) = v.iter().position(|&x| x == INFINITE) {
                let mut t = [DVec3::ZERO; 4];
                for j in 0..4 {
                    t[j] = if j == k { p } else { self.pts[v[j] as usize] };
                }
                if orient3d(t[0], t[1], t[2], t[3]) == Sign::Positive {
                    return c;
                }
                prev = c;
                c = self.cn[c as usize][k] >> 2;
                continue 'walk;
            }
            let q = [
                self.pts[v[0] as usize],
                self.pts[v[1] as usize],
                self.pts[v[2] as usize],
                self.pts[v[3] as usize],
            ];
            let r = self.walk_random();
            for k in 0..4 {
                let i = (r + k) & 3;
                let n = self.cn[c as usize][i] >> 2;
                if n == prev {
                    continue;
                }
                let mut t = q;
                t[i] = p;
                if orient3d(t[0], t[1], t[2], t[3]) == Sign::Negative {
                    prev = c;
                    c = n;
                    continue 'walk;
                }
            }
            return c;
        }
    }

    // ----- conflict tests ----------------------------------------------------------------

    /// Is the point (position `p`, weight `wp`, rank `rp`) in conflict with cell `c`?
    #[inline]
    pub(super) fn conflict(&self, c: u32, p: DVec3, wp: f64, rp: u32) -> bool {
        let v = self.cv[c as usize];
        if v[0] == INFINITE || v[1] == INFINITE || v[2] == INFINITE || v[3] == INFINITE {
            return self.hull_conflict(v, p, wp, rp);
        }
        let q = [
            self.pts[v[0] as usize],
            self.pts[v[1] as usize],
            self.pts[v[2] as usize],
            self.pts[v[3] as usize],
            p,
        ];
        let r = [v[0], v[1], v[2], v[3], rp];
        if self.weighted {
            let w = [
                self.wts[v[0] as usize],
                self.wts[v[1] as usize],
                self.wts[v[2] as usize],
                self.wts[v[3] as usize],
                wp,
            ];
            predicates::power_conflict(&q, &w, &r)
        } else {
            predicates::insphere_conflict(&q, &r)
        }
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
                r[j] = v[j];
            }
        }
        predicates::hull_conflict(&pos, &w, &r, k, p, wp, rp)
    }

    // ----- insertion ---------------------------------------------------------------------

    /// Inserts stored point `v` into the 3D triangulation.
    pub(super) fn insert_vertex(&mut self, v: u32, hint: u32) -> Result<Outcome, TriangulationError> {
        let p = self.pts[v as usize];
        let wp = self.wts[v as usize];
        let c = self.locate_raw(p, hint);
        let cvs = self.cv[c as usize];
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
    pub(super) fn find_cavity(&mut self, c: u32, p: DVec3, wp: f64, rp: u32) -> u32 {
        let s = self.next_stamp();
        self.cavity.clear();
        self.bnd.clear();
        self.stack.clear();
        self.mark[c as usize] = s;
        self.cavity.push(c);
        self.stack.push(c);
        while let Some(c) = self.stack.pop() {
            for j in 0..4 {
                let nb = self.cn[c as usize][j];
                let n = nb >> 2;
                let m = self.mark[n as usize];
                if m == s {
                    continue;
                }
                if m != s + 1 {
                    if self.conflict(n, p, wp, rp) {
                        self.mark[n as usize] = s;
                        self.cavity.push(n);
                        self.stack.push(n);
                        continue;
                    }
                    self.mark[n as usize] = s + 1;
                }
                let mut verts = self.cv[c as usize];
                verts[j] = rp;
                self.bnd.push(Bnd {
                    verts,
                    outer: nb,
                    j: j as u8,
                });
            }
        }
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
            for x in self.cv[c as usize] {
                if x != INFINITE && self.vmark[x as usize] != s {
                    self.vmark[x as usize] = s;
                    self.newly_hidden.push(x);
                }
            }
        }
    }

    /// Replaces the cavity by the cells joining the new vertex `v` to the boundary facets.
    fn star_cavity(&mut self, v: u32) -> Result<(), TriangulationError> {
        self.swallowed_vertices(v);
        let nb = self.bnd.len();
        self.edges.reset(nb * 3 / 2 + 4);
        self.new_cells.clear();
        // Recycle the cavity cells first.
        let mut reuse = std::mem::take(&mut self.cavity);
        for &c in &reuse {
            self.free_cell(c);
        }
        // free_cell pushed them on the free list in order; alloc pops them back.
        reuse.clear();
        self.cavity = reuse;
        let bnd = std::mem::take(&mut self.bnd);
        for b in &bnd {
            let nc = self.alloc_cell()?;
            self.set_cell(nc, b.verts);
            let j = b.j as usize;
            self.link(nc, j, b.outer >> 2, (b.outer & 3) as usize);
            for i in 0..4 {
                if i == j {
                    continue;
                }
                // Face i holds v and the two facet vertices other than verts[i].
                let (x, y) = other_two(i, j);
                let key = edge_key(b.verts[x], b.verts[y]);
                if let Some(o) = self.edges.take_or_put(key, (nc << 2) | i as u32) {
                    self.link(nc, i, o >> 2, (o & 3) as usize);
                }
            }
            for &x in &b.verts {
                if x != INFINITE {
                    self.vcell[x as usize] = nc;
                }
            }
            self.new_cells.push(nc);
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
        Ok(())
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
        let cvs = self.cv[c as usize];
        if !cvs.contains(&INFINITE) {
            if cvs.iter().any(|&u| self.pts[u as usize] == p && (w <= self.wts[u as usize] || !self.weighted)) {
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
        Ok(Some(ConflictZone {
            cells: self.cavity.iter().map(|&c| CellId(c)).collect(),
            boundary: self
                .bnd
                .iter()
                .map(|b| {
                    // The boundary facet as seen from the conflicting cell.
                    let outer = b.outer;
                    let n = (outer >> 2) as usize;
                    let m = (outer & 3) as usize;
                    let back = self.cn[n][m];
                    (CellId(back >> 2), (back & 3) as u8)
                })
                .collect(),
            hidden_vertices: self.newly_hidden.iter().map(|&v| VertexId(v)).collect(),
        }))
    }
}

/// The two indices in 0..4 other than `i` and `j` (i != j).
#[inline]
pub(super) fn other_two(i: usize, j: usize) -> (usize, usize) {
    let mut r = [0usize; 2];
    let mut k = 0;
    for x in 0..4 {
        if x != i && x != j {
            r[k] = x;
            k += 1;
        }
    }
    (r[0], r[1])
}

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
