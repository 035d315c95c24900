use delmesh::domain::features::detect;
fn main() {
    let path = std::env::args().nth(1).unwrap();
    let angle: f64 = std::env::args().nth(2).map(|s| s.parse().unwrap()).unwrap_or(60.0);
    let bytes = std::fs::read(&path).unwrap();
    let m = delmesh::io::readers::read_surface(&bytes, None).unwrap();
    let sides = vec![(1, 0); m.triangles.len()];
    let d = detect(&m.vertices, &m.triangles, &sides, angle);
    let mut np: Vec<i32> = d.patches.clone(); np.sort(); np.dedup();
    println!("corners {} curves {} feature edges {} patches {}", d.graph.corners.len(), d.graph.curves.len(), d.feature_edges, np.len());
    for size in [0.025, 0.005] {
        let t = std::time::Instant::now();
        let p = delmesh::refine::protect::protect(&d.graph, &delmesh::criteria::SizingField::Constant(size), None, 1e-5);
        let rmin = p.balls.iter().map(|b| b.radius).fold(f64::INFINITY, f64::min);
        println!("edge_size {size}: {} balls, {} rounds, {:.3} s, min radius {rmin:.2e}, warnings {:?}", p.balls.len(), p.rounds, t.elapsed().as_secs_f64(), p.warnings);
        // Every polyline point of every curve is a ball center.
        for (k, c) in d.graph.curves.iter().enumerate() {
            for (j, q) in c.points.iter().enumerate() {
                if !p.chains[k].iter().any(|&b| (p.balls[b as usize].center - *q).length() < 1e-12) {
                    println!("  curve {k} ({} pts, len {:.4}, start {:?} end {:?}): point {j} {:?} (turn {:.2e}) is no center", c.points.len(), c.length(), c.start, c.end, q, c.turning_angle(j));
                }
            }
        }
    }
}
// appended
pub fn _unused() {}
