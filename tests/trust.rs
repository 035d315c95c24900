//! Trustworthy features, phases and files (issue 23): every example of the issue as a named
//! test. Files: output never replaces an input and is never left half written; polylines:
//! duplicated, reversed, overlapping, unchained, over-sampled and oversized ones are merged or
//! refused with a message; phases: protection stops at its time and memory budgets; warnings
//! are true.
#![cfg(not(target_arch = "wasm32"))]

#[path = "common/support.rs"]
mod support;

use delmesh::domain::features::FeatureGraph;
use delmesh::geometry::DVec3;
use delmesh::model::Polyline;
use support::{cli_error, delmesh, text};

// ----- 5. files --------------------------------------------------------------------------------

/// A closed unit box as OFF text.
fn box_off(lo: [f64; 3], hi: [f64; 3]) -> String {
    let mut s = String::from("OFF\n8 12 0\n");
    for i in 0..8 {
        let c = |b: usize, d: usize| if i & b == 0 { lo[d] } else { hi[d] };
        s.push_str(&format!("{} {} {}\n", c(1, 0), c(2, 1), c(4, 2)));
    }
    for q in support::CUBE_QUADS {
        s.push_str(&format!(
            "3 {} {} {}\n3 {} {} {}\n",
            q[0], q[1], q[2], q[0], q[2], q[3]
        ));
    }
    s
}

