//! Polyhedral and image domains (issue 6): CGAL's elephant and liver through the library,
//! input-surface defects through the library and the CLI, polyhedral complexes, and
//! grey-level images written by the test.
//!
//! Every mesh is checked by the independent checker (tests/common/checker.rs: structure,
//! faces against tetrahedra, orientation, volumes, topology) and, against its input surface,
//! by an independent Hausdorff-distance estimate (tests/common/hausdorff.rs). Inputs other
//! than CGAL's data are generated here, so every expected value (Euler characteristic,
//! volume, bounding box, defect counts) is known exactly.
#![cfg(not(target_arch = "wasm32"))]

#[path = "common/checker.rs"]
mod checker;
#[path = "common/hausdorff.rs"]
mod hausdorff;

use checker::*;
use delmesh::criteria::{Criteria, SizingField};
use delmesh::domain::image::{grey_image_domain, labeled_image_domain, Inside, LabelInterpolation};
use delmesh::domain::labeled::DEFAULT_RELATIVE_ERROR;
use delmesh::domain::polyhedral::{PolyhedralDomain, Surface};
use delmesh::domain::Domain;
use delmesh::geometry::DVec3;
use delmesh::io::readers::{detect_surface_format, read_image, read_surface};
use delmesh::io::TriangleMesh;
use delmesh::mesh::Mesh;
use delmesh::refine::{MeshOptions, Mesher, Phase};
use hausdorff::{hausdorff, triangles_of, TriangleSet};
use std::collections::{BTreeMap, HashMap};
use std::f64::consts::PI;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::Arc;
use std::time::Instant;

// ----- helpers ---------------------------------------------------------------------------

/// CGAL-style criteria: angle, facet size, facet distance, radius-edge ratio, cell size.
fn criteria(angle: f64, fsize: f64, fdist: f64, rer: f64, csize: f64) -> Criteria {
    Criteria {
        facet_angle: Some(angle),
        facet_size: Some(SizingField::Constant(fsize)),
        facet_distance: Some(SizingField::Constant(fdist)),
        cell_radius_edge_ratio: Some(rer),
        cell_size: Some(SizingField::Constant(csize)),
    }
}

/// The same criteria as CLI flags.
fn criteria_flags(angle: f64, fsize: f64, fdist: f64, rer: f64, csize: f64) -> Vec<String> {
    [
        ("--facet-angle", angle),
        ("--facet-size", fsize),
        ("--facet-distance", fdist),
        ("--cell-radius-edge-ratio", rer),
        ("--cell-size", csize),
    ]
    .iter()
    .flat_map(|(k, v)| [k.to_string(), v.to_string()])
    .collect()
}

fn bounds(angle: f64, fsize: f64, rer: f64, csize: f64) -> Bounds {
    Bounds {
        facet_angle: Some(angle),
        facet_size: Some(fsize),
        cell_radius_edge_ratio: Some(rer),
        cell_size: Some(csize),
    }
}

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data").join(name)
}

