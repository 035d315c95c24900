//! The kept-aside hostile set of issue 14: further hostile and careless inputs of the three
//! classes of tests/hostile.rs, written without looking at how each is handled. A result that
//! does not match its input is an error or a loud warning; every run ends when its budget or
//! its caller says so (optimization included); options are strict, and an option that does not
//! apply is an error or a warning, never silently ignored. The ones that were wrong on main
//! (d2c51ed) say so in their comment.
#![cfg(not(target_arch = "wasm32"))]

#[path = "common/support.rs"]
mod support;

use delmesh::criteria::{Criteria, SizingField};
use delmesh::domain::labeled::{Bounds, LabeledDomain};
use delmesh::geometry::DVec3;
use delmesh::refine::{MeshError, MeshOptions, Mesher};
use std::f64::consts::PI;
use std::time::Instant;
use support::{cli_error, delmesh, text};


/// Runs the CLI with `--stats`; returns (exit code, stats line or "", stderr).
fn cli_stats(args: &[&str]) -> (Option<i32>, String, String) {
    let mut a = args.to_vec();
    a.push("--stats");
    let o = delmesh(&a);
    let out = text(&o.stdout);
    let err = text(&o.stderr);
    assert!(!err.contains("panicked"), "{args:?} panicked: {err}");
    let line = out.lines().find(|l| l.starts_with('{')).unwrap_or("").to_string();
    (o.status.code(), line, err)
}

fn write(name: &str, bytes: impl AsRef<[u8]>) -> String {
    let p = support::scratch(name);
    std::fs::write(&p, bytes).unwrap();
    p.to_str().unwrap().to_string()
}

/// The cube [lo, hi]^3 as 8 vertices and 12 outward triangles.
fn cube(lo: f64, hi: f64) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
    let v = (0..8)
        .map(|i| [if i & 1 == 0 { lo } else { hi }, if i & 2 == 0 { lo } else { hi }, if i & 4 == 0 { lo } else { hi }])
        .collect();
    let mut t = Vec::new();
    for q in support::CUBE_QUADS {
        t.push([q[0], q[1], q[2]]);
        t.push([q[0], q[2], q[3]]);
    }
    (v, t)
}

fn off(v: &[[f64; 3]], t: &[[u32; 3]]) -> String {
    let mut s = format!("OFF\n{} {} 0\n", v.len(), t.len());
    for p in v {
        s += &format!("{:?} {:?} {:?}\n", p[0], p[1], p[2]);
    }
    for f in t {
        s += &format!("3 {} {} {}\n", f[0], f[1], f[2]);
    }
    s
}

/// Two cubes' vertices and triangles in one list (the second's indices shifted).
fn two(a: (Vec<[f64; 3]>, Vec<[u32; 3]>), b: (Vec<[f64; 3]>, Vec<[u32; 3]>)) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
    let n = a.0.len() as u32;
    let mut v = a.0;
    v.extend(b.0);
    let mut t = a.1;
    t.extend(b.1.iter().map(|f| f.map(|k| k + n)));
    (v, t)
}

fn shifted(c: (Vec<[f64; 3]>, Vec<[u32; 3]>), d: [f64; 3]) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
    (c.0.iter().map(|p| [p[0] + d[0], p[1] + d[1], p[2] + d[2]]).collect(), c.1)
}

/// A binary STL of these triangles, with `count` in its header.
fn stl(v: &[[f64; 3]], t: &[[u32; 3]], count: u32) -> Vec<u8> {
    let mut b = vec![0u8; 80];
    b.extend(count.to_le_bytes());
    for f in t {
        b.extend([0u8; 12]);
        for &k in f {
            for x in v[k as usize] {
                b.extend((x as f32).to_le_bytes());
            }
        }
        b.extend([0u8; 2]);
    }
    b
}

/// An INR header for an `nx * ny * nz` image of 8-bit labels with voxel size `vx`.
fn inr(dims: [usize; 3], vx: [f64; 3], data: &[u8]) -> Vec<u8> {
    let mut h = format!(
        "#INRIMAGE-4#{{\nXDIM={}\nYDIM={}\nZDIM={}\nVDIM=1\nTYPE=unsigned fixed\nPIXSIZE=8 bits\nCPU=decm\nVX={}\nVY={}\nVZ={}\n",
        dims[0], dims[1], dims[2], vx[0], vx[1], vx[2]
    );
    while (h.len() + 4) % 256 != 0 {
        h.push('\n');
    }
    h.push_str("##}\n");
    let mut b = h.into_bytes();
    b.extend_from_slice(data);
    b
}

/// A ball of label 1 (radius `r` voxels) in an `n`^3 image.
fn ball_voxels(n: usize, r: f64) -> Vec<u8> {
    let c = (n as f64 - 1.0) / 2.0;
    let mut v = Vec::with_capacity(n * n * n);
    for k in 0..n {
        for j in 0..n {
            for i in 0..n {
                let d2 = (i as f64 - c).powi(2) + (j as f64 - c).powi(2) + (k as f64 - c).powi(2);
                v.push((d2 < r * r) as u8);
            }
        }
    }
    v
}

