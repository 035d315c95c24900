//! WebAssembly bindings (wasm-bindgen): a thin layer that converts options, forwards to the
//! library and returns typed arrays. No algorithm lives here.
//!
//! Ownership: a [`WasmMesher`] (JavaScript class `Mesher`) owns its triangulation inside the
//! wasm memory; call `free()` when done with it (the npm package's worker does). Arrays
//! returned by its accessors are copies in JavaScript memory, owned by the caller (copied
//! once, straight from the mesh into a new typed array).
//!
//! File writers: [`mesh_file`] (JavaScript `meshFile`) writes any mesh given as typed arrays
//! (a result that came out of a worker) with the library's writers, without a `Mesher`.

pub mod domain;
pub mod errors;
pub mod inputs;
mod optimize;
pub mod sizing;

use crate::domain::build::{build_domain, Caller, DomainSpec};
use crate::domain::labeled::{Bounds, DEFAULT_RELATIVE_ERROR};

/// The default of `maxMemoryMb`: under the 4 GiB (4096 MiB) of wasm32 memory, with room for
/// what the budget does not count (the domain's data, the allocator's holes, the bindings).
const DEFAULT_MAX_MEMORY_MB: f64 = 3500.0;
use crate::domain::{Domain, DomainError};
use errors::JsFailure;
use crate::geometry::DVec3;
use crate::mesh::Mesh;
use crate::domain::features::FeatureGraph;
use crate::refine::{MeshError, MeshOptions, Mesher, Phase};
use js_sys::{Array, Function, Object, Reflect};
use serde::Deserialize;
use wasm_bindgen::prelude::*;

#[wasm_bindgen(start)]
fn start() {
    errors::install_panic_hook();
}

/// The crate version.
#[wasm_bindgen]
pub fn version() -> String {
    crate::version().to_string()
}

/// Names of the built-in implicit shapes.
#[wasm_bindgen(js_name = implicitShapes)]
pub fn implicit_shapes() -> Vec<String> {
    crate::domain::implicit::SHAPES.iter().map(|s| s.name.to_string()).collect()
}

#[derive(Deserialize)]
#[serde(rename_all = "camelCase", deny_unknown_fields)]
struct OptionsJs {
    /// Read separately (it holds functions); accepted here so that unknown keys are errors.
    #[serde(default)]
    #[allow(dead_code)]
    domain: serde::de::IgnoredAny,
    /// Read separately (it may hold sizing functions).
    #[serde(default)]
    #[allow(dead_code)]
    criteria: serde::de::IgnoredAny,
    #[serde(default)]
    seed: Option<f64>,
    #[serde(default)]
    surface_only: bool,
    #[serde(default)]
    max_vertices: Option<f64>,
    #[serde(default)]
    time_limit: Option<f64>,
    #[serde(default)]
    max_memory_mb: Option<f64>,
    #[serde(default)]
    relative_error_bound: Option<f64>,
    /// Read separately (stage options: booleans or objects).
    #[serde(default)]
    #[allow(dead_code)]
    optimize: serde::de::IgnoredAny,
}

fn get(o: &JsValue, k: &str) -> JsValue {
    Reflect::get(o, &k.into()).unwrap_or(JsValue::UNDEFINED)
}

/// A value as messages show it: strings quoted, arrays and objects as JSON, with the type.
fn shown(v: &JsValue) -> String {
    match v.as_string() {
        Some(t) => format!("'{t}' (a string)"),
        None => format!("{} ({})", domain::js_message(v), v.js_typeof().as_string().unwrap_or_default()),
    }
}

fn bounds_of(d: &JsValue) -> Result<Bounds, JsFailure> {
    let r = get(d, "boundingRadius");
    let Some(radius) = r.as_f64() else {
        if r.is_undefined() {
            return Err(JsFailure::option("domain.boundingRadius is required: the radius of a sphere that contains the object"));
        }
        return Err(JsFailure::option(format!(
            "domain.boundingRadius must be a number (the radius of a sphere that contains the object), got {}",
            shown(&r)
        )));
    };
    let c = get(d, "center");
    let center = if c.is_undefined() || c.is_null() {
        DVec3::ZERO
    } else {
        let a = js_sys::Array::from(&c);
        let f = |i| a.get(i).as_f64();
        match (f(0), f(1), f(2)) {
            (Some(x), Some(y), Some(z)) if a.length() == 3 => DVec3::new(x, y, z),
            _ => return Err(JsFailure::option(format!("domain.center must be [x, y, z] (three numbers), got {}", shown(&c)))),
        }
    };
    Ok(Bounds::Sphere { center, radius })
}

/// Unknown keys are errors (a misspelt criterion must not be silently ignored).
fn check_keys(o: &JsValue, what: &str, allowed: &[&str]) -> Result<(), JsFailure> {
    if !o.is_object() || Array::is_array(o) {
        return Err(JsFailure::option(format!("{what} must be an object, got {}", shown(o))));
    }
    for k in Object::keys(o.unchecked_ref::<Object>()).iter() {
        let k = k.as_string().unwrap_or_default();
        if !allowed.contains(&k.as_str()) {
            return Err(JsFailure::option(format!("unknown key {what}.{k} (known: {})", allowed.join(", "))));
        }
    }
    Ok(())
}

