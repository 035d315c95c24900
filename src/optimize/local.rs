//! What every optimizer shares: judging a change of the triangulation against the rules of
//! the complex, and evaluating candidate vertex positions without changing anything.
//!
//! A change (a vertex moved, a weight pumped) is made on the triangulation; then
//! [`Engine::judge`] reads the cells it destroyed from the triangulation's journal (their old
//! labels and surface facets are still in the complex, which has not seen the change),
//! updates the complex and compares the destroyed cells with the created ones:
//!
//! * quality: the smallest dihedral angle of the new cells of `Del|Ω` must beat the old
//!   cells' (local optimizers) or not fall below the stage's starting value (global ones);
//! * the boundary: the faces of new cells between different labels are exactly the new
//!   facets of `Del|S`; a boundary facet never gets a volume vertex; new boundary facets meet
//!   the facet criteria; for every subdomain the number of boundary facets is unchanged, no
//!   vertex joins or leaves its boundary, and the facets around every vertex whose fan changed
//!   form one closed cycle, so that each subdomain's boundary stays a closed manifold with
//!   the same Euler characteristic (`V - F/2` for a closed triangulated surface);
//! * feature edges stay edges of the triangulation.
//!
//! The caller undoes a rejected change. Candidate positions are evaluated by removing the
//! vertex once and asking the triangulation for the conflict zone of each candidate
//! ([`Probe`]): the new cells are the candidate joined to the zone's boundary, plus the
//! cells of the hole's fill that the candidate does not destroy.

use crate::util::sort::CompactSort;
use super::quality::cos_min_dihedral;
use crate::complex::{face_key, Complex, DIM_CURVE, DIM_VOLUME};
use crate::util::FixedMap;
use crate::criteria::Criteria;
use crate::delaunay::{CellId, VertexId, VertexState, INFINITE};
use crate::domain::{Domain, DomainError, Label};
use crate::error::TriangulationError;
use crate::geometry::{construct, DVec3};

/// "No cell of the domain" as a worst cosine: every real cosine is larger.
pub(super) const NO_CELL_COS: f64 = -2.0;

/// What a change must achieve to be kept.
#[derive(Clone, Copy, Debug)]
pub(super) struct Rules {
    /// The new cells' worst cosine must be below the destroyed cells' (a strict improvement
    /// of the smallest dihedral angle of the changed region).
    pub improve: bool,
    /// The new cells' worst cosine must not exceed this.
    pub ceiling: f64,
    /// `Del|S` must keep exactly its facets (the exuder's rule).
    pub same_facets: bool,
}

/// Why a change was rejected (for statistics and debugging).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Reject {
    Quality,
    Facets,
    Boundary,
    Manifold,
    Features,
    Rebuilt,
    Volume,
}

/// The judgement of a change.
#[derive(Clone, Copy, Debug)]
pub(super) struct Verdict {
    pub rejected: Option<Reject>,
    /// Worst cosine of the destroyed cells of the domain.
    #[allow(dead_code)]
    pub old_cos: f64,
    /// Worst cosine of the new cells of the domain.
    #[allow(dead_code)]
    pub new_cos: f64,
}

/// A destroyed cell as it was.
#[derive(Clone, Copy, Debug)]
struct OldCell {
    verts: [u32; 4],
    label: Label,
    flags: u8,
}

/// A facet of `Del|S` with the labels of its two cells (smaller first): the output
/// boundary is made of the faces between cells of different labels, so its topology is read
/// from those (the oracle's sides of a facet whose dual crosses several surfaces can name
/// another surface).
type FacetRec = ([u32; 3], (Label, Label));

#[inline]
fn pair(a: Label, b: Label) -> (Label, Label) {
    (a.min(b), a.max(b))
}

/// Shared state of the optimizers: the feature edges by vertex, the facet criteria that new
/// boundary facets must meet, scratch.
pub(super) struct Engine {
    /// Feature-edge partners of each vertex of dimension 0 or 1.
    features: FixedMap<u32, Vec<u32>>,
    criteria: Option<Criteria>,
    stamp: Vec<u32>,
    cur: u32,
    old: Vec<OldCell>,
    old_facets: Vec<FacetRec>,
    new_facets: Vec<FacetRec>,
    /// Every face of the destroyed cells with the cell's label.
    old_faces: Vec<([u32; 3], Label)>,
    /// Every face of the new cells with the labels of its two cells.
    new_faces: Vec<([u32; 3], Label, Label)>,
    counts: FixedMap<(u32, u32), i32>,
    /// Per subdomain: its volume when the engine was made, and how much the changes kept so
    /// far changed it.
    volumes: Vec<(Label, f64, f64)>,
    /// Changes judged, by outcome (for statistics).
    pub rejects: [u32; 7],
}

