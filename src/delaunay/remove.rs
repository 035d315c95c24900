//! Vertex removal and vertex move.

use crate::util::sort::CompactSort;
use super::insert::Outcome;
use super::*;
use crate::geometry::predicates::{orient3d, Sign};

/// A face of a cell as (sorted vertex triple, orientation parity).
fn oriented_face(t: [u32; 4], k: usize) -> ([u32; 3], bool) {
    let mut f = [0u32; 3];
    let mut n = 0;
    for (i, &x) in t.iter().enumerate() {
        if i != k {
            f[n] = x;
            n += 1;
        }
    }
    // Parity of moving vertex k to the front, then of sorting the remaining three.
    let mut parity = k % 2 == 1;
    for i in 0..3 {
        for j in 0..2 - i {
            if f[j] > f[j + 1] {
                f.swap(j, j + 1);
                parity = !parity;
            }
        }
    }
    (f, parity)
}

impl Triangulation {
    /// Removes vertex `v`, keeping the triangulation Delaunay (regular). Points that `v`
    /// was hiding and that are no longer hidden become vertices again.
    ///
    /// # Errors
    /// [`TriangulationError::NotAVertex`]; [`TriangulationError::NotThreeDimensional`] if
    /// fewer than four non-coplanar vertices would remain.
    pub fn remove(&mut self, v: VertexId) -> Result<(), TriangulationError> {
        let v = v.0;
        let star = self.star(v)?;
        if self.live_vertices <= 4 {
            return Err(TriangulationError::NotThreeDimensional {
                operation: "remove a vertex",
            });
        }
        let bbox = self.star_bbox(&star);
        if !self.fill_hole(v, &star)? {
            // The link is flat (v is the only vertex off a plane of the hull): rebuild.
            self.rebuild_without(v)?;
        }
        self.vcell[v as usize] = V_REMOVED;
        self.live_vertices -= 1;
        self.reinsert_hidden_in(bbox)?;
        Ok(())
    }

    /// Bounding box of the finite vertices of a set of cells.
    fn star_bbox(&self, star: &[u32]) -> (DVec3, DVec3) {
        let mut lo = DVec3::splat(f64::INFINITY);
        let mut hi = DVec3::splat(f64::NEG_INFINITY);
        let mut unbounded = false;
        for &c in star {
            for x in self.cells[c as usize].v {
                if x == INFINITE {
                    unbounded = true;
                } else {
                    lo = lo.min(self.pts[x as usize]);
                    hi = hi.max(self.pts[x as usize]);
                }
            }
        }
        if unbounded {
            (DVec3::splat(f64::NEG_INFINITY), DVec3::splat(f64::INFINITY))
        } else {
            (lo, hi)
        }
    }

    /// After a removal, points hidden inside `bbox` may have become visible.
    fn reinsert_hidden_in(&mut self, bbox: (DVec3, DVec3)) -> Result<(), TriangulationError> {
        if self.hidden.is_empty() {
            return Ok(());
        }
        let candidates: Vec<u32> = self
            .hidden
            .iter()
            .copied()
            .filter(|&h| {
                let p = self.pts[h as usize];
                self.vcell[h as usize] == V_HIDDEN
                    && p.cmpge(bbox.0).all()
                    && p.cmple(bbox.1).all()
            })
            .collect();
        if candidates.is_empty() {
            return Ok(());
        }
        self.hidden.retain(|h| !candidates.contains(h));
        for h in candidates {
            self.vcell[h as usize] = V_PENDING;
            let out = self.insert_vertex(h, self.last_cell)?;
            match out {
                Outcome::Inserted => {}
                Outcome::Hidden => {
                    self.vcell[h as usize] = V_HIDDEN;
                    self.hidden.push(h);
                }
                Outcome::Duplicate(u) => {
                    self.vcell[h as usize] = V_DUPLICATE;
                    self.duplicates.push((h, u));
                }
            }
        }
        Ok(())
    }

