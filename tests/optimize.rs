//! Mesh optimization (issue 12): after every stage (Lloyd, ODT, perturb, exude) the output is
//! a valid complex (`Complex::sanity_check`), each subdomain's boundary is a closed manifold
//! with the same Euler characteristic and components, every boundary vertex lies on the
//! surface within the oracle's error bound, subdomain volumes stay within 1%, the smallest
//! dihedral angle never goes down, and corners/curve vertices (and their feature edges and
//! weights) stay as they were, on a synthetic curve and on parts meshed with their sharp
//! features (a box, a cylinder, fandisk: feature edges stay boundary edges of the mesh); the
//! same seed gives the same mesh. Everything is measured by
//! the independent checker (tests/common/checker.rs) on the extracted mesh. Meshes are small
//! so that the file runs in seconds in the test profile.
#![cfg(not(target_arch = "wasm32"))]

#[path = "common/checker.rs"]
mod checker;
#[path = "common/hausdorff.rs"]
mod hausdorff;
#[path = "common/shapes.rs"]
mod shapes;
#[path = "common/support.rs"]
mod support;

use checker::*;
use delmesh::complex::{Complex, DIM_CURVE, DIM_SURFACE};
use delmesh::criteria::Criteria;
use delmesh::domain::implicit::builtin;
use delmesh::domain::Domain;
use delmesh::geometry::DVec3;
use delmesh::mesh::Mesh;
use delmesh::optimize::{OptimizeOptions, Optimizer, Stage, StageOptions, StageStats, StopReason, DEFAULT_MAX_ITERATIONS, MAX_SLIVER_BOUND};
use delmesh::refine::{MeshOptions, Mesher, Phase};
use delmesh::VertexId;
use shapes::{boxed, cylinder, read_off};
use std::collections::BTreeMap;
use support::{criteria, ok};

/// Bisection precision of the built-in shapes (relative error 1e-3 of the radius 2).
const BISECTION: f64 = 2e-3 + 1e-9;

/// Refines `domain` to the end and returns the complex and the domain.
fn refine(domain: Box<dyn Domain>, c: &Criteria, seed: u64) -> (Complex, Box<dyn Domain>) {
    let mut m = Mesher::new(domain, c.clone(), MeshOptions { seed, ..Default::default() }).unwrap();
    let p = m.run().unwrap_or_else(|e| panic!("refinement failed: {e}"));
    assert_eq!(p.phase, Phase::Done);
    let (cx, d) = m.into_parts();
    (cx.expect("a complex"), d)
}

/// What the checks compare between stages.
#[derive(Clone, Debug)]
struct Snapshot {
    mesh: Mesh,
    /// Subdomain -> (Euler characteristic, components) of its boundary, when it is a
    /// closed manifold (after refinement it may not be, in thin parts of an image).
    topology: BTreeMap<i32, Option<(i64, usize)>>,
    /// Subdomain -> (Euler characteristic V - E + F, edges not shared by exactly two
    /// oppositely oriented triangles) of its boundary.
    euler: BTreeMap<i32, (i64, usize)>,
    /// The side pairs of the triangles.
    pairs: Vec<(i32, i32)>,
    volumes: BTreeMap<i32, f64>,
    min_dihedral: f64,
}

fn snapshot(cx: &Complex) -> Snapshot {
    let mesh = Mesh::from_complex(cx);
    ok(check_structure(&mesh), "structure");
    // Each subdomain's whole boundary (every triangle with it on one side) is a closed
    // manifold.
    let mut topology = BTreeMap::new();
    let mut euler = BTreeMap::new();
    let labels: Vec<i32> = mesh.subdomains();
    for &l in &labels {
        let t: Vec<[u32; 3]> = tris(&mesh)
            .enumerate()
            .filter(|&(k, _)| {
                let s = sides(&mesh, k);
                s.0 == l || s.1 == l
            })
            .map(|(k, t)| if sides(&mesh, k).0 == l { t } else { [t[0], t[2], t[1]] })
            .collect();
        topology.insert(l, check_closed_manifold(&t).ok().map(|topo| (topo.euler, topo.components)));
        euler.insert(l, euler_and_bad_edges(&t));
    }
    let pairs = side_pairs(&mesh).into_keys().collect();
    let volumes = volumes(&mesh);
    let (lo, _) = dihedral_range(&mesh);
    Snapshot { mesh, topology, euler, pairs, volumes, min_dihedral: lo }
}

/// V - E + F of a triangle set, and the number of its edges that are not shared by exactly
/// two triangles traversing them in opposite directions.
fn euler_and_bad_edges(t: &[[u32; 3]]) -> (i64, usize) {
    let mut verts = std::collections::BTreeSet::new();
    let mut edges: BTreeMap<(u32, u32), (u32, u32)> = BTreeMap::new();
    for f in t {
        for i in 0..3 {
            let (a, b) = (f[i], f[(i + 1) % 3]);
            verts.insert(a);
            let e = edges.entry((a.min(b), a.max(b))).or_insert((0, 0));
            if a < b {
                e.0 += 1;
            } else {
                e.1 += 1;
            }
        }
    }
    let bad = edges.values().filter(|&&(x, y)| (x, y) != (1, 1)).count();
    (verts.len() as i64 - edges.len() as i64 + t.len() as i64, bad)
}