/// A unique scratch path for this test run.
fn scratch(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("domain-tests-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn ok<T>(r: Result<T, String>, what: &str) -> T {
    r.unwrap_or_else(|e| panic!("{what}: {e}"))
}

/// Runs a domain to the end; returns the mesher (for validate) and the mesh.
fn run(domain: Box<dyn Domain>, c: Criteria) -> (Mesher, Mesh) {
    let mut m = Mesher::new(domain, c, MeshOptions::default()).expect("Mesher::new");
    let p = m.run().unwrap_or_else(|e| panic!("meshing failed: {e}"));
    assert_eq!(p.phase, Phase::Done);
    let mesh = m.mesh();
    (m, mesh)
}

fn delmesh(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_delmesh"))
        .args(args)
        .output()
        .expect("running delmesh")
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

/// Runs the CLI expecting success; returns the `--stats` JSON line.
fn delmesh_ok(args: &[&str]) -> Json {
    let o = delmesh(args);
    assert!(
        o.status.success(),
        "{args:?}: exit {:?}, stderr: {}",
        o.status.code(),
        text(&o.stderr)
    );
    let out = text(&o.stdout);
    let line = out
        .lines()
        .find(|l| l.starts_with('{'))
        .unwrap_or_else(|| panic!("no --stats line in {out}"));
    ok(Json::parse(line), "--stats JSON")
}

/// Runs the CLI expecting an input error: exit code 2, one line on stderr starting with
/// `delmesh: error: `, no panic, nothing on stdout. Returns the line.
fn delmesh_error(args: &[&str]) -> String {
    let o = delmesh(args);
    let err = text(&o.stderr);
    assert_eq!(
        o.status.code(),
        Some(2),
        "{args:?}: exit {:?}, stderr: {err}",
        o.status.code()
    );
    assert!(!err.contains("panicked"), "{args:?} panicked: {err}");
    let lines: Vec<&str> = err.lines().collect();
    assert_eq!(lines.len(), 1, "{args:?}: expected a one-line error, got:\n{err}");
    assert!(lines[0].starts_with("delmesh: error: "), "{args:?}: {err}");
    assert!(o.stdout.is_empty(), "{args:?}: stdout: {}", text(&o.stdout));
    lines[0].to_string()
}

// ----- indexed surfaces generated by the tests --------------------------------------------

/// An indexed triangle surface: positions and triangles.
#[derive(Clone, Debug, Default)]
struct Surf {
    v: Vec<V3>,
    t: Vec<[u32; 3]>,
}

impl Surf {
    /// An axis-aligned cube `[lo, lo + s]^3`, outward, corners `i + 2 j + 4 k`.
    fn cube(lo: V3, s: f64) -> Surf {
        let v = (0..8u32)
            .map(|i| {
                [
                    lo[0] + s * (i & 1) as f64,
                    lo[1] + s * ((i >> 1) & 1) as f64,
                    lo[2] + s * ((i >> 2) & 1) as f64,
                ]
            })
            .collect();
        let quads = [
            [0, 2, 3, 1],
            [4, 5, 7, 6],
            [0, 1, 5, 4],
            [2, 6, 7, 3],
            [0, 4, 6, 2],
            [1, 3, 7, 5],
        ];
        let t = quads
            .iter()
            .flat_map(|q: &[u32; 4]| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
            .collect();
        Surf { v, t }
    }

    /// An icosphere: the icosahedron subdivided `level` times, projected on the sphere.
    fn icosphere(c: V3, r: f64, level: usize) -> Surf {
        let g = (1.0 + 5f64.sqrt()) / 2.0;
        let mut v: Vec<V3> = vec![
            [-1.0, g, 0.0],
            [1.0, g, 0.0],
            [-1.0, -g, 0.0],
            [1.0, -g, 0.0],
            [0.0, -1.0, g],
            [0.0, 1.0, g],
            [0.0, -1.0, -g],
            [0.0, 1.0, -g],
            [g, 0.0, -1.0],
            [g, 0.0, 1.0],
            [-g, 0.0, -1.0],
            [-g, 0.0, 1.0],
        ];
        let mut t: Vec<[u32; 3]> = vec![
            [0, 11, 5],
            [0, 5, 1],
            [0, 1, 7],
            [0, 7, 10],
            [0, 10, 11],
            [1, 5, 9],
            [5, 11, 4],
            [11, 10, 2],
            [10, 7, 6],
            [7, 1, 8],
            [3, 9, 4],
            [3, 4, 2],
            [3, 2, 6],
            [3, 6, 8],
            [3, 8, 9],
            [4, 9, 5],
            [2, 4, 11],
            [6, 2, 10],
            [8, 6, 7],
            [9, 8, 1],
        ];
        for _ in 0..level {
            let mut mid: HashMap<(u32, u32), u32> = HashMap::new();
            let mut nt = Vec::with_capacity(4 * t.len());
            for f in &t {
                let mut m = [0u32; 3];
                for k in 0..3 {
                    let (a, b) = (f[k], f[(k + 1) % 3]);
                    let key = (a.min(b), a.max(b));
                    m[k] = *mid.entry(key).or_insert_with(|| {
                        v.push(scale(add(v[a as usize], v[b as usize]), 0.5));
                        (v.len() - 1) as u32
                    });
                }
                nt.extend([
                    [f[0], m[0], m[2]],
                    [f[1], m[1], m[0]],
                    [f[2], m[2], m[1]],
                    [m[0], m[1], m[2]],
                ]);
            }
            t = nt;
        }
        let v = v.iter().map(|p| add(c, scale(*p, r / norm(*p)))).collect();
        Surf { v, t }
    }

    /// Two surfaces in one (indices of the second shifted).
    fn union(&self, o: &Surf) -> Surf {
        let n = self.v.len() as u32;
        let mut s = self.clone();
        s.v.extend(&o.v);
        s.t.extend(o.t.iter().map(|f| f.map(|x| x + n)));
        s
    }

    /// Signed enclosed volume.
    fn volume(&self) -> f64 {
        self.t
            .iter()
            .map(|f| {
                let p = f.map(|i| self.v[i as usize]);
                dot(p[0], cross(p[1], p[2])) / 6.0
            })
            .sum()
    }

    fn tris(&self) -> Vec<[V3; 3]> {
        self.t.iter().map(|f| f.map(|i| self.v[i as usize])).collect()
    }

    fn off(&self) -> String {
        let mut s = format!("OFF\n{} {} 0\n", self.v.len(), self.t.len());
        for p in &self.v {
            // {:?} of f64 round-trips exactly.
            writeln!(s, "{:?} {:?} {:?}", p[0], p[1], p[2]).unwrap();
        }
        for f in &self.t {
            writeln!(s, "3 {} {} {}", f[0], f[1], f[2]).unwrap();
        }
        s
    }

    fn binary_stl(&self) -> Vec<u8> {
        let mut b = b"binary STL written by tests/domains.rs".to_vec();
        b.resize(80, 0);
        b.extend((self.t.len() as u32).to_le_bytes());
        for f in &self.t {
            b.extend([0u8; 12]);
            for &i in f {
                for x in self.v[i as usize] {
                    b.extend((x as f32).to_le_bytes());
                }
            }
            b.extend([0u8; 2]);
        }
        b
    }

    fn triangle_mesh(&self) -> TriangleMesh {
        TriangleMesh {
            vertices: self.v.iter().map(|p| DVec3::from_array(*p)).collect(),
            triangles: self.t.clone(),
            patches: vec![0; self.t.len()],
        }
    }

    /// Writes the OFF file; returns its path as a string.
    fn write(&self, name: &str) -> String {
        let p = scratch(name);
        std::fs::write(&p, self.off()).unwrap();
        p.to_str().unwrap().to_string()
    }
}

// ----- meshes read back from the CLI ------------------------------------------------------

/// The faces between tetrahedra of different labels (the outside, 0, included), from the
/// tetrahedra alone, keyed by side pair `(first, second)` as delmesh stores them (`(inside,
/// 0)` outside, `(smaller, larger)` between subdomains), oriented out of the first.
fn label_faces(m: &Mesh) -> BTreeMap<(i32, i32), Vec<[u32; 3]>> {
    const FACES: [[usize; 3]; 4] = [[1, 2, 3], [0, 3, 2], [0, 1, 3], [0, 2, 1]];
    let mut faces: HashMap<[u32; 3], Vec<(i32, [u32; 3])>> = HashMap::new();
    for (k, t) in tets(m).enumerate() {
        for f in FACES {
            let o = f.map(|i| t[i]);
            let mut key = o;
            key.sort_unstable();
            faces.entry(key).or_default().push((m.tetrahedron_labels[k], o));
        }
    }
    let mut out: BTreeMap<(i32, i32), Vec<[u32; 3]>> = BTreeMap::new();
    let mut keys: Vec<_> = faces.keys().copied().collect();
    keys.sort_unstable();
    for key in keys {
        let v = &faces[&key];
        match v.as_slice() {
            [(l, o)] => out.entry((*l, 0)).or_default().push(*o),
            [(l0, o0), (l1, o1)] if l0 != l1 => {
                let (a, b, o) = if l0 < l1 { (*l0, *l1, *o0) } else { (*l1, *l0, *o1) };
                out.entry((a, b)).or_default().push(o);
            }
            _ => {}
        }
    }
    out
}

/// A mesh from a Medit file written by the CLI: its tetrahedra and labels; triangles and
/// their sides recomputed from the tetrahedra, after checking that the file's triangles are
/// exactly those faces.
fn mesh_from_medit(path: &str) -> Mesh {
    let md = ok(
        read_medit(&std::fs::read_to_string(path).expect("the .mesh file")),
        path,
    );
    let mut m = Mesh {
        positions: md.positions.clone(),
        vertex_dimensions: md.vertex_refs.iter().map(|&r| r as u8).collect(),
        tetrahedra: md.tetrahedra.clone(),
        tetrahedron_labels: md.tetrahedron_refs.iter().map(|&r| r as i32).collect(),
        ..Default::default()
    };
    let faces = label_faces(&m);
    let sorted = |f: &[u32]| {
        let mut s = [f[0], f[1], f[2]];
        s.sort_unstable();
        s
    };
    let mut want: Vec<[u32; 3]> = faces.values().flatten().map(|f| sorted(f)).collect();
    let mut got: Vec<[u32; 3]> = md.triangles.chunks_exact(3).map(sorted).collect();
    want.sort_unstable();
    got.sort_unstable();
    assert!(
        got == want,
        "{path}: the triangles are not the faces between labels ({} vs {})",
        got.len(),
        want.len()
    );
    for (&(a, b), fs) in &faces {
        for f in fs {
            m.triangles.extend_from_slice(f);
            m.triangle_subdomains.extend_from_slice(&[a, b]);
            m.triangle_labels.push(1);
        }
    }
    m
}

/// Axis-aligned bounding box of the vertices.
fn bbox(m: &Mesh) -> (V3, V3) {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in m.positions.chunks_exact(3) {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    (lo, hi)
}

/// The boundary of subdomain `l`: every triangle with `l` on a side, oriented out of `l`.
fn subdomain_boundary(m: &Mesh, l: i32) -> Vec<[u32; 3]> {
    tris(m)
        .enumerate()
        .filter_map(|(k, t)| match sides(m, k) {
            (a, _) if a == l => Some(t),
            (_, b) if b == l => Some([t[0], t[2], t[1]]),
            _ => None,
        })
        .collect()
}

// ----- the distance checker checks itself -------------------------------------------------

#[test]
fn hausdorff_checker_self_test() {
    hausdorff::self_test();
}

// ----- elephant: polyhedral domain, CGAL's elephant_s0.01 ---------------------------------

#[test]
fn elephant_s0_01_matches_its_input_surface() {
    let t_all = Instant::now();
    let (angle, fsize, fdist, rer, csize) = (25.0, 0.01, 0.002, 3.0, 0.01);
    let path = data("elephant.off");
    let bytes = std::fs::read(&path).unwrap();
    // The input, read independently: its topology and volume.
    let (pos, faces) = ok(read_off(&String::from_utf8(bytes.clone()).unwrap()), "elephant.off");
    let topo_in = ok(check_closed_manifold(&faces), "the input surface");
    assert_eq!(
        (topo_in.vertices, topo_in.faces, topo_in.components),
        (2775, 5558, 1),
        "the input: {topo_in:?}"
    );
    // V - E + F of the file: 2775 - 8337 + 5558 = -4 (genus 3), not a sphere's 2.
    assert_eq!(topo_in.euler, -4);
    let input = triangles_of(&pos, &faces);
    let vol_in: f64 = input
        .iter()
        .map(|p| dot(p[0], cross(p[1], p[2])) / 6.0)
        .sum::<f64>()
        .abs();

    let mesh_in = read_surface(&bytes, None).expect("read_surface");
    let domain = PolyhedralDomain::new(mesh_in, false, "elephant.off").expect("the elephant is a valid surface");
    assert!(!domain.defects.is_blocking(), "{:?}", domain.defects);
    let t0 = Instant::now();
    let (_, mesh) = run(Box::new(domain), criteria(angle, fsize, fdist, rer, csize));
    let t_mesh = t0.elapsed().as_secs_f64();
    ok(check_structure(&mesh), "structure");
    ok(check_criteria(&mesh, &bounds(angle, fsize, rer, csize)), "criteria");
    assert_eq!(mesh.subdomains(), vec![1]);
    let pairs = side_pairs(&mesh);
    assert_eq!(pairs.keys().copied().collect::<Vec<_>>(), vec![(1, 0)], "{pairs:?}");

    // Topology: closed, manifold, the input's Euler characteristic and component count.
    let boundary = tris_with_sides(&mesh, (1, 0));
    let topo = ok(check_closed_manifold(&boundary), "the boundary mesh");
    assert_eq!(
        (topo.euler, topo.components),
        (topo_in.euler, topo_in.components),
        "boundary {topo:?} vs input {topo_in:?}"
    );

    // Volume within 2% of the input's.
    let vol = volumes(&mesh)[&1];
    let vol_err = (vol - vol_in).abs() / vol_in;
    assert!(
        vol_err <= 0.02,
        "volume {vol} vs the input's {vol_in}: {:.2}%",
        100.0 * vol_err
    );

    // Two-sided Hausdorff distance, 50k samples each way plus all vertices.
    let t0 = Instant::now();
    let out = TriangleSet::new(triangles_of(&mesh.positions, &boundary));
    let inp = TriangleSet::new(input);
    let (to_in, to_out) = hausdorff(&out, &inp, 50_000, 7);
    let t_h = t0.elapsed().as_secs_f64();
    let bound = 2.0 * fdist + fsize / 10.0;
    eprintln!(
        "elephant_s0.01: {} vertices, {} boundary triangles, {} tetrahedra; mesh {t_mesh:.2} s, \
         Hausdorff {t_h:.2} s, total {:.2} s\n  Euler {} ({} components), volume {vol:.6} vs \
         {vol_in:.6} ({:+.3}%)\n  Hausdorff: output->input max {:.5} (mean {:.6}) at {:?}; input->output max {:.5} \
         (mean {:.6}) at {:?}; bound {bound}",
        mesh.num_vertices(),
        boundary.len(),
        mesh.num_tetrahedra(),
        t_all.elapsed().as_secs_f64(),
        topo.euler,
        topo.components,
        100.0 * (vol - vol_in) / vol_in,
        to_in.max,
        to_in.mean,
        to_in.at,
        to_out.max,
        to_out.mean,
        to_out.at
    );
    assert!(
        to_in.max <= bound && to_out.max <= bound,
        "Hausdorff distance {} (output->input, at {:?}) / {} (input->output, at {:?}) > {bound}",
        to_in.max,
        to_in.at,
        to_out.max,
        to_out.at
    );
}

/// The mesher's own consistency check on the same mesh.
///
/// Regression: surface facets next to a nearly flat cell (circumcenter 1e12 away) had their
/// surface point computed from the far end of the dual segment, 1e-4 off the facet's axis
/// (the ball then not through the facet's vertices).
#[test]
fn elephant_s0_01_passes_mesher_validate() {
    let bytes = std::fs::read(data("elephant.off")).unwrap();
    let domain = PolyhedralDomain::new(read_surface(&bytes, None).unwrap(), false, "elephant.off").unwrap();
    let (m, _) = run(Box::new(domain), criteria(25.0, 0.01, 0.002, 3.0, 0.01));
    ok(m.validate(), "Mesher::validate");
}

// ----- liver: labeled image, CGAL's liver_s3 ----------------------------------------------

#[test]
fn liver_s3_every_large_label_is_a_subdomain_with_its_voxel_volume() {
    let t_all = Instant::now();
    let (angle, fsize, fdist, rer, csize) = (30.0, 3.0, 1.0, 3.0, 3.0);
    let bytes = std::fs::read(data("liver.inr.gz")).unwrap();
    let img = read_image(&bytes, None).expect("read_image");
    assert_eq!(img.dims, [438, 353, 165]);
    let s = img.spacing;
    assert!(
        (s.x - 0.617188).abs() < 1e-5 && (s.y - 0.617188).abs() < 1e-5 && (s.z - 1.33333).abs() < 1e-4,
        "{s:?}"
    );
    let voxel = s.x * s.y * s.z;
    // Voxel counts, and the label pairs that touch (6-neighbours, counted per voxel face).
    let mut count: BTreeMap<i32, usize> = BTreeMap::new();
    let mut contact: BTreeMap<(i32, i32), usize> = BTreeMap::new();
    let [nx, ny, nz] = img.dims;
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                let l = img.at(i, j, k) as i32;
                *count.entry(l).or_default() += 1;
                for (di, dj, dk) in [(1, 0, 0), (0, 1, 0), (0, 0, 1)] {
                    let (a, b, c) = (i + di, j + dj, k + dk);
                    let o = if a < nx && b < ny && c < nz {
                        img.at(a, b, c) as i32
                    } else {
                        0
                    };
                    if o != l {
                        *contact.entry((l.min(o), l.max(o))).or_default() += 1;
                    }
                }
            }
        }
    }
    // Faces at i = 0 (and j, k = 0) against the outside.
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                if i == 0 || j == 0 || k == 0 {
                    let l = img.at(i, j, k) as i32;
                    if l != 0 {
                        *contact.entry((0, l)).or_default() += 1;
                    }
                }
            }
        }
    }
    let labels: Vec<i32> = count.keys().copied().filter(|&l| l != 0).collect();
    assert_eq!(labels, vec![84, 85, 127, 255], "labels {count:?}");
    assert_eq!(count[&84], 2);
    let large: Vec<i32> = labels.iter().copied().filter(|l| count[l] >= 1000).collect();
    assert_eq!(large, vec![85, 127, 255]);

    let domain = labeled_image_domain(
        Arc::new(img),
        LabelInterpolation::Smooth,
        DEFAULT_RELATIVE_ERROR,
        "liver.inr.gz",
    )
    .expect("labeled_image_domain");
    let t0 = Instant::now();
    let (m, mesh) = run(domain, criteria(angle, fsize, fdist, rer, csize));
    let t_mesh = t0.elapsed().as_secs_f64();
    let t0 = Instant::now();
    ok(m.validate(), "Mesher::validate");
    let t_validate = t0.elapsed().as_secs_f64();
    // Structure includes faces-vs-tetrahedra: every triangle, interfaces included, separates
    // tetrahedra of exactly the two labels it carries, and every such face is a triangle.
    ok(check_structure(&mesh), "structure");
    ok(check_criteria(&mesh, &bounds(angle, fsize, rer, csize)), "criteria");

    let subs = mesh.subdomains();
    let vols = volumes(&mesh);
    let mut report = String::new();
    for &l in &large {
        assert!(
            subs.contains(&l),
            "label {l} ({} voxels) is not a subdomain: {subs:?}",
            count[&l]
        );
        let want = count[&l] as f64 * voxel;
        let err = (vols[&l] - want) / want;
        write!(report, " {l}: {:.0} vs {want:.0} ({:+.2}%);", vols[&l], 100.0 * err).unwrap();
        assert!(
            err.abs() <= 0.05,
            "label {l}: volume {} vs voxel volume {want} ({:+.2}%)",
            vols[&l],
            100.0 * err
        );
    }
    for &l in &subs {
        assert!(labels.contains(&l), "subdomain {l} is not a label of the image");
    }
    // Interfaces carry both labels; every side pair is a pair of labels that touch in the
    // image, and every pair of large labels in contact over at least 1000 voxel faces is
    // an interface of the mesh.
    let pairs = side_pairs(&mesh);
    for &(a, b) in pairs.keys() {
        let key = (a.min(b), a.max(b));
        assert!(
            contact.contains_key(&key),
            "side pair ({a}, {b}) does not touch in the image: {contact:?}"
        );
    }
    for (&(a, b), &n) in &contact {
        let big = |l: i32| l == 0 || large.contains(&l);
        if n >= 1000 && big(a) && big(b) {
            let key = if a == 0 { (b, 0) } else { (a, b) };
            assert!(
                pairs.contains_key(&key),
                "labels {a} and {b} touch over {n} voxel faces but {key:?} is not a side pair: {pairs:?}"
            );
        }
    }
    assert!(
        pairs.keys().any(|&(_, b)| b != 0),
        "no interface between two subdomains: {pairs:?}"
    );
    // Each subdomain's boundary is closed and consistently oriented (a 2-cycle); report
    // whether it is also a manifold.
    let mut topo_report = String::new();
    for &l in &subs {
        let b = subdomain_boundary(&mesh, l);
        match check_closed_manifold(&b) {
            Ok(t) => write!(topo_report, " {l}: Euler {} in {} components;", t.euler, t.components).unwrap(),
            Err(e) => {
                ok(check_closed_oriented(&b), &format!("boundary of subdomain {l}"));
                write!(topo_report, " {l}: closed, not manifold ({e});").unwrap()
            }
        }
    }
    eprintln!(
        "liver_s3: {} vertices, {} triangles, {} tetrahedra, subdomains {subs:?}; mesh {t_mesh:.2} s, validate \
         {t_validate:.2} s, total {:.2} s\n  volumes vs voxel volumes:{report}\n  side pairs {pairs:?}\n  \
         boundaries:{topo_report}\n  voxel contacts {contact:?}",
        mesh.num_vertices(),
        mesh.num_triangles(),
        mesh.num_tetrahedra(),
        t_all.elapsed().as_secs_f64()
    );
}