    /// Fills the hole of `v`'s star with the cells of the triangulation of its link that lie
    /// inside the hole. Returns false (and changes nothing) when the link's finite vertices
    /// are coplanar.
    fn fill_hole(&mut self, v: u32, star: &[u32]) -> Result<bool, TriangulationError> {
        // Link vertices, sorted by id: the small triangulation gives them ids in this order,
        // so its symbolic perturbation agrees with ours.
        let mut link: Vec<u32> = star
            .iter()
            .flat_map(|&c| self.cells[c as usize].v)
            .filter(|&x| x != v && x != INFINITE)
            .collect();
        link.compact_sort();
        link.dedup();
        let mut small = Triangulation::with_capacity(link.len());
        for &x in &link {
            let p = self.pts[x as usize];
            let w = self.wts[x as usize];
            // Points are valid (they are in this triangulation).
            let id = small.push_point(p, w)?;
            debug_assert_eq!(id as usize, small.pts.len() - 1);
        }
        small.weighted = self.weighted;
        for id in 0..link.len() as u32 {
            let hint = small.last_cell;
            small.insert_stored(id, hint)?;
        }
        if !small.is_3d() {
            return Ok(false);
        }
        let map = |s: u32| if s == INFINITE { INFINITE } else { link[s as usize] };
        // Index the small triangulation's faces (sorted, for binary search: the fill is
        // on the hot path of vertex moves).
        let mut faces: Vec<(([u32; 3], bool), u32, u8)> = Vec::with_capacity(small.cells.len() * 4);
        for c in 0..small.cells.len() {
            let t = small.cells[c].v;
            if t[0] == DEAD {
                continue;
            }
            let tb = [map(t[0]), map(t[1]), map(t[2]), map(t[3])];
            for k in 0..4 {
                faces.push((oriented_face(tb, k), c as u32, k as u8));
            }
        }
        faces.compact_sort_by_key(|f| f.0);
        // Boundary facets of the hole: faces of star cells opposite v.
        // For each: (outer cell link, the small cell on the hole side and its face index).
        let ns = small.cells.len();
        let mut in_hole = vec![false; ns];
        // Per small cell, the faces on the hole's boundary (bit k: face k).
        let mut bmask = vec![0u8; ns];
        let mut boundary: Vec<(u32, u32, usize)> = Vec::new(); // (outer link, small cell, face)
        for &c in star {
            let t = self.cells[c as usize].v;
            let k = t.iter().position(|&x| x == v).unwrap();
            let key = oriented_face(t, k);
            let Ok(i) = faces.binary_search_by_key(&key, |f| f.0) else {
                // Should not happen with consistent predicates.
                return Err(TriangulationError::NotThreeDimensional {
                    operation: "remove a vertex (inconsistent link triangulation)",
                });
            };
            let (sc, sk) = (faces[i].1, faces[i].2 as usize);
            boundary.push((self.cells[c as usize].n[k] & LINK, sc, sk));
            in_hole[sc as usize] = true;
            bmask[sc as usize] |= 1 << sk;
        }
        // Flood fill inside the hole across faces that are not hole boundary facets.
        let mut stack: Vec<u32> = (0..ns as u32).filter(|&c| in_hole[c as usize]).collect();
        while let Some(sc) = stack.pop() {
            for k in 0..4 {
                if bmask[sc as usize] & (1 << k) != 0 {
                    continue;
                }
                let n = small.cells[sc as usize].n[k] >> 2;
                if !in_hole[n as usize] {
                    in_hole[n as usize] = true;
                    stack.push(n);
                }
            }
        }
        // Replace the star by the fill.
        let small_cells: Vec<u32> = (0..ns as u32).filter(|&c| in_hole[c as usize]).collect();
        if self.journal_on && !self.journal.rebuilt {
            for &c in star {
                self.journal.destroyed.push((c, self.cells[c as usize].v));
            }
        }
        for &c in star {
            self.free_cell(c);
        }
        self.new_cells.clear();
        // Small cell -> its cell in the triangulation.
        let mut big = vec![NO_CELL; ns];
        for &sc in &small_cells {
            let nc = self.alloc_cell()?;
            let t = small.cells[sc as usize].v;
            let tb = [map(t[0]), map(t[1]), map(t[2]), map(t[3])];
            self.set_cell(nc, tb);
            big[sc as usize] = nc;
            self.new_cells.push(nc);
        }
        for &sc in &small_cells {
            let nc = big[sc as usize];
            for k in 0..4 {
                if bmask[sc as usize] & (1 << k) != 0 {
                    continue;
                }
                let l = small.cells[sc as usize].n[k];
                let nn = big[(l >> 2) as usize];
                self.cells[nc as usize].n[k] = (nn << 2) | (l & 3);
            }
        }
        for &(outer, sc, sk) in &boundary {
            let nc = big[sc as usize];
            self.link(nc, sk, outer >> 2, (outer & 3) as usize);
        }
        for &nc in &self.new_cells {
            for x in self.cells[nc as usize].v {
                if x != INFINITE {
                    self.vcell[x as usize] = nc;
                }
            }
        }
        self.last_cell = *self.new_cells.last().unwrap_or(&self.any_cell());
        if self.journal_on && !self.journal.rebuilt {
            self.journal.created.extend_from_slice(&self.new_cells);
            self.journal.ops += 1;
        }
        Ok(true)
    }

