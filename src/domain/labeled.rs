//! A domain given by a labeling function (CGAL's `Labeled_mesh_domain_3`).
//!
//! A point-to-label function (0 = outside) with a bounding sphere or box (points outside it
//! are outside the domain, without calling the function) and a relative error bound. A
//! segment crosses the surface when its end labels differ; the crossing is found by
//! bisection, down to `relative_error * radius` (radius of the bounding sphere, or half the
//! diagonal of the bounding box). The surface patch there is the pair of labels on its sides.
//!
//! A domain given by one scalar function (inside where it is negative: built-in shapes,
//! [`super::implicit::implicit_domain`], JavaScript `function` and `batch` domains) carries
//! the function's value ([`Scalar`], [`BatchScalar`]): the bracket that bisection leaves is
//! then polished to the function's zero by Brent's method (inverse quadratic interpolation,
//! secant and bisection steps, R. P. Brent, "Algorithms for Minimization without
//! Derivatives", 1973, chapter 4) on the same segment, down to [`POLISH_RELATIVE_ERROR`] of the
//! radius: surface points lie on the zero set to double precision instead of within the
//! bisection bound. The bracket is always kept, so the point cannot leave the segment. Label
//! functions (several labels, images) keep bisection.

use super::*;

/// Where the function is evaluated.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Bounds {
    /// A ball.
    Sphere {
        /// Center.
        center: DVec3,
        /// Radius.
        radius: f64,
    },
    /// A box.
    Box(Aabb),
}

impl Bounds {
    /// Is `p` inside (closed)?
    #[inline]
    pub fn contains(&self, p: DVec3) -> bool {
        match self {
            Bounds::Sphere { center, radius } => (p - *center).length_squared() <= radius * radius,
            Bounds::Box(b) => b.contains(p),
        }
    }

    /// The bounding box.
    pub fn aabb(&self) -> Aabb {
        match self {
            Bounds::Sphere { center, radius } => Aabb::new(*center - DVec3::splat(*radius), *center + DVec3::splat(*radius)),
            Bounds::Box(b) => *b,
        }
    }

    /// The size the relative error refers to.
    pub fn radius(&self) -> f64 {
        match self {
            Bounds::Sphere { radius, .. } => *radius,
            Bounds::Box(b) => b.diagonal() * 0.5,
        }
    }
}

/// The point function of a [`LabeledDomain`]: a label, and for a domain given by one scalar
/// function also its value (label 1 where the value is negative, 0 elsewhere).
pub trait LabelFunction {
    /// Does [`LabelFunction::value`] answer?
    const HAS_VALUE: bool = false;
    /// The label at `p`.
    fn label(&self, p: DVec3) -> Result<Label, DomainError>;
    /// The function's value at `p`, when the labels are its sign (see [`Scalar`]); `None`
    /// for a label function.
    #[inline]
    fn value(&self, _p: DVec3) -> Option<Result<f64, DomainError>> {
        None
    }
}

impl<F: Fn(DVec3) -> Result<Label, DomainError>> LabelFunction for F {
    #[inline]
    fn label(&self, p: DVec3) -> Result<Label, DomainError> {
        self(p)
    }
}

/// A scalar function as a [`LabelFunction`]: label 1 where it is negative, 0 elsewhere; its
/// value lets the domain polish surface points to its zero.
pub struct Scalar<G>(pub G);

impl<G: Fn(DVec3) -> Result<f64, DomainError>> LabelFunction for Scalar<G> {
    const HAS_VALUE: bool = true;

    #[inline]
    fn label(&self, p: DVec3) -> Result<Label, DomainError> {
        Ok(((self.0)(p)? < 0.0) as Label)
    }

    #[inline]
    fn value(&self, p: DVec3) -> Option<Result<f64, DomainError>> {
        Some((self.0)(p))
    }
}

/// Surface points of value-carrying domains are polished down to this fraction of the
/// bounding radius (or to the coordinates' resolution).
pub const POLISH_RELATIVE_ERROR: f64 = 1e-14;

