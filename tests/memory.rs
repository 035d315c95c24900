//! The memory budget (`MeshOptions::max_memory_mb`, `--max-memory-mb`) and the reservation of
//! the mesher's large arrays (issue 13): a budget stops a run like the other budgets (an
//! error, a valid partial mesh, exit code 3), the counted memory never passes it and leaves
//! room for the extraction, a budget that the run fits changes nothing, and the volume phase
//! runs in the arrays reserved for it at its start.
#![cfg(not(target_arch = "wasm32"))]

#[path = "common/checker.rs"]
mod checker;
#[path = "common/support.rs"]
mod support;

use checker::{check_structure, identical, read_medit};
use delmesh::domain::implicit::builtin;
use delmesh::error::ErrorCode;
use delmesh::mesh::Mesh;
use delmesh::refine::{MeshError, MeshOptions, Mesher, Phase};
use support::{criteria, delmesh, ok, scratch, text};

const MB: f64 = 1024.0 * 1024.0;

fn sphere(max_memory_mb: Option<f64>) -> Mesher {
    let c = criteria(30.0, 0.05, 0.025, 2.0, 0.05);
    Mesher::new(builtin("sphere", None).unwrap(), c, MeshOptions { max_memory_mb, ..Default::default() }).unwrap()
}

/// Bytes of a mesh's arrays, plus the new vertex id per point that the extraction uses.
fn mesh_bytes(m: &Mesh, points: usize) -> u64 {
    (m.positions.len() * 8
        + m.vertex_dimensions.len()
        + 4 * (m.tetrahedra.len() + m.tetrahedron_labels.len())
        + 4 * (m.triangles.len() + m.triangle_subdomains.len() + m.triangle_labels.len())
        + 4 * points) as u64
}

#[test]
fn memory_budget_stops_with_a_valid_partial_mesh() {
    let mut full = sphere(None);
    full.run().unwrap();
    let full_mesh = full.mesh();
    let full_bytes = full.memory_bytes();
    assert!(full_bytes > 4 << 20, "the whole run counts {full_bytes} bytes");
    let mut reached = Vec::new();
    for mb in [1.0, 4.0, 8.0] {
        let limit = (mb * MB) as u64;
        let mut m = sphere(Some(mb));
        let mut peak = 0;
        let e = loop {
            match m.step(50) {
                Ok(p) => {
                    assert_ne!(p.phase, Phase::Done, "a budget of {mb} MB let the whole run through");
                    peak = peak.max(m.memory_bytes());
                }
                Err(e) => break e,
            }
        };
        assert_eq!(e, MeshError::MemoryLimit { limit_mb: mb });
        assert!(e.is_budget());
        assert_eq!(e.code(), ErrorCode::BudgetExceeded);
        assert!(e.to_string().contains("memory budget") && e.to_string().contains("max_memory_mb"), "{e}");
        peak = peak.max(m.memory_bytes());
        assert!(peak <= limit, "{mb} MB: the mesher counted {peak} bytes");
        let mesh = m.mesh();
        ok(check_structure(&mesh), &format!("partial mesh at {mb} MB"));
        assert!(mesh.num_triangles() > 0, "partial mesh at {mb} MB has no triangles");
        assert!(mesh.num_vertices() < full_mesh.num_vertices());
        // The budget left room for the extraction.
        let total = m.memory_bytes() + mesh_bytes(&mesh, m.triangulation().num_points());
        assert!(total <= limit, "{mb} MB: the mesher and its mesh take {total} bytes");
        // Stepping again retries, and stops at the same place.
        let v = m.progress().vertices;
        assert_eq!(m.step(10).unwrap_err(), MeshError::MemoryLimit { limit_mb: mb });
        assert_eq!(m.progress().vertices, v);
        ok(check_structure(&m.mesh()), "partial mesh after a retry");
        reached.push(v);
        // The same budget stops at the same insertion every time.
        let mut again = sphere(Some(mb));
        assert!(matches!(again.run(), Err(MeshError::MemoryLimit { .. })));
        ok(identical(&again.mesh(), &mesh), &format!("second run at {mb} MB"));
    }
    assert!(reached.windows(2).all(|w| w[0] < w[1]), "larger budgets must get further: {reached:?}");
    // A budget that the run fits changes nothing.
    let mut m = sphere(Some(2.0 * full_bytes as f64 / MB));
    m.run().unwrap();
    ok(identical(&m.mesh(), &full_mesh), "with a budget the run fits");
}

#[test]
fn volume_refinement_runs_in_the_arrays_reserved_for_it() {
    let mut m = sphere(None);
    while m.phase() != Phase::Volume {
        m.step(1 << 20).unwrap();
    }
    let tri = m.triangulation();
    let (cells, points) = (tri.cell_slots(), tri.point_slots());
    m.run().unwrap();
    let tri = m.triangulation();
    // No growth during the volume phase (the estimate was large enough), and not much
    // more than needed (it was not wasteful).
    assert_eq!((tri.cell_slots(), tri.point_slots()), (cells, points), "the arrays grew during volume refinement");
    let used = tri.num_cells() as f64 / cells as f64;
    assert!(used > 0.8, "{} cells in {cells} slots", tri.num_cells());
    let used = tri.num_points() as f64 / points as f64;
    assert!(used > 0.8, "{} points in {points} slots", tri.num_points());
}

#[test]
fn cli_memory_budget_writes_the_partial_mesh_and_exits_3() {
    let out = scratch("memory-partial.mesh");
    let _ = std::fs::remove_file(&out);
    let path = out.to_str().unwrap();
    let sizes = ["--facet-angle", "30", "--facet-size", "0.05", "--facet-distance", "0.025", "--cell-radius-edge-ratio", "2", "--cell-size", "0.05"];
    let mut args = vec!["mesh", "--implicit", "sphere", "--max-memory-mb", "4", "--out", path];
    args.extend(sizes);
    let o = delmesh(&args);
    assert_eq!(o.status.code(), Some(3), "stderr: {}", text(&o.stderr));
    let err = text(&o.stderr);
    assert!(err.contains("memory budget (4 MB)") && err.contains(path), "stderr does not say the partial mesh was written: {err}");
    let md = ok(read_medit(&std::fs::read_to_string(&out).expect("the partial mesh file")), "partial .mesh");
    let mut m = sphere(Some(4.0));
    assert!(matches!(m.run(), Err(MeshError::MemoryLimit { .. })));
    let mesh = m.mesh();
    assert_eq!(md.tetrahedra, mesh.tetrahedra);
    assert_eq!(md.triangles, mesh.triangles);
    assert_eq!(md.positions, mesh.positions);
    // --stats says the mesh is not complete.
    let mut args = vec!["mesh", "--implicit", "sphere", "--max-memory-mb", "4", "--stats"];
    args.extend(sizes);
    let o = delmesh(&args);
    assert_eq!(o.status.code(), Some(3));
    assert!(text(&o.stdout).contains("\"complete\":false"), "{}", text(&o.stdout));
    for bad in ["0", "-1", "nan", "lots"] {
        let o = delmesh(&["mesh", "--implicit", "sphere", "--max-memory-mb", bad]);
        assert_eq!(o.status.code(), Some(2), "--max-memory-mb {bad}: {}", text(&o.stderr));
        assert!(text(&o.stderr).contains("--max-memory-mb"), "{}", text(&o.stderr));
    }
}
