//! Local thickness of a triangle surface, for default sizes that respect thin parts.
//!
//! Delaunay refinement recovers a part only where its sampling is finer than the part: a plate
//! meshed with facets larger than its thickness comes out as a few flat tetrahedra whose
//! circumcenters lie outside it (or as nothing). When the user gives no size, the mesher's
//! default sizes (a fraction of the bounding box) are therefore lowered near thin parts to
//! the local thickness, and graded away from them.
//!
//! * **Sampling.** Every triangle is cut in four, recursively, until its longest edge is at
//!   most `SPLIT` times the thickness at its centroid (and at most twice the cap). The
//!   thickness at a point is the distance, along the triangle's normal in either direction,
//!   to the first triangle the ray meets, when that triangle faces it (normals within about
//!   37 degrees of parallel): the opposite wall of a plate or of a slot. A ray that first
//!   meets a triangle at a steep angle (the other face of a crease) gives no thickness. Rays
//!   are cut at the cap: thicknesses above it do not matter.
//! * **Field.** Each thin sample (thickness below the cap) covers its sub-triangle (radius
//!   `r`, from its centroid); the field is `T(x) = min_i t_i + g * max(0, |x - p_i| - r_i)`,
//!   capped, with grading `g` ([`GRADING`]), queried in a k-d tree by branch and bound.
//! * **Estimate.** The surface vertex count of a mesh with facet size `T` is estimated from
//!   the samples' areas (about `1.47 h^2` of surface per vertex, measured on plates), so that
//!   the mesher can refuse default sizes that would need more vertices than a default run
//!   should make, with a message that says how thin the part is and where.
//!
//! The number of samples is bounded (`max_samples`): past it, triangles are no longer split
//! (the estimate is then a lower bound, which only makes a refusal later than exact).

use crate::geometry::DVec3;

/// Growth of the thickness field away from a thin sample, per unit length.
pub const GRADING: f64 = 0.5;

/// A sub-triangle is split while its longest edge exceeds this many times its thickness.
const SPLIT: f64 = 6.0;

/// Deepest subdivision of one input triangle (4^14 pieces at most; the sample budget stops
/// far earlier).
const MAX_DEPTH: u32 = 14;

/// Surface area per vertex of a mesh whose facets' Delaunay balls have radius about `h`, in
/// units of `h^2` (measured: plates of 1 x 1 x 0.01 and 0.05 meshed with facet size equal to
/// the thickness, 1.47 and 1.5).
const AREA_PER_VERTEX: f64 = 1.47;

/// Samples per k-d tree leaf.
const LEAF: usize = 8;

#[derive(Clone, Copy, Debug)]
struct Node {
    lo: DVec3,
    hi: DVec3,
    /// Smallest thickness below this node.
    tmin: f64,
    /// Largest coverage radius below this node.
    rmax: f64,
    /// Samples `start..end` (in tree order).
    start: u32,
    end: u32,
    /// Children (0: a leaf; the second child is `left + 1`).
    left: u32,
}

/// A thin place for messages: where the thinnest sample is and how thin.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ThinPlace {
    /// A point on the surface there.
    pub point: DVec3,
    /// The thickness there.
    pub thickness: f64,
}

/// The local thickness of a surface (see the module documentation).
#[derive(Clone, Debug)]
pub struct ThicknessField {
    cap: f64,
    pts: Vec<DVec3>,
    t: Vec<f64>,
    r: Vec<f64>,
    nodes: Vec<Node>,
    /// (area, surface sample point) of every sample, thin or not, for the estimate.
    areas: Vec<(f64, DVec3)>,
    thinnest: Option<ThinPlace>,
    thin_area: f64,
    area: f64,
    truncated: bool,
    /// A number no other field of this process has (the key of the last-answer memo: an
    /// address could be reused by a later field).
    id: u64,
}

static NEXT_ID: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(1);

