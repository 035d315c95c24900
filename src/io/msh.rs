//! Gmsh MSH 4.1 writer, ASCII and binary: the format of gmsh itself, read by FEniCS/dolfinx
//! (`gmshio`), Elmer (`ElmerGrid`), meshio and many solvers.
//!
//! What is written (the format's reference is the "MSH file format" chapter of the gmsh
//! manual):
//!
//! * `$PhysicalNames`: one physical group per subdomain label (dimension 3, named
//!   `subdomain_L`), per patch id (dimension 2, `patch_P`) and per feature polyline id
//!   (dimension 1, `polyline_E`). A physical tag is the label itself when it is positive;
//!   gmsh wants positive tags, so a label `<= 0` (possible from a JavaScript label callback)
//!   gets the next free tag above the largest positive one, and its name keeps the label.
//!   A patch or subdomain the input names (the mesh's `patch_names`, `subdomain_names`: a CAD
//!   model's face names) is named so instead, characters a quoted name cannot hold replaced
//!   and made unique in the file ([`crate::mesh::group_names`]).
//! * `$Entities`: one volume per subdomain label, one surface per distinct (patch, side
//!   subdomains) of the triangles (a patch lies between two fixed subdomains in every mesh
//!   delmesh makes, so this is one surface per patch), one curve per polyline id. Entity tags
//!   are 1, 2, ... in sorted order of their keys; each carries its one physical tag and the
//!   bounding box of its elements. A volume lists its bounding surfaces, with a positive
//!   sign where the triangles' normals point out of it (they point out of the first of
//!   `triangle_subdomains`); surfaces and curves list no bounding entities.
//! * `$Nodes`: node tag = vertex index + 1; each node is classified on the entity of lowest
//!   dimension among the elements that use it (as gmsh classifies its own meshes); one block
//!   per entity, tags increasing within a block.
//! * `$Elements`: tetrahedra (type 4), triangles (type 2), feature edges (type 1), one block
//!   per entity. Element tags keep the mesh's order: tetrahedron `k` is `k + 1`, triangle `k`
//!   is `num_tetrahedra + k + 1`, edge `k` follows the triangles.
//!
//! Binary files use the format's binary layout: `int` 4 bytes, `size_t` 8 bytes, `double` 8
//! bytes, little-endian (the `1` after the header says so).

use super::text;
use crate::mesh::Mesh;
use std::io::{self, Write};

/// Element types of the format.
const MSH_LINE: i32 = 1;
const MSH_TRIANGLE: i32 = 2;
const MSH_TETRAHEDRON: i32 = 4;

/// Element types of the second-order elements (Gmsh node order: corners, then edge nodes;
/// see [`crate::elevate`]).
const MSH_LINE3: i32 = 8;
const MSH_TRIANGLE6: i32 = 9;
const MSH_TETRAHEDRON10: i32 = 11;

/// Writes a second-order mesh as MSH 4.1: the entities and physical groups of
/// [`write_msh`], nodes = the mesh's vertices (tags 1..=V) then the edge nodes of `q` (tags
/// V+1.., each classified on the entity of lowest dimension among the elements using it),
/// elements = 3-node lines (type 8) for the feature edges, 6-node triangles (type 9) and
/// 10-node tetrahedra (type 11), with the tags of [`write_msh`].
///
/// Preconditions: as [`write_msh`]; `q` is [`crate::elevate::elevate`]'s result for `m`.
///
/// # Errors
/// The first error of `w`.
pub fn write_msh_order2<W: Write>(w: W, m: &Mesh, q: &crate::elevate::Order2, binary: bool) -> io::Result<()> {
    let mut out = Out { o: text::Out::new(w), binary };
    let model = Model::new(m, &m.feature_edges, &m.edge_labels);
    out.header();
    model.physical_names(&mut out);
    model.entities(&mut out);
    model.nodes_order2(&mut out, q);
    let (nt, nf) = (m.num_tetrahedra(), m.num_triangles());
    let n = nt + nf + m.num_feature_edges();
    out.begin("Elements");
    out.size(model.curves.len() + model.surfs.len() + model.vols.len(), true);
    out.size(n, false);
    out.size(n.min(1), false);
    out.size(n, false);
    out.eol();
    model.element_blocks(&mut out, 1, MSH_LINE3, &q.lines3, 3, nt + nf + 1, model.curves.len(), |i| model.edge_entity(i));
    model.element_blocks(&mut out, 2, MSH_TRIANGLE6, &q.triangles6, 6, nt + 1, model.surfs.len(), |i| model.tri_entity(i));
    model.element_blocks(&mut out, 3, MSH_TETRAHEDRON10, &q.tetrahedra10, 10, 1, model.vols.len(), |i| model.tet_entity(i));
    out.end("Elements");
    out.o.finish()
}

