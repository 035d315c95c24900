//! An independent surface-distance checker for the domain tests (tests/domains.rs): exact
//! point-to-triangle distance, a uniform grid over a triangle set for nearest-triangle
//! queries, area-uniform random samples on triangles, and the two-sided Hausdorff distance
//! between two triangle sets estimated from those samples (plus every vertex).
//!
//! Like the mesh checker beside it, it uses none of delmesh's geometry: its own vector math
//! (from `checker.rs`), its own closest-point routine (projection on the plane when it falls
//! inside, else the nearest point of the three edges), its own random numbers (SplitMix64). [`self_test`] compares the grid against brute force
//! and the closest point against a dense barycentric search.
#![allow(dead_code)]
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use super::checker::{add, cross, dot, norm, scale, sub, V3};
use super::support::CUBE_QUADS;

/// The point of segment `[a, b]` nearest to `p`.
pub fn closest_point_on_segment(p: V3, a: V3, b: V3) -> V3 {
    let d = sub(b, a);
    let l = dot(d, d);
    let t = if l > 0.0 {
        (dot(sub(p, a), d) / l).clamp(0.0, 1.0)
    } else {
        0.0
    };
    add(a, scale(d, t))
}

/// The point of triangle `(a, b, c)` nearest to `p`: the orthogonal projection on the plane
/// when it falls inside the triangle (all three edge normals agree with the triangle's),
/// else the nearest point of the three edges. Degenerate triangles (zero normal) are their
/// edges. Written for robustness rather than speed: no division by a small determinant.
pub fn closest_point_on_triangle(p: V3, a: V3, b: V3, c: V3) -> V3 {
    let n = cross(sub(b, a), sub(c, a));
    let nn = dot(n, n);
    if nn > 0.0 {
        let q = sub(p, scale(n, dot(sub(p, a), n) / nn));
        let inside = dot(cross(sub(b, a), sub(q, a)), n) >= 0.0
            && dot(cross(sub(c, b), sub(q, b)), n) >= 0.0
            && dot(cross(sub(a, c), sub(q, c)), n) >= 0.0;
        if inside {
            return q;
        }
    }
    let cands = [
        closest_point_on_segment(p, a, b),
        closest_point_on_segment(p, b, c),
        closest_point_on_segment(p, c, a),
    ];
    let d = |x: &V3| dot(sub(p, *x), sub(p, *x));
    let mut best = cands[0];
    for x in &cands[1..] {
        if d(x) < d(&best) {
            best = *x;
        }
    }
    best
}

/// Distance from `p` to triangle `(a, b, c)`.
pub fn point_triangle_distance(p: V3, t: &[V3; 3]) -> f64 {
    norm(sub(p, closest_point_on_triangle(p, t[0], t[1], t[2])))
}

/// A set of triangles with a uniform grid for nearest-triangle queries.
pub struct TriangleSet {
    pub tris: Vec<[V3; 3]>,
    lo: V3,
    h: f64,
    n: [usize; 3],
    /// Compressed cell lists: triangles of cell `c` are `items[start[c]..start[c + 1]]`.
    start: Vec<u32>,
    items: Vec<u32>,
}

impl TriangleSet {
    /// Bins the triangles by their bounding boxes into cubic cells of twice the mean edge
    /// length (grown until there are at most 2^21 cells).
    pub fn new(tris: Vec<[V3; 3]>) -> TriangleSet {
        assert!(!tris.is_empty(), "TriangleSet of no triangles");
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        let mut edge = 0.0;
        for t in &tris {
            for p in t {
                for k in 0..3 {
                    lo[k] = lo[k].min(p[k]);
                    hi[k] = hi[k].max(p[k]);
                }
            }
            edge += norm(sub(t[1], t[0])) + norm(sub(t[2], t[1])) + norm(sub(t[0], t[2]));
        }
        let ext = sub(hi, lo);
        let diag = norm(ext).max(1e-300);
        let mut h = (2.0 * edge / (3.0 * tris.len() as f64)).max(1e-6 * diag);
        let cells = |h: f64| (0..3).map(|k| (ext[k] / h).floor() as usize + 1).product::<usize>();
        while cells(h) > 1 << 21 {
            h *= 1.25;
        }
        let n = [0, 1, 2].map(|k| (ext[k] / h).floor() as usize + 1);
        let cell_of =
            |p: V3| -> [usize; 3] { [0, 1, 2].map(|k| (((p[k] - lo[k]) / h).floor().max(0.0) as usize).min(n[k] - 1)) };
        let idx = |c: [usize; 3]| (c[2] * n[1] + c[1]) * n[0] + c[0];
        let ncell = n[0] * n[1] * n[2];
        let mut count = vec![0u32; ncell + 1];
        let ranges: Vec<([usize; 3], [usize; 3])> = tris
            .iter()
            .map(|t| {
                let mut a = [f64::INFINITY; 3];
                let mut b = [f64::NEG_INFINITY; 3];
                for p in t {
                    for k in 0..3 {
                        a[k] = a[k].min(p[k]);
                        b[k] = b[k].max(p[k]);
                    }
                }
                (cell_of(a), cell_of(b))
            })
            .collect();
        for (c0, c1) in &ranges {
            for z in c0[2]..=c1[2] {
                for y in c0[1]..=c1[1] {
                    for x in c0[0]..=c1[0] {
                        count[idx([x, y, z]) + 1] += 1;
                    }
                }
            }
        }
        for c in 0..ncell {
            count[c + 1] += count[c];
        }
        let start = count.clone();
        let mut fill = count;
        let mut items = vec![0u32; start[ncell] as usize];
        for (i, (c0, c1)) in ranges.iter().enumerate() {
            for z in c0[2]..=c1[2] {
                for y in c0[1]..=c1[1] {
                    for x in c0[0]..=c1[0] {
                        let c = idx([x, y, z]);
                        items[fill[c] as usize] = i as u32;
                        fill[c] += 1;
                    }
                }
            }
        }
        TriangleSet {
            tris,
            lo,
            h,
            n,
            start,
            items,
        }
    }

