//! Criteria from JavaScript, with sizing fields given as JavaScript functions.
//!
//! A size criterion (`facetSize`, `facetDistance`, `cellSize`) is a number, `{ default,
//! bySubdomain }` (`edgeSize`: `{ default, byPolyline }`, polyline ids as in `edgeLabels`), a function `(x, y, z) => size`, or `{ batch: (points, out) => void }`
//! (points: a Float64Array, stride 3; write one size per point into `out`, a Float64Array, or
//! return an array of that length). Both function forms become [`SizingField::Function`].
//! A criterion is added to the binding by one line of [`SIZE_CRITERIA`] (`edgeSize` and
//! `edgeDistance` are such lines).
//!
//! # Failures
//! A sizing function that throws, or returns a value that is not a positive finite number,
//! must stop the run. The refinement core evaluates criteria without an error path, so the
//! field records the first failure in a [`FailureSlot`] and answers `+inf` (no refinement
//! from this criterion) from then on, without calling JavaScript again; [`crate::wasm`]'s
//! `step` checks the slot after every step and fails with it: `code: "CALLBACK_FAILED"`,
//! `details: { criterion, point: [x, y, z], value? }`. No mesh is returned.
//!
//! # Why the field may hold a JavaScript function
//! `SizingField::Function` requires `Send + Sync` (native meshers may be moved between
//! threads). A `js_sys::Function` is neither: it is a handle into this thread's JavaScript
//! heap. The module is built for `wasm32-unknown-unknown` without the `atomics` target
//! feature, where a program has exactly one thread: nothing can be sent to, or shared with,
//! another thread, so the promise `Send + Sync` makes is vacuous. [`SingleThreaded`] states
//! that with an `unsafe impl`, and a build with `atomics` (where wasm threads exist) is
//! refused at compile time below.

use crate::util::sort::CompactSort;
use super::errors::JsFailure;
use super::get;
use crate::criteria::{Criteria, SizingField};
use crate::error::ErrorCode;
use crate::geometry::DVec3;
use js_sys::{Array, Float64Array, Function, Object};
use std::cell::RefCell;
use std::rc::Rc;
use std::sync::Arc;
use wasm_bindgen::{JsCast, JsValue};

#[cfg(target_feature = "atomics")]
compile_error!(
    "src/wasm/sizing.rs relies on wasm32 having one thread (JavaScript sizing functions are \
     marked Send + Sync): a build with the `atomics` target feature must rethink it"
);

/// A value that never leaves its thread, because the target has only one (see the module
/// documentation).
struct SingleThreaded<T>(T);

impl<T> SingleThreaded<T> {
    fn get(&self) -> &T {
        &self.0
    }
}

// SAFETY: wasm32-unknown-unknown without `atomics` (enforced above) runs on a single thread;
// no other thread exists that could receive or share the value.
unsafe impl<T> Send for SingleThreaded<T> {}
// SAFETY: as above.
unsafe impl<T> Sync for SingleThreaded<T> {}

/// Where a sizing function records the first failure of a run.
pub type FailureSlot = Rc<RefCell<Option<JsFailure>>>;

/// A size criterion the binding reads: its JavaScript name, the core's (CGAL) name and where
/// it goes in [`Criteria`].
pub struct SizeCriterion {
    /// The JavaScript option, e.g. `"facetSize"`.
    pub js: &'static str,
    /// The core's name, as in [`crate::criteria::CriteriaError::criterion`].
    pub core: &'static str,
    /// The field of [`Criteria`].
    pub slot: fn(&mut Criteria) -> &mut Option<SizingField>,
}

/// Every size criterion, in the order messages list them. One line per criterion.
pub const SIZE_CRITERIA: &[SizeCriterion] = &[
    SizeCriterion { js: "facetSize", core: "facet_size", slot: |c| &mut c.facet_size },
    SizeCriterion { js: "facetDistance", core: "facet_distance", slot: |c| &mut c.facet_distance },
    SizeCriterion { js: "cellSize", core: "cell_size", slot: |c| &mut c.cell_size },
    SizeCriterion { js: "edgeSize", core: "edge_size", slot: |c| &mut c.edge_size },
    SizeCriterion { js: "edgeDistance", core: "edge_distance", slot: |c| &mut c.edge_distance },
];

