//! Point sets for the triangulation tests (shared by the native and wasm test suites).
#![allow(dead_code)]

use delmesh::geometry::DVec3;
use delmesh::rng::Rng;

pub fn uniform_cube(n: usize, seed: u64) -> Vec<DVec3> {
    let mut r = Rng::new(seed);
    (0..n).map(|_| DVec3::new(r.next_f64(), r.next_f64(), r.next_f64())).collect()
}

pub fn on_sphere(n: usize, seed: u64) -> Vec<DVec3> {
    let mut r = Rng::new(seed);
    (0..n)
        .map(|_| loop {
            let p = DVec3::new(r.range_f64(-1., 1.), r.range_f64(-1., 1.), r.range_f64(-1., 1.));
            let l = p.length();
            if l > 0.1 && l <= 1.0 {
                break p / l;
            }
        })
        .collect()
}

/// A k x k x k grid of integer points: fully degenerate (cospherical and coplanar subsets).
pub fn grid(k: usize) -> Vec<DVec3> {
    let mut v = Vec::with_capacity(k * k * k);
    for x in 0..k {
        for y in 0..k {
            for z in 0..k {
                v.push(DVec3::new(x as f64, y as f64, z as f64));
            }
        }
    }
    v
}

/// Points exactly on a sphere of radius 25 with integer coordinates (Pythagorean
/// quadruples): all cospherical, exactly.
pub fn integer_sphere() -> Vec<DVec3> {
    let r2 = 625i64;
    let mut v = Vec::new();
    for x in -25i64..=25 {
        for y in -25i64..=25 {
            let z2 = r2 - x * x - y * y;
            if z2 < 0 {
                continue;
            }
            let z = (z2 as f64).sqrt() as i64;
            if z * z == z2 {
                v.push(DVec3::new(x as f64, y as f64, z as f64));
                if z != 0 {
                    v.push(DVec3::new(x as f64, y as f64, -z as f64));
                }
            }
        }
    }
    v
}

/// Random points on a few planes (many coplanar subsets), plus a few off-plane points.
pub fn on_planes(n: usize, seed: u64) -> Vec<DVec3> {
    let mut r = Rng::new(seed);
    let mut v = Vec::new();
    for i in 0..n {
        let (a, b) = (r.next_f64(), r.next_f64());
        // Coordinates on a 1/64 grid so that the points are exactly on the planes.
        let a = (a * 64.0).floor() / 64.0;
        let b = (b * 64.0).floor() / 64.0;
        let p = match i % 3 {
            0 => DVec3::new(a, b, 0.0),
            1 => DVec3::new(a, 0.5, b),
            _ => DVec3::new(0.25, a, b),
        };
        v.push(p);
    }
    v
}