    /// Distance from `p` to the nearest triangle, by brute force.
    pub fn distance_brute(&self, p: V3) -> f64 {
        self.tris
            .iter()
            .map(|t| point_triangle_distance(p, t))
            .fold(f64::INFINITY, f64::min)
    }

    /// Distance from `p` to the nearest triangle. Searches the grid in rings of cells around
    /// `p`'s cell (clamped into the grid): after ring `r`, every triangle not yet seen lies
    /// wholly in cells at least `r + 1` cells away, so at least `r h` from `p`; the search
    /// stops once the best distance is within that bound or the rings cover the grid.
    pub fn distance(&self, p: V3) -> f64 {
        let n = self.n;
        let c: [i64; 3] =
            [0, 1, 2].map(|k| (((p[k] - self.lo[k]) / self.h).floor().max(0.0) as i64).min(n[k] as i64 - 1));
        let rmax = n.iter().copied().max().unwrap() as i64;
        let mut best = f64::INFINITY;
        for r in 0..=rmax {
            for z in (c[2] - r).max(0)..=(c[2] + r).min(n[2] as i64 - 1) {
                for y in (c[1] - r).max(0)..=(c[1] + r).min(n[1] as i64 - 1) {
                    let on_shell_zy = (z - c[2]).abs() == r || (y - c[1]).abs() == r;
                    let xs: Vec<i64> = if on_shell_zy {
                        ((c[0] - r).max(0)..=(c[0] + r).min(n[0] as i64 - 1)).collect()
                    } else {
                        [c[0] - r, c[0] + r]
                            .into_iter()
                            .filter(|&x| x >= 0 && x < n[0] as i64)
                            .collect()
                    };
                    for x in xs {
                        let ci = ((z as usize * n[1]) + y as usize) * n[0] + x as usize;
                        for &t in &self.items[self.start[ci] as usize..self.start[ci + 1] as usize] {
                            best = best.min(point_triangle_distance(p, &self.tris[t as usize]));
                        }
                    }
                }
            }
            if best <= r as f64 * self.h {
                break;
            }
        }
        best
    }

    /// Total area.
    pub fn area(&self) -> f64 {
        self.tris
            .iter()
            .map(|t| 0.5 * norm(cross(sub(t[1], t[0]), sub(t[2], t[0]))))
            .sum()
    }
}

/// SplitMix64: a small deterministic generator.
pub struct Rng(pub u64);

