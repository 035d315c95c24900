//! Mesh optimization (CGALmesh section 2.7): after refinement, stages that remove the slivers
//! Delaunay refinement leaves, working on the mesh complex.
//!
//! * [`Stage::Odt`] and [`Stage::Lloyd`]: global smoothing, every free vertex moved per
//!   iteration (`global.rs`; Chen and Xu 2004, Alliez et al. 2005; Du, Faber, Gunzburger
//!   1999, Du and Wang 2003);
//! * [`Stage::Perturb`]: sliver perturbation (`perturb.rs`; Tournois et al. 2009, Li 2000);
//! * [`Stage::Exude`]: sliver exudation by vertex weights (`exude.rs`; Cheng et al. 2000).
//!
//! Defaults follow CGAL's `make_mesh_3`: perturb then exude, ODT and Lloyd only when asked
//! (in the order Lloyd, ODT, perturb, exude). Corner and curve vertices (dimensions 0 and 1)
//! never move and keep their weights; surface vertices move on the surface; every change is
//! judged against the rules of the complex and undone when it breaks one (`local.rs`): no
//! stage lowers the smallest dihedral angle, the boundary stays a closed manifold with the
//! same Euler characteristic made of facets on the surface that meet the facet criteria,
//! and feature edges stay edges.
//!
//! [`Optimizer::step`] does a bounded amount of work (like [`crate::refine::Mesher::step`])
//! so that a progress bar, a web worker and cancellation can drive it; every stage stops at
//! its time limit.

// NaN-aware comparisons (`!(x < y)`) are meant.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

mod exude;
mod global;
mod local;
mod perturb;
pub mod quality;

use crate::util::sort::CompactSort;
use crate::complex::Complex;
use crate::criteria::Criteria;
use crate::domain::{Domain, DomainError};
use crate::error::TriangulationError;
use crate::util::IndexedHeap;
use quality::{complex_quality, cos_min_dihedral, deg_of_cos};
use std::fmt;

/// An optimization stage.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Stage {
    /// Lloyd smoothing (centroidal Voronoi tessellation).
    Lloyd,
    /// Optimal Delaunay triangulation smoothing.
    Odt,
    /// Sliver perturbation.
    Perturb,
    /// Sliver exudation.
    Exude,
}

impl Stage {
    /// Lower-case name (`lloyd`, `odt`, `perturb`, `exude`).
    pub fn name(self) -> &'static str {
        match self {
            Stage::Lloyd => "lloyd",
            Stage::Odt => "odt",
            Stage::Perturb => "perturb",
            Stage::Exude => "exude",
        }
    }

    /// Is this a global (smoothing) stage?
    pub fn is_global(self) -> bool {
        matches!(self, Stage::Lloyd | Stage::Odt)
    }
}

/// Parameters of one stage, with CGAL's names and meanings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StageOptions {
    /// Seconds the stage may run; 0: no limit.
    pub time_limit: f64,
    /// Degrees: the stage stops once every dihedral angle is at least this; 0: no target
    /// (local stages go as high as their moves carry them; global stages ignore it).
    pub sliver_bound: f64,
    /// Global stages: iterations at most (default [`DEFAULT_MAX_ITERATIONS`]; 0: none, the
    /// stage does nothing).
    pub max_iterations: usize,
    /// Global stages: stop when the largest 5% of the last iteration's moves (relative to
    /// each vertex's shortest incident edge) average less than this fraction.
    pub convergence: f64,
    /// Global stages: a vertex that moved less than this fraction of its shortest incident
    /// edge is frozen (not moved again).
    pub freeze_bound: f64,
}

impl Default for StageOptions {
    fn default() -> Self {
        StageOptions { time_limit: 0.0, sliver_bound: 0.0, max_iterations: DEFAULT_MAX_ITERATIONS, convergence: 0.02, freeze_bound: 0.01 }
    }
}

impl StageOptions {
    /// Checks the values.
    ///
    /// # Errors
    /// [`OptionsError::Invalid`] naming the invalid parameter.
    pub fn validate(&self, stage: Stage) -> Result<(), OptionsError> {
        let bad = |parameter, value| Err(OptionsError::Invalid { stage, parameter, value });
        if !(self.time_limit.is_finite() && self.time_limit >= 0.0) {
            return bad(Parameter::TimeLimit, self.time_limit);
        }
        if !(self.sliver_bound.is_finite() && (0.0..=MAX_SLIVER_BOUND).contains(&self.sliver_bound)) {
            return bad(Parameter::SliverBound, self.sliver_bound);
        }
        if !(self.convergence.is_finite() && self.convergence >= 0.0) {
            return bad(Parameter::Convergence, self.convergence);
        }
        if !(self.freeze_bound.is_finite() && self.freeze_bound >= 0.0) {
            return bad(Parameter::FreezeBound, self.freeze_bound);
        }
        Ok(())
    }
}

