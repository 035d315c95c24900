//! CAD faces (issue 21, items 1-3): a surface's per-triangle face ids are the output's patch
//! ids, unchanged; the borders between faces are protected as features whatever their angle;
//! the faces' names travel into MSH `$PhysicalNames` (read back by gmsh and meshio), VTU
//! field data and `--stats`.
//!
//! The checks are this file's own geometry: fandisk's faces come from a flood fill across
//! edges flatter than 20 degrees (a segmentation into CAD-like faces, not delmesh's detection),
//! the filleted block is generated here; an output triangle's face is the input face nearest
//! to its centroid (a grid over the input triangles), a border is covered when points sampled
//! along it lie on the output's feature edges.
#![cfg(not(target_arch = "wasm32"))]

#[path = "common/shapes.rs"]
mod shapes;
#[path = "common/support.rs"]
mod support;

use delmesh::criteria::Criteria;
use delmesh::input::{build_domain, Caller, DomainSpec, SurfaceInput, SurfaceSource};
use delmesh::geometry::DVec3;
use delmesh::mesh::Mesh;
use delmesh::model::TriangleMesh;
use delmesh::optimize::{OptimizeOptions, Optimizer};
use delmesh::refine::{MeshOptions, Mesher, Phase};
use std::collections::{BTreeMap, BTreeSet};
use std::process::Command;

// ----- inputs ------------------------------------------------------------------------------------

/// Face ids by flood fill: triangles connected across edges whose normals differ by less than
/// `angle` degrees share a face; ids 10, 17, 24, ... (not 1, 2, ...: the output must keep the
/// input's numbers, not renumber them).
fn segment(m: &TriangleMesh, angle: f64) -> Vec<i32> {
    let normal = |t: &[u32; 3]| {
        let p = |i: u32| m.vertices[i as usize];
        (p(t[1]) - p(t[0])).cross(p(t[2]) - p(t[0])).normalize()
    };
    let mut edges: BTreeMap<(u32, u32), Vec<usize>> = BTreeMap::new();
    for (k, t) in m.triangles.iter().enumerate() {
        for i in 0..3 {
            let (a, b) = (t[i], t[(i + 1) % 3]);
            edges.entry((a.min(b), a.max(b))).or_default().push(k);
        }
    }
    let mut nb: Vec<Vec<usize>> = vec![Vec::new(); m.triangles.len()];
    let cos = angle.to_radians().cos();
    for ts in edges.values() {
        if ts.len() == 2 && normal(&m.triangles[ts[0]]).dot(normal(&m.triangles[ts[1]])) >= cos {
            nb[ts[0]].push(ts[1]);
            nb[ts[1]].push(ts[0]);
        }
    }
    let mut id = vec![-1; m.triangles.len()];
    let mut next = 10;
    for s in 0..m.triangles.len() {
        if id[s] >= 0 {
            continue;
        }
        let mut stack = vec![s];
        id[s] = next;
        while let Some(k) = stack.pop() {
            for &j in &nb[k] {
                if id[j] < 0 {
                    id[j] = next;
                    stack.push(j);
                }
            }
        }
        next += 7;
    }
    id
}

