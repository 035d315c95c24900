//! The occupancy grid: a bit per cell of the domain's box, set where a triangle meets the
//! cell (separating-axis test), which answers most queries away from the surface without a
//! tree traversal.

use super::*;

#[inline]
pub(super) fn to_f32(p: DVec3, dir: f64) -> Vec3A {
    // Round away in the given direction so that boxes only grow.
    let r = |x: f64| {
        let f = x as f32;
        if dir < 0.0 && (f as f64) > x {
            f.next_down()
        } else if dir > 0.0 && (f as f64) < x {
            f.next_up()
        } else {
            f
        }
    };
    Vec3A::new(r(p.x), r(p.y), r(p.z))
}

/// A BVH over the triangles with boxes widened by `margin` (absolute), and the f32 boxes.
pub(super) fn build_bvh(mesh: &TriangleMesh, margin: f64) -> (Bvh2, Vec<FAabb>) {
    let v = &mesh.vertices;
    let boxes: Vec<FAabb> = mesh
        .triangles
        .iter()
        .map(|t| {
            let (a, b, c) = (v[t[0] as usize], v[t[1] as usize], v[t[2] as usize]);
            let lo = a.min(b).min(c) - DVec3::splat(margin);
            let hi = a.max(b).max(c) + DVec3::splat(margin);
            FAabb::new(to_f32(lo, -1.0), to_f32(hi, 1.0))
        })
        .collect();
    let bvh = build_sah_bvh(&boxes);
    (bvh, boxes)
}

/// Does the triangle `t` meet the box `[lo, hi]`? Separating axis test: the box's axes,
/// the triangle's normal and the nine cross products of edge and box directions.
pub(super) fn triangle_meets_box(t: &[DVec3; 3], lo: DVec3, hi: DVec3) -> bool {
    let c = (lo + hi) * 0.5;
    let h = (hi - lo) * 0.5;
    let v = [t[0] - c, t[1] - c, t[2] - c];
    // Box axes.
    let (lo_v, hi_v) = (vmin(vmin(v[0], v[1]), v[2]), vmax(vmax(v[0], v[1]), v[2]));
    if lo_v.cmpgt(h).any() || hi_v.cmplt(-h).any() {
        return false;
    }
    let sep = |axis: DVec3| {
        let p = [axis.dot(v[0]), axis.dot(v[1]), axis.dot(v[2])];
        let r = h.dot(axis.abs());
        fmin(fmin(p[0], p[1]), p[2]) > r || fmax(fmax(p[0], p[1]), p[2]) < -r
    };
    let e = [v[1] - v[0], v[2] - v[1], v[0] - v[2]];
    if sep(e[0].cross(e[1])) {
        return false;
    }
    for ei in e {
        for a in [DVec3::X, DVec3::Y, DVec3::Z] {
            if sep(ei.cross(a)) {
                return false;
            }
        }
    }
    true
}

/// A bit grid over the domain's box marking the cells that a triangle meets: a segment (or a
/// whole region) whose box covers only unmarked cells touches no triangle, which answers most
/// queries away from the surface without a tree traversal.
///
/// The bits are stored in bricks of 4x4x4 cells, one `u64` per brick, so that the test of a
/// box reads a few words with masks (a brick word of zero is an empty coarse cell).
/// Conservative: a point `x` of a triangle lies in cell `cell(x)`, which the triangle meets
/// (cells are tested enlarged by far more than rounding), and a query box containing `x`
/// covers `cell(x)` (rounding is monotone).
pub(super) struct OccupancyGrid {
    lo: DVec3,
    scale: DVec3,
    /// Cells per axis (a multiple of 4).
    res: usize,
    /// Bricks per axis (`res / 4`).
    bricks: usize,
    bits: Vec<u64>,
}

/// At most this many bricks are read for one box test (larger boxes are not "empty").
pub(super) const GRID_QUERY_BRICKS: usize = 27;

/// `spread(s)[m]`: bit `s * i` set for every bit `i` of the 4-bit mask `m`.
pub(super) const fn spread(stride: u32) -> [u64; 16] {
    let mut t = [0u64; 16];
    let mut m = 0;
    while m < 16 {
        let mut i = 0;
        while i < 4 {
            if m & (1 << i) != 0 {
                t[m] |= 1 << (stride * i as u32);
            }
            i += 1;
        }
        m += 1;
    }
    t
}

/// Brick masks: y bits at stride 4, x bits at stride 16 (z bits are the mask itself).
pub(super) const SPREAD4: [u64; 16] = spread(4);
pub(super) const SPREAD16: [u64; 16] = spread(16);

/// The 4-bit mask of cells `[lo, hi]` (cell indices) inside brick `b` along one axis.
#[inline(always)]
pub(super) fn brick_axis_mask(b: usize, lo: usize, hi: usize) -> usize {
    let (l, h) = (lo.max(4 * b) - 4 * b, hi.min(4 * b + 3) - 4 * b);
    ((1usize << (h + 1)) - 1) & !((1usize << l) - 1)
}

