//! Mesh generation tests (issue 3): every mesh is checked by the independent checker in
//! tests/common/checker.rs (its own vector math and readers, nothing from delmesh's geometry),
//! the writers are read back by meshio and by the checker's own reader, and the `delmesh`
//! binary is run for its flags, exit codes and `--stats` lines.
//!
//! Sizes are chosen so that the whole file runs in well under a minute in the (optimised)
//! test profile; the sphere at facet_size 0.05 is the reference case of the issue.
#![cfg(not(target_arch = "wasm32"))]

#[path = "common/checker.rs"]
mod checker;
#[path = "common/support.rs"]
mod support;

use checker::*;
use support::{criteria, delmesh, ok, scratch, text, text_of, written};
use delmesh::criteria::{Criteria, SizingField};
use delmesh::domain::implicit::{builtin, implicit_domain};
use delmesh::domain::labeled::Bounds as DomainBounds;
use delmesh::geometry::DVec3;
use delmesh::mesh::Mesh;
use delmesh::refine::{MeshError, MeshOptions, Mesher, Phase};
use std::f64::consts::PI;
use std::process::{Command, Output};

// ----- helpers ---------------------------------------------------------------------------


fn bounds_of(c: &Criteria) -> Bounds {
    Bounds {
        facet_angle: c.facet_angle,
        facet_size: c.facet_size.as_ref().and_then(|s| s.min_constant()),
        cell_radius_edge_ratio: c.cell_radius_edge_ratio,
        cell_size: c.cell_size.as_ref().and_then(|s| s.min_constant()),
    }
}

fn mesher(shape: &str, c: Criteria, o: MeshOptions) -> Mesher {
    Mesher::new(builtin(shape, None).unwrap(), c, o).unwrap()
}

/// Runs a built-in shape to the end; returns the mesher (for validate/summary) and the mesh.
fn run(shape: &str, c: Criteria, o: MeshOptions) -> (Mesher, Mesh) {
    let mut m = mesher(shape, c, o);
    let p = m.run().unwrap_or_else(|e| panic!("meshing {shape} failed: {e}"));
    assert_eq!(p.phase, Phase::Done);
    assert_eq!(m.phase(), Phase::Done);
    let mesh = m.mesh();
    (m, mesh)
}

/// Bisection precision of the built-in shapes: the default relative error 1e-3 times the
/// bounding radius 2, plus rounding.
const BISECTION: f64 = 2e-3 + 1e-9;

fn sphere_distance(p: V3) -> f64 {
    (norm(p) - 1.0).abs()
}

fn torus_distance(p: V3) -> f64 {
    let rho = (p[0] * p[0] + p[1] * p[1]).sqrt();
    (((rho - 1.0) * (rho - 1.0) + p[2] * p[2]).sqrt() - 0.4).abs()
}


// ----- the checker checks itself ---------------------------------------------------------

#[test]
fn checker_accepts_a_cube_and_rejects_broken_copies() {
    self_test();
}

// ----- sphere: the reference case --------------------------------------------------------

#[test]
fn sphere_meets_every_criterion() {
    let c = criteria(30.0, 0.05, 0.025, 2.0, 0.05);
    let b = bounds_of(&c);
    let (m, mesh) = run("sphere", c, MeshOptions::default());
    ok(m.validate(), "Mesher::validate");
    assert!(m.warnings().is_empty(), "unexpected warnings: {:?}", m.warnings());
    ok(check_structure(&mesh), "structure");
    ok(check_criteria(&mesh, &b), "criteria");
    // One surface, (inside 1, outside 0), a closed oriented sphere.
    let pairs = side_pairs(&mesh);
    assert_eq!(
        pairs.keys().copied().collect::<Vec<_>>(),
        vec![(1, 0)],
        "side pairs {pairs:?}"
    );
    let topo = ok(check_closed_manifold(&tris_with_sides(&mesh, (1, 0))), "surface (1, 0)");
    assert_eq!((topo.euler, topo.components), (2, 1), "{topo:?}");
    assert_eq!(mesh.subdomains(), vec![1]);
    assert!(
        mesh.triangle_labels.iter().all(|&l| l == 1),
        "patch ids {:?}",
        side_pairs(&mesh)
    );
    // Volume within 1% of the ball's.
    let v = volumes(&mesh);
    let exact = 4.0 / 3.0 * PI;
    assert!((v[&1] - exact).abs() < 0.01 * exact, "volume {} vs {exact}", v[&1]);
    // Approximation: facet circumcenters within facet_distance of the sphere; triangle
    // vertices within facet_size of it (each is on the surface Delaunay ball of its triangle,
    // whose center is on the sphere). That they are all *on* the sphere (CGAL's default
    // facet topology, FACET_VERTICES_ON_SURFACE) does not hold yet: delmesh has no such
    // criterion, and a few boundary triangles keep a volume vertex up to 0.045 deep.
    ok(
        check_facet_distance(&mesh, sphere_distance, 0.025 + BISECTION),
        "facet distance",
    );
    ok(
        check_vertices_on_surface(&mesh, sphere_distance, 0.05 + BISECTION),
        "vertices near the sphere",
    );
    // Vertex dimensions: 2 on the surface, 3 inside; surface vertices are on the sphere.
    for (i, &d) in mesh.vertex_dimensions.iter().enumerate() {
        let r = sphere_distance(vertex(&mesh, i as u32));
        match d {
            2 => assert!(r <= BISECTION, "surface vertex {i} is {r} from the sphere"),
            3 => assert!(
                norm(vertex(&mesh, i as u32)) < 1.0,
                "volume vertex {i} outside the ball"
            ),
            _ => panic!("vertex {i} has dimension {d}"),
        }
    }
    // The in-place summary (used by the CLI) matches the extracted mesh.
    let (nv, ntri, ntet, nsub, _) = m.summary();
    assert_eq!(
        (nv, ntri, ntet, nsub),
        (mesh.num_vertices(), mesh.num_triangles(), mesh.num_tetrahedra(), 1)
    );
    eprintln!(
        "sphere 0.05: {} vertices, {} triangles, {} tetrahedra, volume {:.5}",
        mesh.num_vertices(),
        mesh.num_triangles(),
        mesh.num_tetrahedra(),
        v[&1]
    );
}

