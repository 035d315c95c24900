//! Exact triangle tests (orientation predicates only): segment against triangle, triangle
//! against triangle (coplanar too), and the self-intersection search over a BVH.

use super::*;

/// Exact test: does segment `[a, b]` touch triangle `t` (including its edges, vertices, and a
/// coplanar overlap)?
pub(super) fn segment_touches_triangle(a: DVec3, b: DVec3, t: [DVec3; 3]) -> bool {
    let sa = orient3d(t[0], t[1], t[2], a);
    let sb = orient3d(t[0], t[1], t[2], b);
    if sa == sb && sa != Sign::Zero {
        return false;
    }
    if sa == Sign::Zero && sb == Sign::Zero {
        // Coplanar: conservatively "touching" when the boxes overlap.
        let lo = t[0].min(t[1]).min(t[2]);
        let hi = t[0].max(t[1]).max(t[2]);
        return a.min(b).cmple(hi).all() && a.max(b).cmpge(lo).all();
    }
    let o0 = orient3d(a, b, t[0], t[1]);
    let o1 = orient3d(a, b, t[1], t[2]);
    let o2 = orient3d(a, b, t[2], t[0]);
    let pos = [o0, o1, o2].iter().any(|&s| s == Sign::Positive);
    let neg = [o0, o1, o2].iter().any(|&s| s == Sign::Negative);
    !(pos && neg)
}

/// Pairs of triangles that cross (sharing no vertex, or sharing one vertex with the opposite
/// edge piercing the other), at most `limit`. Degenerate triangles (sorted ids in
/// `degenerate`) are reported as such and left out here: the plane tests below need a
/// triangle with a plane.
pub(super) fn self_intersections(mesh: &TriangleMesh, degenerate: &[u32], limit: usize) -> Vec<(u32, u32)> {
    let nt = mesh.triangles.len();
    if nt < 2 {
        return Vec::new();
    }
    let is_degenerate = |i: usize| degenerate.binary_search(&(i as u32)).is_ok();
    let v = &mesh.vertices;
    let tri = |i: usize| mesh.triangles[i].map(|k| v[k as usize]);
    let (bvh, _) = build_bvh(mesh, 0.0);
    let mut out = Vec::new();
    for i in 0..nt {
        if is_degenerate(i) {
            continue;
        }
        let ti = mesh.triangles[i];
        let pi = tri(i);
        let lo = pi[0].min(pi[1]).min(pi[2]);
        let hi = pi[0].max(pi[1]).max(pi[2]);
        let q = FAabb::new(to_f32(lo, -1.0), to_f32(hi, 1.0));
        bvh.aabb_traverse(q, |bvh, node| {
            let n = &bvh.nodes[node as usize];
            for k in n.first_index..n.first_index + n.prim_count {
                let j = bvh.primitive_indices[k as usize] as usize;
                if j <= i || is_degenerate(j) {
                    continue;
                }
                let tj = mesh.triangles[j];
                let shared: Vec<u32> = ti.iter().copied().filter(|x| tj.contains(x)).collect();
                let pj = tri(j);
                let crosses = match shared.len() {
                    0 => triangles_touch(pi, pj),
                    1 => {
                        // The edge opposite the shared vertex must not pierce the other
                        // triangle's interior (a proper crossing, not a touch at the vertex).
                        let s = shared[0];
                        let opp = |t: [u32; 3], p: [DVec3; 3]| {
                            let k = t.iter().position(|&x| x == s).unwrap();
                            (p[(k + 1) % 3], p[(k + 2) % 3])
                        };
                        let (a, b) = opp(ti, pi);
                        let (c, d) = opp(tj, pj);
                        segment_crosses_interior(a, b, pj) || segment_crosses_interior(c, d, pi)
                    }
                    _ => false,
                };
                if crosses {
                    out.push((i as u32, j as u32));
                    if out.len() >= limit {
                        return false;
                    }
                }
            }
            true
        });
        if out.len() >= limit {
            break;
        }
    }
    out
}

