//! The output complex as flat buffers, and its quality statistics.
//!
//! Strides and conventions (0-based indices, no unused vertices):
//! * `positions`: `f64` x 3 per vertex; `vertex_dimensions`: one `u8` per vertex (0 on a
//!   corner, 1 on a feature curve, 2 on a surface, 3 in a volume);
//! * `tetrahedra`: `u32` x 4 per tetrahedron, positively oriented (`(b - a) . ((c - a) x
//!   (d - a)) > 0`); `tetrahedron_labels`: one `i32` subdomain per tetrahedron;
//! * `triangles`: `u32` x 3 per boundary or interface triangle; `triangle_subdomains`:
//!   `i32` x 2 per triangle, the subdomains on its two sides, `(inside, 0)` on the outer
//!   boundary and `(smaller, larger)` on an interface; the triangle's normal (right-hand
//!   rule) points out of the first; `triangle_labels`: one `i32` patch id per triangle (the
//!   domain's patch, or one id per distinct side pair, numbered in sorted order from one more
//!   than the domain's largest patch id, so that the two kinds never share a number);
//! * `feature_edges`: `u32` x 2 per edge of a protected sharp feature (sorted pairs, in
//!   sorted order); `edge_labels`: one `i32` polyline id per feature edge;
//! * `patch_names`, `subdomain_names`: `(id, name)` pairs sorted by id, for the ids the input
//!   names (a CAD model's face names: OBJ groups, STL solids, JavaScript `patchNames`); the
//!   writers name the others `patch_ID` and `subdomain_ID` ([`group_names`]).

use crate::util::sort::CompactSort;
use crate::domain::Label;
use crate::geometry::{construct, DVec3};
use crate::complex::Complex;
use crate::util::OUTWARD;
use std::collections::BTreeMap;

/// A tetrahedral (or, surface-only, triangle) mesh. See the module documentation.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh {
    /// Vertex coordinates, stride 3.
    pub positions: Vec<f64>,
    /// Dimension of the feature each vertex lies on.
    pub vertex_dimensions: Vec<u8>,
    /// Tetrahedra, stride 4.
    pub tetrahedra: Vec<u32>,
    /// Subdomain of each tetrahedron.
    pub tetrahedron_labels: Vec<i32>,
    /// Boundary and interface triangles, stride 3.
    pub triangles: Vec<u32>,
    /// Subdomains on the two sides of each triangle, stride 2.
    pub triangle_subdomains: Vec<i32>,
    /// Patch id of each triangle.
    pub triangle_labels: Vec<i32>,
    /// Feature edges (between consecutive protecting balls along sharp features), stride 2,
    /// sorted.
    pub feature_edges: Vec<u32>,
    /// Polyline id (1-based curve index of the feature graph) of each feature edge.
    pub edge_labels: Vec<i32>,
    /// Names of patch ids, sorted by id (ids without a name are left out).
    pub patch_names: Vec<(i32, String)>,
    /// Names of subdomains, sorted by id (ids without a name are left out).
    pub subdomain_names: Vec<(i32, String)>,
}

/// One patch of a mesh: its id, name, number of triangles and their area.
#[derive(Clone, Debug, PartialEq)]
pub struct PatchStats {
    /// The patch id (an input face id, or a side pair's id).
    pub id: i32,
    /// The patch's name, if the input gives one.
    pub name: Option<String>,
    /// Number of boundary or interface triangles.
    pub triangles: usize,
    /// Their total area.
    pub area: f64,
}