/// Every directed edge has its opposite (a closed, consistently oriented triangle set),
/// without the manifold requirement of [`check_closed_manifold`].
fn check_closed_oriented(t: &[[u32; 3]]) -> Result<(), String> {
    let mut count: HashMap<(u32, u32), i64> = HashMap::new();
    for f in t {
        for i in 0..3 {
            let (a, b) = (f[i], f[(i + 1) % 3]);
            *count.entry((a, b)).or_default() += 1;
        }
    }
    for (&(a, b), &n) in &count {
        let m = count.get(&(b, a)).copied().unwrap_or(0);
        if n != m {
            return Err(format!(
                "edge ({a}, {b}) is traversed {n} times one way and {m} the other"
            ));
        }
    }
    Ok(())
}

// ----- input defects: library and CLI ------------------------------------------------------

/// The unit cube, 12 triangles.
fn unit_cube() -> Surf {
    Surf::cube([0.0; 3], 1.0)
}

/// What a defect test expects.
struct Expect {
    /// Words the message must contain.
    words: &'static [&'static str],
    /// Check of the defects found by the library.
    defects: fn(&delmesh::domain::polyhedral::SurfaceDefects) -> Result<(), String>,
}

/// The library refuses the surface with the expected defects and a message naming the input;
/// the CLI exits 2 with one line naming the file, the defect and where it is, and the fix.
fn assert_defect(name: &str, s: &Surf, e: Expect, where_: &[String]) {
    let err = match PolyhedralDomain::new(s.triangle_mesh(), false, name) {
        Ok(_) => panic!("{name}: the library accepted a defective surface"),
        Err(err) => err,
    };
    let d = err
        .defects
        .clone()
        .unwrap_or_else(|| panic!("{name}: no defects in the error: {err}"));
    ok((e.defects)(&d), &format!("{name}: defects {d:?}"));
    let msg = err.to_string();
    for w in e.words.iter().chain(&["--accept-defects"]) {
        assert!(msg.contains(w), "{name}: the library's message lacks '{w}': {msg}");
    }
    assert!(
        msg.starts_with(name),
        "{name}: the message does not name the input: {msg}"
    );
    assert!(
        where_.is_empty() || where_.iter().any(|w| msg.contains(w.as_str())),
        "{name}: the message says none of {where_:?}: {msg}"
    );
    assert!(!msg.contains('\n'), "{name}: multi-line message {msg}");
    let path = s.write(&format!("{name}.off"));
    let line = delmesh_error(&["mesh", "--input", &path, "--facet-size", "0.2"]);
    for w in e.words.iter().chain(&["--accept-defects"]) {
        assert!(line.contains(w), "{name}: the CLI's message lacks '{w}': {line}");
    }
    assert!(
        line.contains(&path),
        "{name}: the CLI's message does not name the file: {line}"
    );
    assert!(
        where_.is_empty() || where_.iter().any(|w| line.contains(w.as_str())),
        "{name}: the CLI's message says none of {where_:?}: {line}"
    );
    eprintln!("{name}: {line}");
}

