//! The meshing pipeline (CGAL's `make_mesh_3`): protection of sharp features, restricted
//! Delaunay refinement and the optimization stages, run in order as steps of one type with
//! one budget and one observer.
//!
//! [`Pipeline::step`] does a bounded amount of work of the current stage and reports
//! [`Progress`]; [`Pipeline::run`] loops over it. The stages:
//!
//! 1. refinement ([`crate::refine::Mesher`]: initialization with the protecting balls of
//!    sharp features, then the facet and cell levels), bounded by the budget's vertices,
//!    memory and time;
//! 2. optimization ([`crate::optimize::Optimizer`]: Lloyd, ODT, perturbation, exudation, as
//!    asked) of a complete volume mesh, with what the time limit leaves after refinement;
//! 3. with [`Pipeline::set_order`] 2, the elevation to second-order elements
//!    ([`crate::elevate::elevate`]: edge nodes on the surface and the feature curves, every
//!    element's Jacobian positive at its ten nodes) of a complete run;
//! 4. finished: the complex is kept for output ([`Pipeline::mesh`], [`Pipeline::take_mesh`],
//!    [`Pipeline::order2`]).
//!
//! A budget stop (vertices, time or memory during refinement) or an abort ends the run with
//! the partial mesh: [`Pipeline::stopped`] says why. The run's time limit covers refinement and
//! optimization: a stage cut short by it ends with a complete, valid mesh and a
//! [`WarningKind::OptimizationTimeLimit`] warning. Warnings and progress go to the
//! [`Observer`] (whose methods do nothing by default), and are kept ([`Pipeline::warnings`]).
//!
//! A new stage is added here once: a variant of the private `State`, its step, and its place
//! in `Pipeline::advance` (the only place that decides what runs next).

mod observer;

pub use observer::{NullObserver, Observer};

use crate::complex::Complex;
use crate::criteria::Criteria;
use crate::domain::Domain;
use crate::elevate::Order2;
use crate::mesh::Mesh;
use crate::optimize::{OptimizeError, OptimizeOptions, OptimizeProgress, Optimizer, StageStats};
use crate::refine::{FeatureCounts, MeshError, MeshOptions, Mesher, Phase, PhaseTimes};
use crate::warning::{Warning, WarningKind};
use std::fmt;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// The run's budget: what stops it early with a partial mesh. Taken from the
/// [`MeshOptions`] (`max_vertices`, `max_memory_mb`, `time_limit`), plus an abort flag.
#[derive(Clone, Debug, Default)]
pub struct Budget {
    /// Vertices at most (refinement stops there).
    pub max_vertices: Option<usize>,
    /// Seconds for refinement and optimization together: refinement stops there with a
    /// partial mesh; optimization gets what refinement left and stops with a complete one.
    pub time_limit: Option<f64>,
    /// MB (MiB) of the mesher's large structures at most (see [`crate::refine::memory`]).
    pub max_memory_mb: Option<f64>,
    /// Set (from any thread) to stop the run at its next step, with the mesh as it is.
    pub abort: Option<Arc<AtomicBool>>,
}

impl Budget {
    fn aborted(&self) -> bool {
        self.abort.as_ref().is_some_and(|a| a.load(Ordering::Relaxed))
    }
}

/// The stage a pipeline is in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum StageKind {
    /// Restricted Delaunay refinement (with the protection of features at its start).
    Refine,
    /// The optimization stages.
    Optimize,
    /// Finished (complete, or stopped: see [`Pipeline::stopped`]).
    Done,
}

/// A snapshot of a run, returned by [`Pipeline::step`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Progress {
    /// The stage the next step works in (`Done` when finished).
    pub stage: StageKind,
    /// Refinement's progress (its last one once refinement is over).
    pub refine: crate::refine::Progress,
    /// The optimizer's progress once optimization has started (`None` before, and in runs
    /// without optimization).
    pub optimize: Option<OptimizeProgress>,
    /// Seconds of refinement and optimization so far.
    pub elapsed_s: f64,
    /// Is the run over?
    pub done: bool,
}

/// Why a run ended before its stages were all done (the mesh is partial when refinement
/// stopped).
#[derive(Clone, Debug, PartialEq)]
pub enum Stop {
    /// A budget stopped refinement ([`MeshError::MaxVertices`], [`MeshError::TimeLimit`],
    /// [`MeshError::MemoryLimit`]).
    Budget(MeshError),
    /// The abort flag was set.
    Aborted,
}

