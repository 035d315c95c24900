//! Global smoothing: every free vertex moves once per iteration to the position that
//! minimizes its part of a mesh energy, computed in closed form from the configuration at
//! the start of the iteration.
//!
//! * ODT (optimal Delaunay triangulation; Chen and Xu, "Optimal Delaunay triangulations",
//!   2004; Alliez, Cohen-Steiner, Yvinec, Desbrun, "Variational tetrahedral meshing", 2005):
//!   a volume vertex goes to the mean of the circumcenters of its incident cells weighted by
//!   their volumes.
//! * Lloyd (centroidal Voronoi tessellation; Du, Faber, Gunzburger, "Centroidal Voronoi
//!   tessellations", SIAM Review 1999; Du and Wang, "Tetrahedral mesh generation and
//!   optimization based on centroidal Voronoi tessellations", 2003): a volume vertex goes to
//!   the centroid of its Voronoi cell, summed from signed tetrahedra (vertex, edge midpoint,
//!   face circumcenter, cell circumcenter) of its incident cells.
//!
//! Both are weighted by a density `h^-5` (CGALmesh section 2.7), `h` being the mean length of
//! the edges at each vertex when the stage starts, so that a non-uniform mesh keeps its
//! sizes (a centroidal tessellation of density ρ has cells of size ρ^(-1/(d+2))). Surface
//! vertices use the same rules on their `Del|S` facets (triangle circumcenters, or the
//! vertex's part of each triangle) and are projected back onto the surface. Every move is
//! judged like the local optimizers' (the boundary rules; the new cells never worse than the
//! mesh's worst cell when the stage started) and undone when it breaks a rule. A vertex that
//! moves less than `freeze_bound` times its shortest edge is frozen; the stage stops when the
//! largest 5% of an iteration's moves average less than `convergence` times the vertices'
//! shortest edges, when that average has not fallen by a tenth in five iterations (unless
//! the convergence is 0, which asks for no convergence stop; the
//! vertices still moving go back and forth: without this rule ODT never stopped on the
//! sphere, its surface vertices moving 0.13 of their edge per iteration forever), after
//! `max_iterations` (default [`super::DEFAULT_MAX_ITERATIONS`]; 0: no iteration), or when
//! every dihedral angle reaches the sliver bound. A move is undone when a new cell is worse
//! than the mesh's worst cell at the stage's start, so the smallest angle never goes down.

use crate::util::sort::CompactSort;
use super::local::{Engine, Rules};
use super::perturb::project_onto_surface;
use super::quality::{complex_quality, cos_deg};
use super::{OptimizeError, Stage, StageOptions, StopReason};
use crate::complex::{Complex, DIM_SURFACE, DIM_VOLUME};
use crate::util::OUTWARD;
use crate::delaunay::{VertexId, VertexState, INFINITE};
use crate::domain::Domain;
use crate::geometry::{construct, DVec3};

/// The fraction of the vertices whose moves decide convergence ([`Smoother::big_moves`]).
const BIG_MOVES: f64 = 0.05;

/// A global stage also stops (as converged) when [`STALL_ITERATIONS`] iterations in a row
/// did not bring the largest moves ([`Smoother::big_moves`]) below `STALL_GAIN` times their
/// smallest value before.
const STALL_GAIN: f64 = 0.9;
/// See [`STALL_GAIN`].
const STALL_ITERATIONS: usize = 5;

/// Edges of a cell as pairs of local indices.
const EDGES: [(usize, usize); 6] = [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)];

/// The global smoothing stage (ODT or Lloyd). See the module documentation.
pub(super) struct Smoother {
    kind: Stage,
    opts: StageOptions,
    /// The worst cosine when the stage started: no move may make a cell worse.
    ceiling: f64,
    /// Density per vertex (`h^-5`, by multiplications: the same number in WebAssembly).
    density: Vec<f64>,
    /// Mean edge length at each vertex when the stage started.
    size: Vec<f64>,
    frozen: Vec<bool>,
    moved: Vec<bool>,
    /// This iteration's moves: vertex and target.
    targets: Vec<(u32, DVec3)>,
    next: usize,
    /// This iteration's moves made, relative to the vertex's shortest edge.
    rel_moves: Vec<f64>,
    pub iterations: usize,
    pub moves: usize,
    moved_count: usize,
    /// The smallest largest-moves value that reset the stall count, and the iterations
    /// since ([`STALL_GAIN`]).
    stall_mark: f64,
    stalled: usize,
}

