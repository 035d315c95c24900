//! Meshes a built-in implicit shape: `mesh_quick [NAME] [SIZE] [DISTANCE] [surface]` (profiling aid).
use delmesh::criteria::Criteria;
use delmesh::refine::{MeshOptions, Mesher};
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let name = args.get(1).map(|s| s.as_str()).unwrap_or("sphere");
    let size: f64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(0.05);
    let dist: f64 = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(0.025);
    let surface_only = args.get(4).map(|s| s == "surface").unwrap_or(false);
    let d = delmesh::domain::implicit::builtin(name, None).unwrap();
    let c = Criteria {
        facet_angle: Some(30.0),
        facet_size: Some(size.into()),
        facet_distance: Some(dist.into()),
        cell_radius_edge_ratio: Some(2.0),
        cell_size: Some(size.into()),
        ..Default::default()
    };
    let t = std::time::Instant::now();
    let mut m = Mesher::new(d, c, MeshOptions { surface_only, ..Default::default() }).unwrap();
    let p = m.run().unwrap();
    let el = t.elapsed().as_secs_f64();
    let mesh = m.mesh();
    let q = mesh.quality();
    println!("{p:?}\n{:?}\ntime {el:.3}s nv {} nt {} nf {} {:?}", m.phase_times(), mesh.num_vertices(), mesh.num_tetrahedra(), mesh.num_triangles(), q);
    if args.get(5).is_some() { m.validate().unwrap(); println!("valid"); }
}
