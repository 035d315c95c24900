//! Triangulation tests (native). The same cases run on wasm32 in tests/wasm.rs.
#![cfg(not(target_arch = "wasm32"))]

#[path = "common/pointsets.rs"]
mod pointsets;
#[path = "common/delaunay_cases.rs"]
mod cases;

use cases::*;

#[test]
fn random_points_in_a_cube() {
    case_random_cube(2000);
}

#[test]
fn random_points_on_a_sphere() {
    case_sphere(1500);
}

#[test]
fn small_grid_brute_force() {
    case_grid(7, true);
}

#[test]
fn grid_30_cubed() {
    case_grid(30, false);
}

#[test]
fn cospherical_points() {
    case_cospherical();
}

#[test]
fn points_on_planes() {
    case_planes(3000);
}

#[test]
fn duplicates_are_reported() {
    case_duplicates(500);
}

#[test]
fn weighted_points_with_hidden() {
    case_weighted(1500);
}

#[test]
fn remove_half_random() {
    case_remove_half(&pointsets::uniform_cube(1200, 20), None, 25);
}

#[test]
fn remove_half_grid() {
    case_remove_half(&pointsets::grid(6), None, 10);
}

#[test]
fn remove_half_sphere() {
    // Every vertex is on the hull: removals exercise infinite cells.
    case_remove_half(&pointsets::on_sphere(400, 21), None, 10);
}

#[test]
fn move_vertices() {
    case_move(800, 400);
}

#[test]
fn weighted_move_and_remove() {
    case_weighted_move_and_remove(600);
}

#[test]
fn conflict_zone_and_dual() {
    case_conflict_zone_and_dual(500);
}

#[test]
fn lower_dimensional_and_invalid_input() {
    case_lower_dimensional_and_invalid();
}