/// Criterion names as the JavaScript API spells them, in the core's warnings (which use
/// CGAL's snake_case names). Errors are built from their data instead (see `mesher_error`).
fn js_names(s: &str) -> String {
    let mut s = s.to_string();
    for (a, b) in [
        ("cell_radius_edge_ratio", "cellRadiusEdgeRatio"),
        ("facet_distance", "facetDistance"),
        ("facet_angle", "facetAngle"),
        ("facet_size", "facetSize"),
        ("cell_size", "cellSize"),
        ("facet_min_size", "facetMinSize"),
        ("cell_min_size", "cellMinSize"),
        ("edge_min_size", "edgeMinSize"),
        ("edge_size", "edgeSize"),
        ("max_vertices", "maxVertices"),
        ("time_limit", "timeLimit"),
        ("max_memory_mb", "maxMemoryMb"),
    ] {
        s = s.replace(a, b);
    }
    s
}

/// A domain's construction error: its input or option was wrong (a callback that fails while
/// probing fails later, in `step`).
fn domain_error(e: DomainError) -> JsFailure {
    JsFailure::option(e.message)
}

/// A refinement error for JavaScript: its code, and a criterion named as JavaScript names it.
fn mesher_error(e: &MeshError) -> JsFailure {
    if let MeshError::Criteria(c) = e {
        // `cell_size.bySubdomain` (an unknown label) is named `criteria.cellSize.bySubdomain`.
        let (base, suffix) = c.criterion.split_once('.').map_or((c.criterion.as_str(), ""), |(b, s)| (b, s));
        let name = sizing::js_criterion(base)
            .map(|n| if suffix.is_empty() { format!("criteria.{n}") } else { format!("criteria.{n}.{suffix}") })
            .unwrap_or_else(|| c.criterion.clone());
        let v = c.value;
        let shown = if v != 0.0 && v.is_finite() && (v.abs() < 1e-4 || v.abs() >= 1e9) { format!("{v:e}") } else { format!("{v}") };
        return JsFailure::new(c.code(), format!("invalid criteria: {name} = {shown} is invalid: expected {}", js_names(&c.expected)))
            .detail("criterion", name.trim_start_matches("criteria.").to_string());
    }
    JsFailure::new(e.code(), e.to_string())
}

/// Builds the domain described by `options.domain`, and the warnings to report before meshing.
fn make_domain(d: &JsValue, rel: f64, features: Option<f64>) -> Result<(Box<dyn Domain>, Vec<String>, Option<FeatureGraph>), JsFailure> {
    if !d.is_object() {
        return Err(JsFailure::option(
            "options.domain is required: { implicit: NAME }, { function, boundingRadius }, { batch, boundingRadius }, \
             { label, boundingRadius }, { labelBatch, boundingRadius }, { oracle }, { surface } or { image }",
        ));
    }
    let built = |spec: DomainSpec| -> Result<(Box<dyn Domain>, Vec<String>, Option<FeatureGraph>), JsFailure> {
        let b = build_domain(spec, Some(rel), Caller::JavaScript)?;
        Ok((b.domain, b.warnings, b.features))
    };
    let detect_only_on_surfaces = || {
        JsFailure::option(
            "features: true (or { angle }) detects the creases of surface domains; for other domains \
             give the curves to protect as features: { polylines: [...] }",
        )
    };
    if features.is_some() && get(d, "surface").is_undefined() {
        return Err(detect_only_on_surfaces());
    }
    let name = get(d, "implicit");
    if let Some(n) = name.as_string() {
        check_keys(d, "domain", &["implicit"])?;
        return built(DomainSpec::Implicit { name: n });
    }
    for (key, kind) in [("function", 0), ("label", 1), ("batch", 2), ("labelBatch", 3)] {
        let f = get(d, key);
        if f.is_undefined() {
            continue;
        }
        let Some(f) = f.dyn_ref::<Function>().cloned() else {
            return Err(JsFailure::option(format!("domain.{key} must be a function")));
        };
        check_keys(d, "domain", &[key, "boundingRadius", "center", "name"])?;
        let b = bounds_of(d)?;
        // `name`: how messages call the function (the package names a `source` or a module's export).
        let nv = get(d, "name");
        let n = nv.as_string();
        if n.is_none() && !nv.is_undefined() {
            return Err(JsFailure::option(format!("domain.name must be a string (how messages name the function), got {}", shown(&nv))));
        }
        let r = match kind {
            0 => domain::function_domain(f, b, rel, n),
            1 => domain::label_domain(f, b, rel, n),
            2 => domain::batch_domain(f, false, b, rel, n),
            _ => domain::batch_domain(f, true, b, rel, n),
        };
        let dom = r.map_err(domain_error)?;
        let warnings = bounding_sphere_check(dom.as_ref(), b, key)?;
        return Ok((dom, warnings, None));
    }
    let o = get(d, "oracle");
    if o.is_object() {
        return Ok((Box::new(domain::OracleDomain::new(&o, rel)?), Vec::new(), None));
    }
    for key in ["source", "module"] {
        if !get(d, key).is_undefined() {
            return Err(JsFailure::option(format!(
                "domain.{key} is handled by the JavaScript package (it compiles or imports the function); \
                 pass a function to this low-level binding"
            )));
        }
    }
    let surf = get(d, "surface");
    if !surf.is_undefined() {
        let mut spec = inputs::surface_spec(d, &surf)?;
        if let DomainSpec::Surfaces { features: f, .. } = &mut spec {
            *f = features;
        }
        return built(spec);
    }
    let img = get(d, "image");
    if !img.is_undefined() {
        return built(inputs::image_spec(d, &img)?);
    }
    Err(JsFailure::option("options.domain has none of: implicit, function, batch, label, labelBatch, oracle, surface, image"))
}