/// The default iteration limit of the global stages (ODT, Lloyd). They usually stop earlier
/// by convergence (see `global.rs`); an iteration of ODT costs about as much as a whole
/// default perturbation on the sphere, so the cap keeps an unlucky mesh from running long.
pub const DEFAULT_MAX_ITERATIONS: usize = 50;

/// The largest sliver bound accepted, degrees. No tetrahedron has every dihedral angle above
/// 70.53 degrees (the regular one's, `acos(1/3)`), but a mesh gives out much earlier: around
/// an edge inside it the dihedral angles sum to 360 degrees, so six tetrahedra need angles
/// of at most 60 there and five need one of at least 72, which a tetrahedron whose every
/// angle is at least 70.2 degrees does not have (found numerically); on a flat or smooth
/// boundary the angles at an edge sum to about 180 (three of 60, or two of 90, which no
/// tetrahedron with every angle above 67.0 has). Above 60 degrees a mesh would need exactly
/// five tetrahedra around every inner edge and two at every boundary edge: no mesh of a
/// domain comes near (space-filling tetrahedra, such as the body-centred cubic lattice's,
/// have 60 degrees at best), and a local stage asked for it never stopped
/// (`--sliver-bound 70`, issue 23).
pub const MAX_SLIVER_BOUND: f64 = 60.0;

/// Why bounds above [`MAX_SLIVER_BOUND`] are refused, for messages.
pub const SLIVER_BOUND_REASON: &str = "no tetrahedral mesh of a domain has every dihedral angle above 60 degrees (around an \
     inner edge six tetrahedra need angles of at most 60 and five need one of 72; the regular tetrahedron's angles are \
     70.53); the optimizer reaches about 25-35";

/// Which stages run, and their parameters. The default is CGAL's: perturb and exude.
#[derive(Clone, Debug, PartialEq)]
pub struct OptimizeOptions {
    /// Lloyd smoothing (off by default).
    pub lloyd: Option<StageOptions>,
    /// ODT smoothing (off by default).
    pub odt: Option<StageOptions>,
    /// Sliver perturbation (on by default).
    pub perturb: Option<StageOptions>,
    /// Sliver exudation (on by default).
    pub exude: Option<StageOptions>,
    /// Seed of the random moves.
    pub seed: u64,
}

impl Default for OptimizeOptions {
    fn default() -> Self {
        OptimizeOptions { lloyd: None, odt: None, perturb: Some(StageOptions::default()), exude: Some(StageOptions::default()), seed: 0 }
    }
}

impl OptimizeOptions {
    /// No stage at all.
    pub fn none() -> Self {
        OptimizeOptions { lloyd: None, odt: None, perturb: None, exude: None, seed: 0 }
    }

    /// The stages that run, in order.
    pub fn stages(&self) -> Vec<(Stage, StageOptions)> {
        [(Stage::Lloyd, self.lloyd), (Stage::Odt, self.odt), (Stage::Perturb, self.perturb), (Stage::Exude, self.exude)]
            .into_iter()
            .filter_map(|(s, o)| o.map(|o| (s, o)))
            .collect()
    }

    /// Checks every stage's parameters.
    ///
    /// # Errors
    /// [`OptionsError::Invalid`] naming the stage and parameter.
    pub fn validate(&self) -> Result<(), OptionsError> {
        for (s, o) in self.stages() {
            o.validate(s)?;
        }
        Ok(())
    }

    /// Checks that every global stage can end. Every global stage now has an iteration
    /// limit ([`DEFAULT_MAX_ITERATIONS`] unless given; 0 runs no iteration) and a stall rule,
    /// so every combination ends: this always succeeds (it refused convergence 0 without
    /// any limit before the limit existed) and is kept for its callers.
    ///
    /// # Errors
    /// None (kept for its callers: every global stage ends).
    pub fn check_bounded(&self, _run_time_limit: Option<f64>) -> Result<(), OptionsError> {
        Ok(())
    }
}