/// The fixed vertices (id, position, weight) and the feature edges (with their polyline).
type Features = (Vec<(u32, DVec3, f64)>, Vec<((u32, u32), i32)>);

/// The fixed vertices' positions and weights, and the feature edges.
fn features_of(cx: &Complex) -> Features {
    let tri = cx.triangulation();
    let fixed = tri
        .vertices()
        .filter(|&v| cx.vertex_dimension(v.0) <= DIM_CURVE)
        .map(|v| (v.0, tri.point(v), tri.weight(v)))
        .collect();
    (fixed, cx.feature_edges_sorted())
}

/// Runs `opts` stage by stage on the complex, checking everything after each stage against
/// the state before it. `dist` is the distance to the surface (for boundary vertices) and
/// `tol` its bound. Returns the final snapshot and the stage statistics.
fn optimize_checked(
    cx: &mut Complex,
    domain: &dyn Domain,
    c: &Criteria,
    opts: &OptimizeOptions,
    dist: Option<&dyn Fn(V3) -> f64>,
    tol: f64,
    budget: usize,
) -> (Snapshot, Vec<StageStats>) {
    ok(cx.sanity_check(domain, true), "complex after refinement");
    let mut before = snapshot(cx);
    let feats = features_of(cx);
    let mut o = Optimizer::new(opts, Some(c)).unwrap();
    let mut index = 0;
    let stages = opts.stages();
    loop {
        let p = o.step(cx, domain, budget).unwrap_or_else(|e| panic!("optimization failed: {e}"));
        if p.stage_index == index && !p.done {
            continue;
        }
        // A stage finished.
        let stage = stages[index].0.name();
        ok(cx.sanity_check(domain, true), &format!("complex after {stage}"));
        let after = snapshot(cx);
        for (l, t0) in &before.topology {
            if t0.is_some() {
                assert_eq!(after.topology[l], *t0, "{stage}: subdomain {l}'s boundary is no longer the same closed manifold");
            }
            let ((e0, b0), (e1, b1)) = (before.euler[l], after.euler[l]);
            assert_eq!(e1, e0, "{stage}: Euler characteristic of subdomain {l}'s boundary changed");
            assert!(b1 <= b0, "{stage}: subdomain {l}'s boundary has {b1} non-manifold edges, {b0} before");
        }
        assert_eq!(after.pairs, before.pairs, "{stage}: the side pairs changed");
        for (l, v0) in &before.volumes {
            let v1 = after.volumes.get(l).copied().unwrap_or(0.0);
            assert!((v1 - v0).abs() <= 0.01 * v0.abs(), "{stage}: volume of subdomain {l} went from {v0} to {v1}");
        }
        assert!(
            after.min_dihedral >= before.min_dihedral - 1e-9,
            "{stage} lowered the smallest dihedral angle from {} to {}",
            before.min_dihedral,
            after.min_dihedral
        );
        if let Some(d) = dist {
            ok(check_vertices_on_surface(&after.mesh, d, tol), &format!("{stage}: boundary vertices on the surface"));
        }
        assert_eq!(features_of(cx), feats, "{stage}: a fixed vertex, its weight or a feature edge changed");
        let st = o.stats()[index];
        assert!(
            (st.min_dihedral_after - after.min_dihedral).abs() < 1e-6,
            "{stage}: reported min dihedral {} vs measured {}",
            st.min_dihedral_after,
            after.min_dihedral
        );
        assert!((st.min_dihedral_before - before.min_dihedral).abs() < 1e-6);
        before = after;
        index = p.stage_index;
        if p.done {
            break;
        }
    }
    assert_eq!(o.stats().len(), stages.len());
    (before, o.stats().to_vec())
}

fn sphere_distance(p: V3) -> f64 {
    (norm(p) - 1.0).abs()
}

fn torus_distance(p: V3) -> f64 {
    let rho = (p[0] * p[0] + p[1] * p[1]).sqrt();
    (((rho - 1.0) * (rho - 1.0) + p[2] * p[2]).sqrt() - 0.4).abs()
}

fn nested_distance(p: V3) -> f64 {
    (norm(p) - 1.0).abs().min((norm(p) - 0.5).abs())
}

fn all_stages(iterations: usize) -> OptimizeOptions {
    let global = StageOptions { max_iterations: iterations, ..Default::default() };
    OptimizeOptions { lloyd: Some(global), odt: Some(global), ..Default::default() }
}

// ----- the default pipeline --------------------------------------------------------------

