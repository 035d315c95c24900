//! Writes tests/data/gear.off: a spur gear (24 trapezoidal teeth, outer radius 1, root radius
//! 0.85, a bore of radius 0.3, thickness 0.3), a CAD-like part with 200 creases and a hole
//! (genus 1), used by tests and benchmarks. `cargo run --example gear [OUT]`.
use std::f64::consts::TAU;
use std::fmt::Write;

fn main() {
    let out = std::env::args().nth(1).unwrap_or_else(|| "tests/data/gear.off".into());
    let (teeth, r_out, r_root, r_bore, h) = (24usize, 1.0f64, 0.85f64, 0.3f64, 0.3f64);
    // Profile: per tooth, root start, tip start, tip end, root end (fractions of the pitch).
    let mut profile: Vec<(f64, f64)> = Vec::new();
    for k in 0..teeth {
        let a0 = k as f64 / teeth as f64 * TAU;
        let p = TAU / teeth as f64;
        for (f, r) in [(0.0, r_root), (0.2, r_out), (0.45, r_out), (0.65, r_root)] {
            profile.push((a0 + f * p, r));
        }
    }
    let n = profile.len();
    let mut v: Vec<[f64; 3]> = Vec::new();
    for &(a, r) in &profile {
        v.push([r * a.cos(), r * a.sin(), 0.0]);
        v.push([r * a.cos(), r * a.sin(), h]);
    }
    for &(a, _) in &profile {
        v.push([r_bore * a.cos(), r_bore * a.sin(), 0.0]);
        v.push([r_bore * a.cos(), r_bore * a.sin(), h]);
    }
    let o = |i: usize, top: usize| (2 * (i % n) + top) as u32;
    let b = |i: usize, top: usize| (2 * n + 2 * (i % n) + top) as u32;
    let mut t: Vec<[u32; 3]> = Vec::new();
    for i in 0..n {
        let j = i + 1;
        // Outer wall (outward), bore wall (facing the axis), bottom and top annuli.
        t.push([o(i, 0), o(j, 0), o(j, 1)]);
        t.push([o(i, 0), o(j, 1), o(i, 1)]);
        t.push([b(i, 0), b(i, 1), b(j, 1)]);
        t.push([b(i, 0), b(j, 1), b(j, 0)]);
        t.push([o(i, 0), b(i, 0), b(j, 0)]);
        t.push([o(i, 0), b(j, 0), o(j, 0)]);
        t.push([o(i, 1), o(j, 1), b(j, 1)]);
        t.push([o(i, 1), b(j, 1), b(i, 1)]);
    }
    let mut s = String::new();
    writeln!(s, "OFF\n{} {} 0", v.len(), t.len()).unwrap();
    for p in &v {
        writeln!(s, "{} {} {}", p[0], p[1], p[2]).unwrap();
    }
    for f in &t {
        writeln!(s, "3 {} {} {}", f[0], f[1], f[2]).unwrap();
    }
    std::fs::write(&out, s).unwrap();
    eprintln!("wrote {out}: {} vertices, {} triangles", v.len(), t.len());
}
