//! Domains whose oracle is JavaScript code: per-point and batch functions, label functions,
//! and full custom oracles. Every callback failure (an exception, a NaN, a wrong length, a
//! value of the wrong type) becomes a [`DomainError`] naming the callback and carrying its
//! own message; nothing is replaced by a default.

use crate::domain::labeled::{bisect_lockstep, BatchLabeledDomain, Bounds, LabeledDomain};
use crate::domain::{probe_initial_points, Aabb, Deadline, Domain, DomainError, Label, SegmentQuery, SurfacePoint};
use super::errors::JsFailure;
use super::get;
use crate::error::ErrorCode;
use crate::geometry::DVec3;
use js_sys::{Array, Float64Array, Function, Int32Array, Reflect};
use wasm_bindgen::{JsCast, JsValue};

// Initialization is one call of the mesher that probes the domain with tens of thousands of
// oracle calls. With JavaScript callbacks the binding runs it in slices instead (the
// mesher's `set_init_slice`): while the installed `Deadline` has an end of slice, the
// callback domains remember every answer (`Memo`) and, once the slice's time is up (after at
// least one new call), fail with `DomainErrorKind::SliceEnded`; the step then returns to the
// caller (whose loop yields to the event loop and checks its abort signal) and the next step
// starts initialization again, answered from memory up to where it stopped. The same answers
// in the same order: the result does not depend on where the slices end. A time limit that
// passes during a callback stops the run (`DomainErrorKind::DeadlinePassed`). See
// `crate::domain::deadline`.

/// How the deadline's errors name these oracles.
const CALLBACKS: &str = "the domain's callbacks";

#[inline]
fn check_deadline() -> Result<(), DomainError> {
    Deadline::check(CALLBACKS)
}

/// The time limit alone (for callbacks whose answers are not remembered, which a slice's end
/// would make start over).
#[inline]
fn check_deadline_only() -> Result<(), DomainError> {
    Deadline::check_time_limit(CALLBACKS)
}

/// A callback domain's remembered answers (labels, or a function's values: `T`) during
/// initialization only; freed after.
struct Memo<T = Label> {
    map: std::cell::RefCell<std::collections::HashMap<[u64; 3], T>>,
}

impl<T> Default for Memo<T> {
    fn default() -> Self {
        Memo { map: Default::default() }
    }
}

impl<T: Copy + Default> Memo<T> {
    fn on(&self) -> bool {
        let on = Deadline::current().has_slice();
        if !on && !self.map.borrow().is_empty() {
            *self.map.borrow_mut() = Default::default();
        }
        on
    }

    fn key(p: DVec3) -> [u64; 3] {
        [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()]
    }

    /// The label (or value) of `p`, remembered or from `f`.
    fn label(&self, p: DVec3, f: impl FnOnce() -> Result<T, DomainError>) -> Result<T, DomainError> {
        if !self.on() {
            return f();
        }
        if let Some(&l) = self.map.borrow().get(&Self::key(p)) {
            return Ok(l);
        }
        let l = f()?;
        self.map.borrow_mut().insert(Self::key(p), l);
        Ok(l)
    }

    /// Labels of `points`: the remembered ones, the others from one call of `f` on them.
    fn labels(
        &self,
        points: &[DVec3],
        out: &mut [T],
        f: impl FnOnce(&[DVec3], &mut [T]) -> Result<(), DomainError>,
    ) -> Result<(), DomainError> {
        if !self.on() {
            return f(points, out);
        }
        let mut missing = Vec::new();
        {
            let map = self.map.borrow();
            for (k, p) in points.iter().enumerate() {
                match map.get(&Self::key(*p)) {
                    Some(&l) => out[k] = l,
                    None => missing.push(k),
                }
            }
        }
        if missing.is_empty() {
            return Ok(());
        }
        let pts: Vec<DVec3> = missing.iter().map(|&k| points[k]).collect();
        let mut got = vec![T::default(); pts.len()];
        f(&pts, &mut got)?;
        let mut map = self.map.borrow_mut();
        for (j, &k) in missing.iter().enumerate() {
            out[k] = got[j];
            map.insert(Self::key(points[k]), got[j]);
        }
        Ok(())
    }
}

