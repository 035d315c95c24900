//! Mesh criteria, with CGAL's names and meanings (CGALmesh section 2.3).
//!
//! * `facet_angle`: lower bound on the angles of surface triangles, in degrees.
//! * `facet_size`: upper bound on the radius of surface Delaunay balls.
//! * `facet_distance`: upper bound on the distance between a facet's circumcenter and the
//!   center of its surface Delaunay ball.
//! * `cell_radius_edge_ratio`: upper bound on circumradius / shortest edge of a tetrahedron.
//! * `cell_size`: upper bound on the circumradius of a tetrahedron.
//! * `edge_size`, `edge_distance`: spacing of the protecting balls along sharp features and
//!   the distance of feature edges to their curve.
//! * `edge_min_size`, `facet_min_size`, `cell_min_size` (CGAL 6): elements at or below their
//!   minimum size are never refined, which bounds refinement near small angles and thin parts.
//!
//! A criterion that is not given is not used (CGAL's 0). Sizes are constants, per-subdomain
//! constants or functions of the point. Each test returns `None` when the element is good and
//! `Some(priority)` when it must be refined (the larger, the earlier).

use crate::domain::thickness::ThicknessField;
use crate::domain::{Aabb, Label};
use crate::geometry::{construct, DVec3};
use std::fmt;
use std::sync::Arc;

/// A length for messages: four significant digits, scientific notation when very small or
/// large.
pub fn length(x: f64) -> String {
    if x != 0.0 && (x.abs() < 1e-3 || x.abs() >= 1e5) {
        format!("{x:.3e}")
    } else {
        let s = format!("{x:.4}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    }
}

/// A size bound: a constant, one constant per subdomain, or a function of the point.
#[derive(Clone)]
pub enum SizingField {
    /// The same bound everywhere.
    Constant(f64),
    /// `(subdomain, bound)` pairs; `default` for other subdomains. On a surface the bound is
    /// the smaller of the two sides' bounds.
    PerSubdomain {
        /// Per-subdomain bounds.
        values: Vec<(Label, f64)>,
        /// Bound elsewhere.
        default: f64,
    },
    /// A function of the point. A value that is not positive and finite is an error:
    /// [`Criteria::check_facet`] and [`Criteria::check_cell`] return it (a
    /// [`CriteriaError`] naming the criterion, the value and the point) at the first
    /// evaluation that produces it. [`Criteria::facet_is_bad`] and [`Criteria::cell_is_bad`]
    /// cannot report it: there a NaN bound never refines and a bound `<= 0` always does.
    Function(Arc<dyn Fn(DVec3) -> f64 + Send + Sync>),
}

impl fmt::Debug for SizingField {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SizingField::Constant(x) => write!(f, "{x}"),
            SizingField::PerSubdomain { values, default } => write!(f, "per-subdomain {values:?} (default {default})"),
            SizingField::Function(_) => write!(f, "function"),
        }
    }
}

impl From<f64> for SizingField {
    fn from(x: f64) -> Self {
        SizingField::Constant(x)
    }
}

impl SizingField {
    /// The bound at `p` in subdomain `label` (a cell's label; for facets use
    /// [`SizingField::at_surface`]).
    #[inline]
    pub fn at(&self, p: DVec3, label: Label) -> f64 {
        match self {
            SizingField::Constant(x) => *x,
            SizingField::PerSubdomain { values, default } => values
                .iter()
                .find(|(l, _)| *l == label)
                .map(|(_, v)| *v)
                .unwrap_or(*default),
            SizingField::Function(f) => f(p),
        }
    }

    /// The bound at surface point `p` between subdomains `sides`.
    #[inline]
    pub fn at_surface(&self, p: DVec3, sides: (Label, Label)) -> f64 {
        match self {
            SizingField::PerSubdomain { .. } => {
                let a = if sides.0 != 0 { self.at(p, sides.0) } else { f64::INFINITY };
                let b = if sides.1 != 0 { self.at(p, sides.1) } else { f64::INFINITY };
                let m = a.min(b);
                if m.is_finite() {
                    m
                } else {
                    self.at(p, 0)
                }
            }
            _ => self.at(p, sides.0),
        }
    }

