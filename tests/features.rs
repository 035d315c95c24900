//! Sharp features: creases and corners of CAD-like parts come out as chains of mesh edges and
//! vertices, checked against the input by an independent detector and coverage test (this
//! file's own geometry, not the mesher's), with the boundary's topology and the facet criteria
//! away from the protecting balls. Also: parts with very sharp and very flat creases and a
//! 5-degree corner terminate, user polylines on a multi-domain implicit are followed, the
//! command line's feature flags and errors.
#![cfg(not(target_arch = "wasm32"))]

#[path = "common/checker.rs"]
mod checker;
#[path = "common/shapes.rs"]
mod shapes;
#[path = "common/support.rs"]
mod support;

use checker::*;
use delmesh::criteria::{Criteria, SizingField};
use delmesh::domain::features::FeatureGraph;
use delmesh::domain::polyhedral::PolyhedralDomain;
use delmesh::geometry::DVec3;
use delmesh::mesh::Mesh;
use delmesh::model::{Polyline, TriangleMesh};
use delmesh::refine::{MeshOptions, Mesher, Phase};
use shapes::{boxed, cone, cylinder, folded, read_off, wedge};
use std::collections::{BTreeMap, BTreeSet};

// ----- the independent feature check -------------------------------------------------------------

/// The input's creases (edges whose normals differ by more than `angle` degrees, or with one
/// triangle) and corners (vertices on other than two creases, or, on none, whose triangles'
/// normals spread by more than `angle`), from the triangles alone.
fn input_features(m: &TriangleMesh, angle: f64) -> (Vec<[V3; 2]>, Vec<V3>) {
    let p = |i: u32| m.vertices[i as usize].to_array();
    let normal = |t: &[u32; 3]| {
        let n = cross(sub(p(t[1]), p(t[0])), sub(p(t[2]), p(t[0])));
        scale(n, 1.0 / norm(n))
    };
    let mut edges: BTreeMap<(u32, u32), Vec<usize>> = BTreeMap::new();
    for (k, t) in m.triangles.iter().enumerate() {
        for i in 0..3 {
            let (a, b) = (t[i], t[(i + 1) % 3]);
            edges.entry((a.min(b), a.max(b))).or_default().push(k);
        }
    }
    let cos = angle.to_radians().cos();
    let mut creases = Vec::new();
    let mut degree: BTreeMap<u32, usize> = BTreeMap::new();
    for (&(a, b), ts) in &edges {
        let sharp = ts.len() != 2 || dot(normal(&m.triangles[ts[0]]), normal(&m.triangles[ts[1]])) < cos;
        if sharp {
            creases.push([p(a), p(b)]);
            *degree.entry(a).or_default() += 1;
            *degree.entry(b).or_default() += 1;
        }
    }
    let mut corners: Vec<V3> = degree.iter().filter(|(_, &d)| d != 2).map(|(&v, _)| p(v)).collect();
    // A crease that turns by more than 60 degrees at a vertex has a corner there.
    for (&v, _) in degree.iter().filter(|(_, &d)| d == 2) {
        let ends: Vec<u32> = edges
            .keys()
            .filter(|&&(a, b)| (a == v || b == v) && creases.iter().any(|c: &[V3; 2]| c[0] == p(a) && c[1] == p(b)))
            .map(|&(a, b)| if a == v { b } else { a })
            .collect();
        if ends.len() == 2 {
            let u = sub(p(v), p(ends[0]));
            let w = sub(p(ends[1]), p(v));
            if dot(u, w) / (norm(u) * norm(w)) < 60f64.to_radians().cos() {
                corners.push(p(v));
            }
        }
    }
    for v in 0..m.vertices.len() as u32 {
        if degree.contains_key(&v) {
            continue;
        }
        let ns: Vec<V3> = m.triangles.iter().filter(|t| t.contains(&v)).map(normal).collect();
        if ns.iter().any(|a| ns.iter().any(|b| dot(*a, *b) < cos)) {
            corners.push(p(v));
        }
    }
    (creases, corners)
}

fn point_segment(p: V3, a: V3, b: V3) -> (f64, f64) {
    let d = sub(b, a);
    let t = (dot(sub(p, a), d) / dot(d, d)).clamp(0.0, 1.0);
    (norm(sub(add(a, scale(d, t)), p)), t)
}