/// Exact test: do two triangles (sharing no vertex) intersect or touch? Each must straddle
/// or touch the other's plane; coplanar pairs, and edges lying in the other triangle's plane,
/// are decided in that plane.
pub(super) fn triangles_touch(a: [DVec3; 3], b: [DVec3; 3]) -> bool {
    let sb = b.map(|q| orient3d(a[0], a[1], a[2], q));
    if sb.iter().all(|&x| x == Sign::Positive) || sb.iter().all(|&x| x == Sign::Negative) {
        return false;
    }
    let sa = a.map(|q| orient3d(b[0], b[1], b[2], q));
    if sa.iter().all(|&x| x == Sign::Positive) || sa.iter().all(|&x| x == Sign::Negative) {
        return false;
    }
    if sb.iter().all(|&x| x == Sign::Zero) {
        return coplanar_triangles_touch(a, b);
    }
    let edge_touches = |p: DVec3, q: DVec3, sp: Sign, sq: Sign, t: [DVec3; 3]| -> bool {
        if sp == Sign::Zero && sq == Sign::Zero {
            // The edge lies in the triangle's plane: a degenerate triangle (p, q, q) in 2D.
            coplanar_triangles_touch(t, [p, q, q])
        } else {
            segment_touches_triangle(p, q, t)
        }
    };
    (0..3).any(|e| edge_touches(a[e], a[(e + 1) % 3], sa[e], sa[(e + 1) % 3], b))
        || (0..3).any(|e| edge_touches(b[e], b[(e + 1) % 3], sb[e], sb[(e + 1) % 3], a))
}

/// Exact test for two coplanar triangles: do they overlap or touch? Both are projected on the
/// coordinate plane where the first is largest (orientations of coplanar points are preserved
/// by that projection, up to a common sign). The first must not be degenerate; the second may
/// be (a segment given as `[p, q, q]`).
pub(super) fn coplanar_triangles_touch(a: [DVec3; 3], b: [DVec3; 3]) -> bool {
    use robust::{orient2d, Coord};
    let n = (a[1] - a[0]).cross(a[2] - a[0]).abs();
    let (u, v) = if n.x >= n.y && n.x >= n.z {
        (1, 2)
    } else if n.y >= n.z {
        (2, 0)
    } else {
        (0, 1)
    };
    let p = |q: DVec3| Coord { x: q[u], y: q[v] };
    let o = |a: DVec3, b: DVec3, c: DVec3| Sign::of(orient2d(p(a), p(b), p(c)));
    // Closed segments [a0, a1] and [b0, b1] in the plane intersect?
    let seg = |a0: DVec3, a1: DVec3, b0: DVec3, b1: DVec3| -> bool {
        let (d1, d2) = (o(a0, a1, b0), o(a0, a1, b1));
        let (d3, d4) = (o(b0, b1, a0), o(b0, b1, a1));
        if d1 != Sign::Zero && d1 == d2 || d3 != Sign::Zero && d3 == d4 {
            return false;
        }
        if d1 == Sign::Zero && d2 == Sign::Zero {
            // Collinear: overlap of the projections on the line.
            let (lo_a, hi_a) = (a0.min(a1), a0.max(a1));
            let (lo_b, hi_b) = (b0.min(b1), b0.max(b1));
            return lo_a.cmple(hi_b).all() && lo_b.cmple(hi_a).all();
        }
        true
    };
    // A point inside (or on) a triangle?
    let inside = |q: DVec3, t: [DVec3; 3]| -> bool {
        let s = [o(t[0], t[1], q), o(t[1], t[2], q), o(t[2], t[0], q)];
        !(s.contains(&Sign::Positive) && s.contains(&Sign::Negative))
    };
    for i in 0..3 {
        for j in 0..3 {
            if seg(a[i], a[(i + 1) % 3], b[j], b[(j + 1) % 3]) {
                return true;
            }
        }
    }
    // Containment: a vertex of one inside the other (the second may be a degenerate triangle,
    // a segment, which contains nothing).
    let b_degenerate = o(b[0], b[1], b[2]) == Sign::Zero;
    inside(b[0], a) || (!b_degenerate && inside(a[0], b))
}

/// Exact test: does segment `[a, b]` cross the open interior of triangle `t` (strictly)?
pub(super) fn segment_crosses_interior(a: DVec3, b: DVec3, t: [DVec3; 3]) -> bool {
    let sa = orient3d(t[0], t[1], t[2], a);
    let sb = orient3d(t[0], t[1], t[2], b);
    if sa == Sign::Zero || sb == Sign::Zero || sa == sb {
        return false;
    }
    let o0 = orient3d(a, b, t[0], t[1]);
    let o1 = orient3d(a, b, t[1], t[2]);
    let o2 = orient3d(a, b, t[2], t[0]);
    o0 != Sign::Zero && o0 == o1 && o1 == o2
}
