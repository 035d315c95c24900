//! Segment and label queries of the polyhedral domain: the contacts of a segment with the
//! triangles (nearest to its first end), the cache of recent segment answers, label
//! inheritance along empty segments and ray casting with a majority vote.

use crate::util::sort::CompactSort;
use super::*;

/// What a segment touches nearest to its first end: everything the two segment queries
/// (`label_along`, `nearest_crossing`) need.
#[derive(Clone, Copy, Debug)]
pub(super) struct Contacts {
    /// The nearest contact of any kind (edges, vertices, coplanar included): (parameter
    /// clamped to `[0, 1]`, triangle).
    nearest: Option<(f64, u32)>,
    /// The nearest crossing of a triangle's interior: (parameter, triangle).
    proper: Option<(f64, u32)>,
    /// Parameter of the nearest contact that is not such a crossing (infinite: none).
    degenerate_at: f64,
}

impl Contacts {
    const NONE: Contacts = Contacts { nearest: None, proper: None, degenerate_at: f64::INFINITY };

    /// Takes triangle `t` (corners `tr`) into the contacts of segment `[a, b]`: the first
    /// of equal parameters is kept.
    #[inline]
    fn add(&mut self, a: DVec3, b: DVec3, t: u32, tr: [DVec3; 3]) {
        if !segment_touches_triangle(a, b, tr) {
            return;
        }
        let s = plane_parameter(a, b, tr);
        let sc = fclamp(s, 0.0, 1.0);
        if self.nearest.is_none_or(|(bs, _)| sc < bs) {
            self.nearest = Some((sc, t));
        }
        if segment_crosses_interior(a, b, tr) {
            if self.proper.is_none_or(|(bs, _)| s < bs) {
                self.proper = Some((s, t));
            }
        } else {
            self.degenerate_at = fmin(self.degenerate_at, s);
        }
    }
}

/// The parameter along `[a, b]` where it meets the plane of triangle `tr` (0 when the
/// segment lies in the plane).
#[inline]
pub(super) fn plane_parameter(a: DVec3, b: DVec3, tr: [DVec3; 3]) -> f64 {
    let n = (tr[1] - tr[0]).cross(tr[2] - tr[0]);
    let (da, db) = (n.dot(a - tr[0]), n.dot(b - tr[0]));
    if da != db {
        da / (da - db)
    } else {
        0.0
    }
}

/// Answers of recent segment queries, direct-mapped by a hash of the exact endpoint bits
/// (the keys are compared in full).
#[derive(Default)]
pub(super) struct SegmentCache {
    keys: Vec<[u64; 6]>,
    values: Vec<Contacts>,
}

pub(super) const SEGMENT_CACHE: usize = 256;

/// Key equality without a `memcmp` call (hot: every segment query).
#[inline(always)]
pub(super) fn same_key(a: &[u64; 6], b: &[u64; 6]) -> bool {
    (a[0] ^ b[0]) | (a[1] ^ b[1]) | (a[2] ^ b[2]) | (a[3] ^ b[3]) | (a[4] ^ b[4]) | (a[5] ^ b[5]) == 0
}

impl PolyhedralDomain {
    #[inline]
    pub(super) fn tri(&self, i: usize) -> [DVec3; 3] {
        let t = self.tris[i];
        [self.verts[t[0] as usize], self.verts[t[1] as usize], self.verts[t[2] as usize]]
    }

    /// What the segment `[a0, b0]` touches nearest to `a0` (see [`Contacts`]).
    pub(super) fn contacts(&self, a0: DVec3, b0: DVec3, scratch: &mut Vec<u32>) -> Contacts {
        // The mesher asks about the same segment twice per new cell (label hint, then the
        // facet's dual): reuse the answer of a recent query.
        let key = [a0.x, a0.y, a0.z, b0.x, b0.y, b0.z].map(f64::to_bits);
        let h = key.iter().fold(0u64, |h, &k| (h ^ k).wrapping_mul(0x9E37_79B9_7F4A_7C15).rotate_left(29));
        let slot = (h >> 56) as usize; // 256 slots
        {
            let cache = self.cache.borrow();
            if cache.keys.len() == SEGMENT_CACHE && same_key(&cache.keys[slot], &key) {
                return cache.values[slot];
            }
        }
        scratch.clear();
        self.candidates_uncached(a0, b0, scratch);
        let mut c = Contacts::NONE;
        // Candidates are sorted: the first of equal parameters has the smallest id.
        for &t in scratch.iter() {
            c.add(a0, b0, t, self.tri(t as usize));
        }
        let mut cache = self.cache.borrow_mut();
        if cache.keys.len() < SEGMENT_CACHE {
            cache.keys = vec![[u64::MAX; 6]; SEGMENT_CACHE];
            cache.values = vec![c; SEGMENT_CACHE];
        }
        cache.keys[slot] = key;
        cache.values[slot] = c;
        c
    }

