//! An independent checker for meshes produced by delmesh (tests/mesh.rs).
//!
//! Written apart from the mesher on purpose: it reads only the flat buffers of
//! [`delmesh::mesh::Mesh`] and does its own vector math, so that a bug in delmesh's geometry
//! helpers (`delmesh::geometry::construct`, `Mesh::quality`) or in its mesh extraction cannot
//! hide itself. Every check returns `Err(message)` naming the first offending element.
//!
//! Also here: an independent Medit `.mesh` reader, an OFF reader and a small JSON parser (for
//! the CLI's `--stats` lines), so the tests need no extra dependency.
#![allow(dead_code)]
// `!(x <= bound)` on purpose throughout: a NaN must fail a check, not pass it.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use delmesh::mesh::Mesh;
use std::collections::{BTreeMap, BTreeSet, HashMap};

// ----- vector math (deliberately not delmesh's) ------------------------------------------

pub type V3 = [f64; 3];

pub fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
pub fn add(a: V3, b: V3) -> V3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
pub fn scale(a: V3, s: f64) -> V3 {
    [a[0] * s, a[1] * s, a[2] * s]
}
pub fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
pub fn cross(a: V3, b: V3) -> V3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
pub fn norm(a: V3) -> f64 {
    dot(a, a).sqrt()
}
/// `(b - a) . ((c - a) x (d - a))`: six times the signed volume of the tetrahedron.
pub fn orient(a: V3, b: V3, c: V3, d: V3) -> f64 {
    dot(sub(b, a), cross(sub(c, a), sub(d, a)))
}
/// Angle between `u` and `v`, degrees (atan2 form: accurate for small angles).
pub fn angle_deg(u: V3, v: V3) -> f64 {
    norm(cross(u, v)).atan2(dot(u, v)).to_degrees()
}

/// Smallest angle of a triangle, degrees.
pub fn tri_min_angle_deg(a: V3, b: V3, c: V3) -> f64 {
    let x = angle_deg(sub(b, a), sub(c, a));
    let y = angle_deg(sub(a, b), sub(c, b));
    let z = angle_deg(sub(a, c), sub(b, c));
    x.min(y).min(z)
}

/// Circumcenter of a triangle (in its plane); `None` when degenerate.
pub fn tri_circumcenter(a: V3, b: V3, c: V3) -> Option<V3> {
    let u = sub(b, a);
    let v = sub(c, a);
    let n = cross(u, v);
    let d = 2.0 * dot(n, n);
    if d == 0.0 {
        return None;
    }
    // a + (|u|^2 (v x n) + |v|^2 (n x u)) / (2 |n|^2)
    let x = add(scale(cross(v, n), dot(u, u)), scale(cross(n, u), dot(v, v)));
    Some(add(a, scale(x, 1.0 / d)))
}

/// Circumradius of a triangle: |ab| |bc| |ca| / (2 |ab x ac|); infinite when degenerate.
pub fn tri_circumradius(a: V3, b: V3, c: V3) -> f64 {
    let den = 2.0 * norm(cross(sub(b, a), sub(c, a)));
    norm(sub(b, a)) * norm(sub(c, b)) * norm(sub(a, c)) / den
}

/// Circumcenter of a tetrahedron; `None` when degenerate.
pub fn tet_circumcenter(a: V3, b: V3, c: V3, d: V3) -> Option<V3> {
    let u = sub(b, a);
    let v = sub(c, a);
    let w = sub(d, a);
    let det = 2.0 * dot(u, cross(v, w));
    if det == 0.0 {
        return None;
    }
    let x = add(
        add(scale(cross(v, w), dot(u, u)), scale(cross(w, u), dot(v, v))),
        scale(cross(u, v), dot(w, w)),
    );
    Some(add(a, scale(x, 1.0 / det)))
}

/// Shortest edge of a tetrahedron.
pub fn tet_min_edge(p: &[V3; 4]) -> f64 {
    let mut m = f64::INFINITY;
    for i in 0..4 {
        for j in i + 1..4 {
            m = m.min(norm(sub(p[i], p[j])));
        }
    }
    m
}

/// The six dihedral angles of a tetrahedron, degrees.
pub fn tet_dihedrals_deg(p: &[V3; 4]) -> [f64; 6] {
    let mut out = [0.0; 6];
    let mut k = 0;
    for i in 0..4 {
        for j in i + 1..4 {
            // Edge (i, j); the other two vertices are k0, k1.
            let o: Vec<usize> = (0..4).filter(|&x| x != i && x != j).collect();
            let e = sub(p[j], p[i]);
            let n0 = cross(e, sub(p[o[0]], p[i]));
            let n1 = cross(e, sub(p[o[1]], p[i]));
            // The angle between the two faces is the angle between their in-plane directions
            // perpendicular to e, i.e. between n0 and n1 (both built on the same side rule).
            out[k] = angle_deg(n0, n1);
            k += 1;
        }
    }
    out
}

// ----- mesh access -----------------------------------------------------------------------

pub fn vertex(m: &Mesh, i: u32) -> V3 {
    let i = i as usize * 3;
    [m.positions[i], m.positions[i + 1], m.positions[i + 2]]
}

pub fn tets(m: &Mesh) -> impl Iterator<Item = [u32; 4]> + '_ {
    m.tetrahedra.chunks_exact(4).map(|t| [t[0], t[1], t[2], t[3]])
}

pub fn tris(m: &Mesh) -> impl Iterator<Item = [u32; 3]> + '_ {
    m.triangles.chunks_exact(3).map(|t| [t[0], t[1], t[2]])
}

fn tet_points(m: &Mesh, t: [u32; 4]) -> [V3; 4] {
    t.map(|i| vertex(m, i))
}

fn tri_points(m: &Mesh, t: [u32; 3]) -> [V3; 3] {
    t.map(|i| vertex(m, i))
}

/// Side pair of triangle `k`.
pub fn sides(m: &Mesh, k: usize) -> (i32, i32) {
    (m.triangle_subdomains[2 * k], m.triangle_subdomains[2 * k + 1])
}

/// Triangles whose side pair is `pair` (either order is not accepted: the pair is as stored).
pub fn tris_with_sides(m: &Mesh, pair: (i32, i32)) -> Vec<[u32; 3]> {
    tris(m)
        .enumerate()
        .filter(|(k, _)| sides(m, *k) == pair)
        .map(|(_, t)| t)
        .collect()
}