/// The patches as a JSON array `[{"id":1,"name":"inlet","triangles":120,"area":0.785}, ...]`
/// (`name` null where the input gives none): the `patches` of the command line's `--stats`.
pub fn patch_stats_json(stats: &[PatchStats]) -> String {
    let items: Vec<String> = stats
        .iter()
        .map(|p| {
            let name = match &p.name {
                Some(n) => {
                    let mut q = String::from("\"");
                    for c in n.chars() {
                        match c {
                            '"' => q.push_str("\\\""),
                            '\\' => q.push_str("\\\\"),
                            c if (c as u32) < 0x20 => q.push_str(&format!("\\u{:04x}", c as u32)),
                            c => q.push(c),
                        }
                    }
                    q.push('"');
                    q
                }
                None => "null".into(),
            };
            let area = if p.area.is_finite() { format!("{}", p.area) } else { "null".into() };
            format!("{{\"id\":{},\"name\":{name},\"triangles\":{},\"area\":{area}}}", p.id, p.triangles)
        })
        .collect();
    format!("[{}]", items.join(","))
}

/// The names of groups for writers: for each id of `ids` (sorted, distinct) the name `names`
/// gives it, or `{prefix}_{id}`; characters a quoted name cannot hold (`"`, control characters)
/// become `_`, and a name already taken (by an earlier id or in `taken`) gets `_{id}`
/// appended (then `_2`, `_3`, ...), so that every name in a file is unique. New names are
/// added to `taken`.
pub fn group_names(ids: &[i32], names: &[(i32, String)], prefix: &str, taken: &mut std::collections::BTreeSet<String>) -> Vec<String> {
    ids.iter()
        .map(|&id| {
            let base = match names.binary_search_by_key(&id, |(i, _)| *i) {
                Ok(k) if !names[k].1.trim().is_empty() => {
                    names[k].1.chars().map(|c| if c == '"' || c.is_control() { '_' } else { c }).collect()
                }
                _ => format!("{prefix}_{id}"),
            };
            let mut name = base.clone();
            if taken.contains(&name) {
                name = format!("{base}_{id}");
                let mut k = 2;
                while taken.contains(&name) {
                    name = format!("{base}_{id}_{k}");
                    k += 1;
                }
            }
            taken.insert(name.clone());
            name
        })
        .collect()
}

impl Mesh {
    /// Number of vertices.
    pub fn num_vertices(&self) -> usize {
        self.positions.len() / 3
    }

    /// Number of tetrahedra.
    pub fn num_tetrahedra(&self) -> usize {
        self.tetrahedra.len() / 4
    }

    /// Number of triangles.
    pub fn num_triangles(&self) -> usize {
        self.triangles.len() / 3
    }

    /// Number of feature edges.
    pub fn num_feature_edges(&self) -> usize {
        self.feature_edges.len() / 2
    }

    /// Number of corner vertices (dimension 0).
    pub fn num_corners(&self) -> usize {
        self.vertex_dimensions.iter().filter(|&&d| d == 0).count()
    }

    /// Vertex `i`.
    #[inline]
    pub fn vertex(&self, i: u32) -> DVec3 {
        let i = i as usize * 3;
        DVec3::new(self.positions[i], self.positions[i + 1], self.positions[i + 2])
    }

    /// Distinct subdomain labels of the tetrahedra (or of the triangles' sides in a
    /// surface mesh), sorted, 0 excluded.
    pub fn subdomains(&self) -> Vec<i32> {
        let mut s: Vec<i32> = if self.tetrahedron_labels.is_empty() {
            self.triangle_subdomains.iter().copied().filter(|&l| l != 0).collect()
        } else {
            self.tetrahedron_labels.clone()
        };
        s.compact_sort();
        s.dedup();
        s
    }