/// The criteria that are plain numbers: JavaScript name, core name, field.
type NumberSlot = fn(&mut Criteria) -> &mut Option<f64>;
const NUMBER_CRITERIA: &[(&str, &str, NumberSlot)] = &[
    ("facetAngle", "facet_angle", |c| &mut c.facet_angle),
    ("cellRadiusEdgeRatio", "cell_radius_edge_ratio", |c| &mut c.cell_radius_edge_ratio),
    ("edgeMinSize", "edge_min_size", |c| &mut c.edge_min_size),
    ("facetMinSize", "facet_min_size", |c| &mut c.facet_min_size),
    ("cellMinSize", "cell_min_size", |c| &mut c.cell_min_size),
];

/// Every criterion's (core name, JavaScript name): the one table of criterion names.
pub fn criterion_name_pairs() -> impl Iterator<Item = (&'static str, &'static str)> {
    SIZE_CRITERIA.iter().map(|c| (c.core, c.js)).chain(NUMBER_CRITERIA.iter().map(|&(js, core, _)| (core, js)))
}

/// The JavaScript name of a core criterion name (`"facet_size"` -> `"facetSize"`).
pub fn js_criterion(core: &str) -> Option<&'static str> {
    criterion_name_pairs().find(|&(c, _)| c == core).map(|(_, js)| js)
}

/// Every criterion's JavaScript name (for "known: ..." in messages).
pub fn criterion_names() -> Vec<&'static str> {
    NUMBER_CRITERIA.iter().map(|c| c.0).chain(SIZE_CRITERIA.iter().map(|c| c.js)).collect()
}

fn message_of(e: &JsValue) -> String {
    super::domain::js_message(e)
}

fn point_js(p: DVec3) -> JsValue {
    let a = Array::new();
    for x in [p.x, p.y, p.z] {
        a.push(&x.into());
    }
    a.into()
}

/// A JavaScript sizing function and the run's failure slot.
struct JsSize {
    f: Function,
    batch: bool,
    name: &'static str,
    failure: FailureSlot,
}

impl JsSize {
    fn fail(&self, p: DVec3, message: String, value: Option<JsValue>) {
        let mut f = JsFailure::new(ErrorCode::CallbackFailed, message)
            .detail("criterion", self.name)
            .detail("point", point_js(p));
        if let Some(v) = value {
            f = f.detail("value", v);
        }
        *self.failure.borrow_mut() = Some(f);
    }

    /// The size at `p`, or `+inf` after a failure (recorded, reported at the end of the step).
    fn eval(&self, p: DVec3) -> f64 {
        if self.failure.borrow().is_some() {
            return f64::INFINITY;
        }
        let at = format!("({}, {}, {})", p.x, p.y, p.z);
        let form = if self.batch { format!("criteria.{}.batch", self.name) } else { format!("criteria.{}", self.name) };
        // Ok(value), or Err(message) for a throw or a batch of the wrong length.
        let r: Result<JsValue, String> = if self.batch {
            let pts = Float64Array::new_with_length(3);
            pts.copy_from(&[p.x, p.y, p.z]);
            let out = Float64Array::new_with_length(1);
            match self.f.call2(&JsValue::NULL, &pts, &out) {
                Err(e) => Err(format!("{form} threw at {at}: {}", message_of(&e))),
                Ok(ret) if ret.is_undefined() || ret.is_null() => Ok(JsValue::from(out.get_index(0))),
                Ok(ret) => match get(&ret, "length").as_f64() {
                    Some(len) if len == 1.0 => Ok(Array::from(&ret).get(0)),
                    Some(len) => Err(format!("{form} returned {len} values for 1 point at {at}: one size per point")),
                    None => Ok(ret),
                },
            }
        } else {
            self.f
                .call3(&JsValue::NULL, &p.x.into(), &p.y.into(), &p.z.into())
                .map_err(|e| format!("{form} threw at {at}: {}", message_of(&e)))
        };
        match r {
            Err(m) => {
                self.fail(p, m, None);
                f64::INFINITY
            }
            Ok(v) => match v.as_f64() {
                Some(x) if x.is_finite() && x > 0.0 => x,
                Some(x) => {
                    self.fail(p, format!("{form} returned {} at {at}: a size must be a positive finite length", js_number(x)), Some(v));
                    f64::INFINITY
                }
                None => {
                    let shown = v.as_string().unwrap_or_else(|| message_of(&v));
                    self.fail(p, format!("{form} returned {shown} at {at}: a size must be a positive finite length (a number)"), Some(v));
                    f64::INFINITY
                }
            },
        }
    }
}

/// A number as JavaScript prints the special ones (`Infinity`, `NaN`).
fn js_number(x: f64) -> String {
    if x.is_nan() {
        "NaN".into()
    } else if x.is_infinite() {
        if x > 0.0 { "Infinity".into() } else { "-Infinity".into() }
    } else {
        x.to_string()
    }
}

