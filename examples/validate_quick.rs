//! Meshes a surface file and runs `Mesher::validate` (debugging aid).
use delmesh::criteria::Criteria;
use delmesh::domain::polyhedral::PolyhedralDomain;
use delmesh::refine::{MeshOptions, Mesher};
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let bytes = std::fs::read(&a[1]).unwrap();
    let m = delmesh::io::readers::read_surface(&bytes, None).unwrap();
    let size: f64 = a.get(2).and_then(|s| s.parse().ok()).unwrap_or(0.01);
    let dist: f64 = a.get(3).and_then(|s| s.parse().ok()).unwrap_or(0.002);
    let d = PolyhedralDomain::new(m, false, "input").unwrap();
    let c = Criteria { facet_angle: Some(25.0), facet_size: Some(size.into()), facet_distance: Some(dist.into()), cell_radius_edge_ratio: Some(3.0), cell_size: Some(size.into()), ..Default::default() };
    let mut me = Mesher::new(Box::new(d), c, MeshOptions::default()).unwrap();
    let p = me.run().unwrap();
    println!("{p:?}");
    println!("{:?}", me.validate());
}