impl OccupancyGrid {
    /// The grid of the triangles `tris` (corner points) over `bbox`: a cell is marked when
    /// a triangle meets it (the cell slightly enlarged, for rounding).
    pub(super) fn new(bbox: &Aabb, tris: &[[DVec3; 3]]) -> Self {
        // About 8 cells per triangle along each axis of a cube root of the count, 16..=160.
        let res = (((tris.len() as f64).cbrt() * 8.0) as usize).clamp(16, 160).next_multiple_of(4);
        let ext = (bbox.max - bbox.min).max(DVec3::splat(f64::MIN_POSITIVE));
        let scale = DVec3::splat(res as f64) / ext;
        let bricks = res / 4;
        let mut g = OccupancyGrid { lo: bbox.min, scale, res, bricks, bits: vec![0; bricks * bricks * bricks] };
        let size = DVec3::ONE / scale;
        // Far more than the rounding of cell bounds and of the overlap test itself.
        let eps = size * 1e-3;
        for t in tris {
            let (lo, hi) = (vmin(vmin(t[0], t[1]), t[2]), vmax(vmax(t[0], t[1]), t[2]));
            let (i0, i1) = (g.cell(lo - eps), g.cell(hi + eps));
            let single = i0 == i1;
            for x in i0[0]..=i1[0] {
                for y in i0[1]..=i1[1] {
                    for z in i0[2]..=i1[2] {
                        let c0 = g.lo + DVec3::new(x as f64, y as f64, z as f64) * size;
                        if single || triangle_meets_box(t, c0 - eps, c0 + size + eps) {
                            let (w, bit) = g.index(x, y, z);
                            g.bits[w] |= 1 << bit;
                        }
                    }
                }
            }
        }
        g
    }

    /// Word and bit of cell `(x, y, z)`.
    #[inline(always)]
    pub(super) fn index(&self, x: usize, y: usize, z: usize) -> (usize, u32) {
        let w = ((x >> 2) * self.bricks + (y >> 2)) * self.bricks + (z >> 2);
        (w, (((x & 3) << 4) | ((y & 3) << 2) | (z & 3)) as u32)
    }

    #[inline]
    pub(super) fn cell(&self, p: DVec3) -> [usize; 3] {
        // Truncation of a non-negative value is its floor (and avoids a libm call).
        let q = (p - self.lo) * self.scale;
        let c = |x: f64| (fmax(x, 0.0) as usize).min(self.res - 1);
        [c(q.x), c(q.y), c(q.z)]
    }

    /// Is every cell overlapped by the box `[lo, hi]` unmarked? (Large boxes: `false`.)
    #[inline]
    pub(super) fn is_empty_box(&self, lo: DVec3, hi: DVec3) -> bool {
        // Cells are found on rounded coordinates: pad by a little more than rounding.
        let pad = DVec3::splat(1e-9) / self.scale;
        let (i0, i1) = (self.cell(lo - pad), self.cell(hi + pad));
        let (b0, b1) = (i0.map(|i| i >> 2), i1.map(|i| i >> 2));
        let n = (b1[0] - b0[0] + 1) * (b1[1] - b0[1] + 1) * (b1[2] - b0[2] + 1);
        if n > GRID_QUERY_BRICKS {
            return false;
        }
        for bx in b0[0]..=b1[0] {
            let mx = SPREAD16[brick_axis_mask(bx, i0[0], i1[0])];
            for by in b0[1]..=b1[1] {
                let mxy = mx * SPREAD4[brick_axis_mask(by, i0[1], i1[1])];
                let row = (bx * self.bricks + by) * self.bricks;
                for bz in b0[2]..=b1[2] {
                    let mask = mxy * brick_axis_mask(bz, i0[2], i1[2]) as u64;
                    if self.bits[row + bz] & mask != 0 {
                        return false;
                    }
                }
            }
        }
        true
    }
}

#[cfg(test)]
mod grid_tests {
    use super::*;

    /// Random small triangles in the unit cube, their boxes and the grid.
    fn setup(seed: u64) -> (Vec<[DVec3; 3]>, Vec<(DVec3, DVec3)>, OccupancyGrid, Aabb) {
        let mut r = crate::rng::Rng::new(seed);
        let mut tris = Vec::new();
        for _ in 0..300u32 {
            let c = DVec3::new(r.next_f64(), r.next_f64(), r.next_f64());
            let mut v = || c + DVec3::new(r.range_f64(-0.03, 0.03), r.range_f64(-0.03, 0.03), r.range_f64(-0.03, 0.03));
            tris.push([v(), v(), v()]);
        }
        let boxes = tris.iter().map(|t| (t[0].min(t[1]).min(t[2]), t[0].max(t[1]).max(t[2]))).collect();
        let bbox = Aabb::new(DVec3::splat(-0.1), DVec3::splat(1.1));
        let grid = OccupancyGrid::new(&bbox, &tris);
        (tris, boxes, grid, bbox)
    }