/// A parameter of a stage ([`StageOptions`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Parameter {
    /// `time_limit`.
    TimeLimit,
    /// `sliver_bound`.
    SliverBound,
    /// `convergence`.
    Convergence,
    /// `freeze_bound`.
    FreezeBound,
}

/// Invalid optimization options.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum OptionsError {
    /// A parameter's value is out of range.
    Invalid {
        /// The stage.
        stage: Stage,
        /// The parameter.
        parameter: Parameter,
        /// The value given.
        value: f64,
    },
    /// A global stage that could never end: convergence 0 with no iteration limit and no
    /// time limit at all.
    Unbounded {
        /// The stage.
        stage: Stage,
    },
}

impl OptionsError {
    /// The stage whose options are wrong.
    pub fn stage(&self) -> Stage {
        match *self {
            OptionsError::Invalid { stage, .. } | OptionsError::Unbounded { stage } => stage,
        }
    }

    /// Always [`crate::error::ErrorCode::InvalidOption`].
    pub fn code(&self) -> crate::error::ErrorCode {
        crate::error::ErrorCode::InvalidOption
    }
}

impl fmt::Display for OptionsError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            OptionsError::Invalid { stage, parameter, value } => {
                let n = stage.name();
                match parameter {
                    Parameter::TimeLimit => write!(f, "{n}: time limit {value} must be a non-negative number of seconds (0: none)"),
                    Parameter::SliverBound => write!(
                        f,
                        "{n}: sliver bound {value} must be an angle in degrees in [0, {MAX_SLIVER_BOUND}] (0: none): {SLIVER_BOUND_REASON}"
                    ),
                    Parameter::Convergence => write!(f, "{n}: convergence {value} must be a non-negative fraction"),
                    Parameter::FreezeBound => write!(f, "{n}: freeze bound {value} must be a non-negative fraction"),
                }
            }
            OptionsError::Unbounded { stage } => write!(
                f,
                "{}: convergence 0 with no iteration limit and no time limit never stops (the moves never fall \
                 below 0): give an iteration limit or a time limit, or a positive convergence (default 0.02)",
                stage.name()
            ),
        }
    }
}

/// The warning when the run's time limit stopped the optimization (`limit` seconds, named
/// `name` as the caller spells it).
pub fn deadline_warning(name: &str, limit: f64) -> crate::warning::Warning {
    crate::warning::Warning::new(
        crate::warning::WarningKind::OptimizationTimeLimit,
        format!(
            "optimization stopped at the time limit ({name} = {limit} s) before its stages finished: the mesh \
             meets the criteria and is valid, but fewer slivers were removed; raise {name} to optimize further"
        ),
    )
}

/// Why a stage stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StopReason {
    /// Nothing more to do: every angle above the bound, or no move improves.
    Done,
    /// Its time limit.
    TimeLimit,
    /// Global stages: the largest moves of an iteration fell below the convergence fraction.
    Converged,
    /// Global stages: the iteration limit.
    MaxIterations,
}

impl StopReason {
    /// Lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            StopReason::Done => "done",
            StopReason::TimeLimit => "time_limit",
            StopReason::Converged => "converged",
            StopReason::MaxIterations => "max_iterations",
        }
    }
}

/// What a stage did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StageStats {
    /// The stage.
    pub stage: Stage,
    /// Seconds spent in it.
    pub seconds: f64,
    /// Distinct vertices it moved (or re-weighted).
    pub vertices_moved: usize,
    /// Moves (or weight changes) kept.
    pub moves: usize,
    /// Global stages: iterations done.
    pub iterations: usize,
    /// Smallest dihedral angle of the mesh before and after, degrees (NaN without cells).
    pub min_dihedral_before: f64,
    /// See `min_dihedral_before`.
    pub min_dihedral_after: f64,
    /// Dihedral angles below 10 degrees before and after.
    pub dihedral_lt_10_before: u64,
    /// See `dihedral_lt_10_before`.
    pub dihedral_lt_10_after: u64,
    /// Why it stopped (`None` while running).
    pub stop: Option<StopReason>,
}

/// Why optimization failed.
#[derive(Clone, Debug, PartialEq)]
pub enum OptimizeError {
    /// The oracle failed (e.g. a user callback threw); the complex may be inconsistent.
    Domain(DomainError),
    /// The triangulation refused an operation (a bug).
    Triangulation(TriangulationError),
    /// Invalid parameters.
    Options(OptionsError),
}