    /// Rebuilds the whole triangulation without `v` (rare fallback for hull vertices with a
    /// flat link).
    fn rebuild_without(&mut self, v: u32) -> Result<(), TriangulationError> {
        let keep: Vec<u32> = (0..self.pts.len() as u32)
            .filter(|&x| x != v && self.vcell[x as usize] < V_REMOVED)
            .collect();
        // Is the rest still 3D?
        let mut probe = Triangulation::new();
        for &x in &keep {
            probe.push_point(self.pts[x as usize], self.wts[x as usize])?;
            probe.pending.push(probe.pts.len() as u32 - 1);
            if probe.find_simplex().is_some() {
                break;
            }
        }
        if probe.find_simplex().is_none() {
            return Err(TriangulationError::NotThreeDimensional {
                operation: "remove this vertex",
            });
        }
        self.journal_rebuilt();
        self.cells.clear();
        self.cavity.clear();
        self.tested.clear();
        self.marked = false;
        self.free_head = NO_CELL;
        self.live_cells = 0;
        self.finite_cells = 0;
        self.live_vertices = 0;
        self.last_cell = NO_CELL;
        for &x in &keep {
            self.vcell[x as usize] = V_PENDING;
        }
        self.vcell[v as usize] = V_REMOVED;
        for x in keep {
            let hint = self.last_cell;
            let r = self.insert_stored(x, hint)?;
            if let Insertion::Inserted(_) | Insertion::Pending(_) = r {
            } else {
                // A former vertex stays a vertex after removing another one.
                debug_assert!(false, "vertex {x} lost on rebuild: {r:?}");
            }
        }
        // live_vertices was recounted by the insertions; remove() subtracts one for v.
        self.live_vertices += 1;
        Ok(())
    }

