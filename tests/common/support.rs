//! Helpers shared by the integration tests (criteria, scratch files, running the `delmesh`
//! binary, a cube's faces). Each test file includes it with `#[path]`.
#![allow(dead_code)]

use delmesh::criteria::{Criteria, SizingField};
use std::path::PathBuf;
use std::process::{Command, Output};

/// CGAL-style criteria: angle, facet size, facet distance, radius-edge ratio, cell size.
pub fn criteria(angle: f64, fsize: f64, fdist: f64, rer: f64, csize: f64) -> Criteria {
    Criteria {
        facet_angle: Some(angle),
        facet_size: Some(SizingField::Constant(fsize)),
        facet_distance: Some(SizingField::Constant(fdist)),
        cell_radius_edge_ratio: Some(rer),
        cell_size: Some(SizingField::Constant(csize)),
        ..Default::default()
    }
}

/// The criteria of the sharp-feature tests: facet angle 25, facet and cell size `size`, facet
/// distance `dist`, radius-edge ratio 3, and `edge` between protecting balls.
pub fn feature_criteria(edge: f64, size: f64, dist: f64) -> Criteria {
    Criteria { edge_size: Some(SizingField::Constant(edge)), ..criteria(25.0, size, dist, 3.0, size) }
}

/// A unique scratch path for this test binary's run.
pub fn scratch(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("{}-tests-{}", env!("CARGO_CRATE_NAME"), std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

pub fn ok<T>(r: Result<T, String>, what: &str) -> T {
    r.unwrap_or_else(|e| panic!("{what}: {e}"))
}

/// Runs the `delmesh` binary built for the tests.
pub fn delmesh(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_delmesh"))
        .args(args)
        .output()
        .expect("running delmesh")
}

/// A process's output as text (it must be UTF-8).
pub fn text(b: &[u8]) -> String {
    String::from_utf8(b.to_vec()).expect("output is UTF-8")
}

/// The six faces of a cube with corners `i + 2 j + 4 k` (corner bit 0 = x, 1 = y, 2 = z), as
/// quads oriented outward.
pub const CUBE_QUADS: [[u32; 4]; 6] = [
    [0, 2, 3, 1],
    [4, 5, 7, 6],
    [0, 1, 5, 4],
    [2, 6, 7, 3],
    [0, 4, 6, 2],
    [1, 3, 7, 5],
];

/// The bytes a streaming writer writes (tests only: the library never builds whole files).
pub fn written(f: impl FnOnce(&mut Vec<u8>) -> std::io::Result<()>) -> Vec<u8> {
    let mut v = Vec::new();
    f(&mut v).expect("writing into a Vec cannot fail");
    v
}

/// As [`written`], as text.
pub fn text_of(f: impl FnOnce(&mut Vec<u8>) -> std::io::Result<()>) -> String {
    String::from_utf8(written(f)).expect("the writer writes UTF-8")
}

/// The total volume of the tetrahedra of a Medit `.mesh` file, read independently of the
/// library's writer (sections `Vertices` and `Tetrahedra`, 1-based indices).
pub fn medit_volume(path: &std::path::Path) -> f64 {
    let s = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let words: Vec<&str> = s.split_whitespace().collect();
    let section = |name: &str| words.iter().position(|w| *w == name).unwrap_or_else(|| panic!("no {name} in {}", path.display()));
    let num = |i: usize| -> f64 { words[i].parse().unwrap_or_else(|_| panic!("not a number: {}", words[i])) };
    let v = section("Vertices");
    let nv = num(v + 1) as usize;
    let pts: Vec<[f64; 3]> = (0..nv).map(|k| [num(v + 2 + 4 * k), num(v + 3 + 4 * k), num(v + 4 + 4 * k)]).collect();
    let t = section("Tetrahedra");
    let nt = num(t + 1) as usize;
    let mut vol = 0.0;
    for k in 0..nt {
        let q: Vec<[f64; 3]> = (0..4).map(|j| pts[num(t + 2 + 5 * k + j) as usize - 1]).collect();
        let d = |a: [f64; 3], b: [f64; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
        let (u, w, x) = (d(q[1], q[0]), d(q[2], q[0]), d(q[3], q[0]));
        vol += (u[0] * (w[1] * x[2] - w[2] * x[1]) - u[1] * (w[0] * x[2] - w[2] * x[0]) + u[2] * (w[0] * x[1] - w[1] * x[0])).abs() / 6.0;
    }
    vol
}

/// Runs the CLI expecting an input error: exit code 2, one line on stderr starting with
/// `delmesh: error: `, no panic. Returns the line.
pub fn cli_error(args: &[&str]) -> String {
    let o = delmesh(args);
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{args:?}: exit {:?}, stderr: {err}", o.status.code());
    assert!(!err.contains("panicked"), "{args:?} panicked: {err}");
    err.lines()
        .find(|l| l.starts_with("delmesh: error: "))
        .unwrap_or_else(|| panic!("{args:?}: no error line in {err}"))
        .to_string()
}