#[test]
fn default_stages_are_perturb_then_exude() {
    let o = OptimizeOptions::default();
    let s: Vec<Stage> = o.stages().into_iter().map(|s| s.0).collect();
    assert_eq!(s, vec![Stage::Perturb, Stage::Exude]);
    let s: Vec<Stage> = all_stages(1).stages().into_iter().map(|s| s.0).collect();
    assert_eq!(s, vec![Stage::Lloyd, Stage::Odt, Stage::Perturb, Stage::Exude]);
}

#[test]
fn sphere_every_stage_keeps_the_complex_valid() {
    let c = criteria(30.0, 0.12, 0.02, 2.0, 0.12);
    let (mut cx, d) = refine(builtin("sphere", None).unwrap(), &c, 0);
    let start = snapshot(&cx).min_dihedral;
    let (end, stats) = optimize_checked(&mut cx, d.as_ref(), &c, &all_stages(3), Some(&sphere_distance), BISECTION, 64);
    // The stages did something: the sliver stages lift the smallest angle far above the
    // refinement's (a fraction of a degree to a few degrees).
    assert!(start < 5.0, "refinement left {start} degrees");
    assert!(end.min_dihedral > 15.0, "optimized smallest dihedral angle {}", end.min_dihedral);
    let perturb = stats.iter().find(|s| s.stage == Stage::Perturb).unwrap();
    assert!(perturb.vertices_moved > 0 && perturb.moves >= perturb.vertices_moved);
    // New boundary triangles still meet the facet angle bound.
    ok(check_facet_angles(&end.mesh, 30.0).map(|_| ()), "facet angles after optimization");
    for s in &stats[..2] {
        assert!(s.iterations >= 1 && s.iterations <= 3, "{:?}: {} iterations", s.stage, s.iterations);
    }
}

#[test]
fn torus_every_stage_keeps_its_genus() {
    let c = criteria(30.0, 0.12, 0.02, 2.0, 0.12);
    let (mut cx, d) = refine(builtin("torus", None).unwrap(), &c, 1);
    let before = snapshot(&cx);
    assert_eq!(before.topology[&1], Some((0, 1)), "refinement gave a torus");
    let (end, _) = optimize_checked(&mut cx, d.as_ref(), &c, &all_stages(2), Some(&torus_distance), BISECTION, 64);
    assert_eq!(end.topology[&1], Some((0, 1)));
}

#[test]
fn nested_spheres_keep_interface_and_volumes() {
    let c = criteria(30.0, 0.12, 0.02, 2.0, 0.12);
    let (mut cx, d) = refine(builtin("nested_spheres", None).unwrap(), &c, 0);
    let (end, _) = optimize_checked(&mut cx, d.as_ref(), &c, &all_stages(2), Some(&nested_distance), BISECTION, 64);
    assert_eq!(end.mesh.subdomains(), vec![1, 2]);
    assert!(end.min_dihedral > 10.0, "{}", end.min_dihedral);
}

// ----- features: corners and curves do not move ------------------------------------------

/// Marks a chain of surface vertices as a curve (dimension 1) with feature edges between
/// consecutive ones and protecting-ball weights, as the sharp-feature initialisation does.
fn synthetic_curve(cx: &mut Complex, d: &dyn Domain, len: usize) -> Vec<u32> {
    let tri = cx.triangulation();
    // Surface edges (of Del|S facets), by vertex.
    let mut adj: BTreeMap<u32, Vec<u32>> = BTreeMap::new();
    let mut ids: Vec<u32> = cx.facet_ids().collect();
    ids.sort_unstable();
    for id in ids {
        let k = cx.facet(id).key;
        for (a, b) in [(k[0], k[1]), (k[1], k[2]), (k[0], k[2])] {
            adj.entry(a).or_default().push(b);
            adj.entry(b).or_default().push(a);
        }
    }
    let start = *adj.keys().next().unwrap();
    let mut chain = vec![start];
    let mut dir: Option<DVec3> = None;
    while chain.len() < len {
        let cur = *chain.last().unwrap();
        let p = tri.point(VertexId(cur));
        let next = adj[&cur]
            .iter()
            .copied()
            .filter(|u| !chain.contains(u))
            .max_by(|&a, &b| {
                let s = |u: u32| {
                    let e = (tri.point(VertexId(u)) - p).normalize();
                    dir.map_or(-(u as f64), |d| e.dot(d))
                };
                s(a).total_cmp(&s(b))
            })
            .expect("a next surface vertex");
        dir = Some((tri.point(VertexId(next)) - p).normalize());
        chain.push(next);
    }
    // Protecting balls: a third of the shortest edge at each curve vertex.
    let mut weights = Vec::new();
    for &v in &chain {
        let adj = cx.triangulation_mut().adjacent_vertices(VertexId(v)).unwrap();
        let tri = cx.triangulation();
        let l = adj.iter().map(|&u| (tri.point(u) - tri.point(VertexId(v))).length()).fold(f64::INFINITY, f64::min);
        weights.push((v, (l / 3.0) * (l / 3.0)));
    }
    for (v, w) in weights {
        cx.triangulation_mut().set_weight(VertexId(v), w).unwrap();
    }
    cx.update(d).unwrap();
    for (k, &v) in chain.iter().enumerate() {
        cx.set_vertex_dimension(v, DIM_CURVE, 0);
        if k > 0 {
            cx.add_feature_edge(chain[k - 1], v, 0);
        }
    }
    chain
}