impl Smoother {
    pub fn new(kind: Stage, opts: &StageOptions, cx: &Complex, worst_cos: f64) -> Smoother {
        let tri = cx.triangulation();
        let n = tri.num_points();
        let mut sum = vec![0.0f64; n];
        let mut cnt = vec![0u32; n];
        for (c, v) in tri.finite_cells() {
            if cx.cell_label(c.0) == 0 {
                continue;
            }
            for (a, b) in EDGES {
                let l = (tri.point(VertexId(v[a])) - tri.point(VertexId(v[b]))).length();
                for x in [v[a], v[b]] {
                    sum[x as usize] += l;
                    cnt[x as usize] += 1;
                }
            }
        }
        let size: Vec<f64> = sum.iter().zip(&cnt).map(|(&s, &k)| if k > 0 && s > 0.0 { s / k as f64 } else { 0.0 }).collect();
        let density = size.iter().map(|&h| if h > 0.0 { 1.0 / (h * h * h * h * h) } else { 0.0 }).collect();
        Smoother {
            kind,
            opts: *opts,
            ceiling: worst_cos.max(-1.0),
            density,
            size,
            frozen: vec![false; n],
            moved: vec![false; n],
            targets: Vec::new(),
            next: 0,
            rel_moves: Vec::new(),
            iterations: 0,
            moves: 0,
            moved_count: 0,
            stall_mark: f64::INFINITY,
            stalled: 0,
        }
    }

    /// Distinct vertices moved.
    pub fn moved_count(&self) -> usize {
        self.moved_count
    }

    /// Up to `budget` moves; `Some(reason)` when the stage is done.
    pub fn step(&mut self, eng: &mut Engine, cx: &mut Complex, domain: &dyn Domain, budget: usize) -> Result<Option<StopReason>, OptimizeError> {
        if self.next >= self.targets.len() {
            // End of an iteration (or the start).
            if self.iterations >= self.opts.max_iterations {
                return Ok(Some(StopReason::MaxIterations));
            }
            if self.iterations > 0 {
                let big = self.big_moves();
                if big < self.opts.convergence {
                    return Ok(Some(StopReason::Converged));
                }
                // Moves that stopped shrinking: the vertices still moving go back and forth
                // (surface vertices between the smoothing target and the surface, around
                // a refused neighbour), and more iterations only repeat them.
                // (Convergence 0 asks for no convergence stop: this rule is part of it.)
                if big < STALL_GAIN * self.stall_mark || self.opts.convergence == 0.0 {
                    self.stall_mark = big;
                    self.stalled = 0;
                } else {
                    self.stalled += 1;
                    if self.stalled >= STALL_ITERATIONS {
                        return Ok(Some(StopReason::Converged));
                    }
                }
                if self.opts.sliver_bound > 0.0 && complex_quality(cx).0 <= cos_deg(self.opts.sliver_bound) {
                    return Ok(Some(StopReason::Done));
                }
            }
            self.compute_targets(cx, domain)?;
            self.next = 0;
            self.rel_moves.clear();
            self.iterations += 1;
            if self.targets.is_empty() {
                return Ok(Some(StopReason::Converged));
            }
            return Ok(None);
        }
        let end = (self.next + budget).min(self.targets.len());
        while self.next < end {
            let (v, t) = self.targets[self.next];
            self.next += 1;
            self.move_one(eng, cx, domain, v, t)?;
        }
        Ok(None)
    }

    fn move_one(&mut self, eng: &mut Engine, cx: &mut Complex, domain: &dyn Domain, v: u32, t: DVec3) -> Result<(), OptimizeError> {
        let tri = cx.triangulation_mut();
        if !tri.is_vertex(VertexId(v)) {
            return Ok(());
        }
        let old = tri.point(VertexId(v));
        let Ok(adj) = tri.adjacent_vertices(VertexId(v)) else { return Ok(()) };
        let tri = cx.triangulation();
        let mut l2 = f64::INFINITY;
        for &u in &adj {
            let q = tri.point(u);
            l2 = l2.min((q - old).length_squared());
            // Not into a protecting ball.
            let wu = tri.weight(u);
            if wu > 0.0 && cx.vertex_dimension(u.0) < DIM_SURFACE && (q - t).length_squared() - wu < 0.0 {
                return Ok(());
            }
        }
        let l = l2.sqrt();
        let rel = (t - old).length() / l;
        if !rel.is_finite() {
            return Ok(());
        }
        if rel < self.opts.freeze_bound {
            self.frozen[v as usize] = true;
            return Ok(());
        }
        match cx.triangulation_mut().move_vertex(VertexId(v), t) {
            Ok(VertexState::Vertex) => {}
            Ok(_) => {
                // Hidden at the target: bring it back.
                cx.update(domain)?;
                return Ok(());
            }
            Err(crate::error::TriangulationError::MoveOntoVertex { .. }) => return Ok(()),
            Err(e) => return Err(e.into()),
        }
        let rules = Rules { improve: false, ceiling: self.ceiling, same_facets: false };
        let verdict = eng.judge(cx, domain, rules, Some((v, old)))?;
        if verdict.rejected.is_some() {
            cx.triangulation_mut().move_vertex(VertexId(v), old)?;
            cx.update(domain)?;
            return Ok(());
        }
        // Convergence counts the moves made: a vertex whose move was undone (or frozen)
        // stayed put.
        self.rel_moves.push(rel);
        self.moves += 1;
        if !self.moved[v as usize] {
            self.moved[v as usize] = true;
            self.moved_count += 1;
        }
        Ok(())
    }

