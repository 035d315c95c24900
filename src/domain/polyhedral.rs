//! Polyhedral domains: the inside of closed triangle surfaces (CGAL's `Polyhedral_mesh_domain_3`
//! and, with several surfaces, `Polyhedral_complex_mesh_domain_3`).
//!
//! * A bounding volume hierarchy over the triangles (`obvhs`, single precision) finds
//!   candidate triangles; boxes are widened so that rounding never loses a candidate, and every
//!   decision is made in double precision with exact orientation predicates.
//! * Segment queries return the crossing nearest to the segment's first end, with the labels of
//!   the two sides of the crossed triangle (each surface carries the subdomains on its two
//!   sides: in front of its outward normal and behind it).
//! * The inside test casts rays in several directions; the side of the nearest crossed
//!   triangle gives the label; rays that graze an edge or vertex are replaced, and the answer
//!   is a majority vote. The mesher also passes, with each point, a nearby point of known
//!   label: when the segment between them touches no triangle (exact test), the label is
//!   inherited, which keeps labels consistent with the segment queries and avoids most rays.
//! * Input checks before meshing: boundary (open) edges, non-manifold edges, degenerate
//!   triangles and self-intersections; inconsistent orientation is fixed by propagation across
//!   edges, inside-out components by their signed volume.

use super::*;
use crate::geometry::predicates::{orient3d, Sign};
use crate::geometry::{fclamp, fmax, fmin, vmax, vmin};
use crate::model::TriangleMesh;
use obvhs::aabb::Aabb as FAabb;
use obvhs::bvh2::Bvh2;
use super::bvh::build_sah_bvh;
use obvhs::ray::Ray;
use glam::Vec3A;

/// One closed surface of a polyhedral complex with the subdomains on its sides.
#[derive(Clone, Debug)]
pub struct Surface {
    /// The triangles (outward orientation is repaired if needed).
    pub mesh: TriangleMesh,
    /// Subdomain behind the surface (inside, opposite the outward normal).
    pub inside: Label,
    /// Subdomain in front of the surface (outside).
    pub outside: Label,
}

/// Problems found in an input surface.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SurfaceDefects {
    /// Edges used by one triangle only (the surface is not closed).
    pub boundary_edges: Vec<[u32; 2]>,
    /// Edges used by more than two triangles.
    pub nonmanifold_edges: Vec<[u32; 2]>,
    /// Triangles with a repeated vertex or zero area.
    pub degenerate_triangles: Vec<u32>,
    /// Pairs of triangles that cross each other (first ones found, at most 100).
    pub self_intersections: Vec<(u32, u32)>,
    /// Number of triangles whose orientation was flipped to agree with their neighbours.
    pub reoriented: usize,
    /// Number of connected components turned inside out (negative volume), now fixed.
    pub inverted_components: usize,
    /// Components nested inside an odd number of others: cavities (holes in the solid),
    /// oriented inward (see [`check_and_orient`]).
    pub cavities: usize,
}

impl SurfaceDefects {
    /// Does the surface have defects that make its inside undefined?
    pub fn is_blocking(&self) -> bool {
        !self.boundary_edges.is_empty()
            || !self.nonmanifold_edges.is_empty()
            || !self.degenerate_triangles.is_empty()
            || !self.self_intersections.is_empty()
    }

    /// A one-line description: what and where (counts and the first few elements).
    pub fn describe(&self, verts: &[DVec3]) -> String {
        let mut parts = Vec::new();
        let first_edges = |e: &[[u32; 2]]| -> String {
            e.iter()
                .take(3)
                .map(|[a, b]| {
                    let (p, q) = (verts[*a as usize], verts[*b as usize]);
                    format!("{a}-{b} ({:.4} {:.4} {:.4})-({:.4} {:.4} {:.4})", p.x, p.y, p.z, q.x, q.y, q.z)
                })
                .collect::<Vec<_>>()
                .join(", ")
        };
        if !self.boundary_edges.is_empty() {
            parts.push(format!(
                "{} boundary edges (the surface is not closed: holes), e.g. vertices {}",
                self.boundary_edges.len(),
                first_edges(&self.boundary_edges)
            ));
        }
        if !self.nonmanifold_edges.is_empty() {
            parts.push(format!(
                "{} non-manifold edges (shared by more than two triangles), e.g. {}",
                self.nonmanifold_edges.len(),
                first_edges(&self.nonmanifold_edges)
            ));
        }
        if !self.degenerate_triangles.is_empty() {
            parts.push(format!(
                "{} degenerate triangles (zero area or repeated vertex), e.g. triangles {:?}",
                self.degenerate_triangles.len(),
                &self.degenerate_triangles[..self.degenerate_triangles.len().min(5)]
            ));
        }
        if !self.self_intersections.is_empty() {
            parts.push(format!(
                "{}{} pairs of self-intersecting triangles, e.g. {:?}",
                self.self_intersections.len(),
                if self.self_intersections.len() >= 100 { "+" } else { "" },
                &self.self_intersections[..self.self_intersections.len().min(3)]
            ));
        }
        parts.join("; ")
    }
}

#[inline]
fn ekey(a: u32, b: u32) -> (u32, u32) {
    if a < b {
        (a, b)
    } else {
        (b, a)
    }
}

/// Are three points exactly collinear?
fn collinear3(a: DVec3, b: DVec3, c: DVec3) -> bool {
    use robust::{orient2d, Coord};
    let o = |ax: f64, ay: f64, bx: f64, by: f64, cx: f64, cy: f64| {
        orient2d(Coord { x: ax, y: ay }, Coord { x: bx, y: by }, Coord { x: cx, y: cy })
    };
    o(a.x, a.y, b.x, b.y, c.x, c.y) == 0.0
        && o(a.y, a.z, b.y, b.z, c.y, c.z) == 0.0
        && o(a.z, a.x, b.z, b.x, c.z, c.x) == 0.0
}