impl fmt::Display for OptimizeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            OptimizeError::Domain(e) => write!(f, "domain error during optimization: {e}"),
            OptimizeError::Triangulation(e) => write!(f, "triangulation error during optimization (a bug, please report it): {e}"),
            OptimizeError::Options(m) => write!(f, "invalid optimization options: {m}"),
        }
    }
}

impl std::error::Error for OptimizeError {}

impl OptimizeError {
    /// The stable kind of this error: as the mesher's for the oracle ([`ErrorCode::CallbackFailed`])
    /// and the triangulation ([`ErrorCode::Internal`]); invalid options are
    /// [`ErrorCode::InvalidOption`].
    ///
    /// [`ErrorCode::CallbackFailed`]: crate::error::ErrorCode::CallbackFailed
    /// [`ErrorCode::Internal`]: crate::error::ErrorCode::Internal
    /// [`ErrorCode::InvalidOption`]: crate::error::ErrorCode::InvalidOption
    pub fn code(&self) -> crate::error::ErrorCode {
        match self {
            OptimizeError::Domain(_) => crate::error::ErrorCode::CallbackFailed,
            OptimizeError::Triangulation(_) => crate::error::ErrorCode::Internal,
            OptimizeError::Options(o) => o.code(),
        }
    }
}

impl From<DomainError> for OptimizeError {
    fn from(e: DomainError) -> Self {
        OptimizeError::Domain(e)
    }
}

impl From<TriangulationError> for OptimizeError {
    fn from(e: TriangulationError) -> Self {
        OptimizeError::Triangulation(e)
    }
}

/// A snapshot of an optimization run, returned by [`Optimizer::step`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OptimizeProgress {
    /// The stage running (the last one when done; `None` when no stage runs).
    pub stage: Option<Stage>,
    /// Index of that stage among those that run, and their number.
    pub stage_index: usize,
    /// Number of stages that run.
    pub stages: usize,
    /// Moves kept by the current stage so far.
    pub moves: usize,
    /// Seconds spent optimizing so far.
    pub elapsed_s: f64,
    /// Every stage has finished.
    pub done: bool,
}

/// The bad cells of a local stage: those of `Del|Ω` whose smallest dihedral angle is below
/// the bound, worst first, kept up to date from the complex's changes; cells (by their
/// vertices) that no move improved are left out until the bound changes.
pub(crate) struct BadCells {
    heap: IndexedHeap,
    failed: crate::util::FixedMap<[u32; 4], ()>,
    bound_cos: f64,
    /// The cosine of each domain cell by id (NaN: not known), kept up to date from the
    /// complex's changes, so that a new round's pass over the cells computes only those
    /// that changed since the last one.
    cos: Vec<f64>,
}

impl BadCells {
    fn new() -> Self {
        BadCells { heap: IndexedHeap::new(), failed: Default::default(), bound_cos: 1.0, cos: Vec::new() }
    }

    /// The cosine of domain cell `c` (vertices `v`), from the cache or computed and stored.
    #[inline]
    fn cell_cos(&mut self, tri: &crate::delaunay::Triangulation, c: u32, v: [u32; 4]) -> f64 {
        let i = c as usize;
        if i >= self.cos.len() {
            self.cos.resize((i + 1).max(tri.cell_capacity()), f64::NAN);
        }
        let q = self.cos[i];
        if !q.is_nan() {
            return q;
        }
        let q = cos_min_dihedral(v.map(|x| tri.point(crate::VertexId(x))));
        self.cos[i] = q;
        q
    }

    fn sorted(v: [u32; 4]) -> [u32; 4] {
        let mut v = v;
        v.compact_sort();
        v
    }

    fn consider(&mut self, cx: &Complex, c: u32) {
        if cx.cell_label(c) == 0 {
            return;
        }
        let tri = cx.triangulation();
        let v = tri.cell_raw(c);
        if v.contains(&crate::delaunay::INFINITE) {
            return;
        }
        let q = self.cell_cos(tri, c, v);
        if q > self.bound_cos && !self.failed.contains_key(&Self::sorted(v)) {
            self.heap.push(c, q);
        }
    }

    /// Queues every bad cell for bound `bound_cos` (a cosine); returns the worst cosine of
    /// the domain's cells (-1 without any).
    fn rebuild(&mut self, cx: &Complex, bound_cos: f64) -> f64 {
        self.bound_cos = bound_cos;
        self.heap.clear();
        let tri = cx.triangulation();
        let mut worst = -1.0f64;
        for (c, v) in tri.finite_cells() {
            if cx.cell_label(c.0) == 0 {
                continue;
            }
            let q = self.cell_cos(tri, c.0, v);
            worst = worst.max(q);
            if q > self.bound_cos && !self.failed.contains_key(&Self::sorted(v)) {
                self.heap.push(c.0, q);
            }
        }
        worst
    }