#[test]
fn curve_vertices_feature_edges_and_weights_stay() {
    let c = criteria(30.0, 0.12, 0.02, 2.0, 0.12);
    let (mut cx, d) = refine(builtin("sphere", None).unwrap(), &c, 2);
    let chain = synthetic_curve(&mut cx, d.as_ref(), 10);
    assert_eq!(cx.num_feature_edges(), 9);
    assert!(chain.iter().all(|&v| cx.vertex_dimension(v) == DIM_CURVE));
    let (end, _) = optimize_checked(&mut cx, d.as_ref(), &c, &all_stages(2), Some(&sphere_distance), BISECTION, 64);
    assert!(end.min_dihedral > 5.0);
    // Every other vertex keeps out of the protecting balls.
    let tri = cx.triangulation();
    for &v in &chain {
        let (p, w) = (tri.point(VertexId(v)), tri.weight(VertexId(v)));
        for u in tri.vertices() {
            if u.0 != v && cx.vertex_dimension(u.0) >= DIM_SURFACE {
                let d2 = (tri.point(u) - p).length_squared();
                assert!(d2 - w - tri.weight(u) >= 0.0, "vertex {} is inside the protecting ball of {v}", u.0);
            }
        }
    }
}

// ----- other domains ---------------------------------------------------------------------

fn data(name: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data").join(name)
}

#[test]
fn polyhedral_elephant_default_stages() {
    use delmesh::domain::polyhedral::PolyhedralDomain;
    use delmesh::io::readers::read_surface;
    let bytes = std::fs::read(data("elephant.off")).unwrap();
    let input = read_surface(&bytes, None).unwrap();
    let tris: Vec<[V3; 3]> = input
        .triangles
        .iter()
        .map(|t| t.map(|i| { let p = input.vertices[i as usize]; [p.x, p.y, p.z] }))
        .collect();
    let surface = hausdorff::TriangleSet::new(tris);
    let domain = PolyhedralDomain::new(input, false, "elephant.off").unwrap();
    let c = criteria(25.0, 0.03, 0.004, 3.0, 0.03);
    let (mut cx, d) = refine(Box::new(domain), &c, 0);
    let dist = |p: V3| surface.distance(p);
    let (end, _) = optimize_checked(&mut cx, d.as_ref(), &c, &OptimizeOptions::default(), Some(&dist), 1e-9, 64);
    assert!(end.min_dihedral > 5.0, "{}", end.min_dihedral);
}

#[test]
fn labeled_image_liver_default_stages() {
    use delmesh::domain::image::{labeled_image_domain, LabelInterpolation};
    use delmesh::domain::labeled::DEFAULT_RELATIVE_ERROR;
    use delmesh::io::readers::read_image;
    let bytes = std::fs::read(data("liver.inr.gz")).unwrap();
    let img = read_image(&bytes, None).unwrap();
    let d = labeled_image_domain(std::sync::Arc::new(img), LabelInterpolation::Smooth, DEFAULT_RELATIVE_ERROR, "liver").unwrap();
    let c = criteria(30.0, 5.0, 2.0, 3.0, 5.0);
    let (mut cx, d) = refine(d, &c, 0);
    let (end, _) = optimize_checked(&mut cx, d.as_ref(), &c, &OptimizeOptions::default(), None, 0.0, 64);
    assert!(end.min_dihedral > 5.0, "{}", end.min_dihedral);
}

// ----- sharp features (--features): corners, curves, protecting balls and feature edges stay

/// Refines a polyhedral part with its sharp features detected at 60 degrees (as `--features`),
/// then runs `opts` with every check of `optimize_checked` (boundary vertices exactly on the
/// input surface), and checks the feature edges after every stage as edges of the boundary.
/// Returns the refined and optimized snapshots.
fn optimize_part(name: &str, m: delmesh::model::TriangleMesh, edge: f64, size: f64, dist: f64, opts: &OptimizeOptions) -> (Snapshot, Snapshot) {
    let (before, after, _) = optimize_part_stats(name, m, edge, size, dist, opts);
    (before, after)
}

