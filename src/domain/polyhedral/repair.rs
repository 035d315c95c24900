//! Input repair and checks of polyhedral surfaces: open and non-manifold edges, degenerate
//! triangles, self-intersections (with the exact triangle tests of [`super::exact`]),
//! orientation by propagation, signed volume and nesting parity, and the consistency of the
//! subdomains given on the surfaces' sides.

use crate::util::sort::CompactSort;
use super::*;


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
pub(super) fn ekey(a: u32, b: u32) -> (u32, u32) {
    if a < b {
        (a, b)
    } else {
        (b, a)
    }
}

/// Are three points exactly collinear?
pub(super) fn collinear3(a: DVec3, b: DVec3, c: DVec3) -> bool {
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
    edges.compact_sort();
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
pub(super) fn winding_number(verts: &[DVec3], tris: impl Iterator<Item = [u32; 3]>, p: DVec3) -> i64 {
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
pub(super) fn nesting_depths(mesh: &TriangleMesh, comp: &[u32], n: usize) -> Vec<usize> {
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
pub(super) fn check_sides(verts: &[DVec3], tris: &[[u32; 3]], sides: &[(Label, Label)], surface_of: &[u32], name: &str) -> Result<(), PolyhedralError> {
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
    keyed.compact_sort_by(|a, b| a.0.cmp(&b.0).then(a.2.cmp(&b.2)));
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