    /// Triangles whose (widened) boxes the segment `[a, b]` passes through, added to `out`: a
    /// single-precision ray traversal with the parameter range slightly extended. The boxes
    /// are widened by far more than the rounding of the segment to single precision, so no
    /// candidate is lost.
    pub(super) fn candidates_uncached(&self, a0: DVec3, b0: DVec3, out: &mut Vec<u32>) {
        // Only the part of the segment inside the box can touch a triangle; clipping also
        // keeps the single-precision ray near the triangles (circumcenters of flat cells can
        // be very far away).
        let Some((t0, t1)) = self.bbox.clip_line(a0, b0 - a0) else { return };
        let (t0, t1) = (fmax(t0, 0.0), fmin(t1, 1.0));
        if t0 > t1 {
            return;
        }
        let (a, b) = (a0 + (b0 - a0) * t0, a0 + (b0 - a0) * t1);
        if self.grid.is_empty_box(vmin(a, b), vmax(a, b)) {
            return;
        }
        let d = b - a;
        if d == DVec3::ZERO {
            let q = FAabb::new(to_f32(a, -1.0), to_f32(a, 1.0));
            self.bvh.aabb_traverse(q, |bvh, node| {
                let n = &bvh.nodes[node as usize];
                for k in n.first_index..n.first_index + n.prim_count {
                    out.push(bvh.primitive_indices[k as usize]);
                }
                true
            });
            return;
        }
        let ray = Ray::new(
            Vec3A::new(a.x as f32, a.y as f32, a.z as f32),
            Vec3A::new(d.x as f32, d.y as f32, d.z as f32),
            -1e-4,
            1.0 + 1e-4,
        );
        let idx = &self.bvh.primitive_indices;
        self.bvh.ray_traverse_anyhit(ray, |_, prim| out.push(idx[prim]));
        out.compact_sort();
        out.dedup();
    }

    /// Does the box of `points` (a batch of queries) meet no triangle? Points beyond the
    /// domain's box are clamped to it: no triangle is outside it.
    pub(super) fn region_is_empty(&self, points: impl Iterator<Item = DVec3>) -> bool {
        let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
        let mut any = false;
        for p in points {
            lo = vmin(lo, p);
            hi = vmax(hi, p);
            any = true;
        }
        if !any || !(lo.is_finite() && hi.is_finite()) {
            return false;
        }
        let (lo, hi) = (vmax(lo, self.bbox.min), vmin(hi, self.bbox.max));
        if lo.cmpgt(hi).any() {
            // Entirely outside the domain's box.
            return true;
        }
        self.grid.is_empty_box(lo, hi)
    }

    /// Label of `p` from the segment to `q` (label `lq`): the side facing `p` of the nearest
    /// crossing when it is a proper crossing of a triangle's interior with no degenerate
    /// contact before it; `lq` when the segment touches nothing; `None` otherwise (the caller
    /// casts rays).
    pub(super) fn label_along(&self, p: DVec3, q: DVec3, lq: Label, scratch: &mut Vec<u32>) -> Option<Label> {
        let c = self.contacts(p, q, scratch);
        self.label_from(&c, p, lq)
    }

    /// The label of `p`, the first end of a segment whose contacts are `c` and whose other
    /// end has label `lq`: as [`PolyhedralDomain::label_along`] says.
    pub(super) fn label_from(&self, c: &Contacts, p: DVec3, lq: Label) -> Option<Label> {
        match c.proper {
            None if c.degenerate_at.is_infinite() => Some(lq),
            None => None,
            Some((s, t)) => {
                if c.degenerate_at <= s * (1.0 + 1e-9) + 1e-12 {
                    return None;
                }
                let tr = self.tri(t as usize);
                // p in front of the triangle (outside its surface) or behind it.
                let (inside, outside) = self.sides[t as usize];
                Some(if orient3d(tr[0], tr[1], tr[2], p) == Sign::Positive { outside } else { inside })
            }
        }
    }

