//! Second-order meshes (`--order 2`, issue 21 item 4) read back by gmsh's Python module and
//! meshio: every 10-node element's Jacobian determinant positive at its nodes (gmsh's own
//! evaluation), element counts equal to the first-order mesh's, boundary edge nodes on the
//! input surface (the implicit sphere's zero set; the triangles of an OFF surface, by this
//! file's own point-triangle distance; the label boundary of an image), feature edge nodes on
//! the surface's creases. gmsh and meshio are installed by scripts/setup.sh.
#![cfg(not(target_arch = "wasm32"))]

#[path = "common/support.rs"]
mod support;

use std::collections::BTreeMap;
use std::path::Path;
use std::process::Command;
use support::{delmesh, scratch, text};

/// gmsh's view: `count TYPE N` per element type; for 10-node tetrahedra `nonpositive N` (the
/// elements whose Jacobian determinant is not positive at one of their nodes) and `mindet
/// X`; `mid TYPE TAG X Y Z STRAIGHT` for the edge nodes of 6-node triangles (type 9) and
/// 3-node lines (type 8), STRAIGHT 1 where the node is its edge's midpoint.
const GMSH_ORDER2: &str = r#"
import sys
import gmsh
gmsh.initialize(["-noenv"], readConfigFiles=False)
gmsh.option.setNumber("General.Terminal", 0)
gmsh.open(sys.argv[1])
tags, coords, _ = gmsh.model.mesh.getNodes()
pos = {}
for i, t in enumerate(tags):
    pos[int(t)] = (float(coords[3 * i]), float(coords[3 * i + 1]), float(coords[3 * i + 2]))
out = []
for ty in (1, 2, 4, 8, 9, 11):
    et, en = gmsh.model.mesh.getElementsByType(ty)
    out.append("count %d %d" % (ty, len(et)))
    if ty == 11 and len(et) > 0:
        _, _, _, nn, local, _ = gmsh.model.mesh.getElementProperties(11)
        _, det, _ = gmsh.model.mesh.getJacobians(11, local)
        k = len(local) // 3
        bad = 0
        low = float("inf")
        for e in range(len(et)):
            m = min(det[k * e:k * e + k])
            low = min(low, m)
            if m <= 0:
                bad += 1
        out.append("nonpositive %d" % bad)
        out.append("mindet %r" % low)
    if ty in (8, 9) and len(et) > 0:
        k, edges = (3, [(0, 1, 2)]) if ty == 8 else (6, [(0, 1, 3), (1, 2, 4), (2, 0, 5)])
        mids = {}
        for e in range(len(et)):
            for i, j, m in edges:
                a, b, t = pos[int(en[k * e + i])], pos[int(en[k * e + j])], int(en[k * e + m])
                p = pos[t]
                off = sum((p[x] - 0.5 * (a[x] + b[x])) ** 2 for x in range(3)) ** 0.5
                length = sum((a[x] - b[x]) ** 2 for x in range(3)) ** 0.5
                mids[t] = 1 if off <= 1e-12 * length else 0
        for t in sorted(mids):
            p = pos[t]
            out.append("mid %d %d %r %r %r %d" % (ty, t, p[0], p[1], p[2], mids[t]))
gmsh.finalize()
print("\n".join(out))
"#;

/// meshio's view: `cells TYPE N` per cell block, `points N`.
const MESHIO_CELLS: &str = r#"
import sys
import meshio
m = meshio.read(sys.argv[1])
print("points %d" % len(m.points))
counts = {}
for cb in m.cells:
    counts[cb.type] = counts.get(cb.type, 0) + len(cb.data)
for t, n in sorted(counts.items()):
    print("cells %s %d" % (t, n))
"#;

fn python(script: &str, path: &Path, what: &str) -> String {
    let out = Command::new("python3")
        .arg("-c")
        .arg(script)
        .arg(path)
        .output()
        .expect("python3 must be installed (scripts/setup.sh installs it with gmsh and meshio)");
    assert!(out.status.success(), "{what} could not read {}: {}", path.display(), String::from_utf8_lossy(&out.stderr));
    text(&out.stdout)
}

/// What gmsh saw in one file.
struct GmshView {
    counts: BTreeMap<i32, usize>,
    nonpositive: usize,
    /// (element type, node position) of the curved edge nodes of triangles (9) and lines
    /// (8), those not at their edge's midpoint.
    mids: Vec<(i32, [f64; 3])>,
    /// The number of boundary edge nodes at their edge's midpoint.
    straight: usize,
    /// The order-2 run's `straight_edges`.
    straight_edges: usize,
    /// Every edge node of a 3-node line (a feature edge), straight or not.
    line_nodes: Vec<[f64; 3]>,
}