/// How far the changes may move a subdomain's volume, as a fraction of it: each change that
/// relabels cells moves it a little (a sliver on the boundary may leave the domain), and
/// thin subdomains would otherwise drift.
pub(super) const VOLUME_DRIFT: f64 = 0.004;

impl Engine {
    /// An engine for `cx`; `criteria` (facet criteria) bound the new boundary facets.
    pub fn new(cx: &Complex, criteria: Option<&Criteria>) -> Engine {
        let mut features: FixedMap<u32, Vec<u32>> = FixedMap::default();
        for ((a, b), _) in cx.feature_edges_sorted() {
            features.entry(a).or_default().push(b);
            features.entry(b).or_default().push(a);
        }
        Engine {
            features,
            criteria: criteria.cloned(),
            stamp: Vec::new(),
            cur: 0,
            old: Vec::new(),
            old_facets: Vec::new(),
            new_facets: Vec::new(),
            old_faces: Vec::new(),
            new_faces: Vec::new(),
            counts: FixedMap::default(),
            volumes: subdomain_volumes(cx).into_iter().map(|(l, v)| (l, v, 0.0)).collect(),
            rejects: [0; 7],
        }
    }

    /// May vertex `v` move or change weight? Corners and curve vertices never do.
    #[inline]
    pub fn is_free(cx: &Complex, v: u32) -> bool {
        cx.vertex_dimension(v) > DIM_CURVE
    }

    fn next_stamp(&mut self, cells: usize) -> u32 {
        if self.stamp.len() < cells {
            self.stamp.resize(cells, 0);
        }
        self.cur = self.cur.wrapping_add(1);
        if self.cur == 0 {
            self.stamp.iter_mut().for_each(|s| *s = 0);
            self.cur = 1;
        }
        self.cur
    }

    /// Reads the cells destroyed since the last update from the journal: a cell id that
    /// existed before the change was destroyed once more than it was created, counting
    /// whether it is alive now; its first destruction recorded its vertices.
    fn snapshot(&mut self, cx: &Complex) -> bool {
        self.old.clear();
        let tri = cx.triangulation();
        let j = tri.journal();
        if j.rebuilt {
            return false;
        }
        let mut seen: FixedMap<u32, (i32, u32)> = FixedMap::default();
        for (k, &(c, _)) in j.destroyed.iter().enumerate() {
            seen.entry(c).or_insert((0, k as u32)).0 += 1;
        }
        for &c in &j.created {
            seen.entry(c).or_insert((0, u32::MAX)).0 -= 1;
        }
        let mut firsts: Vec<u32> = seen
            .iter()
            .filter(|(&c, &(d, first))| first != u32::MAX && d + tri.is_cell(CellId(c)) as i32 == 1)
            .map(|(_, &(_, first))| first)
            .collect();
        firsts.compact_sort();
        for k in firsts {
            let (c, verts) = j.destroyed[k as usize];
            self.old.push(OldCell { verts, label: cx.cell_label(c), flags: cx.surface_faces(c) });
        }
        self.old_facets.clear();
        self.old_faces.clear();
        for o in &self.old {
            for i in 0..4 {
                let key = face_key(o.verts, i);
                self.old_faces.push((key, o.label));
                if o.flags & (1 << i) != 0 && cx.facet_id(key).is_some() {
                    self.old_facets.push((key, (0, 0)));
                }
            }
        }
        self.old_facets.compact_sort_by_key(|f| f.0);
        self.old_facets.dedup_by_key(|f| f.0);
        self.old_faces.compact_sort();
        true
    }