/// The longest a step of initialization runs JavaScript callbacks before it returns to the
/// caller (and its loop to the event loop): seconds.
const INIT_SLICE_S: f64 = 0.1;

/// A callback domain must lie inside its bounding sphere: inside at every probe of the
/// sphere (`() => -1`, a unit sphere with `boundingRadius: 0.5`) is an error, since the mesh
/// would be the bounding sphere; inside at some probes is a warning (the sphere cuts it).
fn bounding_sphere_check(dom: &dyn Domain, b: Bounds, key: &str) -> Result<Vec<String>, JsFailure> {
    let Bounds::Sphere { center, radius } = b else { return Ok(Vec::new()) };
    // A callback failing here fails as it would in the first step.
    let (inside, first) = crate::domain::labeled::sphere_reach(dom, center, radius)
        .map_err(|e| mesher_error(&MeshError::Domain(e)))?;
    let n = crate::domain::labeled::SPHERE_PROBES;
    let at = first.map(|p| format!(" (e.g. at {:.4}, {:.4}, {:.4})", p.x, p.y, p.z)).unwrap_or_default();
    if inside == n {
        return Err(JsFailure::new(
            crate::error::ErrorCode::InvalidInput,
            format!(
                "domain.{key} is inside the domain at every one of {n} points of its bounding sphere (boundingRadius \
                 {radius}){at}: the mesh would be the bounding sphere itself. Give a boundingRadius (and center) that \
                 encloses the object, and check the sign convention (negative inside)"
            ),
        ));
    }
    if inside > 0 {
        return Ok(vec![format!(
            "domain.{key} reaches its bounding sphere (boundingRadius {radius}) at {inside} of {n} probes{at}: the mesh \
             is cut by the sphere there; give a larger boundingRadius if the object is larger"
        )]);
    }
    Ok(Vec::new())
}

/// `options.features`: `true` (detect creases at 60 degrees), `{ angle?, polylines? }`
/// (polylines: arrays of flat coordinates `[x1, y1, z1, x2, ...]` or of points
/// `[[x, y, z], ...]`), or absent. Returns the detection angle and the user polylines' graph.
fn features_option(f: &JsValue) -> Result<(Option<f64>, Option<FeatureGraph>), JsFailure> {
    if f.is_undefined() || f.is_null() || f.as_bool() == Some(false) {
        return Ok((None, None));
    }
    if f.as_bool() == Some(true) {
        return Ok((Some(60.0), None));
    }
    if !f.is_object() || Array::is_array(f) {
        return Err(JsFailure::option("options.features must be true, false or { angle?, polylines? }"));
    }
    check_keys(f, "features", &["angle", "polylines"])?;
    let a = get(f, "angle");
    let angle = if a.is_undefined() {
        None
    } else {
        match a.as_f64() {
            Some(x) if x.is_finite() && x > 0.0 && x < 180.0 => Some(x),
            _ => return Err(JsFailure::option(format!("features.angle must be an angle in (0, 180) degrees, got {}", shown(&a)))),
        }
    };
    let p = get(f, "polylines");
    let graph = if p.is_undefined() {
        None
    } else {
        if !Array::is_array(&p) {
            return Err(JsFailure::option("features.polylines must be an array of polylines"));
        }
        let mut polys = Vec::new();
        for (i, pl) in Array::from(&p).iter().enumerate() {
            let bad = || JsFailure::option(format!(
                "features.polylines[{i}] must be an array of numbers [x1, y1, z1, x2, ...] (a multiple of 3) or of points [[x, y, z], ...]"
            ));
            let mut coords: Vec<f64> = Vec::new();
            if pl.is_instance_of::<js_sys::Float64Array>() || pl.is_instance_of::<js_sys::Float32Array>() {
                coords = js_sys::Float64Array::new(&pl).to_vec();
            } else if Array::is_array(&pl) {
                for x in Array::from(&pl).iter() {
                    if let Some(v) = x.as_f64() {
                        coords.push(v);
                    } else if Array::is_array(&x) {
                        let q = Array::from(&x);
                        if q.length() != 3 {
                            return Err(bad());
                        }
                        for c in q.iter() {
                            coords.push(c.as_f64().ok_or_else(bad)?);
                        }
                    } else {
                        return Err(bad());
                    }
                }
            } else {
                return Err(bad());
            }
            if coords.len() % 3 != 0 {
                return Err(bad());
            }
            polys.push(crate::model::Polyline {
                points: coords.chunks(3).map(|c| crate::geometry::DVec3::new(c[0], c[1], c[2])).collect(),
            });
        }
        Some(FeatureGraph::from_polylines(&polys).map_err(|e| JsFailure::option(format!("features.{}", e.message)))?)
    };
    Ok((angle, graph))
}