fn gmsh_view(path: &Path) -> GmshView {
    let s = python(GMSH_ORDER2, path, "gmsh");
    let mut v = GmshView { counts: BTreeMap::new(), nonpositive: usize::MAX, mids: Vec::new(), straight: 0, straight_edges: 0, line_nodes: Vec::new() };
    for l in s.lines() {
        let w: Vec<&str> = l.split_whitespace().collect();
        match w[0] {
            "count" => {
                v.counts.insert(w[1].parse().unwrap(), w[2].parse().unwrap());
            }
            "nonpositive" => v.nonpositive = w[1].parse().unwrap(),
            "mid" if w[1] == "8" => {
                v.line_nodes.push([w[3].parse().unwrap(), w[4].parse().unwrap(), w[5].parse().unwrap()]);
            }
            "mid" if w[6] == "1" => v.straight += 1,
            "mid" => v.mids.push((w[1].parse().unwrap(), [w[3].parse().unwrap(), w[4].parse().unwrap(), w[5].parse().unwrap()])),
            _ => {}
        }
    }
    v
}

/// Meshes with `args` at order 1 and 2 into `name`.msh (and the order-2 mesh also as .vtu
/// and .mesh); checks what every second-order mesh must satisfy and returns gmsh's view of
/// the order-2 MSH file.
fn order2_case(name: &str, args: &[&str]) -> GmshView {
    let run = |order: &str, ext: &str| {
        let out = scratch(&format!("{name}_o{order}.{ext}"));
        let mut a: Vec<&str> = vec!["mesh"];
        a.extend_from_slice(args);
        let o = out.to_str().unwrap().to_string();
        let mut all: Vec<String> = a.iter().map(|s| s.to_string()).collect();
        all.extend(["--order".into(), order.into(), "--out".into(), o, "--stats".into()]);
        let refs: Vec<&str> = all.iter().map(|s| s.as_str()).collect();
        let r = delmesh(&refs);
        assert!(r.status.success(), "{name} order {order}: {}", text(&r.stderr));
        (out, text(&r.stdout))
    };
    let (p1, _) = run("1", "msh");
    let (p2, stats) = run("2", "msh");
    assert!(stats.contains("\"order\":2") && stats.contains("\"straight_edges\":"), "{stats}");
    let v1 = gmsh_view(&p1);
    let mut v2 = gmsh_view(&p2);
    let at = stats.find("\"straight_edges\":").unwrap() + 17;
    v2.straight_edges = stats[at..].split(|c: char| !c.is_ascii_digit()).next().unwrap().parse().unwrap();
    // The same elements, second order.
    let c = |v: &GmshView, t: i32| v.counts.get(&t).copied().unwrap_or(0);
    assert!(c(&v1, 4) > 0, "{name}: no tetrahedra");
    assert_eq!((c(&v2, 11), c(&v2, 9), c(&v2, 8)), (c(&v1, 4), c(&v1, 2), c(&v1, 1)), "{name}: element counts");
    assert_eq!((c(&v2, 4), c(&v2, 2), c(&v2, 1)), (0, 0, 0), "{name}: first-order elements in the order-2 file");
    assert_eq!(v2.nonpositive, 0, "{name}: elements with a non-positive Jacobian determinant");
    // The VTU and Medit files: meshio reads the VTU (quadratic cells); gmsh reads the Medit
    // file (meshio's Medit reader knows no P2 keyword) with the same elements and Jacobians.
    let (vtu, _) = run("2", "vtu");
    let m = python(MESHIO_CELLS, &vtu, "meshio");
    assert!(m.contains(&format!("cells tetra10 {}", c(&v1, 4))), "{name}: meshio read {m}");
    assert!(m.contains(&format!("cells triangle6 {}", c(&v1, 2))), "{name}: meshio read {m}");
    let (medit, _) = run("2", "mesh");
    let vm = gmsh_view(&medit);
    assert_eq!((c(&vm, 11), c(&vm, 9)), (c(&v1, 4), c(&v1, 2)), "{name}: gmsh's view of the Medit file");
    assert_eq!(vm.nonpositive, 0, "{name}: the Medit file's node order");
    v2
}

// ----- the input surface: point-triangle distances, our own ----------------------------

type V = [f64; 3];

