//! The dual of a face (a segment between the orthocenters of its two cells, or a ray) as an
//! oracle query, cut to the domain's box, with the far and flat cases taken on the dual line.

use super::{Complex, NEW};
use crate::delaunay::{CellId, VertexId, INFINITE};
use crate::domain::{Aabb, Label, SegmentQuery};
use crate::geometry::DVec3;
use crate::util::OUTWARD;

/// Segment `[a, b]` cut to `bbox`, each cut computed from the end inside the box (for its
/// precision when the other end is very far); `None` when it misses the box.
fn clip_segment(bbox: &Aabb, a: DVec3, b: DVec3) -> Option<(DVec3, DVec3)> {
    match (bbox.contains(a), bbox.contains(b)) {
        (true, true) => Some((a, b)),
        (false, true) => {
            let (_, t1) = bbox.clip_line(b, a - b)?;
            Some((b + (a - b) * t1.clamp(0.0, 1.0), b))
        }
        (true, false) => {
            let (_, t1) = bbox.clip_line(a, b - a)?;
            Some((a, a + (b - a) * t1.clamp(0.0, 1.0)))
        }
        (false, false) => {
            // From the end nearer the box (the other may be 1e15 away, where a unit in
            // the last place is 0.5).
            let mid = (bbox.min + bbox.max) * 0.5;
            let a_near = (a - mid).length_squared() <= (b - mid).length_squared();
            let (o, e) = if a_near { (a, b) } else { (b, a) };
            let (t0, t1) = bbox.clip_line(o, e - o)?;
            let (t0, t1) = (t0.max(0.0), t1.min(1.0));
            if t0 > t1 {
                return None;
            }
            let (p, q) = (o + (e - o) * t0, o + (e - o) * t1);
            Some(if a_near { (p, q) } else { (q, p) })
        }
    }
}

impl Complex {
    /// The orthocenter of cell `c`: cached for cells of the batch being scanned.
    #[inline]
    fn cc_of(&self, c: u32) -> Option<DVec3> {
        if self.cflags[c as usize] & NEW != 0 {
            let p = self.changes.new_cell_centers[self.cell_pos[c as usize] as usize];
            (!p.x.is_nan()).then_some(p)
        } else {
            self.tri.orthocenter(CellId(c))
        }
    }