    /// Moves vertex `v` to `p`, keeping the triangulation Delaunay (regular) and `v`'s id.
    ///
    /// When the move does not change the combinatorics it is done in place; otherwise the
    /// vertex is removed and reinserted. Returns the vertex's state afterwards (a weighted
    /// vertex can become hidden at its new position).
    ///
    /// # Errors
    /// [`TriangulationError::NotAVertex`], [`TriangulationError::InvalidPoint`],
    /// [`TriangulationError::MoveOntoVertex`] (the vertex stays where it was).
    pub fn move_vertex(&mut self, v: VertexId, p: DVec3) -> Result<VertexState, TriangulationError> {
        let id = v.0;
        if !crate::geometry::is_valid_point(p) {
            return Err(TriangulationError::InvalidPoint {
                index: id as usize,
                point: p.to_array(),
            });
        }
        let star = self.star(id)?;
        let old = self.pts[id as usize];
        // The static filter needs a box containing every position tested.
        self.cover(p);
        if old == p {
            return Ok(VertexState::Vertex);
        }
        let old_box = self.star_bbox(&star);
        self.pts[id as usize] = p;
        if self.star_is_valid(&star) {
            // Same cells, new geometry: recorded as destroyed and created again.
            if self.journal_on && !self.journal.rebuilt {
                for &c in &star {
                    self.journal.destroyed.push((c, self.cells[c as usize].v));
                }
                self.journal.created.extend_from_slice(&star);
                self.journal.ops += 1;
            }
            if self.weighted {
                // Points hidden under the old star may be visible now.
                let new_box = self.star_bbox(&star);
                self.reinsert_hidden_in((old_box.0.min(new_box.0), old_box.1.max(new_box.1)))?;
            }
            return Ok(VertexState::Vertex);
        }
        self.pts[id as usize] = old;
        let hint = self.vcell[id as usize];
        self.remove(v)?;
        // Reinsert under the same id at the new position.
        self.pts[id as usize] = p;
        self.vcell[id as usize] = V_PENDING;
        let c = self.locate_raw(p, hint);
        let on_vertex = self.cells[c as usize].v
            .iter()
            .find(|&&u| u != INFINITE && self.pts[u as usize] == p)
            .copied();
        if let Some(other) = on_vertex {
            if !self.weighted || self.wts[other as usize] == self.wts[id as usize] {
                // Put it back where it was.
                self.pts[id as usize] = old;
                let out = self.insert_vertex(id, hint)?;
                debug_assert_eq!(out, Outcome::Inserted);
                return Err(TriangulationError::MoveOntoVertex { vertex: id, other });
            }
        }
        let out = self.insert_vertex(id, c)?;
        Ok(match self.record_outcome(id, out) {
            Insertion::Inserted(_) => VertexState::Vertex,
            Insertion::Hidden(_) => VertexState::Hidden,
            _ => VertexState::Duplicate,
        })
    }

    /// Inserts the removed vertex `v` again, at `p` with weight `w`, under its own id (and so
    /// with its own symbolic-perturbation rank): the second half of a move that the caller
    /// splits in two, to inspect the triangulation without `v` in between (e.g. the conflict
    /// zones of candidate positions, [`Triangulation::conflict_zone`]). `hint` is a cell
    /// near `p`. Returns the vertex's state afterwards (a weighted point can be hidden).
    ///
    /// # Errors
    /// [`TriangulationError::NotAVertex`] when `v` is not a removed vertex;
    /// [`TriangulationError::InvalidPoint`], [`TriangulationError::InvalidWeight`];
    /// [`TriangulationError::MoveOntoVertex`] when another vertex is exactly at `p` (with the
    /// same weight). After an error `v` stays removed and nothing changed.
    pub fn reinsert(&mut self, v: VertexId, p: DVec3, w: f64, hint: Option<CellId>) -> Result<VertexState, TriangulationError> {
        let id = v.0;
        if (id as usize) >= self.vcell.len() || self.vcell[id as usize] != V_REMOVED {
            return Err(TriangulationError::NotAVertex { vertex: id });
        }
        if !crate::geometry::is_valid_point(p) {
            return Err(TriangulationError::InvalidPoint { index: id as usize, point: p.to_array() });
        }
        if !(w.is_finite() && (0.0..=1e60).contains(&w)) {
            return Err(TriangulationError::InvalidWeight { index: id as usize, weight: w });
        }
        if !self.is_3d() {
            return Err(TriangulationError::NotThreeDimensional { operation: "reinsert a vertex" });
        }
        self.clear_marks();
        self.cover(p);
        let h = match hint {
            Some(c) => c.0,
            None => self.grid_hint(p),
        };
        let c = self.locate_raw(p, h);
        let on_vertex = self.cells[c as usize]
            .v
            .iter()
            .find(|&&u| u != INFINITE && self.pts[u as usize] == p)
            .copied();
        if let Some(other) = on_vertex {
            if !(self.weighted || w != 0.0) || self.wts[other as usize] == w {
                return Err(TriangulationError::MoveOntoVertex { vertex: id, other });
            }
        }
        self.weighted |= w != 0.0;
        self.pts[id as usize] = p;
        self.wts[id as usize] = w;
        self.vcell[id as usize] = V_PENDING;
        let out = self.insert_vertex(id, c)?;
        Ok(match self.record_outcome(id, out) {
            Insertion::Inserted(_) => VertexState::Vertex,
            Insertion::Hidden(_) => VertexState::Hidden,
            _ => VertexState::Duplicate,
        })
    }

