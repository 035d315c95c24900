//! Sharp features of a domain: corners and curves (CGALmesh section 2.5).
//!
//! A [`FeatureGraph`] lists the corners (points where the surface is not smooth and that the
//! mesh must have as vertices) and the curves between them (creases, the rims of open parts,
//! the curves where more than two subdomains meet, user polylines): each curve is a polyline
//! whose ends are corners, or a closed loop. The graph is oracle knowledge: it is detected
//! from a triangle surface ([`detect`]) or given by the user ([`FeatureGraph::from_polylines`]);
//! the protecting balls that make the mesh follow it are placed by the refiner
//! ([`crate::refine::protect`]), which asks curves for points at given arc lengths
//! ([`Curve::point_at`]).
//!
//! Detection on a polyhedral input (CGAL's `detect_features(angle)`, and the borders between
//! the faces of a CAD model) is in [`super::detect`]: creases by dihedral angle, boundaries,
//! non-manifold edges, subdomain junctions and face borders, chained into curves between
//! corners.

use crate::util::sort::CompactSort;
use crate::geometry::DVec3;
use crate::model::Polyline;
use std::collections::BTreeMap;
use std::fmt;

/// A curve vertex where the curve turns by more than this many degrees becomes a corner: the
/// protecting balls on either side of a sharp turn are then sized as at a corner.
pub const CORNER_TURN_DEG: f64 = 60.0;

/// One curve of the feature graph: a polyline from corner to corner, or a closed loop.
#[derive(Clone, Debug, PartialEq)]
pub struct Curve {
    /// The polyline's points in order; a closed loop repeats its first point at the end.
    pub points: Vec<DVec3>,
    /// Is this a closed loop (no corner on it)?
    pub closed: bool,
    /// Corner index at the first point (`None` for a closed loop).
    pub start: Option<u32>,
    /// Corner index at the last point (`None` for a closed loop).
    pub end: Option<u32>,
    /// Patch ids of the surface around the curve (sorted, distinct; empty when unknown).
    pub patches: Vec<i32>,
    /// Arc length at each point.
    arc: Vec<f64>,
}

impl Curve {
    /// A curve through `points` (at least two, consecutive points distinct). A closed loop
    /// repeats its first point at the end.
    pub fn new(points: Vec<DVec3>, start: Option<u32>, end: Option<u32>, patches: Vec<i32>) -> Curve {
        let closed = points.len() > 2 && points.first() == points.last() && start.is_none();
        let mut arc = Vec::with_capacity(points.len());
        let mut s = 0.0;
        for (k, p) in points.iter().enumerate() {
            if k > 0 {
                s += (*p - points[k - 1]).length();
            }
            arc.push(s);
        }
        Curve { points, closed, start, end, patches, arc }
    }

    /// Its length.
    pub fn length(&self) -> f64 {
        *self.arc.last().unwrap_or(&0.0)
    }

    /// Arc length at each point.
    pub fn arc_lengths(&self) -> &[f64] {
        &self.arc
    }

    /// The point at arc length `s` (clamped to the curve; wrapped around a closed loop).
    pub fn point_at(&self, s: f64) -> DVec3 {
        let len = self.length();
        let s = if self.closed && len > 0.0 { s.rem_euclid(len) } else { s.clamp(0.0, len) };
        // The segment [arc[k], arc[k + 1]] containing s.
        let k = match self.arc.binary_search_by(|a| a.partial_cmp(&s).unwrap()) {
            Ok(k) => return self.points[k],
            Err(k) => k.clamp(1, self.points.len() - 1) - 1,
        };
        let (a, b) = (self.arc[k], self.arc[k + 1]);
        let t = if b > a { (s - a) / (b - a) } else { 0.0 };
        self.points[k] + (self.points[k + 1] - self.points[k]) * t
    }

    /// The turning angle (radians) of the polyline at interior point `k`: 0 where it goes
    /// straight on. For a closed loop, point 0 (= the last) is interior too.
    pub fn turning_angle(&self, k: usize) -> f64 {
        let n = self.points.len();
        let (prev, next) = if k == 0 || k == n - 1 {
            if !self.closed {
                return 0.0;
            }
            (self.points[n - 2], self.points[1])
        } else {
            (self.points[k - 1], self.points[k + 1])
        };
        let u = (self.points[k] - prev).normalize_or_zero();
        let v = (next - self.points[k]).normalize_or_zero();
        u.dot(v).clamp(-1.0, 1.0).acos()
    }