/// The distinct side pairs of the triangles, with their counts.
pub fn side_pairs(m: &Mesh) -> BTreeMap<(i32, i32), usize> {
    let mut s = BTreeMap::new();
    for k in 0..m.triangle_labels.len() {
        *s.entry(sides(m, k)).or_insert(0) += 1;
    }
    s
}

// ----- checks ----------------------------------------------------------------------------

/// Strides and lengths agree, indices are in range, coordinates are finite, every vertex is
/// used by a tetrahedron or a triangle, no element repeats a vertex, vertex dimensions are
/// in 0..=3 and triangle sides differ.
pub fn check_buffers(m: &Mesh) -> Result<(), String> {
    if m.positions.len() % 3 != 0 {
        return Err(format!("positions length {} is not a multiple of 3", m.positions.len()));
    }
    let nv = m.positions.len() / 3;
    if m.vertex_dimensions.len() != nv {
        return Err(format!(
            "{} vertex dimensions for {nv} vertices",
            m.vertex_dimensions.len()
        ));
    }
    if m.tetrahedra.len() % 4 != 0 {
        return Err(format!(
            "tetrahedra length {} is not a multiple of 4",
            m.tetrahedra.len()
        ));
    }
    let nt = m.tetrahedra.len() / 4;
    if m.tetrahedron_labels.len() != nt {
        return Err(format!(
            "{} tetrahedron labels for {nt} tetrahedra",
            m.tetrahedron_labels.len()
        ));
    }
    if m.triangles.len() % 3 != 0 {
        return Err(format!("triangles length {} is not a multiple of 3", m.triangles.len()));
    }
    let nf = m.triangles.len() / 3;
    if m.triangle_subdomains.len() != 2 * nf {
        return Err(format!(
            "{} triangle subdomains for {nf} triangles (want 2 each)",
            m.triangle_subdomains.len()
        ));
    }
    if m.triangle_labels.len() != nf {
        return Err(format!(
            "{} triangle labels for {nf} triangles",
            m.triangle_labels.len()
        ));
    }
    for (i, x) in m.positions.iter().enumerate() {
        if !x.is_finite() {
            return Err(format!("coordinate {} of vertex {} is {x}", i % 3, i / 3));
        }
    }
    for (i, &d) in m.vertex_dimensions.iter().enumerate() {
        if d > 3 {
            return Err(format!("vertex {i} has dimension {d}"));
        }
    }
    let mut used = vec![false; nv];
    for (k, t) in tets(m).enumerate() {
        for (j, &x) in t.iter().enumerate() {
            if x as usize >= nv {
                return Err(format!("tetrahedron {k} vertex {j} = {x} out of range ({nv} vertices)"));
            }
            used[x as usize] = true;
        }
        let mut s = t;
        s.sort_unstable();
        if s.windows(2).any(|w| w[0] == w[1]) {
            return Err(format!("tetrahedron {k} repeats a vertex: {t:?}"));
        }
        if m.tetrahedron_labels[k] == 0 {
            return Err(format!("tetrahedron {k} has label 0 (outside)"));
        }
    }
    for (k, t) in tris(m).enumerate() {
        for (j, &x) in t.iter().enumerate() {
            if x as usize >= nv {
                return Err(format!("triangle {k} vertex {j} = {x} out of range ({nv} vertices)"));
            }
            used[x as usize] = true;
        }
        if t[0] == t[1] || t[1] == t[2] || t[0] == t[2] {
            return Err(format!("triangle {k} repeats a vertex: {t:?}"));
        }
        let (a, b) = sides(m, k);
        if a == b {
            return Err(format!("triangle {k} has the same subdomain {a} on both sides"));
        }
    }
    if let Some(i) = used.iter().position(|&u| !u) {
        return Err(format!("vertex {i} is used by no element ({nv} vertices)"));
    }
    Ok(())
}

/// Every tetrahedron has a positive signed volume. Returns the smallest `orient` value.
pub fn check_tet_orientation(m: &Mesh) -> Result<f64, String> {
    let mut min = f64::INFINITY;
    for (k, t) in tets(m).enumerate() {
        let p = tet_points(m, t);
        let o = orient(p[0], p[1], p[2], p[3]);
        if !(o > 0.0) {
            return Err(format!("tetrahedron {k} {t:?} has signed volume {o} (not positive)"));
        }
        min = min.min(o);
    }
    Ok(min)
}

/// Every triangle's smallest angle is at least `bound - 1e-6` degrees. Returns the smallest
/// angle found (infinite without triangles).
pub fn check_facet_angles(m: &Mesh, bound_deg: f64) -> Result<f64, String> {
    let mut min = f64::INFINITY;
    for (k, t) in tris(m).enumerate() {
        let p = tri_points(m, t);
        let a = tri_min_angle_deg(p[0], p[1], p[2]);
        if !(a >= bound_deg - 1e-6) {
            return Err(format!(
                "triangle {k} {t:?} (sides {:?}) has a {a} degree angle < {bound_deg}: {p:?}",
                sides(m, k)
            ));
        }
        min = min.min(a);
    }
    Ok(min)
}

/// Every tetrahedron's circumradius / shortest edge is at most `bound` (1e-6 relative).
/// Returns the largest ratio.
pub fn check_radius_edge(m: &Mesh, bound: f64) -> Result<f64, String> {
    let mut max: f64 = 0.0;
    for (k, t) in tets(m).enumerate() {
        let p = tet_points(m, t);
        let Some(c) = tet_circumcenter(p[0], p[1], p[2], p[3]) else {
            return Err(format!("tetrahedron {k} {t:?} is degenerate"));
        };
        let r = norm(sub(c, p[0]));
        let q = r / tet_min_edge(&p);
        if !(q <= bound * (1.0 + 1e-6)) {
            return Err(format!(
                "tetrahedron {k} {t:?} has radius-edge ratio {q} > {bound}: {p:?}"
            ));
        }
        max = max.max(q);
    }
    Ok(max)
}