// ----- torus -----------------------------------------------------------------------------

#[test]
fn torus_is_a_closed_oriented_genus_one_surface() {
    let c = criteria(30.0, 0.05, 0.01, 2.0, 0.05);
    let b = bounds_of(&c);
    let (m, mesh) = run("torus", c, MeshOptions::default());
    ok(m.validate(), "Mesher::validate");
    ok(check_structure(&mesh), "structure");
    ok(check_criteria(&mesh, &b), "criteria");
    let pairs = side_pairs(&mesh);
    assert_eq!(
        pairs.keys().copied().collect::<Vec<_>>(),
        vec![(1, 0)],
        "side pairs {pairs:?}"
    );
    let topo = ok(check_closed_manifold(&tris_with_sides(&mesh, (1, 0))), "surface (1, 0)");
    assert_eq!((topo.euler, topo.components), (0, 1), "{topo:?}");
    ok(
        check_vertices_on_surface(&mesh, torus_distance, BISECTION),
        "vertices on the torus",
    );
    ok(
        check_facet_distance(&mesh, torus_distance, 0.01 + BISECTION),
        "facet distance",
    );
    let exact = 2.0 * PI * PI * 1.0 * 0.4 * 0.4;
    let v = volumes(&mesh)[&1];
    assert!((v - exact).abs() < 0.01 * exact, "volume {v} vs {exact}");
}

// ----- nested spheres: two subdomains ----------------------------------------------------

#[test]
fn nested_spheres_have_an_interface_and_two_volumes() {
    let c = criteria(30.0, 0.08, 0.02, 2.0, 0.08);
    let b = bounds_of(&c);
    let (m, mesh) = run("nested_spheres", c, MeshOptions::default());
    ok(m.validate(), "Mesher::validate");
    ok(check_structure(&mesh), "structure");
    ok(check_criteria(&mesh, &b), "criteria");
    assert_eq!(mesh.subdomains(), vec![1, 2]);
    let pairs = side_pairs(&mesh);
    assert_eq!(
        pairs.keys().copied().collect::<Vec<_>>(),
        vec![(1, 2), (2, 0)],
        "side pairs {pairs:?}"
    );
    // Interface between the inner ball (1) and the shell (2); outer boundary of the shell.
    let inner = ok(
        check_closed_manifold(&tris_with_sides(&mesh, (1, 2))),
        "interface (1, 2)",
    );
    let outer = ok(
        check_closed_manifold(&tris_with_sides(&mesh, (2, 0))),
        "boundary (2, 0)",
    );
    assert_eq!((inner.euler, inner.components), (2, 1), "{inner:?}");
    assert_eq!((outer.euler, outer.components), (2, 1), "{outer:?}");
    // The interface lies on the radius-0.5 sphere, the boundary on the unit sphere.
    for (k, t) in tris(&mesh).enumerate() {
        let r = if sides(&mesh, k) == (1, 2) { 0.5 } else { 1.0 };
        for &v in &t {
            let d = (norm(vertex(&mesh, v)) - r).abs();
            assert!(
                d <= BISECTION,
                "triangle {k} (sides {:?}): vertex {v} is {d} from radius {r}",
                sides(&mesh, k)
            );
        }
    }
    // Patch ids: one per side pair, numbered from 1 in sorted order.
    for (k, &l) in mesh.triangle_labels.iter().enumerate() {
        let want = if sides(&mesh, k) == (1, 2) { 1 } else { 2 };
        assert_eq!(l, want, "patch id of triangle {k} with sides {:?}", sides(&mesh, k));
    }
    let v = volumes(&mesh);
    let v1 = 4.0 / 3.0 * PI * 0.125;
    let v2 = 4.0 / 3.0 * PI * (1.0 - 0.125);
    assert!((v[&1] - v1).abs() < 0.03 * v1, "inner volume {} vs {v1}", v[&1]);
    assert!((v[&2] - v2).abs() < 0.03 * v2, "shell volume {} vs {v2}", v[&2]);
    // The interface encloses the inner ball with outward normals (out of subdomain 1).
    let e = enclosed_volume(&mesh, &tris_with_sides(&mesh, (1, 2)));
    assert!(
        (e - v[&1]).abs() < 1e-9 * v1,
        "interface encloses {e}, inner tetrahedra {}",
        v[&1]
    );
}

// ----- surface only ----------------------------------------------------------------------

#[test]
fn surface_only_gives_a_closed_surface_without_tetrahedra() {
    let c = Criteria {
        facet_angle: Some(30.0),
        facet_size: Some(0.05.into()),
        facet_distance: Some(0.01.into()),
        ..Default::default()
    };
    let o = MeshOptions {
        surface_only: true,
        ..Default::default()
    };
    let (m, mesh) = run("sphere", c, o);
    ok(m.validate(), "Mesher::validate");
    assert_eq!(mesh.num_tetrahedra(), 0);
    assert!(mesh.tetrahedron_labels.is_empty());
    ok(check_buffers(&mesh), "buffers");
    ok(check_outer_orientation(&mesh), "orientation");
    let min = ok(check_facet_angles(&mesh, 30.0), "facet angles");
    ok(check_facet_size(&mesh, 0.05), "facet size");
    ok(
        check_facet_distance(&mesh, sphere_distance, 0.01 + BISECTION),
        "facet distance",
    );
    let topo = ok(check_closed_manifold(&tris(&mesh).collect::<Vec<_>>()), "surface");
    assert_eq!((topo.euler, topo.components), (2, 1), "{topo:?}");
    assert!(
        mesh.vertex_dimensions.iter().all(|&d| d == 2),
        "a surface mesh has only surface vertices"
    );
    assert_eq!(mesh.subdomains(), vec![1]);
    // The enclosed volume approximates the ball's.
    let e = enclosed_volume(&mesh, &tris(&mesh).collect::<Vec<_>>());
    let exact = 4.0 / 3.0 * PI;
    assert!((e - exact).abs() < 0.01 * exact, "enclosed volume {e} vs {exact}");
    eprintln!(
        "surface-only sphere: {} triangles, min angle {min:.3}",
        mesh.num_triangles()
    );
}

// ----- determinism -----------------------------------------------------------------------