/// A labeled domain over a [`LabelFunction`] (a closure `Fn(DVec3) -> Result<Label,
/// DomainError>`, or a [`Scalar`]).
pub struct LabeledDomain<F> {
    f: F,
    bounds: Bounds,
    tolerance: f64,
    /// Brent's tolerance after bisection (a length), 0 for label functions (no polish).
    polish_tolerance: f64,
    name: String,
    /// The subdomains' volumes when known (an image's voxels).
    volumes: Option<Vec<(Label, f64)>>,
}

/// The smallest relative error bound accepted: a few units in the last place of a double
/// (2.2e-16). Bisection also stops where a midpoint is one of its ends (the interval cannot
/// shrink further), so that a bound finer than the coordinates' resolution cannot loop.
pub const MIN_RELATIVE_ERROR: f64 = 1e-15;

/// CGAL's default relative error bound for bisection.
pub const DEFAULT_RELATIVE_ERROR: f64 = 1e-3;

impl<F: Fn(DVec3) -> Result<Label, DomainError>> LabeledDomain<F> {
    /// A domain labeled by `f` inside `bounds`, with bisection down to
    /// `relative_error * bounds.radius()`.
    ///
    /// # Errors
    /// A [`DomainError`] when the bounds or the error bound are not positive and finite.
    pub fn new(f: F, bounds: Bounds, relative_error: f64, name: impl Into<String>) -> Result<Self, DomainError> {
        LabeledDomain::checked(f, bounds, relative_error, name)
    }
}

impl<G: Fn(DVec3) -> Result<f64, DomainError>> LabeledDomain<Scalar<G>> {
    /// The domain `{ g < 0 }` (label 1) inside `bounds`: bisection down to `relative_error *
    /// bounds.radius()`, then Brent's method down to [`POLISH_RELATIVE_ERROR`] (see the module
    /// documentation).
    ///
    /// # Errors
    /// As [`LabeledDomain::new`].
    pub fn scalar(g: G, bounds: Bounds, relative_error: f64, name: impl Into<String>) -> Result<Self, DomainError> {
        LabeledDomain::checked(Scalar(g), bounds, relative_error, name)
    }
}

impl<F: LabelFunction> LabeledDomain<F> {
    fn checked(f: F, bounds: Bounds, relative_error: f64, name: impl Into<String>) -> Result<Self, DomainError> {
        let r = bounds.radius();
        if !(r.is_finite() && r > 0.0) {
            return Err(DomainError::new(format!(
                "the bounding radius must be a positive finite number, got {r}"
            )));
        }
        if let Bounds::Sphere { center, .. } = bounds {
            if !center.is_finite() {
                return Err(DomainError::new("the bounding sphere's center must be finite"));
            }
        }
        if r < crate::domain::MIN_MODEL_SIZE {
            return Err(DomainError::new(format!(
                "the domain's bounding radius {r:e} is too small for double-precision geometry (radii from {:e} up are \
                 supported): scale the domain up (and the mesh back down after)",
                crate::domain::MIN_MODEL_SIZE
            )));
        }
        // Far from the origin for its size, doubles cannot place points finely enough to find
        // the surface within the default precision: every probe would fall on a coarse grid
        // (or all on one point). Refused, with the fix.
        let b = bounds.aabb();
        let far = b.min.abs().max(b.max.abs()).max_element();
        let resolution = far * f64::EPSILON;
        if resolution > DEFAULT_RELATIVE_ERROR * r {
            let c = (b.min + b.max) * 0.5;
            return Err(DomainError::new(format!(
                "the domain's bounds (center ({:e}, {:e}, {:e}), radius {r:e}) are too far from the origin for their \
                 size: doubles resolve only {resolution:.1e} there, coarser than {DEFAULT_RELATIVE_ERROR:e} of the \
                 radius; translate the domain so that it lies near the origin (and the mesh back after)",
                c.x, c.y, c.z
            )));
        }
        if !(relative_error.is_finite() && relative_error > 0.0 && relative_error < 1.0) {
            return Err(DomainError::new(format!(
                "the relative error bound must be in (0, 1), got {relative_error}"
            )));
        }
        if relative_error < MIN_RELATIVE_ERROR {
            return Err(DomainError::new(format!(
                "the relative error bound {relative_error:e} is below what double precision resolves: give \
                 at least {MIN_RELATIVE_ERROR:e} (the default is {DEFAULT_RELATIVE_ERROR:e})"
            )));
        }
        Ok(LabeledDomain {
            f,
            bounds,
            tolerance: relative_error * r,
            polish_tolerance: if F::HAS_VALUE { POLISH_RELATIVE_ERROR * r } else { 0.0 },
            name: name.into(),
            volumes: None,
        })
    }