    /// Distance from `p` to the part of the polyline between arc lengths `s0 <= s1` (for a
    /// closed loop `s1` may exceed the length: the part wraps around).
    pub fn distance_to_part(&self, p: DVec3, s0: f64, s1: f64) -> f64 {
        let len = self.length();
        let mut best = f64::INFINITY;
        let mut seg = |a: DVec3, b: DVec3| {
            best = best.min(point_segment_distance(p, a, b));
        };
        let mut walk = |lo: f64, hi: f64| {
            let mut prev = self.point_at(lo);
            for (k, &a) in self.arc.iter().enumerate() {
                if a > lo && a < hi {
                    seg(prev, self.points[k]);
                    prev = self.points[k];
                }
            }
            seg(prev, self.point_at(hi));
        };
        if self.closed && s1 > len {
            walk(s0, len);
            walk(0.0, s1 - len);
        } else {
            walk(s0, s1.min(len));
        }
        best
    }
}

/// Distance from `p` to the segment `[a, b]`.
pub fn point_segment_distance(p: DVec3, a: DVec3, b: DVec3) -> f64 {
    let d = b - a;
    let l2 = d.length_squared();
    let t = if l2 > 0.0 { crate::geometry::fclamp((p - a).dot(d) / l2, 0.0, 1.0) } else { 0.0 };
    (a + d * t - p).length()
}

/// Corners and curves. See the module documentation.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FeatureGraph {
    /// Corner positions.
    pub corners: Vec<DVec3>,
    /// Curves; curve `k` has polyline id `k + 1` in the output (`edgeLabels`).
    pub curves: Vec<Curve>,
    /// What was merged or chained when the graph was made from user polylines (see
    /// [`super::polylines`]), for the user: the protection reports them as warnings.
    pub notes: Vec<String>,
}

/// Why a set of polylines or a feature request cannot be used.
#[derive(Clone, Debug, PartialEq)]
pub struct FeatureError {
    /// What is wrong, where, and how to fix it.
    pub message: String,
}

impl fmt::Display for FeatureError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for FeatureError {}

fn ferr(m: String) -> FeatureError {
    FeatureError { message: m }
}

impl FeatureGraph {
    /// Is there no feature at all?
    pub fn is_empty(&self) -> bool {
        self.corners.is_empty() && self.curves.is_empty()
    }