#[test]
fn same_seed_same_mesh_and_step_size_does_not_matter() {
    let c = criteria(30.0, 0.1, 0.02, 2.0, 0.1);
    let o = MeshOptions {
        seed: 7,
        ..Default::default()
    };
    let (_, a) = run("torus", c.clone(), o.clone());
    let (_, b) = run("torus", c.clone(), o.clone());
    ok(identical(&a, &b), "two runs with seed 7");
    // Stepped in small budgets.
    let mut m = mesher("torus", c.clone(), o.clone());
    let mut steps = 0;
    let mut last = Phase::Init;
    loop {
        let p = m.step(7).unwrap();
        assert!(p.phase >= last, "phase went back from {last:?} to {:?}", p.phase);
        last = p.phase;
        steps += 1;
        if p.phase == Phase::Done {
            break;
        }
        assert!(steps < 1_000_000, "step(7) does not finish");
    }
    assert!(steps > 10, "only {steps} steps of 7");
    ok(identical(&a, &m.mesh()), "run() against step(7)");
    // Another seed gives a valid mesh too (and a different one).
    let (_, d) = run(
        "torus",
        c,
        MeshOptions {
            seed: 8,
            ..Default::default()
        },
    );
    ok(check_structure(&d), "seed 8");
    assert!(
        identical(&a, &d).is_err(),
        "seeds 7 and 8 gave the same mesh: is the seed used?"
    );
}

#[test]
fn same_seed_same_mesh_with_two_subdomains() {
    let c = criteria(30.0, 0.15, 0.03, 2.0, 0.15);
    let (_, a) = run("nested_spheres", c.clone(), MeshOptions::default());
    let mut m = mesher("nested_spheres", c, MeshOptions::default());
    while m.step(7).unwrap().phase != Phase::Done {}
    ok(identical(&a, &m.mesh()), "nested_spheres, run() against step(7)");
}

// ----- budgets ---------------------------------------------------------------------------

#[test]
fn max_vertices_stops_with_a_valid_partial_mesh() {
    let c = criteria(30.0, 0.05, 0.025, 2.0, 0.05);
    for limit in [400, 3000] {
        let mut m = mesher(
            "sphere",
            c.clone(),
            MeshOptions {
                max_vertices: Some(limit),
                ..Default::default()
            },
        );
        match m.run() {
            Err(MeshError::MaxVertices { limit: l }) => assert_eq!(l, limit),
            other => panic!("max_vertices {limit}: expected MaxVertices, got {other:?}"),
        }
        assert!(m.progress().vertices >= limit);
        let mesh = m.mesh();
        assert!(mesh.num_vertices() <= m.progress().vertices);
        if limit > 1000 {
            // Above the number of initial points (445 here), the run stops exactly at the
            // budget. (Below it, initialization plus one insertion happen first.)
            assert_eq!(m.progress().vertices, limit);
            assert_eq!(mesh.num_vertices(), limit);
        }
        ok(check_structure(&mesh), &format!("partial mesh at {limit} vertices"));
        assert!(
            mesh.num_triangles() > 0,
            "partial mesh at {limit} vertices has no triangles"
        );
        // Stepping again retries: one more insertion, and the budget error again.
        let before = m.progress().vertices;
        let e = m.step(100).unwrap_err();
        assert!(e.is_budget(), "{e}");
        assert_eq!(m.progress().vertices, before + 1);
        ok(check_structure(&m.mesh()), "partial mesh after a retry");
    }
}

#[test]
fn time_limit_stops_with_a_valid_partial_mesh() {
    let c = criteria(30.0, 0.02, 0.005, 2.0, 0.02);
    let mut m = mesher(
        "sphere",
        c,
        MeshOptions {
            time_limit: Some(1e-4),
            ..Default::default()
        },
    );
    let t = std::time::Instant::now();
    match m.run() {
        Err(MeshError::TimeLimit { limit }) => assert_eq!(limit, 1e-4),
        other => panic!("expected TimeLimit, got {other:?}"),
    }
    assert!(
        t.elapsed().as_secs_f64() < 2.0,
        "the time limit took {:?} to act",
        t.elapsed()
    );
    assert_ne!(m.phase(), Phase::Done);
    ok(check_structure(&m.mesh()), "partial mesh at the time limit");
}

// ----- criteria: warnings, defaults and per-subdomain sizes -------------------------------

#[test]
fn warnings_for_defaults_and_non_terminating_bounds() {
    let m = mesher("sphere", Criteria::default(), MeshOptions::default());
    assert_eq!(m.warnings().len(), 1, "{:?}", m.warnings());
    assert!(m.warnings()[0].message.contains("no size criterion"), "{:?}", m.warnings());
    // Sizes scaled to the box (diagonal of the radius-2 bounding cube / 40).
    let d = (3.0f64 * 16.0).sqrt();
    assert_eq!(
        m.criteria().facet_size.as_ref().and_then(|s| s.min_constant()),
        Some(d / 40.0)
    );
    assert_eq!(
        m.criteria().cell_size.as_ref().and_then(|s| s.min_constant()),
        Some(d / 40.0)
    );
    let c = Criteria {
        facet_angle: Some(35.0),
        cell_radius_edge_ratio: Some(1.5),
        facet_size: Some(0.1.into()),
        ..Default::default()
    };
    let m = mesher("sphere", c, MeshOptions::default());
    assert_eq!(m.warnings().len(), 2, "{:?}", m.warnings());
    assert!(m.warnings()[0].message.contains("facet_angle") && m.warnings()[1].message.contains("cell_radius_edge_ratio"));
    let m = mesher("sphere", criteria(30.0, 0.1, 0.01, 2.0, 0.1), MeshOptions::default());
    assert!(m.warnings().is_empty(), "{:?}", m.warnings());
}

