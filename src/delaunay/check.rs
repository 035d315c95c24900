//! Structural and geometric validation of a triangulation.

use crate::util::sort::CompactSort;
use super::*;
use crate::geometry::predicates::{orient3d, Sign};

impl Triangulation {
    /// Checks the whole structure; returns a description of the first problem found.
    ///
    /// * every live cell has four distinct vertices, at most one of them infinite, all live;
    /// * neighbour links are mutual, mirror indices are right, and neighbours share the
    ///   three vertices of the face;
    /// * finite cells are positively oriented;
    /// * every facet is locally Delaunay (regular): the vertex opposite across it is not in
    ///   conflict with the cell (exact predicates, same perturbation) — which for a
    ///   triangulation implies the global empty-sphere (empty-power-sphere) property;
    /// * the incident cell of every vertex contains it; vertex and cell counts agree with the
    ///   Euler characteristic of a 3-sphere (V - E + F - C = 0 counting the infinite vertex).
    pub fn sanity_check(&self) -> Result<(), String> {
        if !self.is_3d() {
            return Ok(());
        }
        if !self.marked && self.cells.iter().any(|c| c.v[0] != DEAD && (c.n[0] | c.n[1]) & FLAG != 0) {
            return Err("a cell carries a visit mark outside a conflict-zone computation".into());
        }
        let mut live = 0usize;
        let mut finite = 0usize;
        let mut vseen = vec![false; self.pts.len()];
        for c in 0..self.cells.len() {
            let t = self.cells[c].v;
            if t[0] == DEAD {
                continue;
            }
            live += 1;
            let ninf = t.iter().filter(|&&x| x == INFINITE).count();
            if ninf > 1 {
                return Err(format!("cell {c} {t:?} has {ninf} infinite vertices"));
            }
            if ninf == 0 {
                finite += 1;
            }
            for i in 0..4 {
                for j in i + 1..4 {
                    if t[i] == t[j] {
                        return Err(format!("cell {c} {t:?} repeats a vertex"));
                    }
                }
                if t[i] != INFINITE {
                    let x = t[i] as usize;
                    if x >= self.pts.len() || self.vcell[x] >= V_REMOVED {
                        return Err(format!("cell {c} {t:?} uses non-vertex {x}"));
                    }
                    vseen[x] = true;
                }
            }
            for i in 0..4 {
                let l = self.cells[c].n[i] & LINK;
                let (n, m) = ((l >> 2) as usize, (l & 3) as usize);
                if n >= self.cells.len() || self.cells[n].v[0] == DEAD {
                    return Err(format!("cell {c} face {i}: neighbour {n} is dead"));
                }
                if self.cells[n].n[m] & LINK != ((c as u32) << 2 | i as u32) {
                    return Err(format!("cell {c} face {i}: neighbour {n} does not link back"));
                }
                let tn = self.cells[n].v;
                for k in 0..4 {
                    if k != i && !tn.contains(&t[k]) {
                        return Err(format!("cell {c} face {i}: neighbour {n} {tn:?} lacks vertex {}", t[k]));
                    }
                }
                if t.contains(&tn[m]) {
                    return Err(format!("cell {c} face {i}: neighbour {n} mirror vertex is shared"));
                }
            }
            if ninf == 0 {
                let p = |i: usize| self.pts[t[i] as usize];
                if orient3d(p(0), p(1), p(2), p(3)) != Sign::Positive {
                    return Err(format!("cell {c} {t:?} is not positively oriented"));
                }
            }
            // Local Delaunay / regularity of each facet, tested from this cell against the
            // opposite vertex of the neighbour (each facet is checked from both sides; both
            // must agree).
            for i in 0..4 {
                let l = self.cells[c].n[i] & LINK;
                let (n, m) = ((l >> 2) as usize, (l & 3) as usize);
                let o = self.cells[n].v[m];
                if o == INFINITE {
                    continue;
                }
                if self.conflict(c as u32, self.pts[o as usize], self.wts[o as usize], o) {
                    return Err(format!(
                        "facet {i} of cell {c} {t:?} is not locally Delaunay: vertex {o} of \
                         neighbour {n} is in conflict"
                    ));
                }
            }
        }
        if live != self.live_cells || finite != self.finite_cells {
            return Err(format!(
                "cell counts: {live} live / {finite} finite found, {} / {} recorded",
                self.live_cells, self.finite_cells
            ));
        }
        let mut nv = 0usize;
        for (x, &c) in self.vcell.iter().enumerate() {
            if c >= V_REMOVED {
                if vseen[x] {
                    return Err(format!("point {x} is not a vertex but a cell uses it"));
                }
                continue;
            }
            nv += 1;
            if !vseen[x] {
                return Err(format!("vertex {x} is in no cell"));
            }
            if self.vcell_fresh && (self.cells[c as usize].v[0] == DEAD || !self.cells[c as usize].v.contains(&(x as u32))) {
                return Err(format!("vertex {x}: incident cell {c} does not contain it"));
            }
        }
        if nv != self.live_vertices {
            return Err(format!("{nv} vertices found, {} recorded", self.live_vertices));
        }
        // Euler characteristic of the boundary of a 4-simplex-like 3-sphere complex:
        // V - E + F - C = 0 with V = nv + 1 (infinite vertex), F = 2C.
        let c = live as i64;
        let f = 2 * c;
        let mut edges: Vec<u64> = Vec::with_capacity(live * 6);
        for t in self.cells.iter().map(|c| &c.v).filter(|t| t[0] != DEAD) {
            for i in 0..4 {
                for j in i + 1..4 {
                    edges.push(edge_key(t[i], t[j]));
                }
            }
        }
        edges.compact_sort();
        edges.dedup();
        let e = edges.len() as i64;
        let v = nv as i64 + 1;
        if v - e + f - c != 0 {
            return Err(format!("Euler characteristic V-E+F-C = {} (V {v} E {e} F {f} C {c})", v - e + f - c));
        }
        Ok(())
    }
}
