//! Domains that stay: built once in this wasm instance, meshed many times.
//!
//! [`load_domain`] (JavaScript `loadDomain`) builds a domain from `{ domain, features?,
//! relativeErrorBound? }` as a `Mesher` would (a surface's tree, its detected features and
//! the user's polylines; a callback domain's bounding-sphere check) and keeps it in a table
//! of this thread, under an id. A `Mesher` whose `options.domain` is `{ loaded: id }` meshes
//! that domain: it holds a shared reference ([`Rc`]) to it, so nothing is rebuilt, and the
//! domain outlives a [`dispose_domain`] (JavaScript `disposeDomain`) that comes while a run
//! still uses it. The features are cloned into each run (the graph is small next to the
//! detection that made it).
//!
//! Ownership: the table owns the domains; `disposeDomain(id)` drops the table's reference.
//! wasm memory never shrinks, but the freed memory is reused by later runs.

use super::errors::JsFailure;
use super::js::{check_keys, get, set, shown};
use super::options::{features_option, make_domain};
use crate::domain::features::FeatureGraph;
use crate::domain::labeled::{DEFAULT_RELATIVE_ERROR, MIN_RELATIVE_ERROR};
use crate::domain::{Aabb, Domain, DomainError, Initialization, Label, SegmentQuery, SurfacePoint};
use crate::geometry::DVec3;
use js_sys::Object;
use std::cell::{Cell, RefCell};
use std::collections::BTreeMap;
use std::rc::Rc;
use wasm_bindgen::prelude::*;

/// A domain kept between runs.
pub(crate) struct LoadedDomain {
    domain: Box<dyn Domain>,
    /// The features to protect (detected and given), cloned into each run.
    features: Option<FeatureGraph>,
    /// The builder's warnings, repeated by every run (as a run that built it would).
    warnings: Vec<String>,
    /// Seconds spent building it.
    build_s: f64,
    /// Has a run reported `build_s` already? (The first run that uses the domain reports the
    /// time spent building it as its `timeS.domain`; later runs report 0.)
    charged: Cell<bool>,
}

thread_local! {
    static TABLE: RefCell<BTreeMap<u32, Rc<LoadedDomain>>> = const { RefCell::new(BTreeMap::new()) };
    static NEXT_ID: Cell<u32> = const { Cell::new(1) };
}

/// A run's share of a loaded domain: the `Box<dyn Domain>` a pipeline owns. Every method
/// forwards to the loaded domain (a method left to the trait's default would answer
/// differently from the domain itself).
struct Shared(Rc<LoadedDomain>);

impl Domain for Shared {
    fn bbox(&self) -> Aabb {
        self.0.domain.bbox()
    }
    fn label(&self, p: DVec3) -> Result<Label, DomainError> {
        self.0.domain.label(p)
    }
    fn label_batch(&self, points: &[DVec3], out: &mut [Label]) -> Result<(), DomainError> {
        self.0.domain.label_batch(points, out)
    }
    fn uses_label_hints(&self) -> bool {
        self.0.domain.uses_label_hints()
    }
    fn label_batch_near(&self, points: &[DVec3], known: &[(DVec3, Label)], out: &mut [Label]) -> Result<(), DomainError> {
        self.0.domain.label_batch_near(points, known, out)
    }
    fn intersect_segment(&self, q: &SegmentQuery) -> Result<Option<SurfacePoint>, DomainError> {
        self.0.domain.intersect_segment(q)
    }
    fn intersect_segments(&self, qs: &[SegmentQuery], out: &mut Vec<Option<SurfacePoint>>) -> Result<(), DomainError> {
        self.0.domain.intersect_segments(qs, out)
    }
    fn initial_points(&self, size: f64, seed: u64) -> Result<Vec<SurfacePoint>, DomainError> {
        self.0.domain.initial_points(size, seed)
    }
    fn initialize(&self, size: f64, seed: u64) -> Result<Initialization, DomainError> {
        self.0.domain.initialize(size, seed)
    }
    fn bipolar(&self) -> bool {
        self.0.domain.bipolar()
    }
    fn max_patch_id(&self) -> i32 {
        self.0.domain.max_patch_id()
    }
    fn patch_names(&self) -> crate::model::PatchNames {
        self.0.domain.patch_names()
    }
    fn subdomain_names(&self) -> crate::model::PatchNames {
        self.0.domain.subdomain_names()
    }
    fn known_volumes(&self) -> Option<Vec<(Label, f64)>> {
        self.0.domain.known_volumes()
    }
    fn thickness(&self, cap: f64, max_samples: usize) -> Option<crate::domain::thickness::ThicknessField> {
        self.0.domain.thickness(cap, max_samples)
    }
    fn describe(&self) -> String {
        self.0.domain.describe()
    }
}

/// What a `Mesher` takes from a loaded domain: the domain, the builder's warnings, the
/// features, and the seconds to report as `timeS.domain`.
pub(crate) struct RunDomain {
    pub domain: Box<dyn Domain>,
    pub warnings: Vec<String>,
    pub features: Option<FeatureGraph>,
    pub domain_s: f64,
}