    /// The label pairs of the old facets, once the new cells' faces are known: a face of two
    /// destroyed cells has both their labels; a face of one is on the changed region's
    /// boundary, where the cell on the other side did not change.
    fn old_facet_pairs(&mut self) {
        for f in self.old_facets.iter_mut() {
            let lo = self.old_faces.partition_point(|x| x.0 < f.0);
            let labels: Vec<Label> = self.old_faces[lo..].iter().take_while(|x| x.0 == f.0).map(|x| x.1).collect();
            f.1 = match labels.as_slice() {
                [a, b, ..] => pair(*a, *b),
                [a] => {
                    let k = self.new_faces.partition_point(|x| x.0 < f.0);
                    match self.new_faces.get(k) {
                        Some(&(key, _, other)) if key == f.0 => pair(*a, other),
                        _ => pair(*a, *a),
                    }
                }
                [] => (0, 0),
            };
        }
    }

    /// Updates the complex after a change of its triangulation and judges the change (see
    /// the module documentation). The caller undoes a rejected change.
    ///
    /// # Errors
    /// An oracle failure during the update (the complex is then inconsistent).
    pub fn judge(&mut self, cx: &mut Complex, domain: &dyn Domain, rules: Rules, moved: Option<(u32, DVec3)>) -> Result<Verdict, DomainError> {
        let ok = self.snapshot(cx);
        let mut old_cos = NO_CELL_COS;
        let mut dvol: Vec<(Label, f64)> = Vec::new();
        {
            // The destroyed cells with the moved vertex where it was.
            let tri = cx.triangulation();
            let pos = |x: u32| match moved {
                Some((v, p)) if v == x => p,
                _ => tri.point(VertexId(x)),
            };
            for o in &self.old {
                if o.label != 0 && !o.verts.contains(&INFINITE) {
                    let p = o.verts.map(pos);
                    old_cos = old_cos.max(cos_min_dihedral(p));
                    add_volume(&mut dvol, o.label, -construct::tet_volume(p[0], p[1], p[2], p[3]));
                }
            }
        }
        cx.update(domain)?;
        let verdict = |rejected, new_cos| Verdict { rejected, old_cos, new_cos };
        if !ok {
            self.rejects[Reject::Rebuilt as usize] += 1;
            return Ok(verdict(Some(Reject::Rebuilt), 1.0));
        }
        let surface_only = cx.surface_only();
        let mut new_cos = NO_CELL_COS;
        self.new_facets.clear();
        self.new_faces.clear();
        let mut boundary_ok = true;
        {
            let tri = cx.triangulation();
            for &c in &cx.changes().new_cells {
                let v = tri.cell_raw(c);
                let l = cx.cell_label(c);
                if l != 0 && !v.contains(&INFINITE) {
                    let p = v.map(|x| tri.point(VertexId(x)));
                    new_cos = new_cos.max(cos_min_dihedral(p));
                    add_volume(&mut dvol, l, construct::tet_volume(p[0], p[1], p[2], p[3]));
                }
                for i in 0..4 {
                    let (n, _) = tri.neighbor(CellId(c), i);
                    let ln = cx.cell_label(n.0);
                    let rec = cx.surface_facet(c, i);
                    if !surface_only && (l != ln) != rec.is_some() {
                        boundary_ok = false;
                    }
                    let key = face_key(v, i);
                    self.new_faces.push((key, l, ln));
                    if rec.is_some() {
                        self.new_facets.push((key, pair(l, ln)));
                    }
                }
            }
        }
        self.new_facets.compact_sort_by_key(|f| f.0);
        self.new_facets.dedup_by_key(|f| f.0);
        self.new_faces.compact_sort();
        self.old_facet_pairs();
        if rules.improve && !(new_cos < old_cos) || new_cos > rules.ceiling {
            self.rejects[Reject::Quality as usize] += 1;
            return Ok(verdict(Some(Reject::Quality), new_cos));
        }
        if !boundary_ok {
            self.rejects[Reject::Boundary as usize] += 1;
            return Ok(verdict(Some(Reject::Boundary), new_cos));
        }
        if self.old_facets != self.new_facets {
            if rules.same_facets {
                self.rejects[Reject::Facets as usize] += 1;
                return Ok(verdict(Some(Reject::Facets), new_cos));
            }
            if let Some(r) = self.check_boundary(cx) {
                self.rejects[r as usize] += 1;
                return Ok(verdict(Some(r), new_cos));
            }
        }
        if moved.is_some() && !self.facet_angles_kept(cx, moved) {
            self.rejects[Reject::Facets as usize] += 1;
            return Ok(verdict(Some(Reject::Facets), new_cos));
        }
        if !self.features_kept(cx) {
            self.rejects[Reject::Features as usize] += 1;
            return Ok(verdict(Some(Reject::Features), new_cos));
        }
        // The subdomain volumes stay close to where they started.
        for &(l, d) in &dvol {
            if let Some(e) = self.volumes.iter().find(|e| e.0 == l) {
                let after = e.2 + d;
                if after.abs() > VOLUME_DRIFT * e.1 && after.abs() > e.2.abs() {
                    self.rejects[Reject::Volume as usize] += 1;
                    return Ok(verdict(Some(Reject::Volume), new_cos));
                }
            }
        }
        for &(l, d) in &dvol {
            match self.volumes.iter_mut().find(|e| e.0 == l) {
                Some(e) => e.2 += d,
                None => self.volumes.push((l, 0.0, d)),
            }
        }
        Ok(verdict(None, new_cos))
    }

