//! The optimization stages in the binding: `options.optimize` read from JavaScript, and a
//! run that refines, then optimizes (CGAL's default: perturb, then exude), stepped by the
//! same `step()` calls. No algorithm lives here.

use super::{get, set};
use crate::complex::Complex;
use crate::criteria::Criteria;
use crate::domain::Domain;
use crate::mesh::Mesh;
use crate::optimize::{OptimizeError, OptimizeOptions, Optimizer, StageOptions};
use crate::refine::{MeshError, Mesher, Phase, PhaseTimes, Progress};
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
pub(super) fn options(o: &JsValue, seed: u64) -> Result<OptimizeOptions, JsError> {
    let mut opts = OptimizeOptions { seed, ..Default::default() };
    let v = get(o, "optimize");
    if v.is_undefined() || v.is_null() {
        return Ok(opts);
    }
    super::check_keys(&v, "optimize", &STAGE_KEYS)?;
    for name in STAGE_KEYS {
        let s = get(&v, name);
        if s.is_undefined() {
            continue;
        }
        let stage = if let Some(b) = s.as_bool() {
            b.then(StageOptions::default)
        } else if s.is_object() {
            super::check_keys(&s, &format!("optimize.{name}"), &PARAM_KEYS)?;
            let mut p = StageOptions::default();
            for key in PARAM_KEYS {
                let x = get(&s, key);
                if x.is_undefined() {
                    continue;
                }
                let Some(n) = x.as_f64() else {
                    return Err(JsError::new(&format!("optimize.{name}.{key} must be a number")));
                };
                match key {
                    "timeLimit" => p.time_limit = n,
                    "sliverBound" => p.sliver_bound = n,
                    "maxIterations" => {
                        if !(n.is_finite() && n >= 0.0 && n.fract() == 0.0) {
                            return Err(JsError::new(&format!("optimize.{name}.maxIterations must be a non-negative integer (0: no limit), got {n}")));
                        }
                        p.max_iterations = n as usize;
                    }
                    "convergence" => p.convergence = n,
                    _ => p.freeze_bound = n,
                }
            }
            Some(p)
        } else {
            return Err(JsError::new(&format!(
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
    opts.validate().map_err(|m| JsError::new(&camel(&m)))?;
    Ok(opts)
}

/// Messages from the core name parameters in snake_case words; the API's are camelCase.
fn camel(m: &str) -> String {
    m.replace("time limit", "timeLimit")
        .replace("sliver bound", "sliverBound")
        .replace("freeze bound", "freezeBound")
}

/// A meshing run: refinement, then the optimization stages on its complex.
pub(super) struct Run {
    mesher: Option<Mesher>,
    opt: Option<(Complex, Box<dyn Domain>, Optimizer)>,
    options: OptimizeOptions,
    // What the mesher said, kept once it is consumed.
    warnings: Vec<String>,
    times: PhaseTimes,
    last: Option<Progress>,
    /// The dihedral histogram when refinement finished.
    before: Option<[u64; 18]>,
}

impl Run {
    pub fn new(mesher: Mesher, options: OptimizeOptions) -> Run {
        Run { mesher: Some(mesher), opt: None, options, warnings: Vec::new(), times: PhaseTimes::default(), last: None, before: None }
    }

    /// Refinement warnings.
    pub fn warnings(&self) -> &[String] {
        match &self.mesher {
            Some(m) => m.warnings(),
            None => &self.warnings,
        }
    }

    /// Refinement phase times.
    pub fn phase_times(&self) -> PhaseTimes {
        match &self.mesher {
            Some(m) => m.phase_times(),
            None => self.times,
        }
    }

    /// The refinement's phase (`Done` once it finished, optimization or not).
    pub fn phase(&self) -> Phase {
        match &self.mesher {
            Some(m) => m.phase(),
            None => Phase::Done,
        }
    }

    /// The refinement's progress (its last one once optimization runs).
    pub fn progress(&self) -> Progress {
        match (&self.mesher, &self.last) {
            (Some(m), _) => m.progress(),
            (None, Some(p)) => *p,
            (None, None) => unreachable!("a run has a mesher or its last progress"),
        }
    }

    /// Has every stage finished (refinement and optimization)?
    pub fn finished(&self) -> bool {
        match (&self.mesher, &self.opt) {
            (Some(m), _) => m.phase() == Phase::Done && (self.options.stages().is_empty() || m.surface_only()),
            (None, Some((_, _, o))) => o.is_done(),
            (None, None) => true,
        }
    }

    /// One step: up to `budget` insertions of refinement, or about [`SLICE_MS`] of
    /// optimization.
    ///
    /// # Errors
    /// As [`Mesher::step`]; an optimization failure is reported as the oracle or
    /// triangulation error it is.
    pub fn step(&mut self, budget: usize) -> Result<(), MeshError> {
        if let Some(m) = &mut self.mesher {
            let p = m.step(budget)?;
            if p.phase == Phase::Done && !m.surface_only() && !self.options.stages().is_empty() {
                let m = self.mesher.take().expect("mesher");
                self.warnings = m.warnings().to_vec();
                self.times = m.phase_times();
                self.last = Some(m.progress());
                let criteria: Criteria = m.criteria().clone();
                let (cx, domain) = m.into_parts();
                let cx = cx.expect("a finished refinement has a complex");
                self.before = Some(crate::optimize::quality::dihedral_histogram(&cx));
                let mut o = Optimizer::new(&self.options, Some(&criteria)).map_err(mesh_error)?;
                let mut cx = cx;
                // Start the first stage now, so that the stage a progress event names has
                // begun (and has statistics).
                o.step(&mut cx, domain.as_ref(), 1).map_err(mesh_error)?;
                self.opt = Some((cx, domain, o));
            }
            return Ok(());
        }
        let Some((cx, domain, o)) = &mut self.opt else { return Ok(()) };
        let t0 = crate::sys::now_seconds();
        loop {
            let p = o.step(cx, domain.as_ref(), 8).map_err(mesh_error)?;
            if p.done || (crate::sys::now_seconds() - t0) * 1000.0 >= SLICE_MS {
                return Ok(());
            }
        }
    }

    /// The current mesh.
    pub fn mesh(&self) -> Mesh {
        match (&self.mesher, &self.opt) {
            (Some(m), _) => m.mesh(),
            (None, Some((cx, _, _))) => Mesh::from_complex(cx),
            (None, None) => Mesh::default(),
        }
    }

    /// Adds the optimization to a progress object: `phase` becomes `optimize` (`done` after
    /// the last stage) with the `stage` that runs, and `done` waits for the last stage.
    pub fn decorate_progress(&self, o: &Object) {
        if let Some((_, _, opt)) = &self.opt {
            let p = opt.progress();
            set(o, "phase", if p.done { "done" } else { "optimize" });
            if let Some(s) = p.stage {
                set(o, "stage", s.name());
            }
            set(o, "stageIndex", p.stage_index as f64);
            set(o, "stages", p.stages as f64);
            set(o, "elapsedS", self.last.map_or(0.0, |l| l.elapsed_s) + p.elapsed_s);
            if !p.done {
                set(o, "done", false);
            }
        }
    }

    /// Adds `optimizeS`, the stages' seconds in `timeS` and `stages` to the statistics.
    pub fn decorate_stats(&self, o: &Object, ts: &Object) -> f64 {
        let stages = js_sys::Array::new();
        let mut total = 0.0;
        if let Some((_, _, opt)) = &self.opt {
            total = opt.elapsed();
            for s in opt.stats() {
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
        }
        let _ = Reflect::set(o, &"stages".into(), &stages);
        if let Some(h) = self.before {
            let a = js_sys::Array::new();
            for x in h {
                a.push(&(x as f64).into());
            }
            let _ = Reflect::set(o, &"dihedralHistogramBefore".into(), &a);
        }
        set(o, "optimizeS", total);
        total
    }
}

fn mesh_error(e: OptimizeError) -> MeshError {
    match e {
        OptimizeError::Domain(d) => MeshError::Domain(d),
        OptimizeError::Triangulation(t) => MeshError::Triangulation(t),
        OptimizeError::Options(m) => MeshError::Domain(crate::domain::DomainError::new(format!("optimize: {m}"))),
    }
}