    /// Counts (vertices, triangles, tetrahedra, subdomains) and quality of a mesher's
    /// current complex, computed in place: the same numbers as extracting the mesh first,
    /// without the memory of a copy.
    pub fn summary_of_complex(m: &Complex) -> (usize, usize, usize, usize, Quality) {
        let tri = m.triangulation();
        let surface_only = m.surface_only();
        let label = |c: u32| m.cell_label(c);
        let pt = |v: u32| tri.point(crate::VertexId(v));
        let mut used = vec![false; tri.num_points()];
        let mut subs = std::collections::BTreeSet::new();
        let (mut ntet, mut ntri) = (0, 0);
        let mut tris: Vec<[u32; 3]> = Vec::new();
        for c in tri.cells() {
            let c = c.0;
            let lc = label(c);
            if lc == 0 {
                continue;
            }
            let v = tri.cell_raw(c);
            if !surface_only {
                ntet += 1;
                subs.insert(lc);
                for &x in &v {
                    used[x as usize] = true;
                }
            }
            for i in 0..4 {
                let (n, _) = tri.neighbor(crate::CellId(c), i);
                let ln = label(n.0);
                if ln == lc || (ln != 0 && ln < lc) {
                    continue;
                }
                ntri += 1;
                let t = OUTWARD[i].map(|k| v[k]);
                for &x in &t {
                    used[x as usize] = true;
                }
                if surface_only {
                    subs.insert(lc);
                    if ln != 0 {
                        subs.insert(ln);
                    }
                }
                tris.push(t);
            }
        }
        let tets = tri
            .cells()
            .filter(|&c| !surface_only && label(c.0) != 0)
            .map(|c| tri.cell_raw(c.0).map(pt));
        let q = Quality::measure(tets, tris.iter().map(|t| t.map(pt)));
        let nv = used.iter().filter(|&&u| u).count();
        (nv, ntri, ntet, subs.len(), q)
    }

    /// [`Mesh::patch_stats`] of a mesher's current complex, computed in place (the same numbers
    /// as extracting the mesh first, without the memory of a copy), with the patch names given.
    pub fn patch_stats_of_complex(m: &Complex, names: &[(i32, String)]) -> Vec<PatchStats> {
        let tri = m.triangulation();
        let label = |c: u32| m.cell_label(c);
        let pt = |v: u32| tri.point(crate::VertexId(v));
        // (patch or, for side-pair patches, -1, the side pair) -> (triangles, area)
        let mut by: BTreeMap<(i32, Label, Label), (usize, f64)> = BTreeMap::new();
        for c in tri.cells() {
            let c = c.0;
            let lc = label(c);
            if lc == 0 {
                continue;
            }
            let v = tri.cell_raw(c);
            for (i, face) in OUTWARD.iter().enumerate() {
                let (n, _) = tri.neighbor(crate::CellId(c), i);
                let ln = label(n.0);
                if ln == lc || (ln != 0 && ln < lc) {
                    continue;
                }
                let p = m.surface_facet(c, i).map(|f| f.patch).unwrap_or(-1);
                let key = if p >= 0 { (p, 0, 0) } else { (-1, lc, ln) };
                let [a, b, d] = face.map(|k| pt(v[k]));
                let e = by.entry(key).or_insert((0, 0.0));
                e.0 += 1;
                e.1 += 0.5 * (b - a).cross(d - a).length();
            }
        }
        // Side pairs are numbered as in `from_complex`: in sorted order, from the patch base
        // + 1 (their keys, patch -1, come first).
        let base = m.patch_base();
        let mut ids: BTreeMap<i32, (usize, f64)> = BTreeMap::new();
        for (k, ((p, _, _), (n, a))) in by.into_iter().enumerate() {
            let id = if p >= 0 { p } else { base + 1 + k as i32 };
            let e = ids.entry(id).or_insert((0, 0.0));
            e.0 += n;
            e.1 += a;
        }
        ids.into_iter()
            .map(|(id, (triangles, area))| PatchStats {
                id,
                name: names.binary_search_by_key(&id, |(i, _)| *i).ok().map(|k| names[k].1.clone()),
                triangles,
                area,
            })
            .collect()
    }