/// A meshing run, stepped from JavaScript. JavaScript name: `Mesher`.
#[wasm_bindgen(js_name = Mesher)]
pub struct WasmMesher {
    /// The run; `None` once it has finished (done or stopped by a budget): its mesh is then
    /// extracted with [`Mesher::into_mesh`], which frees the queues and the domain before
    /// the extraction and the triangulation after it (wasm memory never shrinks, so what
    /// matters is the peak).
    inner: Option<Mesher>,
    mesh: Option<Mesh>,
    /// `timeLimit`, seconds.
    time_limit: Option<f64>,
    /// Polylines (feature curves) protected.
    polylines: usize,
    domain_s: f64,
    surface_only: bool,
    stopped: Option<String>,
    /// Kept from the run when it finishes.
    warnings: Vec<String>,
    times: crate::refine::PhaseTimes,
    phase: Phase,
    last: Option<crate::refine::Progress>,
    /// Where JavaScript sizing functions record a failure (checked after every step).
    sizing_failure: sizing::FailureSlot,
    /// The error that stopped the run: later steps fail with it again.
    failed: Option<JsFailure>,
    /// The domain builder's warnings (e.g. defects accepted), before the mesher's.
    domain_warnings: Vec<String>,
    /// The optimization stages after refinement.
    stages: optimize::Stages,
}

fn phase_name(p: Phase) -> &'static str {
    match p {
        Phase::Init => "init",
        Phase::Surface => "surface",
        Phase::CellScan => "cellScan",
        Phase::Volume => "volume",
        Phase::Done => "done",
    }
}

fn set(o: &Object, k: &str, v: impl Into<JsValue>) {
    let _ = Reflect::set(o, &k.into(), &v.into());
}

/// `{ phase, vertices, facets, cells, queueFacets, queueCells, elapsedS }` (the caller adds
/// `done` and `budgetExceeded`).
fn progress_object(p: &crate::refine::Progress) -> Object {
    let o = Object::new();
    set(&o, "phase", phase_name(p.phase));
    set(&o, "vertices", p.vertices as f64);
    set(&o, "facets", p.facets as f64);
    set(&o, "cells", p.cells as f64);
    set(&o, "queueFacets", p.queue_facets as f64);
    set(&o, "queueCells", p.queue_cells as f64);
    set(&o, "elapsedS", p.elapsed_s);
    o
}

#[wasm_bindgen(js_class = Mesher)]
impl WasmMesher {
    /// Creates a run from an options object `{ domain, criteria, seed, surfaceOnly,
    /// maxVertices, timeLimit, maxMemoryMb, relativeErrorBound }` (see the package's README).
    ///
    /// # Errors
    /// A JavaScript `Error` naming the invalid option, with a stable `code` (see
    /// [`errors`]).
    #[wasm_bindgen(constructor)]
    pub fn new(options: JsValue) -> Result<WasmMesher, JsFailure> {
        check_keys(
            &options,
            "options",
            &["domain", "criteria", "seed", "surfaceOnly", "maxVertices", "timeLimit", "maxMemoryMb", "relativeErrorBound", "features", "manifold", "optimize"],
        )?;
        let (detect, polylines) = features_option(&get(&options, "features"))?;
        let manifold = match get(&options, "manifold") {
            v if v.is_undefined() || v.is_null() || v.as_bool() == Some(false) => crate::refine::Manifold::Off,
            v if v.as_bool() == Some(true) => crate::refine::Manifold::Manifold,
            v if v.as_string().as_deref() == Some("withBoundary") => crate::refine::Manifold::WithBoundary,
            _ => return Err(JsFailure::option("options.manifold must be true, false or 'withBoundary'")),
        };
        let sizing_failure = sizing::FailureSlot::default();
        let criteria = sizing::criteria_from(&get(&options, "criteria"), &sizing_failure)?;
        let opts: OptionsJs =
            serde_wasm_bindgen::from_value(options.clone()).map_err(|e| JsFailure::option(format!("invalid options: {e}")))?;
        let rel = opts.relative_error_bound.unwrap_or(DEFAULT_RELATIVE_ERROR);
        if !(rel.is_finite() && (crate::domain::labeled::MIN_RELATIVE_ERROR..1.0).contains(&rel)) {
            return Err(JsFailure::option(format!(
                "relativeErrorBound must be in [{:e}, 1) (finer than doubles resolve, bisection could not reach it; \
                 the default is {DEFAULT_RELATIVE_ERROR:e}), got {rel}",
                crate::domain::labeled::MIN_RELATIVE_ERROR
            )));
        }
        // Feature sizes without features would be silently ignored.
        if detect.is_none() && polylines.is_none() {
            let given = [("edgeSize", criteria.edge_size.is_some()), ("edgeDistance", criteria.edge_distance.is_some()), ("edgeMinSize", criteria.edge_min_size.is_some())];
            if let Some((k, _)) = given.iter().find(|g| g.1) {
                return Err(JsFailure::option(format!(
                    "criteria.{k} applies to protected features, and there are none: give features: true (a surface \
                     domain's creases) or features: {{ polylines }}, or remove criteria.{k}"
                )));
            }
        }
        let t0 = crate::sys::now_seconds();
        let (domain, mut domain_warnings, detected) = make_domain(&get(&options, "domain"), rel, detect)?;
        if opts.surface_only {
            // Options for tetrahedra are ignored in a surface-only run: said, not silent.
            let mut given: Vec<&str> = Vec::new();
            for (k, on) in [
                ("criteria.cellSize", criteria.cell_size.is_some()),
                ("criteria.cellRadiusEdgeRatio", criteria.cell_radius_edge_ratio.is_some()),
                ("criteria.cellMinSize", criteria.cell_min_size.is_some()),
                ("optimize", !get(&options, "optimize").is_undefined()),
            ] {
                if on {
                    given.push(k);
                }
            }
            domain_warnings.extend(crate::refine::verify::surface_only_ignores(&given));
        }
        let mut graph = polylines;
        if let Some(d) = detected {
            match &mut graph {
                Some(g) => g.extend(d),
                None => graph = Some(d),
            }
        }
        let domain_s = crate::sys::now_seconds() - t0;
        let count = |x: Option<f64>, name: &str| -> Result<Option<usize>, JsFailure> {
            match x {
                None => Ok(None),
                Some(v) if v.is_finite() && v >= 0.0 && v.fract() == 0.0 => Ok(Some(v as usize)),
                Some(v) => Err(JsFailure::option(format!("{name} must be a non-negative integer, got {v}"))),
            }
        };
        // Not through usize: on wasm32 `as usize` saturates at 2^32 - 1 and the seed would
        // differ from the native one.
        let seed = match opts.seed {
            None => 0,
            Some(v) if v.is_finite() && v >= 0.0 && v.fract() == 0.0 && v < 18446744073709551616.0 => v as u64,
            Some(v) => return Err(JsFailure::option(format!("seed must be a non-negative integer below 2^64, got {v}"))),
        };
        let stages = optimize::Stages::new(optimize::options(&options, seed, opts.time_limit)?);
        let max_vertices = count(opts.max_vertices, "maxVertices")?;
        if let Some(t) = opts.time_limit {
            if !(t.is_finite() && t > 0.0) {
                return Err(JsFailure::option(format!("timeLimit must be a positive number of seconds, got {t}")));
            }
        }
        let max_memory_mb = match opts.max_memory_mb {
            None => DEFAULT_MAX_MEMORY_MB,
            Some(m) if m.is_finite() && m > 0.0 => m,
            Some(m) => return Err(JsFailure::option(format!("maxMemoryMb must be a positive number of MB (MiB), got {m}"))),
        };
        let options = MeshOptions {
            surface_only: opts.surface_only,
            seed,
            max_vertices,
            time_limit: opts.time_limit,
            max_memory_mb: Some(max_memory_mb),
            features: graph,
            manifold,
            ..Default::default()
        };
        let polylines = options.features.as_ref().map_or(0, |g| g.curves.len());
        let inner = Mesher::new(domain, criteria, options).map_err(|e| mesher_error(&e))?;
        Ok(WasmMesher {
            inner: Some(inner),
            mesh: None,
            time_limit: opts.time_limit,
            polylines,
            domain_s,
            surface_only: opts.surface_only,
            stopped: None,
            warnings: Vec::new(),
            times: Default::default(),
            phase: Phase::Init,
            last: None,
            sizing_failure,
            failed: None,
            domain_warnings,
            stages,
        })
    }

