//! Input shapes shared by the integration tests (tests/features.rs, tests/optimize.rs): a box,
//! a cylinder, a cone, a wedge, a box with a folded top, as triangle meshes with outward
//! triangles, and reading an OFF file of tests/data. Each test file includes it with `#[path]`
//! beside `support.rs` (it uses its cube faces).
#![allow(dead_code)]

use super::support::CUBE_QUADS;
use delmesh::geometry::DVec3;
use delmesh::model::TriangleMesh;
use std::path::Path;

/// A box [0, a] x [0, b] x [0, c] with outward triangles (12 creases, 8 corners).
pub fn boxed(a: f64, b: f64, c: f64) -> TriangleMesh {
    let v: Vec<DVec3> = (0..8)
        .map(|i| DVec3::new(a * (i & 1) as f64, b * ((i >> 1) & 1) as f64, c * ((i >> 2) & 1) as f64))
        .collect();
    let mut t = Vec::new();
    for q in CUBE_QUADS {
        t.push([q[0], q[1], q[2]]);
        t.push([q[0], q[2], q[3]]);
    }
    TriangleMesh { vertices: v, triangles: t, patches: Vec::new() }
}

/// A closed cylinder of radius r, height h, n sides (the two rims are creases, closed curves
/// without corners; the sides are smooth at 360/n degrees).
pub fn cylinder(r: f64, h: f64, n: usize) -> TriangleMesh {
    let mut v = vec![DVec3::ZERO, DVec3::new(0.0, 0.0, h)];
    for k in 0..n {
        let t = k as f64 / n as f64 * std::f64::consts::TAU;
        v.push(DVec3::new(r * t.cos(), r * t.sin(), 0.0));
        v.push(DVec3::new(r * t.cos(), r * t.sin(), h));
    }
    let mut t = Vec::new();
    for k in 0..n as u32 {
        let (a0, a1) = (2 + 2 * k, 3 + 2 * k);
        let (b0, b1) = (2 + 2 * ((k + 1) % n as u32), 3 + 2 * ((k + 1) % n as u32));
        t.push([0, b0, a0]);
        t.push([1, a1, b1]);
        t.push([a0, b0, b1]);
        t.push([a0, b1, a1]);
    }
    TriangleMesh { vertices: v, triangles: t, patches: Vec::new() }
}

/// A cone: apex at height h above a base disc of radius r, n sides.
pub fn cone(r: f64, h: f64, n: usize) -> TriangleMesh {
    let mut v = vec![DVec3::new(0.0, 0.0, h), DVec3::ZERO];
    for k in 0..n {
        let t = k as f64 / n as f64 * std::f64::consts::TAU;
        v.push(DVec3::new(r * t.cos(), r * t.sin(), 0.0));
    }
    let mut t = Vec::new();
    for k in 0..n as u32 {
        let (a, b) = (2 + k, 2 + (k + 1) % n as u32);
        t.push([0, a, b]);
        t.push([1, b, a]);
    }
    TriangleMesh { vertices: v, triangles: t, patches: Vec::new() }
}

/// A prism over the triangle (0,0), (l,0), (l cos a, l sin a), of height h: its edge along z
/// at the origin is a crease of dihedral angle `a`, and the two top and bottom corners there
/// have a face angle `a` between two creases.
pub fn wedge(a_deg: f64, l: f64, h: f64) -> TriangleMesh {
    let a = a_deg.to_radians();
    let base = [DVec3::ZERO, DVec3::new(l, 0.0, 0.0), DVec3::new(l * a.cos(), l * a.sin(), 0.0)];
    let mut v: Vec<DVec3> = base.to_vec();
    v.extend(base.iter().map(|p| *p + DVec3::new(0.0, 0.0, h)));
    let t = vec![[0, 2, 1], [3, 4, 5], [0, 1, 4], [0, 4, 3], [1, 2, 5], [1, 5, 4], [2, 0, 3], [2, 3, 5]];
    TriangleMesh { vertices: v, triangles: t, patches: Vec::new() }
}

/// A box whose top face is folded up along its middle by `bend` degrees (a crease of dihedral
/// angle 180 - bend on the top).
pub fn folded(bend_deg: f64) -> TriangleMesh {
    let b = bend_deg.to_radians();
    let (l, w, h) = (1.0, 0.6, 0.4);
    // Top ridge at x = l/2 raised so that each half tilts by bend/2.
    let rise = 0.5 * l * (0.5 * b).tan();
    let v = vec![
        DVec3::new(0.0, 0.0, 0.0),
        DVec3::new(l, 0.0, 0.0),
        DVec3::new(l, w, 0.0),
        DVec3::new(0.0, w, 0.0),
        DVec3::new(0.0, 0.0, h),
        DVec3::new(l, 0.0, h),
        DVec3::new(l, w, h),
        DVec3::new(0.0, w, h),
        DVec3::new(0.5 * l, 0.0, h + rise),
        DVec3::new(0.5 * l, w, h + rise),
    ];
    let t = vec![
        [0, 2, 1],
        [0, 3, 2],
        // Top: two tilted halves.
        [4, 8, 9],
        [4, 9, 7],
        [8, 5, 6],
        [8, 6, 9],
        // Sides.
        [0, 1, 5],
        [0, 5, 8],
        [0, 8, 4],
        [2, 3, 7],
        [2, 7, 9],
        [2, 9, 6],
        [1, 2, 6],
        [1, 6, 5],
        [3, 0, 4],
        [3, 4, 7],
    ];
    TriangleMesh { vertices: v, triangles: t, patches: Vec::new() }
}

/// The triangle mesh of a surface file (OFF, STL, ...), read as the command line reads it.
pub fn read_off(path: impl AsRef<Path>) -> TriangleMesh {
    let bytes = std::fs::read(path).unwrap();
    delmesh::io::readers::read_surface(&bytes, None).unwrap()
}