fn sub(a: V, b: V) -> V {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn dot(a: V, b: V) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn axpy(a: V, t: f64, d: V) -> V {
    [a[0] + t * d[0], a[1] + t * d[1], a[2] + t * d[2]]
}

/// Distance from `p` to the triangle `abc` (the closest point by the regions of the
/// triangle's plane: inside, beyond an edge, beyond a corner).
fn point_triangle(p: V, a: V, b: V, c: V) -> f64 {
    let (ab, ac, ap) = (sub(b, a), sub(c, a), sub(p, a));
    let (d1, d2) = (dot(ab, ap), dot(ac, ap));
    let dist = |q: V| dot(sub(p, q), sub(p, q)).sqrt();
    if d1 <= 0.0 && d2 <= 0.0 {
        return dist(a);
    }
    let bp = sub(p, b);
    let (d3, d4) = (dot(ab, bp), dot(ac, bp));
    if d3 >= 0.0 && d4 <= d3 {
        return dist(b);
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return dist(axpy(a, d1 / (d1 - d3), ab));
    }
    let cp = sub(p, c);
    let (d5, d6) = (dot(ab, cp), dot(ac, cp));
    if d6 >= 0.0 && d5 <= d6 {
        return dist(c);
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return dist(axpy(a, d2 / (d2 - d6), ac));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        return dist(axpy(b, (d4 - d3) / ((d4 - d3) + (d5 - d6)), sub(c, b)));
    }
    let den = 1.0 / (va + vb + vc);
    let (v, w) = (vb * den, vc * den);
    dist(axpy(axpy(a, v, ab), w, ac))
}

/// The input triangles of an OFF file and the diagonal of their box.
fn off_triangles(path: &str) -> (Vec<[V; 3]>, f64) {
    let s = std::fs::read_to_string(path).unwrap();
    let mut it = s.lines().map(str::trim).filter(|l| !l.is_empty() && !l.starts_with('#'));
    assert_eq!(it.next(), Some("OFF"));
    let n: Vec<usize> = it.next().unwrap().split_whitespace().map(|x| x.parse().unwrap()).collect();
    let pts: Vec<V> = (0..n[0])
        .map(|_| {
            let v: Vec<f64> = it.next().unwrap().split_whitespace().map(|x| x.parse().unwrap()).collect();
            [v[0], v[1], v[2]]
        })
        .collect();
    let tris: Vec<[V; 3]> = (0..n[1])
        .map(|_| {
            let v: Vec<usize> = it.next().unwrap().split_whitespace().map(|x| x.parse().unwrap()).collect();
            assert_eq!(v[0], 3);
            [pts[v[1]], pts[v[2]], pts[v[3]]]
        })
        .collect();
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for p in &pts {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let d = sub(hi, lo);
    (tris, dot(d, d).sqrt())
}

/// The largest distance from the edge nodes to the triangles, with a pruning box test (a
/// triangle whose box is farther than the best distance so far cannot be nearer).
fn farthest_from_surface(mids: &[(i32, V)], tris: &[[V; 3]]) -> f64 {
    let boxes: Vec<(V, V)> = tris
        .iter()
        .map(|t| {
            let mut lo = t[0];
            let mut hi = t[0];
            for p in &t[1..] {
                for k in 0..3 {
                    lo[k] = lo[k].min(p[k]);
                    hi[k] = hi[k].max(p[k]);
                }
            }
            (lo, hi)
        })
        .collect();
    let mut worst: f64 = 0.0;
    for &(_, p) in mids {
        let mut best = f64::INFINITY;
        for (t, (lo, hi)) in tris.iter().zip(&boxes) {
            let g: f64 = (0..3).map(|k| (lo[k] - p[k]).max(p[k] - hi[k]).max(0.0).powi(2)).sum::<f64>().sqrt();
            if g >= best {
                continue;
            }
            best = best.min(point_triangle(p, t[0], t[1], t[2]));
        }
        worst = worst.max(best);
    }
    worst
}

// ----- the cases -------------------------------------------------------------------------

#[test]
fn implicit_sphere_edge_nodes_lie_on_the_sphere() {
    let v = order2_case("sphere", &["--implicit", "sphere", "--facet-size", "0.2", "--facet-distance", "0.02", "--cell-size", "0.3"]);
    assert!(v.mids.len() > 100);
    // No edge midpoint is on the sphere: the straight ones are those reported.
    assert!(v.straight <= v.straight_edges, "{} straight boundary edges, {} reported", v.straight, v.straight_edges);
    for (_, p) in &v.mids {
        let r = dot(*p, *p).sqrt();
        assert!((r - 1.0).abs() <= 1e-12, "edge node {p:?} is {:e} off the unit sphere", r - 1.0);
    }
}

#[test]
fn elephant_edge_nodes_lie_on_the_input_surface() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/elephant.off");
    let v = order2_case("elephant", &["--input", path, "--facet-size", "0.05", "--facet-distance", "0.005", "--cell-size", "0.05"]);
    let (tris, diag) = off_triangles(path);
    assert!(v.mids.len() > 1000);
    let worst = farthest_from_surface(&v.mids, &tris);
    assert!(worst <= 1e-9 * diag, "an edge node is {worst:e} from the input surface (diagonal {diag})");
}

#[test]
fn fandisk_feature_edge_nodes_lie_on_the_creases() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/fandisk.off");
    let v = order2_case(
        "fandisk",
        &["--input", path, "--features", "--edge-size", "0.05", "--facet-size", "0.05", "--facet-distance", "0.005", "--cell-size", "0.05"],
    );
    let (tris, diag) = off_triangles(path);
    assert!(v.line_nodes.len() > 100, "{} feature edge nodes", v.line_nodes.len());
    // Every curved boundary edge node on the input surface.
    let worst = farthest_from_surface(&v.mids, &tris);
    assert!(worst <= 1e-9 * diag, "an edge node is {worst:e} from the input surface (diagonal {diag})");
    // A feature edge node lies on a crease (the protecting balls sit at every bend of the
    // creases, so these are midpoints of crease segments): on two input triangles at least.
    for &p in &v.line_nodes {
        let near = tris.iter().filter(|t| point_triangle(p, t[0], t[1], t[2]) <= 1e-9 * diag).count();
        assert!(near >= 2, "feature edge node {p:?} lies on {near} input triangles");
    }
}