    /// The same domain, knowing its subdomains' volumes (see [`Domain::known_volumes`]).
    pub fn with_known_volumes(mut self, volumes: Vec<(Label, f64)>) -> Self {
        self.volumes = Some(volumes);
        self
    }

    /// The bounds.
    pub fn bounds(&self) -> Bounds {
        self.bounds
    }

    /// The bisection tolerance (absolute).
    pub fn tolerance(&self) -> f64 {
        self.tolerance
    }

    #[inline]
    fn eval(&self, p: DVec3) -> Result<Label, DomainError> {
        if self.bounds.contains(p) {
            super::check_call_deadline()?;
            self.f.label(p)
        } else {
            Ok(0)
        }
    }

    /// The value at `p` (NaN outside the bounds, where the label is 0 without the function).
    #[inline]
    fn eval_value(&self, p: DVec3) -> Result<f64, DomainError> {
        if self.bounds.contains(p) {
            super::check_call_deadline()?;
            self.f.value(p).expect("a value-carrying function")
        } else {
            Ok(f64::NAN)
        }
    }

    /// Bisection on values, then Brent's method in the final bracket.
    fn intersect_polished(&self, q: &SegmentQuery) -> Result<Option<SurfacePoint>, DomainError> {
        let (mut a, mut b, mut la, mut lb) = (q.a, q.b, q.la, q.lb);
        let (mut va, mut vb) = (f64::NAN, f64::NAN);
        let (mut ka, mut kb) = (false, false);
        let tol2 = self.tolerance * self.tolerance;
        while (b - a).length_squared() > tol2 {
            let m = (a + b) * 0.5;
            if m == a || m == b {
                break;
            }
            let v = self.eval_value(m)?;
            let lm = label_of_value(v);
            if lm == la {
                (a, la, va, ka) = (m, lm, v, true);
            } else {
                (b, lb, vb, kb) = (m, lm, v, true);
            }
        }
        // The ends that bisection never moved: their values.
        if !ka {
            va = self.eval_value(a)?;
        }
        if !kb {
            vb = self.eval_value(b)?;
        }
        let mut point = (a + b) * 0.5;
        if let Some(mut z) = Brent::new(a, b, va, vb, la, lb, self.polish_tolerance) {
            while let Some(x) = z.propose() {
                z.feed(self.eval_value(x)?);
            }
            point = z.point();
        }
        Ok(Some(SurfacePoint { point, sides: (la, lb), patch: -1 }))
    }
}

/// The label of a value-carrying function's value (NaN: outside the bounds).
#[inline]
fn label_of_value(v: f64) -> Label {
    (v < 0.0) as Label
}

/// Brent's method on the segment `[a, b]` (parameter `t` in [0, 1]) as a state machine, so
/// that many segments can run it in lock step: [`Brent::propose`] gives the next point to
/// evaluate (or `None` once converged), [`Brent::feed`] takes its value. The root stays
/// bracketed by `[b, c]` (values of opposite signs), `b` the best estimate.
#[derive(Clone, Copy, Debug)]
pub struct Brent {
    p0: DVec3,
    dir: DVec3,
    a: f64,
    fa: f64,
    b: f64,
    fb: f64,
    c: f64,
    fc: f64,
    d: f64,
    e: f64,
    tol: f64,
    iterations: u32,
}

/// A safety cap on Brent iterations per segment (it converges in a handful).
const BRENT_MAX_ITERATIONS: u32 = 100;

