//! Hostile and careless inputs (issue 14): every example of the issue as a named test. Three
//! classes: a result that does not match its input is an error or a loud warning (never a
//! silent `complete` mesh); every run ends when its budget or its caller says so; options are
//! strict and each error names the field, the value and the fix.
#![cfg(not(target_arch = "wasm32"))]

#[path = "common/support.rs"]
mod support;

use support::{cli_error, delmesh, text};


// ----- 3. options are strict ---------------------------------------------------------------

#[test]
fn flag_given_twice_is_named() {
    for args in [
        &["mesh", "--implicit", "sphere", "--facet-size", "0.1", "--facet-size", "0.2"][..],
        &["mesh", "--implicit", "sphere", "--implicit", "torus"][..],
        &["mesh", "--implicit", "sphere", "--stats", "--stats"][..],
        &["mesh", "--implicit", "sphere", "--features", "--features", "30"][..],
        &["delaunay", "--random", "10", "--seed", "1", "--seed", "2"][..],
    ] {
        let e = cli_error(args);
        assert!(e.contains("given twice") && !e.contains("unknown flag"), "{args:?}: {e}");
    }
    // A repeatable flag stays repeatable.
    let e = cli_error(&["mesh", "--input", "/nonexistent/a.off", "--input", "/nonexistent/b.off"]);
    assert!(!e.contains("given twice"), "{e}");
}

#[test]
fn out_into_a_missing_folder_fails_before_meshing() {
    let out = support::scratch("no/such/folder/x.mesh");
    let e = cli_error(&["mesh", "--implicit", "sphere", "--facet-size", "0.01", "--out", out.to_str().unwrap()]);
    assert!(e.contains("does not exist") && e.contains("create it first"), "{e}");
}

// ----- inputs written by the tests -----------------------------------------------------------

/// An OFF file of axis-aligned boxes (lo, hi, inverted?), one closed shell each.
fn boxes_off(boxes: &[([f64; 3], [f64; 3], bool)]) -> String {
    let mut v = Vec::new();
    let mut f = Vec::new();
    for (lo, hi, flip) in boxes {
        let base = v.len() as u32;
        for i in 0..8 {
            v.push([
                if i & 1 == 0 { lo[0] } else { hi[0] },
                if i & 2 == 0 { lo[1] } else { hi[1] },
                if i & 4 == 0 { lo[2] } else { hi[2] },
            ]);
        }
        for q in support::CUBE_QUADS {
            let mut q = q.map(|k| k + base);
            if *flip {
                q.reverse();
            }
            f.push(q);
        }
    }
    let mut s = format!("OFF\n{} {} 0\n", v.len(), f.len());
    for p in &v {
        s += &format!("{:?} {:?} {:?}\n", p[0], p[1], p[2]);
    }
    for q in &f {
        s += &format!("4 {} {} {} {}\n", q[0], q[1], q[2], q[3]);
    }
    s
}

fn write(name: &str, text: &str) -> String {
    let p = support::scratch(name);
    std::fs::write(&p, text).unwrap();
    p.to_str().unwrap().to_string()
}

/// Runs the CLI with `--stats`, expecting exit 0; returns (stats line, stderr).
fn cli_ok(args: &[&str]) -> (String, String) {
    let mut a = args.to_vec();
    a.push("--stats");
    let o = delmesh(&a);
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "{args:?}: exit {:?}, stderr: {err}", o.status.code());
    let out = text(&o.stdout);
    let line = out.lines().find(|l| l.starts_with('{')).unwrap_or_else(|| panic!("no stats in {out}")).to_string();
    (line, err)
}

