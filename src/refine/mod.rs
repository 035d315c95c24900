//! Restricted Delaunay refinement (CGALmesh sections 2.1, 2.4, 2.5).
//!
//! The mesher keeps the Delaunay triangulation of its vertices, the label of every cell's
//! circumcenter (so `Del|Ω`, the cells whose circumcenter is in the domain, is known), and
//! `Del|S`, the facets whose dual Voronoi edge crosses the surface, each with its surface
//! Delaunay ball (center on the surface, through the facet's vertices). Both restrictions are
//! updated after every insertion from the cells the insertion destroyed and created.
//!
//! Phases:
//! 1. initialization: surface points found by probing the domain (plus user points);
//! 2. facet scan and surface refinement: insert the center of the surface Delaunay ball of the
//!    worst bad facet until none is bad (largest balls first);
//! 3. cell scan and volume refinement: Rule 1 (bad facets first) and Rule 2 (insert a bad
//!    cell's circumcenter, unless it lies in a surface Delaunay ball, whose facet is then
//!    refined instead).
//!
//! [`Mesher::step`] does a bounded amount of work and reports [`Progress`], so that progress
//! bars, a web worker and cancellation can drive it; [`Mesher::run`] loops over it. Budgets
//! (`max_vertices`, `time_limit`) stop with an error and keep the partial mesh.

pub mod queue;

use crate::criteria::{Criteria, CriteriaError, FacetInfo};
use crate::delaunay::{CellId, Prepared, Triangulation, INFINITE};
use crate::domain::{Domain, DomainError, Label, SegmentQuery, SurfacePoint};
use crate::error::TriangulationError;
use crate::geometry::DVec3;
use crate::mesh::Mesh;
use queue::IndexedHeap;
use std::collections::HashMap;
use std::fmt;
use std::hash::{BuildHasherDefault, Hasher};

/// Options of a meshing run besides the criteria.
#[derive(Clone, Debug)]
pub struct MeshOptions {
    /// Stop after the surface step: the output is a surface mesh.
    pub surface_only: bool,
    /// Seed of every random choice (initial probing); the same seed gives the same mesh.
    pub seed: u64,
    /// Stop with [`MeshError::MaxVertices`] when the mesh reaches this many vertices.
    pub max_vertices: Option<usize>,
    /// Stop with [`MeshError::TimeLimit`] after this many seconds of refinement.
    pub time_limit: Option<f64>,
    /// Extra initial points on the surface, inserted with the probed ones.
    pub initial_points: Vec<DVec3>,
}

impl Default for MeshOptions {
    fn default() -> Self {
        MeshOptions {
            surface_only: false,
            seed: 0,
            max_vertices: None,
            time_limit: None,
            initial_points: Vec::new(),
        }
    }
}

/// The phase a mesher is in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Phase {
    /// Nothing done yet.
    Init,
    /// Surface refinement (after the facet scan).
    Surface,
    /// Cell scan pending.
    CellScan,
    /// Volume refinement.
    Volume,
    /// Finished: every element meets the criteria.
    Done,
}

impl Phase {
    /// Lower-case name (`init`, `surface`, `cell_scan`, `volume`, `done`).
    pub fn name(self) -> &'static str {
        match self {
            Phase::Init => "init",
            Phase::Surface => "surface",
            Phase::CellScan => "cell_scan",
            Phase::Volume => "volume",
            Phase::Done => "done",
        }
    }
}

/// A snapshot of a run, returned by [`Mesher::step`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Progress {
    /// Current phase (`Done` when finished).
    pub phase: Phase,
    /// Vertices of the triangulation.
    pub vertices: usize,
    /// Facets of `Del|S`.
    pub facets: usize,
    /// Cells of `Del|Ω`.
    pub cells: usize,
    /// Bad facets waiting.
    pub queue_facets: usize,
    /// Bad cells waiting.
    pub queue_cells: usize,
    /// Seconds spent in the mesher so far.
    pub elapsed_s: f64,
}

/// Why meshing stopped.
#[derive(Clone, Debug, PartialEq)]
pub enum MeshError {
    /// The domain's oracle failed (e.g. a user callback threw or returned NaN).
    Domain(DomainError),
    /// A criterion is invalid.
    Criteria(CriteriaError),
    /// The triangulation rejected a point (a bug or an input outside the valid range).
    Triangulation(TriangulationError),
    /// Probing found no surface.
    NoSurface {
        /// The domain's description.
        domain: String,
    },
    /// The vertex budget was reached; the partial mesh is available.
    MaxVertices {
        /// The budget.
        limit: usize,
    },
    /// The time budget was reached; the partial mesh is available.
    TimeLimit {
        /// The budget, seconds.
        limit: f64,
    },
}

impl MeshError {
    /// Did a budget stop the run (so that a partial mesh is available)?
    pub fn is_budget(&self) -> bool {
        matches!(self, MeshError::MaxVertices { .. } | MeshError::TimeLimit { .. })
    }
}