/// Finds defects, makes orientations consistent across manifold edges and turns inside-out
/// components outward. `mesh` is modified in place (only triangle orientations).
pub fn check_and_orient(mesh: &mut TriangleMesh) -> SurfaceDefects {
    let mut d = SurfaceDefects::default();
    let v = &mesh.vertices;
    let nt = mesh.triangles.len();
    for (i, t) in mesh.triangles.iter().enumerate() {
        if t[0] == t[1] || t[1] == t[2] || t[0] == t[2] || collinear3(v[t[0] as usize], v[t[1] as usize], v[t[2] as usize]) {
            d.degenerate_triangles.push(i as u32);
        }
    }
    // Edges, sorted for determinism: (key, triangle).
    let mut edges: Vec<((u32, u32), u32)> = Vec::with_capacity(3 * nt);
    for (i, t) in mesh.triangles.iter().enumerate() {
        for k in 0..3 {
            edges.push((ekey(t[k], t[(k + 1) % 3]), i as u32));
        }
    }
    edges.sort_unstable();
    // Triangle adjacency across manifold edges.
    let mut adj: Vec<Vec<u32>> = vec![Vec::new(); nt];
    let mut i = 0;
    while i < edges.len() {
        let mut j = i;
        while j < edges.len() && edges[j].0 == edges[i].0 {
            j += 1;
        }
        let (a, b) = edges[i].0;
        match j - i {
            1 => d.boundary_edges.push([a, b]),
            2 => {
                let (t1, t2) = (edges[i].1, edges[i + 1].1);
                if t1 != t2 {
                    adj[t1 as usize].push(t2);
                    adj[t2 as usize].push(t1);
                }
            }
            _ => d.nonmanifold_edges.push([a, b]),
        }
        i = j;
    }
    // Orientation propagation (breadth first from the lowest unvisited triangle).
    let same_dir = |t1: [u32; 3], t2: [u32; 3]| -> bool {
        // Do the triangles traverse their shared edge in the same direction?
        for k in 0..3 {
            let (a, b) = (t1[k], t1[(k + 1) % 3]);
            for m in 0..3 {
                if t2[m] == a && t2[(m + 1) % 3] == b {
                    return true;
                }
            }
        }
        false
    };
    let mut comp = vec![u32::MAX; nt];
    let mut ncomp = 0u32;
    for seed in 0..nt {
        if comp[seed] != u32::MAX {
            continue;
        }
        comp[seed] = ncomp;
        let mut queue = vec![seed as u32];
        let mut k = 0;
        while k < queue.len() {
            let t = queue[k] as usize;
            k += 1;
            for &o in &adj[t] {
                let o = o as usize;
                if comp[o] == u32::MAX {
                    comp[o] = ncomp;
                    if same_dir(mesh.triangles[t], mesh.triangles[o]) {
                        mesh.triangles[o].swap(1, 2);
                        d.reoriented += 1;
                    }
                    queue.push(o as u32);
                }
            }
        }
        ncomp += 1;
    }
    // Signed volume per component (about a point near the surface, for precision far from
    // the origin); negative: inside out.
    let o = v.first().copied().unwrap_or(DVec3::ZERO);
    let mut vol = vec![0.0f64; ncomp as usize];
    for (i, t) in mesh.triangles.iter().enumerate() {
        let (a, b, c) = (v[t[0] as usize] - o, v[t[1] as usize] - o, v[t[2] as usize] - o);
        vol[comp[i] as usize] += a.dot(b.cross(c)) / 6.0;
    }
    // Several closed components in one surface are read by nesting parity, as CGAL's
    // polyhedral domain reads them: a component inside an odd number of others bounds a
    // cavity (its normal points into the hole), inside an even number a solid (outward).
    let depth = nesting_depths(mesh, &comp, ncomp as usize);
    for (c, &vc) in vol.iter().enumerate() {
        let cavity = depth[c] % 2 == 1;
        if cavity {
            d.cavities += 1;
        }
        // A cavity's component wants a negative volume, a solid's a positive one.
        if (vc < 0.0) != cavity {
            if !cavity {
                d.inverted_components += 1;
            }
            for (i, t) in mesh.triangles.iter_mut().enumerate() {
                if comp[i] as usize == c {
                    t.swap(1, 2);
                }
            }
        }
    }
    d.self_intersections = self_intersections(mesh, &d.degenerate_triangles, 100);
    d
}

/// The winding number of the closed triangle set `tris` around `p` (the sum of the
/// triangles' solid angles over 4 pi, rounded): +-1 inside a closed component, 0 outside,
/// whatever the orientation's sign convention (taken in absolute value by the callers).
fn winding_number(verts: &[DVec3], tris: impl Iterator<Item = [u32; 3]>, p: DVec3) -> i64 {
    let mut sum = 0.0;
    for t in tris {
        let (a, b, c) = (verts[t[0] as usize] - p, verts[t[1] as usize] - p, verts[t[2] as usize] - p);
        let (la, lb, lc) = (a.length(), b.length(), c.length());
        let num = a.dot(b.cross(c));
        let den = la * lb * lc + a.dot(b) * lc + a.dot(c) * lb + b.dot(c) * la;
        sum += 2.0 * num.atan2(den);
    }
    (sum / (4.0 * std::f64::consts::PI)).round() as i64
}

