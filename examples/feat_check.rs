//! Debugging aid: mesh a surface with features and report triangle angles by vertex dimensions
//! and the boundary topology.
use delmesh::criteria::{Criteria, SizingField};
use delmesh::refine::{MeshOptions, Mesher};
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let (edge, size, dist): (f64, f64, f64) = (a[2].parse().unwrap(), a[3].parse().unwrap(), a[4].parse().unwrap());
    let bytes = std::fs::read(&a[1]).unwrap();
    let m = delmesh::io::readers::read_surface(&bytes, None).unwrap();
    let mut d = delmesh::domain::polyhedral::PolyhedralDomain::new(m, false, "x").unwrap();
    let g = d.detect_features(60.0);
    let c = Criteria { facet_angle: Some(25.0), facet_size: Some(size.into()), facet_distance: Some(dist.into()), cell_radius_edge_ratio: Some(3.0), cell_size: Some(size.into()), edge_size: Some(SizingField::Constant(edge)), ..Default::default() };
    let mut mesher = Mesher::new(Box::new(d), c, MeshOptions { features: Some(g), ..Default::default() }).unwrap();
    let t = std::time::Instant::now();
    mesher.run().unwrap();
    println!("meshed in {:.2} s", t.elapsed().as_secs_f64());
    let mesh = mesher.mesh();
    let mut worst = [180.0f64; 4];
    let mut count_lt = [0usize; 4];
    for t in mesh.triangles.chunks(3) {
        let p: Vec<_> = t.iter().map(|&i| mesh.vertex(i)).collect();
        let ang = delmesh::geometry::construct::triangle_min_angle_deg(p[0], p[1], p[2]);
        let mind = t.iter().map(|&i| mesh.vertex_dimensions[i as usize]).min().unwrap() as usize;
        worst[mind] = worst[mind].min(ang);
        if ang < 25.0 - 1e-9 { count_lt[mind] += 1; }
    }
    println!("min facet angle by lowest vertex dimension (0,1,2): {:?}; below 25: {:?} of {}", &worst[..3], &count_lt[..3], mesh.num_triangles());
    // Boundary topology.
    let mut edges: std::collections::HashMap<(u32, u32), usize> = Default::default();
    for t in mesh.triangles.chunks(3) { for k in 0..3 { let (a, b) = (t[k], t[(k + 1) % 3]); *edges.entry((a.min(b), a.max(b))).or_default() += 1; } }
    let nonman = edges.values().filter(|&&n| n != 2).count();
    let mut vs: Vec<u32> = mesh.triangles.clone(); vs.sort(); vs.dedup();
    println!("V {} E {} F {} chi {} non-manifold edges {}", vs.len(), edges.len(), mesh.num_triangles(), vs.len() as i64 - edges.len() as i64 + mesh.num_triangles() as i64, nonman);
    println!("feature edges {} corners {} quality {:?}", mesh.num_feature_edges(), mesh.num_corners(), mesh.quality().min_dihedral_deg);
    debug_balls(&mesher);
    let v = mesher.validate();
    println!("validate: {:?}", v.err());
}

#[allow(dead_code)]
pub fn debug_balls(mesher: &delmesh::refine::Mesher) {
    use delmesh::{CellId, VertexId};
    let cx = mesher.complex().unwrap();
    let tri = cx.triangulation();
    let mut n = 0;
    for c in tri.cells() {
        for i in 0..4 {
            let Some(f) = cx.surface_facet(c.0, i) else { continue };
            let pw: Vec<f64> = f.key.iter().map(|&x| (tri.point(VertexId(x)) - f.center).length_squared() - tri.weight(VertexId(x))).collect();
            if (pw[0] - pw[1]).abs() > 1e-6 * (1.0 + f.radius * f.radius) || (pw[0] - pw[2]).abs() > 1e-6 {
                n += 1;
                if n > 3 { continue; }
                let (nb, _) = tri.neighbor(c, i);
                println!("facet {:?} pw {:?} cell {} {:?} nb {} {:?}", f.key, pw, c.0, tri.cell_raw(c.0), nb.0, tri.cell_raw(nb.0));
                println!("  cc {:?} cc_nb {:?} center {:?} dual {:?}", tri.orthocenter(c), tri.orthocenter(nb), f.center, tri.dual(c, i));
                let v = tri.cell_raw(c.0);
                let pts: Vec<_> = v.iter().filter(|&&x| x != u32::MAX).map(|&x| (tri.point(VertexId(x)), tri.weight(VertexId(x)))).collect();
                println!("  pts {:?}", pts);
                let _ = CellId(0);
            }
        }
    }
    println!("{n} bad facet sides");
}