    /// The graph of user polylines: every polyline is a curve; its end points are corners
    /// (ends at the same position are one corner); a polyline whose last point repeats its
    /// first is a closed loop. A polyline that passes through a corner (at one of its points)
    /// is split there; sharp turns (more than [`CORNER_TURN_DEG`]) become corners.
    ///
    /// # Errors
    /// A [`FeatureError`] naming the polyline (1-based, in input order) and point for: fewer
    /// than two points, a point that is not finite (or beyond 1e30), two consecutive equal
    /// points, a point repeated elsewhere in the same polyline (other than closing a loop),
    /// or two polylines that cross or touch away from their points (split them there).
    pub fn from_polylines(polylines: &[Polyline]) -> Result<FeatureGraph, FeatureError> {
        for (i, pl) in polylines.iter().enumerate() {
            let n = pl.points.len();
            if n < 2 {
                return Err(ferr(format!("polyline {}: it has {n} point(s); a polyline needs at least two", i + 1)));
            }
            for (k, p) in pl.points.iter().enumerate() {
                if !crate::geometry::is_valid_point(*p) {
                    return Err(ferr(format!(
                        "polyline {}: point {} ({}, {}, {}) is not finite or exceeds 1e30",
                        i + 1,
                        k + 1,
                        p.x,
                        p.y,
                        p.z
                    )));
                }
                if k > 0 && pl.points[k - 1] == *p {
                    return Err(ferr(format!(
                        "polyline {}: points {} and {} are the same point ({}, {}, {}); remove the repetition",
                        i + 1,
                        k,
                        k + 1,
                        p.x,
                        p.y,
                        p.z
                    )));
                }
            }
        }
        // Repeated segments merged, pieces chained, overlaps refused; then every chain is named
        // after the input polylines it comes from.
        let cleaned = super::polylines::clean(polylines)?;
        let names: Vec<String> = cleaned
            .sources
            .iter()
            .map(|s| match s.as_slice() {
                [one] => format!("polyline {one}"),
                many => format!("the curve chained from polylines {}", many.iter().map(|x| x.to_string()).collect::<Vec<_>>().join(", ")),
            })
            .collect();
        let polylines = &cleaned.polylines[..];
        for (i, pl) in polylines.iter().enumerate() {
            let n = pl.points.len();
            // Repeated points (other than a closed loop's last point).
            let mut seen: BTreeMap<[u64; 3], usize> = BTreeMap::new();
            let m = if n > 2 && pl.points[0] == pl.points[n - 1] { n - 1 } else { n };
            for k in 0..m {
                let p = pl.points[k];
                if let Some(j) = seen.insert(key(p), k) {
                    return Err(ferr(format!(
                        "{}: points {} and {} are the same point ({}, {}, {}): a polyline may only \
                         repeat its first point at its end (a closed loop); split it into two polylines",
                        names[i],
                        j + 1,
                        k + 1,
                        p.x,
                        p.y,
                        p.z
                    )));
                }
            }
        }
        check_crossings(polylines, &names)?;
        let mut g = FeatureGraph { notes: cleaned.notes.clone(), ..Default::default() };
        // Corners: open polylines' ends, merged by position.
        let mut corner_of: BTreeMap<[u64; 3], u32> = BTreeMap::new();
        let mut corner = |g: &mut FeatureGraph, p: DVec3| -> u32 {
            *corner_of.entry(key(p)).or_insert_with(|| {
                g.corners.push(p);
                (g.corners.len() - 1) as u32
            })
        };
        for pl in polylines {
            let n = pl.points.len();
            if !(n > 2 && pl.points[0] == pl.points[n - 1]) {
                corner(&mut g, pl.points[0]);
                corner(&mut g, pl.points[n - 1]);
            }
        }
        // Split every polyline at the corners it passes through.
        let corner_keys: BTreeMap<[u64; 3], u32> = g.corners.iter().enumerate().map(|(i, p)| (key(*p), i as u32)).collect();
        for pl in polylines {
            let pts = &pl.points;
            let n = pts.len();
            let closed = n > 2 && pts[0] == pts[n - 1];
            let cuts: Vec<usize> = (0..n).filter(|&k| corner_keys.contains_key(&key(pts[k]))).collect();
            if closed && cuts.is_empty() {
                g.curves.push(Curve::new(pts.clone(), None, None, Vec::new()));
                continue;
            }
            if closed {
                // Rotate the loop to start at its first corner.
                let c0 = cuts[0];
                let mut rot: Vec<DVec3> = pts[c0..n - 1].to_vec();
                rot.extend_from_slice(&pts[..=c0]);
                let cuts: Vec<usize> = (0..rot.len()).filter(|&k| corner_keys.contains_key(&key(rot[k]))).collect();
                push_pieces(&mut g, &rot, &cuts, &corner_keys);
            } else {
                push_pieces(&mut g, pts, &cuts, &corner_keys);
            }
        }
        g.split_sharp_turns();
        Ok(g)
    }

    /// Adds the corners and curves of `other` (corner indices shifted). Corners at the same
    /// position are kept apart: give each feature once.
    pub fn extend(&mut self, other: FeatureGraph) {
        let base = self.corners.len() as u32;
        self.corners.extend(other.corners);
        self.notes.extend(other.notes);
        for mut c in other.curves {
            c.start = c.start.map(|x| x + base);
            c.end = c.end.map(|x| x + base);
            self.curves.push(c);
        }
    }