    /// Extracts the mesh from a mesher's current complex (two passes over the cells, no
    /// intermediate copy: the first marks the vertices used, the second writes the buffers).
    pub fn from_complex(m: &Complex) -> Mesh {
        let tri = m.triangulation();
        let surface_only = m.surface_only();
        let label = |c: u32| m.cell_label(c);
        // Does face i of cell c (label lc != 0) give a triangle emitted from c (c is the
        // "first" side)? Returns the neighbour's label.
        let emits = |c: u32, i: usize, lc: Label| -> Option<Label> {
            let (n, _) = tri.neighbor(crate::CellId(c), i);
            let ln = label(n.0);
            if ln == lc || (ln != 0 && ln < lc) {
                None
            } else {
                Some(ln)
            }
        };
        let np = tri.num_points();
        let mut newid = vec![u32::MAX; np];
        let mut pairs: BTreeMap<(Label, Label), i32> = BTreeMap::new();
        let (mut ntets, mut ntris) = (0usize, 0usize);
        for c in tri.cells() {
            let c = c.0;
            let lc = label(c);
            if lc == 0 {
                continue;
            }
            let v = tri.cell_raw(c);
            if !surface_only {
                ntets += 1;
                for &x in &v {
                    newid[x as usize] = 0;
                }
            }
            for i in 0..4 {
                if let Some(ln) = emits(c, i, lc) {
                    ntris += 1;
                    for &k in &OUTWARD[i] {
                        newid[v[k] as usize] = 0;
                    }
                    if m.surface_facet(c, i).map(|f| f.patch).unwrap_or(-1) < 0 {
                        pairs.insert((lc, ln), 0);
                    }
                }
            }
        }
        let base = m.patch_base();
        for (k, v) in pairs.values_mut().enumerate() {
            *v = base + k as i32 + 1;
        }
        let mut out = Mesh::default();
        let nv = newid.iter().filter(|&&x| x == 0).count();
        out.positions.reserve_exact(3 * nv);
        out.vertex_dimensions.reserve_exact(nv);
        for (i, id) in newid.iter_mut().enumerate() {
            if *id == 0 {
                *id = (out.positions.len() / 3) as u32;
                let p = tri.points()[i];
                out.positions.extend_from_slice(&[p.x, p.y, p.z]);
                out.vertex_dimensions.push(m.vertex_dimension(i as u32));
            }
        }
        out.tetrahedra.reserve_exact(4 * ntets);
        out.tetrahedron_labels.reserve_exact(ntets);
        out.triangles.reserve_exact(3 * ntris);
        out.triangle_subdomains.reserve_exact(2 * ntris);
        out.triangle_labels.reserve_exact(ntris);
        for c in tri.cells() {
            let c = c.0;
            let lc = label(c);
            if lc == 0 {
                continue;
            }
            let v = tri.cell_raw(c);
            if !surface_only {
                out.tetrahedra.extend(v.iter().map(|&x| newid[x as usize]));
                out.tetrahedron_labels.push(lc);
            }
            for i in 0..4 {
                if let Some(ln) = emits(c, i, lc) {
                    out.triangles.extend(OUTWARD[i].iter().map(|&k| newid[v[k] as usize]));
                    out.triangle_subdomains.extend_from_slice(&[lc, ln]);
                    let p = m.surface_facet(c, i).map(|f| f.patch).unwrap_or(-1);
                    out.triangle_labels.push(if p >= 0 { p } else { pairs[&(lc, ln)] });
                }
            }
        }
        for ((a, b), curve) in m.feature_edges_sorted() {
            let (na, nb) = (newid[a as usize], newid[b as usize]);
            if na != u32::MAX && nb != u32::MAX && m.is_edge(a, b) {
                out.feature_edges.extend_from_slice(&[na.min(nb), na.max(nb)]);
                out.edge_labels.push(curve);
            }
        }
        out
    }

