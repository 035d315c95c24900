//! A domain given by a labeling function (CGAL's `Labeled_mesh_domain_3`).
//!
//! A point-to-label function (0 = outside) with a bounding sphere or box (points outside it
//! are outside the domain, without calling the function) and a relative error bound. A
//! segment crosses the surface when its end labels differ; the crossing is found by
//! bisection, down to `relative_error * radius` (radius of the bounding sphere, or half the
//! diagonal of the bounding box). The surface patch there is the pair of labels on its sides.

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

/// A labeled domain over a function `F: Fn(DVec3) -> Result<Label, DomainError>`.
pub struct LabeledDomain<F> {
    f: F,
    bounds: Bounds,
    tolerance: f64,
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
            (self.f)(p)
        } else {
            Ok(0)
        }
    }
}

impl<F: Fn(DVec3) -> Result<Label, DomainError>> Domain for LabeledDomain<F> {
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

/// A labeled domain whose function answers many points per call (the way a JavaScript oracle
/// answers): bisection runs on all queried segments in lock step, one batch per step.
pub struct BatchLabeledDomain<F> {
    f: F,
    bounds: Bounds,
    tolerance: f64,
    name: String,
}

impl<F: Fn(&[DVec3], &mut [Label]) -> Result<(), DomainError>> BatchLabeledDomain<F> {
    /// As [`LabeledDomain::new`] with a batch function `f(points, labels_out)`.
    ///
    /// # Errors
    /// As [`LabeledDomain::new`].
    pub fn new(f: F, bounds: Bounds, relative_error: f64, name: impl Into<String>) -> Result<Self, DomainError> {
        // Reuse the checks of the single-point model.
        let probe = LabeledDomain::new(|_| Ok(0), bounds, relative_error, "")?;
        Ok(BatchLabeledDomain {
            f,
            bounds,
            tolerance: probe.tolerance,
            name: name.into(),
        })
    }

    /// Labels of points, 0 outside the bounds, calling `f` once for the points inside.
    fn eval_batch(&self, points: &[DVec3], out: &mut [Label]) -> Result<(), DomainError> {
        let inside: Vec<usize> = (0..points.len()).filter(|&i| self.bounds.contains(points[i])).collect();
        out.iter_mut().for_each(|o| *o = 0);
        if inside.is_empty() {
            return Ok(());
        }
        super::check_call_deadline()?;
        if inside.len() == points.len() {
            return (self.f)(points, out);
        }
        let sub: Vec<DVec3> = inside.iter().map(|&i| points[i]).collect();
        let mut lab = vec![0; sub.len()];
        (self.f)(&sub, &mut lab)?;
        for (k, &i) in inside.iter().enumerate() {
            out[i] = lab[k];
        }
        Ok(())
    }
}

impl<F: Fn(&[DVec3], &mut [Label]) -> Result<(), DomainError>> Domain for BatchLabeledDomain<F> {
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

#[cfg(test)]
mod tests {
    use super::*;

    fn ball() -> LabeledDomain<impl Fn(DVec3) -> Result<Label, DomainError>> {
        LabeledDomain::new(
            |p: DVec3| Ok((p.length_squared() < 1.0) as Label),
            Bounds::Sphere { center: DVec3::ZERO, radius: 2.0 },
            1e-3,
            "ball",
        )
        .unwrap()
    }

    #[test]
    fn bisection_finds_the_sphere_within_tolerance() {
        let d = ball();
        let q = SegmentQuery { a: DVec3::ZERO, b: DVec3::new(1.7, 0.3, 0.1), la: 1, lb: 0 };
        let s = d.intersect_segment(&q).unwrap().unwrap();
        assert!((s.point.length() - 1.0).abs() <= d.tolerance());
        assert_eq!(s.sides, (1, 0));
        let same = SegmentQuery { lb: 1, ..q };
        assert!(d.intersect_segment(&same).unwrap().is_none());
        assert_eq!(d.label(DVec3::new(3.0, 0.0, 0.0)).unwrap(), 0);
    }

    #[test]
    fn lockstep_bisection_matches_one_at_a_time() {
        let d = ball();
        let bd = BatchLabeledDomain::new(
            |p: &[DVec3], o: &mut [Label]| {
                for (x, y) in p.iter().zip(o.iter_mut()) {
                    *y = (x.length_squared() < 1.0) as Label;
                }
                Ok(())
            },
            Bounds::Sphere { center: DVec3::ZERO, radius: 2.0 },
            1e-3,
            "ball",
        )
        .unwrap();
        let mut r = crate::rng::Rng::new(1);
        let qs: Vec<SegmentQuery> = (0..50)
            .map(|_| {
                let a = DVec3::new(r.range_f64(-0.5, 0.5), r.range_f64(-0.5, 0.5), r.range_f64(-0.5, 0.5));
                let b = a + DVec3::new(r.range_f64(-3., 3.), r.range_f64(-3., 3.), r.range_f64(-3., 3.));
                SegmentQuery { a, b, la: d.label(a).unwrap(), lb: d.label(b).unwrap() }
            })
            .collect();
        let mut o1 = Vec::new();
        let mut o2 = Vec::new();
        d.intersect_segments(&qs, &mut o1).unwrap();
        bd.intersect_segments(&qs, &mut o2).unwrap();
        assert_eq!(o1, o2);
        assert!(o1.iter().any(|x| x.is_some()));
    }

    #[test]
    fn invalid_bounds_are_errors() {
        let f = |_: DVec3| Ok(0);
        assert!(LabeledDomain::new(f, Bounds::Sphere { center: DVec3::ZERO, radius: 0.0 }, 1e-3, "x").is_err());
        assert!(LabeledDomain::new(f, Bounds::Sphere { center: DVec3::ZERO, radius: f64::NAN }, 1e-3, "x").is_err());
        assert!(LabeledDomain::new(f, Bounds::Sphere { center: DVec3::ZERO, radius: 1.0 }, 0.0, "x").is_err());
    }
}