/// Every tetrahedron's circumradius is at most `size` (1e-6 relative). Returns the largest.
pub fn check_cell_size(m: &Mesh, size: f64) -> Result<f64, String> {
    let mut max: f64 = 0.0;
    for (k, t) in tets(m).enumerate() {
        let p = tet_points(m, t);
        let Some(c) = tet_circumcenter(p[0], p[1], p[2], p[3]) else {
            return Err(format!("tetrahedron {k} {t:?} is degenerate"));
        };
        let r = norm(sub(c, p[0]));
        if !(r <= size * (1.0 + 1e-6)) {
            return Err(format!(
                "tetrahedron {k} {t:?} (label {}) has circumradius {r} > {size}",
                m.tetrahedron_labels[k]
            ));
        }
        max = max.max(r);
    }
    Ok(max)
}

/// Every triangle's circumradius is at most `size` (1e-6 relative): implied by facet_size,
/// since a surface Delaunay ball is at least as large as its triangle's circumcircle.
/// Returns the largest.
pub fn check_facet_size(m: &Mesh, size: f64) -> Result<f64, String> {
    let mut max: f64 = 0.0;
    for (k, t) in tris(m).enumerate() {
        let p = tri_points(m, t);
        let r = tri_circumradius(p[0], p[1], p[2]);
        if !(r <= size * (1.0 + 1e-6)) {
            return Err(format!(
                "triangle {k} {t:?} (sides {:?}) has circumradius {r} > {size}",
                sides(m, k)
            ));
        }
        max = max.max(r);
    }
    Ok(max)
}

/// The circumcenter of every triangle is within `bound` of the surface, measured by
/// `dist` (an exact distance to the analytic surface). The circumcenter is at most
/// facet_distance from the surface Delaunay ball center, which is on the surface (up to the
/// bisection error, to be included in `bound`). Returns the largest distance.
pub fn check_facet_distance(m: &Mesh, dist: impl Fn(V3) -> f64, bound: f64) -> Result<f64, String> {
    let mut max: f64 = 0.0;
    for (k, t) in tris(m).enumerate() {
        let p = tri_points(m, t);
        let Some(c) = tri_circumcenter(p[0], p[1], p[2]) else {
            return Err(format!("triangle {k} {t:?} is degenerate"));
        };
        let d = dist(c);
        if !(d <= bound) {
            return Err(format!(
                "triangle {k} {t:?}: circumcenter {c:?} is {d} from the surface (> {bound})"
            ));
        }
        max = max.max(d);
    }
    Ok(max)
}

/// Every vertex of every triangle is within `tol` of the surface (by `dist`). Returns the
/// largest distance.
pub fn check_vertices_on_surface(m: &Mesh, dist: impl Fn(V3) -> f64, tol: f64) -> Result<f64, String> {
    let mut max: f64 = 0.0;
    for (k, t) in tris(m).enumerate() {
        for &v in &t {
            let d = dist(vertex(m, v));
            if !(d <= tol) {
                return Err(format!(
                    "vertex {v} (dimension {}) of triangle {k} is {d} from the surface (> {tol})",
                    m.vertex_dimensions[v as usize]
                ));
            }
            max = max.max(d);
        }
    }
    Ok(max)
}

/// Topology of a triangle set.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Topology {
    pub vertices: usize,
    pub edges: usize,
    pub faces: usize,
    /// V - E + F.
    pub euler: i64,
    /// Connected components (through shared edges).
    pub components: usize,
}

/// The triangles form a closed, consistently oriented 2-manifold: no triangle repeats, every
/// edge is used by exactly two triangles that traverse it in opposite directions, and the
/// triangles around every vertex form a single cycle (no pinched vertex). Returns V, E, F,
/// the Euler characteristic and the number of components.
pub fn check_closed_manifold(t: &[[u32; 3]]) -> Result<Topology, String> {
    if t.is_empty() {
        return Err("no triangles".into());
    }
    // Repeated triangles (in any orientation).
    let mut seen: HashMap<[u32; 3], usize> = HashMap::new();
    for (k, f) in t.iter().enumerate() {
        let mut s = *f;
        s.sort_unstable();
        if let Some(j) = seen.insert(s, k) {
            return Err(format!("triangles {j} and {k} have the same vertices {s:?}"));
        }
    }
    // Directed edges.
    let mut directed: HashMap<(u32, u32), usize> = HashMap::new();
    for (k, f) in t.iter().enumerate() {
        for i in 0..3 {
            let e = (f[i], f[(i + 1) % 3]);
            if let Some(j) = directed.insert(e, k) {
                return Err(format!(
                    "edge {e:?} is traversed in the same direction by triangles {j} {:?} and {k} {f:?} \
                     (inconsistent orientation or non-manifold edge)",
                    t[j]
                ));
            }
        }
    }
    for (&(a, b), &k) in &directed {
        if !directed.contains_key(&(b, a)) {
            return Err(format!(
                "edge ({a}, {b}) of triangle {k} {:?} has no opposite half-edge (boundary or non-manifold)",
                t[k]
            ));
        }
    }
    let edges = directed.len() / 2;
    // Vertex umbrellas: at vertex v, each triangle (v, x, y) maps x -> y; a closed disk is
    // one cycle through all of v's triangles.
    let mut around: HashMap<u32, Vec<(u32, u32)>> = HashMap::new();
    for f in t {
        for i in 0..3 {
            around.entry(f[i]).or_default().push((f[(i + 1) % 3], f[(i + 2) % 3]));
        }
    }
    for (&v, fan) in &around {
        let next: HashMap<u32, u32> = fan.iter().copied().collect();
        let start = fan[0].0;
        let mut x = start;
        let mut steps = 0;
        loop {
            x = match next.get(&x) {
                Some(&y) => y,
                None => return Err(format!("vertex {v}: its triangles do not close up")),
            };
            steps += 1;
            if x == start || steps > fan.len() {
                break;
            }
        }
        if steps != fan.len() {
            return Err(format!(
                "vertex {v} is not manifold: a cycle of {steps} of its {} triangles (pinched vertex)",
                fan.len()
            ));
        }
    }
    // Components by union-find over triangles sharing an edge.
    let mut parent: Vec<usize> = (0..t.len()).collect();
    fn root(p: &mut [usize], mut x: usize) -> usize {
        while p[x] != x {
            p[x] = p[p[x]];
            x = p[x];
        }
        x
    }
    for (&(a, b), &k) in &directed {
        let j = directed[&(b, a)];
        let (rk, rj) = (root(&mut parent, k), root(&mut parent, j));
        parent[rk] = rj;
    }
    let components = (0..t.len()).filter(|&k| root(&mut parent, k) == k).count();
    let vertices = around.len();
    let faces = t.len();
    Ok(Topology {
        vertices,
        edges,
        faces,
        euler: vertices as i64 - edges as i64 + faces as i64,
        components,
    })
}