    /// Warnings (defects accepted, criteria that may not terminate, default sizes used).
    pub fn warnings(&self) -> Vec<String> {
        let w = match &self.inner {
            Some(m) => m.warnings(),
            None => &self.warnings,
        };
        self.domain_warnings.iter().cloned().chain(w.iter().map(|w| js_names(w))).collect()
    }

    /// Does up to `maxInsertions` insertions and returns `{ phase, vertices, facets, cells,
    /// queueFacets, queueCells, elapsedS, done, budgetExceeded? }`. A budget stop is not an
    /// exception: `budgetExceeded` holds its message and the partial mesh stays readable.
    ///
    /// # Errors
    /// A JavaScript `Error` with a `code` when a callback failed (its message names it: the
    /// domain's, or a sizing function, whose `details` give the criterion and the point), or
    /// the run cannot go on. After an error, every later call fails with the same error.
    pub fn step(&mut self, max_insertions: u32) -> Result<JsValue, JsFailure> {
        if let Some(f) = &self.failed {
            return Err(f.clone());
        }
        let Some(inner) = self.inner.as_mut() else {
            // Refinement finished: the optimization stages, or the last progress again.
            let last = self.last.expect("a finished run has a last progress");
            if self.stages.running() {
                self.mesh = None;
                match self.stages.step() {
                    Ok(Some(mesh)) => {
                        self.mesh = Some(mesh);
                        if let (true, Some(t)) = (self.stages.cut_short, self.time_limit) {
                            self.warnings.push(crate::optimize::deadline_warning("timeLimit", t));
                        }
                    }
                    Ok(None) => {}
                    Err(e) => {
                        let f = mesher_error(&e);
                        self.failed = Some(f.clone());
                        return Err(f);
                    }
                }
            }
            let o = progress_object(&last);
            set(&o, "done", true);
            if let Some(m) = &self.stopped {
                set(&o, "budgetExceeded", m.clone());
            }
            self.stages.decorate_progress(&o, last.elapsed_s);
            return Ok(o.into());
        };
        self.mesh = None;
        // Initialization is one step of many oracle calls: the callbacks stop it at the time
        // limit (the later phases check the clock between insertions, and an insertion
        // interrupted inside would leave the complex inconsistent: only here).
        // Initialization runs in slices of INIT_SLICE_S (see `domain::begin_step`).
        let init = inner.phase() == Phase::Init;
        let now = crate::sys::now_seconds();
        let deadline = match (self.time_limit, init) {
            (Some(t), true) => now + (t - inner.progress().elapsed_s).max(0.0),
            _ => f64::INFINITY,
        };
        domain::begin_step(deadline, if init { now + INIT_SLICE_S } else { f64::INFINITY }, init);
        let r = inner.step(max_insertions.max(1) as usize);
        domain::end_step();
        let r = match (r, self.time_limit) {
            (Err(MeshError::Domain(e)), Some(limit)) if e.message.contains(domain::DEADLINE_PASSED) => {
                Err(MeshError::TimeLimit { limit })
            }
            // The slice ended: initialization goes on at the next step.
            (Err(MeshError::Domain(e)), _) if e.message.contains(domain::SLICE_ENDED) => Ok(inner.progress()),
            (r, _) => r,
        };
        if let Some(f) = self.sizing_failure.borrow_mut().take() {
            self.failed = Some(f.clone());
            return Err(f);
        }
        let p = inner.progress();
        let o = progress_object(&p);
        let finished = match r {
            Ok(p) => {
                set(&o, "done", p.phase == Phase::Done);
                p.phase == Phase::Done
            }
            Err(e @ (MeshError::MaxVertices { .. } | MeshError::TimeLimit { .. } | MeshError::MemoryLimit { .. })) => {
                let m = js_names(&e.to_string());
                set(&o, "done", true);
                set(&o, "budgetExceeded", m.clone());
                self.stopped = Some(m);
                true
            }
            Err(e) => {
                let f = mesher_error(&e);
                self.failed = Some(f.clone());
                return Err(f);
            }
        };
        if finished {
            let m = self.inner.take().expect("the run");
            self.warnings = m.warnings().to_vec();
            self.times = m.phase_times();
            self.phase = m.phase();
            self.last = Some(p);
            if self.stopped.is_none() && self.stages.wanted(self.surface_only) {
                // Optimization follows on the complex (the mesh comes from it until the last
                // stage ends).
                let criteria = m.criteria().clone();
                let (cx, domain) = m.into_parts();
                if let Some(cx) = cx {
                    let left = self.time_limit.map(|t| t - p.elapsed_s);
                    if let Err(e) = self.stages.start(cx, domain, &criteria, left) {
                        let f = mesher_error(&e);
                        self.failed = Some(f.clone());
                        return Err(f);
                    }
                }
                self.stages.decorate_progress(&o, p.elapsed_s);
            } else {
                self.mesh = Some(m.into_mesh());
            }
        }
        Ok(o.into())
    }

