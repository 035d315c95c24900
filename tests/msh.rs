//! Gmsh MSH 4.1 files (ASCII and binary) read back by gmsh itself (its Python module) and by
//! meshio: nodes bit for bit, every element with its nodes, physical groups = subdomain
//! labels, patch ids and polyline ids, entities consistent with them. Both are installed by
//! scripts/setup.sh (pip packages `gmsh` and `meshio`).
#![cfg(not(target_arch = "wasm32"))]

#[path = "common/support.rs"]
mod support;

use delmesh::io::msh::{write_msh, write_msh_with_edges};
use delmesh::mesh::Mesh;
use delmesh::refine::{MeshOptions, Mesher};
use std::collections::BTreeMap;
use std::path::Path;
use std::process::Command;
use support::{criteria, scratch, written};

/// gmsh's view of a file, one fact per line:
/// `node TAG X Y Z`, `group DIM TAG NAME`, `element DIM GROUP TYPE TAG NODE...` (once per
/// physical group the element is in), `entity DIM TAG`, `boundary TAG SIGNED_TAG...` (a
/// volume's oriented boundary surfaces).
const GMSH_DUMP: &str = r#"
import sys
import gmsh
gmsh.initialize(["-noenv"], readConfigFiles=False)
gmsh.option.setNumber("General.Terminal", 0)
gmsh.open(sys.argv[1])
out = []
tags, coords, _ = gmsh.model.mesh.getNodes()
for i, t in enumerate(tags):
    out.append("node %d %r %r %r" % (t, float(coords[3 * i]), float(coords[3 * i + 1]), float(coords[3 * i + 2])))
for d, t in gmsh.model.getEntities():
    out.append("entity %d %d" % (d, t))
    if d == 3:
        b = gmsh.model.getBoundary([(d, t)], combined=False, oriented=True, recursive=False)
        out.append("boundary %d %s" % (t, " ".join(str(s) for _, s in b)))
for d, g in gmsh.model.getPhysicalGroups():
    out.append("group %d %d %s" % (d, g, gmsh.model.getPhysicalName(d, g)))
    for e in gmsh.model.getEntitiesForPhysicalGroup(d, g):
        types, etags, enodes = gmsh.model.mesh.getElements(d, e)
        for ty, et, en in zip(types, etags, enodes):
            k = len(en) // len(et)
            for j, x in enumerate(et):
                out.append("element %d %d %d %d %s" % (d, g, ty, x, " ".join(str(v) for v in en[k * j:k * j + k])))
gmsh.finalize()
print("\n".join(out))
"#;

/// meshio's view: `points N`, `cells TYPE COUNT`, `physical TYPE VALUE COUNT`, `field NAME
/// TAG DIM`.
const MESHIO_DUMP: &str = r#"
import sys
import meshio
m = meshio.read(sys.argv[1])
print("points %d" % len(m.points))
counts, phys = {}, {}
for cb, p in zip(m.cells, m.cell_data["gmsh:physical"]):
    counts[cb.type] = counts.get(cb.type, 0) + len(cb.data)
    for x in p.tolist():
        phys[(cb.type, x)] = phys.get((cb.type, x), 0) + 1
for t, n in sorted(counts.items()):
    print("cells %s %d" % (t, n))
for (t, x), n in sorted(phys.items()):
    print("physical %s %d %d" % (t, x, n))
for name, (tag, dim) in sorted(m.field_data.items()):
    print("field %s %d %d" % (name, tag, dim))
"#;

