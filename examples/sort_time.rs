//! Time of the BRIO order of 1M random points (profiling aid).
fn main() {
    let (pts, _) = delmesh::delaunay::random_points(1_000_000, 0, false);
    let t = std::time::Instant::now();
    let o = delmesh::delaunay::brio_order(&pts, 0);
    println!("brio {:.3}s {}", t.elapsed().as_secs_f64(), o[0]);
}