/// Signed volume enclosed by triangles: sum of `a . (b x c) / 6`.
pub fn enclosed_volume(m: &Mesh, t: &[[u32; 3]]) -> f64 {
    t.iter()
        .map(|f| {
            let p = tri_points(m, *f);
            dot(p[0], cross(p[1], p[2])) / 6.0
        })
        .sum()
}

/// Volume of the tetrahedra per subdomain label (from the tetrahedra alone).
pub fn volumes(m: &Mesh) -> BTreeMap<i32, f64> {
    let mut v = BTreeMap::new();
    for (k, t) in tets(m).enumerate() {
        let p = tet_points(m, t);
        *v.entry(m.tetrahedron_labels[k]).or_insert(0.0) += orient(p[0], p[1], p[2], p[3]) / 6.0;
    }
    v
}

/// The outer boundary (triangles with second side 0) has outward normals: the volume it
/// encloses is positive and, with tetrahedra, equals their total volume (1e-9 relative).
/// Also, for every subdomain L, the triangles with L on their first side minus those with L
/// on their second enclose exactly the volume of L's tetrahedra. Returns the enclosed volume.
pub fn check_outer_orientation(m: &Mesh) -> Result<f64, String> {
    let outer: Vec<[u32; 3]> = tris(m)
        .enumerate()
        .filter(|(k, _)| sides(m, *k).1 == 0)
        .map(|(_, t)| t)
        .collect();
    if outer.is_empty() {
        return Err("no outer boundary triangles (second side 0)".into());
    }
    let enclosed = enclosed_volume(m, &outer);
    if !(enclosed > 0.0) {
        return Err(format!(
            "the outer boundary encloses a non-positive volume {enclosed}: normals point inward"
        ));
    }
    if m.num_tetrahedra() > 0 {
        let vols = volumes(m);
        let total: f64 = vols.values().sum();
        if !((enclosed - total).abs() <= 1e-9 * total.abs()) {
            return Err(format!(
                "the outer boundary encloses {enclosed} but the tetrahedra have volume {total}"
            ));
        }
        for (&l, &vl) in &vols {
            let mut e = 0.0;
            for (k, t) in tris(m).enumerate() {
                let (a, b) = sides(m, k);
                let p = tri_points(m, t);
                let x = dot(p[0], cross(p[1], p[2])) / 6.0;
                if a == l {
                    e += x;
                } else if b == l {
                    e -= x;
                }
            }
            if !((e - vl).abs() <= 1e-9 * total.abs()) {
                return Err(format!(
                    "the boundary of subdomain {l} encloses {e} but its tetrahedra have volume {vl}"
                ));
            }
        }
    }
    Ok(enclosed)
}

/// The triangles are exactly the faces between tetrahedra of different labels (the outside,
/// label 0, included), each once; a triangle's side pair is (label of the tetrahedron its
/// normal points out of, label on the other side), `(inside, 0)` on the outer boundary and
/// `(smaller, larger)` on interfaces. The tetrahedra themselves form a conforming complex:
/// no face is shared by more than two of them, and a shared face is traversed oppositely.
pub fn check_faces_match_tets(m: &Mesh) -> Result<(), String> {
    // Outward faces of a positively oriented tetrahedron (a, b, c, d): derived from the sign
    // of orient under vertex permutations (an odd permutation flips it).
    const FACES: [[usize; 3]; 4] = [[1, 2, 3], [0, 3, 2], [0, 1, 3], [0, 2, 1]];
    fn canon(f: [u32; 3]) -> [u32; 3] {
        // Rotate so that the smallest vertex comes first (keeps the orientation).
        let i = (0..3).min_by_key(|&i| f[i]).unwrap();
        [f[i], f[(i + 1) % 3], f[(i + 2) % 3]]
    }
    fn sorted(mut f: [u32; 3]) -> [u32; 3] {
        f.sort_unstable();
        f
    }
    // sorted face -> list of (tet index, outward oriented face)
    let mut faces: HashMap<[u32; 3], Vec<(usize, [u32; 3])>> = HashMap::new();
    for (k, t) in tets(m).enumerate() {
        for f in FACES {
            let o = canon(f.map(|i| t[i]));
            faces.entry(sorted(o)).or_default().push((k, o));
        }
    }
    // Expected boundary faces: key -> (first side, second side, oriented out of first).
    let mut expected: BTreeMap<[u32; 3], (i32, i32, [u32; 3])> = BTreeMap::new();
    for (key, v) in &faces {
        match v.as_slice() {
            [(k, o)] => {
                expected.insert(*key, (m.tetrahedron_labels[*k], 0, *o));
            }
            [(k0, o0), (k1, o1)] => {
                let rev = canon([o1[0], o1[2], o1[1]]);
                if *o0 != rev {
                    return Err(format!(
                        "tetrahedra {k0} and {k1} share face {key:?} with the same orientation (overlap)"
                    ));
                }
                let (l0, l1) = (m.tetrahedron_labels[*k0], m.tetrahedron_labels[*k1]);
                if l0 != l1 {
                    let (first, second, o) = if l0 < l1 { (l0, l1, *o0) } else { (l1, l0, *o1) };
                    expected.insert(*key, (first, second, o));
                }
            }
            _ => {
                return Err(format!("face {key:?} is shared by {} tetrahedra", v.len()));
            }
        }
    }
    let mut got: BTreeSet<[u32; 3]> = BTreeSet::new();
    for (k, t) in tris(m).enumerate() {
        let key = sorted(t);
        if !got.insert(key) {
            return Err(format!("triangle {k} {t:?} appears twice"));
        }
        let Some(&(first, second, o)) = expected.get(&key) else {
            return Err(format!(
                "triangle {k} {t:?} (sides {:?}) is not a face between tetrahedra of different labels",
                sides(m, k)
            ));
        };
        if sides(m, k) != (first, second) {
            return Err(format!(
                "triangle {k} {t:?} has sides {:?}, but the tetrahedra on its sides say ({first}, {second})",
                sides(m, k)
            ));
        }
        if canon(t) != o {
            return Err(format!(
                "triangle {k} {t:?} (sides {:?}): its normal points into subdomain {first}, not out of it",
                sides(m, k)
            ));
        }
    }
    if got.len() != expected.len() {
        let missing = expected.keys().find(|k| !got.contains(*k)).unwrap();
        return Err(format!(
            "{} faces separate different labels but there are {} triangles; e.g. face {missing:?} ({:?}) is missing",
            expected.len(),
            got.len(),
            expected[missing]
        ));
    }
    Ok(())
}