/// Distance from `p` to the line through `a` and `b`, and its parameter along it (not
/// clamped).
fn point_line(p: V3, a: V3, b: V3) -> (f64, f64) {
    let d = sub(b, a);
    let t = dot(sub(p, a), d) / dot(d, d);
    (norm(sub(add(a, scale(d, t)), p)), t)
}

/// Every input crease segment is covered by boundary edges of the mesh lying on it (both ends
/// within `tol`), every input corner is a mesh vertex of dimension 0, and every mesh feature
/// edge lies on a crease. Returns the number of mesh edges on creases.
fn check_features(mesh: &Mesh, creases: &[[V3; 2]], corners: &[V3], tol: f64) -> Result<usize, String> {
    check_features_of(mesh, creases, creases, corners, tol)
}

/// As [`check_features`], with coverage required of `covered` only (feature edges must lie
/// on `creases`).
fn check_features_of(mesh: &Mesh, creases: &[[V3; 2]], covered: &[[V3; 2]], corners: &[V3], tol: f64) -> Result<usize, String> {
    let mut mesh_edges: BTreeSet<(u32, u32)> = BTreeSet::new();
    for t in tris(mesh) {
        for i in 0..3 {
            let (a, b) = (t[i], t[(i + 1) % 3]);
            mesh_edges.insert((a.min(b), a.max(b)));
        }
    }
    let mut on = 0;
    for (k, c) in covered.iter().enumerate() {
        // Parameter intervals of the mesh edges on this crease segment's line that overlap
        // it (an edge may continue past the segment's end along a straight crease).
        let mut iv: Vec<(f64, f64)> = Vec::new();
        for &(a, b) in &mesh_edges {
            let (da, ta) = point_line(vertex(mesh, a), c[0], c[1]);
            if da > tol {
                continue;
            }
            let (db, tb) = point_line(vertex(mesh, b), c[0], c[1]);
            if db > tol {
                continue;
            }
            let (lo, hi) = (ta.min(tb).max(0.0), ta.max(tb).min(1.0));
            if lo < hi {
                iv.push((lo, hi));
            }
        }
        on += iv.len();
        iv.sort_by(|x, y| x.0.total_cmp(&y.0));
        let len = norm(sub(c[1], c[0]));
        let mut reach = 0.0;
        for (lo, hi) in &iv {
            if *lo > reach + tol / len {
                break;
            }
            reach = f64::max(reach, *hi);
        }
        if reach < 1.0 - tol / len {
            return Err(format!(
                "crease {k} from {:?} to {:?} is covered by mesh edges only up to {reach:.6} of its length",
                c[0], c[1]
            ));
        }
    }
    for (k, q) in corners.iter().enumerate() {
        let found = (0..mesh.num_vertices() as u32).find(|&v| norm(sub(vertex(mesh, v), *q)) <= tol);
        match found {
            None => return Err(format!("corner {k} at {q:?} is no mesh vertex")),
            Some(v) if mesh.vertex_dimensions[v as usize] != 0 => {
                return Err(format!("corner {k} at {q:?} is vertex {v} of dimension {}", mesh.vertex_dimensions[v as usize]))
            }
            _ => {}
        }
    }
    for e in mesh.feature_edges.chunks(2) {
        let (pa, pb) = (vertex(mesh, e[0]), vertex(mesh, e[1]));
        let mid = scale(add(pa, pb), 0.5);
        let on_crease = [pa, pb, mid].iter().all(|&x| creases.iter().any(|c| point_segment(x, c[0], c[1]).0 <= tol))
            && creases.iter().any(|c| point_line(pa, c[0], c[1]).0 <= tol && point_line(pb, c[0], c[1]).0 <= tol);
        if !on_crease {
            return Err(format!("feature edge {e:?} from {pa:?} to {pb:?} lies on no crease"));
        }
    }
    Ok(on)
}

fn diagonal(m: &TriangleMesh) -> f64 {
    let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
    for p in &m.vertices {
        lo = lo.min(*p);
        hi = hi.max(*p);
    }
    (hi - lo).length()
}

