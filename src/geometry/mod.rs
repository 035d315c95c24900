//! Geometry kernel: exact predicates (the only place topological decisions are made) and
//! approximate constructions.

pub(crate) mod bigint;
pub mod construct;
pub(crate) mod expansion;
pub mod predicates;

pub use glam::DVec3;
pub use predicates::Sign;

/// The largest absolute coordinate (and square root of the largest weight) accepted at the
/// library's boundaries. Keeping inputs below it keeps every exact predicate free of
/// overflow.
pub const MAX_COORDINATE: f64 = 1e30;

/// Is `p` a valid input point: finite and within [`MAX_COORDINATE`]?
#[inline]
pub fn is_valid_point(p: DVec3) -> bool {
    p.is_finite() && p.abs().max_element() <= MAX_COORDINATE
}

/// Minimum for folds over lengths: `b` when it is smaller, else `a` (a NaN `b` is ignored).
/// `f64::min` compiles to a call to `fmin` in WebAssembly (whose `f64.min` propagates NaN);
/// this is one comparison there and natively.
#[inline(always)]
pub(crate) fn fmin(a: f64, b: f64) -> f64 {
    if b < a {
        b
    } else {
        a
    }
}

/// Maximum as [`fmin`]: `b` when it is larger, else `a`.
#[inline(always)]
pub(crate) fn fmax(a: f64, b: f64) -> f64 {
    if b > a {
        b
    } else {
        a
    }
}

/// `x` clamped to `[lo, hi]` by comparisons (see [`fmin`]; `f64::clamp` calls `fmin` and
/// `fmax` in WebAssembly).
#[inline(always)]
pub(crate) fn fclamp(x: f64, lo: f64, hi: f64) -> f64 {
    fmin(fmax(x, lo), hi)
}

/// Per-coordinate [`fmin`] (`DVec3::min` is three `fmin` calls in WebAssembly).
#[inline(always)]
pub(crate) fn vmin(a: DVec3, b: DVec3) -> DVec3 {
    DVec3::new(fmin(a.x, b.x), fmin(a.y, b.y), fmin(a.z, b.z))
}

/// Per-coordinate [`fmax`].
#[inline(always)]
pub(crate) fn vmax(a: DVec3, b: DVec3) -> DVec3 {
    DVec3::new(fmax(a.x, b.x), fmax(a.y, b.y), fmax(a.z, b.z))
}