    /// The facet angle rule: no facet of `Del|S` among the new cells' faces has a smaller
    /// angle than both the facet angle bound and the smallest angle of the facets it
    /// replaces (so the surface mesh keeps the refinement's angle bound).
    fn facet_angles_kept(&self, cx: &Complex, moved: Option<(u32, DVec3)>) -> bool {
        let bound = self.criteria.as_ref().and_then(|c| c.facet_angle).unwrap_or(0.0);
        if bound <= 0.0 || self.new_facets.is_empty() {
            return true;
        }
        let tri = cx.triangulation();
        let min_angle = |f: &[u32; 3], pos: &dyn Fn(u32) -> DVec3| construct::triangle_min_angle_deg(pos(f[0]), pos(f[1]), pos(f[2]));
        let now = |x: u32| tri.point(VertexId(x));
        let was = |x: u32| match moved {
            Some((v, p)) if v == x => p,
            _ => tri.point(VertexId(x)),
        };
        let new_min = self.new_facets.iter().map(|f| min_angle(&f.0, &now)).fold(f64::INFINITY, f64::min);
        if new_min >= bound {
            return true;
        }
        let old_min = self.old_facets.iter().map(|f| min_angle(&f.0, &was)).fold(f64::INFINITY, f64::min);
        new_min >= old_min
    }

    /// Are the feature edges that the destroyed cells held still edges?
    fn features_kept(&self, cx: &Complex) -> bool {
        if self.features.is_empty() {
            return true;
        }
        let mut verts: Vec<u32> = self.old.iter().flat_map(|o| o.verts).filter(|&x| x != INFINITE).collect();
        verts.compact_sort();
        verts.dedup();
        for &a in &verts {
            let Some(partners) = self.features.get(&a) else { continue };
            for &b in partners {
                if a < b && verts.binary_search(&b).is_ok() && !cx.is_edge(a, b) {
                    return false;
                }
            }
        }
        true
    }

    /// The boundary rules for a change of `Del|S` (old facets in `old_facets`, new ones in
    /// `new_facets`, both sorted by key).
    fn check_boundary(&mut self, cx: &Complex) -> Option<Reject> {
        // Facets that left and entered.
        let (mut i, mut j) = (0, 0);
        let mut left: Vec<FacetRec> = Vec::new();
        let mut entered: Vec<FacetRec> = Vec::new();
        while i < self.old_facets.len() || j < self.new_facets.len() {
            match (self.old_facets.get(i), self.new_facets.get(j)) {
                (Some(a), Some(b)) if a.0 == b.0 => {
                    if a.1 != b.1 {
                        left.push(*a);
                        entered.push(*b);
                    }
                    i += 1;
                    j += 1;
                }
                (Some(a), Some(b)) if a.0 < b.0 => {
                    left.push(*a);
                    i += 1;
                }
                (Some(a), None) => {
                    left.push(*a);
                    i += 1;
                }
                (_, Some(b)) => {
                    entered.push(*b);
                    j += 1;
                }
                (None, None) => break,
            }
        }
        for f in &entered {
            if f.0.iter().any(|&x| cx.vertex_dimension(x) == DIM_VOLUME) {
                return Some(Reject::Boundary);
            }
        }
        // Per subdomain: the facet count, and each vertex's count of facets.
        self.counts.clear();
        let mut per_label: Vec<(Label, i32)> = Vec::new();
        let mut bump = |counts: &mut FixedMap<(u32, u32), i32>, f: &FacetRec, d: i32| {
            for l in [f.1 .0, f.1 .1] {
                if l == 0 {
                    continue;
                }
                match per_label.iter_mut().find(|(x, _)| *x == l) {
                    Some(e) => e.1 += d,
                    None => per_label.push((l, d)),
                }
                for &u in &f.0 {
                    *counts.entry((u, l as u32)).or_insert(0) += d;
                }
            }
        };
        for f in &left {
            bump(&mut self.counts, f, -1);
        }
        for f in &entered {
            bump(&mut self.counts, f, 1);
        }
        if per_label.iter().any(|&(_, d)| d != 0) {
            return Some(Reject::Manifold);
        }
        let mut touched: Vec<((u32, u32), i32)> = self.counts.iter().map(|(&k, &d)| (k, d)).collect();
        touched.compact_sort();
        let mut fan: Vec<FacetRec> = Vec::new();
        let mut fan_of = u32::MAX;
        for ((u, l), delta) in touched {
            if fan_of != u {
                self.fan(cx, u, &mut fan);
                fan_of = u;
            }
            let l = l as Label;
            let mut edges: Vec<(u32, u32)> = Vec::new();
            for f in &fan {
                if f.1 .0 == l || f.1 .1 == l {
                    let o: Vec<u32> = f.0.iter().copied().filter(|&x| x != u).collect();
                    edges.push((o[0], o[1]));
                }
            }
            let after = edges.len() as i32;
            let before = after - delta;
            if (after > 0) != (before > 0) {
                return Some(Reject::Manifold);
            }
            if after > 0 && !is_single_cycle(&edges) {
                return Some(Reject::Manifold);
            }
        }
        None
    }