impl fmt::Display for MeshError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            MeshError::Domain(e) => write!(f, "domain error: {e}"),
            MeshError::Criteria(e) => write!(f, "invalid criteria: {e}"),
            MeshError::Triangulation(e) => write!(f, "triangulation error: {e}"),
            MeshError::NoSurface { domain } => write!(
                f,
                "no surface found in {domain}: its labels do not change between the initial points \
                 (for a function, check its sign convention, f < 0 inside, and the bounding radius); \
                 give initial points on the surface, or smaller sizes"
            ),
            MeshError::MaxVertices { limit } => write!(
                f,
                "stopped at the vertex budget ({limit} vertices) before the criteria were met: the \
                 mesh is partial; raise the vertex budget or relax the criteria"
            ),
            MeshError::TimeLimit { limit } => write!(
                f,
                "stopped at the time limit ({limit} s) before the criteria were met: the mesh is \
                 partial; raise the time limit or relax the criteria"
            ),
        }
    }
}

impl std::error::Error for MeshError {}

impl From<DomainError> for MeshError {
    fn from(e: DomainError) -> Self {
        MeshError::Domain(e)
    }
}

impl From<TriangulationError> for MeshError {
    fn from(e: TriangulationError) -> Self {
        MeshError::Triangulation(e)
    }
}

/// A fixed-seed hasher (FxHash's multiply-rotate): hash maps built with it behave the same in
/// every run, so nothing that depends on their order can vary.
#[derive(Default, Clone, Copy)]
pub struct FixedHasher(u64);

impl Hasher for FixedHasher {
    #[inline]
    fn finish(&self) -> u64 {
        self.0
    }
    #[inline]
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u64(b as u64);
        }
    }
    #[inline]
    fn write_u32(&mut self, i: u32) {
        self.write_u64(i as u64);
    }
    #[inline]
    fn write_u64(&mut self, i: u64) {
        self.0 = (self.0.rotate_left(5) ^ i).wrapping_mul(0x51_7c_c1_b7_27_22_0a_95);
    }
    #[inline]
    fn write_usize(&mut self, i: usize) {
        self.write_u64(i as u64);
    }
}

/// Hash map with [`FixedHasher`].
pub type FixedMap<K, V> = HashMap<K, V, BuildHasherDefault<FixedHasher>>;

/// A facet of `Del|S`.
#[derive(Clone, Copy, Debug)]
pub(crate) struct SurfaceFacet {
    /// Sorted vertex ids.
    pub key: [u32; 3],
    /// Surface Delaunay ball center.
    pub center: DVec3,
    /// Surface Delaunay ball radius.
    pub radius: f64,
    /// Labels on the two sides.
    pub sides: (Label, Label),
    /// The domain's patch id (-1: by side pair).
    pub patch: i32,
    /// Its surface Delaunay ball center could not be inserted (it coincides with a vertex):
    /// it is not refined again and does not block cell refinement.
    pub stuck: bool,
}

/// Per-cell flag bits: bits 0-3 mark faces in `Del|S`; `NEW` marks cells created by the
/// current insertion.
const NEW: u8 = 1 << 4;

/// Timing of each phase, seconds.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PhaseTimes {
    /// Initialization (probing and initial insertion).
    pub init: f64,
    /// Facet scan and surface refinement.
    pub surface: f64,
    /// Cell scan.
    pub cell_scan: f64,
    /// Volume refinement.
    pub volume: f64,
}

/// The restricted Delaunay refinement engine. See the module documentation.
pub struct Mesher {
    domain: Box<dyn Domain>,
    criteria: Criteria,
    options: MeshOptions,
    tri: Triangulation,
    phase: Phase,
    /// Circumcenter label per cell (0 for infinite cells and cells outside).
    clabel: Vec<Label>,
    cflags: Vec<u8>,
    /// Dimension of each vertex's input feature (2 surface, 3 volume).
    vdim: Vec<u8>,
    facets: Vec<SurfaceFacet>,
    free_facets: Vec<u32>,
    facet_of: FixedMap<[u32; 3], u32>,
    fqueue: IndexedHeap,
    cqueue: IndexedHeap,
    domain_cells: usize,
    warnings: Vec<String>,
    times: PhaseTimes,
    elapsed: f64,
    // Scratch.
    new_pts: Vec<DVec3>,
    cell_cc: Vec<DVec3>,
    /// Position of each cell flagged `NEW` in the batch being scanned (by cell id; other
    /// entries are stale).
    cell_pos: Vec<u32>,
    new_labels: Vec<Label>,
    queries: Vec<SegmentQuery>,
    query_facets: Vec<(u32, u8)>,
    results: Vec<Option<SurfacePoint>>,
}

/// A face's outward orientation: `(j, k, l)` such that the triangle `(v_j, v_k, v_l)` of a
/// positively oriented cell has its normal pointing away from `v_i`.
pub(crate) const OUTWARD: [[usize; 3]; 4] = [[1, 2, 3], [0, 3, 2], [0, 1, 3], [0, 2, 1]];

