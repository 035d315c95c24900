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

pub mod memory;
pub mod protect;
pub mod verify;

use crate::complex::{Complex, DIM_CORNER, DIM_CURVE, DIM_SURFACE, DIM_VOLUME};
use crate::domain::features::FeatureGraph;
use crate::criteria::{Criteria, CriteriaError, FacetInfo};
use crate::delaunay::{CellId, Prepared, Triangulation, VertexId, INFINITE};
use crate::domain::{Domain, DomainError};
use crate::error::TriangulationError;
use crate::geometry::DVec3;
use crate::mesh::Mesh;
use crate::util::IndexedHeap;
use std::fmt;
use std::sync::Arc;

/// Without a size criterion and without a vertex budget, a run whose default sizes (which
/// follow thin parts) need more vertices than this is refused with [`MeshError::TooThin`].
pub const DEFAULT_SIZE_VERTICES: usize = 1_000_000;

/// About how many vertices this machine's memory holds (about 1 KB per vertex; infinite
/// when the memory is unknown).
fn vertex_capacity() -> f64 {
    crate::sys::memory_bytes().unwrap_or(f64::INFINITY) / 1000.0
}

/// Facets between equal labels are refined down to this fraction of the facet size.
const EQUAL_LABEL_REFINEMENT: f64 = 0.25;

/// Samples of the domain's thickness for default sizes (see `domain::thickness`).
const THICKNESS_SAMPLES: usize = 400_000;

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
    /// Stop with [`MeshError::MemoryLimit`] before the mesher's large structures would
    /// exceed this many MB (MiB), with room left to extract the partial mesh (see
    /// [`memory`]; the domain's own data is not counted).
    pub max_memory_mb: Option<f64>,
    /// Extra initial points on the surface, inserted with the probed ones.
    pub initial_points: Vec<DVec3>,
    /// Sharp features to protect (corners and curves; see [`protect`]).
    pub features: Option<FeatureGraph>,
    /// Refine until the boundary is a 2-manifold (CGAL's `manifold()` options).
    pub manifold: Manifold,
}

impl Default for MeshOptions {
    fn default() -> Self {
        MeshOptions {
            surface_only: false,
            seed: 0,
            max_vertices: None,
            time_limit: None,
            max_memory_mb: None,
            initial_points: Vec::new(),
            features: None,
            manifold: Manifold::Off,
        }
    }
}

/// The manifold guarantee (CGAL's `parameters::manifold()`, `manifold_with_boundary()`,
/// `non_manifold()`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Manifold {
    /// No topological condition beyond the criteria.
    #[default]
    Off,
    /// Refine until every boundary edge has two facets and every boundary vertex one
    /// closed fan of facets around it (feature edges where more than two surfaces meet
    /// excepted).
    Manifold,
    /// As `Manifold`, but open boundaries (edges with one facet, vertices with one open fan)
    /// are accepted.
    WithBoundary,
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
        /// The volume inside the domain that its initial grid probe saw (`None`: none, or
        /// no probe): then the domain has parts, thinner than the sampling.
        probed_volume: Option<f64>,
    },
    /// The vertex budget was reached; the partial mesh is available.
    MaxVertices {
        /// The budget.
        limit: usize,
    },
    /// No size was given and the default sizes, which follow the domain's thin parts, would
    /// need more than [`DEFAULT_SIZE_VERTICES`] vertices (without a vertex budget).
    TooThin {
        /// The domain's description.
        domain: String,
        /// The thinnest place's thickness.
        thickness: f64,
        /// Where it is (a surface point).
        at: [f64; 3],
        /// The domain's bounding box diagonal.
        diagonal: f64,
        /// Estimated vertex count of the default sizes.
        estimate: f64,
        /// The default run's vertex count limit.
        budget: usize,
    },
    /// The time budget was reached; the partial mesh is available.
    TimeLimit {
        /// The budget, seconds.
        limit: f64,
    },
    /// The next growth of the mesher's arrays would exceed the memory budget; the partial
    /// mesh is available.
    MemoryLimit {
        /// The budget, MB (MiB).
        limit_mb: f64,
    },
}

impl MeshError {
    /// Did a budget stop the run (so that a partial mesh is available)?
    pub fn is_budget(&self) -> bool {
        matches!(self, MeshError::MaxVertices { .. } | MeshError::TimeLimit { .. } | MeshError::MemoryLimit { .. })
    }
}

