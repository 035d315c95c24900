//! Sliver perturbation (Tournois, Srinivasan, Alliez, "Perturbing slivers in 3D Delaunay
//! meshes", IMR 2009; random moves after Li, "Biting spheres in 3D", 2000).
//!
//! The worst cells of `Del|Ω` are taken first. For each vertex of such a cell that may move,
//! a handful of candidate positions is tried, chosen to make the sliver *disappear* when the
//! Delaunay property is restored rather than to reshape it: along the gradient of the
//! sliver's circumradius (the sliver's circumsphere grows until it takes in a neighbour),
//! through the plane of the opposite face (the sliver inverts and flips away), along the
//! gradient of its smallest dihedral angle, and random points around the vertex. Surface
//! vertices move in the tangent plane and are projected back onto the surface by the oracle.
//! Every candidate is evaluated exactly on the triangulation without the vertex
//! ([`super::local::Probe`]); the best one is kept when the smallest dihedral angle of the
//! cells it changes improves and the complex stays valid ([`super::local::Engine::judge`]).
//!
//! Cells are taken in rounds of rising bounds ([`super::Rounds`]).

use crate::util::sort::CompactSort;
use super::local::{Engine, Probe, Rules};
use super::quality::{cos_deg, cos_min_dihedral};
use super::{MoveCount, OptimizeError, Rounds, StageOptions};
use crate::complex::{face_key, Complex, DIM_SURFACE};
use crate::util::OUTWARD;
use crate::delaunay::{VertexId, INFINITE};
use crate::domain::{Domain, DomainError, SegmentQuery};
use crate::geometry::{construct, DVec3};
use crate::rng::Rng;

/// Candidates tried on the complex for one vertex when the best ones are rejected.
const MAX_TRIES: usize = 3;

/// The perturbation stage. See the module documentation.
pub(super) struct Perturber {
    pub(super) rounds: Rounds,
    rng: Rng,
    /// Moves kept.
    pub(super) count: MoveCount,
    cands: Vec<DVec3>,
    /// Number of directed candidates at the front of `cands`.
    directed: usize,
}

impl Perturber {
    pub fn new(opts: &StageOptions, seed: u64) -> Perturber {
        Perturber {
            rounds: Rounds::new(opts),
            rng: Rng::new(seed ^ 0x5EED_9E27),
            count: MoveCount::default(),
            cands: Vec::new(),
            directed: 0,
        }
    }