/// Why a run failed (no mesh).
#[derive(Clone, Debug, PartialEq)]
pub enum PipelineError {
    /// Refinement failed (or its options are invalid).
    Mesh(MeshError),
    /// Optimization failed (or its options are invalid).
    Optimize(OptimizeError),
}

impl PipelineError {
    /// The stable kind of the error.
    pub fn code(&self) -> crate::error::ErrorCode {
        match self {
            PipelineError::Mesh(e) => e.code(),
            PipelineError::Optimize(e) => e.code(),
        }
    }
}

impl fmt::Display for PipelineError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PipelineError::Mesh(e) => e.fmt(f),
            PipelineError::Optimize(e) => e.fmt(f),
        }
    }
}

impl std::error::Error for PipelineError {}

impl From<MeshError> for PipelineError {
    fn from(e: MeshError) -> Self {
        PipelineError::Mesh(e)
    }
}

impl From<OptimizeError> for PipelineError {
    fn from(e: OptimizeError) -> Self {
        PipelineError::Optimize(e)
    }
}

/// What the pipeline holds in each stage (one per run: the size difference does not matter).
#[allow(clippy::large_enum_variant)]
enum State {
    Refine(Box<Mesher>),
    Optimize { complex: Complex, domain: Box<dyn Domain>, optimizer: Optimizer },
    /// The complex for output (`None` once taken, or when refinement never initialized).
    Done(Option<Complex>),
}

/// The meshing pipeline. See the module documentation.
pub struct Pipeline {
    state: State,
    optimize: OptimizeOptions,
    surface_only: bool,
    budget: Budget,
    observer: Box<dyn Observer>,
    /// The criteria refinement used (with defaults filled in), for the optimizer.
    criteria: Criteria,
    /// Refinement's last progress, phase times and feature counts (kept when it ends).
    refine: crate::refine::Progress,
    times: PhaseTimes,
    features: FeatureCounts,
    /// Warnings of the stages so far; the first `reported` went to the observer.
    warnings: Vec<Warning>,
    reported: usize,
    /// The optimizer's statistics and seconds (kept when it ends).
    stage_stats: Vec<StageStats>,
    optimize_s: f64,
    /// Is the complex still the Delaunay (regular) triangulation of its weighted vertices
    /// after the optimization stages (`stats.delaunay`)?
    delaunay: bool,
    /// The dihedral histogram when optimization started.
    histogram_before: Option<[u64; 18]>,
    stopped: Option<Stop>,
    failed: Option<PipelineError>,
    /// How messages name the time limit (`time_limit`; `--time-limit` for the CLI).
    time_limit_name: String,
    /// The element order of the output (1, or 2: the elevation stage runs at the end).
    order: u8,
    /// The features protected (for the elevation of feature edges onto their curves).
    feature_graph: Option<crate::domain::features::FeatureGraph>,
    /// The elevation stage's result: the mesh it was computed on (the complex's, extracted
    /// once) and its second-order nodes, with the stage's seconds.
    elevated: Option<(Mesh, Order2)>,
    elevate_s: f64,
}

impl Pipeline {
    /// A pipeline meshing `domain` with `criteria` and `options` (whose `max_vertices`,
    /// `time_limit` and `max_memory_mb` are the budget), then optimizing with `optimize`
    /// (not in a surface-only run).
    ///
    /// # Errors
    /// As [`Mesher::new`]; [`OptimizeError::Options`] for invalid optimization options.
    pub fn new(domain: Box<dyn Domain>, criteria: Criteria, options: MeshOptions, optimize: OptimizeOptions) -> Result<Pipeline, PipelineError> {
        let budget = Budget {
            max_vertices: options.max_vertices,
            time_limit: options.time_limit,
            max_memory_mb: options.max_memory_mb,
            abort: None,
        };
        let surface_only = options.surface_only;
        let feature_graph = options.features.clone();
        let mesher = Mesher::new(domain, criteria, options)?;
        if !surface_only {
            optimize.validate().map_err(OptimizeError::Options)?;
        }
        Ok(Pipeline {
            criteria: mesher.criteria().clone(),
            refine: mesher.progress(),
            state: State::Refine(Box::new(mesher)),
            optimize,
            surface_only,
            budget,
            observer: Box::new(NullObserver),
            times: PhaseTimes::default(),
            features: FeatureCounts::default(),
            warnings: Vec::new(),
            reported: 0,
            stage_stats: Vec::new(),
            optimize_s: 0.0,
            delaunay: true,
            histogram_before: None,
            stopped: None,
            failed: None,
            time_limit_name: "time_limit".into(),
            order: 1,
            feature_graph,
            elevated: None,
            elevate_s: 0.0,
        })
    }