    /// The facets of `Del|S` incident to vertex `u` (from its star).
    fn fan(&mut self, cx: &Complex, u: u32, out: &mut Vec<FacetRec>) {
        out.clear();
        let tri = cx.triangulation();
        let Some(start) = tri.incident_cell_ref(VertexId(u)) else { return };
        let s = self.next_stamp(tri.cell_capacity());
        let mut stack = vec![start.0];
        self.stamp[start.0 as usize] = s;
        while let Some(c) = stack.pop() {
            let v = tri.cell_raw(c);
            let fl = cx.surface_faces(c);
            for i in 0..4 {
                if v[i] == u {
                    continue;
                }
                let (n, _) = tri.neighbor(CellId(c), i);
                if fl & (1 << i) != 0 && cx.surface_facet_id(c, i).is_some() {
                    out.push((face_key(v, i), pair(cx.cell_label(c), cx.cell_label(n.0))));
                }
                if self.stamp[n.0 as usize] != s {
                    self.stamp[n.0 as usize] = s;
                    stack.push(n.0);
                }
            }
        }
        out.compact_sort_by_key(|f| f.0);
        out.dedup_by_key(|f| f.0);
    }
}

fn add_volume(v: &mut Vec<(Label, f64)>, l: Label, d: f64) {
    match v.iter_mut().find(|e| e.0 == l) {
        Some(e) => e.1 += d,
        None => v.push((l, d)),
    }
}

/// The volume of each subdomain (its cells of `Del|Ω`), by label.
fn subdomain_volumes(cx: &Complex) -> Vec<(Label, f64)> {
    let tri = cx.triangulation();
    let mut v = Vec::new();
    for (c, verts) in tri.finite_cells() {
        let l = cx.cell_label(c.0);
        if l != 0 {
            let p = verts.map(|x| tri.point(VertexId(x)));
            add_volume(&mut v, l, construct::tet_volume(p[0], p[1], p[2], p[3]));
        }
    }
    v.compact_sort_by_key(|e| e.0);
    v
}

/// Do the edges `(x, y)` (the link of a vertex in a fan of triangles) form one cycle through
/// every vertex they use, each vertex on exactly two edges?
fn is_single_cycle(edges: &[(u32, u32)]) -> bool {
    if edges.len() < 3 {
        return false;
    }
    let mut deg: Vec<(u32, u32)> = Vec::with_capacity(edges.len() * 2);
    for &(a, b) in edges {
        if a == b {
            return false;
        }
        for x in [a, b] {
            match deg.iter_mut().find(|(y, _)| *y == x) {
                Some(e) => e.1 += 1,
                None => deg.push((x, 1)),
            }
        }
    }
    if deg.iter().any(|&(_, d)| d != 2) {
        return false;
    }
    // Walk the cycle from the first edge.
    let (start, mut cur) = edges[0];
    let mut prev_edge = 0usize;
    let mut steps = 1;
    while cur != start {
        let Some(k) = edges.iter().enumerate().position(|(k, &(a, b))| k != prev_edge && (a == cur || b == cur)) else {
            return false;
        };
        let (a, b) = edges[k];
        cur = if a == cur { b } else { a };
        prev_edge = k;
        steps += 1;
        if steps > edges.len() {
            return false;
        }
    }
    steps == edges.len()
}

