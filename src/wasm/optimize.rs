//! The optimization stages in the binding: `options.optimize` read from JavaScript, and the
//! stages that run after refinement (CGAL's default: perturb, then exude), stepped by the
//! same `step()` calls. No algorithm lives here.

use super::errors::JsFailure;
use super::{check_keys, get, set};
use crate::complex::Complex;
use crate::criteria::Criteria;
use crate::domain::Domain;
use crate::mesh::Mesh;
use crate::optimize::{OptimizeError, OptimizeOptions, Optimizer, StageOptions, StageStats};
use crate::refine::MeshError;
use js_sys::{Object, Reflect};
use wasm_bindgen::prelude::*;

/// Milliseconds of optimization per `step()` call (the stages' work per vertex varies too
/// much for a count to make a good budget).
const SLICE_MS: f64 = 25.0;

const STAGE_KEYS: [&str; 4] = ["lloyd", "odt", "perturb", "exude"];
const PARAM_KEYS: [&str; 5] = ["timeLimit", "sliverBound", "maxIterations", "convergence", "freezeBound"];

/// `options.optimize`: `{ odt, lloyd, perturb, exude }`, each `true`, `false` or an object
/// `{ timeLimit, sliverBound, maxIterations, convergence, freezeBound }` (CGAL's parameters,
/// seconds and degrees; 0 is "none" for the limits). A stage not given keeps its default
/// (perturb and exude on, ODT and Lloyd off).
pub(super) fn options(o: &JsValue, seed: u64, time_limit: Option<f64>) -> Result<OptimizeOptions, JsFailure> {
    let opts = parse_options(o, seed)?;
    // A stage that could never end (convergence 0, no limit at all) is refused.
    if let Err(m) = opts.check_bounded(time_limit) {
        let stage = m.split(':').next().unwrap_or("odt");
        return Err(JsFailure::option(format!(
            "optimize.{stage}: convergence 0 with no maxIterations, no optimize.{stage}.timeLimit and no timeLimit never \
             stops (the moves never fall below 0): give one of them, or a positive convergence (default 0.02)"
        )));
    }
    Ok(opts)
}

fn parse_options(o: &JsValue, seed: u64) -> Result<OptimizeOptions, JsFailure> {
    let mut opts = OptimizeOptions { seed, ..Default::default() };
    let v = get(o, "optimize");
    if v.is_undefined() || v.is_null() {
        return Ok(opts);
    }
    check_keys(&v, "optimize", &STAGE_KEYS)?;
    for name in STAGE_KEYS {
        let s = get(&v, name);
        if s.is_undefined() {
            continue;
        }
        let stage = if let Some(b) = s.as_bool() {
            b.then(StageOptions::default)
        } else if s.is_object() {
            check_keys(&s, &format!("optimize.{name}"), &PARAM_KEYS)?;
            let mut p = StageOptions::default();
            for key in PARAM_KEYS {
                let x = get(&s, key);
                if x.is_undefined() {
                    continue;
                }
                let Some(n) = x.as_f64() else {
                    return Err(JsFailure::option(format!("optimize.{name}.{key} must be a number, got {}", super::shown(&x))));
                };
                match key {
                    "timeLimit" => p.time_limit = n,
                    "sliverBound" => p.sliver_bound = n,
                    "maxIterations" => {
                        if !(n.is_finite() && n >= 0.0 && n.fract() == 0.0) {
                            return Err(JsFailure::option(format!(
                                "optimize.{name}.maxIterations must be a non-negative integer (default 50; 0: no iteration), got {n}"
                            )));
                        }
                        p.max_iterations = n as usize;
                    }
                    "convergence" => p.convergence = n,
                    _ => p.freeze_bound = n,
                }
            }
            Some(p)
        } else {
            return Err(JsFailure::option(format!(
                "optimize.{name} must be true, false or an object {{ timeLimit, sliverBound, maxIterations, convergence, freezeBound }}"
            )));
        };
        match name {
            "lloyd" => opts.lloyd = stage,
            "odt" => opts.odt = stage,
            "perturb" => opts.perturb = stage,
            _ => opts.exude = stage,
        }
    }
    opts.validate().map_err(|m| JsFailure::option(format!("optimize.{}", camel(&m))))?;
    Ok(opts)
}

/// Messages from the core name parameters in words; the API's are camelCase.
fn camel(m: &str) -> String {
    m.replace("time limit", "timeLimit").replace("sliver bound", "sliverBound").replace("freeze bound", "freezeBound")
}

/// The optimization stages of a run: their options before refinement ends, then the
/// complex, its domain and the optimizer while they run; their statistics after (the
/// complex and the domain are freed when the last stage ends, as `Mesher::into_mesh` frees
/// them after refinement).
pub(super) struct Stages {
    options: OptimizeOptions,
    run: Option<(Complex, Box<dyn Domain>, Optimizer)>,
    stats: Vec<StageStats>,
    elapsed: f64,
    /// The dihedral histogram when refinement finished.
    before: Option<[u64; 18]>,
    /// The run's `timeLimit` stopped a stage.
    pub cut_short: bool,
}

impl Stages {
    pub fn new(options: OptimizeOptions) -> Stages {
        Stages { options, run: None, stats: Vec::new(), elapsed: 0.0, before: None, cut_short: false }
    }

    /// Do stages follow the refinement of this run?
    pub fn wanted(&self, surface_only: bool) -> bool {
        !surface_only && !self.options.stages().is_empty()
    }