/// The volume of each subdomain of a mesh's tetrahedra (computed here, not by the library).
fn volumes(m: &delmesh::mesh::Mesh) -> std::collections::BTreeMap<i32, f64> {
    let p = |i: u32| {
        let k = 3 * i as usize;
        DVec3::new(m.positions[k], m.positions[k + 1], m.positions[k + 2])
    };
    let mut out = std::collections::BTreeMap::new();
    for (t, &l) in m.tetrahedra.chunks_exact(4).zip(&m.tetrahedron_labels) {
        let [a, b, c, d] = [p(t[0]), p(t[1]), p(t[2]), p(t[3])];
        *out.entry(l).or_insert(0.0) += ((b - a).dot((c - a).cross(d - a))).abs() / 6.0;
    }
    out
}

/// The vertices and tetrahedra of a Medit file (a minimal reader, for the volumes).
fn medit_tetrahedra(text: &str) -> delmesh::mesh::Mesh {
    let mut m = delmesh::mesh::Mesh::default();
    let mut lines = text.lines().map(str::trim).filter(|l| !l.is_empty());
    while let Some(l) = lines.next() {
        let block = |lines: &mut dyn Iterator<Item = &str>| -> Vec<Vec<f64>> {
            let n: usize = lines.next().unwrap().parse().unwrap();
            (0..n).map(|_| lines.next().unwrap().split_whitespace().map(|x| x.parse().unwrap()).collect()).collect()
        };
        match l {
            "Vertices" => {
                for r in block(&mut lines) {
                    m.positions.extend_from_slice(&r[..3]);
                }
            }
            "Tetrahedra" => {
                for r in block(&mut lines) {
                    m.tetrahedra.extend(r[..4].iter().map(|&k| k as u32 - 1));
                    m.tetrahedron_labels.push(r[4] as i32);
                }
            }
            _ => {}
        }
    }
    m
}

fn fine() -> Criteria {
    support::criteria(30.0, 0.08, 0.01, 2.0, 0.08)
}

// ----- 1. a result that does not match its input -------------------------------------------

/// Wrong on main: the built-in shapes declared no volume, so nothing checked their meshes.
#[test]
fn built_in_shapes_are_meshed_to_their_exact_volumes() {
    // The closed forms, written here: the unit ball, the ellipsoid x^2 + 2y^2 + 4z^2 < 1
    // (semi-axes 1, 1/sqrt 2, 1/2), the torus of radii 1 and 0.4, and the nested spheres
    // (a ball of radius 1/2 in a shell to 1).
    let ball = |r: f64| 4.0 / 3.0 * PI * r.powi(3);
    let cases: [(&str, Vec<(i32, f64)>); 4] = [
        ("sphere", vec![(1, ball(1.0))]),
        ("ellipsoid", vec![(1, ball(1.0) / (2.0 * 2f64.sqrt()))]),
        ("torus", vec![(1, 2.0 * PI * PI * 0.16)]),
        ("nested_spheres", vec![(1, ball(0.5)), (2, ball(1.0) - ball(0.5))]),
    ];
    for (name, want) in cases {
        let d = delmesh::domain::implicit::builtin(name, None).unwrap();
        let mut m = Mesher::new(d, fine(), MeshOptions::default()).unwrap();
        m.run().unwrap();
        assert!(!m.warnings().iter().any(|w| w.kind == delmesh::warning::WarningKind::VolumeMismatch), "{name}: {:?}", m.warnings());
        let got = volumes(&m.mesh());
        for (l, v) in want {
            let g = got.get(&l).copied().unwrap_or(0.0);
            assert!((g - v).abs() < 0.03 * v, "{name} subdomain {l}: {g} for {v}");
        }
    }
    // Through the CLI: volume_mismatch false.
    let (code, stats, err) = cli_stats(&["mesh", "--implicit", "torus", "--facet-size", "0.08", "--facet-distance", "0.01", "--cell-size", "0.08"]);
    assert_eq!(code, Some(0), "{err}");
    assert!(stats.contains("\"volume_mismatch\":false"), "{stats}");
}

/// The check can fail: a domain claiming a wrong volume (the sphere's function, 20% more;
/// nested spheres with the subdomains' volumes swapped) is flagged.
#[test]
fn a_doctored_volume_is_flagged() {
    let f = |p: DVec3| Ok((p.length_squared() < 1.0) as i32);
    let ball = Bounds::Sphere { center: DVec3::ZERO, radius: 2.0 };
    let d = LabeledDomain::new(f, ball, 1e-3, "doctored ball").unwrap().with_known_volumes(vec![(1, 1.2 * 4.0 / 3.0 * PI)]);
    let mut m = Mesher::new(Box::new(d), fine(), MeshOptions::default()).unwrap();
    m.run().unwrap();
    let w = m.warnings().iter().find(|w| w.kind == delmesh::warning::WarningKind::VolumeMismatch);
    assert!(w.is_some_and(|w| w.message.contains("5.0265")), "{:?}", m.warnings());
    let nested = |p: DVec3| {
        let r2 = p.length_squared();
        Ok(if r2 < 0.25 { 1 } else if r2 < 1.0 { 2 } else { 0 })
    };
    let small = 4.0 / 3.0 * PI / 8.0;
    let d = LabeledDomain::new(nested, ball, 1e-3, "swapped").unwrap().with_known_volumes(vec![(1, 7.0 * small), (2, small)]);
    let mut m = Mesher::new(Box::new(d), fine(), MeshOptions::default()).unwrap();
    m.run().unwrap();
    assert!(m.warnings().iter().any(|w| w.message.contains("subdomain")), "{:?}", m.warnings());
}