    /// The mean relative move of the iteration's largest moves: the largest
    /// [`BIG_MOVES`] of the vertices it tried to move (at least one; vertices that did not
    /// move count as 0). As CGAL's convergence test, a few vertices going back and forth
    /// (near the surface, against a refused neighbour) do not keep the stage from stopping
    /// once the mesh as a whole has settled.
    fn big_moves(&mut self) -> f64 {
        let k = ((self.targets.len() as f64 * BIG_MOVES).ceil() as usize).max(1);
        self.rel_moves.compact_sort_by(|a, b| b.total_cmp(a));
        let top = &self.rel_moves[..k.min(self.rel_moves.len())];
        top.iter().sum::<f64>() / k as f64
    }

    /// The targets of every free, unfrozen vertex from the current configuration, in vertex
    /// order.
    fn compute_targets(&mut self, cx: &Complex, domain: &dyn Domain) -> Result<(), OptimizeError> {
        let tri = cx.triangulation();
        let n = tri.num_points();
        if self.density.len() < n {
            self.density.resize(n, 0.0);
            self.size.resize(n, 0.0);
            self.frozen.resize(n, false);
            self.moved.resize(n, false);
        }
        let (wsum, acc, outside) = self.volume_sums(cx);
        let (swsum, sacc, sn) = self.surface_sums(cx);
        self.targets.clear();
        let mut surface_moves: Vec<(u32, DVec3, DVec3, f64)> = Vec::new();
        for x in tri.vertices() {
            let i = x.0 as usize;
            if self.frozen[i] || !Engine::is_free(cx, x.0) {
                continue;
            }
            match cx.vertex_dimension(x.0) {
                DIM_VOLUME => {
                    if outside[i] || !(wsum[i] > 0.0) {
                        continue;
                    }
                    let t = acc[i] / wsum[i];
                    if t.is_finite() {
                        self.targets.push((x.0, t));
                    }
                }
                _ => {
                    if !(swsum[i] > 0.0) || sn[i] == DVec3::ZERO {
                        continue;
                    }
                    let t = sacc[i] / swsum[i];
                    let nrm = sn[i].normalize();
                    let p = tri.point(x);
                    // Keep the tangential part of the move; the oracle finds the surface.
                    let t = p + (t - p) - nrm * (t - p).dot(nrm);
                    if t.is_finite() {
                        surface_moves.push((x.0, t, nrm, self.size[i]));
                    }
                }
            }
        }
        for (v, t, nrm, h) in surface_moves {
            let mut pts = vec![t];
            project_onto_surface(domain, &mut pts, nrm, h.max(1e-12))?;
            if let Some(&q) = pts.first() {
                self.targets.push((v, q));
            }
        }
        self.targets.compact_sort_by_key(|&(v, _)| v);
        Ok(())
    }