impl Brent {
    /// The polish of the bracket `[a, b]` whose ends have values `va`, `vb` and labels `la`,
    /// `lb`, down to `tolerance` (a length): `None` when there is nothing to polish (an end
    /// outside the bounds, values whose signs are not the labels', a bracket already within
    /// the tolerance).
    pub fn new(a: DVec3, b: DVec3, va: f64, vb: f64, la: Label, lb: Label, tolerance: f64) -> Option<Brent> {
        let len = (b - a).length();
        // Below the coordinates' resolution a step moves no point.
        let resolution = 4.0 * f64::EPSILON * a.abs().max(b.abs()).max_element();
        let tolerance = tolerance.max(resolution);
        if !(va.is_finite() && vb.is_finite()) || label_of_value(va) != la || label_of_value(vb) != lb || la == lb || len <= tolerance {
            return None;
        }
        Some(Brent {
            p0: a,
            dir: b - a,
            a: 0.0,
            fa: va,
            b: 1.0,
            fb: vb,
            c: 0.0,
            fc: va,
            d: 1.0,
            e: 1.0,
            tol: tolerance / len,
            iterations: 0,
        })
    }

    /// The point at parameter `t`.
    #[inline]
    fn at(&self, t: f64) -> DVec3 {
        self.p0 + self.dir * t
    }

    /// The best estimate of the zero.
    pub fn point(&self) -> DVec3 {
        self.at(self.b)
    }

    /// The next point to evaluate, or `None` once the bracket is within the tolerance (or
    /// the best value is exactly zero).
    pub fn propose(&mut self) -> Option<DVec3> {
        if (self.fb < 0.0) == (self.fc < 0.0) {
            // The new estimate is on c's side: the bracket is [a, b].
            self.c = self.a;
            self.fc = self.fa;
            self.d = self.b - self.a;
            self.e = self.d;
        }
        if self.fc.abs() < self.fb.abs() {
            self.a = self.b;
            self.b = self.c;
            self.c = self.a;
            self.fa = self.fb;
            self.fb = self.fc;
            self.fc = self.fa;
        }
        let tol1 = 2.0 * f64::EPSILON * self.b.abs() + 0.5 * self.tol;
        let xm = 0.5 * (self.c - self.b);
        self.iterations += 1;
        if xm.abs() <= tol1 || self.fb == 0.0 || self.iterations > BRENT_MAX_ITERATIONS {
            return None;
        }
        if self.e.abs() >= tol1 && self.fa.abs() > self.fb.abs() {
            let s = self.fb / self.fa;
            let (mut p, mut q);
            if self.a == self.c {
                // Secant.
                p = 2.0 * xm * s;
                q = 1.0 - s;
            } else {
                // Inverse quadratic interpolation.
                let qq = self.fa / self.fc;
                let r = self.fb / self.fc;
                p = s * (2.0 * xm * qq * (qq - r) - (self.b - self.a) * (r - 1.0));
                q = (qq - 1.0) * (r - 1.0) * (s - 1.0);
            }
            if p > 0.0 {
                q = -q;
            } else {
                p = -p;
            }
            if 2.0 * p < (3.0 * xm * q - (tol1 * q).abs()).min((self.e * q).abs()) {
                self.e = self.d;
                self.d = p / q;
                if self.d.abs() <= tol1 {
                    // The interpolation's correction is below the tolerance: b is the zero to
                    // within it (the interpolation converges superlinearly), without the
                    // step across that would only confirm the bracket.
                    return None;
                }
            } else {
                self.d = xm;
                self.e = xm;
            }
        } else {
            self.d = xm;
            self.e = xm;
        }
        self.a = self.b;
        self.fa = self.fb;
        self.b += if self.d.abs() > tol1 { self.d } else { tol1.copysign(xm) };
        // Inside the bracket, whatever the rounding.
        let (lo, hi) = if self.a < self.c { (self.a, self.c) } else { (self.c, self.a) };
        self.b = self.b.clamp(lo, hi);
        Some(self.at(self.b))
    }

    /// The value at the point [`Brent::propose`] gave. A NaN (no value) ends the polish at
    /// the best point so far.
    pub fn feed(&mut self, v: f64) {
        if v.is_nan() {
            self.b = self.a;
            self.fb = self.fa;
            self.iterations = BRENT_MAX_ITERATIONS;
            return;
        }
        self.fb = v;
    }
}