    /// [`SizingField::at`], checked: a value that is not positive and finite (only a
    /// function can give one; constants are checked by [`Criteria::validate`]) is an error
    /// naming `criterion` and the point.
    ///
    /// # Errors
    /// A [`CriteriaError`] with the value.
    pub fn try_at(&self, p: DVec3, label: Label, criterion: &str) -> Result<f64, CriteriaError> {
        checked_value(self.at(p, label), p, criterion)
    }

    /// [`SizingField::at_surface`], checked as [`SizingField::try_at`].
    ///
    /// # Errors
    /// A [`CriteriaError`] with the value.
    pub fn try_at_surface(&self, p: DVec3, sides: (Label, Label), criterion: &str) -> Result<f64, CriteriaError> {
        checked_value(self.at_surface(p, sides), p, criterion)
    }

    /// The smallest constant value (for reports and defaults); `None` for functions.
    pub fn min_constant(&self) -> Option<f64> {
        match self {
            SizingField::Constant(x) => Some(*x),
            SizingField::PerSubdomain { values, default } => {
                Some(values.iter().map(|(_, v)| *v).fold(*default, f64::min))
            }
            SizingField::Function(_) => None,
        }
    }

    fn check(&self, name: &str) -> Result<(), CriteriaError> {
        let bad = |v: f64| !(v.is_finite() && v > 0.0);
        match self {
            SizingField::Constant(x) if bad(*x) => Err(CriteriaError::new(name, *x, "a positive finite length")),
            SizingField::PerSubdomain { values, default } => {
                if bad(*default) {
                    return Err(CriteriaError::new(name, *default, "a positive finite length"));
                }
                for (_, v) in values {
                    if bad(*v) {
                        return Err(CriteriaError::new(name, *v, "a positive finite length"));
                    }
                }
                Ok(())
            }
            _ => Ok(()),
        }
    }
}

/// `v` when it is a positive finite bound, else the error of a sizing function's value.
fn checked_value(v: f64, p: DVec3, criterion: &str) -> Result<f64, CriteriaError> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(CriteriaError::new(
            criterion,
            v,
            &format!(
                "a positive finite length: the sizing function returned it at ({}, {}, {}); make it positive everywhere in the domain",
                p.x, p.y, p.z
            ),
        ))
    }
}

/// An invalid criterion value.
#[derive(Clone, Debug, PartialEq)]
pub struct CriteriaError {
    /// The criterion (CGAL name).
    pub criterion: String,
    /// The value given.
    pub value: f64,
    /// What is expected.
    pub expected: String,
}

impl CriteriaError {
    fn new(criterion: &str, value: f64, expected: &str) -> Self {
        CriteriaError {
            criterion: criterion.into(),
            value,
            expected: expected.into(),
        }
    }

    /// Always [`crate::error::ErrorCode::InvalidOption`]: a criterion's value is out of range.
    pub fn code(&self) -> crate::error::ErrorCode {
        crate::error::ErrorCode::InvalidOption
    }
}

impl fmt::Display for CriteriaError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let v = self.value;
        if v != 0.0 && v.is_finite() && (v.abs() < 1e-4 || v.abs() >= 1e9) {
            write!(f, "{} = {v:e} is invalid: expected {}", self.criterion, self.expected)
        } else {
            write!(f, "{} = {v} is invalid: expected {}", self.criterion, self.expected)
        }
    }
}

impl std::error::Error for CriteriaError {}

/// The smallest radius-edge ratio of any tetrahedron: the regular one's, sqrt(6)/4.
pub const MIN_RADIUS_EDGE_RATIO: f64 = 0.612_372_435_695_794_5;