/// For each connected component (`comp[t]`, `n` of them), how many other components enclose
/// it: the winding number of each other component around a point of this one (the centroid
/// of its first triangle), for the components whose box holds that point.
fn nesting_depths(mesh: &TriangleMesh, comp: &[u32], n: usize) -> Vec<usize> {
    let mut depth = vec![0usize; n];
    if n < 2 {
        return depth;
    }
    let v = &mesh.vertices;
    let mut lo = vec![DVec3::splat(f64::INFINITY); n];
    let mut hi = vec![DVec3::splat(f64::NEG_INFINITY); n];
    let mut sample: Vec<Option<DVec3>> = vec![None; n];
    let mut members: Vec<Vec<[u32; 3]>> = vec![Vec::new(); n];
    for (i, t) in mesh.triangles.iter().enumerate() {
        let c = comp[i] as usize;
        let p = t.map(|k| v[k as usize]);
        for q in p {
            lo[c] = lo[c].min(q);
            hi[c] = hi[c].max(q);
        }
        let area = (p[1] - p[0]).cross(p[2] - p[0]).length();
        if sample[c].is_none() && area > 0.0 {
            sample[c] = Some((p[0] + p[1] + p[2]) / 3.0);
        }
        members[c].push(*t);
    }
    for c in 0..n {
        let Some(p) = sample[c] else { continue };
        for o in 0..n {
            if o == c || p.cmplt(lo[o]).any() || p.cmpgt(hi[o]).any() {
                continue;
            }
            if winding_number(v, members[o].iter().copied(), p) != 0 {
                depth[c] += 1;
            }
        }
    }
    depth
}

/// The subdomains on the surfaces' sides must describe one bounded domain:
/// * the outermost surfaces (inside no other) have subdomain 0 outside: the region beyond
///   every surface is unbounded, and 0 is "outside the domain";
/// * a triangle given twice (two surfaces sharing a face) has the same subdomain on each of
///   its sides in both.
fn check_sides(verts: &[DVec3], tris: &[[u32; 3]], sides: &[(Label, Label)], surface_of: &[u32], name: &str) -> Result<(), PolyhedralError> {
    let err = |message: String| PolyhedralError { message, defects: None };
    let ns = surface_of.last().map_or(0, |&s| s as usize + 1);
    let mut first = vec![usize::MAX; ns];
    for (t, &s) in surface_of.iter().enumerate() {
        if first[s as usize] == usize::MAX {
            first[s as usize] = t;
        }
    }
    for s in 0..ns {
        let t0 = first[s];
        if t0 == usize::MAX || sides[t0].1 == 0 {
            continue;
        }
        let p = tris[t0].map(|k| verts[k as usize]);
        let c = (p[0] + p[1] + p[2]) / 3.0;
        let enclosed = (0..ns).any(|o| {
            o != s && winding_number(verts, tris.iter().zip(surface_of).filter(|(_, &so)| so as usize == o).map(|(t, _)| *t), c) != 0
        });
        if !enclosed {
            let (i, o) = sides[t0];
            return Err(err(format!(
                "{name}{}: the outside of this surface is subdomain {o}, but nothing encloses it: the region \
                 outside every surface is unbounded and must be 0 (outside the domain); give it the \
                 subdomains INSIDE,0 (e.g. FILE:{},0{})",
                if ns > 1 { format!(" (surface {})", s + 1) } else { String::new() },
                if i != 0 { i } else { o },
                if i == 0 { ", or swap the two labels" } else { "" },
            )));
        }
    }
    if ns < 2 {
        return Ok(());
    }
    // Triangles with the same three corners, found by sorting their corners' coordinates.
    let key = |t: &[u32; 3]| -> ([[u64; 3]; 3], bool) {
        let mut c = t.map(|k| verts[k as usize].to_array().map(f64::to_bits));
        // Sorting three items: count swaps for the orientation's parity.
        let mut odd = false;
        for (a, b) in [(0, 1), (1, 2), (0, 1)] {
            if c[a] > c[b] {
                c.swap(a, b);
                odd = !odd;
            }
        }
        (c, odd)
    };
    let mut keyed: Vec<([[u64; 3]; 3], bool, usize)> = tris.iter().enumerate().map(|(i, t)| {
        let (k, odd) = key(t);
        (k, odd, i)
    }).collect();
    keyed.sort_unstable_by(|a, b| a.0.cmp(&b.0).then(a.2.cmp(&b.2)));
    for w in keyed.windows(2) {
        if w[0].0 != w[1].0 {
            continue;
        }
        // (behind, in front) of the triangle in its sorted corner order.
        let side = |&(_, odd, i): &([[u64; 3]; 3], bool, usize)| if odd { (sides[i].1, sides[i].0) } else { sides[i] };
        let (a, b) = (side(&w[0]), side(&w[1]));
        if a != b {
            let (s1, s2) = (surface_of[w[0].2] + 1, surface_of[w[1].2] + 1);
            let p = verts[tris[w[0].2][0] as usize];
            return Err(err(format!(
                "{name}: surfaces {s1} and {s2} share a triangle (at {:.6} {:.6} {:.6}) with different subdomains \
                 on its sides ({} and {} on one side, {} and {} on the other): the subdomains would depend on \
                 which surface is read first; give each shared face once, or label the surfaces so that both \
                 agree",
                p.x, p.y, p.z, a.0, b.0, a.1, b.1
            )));
        }
    }
    Ok(())
}

