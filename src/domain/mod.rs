//! The domain oracle: everything the mesher needs to know about the object being meshed.
//!
//! Following CGALmesh section 2.2 (the `MeshDomain_3` concept), a domain answers a few
//! queries: its bounding box; which subdomain a point lies in (0 = outside); where a segment
//! crosses the surface (the union of subdomain boundaries), with the labels on both sides; and
//! a set of initial points on the surface. Batched variants let callers whose queries are
//! costly to make one at a time (a JavaScript callback, a GPU) answer many points at once;
//! they default to loops over the single queries.
//!
//! Models: [`labeled::LabeledDomain`] (any point-to-label function with a bounding sphere or
//! box; intersections by bisection, as CGAL's `Labeled_mesh_domain_3`) and, on top of it, the
//! implicit-function domains of [`implicit`].

mod bvh;
pub mod deadline;
pub mod detect;
pub mod image;
pub mod features;
pub mod implicit;
pub mod labeled;
pub mod polyhedral;
pub mod polylines;
pub mod thickness;

pub use deadline::{Deadline, DeadlineScope};

use crate::geometry::DVec3;
use std::fmt;

/// A subdomain label. 0 means outside the domain.
pub type Label = i32;

/// The smallest model accepted (its largest extent): below it the determinants of the
/// geometric predicates (products of up to five coordinate differences) underflow even in
/// exact expansion arithmetic, and a mesher would run forever or make a wrong mesh (a cube of
/// side 1e-150 did not end; one of 1e-100 came out with 6% of its volume).
pub const MIN_MODEL_SIZE: f64 = 1e-30;

/// An axis-aligned box.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    /// Lower corner.
    pub min: DVec3,
    /// Upper corner.
    pub max: DVec3,
}

impl Aabb {
    /// The box with corners `min` and `max`.
    pub fn new(min: DVec3, max: DVec3) -> Self {
        Aabb { min, max }
    }

    /// Box center.
    pub fn center(&self) -> DVec3 {
        (self.min + self.max) * 0.5
    }

    /// Length of the diagonal.
    pub fn diagonal(&self) -> f64 {
        (self.max - self.min).length()
    }

    /// Largest side length.
    pub fn extent(&self) -> f64 {
        (self.max - self.min).max_element()
    }

    /// Is `p` inside (closed)?
    pub fn contains(&self, p: DVec3) -> bool {
        p.cmpge(self.min).all() && p.cmple(self.max).all()
    }

    /// The box grown by `d` on every side.
    pub fn inflated(&self, d: f64) -> Aabb {
        Aabb::new(self.min - DVec3::splat(d), self.max + DVec3::splat(d))
    }

    /// The parameter interval `[t0, t1]` of `o + t d` inside the box (slab method), if any.
    #[inline]
    pub fn clip_line(&self, o: DVec3, d: DVec3) -> Option<(f64, f64)> {
        // One slab: narrows `[t0, t1]`, `false` when the line misses it. Written per axis
        // (no indexing of the vectors, no `f64::min`: both are calls in WebAssembly).
        #[inline(always)]
        fn slab(lo: f64, hi: f64, o: f64, d: f64, t: &mut (f64, f64)) -> bool {
            if d == 0.0 {
                return o >= lo && o <= hi;
            }
            let a = (lo - o) / d;
            let b = (hi - o) / d;
            let (a, b) = if a < b { (a, b) } else { (b, a) };
            t.0 = crate::geometry::fmax(t.0, a);
            t.1 = crate::geometry::fmin(t.1, b);
            true
        }
        let mut t = (f64::NEG_INFINITY, f64::INFINITY);
        let ok = slab(self.min.x, self.max.x, o.x, d.x, &mut t)
            && slab(self.min.y, self.max.y, o.y, d.y, &mut t)
            && slab(self.min.z, self.max.z, o.z, d.z, &mut t);
        (ok && t.0 <= t.1).then_some(t)
    }
}

/// A point on the surface found by an intersection query.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfacePoint {
    /// The point.
    pub point: DVec3,
    /// The labels on the two sides of the surface there (they differ).
    pub sides: (Label, Label),
    /// The domain's own surface patch id (e.g. an input triangle's patch), or -1 when the
    /// patch is defined by the pair of sides.
    pub patch: i32,
}