/// The message of a thrown JavaScript value (an `Error`'s message, or its string form).
pub fn js_message(e: &JsValue) -> String {
    if let Some(err) = e.dyn_ref::<js_sys::Error>() {
        return String::from(err.message());
    }
    if let Some(s) = e.as_string() {
        return s;
    }
    // JSON.stringify gives `undefined` (not a string) for undefined, functions and symbols:
    // never convert that into a Rust string unchecked.
    if e.is_undefined() {
        return "undefined".into();
    }
    match js_sys::JSON::stringify(e).ok().and_then(|s| s.as_string()) {
        Some(s) => s,
        None if e.is_function() => "a function".into(),
        None if e.is_symbol() => "a symbol".into(),
        None => format!("{e:?}"),
    }
}

/// How messages name a callback by default: "the domain's `function` callback".
fn callback(key: &str) -> String {
    format!("the domain's `{key}` callback")
}

/// How messages name a callback domain's function (`who`) and the domain itself: by its key,
/// or as the caller names it (`name`, e.g. the package's "the `source` function").
fn names(key: &str, name: Option<String>) -> (String, String) {
    match name {
        None => (callback(key), format!("the `{key}` domain")),
        Some(n) => (n.clone(), format!("the domain of {n}")),
    }
}

fn threw(who: &str, e: &JsValue) -> DomainError {
    DomainError::new(format!("{who} threw: {}", js_message(e)))
}

/// A scalar callback's value at `p`: a finite or infinite number, not NaN.
fn scalar_at(f: &Function, who: &str, p: DVec3) -> Result<f64, DomainError> {
    check_deadline()?;
    let v = f
        .call3(&JsValue::NULL, &p.x.into(), &p.y.into(), &p.z.into())
        .map_err(|e| threw(who, &e))?;
    match v.as_f64() {
        Some(x) if !x.is_nan() => Ok(x),
        Some(_) => Err(DomainError::new(format!(
            "{who} returned NaN at ({}, {}, {})",
            p.x, p.y, p.z
        ))),
        None => Err(DomainError::new(format!(
            "{who} returned a non-number ({}) at ({}, {}, {}){}",
            js_message(&v),
            p.x,
            p.y,
            p.z,
            if v.is_undefined() {
                ": it must return a number, negative inside (a `source` is a function body: it needs `return`, \
                 e.g. 'return x * x + y * y + z * z - 1')"
            } else {
                ""
            }
        ))),
    }
}

/// A label callback's value: an integer.
fn label_of(v: f64, who: &str, p: DVec3) -> Result<Label, DomainError> {
    if v.is_finite() && v.fract() == 0.0 && v.abs() <= i32::MAX as f64 {
        Ok(v as Label)
    } else {
        Err(DomainError::new(format!(
            "{who} returned {v} at ({}, {}, {}): labels are integers (0 = outside)",
            p.x, p.y, p.z
        )))
    }
}

fn flat(points: &[DVec3]) -> Float64Array {
    let a = Float64Array::new_with_length(3 * points.len() as u32);
    let mut buf = Vec::with_capacity(3 * points.len());
    for p in points {
        buf.extend_from_slice(&[p.x, p.y, p.z]);
    }
    a.copy_from(&buf);
    a
}