#[inline]
fn sorted3(mut a: [u32; 3]) -> [u32; 3] {
    if a[0] > a[1] {
        a.swap(0, 1);
    }
    if a[1] > a[2] {
        a.swap(1, 2);
    }
    if a[0] > a[1] {
        a.swap(0, 1);
    }
    a
}

/// Segment `[a, b]` cut to `bbox`, each cut computed from the end inside the box (for its
/// precision when the other end is very far); `None` when it misses the box.
fn clip_segment(bbox: &crate::domain::Aabb, a: DVec3, b: DVec3) -> Option<(DVec3, DVec3)> {
    match (bbox.contains(a), bbox.contains(b)) {
        (true, true) => Some((a, b)),
        (false, true) => {
            let (_, t1) = bbox.clip_line(b, a - b)?;
            Some((b + (a - b) * t1.clamp(0.0, 1.0), b))
        }
        (true, false) => {
            let (_, t1) = bbox.clip_line(a, b - a)?;
            Some((a, a + (b - a) * t1.clamp(0.0, 1.0)))
        }
        (false, false) => {
            // From the end nearer the box (the other may be 1e15 away, where a unit in
            // the last place is 0.5).
            let mid = (bbox.min + bbox.max) * 0.5;
            let a_near = (a - mid).length_squared() <= (b - mid).length_squared();
            let (o, e) = if a_near { (a, b) } else { (b, a) };
            let (t0, t1) = bbox.clip_line(o, e - o)?;
            let (t0, t1) = (t0.max(0.0), t1.min(1.0));
            if t0 > t1 {
                return None;
            }
            let (p, q) = (o + (e - o) * t0, o + (e - o) * t1);
            Some(if a_near { (p, q) } else { (q, p) })
        }
    }
}

#[inline]
fn face_key(cell: [u32; 4], i: usize) -> [u32; 3] {
    let o = OUTWARD[i];
    sorted3([cell[o[0]], cell[o[1]], cell[o[2]]])
}

impl Mesher {
    /// A mesher for `domain` with `criteria` and `options`. When no size criterion is given,
    /// sizes scaled to the domain's bounding box are used (see [`Mesher::warnings`]).
    ///
    /// # Errors
    /// [`MeshError::Criteria`] for invalid criteria.
    pub fn new(domain: Box<dyn Domain>, mut criteria: Criteria, options: MeshOptions) -> Result<Self, MeshError> {
        let mut warnings = criteria.validate().map_err(MeshError::Criteria)?;
        let bbox = domain.bbox();
        if let Some(m) = criteria.with_default_sizes(&bbox) {
            warnings.push(m);
        }
        // A rough upper estimate of the vertex count from the smallest constant size over the
        // box, to warn before a run that would take very long or exhaust memory.
        let size = criteria.spacing_hint(&bbox);
        let ext = bbox.max - bbox.min;
        let estimate = if options.surface_only {
            2.0 * (ext.x * ext.y + ext.y * ext.z + ext.z * ext.x) / (size * size)
        } else {
            0.1 * ext.x * ext.y * ext.z / (size * size * size)
        };
        if estimate > 2e7 && options.max_vertices.is_none() {
            warnings.push(format!(
                "the sizes are very small for this domain: the mesh may need more than {:.0e} vertices; \
                 set a vertex budget or larger sizes",
                estimate
            ));
        }
        Ok(Mesher {
            domain,
            criteria,
            options,
            tri: Triangulation::new(),
            phase: Phase::Init,
            clabel: Vec::new(),
            cflags: Vec::new(),
            vdim: Vec::new(),
            facets: Vec::new(),
            free_facets: Vec::new(),
            facet_of: FixedMap::default(),
            fqueue: IndexedHeap::new(),
            cqueue: IndexedHeap::new(),
            domain_cells: 0,
            warnings,
            times: PhaseTimes::default(),
            elapsed: 0.0,
            new_pts: Vec::new(),
            cell_cc: Vec::new(),
            cell_pos: Vec::new(),
            new_labels: Vec::new(),
            queries: Vec::new(),
            query_facets: Vec::new(),
            results: Vec::new(),
        })
    }

    /// Warnings so far (criteria that may not terminate, defaults used).
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    /// The criteria in use (with defaults filled in).
    pub fn criteria(&self) -> &Criteria {
        &self.criteria
    }

    /// The current phase.
    pub fn phase(&self) -> Phase {
        self.phase
    }

    /// Time spent per phase.
    pub fn phase_times(&self) -> PhaseTimes {
        self.times
    }

    /// The triangulation (read-only).
    pub fn triangulation(&self) -> &Triangulation {
        &self.tri
    }

    /// The domain.
    pub fn domain(&self) -> &dyn Domain {
        self.domain.as_ref()
    }