/// What stopped a domain's query.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum DomainErrorKind {
    /// The oracle failed (a callback threw or returned an invalid value, an input is wrong).
    Failed,
    /// The [`Deadline`] passed while the oracle was running: the run's time limit.
    DeadlinePassed,
    /// The [`Deadline`]'s end of slice passed: the caller returns and asks again later (not
    /// an error of the run).
    SliceEnded,
}

/// An error reported by a domain, e.g. a user callback that failed. It stops meshing, unless
/// its kind is [`DomainErrorKind::SliceEnded`].
#[derive(Clone, Debug, PartialEq)]
pub struct DomainError {
    /// Why the query stopped (programs branch on this, never on the message).
    pub kind: DomainErrorKind,
    /// What went wrong, naming the failing callback or input.
    pub message: String,
}

impl DomainError {
    /// A failure ([`DomainErrorKind::Failed`]) with this message.
    pub fn new(message: impl Into<String>) -> Self {
        DomainError { kind: DomainErrorKind::Failed, message: message.into() }
    }

    /// The deadline passed while `what` was running.
    pub fn deadline_passed(what: &str) -> Self {
        DomainError { kind: DomainErrorKind::DeadlinePassed, message: format!("the time limit passed while {what} was running") }
    }

    /// The slice ended while `what` was running.
    pub fn slice_ended(what: &str) -> Self {
        DomainError { kind: DomainErrorKind::SliceEnded, message: format!("the step's time slice ended while {what} was running") }
    }
}

impl fmt::Display for DomainError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for DomainError {}

/// A segment query with the labels of its end points (already known to the mesher).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SegmentQuery {
    /// First end.
    pub a: DVec3,
    /// Second end.
    pub b: DVec3,
    /// Label at `a`.
    pub la: Label,
    /// Label at `b`.
    pub lb: Label,
}

/// The oracle. Object-safe: the mesher holds a `&dyn Domain`.
pub trait Domain {
    /// A box containing the domain (with a margin: its boundary is outside).
    fn bbox(&self) -> Aabb;

    /// The subdomain containing `p` (0 = outside).
    ///
    /// # Errors
    /// When the underlying callback fails.
    fn label(&self, p: DVec3) -> Result<Label, DomainError>;

    /// Labels of many points at once.
    ///
    /// # Errors
    /// As [`Domain::label`].
    fn label_batch(&self, points: &[DVec3], out: &mut [Label]) -> Result<(), DomainError> {
        for (p, o) in points.iter().zip(out.iter_mut()) {
            *o = self.label(*p)?;
        }
        Ok(())
    }

    /// Does [`Domain::label_batch_near`] use its hints? When true the mesher passes, with
    /// each new cell's circumcenter, a nearby point of known label (the circumcenter of the
    /// neighbouring old cell), which lets a domain whose inside test is costly (ray casting)
    /// answer most points by a cheap segment test instead.
    fn uses_label_hints(&self) -> bool {
        false
    }

    /// Labels of `points[i]`, given for each a point `known[i].0` whose label is
    /// `known[i].1`. The default ignores the hints.
    ///
    /// # Errors
    /// As [`Domain::label`].
    fn label_batch_near(&self, points: &[DVec3], known: &[(DVec3, Label)], out: &mut [Label]) -> Result<(), DomainError> {
        let _ = known;
        self.label_batch(points, out)
    }

    /// Where the segment crosses the surface, if it does. For labeled domains only segments
    /// whose end labels differ cross it ("bipolar" segments, CGALmesh section 3.2).
    ///
    /// # Errors
    /// As [`Domain::label`].
    fn intersect_segment(&self, q: &SegmentQuery) -> Result<Option<SurfacePoint>, DomainError>;

    /// [`Domain::intersect_segment`] for many segments; `out` is cleared and filled in order.
    ///
    /// # Errors
    /// As [`Domain::label`].
    fn intersect_segments(&self, qs: &[SegmentQuery], out: &mut Vec<Option<SurfacePoint>>) -> Result<(), DomainError> {
        out.clear();
        for q in qs {
            out.push(self.intersect_segment(q)?);
        }
        Ok(())
    }