impl<F: LabelFunction> Domain for LabeledDomain<F> {
    fn bbox(&self) -> Aabb {
        self.bounds.aabb()
    }

    fn initialize(&self, size: f64, seed: u64) -> Result<super::Initialization, DomainError> {
        super::probe_initialization(self, size, seed)
    }

    #[inline]
    fn label(&self, p: DVec3) -> Result<Label, DomainError> {
        self.eval(p)
    }

    fn intersect_segment(&self, q: &SegmentQuery) -> Result<Option<SurfacePoint>, DomainError> {
        if q.la == q.lb {
            return Ok(None);
        }
        if self.polish_tolerance > 0.0 {
            return self.intersect_polished(q);
        }
        let (mut a, mut b, mut la, mut lb) = (q.a, q.b, q.la, q.lb);
        let tol2 = self.tolerance * self.tolerance;
        while (b - a).length_squared() > tol2 {
            let m = (a + b) * 0.5;
            if m == a || m == b {
                // Floating-point resolution: the interval cannot shrink further.
                break;
            }
            let lm = self.eval(m)?;
            if lm == la {
                a = m;
                la = lm;
            } else {
                b = m;
                lb = lm;
            }
        }
        Ok(Some(SurfacePoint {
            point: (a + b) * 0.5,
            sides: (la, lb),
            patch: -1,
        }))
    }

    fn known_volumes(&self) -> Option<Vec<(Label, f64)>> {
        self.volumes.clone()
    }

    fn describe(&self) -> String {
        self.name.clone()
    }
}

/// The batch function of a [`BatchLabeledDomain`]: labels of many points, and for a domain
/// given by one scalar function also its values (see [`LabelFunction`]).
pub trait BatchLabelFunction {
    /// Does [`BatchLabelFunction::values`] answer?
    const HAS_VALUE: bool = false;
    /// The labels of `points` into `out`.
    fn labels(&self, points: &[DVec3], out: &mut [Label]) -> Result<(), DomainError>;
    /// The values of `points` into `out` (label 1 where negative), when
    /// [`BatchLabelFunction::HAS_VALUE`].
    fn values(&self, _points: &[DVec3], _out: &mut [f64]) -> Result<(), DomainError> {
        unreachable!("values of a label function")
    }
}

impl<F: Fn(&[DVec3], &mut [Label]) -> Result<(), DomainError>> BatchLabelFunction for F {
    fn labels(&self, points: &[DVec3], out: &mut [Label]) -> Result<(), DomainError> {
        self(points, out)
    }
}

/// A batch scalar function `g(points, values_out)` as a [`BatchLabelFunction`]: label 1 where
/// the value is negative.
pub struct BatchScalar<G>(pub G);

impl<G: Fn(&[DVec3], &mut [f64]) -> Result<(), DomainError>> BatchLabelFunction for BatchScalar<G> {
    const HAS_VALUE: bool = true;

    fn labels(&self, points: &[DVec3], out: &mut [Label]) -> Result<(), DomainError> {
        let mut v = vec![0.0; points.len()];
        (self.0)(points, &mut v)?;
        for (o, x) in out.iter_mut().zip(&v) {
            *o = label_of_value(*x);
        }
        Ok(())
    }

    fn values(&self, points: &[DVec3], out: &mut [f64]) -> Result<(), DomainError> {
        (self.0)(points, out)
    }
}

/// A labeled domain whose function answers many points per call (the way a JavaScript oracle
/// answers): bisection runs on all queried segments in lock step, one batch per step (and,
/// for a [`BatchScalar`], Brent's polish after it, one batch per step too).
pub struct BatchLabeledDomain<F> {
    f: F,
    bounds: Bounds,
    tolerance: f64,
    polish_tolerance: f64,
    name: String,
}

impl<F: Fn(&[DVec3], &mut [Label]) -> Result<(), DomainError>> BatchLabeledDomain<F> {
    /// As [`LabeledDomain::new`] with a batch function `f(points, labels_out)`.
    ///
    /// # Errors
    /// As [`LabeledDomain::new`].
    pub fn new(f: F, bounds: Bounds, relative_error: f64, name: impl Into<String>) -> Result<Self, DomainError> {
        BatchLabeledDomain::checked(f, bounds, relative_error, name)
    }
}