/// [`optimize_part`] with the stage statistics.
fn optimize_part_stats(
    name: &str,
    m: delmesh::model::TriangleMesh,
    edge: f64,
    size: f64,
    dist: f64,
    opts: &OptimizeOptions,
) -> (Snapshot, Snapshot, Vec<StageStats>) {
    use delmesh::domain::polyhedral::PolyhedralDomain;
    let tris: Vec<[V3; 3]> = m.triangles.iter().map(|t| t.map(|i| m.vertices[i as usize].to_array())).collect();
    let surface = hausdorff::TriangleSet::new(tris);
    let mut d = PolyhedralDomain::new(m, false, name).unwrap();
    let g = d.detect_features(60.0);
    let c = support::feature_criteria(edge, size, dist);
    let mut mesher = Mesher::new(Box::new(d), c.clone(), MeshOptions { features: Some(g), ..Default::default() }).unwrap();
    assert_eq!(mesher.run().unwrap().phase, Phase::Done);
    let (cx, d) = mesher.into_parts();
    let mut cx = cx.unwrap();
    let before = snapshot(&cx);
    let corners = before.mesh.num_corners();
    assert!(before.mesh.num_feature_edges() > 0, "{name}: no feature edges to keep");
    assert_feature_edges_on_boundary(name, &before.mesh);
    let dist = |p: V3| surface.distance(p);
    let (after, stats) = optimize_checked(&mut cx, d.as_ref(), &c, opts, Some(&dist), 1e-9, 64);
    // optimize_checked compared the fixed vertices, their weights and the feature edge list
    // after each stage; the extracted mesh still has every feature edge as a boundary edge.
    assert_eq!(after.mesh.num_corners(), corners, "{name}: corners");
    assert_eq!(after.mesh.num_feature_edges(), before.mesh.num_feature_edges(), "{name}: feature edges in the mesh");
    assert_feature_edges_on_boundary(name, &after.mesh);
    (before, after, stats)
}

/// Every feature edge of `mesh` is an edge of a boundary triangle, between vertices of
/// dimension 0 or 1.
fn assert_feature_edges_on_boundary(name: &str, mesh: &Mesh) {
    let mut edges = std::collections::BTreeSet::new();
    for t in tris(mesh) {
        for i in 0..3 {
            let (a, b) = (t[i], t[(i + 1) % 3]);
            edges.insert((a.min(b), a.max(b)));
        }
    }
    for e in mesh.feature_edges.chunks(2) {
        assert!(edges.contains(&(e[0].min(e[1]), e[0].max(e[1]))), "{name}: feature edge {e:?} is no boundary edge");
        for &v in e {
            assert!(mesh.vertex_dimensions[v as usize] <= 1, "{name}: feature edge {e:?} has vertex {v} of dimension {}", mesh.vertex_dimensions[v as usize]);
        }
    }
}

#[test]
fn box_with_features_every_stage_keeps_corners_and_creases() {
    let (before, after) = optimize_part("box", boxed(1.0, 0.7, 0.5), 0.1, 0.1, 0.01, &all_stages(2));
    assert_eq!(after.mesh.num_corners(), 8);
    assert!(before.min_dihedral < 5.0, "refinement left {} degrees", before.min_dihedral);
    assert!(after.min_dihedral > 10.0, "optimized smallest dihedral angle {}", after.min_dihedral);
}

#[test]
fn fandisk_with_features_default_stages() {
    let m = read_off(data("fandisk.off"));
    let (before, after) = optimize_part("fandisk", m, 0.025, 0.05, 0.005, &OptimizeOptions::default());
    assert!(after.min_dihedral > before.min_dihedral + 5.0, "{} -> {}", before.min_dihedral, after.min_dihedral);
    assert!(after.min_dihedral > 10.0, "optimized smallest dihedral angle {}", after.min_dihedral);
}

#[test]
fn cylinder_with_features_global_and_sliver_stages() {
    let (before, after) = optimize_part("cylinder", cylinder(0.5, 1.0, 48), 0.08, 0.08, 0.005, &all_stages(2));
    assert_eq!(after.mesh.num_corners(), 0);
    assert!(after.min_dihedral > before.min_dihedral + 5.0, "{} -> {}", before.min_dihedral, after.min_dihedral);
}

// ----- determinism -----------------------------------------------------------------------

fn optimized_sphere(seed: u64, budget: usize) -> Mesh {
    let c = criteria(30.0, 0.12, 0.02, 2.0, 0.12);
    let (mut cx, d) = refine(builtin("sphere", None).unwrap(), &c, seed);
    let opts = OptimizeOptions { seed, ..all_stages(2) };
    let mut o = Optimizer::new(&opts, Some(&c)).unwrap();
    while !o.step(&mut cx, d.as_ref(), budget).unwrap().done {}
    Mesh::from_complex(&cx)
}

#[test]
fn same_seed_same_mesh_whatever_the_step_size() {
    let a = optimized_sphere(5, 1);
    let b = optimized_sphere(5, 1000);
    ok(identical(&a, &b), "same seed, different step budgets");
    let c = optimized_sphere(5, 37);
    ok(identical(&a, &c), "same seed, again");
}