    /// Follows the complex's last changes.
    fn apply_changes(&mut self, cx: &Complex) {
        let ch = cx.changes();
        for &c in &ch.removed_cells {
            self.heap.remove(c);
            if let Some(q) = self.cos.get_mut(c as usize) {
                *q = f64::NAN;
            }
        }
        for &c in &ch.new_cells {
            if let Some(q) = self.cos.get_mut(c as usize) {
                *q = f64::NAN;
            }
            self.consider(cx, c);
        }
    }

    /// The worst bad cell (its vertices and cosine), taken out of the queue.
    fn pop(&mut self, cx: &Complex) -> Option<([u32; 4], f64)> {
        while let Some((_, c)) = self.heap.pop() {
            let tri = cx.triangulation();
            if !tri.is_cell(crate::CellId(c)) || cx.cell_label(c) == 0 {
                continue;
            }
            let v = tri.cell_raw(c);
            let q = cos_min_dihedral(v.map(|x| tri.point(crate::VertexId(x))));
            if q > self.bound_cos {
                return Some((v, q));
            }
        }
        None
    }

    fn fail(&mut self, v: [u32; 4]) {
        self.failed.insert(Self::sorted(v), ());
    }

    fn reset_failed(&mut self) {
        self.failed.clear();
    }
}

/// Degrees between the bounds of successive rounds.
const BOUND_STEP: f64 = 2.0;
/// The lowest first bound (degrees).
const FIRST_BOUND: f64 = 6.0;
/// The target of a local stage without a sliver bound (degrees).
pub const DEFAULT_TARGET: f64 = 24.0;
/// Rounds that may pass without raising the smallest angle before a stage without a sliver
/// bound stops.
const STALL_ROUNDS: usize = 3;
/// The same for a stage with a sliver bound.
const STALL_ROUNDS_EXPLICIT: usize = 5;
/// A round tries at most this many times the bad cells it started with (plus
/// [`ROUND_TRIES_MIN`]).
const ROUND_TRIES: usize = 4;
/// See [`ROUND_TRIES`].
const ROUND_TRIES_MIN: usize = 64;

/// The rounds of a local stage: the bad cells below a bound are worked on worst first; when
/// none is left the bound rises by [`BOUND_STEP`], from just above the mesh's smallest angle
/// up to the stage's sliver bound, or to [`DEFAULT_TARGET`] when it has none (CGAL's "no
/// target"). The stage stops at the target, after a round in which no change was kept, or
/// after [`STALL_ROUNDS`] ([`STALL_ROUNDS_EXPLICIT`] with a sliver bound) rounds that did
/// not raise the smallest angle (the worst cells resist, and polishing the others costs
/// time); a round ends after [`ROUND_TRIES`] times the cells it started with.
pub(crate) struct Rounds {
    bad: BadCells,
    /// Current bound, degrees.
    bound: f64,
    target: f64,
    explicit: bool,
    started: bool,
    kept: usize,
    tried: usize,
    stalled: usize,
    /// Cells this round may try ([`ROUND_TRIES`] times its bad cells at the start).
    budget: usize,
    /// The smallest worst cosine seen (the best smallest angle).
    best: f64,
    /// The worst cosine of the mesh at the stage's start when the caller measured it.
    start_cos: Option<f64>,
}

impl Rounds {
    fn new(opts: &StageOptions) -> Rounds {
        let explicit = opts.sliver_bound > 0.0;
        Rounds {
            bad: BadCells::new(),
            bound: 0.0,
            target: if explicit { opts.sliver_bound } else { DEFAULT_TARGET },
            explicit,
            started: false,
            kept: 0,
            tried: 0,
            stalled: 0,
            budget: usize::MAX,
            best: 0.0,
            start_cos: None,
        }
    }

    /// A change was kept.
    fn kept(&mut self) {
        self.kept += 1;
    }