impl<G: Fn(&[DVec3], &mut [f64]) -> Result<(), DomainError>> BatchLabeledDomain<BatchScalar<G>> {
    /// As [`LabeledDomain::scalar`] with a batch function `g(points, values_out)`.
    ///
    /// # Errors
    /// As [`LabeledDomain::new`].
    pub fn scalar(g: G, bounds: Bounds, relative_error: f64, name: impl Into<String>) -> Result<Self, DomainError> {
        BatchLabeledDomain::checked(BatchScalar(g), bounds, relative_error, name)
    }
}

impl<F: BatchLabelFunction> BatchLabeledDomain<F> {
    fn checked(f: F, bounds: Bounds, relative_error: f64, name: impl Into<String>) -> Result<Self, DomainError> {
        // Reuse the checks of the single-point model.
        let probe = LabeledDomain::new(|_| Ok(0), bounds, relative_error, "")?;
        Ok(BatchLabeledDomain {
            f,
            bounds,
            tolerance: probe.tolerance,
            polish_tolerance: if F::HAS_VALUE { POLISH_RELATIVE_ERROR * bounds.radius() } else { 0.0 },
            name: name.into(),
        })
    }

    /// The points of `points` inside the bounds (all: `None`).
    fn inside(&self, points: &[DVec3]) -> Option<Vec<usize>> {
        if points.iter().all(|p| self.bounds.contains(*p)) {
            return None;
        }
        Some((0..points.len()).filter(|&i| self.bounds.contains(points[i])).collect())
    }

    /// Labels of points, 0 outside the bounds, calling `f` once for the points inside.
    fn eval_batch(&self, points: &[DVec3], out: &mut [Label]) -> Result<(), DomainError> {
        out.iter_mut().for_each(|o| *o = 0);
        let Some(inside) = self.inside(points) else {
            if points.is_empty() {
                return Ok(());
            }
            super::check_call_deadline()?;
            return self.f.labels(points, out);
        };
        if inside.is_empty() {
            return Ok(());
        }
        super::check_call_deadline()?;
        let sub: Vec<DVec3> = inside.iter().map(|&i| points[i]).collect();
        let mut lab = vec![0; sub.len()];
        self.f.labels(&sub, &mut lab)?;
        for (k, &i) in inside.iter().enumerate() {
            out[i] = lab[k];
        }
        Ok(())
    }

    /// Values of points, NaN outside the bounds, calling `f` once for the points inside.
    fn eval_values(&self, points: &[DVec3], out: &mut [f64]) -> Result<(), DomainError> {
        out.iter_mut().for_each(|o| *o = f64::NAN);
        let Some(inside) = self.inside(points) else {
            if points.is_empty() {
                return Ok(());
            }
            super::check_call_deadline()?;
            return self.f.values(points, out);
        };
        if inside.is_empty() {
            return Ok(());
        }
        super::check_call_deadline()?;
        let sub: Vec<DVec3> = inside.iter().map(|&i| points[i]).collect();
        let mut val = vec![0.0; sub.len()];
        self.f.values(&sub, &mut val)?;
        for (k, &i) in inside.iter().enumerate() {
            out[i] = val[k];
        }
        Ok(())
    }
}

impl<F: BatchLabelFunction> Domain for BatchLabeledDomain<F> {
    fn bbox(&self) -> Aabb {
        self.bounds.aabb()
    }

    fn initialize(&self, size: f64, seed: u64) -> Result<super::Initialization, DomainError> {
        super::probe_initialization(self, size, seed)
    }

    fn label(&self, p: DVec3) -> Result<Label, DomainError> {
        let mut o = [0];
        self.eval_batch(&[p], &mut o)?;
        Ok(o[0])
    }

    fn label_batch(&self, points: &[DVec3], out: &mut [Label]) -> Result<(), DomainError> {
        self.eval_batch(points, out)
    }