/// Hints searched per point by [`label_near`].
const MAX_HINTS: usize = 16;

/// Labels of `pts` (into `out`), each asked with the nearest of `hints` (points of known
/// label; at most [`MAX_HINTS`] of them, evenly sampled) as its hint, for domains that use
/// hints.
pub(super) fn label_near(
    domain: &dyn Domain,
    pts: &[DVec3],
    hints: &[(DVec3, Label)],
    near: &mut Vec<(DVec3, Label)>,
    out: &mut Vec<Label>,
) -> Result<(), DomainError> {
    out.clear();
    out.resize(pts.len(), 0);
    if pts.is_empty() {
        return Ok(());
    }
    if !domain.uses_label_hints() {
        return domain.label_batch(pts, out);
    }
    near.clear();
    let far = (domain.bbox().max * 3.0, 0);
    // Any hint of the star is a few edges away (what a hint shortens); a large star (at a
    // corner) is sampled rather than searched whole for every point.
    let stride = hints.len().div_ceil(MAX_HINTS).max(1);
    for &o in pts {
        let h = hints
            .iter()
            .step_by(stride)
            .min_by(|a, b| (a.0 - o).length_squared().total_cmp(&(b.0 - o).length_squared()))
            .copied()
            .unwrap_or(far);
        near.push(h);
    }
    domain.label_batch_near(pts, near, out)
}

/// A cell as the probe sees it.
#[derive(Clone, Copy, Debug)]
struct ProbeCell {
    verts: [u32; 4],
    cos: f64,
    label: Label,
}

/// Candidate positions of one vertex, evaluated on the triangulation without it: see the
/// module documentation. Created by [`Probe::begin`] (which removes the vertex), ended by
/// [`Probe::finish`] (which inserts it again, at the chosen position or where it was).
pub(super) struct Probe {
    pub v: u32,
    pub old_pos: DVec3,
    pub weight: f64,
    /// Worst cosine of the vertex's star cells in the domain before removal.
    pub star_cos: f64,
    /// The old star: each cell's vertices, label and `Del|S` face bits.
    pub star: Vec<([u32; 4], Label, u8)>,
    /// The hole's fill (cells of the triangulation without the vertex), with labels.
    fill: Vec<ProbeCell>,
    fill_ids: Vec<u32>,
    /// Orthocenters of the old star cells with their labels: hints for labelling.
    hints: Vec<(DVec3, Label)>,
    hint_cell: Option<CellId>,
    /// The label of every cell around when the vertex is deep inside one subdomain (its
    /// star has one label and no surface facet): the probe then assumes that the cells it
    /// evaluates have it too instead of asking the oracle. The change is judged on the
    /// complex's real labels after it is made.
    interior: Option<Label>,
    // Scratch.
    pts: Vec<DVec3>,
    near: Vec<(DVec3, Label)>,
    labels: Vec<Label>,
    cand: Vec<ProbeCell>,
}

/// The outcome of one candidate: the worst cosine of the new cells of the domain and of the
/// cells they replace.
#[derive(Clone, Copy, Debug)]
pub(super) struct Evaluation {
    pub new_cos: f64,
    pub old_cos: f64,
}