/// Writes a mesh as MSH 4.1 (`binary`: the binary variant) into `w` (wrap a file in a
/// `BufWriter`), its feature edges (`Mesh::feature_edges`) as line elements (see
/// [`write_msh_with_edges`]).
///
/// Preconditions: the mesh's arrays are consistent (see [`super::check_mesh`]).
///
/// # Errors
/// The first error of `w`.
pub fn write_msh<W: Write>(w: W, m: &Mesh, binary: bool) -> io::Result<()> {
    write_msh_with_edges(w, m, &m.feature_edges, &m.edge_labels, binary)
}

/// Writes a mesh and its feature edges as MSH 4.1.
///
/// `edges` holds vertex index pairs (stride 2) and `edge_labels` one polyline id per edge:
/// the edges become line elements (type 1) on one curve entity per polyline id, in physical
/// group `polyline_ID` (dimension 1). Empty slices write no curve.
///
/// Preconditions: as [`write_msh`]; `edges.len() == 2 * edge_labels.len()` and every index
/// in `edges` is a vertex of `m`.
///
/// # Errors
/// The first error of `w`.
///
/// # Panics
/// When `edges` and `edge_labels` disagree in length (a caller's bug).
pub fn write_msh_with_edges<W: Write>(w: W, m: &Mesh, edges: &[u32], edge_labels: &[i32], binary: bool) -> io::Result<()> {
    assert_eq!(edges.len(), 2 * edge_labels.len(), "write_msh_with_edges: one label per edge (stride 2)");
    let mut out = Out { o: text::Out::new(w), binary };
    let model = Model::new(m, edges, edge_labels);
    out.header();
    model.physical_names(&mut out);
    model.entities(&mut out);
    model.nodes(&mut out);
    model.elements(&mut out, edges);
    out.o.finish()
}

/// ASCII or binary output of the format's numbers.
struct Out<W: Write> {
    o: text::Out<W>,
    binary: bool,
}

impl<W: Write> Out<W> {
    fn header(&mut self) {
        if self.binary {
            self.o.str("$MeshFormat\n4.1 1 8\n");
            self.o.bytes(&1i32.to_le_bytes());
            self.o.str("\n$EndMeshFormat\n");
        } else {
            self.o.str("$MeshFormat\n4.1 0 8\n$EndMeshFormat\n");
        }
    }

    /// A section's opening line.
    fn begin(&mut self, name: &str) {
        self.o.byte(b'$');
        self.o.str(name);
        self.o.nl();
    }

    /// A section's closing line (after a newline that ends the binary data, if any).
    fn end(&mut self, name: &str) {
        if self.binary {
            self.o.nl();
        }
        self.o.str("$End");
        self.o.str(name);
        self.o.nl();
    }

    /// An `int`, preceded by a space unless it starts a line (`first`).
    #[inline]
    fn int(&mut self, x: i32, first: bool) {
        if self.binary {
            return self.o.bytes(&x.to_le_bytes());
        }
        if !first {
            self.o.sp();
        }
        self.o.int(x as i64);
    }

