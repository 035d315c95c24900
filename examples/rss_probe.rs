//! Peak memory after each stage of meshing the sphere at a size (memory profiling aid).
use delmesh::criteria::Criteria;
use delmesh::refine::{MeshOptions, Mesher};
fn hwm() -> String { std::fs::read_to_string("/proc/self/status").unwrap().lines().filter(|l| l.starts_with("VmHWM")||l.starts_with("VmRSS")).collect::<Vec<_>>().join(" ") }
fn main() {
    let s: f64 = std::env::args().nth(1).and_then(|x| x.parse().ok()).unwrap_or(0.05);
    let name = std::env::args().nth(2).unwrap_or_else(|| "sphere".into());
    let d = delmesh::domain::implicit::builtin(&name, None).unwrap();
    let c = Criteria { facet_angle: Some(30.0), facet_size: Some(s.into()), facet_distance: Some(std::env::args().nth(3).and_then(|x| x.parse::<f64>().ok()).unwrap_or(0.025).into()), cell_radius_edge_ratio: Some(2.0), cell_size: Some(s.into()), ..Default::default() };
    let mut m = Mesher::new(d, c, MeshOptions::default()).unwrap();
    m.step(1).unwrap(); println!("after init {}", hwm());
    while m.step(1000).unwrap().phase != delmesh::refine::Phase::Done {}
    println!("after run {} cells cap {} live {} finite {} verts {}", hwm(), m.triangulation().cell_capacity(), m.triangulation().num_cells(), m.triangulation().num_finite_cells(), m.triangulation().num_vertices());
    let mesh = m.mesh(); println!("after mesh {} (tets {})", hwm(), mesh.num_tetrahedra());
    let q = mesh.quality(); println!("after quality {} {}", hwm(), q.min_dihedral_deg);
}
