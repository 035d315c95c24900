//! WebAssembly bindings (wasm-bindgen): a thin layer that converts options, forwards to the
//! library and returns typed arrays. No algorithm lives here.
//!
//! Ownership: a [`WasmMesher`] (JavaScript class `Mesher`) owns its triangulation inside the
//! wasm memory; call `free()` when done with it (the npm package's worker does). Arrays
//! returned by its accessors are copies in JavaScript memory, owned by the caller.

pub mod domain;
mod optimize;

use crate::criteria::{Criteria, SizingField};
use crate::domain::labeled::{Bounds, DEFAULT_RELATIVE_ERROR};
use crate::domain::{Domain, DomainError};
use crate::geometry::DVec3;
use crate::mesh::Mesh;
use crate::refine::{MeshError, MeshOptions, Mesher, Phase};
use js_sys::{Function, Object, Reflect};
use serde::Deserialize;
use wasm_bindgen::prelude::*;

#[wasm_bindgen(start)]
fn start() {
    console_error_panic_hook::set_once();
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

/// A size criterion: a number, or `{ default, bySubdomain: { "1": size, ... } }`.
#[derive(Deserialize)]
#[serde(untagged)]
enum SizeJs {
    Constant(f64),
    PerSubdomain {
        default: f64,
        #[serde(rename = "bySubdomain")]
        by_subdomain: std::collections::BTreeMap<String, f64>,
    },
}

#[derive(Deserialize, Default)]
#[serde(rename_all = "camelCase", deny_unknown_fields)]
struct CriteriaJs {
    facet_angle: Option<f64>,
    facet_size: Option<SizeJs>,
    facet_distance: Option<SizeJs>,
    cell_radius_edge_ratio: Option<f64>,
    cell_size: Option<SizeJs>,
}

#[derive(Deserialize)]
#[serde(rename_all = "camelCase", deny_unknown_fields)]
struct OptionsJs {
    /// Read separately (it holds functions); accepted here so that unknown keys are errors.
    #[serde(default)]
    #[allow(dead_code)]
    domain: serde::de::IgnoredAny,
    #[serde(default)]
    criteria: CriteriaJs,
    #[serde(default)]
    seed: Option<f64>,
    #[serde(default)]
    surface_only: bool,
    #[serde(default)]
    max_vertices: Option<f64>,
    #[serde(default)]
    time_limit: Option<f64>,
    #[serde(default)]
    relative_error_bound: Option<f64>,
    /// Read separately (stage options: booleans or objects).
    #[serde(default)]
    #[allow(dead_code)]
    optimize: serde::de::IgnoredAny,
}

fn size_field(s: Option<SizeJs>, name: &str) -> Result<Option<SizingField>, JsError> {
    Ok(match s {
        None => None,
        Some(SizeJs::Constant(x)) => Some(SizingField::Constant(x)),
        Some(SizeJs::PerSubdomain { default, by_subdomain }) => {
            let mut values = Vec::new();
            for (k, v) in by_subdomain {
                let l: i32 = k
                    .parse()
                    .map_err(|_| JsError::new(&format!("criteria.{name}.bySubdomain: '{k}' is not a subdomain number")))?;
                values.push((l, v));
            }
            Some(SizingField::PerSubdomain { values, default })
        }
    })
}

fn get(o: &JsValue, k: &str) -> JsValue {
    Reflect::get(o, &k.into()).unwrap_or(JsValue::UNDEFINED)
}

fn bounds_of(d: &JsValue) -> Result<Bounds, JsError> {
    let r = get(d, "boundingRadius");
    let Some(radius) = r.as_f64() else {
        return Err(JsError::new("domain.boundingRadius is required: the radius of a sphere that contains the object"));
    };
    let c = get(d, "center");
    let center = if c.is_undefined() || c.is_null() {
        DVec3::ZERO
    } else {
        let a = js_sys::Array::from(&c);
        let f = |i| a.get(i).as_f64();
        match (f(0), f(1), f(2)) {
            (Some(x), Some(y), Some(z)) => DVec3::new(x, y, z),
            _ => return Err(JsError::new("domain.center must be [x, y, z]")),
        }
    };
    Ok(Bounds::Sphere { center, radius })
}

/// Unknown keys are errors (a misspelt criterion must not be silently ignored).
fn check_keys(o: &JsValue, what: &str, allowed: &[&str]) -> Result<(), JsError> {
    if !o.is_object() {
        return Err(JsError::new(&format!("{what} must be an object")));
    }
    for k in Object::keys(o.unchecked_ref::<Object>()).iter() {
        let k = k.as_string().unwrap_or_default();
        if !allowed.contains(&k.as_str()) {
            return Err(JsError::new(&format!(
                "unknown key {what}.{k} (known: {})",
                allowed.join(", ")
            )));
        }
    }
    Ok(())
}

/// Criterion names as the JavaScript API spells them (messages from the core use CGAL's
/// snake_case names).
fn js_names(s: &str) -> String {
    let mut s = s.to_string();
    for (a, b) in [
        ("cell_radius_edge_ratio", "cellRadiusEdgeRatio"),
        ("facet_distance", "facetDistance"),
        ("facet_angle", "facetAngle"),
        ("facet_size", "facetSize"),
        ("cell_size", "cellSize"),
        ("max_vertices", "maxVertices"),
        ("time_limit", "timeLimit"),
    ] {
        s = s.replace(a, b);
    }
    s
}

fn domain_error(e: DomainError) -> JsError {
    JsError::new(&e.message)
}

/// Builds the domain described by `options.domain`.
fn make_domain(d: &JsValue, rel: f64) -> Result<Box<dyn Domain>, JsError> {
    if !d.is_object() {
        return Err(JsError::new(
            "options.domain is required: { implicit: NAME }, { function, boundingRadius }, { batch, boundingRadius }, \
             { label, boundingRadius }, { labelBatch, boundingRadius } or { oracle }",
        ));
    }
    let name = get(d, "implicit");
    if let Some(n) = name.as_string() {
        return crate::domain::implicit::builtin(&n, Some(rel)).map_err(domain_error);
    }
    for (key, kind) in [("function", 0), ("label", 1), ("batch", 2), ("labelBatch", 3)] {
        let f = get(d, key);
        if f.is_undefined() {
            continue;
        }
        let Some(f) = f.dyn_ref::<Function>().cloned() else {
            return Err(JsError::new(&format!("domain.{key} must be a function")));
        };
        let b = bounds_of(d)?;
        return match kind {
            0 => domain::function_domain(f, b, rel),
            1 => domain::label_domain(f, b, rel),
            2 => domain::batch_domain(f, false, b, rel),
            _ => domain::batch_domain(f, true, b, rel),
        }
        .map_err(domain_error);
    }
    let o = get(d, "oracle");
    if o.is_object() {
        return Ok(Box::new(domain::OracleDomain::new(&o, rel).map_err(domain_error)?));
    }
    for key in ["source", "module"] {
        if !get(d, key).is_undefined() {
            return Err(JsError::new(&format!(
                "domain.{key} is handled by the JavaScript package (it compiles or imports the function); \
                 pass a function to this low-level binding"
            )));
        }
    }
    let surf = get(d, "surface");
    if !surf.is_undefined() {
        return surface_domain(d, &surf, rel);
    }
    let img = get(d, "image");
    if !img.is_undefined() {
        return image_domain(d, &img, rel);
    }
    Err(JsError::new("options.domain has none of: implicit, function, batch, label, labelBatch, oracle"))
}

/// File bytes from a `Uint8Array`, an `ArrayBuffer` or a typed-array view.
fn bytes_of(v: &JsValue, what: &str) -> Result<Vec<u8>, JsError> {
    if let Some(a) = v.dyn_ref::<js_sys::Uint8Array>() {
        return Ok(a.to_vec());
    }
    if let Some(b) = v.dyn_ref::<js_sys::ArrayBuffer>() {
        return Ok(js_sys::Uint8Array::new(b).to_vec());
    }
    if js_sys::ArrayBuffer::is_view(v) {
        let buf = get(v, "buffer");
        let off = get(v, "byteOffset").as_f64().unwrap_or(0.0) as u32;
        let len = get(v, "byteLength").as_f64().unwrap_or(0.0) as u32;
        if let Some(b) = buf.dyn_ref::<js_sys::ArrayBuffer>() {
            return Ok(js_sys::Uint8Array::new_with_byte_offset_and_length(b, off, len).to_vec());
        }
    }
    Err(JsError::new(&format!("domain.{what} must be the file's bytes (Uint8Array or ArrayBuffer)")))
}

/// `{ surface: bytes, format?, name?, acceptDefects?, weld? }`: a closed triangle surface.
fn surface_domain(d: &JsValue, bytes: &JsValue, _rel: f64) -> Result<Box<dyn Domain>, JsError> {
    use crate::io::readers::{read_surface, weld, SurfaceFormat};
    let b = bytes_of(bytes, "surface")?;
    let name = get(d, "name").as_string().unwrap_or_else(|| "the surface".into());
    let format = match get(d, "format").as_string() {
        None => SurfaceFormat::from_file_name(&name),
        Some(f) => Some(SurfaceFormat::from_file_name(&format!("x.{}", f.to_ascii_lowercase())).ok_or_else(|| {
            JsError::new(&format!("domain.format '{f}' is not a surface format (off, stl, obj, ply)"))
        })?),
    };
    let mut mesh = read_surface(&b, format).map_err(|e| JsError::new(&format!("{name}: {e}")))?;
    drop(b);
    if let Some(w) = get(d, "weld").as_f64() {
        if !(w.is_finite() && w >= 0.0) {
            return Err(JsError::new("domain.weld must be a non-negative length"));
        }
        mesh = weld(&mesh, w);
    }
    let accept = get(d, "acceptDefects").as_bool().unwrap_or(false);
    let dom = crate::domain::polyhedral::PolyhedralDomain::new(mesh, accept, &name)
        .map_err(|e| JsError::new(&e.message.replace("--accept-defects", "acceptDefects: true")))?;
    Ok(Box::new(dom))
}

/// `{ image: bytes, format?, name?, iso?, inside?, labelInterpolation? }`: a 3D image.
fn image_domain(d: &JsValue, bytes: &JsValue, rel: f64) -> Result<Box<dyn Domain>, JsError> {
    use crate::domain::image::{grey_image_domain, labeled_image_domain, Inside, LabelInterpolation};
    use crate::io::readers::{read_image, ImageFormat};
    let b = bytes_of(bytes, "image")?;
    let name = get(d, "name").as_string().unwrap_or_else(|| "the image".into());
    let format = match get(d, "format").as_string() {
        None => ImageFormat::from_file_name(&name),
        Some(f) => Some(ImageFormat::from_file_name(&format!("x.{}", f.to_ascii_lowercase())).ok_or_else(|| {
            JsError::new(&format!("domain.format '{f}' is not an image format (inr, nrrd)"))
        })?),
    };
    let img = read_image(&b, format).map_err(|e| JsError::new(&format!("{name}: {e}")))?;
    drop(b);
    let img = std::sync::Arc::new(img);
    let r = match get(d, "iso").as_f64() {
        Some(iso) => {
            let side = match get(d, "inside").as_string().as_deref() {
                None | Some("above") => Inside::Above,
                Some("below") => Inside::Below,
                Some(x) => return Err(JsError::new(&format!("domain.inside must be 'above' or 'below', got '{x}'"))),
            };
            grey_image_domain(img, iso, side, rel, name.clone())
        }
        None => {
            let interp = match get(d, "labelInterpolation").as_string().as_deref() {
                None | Some("smooth") => LabelInterpolation::Smooth,
                Some("nearest") => LabelInterpolation::Nearest,
                Some(x) => return Err(JsError::new(&format!("domain.labelInterpolation must be 'nearest' or 'smooth', got '{x}'"))),
            };
            labeled_image_domain(img, interp, rel, name.clone())
        }
    };
    r.map_err(|e| JsError::new(&format!("{name}: {}", e.message)))
}

/// A meshing run, stepped from JavaScript. JavaScript name: `Mesher`.
#[wasm_bindgen(js_name = Mesher)]
pub struct WasmMesher {
    inner: optimize::Run,
    mesh: Option<Mesh>,
    domain_s: f64,
    surface_only: bool,
    stopped: Option<String>,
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

#[wasm_bindgen(js_class = Mesher)]
impl WasmMesher {
    /// Creates a run from an options object `{ domain, criteria, seed, surfaceOnly,
    /// maxVertices, timeLimit, relativeErrorBound }` (see the package's README).
    ///
    /// # Errors
    /// A JavaScript `Error` naming the invalid option.
    #[wasm_bindgen(constructor)]
    pub fn new(options: JsValue) -> Result<WasmMesher, JsError> {
        check_keys(&options, "options", &["domain", "criteria", "seed", "surfaceOnly", "maxVertices", "timeLimit", "relativeErrorBound", "optimize"])?;
        let criteria = get(&options, "criteria");
        if criteria.is_object() {
            check_keys(&criteria, "criteria", &["facetAngle", "facetSize", "facetDistance", "cellRadiusEdgeRatio", "cellSize"])?;
        }
        let opts: OptionsJs = serde_wasm_bindgen::from_value(options.clone()).map_err(|e| JsError::new(&format!("invalid options: {e}")))?;
        let rel = opts.relative_error_bound.unwrap_or(DEFAULT_RELATIVE_ERROR);
        let t0 = crate::sys::now_seconds();
        let domain = make_domain(&get(&options, "domain"), rel)?;
        let domain_s = crate::sys::now_seconds() - t0;
        let c = opts.criteria;
        let criteria = Criteria {
            facet_angle: c.facet_angle,
            facet_size: size_field(c.facet_size, "facetSize")?,
            facet_distance: size_field(c.facet_distance, "facetDistance")?,
            cell_radius_edge_ratio: c.cell_radius_edge_ratio,
            cell_size: size_field(c.cell_size, "cellSize")?,
        };
        let count = |x: Option<f64>, name: &str| -> Result<Option<usize>, JsError> {
            match x {
                None => Ok(None),
                Some(v) if v.is_finite() && v >= 0.0 && v.fract() == 0.0 => Ok(Some(v as usize)),
                Some(v) => Err(JsError::new(&format!("{name} must be a non-negative integer, got {v}"))),
            }
        };
        let seed = count(opts.seed, "seed")?.unwrap_or(0) as u64;
        let optimize = optimize::options(&options, seed)?;
        let max_vertices = count(opts.max_vertices, "maxVertices")?;
        if let Some(t) = opts.time_limit {
            if !(t.is_finite() && t > 0.0) {
                return Err(JsError::new(&format!("timeLimit must be a positive number of seconds, got {t}")));
            }
        }
        let options = MeshOptions {
            surface_only: opts.surface_only,
            seed,
            max_vertices,
            time_limit: opts.time_limit,
            ..Default::default()
        };
        let inner = Mesher::new(domain, criteria, options).map_err(|e| JsError::new(&js_names(&e.to_string())))?;
        let inner = optimize::Run::new(inner, optimize);
        Ok(WasmMesher {
            inner,
            mesh: None,
            domain_s,
            surface_only: opts.surface_only,
            stopped: None,
        })
    }

    /// Warnings (criteria that may not terminate, default sizes used).
    pub fn warnings(&self) -> Vec<String> {
        self.inner.warnings().iter().map(|w| js_names(w)).collect()
    }

    /// Does up to `maxInsertions` insertions and returns `{ phase, vertices, facets, cells,
    /// queueFacets, queueCells, elapsedS, done, budgetExceeded? }`. A budget stop is not an
    /// exception: `budgetExceeded` holds its message and the partial mesh stays readable.
    ///
    /// # Errors
    /// A JavaScript `Error` when the domain's callback failed (its message names it).
    pub fn step(&mut self, max_insertions: u32) -> Result<JsValue, JsError> {
        self.mesh = None;
        let r = self.inner.step(max_insertions.max(1) as usize);
        let p = self.inner.progress();
        let finished = self.inner.finished();
        let o = Object::new();
        set(&o, "phase", phase_name(p.phase));
        set(&o, "vertices", p.vertices as f64);
        set(&o, "facets", p.facets as f64);
        set(&o, "cells", p.cells as f64);
        set(&o, "queueFacets", p.queue_facets as f64);
        set(&o, "queueCells", p.queue_cells as f64);
        set(&o, "elapsedS", p.elapsed_s);
        match r {
            Ok(()) => {
                set(&o, "done", finished);
                self.inner.decorate_progress(&o);
            }
            Err(e @ (MeshError::MaxVertices { .. } | MeshError::TimeLimit { .. })) => {
                let m = e.to_string();
                set(&o, "done", true);
                set(&o, "budgetExceeded", m.clone());
                self.stopped = Some(m);
            }
            Err(e) => return Err(JsError::new(&e.to_string())),
        }
        Ok(o.into())
    }

    fn mesh(&mut self) -> &Mesh {
        if self.mesh.is_none() {
            self.mesh = Some(self.inner.mesh());
        }
        self.mesh.as_ref().unwrap()
    }

    /// Vertex coordinates, stride 3.
    pub fn positions(&mut self) -> Vec<f64> {
        self.mesh().positions.clone()
    }

    /// Vertex dimensions (2 surface, 3 volume).
    #[wasm_bindgen(js_name = vertexDimensions)]
    pub fn vertex_dimensions(&mut self) -> Vec<u8> {
        self.mesh().vertex_dimensions.clone()
    }

    /// Tetrahedra, stride 4.
    pub fn tetrahedra(&mut self) -> Vec<u32> {
        self.mesh().tetrahedra.clone()
    }

    /// Subdomain per tetrahedron.
    #[wasm_bindgen(js_name = tetrahedronLabels)]
    pub fn tetrahedron_labels(&mut self) -> Vec<i32> {
        self.mesh().tetrahedron_labels.clone()
    }

    /// Boundary and interface triangles, stride 3.
    pub fn triangles(&mut self) -> Vec<u32> {
        self.mesh().triangles.clone()
    }

    /// Subdomains on both sides of each triangle, stride 2.
    #[wasm_bindgen(js_name = triangleSubdomains)]
    pub fn triangle_subdomains(&mut self) -> Vec<i32> {
        self.mesh().triangle_subdomains.clone()
    }

    /// Patch id per triangle.
    #[wasm_bindgen(js_name = triangleLabels)]
    pub fn triangle_labels(&mut self) -> Vec<i32> {
        self.mesh().triangle_labels.clone()
    }

    /// Statistics with the CLI's `--stats` keys in camelCase (`wasmMemoryMb` in place of
    /// RSS).
    pub fn stats(&mut self) -> JsValue {
        let t = self.inner.phase_times();
        let domain_s = self.domain_s;
        let surface_only = self.surface_only;
        let m = self.mesh().clone();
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
        let optimize_s = self.inner.decorate_stats(&o, &ts);
        set(&o, "timeS", ts);
        let refine = t.init + t.surface + t.cell_scan + t.volume;
        set(&o, "refineS", refine);
        set(&o, "totalS", refine + domain_s + optimize_s);
        set(&o, "verticesPerS", m.num_vertices() as f64 / refine.max(1e-12));
        set(&o, "minDihedralDeg", num(q.min_dihedral_deg));
        set(&o, "maxDihedralDeg", num(q.max_dihedral_deg));
        set(&o, "dihedralLt5", q.dihedral_lt_5 as f64);
        set(&o, "dihedralLt10", q.dihedral_lt_10 as f64);
        set(&o, "minFacetAngleDeg", num(q.min_facet_angle_deg));
        let hist = js_sys::Array::new();
        for h in q.dihedral_histogram {
            hist.push(&(h as f64).into());
        }
        set(&o, "dihedralHistogram", hist);
        set(&o, "wasmMemoryMb", wasm_memory_mb());
        set(&o, "complete", self.stopped.is_none() && self.inner.phase() == Phase::Done);
        o.into()
    }

    /// The mesh as Medit `.mesh` bytes.
    #[wasm_bindgen(js_name = toMedit)]
    pub fn to_medit(&mut self) -> Vec<u8> {
        crate::io::medit::mesh_to_medit(self.mesh()).into_bytes()
    }

    /// The mesh as `.vtu` bytes.
    #[wasm_bindgen(js_name = toVtu)]
    pub fn to_vtu(&mut self) -> Vec<u8> {
        crate::io::vtu::mesh_to_vtu(self.mesh()).into_bytes()
    }

    /// The surface as `.off` bytes.
    #[wasm_bindgen(js_name = toOff)]
    pub fn to_off(&mut self) -> Vec<u8> {
        crate::io::off::mesh_to_off(self.mesh()).into_bytes()
    }

    /// The surface as binary `.stl` bytes.
    #[wasm_bindgen(js_name = toStl)]
    pub fn to_stl(&mut self) -> Vec<u8> {
        crate::io::off::mesh_to_stl(self.mesh())
    }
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
pub fn triangulate_random(n: u32, incremental: bool, weighted: bool, seed: u32) -> Result<JsValue, JsError> {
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
    .map_err(|e| JsError::new(&e.to_string()))?;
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