/// `a-b` as the messages write an edge (smaller index first).
fn edge_words(f: [u32; 3]) -> Vec<String> {
    (0..3)
        .map(|k| {
            let (a, b) = (f[k], f[(k + 1) % 3]);
            format!("{}-{}", a.min(b), a.max(b))
        })
        .collect()
}

#[test]
fn cube_with_a_hole_reports_boundary_edges() {
    let mut s = unit_cube();
    let gone = s.t.remove(4);
    assert_defect(
        "cube-with-hole",
        &s,
        Expect {
            words: &["3 boundary edges", "not closed"],
            defects: |d| {
                (d.boundary_edges.len() == 3 && d.nonmanifold_edges.is_empty() && d.self_intersections.is_empty())
                    .then_some(())
                    .ok_or_else(|| "want exactly 3 boundary edges".into())
            },
        },
        &edge_words(gone),
    );
}

#[test]
fn open_surface_reports_boundary_edges() {
    // A single quad (two triangles): four boundary edges.
    let s = Surf {
        v: vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]],
        t: vec![[0, 1, 2], [0, 2, 3]],
    };
    assert_defect(
        "open-quad",
        &s,
        Expect {
            words: &["4 boundary edges"],
            defects: |d| {
                (d.boundary_edges.len() == 4 && d.nonmanifold_edges.is_empty())
                    .then_some(())
                    .ok_or_else(|| "want exactly 4 boundary edges".into())
            },
        },
        &["0-1".into(), "1-2".into(), "2-3".into(), "0-3".into()],
    );
    // The same quad as an OFF polygon (triangulated by the reader), through the CLI.
    let p = scratch("open-quad-polygon.off");
    std::fs::write(&p, "OFF\n4 1 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n").unwrap();
    let line = delmesh_error(&["mesh", "--input", p.to_str().unwrap()]);
    assert!(line.contains("4 boundary edges"), "{line}");
}

#[test]
fn non_manifold_edge_is_reported() {
    // A cube plus a fin on edge 0-1: three triangles on that edge (the fin's other two
    // edges are boundary edges).
    let mut s = unit_cube();
    s.v.push([0.5, -1.0, -1.0]);
    s.t.push([0, 1, 8]);
    assert_defect(
        "cube-with-fin",
        &s,
        Expect {
            words: &["1 non-manifold edges", "more than two triangles"],
            defects: |d| {
                (d.nonmanifold_edges == vec![[0, 1]])
                    .then_some(())
                    .ok_or_else(|| "want edge 0-1 non-manifold".into())
            },
        },
        &["0-1".into()],
    );
    // Two closed tetrahedra sharing an edge: closed, but four triangles on one edge.
    let tet = |apex: V3| Surf {
        v: vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], apex, [0.3, 0.4, 0.5]],
        t: vec![[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]],
    };
    let a = tet([0.5, 1.0, 0.0]);
    let b = tet([0.5, -1.0, 0.0]);
    // Glue b's edge 0-1 onto a's: b's vertices 0, 1 become a's 0, 1.
    let mut s = a.clone();
    s.v.extend([b.v[2], [0.3, -0.4, -0.5]]);
    for f in &b.t {
        s.t.push(f.map(|x| match x {
            0 | 1 => x,
            2 => 4,
            _ => 5,
        }));
    }
    // b's apex and fourth vertex were moved; orient b outward.
    let bvol: f64 = s.t[4..]
        .iter()
        .map(|f| {
            let p = f.map(|i| s.v[i as usize]);
            dot(p[0], cross(p[1], p[2])) / 6.0
        })
        .sum();
    if bvol < 0.0 {
        for f in &mut s.t[4..] {
            f.swap(1, 2);
        }
    }
    assert_defect(
        "two-tets-on-an-edge",
        &s,
        Expect {
            words: &["non-manifold"],
            defects: |d| {
                (d.nonmanifold_edges == vec![[0, 1]] && d.boundary_edges.is_empty())
                    .then_some(())
                    .ok_or_else(|| "want edge 0-1 non-manifold, no boundary".into())
            },
        },
        &["0-1".into()],
    );
}

#[test]
fn self_intersecting_cubes_are_reported() {
    let s = Surf::cube([0.0; 3], 1.0).union(&Surf::cube([0.5, 0.3, 0.2], 1.0));
    assert_defect(
        "crossing-cubes",
        &s,
        Expect {
            words: &["self-intersecting"],
            defects: |d| {
                (!d.self_intersections.is_empty() && d.boundary_edges.is_empty() && d.nonmanifold_edges.is_empty())
                    .then_some(())
                    .ok_or_else(|| "want self-intersections only".into())
            },
        },
        &[],
    );
    // Two disjoint cubes are fine (two components, no crossing).
    let s = Surf::cube([0.0; 3], 1.0).union(&Surf::cube([2.0, 0.0, 0.0], 1.0));
    let d = PolyhedralDomain::new(s.triangle_mesh(), false, "two cubes").expect("two disjoint cubes");
    assert!(!d.defects.is_blocking());
}

#[test]
fn empty_and_truncated_files_are_read_errors() {
    // Empty file.
    let e = read_surface(&[], None).expect_err("an empty file");
    assert!(e.to_string().contains("empty"), "{e}");
    let p = scratch("empty.off");
    std::fs::write(&p, b"").unwrap();
    let path = p.to_str().unwrap();
    let line = delmesh_error(&["mesh", "--input", path]);
    assert!(line.contains(path) && line.contains("empty"), "{line}");
    // Truncated binary STL: 12 triangles declared, 7 and a part present. The error names
    // the byte where the first incomplete triangle starts: 84 + 50 * 7 = 434.
    let full = unit_cube().binary_stl();
    assert_eq!(full.len(), 84 + 50 * 12);
    let cut = &full[..84 + 50 * 7 + 20];
    let fmt = detect_surface_format(cut, Some("cube.stl"));
    let e = read_surface(cut, fmt).expect_err("a truncated STL");
    assert_eq!(e.offset, Some(434), "{e}");
    assert!(
        e.to_string().contains("byte 434") && e.to_string().contains("truncated"),
        "{e}"
    );
    let p = scratch("truncated.stl");
    std::fs::write(&p, cut).unwrap();
    let path = p.to_str().unwrap();
    let line = delmesh_error(&["mesh", "--input", path]);
    assert!(
        line.contains(path) && line.contains("byte 434") && line.contains("truncated"),
        "{line}"
    );
    // The untruncated file meshes (sanity of the generated STL).
    let p = scratch("full.stl");
    std::fs::write(&p, &full).unwrap();
    let mut args = vec!["mesh", "--input", p.to_str().unwrap(), "--stats"];
    let flags = cube_criteria().1;
    args.extend(flags.iter().map(String::as_str));
    let j = delmesh_ok(&args);
    assert_eq!(j.n("subdomains"), 1.0);
}

/// Cube criteria: no sharp-feature protection yet, so edges and corners are rounded off by
/// up to about facet_distance; the volume is within 2%.
fn cube_criteria() -> (Criteria, Vec<String>) {
    let c = (30.0, 0.1, 0.005, 3.0, 0.1);
    (
        criteria(c.0, c.1, c.2, c.3, c.4),
        criteria_flags(c.0, c.1, c.2, c.3, c.4),
    )
}

/// A unit cube mesh from a surface: checked structure, closed sphere-like boundary, volume
/// within 2% of 1. Returns the volume.
fn assert_unit_cube_mesh(mesh: &Mesh, what: &str) -> f64 {
    ok(check_structure(mesh), what);
    let b = tris_with_sides(mesh, (1, 0));
    let topo = ok(check_closed_manifold(&b), what);
    assert_eq!((topo.euler, topo.components), (2, 1), "{what}: {topo:?}");
    let v = volumes(mesh)[&1];
    assert!((v - 1.0).abs() <= 0.02, "{what}: volume {v}, want 1");
    v
}

/// A closed unit cube where edges 0-1 and 4-6 carry a midpoint: the two triangles on each
/// edge use the midpoint, and a zero-area triangle (a, b, m) closes the surface. Its
/// triangles 12 and 15 are degenerate.
fn cube_with_degenerate_triangles() -> Surf {
    let mut s = unit_cube();
    for (a, b) in [(0u32, 1u32), (4, 6)] {
        let m = s.v.len() as u32;
        s.v.push(scale(add(s.v[a as usize], s.v[b as usize]), 0.5));
        // The triangle traversing a -> b is split into a -> m -> b; the one traversing
        // b -> a keeps its edge, closed by the degenerate (a, b, m) traversing a -> b,
        // b -> m, m -> a.
        let k =
            s.t.iter()
                .position(|f| (0..3).any(|i| f[i] == a && f[(i + 1) % 3] == b))
                .unwrap();
        let f = s.t.remove(k);
        let i = (0..3).find(|&i| f[i] == a).unwrap();
        let c = f[(i + 2) % 3];
        s.t.extend([[a, m, c], [m, b, c], [a, b, m]]);
    }
    s
}