    /// Splits every curve at the points where it turns by more than [`CORNER_TURN_DEG`]
    /// (those become corners).
    pub fn split_sharp_turns(&mut self) {
        let limit = CORNER_TURN_DEG.to_radians();
        let curves = std::mem::take(&mut self.curves);
        for c in curves {
            let n = c.points.len();
            let sharp: Vec<usize> = (0..n)
                .filter(|&k| (k > 0 && k < n - 1 || (c.closed && k == 0)) && c.turning_angle(k) > limit)
                .collect();
            if sharp.is_empty() {
                self.curves.push(c);
                continue;
            }
            let mut pts = c.points.clone();
            let mut idx = sharp.clone();
            let (start, end) = if c.closed {
                // Start the loop at its first sharp point.
                let s0 = sharp[0];
                let mut rot: Vec<DVec3> = pts[s0..n - 1].to_vec();
                rot.extend_from_slice(&pts[..=s0]);
                idx = sharp.iter().map(|&k| (k + n - 1 - s0) % (n - 1)).collect();
                idx.compact_sort();
                pts = rot;
                let cid = self.corners.len() as u32;
                self.corners.push(pts[0]);
                (cid, cid)
            } else {
                (c.start.unwrap_or(u32::MAX), c.end.unwrap_or(u32::MAX))
            };
            let mut prev_k = 0usize;
            let mut prev_corner = start;
            for &k in idx.iter().filter(|&&k| k > 0 && k < pts.len() - 1) {
                let cid = self.corners.len() as u32;
                self.corners.push(pts[k]);
                self.curves.push(Curve::new(pts[prev_k..=k].to_vec(), opt(prev_corner), Some(cid), c.patches.clone()));
                prev_k = k;
                prev_corner = cid;
            }
            let last = pts.len() - 1;
            self.curves.push(Curve::new(pts[prev_k..=last].to_vec(), opt(prev_corner), opt(end), c.patches.clone()));
        }
    }

    /// Number of polylines (curves).
    pub fn num_curves(&self) -> usize {
        self.curves.len()
    }
}

fn opt(c: u32) -> Option<u32> {
    (c != u32::MAX).then_some(c)
}

/// An exact key of a point, for merging equal positions (0.0 and -0.0 are one).
fn key(p: DVec3) -> [u64; 3] {
    let k = |x: f64| if x == 0.0 { 0 } else { x.to_bits() };
    [k(p.x), k(p.y), k(p.z)]
}

/// The pieces of an open polyline between consecutive cut points (which include both ends).
fn push_pieces(g: &mut FeatureGraph, pts: &[DVec3], cuts: &[usize], corners: &BTreeMap<[u64; 3], u32>) {
    for w in cuts.windows(2) {
        let (a, b) = (w[0], w[1]);
        if b == a {
            continue;
        }
        g.curves.push(Curve::new(
            pts[a..=b].to_vec(),
            corners.get(&key(pts[a])).copied(),
            corners.get(&key(pts[b])).copied(),
            Vec::new(),
        ));
    }
}

/// Error when two polylines (or two non-adjacent segments of one) cross or touch away from
/// shared points: the features would meet at a point that is no corner.
fn check_crossings(polylines: &[Polyline], names: &[String]) -> Result<(), FeatureError> {
    // Segments, bucketed on a grid of about the mean segment length.
    let mut segs: Vec<(usize, usize, DVec3, DVec3)> = Vec::new();
    for (i, pl) in polylines.iter().enumerate() {
        for k in 0..pl.points.len() - 1 {
            segs.push((i, k, pl.points[k], pl.points[k + 1]));
        }
    }
    if segs.len() > 2_000_000 {
        return Ok(());
    }
    let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
    let mut total = 0.0;
    for s in &segs {
        lo = lo.min(s.2.min(s.3));
        hi = hi.max(s.2.max(s.3));
        total += (s.3 - s.2).length();
    }
    let diag = (hi - lo).length().max(f64::MIN_POSITIVE);
    let cell = (total / segs.len() as f64).max(diag * 1e-6);
    let tol = diag * 1e-12;
    let idx = |x: f64| (x / cell).floor() as i64;
    let mut grid: std::collections::HashMap<(i64, i64, i64), Vec<u32>> = std::collections::HashMap::new();
    for (n, s) in segs.iter().enumerate() {
        let a = s.2.min(s.3) - lo;
        let b = s.2.max(s.3) - lo;
        for x in idx(a.x)..=idx(b.x) {
            for y in idx(a.y)..=idx(b.y) {
                for z in idx(a.z)..=idx(b.z) {
                    grid.entry((x, y, z)).or_default().push(n as u32);
                }
            }
        }
    }
    let mut keys: Vec<&(i64, i64, i64)> = grid.keys().collect();
    keys.compact_sort();
    for kk in keys {
        let list = &grid[kk];
        for (x, &m) in list.iter().enumerate() {
            for &n in &list[x + 1..] {
                let (s, t) = (&segs[m as usize], &segs[n as usize]);
                // Segments sharing an end point meet there: allowed (the shared point is a
                // vertex of both; a corner or a consecutive pair).
                let shared = [s.2, s.3].iter().any(|p| *p == t.2 || *p == t.3);
                if shared {
                    continue;
                }
                if segment_segment_distance(s.2, s.3, t.2, t.3) <= tol {
                    let what = if s.0 == t.0 {
                        format!("{} crosses itself (segments {} and {})", names[s.0], s.1 + 1, t.1 + 1)
                    } else {
                        format!("{} and {} cross or touch (segments {} and {})", names[s.0], names[t.0], s.1 + 1, t.1 + 1)
                    };
                    return Err(ferr(format!(
                        "{what} away from their points: features may only meet at shared end points; \
                         split the polylines where they meet"
                    )));
                }
            }
        }
    }
    Ok(())
}