    /// The crossing of `[a, b]` nearest to `a`: (parameter, triangle, a is in front).
    /// Touching contacts (edges, vertices, coplanar) count, with the triangle's plane as the
    /// crossing.
    pub(super) fn nearest_crossing(&self, a: DVec3, b: DVec3, scratch: &mut Vec<u32>) -> Option<(f64, u32, bool)> {
        let (s, t) = self.contacts(a, b, scratch).nearest?;
        let p = self.tri(t as usize);
        // orient3d(p0, p1, p2, x) > 0 means x is in front: n . (x - p0) > 0 for the normal
        // n = (p1 - p0) x (p2 - p0), outward.
        let oa = orient3d(p[0], p[1], p[2], a);
        let front = oa == Sign::Positive || (oa == Sign::Zero && orient3d(p[0], p[1], p[2], b) == Sign::Negative);
        Some((s, t, front))
    }

    /// The distance from `p` (a point of triangle `src`) along the unit direction `dir` to the
    /// first other triangle the segment of length `len` meets, when that triangle faces
    /// `src` (unit normals within about 37 degrees of parallel, either orientation): the
    /// opposite wall of a thin part or of a narrow gap. `None` when nothing is met, or when
    /// the first triangle met is steep (the other face of a crease). See [`super::thickness`].
    pub(super) fn facing_hit(&self, src: u32, p: DVec3, dir: DVec3, len: f64, scratch: &mut Vec<u32>) -> Option<f64> {
        let b = p + dir * len;
        scratch.clear();
        self.candidates_uncached(p, b, scratch);
        let mut best: Option<(f64, u32)> = None;
        for &t in scratch.iter() {
            if t == src {
                continue;
            }
            let tr = self.tri(t as usize);
            if !segment_touches_triangle(p, b, tr) {
                continue;
            }
            let s = plane_parameter(p, b, tr);
            if s > 0.0 && best.is_none_or(|(bs, _)| s < bs) {
                best = Some((s, t));
            }
        }
        let (s, t) = best?;
        let normal = |tr: [DVec3; 3]| (tr[1] - tr[0]).cross(tr[2] - tr[0]).normalize_or_zero();
        (normal(self.tri(t as usize)).dot(normal(self.tri(src as usize))).abs() >= 0.8).then_some(s * len)
    }

    /// Label by ray casting: the side of the nearest crossing along a few fixed directions
    /// (majority vote; a ray whose nearest crossing is degenerate is replaced).
    pub(super) fn cast_label(&self, p: DVec3) -> Label {
        if !self.bbox.contains(p) {
            return 0;
        }
        // Arbitrary, pairwise far-apart directions (normalized below): -0.7071 is not meant
        // as 1/sqrt(2).
        #[allow(clippy::approx_constant)]
        const DIRS: [[f64; 3]; 7] = [
            [0.5773, 0.5774, 0.5776],
            [-0.7071, 0.4082, 0.5775],
            [0.1834, -0.9321, 0.3125],
            [-0.3216, -0.2011, -0.9253],
            [0.8513, -0.2218, -0.4755],
            [-0.6123, 0.7711, -0.1745],
            [0.0311, 0.1245, 0.9917],
        ];
        let far = self.bbox.diagonal() * 2.0;
        let mut votes: Vec<Label> = Vec::with_capacity(3);
        for d in DIRS {
            let dir = DVec3::from_array(d).normalize();
            let q = p + dir * far;
            match self.ray_label(p, q, dir) {
                Some(l) => votes.push(l),
                None => continue,
            }
            if votes.len() == 3 {
                break;
            }
        }
        if votes.is_empty() {
            return 0;
        }
        votes.compact_sort();
        // Majority (or the median of what we have).
        votes[votes.len() / 2]
    }

    /// Label of `p` from the nearest crossing along `[p, q]` (a ray of direction `dir` to
    /// beyond the domain's box, label 0 there); `None` when that crossing is degenerate
    /// (through an edge or vertex, or grazing).
    pub(super) fn ray_label(&self, p: DVec3, q: DVec3, dir: DVec3) -> Option<Label> {
        let ray = Ray::new(to_f32(p, 0.0), Vec3A::new(dir.x as f32, dir.y as f32, dir.z as f32), 0.0, f32::INFINITY);
        let mut c = Contacts::NONE;
        self.bvh.ray_traverse_anyhit(ray, |_, prim| {
            let t = self.bvh.primitive_indices[prim];
            c.add(p, q, t, self.tri(t as usize));
        });
        self.label_from(&c, p, 0)
    }
}


#[cfg(test)]
mod candidate_tests {
    use super::*;