#[test]
fn degenerate_triangles_need_accept_defects() {
    let s = cube_with_degenerate_triangles();
    assert!((s.volume() - 1.0).abs() < 1e-15);
    assert_defect(
        "cube-with-degenerate-triangles",
        &s,
        Expect {
            words: &["2 degenerate triangles"],
            defects: |d| {
                // Spurious self-intersections are also reported (see
                // `degenerate_triangles_are_not_self_intersections`): not checked here.
                (d.degenerate_triangles == vec![12, 15]
                    && d.boundary_edges.is_empty()
                    && d.nonmanifold_edges.is_empty())
                .then_some(())
                .ok_or_else(|| "want exactly the degenerate triangles 12 and 15".into())
            },
        },
        &["[12, 15]".to_string()],
    );
    // With accept_defects: a valid mesh of the cube, library and CLI.
    let (c, flags) = cube_criteria();
    let d = PolyhedralDomain::new(s.triangle_mesh(), true, "cube").expect("accepted");
    assert_eq!(d.defects.degenerate_triangles.len(), 2);
    let (m, mesh) = run(Box::new(d), c);
    ok(m.validate(), "validate");
    let v = assert_unit_cube_mesh(&mesh, "library, degenerate triangles accepted");
    let path = s.write("cube-degenerate-accept.off");
    let out = scratch("cube-degenerate-accept.mesh");
    let out = out.to_str().unwrap();
    let mut args: Vec<&str> = vec!["mesh", "--input", &path, "--accept-defects", "--out", out];
    args.extend(flags.iter().map(String::as_str));
    let o = delmesh(&args);
    assert!(o.status.success(), "exit {:?}: {}", o.status.code(), text(&o.stderr));
    assert!(
        text(&o.stderr).contains("--accept-defects"),
        "no warning: {}",
        text(&o.stderr)
    );
    let cli = mesh_from_medit(out);
    let vc = assert_unit_cube_mesh(&cli, "CLI, --accept-defects");
    assert_eq!(cli.num_tetrahedra(), mesh.num_tetrahedra(), "CLI and library differ");
    eprintln!("cube with degenerate triangles, accepted: volume {v:.5} (library), {vc:.5} (CLI)");
}

#[test]
fn inconsistent_and_inside_out_cubes_mesh_correctly() {
    let (c, flags) = cube_criteria();
    let reference = {
        let (_, mesh) = run(
            Box::new(PolyhedralDomain::new(unit_cube().triangle_mesh(), false, "cube").unwrap()),
            c.clone(),
        );
        assert_unit_cube_mesh(&mesh, "the consistent cube")
    };
    // Some triangles flipped, then all.
    let mut some = unit_cube();
    for k in [1, 4, 5, 10] {
        some.t[k].swap(1, 2);
    }
    let mut all = unit_cube();
    for f in &mut all.t {
        f.swap(1, 2);
    }
    assert!(all.volume() < 0.0);
    for (name, s) in [("inconsistent", &some), ("inside-out", &all)] {
        let d = PolyhedralDomain::new(s.triangle_mesh(), false, name).unwrap_or_else(|e| panic!("{name}: {e}"));
        if name == "inside-out" {
            assert_eq!(d.defects.inverted_components, 1, "{name}: {:?}", d.defects);
        } else {
            assert!(d.defects.reoriented > 0, "{name}: {:?}", d.defects);
        }
        let (m, mesh) = run(Box::new(d), c.clone());
        ok(m.validate(), name);
        let v = assert_unit_cube_mesh(&mesh, name);
        assert!(
            (v - reference).abs() <= 1e-3,
            "{name}: volume {v} vs {reference} for the consistent cube"
        );
        // The CLI.
        let path = s.write(&format!("cube-{name}.off"));
        let out = scratch(&format!("cube-{name}.mesh"));
        let out = out.to_str().unwrap();
        let mut args: Vec<&str> = vec!["mesh", "--input", &path, "--out", out];
        args.extend(flags.iter().map(String::as_str));
        let o = delmesh(&args);
        assert!(
            o.status.success(),
            "{name}: exit {:?}: {}",
            o.status.code(),
            text(&o.stderr)
        );
        assert_unit_cube_mesh(&mesh_from_medit(out), &format!("CLI {name}"));
    }
}

// ----- polyhedral complex ---------------------------------------------------------------

#[test]
fn nested_icospheres_make_a_two_subdomain_complex() {
    let (angle, fsize, fdist, rer, csize) = (30.0, 0.1, 0.003, 3.0, 0.1);
    let outer = Surf::icosphere([0.1, -0.2, 0.3], 1.0, 3);
    // The inner one is turned, so that no vertex of one is on a ray of the other.
    let mut inner = Surf::icosphere([0.0; 3], 0.5, 3);
    for p in &mut inner.v {
        let (c, s) = (0.3f64.cos(), 0.3f64.sin());
        *p = add([0.1, -0.2, 0.3], [c * p[0] - s * p[1], s * p[0] + c * p[1], p[2]]);
    }
    let (vo, vi) = (outer.volume(), inner.volume());
    let want = [(1, vo - vi), (2, vi)];

    // The library.
    let t0 = Instant::now();
    let surfaces = vec![
        Surface {
            mesh: outer.triangle_mesh(),
            inside: 1,
            outside: 0,
        },
        Surface {
            mesh: inner.triangle_mesh(),
            inside: 2,
            outside: 1,
        },
    ];
    let d = PolyhedralDomain::complex(surfaces, false, "nested").expect("complex");
    let (m, mesh) = run(Box::new(d), criteria(angle, fsize, fdist, rer, csize));
    ok(m.validate(), "validate");
    ok(check_structure(&mesh), "structure");
    ok(check_criteria(&mesh, &bounds(angle, fsize, rer, csize)), "criteria");
    assert_eq!(mesh.subdomains(), vec![1, 2]);
    let pairs = side_pairs(&mesh);
    assert_eq!(
        pairs.keys().copied().collect::<Vec<_>>(),
        vec![(1, 0), (1, 2)],
        "{pairs:?}"
    );
    let vols = volumes(&mesh);
    let mut report = String::new();
    for (l, v) in want {
        let err = (vols[&l] - v) / v;
        write!(report, " {l}: {:.5} vs {v:.5} ({:+.2}%)", vols[&l], 100.0 * err).unwrap();
        assert!(err.abs() <= 0.01, "subdomain {l}: volume {} vs {v}", vols[&l]);
    }
    // Each surface is closed, a sphere, and close to its input.
    let mut hd = Vec::new();
    for (pair, s) in [((1, 0), &outer), ((1, 2), &inner)] {
        let t = tris_with_sides(&mesh, pair);
        let topo = ok(check_closed_manifold(&t), &format!("surface {pair:?}"));
        assert_eq!((topo.euler, topo.components), (2, 1), "{pair:?}: {topo:?}");
        let (a, b) = hausdorff(
            &TriangleSet::new(triangles_of(&mesh.positions, &t)),
            &TriangleSet::new(s.tris()),
            20_000,
            3,
        );
        let h = a.max.max(b.max);
        assert!(
            h <= 2.0 * fdist + fsize / 10.0,
            "surface {pair:?}: Hausdorff {} / {}",
            a.max,
            b.max
        );
        hd.push(h);
    }
    // Patch ids: one per input surface.
    let mut patch_of: BTreeMap<(i32, i32), std::collections::BTreeSet<i32>> = BTreeMap::new();
    for k in 0..mesh.num_triangles() {
        patch_of
            .entry(sides(&mesh, k))
            .or_default()
            .insert(mesh.triangle_labels[k]);
    }
    assert!(
        patch_of.values().all(|p| p.len() == 1) && patch_of[&(1, 0)] != patch_of[&(1, 2)],
        "{patch_of:?}"
    );
    let t_lib = t0.elapsed().as_secs_f64();

    // The CLI: --input outer.off:1,0 --input inner.off:2,1, same mesh.
    let (po, pi) = (outer.write("outer.off"), inner.write("inner.off"));
    let out = scratch("nested.mesh");
    let out = out.to_str().unwrap();
    let (a1, a2) = (format!("{po}:1,0"), format!("{pi}:2,1"));
    let flags = criteria_flags(angle, fsize, fdist, rer, csize);
    let mut args: Vec<&str> = vec!["mesh", "--input", &a1, "--input", &a2, "--out", out, "--stats"];
    args.extend(flags.iter().map(String::as_str));
    let j = delmesh_ok(&args);
    assert_eq!(j.n("subdomains"), 2.0);
    let cli = mesh_from_medit(out);
    ok(check_structure(&cli), "CLI mesh");
    assert_eq!(
        label_faces(&cli).keys().copied().collect::<Vec<_>>(),
        vec![(1, 0), (1, 2)]
    );
    let cv = volumes(&cli);
    for (l, v) in want {
        assert!(
            ((cv[&l] - v) / v).abs() <= 0.01,
            "CLI subdomain {l}: volume {} vs {v}",
            cv[&l]
        );
    }
    assert_eq!(
        (cli.num_vertices(), cli.num_tetrahedra(), cli.num_triangles()),
        (mesh.num_vertices(), mesh.num_tetrahedra(), mesh.num_triangles()),
        "CLI and library meshes differ"
    );
    // The interface read back is the inner sphere.
    let iface = &label_faces(&cli)[&(1, 2)];
    let topo = ok(check_closed_manifold(iface), "CLI interface");
    assert_eq!(topo.euler, 2);
    // Several surfaces without labels: a usage error.
    let e = delmesh_error(&["mesh", "--input", &po, "--input", &pi]);
    assert!(e.contains("INSIDE,OUTSIDE"), "{e}");
    eprintln!(
        "nested icospheres: {} vertices, {} tetrahedra; volumes{report}; Hausdorff outer {:.5}, inner {:.5}; \
         library {t_lib:.2} s",
        mesh.num_vertices(),
        mesh.num_tetrahedra(),
        hd[0],
        hd[1]
    );
}