    /// Changes the weight of vertex `v` to `w`, keeping the triangulation regular and `v`'s
    /// id: in place when the star stays locally regular, otherwise by removal and
    /// reinsertion. Returns the vertex's state afterwards (a lighter vertex can become hidden;
    /// a heavier one can hide its neighbours, which then become hidden points).
    ///
    /// # Errors
    /// [`TriangulationError::NotAVertex`], [`TriangulationError::InvalidWeight`] (the weight
    /// stays as it was).
    pub fn set_weight(&mut self, v: VertexId, w: f64) -> Result<VertexState, TriangulationError> {
        let id = v.0;
        if !(w.is_finite() && (0.0..=1e60).contains(&w)) {
            return Err(TriangulationError::InvalidWeight { index: id as usize, weight: w });
        }
        let star = self.star(id)?;
        let old = self.wts[id as usize];
        if old == w {
            return Ok(VertexState::Vertex);
        }
        let was_weighted = self.weighted;
        self.weighted |= w != 0.0;
        self.wts[id as usize] = w;
        if self.star_is_valid(&star) {
            if self.journal_on && !self.journal.rebuilt {
                for &c in &star {
                    self.journal.destroyed.push((c, self.cells[c as usize].v));
                }
                self.journal.created.extend_from_slice(&star);
                self.journal.ops += 1;
            }
            if w < old {
                // Points hidden under the star may be visible now.
                let b = self.star_bbox(&star);
                self.reinsert_hidden_in(b)?;
            }
            return Ok(VertexState::Vertex);
        }
        self.wts[id as usize] = old;
        self.weighted = was_weighted | (old != 0.0);
        let hint = self.vcell[id as usize];
        self.remove(v)?;
        self.weighted |= w != 0.0;
        self.wts[id as usize] = w;
        self.vcell[id as usize] = V_PENDING;
        let p = self.pts[id as usize];
        let c = self.locate_raw(p, hint);
        let out = self.insert_vertex(id, c)?;
        Ok(match self.record_outcome(id, out) {
            Insertion::Inserted(_) => VertexState::Vertex,
            Insertion::Hidden(_) => VertexState::Hidden,
            _ => VertexState::Duplicate,
        })
    }

    /// With `v` at its new position: are the star cells positive and all their facets
    /// locally Delaunay (regular)? For a weighted vertex the star must also not hide any
    /// other vertex, which the local tests imply.
    fn star_is_valid(&self, star: &[u32]) -> bool {
        for &c in star {
            let t = self.cells[c as usize].v;
            if !t.contains(&INFINITE) {
                let q = |i: usize| self.pts[t[i] as usize];
                if orient3d(q(0), q(1), q(2), q(3)) != Sign::Positive {
                    return false;
                }
            }
        }
        for &c in star {
            let t = self.cells[c as usize].v;
            for k in 0..4 {
                let l = self.cells[c as usize].n[k] & LINK;
                let (n, m) = (l >> 2, (l & 3) as usize);
                let opp_n = self.cells[n as usize].v[m];
                if opp_n != INFINITE {
                    if self.conflict(c, self.pts[opp_n as usize], self.wts[opp_n as usize], opp_n) {
                        return false;
                    }
                } else {
                    let opp_c = t[k];
                    if opp_c == INFINITE {
                        continue;
                    }
                    if self.conflict(n, self.pts[opp_c as usize], self.wts[opp_c as usize], opp_c) {
                        return false;
                    }
                }
            }
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn oriented_faces_of_neighbours_have_opposite_parity() {
        // Cells (0,1,2,3) and (1,0,2,4) share face {0,1,2}; both orientations are the
        // "positive" convention when 3 and 4 lie on opposite sides.
        let a = oriented_face([0, 1, 2, 3], 3);
        let b = oriented_face([1, 0, 2, 4], 3);
        assert_eq!(a.0, b.0);
        assert_ne!(a.1, b.1);
        // Same cell written with an even permutation: same oriented face.
        let c = oriented_face([1, 2, 0, 3], 3);
        assert_eq!(a, c);
    }
}