/// Euler characteristic of the input surface.
fn input_euler(m: &TriangleMesh) -> i64 {
    let mut e = BTreeSet::new();
    for t in &m.triangles {
        for i in 0..3 {
            let (a, b) = (t[i], t[(i + 1) % 3]);
            e.insert((a.min(b), a.max(b)));
        }
    }
    m.vertices.len() as i64 - e.len() as i64 + m.triangles.len() as i64
}

struct Run {
    mesher: Mesher,
    mesh: Mesh,
}

fn mesh_with_features(m: &TriangleMesh, angle: f64, c: Criteria, surface_only: bool) -> Run {
    let mut d = PolyhedralDomain::new(m.clone(), false, "part").unwrap();
    let g = d.detect_features(angle);
    let opts = MeshOptions { features: Some(g), surface_only, max_vertices: Some(400_000), ..Default::default() };
    let mut mesher = Mesher::new(Box::new(d), c, opts).unwrap();
    let p = mesher.run().unwrap();
    assert_eq!(p.phase, Phase::Done);
    let mesh = mesher.mesh();
    Run { mesher, mesh }
}


/// The whole check of a part meshed with features.
fn check_part(name: &str, m: &TriangleMesh, c: Criteria, validate: bool) -> Run {
    let run = mesh_with_features(m, 60.0, c.clone(), false);
    let mesh = &run.mesh;
    support::ok(check_structure(mesh), name);
    let (creases, corners) = input_features(m, 60.0);
    let tol = 1e-9 * diagonal(m);
    let on = support::ok(check_features(mesh, &creases, &corners, tol), name);
    assert!(on >= creases.len(), "{name}: {on} mesh edges on {} creases", creases.len());
    assert_eq!(mesh.num_corners(), corners.len(), "{name}: corners");
    // The boundary: closed, manifold, with the input's Euler characteristic.
    let t: Vec<[u32; 3]> = tris(mesh).collect();
    let topo = support::ok(check_closed_manifold(&t), name);
    assert_eq!(topo.euler, input_euler(m), "{name}: Euler characteristic of the boundary");
    // Facet criteria away from the balls: triangles with no vertex on a feature.
    let angle = c.facet_angle.unwrap();
    for tr in tris(mesh) {
        if tr.iter().all(|&v| mesh.vertex_dimensions[v as usize] == 2) {
            let p = tr.map(|v| vertex(mesh, v));
            let a = tri_min_angle_deg(p[0], p[1], p[2]);
            assert!(a >= angle - 1e-6, "{name}: triangle {tr:?} away from the features has an angle of {a} degrees");
        }
    }
    if validate {
        support::ok(run.mesher.validate(), &format!("{name}: Mesher::validate"));
    }
    run
}

#[test]
fn a_box_keeps_its_twelve_creases_and_eight_corners() {
    let m = boxed(1.0, 0.7, 0.5);
    let run = check_part("box", &m, support::feature_criteria(0.1, 0.1, 0.01), true);
    assert_eq!(run.mesh.num_corners(), 8);
    // Twelve polylines, labelled 1..=12 on the feature edges.
    let labels: BTreeSet<i32> = run.mesh.edge_labels.iter().copied().collect();
    assert_eq!(labels, (1..=12).collect());
    // Six faces, six patches.
    let patches: BTreeSet<i32> = run.mesh.triangle_labels.iter().copied().collect();
    assert_eq!(patches.len(), 6, "patches {patches:?}");
}

/// Average length of the feature edges of each polyline id.
fn spacing_by_polyline(mesh: &Mesh) -> std::collections::BTreeMap<i32, (usize, f64)> {
    let mut by: std::collections::BTreeMap<i32, (usize, f64)> = std::collections::BTreeMap::new();
    for (k, e) in mesh.feature_edges.chunks(2).enumerate() {
        let (a, b) = (vertex(mesh, e[0]), vertex(mesh, e[1]));
        let l = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
        let x = by.entry(mesh.edge_labels[k]).or_default();
        x.0 += 1;
        x.1 += l;
    }
    by.values_mut().for_each(|x| x.1 /= x.0 as f64);
    by
}