    /// The current state.
    pub fn progress(&self) -> Progress {
        Progress {
            phase: self.phase,
            vertices: self.tri.num_vertices(),
            facets: self.facet_of.len(),
            cells: self.domain_cells,
            queue_facets: self.fqueue.len(),
            queue_cells: self.cqueue.len(),
            elapsed_s: self.elapsed,
        }
    }

    /// Runs to the end.
    ///
    /// # Errors
    /// As [`Mesher::step`].
    pub fn run(&mut self) -> Result<Progress, MeshError> {
        loop {
            let p = self.step(1 << 12)?;
            if p.phase == Phase::Done {
                return Ok(p);
            }
        }
    }

    /// Does up to about `budget` insertions (initialization and scans count as one step
    /// each) and reports progress.
    ///
    /// # Errors
    /// A budget error ([`MeshError::MaxVertices`], [`MeshError::TimeLimit`]) leaves the
    /// partial mesh available through [`Mesher::mesh`]; calling `step` again retries.
    /// [`MeshError::Domain`] when the oracle fails; [`MeshError::NoSurface`].
    pub fn step(&mut self, budget: usize) -> Result<Progress, MeshError> {
        let t0 = crate::sys::now_seconds();
        let r = self.step_inner(budget.max(1));
        let dt = crate::sys::now_seconds() - t0;
        self.elapsed += dt;
        r?;
        Ok(self.progress())
    }

    fn step_inner(&mut self, budget: usize) -> Result<(), MeshError> {
        let t0 = crate::sys::now_seconds();
        let phase = self.phase;
        let r = match phase {
            Phase::Init => self.initialize(),
            Phase::Surface => self.refine_surface(budget),
            Phase::CellScan => {
                self.cell_scan();
                self.phase = Phase::Volume;
                Ok(())
            }
            Phase::Volume => self.refine_volume(budget),
            Phase::Done => Ok(()),
        };
        let dt = crate::sys::now_seconds() - t0;
        match phase {
            Phase::Init => self.times.init += dt,
            Phase::Surface => self.times.surface += dt,
            Phase::CellScan => self.times.cell_scan += dt,
            Phase::Volume => self.times.volume += dt,
            Phase::Done => {}
        }
        r
    }

    // ----- initialization --------------------------------------------------------------

    fn initialize(&mut self) -> Result<(), MeshError> {
        let bbox = self.domain.bbox();
        let spacing = self.criteria.spacing_hint(&bbox);
        let pts = self.domain.initial_points(spacing, self.options.seed)?;
        let mut points: Vec<DVec3> = pts.iter().map(|s| s.point).collect();
        points.extend(self.options.initial_points.iter().copied());
        if points.len() < 4 {
            return Err(MeshError::NoSurface {
                domain: self.domain.describe(),
            });
        }
        let tri = Triangulation::bulk(&points, None, self.options.seed)?;
        if !tri.is_3d() {
            return Err(MeshError::NoSurface {
                domain: self.domain.describe(),
            });
        }
        self.tri = tri;
        self.tri.ensure_incident_cells();
        self.tri.enable_locate_grid(bbox.min, bbox.max);
        self.vdim = vec![2; self.tri.num_points()];
        // Labels of every cell, then the facet scan.
        let cells: Vec<u32> = self.tri.cells().map(|c| c.0).collect();
        self.ensure_side_arrays();
        self.label_cells(&cells)?;
        self.scan_facets(&cells)?;
        if self.facet_of.is_empty() {
            // Refinement only ever starts from restricted facets: with none, the result
            // would be an empty mesh.
            return Err(MeshError::NoSurface {
                domain: self.domain.describe(),
            });
        }
        self.phase = Phase::Surface;
        Ok(())
    }

    fn ensure_side_arrays(&mut self) {
        let n = self.tri.cell_capacity();
        if self.clabel.len() < n {
            self.clabel.resize(n, 0);
            self.cflags.resize(n, 0);
            self.cell_pos.resize(n, 0);
        }
        let nv = self.tri.num_points();
        if self.vdim.len() < nv {
            self.vdim.resize(nv, 3);
        }
    }