fn function_field(f: Function, batch: bool, name: &'static str, failure: &FailureSlot) -> SizingField {
    let s = SingleThreaded(JsSize { f, batch, name, failure: failure.clone() });
    // `s.get()`, not `s.0`: the closure must capture the wrapper, not its field.
    SizingField::Function(Arc::new(move |p| s.get().eval(p)))
}

fn size_field(v: &JsValue, name: &'static str, failure: &FailureSlot) -> Result<Option<SizingField>, JsFailure> {
    if v.is_undefined() || v.is_null() {
        return Ok(None);
    }
    if let Some(x) = v.as_f64() {
        return Ok(Some(SizingField::Constant(x)));
    }
    if let Some(f) = v.dyn_ref::<Function>() {
        return Ok(Some(function_field(f.clone(), false, name, failure)));
    }
    let shape = || {
        JsFailure::option(format!(
            "criteria.{name} must be a number, {{ default: number, bySubdomain: {{ \"label\": number, ... }} }}, \
             a function (x, y, z) => size or {{ batch: (points, out) => void }}"
        ))
    };
    if !v.is_object() {
        return Err(shape());
    }
    let keys: Vec<String> = Object::keys(v.unchecked_ref::<Object>()).iter().filter_map(|k| k.as_string()).collect();
    if keys.iter().any(|k| k == "batch") {
        if let Some(k) = keys.iter().find(|k| *k != "batch") {
            return Err(JsFailure::option(format!("unknown key criteria.{name}.{k} (known: batch)")));
        }
        let f = get(v, "batch").dyn_into::<Function>().map_err(|_| shape())?;
        return Ok(Some(function_field(f, true, name, failure)));
    }
    // Edge sizes go per polyline (ids as in the result's edgeLabels), the others per
    // subdomain: both are the labels of one per-label field.
    let (by_key, what) = if name == "edgeSize" { ("byPolyline", "polyline id") } else { ("bySubdomain", "subdomain number") };
    if let Some(k) = keys.iter().find(|k| *k != "default" && *k != by_key) {
        return Err(JsFailure::option(format!("unknown key criteria.{name}.{k} (known: default, {by_key})")));
    }
    let Some(default) = get(v, "default").as_f64() else {
        return Err(shape());
    };
    let by = get(v, by_key);
    let mut values = Vec::new();
    if !by.is_undefined() {
        if !by.is_object() {
            return Err(shape());
        }
        for k in Object::keys(by.unchecked_ref::<Object>()).iter() {
            let k = k.as_string().unwrap_or_default();
            let l: i32 = k
                .parse()
                .map_err(|_| JsFailure::option(format!("criteria.{name}.{by_key}: '{k}' is not a {what}")))?;
            let Some(x) = get(&by, &k).as_f64() else {
                return Err(JsFailure::option(format!("criteria.{name}.{by_key}[\"{k}\"] must be a number")));
            };
            values.push((l, x));
        }
    }
    values.compact_sort_by_key(|&(l, _)| l);
    Ok(Some(SizingField::PerSubdomain { values, default }))
}

/// Reads `options.criteria` (undefined: none). Function sizes record failures in `failure`.
///
/// # Errors
/// An `INVALID_OPTION` failure for an unknown key or a value of the wrong shape (ranges are
/// checked by [`Criteria::validate`]).
pub fn criteria_from(c: &JsValue, failure: &FailureSlot) -> Result<Criteria, JsFailure> {
    let mut out = Criteria::default();
    if c.is_undefined() || c.is_null() {
        return Ok(out);
    }
    if !c.is_object() || Array::is_array(c) {
        return Err(JsFailure::option("options.criteria must be an object"));
    }
    let known = criterion_names();
    for k in Object::keys(c.unchecked_ref::<Object>()).iter() {
        let k = k.as_string().unwrap_or_default();
        if !known.contains(&k.as_str()) {
            return Err(JsFailure::option(format!("unknown key criteria.{k} (known: {})", known.join(", "))));
        }
    }
    for &(js, _, slot) in NUMBER_CRITERIA {
        let v = get(c, js);
        if v.is_undefined() || v.is_null() {
            continue;
        }
        let Some(x) = v.as_f64() else {
            return Err(JsFailure::option(format!("criteria.{js} must be a number")));
        };
        *slot(&mut out) = Some(x);
    }
    for s in SIZE_CRITERIA {
        *(s.slot)(&mut out) = size_field(&get(c, s.js), s.js, failure)?;
    }
    Ok(out)
}