#[test]
fn a_time_limit_stops_a_stage_with_a_valid_mesh() {
    let c = criteria(30.0, 0.08, 0.02, 2.0, 0.08);
    let (mut cx, d) = refine(builtin("sphere", None).unwrap(), &c, 0);
    let quick = StageOptions { time_limit: 1e-6, ..Default::default() };
    let opts = OptimizeOptions { perturb: Some(quick), exude: Some(quick), ..OptimizeOptions::none() };
    let (_, stats) = optimize_checked(&mut cx, d.as_ref(), &c, &opts, Some(&sphere_distance), BISECTION, 16);
    for s in stats {
        assert_eq!(s.stop, Some(delmesh::optimize::StopReason::TimeLimit), "{:?}", s.stage);
    }
}

#[test]
fn global_stages_without_limits_stop_by_convergence() {
    // No iteration or time limit: ODT and Lloyd must stop on their own (the largest moves of
    // an iteration below the convergence fraction), with a valid mesh.
    let c = criteria(30.0, 0.2, 0.01, 2.0, 0.2);
    let (mut cx, d) = refine(builtin("torus", None).unwrap(), &c, 0);
    let free = StageOptions::default();
    let opts = OptimizeOptions { lloyd: Some(free), odt: Some(free), perturb: None, exude: None, seed: 0 };
    let (_, stats) = optimize_checked(&mut cx, d.as_ref(), &c, &opts, Some(&torus_distance), BISECTION, 256);
    for s in stats {
        assert_eq!(s.stop, Some(delmesh::optimize::StopReason::Converged), "{:?}", s.stage);
        assert!(s.iterations > 1, "{:?}: {} iterations", s.stage, s.iterations);
    }
}

#[test]
fn surface_only_complexes_are_left_alone() {
    let c = criteria(30.0, 0.12, 0.02, 2.0, 0.12);
    let mut m = Mesher::new(builtin("sphere", None).unwrap(), c.clone(), MeshOptions { surface_only: true, ..Default::default() }).unwrap();
    m.run().unwrap();
    let before = m.mesh();
    let (cx, d) = m.into_parts();
    let mut cx = cx.unwrap();
    let mut o = Optimizer::new(&OptimizeOptions::default(), Some(&c)).unwrap();
    o.run(&mut cx, d.as_ref()).unwrap();
    ok(identical(&before, &Mesh::from_complex(&cx)), "surface mesh unchanged");
    assert!(o.stats().iter().all(|s| s.moves == 0));
}

#[test]
fn invalid_stage_options_are_errors() {
    let bad = StageOptions { sliver_bound: 95.0, ..Default::default() };
    let e = Optimizer::new(&OptimizeOptions { perturb: Some(bad), ..Default::default() }, None).err().unwrap();
    assert!(e.to_string().contains("sliver bound"), "{e}");
    let bad = StageOptions { time_limit: -1.0, ..Default::default() };
    assert!(Optimizer::new(&OptimizeOptions { exude: Some(bad), ..Default::default() }, None).is_err());
}

// ----- the command line ------------------------------------------------------------------

fn cli(args: &[&str]) -> std::process::Output {
    support::delmesh(args)
}

const COARSE_FLAGS: [&str; 10] = [
    "--facet-angle",
    "30",
    "--facet-size",
    "0.12",
    "--facet-distance",
    "0.02",
    "--cell-radius-edge-ratio",
    "2",
    "--cell-size",
    "0.12",
];

fn stage_names(j: &Json) -> Vec<String> {
    match j.get("stages") {
        Some(Json::Arr(a)) => a
            .iter()
            .map(|s| match s.get("stage") {
                Some(Json::Str(x)) => x.clone(),
                other => panic!("stage name {other:?}"),
            })
            .collect(),
        other => panic!("stages: {other:?}"),
    }
}

fn stats_of(args: &[&str]) -> Json {
    let mut a = vec!["mesh", "--implicit", "sphere", "--stats"];
    a.extend_from_slice(&COARSE_FLAGS);
    a.extend_from_slice(args);
    let o = cli(&a);
    assert!(o.status.success(), "{a:?}: exit {:?}: {}", o.status.code(), support::text(&o.stderr));
    let out = support::text(&o.stdout);
    ok(Json::parse(out.trim()), "the --stats line")
}

#[test]
fn cli_stage_flags_choose_the_stages() {
    let j = stats_of(&[]);
    assert_eq!(stage_names(&j), vec!["perturb", "exude"]);
    let t = j.get("time_s").unwrap();
    assert!(t.get("perturb").is_some() && t.get("exude").is_some() && t.get("odt").is_none());
    let j = stats_of(&["--no-perturb", "--no-exude"]);
    assert!(stage_names(&j).is_empty());
    assert_eq!(j.n("optimize_s"), 0.0);
    let j = stats_of(&["--odt", "--lloyd", "--max-iterations", "2", "--no-exude"]);
    assert_eq!(stage_names(&j), vec!["lloyd", "odt", "perturb"]);
    let j = stats_of(&["--no-exude", "--optimize-time-limit", "0.000001"]);
    match j.get("stages") {
        Some(Json::Arr(a)) => assert!(matches!(a[0].get("stop"), Some(Json::Str(s)) if s == "time_limit"), "{:?}", a[0]),
        other => panic!("{other:?}"),
    }
    let j = stats_of(&["--no-exude", "--sliver-bound", "12"]);
    match j.get("stages") {
        Some(Json::Arr(a)) => assert!(a[0].n("min_dihedral_after") >= 12.0, "{:?}", a[0]),
        other => panic!("{other:?}"),
    }
}