    /// Circumcenter labels of `cells` (one batch to the oracle); updates `domain_cells`.
    /// Also leaves each cell's circumcenter in `self.cell_cc` (aligned with `cells`; NaN for
    /// infinite or flat cells) for the facet scan and the cell tests of the same insertion.
    fn label_cells(&mut self, cells: &[u32]) -> Result<(), MeshError> {
        self.new_pts.clear();
        self.cell_cc.clear();
        let mut finite = Vec::with_capacity(cells.len());
        for &c in cells {
            let v = self.tri.cell_raw(c);
            let cc = if v.contains(&INFINITE) { None } else { self.tri.orthocenter(CellId(c)) };
            match cc {
                Some(cc) => {
                    self.new_pts.push(cc);
                    self.cell_cc.push(cc);
                    finite.push(c);
                }
                None => {
                    self.clabel[c as usize] = 0;
                    self.cell_cc.push(DVec3::NAN);
                }
            }
        }
        self.new_labels.clear();
        self.new_labels.resize(self.new_pts.len(), 0);
        if self.domain.uses_label_hints() && self.phase != Phase::Init {
            // Each new cell has one face on the cavity boundary, towards an old cell (not
            // flagged NEW) whose label is known: its circumcenter is the hint.
            for &c in &finite {
                self.cflags[c as usize] |= NEW;
            }
            let bbox = self.domain.bbox();
            let mut known = Vec::with_capacity(finite.len());
            for (k, &c) in finite.iter().enumerate() {
                let mut hint = None;
                for i in 0..4 {
                    let (n, _) = self.tri.neighbor(CellId(c), i);
                    if self.cflags[n.0 as usize] & NEW != 0 {
                        continue;
                    }
                    if self.tri.cell_raw(n.0).contains(&INFINITE) {
                        // Outside the hull: the dual ray leaves the box (label 0).
                        if let crate::delaunay::Dual::Ray(o, d) = self.tri.dual(CellId(c), i) {
                            if let Some((_, t1)) = bbox.inflated(bbox.diagonal() * 0.01).clip_line(o, d) {
                                hint = Some((o + d * t1.max(0.0), 0));
                            }
                        }
                    } else if let Some(q) = self.tri.orthocenter(n) {
                        hint = Some((q, self.clabel[n.0 as usize]));
                    }
                    if hint.is_some() {
                        break;
                    }
                }
                // No usable neighbour (rare): a far point of the box, label 0.
                known.push(hint.unwrap_or((bbox.max + (bbox.max - bbox.min), 0)));
                let _ = k;
            }
            for &c in &finite {
                self.cflags[c as usize] &= !NEW;
            }
            self.domain.label_batch_near(&self.new_pts, &known, &mut self.new_labels)?;
        } else {
            self.domain.label_batch(&self.new_pts, &mut self.new_labels)?;
        }
        for (k, &c) in finite.iter().enumerate() {
            let l = self.new_labels[k];
            self.clabel[c as usize] = l;
            if l != 0 {
                self.domain_cells += 1;
            }
        }
        Ok(())
    }

    /// Tests the faces of `cells` for membership in `Del|S` (each face once: skipped when the
    /// neighbour is also in the set and has the smaller id... faces of cells flagged `NEW`
    /// are evaluated from one side only).
    fn scan_facets(&mut self, cells: &[u32]) -> Result<(), MeshError> {
        for &c in cells {
            self.cflags[c as usize] |= NEW;
        }
        // Position of each cell in `cells`, for its cached circumcenter.
        for (k, &c) in cells.iter().enumerate() {
            self.cell_pos[c as usize] = k as u32;
        }
        let cc_of = |m: &Mesher, c: u32| -> Option<DVec3> {
            if m.cflags[c as usize] & NEW != 0 {
                let p = m.cell_cc[m.cell_pos[c as usize] as usize];
                (!p.x.is_nan()).then_some(p)
            } else {
                m.tri.orthocenter(CellId(c))
            }
        };
        self.queries.clear();
        self.query_facets.clear();
        let bbox = self.domain.bbox();
        for &c in cells {
            let v = self.tri.cell_raw(c);
            for i in 0..4 {
                let (n, j) = self.tri.neighbor(CellId(c), i);
                let n = n.0;
                if self.cflags[n as usize] & NEW != 0 && n < c {
                    continue;
                }
                // Faces containing the infinite vertex are not facets of the complex.
                if (0..4).any(|k| k != i && v[k] == INFINITE) {
                    continue;
                }
                // Re-evaluated from scratch: clear both sides (an old neighbour may still
                // carry the flag of a facet the cavity replaced).
                self.cflags[c as usize] &= !(1 << i);
                self.cflags[n as usize] &= !(1 << j);
                if let Some(q) = self.dual_query(c, i, n, &bbox, &cc_of) {
                    self.queries.push(q);
                    self.query_facets.push((c, i as u8));
                }
            }
        }
        for &c in cells {
            self.cflags[c as usize] &= !NEW;
        }
        let queries = std::mem::take(&mut self.queries);
        let mut results = std::mem::take(&mut self.results);
        self.domain.intersect_segments(&queries, &mut results)?;
        for (k, r) in results.iter().enumerate() {
            if let Some(sp) = r {
                let (c, i) = self.query_facets[k];
                self.add_surface_facet(c, i as usize, sp);
            }
        }
        self.queries = queries;
        self.results = results;
        Ok(())
    }