fn python(script: &str, path: &Path, what: &str) -> String {
    let out = Command::new("python3")
        .arg("-c")
        .arg(script)
        .arg(path)
        .output()
        .expect("python3 must be installed (scripts/setup.sh installs it with gmsh and meshio)");
    assert!(
        out.status.success(),
        "{what} could not read {}: {}",
        path.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

/// (dimension, physical tag) -> element tag -> (type, nodes)
type Elements = BTreeMap<(i32, i32), BTreeMap<usize, (i32, Vec<usize>)>>;

/// What gmsh read.
#[derive(Default, Debug)]
struct GmshView {
    nodes: BTreeMap<usize, [f64; 3]>,
    /// (dimension, physical tag) -> name
    groups: BTreeMap<(i32, i32), String>,
    elements: Elements,
    entities: Vec<(i32, i32)>,
    boundaries: BTreeMap<i32, Vec<i32>>,
}

fn gmsh_view(path: &Path) -> GmshView {
    let mut v = GmshView::default();
    for line in python(GMSH_DUMP, path, "gmsh").lines() {
        let w: Vec<&str> = line.split_whitespace().collect();
        let int = |i: usize| w[i].parse::<i64>().unwrap_or_else(|_| panic!("bad number in '{line}'"));
        match w[0] {
            "node" => {
                let f = |i: usize| w[i].parse::<f64>().unwrap();
                assert!(v.nodes.insert(int(1) as usize, [f(2), f(3), f(4)]).is_none(), "node {} twice", w[1]);
            }
            "group" => {
                v.groups.insert((int(1) as i32, int(2) as i32), w.get(3).unwrap_or(&"").to_string());
            }
            "element" => {
                let nodes = (5..w.len()).map(|i| int(i) as usize).collect();
                let g = v.elements.entry((int(1) as i32, int(2) as i32)).or_default();
                assert!(g.insert(int(4) as usize, (int(3) as i32, nodes)).is_none(), "element {} twice in a group", w[4]);
            }
            "entity" => v.entities.push((int(1) as i32, int(2) as i32)),
            "boundary" => {
                v.boundaries.insert(int(1) as i32, (2..w.len()).map(|i| int(i) as i32).collect());
            }
            _ => panic!("unexpected line '{line}'"),
        }
    }
    v
}

/// Checks gmsh's view against the mesh: every node bit for bit, every element in the group
/// of its label with its nodes, the groups' names, one entity per volume label and per
/// (patch, sides).
fn check_with_gmsh(path: &Path, m: &Mesh, edges: &[u32], edge_labels: &[i32], physical: impl Fn(i32, i32) -> i32) {
    let g = gmsh_view(path);
    assert_eq!(g.nodes.len(), m.num_vertices(), "node count");
    for (i, p) in m.positions.chunks_exact(3).enumerate() {
        let q = g.nodes.get(&(i + 1)).unwrap_or_else(|| panic!("node {} missing", i + 1));
        assert!(q.iter().zip(p).all(|(a, b)| a.to_bits() == b.to_bits()), "node {}: {q:?} vs {p:?}", i + 1);
    }
    let (nt, nf) = (m.num_tetrahedra(), m.num_triangles());
    // Expected: (dim, physical) -> tag -> (type, nodes), from the mesh's arrays.
    let mut want: Elements = BTreeMap::new();
    let mut add = |dim: i32, label: i32, tag: usize, ty: i32, nodes: &[u32]| {
        let nodes = nodes.iter().map(|&v| v as usize + 1).collect();
        want.entry((dim, physical(dim, label))).or_default().insert(tag, (ty, nodes));
    };
    for k in 0..nt {
        add(3, m.tetrahedron_labels[k], k + 1, 4, &m.tetrahedra[4 * k..4 * k + 4]);
    }
    for k in 0..nf {
        add(2, m.triangle_labels[k], nt + k + 1, 2, &m.triangles[3 * k..3 * k + 3]);
    }
    for k in 0..edge_labels.len() {
        add(1, edge_labels[k], nt + nf + k + 1, 1, &edges[2 * k..2 * k + 2]);
    }
    assert_eq!(
        g.elements.keys().collect::<Vec<_>>(),
        want.keys().collect::<Vec<_>>(),
        "physical groups (dimension, tag)"
    );
    for (key, els) in &want {
        let got = &g.elements[key];
        assert_eq!(got.len(), els.len(), "group {key:?}: element count");
        assert!(got == els, "group {key:?}: elements differ");
    }
    for (&(dim, tag), name) in &g.groups {
        let what = ["", "polyline", "patch", "subdomain"][dim as usize];
        assert!(name.starts_with(&format!("{what}_")), "group ({dim}, {tag}) is named '{name}'");
    }
    // Entities: volumes = distinct labels, surfaces = distinct (patch, sides), curves =
    // distinct polyline ids.
    let count = |d: i32| g.entities.iter().filter(|e| e.0 == d).count();
    let distinct = |v: Vec<(i32, i32, i32)>| v.into_iter().collect::<std::collections::BTreeSet<_>>().len();
    assert_eq!(count(3), distinct(m.tetrahedron_labels.iter().map(|&l| (l, 0, 0)).collect()), "volumes");
    let surf: Vec<(i32, i32, i32)> = (0..nf)
        .map(|k| (m.triangle_labels[k], m.triangle_subdomains[2 * k], m.triangle_subdomains[2 * k + 1]))
        .collect();
    assert_eq!(count(2), distinct(surf), "surfaces");
    assert_eq!(count(1), distinct(edge_labels.iter().map(|&l| (l, 0, 0)).collect()), "curves");
    assert_eq!(count(0), 0, "points");
}

/// Two nested spheres: subdomains 1 (inner ball) and 2 (shell), patches 1 (the interface)
/// and 2 (the outer sphere).
fn nested() -> Mesh {
    let d = delmesh::domain::implicit::builtin("nested_spheres", None).unwrap();
    let mut m = Mesher::new(d, criteria(30.0, 0.15, 0.03, 2.0, 0.15), MeshOptions::default()).unwrap();
    m.run().unwrap();
    m.mesh()
}

fn label_counts(v: &[i32]) -> BTreeMap<i32, usize> {
    let mut h = BTreeMap::new();
    for &x in v {
        *h.entry(x).or_insert(0) += 1;
    }
    h
}

#[test]
fn two_subdomain_msh_opens_in_gmsh_ascii_and_binary() {
    let m = nested();
    assert_eq!(label_counts(&m.tetrahedron_labels).keys().copied().collect::<Vec<_>>(), vec![1, 2]);
    assert_eq!(label_counts(&m.triangle_labels).keys().copied().collect::<Vec<_>>(), vec![1, 2]);
    for binary in [false, true] {
        let path = scratch(if binary { "nested-bin.msh" } else { "nested.msh" });
        std::fs::write(&path, written(|w| write_msh(w, &m, binary))).unwrap();
        check_with_gmsh(&path, &m, &[], &[], |_, l| l);
        let g = gmsh_view(&path);
        // The shell's boundary is the outer sphere (its normals point out of the shell) and
        // the interface (normals out of the inner ball, into the shell): surface tags are
        // 1 = (patch 1, sides 1|2), 2 = (patch 2, sides 2|0).
        assert_eq!(g.boundaries[&1], vec![1], "inner ball's boundary");
        assert_eq!(g.boundaries[&2], vec![-1, 2], "shell's boundary");
        assert_eq!(g.groups[&(3, 1)], "subdomain_1");
        assert_eq!(g.groups[&(2, 2)], "patch_2");
    }
}

#[test]
fn msh_reads_back_with_meshio_ascii_and_binary() {
    let m = nested();
    for binary in [false, true] {
        let path = scratch(if binary { "nested-meshio-bin.msh" } else { "nested-meshio.msh" });
        std::fs::write(&path, written(|w| write_msh(w, &m, binary))).unwrap();
        let out = python(MESHIO_DUMP, &path, "meshio");
        let mut want = vec![
            format!("points {}", m.num_vertices()),
            format!("cells tetra {}", m.num_tetrahedra()),
            format!("cells triangle {}", m.num_triangles()),
        ];
        for (l, n) in label_counts(&m.tetrahedron_labels) {
            want.push(format!("physical tetra {l} {n}"));
        }
        for (l, n) in label_counts(&m.triangle_labels) {
            want.push(format!("physical triangle {l} {n}"));
        }
        for (name, tag, dim) in [("patch_1", 1, 2), ("patch_2", 2, 2), ("subdomain_1", 1, 3), ("subdomain_2", 2, 3)] {
            want.push(format!("field {name} {tag} {dim}"));
        }
        let mut got: Vec<String> = out.lines().filter(|l| !l.is_empty()).map(|l| l.to_string()).collect();
        got.sort();
        want.sort();
        assert_eq!(got, want, "meshio's view of {}", path.display());
    }
}

#[test]
fn surface_only_msh_has_surfaces_only() {
    let d = delmesh::domain::implicit::builtin("nested_spheres", None).unwrap();
    let o = MeshOptions { surface_only: true, ..Default::default() };
    let mut mesher = Mesher::new(d, criteria(30.0, 0.2, 0.05, 2.0, 0.2), o).unwrap();
    mesher.run().unwrap();
    let m = mesher.mesh();
    assert_eq!(m.num_tetrahedra(), 0);
    let path = scratch("surface.msh");
    std::fs::write(&path, written(|w| write_msh(w, &m, true))).unwrap();
    check_with_gmsh(&path, &m, &[], &[], |_, l| l);
}

/// A hand-made mesh: a cube of 6 tetrahedra around its diagonal 0-7, split in two
/// subdomains with labels -1 and 4 (a JavaScript label callback may return any integer),
/// boundary triangles with patch 0 and 7, and feature edges on two polylines (ids 3 and 0).
fn cube() -> (Mesh, Vec<u32>, Vec<i32>) {
    let mut positions = Vec::new();
    for k in 0..8 {
        positions.extend_from_slice(&[(k & 1) as f64, ((k >> 1) & 1) as f64 * 1e-3, ((k >> 2) & 1) as f64 * 1e5]);
    }
    // The 6 tetrahedra of the path decomposition 0 -> 7 (positively oriented).
    let tets: Vec<[u32; 4]> = vec![[0, 1, 3, 7], [0, 3, 2, 7], [0, 2, 6, 7], [0, 6, 4, 7], [0, 4, 5, 7], [0, 5, 1, 7]];
    let mut m = Mesh {
        positions,
        vertex_dimensions: vec![2; 8],
        ..Default::default()
    };
    for (k, t) in tets.iter().enumerate() {
        m.tetrahedra.extend_from_slice(t);
        m.tetrahedron_labels.push(if k < 3 { -1 } else { 4 });
    }
    // Two boundary triangles and the interface between tetrahedra 2 and 3 (0, 6, 7).
    m.triangles.extend_from_slice(&[0, 3, 1, 0, 4, 6, 0, 6, 7]);
    m.triangle_subdomains.extend_from_slice(&[-1, 0, 4, 0, -1, 4]);
    m.triangle_labels.extend_from_slice(&[0, 7, 0]);
    let edges = vec![0, 1, 1, 3, 4, 6];
    let edge_labels = vec![3, 3, 0];
    (m, edges, edge_labels)
}

#[test]
fn msh_maps_non_positive_labels_to_free_tags_and_writes_feature_edges() {
    let (m, edges, labels) = cube();
    // Positive labels keep their tag; the others get the next free tags, in sorted order.
    let physical = |dim: i32, l: i32| match (dim, l) {
        (3, -1) => 5,
        (2, 0) => 8,
        (1, 0) => 4,
        (_, l) => l,
    };
    for binary in [false, true] {
        let path = scratch(if binary { "cube-bin.msh" } else { "cube.msh" });
        std::fs::write(&path, written(|w| write_msh_with_edges(w, &m, &edges, &labels, binary))).unwrap();
        check_with_gmsh(&path, &m, &edges, &labels, physical);
        let g = gmsh_view(&path);
        assert_eq!(g.groups[&(3, 5)], "subdomain_-1");
        assert_eq!(g.groups[&(2, 8)], "patch_0");
        assert_eq!(g.groups[&(1, 4)], "polyline_0");
        assert_eq!(g.groups[&(1, 3)], "polyline_3");
    }
}

#[test]
fn msh_keeps_vertices_no_element_uses() {
    let (mut m, _, _) = cube();
    m.positions.extend_from_slice(&[0.5, 0.5, 0.5]);
    m.vertex_dimensions.push(3);
    let path = scratch("cube-unused.msh");
    std::fs::write(&path, written(|w| write_msh(w, &m, false))).unwrap();
    let g = gmsh_view(&path);
    assert_eq!(g.nodes.len(), 9);
    assert_eq!(g.nodes[&9], [0.5, 0.5, 0.5]);
    // Volumes: the two subdomains and one without a physical group holding the extra node.
    assert_eq!(g.entities.iter().filter(|e| e.0 == 3).count(), 3);
    assert_eq!(g.groups.keys().filter(|k| k.0 == 3).count(), 2);
}

// ----- the command-line tool -------------------------------------------------------------

#[test]
fn cli_writes_msh_ascii_and_binary() {
    for binary in [false, true] {
        let path = scratch(if binary { "cli-bin.msh" } else { "cli.msh" });
        let p = path.to_str().unwrap();
        let mut args = vec!["mesh", "--implicit", "nested_spheres", "--facet-size", "0.2", "--facet-distance", "0.05", "--cell-size", "0.2", "--out", p];
        if binary {
            args.push("--msh-binary");
        }
        let o = support::delmesh(&args);
        assert!(o.status.success(), "{}", support::text(&o.stderr));
        let bytes = std::fs::read(&path).unwrap();
        let head: &[u8] = if binary { b"$MeshFormat\n4.1 1 8\n\x01\0\0\0\n" } else { b"$MeshFormat\n4.1 0 8\n$EndMeshFormat\n" };
        assert!(bytes.starts_with(head), "{p} starts with {:?}", String::from_utf8_lossy(&bytes[..40]));
        let g = gmsh_view(&path);
        assert_eq!(g.groups.keys().copied().collect::<Vec<_>>(), vec![(2, 1), (2, 2), (3, 1), (3, 2)]);
    }
    let o = support::delmesh(&["mesh", "--implicit", "sphere", "--msh-binary", "--out", "x.mesh"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(support::text(&o.stderr).contains("--msh-binary applies to --out FILE.msh"));
}

#[test]
fn cli_refuses_an_output_folder_that_does_not_exist_before_meshing() {
    let dir = scratch("no-such-folder");
    let out = dir.join("sphere.mesh");
    // A mesh that would take minutes: the error must come first (it names the folder).
    let o = support::delmesh(&["mesh", "--implicit", "sphere", "--facet-size", "0.002", "--cell-size", "0.002", "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    let e = support::text(&o.stderr);
    assert!(e.contains("does not exist") && e.contains("no-such-folder"), "{e}");
    assert!(!dir.exists());
    let o = support::delmesh(&["delaunay", "--random", "100", "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(support::text(&o.stderr).contains("does not exist"));
}

#[test]
fn cli_leaves_no_file_behind_when_meshing_fails_and_keeps_an_existing_one() {
    let out = scratch("failed.mesh");
    let _ = std::fs::remove_file(&out);
    // A domain error found after the output was opened: the file it created is removed.
    let o = support::delmesh(&["mesh", "--implicit", "nosuch", "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(!out.exists(), "an empty {} was left behind", out.display());
    std::fs::write(&out, "old contents").unwrap();
    let o = support::delmesh(&["mesh", "--implicit", "nosuch", "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(std::fs::read_to_string(&out).unwrap(), "old contents");
}

/// With --out the mesher is given up for the extraction and the statistics come from the
/// mesh: the same numbers as without --out.
#[test]
fn cli_stats_are_the_same_with_and_without_out() {
    let out = scratch("stats.msh");
    let base = ["mesh", "--implicit", "nested_spheres", "--facet-size", "0.2", "--facet-distance", "0.05", "--cell-size", "0.2", "--stats"];
    let run = |extra: &[&str]| {
        let o = support::delmesh(&[&base[..], extra].concat());
        assert!(o.status.success(), "{}", support::text(&o.stderr));
        let line = support::text(&o.stdout);
        // Everything but the times, the memory, the output's own keys and the optimization
        // stages (listed last).
        let line = line.split(",\"stages\"").next().unwrap_or_default().to_string();
        line.trim()
            .trim_matches(|c| c == '{' || c == '}')
            .split(',')
            .filter(|kv| ["\"vertices\"", "\"boundary_facets\"", "\"cells\"", "\"subdomains\"", "\"min_", "\"max_", "\"dihedral", "\"complete\""].iter().any(|k| kv.starts_with(k)))
            .map(|s| s.to_string())
            .collect::<Vec<_>>()
    };
    let a = run(&[]);
    let b = run(&["--out", out.to_str().unwrap()]);
    assert_eq!(a.len(), 10, "{a:?}");
    assert_eq!(a, b);
}