#[test]
fn cli_bad_optimization_flags_are_usage_errors() {
    for bad in [
        &["--sliver-bound", "95"][..],
        &["--sliver-bound", "x"],
        &["--max-iterations", "-1"],
        &["--convergence", "-0.5"],
        &["--freeze-bound", "nan"],
        &["--optimize-time-limit", "0"],
        &["--odt", "--max-iterations"],
    ] {
        let mut a = vec!["mesh", "--implicit", "sphere"];
        a.extend_from_slice(bad);
        let o = cli(&a);
        assert_eq!(o.status.code(), Some(2), "{a:?}");
        let e = support::text(&o.stderr);
        assert_eq!(e.lines().count(), 1, "{a:?}: {e}");
        assert!(e.starts_with("delmesh: error: --"), "{a:?}: {e}");
    }
}

// ----- every stage ends on its own (issue 22) ---------------------------------------------

/// Lloyd then ODT with their default parameters (no iteration or time limit given).
fn smoothing_only() -> OptimizeOptions {
    OptimizeOptions { lloyd: Some(StageOptions::default()), odt: Some(StageOptions::default()), perturb: None, exude: None, seed: 0 }
}

/// Both global stages stopped by their convergence rule (not by the iteration cap), after at
/// least one iteration, and without lowering the smallest angle.
fn assert_smoothing_converged(name: &str, stats: &[StageStats]) {
    assert_eq!(stats.len(), 2, "{name}");
    for s in stats {
        assert_eq!(s.stop, Some(StopReason::Converged), "{name} {:?}: {s:?}", s.stage);
        assert!(s.iterations >= 1 && s.iterations < DEFAULT_MAX_ITERATIONS, "{name} {:?}: {} iterations", s.stage, s.iterations);
        assert!(s.min_dihedral_after >= s.min_dihedral_before, "{name} {:?}: {s:?}", s.stage);
    }
}

/// Wrong on main: ODT alone with default parameters never ended on the sphere (its surface
/// vertices kept moving 0.13 of their edge per iteration, above the 0.02 convergence).
#[test]
fn sphere_odt_and_lloyd_stop_by_themselves() {
    let c = criteria(30.0, 0.1, 0.025, 2.0, 0.1);
    let (mut cx, d) = refine(builtin("sphere", None).unwrap(), &c, 0);
    let (_, stats) = optimize_checked(&mut cx, d.as_ref(), &c, &smoothing_only(), Some(&sphere_distance), BISECTION, 256);
    assert_smoothing_converged("sphere", &stats);
}

#[test]
fn elephant_odt_and_lloyd_stop_by_themselves() {
    use delmesh::domain::polyhedral::PolyhedralDomain;
    use delmesh::io::readers::read_surface;
    let bytes = std::fs::read(data("elephant.off")).unwrap();
    let input = read_surface(&bytes, None).unwrap();
    let domain = PolyhedralDomain::new(input, false, "elephant.off").unwrap();
    let c = criteria(25.0, 0.03, 0.004, 3.0, 0.03);
    let (mut cx, d) = refine(Box::new(domain), &c, 0);
    let (_, stats) = optimize_checked(&mut cx, d.as_ref(), &c, &smoothing_only(), None, 0.0, 256);
    assert_smoothing_converged("elephant", &stats);
}

#[test]
fn fandisk_with_features_odt_and_lloyd_stop_by_themselves() {
    let m = read_off(data("fandisk.off"));
    let (_, _, stats) = optimize_part_stats("fandisk", m, 0.025, 0.05, 0.005, &smoothing_only());
    assert_smoothing_converged("fandisk", &stats);
}

/// Wrong on main: `max_iterations: 0` meant "no limit" and ODT never ended; it now runs no
/// iteration.
#[test]
fn zero_iterations_run_no_iteration() {
    let c = criteria(30.0, 0.2, 0.02, 2.0, 0.2);
    let (mut cx, d) = refine(builtin("sphere", None).unwrap(), &c, 0);
    let before = Mesh::from_complex(&cx);
    let none = StageOptions { max_iterations: 0, ..Default::default() };
    let opts = OptimizeOptions { odt: Some(none), lloyd: Some(none), perturb: None, exude: None, seed: 0 };
    let mut o = Optimizer::new(&opts, Some(&c)).unwrap();
    o.run(&mut cx, d.as_ref()).unwrap();
    for s in o.stats() {
        assert_eq!((s.iterations, s.moves, s.stop), (0, 0, Some(StopReason::MaxIterations)), "{s:?}");
    }
    ok(identical(&before, &Mesh::from_complex(&cx)), "mesh unchanged");
    // The default is the cap.
    assert_eq!(StageOptions::default().max_iterations, DEFAULT_MAX_ITERATIONS);
}