    /// The dual segment of face `i` of `c` (neighbour `n`) as a query; a dual ray is cut
    /// where it leaves the domain's box (outside the domain, label 0). `None` when it cannot
    /// cross the surface: end labels equal for a bipolar domain, or a ray missing the box.
    fn dual_query(
        &self,
        c: u32,
        i: usize,
        n: u32,
        bbox: &crate::domain::Aabb,
        cc_of: &dyn Fn(&Mesher, u32) -> Option<DVec3>,
    ) -> Option<SegmentQuery> {
        let inf_c = self.tri.cell_raw(c).contains(&INFINITE);
        let inf_n = self.tri.cell_raw(n).contains(&INFINITE);
        let (lc, ln) = (self.clabel[c as usize], self.clabel[n as usize]);
        let bipolar = self.domain.bipolar();
        if !inf_c && !inf_n {
            if bipolar && lc == ln {
                return None;
            }
            let a = cc_of(self, c)?;
            let b = cc_of(self, n)?;
            // The circumcenter of a nearly flat cell can be 1e12 away: the surface point
            // would then be computed to 1e-4. The part of the segment outside the domain's
            // box has label 0 everywhere and no surface on it.
            let (a, b) = clip_segment(bbox, a, b)?;
            return Some(SegmentQuery { a, b, la: lc, lb: ln });
        }
        let lf = if inf_c { ln } else { lc };
        if bipolar && lf == 0 {
            return None;
        }
        let crate::delaunay::Dual::Ray(o, d) = self.tri.dual(CellId(c), i) else {
            return None;
        };
        let (_, t1) = bbox.clip_line(o, d)?;
        if t1 <= 0.0 {
            return None;
        }
        Some(SegmentQuery { a: o, b: o + d * t1, la: lf, lb: 0 })
    }

    fn add_surface_facet(&mut self, c: u32, i: usize, sp: &SurfacePoint) {
        let v = self.tri.cell_raw(c);
        let key = face_key(v, i);
        let p0 = self.tri.point(crate::VertexId(key[0]));
        let radius = (sp.point - p0).length();
        let f = SurfaceFacet {
            key,
            center: sp.point,
            radius,
            sides: sp.sides,
            patch: sp.patch,
            stuck: false,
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
            self.fqueue.remove(old);
            self.free_facets.push(old);
        }
        let (n, j) = self.tri.neighbor(CellId(c), i);
        self.cflags[c as usize] |= 1 << i;
        self.cflags[n.0 as usize] |= 1 << j;
        let o = OUTWARD[i];
        let info = FacetInfo {
            tri: [
                self.tri.point(crate::VertexId(v[o[0]])),
                self.tri.point(crate::VertexId(v[o[1]])),
                self.tri.point(crate::VertexId(v[o[2]])),
            ],
            center: sp.point,
            radius,
            sides: sp.sides,
        };
        // CGAL's default facet topology criterion (FACET_VERTICES_ON_SURFACE): a surface
        // facet with a vertex inserted in the volume is refined, so that the boundary mesh
        // only has vertices on the surface.
        let off_surface = key.iter().any(|&x| self.vdim.get(x as usize).copied().unwrap_or(3) == 3);
        if off_surface {
            self.fqueue.push(id, radius);
        } else if let Some((prio, _)) = self.criteria.facet_is_bad(&info) {
            self.fqueue.push(id, prio);
        }
    }

    fn remove_surface_facet_key(&mut self, key: &[u32; 3]) {
        if let Some(id) = self.facet_of.remove(key) {
            self.fqueue.remove(id);
            self.free_facets.push(id);
        }
    }

    // ----- insertion and restricted-complex update --------------------------------------

    /// Inserts `p` (prepared: `self.tri.cavity()` is its conflict zone), updating both
    /// restricted complexes and the queues. `dim` is the new vertex's dimension.
    fn commit(&mut self, p: DVec3, dim: u8) -> Result<(), MeshError> {
        // Forget what the cavity destroys.
        let cavity: Vec<u32> = self.tri.cavity().to_vec();
        for &c in &cavity {
            let c = c as usize;
            self.cqueue.remove(c as u32);
            if self.clabel[c] != 0 {
                self.domain_cells -= 1;
                self.clabel[c] = 0;
            }
            let fl = self.cflags[c] & 0xF;
            if fl != 0 {
                let v = self.tri.cell_raw(c as u32);
                for i in 0..4 {
                    if fl & (1 << i) != 0 {
                        let key = face_key(v, i);
                        self.remove_surface_facet_key(&key);
                    }
                }
            }
            self.cflags[c] = 0;
        }
        let v = self.tri.commit_insertion()?;
        let _ = p;
        self.ensure_side_arrays();
        self.vdim[v.0 as usize] = dim;
        let new_cells: Vec<u32> = self.tri.last_new_cells().to_vec();
        for &c in &new_cells {
            self.cflags[c as usize] = 0;
        }
        self.label_cells(&new_cells)?;
        self.scan_facets(&new_cells)?;
        if self.phase >= Phase::Volume {
            for k in 0..new_cells.len() {
                let cc = self.cell_cc[k];
                if !cc.x.is_nan() {
                    self.test_cell(new_cells[k], cc);
                }
            }
        }
        if let Some(m) = self.options.max_vertices {
            if self.tri.num_vertices() >= m {
                return Err(MeshError::MaxVertices { limit: m });
            }
        }
        Ok(())
    }

