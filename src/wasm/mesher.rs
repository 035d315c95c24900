//! The JavaScript `Mesher`: a thin driver of the library's pipeline.

use super::errors::JsFailure;
use super::files::to_bytes;
use super::js::{check_keys, get, set};
use super::names::{js_names, phase_name};
use super::options::{features_option, make_domain, OptionsJs, DEFAULT_MAX_MEMORY_MB};
use super::{inputs, loaded, optimize, sizing, wasm_memory_mb};
use crate::domain::labeled::DEFAULT_RELATIVE_ERROR;
use crate::mesh::Mesh;
use crate::pipeline::{Pipeline, PipelineError, StageKind, Stop};
use crate::refine::{MeshError, MeshOptions, Phase};
use crate::warning::{Warning, WarningKind};
use js_sys::Object;
use wasm_bindgen::prelude::*;

/// The longest a step of initialization runs JavaScript callbacks before it returns to the
/// caller (and its loop to the event loop): seconds.
const INIT_SLICE_S: f64 = 0.1;

/// A meshing run, stepped from JavaScript. JavaScript name: `Mesher`. A thin driver of the
/// library's [`Pipeline`]: it converts options, steps the pipeline in slices and converts
/// the results.
#[wasm_bindgen(js_name = Mesher)]
pub struct WasmMesher {
    /// The run. When it finishes (done or stopped by a budget) its mesh is extracted with
    /// [`Pipeline::take_mesh`], which frees the complex after the extraction (the queues and
    /// the domain are freed before: wasm memory never shrinks, so what matters is the peak).
    pipeline: Pipeline,
    /// The mesh of the current complex, extracted once per step (the accessors copy from it).
    mesh: Option<Mesh>,
    /// Polylines (feature curves) protected.
    polylines: usize,
    domain_s: f64,
    /// Where JavaScript sizing functions record a failure (checked after every step).
    sizing_failure: sizing::FailureSlot,
    /// The error that stopped the run: later steps fail with it again.
    failed: Option<JsFailure>,
    /// The domain builder's warnings (e.g. defects accepted), before the pipeline's.
    domain_warnings: Vec<Warning>,
    /// Names of patches and subdomains the input gives (the domain's).
    names: (crate::model::PatchNames, crate::model::PatchNames),
}

/// Milliseconds of optimization per `step()` call (the stages' work per vertex varies too
/// much for a count to make a good budget).
const OPTIMIZE_SLICE_MS: f64 = 25.0;