impl fmt::Display for MeshError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            MeshError::Domain(e) => write!(f, "domain error: {e}"),
            MeshError::Criteria(e) => write!(f, "invalid criteria: {e}"),
            MeshError::Triangulation(e) => write!(f, "triangulation error: {e}"),
            MeshError::NoSurface { domain, probed_volume: Some(v) } => write!(
                f,
                "no surface found in {domain}, although its grid probe found parts inside it (volume \
                 about {}): they are thinner than the sampling, and refinement never met their \
                 surface; give smaller sizes (facet_size, cell_size), or initial points on the surface",
                crate::criteria::length(*v)
            ),
            MeshError::NoSurface { domain, probed_volume: None } => write!(
                f,
                "no surface found in {domain}: its labels do not change between the initial points \
                 (for a function, check its sign convention, f < 0 inside, and the bounding radius); \
                 give initial points on the surface, or smaller sizes"
            ),
            MeshError::TooThin { domain, thickness, at, diagonal, estimate, budget } => {
                let g = crate::criteria::length;
                write!(
                    f,
                    "{domain} has parts {} thick (the thinnest near ({}, {}, {})), 1/{:.0} of its bounding \
                     box diagonal: default sizes that respect them need about {estimate:.1e} vertices, more \
                     than a run without sizes makes ({budget}); ",
                    g(*thickness),
                    g(at[0]),
                    g(at[1]),
                    g(at[2]),
                    diagonal / thickness,
                )?;
                let capacity = vertex_capacity();
                if *estimate <= capacity {
                    write!(
                        f,
                        "set a vertex budget (--max-vertices, maxVertices) of about {:.1e} to mesh it so, or ",
                        (estimate * 1.5).ceil()
                    )?;
                } else {
                    write!(
                        f,
                        "that is beyond this machine's memory (about {capacity:.0e} vertices; a thickness that \
                         goes down to nothing, as at a knife edge, cannot be followed): "
                    )?;
                }
                write!(
                    f,
                    "give smaller sizes yourself (facet_size, facet_distance, cell_size; parts thinner than \
                     the facet size may come out wrong, which a volume warning reports)"
                )
            }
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
            MeshError::MemoryLimit { limit_mb } => write!(
                f,
                "stopped at the memory budget ({limit_mb} MB) before the criteria were met: the mesh \
                 is partial; raise max_memory_mb (in WebAssembly at most about 3500-4000 MB fit in \
                 the 4 GiB of wasm32: mesh natively beyond) or give larger sizes"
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

pub use crate::util::{FixedHasher, FixedMap, OUTWARD};

/// Sizes given per subdomain must name subdomains of the domain, when it knows them.
fn check_subdomain_labels(criteria: &Criteria, domain: &dyn Domain) -> Result<(), MeshError> {
    let Some(known) = domain.known_volumes() else { return Ok(()) };
    let labels: Vec<crate::domain::Label> = known.iter().map(|(l, _)| *l).collect();
    verify::check_labels(criteria, &labels).map_err(MeshError::Criteria)
}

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
    /// The mesh complex (`None` before initialization).
    complex: Option<Complex>,
    phase: Phase,
    fqueue: IndexedHeap,
    cqueue: IndexedHeap,
    warnings: Vec<String>,
    times: PhaseTimes,
    elapsed: f64,
    /// The cell scan's next cell slot (the scan runs in bounded steps).
    scan_next: usize,
    /// The error that left the complex inconsistent (an oracle failure in the middle of an
    /// update): no step runs again.
    failed: Option<MeshError>,
    /// Counts of the protected features (corners, curves, feature edges) after
    /// initialization.
    feature_counts: FeatureCounts,
    /// Rounds of the manifold repair so far, and whether a round refined nothing new.
    manifold_rounds: usize,
    /// The subdomain volumes estimated by the initial grid probe, when the domain probed
    /// (for the check of the result of a domain that does not know its volumes).
    probe_volumes: Option<crate::domain::ProbeVolumes>,
}