    /// Initial points on the surface for a mesh of about `size` (the facet size), found by
    /// probing: sparse (a few sizes apart, so that refinement, not initialization, places
    /// the vertices), with several points on every surface component larger than about
    /// `size`. `seed` makes any random choice reproducible.
    ///
    /// # Errors
    /// As [`Domain::label`].
    fn initial_points(&self, size: f64, seed: u64) -> Result<Vec<SurfacePoint>, DomainError> {
        probe_initial_points(self, size, seed)
    }

    /// Initialization: [`Domain::initial_points`], with what finding them taught besides
    /// (the volume estimate of a grid probe, which the result of a domain that does not know
    /// its volumes is checked against). The default has no estimate; a domain that keeps the
    /// default grid probe for its initial points overrides this with
    /// [`probe_initialization`] (the labeled domains do).
    ///
    /// # Errors
    /// As [`Domain::label`].
    fn initialize(&self, size: f64, seed: u64) -> Result<Initialization, DomainError> {
        Ok(Initialization { points: self.initial_points(size, seed)?, probe_volumes: None })
    }

    /// Does a segment cross the surface only when its end labels differ? True for labeled
    /// domains (the mesher then skips segments with equal end labels without asking);
    /// domains that find crossings geometrically (a triangle surface) return false.
    fn bipolar(&self) -> bool {
        true
    }

    /// The largest patch id this domain puts in its [`SurfacePoint`]s (0 when it gives none,
    /// `patch: -1`). Output triangles whose patch is defined by their side pair get ids above
    /// it, so that patch ids form one id space.
    fn max_patch_id(&self) -> i32 {
        0
    }

    /// Names of the patch ids the domain's input names (a CAD model's face names: OBJ groups,
    /// STL solids, JavaScript `patchNames`), sorted by id; empty (the default) when none.
    fn patch_names(&self) -> crate::model::PatchNames {
        Vec::new()
    }

    /// Names of subdomains the domain's input gives, sorted by id; empty by default.
    fn subdomain_names(&self) -> crate::model::PatchNames {
        Vec::new()
    }

    /// The volume of each subdomain (label, volume; label 0 left out) when the domain knows
    /// it from its input: a triangle surface's enclosed volume, an image's voxels. The mesher
    /// compares the result with it (a mesh that misses or adds a part of the domain is
    /// reported, never silently complete). `None` (the default) when unknown.
    fn known_volumes(&self) -> Option<Vec<(Label, f64)>> {
        None
    }

    /// The local thickness of the domain's surface where it is below `cap` (see
    /// [`thickness`]), with at most about `max_samples` samples; `None` (the default) when
    /// the domain cannot tell. Used for default sizes that respect thin parts.
    fn thickness(&self, cap: f64, max_samples: usize) -> Option<thickness::ThicknessField> {
        let _ = (cap, max_samples);
        None
    }

    /// A short description for messages, e.g. `implicit 'sphere'`.
    fn describe(&self) -> String {
        "domain".into()
    }
}

/// The subdomain volumes estimated from the labels of a probe grid (see
/// [`probe_initial_points`]): each node stands for the grid cell around it (halved on the
/// box's faces), so that a domain that does not know its volume can still be checked against
/// its mesh. The estimate's error is about the cells crossed by the surface, which
/// [`ProbeVolumes::tolerance`] allows for.
#[derive(Clone, Debug, PartialEq)]
pub struct ProbeVolumes {
    /// (label, estimated volume), label 0 left out, sorted by label.
    pub volumes: Vec<(Label, f64)>,
    /// The volume one grid node stands for.
    pub cell: f64,
    /// Grid edges whose two nodes have different labels.
    pub crossings: usize,
}

impl ProbeVolumes {
    /// An allowance for the estimate's error: three standard deviations of a sum of one
    /// random half-cell error per crossing (the jittered nodes sample the crossed cells
    /// independently).
    pub fn tolerance(&self) -> f64 {
        3.0 * (self.crossings as f64).sqrt() * self.cell
    }
}

/// What a domain's initialization found: the initial points on the surface and, when it
/// probed a grid, the volume estimate of the probe (see [`Domain::initialize`]).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Initialization {
    /// Points on the surface.
    pub points: Vec<SurfacePoint>,
    /// The subdomain volumes the probe grid saw (`None`: no grid probe).
    pub probe_volumes: Option<ProbeVolumes>,
}