/// `{ phase, vertices, facets, cells, queueFacets, queueCells, elapsedS }` (the caller adds
/// `done` and `budgetExceeded`).
pub(crate) fn progress_object(p: &crate::refine::Progress) -> Object {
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
            &["domain", "criteria", "seed", "surfaceOnly", "maxVertices", "timeLimit", "maxMemoryMb", "relativeErrorBound", "features", "manifold", "optimize", "order"],
        )?;
        let order = order_option(&get(&options, "order"))?;
        // A loaded domain (`{ loaded: id }`, see `loaded`) comes with its features.
        let mut loaded = loaded::run_domain(&options)?;
        let loaded_s = loaded.as_ref().map(|l| l.domain_s);
        let (detect, polylines) = match &mut loaded {
            Some(l) => (None, l.features.take()),
            None => features_option(&get(&options, "features"))?,
        };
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
        // Feature sizes without features would be silently ignored (a surface's face borders
        // are known once it is read: checked below).
        let edge_given = [("edgeSize", criteria.edge_size.is_some()), ("edgeDistance", criteria.edge_distance.is_some()), ("edgeMinSize", criteria.edge_min_size.is_some())];
        if detect.is_none() && polylines.is_none() && get(&get(&options, "domain"), "surface").is_undefined() {
            if let Some((k, _)) = edge_given.iter().find(|g| g.1) {
                return Err(JsFailure::option(format!(
                    "criteria.{k} applies to protected features, and there are none: give features: true (a surface \
                     domain's creases) or features: {{ polylines }}, or remove criteria.{k}"
                )));
            }
        }
        let t0 = crate::sys::now_seconds();
        let face_borders = inputs::face_borders_option(&get(&options, "features"))?;
        let (domain, built_warnings, detected) = match loaded {
            Some(l) => (l.domain, l.warnings, None),
            None => make_domain(&get(&options, "domain"), rel, detect, face_borders)?,
        };
        let names = (domain.patch_names(), domain.subdomain_names());
        let mut domain_warnings: Vec<Warning> = built_warnings.into_iter().map(|w| Warning::new(WarningKind::Domain, w)).collect();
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
            domain_warnings.extend(crate::refine::verify::surface_only_ignores(&given).map(|w| Warning::new(WarningKind::IgnoredOptions, w)));
        }
        let mut graph = polylines;
        if let Some(d) = detected {
            match &mut graph {
                Some(g) => g.extend(d),
                None => graph = Some(d),
            }
        }
        if let (None, Some((k, _))) = (&graph, edge_given.iter().find(|g| g.1)) {
            return Err(JsFailure::option(format!(
                "criteria.{k} applies to protected features, and there are none: give features: true (the surface's creases), \
                 features: {{ polylines }} or face ids (surface.patches), or remove criteria.{k}"
            )));
        }
        let domain_s = loaded_s.unwrap_or(crate::sys::now_seconds() - t0);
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
        let optimize_options = optimize::options(&options, seed, opts.time_limit)?;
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
        let mut pipeline = Pipeline::new(domain, criteria, options, optimize_options).map_err(pipeline_error)?;
        // Initialization runs in slices of INIT_SLICE_S: a step returns to JavaScript then.
        pipeline.set_init_slice(Some(INIT_SLICE_S));
        pipeline.set_order(order);
        Ok(WasmMesher { pipeline, mesh: None, polylines, domain_s, sizing_failure, failed: None, domain_warnings, names })
    }

    /// Names of the patch ids the input names, `{ id: name }` (JavaScript `patchNames`).
    #[wasm_bindgen(js_name = patchNames)]
    pub fn patch_names(&self) -> JsValue {
        inputs::names_object(&self.names.0)
    }

    /// Names of the subdomains the input names, `{ id: name }` (JavaScript `subdomainNames`).
    #[wasm_bindgen(js_name = subdomainNames)]
    pub fn subdomain_names(&self) -> JsValue {
        inputs::names_object(&self.names.1)
    }

    /// Warnings (defects accepted, criteria that may not terminate, default sizes used).
    pub fn warnings(&self) -> Vec<String> {
        self.all_warnings().into_iter().map(|w| w.message).collect()
    }

    /// The kind of each warning of [`WasmMesher::warnings`], in the same order: stable codes
    /// (`"default_sizes"`, `"volume_mismatch"`, ...; see `crate::warning::WarningKind`).
    #[wasm_bindgen(js_name = warningKinds)]
    pub fn warning_kinds(&self) -> Vec<String> {
        self.all_warnings().into_iter().map(|w| w.kind.code().to_string()).collect()
    }

    fn all_warnings(&self) -> Vec<Warning> {
        let run = self.pipeline.warnings().into_iter().map(|w| w.renamed(js_names));
        self.domain_warnings.iter().cloned().chain(run).collect()
    }

    /// Does up to `maxInsertions` insertions (while optimizing: about 25 ms of work) and
    /// returns `{ phase, vertices, facets, cells, queueFacets, queueCells, elapsedS, done,
    /// budgetExceeded? }` (while optimizing also `stage`, `stageIndex`, `stages`). A budget
    /// stop is not an exception: `budgetExceeded` holds its message and the partial mesh
    /// stays readable.
    ///
    /// # Errors
    /// A JavaScript `Error` with a `code` when a callback failed (its message names it: the
    /// domain's, or a sizing function, whose `details` give the criterion and the point), or
    /// the run cannot go on. After an error, every later call fails with the same error.
    pub fn step(&mut self, max_insertions: u32) -> Result<JsValue, JsFailure> {
        if let Some(f) = &self.failed {
            return Err(f.clone());
        }
        let before = self.pipeline.progress();
        if before.done {
            return Ok(self.progress_js(&before).into());
        }
        self.mesh = None;
        let r = if before.stage == StageKind::Optimize {
            let t0 = crate::sys::now_seconds();
            loop {
                match self.pipeline.step(8) {
                    Ok(p) if !p.done && (crate::sys::now_seconds() - t0) * 1000.0 < OPTIMIZE_SLICE_MS => {}
                    r => break r,
                }
            }
        } else {
            self.pipeline.step(max_insertions.max(1) as usize)
        };
        if let Some(f) = self.sizing_failure.borrow_mut().take() {
            self.failed = Some(f.clone());
            return Err(f);
        }
        let p = match r {
            Ok(p) => p,
            Err(e) => {
                let f = pipeline_error(e);
                self.failed = Some(f.clone());
                return Err(f);
            }
        };
        if p.done {
            self.mesh = Some(self.pipeline.take_mesh());
        }
        Ok(self.progress_js(&p).into())
    }

    /// The progress object of `p`.
    fn progress_js(&self, p: &crate::pipeline::Progress) -> Object {
        let o = progress_object(&p.refine);
        set(&o, "done", p.done);
        if let Some(Stop::Budget(e)) = self.pipeline.stopped() {
            set(&o, "budgetExceeded", js_names(&e.to_string()));
        }
        match &p.optimize {
            Some(op) => {
                set(&o, "phase", "optimize");
                if let Some(s) = op.stage {
                    set(&o, "stage", s.name());
                }
                set(&o, "stageIndex", op.stage_index as f64);
                set(&o, "stages", op.stages as f64);
            }
            None => {
                let stats = self.pipeline.stage_stats();
                if let Some(last) = stats.last() {
                    set(&o, "stage", last.stage.name());
                    set(&o, "stageIndex", (stats.len() - 1) as f64);
                    set(&o, "stages", stats.len() as f64);
                }
            }
        }
        set(&o, "elapsedS", p.elapsed_s);
        o
    }

    /// The mesh of the current complex, extracted once per step (the accessors copy from it).
    fn mesh(&mut self) -> &Mesh {
        let pipeline = &self.pipeline;
        self.mesh.get_or_insert_with(|| pipeline.mesh())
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

    /// The element order of the result: 2 once the elevation stage ran (`order: 2` and a
    /// complete run), else 1 (a run stopped by a budget keeps its first-order mesh).
    pub fn order(&self) -> u8 {
        if self.pipeline.order2().is_some() {
            2
        } else {
            1
        }
    }

    /// The second-order nodes added to the vertices (numbered after them), stride 3; empty
    /// at order 1.
    #[wasm_bindgen(js_name = edgeNodes)]
    pub fn edge_nodes(&self) -> js_sys::Float64Array {
        js_sys::Float64Array::from(self.pipeline.order2().map_or(&[][..], |q| &q.edge_nodes[..]))
    }

    /// 10-node tetrahedra (Gmsh node order: corners, then the nodes of edges 01 12 02 03 23
    /// 13), stride 10, in the order of `tetrahedra`; empty at order 1.
    pub fn tetrahedra10(&self) -> js_sys::Uint32Array {
        js_sys::Uint32Array::from(self.pipeline.order2().map_or(&[][..], |q| &q.tetrahedra10[..]))
    }

    /// 6-node triangles (corners, then the nodes of edges 01 12 20), stride 6, in the order of
    /// `triangles`; empty at order 1.
    pub fn triangles6(&self) -> js_sys::Uint32Array {
        js_sys::Uint32Array::from(self.pipeline.order2().map_or(&[][..], |q| &q.triangles6[..]))
    }

    /// 3-node lines of the feature edges (ends, then the edge node), stride 3, in the order of
    /// `featureEdges`; empty at order 1.
    pub fn lines3(&self) -> js_sys::Uint32Array {
        js_sys::Uint32Array::from(self.pipeline.order2().map_or(&[][..], |q| &q.lines3[..]))
    }

    /// Boundary and feature edges the elevation left straight (0 at order 1).
    #[wasm_bindgen(js_name = straightEdges)]
    pub fn straight_edges(&self) -> u32 {
        self.pipeline.order2().map_or(0, |q| q.straight_edges as u32)
    }

    /// Statistics with the CLI's `--stats` keys in camelCase (`wasmMemoryMb` in place of
    /// RSS).
    pub fn stats(&mut self) -> JsValue {
        let (t, phase) = (self.pipeline.phase_times(), self.pipeline.refine_phase());
        let domain_s = self.domain_s;
        let surface_only = self.pipeline.surface_only();
        let complete = self.pipeline.stopped().is_none() && phase == Phase::Done;
        let (stage_stats, stage_times) = (Object::new(), Object::new());
        let optimize_s = optimize::decorate_stats(&self.pipeline, &stage_stats, &stage_times);
        let volume_mismatch = self.pipeline.has_warning(WarningKind::VolumeMismatch);
        let delaunay = self.pipeline.is_delaunay();
        let patch_names = self.names.0.clone();
        let elevated = self.pipeline.order2().map(|q| (q.num_edge_nodes(), q.straight_edges));
        let elevate_s = self.pipeline.elevate_seconds();
        let m: &Mesh = self.mesh();
        let q = m.quality();
        let o = Object::new();
        let num = |x: f64| if x.is_finite() { JsValue::from(x) } else { JsValue::NULL };
        set(&o, "vertices", m.num_vertices() as f64);
        set(&o, "boundaryFacets", m.num_triangles() as f64);
        set(&o, "cells", m.num_tetrahedra() as f64);
        set(&o, "subdomains", m.subdomains().len() as f64);
        set(&o, "patches", inputs::patch_stats_array(m, &patch_names));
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
        // As the CLI's `--order 2` keys (order, edge_nodes, straight_edges, elevate_s).
        set(&o, "order", if elevated.is_some() { 2.0 } else { 1.0 });
        if let Some((nodes, straight)) = elevated {
            set(&o, "edgeNodes", nodes as f64);
            set(&o, "straightEdges", straight as f64);
            set(&ts, "elevate", elevate_s);
        }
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
        // Is it still a Delaunay (regular) triangulation after the optimization stages?
        set(&o, "delaunay", delaunay);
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
        set(&o, "volumeMismatch", volume_mismatch);
        o.into()
    }

    /// The mesh and its second-order nodes, if the elevation stage ran.
    fn mesh_and_order2(&mut self) -> (&Mesh, Option<&crate::elevate::Order2>) {
        let pipeline = &self.pipeline;
        (self.mesh.get_or_insert_with(|| pipeline.mesh()), pipeline.order2())
    }

    /// The mesh as Medit `.mesh` bytes (`TetrahedraP2`, `TrianglesP2` at order 2).
    #[wasm_bindgen(js_name = toMedit)]
    pub fn to_medit(&mut self) -> Vec<u8> {
        match self.mesh_and_order2() {
            (m, Some(q)) => to_bytes(|w| crate::io::medit::write_medit_order2(w, m, q)),
            (m, None) => to_bytes(|w| crate::io::medit::write_medit(w, m)),
        }
    }

    /// The mesh as `.vtu` bytes (VTK types 24 and 22 at order 2).
    #[wasm_bindgen(js_name = toVtu)]
    pub fn to_vtu(&mut self) -> Vec<u8> {
        match self.mesh_and_order2() {
            (m, Some(q)) => to_bytes(|w| crate::io::vtu::write_vtu_order2(w, m, q)),
            (m, None) => to_bytes(|w| crate::io::vtu::write_vtu(w, m)),
        }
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

    /// The mesh as Gmsh MSH 4.1 bytes (`binary`: the binary variant; types 11, 9 and 8 at
    /// order 2).
    #[wasm_bindgen(js_name = toMsh)]
    pub fn to_msh(&mut self, binary: bool) -> Vec<u8> {
        match self.mesh_and_order2() {
            (m, Some(q)) => to_bytes(|w| crate::io::msh::write_msh_order2(w, m, q, binary)),
            (m, None) => to_bytes(|w| crate::io::msh::write_msh(w, m, binary)),
        }
    }
}

/// The `order` option: 1 (the default) or 2.
fn order_option(v: &JsValue) -> Result<u8, JsFailure> {
    if v.is_undefined() {
        return Ok(1);
    }
    match v.as_f64() {
        Some(x) if x == 1.0 || x == 2.0 => Ok(x as u8),
        _ => Err(JsFailure::option(format!(
            "options.order must be 1 or 2 (2: 10-node tetrahedra and 6-node triangles, their edge nodes on the surface), got {}",
            super::js::shown(v)
        ))),
    }
}

/// A pipeline error for JavaScript (see [`mesher_error`] and [`optimize::optimize_error`]).
pub(crate) fn pipeline_error(e: PipelineError) -> JsFailure {
    match e {
        PipelineError::Mesh(e) => mesher_error(&e),
        PipelineError::Optimize(e) => optimize::optimize_error(e),
    }
}

/// A refinement error for JavaScript: its code, and a criterion named as JavaScript names it.
pub(crate) fn mesher_error(e: &MeshError) -> JsFailure {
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