/// Wrong on main: a function whose answers wavered near its surface (random noise, state kept
/// between calls) gave a `complete` mesh of no one shape.
#[test]
fn a_non_deterministic_function_is_an_error() {
    use std::sync::atomic::{AtomicU64, Ordering};
    let calls = AtomicU64::new(0);
    let noisy = move |p: DVec3| {
        let n = calls.fetch_add(1, Ordering::Relaxed);
        // A deterministic sequence standing for Math.random(): +-0.1 noise.
        let noise = ((n.wrapping_mul(2654435761) % 1000) as f64 / 1000.0 - 0.5) * 0.2;
        Ok((p.length_squared() - 1.0 + noise < 0.0) as i32)
    };
    let d = LabeledDomain::new(noisy, Bounds::Sphere { center: DVec3::ZERO, radius: 2.0 }, 1e-3, "the noisy function").unwrap();
    let mut m = Mesher::new(Box::new(d), support::criteria(30.0, 0.15, 0.03, 2.0, 0.15), MeshOptions::default()).unwrap();
    match m.run() {
        Err(MeshError::Domain(e)) => {
            assert!(e.message.contains("answered differently for the same point") && e.message.contains("depend on the point only"), "{e}")
        }
        r => panic!("a noisy oracle gave {r:?}"),
    }
}

/// Wrong on main: bounds far from the origin for their size (a sphere of radius 2 at 1e300)
/// gave "no surface found", not the cause.
#[test]
fn bounds_too_far_from_the_origin_are_refused() {
    let f = |_: DVec3| Ok(0);
    let far = Bounds::Sphere { center: DVec3::new(1e300, 0.0, 0.0), radius: 2.0 };
    let Err(e) = LabeledDomain::new(f, far, 1e-3, "far") else { panic!("accepted") };
    assert!(e.message.contains("too far from the origin") && e.message.contains("translate"), "{e}");
    // Far but resolvable (a unit sphere at 1e9: doubles resolve 2e-7 there) is accepted.
    let ok = Bounds::Sphere { center: DVec3::splat(1e9), radius: 1.0 };
    assert!(LabeledDomain::new(f, ok, 1e-3, "ok").is_ok());
}

#[test]
fn valid_but_unusual_surfaces_mesh_to_their_volume() {
    let (v, t) = cube(0.0, 1.0);
    let flipped: Vec<[u32; 3]> = t.iter().map(|f| [f[0], f[2], f[1]]).collect();
    let mut one_flipped = t.clone();
    one_flipped[0] = [t[0][0], t[0][2], t[0][1]];
    let mut obj_neg = String::new();
    for p in &v {
        obj_neg += &format!("v {} {} {}\n", p[0], p[1], p[2]);
    }
    for f in &t {
        obj_neg += &format!("f {} {} {}\n", f[0] as i64 - 8, f[1] as i64 - 8, f[2] as i64 - 8);
    }
    // PLY with the coordinates in another order, and extra properties on both elements.
    let mut ply = String::from(
        "ply\nformat ascii 1.0\ncomment odd\nelement vertex 8\nproperty float confidence\nproperty float z\nproperty float y\n\
         property float x\nproperty uchar red\nelement face 12\nproperty list uchar int vertex_indices\nproperty float quality\nend_header\n",
    );
    for p in &v {
        ply += &format!("0.5 {} {} {} 255\n", p[2], p[1], p[0]);
    }
    for f in &t {
        ply += &format!("3 {} {} {} 1.0\n", f[0], f[1], f[2]);
    }
    let disjoint = two(cube(0.0, 1.0), cube(2.0, 3.0));
    let at_a_corner = two(cube(0.0, 1.0), cube(1.0, 2.0));
    let cases: Vec<(&str, String, f64)> = vec![
        ("inside_out.off", off(&v, &flipped), 1.0),
        ("one_flipped.off", off(&v, &one_flipped), 1.0),
        ("negative_indices.obj", obj_neg, 1.0),
        ("odd_properties.ply", ply, 1.0),
        ("disjoint.off", off(&disjoint.0, &disjoint.1), 2.0),
        ("touching_at_a_corner.off", off(&at_a_corner.0, &at_a_corner.1), 2.0),
    ];
    for (name, content, vol) in cases {
        let path = write(name, content);
        let out = support::scratch(&format!("{name}.mesh"));
        let (code, stats, err) = cli_stats(&["mesh", "--input", &path, "--features", "--facet-size", "0.25", "--out", out.to_str().unwrap()]);
        assert_eq!(code, Some(0), "{name}: {err}");
        assert!(stats.contains("\"volume_mismatch\":false"), "{name}: {stats}\n{err}");
        let got: f64 = volumes(&medit_tetrahedra(&std::fs::read_to_string(&out).unwrap())).values().sum();
        assert!((got - vol).abs() < 1e-6 * vol, "{name}: volume {got} for {vol}");
    }
}