    /// The volume sums of every vertex over its cells inside the domain: the weights, the
    /// weighted points (the cells' circumcenters for ODT, the centroids of the vertex's part
    /// of the cell for Lloyd), and whether a cell outside the domain (or infinite) is around it.
    fn volume_sums(&self, cx: &Complex) -> (Vec<f64>, Vec<DVec3>, Vec<bool>) {
        let tri = cx.triangulation();
        let n = tri.num_points();
        let pt = |x: u32| tri.point(VertexId(x));
        let mut wsum = vec![0.0f64; n];
        let mut acc = vec![DVec3::ZERO; n];
        // Vertices with a cell outside the domain (or infinite) around them.
        let mut outside = vec![false; n];
        for c in tri.cells() {
            let v = tri.cell_raw(c.0);
            if v.contains(&INFINITE) || cx.cell_label(c.0) == 0 {
                for &x in &v {
                    if x != INFINITE {
                        outside[x as usize] = true;
                    }
                }
                continue;
            }
            let p = v.map(pt);
            let Some(cc) = construct::circumcenter(p[0], p[1], p[2], p[3]) else { continue };
            let rho = v.iter().map(|&x| self.density[x as usize]).sum::<f64>() * 0.25;
            match self.kind {
                Stage::Odt => {
                    let w = construct::tet_volume(p[0], p[1], p[2], p[3]).abs() * rho;
                    for &x in &v {
                        wsum[x as usize] += w;
                        acc[x as usize] += cc * w;
                    }
                }
                _ => {
                    // Face circumcenters, by the index of the opposite vertex.
                    let mut fc = [DVec3::ZERO; 4];
                    for (i, f) in fc.iter_mut().enumerate() {
                        let o = OUTWARD[i].map(|k| p[k]);
                        *f = construct::triangle_circumcenter(o[0], o[1], o[2]).unwrap_or((o[0] + o[1] + o[2]) / 3.0);
                    }
                    for a in 0..4 {
                        for b in 0..4 {
                            if a == b {
                                continue;
                            }
                            let m = (p[a] + p[b]) * 0.5;
                            // The two faces through edge (a, b): opposite each of the others.
                            for u in 0..4 {
                                if u == a || u == b {
                                    continue;
                                }
                                let w_other = 6 - a - b - u;
                                // Face (a, b, w_other) is opposite u.
                                let s = construct::tet_volume(p[a], p[b], p[w_other], p[u]).signum();
                                let vol = construct::tet_volume(p[a], m, fc[u], cc) * s;
                                let w = vol * rho;
                                wsum[v[a] as usize] += w;
                                acc[v[a] as usize] += (p[a] + m + fc[u] + cc) * (0.25 * w);
                            }
                        }
                    }
                }
            }
        }
        (wsum, acc, outside)
    }

    /// The surface sums of every vertex over its facets of Del|S: the weights, the weighted
    /// points and the sum of the oriented area normals.
    fn surface_sums(&self, cx: &Complex) -> (Vec<f64>, Vec<DVec3>, Vec<DVec3>) {
        let tri = cx.triangulation();
        let n = tri.num_points();
        let pt = |x: u32| tri.point(VertexId(x));
        let mut swsum = vec![0.0f64; n];
        let mut sacc = vec![DVec3::ZERO; n];
        let mut sn = vec![DVec3::ZERO; n];
        let mut ids: Vec<u32> = cx.facet_ids().collect();
        ids.compact_sort();
        for id in ids {
            let f = cx.facet(id);
            let p = f.verts.map(pt);
            let nrm = (p[1] - p[0]).cross(p[2] - p[0]);
            let area = 0.5 * nrm.length();
            if area <= 0.0 {
                continue;
            }
            // One orientation per side pair: from the larger label to the smaller.
            let orient = if f.sides.0 > f.sides.1 { 1.0 } else { -1.0 };
            let Some(cc) = construct::triangle_circumcenter(p[0], p[1], p[2]) else { continue };
            let rho = f.verts.iter().map(|&x| self.density[x as usize]).sum::<f64>() / 3.0;
            for k in 0..3 {
                let x = f.verts[k] as usize;
                sn[x] += nrm * orient;
                match self.kind {
                    Stage::Odt => {
                        swsum[x] += area * rho;
                        sacc[x] += cc * (area * rho);
                    }
                    _ => {
                        // The vertex's part of the triangle (the points nearer to it than
                        // to the other two): (a, mid(a, b), cc) and (a, cc, mid(a, c)),
                        // with signed areas (an obtuse triangle's circumcenter is outside).
                        let a = p[k];
                        let (b, c) = (p[(k + 1) % 3], p[(k + 2) % 3]);
                        let unit = nrm / (2.0 * area);
                        let (mb, mc) = ((a + b) * 0.5, (a + c) * 0.5);
                        for (u, w) in [(mb, cc), (cc, mc)] {
                            let ar = 0.5 * (u - a).cross(w - a).dot(unit);
                            let wt = ar * rho;
                            swsum[x] += wt;
                            sacc[x] += (a + u + w) * (wt / 3.0);
                        }
                    }
                }
            }
        }
        (swsum, sacc, sn)
    }
}