    fn overlaps(b: &(DVec3, DVec3), lo: DVec3, hi: DVec3) -> bool {
        b.0.cmple(hi).all() && b.1.cmpge(lo).all()
    }

    /// Does the triangle meet the box? Clipping the triangle by the six half-spaces
    /// (independent of the separating-axis test under test).
    fn clipped_meets(t: &[DVec3; 3], lo: DVec3, hi: DVec3) -> bool {
        let mut poly = t.to_vec();
        for axis in 0..3 {
            for (bound, keep_below) in [(hi[axis], true), (lo[axis], false)] {
                let inside = |p: &DVec3| if keep_below { p[axis] <= bound } else { p[axis] >= bound };
                let mut out = Vec::new();
                for k in 0..poly.len() {
                    let (p, q) = (poly[k], poly[(k + 1) % poly.len()]);
                    if inside(&p) {
                        out.push(p);
                    }
                    if inside(&p) != inside(&q) {
                        let s = (bound - p[axis]) / (q[axis] - p[axis]);
                        out.push(p + (q - p) * s);
                    }
                }
                poly = out;
                if poly.is_empty() {
                    return false;
                }
            }
        }
        true
    }

    #[test]
    fn triangle_box_test_agrees_with_clipping() {
        let mut r = crate::rng::Rng::new(7);
        let (mut met, mut missed) = (0, 0);
        for _ in 0..20000 {
            let c = DVec3::new(r.next_f64(), r.next_f64(), r.next_f64());
            let mut v = || c + DVec3::new(r.range_f64(-0.3, 0.3), r.range_f64(-0.3, 0.3), r.range_f64(-0.3, 0.3));
            let t = [v(), v(), v()];
            let lo = c + DVec3::new(r.range_f64(-0.4, 0.2), r.range_f64(-0.4, 0.2), r.range_f64(-0.4, 0.2));
            let hi = lo + DVec3::new(r.range_f64(0.0, 0.2), r.range_f64(0.0, 0.2), r.range_f64(0.0, 0.2));
            let want = clipped_meets(&t, lo, hi);
            assert_eq!(triangle_meets_box(&t, lo, hi), want, "triangle {t:?}, box {lo:?}-{hi:?}");
            if want {
                met += 1;
            } else {
                missed += 1;
            }
        }
        assert!(met > 1000 && missed > 1000, "too few cases: {met} meeting, {missed} apart");
    }

    #[test]
    fn empty_boxes_meet_no_triangle_and_far_boxes_are_empty() {
        for seed in 0..3 {
            let (tris, boxes, grid, bbox) = setup(seed);
            assert_eq!(grid.res % 4, 0);
            let cell = (bbox.max - bbox.min) / grid.res as f64;
            let mut r = crate::rng::Rng::new(100 + seed);
            let (mut empty, mut far, mut in_box) = (0, 0, 0);
            for _ in 0..20000 {
                let c = DVec3::new(r.range_f64(-0.1, 1.1), r.range_f64(-0.1, 1.1), r.range_f64(-0.1, 1.1));
                // Boxes from a fraction of a cell to several bricks, often on brick borders.
                let h = cell * DVec3::new(r.range_f64(0.0, 9.0), r.range_f64(0.0, 9.0), r.range_f64(0.0, 9.0));
                let (lo, hi) = (c - h, c + h);
                let is_empty = grid.is_empty_box(lo, hi);
                if is_empty {
                    empty += 1;
                    if let Some(t) = tris.iter().find(|t| clipped_meets(t, lo, hi)) {
                        panic!("box {lo:?}-{hi:?} called empty but meets triangle {t:?}");
                    }
                    // Empty although a triangle's box meets it: the grid follows triangles.
                    if boxes.iter().any(|b| overlaps(b, lo, hi)) {
                        in_box += 1;
                    }
                }
                // Two cells of clearance from every triangle box, within the brick limit:
                // must be empty (the grid is not just "never empty").
                let (plo, phi) = (lo - cell * 2.0, hi + cell * 2.0);
                let (i0, i1) = (grid.cell(lo), grid.cell(hi));
                let bricks = (0..3).map(|a| (i1[a] >> 2) - (i0[a] >> 2) + 2).product::<usize>();
                if bricks <= GRID_QUERY_BRICKS && !boxes.iter().any(|b| overlaps(b, plo, phi)) {
                    far += 1;
                    assert!(is_empty, "box {lo:?}-{hi:?} is two cells from every triangle but not empty");
                }
            }
            assert!(empty > 1000 && far > 500 && in_box > 10, "too few cases: {empty} empty, {far} far, {in_box} in a triangle's box");
        }
    }
}
