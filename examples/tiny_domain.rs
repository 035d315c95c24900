//! A domain far smaller than the default tolerances: checks the warnings and the time limit (debugging aid).
use delmesh::criteria::Criteria;
use delmesh::domain::implicit::implicit_domain;
use delmesh::domain::labeled::Bounds;
use delmesh::geometry::DVec3;
use delmesh::refine::{MeshOptions, Mesher};
fn main() {
    let d = implicit_domain(|p: DVec3| p.length_squared() - 1e-30, Bounds::Sphere { center: DVec3::ZERO, radius: 1e-14 }, 1e-3, "tiny").unwrap();
    let mut m = Mesher::new(Box::new(d), Criteria::default(), MeshOptions { time_limit: Some(5.0), ..Default::default() }).unwrap();
    for w in m.warnings() { println!("warning: {w}"); }
    let t = std::time::Instant::now();
    let r = m.run();
    println!("{:?} {:?} in {:.2}s", r.map(|p| p.vertices), m.progress(), t.elapsed().as_secs_f64());
}
