//! Average cavity size (cells, boundary facets) of BRIO insertions of 100k random points (profiling aid).
use delmesh::delaunay::Triangulation;
use delmesh::geometry::DVec3;
use delmesh::rng::Rng;
fn main() {
    let n = 100_000;
    let mut r = Rng::new(0);
    let pts: Vec<DVec3> = (0..n).map(|_| DVec3::new(r.next_f64(), r.next_f64(), r.next_f64())).collect();
    let order = delmesh::delaunay::brio_order(&pts, 0);
    let mut t = Triangulation::new();
    let (mut cav, mut bnd, mut k) = (0usize, 0usize, 0usize);
    for &i in &order {
        if t.is_3d() {
            let z = t.conflict_zone(pts[i as usize], 0.0, None).unwrap().unwrap();
            cav += z.cells.len();
            bnd += z.boundary.len();
            k += 1;
        }
        t.insert(pts[i as usize], None).unwrap();
    }
    println!("avg cavity {:.2} boundary {:.2} cells/vertex {:.2}", cav as f64 / k as f64, bnd as f64 / k as f64, t.num_finite_cells() as f64 / n as f64);
}
