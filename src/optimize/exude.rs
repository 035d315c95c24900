//! Sliver exudation (Cheng, Dey, Edelsbrunner, Facello, Teng, "Sliver exudation", J. ACM
//! 2000): the Delaunay triangulation becomes a regular (weighted) one whose weights are
//! chosen to make slivers disappear.
//!
//! Raising the weight of a vertex only grows its power cell: its star swallows the cells
//! beyond its link one after another, each at the weight where the vertex's weighted point
//! becomes orthogonal to that cell's orthosphere (its *critical weight*). The exuder walks
//! these events for a vertex of a bad cell, from its current weight up to a mild bound
//! (`(ω N)^2`, with `N` its nearest neighbour's distance and ω = [`OMEGA`], so that no
//! vertex becomes redundant and weighted balls stay apart), computing at each the new star
//! from the triangulation's conflict zone without changing anything, and keeps the weight
//! whose star has the largest smallest dihedral angle when that beats the cells it replaces.
//! A weight that would change a facet of `Del|S`, or bring the vertex's ball into a
//! protecting ball, is not used. Worst cells first, in rounds of rising bounds
//! ([`super::Rounds`]).

use crate::util::sort::CompactSort;
use super::local::{label_near, Engine, Rules, NO_CELL_COS};
use super::quality::cos_min_dihedral;
use super::{MoveCount, OptimizeError, Rounds, StageOptions};
use crate::complex::{face_key, Complex, DIM_CURVE};
use crate::delaunay::{CellId, VertexId, INFINITE};
use crate::domain::{Domain, Label};
use crate::geometry::{construct, DVec3};

/// Bound on the weights relative to the nearest neighbour's distance (Cheng et al.'s ω).
pub(super) const OMEGA: f64 = 0.45;
/// Events walked per vertex.
const MAX_EVENTS: usize = 10;

/// The exudation stage. See the module documentation.
pub(super) struct Exuder {
    pub(super) rounds: Rounds,
    /// New weights kept.
    pub(super) count: MoveCount,
    // Scratch.
    pts: Vec<DVec3>,
    hints: Vec<(DVec3, Label)>,
    near: Vec<(DVec3, Label)>,
    labels: Vec<Label>,
}

impl Exuder {
    pub fn new(opts: &StageOptions) -> Exuder {
        Exuder {
            rounds: Rounds::new(opts),
            count: MoveCount::default(),
            pts: Vec::new(),
            hints: Vec::new(),
            near: Vec::new(),
            labels: Vec::new(),
        }
    }

    /// Up to `budget` vertex attempts. Returns true when the stage is done.
    pub fn step(&mut self, eng: &mut Engine, cx: &mut Complex, domain: &dyn Domain, budget: usize) -> Result<bool, OptimizeError> {
        let mut attempts = 0;
        while attempts < budget {
            let Some((verts, _)) = self.rounds.next(cx) else { return Ok(true) };
            let mut done = false;
            for &v in &verts {
                if !Engine::is_free(cx, v) {
                    continue;
                }
                attempts += 1;
                if self.try_vertex(eng, cx, domain, v)? {
                    done = true;
                    break;
                }
            }
            if !done {
                self.rounds.bad.fail(verts);
            }
        }
        Ok(false)
    }

    /// Tries to pump the weight of `v`. Returns whether a new weight was kept.
    fn try_vertex(&mut self, eng: &mut Engine, cx: &mut Complex, domain: &dyn Domain, v: u32) -> Result<bool, OptimizeError> {
        let Some(w) = self.best_weight(cx, domain, v)? else { return Ok(false) };
        let old = cx.triangulation().weight(VertexId(v));
        cx.triangulation_mut().set_weight(VertexId(v), w)?;
        let rules = Rules { improve: true, ceiling: 1.0, same_facets: true };
        let verdict = eng.judge(cx, domain, rules, None)?;
        self.rounds.bad.apply_changes(cx);
        if verdict.rejected.is_some() {
            cx.triangulation_mut().set_weight(VertexId(v), old)?;
            cx.update(domain)?;
            self.rounds.bad.apply_changes(cx);
            return Ok(false);
        }
        self.rounds.kept();
        self.count.kept(v, cx.triangulation().num_points());
        Ok(true)
    }

