//! Triangulation tests on wasm32 (run under node by `wasm-pack test --node --release -- --test
//! wasm`, see scripts/test.sh). The cases are the ones of the native suite, tests/delaunay.rs,
//! shared through tests/common/, at smaller sizes: every test here finishes in a few seconds
//! in release, well under the test runner's time limit.
//!
//! Node is wasm-bindgen-test's default environment, so no `wasm_bindgen_test_configure!` is
//! needed. Do not add `run_in_browser` here: browser runs get their own test target.
#![cfg(target_arch = "wasm32")]

#[path = "common/pointsets.rs"]
mod pointsets;
#[path = "common/delaunay_cases.rs"]
mod cases;

#[allow(dead_code)]
#[path = "../fuzz/src/lib.rs"]
mod fuzz_targets;

use cases::*;
use wasm_bindgen_test::wasm_bindgen_test;

/// Fuzz regressions (tests/fuzz_regressions.rs) in wasm32: coordinates of 1e-300 beside
/// coordinates of 1 (big-integer fallback of the predicates).
#[wasm_bindgen_test]
fn fuzz_triangulation_tiny_coordinates() {
    for input in [
        &include_bytes!("data/bad/triangulation_tiny_coordinates_orient3d_zero.bin")[..],
        &include_bytes!("data/bad/triangulation_tiny_coordinates_remove_out_of_bounds.bin")[..],
        &include_bytes!("data/bad/triangulation_tiny_coordinates_1.bin")[..],
        &include_bytes!("data/bad/triangulation_tiny_coordinates_2.bin")[..],
        &include_bytes!("data/bad/triangulation_tiny_coordinates_3.bin")[..],
    ] {
        fuzz_targets::triangulation(input);
    }
}

#[wasm_bindgen_test]
fn random_points_in_a_cube() {
    case_random_cube(400);
}

#[wasm_bindgen_test]
fn random_points_on_a_sphere() {
    case_sphere(300);
}

#[wasm_bindgen_test]
fn small_grid_brute_force() {
    case_grid(5, true);
}

#[wasm_bindgen_test]
fn grid_12_cubed() {
    case_grid(12, false);
}

#[wasm_bindgen_test]
fn cospherical_points() {
    case_cospherical();
}

#[wasm_bindgen_test]
fn points_on_planes() {
    case_planes(600);
}

#[wasm_bindgen_test]
fn duplicates_are_reported() {
    case_duplicates(200);
}

#[wasm_bindgen_test]
fn weighted_points_with_hidden() {
    case_weighted(300);
}

#[wasm_bindgen_test]
fn remove_half_random() {
    case_remove_half(&pointsets::uniform_cube(300, 20), None, 25);
}

#[wasm_bindgen_test]
fn remove_half_grid() {
    case_remove_half(&pointsets::grid(5), None, 10);
}

#[wasm_bindgen_test]
fn remove_half_sphere() {
    // Every vertex is on the hull: removals exercise infinite cells.
    case_remove_half(&pointsets::on_sphere(150, 21), None, 10);
}

#[wasm_bindgen_test]
fn move_vertices() {
    case_move(200, 100);
}

#[wasm_bindgen_test]
fn weighted_move_and_remove() {
    case_weighted_move_and_remove(200);
}

#[wasm_bindgen_test]
fn conflict_zone_and_dual() {
    case_conflict_zone_and_dual(200);
}

#[wasm_bindgen_test]
fn lower_dimensional_and_invalid_input() {
    case_lower_dimensional_and_invalid();
}