// ----- grey-level images ------------------------------------------------------------------

/// A float image of `f(world position)` sampled at voxel centers `origin + (i, j, k) s`.
struct Grey {
    dims: [usize; 3],
    spacing: V3,
    origin: V3,
    values: Vec<f32>,
}

impl Grey {
    fn sample(dims: [usize; 3], spacing: V3, origin: V3, f: impl Fn(V3) -> f64) -> Grey {
        let mut values = Vec::with_capacity(dims[0] * dims[1] * dims[2]);
        for k in 0..dims[2] {
            for j in 0..dims[1] {
                for i in 0..dims[0] {
                    let p = [0, 1, 2].map(|a| origin[a] + [i, j, k][a] as f64 * spacing[a]);
                    values.push(f(p) as f32);
                }
            }
        }
        Grey {
            dims,
            spacing,
            origin,
            values,
        }
    }

    /// NRRD, raw little-endian floats, `space directions` and `space origin`.
    fn nrrd(&self) -> Vec<u8> {
        let [sx, sy, sz] = self.spacing;
        let [ox, oy, oz] = self.origin;
        let mut b = format!(
            "NRRD0004\n# written by tests/domains.rs\ntype: float\ndimension: 3\nspace: left-posterior-superior\n\
             sizes: {} {} {}\nspace directions: ({sx:?},0,0) (0,{sy:?},0) (0,0,{sz:?})\nkinds: domain domain domain\n\
             endian: little\nencoding: raw\nspace origin: ({ox:?},{oy:?},{oz:?})\n\n",
            self.dims[0], self.dims[1], self.dims[2]
        )
        .into_bytes();
        for v in &self.values {
            b.extend(v.to_le_bytes());
        }
        b
    }

    /// Inrimage 4, little-endian floats, `VX VY VZ` and `XO YO ZO`.
    fn inr(&self) -> Vec<u8> {
        let [sx, sy, sz] = self.spacing;
        let [ox, oy, oz] = self.origin;
        let mut h = format!(
            "#INRIMAGE-4#{{\nXDIM={}\nYDIM={}\nZDIM={}\nVDIM=1\nTYPE=float\nPIXSIZE=32 bits\nCPU=decm\n\
             VX={sx:?}\nVY={sy:?}\nVZ={sz:?}\nXO={ox:?}\nYO={oy:?}\nZO={oz:?}\n",
            self.dims[0], self.dims[1], self.dims[2]
        );
        let end = "##}\n";
        while (h.len() + end.len()) % 256 != 0 {
            h.push('\n');
        }
        h.push_str(end);
        let mut b = h.into_bytes();
        for v in &self.values {
            b.extend(v.to_le_bytes());
        }
        b
    }
}

/// Meshes a ball written as a grey-level image through the CLI and checks its volume and
/// bounding box against the analytic ball (center `c`, radius `r`). Returns (volume error,
/// largest bounding-box error).
fn assert_grey_ball(file: &str, iso: f64, inside: &str, c: V3, r: f64, flags: &[String]) -> (f64, f64) {
    let out = scratch(&format!(
        "{}.mesh",
        Path::new(file).file_name().unwrap().to_str().unwrap()
    ));
    let out = out.to_str().unwrap();
    let iso = iso.to_string();
    let mut args: Vec<&str> = vec![
        "mesh", "--image", file, "--iso", &iso, "--inside", inside, "--out", out, "--stats",
    ];
    args.extend(flags.iter().map(String::as_str));
    let j = delmesh_ok(&args);
    assert_eq!(j.n("subdomains"), 1.0, "{file}");
    let mesh = mesh_from_medit(out);
    ok(check_structure(&mesh), file);
    let b = tris_with_sides(&mesh, (1, 0));
    let topo = ok(check_closed_manifold(&b), file);
    assert_eq!((topo.euler, topo.components), (2, 1), "{file}: {topo:?}");
    let v = volumes(&mesh)[&1];
    let exact = 4.0 / 3.0 * PI * r * r * r;
    let verr = (v - exact) / exact;
    assert!(
        verr.abs() <= 0.02,
        "{file} (--inside {inside}): volume {v} vs {exact} ({:+.2}%)",
        100.0 * verr
    );
    // The bounding box is the ball's, in world coordinates (spacing and origin applied).
    let (lo, hi) = bbox(&mesh);
    let mut berr: f64 = 0.0;
    for k in 0..3 {
        berr = berr.max((lo[k] - (c[k] - r)).abs()).max((hi[k] - (c[k] + r)).abs());
    }
    assert!(
        berr <= 0.05 * r,
        "{file}: bounding box {lo:?}..{hi:?}, want the ball's {c:?} +- {r}"
    );
    // The surface is near the sphere.
    let mut worst: f64 = 0.0;
    for f in &b {
        for &i in f {
            worst = worst.max((norm(sub(vertex(&mesh, i), c)) - r).abs());
        }
    }
    assert!(
        worst <= 0.05 * r,
        "{file}: a boundary vertex is {worst} from the sphere"
    );
    (verr, berr)
}

#[test]
fn grey_images_respect_iso_side_spacing_and_origin() {
    // A 22 x 18 x 14 box of anisotropic voxels, offset origin; a ball of radius 6 in it.
    let dims = [48, 36, 30];
    let spacing = [0.5, 0.625, 0.8];
    let origin = [10.0, -5.0, 3.0];
    let extent = [0, 1, 2].map(|k| (dims[k] - 1) as f64 * spacing[k]);
    let c = [0, 1, 2].map(|k| origin[k] + 0.5 * extent[k]);
    let r = 6.0;
    let dist = |p: V3| norm(sub(p, c));
    let flags = criteria_flags(30.0, 1.0, 0.03, 3.0, 1.0);
    // Distance field, inside below r (NRRD); r minus distance, inside above 0 (INR).
    let below = Grey::sample(dims, spacing, origin, dist);
    let above = Grey::sample(dims, spacing, origin, |p| r - dist(p));
    let p1 = scratch("ball-distance.nrrd");
    std::fs::write(&p1, below.nrrd()).unwrap();
    let p2 = scratch("ball-r-minus-distance.inr");
    std::fs::write(&p2, above.inr()).unwrap();
    // The files read back with the spacing and origin written.
    for p in [&p1, &p2] {
        let img = read_image(&std::fs::read(p).unwrap(), None).unwrap();
        assert_eq!(img.dims, dims);
        assert_eq!(img.spacing.to_array(), spacing, "{p:?}");
        assert_eq!(img.origin.to_array(), origin, "{p:?}");
    }
    let t0 = Instant::now();
    let (e1, b1) = assert_grey_ball(p1.to_str().unwrap(), r, "below", c, r, &flags);
    let (e2, b2) = assert_grey_ball(p2.to_str().unwrap(), 0.0, "above", c, r, &flags);
    // The library, same image: same volume as the CLI within rounding.
    let img = read_image(&below.nrrd(), None).unwrap();
    let d = grey_image_domain(Arc::new(img), r, Inside::Below, DEFAULT_RELATIVE_ERROR, "ball").unwrap();
    let (m, mesh) = run(d, criteria(30.0, 1.0, 0.03, 3.0, 1.0));
    ok(m.validate(), "validate");
    ok(check_structure(&mesh), "library grey ball");
    let v = volumes(&mesh)[&1];
    let exact = 4.0 / 3.0 * PI * r * r * r;
    assert!(((v - exact) / exact).abs() <= 0.02, "library: volume {v} vs {exact}");
    // Image flags misused: one-line errors, exit code 2.
    let f1 = p1.to_str().unwrap();
    let e = delmesh_error(&["mesh", "--image", f1, "--inside", "below"]);
    assert!(e.contains("--iso"), "{e}");
    let e = delmesh_error(&["mesh", "--image", f1, "--iso", "6", "--label-interpolation", "nearest"]);
    assert!(e.contains("--label-interpolation"), "{e}");
    let e = delmesh_error(&["mesh", "--image", f1, "--iso", "6", "--inside", "sideways"]);
    assert!(e.contains("sideways"), "{e}");
    let e = delmesh_error(&["mesh", "--implicit", "sphere", "--iso", "6"]);
    assert!(e.contains("--image"), "{e}");
    let e = delmesh_error(&["mesh", "--image", f1, "--iso", "1000", "--inside", "above"]);
    assert!(e.contains(f1) && e.contains("nothing to mesh"), "{e}");
    let missing = scratch("no-such-image.nrrd");
    let e = delmesh_error(&["mesh", "--image", missing.to_str().unwrap()]);
    assert!(e.contains(missing.to_str().unwrap()), "{e}");
    eprintln!(
        "grey balls: NRRD below: volume {:+.3}%, bbox error {b1:.4}; INR above: volume {:+.3}%, bbox error \
         {b2:.4}; library {:+.3}%; {:.2} s",
        100.0 * e1,
        100.0 * e2,
        100.0 * (v - exact) / exact,
        t0.elapsed().as_secs_f64()
    );
}

// ----- weld tolerance and patch ids ------------------------------------------------------