impl Rng {
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    pub fn f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// `count` points uniformly distributed on the triangles (by area), deterministic in `seed`.
pub fn sample_triangles(tris: &[[V3; 3]], count: usize, seed: u64) -> Vec<V3> {
    let mut cum = Vec::with_capacity(tris.len());
    let mut total = 0.0;
    for t in tris {
        total += 0.5 * norm(cross(sub(t[1], t[0]), sub(t[2], t[0])));
        cum.push(total);
    }
    let mut rng = Rng(seed);
    (0..count)
        .map(|_| {
            let x = rng.f64() * total;
            let i = cum.partition_point(|&c| c <= x).min(tris.len() - 1);
            let t = &tris[i];
            // Uniform in the triangle: a + u (b - a) + v (c - a) with the square-root trick.
            let (r1, r2) = (rng.f64().sqrt(), rng.f64());
            let (u, v) = (r1 * (1.0 - r2), r1 * r2);
            add(t[0], add(scale(sub(t[1], t[0]), u), scale(sub(t[2], t[0]), v)))
        })
        .collect()
}

/// The largest distance from `points` to `to`, with the point where it is reached.
pub fn max_distance(points: &[V3], to: &TriangleSet) -> (f64, V3) {
    let mut worst = (0.0, [f64::NAN; 3]);
    for &p in points {
        let d = to.distance(p);
        if !(d <= worst.0) {
            worst = (d, p);
        }
    }
    worst
}

/// One direction of a Hausdorff estimate.
#[derive(Clone, Copy, Debug)]
pub struct Directed {
    pub max: f64,
    pub mean: f64,
    pub at: V3,
}

/// Two-sided Hausdorff distance between triangle sets `a` and `b`, estimated from `samples`
/// area-uniform random points on each plus all their vertices: (from a to b, from b to a).
pub fn hausdorff(a: &TriangleSet, b: &TriangleSet, samples: usize, seed: u64) -> (Directed, Directed) {
    let dir = |from: &TriangleSet, to: &TriangleSet, seed: u64| {
        let mut pts = sample_triangles(&from.tris, samples, seed);
        pts.extend(from.tris.iter().flatten().copied());
        let mut sum = 0.0;
        let mut worst = (0.0, [f64::NAN; 3]);
        for &p in &pts {
            let d = to.distance(p);
            sum += d;
            if !(d <= worst.0) {
                worst = (d, p);
            }
        }
        Directed {
            max: worst.0,
            mean: sum / pts.len() as f64,
            at: worst.1,
        }
    };
    (dir(a, b, seed), dir(b, a, seed ^ 0x5555))
}

/// Triangles of an indexed set, as coordinates.
pub fn triangles_of(pos: &[f64], tris: &[[u32; 3]]) -> Vec<[V3; 3]> {
    let v = |i: u32| {
        let i = i as usize * 3;
        [pos[i], pos[i + 1], pos[i + 2]]
    };
    tris.iter().map(|t| t.map(v)).collect()
}

/// Checks the checker: the closest point against a dense barycentric search on random
/// triangles (including slivers and degenerate ones), the grid against brute force, and the
/// Hausdorff distance of a unit cube's surface and a copy of it moved by a known offset.
pub fn self_test() {
    let mut rng = Rng(42);
    let mut rp = |s: f64| [0, 1, 2].map(|_| (rng.f64() - 0.5) * s);
    let mut tris = Vec::new();
    for k in 0..40 {
        let a = rp(2.0);
        let b = rp(2.0);
        let c = match k % 4 {
            0 => add(a, scale(sub(b, a), 0.3)),                        // collinear
            1 => a,                                                    // repeated vertex
            2 => add(add(a, scale(sub(b, a), 0.5)), [1e-7, 0.0, 0.0]), // sliver
            _ => rp(2.0),
        };
        tris.push([a, b, c]);
    }
    for t in &tris {
        for _ in 0..10 {
            let p = rp(4.0);
            let q = closest_point_on_triangle(p, t[0], t[1], t[2]);
            let d = norm(sub(p, q));
            // q lies on the triangle: it is within rounding of the plane and inside.
            let mut brute = f64::INFINITY;
            let m = 200;
            for i in 0..=m {
                for j in 0..=m - i {
                    let (u, v) = (i as f64 / m as f64, j as f64 / m as f64);
                    let x = add(t[0], add(scale(sub(t[1], t[0]), u), scale(sub(t[2], t[0]), v)));
                    brute = brute.min(norm(sub(p, x)));
                }
            }
            let span = norm(sub(t[1], t[0])) + norm(sub(t[2], t[0]));
            assert!(
                d <= brute + 1e-12,
                "closest point {q:?} at {d} but a sample is at {brute}"
            );
            assert!(
                brute - d <= span / m as f64 + 1e-12,
                "closest distance {d} vs dense {brute}"
            );
        }
    }
    // Grid vs brute force, points near and far.
    let set = TriangleSet::new(tris);
    for _ in 0..2000 {
        let p = rp(6.0);
        let (g, b) = (set.distance(p), set.distance_brute(p));
        assert!((g - b).abs() <= 1e-14, "grid {g} vs brute force {b} at {p:?}");
    }
    // Two unit cubes' surfaces, one moved by 0.01 along z: the Hausdorff distance is 0.01,
    // reached on the top and bottom faces (a corner of one is on a side face of the other).
    let cube = |o: V3| -> Vec<[V3; 3]> {
        let c = |i: u32| add(o, [(i & 1) as f64, ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64]);
        CUBE_QUADS
            .iter()
            .flat_map(|q| [[c(q[0]), c(q[1]), c(q[2])], [c(q[0]), c(q[2]), c(q[3])]])
            .collect()
    };
    let off = [0.0, 0.0, 0.01];
    let (a, b) = (TriangleSet::new(cube([0.0; 3])), TriangleSet::new(cube(off)));
    let (ab, ba) = hausdorff(&a, &b, 5000, 1);
    let exact = norm(off);
    for d in [ab, ba] {
        assert!((d.max - exact).abs() < 1e-12, "cube Hausdorff {} vs {exact}", d.max);
    }
    assert!((a.area() - 6.0).abs() < 1e-12);
}