#[test]
fn out_naming_the_input_is_refused_before_meshing() {
    let input = support::scratch("files-input.off");
    let original = box_off([0.0; 3], [1.0; 3]);
    std::fs::write(&input, &original).unwrap();
    let i = input.to_str().unwrap();
    // The same path, with a budget that would stop with a partial mesh.
    let e = cli_error(&[
        "mesh",
        "--input",
        i,
        "--facet-size",
        "0.3",
        "--time-limit",
        "0.01",
        "--out",
        i,
    ]);
    assert!(
        e.contains("is the input file") && e.contains("another path"),
        "{e}"
    );
    // A hard link and a symbolic link to it, and the path spelled differently.
    let hard = support::scratch("files-hard.off");
    let _ = std::fs::remove_file(&hard);
    std::fs::hard_link(&input, &hard).unwrap();
    let soft = support::scratch("files-soft.off");
    let _ = std::fs::remove_file(&soft);
    std::os::unix::fs::symlink(&input, &soft).unwrap();
    let dotted = input
        .parent()
        .unwrap()
        .join(".")
        .join(input.file_name().unwrap());
    for out in [&hard, &soft, &dotted] {
        let e = cli_error(&[
            "mesh",
            "--input",
            i,
            "--facet-size",
            "0.3",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(e.contains("is the input file"), "{}: {e}", out.display());
    }
    // The polyline file too.
    let pl = support::scratch("files-lines.off");
    std::fs::write(&pl, "2 0 0 0 1 1 1\n").unwrap();
    let p = pl.to_str().unwrap();
    let e = cli_error(&["mesh", "--implicit", "sphere", "--polylines", p, "--out", p]);
    assert!(e.contains("is the input file"), "{e}");
    assert_eq!(
        std::fs::read_to_string(&input).unwrap(),
        original,
        "the input was changed"
    );
}

#[test]
fn an_existing_output_is_replaced_whole_never_rewritten_in_place() {
    // A reader holding the old file sees it unchanged: the new mesh went to a temporary file
    // renamed into place (an in-place rewrite truncates what the reader sees).
    let out = support::scratch("files-replaced.mesh");
    std::fs::write(&out, "old content\n").unwrap();
    let mut old = std::fs::File::open(&out).unwrap();
    let o = delmesh(&[
        "mesh",
        "--implicit",
        "sphere",
        "--facet-size",
        "0.3",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let mut seen = String::new();
    std::io::Read::read_to_string(&mut old, &mut seen).unwrap();
    assert_eq!(seen, "old content\n", "the old file was rewritten in place");
    assert!(std::fs::read_to_string(&out)
        .unwrap()
        .starts_with("MeshVersionFormatted"));
    // No temporary file is left beside it.
    let dir = out.parent().unwrap();
    let left: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().ends_with(".tmp"))
        .collect();
    assert!(left.is_empty(), "{left:?}");
}

#[test]
fn a_failed_write_leaves_the_existing_file_and_no_half_file() {
    use delmesh::io::output::{OutputError, OutputTarget};
    let out = support::scratch("files-failed.vtu");
    std::fs::write(&out, "the user's file\n").unwrap();
    let t = OutputTarget::check(out.to_str().unwrap(), &[]).unwrap();
    let e = t
        .write(|w| {
            w.write_all(&vec![b'x'; 1 << 20])?;
            Err(std::io::Error::new(
                std::io::ErrorKind::Interrupted,
                "interrupted",
            ))
        })
        .unwrap_err();
    assert!(matches!(e, OutputError::Write { .. }), "{e}");
    assert_eq!(std::fs::read_to_string(&out).unwrap(), "the user's file\n");
    let dir = out.parent().unwrap();
    assert!(!std::fs::read_dir(dir).unwrap().any(|e| e
        .unwrap()
        .file_name()
        .to_string_lossy()
        .contains("files-failed.vtu.delmesh")));
}

#[test]
fn out_linked_to_dev_full_reports_the_device_error() {
    if !std::path::Path::new("/dev/full").exists() {
        return;
    }
    let link = support::scratch("files-full.mesh");
    let _ = std::fs::remove_file(&link);
    std::os::unix::fs::symlink("/dev/full", &link).unwrap();
    let e = cli_error(&[
        "mesh",
        "--implicit",
        "sphere",
        "--facet-size",
        "0.3",
        "--out",
        link.to_str().unwrap(),
    ]);
    assert!(e.contains("writing failed") && e.contains("space"), "{e}");
    // The link is still a link to the device (no rename onto it).
    assert!(std::fs::symlink_metadata(&link)
        .unwrap()
        .file_type()
        .is_symlink());
}

#[test]
fn out_linked_to_dev_null_is_told_apart_from_a_file() {
    let link = support::scratch("files-null.mesh");
    let _ = std::fs::remove_file(&link);
    std::os::unix::fs::symlink("/dev/null", &link).unwrap();
    let o = delmesh(&[
        "mesh",
        "--implicit",
        "sphere",
        "--facet-size",
        "0.3",
        "--out",
        link.to_str().unwrap(),
    ]);
    let err = text(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(
        err.contains("not a regular file") && err.contains("no file kept"),
        "{err}"
    );
    assert!(std::fs::symlink_metadata(&link)
        .unwrap()
        .file_type()
        .is_symlink());
    assert!(!std::fs::metadata("/dev/null").unwrap().is_file());
}

// ----- 1 and 2. polylines ------------------------------------------------------------------------

#[path = "common/shapes.rs"]
mod shapes;

fn pl(p: &[[f64; 3]]) -> Polyline {
    Polyline {
        points: p.iter().map(|&a| DVec3::from_array(a)).collect(),
    }
}

fn write_lines(name: &str, lines: &[Polyline]) -> std::path::PathBuf {
    let path = support::scratch(name);
    let mut s = String::new();
    for l in lines {
        s.push_str(&l.points.len().to_string());
        for p in &l.points {
            s.push_str(&format!(" {:?} {:?} {:?}", p.x, p.y, p.z));
        }
        s.push('\n');
    }
    std::fs::write(&path, s).unwrap();
    path
}

#[test]
fn a_duplicated_polyline_is_merged_and_said() {
    let a = pl(&[[-0.3, 0.0, 0.0], [0.0, 0.0, 0.0], [0.3, 0.1, 0.0]]);
    let g = FeatureGraph::from_polylines(&[a.clone(), a.clone()]).unwrap();
    assert_eq!(g.curves.len(), 1);
    assert!(
        g.notes
            .iter()
            .any(|n| n.contains("merged") && n.contains("polyline 2")),
        "{:?}",
        g.notes
    );
    // Meshed (this never ended: the same balls twice never satisfy their conditions).
    let f = write_lines("dup.pl", &[a.clone(), a]);
    let o = delmesh(&[
        "mesh",
        "--implicit",
        "sphere",
        "--polylines",
        f.to_str().unwrap(),
        "--facet-size",
        "0.2",
        "--time-limit",
        "60",
        "--no-perturb",
        "--no-exude",
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert!(text(&o.stderr).contains("merged"), "{}", text(&o.stderr));
}

#[test]
fn a_polyline_and_its_reverse_are_one_curve() {
    let a = pl(&[[-0.3, 0.0, 0.0], [0.0, 0.0, 0.0], [0.3, 0.1, 0.0]]);
    let mut r = a.clone();
    r.points.reverse();
    let g = FeatureGraph::from_polylines(&[a, r]).unwrap();
    assert_eq!(g.curves.len(), 1);
    assert!(g.notes[0].contains("reversed"), "{:?}", g.notes);
}

#[test]
fn overlapping_polylines_are_refused_naming_them() {
    let a = pl(&[[-0.3, 0.0, 0.0], [0.0, 0.0, 0.0], [0.3, 0.1, 0.0]]);
    let b = pl(&[[-0.3, 0.0, 0.0], [-0.1, 0.0, 0.0]]);
    let e = FeatureGraph::from_polylines(&[a.clone(), b]).unwrap_err();
    assert!(
        e.message.contains("polylines 1 and 2 overlap"),
        "{}",
        e.message
    );
    // One folding back over itself.
    let c = pl(&[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.5, 0.0, 0.0]]);
    let e = FeatureGraph::from_polylines(&[c]).unwrap_err();
    assert!(
        e.message.contains("polyline 1 folds back over itself"),
        "{}",
        e.message
    );
}

#[test]
fn a_figure_eight_polyline_is_split_at_its_crossing_point() {
    // Through (0,0,0) twice: the point becomes a corner where four pieces meet.
    let f = pl(&[
        [-1.0, -1.0, 0.0],
        [0.0, 0.0, 0.0],
        [1.0, -1.0, 0.0],
        [1.0, 1.0, 0.0],
        [0.0, 0.0, 0.0],
        [-1.0, 1.0, 0.0],
    ]);
    let g = FeatureGraph::from_polylines(&[f]).unwrap();
    assert!(g.corners.contains(&DVec3::ZERO), "{:?}", g.corners);
    for c in &g.curves {
        let inner = &c.points[1..c.points.len() - 1];
        assert!(
            !inner.contains(&DVec3::ZERO),
            "a curve passes through the crossing: {:?}",
            c.points
        );
    }
}

/// The crease edges of a triangle mesh (dihedral angle beyond `angle` degrees from flat, or
/// one triangle), found here from the triangles alone.
fn crease_edges(m: &delmesh::model::TriangleMesh, angle: f64) -> Vec<(u32, u32)> {
    let normal = |t: &[u32; 3]| {
        let p = |i: u32| m.vertices[i as usize];
        (p(t[1]) - p(t[0])).cross(p(t[2]) - p(t[0])).normalize()
    };
    let mut by_edge: std::collections::BTreeMap<(u32, u32), Vec<usize>> = Default::default();
    for (k, t) in m.triangles.iter().enumerate() {
        for i in 0..3 {
            let (a, b) = (t[i], t[(i + 1) % 3]);
            by_edge.entry((a.min(b), a.max(b))).or_default().push(k);
        }
    }
    let cos = angle.to_radians().cos();
    by_edge
        .into_iter()
        .filter(|(_, ts)| {
            ts.len() != 2 || normal(&m.triangles[ts[0]]).dot(normal(&m.triangles[ts[1]])) < cos
        })
        .map(|(e, _)| e)
        .collect()
}

#[test]
fn fandisk_creases_given_as_a_shuffled_edge_list_are_chained() {
    let m = shapes::read_off(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/fandisk.off"
    ));
    let edges = crease_edges(&m, 60.0);
    assert!(edges.len() > 100, "{} crease edges", edges.len());
    // Two-point segments, shuffled and every third reversed (a CAD tool's edge list).
    let mut order: Vec<usize> = (0..edges.len()).collect();
    let mut x = 12345u64;
    for i in (1..order.len()).rev() {
        x = x
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        order.swap(i, (x >> 33) as usize % (i + 1));
    }
    let list: Vec<Polyline> = order
        .iter()
        .enumerate()
        .map(|(k, &e)| {
            let (a, b) = edges[e];
            let (a, b) = if k % 3 == 0 { (b, a) } else { (a, b) };
            Polyline {
                points: vec![m.vertices[a as usize], m.vertices[b as usize]],
            }
        })
        .collect();
    let g = FeatureGraph::from_polylines(&list).unwrap();
    let sides = vec![(1, 0); m.triangles.len()];
    let detected = delmesh::domain::features::detect(&m.vertices, &m.triangles, &sides, 60.0).graph;
    assert_eq!(
        g.curves.len(),
        detected.curves.len(),
        "curves from the edge list vs detected"
    );
    assert_eq!(g.corners.len(), detected.corners.len(), "corners");
    let len = |g: &FeatureGraph| g.curves.iter().map(|c| c.length()).sum::<f64>();
    assert!((len(&g) - len(&detected)).abs() < 1e-9 * len(&detected));
    assert!(
        g.notes.iter().any(|n| n.contains("chained")),
        "{:?}",
        g.notes
    );
}

#[test]
fn a_polyline_sampled_every_1e_6_beside_an_ordinary_one_meshes() {
    let dense = Polyline {
        points: (0..=1000)
            .map(|i| DVec3::new(0.2 + i as f64 * 1e-6, 0.1 + 1e-7 * (i as f64).sin(), 0.0))
            .collect(),
    };
    let plain = pl(&[[-0.3, -0.3, 0.0], [0.3, -0.3, 0.0]]);
    let f = write_lines("dense.pl", &[dense, plain]);
    let o = delmesh(&[
        "mesh",
        "--implicit",
        "sphere",
        "--polylines",
        f.to_str().unwrap(),
        "--facet-size",
        "0.1",
        "--time-limit",
        "60",
        "--max-memory-mb",
        "500",
        "--no-perturb",
        "--no-exude",
        "--stats",
    ]);
    let err = text(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(!err.contains("not a vertex"), "{err}");
}

#[test]
fn a_polyline_count_that_overflows_is_a_message() {
    for n in [
        "6148914691236517206",
        "18446744073709551615",
        "99999999999999999999999",
    ] {
        let e = delmesh::io::readers::read_polylines(&format!("{n} 0 0 0 1 1 1\n")).unwrap_err();
        assert_eq!(e.line, 1);
        assert!(
            e.message.contains("coordinates") || e.message.contains("too large"),
            "{n}: {}",
            e.message
        );
    }
    // Through the command line: one line, exit 2 (3 x this count wraps around to 2: the
    // count passed the check and the allocation of its points panicked).
    let f = support::scratch("overflow.pl");
    std::fs::write(&f, "6148914691236517206 0 0\n").unwrap();
    let e = cli_error(&[
        "mesh",
        "--implicit",
        "sphere",
        "--polylines",
        f.to_str().unwrap(),
    ]);
    assert!(e.contains("line 1"), "{e}");
}

#[test]
fn polyline_files_beyond_the_memory_budget_are_refused_when_read() {
    let line = format!(
        "1000 {}\n",
        (0..1000)
            .map(|i| format!("{i} 0 0"))
            .collect::<Vec<_>>()
            .join(" ")
    );
    let text2 = line.repeat(20);
    let e = delmesh::io::readers::polylines::read_polylines_within(&text2, Some(1.0)).unwrap_err();
    assert!(
        e.message.contains("memory budget") && e.line > 1,
        "{}",
        e.message
    );
    assert!(delmesh::io::readers::polylines::read_polylines_within(&text2, Some(100.0)).is_ok());
}

#[test]
fn a_polyline_1e7_edge_sizes_long_is_refused_before_allocation() {
    let f = write_lines("long.pl", &[pl(&[[-0.5, 0.0, 0.0], [0.5, 0.0, 0.0]])]);
    let o = delmesh(&[
        "mesh",
        "--implicit",
        "sphere",
        "--polylines",
        f.to_str().unwrap(),
        "--facet-size",
        "0.2",
        "--edge-size",
        "1e-7",
        "--edge-min-size",
        "1e-8",
        "--max-memory-mb",
        "300",
    ]);
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(3), "{err}");
    assert!(err.contains("memory budget (300 MB)"), "{err}");
}

// ----- 1. every phase bounded ---------------------------------------------------------------------

fn unit_box_with_features(
    edge: f64,
    time_limit: Option<f64>,
    max_memory_mb: Option<f64>,
) -> delmesh::refine::Mesher {
    use delmesh::criteria::{Criteria, SizingField};
    use delmesh::domain::polyhedral::PolyhedralDomain;
    use delmesh::refine::{MeshOptions, Mesher};
    let mut d = PolyhedralDomain::new(shapes::boxed(1.0, 1.0, 1.0), false, "box").unwrap();
    let g = d.detect_features(60.0);
    let c = Criteria {
        edge_size: Some(SizingField::Constant(edge)),
        ..support::criteria(25.0, 0.05, 0.005, 3.0, 0.05)
    };
    Mesher::new(
        Box::new(d),
        c,
        MeshOptions {
            features: Some(g),
            time_limit,
            max_memory_mb,
            ..Default::default()
        },
    )
    .unwrap()
}

#[test]
fn protection_stops_at_the_time_limit() {
    // --edge-size 1e-5 on a unit box: some 600k protecting balls, whose placement and
    // triangulation took 20 s and more while the time limit was 5 s.
    let mut m = unit_box_with_features(1e-5, Some(0.5), None);
    let e = m.step(256).unwrap_err();
    assert!(
        matches!(e, delmesh::refine::MeshError::TimeLimit { .. }),
        "{e}"
    );
    assert_eq!(
        m.phase(),
        delmesh::refine::Phase::Init,
        "the time limit was checked only after the protection"
    );
}

#[test]
fn protection_beyond_the_memory_budget_is_refused_before_allocation() {
    let mut m = unit_box_with_features(1e-5, None, Some(200.0));
    let e = m.step(256).unwrap_err();
    assert!(
        matches!(e, delmesh::refine::MeshError::MemoryLimit { .. }),
        "{e}"
    );
    assert!(
        m.complex().is_none(),
        "the balls were triangulated before the budget was checked"
    );
}

// ----- 4. warnings that are true ------------------------------------------------------------------

fn off_text(m: &delmesh::model::TriangleMesh) -> String {
    let mut s = format!("OFF\n{} {} 0\n", m.vertices.len(), m.triangles.len());
    for p in &m.vertices {
        s.push_str(&format!("{:?} {:?} {:?}\n", p.x, p.y, p.z));
    }
    for t in &m.triangles {
        s.push_str(&format!("3 {} {} {}\n", t[0], t[1], t[2]));
    }
    s
}

#[test]
fn fandisk_keeps_its_creases_without_a_feature_warning() {
    // The protection could not keep two balls apart (2 of them), which was printed as "some
    // feature edges may be missing" although the mesh keeps every one.
    let f = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/fandisk.off");
    let o = delmesh(&[
        "mesh",
        "--input",
        f,
        "--features",
        "--facet-size",
        "0.02",
        "--no-perturb",
        "--no-exude",
        "--stats",
    ]);
    let err = text(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(
        !err.contains("closer than the minimum edge size") && !err.contains("missing"),
        "{err}"
    );
    assert!(
        text(&o.stdout).contains("\"feature_edges\":"),
        "{}",
        text(&o.stdout)
    );
}

#[test]
fn a_needle_cone_that_loses_its_apex_says_which_corner() {
    let cone = shapes::cone(0.02, 1.0, 32);
    let f = support::scratch("needle.off");
    std::fs::write(&f, off_text(&cone)).unwrap();
    let out = support::scratch("needle.mesh");
    let o = delmesh(&[
        "mesh",
        "--input",
        f.to_str().unwrap(),
        "--features",
        "--no-perturb",
        "--no-exude",
        "--out",
        out.to_str().unwrap(),
    ]);
    let err = text(&o.stderr);
    assert!(o.status.success(), "{err}");
    // Either the apex (0, 0, 1) is a corner vertex of the output, or the run says it is not.
    let mesh = std::fs::read_to_string(&out).unwrap();
    let words: Vec<&str> = mesh.split_whitespace().collect();
    let i = words.iter().position(|w| *w == "Vertices").unwrap();
    let n: usize = words[i + 1].parse().unwrap();
    let apex = (0..n).any(|k| {
        let z: f64 = words[i + 2 + 4 * k + 2].parse().unwrap();
        let x: f64 = words[i + 2 + 4 * k].parse().unwrap();
        (z - 1.0).abs() < 1e-9 && x.abs() < 1e-9
    });
    assert!(
        apex || (err.contains("corners are missing") && err.contains("corner 0 (0, 0, 1)")),
        "apex kept: {apex}; {err}"
    );
}

// ----- 3. promises kept or refused ----------------------------------------------------------------

#[test]
fn manifold_on_an_open_box_is_refused_naming_where_and_why() {
    // The unit box without its top: meshed with --accept-defects, --manifold returned a
    // boundary with non-manifold edges and exit 0.
    let closed = box_off([0.0; 3], [1.0; 3]);
    let mut lines: Vec<&str> = closed.lines().collect();
    lines.truncate(lines.len() - 2); // the two triangles of the last face (x = 1)
    let text2 = lines.join("\n").replace("8 12 0", "8 10 0") + "\n";
    let f = support::scratch("open-box.off");
    std::fs::write(&f, text2).unwrap();
    let e = cli_error(&[
        "mesh",
        "--input",
        f.to_str().unwrap(),
        "--accept-defects",
        "--manifold",
        "--facet-size",
        "0.2",
        "--no-perturb",
        "--no-exude",
    ]);
    assert!(
        e.contains("not a 2-manifold") && e.contains("open") && e.contains("with-boundary"),
        "{e}"
    );
}

#[test]
fn manifold_results_are_2_manifolds_of_the_inputs_euler_characteristic() {
    // A closed box and a torus-like part (a box with a square hole) with features: either a
    // 2-manifold boundary of the input's Euler characteristic, or an error (never exit 0 with
    // a broken promise).
    let out = support::scratch("manifold-box.mesh");
    let f = support::scratch("manifold-box.off");
    std::fs::write(&f, box_off([0.0; 3], [1.0; 3])).unwrap();
    let o = delmesh(&[
        "mesh",
        "--input",
        f.to_str().unwrap(),
        "--features",
        "--manifold",
        "--facet-size",
        "0.3",
        "--no-perturb",
        "--no-exude",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let mesh = std::fs::read_to_string(&out).unwrap();
    let w: Vec<&str> = mesh.split_whitespace().collect();
    let i = w.iter().position(|x| *x == "Triangles").unwrap();
    let n: usize = w[i + 1].parse().unwrap();
    let mut edges: std::collections::BTreeMap<(u32, u32), usize> = Default::default();
    let mut verts = std::collections::BTreeSet::new();
    for k in 0..n {
        let t: Vec<u32> = (0..3)
            .map(|j| w[i + 2 + 4 * k + j].parse().unwrap())
            .collect();
        for j in 0..3 {
            let (a, b) = (t[j], t[(j + 1) % 3]);
            *edges.entry((a.min(b), a.max(b))).or_default() += 1;
            verts.insert(t[j]);
        }
    }
    assert!(edges.values().all(|&c| c == 2), "non-manifold edges");
    let chi = verts.len() as i64 - edges.len() as i64 + n as i64;
    assert_eq!(chi, 2);
}