#[test]
fn tiny_and_huge_parts_mesh_at_their_scale() {
    for s in [1e-12, 1e12] {
        let (v, t) = cube(0.0, s);
        let path = write(&format!("cube_{s:e}.off"), off(&v, &t));
        let (code, stats, err) = cli_stats(&["mesh", "--input", &path, "--features"]);
        assert_eq!(code, Some(0), "side {s}: {err}");
        assert!(stats.contains("\"volume_mismatch\":false") && !stats.contains("\"cells\":0,"), "side {s}: {stats}");
    }
    // A 1e-5 cube at 1e9 (doubles resolve 2e-7 there): meshed, with the warning.
    let c = shifted(cube(0.0, 1e-5), [1e9; 3]);
    let path = write("far_tiny.off", off(&c.0, &c.1));
    let (code, _, err) = cli_stats(&["mesh", "--input", &path]);
    assert_eq!(code, Some(0), "{err}");
    assert!(err.contains("far from the origin") && err.contains("translate"), "{err}");
}

/// Wrong on main: a cube of side 1e-150 never finished (the predicates' determinants
/// underflow), one of 1e-100 came out with 6% of its volume, one of 1e-300 was "12 degenerate
/// triangles: repair the surface".
#[test]
fn models_too_small_for_doubles_are_refused_with_the_fix() {
    for s in [1e-100, 1e-150, 1e-300] {
        let (v, t) = cube(0.0, s);
        let path = write(&format!("cube_{s:e}.off"), off(&v, &t));
        let e = cli_error(&["mesh", "--input", &path, "--features"]);
        assert!(e.contains("too small for double-precision geometry") && e.contains("scale it up"), "side {s}: {e}");
    }
    let f = |_: DVec3| Ok(0);
    let Err(e) = LabeledDomain::new(f, Bounds::Sphere { center: DVec3::ZERO, radius: 1e-40 }, 1e-3, "tiny") else { panic!("accepted") };
    assert!(e.message.contains("too small") && e.message.contains("scale the domain up"), "{e}");
}

/// Wrong on main: a polyline outside the domain was silently left out of the mesh.
#[test]
fn a_polyline_outside_the_domain_is_said_to_be_left_out() {
    let pl = write("outside.polylines.txt", "2 100 100 100 101 100 100\n2 0 0 -0.5 0 0 0.5\n");
    let base = ["mesh", "--implicit", "sphere", "--facet-size", "0.15", "--facet-distance", "0.02", "--no-perturb", "--no-exude", "--polylines"];
    let mut a = base.to_vec();
    a.push(&pl);
    let (code, stats, err) = cli_stats(&a);
    assert_eq!(code, Some(0), "{err}");
    assert!(err.contains("1 of 2 polylines (1) have no edge in the mesh") && err.contains("move them into the domain"), "{err}");
    assert!(!stats.contains("\"feature_edges\":0,"), "{stats}");
    // Polylines inside, or crossing the surface: no such warning.
    let inside = write("inside.polylines.txt", "2 0 0 -1.5 0 0 1.5\n");
    let mut a = base.to_vec();
    a.push(&inside);
    let (_, _, err) = cli_stats(&a);
    assert!(!err.contains("no edge in the mesh"), "{err}");
}

#[test]
fn images_of_one_label_everywhere_or_one_voxel_are_never_silently_wrong() {
    // Every voxel label 1, and a 1x1x1 image: either the volume matches or the mismatch is
    // reported (the labels extend to the domain's box).
    for (name, dims) in [("all_one.inr", [12usize, 12, 12]), ("one_voxel.inr", [1, 1, 1])] {
        let n = dims[0] * dims[1] * dims[2];
        let path = write(name, inr(dims, [1.0; 3], &vec![1u8; n]));
        let (code, stats, err) = cli_stats(&["mesh", "--image", &path]);
        assert_eq!(code, Some(0), "{name}: {err}");
        let mismatch = stats.contains("\"volume_mismatch\":true");
        assert!(mismatch == err.contains("does not match its domain"), "{name}: {stats}\n{err}");
        assert!(mismatch || stats.contains("\"volume_mismatch\":false"), "{name}: {stats}");
    }
}

// ----- 2. every run ends when its budget says so ------------------------------------------------