    /// A `size_t`, as [`Out::int`].
    #[inline]
    fn size(&mut self, x: usize, first: bool) {
        if self.binary {
            return self.o.bytes(&(x as u64).to_le_bytes());
        }
        if !first {
            self.o.sp();
        }
        self.o.uint(x as u64);
    }

    /// A `double`, as [`Out::int`].
    #[inline]
    fn f64(&mut self, x: f64, first: bool) {
        if self.binary {
            return self.o.bytes(&x.to_le_bytes());
        }
        if !first {
            self.o.sp();
        }
        self.o.f64(x);
    }

    /// End of a line (ASCII only).
    #[inline]
    fn eol(&mut self) {
        if !self.binary {
            self.o.nl();
        }
    }
}

/// An entity: its key (labels), physical tag, bounding box and, for volumes, bounding
/// surfaces (signed tags).
struct Entity {
    physical: i32,
    name: String,
    lo: [f64; 3],
    hi: [f64; 3],
    bounding: Vec<i32>,
}

impl Entity {
    fn new(physical: i32, name: String) -> Entity {
        Entity { physical, name, lo: [f64::INFINITY; 3], hi: [f64::NEG_INFINITY; 3], bounding: Vec::new() }
    }

    fn cover(&mut self, p: &[f64]) {
        for ((lo, hi), &x) in self.lo.iter_mut().zip(&mut self.hi).zip(p) {
            // Comparisons rather than f64::min (a call to fmin in WebAssembly).
            if x < *lo {
                *lo = x;
            }
            if x > *hi {
                *hi = x;
            }
        }
    }

    /// The box, 0 where it is empty (no element).
    fn bbox(&self) -> [f64; 6] {
        let f = |x: f64| if x.is_finite() { x } else { 0.0 };
        [f(self.lo[0]), f(self.lo[1]), f(self.lo[2]), f(self.hi[0]), f(self.hi[1]), f(self.hi[2])]
    }
}

/// Physical tags for labels: the label when positive, else the next free tag.
fn physical_tags(sorted_labels: &[i32]) -> Vec<i32> {
    let mut next = sorted_labels.iter().copied().filter(|&l| l > 0).max().unwrap_or(0);
    sorted_labels
        .iter()
        .map(|&l| {
            if l > 0 {
                l
            } else {
                next += 1;
                next
            }
        })
        .collect()
}

/// Entities of the mesh, their keys, and the classification of nodes.
struct Model<'a> {
    m: &'a Mesh,
    edge_labels: &'a [i32],
    /// Volume entities: sorted distinct tetrahedron labels.
    vol_keys: Vec<i32>,
    vols: Vec<Entity>,
    /// Surface entities: sorted distinct (patch, first side, second side).
    surf_keys: Vec<(i32, i32, i32)>,
    surfs: Vec<Entity>,
    /// Curve entities: sorted distinct polyline ids.
    curve_keys: Vec<i32>,
    curves: Vec<Entity>,
    /// Per vertex: dimension (bits 30-31) and 0-based entity index within it (low bits).
    node_entity: Vec<u32>,
    /// A volume without physical group for vertices that no element uses (none in a mesh
    /// delmesh extracted; possible in arrays given from JavaScript).
    unclassified: Option<Entity>,
}

const NODE_DIM_SHIFT: u32 = 30;
const NODE_UNSET: u32 = u32::MAX;

/// Sorted distinct keys (no copy of all of them).
fn distinct<K: Ord>(keys: impl Iterator<Item = K>) -> Vec<K> {
    keys.collect::<std::collections::BTreeSet<K>>().into_iter().collect()
}

impl<'a> Model<'a> {
    fn new(m: &'a Mesh, edges: &[u32], edge_labels: &'a [i32]) -> Model<'a> {
        let vol_keys = distinct(m.tetrahedron_labels.iter().copied());
        let surf_keys = distinct((0..m.num_triangles()).map(|k| surf_key(m, k)));
        let curve_keys = distinct(edge_labels.iter().copied());