    /// Sends progress and warnings to `observer` from now on.
    pub fn set_observer(&mut self, observer: Box<dyn Observer>) {
        self.observer = observer;
    }

    /// Stops the run at its next step once `flag` is set.
    pub fn set_abort(&mut self, flag: Arc<AtomicBool>) {
        self.budget.abort = Some(flag);
    }

    /// Runs initialization in slices of about `seconds` (see [`Mesher::set_init_slice`]).
    pub fn set_init_slice(&mut self, seconds: Option<f64>) {
        if let State::Refine(m) = &mut self.state {
            m.set_init_slice(seconds);
        }
    }

    /// The element order of the output: 1 (the default) or 2 (10-node tetrahedra and 6-node
    /// triangles: the elevation stage, [`crate::elevate::elevate`], runs after the others;
    /// [`Pipeline::order2`] gives its nodes and [`Pipeline::take_mesh`] the mesh they number).
    ///
    /// # Panics
    /// If `order` is not 1 or 2 (callers check the option).
    pub fn set_order(&mut self, order: u8) {
        assert!(order == 1 || order == 2, "element order {order}: 1 or 2");
        self.order = order;
    }

    /// How messages name the time limit, as the caller spells the option (default
    /// `time_limit`).
    pub fn set_time_limit_name(&mut self, name: &str) {
        self.time_limit_name = name.to_string();
    }

    /// The budget.
    pub fn budget(&self) -> &Budget {
        &self.budget
    }

    /// Seconds the time limit leaves after what the run has spent so far (`None` without a
    /// limit): what the optimization stages get once refinement is over.
    pub fn time_left(&self) -> Option<f64> {
        self.budget.time_limit.map(|t| t - self.elapsed())
    }

    /// Seconds of refinement and optimization so far.
    pub fn elapsed(&self) -> f64 {
        let optimize = match &self.state {
            State::Optimize { optimizer, .. } => optimizer.elapsed(),
            _ => self.optimize_s,
        };
        self.refine_progress().elapsed_s + optimize
    }

    /// Runs every stage to its end.
    ///
    /// # Errors
    /// As [`Pipeline::step`].
    pub fn run(&mut self) -> Result<Progress, PipelineError> {
        loop {
            let p = self.step(1 << 12)?;
            if p.done {
                return Ok(p);
            }
        }
    }

    /// Does about `budget` units of work of the current stage (insertions; vertex attempts
    /// while optimizing) and reports progress (to the observer too, after the warnings that
    /// came up).
    ///
    /// # Errors
    /// A failure of refinement or optimization; every later call returns it again. A budget
    /// stop is not an error: the run is done and [`Pipeline::stopped`] says why.
    pub fn step(&mut self, budget: usize) -> Result<Progress, PipelineError> {
        if let Some(e) = &self.failed {
            return Err(e.clone());
        }
        let r = self.step_inner(budget);
        self.report_warnings();
        if let Err(e) = r {
            self.failed = Some(e.clone());
            return Err(e);
        }
        let p = self.progress();
        self.observer.progress(&p);
        Ok(p)
    }

    fn step_inner(&mut self, budget: usize) -> Result<(), PipelineError> {
        if !matches!(self.state, State::Done(_)) && self.budget.aborted() {
            self.stopped = Some(Stop::Aborted);
            return self.advance(true);
        }
        match &mut self.state {
            State::Refine(m) => {
                let r = m.step(budget);
                self.refine = m.progress();
                self.times = m.phase_times();
                match r {
                    Ok(p) if p.phase == Phase::Done => self.advance(false),
                    Ok(_) => Ok(()),
                    Err(e) if e.is_budget() => {
                        self.stopped = Some(Stop::Budget(e));
                        self.advance(true)
                    }
                    Err(e) => Err(e.into()),
                }
            }
            State::Optimize { complex, domain, optimizer } => {
                let p = optimizer.step(complex, domain.as_ref(), budget)?;
                if p.done {
                    self.advance(false)?;
                }
                Ok(())
            }
            State::Done(_) => Ok(()),
        }
    }