/// Wrong on main: `--time-limit` bounded refinement only, and ODT with convergence 0 (or
/// Lloyd with a huge iteration count) ran on past it for as long as it liked.
#[test]
fn the_time_limit_bounds_the_optimization_stages() {
    // Convergence 0 and no freezing: the stages would never stop on their own.
    for stage in [&["--odt", "--convergence", "0", "--freeze-bound", "0"][..], &["--lloyd", "--convergence", "0", "--freeze-bound", "0", "--max-iterations", "1000000000"][..]] {
        let mut args = vec!["mesh", "--implicit", "sphere", "--facet-size", "0.1", "--facet-distance", "0.01", "--cell-size", "0.1"];
        args.extend_from_slice(stage);
        args.extend_from_slice(&["--time-limit", "2"]);
        let t0 = Instant::now();
        let (code, stats, err) = cli_stats(&args);
        let dt = t0.elapsed().as_secs_f64();
        assert_eq!(code, Some(0), "{stage:?}: {err}");
        assert!(dt < 20.0, "{stage:?}: {dt} s for a 2 s limit");
        assert!(err.contains("optimization stopped at the time limit (--time-limit = 2 s)"), "{stage:?}: {err}");
        assert!(stats.contains("\"stop\":\"time_limit\"") && stats.contains("\"complete\":true"), "{stats}");
    }
}

/// Wrong on main: a global stage with convergence 0 and no limit at all was accepted and ran
/// forever. Every global stage now has an iteration limit (50 unless given: issue 22), so
/// convergence 0 stops there.
#[test]
fn smoothing_that_can_never_stop_is_refused() {
    for stage in ["--odt", "--lloyd"] {
        let (code, stats, err) = cli_stats(&[
            "mesh", "--implicit", "sphere", "--facet-size", "0.3", "--facet-distance", "0.03", "--cell-size", "0.3", stage, "--convergence", "0",
            "--freeze-bound", "0", "--no-perturb", "--no-exude",
        ]);
        assert_eq!(code, Some(0), "{err}");
        assert!(stats.contains("\"stop\":\"max_iterations\"") && stats.contains("\"iterations\":50,"), "{stats}");
    }
    let (code, stats, err) = cli_stats(&[
        "mesh", "--implicit", "sphere", "--facet-size", "0.2", "--facet-distance", "0.02", "--cell-size", "0.2", "--odt", "--convergence", "0",
        "--max-iterations", "3", "--no-perturb", "--no-exude",
    ]);
    assert_eq!(code, Some(0), "{err}");
    assert!(stats.contains("\"stop\":\"max_iterations\""), "{stats}");
}

#[test]
fn an_optimizer_deadline_stops_every_stage() {
    use delmesh::optimize::{OptimizeOptions, Optimizer, StageOptions, StopReason};
    let d = delmesh::domain::implicit::builtin("sphere", None).unwrap();
    let mut m = Mesher::new(d, support::criteria(30.0, 0.15, 0.02, 2.0, 0.15), MeshOptions::default()).unwrap();
    m.run().unwrap();
    let (cx, domain) = m.into_parts();
    let mut cx = cx.unwrap();
    // Convergence 0 and no freezing: the global stages would never stop on their own.
    let endless = StageOptions { convergence: 0.0, freeze_bound: 0.0, ..Default::default() };
    let opts = OptimizeOptions { odt: Some(endless), lloyd: Some(endless), ..Default::default() };
    let mut o = Optimizer::new(&opts, None).unwrap();
    // Short enough that Lloyd, which can reach a fixed point (moves of exactly 0) in 30
    // iterations (0.44 s here), is always stopped by the deadline first.
    o.set_deadline(0.05);
    let t0 = Instant::now();
    o.run(&mut cx, domain.as_ref()).unwrap();
    assert!(t0.elapsed().as_secs_f64() < 10.0, "{:?}", t0.elapsed());
    assert!(o.stopped_at_deadline());
    assert_eq!(o.stats().len(), 4);
    assert!(o.stats().iter().all(|s| s.stop == Some(StopReason::TimeLimit)), "{:?}", o.stats());
    // Without a deadline they end at their iteration limit (issue 22): nothing is refused.
    assert!(opts.check_bounded(None).is_ok() && opts.check_bounded(Some(1.0)).is_ok());
}

/// Wrong on main: the cell scan was one uninterruptible step, so a slow sizing function ran it
/// to its end whatever the time limit (15,000 cells at 1 ms: 15 s for a 1 s limit).
#[test]
fn a_slow_sizing_function_stops_at_the_time_limit() {
    let slow = |_: DVec3| {
        let t = Instant::now();
        while t.elapsed().as_micros() < 500 {}
        0.06
    };
    let c = Criteria {
        facet_size: Some(SizingField::Constant(0.06)),
        facet_distance: Some(SizingField::Constant(0.01)),
        cell_size: Some(SizingField::Function(std::sync::Arc::new(slow))),
        ..Default::default()
    };
    let d = delmesh::domain::implicit::builtin("sphere", None).unwrap();
    let mut m = Mesher::new(d, c, MeshOptions { time_limit: Some(1.0), ..Default::default() }).unwrap();
    let t0 = Instant::now();
    let r = m.run();
    assert!(matches!(r, Err(MeshError::TimeLimit { .. })), "{r:?}");
    assert!(t0.elapsed().as_secs_f64() < 20.0, "{:?} for a 1 s limit", t0.elapsed());
}