        // Names unique in the file: the input's names, else `patch_ID`, `subdomain_ID`, ...
        let mut taken = Default::default();
        let patch_ids = distinct(surf_keys.iter().map(|k| k.0));
        let patch_names = crate::mesh::group_names(&patch_ids, &m.patch_names, "patch", &mut taken);
        let vol_names = crate::mesh::group_names(&vol_keys, &m.subdomain_names, "subdomain", &mut taken);
        let curve_names = crate::mesh::group_names(&curve_keys, &[], "polyline", &mut taken);
        let named = |keys: &[i32], names: Vec<String>| -> Vec<Entity> {
            physical_tags(keys).into_iter().zip(names).map(|(p, n)| Entity::new(p, n)).collect()
        };
        let mut vols = named(&vol_keys, vol_names);
        let mut curves = named(&curve_keys, curve_names);
        let patch_tags = physical_tags(&patch_ids);
        let mut surfs: Vec<Entity> = surf_keys
            .iter()
            .map(|k| {
                let i = patch_ids.binary_search(&k.0).unwrap();
                Entity::new(patch_tags[i], patch_names[i].clone())
            })
            .collect();
        // Bounding surfaces of each volume, signed by the side the normals point out of.
        for (s, &(_, a, b)) in surf_keys.iter().enumerate() {
            let tag = s as i32 + 1;
            if let Ok(v) = vol_keys.binary_search(&a) {
                vols[v].bounding.push(tag);
            }
            if let Ok(v) = vol_keys.binary_search(&b) {
                vols[v].bounding.push(-tag);
            }
        }