    /// The dual segment of face `i` of `c` (neighbour `n`) as a query; a dual ray is cut
    /// where it leaves the domain's box (outside the domain, label 0). `None` when it cannot
    /// cross the surface: end labels equal for a bipolar domain, or a ray missing the box.
    pub(super) fn dual_query(&self, c: u32, i: usize, n: u32, bbox: &Aabb, bipolar: bool) -> Option<SegmentQuery> {
        let inf_c = self.tri.cell_raw(c).contains(&INFINITE);
        let inf_n = self.tri.cell_raw(n).contains(&INFINITE);
        let (lc, ln) = (self.clabel[c as usize], self.clabel[n as usize]);
        if !inf_c && !inf_n {
            if bipolar && lc == ln {
                return None;
            }
            let (a, b) = match (self.cc_of(c), self.cc_of(n)) {
                (Some(a), Some(b)) => (a, b),
                // An exactly flat cell (four coplanar vertices, on a planar patch of the
                // surface: kept by the symbolic perturbation) has its orthocenter at
                // infinity, off its plane; it is outside (label 0). The dual of its face is
                // the ray from the other cell's orthocenter through the face's plane.
                (Some(a), None) => return self.flat_ray(c, i, a, lc, bbox),
                (None, Some(b)) => {
                    let (_, j) = self.tri.neighbor(CellId(c), i);
                    return self.flat_ray(n, j, b, ln, bbox);
                }
                (None, None) => return None,
            };
            // The circumcenter of a nearly flat cell can be 1e12 away, where neither it nor
            // the direction towards it is known to better than 1e-4: the segment is then
            // taken on the dual line itself, through the face's own orthocenter along its
            // normal, between the two ends' positions along it. The part of the segment
            // outside the domain's box has label 0 everywhere and no surface on it.
            let (a, b) = if bbox.contains(a) && bbox.contains(b) {
                (a, b)
            } else {
                match self.face_line(c, i) {
                    Some((q, d)) => {
                        let (ta, tb) = ((a - q).dot(d), (b - q).dot(d));
                        let (t0, t1) = bbox.clip_line(q, d)?;
                        let (lo, hi) = (ta.min(tb).max(t0), ta.max(tb).min(t1));
                        if lo > hi {
                            return None;
                        }
                        let (sa, sb) = if ta <= tb { (lo, hi) } else { (hi, lo) };
                        (q + d * sa, q + d * sb)
                    }
                    None => clip_segment(bbox, a, b)?,
                }
            };
            return Some(SegmentQuery { a, b, la: lc, lb: ln });
        }
        let lf = if inf_c { ln } else { lc };
        if bipolar && lf == 0 {
            return None;
        }
        let crate::delaunay::Dual::Ray(o, d) = self.tri.dual(CellId(c), i) else {
            return None;
        };
        if !bbox.contains(o) {
            // As for segments: a far origin, taken on the dual line through the face's
            // orthocenter, the ray cut to the box in that line's parameter.
            let fin = if inf_c { n } else { c };
            let face = if inf_c { self.tri.neighbor(CellId(c), i).1 } else { i };
            if let Some((q, _)) = self.face_line(fin, face) {
                let to = (o - q).dot(d);
                let (t0, t1) = bbox.clip_line(q, d)?;
                let start = to.max(t0);
                if start >= t1 {
                    return None;
                }
                return Some(SegmentQuery { a: q + d * start, b: q + d * t1, la: lf, lb: 0 });
            }
        }
        let (_, t1) = bbox.clip_line(o, d)?;
        if t1 <= 0.0 {
            return None;
        }
        Some(SegmentQuery { a: o, b: o + d * t1, la: lf, lb: 0 })
    }

    /// The dual line of face `i` of cell `c`: the face's orthocenter (in its plane, weighted)
    /// and its unit normal (outward from `c`).
    fn face_line(&self, c: u32, i: usize) -> Option<(DVec3, DVec3)> {
        let v = self.tri.cell_raw(c);
        let o = OUTWARD[i];
        let (a, b, cc) = (VertexId(v[o[0]]), VertexId(v[o[1]]), VertexId(v[o[2]]));
        if [a, b, cc].iter().any(|x| x.is_infinite()) {
            return None;
        }
        let (pa, pb, pc) = (self.tri.point(a), self.tri.point(b), self.tri.point(cc));
        let q = crate::geometry::construct::triangle_orthocenter(pa, self.tri.weight(a), pb, self.tri.weight(b), pc, self.tri.weight(cc))?;
        let d = (pb - pa).cross(pc - pa).normalize_or_zero();
        (d != DVec3::ZERO).then_some((q, d))
    }

    /// The dual of face `i` of cell `c` (orthocenter `o`, label `l`) towards an exactly flat
    /// neighbour: the ray from `o` along the face's outward normal, cut to the box.
    fn flat_ray(&self, c: u32, i: usize, o: DVec3, l: Label, bbox: &Aabb) -> Option<SegmentQuery> {
        let v = self.tri.cell_raw(c);
        let f = OUTWARD[i].map(|k| self.tri.point(VertexId(v[k])));
        let d = (f[1] - f[0]).cross(f[2] - f[0]).normalize_or_zero();
        if d == DVec3::ZERO {
            return None;
        }
        let (_, t1) = bbox.clip_line(o, d)?;
        if t1 <= 0.0 {
            return None;
        }
        Some(SegmentQuery { a: o, b: o + d * t1, la: l, lb: 0 })
    }

    /// The dual query of a face with labels from the stored complex and orthocenters computed
    /// afresh (for [`Complex::sanity_check`]).
    pub(super) fn dual_query_fresh(&self, c: u32, i: usize, n: u32, bbox: &Aabb, bipolar: bool) -> Option<SegmentQuery> {
        // No cell is flagged NEW outside an update: cc_of computes orthocenters afresh.
        self.dual_query(c, i, n, bbox, bipolar)
    }
}