#[test]
fn edge_size_per_polyline() {
    let m = boxed(1.0, 0.7, 0.5);
    let mut c = support::feature_criteria(0.1, 0.1, 0.01);
    // Polyline 3 sampled four times finer than the others.
    c.edge_size = Some(SizingField::PerSubdomain { values: vec![(3, 0.025)], default: 0.1 });
    let run = check_part("box, per-polyline edge size", &m, c, false);
    let by = spacing_by_polyline(&run.mesh);
    assert_eq!(by.len(), 12);
    let (n3, s3) = by[&3];
    assert!(s3 <= 0.025 * 1.05, "polyline 3: average edge {s3} for edge size 0.025 ({n3} edges)");
    for (&id, &(n, s)) in &by {
        if id != 3 {
            assert!(s > 0.05 && s <= 0.1 * 1.05, "polyline {id}: average edge {s} for edge size 0.1 ({n} edges)");
        }
    }
}

#[test]
fn a_cylinder_keeps_its_rims() {
    let m = cylinder(0.5, 1.0, 48);
    let run = check_part("cylinder", &m, support::feature_criteria(0.08, 0.08, 0.005), true);
    // The two rims are closed loops without corners.
    assert_eq!(run.mesh.num_corners(), 0);
    assert!(run.mesh.num_feature_edges() >= 96, "every bend of both 48-gons is a vertex");
}

#[test]
fn a_cone_keeps_its_apex_and_rim() {
    let m = cone(0.5, 1.0, 48);
    let run = check_part("cone", &m, support::feature_criteria(0.08, 0.08, 0.005), true);
    assert_eq!(run.mesh.num_corners(), 1);
    let apex = (0..run.mesh.num_vertices() as u32).find(|&v| run.mesh.vertex_dimensions[v as usize] == 0).unwrap();
    assert_eq!(vertex(&run.mesh, apex), [0.0, 0.0, 1.0]);
}