    /// A finely triangulated sphere-like surface: an octahedron subdivided and projected.
    fn ball() -> PolyhedralDomain {
        let mut verts = vec![DVec3::X, -DVec3::X, DVec3::Y, -DVec3::Y, DVec3::Z, -DVec3::Z];
        let mut tris: Vec<[u32; 3]> = vec![[0, 2, 4], [2, 1, 4], [1, 3, 4], [3, 0, 4], [2, 0, 5], [1, 2, 5], [3, 1, 5], [0, 3, 5]];
        for _ in 0..4 {
            let mut mid = std::collections::HashMap::new();
            let mut nt = Vec::new();
            for t in &tris {
                let mut m = [0u32; 3];
                for k in 0..3 {
                    let (a, b) = (t[k].min(t[(k + 1) % 3]), t[k].max(t[(k + 1) % 3]));
                    m[k] = *mid.entry((a, b)).or_insert_with(|| {
                        verts.push(((verts[a as usize] + verts[b as usize]) * 0.5).normalize());
                        (verts.len() - 1) as u32
                    });
                }
                nt.push([t[0], m[0], m[2]]);
                nt.push([t[1], m[1], m[0]]);
                nt.push([t[2], m[2], m[1]]);
                nt.push([m[0], m[1], m[2]]);
            }
            tris = nt;
        }
        let n = tris.len();
        PolyhedralDomain::new(TriangleMesh { vertices: verts, triangles: tris, patches: vec![0; n] }, false, "ball").unwrap()
    }

    #[test]
    fn batches_answer_as_single_queries() {
        // Batches of short segments around a random center (the new cells or facets of one
        // insertion): near the surface, deep inside, outside, across the box's border.
        let d = ball();
        let mut r = crate::rng::Rng::new(4);
        let (mut fast, mut hits) = (0, 0);
        for _ in 0..3000 {
            let c = DVec3::new(r.range_f64(-1.4, 1.4), r.range_f64(-1.4, 1.4), r.range_f64(-1.4, 1.4));
            let spread = [0.01, 0.05, 0.2][r.below(3)];
            let jitter = |r: &mut crate::rng::Rng| c + DVec3::new(r.range_f64(-1., 1.), r.range_f64(-1., 1.), r.range_f64(-1., 1.)) * spread;
            let n = 1 + r.below(30);
            let qs: Vec<SegmentQuery> = (0..n)
                .map(|_| {
                    let (a, b) = (jitter(&mut r), jitter(&mut r));
                    SegmentQuery { a, b, la: d.label(a).unwrap(), lb: d.label(b).unwrap() }
                })
                .collect();
            let mut got = Vec::new();
            d.intersect_segments(&qs, &mut got).unwrap();
            for (q, g) in qs.iter().zip(&got) {
                let one = d.intersect_segment(q).unwrap();
                assert_eq!(g.map(|s| (s.point, s.sides, s.patch)), one.map(|s| (s.point, s.sides, s.patch)));
                hits += one.is_some() as usize;
            }
            let pts: Vec<DVec3> = qs.iter().map(|q| q.a).collect();
            let known: Vec<(DVec3, Label)> = qs.iter().map(|q| (q.b, q.lb)).collect();
            let mut labels = vec![-7; n];
            d.label_batch_near(&pts, &known, &mut labels).unwrap();
            for (k, q) in qs.iter().enumerate() {
                assert_eq!(labels[k], q.la, "label of {:?} from {:?}", q.a, q.b);
            }
            fast += d.region_is_empty(qs.iter().flat_map(|q| [q.a, q.b])) as usize;
        }
        assert!(fast > 300 && hits > 300, "{fast} batches far from the surface, {hits} crossings");
    }

    #[test]
    fn ray_candidates_contain_every_touched_triangle() {
        let d = ball();
        let n = d.tris.len();
        let mut r = crate::rng::Rng::new(9);
        let mut c = Vec::new();
        for _ in 0..20000 {
            let a = DVec3::new(r.range_f64(-1.3, 1.3), r.range_f64(-1.3, 1.3), r.range_f64(-1.3, 1.3));
            let len = [0.01, 0.1, 1.0, 3.0][r.below(4)];
            let b = a + DVec3::new(r.range_f64(-1., 1.), r.range_f64(-1., 1.), r.range_f64(-1., 1.)) * len;
            c.clear();
            d.candidates_uncached(a, b, &mut c);
            for t in 0..n {
                if segment_touches_triangle(a, b, d.tri(t)) {
                    assert!(c.contains(&(t as u32)), "segment {a:?}-{b:?} touches triangle {t} but it is not a candidate");
                }
            }
        }
    }
}
