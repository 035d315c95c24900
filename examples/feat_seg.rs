//! Debugging aid: mesh fandisk with features (surface only) and print the mesh edges near a segment.
use delmesh::criteria::{Criteria, SizingField};
use delmesh::geometry::DVec3;
use delmesh::refine::{MeshOptions, Mesher};
fn main() {
    let a: Vec<f64> = std::env::args().skip(2).map(|s| s.parse().unwrap()).collect();
    let (p, q) = (DVec3::new(a[0], a[1], a[2]), DVec3::new(a[3], a[4], a[5]));
    let bytes = std::fs::read(std::env::args().nth(1).unwrap()).unwrap();
    let m = delmesh::io::readers::read_surface(&bytes, None).unwrap();
    let mut d = delmesh::domain::polyhedral::PolyhedralDomain::new(m, false, "x").unwrap();
    let g = d.detect_features(60.0);
    for (k, c) in g.curves.iter().enumerate() {
        if c.points.iter().any(|x| (*x - p).length() < 1e-9) { println!("curve {k} contains p: {} pts closed {}", c.points.len(), c.closed); }
    }
    let c = Criteria { facet_angle: Some(25.0), facet_size: Some(0.05.into()), facet_distance: Some(0.005.into()), cell_radius_edge_ratio: Some(3.0), cell_size: Some(0.05.into()), edge_size: Some(SizingField::Constant(std::env::var("EDGE").map(|s| s.parse().unwrap()).unwrap_or(0.025))), ..Default::default() };
    let mut mesher = Mesher::new(Box::new(d), c, MeshOptions { features: Some(g), ..Default::default() }).unwrap();
    mesher.run().unwrap();
    let mesh = mesher.mesh();
    let seg = |x: DVec3| { let dd = q - p; let t = ((x - p).dot(dd) / dd.length_squared()).clamp(0.0, 1.0); ((p + dd * t - x).length(), t) };
    for (k, v) in (0..mesh.num_vertices() as u32).map(|v| (v, mesh.vertex(v))).filter(|(_, v)| seg(*v).0 < 1e-6) {
        println!("vertex {k} at {v:?} t {:.4} dim {}", seg(v).1, mesh.vertex_dimensions[k as usize]);
    }
    for e in mesh.feature_edges.chunks(2) {
        let (a, b) = (mesh.vertex(e[0]), mesh.vertex(e[1]));
        if seg(a).0 < 1e-6 || seg(b).0 < 1e-6 { println!("feature edge {e:?}: t {:.4} {:.4} d {:.2e} {:.2e}", seg(a).1, seg(b).1, seg(a).0, seg(b).0); }
    }
    let mut n = 0;
    for t in mesh.triangles.chunks(3) {
        for i in 0..3 { let (a, b) = (t[i], t[(i+1)%3]); let (pa, pb) = (mesh.vertex(a), mesh.vertex(b));
            if seg(pa).0 < 1e-9 && seg(pb).0 < 1e-9 { n += 1; println!("boundary edge {a}-{b} t {:.4} {:.4}", seg(pa).1, seg(pb).1); } }
    }
    println!("{n} boundary half-edges on the segment");
}