fn probe_volumes(labels: &[Label], n: usize, step: DVec3, bbox: Aabb) -> Option<ProbeVolumes> {
    let cell = step.x * step.y * step.z;
    if !(cell > 0.0 && cell.is_finite()) || bbox.min == bbox.max {
        return None;
    }
    let w = |i: usize| if i == 0 || i + 1 == n { 0.5 } else { 1.0 };
    let mut vol: std::collections::BTreeMap<Label, f64> = std::collections::BTreeMap::new();
    let mut crossings = 0;
    for i in 0..n {
        for j in 0..n {
            for k in 0..n {
                let at = (i * n + j) * n + k;
                let l = labels[at];
                if l != 0 {
                    *vol.entry(l).or_insert(0.0) += w(i) * w(j) * w(k) * cell;
                }
                crossings += (i + 1 < n && labels[at + n * n] != l) as usize
                    + (j + 1 < n && labels[at + n] != l) as usize
                    + (k + 1 < n && labels[at + 1] != l) as usize;
            }
        }
    }
    Some(ProbeVolumes { volumes: vol.into_iter().collect(), cell, crossings })
}

/// Checks the installed [`Deadline`] for a label function's evaluation (the time limit alone,
/// the clock read every 64 evaluations): the label functions of [`labeled`] domains call it,
/// so that the time limit stops a slow function inside initialization too.
#[inline]
pub(crate) fn check_call_deadline() -> Result<(), DomainError> {
    Deadline::check_sampled("the domain's label function")
}

/// Grid probing: label the nodes of a grid over the bounding box (about `extent / size`
/// nodes per axis, between 8 and 48, each node moved by its own seeded random offset of up to
/// a quarter of the spacing, so that no two probe points share a coordinate and the initial
/// triangulation has no flat cells), and bisect one bipolar edge of every grid cube that has one. The
/// crossing cubes are grouped into connected components (26-neighbourhood); in each, points
/// are kept greedily at least `2.5 * size` apart, and at least 4 are kept (farthest-point
/// order) when the component has them, so that no component is lost.
pub fn probe_initial_points<D: Domain + ?Sized>(d: &D, size: f64, seed: u64) -> Result<Vec<SurfacePoint>, DomainError> {
    probe_initialization(d, size, seed).map(|i| i.points)
}

