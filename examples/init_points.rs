//! Prints a polyhedral domain's initial points for a size (debugging aid).
use delmesh::domain::polyhedral::PolyhedralDomain;
use delmesh::domain::Domain;
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let bytes = std::fs::read(&a[1]).unwrap();
    let m = delmesh::io::readers::read_surface(&bytes, None).unwrap();
    let size: f64 = a[2].parse().unwrap();
    let d = PolyhedralDomain::new(m, false, "x").unwrap();
    for p in d.initial_points(size, 0).unwrap() {
        println!("{:?} label {}", p.point, d.label(p.point).unwrap());
    }
}