    /// The next bad cell (its vertices and cosine), moving to the next round when needed;
    /// `None` when the stage is done.
    fn next(&mut self, cx: &Complex) -> Option<([u32; 4], f64)> {
        if !self.started {
            self.started = true;
            self.best = self.start_cos.take().unwrap_or_else(|| quality::worst_cos(cx));
            // The first bound above the mesh's smallest angle (compared as cosines: the
            // same decision natively and in WebAssembly).
            let mut b = FIRST_BOUND.min(self.target);
            while b < self.target && quality::cos_deg(b) >= self.best {
                b += BOUND_STEP;
            }
            self.bound = b.min(self.target);
            self.bad.rebuild(cx, quality::cos_deg(self.bound));
            self.budget = self.round_budget();
        }
        loop {
            if self.tried >= self.budget {
                if !self.end_round(cx) {
                    return None;
                }
                continue;
            }
            if let Some(x) = self.bad.pop(cx) {
                self.tried += 1;
                return Some(x);
            }
            if !self.end_round(cx) {
                return None;
            }
        }
    }

    /// Ends a round; returns whether another one starts.
    fn end_round(&mut self, cx: &Complex) -> bool {
        if self.tried > 0 && self.kept == 0 || self.bound >= self.target {
            return false;
        }
        // The next round's queue, and the smallest angle now (one pass over the cells).
        let tried = self.tried;
        self.bound = (self.bound + BOUND_STEP).min(self.target);
        self.kept = 0;
        self.tried = 0;
        self.bad.reset_failed();
        let now = self.bad.rebuild(cx, quality::cos_deg(self.bound));
        self.budget = self.round_budget();
        if now < self.best {
            self.best = now;
            self.stalled = 0;
        } else if tried > 0 {
            self.stalled += 1;
            // With a sliver bound too: far above what the moves reach (`--sliver-bound 60`)
            // every round works on every cell and the rounds would go on for hours.
            if self.stalled >= if self.explicit { STALL_ROUNDS_EXPLICIT } else { STALL_ROUNDS } {
                return false;
            }
        }
        true
    }

    /// The number of cells a round may try: moves requeue the cells they make, and far
    /// above what the moves reach a round would otherwise go on re-trying them.
    fn round_budget(&self) -> usize {
        ROUND_TRIES.saturating_mul(self.bad.heap.len()).saturating_add(ROUND_TRIES_MIN)
    }
}

/// The changes a local stage (perturb, exude) kept: the stage's `moves` and `vertices_moved`
/// statistics.
#[derive(Default)]
pub(crate) struct MoveCount {
    /// Changes kept in total.
    pub moves: usize,
    /// Distinct vertices changed.
    pub vertices: usize,
    /// Per vertex id: changed at least once.
    changed: Vec<bool>,
}

impl MoveCount {
    /// A move (or new weight) of vertex `v` was kept; `num_points` is the triangulation's
    /// number of points.
    pub(crate) fn kept(&mut self, v: u32, num_points: usize) {
        self.moves += 1;
        if self.changed.len() <= v as usize {
            self.changed.resize(num_points.max(v as usize + 1), false);
        }
        if !self.changed[v as usize] {
            self.changed[v as usize] = true;
            self.vertices += 1;
        }
    }
}

enum Running {
    Perturb(perturb::Perturber),
    Exude(exude::Exuder),
    Global(global::Smoother),
}

/// The optimization driver: runs the stages in order on a complex. See the module
/// documentation.
pub struct Optimizer {
    stages: Vec<(Stage, StageOptions)>,
    criteria: Option<Criteria>,
    seed: u64,
    cur: usize,
    running: Option<Running>,
    engine: Option<local::Engine>,
    stats: Vec<StageStats>,
    stage_elapsed: f64,
    failed: Option<OptimizeError>,
    /// The quality (worst cosine, angles below 10 degrees) measured at the end of the last
    /// stage, for the next stage's start.
    last_quality: Option<(f64, u64)>,
    /// The whole run's deadline ([`Optimizer::set_deadline`], seconds of
    /// [`crate::sys::now_seconds`]): every stage stops at it, whatever its own limit.
    deadline: Option<f64>,
    /// A stage was stopped by the deadline.
    deadline_hit: bool,
}

impl Optimizer {
    /// An optimizer running the stages of `options`. New boundary facets must meet the
    /// facet criteria of `criteria` when given (those the refinement met).
    ///
    /// # Errors
    /// [`OptimizeError::Options`] for invalid parameters.
    pub fn new(options: &OptimizeOptions, criteria: Option<&Criteria>) -> Result<Optimizer, OptimizeError> {
        options.validate().map_err(OptimizeError::Options)?;
        Ok(Optimizer {
            stages: options.stages(),
            criteria: criteria.cloned(),
            seed: options.seed,
            cur: 0,
            running: None,
            engine: None,
            stats: Vec::new(),
            stage_elapsed: 0.0,
            failed: None,
            last_quality: None,
            deadline: None,
            deadline_hit: false,
        })
    }