/// Distance between segments `[a, b]` and `[c, d]`.
pub fn segment_segment_distance(a: DVec3, b: DVec3, c: DVec3, d: DVec3) -> f64 {
    let u = b - a;
    let v = d - c;
    let w = a - c;
    let (aa, bb, cc, dd, ee) = (u.dot(u), u.dot(v), v.dot(v), u.dot(w), v.dot(w));
    let den = aa * cc - bb * bb;
    let mut best = f64::INFINITY;
    if den > 1e-30 * aa * cc {
        let s = ((bb * ee - cc * dd) / den).clamp(0.0, 1.0);
        let t = ((aa * ee - bb * dd) / den).clamp(0.0, 1.0);
        best = (a + u * s - (c + v * t)).length();
    }
    best.min(point_segment_distance(a, c, d))
        .min(point_segment_distance(b, c, d))
        .min(point_segment_distance(c, a, b))
        .min(point_segment_distance(d, a, b))
}

// Detection on triangle surfaces lives in `super::detect` (corners, creases, face borders).
pub use super::detect::{detect, detect_with, Detected, FaceIds};

#[cfg(test)]
mod tests {
    use super::*;

    /// A closed axis-aligned box [0,1]^3 as 12 outward triangles.
    fn cube() -> (Vec<DVec3>, Vec<[u32; 3]>) {
        let v: Vec<DVec3> = (0..8).map(|i| DVec3::new((i & 1) as f64, ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64)).collect();
        let quads = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]];
        let mut t = Vec::new();
        for q in quads {
            t.push([q[0], q[1], q[2]]);
            t.push([q[0], q[2], q[3]]);
        }
        (v, t)
    }

    #[test]
    fn a_cube_has_eight_corners_twelve_creases_and_six_patches() {
        let (v, t) = cube();
        let sides = vec![(1, 0); t.len()];
        let d = detect(&v, &t, &sides, 60.0);
        assert_eq!(d.graph.corners.len(), 8);
        assert_eq!(d.graph.curves.len(), 12);
        assert_eq!(d.feature_edges, 12);
        let mut p = d.patches.clone();
        p.compact_sort();
        p.dedup();
        assert_eq!(p.len(), 6);
        for c in &d.graph.curves {
            assert_eq!(c.points.len(), 2);
            assert!((c.length() - 1.0).abs() < 1e-15);
            assert_eq!(c.patches.len(), 2, "each cube edge separates two faces");
            assert!(c.start.is_some() && c.end.is_some());
        }
        // The face diagonals are not creases (flat).
        let d = detect(&v, &t, &sides, 100.0);
        assert!(d.graph.curves.is_empty(), "at 100 degrees a right angle is no crease");
    }

    #[test]
    fn polylines_are_checked_and_split_at_corners() {
        let p = |x: f64, y: f64| DVec3::new(x, y, 0.0);
        let a = Polyline { points: vec![p(0.0, 0.0), p(1.0, 0.0), p(2.0, 0.0)] };
        let b = Polyline { points: vec![p(1.0, 0.0), p(1.0, 1.0)] };
        let g = FeatureGraph::from_polylines(&[a.clone(), b]).unwrap();
        // b starts on a's interior point: a is split there (3 curves, 4 corners).
        assert_eq!(g.corners.len(), 4);
        assert_eq!(g.curves.len(), 3);
        let loop_ = Polyline { points: vec![p(0.0, 2.0), p(1.0, 2.0), p(0.5, 2.5), p(0.0, 2.0)] };
        let g = FeatureGraph::from_polylines(&[loop_]).unwrap();
        // A triangle loop turns by 120+ degrees at every point: three corners.
        assert_eq!(g.corners.len(), 3);
        assert_eq!(g.curves.len(), 3);
        let circle = Polyline {
            points: (0..=64).map(|k| {
                let t = (k % 64) as f64 / 64.0 * std::f64::consts::TAU;
                DVec3::new(t.cos(), t.sin(), 0.0)
            }).collect(),
        };
        let g = FeatureGraph::from_polylines(&[circle]).unwrap();
        assert_eq!((g.corners.len(), g.curves.len()), (0, 1));
        assert!(g.curves[0].closed);
        assert!((g.curves[0].length() - std::f64::consts::TAU).abs() < 0.01);
        // Errors.
        let bad = |pl: Vec<DVec3>| FeatureGraph::from_polylines(&[Polyline { points: pl }]).unwrap_err().message;
        assert!(bad(vec![p(0.0, 0.0)]).contains("at least two"));
        assert!(bad(vec![p(0.0, 0.0), p(0.0, 0.0), p(1.0, 0.0)]).contains("same point"));
        assert!(bad(vec![p(0.0, 0.0), p(f64::NAN, 0.0)]).contains("not finite"));
        // Going back over a segment: the repetition is merged (with a note), the point where
        // three pieces then meet is a corner.
        let g = FeatureGraph::from_polylines(&[Polyline { points: vec![p(0.0, 0.0), p(1.0, 0.0), p(1.0, 1.0), p(1.0, 0.0), p(2.0, 0.0)] }]).unwrap();
        assert!(g.notes[0].contains("merged"), "{:?}", g.notes);
        assert_eq!((g.curves.len(), g.corners.len()), (3, 4));
        let cross = FeatureGraph::from_polylines(&[
            Polyline { points: vec![p(0.0, 0.0), p(2.0, 2.0)] },
            Polyline { points: vec![p(0.0, 2.0), p(2.0, 0.0)] },
        ]);
        assert!(cross.unwrap_err().message.contains("cross"));
        let _ = a;
    }

    #[test]
    fn curve_points_by_arc_length() {
        let c = Curve::new(vec![DVec3::ZERO, DVec3::X, DVec3::new(1.0, 2.0, 0.0)], Some(0), Some(1), vec![]);
        assert_eq!(c.length(), 3.0);
        assert_eq!(c.point_at(0.5), DVec3::new(0.5, 0.0, 0.0));
        assert_eq!(c.point_at(2.0), DVec3::new(1.0, 1.0, 0.0));
        assert_eq!(c.point_at(9.0), DVec3::new(1.0, 2.0, 0.0));
        assert!((c.turning_angle(1) - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        assert!((c.distance_to_part(DVec3::new(2.0, 1.5, 0.0), 1.0, 3.0) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn a_cone_apex_is_an_isolated_corner() {
        // A cone: apex above a 32-gon base (the base rim is a crease, the apex a corner).
        let n = 32;
        let mut v = vec![DVec3::new(0.0, 0.0, 1.0), DVec3::ZERO];
        for k in 0..n {
            let t = k as f64 / n as f64 * std::f64::consts::TAU;
            v.push(DVec3::new(t.cos(), t.sin(), 0.0));
        }
        let mut t = Vec::new();
        for k in 0..n as u32 {
            let (a, b) = (2 + k, 2 + (k + 1) % n as u32);
            t.push([0, a, b]);
            t.push([1, b, a]);
        }
        let d = detect(&v, &t, &vec![(1, 0); t.len()], 60.0);
        // The base rim: a closed loop (90-45 = 45 degrees... the slope is 45: dihedral
        // deviation 135 > 60); the base center is flat; the apex spreads.
        assert_eq!(d.graph.curves.len(), 1);
        assert!(d.graph.curves[0].closed);
        assert_eq!(d.graph.corners, vec![DVec3::new(0.0, 0.0, 1.0)]);
    }
}