    /// The weight of `v` (above its current one) whose star is best, if one improves on the
    /// cells it replaces. Changes nothing.
    fn best_weight(&mut self, cx: &mut Complex, domain: &dyn Domain, v: u32) -> Result<Option<f64>, OptimizeError> {
        let tri = cx.triangulation_mut();
        let Ok(star) = tri.incident_cells(VertexId(v)) else { return Ok(None) };
        let tri = cx.triangulation();
        let x = tri.point(VertexId(v));
        let w0 = tri.weight(VertexId(v));
        // The mild bound, and no ball into a protecting ball.
        let mut nn2 = f64::INFINITY;
        let mut w_max = f64::INFINITY;
        let mut outer: Vec<u32> = Vec::with_capacity(star.len());
        for &c in &star {
            let verts = tri.cell_raw(c.0);
            for &u in &verts {
                if u == v || u == INFINITE {
                    continue;
                }
                let q = tri.point(VertexId(u));
                let d2 = (q - x).length_squared();
                nn2 = nn2.min(d2);
                let wu = tri.weight(VertexId(u));
                if wu > 0.0 && cx.vertex_dimension(u) <= DIM_CURVE {
                    w_max = w_max.min(d2 - wu);
                }
            }
            let k = verts.iter().position(|&u| u == v).expect("star cell holds v");
            outer.push(tri.neighbor(c, k).0 .0);
        }
        if !nn2.is_finite() {
            return Ok(None);
        }
        w_max = w_max.min(OMEGA * OMEGA * nn2);
        if w_max <= w0 {
            return Ok(None);
        }
        let eps = 1e-7 * nn2;
        let hint = star.first().copied();
        let mut cur = w0;
        let mut best: Option<(f64, f64)> = None;
        for _ in 0..MAX_EVENTS {
            // The next critical weight among the cells beyond the current link.
            let tri = cx.triangulation();
            let mut next = f64::INFINITY;
            for &o in &outer {
                if let Some(wc) = critical_weight(cx, o, x) {
                    if wc > cur + eps && wc < next {
                        next = wc;
                    }
                }
            }
            let _ = tri;
            let w = next + eps;
            if !(w < w_max) {
                break;
            }
            let zone = match cx.triangulation_mut().conflict_zone(x, w, hint) {
                Ok(Some(z)) => z,
                _ => break,
            };
            if zone.hidden_vertices.iter().any(|h| h.0 != v) {
                break;
            }
            cur = w;
            let tri = cx.triangulation();
            outer.clear();
            let mut zone_ids: Vec<u32> = zone.cells.iter().map(|c| c.0).collect();
            zone_ids.compact_sort();
            // The new link: boundary faces; the cells beyond them are the next candidates.
            let mut link: Vec<[u32; 3]> = Vec::with_capacity(zone.boundary.len());
            for &(c, i) in &zone.boundary {
                link.push(face_key(tri.cell_raw(c.0), i as usize));
                outer.push(tri.neighbor(c, i as usize).0 .0);
            }
            link.compact_sort();
            // Facets of Del|S inside the zone must survive.
            if !facets_survive(cx, &zone_ids, &link, v) {
                continue;
            }
            // Quality of the cells replaced and of the new star.
            let mut old_cos = NO_CELL_COS;
            self.hints.clear();
            for &c in &zone_ids {
                let verts = tri.cell_raw(c);
                if verts.contains(&INFINITE) {
                    continue;
                }
                let l = cx.cell_label(c);
                if l != 0 {
                    old_cos = old_cos.max(cos_min_dihedral(verts.map(|u| tri.point(VertexId(u)))));
                }
                if let Some(o) = tri.orthocenter(CellId(c)) {
                    self.hints.push((o, l));
                }
            }
            self.pts.clear();
            let mut coses = Vec::with_capacity(zone.boundary.len());
            for &(c, i) in &zone.boundary {
                let mut verts = tri.cell_raw(c.0);
                verts[i as usize] = v;
                if verts.contains(&INFINITE) {
                    continue;
                }
                let p = verts.map(|u| tri.point(VertexId(u)));
                let wt = verts.map(|u| if u == v { w } else { tri.weight(VertexId(u)) });
                let Some(o) = construct::orthocenter(p[0], wt[0], p[1], wt[1], p[2], wt[2], p[3], wt[3]) else { continue };
                self.pts.push(o);
                coses.push(cos_min_dihedral(p));
            }
            label_near(domain, &self.pts, &self.hints, &mut self.near, &mut self.labels)?;
            let mut new_cos = NO_CELL_COS;
            for (k, &c) in coses.iter().enumerate() {
                if self.labels[k] != 0 {
                    new_cos = new_cos.max(c);
                }
            }
            if new_cos < old_cos && best.is_none_or(|(b, _)| new_cos < b) {
                best = Some((new_cos, w));
            }
        }
        Ok(best.map(|(_, w)| w))
    }
}

/// The weight at which the weighted point `(x, w)` becomes orthogonal to the orthosphere of
/// cell `c` (it conflicts with `c` above it); `None` for infinite or flat cells.
fn critical_weight(cx: &Complex, c: u32, x: DVec3) -> Option<f64> {
    let tri = cx.triangulation();
    let verts = tri.cell_raw(c);
    if verts.contains(&INFINITE) {
        return None;
    }
    let z = tri.orthocenter(CellId(c))?;
    let a = verts[0];
    let rho = (tri.point(VertexId(a)) - z).length_squared() - tri.weight(VertexId(a));
    Some((x - z).length_squared() - rho)
}

/// Would every facet of `Del|S` among the faces of the zone's cells still be a face after
/// the change? Faces on the zone's boundary stay; a face through `v` stays when its opposite
/// edge is an edge of the new link; other inner faces go.
fn facets_survive(cx: &Complex, zone: &[u32], link: &[[u32; 3]], v: u32) -> bool {
    let tri = cx.triangulation();
    for &c in zone {
        let fl = cx.surface_faces(c);
        if fl == 0 {
            continue;
        }
        let verts = tri.cell_raw(c);
        for i in 0..4 {
            if fl & (1 << i) == 0 {
                continue;
            }
            let key = face_key(verts, i);
            if link.binary_search(&key).is_ok() {
                continue;
            }
            if !key.contains(&v) {
                return false;
            }
            let e: Vec<u32> = key.iter().copied().filter(|&u| u != v).collect();
            if !link.iter().any(|f| f.contains(&e[0]) && f.contains(&e[1])) {
                return false;
            }
        }
    }
    true
}