    fn intersect_segment(&self, q: &SegmentQuery) -> Result<Option<SurfacePoint>, DomainError> {
        let mut out = Vec::new();
        self.intersect_segments(std::slice::from_ref(q), &mut out)?;
        Ok(out[0])
    }

    fn intersect_segments(&self, qs: &[SegmentQuery], out: &mut Vec<Option<SurfacePoint>>) -> Result<(), DomainError> {
        if F::HAS_VALUE {
            return bisect_polish_lockstep(qs, self.tolerance, self.polish_tolerance, out, |p, o| self.eval_values(p, o));
        }
        bisect_lockstep(qs, self.tolerance, out, |p, o| self.eval_batch(p, o))
    }

    fn describe(&self) -> String {
        self.name.clone()
    }
}

/// How much of its bounding sphere a domain reaches: the labels of [`SPHERE_PROBES`] points
/// spread evenly just inside the sphere, in one batch. Returns how many are inside the domain
/// (label not 0) and the first of them. A domain whose inside reaches its bounding sphere is
/// cut by it (the mesh has a piece of the sphere as boundary); one that is inside at every
/// probe is most likely larger than its sphere (or inside everywhere: `() => -1`).
///
/// # Errors
/// As [`Domain::label_batch`] (the domain's function failed).
pub fn sphere_reach(domain: &dyn Domain, center: DVec3, radius: f64) -> Result<(usize, Option<DVec3>), DomainError> {
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    let r = radius * (1.0 - 1e-6);
    let points: Vec<DVec3> = (0..SPHERE_PROBES)
        .map(|k| {
            let z = 1.0 - 2.0 * (k as f64 + 0.5) / SPHERE_PROBES as f64;
            let s = (1.0 - z * z).sqrt();
            let a = golden * k as f64;
            center + DVec3::new(s * a.cos(), s * a.sin(), z) * r
        })
        .collect();
    let mut labels = vec![0; points.len()];
    domain.label_batch(&points, &mut labels)?;
    let inside = labels.iter().filter(|&&l| l != 0).count();
    let first = labels.iter().position(|&l| l != 0).map(|k| points[k]);
    Ok((inside, first))
}

/// The number of points [`sphere_reach`] probes.
pub const SPHERE_PROBES: usize = 200;

/// Bisection of many segments at once: each step evaluates the midpoints of all segments
/// still longer than `tolerance` in one batch.
pub fn bisect_lockstep(
    qs: &[SegmentQuery],
    tolerance: f64,
    out: &mut Vec<Option<SurfacePoint>>,
    mut eval: impl FnMut(&[DVec3], &mut [Label]) -> Result<(), DomainError>,
) -> Result<(), DomainError> {
    out.clear();
    let mut state: Vec<(DVec3, DVec3, Label, Label)> = qs.iter().map(|q| (q.a, q.b, q.la, q.lb)).collect();
    let tol2 = tolerance * tolerance;
    let mut active: Vec<usize> = (0..qs.len()).filter(|&i| qs[i].la != qs[i].lb).collect();
    let mut mids = Vec::new();
    let mut labels = Vec::new();
    while !active.is_empty() {
        // A segment stops at the tolerance, or where its midpoint is one of its ends
        // (floating-point resolution).
        active.retain(|&i| {
            let (a, b) = (state[i].0, state[i].1);
            let m = (a + b) * 0.5;
            (b - a).length_squared() > tol2 && m != a && m != b
        });
        if active.is_empty() {
            break;
        }
        mids.clear();
        mids.extend(active.iter().map(|&i| (state[i].0 + state[i].1) * 0.5));
        labels.clear();
        labels.resize(mids.len(), 0);
        eval(&mids, &mut labels)?;
        for (k, &i) in active.iter().enumerate() {
            let (a, b, la, lb) = &mut state[i];
            if labels[k] == *la {
                *a = mids[k];
            } else {
                *b = mids[k];
                *lb = labels[k];
            }
        }
    }
    for (i, q) in qs.iter().enumerate() {
        out.push(if q.la == q.lb {
            None
        } else {
            let (a, b, la, lb) = state[i];
            Some(SurfacePoint {
                point: (a + b) * 0.5,
                sides: (la, lb),
                patch: -1,
            })
        });
    }
    Ok(())
}