/// Calls a batch callback `(points, out) => void | values` and returns the values: either
/// what it wrote into `out` or, if it returned an array-like, that (of the right length).
fn call_batch(f: &Function, who: &str, points: &[DVec3], int_out: bool) -> Result<Vec<f64>, DomainError> {
    check_deadline()?;
    let n = points.len();
    let pts = flat(points);
    // `out` starts filled with a value no callback writes (NaN; i32::MIN for labels, which
    // are at most i32::MAX in magnitude): an entry left unwritten is an error, not a zero.
    let (out, ret) = if int_out {
        let out = Int32Array::new_with_length(n as u32);
        out.fill(i32::MIN, 0, n as u32);
        let r = f.call2(&JsValue::NULL, &pts, &out).map_err(|e| threw(who, &e))?;
        (out.to_vec().into_iter().map(|x| if x == i32::MIN { f64::NAN } else { x as f64 }).collect::<Vec<f64>>(), r)
    } else {
        let out = Float64Array::new_with_length(n as u32);
        out.fill(f64::NAN, 0, n as u32);
        let r = f.call2(&JsValue::NULL, &pts, &out).map_err(|e| threw(who, &e))?;
        (out.to_vec(), r)
    };
    if ret.is_undefined() || ret.is_null() {
        if let Some(k) = out.iter().position(|x| x.is_nan()) {
            let p = points[k];
            return Err(DomainError::new(format!(
                "{who} left out[{k}] unwritten (or wrote NaN{}) for point {k} ({}, {}, {}) of {n}: write one \
                 value per point into out (out[k] for the point at points[3k..3k+3]), or return an array of {n} values",
                if int_out { ", or -2147483648" } else { "" },
                p.x, p.y, p.z
            )));
        }
        return Ok(out);
    }
    // A returned array-like replaces `out`.
    let len = Reflect::get(&ret, &"length".into()).ok().and_then(|l| l.as_f64());
    let Some(len) = len else {
        return Err(DomainError::new(format!(
            "{who} returned {} instead of writing into its output array",
            js_message(&ret)
        )));
    };
    if len as usize != n {
        return Err(DomainError::new(format!(
            "{who} returned {} values for {n} points",
            len
        )));
    }
    let arr = Array::from(&ret);
    let mut v = Vec::with_capacity(n);
    for i in 0..n as u32 {
        let x = arr.get(i).as_f64().ok_or_else(|| {
            DomainError::new(format!("{who} returned a non-number at index {i}"))
        })?;
        v.push(x);
    }
    Ok(v)
}

/// `{ function: (x, y, z) => number }`: inside where the value is negative (surface points
/// polished to its zero). `name`: how messages name the function (default "the domain's
/// `function` callback").
pub fn function_domain(f: Function, bounds: Bounds, rel: f64, name: Option<String>) -> Result<Box<dyn Domain>, DomainError> {
    let (who, description) = names("function", name);
    let d = LabeledDomain::scalar(
        {
            let memo = Memo::<f64>::default();
            move |p| memo.label(p, || scalar_at(&f, &who, p))
        },
        bounds,
        rel,
        description,
    )?;
    Ok(Box::new(d))
}

/// `{ label: (x, y, z) => int }`.
pub fn label_domain(f: Function, bounds: Bounds, rel: f64, name: Option<String>) -> Result<Box<dyn Domain>, DomainError> {
    let (who, description) = names("label", name);
    let memo = Memo::default();
    let d = LabeledDomain::new(
        move |p| {
            memo.label(p, || {
                let v = scalar_at(&f, &who, p)?;
                label_of(v, &who, p)
            })
        },
        bounds,
        rel,
        description,
    )?;
    Ok(Box::new(d))
}

/// `{ batch: (points, out: Float64Array) => void }` (values: surface points polished to the
/// zero) and `{ labelBatch: (points, out: Int32Array) => void }`.
pub fn batch_domain(f: Function, labels: bool, bounds: Bounds, rel: f64, name: Option<String>) -> Result<Box<dyn Domain>, DomainError> {
    let (who, description) = names(if labels { "labelBatch" } else { "batch" }, name);
    // The callback's answers, NaN refused.
    let answers = move |pts: &[DVec3], out: &mut [f64]| -> Result<(), DomainError> {
        let v = call_batch(&f, &who, pts, labels)?;
        for (k, (x, o)) in v.iter().zip(out.iter_mut()).enumerate() {
            if x.is_nan() {
                return Err(DomainError::new(format!(
                    "{who} returned NaN for point ({}, {}, {})",
                    pts[k].x, pts[k].y, pts[k].z
                )));
            }
            *o = if labels { label_of(*x, &who, pts[k])? as f64 } else { *x };
        }
        Ok(())
    };
    if !labels {
        let memo = Memo::<f64>::default();
        let d = BatchLabeledDomain::scalar(move |pts: &[DVec3], out: &mut [f64]| memo.labels(pts, out, &answers), bounds, rel, description)?;
        return Ok(Box::new(d));
    }
    let memo = Memo::default();
    let d = BatchLabeledDomain::new(
        move |pts: &[DVec3], out: &mut [Label]| {
            memo.labels(pts, out, |pts, out| {
                let mut v = vec![0.0; pts.len()];
                answers(pts, &mut v)?;
                for (o, x) in out.iter_mut().zip(&v) {
                    *o = *x as Label;
                }
                Ok(())
            })
        },
        bounds,
        rel,
        description,
    )?;
    Ok(Box::new(d))
}

