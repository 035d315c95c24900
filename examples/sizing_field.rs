//! Meshes the unit sphere with sizes given as Rust functions of the point (graded along x and
//! z), optimizes it (the default stages) and writes Medit `.mesh` to the path given
//! (`sizing_field OUT.mesh`). The same fields
//! written in JavaScript must give the same bytes: tests/js/sizing.test.mjs compares them.
use delmesh::criteria::{Criteria, SizingField};
use delmesh::refine::{MeshOptions, Mesher};
use std::sync::Arc;

fn main() {
    let out = std::env::args().nth(1).expect("usage: sizing_field OUT.mesh");
    let d = delmesh::domain::implicit::builtin("sphere", None).unwrap();
    // tests/js/sizing.test.mjs writes these with the same operations, in the same order.
    let facet_size = |p: delmesh::geometry::DVec3| 0.05 + 0.05 * p.x * p.x;
    let cell_size = |p: delmesh::geometry::DVec3| 0.04 + 0.06 * p.z.abs();
    let c = Criteria {
        facet_angle: Some(30.0),
        facet_size: Some(SizingField::Function(Arc::new(facet_size))),
        facet_distance: Some(0.02.into()),
        cell_radius_edge_ratio: Some(2.0),
        cell_size: Some(SizingField::Function(Arc::new(cell_size))),
        ..Default::default()
    };
    let mut m = Mesher::new(d, c, MeshOptions::default()).unwrap();
    m.run().unwrap();
    // Then the default optimization, as the JavaScript API runs it.
    let criteria = m.criteria().clone();
    let (cx, d) = m.into_parts();
    let mut cx = cx.unwrap();
    let mut o = delmesh::optimize::Optimizer::new(&Default::default(), Some(&criteria)).unwrap();
    o.run(&mut cx, d.as_ref()).unwrap();
    let mesh = delmesh::mesh::Mesh::from_complex(&cx);
    let file = std::io::BufWriter::new(std::fs::File::create(&out).unwrap());
    delmesh::io::medit::write_medit(file, &mesh).unwrap();
    eprintln!("{} vertices, {} tetrahedra -> {out}", mesh.num_vertices(), mesh.num_tetrahedra());
}