#[test]
fn liver_edge_nodes_lie_on_the_label_boundary() {
    use delmesh::domain::image::{labeled_image_domain, LabelInterpolation};
    use delmesh::domain::labeled::DEFAULT_RELATIVE_ERROR;
    use delmesh::geometry::DVec3;
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/liver.inr.gz");
    let v = order2_case("liver", &["--image", path, "--facet-size", "8", "--facet-distance", "2", "--cell-size", "8"]);
    // The CLI's image domain (smooth interpolation, the default bisection bound): around
    // every boundary edge node, within twice the bisection bound, two labels.
    let bytes = std::fs::read(path).unwrap();
    let img = delmesh::io::readers::read_image(&bytes, None).unwrap();
    let d = labeled_image_domain(std::sync::Arc::new(img), LabelInterpolation::Smooth, DEFAULT_RELATIVE_ERROR, "liver").unwrap();
    let b = d.bbox();
    let tol = 2.0 * DEFAULT_RELATIVE_ERROR * b.diagonal() * 0.5;
    let dirs: Vec<DVec3> = (0..27)
        .map(|k| DVec3::new((k % 3) as f64 - 1.0, ((k / 3) % 3) as f64 - 1.0, (k / 9) as f64 - 1.0))
        .filter(|d| *d != DVec3::ZERO)
        .map(|d| d.normalize())
        .collect();
    let tri_mids: Vec<DVec3> = v.mids.iter().filter(|m| m.0 == 9).map(|m| DVec3::new(m.1[0], m.1[1], m.1[2])).collect();
    assert!(tri_mids.len() > 1000);
    let mut straight = 0;
    for p in &tri_mids {
        let pts: Vec<DVec3> = std::iter::once(*p).chain(dirs.iter().map(|d| *p + *d * tol)).collect();
        let mut l = vec![0; pts.len()];
        d.label_batch(&pts, &mut l).unwrap();
        if l.iter().all(|&x| x == l[0]) {
            straight += 1;
        }
    }
    // Curved nodes are on it (within the bisection bound); the straight ones are counted.
    let left = v.straight_edges;
    assert_eq!(straight, 0, "{straight} curved edge nodes off the label boundary ({left} straight edges)");
}

#[test]
fn order_flag_is_checked() {
    let e = delmesh(&["mesh", "--implicit", "sphere", "--order", "3", "--out", "x.msh"]);
    assert!(!e.status.success() && text(&e.stderr).contains("--order expects 1 or 2"), "{}", text(&e.stderr));
    let e = delmesh(&["mesh", "--implicit", "sphere", "--order", "2", "--out", "x.off"]);
    assert!(!e.status.success() && text(&e.stderr).contains("--order 2 applies to"), "{}", text(&e.stderr));
}