impl ThicknessField {
    /// Samples the thickness of the surface made of `tris` (oriented or not). `cast(tri, p,
    /// dir, len)` returns the distance from `p` (a point of triangle `tri`) along the unit
    /// direction `dir` to the first other triangle met within `len`, when it faces `p`'s
    /// triangle (see the module documentation), or `None`. `cap`: thicknesses at or above it
    /// are not thin (the default size); `max_samples` bounds the work.
    pub fn sample(tris: &[[DVec3; 3]], cap: f64, max_samples: usize, mut cast: impl FnMut(u32, DVec3, DVec3, f64) -> Option<f64>) -> Self {
        struct Item {
            c: [DVec3; 3],
            tri: u32,
            depth: u32,
            weight: f64,
        }
        let max_samples = max_samples.max(1);
        // More triangles than samples: a regular subset, each standing for `stride` (thin
        // parts are made of many triangles; a subset sees them).
        let stride = tris.len().div_ceil(max_samples).max(1);
        let mut level: Vec<Item> = tris
            .iter()
            .enumerate()
            .step_by(stride)
            .map(|(i, c)| Item { c: *c, tri: i as u32, depth: 0, weight: stride as f64 })
            .collect();
        let mut pts = Vec::new();
        let mut t = Vec::new();
        let mut r = Vec::new();
        let mut areas = Vec::new();
        let mut thinnest: Option<ThinPlace> = None;
        let (mut thin_area, mut area) = (0.0, 0.0);
        let mut truncated = false;
        let mut recorded = 0usize;
        while !level.is_empty() {
            let mut next = Vec::new();
            let n = level.len();
            for (i, it) in level.into_iter().enumerate() {
                let [a, b, c] = it.c;
                let nrm = (b - a).cross(c - a);
                let len2 = nrm.length();
                if !(len2 > 0.0) || !len2.is_finite() {
                    continue;
                }
                let nrm = nrm / len2;
                let a_sub = 0.5 * len2 * it.weight;
                let p = (a + b + c) / 3.0;
                let th = [nrm, -nrm]
                    .into_iter()
                    .filter_map(|d| cast(it.tri, p, d, cap))
                    .fold(f64::INFINITY, crate::geometry::fmin);
                let edge = (b - a).length().max((c - b).length()).max((a - c).length());
                let target = th.min(cap);
                let wants = edge > SPLIT * target || edge > 2.0 * cap;
                // Room for the four pieces: the samples so far, the pieces waiting and the
                // items of this level still to come.
                let room = recorded + next.len() + (n - i) + 3 <= max_samples;
                if wants && it.depth < MAX_DEPTH && room {
                    let (ab, bc, ca) = ((a + b) * 0.5, (b + c) * 0.5, (c + a) * 0.5);
                    let w = it.weight;
                    let d = it.depth + 1;
                    for c in [[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]] {
                        next.push(Item { c, tri: it.tri, depth: d, weight: w });
                    }
                    continue;
                }
                truncated |= wants;
                recorded += 1;
                area += a_sub;
                areas.push((a_sub, p));
                if th < cap {
                    thin_area += a_sub;
                    let cover = (a - p).length().max((b - p).length()).max((c - p).length());
                    pts.push(p);
                    t.push(th);
                    r.push(cover);
                    if thinnest.is_none_or(|w| th < w.thickness) {
                        thinnest = Some(ThinPlace { point: p, thickness: th });
                    }
                }
            }
            level = next;
        }
        let id = NEXT_ID.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let mut f = ThicknessField { cap, pts, t, r, nodes: Vec::new(), areas, thinnest, thin_area, area, truncated, id };
        f.build();
        f
    }

    /// Is any part thinner than the cap?
    pub fn is_thin(&self) -> bool {
        !self.pts.is_empty()
    }

    /// The thinnest place sampled (`None`: nothing thinner than the cap).
    pub fn thinnest(&self) -> Option<ThinPlace> {
        self.thinnest
    }

    /// Fraction of the surface's area where it is thinner than the cap.
    pub fn thin_fraction(&self) -> f64 {
        if self.area > 0.0 {
            self.thin_area / self.area
        } else {
            0.0
        }
    }

    /// Did the sample budget stop the subdivision somewhere it was wanted (the estimate is
    /// then a lower bound)?
    pub fn truncated(&self) -> bool {
        self.truncated
    }

    /// The field at `x`: the thickness there, grown by [`GRADING`] with the distance from
    /// thin places, at most the cap.
    pub fn at(&self, x: DVec3) -> f64 {
        if self.nodes.is_empty() {
            return self.cap;
        }
        // The facet size and the facet distance ask at the same point one after the other.
        let key = (self.id, x.to_array().map(f64::to_bits));
        if let Some(v) = LAST.with(|l| l.get()).filter(|l| l.0 == key).map(|l| l.1) {
            return v;
        }
        let v = self.search(x);
        LAST.with(|l| l.set(Some((key, v))));
        v
    }