        let mut model = Model {
            m,
            edge_labels,
            vol_keys,
            vols: Vec::new(),
            surf_keys,
            surfs: Vec::new(),
            curve_keys,
            curves: Vec::new(),
            node_entity: vec![NODE_UNSET; m.num_vertices()],
            unclassified: None,
        };
        // Classification: tetrahedra, then triangles, then edges overwrite (lowest
        // dimension wins); boxes grow with each element's vertices.
        let p = |v: u32| &m.positions[3 * v as usize..3 * v as usize + 3];
        for (i, t) in m.tetrahedra.chunks_exact(4).enumerate() {
            let e = model.tet_entity(i);
            for &v in t {
                model.node_entity[v as usize] = (3 << NODE_DIM_SHIFT) | e as u32;
                vols[e].cover(p(v));
            }
        }
        for (i, t) in m.triangles.chunks_exact(3).enumerate() {
            let e = model.tri_entity(i);
            for &v in t {
                model.node_entity[v as usize] = (2 << NODE_DIM_SHIFT) | e as u32;
                surfs[e].cover(p(v));
            }
        }
        for (i, t) in edges.chunks_exact(2).enumerate() {
            let e = model.edge_entity(i);
            for &v in t {
                model.node_entity[v as usize] = (1 << NODE_DIM_SHIFT) | e as u32;
                curves[e].cover(p(v));
            }
        }
        for (v, ne) in model.node_entity.iter_mut().enumerate() {
            if *ne == NODE_UNSET {
                let u = model.unclassified.get_or_insert_with(|| Entity::new(0, String::new()));
                u.cover(p(v as u32));
                *ne = (3 << NODE_DIM_SHIFT) | vols.len() as u32;
            }
        }
        model.vols = vols;
        model.surfs = surfs;
        model.curves = curves;
        model
    }

    fn tet_entity(&self, i: usize) -> usize {
        self.vol_keys.binary_search(&self.m.tetrahedron_labels[i]).unwrap()
    }

    fn tri_entity(&self, i: usize) -> usize {
        self.surf_keys.binary_search(&surf_key(self.m, i)).unwrap()
    }

    fn edge_entity(&self, i: usize) -> usize {
        self.curve_keys.binary_search(&self.edge_labels[i]).unwrap()
    }

    /// Physical groups with their names, ASCII in both variants (as the format says).
    fn physical_names<W: Write>(&self, out: &mut Out<W>) {
        // (dimension, tag) -> name; entities of one patch share its group.
        let mut groups: std::collections::BTreeMap<(i32, i32), &str> = Default::default();
        for (dim, ents) in [(1, &self.curves), (2, &self.surfs), (3, &self.vols)] {
            for e in ents.iter() {
                groups.entry((dim, e.physical)).or_insert(&e.name);
            }
        }
        if groups.is_empty() {
            return;
        }
        // ASCII in both variants, as the format says.
        let o = &mut out.o;
        o.str("$PhysicalNames\n");
        o.uint(groups.len() as u64);
        o.nl();
        for ((dim, tag), name) in groups {
            o.int(dim as i64);
            o.sp();
            o.int(tag as i64);
            o.str(" \"");
            o.str(name);
            o.str("\"\n");
        }
        o.str("$EndPhysicalNames\n");
    }

    fn entities<W: Write>(&self, out: &mut Out<W>) {
        out.begin("Entities");
        let nvol = self.vols.len() + self.unclassified.is_some() as usize;
        out.size(0, true);
        out.size(self.curves.len(), false);
        out.size(self.surfs.len(), false);
        out.size(nvol, false);
        out.eol();
        let unclassified = self.unclassified.iter();
        for ents in [&self.curves, &self.surfs] {
            for (i, e) in ents.iter().enumerate() {
                entity(out, i as i32 + 1, e);
            }
        }
        for (i, e) in self.vols.iter().chain(unclassified).enumerate() {
            entity(out, i as i32 + 1, e);
        }
        out.end("Entities");
    }

    fn nodes<W: Write>(&self, out: &mut Out<W>) {
        let m = self.m;
        let nv = m.num_vertices();
        // Blocks: (dimension, entity index) in the order curves, surfaces, volumes.
        let nvol = self.vols.len() + self.unclassified.is_some() as usize;
        let mut counts: Vec<(u32, usize)> = Vec::new();
        for (dim, n) in [(1u32, self.curves.len()), (2, self.surfs.len()), (3, nvol)] {
            counts.extend((0..n).map(|i| ((dim << NODE_DIM_SHIFT) | i as u32, 0)));
        }
        for &ne in &self.node_entity {
            let b = block_of(&counts, ne);
            counts[b].1 += 1;
        }
        counts.retain(|c| c.1 > 0);
        out.begin("Nodes");
        out.size(counts.len(), true);
        out.size(nv, false);
        out.size(nv.min(1), false);
        out.size(nv, false);
        out.eol();
        let order = Grouping::new(nv, counts.len(), |v| block_of(&counts, self.node_entity[v]));
        for (b, &(key, n)) in counts.iter().enumerate() {
            out.int((key >> NODE_DIM_SHIFT) as i32, true);
            out.int((key & ((1 << NODE_DIM_SHIFT) - 1)) as i32 + 1, false);
            out.int(0, false);
            out.size(n, false);
            out.eol();
            order.each(b, |v| {
                out.size(v + 1, true);
                out.eol();
            });
            order.each(b, |v| {
                let p = &m.positions[3 * v..3 * v + 3];
                out.f64(p[0], true);
                out.f64(p[1], false);
                out.f64(p[2], false);
                out.eol();
            });
        }
        out.end("Nodes");
    }

    /// The nodes of a second-order mesh: the vertices, then the edge nodes of `q`, each
    /// classified as in [`Model::nodes`].
    fn nodes_order2<W: Write>(&self, out: &mut Out<W>, q: &crate::elevate::Order2) {
        let m = self.m;
        let nv = m.num_vertices();
        let n = nv + q.num_edge_nodes();
        let mut node_entity = self.node_entity.clone();
        node_entity.resize(n, NODE_UNSET);
        for (i, t) in q.tetrahedra10.chunks_exact(10).enumerate() {
            let e = self.tet_entity(i) as u32;
            for &v in &t[4..] {
                node_entity[v as usize] = (3 << NODE_DIM_SHIFT) | e;
            }
        }
        for (i, t) in q.triangles6.chunks_exact(6).enumerate() {
            let e = self.tri_entity(i) as u32;
            for &v in &t[3..] {
                node_entity[v as usize] = (2 << NODE_DIM_SHIFT) | e;
            }
        }
        for (i, t) in q.lines3.chunks_exact(3).enumerate() {
            node_entity[t[2] as usize] = (1 << NODE_DIM_SHIFT) | self.edge_entity(i) as u32;
        }
        let nvol = self.vols.len() + self.unclassified.is_some() as usize;
        for ne in node_entity.iter_mut().filter(|ne| **ne == NODE_UNSET) {
            // Not possible for elevate's output (every edge node is on an element); kept in the
            // volume of unclassified vertices if there is one, else the first volume.
            *ne = (3 << NODE_DIM_SHIFT) | (nvol.saturating_sub(1)) as u32;
        }
        let pos = |v: usize| -> [f64; 3] {
            let p = if v < nv { &m.positions[3 * v..3 * v + 3] } else { &q.edge_nodes[3 * (v - nv)..3 * (v - nv) + 3] };
            [p[0], p[1], p[2]]
        };
        let mut counts: Vec<(u32, usize)> = Vec::new();
        for (dim, k) in [(1u32, self.curves.len()), (2, self.surfs.len()), (3, nvol)] {
            counts.extend((0..k).map(|i| ((dim << NODE_DIM_SHIFT) | i as u32, 0)));
        }
        for &ne in &node_entity {
            let b = block_of(&counts, ne);
            counts[b].1 += 1;
        }
        counts.retain(|c| c.1 > 0);
        out.begin("Nodes");
        out.size(counts.len(), true);
        out.size(n, false);
        out.size(n.min(1), false);
        out.size(n, false);
        out.eol();
        let order = Grouping::new(n, counts.len(), |v| block_of(&counts, node_entity[v]));
        for (b, &(key, k)) in counts.iter().enumerate() {
            out.int((key >> NODE_DIM_SHIFT) as i32, true);
            out.int((key & ((1 << NODE_DIM_SHIFT) - 1)) as i32 + 1, false);
            out.int(0, false);
            out.size(k, false);
            out.eol();
            order.each(b, |v| {
                out.size(v + 1, true);
                out.eol();
            });
            order.each(b, |v| {
                let p = pos(v);
                out.f64(p[0], true);
                out.f64(p[1], false);
                out.f64(p[2], false);
                out.eol();
            });
        }
        out.end("Nodes");
    }

    fn elements<W: Write>(&self, out: &mut Out<W>, edges: &[u32]) {
        let m = self.m;
        let (nt, nf, ne) = (m.num_tetrahedra(), m.num_triangles(), edges.len() / 2);
        let blocks = self.curves.len() + self.surfs.len() + self.vols.len();
        out.begin("Elements");
        out.size(blocks, true);
        out.size(nt + nf + ne, false);
        out.size((nt + nf + ne).min(1), false);
        out.size(nt + nf + ne, false);
        out.eol();
        self.element_blocks(out, 1, MSH_LINE, edges, 2, nt + nf + 1, self.curves.len(), |i| self.edge_entity(i));
        self.element_blocks(out, 2, MSH_TRIANGLE, &m.triangles, 3, nt + 1, self.surfs.len(), |i| self.tri_entity(i));
        self.element_blocks(out, 3, MSH_TETRAHEDRON, &m.tetrahedra, 4, 1, self.vols.len(), |i| self.tet_entity(i));
        out.end("Elements");
    }

    /// The element blocks of one dimension: `conn` holds `k` vertices per element, element
    /// `i` gets tag `first_tag + i` and lies on entity `entity(i)` (of `nent`).
    #[allow(clippy::too_many_arguments)]
    fn element_blocks<W: Write>(
        &self,
        out: &mut Out<W>,
        dim: i32,
        ty: i32,
        conn: &[u32],
        k: usize,
        first_tag: usize,
        nent: usize,
        entity: impl Fn(usize) -> usize,
    ) {
        let n = conn.len() / k;
        let mut counts = vec![0usize; nent];
        for i in 0..n {
            counts[entity(i)] += 1;
        }
        let order = Grouping::new(n, nent, entity);
        for (e, &c) in counts.iter().enumerate() {
            out.int(dim, true);
            out.int(e as i32 + 1, false);
            out.int(ty, false);
            out.size(c, false);
            out.eol();
            order.each(e, |i| {
                out.size(first_tag + i, true);
                for &v in &conn[k * i..k * i + k] {
                    out.size(v as usize + 1, false);
                }
                out.eol();
            });
        }
    }
}

