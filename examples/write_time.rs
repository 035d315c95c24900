//! Time of each writer on the sphere at a size (default 0.025), into a file and into
//! io::sink, best of 5 (writer profiling aid): `cargo run --release --example write_time [SIZE]`.
use delmesh::criteria::{Criteria, SizingField};
use delmesh::io::{medit, msh, off, vtu};
use delmesh::refine::{MeshOptions, Mesher};
use std::io::{BufWriter, Write};
use std::time::Instant;

fn main() {
    let s: f64 = std::env::args().nth(1).map(|a| a.parse().unwrap()).unwrap_or(0.025);
    let c = Criteria {
        facet_angle: Some(30.0),
        facet_size: Some(SizingField::Constant(s)),
        facet_distance: Some(SizingField::Constant(s / 2.0)),
        cell_radius_edge_ratio: Some(2.0),
        cell_size: Some(SizingField::Constant(s)),
        ..Default::default()
    };
    let d = delmesh::domain::implicit::builtin("sphere", None).unwrap();
    let mut m = Mesher::new(d, c, MeshOptions::default()).unwrap();
    let t = Instant::now();
    m.run().unwrap();
    let mesh_s = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let mesh = m.mesh();
    println!("meshing {mesh_s:.3} s, extracting {:.3} s, {} tetrahedra", t.elapsed().as_secs_f64(), mesh.num_tetrahedra());
    type W<'a> = &'a mut dyn Write;
    type Writer<'a> = &'a dyn Fn(W) -> std::io::Result<()>;
    let writers: [(&str, Writer); 6] = [
        ("mesh", &|w| medit::write_medit(w, &mesh)),
        ("vtu", &|w| vtu::write_vtu(w, &mesh)),
        ("msh", &|w| msh::write_msh(w, &mesh, false)),
        ("msh-binary", &|w| msh::write_msh(w, &mesh, true)),
        ("off", &|w| off::write_off(w, &mesh)),
        ("stl", &|w| off::write_stl(w, &mesh)),
    ];
    let path = std::env::temp_dir().join("delmesh-write-time.out");
    for (name, f) in writers {
        let best = |to_file: bool| {
            (0..5)
                .map(|_| {
                    let t = Instant::now();
                    if to_file {
                        let mut w = BufWriter::with_capacity(1 << 16, std::fs::File::create(&path).unwrap());
                        f(&mut w).unwrap();
                        w.flush().unwrap();
                    } else {
                        f(&mut std::io::sink()).unwrap();
                    }
                    t.elapsed().as_secs_f64()
                })
                .fold(f64::INFINITY, f64::min)
        };
        let (file, sink) = (best(true), best(false));
        let bytes = std::fs::metadata(&path).unwrap().len();
        println!("{name:>10}: file {file:.3} s, sink {sink:.3} s, {:.1} MB, {:.1}% of meshing", bytes as f64 / 1e6, 100.0 * file / mesh_s);
    }
    let _ = std::fs::remove_file(&path);
}