/// Smallest and largest dihedral angle of the tetrahedra, degrees (NaN without tetrahedra).
pub fn dihedral_range(m: &Mesh) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for t in tets(m) {
        for d in tet_dihedrals_deg(&tet_points(m, t)) {
            lo = lo.min(d);
            hi = hi.max(d);
        }
    }
    if lo.is_finite() {
        (lo, hi)
    } else {
        (f64::NAN, f64::NAN)
    }
}

/// Smallest triangle angle, degrees (NaN without triangles).
pub fn min_facet_angle(m: &Mesh) -> f64 {
    let a = tris(m).map(|t| {
        let p = tri_points(m, t);
        tri_min_angle_deg(p[0], p[1], p[2])
    });
    let x = a.fold(f64::INFINITY, f64::min);
    if x.is_finite() {
        x
    } else {
        f64::NAN
    }
}

/// The structural checks that hold for any mesh, partial or not: buffers, orientation,
/// faces against tetrahedra and, with an outer boundary, its orientation and volumes.
pub fn check_structure(m: &Mesh) -> Result<(), String> {
    check_buffers(m)?;
    check_tet_orientation(m)?;
    if m.num_tetrahedra() > 0 {
        check_faces_match_tets(m)?;
    }
    if m.num_triangles() > 0 {
        check_outer_orientation(m)?;
    }
    Ok(())
}

/// Criteria bounds for [`check_criteria`]; `None` = not checked.
#[derive(Clone, Copy, Debug, Default)]
pub struct Bounds {
    pub facet_angle: Option<f64>,
    pub facet_size: Option<f64>,
    pub cell_radius_edge_ratio: Option<f64>,
    pub cell_size: Option<f64>,
}

/// All criteria checks at once.
pub fn check_criteria(m: &Mesh, b: &Bounds) -> Result<(), String> {
    if let Some(a) = b.facet_angle {
        check_facet_angles(m, a)?;
    }
    if let Some(s) = b.facet_size {
        check_facet_size(m, s)?;
    }
    if let Some(r) = b.cell_radius_edge_ratio {
        check_radius_edge(m, r)?;
    }
    if let Some(s) = b.cell_size {
        check_cell_size(m, s)?;
    }
    Ok(())
}

/// Bit-for-bit comparison of two meshes; `Err` names the first differing buffer.
pub fn identical(a: &Mesh, b: &Mesh) -> Result<(), String> {
    fn cmp<T: PartialEq + std::fmt::Debug>(name: &str, x: &[T], y: &[T]) -> Result<(), String> {
        if x.len() != y.len() {
            return Err(format!("{name}: lengths {} and {}", x.len(), y.len()));
        }
        if let Some(i) = (0..x.len()).find(|&i| x[i] != y[i]) {
            return Err(format!("{name}[{i}]: {:?} vs {:?}", x[i], y[i]));
        }
        Ok(())
    }
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<u64>>();
    cmp("positions (bits)", &bits(&a.positions), &bits(&b.positions))?;
    cmp("vertex_dimensions", &a.vertex_dimensions, &b.vertex_dimensions)?;
    cmp("tetrahedra", &a.tetrahedra, &b.tetrahedra)?;
    cmp("tetrahedron_labels", &a.tetrahedron_labels, &b.tetrahedron_labels)?;
    cmp("triangles", &a.triangles, &b.triangles)?;
    cmp("triangle_subdomains", &a.triangle_subdomains, &b.triangle_subdomains)?;
    cmp("triangle_labels", &a.triangle_labels, &b.triangle_labels)?;
    Ok(())
}

// ----- independent readers ---------------------------------------------------------------

/// A Medit `.mesh` file as read by [`read_medit`] (0-based indices).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Medit {
    pub positions: Vec<f64>,
    pub vertex_refs: Vec<i64>,
    pub triangles: Vec<u32>,
    pub triangle_refs: Vec<i64>,
    pub tetrahedra: Vec<u32>,
    pub tetrahedron_refs: Vec<i64>,
    /// Feature edges (written with protected features, face borders).
    pub edges: Vec<u32>,
    pub edge_refs: Vec<i64>,
    /// Corner vertices (0-based).
    pub corners: Vec<u32>,
}

/// Reads an ASCII Medit `.mesh` file: `MeshVersionFormatted`, `Dimension 3`, then
/// `Vertices`, `Edges`, `Triangles`, `Tetrahedra` sections (count, then rows with a reference last),
/// until `End`. Unknown sections are errors (this reader is strict on purpose).
pub fn read_medit(text: &str) -> Result<Medit, String> {
    let mut tok = text.split_whitespace().peekable();
    let mut out = Medit::default();
    let mut next = |what: &str| {
        tok.next()
            .ok_or_else(|| format!("unexpected end of file reading {what}"))
    };
    let num = |s: &str, what: &str| s.parse::<f64>().map_err(|_| format!("{what}: '{s}' is not a number"));
    let int = |s: &str, what: &str| s.parse::<i64>().map_err(|_| format!("{what}: '{s}' is not an integer"));
    let mut version = false;
    let mut dim = false;
    loop {
        let kw = next("a keyword")?;
        match kw {
            "MeshVersionFormatted" => {
                let v = int(next("the version")?, "version")?;
                if v != 1 && v != 2 {
                    return Err(format!("version {v}"));
                }
                version = true;
            }
            "Dimension" => {
                let d = int(next("the dimension")?, "dimension")?;
                if d != 3 {
                    return Err(format!("dimension {d}"));
                }
                dim = true;
            }
            "Vertices" | "Edges" | "Triangles" | "Tetrahedra" => {
                if !(version && dim) {
                    return Err(format!("{kw} before the header"));
                }
                let n = int(next("a count")?, "count")?;
                if n < 0 {
                    return Err(format!("{kw}: negative count {n}"));
                }
                for _ in 0..n {
                    match kw {
                        "Vertices" => {
                            for _ in 0..3 {
                                out.positions.push(num(next("a coordinate")?, "coordinate")?);
                            }
                            out.vertex_refs.push(int(next("a reference")?, "vertex reference")?);
                        }
                        "Edges" => {
                            for _ in 0..2 {
                                let i = int(next("an index")?, "edge index")?;
                                out.edges.push((i - 1) as u32);
                            }
                            out.edge_refs.push(int(next("a reference")?, "edge reference")?);
                        }
                        "Triangles" => {
                            for _ in 0..3 {
                                let i = int(next("an index")?, "triangle index")?;
                                out.triangles.push((i - 1) as u32);
                            }
                            out.triangle_refs.push(int(next("a reference")?, "triangle reference")?);
                        }
                        _ => {
                            for _ in 0..4 {
                                let i = int(next("an index")?, "tetrahedron index")?;
                                out.tetrahedra.push((i - 1) as u32);
                            }
                            out.tetrahedron_refs
                                .push(int(next("a reference")?, "tetrahedron reference")?);
                        }
                    }
                }
            }
            "Corners" => {
                let n = int(next("a count")?, "count")?;
                for _ in 0..n.max(0) {
                    out.corners.push((int(next("an index")?, "corner index")? - 1) as u32);
                }
            }
            "End" => break,
            other => return Err(format!("unknown keyword '{other}'")),
        }
    }
    if tok.next().is_some() {
        return Err("text after End".into());
    }
    let nv = (out.positions.len() / 3) as u32;
    for &i in out.triangles.iter().chain(&out.tetrahedra).chain(&out.edges).chain(&out.corners) {
        if i >= nv {
            return Err(format!("index {} out of range (1..={nv})", i as i64 + 1));
        }
    }
    Ok(out)
}