/// Wrong on main: `--input /dev/zero` (and `--image /dev/urandom`, `delaunay --points
/// /dev/zero`) read forever, growing without bound.
#[cfg(target_os = "linux")]
#[test]
fn endless_input_streams_and_folders_are_refused() {
    let e = cli_error(&["mesh", "--input", "/dev/zero"]);
    assert!(e.contains("/dev/zero: not a regular file") && e.contains("write the data to a file"), "{e}");
    let dir = support::scratch("a_folder");
    std::fs::create_dir_all(&dir).unwrap();
    let e = cli_error(&["mesh", "--input", dir.to_str().unwrap()]);
    assert!(e.contains("is a folder: give a file"), "{e}");
}

#[test]
fn vertex_budgets_of_zero_one_and_four_say_what_happened() {
    for n in ["0", "1", "4"] {
        let (code, _, err) = cli_stats(&["mesh", "--implicit", "sphere", "--max-vertices", n]);
        assert_eq!(code, Some(3), "{err}");
        assert!(err.contains("initialization alone placed") && err.contains(&format!("vertex budget of {n}")), "{err}");
    }
}

// ----- 3. options are strict ---------------------------------------------------------------

/// Wrong on main: `--max-iterations`, `--convergence` and `--freeze-bound` without `--odt` or
/// `--lloyd` (and `--sliver-bound` with every stage off) were silently ignored.
#[test]
fn optimization_parameters_without_their_stage_are_errors() {
    for (args, needs) in [
        (&["--max-iterations", "5"][..], "--odt or --lloyd"),
        (&["--convergence", "0.1"][..], "--odt or --lloyd"),
        (&["--freeze-bound", "0.1"][..], "--odt or --lloyd"),
        (&["--no-perturb", "--no-exude", "--sliver-bound", "10"][..], "--no-perturb --no-exude"),
        (&["--no-perturb", "--no-exude", "--optimize-time-limit", "5"][..], "--no-perturb --no-exude"),
    ] {
        let mut a = vec!["mesh", "--implicit", "sphere"];
        a.extend_from_slice(args);
        let e = cli_error(&a);
        let flag = args.iter().rev().nth(1).unwrap();
        assert!(e.contains(flag) && e.contains(needs) && e.contains("remove"), "{args:?}: {e}");
    }
}

/// Wrong on main: options for tetrahedra in a surface-only run were ignored without a word.
#[test]
fn cell_options_in_a_surface_only_run_are_said_to_be_ignored() {
    let (code, stats, err) = cli_stats(&[
        "mesh", "--implicit", "sphere", "--surface-only", "--facet-size", "0.2", "--facet-distance", "0.02", "--cell-size", "0.1",
        "--cell-radius-edge-ratio", "2", "--odt",
    ]);
    assert_eq!(code, Some(0), "{err}");
    let w = err.lines().find(|l| l.contains("surface-only run makes none")).unwrap_or_else(|| panic!("{err}"));
    assert!(w.contains("--cell-size") && w.contains("--cell-radius-edge-ratio") && w.contains("optimization"), "{w}");
    assert!(stats.contains("\"cells\":0,") && stats.contains("\"warnings\":1,"), "{stats}");
    // Without such options: no warning.
    let (_, _, err) = cli_stats(&["mesh", "--implicit", "sphere", "--surface-only", "--facet-size", "0.2", "--facet-distance", "0.02"]);
    assert!(!err.contains("surface-only run"), "{err}");
}

/// Wrong on main: the memory budget's message named the library's `max_memory_mb`.
#[test]
fn the_memory_budget_message_names_the_flag() {
    let (code, _, err) = cli_stats(&["mesh", "--implicit", "sphere", "--max-memory-mb", "0.5"]);
    assert_eq!(code, Some(3), "{err}");
    assert!(err.contains("raise --max-memory-mb") && !err.contains("max_memory_mb"), "{err}");
}

/// Wrong on main: a weld tolerance larger than the model merged it into a point and the
/// message blamed the surface ("degenerate triangles ... Repair the surface").
#[test]
fn a_weld_tolerance_larger_than_the_model_is_refused() {
    let (v, t) = cube(0.0, 1.0);
    let path = write("weld_cube.off", off(&v, &t));
    let e = cli_error(&["mesh", "--input", &path, "--weld", "0.5"]);
    assert!(e.contains("--weld 0.5 is too large") && e.contains("below 0.0173"), "{e}");
    let (code, _, err) = cli_stats(&["mesh", "--input", &path, "--weld", "1e-6", "--features", "--facet-size", "0.3"]);
    assert_eq!(code, Some(0), "{err}");
}