/// The refinement criteria. `None` = not used.
#[derive(Clone, Debug, Default)]
pub struct Criteria {
    /// Lower bound on surface triangle angles, degrees, in (0, 90).
    pub facet_angle: Option<f64>,
    /// Upper bound on surface Delaunay ball radii.
    pub facet_size: Option<SizingField>,
    /// Upper bound on the distance between facet circumcenter and surface Delaunay ball center.
    pub facet_distance: Option<SizingField>,
    /// Upper bound on circumradius / shortest edge of tetrahedra (> 0).
    pub cell_radius_edge_ratio: Option<f64>,
    /// Upper bound on tetrahedra circumradii.
    pub cell_size: Option<SizingField>,
    /// Upper bound on the distance between consecutive protecting-ball centers along a
    /// feature curve (CGAL's `edge_size`); with features and without it, the facet size is
    /// used.
    pub edge_size: Option<SizingField>,
    /// Upper bound on the distance between a feature edge and its curve (CGAL's
    /// `edge_distance`). Without it the feature edges follow the input polylines exactly
    /// (every bend is a vertex); with it, bends the chord stays within it of are skipped.
    pub edge_distance: Option<SizingField>,
    /// Lower bound on the spacing of protecting balls (CGAL 6's `edge_min_size`): near small
    /// angles and nearly touching features the balls shrink no further.
    pub edge_min_size: Option<f64>,
    /// A surface facet whose surface Delaunay ball radius is at most this is never refined for
    /// the facet criteria (CGAL 6's `facet_min_size`).
    pub facet_min_size: Option<f64>,
    /// A cell whose circumradius is at most this is never refined (CGAL 6's
    /// `cell_min_size`).
    pub cell_min_size: Option<f64>,
}

/// A facet's properties relevant to the criteria.
#[derive(Clone, Copy, Debug)]
pub struct FacetInfo {
    /// Triangle vertices.
    pub tri: [DVec3; 3],
    /// Surface Delaunay ball center (on the surface).
    pub center: DVec3,
    /// Surface Delaunay ball radius.
    pub radius: f64,
    /// Labels on the two sides.
    pub sides: (Label, Label),
    /// Weights of the triangle's vertices (squared radii of protecting balls; zeros for
    /// Steiner vertices).
    pub weights: [f64; 3],
}

/// Why a facet or cell fails the criteria (for statistics and tests).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Failure {
    /// Angle / radius-edge bound.
    Shape,
    /// Size bound.
    Size,
    /// Distance bound.
    Distance,
}

impl Criteria {
    /// Checks values; returns warnings for criteria that may prevent termination.
    ///
    /// # Errors
    /// A [`CriteriaError`] for NaN, non-positive sizes, an angle outside (0, 90) or a
    /// non-positive radius-edge ratio.
    pub fn validate(&self) -> Result<Vec<String>, CriteriaError> {
        let mut warnings = Vec::new();
        if let Some(a) = self.facet_angle {
            if !(a.is_finite() && a > 0.0 && a < 90.0) {
                return Err(CriteriaError::new("facet_angle", a, "an angle in degrees in (0, 90)"));
            }
            if a > 30.0 {
                warnings.push(format!(
                    "facet_angle = {a} > 30 degrees: refinement is only guaranteed to terminate up to 30; \
                     it may stop at the vertex budget"
                ));
            }
        }
        if let Some(r) = self.cell_radius_edge_ratio {
            if !(r.is_finite() && r > 0.0) {
                return Err(CriteriaError::new("cell_radius_edge_ratio", r, "a positive ratio (2 or more guarantees termination)"));
            }
            if r < MIN_RADIUS_EDGE_RATIO {
                // No tetrahedron has a smaller ratio than the regular one: refinement could
                // never end (it would only stop at a budget, or exhaust memory).
                return Err(CriteriaError::new(
                    "cell_radius_edge_ratio",
                    r,
                    "a ratio of at least 0.6124 (the regular tetrahedron's, sqrt(6)/4: no tetrahedron has less); \
                     2 or more guarantees termination",
                ));
            }
            if r < 2.0 {
                warnings.push(format!(
                    "cell_radius_edge_ratio = {r} < 2: refinement is only guaranteed to terminate from 2; \
                     it may stop at the vertex budget"
                ));
            }
        }
        for (name, f) in [
            ("facet_size", &self.facet_size),
            ("facet_distance", &self.facet_distance),
            ("cell_size", &self.cell_size),
            ("edge_size", &self.edge_size),
            ("edge_distance", &self.edge_distance),
        ] {
            if let Some(f) = f {
                f.check(name)?;
            }
        }
        for (name, v) in [
            ("edge_min_size", self.edge_min_size),
            ("facet_min_size", self.facet_min_size),
            ("cell_min_size", self.cell_min_size),
        ] {
            if let Some(v) = v {
                if !(v.is_finite() && v > 0.0) {
                    return Err(CriteriaError::new(name, v, "a positive finite length"));
                }
            }
        }
        Ok(warnings)
    }