/// The surface entity key of triangle `k`: (patch, first side, second side).
fn surf_key(m: &Mesh, k: usize) -> (i32, i32, i32) {
    (m.triangle_labels[k], m.triangle_subdomains[2 * k], m.triangle_subdomains[2 * k + 1])
}

/// One entity line: tag, box (a point would have 3 numbers; none is written), physical tags,
/// bounding entities.
fn entity<W: Write>(out: &mut Out<W>, tag: i32, e: &Entity) {
    out.int(tag, true);
    for x in e.bbox() {
        out.f64(x, false);
    }
    let phys = usize::from(e.physical != 0);
    out.size(phys, false);
    if phys == 1 {
        out.int(e.physical, false);
    }
    out.size(e.bounding.len(), false);
    for &b in &e.bounding {
        out.int(b, false);
    }
    out.eol();
}

/// Index of node key `ne` in the block list (sorted by key).
fn block_of(blocks: &[(u32, usize)], ne: u32) -> usize {
    blocks.binary_search_by_key(&ne, |b| b.0).unwrap()
}

/// Elements grouped by block, in increasing index within a block: a scan of the elements
/// per block when there are few blocks (no memory), a counting sort (one `u32` per element)
/// otherwise.
struct Grouping<F: Fn(usize) -> usize> {
    n: usize,
    blocks: usize,
    block: F,
    /// Counting sort: element indices by block, and each block's start.
    sorted: Option<(Vec<u32>, Vec<usize>)>,
}