    /// The mesh of the current complex, extracted once per step (the accessors copy from it).
    fn mesh(&mut self) -> &Mesh {
        let (inner, stages) = (&self.inner, &self.stages);
        self.mesh.get_or_insert_with(|| match inner {
            Some(m) => m.mesh(),
            None => stages.mesh().unwrap_or_default(),
        })
    }

    /// Vertex coordinates, stride 3.
    pub fn positions(&mut self) -> js_sys::Float64Array {
        js_sys::Float64Array::from(&self.mesh().positions[..])
    }

    /// Vertex dimensions (2 surface, 3 volume).
    #[wasm_bindgen(js_name = vertexDimensions)]
    pub fn vertex_dimensions(&mut self) -> js_sys::Uint8Array {
        js_sys::Uint8Array::from(&self.mesh().vertex_dimensions[..])
    }

    /// Tetrahedra, stride 4.
    pub fn tetrahedra(&mut self) -> js_sys::Uint32Array {
        js_sys::Uint32Array::from(&self.mesh().tetrahedra[..])
    }

    /// Subdomain per tetrahedron.
    #[wasm_bindgen(js_name = tetrahedronLabels)]
    pub fn tetrahedron_labels(&mut self) -> js_sys::Int32Array {
        js_sys::Int32Array::from(&self.mesh().tetrahedron_labels[..])
    }

    /// Boundary and interface triangles, stride 3.
    pub fn triangles(&mut self) -> js_sys::Uint32Array {
        js_sys::Uint32Array::from(&self.mesh().triangles[..])
    }

    /// Subdomains on both sides of each triangle, stride 2.
    #[wasm_bindgen(js_name = triangleSubdomains)]
    pub fn triangle_subdomains(&mut self) -> js_sys::Int32Array {
        js_sys::Int32Array::from(&self.mesh().triangle_subdomains[..])
    }

    /// Patch id per triangle.
    #[wasm_bindgen(js_name = triangleLabels)]
    pub fn triangle_labels(&mut self) -> js_sys::Int32Array {
        js_sys::Int32Array::from(&self.mesh().triangle_labels[..])
    }

    /// Feature edges (between consecutive protecting balls), stride 2.
    #[wasm_bindgen(js_name = featureEdges)]
    pub fn feature_edges(&mut self) -> Vec<u32> {
        self.mesh().feature_edges.clone()
    }

    /// Polyline id of each feature edge.
    #[wasm_bindgen(js_name = edgeLabels)]
    pub fn edge_labels(&mut self) -> Vec<i32> {
        self.mesh().edge_labels.clone()
    }