    /// Is any size criterion given?
    pub fn has_size(&self) -> bool {
        self.facet_size.is_some() || self.facet_distance.is_some() || self.cell_size.is_some()
    }

    /// The default facet and cell size for a domain with bounding box `bbox`: 1/40 of its
    /// diagonal (the facet distance is a tenth of it).
    pub fn default_size(bbox: &Aabb) -> f64 {
        bbox.diagonal() / 40.0
    }

    /// Fills in default sizes scaled to `bbox` when no size criterion is given, and returns a
    /// message saying which (for the caller to report), or `None` when nothing changed.
    ///
    /// With a `thickness` field of the domain (see [`crate::domain::thickness`]) that has
    /// thin places (thinner than the default facet size, its cap), the sizes follow it there:
    /// facet and cell size the local thickness, facet distance a third of it, graded away
    /// from the thin places.
    pub fn with_default_sizes(&mut self, bbox: &Aabb, thickness: Option<Arc<ThicknessField>>) -> Option<String> {
        if self.has_size() {
            return None;
        }
        let size = Self::default_size(bbox);
        let dist = size / 10.0;
        let mut msg = format!(
            "no size criterion given: using facet_size = cell_size = {} and facet_distance = {} \
             (1/40 and 1/400 of the bounding box diagonal)",
            length(size),
            length(dist)
        );
        match thickness.filter(|f| f.is_thin()) {
            Some(f) => {
                let place = f.thinnest().expect("a thin field has a thinnest place");
                msg.push_str(&format!(
                    ", lowered to the local thickness where the domain is thinner (on {} of its \
                     surface; the thinnest, {} thick, near ({}, {}, {})), facet_distance to a third of it",
                    match 100.0 * f.thin_fraction() {
                        x if x < 1.0 => "under 1%".to_string(),
                        x => format!("{x:.0}%"),
                    },
                    length(place.thickness),
                    length(place.point.x),
                    length(place.point.y),
                    length(place.point.z)
                ));
                let g = f.clone();
                self.facet_size = Some(SizingField::Function(Arc::new(move |p| g.at(p))));
                let g = f.clone();
                self.cell_size = Some(SizingField::Function(Arc::new(move |p| g.at(p))));
                self.facet_distance = Some(SizingField::Function(Arc::new(move |p| crate::geometry::fmin(dist, f.at(p) / 3.0))));
            }
            None => {
                self.facet_size = Some(SizingField::Constant(size));
                self.facet_distance = Some(SizingField::Constant(dist));
                self.cell_size = Some(SizingField::Constant(size));
            }
        }
        Some(msg)
    }

    /// A typical target spacing for initial points: the smallest constant facet size, or a
    /// fraction of the box.
    pub fn spacing_hint(&self, bbox: &Aabb) -> f64 {
        let c = [&self.facet_size, &self.cell_size]
            .iter()
            .filter_map(|f| f.as_ref().and_then(|f| f.min_constant()))
            .fold(f64::INFINITY, crate::geometry::fmin);
        if c.is_finite() {
            c
        } else {
            bbox.diagonal() / 40.0
        }
    }