/// A unit cube exported face by face: each face has its own four vertices, those of faces
/// `jittered..` moved by up to `jitter` (a CAD export whose seams do not quite meet), as OBJ
/// with one group per face. Faces 0 and 1 (z = 0 and z = 1) hold all eight corners, so with
/// `jittered = 2` welding gives back the exact cube (the first vertex of a cluster stays).
fn cube_obj_by_faces(jitter: f64, jittered: usize) -> (String, Surf) {
    let cube = unit_cube();
    let mut rng = hausdorff::Rng(9);
    let mut s = Surf::default();
    let mut obj = String::new();
    let quads = [
        [0, 2, 3, 1],
        [4, 5, 7, 6],
        [0, 1, 5, 4],
        [2, 6, 7, 3],
        [0, 4, 6, 2],
        [1, 3, 7, 5],
    ];
    for (k, q) in quads.iter().enumerate() {
        writeln!(obj, "g face{k}").unwrap();
        let base = s.v.len() as u32;
        for &i in q {
            let p = cube.v[i as usize];
            let p = if k >= jittered {
                p.map(|x| x + (rng.f64() - 0.5) * 2.0 * jitter)
            } else {
                p
            };
            writeln!(obj, "v {:?} {:?} {:?}", p[0], p[1], p[2]).unwrap();
            s.v.push(p);
        }
        writeln!(obj, "f {} {} {} {}", base + 1, base + 2, base + 3, base + 4).unwrap();
        s.t.extend([[base, base + 1, base + 2], [base, base + 2, base + 3]]);
    }
    (obj, s)
}

#[test]
fn weld_closes_a_nearly_closed_export_and_patches_follow_groups() {
    let (obj, _) = cube_obj_by_faces(1e-7, 2);
    let p = scratch("cube-by-faces.obj");
    std::fs::write(&p, &obj).unwrap();
    let path = p.to_str().unwrap();
    // Without welding: 6 separate quads, 24 boundary edges.
    let m = read_surface(obj.as_bytes(), None).unwrap();
    assert_eq!((m.vertices.len(), m.triangles.len()), (24, 12));
    let e = PolyhedralDomain::new(m.clone(), false, "cube-by-faces.obj")
        .err()
        .expect("an open surface");
    assert_eq!(e.defects.as_ref().map(|d| d.boundary_edges.len()), Some(24), "{e}");
    let line = delmesh_error(&["mesh", "--input", path]);
    assert!(
        line.contains("24 boundary edges") && line.contains("--accept-defects"),
        "{line}"
    );
    // Welded within 1e-5: a closed cube, 8 vertices.
    let w = delmesh::io::readers::weld(&m, 1e-5);
    let used: std::collections::BTreeSet<u32> = w.triangles.iter().flatten().copied().collect();
    assert_eq!(used.len(), 8);
    let (c, flags) = cube_criteria();
    let d = PolyhedralDomain::new(w, false, "welded").expect("the welded cube is closed");
    let (_, mesh) = run(Box::new(d), c);
    assert_unit_cube_mesh(&mesh, "welded cube");
    // Patch ids: group k (face k) is patch k + 1. Every triangle in the plane of one face,
    // away from that face's border, carries that face's patch.
    let faces: [(usize, f64); 6] = [(2, 0.0), (2, 1.0), (1, 0.0), (1, 1.0), (0, 0.0), (0, 1.0)];
    let mut checked = 0;
    for (k, t) in tris(&mesh).enumerate() {
        let p = t.map(|i| vertex(&mesh, i));
        let c = scale(add(add(p[0], p[1]), p[2]), 1.0 / 3.0);
        for (f, &(axis, at)) in faces.iter().enumerate() {
            let on = p.iter().all(|q| (q[axis] - at).abs() < 1e-6);
            let inner = (0..3).filter(|&a| a != axis).all(|a| c[a] > 0.05 && c[a] < 0.95);
            if on && inner {
                assert_eq!(mesh.triangle_labels[k], f as i32 + 1, "triangle {k} on face {f}");
                checked += 1;
            }
        }
    }
    assert!(
        checked > 500,
        "only {checked} of {} triangles checked",
        mesh.num_triangles()
    );
    // And no triangle is far from its patch's face (those along the rounded edges may carry
    // either neighbouring face's patch).
    for (k, t) in tris(&mesh).enumerate() {
        let p = t.map(|i| vertex(&mesh, i));
        let c = scale(add(add(p[0], p[1]), p[2]), 1.0 / 3.0);
        let (axis, at) = faces[(mesh.triangle_labels[k] - 1) as usize];
        assert!(
            (c[axis] - at).abs() <= 0.1,
            "triangle {k} at {c:?} has patch {}",
            mesh.triangle_labels[k]
        );
    }
    let labels: std::collections::BTreeSet<i32> = mesh.triangle_labels.iter().copied().collect();
    assert_eq!(labels, (1..=6).collect(), "patch ids");
    // The CLI, --weld.
    let out = scratch("cube-welded.mesh");
    let out = out.to_str().unwrap();
    let mut args: Vec<&str> = vec!["mesh", "--input", path, "--weld", "1e-5", "--out", out];
    args.extend(flags.iter().map(String::as_str));
    let o = delmesh(&args);
    assert!(o.status.success(), "exit {:?}: {}", o.status.code(), text(&o.stderr));
    assert_unit_cube_mesh(&mesh_from_medit(out), "CLI --weld");
    let md = read_medit(&std::fs::read_to_string(out).unwrap()).unwrap();
    let refs: std::collections::BTreeSet<i64> = md.triangle_refs.iter().copied().collect();
    assert_eq!(refs, (1..=6).collect(), "patch ids in the .mesh file");
}

// ----- labeled image written by the test ----------------------------------------------------

#[test]
fn labeled_image_nested_balls_with_both_interpolations() {
    // Label 2 in a ball of radius 4, label 1 in the shell out to 7, anisotropic voxels,
    // offset origin, as an 8-bit NRRD (gzip encoding).
    let dims = [30usize, 26, 22];
    let spacing = [0.6, 0.7, 0.8];
    let origin = [-3.0, 2.0, 5.0];
    let c = [0, 1, 2].map(|k| origin[k] + 0.5 * (dims[k] - 1) as f64 * spacing[k] + 0.1);
    let mut vox = Vec::with_capacity(dims.iter().product());
    let mut count = [0usize; 3];
    for k in 0..dims[2] {
        for j in 0..dims[1] {
            for i in 0..dims[0] {
                let p = [
                    origin[0] + i as f64 * spacing[0],
                    origin[1] + j as f64 * spacing[1],
                    origin[2] + k as f64 * spacing[2],
                ];
                let r = norm(sub(p, c));
                let l = if r < 4.0 {
                    2u8
                } else if r < 7.0 {
                    1
                } else {
                    0
                };
                count[l as usize] += 1;
                vox.push(l);
            }
        }
    }
    let voxel: f64 = spacing.iter().product();
    let mut gz = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::default());
    std::io::Write::write_all(&mut gz, &vox).unwrap();
    let mut file = format!(
        "NRRD0005\ntype: uint8\ndimension: 3\nsizes: {} {} {}\nspacings: {:?} {:?} {:?}\nencoding: gzip\n\
         space origin: ({:?},{:?},{:?})\n\n",
        dims[0], dims[1], dims[2], spacing[0], spacing[1], spacing[2], origin[0], origin[1], origin[2]
    )
    .into_bytes();
    file.extend(gz.finish().unwrap());
    let p = scratch("nested-balls.nrrd");
    std::fs::write(&p, &file).unwrap();
    let path = p.to_str().unwrap();
    let flags = criteria_flags(30.0, 1.0, 0.2, 3.0, 1.0);
    let mut report = String::new();
    for interp in ["nearest", "smooth"] {
        let out = scratch(&format!("nested-balls-{interp}.mesh"));
        let out = out.to_str().unwrap();
        let mut args: Vec<&str> = vec![
            "mesh",
            "--image",
            path,
            "--label-interpolation",
            interp,
            "--out",
            out,
            "--stats",
        ];
        args.extend(flags.iter().map(String::as_str));
        let j = delmesh_ok(&args);
        assert_eq!(j.n("subdomains"), 2.0, "{interp}");
        let mesh = mesh_from_medit(out);
        ok(check_structure(&mesh), interp);
        let faces = label_faces(&mesh);
        assert_eq!(
            faces.keys().copied().collect::<Vec<_>>(),
            vec![(1, 0), (1, 2)],
            "{interp}"
        );
        for (pair, want_r) in [((1, 0), 7.0), ((1, 2), 4.0)] {
            let topo = ok(check_closed_manifold(&faces[&pair]), &format!("{interp} {pair:?}"));
            assert_eq!((topo.euler, topo.components), (2, 1), "{interp} {pair:?}");
            // Within a voxel diagonal of the sphere.
            for f in &faces[&pair] {
                for &i in f {
                    let r = norm(sub(vertex(&mesh, i), c));
                    assert!(
                        (r - want_r).abs() < 1.2,
                        "{interp}: vertex {i} of {pair:?} at radius {r}"
                    );
                }
            }
        }
        let v = volumes(&mesh);
        for l in [1, 2] {
            let want = count[l] as f64 * voxel;
            let err = (v[&(l as i32)] - want) / want;
            write!(report, " {interp} {l}: {:+.2}%", 100.0 * err).unwrap();
            assert!(
                err.abs() <= 0.05,
                "{interp}: label {l} volume {} vs voxel volume {want}",
                v[&(l as i32)]
            );
        }
    }
    eprintln!("labeled nested balls, volume vs voxel volume:{report}");
}