/// `{ oracle: { bbox, isInDomainBatch, intersectSegment, initialPoints?, bipolar? } }`.
pub struct OracleDomain {
    bbox: Aabb,
    is_in: Function,
    intersect: Option<Function>,
    initial: Option<Function>,
    bipolar: bool,
    tolerance: f64,
    memo: Memo,
}

fn point_of(v: &JsValue, what: &str) -> Result<DVec3, DomainError> {
    let arr = Array::from(v);
    if arr.length() < 3 {
        return Err(DomainError::new(format!("{what} must be [x, y, z]")));
    }
    let c = |i| arr.get(i).as_f64().filter(|x| x.is_finite());
    match (c(0), c(1), c(2)) {
        (Some(x), Some(y), Some(z)) => Ok(DVec3::new(x, y, z)),
        _ => Err(DomainError::new(format!("{what} must hold three finite numbers"))),
    }
}

impl OracleDomain {
    /// Reads the oracle object.
    ///
    /// # Errors
    /// `INVALID_OPTION` for a missing or malformed member, `CALLBACK_FAILED` when `bbox` (a
    /// function) throws.
    pub fn new(o: &JsValue, rel: f64) -> Result<Self, JsFailure> {
        let mut bb = get(o, "bbox");
        if let Some(f) = bb.dyn_ref::<Function>() {
            bb = f
                .call0(o)
                .map_err(|e| JsFailure::new(ErrorCode::CallbackFailed, threw(&callback("oracle.bbox"), &e).message))?;
        }
        // Only arrays and Float64Arrays: Array.from on anything else may throw (undefined,
        // null) or run user code (iterators) outside a catch (found by fuzz/js_options.mjs).
        let vals: Vec<f64> = if Array::is_array(&bb) {
            let arr: Array = bb.clone().unchecked_into();
            (0..arr.length()).filter_map(|i| arr.get(i).as_f64()).collect()
        } else if let Some(a) = bb.dyn_ref::<js_sys::Float64Array>() {
            a.to_vec()
        } else {
            Vec::new()
        };
        if vals.len() != 6 || vals.iter().any(|x| !x.is_finite()) || (0..3).any(|k| vals[k] >= vals[k + 3]) {
            return Err(JsFailure::option(
                "oracle.bbox must be [minX, minY, minZ, maxX, maxY, maxZ] (finite, min < max), or a function returning it",
            ));
        }
        let bbox = Aabb::new(DVec3::new(vals[0], vals[1], vals[2]), DVec3::new(vals[3], vals[4], vals[5]));
        let is_in = get(o, "isInDomainBatch")
            .dyn_into::<Function>()
            .map_err(|_| JsFailure::option("oracle.isInDomainBatch must be a function (points: Float64Array, out: Int32Array) => void"))?;
        let intersect = get(o, "intersectSegment").dyn_into::<Function>().ok();
        let initial = get(o, "initialPoints").dyn_into::<Function>().ok();
        let bipolar = get(o, "bipolar").as_bool() != Some(false);
        Ok(OracleDomain {
            bbox,
            is_in,
            intersect,
            initial,
            bipolar,
            tolerance: rel * bbox.diagonal() * 0.5,
            memo: Memo::default(),
        })
    }
}

impl Domain for OracleDomain {
    fn bbox(&self) -> Aabb {
        self.bbox
    }

    fn label(&self, p: DVec3) -> Result<Label, DomainError> {
        let mut o = [0];
        self.label_batch(&[p], &mut o)?;
        Ok(o[0])
    }

    fn label_batch(&self, points: &[DVec3], out: &mut [Label]) -> Result<(), DomainError> {
        self.memo.labels(points, out, |points, out| {
            let v = call_batch(&self.is_in, &callback("oracle.isInDomainBatch"), points, true)?;
            for (k, (x, o)) in v.iter().zip(out.iter_mut()).enumerate() {
                *o = label_of(*x, &callback("oracle.isInDomainBatch"), points[k])?;
            }
            Ok(())
        })
    }

