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

//!
//! Files: `options.rs` (the run's options), `error.rs` ([`MeshError`]), `init.rs`
//! (initialization and protection), `facets.rs` (the facet level), `cells.rs` (the cell
//! level), `manifold.rs` (the manifold repair); this file is the driver (phases, steps,
//! budgets, the queues' update and insertion).

mod cells;
mod error;
mod facets;
mod init;
mod manifold;
pub mod memory;
mod options;
pub mod protect;
pub mod verify;

pub use error::MeshError;
pub use manifold::{manifold_defects, ManifoldReport};
pub use options::{Manifold, MeshOptions, DEFAULT_SIZE_VERTICES};

use crate::complex::{Complex, DIM_CORNER, DIM_VOLUME};
use crate::criteria::{Criteria, FacetInfo};
use crate::delaunay::{Triangulation, VertexId};
use crate::domain::{Deadline, Domain, DomainError, DomainErrorKind};
use crate::mesh::Mesh;
use options::vertex_capacity;
use cells::cell_priority;
use crate::util::IndexedHeap;
use crate::warning::{Warning, WarningKind};
use std::sync::Arc;

/// Samples of the domain's thickness for default sizes (see `domain::thickness`).
const THICKNESS_SAMPLES: usize = 400_000;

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
    warnings: Vec<Warning>,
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
    /// Where the protection could not keep its balls apart (features closer than the minimum
    /// edge size), said only if a feature is then missing (`verify::missing_features`).
    protection_near_miss: Option<String>,
    /// Rounds of the manifold repair so far, and whether a round refined nothing new.
    manifold_rounds: usize,
    /// The fewest manifold defects seen by a repair round, and the rounds since (the repair
    /// gives up when they stop falling: an open surface's rim never closes).
    manifold_best: (usize, usize),
    /// The subdomain volumes estimated by the initial grid probe, when the domain probed
    /// (for the check of the result of a domain that does not know its volumes).
    probe_volumes: Option<crate::domain::ProbeVolumes>,
    /// Seconds of one slice of initialization (`None`: initialization runs in one step).
    init_slice: Option<f64>,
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
        let mut warnings: Vec<Warning> = criteria
            .validate()
            .map_err(MeshError::Criteria)?
            .into_iter()
            .map(|m| Warning::new(WarningKind::Criteria, m))
            .collect();
        let bbox = domain.bbox();
        // Default sizes follow thin parts (see `domain::thickness`): the domain's thickness
        // below the default size, when the caller gave no size.
        let thickness = if criteria.has_size() {
            None
        } else {
            domain.thickness(Criteria::default_size(&bbox), THICKNESS_SAMPLES).filter(|f| f.is_thin()).map(Arc::new)
        };
        if let Some(m) = criteria.with_default_sizes(&bbox, thickness.clone()) {
            warnings.push(Warning::new(WarningKind::DefaultSizes, m));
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
                warnings.push(Warning::new(
                    WarningKind::SizeEstimate,
                    format!(
                        "the default sizes follow this domain's thin parts and need about {estimate:.1e} \
                         vertices, more than the vertex budget of {m}: the run will stop at the budget"
                    ),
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
            warnings.push(Warning::new(
                WarningKind::SizeEstimate,
                format!(
                    "the sizes are very small for this domain: the mesh may need more than {:.0e} vertices; \
                     set a vertex budget or larger sizes",
                    estimate
                ),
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
            protection_near_miss: None,
            manifold_rounds: 0,
            manifold_best: (usize::MAX, 0),
            probe_volumes: None,
            init_slice: None,
        })
    }

    /// Runs initialization in slices of at most about `seconds` of the domain's time: a step
    /// of initialization returns when its slice ends (with the phase still
    /// [`Phase::Init`]) and the next step starts it again. Only for domains that remember
    /// their answers while a [`Deadline`] has a slice (the wasm binding's callback domains),
    /// so that the restarts cost little and give the same result; others ignore slices.
    pub fn set_init_slice(&mut self, seconds: Option<f64>) {
        self.init_slice = seconds;
    }

    /// Warnings so far (criteria that may not terminate, defaults used).
    pub fn warnings(&self) -> &[Warning] {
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
        let corners = self.options.features.as_ref().map_or(0, |g| g.corners.len());
        let at = |k: usize| self.options.features.as_ref().map_or(crate::geometry::DVec3::ZERO, |g| g.corners[k]);
        let w = verify::missing_features(cx, corners, &at, self.protection_near_miss.as_deref());
        self.warnings.extend(w.into_iter().map(|w| Warning::new(WarningKind::Features, w)));
        let polylines = self.options.features.as_ref().map_or(0, |g| g.curves.len());
        if let Some(w) = verify::polylines_left_out(cx, polylines) {
            self.warnings.push(Warning::new(WarningKind::Features, w));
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
            self.warnings.push(Warning::new(WarningKind::VolumeMismatch, w));
        }
        if let Some(w) = verify::thin_warning(cx) {
            self.warnings.push(Warning::new(WarningKind::ThinParts, w));
        }
        // The manifold promise, checked on the result (feature edges included).
        if self.options.manifold != Manifold::Off {
            let with_boundary = self.options.manifold == Manifold::WithBoundary;
            if let Some(e) = manifold::manifold_failure(cx, with_boundary, self.protection_near_miss.as_deref(), "") {
                return Err(self.fail(e));
            }
        }
        Ok(())
    }

    fn run_phase(&mut self, phase: Phase, budget: usize) -> Result<(), MeshError> {
        match phase {
            Phase::Init => {
                // Initialization is one call of many domain evaluations: the oracle checks the
                // time limit (and the end of a slice, see `Mesher::set_init_slice`) inside it
                // (see `domain::deadline`).
                let left = self.options.time_limit.map(|t| t - self.elapsed);
                let scope = Deadline::from_now(left, self.init_slice).install();
                let r = self.initialize();
                drop(scope);
                match (r, self.options.time_limit) {
                    (Err(MeshError::Domain(e)), Some(limit)) if e.kind == DomainErrorKind::DeadlinePassed => {
                        self.complex = None;
                        self.phase = Phase::Init;
                        Err(MeshError::TimeLimit { limit })
                    }
                    // The slice ended: initialization starts again at the next step.
                    (Err(MeshError::Domain(e)), _) if e.kind == DomainErrorKind::SliceEnded => Ok(()),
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