/// [`probe_initial_points`] with the volume estimate of its grid (for
/// [`Domain::initialize`]).
///
/// # Errors
/// As [`Domain::label`].
pub fn probe_initialization<D: Domain + ?Sized>(d: &D, size: f64, seed: u64) -> Result<Initialization, DomainError> {
    let b = d.bbox();
    let ext = b.max - b.min;
    let target = if size.is_finite() && size > 0.0 { size } else { ext.max_element() / 16.0 };
    let r = ((ext.max_element() / target).ceil() as usize).clamp(8, 48);
    let mut rng = crate::rng::Rng::new(seed ^ 0x1217_1A1C);
    let step = ext / r as f64;
    let n = r + 1;
    let mut pts = Vec::with_capacity(n * n * n);
    for i in 0..n {
        for j in 0..n {
            for k in 0..n {
                let jitter = DVec3::new(rng.range_f64(-0.25, 0.25), rng.range_f64(-0.25, 0.25), rng.range_f64(-0.25, 0.25));
                let t = DVec3::new(i as f64, j as f64, k as f64) + jitter;
                pts.push((b.min + t * step).clamp(b.min, b.max));
            }
        }
    }
    let mut labels = vec![0; pts.len()];
    d.label_batch(&pts, &mut labels)?;
    let probe_volumes = probe_volumes(&labels, n, step, d.bbox());
    let idx = |i: usize, j: usize, k: usize| (i * n + j) * n + k;
    let cube = |i: usize, j: usize, k: usize| (i * r + j) * r + k;
    let mut queries = Vec::new();
    let mut cubes = Vec::new();
    for i in 0..r {
        for j in 0..r {
            for k in 0..r {
                let c0 = idx(i, j, k);
                let cands = [
                    (c0, idx(i + 1, j, k)),
                    (c0, idx(i, j + 1, k)),
                    (c0, idx(i, j, k + 1)),
                    (idx(i + 1, j + 1, k), idx(i + 1, j + 1, k + 1)),
                    (idx(i + 1, j, k + 1), idx(i + 1, j + 1, k + 1)),
                    (idx(i, j + 1, k + 1), idx(i + 1, j + 1, k + 1)),
                    (idx(i + 1, j, k), idx(i + 1, j + 1, k)),
                    (idx(i, j + 1, k), idx(i, j + 1, k + 1)),
                    (idx(i, j, k + 1), idx(i + 1, j, k + 1)),
                    (idx(i + 1, j, k), idx(i + 1, j, k + 1)),
                    (idx(i, j + 1, k), idx(i + 1, j + 1, k)),
                    (idx(i, j, k + 1), idx(i, j + 1, k + 1)),
                ];
                if let Some(&(u, v)) = cands.iter().find(|&&(u, v)| labels[u] != labels[v]) {
                    queries.push(SegmentQuery { a: pts[u], b: pts[v], la: labels[u], lb: labels[v] });
                    cubes.push((i, j, k));
                }
            }
        }
    }
    let mut found = Vec::new();
    d.intersect_segments(&queries, &mut found)?;
    // Components of crossing cubes (union-find).
    let mut slot = vec![u32::MAX; r * r * r];
    for (q, &(i, j, k)) in cubes.iter().enumerate() {
        slot[cube(i, j, k)] = q as u32;
    }
    let mut parent: Vec<usize> = (0..cubes.len()).collect();
    fn root(p: &mut [usize], mut x: usize) -> usize {
        while p[x] != x {
            p[x] = p[p[x]];
            x = p[x];
        }
        x
    }
    for (q, &(i, j, k)) in cubes.iter().enumerate() {
        for di in -1i64..=1 {
            for dj in -1i64..=1 {
                for dk in -1i64..=1 {
                    let (a, bb, c) = (i as i64 + di, j as i64 + dj, k as i64 + dk);
                    if a < 0 || bb < 0 || c < 0 || a >= r as i64 || bb >= r as i64 || c >= r as i64 {
                        continue;
                    }
                    let o = slot[cube(a as usize, bb as usize, c as usize)];
                    if o != u32::MAX {
                        let (x, y) = (root(&mut parent, q), root(&mut parent, o as usize));
                        if x != y {
                            parent[x.max(y)] = x.min(y);
                        }
                    }
                }
            }
        }
    }
    let mut comps: std::collections::BTreeMap<usize, Vec<SurfacePoint>> = std::collections::BTreeMap::new();
    for (q, f) in found.iter().enumerate() {
        if let Some(sp) = f {
            let c = root(&mut parent, q);
            comps.entry(c).or_default().push(*sp);
        }
    }
    let dmin = 2.5 * target;
    let mut out = Vec::new();
    for (_, cand) in comps {
        let mut kept: Vec<SurfacePoint> = Vec::new();
        for sp in &cand {
            if kept.iter().all(|k| (k.point - sp.point).length() >= dmin) {
                kept.push(*sp);
            }
        }
        while kept.len() < 4 && kept.len() < cand.len() {
            // Farthest point from those kept.
            let far = cand
                .iter()
                .map(|c| (kept.iter().map(|k| (k.point - c.point).length()).fold(f64::INFINITY, f64::min), c))
                .filter(|(dist, _)| *dist > 0.0)
                .max_by(|a, b| a.0.partial_cmp(&b.0).unwrap());
            match far {
                Some((_, c)) => kept.push(*c),
                None => break,
            }
        }
        out.extend(kept);
    }
    Ok(Initialization { points: out, probe_volumes })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clip_line_to_box() {
        let b = Aabb::new(DVec3::splat(-1.0), DVec3::splat(1.0));
        let (t0, t1) = b.clip_line(DVec3::new(-3.0, 0.0, 0.0), DVec3::X).unwrap();
        assert_eq!((t0, t1), (2.0, 4.0));
        assert!(b.clip_line(DVec3::new(0.0, 5.0, 0.0), DVec3::X).is_none());
    }
}