    /// Statistics with the CLI's `--stats` keys in camelCase (`wasmMemoryMb` in place of
    /// RSS).
    pub fn stats(&mut self) -> JsValue {
        let (t, phase) = match &self.inner {
            Some(m) => (m.phase_times(), m.phase()),
            None => (self.times, self.phase),
        };
        let domain_s = self.domain_s;
        let surface_only = self.surface_only;
        let complete = self.stopped.is_none() && phase == Phase::Done;
        let (stage_stats, stage_times) = (Object::new(), Object::new());
        let optimize_s = self.stages.decorate_stats(&stage_stats, &stage_times);
        let m: &Mesh = self.mesh();
        let q = m.quality();
        let o = Object::new();
        let num = |x: f64| if x.is_finite() { JsValue::from(x) } else { JsValue::NULL };
        set(&o, "vertices", m.num_vertices() as f64);
        set(&o, "boundaryFacets", m.num_triangles() as f64);
        set(&o, "cells", m.num_tetrahedra() as f64);
        set(&o, "subdomains", m.subdomains().len() as f64);
        let ts = Object::new();
        set(&ts, "domain", domain_s);
        set(&ts, "init", t.init);
        set(&ts, "surface", t.surface);
        if !surface_only {
            set(&ts, "cellScan", t.cell_scan);
            set(&ts, "volume", t.volume);
        }
        Object::assign(&o, &stage_stats);
        Object::assign(&ts, &stage_times);
        set(&o, "timeS", ts);
        let refine = t.init + t.surface + t.cell_scan + t.volume;
        set(&o, "refineS", refine);
        set(&o, "totalS", refine + domain_s + optimize_s);
        set(&o, "verticesPerS", m.num_vertices() as f64 / refine.max(1e-12));
        set(&o, "minDihedralDeg", num(q.min_dihedral_deg));
        set(&o, "maxDihedralDeg", num(q.max_dihedral_deg));
        set(&o, "dihedralLt5", q.dihedral_lt_5 as f64);
        set(&o, "dihedralLt10", q.dihedral_lt_10 as f64);
        set(&o, "fixedSlivers", crate::optimize::quality::mesh_fixed_slivers(m) as f64);
        // Every optimization stage keeps the Delaunay (regular) triangulation (issue 22).
        set(&o, "delaunay", true);
        set(&o, "minFacetAngleDeg", num(q.min_facet_angle_deg));
        let hist = js_sys::Array::new();
        for h in q.dihedral_histogram {
            hist.push(&(h as f64).into());
        }
        set(&o, "dihedralHistogram", hist);
        set(&o, "corners", m.num_corners() as f64);
        set(&o, "featureEdges", m.num_feature_edges() as f64);
        set(&o, "polylines", self.polylines as f64);
        set(&o, "wasmMemoryMb", wasm_memory_mb());
        set(&o, "complete", complete);
        // As the CLI's `volume_mismatch`: the mesh's volume differs from the domain's.
        let w = match &self.inner {
            Some(m) => m.warnings(),
            None => &self.warnings,
        };
        set(&o, "volumeMismatch", w.iter().any(|w| w.starts_with(crate::refine::verify::VOLUME_WARNING)));
        o.into()
    }

    /// The mesh as Medit `.mesh` bytes.
    #[wasm_bindgen(js_name = toMedit)]
    pub fn to_medit(&mut self) -> Vec<u8> {
        to_bytes(|w| crate::io::medit::write_medit(w, self.mesh()))
    }

    /// The mesh as `.vtu` bytes.
    #[wasm_bindgen(js_name = toVtu)]
    pub fn to_vtu(&mut self) -> Vec<u8> {
        to_bytes(|w| crate::io::vtu::write_vtu(w, self.mesh()))
    }

    /// The surface as `.off` bytes.
    #[wasm_bindgen(js_name = toOff)]
    pub fn to_off(&mut self) -> Vec<u8> {
        to_bytes(|w| crate::io::off::write_off(w, self.mesh()))
    }

    /// The surface as binary `.stl` bytes.
    #[wasm_bindgen(js_name = toStl)]
    pub fn to_stl(&mut self) -> Vec<u8> {
        to_bytes(|w| crate::io::off::write_stl(w, self.mesh()))
    }

    /// The mesh as Gmsh MSH 4.1 bytes (`binary`: the binary variant).
    #[wasm_bindgen(js_name = toMsh)]
    pub fn to_msh(&mut self, binary: bool) -> Vec<u8> {
        to_bytes(|w| crate::io::msh::write_msh(w, self.mesh(), binary))
    }
}

/// The bytes a writer writes, for the `Mesher`'s own writers (tests compare them with the
/// result's).
fn to_bytes(f: impl FnOnce(&mut Vec<u8>) -> std::io::Result<()>) -> Vec<u8> {
    let mut v = Vec::new();
    let _ = f(&mut v); // writing into a Vec cannot fail
    v
}

/// Output chunks: each write becomes a new `Uint8Array` (the writers hand over 64 KiB at a
/// time), so the file never exists whole in wasm memory.
struct JsChunks(js_sys::Array);