    fn search(&self, x: DVec3) -> f64 {
        let mut best = self.cap;
        // Nothing is below the thinnest sample: stop as soon as it is reached (on a plate of
        // one thickness, at the first leaf).
        let floor = self.nodes[0].tmin;
        let mut stack = [0u32; 64];
        let mut top = 1;
        while top > 0 && best > floor {
            top -= 1;
            let nd = &self.nodes[stack[top] as usize];
            let gap = box_gap(nd, x);
            // Within a 32nd of the best: the answer may be that much above the minimum (the
            // sizes that much coarser), which the thickness margin of the sizes allows.
            if (nd.tmin + GRADING * (gap - nd.rmax).max(0.0)) * (1.0 + 1.0 / 32.0) >= best {
                continue;
            }
            if nd.left == 0 {
                for k in nd.start as usize..nd.end as usize {
                    let v = self.t[k] + GRADING * ((x - self.pts[k]).length() - self.r[k]).max(0.0);
                    if v < best {
                        best = v;
                    }
                }
            } else if top + 2 <= stack.len() {
                // Nearer child last, so that it is searched first.
                let (l, rr) = (nd.left, nd.left + 1);
                let dl = box_gap(&self.nodes[l as usize], x);
                let dr = box_gap(&self.nodes[rr as usize], x);
                let (first, second) = if dl <= dr { (l, rr) } else { (rr, l) };
                stack[top] = second;
                stack[top + 1] = first;
                top += 2;
            }
        }
        best
    }

    /// Estimated vertex count of a surface mesh whose facet size is `h(x)` (the field, or
    /// any size function the caller gives), from the samples' areas.
    pub fn surface_vertices(&self, h: impl Fn(DVec3) -> f64) -> f64 {
        self.areas
            .iter()
            .map(|&(a, p)| {
                let s = h(p);
                if s > 0.0 { a / (AREA_PER_VERTEX * s * s) } else { f64::INFINITY }
            })
            .sum()
    }

    fn build(&mut self) {
        let n = self.pts.len();
        if n == 0 {
            return;
        }
        let mut order: Vec<u32> = (0..n as u32).collect();
        self.nodes.push(Node { lo: DVec3::ZERO, hi: DVec3::ZERO, tmin: 0.0, rmax: 0.0, start: 0, end: n as u32, left: 0 });
        let mut work = vec![0usize];
        while let Some(ni) = work.pop() {
            let (s, e) = (self.nodes[ni].start as usize, self.nodes[ni].end as usize);
            let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
            let (mut tmin, mut rmax) = (f64::INFINITY, 0.0f64);
            for &k in &order[s..e] {
                let k = k as usize;
                lo = lo.min(self.pts[k]);
                hi = hi.max(self.pts[k]);
                tmin = tmin.min(self.t[k]);
                rmax = rmax.max(self.r[k]);
            }
            let nd = &mut self.nodes[ni];
            nd.lo = lo;
            nd.hi = hi;
            nd.tmin = tmin;
            nd.rmax = rmax;
            if e - s <= LEAF {
                continue;
            }
            let ext = hi - lo;
            let axis = if ext.x >= ext.y && ext.x >= ext.z { 0 } else if ext.y >= ext.z { 1 } else { 2 };
            let mid = s + (e - s) / 2;
            let pts = &self.pts;
            order[s..e].select_nth_unstable_by(mid - s, |&a, &b| pts[a as usize][axis].total_cmp(&pts[b as usize][axis]));
            let left = self.nodes.len();
            self.nodes[ni].left = left as u32;
            self.nodes.push(Node { lo, hi, tmin: 0.0, rmax: 0.0, start: s as u32, end: mid as u32, left: 0 });
            self.nodes.push(Node { lo, hi, tmin: 0.0, rmax: 0.0, start: mid as u32, end: e as u32, left: 0 });
            work.push(left);
            work.push(left + 1);
        }
        // Samples in tree order.
        self.pts = order.iter().map(|&k| self.pts[k as usize]).collect();
        self.t = order.iter().map(|&k| self.t[k as usize]).collect();
        self.r = order.iter().map(|&k| self.r[k as usize]).collect();
    }
}

type Memo = Option<((u64, [u64; 3]), f64)>;

thread_local! {
    /// The last query of [`ThicknessField::at`] on this thread: (field, point bits) and value.
    static LAST: std::cell::Cell<Memo> = const { std::cell::Cell::new(None) };
}