    fn intersect_segment(&self, q: &SegmentQuery) -> Result<Option<SurfacePoint>, DomainError> {
        let Some(f) = &self.intersect else {
            let mut out = Vec::new();
            bisect_lockstep(std::slice::from_ref(q), self.tolerance, &mut out, |p, o| self.label_batch(p, o))?;
            return Ok(out[0]);
        };
        check_deadline_only()?;
        let args = Array::new();
        for x in [q.a.x, q.a.y, q.a.z, q.b.x, q.b.y, q.b.z] {
            args.push(&x.into());
        }
        let r = f.apply(&JsValue::NULL, &args).map_err(|e| threw(&callback("oracle.intersectSegment"), &e))?;
        if r.is_null() || r.is_undefined() || r.as_bool() == Some(false) {
            return Ok(None);
        }
        let pt = get(&r, "point");
        let point = point_of(if pt.is_undefined() { &r } else { &pt }, "oracle.intersectSegment's point")?;
        let sides = get(&r, "sides");
        let sides = if sides.is_undefined() {
            (q.la, q.lb)
        } else {
            let a = Array::from(&sides);
            let l = |i| a.get(i).as_f64().map(|x| x as Label);
            match (l(0), l(1)) {
                (Some(x), Some(y)) => (x, y),
                _ => return Err(DomainError::new("oracle.intersectSegment's sides must be [label, label]")),
            }
        };
        let patch = get(&r, "patch").as_f64().map(|x| x as i32).unwrap_or(-1);
        Ok(Some(SurfacePoint { point, sides, patch }))
    }

    fn intersect_segments(&self, qs: &[SegmentQuery], out: &mut Vec<Option<SurfacePoint>>) -> Result<(), DomainError> {
        if self.intersect.is_none() {
            return bisect_lockstep(qs, self.tolerance, out, |p, o| self.label_batch(p, o));
        }
        out.clear();
        for q in qs {
            out.push(self.intersect_segment(q)?);
        }
        Ok(())
    }

    fn initialize(&self, size: f64, seed: u64) -> Result<crate::domain::Initialization, DomainError> {
        if self.initial.is_none() {
            return crate::domain::probe_initialization(self, size, seed);
        }
        Ok(crate::domain::Initialization { points: self.initial_points(size, seed)?, probe_volumes: None })
    }

    fn initial_points(&self, size: f64, seed: u64) -> Result<Vec<SurfacePoint>, DomainError> {
        let Some(f) = &self.initial else {
            return probe_initial_points(self, size, seed);
        };
        let r = f.call1(&JsValue::NULL, &size.into()).map_err(|e| threw(&callback("oracle.initialPoints"), &e))?;
        let arr = Array::from(&r);
        let mut out = Vec::new();
        if arr.length() > 0 && arr.get(0).as_f64().is_some() {
            // Flat [x0, y0, z0, x1, ...].
            let v: Vec<f64> = (0..arr.length()).map(|i| arr.get(i).as_f64().unwrap_or(f64::NAN)).collect();
            if v.len() % 3 != 0 || v.iter().any(|x| !x.is_finite()) {
                return Err(DomainError::new("oracle.initialPoints must return finite [x, y, z] triples"));
            }
            for c in v.chunks_exact(3) {
                out.push(SurfacePoint { point: DVec3::new(c[0], c[1], c[2]), sides: (1, 0), patch: -1 });
            }
        } else {
            for i in 0..arr.length() {
                let p = point_of(&arr.get(i), "each of oracle.initialPoints")?;
                out.push(SurfacePoint { point: p, sides: (1, 0), patch: -1 });
            }
        }
        // Points outside the box are outside the domain: meshing from them gives nothing.
        if let Some((k, p)) = out.iter().enumerate().find(|(_, s)| !self.bbox.contains(s.point)) {
            let (lo, hi) = (self.bbox.min, self.bbox.max);
            return Err(DomainError::new(format!(
                "oracle.initialPoints returned point {k} ({}, {}, {}) outside oracle.bbox [{}, {}, {}, {}, {}, {}]: \
                 initial points must lie on the surface, inside the box (or enlarge bbox)",
                p.point.x, p.point.y, p.point.z, lo.x, lo.y, lo.z, hi.x, hi.y, hi.z
            )));
        }
        Ok(out)
    }

    fn bipolar(&self) -> bool {
        self.bipolar
    }

    fn describe(&self) -> String {
        "the custom oracle".into()
    }
}