    /// Up to `budget` vertex attempts. Returns true when the stage is done.
    pub fn step(&mut self, eng: &mut Engine, cx: &mut Complex, domain: &dyn Domain, budget: usize) -> Result<bool, OptimizeError> {
        let mut attempts = 0;
        while attempts < budget {
            let Some((verts, cos)) = self.rounds.next(cx) else { return Ok(true) };
            let mut done = false;
            // Volume vertices first (their moves do not touch the boundary), then by id.
            let mut order: Vec<u32> = verts.iter().copied().filter(|&v| Engine::is_free(cx, v)).collect();
            order.compact_sort_by_key(|&v| (std::cmp::Reverse(cx.vertex_dimension(v)), v));
            let bound_cos = cos_deg(self.rounds.bound);
            for v in order {
                attempts += 1;
                if self.try_vertex(eng, cx, domain, v, verts, cos, bound_cos)? {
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

    /// Tries to move `v`, a vertex of the bad cell `sliver`. Returns whether a move was kept.
    #[allow(clippy::too_many_arguments)]
    fn try_vertex(
        &mut self,
        eng: &mut Engine,
        cx: &mut Complex,
        domain: &dyn Domain,
        v: u32,
        sliver: [u32; 4],
        sliver_cos: f64,
        bound_cos: f64,
    ) -> Result<bool, OptimizeError> {
        let Some(mut probe) = Probe::begin(cx, domain, v)? else { return Ok(false) };
        let old = probe.old_pos;
        self.candidates(cx, domain, &probe, sliver, sliver_cos)?;
        // Improving candidates, best first.
        let mut good: Vec<(f64, DVec3)> = Vec::new();
        let cands = std::mem::take(&mut self.cands);
        for (k, &p) in cands.iter().enumerate() {
            // The directed candidates come first: when one of them already lifts the
            // changed cells above the bound, the random ones are not tried.
            if k == self.directed && good.iter().any(|&(b, _)| b < bound_cos) {
                break;
            }
            let Some(e) = probe.evaluate(cx, domain, p)? else { continue };
            if e.new_cos < e.old_cos {
                good.push((e.new_cos, p));
            }
        }
        self.cands = cands;
        good.compact_sort_by(|a, b| a.0.total_cmp(&b.0));
        let target = good.first().map_or(old, |&(_, p)| p);
        let moved = probe.finish(cx, target)?;
        if !moved {
            cx.update(domain)?;
            self.rounds.bad.apply_changes(cx);
            return Ok(false);
        }
        // The best candidate, or when the complex rejects it the next ones.
        let rules = Rules { improve: true, ceiling: 1.0, same_facets: false };
        let mut kept = false;
        for (k, &(_, p)) in good.iter().take(MAX_TRIES).enumerate() {
            if k > 0 {
                match cx.triangulation_mut().move_vertex(VertexId(v), p) {
                    Ok(crate::delaunay::VertexState::Vertex) => {}
                    Ok(_) => return Err(OptimizeError::Triangulation(crate::error::TriangulationError::NotAVertex { vertex: v })),
                    Err(crate::error::TriangulationError::MoveOntoVertex { .. }) => continue,
                    Err(e) => return Err(e.into()),
                }
            }
            let verdict = eng.judge(cx, domain, rules, Some((v, old)))?;
            self.rounds.bad.apply_changes(cx);
            if verdict.rejected.is_none() {
                kept = true;
                break;
            }
            cx.triangulation_mut().move_vertex(VertexId(v), old)?;
            cx.update(domain)?;
            self.rounds.bad.apply_changes(cx);
        }
        if !kept {
            return Ok(false);
        }
        self.rounds.kept();
        self.count.kept(v, cx.triangulation().num_points());
        Ok(true)
    }

    /// Candidate positions for the probed vertex (see the module documentation) into
    /// `self.cands`; surface vertices' candidates are projected onto the surface.
    fn candidates(&mut self, cx: &Complex, domain: &dyn Domain, probe: &Probe, sliver: [u32; 4], _sliver_cos: f64) -> Result<(), DomainError> {
        self.cands.clear();
        let tri = cx.triangulation();
        let v = probe.v;
        let x = probe.old_pos;
        let pos = |u: u32| if u == v { x } else { tri.point(VertexId(u)) };
        // Shortest edge at v.
        let mut l2 = f64::INFINITY;
        for (verts, _, _) in &probe.star {
            for &u in verts {
                if u != v && u != INFINITE {
                    l2 = l2.min((pos(u) - x).length_squared());
                }
            }
        }
        if !l2.is_finite() || l2 <= 0.0 {
            return Ok(());
        }
        let l = l2.sqrt();
        // The cell to get rid of: the sliver when it is in the star, else the star's worst.
        let worst = if sliver.contains(&v) {
            Some(sliver)
        } else {
            probe
                .star
                .iter()
                .filter(|(c, lab, _)| *lab != 0 && !c.contains(&INFINITE))
                .map(|(c, _, _)| (cos_min_dihedral(c.map(pos)), *c))
                .max_by(|a, b| a.0.total_cmp(&b.0))
                .map(|(_, c)| c)
        };
        let surface = cx.vertex_dimension(v) == DIM_SURFACE;
        let normal = if surface { surface_normal(cx, probe) } else { DVec3::ZERO };
        if surface && normal == DVec3::ZERO {
            return Ok(());
        }
        let tangent = |d: DVec3| -> DVec3 {
            let d = if surface { d - normal * d.dot(normal) } else { d };
            d.normalize_or_zero()
        };
        let mut dirs: Vec<(DVec3, &'static [f64])> = Vec::new();
        if let Some(c) = worst {
            let k = c.iter().position(|&u| u == v).unwrap_or(0);
            let at = |y: DVec3| -> [DVec3; 4] {
                let mut p = c.map(pos);
                p[k] = y;
                p
            };
            let h = 1e-4 * l;
            // Gradient of the cosine of the smallest dihedral angle (descent).
            let f = |y: DVec3| cos_min_dihedral(at(y));
            let g = DVec3::new(
                f(x + DVec3::X * h) - f(x - DVec3::X * h),
                f(x + DVec3::Y * h) - f(x - DVec3::Y * h),
                f(x + DVec3::Z * h) - f(x - DVec3::Z * h),
            );
            dirs.push((tangent(-g), &[0.05, 0.1, 0.2, 0.35]));
            // Gradient of the circumradius (ascent).
            let r2 = |y: DVec3| {
                let p = at(y);
                construct::circumcenter(p[0], p[1], p[2], p[3]).map_or(0.0, |o| (o - y).length_squared())
            };
            let g = DVec3::new(
                r2(x + DVec3::X * h) - r2(x - DVec3::X * h),
                r2(x + DVec3::Y * h) - r2(x - DVec3::Y * h),
                r2(x + DVec3::Z * h) - r2(x - DVec3::Z * h),
            );
            if g.is_finite() {
                dirs.push((tangent(g), &[0.05, 0.15, 0.3]));
            }
            // Through the opposite face.
            let o = OUTWARD[k].map(|i| pos(c[i]));
            let n = (o[1] - o[0]).cross(o[2] - o[0]).normalize_or_zero();
            let dist = (x - o[0]).dot(n);
            if n != DVec3::ZERO && dist.abs() < 0.3 * l {
                let d = tangent(n * -dist.signum());
                let s = (dist.abs() / l).max(0.02);
                for m in [1.5, 2.5] {
                    let t = (s * m).min(0.4);
                    self.cands.push(x + d * (t * l));
                }
            }
        }
        for (d, steps) in dirs {
            if d == DVec3::ZERO {
                continue;
            }
            for &s in steps {
                self.cands.push(x + d * (s * l));
            }
        }
        // Random points around the vertex.
        self.directed = self.cands.len();
        for _ in 0..8 {
            let d = loop {
                let d = DVec3::new(self.rng.range_f64(-1.0, 1.0), self.rng.range_f64(-1.0, 1.0), self.rng.range_f64(-1.0, 1.0));
                let n2 = d.length_squared();
                if n2 > 1e-4 && n2 <= 1.0 {
                    break d;
                }
            };
            let d = tangent(d);
            if d == DVec3::ZERO {
                continue;
            }
            let t = self.rng.range_f64(0.05, 0.35);
            self.cands.push(x + d * (t * l));
        }
        if surface {
            let n = self.cands.len();
            project_onto_surface(domain, &mut self.cands, normal, l)?;
            // (Projection may drop candidates: the directed count shrinks with them, at
            // worst the random ones are all tried.)
            self.directed = self.directed.min(self.cands.len()).saturating_sub(n - self.cands.len());
        }
        Ok(())
    }
}

/// The outward (from the larger label to the smaller) unit normal of the surface at the
/// probed vertex: the area-weighted mean of its `Del|S` facets' normals. Zero when it has
/// none or they cancel.
pub(super) fn surface_normal(cx: &Complex, probe: &Probe) -> DVec3 {
    let tri = cx.triangulation();
    let v = probe.v;
    let pos = |u: u32| if u == v { probe.old_pos } else { tri.point(VertexId(u)) };
    let mut n = DVec3::ZERO;
    for (verts, lab, flags) in &probe.star {
        if *flags == 0 {
            continue;
        }
        for i in 0..4 {
            if flags & (1 << i) == 0 || verts[i] == v {
                continue;
            }
            let Some(id) = cx.facet_id(face_key(*verts, i)) else { continue };
            let sides = cx.facet(id).sides;
            let other = if *lab == sides.0 { sides.1 } else { sides.0 };
            let o = OUTWARD[i].map(|k| pos(verts[k]));
            // Outward from this cell; make it point from the larger label to the smaller.
            let a = (o[1] - o[0]).cross(o[2] - o[0]);
            n += if *lab > other { a } else { -a };
        }
    }
    n.normalize_or_zero()
}

/// Replaces each point by the surface point on the line through it along `normal` (within
/// `reach` of it), dropping points whose line meets no surface there. One label batch and one
/// segment batch for all.
pub(super) fn project_onto_surface(domain: &dyn Domain, pts: &mut Vec<DVec3>, normal: DVec3, reach: f64) -> Result<(), DomainError> {
    if pts.is_empty() {
        return Ok(());
    }
    let mut ends = Vec::with_capacity(2 * pts.len());
    for &p in pts.iter() {
        ends.push(p + normal * reach);
        ends.push(p - normal * reach);
    }
    let mut labels = vec![0; ends.len()];
    domain.label_batch(&ends, &mut labels)?;
    let bipolar = domain.bipolar();
    let mut qs = Vec::with_capacity(pts.len());
    let mut which = Vec::with_capacity(pts.len());
    for k in 0..pts.len() {
        let (la, lb) = (labels[2 * k], labels[2 * k + 1]);
        if bipolar && la == lb {
            continue;
        }
        qs.push(SegmentQuery { a: ends[2 * k], b: ends[2 * k + 1], la, lb });
        which.push(k);
    }
    let mut res = Vec::new();
    domain.intersect_segments(&qs, &mut res)?;
    let mut out = Vec::with_capacity(pts.len());
    for (i, &k) in which.iter().enumerate() {
        if let Some(sp) = res[i] {
            // The crossing nearest the first end; keep it only near the candidate.
            if (sp.point - pts[k]).length() <= reach {
                out.push(sp.point);
            }
        }
    }
    *pts = out;
    Ok(())
}
