//! Debugging aid: mesh a surface with features up to a vertex budget and report which
//! surface facets still fail the criteria, by reason and vertex dimensions.
use delmesh::criteria::{Criteria, FacetInfo, SizingField};
use delmesh::refine::{MeshOptions, Mesher};
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let path = &a[1];
    let edge: f64 = a[2].parse().unwrap();
    let size: f64 = a[3].parse().unwrap();
    let dist: f64 = a[4].parse().unwrap();
    let maxv: usize = a[5].parse().unwrap();
    let bytes = std::fs::read(path).unwrap();
    let m = delmesh::io::readers::read_surface(&bytes, None).unwrap();
    let mut d = delmesh::domain::polyhedral::PolyhedralDomain::new(m, false, "x").unwrap();
    let g = d.detect_features(60.0);
    let c = Criteria { facet_angle: Some(25.0), facet_size: Some(size.into()), facet_distance: Some(dist.into()), edge_size: Some(SizingField::Constant(edge)), ..Default::default() };
    let crit = c.clone();
    let mut mesher = Mesher::new(Box::new(d), c, MeshOptions { surface_only: true, max_vertices: Some(maxv), features: Some(g), ..Default::default() }).unwrap();
    let r = mesher.run();
    println!("run: {:?} {:?}", r.as_ref().map(|p| p.vertices), r.as_ref().err());
    let cx = mesher.complex().unwrap();
    let tri = cx.triangulation();
    let mut by: std::collections::BTreeMap<String, usize> = Default::default();
    let mut ex = Vec::new();
    for id in cx.facet_ids() {
        let f = cx.facet(id);
        let info = FacetInfo { tri: f.verts.map(|x| tri.point(delmesh::VertexId(x))), center: f.center, radius: f.radius, sides: f.sides, weights: f.verts.map(|x| tri.weight(delmesh::VertexId(x))) };
        if let Some((_, why)) = crit.facet_is_bad(&info) {
            let mut dims: Vec<u8> = f.key.iter().map(|&x| cx.vertex_dimension(x)).collect();
            dims.sort();
            let k = format!("{why:?} dims {dims:?} stuck {}", f.stuck);
            *by.entry(k).or_default() += 1;
            if ex.len() < 8 && !f.stuck { ex.push((f.key, f.radius, f.center, info.tri, f.key.map(|x| tri.weight(delmesh::VertexId(x))))); }
        }
    }
    for (k, n) in by { println!("{n:6} {k}"); }
    for e in ex { println!("{e:?}"); }
}
