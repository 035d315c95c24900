//! Inputs that crashed a fuzz target (fuzz/, `bash scripts/fuzz.sh`), kept in tests/data/bad/
//! and run through the same target code (fuzz/src/lib.rs): each must now run without a
//! panic. Named after what went wrong.
#![cfg(not(target_arch = "wasm32"))]

#[allow(dead_code)]
#[path = "../fuzz/src/lib.rs"]
mod targets;

fn bad(name: &str) -> Vec<u8> {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/bad").join(name);
    std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

// ----- triangulation: coordinates of 1e-300 beside coordinates of 1 -------------------------
//
// Found by the `triangulation` target: points whose coordinates span more than 2^150 in
// magnitude (e.g. (5.9e-91, 2.3e-264, 2.0e-288) among grid points of size 1). Expansion
// arithmetic underflowed in the exact fallbacks, so orient3d read a positive cell as flat,
// insphere decided wrongly, removal indexed past its arrays and sanity_check failed. The
// predicates now fall back to big integers for such inputs (src/geometry/bigint.rs).

#[test]
fn triangulation_tiny_coordinates_orient3d_zero() {
    targets::triangulation(&bad("triangulation_tiny_coordinates_orient3d_zero.bin"));
}

#[test]
fn triangulation_tiny_coordinates_remove_out_of_bounds() {
    targets::triangulation(&bad("triangulation_tiny_coordinates_remove_out_of_bounds.bin"));
}

#[test]
fn triangulation_tiny_coordinates_1() {
    targets::triangulation(&bad("triangulation_tiny_coordinates_1.bin"));
}

#[test]
fn triangulation_tiny_coordinates_2() {
    targets::triangulation(&bad("triangulation_tiny_coordinates_2.bin"));
}

#[test]
fn triangulation_tiny_coordinates_3() {
    targets::triangulation(&bad("triangulation_tiny_coordinates_3.bin"));
}

/// The seed corpus of every Rust target runs clean (a smoke test of the targets themselves).
#[test]
fn fuzz_seed_corpora_run_clean() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz/corpus");
    let mut n = 0;
    for (name, target) in targets::TARGETS {
        let dir = root.join(name);
        let files = std::fs::read_dir(&dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
        for f in files {
            let path = f.unwrap().path();
            target(&std::fs::read(&path).unwrap());
            n += 1;
        }
    }
    assert!(n >= 20, "only {n} seed inputs");
}