/// Few enough blocks to scan the elements once per block.
const SCAN_BLOCKS: usize = 8;

impl<F: Fn(usize) -> usize> Grouping<F> {
    fn new(n: usize, blocks: usize, block: F) -> Grouping<F> {
        if blocks <= SCAN_BLOCKS {
            return Grouping { n, blocks, block, sorted: None };
        }
        let mut start = vec![0usize; blocks + 1];
        for i in 0..n {
            start[block(i) + 1] += 1;
        }
        for b in 0..blocks {
            start[b + 1] += start[b];
        }
        let mut next = start.clone();
        let mut order = vec![0u32; n];
        for i in 0..n {
            let b = block(i);
            order[next[b]] = i as u32;
            next[b] += 1;
        }
        Grouping { n, blocks, block, sorted: Some((order, start)) }
    }

    /// Calls `f` on the elements of block `b`, in increasing order.
    fn each(&self, b: usize, mut f: impl FnMut(usize)) {
        match &self.sorted {
            Some((order, start)) => {
                for &i in &order[start[b]..start[b + 1]] {
                    f(i as usize);
                }
            }
            None => {
                let all = self.blocks <= 1;
                for i in 0..self.n {
                    if all || (self.block)(i) == b {
                        f(i);
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One tetrahedron (subdomain 1) and one of its faces (patch 5, sides 1 | 0).
    fn one_tet() -> Mesh {
        Mesh {
            positions: vec![0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
            vertex_dimensions: vec![2, 2, 2, 3],
            tetrahedra: vec![0, 1, 2, 3],
            tetrahedron_labels: vec![1],
            triangles: vec![0, 2, 1],
            triangle_subdomains: vec![1, 0],
            triangle_labels: vec![5],
            ..Default::default()
        }
    }

    #[test]
    fn ascii_layout_follows_the_format() {
        let mut v = Vec::new();
        write_msh(&mut v, &one_tet(), false).unwrap();
        // Written by hand from the format's description.
        let want = "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n\
            $PhysicalNames\n2\n2 5 \"patch_5\"\n3 1 \"subdomain_1\"\n$EndPhysicalNames\n\
            $Entities\n0 0 1 1\n1 0 0 0 1 1 0 1 5 0\n1 0 0 0 1 1 1 1 1 1 1\n$EndEntities\n\
            $Nodes\n2 4 1 4\n2 1 0 3\n1\n2\n3\n0 0 0\n1 0 0\n0 1 0\n3 1 0 1\n4\n0 0 1\n$EndNodes\n\
            $Elements\n2 2 1 2\n2 1 2 1\n2 1 3 2\n3 1 4 1\n1 1 2 3 4\n$EndElements\n";
        assert_eq!(String::from_utf8(v).unwrap(), want);
    }

    #[test]
    fn binary_layout_follows_the_format() {
        let mut v = Vec::new();
        write_msh(&mut v, &one_tet(), true).unwrap();
        let head = b"$MeshFormat\n4.1 1 8\n\x01\x00\x00\x00\n$EndMeshFormat\n";
        assert_eq!(&v[..head.len()], head);
        // The nodes section: 4 size_t, then a block header (3 int, 1 size_t), 3 size_t tags
        // and 9 doubles, then the volume's block with one node.
        let at = v.windows(7).position(|w| w == b"$Nodes\n").unwrap() + 7;
        let size = |o: usize| u64::from_le_bytes(v[o..o + 8].try_into().unwrap());
        let int = |o: usize| i32::from_le_bytes(v[o..o + 4].try_into().unwrap());
        let dbl = |o: usize| f64::from_le_bytes(v[o..o + 8].try_into().unwrap());
        assert_eq!([size(at), size(at + 8), size(at + 16), size(at + 24)], [2, 4, 1, 4]);
        let b = at + 32;
        assert_eq!([int(b), int(b + 4), int(b + 8)], [2, 1, 0]);
        assert_eq!(size(b + 12), 3);
        assert_eq!([size(b + 20), size(b + 28), size(b + 36)], [1, 2, 3]);
        assert_eq!(dbl(b + 44 + 8 * 3), 1.0); // node 2's x
        let b2 = b + 44 + 72;
        assert_eq!([int(b2), int(b2 + 4), int(b2 + 8)], [3, 1, 0]);
        assert_eq!([size(b2 + 12), size(b2 + 20)], [1, 4]);
        assert_eq!(dbl(b2 + 28 + 16), 1.0); // node 4's z
        assert_eq!(&v[b2 + 52..b2 + 63], b"\n$EndNodes\n");
    }

    #[test]
    fn physical_tags_are_labels_or_free_positive_tags() {
        assert_eq!(physical_tags(&[-3, 0, 2, 7]), vec![8, 9, 2, 7]);
        assert_eq!(physical_tags(&[-1, 0]), vec![1, 2]);
        assert_eq!(physical_tags(&[1, 2]), vec![1, 2]);
    }

    #[test]
    fn many_entities_are_grouped_by_counting_sort() {
        // More blocks than SCAN_BLOCKS: the counting sort gives the same groups as a scan.
        let keys: Vec<usize> = (0..1000).map(|i| (i * 7919) % 23).collect();
        let g = Grouping::new(keys.len(), 23, |i| keys[i]);
        assert!(g.sorted.is_some());
        for b in 0..23 {
            let mut got = Vec::new();
            g.each(b, |i| got.push(i));
            let want: Vec<usize> = (0..1000).filter(|&i| keys[i] == b).collect();
            assert_eq!(got, want);
        }
    }
}