    fn test_cell(&mut self, c: u32, cc: DVec3) {
        let l = self.clabel[c as usize];
        if l == 0 {
            return;
        }
        let v = self.tri.cell_raw(c);
        let tet = [
            self.tri.point(crate::VertexId(v[0])),
            self.tri.point(crate::VertexId(v[1])),
            self.tri.point(crate::VertexId(v[2])),
            self.tri.point(crate::VertexId(v[3])),
        ];
        let r = (cc - tet[0]).length();
        if let Some((prio, _)) = self.criteria.cell_is_bad(&tet, cc, r, l) {
            self.cqueue.push(c, prio);
        }
    }

    fn check_time(&self, start: f64) -> Result<(), MeshError> {
        if let Some(t) = self.options.time_limit {
            if self.elapsed + (crate::sys::now_seconds() - start) > t {
                return Err(MeshError::TimeLimit { limit: t });
            }
        }
        Ok(())
    }

    /// Refines the worst bad facet. Returns false when there is none.
    fn refine_one_facet(&mut self) -> Result<bool, MeshError> {
        let Some((_, id)) = self.fqueue.pop() else {
            return Ok(false);
        };
        let f = self.facets[id as usize];
        let hint = self.facet_cell(&f.key);
        match self.tri.prepare_insertion(f.center, 0.0, hint)? {
            // The center of an empty surface ball is as far from every vertex as from the
            // facet's (its radius). A vertex (nearly) at the center means the ball is not
            // empty: a degenerate dual (several cospherical cells with one circumcenter)
            // whose surface point was found again, a rounding unit from the vertex already
            // inserted there. Inserting it would make an edge of 1e-16 that the angle
            // criterion then refines around forever.
            Prepared::Cavity if self.nearest_cavity_vertex(f.center) > 1e-3 * f.radius => {
                self.commit(f.center, 2)?;
            }
            // The center is already a vertex (or cannot be inserted): nothing to gain; do not
            // let it block anything again.
            _ => self.facets[id as usize].stuck = true,
        }
        Ok(true)
    }

    /// Distance from `p` to the nearest vertex of the prepared cavity (the nearest vertex
    /// of the triangulation: it is a neighbour of `p` once inserted).
    fn nearest_cavity_vertex(&self, p: DVec3) -> f64 {
        let mut best = f64::INFINITY;
        for &c in self.tri.cavity() {
            for v in self.tri.cell_raw(c) {
                if v != INFINITE {
                    best = crate::geometry::fmin(best, (self.tri.point(crate::VertexId(v)) - p).length_squared());
                }
            }
        }
        best.sqrt()
    }

    /// A cell incident to the facet with these vertices, for location hints.
    fn facet_cell(&mut self, key: &[u32; 3]) -> Option<CellId> {
        self.tri.incident_cell(crate::VertexId(key[0]))
    }

    fn refine_surface(&mut self, budget: usize) -> Result<(), MeshError> {
        let start = crate::sys::now_seconds();
        for k in 0..budget {
            if !self.refine_one_facet()? {
                self.phase = if self.options.surface_only { Phase::Done } else { Phase::CellScan };
                return Ok(());
            }
            if k % 64 == 63 {
                self.check_time(start)?;
            }
        }
        self.check_time(start)
    }

    fn cell_scan(&mut self) {
        let cells: Vec<u32> = self.tri.finite_cells().map(|(c, _)| c.0).collect();
        for c in cells {
            if let Some(cc) = self.tri.orthocenter(CellId(c)) {
                self.test_cell(c, cc);
            }
        }
    }

    fn refine_volume(&mut self, budget: usize) -> Result<(), MeshError> {
        let start = crate::sys::now_seconds();
        let mut k = 0;
        while k < budget {
            k += 1;
            if k % 64 == 0 {
                self.check_time(start)?;
            }
            // Rule 1: facets first.
            if self.refine_one_facet()? {
                continue;
            }
            // Rule 2.
            let Some((prio, c)) = self.cqueue.pop() else {
                self.phase = Phase::Done;
                return Ok(());
            };
            let Some(p) = self.tri.orthocenter(CellId(c)) else { continue };
            match self.tri.prepare_insertion(p, 0.0, Some(CellId(c)))? {
                Prepared::Cavity => {}
                _ => continue,
            }
            // Encroachment: is p inside the surface Delaunay ball of a facet it would destroy?
            let mut encroached = false;
            let cavity: Vec<u32> = self.tri.cavity().to_vec();
            for &cc in &cavity {
                let fl = self.cflags[cc as usize] & 0xF;
                if fl == 0 {
                    continue;
                }
                let v = self.tri.cell_raw(cc);
                for i in 0..4 {
                    if fl & (1 << i) == 0 {
                        continue;
                    }
                    let key = face_key(v, i);
                    if let Some(&id) = self.facet_of.get(&key) {
                        let f = self.facets[id as usize];
                        if !f.stuck && (p - f.center).length_squared() < f.radius * f.radius {
                            self.fqueue.push(id, f.radius);
                            encroached = true;
                        }
                    }
                }
            }
            if encroached {
                self.cqueue.push(c, prio);
                continue;
            }
            self.commit(p, 3)?;
        }
        Ok(())
    }