    /// Are the stages running (refinement is over, the last stage is not)?
    pub fn running(&self) -> bool {
        self.run.is_some()
    }

    /// Takes over the finished refinement's complex and domain and starts the first stage
    /// (so that the stage a progress event names has begun).
    ///
    /// # Errors
    /// As [`Stages::step`].
    /// `time_left`: what the run's `timeLimit` leaves, seconds (the stages stop there).
    pub fn start(&mut self, complex: Complex, domain: Box<dyn Domain>, criteria: &Criteria, time_left: Option<f64>) -> Result<(), MeshError> {
        let mut cx = complex;
        self.before = Some(crate::optimize::quality::dihedral_histogram(&cx));
        let mut o = Optimizer::new(&self.options, Some(criteria)).map_err(mesh_error)?;
        if let Some(t) = time_left {
            o.set_deadline(t);
        }
        o.step(&mut cx, domain.as_ref(), 1).map_err(mesh_error)?;
        self.keep(&o);
        self.run = Some((cx, domain, o));
        Ok(())
    }

    fn keep(&mut self, o: &Optimizer) {
        self.stats = o.stats().to_vec();
        self.elapsed = o.elapsed();
        self.cut_short |= o.stopped_at_deadline();
    }

    /// About [`SLICE_MS`] of optimization. Returns the mesh when the last stage ended (the
    /// complex and the domain are then freed).
    ///
    /// # Errors
    /// The oracle's failure, or a triangulation error (a bug), as the mesher reports them.
    pub fn step(&mut self) -> Result<Option<Mesh>, MeshError> {
        let Some((cx, domain, o)) = &mut self.run else { return Ok(None) };
        let t0 = crate::sys::now_seconds();
        loop {
            let p = o.step(cx, domain.as_ref(), 8).map_err(mesh_error)?;
            let late = (crate::sys::now_seconds() - t0) * 1000.0 >= SLICE_MS;
            // The mesh is extracted in a step of its own when this one is over its time.
            if p.done && !late {
                break;
            }
            if late {
                let o = &self.run.as_ref().expect("running").2;
                let (stats, elapsed) = (o.stats().to_vec(), o.elapsed());
                self.stats = stats;
                self.elapsed = elapsed;
                return Ok(None);
            }
        }
        let (cx, domain, o) = self.run.take().expect("running");
        self.keep(&o);
        drop(domain);
        Ok(Some(Mesh::from_complex(&cx)))
    }

    /// The mesh of the complex being optimized.
    pub fn mesh(&self) -> Option<Mesh> {
        self.run.as_ref().map(|(cx, _, _)| Mesh::from_complex(cx))
    }

    /// Adds the optimization to a progress object: `phase` is `optimize` while a stage runs,
    /// with the `stage`, its `stageIndex` and the number of `stages`; `elapsedS` counts it.
    pub fn decorate_progress(&self, o: &Object, refine_elapsed: f64) {
        if let Some((_, _, opt)) = &self.run {
            let p = opt.progress();
            set(o, "phase", "optimize");
            if let Some(s) = p.stage {
                set(o, "stage", s.name());
            }
            set(o, "stageIndex", p.stage_index as f64);
            set(o, "stages", p.stages as f64);
            set(o, "done", false);
        } else if let Some(last) = self.stats.last() {
            set(o, "stage", last.stage.name());
            set(o, "stageIndex", (self.stats.len() - 1) as f64);
            set(o, "stages", self.stats.len() as f64);
        }
        set(o, "elapsedS", refine_elapsed + self.elapsed);
    }

    /// Adds `optimizeS`, the stages' seconds in `timeS`, `stages` and
    /// `dihedralHistogramBefore` to the statistics; returns `optimizeS`.
    pub fn decorate_stats(&self, o: &Object, ts: &Object) -> f64 {
        let stages = js_sys::Array::new();
        for s in &self.stats {
            set(ts, s.stage.name(), s.seconds);
            let e = Object::new();
            let num = |x: f64| if x.is_finite() { JsValue::from(x) } else { JsValue::NULL };
            set(&e, "stage", s.stage.name());
            set(&e, "seconds", s.seconds);
            set(&e, "verticesMoved", s.vertices_moved as f64);
            set(&e, "moves", s.moves as f64);
            set(&e, "iterations", s.iterations as f64);
            set(&e, "minDihedralBefore", num(s.min_dihedral_before));
            set(&e, "minDihedralAfter", num(s.min_dihedral_after));
            set(&e, "dihedralLt10Before", s.dihedral_lt_10_before as f64);
            set(&e, "dihedralLt10After", s.dihedral_lt_10_after as f64);
            set(&e, "stop", s.stop.map_or("running", |r| r.name()));
            stages.push(&e);
        }
        let _ = Reflect::set(o, &"stages".into(), &stages);
        if let Some(h) = self.before {
            let a = js_sys::Array::new();
            for x in h {
                a.push(&(x as f64).into());
            }
            let _ = Reflect::set(o, &"dihedralHistogramBefore".into(), &a);
        }
        set(o, "optimizeS", self.elapsed);
        self.elapsed
    }
}

fn mesh_error(e: OptimizeError) -> MeshError {
    match e {
        OptimizeError::Domain(d) => MeshError::Domain(d),
        OptimizeError::Triangulation(t) => MeshError::Triangulation(t),
        OptimizeError::Options(m) => MeshError::Domain(crate::domain::DomainError::new(format!("optimize: {m}"))),
    }
}