/// An OFF file of triangles: positions and 0-based triangles.
pub fn read_off(text: &str) -> Result<(Vec<f64>, Vec<[u32; 3]>), String> {
    let mut lines = text
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.starts_with('#'));
    if lines.next() != Some("OFF") {
        return Err("the first line is not 'OFF'".into());
    }
    let counts: Vec<usize> = lines
        .next()
        .ok_or("no counts line")?
        .split_whitespace()
        .map(|s| s.parse::<usize>().map_err(|_| format!("bad count '{s}'")))
        .collect::<Result<_, _>>()?;
    if counts.len() != 3 {
        return Err(format!("counts line has {} numbers", counts.len()));
    }
    let (nv, nf) = (counts[0], counts[1]);
    let mut pos = Vec::with_capacity(3 * nv);
    for i in 0..nv {
        let l = lines.next().ok_or(format!("missing vertex {i}"))?;
        let v: Vec<f64> = l
            .split_whitespace()
            .map(|s| s.parse::<f64>().map_err(|_| format!("vertex {i}: bad number '{s}'")))
            .collect::<Result<_, _>>()?;
        if v.len() != 3 {
            return Err(format!("vertex {i} has {} coordinates", v.len()));
        }
        pos.extend(v);
    }
    let mut faces = Vec::with_capacity(nf);
    for i in 0..nf {
        let l = lines.next().ok_or(format!("missing face {i}"))?;
        let v: Vec<u32> = l
            .split_whitespace()
            .map(|s| s.parse::<u32>().map_err(|_| format!("face {i}: bad index '{s}'")))
            .collect::<Result<_, _>>()?;
        if v.len() != 4 || v[0] != 3 {
            return Err(format!("face {i} is not a triangle: '{l}'"));
        }
        if v[1..].iter().any(|&x| x as usize >= nv) {
            return Err(format!("face {i} has an index out of range: '{l}'"));
        }
        faces.push([v[1], v[2], v[3]]);
    }
    if lines.next().is_some() {
        return Err("extra lines after the faces".into());
    }
    Ok((pos, faces))
}

// ----- a small JSON parser ---------------------------------------------------------------

/// A JSON value.
#[derive(Clone, Debug, PartialEq)]
pub enum Json {
    Null,
    Bool(bool),
    Num(f64),
    Str(String),
    Arr(Vec<Json>),
    /// Keys in document order.
    Obj(Vec<(String, Json)>),
}

impl Json {
    /// Parses one JSON document (whole input, surrounding whitespace allowed).
    pub fn parse(s: &str) -> Result<Json, String> {
        let b = s.as_bytes();
        let mut i = 0;
        let v = parse_value(b, &mut i)?;
        skip_ws(b, &mut i);
        if i != b.len() {
            return Err(format!("trailing characters at byte {i}"));
        }
        Ok(v)
    }

    /// The member `key` of an object.
    pub fn get(&self, key: &str) -> Option<&Json> {
        match self {
            Json::Obj(m) => m.iter().find(|(k, _)| k == key).map(|(_, v)| v),
            _ => None,
        }
    }

    /// The keys of an object, in order.
    pub fn keys(&self) -> Vec<&str> {
        match self {
            Json::Obj(m) => m.iter().map(|(k, _)| k.as_str()).collect(),
            _ => Vec::new(),
        }
    }

    pub fn num(&self) -> Option<f64> {
        match self {
            Json::Num(x) => Some(*x),
            _ => None,
        }
    }

    /// Member `key` as a number; panics with a message naming the key otherwise.
    pub fn n(&self, key: &str) -> f64 {
        match self.get(key) {
            Some(Json::Num(x)) => *x,
            other => panic!("JSON member '{key}' is not a number: {other:?} in {self:?}"),
        }
    }
}

fn skip_ws(b: &[u8], i: &mut usize) {
    while *i < b.len() && b[*i].is_ascii_whitespace() {
        *i += 1;
    }
}