    // ----- output ------------------------------------------------------------------------

    /// The current mesh: in surface-only mode the surface triangles; otherwise the
    /// tetrahedra of `Del|Ω` with their boundary and interface triangles.
    pub fn mesh(&self) -> Mesh {
        Mesh::from_complex(self)
    }

    /// Counts and quality of the current mesh without extracting it: (vertices, triangles,
    /// tetrahedra, subdomains, quality), equal to those of [`Mesher::mesh`].
    pub fn summary(&self) -> (usize, usize, usize, usize, crate::mesh::Quality) {
        Mesh::summary_of_complex(self)
    }

    /// Per-cell circumcenter label (for the mesh extraction).
    pub(crate) fn cell_label(&self, c: u32) -> Label {
        self.clabel[c as usize]
    }

    /// Dimension of vertex `v`.
    pub(crate) fn vertex_dimension(&self, v: u32) -> u8 {
        self.vdim.get(v as usize).copied().unwrap_or(3)
    }

    /// Is the run in surface-only mode?
    pub(crate) fn surface_only(&self) -> bool {
        self.options.surface_only
    }

    /// The surface facet record of face `i` of `c`, if it is in `Del|S`.
    pub(crate) fn surface_facet(&self, c: u32, i: usize) -> Option<&SurfaceFacet> {
        if self.cflags[c as usize] & (1 << i) == 0 {
            return None;
        }
        let key = face_key(self.tri.cell_raw(c), i);
        self.facet_of.get(&key).map(|&id| &self.facets[id as usize])
    }

    /// Debug validation of the restricted complex: every flagged face has a record whose
    /// ball is centered on the dual and empty of vertices; every record is flagged; no
    /// facet in the queue meets the criteria... (used by tests).
    pub fn validate(&self) -> Result<(), String> {
        let mut count = 0;
        for c in self.tri.cells() {
            let c = c.0;
            for i in 0..4 {
                if let Some(f) = self.surface_facet(c, i) {
                    count += 1;
                    let v = self.tri.cell_raw(c);
                    if face_key(v, i) != f.key {
                        return Err(format!("facet record key mismatch at cell {c} face {i}"));
                    }
                    // Equidistant from the three vertices (it lies on the dual edge).
                    let d: Vec<f64> = f.key.iter().map(|&x| (self.tri.point(crate::VertexId(x)) - f.center).length()).collect();
                    let tol = 1e-6 * (1.0 + f.radius);
                    if (d[0] - d[1]).abs() > tol || (d[0] - d[2]).abs() > tol {
                        return Err(format!(
                            "surface ball of {:?} (center {:?}, stuck {}, dimensions {:?}) is not through its vertices: {d:?}",
                            f.key,
                            f.center,
                            f.stuck,
                            f.key.map(|x| self.vertex_dimension(x))
                        ));
                    }
                }
            }
        }
        // Each facet is seen from both sides.
        if count != 2 * self.facet_of.len() {
            return Err(format!("{count} flagged faces for {} surface facets", self.facet_of.len()));
        }
        // Empty surface Delaunay balls (brute force over vertices near the ball).
        for (&key, &id) in &self.facet_of {
            let f = &self.facets[id as usize];
            for v in self.tri.vertices() {
                if key.contains(&v.0) {
                    continue;
                }
                let d = (self.tri.point(v) - f.center).length();
                if d < f.radius * (1.0 - 1e-9) - 1e-12 {
                    return Err(format!(
                        "surface Delaunay ball of {key:?} (center {:?}, radius {}, stuck {}) contains vertex {} at {d}",
                        f.center, f.radius, f.stuck, v.0
                    ));
                }
            }
        }
        if self.phase == Phase::Done {
            // Every surface facet meets the facet criteria.
            for &id in self.facet_of.values() {
                let f = &self.facets[id as usize];
                let tri = f.key.map(|x| self.tri.point(crate::VertexId(x)));
                let info = FacetInfo { tri, center: f.center, radius: f.radius, sides: f.sides };
                if let Some((_, why)) = self.criteria.facet_is_bad(&info) {
                    return Err(format!("final facet {:?} fails the {why:?} criterion", f.key));
                }
                if f.key.iter().any(|&x| self.vertex_dimension(x) == 3) {
                    return Err(format!("final facet {:?} has a vertex inserted in the volume", f.key));
                }
            }
        }
        Ok(())
    }
}
