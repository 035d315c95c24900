//! Peak memory after each stage of meshing liver_s3 (memory profiling aid).
fn hwm() -> String { std::fs::read_to_string("/proc/self/status").unwrap().lines().filter(|l| l.starts_with("VmHWM")||l.starts_with("VmRSS")).collect::<Vec<_>>().join(" ") }
fn main() {
    let b = std::fs::read("tests/data/liver.inr.gz").unwrap();
    println!("read {}", hwm());
    let img = delmesh::io::readers::read_image(&b, None).unwrap();
    println!("decoded {} {}", hwm(), img.voxels.len());
    let d = delmesh::domain::image::labeled_image_domain(std::sync::Arc::new(img), delmesh::domain::image::LabelInterpolation::Smooth, 1e-3, "liver").unwrap();
    println!("domain {}", hwm());
    let c = delmesh::criteria::Criteria { facet_angle: Some(30.0), facet_size: Some(3.0.into()), facet_distance: Some(1.0.into()), cell_radius_edge_ratio: Some(3.0), cell_size: Some(3.0.into()), ..Default::default() };
    let mut m = delmesh::refine::Mesher::new(d, c, Default::default()).unwrap();
    m.step(1).unwrap(); println!("init {}", hwm());
    m.run().unwrap(); println!("run {}", hwm());
}