/// Wrong on main: `--sliver-bound 70` was accepted and the perturber never ended (every cell
/// of the mesh below the bound, round after round).
#[test]
fn sliver_bounds_out_of_reach_are_refused() {
    for b in [60.5, 70.0, 70.6, 89.0] {
        let bad = StageOptions { sliver_bound: b, ..Default::default() };
        for opts in [OptimizeOptions { perturb: Some(bad), ..Default::default() }, OptimizeOptions { exude: Some(bad), ..Default::default() }] {
            let e = Optimizer::new(&opts, None).err().unwrap_or_else(|| panic!("sliver bound {b} accepted"));
            assert!(e.to_string().contains("sliver bound") && e.to_string().contains("60"), "{e}");
        }
    }
    let fine = StageOptions { sliver_bound: MAX_SLIVER_BOUND, ..Default::default() };
    assert!(Optimizer::new(&OptimizeOptions { perturb: Some(fine), ..Default::default() }, None).is_ok());
    // The command line refuses it before meshing (a mesh this fine would take minutes).
    let o = cli(&["mesh", "--implicit", "sphere", "--facet-size", "0.005", "--cell-size", "0.005", "--sliver-bound", "70"]);
    assert_eq!(o.status.code(), Some(2));
    let e = support::text(&o.stderr);
    assert!(e.starts_with("delmesh: error: --sliver-bound") && e.contains("60"), "{e}");
}

/// `--stats` says whether the mesh is still a Delaunay (regular) triangulation, and how many
/// of its angles below 10 degrees are in cells with a protected vertex (corners and curve
/// vertices never move): all of them are counted in `dihedral_lt_10`, and on a part with
/// features before optimization some are there (fandisk at this size: 160 of 451).
#[test]
fn cli_stats_say_delaunay_and_fixed_slivers() {
    let j = stats_of(&[]);
    assert!(matches!(j.get("delaunay"), Some(Json::Bool(true))), "{j:?}");
    assert_eq!(j.n("fixed_slivers"), 0.0, "no protected vertex on the sphere");
    let fandisk = data("fandisk.off");
    let mut a = vec!["mesh", "--input", fandisk.to_str().unwrap(), "--features", "--edge-size", "0.025", "--stats"];
    a.extend_from_slice(&["--facet-angle", "25", "--facet-size", "0.05", "--facet-distance", "0.005", "--cell-radius-edge-ratio", "3", "--cell-size", "0.05"]);
    for extra in [&["--no-perturb", "--no-exude"][..], &[]] {
        let mut a = a.clone();
        a.extend_from_slice(extra);
        let o = cli(&a);
        assert!(o.status.success(), "{}", support::text(&o.stderr));
        let j = ok(Json::parse(support::text(&o.stdout).trim()), "the --stats line");
        assert!(matches!(j.get("delaunay"), Some(Json::Bool(true))), "{j:?}");
        let (fixed, lt10) = (j.n("fixed_slivers"), j.n("dihedral_lt_10"));
        assert!(fixed <= lt10, "{fixed} fixed of {lt10}");
        if extra.is_empty() {
            // After optimization what is left below 10 degrees is near protected vertices.
            assert_eq!(fixed, lt10, "{j:?}");
        } else {
            assert!(fixed > 0.0 && fixed < lt10, "{fixed} fixed of {lt10}");
        }
    }
}

/// Wrong on main: a sliver bound far above what the moves reach kept every round working on
/// every cell, round after round (hours even on a small mesh). Rounds now end after a few
/// times the cells they started with, and a stage with a bound also stops after rounds that
/// do not raise the smallest angle.
#[test]
fn a_sliver_bound_far_above_reach_ends() {
    let c = criteria(30.0, 0.4, 0.04, 2.0, 0.4);
    let (mut cx, d) = refine(builtin("sphere", None).unwrap(), &c, 0);
    let high = StageOptions { sliver_bound: MAX_SLIVER_BOUND, ..Default::default() };
    let opts = OptimizeOptions { perturb: Some(high), exude: Some(high), ..OptimizeOptions::none() };
    let (end, stats) = optimize_checked(&mut cx, d.as_ref(), &c, &opts, Some(&sphere_distance), BISECTION, 64);
    for s in &stats {
        assert_eq!(s.stop, Some(StopReason::Done), "{s:?}");
    }
    assert!(end.min_dihedral < MAX_SLIVER_BOUND && end.min_dihedral > 15.0, "{}", end.min_dihedral);
}
