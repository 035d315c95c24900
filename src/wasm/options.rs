//! The run's options as JavaScript gives them: the domain, its features, the bounding
//! sphere of callback domains.

use super::errors::JsFailure;
use super::js::{check_keys, get, shown};
use super::mesher::mesher_error;
use super::{domain, inputs};
use crate::input::{build_domain, Caller, DomainSpec};
use crate::domain::features::FeatureGraph;
use crate::domain::labeled::Bounds;
use crate::domain::{Domain, DomainError};
use crate::geometry::DVec3;
use crate::refine::MeshError;
use js_sys::{Array, Function};
use serde::Deserialize;
use wasm_bindgen::prelude::*;

#[derive(Deserialize)]
#[serde(rename_all = "camelCase", deny_unknown_fields)]
pub(crate) struct OptionsJs {
    /// Read separately (it holds functions); accepted here so that unknown keys are errors.
    #[serde(default)]
    #[allow(dead_code)]
    domain: serde::de::IgnoredAny,
    /// Read separately (it may hold sizing functions).
    #[serde(default)]
    #[allow(dead_code)]
    criteria: serde::de::IgnoredAny,
    #[serde(default)]
    pub(crate) seed: Option<f64>,
    #[serde(default)]
    pub(crate) surface_only: bool,
    #[serde(default)]
    pub(crate) max_vertices: Option<f64>,
    #[serde(default)]
    pub(crate) time_limit: Option<f64>,
    #[serde(default)]
    pub(crate) max_memory_mb: Option<f64>,
    #[serde(default)]
    pub(crate) relative_error_bound: Option<f64>,
    /// Read separately (stage options: booleans or objects).
    #[serde(default)]
    #[allow(dead_code)]
    optimize: serde::de::IgnoredAny,
    /// Read separately (1 or 2, see `mesher::order_option`).
    #[serde(default)]
    #[allow(dead_code)]
    order: serde::de::IgnoredAny,
}

/// The default of `maxMemoryMb`: under the 4 GiB (4096 MiB) of wasm32 memory, with room for
/// what the budget does not count (the domain's data, the allocator's holes, the bindings).
pub(crate) const DEFAULT_MAX_MEMORY_MB: f64 = 3500.0;

pub(crate) fn bounds_of(d: &JsValue) -> Result<Bounds, JsFailure> {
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

/// A domain's construction error: its input or option was wrong (a callback that fails while
/// probing fails later, in `step`).
pub(crate) fn domain_error(e: DomainError) -> JsFailure {
    JsFailure::option(e.message)
}

/// Builds the domain described by `options.domain`, and the warnings to report before meshing.
pub(crate) fn make_domain(d: &JsValue, rel: f64, features: Option<f64>, face_borders: bool) -> Result<(Box<dyn Domain>, Vec<String>, Option<FeatureGraph>), JsFailure> {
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
        if let DomainSpec::Surfaces { features: f, face_borders: b, .. } = &mut spec {
            (*f, *b) = (features, face_borders);
        }
        return built(spec);
    }
    let img = get(d, "image");
    if !img.is_undefined() {
        return built(inputs::image_spec(d, &img)?);
    }
    Err(JsFailure::option("options.domain has none of: implicit, function, batch, label, labelBatch, oracle, surface, image"))
}

/// A callback domain must lie inside its bounding sphere: inside at every probe of the
/// sphere (`() => -1`, a unit sphere with `boundingRadius: 0.5`) is an error, since the mesh
/// would be the bounding sphere; inside at some probes is a warning (the sphere cuts it).
pub(crate) fn bounding_sphere_check(dom: &dyn Domain, b: Bounds, key: &str) -> Result<Vec<String>, JsFailure> {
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
pub(crate) fn features_option(f: &JsValue) -> Result<(Option<f64>, Option<FeatureGraph>), JsFailure> {
    if f.is_undefined() || f.is_null() || f.as_bool() == Some(false) {
        return Ok((None, None));
    }
    if f.as_bool() == Some(true) {
        return Ok((Some(60.0), None));
    }
    if !f.is_object() || Array::is_array(f) {
        return Err(JsFailure::option("options.features must be true, false or { angle?, polylines? }"));
    }
    check_keys(f, "features", &["angle", "polylines", "faceBorders"])?;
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