#[test]
fn per_subdomain_cell_size_is_respected() {
    let (inner, shell) = (0.06, 0.2);
    let c = Criteria {
        cell_size: Some(SizingField::PerSubdomain {
            values: vec![(1, inner)],
            default: shell,
        }),
        ..criteria(30.0, 0.15, 0.03, 2.0, 1.0)
    };
    let (_, mesh) = run("nested_spheres", c, MeshOptions::default());
    ok(check_structure(&mesh), "structure");
    ok(check_radius_edge(&mesh, 2.0), "radius-edge ratio");
    let mut max = [0.0f64; 3];
    for (k, t) in tets(&mesh).enumerate() {
        let p = t.map(|i| vertex(&mesh, i));
        let r = norm(sub(tet_circumcenter(p[0], p[1], p[2], p[3]).unwrap(), p[0]));
        let l = mesh.tetrahedron_labels[k] as usize;
        max[l] = max[l].max(r);
    }
    assert!(
        max[1] <= inner * (1.0 + 1e-6),
        "inner ball: circumradius {} > {inner}",
        max[1]
    );
    assert!(
        max[2] <= shell * (1.0 + 1e-6),
        "shell: circumradius {} > {shell}",
        max[2]
    );
    // The bound is what drives the inner ball's refinement: its elements are smaller.
    assert!(max[1] < 0.5 * max[2], "inner {} vs shell {}", max[1], max[2]);
}

// ----- errors ----------------------------------------------------------------------------

#[test]
fn invalid_criteria_are_rejected() {
    let cases: Vec<(Criteria, &str)> = vec![
        (
            Criteria {
                facet_size: Some(f64::NAN.into()),
                ..Default::default()
            },
            "facet_size",
        ),
        (
            Criteria {
                facet_angle: Some(95.0),
                ..Default::default()
            },
            "facet_angle",
        ),
        (
            Criteria {
                cell_size: Some((-1.0).into()),
                ..Default::default()
            },
            "cell_size",
        ),
        (
            Criteria {
                facet_distance: Some(0.0.into()),
                ..Default::default()
            },
            "facet_distance",
        ),
        (
            Criteria {
                cell_radius_edge_ratio: Some(-2.0),
                ..Default::default()
            },
            "cell_radius_edge_ratio",
        ),
        (
            Criteria {
                facet_angle: Some(f64::NAN),
                ..Default::default()
            },
            "facet_angle",
        ),
        (
            Criteria {
                facet_size: Some(SizingField::PerSubdomain {
                    values: vec![(1, 0.1), (2, f64::INFINITY)],
                    default: 0.1,
                }),
                ..Default::default()
            },
            "facet_size",
        ),
    ];
    for (c, name) in cases {
        match Mesher::new(builtin("sphere", None).unwrap(), c.clone(), MeshOptions::default()) {
            Err(MeshError::Criteria(e)) => {
                assert_eq!(e.criterion, name, "{c:?}");
                let msg = MeshError::Criteria(e).to_string();
                assert!(msg.contains(name), "message '{msg}' does not name {name}");
            }
            Err(e) => panic!("{c:?}: expected a Criteria error, got {e:?}"),
            Ok(_) => panic!("{c:?} accepted"),
        }
    }
}

#[test]
fn a_domain_without_surface_is_an_error() {
    let bounds = DomainBounds::Sphere {
        center: DVec3::ZERO,
        radius: 2.0,
    };
    // (A function negative everywhere is not such a domain: it is the bounding ball.)
    for (f, name) in [
        (
            Box::new(|_: DVec3| 1.0) as Box<dyn Fn(DVec3) -> f64>,
            "positive everywhere",
        ),
        (
            Box::new(|p: DVec3| (p - DVec3::new(10.0, 0.0, 0.0)).length_squared() - 1.0),
            "a sphere outside its bounds",
        ),
    ] {
        let d = implicit_domain(f, bounds, 1e-3, name).unwrap();
        let mut m = Mesher::new(Box::new(d), criteria(30.0, 0.1, 0.01, 2.0, 0.1), MeshOptions::default()).unwrap();
        match m.run() {
            Err(MeshError::NoSurface { domain, .. }) => {
                assert!(domain.contains(name), "'{domain}' does not name the domain '{name}'")
            }
            other => panic!("{name}: expected NoSurface, got {other:?}"),
        }
    }
}

#[test]
fn nan_from_the_function_is_a_domain_error() {
    let bounds = DomainBounds::Sphere {
        center: DVec3::ZERO,
        radius: 2.0,
    };
    // NaN everywhere, and NaN only in a small region inside the ball (met during refinement
    // or probing, never silently replaced).
    type Function = Box<dyn Fn(DVec3) -> f64>;
    let cases: Vec<(Function, &str)> = vec![
        (Box::new(|_| f64::NAN), "nan everywhere"),
        (
            Box::new(|p: DVec3| {
                if (p - DVec3::new(0.0, 0.0, 0.9)).length() < 0.2 {
                    f64::NAN
                } else {
                    p.length_squared() - 1.0
                }
            }),
            "nan near the pole",
        ),
    ];
    for (f, name) in cases {
        let d = implicit_domain(f, bounds, 1e-3, name).unwrap();
        let mut m = Mesher::new(Box::new(d), criteria(30.0, 0.1, 0.01, 2.0, 0.1), MeshOptions::default()).unwrap();
        match m.run() {
            Err(MeshError::Domain(e)) => {
                assert!(
                    e.message.contains("NaN"),
                    "{name}: message '{}' does not mention NaN",
                    e.message
                );
            }
            other => panic!("{name}: expected a Domain error, got {other:?}"),
        }
    }
}

// ----- file output -----------------------------------------------------------------------

/// A small two-subdomain mesh for the writers.
fn nested_small() -> Mesh {
    let (_, mesh) = run(
        "nested_spheres",
        criteria(30.0, 0.15, 0.03, 2.0, 0.15),
        MeshOptions::default(),
    );
    ok(check_structure(&mesh), "nested_spheres 0.15");
    mesh
}

/// meshio's view of a file: number of points, per cell type the count and the sum of the
/// (0-based) connectivity, and per cell-data array and cell type a histogram of values.
const MESHIO_SUMMARY: &str = r#"
import json, sys
import meshio
m = meshio.read(sys.argv[1])
out = {"points": int(len(m.points)), "abs_sum": float(abs(m.points).sum()), "cells": {}, "data": {}}
for cb in m.cells:
    c = out["cells"].setdefault(cb.type, {"count": 0, "index_sum": 0})
    c["count"] += int(len(cb.data))
    c["index_sum"] += int(cb.data.sum())