/// Valid closed surfaces with coplanar neighbours are not reported as self-intersecting:
/// CGAL's `fandisk.off` (a CAD model; a false positive fixed in c84870f, with a regression
/// test of `check_and_orient` in tests/mesh_regressions.rs) and a cube whose faces are 4 x 4
/// grids (many edges lying in the planes of triangles that do not touch them).
#[test]
fn self_intersection_check_has_no_false_positives() {
    // fandisk.off from CGAL's data.
    let bytes = std::fs::read(data("fandisk.off")).unwrap();
    let d = PolyhedralDomain::new(read_surface(&bytes, None).unwrap(), false, "fandisk.off");
    assert!(d.is_ok(), "{}", d.err().unwrap());
    // Through the CLI too (exit 0).
    let j = delmesh_ok(&[
        "mesh",
        "--input",
        data("fandisk.off").to_str().unwrap(),
        "--facet-size",
        "0.05",
        "--stats",
    ]);
    assert_eq!(j.n("subdomains"), 1.0);
    // A unit cube whose faces are 4 x 4 grids of quads (2 triangles each).
    let n = 4;
    let mut s = Surf::default();
    let mut id: HashMap<[i64; 3], u32> = HashMap::new();
    let mut vid = |s: &mut Surf, g: [i64; 3]| {
        *id.entry(g).or_insert_with(|| {
            s.v.push(g.map(|x| x as f64 / n as f64));
            (s.v.len() - 1) as u32
        })
    };
    for axis in 0..3 {
        for side in [0, n] {
            let (u, w) = ((axis + 1) % 3, (axis + 2) % 3);
            for i in 0..n {
                for j in 0..n {
                    let g = |di: i64, dj: i64| {
                        let mut g = [0i64; 3];
                        g[axis] = side;
                        g[u] = i + di;
                        g[w] = j + dj;
                        g
                    };
                    let q = [g(0, 0), g(1, 0), g(1, 1), g(0, 1)].map(|x| vid(&mut s, x));
                    // Outward: (u, w, axis) is right-handed, so counter-clockwise in (u, w)
                    // points along +axis; reverse on the low side.
                    if side == n {
                        s.t.extend([[q[0], q[1], q[2]], [q[0], q[2], q[3]]]);
                    } else {
                        s.t.extend([[q[0], q[2], q[1]], [q[0], q[3], q[2]]]);
                    }
                }
            }
        }
    }
    assert!((s.volume() - 1.0).abs() < 1e-12, "grid cube volume {}", s.volume());
    let topo = check_closed_manifold(&s.t).unwrap();
    assert_eq!(topo.euler, 2);
    let d = PolyhedralDomain::new(s.triangle_mesh(), false, "grid cube");
    assert!(d.is_ok(), "{}", d.err().unwrap());
}

// ----- regressions of bugs these tests found ---------------------------------------------

/// Meshing an axis-aligned unit cube with facet_size 0.2 and facet_angle 30 terminates.
///
/// Regression (found by the cube tests): it did not. `delmesh mesh --input cube.off
/// --facet-size 0.2 --facet-angle 30 --surface-only` (cube `[0, 1]^3`, 12 triangles) passes
/// 30,000 vertices, those of the first 8,000 all but about 100 on the faces x = 1 and y = 1
/// (with `--facet-distance 0.03` and tetrahedra: 100,000 vertices after 14 s); the same cube
/// shifted by (0.123, -0.314, 0.272) or rotated ends with about 120 vertices. Cause: the
/// initial points (triangle centroids) were cospherical, several cells shared one
/// circumcenter, and a surface point was found twice a rounding unit apart; the 1e-16 edge
/// was then refined around forever.
#[test]
fn axis_aligned_cube_refinement_terminates() {
    let c = Criteria {
        facet_angle: Some(30.0),
        facet_size: Some(SizingField::Constant(0.2)),
        ..Default::default()
    };
    let d = PolyhedralDomain::new(unit_cube().triangle_mesh(), false, "cube").unwrap();
    let mut m = Mesher::new(
        Box::new(d),
        c,
        MeshOptions {
            surface_only: true,
            max_vertices: Some(5000),
            ..Default::default()
        },
    )
    .unwrap();
    let r = m.run();
    assert!(r.is_ok(), "{r:?}");
}

/// A coarse mesh of a cube is not empty.
///
/// Regression (found by the STL round trip): with facet_size 0.3 or more (unit cube) the
/// mesher ends in `Phase::Done` with no vertex, no triangle and no tetrahedron, and the CLI
/// exits 0 (`{"vertices":0,...,"subdomains":0,...,"complete":true}`); the shifted cube too,
/// a rotated one at facet_size 1. The polyhedral domain's initial points (triangle
/// centroids thinned to 2.5 x facet_size, at least 4) give a first triangulation none of
/// whose dual edges crosses the surface (they were coplanar). Now the initial points span
/// 3D, and a first triangulation without any surface facet is `MeshError::NoSurface`.
#[test]
fn coarse_cube_mesh_is_not_empty() {
    let d = PolyhedralDomain::new(unit_cube().triangle_mesh(), false, "cube").unwrap();
    let (_, mesh) = run(Box::new(d), criteria(30.0, 0.3, 0.03, 3.0, 0.3));
    assert!(mesh.num_tetrahedra() > 0, "empty mesh of a unit cube at facet_size 0.3");
}

/// A grey-level image with "inside below" the iso-value is not inside at the image border.
///
/// Regression (found by this test): values outside the image were taken as 0 in the trilinear
/// interpolation, so within half a voxel of the image's border the interpolated value falls
/// towards 0, below any positive iso-value: with `--inside below` a thin band along the
/// border was inside, far from the object (here 12 from the ball's center, radius 6), although
/// the domain's documentation says outside the image is "not inside". The border voxels are
/// now repeated over that half voxel.
#[test]

fn grey_image_border_is_outside_with_inside_below() {
    let dims = [48, 36, 30];
    let spacing = [0.5, 0.625, 0.8];
    let origin = [10.0, -5.0, 3.0];
    let c = [0, 1, 2].map(|k| origin[k] + 0.5 * (dims[k] - 1) as f64 * spacing[k]);
    let img = Grey::sample(dims, spacing, origin, |p| norm(sub(p, c)));
    let img = read_image(&img.nrrd(), None).unwrap();
    let d = grey_image_domain(Arc::new(img), 6.0, Inside::Below, DEFAULT_RELATIVE_ERROR, "ball").unwrap();
    // 0.499 voxel beyond the last voxel center along x, at the center's y and z: the field
    // is about 12 there (> 6: outside).
    let p = DVec3::new(origin[0] + (dims[0] as f64 - 1.0 + 0.499) * spacing[0], c[1], c[2]);
    assert_eq!(d.label(DVec3::from_array(c)).unwrap(), 1, "the ball's center");
    assert_eq!(
        d.label(p).unwrap(),
        0,
        "a point 12 from the center, at the image border, is inside"
    );
}

/// Meshing a cube whose corners are off by up to 1e-7 (so each face is two triangles with a
/// crease of about 1e-7 along its diagonal) terminates.
///
/// Regression (found by the weld test): it did not. The cube of
/// `cube_obj_by_faces(1e-7, 0)` welded at 1e-5, with the cube criteria (facet angle 30, size
/// 0.1, distance 0.005; `--surface-only` too) passes 200,000 vertices in 3.5 s; 15,700 of the
/// first 20,000 are within 5e-4 of one point, (0, 0.75, 0.75), on the diagonal of the face
/// x = 0 (the crease): the same refinement point is found again and again. The test process
/// reached 8.6 GB before it was stopped; here the vertex budget bounds it.
#[test]
fn nearly_flat_crease_refinement_terminates() {
    let (obj, _) = cube_obj_by_faces(1e-7, 0);
    let w = delmesh::io::readers::weld(&read_surface(obj.as_bytes(), None).unwrap(), 1e-5);
    let d = PolyhedralDomain::new(w, false, "jittered cube").unwrap();
    let o = MeshOptions {
        surface_only: true,
        max_vertices: Some(20_000),
        ..Default::default()
    };
    let mut m = Mesher::new(Box::new(d), cube_criteria().0, o).unwrap();
    let r = m.run();
    assert!(r.is_ok(), "{r:?}");
}

/// A degenerate triangle is reported as degenerate, not as crossing triangles it does not
/// touch.
///
/// Regression (found by this test, after c84870f fixed the coplanar-edge case): in
/// `cube_with_degenerate_triangles()`, the zero-area triangle 15, (0,0,1)-(0,1,1)-(0,0.5,1),
/// is reported as self-intersecting triangles 6, (0,1,0)-(1,1,1)-(1,1,0), and 10,
/// (0,0,0)-(0.5,0,0)-(1,0,1), which it does not touch (each meets its line at a point
/// outside the other triangle). The message then said "2 pairs of self-intersecting
/// triangles" besides the degenerate triangles. Degenerate triangles are now left out of the
/// self-intersection test.
#[test]

fn degenerate_triangles_are_not_self_intersections() {
    let mut m = cube_with_degenerate_triangles().triangle_mesh();
    let d = delmesh::domain::polyhedral::check_and_orient(&mut m);
    assert_eq!(d.degenerate_triangles, vec![12, 15]);
    assert!(d.self_intersections.is_empty(), "{:?}", d.self_intersections);
}