impl std::io::Write for JsChunks {
    fn write(&mut self, b: &[u8]) -> std::io::Result<usize> {
        self.0.push(&js_sys::Uint8Array::from(b));
        Ok(b.len())
    }

    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

/// A typed array property of `o` copied into wasm memory; empty when `needed` is false.
fn array_of<T: Default + Clone>(o: &JsValue, key: &str, needed: bool, to_vec: impl Fn(&JsValue) -> Option<Vec<T>>) -> Result<Vec<T>, JsFailure> {
    if !needed {
        return Ok(Vec::new());
    }
    to_vec(&get(o, key))
        .ok_or_else(|| JsFailure::new(crate::error::ErrorCode::InvalidInput, format!("mesh.{key} must be a typed array (the result's {key})")))
}

/// Writes a mesh given as the result's typed arrays (`{ positions, vertexDimensions,
/// tetrahedra, tetrahedronLabels, triangles, triangleSubdomains, triangleLabels }`, e.g. a
/// `MeshResult`) in `format` (`"mesh"`, `"vtu"`, `"off"`, `"stl"`, `"msh"`; `binary` for
/// MSH) and returns the file as an array of `Uint8Array` chunks, in order. Stateless: the
/// arrays a format needs (OFF and STL: positions and triangles only) are copied into wasm
/// memory for the call and freed after it; the file itself is streamed out in 64 KiB chunks.
///
/// # Errors
/// A JavaScript `Error` for an unknown format, a missing array, or arrays that disagree
/// (strides, lengths, indices), naming the first problem.
#[wasm_bindgen(js_name = meshFile)]
pub fn mesh_file(mesh: JsValue, format: &str, binary: bool) -> Result<js_sys::Array, JsFailure> {
    use crate::io::{medit, msh, off, vtu};
    let surface = matches!(format, "off" | "stl");
    if !matches!(format, "mesh" | "vtu" | "msh" | "off" | "stl") {
        return Err(JsFailure::option(format!("unknown mesh file format '{format}' (known: mesh, vtu, msh, off, stl)")));
    }
    if !mesh.is_object() {
        return Err(JsFailure::new(crate::error::ErrorCode::InvalidInput, "meshFile(mesh, format): mesh must be an object with the result's typed arrays"));
    }
    let f64s = |v: &JsValue| v.dyn_ref::<js_sys::Float64Array>().map(|a| a.to_vec());
    let u8s = |v: &JsValue| v.dyn_ref::<js_sys::Uint8Array>().map(|a| a.to_vec());
    let u32s = |v: &JsValue| v.dyn_ref::<js_sys::Uint32Array>().map(|a| a.to_vec());
    let i32s = |v: &JsValue| v.dyn_ref::<js_sys::Int32Array>().map(|a| a.to_vec());
    let m = Mesh {
        positions: array_of(&mesh, "positions", true, f64s)?,
        vertex_dimensions: array_of(&mesh, "vertexDimensions", !surface, u8s)?,
        tetrahedra: array_of(&mesh, "tetrahedra", !surface, u32s)?,
        tetrahedron_labels: array_of(&mesh, "tetrahedronLabels", !surface, i32s)?,
        triangles: array_of(&mesh, "triangles", true, u32s)?,
        triangle_subdomains: array_of(&mesh, "triangleSubdomains", !surface, i32s)?,
        triangle_labels: array_of(&mesh, "triangleLabels", !surface, i32s)?,
        // Optional: results without features may not carry them.
        feature_edges: if surface || get(&mesh, "featureEdges").is_undefined() { Vec::new() } else { array_of(&mesh, "featureEdges", true, u32s)? },
        edge_labels: if surface || get(&mesh, "edgeLabels").is_undefined() { Vec::new() } else { array_of(&mesh, "edgeLabels", true, i32s)? },
    };
    crate::io::check_mesh(&m, surface).map_err(|e| JsFailure::new(crate::error::ErrorCode::InvalidInput, format!("meshFile: {e}")))?;
    let mut out = JsChunks(js_sys::Array::new());
    let r = match format {
        "mesh" => medit::write_medit(&mut out, &m),
        "vtu" => vtu::write_vtu(&mut out, &m),
        "msh" => msh::write_msh(&mut out, &m, binary),
        "off" => off::write_off(&mut out, &m),
        _ => off::write_stl(&mut out, &m),
    };
    r.map_err(|e| JsFailure::new(crate::error::ErrorCode::Internal, e.to_string()))?;
    Ok(out.0)
}

/// Size of this module's wasm memory in MiB.
#[wasm_bindgen(js_name = wasmMemoryMb)]
pub fn wasm_memory_mb() -> f64 {
    let mem: js_sys::WebAssembly::Memory = wasm_bindgen::memory().unchecked_into();
    let buf: js_sys::ArrayBuffer = mem.buffer().unchecked_into();
    buf.byte_length() as f64 / (1024.0 * 1024.0)
}

/// Triangulates `n` random points in the unit cube (the CLI's `delaunay --random N` input,
/// identical for the same seed), in bulk or one by one in random order, and returns
/// `{ points, vertices, cells, hidden, duplicates, seconds, pointsPerS }` (the benchmark of
/// the triangulation in wasm). `weighted` draws random weights as the CLI's `--weights`.
#[wasm_bindgen(js_name = triangulateRandom)]
pub fn triangulate_random(n: u32, incremental: bool, weighted: bool, seed: u32) -> Result<JsValue, JsFailure> {
    use crate::delaunay::{random_order, random_points, Triangulation};
    let n = n as usize;
    let (pts, wts) = random_points(n, seed as u64, weighted);
    let w = weighted.then_some(wts.as_slice());
    let t0 = crate::sys::now_seconds();
    let t = if incremental {
        Triangulation::build_in_order(&pts, w, &random_order(n, seed as u64))
    } else {
        Triangulation::bulk(&pts, w, seed as u64)
    }
    .map_err(|e| JsFailure::new(e.code(), e.to_string()))?;
    let s = crate::sys::now_seconds() - t0;
    let o = Object::new();
    set(&o, "points", n as f64);
    set(&o, "vertices", t.num_vertices() as f64);
    set(&o, "cells", t.num_finite_cells() as f64);
    set(&o, "hidden", t.num_hidden() as f64);
    set(&o, "duplicates", t.num_duplicates() as f64);
    set(&o, "seconds", s);
    set(&o, "pointsPerS", n as f64 / s.max(1e-12));
    set(&o, "wasmMemoryMb", wasm_memory_mb());
    Ok(o.into())
}