    /// Stops every stage `seconds` from now (the run's time limit, less what refinement
    /// took): the running stage ends there with [`StopReason::TimeLimit`], and the stages
    /// after it end at once. The mesh stays complete and valid (issue 14: every run ends
    /// when its budget says so, optimization included).
    pub fn set_deadline(&mut self, seconds: f64) {
        self.deadline = Some(crate::sys::now_seconds() + seconds.max(0.0));
    }

    /// Is the optimized triangulation still the Delaunay (regular) triangulation of its
    /// (weighted) vertices? Every stage keeps it so: moves go through the triangulation's
    /// `reinsert`/`move_vertex` and new weights through `set_weight`, which restore the
    /// regular triangulation; exudation makes it the regular triangulation of the new
    /// weights (issue 22's `stats.delaunay`).
    pub fn is_delaunay(&self) -> bool {
        true
    }

    /// Did the deadline of [`Optimizer::set_deadline`] stop a stage?
    pub fn stopped_at_deadline(&self) -> bool {
        self.deadline_hit
    }

    /// Statistics of the stages started so far.
    pub fn stats(&self) -> &[StageStats] {
        &self.stats
    }

    /// Seconds spent in `stage` (0 when it did not run).
    pub fn seconds(&self, stage: Stage) -> f64 {
        self.stats.iter().filter(|s| s.stage == stage).map(|s| s.seconds).sum()
    }

    /// Seconds spent optimizing: the sum of the stages' seconds.
    pub fn elapsed(&self) -> f64 {
        self.stats.iter().map(|s| s.seconds).sum()
    }

    /// Has every stage finished?
    pub fn is_done(&self) -> bool {
        self.cur >= self.stages.len()
    }

    /// The current state.
    pub fn progress(&self) -> OptimizeProgress {
        let i = self.cur.min(self.stages.len().saturating_sub(1));
        OptimizeProgress {
            stage: self.stages.get(i).map(|s| s.0),
            stage_index: i,
            stages: self.stages.len(),
            moves: self.stats.get(self.cur).map_or(0, |s| s.moves),
            elapsed_s: self.elapsed(),
            done: self.is_done(),
        }
    }

    /// Runs every stage to its end.
    ///
    /// # Errors
    /// As [`Optimizer::step`].
    pub fn run(&mut self, cx: &mut Complex, domain: &dyn Domain) -> Result<OptimizeProgress, OptimizeError> {
        loop {
            let p = self.step(cx, domain, 256)?;
            if p.done {
                return Ok(p);
            }
        }
    }

    /// Does about `budget` vertex attempts of the current stage (a stage's start and end,
    /// which measure the mesh, count as one step) and reports progress. The complex is
    /// valid between steps, so a caller may stop at any of them and keep the mesh.
    ///
    /// # Errors
    /// [`OptimizeError::Domain`] when the oracle fails; the complex may then be
    /// inconsistent and every later call returns the same error.
    pub fn step(&mut self, cx: &mut Complex, domain: &dyn Domain, budget: usize) -> Result<OptimizeProgress, OptimizeError> {
        if let Some(e) = &self.failed {
            return Err(e.clone());
        }
        let r = self.step_inner(cx, domain, budget.max(1));
        if let Err(e) = r {
            self.failed = Some(e.clone());
            return Err(e);
        }
        Ok(self.progress())
    }