/// Exact test: does segment `[a, b]` touch triangle `t` (including its edges, vertices, and a
/// coplanar overlap)?
fn segment_touches_triangle(a: DVec3, b: DVec3, t: [DVec3; 3]) -> bool {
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
fn self_intersections(mesh: &TriangleMesh, degenerate: &[u32], limit: usize) -> Vec<(u32, u32)> {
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
fn triangles_touch(a: [DVec3; 3], b: [DVec3; 3]) -> bool {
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
fn coplanar_triangles_touch(a: [DVec3; 3], b: [DVec3; 3]) -> bool {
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
fn segment_crosses_interior(a: DVec3, b: DVec3, t: [DVec3; 3]) -> bool {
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

#[inline]
fn to_f32(p: DVec3, dir: f64) -> Vec3A {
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
fn build_bvh(mesh: &TriangleMesh, margin: f64) -> (Bvh2, Vec<FAabb>) {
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
fn triangle_meets_box(t: &[DVec3; 3], lo: DVec3, hi: DVec3) -> bool {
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
struct OccupancyGrid {
    lo: DVec3,
    scale: DVec3,
    /// Cells per axis (a multiple of 4).
    res: usize,
    /// Bricks per axis (`res / 4`).
    bricks: usize,
    bits: Vec<u64>,
}

/// At most this many bricks are read for one box test (larger boxes are not "empty").
const GRID_QUERY_BRICKS: usize = 27;

/// `spread(s)[m]`: bit `s * i` set for every bit `i` of the 4-bit mask `m`.
const fn spread(stride: u32) -> [u64; 16] {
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
const SPREAD4: [u64; 16] = spread(4);
const SPREAD16: [u64; 16] = spread(16);

/// The 4-bit mask of cells `[lo, hi]` (cell indices) inside brick `b` along one axis.
#[inline(always)]
fn brick_axis_mask(b: usize, lo: usize, hi: usize) -> usize {
    let (l, h) = (lo.max(4 * b) - 4 * b, hi.min(4 * b + 3) - 4 * b);
    ((1usize << (h + 1)) - 1) & !((1usize << l) - 1)
}

impl OccupancyGrid {
    /// The grid of the triangles `tris` (corner points) over `bbox`: a cell is marked when
    /// a triangle meets it (the cell slightly enlarged, for rounding).
    fn new(bbox: &Aabb, tris: &[[DVec3; 3]]) -> Self {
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
    fn index(&self, x: usize, y: usize, z: usize) -> (usize, u32) {
        let w = ((x >> 2) * self.bricks + (y >> 2)) * self.bricks + (z >> 2);
        (w, (((x & 3) << 4) | ((y & 3) << 2) | (z & 3)) as u32)
    }

    #[inline]
    fn cell(&self, p: DVec3) -> [usize; 3] {
        // Truncation of a non-negative value is its floor (and avoids a libm call).
        let q = (p - self.lo) * self.scale;
        let c = |x: f64| (fmax(x, 0.0) as usize).min(self.res - 1);
        [c(q.x), c(q.y), c(q.z)]
    }

    /// Is every cell overlapped by the box `[lo, hi]` unmarked? (Large boxes: `false`.)
    #[inline]
    fn is_empty_box(&self, lo: DVec3, hi: DVec3) -> bool {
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

/// What a segment touches nearest to its first end: everything the two segment queries
/// (`label_along`, `nearest_crossing`) need.
#[derive(Clone, Copy, Debug)]
struct Contacts {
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
fn plane_parameter(a: DVec3, b: DVec3, tr: [DVec3; 3]) -> f64 {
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
struct SegmentCache {
    keys: Vec<[u64; 6]>,
    values: Vec<Contacts>,
}

const SEGMENT_CACHE: usize = 256;

/// Key equality without a `memcmp` call (hot: every segment query).
#[inline(always)]
fn same_key(a: &[u64; 6], b: &[u64; 6]) -> bool {
    (a[0] ^ b[0]) | (a[1] ^ b[1]) | (a[2] ^ b[2]) | (a[3] ^ b[3]) | (a[4] ^ b[4]) | (a[5] ^ b[5]) == 0
}

/// A polyhedral (complex) domain. See the module documentation.
pub struct PolyhedralDomain {
    verts: Vec<DVec3>,
    tris: Vec<[u32; 3]>,
    /// (inside, outside) labels of each triangle's surface.
    sides: Vec<(Label, Label)>,
    patches: Vec<i32>,
    bvh: Bvh2,
    grid: OccupancyGrid,
    cache: std::cell::RefCell<SegmentCache>,
    bbox: Aabb,
    name: String,
    /// The defects found (empty unless accepted).
    pub defects: SurfaceDefects,
    /// Each subdomain's enclosed volume (closed surfaces only).
    volumes: Option<Vec<(Label, f64)>>,
}

/// Why a polyhedral domain could not be built.
#[derive(Clone, Debug, PartialEq)]
pub struct PolyhedralError {
    /// What is wrong and where.
    pub message: String,
    /// The defects found, when that is the reason.
    pub defects: Option<SurfaceDefects>,
}

impl std::fmt::Display for PolyhedralError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for PolyhedralError {}

impl PolyhedralDomain {
    /// The domain inside one closed surface (subdomain 1; patches from the input).
    ///
    /// # Errors
    /// A [`PolyhedralError`] describing the surface's defects (unless `accept_defects`), or
    /// an empty or non-finite input.
    pub fn new(mesh: TriangleMesh, accept_defects: bool, name: &str) -> Result<Self, PolyhedralError> {
        Self::complex(vec![Surface { mesh, inside: 1, outside: 0 }], accept_defects, name)
    }

    /// A polyhedral complex: several closed surfaces, each with the subdomains on its sides.
    ///
    /// # Errors
    /// As [`PolyhedralDomain::new`], for the first surface with defects.
    pub fn complex(surfaces: Vec<Surface>, accept_defects: bool, name: &str) -> Result<Self, PolyhedralError> {
        Self::complex_with_hint(surfaces, accept_defects, name, "--accept-defects")
    }

    /// As [`PolyhedralDomain::complex`], with `accept_hint` naming the option that accepts
    /// defects in the caller's terms (the CLI's `--accept-defects`, the JavaScript
    /// `acceptDefects: true`), for the defect error's "how to fix".
    ///
    /// # Errors
    /// As [`PolyhedralDomain::complex`].
    pub fn complex_with_hint(
        surfaces: Vec<Surface>,
        accept_defects: bool,
        name: &str,
        accept_hint: &str,
    ) -> Result<Self, PolyhedralError> {
        let mut verts = Vec::new();
        let mut tris = Vec::new();
        let mut sides = Vec::new();
        let mut patches = Vec::new();
        let mut surface_of: Vec<u32> = Vec::new();
        let mut all = SurfaceDefects::default();
        for (si, mut s) in surfaces.into_iter().enumerate() {
            if s.mesh.triangles.is_empty() {
                return Err(PolyhedralError {
                    message: format!("{name}: surface {} has no triangles", si + 1),
                    defects: None,
                });
            }
            if let Some(i) = s.mesh.vertices.iter().position(|p| !crate::geometry::is_valid_point(*p)) {
                return Err(PolyhedralError {
                    message: format!("{name}: vertex {i} is not finite or exceeds 1e30"),
                    defects: None,
                });
            }
            if s.inside == s.outside {
                return Err(PolyhedralError {
                    message: format!("{name}: surface {} has the same subdomain ({}) on both sides", si + 1, s.inside),
                    defects: None,
                });
            }
            let d = check_and_orient(&mut s.mesh);
            if d.is_blocking() && !accept_defects {
                return Err(PolyhedralError {
                    message: format!(
                        "{name}{}: {}. Repair the surface, or pass {accept_hint} to mesh it anyway",
                        if si > 0 { format!(" (surface {})", si + 1) } else { String::new() },
                        d.describe(&s.mesh.vertices)
                    ),
                    defects: Some(d),
                });
            }
            let base = verts.len() as u32;
            verts.extend_from_slice(&s.mesh.vertices);
            for (k, t) in s.mesh.triangles.iter().enumerate() {
                // A degenerate triangle (accepted) has no area and no plane: it bounds
                // nothing, and a segment in its line would "cross" it anywhere.
                if d.degenerate_triangles.binary_search(&(k as u32)).is_ok() {
                    continue;
                }
                tris.push([t[0] + base, t[1] + base, t[2] + base]);
                sides.push((s.inside, s.outside));
                surface_of.push(si as u32);
                patches.push(s.mesh.patches.get(k).copied().unwrap_or(0) + 1000 * si as i32 + 1);
            }
            all.boundary_edges.extend(d.boundary_edges);
            all.nonmanifold_edges.extend(d.nonmanifold_edges);
            all.degenerate_triangles.extend(d.degenerate_triangles);
            all.self_intersections.extend(d.self_intersections);
            all.reoriented += d.reoriented;
            all.inverted_components += d.inverted_components;
        }
        if tris.is_empty() {
            return Err(PolyhedralError {
                message: format!("{name}: every triangle is degenerate (zero area): nothing to mesh"),
                defects: Some(all),
            });
        }
        check_sides(&verts, &tris, &sides, &surface_of, name)?;
        // The volume of each subdomain (for the check of the result), when the surfaces are
        // closed: each triangle, oriented outward from its inside, adds to its inside and
        // takes from its outside.
        let volumes = if all.is_blocking() {
            None
        } else {
            let o = verts[tris[0][0] as usize];
            let mut by: std::collections::BTreeMap<Label, f64> = Default::default();
            for (t, &(i, out)) in tris.iter().zip(&sides) {
                let (a, b, c) = (verts[t[0] as usize] - o, verts[t[1] as usize] - o, verts[t[2] as usize] - o);
                let v = a.dot(b.cross(c)) / 6.0;
                *by.entry(i).or_insert(0.0) += v;
                *by.entry(out).or_insert(0.0) -= v;
            }
            by.remove(&0);
            Some(by.into_iter().collect::<Vec<_>>())
        };
        let mut lo = DVec3::splat(f64::INFINITY);
        let mut hi = DVec3::splat(f64::NEG_INFINITY);
        for p in &verts {
            lo = lo.min(*p);
            hi = hi.max(*p);
        }
        let diag = (hi - lo).length().max(f64::MIN_POSITIVE);
        let bbox = Aabb::new(lo, hi).inflated(0.05 * diag);
        let joined = TriangleMesh { vertices: verts.clone(), triangles: tris.clone(), patches: patches.clone() };
        let (bvh, _) = build_bvh(&joined, 1e-6 * diag);
        let corners: Vec<[DVec3; 3]> = tris.iter().map(|t| t.map(|i| verts[i as usize])).collect();
        let grid = OccupancyGrid::new(&bbox, &corners);
        Ok(PolyhedralDomain {
            verts,
            tris,
            sides,
            patches,
            bvh,
            grid,
            cache: Default::default(),
            bbox,
            name: name.to_string(),
            defects: all,
            volumes,
        })
    }

    /// Detects the sharp features of the surfaces (see [`super::features::detect`]; `angle`
    /// in degrees, CGAL's default is 60) and renumbers the patches so that patches separated
    /// by feature curves get distinct ids (1, 2, ...). Returns the feature graph, with the
    /// new patch ids around each curve.
    pub fn detect_features(&mut self, angle_deg: f64) -> super::features::FeatureGraph {
        let d = super::features::detect(&self.verts, &self.tris, &self.sides, angle_deg);
        self.patches = d.patches;
        d.graph
    }

    /// The triangles' patch ids (after [`PolyhedralDomain::detect_features`], the feature
    /// patches).
    pub fn patches(&self) -> &[i32] {
        &self.patches
    }

    #[inline]
    fn tri(&self, i: usize) -> [DVec3; 3] {
        let t = self.tris[i];
        [self.verts[t[0] as usize], self.verts[t[1] as usize], self.verts[t[2] as usize]]
    }

    /// What the segment `[a0, b0]` touches nearest to `a0` (see [`Contacts`]).
    fn contacts(&self, a0: DVec3, b0: DVec3, scratch: &mut Vec<u32>) -> Contacts {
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
    fn candidates_uncached(&self, a0: DVec3, b0: DVec3, out: &mut Vec<u32>) {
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
        out.sort_unstable();
        out.dedup();
    }

    /// Does the box of `points` (a batch of queries) meet no triangle? Points beyond the
    /// domain's box are clamped to it: no triangle is outside it.
    fn region_is_empty(&self, points: impl Iterator<Item = DVec3>) -> bool {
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
    fn label_along(&self, p: DVec3, q: DVec3, lq: Label, scratch: &mut Vec<u32>) -> Option<Label> {
        let c = self.contacts(p, q, scratch);
        self.label_from(&c, p, lq)
    }

    /// The label of `p`, the first end of a segment whose contacts are `c` and whose other
    /// end has label `lq`: as [`PolyhedralDomain::label_along`] says.
    fn label_from(&self, c: &Contacts, p: DVec3, lq: Label) -> Option<Label> {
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
    fn nearest_crossing(&self, a: DVec3, b: DVec3, scratch: &mut Vec<u32>) -> Option<(f64, u32, bool)> {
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
    fn facing_hit(&self, src: u32, p: DVec3, dir: DVec3, len: f64, scratch: &mut Vec<u32>) -> Option<f64> {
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
    fn cast_label(&self, p: DVec3) -> Label {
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
        votes.sort_unstable();
        // Majority (or the median of what we have).
        votes[votes.len() / 2]
    }

    /// Label of `p` from the nearest crossing along `[p, q]` (a ray of direction `dir` to
    /// beyond the domain's box, label 0 there); `None` when that crossing is degenerate
    /// (through an edge or vertex, or grazing).
    fn ray_label(&self, p: DVec3, q: DVec3, dir: DVec3) -> Option<Label> {
        let ray = Ray::new(to_f32(p, 0.0), Vec3A::new(dir.x as f32, dir.y as f32, dir.z as f32), 0.0, f32::INFINITY);
        let mut c = Contacts::NONE;
        self.bvh.ray_traverse_anyhit(ray, |_, prim| {
            let t = self.bvh.primitive_indices[prim];
            c.add(p, q, t, self.tri(t as usize));
        });
        self.label_from(&c, p, 0)
    }
}

impl Domain for PolyhedralDomain {
    fn bbox(&self) -> Aabb {
        self.bbox
    }

    fn label(&self, p: DVec3) -> Result<Label, DomainError> {
        Ok(self.cast_label(p))
    }

    fn label_batch(&self, points: &[DVec3], out: &mut [Label]) -> Result<(), DomainError> {
        for (p, o) in points.iter().zip(out.iter_mut()) {
            *o = self.cast_label(*p);
        }
        Ok(())
    }

    fn uses_label_hints(&self) -> bool {
        true
    }

    fn label_batch_near(&self, points: &[DVec3], known: &[(DVec3, Label)], out: &mut [Label]) -> Result<(), DomainError> {
        // One test for the whole batch (the new cells of one insertion): when no triangle is
        // near the region of all the points and hints, every segment from a point to its hint
        // touches nothing and the point has its hint's label (as `label_along` would say).
        if self.region_is_empty(points.iter().copied().chain(known.iter().map(|k| k.0))) {
            for ((p, (_, lq)), o) in points.iter().zip(known).zip(out.iter_mut()) {
                *o = if self.bbox.contains(*p) { *lq } else { 0 };
            }
            return Ok(());
        }
        let mut s = Vec::new();
        for ((p, (q, lq)), o) in points.iter().zip(known).zip(out.iter_mut()) {
            *o = if !self.bbox.contains(*p) {
                0
            } else {
                match self.label_along(*p, *q, *lq, &mut s) {
                    Some(l) => l,
                    None => self.cast_label(*p),
                }
            };
        }
        Ok(())
    }

    fn intersect_segment(&self, q: &SegmentQuery) -> Result<Option<SurfacePoint>, DomainError> {
        let mut s = Vec::new();
        let Some((t, tri, a_front)) = self.nearest_crossing(q.a, q.b, &mut s) else {
            return Ok(None);
        };
        let (inside, outside) = self.sides[tri as usize];
        // From the end nearer the plane, for precision when the other end is far.
        let p = self.tri(tri as usize);
        let n = (p[1] - p[0]).cross(p[2] - p[0]);
        let (da, db) = (n.dot(q.a - p[0]), n.dot(q.b - p[0]));
        let point = if da.abs() > db.abs() && da != db {
            q.b + (q.a - q.b) * fclamp(db / (db - da), 0.0, 1.0)
        } else {
            q.a + (q.b - q.a) * t
        };
        let sides = if a_front { (outside, inside) } else { (inside, outside) };
        Ok(Some(SurfacePoint { point, sides, patch: self.patches[tri as usize] }))
    }

    fn intersect_segments(&self, qs: &[SegmentQuery], out: &mut Vec<Option<SurfacePoint>>) -> Result<(), DomainError> {
        out.clear();
        // One test for the whole batch (the new facets of one insertion), as for labels.
        if self.region_is_empty(qs.iter().flat_map(|q| [q.a, q.b])) {
            out.resize(qs.len(), None);
            return Ok(());
        }
        for q in qs {
            out.push(self.intersect_segment(q)?);
        }
        Ok(())
    }

    /// A point inside each triangle (near its centroid, randomly moved by `seed` so that
    /// symmetric inputs do not give cospherical points), thinned to about `2.5 * size`
    /// apart, with at least 4 per connected component of the surface, spanning 3D.
    fn initial_points(&self, size: f64, seed: u64) -> Result<Vec<SurfacePoint>, DomainError> {
        let nt = self.tris.len();
        // The point of triangle `i`: barycentric coordinates in [0.25, 0.42], normalized.
        let centroid = |i: usize| {
            let p = self.tri(i);
            let mut r = crate::rng::Rng::new(seed ^ (i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15));
            let w = [0; 3].map(|_| r.range_f64(0.25, 0.42));
            (p[0] * w[0] + p[1] * w[1] + p[2] * w[2]) / (w[0] + w[1] + w[2])
        };
        // Components by shared vertices (union-find).
        let mut parent: Vec<usize> = (0..self.verts.len()).collect();
        fn root(p: &mut [usize], mut x: usize) -> usize {
            while p[x] != x {
                p[x] = p[p[x]];
                x = p[x];
            }
            x
        }
        for t in &self.tris {
            let a = root(&mut parent, t[0] as usize);
            for &k in &t[1..] {
                let b = root(&mut parent, k as usize);
                if a != b {
                    parent[a.max(b)] = a.min(b);
                }
            }
        }
        let mut comps: std::collections::BTreeMap<usize, Vec<usize>> = std::collections::BTreeMap::new();
        for i in 0..nt {
            let r = root(&mut parent, self.tris[i][0] as usize);
            comps.entry(r).or_default().push(i);
        }
        let dmin = 2.5 * size;
        let cell = dmin.max(f64::MIN_POSITIVE);
        let mut out = Vec::new();
        for (_, list) in comps {
            let mut grid: std::collections::HashMap<(i64, i64, i64), Vec<DVec3>> = std::collections::HashMap::new();
            let mut kept: Vec<(DVec3, usize)> = Vec::new();
            for &i in &list {
                let c = centroid(i);
                let g = ((c - self.bbox.min) / cell).floor();
                let (gx, gy, gz) = (g.x as i64, g.y as i64, g.z as i64);
                let mut near = false;
                'outer: for dx in -1..=1 {
                    for dy in -1..=1 {
                        for dz in -1..=1 {
                            if let Some(v) = grid.get(&(gx + dx, gy + dy, gz + dz)) {
                                if v.iter().any(|q| (*q - c).length() < dmin) {
                                    near = true;
                                    break 'outer;
                                }
                            }
                        }
                    }
                }
                if !near {
                    grid.entry((gx, gy, gz)).or_default().push(c);
                    kept.push((c, i));
                }
            }
            while kept.len() < 4 && kept.len() < list.len() {
                let far = list
                    .iter()
                    .map(|&i| {
                        let c = centroid(i);
                        (kept.iter().map(|k| (k.0 - c).length()).fold(f64::INFINITY, f64::min), c, i)
                    })
                    .filter(|x| x.0 > 0.0)
                    .max_by(|a, b| a.0.partial_cmp(&b.0).unwrap());
                match far {
                    Some((_, c, i)) => kept.push((c, i)),
                    None => break,
                }
            }
            // The kept points must span 3D (a symmetric surface such as a cube split along
            // its face diagonals has 4 far-apart centroids in one plane, whose triangulation
            // is flat): when the kept points are (nearly) collinear, then (nearly) coplanar,
            // compared with the component's other points, add the one farthest from their
            // line, then from their plane.
            for dim in [1usize, 2] {
                if kept.is_empty() {
                    break;
                }
                // The line through the first kept point and the kept point farthest from it;
                // the plane through that line and the kept point farthest from it.
                let p0 = kept[0].0;
                let p1 = kept.iter().map(|k| k.0).max_by(|a, b| (*a - p0).length().total_cmp(&(*b - p0).length())).unwrap();
                let u = p1 - p0;
                let from_line = |c: DVec3| if u == DVec3::ZERO { (c - p0).length() } else { u.cross(c - p0).length() / u.length() };
                let p2 = kept.iter().map(|k| k.0).max_by(|a, b| from_line(*a).total_cmp(&from_line(*b))).unwrap();
                let n = u.cross(p2 - p0);
                let dist = |c: DVec3| -> f64 {
                    if dim == 1 || n == DVec3::ZERO {
                        from_line(c)
                    } else {
                        (c - p0).dot(n).abs() / n.length()
                    }
                };
                let kept_spread = kept.iter().map(|k| dist(k.0)).fold(0.0, f64::max);
                let far = list.iter().map(|&i| (dist(centroid(i)), i)).max_by(|a, b| a.0.total_cmp(&b.0));
                if let Some((d, i)) = far {
                    if d > 0.0 && kept_spread < 0.25 * d && !kept.iter().any(|k| k.1 == i) {
                        kept.push((centroid(i), i));
                    }
                }
            }
            for (c, i) in kept {
                out.push(SurfacePoint { point: c, sides: self.sides[i], patch: self.patches[i] });
            }
        }
        Ok(out)
    }

    fn max_patch_id(&self) -> i32 {
        self.patches.iter().copied().max().unwrap_or(0).max(0)
    }

    fn bipolar(&self) -> bool {
        false
    }

    fn known_volumes(&self) -> Option<Vec<(Label, f64)>> {
        self.volumes.clone()
    }

    fn thickness(&self, cap: f64, max_samples: usize) -> Option<super::thickness::ThicknessField> {
        let tris: Vec<[DVec3; 3]> = (0..self.tris.len()).map(|i| self.tri(i)).collect();
        let mut scratch = Vec::new();
        Some(super::thickness::ThicknessField::sample(&tris, cap, max_samples, |src, p, d, len| {
            self.facing_hit(src, p, d, len, &mut scratch)
        }))
    }

    fn describe(&self) -> String {
        self.name.clone()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A cube [0,1]^3 as 12 outward triangles.
    fn cube() -> TriangleMesh {
        let v: Vec<DVec3> = (0..8).map(|i| DVec3::new((i & 1) as f64, ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64)).collect();
        let quads = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]];
        let mut t = Vec::new();
        for q in quads {
            t.push([q[0], q[1], q[2]]);
            t.push([q[0], q[2], q[3]]);
        }
        let n = t.len();
        TriangleMesh { vertices: v, triangles: t, patches: vec![0; n] }
    }

    #[test]
    fn cube_labels_and_crossings() {
        let d = PolyhedralDomain::new(cube(), false, "cube").unwrap();
        assert_eq!(d.defects.reoriented, 0);
        assert_eq!(d.defects.inverted_components, 0);
        assert_eq!(d.label(DVec3::splat(0.5)).unwrap(), 1);
        assert_eq!(d.label(DVec3::new(1.5, 0.5, 0.5)).unwrap(), 0);
        assert_eq!(d.label(DVec3::new(0.999, 0.001, 0.5)).unwrap(), 1);
        let q = SegmentQuery { a: DVec3::splat(0.5), b: DVec3::new(2.0, 0.5, 0.5), la: 1, lb: 0 };
        let s = d.intersect_segment(&q).unwrap().unwrap();
        assert!((s.point - DVec3::new(1.0, 0.5, 0.5)).length() < 1e-12);
        assert_eq!(s.sides, (1, 0));
        let r = SegmentQuery { a: DVec3::new(2.0, 0.3, 0.4), b: DVec3::new(0.6, 0.3, 0.4), la: 0, lb: 1 };
        assert_eq!(d.intersect_segment(&r).unwrap().unwrap().sides, (0, 1));
        let none = SegmentQuery { a: DVec3::splat(0.4), b: DVec3::splat(0.6), la: 1, lb: 1 };
        assert!(d.intersect_segment(&none).unwrap().is_none());
    }

    #[test]
    fn inside_out_and_inconsistent_orientation_are_fixed() {
        let mut m = cube();
        for t in &mut m.triangles {
            t.swap(1, 2);
        }
        let d = PolyhedralDomain::new(m, false, "inverted").unwrap();
        assert_eq!(d.defects.inverted_components, 1);
        assert_eq!(d.label(DVec3::splat(0.5)).unwrap(), 1);
        let mut m = cube();
        m.triangles[3].swap(1, 2);
        m.triangles[7].swap(0, 1);
        let d = PolyhedralDomain::new(m, false, "mixed").unwrap();
        assert_eq!(d.defects.reoriented, 2);
        assert_eq!(d.label(DVec3::splat(0.5)).unwrap(), 1);
    }

    #[test]
    fn defects_are_reported() {
        let mut open = cube();
        open.triangles.pop();
        open.patches.pop();
        let e = PolyhedralDomain::new(open, false, "open").err().unwrap();
        assert_eq!(e.defects.as_ref().unwrap().boundary_edges.len(), 3);
        assert!(e.message.contains("boundary edges"), "{}", e.message);
        let mut nm = cube();
        nm.triangles.push([0, 2, 3]);
        nm.patches.push(0);
        let e = PolyhedralDomain::new(nm, false, "non-manifold").err().unwrap();
        assert!(!e.defects.unwrap().nonmanifold_edges.is_empty());
        let mut two = cube();
        // A second cube shifted by (0.5, 0.5, 0.5): the surfaces cross.
        let base = two.vertices.len() as u32;
        let c2 = cube();
        two.vertices.extend(c2.vertices.iter().map(|p| *p + DVec3::splat(0.5)));
        two.triangles.extend(c2.triangles.iter().map(|t| [t[0] + base, t[1] + base, t[2] + base]));
        two.patches.extend(c2.patches);
        let e = PolyhedralDomain::new(two, false, "crossing").err().unwrap();
        assert!(!e.defects.unwrap().self_intersections.is_empty(), "{}", e.message);
        let mut deg = cube();
        deg.vertices.push(DVec3::new(0.5, 0.0, 0.0));
        deg.triangles.push([0, 8, 1]);
        deg.patches.push(0);
        let e = PolyhedralDomain::new(deg, false, "degenerate").err().unwrap();
        assert_eq!(e.defects.unwrap().degenerate_triangles, vec![12]);
    }

    #[test]
    fn hinted_labels_agree_with_ray_casting() {
        let d = PolyhedralDomain::new(cube(), false, "cube").unwrap();
        let mut r = crate::rng::Rng::new(4);
        let pts: Vec<DVec3> = (0..500).map(|_| DVec3::new(r.range_f64(-0.2, 1.2), r.range_f64(-0.2, 1.2), r.range_f64(-0.2, 1.2))).collect();
        let known: Vec<(DVec3, Label)> = pts
            .iter()
            .map(|p| {
                let q = *p + DVec3::new(r.range_f64(-0.3, 0.3), r.range_f64(-0.3, 0.3), r.range_f64(-0.3, 0.3));
                (q, d.label(q).unwrap())
            })
            .collect();
        let mut a = vec![0; pts.len()];
        let mut b = vec![0; pts.len()];
        d.label_batch(&pts, &mut a).unwrap();
        d.label_batch_near(&pts, &known, &mut b).unwrap();
        assert_eq!(a, b);
        let inside = |p: &DVec3| (0.0..1.0).contains(&p.x) && (0.0..1.0).contains(&p.y) && (0.0..1.0).contains(&p.z);
        for (p, l) in pts.iter().zip(&a) {
            assert_eq!(*l, inside(p) as Label, "{p:?}");
        }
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
