//! Boundary vertices of function domains on the zero set (issue 21 item 7): the built-in
//! sphere and torus and a Rust function, meshed and optimized with the defaults (perturb and
//! exude: moved surface vertices are projected by the same oracle), have every boundary
//! vertex (dimension 2) within 1e-12 of the zero set relative to the bounding radius, where
//! bisection alone leaves them up to 1e-3 off. Label domains keep bisection.
#![cfg(not(target_arch = "wasm32"))]

#[path = "common/support.rs"]
mod support;

use delmesh::domain::implicit::{builtin, implicit_domain};
use delmesh::domain::labeled::Bounds;
use delmesh::domain::Domain;
use delmesh::geometry::DVec3;
use delmesh::mesh::Mesh;
use delmesh::optimize::{OptimizeOptions, Optimizer};
use delmesh::refine::{MeshOptions, Mesher};
use support::criteria;

/// Meshes `domain` (refinement and the default optimization) and returns the mesh.
fn mesh(domain: Box<dyn Domain>) -> Mesh {
    let c = criteria(30.0, 0.15, 0.015, 2.0, 0.2);
    let mut m = Mesher::new(domain, c.clone(), MeshOptions::default()).unwrap();
    m.run().unwrap();
    let (cx, d) = m.into_parts();
    let mut cx = cx.unwrap();
    let mut o = Optimizer::new(&OptimizeOptions::default(), Some(&c)).unwrap();
    o.run(&mut cx, d.as_ref()).unwrap();
    Mesh::from_complex(&cx)
}

/// The largest `dist` of a boundary vertex (dimension 2), and their number.
fn worst_boundary_vertex(m: &Mesh, dist: impl Fn(DVec3) -> f64) -> (f64, usize) {
    let mut worst: f64 = 0.0;
    let mut n = 0;
    for (i, &d) in m.vertex_dimensions.iter().enumerate() {
        if d == 2 {
            worst = worst.max(dist(m.vertex(i as u32)));
            n += 1;
        }
    }
    (worst, n)
}

fn torus_distance(p: DVec3) -> f64 {
    ((((p.x * p.x + p.y * p.y).sqrt() - 1.0).powi(2) + p.z * p.z).sqrt() - 0.4).abs()
}

#[test]
fn implicit_sphere_boundary_vertices_lie_on_the_sphere() {
    let m = mesh(builtin("sphere", None).unwrap());
    let (worst, n) = worst_boundary_vertex(&m, |p| (p.length() - 1.0).abs());
    assert!(n > 300, "{n} boundary vertices");
    // Bounding radius 2.
    assert!(worst <= 1e-12 * 2.0, "a boundary vertex is {worst:e} off the sphere");
}

#[test]
fn implicit_torus_boundary_vertices_lie_on_the_torus() {
    let m = mesh(builtin("torus", None).unwrap());
    let (worst, n) = worst_boundary_vertex(&m, torus_distance);
    assert!(n > 300, "{n} boundary vertices");
    assert!(worst <= 1e-12 * 2.0, "a boundary vertex is {worst:e} off the torus");
}

#[test]
fn rust_function_boundary_vertices_lie_on_the_zero_set() {
    // An ellipsoid given as a Rust function (not a distance: the polish follows the zero,
    // not a gradient's scale).
    let f = |p: DVec3| 3.0 * (p.x * p.x + 2.0 * p.y * p.y + 4.0 * p.z * p.z - 1.0);
    let d = implicit_domain(f, Bounds::Sphere { center: DVec3::ZERO, radius: 1.5 }, 1e-3, "ellipsoid").unwrap();
    let m = mesh(Box::new(d));
    // Distance to the zero set from the value: |f| / |grad f| to first order.
    let dist = |p: DVec3| f(p).abs() / (3.0 * DVec3::new(2.0 * p.x, 4.0 * p.y, 8.0 * p.z).length());
    let (worst, n) = worst_boundary_vertex(&m, dist);
    assert!(n > 100, "{n} boundary vertices");
    assert!(worst <= 1e-12 * 1.5, "a boundary vertex is {worst:e} off the ellipsoid");
}

#[test]
fn label_domains_keep_bisection() {
    // The nested spheres are a label function: their boundary vertices are where bisection
    // left them, within its bound (1e-3 of the radius 2) and not all on the spheres.
    let m = mesh(builtin("nested_spheres", None).unwrap());
    let dist = |p: DVec3| (p.length() - 1.0).abs().min((p.length() - 0.5).abs());
    let (worst, _) = worst_boundary_vertex(&m, dist);
    assert!(worst <= 2e-3 + 1e-9 && worst > 1e-9, "{worst:e}");
}