impl Probe {
    /// Removes `v` (its old star is recorded first). Fails (and changes nothing) when the
    /// triangulation cannot remove it.
    pub fn begin(cx: &mut Complex, domain: &dyn Domain, v: u32) -> Result<Option<Probe>, DomainError> {
        let tri = cx.triangulation_mut();
        let Ok(star) = tri.incident_cells(VertexId(v)) else { return Ok(None) };
        let old_pos = tri.point(VertexId(v));
        let weight = tri.weight(VertexId(v));
        let mut star_cos = NO_CELL_COS;
        let mut hints = Vec::with_capacity(star.len());
        let mut star_cells = Vec::with_capacity(star.len());
        let mut interior = Some(cx.cell_label(star[0].0)).filter(|&l| l != 0);
        for &c in &star {
            if cx.cell_label(c.0) != interior.unwrap_or(0) || cx.surface_faces(c.0) != 0 || cx.triangulation().is_infinite(c) {
                interior = None;
            }
            let l = cx.cell_label(c.0);
            let tri = cx.triangulation();
            star_cells.push((tri.cell_raw(c.0), l, cx.surface_faces(c.0)));
            if tri.is_infinite(c) {
                continue;
            }
            if l != 0 {
                star_cos = star_cos.max(cos_min_dihedral(super::quality::cell_points(cx, c.0)));
            }
        }
        // Hints for labelling, only used when the vertex is not deep inside one subdomain.
        if interior.is_none() {
            let tri = cx.triangulation();
            let reach = domain.bbox().inflated(domain.bbox().diagonal());
            for &c in &star {
                if tri.is_infinite(c) {
                    continue;
                }
                if let Some(o) = tri.orthocenter(c) {
                    if o.is_finite() && reach.contains(o) {
                        hints.push((o, cx.cell_label(c.0)));
                    }
                }
            }
        }
        let tri = cx.triangulation_mut();
        let mark = tri.journal().created.len();
        if tri.remove(VertexId(v)).is_err() {
            return Ok(None);
        }
        let mut fill_ids: Vec<u32> = tri.journal().created[mark..].iter().copied().filter(|&c| tri.is_cell(CellId(c))).collect();
        fill_ids.compact_sort();
        fill_ids.dedup();
        let mut probe = Probe {
            v,
            old_pos,
            weight,
            star_cos,
            star: star_cells,
            fill: Vec::with_capacity(fill_ids.len()),
            fill_ids: Vec::new(),
            hints,
            hint_cell: fill_ids.first().map(|&c| CellId(c)),
            interior,
            pts: Vec::new(),
            near: Vec::new(),
            labels: Vec::new(),
            cand: Vec::new(),
        };
        let tri = cx.triangulation();
        for &c in &fill_ids {
            let verts = tri.cell_raw(c);
            let cos = if verts.contains(&INFINITE) { NO_CELL_COS } else { cos_min_dihedral(verts.map(|x| tri.point(VertexId(x)))) };
            probe.fill.push(ProbeCell { verts, cos, label: 0 });
        }
        probe.fill_ids = fill_ids;
        // Labels of the fill, once.
        let mut cells = std::mem::take(&mut probe.fill);
        probe.label_with(cx, domain, &mut cells, old_pos)?;
        probe.fill = cells;
        Ok(Some(probe))
    }