/// Wrong on main: a minimum size above its size was accepted (`--cell-min-size 1` with
/// `--cell-size 0.1`: no cell refined; `--edge-min-size` above `--edge-size`: "no surface
/// found").
#[test]
fn minimum_sizes_above_their_sizes_are_refused() {
    let pl = write("axis.polylines.txt", "2 0 0 -0.5 0 0 0.5\n");
    for args in [
        &["--cell-size", "0.1", "--cell-min-size", "1"][..],
        &["--facet-size", "0.1", "--facet-min-size", "0.2"][..],
        &["--polylines", &pl, "--edge-size", "0.1", "--edge-min-size", "1"][..],
    ] {
        let mut a = vec!["mesh", "--implicit", "sphere"];
        a.extend_from_slice(args);
        let e = cli_error(&a);
        let (min, size) = (args[args.len() - 2].trim_start_matches("--").replace('-', "_"), args[args.len() - 4].trim_start_matches("--").replace('-', "_"));
        assert!(e.contains(&format!("{min} = ")) && e.contains(&format!("below {size}")), "{args:?}: {e}");
    }
}

/// Wrong on main: `--edge-size 1e-9 --edge-min-size 1e-10` along a unit polyline (a billion
/// protecting balls, all placed at initialization) was accepted, and a vertex budget could
/// not stop it: the process grew until the system killed it.
#[test]
fn an_edge_size_far_beyond_the_machine_is_refused() {
    let pl = write("axis2.polylines.txt", "2 0 0 -0.5 0 0 0.5\n");
    for budget in [&[][..], &["--max-vertices", "1000"][..]] {
        let mut a = vec!["mesh", "--implicit", "sphere", "--polylines", &pl, "--edge-size", "1e-9", "--edge-min-size", "1e-10"];
        a.extend_from_slice(budget);
        let e = cli_error(&a);
        assert!(e.contains("edge_size = 1e-9") && e.contains("protecting balls") && e.contains("larger edge_size"), "{e}");
    }
}

/// Wrong on main: a missing `--polylines` file gave the operating system's message alone.
#[test]
fn a_missing_polylines_file_names_the_flag() {
    let e = cli_error(&["mesh", "--implicit", "sphere", "--polylines", "/nonexistent/p.polylines.txt"]);
    assert!(e.contains("--polylines /nonexistent/p.polylines.txt"), "{e}");
}

#[test]
fn every_numeric_flag_refuses_careless_values_by_name() {
    let flags = [
        "--facet-angle", "--facet-size", "--facet-distance", "--cell-radius-edge-ratio", "--cell-size", "--edge-size", "--edge-distance",
        "--edge-min-size", "--facet-min-size", "--cell-min-size", "--seed", "--max-vertices", "--time-limit", "--max-memory-mb",
        "--relative-error-bound", "--optimize-time-limit", "--sliver-bound", "--max-iterations", "--convergence", "--freeze-bound",
    ];
    for flag in flags {
        for v in ["NaN", "inf", "-1", "abc", "", "1e400", "[1]"] {
            let e = cli_error(&["mesh", "--implicit", "sphere", flag, v]);
            assert!(e.contains(flag) || e.contains("apply to") || e.contains("applies to"), "{flag} '{v}': {e}");
        }
    }
}