    /// Tests a surface facet; `Some((priority, failure))` when it must be refined. A facet
    /// whose ball radius is at most `facet_min_size` is good.
    pub fn facet_is_bad(&self, f: &FacetInfo) -> Option<(f64, Failure)> {
        if self.facet_min_size.is_some_and(|m| f.radius <= m) {
            return None;
        }
        if let Some(s) = &self.facet_size {
            let b = s.at_surface(f.center, f.sides);
            if f.radius > b {
                return Some((f.radius, Failure::Size));
            }
        }
        let weighted = f.weights != [0.0; 3];
        if let Some(a) = self.facet_angle {
            if !weighted {
                let m = construct::triangle_min_angle_deg(f.tri[0], f.tri[1], f.tri[2]);
                if m < a {
                    return Some((f.radius, Failure::Shape));
                }
            } else if let Some(o) = construct::triangle_orthocenter(f.tri[0], f.weights[0], f.tri[1], f.weights[1], f.tri[2], f.weights[2]) {
                // With a protecting ball among the vertices the Euclidean angles say little
                // (a ball's vertex sees every nearby pair of Steiner points under a small
                // angle): the shape is the ratio of the radius of the triangle's orthogonal
                // circle to its shortest edge, bounded as for an unweighted triangle whose
                // smallest angle is facet_angle (R / l = 1 / (2 sin a)), as CGAL does.
                let r2 = (o - f.tri[0]).length_squared() - f.weights[0];
                let l2 = crate::geometry::fmin(
                    (f.tri[0] - f.tri[1]).length_squared(),
                    crate::geometry::fmin((f.tri[1] - f.tri[2]).length_squared(), (f.tri[2] - f.tri[0]).length_squared()),
                );
                let s = a.to_radians().sin();
                if r2 > 0.0 && 4.0 * s * s * r2 > l2 {
                    return Some((f.radius, Failure::Shape));
                }
            }
        }
        if let Some(dist) = &self.facet_distance {
            let b = dist.at_surface(f.center, f.sides);
            let cc = if weighted {
                construct::triangle_orthocenter(f.tri[0], f.weights[0], f.tri[1], f.weights[1], f.tri[2], f.weights[2])
            } else {
                construct::triangle_circumcenter(f.tri[0], f.tri[1], f.tri[2])
            };
            if let Some(cc) = cc {
                if (cc - f.center).length() > b {
                    return Some((f.radius, Failure::Distance));
                }
            }
        }
        None
    }

    /// [`Criteria::facet_is_bad`] with the sizing functions' values checked.
    ///
    /// # Errors
    /// A [`CriteriaError`] when `facet_size` or `facet_distance` is a function that returns a
    /// value that is not positive and finite at the facet's surface Delaunay ball center.
    pub fn check_facet(&self, f: &FacetInfo) -> Result<Option<(f64, Failure)>, CriteriaError> {
        if let Some(s @ SizingField::Function(_)) = &self.facet_size {
            s.try_at_surface(f.center, f.sides, "facet_size")?;
        }
        if let Some(d @ SizingField::Function(_)) = &self.facet_distance {
            d.try_at_surface(f.center, f.sides, "facet_distance")?;
        }
        Ok(self.facet_is_bad(f))
    }

    /// [`Criteria::cell_is_bad`] with the sizing function's value checked.
    ///
    /// # Errors
    /// A [`CriteriaError`] when `cell_size` is a function that returns a value that is not
    /// positive and finite at `cc`.
    pub fn check_cell(&self, tet: &[DVec3; 4], cc: DVec3, r: f64, label: Label) -> Result<Option<(f64, Failure)>, CriteriaError> {
        if let Some(s @ SizingField::Function(_)) = &self.cell_size {
            s.try_at(cc, label, "cell_size")?;
        }
        Ok(self.cell_is_bad(tet, cc, r, label))
    }