fn parse_value(b: &[u8], i: &mut usize) -> Result<Json, String> {
    skip_ws(b, i);
    let Some(&c) = b.get(*i) else {
        return Err("unexpected end of JSON".into());
    };
    match c {
        b'{' => {
            *i += 1;
            let mut m = Vec::new();
            skip_ws(b, i);
            if b.get(*i) == Some(&b'}') {
                *i += 1;
                return Ok(Json::Obj(m));
            }
            loop {
                skip_ws(b, i);
                let Json::Str(k) = parse_value(b, i)? else {
                    return Err(format!("object key is not a string at byte {i}"));
                };
                skip_ws(b, i);
                if b.get(*i) != Some(&b':') {
                    return Err(format!("expected ':' at byte {i}"));
                }
                *i += 1;
                let v = parse_value(b, i)?;
                if m.iter().any(|(x, _): &(String, Json)| *x == k) {
                    return Err(format!("duplicate key '{k}'"));
                }
                m.push((k, v));
                skip_ws(b, i);
                match b.get(*i) {
                    Some(b',') => *i += 1,
                    Some(b'}') => {
                        *i += 1;
                        return Ok(Json::Obj(m));
                    }
                    _ => return Err(format!("expected ',' or '}}' at byte {i}")),
                }
            }
        }
        b'[' => {
            *i += 1;
            let mut a = Vec::new();
            skip_ws(b, i);
            if b.get(*i) == Some(&b']') {
                *i += 1;
                return Ok(Json::Arr(a));
            }
            loop {
                a.push(parse_value(b, i)?);
                skip_ws(b, i);
                match b.get(*i) {
                    Some(b',') => *i += 1,
                    Some(b']') => {
                        *i += 1;
                        return Ok(Json::Arr(a));
                    }
                    _ => return Err(format!("expected ',' or ']' at byte {i}")),
                }
            }
        }
        b'"' => {
            *i += 1;
            let mut s = String::new();
            loop {
                let Some(&c) = b.get(*i) else {
                    return Err("unterminated string".into());
                };
                *i += 1;
                match c {
                    b'"' => return Ok(Json::Str(s)),
                    b'\\' => {
                        let Some(&e) = b.get(*i) else {
                            return Err("unterminated escape".into());
                        };
                        *i += 1;
                        match e {
                            b'"' => s.push('"'),
                            b'\\' => s.push('\\'),
                            b'/' => s.push('/'),
                            b'n' => s.push('\n'),
                            b't' => s.push('\t'),
                            b'r' => s.push('\r'),
                            b'b' => s.push('\u{8}'),
                            b'f' => s.push('\u{c}'),
                            b'u' => {
                                let h = b.get(*i..*i + 4).ok_or("short \\u escape")?;
                                let h = std::str::from_utf8(h).map_err(|e| e.to_string())?;
                                let x = u32::from_str_radix(h, 16).map_err(|e| e.to_string())?;
                                s.push(char::from_u32(x).unwrap_or('\u{fffd}'));
                                *i += 4;
                            }
                            _ => return Err(format!("bad escape '\\{}'", e as char)),
                        }
                    }
                    c if c < 0x20 => return Err("control character in string".into()),
                    _ => {
                        // Copy the whole UTF-8 sequence.
                        let start = *i - 1;
                        let mut end = *i;
                        while end < b.len() && (b[end] & 0xC0) == 0x80 {
                            end += 1;
                        }
                        s.push_str(std::str::from_utf8(&b[start..end]).map_err(|e| e.to_string())?);
                        *i = end;
                    }
                }
            }
        }
        b't' if b[*i..].starts_with(b"true") => {
            *i += 4;
            Ok(Json::Bool(true))
        }
        b'f' if b[*i..].starts_with(b"false") => {
            *i += 5;
            Ok(Json::Bool(false))
        }
        b'n' if b[*i..].starts_with(b"null") => {
            *i += 4;
            Ok(Json::Null)
        }
        b'-' | b'0'..=b'9' => {
            let start = *i;
            while *i < b.len() && matches!(b[*i], b'-' | b'+' | b'.' | b'e' | b'E' | b'0'..=b'9') {
                *i += 1;
            }
            let t = std::str::from_utf8(&b[start..*i]).unwrap();
            // JSON forbids leading zeros, a leading '+', a bare '.', ...: check the grammar.
            let ok = {
                let r = t.strip_prefix('-').unwrap_or(t);
                let (int, rest) = r.split_at(r.find(['.', 'e', 'E']).unwrap_or(r.len()));
                !int.is_empty()
                    && int.bytes().all(|c| c.is_ascii_digit())
                    && !(int.len() > 1 && int.starts_with('0'))
                    && (rest.is_empty()
                        || rest.starts_with('.') && rest.len() > 1 && rest.as_bytes()[1].is_ascii_digit()
                        || rest.starts_with(['e', 'E']))
            };
            if !ok {
                return Err(format!("bad number '{t}'"));
            }
            t.parse::<f64>().map(Json::Num).map_err(|_| format!("bad number '{t}'"))
        }
        _ => Err(format!("unexpected character '{}' at byte {i}", c as char)),
    }
}

// ----- self-tests of the checker ---------------------------------------------------------

/// A unit cube split into 6 positively oriented tetrahedra (label 1) with its 12 boundary
/// triangles, oriented outward: a mesh the checker must accept, and a base to break.
pub fn cube_mesh() -> Mesh {
    let mut m = Mesh::default();
    for i in 0..8u32 {
        m.positions
            .extend_from_slice(&[(i & 1) as f64, ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64]);
        m.vertex_dimensions.push(2);
    }
    // Kuhn triangulation along the diagonal 0-7.
    for path in [[1u32, 3], [1, 5], [2, 3], [2, 6], [4, 5], [4, 6]] {
        let mut t = [0, path[0], path[1], 7];
        let p = t.map(|i| vertex(&m, i));
        if orient(p[0], p[1], p[2], p[3]) < 0.0 {
            t.swap(1, 2);
        }
        m.tetrahedra.extend_from_slice(&t);
        m.tetrahedron_labels.push(1);
    }
    // Boundary: faces of the tets that lie on the cube's faces, taken outward.
    const FACES: [[usize; 3]; 4] = [[1, 2, 3], [0, 3, 2], [0, 1, 3], [0, 2, 1]];
    let ts: Vec<[u32; 4]> = tets(&m).collect();
    for t in ts {
        for f in FACES {
            let tri = f.map(|i| t[i]);
            let p = tri.map(|i| vertex(&m, i));
            let on_face = (0..3).any(|k| p[0][k] == p[1][k] && p[1][k] == p[2][k]);
            if on_face {
                m.triangles.extend_from_slice(&tri);
                m.triangle_subdomains.extend_from_slice(&[1, 0]);
                m.triangle_labels.push(1);
            }
        }
    }
    m
}