#[test]
fn fandisk_keeps_its_creases_and_corners() {
    let m = read_off(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/fandisk.off"));
    let run = check_part("fandisk", &m, support::feature_criteria(0.025, 0.05, 0.005), false);
    let fc = run.mesher.mesh_feature_counts();
    assert_eq!(fc.corners, run.mesh.num_corners());
    assert_eq!(fc.feature_edges, run.mesh.num_feature_edges());
    assert!(fc.polylines >= 30, "{} polylines", fc.polylines);
}

#[test]
fn very_sharp_and_very_flat_creases_and_a_five_degree_corner_terminate() {
    // A 5-degree wedge: a 5-degree crease along z, and top and bottom corners where two
    // creases meet at 5 degrees. It terminates, with its six corners and the creases of its
    // top and bottom (the 5-degree crease itself lies in a part thinner than the sampling:
    // without `manifold` nothing makes its two faces separate there).
    let w = wedge(5.0, 1.0, 0.5);
    let run = mesh_with_features(&w, 60.0, support::feature_criteria(0.05, 0.05, 0.005), false);
    let (creases, corners) = input_features(&w, 60.0);
    let flat: Vec<[V3; 2]> = creases.iter().copied().filter(|c| c[0][2] == c[1][2]).collect();
    assert_eq!(flat.len(), 6);
    support::ok(check_features_of(&run.mesh, &creases, &flat, &corners, 1e-9 * diagonal(&w)), "wedge");
    assert_eq!(run.mesh.num_corners(), 6);
    // A 175-degree crease (the top folded by 5 degrees), detected with a 4-degree threshold.
    let f = folded(5.0);
    let run = mesh_with_features(&f, 4.0, support::feature_criteria(0.05, 0.05, 0.005), false);
    let (creases, corners) = input_features(&f, 4.0);
    assert!(creases.len() >= 13, "the fold is a crease at 4 degrees");
    support::ok(check_features(&run.mesh, &creases, &corners, 1e-9 * diagonal(&f)), "folded");
}

#[test]
fn user_polylines_on_nested_spheres_cut_by_a_plane_are_mesh_edge_chains() {
    use delmesh::domain::implicit::multi_implicit_domain;
    use delmesh::domain::labeled::Bounds;
    // Three functions: the two spheres and the plane z = 0; four subdomains.
    let fs: Vec<Box<dyn Fn(DVec3) -> f64>> = vec![
        Box::new(|p: DVec3| p.length_squared() - 0.25),
        Box::new(|p: DVec3| p.length_squared() - 1.0),
        Box::new(|p: DVec3| p.z),
    ];
    let d = multi_implicit_domain(fs, &["---", "--+", "+--", "+-+"], Bounds::Sphere { center: DVec3::ZERO, radius: 2.0 }, 1e-6, "cut spheres").unwrap();
    let circle = |r: f64| Polyline {
        points: (0..=96)
            .map(|k| {
                let t = (k % 96) as f64 / 96.0 * std::f64::consts::TAU;
                DVec3::new(r * t.cos(), r * t.sin(), 0.0)
            })
            .collect(),
    };
    let g = FeatureGraph::from_polylines(&[circle(0.5), circle(1.0)]).unwrap();
    let c = Criteria {
        facet_angle: Some(25.0),
        facet_size: Some(SizingField::Constant(0.1)),
        facet_distance: Some(SizingField::Constant(0.01)),
        cell_radius_edge_ratio: Some(3.0),
        cell_size: Some(SizingField::Constant(0.1)),
        edge_size: Some(SizingField::Constant(0.1)),
        ..Default::default()
    };
    let mut mesher = Mesher::new(Box::new(d), c, MeshOptions { features: Some(g), ..Default::default() }).unwrap();
    assert_eq!(mesher.run().unwrap().phase, Phase::Done);
    let mesh = mesher.mesh();
    // The circles' polylines, as creases of the independent check.
    let mut creases = Vec::new();
    for r in [0.5, 1.0] {
        let pl = circle(r);
        for w in pl.points.windows(2) {
            creases.push([w[0].to_array(), w[1].to_array()]);
        }
    }
    support::ok(check_features(&mesh, &creases, &[], 1e-9), "circles");
    assert_eq!(mesh.num_feature_edges(), 192, "every polyline point is a vertex");
    let labels: BTreeSet<i32> = mesh.edge_labels.iter().copied().collect();
    assert_eq!(labels, [1, 2].into_iter().collect());
    assert_eq!(mesh.subdomains(), vec![1, 2, 3, 4]);
}

// ----- command line --------------------------------------------------------------------------

fn stats(o: &std::process::Output) -> Json {
    assert!(o.status.success(), "delmesh failed: {}", String::from_utf8_lossy(&o.stderr));
    let s = String::from_utf8(o.stdout.clone()).unwrap();
    Json::parse(s.lines().last().unwrap()).unwrap()
}

#[test]
fn cli_features_flags_and_stats() {
    let fandisk = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/fandisk.off");
    let out = support::scratch("fandisk_features.mesh");
    let o = support::delmesh(&[
        "mesh", "--input", fandisk, "--features", "--edge-size", "0.025", "--facet-angle", "25", "--facet-size", "0.05",
        "--facet-distance", "0.005", "--cell-radius-edge-ratio", "3", "--cell-size", "0.05", "--stats", "--out",
        out.to_str().unwrap(),
    ]);
    let j = stats(&o);
    let num = |k: &str| j.get(k).and_then(|v| v.num()).unwrap_or_else(|| panic!("no key {k}"));
    assert_eq!(num("corners"), 25.0);
    assert!(num("feature_edges") > 600.0);
    assert_eq!(num("polylines"), 35.0);
    // An explicit angle: at 100 degrees fewer creases.
    let o = support::delmesh(&[
        "mesh", "--input", fandisk, "--features", "100", "--facet-angle", "25", "--facet-size", "0.05", "--facet-distance",
        "0.005", "--surface-only", "--stats",
    ]);
    let j2 = stats(&o);
    assert!(j2.get("polylines").and_then(|v| v.num()).unwrap() < 35.0);
    // Polylines from a file on an implicit domain.
    let pl = support::scratch("equator.polylines");
    let mut text = String::from("# the sphere's equator\n97");
    for k in 0..=96 {
        let t = (k % 96) as f64 / 96.0 * std::f64::consts::TAU;
        text.push_str(&format!(" {} {} 0", t.cos(), t.sin()));
    }
    text.push('\n');
    std::fs::write(&pl, text).unwrap();
    let o = support::delmesh(&[
        "mesh", "--implicit", "sphere", "--polylines", pl.to_str().unwrap(), "--edge-size", "0.1", "--facet-angle", "25",
        "--facet-size", "0.1", "--facet-distance", "0.01", "--surface-only", "--stats",
    ]);
    let j = stats(&o);
    assert_eq!(j.get("polylines").and_then(|v| v.num()), Some(1.0));
    assert_eq!(j.get("feature_edges").and_then(|v| v.num()), Some(96.0));
    // The same circle with its own edge size (polyline 1): about 2 pi / 0.05 edges (every
    // bend of the 96-gon stays a vertex: at least 96).
    let o = support::delmesh(&[
        "mesh", "--implicit", "sphere", "--polylines", pl.to_str().unwrap(), "--edge-size", "0.1", "--edge-size-polyline",
        "1:0.03", "--facet-angle", "25", "--facet-size", "0.1", "--facet-distance", "0.01", "--surface-only", "--stats",
    ]);
    let j = stats(&o);
    let fe = j.get("feature_edges").and_then(|v| v.num()).unwrap();
    assert!(fe >= 2.0 * std::f64::consts::PI / 0.03 * 0.95, "{fe} feature edges on the circle at edge size 0.03");
    assert_eq!(j.get("corners").and_then(|v| v.num()), Some(0.0));
}

#[test]
fn cli_feature_errors_are_one_line_and_exit_2() {
    let bad = |args: &[&str], needle: &str| {
        let o = support::delmesh(args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", String::from_utf8_lossy(&o.stderr));
        let e = String::from_utf8_lossy(&o.stderr);
        assert!(e.contains(needle), "{args:?}: expected '{needle}' in: {e}");
        assert_eq!(e.trim_end().lines().count(), 1, "{e}");
    };
    let fandisk = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/fandisk.off");
    bad(&["mesh", "--implicit", "sphere", "--features"], "--polylines");
    bad(&["mesh", "--input", fandisk, "--features", "200"], "(0, 180)");
    bad(&["mesh", "--input", fandisk, "--features", "--edge-size", "0"], "--edge-size must be a positive number");
    bad(&["mesh", "--implicit", "sphere", "--edge-size", "0.1"], "apply to --features or --polylines");
    let pl = support::scratch("bad.polylines");
    std::fs::write(&pl, "3 0 0 0 1 0 0 1 0 0\n").unwrap();
    bad(&["mesh", "--implicit", "sphere", "--polylines", pl.to_str().unwrap()], "same point");
    std::fs::write(&pl, "2 0 0 0 1 0 nan\n").unwrap();
    bad(&["mesh", "--implicit", "sphere", "--polylines", pl.to_str().unwrap()], "not finite");
    std::fs::write(&pl, "2 0 0 0 1 0\n").unwrap();
    bad(&["mesh", "--implicit", "sphere", "--polylines", pl.to_str().unwrap()], "line 1");
    bad(&["mesh", "--input", fandisk, "--manifold", "sideways"], "with-boundary");
    bad(&["mesh", "--input", fandisk, "--features", "--edge-size", "0.1", "--edge-size-polyline", "3=0.1"], "expects ID:L");
    bad(&["mesh", "--input", fandisk, "--features", "--edge-size", "0.1", "--edge-size-polyline", "0:0.1"], "expects ID:L");
    bad(&["mesh", "--input", fandisk, "--features", "--edge-size", "0.1", "--edge-size-polyline", "2:-1"], "expects ID:L");
    bad(&["mesh", "--input", fandisk, "--features", "--edge-size-polyline", "2:0.01"], "needs --edge-size");
    bad(&["mesh", "--input", fandisk, "--features", "--edge-size", "0.1", "--edge-size-polyline", "36:0.01"], "1 to 35");
    bad(
        &["mesh", "--input", fandisk, "--features", "--edge-size", "0.1", "--edge-size-polyline", "2:0.01", "--edge-size-polyline", "2:0.02"],
        "given twice",
    );
}

#[test]
fn the_manifold_option_repairs_a_coarse_surface() {
    let elephant = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/elephant.off");
    let m = read_off(elephant);
    let c = Criteria {
        facet_angle: Some(25.0),
        facet_size: Some(SizingField::Constant(0.05)),
        facet_distance: Some(SizingField::Constant(0.02)),
        ..Default::default()
    };
    let run = |manifold| {
        let d = PolyhedralDomain::new(m.clone(), false, "elephant").unwrap();
        let mut mesher = Mesher::new(Box::new(d), c.clone(), MeshOptions { surface_only: true, manifold, ..Default::default() }).unwrap();
        mesher.run().unwrap();
        let t: Vec<[u32; 3]> = tris(&mesher.mesh()).collect();
        check_closed_manifold(&t)
    };
    // Without the option the coarse elephant has non-manifold edges (the test would be
    // pointless otherwise); with it the boundary is a closed manifold with the input's Euler
    // characteristic.
    assert!(run(delmesh::refine::Manifold::Off).is_err());
    let topo = support::ok(run(delmesh::refine::Manifold::Manifold), "manifold elephant");
    assert_eq!(topo.euler, input_euler(&m));
}

/// The feature edges (and Medit's corners) reach every volume format: meshio reads them back
/// as line cells with their polyline ids.
#[test]
fn feature_edges_are_written_to_medit_vtu_and_msh() {
    let m = boxed(1.0, 0.7, 0.5);
    let run = mesh_with_features(&m, 60.0, support::feature_criteria(0.2, 0.2, 0.02), false);
    let mesh = &run.mesh;
    let ne = mesh.num_feature_edges();
    assert!(ne >= 12);
    let script = r#"
import sys, json, collections, meshio
m = meshio.read(sys.argv[1])
lines = [(i, b) for i, b in enumerate(m.cells) if b.type == "line"]
n = sum(len(b.data) for _, b in lines)
labels = collections.Counter()
for key in ("medit:ref", "polyline", "gmsh:physical"):
    if key in m.cell_data:
        for i, b in lines:
            for x in m.cell_data[key][i]:
                labels[int(x)] += 1
        break
print(json.dumps({"lines": n, "labels": len(labels)}))
"#;
    for ext in ["mesh", "vtu", "msh"] {
        let path = support::scratch(&format!("box_features.{ext}"));
        let f = std::io::BufWriter::new(std::fs::File::create(&path).unwrap());
        match ext {
            "mesh" => delmesh::io::medit::write_medit(f, mesh),
            "vtu" => delmesh::io::vtu::write_vtu(f, mesh),
            _ => delmesh::io::msh::write_msh(f, mesh, false),
        }
        .unwrap();
        let out = std::process::Command::new("python3").arg("-c").arg(script).arg(&path).output().expect("python3 with meshio");
        assert!(out.status.success(), "{ext}: {}", String::from_utf8_lossy(&out.stderr));
        let j = Json::parse(String::from_utf8(out.stdout).unwrap().trim()).unwrap();
        assert_eq!(j.n("lines") as usize, ne, "{ext}: line cells");
        assert_eq!(j.n("labels") as usize, 12, "{ext}: one label per box edge");
        if ext == "mesh" {
            let text = std::fs::read_to_string(&path).unwrap();
            let k = text.find("Corners\n").expect("a Corners section");
            assert!(text[k..].starts_with("Corners\n8\n"), "eight corners");
        }
    }
}

/// The gear at coarse sizes had a facet of `Del|S` between two outside cells (its dual ray
/// crossed a tooth twice). Such facets are refined down to a quarter of the facet size: here
/// none is left, and the complex is valid (its boundary is exactly `Del|S`).
#[test]
fn gear_coarse_is_a_valid_complex() {
    let m = read_off(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/gear.off"));
    let run = mesh_with_features(&m, 60.0, support::feature_criteria(0.02, 0.04, 0.004), false);
    support::ok(run.mesher.validate(), "gear: Mesher::validate");
    let cx = run.mesher.complex().expect("complex");
    assert_eq!(cx.equal_label_facets().count(), 0);
    assert!(!run.mesher.warnings().iter().any(|w| w.kind == delmesh::warning::WarningKind::ThinParts), "{:?}", run.mesher.warnings());
}