/// [`bisect_lockstep`] for a value-carrying function (`eval` writes values, NaN where there
/// is none: outside the bounds), then Brent's polish of every bracket down to
/// `polish_tolerance` in lock step: one batch for the ends bisection never moved, one per
/// step after. The points are those [`LabeledDomain::scalar`] finds one at a time.
pub fn bisect_polish_lockstep(
    qs: &[SegmentQuery],
    tolerance: f64,
    polish_tolerance: f64,
    out: &mut Vec<Option<SurfacePoint>>,
    mut eval: impl FnMut(&[DVec3], &mut [f64]) -> Result<(), DomainError>,
) -> Result<(), DomainError> {
    out.clear();
    // (a, b, la, lb, value at a, value at b): values NaN until known.
    let mut state: Vec<(DVec3, DVec3, Label, Label, f64, f64)> =
        qs.iter().map(|q| (q.a, q.b, q.la, q.lb, f64::NAN, f64::NAN)).collect();
    let mut known = vec![(false, false); qs.len()];
    let tol2 = tolerance * tolerance;
    let mut active: Vec<usize> = (0..qs.len()).filter(|&i| qs[i].la != qs[i].lb).collect();
    let polished: Vec<usize> = active.clone();
    let mut mids = Vec::new();
    let mut values = Vec::new();
    while !active.is_empty() {
        active.retain(|&i| {
            let (a, b) = (state[i].0, state[i].1);
            let m = (a + b) * 0.5;
            (b - a).length_squared() > tol2 && m != a && m != b
        });
        if active.is_empty() {
            break;
        }
        mids.clear();
        mids.extend(active.iter().map(|&i| (state[i].0 + state[i].1) * 0.5));
        values.clear();
        values.resize(mids.len(), 0.0);
        eval(&mids, &mut values)?;
        for (k, &i) in active.iter().enumerate() {
            let (a, b, la, lb, va, vb) = &mut state[i];
            let lm = label_of_value(values[k]);
            if lm == *la {
                (*a, *va) = (mids[k], values[k]);
                known[i].0 = true;
            } else {
                (*b, *lb, *vb) = (mids[k], lm, values[k]);
                known[i].1 = true;
            }
        }
    }
    // The ends bisection never moved.
    mids.clear();
    let mut slots = Vec::new();
    for &i in &polished {
        if !known[i].0 {
            mids.push(state[i].0);
            slots.push((i, 0));
        }
        if !known[i].1 {
            mids.push(state[i].1);
            slots.push((i, 1));
        }
    }
    if !mids.is_empty() {
        values.clear();
        values.resize(mids.len(), 0.0);
        eval(&mids, &mut values)?;
        for (k, &(i, end)) in slots.iter().enumerate() {
            if end == 0 {
                state[i].4 = values[k];
            } else {
                state[i].5 = values[k];
            }
        }
    }
    let mut brent: Vec<Option<Brent>> = vec![None; qs.len()];
    let mut active: Vec<usize> = Vec::new();
    for &i in &polished {
        let (a, b, la, lb, va, vb) = state[i];
        brent[i] = Brent::new(a, b, va, vb, la, lb, polish_tolerance);
        if brent[i].is_some() {
            active.push(i);
        }
    }
    while !active.is_empty() {
        mids.clear();
        active.retain(|&i| match brent[i].as_mut().expect("active").propose() {
            Some(x) => {
                mids.push(x);
                true
            }
            None => false,
        });
        if active.is_empty() {
            break;
        }
        values.clear();
        values.resize(mids.len(), 0.0);
        eval(&mids, &mut values)?;
        for (k, &i) in active.iter().enumerate() {
            brent[i].as_mut().expect("active").feed(values[k]);
        }
    }
    for (i, q) in qs.iter().enumerate() {
        out.push(if q.la == q.lb {
            None
        } else {
            let (a, b, la, lb, _, _) = state[i];
            let point = brent[i].map_or((a + b) * 0.5, |z| z.point());
            Some(SurfacePoint { point, sides: (la, lb), patch: -1 })
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests;