/// The distance from `x` to the node's box (0 inside).
#[inline]
fn box_gap(nd: &Node, x: DVec3) -> f64 {
    (nd.lo - x).max(x - nd.hi).max(DVec3::ZERO).length()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two parallel squares [0, L]^2 at z = 0 and z = h (a plate without its rim), and a cast
    /// that finds the other square exactly.
    fn plate(l: f64, h: f64) -> (Vec<[DVec3; 3]>, impl FnMut(u32, DVec3, DVec3, f64) -> Option<f64>) {
        let v = |x: f64, y: f64, z: f64| DVec3::new(x, y, z);
        let tris = vec![
            [v(0., 0., 0.), v(0., l, 0.), v(l, l, 0.)],
            [v(0., 0., 0.), v(l, l, 0.), v(l, 0., 0.)],
            [v(0., 0., h), v(l, 0., h), v(l, l, h)],
            [v(0., 0., h), v(l, l, h), v(0., l, h)],
        ];
        let cast = move |tri: u32, p: DVec3, d: DVec3, len: f64| {
            let z = if tri < 2 { h } else { 0.0 };
            let s = (z - p.z) / d.z;
            (s > 0.0 && s <= len && p.x > 0.0 && p.x < l && p.y > 0.0 && p.y < l).then_some(s)
        };
        (tris, cast)
    }

    #[test]
    fn a_plate_is_as_thin_as_it_is_everywhere_and_graded_beyond() {
        let (tris, cast) = plate(1.0, 0.01);
        let f = ThicknessField::sample(&tris, 0.05, 1_000_000, cast);
        assert!(f.is_thin() && !f.truncated());
        assert!((f.thin_fraction() - 1.0).abs() < 1e-12);
        for p in [DVec3::new(0.5, 0.5, 0.0), DVec3::new(0.01, 0.99, 0.01), DVec3::new(0.3, 0.7, 0.005)] {
            assert!((f.at(p) - 0.01).abs() < 1e-12, "{p}: {}", f.at(p));
        }
        // Away from the plate the field grows by the grading, up to the cap.
        let far = f.at(DVec3::new(0.5, 0.5, 0.05));
        assert!(far > 0.01 && far < 0.05, "{far}");
        assert_eq!(f.at(DVec3::new(0.5, 0.5, 1.0)), 0.05);
        // About 2 / (1.47 * 1e-4) vertices for a facet size of the thickness.
        let est = f.surface_vertices(|p| f.at(p));
        assert!((est / (2.0 / (AREA_PER_VERTEX * 1e-4)) - 1.0).abs() < 1e-6, "{est}");
    }

    #[test]
    fn a_thick_part_is_not_thin_and_the_budget_truncates() {
        let (tris, cast) = plate(1.0, 0.5);
        let f = ThicknessField::sample(&tris, 0.05, 1_000_000, cast);
        assert!(!f.is_thin() && f.thinnest().is_none());
        assert_eq!(f.at(DVec3::new(0.5, 0.5, 0.25)), 0.05);
        let (tris, cast) = plate(1.0, 1e-6);
        let f = ThicknessField::sample(&tris, 0.05, 1000, cast);
        assert!(f.truncated() && f.areas.len() <= 1000, "{}", f.areas.len());
        assert!((f.thinnest().unwrap().thickness - 1e-6).abs() < 1e-15);
        // The estimate of a truncated field is still the whole area at the thickness.
        assert!(f.surface_vertices(|p| f.at(p)) > 1e11);
    }

    #[test]
    fn the_tree_answers_within_a_32nd_of_the_brute_force_minimum() {
        let mut rng = crate::rng::Rng::new(7);
        let mut f = ThicknessField {
            cap: 1.0,
            pts: Vec::new(),
            t: Vec::new(),
            r: Vec::new(),
            nodes: Vec::new(),
            areas: Vec::new(),
            thinnest: None,
            thin_area: 0.0,
            area: 0.0,
            truncated: false,
            id: 0,
        };
        for _ in 0..2000 {
            f.pts.push(DVec3::new(rng.range_f64(0.0, 1.0), rng.range_f64(0.0, 1.0), rng.range_f64(0.0, 0.2)));
            f.t.push(rng.range_f64(0.001, 0.3));
            f.r.push(rng.range_f64(0.0, 0.02));
        }
        let brute = |f: &ThicknessField, x: DVec3| {
            (0..f.pts.len()).map(|k| f.t[k] + GRADING * ((x - f.pts[k]).length() - f.r[k]).max(0.0)).fold(f.cap, f64::min)
        };
        let (p0, t0, r0) = (f.pts.clone(), f.t.clone(), f.r.clone());
        f.build();
        let reference = ThicknessField { pts: p0, t: t0, r: r0, nodes: Vec::new(), ..f.clone() };
        for _ in 0..500 {
            let x = DVec3::new(rng.range_f64(-0.5, 1.5), rng.range_f64(-0.5, 1.5), rng.range_f64(-0.5, 0.7));
            let (a, b) = (f.at(x), brute(&reference, x));
            assert!(a >= b && a <= b * (1.0 + 1.0 / 32.0) + 1e-15, "{x}: {a} for {b}");
        }
    }
}