/// A block with four rounded vertical edges: a rounded rectangle (half sides `a`, `b`, corner
/// radius `r`, `n` segments per quarter circle) extruded from z = 0 to `h`. Faces: bottom 5,
/// top 6, flat sides 11-14, fillets 21-24 (each fillet meets its flat sides tangentially: the
/// dihedral there is 90/n degrees).
fn filleted_block(a: f64, b: f64, h: f64, r: f64, n: usize) -> TriangleMesh {
    let centers = [(a - r, -(b - r)), (a - r, b - r), (-(a - r), b - r), (-(a - r), -(b - r))];
    let mut outline: Vec<(f64, f64, usize)> = Vec::new(); // (x, y, corner)
    for (k, &(cx, cy)) in centers.iter().enumerate() {
        for j in 0..=n {
            let t = (-90.0 + 90.0 * k as f64 + 90.0 * j as f64 / n as f64).to_radians();
            outline.push((cx + r * t.cos(), cy + r * t.sin(), k));
        }
    }
    let m = outline.len() as u32;
    let mut v: Vec<DVec3> = Vec::new();
    for z in [0.0, h] {
        v.extend(outline.iter().map(|&(x, y, _)| DVec3::new(x, y, z)));
    }
    v.push(DVec3::ZERO);
    v.push(DVec3::new(0.0, 0.0, h));
    let (cb, ct) = (2 * m, 2 * m + 1);
    let (mut t, mut p) = (Vec::new(), Vec::new());
    for i in 0..m {
        let j = (i + 1) % m;
        t.push([cb, j, i]);
        p.push(5);
        t.push([ct, m + i, m + j]);
        p.push(6);
        let (ci, cj) = (outline[i as usize].2, outline[j as usize].2);
        let id = if ci == cj { 21 + ci as i32 } else { 11 + ci as i32 };
        t.push([i, j, m + j]);
        t.push([i, m + j, m + i]);
        p.extend([id, id]);
    }
    TriangleMesh { vertices: v, triangles: t, patches: p }
}

// ----- meshing through the library's route ---------------------------------------------------------

/// Builds the domain as the command line and the binding do (face borders on or off, angle
/// detection or not), refines, optimizes (perturb and exude, the default) and extracts.
fn mesh_faces(m: &TriangleMesh, angle: Option<f64>, face_borders: bool, c: Criteria) -> Mesh {
    let spec = DomainSpec::Surfaces {
        surfaces: vec![SurfaceInput { source: SurfaceSource::Mesh(m.clone()), name: "part".into(), inside: 1, outside: 0 }],
        accept_defects: false,
        weld: None,
        description: "part".into(),
        features: angle,
        face_borders,
        patch_names: Vec::new(),
        subdomain_names: Vec::new(),
    };
    let built = build_domain(spec, None, Caller::CommandLine).unwrap();
    let opts = MeshOptions { features: built.features, max_vertices: Some(400_000), ..Default::default() };
    let mut mesher = Mesher::new(built.domain, c.clone(), opts).unwrap();
    assert_eq!(mesher.run().unwrap().phase, Phase::Done);
    let (cx, domain) = mesher.into_parts();
    let mut cx = cx.unwrap();
    let mut o = Optimizer::new(&OptimizeOptions::default(), Some(&c)).unwrap();
    while !o.step(&mut cx, domain.as_ref(), 64).unwrap().done {}
    Mesh::from_complex(&cx)
}

// ----- the independent checks --------------------------------------------------------------------

fn point_segment_distance(p: DVec3, a: DVec3, b: DVec3) -> f64 {
    let ab = b - a;
    let t = if ab.length_squared() > 0.0 { ((p - a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0) } else { 0.0 };
    (a + t * ab - p).length()
}

fn point_triangle_distance(p: DVec3, a: DVec3, b: DVec3, c: DVec3) -> f64 {
    let n = (b - a).cross(c - a);
    let inside = [(a, b), (b, c), (c, a)].iter().all(|&(u, w)| (w - u).cross(p - u).dot(n) >= 0.0);
    if inside && n.length_squared() > 0.0 {
        return ((p - a).dot(n) / n.length()).abs();
    }
    point_segment_distance(p, a, b).min(point_segment_distance(p, b, c)).min(point_segment_distance(p, c, a))
}

/// The input triangles in a uniform grid (each in every cell its box meets), for nearest-
/// triangle queries by growing rings of cells.
struct Grid<'a> {
    m: &'a TriangleMesh,
    lo: DVec3,
    h: f64,
    n: [usize; 3],
    cells: Vec<Vec<u32>>,
}