    /// Ends the current stage and starts the next one (`stop`: the run ends here). The only
    /// place that orders the stages.
    fn advance(&mut self, stop: bool) -> Result<(), PipelineError> {
        match std::mem::replace(&mut self.state, State::Done(None)) {
            State::Refine(m) => {
                self.refine = m.progress();
                self.times = m.phase_times();
                self.features = m.feature_counts();
                self.criteria = m.criteria().clone();
                self.warnings.extend(m.warnings()[self.warnings.len().min(m.warnings().len())..].iter().cloned());
                let (complex, domain) = m.into_parts();
                let optimize = !stop && !self.surface_only && !self.optimize.stages().is_empty();
                match complex {
                    Some(mut cx) if optimize => {
                        let mut optimizer = Optimizer::new(&self.optimize, Some(&self.criteria))?;
                        if let Some(t) = self.time_left() {
                            optimizer.set_deadline(t);
                        }
                        self.histogram_before = Some(crate::optimize::quality::dihedral_histogram(&cx));
                        // The first stage starts now, so that the stage a progress names has begun.
                        let r = optimizer.step(&mut cx, domain.as_ref(), 1);
                        self.keep_optimizer(&optimizer);
                        self.state = State::Optimize { complex: cx, domain, optimizer };
                        r?;
                    }
                    cx => self.finish(cx, domain, stop)?,
                }
            }
            State::Optimize { complex, domain, optimizer } => {
                self.keep_optimizer(&optimizer);
                if let (true, Some(t)) = (optimizer.stopped_at_deadline(), self.budget.time_limit) {
                    self.warnings.push(crate::optimize::deadline_warning(&self.time_limit_name, t));
                }
                self.finish(Some(complex), domain, stop)?;
            }
            done @ State::Done(_) => self.state = done,
        }
        Ok(())
    }

    /// The last stage: with order 2 (and a complete run), the elevation to second-order
    /// elements on the domain's surface and feature curves; then the run is done.
    fn finish(&mut self, complex: Option<Complex>, domain: Box<dyn Domain>, stop: bool) -> Result<(), PipelineError> {
        if let (2, false, Some(cx)) = (self.order, stop, &complex) {
            let t0 = crate::sys::now_seconds();
            let mesh = Mesh::from_complex(cx);
            let q = crate::elevate::elevate(&mesh, domain.as_ref(), self.feature_graph.as_ref()).map_err(MeshError::Domain)?;
            if let Some(w) = q.warning() {
                self.warnings.push(Warning::new(WarningKind::StraightEdges, w));
            }
            self.elevated = Some((mesh, q));
            self.elevate_s = crate::sys::now_seconds() - t0;
        }
        drop(domain);
        self.state = State::Done(complex);
        Ok(())
    }

    /// The second-order nodes of the elevation stage (order 2, once the run is done).
    pub fn order2(&self) -> Option<&Order2> {
        self.elevated.as_ref().map(|(_, q)| q)
    }

    /// Seconds of the elevation stage (0 without it).
    pub fn elevate_seconds(&self) -> f64 {
        self.elevate_s
    }

    fn keep_optimizer(&mut self, o: &Optimizer) {
        self.stage_stats = o.stats().to_vec();
        self.optimize_s = o.elapsed();
        self.delaunay = o.is_delaunay();
    }

    /// Is the result still a Delaunay (regular) triangulation? Refinement keeps it, and so
    /// does every optimization stage today ([`Optimizer::is_delaunay`]).
    pub fn is_delaunay(&self) -> bool {
        match &self.state {
            State::Optimize { optimizer, .. } => optimizer.is_delaunay(),
            _ => self.delaunay,
        }
    }

    /// Sends the warnings not yet reported to the observer.
    fn report_warnings(&mut self) {
        if let State::Refine(m) = &self.state {
            let known = self.warnings.len();
            self.warnings.extend(m.warnings()[known.min(m.warnings().len())..].iter().cloned());
        }
        while self.reported < self.warnings.len() {
            self.observer.warning(&self.warnings[self.reported]);
            self.reported += 1;
        }
    }