/// The volume of a mesh's tetrahedra, and their count.
fn mesh_volume(path: &str) -> (f64, usize) {
    let mut spec = vec![];
    let bytes = std::fs::read(path).unwrap();
    spec.push(delmesh::input::SurfaceInput {
        source: delmesh::input::SurfaceSource::Bytes { bytes, format: None },
        name: path.into(),
        inside: 1,
        outside: 0,
    });
    let built = delmesh::input::build_domain(
        delmesh::input::DomainSpec::Surfaces {
            surfaces: spec,
            accept_defects: false,
            weld: None,
            description: path.into(),
            features: None,
            face_borders: true,
            patch_names: Vec::new(),
            subdomain_names: Vec::new(),
        },
        None,
        delmesh::input::Caller::CommandLine,
    )
    .unwrap_or_else(|e| panic!("{path}: {e}"));
    let c = delmesh::criteria::Criteria {
        facet_angle: Some(25.0),
        facet_size: Some(0.3.into()),
        facet_distance: Some(0.03.into()),
        cell_radius_edge_ratio: Some(3.0),
        cell_size: Some(0.3.into()),
        ..Default::default()
    };
    let mut m = delmesh::refine::Mesher::new(built.domain, c, Default::default()).unwrap();
    m.run().unwrap_or_else(|e| panic!("{path}: {e}"));
    assert!(
        !m.warnings().iter().any(|w| w.kind == delmesh::warning::WarningKind::VolumeMismatch),
        "{path}: {:?}",
        m.warnings()
    );
    let mesh = m.mesh();
    let p = |i: u32| {
        let k = 3 * i as usize;
        [mesh.positions[k], mesh.positions[k + 1], mesh.positions[k + 2]]
    };
    let mut vol = 0.0;
    let tets = mesh.tetrahedra.chunks_exact(4);
    let n = tets.len();
    for t in tets {
        let [a, b, c, d] = [p(t[0]), p(t[1]), p(t[2]), p(t[3])];
        let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
        let v = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
        let w = [d[0] - a[0], d[1] - a[1], d[2] - a[2]];
        vol += (u[0] * (v[1] * w[2] - v[2] * w[1]) - u[1] * (v[0] * w[2] - v[2] * w[0]) + u[2] * (v[0] * w[1] - v[1] * w[0])).abs() / 6.0;
    }
    (vol, n)
}

// ----- 1. a result that does not match its input ---------------------------------------------

#[test]
fn nested_shells_in_one_off_are_a_cavity_by_parity() {
    // Outer cube [-2, 3]^3 (125), inner [0, 1]^3 (1) in either orientation: a cavity, 124.
    for flip in [false, true] {
        let path = write(&format!("nested_{flip}.off"), &boxes_off(&[([-2.0; 3], [3.0; 3], false), ([0.0; 3], [1.0; 3], flip)]));
        let (vol, _) = mesh_volume(&path);
        assert!((vol - 124.0).abs() < 0.5, "inner flipped {flip}: volume {vol}, expected 124");
        let (stats, err) = cli_ok(&["mesh", "--input", &path]);
        assert!(stats.contains("\"volume_mismatch\":false"), "{stats}\n{err}");
    }
}