/// What the protection of sharp features put in the mesh.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FeatureCounts {
    /// Corner vertices (dimension 0).
    pub corners: usize,
    /// Curves (polylines) protected.
    pub polylines: usize,
    /// Feature edges (between consecutive protecting balls).
    pub feature_edges: usize,
    /// Protecting balls in all.
    pub balls: usize,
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
        // Default sizes follow thin parts (see `domain::thickness`): the domain's thickness
        // below the default size, when the caller gave no size.
        let thickness = if criteria.has_size() {
            None
        } else {
            domain.thickness(Criteria::default_size(&bbox), THICKNESS_SAMPLES).filter(|f| f.is_thin()).map(Arc::new)
        };
        if let Some(m) = criteria.with_default_sizes(&bbox, thickness.clone()) {
            warnings.push(m);
        }
        if let Some(f) = &thickness {
            let estimate = f.surface_vertices(|p| f.at(p));
            let budget = options.max_vertices;
            if estimate > DEFAULT_SIZE_VERTICES as f64 && budget.is_none() {
                let place = f.thinnest().expect("thin");
                return Err(MeshError::TooThin {
                    domain: domain.describe(),
                    thickness: place.thickness,
                    at: place.point.to_array(),
                    diagonal: bbox.diagonal(),
                    estimate,
                    budget: DEFAULT_SIZE_VERTICES,
                });
            }
            if let Some(m) = budget.filter(|&m| estimate > m as f64) {
                warnings.push(format!(
                    "the default sizes follow this domain's thin parts and need about {estimate:.1e} \
                     vertices, more than the vertex budget of {m}: the run will stop at the budget"
                ));
            }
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
        // Far beyond what the machine can hold (ten times over, as the estimate is rough):
        // refused unless the caller set a vertex budget.
        let capacity = vertex_capacity();
        if estimate > 10.0 * capacity && options.max_vertices.is_none() {
            return Err(MeshError::Criteria(verify::too_small(&criteria, size, estimate, capacity)));
        }
        check_subdomain_labels(&criteria, domain.as_ref())?;
        verify::check_polyline_ids(&criteria, options.features.as_ref().map_or(0, |g| g.curves.len())).map_err(MeshError::Criteria)?;
        verify::check_min_sizes(&criteria).map_err(MeshError::Criteria)?;
        verify::check_edge_size(&criteria, options.features.as_ref(), bbox.diagonal(), capacity).map_err(MeshError::Criteria)?;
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
            complex: None,
            phase: Phase::Init,
            fqueue: IndexedHeap::new(),
            cqueue: IndexedHeap::new(),
            warnings,
            times: PhaseTimes::default(),
            elapsed: 0.0,
            scan_next: 0,
            failed: None,
            feature_counts: FeatureCounts::default(),
            manifold_rounds: 0,
            probe_volumes: None,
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

    /// What the protection of sharp features put in the mesh at initialization (zeros
    /// without features).
    pub fn feature_counts(&self) -> FeatureCounts {
        self.feature_counts
    }

    /// Features in the current output: corner vertices, feature edges that are edges of the
    /// mesh, and the polylines protected (the counts of [`Mesher::mesh`]'s `vertex_dimensions`
    /// and `feature_edges`, without extracting it).
    pub fn mesh_feature_counts(&self) -> FeatureCounts {
        let Some(cx) = &self.complex else { return FeatureCounts::default() };
        let tri = cx.triangulation();
        let corners = tri.vertices().filter(|v| cx.vertex_dimension(v.0) == DIM_CORNER).count();
        let feature_edges = cx.feature_edges_sorted().iter().filter(|((a, b), _)| cx.is_edge(*a, *b)).count();
        FeatureCounts { corners, feature_edges, ..self.feature_counts }
    }

    /// The current phase.
    pub fn phase(&self) -> Phase {
        self.phase
    }

    /// Time spent per phase.
    pub fn phase_times(&self) -> PhaseTimes {
        self.times
    }

    /// The mesh complex (`None` before initialization).
    pub fn complex(&self) -> Option<&Complex> {
        self.complex.as_ref()
    }

    /// Gives up the mesher and returns its complex and domain (for optimizers and output).
    pub fn into_parts(self) -> (Option<Complex>, Box<dyn Domain>) {
        (self.complex, self.domain)
    }

    /// Gives up the mesher and extracts its mesh: the queues and the domain are freed before
    /// the extraction and the complex right after it, so that memory holds the complex and
    /// the output arrays at most (with [`Mesher::mesh`] it holds the whole mesher besides).
    pub fn into_mesh(self) -> Mesh {
        let (complex, domain) = self.into_parts();
        drop(domain);
        match complex {
            Some(c) => Mesh::from_complex(&c),
            None => Mesh::default(),
        }
    }

    /// The triangulation (read-only; empty before initialization).
    pub fn triangulation(&self) -> &Triangulation {
        static EMPTY: std::sync::OnceLock<Triangulation> = std::sync::OnceLock::new();
        match &self.complex {
            Some(c) => c.triangulation(),
            None => EMPTY.get_or_init(Triangulation::new),
        }
    }

    /// The domain.
    pub fn domain(&self) -> &dyn Domain {
        self.domain.as_ref()
    }

    /// Is the run in surface-only mode?
    pub fn surface_only(&self) -> bool {
        self.options.surface_only
    }

    /// The current state.
    pub fn progress(&self) -> Progress {
        let (vertices, facets, cells) = match &self.complex {
            Some(c) => (c.triangulation().num_vertices(), c.num_surface_facets(), c.num_domain_cells()),
            None => (0, 0, 0),
        };
        Progress {
            phase: self.phase,
            vertices,
            facets,
            cells,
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
    /// [`MeshError::Domain`] when the oracle fails; [`MeshError::NoSurface`]. An oracle
    /// failure in the middle of an insertion leaves the complex inconsistent: every later
    /// call returns the same error.
    pub fn step(&mut self, budget: usize) -> Result<Progress, MeshError> {
        if let Some(e) = &self.failed {
            return Err(e.clone());
        }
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
        let mut r = self.run_phase(phase, budget);
        if phase != Phase::Done && self.phase == Phase::Done {
            self.check_feature_edges();
            r = r.and_then(|_| self.check_result());
        }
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

    /// At the end of refinement: warns if a feature edge is no longer an edge of the mesh
    /// (the protection's conditions make that impossible in exact arithmetic; a lost edge would
    /// be missing from the output's feature edges).
    fn check_feature_edges(&mut self) {
        let Some(cx) = &self.complex else { return };
        let lost = cx.feature_edges_sorted().iter().filter(|((a, b), _)| !cx.is_edge(*a, *b)).count();
        if lost > 0 {
            self.warnings.push(format!(
                "{lost} of {} feature edges are not edges of the final mesh: the features are not fully \
                 protected there; try a smaller edge_size",
                cx.num_feature_edges()
            ));
        }
        let polylines = self.options.features.as_ref().map_or(0, |g| g.curves.len());
        if let Some(w) = verify::polylines_left_out(cx, polylines) {
            self.warnings.push(w);
        }
    }

    /// At the end of refinement: an empty mesh is an error, a volume that differs from the
    /// domain's known one a warning (see [`verify`]).
    fn check_result(&mut self) -> Result<(), MeshError> {
        let Some(cx) = &self.complex else { return Ok(()) };
        if verify::is_empty(cx) {
            return Err(self.fail(self.no_surface()));
        }
        match verify::determinism_error(cx, self.domain.as_ref()) {
            Ok(None) => {}
            Ok(Some(m)) => return Err(self.fail(MeshError::Domain(DomainError::new(m)))),
            Err(e) => return Err(self.fail(MeshError::Domain(e))),
        }
        if let Some(w) = verify::volume_warning(cx, self.domain.as_ref(), self.probe_volumes.as_ref()) {
            self.warnings.push(w);
        }
        if let Some(w) = verify::thin_warning(cx) {
            self.warnings.push(w);
        }
        Ok(())
    }

    fn run_phase(&mut self, phase: Phase, budget: usize) -> Result<(), MeshError> {
        match phase {
            Phase::Init => {
                // Initialization is one call of many domain evaluations: a label function
                // checks the time limit inside it (see `domain::set_call_deadline`).
                if let Some(t) = self.options.time_limit {
                    crate::domain::set_call_deadline(crate::sys::now_seconds() + (t - self.elapsed).max(0.0));
                }
                let r = self.initialize();
                crate::domain::set_call_deadline(f64::INFINITY);
                match (r, self.options.time_limit) {
                    (Err(MeshError::Domain(e)), Some(limit)) if e.message == crate::domain::CALL_DEADLINE_PASSED => {
                        self.complex = None;
                        self.phase = Phase::Init;
                        Err(MeshError::TimeLimit { limit })
                    }
                    (r, _) => r,
                }
            }
            Phase::Surface => self.refine_surface(budget),
            Phase::CellScan => self.cell_scan(budget).map(|done| {
                if done {
                    self.reserve_for_volume();
                    self.phase = Phase::Volume
                }
            }),
            Phase::Volume => self.refine_volume(budget),
            Phase::Done => Ok(()),
        }
    }

    // ----- initialization --------------------------------------------------------------

    fn initialize(&mut self) -> Result<(), MeshError> {
        let bbox = self.domain.bbox();
        let spacing = self.criteria.spacing_hint(&bbox);
        crate::domain::take_probe_volumes();
        let pts = self.domain.initial_points(spacing, self.options.seed)?;
        self.probe_volumes = crate::domain::take_probe_volumes();
        let mut points: Vec<DVec3> = pts.iter().map(|s| s.point).collect();
        points.extend(self.options.initial_points.iter().copied());
        if points.len() < 4 {
            return Err(self.no_surface());
        }
        // Protecting balls for sharp features: weighted points, and the surface points that
        // are not inside one.
        if let (Some(g), Some(f @ crate::criteria::SizingField::Function(_))) = (&self.options.features, &self.criteria.edge_size) {
            // A sizing function's values along the features, checked where the balls go.
            for p in g.corners.iter().chain(g.curves.iter().flat_map(|c| c.points.iter())) {
                if let Err(e) = f.try_at(*p, 0, "edge_size") {
                    return Err(self.fail(MeshError::Criteria(e)));
                }
            }
        }
        let protection = self.options.features.as_ref().filter(|g| !g.is_empty()).map(|g| {
            let diag = bbox.diagonal();
            let min_size = self.criteria.edge_min_size.unwrap_or(1e-5 * diag);
            let edge_size = self
                .criteria
                .edge_size
                .clone()
                .unwrap_or(crate::criteria::SizingField::Constant(spacing));
            protect::protect(g, &edge_size, self.criteria.edge_distance.as_ref(), min_size)
        });
        let mut weights = None;
        let first_ball = if let Some(pr) = &protection {
            self.warnings.extend(pr.warnings.iter().cloned());
            let balls = &pr.balls;
            points.retain(|&p| !inside_any_ball(balls, p, 1.2));
            let n = points.len();
            let mut w = vec![0.0; n];
            for b in balls {
                points.push(b.center);
                w.push(b.radius * b.radius);
            }
            weights = Some(w);
            n
        } else {
            points.len()
        };
        let mut tri = Triangulation::bulk(&points, weights.as_deref(), self.options.seed)?;
        if !tri.is_3d() {
            return Err(self.no_surface());
        }
        tri.enable_locate_grid(bbox.min, bbox.max);
        let mut cx = Complex::new(tri, DIM_SURFACE, self.options.surface_only);
        cx.set_patch_base(self.domain.max_patch_id());
        if let Some(pr) = &protection {
            let g = self.options.features.as_ref().expect("features");
            for (i, b) in pr.balls.iter().enumerate() {
                let v = (first_ball + i) as u32;
                if !cx.triangulation().is_vertex(VertexId(v)) {
                    return Err(MeshError::Triangulation(TriangulationError::NotAVertex { vertex: v }));
                }
                match b.feature {
                    protect::Feature::Corner(k) => cx.set_vertex_dimension(v, DIM_CORNER, k as i32),
                    protect::Feature::Curve(k, _) => cx.set_vertex_dimension(v, DIM_CURVE, k as i32),
                }
            }
            let mut edges = 0;
            for (a, b, k) in pr.edges() {
                cx.add_feature_edge(first_ball as u32 + a, first_ball as u32 + b, k as i32 + 1);
                edges += 1;
            }
            let corners = g.corners.len();
            self.feature_counts = FeatureCounts { corners, polylines: g.curves.len(), feature_edges: edges, balls: pr.balls.len() };
        }
        // Labels of every cell, then the facet scan.
        cx.rescan(self.domain.as_ref())?;
        cx.enable_label_hints();
        if cx.num_surface_facets() == 0 {
            // Refinement only ever starts from restricted facets: with none, the result
            // would be an empty mesh.
            return Err(self.no_surface());
        }
        if let Some(m) = self.options.max_vertices {
            let n = cx.triangulation().num_vertices();
            if n >= m {
                self.warnings.push(verify::budget_below_initial(n, m));
            }
        }
        self.complex = Some(cx);
        self.queue_changes()?;
        self.phase = Phase::Surface;
        self.check_initial_memory()
    }

    /// Updates the queues from the complex's last changes: destroyed cells and facets leave
    /// them, new bad facets (and, in the volume phase, new bad cells) enter.
    fn queue_changes(&mut self) -> Result<(), MeshError> {
        let cx = self.complex.as_ref().expect("complex");
        let ch = cx.changes();
        for &c in &ch.removed_cells {
            self.cqueue.remove(c);
        }
        for &id in &ch.removed_facets {
            self.fqueue.remove(id);
        }
        let tri = cx.triangulation();
        for &id in &ch.new_facets {
            let f = cx.facet(id);
            // CGAL's default facet topology criterion (FACET_VERTICES_ON_SURFACE): a surface
            // facet with a vertex inserted in the volume is refined, so that the boundary
            // mesh only has vertices on the surface.
            let off_surface = f.key.iter().any(|&x| cx.vertex_dimension(x) == DIM_VOLUME);
            if off_surface {
                self.fqueue.push(id, f.radius);
                continue;
            }
            // A facet between two cells of one label: the surface is crossed twice across it
            // (a part or gap thinner than the sampling). Its surface center is inserted as
            // for a bad facet while it is larger than a quarter of the facet size there
            // (never below facet_min_size): thin parts are resolved to 4x the sizes asked
            // for, no further (the rest is reported at the end), so refinement terminates
            // even where the thickness goes down to nothing.
            if f.equal_labels && !self.options.surface_only && f.radius > self.equal_label_floor(f.center, f.sides) {
                self.fqueue.push(id, f.radius);
                continue;
            }
            let info = FacetInfo {
                tri: f.verts.map(|x| tri.point(VertexId(x))),
                center: f.center,
                radius: f.radius,
                sides: f.sides,
                weights: f.verts.map(|x| tri.weight(VertexId(x))),
            };
            match self.criteria.check_facet(&info) {
                Ok(Some((prio, _))) => self.fqueue.push(id, prio),
                Ok(None) => {}
                Err(e) => return Err(self.fail(MeshError::Criteria(e))),
            }
        }
        if self.phase >= Phase::Volume {
            let cx = self.complex.as_ref().expect("complex");
            let ch = cx.changes();
            for (k, &c) in ch.new_cells.iter().enumerate() {
                let cc = ch.new_cell_centers[k];
                if !cc.x.is_nan() {
                    match cell_priority(&self.criteria, cx, c, cc) {
                        Ok(Some(prio)) => self.cqueue.push(c, prio),
                        Ok(None) => {}
                        Err(e) => return Err(self.fail(MeshError::Criteria(e))),
                    }
                }
            }
        }
        Ok(())
    }

    /// The radius down to which facets between equal labels are refined (see
    /// `queue_changes`): a quarter of the facet size at `center` (of the typical spacing
    /// without one), at least `facet_min_size`.
    fn equal_label_floor(&self, center: DVec3, sides: (crate::domain::Label, crate::domain::Label)) -> f64 {
        let size = match &self.criteria.facet_size {
            Some(s) => s.at_surface(center, sides),
            None => self.criteria.spacing_hint(&self.domain.bbox()),
        };
        crate::geometry::fmax(EQUAL_LABEL_REFINEMENT * size, self.criteria.facet_min_size.unwrap_or(0.0))
    }

    /// [`MeshError::NoSurface`] for this domain, with the volume its probe saw.
    fn no_surface(&self) -> MeshError {
        let v: f64 = self.probe_volumes.iter().flat_map(|p| p.volumes.iter().map(|(_, v)| v)).sum();
        MeshError::NoSurface { domain: self.domain.describe(), probed_volume: (v > 0.0).then_some(v) }
    }

    /// Records `e` as the error that stops the run for good, and returns it.
    fn fail(&mut self, e: MeshError) -> MeshError {
        self.failed = Some(e.clone());
        e
    }

    // ----- insertion and restricted-complex update --------------------------------------

    /// Inserts the prepared point (`triangulation().cavity()` is its conflict zone) as a
    /// vertex of dimension `dim`, updating both restricted complexes and the queues.
    fn commit(&mut self, dim: u8) -> Result<(), MeshError> {
        self.make_room()?;
        let cx = self.complex.as_mut().expect("complex");
        let v = cx.triangulation_mut().commit_insertion()?;
        cx.set_vertex_dimension(v.0, dim, -1);
        if let Err(e) = cx.update(self.domain.as_ref()) {
            let e = MeshError::Domain(e);
            self.failed = Some(e.clone());
            return Err(e);
        }
        self.queue_changes()?;
        if let Some(m) = self.options.max_vertices {
            if self.triangulation().num_vertices() >= m {
                return Err(MeshError::MaxVertices { limit: m });
            }
        }
        Ok(())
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
        let Some((prio, id)) = self.fqueue.pop() else {
            return Ok(false);
        };
        let cx = self.complex.as_mut().expect("complex");
        let f = *cx.facet(id);
        let tri = cx.triangulation_mut();
        let hint = tri.incident_cell(VertexId(f.key[0]));
        match tri.prepare_insertion(f.center, 0.0, hint)? {
            // The center of an empty surface ball is as far from every vertex as from the
            // facet's (its radius). A vertex (nearly) at the center means the ball is not
            // empty: a degenerate dual (several cospherical cells with one circumcenter)
            // whose surface point was found again, a rounding unit from the vertex already
            // inserted there. Inserting it would make an edge of 1e-16 that the angle
            // criterion then refines around forever.
            Prepared::Cavity if nearest_cavity_vertex(tri, f.center) > 1e-3 * f.radius && outside_balls(tri, f.center) => {
                if let Err(e) = self.commit(DIM_SURFACE) {
                    // The memory budget stops before the insertion: the facet waits again.
                    if matches!(e, MeshError::MemoryLimit { .. }) {
                        self.fqueue.push(id, prio);
                    }
                    return Err(e);
                }
            }
            // The center is already a vertex (or cannot be inserted): nothing to gain; do not
            // let it block anything again.
            _ => cx.set_facet_stuck(id),
        }
        Ok(true)
    }

    fn refine_surface(&mut self, budget: usize) -> Result<(), MeshError> {
        let start = crate::sys::now_seconds();
        for k in 0..budget {
            if !self.refine_one_facet()? {
                // With the manifold option, the surface phase ends only once the boundary is
                // manifold in a surface-only run (a volume run repairs at its end).
                if self.options.surface_only && self.manifold_repair() {
                    continue;
                }
                self.phase = if self.options.surface_only { Phase::Done } else { Phase::CellScan };
                return Ok(());
            }
            if k % 64 == 63 {
                self.check_time(start)?;
            }
        }
        self.check_time(start)
    }

    /// Queues the bad cells, in slot order, up to `budget * 32` cells per step and checking
    /// the clock as it goes (sizing functions may be slow callbacks): returns whether the
    /// scan is over.
    fn cell_scan(&mut self, budget: usize) -> Result<bool, MeshError> {
        let start = crate::sys::now_seconds();
        let cx = self.complex.as_ref().expect("complex");
        let tri = cx.triangulation();
        let cap = tri.cell_capacity();
        let end = cap.min(self.scan_next.saturating_add(budget.saturating_mul(32)));
        let mut err = None;
        while self.scan_next < end {
            let c = CellId(self.scan_next as u32);
            self.scan_next += 1;
            if !tri.is_cell(c) || tri.is_infinite(c) {
                continue;
            }
            if let Some(cc) = tri.orthocenter(c) {
                match cell_priority(&self.criteria, cx, c.0, cc) {
                    Ok(Some(prio)) => self.cqueue.push(c.0, prio),
                    Ok(None) => {}
                    Err(e) => {
                        err = Some(e);
                        break;
                    }
                }
            }
            if self.scan_next % 256 == 0 {
                self.check_time(start)?;
            }
        }
        match err {
            Some(e) => Err(self.fail(MeshError::Criteria(e))),
            None => Ok(self.scan_next >= cap),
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
                if self.manifold_repair() {
                    continue;
                }
                self.phase = Phase::Done;
                return Ok(());
            };
            let cx = self.complex.as_mut().expect("complex");
            let Some(p) = cx.triangulation().orthocenter(CellId(c)) else { continue };
            match cx.triangulation_mut().prepare_insertion(p, 0.0, Some(CellId(c)))? {
                Prepared::Cavity if outside_balls(cx.triangulation(), p) => {}
                _ => continue,
            }
            // Encroachment: is p inside the surface Delaunay ball of a facet it would destroy?
            let mut encroached = false;
            let cx = self.complex.as_ref().expect("complex");
            for &cc in cx.triangulation().cavity() {
                let fl = cx.surface_faces(cc);
                if fl == 0 {
                    continue;
                }
                for i in 0..4 {
                    if fl & (1 << i) == 0 {
                        continue;
                    }
                    if let Some(id) = cx.surface_facet_id(cc, i) {
                        let f = cx.facet(id);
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
            if let Err(e) = self.commit(DIM_VOLUME) {
                // The memory budget stops before the insertion: the cell waits again.
                if matches!(e, MeshError::MemoryLimit { .. }) {
                    self.cqueue.push(c, prio);
                }
                return Err(e);
            }
        }
        Ok(())
    }

    /// With the manifold option: queues surface facets where the boundary is not a
    /// 2-manifold (the largest facet at each bad edge or vertex) and returns true when it
    /// queued any. Gives up, with a warning, after many rounds or when nothing left can be
    /// refined.
    fn manifold_repair(&mut self) -> bool {
        if self.options.manifold == Manifold::Off {
            return false;
        }
        const MAX_ROUNDS: usize = 200;
        let cx = self.complex.as_ref().expect("complex");
        let report = manifold_defects(cx, self.options.manifold == Manifold::WithBoundary);
        if report.edges == 0 && report.vertices == 0 {
            return false;
        }
        self.manifold_rounds += 1;
        let mut queued = false;
        if self.manifold_rounds <= MAX_ROUNDS {
            for id in report.facets {
                let f = cx.facet(id);
                if !f.stuck {
                    self.fqueue.push(id, f.radius);
                    queued = true;
                }
            }
        }
        if !queued {
            self.warnings.push(format!(
                "the boundary is not a 2-manifold at {} edges and {} vertices and refinement cannot repair it                  (the facets there cannot be refined further{}): give smaller sizes",
                report.edges,
                report.vertices,
                if self.manifold_rounds > MAX_ROUNDS { ", or the repair took too many rounds" } else { "" }
            ));
            // Stop asking.
            self.options.manifold = Manifold::Off;
        }
        queued
    }

    // ----- output ------------------------------------------------------------------------

    /// The current mesh: in surface-only mode the surface triangles; otherwise the
    /// tetrahedra of `Del|Ω` with their boundary and interface triangles. Empty before
    /// initialization.
    pub fn mesh(&self) -> Mesh {
        match &self.complex {
            Some(c) => Mesh::from_complex(c),
            None => Mesh::default(),
        }
    }

    /// Counts and quality of the current mesh without extracting it: (vertices, triangles,
    /// tetrahedra, subdomains, quality), equal to those of [`Mesher::mesh`].
    pub fn summary(&self) -> (usize, usize, usize, usize, crate::mesh::Quality) {
        match &self.complex {
            Some(c) => Mesh::summary_of_complex(c),
            None => (0, 0, 0, 0, Mesh::default().quality()),
        }
    }

    /// Validation of the run (used by tests): the complex's [`Complex::sanity_check`] (with
    /// the boundary checks when the run is done), and, when done, every surface facet meets
    /// the facet criteria and has its vertices on the surface.
    pub fn validate(&self) -> Result<(), String> {
        let Some(cx) = &self.complex else { return Ok(()) };
        cx.sanity_check(self.domain.as_ref(), self.phase == Phase::Done)?;
        if self.phase == Phase::Done {
            let tri = cx.triangulation();
            for id in cx.facet_ids() {
                let f = cx.facet(id);
                let info = FacetInfo { tri: f.verts.map(|x| tri.point(VertexId(x))), center: f.center, radius: f.radius, sides: f.sides, weights: f.verts.map(|x| tri.weight(crate::delaunay::VertexId(x))) };
                if let Some((_, why)) = self.criteria.facet_is_bad(&info) {
                    return Err(format!("final facet {:?} fails the {why:?} criterion (stuck {})", f.key, f.stuck));
                }
                if f.key.iter().any(|&x| cx.vertex_dimension(x) == DIM_VOLUME) {
                    return Err(format!("final facet {:?} has a vertex inserted in the volume", f.key));
                }
            }
        }
        Ok(())
    }
}

/// Where the boundary of a complex is not a 2-manifold.
#[derive(Clone, Debug, Default)]
pub struct ManifoldReport {
    /// Boundary edges with other than two facets (one allowed `with_boundary`), counted per
    /// subdomain whose boundary they are on; feature edges excepted.
    pub edges: usize,
    /// Boundary vertices whose facets do not form one fan (closed, or open `with_boundary`),
    /// per subdomain.
    pub vertices: usize,
    /// The largest facet at each bad edge and vertex (ids, sorted, distinct).
    pub facets: Vec<u32>,
}

/// Checks that the boundary of every subdomain (its facets of `Del|S`) is a 2-manifold: each
/// edge on two facets (or one, with boundary), each vertex's facets one fan around it.
/// Feature edges are exempt from the edge test (more than two surfaces may meet there).
pub fn manifold_defects(cx: &Complex, with_boundary: bool) -> ManifoldReport {
    use std::collections::BTreeMap;
    let mut ids: Vec<u32> = cx.facet_ids().collect();
    ids.sort_unstable();
    // Per (subdomain, edge): facets; per (subdomain, vertex): the opposite edges.
    let mut edges: BTreeMap<(i32, u32, u32), Vec<u32>> = BTreeMap::new();
    let mut links: BTreeMap<(i32, u32), Vec<(u32, u32)>> = BTreeMap::new();
    for &id in &ids {
        let f = cx.facet(id);
        let k = f.key;
        for l in [f.sides.0, f.sides.1] {
            if l == 0 || (f.sides.0 == f.sides.1) {
                continue;
            }
            for (a, b, o) in [(k[0], k[1], k[2]), (k[1], k[2], k[0]), (k[0], k[2], k[1])] {
                edges.entry((l, a, b)).or_default().push(id);
                links.entry((l, o)).or_default().push((a.min(b), a.max(b)));
            }
        }
    }
    let mut report = ManifoldReport::default();
    let largest = |fs: &[u32]| -> u32 {
        *fs.iter()
            .max_by(|&&x, &&y| cx.facet(x).radius.total_cmp(&cx.facet(y).radius).then(x.cmp(&y)))
            .expect("nonempty")
    };
    for (&(_, a, b), fs) in &edges {
        let n = fs.len();
        let ok = n == 2 || (with_boundary && n == 1) || cx.feature_edge(a, b).is_some();
        if !ok {
            report.edges += 1;
            report.facets.push(largest(fs));
        }
    }
    for (&(l, v), es) in &links {
        // The link graph: its vertices have degree 2 (closed fan) or it is one path.
        let mut deg: BTreeMap<u32, u32> = BTreeMap::new();
        for &(a, b) in es {
            *deg.entry(a).or_default() += 1;
            *deg.entry(b).or_default() += 1;
        }
        let ends = deg.values().filter(|&&d| d == 1).count();
        let bad_deg = deg.values().any(|&d| d > 2);
        // Connected components (union-find over the link's vertices).
        let verts: Vec<u32> = deg.keys().copied().collect();
        let mut parent: Vec<usize> = (0..verts.len()).collect();
        fn root(p: &mut [usize], mut x: usize) -> usize {
            while p[x] != x {
                p[x] = p[p[x]];
                x = p[x];
            }
            x
        }
        for &(a, b) in es {
            let (i, j) = (verts.binary_search(&a).unwrap(), verts.binary_search(&b).unwrap());
            let (ri, rj) = (root(&mut parent, i), root(&mut parent, j));
            if ri != rj {
                parent[ri.max(rj)] = ri.min(rj);
            }
        }
        let comps = (0..verts.len()).filter(|&i| root(&mut parent, i) == i).count();
        let fan = comps == 1 && !bad_deg && (ends == 0 || (with_boundary && ends == 2));
        // A vertex on a feature curve may see more than one fan where several surfaces meet;
        // only a curve vertex with a single closed or open fan per subdomain is required.
        let feature_vertex = cx.vertex_dimension(v) <= crate::complex::DIM_CURVE;
        if !fan && !(feature_vertex && comps == 1) {
            report.vertices += 1;
            let fs: Vec<u32> = es
                .iter()
                .filter_map(|&(a, b)| cx.facet_id([v, a, b]))
                .filter(|&id| {
                    let f = cx.facet(id);
                    f.sides.0 == l || f.sides.1 == l
                })
                .collect();
            if !fs.is_empty() {
                report.facets.push(largest(&fs));
            }
        }
    }
    report.facets.sort_unstable();
    report.facets.dedup();
    report
}

/// The refinement priority of cell `c` (orthocenter `cc`) when it is in `Del|Ω` and fails
/// the cell criteria.
fn cell_priority(criteria: &Criteria, cx: &Complex, c: u32, cc: DVec3) -> Result<Option<f64>, CriteriaError> {
    let l = cx.cell_label(c);
    if l == 0 {
        return Ok(None);
    }
    let tri = cx.triangulation();
    let v = tri.cell_raw(c);
    let tet = v.map(|x| tri.point(VertexId(x)));
    let w0 = tri.weight(VertexId(v[0]));
    let r = if w0 == 0.0 {
        (cc - tet[0]).length()
    } else {
        // The radius of the orthogonal sphere; none (the orthocenter lies inside the
        // protecting balls of all four vertices) means nothing to refine.
        let p2 = (cc - tet[0]).length_squared() - w0;
        if p2 <= 0.0 {
            return Ok(None);
        }
        p2.sqrt()
    };
    Ok(criteria.check_cell(&tet, cc, r, l)?.map(|(prio, _)| prio))
}

/// Is `p` outside every protecting ball (positive power to every weighted vertex of the
/// prepared cavity)? Always true in an unweighted triangulation. A Steiner point inside a
/// ball could break the feature edge the ball protects.
fn outside_balls(tri: &Triangulation, p: DVec3) -> bool {
    if !tri.is_weighted() {
        return true;
    }
    for &c in tri.cavity() {
        for v in tri.cell_raw(c) {
            if v != INFINITE {
                let w = tri.weight(VertexId(v));
                if w > 0.0 && (tri.point(VertexId(v)) - p).length_squared() <= w {
                    return false;
                }
            }
        }
    }
    true
}

/// Is `p` within `factor` times the radius of one of the balls (brute force: used once, on
/// the initial points)?
fn inside_any_ball(balls: &[protect::Ball], p: DVec3, factor: f64) -> bool {
    balls.iter().any(|b| (b.center - p).length() < factor * b.radius)
}

/// Distance from `p` to the nearest vertex of the prepared cavity (the nearest vertex of the
/// triangulation: it is a neighbour of `p` once inserted).
fn nearest_cavity_vertex(tri: &Triangulation, p: DVec3) -> f64 {
    let mut best = f64::INFINITY;
    for &c in tri.cavity() {
        for v in tri.cell_raw(c) {
            if v != INFINITE {
                best = crate::geometry::fmin(best, (tri.point(VertexId(v)) - p).length_squared());
            }
        }
    }
    best.sqrt()
}
