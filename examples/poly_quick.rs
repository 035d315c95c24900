//! Meshes an OFF surface with the elephant_s0.01 criteria and prints counts and angles (profiling aid).
use delmesh::criteria::Criteria;
use delmesh::domain::polyhedral::PolyhedralDomain;
use delmesh::geometry::DVec3;
use delmesh::model::TriangleMesh;
use delmesh::refine::{MeshOptions, Mesher};
fn read_off(path: &str) -> TriangleMesh {
    let s = std::fs::read_to_string(path).unwrap();
    let mut toks = s.split_whitespace().filter(|t| !t.starts_with('#'));
    assert_eq!(toks.next(), Some("OFF"));
    let nv: usize = toks.next().unwrap().parse().unwrap();
    let nf: usize = toks.next().unwrap().parse().unwrap();
    toks.next();
    let mut v = Vec::new();
    for _ in 0..nv { let x: f64 = toks.next().unwrap().parse().unwrap(); let y: f64 = toks.next().unwrap().parse().unwrap(); let z: f64 = toks.next().unwrap().parse().unwrap(); v.push(DVec3::new(x, y, z)); }
    let mut t = Vec::new();
    for _ in 0..nf { let k: usize = toks.next().unwrap().parse().unwrap(); let ids: Vec<u32> = (0..k).map(|_| toks.next().unwrap().parse().unwrap()).collect(); for i in 1..k-1 { t.push([ids[0], ids[i], ids[i+1]]); } }
    let n = t.len();
    TriangleMesh { vertices: v, triangles: t, patches: vec![0; n] }
}
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let m = read_off(&a[1]);
    let size: f64 = a.get(2).and_then(|s| s.parse().ok()).unwrap_or(0.01);
    let dist: f64 = a.get(3).and_then(|s| s.parse().ok()).unwrap_or(0.002);
    let t0 = std::time::Instant::now();
    let d = PolyhedralDomain::new(m, false, "elephant").unwrap();
    let td = t0.elapsed().as_secs_f64();
    let c = Criteria { facet_angle: Some(25.0), facet_size: Some(size.into()), facet_distance: Some(dist.into()), cell_radius_edge_ratio: Some(3.0), cell_size: Some(size.into()), ..Default::default() };
    let mut me = Mesher::new(Box::new(d), c, MeshOptions::default()).unwrap();
    let p = me.run().unwrap();
    let (nv, nf, nc, ns, q) = me.summary();
    println!("domain {td:.3}s {:?}\n{:?}\nnv {nv} nf {nf} nc {nc} subs {ns} mindih {:.3} fang {:.2}", me.phase_times(), p, q.min_dihedral_deg, q.min_facet_angle_deg);
    if a.get(4).is_some() { me.validate().unwrap(); println!("valid"); }
}
