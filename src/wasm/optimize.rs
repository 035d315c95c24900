//! The optimization stages in the binding: `options.optimize` read from JavaScript, and
//! their statistics and errors as JavaScript receives them (the library's pipeline runs
//! them after refinement). No algorithm lives here.

use super::errors::JsFailure;
use super::{check_keys, get, set};
use crate::optimize::{OptimizeError, OptimizeOptions, StageOptions};
use crate::pipeline::Pipeline;
use crate::refine::MeshError;
use js_sys::{Object, Reflect};
use wasm_bindgen::prelude::*;

const STAGE_KEYS: [&str; 4] = ["lloyd", "odt", "perturb", "exude"];
const PARAM_KEYS: [&str; 5] = ["timeLimit", "sliverBound", "maxIterations", "convergence", "freezeBound"];

/// `options.optimize`: `{ odt, lloyd, perturb, exude }`, each `true`, `false` or an object
/// `{ timeLimit, sliverBound, maxIterations, convergence, freezeBound }` (CGAL's parameters,
/// seconds and degrees; 0 is "none" for the limits). A stage not given keeps its default
/// (perturb and exude on, ODT and Lloyd off).
pub(super) fn options(o: &JsValue, seed: u64, time_limit: Option<f64>) -> Result<OptimizeOptions, JsFailure> {
    let opts = parse_options(o, seed)?;
    // A stage that could never end (convergence 0, no limit at all) is refused.
    if let Err(e) = opts.check_bounded(time_limit) {
        let stage = e.stage().name();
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
    opts.validate().map_err(|e| JsFailure::option(format!("optimize.{}", camel(&e.to_string()))))?;
    Ok(opts)
}

/// Messages from the core name parameters in words; the API's are camelCase.
fn camel(m: &str) -> String {
    m.replace("time limit", "timeLimit").replace("sliver bound", "sliverBound").replace("freeze bound", "freezeBound")
}

/// Adds `optimizeS`, the stages' seconds in `timeS`, `stages` and
/// `dihedralHistogramBefore` to the statistics; returns `optimizeS`.
pub(super) fn decorate_stats(pipeline: &Pipeline, o: &Object, ts: &Object) -> f64 {
    let stages = js_sys::Array::new();
    for s in pipeline.stage_stats() {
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
    if let Some(h) = pipeline.histogram_before() {
        let a = js_sys::Array::new();
        for x in h {
            a.push(&(x as f64).into());
        }
        let _ = Reflect::set(o, &"dihedralHistogramBefore".into(), &a);
    }
    set(o, "optimizeS", pipeline.optimize_seconds());
    pipeline.optimize_seconds()
}

/// An optimization error for JavaScript: the oracle's failure and a triangulation error as
/// the mesher reports them; invalid options as `INVALID_OPTION`.
pub(super) fn optimize_error(e: OptimizeError) -> JsFailure {
    match e {
        OptimizeError::Domain(d) => super::mesher_error(&MeshError::Domain(d)),
        OptimizeError::Triangulation(t) => super::mesher_error(&MeshError::Triangulation(t)),
        OptimizeError::Options(o) => JsFailure::option(format!("optimize.{}", camel(&o.to_string()))),
    }
}