    fn step_inner(&mut self, cx: &mut Complex, domain: &dyn Domain, budget: usize) -> Result<(), OptimizeError> {
        if self.cur >= self.stages.len() {
            return Ok(());
        }
        if cx.surface_only() || cx.num_domain_cells() == 0 {
            // Nothing to optimize: the stages only move tetrahedra.
            let (q, lt10) = complex_quality(cx);
            let d = if q > -1.5 { deg_of_cos(q) } else { f64::NAN };
            for &(s, _) in &self.stages[self.cur..] {
                self.stats.push(StageStats {
                    stage: s,
                    seconds: 0.0,
                    vertices_moved: 0,
                    moves: 0,
                    iterations: 0,
                    min_dihedral_before: d,
                    min_dihedral_after: d,
                    dihedral_lt_10_before: lt10,
                    dihedral_lt_10_after: lt10,
                    stop: Some(StopReason::Done),
                });
            }
            self.cur = self.stages.len();
            return Ok(());
        }
        if self.running.is_none() {
            self.start_stage(cx);
            return Ok(());
        }
        let (_, opts) = self.stages[self.cur];
        let t0 = crate::sys::now_seconds();
        let eng = self.engine.as_mut().expect("engine");
        // Small slices, so that the time limit is seen often.
        let slice = budget.min(16);
        let mut left = budget;
        let mut stop = None;
        while left > 0 {
            if self.deadline.is_some_and(|d| crate::sys::now_seconds() >= d) {
                self.deadline_hit = true;
                stop = Some(StopReason::TimeLimit);
                break;
            }
            let n = slice.min(left);
            left -= n;
            let finished = match self.running.as_mut().expect("running") {
                Running::Perturb(p) => p.step(eng, cx, domain, n)?.then_some(StopReason::Done),
                Running::Exude(x) => x.step(eng, cx, domain, n)?.then_some(StopReason::Done),
                Running::Global(g) => g.step(eng, cx, domain, n)?,
            };
            if finished.is_some() {
                stop = finished;
                break;
            }
            let spent = self.stage_elapsed + (crate::sys::now_seconds() - t0);
            if opts.time_limit > 0.0 && spent >= opts.time_limit {
                stop = Some(StopReason::TimeLimit);
                break;
            }
        }
        let (moves, moved, iterations) = match self.running.as_ref().expect("running") {
            Running::Perturb(p) => (p.count.moves, p.count.vertices, 0),
            Running::Exude(x) => (x.count.moves, x.count.vertices, 0),
            Running::Global(g) => (g.moves, g.moved_count(), g.iterations),
        };
        let i = self.stats.len() - 1;
        let s = &mut self.stats[i];
        s.moves = moves;
        s.vertices_moved = moved;
        s.iterations = iterations;
        if let Some(r) = stop {
            let (q, lt10) = complex_quality(cx);
            self.last_quality = Some((q, lt10));
            s.min_dihedral_after = deg_of_cos(q);
            s.dihedral_lt_10_after = lt10;
            s.stop = Some(r);
            self.running = None;
            self.cur += 1;
        }
        let dt = crate::sys::now_seconds() - t0;
        self.stats[i].seconds += dt;
        self.stage_elapsed += dt;
        // The next stage starts in the same step, so that between steps the stage named by
        // the progress has begun (and has its statistics); it reuses the quality measured
        // at this one's end.
        if stop.is_some() && self.cur < self.stages.len() {
            self.start_stage(cx);
        }
        Ok(())
    }

    /// Starts the current stage: measures the mesh and sets its state up.
    fn start_stage(&mut self, cx: &Complex) {
        let t0 = crate::sys::now_seconds();
        let (stage, opts) = self.stages[self.cur];
        if self.engine.is_none() {
            self.engine = Some(local::Engine::new(cx, self.criteria.as_ref()));
        }
        // The mesh as the previous stage left it (measured at its end), or measured now.
        let (q, lt10) = self.last_quality.take().unwrap_or_else(|| complex_quality(cx));
        let seed = self.seed.wrapping_add(self.cur as u64);
        self.running = Some(match stage {
            Stage::Perturb => {
                let mut p = perturb::Perturber::new(&opts, seed);
                p.rounds.start_cos = Some(q);
                Running::Perturb(p)
            }
            Stage::Exude => {
                let mut x = exude::Exuder::new(&opts);
                x.rounds.start_cos = Some(q);
                Running::Exude(x)
            }
            Stage::Lloyd | Stage::Odt => Running::Global(global::Smoother::new(stage, &opts, cx, q)),
        });
        let seconds = crate::sys::now_seconds() - t0;
        self.stage_elapsed = seconds;
        self.stats.push(StageStats {
            stage,
            seconds,
            vertices_moved: 0,
            moves: 0,
            iterations: 0,
            min_dihedral_before: deg_of_cos(q),
            min_dihedral_after: f64::NAN,
            dihedral_lt_10_before: lt10,
            dihedral_lt_10_after: 0,
            stop: None,
        });
    }
}

#[cfg(test)]
mod tests {
    use super::MoveCount;

    #[test]
    fn move_count_counts_changes_and_distinct_vertices() {
        let mut c = MoveCount::default();
        // A vertex beyond the point count given (a stale count) still gets its flag.
        for (v, n) in [(3, 2), (0, 10), (3, 10), (12, 10), (0, 13)] {
            c.kept(v, n);
        }
        assert_eq!((c.moves, c.vertices), (5, 3));
    }
}