#[test]
fn broken_surface_files_are_input_errors_naming_the_file() {
    let (v, t) = cube(0.0, 1.0);
    let c = off(&v, &t);
    let touching = two(cube(0.0, 1.0), shifted(cube(0.0, 1.0), [1.0, 0.0, 0.0]));
    let crossing = two(cube(0.0, 1.0), shifted(cube(0.0, 1.0), [0.5, 0.5, 0.5]));
    let twice = two(cube(0.0, 1.0), cube(0.0, 1.0));
    let mut fin = v.clone();
    fin.push([-1.0, -1.0, 0.5]);
    let mut fin_t = t.clone();
    fin_t.push([0, 4, 8]);
    let nan = c.replacen("0.0 0.0 0.0", "NaN 0.0 0.0", 1);
    let inf = c.replacen("0.0 0.0 0.0", "inf 0.0 0.0", 1);
    let huge = off(&v.iter().map(|p| p.map(|x| x * 1e308)).collect::<Vec<_>>(), &t);
    let mut obj_bad = String::new();
    for p in &v {
        obj_bad += &format!("v {} {} {}\n", p[0], p[1], p[2]);
    }
    let obj_zero = obj_bad.clone() + "f 0 1 2\n";
    obj_bad += "f 1 2 99\n";
    let ply_lie = "ply\nformat ascii 1.0\nelement vertex 800000000\nproperty float x\nproperty float y\nproperty float z\nelement face 1\n\
                   property list uchar int vertex_indices\nend_header\n0 0 0\n";
    let ply_no_x = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float a\nproperty float b\nproperty float c\nelement face 1\n\
                    property list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
    let files: Vec<(&str, Vec<u8>)> = vec![
        ("open.off", off(&v, &t[..11]).into_bytes()),
        ("hole.off", off(&v, &t[..10]).into_bytes()),
        ("duplicate_triangle.off", off(&v, &[t.clone(), vec![t[0]]].concat()).into_bytes()),
        ("zero_area.off", off(&v, &[t.clone(), vec![[0, 0, 1]]].concat()).into_bytes()),
        ("fin.off", off(&fin, &fin_t).into_bytes()),
        ("touching_cubes.off", off(&touching.0, &touching.1).into_bytes()),
        ("crossing_cubes.off", off(&crossing.0, &crossing.1).into_bytes()),
        ("same_shell_twice.off", off(&twice.0, &twice.1).into_bytes()),
        ("nan.off", nan.into_bytes()),
        ("inf.off", inf.into_bytes()),
        ("1e308.off", huge.into_bytes()),
        ("empty.off", vec![]),
        ("empty.stl", vec![]),
        ("empty.obj", vec![]),
        ("empty.ply", vec![]),
        ("truncated.off", c.as_bytes()[..c.len() / 2].to_vec()),
        ("lying_count.off", b"OFF\n900000000 900000000 0\n0 0 0\n".to_vec()),
        ("negative_count.off", b"OFF\n-8 12 0\n".to_vec()),
        ("count_too_high.stl", stl(&v, &t, 1000)),
        ("count_too_low.stl", stl(&v, &t, 5)),
        ("count_u32_max.stl", stl(&v, &t, u32::MAX)),
        ("truncated.stl", stl(&v, &t, 12)[..300].to_vec()),
        ("index_out_of_range.obj", obj_bad.into_bytes()),
        ("index_zero.obj", obj_zero.into_bytes()),
        ("lying_count.ply", ply_lie.as_bytes().to_vec()),
        ("no_x.ply", ply_no_x.as_bytes().to_vec()),
    ];
    for (name, bytes) in files {
        let path = write(name, bytes);
        let e = cli_error(&["mesh", "--input", &path]);
        assert!(e.contains(name), "{name}: {e}");
    }
}

#[test]
fn broken_or_empty_images_are_input_errors() {
    let n = 12;
    let ball = ball_voxels(n, 4.0);
    let nrrd = |hdr: &str, data: &[u8]| -> Vec<u8> {
        let mut b = format!("NRRD0004\n{hdr}\n").into_bytes();
        b.extend_from_slice(data);
        b
    };
    let files: Vec<(&str, Vec<u8>, &str)> = vec![
        ("all_zero.inr", inr([n; 3], [1.0; 3], &vec![0; n * n * n]), "nonzero label"),
        ("header_too_big.inr", inr([100; 3], [1.0; 3], &ball), "truncated"),
        ("header_too_small.inr", inr([5; 3], [1.0; 3], &ball), "trailing"),
        ("zero_dimension.inr", inr([0, n, n], [1.0; 3], &[]), "at least 1"),
        ("huge_dimensions.inr", inr([100_000; 3], [1.0; 3], &ball), "limit"),
        ("negative_voxel.inr", inr([n; 3], [-1.0, 1.0, 1.0], &ball), "positive"),
        ("zero_voxel.inr", inr([n; 3], [0.0, 1.0, 1.0], &ball), "positive"),
        ("dimension_2.nrrd", nrrd("type: uint8\ndimension: 2\nsizes: 12 12\nencoding: raw\n", &[0; 144]), "3D"),
        ("int64.nrrd", nrrd("type: int64\ndimension: 3\nsizes: 12 12 12\nencoding: raw\n", &ball), "not supported"),
        ("lying_gzip.nrrd", nrrd("type: uint8\ndimension: 3\nsizes: 12 12 12\nencoding: gzip\n", &ball), "gzip"),
        ("nan_spacing.nrrd", nrrd("type: uint8\ndimension: 3\nsizes: 12 12 12\nspacings: nan 1 1\nencoding: raw\n", &ball), "positive"),
        ("detached.nrrd", nrrd("type: uint8\ndimension: 3\nsizes: 12 12 12\nencoding: raw\ndata file: /etc/passwd\n", &[]), "same file"),
    ];
    for (name, bytes, says) in files {
        let path = write(name, bytes);
        let e = cli_error(&["mesh", "--image", &path]);
        assert!(e.contains(name) && e.contains(says), "{name}: {e}");
    }
    // A grey-level image every voxel of which is on the inside of the iso-value (wrong on
    // main: a mesh of the image's box, complete, no word), and none of which is.
    let grey = write("grey.inr", inr([n; 3], [1.0; 3], &ball.iter().map(|&b| 10 + 100 * b).collect::<Vec<u8>>()));
    for (iso, inside, says) in [("-1e300", "above", "every voxel is above the iso-value -1e300"), ("1000", "below", "every voxel is below"), ("1000", "above", "no voxel is above")] {
        let e = cli_error(&["mesh", "--image", &grey, "--iso", iso, "--inside", inside]);
        assert!(e.contains(says), "{iso} {inside}: {e}");
        assert!(says.starts_with("no") || e.contains("(10 to 110)"), "{e}");
    }
}