for name, arrays in m.cell_data.items():
    for cb, a in zip(m.cells, arrays):
        h = out["data"].setdefault(name, {}).setdefault(cb.type, {})
        for x in a.reshape(-1).tolist():
            h[str(int(x))] = h.get(str(int(x)), 0) + 1
print(json.dumps(out))
"#;

fn meshio_summary(path: &std::path::Path) -> Json {
    let out = Command::new("python3")
        .arg("-c")
        .arg(MESHIO_SUMMARY)
        .arg(path)
        .output()
        .expect("python3 must be installed (scripts/setup.sh installs it with meshio)");
    assert!(
        out.status.success(),
        "meshio could not read {}: {}",
        path.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    ok(
        Json::parse(String::from_utf8(out.stdout).unwrap().trim()),
        "meshio summary JSON",
    )
}

/// Histogram of integer values, as meshio_summary prints it.
fn histogram(v: impl Iterator<Item = i64>) -> std::collections::BTreeMap<String, f64> {
    let mut h = std::collections::BTreeMap::new();
    for x in v {
        *h.entry(x.to_string()).or_insert(0.0) += 1.0;
    }
    h
}

fn json_histogram(j: Option<&Json>) -> std::collections::BTreeMap<String, f64> {
    match j {
        Some(Json::Obj(m)) => m.iter().map(|(k, v)| (k.clone(), v.num().unwrap())).collect(),
        other => panic!("not a histogram: {other:?}"),
    }
}

fn assert_meshio_counts(j: &Json, mesh: &Mesh) {
    assert_eq!(j.n("points") as usize, mesh.num_vertices());
    let abs_sum: f64 = mesh.positions.iter().map(|x| x.abs()).sum();
    assert!(
        (j.n("abs_sum") - abs_sum).abs() <= 1e-9 * abs_sum,
        "coordinates differ: {} vs {abs_sum}",
        j.n("abs_sum")
    );
    let cells = j.get("cells").unwrap();
    assert_eq!(cells.get("tetra").unwrap().n("count") as usize, mesh.num_tetrahedra());
    assert_eq!(cells.get("triangle").unwrap().n("count") as usize, mesh.num_triangles());
    let tsum: u64 = mesh.tetrahedra.iter().map(|&x| x as u64).sum();
    let fsum: u64 = mesh.triangles.iter().map(|&x| x as u64).sum();
    assert_eq!(
        cells.get("tetra").unwrap().n("index_sum") as u64,
        tsum,
        "tetrahedron indices differ"
    );
    assert_eq!(
        cells.get("triangle").unwrap().n("index_sum") as u64,
        fsum,
        "triangle indices differ"
    );
}

#[test]
fn medit_and_vtu_files_read_back_with_meshio() {
    let mesh = nested_small();
    let tet_labels = histogram(mesh.tetrahedron_labels.iter().map(|&x| x as i64));
    let patch = histogram(mesh.triangle_labels.iter().map(|&x| x as i64));
    assert_eq!(tet_labels.keys().collect::<Vec<_>>(), vec!["1", "2"]);

    let medit = scratch("nested.mesh");
    std::fs::write(&medit, written(|w| delmesh::io::medit::write_medit(w, &mesh))).unwrap();
    let j = meshio_summary(&medit);
    assert_meshio_counts(&j, &mesh);
    let refs = j.get("data").unwrap().get("medit:ref").expect("medit:ref cell data");
    assert_eq!(
        json_histogram(refs.get("tetra")),
        tet_labels,
        "tetrahedron references (subdomains)"
    );
    assert_eq!(
        json_histogram(refs.get("triangle")),
        patch,
        "triangle references (patches)"
    );

    let vtu = scratch("nested.vtu");
    std::fs::write(&vtu, written(|w| delmesh::io::vtu::write_vtu(w, &mesh))).unwrap();
    let j = meshio_summary(&vtu);
    assert_meshio_counts(&j, &mesh);
    let data = j.get("data").unwrap();
    let sub = data.get("subdomain").expect("subdomain cell data");
    assert_eq!(
        json_histogram(sub.get("tetra")),
        tet_labels,
        "vtu tetrahedron subdomains"
    );
    let first = histogram((0..mesh.num_triangles()).map(|k| sides(&mesh, k).0 as i64));
    assert_eq!(
        json_histogram(sub.get("triangle")),
        first,
        "vtu triangle subdomains (first side)"
    );
    assert_eq!(
        json_histogram(data.get("patch").unwrap().get("triangle")),
        patch,
        "vtu triangle patches"
    );
}

#[test]
fn medit_file_matches_the_mesh_buffers() {
    let mesh = nested_small();
    let text = text_of(|w| delmesh::io::medit::write_medit(w, &mesh));
    let md = ok(read_medit(&text), "reading the .mesh file");
    // Coordinates are written in shortest round-trip form: they come back bit for bit.
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert!(bits(&md.positions) == bits(&mesh.positions), "coordinates differ");
    assert_eq!(
        md.vertex_refs,
        mesh.vertex_dimensions.iter().map(|&d| d as i64).collect::<Vec<_>>()
    );
    assert_eq!(md.triangles, mesh.triangles);
    assert_eq!(
        md.triangle_refs,
        mesh.triangle_labels.iter().map(|&l| l as i64).collect::<Vec<_>>()
    );
    assert_eq!(md.tetrahedra, mesh.tetrahedra);
    assert_eq!(
        md.tetrahedron_refs,
        mesh.tetrahedron_labels.iter().map(|&l| l as i64).collect::<Vec<_>>()
    );
    // A surface-only mesh has no Tetrahedra section.
    let (_, s) = run(
        "sphere",
        criteria(30.0, 0.2, 0.05, 2.0, 0.2),
        MeshOptions {
            surface_only: true,
            ..Default::default()
        },
    );
    let md = ok(read_medit(&text_of(|w| delmesh::io::medit::write_medit(w, &s))), "surface .mesh");
    assert!(md.tetrahedra.is_empty());
    assert_eq!(md.triangles, s.triangles);
}

#[test]
fn off_file_is_a_closed_manifold_with_every_triangle() {
    let mesh = nested_small();
    let (pos, faces) = ok(read_off(&text_of(|w| delmesh::io::off::write_off(w, &mesh))), "reading the OFF file");
    assert_eq!(faces.len(), mesh.num_triangles());
    // Two nested spheres: two components, Euler characteristic 2 + 2.
    let topo = ok(check_closed_manifold(&faces), "OFF surface");
    assert_eq!((topo.euler, topo.components), (4, 2), "{topo:?}");
    assert_eq!(topo.vertices, pos.len() / 3, "the OFF file has unused vertices");
    // Same triangles, corner by corner.
    for (k, (f, t)) in faces.iter().zip(tris(&mesh)).enumerate() {
        for i in 0..3 {
            let a = &pos[3 * f[i] as usize..3 * f[i] as usize + 3];
            let b = vertex(&mesh, t[i]);
            assert!(a == b, "OFF triangle {k} corner {i}: {a:?} vs {b:?}");
        }
    }
}

#[test]
fn stl_file_has_every_triangle_with_outward_normals() {
    let mesh = nested_small();
    let b = written(|w| delmesh::io::off::write_stl(w, &mesh));
    assert_eq!(b.len(), 84 + 50 * mesh.num_triangles());
    let n = u32::from_le_bytes(b[80..84].try_into().unwrap()) as usize;
    assert_eq!(n, mesh.num_triangles());
    let f = |o: usize| f32::from_le_bytes(b[o..o + 4].try_into().unwrap()) as f64;
    for (k, t) in tris(&mesh).enumerate() {
        let o = 84 + 50 * k;
        let normal = [f(o), f(o + 4), f(o + 8)];
        let p = t.map(|i| vertex(&mesh, i));
        for (i, q) in p.iter().enumerate() {
            for (c, x) in q.iter().enumerate() {
                assert_eq!(
                    f(o + 12 + 12 * i + 4 * c),
                    *x as f32 as f64,
                    "STL triangle {k} corner {i}"
                );
            }
        }
        let mine = cross(sub(p[1], p[0]), sub(p[2], p[0]));
        assert!(
            dot(normal, mine) > 0.0 && (norm(normal) - 1.0).abs() < 1e-5,
            "STL triangle {k}: normal {normal:?}"
        );
    }
}

// ----- the command-line tool -------------------------------------------------------------

/// The one JSON line of a `--stats` run.
fn stats_line(o: &Output) -> Json {
    let out = text(&o.stdout);
    let lines: Vec<&str> = out.lines().filter(|l| l.starts_with('{')).collect();
    assert_eq!(
        lines.len(),
        1,
        "expected one JSON line on stdout, got:\n{out}\nstderr:\n{}",
        text(&o.stderr)
    );
    ok(Json::parse(lines[0]), &format!("parsing '{}'", lines[0]))
}

const MESH_KEYS: &[&str] = &[
    "vertices",
    "boundary_facets",
    "cells",
    "subdomains",
    "time_s",
    "refine_s",
    "optimize_s",
    "total_s",
    "vertices_per_s",
    "peak_rss_mb",
    "min_dihedral_deg",
    "max_dihedral_deg",
    "dihedral_lt_5",
    "dihedral_lt_10",
    "min_facet_angle_deg",
    "stages",
];

fn assert_has_keys(j: &Json, keys: &[&str]) {
    for k in keys {
        assert!(j.get(k).is_some(), "missing key '{k}' in {:?}", j.keys());
    }
}

fn cli_criteria() -> (Criteria, Vec<&'static str>) {
    (
        criteria(30.0, 0.1, 0.02, 2.0, 0.1),
        vec![
            "--facet-angle",
            "30",
            "--facet-size",
            "0.1",
            "--facet-distance",
            "0.02",
            "--cell-radius-edge-ratio",
            "2",
            "--cell-size",
            "0.1",
        ],
    )
}

#[test]
fn cli_mesh_stats_match_the_library() {
    let (c, flags) = cli_criteria();
    let mut args = vec!["mesh", "--implicit", "sphere", "--seed", "3", "--stats"];
    args.extend(&flags);
    let o = delmesh(&args);
    assert!(o.status.success(), "exit {:?}: {}", o.status.code(), text(&o.stderr));
    let j = stats_line(&o);
    assert_has_keys(&j, MESH_KEYS);
    let t = j.get("time_s").unwrap();
    // Refinement phases, then the default optimization stages (perturb, then exude).
    assert_eq!(t.keys(), vec!["domain", "init", "surface", "cell_scan", "volume", "perturb", "exude"]);
    let phases: f64 = ["init", "surface", "cell_scan", "volume"].iter().map(|k| t.n(k)).sum();
    for k in t.keys() {
        assert!(t.n(k) >= 0.0, "time_s.{k} = {}", t.n(k));
    }
    assert!(
        (j.n("refine_s") - phases).abs() < 1e-5,
        "refine_s {} vs sum of phases {phases}",
        j.n("refine_s")
    );
    let stages = match j.get("stages") {
        Some(Json::Arr(a)) => a,
        other => panic!("stages: {other:?}"),
    };
    let names: Vec<&str> = stages
        .iter()
        .map(|s| match s.get("stage") {
            Some(Json::Str(x)) => x.as_str(),
            _ => "?",
        })
        .collect();
    assert_eq!(names, vec!["perturb", "exude"]);
    let stage_s: f64 = stages.iter().map(|s| s.n("seconds")).sum();
    assert!((j.n("optimize_s") - stage_s).abs() < 1e-5, "optimize_s {} vs stages {stage_s}", j.n("optimize_s"));
    assert!((t.n("perturb") - stages[0].n("seconds")).abs() < 1e-6);
    assert!(
        (j.n("total_s") - (t.n("domain") + j.n("refine_s") + j.n("optimize_s"))).abs() < 1e-5,
        "total_s {} is domain + refine + optimize",
        j.n("total_s")
    );
    let mut before = f64::NAN;
    for (k, st) in stages.iter().enumerate() {
        assert!(st.n("vertices_moved") >= 0.0 && st.n("min_dihedral_after") >= st.n("min_dihedral_before") - 1e-9);
        if k > 0 {
            assert!((st.n("min_dihedral_before") - before).abs() < 1e-6, "stages follow each other");
        }
        before = st.n("min_dihedral_after");
    }
    assert!(stages[0].n("vertices_moved") > 0.0);
    assert!((j.n("min_dihedral_deg") - before).abs() < 1e-5, "the last stage's result is the mesh's");
    let vps = j.n("vertices") / j.n("refine_s");
    assert!(
        (j.n("vertices_per_s") - vps).abs() <= 0.01 * vps + 1.0,
        "vertices_per_s {} vs {vps}",
        j.n("vertices_per_s")
    );
    assert!(j.n("peak_rss_mb") > 0.0);

    // The library, same criteria and seed, then the default optimization (as the CLI).
    let (m, _) = run(
        "sphere",
        c,
        MeshOptions {
            seed: 3,
            ..Default::default()
        },
    );
    let criteria = m.criteria().clone();
    let (cx, d) = m.into_parts();
    let mut cx = cx.unwrap();
    let mut o = delmesh::optimize::Optimizer::new(&delmesh::optimize::OptimizeOptions { seed: 3, ..Default::default() }, Some(&criteria)).unwrap();
    o.run(&mut cx, d.as_ref()).unwrap();
    let mesh = Mesh::from_complex(&cx);
    assert_eq!(j.n("vertices") as usize, mesh.num_vertices());
    assert_eq!(j.n("boundary_facets") as usize, mesh.num_triangles());
    assert_eq!(j.n("cells") as usize, mesh.num_tetrahedra());
    assert_eq!(j.n("subdomains"), 1.0);
    // Quality, recomputed independently (the JSON has 6 decimals).
    let (lo, hi) = dihedral_range(&mesh);
    assert!(
        (j.n("min_dihedral_deg") - lo).abs() < 1e-5,
        "min dihedral {} vs {lo}",
        j.n("min_dihedral_deg")
    );
    assert!(
        (j.n("max_dihedral_deg") - hi).abs() < 1e-5,
        "max dihedral {} vs {hi}",
        j.n("max_dihedral_deg")
    );
    let all: Vec<f64> = tets(&mesh)
        .flat_map(|t| tet_dihedrals_deg(&t.map(|i| vertex(&mesh, i))))
        .collect();
    assert_eq!(j.n("dihedral_lt_5") as usize, all.iter().filter(|&&d| d < 5.0).count());
    assert_eq!(
        j.n("dihedral_lt_10") as usize,
        all.iter().filter(|&&d| d < 10.0).count()
    );
    let fa = min_facet_angle(&mesh);
    assert!(
        (j.n("min_facet_angle_deg") - fa).abs() < 1e-5,
        "min facet angle {} vs {fa}",
        j.n("min_facet_angle_deg")
    );
    assert!(fa >= 30.0 - 1e-6);
}

#[test]
fn cli_surface_only_stats() {
    let (c, flags) = cli_criteria();
    let mut args = vec!["mesh", "--implicit", "torus", "--surface-only", "--stats"];
    args.extend(&flags);
    let o = delmesh(&args);
    assert!(o.status.success(), "exit {:?}: {}", o.status.code(), text(&o.stderr));
    let j = stats_line(&o);
    assert_has_keys(&j, MESH_KEYS);
    assert_eq!(j.n("cells"), 0.0);
    assert_eq!(j.get("time_s").unwrap().keys(), vec!["domain", "init", "surface"]);
    assert_eq!(j.get("min_dihedral_deg"), Some(&Json::Null));
    let (_, mesh) = run(
        "torus",
        c,
        MeshOptions {
            surface_only: true,
            ..Default::default()
        },
    );
    assert_eq!(j.n("vertices") as usize, mesh.num_vertices());
    assert_eq!(j.n("boundary_facets") as usize, mesh.num_triangles());
    assert_eq!(j.n("subdomains"), 1.0);
    let topo = ok(check_closed_manifold(&tris(&mesh).collect::<Vec<_>>()), "torus surface");
    assert_eq!(topo.euler, 0);
}

#[test]
fn cli_budget_writes_the_partial_mesh_and_exits_3() {
    let (c, flags) = cli_criteria();
    let out = scratch("partial.mesh");
    let _ = std::fs::remove_file(&out);
    let path = out.to_str().unwrap();
    let mut args = vec!["mesh", "--implicit", "sphere", "--max-vertices", "500", "--out", path];
    args.extend(&flags);
    let o = delmesh(&args);
    assert_eq!(o.status.code(), Some(3), "stderr: {}", text(&o.stderr));
    let err = text(&o.stderr);
    assert!(
        err.contains("vertex budget") && err.contains(path),
        "stderr does not say the partial mesh was written: {err}"
    );
    let md = ok(
        read_medit(&std::fs::read_to_string(&out).expect("the partial mesh file")),
        "partial .mesh",
    );
    // The same partial mesh as the library's.
    let mut m = mesher(
        "sphere",
        c,
        MeshOptions {
            max_vertices: Some(500),
            ..Default::default()
        },
    );
    assert!(matches!(m.run(), Err(MeshError::MaxVertices { limit: 500 })));
    let mesh = m.mesh();
    ok(check_structure(&mesh), "library partial mesh");
    assert_eq!(md.tetrahedra, mesh.tetrahedra);
    assert_eq!(md.triangles, mesh.triangles);
    assert_eq!(md.positions, mesh.positions);
    // The time budget too.
    let o = delmesh(&[
        "mesh",
        "--implicit",
        "sphere",
        "--facet-size",
        "0.01",
        "--time-limit",
        "0.0001",
        "--stats",
    ]);
    assert_eq!(o.status.code(), Some(3), "stderr: {}", text(&o.stderr));
    assert!(text(&o.stderr).contains("time limit"), "{}", text(&o.stderr));
    assert_eq!(stats_line(&o).get("complete"), Some(&Json::Bool(false)));
}

/// Runs a bad command line: exit code 2, one line on stderr, no panic, nothing on stdout.
fn assert_usage_error(args: &[&str]) -> String {
    let o = delmesh(args);
    let err = text(&o.stderr);
    assert_eq!(
        o.status.code(),
        Some(2),
        "{args:?}: exit {:?}, stderr: {err}",
        o.status.code()
    );
    assert!(!err.contains("panicked"), "{args:?} panicked: {err}");
    let lines: Vec<&str> = err.lines().collect();
    assert_eq!(lines.len(), 1, "{args:?}: expected a one-line error, got:\n{err}");
    assert!(lines[0].starts_with("delmesh: error: "), "{args:?}: {err}");
    assert!(o.stdout.is_empty(), "{args:?}: stdout: {}", text(&o.stdout));
    err
}

#[test]
fn cli_bad_flags_are_one_line_errors_with_exit_code_2() {
    let s = ["mesh", "--implicit", "sphere"];
    fn with<'a>(s: &[&'a str], extra: &[&'a str]) -> Vec<&'a str> {
        s.iter().chain(extra).copied().collect()
    }
    let e = assert_usage_error(&with(&s, &["--bogus"]));
    assert!(e.contains("--bogus"), "{e}");
    let e = assert_usage_error(&with(&s, &["--facet-size", "-1"]));
    assert!(e.contains("--facet-size"), "{e}");
    let e = assert_usage_error(&with(&s, &["--facet-angle", "100"]));
    assert!(e.contains("--facet-angle"), "{e}");
    let e = assert_usage_error(&["mesh", "--implicit", "cube"]);
    assert!(
        e.contains("cube") && e.contains("sphere"),
        "the error should list the known shapes: {e}"
    );
    let txt = scratch("x.txt");
    let e = assert_usage_error(&with(&s, &["--out", txt.to_str().unwrap()]));
    assert!(e.contains(".mesh"), "{e}");
    assert!(!txt.exists(), "x.txt was written");
    for extra in [
        &["--facet-size"][..],
        &["--facet-size", "abc"],
        &["--facet-size", "nan"],
        &["--cell-size", "0"],
        &["--facet-angle", "-5"],
        &["--cell-radius-edge-ratio", "inf"],
        &["--seed", "-3"],
        &["--max-vertices", "many"],
        &["--time-limit", "-1"],
        &["stray"],
    ] {
        assert_usage_error(&with(&s, extra));
    }
    assert_usage_error(&["mesh"]);
    assert_usage_error(&["mesh", "--implicit", "sphere", "--implicit", "torus"]);
    assert_usage_error(&["frobnicate"]);
}

// ----- the delaunay subcommand -----------------------------------------------------------

#[test]
fn cli_delaunay_stats_and_output() {
    let out = scratch("random.mesh");
    let o = delmesh(&[
        "delaunay",
        "--random",
        "1000",
        "--stats",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "exit {:?}: {}", o.status.code(), text(&o.stderr));
    let j = stats_line(&o);
    assert_eq!(
        j.keys(),
        vec![
            "points",
            "vertices",
            "cells",
            "hidden",
            "duplicates",
            "seconds",
            "points_per_s",
            "peak_rss_mb"
        ]
    );
    assert_eq!(j.n("points"), 1000.0);
    assert_eq!(j.n("vertices"), 1000.0);
    assert_eq!(j.n("hidden"), 0.0);
    assert_eq!(j.n("duplicates"), 0.0);
    assert!(j.n("seconds") > 0.0 && j.n("points_per_s") > 0.0 && j.n("peak_rss_mb") > 0.0);
    // Random points: about 6.5 tetrahedra per point.
    let cells = j.n("cells") as usize;
    assert!((5000..8000).contains(&cells), "{cells} cells for 1000 points");
    // meshio reads the file; the checker's reader agrees and finds positive tetrahedra whose
    // unpaired faces (the convex hull) form a closed sphere.
    let mj = meshio_summary(&out);
    assert_eq!(mj.n("points"), 1000.0);
    assert_eq!(
        mj.get("cells").unwrap().get("tetra").unwrap().n("count") as usize,
        cells
    );
    let md = ok(read_medit(&std::fs::read_to_string(&out).unwrap()), "delaunay .mesh");
    assert_eq!(md.tetrahedra.len() / 4, cells);
    let m = Mesh {
        positions: md.positions.clone(),
        vertex_dimensions: vec![3; 1000],
        tetrahedra: md.tetrahedra.clone(),
        tetrahedron_labels: vec![1; cells],
        ..Default::default()
    };
    ok(check_buffers(&m), "delaunay buffers");
    ok(check_tet_orientation(&m), "delaunay orientation");
    let mut count = std::collections::HashMap::new();
    for t in tets(&m) {
        for f in [[1, 2, 3], [0, 3, 2], [0, 1, 3], [0, 2, 1]] {
            let mut k = f.map(|i| t[i]);
            k.sort_unstable();
            count.entry(k).or_insert_with(Vec::new).push(f.map(|i| t[i]));
        }
    }
    assert!(
        count.values().all(|v| v.len() <= 2),
        "a face shared by more than two tetrahedra"
    );
    let hull: Vec<[u32; 3]> = count.values().filter(|v| v.len() == 1).map(|v| v[0]).collect();
    let topo = ok(check_closed_manifold(&hull), "convex hull");
    assert_eq!((topo.euler, topo.components), (2, 1));
    let vol: f64 = volumes(&m)[&1];
    assert!(
        vol > 0.9 && vol <= 1.0,
        "hull volume {vol} of 1000 points in the unit cube"
    );
}

#[test]
fn cli_delaunay_bad_xyz_line_exits_2() {
    let f = scratch("bad.xyz");
    std::fs::write(&f, "0 0 0\n1 0 0\n0 1 0\n0 0 one\n1 1 1\n").unwrap();
    let e = assert_usage_error(&["delaunay", "--points", f.to_str().unwrap()]);
    assert!(e.contains("line 4"), "the error should name line 4: {e}");
    let f2 = scratch("short.xyz");
    std::fs::write(&f2, "0 0 0\n1 0\n").unwrap();
    let e = assert_usage_error(&["delaunay", "--points", f2.to_str().unwrap(), "--stats"]);
    assert!(e.contains("line 2"), "{e}");
    assert_usage_error(&["delaunay", "--points", scratch("missing.xyz").to_str().unwrap()]);
    assert_usage_error(&["delaunay", "--random", "0"]);
    assert_usage_error(&["delaunay", "--random", "10", "--out", "x.vtu"]);
    // A good file works.
    let g = scratch("good.xyz");
    std::fs::write(&g, "# four points\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n").unwrap();
    let o = delmesh(&["delaunay", "--points", g.to_str().unwrap(), "--stats"]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert_eq!(stats_line(&o).n("cells"), 1.0);
}