    /// Tests a cell of subdomain `label` with circumcenter `cc` and circumradius `r`.
    pub fn cell_is_bad(&self, tet: &[DVec3; 4], cc: DVec3, r: f64, label: Label) -> Option<(f64, Failure)> {
        if self.cell_min_size.is_some_and(|m| r <= m) {
            return None;
        }
        if let Some(s) = &self.cell_size {
            if r > s.at(cc, label) {
                return Some((r, Failure::Size));
            }
        }
        if let Some(b) = self.cell_radius_edge_ratio {
            let mut m = f64::INFINITY;
            for i in 0..4 {
                for j in i + 1..4 {
                    m = crate::geometry::fmin(m, (tet[i] - tet[j]).length_squared());
                }
            }
            if r > b * m.sqrt() {
                return Some((r, Failure::Shape));
            }
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn validation() {
        let c = Criteria { facet_angle: Some(95.0), ..Default::default() };
        assert!(c.validate().is_err());
        let c = Criteria { facet_size: Some(SizingField::Constant(-1.0)), ..Default::default() };
        assert_eq!(c.validate().unwrap_err().criterion, "facet_size");
        let c = Criteria { cell_size: Some(SizingField::Constant(f64::NAN)), ..Default::default() };
        assert!(c.validate().is_err());
        let c = Criteria { facet_angle: Some(35.0), cell_radius_edge_ratio: Some(1.5), ..Default::default() };
        assert_eq!(c.validate().unwrap().len(), 2);
        let c = Criteria { facet_angle: Some(30.0), cell_radius_edge_ratio: Some(2.0), ..Default::default() };
        assert!(c.validate().unwrap().is_empty());
    }

    #[test]
    fn sizing_function_values_that_are_not_positive_and_finite_are_errors() {
        let f = SizingField::Function(Arc::new(|p: DVec3| if p.x > 0.0 { 0.1 } else if p.x < -0.5 { f64::NAN } else { -1.0 }));
        let c = Criteria { facet_size: Some(f.clone()), cell_size: Some(f), ..Default::default() };
        let tri = [DVec3::ZERO, DVec3::X, DVec3::Y];
        let at = |x: f64| FacetInfo { tri, center: DVec3::new(x, 0.0, 0.0), radius: 0.05, sides: (1, 0), weights: [0.0; 3] };
        assert_eq!(c.check_facet(&at(0.5)), Ok(None));
        let e = c.check_facet(&at(-0.2)).unwrap_err();
        assert_eq!((e.criterion.as_str(), e.value), ("facet_size", -1.0));
        assert!(e.to_string().contains("(-0.2, 0, 0)"), "{e}");
        let e = c.check_facet(&at(-0.7)).unwrap_err();
        assert!(e.value.is_nan());
        let tet = [DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z];
        assert!(c.check_cell(&tet, DVec3::splat(0.5), 0.87, 1).unwrap().is_some());
        let e = c.check_cell(&tet, DVec3::splat(-0.6), 0.87, 1).unwrap_err();
        assert_eq!(e.criterion, "cell_size");
        // Constants are validated up front and pass here.
        let k = Criteria { facet_size: Some(0.5.into()), ..Default::default() };
        assert_eq!(k.check_facet(&at(-0.7)), Ok(None));
    }

    #[test]
    fn defaults_only_without_sizes() {
        let b = Aabb::new(DVec3::splat(-1.0), DVec3::splat(1.0));
        let mut c = Criteria::default();
        assert!(c.with_default_sizes(&b, None).is_some());
        assert!(c.facet_size.is_some() && c.cell_size.is_some() && c.facet_distance.is_some());
        let mut c = Criteria { facet_distance: Some(0.1.into()), ..Default::default() };
        assert!(c.with_default_sizes(&b, None).is_none());
        assert!(c.facet_size.is_none());
    }

    #[test]
    fn facet_and_cell_tests() {
        let c = Criteria {
            facet_angle: Some(30.0),
            facet_size: Some(0.5.into()),
            facet_distance: Some(0.1.into()),
            cell_radius_edge_ratio: Some(2.0),
            cell_size: Some(SizingField::PerSubdomain { values: vec![(2, 0.1)], default: 1.0 }),
            ..Default::default()
        };
        let tri = [DVec3::ZERO, DVec3::X, DVec3::new(0.5, 0.866, 0.0)];
        let good = FacetInfo { tri, center: DVec3::new(0.5, 0.2887, 0.01), radius: 0.58, sides: (1, 0), weights: [0.0; 3] };
        assert_eq!(c.facet_is_bad(&good).map(|x| x.1), Some(Failure::Size));
        let small = FacetInfo { radius: 0.4, ..good };
        assert_eq!(c.facet_is_bad(&small), None);
        let far = FacetInfo { center: DVec3::new(0.5, 0.2887, 0.2), ..small };
        assert_eq!(c.facet_is_bad(&far).map(|x| x.1), Some(Failure::Distance));
        let flat = FacetInfo { tri: [DVec3::ZERO, DVec3::X, DVec3::new(0.5, 0.1, 0.0)], ..small };
        assert_eq!(c.facet_is_bad(&flat).map(|x| x.1), Some(Failure::Shape));
        let tet = [DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z];
        assert_eq!(c.cell_is_bad(&tet, DVec3::splat(0.5), 0.87, 1), None);
        assert_eq!(c.cell_is_bad(&tet, DVec3::splat(0.5), 0.87, 2).map(|x| x.1), Some(Failure::Size));
        let thin = [DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z * 0.1];
        assert_eq!(c.cell_is_bad(&thin, DVec3::splat(0.5), 0.9, 1).map(|x| x.1), Some(Failure::Shape));
    }
}