impl<'a> Grid<'a> {
    fn new(m: &'a TriangleMesh, h: f64) -> Grid<'a> {
        let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
        for p in &m.vertices {
            lo = lo.min(*p);
            hi = hi.max(*p);
        }
        let n = ((hi - lo) / h).to_array().map(|x| x as usize + 1);
        let mut g = Grid { m, lo, h, n, cells: vec![Vec::new(); n[0] * n[1] * n[2]] };
        for (k, t) in m.triangles.iter().enumerate() {
            let ps = t.map(|i| m.vertices[i as usize]);
            let (a, b) = (g.cell(ps[0].min(ps[1]).min(ps[2])), g.cell(ps[0].max(ps[1]).max(ps[2])));
            for x in a[0]..=b[0] {
                for y in a[1]..=b[1] {
                    for z in a[2]..=b[2] {
                        let i = g.index([x, y, z]);
                        g.cells[i].push(k as u32);
                    }
                }
            }
        }
        g
    }

    fn cell(&self, p: DVec3) -> [usize; 3] {
        let c = ((p - self.lo) / self.h).to_array();
        [0, 1, 2].map(|i| (c[i].max(0.0) as usize).min(self.n[i] - 1))
    }

    fn index(&self, c: [usize; 3]) -> usize {
        (c[2] * self.n[1] + c[1]) * self.n[0] + c[0]
    }

    /// The input triangle nearest to `p` (within the grid's box) and its distance.
    fn nearest(&self, p: DVec3) -> (usize, f64) {
        let c = self.cell(p);
        let mut best = (usize::MAX, f64::INFINITY);
        for r in 0.. {
            for x in c[0].saturating_sub(r)..=(c[0] + r).min(self.n[0] - 1) {
                for y in c[1].saturating_sub(r)..=(c[1] + r).min(self.n[1] - 1) {
                    for z in c[2].saturating_sub(r)..=(c[2] + r).min(self.n[2] - 1) {
                        let ring = [x.abs_diff(c[0]), y.abs_diff(c[1]), z.abs_diff(c[2])].into_iter().max().unwrap();
                        if ring != r {
                            continue;
                        }
                        for &k in &self.cells[self.index([x, y, z])] {
                            let t = self.m.triangles[k as usize].map(|i| self.m.vertices[i as usize]);
                            let d = point_triangle_distance(p, t[0], t[1], t[2]);
                            if d < best.1 || (d == best.1 && (k as usize) < best.0) {
                                best = (k as usize, d);
                            }
                        }
                    }
                }
            }
            // Every triangle within r cells' width of p meets a cell of the rings seen.
            if best.1 <= r as f64 * self.h || r > self.n.into_iter().max().unwrap() {
                return best;
            }
        }
        unreachable!()
    }
}

fn diagonal(m: &TriangleMesh) -> f64 {
    let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
    for p in &m.vertices {
        lo = lo.min(*p);
        hi = hi.max(*p);
    }
    (hi - lo).length()
}

/// Every output triangle carries the id of the input face nearest to its centroid; returns
/// the share of the area that does (must be 1).
fn check_ids(input: &TriangleMesh, out: &Mesh) -> Result<(), String> {
    let grid = Grid::new(input, diagonal(input) / 40.0);
    let (mut total, mut wrong) = (0.0, 0.0);
    let mut first = None;
    for (k, t) in out.triangles.chunks_exact(3).enumerate() {
        let (a, b, c) = (out.vertex(t[0]), out.vertex(t[1]), out.vertex(t[2]));
        let area = 0.5 * (b - a).cross(c - a).length();
        total += area;
        let (near, d) = grid.nearest((a + b + c) / 3.0);
        let want = input.patches[near];
        if out.triangle_labels[k] != want {
            wrong += area;
            first.get_or_insert(format!(
                "triangle {k} (centroid {:?}) has patch {}; the nearest input face (at {d:.2e}) is {want}",
                (a + b + c) / 3.0,
                out.triangle_labels[k]
            ));
        }
    }
    match first {
        None => Ok(()),
        Some(f) => Err(format!("{:.4}% of the area has another face's id; first: {f}", 100.0 * wrong / total)),
    }
}

/// Every border between face ids lies on the output's feature edges: points sampled along each
/// border edge of the input are within `tol` of a feature edge.
fn check_borders(input: &TriangleMesh, out: &Mesh, tol: f64) -> Result<usize, String> {
    let mut edges: BTreeMap<(u32, u32), Vec<usize>> = BTreeMap::new();
    for (k, t) in input.triangles.iter().enumerate() {
        for i in 0..3 {
            let (a, b) = (t[i], t[(i + 1) % 3]);
            edges.entry((a.min(b), a.max(b))).or_default().push(k);
        }
    }
    let fe: Vec<(DVec3, DVec3)> = out.feature_edges.chunks_exact(2).map(|e| (out.vertex(e[0]), out.vertex(e[1]))).collect();
    let mut n = 0;
    for (&(a, b), ts) in &edges {
        if ts.len() != 2 || input.patches[ts[0]] == input.patches[ts[1]] {
            continue;
        }
        n += 1;
        let (pa, pb) = (input.vertices[a as usize], input.vertices[b as usize]);
        for s in [0.0, 0.25, 0.5, 0.75, 1.0] {
            let p = pa + s * (pb - pa);
            let d = fe.iter().map(|&(u, w)| point_segment_distance(p, u, w)).fold(f64::INFINITY, f64::min);
            if d > tol {
                return Err(format!(
                    "the border between faces {} and {} at {p:?} is {d:.3e} from the nearest feature edge (tolerance {tol:.1e})",
                    input.patches[ts[0]],
                    input.patches[ts[1]]
                ));
            }
        }
    }
    Ok(n)
}

fn patch_set(v: &[i32]) -> BTreeSet<i32> {
    v.iter().copied().collect()
}

fn fandisk_faces() -> TriangleMesh {
    let mut m = shapes::read_off("tests/data/fandisk.off");
    m.patches = segment(&m, 20.0);
    m
}

// ----- face ids and borders ------------------------------------------------------------------------

#[test]
fn fandisk_faces_keep_their_ids_and_borders_without_angle_detection() {
    let m = fandisk_faces();
    let faces = patch_set(&m.patches);
    // 19 faces; 167 of the ~820 border edges have dihedral angles below 60 degrees (smooth
    // borders that angle detection would not find).
    assert_eq!(faces.len(), 19, "the segmentation at 20 degrees: {faces:?}");
    let out = mesh_faces(&m, None, true, support::feature_criteria(0.03, 0.06, 0.006));
    assert_eq!(patch_set(&out.triangle_labels), faces, "the output's patches are the input's face ids");
    support::ok(check_ids(&m, &out), "fandisk faces");
    let borders = support::ok(check_borders(&m, &out, 1e-9 * diagonal(&m)), "fandisk borders");
    assert!(borders > 300, "{borders} border edges");
}

#[test]
fn fandisk_faces_keep_their_ids_with_angle_detection() {
    let m = fandisk_faces();
    let out = mesh_faces(&m, Some(60.0), true, support::feature_criteria(0.03, 0.06, 0.006));
    assert_eq!(patch_set(&out.triangle_labels), patch_set(&m.patches));
    support::ok(check_ids(&m, &out), "fandisk faces with creases");
    support::ok(check_borders(&m, &out, 1e-9 * diagonal(&m)), "fandisk borders with creases");
}

#[test]
fn fillets_meeting_faces_tangentially_are_bounded_by_mesh_edges() {
    let m = filleted_block(1.0, 0.6, 0.5, 0.25, 8);
    let c = support::feature_criteria(0.05, 0.1, 0.01);
    for angle in [None, Some(60.0)] {
        let out = mesh_faces(&m, angle, true, c.clone());
        let what = format!("filleted block, angle {angle:?}");
        assert_eq!(patch_set(&out.triangle_labels), patch_set(&m.patches), "{what}");
        support::ok(check_ids(&m, &out), &what);
        // 8 rims (top and bottom, 4 sides and 4 fillets: 4 * 2 * (1 + 8) edges) and 8 vertical
        // borders between fillets and flat sides.
        let borders = support::ok(check_borders(&m, &out, 1e-9 * diagonal(&m)), &what);
        assert_eq!(borders, 2 * 4 * 9 + 8, "{what}");
    }
}

#[test]
fn without_face_borders_ids_are_kept_and_tangent_borders_are_not_features() {
    let m = filleted_block(1.0, 0.6, 0.5, 0.25, 8);
    let out = mesh_faces(&m, Some(60.0), false, support::feature_criteria(0.05, 0.1, 0.01));
    // The ids are the input's (not renumbered by crease), but the tangent borders are not
    // protected: a border between a fillet and a flat side is not on the feature edges.
    assert!(patch_set(&out.triangle_labels).is_subset(&patch_set(&m.patches)));
    // Without any feature the faces' regions are staircases: the check of ids can fail.
    let plain = mesh_faces(&m, None, false, support::feature_criteria(0.05, 0.1, 0.01));
    assert!(check_ids(&m, &plain).is_err(), "a mesh without protected borders has triangles across them");
    let e = check_borders(&m, &out, 1e-9 * diagonal(&m)).unwrap_err();
    let ids: Vec<i32> = e.split("between faces ").nth(1).unwrap().split(" at ").next().unwrap().split(" and ").map(|x| x.parse().unwrap()).collect();
    let (lo, hi) = (ids[0].min(ids[1]), ids[0].max(ids[1]));
    assert!((11..=14).contains(&lo) && (21..=24).contains(&hi), "a flat side and a fillet: {e}");
}

#[test]
fn creases_inside_a_face_are_protected_but_do_not_split_it() {
    // A box whose bottom, top and front (y = 0) sides are face 3 and the rest face 8: the
    // right-angle edges between sides of one face are creases inside it.
    let mut m = shapes::boxed(1.0, 1.0, 1.0);
    m.patches = (0..12).map(|k| if k < 6 { 3 } else { 8 }).collect();
    let out = mesh_faces(&m, Some(60.0), true, support::feature_criteria(0.1, 0.15, 0.02));
    assert_eq!(patch_set(&out.triangle_labels), BTreeSet::from([3, 8]));
    support::ok(check_ids(&m, &out), "box with two faces");
    support::ok(check_borders(&m, &out, 1e-12), "box borders");
    // All 12 edges of the box are protected (8 border edges, 4 creases), curves between the 8
    // corners.
    let labels: BTreeSet<i32> = out.edge_labels.iter().copied().collect();
    assert_eq!(labels.len(), 12, "{labels:?}");
}

#[test]
fn surfaces_without_ids_keep_todays_numbering() {
    // No ids: one patch, 1, without features; numbered by crease with them (a box: six).
    let m = shapes::boxed(1.0, 1.0, 1.0);
    let c = support::feature_criteria(0.2, 0.3, 0.03);
    assert_eq!(patch_set(&mesh_faces(&m, None, true, c.clone()).triangle_labels), BTreeSet::from([1]));
    assert_eq!(patch_set(&mesh_faces(&m, Some(60.0), true, c).triangle_labels), (1..=6).collect());
}

// ----- names ---------------------------------------------------------------------------------------

/// A closed cylinder (radius 0.5, height 1, 24 sides) as OBJ with groups `inlet` (z = 0),
/// `wall` and `outlet` (z = 1).
fn pipe_obj() -> String {
    let n = 24;
    let mut s = String::new();
    for z in [0.0, 1.0] {
        for k in 0..n {
            let t = k as f64 / n as f64 * std::f64::consts::TAU;
            s += &format!("v {} {} {z}\n", 0.5 * t.cos(), 0.5 * t.sin());
        }
    }
    s += "v 0 0 0\nv 0 0 1\n";
    let (cb, ct) = (2 * n + 1, 2 * n + 2);
    s += "g inlet\n";
    for k in 0..n {
        s += &format!("f {cb} {} {}\n", (k + 1) % n + 1, k + 1);
    }
    s += "g wall\n";
    for k in 0..n {
        let (a, b) = (k + 1, (k + 1) % n + 1);
        s += &format!("f {a} {b} {}\nf {a} {} {}\n", n + b, n + b, n + a);
    }
    s += "g outlet\n";
    for k in 0..n {
        s += &format!("f {ct} {} {}\n", n + k + 1, n + (k + 1) % n + 1);
    }
    s
}

fn python(script: &str, path: &std::path::Path) -> String {
    let out = Command::new("python3").arg("-c").arg(script).arg(path).output().expect("python3 (with gmsh and meshio)");
    assert!(out.status.success(), "python could not read {}: {}", path.display(), String::from_utf8_lossy(&out.stderr));
    String::from_utf8(out.stdout).unwrap()
}

/// Prints `group DIM TAG NAME ZMIN ZMAX` for every physical group of dimension 2.
const GMSH_GROUPS: &str = r#"
import sys, gmsh
gmsh.initialize(["-noenv"])
gmsh.option.setNumber("General.Terminal", 0)
gmsh.open(sys.argv[1])
tags, coords, _ = gmsh.model.mesh.getNodes()
z = dict(zip(tags, coords[2::3]))
for dim, tag in gmsh.model.getPhysicalGroups(2):
    name = gmsh.model.getPhysicalName(dim, tag)
    zs = []
    for e in gmsh.model.getEntitiesForPhysicalGroup(dim, tag):
        types, elems, nodes = gmsh.model.mesh.getElements(dim, e)
        for ns in nodes:
            zs += [z[n] for n in ns]
    print("group %d %d %s %.6f %.6f" % (dim, tag, name, min(zs), max(zs)))
gmsh.finalize()
"#;

/// Prints `field NAME TAG DIM` for meshio's field data and `cells TAG N` per triangle tag.
const MESHIO_GROUPS: &str = r#"
import sys, meshio
m = meshio.read(sys.argv[1])
for name, v in sorted(m.field_data.items()):
    print("field %s %d %d" % (name, v[0], v[1]))
key = "gmsh:physical" if "gmsh:physical" in m.cell_data else None
if key:
    counts = {}
    for cb, d in zip(m.cells, m.cell_data[key]):
        if cb.type == "triangle":
            for x in d:
                counts[int(x)] = counts.get(int(x), 0) + 1
    for t, n in sorted(counts.items()):
        print("cells %d %d" % (t, n))
"#;

#[test]
fn obj_group_names_become_msh_physical_names_read_by_gmsh_and_meshio() {
    let obj = support::scratch("pipe.obj");
    std::fs::write(&obj, pipe_obj()).unwrap();
    let msh = support::scratch("pipe.msh");
    let out = support::delmesh(&[
        "mesh", "--input", obj.to_str().unwrap(), "--facet-size", "0.15", "--facet-distance", "0.02", "--cell-size", "0.2",
        "--out", msh.to_str().unwrap(), "--stats",
    ]);
    assert!(out.status.success(), "{}", support::text(&out.stderr));
    let stats = support::text(&out.stdout);
    // --stats: one entry per patch, with its name, triangle count and area.
    for (id, name) in [(1, "inlet"), (2, "wall"), (3, "outlet")] {
        assert!(stats.contains(&format!("{{\"id\":{id},\"name\":\"{name}\",\"triangles\":")), "{stats}");
    }
    let gm = python(GMSH_GROUPS, &msh);
    let groups: Vec<Vec<&str>> = gm.lines().map(|l| l.split(' ').collect()).collect();
    assert_eq!(groups.len(), 3, "{gm}");
    for g in &groups {
        let (name, zmin, zmax): (&str, f64, f64) = (g[3], g[4].parse().unwrap(), g[5].parse().unwrap());
        match name {
            "inlet" => assert!(zmax < 1e-9, "{gm}"),
            "outlet" => assert!(zmin > 1.0 - 1e-9, "{gm}"),
            "wall" => assert!(zmin < 1e-9 && zmax > 1.0 - 1e-9, "{gm}"),
            _ => panic!("unexpected group {name}: {gm}"),
        }
    }
    let mi = python(MESHIO_GROUPS, &msh);
    for (name, tag) in [("inlet", 1), ("wall", 2), ("outlet", 3)] {
        assert!(mi.contains(&format!("field {name} {tag} 2\n")), "{mi}");
        assert!(mi.contains(&format!("cells {tag} ")), "{mi}");
    }
    assert!(mi.contains("field subdomain_1 1 3\n"), "{mi}");
    // The VTU carries the names as field data (meshio's convention: [id, dimension]).
    let vtu = support::scratch("pipe.vtu");
    let out = support::delmesh(&[
        "mesh", "--input", obj.to_str().unwrap(), "--facet-size", "0.15", "--facet-distance", "0.02", "--cell-size", "0.2",
        "--out", vtu.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", support::text(&out.stderr));
    let mi = python(MESHIO_GROUPS, &vtu);
    for (name, tag) in [("inlet", 1), ("wall", 2), ("outlet", 3)] {
        assert!(mi.contains(&format!("field {name} {tag} 2\n")), "{mi}");
    }
}

#[test]
fn stats_patch_areas_add_up_to_the_faces() {
    let obj = support::scratch("pipe_stats.obj");
    std::fs::write(&obj, pipe_obj()).unwrap();
    let out = support::delmesh(&[
        "mesh", "--input", obj.to_str().unwrap(), "--facet-size", "0.15", "--facet-distance", "0.02", "--cell-size", "0.2", "--stats",
    ]);
    assert!(out.status.success(), "{}", support::text(&out.stderr));
    let stats = support::text(&out.stdout);
    let area = |name: &str| -> f64 {
        let at = stats.find(&format!("\"name\":\"{name}\"")).unwrap_or_else(|| panic!("{stats}"));
        let rest = &stats[at..];
        let a = rest.find("\"area\":").unwrap() + 7;
        rest[a..].split(['}', ',']).next().unwrap().parse().unwrap()
    };
    // The input's 24-gon caps: area 0.5 * 24 * 0.25 * sin(15 degrees); its sides: 24 chords.
    let cap = 0.5 * 24.0 * 0.25 * (std::f64::consts::TAU / 24.0).sin();
    let side = 24.0 * 2.0 * 0.5 * (std::f64::consts::PI / 24.0).sin();
    for (name, want) in [("inlet", cap), ("outlet", cap), ("wall", side)] {
        let got = area(name);
        assert!((got - want).abs() < 0.02 * want, "{name}: area {got}, the input's face {want}");
    }
}

#[test]
fn patch_names_are_made_unique_and_quotable() {
    let mut taken = BTreeSet::new();
    let names = vec![(1, "wall".to_string()), (2, "wall".to_string()), (3, "say \"hi\"\n".to_string())];
    let got = delmesh::mesh::group_names(&[1, 2, 3, 4], &names, "patch", &mut taken);
    assert_eq!(got, vec!["wall", "wall_2", "say _hi__", "patch_4"]);
    let sub = delmesh::mesh::group_names(&[1], &[(1, "wall".to_string())], "subdomain", &mut taken);
    assert_eq!(sub, vec!["wall_1"]);
}

#[test]
fn face_ids_from_ply_and_stl_solids() {
    use delmesh::io::readers::{read_ply, read_stl_named};
    let ply = "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n\
               element face 4\nproperty list uchar int vertex_indices\nproperty int patch\nend_header\n\
               0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1 7\n3 0 1 3 7\n3 0 3 2 9\n4 1 2 3 1 4\n";
    let m = read_ply(ply.as_bytes()).unwrap();
    assert_eq!(m.patches, vec![7, 7, 9, 4, 4], "a quad's two triangles share its id");
    let bad = ply.replace("3 0 3 2 9", "3 0 3 2 -1");
    assert!(read_ply(bad.as_bytes()).unwrap_err().message.contains("patch -1"));
    let tri = |z: f64| format!("facet normal 0 0 1\nouter loop\nvertex 0 0 {z}\nvertex 1 0 {z}\nvertex 0 1 {z}\nendloop\nendfacet\n");
    let stl = format!("solid top face\n{}endsolid\nsolid\n{}endsolid\nsolid bottom\n{}endsolid\n", tri(0.0), tri(1.0), tri(2.0));
    let (m, names) = read_stl_named(stl.as_bytes()).unwrap();
    assert_eq!(m.patches, vec![1, 2, 3]);
    assert_eq!(names, vec![(1, "top face".to_string()), (3, "bottom".to_string())]);
}