/// The loaded domain that `options.domain` names (`{ loaded: id }`), or `None` for any other
/// domain.
///
/// # Errors
/// `INVALID_OPTION` for an id that names no loaded domain (disposed, or loaded in another
/// worker), and for options that shape the domain (`features`, `relativeErrorBound`): they
/// were given to `load` and cannot change.
pub(crate) fn run_domain(options: &JsValue) -> Result<Option<RunDomain>, JsFailure> {
    let d = get(options, "domain");
    let id = get(&d, "loaded");
    if id.is_undefined() {
        return Ok(None);
    }
    check_keys(&d, "domain", &["loaded"])?;
    for k in ["features", "relativeErrorBound"] {
        if !get(options, k).is_undefined() {
            return Err(JsFailure::option(format!(
                "options.{k} shapes the domain, and a loaded domain was built with its own (given to load): \
                 load the domain again with the new {k}"
            )));
        }
    }
    let l = loaded(&id)?;
    let domain_s = if l.charged.replace(true) { 0.0 } else { l.build_s };
    Ok(Some(RunDomain {
        warnings: l.warnings.clone(),
        features: l.features.clone(),
        domain: Box::new(Shared(l)),
        domain_s,
    }))
}

fn loaded(id: &JsValue) -> Result<Rc<LoadedDomain>, JsFailure> {
    let n = id.as_f64().filter(|x| x.fract() == 0.0 && *x >= 1.0 && *x <= u32::MAX as f64);
    let Some(n) = n else {
        return Err(JsFailure::option(format!("domain.loaded must be the id of a loaded domain (a positive integer), got {}", shown(id))));
    };
    TABLE.with(|t| t.borrow().get(&(n as u32)).cloned()).ok_or_else(|| {
        JsFailure::option(format!(
            "no loaded domain {n} in this instance: it was disposed (or loaded in another worker); load the domain again"
        ))
    })
}

/// Builds the domain of `{ domain, features?, relativeErrorBound? }` (the domain as a
/// `Mesher` takes it; `features` as its option) and keeps it: returns `{ id, warnings,
/// timeS: { domain }, polylines }`. Mesh it with `new Mesher({ domain: { loaded: id },
/// criteria, ... })`; free it with [`dispose_domain`].
///
/// # Errors
/// As `new Mesher` does for the domain and features: a JavaScript `Error` with a `code`
/// naming the invalid option or input.
#[wasm_bindgen(js_name = loadDomain)]
pub fn load_domain(options: JsValue) -> Result<JsValue, JsFailure> {
    check_keys(&options, "load options", &["domain", "features", "relativeErrorBound"])?;
    let r = get(&options, "relativeErrorBound");
    let rel = if r.is_undefined() { DEFAULT_RELATIVE_ERROR } else { r.as_f64().unwrap_or(f64::NAN) };
    if !(rel.is_finite() && (MIN_RELATIVE_ERROR..1.0).contains(&rel)) {
        return Err(JsFailure::option(format!(
            "relativeErrorBound must be in [{MIN_RELATIVE_ERROR:e}, 1) (the default is {DEFAULT_RELATIVE_ERROR:e}), got {}",
            shown(&r)
        )));
    }
    let d = get(&options, "domain");
    if !get(&d, "loaded").is_undefined() {
        return Err(JsFailure::option("load: the domain is loaded already (domain.loaded): mesh it as it is"));
    }
    let t0 = crate::sys::now_seconds();
    let (detect, polylines) = features_option(&get(&options, "features"))?;
    let face_borders = super::inputs::face_borders_option(&get(&options, "features"))?;
    let (domain, warnings, detected) = make_domain(&d, rel, detect, face_borders)?;
    let mut features = polylines;
    if let Some(g) = detected {
        match &mut features {
            Some(f) => f.extend(g),
            None => features = Some(g),
        }
    }
    let build_s = crate::sys::now_seconds() - t0;
    let id = NEXT_ID.with(|n| {
        let id = n.get();
        n.set(id.checked_add(1).expect("fewer than 2^32 loaded domains"));
        id
    });
    let polyline_count = features.as_ref().map_or(0, |g| g.curves.len());
    let o = Object::new();
    set(&o, "id", id as f64);
    let w = js_sys::Array::new();
    for m in &warnings {
        w.push(&JsValue::from(m.as_str()));
    }
    set(&o, "warnings", w);
    let ts = Object::new();
    set(&ts, "domain", build_s);
    set(&o, "timeS", ts);
    set(&o, "polylines", polyline_count as f64);
    let entry = LoadedDomain { domain, features, warnings, build_s, charged: Cell::new(false) };
    TABLE.with(|t| t.borrow_mut().insert(id, Rc::new(entry)));
    Ok(o.into())
}

/// Frees the loaded domain `id` (a run using it keeps it until the run ends). Returns false
/// when there was none (disposed already).
#[wasm_bindgen(js_name = disposeDomain)]
pub fn dispose_domain(id: u32) -> bool {
    TABLE.with(|t| t.borrow_mut().remove(&id)).is_some()
}

/// How many domains are loaded (for tests of disposal).
#[wasm_bindgen(js_name = loadedDomains)]
pub fn loaded_domains() -> u32 {
    TABLE.with(|t| t.borrow().len() as u32)
}