    /// The current state.
    pub fn progress(&self) -> Progress {
        let (stage, optimize) = match &self.state {
            State::Refine(_) => (StageKind::Refine, None),
            State::Optimize { optimizer, .. } => (StageKind::Optimize, Some(optimizer.progress())),
            State::Done(_) => (StageKind::Done, None),
        };
        Progress { stage, refine: self.refine_progress(), optimize, elapsed_s: self.elapsed(), done: stage == StageKind::Done }
    }

    fn refine_progress(&self) -> crate::refine::Progress {
        match &self.state {
            State::Refine(m) => m.progress(),
            _ => self.refine,
        }
    }

    /// Why the run ended early, if it did.
    pub fn stopped(&self) -> Option<&Stop> {
        self.stopped.as_ref()
    }

    /// Is the mesh complete (every stage ran to its end, no budget stop, no abort)?
    pub fn complete(&self) -> bool {
        matches!(self.state, State::Done(_)) && self.stopped.is_none()
    }

    /// The warnings so far, in the order they came (refinement's, then optimization's).
    pub fn warnings(&self) -> Vec<Warning> {
        let mut w = self.warnings.clone();
        if let State::Refine(m) = &self.state {
            w.extend(m.warnings()[self.warnings.len().min(m.warnings().len())..].iter().cloned());
        }
        w
    }

    /// Does a warning of `kind` exist?
    pub fn has_warning(&self, kind: WarningKind) -> bool {
        self.warnings().iter().any(|w| w.kind == kind)
    }

    /// The criteria in use (with defaults filled in).
    pub fn criteria(&self) -> &Criteria {
        match &self.state {
            State::Refine(m) => m.criteria(),
            _ => &self.criteria,
        }
    }

    /// Refinement's phase: [`Phase::Done`] once it ran to its end.
    pub fn refine_phase(&self) -> Phase {
        self.refine_progress().phase
    }

    /// Seconds per refinement phase.
    pub fn phase_times(&self) -> PhaseTimes {
        match &self.state {
            State::Refine(m) => m.phase_times(),
            _ => self.times,
        }
    }

    /// What the protection of sharp features put in the mesh (see
    /// [`Mesher::feature_counts`]).
    pub fn feature_counts(&self) -> FeatureCounts {
        match &self.state {
            State::Refine(m) => m.feature_counts(),
            _ => self.features,
        }
    }

    /// Statistics of the optimization stages started so far.
    pub fn stage_stats(&self) -> &[StageStats] {
        match &self.state {
            State::Optimize { optimizer, .. } => optimizer.stats(),
            _ => &self.stage_stats,
        }
    }

    /// Seconds of optimization so far.
    pub fn optimize_seconds(&self) -> f64 {
        match &self.state {
            State::Optimize { optimizer, .. } => optimizer.elapsed(),
            _ => self.optimize_s,
        }
    }

    /// The dihedral-angle histogram of the mesh when optimization started (`None` without
    /// optimization).
    pub fn histogram_before(&self) -> Option<[u64; 18]> {
        self.histogram_before
    }

    /// The mesh complex (during refinement: once initialized; `None` once taken).
    pub fn complex(&self) -> Option<&Complex> {
        match &self.state {
            State::Refine(m) => m.complex(),
            State::Optimize { complex, .. } => Some(complex),
            State::Done(c) => c.as_ref(),
        }
    }

    /// The current mesh (extracted from the complex: partial during refinement; empty once
    /// taken).
    pub fn mesh(&self) -> Mesh {
        match &self.state {
            State::Refine(m) => m.mesh(),
            _ => self.complex().map(Mesh::from_complex).unwrap_or_default(),
        }
    }

    /// Takes the finished run's complex (for output); later calls return `None`. Before the
    /// end, `None`.
    pub fn take_complex(&mut self) -> Option<Complex> {
        match &mut self.state {
            State::Done(c) => c.take(),
            _ => None,
        }
    }

    /// Extracts the finished run's mesh and frees the complex (so that memory holds the
    /// complex and the output arrays at most); empty before the end or once taken.
    pub fn take_mesh(&mut self) -> Mesh {
        if self.elevated.is_some() {
            // The elevation stage extracted it already (its nodes number after its vertices).
            drop(self.take_complex());
            if let Some((mesh, _)) = &mut self.elevated {
                return std::mem::take(mesh);
            }
        }
        match self.take_complex() {
            Some(c) => Mesh::from_complex(&c),
            None => Mesh::default(),
        }
    }

    /// Is the run in surface-only mode?
    pub fn surface_only(&self) -> bool {
        self.surface_only
    }
}