/// Runs the checker on [`cube_mesh`] and on broken copies; panics if it accepts a broken one
/// or rejects the good one.
pub fn self_test() {
    let good = cube_mesh();
    check_structure(&good).unwrap();
    assert_eq!(good.num_triangles(), 12);
    let topo = check_closed_manifold(&tris(&good).collect::<Vec<_>>()).unwrap();
    assert_eq!(
        (topo.vertices, topo.edges, topo.faces, topo.euler, topo.components),
        (8, 18, 12, 2, 1)
    );
    assert!((volumes(&good)[&1] - 1.0).abs() < 1e-15);
    assert!((check_outer_orientation(&good).unwrap() - 1.0).abs() < 1e-15);
    // The cube's Kuhn tets have 45-degree facet angles and radius-edge ratio sqrt(3)/2.
    assert!((check_facet_angles(&good, 45.0).unwrap() - 45.0).abs() < 1e-9);
    assert!(check_facet_angles(&good, 46.0).is_err());
    assert!((check_radius_edge(&good, 0.9).unwrap() - 3f64.sqrt() / 2.0).abs() < 1e-12);
    assert!(check_radius_edge(&good, 0.8).is_err());
    assert!(check_cell_size(&good, 0.866).is_err() && check_cell_size(&good, 0.867).is_ok());
    assert!(check_facet_size(&good, 0.707).is_err() && check_facet_size(&good, 0.708).is_ok());
    let (lo, hi) = dihedral_range(&good);
    assert!((lo - 45.0).abs() < 1e-9 && (hi - 90.0).abs() < 1e-9, "{lo} {hi}");
    // A regular tetrahedron: dihedral angle acos(1/3).
    let reg = [[1.0, 1.0, 1.0], [1.0, -1.0, -1.0], [-1.0, 1.0, -1.0], [-1.0, -1.0, 1.0]];
    for d in tet_dihedrals_deg(&reg) {
        assert!((d - (1f64 / 3.0).acos().to_degrees()).abs() < 1e-9);
    }
    let c = tet_circumcenter(reg[0], reg[1], reg[2], reg[3]).unwrap();
    assert!(norm(c) < 1e-15);

    type Break = (&'static str, Box<dyn Fn(&mut Mesh)>);
    let breaks: Vec<Break> = vec![
        ("index out of range", Box::new(|m| m.tetrahedra[0] = 8)),
        (
            "unused vertex",
            Box::new(|m| {
                m.positions.extend_from_slice(&[5.0, 5.0, 5.0]);
                m.vertex_dimensions.push(3);
            }),
        ),
        ("NaN coordinate", Box::new(|m| m.positions[4] = f64::NAN)),
        (
            "bad stride",
            Box::new(|m| {
                m.triangle_subdomains.pop();
            }),
        ),
        ("inverted tet", Box::new(|m| m.tetrahedra.swap(1, 2))),
        ("flipped triangle", Box::new(|m| m.triangles.swap(1, 2))),
        (
            "missing triangle",
            Box::new(|m| {
                m.triangles.truncate(33);
                m.triangle_subdomains.truncate(22);
                m.triangle_labels.truncate(11);
            }),
        ),
        ("wrong sides", Box::new(|m| m.triangle_subdomains[0] = 2)),
        (
            "extra interior triangle",
            Box::new(|m| {
                let t = [m.tetrahedra[0], m.tetrahedra[1], m.tetrahedra[3]];
                m.triangles.extend_from_slice(&t);
                m.triangle_subdomains.extend_from_slice(&[1, 0]);
                m.triangle_labels.push(1);
            }),
        ),
        (
            "relabeled tet without interface",
            Box::new(|m| m.tetrahedron_labels[0] = 2),
        ),
    ];
    for (name, f) in breaks {
        let mut m = good.clone();
        f(&mut m);
        assert!(check_structure(&m).is_err(), "the checker accepted a mesh with: {name}");
    }
    // Topology: a flipped or missing triangle breaks the manifold check; two cubes sharing
    // a vertex are pinched.
    let mut t: Vec<[u32; 3]> = tris(&good).collect();
    t[0].swap(1, 2);
    assert!(check_closed_manifold(&t).is_err());
    let mut t: Vec<[u32; 3]> = tris(&good).collect();
    t.pop();
    assert!(check_closed_manifold(&t).is_err());
    let t0: Vec<[u32; 3]> = tris(&good).collect();
    // Second copy with vertex 7 -> 7 (shared) and others shifted by 8: pinched at 7.
    let t1: Vec<[u32; 3]> = t0.iter().map(|f| f.map(|x| if x == 7 { 7 } else { x + 8 })).collect();
    let both: Vec<[u32; 3]> = t0.iter().chain(&t1).copied().collect();
    assert!(check_closed_manifold(&both).unwrap_err().contains("not manifold"));
    // Two disjoint cubes: Euler 4, two components.
    let t2: Vec<[u32; 3]> = t0.iter().map(|f| f.map(|x| x + 8)).collect();
    let two: Vec<[u32; 3]> = t0.iter().chain(&t2).copied().collect();
    let topo = check_closed_manifold(&two).unwrap();
    assert_eq!((topo.euler, topo.components), (4, 2));
    // Identity, readers and JSON.
    let mut other = good.clone();
    assert!(identical(&good, &other).is_ok());
    other.positions[0] = -0.0;
    assert!(
        identical(&good, &other).is_err(),
        "-0.0 and 0.0 must differ bit for bit"
    );
    let j = Json::parse(r#" {"a": 1, "b": {"c": [true, null, -2.5e-3]}, "s": "x\"y\u0041"} "#).unwrap();
    assert_eq!(j.n("a"), 1.0);
    assert_eq!(
        j.get("b").unwrap().get("c"),
        Some(&Json::Arr(vec![Json::Bool(true), Json::Null, Json::Num(-2.5e-3)]))
    );
    assert_eq!(j.get("s"), Some(&Json::Str("x\"yA".into())));
    assert_eq!(j.keys(), vec!["a", "b", "s"]);
    for bad in [
        "{",
        "{\"a\":}",
        "[1,]",
        "01",
        "{\"a\":1} x",
        "{\"a\":1,\"a\":2}",
        "+1",
        "nul",
    ] {
        assert!(Json::parse(bad).is_err(), "accepted bad JSON {bad}");
    }
    let md = read_medit("MeshVersionFormatted 2\nDimension 3\nVertices\n1\n0 0.5 1 2\nEnd\n").unwrap();
    assert_eq!(md.positions, vec![0.0, 0.5, 1.0]);
    assert!(
        read_medit("MeshVersionFormatted 2\nDimension 3\nVertices\n1\n0 0.5 1 2\nTriangles\n1\n1 1 2 0\nEnd\n")
            .is_err()
    );
    assert!(read_off("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n").is_ok());
    assert!(read_off("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n").is_err());
}
