//! Regression tests for mesher bugs found by the independent checker (tests/common/checker.rs).
#![cfg(not(target_arch = "wasm32"))]

#[path = "common/checker.rs"]
mod checker;

use checker::*;
use delmesh::criteria::{Criteria, SizingField};
use delmesh::domain::implicit::builtin;
use delmesh::refine::{MeshOptions, Mesher, Phase};

fn reference() -> Criteria {
    Criteria {
        facet_angle: Some(30.0),
        facet_size: Some(SizingField::Constant(0.05)),
        facet_distance: Some(SizingField::Constant(0.025)),
        cell_radius_edge_ratio: Some(2.0),
        cell_size: Some(SizingField::Constant(0.05)),
        ..Default::default()
    }
}

/// Boundary triangles with a volume vertex: before CGAL's default facet topology criterion
/// (FACET_VERTICES_ON_SURFACE: a restricted facet whose vertex is not on the surface is
/// refined) was added, 18 boundary triangles of the reference sphere had a dimension-3 vertex
/// up to 0.0425 (85% of facet_size) inside the unit sphere.
#[test]
fn sphere_boundary_vertices_are_surface_vertices() {
    let mut m = Mesher::new(builtin("sphere", None).unwrap(), reference(), MeshOptions::default()).unwrap();
    m.run().unwrap();
    let mesh = m.mesh();
    let mut bad = Vec::new();
    for (k, t) in tris(&mesh).enumerate() {
        for &v in &t {
            let d = (norm(vertex(&mesh, v)) - 1.0).abs();
            if mesh.vertex_dimensions[v as usize] != 2 || d > 2e-3 + 1e-9 {
                bad.push((k, v, mesh.vertex_dimensions[v as usize], d));
            }
        }
    }
    assert!(bad.is_empty(), "{} boundary triangle corners off the surface, e.g. (triangle, vertex, dimension, distance) {:?}", bad.len(), &bad[..bad.len().min(5)]);
}

/// Right after initialization a surface Delaunay ball was not through its facet's vertices:
/// the facet was a hull face whose dual ray started at the "circumcenter" of an exactly flat
/// cell of grid-aligned probe points (6 x volume 1.6e-18), so validate() failed on partial
/// meshes. Probe nodes now get independent random offsets.
#[test]
fn validate_holds_right_after_initialization() {
    let mut m = Mesher::new(builtin("sphere", None).unwrap(), reference(), MeshOptions::default()).unwrap();
    assert_eq!(m.step(1).unwrap().phase, Phase::Surface);
    m.validate().unwrap();
}

#[test]
fn validate_holds_on_a_partial_mesh() {
    let o = MeshOptions { max_vertices: Some(500), ..Default::default() };
    let mut m = Mesher::new(builtin("sphere", None).unwrap(), reference(), o).unwrap();
    assert!(m.run().unwrap_err().is_budget());
    m.validate().unwrap();
}

/// A domain 1e-14 across: a surface facet whose ball center could not be inserted (it
/// coincided with a vertex) kept being pushed back by the cell it blocked, so refinement
/// spun without inserting anything until the time limit (reported from the JS API).
#[test]
fn tiny_domain_terminates() {
    use delmesh::domain::implicit::implicit_domain;
    use delmesh::domain::labeled::Bounds;
    use delmesh::geometry::DVec3;
    let d = implicit_domain(|p: DVec3| p.length_squared() - 1e-30, Bounds::Sphere { center: DVec3::ZERO, radius: 1e-14 }, 1e-3, "tiny").unwrap();
    let o = MeshOptions { max_vertices: Some(100_000), ..Default::default() };
    let mut m = Mesher::new(Box::new(d), Criteria::default(), o).unwrap();
    let p = m.run().unwrap();
    assert_eq!(p.phase, Phase::Done);
    let mesh = m.mesh();
    assert!(mesh.num_tetrahedra() > 0);
    check_buffers(&mesh).unwrap();
}

/// fandisk.off (a valid CAD model) was reported as self-intersecting: neighbouring triangles
/// with an edge in the other's plane, or collinear edges, counted as touching (a conservative
/// coplanar test). Coplanar contacts are now decided exactly in the plane.
#[test]
fn fandisk_has_no_false_self_intersections() {
    use delmesh::domain::polyhedral::check_and_orient;
    let bytes = std::fs::read(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/fandisk.off")).unwrap();
    let mut mesh = delmesh::io::readers::read_surface(&bytes, None).unwrap();
    let d = check_and_orient(&mut mesh);
    assert!(d.self_intersections.is_empty(), "{:?}", &d.self_intersections[..d.self_intersections.len().min(5)]);
    assert!(!d.is_blocking(), "{}", d.describe(&mesh.vertices));
}

/// `SizingField::Function` promises an error for a value that is not positive and finite:
/// the run stops with it (naming the criterion and the point), and stays stopped.
#[test]
fn a_sizing_function_with_a_negative_value_stops_the_run() {
    use delmesh::refine::MeshError;
    use std::sync::Arc;
    let f = SizingField::Function(Arc::new(|p: delmesh::geometry::DVec3| if p.x > 0.5 { -1.0 } else { 0.1 }));
    let c = Criteria { facet_angle: Some(25.0), facet_size: Some(f.clone()), cell_size: Some(f), ..Default::default() };
    let mut m = Mesher::new(builtin("sphere", None).unwrap(), c, MeshOptions::default()).unwrap();
    let e = m.run().unwrap_err();
    match &e {
        MeshError::Criteria(ce) => {
            assert!(ce.criterion == "facet_size" || ce.criterion == "cell_size", "{e}");
            assert_eq!(ce.value, -1.0);
            assert!(e.to_string().contains("-1"), "{e}");
        }
        other => panic!("expected a criteria error, got {other}"),
    }
    assert_eq!(m.step(10).unwrap_err(), e);
}