    /// Per patch id (sorted): its name, number of triangles and area.
    pub fn patch_stats(&self) -> Vec<PatchStats> {
        let mut by: BTreeMap<i32, (usize, f64)> = BTreeMap::new();
        for (t, &p) in self.triangles.chunks_exact(3).zip(&self.triangle_labels) {
            let (a, b, c) = (self.vertex(t[0]), self.vertex(t[1]), self.vertex(t[2]));
            let e = by.entry(p).or_insert((0, 0.0));
            e.0 += 1;
            e.1 += 0.5 * (b - a).cross(c - a).length();
        }
        by.into_iter()
            .map(|(id, (triangles, area))| PatchStats {
                id,
                name: self.patch_names.binary_search_by_key(&id, |(i, _)| *i).ok().map(|k| self.patch_names[k].1.clone()),
                triangles,
                area,
            })
            .collect()
    }

    /// Quality statistics of the tetrahedra and triangles.
    pub fn quality(&self) -> Quality {
        Quality::measure(
            self.tetrahedra
                .chunks_exact(4)
                .map(|t| [self.vertex(t[0]), self.vertex(t[1]), self.vertex(t[2]), self.vertex(t[3])]),
            self.triangles
                .chunks_exact(3)
                .map(|t| [self.vertex(t[0]), self.vertex(t[1]), self.vertex(t[2])]),
        )
    }
}

impl Quality {
    /// Statistics of the given tetrahedra and triangles.
    pub fn measure(tets: impl Iterator<Item = [DVec3; 4]>, tris: impl Iterator<Item = [DVec3; 3]>) -> Quality {
        let mut q = Quality {
            min_dihedral_deg: f64::NAN,
            max_dihedral_deg: f64::NAN,
            dihedral_histogram: [0; 18],
            dihedral_lt_5: 0,
            dihedral_lt_10: 0,
            min_radius_edge_ratio: f64::NAN,
            max_radius_edge_ratio: f64::NAN,
            min_facet_angle_deg: f64::NAN,
        };
        let mut dmin = f64::INFINITY;
        let mut dmax = f64::NEG_INFINITY;
        let mut rmin = f64::INFINITY;
        let mut rmax = f64::NEG_INFINITY;
        let mut any = false;
        for p in tets {
            any = true;
            for d in construct::dihedral_angles_deg(p[0], p[1], p[2], p[3]) {
                dmin = dmin.min(d);
                dmax = dmax.max(d);
                q.dihedral_histogram[((d / 10.0) as usize).min(17)] += 1;
                if d < 5.0 {
                    q.dihedral_lt_5 += 1;
                }
                if d < 10.0 {
                    q.dihedral_lt_10 += 1;
                }
            }
            let r = construct::radius_edge_ratio(p[0], p[1], p[2], p[3]);
            rmin = rmin.min(r);
            rmax = rmax.max(r);
        }
        if any {
            q.min_dihedral_deg = dmin;
            q.max_dihedral_deg = dmax;
            q.min_radius_edge_ratio = rmin;
            q.max_radius_edge_ratio = rmax;
        }
        let mut fmin = f64::INFINITY;
        let mut anyf = false;
        for t in tris {
            anyf = true;
            fmin = fmin.min(construct::triangle_min_angle_deg(t[0], t[1], t[2]));
        }
        if anyf {
            q.min_facet_angle_deg = fmin;
        }
        q
    }
}

/// Quality statistics; NaN where there is no element to measure.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Quality {
    /// Smallest dihedral angle, degrees.
    pub min_dihedral_deg: f64,
    /// Largest dihedral angle, degrees.
    pub max_dihedral_deg: f64,
    /// Dihedral angles in 10-degree bins (0-10, ..., 170-180).
    pub dihedral_histogram: [u64; 18],
    /// Number of dihedral angles below 5 degrees (6 per tetrahedron counted).
    pub dihedral_lt_5: u64,
    /// Number of dihedral angles below 10 degrees.
    pub dihedral_lt_10: u64,
    /// Smallest circumradius / shortest edge.
    pub min_radius_edge_ratio: f64,
    /// Largest circumradius / shortest edge.
    pub max_radius_edge_ratio: f64,
    /// Smallest angle of the boundary and interface triangles, degrees.
    pub min_facet_angle_deg: f64,
}