    /// The cells that the vertex at `p` would create and destroy, and their quality;
    /// `None` when `p` cannot take the vertex (a vertex is there, the point would be hidden
    /// or would hide another one, or it lies inside a protecting ball).
    pub fn evaluate(&mut self, cx: &mut Complex, domain: &dyn Domain, p: DVec3) -> Result<Option<Evaluation>, DomainError> {
        let w = self.weight;
        let zone = match cx.triangulation_mut().conflict_zone(p, w, self.hint_cell) {
            Ok(Some(z)) => z,
            _ => return Ok(None),
        };
        if !zone.hidden_vertices.is_empty() {
            return Ok(None);
        }
        let tri = cx.triangulation();
        let mut old_cos = self.star_cos;
        let mut destroyed_fill = Vec::new();
        for &c in &zone.cells {
            if self.fill_ids.binary_search(&c.0).is_ok() {
                destroyed_fill.push(c.0);
                continue;
            }
            if cx.cell_label(c.0) != 0 && !tri.is_infinite(c) {
                old_cos = old_cos.max(cos_min_dihedral(super::quality::cell_points(cx, c.0)));
            }
        }
        destroyed_fill.compact_sort();
        // Deep inside one subdomain every finite new cell is in the domain: a candidate
        // stops counting as soon as one of them is no better than the cells it replaces
        // (the caller keeps only candidates with `new_cos < old_cos`).
        if self.interior.is_some() {
            for (k, c) in self.fill.iter().enumerate() {
                if c.label != 0 && c.cos >= old_cos && destroyed_fill.binary_search(&self.fill_ids[k]).is_err() {
                    return Ok(Some(Evaluation { new_cos: c.cos, old_cos }));
                }
            }
        }
        let mut cand = std::mem::take(&mut self.cand);
        cand.clear();
        for &(c, i) in &zone.boundary {
            let mut verts = tri.cell_raw(c.0);
            verts[i as usize] = self.v;
            // No vertex inside a protecting ball (power distance below zero).
            for &x in &verts {
                if x != self.v && x != INFINITE {
                    let wx = tri.weight(VertexId(x));
                    if wx > 0.0 && cx.vertex_dimension(x) <= DIM_CURVE && (tri.point(VertexId(x)) - p).length_squared() - wx - w < 0.0 {
                        self.cand = cand;
                        return Ok(None);
                    }
                }
            }
            let cos = if verts.contains(&INFINITE) {
                NO_CELL_COS
            } else {
                cos_min_dihedral(verts.map(|x| if x == self.v { p } else { tri.point(VertexId(x)) }))
            };
            cand.push(ProbeCell { verts, cos, label: 0 });
        }
        if self.interior.is_some() {
            if let Some(c) = cand.iter().find(|c| c.cos >= old_cos && !c.verts.contains(&INFINITE)) {
                let new_cos = c.cos;
                self.cand = cand;
                return Ok(Some(Evaluation { new_cos, old_cos }));
            }
        }
        self.label_with(cx, domain, &mut cand, p)?;
        let mut new_cos = NO_CELL_COS;
        for c in &cand {
            if c.label != 0 {
                new_cos = new_cos.max(c.cos);
            }
        }
        for (k, c) in self.fill.iter().enumerate() {
            if c.label != 0 && destroyed_fill.binary_search(&self.fill_ids[k]).is_err() {
                new_cos = new_cos.max(c.cos);
            }
        }
        self.cand = cand;
        Ok(Some(Evaluation { new_cos, old_cos }))
    }

    /// Labels `cells` by their orthocenters (with the probed vertex at `p`), each with the
    /// nearest orthocenter of the old star as its hint.
    fn label_with(&mut self, cx: &Complex, domain: &dyn Domain, cells: &mut [ProbeCell], p: DVec3) -> Result<(), DomainError> {
        if let Some(l) = self.interior {
            for c in cells.iter_mut() {
                c.label = if c.verts.contains(&INFINITE) { 0 } else { l };
            }
            return Ok(());
        }
        let tri = cx.triangulation();
        self.pts.clear();
        let mut which = Vec::with_capacity(cells.len());
        for (k, c) in cells.iter_mut().enumerate() {
            c.label = 0;
            if c.verts.contains(&INFINITE) {
                continue;
            }
            let pos = |x: u32| if x == self.v { p } else { tri.point(VertexId(x)) };
            let wt = |x: u32| if x == self.v { self.weight } else { tri.weight(VertexId(x)) };
            let q = c.verts.map(pos);
            let w = c.verts.map(wt);
            let Some(o) = construct::orthocenter(q[0], w[0], q[1], w[1], q[2], w[2], q[3], w[3]) else { continue };
            self.pts.push(o);
            which.push(k);
        }
        label_near(domain, &self.pts, &self.hints, &mut self.near, &mut self.labels)?;
        for (i, &k) in which.iter().enumerate() {
            cells[k].label = self.labels[i];
        }
        Ok(())
    }

    /// Inserts the vertex again at `p` (the chosen candidate, or its old position). When
    /// `p` cannot take it, it goes back where it was; returns whether it is at `p`.
    ///
    /// # Errors
    /// A triangulation failure (a bug: the old position always takes the vertex back).
    pub fn finish(self, cx: &mut Complex, p: DVec3) -> Result<bool, TriangulationError> {
        let tri = cx.triangulation_mut();
        let hint = self.fill_ids.iter().copied().find(|&c| tri.is_cell(CellId(c))).map(CellId);
        if p != self.old_pos {
            match tri.reinsert(VertexId(self.v), p, self.weight, hint) {
                Ok(VertexState::Vertex) => return Ok(true),
                // Evaluated candidates are neither hidden nor on a vertex.
                Ok(_) => return Err(TriangulationError::NotAVertex { vertex: self.v }),
                Err(TriangulationError::MoveOntoVertex { .. }) => {}
                Err(e) => return Err(e),
            }
        }
        tri.reinsert(VertexId(self.v), self.old_pos, self.weight, hint)?;
        Ok(false)
    }
}