#[test]
fn a_thin_plate_that_default_sizes_cannot_follow_is_refused_with_the_fix() {
    // The plate: 10 x 10 x 0.01. Sizes that respect its thickness need over a
    // million vertices: refused (exit 2) with the thickness, where, and the two fixes.
    let path = write("plate.off", &boxes_off(&[([0.0; 3], [10.0, 10.0, 0.01], false)]));
    let e = cli_error(&["mesh", "--input", &path, "--stats"]);
    assert!(e.contains("has parts 0.01 thick") && e.contains("--max-vertices") && e.contains("smaller sizes"), "{e}");
    // With a vertex budget the default sizes are used, and the run says up front that it
    // will stop at the budget (exit code 3, a partial mesh).
    let o = delmesh(&["mesh", "--input", &path, "--max-vertices", "3000"]);
    assert_eq!(o.status.code(), Some(3), "{}", text(&o.stderr));
    assert!(text(&o.stderr).contains("will stop at the budget"), "{}", text(&o.stderr));
    // With sizes given, the user's choice is meshed, and a wrong result is reported.
    let o = delmesh(&["mesh", "--input", &path, "--facet-size", "0.35", "--facet-distance", "0.035", "--stats"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert!(text(&o.stdout).contains("\"volume_mismatch\":true"), "{}", text(&o.stdout));
    assert!(text(&o.stderr).contains("does not match its domain") && text(&o.stderr).contains("the domain's is 1"), "{}", text(&o.stderr));
}

#[test]
fn default_sizes_follow_a_thin_plate() {
    // 1 x 1 x 0.01: the default size (1/40 of the diagonal) is four times the thickness;
    // meshed with default sizes, the plate keeps its volume.
    let path = write("plate100.off", &boxes_off(&[([0.0; 3], [1.0, 1.0, 0.01], false)]));
    let out = support::scratch("plate100.mesh");
    let (stats, err) = cli_ok(&["mesh", "--input", &path, "--out", out.to_str().unwrap()]);
    assert!(stats.contains("\"volume_mismatch\":false"), "{stats}\n{err}");
    assert!(err.contains("lowered to the local thickness") && err.contains("0.01 thick"), "{err}");
    let vol = support::medit_volume(&out);
    assert!((vol - 0.01).abs() < 0.0005, "volume {vol}, expected 0.01");
    // A plate as thick as the default size is not thin: the sizes stay constant.
    let path = write("plate20.off", &boxes_off(&[([0.0; 3], [1.0, 1.0, 0.05], false)]));
    let (_, err) = cli_ok(&["mesh", "--input", &path]);
    assert!(!err.contains("lowered to the local thickness"), "{err}");
}

#[test]
fn a_flat_tetrahedron_never_gives_an_empty_complete_mesh() {
    let path = write("flat_tet.off", "OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0.3 0.3 0.001\n3 0 2 1\n3 0 1 3\n3 1 2 3\n3 2 0 3\n");
    let o = delmesh(&["mesh", "--input", &path, "--stats"]);
    let out = text(&o.stdout);
    let err = text(&o.stderr);
    assert!(!out.contains("\"cells\":0,"), "an empty mesh: {out}");
    if o.status.code() == Some(0) {
        assert!(out.contains("\"volume_mismatch\":false") || err.contains("does not match its domain"), "{out}\n{err}");
    } else {
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(err.contains("smaller sizes"), "{err}");
    }
}

#[test]
fn an_unbounded_outside_is_rejected() {
    let cube = write("cube.off", &boxes_off(&[([0.0; 3], [1.0; 3], false)]));
    let e = cli_error(&["mesh", "--input", &format!("{cube}:0,1")]);
    assert!(e.contains("outside") && e.contains("must be 0") && e.contains(":1,0"), "{e}");
    let e = cli_error(&["mesh", "--input", &format!("{cube}:2,3")]);
    assert!(e.contains("must be 0"), "{e}");
    // A nested complex with 0 outside stays valid.
    let outer = write("outer.off", &boxes_off(&[([-1.0; 3], [2.0; 3], false)]));
    cli_ok(&["mesh", "--input", &format!("{outer}:1,0"), "--input", &format!("{cube}:2,1"), "--facet-size", "0.3", "--facet-distance", "0.03"]);
}

#[test]
fn coincident_surfaces_with_different_sides_are_rejected() {
    let cube = write("cube.off", &boxes_off(&[([0.0; 3], [1.0; 3], false)]));
    let e = cli_error(&["mesh", "--input", &format!("{cube}:1,0"), "--input", &format!("{cube}:2,0")]);
    assert!(e.contains("share a triangle") && e.contains("different subdomains"), "{e}");
    let e = cli_error(&["mesh", "--input", &format!("{cube}:1,2"), "--input", &format!("{cube}:2,1")]);
    assert!(e.contains("share a triangle") || e.contains("must be 0"), "{e}");
}

#[test]
fn coordinates_far_from_the_origin_are_warned_about() {
    let far = write("far.off", &boxes_off(&[([1e15; 3], [1e15 + 1.0; 3], false)]));
    let (_, err) = cli_ok(&["mesh", "--input", &far]);
    assert!(err.contains("far from the origin") && err.contains("translate the model"), "{err}");
    let near = write("near.off", &boxes_off(&[([10.0; 3], [11.0; 3], false)]));
    let (_, err) = cli_ok(&["mesh", "--input", &near]);
    assert!(!err.contains("far from the origin"), "{err}");
}

#[test]
fn a_concave_obj_polygon_is_triangulated_not_fanned() {
    // An L-shaped prism: two concave hexagons (the fan from the first vertex overlaps
    // itself) and six quads. Volume 3.
    let mut s = String::new();
    for z in [0.0, 1.0] {
        for (x, y) in [(0., 0.), (2., 0.), (2., 1.), (1., 1.), (1., 2.), (0., 2.)] {
            s += &format!("v {x} {y} {z}\n");
        }
    }
    s += "f 6 5 4 3 2 1\nf 7 8 9 10 11 12\n";
    for k in 0..6 {
        let (a, b) = (k + 1, (k + 1) % 6 + 1);
        s += &format!("f {a} {b} {} {}\n", b + 6, a + 6);
    }
    let path = write("l.obj", &s);
    let (vol, n) = mesh_volume(&path);
    assert!(n > 0 && (vol - 3.0).abs() < 0.1, "volume {vol}");
}

// ----- 2. every run ends when its budget says so ------------------------------------------------

#[test]
fn relative_error_bounds_below_double_resolution_are_rejected() {
    let e = cli_error(&["mesh", "--implicit", "sphere", "--relative-error-bound", "1e-17"]);
    assert!(e.contains("--relative-error-bound") && e.contains("1e-15"), "{e}");
    use delmesh::domain::labeled::{bisect_lockstep, Bounds, LabeledDomain};
    let ball = Bounds::Sphere { center: delmesh::geometry::DVec3::ZERO, radius: 2.0 };
    let f = |p: delmesh::geometry::DVec3| Ok((p.length() < 1.0) as i32);
    assert!(LabeledDomain::new(f, ball, 1e-17, "ball").is_err());
    // Bisection stops at floating-point resolution even with a zero tolerance.
    let q = delmesh::domain::SegmentQuery { a: delmesh::geometry::DVec3::ZERO, b: delmesh::geometry::DVec3::new(2.0, 0.0, 0.0), la: 1, lb: 0 };
    let mut out = Vec::new();
    let mut calls = 0;
    bisect_lockstep(&[q], 0.0, &mut out, |p, o| {
        calls += 1;
        for (x, l) in p.iter().zip(o.iter_mut()) {
            *l = (x.length() < 1.0) as i32;
        }
        Ok(())
    })
    .unwrap();
    assert!(calls < 100, "{calls} bisection steps");
    assert!((out[0].unwrap().point.x - 1.0).abs() < 1e-15);
}

#[test]
fn impossible_radius_edge_ratios_are_rejected() {
    let e = cli_error(&["mesh", "--implicit", "sphere", "--cell-radius-edge-ratio", "0.5"]);
    assert!(e.contains("0.6124") && e.contains("--cell-radius-edge-ratio"), "{e}");
    let c = delmesh::criteria::Criteria { cell_radius_edge_ratio: Some(0.6), ..Default::default() };
    assert!(c.validate().is_err());
    let c = delmesh::criteria::Criteria { cell_radius_edge_ratio: Some(0.62), ..Default::default() };
    assert!(c.validate().is_ok());
}

#[test]
fn absurd_sizes_are_refused_unless_a_vertex_budget_is_set() {
    let e = cli_error(&["mesh", "--implicit", "sphere", "--facet-size", "1e-12"]);
    assert!(e.contains("facet_size = 1e-12") && e.contains("vertices") && e.contains("--max-vertices"), "{e}");
    // With a budget the run goes and stops at it (exit 3).
    let o = delmesh(&["mesh", "--implicit", "sphere", "--facet-size", "1e-12", "--max-vertices", "2000"]);
    assert_eq!(o.status.code(), Some(3), "{}", text(&o.stderr));
}

#[test]
fn a_huge_random_triangulation_is_refused_not_aborted() {
    let e = cli_error(&["delaunay", "--random", "10000000000"]);
    assert!(e.contains("memory") && e.contains("give at most"), "{e}");
}

#[test]
fn a_vertex_budget_below_the_initial_points_says_so() {
    let o = delmesh(&["mesh", "--implicit", "sphere", "--facet-size", "0.05", "--max-vertices", "5"]);
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(3), "{err}");
    assert!(err.contains("initialization alone placed") && err.contains("raise the vertex budget above"), "{err}");
}

/// A labeled image of a ball of label 1 (radius `r` voxels) holding a ball of label 2, in an
/// `n`^3 image of unit voxels; meshed with sizes `s`. Returns the mesher's warnings.
fn image_ball_warnings(n: usize, r: f64, s: f64) -> Vec<delmesh::warning::Warning> {
    use delmesh::model::image::{Image3, Voxels};
    let c = (n as f64 - 1.0) / 2.0;
    let mut v = vec![0u8; n * n * n];
    for k in 0..n {
        for j in 0..n {
            for i in 0..n {
                let d = ((i as f64 - c).powi(2) + (j as f64 - c).powi(2) + (k as f64 - c).powi(2)).sqrt();
                v[(k * n + j) * n + i] = if d < r / 2.0 { 2 } else if d < r { 1 } else { 0 };
            }
        }
    }
    let img = Image3 { dims: [n; 3], spacing: delmesh::geometry::DVec3::ONE, origin: delmesh::geometry::DVec3::ZERO, voxels: Voxels::U8(v) };
    let d = delmesh::domain::image::labeled_image_domain(
        std::sync::Arc::new(img),
        delmesh::domain::image::LabelInterpolation::Smooth,
        1e-3,
        "ball image",
    )
    .unwrap();
    let c = delmesh::criteria::Criteria {
        facet_angle: Some(30.0),
        facet_size: Some(s.into()),
        facet_distance: Some((s / 5.0).into()),
        cell_radius_edge_ratio: Some(2.0),
        cell_size: Some(s.into()),
        ..Default::default()
    };
    let mut m = delmesh::refine::Mesher::new(d, c, Default::default()).unwrap();
    m.run().unwrap();
    m.warnings().to_vec()
}

#[test]
fn an_image_mesh_is_checked_against_the_voxel_volumes() {
    let fine = image_ball_warnings(24, 9.0, 1.5);
    assert!(!fine.iter().any(|w| w.kind == delmesh::warning::WarningKind::VolumeMismatch), "{fine:?}");
    // Sizes far beyond the inner ball: it is missed or mangled, and that is said.
    let coarse = image_ball_warnings(24, 9.0, 40.0);
    assert!(coarse.iter().any(|w| w.kind == delmesh::warning::WarningKind::VolumeMismatch), "{coarse:?}");
}

#[test]
fn malformed_input_labels_say_how_to_write_them() {
    let cube = write("cube.off", &boxes_off(&[([0.0; 3], [1.0; 3], false)]));
    for spec in [format!("{cube}:1"), format!("{cube}:a,b")] {
        let e = cli_error(&["mesh", "--input", &spec]);
        assert!(e.contains("FILE:INSIDE,OUTSIDE"), "{e}");
    }
}

/// A label function whose volume nobody declares is checked against the volume its initial
/// grid probe saw: a ball in a spherical shell 0.05 thick, meshed at sizes above the shell's
/// thickness, comes out as the ball alone and says so; meshed finer than the shell (0.1
/// thick), and a ball alone, it does not.
#[test]
fn a_function_domain_is_checked_against_its_probed_volume() {
    use delmesh::domain::labeled::{Bounds, LabeledDomain};
    use delmesh::geometry::DVec3;
    use delmesh::refine::Mesher;
    let bounds = Bounds::Sphere { center: DVec3::ZERO, radius: 2.0 };
    let run = |th: f64, size: f64| {
        let f = move |p: DVec3| Ok(((p.length() - 1.0).abs() < th / 2.0 || p.length() < 0.5) as i32);
        let d = LabeledDomain::new(f, bounds, 1e-4, "ball in a shell").unwrap();
        let mut m = Mesher::new(Box::new(d), support::criteria(25.0, size, size / 10.0, 3.0, size), Default::default()).unwrap();
        m.run().unwrap();
        m.warnings().iter().find(|w| w.kind == delmesh::warning::WarningKind::VolumeMismatch).map(|w| w.message.clone())
    };
    let w = run(0.05, 0.1).expect("a mesh without the shell is reported");
    assert!(w.contains("grid probing of the domain estimates"), "{w}");
    assert_eq!(run(0.1, 0.05), None);
    assert_eq!(run(0.0, 0.1), None);
    // The shell alone, thinner than the sampling: no surface is found, and the error says
    // that the probe saw parts inside (not "check the sign convention").
    let f = |p: DVec3| Ok(((p.length() - 1.0).abs() < 0.01) as i32);
    let d = LabeledDomain::new(f, bounds, 1e-4, "thin shell").unwrap();
    let mut m = Mesher::new(Box::new(d), support::criteria(25.0, 0.1, 0.01, 3.0, 0.1), Default::default()).unwrap();
    match m.run() {
        Err(e @ delmesh::refine::MeshError::NoSurface { probed_volume: Some(v), .. }) => {
            assert!((v - 0.2513).abs() < 0.1, "{v}");
            assert!(e.to_string().contains("thinner than the sampling") && e.to_string().contains("smaller sizes"), "{e}");
        }
        other => panic!("expected NoSurface with a probed volume, got {other:?}"),
    }
}

/// Natively too, initialization (one call of many evaluations) stops at the time limit: a
/// label function of 50 us per call would take seconds to probe its grid; with a 0.3 s limit
/// the run stops with the time-limit error well before, and can be told to go on.
#[test]
fn a_slow_label_function_stops_at_the_time_limit_during_initialization() {
    use delmesh::domain::labeled::{Bounds, LabeledDomain};
    use delmesh::geometry::DVec3;
    use delmesh::refine::{MeshError, MeshOptions, Mesher, Phase};
    let slow = |p: DVec3| {
        let t = std::time::Instant::now();
        while t.elapsed().as_micros() < 50 {}
        Ok((p.length() < 1.0) as i32)
    };
    let d = LabeledDomain::new(slow, Bounds::Sphere { center: DVec3::ZERO, radius: 2.0 }, 1e-3, "slow ball").unwrap();
    let options = MeshOptions { time_limit: Some(0.3), ..Default::default() };
    let mut m = Mesher::new(Box::new(d), support::criteria(30.0, 0.02, 0.002, 2.0, 0.02), options).unwrap();
    let t0 = std::time::Instant::now();
    match m.step(1) {
        Err(MeshError::TimeLimit { limit }) => assert_eq!(limit, 0.3),
        other => panic!("expected the time limit, got {other:?}"),
    }
    // The grid alone is 49^3 = 117,649 evaluations (5.9 s): stopped within a second or so.
    assert!(t0.elapsed().as_secs_f64() < 3.0, "{:?}", t0.elapsed());
    assert_eq!(m.phase(), Phase::Init);
}
